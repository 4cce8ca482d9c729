from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.stats import multivariate_normal
from shapely.geometry import box

from auvmission.build import build_mission
from auvmission.bvn import bvn_cdf, bvn_rectangle
from auvmission.certainty import certainty_map, prepare
from auvmission.config import MissionConfig
from auvmission.errors import AuvMissionWarning
from auvmission.items import Mission
from auvmission.projection import Projection
from auvmission.sensor import Lrc
from auvmission.timeline import build_timeline
from cli.main import main


@pytest.mark.parametrize("seed", range(6), ids=lambda s: f"seed{s}")
def test_bvn_against_scipy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    h, k = rng.normal(0, 2, (2, 40))
    rho = rng.uniform(-1, 1, 40)
    rho[:8] = np.sign(rho[:8]) * (1 - 10 ** rng.uniform(-9, -3, 8))
    h[8:12] = 0.0
    ours = bvn_cdf(h, k, rho)
    for a, b, r, v in zip(h, k, rho, ours, strict=True):
        ref = multivariate_normal([0, 0], [[1, r], [r, 1]], allow_singular=True).cdf([a, b])
        assert v == pytest.approx(ref, abs=1e-7)


def test_bvn_degenerate_correlations() -> None:
    assert bvn_cdf(0.3, -0.2, 1.0) == pytest.approx(0.42074029, abs=1e-8)  # Phi(-0.2)
    assert bvn_cdf(0.3, 0.2, -1.0) == pytest.approx(0.1971, abs=1e-4)  # Phi(.3) - Phi(-.2)
    assert bvn_rectangle(-np.inf, np.inf, -1, 1, 0.4) == pytest.approx(0.682689492, abs=1e-9)


def test_pdf_of_y_integrates_to_one_and_matches_histogram() -> None:
    from scipy.integrate import quad

    lrc = Lrc("inverse-cube", max_range_m=50.0, nadir_gap_m=2.0, c_m2=2072.33)
    mu, sigma = 35.0, 5.0
    # integrate in pieces: the density piles up near y = 1 (short ranges); below 10 m
    # (y > 1 - 1e-9, mass 3e-7 here) it is beyond double precision
    knots = lrc(np.array([50.0, 40.0, 30.0, 25.0, 20.0, 15.0, 12.0, 10.0]))
    mass = sum(
        quad(lambda v: float(lrc.detection_pdf(v, mu, sigma)), a, b, limit=400)[0]
        for a, b in itertools.pairwise(knots)
    )
    total = mass + lrc.detection_atom_zero(mu, sigma)
    assert total == pytest.approx(1.0, abs=1e-5)
    rng = np.random.default_rng(0)
    samples = lrc(rng.normal(mu, sigma, 400_000))
    counts, edges = np.histogram(samples[samples > 0], bins=20, range=(lrc(50.0), lrc(20.0)))
    density = counts / len(samples) / np.diff(edges)
    centres = (edges[:-1] + edges[1:]) / 2
    expected = np.array(
        [
            np.trapezoid(lrc.detection_pdf(np.linspace(a, b, 2001), mu, sigma), np.linspace(a, b, 2001))
            / (b - a)
            for a, b in itertools.pairwise(edges)
        ]
    )
    assert np.allclose(density, expected, rtol=0.05, atol=0.02), (centres, density, expected)


def test_cdf_matches_samples_for_each_lrc() -> None:
    rng = np.random.default_rng(1)
    for lrc in (
        Lrc("inverse-cube", 50, 0, 2072.33),
        Lrc("definite-range", 40, 3),
        Lrc("table", 60, 0, 0, (0, 10, 20, 40, 60), (1, 1, 0.95, 0.5, 0)),
    ):
        r = rng.normal(20, 10, 200_000)
        for y in (0.3, 0.9):
            empirical = (lrc(r) <= y).mean()
            assert float(lrc.detection_cdf(y, 20, 10)) == pytest.approx(empirical, abs=4e-3)


# --- maps on synthetic missions -----------------------------------------------------------

PROJ = Projection.from_crs("EPSG:32629")
ORIGIN = (500_000.0, 4_560_000.0)


