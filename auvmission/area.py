"""Survey areas: reading GeoJSON, KML, WKT and CSV polygons in longitude/latitude and checking them.

An area is a shapely ``Polygon`` or ``MultiPolygon`` in (lon, lat) degrees; interior rings are
no-go zones (islands, wrecks, exclusion areas). An area that crosses the antimeridian, given in
any of its three usual forms (a plain polygon whose longitudes jump from 180 to -180, the RFC 7946
MultiPolygon split at 180, or a polygon shifted past 180), is made continuous: its longitudes run
past 180 (up to 360), so that it projects in one piece.
"""

from __future__ import annotations

import itertools
import math
import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon, shape
from shapely.validation import explain_validity

from auvmission import precount
from auvmission.errors import AuvMissionWarning, InputError
from auvmission.inputs import check_path, load_json, read_csv_rows, read_text
from auvmission.limits import MAX_AREA_EXTENT_M, MAX_AREA_VERTICES, MAX_KML_ELEMENTS

__all__ = [
    "AREA_SUFFIXES",
    "LONLAT_CRS_NAMES",
    "METRES_PER_DEGREE",
    "Area",
    "area_from_rings",
    "area_to_geojson",
    "checked_area",
    "kept_clear",
    "line_to_geojson",
    "parse_area_geometry",
    "read_area",
    "zones_at_the_edge",
]

Area: TypeAlias = Polygon | MultiPolygon

AREA_SUFFIXES = (".geojson", ".json", ".kml", ".wkt", ".csv", ".txt")
#: Metres per degree of latitude (mean), for the extent check.
METRES_PER_DEGREE = 111_195.0


def read_area(path: str | Path) -> Area:
    """Read and check a survey area file, choosing the reader by the file's suffix.

    Parameters
    ----------
    path
        A ``.geojson``/``.json``, ``.kml``, ``.wkt`` or ``.csv``/``.txt`` file of a polygon in
        longitude/latitude (interior rings are no-go zones).

    Returns
    -------
    Area
        The checked shapely polygon (or multipolygon) in (lon, lat) degrees.

    Raises
    ------
    InputError
        When the file cannot be read or holds no valid polygon; the message names the problem.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "box.wkt"
    >>> _ = path.write_text("POLYGON ((5 43, 5.01 43, 5.01 43.01, 5 43.01, 5 43))")
    >>> area = read_area(path)
    >>> area.geom_type, area.bounds
    ('Polygon', (5.0, 43.0, 5.01, 43.01))
    """
    path = check_path(path, what="area file")
    suffix = path.suffix.lower()
    if suffix not in AREA_SUFFIXES:
        raise InputError(
            f"area file {path} has an unknown type {suffix or '(none)'}: "
            f"use one of {', '.join(AREA_SUFFIXES)}"
        )
    text = read_text(path, what="area file")
    _check_vertices_before_parsing(text, suffix, path)
    if suffix in (".geojson", ".json"):
        rings = _rings_from_geojson(text, path)
    elif suffix == ".kml":
        rings = _rings_from_kml(text, path)
    elif suffix == ".wkt":
        rings = _rings_from_wkt(text, path)
    else:
        rings = [(_ring_from_csv(text, path), [])]
    return area_from_rings(rings, source=str(path))


def _check_vertices_before_parsing(text: str, suffix: str, path: Path) -> None:
    """Refuse a file whose raw text already shows more than ``MAX_AREA_VERTICES`` vertices (a
    lower bound: :mod:`auvmission.precount`), before parsing it costs gigabytes."""
    stop = MAX_AREA_VERTICES + 1
    if suffix in (".geojson", ".json"):
        least = precount.geojson_vertices(text, stop)
    elif suffix == ".kml":
        least = precount.kml_vertices(text, stop)
    elif suffix == ".wkt":
        least = precount.wkt_vertices(text)
    else:
        least = precount.csv_rows(text, stop)
    if least > MAX_AREA_VERTICES:
        raise InputError(
            f"{path} has at least {least:,} vertices, more than the limit of {MAX_AREA_VERTICES:,}: "
            "simplify the polygon (a vertex every few metres is plenty)"
        )


