from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from click.testing import CliRunner
from scipy.special import ndtr, ndtri
from shapely.geometry import LineString, box

from auvmission.calibration import binomial_mad
from auvmission.config import MissionConfig
from auvmission.formats import parse_waypoints
from auvmission.projection import Projection
from auvmission.replay import replay_timeline
from auvmission.sensor import Lrc
from auvmission.timeline import build_timeline
from cli.main import main

PROJ = Projection.from_crs("EPSG:32629")
ORIGIN = (500_000.0, 4_560_000.0)
SPEED, VS, DEPTH, ACCEPT = 2.0, 0.5, 20.0, 2.0


def _wpl(legs: list[tuple[float, float] | str]) -> str:
    """A QGC WPL 110 file typed line by line (not by our writer): home at the first point, a
    speed command, then waypoints at DEPTH; "surface" inserts NAV_LAND + a 60 s loiter."""
    points = [p for p in legs if not isinstance(p, str)]
    lon, lat = PROJ.to_lonlat(
        np.array([p[0] for p in points]) + ORIGIN[0], np.array([p[1] for p in points]) + ORIGIN[1]
    )
    lines = ["QGC WPL 110"]
    lines.append(f"0\t1\t0\t16\t0\t0\t0\t0\t{lat[0]:.9f}\t{lon[0]:.9f}\t0\t1")
    lines.append("1\t0\t2\t178\t1\t2.0\t-1\t0\t0\t0\t0\t1")
    seq, k = 2, 0
    for leg in legs:
        if leg == "surface":
            la, lo = lat[k - 1], lon[k - 1]
            lines.append(f"{seq}\t0\t3\t21\t0\t0\t0\t0\t{la:.9f}\t{lo:.9f}\t0\t1")
            lines.append(f"{seq + 1}\t0\t3\t19\t60\t0\t0\t0\t{la:.9f}\t{lo:.9f}\t0\t1")
            seq += 2
            continue
        lines.append(f"{seq}\t0\t3\t16\t0\t{ACCEPT}\t0\t0\t{lat[k]:.9f}\t{lon[k]:.9f}\t{-DEPTH}\t1")
        seq, k = seq + 1, k + 1
    return "\n".join(lines) + "\n"


def _config(**nav: float) -> MissionConfig:
    cfg = MissionConfig()
    cfg = cfg.replace("optimizer", cell_m=(10.0, 1.0))
    cfg = cfg.replace("vehicle", speed_mps=SPEED, vertical_speed_mps=VS, surface_wait_s=60.0)
    cfg = cfg.replace("sensor", nadir_gap_m=0.0, max_range_m=50.0)
    return cfg.replace("navigation", **nav)


def _replay(text: str, area, cfg: MissionConfig, runs: int, **kw):
    timeline = build_timeline(parse_waypoints(text), PROJ, cfg.vehicle)
    return replay_timeline(timeline, area, cfg, runs=runs, seed=11, **kw), timeline


def _reach(cfg: MissionConfig) -> float:
    return Lrc.from_config(cfg.sensor).reach_m(cfg.requirements.dmin)


def test_zero_error_reproduces_the_nominal_swaths_exactly() -> None:
    """With no navigation error every run sees exactly the cells within reach of a sonar leg."""
    legs = [(0.0, 0.0), (0.0, 400.0), (70.0, 400.0), (70.0, 0.0)]
    cfg = _config(fix_sigma_m=0.0, drift_sigma_mps=0.0)
    area = box(ORIGIN[0] - 60, ORIGIN[1], ORIGIN[0] + 130, ORIGIN[1] + 400)
    result, timeline = _replay(_wpl(legs), area, cfg, runs=5)
    reach = _reach(cfg)
    # the swaths, straight from the timeline's parallel legs with shapely (flat caps)
    sonar = np.abs(timeline.xy1[:, 0] - timeline.xy0[:, 0]) < 1e-3
    sonar &= np.abs(timeline.xy1[:, 1] - timeline.xy0[:, 1]) > 1.0
    swaths = shapely.union_all(
        [
            LineString([a, b]).buffer(reach, cap_style="flat")
            for a, b in zip(timeline.xy0[sonar], timeline.xy1[sonar], strict=True)
        ]
    )
    xy = result.evaluation.workspace.xy
    expected = shapely.contains_xy(swaths, xy[:, 0], xy[:, 1])
    assert set(np.unique(result.probability)) <= {0.0, 1.0}
    assert np.array_equal(result.probability == 1.0, expected)
    assert np.all(result.detected_fraction == expected.mean())


