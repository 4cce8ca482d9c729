"""A survey planned end to end on a small area (no optimization, coarse cells): the mission, its
report, its files; and the report's figures against the timeline they come from
(auvmission.survey, auvmission.report, auvmission.fence)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import shapely

from auvmission import report
from auvmission.area import area_from_rings
from auvmission.config import MissionConfig, OptimizerConfig, SurveyConfig
from auvmission.errors import AuvMissionWarning
from auvmission.fence import fence_polygon_xy, fenced_region, geofence_items, rally_items
from auvmission.items import FENCE_POLYGON_VERTEX_INCLUSION, RALLY_POINT
from auvmission.summaries import summarize_mission
from auvmission.survey import SURVEY_FILES, Survey, plan_survey, survey_files

BOX = [(5.0, 43.0), (5.004, 43.0), (5.004, 43.002), (5.0, 43.002), (5.0, 43.0)]  # ~325 m x 222 m


@pytest.fixture(scope="module")
def survey() -> Survey:
    config = MissionConfig(survey=SurveyConfig(spacing_m=45.0), optimizer=OptimizerConfig(cell_m=(10.0, 5.0)))
    return plan_survey(area_from_rings([(BOX, [])]), config, optimize=False)


def test_the_mission_starts_at_home_and_flies_the_transects(survey: Survey) -> None:
    mission = survey.mission
    assert mission.home_set and len(mission.items) > 5
    assert survey.report["transects"] == len(survey.plan.pattern.transects) >= 3
    assert survey.report["items"] == len(mission)
    assert survey.met == (survey.shortfall == "")


def test_the_report_figures_are_the_timelines(survey: Survey) -> None:
    summary = summarize_mission(survey.mission, survey.timeline, survey.plan.config)
    assert summary == survey.summary
    assert survey.report["duration_s"] == pytest.approx(summary.duration_s)
    assert survey.report["length_m"] == pytest.approx(summary.length_m)
    assert survey.report["feasibility"] == summary.feasibility.to_dict()
    usable_s = survey.plan.config.vehicle.usable_endurance_s
    assert summary.feasibility.time_ok == (survey.timeline.duration_s <= usable_s)
    assert [b.to_dict() for b in survey.baselines] == survey.report["baselines"]
    assert json.loads(report.dumps(survey.report)) == json.loads(json.dumps(survey.report))


def test_the_files_of_a_survey(survey: Survey) -> None:
    files = survey_files(survey)
    assert tuple(files) == SURVEY_FILES
    assert files["mission.waypoints"].startswith("QGC WPL 110")
    assert json.loads(files["report.json"])["items"] == len(survey.mission)


def test_the_fence_surrounds_the_area_and_the_rally_point_is_home(survey: Survey) -> None:
    margin = survey.plan.config.survey.fence_margin_m
    polygon = fence_polygon_xy(survey.plan.area_xy, margin)
    assert polygon.contains(shapely.buffer(survey.plan.area_xy, 0.9 * margin))
    # the area and the path's 2 m past the edges where the transects are left (the acceptance radius)
    held = fenced_region(survey.plan.area_xy, survey.plan.pattern.path_xy)
    assert held.contains(shapely.linestrings(survey.plan.pattern.path_xy))
    fence = geofence_items(held, survey.plan.projection, margin)
    assert {f.command for f in fence} == {FENCE_POLYGON_VERTEX_INCLUSION}
    assert all(f.params[0] == len(fence) for f in fence)  # param1: the polygon's vertex count
    assert survey.mission.fence == fence
    (rally,) = rally_items(survey.mission.home)
    assert (rally.command, rally.lat_deg, rally.lon_deg, rally.alt_m) == (
        RALLY_POINT,
        survey.mission.home.lat_deg,
        survey.mission.home.lon_deg,
        0.0,
    )
    assert geofence_items(survey.plan.area_xy, survey.plan.projection, 0.0) == ()


def test_the_pictures_and_the_grid_of_the_map(survey: Survey) -> None:
    from auvmission.pictures import ascii_grid, certainty_png

    png = certainty_png(survey.certainty, title="test")
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 1000
    asc, prj = ascii_grid(survey.certainty, survey.plan.projection.crs)
    header = dict(line.split() for line in asc.splitlines()[:6])
    assert {"ncols", "nrows", "xllcorner", "yllcorner", "cellsize", "NODATA_value"} <= set(header)
    assert "UTM" in prj or "PROJCS" in prj


def test_the_fence_holds_transect_ends_extended_past_an_oblique_edge() -> None:
    from shapely.geometry import LineString, Polygon

    from auvmission.pattern import lawnmower, uniform_offsets

    area = Polygon([(0, 0), (600, 0), (250, 500)])
    offsets = uniform_offsets(area, 0.0, spacing_m=40.0, edge_offset_m=2.0)
    path = lawnmower(area, 0.0, offsets, cover_m=25.0).path_xy
    track = LineString(path)
    margin = 20.0
    assert not fence_polygon_xy(area, margin).contains(track.buffer(0.5 * margin))  # the ends leave
    fence = fence_polygon_xy(fenced_region(area, path), margin)
    assert fence.contains(track.buffer(0.8 * margin)) and fence.contains(area.buffer(0.9 * margin))
    plain = lawnmower(area, 0.0, offsets).path_xy  # a path inside the area keeps the area's fence
    assert fenced_region(area, plain) is area


def test_a_warning_of_a_map_that_is_not_the_written_plans_says_whose_it_is(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The plan before optimization and the baselines are mapped too; a warning from one of their
    maps (a sidescan's plan before optimization, with no surfacing, spends its Monte Carlo budget)
    must not read as the written plan's."""
    import warnings

    from auvmission import survey as survey_module

    real = survey_module.certainty_map

    def warning_map(*args, **kwargs):  # type: ignore[no-untyped-def]
        warnings.warn("a loose map", UserWarning, stacklevel=2)
        return real(*args, **kwargs)

    monkeypatch.setattr(survey_module, "certainty_map", warning_map)
    config = MissionConfig(survey=SurveyConfig(spacing_m=45.0), optimizer=OptimizerConfig(cell_m=(10.0, 5.0)))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plan_survey(area_from_rings([(BOX, [])]), config, optimize=False)
    texts = [str(w.message) for w in caught if "a loose map" in str(w.message)]
    assert texts.count("a loose map") == 1  # the written plan's own map (no optimization)
    labelled = [t for t in texts if t != "a loose map"]
    assert len(labelled) == 3 and all(t.endswith("not the written plan: a loose map") for t in labelled)
    assert sum("before optimization" in t for t in labelled) == 1
    assert sum("baseline 'fix-every-transect'" in t for t in labelled) == 1
    assert sum("baseline 'greedy-uniform'" in t for t in labelled) == 1


