"""The lawnmower (boustrophedon) coverage pattern in the projected plane.

Transects are straight sonar-on legs parallel to a heading; they lie on sweep lines at cross-track
offsets. Concave areas and areas with no-go holes are decomposed into boustrophedon cells (runs of
sweep-line segments that see the same obstacles), each flown back and forth; transits between
cells and connecting legs are routed inside the area.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import TypeAlias

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString, MultiPolygon, Point, Polygon

from auvmission.enums import StartCorner
from auvmission.errors import InfeasibleMissionError, InputError
from auvmission.limits import MAX_TRANSECTS
from auvmission.transit import BOUNDARY_TOLERANCE_M, Router

__all__ = [
    "BOUNDARY_TOLERANCE_M",
    "MIN_TRANSECT_M",
    "Geometry",
    "Pattern",
    "Transect",
    "auto_angle",
    "candidate_headings",
    "corner_direction",
    "cross_track_extent",
    "from_track_frame",
    "heading_vectors",
    "lawnmower",
    "to_track_frame",
    "uniform_offsets",
]

Geometry: TypeAlias = Polygon | MultiPolygon

#: Hull directions closer than this (degrees) are one candidate heading (:func:`candidate_headings`).
SAME_HEADING_DEG = 1e-3
#: Transect pieces shorter than this (m) are not flown.
MIN_TRANSECT_M = 1.0
#: A transect end is extended to cover the area beside it (``cover_m``) only when the area
#: reaches at least this far (m) past it: a square corner, up to projection rounding, reaches 0.
MIN_COVER_M = 0.5
#: An extended end is checked (``cover_allowed``) at points this far apart (m) along its extension.
COVER_STEP_M = 1.0


def heading_vectors(angle_deg: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit vectors along a heading (clockwise from north) and to its right, in (x=E, y=N)."""
    t = math.radians(angle_deg)
    along = np.array([math.sin(t), math.cos(t)])
    right = np.array([math.cos(t), -math.sin(t)])
    return along, right


def to_track_frame(xy: NDArray[np.float64], angle_deg: float) -> NDArray[np.float64]:
    """(x, y) points to (along-track, cross-track) coordinates for a heading."""
    along, right = heading_vectors(angle_deg)
    xy = np.asarray(xy, float)
    return np.stack([xy @ along, xy @ right], axis=-1)


def from_track_frame(uv: NDArray[np.float64], angle_deg: float) -> NDArray[np.float64]:
    """Inverse of :func:`to_track_frame`."""
    along, right = heading_vectors(angle_deg)
    uv = np.asarray(uv, float)
    return uv[..., :1] * along + uv[..., 1:2] * right


def cross_track_extent(area_xy: Geometry, angle_deg: float) -> tuple[float, float]:
    """The (min, max) cross-track coordinate of an area for a transect heading."""
    coords = shapely.get_coordinates(area_xy)
    v = to_track_frame(coords, angle_deg)[:, 1]
    return float(v.min()), float(v.max())


def candidate_headings(
    area_xy: Geometry, *, spacing_m: float, edge_offset_m: float
) -> list[tuple[int, float, float]]:
    """(transects, cross-track width, heading) of each direction of the convex hull's edges
    (the minimum width is reached flush with one of them), fewest transects first, ties to the
    smaller width, then the smaller heading (degrees in [0, 180)); of directions within
    :data:`SAME_HEADING_DEG` of each other (a rectangle's opposite sides, projected), only the
    first."""
    hull = np.asarray(area_xy.convex_hull.exterior.coords)
    keys = []
    for (x0, y0), (x1, y1) in itertools.pairwise(hull):
        if math.hypot(x1 - x0, y1 - y0) < 1e-9:
            continue
        heading = math.degrees(math.atan2(x1 - x0, y1 - y0)) % 180.0
        lo, hi = cross_track_extent(area_xy, heading)
        width = hi - lo
        keys.append((_line_count(width, spacing_m, edge_offset_m), round(width, 6), heading))
    assert keys  # a valid polygon has a hull with edges
    kept: list[tuple[int, float, float]] = []
    for key in sorted(keys):
        if all(abs((key[2] - k[2] + 90.0) % 180.0 - 90.0) > SAME_HEADING_DEG for k in kept):
            kept.append(key)
    return kept


