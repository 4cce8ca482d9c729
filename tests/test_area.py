"""Survey areas: the four file types read the same polygon, holes stay no-go zones, bad polygons
are refused naming the file, an area across the antimeridian is made continuous."""

from __future__ import annotations

import itertools
import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import example, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point

from auvmission.area import area_from_rings, area_to_geojson, parse_area_geometry, read_area
from auvmission.errors import AuvMissionWarning, InputError

BOX = [(5.0, 43.0), (5.01, 43.0), (5.01, 43.01), (5.0, 43.01), (5.0, 43.0)]
HOLE = [(5.004, 43.004), (5.006, 43.004), (5.006, 43.006), (5.004, 43.006), (5.004, 43.004)]


def _files(tmp_path: Path) -> dict[str, Path]:
    ring = " ".join(f"{lon},{lat}" for lon, lat in BOX)
    texts = {
        "box.geojson": json.dumps({"type": "Polygon", "coordinates": [BOX]}),
        "box.wkt": "POLYGON ((" + ", ".join(f"{lon} {lat}" for lon, lat in BOX) + "))",
        "box.csv": "lat,lon\n" + "\n".join(f"{lat},{lon}" for lon, lat in BOX),
        "box.kml": (
            '<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Polygon><outerBoundaryIs>'
            f"<LinearRing><coordinates>{ring}</coordinates></LinearRing>"
            "</outerBoundaryIs></Polygon></Placemark></kml>"
        ),
    }
    out = {}
    for name, text in texts.items():
        (tmp_path / name).write_text(text)
        out[name] = tmp_path / name
    return out


def test_the_four_formats_read_the_same_polygon(tmp_path: Path) -> None:
    areas = {name: read_area(path) for name, path in _files(tmp_path).items()}
    reference = shapely.Polygon(BOX)
    for name, area in areas.items():
        assert area.geom_type == "Polygon", name
        assert area.symmetric_difference(reference).area < 1e-15, name


def test_holes_are_kept_and_round_trip_through_geojson() -> None:
    area = area_from_rings([(BOX, [HOLE])])
    assert len(area.interiors) == 1
    assert parse_area_geometry(area_to_geojson(area)).equals(area)


@pytest.mark.parametrize(
    ("rings", "match"),
    [
        (
            [([(5.0, 43.0), (5.01, 43.01), (5.01, 43.0), (5.0, 43.01), (5.0, 43.0)], [])],
            "the polygon intersects itself near lon 5.005000, lat 43.005000$",
        ),
        ([([(5.0, 43.0), (5.01, 43.0), (5.0, 43.0)], [])], "at least 3 distinct vertices, got 2"),
        ([([(5.0, 95.0), (5.01, 95.0), (5.01, 95.01), (5.0, 95.0)], [])], "(?i)latitude"),
    ],
    ids=["bow-tie", "two-points", "latitude-95"],
)
def test_bad_polygons_are_refused(rings, match: str) -> None:
    with pytest.raises(InputError, match=match):
        area_from_rings(rings)


def test_unknown_suffix_and_missing_file(tmp_path: Path) -> None:
    (tmp_path / "a.shp").write_text("x")
    with pytest.raises(InputError, match=r"unknown type \.shp"):
        read_area(tmp_path / "a.shp")
    with pytest.raises(InputError):
        read_area(tmp_path / "absent.geojson")


def test_an_area_across_the_antimeridian_is_continuous() -> None:
    ring = [
        (179.997, -17.002),
        (-179.999, -17.002),
        (-179.999, -16.998),
        (179.997, -16.998),
        (179.997, -17.002),
    ]
    area = area_from_rings([(ring, [])])
    west, _, east, _ = area.bounds
    assert west == pytest.approx(179.997) and east == pytest.approx(180.001)  # past 180, in one piece
    assert area.geom_type == "Polygon"


