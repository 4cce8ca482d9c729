from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

from auvmission.area import Area, read_area
from auvmission.certainty import certainty_map, prepare
from auvmission.config_file import load_config
from auvmission.optimize import (
    Bounds,
    Candidate,
    Score,
    _mutate,
    offsets_from_widths,
    optimize_plan,
    project_widths,
    width_bounds,
)
from auvmission.pattern import cross_track_extent
from auvmission.plan import initial_plan
from auvmission.surfacing import greedy_surfacings
from cli.main import main


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(0.0, 80.0), min_size=3, max_size=15),
    st.floats(0.0, 1.0),
    st.data(),
)
def test_projection_keeps_total_and_bounds(widths: list[float], where: float, data: st.DataObject) -> None:
    w = np.array(widths)
    lo = np.full(len(w), 5.0)
    hi = np.full(len(w), 60.0)
    lo[0] = lo[-1] = 0.1
    hi[0] = hi[-1] = 30.0
    bounds = Bounds(lo, hi)
    total = lo.sum() + where * (hi.sum() - lo.sum())
    free = np.array(data.draw(st.lists(st.booleans(), min_size=len(w), max_size=len(w))))
    out = project_widths(w, bounds, total, free)
    clipped = np.clip(w, lo, hi)
    if out is None:
        target = total - clipped[~free].sum()
        assert not lo[free].sum() - 1e-9 <= target <= hi[free].sum() + 1e-9
        return
    assert out.sum() == pytest.approx(total, abs=1e-9)
    assert np.all(out >= lo - 1e-9) and np.all(out <= hi + 1e-9)
    assert np.array_equal(out[~free], clipped[~free])


@pytest.mark.parametrize("nadir_gap", [0.0, 2.0], ids=["multibeam", "sidescan"])
@pytest.mark.parametrize("failing", [True, False], ids=["failing", "none-failing"])
def test_mutation_keeps_the_total_width(nadir_gap: float, failing: bool) -> None:
    config = load_config(None).replace("sensor", nadir_gap_m=nadir_gap)
    count = 9
    bounds = width_bounds(count, config)
    total = 0.5 * (bounds.lo.sum() + bounds.hi.sum())
    widths = project_widths(np.full(count + 1, total / (count + 1)), bounds, total, np.ones(count + 1, bool))
    assert widths is not None
    rng = np.random.default_rng(3)
    for step in range(200):
        sub_fail = rng.random(count + 1) * failing
        cand = Candidate(widths, None, Score(0.0, int(failing), 100, 0.99), sub_fail, rng.random(count + 1))  # type: ignore[arg-type]
        trial = _mutate(
            cand,
            bounds,
            total,
            neighbourhood_m=25.0,
            temperature=0.99**step,
            nadir_gap=nadir_gap > 0,
            rng=rng,
        )
        if trial is None:
            continue
        assert trial.sum() == pytest.approx(total, abs=1e-9)
        assert np.all(trial >= bounds.lo - 1e-9) and np.all(trial <= bounds.hi + 1e-9)
        if nadir_gap > 0:
            changed = np.flatnonzero(np.abs(trial - widths) > 1e-9)
            i = changed[0] if len(changed) else None
            # an even (paper) subarea changes only with its two neighbours; odd ones only with odd
            if i is not None and any(changed % 2 == 1):
                odd_paper = changed[changed % 2 == 1]
                assert len(odd_paper) == 1 and set(changed) <= {
                    odd_paper[0] - 1,
                    odd_paper[0],
                    odd_paper[0] + 1,
                }
        widths = trial


def _quick(config_path: Path | None = None, **optimizer: object):
    """A short search for the paper's objective (the certainty tests below)."""
    config = load_config(config_path)
    return config.replace(
        "optimizer", **{"iterations": 40, "cell_m": (25.0, 2.0), "objective": "certainty", **optimizer}
    )


