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

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from auvmission.certainty import (
    SEARCH_SIGMAS,
    correlated_groups,
    hit_probability,
    look_radius_m,
    look_sigma_m,
)
from auvmission.combine import unique_keys
from auvmission.pattern import to_track_frame
from auvmission.setting import EvaluationSetting
from auvmission.timeline import Timeline
from auvmission.timeline_queries import sonar_legs
from auvmission.workspace import Looks, Workspace, find_looks

__all__ = [
    "DiveContribution",
    "DiveScorer",
    "ScoredMap",
    "SearchMap",
    "SearchScorer",
    "along_track_edge_cells",
    "cells_probability",
    "line_gap_cells",
    "unit_miss",
]

#: Dive contributions kept before the cache is emptied.
MAX_CACHED_DIVES = 20_000
#: ... and bytes they may hold, per scorer (a dive's cells grow with the area: the plan of the
#: 0.5 km2 samples/punta-del-este.csv peaked at 1.48 GB with 512 MB, 1.10 GB with this, the same
#: plan with 0.1 % more dives rescored; the reference's search holds at most 227 MB).
MAX_CACHED_BYTES = 256_000_000


@dataclass(frozen=True, slots=True)
class DiveContribution:
    """The cells one dive's sonar legs reach and the log of the probability that all its looks
    miss each (kept as the log: a candidate adds the logs of all its dives)."""

    cells: NDArray[np.int64]
    log_miss: NDArray[np.float64]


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
        self._cached_bytes = 0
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

    def score(self, timeline: Timeline, *, sonar: NDArray[np.bool_] | None = None) -> ScoredMap:
        """P(Z >= D_min) per cell of a timeline, rescoring only the dives not seen before
        (``sonar``: the timeline's sonar legs, when the caller has them)."""
        if sonar is None:
            sonar = sonar_legs(timeline, self.setting.sonar_legs, payload=self.setting.payload)
        keys = self.dive_keys(timeline, sonar)
        missing = [(d, k) for d, k in keys if k not in self._cache]
        if missing:
            if len(self._cache) + len(missing) > MAX_CACHED_DIVES or self._cached_bytes > MAX_CACHED_BYTES:
                # emptied: this timeline's other dives are gone too, so they are scored again
                self._cache.clear()
                self._cached_bytes = 0
                missing = keys
            made = self._contributions(timeline, sonar, missing)
            self._cache.update(made)
            self._cached_bytes += sum(p.cells.nbytes + p.log_miss.nbytes for p in made.values())
        log_miss = np.zeros(self.workspace.cells)
        for _, key in keys:
            part = self._cache[key]
            log_miss[part.cells] += part.log_miss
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
        self.rescored_cells += int(np.count_nonzero(np.diff(looks.cell))) + int(len(looks) > 0)  # sorted
        sigma = look_sigma_m(looks, setting.model)
        p = hit_probability(looks, sigma, setting.intervals)
        cell, unit, miss = self._group_miss(looks, p, sigma)
        out: dict[bytes, DiveContribution] = {}
        order = np.argsort(unit, kind="stable")
        cell, unit = cell[order], unit[order]
        with np.errstate(divide="ignore"):
            log_miss = np.log(miss[order])
        bounds = np.searchsorted(unit, wanted), np.searchsorted(unit, wanted, side="right")
        for (_, key), lo, hi in zip(dives, bounds[0].tolist(), bounds[1].tolist(), strict=True):
            out[key] = DiveContribution(cell[lo:hi].copy(), log_miss[lo:hi].copy())
        return out

    def _group_miss(
        self, looks: Looks, p: NDArray[np.float64], sigma: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
        """(cell, dive, miss) of every cell a dive's looks reach."""
        return unit_miss(looks, p, sigma, self.setting, self.observations, quad_nodes=self.quad_nodes)


def unit_miss(
    looks: Looks,
    p: NDArray[np.float64],
    sigma: NDArray[np.float64],
    setting: EvaluationSetting,
    observations: str,
    *,
    quad_nodes: int = 0,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """(cell, unit, miss) of every cell a unit's looks reach: the probability that every look of
    one dive (the whole mission under a bounded model) at the cell misses.

    ``observations`` is ``"independent"`` or ``"correlated"`` (the exact correlated model, with
    ``quad_nodes`` Gauss-Hermite nodes; 0: the full, error-estimated integral).
    """
    units = np.zeros_like(looks.dive) if setting.model.bounded else looks.dive
    if not len(looks):
        return np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0)
    if observations == "independent":
        n_units = int(units.max()) + 1
        key = looks.cell * n_units + units
        uniq = unique_keys(key)
        inverse = np.searchsorted(uniq, key)
        with np.errstate(divide="ignore"):
            log_miss = np.bincount(inverse, weights=np.log1p(-p), minlength=len(uniq))
        cell, unit = np.divmod(uniq, n_units)
        return cell.astype(np.int64), unit.astype(np.int64), np.exp(log_miss)
    group_cell, group_unit, group_miss, _ = correlated_groups(
        looks, p, sigma, setting.model, setting.intervals, quad_nodes=quad_nodes
    )
    with np.errstate(divide="ignore"):
        group_log = np.log(np.maximum(group_miss, 0.0))
    # cells a dive reaches with negligible looks only miss with probability 1
    n_units = int(units.max()) + 1
    reached = unique_keys(looks.cell * n_units + units)  # every group is one of them
    inverse = np.searchsorted(reached, group_cell * n_units + group_unit)
    log_miss = np.bincount(inverse, weights=group_log, minlength=len(reached))
    cell, unit = np.divmod(reached, n_units)
    return cell.astype(np.int64), unit.astype(np.int64), np.exp(log_miss)


def line_gap_cells(
    workspace: Workspace,
    timeline: Timeline,
    sonar: NDArray[np.bool_],
    radius_m: NDArray[np.float64],
    *,
    beyond_m: float,
) -> NDArray[np.int64]:
    """Cells no sonar leg of the line beside them looks at although the line passes them.

    The sonar legs parallel to the workspace's heading are grouped into lines (cross-track
    positions within 0.5 m, as :func:`auvmission.certainty.transect_lines_v`); along each line,
    a cell within the look radius of its legs whose centre lies between two of its legs (a
    surfacing splits a line: the vehicle reaches the split point within its acceptance radius,
    ascends, then descends and goes on, so a strip of the line is seen by no leg of it), or up to
    ``beyond_m`` past its first or last leg, is a gap cell: only other lines see it. Such a strip
    is often narrower than one search cell, so a coarse grid misses it.
    """
    legs = np.flatnonzero(sonar)
    if not len(legs):
        return np.empty(0, np.int64)
    a = to_track_frame(timeline.xy0[legs], workspace.angle_deg)
    b = to_track_frame(timeline.xy1[legs], workspace.angle_deg)
    du = np.abs(b[:, 0] - a[:, 0])
    parallel = (du > 0) & (np.abs(b[:, 1] - a[:, 1]) <= 1e-6 * du + 1e-9)
    if not parallel.any():
        return np.empty(0, np.int64)
    lo = np.minimum(a[:, 0], b[:, 0])[parallel]
    hi = np.maximum(a[:, 0], b[:, 0])[parallel]
    v = ((a[:, 1] + b[:, 1]) / 2.0)[parallel]
    reach = radius_m[legs][parallel]
    order = np.argsort(v, kind="stable")
    lo, hi, v, reach = lo[order], hi[order], v[order], reach[order]
    groups = np.split(np.arange(len(v)), np.flatnonzero(np.diff(v) > 0.5) + 1)
    nu, nv = workspace.grid.shape
    (u0, v0), (cu, cv) = workspace.origin_uv, workspace.cell_m
    rows_u = u0 + (np.arange(nu) + 0.5) * cu
    found: list[NDArray[np.int64]] = []
    for group in groups:
        spans = sorted(zip(lo[group].tolist(), hi[group].tolist(), strict=True))
        gaps = [(spans[0][0] - beyond_m, spans[0][0])]
        end = spans[0][1]
        for s0, s1 in spans[1:]:
            if s0 > end:
                gaps.append((end, s0))
            end = max(end, s1)
        gaps.append((end, end + beyond_m))
        line_v, r = float(v[group].mean()), float(reach[group].max())
        j0 = max(0, math.ceil((line_v - r - v0) / cv - 0.5))
        j1 = min(nv, math.floor((line_v + r - v0) / cv - 0.5) + 1)
        if j0 >= j1:
            continue
        for g0, g1 in gaps:
            i0 = int(np.searchsorted(rows_u, g0, side="right"))
            i1 = int(np.searchsorted(rows_u, g1, side="left"))
            if i0 < i1:
                block = workspace.grid[i0:i1, j0:j1].ravel()
                found.append(block[block >= 0])
    if not found:
        return np.empty(0, np.int64)
    return np.unique(np.concatenate(found))


def cells_probability(
    workspace: Workspace,
    cells: NDArray[np.int64],
    timeline: Timeline,
    sonar: NDArray[np.bool_],
    radius_m: NDArray[np.float64],
    setting: EvaluationSetting,
    *,
    quad_nodes: int = 0,
    ij: tuple[NDArray[np.int64], NDArray[np.int64]] | None = None,
) -> NDArray[np.float64]:
    """P(Z >= D_min) of some cells of a workspace (in the order given), from every sonar leg.

    The same value as a whole-workspace map of the same search radius and quadrature has at
    these cells; only their looks are found. ``ij``: the workspace's ``ij``, when at hand.
    """
    if not len(cells):
        return np.empty(0)
    i, j = workspace.ij if ij is None else ij
    grid = np.full_like(workspace.grid, -1)
    grid[i[cells], j[cells]] = cells
    looks = find_looks(replace(workspace, grid=grid), timeline, sonar, radius_m)
    observations = "independent" if setting.observations == "independent" else "correlated"
    sigma = look_sigma_m(looks, setting.model)
    p = hit_probability(looks, sigma, setting.intervals)
    cell, _, miss = unit_miss(looks, p, sigma, setting, observations, quad_nodes=quad_nodes)
    with np.errstate(divide="ignore"):
        log_miss = np.bincount(cell, weights=np.log(miss), minlength=workspace.cells)
    return -np.expm1(log_miss[cells])


def along_track_edge_cells(workspace: Workspace, within_m: float) -> NDArray[np.int64]:
    """Cells within ``within_m`` (along-track, centre to the far side of the cell) of where their
    column of cells leaves the area: the ends of the lines, where a line's looks and the next
    line's, joined by a turn, are close in time, so P changes faster than a coarse cell."""
    grid = workspace.grid
    nu = grid.shape[0]
    rows = np.arange(nu)[:, None]
    outside = grid < 0
    before = np.maximum.accumulate(np.where(outside, rows, -1), axis=0)
    after = np.minimum.accumulate(np.where(outside, rows, nu)[::-1], axis=0)[::-1]
    du = workspace.cell_m[0]
    near = ~outside & (((rows - before) * du <= within_m + 1e-9) | ((after - rows) * du <= within_m + 1e-9))
    return np.sort(grid[near])


@dataclass(frozen=True, slots=True)
class SearchMap:
    """P(Z >= D_min) on the search cells, then on the full-resolution cells scored exactly (the
    ends of the lines and the gap cells the search cells cannot see), with how many
    full-resolution cells each stands for."""

    probability: NDArray[np.float64]
    weight: NDArray[np.float64]
    v_m: NDArray[np.float64]
    exact_cells: int
    gap_cells: int

    @property
    def cells(self) -> float:
        """Full-resolution cells the map stands for."""
        return float(self.weight.sum())

    @property
    def mean(self) -> float:
        total = self.cells
        return float((self.weight * self.probability).sum()) / total if total else 0.0


class SearchScorer:
    """Scores timelines on coarse search cells without missing what they cannot see.

    Where P changes faster than a coarse cell, the map is scored exactly at full resolution:
    the cells near the ends of the lines (:func:`along_track_edge_cells`, within one search cell
    of the area's edge along the track; a fixed set, scored by a second :class:`DiveScorer`, so
    incrementally too) and the gap cells of each candidate (:func:`line_gap_cells`: strips of a
    line no leg of it sees, at a surfacing inside it and past its ends). Every other
    full-resolution cell is stood for by the nearest coarse cell (in units of the cells'
    sizes), scored incrementally by a :class:`DiveScorer`. A one-row failure at a surfacing or
    at the end of a line is therefore never missed.

    Parameters
    ----------
    coarse, fine
        The search cells and the full-resolution cells (the map's ``cell_m``) of one area and
        heading; the same grid origin.
    setting
        The resolved evaluation setting.
    search_sigmas, quad_nodes
        As :class:`DiveScorer`.
    """

    def __init__(
        self,
        coarse: Workspace,
        fine: Workspace,
        setting: EvaluationSetting,
        *,
        search_sigmas: float = SEARCH_SIGMAS,
        quad_nodes: int = 0,
    ) -> None:
        from scipy.spatial import cKDTree

        self.coarse, self.fine, self.setting = coarse, fine, setting
        self.search_sigmas, self.quad_nodes = search_sigmas, quad_nodes
        self.dives = DiveScorer(coarse, setting, search_sigmas=search_sigmas, quad_nodes=quad_nodes)
        self.same = coarse.cell_m == fine.cell_m
        self._fine_ij = fine.ij
        if self.same or not coarse.cells:
            self.parent = np.arange(coarse.cells)
            self.edge = np.empty(0, np.int64)
        else:
            scale = np.array(coarse.cell_m)
            tree = cKDTree(np.column_stack([coarse.u_m, coarse.v_m]) / scale)
            self.parent = tree.query(np.column_stack([fine.u_m, fine.v_m]) / scale)[1].astype(np.int64)
            self.edge = along_track_edge_cells(fine, coarse.cell_m[0])
        stood_for = np.ones(fine.cells if not self.same else coarse.cells, bool)
        stood_for[self.edge] = False
        self.weight = np.bincount(self.parent[stood_for], minlength=coarse.cells).astype(float)
        self._is_edge = ~stood_for
        # the edge cells alone, numbered in their order among the fine cells (``edge`` is sorted)
        i, j = self._fine_ij
        grid = np.full_like(fine.grid, -1)
        grid[i[self.edge], j[self.edge]] = np.arange(len(self.edge))
        edges = replace(
            fine, u_m=fine.u_m[self.edge], v_m=fine.v_m[self.edge], xy=fine.xy[self.edge], grid=grid
        )
        self.edges = DiveScorer(edges, setting, search_sigmas=search_sigmas, quad_nodes=quad_nodes)

    def score(self, timeline: Timeline, *, sonar: NDArray[np.bool_] | None = None) -> SearchMap:
        """The search map of a timeline (the coarse and the edge cells reuse unchanged dives;
        ``sonar``: the timeline's sonar legs, when the caller has them)."""
        setting = self.setting
        if sonar is None:
            sonar = sonar_legs(timeline, setting.sonar_legs, payload=setting.payload)
        scored = self.dives.score(timeline, sonar=sonar)
        if self.same:
            return SearchMap(scored.probability, self.weight, self.coarse.v_m, 0, 0)
        radius = look_radius_m(timeline, setting, self.search_sigmas)
        gaps = line_gap_cells(self.fine, timeline, sonar, radius, beyond_m=self.coarse.cell_m[0])
        gaps = gaps[~self._is_edge[gaps]]
        edge = np.empty(0)
        if len(self.edge):
            edge = self.edges.score(timeline, sonar=sonar).probability
        gap = cells_probability(
            self.fine, gaps, timeline, sonar, radius, setting, quad_nodes=self.quad_nodes, ij=self._fine_ij
        )
        weight = self.weight - np.bincount(self.parent[gaps], minlength=self.coarse.cells)
        return SearchMap(
            np.concatenate([scored.probability, edge, gap]),
            np.concatenate([weight, np.ones(len(edge) + len(gaps))]),
            np.concatenate([self.coarse.v_m, self.fine.v_m[self.edge], self.fine.v_m[gaps]]),
            len(edge) + len(gaps),
            len(gaps),
        )