SQUARE = [[-8.76, 41.20], [-8.75, 41.20], [-8.75, 41.21], [-8.76, 41.21], [-8.76, 41.20]]
NEXT_SQUARE = [[-8.75, 41.20], [-8.74, 41.20], [-8.74, 41.21], [-8.75, 41.21], [-8.75, 41.20]]


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        (
            "a.geojson",
            '{"type": "Polygon", "coordinates": [[[' + "1" * 5000 + ", 0]]]}",
            "has more than 4,300 digits",
        ),
        (
            "a.geojson",
            json.dumps({"type": "MultiPolygon", "coordinates": [[SQUARE], [NEXT_SQUARE]]}),
            "its polygons overlap or share an edge .*: join them into one polygon",
        ),
        ("a.wkt", "POLYGONN ((0 0, 1 0, 1 1, 0 0))", "MULTIPOLYGON: Unknown type: 'POLYGONN'"),
        (  # found by an audit: said "the polygon intersects itself"
            "a.wkt",
            "POLYGON ((-8.70 41.20, -8.69 41.21, -8.68 41.22, -8.70 41.20))",
            "the polygon has no area \\(its vertices lie on one line\\)$",
        ),
        (  # found by an audit: GEOS's "Points of LinearRing do not form a closed linestring"
            "a.wkt",
            "POLYGON ((-8.70 41.20, -8.69 41.20, -8.69 41.21, -8.70 41.21))",
            "a ring does not end where it starts \\(a WKT ring repeats its first point last\\)$",
        ),
        # found by an audit: a numerical warning of ours first, or the open-ring message
        (
            "a.wkt",
            "POLYGON ((-8.7 41.2, -8.69 nan, -8.69 41.21, -8.7 41.2))",
            "WKT coordinate 'nan' is not a",
        ),
        (
            "a.wkt",
            "POLYGON ((-8.7 41.2e99999, -8.69 41.2, -8.69 41.21, -8.7 41.2e99999))",
            "WKT coordinate '41.2e99999' is not a finite number",
        ),
        (
            "a.csv",
            "lat,lon\n1e400,-8.6\n41.2,-8.59\n41.21,-8.59\n",
            "line 2: latitude and longitude must be fin",
        ),
        (
            "a.csv",
            "lat,lon,lat\n41.2,-8.6,41.3\n41.2,-8.59,41.3\n41.21,-8.59,41.3\n",
            "latitude in columns 1, 3",
        ),
        (
            "a.csv",
            "lat;lon\n41.2;-8.6\n41.2;-8.59\n41.21;-8.59\n",
            r"found 1 column\(s\) \(parted by semicolons: the columns must be parted by commas\)$",
        ),
    ],
    ids=[
        "5000-digits",
        "shared-edge",
        "wkt-unknown-type",
        "collinear",
        "wkt-open-ring",
        "wkt-nan",
        "wkt-overflow",
        "csv-overflow",
        "csv-two-latitudes",
        "csv-semicolons",
    ],
)
def test_area_errors_are_in_the_readers_words(name: str, text: str, message: str, tmp_path: Path) -> None:
    """Found by an audit: Python's and GEOS's words (set_int_max_str_digits, ParseException) and
    "the polygon intersects itself" for two boxes that share an edge."""
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError, match=message) as caught:
        read_area(path)
    assert "Exception" not in str(caught.value) and "sys." not in str(caught.value)


OUTLINE = [[-8.80, 41.24], [-8.78, 41.24], [-8.78, 41.26], [-8.80, 41.26], [-8.80, 41.24]]


