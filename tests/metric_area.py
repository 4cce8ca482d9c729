"""Test areas drawn in metres east and north of a point off Leixoes, as lon/lat areas."""

from __future__ import annotations

import json
from pathlib import Path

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


def narrow_strip_files(folder: Path, *, iterations: int | None = None) -> tuple[Path, Path]:
    """A 600 m x 20 m strip off Leixoes (area file) and a mission file that plans it across its
    length (angle_deg = 0, the default 25 m spacing: the turns between its transects are longer
    than they are), with a low requirement (C = 0.6, 9 % of the cells below it allowed); the
    audits' strip for the fallback and the map heading."""
    lon0, lat0 = -8.76, 41.2
    east, north = lon0 + 0.0071634, lat0 + 0.00018087
    area = folder / "strip.geojson"
    ring = [[lon0, lat0], [east, lat0], [east, north], [lon0, north], [lon0, lat0]]
    area.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
    cfg = folder / "strip.toml"
    cfg.write_text(
        "[survey]\nangle_deg = 0.0\nedge_offset_m = 2.0\n[requirements]\ncertainty = 0.6\n"
        "max_min_ratio = 0.09\n[optimizer]\ncell_m = [5.0, 1.0]\n"
        + ("" if iterations is None else f"iterations = {iterations}\n")
    )
    return area, cfg
