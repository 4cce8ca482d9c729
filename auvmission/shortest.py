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
  from it; pairs with fewer lines are not searched. When no line count meets it so, the walk is
  made again with a surfacing before every transect (where the error, not the spacing, is what
  fails: a sidescan's nadir gap, seen from the next line, needs a small error), and the pairs
  then go up to that many surfacings. A line count whose probe ends near the requirement
  (within ``NEAR_PROBE`` times the target) is probed once more with one surfacing more, and its
  pairs then go up to that many. A pair that fails rules out every pair with no more lines
  and no more surfacings.
* Each pair starts with a coordinate scan (:func:`auvmission.pair_search.scan`): every
  surfacing in turn tried across the whole window where both dives beside it stay within
  ``max_sigma_m``, every line shifted up to a quarter of the nominal spacing either way, the
  best of each scan kept, the spans halved when a sweep no longer helps. A pair that a scan
  leaves far from the requirement (``HOPELESS`` times the target) is given up; otherwise
  annealing chains follow (and, with the pair's steps left after them and the fine stage, one
  chain from each start no chain ran from).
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
* A pair still near the requirement after that is annealed again on the map's own cells (a fine
  stage, ``COARSE_SHARE`` of the pair's steps being kept for it), from its polished chain ends:
  there the search map is the full map but for the quadrature.
* A pair whose estimate passes the usable endurance, or whose estimated energy passes the
  usable battery (by ``BUDGET_SLACK``), is not searched, and a probe too long for them takes
  fewer spare surfacings or tries fewer lines, not more: a pair that fails on its budget rules
  out no shorter pair (``no_pair_fits`` when every pair is too long).
* Once the walk has a plan, one line fewer than its fewest is tried with as many surfacings as
  keep it shorter than that plan (at most ``MAX_FEWER_FIXES`` more than the walk tried), then
  the fewest of them that meet the requirement, by bisection, and on down a line at a time while
  a count finds a shorter plan, with random numbers of its own (the walk before it is
  unchanged): where a surfacing costs little beside a line (a shallow survey, a short fix wait)
  many surfacings on fewer lines are the shorter mission.
* Where no placement keeps ``max_sigma_m`` (the error passes it within one descent after a fix)
  nothing is searched: no plan can meet the requirement (``max_sigma_unreachable``).
* The two baselines are scored too, and one shorter than the search's plan that meets the
  requirement with the replay margin is written instead (``optimizer.fallback`` names it).
* When the walk ends with no plan that meets the requirement (its step or work budget spent, or
  no pair met it), report.json's two baselines on the uniform pattern are mapped too (a fix
  before every transect, ``fix-every-transect``, and the greedy surfacings, ``greedy-uniform``),
  and the written plan is the shortest of those that meet the requirement on their maps
  (``optimizer.fallback`` names the baseline when it is one; a plan without the replay margin
  keeps its warning): a plan that misses the requirement is never written where a baseline
  meets it.

The candidates (a plan from spacings and surfacing positions, and its score) are
:mod:`auvmission.time_search`'s; one pair's search is :mod:`auvmission.pair_search`'s.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from auvmission.certainty import CertaintyMap, Progress
from auvmission.errors import AuvMissionWarning, InfeasibleMissionError
from auvmission.pair_search import SEARCH_TARGET, anneal_pair
from auvmission.pattern import uniform_offsets
from auvmission.plan import Plan
from auvmission.spacing import initial_widths, width_bounds
from auvmission.surfacing import greedy_surfacing_result
from auvmission.time_search import (
    TimeCandidate,
    TimeSearch,
    area_short,
    expected_replay_failures,
    map_only_warning,
    replay_short,
)

__all__ = [
    "PairResult",
    "TimeCandidate",
    "TimeOptimization",
    "expected_replay_failures",
    "fallback_rank",
    "optimize_time",
]

