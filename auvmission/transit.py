"""Shortest transits inside an area, in the projected plane.

A shortest path between two points of a polygon with holes is a chain of straight segments that
bends only at the region's reflex vertices: the vertices of an outer ring whose interior angle,
seen from inside the area, passes 180 degrees, and the vertices of a hole that are convex seen from
the hole. The router's visibility graph has those vertices only, and only the segments that are
tangent to the boundary at both ends (a segment that cuts into the corner of an obstacle at one
end is never part of a shortest path); its size is bounded by :data:`MAX_TRANSIT_NODES`, checked
by :func:`check_transit_nodes` when a transit first needs the graph.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import MultiPolygon, Polygon

from auvmission.errors import InfeasibleMissionError, InputError
from auvmission.limits import MAX_TRANSIT_NODES

__all__ = ["Router", "bend_vertices", "check_transit_nodes", "transit_region"]

#: Tolerance (m) for "inside the area" tests on points that lie on the boundary.
BOUNDARY_TOLERANCE_M = 1e-3
#: Most segments tested for visibility at once (bounds the memory of the graph's construction).
VISIBILITY_CHUNK = 100_000
#: Most routes a router keeps (:meth:`Router.route`): a search lays thousands of patterns whose
#: unchanged lines ask for the same transits again.
ROUTE_CACHE = 50_000
#: Concavities (the convex hull less the area) smaller than this share of the hull are none: a
#: convex area's hull differs from it by rounding only.
POCKET_SHARE = 1e-9


def transit_region(
    area_xy: Polygon | MultiPolygon,
    margin_m: float = 0.0,
    *,
    near_m: float | None = None,
    no_go_xy: Polygon | MultiPolygon | None = None,
) -> Polygon | MultiPolygon:
    """Where transits may go: the area, and with ``margin_m`` > 0 a margin that wide around its
    outer boundary outside its convex hull (run-outs and extended transect ends turn there),
    never the no-go holes.

    Inside the hull, in the area's concavities (a notch, the water round a headland: what the
    area wraps round may be land or a pier), the margin is only ``near_m`` wide (default: all of
    ``margin_m``, as with no concavity): the run-out and the acceptance radius reach that far past
    an end there, while the end cover, which reaches past ends on the hull only, does not. A
    margin as wide as the end cover there let transits cut across a U-shaped area's notch up to
    27 m outside the area.

    ``no_go_xy``: no-go zones beside the area that are not its holes (a campaign block's share of
    an island the block's edge cuts through): never entered either, margin or not.
    """
    if margin_m <= 0:
        return area_xy if no_go_xy is None else area_xy.difference(no_go_xy)
    polys = [area_xy] if isinstance(area_xy, Polygon) else list(area_xy.geoms)
    outer = [Polygon(p.exterior) for p in polys]
    grown = shapely.union_all([p.buffer(margin_m, join_style="mitre") for p in outer])
    near = margin_m if near_m is None else min(max(near_m, 0.0), margin_m)
    if near < margin_m:
        hull = shapely.convex_hull(area_xy)
        pockets = hull.difference(shapely.union_all(outer))
        if pockets.area > POCKET_SHARE * hull.area:
            kept = (  # bevelled: a mitred corner of a wiggly coast reaches up to 5 x near past it
                shapely.union_all([p.buffer(near, join_style="bevel") for p in outer]) if near > 0 else None
            )
            grown = grown.difference(pockets if kept is None else pockets.difference(kept))
    holes = [Polygon(r) for p in polys for r in p.interiors]
    if no_go_xy is not None:
        holes.append(no_go_xy)
    region: Polygon | MultiPolygon = grown.difference(shapely.union_all(holes)) if holes else grown
    return region


def _rings(region: Polygon | MultiPolygon) -> list[NDArray[np.float64]]:
    """Each ring's distinct vertices in order, oriented so that the region lies on its left
    (outer rings counter-clockwise, holes clockwise)."""
    oriented = shapely.orient_polygons(region, exterior_cw=False)
    polys = [oriented] if isinstance(oriented, Polygon) else list(getattr(oriented, "geoms", []))
    rings = []
    for p in polys:
        for ring in [p.exterior, *p.interiors]:
            xy = np.asarray(ring.coords)[:-1]
            keep = np.any(xy != np.roll(xy, 1, axis=0), axis=1)  # no repeated vertex
            if keep.sum() >= 3:
                rings.append(xy[keep])
    return rings


def _bends(
    region: Polygon | MultiPolygon,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The reflex vertices of a region (where a shortest path may bend), with each one's
    previous and next vertex on its ring."""
    nodes, before, after = [], [], []
    for xy in _rings(region):
        prev, nxt = np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0)
        e1, e2 = xy - prev, nxt - xy
        turn = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        reflex = turn < 0  # a right turn with the region on the left: more than 180 degrees inside
        nodes.append(xy[reflex])
        before.append(prev[reflex])
        after.append(nxt[reflex])
    if not nodes:
        empty = np.empty((0, 2))
        return empty, empty, empty
    return np.concatenate(nodes), np.concatenate(before), np.concatenate(after)


