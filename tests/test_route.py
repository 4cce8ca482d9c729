"""The route and its mission items: sonar logging commands bracket the sonar legs and nothing else;
the planner's route timeline is the written mission's, logging included."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from metric_area import lonlat
from sonar_logging import CONTROLS, check_brackets, with_payload

from auvmission import formats
from auvmission.area import area_from_rings, read_area
from auvmission.certainty import evaluate_mission
from auvmission.check import check_mission
from auvmission.config_file import load_config
from auvmission.errors import AuvMissionWarning
from auvmission.items import (
    DO_SET_RELAY,
    DO_SET_SERVO,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_WAYPOINT,
)
from auvmission.plan import Plan, initial_plan
from auvmission.route import TRANSECT
from auvmission.surfacing import greedy_surfacing_result
from auvmission.timeline_queries import logging_legs, sonar_legs
from cli.main import main

SAMPLES = Path(__file__).resolve().parent.parent / "samples"


@pytest.fixture(scope="module")
def long_lines() -> Plan:
    """The long-lines sample: surfacings inside its 3 km lines, and at transect starts."""
    config = load_config(SAMPLES / "long-lines" / "mission.toml")
    plan = initial_plan(read_area(SAMPLES / "long-lines" / "area.geojson"), config)
    result = greedy_surfacing_result(plan)
    assert result.split_transects
    # and at a transect's end and the next one's start (a turn between two surfacings)
    purpose = plan.route().purpose
    end = next(v for v in range(1, len(purpose)) if purpose[v - 1] == TRANSECT and purpose[v] != TRANSECT)
    start = next(
        v for v in range(end + 1, len(purpose)) if purpose[v - 1] != TRANSECT and purpose[v] == TRANSECT
    )
    return plan.with_surfacings((*result.positions, float(end), float(start)))


@pytest.mark.parametrize("control", sorted(CONTROLS))
@pytest.mark.parametrize("profile", ["ardusub", "generic"])
def test_logging_commands_bracket_every_sonar_leg_and_nothing_else(
    long_lines: Plan, control: str, profile: str
) -> None:
    payload = CONTROLS[control]
    plan = with_payload(long_lines, payload, profile=profile)
    route = plan.route()
    inside = [p for p in plan.surfacings if abs(p - round(p)) > 1e-6]
    at_vertex = [p for p in plan.surfacings if abs(p - round(p)) <= 1e-6]
    assert inside and at_vertex  # both kinds of surfacing are checked
    written = formats.parse_waypoints(formats.waypoints_text(plan.mission()))
    check_brackets(route, written, payload)
    # a surfacing inside a line: off after the split waypoint, on after the descent, line goes on
    split = int(np.flatnonzero(np.isclose(route.position, inside[0]))[0])
    seq = int(route.vertex_seq[split])
    commands = [it.command for it in written.all_items[seq : seq + 7]]
    switch = DO_SET_RELAY if control == "relay" else DO_SET_SERVO
    up = NAV_LAND if profile == "ardusub" else NAV_WAYPOINT
    assert commands == [NAV_WAYPOINT, switch, up, NAV_LOITER_TIME, NAV_WAYPOINT, switch, NAV_WAYPOINT]


def test_without_sonar_control_the_mission_has_no_switch(long_lines: Plan) -> None:
    mission = long_lines.mission()
    assert not [it for it in mission.items if it.command in (DO_SET_RELAY, DO_SET_SERVO)]
    assert long_lines.config.payload.sonar_control == "none"


@pytest.mark.parametrize("control", sorted(CONTROLS))
def test_the_route_timeline_is_the_written_missions_with_logging(long_lines: Plan, control: str) -> None:
    plan = with_payload(long_lines, CONTROLS[control])
    mine, written = plan.timeline(), plan.mission_timeline()
    for name in ("xy0", "xy1", "depth0_m", "depth1_m", "t0_s", "t1_s", "fix_time_s", "fix_xy"):
        np.testing.assert_allclose(getattr(mine, name), getattr(written, name), rtol=0, atol=1e-6)
    assert np.array_equal(mine.seq, written.seq) and np.array_equal(mine.dive, written.dive)
    assert mine.switches == written.switches and len(mine.switches) > 0
    # the logging adds items, not time: the same timeline as without it, item numbers aside
    plain = long_lines.timeline()
    np.testing.assert_allclose(mine.t1_s, plain.t1_s, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "optimize",
    [pytest.param(False, id="no-optimize"), pytest.param(True, id="optimize", marks=pytest.mark.slow)],
)
def test_planning_with_logged_legs_evaluates_as_the_parallel_map(
    reference_area: Path, reference_config: Path, tmp_path: Path, optimize: bool
) -> None:
    """``plan`` with a relay and ``sonar_legs = "logged"``: the planner sees the transects as its
    sonar legs (the same plan as with "parallel"), and the written mission's logged legs are its
    transects, so ``evaluate`` with "logged" gives the map "parallel" gives."""
    # a coarse map and a short search: the claim is that both configurations plan alike
    text = (
        reference_config.read_text()
        .replace("cell_m = [5.0, 1.0]", "cell_m = [25.0, 1.0]")
        .replace("iterations = 3000", "iterations = 300")
    )
    assert "iterations = 300\n" in text
    plain_cfg = tmp_path / "plain.toml"
    plain_cfg.write_text(text)
    logged_cfg = tmp_path / "logged.toml"
    logged_cfg.write_text(
        text.replace("[optimizer]", '[optimizer]\nsonar_legs = "logged"')
        + '\n[payload]\nsonar_control = "relay"\nrelay = 1\n'
    )
    reports = {}
    for name, cfg in (("plain", plain_cfg), ("logged", logged_cfg)):
        out = tmp_path / name
        args = ["plan", str(reference_area), "--config", str(cfg), "-o", str(out), "--json"]
        args += [] if optimize else ["--no-optimize"]
        result = CliRunner().invoke(main, args, catch_exceptions=False)
        assert result.exit_code == 0, result.output
        reports[name] = json.loads(result.stdout)
    # the planner saw the logged legs: the same surfacings and map as planning on "parallel"
    assert reports["logged"]["certainty"]["mean"] == pytest.approx(reports["plain"]["certainty"]["mean"])
    assert reports["logged"]["surfacings"] == reports["plain"]["surfacings"]
    assert reports["logged"]["line_spacings_m"] == reports["plain"]["line_spacings_m"]
    mission = formats.read_mission(tmp_path / "logged" / "mission.waypoints")
    assert sum(it.command == DO_SET_RELAY for it in mission.items) > 0
    area = read_area(reference_area)
    config = load_config(logged_cfg)
    logged, _, _ = evaluate_mission(mission, area, config)
    parallel, _, _ = evaluate_mission(mission, area, config, sonar_mode="parallel")
    assert logged.mean == pytest.approx(parallel.mean, abs=1e-12)
    np.testing.assert_allclose(logged.probability, parallel.probability, rtol=0, atol=1e-12)


@pytest.mark.parametrize("mode", ["parallel", "all", "logged"])
@pytest.mark.parametrize("control", sorted(CONTROLS))
def test_the_sonar_logs_every_leg_the_map_counts(mode: str, control: str) -> None:
    """Found by an audit: a transit past a no-go zone, running along the lines, was a sonar leg in
    the map of ``sonar_legs = "parallel"`` (and every turn in the map of ``"all"``) while the
    written mission had the sonar's logging off there: the map counted data the sonar never
    recorded. The sonar now logs on every leg the map counts; with ``"logged"`` on the transects."""
    hole = [(183.0, 420.0), (256.0, 420.0), (256.0, 451.0), (183.0, 451.0)]
    area = area_from_rings([(lonlat([(0, 0), (400, 0), (400, 500), (0, 500)]), [lonlat(hole)])])
    config = load_config(SAMPLES / "reference" / "mission.toml").replace("survey", angle_deg=0.0)
    config = dataclasses.replace(config, payload=CONTROLS[control]).replace("optimizer", sonar_legs=mode)
    plan = initial_plan(area, config).with_surfacings((5.0, 11.0))
    route, mission = plan.route(), plan.mission()
    flown = plan.mission_timeline()
    counted = sonar_legs(flown, mode, payload=config.payload)
    transect_seqs = set(route.vertex_seq[1:][route.purpose == TRANSECT].tolist())
    others = {int(s) for s in flown.seq[counted]} - transect_seqs
    # the case: legs besides the transects that the map counts (a turn or transit along the lines)
    assert bool(others) == (mode != "logged"), others
    check_brackets(route, formats.parse_waypoints(formats.waypoints_text(mission)), config.payload, mode)
    logged = logging_legs(flown, config.payload)
    assert not (counted & ~logged).any()
    assert "unlogged-sonar-leg" not in {f.code for f in check_mission(mission, config)}
    # logging adds items, not time, and the planner's route timeline is the written mission's
    assert plan.timeline().switches == flown.switches
    np.testing.assert_allclose(plan.timeline().t1_s, flown.t1_s, rtol=0, atol=1e-6)


@pytest.mark.parametrize("profile", ["ardusub", "generic"])
def test_a_surfacing_inside_a_line_leaves_no_strip_of_it_unseen(long_lines: Plan, profile: str) -> None:
    """The vehicle turns for the next item its acceptance radius short of a waypoint, so the
    waypoint a surfacing inside a line follows is written that far on along the line and the
    surfacing at the split point: the sonar leg ends at the split point and the line goes on
    from it after the fix (written, a 2 m strip of the line was seen by none of its legs). The
    waypoints of other surfacings stay where they are."""
    from auvmission.timeline_queries import sonar_legs

    plan = dataclasses.replace(long_lines, config=long_lines.config.replace("vehicle", profile=profile))
    accept = plan.config.vehicle.acceptance_radius_m
    route = plan.route()
    written = formats.parse_waypoints(formats.waypoints_text(plan.mission()))
    inside = [p for p in plan.surfacings if abs(p - round(p)) > 1e-6]
    for timeline in (plan.timeline(), plan.mission_timeline()):
        sonar = sonar_legs(timeline)
        for p in inside:
            split = route.xy_m[int(np.flatnonzero(np.isclose(route.position, p))[0])]
            ends = np.hypot(*(timeline.xy1[sonar] - split).T).min()
            starts = np.hypot(*(timeline.xy0[sonar] - split).T).min()
            assert ends < 1e-6 and starts < 1e-6
    projection = plan.projection
    for v in route.surfacing_vertices:
        seq = int(route.vertex_seq[v])
        way, up = written.all_items[seq], written.all_items[seq + 1]
        ux, uy = projection.to_xy([up.lon_deg], [up.lat_deg])
        wx, wy = projection.to_xy([way.lon_deg], [way.lat_deg])
        vx, vy = route.xy_m[v]
        assert math.hypot(float(ux[0]) - vx, float(uy[0]) - vy) < 1e-3  # surfaces at the vertex
        in_line = any(abs(route.position[v] - p) < 1e-9 for p in inside)
        moved = math.hypot(float(wx[0]) - vx, float(wy[0]) - vy)
        assert moved == pytest.approx(accept if in_line else 0.0, abs=1e-3)


def test_an_approach_point_off_the_bathymetry_grid_is_refused_in_one_line(long_lines: Plan) -> None:
    """Terrain following: the waypoint of a surfacing inside a line is written the acceptance
    radius on along it, at the same altitude over the seabed there. Where the grid does not
    reach that point (its seabed unknown: NaN), the route is refused with a one-line error
    rather than written at a made-up depth."""
    from auvmission.errors import InfeasibleMissionError
    from auvmission.route import TerrainFollowing, approach_points, make_route

    plan = long_lines
    accept = plan.config.vehicle.acceptance_radius_m
    route = plan.route()
    approach = approach_points(route.xy_m, route.surface, route.purpose, accept)
    assert approach is not None
    moved = np.flatnonzero(np.any(approach != route.xy_m, axis=1))
    hole = approach[moved[0]]  # the first approach point: the grid has a hole there

    def seabed(xy: np.ndarray) -> np.ndarray:
        near = np.hypot(*(np.asarray(xy, float) - hole).T) < 0.5
        return np.where(near, np.nan, 60.0)

    depths = plan.vertex_depths_m()
    terrain = TerrainFollowing(10.0, seabed)
    kept = make_route(plan.pattern, depths, plan.surfacings, terrain=terrain, approach_m=0.0)
    assert kept.terrain_alt_m is not None  # every route vertex is on the grid
    with pytest.raises(InfeasibleMissionError, match="approach point has no seabed depth") as info:
        make_route(plan.pattern, depths, plan.surfacings, terrain=terrain, approach_m=accept)
    assert "\n" not in str(info.value)


def test_a_waypoint_on_a_cell_without_data_is_not_said_to_be_off_the_grid() -> None:
    """Found by an audit: a terrain-frame waypoint over a NODATA band inside the grid was said
    to lie off the grid."""
    from auvmission.errors import InfeasibleMissionError
    from auvmission.route import TerrainFollowing

    terrain = TerrainFollowing(10.0, lambda xy: np.where(np.asarray(xy)[:, 0] > 5.0, np.nan, 40.0))
    with pytest.raises(InfeasibleMissionError, match=r"x = 9\.0.*\(off its grid, or a cell without data\)"):
        terrain.altitudes_m(np.array([[1.0, 0.0], [9.0, 0.0]]))


@pytest.mark.parametrize("profile", ["ardusub", "generic"])
def test_a_fractional_surface_wait_is_written_as_the_hold_the_vehicle_keeps(
    long_lines: Plan, profile: str
) -> None:
    """Found by an audit: surface_wait_s = 45.5 was written as a 45.5 s hold, which ArduSub keeps in
    whole seconds (45 s, short of the wait its fix needs): the file then had no fix where the
    plan had one. ArduSub's plans hold the wait rounded up, and the plan's timeline is the file's."""
    vehicle = dataclasses.replace(long_lines.config.vehicle, surface_wait_s=45.5, profile=profile)
    plan = dataclasses.replace(
        long_lines, config=long_lines.config.replace("vehicle", **dataclasses.asdict(vehicle))
    )
    written = formats.parse_waypoints(formats.waypoints_text(plan.mission()))
    holds = {it.params[0] for it in written.items if it.command == NAV_LOITER_TIME}
    assert holds == ({46.0} if profile == "ardusub" else {45.5})
    mine, flown = plan.timeline(), plan.mission_timeline()
    np.testing.assert_allclose(mine.t1_s, flown.t1_s, rtol=0, atol=1e-6)
    assert len(mine.fix_time_s) == len(flown.fix_time_s) == len(plan.surfacings) + 1
    assert "hold-seconds" not in {f.code for f in check_mission(written, plan.config)}