def test_a_certainty_plan_met_on_its_cell_centres_but_not_over_the_area_says_so(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The paper's objective is checked over the area as the time objective's plans are (made to
    fail here): the plan, met on its cell centres, is written with a warning that says so, and
    ``area_min_ratio`` is in the summary."""
    import auvmission.optimize as optimize_module

    monkeypatch.setattr(optimize_module, "area_failing", lambda *args: 0.9)
    config = _quick().replace("requirements", max_min_ratio=0.5)
    base = initial_plan(_concave_area(), config)
    with pytest.warns(UserWarning, match="over the area itself: points drawn in the cells put up to 90.000"):
        result = optimize_plan(base)
    assert result.met and result.summary()["area_min_ratio"] == 0.9
    assert "over the area itself" in result.summary()["caveat"]  # report.json's requirement.caveat


def test_a_certainty_plan_reports_its_area_below_c() -> None:
    """Without a shortfall there is no warning, and the summary gives the area's fraction below C
    (points drawn in the cells, with its sampling margin): near the centres' on this plan."""
    config = _quick().replace("requirements", max_min_ratio=0.5)
    base = initial_plan(_concave_area(), config)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = optimize_plan(base)
    area = result.summary()["area_min_ratio"]
    assert isinstance(area, float) and abs(area - result.certainty.min_ratio) <= 0.01  # 1.7 %, 1.3 %


def _concave_area() -> Area:
    lon0, lat0 = -8.72, 41.2
    ring = [(0, 0), (600, 0), (600, 450), (350, 450), (300, 200), (250, 450), (0, 450)]
    shell = [(lon0 + x / 84000.0, lat0 + y / 111000.0) for x, y in ring]
    island = Point(lon0 + 150 / 84000.0, lat0 + 150 / 111000.0).buffer(0.0004)
    return Polygon(shell, [list(island.exterior.coords)])


# the short sidescan search meets the requirement on its 25 m cells' centres, not over the area
# (0.039 % against 0.324 %: a line's nadir beside the island): the warning says so, rightly
@pytest.mark.filterwarnings("ignore:the plan meets the requirement on its map")
@pytest.mark.parametrize("nadir_gap", [0.0, 2.0], ids=["multibeam", "sidescan"])
def test_optimizer_keeps_total_width_and_transects_inside(nadir_gap: float) -> None:
    config = _quick().replace("sensor", nadir_gap_m=nadir_gap)
    area = _concave_area()
    base = initial_plan(area, config)
    result = optimize_plan(base)
    lo, hi = cross_track_extent(base.area_xy, base.pattern.angle_deg)
    assert result.widths_m.sum() == pytest.approx(hi - lo, abs=1e-6)
    offsets = offsets_from_widths(result.widths_m, lo)
    assert np.allclose(result.plan.pattern.offsets_m, offsets)
    # transects end up to the acceptance radius past the edge they are left at (pattern.finish_m)
    grown = base.area_xy.buffer(config.vehicle.acceptance_radius_m + 1e-3)
    for transect in result.plan.pattern.transects:
        assert grown.contains(Point(transect.start_xy)) and grown.contains(Point(transect.end_xy))
    bounds = width_bounds(len(offsets), config)
    assert np.all(result.widths_m >= bounds.lo - 1e-9) and np.all(result.widths_m <= bounds.hi + 1e-9)
    if nadir_gap:  # each line's partner covers its nadir: pairs within [2 g, reach - g]
        assert np.all(result.widths_m[1:-1:2] <= bounds.hi[1] + 1e-9)


def test_optimizer_improves_on_the_uniform_plan(reference_area: Path, reference_config: Path) -> None:
    """Judged independently of the search's own bookkeeping: the uniform plan with greedy
    surfacings, evaluated on the same cells, has more cells below C than the optimized plan."""
    config = _quick(reference_config, iterations=120)
    base = initial_plan(read_area(reference_area), config)
    result = optimize_plan(base)
    uniform = base.with_surfacings(greedy_surfacings(base))
    before = certainty_map(prepare(uniform.timeline(), base.area_xy, config), config)
    assert result.certainty.workspace.cell_m == before.workspace.cell_m
    assert result.certainty.min_ratio < 0.5 * before.min_ratio
    assert result.evaluations >= 2


def test_same_seed_same_mission_file(reference_area: Path, tmp_path: Path) -> None:
    toml = tmp_path / "quick.toml"
    toml.write_text('[optimizer]\niterations = 30\ncell_m = [25.0, 2.0]\nseed = 7\nobjective = "certainty"\n')
    texts = []
    for run in ("a", "b", "c"):
        seed_toml = toml if run != "c" else tmp_path / "other.toml"
        if run == "c":
            seed_toml.write_text(toml.read_text().replace("seed = 7", "seed = 8"))
        result = CliRunner().invoke(
            main,
            ["plan", str(reference_area), "--config", str(seed_toml), "-o", str(tmp_path / run), "--json"],
        )
        assert result.exit_code == 0, result.output
        texts.append((tmp_path / run / "mission.waypoints").read_text())
    assert texts[0] == texts[1]
    assert texts[0] != texts[2]


def test_strict_exits_1_and_writes_nothing_when_short(reference_area: Path, tmp_path: Path) -> None:
    toml = tmp_path / "hard.toml"
    toml.write_text(
        "[requirements]\ncertainty = 0.999999\nmax_min_ratio = 0.0\n"
        "[optimizer]\niterations = 10\ncell_m = [25.0, 2.0]\nmax_overlap = 0.2\n"
    )
    out = tmp_path / "out"
    strict = CliRunner().invoke(
        main, ["plan", str(reference_area), "--config", str(toml), "-o", str(out), "--strict"]
    )
    assert strict.exit_code == 1
    assert "falls short" in strict.output and "nothing written" in strict.output
    assert not out.exists()
    lenient = CliRunner().invoke(
        main, ["plan", str(reference_area), "--config", str(toml), "-o", str(out), "--json"]
    )
    assert lenient.exit_code == 0, lenient.output
    report = json.loads(lenient.stdout)
    assert report["requirement"]["met"] is False and "0.250%" not in report["requirement"]["shortfall"]
    assert "Warning: the best plan found falls short" in lenient.stderr


@pytest.mark.slow
@pytest.mark.parametrize("observations", ["correlated", "independent"])
def test_reference_reaches_table_2_quality(
    observations: str, reference_area: Path, reference_config: Path, tmp_path: Path
) -> None:
    """The issue's bar: mean >= 99.7 % and MinRatio <= 0.25 % at full resolution, both models."""
    toml = tmp_path / "mission.toml"
    toml.write_text(
        reference_config.read_text()
        .replace('observations = "correlated"', f'observations = "{observations}"')
        .replace('objective = "time"', 'objective = "certainty"')
    )
    result = CliRunner().invoke(
        main, ["plan", str(reference_area), "--config", str(toml), "-o", str(tmp_path / "o"), "--json"]
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["optimizer"]["objective"] == "certainty"
    final = report["certainty"]
    assert final["observations"] == observations
    assert final["cell_m"] == [5.0, 1.0]
    assert final["mean"] >= 0.997 and final["min_ratio"] <= 0.0025
    assert report["optimizer"]["area_min_ratio"] <= 0.0025  # over the area too, not only the centres
    assert report["requirement"]["met"] is True
    assert report["initial"]["min_ratio"] > 0.2  # the uniform plan without surfacings (table 1)
    names = [b["name"] for b in report["baselines"]]
    assert names == ["fix-every-transect", "greedy-uniform"]
    greedy = report["baselines"][1]
    assert greedy["min_ratio"] > final["min_ratio"]
    assert len(report["surfacings"]) == report["fixes"] >= 4
    assert all({"lat", "lon", "fix_time_s"} <= set(s) for s in report["surfacings"])


def test_over_budget_reduces_o_max_until_the_mission_fits(reference_area: Path) -> None:
    """Paper section 4.2: when the budget breaks, O_max is reduced (fewer, wider-spaced lines)."""
    config = _quick().replace("vehicle", endurance_s=6000.0)
    base = initial_plan(read_area(reference_area), config)
    uniform = len(base.pattern.offsets_m)
    result = optimize_plan(base)
    assert len(result.plan.pattern.offsets_m) < uniform
    assert result.plan.timeline().duration_s <= 6000.0
    assert result.transects_added == 0