def test_a_shortfall_says_when_cells_no_sonar_leg_sees_take_the_allowance() -> None:
    """Found by an audit: a star whose spike tips no transect reaches (0.23 % of the cells, of the
    0.25 % allowed) fell short with only "a larger iterations may find one"."""
    from types import SimpleNamespace

    from auvmission.survey import _shortfall

    config = MissionConfig()
    allowed = config.requirements.max_min_ratio
    ran_out = {"objective": "time", "stopped_by": "iterations", "iterations": 12_000}
    tips = SimpleNamespace(min_ratio=3.3 * allowed, mean=0.997, uncovered_ratio=0.92 * allowed)
    said = _shortfall(tips, config, True, ran_out)  # type: ignore[arg-type]
    assert "seen by no sonar leg even without navigation error" in said and "certainty.png" in said
    assert "a larger iterations may find one" in said
    few = SimpleNamespace(min_ratio=3.3 * allowed, mean=0.997, uncovered_ratio=0.1 * allowed)
    assert "no sonar leg" not in _shortfall(few, config, True, ran_out)  # type: ignore[arg-type]


def test_a_plan_whose_sonar_legs_pass_max_sigma_does_not_meet_its_requirement() -> None:
    """Found by an audit: with fix_sigma_m above max_sigma_m no surfacing can keep a dive within
    V_max; the plan said it met its requirement (and ``plan --strict`` wrote it) where ``replay
    --check`` of the same mission failed it on max_sigma_m."""
    from auvmission.config import NavigationConfig

    config = MissionConfig(
        survey=SurveyConfig(spacing_m=45.0),
        optimizer=OptimizerConfig(cell_m=(10.0, 5.0)),
        navigation=NavigationConfig(fix_sigma_m=9.5, max_sigma_m=9.0),
    )
    with pytest.warns(UserWarning, match="fix_sigma_m exceeds max_sigma_m"):
        planned = plan_survey(area_from_rings([(BOX, [])]), config, optimize=False)
    assert [f for f in planned.findings if f.code == "sigma"]
    assert not planned.met and "pass max_sigma_m = 9 m" in planned.shortfall
    assert planned.report["requirement"]["met"] is False


