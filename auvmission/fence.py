"""The survey's geofence and rally point, as MAVLink fence and rally items.

The fence is one inclusion polygon: the survey area (its holes filled, every part of a
MultiPolygon joined by their convex hull when the buffer leaves them apart) grown by
``[survey] fence_margin_m`` in the projected plane, simplified so that no vertex of the fence
lies more than a tenth of the margin inside the exact buffer, and cut to at most
:data:`MAX_FENCE_VERTICES` vertices (ArduPilot keeps fences in a small storage area). The rally
point is home on the surface: where the vehicle goes when the fence is breached or the
mission is abandoned.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon

from auvmission.area import Area
from auvmission.items import (
    FENCE_POLYGON_VERTEX_INCLUSION,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    RALLY_POINT,
    MissionItem,
)
from auvmission.projection import Projection

__all__ = ["MAX_FENCE_VERTICES", "fence_polygon_xy", "fenced_region", "geofence_items", "rally_items"]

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
