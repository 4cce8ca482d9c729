"""Transect spacing optimizer: simulated annealing over subarea widths (paper section 4.2).

:func:`optimize` dispatches on ``[optimizer] objective``: ``time`` (the default) is the shortest
mission that meets the requirement (``auvmission.shortest``); ``certainty`` is the paper's
objective, :func:`optimize_certainty`, described below.

The N sweep lines split the area's cross-track extent into N + 1 subareas: the two edges (area
edge to first line, last line to area edge) and the N - 1 spacings between lines. Their widths
``s`` always sum to the extent, so moving one line changes two widths and the total holds.

One step of the search (paper, section 4.2 A):

* select the subarea of worst coverage quality (most cells with P(Z >= D_min) < C per cell, or,
  when no cell fails, the lowest mean P);
* change its width by Delta_i = r N T (eq. 10, r uniform in [-1, 1], N the neighbourhood size =
  the initial spacing, T the temperature): s_i = s_i - Delta_i (eq. 9);
* let the other subareas j compensate, Delta_j = -w_j Delta_i (eqs. 11 and 15), with weights
  w_j = w'_j / sum w'_j (eq. 14), w'_j = 1 / ucells_j while cells fail (eq. 12; ucells_j + 1 here so
  that a subarea with no failing cell weighs most and never divides by zero) and w'_j = avgpod_j
  once none fails (eq. 13);
* keep every width within its bounds (O_max: neighbouring swaths overlap at most ``max_overlap``,
  i.e. an inner spacing is at least (1 - O_max) W with W the swath width 2 x reach, and at most W;
  an edge is at most the reach), spreading any clipped amount over the compensating subareas;
* evaluate, accept when better or by the Metropolis criterion, cool T <- cooling x T, and stop at
  the minimum temperature, after ``iterations`` steps, when the best has not improved for
  ``PATIENCE`` steps (convergence), or when ``max_cell_evaluations`` (scored cells summed over
  the evaluations: a deterministic work budget that keeps large areas planning in minutes) is
  spent.

With a nadir gap (sidescan, section 4.2 B) the lines pair up: even subareas (between the lines of
a pair, 1-based numbering as in the paper) are kept narrow enough for each line to cover its
partner's nadir, in [2 g, reach - g]; changing an odd subarea is compensated by the other odd
subareas only, and changing an even subarea by its two neighbours only.

The objective is lexicographic, as in the paper: first the mission's time and energy budget, then
the number of cells with P(Z >= D_min) < C (the paper's uncovered cells), then the mean P. Every
candidate is a real plan: the lawnmower clipped to the area, the greedy surfacings and their
redistribution (section 4.3), the mission items and their timeline. It is scored on a workspace
with coarser along-track cells (``SEARCH_CELL_ALONG_M``; the error grows little along one cell),
and the plan finally chosen is evaluated again at full resolution, which is what the report states.

When the requirement (``max_min_ratio``) cannot be met with the current number of transects, one is
added and the search runs again, as long as the budget and O_max allow; when nothing meets it the
best plan found is returned with its shortfall.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auvmission.certainty import CertaintyMap, Progress, certainty_map, prepare
from auvmission.config import MissionConfig
from auvmission.errors import InfeasibleMissionError
from auvmission.pattern import cross_track_extent, uniform_offsets
from auvmission.plan import Plan
from auvmission.sensor import Lrc
from auvmission.setting import EvaluationSetting
from auvmission.shortest import TimeOptimization, optimize_time
from auvmission.spacing import (  # re-exported: the spacing machinery's old home
    MIN_EDGE_M,
    Bounds,
    initial_widths,
    mutate_widths,
    offsets_from_widths,
    project_widths,
    width_bounds,
)
from auvmission.surfacing import greedy_surfacing_result, redistribute_surfacings
from auvmission.time_search import area_failing, area_points, area_short, map_only_warning
from auvmission.workspace import make_workspace

#: The certainty objective's names, and those re-exported from ``spacing`` and ``shortest`` (their
#: old home was here).
__all__ = [
    "MIN_EDGE_M",
    "Bounds",
    "Candidate",
    "Optimization",
    "Score",
    "TimeOptimization",
    "initial_widths",
    "mutate_widths",
    "offsets_from_widths",
    "optimize_certainty",
    "optimize_plan",
    "optimize_time",
    "project_widths",
    "width_bounds",
]

#: Smallest along-track cell size (m) of the workspace the search scores candidates on (the error
#: grows little along one cell; across the transects the configured cell size is kept).
SEARCH_CELL_ALONG_M = 25.0
#: Looks planned further than reach + this many sigma are left out while searching (each would hit
#: with probability below 3e-5); the final evaluation uses ``certainty.SEARCH_SIGMAS``.
SEARCH_SIGMAS = 4.0
#: Gauss-Hermite nodes of the correlated integral while searching (no error estimate).
SEARCH_QUAD_NODES = 16
#: Stop when the best plan has not improved for this many steps (convergence) ...
PATIENCE = 150
#: ... where an improvement is fewer failing cells or a mean P higher by at least this much.
MEAN_TOLERANCE = 1e-5
#: Scale of the Metropolis criterion: at T = 1 a plan with 1 % more failing cells is accepted
#: with probability 1/e.
ENERGY_SCALE = 0.01
#: Weight of the mean P against the failing-cell fraction in the annealing energy.
MEAN_WEIGHT = 0.01
#: At most this many transects are added to the initial count.
MAX_ADDED_TRANSECTS = 8

__all__ = [
    "MIN_EDGE_M",
    "Bounds",
    "Candidate",
    "Optimization",
    "Score",
    "offsets_from_widths",
    "optimize_certainty",
    "optimize_plan",
    "project_widths",
    "width_bounds",
]


@dataclass(frozen=True, slots=True)
class Score:
    """A candidate's objective: budget excess, failing cells, mean P (lexicographic)."""

    over_budget: float
    failing: int
    cells: int
    mean: float

    @property
    def min_ratio(self) -> float:
        return self.failing / max(1, self.cells)

    def key(self) -> tuple[float, int, float]:
        return (self.over_budget, self.failing, -self.mean)

    def energy(self) -> float:
        """A scalar for the Metropolis criterion that orders like :meth:`key`."""
        return 1e3 * self.over_budget + self.min_ratio + MEAN_WEIGHT * (1.0 - self.mean)