def _union_mass(intervals: list[tuple[float, float]], sigma: np.ndarray) -> np.ndarray:
    """P(B in union of intervals) for B ~ N(0, sigma^2), intervals per cell (vectorised)."""
    lo = np.stack([a for a, _ in intervals], -1)
    hi = np.stack([b for _, b in intervals], -1)
    order = np.argsort(lo, axis=1)
    lo, hi = np.take_along_axis(lo, order, 1), np.take_along_axis(hi, order, 1)
    reach = np.maximum.accumulate(hi, axis=1)
    start = np.maximum(lo, np.concatenate([np.full((len(lo), 1), -np.inf), reach[:, :-1]], 1))
    piece = np.where(hi > start, ndtr(hi / sigma[:, None]) - ndtr(start / sigma[:, None]), 0.0)
    return piece.sum(axis=1)


def test_one_dive_with_a_pure_velocity_bias_gives_the_analytic_result() -> None:
    """Two parallel transects in one dive, error = tau * B with one bias B per run: a cell at
    easting x is seen when B lies in the union of the two look intervals."""
    sigma_b, spacing, length = 0.03, 55.0, 400.0
    cfg = _config(fix_sigma_m=0.0, drift_sigma_mps=sigma_b)
    legs = [(0.0, 0.0), (0.0, length), (spacing, length), (spacing, 0.0)]
    area = box(ORIGIN[0] - 40, ORIGIN[1] + 20, ORIGIN[0] + spacing + 40, ORIGIN[1] + length - 20)
    runs = 20_000
    result, _ = _replay(_wpl(legs), area, cfg, runs=runs)
    xy = result.evaluation.workspace.xy - np.array(ORIGIN)
    x, y = xy[:, 0], xy[:, 1]
    reach = _reach(cfg)
    t_down = DEPTH / VS
    tau1 = t_down + y / SPEED  # northbound, from the home fix
    t2 = t_down + (length - ACCEPT) / SPEED + (spacing - ACCEPT) / SPEED
    tau2 = t2 + (length - y) / SPEED  # southbound
    # |x - tau B| <= R  <=>  B in [(x - R)/tau, (x + R)/tau]; the same B for both looks
    p = _union_mass(
        [
            ((x - reach) / tau1, (x + reach) / tau1),
            ((x - spacing - reach) / tau2, (x - spacing + reach) / tau2),
        ],
        np.full(len(x), sigma_b),
    )
    se = np.sqrt(np.maximum(p * (1 - p), 1e-4) / runs)
    assert np.all(np.abs(result.probability - p) <= 5 * se)
    assert abs(result.mean - p.mean()) <= 3 * np.sqrt(0.25 / runs) / 10
    assert p.min() < 0.9  # the case is not trivially covered


def test_a_gps_fix_resets_the_error() -> None:
    """The second transect after a surfacing sees with the error of a fresh fix: the analytic
    one-look result with tau counted from the new fix, not from the start of the mission."""
    sigma_b, length, gap = 0.05, 400.0, 200.0
    cfg = _config(fix_sigma_m=0.0, drift_sigma_mps=sigma_b)
    legs = [(0.0, 0.0), (0.0, length), "surface", (gap, length), (gap, 0.0)]
    area = box(ORIGIN[0] + gap - 45, ORIGIN[1] + 20, ORIGIN[0] + gap + 45, ORIGIN[1] + length - 20)
    runs = 20_000
    result, timeline = _replay(_wpl(legs), area, cfg, runs=runs)
    assert len(timeline.fix_time_s) == 2
    xy = result.evaluation.workspace.xy - np.array(ORIGIN)
    x, y = xy[:, 0] - gap, xy[:, 1]
    reach = _reach(cfg)
    # after the fix: descent while moving to the next start, then southbound
    descend = timeline.t1_s[timeline.dive == 1][0] - timeline.fix_time_s[1]
    tau = descend + (length - y) / SPEED
    p = ndtr((x + reach) / (tau * sigma_b)) - ndtr((x - reach) / (tau * sigma_b))
    se = np.sqrt(np.maximum(p * (1 - p), 1e-4) / runs)
    assert np.all(np.abs(result.probability - p) <= 5 * se)
    # without the reset the error would be much larger: the fix matters in this case
    tau_no_reset = timeline.t0_s[timeline.dive == 1][0] + descend + (length - y) / SPEED
    p_no_reset = ndtr((x + reach) / (tau_no_reset * sigma_b)) - ndtr((x - reach) / (tau_no_reset * sigma_b))
    assert result.mean > p_no_reset.mean() + 0.02


def test_seed_decides_the_result_not_the_worker_count() -> None:
    legs = [(0.0, 0.0), (0.0, 300.0), (60.0, 300.0), (60.0, 0.0)]
    cfg = _config(fix_sigma_m=1.0, drift_sigma_mps=0.04)
    area = box(ORIGIN[0] - 30, ORIGIN[1], ORIGIN[0] + 90, ORIGIN[1] + 300)
    one, _ = _replay(_wpl(legs), area, cfg, runs=700, workers=1)
    two, _ = _replay(_wpl(legs), area, cfg, runs=700, workers=2)
    assert np.array_equal(one.probability, two.probability)
    assert np.array_equal(one.detected_fraction, two.detected_fraction)
    assert np.array_equal(one.holes, two.holes)