@pytest.mark.parametrize("profile", ["ardusub", "generic"])
def test_a_surfacing_overlap_goes_past_the_split_point_and_back(long_lines: Plan, profile: str) -> None:
    """``[survey] surfacing_overlap_m``: at a surfacing inside a line the vehicle goes that far
    past the split point before it comes back to surface there, so that the line after the fix
    starts before the point where the one before it ended, whatever the along-track error (an
    audit's Monte Carlo found the strip between them unseen). The planner's route timeline is the
    written mission's; at 0 the plan is as before."""
    overlap = 20.0
    base = with_payload(long_lines, CONTROLS["relay"], profile=profile)
    plan = dataclasses.replace(base, config=base.config.replace("survey", surfacing_overlap_m=overlap))
    mine, written = plan.timeline(), plan.mission_timeline()
    for name in ("xy0", "xy1", "depth0_m", "depth1_m", "t0_s", "t1_s", "fix_time_s", "fix_xy"):
        np.testing.assert_allclose(getattr(mine, name), getattr(written, name), rtol=0, atol=1e-6)
    assert mine.switches == written.switches
    route = plan.route()
    inside = [p for p in plan.surfacings if abs(p - round(p)) > 1e-6]
    before = base.timeline()
    extra = mine.duration_s - before.duration_s
    speed = plan.config.vehicle.speed_mps
    assert extra > 0.0
    for p in inside:
        k = int(np.flatnonzero(np.isclose(route.position, p))[0])
        split, ahead = route.xy_m[k], route.xy_m[k + 1]
        along = (ahead - split) / np.linalg.norm(ahead - split)
        # the farthest point along the line the vehicle reaches at depth before the fix there
        fix = int(np.flatnonzero(np.all(np.isclose(mine.fix_xy, split, atol=0.5), axis=1))[0])
        normal = np.array([-along[1], along[0]])
        on_line = (np.abs((mine.xy0 - split) @ normal) < 0.5) & (np.abs((mine.xy1 - split) @ normal) < 0.5)
        dive = (mine.dive == fix - 1) & (mine.depth1_m > 1.0) & on_line
        reach = float(np.max((mine.xy1[dive] - split) @ along))
        assert reach == pytest.approx(overlap, abs=1e-6)
        # and the logging is off on the way back (against the line, at depth or climbing)
        near = np.abs((mine.xy0 - split) @ along) <= overlap + plan.config.vehicle.acceptance_radius_m + 1.0
        back = (mine.dive == fix - 1) & on_line & near & (((mine.xy1 - mine.xy0) @ along) < -1.0)
        assert back.any() and not logging_legs(mine, plan.config.payload)[back].any()
    # each overlap costs its way out and back at the vehicle's speed, or less (the way back hidden
    # in a slanted ascent)
    assert extra <= len(inside) * 2.0 * overlap / speed + 1e-6
    zero = dataclasses.replace(base, config=base.config.replace("survey", surfacing_overlap_m=0.0))
    np.testing.assert_allclose(zero.timeline().t1_s, before.t1_s, rtol=0, atol=0)