def auto_angle(area_xy: Geometry, *, spacing_m: float, edge_offset_m: float) -> float:
    """The transect heading (degrees in [0, 180)) that needs the fewest transects (ties go to
    the smaller cross-track width): :func:`candidate_headings`' first."""
    best = candidate_headings(area_xy, spacing_m=spacing_m, edge_offset_m=edge_offset_m)[0]
    return round(best[2], 9) % 180.0


def _line_count(width_m: float, spacing_m: float, edge_offset_m: float) -> int:
    usable = width_m - 2.0 * edge_offset_m
    if usable < -1e-9:
        return 0
    # A relative slack of 1e-6 absorbs projection rounding (a 45 m spacing may be 45 um wide).
    return math.ceil(max(usable, 0.0) / spacing_m - 1e-6) + 1


def uniform_offsets(
    area_xy: Geometry, angle_deg: float, *, spacing_m: float, edge_offset_m: float
) -> NDArray[np.float64]:
    """Cross-track positions of evenly spaced sweep lines, the first and last ``edge_offset_m``
    inside the area's extent, at most ``spacing_m`` apart."""
    lo, hi = cross_track_extent(area_xy, angle_deg)
    count = _line_count(hi - lo, spacing_m, edge_offset_m)
    if count > MAX_TRANSECTS:
        raise InputError(
            f"the area is {hi - lo:,.0f} m wide across the transects: spacing_m = {spacing_m:g} gives "
            f"{count:,} transects, more than the limit of {MAX_TRANSECTS:,}: give a larger [survey] "
            "spacing_m or split the area"
        )
    if count == 0:
        raise InfeasibleMissionError(
            f"the area is {hi - lo:.2f} m wide across the transects, too small for one transect "
            f"with edge_offset_m = {edge_offset_m}"
        )
    if count == 1:
        return np.array([(lo + hi) / 2.0])
    return np.linspace(lo + edge_offset_m, hi - edge_offset_m, count)


@dataclass(frozen=True, slots=True)
class Transect:
    """One straight sonar-on leg, flown from ``start_xy`` to ``end_xy``."""

    start_xy: tuple[float, float]
    end_xy: tuple[float, float]
    line: int
    offset_m: float
    cell: int

    @property
    def length_m(self) -> float:
        return math.dist(self.start_xy, self.end_xy)


@dataclass(frozen=True)
class Pattern:
    """A lawnmower pattern: the transects in flight order and the whole path through them.

    ``path_xy`` holds every vertex in order; ``vertex_transect[i]`` is the index (in
    ``transects``) of the transect that starts or ends at vertex i, or -1 for a transit vertex,
    and ``vertex_starts[i]`` says whether vertex i starts that transect.
    """

    angle_deg: float
    offsets_m: tuple[float, ...]
    transects: tuple[Transect, ...]
    path_xy: NDArray[np.float64]
    vertex_transect: NDArray[np.int64]
    vertex_starts: NDArray[np.bool_]

    @property
    def length_m(self) -> float:
        return float(np.hypot(*np.diff(self.path_xy, axis=0).T).sum())

    @cached_property
    def transect_start_vertices(self) -> NDArray[np.int64]:
        """Index in ``path_xy`` of each transect's start vertex, in transect order."""
        idx = np.flatnonzero(self.vertex_starts)
        return idx[np.argsort(self.vertex_transect[idx], kind="stable")]


@lru_cache(maxsize=8)
def _router(area_xy: Geometry, margin_m: float, near_m: float, no_go_xy: Geometry | None = None) -> Router:
    """The router of an area, built once: a planner's search lays thousands of patterns over
    one area, and a router keeps the visibility graph and shortest paths it has computed."""
    return Router(area_xy, margin_m=margin_m, near_m=near_m, no_go_xy=no_go_xy)