def test_no_more_worker_processes_than_cores(monkeypatch: pytest.MonkeyPatch) -> None:
    """Found by an audit: ``replay --workers 800`` would start a process a chunk, each holding
    the job (about 90 MB for the reference): more than the cores fly no faster."""
    import auvmission.replay as replay_module

    started: list[int] = []

    def fly(job: object, tasks: list, workers: int, collect: object) -> None:
        started.append(workers)
        raise KeyboardInterrupt  # the count is all this test needs

    monkeypatch.setattr(replay_module, "_fly_chunks", fly)
    monkeypatch.setattr(replay_module.os, "cpu_count", lambda: 3)
    legs = [(0.0, 0.0), (0.0, 300.0), (60.0, 300.0), (60.0, 0.0)]
    area = box(ORIGIN[0] - 30, ORIGIN[1], ORIGIN[0] + 90, ORIGIN[1] + 300)
    for asked in (800, None, 2):
        with pytest.raises(KeyboardInterrupt):
            _replay(_wpl(legs), area, _config(), runs=100, workers=asked)
    assert started == [3, 3, 2]


def test_binomial_mad_matches_simulation() -> None:
    rng = np.random.default_rng(2)
    for p, n in ((0.5, 100), (0.9975, 10_000), (0.99, 300), (1e-3, 2000)):
        x = rng.binomial(n, p, 400_000) / n
        assert binomial_mad(np.array([p]), n)[0] == pytest.approx(np.abs(x - p).mean(), rel=0.02)


def test_replay_cli_on_a_hand_written_waypoints_file(tmp_path: Path) -> None:
    legs = [(0.0, 0.0), (0.0, 300.0), (45.0, 300.0), "surface", (45.0, 0.0), (90.0, 0.0), (90.0, 300.0)]
    mission = tmp_path / "hand.waypoints"
    mission.write_text(_wpl(legs))
    lon, lat = PROJ.to_lonlat(
        np.array([-30.0, 120.0, 120.0, -30.0]) + ORIGIN[0], np.array([0.0, 0.0, 300.0, 300.0]) + ORIGIN[1]
    )
    ring = [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]
    area = tmp_path / "area.geojson"
    area.write_text(json.dumps({"type": "Polygon", "coordinates": [[*ring, ring[0]]]}))
    toml = tmp_path / "m.toml"
    toml.write_text(
        "[vehicle]\nspeed_mps = 2.0\nvertical_speed_mps = 0.5\nsurface_wait_s = 60.0\n"
        "[navigation]\nfix_sigma_m = 0.5\ndrift_sigma_mps = 0.03\nmax_sigma_m = 9.0\n"
        "[sensor]\nnadir_gap_m = 0.0\n[requirements]\ncertainty = 0.95\n[optimizer]\ncell_m = [10.0, 1.0]\n"
    )
    out = tmp_path / "out"
    args = ["replay", str(mission), "--area", str(area), "--config", str(toml), "--runs", "300"]
    result = CliRunner().invoke(main, [*args, "--json", "-o", str(out)])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert set(summary) >= {
        "runs",
        "mean",
        "min_ratio",
        "detected_fraction",
        "max_sigma_m",
        "max_time_between_fixes_s",
        "duration_s",
    }
    assert set(summary["detected_fraction"]) == {"mean", "p05", "min"}
    assert summary["runs"] == 300 and summary["fixes"] == 1
    assert 0.5 < summary["mean"] <= 1.0
    assert set(summary["calibration"]) == {"correlated", "independent"}
    for name in ("replay.png", "replay-run0.png", "calibration.png", "replay.json"):
        assert (out / name).stat().st_size > 0
    # the same mission breaks a requirement it cannot meet: --check exits 1 and says which
    strict = toml.read_text().replace("max_sigma_m = 9.0", "max_sigma_m = 2.0")
    toml.write_text(strict)
    checked = CliRunner().invoke(main, [*args, "--check"])
    assert checked.exit_code == 1
    assert "breaks its requirement" in checked.output and "max_sigma_m = 2.0" in checked.output
    unchecked = CliRunner().invoke(main, args)
    # found by an audit: "check: FAILED" with exit 0; without --check it is the requirement's verdict
    assert unchecked.exit_code == 0 and "requirement: not met: " in unchecked.output
    assert "FAILED" not in unchecked.output and "check: FAILED" in checked.output


def _two_line_files(tmp_path: Path) -> tuple[Path, Path]:
    """A two-line mission file and an area file around it."""
    mission = tmp_path / "m.waypoints"
    mission.write_text(_wpl([(0.0, 0.0), (0.0, 300.0), (45.0, 300.0), (45.0, 0.0)]))
    lon, lat = PROJ.to_lonlat(
        np.array([-30.0, 120.0, 120.0, -30.0]) + ORIGIN[0], np.array([0.0, 0.0, 300.0, 300.0]) + ORIGIN[1]
    )
    ring = [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]
    area = tmp_path / "area.geojson"
    area.write_text(json.dumps({"type": "Polygon", "coordinates": [[*ring, ring[0]]]}))
    return mission, area


