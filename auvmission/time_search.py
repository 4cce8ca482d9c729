"""Candidates of the time search (:mod:`auvmission.shortest`): a plan built from transect
spacings and surfacing path positions, and its score on the search map.

:class:`TimeSearch` holds one area and mission file: the uniform pattern of each spacing
(:class:`LineBase`, cached), the surfacing windows V_max allows, the incremental search map
(:class:`auvmission.scoring.SearchScorer`) and the full-resolution check, with the replay margin
(:func:`expected_replay_failures`) a chosen plan must keep.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from auvmission.certainty import CertaintyMap, certainty_map, prepare
from auvmission.config import MissionConfig
from auvmission.limits import CHECK_REPLAY_RUNS
from auvmission.pattern import Geometry, cross_track_extent
from auvmission.plan import Plan
from auvmission.route import Route, position_at_time
from auvmission.scoring import SearchScorer
from auvmission.setting import EvaluationSetting
from auvmission.spacing import offsets_from_widths
from auvmission.surfacing import greedy_surfacing_result, max_tau_s, sonar_sigma_violations
from auvmission.timeline import Timeline
from auvmission.timeline_queries import sonar_legs, vertex_times_s
from auvmission.workspace import Workspace, make_workspace, sampled_workspace

__all__ = [
    "LineBase",
    "TimeCandidate",
    "TimeSearch",
    "area_failing",
    "area_points",
    "area_short",
    "clustered_replay_spread",
    "expected_replay_failures",
    "fewest_misses",
    "found_below_probability",
    "map_only_caveat",
    "map_only_warning",
    "replay_held_count",
    "replay_short",
]

#: Search cells, look radius and quadrature (as the certainty objective's search).
SEARCH_CELL_ALONG_M = 25.0
SEARCH_SIGMAS = 4.0
SEARCH_QUAD_NODES = 16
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
#: The replay a chosen plan must pass too: its expected empirical MinRatio over this many runs
#: (the size of the acceptance replay, ``auvmission replay --check``) meets the requirement.
REPLAY_RUNS = CHECK_REPLAY_RUNS
#: ... with this many standard deviations of the count it finds to spare (cells counted as
#: independent), and its expected count within ``REPLAY_SHARE`` of the allowed one: neighbouring
#: cells share the replay's runs, so the count varies more than independent cells would (a
#: plan expected at 86 % of the allowed count, 2 sd within it, was measured at 101 % of it).
REPLAY_SIGMAS = 2.0
REPLAY_SHARE = 0.8
#: A cell belongs to a cluster of :func:`clustered_replay_spread` when the standard deviation of
#: its being found below C is at least this (a cell far above or below C is found so or not).
CLUSTER_SD = 1e-3
#: Standard deviations of the clustered count a chosen plan keeps to spare, about its binomial
#: expected count. How often a kept plan still fails is measured by :mod:`auvmission.rehearsal`:
#: 200 rehearsed replays of the reference plan (74.9 +- 17.3 here, held to 100.8 of 101.75)
#: found 74 +- 19 cells and 8 % above the allowed count, other plans 2 % or fewer; with 2 the
#: reference plan is refused (a rule that refused it, tried, planned one 4 % longer; README,
#: "The replay margin").
CLUSTER_SIGMAS = 1.5
#: A chosen plan's area below C (points drawn in the cells, ``TimeSearch.area_failing``) meets
#: the requirement with this many standard deviations of its sampling error to spare.
AREA_SIGMAS = 2.0


def area_points(area_xy: Geometry, angle_deg: float, setting: EvaluationSetting, seed: int) -> Workspace:
    """One point drawn uniformly in each map cell (:func:`auvmission.workspace.sampled_workspace`),
    the same points for a seed: where :func:`area_failing` looks."""
    rng = np.random.default_rng([seed, 0x5A4D])
    return sampled_workspace(area_xy, angle_deg, setting.cell_m, rng)


def area_failing(
    timeline: Timeline,
    area_xy: Geometry,
    config: MissionConfig,
    points: Workspace,
    setting: EvaluationSetting,
) -> float:
    """The fraction of the area below C under a timeline, with ``AREA_SIGMAS`` standard deviations
    of its sampling error to spare: the map at the points of :func:`area_points`, a count of n
    points below C held as n + 2 sqrt(n) (each point falls below C or not by where it was drawn;
    the variance of the count is at most n)."""
    evaluation = prepare(timeline, area_xy, config, workspace=points, setting=setting)
    prob = certainty_map(evaluation, config, setting=setting).probability
    below = float((prob < setting.certainty).sum())
    return (below + AREA_SIGMAS * math.sqrt(below)) / max(1, len(prob))


def map_only_warning(map_ratio: float, allowed: float, short: str, *, subject: str = "the plan") -> str:
    """The warning for a plan (``subject``) that meets the requirement on its map but not
    ``short`` (how)."""
    return (
        f"{subject} meets the requirement on its map ({100 * map_ratio:.3f} % of the cells "
        f"below C, allowed {100 * allowed:.3f} %) but not {short}"
    )


def map_only_caveat(
    cmap: CertaintyMap,
    timeline: Timeline,
    area_xy: Geometry,
    angle_deg: float,
    config: MissionConfig,
    *,
    subject: str = "the plan",
) -> str:
    """The warning of a plan (or campaign: ``subject``) whose map ``cmap`` meets the requirement,
    when it does so on the map only ('' when not), as the search holds its plans: under the
    time objective the count a ``replay --check`` is expected to find, with its margin
    (:func:`replay_held_count`; from the correlated map under the independent model, the
    fix-reset error a replay samples), and under either objective the area between the cell
    centres (:func:`area_failing`)."""
    setting = EvaluationSetting.from_config(config)
    allowed = config.requirements.max_min_ratio
    if config.optimizer.objective == "time":
        replayed = cmap
        if setting.observations == "independent":
            evaluation = prepare(timeline, area_xy, config, angle_deg=angle_deg, setting=setting)
            replayed = certainty_map(evaluation, config, setting=setting, observations="correlated")
        if replay_held_count(replayed) > allowed * max(1, len(replayed.probability)):
            return map_only_warning(cmap.min_ratio, allowed, replay_short(), subject=subject)
    points = area_points(area_xy, angle_deg, setting, config.optimizer.seed)
    area = area_failing(timeline, area_xy, config, points, setting)
    if area > allowed:
        return map_only_warning(cmap.min_ratio, allowed, area_short(area), subject=subject)
    return ""


def area_short(area: float) -> str:
    """How a plan falls short over the area (:func:`area_failing`), for :func:`map_only_warning`."""
    return (
        f"over the area itself: points drawn in the cells put up to {100 * area:.3f} % of it "
        "below C (`benchmarks/area_fraction.py` measures it)"
    )


def _found_below(prob: NDArray[np.float64], certainty: float, runs: int) -> NDArray[np.float64]:
    """Each cell's probability that a ``runs``-run replay finds it below C: Phi((C - P) / se),
    se = sqrt(P (1 - P) / runs) (a cell of P 0 or 1 is found as it is)."""
    from scipy.special import ndtr

    se = np.sqrt(np.clip(prob * (1.0 - prob), 0.0, None) / runs)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(
            se > 0, (certainty - prob) / np.maximum(se, 1e-300), np.where(prob < certainty, np.inf, -np.inf)
        )
    return np.asarray(ndtr(z), dtype=np.float64)


def found_below_probability(prob: NDArray[np.float64], certainty: float, runs: int) -> NDArray[np.float64]:
    """The probability that a ``runs``-run replay finds each cell below C: P(F >= t) for its
    F ~ Binomial(runs, 1 - P) missed runs, t the fewest misses that put (runs - F) / runs below C.

    >>> found_below_probability(np.array([1.0, 0.0, 0.9975]), 0.9975, 10_000).round(3).tolist()
    [0.0, 1.0, 0.447]
    """
    from scipy.special import bdtrc

    fewest = fewest_misses(runs, certainty)
    if fewest > runs:
        return np.zeros(len(prob))
    q = np.clip(1.0 - prob, 0.0, 1.0)
    return np.asarray(bdtrc(fewest - 1, runs, q), dtype=np.float64)


def fewest_misses(runs: int, certainty: float) -> int:
    """The fewest missed runs of ``runs`` that put a cell's empirical P below C, as a replay
    computes it (hits / runs < C); ``runs + 1`` when none do (C = 0).

    >>> fewest_misses(10_000, 0.9975), fewest_misses(1_000, 0.9975)
    (26, 3)
    """
    misses = np.arange(1, runs + 1)
    below = np.flatnonzero((runs - misses) / runs < certainty)
    return int(misses[below[0]]) if len(below) else runs + 1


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
    below = _found_below(prob, certainty, runs)
    w = np.ones(len(prob)) if weight is None else weight
    mean = float((w * below).sum())
    if not sigmas:
        return mean
    return mean + sigmas * math.sqrt(float((w * below * (1.0 - below)).sum()))


def clustered_replay_spread(cmap: CertaintyMap, runs: int) -> float:
    """The standard deviation of the count of cells a ``runs``-run replay finds below C, with
    neighbouring cells of a map column taken as found below C together.

    A replay samples one error path per dive and run; the cells of a column (one cross-track
    offset) that follow one another along a transect are seen by the same legs at nearly the
    same times, so a run that misses one misses its neighbours: their counts go up and down
    together. The cells a replay may find either way (``CLUSTER_SD`` or more of their own
    standard deviation, found below C with the binomial probability of
    :func:`found_below_probability`) are cut into clusters: the unbroken stretches of a column,
    perfectly correlated within (a cluster's standard deviation is the sum of its cells'),
    independent of one another.

    Measured by :mod:`auvmission.rehearsal` (100 to 200 rehearsed 10,000-run replays each; the
    README's "The replay margin"): the reference plan's count has a standard deviation of 19.1
    where this gives 17.3, the pentagon's (as planned before the end cover reached long wedges)
    15.9 (14.2), the long-lines plan's 5.4 (5.6) and the
    diagonal strip's 37.2 (27.9). Stretches cut at 50 m, as before, gave 13.6, 11.5, 4.3 and
    20.9: the cells of one column stay together over a whole dive (the error grows along it, but
    the run that misses a cell early in the dive drifts further still later in it).
    """
    if not len(cmap.probability):
        return 0.0
    below = found_below_probability(cmap.probability, cmap.certainty, runs)
    sd = np.sqrt(below * (1.0 - below))
    i, j = cmap.workspace.ij  # along, across
    order = np.lexsort((i, j))
    order = order[sd[order] >= CLUSTER_SD]
    if not len(order):
        return 0.0
    broken = (np.diff(j[order]) != 0) | (np.diff(i[order]) != 1)
    stretch = np.cumsum(np.r_[0, broken])
    sums = np.bincount(stretch, weights=sd[order])
    return float(np.sqrt((sums**2).sum()))


def replay_short() -> str:
    """How a plan falls short of the replay margin (:func:`replay_held_count`), for
    :func:`map_only_warning`."""
    return (
        f"with the margin a {REPLAY_RUNS:,}-run replay needs: `auvmission replay --check` may find it short"
    )


def replay_held_count(cmap: CertaintyMap) -> float:
    """The cells a ``REPLAY_RUNS`` replay is expected to find below C, with the margin:
    ``REPLAY_SIGMAS`` standard deviations of the count of independent cells, ``CLUSTER_SIGMAS``
    of the clustered one (:func:`clustered_replay_spread`, about the binomial expected count of
    :func:`found_below_probability`), and the expected count over ``REPLAY_SHARE``, whichever is
    largest."""
    prob, certainty = cmap.probability, cmap.certainty
    mean = expected_replay_failures(prob, certainty, REPLAY_RUNS)
    independent = expected_replay_failures(prob, certainty, REPLAY_RUNS, sigmas=REPLAY_SIGMAS)
    clustered = _binomial_expected(cmap) + CLUSTER_SIGMAS * clustered_replay_spread(cmap, REPLAY_RUNS)
    return max(independent, clustered, mean / REPLAY_SHARE)


def _binomial_expected(cmap: CertaintyMap) -> float:
    """The count of cells a ``REPLAY_RUNS`` replay finds below C on average (binomial: the normal
    approximation of :func:`expected_replay_failures` puts the reference plan at 78.7 cells
    where rehearsed replays found 74.3 and whole ones 73.6, and this gives 74.9)."""
    return float(found_below_probability(cmap.probability, cmap.certainty, REPLAY_RUNS).sum())


@dataclass(frozen=True)
class LineBase:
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


class TimeSearch:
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
        # a replay samples the fix-reset error, which the correlated map predicts; under the
        # independent model the search scores that map too (see :meth:`confirmed`)
        self.replay_scorer = (
            SearchScorer(
                self.workspace,
                fine,
                replace(self.setting, observations="correlated"),
                search_sigmas=SEARCH_SIGMAS,
                quad_nodes=SEARCH_QUAD_NODES,
            )
            if self.setting.observations == "independent"
            else None
        )
        vehicle = config.vehicle
        self.tau_max = max_tau_s(self.setting.model, self.setting.max_sigma_m)
        depths = base.vertex_depths_m()
        self.descent_s = float(np.max(depths)) / vehicle.vertical_speed_mps
        self.margin_s = TIMING_MARGIN_S + vehicle.acceptance_radius_m / vehicle.speed_mps
        # a surfacing inside a line goes on past the split point and back (``surfacing_overlap_m``)
        self.margin_s += 2.0 * config.survey.surfacing_overlap_m / vehicle.speed_mps
        self.margin_s += self.setting.half_cell_along_m / vehicle.speed_mps
        self.evaluations = 0
        #: Called after each candidate (of this search or of its fine stage): the progress bar
        #: follows a pair's steps, not only its end (a pair of a large area takes minutes).
        self.on_evaluate: Callable[[], None] | None = None
        self._bases: dict[bytes, LineBase] = {}
        self._fine: TimeSearch | None = None
        self._points: Workspace | None = None
        self._area: dict[bytes, float] = {}  # area_failing of the candidates checked so far
        self._correlated: tuple[bytes, CertaintyMap] | None = None  # see _replayed_map

    @property
    def refinable(self) -> bool:
        """Whether the search cells are coarser than the map's (a fine stage can follow)."""
        return self.workspace.cell_m != self.setting.cell_m

    def fine(self) -> TimeSearch:
        """The same search on the map's own cells (made once; the fine stage of
        :func:`auvmission.pair_search.anneal_pair`)."""
        if self._fine is None:
            self._fine = TimeSearch(self.base, cell_along_m=self.setting.cell_m[0])
        self._fine.on_evaluate = self.on_evaluate
        return self._fine

    # --- plans without surfacings -------------------------------------------------------------

    def base_for(self, widths: NDArray[np.float64]) -> LineBase:
        key = np.round(widths, 9).tobytes()
        found = self._bases.get(key)
        if found is not None:
            return found
        pattern = self.base.pattern_for(self.angle, offsets_from_widths(widths, self.extent[0]))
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
        made = self._bases[key] = LineBase(
            plan, route, timeline, last, start_times[order], starts[order].astype(float), times
        )
        return made

    def snapped(self, base: LineBase, times: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """Surfacings at the transect starts nearest the given times (``None``: two would share one)."""
        if not len(times) or not len(base.start_times_s):
            return None
        idx = np.abs(base.start_times_s[None, :] - times[:, None]).argmin(axis=1)
        if len(np.unique(idx)) < len(idx):
            return None
        return base.start_positions[idx]

    def greedy_count(self, base: LineBase) -> int:
        """How many surfacings the greedy rule (section 4.2) places on this pattern."""
        return len(self.greedy_positions(base))

    def greedy_positions(self, base: LineBase) -> NDArray[np.float64]:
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
        if self.on_evaluate is not None:
            self.on_evaluate()
        base = self.base_for(widths)
        last = len(base.plan.pattern.path_xy) - 1
        positions = np.clip(positions, 0.0, last)
        plan = base.plan.with_surfacings(tuple(positions.tolist()))
        timeline = plan.timeline()
        setting = self.setting
        sonar = sonar_legs(timeline, setting.sonar_legs, payload=setting.payload)
        sigma_ok = not len(
            sonar_sigma_violations(
                timeline,
                setting.model,
                setting.max_sigma_m,
                mode=setting.sonar_legs,
                half_cell_m=setting.half_cell_along_m,  # the last look of a leg, as the map takes it
                payload=setting.payload,
                sonar=sonar,
            )
        )
        scored = self.scorer.score(timeline, sonar=sonar)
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
        if self.replay_scorer is not None:  # what a replay finds, from the correlated map
            truth = self.replay_scorer.score(timeline, sonar=sonar)
            found = expected_replay_failures(
                truth.probability, setting.certainty, REPLAY_RUNS, weight=truth.weight
            )
            replay_failing = max(replay_failing, found)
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

    def full_resolution(self, cand: TimeCandidate, *, observations: str | None = None) -> CertaintyMap:
        """The candidate's map as the report states it: full cells, full integral (under
        ``observations`` when given, else the mission file's model)."""
        return certainty_map(
            prepare(
                cand.timeline, cand.plan.area_xy, self.config, angle_deg=self.angle, setting=self.setting
            ),
            self.config,
            setting=self.setting,
            observations=observations,
        )

    def area_failing(self, cand: TimeCandidate) -> float:
        """The fraction of the area below C, with ``AREA_SIGMAS`` standard deviations of its
        sampling error to spare (:func:`area_failing`; the same points for every candidate, drawn
        from the optimizer's seed). Cell centres are points the search could learn: a stretch of
        a line where P falls below C, shorter than a cell, costs nothing on them wherever it falls
        between two rows of centres (a surfacing placed so on 25 m cells left 0.52 % of the area
        below C where its centres counted 0.16 %)."""
        key = cand.widths_m.tobytes() + cand.positions.tobytes()
        if key not in self._area:  # a chosen plan is asked again for its report and warning
            if self._points is None:
                seed = self.config.optimizer.seed
                self._points = area_points(self.base.area_xy, self.angle, self.setting, seed)
            self._area[key] = area_failing(
                cand.timeline, cand.plan.area_xy, self.config, self._points, self.setting
            )
        return self._area[key]

    def meets(self, cand: TimeCandidate, limit_cells: int) -> bool:
        return cand.sigma_ok and cand.over_budget == 0 and cand.replay_failing <= limit_cells

    def confirmed(self, cand: TimeCandidate, cmap: CertaintyMap) -> bool:
        """Whether a candidate's full-resolution map meets the requirement, also as a
        ``REPLAY_RUNS`` replay would measure it (see :func:`expected_replay_failures`).

        A replay samples the fix-reset error, which the correlated map predicts exactly. Under
        the independent model (pessimistic on the whole, but not cell by cell: a cell it puts
        just below C may be found below it by a replay's chance too) the replay's count is
        therefore taken from the candidate's correlated map, with the same margin: a 10/6
        reference plan at 0.248 % in the independent map, accepted on that map alone, measured
        0.251 % in a 10,000-run replay and failed ``--check``.

        The area itself must meet the requirement too, not only the cell centres
        (:meth:`area_failing`).
        """
        ratio = self.setting.max_min_ratio
        if cmap.min_ratio > ratio:
            return False
        if self.replay_count(cand, cmap) > ratio * max(1, len(cmap.probability)):
            return False
        return self.area_failing(cand) <= ratio

    def replay_count(self, cand: TimeCandidate, cmap: CertaintyMap) -> float:
        """The count of cells below C a replay of the candidate is held to (with the margin of
        ``REPLAY_SIGMAS`` and ``REPLAY_SHARE``; from its correlated map under the independent
        model, see :meth:`confirmed`), to compare with the allowed count."""
        return replay_held_count(self._replayed_map(cand, cmap))

    def _replayed_map(self, cand: TimeCandidate, cmap: CertaintyMap) -> CertaintyMap:
        """The map a replay samples: ``cmap``, or under the independent model the candidate's
        correlated map (the last one made is kept: a chosen plan is asked for it again)."""
        if self.setting.observations != "independent":
            return cmap
        key = cand.widths_m.tobytes() + cand.positions.tobytes()
        if self._correlated is None or self._correlated[0] != key:
            self._correlated = (key, self.full_resolution(cand, observations="correlated"))
        return self._correlated[1]

    def replay_figures(self, cand: TimeCandidate, cmap: CertaintyMap) -> dict[str, float]:
        """The count of cells below C a ``REPLAY_RUNS`` replay of the candidate is expected to
        find, the clustered standard deviation of that count, the count with the margin the
        plan is held to (:meth:`replay_count`) and the count allowed: report.json's
        ``optimizer.replay_count`` (from the correlated map under the independent model)."""
        true = self._replayed_map(cand, cmap)
        return {
            "expected": round(_binomial_expected(true), 2),
            "clustered_sd": round(clustered_replay_spread(true, REPLAY_RUNS), 2),
            "held_to": round(replay_held_count(true), 2),
            "allowed": round(self.setting.max_min_ratio * len(true.probability), 2),
        }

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