#: The whole search takes at most this many times ``iterations`` annealing steps (each pair at
#: most ``iterations``); the work budget ``max_cell_evaluations`` may stop it earlier.
PAIR_BUDGETS = 4
#: Line counts up to this many above the nominal one (``survey.spacing_m``) are searched.
MAX_EXTRA_LINES = 8
#: Surfacings beyond the fewest that V_max needs that a line count is tried with.
EXTRA_FIXES = 2
#: Surfacings beyond those the walk tried that one line fewer is tried with, at most (where a
#: surfacing costs little beside a line: see ``optimize_time``'s third step).
MAX_FEWER_FIXES = 32
#: A line count whose probe ends within this many times the pair's target (``SEARCH_TARGET`` of
#: the allowed count, on the search cells) is probed once more with one surfacing more before
#: more lines are tried: under the independent model the reference's 10 lines with 6 surfacings
#: ended at 1.2 times the target, and 10 with 7 (3,740 s) meets it where 11 lines took 3,854 s.
NEAR_PROBE = 1.5
#: A pair whose estimate (uniform spacing) passes the usable endurance by more than this share
#: is not searched: the spacings change a mission's time by its turns only.
BUDGET_SLACK = 0.02
#: The progress is reported every this many candidates of a pair, and at the end of each pair.
PROGRESS_EVERY = 10


@dataclass(frozen=True)
class PairResult:
    """How one (lines, surfacings) pair went."""

    lines: int
    fixes: int
    estimated_s: float
    met: bool
    steps: int
    min_ratio: float
    best_fixes: int  # the surfacings of its best (a pair with no start of its count has another)
    #: Whether its best passed the full-resolution map with the replay margin (``met`` of a
    #: probe is on the search cells only: such a candidate is checked later, or never).
    confirmed: bool = False

    def to_dict(self) -> dict[str, object]:
        return {
            "lines": self.lines,
            "fixes": self.fixes,
            "estimated_duration_s": round(self.estimated_s, 1),
            "met": self.met,
            "confirmed": self.confirmed,
            "steps": self.steps,
            "search_min_ratio": round(self.min_ratio, 6),
            "best_fixes": self.best_fixes,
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
    replay_margin: bool = False
    area_min_ratio: float = 0.0
    #: The warning of a plan met on its map only ('' when none): report.json's requirement.caveat.
    caveat: str = ""
    #: The count of cells below C a 10,000-run replay is expected to find, its clustered standard
    #: deviation, the count with the margin and the count allowed (``TimeSearch.replay_figures``).
    replay_count: dict[str, float] | None = None
    #: The baseline written instead of the search's best when the search found no plan that meets
    #: the requirement and the baseline does ('' when the plan is the search's own).
    fallback: str = ""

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
            "replay_margin": self.replay_margin,
            "replay_count": self.replay_count,
            "area_min_ratio": round(self.area_min_ratio, 6),
            "subarea_widths_m": [round(float(w), 4) for w in self.widths_m],
            "pairs": [p.to_dict() for p in self.pairs],
            "caveat": self.caveat,
            "fallback": self.fallback or None,
        }


