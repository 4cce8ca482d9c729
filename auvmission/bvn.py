"""Vectorised bivariate normal probabilities.

The CDF uses Owen's T function (Owen 1956), which scipy evaluates with the Patefield-Tandy
algorithm to near double precision::

    Phi2(h, k; rho) = (Phi(h) + Phi(k)) / 2 - T(h, a_h) - T(k, a_k) - beta
    a_h = (k - rho h) / (h sqrt(1 - rho^2)),  a_k = (h - rho k) / (k sqrt(1 - rho^2))
    beta = 0 if h k > 0 or (h k = 0 and h + k >= 0), else 1/2

with the degenerate correlations rho = +-1 handled exactly. A limit beyond ``FAR`` standard
deviations, where Phi is 0 or 1 to double precision, makes the CDF the other margin's Phi (or
0) to within Phi(-FAR) < 1e-16, as close as the formula's own rounding; such limits (most of a
certainty map's: the hit intervals of a look far from a cell) skip Owen's T.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import ndtr, owens_t

__all__ = [
    "FAR",
    "RHO_ONE",
    "bvn_cdf",
    "bvn_rectangle",
]

#: Correlations closer than this to +-1 are treated as exactly +-1.
RHO_ONE = 1e-13
#: A limit this many standard deviations out: Phi(FAR) is 1.0 in double precision, and the CDF
#: is the other margin's Phi (h >= FAR), or 0 (h <= -FAR), to within Phi(-FAR) = 5e-17.
FAR = 8.3
_TINY = 1e-300


def bvn_cdf(h: ArrayLike, k: ArrayLike, rho: ArrayLike) -> NDArray[np.float64]:
    """P(X <= h, Y <= k) for standard normals X, Y with correlation rho (broadcast).

    >>> round(float(bvn_cdf(0.0, 0.0, 0.5)), 12)
    0.333333333333
    """
    h, k, rho = np.broadcast_arrays(np.asarray(h, float), np.asarray(k, float), np.asarray(rho, float))
    rho = np.clip(rho, -1.0, 1.0)
    one_minus = 1.0 - np.abs(rho)
    general = one_minus > RHO_ONE
    phi_h, phi_k = ndtr(h), ndtr(k)
    far = (np.abs(h) >= FAR) | (np.abs(k) >= FAR)
    value = np.where(h >= FAR, phi_k, np.where(k >= FAR, phi_h, 0.0))
    near = ~far
    if near.any():
        hn, kn = h[near], k[near]
        hh = np.where(hn == 0.0, _TINY, hn)
        kk = np.where(kn == 0.0, _TINY, kn)
        r = np.where(general[near], rho[near], 0.0)
        s = np.sqrt((1.0 - r) * (1.0 + r))
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            a_h = (kk - r * hh) / (hh * s)
            a_k = (hh - r * kk) / (kk * s)
            beta = np.where((hh * kk > 0) | ((hh * kk == 0) & (hh + kk >= 0)), 0.0, 0.5)
            value[near] = 0.5 * (phi_h[near] + phi_k[near]) - owens_t(hh, a_h) - owens_t(kk, a_k) - beta
    if not (np.isfinite(h).all() and np.isfinite(k).all()):  # infinite limits
        value = np.where(np.isposinf(h), phi_k, value)
        value = np.where(np.isposinf(k), phi_h, value)
        value = np.where(np.isneginf(h) | np.isneginf(k), 0.0, value)
    if not general.all():  # exact degenerate cases
        plus = ndtr(np.minimum(h, k))
        minus = np.maximum(0.0, phi_h - ndtr(-k))
        value = np.where(general, value, np.where(np.asarray(rho) > 0, plus, minus))
    return np.clip(value, 0.0, 1.0)


def bvn_rectangle(
    lo1: ArrayLike, hi1: ArrayLike, lo2: ArrayLike, hi2: ArrayLike, rho: ArrayLike
) -> NDArray[np.float64]:
    """P(lo1 < X <= hi1, lo2 < Y <= hi2) for standard normals with correlation rho.

    The four corners are one :func:`bvn_cdf` call (element by element the same arithmetic as
    four calls, with a quarter of the array operations).
    """
    lo1, hi1, lo2, hi2, rho = np.broadcast_arrays(*(np.asarray(v, float) for v in (lo1, hi1, lo2, hi2, rho)))
    corner = bvn_cdf(
        np.stack([hi1, lo1, hi1, lo1]), np.stack([hi2, hi2, lo2, lo2]), np.stack([rho, rho, rho, rho])
    )
    value = corner[0] - corner[1] - corner[2] + corner[3]
    return np.clip(value, 0.0, 1.0)
