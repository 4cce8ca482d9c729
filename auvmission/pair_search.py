"""One (lines, surfacings) pair of the time search (:mod:`auvmission.shortest`): its starting
candidates, the coordinate scan, the annealing chains, the polish and the fine stage on the map's
own cells (:func:`anneal_pair`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from auvmission.certainty import CertaintyMap
from auvmission.spacing import Bounds, initial_widths, mutate_widths, width_bounds
from auvmission.time_search import MIN_DIVE_S, TimeCandidate, TimeSearch

__all__ = ["SEARCH_TARGET", "anneal_pair", "pair_starts", "polish", "scan"]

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
ENERGY_SCALE = 0.002
#: Size of a line shift (of the nominal spacing) and of a surfacing slide (of the longest dive)
#: at temperature 1; both shrink with the temperature.
MOVE_SCALE = 0.25
#: Full-resolution checks per pair before it is given up.
MAX_CHECKS = 8
#: The polish (:func:`polish`): first step in map cells, and how many times it is halved.
POLISH_CELLS = 2.0
POLISH_STEPS = 4
#: A polish evaluates at most this many patiences of candidates.
POLISH_PATIENCES = 2
#: Annealing chains per pair, each from another starting candidate; each chain that ends within
#: ``HOPELESS`` times the target is polished (:func:`polish`).
CHAINS = 3
#: The coordinate scan (:func:`scan`): places tried per surfacing or line, and how many times
#: the spans are halved.
SCAN_POINTS = 12
SCAN_LEVELS = 3
#: Sweeps at most per level of the scan.
SCAN_SWEEPS = 2
#: A scan ends after a level when its best, improved this many times over by each level left,
#: would still be hopeless (``HOPELESS`` times the target; on the reference's pairs the second
#: and third levels improved it 1.6 times at most): a pair hundreds of times the target learns
#: it in a third of the steps.
SCAN_GAIN = 4.0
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


def pair_starts(
    search: TimeSearch, count: int, fixes: int, hints: list[NDArray[np.float64]]
) -> list[TimeCandidate]:
    """Starting candidates of a pair, best first: uniform spacing (and spacings found for this
    line count before) with the balanced surfacings, the same snapped to transect starts, and the
    greedy rule's surfacings when it places as many; only a pair with no start of its count at
    all starts from the greedy rule's, whatever it places."""
    bounds = width_bounds(count, search.config)
    uniform = initial_widths(search.total, count, bounds, search.config.survey.edge_offset_m)
    found: list[TimeCandidate] = []
    other: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []  # greedy, another count
    for widths in [uniform, *hints]:
        base = search.base_for(widths)
        times = search.balanced_times(base.last_look_s, fixes)
        placements = [] if times is None else [base.positions_of(times)]
        snapped = None if times is None else search.snapped(base, times)
        if snapped is not None:
            placements.append(snapped)
        greedy = search.greedy_positions(base)
        if len(greedy) == fixes:
            placements.append(greedy)
        elif not placements:
            other.append((widths, greedy))
        found.extend(search.evaluate(widths, p) for p in placements)
    if not found:  # no start has the pair's count: the greedy rule's, whatever it places
        found = [search.evaluate(widths, p) for widths, p in other]
    return sorted(found, key=lambda c: c.energy())