@dataclass(frozen=True)
class Candidate:
    widths_m: NDArray[np.float64]
    plan: Plan
    score: Score
    subarea_failing: NDArray[np.float64] = field(repr=False)
    subarea_mean: NDArray[np.float64] = field(repr=False)


@dataclass(frozen=True)
class Optimization:
    """The result of :func:`optimize`: the chosen plan and how the search went."""

    plan: Plan
    widths_m: NDArray[np.float64]
    certainty: CertaintyMap
    met: bool
    iterations: int
    evaluations: int
    transects_added: int
    max_overlap: float
    stopped_by: str
    mean_sigma_before_m: float
    mean_sigma_after_m: float
    history: list[tuple[int, float, float]] = field(repr=False, default_factory=list)
    area_min_ratio: float = 0.0
    #: The warning of a plan met on its map only ('' when none): report.json's requirement.caveat.
    caveat: str = ""

    def summary(self) -> dict[str, object]:
        return {
            "objective": "certainty",
            "met": self.met,
            "iterations": self.iterations,
            "evaluations": self.evaluations,
            "transects_added": self.transects_added,
            "max_overlap": self.max_overlap,
            "stopped_by": self.stopped_by,
            "area_min_ratio": round(self.area_min_ratio, 6),
            "subarea_widths_m": [round(float(w), 4) for w in self.widths_m],
            "mean_sigma_m": {
                "greedy": round(self.mean_sigma_before_m, 4),
                "redistributed": round(self.mean_sigma_after_m, 4),
            },
            "caveat": self.caveat,
        }