@pytest.mark.parametrize(
    ("rings", "message"),
    [
        (
            [OUTLINE, [[-8.77, 41.25], [-8.765, 41.25], [-8.765, 41.255], [-8.77, 41.25]]],
            "not valid: a hole \\(no-go zone\\) lies outside the area's outline "
            "near lon -8.770000, lat 41.250000$",
        ),
        (
            [OUTLINE, [[-8.785, 41.25], [-8.775, 41.25], [-8.775, 41.255], [-8.785, 41.25]]],
            "a hole \\(no-go zone\\) crosses the area's outline or runs along it "
            "near lon -8.780000, lat 41.250000$",
        ),
        (
            [OUTLINE, [[-8.79, 41.25], [-8.78, 41.25], [-8.78, 41.255], [-8.79, 41.25]]],
            "a hole \\(no-go zone\\) crosses the area's outline or runs along it "
            "near lon -8.780000, lat 41.250000$",
        ),
        (
            [
                OUTLINE,
                [[-8.795, 41.245], [-8.785, 41.245], [-8.785, 41.255], [-8.795, 41.255], [-8.795, 41.245]],
                [[-8.792, 41.248], [-8.788, 41.248], [-8.788, 41.252], [-8.792, 41.248]],
            ],
            "not valid: a hole lies inside another hole near lon -8.792000, lat 41.248000$",
        ),
        (
            [[[-8.80, 41.24], [-8.78, 41.26], [-8.78, 41.24], [-8.80, 41.26], [-8.80, 41.24]]],
            "the polygon intersects itself near lon -8.790000, lat 41.250000$",
        ),
        (
            [OUTLINE, *[[[-8.79, 41.245], [-8.785, 41.245], [-8.785, 41.25], [-8.79, 41.245]]] * 2],
            "a hole \\(no-go zone\\) is given twice near lon",
        ),
        (
            [
                OUTLINE,
                [[-8.79, 41.245], [-8.785, 41.245], [-8.785, 41.25], [-8.79, 41.25], [-8.79, 41.245]],
                [[-8.785, 41.245], [-8.782, 41.245], [-8.782, 41.25], [-8.785, 41.25], [-8.785, 41.245]],
            ],
            "two holes \\(no-go zones\\) overlap or share an edge near lon .*: join them into one hole$",
        ),
    ],
    ids=[
        "hole-outside",
        "hole-crossing",
        "hole-along-outline",
        "nested-holes",
        "bow-tie",
        "hole-twice",
        "holes-sharing-an-edge",
    ],
)
def test_an_invalid_polygon_is_said_in_words_with_where(rings: list, message: str, tmp_path: Path) -> None:
    """Found by an audit: GEOS's own words ("Hole lies outside shell[-8.77 41.25]"), and a hole
    across the outline said to be the polygon intersecting itself."""
    path = tmp_path / "a.geojson"
    path.write_text(json.dumps({"type": "Polygon", "coordinates": rings}))
    with pytest.raises(InputError, match=message) as caught:
        read_area(path)
    assert "[" not in str(caught.value)


def test_a_hole_touching_the_outline_at_one_point_is_a_valid_no_go_zone(tmp_path: Path) -> None:
    """A hole that meets the outline at one vertex is a valid polygon (OGC), unlike one along an
    edge: it is read, and its inside is no part of the area."""
    hole = [[-8.79, 41.25], [-8.78, 41.25], [-8.785, 41.255], [-8.79, 41.25]]
    path = tmp_path / "a.geojson"
    path.write_text(json.dumps({"type": "Polygon", "coordinates": [OUTLINE, hole]}))
    area = read_area(path)
    assert len(area.interiors) == 1
    assert not area.contains(Point(-8.785, 41.252)) and area.contains(Point(-8.795, 41.252))


def test_a_geojson_area_in_another_crs_is_refused_not_read_as_degrees(tmp_path: Path) -> None:
    """A GeoJSON 2008 crs member naming UTM coordinates; the WGS 84 names are read as before."""
    ring = [[-8.76, 41.20], [-8.75, 41.20], [-8.75, 41.21], [-8.76, 41.21], [-8.76, 41.20]]
    path = tmp_path / "a.geojson"
    for name, ok in (("EPSG:32629", False), ("urn:ogc:def:crs:OGC:1.3:CRS84", True), ("EPSG:4326", True)):
        doc = {
            "type": "Polygon",
            "coordinates": [ring],
            "crs": {"type": "name", "properties": {"name": name}},
        }
        path.write_text(json.dumps(doc))
        if ok:
            assert read_area(path).area > 0
        else:
            with pytest.raises(InputError, match="its crs member names 'EPSG:32629'"):
                read_area(path)
    # found by an audit: a crs given as a plain string, or a link, "names 'None'"
    for crs in ("EPSG:4326", {"type": "link", "properties": {"href": "http://example.com/crs"}}):
        path.write_text(json.dumps({"type": "Polygon", "coordinates": [ring], "crs": crs}))
        with pytest.raises(InputError, match="its crs member names no coordinate system by name"):
            read_area(path)


HOLE_2 = [(5.001, 43.001), (5.002, 43.001), (5.002, 43.002), (5.001, 43.002), (5.001, 43.001)]


