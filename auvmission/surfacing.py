"""Where the vehicle surfaces for a GPS fix (paper sections 4.2 and 4.3).

Surfacings are path positions on the pattern (see ``route.py``): a whole number surfaces at a
vertex, anything else splits that leg, so a transect longer than one dive at V_max is flown in
pieces with a fix between them instead of passing the limit.

``greedy_surfacings`` walks the timeline and, whenever the variance would pass
V_max = ``max_sigma_m**2`` on a sonar leg, inserts a surfacing at the start of the transect being
flown or, if that transect alone passes V_max, inside it at the last point the error still allows.
``redistribute_surfacings`` keeps their number and moves them to vertices as close as possible to
evenly spaced in time, keeping the result only when it lowers the mean localisation error and
still respects V_max.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from auvmission.config import PayloadConfig
from auvmission.errors import AuvMissionWarning
from auvmission.navigation import NavigationModel
from auvmission.plan import Plan
from auvmission.route import position_at_time
from auvmission.setting import EvaluationSetting
from auvmission.timeline import Timeline
from auvmission.timeline_queries import last_look_tau_s, mean_sigma_m, sonar_legs, vertex_times_s

__all__ = [
    "SurfacingResult",
    "greedy_surfacing_result",
    "greedy_surfacings",
    "last_look_tau_s",
    "max_tau_s",
    "redistribute_surfacings",
    "setting_sigma_violations",
    "sonar_sigma_violations",
]


def max_tau_s(model: NavigationModel, max_sigma_m: float) -> float:
    """The longest time after a fix with sigma within ``max_sigma_m`` (inf for bounded models,
    -inf when even the fix is beyond it)."""
    if model.bounded:
        return math.inf if float(model.sigma(0.0)) <= max_sigma_m else -math.inf
    if float(model.sigma(0.0)) > max_sigma_m:
        return -math.inf
    lo, hi = 0.0, 1.0
    while float(model.sigma(hi)) <= max_sigma_m:
        lo, hi = hi, 2.0 * hi
        if hi > 1e12:
            return math.inf
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if float(model.sigma(mid)) <= max_sigma_m else (lo, mid)
    return lo


def sonar_sigma_violations(
    timeline: Timeline,
    model: NavigationModel,
    max_sigma_m: float,
    *,
    mode: str = "parallel",
    half_cell_m: float = 0.0,
    payload: PayloadConfig | None = None,
    sonar: NDArray[np.bool_] | None = None,
) -> NDArray[np.int64]:
    """Indices of sonar segments whose last cell look sees sigma above ``max_sigma_m``
    (``payload``: the logging commands, for ``mode = "logged"``; ``sonar``: the sonar legs
    of ``mode``, when the caller has them)."""
    legs = sonar_legs(timeline, mode, payload=payload) if sonar is None else sonar
    tau = last_look_tau_s(timeline, half_cell_m)
    return np.flatnonzero(legs & (model.sigma(tau) > max_sigma_m * (1 + 1e-12)))


def setting_sigma_violations(timeline: Timeline, setting: EvaluationSetting) -> NDArray[np.int64]:
    """:func:`sonar_sigma_violations` of a timeline under an evaluation setting: its navigation
    model, ``max_sigma_m``, sonar-leg rule, half a cell along and logging commands."""
    return sonar_sigma_violations(
        timeline,
        setting.model,
        setting.max_sigma_m,
        mode=setting.sonar_legs,
        half_cell_m=setting.half_cell_along_m,
        payload=setting.payload,
    )


@dataclass(frozen=True, slots=True)
class SurfacingResult:
    """Surfacing path positions, and the transects that needed a surfacing inside them."""

    positions: tuple[float, ...]
    split_transects: tuple[int, ...]
    #: False when no placement keeps every sonar leg within max_sigma_m (the error passes it
    #: within one descent after a fix, or fix_sigma_m is beyond it): no plan meets the requirement.
    kept: bool = True

    @property
    def vertices(self) -> tuple[float, ...]:  # the name callers used before surfacings could split legs
        return self.positions


def greedy_surfacings(plan: Plan) -> tuple[float, ...]:
    """Surfacing positions so that sigma never passes max_sigma_m on a sonar leg (section 4.2)."""
    return greedy_surfacing_result(plan).positions


def greedy_surfacing_result(plan: Plan, *, warn: bool = True) -> SurfacingResult:
    """As :func:`greedy_surfacings`, also naming the transects split by a surfacing (warning,
    unless ``warn`` is false, when no placement can keep sigma within max_sigma_m)."""
    model = EvaluationSetting.from_config(plan.config).model
    if model.bounded:
        return SurfacingResult((), ())
    max_sigma = plan.config.navigation.max_sigma_m
    tau_max = max_tau_s(model, max_sigma)
    if tau_max < 0:
        if warn:
            warnings.warn(
                f"fix_sigma_m exceeds max_sigma_m = {max_sigma}: no surfacing can meet V_max",
                AuvMissionWarning,
                stacklevel=2,
            )
        return SurfacingResult((), (), kept=False)
    pattern = plan.pattern
    n = len(pattern.path_xy)
    starts = {float(v) for v in pattern.transect_start_vertices.tolist()}
    surfacings: list[float] = []
    split: list[int] = []
    hopeless = False
    skip_until = -1.0  # violations before this time are known not to be curable
    mode = plan.config.optimizer.sonar_legs
    half_cell = plan.config.optimizer.cell_m[0] / 2.0
    overlap_s = 2.0 * plan.config.survey.surfacing_overlap_m / plan.config.vehicle.speed_mps
    too_long = False  # the way past a surfacing and back alone passes the dive V_max allows
    for _ in range(4 * n + 64):
        current = plan.with_surfacings(surfacings)
        route = current.route()
        timeline = current.timeline()
        hits = sonar_sigma_violations(
            timeline, model, max_sigma, mode=mode, half_cell_m=half_cell, payload=plan.config.payload
        )
        hits = hits[timeline.t1_s[hits] > skip_until]
        if not len(hits):
            break
        k = int(hits[0])
        times = vertex_times_s(timeline, route.vertex_seq)
        last_fix_time = float(timeline.fix_time_s[timeline.dive[k]])
        last_fix_pos = max([p for p in surfacings if p <= route.position[-1]], default=-1.0)
        # transect starts reached after the last fix and no later than the start of the violating leg
        start_candidates = [
            float(route.position[j])
            for j in range(1, len(route.position) - 1)
            if last_fix_time < times[j] <= timeline.t0_s[k] + 1e-9
            and float(route.position[j]) in starts
            and float(route.position[j]) not in surfacings
        ]
        if start_candidates and not _leg_from(
            times[np.flatnonzero(route.position == start_candidates[-1])[0]], timeline, k, model, max_sigma
        ):
            chosen = start_candidates[-1]
        else:
            # inside the line: the last point at which the error still allows the looks before it,
            # and the way past it and back (found by an audit: the overlap was not left room for)
            chosen = position_at_time(route, timeline, last_fix_time + tau_max - overlap_s)
            if chosen <= last_fix_pos + 1e-9 or chosen >= n - 1 - 1e-9:
                # even right after the fix the error passes the limit: nothing on the path cures it
                # (or the overlap takes the whole dive: found by an audit, that was not said)
                too_long |= overlap_s > 0 and position_at_time(route, timeline, last_fix_time + tau_max) > (
                    last_fix_pos + 1e-9
                )
                hopeless = True
                skip_until = float(timeline.t1_s[k])
                continue
            if abs(chosen - round(chosen)) > 1e-9:
                tr = int(pattern.vertex_transect[math.floor(chosen)])
                if tr >= 0 and tr not in split:
                    split.append(tr)
        surfacings.append(chosen)
        surfacings.sort()
    if hopeless and warn and too_long:
        overlap = plan.config.survey.surfacing_overlap_m
        warnings.warn(
            f"max_sigma_m = {max_sigma} m cannot be kept on every sonar leg: [survey] "
            f"surfacing_overlap_m = {overlap:g} m takes {overlap_s:.0f} s of a dive (the way past a "
            f"surfacing and back), more than V_max leaves after the line before it; give a shorter one",
            AuvMissionWarning,
            stacklevel=2,
        )
    elif hopeless and warn:
        warnings.warn(
            f"max_sigma_m = {max_sigma} m cannot be kept on every sonar leg: the error passes it "
            "within one descent after a fix",
            AuvMissionWarning,
            stacklevel=2,
        )
    return SurfacingResult(tuple(surfacings), tuple(sorted(split)), kept=not hopeless)


def _leg_from(t_fix_s: float, timeline: Timeline, k: int, model: NavigationModel, max_sigma: float) -> bool:
    """Whether a fix reached at ``t_fix_s`` still leaves segment k over the limit (the transect
    is too long for one dive)."""
    # after the manoeuvre the error restarts; the descent costs the same as at the start
    remaining = timeline.t1_s[k] - t_fix_s - 1e-9
    return bool(model.sigma(remaining) > max_sigma)


def redistribute_surfacings(
    plan: Plan, surfacings: tuple[float, ...]
) -> tuple[tuple[float, ...], float, float]:
    """Move the surfacings towards even spacing in time (section 4.3).

    Returns the vertices kept and the mean localisation error before and after. The new
    placement is kept only when it lowers the mean error and keeps sigma within max_sigma_m on
    every sonar leg; otherwise the original placement is returned (after == before).
    """
    model = EvaluationSetting.from_config(plan.config).model
    base = plan.with_surfacings(surfacings).timeline()
    before = mean_sigma_m(base, model)
    count = len(surfacings)
    if count == 0:
        return surfacings, before, before
    n = len(plan.pattern.path_xy)
    plain_plan = plan.with_surfacings(())
    plain = plain_plan.timeline()
    plain_route = plain_plan.route()
    times = vertex_times_s(plain, plain_route.vertex_seq)[plain_route.pattern_index(np.arange(n))]
    starts = [v for v in plan.pattern.transect_start_vertices.tolist() if 0 < v < n - 1]
    candidates = np.array(starts if len(starts) >= count else list(range(1, n - 1)))
    # each surfacing adds the same fixed time; even spacing of fixes over the whole mission
    manoeuvre = (base.duration_s - plain.duration_s) / count
    targets = [(k + 1) * plain.duration_s / (count + 1) for k in range(count)]
    chosen: list[float] = []
    for k, target in enumerate(targets):
        shifted = times[candidates] + k * manoeuvre
        order = np.argsort(np.abs(shifted - (target + k * manoeuvre)), kind="stable")
        for idx in order:
            v = float(candidates[idx])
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
    payload = plan.config.payload
    violates = (
        len(sonar_sigma_violations(trial, model, limit, mode=mode, half_cell_m=half, payload=payload)) > 0
    )
    baseline_violates = (
        len(sonar_sigma_violations(base, model, limit, mode=mode, half_cell_m=half, payload=payload)) > 0
    )
    if after < before and (not violates or baseline_violates):
        return new, before, after
    return surfacings, before, before