def area_from_rings(
    rings: list[tuple[list[tuple[float, float]], list[list[tuple[float, float]]]]],
    *,
    source: str = "area",
) -> Area:
    """Build a checked area from (exterior, holes) rings of (lon, lat) vertices.

    Raises
    ------
    InputError
        When a ring has fewer than 3 vertices or a non-finite or out-of-range coordinate, the
        polygon is invalid, or the area passes ``MAX_AREA_VERTICES`` or ``MAX_AREA_EXTENT_M``.
    """
    if not rings:
        raise InputError(f"{source} holds no polygon")
    vertices = sum(len(exterior) + sum(len(h) for h in holes) for exterior, holes in rings)
    if vertices > MAX_AREA_VERTICES:
        raise InputError(
            f"{source} has {vertices:,} vertices, more than the limit of {MAX_AREA_VERTICES:,}: "
            "simplify the polygon (a vertex every few metres is plenty)"
        )
    polygons = []
    for exterior, holes in rings:
        for ring in [exterior, *holes]:
            _check_ring(ring, source)
        polygons.append(Polygon(exterior, holes))
    polygons, crossed = _across_antimeridian(polygons)
    area: Area = polygons[0] if len(polygons) == 1 else MultiPolygon(polygons)
    if crossed and len(polygons) > 1:
        merged = shapely.union_all(polygons)  # the halves of an RFC 7946 split join at 180
        if merged.geom_type in ("Polygon", "MultiPolygon") and merged.is_valid:
            area = merged
    if all(Polygon(p.exterior).convex_hull.area <= 0 for p in polygons):
        # before validity: a ring whose vertices lie on one line is also "self-intersecting"
        raise InputError(f"{source}: the polygon has no area (its vertices lie on one line)")
    if not area.is_valid:
        reason = explain_validity(area)
        where = _where(reason)
        if len(polygons) > 1 and all(p.is_valid for p in polygons):
            raise InputError(
                f"{source}: its polygons overlap or share an edge{where}: join them into one polygon"
            )
        if "Self-intersection" in reason:
            outline_crossed = [
                p for p in polygons if any(Polygon(r).intersects(p.exterior) for r in p.interiors)
            ]
            if outline_crossed and all(Polygon(p.exterior).is_valid for p in polygons):
                raise InputError(
                    f"{source}: a hole (no-go zone) crosses the area's outline or runs along it{where}"
                )
            # found by an audit: a hole given twice, or two holes sharing an edge, were said to be
            # the polygon intersecting itself
            for p in polygons:
                zones = [Polygon(r) for r in p.interiors]
                if not all(z.is_valid for z in zones):
                    continue
                for i, a in enumerate(zones):
                    for b in zones[i + 1 :]:
                        if a.equals(b):
                            raise InputError(f"{source}: a hole (no-go zone) is given twice{where}")
                        if a.intersection(b).length > 0 or a.intersection(b).area > 0:
                            raise InputError(
                                f"{source}: two holes (no-go zones) overlap or share an edge{where}: "
                                "join them into one hole"
                            )
            raise InputError(f"{source}: the polygon intersects itself{where}")
        for words, plain in _INVALID_WORDS.items():
            if reason.startswith(words):
                raise InputError(f"{source}: the polygon is not valid: {plain}{where}")
        raise InputError(f"{source}: the polygon is not valid ({reason})")
    if area.area <= 0:
        raise InputError(f"{source}: the polygon has no area")
    _check_geography(area, source)
    return area


def checked_area(area: Any, *, source: str = "area") -> Area:
    """An area a script made itself (a shapely Polygon or MultiPolygon in (lon, lat) degrees)
    checked as :func:`read_area` checks a file's: the same :class:`InputError` for an empty,
    invalid or out-of-range polygon, and for anything that is not a polygon.

    >>> checked_area(Polygon([(0, 0), (1, 1), (1, 0), (0, 1)]))
    Traceback (most recent call last):
    ...
    auvmission.errors.InputError: area: the polygon intersects itself near lon 0.500000, lat 0.500000
    """
    if not isinstance(area, Polygon | MultiPolygon):
        raise InputError(
            f"{source} must be a shapely Polygon or MultiPolygon in (lon, lat) degrees "
            f"(read_area reads one from a file), not a {type(area).__name__}"
        )
    if area.is_empty:
        raise InputError(f"{source}: the area has no coordinates")
    polygons = [area] if isinstance(area, Polygon) else list(area.geoms)
    if any(p.is_empty for p in polygons):
        raise InputError(f"{source}: a polygon of the area has no coordinates")

    def flat(coords: Any) -> list[tuple[float, float]]:  # a Z (or M) value is not the area's
        return [(float(c[0]), float(c[1])) for c in coords]

    return area_from_rings(
        [(flat(p.exterior.coords), [flat(r.coords) for r in p.interiors]) for p in polygons],
        source=source,
    )


