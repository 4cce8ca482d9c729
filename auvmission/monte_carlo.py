"""Monte Carlo certainty: sampled error paths of the navigation model.

:func:`monte_carlo_certainty` is the ``monte-carlo`` combination mode, the reference for the
closed forms of :mod:`auvmission.combine`; :func:`tighten_by_monte_carlo` estimates the cells of
the correlated map whose error bound passes :data:`BOUND_TOLERANCE` within the interval the bound
allows. Tests: ``tests/test_monte_carlo.py``.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from auvmission.errors import AuvMissionWarning
from auvmission.items import counted
from auvmission.navigation import NavigationModel
from auvmission.workspace import Looks

__all__ = [
    "BOUND_TOLERANCE",
    "MC_BOUND_SIGMAS",
    "MC_FALLBACK_LOOK_SAMPLES",
    "MIN_FALLBACK_SAMPLES",
    "Progress",
    "monte_carlo_certainty",
    "tighten_by_monte_carlo",
]

#: A progress callback: ``(done, total)``.
Progress = Callable[[int, int], None]


def monte_carlo_certainty(
    looks: Looks,
    cells: int,
    model: NavigationModel,
    intervals: tuple[tuple[float, float], ...],
    samples: int,
    rng: np.random.Generator,
    progress: Progress | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Empirical P(Z >= D_min) over sampled error paths (chunks of samples, vectorised)."""
    hits = np.zeros(cells)
    if len(looks) == 0:
        return hits, hits
    order = np.argsort(looks.t_s, kind="stable")
    t, tau, dive = looks.t_s[order], looks.tau_s[order], looks.dive[order]
    cell, offset, normal = looks.cell[order], looks.offset_m[order], looks.normal[order]
    chunk = max(1, min(samples, 2_000_000 // max(1, len(looks))))
    done = 0
    while done < samples:
        n = min(chunk, samples - done)
        err = model.sample(t, dive, tau, n, rng)  # (n, looks, 2)
        e_cross = (err * normal[None]).sum(axis=2)
        r = offset[None, :] - e_cross
        hit = np.zeros(r.shape, bool)
        for lo, hi in intervals:
            hit |= (r >= lo) & (r <= hi)
        seen = np.zeros((n, cells), bool)
        rows, cols = np.nonzero(hit)
        seen[rows, cell[cols]] = True
        hits += seen.sum(axis=0)
        done += n
        if progress:
            progress(done, samples)
    prob = hits / samples
    return prob, np.sqrt(prob * (1 - prob) / samples)


#: A correlated cell whose error bound passes this is estimated by Monte Carlo instead, when that
#: at least halves its bound.
BOUND_TOLERANCE = 1e-2
#: The error bound of a cell estimated by Monte Carlo, in standard errors.
MC_BOUND_SIGMAS = 4.0
#: Work budget of that estimate, in looks x samples (a few seconds on this project's 2-core machine):
#: past it, fewer samples (down to :data:`MIN_FALLBACK_SAMPLES`), then only the loosest cells;
#: the cells left keep their stated bound.
MC_FALLBACK_LOOK_SAMPLES = 5e7
MIN_FALLBACK_SAMPLES = 200


def _keeps(count: int) -> str:
    return "keeps its bound" if count == 1 else "keep their bound"


def tighten_by_monte_carlo(
    looks: Looks,
    prob: NDArray[np.float64],
    bound: NDArray[np.float64],
    model: NavigationModel,
    intervals: tuple[tuple[float, float], ...],
    samples: int,
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Cells whose bound passes :data:`BOUND_TOLERANCE`, estimated by Monte Carlo over their own
    looks (the joint error of a subset of looks is sampled exactly), kept within
    [lower bound, lower bound + bound]; their bound becomes MC_BOUND_SIGMAS standard errors (only
    where that at least halves it)."""
    loose = np.flatnonzero(bound > BOUND_TOLERANCE)
    if not len(loose):
        return prob, bound, 0
    # the loosest cells first, within the work budget (fewer samples first, then fewer cells)
    loose = loose[np.argsort(-bound[loose], kind="stable")]
    per_cell = np.bincount(looks.cell, minlength=len(prob))[loose]
    total = int(per_cell.sum())
    asked = samples
    if total * samples > MC_FALLBACK_LOOK_SAMPLES:
        samples = max(MIN_FALLBACK_SAMPLES, int(MC_FALLBACK_LOOK_SAMPLES // max(total, 1)))
    fits = np.cumsum(per_cell) * samples <= MC_FALLBACK_LOOK_SAMPLES
    fits[0] = True
    left = int((~fits).sum())
    loose = np.sort(loose[fits])
    index = np.full(len(prob), -1, np.int64)
    index[loose] = np.arange(len(loose))
    sel = index[looks.cell] >= 0
    sub = Looks(
        index[looks.cell[sel]],
        looks.leg[sel],
        looks.offset_m[sel],
        looks.t_s[sel],
        looks.tau_s[sel],
        looks.dive[sel],
        looks.normal[sel],
    )
    estimate, _ = monte_carlo_certainty(sub, len(loose), model, intervals, samples, rng, None)
    stderr = np.sqrt((estimate * (1.0 - estimate) + 1.0 / samples) / samples)
    better = MC_BOUND_SIGMAS * stderr < 0.5 * bound[loose]
    if not better.any():
        return prob, bound, 0
    kept = loose[~better]  # where the estimate would not halve the bound: the bound is kept
    kept_max = float(bound[kept].max()) if len(kept) else 0.0
    cells, estimate, stderr = loose[better], estimate[better], stderr[better]
    worst = float(bound[cells].max())
    prob, bound = prob.copy(), bound.copy()
    prob[cells] = np.clip(estimate, prob[cells], prob[cells] + bound[cells])
    bound[cells] = MC_BOUND_SIGMAS * stderr
    rest = (
        f"; {counted(len(kept), 'more cell')} {_keeps(len(kept))} (up to {kept_max:.3g}), which "
        f"{MC_BOUND_SIGMAS:g} standard errors of the estimate would not halve"
        if len(kept)
        else ""
    )
    if left:
        rest += (
            f"; {counted(left, 'more cell')} {_keeps(left)} (the estimate's work budget was spent; "
            f"the map's largest bound is {float(bound.max()):.3g})"
        )
    fewer = f" of the {asked} asked, as its work budget allows" if samples < asked else ""
    warnings.warn(
        f"the correlated map's bound reaches {worst:.3g} on {counted(len(cells), 'cell')} (three or "
        "more looks of a cell in one dive that the exact integral does not take: legs that are not parallel, "
        "more than 8 looks, a random-walk or LBL error, or a coarse quadrature); those cells "
        f"are estimated by Monte Carlo ({samples} samples{fewer}), each within {MC_BOUND_SIGMAS:g} "
        f"standard errors (at most {float(bound[cells].max()):.3g}){rest}",
        AuvMissionWarning,
        stacklevel=3,
    )
    return prob, bound, len(cells)