def test_the_greedy_surfacings_leave_room_for_the_overlap() -> None:
    """Found by an audit: with ``surfacing_overlap_m`` the greedy rule put a surfacing inside a
    line where the error reaches max_sigma_m, and the way past it and back then passed the limit
    (40 legs over it on the long-lines sample, and a false "cannot be kept" warning)."""
    import warnings

    from auvmission.setting import EvaluationSetting
    from auvmission.surfacing import setting_sigma_violations

    config = load_config(SAMPLES / "long-lines" / "mission.toml").replace("survey", surfacing_overlap_m=25.0)
    plan = initial_plan(read_area(SAMPLES / "long-lines" / "area.geojson"), config)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = greedy_surfacing_result(plan)
    assert result.split_transects
    timeline = plan.with_surfacings(result.positions).timeline()
    assert not len(setting_sigma_violations(timeline, EvaluationSetting.from_config(config)))


@pytest.mark.parametrize(
    ("survey", "said"),
    [
        ({"surfacing_overlap_m": 0.001}, "too short to be flown"),
        (
            {"surfacing_overlap_m": 10.0, "altitude_m": 5.0, "bathymetry": "seabed.asc"},
            "not built for terrain following",
        ),
    ],
)
def test_a_surfacing_overlap_that_cannot_be_flown_is_refused(survey: dict, said: str) -> None:
    """Found by an audit: an overlap of a millimetre was flown or not by the files' rounding (the
    .plan's timeline differed from report.json's), and on a sloping seabed the way past a
    surfacing and back, flown at one depth, went below the seabed."""
    from auvmission.config_file import config_from_dict
    from auvmission.errors import InputError

    with pytest.raises(InputError, match=said):
        config_from_dict({"survey": survey})
    config_from_dict({"survey": {"surfacing_overlap_m": 0.1}})