def _line_segments(
    area_xy: Geometry, angle_deg: float, offsets: NDArray[np.float64]
) -> list[list[tuple[float, float]]]:
    """For each sweep line, the (u0, u1) along-track intervals where it lies inside the area."""
    uv = to_track_frame(shapely.get_coordinates(area_xy), angle_deg)
    u_lo, u_hi = uv[:, 0].min() - 10.0, uv[:, 0].max() + 10.0
    ends = np.stack(
        [
            from_track_frame(np.column_stack([np.full_like(offsets, u_lo), offsets]), angle_deg),
            from_track_frame(np.column_stack([np.full_like(offsets, u_hi), offsets]), angle_deg),
        ],
        axis=1,
    )
    pieces = shapely.intersection(shapely.linestrings(ends), area_xy)
    result = []
    for piece in pieces:
        intervals = []
        for part in getattr(piece, "geoms", [piece]):
            if part.is_empty or part.geom_type != "LineString":
                continue
            u = to_track_frame(np.asarray(part.coords), angle_deg)[:, 0]
            if u.max() - u.min() >= MIN_TRANSECT_M:
                intervals.append((float(u.min()), float(u.max())))
        result.append(sorted(intervals))
    return result


def _cells(segments: list[list[tuple[float, float]]]) -> list[list[tuple[int, float, float]]]:
    """Group sweep-line intervals into boustrophedon cells: runs over consecutive lines where
    each interval overlaps exactly one interval of the next line and vice versa."""
    cells: list[list[tuple[int, float, float]]] = []
    open_cells: dict[int, int] = {}  # interval index on previous line -> cell id
    for line, intervals in enumerate(segments):
        prev = segments[line - 1] if line > 0 else []
        new_open: dict[int, int] = {}
        for k, (u0, u1) in enumerate(intervals):
            overlaps = [j for j, (p0, p1) in enumerate(prev) if p0 < u1 and u0 < p1]
            joined = False
            if len(overlaps) == 1:
                j = overlaps[0]
                p0, p1 = prev[j]
                back = [m for m, (q0, q1) in enumerate(intervals) if q0 < p1 and p0 < q1]
                if back == [k] and j in open_cells:
                    cell = open_cells[j]
                    cells[cell].append((line, u0, u1))
                    new_open[k] = cell
                    joined = True
            if not joined:
                cells.append([(line, u0, u1)])
                new_open[k] = len(cells) - 1
        open_cells = new_open
    return cells


_CORNER_SIGNS = {
    StartCorner.SW: (-1, -1),
    StartCorner.SE: (1, -1),
    StartCorner.NW: (-1, 1),
    StartCorner.NE: (1, 1),
}


def corner_direction(start_corner: str, north_quadrant: int = 0) -> tuple[int, int]:
    """The grid direction of a compass corner (``start_corner``), true north being
    ``north_quadrant`` quarter turns clockwise from the grid's y axis
    (:meth:`auvmission.projection.Projection.north_quadrant`).

    >>> corner_direction("sw"), corner_direction("sw", 2), corner_direction("ne", 1)
    ((-1, -1), (1, 1), (1, -1))
    """
    sx, sy = _CORNER_SIGNS[StartCorner(start_corner)]
    nx, ny = ((0, 1), (1, 0), (0, -1), (-1, 0))[north_quadrant % 4]
    ex, ey = ny, -nx  # east: north turned a quarter clockwise (the axes are not mirrored)
    return sx * ex + sy * nx, sx * ey + sy * ny