def optimize_time(base: Plan, *, progress: Progress | None = None) -> TimeOptimization:
    """The shortest plan that meets the requirement (see the module docstring)."""
    # Long (about 170 lines) on purpose: the probe for the fewest lines and the walk over the
    # pairs share one step budget, the pairs tried and failed, and the candidates met on the
    # search cells but not yet checked (``run``, ``probe``, ``dominated``); the two phases read
    # top to bottom as the module docstring describes them.
    config = base.config
    search = TimeSearch(base)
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
    bests: list[TimeCandidate] = []  # each tried pair's best, as ``tried``
    passed: set[int] = set()  # the candidates (id) that passed the full-resolution check
    failed: list[tuple[int, int]] = []
    fewest: dict[int, int | None] = {}
    manoeuvre = _manoeuvre_s(search)
    manoeuvre_wh = _manoeuvre_s(search, energy=True)

    def fixes_for(n: int) -> int | None:
        if n not in fewest:
            widths = initial_widths(search.total, n, width_bounds(n, config), survey.edge_offset_m)
            line_base = search.base_for(widths)
            balanced = search.fewest_fixes(line_base.last_look_s)
            greedy = search.greedy_count(line_base)
            fewest[n] = greedy if balanced is None else min(balanced, greedy)
        return fewest[n]

    def transect_starts(n: int) -> int:  # transects after the first (their starts)
        widths = initial_widths(search.total, n, width_bounds(n, config), survey.edge_offset_m)
        return len(search.base_for(widths).start_positions)

    def estimate(n: int, k: int) -> float:
        widths = initial_widths(search.total, n, width_bounds(n, config), survey.edge_offset_m)
        return search.base_for(widths).timeline.duration_s + k * manoeuvre

    hints: dict[int, list[NDArray[np.float64]]] = {}
    unverified: list[TimeCandidate] = []  # met on the search cells, not yet checked
    # met on the search cells while probing, or with another count than their pair: by pair
    probed: dict[tuple[int, int], TimeCandidate] = {}

    shown = 0  # the progress shown so far: it never goes back

    def show(done: int) -> None:
        nonlocal shown
        if progress is not None and done > shown:
            shown = min(done, budget)
            progress(shown, budget)

    def run(n: int, k: int, verify: bool) -> tuple[TimeCandidate, CertaintyMap | None, bool]:
        nonlocal used
        ticks = 0

        def tick() -> None:  # each candidate of the pair (about one step)
            nonlocal ticks
            ticks += 1
            if ticks % PROGRESS_EVERY == 0:
                show(used + ticks)

        search.on_evaluate = tick
        steps_left = max(1, min(config.optimizer.iterations, budget - used))
        cand, full, steps, met = anneal_pair(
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
        fixes = len(cand.positions)
        # met with another count than the pair's (a pair with no start of its count starts from
        # the greedy rule's): not this pair's answer, but that count's pair's
        other = met and fixes != k
        if met and (full is None or other):  # not checked as this pair's answer
            probed.setdefault((n, fixes), cand)  # checked first when the walk comes to its pair
            unverified.append(cand)
        if other and verify:
            met, full = False, None
        used += steps
        search.on_evaluate = None
        tried.append(PairResult(n, k, estimate(n, k), met and fixes == k, steps, cand.min_ratio, fixes))
        bests.append(cand)
        if met and full is not None:  # checked by anneal_pair (verify)
            passed.add(id(cand))
        show(used)
        if not met and not covered_over_budget(cand):  # a pair too long rules out no shorter one
            failed.append((n, k))
        return cand, full, met

    def too_long(n: int, k: int) -> bool:
        """Whether a pair's estimate passes the usable endurance, or its estimated energy (the
        line count's energy without surfacings, and each surfacing's) passes the usable battery,
        by more than ``BUDGET_SLACK``: no spacing brings it within
        (found by an audit, with ``covered_over_budget``; the battery by a later one: a probe
        of 7 lines with 3 surfacings, 76 Wh of 73.6, ruled out 7 with 2, 71.5 Wh, which met it)."""
        vehicle = config.vehicle
        slack = 1.0 + BUDGET_SLACK
        if estimate(n, k) > slack * vehicle.usable_endurance_s:
            return True
        return energy_for(n) + k * manoeuvre_wh > slack * vehicle.usable_battery_wh

    def energy_for(n: int) -> float:  # the line count's uniform plan without surfacings
        widths = initial_widths(search.total, n, width_bounds(n, config), survey.edge_offset_m)
        return search.base_for(widths).timeline.energy_wh(config.vehicle)

    def covered_over_budget(cand: TimeCandidate) -> bool:
        """Whether a candidate meets the requirement on the search cells but for its budgets:
        more lines or surfacings only lengthen it (found by an audit: a box whose estimate passed
        the endurance by 5 % probed 8 lines with 4 surfacings, over the budget, then more lines
        and no fewer, and 7 lines with 1, 1,224 s, were never tried)."""
        target = SEARCH_TARGET * search.setting.max_min_ratio * cand.cells
        return cand.over_budget > 0 and cand.sigma_ok and cand.replay_failing <= target

    def dominated(n: int, k: int) -> bool:
        return any(n <= fn and k <= fk for fn, fk in failed)

    # 1. the fewest lines that meet the requirement with a few spare surfacings; when no line
    #    count does, with a surfacing before every transect (the error, not the spacing, may be
    #    what fails: a sidescan's nadir gap seen from the next line needs a small error)
    best_any: TimeCandidate | None = None

    more: dict[int, int] = {}  # line counts probed again with one surfacing more (``NEAR_PROBE``)

    def near(cand: TimeCandidate) -> bool:
        target = SEARCH_TARGET * search.setting.max_min_ratio * cand.cells
        return cand.sigma_ok and cand.over_budget == 0 and cand.replay_failing <= NEAR_PROBE * target

    def probe(n: int, extra: Callable[[int], int]) -> bool:
        nonlocal best_any
        k0 = fixes_for(n)
        if k0 is None:
            return False
        k = k0 + extra(n) + more.get(n, 0)
        while k > k0 and too_long(n, k):  # the spare surfacings the endurance leaves room for
            k -= 1
        if too_long(n, k):  # too long even with the fewest: fewer lines may fit, more cannot
            return True
        cand, _, met = run(n, k, verify=False)
        if best_any is None or cand.energy() < best_any.energy():
            best_any = cand
        if not met and n not in more and near(cand) and not search.exhausted and used < budget:
            more[n] = 1
            return probe(n, extra)
        return met or covered_over_budget(cand)  # too long with this many: fewer lines may do

    def fewest_lines(extra: Callable[[int], int]) -> int | None:
        """The fewest lines that meet the requirement with ``extra(n)`` spare surfacings."""
        index = counts.index(min(counts, key=lambda n: abs(n - nominal)))
        if probe(counts[index], extra):
            while index > 0 and not search.exhausted and used < budget and probe(counts[index - 1], extra):
                index -= 1
            return counts[index]
        # more lines: double the step until a count meets it, then bisect
        low, high, step = index, None, 1
        while not search.exhausted and used < budget and low + 1 < len(counts):
            trial = min(low + step, len(counts) - 1)
            if probe(counts[trial], extra):
                high = trial
                break
            low, step = trial, 2 * step
        while high is not None and high - low > 1 and not search.exhausted and used < budget:
            mid = (low + high) // 2
            low, high = (low, mid) if probe(counts[mid], extra) else (mid, high)
        return None if high is None else counts[high]

    def every_transect(n: int) -> int:  # spare surfacings that put one before every transect
        k0 = fixes_for(n) or 0
        return max(2 * EXTRA_FIXES, transect_starts(n) - k0)

    def few(n: int) -> int:  # the spare surfacings of the first walk
        return EXTRA_FIXES

    extra: Callable[[int], int] = few
    # found by an audit: where no placement keeps max_sigma_m (the error passes it within one
    # descent after a fix), no plan meets the requirement, and the walk searched for minutes
    # before it said so; the baselines are mapped instead
    unreachable = not greedy_surfacing_result(base, warn=False).kept
    if unreachable:
        greedy_surfacing_result(base)  # says why, in its words
    feasible_count = None if unreachable else fewest_lines(extra)
    if feasible_count is None and not unreachable and not search.exhausted and used < budget:
        extra = every_transect
        feasible_count = fewest_lines(extra)

    def _fewer_lines(found_s: float, feasible: int) -> tuple[TimeCandidate, CertaintyMap] | None:
        """3. One line fewer than the fewest found with the walk's spare surfacings, with every
        surfacing more that keeps it shorter than the plan found (found by an audit: on a
        shallow survey with a short fix wait a surfacing costs a twentieth of a line, and 5
        lines with 14 surfacings took 3,534 s where the walk wrote 6 with 7 in 3,921 s). Its
        most surfacings are tried first; when they meet the requirement the fewest that do is
        bisected for, and the next count down is tried against that plan. Its own random
        numbers: the walk before it is as it was."""
        nonlocal rng
        best: tuple[TimeCandidate, CertaintyMap] | None = None
        index = counts.index(feasible)
        # and on down, one count at a time, while a count finds a shorter plan (found by a
        # later audit: from 6 lines the step reached 5 with 8 surfacings, 3,347 s, where 4 with
        # 13 took 2,883 s)
        while index > 0 and not search.exhausted and used < budget and manoeuvre > 0:
            index -= 1
            n = counts[index]
            k0 = fixes_for(n)
            if k0 is None:
                break
            tried_k = max((p.fixes for p in tried if p.lines == n), default=k0 + extra(n) + more.get(n, 0))
            top = math.ceil((found_s - estimate(n, 0)) / manoeuvre) - 1  # estimate(n, top) < found_s
            top = min(top, tried_k + MAX_FEWER_FIXES)
            while top > tried_k and too_long(n, top):
                top -= 1
            if top <= tried_k:
                break
            walk_rng, rng = rng, np.random.default_rng([config.optimizer.seed, n, top])
            found: tuple[TimeCandidate, CertaintyMap] | None = None
            low, high = tried_k, top
            k = top
            while low < high and not search.exhausted and used < budget:
                cand, full, met = run(n, k, verify=True)
                if met and full is not None and cand.duration_s < found_s:
                    found, high = (cand, full), k
                elif found is None:
                    break  # the most surfacings do not meet it: no fewer do
                else:
                    low = k
                k = (low + high) // 2
                if k <= low:
                    break
            rng = walk_rng
            if found is None:
                break
            best, found_s = found, found[0].duration_s
        return best

    # 2. the pairs in order of mission time, from the fewest lines found to meet it
    chosen: tuple[TimeCandidate, CertaintyMap] | None = None
    stopped_by = "met"
    if feasible_count is not None:
        pairs = []
        for n in counts:
            k0 = fixes_for(n)
            if n < feasible_count or k0 is None:
                continue
            for k in range(k0, k0 + extra(n) + more.get(n, 0) + 1):
                pairs.append((estimate(n, k), n, k))
        walked = skipped = 0
        for _, n, k in sorted(pairs):
            if dominated(n, k) or too_long(n, k):
                skipped += too_long(n, k)
                continue
            walked += 1
            if search.exhausted or used >= budget:
                stopped_by = "work_budget" if search.exhausted else "iterations"
                break
            if (n, k) in probed:  # met on the search cells while probing: check it first
                cmap = search.full_resolution(probed[(n, k)])
                if search.confirmed(probed[(n, k)], cmap):
                    chosen = (probed[(n, k)], cmap)
                    passed.add(id(chosen[0]))
                    break
            cand, full, met = run(n, k, verify=True)
            if best_any is None or cand.energy() < best_any.energy():
                best_any = cand
            if met and full is not None:
                chosen = (cand, full)
                break
        else:  # found by an audit: "no pair met" where every pair was too long to be searched
            stopped_by = "no_pair_fits" if skipped and not walked else "no_pair_met"
    elif unreachable:
        stopped_by = "max_sigma_unreachable"
        widths, starts = _baseline_widths(search)
        best_any = search.evaluate(widths, starts)  # the fallback's start: no pair was annealed
    elif search.exhausted or used >= budget:  # the walk ran out before a line count met it
        stopped_by = "work_budget" if search.exhausted else "iterations"
    else:
        stopped_by = "no_line_count_met"
    if chosen is not None and feasible_count is not None:
        fewer = _fewer_lines(chosen[0].duration_s, feasible_count)
        if fewer is not None:
            chosen = fewer
    if chosen is None:
        for cand in sorted(unverified, key=lambda c: (c.duration_s, c.energy())):
            cmap = search.full_resolution(cand)
            if search.confirmed(cand, cmap):
                chosen = (cand, cmap)
                passed.add(id(cand))
                break
    margin = chosen is not None  # every way above checked the replay margin too
    fallback = ""
    shorter = _shorter_baseline(search, chosen[0]) if chosen is not None else None
    if shorter is not None:  # found by an audit: a short search wrote 2,448 s beside 2,201 s
        searched_s = chosen[0].duration_s if chosen is not None else 0.0
        chosen, fallback = shorter
        warnings.warn(
            f"written: the {fallback} baseline ({FALLBACKS[fallback]}, {chosen[0].duration_s:,.0f} s), "
            f"which meets the requirement with the replay margin and is shorter than the search's "
            f"best ({searched_s:,.0f} s); a larger [optimizer] iterations may find a shorter plan",
            AuvMissionWarning,
            stacklevel=2,
        )
    if chosen is None:
        if best_any is None:  # found by an audit: every pair too long for the budgets, none annealed
            widths, starts = _baseline_widths(search)
            best_any = search.evaluate(widths, starts)
            stopped_by = stopped_by if unreachable else "no_pair_fits"
        if stopped_by == "met":
            stopped_by = "no_pair_met"
        chosen, fallback = _fallback(search, best_any)
        if unreachable and not fallback:  # its best is the baseline itself
            fallback = FALLBACK
    show(budget)
    cand, cmap = chosen
    met = bool(cmap.min_ratio <= search.setting.max_min_ratio and cand.over_budget == 0 and cand.sigma_ok)
    caveat = ""
    if met and not margin:
        margin = search.confirmed(cand, cmap)
        if margin:
            passed.add(id(cand))
        else:
            allowed = search.setting.max_min_ratio
            replay_ok = search.replay_count(cand, cmap) <= allowed * max(1, len(cmap.probability))
            if replay_ok:
                short = area_short(search.area_failing(cand))
            else:
                short = replay_short()
            caveat = map_only_warning(cmap.min_ratio, allowed, short)
            warnings.warn(caveat, stacklevel=2)
    if fallback and met and shorter is None:
        warnings.warn(
            f"the search found no plan that meets the requirement ({_STOPPED.get(stopped_by, stopped_by)}); "
            f"written: the {fallback} baseline ({FALLBACKS[fallback]}, "
            f"{cand.duration_s:,.0f} s), which meets it; a larger [optimizer] iterations or "
            "max_cell_evaluations may find a shorter plan",
            AuvMissionWarning,
            stacklevel=2,
        )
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
        pairs=tuple(replace(p, confirmed=id(c) in passed) for p, c in zip(tried, bests, strict=True)),
        max_overlap=round(max(overlap, 0.0), 6),
        replay_margin=bool(met and margin),
        area_min_ratio=search.area_failing(cand),
        caveat=caveat,
        replay_count=search.replay_figures(cand, cmap),
        fallback=fallback,
    )


