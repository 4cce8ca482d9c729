"""Two vehicles kept apart: the closest approach of every two vehicles' missions flown at the
same time, and a campaign's schedule with sorties held back until no two pass near each other
(:func:`deconflict`; found by an audit: neighbouring blocks share their seam overlap, and two
vehicles flew them at once, 14 m apart at the same depth).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from auvmission.schedule import Schedule
from auvmission.timeline import Timeline

if TYPE_CHECKING:
    from auvmission.campaign import Sortie

__all__ = [
    "APPROACH_STEP_S",
    "HOLD_STEP_S",
    "SEPARATION_SIGMAS",
    "VERTICAL_SEPARATION_M",
    "Approach",
    "Hold",
    "closest_approach",
    "deconflict",
    "separation_limit_m",
]

#: Vehicles whose planned paths come within this many of their navigation errors' combined
#: sigma (``max_sigma_m`` each, the most a plan allows) ...
SEPARATION_SIGMAS = 3.0
#: ... horizontally, at depths closer than this (m), at the same time, are said to pass near
#: each other (found by an audit: two vehicles on neighbouring blocks, in the water together,
#: passed 14 m apart at the same depth in the blocks' shared seam).
VERTICAL_SEPARATION_M = 5.0
#: The time step (s) of the closest-approach check.
APPROACH_STEP_S = 1.0
#: Two missions that overlap in time by less than this (s) only touch: one ends as the other starts.
TOUCHING_S = 1e-3


def separation_limit_m(max_sigma_m: float) -> float:
    """The distance under which two vehicles pass near each other: ``SEPARATION_SIGMAS`` sigma
    of two independent errors at ``max_sigma_m`` each.

    >>> round(separation_limit_m(9.0), 3)
    38.184
    """
    return SEPARATION_SIGMAS * math.sqrt(2.0) * max_sigma_m


@dataclass(frozen=True)
class Approach:
    """The closest approach of two vehicles' missions flown at the same time (campaign.json's
    ``schedule.closest_approach``): their sorties (indices), when (campaign time, s), the
    horizontal distance and the depth difference there (m), and the distance under which they
    are said to pass near each other."""

    sorties: tuple[int, int]
    t_s: float
    distance_m: float
    depth_difference_m: float
    limit_m: float

    @property
    def near(self) -> bool:
        return self.distance_m < self.limit_m

    def to_dict(self, names: tuple[str, ...]) -> dict[str, object]:
        return {
            "sorties": [names[self.sorties[0]], names[self.sorties[1]]],
            "t_s": round(self.t_s, 3),
            "distance_m": round(self.distance_m, 3),
            "depth_difference_m": round(self.depth_difference_m, 3),
            "limit_m": round(self.limit_m, 3),
            "near": self.near,
        }


def _positions(timeline: Timeline, t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Where a timeline's vehicle is (x, y) and how deep, at times ``t`` (within the timeline)."""
    k = np.clip(np.searchsorted(timeline.t1_s, t, side="left"), 0, len(timeline.t1_s) - 1)
    span = timeline.t1_s[k] - timeline.t0_s[k]
    f = np.where(span > 0, (t - timeline.t0_s[k]) / np.where(span > 0, span, 1.0), 1.0)
    f = np.clip(f, 0.0, 1.0)[:, None]
    xy = timeline.xy0[k] + f * (timeline.xy1[k] - timeline.xy0[k])
    depth = timeline.depth0_m[k] + f[:, 0] * (timeline.depth1_m[k] - timeline.depth0_m[k])
    if timeline.terrain_alt_m is not None:  # such a leg follows the seabed between its ends:
        # its depth there is not known here (found by an audit: a leg over a ridge, read as
        # straight, was 35 m too deep at the crest), so it is taken as any other's
        depth = np.where(np.isfinite(timeline.terrain_alt_m[k]), np.nan, depth)
    return xy, depth


def _mission_windows(sorties: tuple[Sortie, ...], schedule: Schedule) -> dict[int, tuple[int, float]]:
    """Sortie index -> (vehicle, campaign time its mission starts: its start plus its transit out)."""
    when: dict[int, tuple[int, float]] = {}
    for v, (group, starts) in enumerate(zip(schedule.sorties, schedule.start_s, strict=True)):
        for k, t in zip(group, starts, strict=True):
            when[k] = (v, t + sorties[k].transit_out_s)
    return when


def _pair_approach(
    sorties: tuple[Sortie, ...], i: int, start_i: float, j: int, start_j: float, limit_m: float
) -> Approach | None:
    """The closest approach of two missions started at the given campaign times (None: they are
    never in the water together, or never at depths within ``VERTICAL_SEPARATION_M``)."""
    ti, tj = sorties[i].survey.timeline, sorties[j].survey.timeline
    if not len(ti.t1_s) or not len(tj.t1_s):
        return None
    lo, hi = max(start_i, start_j), min(start_i + ti.duration_s, start_j + tj.duration_s)
    if hi < lo + TOUCHING_S:  # one ends as the other starts (found by an audit: held a minute
        return None  # for 0.4 ms of overlap, the rounding of two equal sorties' times)
    times = np.append(np.arange(lo, hi, APPROACH_STEP_S), hi)
    xy_i, d_i = _positions(ti, times - start_i)
    xy_j, d_j = _positions(tj, times - start_j)
    dz = np.abs(d_i - d_j)
    apart = dz >= VERTICAL_SEPARATION_M  # False where a depth is not known (NaN)
    dist = np.where(apart, np.inf, np.hypot(*(xy_i - xy_j).T))
    m = int(dist.argmin())
    if not math.isfinite(dist[m]):
        return None
    return Approach((i, j), float(times[m]), float(dist[m]), float(np.nan_to_num(dz[m], nan=0.0)), limit_m)