def _kml(polygon: str) -> str:
    return f'<kml xmlns="http://www.opengis.net/kml/2.2"><Document><Placemark>{polygon}</Placemark></Document></kml>'


def _ring(points: list[tuple[float, float]]) -> str:
    return (
        "<LinearRing><coordinates>"
        + " ".join(f"{x},{y},0" for x, y in points)
        + "</coordinates></LinearRing>"
    )


@pytest.mark.parametrize("one_boundary", [True, False], ids=["holes-in-one-innerBoundaryIs", "one-each"])
def test_every_kml_hole_is_kept(tmp_path: Path, one_boundary: bool) -> None:
    """Found by an audit: holes written into one innerBoundaryIs (as simplekml writes them) lost all
    but the first, without a word, and the plan's lines crossed the island."""
    inner = [f"<innerBoundaryIs>{_ring(h)}</innerBoundaryIs>" for h in (HOLE, HOLE_2)]
    holes = (
        f"<innerBoundaryIs>{_ring(HOLE)}{_ring(HOLE_2)}</innerBoundaryIs>" if one_boundary else "".join(inner)
    )
    path = tmp_path / "islands.kml"
    path.write_text(_kml(f"<Polygon><outerBoundaryIs>{_ring(BOX)}</outerBoundaryIs>{holes}</Polygon>"))
    area = read_area(path)
    assert area.symmetric_difference(shapely.Polygon(BOX, [HOLE, HOLE_2])).area < 1e-15


def test_a_kml_polygon_with_two_outer_boundaries_is_refused(tmp_path: Path) -> None:
    """The second outer boundary replaced the first without a word."""
    path = tmp_path / "two.kml"
    outer = f"<outerBoundaryIs>{_ring(BOX)}</outerBoundaryIs><outerBoundaryIs>{_ring(HOLE)}</outerBoundaryIs>"
    path.write_text(_kml(f"<Polygon>{outer}</Polygon>"))
    with pytest.raises(InputError, match="KML Polygon 1 has 2 outer boundaries"):
        read_area(path)


def test_a_kml_tours_update_of_a_polygon_is_not_an_area(tmp_path: Path) -> None:
    """A gx:Tour's Update changes a polygon defined elsewhere (its style): it is no polygon of the
    area (OGC KML 2.2, 10.8), and was refused as one with 0 vertices."""
    update = (
        '<Update><targetHref/><Change><Polygon targetId="p1"><extrude>1</extrude></Polygon></Change></Update>'
    )
    path = tmp_path / "tour.kml"
    path.write_text(
        _kml(f'<Polygon id="p1"><outerBoundaryIs>{_ring(BOX)}</outerBoundaryIs></Polygon>').replace(
            "</Document>", f"<Folder>{update}</Folder></Document>"
        )
    )
    assert read_area(path).symmetric_difference(shapely.Polygon(BOX)).area < 1e-15


def test_a_csv_without_a_header_says_it_reads_lat_lon(tmp_path: Path) -> None:
    """Found by an audit: lon,lat rows without a header off Portugal (both valid latitudes) were
    planned off Somalia without a word; a header says which order the columns are in."""
    path = tmp_path / "area.csv"
    path.write_text("\n".join(f"{lat},{lon}" for lon, lat in BOX))
    with pytest.warns(AuvMissionWarning, match="no header line: its columns are read as lat,lon"):
        area = read_area(path)
    assert area.symmetric_difference(shapely.Polygon(BOX)).area < 1e-15
    path.write_text("lon,lat\n" + "\n".join(f"{lon},{lat}" for lon, lat in BOX))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert read_area(path).symmetric_difference(shapely.Polygon(BOX)).area < 1e-15


def test_a_csv_with_mac_line_ends_reads_and_a_huge_cell_is_one_line(tmp_path: Path) -> None:
    """Found by an audit: a CSV whose lines end in a lone \\r (classic Mac), and one with a cell
    past the csv module's 131,072 characters, reached the last-resort handler as csv.Error."""
    path = tmp_path / "area.csv"
    path.write_bytes(("lon,lat\r" + "\r".join(f"{lon},{lat}" for lon, lat in BOX) + "\r").encode())
    assert read_area(path).symmetric_difference(shapely.Polygon(BOX)).area < 1e-15
    path.write_text(
        "lon,lat\n" + "\n".join(f"{lon},{lat}" for lon, lat in BOX) + "\n" + "x" * 200_000 + ",1\n"
    )
    with pytest.raises(InputError, match=r"line 7: not a CSV row \(field larger than field limit"):
        read_area(path)