def test_an_area_of_one_row_of_cells_is_planned_and_drawn() -> None:
    """Found by an audit: a 3 m x 3 m area planned, then failed drawing certainty.png ("Input z must
    be at least a (2, 2) shaped array": the contour of a map one cell long)."""
    from metric_area import area_from_metres

    from auvmission.config_file import load_config

    config = load_config(Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml")
    survey = plan_survey(area_from_metres([(0, 0), (3, 0), (3, 3), (0, 3)]), config, optimize=False)
    assert min(survey.certainty.workspace.grid.shape) == 1
    files = survey_files(survey)
    assert set(files) == set(SURVEY_FILES) and bytes(files["certainty.png"]).startswith(b"\x89PNG")


def test_cells_a_wide_nadir_gap_leaves_unseen_are_blamed_on_the_gap() -> None:
    """Found by an audit: with nadir_gap_m = 29 against l(r) >= Dmin out to 30 m a plain
    rectangle was 95.5 % unseen, and the shortfall blamed acute corners and narrow notches."""
    from metric_area import area_from_metres

    from auvmission.config_file import load_config

    config = load_config(Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml")
    config = config.replace("sensor", nadir_gap_m=29.0)
    area = area_from_metres([(0, 0), (200, 0), (200, 150), (0, 150)])
    survey = plan_survey(area, config, optimize=False, compare=False)
    assert survey.certainty.uncovered_ratio > 0.9
    said = "the sonar sees at Dmin only 2.0 m across each transect (29.0 to 30.0 m to each side"
    assert said in survey.shortfall
    plain = plan_survey(area, config.replace("sensor", nadir_gap_m=0.0), optimize=False, compare=False)
    assert "the sonar sees" not in plain.shortfall
    # found by an audit: a short range without a nadir gap was blamed on the area's shape
    short = config.replace("sensor", nadir_gap_m=0.0, max_range_m=10.0).replace("survey", spacing_m=45.0)
    narrow = plan_survey(area, short, optimize=False, compare=False)
    assert "the sonar sees at Dmin only 20.0 m across each transect (10.0 m to each side, where" in (
        narrow.shortfall
    )
    # found by an audit: a gap that hides all of that range was said "( to each side"
    blind = plan_survey(area, config.replace("sensor", nadir_gap_m=40.0), optimize=False, compare=False)
    assert "the sonar sees nothing at Dmin across a transect ([sensor] nadir_gap_m = 40 hides" in (
        blind.shortfall
    )


def test_a_margin_that_parts_the_area_says_so() -> None:
    """Found by an audit: a hole leaving 10 m strips beside it, grown by no_go_margin_m = 15,
    parted the area, and the error said only that no path joins "its parts" (of a one-piece
    area). It now names the margin; without the margin the area plans."""
    from metric_area import lonlat

    from auvmission.errors import InfeasibleMissionError
    from auvmission.plan import initial_plan

    hole = [(10.0, 150.0), (390.0, 150.0), (390.0, 250.0), (10.0, 250.0)]
    area = area_from_rings([(lonlat([(0, 0), (400, 0), (400, 400), (0, 400)]), [lonlat(hole)])])
    config = MissionConfig().replace("survey", angle_deg=0.0)
    with pytest.raises(
        InfeasibleMissionError, match=r"\(\[survey\] no_go_margin_m = 15 parts the area where"
    ):
        initial_plan(area, config.replace("survey", no_go_margin_m=15.0))
    assert len(initial_plan(area, config).pattern.path_xy) > 4


def test_a_margin_that_joins_a_no_go_zone_to_the_outline_says_the_standoff_it_keeps() -> None:
    """Found by an audit: a hole 1.5 m from the edge, grown by no_go_margin_m = 3, became a bay of
    the outline, where turns cut by the acceptance radius as in any concavity: a leg passed
    1.04 m from the hole, unsaid. The plan now says so; 10 m from the edge nothing is said."""
    from metric_area import lonlat

    from auvmission.plan import initial_plan

    config = MissionConfig().replace("survey", angle_deg=0.0, no_go_margin_m=3.0)
    outline = lonlat([(0, 0), (400, 0), (400, 300), (0, 300)])
    near = area_from_rings([(outline, [lonlat([(150, 1.5), (250, 1.5), (250, 60), (150, 60)])])])
    with pytest.warns(
        AuvMissionWarning, match=r"1 no-go zone\(s\), grown by .* reach the area's edge .*at least 1 m"
    ):
        initial_plan(near, config)
    far = area_from_rings([(outline, [lonlat([(150, 10), (250, 10), (250, 60), (150, 60)])])])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        initial_plan(far, config)


@pytest.mark.parametrize("margin", [0.0, 5.0])
def test_no_go_margin_keeps_the_path_clear_of_the_holes_and_out_of_the_map(margin: float) -> None:
    """Found by an audit: transits ran along a hole's edge, and a turn its acceptance radius short
    of a corner cut up to 1.97 m into the hole. ``[survey] no_go_margin_m`` grows the holes: no
    leg comes nearer than the margin, a turn's cut corner stays out, and ``evaluate`` of the
    written mission leaves the grown zone out of its map as the plan does."""
    from metric_area import lonlat

    from auvmission.certainty import evaluate_mission
    from auvmission.config_file import load_config

    config = load_config(Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml")
    config = config.replace("survey", angle_deg=0.0, no_go_margin_m=margin)
    hole = [(150.0, 180.0), (260.0, 180.0), (260.0, 300.0), (150.0, 300.0)]
    area = area_from_rings([(lonlat([(0, 0), (400, 0), (400, 500), (0, 500)]), [lonlat(hole)])])
    survey = plan_survey(area, config, optimize=False, compare=False)
    zone = shapely.Polygon(survey.plan.projection.project(area).interiors[0])
    route = survey.plan.route()
    legs = shapely.LineString(route.xy_m)
    clearance = legs.distance(zone)
    radius = config.vehicle.acceptance_radius_m
    if margin == 0.0:  # the path runs along the hole's edge
        assert clearance < 1e-6
    else:
        assert clearance >= margin - 1e-6
        # the chord a turn cuts, from the acceptance radius short of each vertex to the next one
        xy = route.xy_m
        for a, b, c in zip(xy[:-2], xy[1:-1], xy[2:], strict=True):
            length = float(np.hypot(*(b - a)))
            if length > radius:
                start = b - (b - a) * (radius / length)
                assert shapely.LineString([start, c]).distance(zone) > 0.0
    cmap, _, _ = evaluate_mission(survey.mission, area, config)
    assert len(cmap.probability) == len(survey.certainty.probability)
    assert cmap.min_ratio == pytest.approx(survey.certainty.min_ratio, abs=1e-12)
    if margin:
        plain = plan_survey(area, config.replace("survey", no_go_margin_m=0.0), optimize=False, compare=False)
        assert len(survey.certainty.probability) < len(plain.certainty.probability)