#: GEOS's reasons for an invalid polygon (:func:`shapely.validation.explain_validity`), in words.
_INVALID_WORDS = {
    "Hole lies outside shell": "a hole (no-go zone) lies outside the area's outline",
    "Nested holes": "a hole lies inside another hole",
    "Holes are nested": "a hole lies inside another hole",
    "Interior is disconnected": "its holes cut the area into parts",
    "Nested shells": "one outline lies inside another",
    "Duplicate Rings": "a ring is given twice",
}


def _where(reason: str) -> str:
    """Where GEOS found the fault (its ``[x y]``), as ``" near lon X, lat Y"`` ('' if none)."""
    found = re.search(r"\[(\S+) (\S+)\]", reason)
    if not found:
        return ""
    try:
        lon, lat = float(found.group(1)), float(found.group(2))
    except ValueError:
        return ""
    return f" near lon {((lon + 180.0) % 360.0) - 180.0:.6f}, lat {lat:.6f}"


def _check_ring(ring: list[tuple[float, float]], source: str) -> None:
    distinct = list(dict.fromkeys(ring))
    if len(distinct) < 3:
        raise InputError(f"{source}: a polygon needs at least 3 distinct vertices, got {len(distinct)}")
    for lon, lat in ring:
        if not (math.isfinite(lon) and math.isfinite(lat)):
            raise InputError(f"{source}: a vertex has a non-finite coordinate")
        if abs(lat) > 1000.0 or abs(lon) > 1000.0:
            raise InputError(
                f"{source}: a vertex at ({lon:g}, {lat:g}) looks like projected metres: an area is "
                "given in (lon, lat) degrees"
            )
        if not -90.0 <= lat <= 90.0:
            hint = (
                " (the coordinates look like lat,lon swapped: GeoJSON, KML and WKT take lon,lat)"
                if -90.0 <= lon <= 90.0
                else ""
            )
            raise InputError(f"{source}: latitude {lat} is outside [-90, 90]{hint}")
        if not -360.0 <= lon <= 360.0:
            raise InputError(f"{source}: longitude {lon} is outside [-180, 180] (or [-360, 360] shifted)")


def _unwrap_ring(ring: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """A ring whose longitudes jump by more than 180 degrees between vertices (it crosses the
    antimeridian) made continuous by steps of 360."""
    out = [ring[0]]
    for lon, lat in ring[1:]:
        prev = out[-1][0]
        lon += 360.0 * round((prev - lon) / 360.0)
        out.append((lon, lat))
    return out


def _shift(polygon: Polygon, degrees: float) -> Polygon:
    return shapely.transform(polygon, lambda c: c + np.array([degrees, 0.0]))  # type: ignore[no-any-return]


def _across_antimeridian(polygons: list[Polygon]) -> tuple[list[Polygon], bool]:
    """Polygons of an area crossing 180 degrees made continuous (longitudes past 180); whether
    the area crosses it."""
    out = []
    for poly in polygons:
        ext = list(poly.exterior.coords)
        if any(abs(b[0] - a[0]) > 180.0 for a, b in itertools.pairwise(ext)):
            shell = _unwrap_ring(ext)
            holes = [_unwrap_ring(list(r.coords)) for r in poly.interiors]
            # each hole on the same side of 180 as the shell
            holes = [[(x + 360.0 * round((shell[0][0] - h[0][0]) / 360.0), y) for x, y in h] for h in holes]
            poly = Polygon(shell, holes)
        out.append(poly)
    bounds = [p.bounds for p in out]
    if max(b[2] for b in bounds) - min(b[0] for b in bounds) > 180.0:
        out = [_shift(p, 360.0) if p.centroid.x < 0.0 else p for p in out]  # RFC 7946 halves
    lo = min(p.bounds[0] for p in out)
    if lo < -180.0:  # shifted west past -180: the same area east of 180
        out = [_shift(p, 360.0) for p in out]
    elif lo >= 180.0:  # wholly beyond 180: back into [-180, 180]
        out = [_shift(p, -360.0) for p in out]
    crossed = any(p.bounds[2] > 180.0 or p.bounds[0] < -180.0 for p in out)
    return out, crossed


def _check_geography(area: Area, source: str) -> None:
    min_lon, min_lat, max_lon, max_lat = area.bounds
    if max_lon - min_lon > 180.0:
        raise InputError(
            f"{source}: the area spans {max_lon - min_lon:.1f} degrees of longitude; a survey area "
            "must span less than 180 degrees"
        )
    # the widest east-west extent is at the latitude nearest the equator
    mid_lat = math.radians(min(abs(min_lat), abs(max_lat)) if min_lat * max_lat > 0 else 0.0)
    north_m = (max_lat - min_lat) * METRES_PER_DEGREE
    east_m = (max_lon - min_lon) * METRES_PER_DEGREE * math.cos(mid_lat)
    extent_m = max(north_m, east_m)
    if extent_m > MAX_AREA_EXTENT_M:
        raise InputError(
            f"{source}: the area extends about {extent_m / 1000:.0f} km, more than the limit of "
            f"{MAX_AREA_EXTENT_M / 1000:.0f} km for one plan (one projection, planned as one survey or "
            "one campaign of sorties): split the area and plan each part"
        )


def _members(obj: dict[str, Any], key: str, path: Path) -> list[Any]:
    """The list under ``key`` of a GeoJSON object (absent or null: empty)."""
    value = obj.get(key)
    if value is None:
        return []
    if not isinstance(value, list):
        raise InputError(f"area file {path}: {obj['type']} {key!r} must be a list, not {value!r:.40}")
    return value


def _vertex(point: Any, path: Path) -> tuple[float, float]:
    """(lon, lat) of a GeoJSON position: a list of 2 or 3 numbers (a third, the height, ignored)."""
    if (
        not isinstance(point, list)
        or not 2 <= len(point) <= 4
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in point)
    ):
        raise InputError(f"area file {path}: a vertex is not [lon, lat], it is {point!r:.60}")
    try:
        return float(point[0]), float(point[1])
    except OverflowError:
        raise InputError(f"area file {path}: a vertex has a coordinate too large for a number") from None


