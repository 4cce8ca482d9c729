"""How the looks at a cell combine into P(Z >= D_min) (paper section 4.1; eqs. 6-8).

Each look k at a cell has cross-track error e_k ~ N(0, s_k^2) and sees the cell with
Y_k >= D_min exactly when ``offset_k - e_k`` lies in the hit set S of the LRC, so its hit
probability p_k is a sum of normal-CDF differences. Z = max_k Y_k (eq. 6) and
P(Z >= D_min) = 1 - P(every look misses). Three ways to combine looks:

``independent`` (:func:`independent_certainty`)
    eqs. 7-8: P(miss) = prod_k (1 - p_k).
``correlated`` (:func:`correlated_certainty`)
    exact for the Gaussian error model: looks of different dives are independent (product over
    dives); within a dive the errors are jointly normal with the dive covariance times the dot
    product of the legs' normals. Two looks: 1 - p_1 - p_2 + P(H_1 and H_2), the last a sum of
    bivariate-normal rectangles (exact to about 1e-15). Three or more looks in one dive (the
    fallback): the pair with the largest union gives a lower bound on P(Z >= D_min) (reported:
    the map never overstates certainty) and each further look k can add at most
    min(P(H_k, not H_a), P(H_k, not H_b), P(miss of the pair)); the sum is the cell's error bound.
    Where that bound passes ``BOUND_TOLERANCE`` (1 %; large random-walk or LBL errors, sigma in the
    kilometres, make it tens of percent) the cell is estimated by Monte Carlo instead
    (:func:`tighten_by_monte_carlo`), within the interval the bound allows, and its error bound
    becomes ``MC_BOUND_SIGMAS`` standard errors (a warning says how many cells).
``monte-carlo`` (:func:`monte_carlo_certainty`)
    sampled error paths of the navigation model, the reference for the other two.

The map itself (cells, looks, the statistics of the paper's tables) is :mod:`auvmission.certainty`.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from auvmission.bvn import bvn_rectangle
from auvmission.errors import AuvMissionWarning
from auvmission.navigation import InsError, NavigationModel
from auvmission.workspace import Looks

__all__ = [
    "BOUND_TOLERANCE",
    "MAX_GROUP",
    "MC_BOUND_SIGMAS",
    "MC_FALLBACK_LOOK_SAMPLES",
    "MIN_FALLBACK_SAMPLES",
    "NEGLIGIBLE",
    "QUAD_MAX_LOOKS",
    "QUAD_NODES",
    "Progress",
    "correlated_certainty",
    "correlated_groups",
    "hit_probability",
    "independent_certainty",
    "look_sigma_m",
    "monte_carlo_certainty",
    "tighten_by_monte_carlo",
    "zero_error_covered",
]

Progress = Callable[[int, int], None]


#: Looks with a hit probability below this are dropped (their effect is below it too).
NEGLIGIBLE = 1e-15
#: Most looks of one cell in one dive that enter the pairwise computation.
MAX_GROUP = 8


def look_sigma_m(looks: Looks, model: NavigationModel) -> NDArray[np.float64]:
    """Cross-track 1-sigma of each look (the per-axis sigma: the error is isotropic)."""
    return np.maximum(model.sigma(looks.tau_s), 1e-9)


def hit_probability(
    looks: Looks, sigma_m: NDArray[np.float64], intervals: tuple[tuple[float, float], ...]
) -> NDArray[np.float64]:
    """p_k = P(offset_k - e_k in S) with e_k ~ N(0, sigma_k): P(R in -S) for R ~ N(-offset_k,
    sigma_k), :func:`auvmission.sensor.interval_probability` over the mirrored intervals.

    The mirrored interval of [lo, hi] is [-hi, -lo], taken in the same order, so the terms are
    the normal-CDF differences Phi((offset - lo) / sigma) - Phi((offset - hi) / sigma) bit for bit.
    """
    from auvmission.sensor import interval_probability  # scipy: loaded when first needed

    mirrored = tuple((-hi, -lo) for lo, hi in intervals)
    return interval_probability(mirrored, -looks.offset_m, sigma_m)


def zero_error_covered(
    looks: Looks, cells: int, intervals: tuple[tuple[float, float], ...]
) -> NDArray[np.bool_]:
    """Cells some look sees with Y >= D_min when the navigation error is zero."""
    hit = np.zeros(len(looks), bool)
    for lo, hi in intervals:
        hit |= (looks.offset_m >= lo) & (looks.offset_m <= hi)
    covered = np.zeros(cells, bool)
    covered[looks.cell[hit]] = True
    return covered


def independent_certainty(looks: Looks, p: NDArray[np.float64], cells: int) -> NDArray[np.float64]:
    """P(Z >= D_min) a cell when its looks are independent (eqs. 7-8): 1 - prod_k (1 - p_k).

    >>> from types import SimpleNamespace
    >>> looks = SimpleNamespace(cell=np.array([0, 0, 1]))
    >>> (independent_certainty(looks, np.array([0.5, 0.5, 0.9]), 3) + 0.0).round(6).tolist()
    [0.75, 0.9, 0.0]
    """
    with np.errstate(divide="ignore"):
        log_miss = np.bincount(looks.cell, weights=np.log1p(-p), minlength=cells)
    return -np.expm1(log_miss)


def _pair_intersection(
    off_a: NDArray[np.float64],
    s_a: NDArray[np.float64],
    off_b: NDArray[np.float64],
    s_b: NDArray[np.float64],
    rho: NDArray[np.float64],
    intervals: tuple[tuple[float, float], ...],
) -> NDArray[np.float64]:
    """P(H_a and H_b): the error of look k hits when e_k in [off_k - hi, off_k - lo]."""
    total = np.zeros(len(off_a))
    for lo1, hi1 in intervals:
        for lo2, hi2 in intervals:
            total += bvn_rectangle(
                (off_a - hi1) / s_a,
                (off_a - lo1) / s_a,
                (off_b - hi2) / s_b,
                (off_b - lo2) / s_b,
                rho,
            )
    return total


def correlated_certainty(
    looks: Looks,
    p: NDArray[np.float64],
    sigma: NDArray[np.float64],
    cells: int,
    model: NavigationModel,
    intervals: tuple[tuple[float, float], ...],
    *,
    quad_nodes: int = 0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact within-dive combination (see the module docstring); returns P and error bound.

    ``quad_nodes`` > 0 integrates with that many nodes and skips the error estimate (the
    optimizer's fast scoring); 0 uses ``QUAD_NODES`` and estimates the error with half."""
    group_cell, _, group_miss, group_bound = correlated_groups(
        looks, p, sigma, model, intervals, quad_nodes=quad_nodes
    )
    with np.errstate(divide="ignore"):
        log_miss = np.bincount(group_cell, weights=np.log(np.maximum(group_miss, 0.0)), minlength=cells)
    miss = np.exp(log_miss)
    bound = np.bincount(group_cell, weights=group_bound, minlength=cells).astype(np.float64)
    return 1.0 - miss, np.minimum(bound, miss)


