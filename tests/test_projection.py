from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely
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


# --- areas across the antimeridian (issue 10) --------------------------------------------------

W, E, S, N = 179.997, -179.999, -17.002, -16.998  # about 420 m x 440 m off Fiji, across 180
ANTIMERIDIAN_FORMS = {
    "plain": {"type": "Polygon", "coordinates": [[[W, S], [E, S], [E, N], [W, N], [W, S]]]},
    "rfc7946-split": {
        "type": "MultiPolygon",
        "coordinates": [
            [[[W, S], [180.0, S], [180.0, N], [W, N], [W, S]]],
            [[[-180.0, S], [E, S], [E, N], [-180.0, N], [-180.0, S]]],
        ],
    },
    "shifted": {"type": "Polygon", "coordinates": [[[W, S], [E + 360, S], [E + 360, N], [W, N], [W, S]]]},
    "shifted-west": {
        "type": "Polygon",
        "coordinates": [[[W - 360, S], [E, S], [E, N], [W - 360, N], [W - 360, S]]],
    },
}


def test_antimeridian_areas_are_planned_in_the_zone_of_the_centroid(tmp_path) -> None:
    import json

    from click.testing import CliRunner

    from auvmission.formats import read_mission
    from cli.main import main

    (tmp_path / "quick.toml").write_text("[optimizer]\ncell_m = [25.0, 2.0]\n")
    reports = {}
    for name, geometry in ANTIMERIDIAN_FORMS.items():
        area = tmp_path / f"{name}.geojson"
        area.write_text(json.dumps(geometry))
        out = tmp_path / name
        result = CliRunner().invoke(
            main,
            [
                "plan",
                str(area),
                "--config",
                str(tmp_path / "quick.toml"),
                "--no-optimize",
                "-o",
                str(out),
                "--json",
            ],
        )
        assert result.exit_code == 0, (name, result.output)
        assert "crosses the antimeridian" in result.stderr and "EPSG:32760" in result.stderr
        reports[name] = json.loads(result.stdout)
        lons = [it.lon_deg for it in read_mission(out / "mission.waypoints").all_items]
        assert all(-180.0 <= lon <= 180.0 for lon in lons)
        assert min(lons) < -179.9995 and max(lons) > 179.9975  # legs on both sides of 180
        doc = json.loads((out / "mission.geojson").read_text())
        area_feature = next(f for f in doc["features"] if f["properties"]["role"] == "area")
        assert area_feature["geometry"]["type"] == "MultiPolygon"  # split at 180 as RFC 7946 asks
        # and so is the path (found by an audit: it jumped from 179.9999 to -179.9997)
        path = next(f for f in doc["features"] if f["properties"]["role"] == "path")["geometry"]
        assert path["type"] == "MultiLineString"
        for line in path["coordinates"]:
            assert all(abs(b[0] - a[0]) < 1.0 for a, b in itertools.pairwise(line))
    plain = reports["plain"]
    area_m2 = Geod(ellps="WGS84").geometry_area_perimeter(shapely.box(-0.003, S, 0.001, N))[0]
    # the same place, not 360 degrees; on the ellipsoid (found by an audit: the grid's area, 0.17 % over
    # at the zone's edge, where this area lies)
    assert abs(plain["area_m2"]) == pytest.approx(abs(area_m2), rel=1e-5)
    for name, rep in reports.items():
        assert rep["crs"] == "EPSG:32760", name
        assert rep["transects"] == plain["transects"] and rep["length_m"] == pytest.approx(
            plain["length_m"], abs=0.01
        )


# --- the zone against pyproj's database ------------------------------------------------------


