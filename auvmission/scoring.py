"""Incremental scoring of candidate plans: a cell's miss probability is a product over dives.

Looks of different dives are independent (every GPS fix resets the error), so
P(every look at a cell misses) = prod over dives of P(every look of that dive misses). The
:class:`DiveScorer` keeps each dive's contribution (the cells its sonar legs can reach and their
miss probability), keyed by the dive's sonar legs and their times since the fix. A candidate
that changes only some dives (a surfacing moved along the path changes the two dives either
side of it) rescores only those dives, and only the cells their legs reach; the others are
reused. The result equals a full evaluation (:func:`auvmission.certainty.certainty_map` on the
same workspace, search radius and quadrature) up to rounding.

Bounded navigation models (LBL) correlate looks across fixes; their whole mission is one unit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from auvmission.certainty import (
    SEARCH_SIGMAS,
    correlated_groups,
    hit_probability,
    look_radius_m,
    look_sigma_m,
)
from auvmission.setting import EvaluationSetting
from auvmission.timeline import Timeline
from auvmission.timeline_queries import sonar_legs
from auvmission.workspace import Looks, Workspace, find_looks

#: Dive contributions kept before the cache is emptied.
MAX_CACHED_DIVES = 20_000


@dataclass(frozen=True, slots=True)
class DiveContribution:
    """The cells one dive's sonar legs reach and the probability that all its looks miss each."""

    cells: NDArray[np.int64]
    miss: NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ScoredMap:
    """P(Z >= D_min) per cell of the scorer's workspace and how many dives were (re)scored."""

    probability: NDArray[np.float64]
    dives: int
    rescored: int

    @property
    def mean(self) -> float:
        return float(self.probability.mean()) if len(self.probability) else 0.0


class DiveScorer:
    """Scores timelines over one workspace, reusing the contribution of unchanged dives.

    Parameters
    ----------
    workspace
        The cells (made for the area, transect heading and cell size being planned).
    setting
        The resolved evaluation setting; ``monte-carlo`` is scored with the exact correlated model.
    search_sigmas
        Looks are searched within the reach plus this many sigma (as ``certainty.prepare``).
    quad_nodes
        Gauss-Hermite nodes of the correlated integral (0: the full, error-estimated one).
    """

    def __init__(
        self,
        workspace: Workspace,
        setting: EvaluationSetting,
        *,
        search_sigmas: float = SEARCH_SIGMAS,
        quad_nodes: int = 0,
    ) -> None:
        self.workspace = workspace
        self.setting = setting
        self.search_sigmas = search_sigmas
        self.quad_nodes = quad_nodes
        self.observations = "independent" if setting.observations == "independent" else "correlated"
        self._cache: dict[bytes, DiveContribution] = {}
        self.rescored_dives = 0
        self.scored_dives = 0
        self.rescored_cells = 0

    def dive_keys(self, timeline: Timeline, sonar: NDArray[np.bool_]) -> list[tuple[int, bytes]]:
        """(dive, key) of each dive with sonar legs; equal keys mean equal contributions."""
        units = np.zeros(len(timeline.dive), np.int64) if self.setting.model.bounded else timeline.dive
        tau0 = timeline.t0_s - timeline.fix_time_s[timeline.dive]
        tau1 = timeline.t1_s - timeline.fix_time_s[timeline.dive]
        if self.setting.model.bounded:  # correlation depends on absolute times
            tau0, tau1 = timeline.t0_s, timeline.t1_s
        keys = []
        for d in np.unique(units[sonar]).tolist():
            legs = sonar & (units == d)
            rows = np.column_stack([timeline.xy0[legs], timeline.xy1[legs], tau0[legs], tau1[legs]])
            keys.append((int(d), np.round(rows, 6).tobytes()))
        return keys

    def score(self, timeline: Timeline) -> ScoredMap:
        """P(Z >= D_min) per cell of a timeline, rescoring only the dives not seen before."""
        sonar = sonar_legs(timeline, self.setting.sonar_legs, payload=self.setting.payload)
        keys = self.dive_keys(timeline, sonar)
        missing = [(d, k) for d, k in keys if k not in self._cache]
        if missing:
            if len(self._cache) + len(missing) > MAX_CACHED_DIVES:
                self._cache.clear()
            self._cache.update(self._contributions(timeline, sonar, missing))
        log_miss = np.zeros(self.workspace.cells)
        with np.errstate(divide="ignore"):
            for _, key in keys:
                part = self._cache[key]
                log_miss[part.cells] += np.log(part.miss)
        self.scored_dives += len(keys)
        self.rescored_dives += len(missing)
        return ScoredMap(-np.expm1(log_miss), len(keys), len(missing))

    def _contributions(
        self, timeline: Timeline, sonar: NDArray[np.bool_], dives: list[tuple[int, bytes]]
    ) -> dict[bytes, DiveContribution]:
        """Contributions of the given dives, computed together (looks of their legs only)."""
        setting = self.setting
        units = np.zeros(len(timeline.dive), np.int64) if setting.model.bounded else timeline.dive
        wanted = np.array([d for d, _ in dives], np.int64)
        legs = sonar & np.isin(units, wanted)
        radius = look_radius_m(timeline, setting, self.search_sigmas)
        looks = find_looks(self.workspace, timeline, legs, radius)
        self.rescored_cells += len(np.unique(looks.cell))
        sigma = look_sigma_m(looks, setting.model)
        p = hit_probability(looks, sigma, setting.intervals)
        cell, unit, miss = self._group_miss(looks, p, sigma)
        out: dict[bytes, DiveContribution] = {}
        order = np.argsort(unit, kind="stable")
        cell, unit, miss = cell[order], unit[order], miss[order]
        bounds = np.searchsorted(unit, wanted), np.searchsorted(unit, wanted, side="right")
        for (_, key), lo, hi in zip(dives, bounds[0].tolist(), bounds[1].tolist(), strict=True):
            out[key] = DiveContribution(cell[lo:hi].copy(), miss[lo:hi].copy())
        return out

    def _group_miss(
        self, looks: Looks, p: NDArray[np.float64], sigma: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
        """(cell, dive, miss) of every cell a dive's looks reach."""
        setting = self.setting
        units = np.zeros_like(looks.dive) if setting.model.bounded else looks.dive
        if not len(looks):
            return np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0)
        if self.observations == "independent":
            n_units = int(units.max()) + 1
            key = looks.cell * n_units + units
            uniq, inverse = np.unique(key, return_inverse=True)
            with np.errstate(divide="ignore"):
                log_miss = np.bincount(inverse, weights=np.log1p(-p), minlength=len(uniq))
            cell, unit = np.divmod(uniq, n_units)
            return cell.astype(np.int64), unit.astype(np.int64), np.exp(log_miss)
        group_cell, group_unit, group_miss, _ = correlated_groups(
            looks, p, sigma, setting.model, setting.intervals, quad_nodes=self.quad_nodes
        )
        with np.errstate(divide="ignore"):
            group_log = np.log(np.maximum(group_miss, 0.0))
        # cells a dive reaches with negligible looks only miss with probability 1
        n_units = int(units.max()) + 1
        reached = np.unique(looks.cell * n_units + units)
        key = np.concatenate([group_cell * n_units + group_unit, reached])
        weight = np.concatenate([group_log, np.zeros(len(reached))])
        uniq, inverse = np.unique(key, return_inverse=True)
        log_miss = np.bincount(inverse, weights=weight, minlength=len(uniq))
        cell, unit = np.divmod(uniq, n_units)
        return cell.astype(np.int64), unit.astype(np.int64), np.exp(log_miss)