#: What ``stopped_by`` says of a walk that found no plan meeting the requirement, in words.
_STOPPED = {
    "work_budget": "its work budget, [optimizer] max_cell_evaluations, ran out first",
    "iterations": (
        f"its step budget, [optimizer] iterations for each of at most {PAIR_BUDGETS} pairs, ran out first"
    ),
    "no_pair_met": "no pair of line and surfacing counts it searched met it",
    "no_line_count_met": "no line count it searched met it",
    "max_sigma_unreachable": "max_sigma_m cannot be kept on every sonar leg, so none can: not searched",
    "no_pair_fits": "every pair of line and surfacing counts passes the usable endurance or battery",
}

#: The baseline the search falls back on first (report.json's ``baselines`` name).
FALLBACK = "fix-every-transect"
#: The greedy-uniform baseline is mapped for the fallback only when its search map puts at most
#: this many times the allowed share of cells below C.
GREEDY_NEAR = 2.0
#: The baselines it may fall back on (report.json's ``baselines``), in words.
FALLBACKS = {
    FALLBACK: "uniform spacing, a GPS fix before every transect",
    "greedy-uniform": "uniform spacing, the greedy surfacings",
}


def _baseline_widths(search: TimeSearch) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The uniform pattern's subarea widths and its transect starts (the baselines' pattern)."""
    lo, hi = search.extent
    widths = np.diff(np.array([lo, *search.base.pattern.offsets_m, hi], float))
    return widths, np.asarray(search.base_for(widths).start_positions, float)


def _shorter_baseline(
    search: TimeSearch, chosen: TimeCandidate
) -> tuple[tuple[TimeCandidate, CertaintyMap], str] | None:
    """A baseline shorter than the search's confirmed plan that meets the requirement with the
    replay margin too, and its name (None when there is none): the search's plan is written only
    where no baseline beats it. A baseline is mapped at full resolution only when it is shorter
    and near the requirement on the search cells (most often neither: the reference's are
    longer)."""
    widths, starts = _baseline_widths(search)
    line_base = search.base_for(widths)
    ratio = search.setting.max_min_ratio
    options = [
        (lambda: search.evaluate(widths, starts), FALLBACK),
        (
            lambda: search.evaluate(
                widths, np.array(greedy_surfacing_result(line_base.plan, warn=False).positions, float)
            ),
            "greedy-uniform",
        ),
    ]
    found: list[tuple[TimeCandidate, CertaintyMap, str]] = []
    for make, name in options:
        cand = make()
        if cand.duration_s >= chosen.duration_s or not (cand.sigma_ok and cand.over_budget == 0):
            continue
        if cand.min_ratio > GREEDY_NEAR * ratio:
            continue
        cmap = search.full_resolution(cand)
        if cmap.min_ratio <= ratio and search.confirmed(cand, cmap):
            found.append((cand, cmap, name))
    if not found:
        return None
    cand, cmap, name = min(found, key=lambda e: (e[0].duration_s, e[0].energy()))
    return (cand, cmap), name


def _fallback(search: TimeSearch, best: TimeCandidate) -> tuple[tuple[TimeCandidate, CertaintyMap], str]:
    """The search's best candidate or, when one meets the requirement on its map and the best does
    not (or is shorter, meeting it too), a baseline on the uniform pattern: a fix before every
    transect (report.json's ``fix-every-transect``) or the greedy surfacings (``greedy-uniform``),
    and its name ('' for the search's best). Of
    two that meet it the shorter is written, with or without the replay margin (a plan without
    it is written with its warning, as before): the 4 x box of ``bench_plan.py`` met it on its
    map at 3.94 h without the margin, a 10,000-run replay then passing it at 0.211 %, where its
    baseline kept the margin at 4.32 h."""
    widths, starts = _baseline_widths(search)
    line_base = search.base_for(widths)
    options = [(best, ""), (search.evaluate(widths, starts), FALLBACK)]
    ratio = search.setting.max_min_ratio

    def meets(cand: TimeCandidate, cmap: CertaintyMap) -> bool:
        return cmap.min_ratio <= ratio and cand.over_budget == 0 and cand.sigma_ok

    def rank(entry: tuple[TimeCandidate, CertaintyMap, str]) -> tuple[bool, float, bool, float, bool]:
        cand, cmap, name = entry
        met = meets(cand, cmap)
        confirmed = met and search.confirmed(cand, cmap)
        return fallback_rank(met, confirmed, cand.duration_s, cand.energy(), baseline=bool(name))

    mapped = [(cand, search.full_resolution(cand), name) for cand, name in options]
    # found by an audit: a short search wrote a plan that missed the requirement beside a
    # greedy-uniform baseline, the --no-optimize plan, that met it. It is mapped at full
    # resolution only where it may be written: near the requirement on the search map and
    # shorter than every option that meets it (a full map of a plan with few surfacings is the
    # dearest of all: the 4 x box's took a minute)
    positions = np.array(greedy_surfacing_result(line_base.plan, warn=False).positions, float)
    greedy = search.evaluate(widths, positions)
    shortest = min((c.duration_s for c, m, _ in mapped if meets(c, m)), default=math.inf)
    near = greedy.min_ratio <= GREEDY_NEAR * ratio and greedy.sigma_ok and greedy.over_budget == 0
    if near and greedy.duration_s < shortest:
        mapped.append((greedy, search.full_resolution(greedy), "greedy-uniform"))
    cand, cmap, name = min(mapped, key=rank)
    return (cand, cmap), name


def fallback_rank(
    meets: bool, confirmed: bool, duration_s: float, energy: float, *, baseline: bool
) -> tuple[bool, float, bool, float, bool]:
    """The order of :func:`_fallback`'s choice (the least first): a plan that meets the
    requirement on its map before one that does not, then the shorter, then the one with the
    replay margin, then the lower annealing energy; of none that meets it, the search's best.

    >>> sorted([(True, False, 3.0, 0.1, False), (True, True, 4.0, 0.0, True)],
    ...        key=lambda r: fallback_rank(*r[:4], baseline=r[4]))[0][2]
    3.0
    """
    if not meets:
        return (True, 0.0, True, 0.0, baseline)
    return (False, duration_s, not confirmed, energy, baseline)


def _manoeuvre_s(search: TimeSearch, *, energy: bool = False) -> float:
    """What one surfacing adds to the mission time (ascent, wait, descent), or with ``energy``
    to its energy (Wh)."""
    base = search.base
    vehicle = search.config.vehicle
    n = len(base.pattern.path_xy)
    plain = base.timeline()
    one = base.with_surfacings((float(n // 2),)).timeline() if n > 2 else plain
    if energy:
        return max(0.0, one.energy_wh(vehicle) - plain.energy_wh(vehicle))
    return max(0.0, one.duration_s - plain.duration_s)