def test_replay_check_flies_the_acceptance_replay_unless_told_how_many_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``replay --check`` without ``--runs`` flies as many runs as a plan keeps its margin for
    (at 1,000 runs an earlier reference plan, 0.101 % of its cells below C, was measured at
    0.253 % and failed); without ``--check`` a quick 1,000. Both counts are made small here to
    keep the test short: what is tested is which one each command flies."""
    import cli.evaluation

    monkeypatch.setattr(cli.evaluation, "DEFAULT_REPLAY_RUNS", 40)
    monkeypatch.setattr(cli.evaluation, "CHECK_REPLAY_RUNS", 70)
    mission, area = _two_line_files(tmp_path)
    args = ["replay", str(mission), "--area", str(area), "--json"]
    runs = {}
    for extra in ([], ["--check"], ["--check", "--runs", "30"]):
        result = CliRunner().invoke(main, [*args, *extra])
        runs[" ".join(extra)] = json.loads(result.stdout)["runs"]
    assert runs == {"": 40, "--check": 70, "--check --runs 30": 30}


def test_a_check_with_fewer_runs_than_a_plan_keeps_its_margin_for_says_so() -> None:
    """The MinRatio a short replay finds above the allowed one is stated with its run count and
    why fewer runs find more cells below C; at the acceptance size it is stated plainly."""
    from types import SimpleNamespace

    from auvmission.calibration import check
    from auvmission.limits import CHECK_REPLAY_RUNS

    config = _config(fix_sigma_m=0.5, drift_sigma_mps=0.01)
    prob = np.array([0.9] * 3 + [1.0] * 997)  # 0.3 % below C, the allowed 0.25 %
    timeline = SimpleNamespace(duration_s=10.0)
    for runs, said in ((1000, True), (CHECK_REPLAY_RUNS, False)):
        replay = SimpleNamespace(
            runs=runs,
            min_ratio=float((prob < config.requirements.certainty).mean()),
            probability=prob,
            max_sigma_m=0.0,
            timeline=timeline,
            energy_wh=0.0,
            along_track=False,
        )
        (broken,) = check(replay, config)  # type: ignore[arg-type]
        assert "exceeds the allowed 0.250%" in broken and ": 3 of 1,000, where 2.50 are allowed" in broken
        assert ("at 1,000 runs (a plan keeps its margin for 10,000" in broken) is said
    # found by an audit: under --along-track the run-out hint was given where the correlated map,
    # without the along-track error, fails too; it says so instead
    replay.along_track = True
    for map_ratio, hinted in ((0.001, True), (0.004, False)):
        (broken,) = check(replay, config, map_min_ratio=map_ratio)  # type: ignore[arg-type]
        assert ("run_out_m and surfacing_overlap_m cover" in broken) is hinted
        assert ("the correlated map puts 0.400% below C without it" in broken) is not hinted


def test_a_check_of_too_few_runs_to_see_a_cell_at_c_miss_does_not_pass() -> None:
    """Found by an audit: `replay --check --runs 10` passed a mission with 11 % of its cells
    below C = 0.9975: a cell at C misses in one run of 400 on average, so in 10 runs most cells
    below C miss in none and are found at P = 1. Such a replay cannot pass its check."""
    from types import SimpleNamespace

    from auvmission.calibration import check, fewest_runs

    config = _config(fix_sigma_m=0.5, drift_sigma_mps=0.01).replace("requirements", certainty=0.9975)
    assert fewest_runs(0.9975) == 400
    prob = np.ones(1000)  # every cell seen in every run
    for runs, short in ((10, True), (399, True), (400, False), (10_000, False)):
        timeline = SimpleNamespace(duration_s=1.0)
        replay = SimpleNamespace(
            runs=runs, min_ratio=0.0, probability=prob, max_sigma_m=0.0, timeline=timeline, energy_wh=0.0
        )
        broken = check(replay, config)  # type: ignore[arg-type]
        assert bool(broken) == short, (runs, broken)
        if short:
            assert broken == [
                f"{runs:,} runs are too few to check C = 0.9975: a cell at C misses in fewer than one of "
                "them on average, so cells below C are found above it; fly at least 400 (a plan keeps "
                "its margin for 10,000)"
            ]


def test_replay_reports_unsupported_items(tmp_path: Path) -> None:
    text = _wpl([(0.0, 0.0), (0.0, 300.0), (45.0, 300.0), (45.0, 0.0)]).rstrip("\n").split("\n")
    text.insert(3, "2\t0\t3\t203\t0\t0\t0\t0\t0\t0\t0\t1")  # DO_DIGICAM_CONTROL
    cfg = _config(fix_sigma_m=0.5, drift_sigma_mps=0.01)
    timeline = build_timeline(parse_waypoints("\n".join(_renumber(text)) + "\n"), PROJ, cfg.vehicle)
    assert timeline.unsupported and "ignored" in timeline.unsupported[0][1]


def _renumber(lines: list[str]) -> list[str]:
    out = [lines[0]]
    for k, line in enumerate(lines[1:]):
        out.append("\t".join([str(k), *line.split("\t")[1:]]))
    return out


@pytest.mark.slow
def test_reference_plan_replay_agrees_with_the_correlated_prediction() -> None:
    """The issue's bar: 10,000 replays of the optimized reference mission agree with the
    correlated map (mean within 0.2 pp, per-cell difference at the Monte Carlo noise), and the
    independent map is pessimistic."""
    from auvmission.area import read_area
    from auvmission.calibration import calibration, predictions
    from auvmission.config_file import load_config
    from auvmission.formats import read_mission
    from auvmission.replay import replay_mission

    root = Path(__file__).resolve().parent.parent / "samples"
    config = load_config(root / "reference" / "mission.toml")
    result = replay_mission(
        read_mission(root / "reference-plan" / "mission.waypoints"),
        read_area(root / "reference" / "area.geojson"),
        config,
        runs=10_000,
        seed=3,
    )
    tables = {name: calibration(result, cmap) for name, cmap in predictions(result, config).items()}
    corr, ind = tables["correlated"], tables["independent"]
    assert abs(corr.mean_difference) <= 0.002
    assert corr.within_monte_carlo_error, corr
    assert ind.predicted_mean < result.mean < 1.0
    assert ind.mean_abs_difference > corr.mean_abs_difference
    # pessimistic bin by bin, within the noise of a bin whose cells may all share one look (the
    # plan's few uncovered cells, seen by one look, are predicted alike by both models)
    for r in ind.reliability:
        p = r.predicted_mean
        assert r.observed_mean >= p - 3.0 * math.sqrt(p * (1.0 - p) / 10_000) - 1e-4, r


def test_a_check_that_fails_where_the_exact_map_meets_the_requirement_says_so() -> None:
    """A replay's count of cells below C varies from seed to seed, more than independent cells
    would make it (the reference plan, 0.157 % below C on its exact map, fails about 1 replay in
    12 at 10,000 runs): a failed check names the exact map's MinRatio and suggests more runs."""
    from auvmission.calibration import predictions, replay_report

    legs = [(0.0, 0.0), (0.0, 300.0), (60.0, 300.0), (60.0, 0.0)]
    cfg = _config(fix_sigma_m=1.0, drift_sigma_mps=0.04).replace("requirements", certainty=0.99)
    area = box(ORIGIN[0] - 30, ORIGIN[1], ORIGIN[0] + 90, ORIGIN[1] + 300)
    result, _ = _replay(_wpl(legs), area, cfg, runs=1_000)
    exact = predictions(result, cfg)["correlated"].min_ratio
    assert result.min_ratio > exact  # this seed finds more cells below C than the exact map has
    between = cfg.replace("requirements", max_min_ratio=(exact + result.min_ratio) / 2)
    [said] = [b for b in replay_report(result, between).broken if b.startswith("empirical MinRatio")]
    assert f"the exact correlated map puts {exact:.3%} below C" in said
    assert "a replay of 4,000 runs measures it closer" in said
    found, cells = round(result.min_ratio * len(result.probability)), len(result.probability)
    assert f": {found:,} of {cells:,}, where" in said  # the count, not only the share
    below = cfg.replace("requirements", max_min_ratio=exact / 2)
    [plain] = [b for b in replay_report(result, below).broken if b.startswith("empirical MinRatio")]
    assert "exact correlated map" not in plain