#: The names a GeoJSON ``crs`` member (GeoJSON 2008; RFC 7946 dropped it) may give for WGS 84
#: longitude/latitude, the only coordinates an area is read in.
LONLAT_CRS_NAMES = ("CRS84", "EPSG:4326", "EPSG::4326", "WGS84")


def _check_geojson_crs(data: Any, path: Path) -> None:
    """Refuse a GeoJSON whose ``crs`` member names coordinates other than WGS 84 lon/lat (they
    would be read as degrees)."""
    crs = data.get("crs") if isinstance(data, dict) else None
    if crs is None:
        return
    props = crs.get("properties") if isinstance(crs, dict) else None
    name = props.get("name") if isinstance(props, dict) else None
    if isinstance(name, str) and any(name.upper().replace(" ", "").endswith(n) for n in LONLAT_CRS_NAMES):
        return
    what = (
        f"its crs member names {name[:60]!r}"
        if isinstance(name, str)
        else "its crs member names no coordinate system by name (a GeoJSON 2008 crs is "
        '{"type": "name", "properties": {"name": ...}})'
    )
    raise InputError(
        f"area file {path}: {what}; an area is read in WGS 84 longitude/latitude (RFC 7946): save it as such"
    )


def _rings_from_geojson(text: str, path: Path) -> list[Any]:
    data = load_json(text, source=f"area file {path}")
    _check_geojson_crs(data, path)
    geometries: list[dict[str, Any]] = []

    def collect(obj: Any) -> None:
        if not isinstance(obj, dict):
            raise InputError(f"area file {path}: expected a GeoJSON object")
        kind = obj.get("type")
        if kind == "FeatureCollection":
            for feature in _members(obj, "features", path):
                collect(feature)
        elif kind == "Feature":
            if obj.get("geometry") is not None:
                collect(obj["geometry"])
        elif kind == "GeometryCollection":
            for geom in _members(obj, "geometries", path):
                collect(geom)
        elif kind in ("Polygon", "MultiPolygon"):
            geometries.append(obj)
        elif kind in ("Point", "MultiPoint", "LineString", "MultiLineString"):
            return
        else:
            raise InputError(f"area file {path}: unknown GeoJSON type {kind!r:.40}")

    collect(data)
    if not geometries:
        raise InputError(f"area file {path} holds no Polygon or MultiPolygon")
    rings = []
    for geom in geometries:
        coords = geom.get("coordinates")
        polys = [coords] if geom["type"] == "Polygon" else coords
        if not isinstance(polys, list):
            raise InputError(f"area file {path}: a {geom['type']} has no coordinates")
        for poly in polys:
            if not isinstance(poly, list) or not poly:
                raise InputError(f"area file {path}: a polygon has no rings")
            if not all(isinstance(ring, list) for ring in poly):
                raise InputError(f"area file {path}: a ring of a polygon is not a list of vertices")
            parsed = [[_vertex(p, path) for p in ring] for ring in poly]
            rings.append((parsed[0], parsed[1:]))
    return rings