def bend_vertices(area_xy: Polygon | MultiPolygon, margin_m: float = 0.0) -> NDArray[np.float64]:
    """The vertices of the transit region (:func:`transit_region`) where a shortest path can
    bend: the router's nodes, (x, y) rows."""
    return _bends(transit_region(area_xy, margin_m))[0]


def check_transit_nodes(count: int, *, source: str = "the area") -> None:
    """Refuse a router of more than :data:`MAX_TRANSIT_NODES` nodes (``count``): its visibility
    graph costs time and memory quadratic in them. Checked when a transit first needs the graph
    (a line of the pattern cut by a no-go zone, a concave outline between two cells), which is
    the first pattern a plan lays, before any search: an area whose transits all go straight
    needs none, whatever its outline."""
    if count > MAX_TRANSIT_NODES:
        raise InputError(
            f"{source} has {count:,} vertices where a transit may have to turn (reflex corners of its "
            f"outline, corners of its no-go zones), more than the limit of {MAX_TRANSIT_NODES:,}: "
            "use fewer or simpler no-go zones (merge small ones into one) or a simpler outline"
        )


def _side(d: NDArray[np.float64], w: NDArray[np.float64]) -> NDArray[np.float64]:
    """The sign of the cross product d x w per row (0 within rounding)."""
    cross = d[:, 0] * w[:, 1] - d[:, 1] * w[:, 0]
    scale = np.hypot(*d.T) * np.hypot(*w.T)
    return np.where(np.abs(cross) <= 1e-12 * scale, 0.0, np.sign(cross))


