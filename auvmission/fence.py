"""The survey's geofence and rally point, as MAVLink fence and rally items.

The fence is one inclusion polygon: the survey area (its holes filled, every part of a
MultiPolygon joined by their convex hull when the buffer leaves them apart) grown by
``[survey] fence_margin_m`` in the projected plane, simplified so that no vertex of the fence
lies more than a tenth of the margin inside the exact buffer, and cut to at most
:data:`MAX_FENCE_VERTICES` vertices (ArduPilot keeps fences in a small storage area). The rally
point is home on the surface: where a vehicle that acts on a breach or an abandoned mission goes.
ArduSub does neither (found by an audit): its ``fence_check`` only reports a breach, the action
being commented out, and its RTL goes home, not to a rally point; there the fence and the rally
point are what the ground station shows and the log records.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon

from auvmission.area import Area
from auvmission.items import (
    FENCE_CIRCLE_EXCLUSION,
    FENCE_CIRCLE_INCLUSION,
    FENCE_POLYGON_VERTEX_EXCLUSION,
    FENCE_POLYGON_VERTEX_INCLUSION,
    FENCE_RETURN_POINT,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    RALLY_POINT,
    MissionItem,
)
from auvmission.projection import Projection

__all__ = [
    "MAX_FENCE_VERTICES",
    "fence_polygon_xy",
    "fence_problems",
    "fenced_region",
    "geofence_items",
    "rally_items",
]

#: Most vertices of the inclusion polygon.
MAX_FENCE_VERTICES = 60


def fenced_region(area_xy: Area, path_xy: np.ndarray) -> Area:
    """What the fence must hold: the area, and the mission's path where it leaves the area (run-outs
    and transect ends extended past an oblique edge, ``[survey] run_out_m`` and ``cover_ends_m``;
    the path within a metre of the area leaves it unchanged)."""
    if len(path_xy) < 2:
        return area_xy
    path = shapely.linestrings(np.asarray(path_xy, float))
    if shapely.covers(shapely.buffer(area_xy, 1.0), path):
        return area_xy
    return shapely.union(area_xy, shapely.buffer(path, 1.0, quad_segs=2))


def fence_polygon_xy(area_xy: Area, margin_m: float) -> Polygon:
    """The inclusion polygon in the projected plane: the area grown by ``margin_m``, holes filled,
    simplified (never inside the area grown by 0.9 margin) to at most :data:`MAX_FENCE_VERTICES`."""
    grown = shapely.buffer(area_xy, margin_m, quad_segs=4)
    if grown.geom_type != "Polygon":  # parts the margin did not join: one fence around all
        grown = shapely.convex_hull(grown).buffer(margin_m * 0.1, quad_segs=2)
    outline = Polygon(grown.exterior)
    inner = shapely.buffer(area_xy, 0.9 * margin_m, quad_segs=4)
    tolerance = 0.1 * margin_m
    fence = outline
    for _ in range(40):
        # simplify the outline grown a little, so that the simplified ring still holds the area
        # grown by 0.9 margin (simplification may cut corners by up to its tolerance)
        candidate = Polygon(shapely.buffer(outline, tolerance, quad_segs=2).exterior).simplify(tolerance)
        if candidate.is_valid and candidate.contains(inner):
            fence = candidate
            if len(fence.exterior.coords) - 1 <= MAX_FENCE_VERTICES:
                break
        tolerance *= 1.5
    else:
        fence = shapely.convex_hull(outline).simplify(tolerance)
    return fence


def geofence_items(area_xy: Area, projection: Projection, margin_m: float) -> tuple[MissionItem, ...]:
    """The fence as FENCE_POLYGON_VERTEX_INCLUSION items (param1 = vertex count, lat/lon in
    WGS 84); empty when ``margin_m`` is 0 (no fence)."""
    if margin_m <= 0:
        return ()
    ring = np.asarray(fence_polygon_xy(area_xy, margin_m).exterior.coords)[:-1]
    lon, lat = projection.to_lonlat(ring[:, 0], ring[:, 1])
    count = float(len(ring))
    return tuple(
        MissionItem(FENCE_POLYGON_VERTEX_INCLUSION, FRAME_GLOBAL, float(la), float(lo), 0.0, (count, 0, 0, 0))
        for la, lo in zip(lat.tolist(), lon.tolist(), strict=True)
    )


def rally_items(home: MissionItem) -> tuple[MissionItem, ...]:
    """One rally point at home, on the surface (altitude 0 relative to home)."""
    return (MissionItem(RALLY_POINT, FRAME_GLOBAL_RELATIVE_ALT, home.lat_deg, home.lon_deg, 0.0),)


_POLYGON_VERTICES = (FENCE_POLYGON_VERTEX_INCLUSION, FENCE_POLYGON_VERTEX_EXCLUSION)
#: The most vertices of a fence polygon ArduPilot takes (its count is a uint8:
#: ``MissionItemProtocol_Fence``, param1 > 255 is INVALID_PARAM1).
MAX_POLYGON_VERTICES = 255
#: The frames ArduPilot's fence upload takes (any other is UNSUPPORTED_FRAME; MAV_FRAME_MISSION too).
FENCE_FRAMES = frozenset({0, 3, 5, 6, 10, 11})
_CIRCLES = (FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION)


def fence_problems(fence: tuple[MissionItem, ...] | list[MissionItem]) -> list[str]:
    """Why a vehicle would refuse these fence items, in words (none: a valid fence), by the rules
    ArduPilot's fence upload checks (``AC_PolyFence_loader::validate_fence``): each polygon is its
    vertices one after another, each giving the polygon's vertex count (param1, at least 3) and
    the polygon's kind; a circle's radius (param1) is positive; there is one return point at most.

    >>> v = [MissionItem(5001, 0, 41.20 + 0.01 * k, -8.77, 0.0, (4.0, 0, 0, 0)) for k in range(3)]
    >>> fence_problems(v)
    ['fence item 0: a polygon of 4 vertices (its param1) has 3']
    """
    problems: list[str] = []
    k = 0
    returns = 0
    while k < len(fence):
        item = fence[k]
        count = item.params[0]
        if item.frame not in FENCE_FRAMES:  # found by an audit: passed
            problems.append(
                f"fence item {k}: frame {item.frame}; ArduPilot's fence upload takes frames 0, 3, 5, 6, 10 "
                "and 11 only (UNSUPPORTED_FRAME)"
            )
        if item.command in _POLYGON_VERTICES:
            valid = count.is_integer() and 3 <= count <= MAX_POLYGON_VERTICES
            n = int(count) if valid else len(fence)  # an invalid count: its run of vertices, once
            run = 1
            while run < n and k + run < len(fence):
                other = fence[k + run]
                if other.command != item.command or other.params[0] != count:
                    break
                run += 1
            if not valid:
                if not count.is_integer():
                    why = "not a whole number"
                elif count > MAX_POLYGON_VERTICES:
                    why = f"above the {MAX_POLYGON_VERTICES} ArduPilot takes (INVALID_PARAM1: a uint8)"
                else:
                    why = "below 3"
                problems.append(f"fence item {k}: a polygon vertex count (param1) of {count:g}, {why}")
            elif run < n:
                problems.append(f"fence item {k}: a polygon of {n} vertices (its param1) has {run}")
            k += run
            continue
        if item.command in _CIRCLES and not count > 0:
            problems.append(f"fence item {k}: a circle of radius (param1) {count:g} m; it must be positive")
        if item.command == FENCE_RETURN_POINT:
            returns += 1
            if returns == 2:
                problems.append(f"fence item {k}: a second return point (a fence holds one)")
        k += 1
    return problems
