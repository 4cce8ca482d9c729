"""The latent-variable integral of the correlated map: three or more parallel looks of one dive.

Under the fix + velocity-bias navigation model (no random walk) each look's cross-track error is
s_k (X + tau_k B), with X ~ N(0, fix^2) and B ~ N(0, drift^2) shared by the dive, so P(every look
misses) is a one-dimensional integral: exact in one variable, Gauss-Hermite in the other.
:func:`latent_groups` applies it to the groups of :func:`auvmission.combine.correlated_groups`
that it covers and estimates its error by halving the nodes. Tests: ``tests/test_latent.py``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from auvmission.navigation import InsError, NavigationModel
from auvmission.workspace import Looks

__all__ = [
    "QUAD_MAX_LOOKS",
    "QUAD_NODES",
    "dropped_beyond",
    "full_table",
    "latent_groups",
    "latent_quadrature",
]


#: Gauss-Hermite nodes of the latent-variable integral (its error is estimated with half).
QUAD_NODES = 48
#: Most looks of one cell in one dive entering the latent-variable integral.
QUAD_MAX_LOOKS = 12
#: Groups integrated at once: the integral's arrays hold about 12 x 48 x 48 floats a group.
QUAD_CHUNK_GROUPS = 256


def full_table(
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


def dropped_beyond(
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


def latent_quadrature(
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


def latent_groups(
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
        full = full_table(idx, starts, sizes, big, QUAD_MAX_LOOKS)
        li = np.maximum(full, 0)
        dots = np.abs((looks.normal[li] * looks.normal[li[:, :1]]).sum(axis=2))
        parallel = np.all((full < 0) | (dots > 1.0 - 1e-9), axis=1)
        sel = big[parallel]
        tables = full[parallel]
        for chunk in np.array_split(np.arange(len(sel)), max(1, len(sel) // QUAD_CHUNK_GROUPS)):
            if not len(chunk):
                continue
            tab = tables[chunk]
            target = sel[chunk]
            if quad_nodes:
                group_miss[target] = latent_quadrature(looks, tab, model, intervals, quad_nodes)
                continue
            fine = latent_quadrature(looks, tab, model, intervals, QUAD_NODES)
            coarse = latent_quadrature(looks, tab, model, intervals, QUAD_NODES // 2)
            group_miss[target] = fine
            group_bound[target] = np.abs(fine - coarse) + dropped_beyond(
                p, idx, starts, sizes, target, QUAD_MAX_LOOKS
            )
        quad[sel] = True
    return quad
