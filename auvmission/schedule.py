"""Sorties assigned to vehicles so that the campaign ends as early as it can (makespan).

A vehicle flies its sorties one after another with ``turnaround_s`` between two of them
(recovery, battery swap, data download), so a vehicle given sorties S ends at
``sum(duration_s[S]) + (len(S) - 1) * turnaround_s``. Minimising the largest end over the vehicles
is identical-machine scheduling (P||Cmax) with every job lengthened by one turnaround: NP-hard in
general, small in practice. :func:`assign_sorties` solves it exactly by depth-first branch and
bound when there are at most :data:`EXACT_SORTIES` sorties, and otherwise takes the longest-first
(LPT) assignment and improves it by moving and swapping sorties between the latest vehicle and the
others until no move shortens the campaign. Both are deterministic. The lower bound
``max(longest job, total / vehicles)`` is returned too, so a report can say how far from optimal a
heuristic answer can be.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from auvmission.errors import InputError

__all__ = ["EXACT_SORTIES", "Schedule", "assign_sorties"]

#: Up to this many sorties the assignment is exact (branch and bound).
EXACT_SORTIES = 16
#: Node budget of the branch and bound; past it the best assignment found so far is kept.
MAX_NODES = 200_000


@dataclass(frozen=True, slots=True)
class Schedule:
    """Sorties per vehicle, in flying order, with their start times and the campaign's length.

    ``sorties[v]`` lists the indices of the sorties vehicle ``v`` flies, ``start_s[v]`` their
    start times; ``makespan_s`` is the latest end; ``lower_bound_s`` no assignment can beat;
    ``exact`` whether the makespan is proven optimal.
    """

    sorties: tuple[tuple[int, ...], ...]
    start_s: tuple[tuple[float, ...], ...]
    end_s: tuple[float, ...]
    makespan_s: float
    lower_bound_s: float
    exact: bool


def _lower_bound(jobs: Sequence[float], vehicles: int) -> float:
    return max(max(jobs), sum(jobs) / vehicles) if jobs else 0.0


def _lpt(jobs: Sequence[float], order: Sequence[int], vehicles: int) -> list[list[int]]:
    loads = [0.0] * vehicles
    groups: list[list[int]] = [[] for _ in range(vehicles)]
    for j in order:
        v = min(range(vehicles), key=lambda k: (loads[k], k))
        groups[v].append(j)
        loads[v] += jobs[j]
    return groups


def _improve(jobs: Sequence[float], groups: list[list[int]]) -> list[list[int]]:
    """Move or swap one sortie of the latest vehicle while that lowers the two loads' maximum."""
    eps = 1e-9
    while True:
        loads = [sum(jobs[j] for j in g) for g in groups]
        worst = max(range(len(groups)), key=lambda k: (loads[k], -k))
        best_gain = eps
        best_move: tuple[int, int, int | None] | None = None
        for other in range(len(groups)):
            if other == worst:
                continue
            pair_max = max(loads[worst], loads[other])
            for a in groups[worst]:
                gain = pair_max - max(loads[worst] - jobs[a], loads[other] + jobs[a])
                if gain > best_gain:
                    best_gain, best_move = gain, (other, a, None)
                for b in groups[other]:
                    delta = jobs[a] - jobs[b]
                    if delta <= 0:
                        continue
                    gain = pair_max - max(loads[worst] - delta, loads[other] + delta)
                    if gain > best_gain:
                        best_gain, best_move = gain, (other, a, b)
        if best_move is None:
            return groups
        target, moved, swapped = best_move
        groups[worst].remove(moved)
        groups[target].append(moved)
        if swapped is not None:
            groups[target].remove(swapped)
            groups[worst].append(swapped)


def _branch_and_bound(
    jobs: Sequence[float], order: Sequence[int], vehicles: int, incumbent: list[list[int]]
) -> tuple[list[list[int]], bool]:
    best = [list(g) for g in incumbent]
    best_value = max(sum(jobs[j] for j in g) for g in best)
    bound = _lower_bound(jobs, vehicles)
    loads = [0.0] * vehicles
    groups: list[list[int]] = [[] for _ in range(vehicles)]
    nodes = 0
    complete = True

    def search(depth: int) -> None:
        nonlocal best, best_value, nodes, complete
        if best_value <= bound + 1e-9:
            return
        nodes += 1
        if nodes > MAX_NODES:
            complete = False
            return
        if depth == len(order):
            value = max(loads)
            if value < best_value - 1e-9:
                best_value, best = value, [list(g) for g in groups]
            return
        job = order[depth]
        seen: set[float] = set()
        for v in range(vehicles):
            if loads[v] in seen:  # vehicles with equal loads are interchangeable
                continue
            seen.add(loads[v])
            if loads[v] + jobs[job] >= best_value - 1e-9:
                continue
            loads[v] += jobs[job]
            groups[v].append(job)
            search(depth + 1)
            groups[v].pop()
            loads[v] -= jobs[job]

    search(0)
    return best, complete


def assign_sorties(duration_s: Sequence[float], *, vehicles: int, turnaround_s: float = 1800.0) -> Schedule:
    """Assign sorties to vehicles to minimise the campaign's length.

    Parameters
    ----------
    duration_s
        Each sortie's duration, launch to recovery (transits included), s.
    vehicles
        How many vehicles fly the campaign (>= 1).
    turnaround_s
        Time between two sorties of one vehicle, s (>= 0).

    Returns
    -------
    Schedule
        Each vehicle's sorties in flying order (by sortie index, so neighbouring blocks are
        flown in turn), their start times and the makespan.

    Examples
    --------
    >>> s = assign_sorties([3.0, 3.0, 2.0, 2.0, 2.0], vehicles=2, turnaround_s=0.0)
    >>> s.makespan_s, s.exact
    (6.0, True)
    """
    if vehicles < 1:
        raise InputError(f"vehicles = {vehicles} must be >= 1")
    if not (math.isfinite(turnaround_s) and turnaround_s >= 0):
        raise InputError(f"turnaround_s = {turnaround_s} must be a finite number >= 0")
    if any(not (math.isfinite(d) and d >= 0) for d in duration_s):
        raise InputError("every sortie duration must be a finite number >= 0")
    # a vehicle's end = sum of (duration + turnaround) over its sorties, less one turnaround
    jobs = [float(d) + turnaround_s for d in duration_s]
    order = sorted(range(len(jobs)), key=lambda j: (-jobs[j], j))
    groups = _improve(jobs, _lpt(jobs, order, vehicles))
    exact = False
    if len(jobs) <= EXACT_SORTIES:
        groups, exact = _branch_and_bound(jobs, order, vehicles, groups)
    groups = sorted((sorted(g) for g in groups), key=lambda g: g[0] if g else math.inf)
    starts: list[tuple[float, ...]] = []
    ends: list[float] = []
    for g in groups:
        t, row = 0.0, []
        for j in g:
            row.append(t)
            t += float(duration_s[j]) + turnaround_s
        starts.append(tuple(row))
        ends.append(t - turnaround_s if g else 0.0)
    lower = max(_lower_bound(jobs, vehicles) - turnaround_s, max(duration_s, default=0.0))
    makespan = max(ends, default=0.0)
    return Schedule(
        sorties=tuple(tuple(g) for g in groups),
        start_s=tuple(starts),
        end_s=tuple(ends),
        makespan_s=makespan,
        lower_bound_s=min(lower, makespan),
        exact=exact or makespan <= lower + 1e-9,
    )