def test_a_kml_of_more_elements_than_an_area_needs_is_refused_before_it_is_parsed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: a 57 MB KML of 15 M empty elements took 1.7 GB to parse; the tags are
    counted on the raw text first (here with the limit lowered to 50)."""
    import auvmission.area

    monkeypatch.setattr(auvmission.area, "MAX_KML_ELEMENTS", 50)
    path = tmp_path / "area.kml"
    polygon = f'<Polygon id="p1"><outerBoundaryIs>{_ring(BOX)}</outerBoundaryIs></Polygon>'
    path.write_text(_kml(polygon))
    assert read_area(path).symmetric_difference(shapely.Polygon(BOX)).area < 1e-15
    path.write_text(_kml(polygon).replace("</Document>", "<a/>" * 60 + "</Document>"))
    with pytest.raises(InputError, match=r"holds about \d+ XML tags, more than the limit of 50 elements"):
        read_area(path)


def test_a_csv_whose_columns_look_swapped_says_what_a_csv_takes(tmp_path: Path) -> None:
    """The hint spoke of GeoJSON, KML and WKT (lon,lat) for a CSV, which takes lat,lon."""
    path = tmp_path / "area.csv"
    path.write_text("lat,lon\n-98.76,41.20\n-98.75,41.20\n-98.75,41.21\n")
    with pytest.raises(InputError, match=r"line 2: latitude -98.76 .* swapped: its header says"):
        read_area(path)


def test_postgis_ewkt_in_wgs84_is_read_and_another_srid_is_refused(tmp_path: Path) -> None:
    """ST_AsEWKT writes ``SRID=4326;POLYGON(...)``: read as its WKT; another SRID is named."""
    wkt = "POLYGON ((" + ", ".join(f"{lon} {lat}" for lon, lat in BOX) + "))"
    path = tmp_path / "area.wkt"
    path.write_text(f"SRID=4326;{wkt}\n")
    assert read_area(path).symmetric_difference(shapely.Polygon(BOX)).area < 1e-15
    path.write_text(f"SRID=3857;{wkt}\n")
    with pytest.raises(InputError, match="SRID=3857; an area is WGS 84 lon/lat"):
        read_area(path)
    path.write_text(f"SRID={'9' * 5000};{wkt}\n")  # found by an audit: past int()'s digit limit, a crash
    with pytest.raises(InputError, match=r"SRID=999999999999\.\.\.; an area is WGS 84"):
        read_area(path)


# --- the vertex limit, counted on the raw text before parsing -----------------------------------

#: The vertex limit in these tests (``MAX_AREA_VERTICES`` patched): small files, the same checks.
LIMIT = 60


def _circle(n: int) -> list[tuple[float, float]]:
    """n vertices of a closed ring (the last repeats the first) round a point off Marseille."""
    t = np.linspace(0.0, 2.0 * np.pi, n)
    t[-1] = 0.0
    return [(5.0 + 0.005 * float(np.cos(a)), 43.0 + 0.005 * float(np.sin(a))) for a in t]


def _area_text(suffix: str, n: int) -> str:
    """An area file of n vertices (as ``area_from_rings`` counts them) in one format."""
    ring = _circle(n)
    if suffix == ".geojson":
        return json.dumps(
            {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [ring]}}
        )
    if suffix == ".wkt":
        return "POLYGON ((" + ", ".join(f"{lon} {lat}" for lon, lat in ring) + "))"
    if suffix == ".csv":
        return (
            "lat,lon\n"
            + "\n".join(f"{lat},{lon}" for lon, lat in ring[:-1])
            + f"\n{ring[0][1]},{ring[0][0]}\n"
        )
    tuples = " ".join(f"{lon},{lat},0" for lon, lat in ring)  # lon,lat,alt: two commas a vertex
    return (
        '<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><!-- a comment --><Polygon>'
        f"<outerBoundaryIs><LinearRing><coordinates>\n{tuples}\n</coordinates></LinearRing>"
        "</outerBoundaryIs></Polygon></Placemark></kml>"
    )


_PARSERS = {
    ".geojson": "_rings_from_geojson",
    ".wkt": "_rings_from_wkt",
    ".csv": "_ring_from_csv",
    ".kml": "_rings_from_kml",
}


@pytest.mark.parametrize("suffix", list(_PARSERS), ids=lambda s: s[1:])
def test_a_file_past_the_vertex_limit_is_refused_before_it_is_parsed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, suffix: str
) -> None:
    """One vertex over the limit: refused on the raw text ("at least"), the reader never called
    (a 60 MB file took gigabytes and half a minute to parse before its count was checked)."""
    import auvmission.area

    monkeypatch.setattr(auvmission.area, "MAX_AREA_VERTICES", LIMIT)
    path = tmp_path / f"area{suffix}"
    path.write_text(_area_text(suffix, LIMIT + 1))

    def never(*args: object) -> None:
        raise AssertionError("the file was parsed")

    monkeypatch.setattr(auvmission.area, _PARSERS[suffix], never)
    with pytest.raises(
        InputError, match=rf"has at least {LIMIT + 1} vertices, more than the limit of {LIMIT}:"
    ):
        read_area(path)


@pytest.mark.parametrize("suffix", list(_PARSERS), ids=lambda s: s[1:])
def test_a_file_at_the_vertex_limit_is_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, suffix: str
) -> None:
    import auvmission.area

    monkeypatch.setattr(auvmission.area, "MAX_AREA_VERTICES", LIMIT)
    path = tmp_path / f"area{suffix}"
    path.write_text(_area_text(suffix, LIMIT))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AuvMissionWarning)
        area = read_area(path)
    assert len(area.exterior.coords) == LIMIT


@settings(max_examples=300, deadline=None)
@example([[179.99999999999997, 0.0], [-1.0, 0.0]])  # rounding errors at 180 (found by CI)
@example([[0.0, 0.0], [179.99999999999997, 0.0], [-1.0, 0.0]])
@example([[1.0, 0.0], [-179.99999999999997, 0.0], [0.0, 0.0]])
@example([[-152.8952588279629, 0.0], [180.0, 0.0], [0.0, 0.0]])
@given(
    st.lists(st.tuples(st.floats(-180.0, 180.0), st.floats(-80.0, 80.0)), min_size=2, max_size=12).map(
        lambda pts: [[x, y] for x, y in pts]
    )
)
def test_a_line_across_the_antimeridian_is_cut_there(coordinates: list[list[float]]) -> None:
    """A line whose steps of more than 180 degrees of longitude go the short way round is cut at
    180 (RFC 7946; found by an audit: a plan's path jumped from 179.9999 to -179.9997): every
    longitude in [-180, 180], no part steps across, the parts meet at +-180 at one latitude, and
    the line's points are all there, in order; a line that never steps so is as it was."""
    from auvmission.area import line_to_geojson

    geometry = line_to_geojson(coordinates)
    lon = np.array([c[0] for c in coordinates])
    if not (np.abs(np.diff(lon)) > 180.0).any():
        assert geometry == {"type": "LineString", "coordinates": coordinates}
        return
    assert geometry["type"] == "MultiLineString"
    parts = geometry["coordinates"]
    for part in parts:
        assert len(part) >= 2 and all(-180.0 <= x <= 180.0 for x, _ in part)
        assert all(abs(b[0] - a[0]) <= 180.0 + 1e-9 for a, b in itertools.pairwise(part))  # 180: either way
    for before, after in itertools.pairwise(parts):
        assert abs(before[-1][0]) == 180.0 and after[0][0] == -before[-1][0]
        assert after[0][1] == pytest.approx(before[-1][1], abs=1e-9)

    def same(p: list[float], c: list[float]) -> bool:  # one place: longitudes 360 degrees apart
        dx = (p[0] - c[0] + 180.0) % 360.0 - 180.0
        return abs(dx) < 1e-7 and abs(p[1] - c[1]) < 1e-9

    out = [p for part in parts for p in part]
    at = 0
    for c in coordinates:  # each point of the line, in order, among the parts' points
        while at < len(out) and not same(out[at], c):
            at += 1
        assert at < len(out), (c, parts)