def _kml_coordinates(text: str | None, path: Path) -> list[tuple[float, float]]:
    points = []
    for token in (text or "").split():
        parts = token.split(",")
        try:
            points.append((float(parts[0]), float(parts[1])))
        except (ValueError, IndexError):
            raise InputError(f"area file {path}: bad KML coordinate {token!r}") from None
    return points


def _kml_tag(element: ET.Element) -> str:
    return element.tag.rsplit("}", 1)[-1]


def _kml_polygons(root: ET.Element) -> list[ET.Element]:
    """Every ``Polygon`` of a KML document, in document order, except those inside an
    ``Update`` (a tour's change to a feature defined elsewhere, not an area: OGC KML 2.2, 10.8)."""
    found: list[ET.Element] = []
    stack = [root]
    while stack:  # not recursive: a document nested thousands deep is no Python recursion error
        element = stack.pop()
        tag = _kml_tag(element)
        if tag == "Update":
            continue
        if tag == "Polygon":
            found.append(element)
            continue
        stack.extend(reversed(list(element)))
    return found


def _kml_boundary_rings(boundary: ET.Element, path: Path) -> list[list[tuple[float, float]]]:
    """The rings of an ``outerBoundaryIs`` or ``innerBoundaryIs``: each of its LinearRings (a
    tool such as simplekml writes every hole of a polygon into one ``innerBoundaryIs``)."""
    rings = []
    for ring in (e for e in boundary.iter() if _kml_tag(e) == "LinearRing"):
        coords = next((c for c in ring.iter() if _kml_tag(c) == "coordinates"), None)
        rings.append(_kml_coordinates(coords.text if coords is not None else "", path))
    return rings


def _rings_from_kml(text: str, path: Path) -> list[Any]:
    tags = text.count("<")  # at least the elements (and comments) ElementTree would build
    if tags > MAX_KML_ELEMENTS:  # found by an audit: 15 M empty elements took 1.7 GB
        raise InputError(
            f"area file {path} holds about {tags:,} XML tags, more than the limit of "
            f"{MAX_KML_ELEMENTS:,} elements: an area needs a polygon, not a whole map"
        )
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(f"area file {path} is not valid KML: {exc}") from None
    rings = []
    for number, polygon in enumerate(_kml_polygons(root), start=1):
        outer: list[list[tuple[float, float]]] = []
        holes: list[list[tuple[float, float]]] = []
        for boundary in polygon:
            tag = _kml_tag(boundary)
            if tag == "outerBoundaryIs":
                outer.extend(_kml_boundary_rings(boundary, path))
            elif tag == "innerBoundaryIs":
                holes.extend(_kml_boundary_rings(boundary, path))
        if len(outer) != 1:
            raise InputError(
                f"area file {path}: KML Polygon {number} has {len(outer)} outer boundaries "
                "(outerBoundaryIs LinearRings); a polygon has exactly one, and its holes are innerBoundaryIs"
            )
        rings.append((outer[0], holes))
    if not rings:
        raise InputError(f"area file {path} holds no KML Polygon")
    return rings