def lawnmower(
    area_xy: Geometry,
    angle_deg: float,
    offsets_m: NDArray[np.float64] | list[float],
    *,
    run_out_m: float = 0.0,
    finish_m: float = 0.0,
    cover_m: float = 0.0,
    cover_allowed: Callable[[NDArray[np.float64]], NDArray[np.bool_]] | None = None,
    start_corner: str = StartCorner.SW.value,
    no_go_xy: Geometry | None = None,
    north_quadrant: int = 0,
) -> Pattern:
    """The boustrophedon pattern over an area with sweep lines at the given cross-track offsets.

    Parameters
    ----------
    area_xy
        The area in projected metres; interior rings are no-go zones.
    angle_deg
        Transect heading, degrees clockwise from grid north.
    offsets_m
        Cross-track positions of the sweep lines (see :func:`uniform_offsets`).
    run_out_m
        Straight extension past each outer end of a transect (not into holes).
    finish_m
        Least extension past the outer end where each transect is left (the run-out, when
        longer, stands): a vehicle that turns for the next waypoint this far short of it (its
        acceptance radius) still flies the transect to the area's edge. Only where
        ``cover_allowed`` allows the extended end.
    cover_m
        Farthest (m) an extended transect end may go from the area, where a transect end is
        extended past the area's edge so that the transect passes abeam of the area beside it:
        where the edge is oblique to the transects, the area goes on past a transect's end on one
        side, and a sonar that looks sideways sees none of that wedge from this transect. An end
        is extended as far as the area reaches past it within the transect's strip (half-way to
        the neighbouring sweep lines, to the area's edge for the outermost ones), however long
        that is (an edge nearly parallel to the transects leaves a long thin wedge beside the
        outermost line), as long as the end stays within ``cover_m`` of the area; only at an
        end on the area's convex hull (not on a hole, not in a concavity, where the area wraps
        round something that may be land), and not half-way into the gap to the next piece of
        the same sweep line. The run-out is added past the extended end.
    cover_allowed
        Which points (x, y rows) may be flown (e.g. where the bathymetry knows the seabed): an
        extended end goes on only as far as every point of its extension may be flown (checked
        ``COVER_STEP_M`` apart; an end left less than ``MIN_COVER_M`` keeps its place on the
        edge), and the finish only where its end may.
    start_corner
        Compass corner where the mission starts: ``sw``, ``se``, ``nw`` or ``ne``.
    no_go_xy
        No-go zones beside the area that are not its holes (a campaign block's share of an
        island its edge cuts through): ends on them are not extended, and no transit enters them.
    north_quadrant
        Quarter turns from the grid's y axis to true north (:func:`corner_direction`): the start
        corner is the compass's, not the grid's.
    """
    StartCorner.check("start corner", start_corner)
    offsets = np.sort(np.asarray(offsets_m, float))
    segments = _line_segments(area_xy, angle_deg, offsets)
    cells = _cells(segments)
    if not cells:
        raise InfeasibleMissionError(
            "the area is too small for one transect: no sweep line crosses it for at least "
            f"{MIN_TRANSECT_M} m"
        )
    holes = shapely.union_all(
        [Polygon(r) for p in getattr(area_xy, "geoms", [area_xy]) for r in p.interiors]
        + ([] if no_go_xy is None else [no_go_xy])
    )
    sweep = _Sweep(offsets, *heading_vectors(angle_deg), run_out_m, holes, finish_m, cover_allowed)
    if cover_m > 0:
        sweep = _CoveringSweep(
            offsets,
            sweep.along,
            sweep.right,
            run_out_m,
            holes,
            finish_m,
            cover_allowed,
            area_xy,
            cover_m,
            segments,
        )
    all_options = [sweep.options(c) for c in cells]
    order = _visit_order(all_options, corner_direction(start_corner, north_quadrant))
    transects, path, vertex_transect, vertex_starts = _join(
        order,
        all_options,
        # the end cover reaches past ends on the convex hull only; run-out and finish past any
        _router(area_xy, max(run_out_m, finish_m) + cover_m, max(run_out_m, finish_m), no_go_xy),
        offsets,
    )
    return Pattern(
        angle_deg=float(angle_deg),
        offsets_m=tuple(float(o) for o in offsets),
        transects=tuple(transects),
        path_xy=np.asarray(path, float),
        vertex_transect=np.asarray(vertex_transect, np.int64),
        vertex_starts=np.asarray(vertex_starts, bool),
    )


#: A way to fly one cell: its legs as (start, end, sweep line), in order.
_Option = list[tuple[tuple[float, float], tuple[float, float], int]]