def test_a_replay_over_an_area_its_sonar_never_reaches_says_so() -> None:
    """Found by an audit: a replay of a mission over another area said only that the requirement
    was not met at so few runs; evaluate warned that the sonar looks at none of the area."""
    import warnings

    from auvmission.area import area_from_rings, read_area
    from auvmission.config_file import load_config
    from auvmission.errors import AuvMissionWarning
    from auvmission.formats import read_mission
    from auvmission.replay import replay_mission

    root = Path(__file__).resolve().parent.parent
    mission = read_mission(root / "samples" / "reference-plan" / "mission.waypoints")
    config = load_config(root / "samples" / "reference" / "mission.toml")
    own = read_area(root / "samples" / "reference" / "area.geojson")
    lon0, lat0, _, _ = own.bounds
    far = area_from_rings([([(lon0 + 0.1, lat0), (lon0 + 0.101, lat0), (lon0 + 0.101, lat0 + 0.001)], [])])
    with pytest.warns(AuvMissionWarning, match=r"look at none of the area's cells .* m from the area"):
        unseen = replay_mission(mission, far, config, runs=2, workers=1)
    from auvmission.calibration import check

    # and its verdict does not blame the number of runs, which changes nothing there
    (broken,) = [b for b in check(unseen, config) if "MinRatio" in b]
    assert "runs" not in broken, broken
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        replay_mission(mission, own, config.replace("optimizer", cell_m=(25.0, 5.0)), runs=2, workers=1)
    assert not [w for w in caught if "look at none" in str(w.message)]