def _rings_from_wkt(text: str, path: Path) -> list[Any]:
    text = text.strip()
    srid = re.match(r"(?i)SRID=(-?\d+);", text)  # PostGIS's EWKT (ST_AsEWKT)
    if srid:
        digits = srid.group(1).lstrip("-").lstrip("0") or "0"
        # found by an audit: an SRID of thousands of digits passed int()'s limit and crashed
        if len(digits) > 9 or int(srid.group(1)) != 4326:
            named = srid.group(1) if len(srid.group(1)) <= 12 else srid.group(1)[:12] + "..."
            raise InputError(
                f"area file {path}: its EWKT names SRID={named}; an area is WGS 84 lon/lat "
                "(SRID=4326): transform it to EPSG:4326 first"
            )
        text = text[srid.end() :]
    for token in re.split(r"[\s(),;]+", text):  # found by an audit: GEOS read these as it could
        try:
            value = float(token)
        except ValueError:
            continue  # a geometry's name, EMPTY
        if not math.isfinite(value):
            raise InputError(
                f"area file {path}: WKT coordinate {token[:40]!r} is not a finite number "
                "(an area's coordinates are longitudes and latitudes in degrees)"
            )
    try:
        geom = shapely.from_wkt(text)
    except (shapely.errors.GEOSException, NotImplementedError, ValueError) as exc:
        # NotImplementedError: curved geometries (CURVEPOLYGON, CIRCULARSTRING...)
        reason = re.sub(r"^\w+Exception: ", "", str(exc))  # GEOS's exception names
        if "do not form a closed linestring" in reason:
            reason = "a ring does not end where it starts (a WKT ring repeats its first point last)"
        raise InputError(f"area file {path} is not a WKT POLYGON or MULTIPOLYGON: {reason}") from None
    if geom is None or geom.geom_type not in ("Polygon", "MultiPolygon"):
        kind = None if geom is None else geom.geom_type
        raise InputError(f"area file {path}: WKT holds {kind}, not a POLYGON or MULTIPOLYGON")
    geom = shapely.force_2d(geom)  # heights (Z) and measures (M) say nothing about the area
    polys = [geom] if geom.geom_type == "Polygon" else list(geom.geoms)
    return [(list(p.exterior.coords), [list(r.coords) for r in p.interiors]) for p in polys]


#: Column separators a CSV area is sometimes written with, which its reader does not take.
_OTHER_SEPARATORS = ((";", "semicolons"), ("\t", "tabs"), ("|", "bars"))


def _ring_from_csv(text: str, path: Path) -> list[tuple[float, float]]:
    """CSV of ``lat,lon`` vertices, one per line; a header line naming lat/lon is allowed."""
    points: list[tuple[float, float]] = []
    # lines end at \n, \r\n or \r (found by an audit: a classic Mac file's \r alone, and a cell
    # past the csv module's limit, reached the last-resort handler as csv.Error)
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    lat_col, lon_col = 0, 1
    header = False
    for row_no, row in read_csv_rows(lines, f"area file {path}"):
        cells = [c.strip() for c in row]
        if not cells or all(not c for c in cells) or cells[0].startswith("#"):
            continue
        if len(cells) < 2 or len(cells) <= max(lat_col, lon_col):
            seps = (n for sep, n in _OTHER_SEPARATORS if len(cells) == 1 and sep in cells[0])
            other = next((f" (parted by {n}: the columns must be parted by commas)" for n in seps), "")
            raise InputError(
                f"area file {path}, line {row_no}: expected a latitude and a longitude in columns "
                f"{lat_col + 1} and {lon_col + 1}, found {len(cells)} column(s){other}"
            )
        try:
            lat, lon = float(cells[lat_col]), float(cells[lon_col])
        except ValueError:
            if not points:
                names = [c.lower() for c in cells]
                for label, aliases in (
                    ("latitude", ("lat", "latitude")),
                    ("longitude", ("lon", "lng", "long", "longitude")),
                ):
                    columns = [i + 1 for i, n in enumerate(names) if n in aliases]
                    if len(columns) > 1:  # found by an audit: the first was taken without a word
                        raise InputError(
                            f"area file {path}, line {row_no}: the header names a {label} in columns "
                            f"{', '.join(map(str, columns))}: name each once"
                        ) from None
                lat_col = next((i for i, n in enumerate(names) if n in ("lat", "latitude")), -1)
                lon_col = next(
                    (i for i, n in enumerate(names) if n in ("lon", "lng", "long", "longitude")), -1
                )
                if lat_col >= 0 and lon_col >= 0:
                    header = True
                    continue
            raise InputError(f"area file {path}, line {row_no}: {row!r} is not lat,lon") from None
        if not (math.isfinite(lat) and math.isfinite(lon)):  # found by an audit: a swap hint
            raise InputError(
                f"area file {path}, line {row_no}: latitude and longitude must be finite numbers, "
                f"got {cells[lat_col][:40]!r}, {cells[lon_col][:40]!r}"
            )
        if not -90.0 <= lat <= 90.0 and -90.0 <= lon <= 90.0:
            order = "its header says" if header else "a CSV without a header is lat,lon"
            raise InputError(
                f"area file {path}, line {row_no}: latitude {lat:g} is outside [-90, 90] (the columns "
                f"look swapped: {order}; a header line `lon,lat` reads lon,lat rows)"
            )
        points.append((lon, lat))
    if points and not header:
        warnings.warn(
            f"area file {path} has no header line: its columns are read as lat,lon (a header line "
            "`lat,lon` or `lon,lat` says which)",
            AuvMissionWarning,
            stacklevel=4,
        )
    return points