@dataclass(frozen=True)
class _Sweep:
    """The sweep lines of a pattern: positions on them, their run-outs, the ways to fly a cell."""

    offsets: NDArray[np.float64]
    along: NDArray[np.float64]
    right: NDArray[np.float64]
    run_out_m: float
    holes: Geometry
    finish_m: float
    #: which extended ends (x, y rows) may be flown, for the finish and the end cover alike
    allowed: Callable[[NDArray[np.float64]], NDArray[np.bool_]] | None

    def to_xy(self, u: float, line: int) -> tuple[float, float]:
        p = u * self.along + self.offsets[line] * self.right
        return (float(p[0]), float(p[1]))

    def extend(self, u0: float, u1: float, line: int) -> tuple[float, float]:
        """A transect's ends with the run-out added, except where an end touches a hole."""
        if self.run_out_m <= 0:
            return u0, u1
        a, b = u0, u1
        if self._open(u0, line):
            a = u0 - self.run_out_m
        if self._open(u1, line):
            b = u1 + self.run_out_m
        return a, b

    def finished(self, u: float, end: float, direction: float, line: int) -> float:
        """The end where a transect is left (``end``, its run-out added, past the end ``u`` in
        ``direction``) taken on to ``finish_m`` past ``u``'s edge when the run-out is shorter
        (an end on the area's outer boundary only)."""
        extra = self.finish_m - (self.run_out_m if self.run_out_m > 0 else 0.0)
        if extra <= 0 or not self._open(u, line):
            return end
        further = end + direction * extra
        if self.allowed is not None and not self.allowed(np.array([self.to_xy(further, line)]))[0]:
            return end  # e.g. past the bathymetry grid: the end stays where it is
        return further

    def _open(self, u: float, line: int) -> bool:
        """Whether a transect end is on the area's outer boundary (not on a no-go hole)."""
        return self._no_holes or self.holes.distance(Point(self.to_xy(u, line))) > BOUNDARY_TOLERANCE_M

    @cached_property
    def _no_holes(self) -> bool:
        return bool(self.holes.is_empty)

    def options(self, cell: list[tuple[int, float, float]]) -> list[_Option]:
        """The four ways to fly a cell: its lines in either order, the first in either direction,
        each next line in the other direction (a boustrophedon)."""
        # each row flown either way: (start, end) in x, y
        ways: dict[tuple[int, bool], tuple[tuple[float, float], tuple[float, float]]] = {}
        for line, u0, u1 in cell:
            a, b = self.extend(u0, u1, line)
            for forward in (True, False):
                s, e = (a, b) if forward else (b, a)
                e = self.finished(u1 if forward else u0, e, 1.0 if forward else -1.0, line)
                ways[line, forward] = (self.to_xy(s, line), self.to_xy(e, line))
        options = []
        for rows in (cell, cell[::-1]):
            for first_forward in (True, False):
                legs = []
                forward = first_forward
                for line, _, _ in rows:
                    legs.append((*ways[line, forward], line))
                    forward = not forward
                options.append(legs)
        return options