def test_utm_zone_is_pyprojs_inside_every_zone() -> None:
    """Every point of a lattice (off the zone edges) lies in exactly one of pyproj's WGS 84 UTM
    zones (their EPSG areas of use, from ``query_utm_crs_info``), and that zone is ours."""
    from pyproj.database import query_utm_crs_info

    zones = [(int(z.code), z.area_of_use.bounds) for z in query_utm_crs_info(datum_name="WGS 84")]
    assert len(zones) == 120
    checked = 0
    for lon in np.arange(-179.75, 180.0, 0.5):
        for lat in (-79.5, -45.2, -0.3, 0.3, 33.3, 60.0, 78.0, 83.9):
            inside = [code for code, (w, s, e, n) in zones if w < lon < e and s < lat < n]
            assert inside == [utm_epsg(float(lon), lat)], (lon, lat)
            checked += 1
    assert checked == 720 * 8


@pytest.mark.parametrize(
    ("lon", "lat", "pyproj_zones", "ours"),
    [
        (6.0, 45.0, ["32631", "32632"], 32632),  # a zone boundary: the eastern zone
        (3.0, 0.0, ["32631", "32731"], 32631),  # the equator: the northern hemisphere
        (180.0, -10.0, ["32760"], 32701),  # 180 is -180: zone 1, as the antimeridian areas wrap
        (5.0, 85.0, [], 32631),  # north of UTM's 84 N
        (5.0, -81.0, [], 32731),  # south of UTM's 80 S
        (5.0, 60.0, ["32631"], 32631),  # southern Norway: no 32V exception in either
        (20.0, 78.0, ["32634"], 32634),  # Svalbard: no 33X/35X exception in either
    ],
    ids=["boundary", "equator", "antimeridian", "north-pole", "south-pole", "norway", "svalbard"],
)
def test_utm_zone_on_pyprojs_edges(lon: float, lat: float, pyproj_zones: list[str], ours: int) -> None:
    """Where pyproj gives no single zone (or zone 60 at 180), ours is the documented choice."""
    from pyproj.aoi import AreaOfInterest
    from pyproj.database import query_utm_crs_info

    found = query_utm_crs_info(datum_name="WGS 84", area_of_interest=AreaOfInterest(lon, lat, lon, lat))
    assert sorted(z.code for z in found) == pyproj_zones
    assert utm_epsg(lon, lat) == ours
    assert utm_epsg(lon + 360.0, lat) == utm_epsg(lon - 360.0, lat) == ours  # shifted longitudes wrap


def _box(lon: float, lat: float, d_lon: float = 0.005, d_lat: float = 0.004):
    from auvmission.area import area_from_rings

    ring = [(lon, lat), (lon + d_lon, lat), (lon + d_lon, lat + d_lat), (lon, lat + d_lat)]
    return area_from_rings([(ring, [])])


def test_a_named_crs_in_feet_or_off_scale_over_the_area_is_refused() -> None:
    """Found by an audit: EPSG:2227 (US survey feet) planned the reference in feet read as metres,
    and Web Mercator 1.77 times its area, without a word."""
    import warnings

    from auvmission.errors import AuvMissionWarning, InputError

    area = _box(-8.76, 41.2)
    with pytest.raises(InputError, match="measures in US survey foot, not metres"):
        Projection.for_area(area, crs="EPSG:2227")
    with pytest.raises(InputError, match=r"EPSG:3857 is off scale by 32.9% over the area"):
        Projection.for_area(area, crs="EPSG:3857")
    with pytest.warns(
        AuvMissionWarning, match=r"EPSG:32630 is off scale by 0\.[5-9]|EPSG:32633 is off scale"
    ):
        Projection.for_area(_box(-12.5, 41.2), crs="EPSG:32630")  # 3.5 degrees beyond the zone
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert Projection.for_area(area, crs="EPSG:32629").scale_error(area) < 1e-3
    # the scale is PROJ's: the projected size of a small box against the geodesic one
    proj = Projection.from_crs("EPSG:32630")
    x, y = proj.to_xy([-12.5, -12.49], [41.2, 41.2])
    geodesic = Geod(ellps="WGS84").inv(-12.5, 41.2, -12.49, 41.2)[2]
    assert float(np.hypot(x[1] - x[0], y[1] - y[0])) / geodesic - 1.0 == pytest.approx(
        proj.scale_error(_box(-12.5, 41.2, 0.01, 1e-6)), abs=2e-4
    )