class Router:
    """Shortest paths inside an area (visibility graph over the vertices where they can bend)."""

    def __init__(
        self,
        area_xy: Polygon | MultiPolygon,
        *,
        margin_m: float = 0.0,
        near_m: float | None = None,
        no_go_xy: Polygon | MultiPolygon | None = None,
    ) -> None:
        region = transit_region(area_xy, margin_m, near_m=near_m, no_go_xy=no_go_xy)
        self.region = region.buffer(BOUNDARY_TOLERANCE_M)
        shapely.prepare(self.region)
        self.nodes, self._before, self._after = _bends(region)
        self._graph: object | None = None
        self._dist = np.empty((0, 0))
        self._pred = np.empty((0, 0), np.int32)
        self._done = np.empty(0, bool)
        self._routes: dict[tuple[float, float, float, float], list[tuple[float, float]]] = {}

    def _covers(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.bool_]:
        lines = shapely.linestrings(np.stack([a, b], axis=-2))
        return np.asarray(shapely.covers(self.region, lines))

    def _tangent(self, i: NDArray[np.intp], j: NDArray[np.intp]) -> NDArray[np.bool_]:
        """Whether the segment from node i to node j leaves both ends without cutting into the
        obstacle there: each end's ring neighbours lie on one side of the segment's line."""
        d = self.nodes[j] - self.nodes[i]
        at_i = _side(d, self._before[i] - self.nodes[i]) * _side(d, self._after[i] - self.nodes[i])
        at_j = _side(d, self._before[j] - self.nodes[j]) * _side(d, self._after[j] - self.nodes[j])
        return (at_i >= 0) & (at_j >= 0)

    def _visibility_graph(self) -> object:
        """The graph of tangent segments between nodes inside the region, tested in chunks of
        :data:`VISIBILITY_CHUNK` segments."""
        from scipy.sparse import csr_array

        n = len(self.nodes)
        found_i, found_j = [], []
        rows = max(1, VISIBILITY_CHUNK // max(n, 1))
        for start in range(0, n, rows):
            ii = np.arange(start, min(start + rows, n))
            i = np.repeat(ii, n - 1 - ii)
            j = np.concatenate([np.arange(k + 1, n) for k in ii])
            keep = self._tangent(i, j)
            i, j = i[keep], j[keep]
            ok = self._covers(self.nodes[i], self.nodes[j])
            found_i.append(i[ok])
            found_j.append(j[ok])
        i = np.concatenate([*found_i, *found_j]) if found_i else np.empty(0, np.intp)
        j = np.concatenate([*found_j, *found_i]) if found_j else np.empty(0, np.intp)
        order = np.lexsort((j, i))
        i, j = i[order], j[order]
        lengths = np.hypot(*(self.nodes[i] - self.nodes[j]).T)
        return csr_array((lengths, (i, j)), shape=(n, n))  # a zero length stays an edge

    def _shortest(self, sources: NDArray[np.intp]) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
        """Rows of the shortest distances and predecessors from the given nodes (Dijkstra from
        each node, once a router, when a route first needs it)."""
        from scipy.sparse.csgraph import shortest_path

        n = len(self.nodes)
        if self._graph is None:
            check_transit_nodes(n)
            self._graph = self._visibility_graph()
            self._dist = np.full((n, n), np.inf)
            self._pred = np.full((n, n), -9999, np.int32)
            self._done = np.zeros(n, bool)
        missing = sources[~self._done[sources]]
        if len(missing):
            dist, pred = shortest_path(
                self._graph, method="D", directed=True, return_predecessors=True, indices=missing
            )
            self._dist[missing], self._pred[missing] = dist, pred
            self._done[missing] = True
        return self._dist[sources], self._pred[sources]

    def route(self, a: tuple[float, float], b: tuple[float, float]) -> list[tuple[float, float]]:
        """Points from ``a`` to ``b`` (both included) along a shortest path inside the area (a
        route asked for before is the one found then: the same points, kept for the search)."""
        key = (float(a[0]), float(a[1]), float(b[0]), float(b[1]))
        found = self._routes.get(key)
        if found is None:
            found = self._route(a, b)
            if len(self._routes) >= ROUTE_CACHE:
                self._routes.clear()
            self._routes[key] = found
        return list(found)

    def _route(self, a: tuple[float, float], b: tuple[float, float]) -> list[tuple[float, float]]:
        pa, pb = np.asarray(a, float), np.asarray(b, float)
        if self._covers(pa[None], pb[None])[0]:
            return [a, b]
        n = len(self.nodes)
        from_a = self._covers(np.repeat(pa[None], n, 0), self.nodes)
        to_b = self._covers(self.nodes, np.repeat(pb[None], n, 0))
        # A path from a to b leaves a for a node u in sight of it and reaches b from a node v in
        # sight of it: the shortest |a u| + D[u, v] + |v b|.
        src, dst = np.flatnonzero(from_a), np.flatnonzero(to_b)
        between, pred = self._shortest(src)
        total = (
            np.hypot(*(self.nodes[src] - pa).T)[:, None]
            + between[:, dst]
            + np.hypot(*(self.nodes[dst] - pb).T)[None, :]
        )
        if not np.isfinite(total).any():
            raise InfeasibleMissionError(
                "no path inside the area joins two of its parts; plan each part separately"
            )
        k = int(np.argmin(total))
        row, v = k // len(dst), int(dst[k % len(dst)])
        u = int(src[row])
        path = [n + 1, v]  # b, then the nodes back to u, then a (n)
        while path[-1] != u:
            path.append(int(pred[row, path[-1]]))
        path.append(n)
        points = [b]
        for k in path[1:-1]:
            points.append((float(self.nodes[k][0]), float(self.nodes[k][1])))
        points.append(a)
        return points[::-1]
