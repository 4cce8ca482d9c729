"""Where the vehicle surfaces for a GPS fix (paper sections 4.2 and 4.3).

``greedy_surfacings`` walks the timeline and, whenever the variance would pass
V_max = ``max_sigma_m**2`` on a sonar leg, inserts a surfacing at the start of the transect being
flown (or, if that transect alone passes V_max, at the last vertex before the crossing).
``redistribute_surfacings`` keeps their number and moves them to vertices as close as possible to
evenly spaced in time, keeping the result only when it lowers the mean localisation error and
still respects V_max.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from auvmission.navigation import NavigationModel, navigation_model
from auvmission.plan import Plan
from auvmission.projection import AuvMissionWarning
from auvmission.timeline import Timeline, mean_sigma_m, sonar_legs, vertex_times_s

#: Items that a surfacing manoeuvre adds after its vertex's waypoint.
ITEMS_PER_SURFACING = 3
#: Items before vertex 0's waypoint (the speed command; home is seq 0).
ITEMS_BEFORE_PATH = 2


def vertex_seqs(n_vertices: int, surfacings: tuple[int, ...] | list[int]) -> NDArray[np.int64]:
    """Mission sequence number of each path vertex's waypoint (see ``items.build_mission``)."""
    extra = np.zeros(n_vertices, np.int64)
    for v in surfacings:
        if v < n_vertices - 1:
            extra[v + 1 :] += ITEMS_PER_SURFACING
    return ITEMS_BEFORE_PATH + np.arange(n_vertices) + extra


def last_look_tau_s(timeline: Timeline, half_cell_m: float) -> NDArray[np.float64]:
    """Time since the fix of the last cell look on each segment: cell centres lie half a cell
    inside the ends of a leg, so the last look is half a cell before the leg's end."""
    length = timeline.horizontal_m
    frac = np.minimum(0.5, half_cell_m / np.maximum(length, 1e-9))
    t_last = timeline.t1_s - frac * (timeline.t1_s - timeline.t0_s)
    return t_last - timeline.fix_time_s[timeline.dive]


def sonar_sigma_violations(
    timeline: Timeline,
    model: NavigationModel,
    max_sigma_m: float,
    *,
    mode: str = "parallel",
    half_cell_m: float = 0.0,
) -> NDArray[np.int64]:
    """Indices of sonar segments whose last cell look sees sigma above ``max_sigma_m``."""
    legs = sonar_legs(timeline, mode)
    tau = last_look_tau_s(timeline, half_cell_m)
    return np.flatnonzero(legs & (model.sigma(tau) > max_sigma_m * (1 + 1e-12)))


@dataclass(frozen=True, slots=True)
class SurfacingResult:
    vertices: tuple[int, ...]
    too_long_transects: tuple[int, ...]


def greedy_surfacings(plan: Plan) -> tuple[int, ...]:
    """Surfacing vertices so that sigma never passes max_sigma_m on a sonar leg (section 4.2)."""
    return greedy_surfacing_result(plan).vertices


def greedy_surfacing_result(plan: Plan, *, warn: bool = True) -> SurfacingResult:
    """As :func:`greedy_surfacings`, also naming transects that alone pass V_max (and warning
    about them unless ``warn`` is false)."""
    model = navigation_model(plan.config.navigation)
    if model.bounded:
        return SurfacingResult((), ())
    max_sigma = plan.config.navigation.max_sigma_m
    if model.sigma(0.0) > max_sigma:
        if not warn:
            return SurfacingResult((), ())
        warnings.warn(
            f"fix_sigma_m exceeds max_sigma_m = {max_sigma}: no surfacing can meet V_max",
            AuvMissionWarning,
            stacklevel=2,
        )
        return SurfacingResult((), ())
    pattern = plan.pattern
    n = len(pattern.path_xy)
    starts = set(pattern.transect_start_vertices.tolist())
    surfacings: list[int] = []
    too_long: list[int] = []
    skip_until = -1.0  # violations before this time are known not to be curable
    mode = plan.config.optimizer.sonar_legs
    half_cell = plan.config.optimizer.cell_m[0] / 2.0
    for _ in range(4 * n + 4):
        timeline = plan.with_surfacings(tuple(surfacings)).timeline()
        hits = sonar_sigma_violations(timeline, model, max_sigma, mode=mode, half_cell_m=half_cell)
        hits = hits[timeline.t1_s[hits] > skip_until]
        if not len(hits):
            break
        k = int(hits[0])
        seqs = vertex_seqs(n, surfacings)
        times = vertex_times_s(timeline, seqs)
        last_fix_time = timeline.fix_time_s[timeline.dive[k]]
        # vertices reached after the last fix and no later than the start of the violating leg
        candidates = [
            v
            for v in range(1, n - 1)
            if last_fix_time < times[v] <= timeline.t0_s[k] + 1e-9 and v not in surfacings
        ]
        start_candidates = [v for v in candidates if v in starts]
        if start_candidates and not _leg_from(start_candidates[-1], timeline, times, k, model, max_sigma):
            chosen = start_candidates[-1]
        elif candidates:
            chosen = candidates[-1]
            transect = int(pattern.vertex_transect[chosen])
            if transect >= 0 and transect not in too_long:
                too_long.append(transect)
        else:
            # the violating leg starts right after a fix: nothing on the path can cure it
            tr = int(pattern.vertex_transect[min(n - 1, _vertex_of(timeline, k, seqs))])
            if tr >= 0 and tr not in too_long:
                too_long.append(tr)
            skip_until = float(timeline.t1_s[k])
            continue
        surfacings.append(chosen)
        surfacings.sort()
    if too_long and warn:
        warnings.warn(
            f"transect(s) {_ranges(sorted(t + 1 for t in too_long))} alone take longer "
            f"than max_sigma_m = {max_sigma} m allows; surfacing at the vertex before the crossing",
            AuvMissionWarning,
            stacklevel=2,
        )
    return SurfacingResult(tuple(surfacings), tuple(sorted(too_long)))