def zones_at_the_edge(area_xy: Area, margin_m: float) -> int:
    """How many of the area's no-go zones (its holes), grown by ``margin_m``, reach its outline:
    each then becomes a bay of the outline, where a turn may cut by up to the acceptance radius
    as in any concavity, so nearer the zone than the margin (found by an audit: 1.04 m from a
    hole 1.5 m from the edge, with a margin of 3 m). 0 without a margin.

    >>> from shapely.geometry import box
    >>> ring = box(0, 0, 100, 100).exterior
    >>> near = Polygon(ring, [box(40, 2, 60, 20).exterior])
    >>> zones_at_the_edge(near, 5.0), zones_at_the_edge(near, 1.0)
    (1, 0)
    """
    if margin_m <= 0.0:
        return 0
    parts = [area_xy] if isinstance(area_xy, Polygon) else list(area_xy.geoms)
    return sum(
        1
        for part in parts
        for ring in part.interiors
        if Polygon(ring).buffer(margin_m, join_style="mitre").intersects(part.exterior)
    )


def kept_clear(area_xy: Area, margin_m: float, no_go_xy: Area | None = None) -> tuple[Area, Area | None]:
    """The projected area with its no-go zones (its holes) grown by ``margin_m`` (``[survey]
    no_go_margin_m``: the standoff a vehicle keeps from them), and ``no_go_xy`` (zones beside
    the area) grown alike: what is searched and entered. Mitred, so that a grown corner is never
    nearer the zone than the margin. With no margin, or no zone, the inputs as they are.

    >>> from shapely.geometry import box
    >>> ring = box(0, 0, 100, 100).exterior
    >>> grown, _ = kept_clear(Polygon(ring, [box(40, 40, 60, 60).exterior]), 5.0)
    >>> round(grown.area, 6), round(Polygon(ring, [box(40, 40, 60, 60).exterior]).area, 6)
    (9100.0, 9600.0)
    """
    if margin_m <= 0.0:
        return area_xy, no_go_xy
    parts = [area_xy] if isinstance(area_xy, Polygon) else list(area_xy.geoms)
    holes = [Polygon(ring) for part in parts for ring in part.interiors]
    grown_beside = None if no_go_xy is None else no_go_xy.buffer(margin_m, join_style="mitre")
    if not holes:
        return area_xy, grown_beside
    zones = shapely.union_all(holes).buffer(margin_m, join_style="mitre")
    kept = area_xy.difference(zones)
    if kept.is_empty or not isinstance(kept, Polygon | MultiPolygon):
        raise InputError(
            f"[survey] no_go_margin_m = {margin_m:g} leaves nothing of the area outside its grown no-go zones"
        )
    return kept, grown_beside


def area_to_geojson(area: Area) -> dict[str, Any]:
    """The area as a GeoJSON geometry (lon, lat); an area crossing the antimeridian is split at
    180 degrees into a MultiPolygon with longitudes in [-180, 180] (RFC 7946, section 3.1.9),
    whether its longitudes run on past 180 or wrap to -180 (a geometry taken back from the
    projection, whose longitudes are wrapped).

    >>> area_to_geojson(shapely.box(179.99, -17.01, 180.01, -17.0))["type"]
    'MultiPolygon'
    >>> wrapped = [(179.99, -17.01), (-179.99, -17.01), (-179.99, -17.0), (179.99, -17.0)]
    >>> area_to_geojson(shapely.Polygon(wrapped))["type"]
    'MultiPolygon'
    """
    min_lon, _, max_lon, _ = area.bounds
    if max_lon - min_lon > 180.0:  # found by an audit: a wrapped block drawn round the globe
        turn = np.array([360.0, 0.0])
        unwrapped = shapely.transform(area, lambda c: np.where(c < 0.0, c + turn, c))
        if unwrapped.bounds[2] - unwrapped.bounds[0] < 180.0:
            area = unwrapped
            min_lon, _, max_lon, _ = area.bounds
    if max_lon > 180.0 or min_lon < -180.0:
        west = shapely.box(-360.0, -90.0, -180.0, 90.0)
        middle = shapely.box(-180.0, -90.0, 180.0, 90.0)
        east = shapely.box(180.0, -90.0, 360.0, 90.0)
        parts = [
            shapely.intersection(area, middle),
            shapely.transform(shapely.intersection(area, east), lambda c: c - np.array([360.0, 0.0])),
            shapely.transform(shapely.intersection(area, west), lambda c: c + np.array([360.0, 0.0])),
        ]
        polys = [
            g
            for part in parts
            for g in shapely.get_parts(part)
            if g.geom_type == "Polygon" and not g.is_empty
        ]
        return shapely.geometry.mapping(MultiPolygon(polys))  # type: ignore[no-any-return]
    return shapely.geometry.mapping(area)  # type: ignore[no-any-return]