def test_replay_check_holds_a_mission_to_its_item_limit(tmp_path: Path) -> None:
    """Found by an audit: ``replay --check`` of one mission never held it to
    ``max_mission_items``, where ``check``, ``info`` and a campaign folder's replay do."""
    mission, area = _two_line_files(tmp_path)
    items = len(parse_waypoints(mission.read_text()))
    broken = {}
    for limit in (items - 1, items):
        config = tmp_path / f"limit{limit}.toml"
        config.write_text(f"[vehicle]\nmax_mission_items = {limit}\n")
        args = [
            "replay",
            str(mission),
            "--area",
            str(area),
            "--config",
            str(config),
            "--runs",
            "50",
            "--json",
        ]
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 0, result.output
        broken[limit] = [b for b in json.loads(result.stdout)["check"]["broken"] if "items" in b]
    said = f"the mission has {items} items (home included): the vehicle holds at most {items - 1}"
    assert broken[items - 1] == [f"{said} (max_mission_items)"]
    assert broken[items] == []


def test_the_along_track_error_replayed_gives_the_closed_form_at_a_line_s_ends() -> None:
    """``replay --along-track``: one line in one dive under a pure velocity bias (isotropic, so
    its components across and along the line are independent normals). A cell is seen when its
    cross-track range is within reach and it lies abeam of the true track within the line, so
    P = P(across) x (Phi(y / s) - Phi((y - end) / s)), s the error's sigma at the cell's look:
    near the line's end it drops, where the map's model (across only) keeps it."""
    sigma_b, length = 0.03, 400.0
    cfg = _config(fix_sigma_m=0.0, drift_sigma_mps=sigma_b)
    legs = [(0.0, 0.0), (0.0, length)]  # one line: no other look to make up for its misses
    area = box(ORIGIN[0] - 20, ORIGIN[1], ORIGIN[0] + 30, ORIGIN[1] + length)
    runs = 20_000
    text = _wpl(legs)
    plain, timeline = _replay(text, area, cfg, runs=runs)
    along, _ = _replay(text, area, cfg, runs=runs, along_track=True)
    assert along.along_track and not plain.along_track and along.to_dict()["along_track"] is True
    ws = along.evaluation.workspace
    x, y = ws.xy[:, 0] - ORIGIN[0], ws.xy[:, 1] - ORIGIN[1]
    north = (np.abs(timeline.xy1[:, 0] - timeline.xy0[:, 0]) < 1e-6) & (
        timeline.xy1[:, 1] - timeline.xy0[:, 1] > 1
    )
    first = int(np.flatnonzero(north)[0])  # the line (after the descent)
    end = float(timeline.xy1[first, 1] - ORIGIN[1])  # the acceptance radius short of the waypoint
    t0, t1 = timeline.t0_s[first], timeline.t1_s[first]
    y0 = float(timeline.xy0[first, 1] - ORIGIN[1])
    tau = t0 + (y - y0) / (end - y0) * (t1 - t0) - timeline.fix_time_s[0]
    s = sigma_b * tau
    reach = _reach(cfg)
    across = ndtr((x + reach) / s) - ndtr((x - reach) / s)
    expected = across * (ndtr(y / s) - ndtr((y - end) / s))
    inside = (y > 0) & (y < end) & (x > -15) & (x < 15)
    se = np.sqrt(np.maximum(expected * (1 - expected), 1e-4) / runs)
    z = (along.probability - expected)[inside] / se[inside]
    assert np.abs(z).max() < 5.0, float(np.abs(z).max())
    near_end = inside & (y > end - 10)
    assert expected[near_end].max() < 0.9  # the effect is there to be found
    assert (plain.probability[near_end] > along.probability[near_end] + 0.1).all()