@pytest.mark.parametrize(
    ("crs", "why"),
    [
        ("+proj=tmerc +lat_0=41.2 +lon_0=-8.76 +k=1e-9", "cannot be used"),
        ("+proj=tmerc +lat_0=41.2 +lon_0=-8.76 +a=1e-300 +b=1e-300", "cannot be used"),
        ("+proj=ortho +lat_0=-41.2 +lon_0=171.24", "does not project to"),
        ("+proj=gnom +lat_0=-41.2 +lon_0=171.24", "does not project to"),
        ("+proj=tmerc +lat_0=41.2 +lon_0=-8.76 +x_0=1e30", "does not project to"),
    ],
    ids=["scale-zero", "not-the-earth", "far-side-ortho", "far-side-gnomonic", "huge-false-easting"],
)
def test_a_crs_proj_cannot_use_or_the_area_is_outside_of_is_refused(crs: str, why: str) -> None:
    """Found by an audit: these reached the last-resort handler (a ProjError from the
    transformer; an area projected to infinite or precision-less coordinates, then a Point or a
    LineString where a polygon was expected)."""
    from auvmission.errors import InputError

    with pytest.raises(InputError, match=why) as refused:
        Projection.for_area(_box(-8.76, 41.2), crs=crs)
    assert "environment variable" not in str(refused.value)  # PROJ's advice to switch its check off


@pytest.mark.parametrize("axis", ["wnu", "esu"])
def test_a_crs_with_mirrored_axes_is_refused_and_a_turned_one_taken(axis: str) -> None:
    """Found by an audit: with ``+axis=wnu`` a plan's transects asked at 30 degrees ran at -29.9
    degrees, and its start corner moved, without a word. Westing and southing together (a turn,
    as South Africa's Lo systems) and polar CRSs keep their sense of turning, and are taken."""
    from auvmission.errors import InputError

    area = _box(-8.76, 41.2)
    with pytest.raises(InputError, match="has mirrored axes at the area"):
        Projection.for_area(area, crs=f"+proj=tmerc +lat_0=41.2 +lon_0=-8.76 +axis={axis} +datum=WGS84")
    Projection.for_area(area, crs="+proj=tmerc +lat_0=41.2 +lon_0=-8.76 +axis=wsu +datum=WGS84")
    polar = _box(10.0, 85.99, 0.06)
    Projection.for_area(polar, crs="+proj=stere +lat_0=90 +lat_ts=86 +lon_0=0 +datum=WGS84")


def test_a_polar_area_is_planned_only_in_a_crs_named_for_it() -> None:
    from auvmission.errors import InputError

    area = _box(10.0, 85.99, 0.06)
    with pytest.raises(InputError, match=r"outside UTM .* in \[survey\] crs"):
        Projection.for_area(area)
    with pytest.raises(InputError, match=r"EPSG:3413 is off scale by 2.9%"):
        Projection.for_area(area, crs="EPSG:3413")
    polar = Projection.for_area(area, crs="+proj=stere +lat_0=90 +lat_ts=86 +lon_0=0 +datum=WGS84")
    assert polar.scale_error(area) < 1e-3


@pytest.mark.parametrize("lat", [85.99, -80.5, -89.0], ids=["north", "south", "near-the-south-pole"])
def test_a_polar_area_is_offered_a_crs_of_its_own_pole_that_plans_it(lat: float) -> None:
    """Found by an audit: a southern area was offered the north pole's stereographic CRS,
    which is off scale there; the CRS offered is the area's own pole's, true to scale at it."""
    import re

    from auvmission.errors import InputError

    area = _box(10.0, lat, 0.06)
    with pytest.raises(InputError) as refused:
        Projection.for_area(area)
    offered = re.search(r"'(\+proj=stere [^']+)'", str(refused.value))
    assert offered is not None and f"+lat_0={90 if lat > 0 else -90} " in offered.group(1)
    assert Projection.for_area(area, crs=offered.group(1)).scale_error(area) < 1e-4