def test_an_overlap_longer_than_a_dive_allows_is_said_by_its_name() -> None:
    """Found by an audit: ``surfacing_overlap_m = 1000`` (1,000 s of way on and back, more than a
    dive allows) left the long-lines plan one surfacing, and the warning said the error passes
    max_sigma_m within one descent after a fix, which is not why."""
    config = load_config(SAMPLES / "long-lines" / "mission.toml").replace(
        "survey", surfacing_overlap_m=1000.0
    )
    plan = initial_plan(read_area(SAMPLES / "long-lines" / "area.geojson"), config)
    with pytest.warns(AuvMissionWarning, match=r"surfacing_overlap_m = 1000 m takes 1\d\d\d s of a dive"):
        greedy_surfacing_result(plan)


def test_plan_no_optimize_holds_a_plan_to_the_area_and_the_replay_margin(
    reference_area: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: ``plan --no-optimize`` took a plan that meets the requirement on its map
    as met, without the area and replay-margin checks a searched plan (and a campaign) is held
    to, so ``--strict`` wrote it. The caveat is asked for (here made to say so) and refused."""
    import auvmission.survey as survey_module

    asked = []

    def caveat(*args: object, **kwargs: object) -> str:
        asked.append(args)
        return "met on its map only"

    monkeypatch.setattr(survey_module, "map_only_caveat", caveat)
    config = tmp_path / "roomy.toml"
    config.write_text(
        "[requirements]\nmax_min_ratio = 0.99\n[optimizer]\ncell_m = [25.0, 2.0]\n"
        "[navigation]\nmax_sigma_m = 1000.0\n"
    )
    out = tmp_path / "out"
    args = ["plan", str(reference_area), "--config", str(config), "--no-optimize", "-o", str(out)]
    result = CliRunner().invoke(main, [*args, "--strict"])
    assert result.exit_code == 1 and "met on its map only; --strict: nothing written" in result.stderr
    assert asked and not out.exists()
    result = CliRunner().invoke(main, [*args, "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["requirement"]["caveat"] == "met on its map only"