def _mission(
    lines_x: list[float], *, surf_before: set[int] = frozenset(), length: float = 300.0, speed: float = 2.0
) -> tuple[Mission, object]:
    """Transects north-south at easting offsets, alternating, optional fixes before some."""
    xs, ys, starts = [], [], []
    for k, x in enumerate(lines_x):
        y0, y1 = (0.0, length) if k % 2 == 0 else (length, 0.0)
        starts.append(len(xs))
        xs += [x, x]
        ys += [y0, y1]
    lon, lat = PROJ.to_lonlat(np.array(xs) + ORIGIN[0], np.array(ys) + ORIGIN[1])
    surf = {starts[k] - 1 for k in surf_before}
    mission = build_mission(
        lat,
        lon,
        np.full(len(xs), 20.0),
        surf,
        speed_mps=speed,
        profile="ardusub",
        wait_s=60.0,
        acceptance_m=2.0,
    )
    area = box(ORIGIN[0] + min(lines_x) - 20, ORIGIN[1], ORIGIN[0] + max(lines_x) + 20, ORIGIN[1] + length)
    return mission, area


def _config(**nav) -> MissionConfig:
    cfg = MissionConfig()
    cfg = cfg.replace("optimizer", cell_m=(20.0, 2.0))
    cfg = cfg.replace("vehicle", speed_mps=2.0, surface_wait_s=60.0)
    cfg = cfg.replace("sensor", nadir_gap_m=nav.pop("gap", 0.0), max_range_m=50.0)
    return cfg.replace("navigation", **nav)


def _maps(mission, area, cfg, samples=6000):
    tl = build_timeline(mission, PROJ, cfg.vehicle)
    ev = prepare(tl, area, cfg)
    out = {
        m: certainty_map(ev, cfg, observations=m, samples=samples, seed=3)
        for m in ("independent", "correlated", "monte-carlo")
    }
    return out, tl


CASES = {
    "bias": dict(fix_sigma_m=0.5, drift_sigma_mps=0.02),
    "fix-only": dict(fix_sigma_m=6.0, drift_sigma_mps=0.0),
    "random-walk": dict(fix_sigma_m=1.0, drift_sigma_mps=0.005, random_walk_m2ps=0.05),
    "nadir-gap": dict(fix_sigma_m=1.0, drift_sigma_mps=0.015, gap=4.0),
    "lbl": dict(model="lbl", lbl_sigma_m=8.0, correlation_time_s=300.0),
}


@pytest.mark.parametrize("case", sorted(CASES), ids=str)
def test_correlated_matches_monte_carlo(case: str) -> None:
    mission, area = _mission([0.0, 40.0, 75.0, 120.0])
    maps, _ = _maps(mission, area, _config(**dict(CASES[case])))
    exact, mc = maps["correlated"], maps["monte-carlo"]
    se = np.sqrt(np.maximum(mc.probability * (1 - mc.probability), 1e-4) / 6000)
    err = np.abs(exact.probability - mc.probability) - exact.error_bound
    assert np.all(err <= 5 * se + 1e-3)
    assert abs(exact.mean - mc.mean) <= 3 * np.sqrt(0.25 / 6000) + 1e-3


def test_correlated_equals_independent_across_dives() -> None:
    mission, area = _mission([0.0, 40.0, 80.0], surf_before={1, 2})
    maps, tl = _maps(mission, area, _config(fix_sigma_m=0.5, drift_sigma_mps=0.03))
    assert len(tl.fix_time_s) == 3
    assert np.allclose(maps["correlated"].probability, maps["independent"].probability, atol=1e-12)


def test_independence_is_pessimistic_for_a_common_bias() -> None:
    mission, area = _mission([0.0, 45.0, 90.0, 135.0], length=600.0)
    maps, _ = _maps(mission, area, _config(fix_sigma_m=0.5, drift_sigma_mps=0.02))
    assert maps["correlated"].mean > maps["independent"].mean + 0.01


def test_zero_sigma_is_the_cookie_cutter_geometry() -> None:
    mission, area = _mission([0.0, 70.0])
    cfg = _config(fix_sigma_m=0.0, drift_sigma_mps=0.0)
    maps, tl = _maps(mission, area, cfg, samples=10)
    reach = Lrc.from_config(cfg.sensor).reach_m(cfg.requirements.dmin)
    ev = prepare(tl, area, cfg)
    x = ev.workspace.xy[:, 0] - ORIGIN[0]
    expected = (np.abs(x) <= reach) | (np.abs(x - 70.0) <= reach)
    for m in maps.values():
        assert np.array_equal(m.probability > 0.5, expected)
        assert np.all((m.probability < 1e-9) | (m.probability > 1 - 1e-9))


