from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from auvmission.area import Area, read_area
from auvmission.certainty import prepare
from auvmission.config import MissionConfig
from auvmission.config_file import load_config
from auvmission.errors import AuvMissionWarning, InputError
from auvmission.formats import read_mission
from auvmission.route import TRANSECT, leg_purposes
from auvmission.setting import EvaluationSetting
from auvmission.shortest import expected_replay_failures
from auvmission.surfacing import sonar_sigma_violations
from auvmission.survey import plan_survey
from auvmission.timeline import build_timeline
from cli.main import main

SAMPLES = Path(__file__).resolve().parent.parent / "samples"
QUICK = "[optimizer]\niterations = 200\ncell_m = [25.0, 2.0]\n"


def _plan(area: Path, config: Path, out: Path) -> dict:
    result = CliRunner().invoke(main, ["plan", str(area), "--config", str(config), "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def _info_duration_s(mission: Path, config: Path) -> float:
    result = CliRunner().invoke(main, ["info", str(mission), "--config", str(config), "--json"])
    assert result.exit_code == 0, result.output
    return float(json.loads(result.stdout)["duration_s"])


def test_the_time_objective_is_the_default_and_reported(reference_area: Path, tmp_path: Path) -> None:
    toml = tmp_path / "quick.toml"
    toml.write_text(QUICK)
    report = _plan(reference_area, toml, tmp_path / "o")
    assert load_config(None).optimizer.objective == "time"
    assert report["optimizer"]["objective"] == "time"
    assert report["requirement"]["met"] is True
    # the figure the search minimised is the written file's, as `info` reads it
    duration = _info_duration_s(tmp_path / "o" / "mission.waypoints", toml)
    assert duration == pytest.approx(report["duration_s"], abs=1e-3)
    assert all(not b["met"] or b["duration_s"] > duration for b in report["baselines"])
    pairs = report["optimizer"]["pairs"]
    assert any(p["met"] for p in pairs)


def test_an_unknown_objective_names_the_valid_ones(tmp_path: Path) -> None:
    toml = tmp_path / "bad.toml"
    toml.write_text('[optimizer]\nobjective = "fastest"\n')
    with pytest.raises(InputError, match=r"objective.*time, certainty"):
        load_config(toml)


def test_same_seed_same_file_with_the_time_objective(reference_area: Path, tmp_path: Path) -> None:
    toml = tmp_path / "quick.toml"
    toml.write_text(QUICK.replace("iterations = 200", "iterations = 60"))
    texts = []
    for run in ("a", "b"):
        _plan(reference_area, toml, tmp_path / run)
        texts.append((tmp_path / run / "mission.waypoints").read_text())
    assert texts[0] == texts[1]


def test_expected_replay_failures_counts_cells_near_c() -> None:
    prob = np.array([0.5, 0.9975, 0.9999999, 1.0])
    expected = expected_replay_failures(prob, 0.9975, 10_000)
    assert expected == pytest.approx(1.0 + 0.5, abs=1e-6)  # a cell at C is measured below it half the time
    assert expected_replay_failures(prob, 0.9975, 10**12) == pytest.approx(1.5, abs=1e-3)


@pytest.mark.slow
def test_long_lines_plan_with_surfacings_inside_the_lines() -> None:
    """3 km transects, each longer than one dive at max_sigma_m: the plan surfaces inside the
    lines, no sonar leg of the written mission passes max_sigma_m and the requirement is met."""
    area = read_area(SAMPLES / "long-lines" / "area.geojson")
    config = load_config(SAMPLES / "long-lines" / "mission.toml")
    survey = plan_survey(area, config)
    assert survey.met, survey.shortfall
    purposes = leg_purposes(survey.plan.pattern)
    inside = [p for p in survey.plan.surfacings if abs(p - round(p)) > 1e-6]
    # the lines are split (a surfacing inside a transect leg); the search may also surface
    # partway through a turn, where no sonar leg runs, when that helps the map
    assert any(purposes[int(p)] == TRANSECT for p in inside)
    # read back from the file the vehicle gets: every look a sonar leg takes (at the cell
    # centres, the last half a cell before the leg's end) is within max_sigma_m
    timeline = build_timeline(survey.mission, survey.plan.projection, config.vehicle)
    setting = EvaluationSetting.from_config(config)
    half = setting.half_cell_along_m
    assert len(sonar_sigma_violations(timeline, setting.model, setting.max_sigma_m, half_cell_m=half)) == 0
    looks = prepare(timeline, survey.plan.area_xy, config).looks
    near = np.abs(looks.offset_m) <= setting.reach_m
    assert float(setting.model.sigma(looks.tau_s[near]).max()) <= setting.max_sigma_m * (1 + 1e-9)
    assert len(timeline.fix_time_s) - 1 == len(survey.plan.surfacings)


@pytest.mark.slow
@pytest.mark.parametrize("observations", ["correlated", "independent"])
def test_reference_shortest_mission_meets_the_requirement(
    observations: str, reference_area: Path, reference_config: Path, tmp_path: Path
) -> None:
    """The issue's bar on the reference: the written mission meets the requirement by
    `evaluate` and by a 10,000-run `replay`, is at least 5 % shorter than the paper-objective plan of
    today (3,701 s correlated, 3,959 s independent, `info`) and than every baseline that meets it."""
    toml = tmp_path / "mission.toml"
    toml.write_text(
        reference_config.read_text().replace(
            'observations = "correlated"', f'observations = "{observations}"'
        )
    )
    report = _plan(reference_area, toml, tmp_path / "o")
    mission = tmp_path / "o" / "mission.waypoints"
    assert report["optimizer"]["objective"] == "time" and report["requirement"]["met"] is True
    runner = CliRunner()
    evaluated = runner.invoke(
        main, ["evaluate", str(mission), "--area", str(reference_area), "--config", str(toml), "--json"]
    )
    assert evaluated.exit_code == 0, evaluated.output
    assert json.loads(evaluated.stdout)["min_ratio"] <= 0.0025
    replayed = runner.invoke(
        main,
        [
            "replay",
            str(mission),
            "--area",
            str(reference_area),
            "--config",
            str(toml),
            "--runs",
            "10000",
            "--check",
            "--json",
        ],
    )
    assert replayed.exit_code == 0, replayed.output
    assert json.loads(replayed.stdout)["min_ratio"] <= 0.0025
    duration = _info_duration_s(mission, toml)
    today = {"correlated": 3701.353, "independent": 3959.498}[observations]
    assert duration <= 0.95 * today  # the 5 % below today's: 3,516 s and 3,761 s
    assert all(not b["met"] or b["duration_s"] > duration for b in report["baselines"])
    assert len(read_mission(mission).items) > 0


def test_the_replay_margin_adds_the_spread_of_the_count() -> None:
    """Cells found below C independently: the count's variance is the sum of q (1 - q)."""
    prob = np.array([0.9975, 0.9975, 0.9975, 0.9975, 1.0])
    mean = expected_replay_failures(prob, 0.9975, 10_000)
    assert mean == pytest.approx(2.0, abs=1e-6)
    assert expected_replay_failures(prob, 0.9975, 10_000, sigmas=2.0) == pytest.approx(
        2.0 + 2.0 * 1.0, abs=1e-6
    )
    weight = np.array([2.0, 0.0, 0.0, 0.0, 5.0])
    assert expected_replay_failures(prob, 0.9975, 10_000, weight=weight) == pytest.approx(1.0, abs=1e-6)


def test_the_scan_moves_surfacings_across_their_whole_window(
    reference_area: Path, reference_config: Path
) -> None:
    """One sweep of the coordinate scan from the balanced surfacings of the reference's 10-line,
    5-surfacing pair (8.4 % of the cells expected below C in a replay) moves them into the lines
    and at least halves that count; the energy never rises and no dive passes V_max."""
    from auvmission.pair_search import SCAN_POINTS, pair_starts, scan
    from auvmission.plan import initial_plan
    from auvmission.spacing import width_bounds
    from auvmission.time_search import TimeSearch

    config = load_config(reference_config)
    search = TimeSearch(initial_plan(read_area(reference_area), config))
    start = pair_starts(search, 10, 5, [])[0]
    seen: list[float] = []

    def stop(cand) -> bool:  # records each improvement; never settles the pair
        seen.append(cand.energy())
        return False

    cand, steps = scan(search, start, width_bounds(10, config), max_steps=250, stop=stop)
    assert 250 <= steps < 250 + SCAN_POINTS
    assert cand.sigma_ok and len(cand.positions) == 5
    assert cand.replay_failing < 0.5 * start.replay_failing
    assert seen == sorted(seen, reverse=True) and seen[-1] == cand.energy() < start.energy()
    transect_starts = search.base_for(cand.widths_m).start_positions
    assert not np.isin(cand.positions, transect_starts).all()


def test_independent_model_holds_the_replay_to_the_correlated_map(
    reference_area: Path, reference_config: Path, tmp_path: Path
) -> None:
    """A replay samples the fix-reset error, which the correlated map predicts: under the
    independent model a candidate's replay count comes from its correlated map (the independent
    map is pessimistic on the whole but not cell by cell), with the replay margin."""
    from auvmission.pair_search import pair_starts
    from auvmission.plan import initial_plan
    from auvmission.time_search import TimeSearch, expected_replay_failures

    toml = tmp_path / "mission.toml"
    toml.write_text(
        reference_config.read_text().replace('observations = "correlated"', 'observations = "independent"')
    )
    config = load_config(toml)
    search = TimeSearch(initial_plan(read_area(reference_area), config))
    assert search.replay_scorer is not None
    cand = pair_starts(search, 10, 6, [])[0]
    independent = search.full_resolution(cand)
    correlated = search.full_resolution(cand, observations="correlated")
    assert not np.allclose(independent.probability, correlated.probability)
    expected = expected_replay_failures(correlated.probability, 0.9975, 10_000)
    assert search.replay_count(cand, independent) >= expected / 0.8 - 1e-9
    assert (
        search.replay_count(cand, independent)
        >= expected_replay_failures(correlated.probability, 0.9975, 10_000, sigmas=2.0) - 1e-9
    )
    # the search map counts what a replay is expected to find too
    truth = search.replay_scorer.score(cand.timeline)
    found = expected_replay_failures(truth.probability, 0.9975, 10_000, weight=truth.weight)
    assert cand.replay_failing >= found - 1e-9


def _drifting_box(reference_config: Path) -> tuple[Area, MissionConfig]:
    """A 160 m x 400 m box and a fast-drifting INS whose V_max needs no surfacing (a quick search)."""
    from metric_area import area_from_metres

    config = load_config(reference_config)
    config = config.replace("navigation", drift_sigma_mps=0.03, max_sigma_m=60.0)
    area = area_from_metres([(0, 0), (160, 0), (160, 400), (0, 400)])
    return area, config.replace("optimizer", iterations=60, cell_m=(10.0, 2.0))


def test_when_no_line_count_meets_it_with_a_few_fixes_one_before_every_transect_is_tried(
    reference_config: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The drifting box: no line count meets the requirement without a fix (no spare ones
    allowed here), so the walk is made again with a fix before every transect, which meets it."""
    import auvmission.shortest as shortest

    monkeypatch.setattr(shortest, "EXTRA_FIXES", 0)
    area, config = _drifting_box(reference_config)
    survey = plan_survey(area, config, optimize=True, compare=False)
    pairs = survey.report["optimizer"]["pairs"]
    assert not any(p["met"] for p in pairs if p["fixes"] == 0)
    assert survey.met and len(survey.plan.surfacings) > 0 and survey.report["optimizer"]["replay_margin"]
    assert any(p["met"] and p["fixes"] > 0 for p in pairs)


def test_a_scan_far_from_the_requirement_ends_after_a_level(
    reference_area: Path, reference_config: Path
) -> None:
    """The reference's 10-line, 4-surfacing pair: a scan told that any failing cell is hopeless
    ends after its first level; told a count just below what that level reached, cut by
    ``SCAN_GAIN`` for each level left, it goes on."""
    from auvmission.pair_search import SCAN_GAIN, SCAN_LEVELS, pair_starts, scan
    from auvmission.plan import initial_plan
    from auvmission.spacing import width_bounds
    from auvmission.time_search import TimeSearch

    config = load_config(reference_config)
    search = TimeSearch(initial_plan(read_area(reference_area), config))
    start = pair_starts(search, 10, 4, [])[0]
    bounds = width_bounds(10, config)
    first, steps = scan(search, start, bounds, max_steps=2000, stop=lambda c: False, hopeless=0.0)
    assert 0 < steps < 2000 and first.replay_failing < start.replay_failing
    near = 1.01 * first.replay_failing / SCAN_GAIN ** (SCAN_LEVELS - 1)
    _, more = scan(search, start, bounds, max_steps=steps + 24, stop=lambda c: False, hopeless=near)
    assert more > steps


def test_a_plan_met_on_its_map_without_the_replay_margin_says_so(
    reference_config: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No candidate keeps the replay margin (made so here): the search ends on its budget and
    writes its best plan, which meets the requirement on its map, with a warning and
    ``replay_margin`` false in the report."""
    from auvmission.time_search import TimeSearch

    monkeypatch.setattr(TimeSearch, "replay_count", lambda self, cand, cmap: float("inf"))
    area, config = _drifting_box(reference_config)
    with pytest.warns(UserWarning, match="replay --check"):
        survey = plan_survey(area, config, optimize=True, compare=False)
    assert survey.met and survey.report["optimizer"]["replay_margin"] is False
    caveat = survey.report["requirement"]["caveat"]  # what --json says, beside met
    assert caveat.startswith("the plan meets the requirement on its map") and "replay --check" in caveat
    assert "caveat" not in survey.report["optimizer"]
    # the pairs met on the search cells are not said to have passed the check none passed
    pairs = survey.report["optimizer"]["pairs"]
    assert any(p["met"] for p in pairs) and not any(p["confirmed"] for p in pairs)


def test_strict_writes_no_plan_met_on_its_map_only(
    reference_config: Path, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """--strict refuses what the planner itself doubts: a plan met on its map but without the
    replay margin (made so here) is written by ``plan`` with a warning, and by ``plan --strict``
    not at all."""
    from auvmission.area import area_to_geojson
    from auvmission.time_search import TimeSearch

    monkeypatch.setattr(TimeSearch, "replay_count", lambda self, cand, cmap: float("inf"))
    area, _ = _drifting_box(reference_config)
    area_file = tmp_path / "box.geojson"
    area_file.write_text(json.dumps(area_to_geojson(area)))
    toml = tmp_path / "drifting.toml"
    text = reference_config.read_text()
    for key in ("drift_sigma_mps = 0.016", "max_sigma_m = 9.0", "iterations = 3000", "cell_m = [5.0, 1.0]"):
        assert key in text
    toml.write_text(
        text.replace("drift_sigma_mps = 0.016", "drift_sigma_mps = 0.03")
        .replace("max_sigma_m = 9.0", "max_sigma_m = 60.0")
        .replace("iterations = 3000", "iterations = 60")
        .replace("cell_m = [5.0, 1.0]", "cell_m = [10.0, 2.0]")
    )
    runner = CliRunner()
    strict = runner.invoke(
        main, ["plan", str(area_file), "--config", str(toml), "-o", str(tmp_path / "s"), "--strict"]
    )
    assert strict.exit_code == 1, strict.output
    assert "replay --check" in strict.output and "--strict: nothing written" in strict.output
    assert not (tmp_path / "s").exists()
    lenient = runner.invoke(
        main, ["plan", str(area_file), "--config", str(toml), "-o", str(tmp_path / "l"), "--json"]
    )
    assert lenient.exit_code == 0, lenient.output
    report = json.loads(lenient.stdout)
    assert report["requirement"]["met"] is True and report["requirement"]["caveat"]


def test_the_pair_of_the_written_plan_is_the_one_confirmed(reference_config: Path) -> None:
    area, config = _drifting_box(reference_config)
    survey = plan_survey(area, config, optimize=True, compare=False)
    report = survey.report
    assert survey.met and report["optimizer"]["replay_margin"] is True
    assert report["requirement"]["caveat"] == ""
    confirmed = [p for p in report["optimizer"]["pairs"] if p["confirmed"]]
    assert len(confirmed) == 1 and confirmed[0]["met"]
    assert (confirmed[0]["lines"], confirmed[0]["best_fixes"]) == (report["lines"], report["fixes"])
    # the margin in cells: held to at most the count allowed, above the count expected
    count = report["optimizer"]["replay_count"]
    assert count["expected"] + 1.5 * count["clustered_sd"] <= count["held_to"] + 0.01
    assert count["held_to"] <= count["allowed"]
    cells = report["certainty"]["cells"]
    assert count["allowed"] == round(config.requirements.max_min_ratio * cells, 2)


def test_a_plan_met_on_its_cell_centres_but_not_over_the_area_says_so(
    reference_config: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No candidate meets the requirement over the area (points drawn in the cells; made so
    here): the search writes its best plan, which meets it on its cell centres, with a warning
    that says so, and ``area_min_ratio`` in the report."""
    from auvmission.time_search import TimeSearch

    monkeypatch.setattr(TimeSearch, "area_failing", lambda self, cand: 0.5)
    area, config = _drifting_box(reference_config)
    with pytest.warns(UserWarning, match="over the area itself: points drawn in the cells put up to 50.000"):
        survey = plan_survey(area, config, optimize=True, compare=False)
    optimizer = survey.report["optimizer"]
    assert survey.met and optimizer["replay_margin"] is False and optimizer["area_min_ratio"] == 0.5
    assert "over the area itself" in survey.report["requirement"]["caveat"]


def test_the_progress_follows_a_pairs_steps_and_never_goes_back(reference_config: Path) -> None:
    """The progress bar hears of a pair while it is searched, not only when it ends (one pair of
    a large area takes minutes), never goes back, never passes the budget, and ends full."""
    import auvmission.shortest as shortest

    area, config = _drifting_box(reference_config)
    calls: list[tuple[int, int]] = []
    survey = plan_survey(
        area, config, optimize=True, compare=False, progress=lambda d, t: calls.append((d, t))
    )
    pairs = survey.report["optimizer"]["pairs"]
    budget = shortest.PAIR_BUDGETS * config.optimizer.iterations
    done = [d for d, _ in calls]
    assert {t for _, t in calls} == {budget} and done == sorted(done) and done[-1] == budget
    assert len(set(done)) == len(done) and max(done) <= budget
    assert any(0 < d < pairs[0]["steps"] for d in done)  # within the first pair


def test_a_plan_short_because_its_search_ran_out_of_steps_says_so(
    reference_area: Path, reference_config: Path
) -> None:
    """A search that spent its whole step budget before a plan met the requirement may have
    missed one: the shortfall (the warning, report.json, ``--strict``'s error) says so and what
    to raise; a plan short without a search (``--no-optimize``) does not. (With 60 m nominal
    spacing, so that the fix-every-transect baseline misses the requirement too: 22 % below C.)"""
    config = load_config(reference_config).replace("optimizer", iterations=2, cell_m=(25.0, 2.0))
    config = config.replace("survey", spacing_m=60.0)
    area = read_area(reference_area)
    survey = plan_survey(area, config, compare=False)
    optimizer = survey.report["optimizer"]
    assert not survey.met and optimizer["stopped_by"] == "iterations" and optimizer["iterations"] >= 8
    assert optimizer["fallback"] is None
    steps = f"{optimizer['iterations']:,}"
    spent = (
        f"the search spent its whole step budget ({steps} steps; the budget is [optimizer] iterations "
        "= 2 for each of at most 4 pairs of line and surfacing counts)"
    )
    assert spent in survey.shortfall
    assert survey.report["requirement"]["shortfall"] == survey.shortfall
    plain = plan_survey(area, config, optimize=False, compare=False)
    assert not plain.met and "budget" not in plain.shortfall


@pytest.mark.parametrize("budget", ["iterations", "max_cell_evaluations"])
def test_a_search_that_finds_no_plan_meeting_it_writes_the_baseline_that_does(
    reference_area: Path, reference_config: Path, tmp_path: Path, budget: str
) -> None:
    """Found measuring punta-del-este: a search that ran out of its budget wrote its best plan,
    0.343 % below C, where report.json's fix-every-transect baseline met the requirement at 1.3 %
    more mission time. Such a search now writes the baseline (it meets the requirement, with
    the replay margin here), says so on stderr and in ``optimizer.fallback``, and its report's
    shortfall is empty."""
    cfg = tmp_path / "short.toml"
    limit = "iterations = 2" if budget == "iterations" else "iterations = 3000\nmax_cell_evaluations = 1000"
    cfg.write_text(reference_config.read_text().replace("iterations = 3000", limit))
    out = tmp_path / "out"
    args = ["plan", str(reference_area), "--config", str(cfg), "-o", str(out), "--json"]
    result = CliRunner().invoke(main, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    optimizer = report["optimizer"]
    assert optimizer["stopped_by"] == ("iterations" if budget == "iterations" else "work_budget")
    assert optimizer["fallback"] == "fix-every-transect" and optimizer["replay_margin"]
    assert report["requirement"]["met"] and report["requirement"]["shortfall"] == ""
    assert "written: the fix-every-transect baseline" in result.stderr
    [baseline] = [b for b in report["baselines"] if b["name"] == "fix-every-transect"]
    assert baseline["met"] and report["duration_s"] == baseline["duration_s"]
    assert report["fixes"] == baseline["fixes"] == report["transects"] - 1
    # the written mission is that plan: a fix before every transect, as info reads the file
    info = CliRunner().invoke(main, ["info", str(out / "mission.waypoints"), "--json"])
    assert json.loads(info.stdout)["fixes"] == baseline["fixes"]


def test_a_search_that_finds_no_plan_meeting_it_may_write_the_greedy_baseline(tmp_path: Path) -> None:
    """Found by an audit: a short search over a 600 m x 20 m strip wrote its best plan, 10.6 %
    below C where 9 % are allowed, beside a greedy-uniform baseline (the --no-optimize plan)
    that met it and was shorter; only the fix-every-transect baseline was a fallback."""
    from metric_area import narrow_strip_files

    area, cfg = narrow_strip_files(tmp_path, iterations=10)
    args = ["plan", str(area), "--config", str(cfg), "-o", str(tmp_path / "out"), "--json"]
    result = CliRunner().invoke(main, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["optimizer"]["fallback"] == "greedy-uniform" and report["requirement"]["met"]
    [baseline] = [b for b in report["baselines"] if b["name"] == "greedy-uniform"]
    assert baseline["met"] and report["duration_s"] == baseline["duration_s"]
    assert "written: the greedy-uniform baseline (uniform spacing, the greedy surfacings" in result.stderr


def test_the_fallback_writes_the_shorter_of_two_plans_that_meet_it() -> None:
    """Of the search's best and the fix-every-transect baseline: one that meets the requirement
    on its map before one that does not (punta-del-este: the best at 0.343 % below C, the
    baseline at 0.210 %), and of two that meet it the shorter, with the replay margin or not (the
    4 x box of bench_plan.py: its best at 3.94 h without the margin, which a 10,000-run replay
    passed, against its baseline's 4.32 h with it); with the same time, the one with the margin."""
    from auvmission.shortest import fallback_rank

    def chosen(*rows: tuple[bool, bool, float, float, bool]) -> int:
        ranks = [fallback_rank(m, c, d, e, baseline=b) for m, c, d, e, b in rows]
        return ranks.index(min(ranks))

    best_short, baseline_met = (False, False, 9235.0, 0.01, False), (True, False, 9354.0, 0.02, True)
    assert chosen(best_short, baseline_met) == 1
    best_met, baseline_margin = (True, False, 14184.0, 0.002, False), (True, True, 15537.0, 0.0, True)
    assert chosen(best_met, baseline_margin) == 0
    assert chosen((True, False, 100.0, 0.0, False), (True, True, 100.0, 0.1, True)) == 1
    assert chosen((False, False, 100.0, 0.5, False), (False, False, 90.0, 0.1, True)) == 0


def _wide_short_box(reference_config: Path, **optimizer: float) -> tuple[Area, MissionConfig]:
    """A 1 km x 50 m box whose nominal spacing (100 m, 11 lines) is far too wide (a quick search:
    its first line counts fail)."""
    from metric_area import area_from_metres

    config = load_config(reference_config).replace("survey", spacing_m=100.0, angle_deg=0.0)
    config = config.replace("optimizer", iterations=60, cell_m=(5.0, 2.0), **optimizer)
    return area_from_metres([(0, 0), (1000, 0), (1000, 50), (0, 50)]), config


def test_a_walk_stopped_by_the_work_budget_says_so(reference_config: Path) -> None:
    """The work budget (``max_cell_evaluations``) ends the walk after its first line count, which
    fails: report.json says ``work_budget``, not that no line count meets it, and so does the
    shortfall (the 16x box's walk was ended so at 153 lines and reported no_line_count_met)."""
    area, config = _wide_short_box(reference_config, max_cell_evaluations=1.0)
    survey = plan_survey(area, config, compare=False)
    assert len(survey.report["optimizer"]["pairs"]) == 1
    assert not survey.met and survey.report["optimizer"]["stopped_by"] == "work_budget"
    assert "the search spent its work budget ([optimizer] max_cell_evaluations)" in survey.shortfall


def test_a_pair_met_with_another_count_of_surfacings_is_that_pairs_answer(
    reference_area: Path, reference_config: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A pair with no start of its own count starts from the greedy rule's surfacings, which may
    be one more (and until the starts were restricted to the pair's count, the reference's
    10-line, 4-surfacing pair searched 5-surfacing candidates so). A candidate that meets the
    requirement with another count is not the pair's answer: its entry in ``pairs`` says it did
    not meet with its own count and how many its best had, and the candidate is checked when the
    walk comes to its own pair (here the next one), so no plan is written under a pair it does
    not belong to."""
    import auvmission.shortest as shortest

    real = shortest.anneal_pair
    config = load_config(reference_config).replace("optimizer", iterations=200, cell_m=(25.0, 2.0))
    area = read_area(reference_area)
    plain = plan_survey(area, config, compare=False).report["optimizer"]["pairs"]
    walk = plain[: next(i for i, p in enumerate(plain) if p["confirmed"]) + 1]  # not the fewer-lines step
    checked = [p for p in walk if p["steps"] and not p["met"]]
    lines, fixes = checked[-1]["lines"], checked[-1]["fixes"]  # a pair the walk tried and failed
    assert any(p["lines"] == lines and p["fixes"] == fixes + 1 and p["met"] for p in plain)

    def one_more(search, count, k, rng, **kw):  # that pair's search meets with one surfacing more
        return real(search, count, k + 1 if (count, k) == (lines, fixes) else k, rng, **kw)

    monkeypatch.setattr(shortest, "anneal_pair", one_more)
    survey = plan_survey(area, config, compare=False)
    pairs = survey.report["optimizer"]["pairs"]
    entry = next(p for p in pairs if (p["lines"], p["fixes"]) == (lines, fixes))
    assert entry["best_fixes"] == fixes + 1 and entry["met"] is False
    assert all(p["best_fixes"] == p["fixes"] for p in pairs if p["met"])
    assert survey.met and len(survey.plan.surfacings) == fixes + 1
    assert survey.report["lines"] == lines


def test_a_pairs_starts_have_its_count_of_surfacings(reference_area: Path, reference_config: Path) -> None:
    """Where the balanced placement of a pair's count breaks V_max, its start is the greedy
    rule's surfacings, but only on spacings where that rule places the pair's count: on spacings
    found before where it places one more (here the reference's second line 3 m over), that
    start was searched under the pair's name (the reference's 10/4 pair searched 5-surfacing
    candidates so). Only a pair with no start of its count at all starts from the greedy rule's."""
    from auvmission.pair_search import pair_starts
    from auvmission.plan import initial_plan
    from auvmission.spacing import initial_widths, width_bounds
    from auvmission.time_search import TimeSearch

    config = load_config(reference_config)
    search = TimeSearch(initial_plan(read_area(reference_area), config))
    uniform = initial_widths(search.total, 10, width_bounds(10, config), config.survey.edge_offset_m)
    hint = uniform.copy()
    hint[1] += 3.0
    hint[2] -= 3.0
    assert search.balanced_times(search.base_for(hint).last_look_s, 4) is None
    assert (
        search.greedy_count(search.base_for(uniform)) == 4 and search.greedy_count(search.base_for(hint)) == 5
    )
    starts = pair_starts(search, 10, 4, [hint])
    assert starts and all(len(c.positions) == 4 for c in starts)
    fallback = pair_starts(search, 10, 3, [])  # no placement of 3 anywhere: the greedy rule's 4
    assert [len(c.positions) for c in fallback] == [4]


def test_a_pairs_steps_left_go_to_the_starts_no_chain_ran_from(
    reference_area: Path, reference_config: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A pair whose chains (and fine stage) end without meeting the requirement, with steps
    left, anneals from the starts no chain ran from, a chain each (``CHAINS`` = 1 here), within
    the pair's steps (the reference's 10/5 pair met so, from its fourth start)."""
    import auvmission.pair_search as pair_search
    from auvmission.plan import initial_plan
    from auvmission.time_search import TimeSearch

    monkeypatch.setattr(pair_search, "CHAINS", 1)
    monkeypatch.setattr(pair_search, "HOPELESS", math.inf)  # this quick pair is far from it
    calls: list[dict] = []
    real = pair_search.anneal_pair

    def recorded(*args, **kw):
        calls.append(kw)
        return real(*args, **kw)

    monkeypatch.setattr(pair_search, "anneal_pair", recorded)
    config = load_config(reference_config).replace("optimizer", iterations=200, cell_m=(25.0, 2.0))
    search = TimeSearch(initial_plan(read_area(reference_area), config))
    starts = pair_search.pair_starts(search, 10, 4, [])
    hints = [c.widths_m + 0.0 for c in starts]
    rng = np.random.default_rng(1)
    _, _, steps, _ = real(search, 10, 5, rng, verify=True, max_steps=3000, hints=hints)
    first = pair_search.pair_starts(search, 10, 5, hints)
    assert len(first) == 4 and steps < 3000
    rest = [kw for kw in calls if kw.get("refine") is False]
    assert rest and len(rest[0]["starts"]) == 3  # the three starts after the first
    assert [len(kw["starts"]) for kw in rest] == [3, 2, 1][: len(rest)]  # a chain each (CHAINS = 1)
    assert all(kw["max_steps"] < 3000 for kw in rest)


def test_the_scan_and_the_polish_stop_when_the_work_budget_is_spent(
    reference_area: Path, reference_config: Path
) -> None:
    """The work budget (``max_cell_evaluations``) ends a scan and a polish too, not only the
    annealing: spent here by the pair's starts, neither makes a trial (a scan of a large area's
    pair takes thousands of steps; the 16x box's ran on past its budget so). Without the budget
    the same scan goes on to its step limit."""
    from auvmission.pair_search import SCAN_POINTS, pair_starts, polish, scan
    from auvmission.plan import initial_plan
    from auvmission.spacing import width_bounds
    from auvmission.time_search import TimeSearch

    config = load_config(reference_config).replace("optimizer", cell_m=(25.0, 2.0), max_cell_evaluations=1.0)
    search = TimeSearch(initial_plan(read_area(reference_area), config))
    start = pair_starts(search, 10, 5, [])[0]
    assert search.exhausted and len(start.positions) == 5
    bounds = width_bounds(10, config)
    _, steps = scan(search, start, bounds, max_steps=500, stop=lambda c: False)
    assert steps == 0
    _, polished = polish(search, start, bounds, max_steps=500, stop=lambda c: False)
    assert polished == 0
    unbounded = TimeSearch(
        initial_plan(read_area(reference_area), config.replace("optimizer", max_cell_evaluations=0.0))
    )
    _, steps = scan(
        unbounded, pair_starts(unbounded, 10, 5, [])[0], bounds, max_steps=40, stop=lambda c: False
    )
    assert steps >= 40 > SCAN_POINTS


def _column_map(probability_of, cell_m: tuple[float, float] = (5.0, 1.0)):
    """A 200 m x 10 m box's map with P set per cell by ``probability_of(i, j)`` (i along, j across)."""
    from shapely.geometry import box

    from auvmission.certainty import CertaintyMap
    from auvmission.workspace import make_workspace

    ws = make_workspace(box(0.0, 0.0, 10.0, 200.0), 0.0, cell_m)  # transects run north: u along y
    i, j = ws.ij
    prob = np.array([probability_of(int(a), int(b)) for a, b in zip(i, j, strict=True)], float)
    n = len(prob)
    return CertaintyMap("correlated", ws, prob, np.zeros(n), np.ones(n, bool), np.array([5.0]), 0.9975)


def test_the_replay_spread_takes_the_cells_of_a_column_stretch_as_one() -> None:
    """Neighbouring cells of a column are seen by the same legs: a replay finds them below C
    together. The spread sums their standard deviations within an unbroken stretch of a column,
    and adds the stretches' variances; isolated cells add as independent ones, cells far from C
    add nothing. A plan whose count keeps the independent margin but not the clustered one is
    not confirmed (a 6,000-cell plan that kept the first failed 2 of 12 replays)."""
    from auvmission.time_search import (
        CLUSTER_SIGMAS,
        _binomial_expected,
        clustered_replay_spread,
        found_below_probability,
        replay_held_count,
    )

    near = 0.9975 + 0.0002  # a cell a 10,000-run replay finds below C now and then
    b = float(found_below_probability(np.array([near]), 0.9975, 10_000)[0])
    one = math.sqrt(b * (1 - b))
    # one column all near C (40 cells of 5 m): one stretch
    column = _column_map(lambda i, j: near if j == 3 else 1.0)
    assert clustered_replay_spread(column, 10_000) == pytest.approx(40 * one, rel=1e-9)
    # every other cell of that column: none touch, so they add as independent cells
    isolated = _column_map(lambda i, j: near if j == 3 and i % 2 == 0 else 1.0)
    assert clustered_replay_spread(isolated, 10_000) == pytest.approx(math.sqrt(20) * one, rel=1e-9)
    assert clustered_replay_spread(_column_map(lambda i, j: 1.0), 10_000) == 0.0
    # two columns side by side are two clusters, not one
    two = _column_map(lambda i, j: near if j in (3, 4) else 1.0)
    assert clustered_replay_spread(two, 10_000) == pytest.approx(math.sqrt(2) * 40 * one)
    # the margin is the clustered one where it is the larger (about the binomial expected count)
    mean = expected_replay_failures(column.probability, 0.9975, 10_000)
    independent = expected_replay_failures(column.probability, 0.9975, 10_000, sigmas=2.0)
    assert _binomial_expected(column) == pytest.approx(40 * b)
    clustered = _binomial_expected(column) + CLUSTER_SIGMAS * clustered_replay_spread(column, 10_000)
    assert clustered > max(independent, mean / 0.8)
    assert replay_held_count(column) == pytest.approx(clustered)


def _box_plan(width_m: float, length_m: float, *, compare: bool = True, **changes: dict[str, object]):
    """plan_survey of a box (metres east and north off Leixoes) with the reference's mission
    file, its sections changed as given."""
    from metric_area import area_from_metres

    config = load_config(Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml")
    for section, values in changes.items():
        config = config.replace(section, **values)
    area = area_from_metres([(0.0, 0.0), (width_m, 0.0), (width_m, length_m), (0.0, length_m)])
    return plan_survey(area, config, compare=compare)


def test_one_line_fewer_with_many_more_surfacings_is_tried_where_a_surfacing_is_cheap() -> None:
    """Found by an audit: 5 m deep with a 10 s fix wait a surfacing costs about 30 s where a line
    costs 600 s, and line counts below the fewest that met the requirement with 2 spare
    surfacings were never tried: 6 lines with 7 surfacings (3,921 s) were written where 5 with
    14 took 3,534 s. Fewer lines are tried with the most surfacings that keep them shorter,
    then the fewest that meet it, and the plan written is shorter than the walk's and meets
    the requirement, checked by evaluate's map."""
    from auvmission.area import area_from_rings
    from auvmission.certainty import certainty_map

    config = load_config(Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml")
    config = config.replace("survey", depth_m=5.0).replace("vehicle", surface_wait_s=10.0)
    config = config.replace("optimizer", cell_m=(25.0, 2.0))
    east, north = -8.74567335243553, 41.201800990544804  # 1,200 m x 200 m off Leixoes (the audit's)
    ring = [(-8.76, 41.2), (east, 41.2), (east, north), (-8.76, north), (-8.76, 41.2)]
    survey = plan_survey(area_from_rings([(ring, [])]), config, compare=False)
    pairs = survey.report["optimizer"]["pairs"]
    walk = next(p for p in pairs if p["confirmed"])
    assert survey.met and survey.report["lines"] < walk["lines"]
    assert survey.timeline.duration_s < walk["estimated_duration_s"]
    config = survey.plan.config
    cmap = certainty_map(prepare(survey.timeline, survey.plan.area_xy, config), config)
    assert cmap.min_ratio <= config.requirements.max_min_ratio
    assert not len(sonar_sigma_violations(survey.timeline, EvaluationSetting.from_config(config).model, 9.0))


def test_a_pair_too_long_for_the_endurance_rules_out_no_shorter_pair() -> None:
    """Found by an audit: with 1,440 s of usable endurance the probe of 8 lines with 4
    surfacings (1,749 s) failed on its budget and ruled out every pair with no more lines and
    surfacings, so more lines were tried and 7 with 1 (1,224 s, which meets the requirement)
    never: the area was cut into a campaign. Pairs too long to fit are not searched."""
    survey = _box_plan(300.0, 250.0, survey={"angle_deg": 0.0}, vehicle={"endurance_s": 1800.0})
    assert survey.met and survey.summary.feasibility.feasible
    usable = survey.plan.config.vehicle.usable_endurance_s
    assert survey.timeline.duration_s <= usable
    assert all(p["estimated_duration_s"] <= 1.02 * usable for p in survey.report["optimizer"]["pairs"])


def test_a_baseline_is_met_only_with_its_legs_within_max_sigma_and_a_shorter_one_is_written() -> None:
    """Found by an audit: report.json's fix-every-transect baseline said met where its sonar
    legs passed max_sigma_m = 2 m (MinRatio alone was tested); and with 20 steps a pair the
    search confirmed (2,448 s) was written beside a baseline that met the requirement with the
    replay margin in 2,201 s. A baseline's met holds the sigma rule and the budgets too, and a
    shorter baseline that meets it fully is written instead (optimizer.fallback names it)."""
    strict = _box_plan(300.0, 250.0, survey={"angle_deg": 0.0}, navigation={"max_sigma_m": 2.0})
    for baseline in strict.baselines:
        if baseline.met:
            assert baseline.summary.duration_s >= strict.timeline.duration_s - 1e-6
    every = next(b for b in strict.baselines if b.name == "fix-every-transect")
    assert every.min_ratio <= 0.0025 and not every.met  # its legs pass 2 m
    with pytest.warns(
        AuvMissionWarning, match="written: the fix-every-transect baseline .* shorter than the search"
    ):
        short = _box_plan(
            300.0,
            250.0,
            survey={"angle_deg": 0.0},
            navigation={"drift_sigma_mps": 0.04},
            optimizer={"iterations": 20},
        )
    assert short.report["optimizer"]["fallback"] == "fix-every-transect"
    met = [b for b in short.baselines if b.met]
    assert short.met and met
    assert short.timeline.duration_s <= min(b.summary.duration_s for b in met) + 1e-3


def test_a_max_sigma_no_placement_keeps_is_not_searched() -> None:
    """Found by an audit: with max_sigma_m = 0.6 m the error passes it within one descent after
    a fix, so no plan meets the requirement, and the walk searched for minutes (2 min 42 s on a
    small box) before it said so. It is not searched: the baselines are mapped, and the plan
    falls short, saying why."""
    with pytest.warns(AuvMissionWarning, match="cannot be kept on every sonar leg"):
        survey = _box_plan(300.0, 250.0, survey={"angle_deg": 0.0}, navigation={"max_sigma_m": 0.6})
    optimizer = survey.report["optimizer"]
    assert optimizer["stopped_by"] == "max_sigma_unreachable" and optimizer["pairs"] == []
    assert optimizer["fallback"] == "fix-every-transect" and not survey.met
    assert "pass max_sigma_m = 0.6 m" in survey.shortfall


def test_pairs_too_long_for_the_battery_or_all_pairs_are_said_so() -> None:
    """Found by a later audit: the battery was not held like the endurance (a probe of 7 lines
    with 3 surfacings, 76 Wh of 73.6, ruled out 7 with 2, 71.5 Wh, which meets the requirement);
    and where every pair was too long to search, no candidate was made and the fallback failed
    an assertion ("a bug in auvmission")."""
    survey = _box_plan(300.0, 250.0, vehicle={"battery_wh": 92.0}, optimizer={"iterations": 200})
    assert survey.met and survey.report["lines"] == 7
    assert survey.summary.energy_wh <= survey.plan.config.vehicle.usable_battery_wh
    narrow = _box_plan(
        300.0,
        250.0,
        compare=False,
        survey={"spacing_m": 60.0},
        vehicle={"endurance_s": 1268.0},
        optimizer={"iterations": 200, "max_overlap": 0.05},
    )
    optimizer = narrow.report["optimizer"]
    assert not narrow.met and optimizer["stopped_by"] == "no_pair_fits" and optimizer["pairs"] == []