def anneal_pair(
    search: TimeSearch,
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
    """Search spacings and surfacing places of one pair until it meets the requirement: a
    :func:`scan` from the best starting candidate (``starts`` when given, else
    :func:`pair_starts`, with ``extra`` among them), then one annealing chain from each of the
    ``CHAINS`` best, until one meets it (a chain stops after ``patience`` steps without
    progress; one that ends near the requirement is polished, :func:`polish`), then, when
    ``verify`` and ``refine`` and the search cells are coarser than the map's, a fine stage:
    the same on the map's own cells from the polished chain ends, with the steps
    ``COARSE_SHARE`` left over; then, with steps still left, one chain from each start no chain
    ran from (the pair given up as before when its best is hopeless).

    Returns the best candidate, its full-resolution map when ``verify`` and it met there, the
    steps taken and whether the requirement was met (at full resolution when ``verify``).
    """
    # Long (about 180 lines) on purpose: the scan, the chains, the polish and the fine stage
    # share the pair's best candidate, its target and its full-resolution checks (``settled``,
    # ``improves``); as separate functions they would pass all of that state back and forth.
    opt = search.config.optimizer
    bounds: Bounds = width_bounds(count, search.config)
    if not starts:
        starts = pair_starts(search, count, fixes, hints or [])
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
        found = search.replay_count(cand, full)
        allowed = search.setting.max_min_ratio * len(full.probability)
        area = 0.0
        if full.min_ratio <= search.setting.max_min_ratio and found <= allowed:
            area = search.area_failing(cand) * len(full.probability)  # the area, not the centres
            if area <= allowed:
                return True, full
        # met on the search cells only: ask for fewer, by how far the search map was short
        measured = max(found, full.min_ratio * len(full.probability), area)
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
        far = HOPELESS * max(limit, 1)
        cand, used = scan(search, starts[0], bounds, max_steps=coarse_steps, stop=improves, hopeless=far)
        steps += used
        starts = [cand, *starts[1:]]
    near: list[TimeCandidate] = []  # polished chain ends: where a fine stage starts
    ran = 0  # chains run
    for chain, current in enumerate(starts[:CHAINS]):
        if done or steps >= coarse_steps or checks >= MAX_CHECKS or search.exhausted:
            break
        ran = chain + 1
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
            polished, used = polish(search, chain_best, bounds, max_steps=budget, stop=improves)
            steps += used
            near.append(polished)
    if done or steps >= max_steps or search.exhausted or best.replay_failing > HOPELESS * max(target, 1):
        return best, full, steps, done
    if fine_next:
        fine = search.fine()
        ends = {c.positions.tobytes() + c.widths_m.tobytes(): c for c in [best, *near]}
        fine_starts = sorted(
            (fine.evaluate(c.widths_m, c.positions) for c in ends.values()), key=lambda c: c.energy()
        )
        cand, fine_full, used, met = anneal_pair(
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
    # the steps left go to chains from the starts no chain ran from (the reference's 10-line,
    # 5-surfacing pair met so, from its fourth start, after its fine stage had ended)
    rest = starts[ran:]
    if rest and steps < max_steps and checks < MAX_CHECKS and not search.exhausted:
        cand, more_full, used, met = anneal_pair(
            search,
            count,
            fixes,
            rng,
            verify=verify,
            max_steps=max_steps - steps,
            starts=rest,
            patience=patience,
            refine=False,
        )
        steps += used
        if met:
            return cand, more_full, steps, True
    return best, full, steps, done


def polish(
    search: TimeSearch,
    cand: TimeCandidate,
    bounds: Bounds,
    *,
    max_steps: int,
    stop: Callable[[TimeCandidate], bool],
) -> tuple[TimeCandidate, int]:
    """Coordinate descent from a candidate: each line shifted, each surfacing slid, by a step
    either way, the best of all that lowers the energy taken, until no step does; then the steps
    are halved (``POLISH_STEPS`` levels, from ``POLISH_CELLS`` map cells: cross-track for lines,
    along-track travel for surfacings). Stops after ``max_steps`` candidates, when the work budget
    (``max_cell_evaluations``) is spent, or when ``stop`` says a candidate settles the pair.

    The annealing finds the basin; near the requirement its random moves rarely hit the few
    that still lower the failing cells (a surfacing slid by a fraction of a cell, a line shifted
    by a fraction of a metre), and this sweep tries each of them.
    """
    line_m = POLISH_CELLS * search.setting.cell_m[1]
    fix_s = POLISH_CELLS * search.setting.cell_m[0] / search.config.vehicle.speed_mps
    steps = 0
    for _ in range(POLISH_STEPS):
        improved = True
        while improved and steps < max_steps and not search.exhausted:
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
            better = _better(trials, cand)
            if better is not None:
                cand, improved = better, True
                if stop(cand):
                    return cand, steps
        line_m, fix_s = line_m / 2.0, fix_s / 2.0
    return cand, steps


def scan(
    search: TimeSearch,
    cand: TimeCandidate,
    bounds: Bounds,
    *,
    max_steps: int,
    stop: Callable[[TimeCandidate], bool],
    hopeless: float = math.inf,
) -> tuple[TimeCandidate, int]:
    """Coordinate search from a candidate: each surfacing in turn tried at ``SCAN_POINTS``
    times spread over the window where both dives beside it stay within V_max, and each line in
    turn at ``SCAN_POINTS`` shifts up to a quarter of the nominal spacing either way; the best of
    each scan is kept when it lowers the energy. Sweeps repeat while one helps (at most
    ``SCAN_SWEEPS``), then the spans are halved (``SCAN_LEVELS`` levels), around the places
    found. Stops after ``max_steps`` candidates, when the work budget (``max_cell_evaluations``)
    is spent (checked before each surfacing's or line's trials), when ``stop`` says a candidate
    settles the pair, or after a level when the best would still fail more than ``hopeless``
    (expected replay failures) if each level left cut its failures by ``SCAN_GAIN``.

    Unlike the annealing's random moves, a scan sees the whole window of a surfacing at once:
    where the surfacings of a pair go decides most of its failing cells, and one moved from a
    transect start to the middle of a line is a long way for a random walk.
    """
    span_m = search.config.survey.spacing_m / 4.0
    steps = 0
    for level in range(SCAN_LEVELS):
        if level and cand.replay_failing > hopeless * SCAN_GAIN ** (SCAN_LEVELS - level):
            return cand, steps
        improved, sweeps = True, 0
        while improved and steps < max_steps and sweeps < SCAN_SWEEPS:
            improved, sweeps = False, sweeps + 1
            for k in range(len(cand.positions)):
                if steps >= max_steps or search.exhausted:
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
                better = _better(trials, cand)
                if better is not None:
                    cand, improved = better, True
                    if stop(cand):
                        return cand, steps
            shift = span_m / 2.0**level
            for line in range(1, len(cand.widths_m)):
                if steps >= max_steps or search.exhausted:
                    return cand, steps
                trials = []
                for d in np.linspace(-shift, shift, SCAN_POINTS):
                    out = cand.widths_m.copy()
                    out[line - 1] += d
                    out[line] -= d
                    if np.all(out >= bounds.lo - 1e-9) and np.all(out <= bounds.hi + 1e-9):
                        trials.append(search.evaluate(out, cand.positions))
                steps += len(trials)
                better = _better(trials, cand)
                if better is not None:
                    cand, improved = better, True
                    if stop(cand):
                        return cand, steps
    return cand, steps


def _better(trials: Sequence[TimeCandidate], cand: TimeCandidate) -> TimeCandidate | None:
    """The trial of lowest energy when it is lower than the candidate's (the first such of
    equal energies), else ``None``."""
    if not trials:
        return None
    best = min(trials, key=lambda c: c.energy())
    return best if best.energy() < cand.energy() else None


def _move_fix(
    search: TimeSearch, cand: TimeCandidate, temperature: float, rng: np.random.Generator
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
