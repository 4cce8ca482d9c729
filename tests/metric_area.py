"""Test areas drawn in metres east and north of a point off Leixoes, as lon/lat areas."""

from __future__ import annotations

import numpy as np

from auvmission.area import Area, area_from_rings

LAT0, LON0 = 41.205, -8.76


def lonlat(points_m: np.ndarray | list[tuple[float, float]]) -> list[tuple[float, float]]:
    """(lon, lat) of points given in metres east and north of (LAT0, LON0) (a local flat map)."""
    xy = np.asarray(points_m, float)
    east, north = 1.0 / (111320 * np.cos(np.radians(LAT0))), 1.0 / 110540
    return [(float(LON0 + x * east), float(LAT0 + y * north)) for x, y in xy]


def area_from_metres(points_m: np.ndarray | list[tuple[float, float]]) -> Area:
    """The polygon with these corners (metres east and north of the point) as a lon/lat area."""
    return area_from_rings([(lonlat(points_m), [])])