@pytest.mark.parametrize("crs", ["+proj=nosuch +lat_0=1", 'PROJCS["x",\n  GEOGCS['])
def test_an_unknown_crs_is_said_on_one_line(crs: str) -> None:
    """Found by an audit: PROJ's reason and a WKT's own line breaks made the error several lines."""
    from auvmission.errors import InputError

    with pytest.raises(InputError, match="unknown CRS") as refused:
        Projection.from_crs(crs)
    assert "\n" not in str(refused.value)


@pytest.mark.parametrize("corner", ["sw", "se", "nw", "ne"])
@pytest.mark.parametrize(
    "crs",
    [
        "+proj=tmerc +lat_0=41.2 +lon_0=-8.76 +axis=wsu +datum=WGS84",  # westing and southing
        "+proj=stere +lat_0=90 +lat_ts=41 +lon_0=-98.76 +datum=WGS84",  # north a quarter turn right
    ],
)
def test_the_start_corner_is_the_compass_s_in_a_turned_crs(corner: str, crs: str) -> None:
    """Found by an audit: ``start_corner = "sw"`` was taken in the grid's axes, so a CRS with
    westing and southing started the plan at the north-east corner. The corner is the compass's
    now, as in UTM: the first waypoint is the one a plan in UTM starts at."""
    import dataclasses

    from auvmission.config import MissionConfig
    from auvmission.plan import initial_plan

    area = shapely.Polygon([(-8.770, 41.195), (-8.762, 41.195), (-8.762, 41.199), (-8.770, 41.199)])
    base = MissionConfig()
    survey = dataclasses.replace(base.survey, start_corner=corner, angle_deg=0.0)
    config = dataclasses.replace(base, survey=survey)
    utm = initial_plan(area, config)
    turned = initial_plan(area, dataclasses.replace(config, survey=dataclasses.replace(survey, crs=crs)))
    assert turned.north_quadrant != 0 and utm.north_quadrant == 0

    def first(plan) -> tuple[float, float]:  # type: ignore[no-untyped-def]
        lon, lat = plan.projection.to_lonlat(plan.pattern.path_xy[:1, 0], plan.pattern.path_xy[:1, 1])
        return float(lon[0]), float(lat[0])

    (lon_u, lat_u), (lon_t, lat_t) = first(utm), first(turned)
    south = lat_u < 41.197
    west = lon_u < -8.766
    assert south == corner.startswith("s") and west == corner.endswith("w")
    distance = Geod(ellps="WGS84").inv(lon_u, lat_u, lon_t, lat_t)[2]
    assert distance < 60.0, (first(utm), first(turned))  # the same corner (lines at another angle)


def test_the_true_area_does_not_depend_on_how_the_rings_are_wound() -> None:
    """Found by an audit: pyproj sums a polygon's rings' signed areas, so a hole wound as its
    outline was added (130,000 m2 for 110,000), and two parts wound apart cancelled out (0 m2)."""
    utm = Projection.from_crs("EPSG:32629")
    x, y = (v[0] for v in utm.to_xy([-8.76], [41.2]))
    outer = [(x, y), (x + 400, y), (x + 400, y + 300), (x, y + 300)]
    hole = [(x + 100, y + 100), (x + 200, y + 100), (x + 200, y + 200), (x + 100, y + 200)]
    areas = {
        round(utm.true_area_m2(shapely.Polygon(o, [h])), 3)
        for o in (outer, outer[::-1])
        for h in (hole, hole[::-1])
    }
    assert len(areas) == 1 and areas.pop() == pytest.approx(110_000, rel=2e-3)  # grid area within 0.2 %
    square = shapely.Polygon(outer)
    apart = shapely.MultiPolygon([square, shapely.Polygon([(a + 1000, b) for a, b in outer[::-1]])])
    assert utm.true_area_m2(apart) == pytest.approx(2 * utm.true_area_m2(square), rel=1e-6)
