"""The shortest mission that meets the requirement (``[optimizer] objective = "time"``).

Mission time is set almost entirely by two whole numbers: the number of lines N (each adds a
transect and a turn) and the number of surfacings K (each adds an ascent, the wait for the fix and
a descent); the spacings only lengthen or shorten the turns a little. The search therefore walks
the (N, K) pairs in order of mission time, then energy, and for each pair anneals the spacings and
the places of its K surfacings, anywhere on the path, until the requirement (``max_min_ratio``,
the budgets, no sonar leg past ``max_sigma_m``) is met; the first pair whose plan meets it at full
resolution is the answer.

* K starts at the fewest surfacings that keep every dive within ``max_sigma_m``: with dives of
  equal length in time (the balanced placement, also the annealing's starting point) that is a
  closed form in the path's duration, the descent time and the longest dive V_max allows.
* The lines start from the nominal count (``survey.spacing_m``): the fewest lines that meet the
  requirement with a few spare surfacings (``EXTRA_FIXES``) is found by stepping down, or up,
  from it; pairs with fewer lines are not searched. A pair that fails rules out every pair with
  no more lines and no more surfacings.
* The annealing's moves are the paper's width move (eqs. 9-15, ``spacing.mutate_widths``) and a
  move of one surfacing along the path within the window where both dives next to it stay within
  ``max_sigma_m``. Candidates are scored by :class:`auvmission.scoring.SearchScorer`: on the
  coarse search cells (a surfacing move rescores two dives), plus, exactly at full resolution,
  the strips of a line that no leg of it sees (at a surfacing inside a line and past its ends:
  often narrower than a search cell, so a one-row failure there would be missed). A candidate
  that meets the requirement there is checked at full resolution before it is accepted as the
  answer; a failed check lowers the pair's target by the ratio it measured.
* A chain that ends near the requirement is polished by coordinate descent (each line and each
  surfacing stepped either way by a fraction of a map cell, the steps halved when none helps).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from auvmission.certainty import CertaintyMap, Progress, certainty_map, prepare
from auvmission.errors import InfeasibleMissionError
from auvmission.pattern import Pattern, cross_track_extent, lawnmower, uniform_offsets
from auvmission.plan import Plan
from auvmission.route import Route, position_at_time
from auvmission.scoring import SearchScorer
from auvmission.setting import EvaluationSetting
from auvmission.spacing import Bounds, initial_widths, mutate_widths, offsets_from_widths, width_bounds
from auvmission.surfacing import greedy_surfacing_result, max_tau_s, sonar_sigma_violations
from auvmission.timeline import Timeline, sonar_legs, vertex_times_s
from auvmission.workspace import make_workspace

__all__ = ["PairResult", "TimeCandidate", "TimeOptimization", "expected_replay_failures", "optimize_time"]

#: Search cells, look radius and quadrature (as the certainty objective's search).
SEARCH_CELL_ALONG_M = 25.0
SEARCH_SIGMAS = 4.0
SEARCH_QUAD_NODES = 16
#: The whole search takes at most this many times ``iterations`` annealing steps (each pair at
#: most ``iterations``); the work budget ``max_cell_evaluations`` may stop it earlier.
PAIR_BUDGETS = 4
#: Line counts up to this many above the nominal one (``survey.spacing_m``) are searched.
MAX_EXTRA_LINES = 8
#: Surfacings beyond the fewest that V_max needs that a line count is tried with.
EXTRA_FIXES = 2
#: A pair's annealing chain stops after this many steps without progress (``PROGRESS_CELLS``).
PAIR_PATIENCE = 80
#: Share of the annealing moves that move a surfacing (the rest change the spacings).
FIX_MOVE_SHARE = 0.5
#: Share of the moves that shift one line (changing the two widths beside it; the rest of the
#: spacing moves are the paper's, which change every width).
LINE_MOVE_SHARE = 0.4
#: Smallest line shift (m) of a line move.
MIN_LINE_STEP_M = 0.25
#: Share of the surfacing moves that put the surfacing at a transect start (the rest slide it).
SNAP_SHARE = 0.5
#: Timing margin (s) kept between a surfacing and the point where a dive would pass V_max (plus
#: the acceptance radius and half a cell at the vehicle's speed: cells are looked at from their
#: centres, so a leg's last look is half a cell before its end).
TIMING_MARGIN_S = 1.0
#: Smallest time (s) between two surfacings.
MIN_DIVE_S = 1.0
#: Annealing energy: failing-cell fraction, plus this weight times the mean over cells of the
#: decades by which a cell's miss probability exceeds 1 - C (a smooth measure of how far the
#: failing cells are from passing), plus the next weight times (1 - mean P).
SHORTFALL_WEIGHT = 0.1
MEAN_WEIGHT = 0.01
ENERGY_SCALE = 0.002
#: Size of a line shift (of the nominal spacing) and of a surfacing slide (of the longest dive)
#: at temperature 1; both shrink with the temperature.
MOVE_SCALE = 0.25
#: The replay a chosen plan must pass too: its expected empirical MinRatio over this many runs
#: (the size of the acceptance replay, ``auvmission replay --runs 10000``) meets the requirement.
REPLAY_RUNS = 10_000
#: ... with this many standard deviations of the count it finds to spare (cells counted as
#: independent), and its expected count within ``REPLAY_SHARE`` of the allowed one: neighbouring
#: cells share the replay's runs, so the count varies more than independent cells would (a
#: plan expected at 86 % of the allowed count, 2 sd within it, was measured at 101 % of it).
REPLAY_SIGMAS = 2.0
REPLAY_SHARE = 0.8
#: Full-resolution checks per pair before it is given up.
MAX_CHECKS = 8
#: The polish (:func:`_polish`): first step in map cells, and how many times it is halved.
POLISH_CELLS = 2.0
POLISH_STEPS = 4
#: A polish evaluates at most this many patiences of candidates.
POLISH_PATIENCES = 2
#: Annealing chains per pair, each from another starting candidate; each chain that ends within
#: ``HOPELESS`` times the target is polished (:func:`_polish`).
CHAINS = 3
#: The coordinate scan (:func:`_scan`): places tried per surfacing or line, and how many times
#: the spans are halved.
SCAN_POINTS = 12
SCAN_LEVELS = 3
#: A pair that ends near the requirement on the search cells (within ``HOPELESS`` times the
#: target) is annealed again on the map's own cells, from this many of its polished chain ends.
FINE_CHAINS = 2
#: Share of a pair's steps the search cells may use when a fine stage can follow.
COARSE_SHARE = 0.6
#: A pair is searched to this fraction of ``max_min_ratio`` on the search cells before its best
#: candidate is checked at full resolution. The search map scores the line ends and the strips
#: the coarse cells cannot see exactly (``scoring.SearchScorer``), but still counts fewer failing
#: cells than the full map (20-35 % fewer under the independent model: rows just after a
#: surfacing change faster than a search cell); a check that fails lowers the target by the
#: ratio it measured (full resolution to search map).
SEARCH_TARGET = 0.8
#: A chain's best counts as progress when it lowers the expected failing cells by this many.
PROGRESS_CELLS = 0.5
#: No further chain of a pair runs when the best so far fails this many times the target.
HOPELESS = 4.0


def expected_replay_failures(
    prob: NDArray[np.float64],
    certainty: float,
    runs: int,
    *,
    weight: NDArray[np.float64] | None = None,
    sigmas: float = 0.0,
) -> float:
    """The expected number of cells a ``runs``-run replay finds below C (``weight``: how many
    cells each entry of ``prob`` stands for; default one), plus ``sigmas`` standard deviations
    of that number (cells are found below C independently: a sum of Bernoulli counts).

    A replay estimates each cell's P(Z >= D_min) from ``runs`` sampled missions, with standard
    error sqrt(P (1 - P) / runs); a cell a little above C is found below it with probability
    Phi((C - P) / se), so a plan with many cells just above C fails such a check although the
    exact map meets the requirement. The planner asks this expected count to meet it as well.
    """
    from scipy.special import ndtr

    se = np.sqrt(np.clip(prob * (1.0 - prob), 0.0, None) / runs)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(
            se > 0, (certainty - prob) / np.maximum(se, 1e-300), np.where(prob < certainty, np.inf, -np.inf)
        )
    below = ndtr(z)
    w = np.ones(len(prob)) if weight is None else weight
    mean = float((w * below).sum())
    if not sigmas:
        return mean
    return mean + sigmas * math.sqrt(float((w * below * (1.0 - below)).sum()))


@dataclass(frozen=True)
class _Base:
    """A line count's uniform pattern without surfacings: its timeline and the last look."""

    plan: Plan
    route: Route
    timeline: Timeline
    last_look_s: float
    start_times_s: NDArray[np.float64]
    start_positions: NDArray[np.float64]
    vertex_times_s: NDArray[np.float64]

    def times_of(self, positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """When the plan without surfacings passes the given path positions."""
        return np.interp(positions, self.route.position, self.vertex_times_s)

    def positions_of(self, times_s: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array([position_at_time(self.route, self.timeline, float(t)) for t in times_s])


@dataclass(frozen=True)
class TimeCandidate:
    """One candidate: spacings, surfacing path positions and its score."""

    widths_m: NDArray[np.float64]
    positions: NDArray[np.float64]
    plan: Plan
    timeline: Timeline
    failing: int
    cells: int
    mean: float
    sigma_ok: bool
    over_budget: float
    shortfall: float
    replay_failing: float
    subarea_failing: NDArray[np.float64] = field(repr=False)
    subarea_mean: NDArray[np.float64] = field(repr=False)

    @property
    def duration_s(self) -> float:
        return self.timeline.duration_s

    @property
    def min_ratio(self) -> float:
        return self.failing / max(1, self.cells)

    def energy(self) -> float:
        """The annealing's energy: penalties, then the fraction of cells a replay is expected to
        find below C, plus how far the failing cells are from C (``SHORTFALL_WEIGHT``), plus a
        little of 1 - mean P."""
        penalty = self.over_budget + (0.0 if self.sigma_ok else 1.0)
        return (
            1e3 * penalty
            + self.replay_failing / max(1, self.cells)
            + SHORTFALL_WEIGHT * self.shortfall
            + MEAN_WEIGHT * (1.0 - self.mean)
        )


@dataclass(frozen=True)
class PairResult:
    """How one (lines, surfacings) pair went."""

    lines: int
    fixes: int
    estimated_s: float
    met: bool
    steps: int
    min_ratio: float

    def to_dict(self) -> dict[str, object]:
        return {
            "lines": self.lines,
            "fixes": self.fixes,
            "estimated_duration_s": round(self.estimated_s, 1),
            "met": self.met,
            "steps": self.steps,
            "search_min_ratio": round(self.min_ratio, 6),
        }


@dataclass(frozen=True)
class TimeOptimization:
    """The chosen plan, its full-resolution map and the pairs the search tried."""

    plan: Plan
    widths_m: NDArray[np.float64]
    certainty: CertaintyMap
    met: bool
    iterations: int
    evaluations: int
    scored_dives: int
    rescored_dives: int
    stopped_by: str
    pairs: tuple[PairResult, ...]
    max_overlap: float

    def summary(self) -> dict[str, object]:
        return {
            "objective": "time",
            "met": self.met,
            "iterations": self.iterations,
            "evaluations": self.evaluations,
            "dives_scored": self.scored_dives,
            "dives_rescored": self.rescored_dives,
            "stopped_by": self.stopped_by,
            "max_overlap": self.max_overlap,
            "subarea_widths_m": [round(float(w), 4) for w in self.widths_m],
            "pairs": [p.to_dict() for p in self.pairs],
        }


class _TimeSearch:
    """Candidates of one area and mission file: builds, places surfacings, scores."""

    def __init__(self, base: Plan, *, cell_along_m: float = SEARCH_CELL_ALONG_M) -> None:
        self.base = base
        config = self.config = base.config
        along, cross = config.optimizer.cell_m
        self.setting = EvaluationSetting.from_config(config)
        self.angle = base.pattern.angle_deg
        self.extent = cross_track_extent(base.area_xy, self.angle)
        self.total = self.extent[1] - self.extent[0]
        search_cells = (max(along, cell_along_m), cross)
        self.workspace = make_workspace(base.area_xy, self.angle, search_cells)
        fine = (
            self.workspace
            if search_cells == (along, cross)
            else make_workspace(base.area_xy, self.angle, (along, cross))
        )
        self.scorer = SearchScorer(
            self.workspace, fine, self.setting, search_sigmas=SEARCH_SIGMAS, quad_nodes=SEARCH_QUAD_NODES
        )
        vehicle = config.vehicle
        self.tau_max = max_tau_s(self.setting.model, self.setting.max_sigma_m)
        depths = base.vertex_depths_m()
        self.descent_s = float(np.max(depths)) / vehicle.vertical_speed_mps
        self.margin_s = TIMING_MARGIN_S + vehicle.acceptance_radius_m / vehicle.speed_mps
        self.margin_s += self.setting.half_cell_along_m / vehicle.speed_mps
        self.evaluations = 0
        self._bases: dict[bytes, _Base] = {}
        self._fine: _TimeSearch | None = None

    @property
    def refinable(self) -> bool:
        """Whether the search cells are coarser than the map's (a fine stage can follow)."""
        return self.workspace.cell_m != self.setting.cell_m

    def fine(self) -> _TimeSearch:
        """The same search on the map's own cells (made once; see :func:`_refine`)."""
        if self._fine is None:
            self._fine = _TimeSearch(self.base, cell_along_m=self.setting.cell_m[0])
        return self._fine

    # --- plans without surfacings -------------------------------------------------------------

    def base_for(self, widths: NDArray[np.float64]) -> _Base:
        key = np.round(widths, 9).tobytes()
        found = self._bases.get(key)
        if found is not None:
            return found
        survey = self.config.survey
        pattern: Pattern = lawnmower(
            self.base.area_xy,
            self.angle,
            offsets_from_widths(widths, self.extent[0]),
            run_out_m=survey.run_out_m,
            start_corner=survey.start_corner,
        )
        plan = self.base.with_pattern(pattern)
        timeline = plan.timeline()
        sonar = sonar_legs(timeline, self.setting.sonar_legs, payload=self.setting.payload)
        last = float(timeline.t1_s[sonar].max()) if sonar.any() else timeline.duration_s
        route = plan.route()
        starts = pattern.transect_start_vertices
        starts = starts[(starts > 0) & (starts < len(pattern.path_xy) - 1)]
        times = vertex_times_s(timeline, route.vertex_seq)
        start_times = times[route.pattern_index(starts)]  # tolerance waypoints lie between vertices
        order = np.argsort(start_times, kind="stable")
        if len(self._bases) > 4096:
            self._bases.clear()
        made = self._bases[key] = _Base(
            plan, route, timeline, last, start_times[order], starts[order].astype(float), times
        )
        return made

    def snapped(self, base: _Base, times: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """Surfacings at the transect starts nearest the given times (``None``: two would share one)."""
        if not len(times) or not len(base.start_times_s):
            return None
        idx = np.abs(base.start_times_s[None, :] - times[:, None]).argmin(axis=1)
        if len(np.unique(idx)) < len(idx):
            return None
        return base.start_positions[idx]

    def greedy_count(self, base: _Base) -> int:
        """How many surfacings the greedy rule (section 4.2) places on this pattern."""
        return len(self.greedy_positions(base))

    def greedy_positions(self, base: _Base) -> NDArray[np.float64]:
        return np.array(greedy_surfacing_result(base.plan, warn=False).positions, float)

    # --- surfacing times -----------------------------------------------------------------------

    @property
    def dive_s(self) -> float:
        """The longest stretch of path (in time) between two surfacings V_max allows."""
        return self.tau_max - self.descent_s - self.margin_s

    def fewest_fixes(self, last_look_s: float) -> int | None:
        """The fewest surfacings that keep every dive within V_max (``None``: none can)."""
        if self.setting.model.bounded or math.isinf(self.tau_max):
            return 0
        first = self.tau_max - self.margin_s
        if last_look_s <= first:
            return 0
        if self.dive_s <= MIN_DIVE_S:
            return None
        return math.ceil((last_look_s - first) / self.dive_s - 1e-9)

    def balanced_times(self, last_look_s: float, count: int) -> NDArray[np.float64] | None:
        """Surfacing times (on the plan without surfacings) giving dives of equal length."""
        if count == 0:
            return np.empty(0)
        d, m = self.descent_s, self.margin_s
        tau = (last_look_s + m + count * (d + m)) / (count + 1)
        if tau > self.tau_max + 1e-9 or tau - d - m < MIN_DIVE_S:
            return None
        return (tau - m) + np.arange(count, dtype=np.float64) * (tau - d - m)

    def window(self, times: NDArray[np.float64], k: int, last_look_s: float) -> tuple[float, float]:
        """Where surfacing k may go with both dives next to it within V_max."""
        dive = self.dive_s if not math.isinf(self.tau_max) else math.inf
        hi = (times[k - 1] + dive) if k > 0 else self.tau_max - self.margin_s
        lo = (times[k + 1] - dive) if k + 1 < len(times) else last_look_s - dive
        if k > 0:
            lo = max(lo, times[k - 1] + MIN_DIVE_S)
        if k + 1 < len(times):
            hi = min(hi, times[k + 1] - MIN_DIVE_S)
        return max(lo, MIN_DIVE_S), min(hi, last_look_s - MIN_DIVE_S)

    # --- scoring --------------------------------------------------------------------------------

    def evaluate(self, widths: NDArray[np.float64], positions: NDArray[np.float64]) -> TimeCandidate:
        self.evaluations += 1
        base = self.base_for(widths)
        last = len(base.plan.pattern.path_xy) - 1
        positions = np.clip(positions, 0.0, last)
        plan = base.plan.with_surfacings(tuple(positions.tolist()))
        timeline = plan.timeline()
        setting = self.setting
        sigma_ok = not len(
            sonar_sigma_violations(
                timeline,
                setting.model,
                setting.max_sigma_m,
                mode=setting.sonar_legs,
                half_cell_m=setting.half_cell_along_m,  # the last look of a leg, as the map takes it
                payload=setting.payload,
            )
        )
        scored = self.scorer.score(timeline)
        prob, weight = scored.probability, scored.weight
        cells = scored.cells
        vehicle = self.config.vehicle
        over = max(0.0, timeline.duration_s / vehicle.usable_endurance_s - 1.0) + max(
            0.0, timeline.energy_wh(vehicle) / vehicle.usable_battery_wh - 1.0
        )
        offsets = offsets_from_widths(widths, self.extent[0])
        index = np.searchsorted(offsets, scored.v_m)
        k = len(widths)
        failing = (prob < setting.certainty) * weight
        with np.errstate(divide="ignore"):
            excess = np.log10(np.maximum(1.0 - prob, 1e-300) / (1.0 - setting.certainty))
        shortfall = float((weight * np.maximum(excess, 0.0)).sum()) / cells if cells else 0.0
        replay_failing = self.replay_failures(prob, weight)
        counts = np.maximum(np.bincount(index, weights=weight, minlength=k), 1.0)
        sub_failing = np.bincount(index, weights=failing, minlength=k) / counts
        sub_mean = np.bincount(index, weights=prob * weight, minlength=k) / counts
        return TimeCandidate(
            widths,
            positions,
            plan,
            timeline,
            round(float(failing.sum())),
            round(cells),
            scored.mean,
            sigma_ok,
            over,
            shortfall,
            replay_failing,
            sub_failing,
            sub_mean,
        )

    def full_resolution(self, cand: TimeCandidate) -> CertaintyMap:
        """The candidate's map as the report states it: full cells, full integral."""
        return certainty_map(
            prepare(
                cand.timeline, cand.plan.area_xy, self.config, angle_deg=self.angle, setting=self.setting
            ),
            self.config,
            setting=self.setting,
        )

    def meets(self, cand: TimeCandidate, limit_cells: int) -> bool:
        return cand.sigma_ok and cand.over_budget == 0 and cand.replay_failing <= limit_cells

    def confirmed(self, cmap: CertaintyMap) -> bool:
        """Whether a full-resolution map meets the requirement, also as a ``REPLAY_RUNS`` replay
        would measure it (see :func:`expected_replay_failures`)."""
        ratio = self.setting.max_min_ratio
        if cmap.min_ratio > ratio:
            return False
        return self.replay_found(cmap.probability) <= ratio * max(1, len(cmap.probability))

    def replay_found(self, prob: NDArray[np.float64]) -> float:
        """The count of cells below C a replay is held to (the margin of ``REPLAY_SIGMAS`` and
        ``REPLAY_SHARE``), to compare with the allowed count."""
        if self.setting.observations == "independent":  # counted as the model has them
            return self.replay_failures(prob)
        spread = self.replay_failures(prob, sigmas=REPLAY_SIGMAS)
        return max(spread, self.replay_failures(prob) / REPLAY_SHARE)

    def replay_failures(
        self, prob: NDArray[np.float64], weight: NDArray[np.float64] | None = None, *, sigmas: float = 0.0
    ) -> float:
        """Cells a replay is expected to find below C (``weight``: cells each entry stands for;
        ``sigmas``: plus that many standard deviations, see :func:`expected_replay_failures`).
        Under the independent model, a lower bound of P for the fix-reset error the replay
        samples, cells are counted as the model has them."""
        if self.setting.observations == "independent":
            below = prob < self.setting.certainty
            return float(below.sum() if weight is None else (weight * below).sum())
        return expected_replay_failures(
            prob, self.setting.certainty, REPLAY_RUNS, weight=weight, sigmas=sigmas
        )

    @property
    def exhausted(self) -> bool:
        cap = self.config.optimizer.max_cell_evaluations
        return bool(cap) and self.scorer.dives.rescored_cells * 1.0 >= cap


def _starts(
    search: _TimeSearch, count: int, fixes: int, hints: list[NDArray[np.float64]]
) -> list[TimeCandidate]:
    """Starting candidates of a pair, best first: uniform spacing (and spacings found for this
    line count before) with the balanced surfacings, the same snapped to transect starts, and the
    greedy rule's surfacings when it places as many."""
    bounds = width_bounds(count, search.config)
    uniform = initial_widths(search.total, count, bounds, search.config.survey.edge_offset_m)
    found: list[TimeCandidate] = []
    for widths in [uniform, *hints]:
        base = search.base_for(widths)
        times = search.balanced_times(base.last_look_s, fixes)
        placements = [] if times is None else [base.positions_of(times)]
        snapped = None if times is None else search.snapped(base, times)
        if snapped is not None:
            placements.append(snapped)
        greedy = search.greedy_positions(base)
        if len(greedy) == fixes or not placements:
            placements.append(greedy)
        found.extend(search.evaluate(widths, p) for p in placements)
    return sorted(found, key=lambda c: c.energy())


def _anneal_pair(
    search: _TimeSearch,
    count: int,
    fixes: int,
    rng: np.random.Generator,
    *,
    verify: bool,
    max_steps: int,
    hints: list[NDArray[np.float64]] | None = None,
    starts: list[TimeCandidate] | None = None,
    patience: int = PAIR_PATIENCE,
    refine: bool = True,
    extra: Sequence[TimeCandidate] = (),
) -> tuple[TimeCandidate, CertaintyMap | None, int, bool]:
    """Anneal spacings and surfacing places of one pair until it meets the requirement: one
    chain from each of the ``CHAINS`` best starting candidates (``starts`` when given, else
    :func:`_starts`), until one meets it; a chain stops after ``patience`` steps without progress.

    Returns the best candidate, its full-resolution map when ``verify`` and it met there, the
    steps taken and whether the requirement was met (at full resolution when ``verify``).
    """
    opt = search.config.optimizer
    bounds: Bounds = width_bounds(count, search.config)
    if not starts:
        starts = _starts(search, count, fixes, hints or [])
    starts = sorted([*starts, *extra], key=lambda c: c.energy())
    best = starts[0]
    limit = target = math.floor(SEARCH_TARGET * search.setting.max_min_ratio * best.cells + 1e-9)
    checks = 0
    steps = 0
    gap = search.config.sensor.nadir_gap_m > 0
    full: CertaintyMap | None = None
    done = False

    def settled(cand: TimeCandidate) -> tuple[bool, CertaintyMap | None]:
        nonlocal limit, checks
        if not search.meets(cand, limit):
            return False, None
        if not verify:
            return True, None
        checks += 1
        full = search.full_resolution(cand)
        if search.confirmed(full):
            return True, full
        # met on the search cells only: ask for fewer, by how far the search map was short
        allowed = search.setting.max_min_ratio * len(full.probability)
        measured = max(
            search.replay_found(full.probability),
            full.min_ratio * len(full.probability),
        )
        scaled = math.floor(cand.replay_failing * allowed / max(measured, 1e-9))
        limit = min(limit, scaled, math.ceil(cand.replay_failing) - 1)
        return False, None

    def improves(cand: TimeCandidate) -> bool:
        """Keep a better candidate as the pair's best; whether it settles the pair."""
        nonlocal best, done, full
        if cand.energy() < best.energy():
            best = cand
            done, full = settled(best)
        return done or checks >= MAX_CHECKS

    done, full = settled(best)
    fine_next = verify and refine and search.refinable  # steps are kept for a fine stage
    coarse_steps = max(1, math.floor(COARSE_SHARE * max_steps)) if fine_next else max_steps
    scanned = refine and not done and len(starts[0].positions) > 0  # not again in a fine stage
    if scanned:
        cand, used = _scan(search, starts[0], bounds, max_steps=coarse_steps, stop=improves)
        steps += used
        starts = [cand, *starts[1:]]
    near: list[TimeCandidate] = []  # polished chain ends: where a fine stage starts
    for chain, current in enumerate(starts[:CHAINS]):
        if done or steps >= coarse_steps or checks >= MAX_CHECKS or search.exhausted:
            break
        if (chain or scanned) and best.replay_failing > HOPELESS * max(limit, 1):
            break  # a scan or a chain ended far from the requirement: the pair is given up
        temperature = opt.initial_temperature
        since_best = 0
        chain_best = current
        has_fixes = len(current.positions) > 0
        while not done and steps < coarse_steps and checks < MAX_CHECKS:
            if temperature < opt.min_temperature or since_best >= patience or search.exhausted:
                break
            steps += 1
            since_best += 1
            move = float(rng.random())
            trial = None
            if has_fixes and move < FIX_MOVE_SHARE:
                positions = _move_fix(search, current, temperature, rng)
                if positions is not None:
                    trial = search.evaluate(current.widths_m, positions)
            else:
                if move < FIX_MOVE_SHARE + LINE_MOVE_SHARE or (not has_fixes and move < LINE_MOVE_SHARE):
                    step_m = MOVE_SCALE * search.config.survey.spacing_m * temperature
                    moved = _move_line(current, bounds, step_m, rng)
                else:
                    moved = mutate_widths(
                        current.widths_m,
                        bounds,
                        search.total,
                        failing=current.failing > 0,
                        subarea_failing=current.subarea_failing,
                        subarea_mean=current.subarea_mean,
                        neighbourhood_m=search.config.survey.spacing_m,
                        temperature=temperature,
                        nadir_gap=gap,
                        rng=rng,
                    )
                if moved is not None:
                    trial = search.evaluate(moved, current.positions)
            temperature *= opt.cooling
            if trial is None:
                continue
            delta = trial.energy() - current.energy()
            if delta <= 0 or rng.random() < math.exp(-delta / (ENERGY_SCALE * max(temperature, 1e-12))):
                current = trial
            if trial.energy() < chain_best.energy():
                if trial.replay_failing < chain_best.replay_failing - PROGRESS_CELLS:
                    since_best = 0
                chain_best = trial
                if trial.energy() < best.energy():
                    best = trial
                    done, full = settled(best)
        if done or steps >= coarse_steps or checks >= MAX_CHECKS or search.exhausted:
            continue
        if chain_best.replay_failing <= HOPELESS * max(limit, 1):
            budget = min(coarse_steps - steps, POLISH_PATIENCES * patience)
            polished, used = _polish(search, chain_best, bounds, max_steps=budget, stop=improves)
            steps += used
            near.append(polished)
    if done or not fine_next or steps >= max_steps or search.exhausted:
        return best, full, steps, done
    if best.replay_failing > HOPELESS * max(target, 1):
        return best, full, steps, done
    fine = search.fine()
    ends = {c.positions.tobytes() + c.widths_m.tobytes(): c for c in [best, *near]}
    fine_starts = sorted(
        (fine.evaluate(c.widths_m, c.positions) for c in ends.values()), key=lambda c: c.energy()
    )
    cand, fine_full, used, met = _anneal_pair(
        fine,
        count,
        fixes,
        rng,
        verify=True,
        max_steps=max_steps - steps,
        starts=fine_starts[:FINE_CHAINS],
        patience=patience,
        refine=False,
    )
    steps += used
    if met:
        return cand, fine_full, steps, True
    return best, full, steps, done


def _polish(
    search: _TimeSearch,
    cand: TimeCandidate,
    bounds: Bounds,
    *,
    max_steps: int,
    stop: Callable[[TimeCandidate], bool],
) -> tuple[TimeCandidate, int]:
    """Coordinate descent from a candidate: each line shifted, each surfacing slid, by a step
    either way, the best of all that lowers the energy taken, until no step does; then the steps
    are halved (``POLISH_STEPS`` levels, from ``POLISH_CELLS`` map cells: cross-track for lines,
    along-track travel for surfacings). Stops after ``max_steps`` candidates or when ``stop``
    says a candidate settles the pair.

    The annealing finds the basin; near the requirement its random moves rarely hit the few
    that still lower the failing cells (a surfacing's unseen strip moved off a row of cell
    centres, a line shifted by a fraction of a metre), and this sweep tries each of them.
    """
    line_m = POLISH_CELLS * search.setting.cell_m[1]
    fix_s = POLISH_CELLS * search.setting.cell_m[0] / search.config.vehicle.speed_mps
    steps = 0
    for _ in range(POLISH_STEPS):
        improved = True
        while improved and steps < max_steps:
            improved = False
            trials: list[TimeCandidate] = []
            widths = cand.widths_m
            for line in range(1, len(widths)):
                for sign in (1.0, -1.0):
                    out = widths.copy()
                    out[line - 1] += sign * line_m
                    out[line] -= sign * line_m
                    if np.all(out >= bounds.lo - 1e-9) and np.all(out <= bounds.hi + 1e-9):
                        trials.append(search.evaluate(out, cand.positions))
            base = search.base_for(widths)
            times = base.times_of(cand.positions)
            for k in range(len(times)):
                lo, hi = search.window(times, k, base.last_look_s)
                for sign in (1.0, -1.0):
                    t = times[k] + sign * fix_s
                    if lo <= t <= hi:
                        positions = cand.positions.copy()
                        positions[k] = base.positions_of(np.array([t]))[0]
                        trials.append(search.evaluate(widths, positions))
            steps += len(trials)
            if not trials:
                break
            better = min(trials, key=lambda c: c.energy())
            if better.energy() < cand.energy():
                cand, improved = better, True
                if stop(cand):
                    return cand, steps
        line_m, fix_s = line_m / 2.0, fix_s / 2.0
    return cand, steps


def _scan(
    search: _TimeSearch,
    cand: TimeCandidate,
    bounds: Bounds,
    *,
    max_steps: int,
    stop: Callable[[TimeCandidate], bool],
) -> tuple[TimeCandidate, int]:
    """Coordinate search from a candidate: each surfacing in turn tried at ``SCAN_POINTS``
    times spread over the window where both dives beside it stay within V_max, and each line in
    turn at ``SCAN_POINTS`` shifts up to a quarter of the nominal spacing either way; the best of
    each scan is kept when it lowers the energy. Sweeps repeat while one helps, then the spans
    are halved (``SCAN_LEVELS`` levels), around the places found. Stops after ``max_steps``
    candidates or when ``stop`` says a candidate settles the pair.

    Unlike the annealing's random moves, a scan sees the whole window of a surfacing at once:
    where the surfacings of a pair go decides most of its failing cells, and one moved from a
    transect start to the middle of a line is a long way for a random walk.
    """
    span_m = search.config.survey.spacing_m / 4.0
    steps = 0
    for level in range(SCAN_LEVELS):
        improved = True
        while improved and steps < max_steps:
            improved = False
            for k in range(len(cand.positions)):
                if steps >= max_steps:
                    return cand, steps
                base = search.base_for(cand.widths_m)
                times = base.times_of(cand.positions)
                lo, hi = search.window(times, k, base.last_look_s)
                if lo > hi:
                    continue
                half = (hi - lo) / 2.0 ** (level + 1)
                centre = (lo + hi) / 2.0 if level == 0 else float(times[k])
                grid = np.clip(np.linspace(centre - half, centre + half, SCAN_POINTS), lo, hi)
                trials = []
                for t in np.unique(grid):
                    positions = cand.positions.copy()
                    positions[k] = base.positions_of(np.array([t]))[0]
                    trials.append(search.evaluate(cand.widths_m, positions))
                steps += len(trials)
                better = min(trials, key=lambda c: c.energy())
                if better.energy() < cand.energy():
                    cand, improved = better, True
                    if stop(cand):
                        return cand, steps
            shift = span_m / 2.0**level
            for line in range(1, len(cand.widths_m)):
                if steps >= max_steps:
                    return cand, steps
                trials = []
                for d in np.linspace(-shift, shift, SCAN_POINTS):
                    out = cand.widths_m.copy()
                    out[line - 1] += d
                    out[line] -= d
                    if np.all(out >= bounds.lo - 1e-9) and np.all(out <= bounds.hi + 1e-9):
                        trials.append(search.evaluate(out, cand.positions))
                steps += len(trials)
                if not trials:
                    continue
                better = min(trials, key=lambda c: c.energy())
                if better.energy() < cand.energy():
                    cand, improved = better, True
                    if stop(cand):
                        return cand, steps
    return cand, steps


def _move_fix(
    search: _TimeSearch, cand: TimeCandidate, temperature: float, rng: np.random.Generator
) -> NDArray[np.float64] | None:
    """Move one surfacing: to a transect start between its neighbours, or along the path within
    the window where both dives beside it stay within V_max."""
    base = search.base_for(cand.widths_m)
    times = base.times_of(cand.positions)
    k = int(rng.integers(len(times)))
    out = cand.positions.copy()
    if rng.random() < SNAP_SHARE:
        # V_max is checked on the timeline: a dive may pass it during a turn (no sonar data there)
        before = times[k - 1] if k > 0 else 0.0
        after = times[k + 1] if k + 1 < len(times) else base.last_look_s
        ok = (base.start_times_s > before + MIN_DIVE_S) & (base.start_times_s < after - MIN_DIVE_S)
        options = base.start_positions[ok & (base.start_positions != out[k])]
        if not len(options):
            return None
        out[k] = float(options[int(rng.integers(len(options)))])
        return out
    lo, hi = search.window(times, k, base.last_look_s)
    if lo > hi:
        return None
    step = float(rng.uniform(-1.0, 1.0)) * MOVE_SCALE * search.dive_s * temperature
    t = min(max(times[k] + step, lo), hi)
    out[k] = base.positions_of(np.array([t]))[0]
    return out


def _move_line(
    cand: TimeCandidate, bounds: Bounds, step_m: float, rng: np.random.Generator
) -> NDArray[np.float64] | None:
    """Shrink a subarea with failing cells (drawn in proportion to them; the lowest mean when
    none fails) by moving one of the lines beside it towards it; the neighbour grows."""
    widths = cand.widths_m
    k = len(widths)
    if k < 2:
        return None
    weight = cand.subarea_failing * (cand.cells / k)
    if weight.sum() > 0:
        i = int(rng.choice(k, p=weight / weight.sum()))
    else:
        i = int(np.argmin(cand.subarea_mean))
    sides = [j for j in (i - 1, i + 1) if 0 <= j < k]
    j = sides[int(rng.integers(len(sides)))] if len(sides) > 1 else sides[0]
    step = max(MIN_LINE_STEP_M, step_m) * float(rng.uniform(0.1, 1.0))
    step = min(step, widths[i] - bounds.lo[i], bounds.hi[j] - widths[j])
    if step <= 1e-9:
        return None
    out = widths.copy()
    out[i] -= step
    out[j] += step
    return out


def optimize_time(base: Plan, *, progress: Progress | None = None) -> TimeOptimization:
    """The shortest plan that meets the requirement (see the module docstring)."""
    config = base.config
    search = _TimeSearch(base)
    rng = np.random.default_rng(config.optimizer.seed)
    survey = config.survey
    nominal = len(
        uniform_offsets(
            base.area_xy, search.angle, spacing_m=survey.spacing_m, edge_offset_m=survey.edge_offset_m
        )
    )

    def fits(count: int) -> bool:  # O_max allows the count and it leaves no gap at zero error
        b = width_bounds(count, config)
        return bool(b.lo.sum() <= search.total + 1e-9 and b.hi.sum() >= search.total - 1e-9)

    counts = [n for n in range(1, nominal + MAX_EXTRA_LINES + 1) if fits(n)]
    if not counts:
        raise InfeasibleMissionError(
            f"no transect count meets max_overlap = {config.optimizer.max_overlap} on this area"
        )
    # each pair anneals for at most `iterations` steps, the search for PAIR_BUDGETS times that
    budget = max(1, PAIR_BUDGETS * config.optimizer.iterations)
    used = 0
    tried: list[PairResult] = []
    failed: list[tuple[int, int]] = []
    fewest: dict[int, int | None] = {}
    manoeuvre = _manoeuvre_s(search)

    def fixes_for(n: int) -> int | None:
        if n not in fewest:
            widths = initial_widths(search.total, n, width_bounds(n, config), survey.edge_offset_m)
            line_base = search.base_for(widths)
            balanced = search.fewest_fixes(line_base.last_look_s)
            greedy = search.greedy_count(line_base)
            fewest[n] = greedy if balanced is None else min(balanced, greedy)
        return fewest[n]

    def estimate(n: int, k: int) -> float:
        widths = initial_widths(search.total, n, width_bounds(n, config), survey.edge_offset_m)
        return search.base_for(widths).timeline.duration_s + k * manoeuvre

    hints: dict[int, list[NDArray[np.float64]]] = {}
    unverified: list[TimeCandidate] = []  # met on the search cells, not yet checked
    probed: dict[tuple[int, int], TimeCandidate] = {}  # the probes that met on the search cells

    def run(n: int, k: int, verify: bool) -> tuple[TimeCandidate, CertaintyMap | None, bool]:
        nonlocal used
        steps_left = max(1, min(config.optimizer.iterations, budget - used))
        cand, full, steps, met = _anneal_pair(
            search,
            n,
            k,
            rng,
            verify=verify,
            max_steps=steps_left,
            hints=hints.get(n, []),
            extra=[probed[(n, k)]] if (n, k) in probed else [],
        )
        hints.setdefault(n, []).append(cand.widths_m)
        if met and full is None:
            unverified.append(cand)
        used += steps
        tried.append(PairResult(n, k, estimate(n, k), met, steps, cand.min_ratio))
        if progress is not None:
            progress(min(used, budget), budget)
        if not met:
            failed.append((n, k))
        return cand, full, met

    def dominated(n: int, k: int) -> bool:
        return any(n <= fn and k <= fk for fn, fk in failed)

    # 1. the fewest lines that meet the requirement with a few spare surfacings
    start = min(counts, key=lambda n: abs(n - nominal))
    index = counts.index(start)
    feasible_count: int | None = None
    best_any: TimeCandidate | None = None

    def probe(n: int) -> bool:
        nonlocal best_any
        k0 = fixes_for(n)
        if k0 is None:
            return False
        cand, _, met = run(n, k0 + EXTRA_FIXES, verify=False)
        if best_any is None or cand.energy() < best_any.energy():
            best_any = cand
        if met:
            probed[(n, k0 + EXTRA_FIXES)] = cand
        return met

    if probe(start):
        feasible_count = start
        while index > 0 and not search.exhausted and used < budget and probe(counts[index - 1]):
            index -= 1
            feasible_count = counts[index]
    else:  # more lines: double the step until a count meets it, then bisect
        low, high, step = index, None, 1
        while not search.exhausted and used < budget and low + 1 < len(counts):
            trial = min(low + step, len(counts) - 1)
            if probe(counts[trial]):
                high = trial
                break
            low, step = trial, 2 * step
        while high is not None and high - low > 1 and not search.exhausted and used < budget:
            mid = (low + high) // 2
            low, high = (low, mid) if probe(counts[mid]) else (mid, high)
        if high is not None:
            feasible_count = counts[high]
    # 2. the pairs in order of mission time, from the fewest lines found to meet it
    chosen: tuple[TimeCandidate, CertaintyMap] | None = None
    stopped_by = "met"
    if feasible_count is not None:
        pairs = []
        for n in counts:
            k0 = fixes_for(n)
            if n < feasible_count or k0 is None:
                continue
            for k in range(k0, k0 + EXTRA_FIXES + 1):
                pairs.append((estimate(n, k), n, k))
        for _, n, k in sorted(pairs):
            if dominated(n, k):
                continue
            if search.exhausted or used >= budget:
                stopped_by = "work_budget" if search.exhausted else "iterations"
                break
            if (n, k) in probed:  # met on the search cells while probing: check it first
                cmap = search.full_resolution(probed[(n, k)])
                if search.confirmed(cmap):
                    chosen = (probed[(n, k)], cmap)
                    break
            cand, full, met = run(n, k, verify=True)
            if best_any is None or cand.energy() < best_any.energy():
                best_any = cand
            if met and full is not None:
                chosen = (cand, full)
                break
        else:
            stopped_by = "no_pair_met"
    else:
        stopped_by = "no_line_count_met"
    if chosen is None:
        for cand in sorted(unverified, key=lambda c: (c.duration_s, c.energy())):
            cmap = search.full_resolution(cand)
            if search.confirmed(cmap):
                chosen = (cand, cmap)
                break
    if chosen is None:
        assert best_any is not None  # at least one pair was annealed
        chosen = (best_any, search.full_resolution(best_any))
        if stopped_by == "met":
            stopped_by = "no_pair_met"
    if progress is not None:
        progress(budget, budget)
    cand, cmap = chosen
    met = bool(cmap.min_ratio <= search.setting.max_min_ratio and cand.over_budget == 0 and cand.sigma_ok)
    reach = search.setting.reach_m
    widths = cand.widths_m
    overlap = 1.0 - float(np.min(widths[1:-1])) / (2.0 * reach) if len(widths) > 2 and reach > 0 else 0.0
    return TimeOptimization(
        plan=cand.plan,
        widths_m=widths,
        certainty=cmap,
        met=met,
        iterations=used,
        evaluations=search.evaluations,
        scored_dives=search.scorer.dives.scored_dives,
        rescored_dives=search.scorer.dives.rescored_dives,
        stopped_by=stopped_by,
        pairs=tuple(tried),
        max_overlap=round(max(overlap, 0.0), 6),
    )


def _manoeuvre_s(search: _TimeSearch) -> float:
    """What one surfacing adds to the mission time (ascent, wait, descent)."""
    base = search.base
    plain = base.timeline().duration_s
    n = len(base.pattern.path_xy)
    one = base.with_surfacings((float(n // 2),)).timeline().duration_s if n > 2 else plain
    return max(0.0, one - plain)
