"""The sonar's lateral range curve (LRC) l(r) and the single-look detection Y = l(R)
(paper section 4.1, equations 1-5).

``r`` is the lateral (cross-track) range in metres; l is symmetric, zero beyond ``max_range_m``
and inside the nadir gap ``|r| < nadir_gap_m``. For a threshold D_min, the hit set
S = {r : l(|r|) >= D_min} is a union of intervals, returned by :meth:`Lrc.hit_intervals` as
signed ranges; a look at cross-track offset d with error e sees the cell with Y >= D_min exactly
when d - e lies in S.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import ndtr

from auvmission.config import SensorConfig
from auvmission.enums import LrcModel
from auvmission.errors import InputError

__all__ = [
    "Lrc",
    "interval_probability",
]


@dataclass(frozen=True, slots=True)
class Lrc:
    """A lateral range curve.

    ``kind`` is ``inverse-cube`` (``l(r) = 1 - exp(-c / r**2)``, eq. 3), ``definite-range``
    (1 within range, the "cookie cutter") or ``table`` (linear interpolation of field trials).
    """

    kind: str
    max_range_m: float
    nadir_gap_m: float = 0.0
    c_m2: float = 0.0
    table_range_m: tuple[float, ...] = ()
    table_probability: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        LrcModel.check("LRC", self.kind)
        if not 0 <= self.nadir_gap_m < self.max_range_m:
            raise InputError("the nadir gap must lie in [0, max_range_m)")
        if self.kind == LrcModel.INVERSE_CUBE and self.c_m2 <= 0:
            raise InputError("the inverse-cube LRC needs c > 0")

    @classmethod
    def from_config(cls, sensor: SensorConfig) -> Lrc:
        ranges = tuple(r for r, _ in sensor.table)
        probs = tuple(p for _, p in sensor.table)
        return cls(sensor.lrc, sensor.max_range_m, sensor.nadir_gap_m, sensor.c, ranges, probs)

    def __call__(self, r_m: ArrayLike) -> NDArray[np.float64]:
        """l(r) for signed or unsigned ranges."""
        r = np.abs(np.asarray(r_m, float))
        if self.kind == LrcModel.INVERSE_CUBE:
            with np.errstate(divide="ignore"):
                value = -np.expm1(-self.c_m2 / np.maximum(r, 1e-300) ** 2)
        elif self.kind == LrcModel.DEFINITE_RANGE:
            value = np.ones_like(r)
        else:
            value = np.interp(r, self.table_range_m, self.table_probability, right=0.0)
        inside = (r >= self.nadir_gap_m) & (r <= self.max_range_m)
        return np.where(inside, value, 0.0)

    def hit_intervals(self, dmin: float) -> tuple[tuple[float, float], ...]:
        """Signed intervals [lo, hi] whose union is S = {r : l(|r|) >= dmin}."""
        positive = self._positive_intervals(dmin)
        signed = [(-hi, -lo) for lo, hi in reversed(positive)] + list(positive)
        merged: list[tuple[float, float]] = []
        for lo, hi in signed:
            if merged and lo <= merged[-1][1]:
                merged[-1] = (merged[-1][0], max(hi, merged[-1][1]))
            else:
                merged.append((lo, hi))
        return tuple(merged)

    def reach_m(self, dmin: float) -> float:
        """The largest range at which l >= dmin (0 when never)."""
        positive = self._positive_intervals(dmin)
        return positive[-1][1] if positive else 0.0

    def _positive_intervals(self, dmin: float) -> list[tuple[float, float]]:
        g, rmax = self.nadir_gap_m, self.max_range_m
        if self.kind == LrcModel.INVERSE_CUBE:
            if dmin >= 1.0:
                return []
            reach = math.sqrt(-self.c_m2 / math.log1p(-dmin))
            hi = min(reach, rmax)
            return [(g, hi)] if hi > g else []
        if self.kind == LrcModel.DEFINITE_RANGE:
            return [(g, rmax)] if dmin <= 1.0 else []
        # table: piecewise linear, find where it is >= dmin, clipped to [g, rmax]
        r = np.asarray(self.table_range_m, float)
        p = np.asarray(self.table_probability, float)
        knots = np.unique(np.concatenate([r, [g, rmax]]))
        knots = knots[(knots >= g) & (knots <= rmax)]
        values = np.interp(knots, r, p, right=0.0)
        intervals: list[tuple[float, float]] = []
        start = knots[0] if values[0] >= dmin else None
        for (r0, v0), (r1, v1) in zip(
            zip(knots[:-1], values[:-1], strict=True),
            zip(knots[1:], values[1:], strict=True),
            strict=True,
        ):
            if start is None and v1 >= dmin:
                start = r0 + (dmin - v0) / (v1 - v0) * (r1 - r0) if v0 < dmin else r0
            elif start is not None and v1 < dmin:
                stop = r0 + (v0 - dmin) / (v0 - v1) * (r1 - r0)
                intervals.append((float(start), float(stop)))
                start = None
        if start is not None:
            intervals.append((float(start), float(knots[-1])))
        return [(lo, hi) for lo, hi in intervals if hi > lo]

    # --- the single-look detection Y = l(R), R ~ N(mu, sigma) (eqs. 1-5) -----------------------

    def detection_sf(self, y: float, mu_m: ArrayLike, sigma_m: ArrayLike) -> NDArray[np.float64]:
        """P(Y >= y) for R ~ N(mu, sigma): the normal mass of the hit set of threshold y."""
        return interval_probability(self.hit_intervals(y), mu_m, sigma_m)

    def detection_cdf(self, y: float, mu_m: ArrayLike, sigma_m: ArrayLike) -> NDArray[np.float64]:
        """F_Y(y) = P(Y <= y) (eq. 5 for the inverse-cube LRC; any LRC here).

        Y has an atom at 0 (beyond max range and in the nadir gap), so F_Y(0) > 0.
        """
        mu, sigma = np.asarray(mu_m, float), np.asarray(sigma_m, float)
        if y >= 1.0:
            return np.ones(np.broadcast(mu, sigma).shape)
        # P(Y <= y) = 1 - P(Y > y); with continuous l, P(Y > y) = P(Y >= y') for y' -> y+.
        return 1.0 - self.detection_sf(min(np.nextafter(y, 2.0), 1.0), mu, sigma)

    def detection_pdf(self, y: ArrayLike, mu_m: float, sigma_m: float) -> NDArray[np.float64]:
        """f_Y(y) of the continuous part of Y (eqs. 2 and 4), for 0 < y < 1.

        Closed form for the inverse-cube LRC (both preimages +-l^-1(y)); a numerical derivative
        of the CDF for a tabulated curve; zero for the definite-range curve (Y is 0 or 1).
        """
        y = np.asarray(y, float)
        if self.kind == LrcModel.DEFINITE_RANGE:
            return np.zeros_like(y)
        if self.kind == LrcModel.INVERSE_CUBE:
            with np.errstate(divide="ignore", invalid="ignore"):
                u = -np.log1p(-y)
                r = np.sqrt(self.c_m2 / u)
                drdy = np.sqrt(self.c_m2) / (2.0 * (1.0 - y) * u**1.5)
                dens = np.exp(-0.5 * ((r - mu_m) / sigma_m) ** 2) + np.exp(
                    -0.5 * ((-r - mu_m) / sigma_m) ** 2
                )
                f = drdy * dens / (math.sqrt(2.0 * math.pi) * sigma_m)
            valid = (r >= self.nadir_gap_m) & (r <= self.max_range_m) & (y > 0) & (y < 1)
            return np.where(valid, f, 0.0)
        h = 1e-6
        lo = np.clip(y - h, 0.0, 1.0)
        hi = np.clip(y + h, 0.0, 1.0)
        cdf = np.vectorize(lambda v: float(self.detection_cdf(v, mu_m, sigma_m)))
        return (cdf(hi) - cdf(lo)) / (hi - lo)

    def detection_atom_zero(self, mu_m: float, sigma_m: float) -> float:
        """P(Y = 0): the normal mass outside [-max_range, max_range] and inside the nadir gap."""
        outside = 1.0 - interval_probability(((-self.max_range_m, self.max_range_m),), mu_m, sigma_m)
        gap = interval_probability(((-self.nadir_gap_m, self.nadir_gap_m),), mu_m, sigma_m)
        return float(outside + gap)


def interval_probability(
    intervals: tuple[tuple[float, float], ...], mu_m: ArrayLike, sigma_m: ArrayLike
) -> NDArray[np.float64]:
    """P(R in union of disjoint intervals) for R ~ N(mu, sigma); sigma 0 gives the indicator."""
    mu = np.asarray(mu_m, float)
    sigma = np.maximum(np.asarray(sigma_m, float), 1e-12)
    total = np.zeros(np.broadcast(mu, sigma).shape)
    for lo, hi in intervals:
        total = total + (ndtr((hi - mu) / sigma) - ndtr((lo - mu) / sigma))
    return np.clip(total, 0.0, 1.0)
