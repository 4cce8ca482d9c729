"""What a flown :class:`~auvmission.timeline.Timeline` tells: which legs carry sonar data, the
mission's dominant transect direction, the 1-sigma position error along it and when each item is
reached.

The certainty map, the surfacing search, the checker and the replay read a timeline only through
these queries (and the timeline's own properties). Tests: ``tests/test_timeline_queries.py``; the
sonar legs of real missions also in ``tests/test_timeline.py``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from auvmission.config import PayloadConfig
from auvmission.enums import SonarLegs
from auvmission.errors import InputError
from auvmission.navigation import NavigationModel
from auvmission.timeline import SURFACE_DEPTH_M, Timeline

__all__ = [
    "MAX_PROFILE_SAMPLES",
    "MAX_SONAR_SLOPE",
    "PARALLEL_TOLERANCE_DEG",
    "dominant_heading_deg",
    "flown_path",
    "last_look_tau_s",
    "length_share_along",
    "logging_legs",
    "mean_sigma_m",
    "near_parallel_left_out",
    "sigma_profile",
    "sonar_legs",
    "submerged_legs",
    "vertex_times_s",
]


#: Sonar legs are those within this many degrees of the mission's dominant transect direction.
PARALLEL_TOLERANCE_DEG = 10.0
#: The dominant direction is the mean of the legs within this many degrees of the direction that
#: holds the most leg length (the transects): a long connecting leg a few degrees off them, which
#: is still a sonar leg, does not turn the map's cells away from the transects.
TRANSECT_TOLERANCE_DEG = 0.5
#: Largest depth change per metre travelled on a sonar leg (about 6 degrees of pitch).
MAX_SONAR_SLOPE = 0.1


def length_share_along(
    timeline: Timeline, heading_deg: float, tolerance_deg: float, mask: NDArray[np.bool_] | None = None
) -> float:
    """The share of the leg length (of the legs of ``mask``) that runs within ``tolerance_deg``
    of ``heading_deg`` (either way), 0 when there is none."""
    d = timeline.xy1 - timeline.xy0
    length = np.hypot(d[:, 0], d[:, 1])
    use = (length > 0) if mask is None else (mask & (length > 0))
    total = float(length[use].sum())
    if total <= 0:
        return 0.0
    heading = np.degrees(np.arctan2(d[use, 0], d[use, 1])) % 180.0
    off = np.abs((heading - heading_deg % 180.0 + 90.0) % 180.0 - 90.0)
    return float(length[use][off <= tolerance_deg].sum()) / total


def dominant_heading_deg(timeline: Timeline, mask: NDArray[np.bool_] | None = None) -> float:
    """The length-weighted dominant leg direction, degrees in [0, 180).

    The whole degree whose +-10 degree window holds the most length of submerged legs; within
    it, the tenth of a degree whose +-0.5 degree window holds the most (the middle one of those
    that hold the same); refined to the weighted
    mean direction of the legs inside that narrow window (the transects: the map's cells are
    aligned with them, as the planner aligns its own).
    """
    d = timeline.xy1 - timeline.xy0
    length = np.hypot(d[:, 0], d[:, 1])
    use = (length > 0) if mask is None else (mask & (length > 0))
    if not use.any():
        return 0.0
    heading = np.degrees(np.arctan2(d[use, 0], d[use, 1])) % 180.0
    weight = length[use]

    def off(centre: NDArray[np.float64] | float) -> NDArray[np.float64]:
        return np.abs((heading - np.asarray(centre)[..., None] + 90.0) % 180.0 - 90.0)

    bins = np.arange(180.0)
    score = (weight * (off(bins) <= PARALLEL_TOLERANCE_DEG)).sum(axis=1)
    coarse = bins[int(np.argmax(score))]
    fine = coarse + np.arange(-10.0 * PARALLEL_TOLERANCE_DEG, 10.0 * PARALLEL_TOLERANCE_DEG + 1.0) / 10.0
    score = (weight * (off(fine) <= TRANSECT_TOLERANCE_DEG)).sum(axis=1)
    tied = np.flatnonzero(score == score.max())
    centre = fine[tied[len(tied) // 2]]  # the middle of the windows that hold the transects
    near = off(centre) <= TRANSECT_TOLERANCE_DEG
    doubled = np.radians(2.0 * heading[near])
    mean = (
        np.degrees(np.arctan2((weight[near] * np.sin(doubled)).sum(), (weight[near] * np.cos(doubled)).sum()))
        / 2.0
    )
    return float(mean % 180.0)


def submerged_legs(timeline: Timeline) -> NDArray[np.bool_]:
    """Moving, horizontal-enough segments with both ends below the surface."""
    horizontal = timeline.horizontal_m
    return (
        timeline.moving
        & (horizontal > 0)
        & (timeline.depth0_m > SURFACE_DEPTH_M)
        & (timeline.depth1_m > SURFACE_DEPTH_M)
        & (np.abs(timeline.depth1_m - timeline.depth0_m) <= MAX_SONAR_SLOPE * horizontal)
    )


def logging_legs(timeline: Timeline, payload: PayloadConfig) -> NDArray[np.bool_]:
    """Per segment, whether the sonar logs: switched by the payload's DO_SET_RELAY or
    DO_SET_SERVO commands (off at the start of the mission)."""
    on = np.zeros(len(timeline.t0_s), dtype=bool)
    state, since = False, 0
    for first, _seq, command, param1, param2 in timeline.switches:
        switch = payload.logging_switch(command, param1, param2)
        if switch is None:
            continue
        on[since:first] = state
        state = (not state) if switch == "toggle" else switch == "on"
        since = first
    on[since:] = state
    return on


def sonar_legs(
    timeline: Timeline, mode: str = "parallel", *, payload: PayloadConfig | None = None
) -> NDArray[np.bool_]:
    """Which segments carry usable sonar data.

    ``parallel``: submerged legs within 10 degrees of the dominant transect direction (turns
    and connecting legs carry no usable data). ``all``: every submerged leg. ``logged``: every
    submerged leg while the payload's commands have the sonar logging (:func:`logging_legs`), so
    that what is promised is what is logged (a leg logged at the surface or in a steep climb or
    dive is not a sonar leg in any mode).
    """
    if mode == SonarLegs.LOGGED:
        if payload is None or payload.sonar_control == "none":
            raise InputError(
                'sonar_legs = "logged" needs [payload] sonar_control = "relay" or "servo" '
                "(which commands switch the sonar)"
            )
        return submerged_legs(timeline) & logging_legs(timeline, payload)
    legs = submerged_legs(timeline)
    if mode == "all":
        return legs
    heading = dominant_heading_deg(timeline, legs)
    d = timeline.xy1 - timeline.xy0
    leg_heading = np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 180.0
    off = np.abs((leg_heading - heading + 90.0) % 180.0 - 90.0)
    return legs & (off <= PARALLEL_TOLERANCE_DEG)


#: Legs this far off the lines' direction (degrees), beyond the parallel window, are the ones
#: :func:`near_parallel_left_out` reports: a zigzag's, not a lawnmower's turns.
NEAR_PARALLEL_DEG = 20.0
#: ... when they are at least this share of the sonar legs' length.
NEAR_PARALLEL_SHARE = 0.05


def near_parallel_left_out(timeline: Timeline) -> str:
    """A warning ('' for none) when ``sonar_legs = "parallel"`` leaves out submerged legs that run
    nearly along the lines, 10 to 20 degrees off their direction, at least
    :data:`NEAR_PARALLEL_SHARE` of the counted legs' length (found by an audit: a zigzag whose legs
    are all within 6 degrees of north lost half of them to the window around one heading, mean
    84 % against 97 % with "all", and nothing was said)."""
    legs = submerged_legs(timeline)
    counted = sonar_legs(timeline, SonarLegs.PARALLEL)
    heading = dominant_heading_deg(timeline, legs)
    d = timeline.xy1 - timeline.xy0
    off = np.abs((np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 180.0 - heading + 90.0) % 180.0 - 90.0)
    near = legs & ~counted & (off <= NEAR_PARALLEL_DEG)
    length = timeline.horizontal_m
    near_m, counted_m = float(length[near].sum()), float(length[counted].sum())
    if near_m <= 0.0 or near_m < NEAR_PARALLEL_SHARE * counted_m:
        return ""
    return (
        f"{near_m:.0f} m of legs below the surface run {PARALLEL_TOLERANCE_DEG:g} to {NEAR_PARALLEL_DEG:g} "
        f"degrees off the lines' direction ({heading:.1f} degrees) and are no sonar legs under "
        f'sonar_legs = "parallel" (against {counted_m:.0f} m that are): if the sonar records along them, '
        'give sonar_legs = "all" (or --sonar-legs all)'
    )


#: Most samples of a sigma profile (23 days at 1 s).
MAX_PROFILE_SAMPLES = 2_000_000


def last_look_tau_s(timeline: Timeline, half_cell_m: float) -> NDArray[np.float64]:
    """Time since the fix of the last cell look on each segment: cell centres lie half a cell
    inside the ends of a leg, so the last look is half a cell before the leg's end."""
    length = timeline.horizontal_m
    frac = np.minimum(0.5, half_cell_m / np.maximum(length, 1e-9))
    t_last = timeline.t1_s - frac * (timeline.t1_s - timeline.t0_s)
    return t_last - timeline.fix_time_s[timeline.dive]