def correlated_groups(
    looks: Looks,
    p: NDArray[np.float64],
    sigma: NDArray[np.float64],
    model: NavigationModel,
    intervals: tuple[tuple[float, float], ...],
    *,
    quad_nodes: int = 0,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """P(every look misses) per group of looks, a group being the looks of one cell in one dive
    (one cell for bounded models): returns the cell, dive, miss probability and error bound of
    each group. Groups are independent, so a cell's miss probability is their product."""
    empty_i, empty_f = np.empty(0, np.int64), np.empty(0)
    if len(looks) == 0:
        return empty_i, empty_i, empty_f, empty_f
    # groups: one per (cell, dive); bounded models form one group per cell
    dive = np.zeros_like(looks.dive) if model.bounded else looks.dive
    n_dives = int(dive.max()) + 1
    all_keys = looks.cell * n_dives + dive
    certain = p >= 1.0 - NEGLIGIBLE
    certain_keys = np.unique(all_keys[certain])
    keep = (p > NEGLIGIBLE) & ~certain & ~np.isin(all_keys, certain_keys)
    idx = np.flatnonzero(keep)
    sure_cell, sure_dive = np.divmod(certain_keys, n_dives)
    sure = (sure_cell.astype(np.int64), sure_dive.astype(np.int64), np.zeros(len(certain_keys)))
    if not len(idx):
        return sure[0], sure[1], sure[2], np.zeros(len(certain_keys))
    group_key = all_keys[idx]
    order = np.lexsort((-p[idx], group_key))
    idx = idx[order]
    key = group_key[order]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    sizes = np.diff(np.r_[starts, len(idx)])
    rank = np.arange(len(idx)) - np.repeat(starts, sizes)
    group_cell = looks.cell[idx[starts]]
    n_groups = len(starts)
    # padded (group, rank) table of look indices, at most MAX_GROUP per group
    width = int(min(MAX_GROUP, sizes.max()))
    table = np.full((n_groups, width), -1, np.int64)
    in_table = rank < width
    group_of = np.repeat(np.arange(n_groups), sizes)
    table[group_of[in_table], rank[in_table]] = idx[in_table]
    dropped = np.bincount(group_of[~in_table], weights=p[idx[~in_table]], minlength=n_groups).astype(float)

    group_miss = 1.0 - p[table[:, 0]]
    group_bound = dropped.copy()
    # Groups of three or more parallel looks under the fix + velocity-bias model: the
    # latent-variable integral, its quadrature error estimated by halving the nodes.
    quad = _latent_groups(
        looks, p, model, intervals, idx, starts, sizes, group_miss, group_bound, quad_nodes=quad_nodes
    )
    # Pairs exactly (bivariate normal); larger groups that the integral does not cover
    # (random walk, bounded model, non-parallel legs) get the bounded pairwise fallback.
    multi = np.flatnonzero((sizes >= 2) & ~quad)
    if len(multi):
        group_miss[multi], extra_bound = _pairwise_groups(looks, p, sigma, model, intervals, table[multi])
        group_bound[multi] += extra_bound
    group_dive = dive[idx[starts]]
    return (
        np.concatenate([group_cell, sure[0]]),
        np.concatenate([group_dive, sure[1]]),
        np.concatenate([group_miss, sure[2]]),
        np.concatenate([group_bound, np.zeros(len(certain_keys))]),
    )


def _latent_groups(
    looks: Looks,
    p: NDArray[np.float64],
    model: NavigationModel,
    intervals: tuple[tuple[float, float], ...],
    idx: NDArray[np.int64],
    starts: NDArray[np.int64],
    sizes: NDArray[np.int64],
    group_miss: NDArray[np.float64],
    group_bound: NDArray[np.float64],
    *,
    quad_nodes: int,
) -> NDArray[np.bool_]:
    """Groups of three or more parallel looks under the fix + velocity-bias model: their miss
    probability by the latent-variable integral (in ``group_miss``), its quadrature error
    estimated by halving the nodes (in ``group_bound``); the groups it covered."""
    quad = np.zeros(len(starts), bool)
    big = np.flatnonzero(sizes >= 3)
    if len(big) and isinstance(model, InsError) and model.random_walk_m2ps == 0.0:
        full = _full_table(idx, starts, sizes, big, QUAD_MAX_LOOKS)
        li = np.maximum(full, 0)
        dots = np.abs((looks.normal[li] * looks.normal[li[:, :1]]).sum(axis=2))
        parallel = np.all((full < 0) | (dots > 1.0 - 1e-9), axis=1)
        sel = big[parallel]
        tables = full[parallel]
        for chunk in np.array_split(np.arange(len(sel)), max(1, len(sel) // 1024)):
            if not len(chunk):
                continue
            tab = tables[chunk]
            target = sel[chunk]
            if quad_nodes:
                group_miss[target] = _latent_quadrature(looks, tab, model, intervals, quad_nodes)
                continue
            fine = _latent_quadrature(looks, tab, model, intervals, QUAD_NODES)
            coarse = _latent_quadrature(looks, tab, model, intervals, QUAD_NODES // 2)
            group_miss[target] = fine
            group_bound[target] = np.abs(fine - coarse) + _dropped_beyond(
                p, idx, starts, sizes, target, QUAD_MAX_LOOKS
            )
        quad[sel] = True
    return quad


def _pairwise_groups(
    looks: Looks,
    p: NDArray[np.float64],
    sigma: NDArray[np.float64],
    model: NavigationModel,
    intervals: tuple[tuple[float, float], ...],
    sub: NDArray[np.int64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Groups of two or more looks (rows of look indices, -1 padded): the miss probability of
    the pair with the largest union (exact, bivariate normal) and the most the other looks can
    add to the hit probability (the group's error bound)."""
    width = sub.shape[1]
    pairs = [(a, b) for a in range(width) for b in range(a + 1, width)]
    inter = np.zeros((len(sub), width, width))
    valid_pair = np.zeros((len(sub), width, width), bool)
    for a, b in pairs:
        ok = np.flatnonzero((sub[:, a] >= 0) & (sub[:, b] >= 0))
        if not len(ok):
            continue
        la, lb = sub[ok, a], sub[ok, b]
        cov = model.covariance(
            looks.t_s[la],
            looks.tau_s[la],
            looks.t_s[lb],
            looks.tau_s[lb],
            looks.dive[la] == looks.dive[lb],
        )
        dot = (looks.normal[la] * looks.normal[lb]).sum(axis=1)
        rho = np.clip(dot * cov / (sigma[la] * sigma[lb]), -1.0, 1.0)
        value = _pair_intersection(
            looks.offset_m[la], sigma[la], looks.offset_m[lb], sigma[lb], rho, intervals
        )
        value = np.minimum(value, np.minimum(p[la], p[lb]))
        inter[ok, a, b] = inter[ok, b, a] = value
        valid_pair[ok, a, b] = valid_pair[ok, b, a] = True
    pk = np.where(sub >= 0, p[np.maximum(sub, 0)], 0.0)
    union = pk[:, :, None] + pk[:, None, :] - inter
    union = np.where(valid_pair, union, -1.0)
    flat = union.reshape(len(sub), -1).argmax(axis=1)
    a_best, b_best = np.divmod(flat, width)
    rows = np.arange(len(sub))
    best_union = np.clip(union[rows, a_best, b_best], 0.0, 1.0)
    pair_miss = 1.0 - best_union
    # further looks: each adds at most min(P(H_k, not H_a), P(H_k, not H_b), pair miss)
    extra_a = pk - inter[rows, a_best, :]
    extra_b = pk - inter[rows, b_best, :]
    extra = np.minimum(np.minimum(extra_a, extra_b), pair_miss[:, None])
    others = sub >= 0
    others[rows, a_best] = False
    others[rows, b_best] = False
    return pair_miss, np.where(others, np.maximum(extra, 0.0), 0.0).sum(axis=1)


#: Gauss-Hermite nodes of the latent-variable integral (its error is estimated with half).
QUAD_NODES = 48
#: Most looks of one cell in one dive entering the latent-variable integral.
QUAD_MAX_LOOKS = 12


def _full_table(
    idx: NDArray[np.int64],
    starts: NDArray[np.int64],
    sizes: NDArray[np.int64],
    groups: NDArray[np.int64],
    width: int,
) -> NDArray[np.int64]:
    """Look indices of the given groups, padded with -1 to ``width`` (strongest looks first)."""
    width = int(min(width, sizes[groups].max()))
    table = np.full((len(groups), width), -1, np.int64)
    for r in range(width):
        ok = sizes[groups] > r
        table[ok, r] = idx[starts[groups[ok]] + r]
    return table


def _dropped_beyond(
    p: NDArray[np.float64],
    idx: NDArray[np.int64],
    starts: NDArray[np.int64],
    sizes: NDArray[np.int64],
    groups: NDArray[np.int64],
    width: int,
) -> NDArray[np.float64]:
    """Sum of the hit probabilities of the looks left out of a group beyond ``width``."""
    out = np.zeros(len(groups))
    extra = np.maximum(sizes[groups] - width, 0)
    for r in range(int(extra.max()) if len(extra) else 0):
        ok = extra > r
        out[ok] += p[idx[starts[groups[ok]] + width + r]]
    return out


def _latent_quadrature(
    looks: Looks,
    table: NDArray[np.int64],
    model: InsError,
    intervals: tuple[tuple[float, float], ...],
    nodes: int,
) -> NDArray[np.float64]:
    """P(every look of a group misses) for groups of parallel looks under the fix + velocity-bias
    model, where each look's cross-track error is s_k (X + tau_k B) with X ~ N(0, fix^2) and
    B ~ N(0, drift^2) shared by the dive. Conditional on one of X, B the hit set of the other
    is a union of intervals, whose normal mass is exact; the remaining variable is integrated
    with ``nodes`` Gauss-Hermite nodes (the smoother of the two, chosen per group)."""
    g_count, _width = table.shape
    valid = table >= 0
    li = np.maximum(table, 0)
    ref = looks.normal[li[:, 0]]
    sign = np.sign((looks.normal[li] * ref[:, None, :]).sum(axis=2))
    tau = looks.tau_s[li]
    offset = looks.offset_m[li]
    f, drift = model.fix_sigma_m, model.drift_sigma_mps
    tau_min = np.where(valid, tau, np.inf).min(axis=1)
    over_x = f < drift * tau_min  # integrate over X (nodes), exact in B
    x_nodes, w = np.polynomial.hermite_e.hermegauss(nodes)
    w = w / np.sqrt(2.0 * np.pi)
    # J_k: the hit set of e_k / s_k, per interval of S
    lo = np.stack([np.where(sign > 0, offset - hi, -(offset - lo_)) for lo_, hi in intervals], -1)
    hi = np.stack([np.where(sign > 0, offset - lo_, -(offset - hi_)) for lo_, hi_ in intervals], -1)
    # exact variable u with coefficient c_k, quadrature variable v with coefficient c'_k:
    # c_k u + c'_k v in J_k  ->  u in (J_k - c'_k v) / c_k  (u, v standard normal)
    c_exact = np.where(over_x[:, None], drift * tau, f)[..., None]  # (G, K, 1)
    c_quad = np.where(over_x[:, None], f, drift * tau)[..., None]
    c_exact = np.maximum(c_exact, 1e-300)
    miss = np.zeros(g_count)
    v = x_nodes[None, :, None, None]  # (1, Q, 1, 1)
    lo_u = (lo[:, None] - c_quad[:, None] * v) / c_exact[:, None]  # (G, Q, K, I)
    hi_u = (hi[:, None] - c_quad[:, None] * v) / c_exact[:, None]
    pad = ~valid[:, None, :, None]
    lo_u = np.where(pad, np.inf, lo_u).reshape(g_count, nodes, -1)
    hi_u = np.where(pad, np.inf, hi_u).reshape(g_count, nodes, -1)
    order = np.argsort(lo_u, axis=2)
    lo_s = np.take_along_axis(lo_u, order, 2)
    hi_s = np.take_along_axis(hi_u, order, 2)
    reach = np.maximum.accumulate(hi_s, axis=2)
    prev = np.concatenate([np.full((*reach.shape[:2], 1), -np.inf), reach[..., :-1]], axis=2)
    start = np.maximum(lo_s, prev)
    from scipy.special import ndtr

    with np.errstate(invalid="ignore"):
        piece = np.where(hi_s > start, ndtr(hi_s) - ndtr(start), 0.0)
    piece = np.nan_to_num(piece, nan=0.0)
    union = np.clip(piece.sum(axis=2), 0.0, 1.0)  # (G, Q)
    miss = 1.0 - union @ w
    return np.clip(miss, 0.0, 1.0)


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
    cells, estimate, stderr = loose[better], estimate[better], stderr[better]
    worst = float(bound[cells].max())
    prob, bound = prob.copy(), bound.copy()
    prob[cells] = np.clip(estimate, prob[cells], prob[cells] + bound[cells])
    bound[cells] = MC_BOUND_SIGMAS * stderr
    rest = (
        f"; {left} more cells keep their bound (up to {float(bound.max()):.3g}: the estimate's work "
        "budget was spent)"
        if left
        else ""
    )
    warnings.warn(
        f"the correlated map's bound reaches {worst:.3g} on {len(cells)} cells (three or more looks "
        "in one dive under random walk, LBL, non-parallel legs or a coarse quadrature); those cells "
        f"are estimated by Monte Carlo ({samples} samples), each within {MC_BOUND_SIGMAS:g} standard "
        f"errors (at most {float(bound[cells].max()):.3g}){rest}",
        AuvMissionWarning,
        stacklevel=3,
    )
    return prob, bound, len(cells)