def test_an_along_track_replay_takes_a_line_through_its_waypoints_as_one_run() -> None:
    """A waypoint inside a line (a tolerance waypoint, or a split the vehicle flies on through)
    joins its two legs into one run of the sonar: the along-track error moves the line's ends,
    not the joints between its legs, so the cells beside the joint keep what they had."""
    from auvmission.replay import sonar_runs
    from auvmission.timeline_queries import sonar_legs

    cfg = _config(fix_sigma_m=0.5, drift_sigma_mps=0.03)
    text = _wpl([(0.0, 0.0), (0.0, 200.0), (0.0, 400.0)])
    area = box(ORIGIN[0] - 20, ORIGIN[1], ORIGIN[0] + 20, ORIGIN[1] + 400.0)
    plain, timeline = _replay(text, area, cfg, runs=4000)
    along, _ = _replay(text, area, cfg, runs=4000, along_track=True)
    sonar = sonar_legs(timeline)
    run, starts, ends = sonar_runs(timeline, sonar, cfg.vehicle.acceptance_radius_m)
    assert sonar.sum() == 2 and len(starts) == 1 and set(run[sonar].tolist()) == {0}
    assert ends[0][1] - ORIGIN[1] == pytest.approx(400.0 - ACCEPT, abs=1e-3)  # the line's end
    y = along.evaluation.workspace.xy[:, 1] - ORIGIN[1]
    joint = (y > 150.0) & (y < 250.0)
    assert np.array_equal(along.probability[joint], plain.probability[joint])


def _greedy_plan(name: str, **survey: float):
    from auvmission.area import read_area
    from auvmission.config_file import load_config
    from auvmission.plan import initial_plan
    from auvmission.surfacing import greedy_surfacing_result

    sample = Path(__file__).resolve().parent.parent / "samples" / name
    config = load_config(sample / "mission.toml")
    if survey:
        config = config.replace("survey", **survey)
    plan = initial_plan(read_area(sample / "area.geojson"), config)
    return plan.with_surfacings(greedy_surfacing_result(plan, warn=False).vertices)


def _exposure(plan):
    from auvmission.replay import along_track_exposure

    return along_track_exposure(
        plan.timeline(), plan.area_xy, plan.pattern.path_xy, plan.surfacings, plan.config
    )


def test_the_along_track_exposure_is_the_error_where_the_sonar_runs_end() -> None:
    """The maps leave the error along the track out; ``plan`` says how far the sonar runs' ends
    move and what covers it. The reference plan surfaces at the lines' ends only: the largest
    error at a line's end is its largest on any sonar leg, none is inside a line, and the run-out
    needed is Phi^-1(C) of it; with that run-out the note goes."""
    from auvmission.navigation import navigation_model
    from auvmission.timeline_queries import sonar_legs

    plan = _greedy_plan("reference")
    exposure = _exposure(plan)
    timeline = plan.timeline()
    sonar = sonar_legs(timeline, plan.config.optimizer.sonar_legs)
    model = navigation_model(plan.config.navigation)
    largest = float(model.sigma(timeline.t1_s[sonar] - timeline.fix_time_s[timeline.dive[sonar]]).max())
    assert exposure.line_end_sigma_m == pytest.approx(largest, rel=1e-12)
    assert exposure.surfacing_sigma_m == 0.0 and exposure.inner_surfacings == 0
    z = float(ndtri(plan.config.requirements.certainty))
    assert exposure.needed_sigmas == pytest.approx(z, rel=1e-9) and not exposure.covered
    note = exposure.note()
    assert note is not None and "run_out_m = 0 " in note and f"{z * largest:.1f} m" in note
    assert "surfacing_overlap_m" not in note
    covered = _exposure(_greedy_plan("reference", run_out_m=math.ceil(z * largest) + 1.0))
    assert covered.covered and covered.note() is None


def test_the_along_track_exposure_at_surfacings_inside_lines() -> None:
    """long-lines surfaces inside its lines: each such surfacing is found, and its error is the
    one where the vehicle leaves the line to surface, found here from the timeline's vertex at the
    split point (not from the dive numbering the exposure uses)."""
    from auvmission.navigation import navigation_model

    plan = _greedy_plan("long-lines")
    exposure = _exposure(plan)
    timeline = plan.timeline()
    model = navigation_model(plan.config.navigation)
    path = plan.pattern.path_xy
    inner = plan.area_xy.buffer(-1.0)
    sigmas = []
    for s in plan.surfacings:
        k = int(s)
        point = path[k] + (s - k) * (path[min(k + 1, len(path) - 1)] - path[k])
        if not inner.contains(shapely.Point(point)):
            continue
        near = np.flatnonzero((np.hypot(*(timeline.xy1 - point).T) < 3.0) & (timeline.depth1_m > 1.0))
        first = near[0]  # the vehicle reaches the split point at depth, then ascends
        sigmas.append(float(model.sigma(timeline.t1_s[first] - timeline.fix_time_s[timeline.dive[first]])))
    assert exposure.inner_surfacings == len(sigmas) > 0
    assert exposure.surfacing_sigma_m == pytest.approx(max(sigmas), abs=0.05)
    note = exposure.note()
    assert note is not None and f"the {len(sigmas)} surfacing(s) inside lines" in note
    assert exposure.to_dict()["surfacing_overlap_needed_m"] == pytest.approx(
        exposure.needed_sigmas * exposure.surfacing_sigma_m, abs=1e-3
    )


