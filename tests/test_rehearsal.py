from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box
from test_replay import ORIGIN, PROJ, _config, _wpl

from auvmission.certainty import certainty_map, prepare
from auvmission.formats import parse_waypoints
from auvmission.rehearsal import (
    _linear_flight,
    fewest_misses,
    found_below_probability,
    rehearse_replays,
)
from auvmission.replay import replay_job, replay_timeline, seen_in_runs
from auvmission.setting import EvaluationSetting
from auvmission.timeline import build_timeline

LEGS = [(0.0, 0.0), (0.0, 300.0), (60.0, 300.0), (60.0, 0.0)]
AREA = box(ORIGIN[0] - 30, ORIGIN[1], ORIGIN[0] + 90, ORIGIN[1] + 300)


def _timeline(cfg):
    return build_timeline(parse_waypoints(_wpl(LEGS)), PROJ, cfg.vehicle)


@settings(max_examples=200, deadline=None)
@given(runs=st.integers(1, 20_000), certainty=st.floats(0.01, 1.0))
def test_fewest_misses_is_the_replays_own_rule(runs: int, certainty: float) -> None:
    """A replay finds a cell below C when hits / runs < C (``Replay.min_ratio``)."""
    fewest = fewest_misses(runs, certainty)
    assert fewest >= 1
    if fewest <= runs:
        assert (runs - fewest) / runs < certainty
    assert (runs - (fewest - 1)) / runs >= certainty


def test_found_below_probability_matches_binomial_draws() -> None:
    rng = np.random.default_rng(3)
    runs, certainty = 10_000, 0.9975
    prob = np.array([0.999, 0.998, 0.9975, 0.997, 0.996])
    draws = rng.binomial(runs, 1.0 - prob[:, None], size=(len(prob), 100_000))
    measured = ((runs - draws) / runs < certainty).mean(axis=1)
    expected = found_below_probability(prob, certainty, runs)
    se = np.sqrt(np.maximum(expected * (1 - expected), 1e-6) / draws.shape[1])
    assert np.all(np.abs(measured - expected) <= 5 * se)


def test_the_linear_flight_sees_each_cell_as_often_as_the_replay() -> None:
    """The rehearsal's matrix flight (fix and bias error) against the replay's sample paths and
    the exact correlated map: each cell's share of runs that see it, within Monte Carlo error."""
    cfg = _config(fix_sigma_m=1.0, drift_sigma_mps=0.04)
    setting = EvaluationSetting.from_config(cfg)
    evaluation = prepare(_timeline(cfg), AREA, cfg, setting=setting)
    job = replay_job(evaluation, setting)
    job = job.restricted(np.ones(job.cells, bool))
    runs = 10_000
    fast = _linear_flight(job)(runs, np.random.default_rng(1)).mean(axis=0)
    paths = seen_in_runs(job, runs, np.random.default_rng(2)).mean(axis=0)
    exact = certainty_map(evaluation, cfg, setting=setting, observations="correlated").probability
    se = np.sqrt(np.maximum(exact * (1 - exact), 1e-4) / runs)
    assert np.all(np.abs(fast - exact) <= 5 * se)
    assert np.all(np.abs(paths - exact) <= 5 * se)
    assert exact.min() < 0.9 < exact.max()  # cells seen in some runs only: the case is not trivial


@pytest.mark.parametrize("random_walk", [0.0, 0.02], ids=["bias", "random-walk"])
def test_rehearsed_counts_are_distributed_as_real_replays_counts(random_walk: float) -> None:
    """The counts of cells below C that rehearsed replays find (the cells near C flown, the
    others counted as the map has them) against the counts of whole replays, seed by seed."""
    cfg = _config(fix_sigma_m=1.0, drift_sigma_mps=0.04, random_walk_m2ps=random_walk)
    cfg = cfg.replace("requirements", certainty=0.99).replace("optimizer", cell_m=(10.0, 2.0))
    timeline, runs, replays = _timeline(cfg), 1_000, 40
    rehearsal = rehearse_replays(timeline, AREA, cfg, replays=replays, runs=runs, seed=5)
    real = np.array(
        [
            int((replay_timeline(timeline, AREA, cfg, runs=runs, seed=s, workers=1).probability < 0.99).sum())
            for s in range(replays)
        ]
    )
    ours = rehearsal.counts
    assert 0 < rehearsal.near < rehearsal.cells
    assert ours.std() > 1 and real.std() > 1  # the counts vary: the comparison means something
    se = np.sqrt(ours.var(ddof=1) / replays + real.var(ddof=1) / replays)
    assert abs(ours.mean() - real.mean()) <= 4 * se
    assert abs(rehearsal.expected - real.mean()) <= 4 * real.std(ddof=1) / np.sqrt(replays)
    assert 0.6 <= ours.std() / real.std() <= 1.6


def test_a_rehearsal_counts_failed_checks_as_the_replay_check() -> None:
    from auvmission.rehearsal import Rehearsal

    r = Rehearsal(np.array([9, 10, 11, 30]), 1_000, 0.01, 40, 1_000, 12.0)
    assert r.allowed == 10.0 and r.failed == 2 and r.failure_share == 0.5
    lo, hi = r.failure_interval()
    assert lo < 0.5 < hi
    assert r.to_dict()["failed"] == 2