class _Search:
    """Builds and scores candidate plans for one area and configuration."""

    def __init__(self, base: Plan, *, with_redistribution: bool = True) -> None:
        self.base = base
        self.config = base.config
        along, cross = self.config.optimizer.cell_m
        self.search_config = self.config.replace("optimizer", cell_m=(max(along, SEARCH_CELL_ALONG_M), cross))
        self.angle = base.pattern.angle_deg
        self.extent = cross_track_extent(base.area_xy, self.angle)
        self.total = self.extent[1] - self.extent[0]
        self.workspace = make_workspace(base.area_xy, self.angle, self.search_config.optimizer.cell_m)
        self.evaluations = 0
        self.with_redistribution = with_redistribution

    def plan_for(self, widths: NDArray[np.float64]) -> Plan:
        offsets = offsets_from_widths(widths, self.extent[0])
        pattern = self.base.pattern_for(self.angle, offsets)
        plan = self.base.with_pattern(pattern)
        surfacings = greedy_surfacing_result(plan, warn=False).vertices
        if self.with_redistribution:
            surfacings = redistribute_surfacings(plan, surfacings)[0]
        return plan.with_surfacings(surfacings)

    @property
    def exhausted(self) -> bool:
        """Whether the work budget (scored cells summed over evaluations) is spent."""
        cap = self.config.optimizer.max_cell_evaluations
        return bool(cap) and self.evaluations * self.workspace.cells >= cap

    def evaluate(self, widths: NDArray[np.float64]) -> Candidate:
        self.evaluations += 1
        config = self.search_config
        plan = self.plan_for(widths)
        timeline = plan.timeline()
        vehicle = config.vehicle
        over = max(0.0, timeline.duration_s / vehicle.usable_endurance_s - 1.0) + max(
            0.0, timeline.energy_wh(vehicle) / vehicle.usable_battery_wh - 1.0
        )
        cmap = certainty_map(
            prepare(timeline, plan.area_xy, config, workspace=self.workspace, search_sigmas=SEARCH_SIGMAS),
            config,
            quad_nodes=SEARCH_QUAD_NODES,
        )
        offsets = offsets_from_widths(widths, self.extent[0])
        index = np.searchsorted(offsets, cmap.workspace.v_m)
        k = len(widths)
        failing_cells = (cmap.probability < config.requirements.certainty).astype(float)
        counts = np.maximum(np.bincount(index, minlength=k), 1)
        sub_failing = np.bincount(index, weights=failing_cells, minlength=k)
        sub_mean = np.bincount(index, weights=cmap.probability, minlength=k) / counts
        score = Score(over, int(failing_cells.sum()), len(cmap.probability), cmap.mean)
        return Candidate(widths, plan, score, sub_failing / counts, sub_mean)


def _mutate(
    cand: Candidate,
    bounds: Bounds,
    total: float,
    *,
    neighbourhood_m: float,
    temperature: float,
    nadir_gap: bool,
    rng: np.random.Generator,
) -> NDArray[np.float64] | None:
    return mutate_widths(
        cand.widths_m,
        bounds,
        total,
        failing=cand.score.failing > 0,
        subarea_failing=cand.subarea_failing,
        subarea_mean=cand.subarea_mean,
        neighbourhood_m=neighbourhood_m,
        temperature=temperature,
        nadir_gap=nadir_gap,
        rng=rng,
    )


def _initial_widths(search: _Search, count: int, bounds: Bounds, spacing_m: float) -> NDArray[np.float64]:
    return initial_widths(search.total, count, bounds, search.config.survey.edge_offset_m)


