"""Sortie assignment: exact against brute force on small campaigns, bounded on large ones."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvmission.schedule import EXACT_SORTIES, assign_sorties


def brute_force(durations: list[float], vehicles: int, turnaround: float) -> float:
    best = np.inf
    for owners in itertools.product(range(vehicles), repeat=len(durations)):
        ends = []
        for v in range(vehicles):
            mine = [d for d, o in zip(durations, owners, strict=True) if o == v]
            ends.append(sum(mine) + max(len(mine) - 1, 0) * turnaround)
        best = min(best, max(ends))
    return float(best)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    durations=st.lists(st.integers(1, 40).map(lambda m: 300.0 * m), min_size=1, max_size=7),
    vehicles=st.integers(1, 3),
    turnaround=st.sampled_from([0.0, 1800.0]),
)
def test_small_campaigns_are_assigned_optimally(durations, vehicles, turnaround) -> None:
    schedule = assign_sorties(durations, vehicles=vehicles, turnaround_s=turnaround)
    assert schedule.exact
    assert schedule.makespan_s == pytest.approx(brute_force(durations, vehicles, turnaround))
    flown = sorted(j for g in schedule.sorties for j in g)
    assert flown == list(range(len(durations)))


@pytest.mark.parametrize("vehicles", [1, 2, 3, 4])
def test_times_are_consistent_and_within_the_lpt_bound(vehicles: int) -> None:
    rng = np.random.default_rng(vehicles)
    durations = rng.uniform(3600, 4 * 3600, 3 * EXACT_SORTIES).tolist()
    turnaround = 1800.0
    schedule = assign_sorties(durations, vehicles=vehicles, turnaround_s=turnaround)
    assert sorted(j for g in schedule.sorties for j in g) == list(range(len(durations)))
    for group, starts, end in zip(schedule.sorties, schedule.start_s, schedule.end_s, strict=True):
        expected = 0.0
        for j, start in zip(group, starts, strict=True):
            assert start == pytest.approx(expected)
            expected += durations[j] + turnaround
        assert end == pytest.approx(expected - turnaround)
    assert schedule.makespan_s == pytest.approx(max(schedule.end_s))
    assert schedule.lower_bound_s <= schedule.makespan_s <= 4 / 3 * (schedule.lower_bound_s + turnaround)


def test_more_vehicles_than_sorties() -> None:
    schedule = assign_sorties([100.0, 50.0], vehicles=4, turnaround_s=10.0)
    assert schedule.makespan_s == 100.0
    assert sum(1 for g in schedule.sorties if g) == 2


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"vehicles": 0}, "vehicles"), ({"vehicles": 1, "turnaround_s": -1.0}, "turnaround")],
)
def test_bad_arguments(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        assign_sorties([1.0], **kwargs)
