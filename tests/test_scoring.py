from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from auvmission.area import read_area
from auvmission.certainty import certainty_map, look_radius_m, prepare
from auvmission.config_file import load_config
from auvmission.optimize import offsets_from_widths
from auvmission.pattern import cross_track_extent, lawnmower, to_track_frame
from auvmission.plan import Plan, initial_plan
from auvmission.route import make_route, route_timeline
from auvmission.scoring import DiveScorer, SearchScorer, line_gap_cells
from auvmission.setting import EvaluationSetting
from auvmission.timeline import Timeline
from auvmission.timeline_queries import sonar_legs
from auvmission.workspace import make_workspace


@pytest.mark.parametrize("observations", ["correlated", "independent"])
def test_incremental_scoring_equals_a_full_evaluation(
    observations: str, reference_area: Path, reference_config: Path
) -> None:
    """Random candidates (spacings and surfacings anywhere on the path), scored one after the
    other by one scorer that reuses unchanged dives, give the full evaluation's map to 1e-9."""
    config = load_config(reference_config).replace("requirements", observations=observations)
    base = initial_plan(read_area(reference_area), config)
    angle = base.pattern.angle_deg
    ws = make_workspace(base.area_xy, angle, (25.0, 2.0))
    scorer = DiveScorer(ws, EvaluationSetting.from_config(config), search_sigmas=4.0, quad_nodes=16)
    lo, hi = cross_track_extent(base.area_xy, angle)
    rng = np.random.default_rng(11)
    plan = base
    reused = 0
    for step in range(12):
        if step % 4 == 0:  # new spacings: every dive changes
            widths = rng.uniform(0.6, 1.4, 11)
            widths = widths / widths.sum() * (hi - lo)
            pattern = lawnmower(base.area_xy, angle, offsets_from_widths(widths, lo))
            plan = base.with_pattern(pattern)
            fixes = np.sort(rng.uniform(0.5, len(pattern.path_xy) - 1.5, rng.integers(2, 7)))
        else:  # move one surfacing along the path: only the dives either side change
            k = int(rng.integers(len(fixes)))
            low = fixes[k - 1] if k else 0.2
            high = fixes[k + 1] if k + 1 < len(fixes) else len(plan.pattern.path_xy) - 1.2
            fixes[k] = rng.uniform(low, high)
        candidate = plan.with_surfacings(tuple(fixes.tolist()))
        timeline = candidate.timeline()
        scored = scorer.score(timeline)
        full = certainty_map(
            prepare(timeline, base.area_xy, config, workspace=ws, search_sigmas=4.0), config, quad_nodes=16
        )
        np.testing.assert_allclose(scored.probability, full.probability, rtol=0, atol=1e-9)
        reused += scored.dives - scored.rescored
    assert reused > 0  # the moves of one surfacing did reuse dives
    assert scorer.rescored_dives < scorer.scored_dives


def test_the_setting_resolves_the_mission_file(reference_config: Path) -> None:
    config = load_config(reference_config)
    setting = EvaluationSetting.from_config(config)
    assert setting.reach_m == pytest.approx(30.0, abs=0.01)
    assert setting.intervals == ((-setting.reach_m, setting.reach_m),)
    assert setting.cell_m == (5.0, 1.0) and setting.sonar_legs == "parallel"
    assert float(setting.model.sigma(0.0)) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="observations"):
        EvaluationSetting.from_config(config, observations="guess")


def _strip_left(base: Plan, surfacings: tuple[float, ...]) -> Timeline:
    """The plan's pattern with surfacings whose waypoints are written at the split points (no
    approach point, ``route.approach_points``): the vehicle leaves each line its acceptance radius
    before the split, so a strip of the line is seen by no leg of it, as a line's end on a no-go
    hole is. Gap cells of the search map to score."""
    route = make_route(base.pattern, base.vertex_depths_m(), surfacings, approach_m=0.0)
    return route_timeline(route, base.config.vehicle)


