"""Transect spacings as subarea widths (paper section 4.2): their bounds, their projection onto
the bounds with a fixed total, and the annealing move of eqs. 9-15.

The N sweep lines split the area's cross-track extent into N + 1 subareas: the two edges and the
N - 1 spacings between lines; their widths always sum to the extent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from auvmission.config import MissionConfig
from auvmission.sensor import Lrc

__all__ = [
    "MIN_EDGE_M",
    "Bounds",
    "initial_widths",
    "mutate_widths",
    "offsets_from_widths",
    "project_widths",
    "width_bounds",
]

#: Smallest distance (m) of the first and last line from the area's extent.
MIN_EDGE_M = 0.1


@dataclass(frozen=True)
class Bounds:
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]

    def feasible(self, total: float) -> bool:
        return bool(self.lo.sum() <= total + 1e-9 <= self.hi.sum() + 2e-9)


def width_bounds(count: int, config: MissionConfig) -> Bounds:
    """Allowed width of each of the count + 1 subareas (edges first and last)."""
    lrc = Lrc.from_config(config.sensor)
    reach = lrc.reach_m(config.requirements.dmin)
    gap = config.sensor.nadir_gap_m
    swath = 2.0 * reach
    inner_lo = (1.0 - config.optimizer.max_overlap) * swath
    lo = np.full(count + 1, inner_lo)
    hi = np.full(count + 1, swath)
    if gap > 0:
        even = np.arange(count + 1) % 2 == 1  # 0-based odd = the paper's even subareas
        lo[even] = max(2.0 * gap, 0.0)
        hi[even] = reach - gap
    lo[0] = lo[-1] = MIN_EDGE_M
    hi[0] = hi[-1] = max(reach - gap, MIN_EDGE_M)
    return Bounds(lo, np.maximum(hi, lo))


def project_widths(
    widths: NDArray[np.float64], bounds: Bounds, total: float, free: NDArray[np.bool_]
) -> NDArray[np.float64] | None:
    """Widths within bounds summing to ``total``, moving only the ``free`` ones by a common shift
    (clipped); ``None`` when the free subareas cannot absorb the difference."""
    out = np.clip(widths, bounds.lo, bounds.hi)
    fixed_sum = out[~free].sum()
    target = total - fixed_sum
    lo, hi = bounds.lo[free], bounds.hi[free]
    if not lo.sum() - 1e-9 <= target <= hi.sum() + 1e-9:
        return None
    if not free.any():
        return out if abs(target) <= 1e-9 else None
    base = out[free]
    a, b = float((lo - base).min()), float((hi - base).max())
    for _ in range(100):
        mid = (a + b) / 2.0
        if np.clip(base + mid, lo, hi).sum() < target:
            a = mid
        else:
            b = mid
    out[free] = np.clip(base + (a + b) / 2.0, lo, hi)
    # absorb the last rounding in the widest free subarea with room
    residual = total - out.sum()
    room = np.flatnonzero(
        free & (out + residual >= bounds.lo - 1e-12) & (out + residual <= bounds.hi + 1e-12)
    )
    if len(room):
        out[room[np.argmax(out[room])]] += residual
    return out


def offsets_from_widths(widths: NDArray[np.float64], lo_m: float) -> NDArray[np.float64]:
    """Cross-track line positions from subarea widths (edge, spacings..., edge)."""
    return lo_m + np.cumsum(widths[:-1])


def mutate_widths(
    widths: NDArray[np.float64],
    bounds: Bounds,
    total: float,
    *,
    failing: bool,
    subarea_failing: NDArray[np.float64],
    subarea_mean: NDArray[np.float64],
    neighbourhood_m: float,
    temperature: float,
    nadir_gap: bool,
    rng: np.random.Generator,
) -> NDArray[np.float64] | None:
    """One annealing move (eqs. 9-15): the worst subarea changes by r N T, the others compensate
    (see ``optimize``'s module docstring); ``None`` when the move changes nothing."""
    k = len(widths)
    quality = subarea_failing if failing else -subarea_mean
    i = int(np.argmax(quality))
    delta = float(rng.uniform(-1.0, 1.0)) * neighbourhood_m * temperature  # eq. 10
    new_i = float(np.clip(widths[i] - delta, bounds.lo[i], bounds.hi[i]))  # eq. 9, within bounds
    delta = widths[i] - new_i
    if abs(delta) < 1e-9:
        return None
    others = np.ones(k, bool)
    others[i] = False
    if nadir_gap:
        index = np.arange(k)
        if i % 2 == 0:  # the paper's odd subareas (edges and between pairs) compensate each other
            others &= index % 2 == 0
        else:  # an even subarea (inside a pair) is compensated by its two neighbours only
            others &= np.abs(index - i) == 1
    if not others.any():
        return None
    if failing:
        weights = 1.0 / (k * subarea_failing + 1.0)  # eq. 12
    else:
        weights = np.maximum(subarea_mean, 1e-12)  # eq. 13
    weights = np.where(others, weights, 0.0)
    weights /= weights.sum()  # eq. 14
    trial = widths.copy()
    trial[i] = new_i
    trial += weights * delta  # eqs. 11 and 15: the others absorb what subarea i gave up
    return project_widths(trial, bounds, total, others)


def initial_widths(total_m: float, count: int, bounds: Bounds, edge_offset_m: float) -> NDArray[np.float64]:
    """Uniform spacing with the configured edge offsets, projected onto the bounds."""
    if count == 1:
        widths = np.array([total_m / 2.0, total_m / 2.0])
    else:
        inner = (total_m - 2.0 * edge_offset_m) / (count - 1)
        widths = np.concatenate([[edge_offset_m], np.full(count - 1, inner), [edge_offset_m]])
    projected = project_widths(widths, bounds, total_m, np.ones(count + 1, bool))
    return widths if projected is None else projected