def _anneal(
    search: _Search,
    count: int,
    bounds: Bounds,
    rng: np.random.Generator,
    *,
    progress: Progress | None,
    done_before: int,
    budget_total: int,
    start: NDArray[np.float64] | None = None,
    temperature: float | None = None,
) -> tuple[Candidate, int, str, list[tuple[int, float, float]]]:
    opt = search.config.optimizer
    spacing = search.config.survey.spacing_m
    widths = _initial_widths(search, count, bounds, spacing) if start is None else start
    current = search.evaluate(widths)
    best = current
    temperature = opt.initial_temperature if temperature is None else temperature
    since_best = 0
    history = [(0, best.score.min_ratio, best.score.mean)]
    stopped_by = "iterations"
    step = 0
    gap = search.config.sensor.nadir_gap_m > 0
    for step in range(1, opt.iterations + 1):
        if temperature < opt.min_temperature:
            stopped_by = "temperature"
            break
        if since_best >= PATIENCE:
            stopped_by = "converged"
            break
        if search.exhausted:
            stopped_by = "work_budget"
            break
        trial_widths = _mutate(
            current,
            bounds,
            search.total,
            neighbourhood_m=spacing,
            temperature=temperature,
            nadir_gap=gap,
            rng=rng,
        )
        temperature *= opt.cooling
        since_best += 1
        if progress is not None:
            progress(min(done_before + step, budget_total), budget_total)
        if trial_widths is None:
            continue
        trial = search.evaluate(trial_widths)
        delta = trial.score.energy() - current.score.energy()
        if delta <= 0 or rng.random() < math.exp(-delta / (ENERGY_SCALE * temperature)):
            current = trial
        if trial.score.key() < best.score.key():
            if (
                trial.score.failing < best.score.failing
                or trial.score.mean > best.score.mean + MEAN_TOLERANCE
            ):
                since_best = 0
            best = trial
            history.append((step, best.score.min_ratio, best.score.mean))
    return best, step, stopped_by, history


def optimize_plan(base: Plan, *, progress: Progress | None = None) -> Optimization | TimeOptimization:
    """Optimize a plan for the configured objective: ``time`` (``shortest.optimize_time``, the
    shortest mission meeting the requirement) or ``certainty`` (:func:`optimize_certainty`)."""
    if base.config.optimizer.objective == "time":
        return optimize_time(base, progress=progress)
    return optimize_certainty(base, progress=progress)