def _reference(reference_area: Path, reference_config: Path, observations: str = "correlated"):
    config = load_config(reference_config).replace("requirements", observations=observations)
    base = initial_plan(read_area(reference_area), config)
    angle = base.pattern.angle_deg
    fine = make_workspace(base.area_xy, angle, config.optimizer.cell_m)
    coarse = make_workspace(base.area_xy, angle, (25.0, config.optimizer.cell_m[1]))
    return (
        config,
        base,
        SearchScorer(coarse, fine, EvaluationSetting.from_config(config), search_sigmas=4.0, quad_nodes=16),
    )


@pytest.mark.parametrize("observations", ["correlated", "independent"])
def test_the_search_map_scores_its_gap_cells_as_the_full_map(
    observations: str, reference_area: Path, reference_config: Path
) -> None:
    """Surfacings inside the lines that leave strips of them unseen (:func:`_strip_left`): the
    cells the search map scores exactly (the ends of the lines, then the gap cells) have the
    full-resolution map's P (same search radius and quadrature) to 1e-9, and the search map
    stands for every full-resolution cell once."""
    config, base, scorer = _reference(reference_area, reference_config, observations)
    rng = np.random.default_rng(5)
    n = len(base.pattern.path_xy)
    gaps = 0
    for _ in range(4):
        fixes = np.sort(rng.uniform(0.5, n - 1.5, 5))
        timeline = _strip_left(base, tuple(fixes.tolist()))
        scored = scorer.score(timeline)
        full = certainty_map(
            prepare(timeline, base.area_xy, config, workspace=scorer.fine, search_sigmas=4.0),
            config,
            quad_nodes=16,
        )
        coarse = scorer.coarse.cells
        assert scored.cells == pytest.approx(scorer.fine.cells, abs=1e-9)
        assert np.all(scored.weight >= 0)
        cells = line_gap_cells(
            scorer.fine,
            timeline,
            sonar_legs(timeline, "parallel"),
            look_radius_m(timeline, scorer.setting, 4.0),
            beyond_m=25.0,
        )
        cells = np.setdiff1d(cells, scorer.edge)
        assert scored.gap_cells == len(cells) and scored.exact_cells == len(scorer.edge) + len(cells)
        exact = np.concatenate([scorer.edge, cells])
        np.testing.assert_allclose(scored.probability[coarse:], full.probability[exact], rtol=0, atol=1e-9)
        gaps += len(cells)
    assert gaps > 0


def test_the_ends_of_the_lines_are_scored_exactly(reference_area: Path, reference_config: Path) -> None:
    """The reference box: the five full-resolution rows (5 m) at each end of the 500 m lines are
    within one search cell (25 m) of the edge, and no other cell is."""
    _, _, scorer = _reference(reference_area, reference_config)
    i = scorer.fine.ij[0]
    rows = np.unique(i[scorer.edge])
    np.testing.assert_array_equal(rows, [0, 1, 2, 3, 4, 95, 96, 97, 98, 99])
    assert len(scorer.edge) == 10 * int((i == 0).sum())
    assert scorer.weight.sum() + len(scorer.edge) == scorer.fine.cells


@pytest.mark.parametrize(("past_centre_m", "in_strip"), [(1.0, True), (3.5, False)], ids=["on", "off"])
def test_a_row_of_cell_centres_in_the_strip_a_surfacing_leaves_is_a_gap(
    past_centre_m: float, in_strip: bool, reference_area: Path, reference_config: Path
) -> None:
    """A surfacing inside a transect written at the split point (:func:`_strip_left`): the vehicle
    reaches it within its acceptance radius (2 m), so a strip of the line before the split is seen
    by no leg of that line. A row of full-resolution cell centres inside the strip is scored
    exactly (and the cell on the line, seen by the neighbours only, fails); a strip between two
    rows of centres leaves no gap. The plan writes the waypoint 2 m beyond the split instead,
    and leaves no strip there at all."""
    _, base, scorer = _reference(reference_area, reference_config)
    fine = scorer.fine
    path_uv = to_track_frame(base.pattern.path_xy, fine.angle_deg)
    leg = next(v for v in range(len(path_uv) - 1) if abs(path_uv[v + 1, 0] - path_uv[v, 0]) > 100)
    (ua, va), (ub, _) = path_uv[leg], path_uv[leg + 1]
    heading = np.sign(ub - ua)
    du = fine.cell_m[0]
    row = int((ua + (ub - ua) / 2 - fine.origin_uv[0]) / du)
    centre = fine.origin_uv[0] + (row + 0.5) * du
    split = leg + (centre + heading * past_centre_m - ua) / (ub - ua)
    i = fine.ij[0]
    on_line = np.flatnonzero((i == row) & (np.abs(fine.v_m - va) <= fine.cell_m[1] / 2))

    def gap_cells(timeline: Timeline) -> NDArray[np.int64]:
        cells = line_gap_cells(
            fine,
            timeline,
            sonar_legs(timeline, "parallel"),
            look_radius_m(timeline, scorer.setting, 4.0),
            beyond_m=25.0,
        )
        return np.setdiff1d(cells, scorer.edge)

    timeline = _strip_left(base, (float(split),))
    scored = scorer.score(timeline)
    gap = scored.probability[scorer.coarse.cells + len(scorer.edge) :]
    cells = gap_cells(timeline)
    assert (on_line[0] in cells) is in_strip
    if in_strip:
        assert gap[np.searchsorted(cells, on_line[0])] < scorer.setting.certainty
    assert on_line[0] not in gap_cells(base.with_surfacings((float(split),)).timeline())