def sigma_profile(
    timeline: Timeline, model: NavigationModel, *, step_s: float = 1.0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Times and the 1-sigma position error along the mission (for figure 7 and statistics).

    The step grows past ``step_s`` for missions so long that they would need more than
    ``MAX_PROFILE_SAMPLES`` samples.
    """
    step_s = max(step_s, timeline.duration_s / MAX_PROFILE_SAMPLES)
    t = np.arange(0.0, timeline.duration_s + step_s, step_s)
    dive = np.searchsorted(timeline.fix_time_s, t, side="right") - 1
    tau = t - timeline.fix_time_s[dive]
    return t, model.sigma(tau)


def mean_sigma_m(timeline: Timeline, model: NavigationModel) -> float:
    """Time-averaged localisation error over the mission."""
    _, sigma = sigma_profile(timeline, model)
    return float(sigma.mean())


def vertex_times_s(timeline: Timeline, vertex_seqs: NDArray[np.int64]) -> NDArray[np.float64]:
    """Time at which the vehicle reaches the item of each given sequence number."""
    last = np.searchsorted(timeline.seq, vertex_seqs, side="right") - 1
    return np.where(last >= 0, timeline.t1_s[np.maximum(last, 0)], 0.0)


def flown_path(
    timeline: Timeline,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]:
    """The timeline as a path: a vertex at each segment's start and the last one's end (leg k is
    segment k), the depth there, and the altitude above the seabed the vehicle holds on arriving
    there when the leg to it follows the seabed (NaN elsewhere; None when no leg does)."""
    path = np.vstack([timeline.xy0, timeline.xy1[-1:]])
    depths = np.append(timeline.depth0_m, timeline.depth1_m[-1])
    alt = timeline.terrain_alt_m
    return path, depths, None if alt is None else np.append(np.nan, alt)