def test_the_along_track_exposure_at_a_hole_and_beside_a_close_edge() -> None:
    """Found by an audit: a line's end on a no-go hole was held to run_out_m, which no line is
    flown past a hole with, so a plan with holes said "covered"; and a surfacing inside the
    outermost line with edge_offset_m < 1 m was counted as a line's end (it lay within the
    1 m the test took for the edge). Ends on a hole are uncovered whatever the run-out, and a
    surfacing is inside a line by its path position (a fraction of a leg)."""
    import shapely
    from metric_area import area_from_metres

    from auvmission.area import area_from_rings
    from auvmission.config_file import load_config
    from auvmission.plan import initial_plan
    from auvmission.surfacing import greedy_surfacing_result

    config = load_config(Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml")
    config = config.replace("survey", angle_deg=0.0, run_out_m=30.0)
    outer = area_from_metres([(0.0, 0.0), (400.0, 0.0), (400.0, 500.0), (0.0, 500.0)])
    hole = area_from_metres([(150.0, 200.0), (250.0, 200.0), (250.0, 280.0), (150.0, 280.0)])
    with_hole = area_from_rings([(list(outer.exterior.coords), [list(hole.exterior.coords)])])
    for area, holed in ((outer, False), (with_hole, True)):
        plan = initial_plan(area, config)
        plan = plan.with_surfacings(greedy_surfacing_result(plan, warn=False).positions)
        exposure = _exposure(plan)
        assert (exposure.hole_ends > 0) is holed and (exposure.hole_end_sigma_m > 0) is holed
        assert exposure.covered is not holed  # 30 m of run-out covers the outline's ends
        if holed:
            note = exposure.note()
            assert note is not None and "line end(s) on no-go zones, where no run-out is flown" in note
    tight = config.replace("survey", edge_offset_m=0.5, run_out_m=0.0).replace(
        "navigation", drift_sigma_mps=0.045
    )
    plan = initial_plan(outer, tight)
    plan = plan.with_surfacings(greedy_surfacing_result(plan, warn=False).positions)
    fractions = [s for s in plan.surfacings if abs(s - round(s)) > 1e-9]
    assert _exposure(plan).inner_surfacings == len(fractions) > 0
    outermost = [s for s in fractions if int(s) in (0, len(plan.pattern.path_xy) - 2)]
    path = plan.pattern.path_xy
    near_edge = [
        s
        for s in fractions
        if plan.area_xy.exterior.distance(
            shapely.Point(path[int(s)] + (s - int(s)) * (path[int(s) + 1] - path[int(s)]))
        )
        < 1.0
    ]
    assert near_edge or outermost  # the case the 1 m edge test missed is in the plan


def test_the_along_track_note_names_what_can_cover_it() -> None:
    """Found by an audit: the note asked a terrain-following plan for surfacing_overlap_m, which
    the mission file refuses with altitude_m > 0, and its figure, rounded down, contradicted it
    ("24.8 does not cover (24.8 m would)"): figures are rounded up and are lower bounds."""
    from auvmission.replay import AlongTrackExposure

    terrain = AlongTrackExposure(5.0, 9.0, 2.8, 20.0, 0.0, 3, terrain=True).note()
    assert terrain is not None and "terrain following (altitude_m > 0) cannot fly" in terrain
    close = AlongTrackExposure(1.0, 24.84 / 2.8, 2.8, 5.0, 24.8, 4).note()
    assert close is not None and "surfacing_overlap_m = 24.8 does not cover (at least 24.9 m does)" in close


def test_a_line_end_on_a_no_go_zone_beside_the_area_is_uncovered() -> None:
    """A campaign block's share of an island is a no-go zone beside its area, not a hole of it,
    and no line is flown past it either: a line's end on it is uncovered by run_out_m, as one on
    a hole is (the exposure took it for the outline's, covered by 30 m of run-out)."""
    from metric_area import area_from_metres

    from auvmission.config_file import load_config
    from auvmission.plan import initial_plan
    from auvmission.surfacing import greedy_surfacing_result

    config = load_config(Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml")
    config = config.replace("survey", angle_deg=90.0, run_out_m=30.0)  # lines east-west
    island = area_from_metres([(350.0, 200.0), (450.0, 200.0), (450.0, 280.0), (350.0, 280.0)])
    box = area_from_metres([(0.0, 0.0), (400.0, 0.0), (400.0, 500.0), (0.0, 500.0)])
    area = box.difference(island)  # the island cuts the box's east edge: a notch, not a hole
    plan = initial_plan(area, config, no_go=island)
    plan = plan.with_surfacings(greedy_surfacing_result(plan, warn=False).positions)
    exposure = _exposure(plan)
    from auvmission.replay import along_track_exposure

    beside = along_track_exposure(
        plan.timeline(),
        plan.area_xy,
        plan.pattern.path_xy,
        plan.surfacings,
        plan.config,
        no_go_xy=plan.no_go_xy,
    )
    assert exposure.hole_ends == 0 and beside.hole_ends > 0 and not beside.covered