@dataclass(frozen=True)
class _CoveringSweep(_Sweep):
    """Sweep lines whose transect ends reach past an oblique edge of the area (``cover_m`` of
    :func:`lawnmower`), then the run-out."""

    area: Geometry
    cover_m: float
    segments: list[list[tuple[float, float]]]

    def extend(self, u0: float, u1: float, line: int) -> tuple[float, float]:
        before = [p1 for _, p1 in self.segments[line] if p1 < u0]
        after = [p0 for p0, _ in self.segments[line] if p0 > u1]
        room_before = (u0 - max(before)) / 2.0 if before else math.inf
        room_after = (min(after) - u1) / 2.0 if after else math.inf
        reach = self._reaches
        a = u0 - min(reach.get((line, u0, -1.0), 0.0), room_before)
        b = u1 + min(reach.get((line, u1, 1.0), 0.0), room_after)
        return super().extend(a, b, line)

    @cached_property
    def _reaches(self) -> dict[tuple[int, float, float], float]:
        """How far (m) the area goes on past each transect end inside the transect's strip, as
        far as the end stays within ``cover_m`` of the area: only the ends where it is at least
        ``MIN_COVER_M`` (not on a hole, nor in a concavity: an end on the area's convex hull).
        Quick vectorised tests first (the area past ``MIN_COVER_M`` in the strip; square ends
        have none), then the piece of the area beside the end for the few ends that pass them."""
        ends = [
            (line, u, d)
            for line, pieces in enumerate(self.segments)
            for u0, u1 in pieces
            for u, d in ((u0, -1.0), (u1, 1.0))
        ]
        if not ends:
            return {}
        line = np.array([e[0] for e in ends])
        u = np.array([e[1] for e in ends])
        d = np.array([e[2] for e in ends])
        v = self.offsets[line]
        coords_v = shapely.get_coordinates(self.area) @ self.right
        lo_v, hi_v = float(coords_v.min()), float(coords_v.max())
        padded = np.r_[2.0 * lo_v - self.offsets[0], self.offsets, 2.0 * hi_v - self.offsets[-1]]
        below = (v - padded[line]) / 2.0  # half-way to the neighbour; to the edge for the outermost
        above = (padded[line + 2] - v) / 2.0
        points = shapely.points(self._xy(u, v))
        holes = self.holes
        on_hull = shapely.distance(shapely.convex_hull(self.area).exterior, points) <= BOUNDARY_TOLERANCE_M
        if not holes.is_empty:
            on_hull &= shapely.distance(holes, points) > BOUNDARY_TOLERANCE_M
        span = float(np.ptp(shapely.get_coordinates(self.area) @ self.along))
        near, far = u + d * MIN_COVER_M, u + d * (span + MIN_COVER_M)
        past = shapely.polygons(self._corners(near, far, v - below, v + above))
        prepared = shapely.from_wkb(shapely.to_wkb(self.area))  # a copy: the caller's stays as is
        shapely.prepare(prepared)
        found: dict[tuple[int, float, float], float] = {}
        for i in np.flatnonzero(on_hull & shapely.intersects(prepared, past)).tolist():
            window = shapely.polygons(
                self._corners(
                    u[i : i + 1],
                    far[i : i + 1],
                    v[i : i + 1] - below[i : i + 1],
                    v[i : i + 1] + above[i : i + 1],
                )
            )[0]
            piece = shapely.intersection(self.area, window)
            reach = 0.0
            for part in getattr(piece, "geoms", [piece]):
                if part.is_empty or part.area <= 0.0 or part.distance(points[i]) > BOUNDARY_TOLERANCE_M:
                    continue
                along = np.asarray(part.exterior.coords) @ self.along
                reach = max(reach, float(np.max(d[i] * (along - u[i]))))
            if reach >= MIN_COVER_M and not holes.is_empty:
                reach = self._short_of_holes(float(u[i]), float(d[i]), float(v[i]), reach)
            if reach >= MIN_COVER_M:
                found[ends[i]] = self._within_cover(float(u[i]), float(d[i]), float(v[i]), reach)
        if found and self.allowed is not None:
            found = self._allowed_reaches(found, self.allowed)
        return found

    def _allowed_reaches(
        self,
        found: dict[tuple[int, float, float], float],
        allowed: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    ) -> dict[tuple[int, float, float], float]:
        """Each extension cut back to its stretch from the edge that may be flown all along
        (``allowed`` at points ``COVER_STEP_M`` apart: a long extension may pass where the
        bathymetry does not know the seabed although its end is known); one left shorter than
        ``MIN_COVER_M`` is dropped (the end stays on the edge)."""
        keys = list(found)
        steps = [np.linspace(0.0, found[k], max(2, math.ceil(found[k] / COVER_STEP_M) + 1)) for k in keys]
        u = np.concatenate([k[1] + k[2] * r for k, r in zip(keys, steps, strict=True)])
        v = np.concatenate([np.full(len(r), self.offsets[k[0]]) for k, r in zip(keys, steps, strict=True)])
        ok = np.asarray(allowed(self._xy(u, v)), bool)
        kept: dict[tuple[int, float, float], float] = {}
        start = 0
        for key, r in zip(keys, steps, strict=True):
            bad = np.flatnonzero(~ok[start + 1 : start + len(r)])  # r[0]: the end on the edge
            start += len(r)
            reach = float(r[-1]) if not len(bad) else float(r[bad[0]])  # the last point allowed
            if reach >= MIN_COVER_M:
                kept[key] = reach
        return kept

    def _short_of_holes(self, u: float, d: float, v: float, reach: float) -> float:
        """``reach`` cut back to stop short of the no-go zones (a hole of the area, or land
        beside a campaign block) that the extension would cross, by the run-out or the finish
        and a metre more."""
        ends = self._xy(np.array([u, u + d * reach]), np.array([v, v]))
        hit = shapely.intersection(LineString(ends), self.holes)
        if hit.is_empty:
            return reach
        first = float(np.min(d * (shapely.get_coordinates(hit) @ self.along - u)))
        return max(0.0, first - max(self.run_out_m, self.finish_m) - 1.0)

    def _within_cover(self, u: float, d: float, v: float, reach: float) -> float:
        """The longest extension, up to ``reach``, of the transect end at ``u`` (direction ``d``,
        cross-track ``v``) whose end is within ``cover_m`` of the area (found by bisection: past a
        convex boundary the distance grows along the extension)."""

        def off(r: float) -> float:
            return float(shapely.distance(self.area, Point(self._xy(np.array(u + d * r), np.array(v)))))

        if off(reach) <= self.cover_m:
            return reach
        lo, hi = 0.0, reach
        for _ in range(40):
            mid = (lo + hi) / 2.0
            lo, hi = (mid, hi) if off(mid) <= self.cover_m else (lo, mid)
        return lo

    def _corners(
        self,
        u_a: NDArray[np.float64],
        u_b: NDArray[np.float64],
        v_a: NDArray[np.float64],
        v_b: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """(n, 4, 2) corners in x, y of the track-frame rectangles [u_a, u_b] x [v_a, v_b]."""
        return self._xy(np.stack([u_a, u_b, u_b, u_a], 1), np.stack([v_a, v_a, v_b, v_b], 1))

    def _xy(self, u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """x, y (in a last axis) of track-frame points (along-track u, cross-track v)."""
        return u[..., None] * self.along + v[..., None] * self.right


def _visit_order(all_options: list[list[_Option]], corner: tuple[int, int]) -> list[tuple[int, int]]:
    """(cell, option) in flying order: first the start most in the compass corner's direction,
    then, greedily, the nearest start of a cell not yet flown."""
    sx, sy = corner
    remaining = set(range(len(all_options)))

    def corner_score(p: tuple[float, float]) -> float:
        return sx * p[0] + sy * p[1]

    first_cell, first_opt = max(
        ((ci, oi) for ci in remaining for oi in range(4)),
        key=lambda co: (corner_score(all_options[co[0]][co[1]][0][0]), -co[0], -co[1]),
    )
    order = [(first_cell, first_opt)]
    remaining.remove(first_cell)
    position = all_options[first_cell][first_opt][-1][1]
    while remaining:
        ci, oi = min(
            ((ci, oi) for ci in remaining for oi in range(4)),
            key=lambda co: (math.dist(position, all_options[co[0]][co[1]][0][0]), co),
        )
        order.append((ci, oi))
        remaining.remove(ci)
        position = all_options[ci][oi][-1][1]
    return order


def _join(
    order: list[tuple[int, int]],
    all_options: list[list[_Option]],
    router: Router,
    offsets: NDArray[np.float64],
) -> tuple[list[Transect], list[tuple[float, float]], list[int], list[bool]]:
    """The transects in order, joined by the router's shortest transits inside the area: the
    transects, the path's vertices, each vertex's transect (-1: a transit vertex) and whether
    it starts one."""
    transects: list[Transect] = []
    path: list[tuple[float, float]] = []
    vertex_transect: list[int] = []
    vertex_starts: list[bool] = []
    for ci, oi in order:
        for start, end, line in all_options[ci][oi]:
            if path:
                via = router.route(path[-1], start)[1:-1]
                path.extend(via)
                vertex_transect.extend([-1] * len(via))
                vertex_starts.extend([False] * len(via))
            index = len(transects)
            transects.append(Transect(start, end, line, float(offsets[line]), ci))
            path.extend([start, end])
            vertex_transect.extend([index, index])
            vertex_starts.extend([True, False])
    return transects, path, vertex_transect, vertex_starts