def _ranges(numbers: list[int]) -> str:
    """1, 2, 3, 5 -> "1-3, 5"."""
    parts: list[str] = []
    start = prev = None
    for n in [*numbers, None]:
        if n is not None and prev is not None and n == prev + 1:
            prev = n
            continue
        if start is not None:
            parts.append(str(start) if start == prev else f"{start}-{prev}")
        start = prev = n
    return ", ".join(parts)


def _leg_from(
    v: int, timeline: Timeline, times: NDArray[np.float64], k: int, model: NavigationModel, max_sigma: float
) -> bool:
    """Whether a fix at vertex v still leaves segment k over the limit (the transect is too long)."""
    # after the manoeuvre the error restarts; the descent costs the same as at the start
    remaining = timeline.t1_s[k] - times[v] - 1e-9
    return bool(model.sigma(remaining) > max_sigma)


def _vertex_of(timeline: Timeline, k: int, seqs: NDArray[np.int64]) -> int:
    return int(np.searchsorted(seqs, timeline.seq[k]))


def redistribute_surfacings(plan: Plan, surfacings: tuple[int, ...]) -> tuple[tuple[int, ...], float, float]:
    """Move the surfacings towards even spacing in time (section 4.3).

    Returns the vertices kept and the mean localisation error before and after. The new
    placement is kept only when it lowers the mean error and keeps sigma within max_sigma_m on
    every sonar leg; otherwise the original placement is returned (after == before).
    """
    model = navigation_model(plan.config.navigation)
    base = plan.with_surfacings(surfacings).timeline()
    before = mean_sigma_m(base, model)
    count = len(surfacings)
    if count == 0:
        return surfacings, before, before
    n = len(plan.pattern.path_xy)
    plain = plan.with_surfacings(()).timeline()
    times = vertex_times_s(plain, vertex_seqs(n, ()))
    starts = [v for v in plan.pattern.transect_start_vertices.tolist() if 0 < v < n - 1]
    candidates = np.array(starts if len(starts) >= count else list(range(1, n - 1)))
    # each surfacing adds the same fixed time; even spacing of fixes over the whole mission
    manoeuvre = (base.duration_s - plain.duration_s) / count
    targets = [(k + 1) * plain.duration_s / (count + 1) for k in range(count)]
    chosen: list[int] = []
    for k, target in enumerate(targets):
        shifted = times[candidates] + k * manoeuvre
        order = np.argsort(np.abs(shifted - (target + k * manoeuvre)), kind="stable")
        for idx in order:
            v = int(candidates[idx])
            if v not in chosen and (not chosen or v > chosen[-1]):
                chosen.append(v)
                break
    if len(chosen) != count:
        return surfacings, before, before
    new = tuple(chosen)
    trial = plan.with_surfacings(new).timeline()
    after = mean_sigma_m(trial, model)
    limit = plan.config.navigation.max_sigma_m
    mode, half = plan.config.optimizer.sonar_legs, plan.config.optimizer.cell_m[0] / 2
    violates = len(sonar_sigma_violations(trial, model, limit, mode=mode, half_cell_m=half)) > 0
    baseline_violates = len(sonar_sigma_violations(base, model, limit, mode=mode, half_cell_m=half)) > 0
    if after < before and (not violates or baseline_violates):
        return new, before, after
    return surfacings, before, before