def _approaches(sorties: tuple[Sortie, ...], schedule: Schedule, max_sigma_m: float) -> list[Approach]:
    """The closest approach of every two vehicles' missions in the water together."""
    when = _mission_windows(sorties, schedule)
    limit = separation_limit_m(max_sigma_m)
    found = []
    ordered = sorted(when)
    for a, i in enumerate(ordered):
        for j in ordered[a + 1 :]:
            if when[i][0] != when[j][0]:
                approach = _pair_approach(sorties, i, when[i][1], j, when[j][1], limit)
                if approach is not None:
                    found.append(approach)
    return found


def closest_approach(sorties: tuple[Sortie, ...], schedule: Schedule, max_sigma_m: float) -> Approach | None:
    """The closest approach, at depths within ``VERTICAL_SEPARATION_M``, of two vehicles whose
    missions are flown at the same time (each from its start plus its outbound transit; the
    transits themselves, on the surface from and to the launch point, are not counted), sampled
    every ``APPROACH_STEP_S``; None when no two vehicles' missions overlap in time."""
    found = _approaches(sorties, schedule, max_sigma_m)
    return min(found, key=lambda a: (a.distance_m, a.t_s)) if found else None


#: A sortie whose mission would pass near another vehicle's is held back by this step (s) at a
#: time, until it passes clear of it (:func:`deconflict`).
HOLD_STEP_S = 60.0


@dataclass(frozen=True)
class Hold:
    """A sortie held back (``held_s``, in all) so that it passes clear of another (``clear_of``);
    a sortie held for two others has a hold for each."""

    sortie: int
    held_s: float
    clear_of: int


def deconflict(
    sorties: tuple[Sortie, ...], schedule: Schedule, max_sigma_m: float
) -> tuple[Schedule, tuple[Hold, ...]]:
    """The schedule with sorties held back until no two vehicles pass near each other (closer
    than ``SEPARATION_SIGMAS`` times their combined error at ``max_sigma_m``, at depths within
    ``VERTICAL_SEPARATION_M``; found by an audit: neighbouring blocks share their seam overlap,
    and two vehicles flew them at once, 14 m apart at the same depth). Of the two sorties of the
    earliest such approach, the one whose mission starts later (the later sortie of equal starts)
    is held back by ``HOLD_STEP_S`` steps until the two pass clear (at the latest, until the
    other's mission has ended), with the sorties its vehicle flies after it; then again, until
    no approach is near. The holds may lengthen the campaign; the schedule is then no longer
    said to be optimal."""
    limit = separation_limit_m(max_sigma_m)
    starts = [list(row) for row in schedule.start_s]
    place = {k: (v, p) for v, group in enumerate(schedule.sorties) for p, k in enumerate(group)}
    held: dict[tuple[int, int], float] = {}  # (sortie, clear of) -> held
    current = schedule
    for _ in range(4 * len(sorties) ** 2 + 4):
        near = [a for a in _approaches(sorties, current, max_sigma_m) if a.near]
        if not near:
            break
        first = min(near, key=lambda a: (a.t_s, a.sorties))
        when = _mission_windows(sorties, current)
        i, j = first.sorties
        k, other = (j, i) if (when[j][1], j) > (when[i][1], i) else (i, j)
        other_end = when[other][1] + sorties[other].survey.timeline.duration_s
        delay = HOLD_STEP_S
        while when[k][1] + delay < other_end:
            after = _pair_approach(sorties, k, when[k][1] + delay, other, when[other][1], limit)
            if after is None or not after.near:
                break
            delay += HOLD_STEP_S
        v, p = place[k]
        for q in range(p, len(starts[v])):
            starts[v][q] += delay
        held[(k, other)] = held.get((k, other), 0.0) + delay
        current = _with_starts(schedule, starts, sorties)
    holds = tuple(Hold(k, held[(k, other)], other) for k, other in sorted(held))
    return current, holds


def _with_starts(schedule: Schedule, starts: list[list[float]], sorties: tuple[Sortie, ...]) -> Schedule:
    ends = tuple(
        (row[-1] + sorties[group[-1]].duration_s) if group else 0.0
        for group, row in zip(schedule.sorties, starts, strict=True)
    )
    makespan = max(ends, default=0.0)
    return dataclasses.replace(
        schedule,
        start_s=tuple(tuple(row) for row in starts),
        end_s=ends,
        makespan_s=makespan,
        exact=schedule.exact and makespan <= schedule.makespan_s + 1e-9,
    )