def test_a_map_past_the_look_budget_is_coarsened_with_a_warning(monkeypatch: pytest.MonkeyPatch) -> None:
    import auvmission.certainty as certainty
    from auvmission.errors import AuvMissionWarning

    mission, area = _mission([0.0, 40.0, 80.0])
    cfg = _config(fix_sigma_m=1.0, drift_sigma_mps=0.05)
    tl = build_timeline(mission, PROJ, cfg.vehicle)
    full = prepare(tl, area, cfg)
    monkeypatch.setattr(certainty, "MAX_LOOKS", len(full.looks) // 4)
    with pytest.warns(AuvMissionWarning, match="evaluated at"):
        coarse = prepare(tl, area, cfg)
    assert len(coarse.looks) <= len(full.looks) // 2
    assert coarse.workspace.cell_m[0] > full.workspace.cell_m[0]
    m_full, m_coarse = certainty_map(full, cfg), certainty_map(coarse, cfg)
    assert m_coarse.mean == pytest.approx(m_full.mean, abs=0.02)
    # found by an audit: small cells were blamed on the position error; its cause is said
    calm = _config(fix_sigma_m=0.5, drift_sigma_mps=0.0005)
    tl = build_timeline(mission, PROJ, calm.vehicle)
    monkeypatch.setattr(certainty, "MAX_LOOKS", 10**9)
    few = len(prepare(tl, area, calm).looks)
    monkeypatch.setattr(certainty, "MAX_LOOKS", few // 4)
    with pytest.warns(AuvMissionWarning, match=r"^the cells are too small for the area and its legs"):
        prepare(tl, area, calm)
    far = _config(fix_sigma_m=1.0, drift_sigma_mps=0.5)
    tl = build_timeline(mission, PROJ, far.vehicle)
    with pytest.warns(
        AuvMissionWarning, match=r"^this mission's position error lets every leg see cells far"
    ):
        prepare(tl, area, far)


@pytest.mark.slow
@pytest.mark.parametrize(
    "navigation",
    [
        {"drift_sigma_mps": 0.0, "random_walk_m2ps": 500.0},  # sigma 1.2 km at the end
        {"model": "lbl", "lbl_sigma_m": 1000.0, "correlation_time_s": 600.0},
    ],
    ids=["random-walk-km", "lbl-km"],
)
def test_correlated_bound_holds_against_replay_with_sigma_in_kilometres(
    navigation: dict, reference_area, reference_config
) -> None:
    """The uniform reference plan without surfacings, with errors of kilometres: the pairwise
    bound alone would be 12-21 % wide (the map said 10.7 % where replay finds 27 %); the cells it
    leaves loose are estimated by Monte Carlo, and the map's mean lies within its stated mean
    bound (plus the replay's own noise) of the replay's mean."""
    from auvmission.area import read_area
    from auvmission.config_file import load_config
    from auvmission.plan import initial_plan
    from auvmission.replay import replay_mission

    cfg = load_config(reference_config).replace("optimizer", cell_m=(25.0, 5.0))
    cfg = cfg.replace("navigation", max_sigma_m=10_000.0, **navigation)  # no surfacing
    area = read_area(reference_area)
    mission = initial_plan(area, cfg).mission()
    replay = replay_mission(mission, area, cfg, runs=3000, seed=11, workers=1)
    with pytest.warns(AuvMissionWarning, match="estimated by Monte Carlo"):
        cmap = certainty_map(replay.evaluation, cfg, observations="correlated")
    assert cmap.monte_carlo_cells > 0 and cmap.error_bound.max() < 0.05
    noise = 4.0 * replay.detected_fraction.std() / np.sqrt(replay.runs)  # runs are independent
    assert abs(cmap.mean - replay.mean) <= cmap.error_bound.mean() + noise
    assert abs(cmap.mean - replay.mean) < 0.02  # and the bound is worth stating
    below = replay.probability - cmap.probability
    stderr = np.sqrt((replay.probability * (1 - replay.probability) + 1 / replay.runs) / replay.runs)
    assert np.mean(np.abs(below) > cmap.error_bound + 4 * stderr) < 0.01


def test_evaluating_a_mission_over_an_area_it_never_sees_says_so() -> None:
    """Found by an audit: a mission evaluated over an area far away gave a table of 0 % and
    spacings of -6,935 km without a word."""
    from auvmission.area import area_from_rings, read_area
    from auvmission.certainty import evaluate_mission
    from auvmission.config_file import load_config
    from auvmission.formats import read_mission

    root = Path(__file__).resolve().parent.parent
    mission = read_mission(root / "samples" / "reference-plan" / "mission.waypoints")
    config = load_config(root / "samples" / "reference" / "mission.toml")
    lon0, lat0, _, _ = read_area(root / "samples" / "reference" / "area.geojson").bounds
    far = area_from_rings([([(lon0 + 0.1, lat0), (lon0 + 0.105, lat0), (lon0 + 0.105, lat0 + 0.004)], [])])
    with pytest.warns(AuvMissionWarning, match=r"look at none of the area's cells .* m from the area"):
        cmap, _, _ = evaluate_mission(mission, far, config)
    assert cmap.mean == 0.0
    # and the subareas are the area's own: no line of the far mission parts them
    (whole,) = cmap.subareas()
    lo, hi = cmap.workspace.v_extent_m
    assert whole["spacing_m"] == pytest.approx(hi - lo) and whole["cells"] == len(cmap.probability)


def test_a_mission_on_another_continent_is_said_to_be_as_far_as_it_is() -> None:
    """Found by an audit: the distance was taken in the area's UTM zone, meaningless so far away
    (22,676 km for a mission in Fiji over an area off Portugal, 17,000 km apart: more than half
    the Earth's circumference)."""
    from auvmission.area import read_area
    from auvmission.certainty import evaluate_mission
    from auvmission.config_file import load_config
    from auvmission.items import Mission, MissionItem, great_circle_m

    root = Path(__file__).resolve().parent.parent
    area = read_area(root / "samples" / "reference" / "area.geojson")
    config = load_config(root / "samples" / "reference" / "mission.toml")
    legs = tuple(MissionItem(16, 3, -17.0, 178.0 + k * 0.003, -10.0) for k in range(3))
    mission = Mission(MissionItem(16, 0, -17.0, 178.0, 0.0), legs)
    with pytest.warns(AuvMissionWarning, match=r"look at none") as caught:
        evaluate_mission(mission, area, config)
    said_m = float(str(caught[0].message).split("is ")[1].split(" m from")[0].replace(",", ""))
    centre = area.representative_point()
    true_m = min(great_circle_m(centre.y, centre.x, it.lat_deg, it.lon_deg) for it in legs)
    assert said_m == pytest.approx(true_m, rel=0.01)


def test_a_subarea_without_cells_says_so_in_the_table() -> None:
    """Found by an audit: a campaign's seam strip narrower than a cell printed 0.000 % and read as
    a hole in the coverage; it has no cells to say anything of."""
    from types import SimpleNamespace

    import numpy as np

    from auvmission.certainty import table_text

    rows = [
        {"index": 1, "mean": 0.999, "min_ratio": 0.0, "spacing_m": 40.0, "cells": 12},
        {"index": 2, "mean": 0.0, "min_ratio": 0.0, "spacing_m": 0.4, "cells": 0},
    ]
    cmap = SimpleNamespace(
        observations="correlated",
        probability=np.full(12, 0.999),
        workspace=SimpleNamespace(cell_m=(5.0, 1.0)),
        mean=0.999,
        min_ratio=0.0,
        uncovered_ratio=0.0,
        certainty=0.9975,
        error_bound=np.zeros(12),
        subareas=lambda: rows,
    )
    lines = table_text(cmap).splitlines()  # type: ignore[arg-type]
    assert lines[3].split()[:2] == ["1", "99.900"]
    assert lines[4].split() == ["2", "no", "cells", "0.400"]


@pytest.mark.parametrize("angle", [0.0, 180.0])
def test_evaluate_of_a_plan_at_a_fixed_angle_has_the_plans_cells(tmp_path: Path, angle: float) -> None:
    """Found by an audit: at 65 N (the grid 1 degree off true north) a plan with angle_deg = 0
    laid its cells one way and ``evaluate`` of its file, taking the legs' heading of 179.99999
    degrees, the other: other cells (25,264 against 25,271 here), another MinRatio, its subareas
    in reverse order. The map of a planned mission now has the plan's own cells."""
    east, north = 1.0 / (111320 * np.cos(np.radians(65.0))), 1.0 / 110540
    corners = [(0, 0), (400, 0), (400, 200), (150, 200), (150, 500), (0, 500), (0, 0)]
    ring = [[10.3 + x * east, 65.0 + y * north] for x, y in corners]
    area = tmp_path / "l.geojson"
    area.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
    reference = Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml"
    cfg = tmp_path / "m.toml"
    cfg.write_text(reference.read_text().replace('angle_deg = "auto"', f"angle_deg = {angle}"))
    _evaluate_has_the_plans_map(area, cfg, tmp_path / "out", ("mission.waypoints", "mission.plan"))


def _evaluate_has_the_plans_map(
    area: Path, cfg: Path, out: Path, names: tuple[str, ...], *, mean_abs: float = 1e-9
) -> None:
    """``plan --no-optimize`` of the area, then ``evaluate`` of each of its files ``names``: the
    same cells, MinRatio, mean (to ``mean_abs``: the files round positions) and subareas as the
    plan's map."""
    runner = CliRunner()
    planned = runner.invoke(
        main, ["plan", str(area), "--config", str(cfg), "--no-optimize", "-o", str(out), "--json"]
    )
    assert planned.exit_code == 0, planned.output
    report = json.loads(planned.stdout)["certainty"]
    for name in names:
        args = ["evaluate", str(out / name), "--area", str(area), "--config", str(cfg), "--json"]
        result = runner.invoke(main, args)
        assert result.exit_code == 0, result.output
        found = json.loads(result.stdout)
        assert found["cells"] == report["cells"]
        assert found["min_ratio"] == pytest.approx(report["min_ratio"], abs=1e-12)
        assert found["mean"] == pytest.approx(report["mean"], abs=mean_abs)
        assert [s["mean"] for s in found["subareas"]] == pytest.approx(
            [s["mean"] for s in report["subareas"]]
        )


def test_evaluate_of_a_plan_over_a_strip_narrower_than_its_spacing_has_the_plans_cells(
    tmp_path: Path,
) -> None:
    """Found by an audit: over a 600 m x 20 m strip planned across it (angle_deg = 0, 25 m
    spacing) the turns between the 20 m transects are longer than they are; ``evaluate`` of the
    plan's own file laid its map along the turns (85 degrees), with the turns as its sonar legs:
    2,416 cells and 10.6 % below C against the plan's 2,404 and 8.2 %, and the replay failed."""
    from metric_area import narrow_strip_files

    area, cfg = narrow_strip_files(tmp_path)
    _evaluate_has_the_plans_map(area, cfg, tmp_path / "out", ("mission.waypoints",), mean_abs=1e-8)


def test_legs_nearly_along_the_lines_that_parallel_leaves_out_are_said() -> None:
    """Found by an audit: a zigzag whose six legs all lie within 6 degrees of north lost half of
    them to the parallel window round one heading (mean 84 % against 97 % with "all") without a
    word. Such legs, 10 to 20 degrees off the lines, are now said; a lawnmower's turns are not."""
    import warnings

    from auvmission.certainty import evaluate_mission
    from auvmission.config_file import load_config
    from auvmission.formats import read_mission

    xs = np.array([0.0, 30.0, 0.0, 30.0, 0.0, 30.0, 0.0]) + ORIGIN[0]
    ys = np.arange(7) * 300.0 + ORIGIN[1]
    lon, lat = PROJ.to_lonlat(xs, ys)
    zigzag = build_mission(
        lat, lon, np.full(7, 20.0), set(), speed_mps=2.0, profile="ardusub", wait_s=60.0, acceptance_m=2.0
    )
    area = PROJ.unproject(box(ORIGIN[0] - 40, ORIGIN[1], ORIGIN[0] + 70, ORIGIN[1] + 1800))
    config = _config(drift_sigma_mps=0.005)
    with pytest.warns(
        AuvMissionWarning, match=r"run 10 to 20 degrees off the lines' direction .* sonar_legs = \"all\""
    ):
        evaluate_mission(zigzag, area, config)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        evaluate_mission(zigzag, area, config, sonar_mode="all")
        root = Path(__file__).resolve().parent.parent / "samples"
        reference = read_mission(root / "reference-plan" / "mission.waypoints")
        from auvmission.area import read_area

        evaluate_mission(
            reference,
            read_area(root / "reference" / "area.geojson"),
            load_config(root / "reference" / "mission.toml"),
        )
    assert not [w for w in caught if "degrees off the lines" in str(w.message)]


def test_a_monte_carlo_map_never_states_a_zero_error() -> None:
    """Found by an audit: ``observations = "monte-carlo"`` with one sample stated a largest error of
    0 (each cell's estimate is 0 or 1, its binomial standard error 0) and read as an exact map."""
    mission, area_xy = _mission([0.0, 40.0, 80.0])
    config = _config(drift_sigma_mps=0.01)
    evaluation = prepare(build_timeline(mission, PROJ, config.vehicle), area_xy, config)
    for samples in (1, 50):
        cmap = certainty_map(evaluation, config, observations="monte-carlo", samples=samples)
        assert cmap.error_bound.min() >= 1.0 / samples - 1e-12
        assert cmap.to_dict()["max_error_bound"] > 0.0