def test_a_full_dive_cache_is_emptied_without_losing_the_timeline_being_scored(
    reference_area: Path, reference_config: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """When the cache is full it is emptied; the dives of the timeline being scored that were
    in it are scored again (they were looked up after the emptying: a KeyError on long searches)."""
    import auvmission.scoring as scoring

    config = load_config(reference_config)
    base = initial_plan(read_area(reference_area), config)
    ws = make_workspace(base.area_xy, base.pattern.angle_deg, (25.0, 2.0))
    scorer = DiveScorer(ws, EvaluationSetting.from_config(config), search_sigmas=4.0, quad_nodes=16)
    n = len(base.pattern.path_xy)
    first = base.with_surfacings((n / 4, n / 2, 3 * n / 4)).timeline()
    moved = base.with_surfacings((n / 4, n / 2, 3 * n / 4 + 0.5)).timeline()  # the last fix moved
    whole = scorer.score(moved).probability
    fresh = DiveScorer(ws, EvaluationSetting.from_config(config), search_sigmas=4.0, quad_nodes=16)
    fresh.score(first)
    monkeypatch.setattr(scoring, "MAX_CACHED_DIVES", len(fresh._cache))
    scored = fresh.score(moved)  # a new dive passes the limit: emptied, then all 4 scored
    assert scored.rescored == scored.dives == 4
    np.testing.assert_array_equal(scored.probability, whole)


def test_the_dive_cache_holds_at_most_its_bytes_and_scores_the_same(
    reference_area: Path, reference_config: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: the cache was bounded by its count of dives only, and a dive's cells
    grow with the area (a 0.5 km2 plan's search held 1.9 GB). Bounded by bytes too, it is
    emptied before it holds more than the bound and one timeline's dives, and scores the same."""
    import auvmission.scoring as scoring

    config = load_config(reference_config)
    base = initial_plan(read_area(reference_area), config)
    ws = make_workspace(base.area_xy, base.pattern.angle_deg, (25.0, 2.0))
    setting = EvaluationSetting.from_config(config)
    n = len(base.pattern.path_xy)
    timelines = [base.with_surfacings((n / 4 + k, n / 2, 3 * n / 4 - k)).timeline() for k in range(6)]
    roomy = DiveScorer(ws, setting, search_sigmas=4.0, quad_nodes=16)
    expected = [roomy.score(t).probability for t in timelines]
    one = max(p.cells.nbytes + p.log_miss.nbytes for p in roomy._cache.values())
    monkeypatch.setattr(scoring, "MAX_CACHED_BYTES", 3 * one)
    tight = DiveScorer(ws, setting, search_sigmas=4.0, quad_nodes=16)
    for t, want in zip(timelines, expected, strict=True):
        np.testing.assert_array_equal(tight.score(t).probability, want)
        held = sum(p.cells.nbytes + p.log_miss.nbytes for p in tight._cache.values())
        assert held <= 3 * one + 4 * one  # the bound, and one timeline's four dives
    assert tight.rescored_dives > roomy.rescored_dives  # it was emptied