def line_to_geojson(coordinates: list[list[float]]) -> dict[str, Any]:
    """A line of (lon, lat) points as a GeoJSON geometry: a LineString, or, where it crosses the
    antimeridian, a MultiLineString cut at 180 degrees with longitudes in [-180, 180] (RFC 7946,
    section 3.1.9: a GIS draws the uncut line the long way round the globe).

    >>> line_to_geojson([[179.99, -17.0], [-179.99, -17.0]])["coordinates"]
    [[[179.99, -17.0], [180.0, -17.0]], [[-180.0, -17.0], [-179.99, -17.0]]]
    """
    lon = np.array([c[0] for c in coordinates], float)
    if len(lon) < 2 or not (np.abs(np.diff(lon)) > 180.0).any():
        return {"type": "LineString", "coordinates": coordinates}
    unwrapped = np.unwrap(lon, period=360.0)
    lat = [float(c[1]) for c in coordinates]
    parts: list[list[list[float]]] = []
    window: int | None = None  # which 360-degree copy of [-180, 180] the part lies in
    for k in range(1, len(lon)):
        x0, x1, y0, y1 = float(unwrapped[k - 1]), float(unwrapped[k]), lat[k - 1], lat[k]
        lo, hi = sorted((x0, x1))
        seams = [
            180.0 + 360.0 * n
            for n in range(math.ceil((lo - 180.0) / 360.0), math.floor((hi - 180.0) / 360.0) + 1)
        ]
        inner = sorted((m for m in seams if lo < m < hi), reverse=x1 < x0)
        cuts = [x0, *inner, x1]
        ys = [y0, *(y0 + (y1 - y0) * (x - x0) / (x1 - x0) for x in inner), y1]
        for (xa, ya), (xb, yb) in itertools.pairwise(zip(cuts, ys, strict=True)):
            if abs(xb - xa) < 1e-9 and window is not None:  # no length: stays in its part
                w = window
            else:
                w = math.floor(((xa + xb) / 2.0 + 180.0) / 360.0)
            a, b = [_on_seam(xa - 360.0 * w), ya], [_on_seam(xb - 360.0 * w), yb]
            if w != window:
                parts.append([a, b])
                window = w
            else:
                parts[-1].append(b)
    return {"type": "MultiLineString", "coordinates": [p for p in parts if len(p) >= 2]}


def _on_seam(lon: float) -> float:
    """A longitude in [-180, 180], one within a rounding error of +-180 put on it
    (179.99999999999997 seen from the west is the seam)."""
    if abs(abs(lon) - 180.0) < 1e-9:
        return math.copysign(180.0, lon)
    return min(max(lon, -180.0), 180.0)


def parse_area_geometry(geometry: Any, *, source: str = "area") -> Area:
    """A checked area from a GeoJSON geometry mapping (a Polygon or MultiPolygon)."""
    kind = geometry.get("type") if isinstance(geometry, dict) else None
    if kind not in ("Polygon", "MultiPolygon"):
        raise InputError(
            f"{source}: the area is not a GeoJSON Polygon or MultiPolygon ({kind or geometry!r:.40})"
        )
    try:
        geom = shape(geometry)
    except (KeyError, IndexError, TypeError, ValueError, AttributeError, shapely.errors.ShapelyError):
        raise InputError(f"{source}: the area's coordinates are not those of a {kind}") from None
    if geom.is_empty:
        raise InputError(f"{source}: the area {kind} has no coordinates")
    return checked_area(geom, source=source)
