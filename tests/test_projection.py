from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod

from auvmission.projection import Projection, utm_epsg


@settings(max_examples=200, deadline=None)
@given(
    lon=st.floats(-179.9, 179.9),
    lat=st.floats(-79.9, 83.9),
)
def test_round_trip_within_a_millimetre(lon: float, lat: float) -> None:
    proj = Projection.from_crs(f"EPSG:{utm_epsg(lon, lat)}")
    dlon = np.linspace(-0.02, 0.02, 5)
    lons, lats = np.clip(lon + dlon, -180, 180), np.clip(lat + dlon, -80, 84)
    x, y = proj.to_xy(lons, lats)
    back_lon, back_lat = proj.to_lonlat(x, y)
    _, _, dist = Geod(ellps="WGS84").inv(lons, lats, back_lon, back_lat)
    assert np.max(np.abs(dist)) < 1e-3


@pytest.mark.parametrize(
    ("lon", "lat", "epsg"),
    [
        (-8.76, 41.2, 32629),
        (-54.9, -34.99, 32721),
        (3.0, 0.5, 32631),
        (179.99, 10, 32660),
        (-180.0, -10, 32701),
    ],
    ids=["leixoes", "uruguay", "equator", "east-edge", "west-edge"],
)
def test_utm_zone(lon: float, lat: float, epsg: int) -> None:
    assert utm_epsg(lon, lat) == epsg


def test_projected_distances_match_geodesic() -> None:
    """Independent check: grid distance times the UTM scale factor equals the geodesic."""
    proj = Projection.from_crs("EPSG:32629")
    lon = np.array([-8.76, -8.75])
    lat = np.array([41.20, 41.21])
    x, y = proj.to_xy(lon, lat)
    grid = np.hypot(np.diff(x), np.diff(y))[0]
    _, _, geodesic = Geod(ellps="WGS84").inv(lon[0], lat[0], lon[1], lat[1])
    assert grid == pytest.approx(geodesic, rel=1e-3)