def optimize_certainty(base: Plan, *, progress: Progress | None = None) -> Optimization:
    """Optimize the transect spacings (and count) of a plan for the paper's objective; see the
    module docstring."""
    # Long (about 110 lines) on purpose: the paper's annealing loop (section 4.2) as one
    # procedure; the current and best candidates, the temperature, the work budget and the
    # transect count added when the requirement is not met are shared by every step.
    config = base.config
    req = config.requirements
    search = _Search(base)
    rng = np.random.default_rng(config.optimizer.seed)
    survey = config.survey
    count = len(
        uniform_offsets(
            base.area_xy, search.angle, spacing_m=survey.spacing_m, edge_offset_m=survey.edge_offset_m
        )
    )
    best: tuple[Candidate, CertaintyMap, Score] | None = None
    best_count = count
    iterations = 0
    stopped_by = "iterations"
    history: list[tuple[int, float, float]] = []
    added = 0
    budget_total = config.optimizer.iterations
    # O_max bounds the overlap: start from the most lines whose spacing can respect it
    while count > 1 and width_bounds(count, config).lo.sum() > search.total + 1e-9:
        count -= 1
    # over budget already: reduce O_max, i.e. accept wider spacings with fewer transects, down to
    # the count whose uniform plan fits the budget (timelines only, no certainty maps)
    if _over_budget(search, count) > 0:
        fewest = count  # the fewest lines that still leave no gap at zero error
        while fewest > 1 and width_bounds(fewest - 1, config).hi.sum() >= search.total - 1e-9:
            fewest -= 1
        if _over_budget(search, fewest) == 0:
            lo, hi = fewest, count  # lo fits, hi does not: bisect (the cost grows with the count)
            while hi - lo > 1:
                mid = (lo + hi) // 2
                lo, hi = (mid, hi) if _over_budget(search, mid) == 0 else (lo, mid)
            count = lo
    first_count = count

    def anneal_args(done: int) -> dict[str, Any]:
        total = max(budget_total, done + config.optimizer.iterations)
        return {"progress": progress, "done_before": done, "budget_total": total}

    while True:
        bounds = width_bounds(count, config)
        if bounds.lo.sum() > search.total + 1e-9:
            stopped_by = "max_overlap"  # one more line would overlap neighbours more than O_max
            break
        if bounds.hi.sum() < search.total - 1e-9:
            # even at zero error there would be a gap: more lines are needed before searching
            count += 1
            if count - first_count > MAX_ADDED_TRANSECTS + 64:
                raise InfeasibleMissionError("no transect count covers the area within O_max")
            continue
        cand, steps, stopped_by, hist = _anneal(search, count, bounds, rng, **anneal_args(iterations))
        history += [(iterations + s, m, p) for s, m, p in hist]
        iterations += steps
        full = _full_resolution(search, cand)
        if cand.score.min_ratio <= req.max_min_ratio and full[1].min_ratio > req.max_min_ratio:
            # met on the coarse cells only: search on from the best at a tenth of the temperature
            cand, steps, stopped_by, hist = _anneal(
                search,
                count,
                bounds,
                rng,
                **anneal_args(iterations),
                start=cand.widths_m,
                temperature=config.optimizer.initial_temperature / 10.0,
            )
            history += [(iterations + s, m, p) for s, m, p in hist]
            iterations += steps
            full = _full_resolution(search, cand)
        if best is None or full[1].key() < best[2].key():
            best, best_count = (cand, full[0], full[1]), count
        if full[1].over_budget > 0:
            stopped_by = "budget"
            break
        if full[1].min_ratio <= req.max_min_ratio or search.exhausted:
            break
        if added >= MAX_ADDED_TRANSECTS:
            stopped_by = "max_added_transects"
            break
        count += 1
        added += 1
    if best is None:
        raise InfeasibleMissionError(
            f"no transect count meets max_overlap = {config.optimizer.max_overlap} on this area"
        )
    if progress is not None:
        progress(max(budget_total, iterations), max(budget_total, iterations))
    # the reported figures: the chosen plan at full resolution
    chosen, cmap, full_score = best
    final_plan = chosen.plan
    greedy_plan = search.base.with_pattern(final_plan.pattern)
    greedy = greedy_surfacing_result(greedy_plan).vertices
    _, sigma_before, sigma_after = redistribute_surfacings(greedy_plan, greedy)
    met = cmap.min_ratio <= req.max_min_ratio and full_score.over_budget == 0
    # the area itself, not only the cell centres (as the time objective's plans are confirmed)
    setting = EvaluationSetting.from_config(config)
    points = area_points(final_plan.area_xy, search.angle, setting, config.optimizer.seed)
    area = area_failing(final_plan.timeline(), final_plan.area_xy, config, points, setting)
    caveat = ""
    if met and area > req.max_min_ratio:
        caveat = map_only_warning(cmap.min_ratio, req.max_min_ratio, area_short(area))
        warnings.warn(caveat, stacklevel=2)
    overlap = 1.0 - float(np.min(chosen.widths_m[1:-1])) / (2.0 * _reach(config)) if best_count > 1 else 0.0
    return Optimization(
        plan=final_plan,
        widths_m=chosen.widths_m,
        certainty=cmap,
        met=met,
        iterations=iterations,
        evaluations=search.evaluations,
        transects_added=best_count - first_count,
        max_overlap=round(max(overlap, 0.0), 6),
        stopped_by=stopped_by,
        mean_sigma_before_m=sigma_before,
        mean_sigma_after_m=sigma_after,
        history=history,
        area_min_ratio=area,
        caveat=caveat,
    )


def _over_budget(search: _Search, count: int) -> float:
    """How far the uniform plan with ``count`` lines (greedy surfacings) exceeds the budget."""
    bounds = width_bounds(count, search.config)
    timeline = search.plan_for(
        _initial_widths(search, count, bounds, search.config.survey.spacing_m)
    ).timeline()
    vehicle = search.config.vehicle
    return max(0.0, timeline.duration_s / vehicle.usable_endurance_s - 1.0) + max(
        0.0, timeline.energy_wh(vehicle) / vehicle.usable_battery_wh - 1.0
    )


def _full_resolution(search: _Search, cand: Candidate) -> tuple[CertaintyMap, Score]:
    """A candidate evaluated as the report will state it: full cells, full integral."""
    config = search.config
    plan = cand.plan
    timeline = plan.timeline()
    cmap = certainty_map(prepare(timeline, plan.area_xy, config, angle_deg=search.angle), config)
    failing = int((cmap.probability < config.requirements.certainty).sum())
    return cmap, Score(cand.score.over_budget, failing, len(cmap.probability), cmap.mean)


def _reach(config: MissionConfig) -> float:
    return Lrc.from_config(config.sensor).reach_m(config.requirements.dmin)
