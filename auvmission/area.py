"""Survey areas: reading GeoJSON, KML, WKT and CSV polygons in longitude/latitude and checking them.

An area is a shapely ``Polygon`` or ``MultiPolygon`` in (lon, lat) degrees; interior rings are
no-go zones (islands, wrecks, exclusion areas).
"""

from __future__ import annotations

import csv
import io
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, TypeAlias

import shapely
from shapely.geometry import MultiPolygon, Polygon, shape
from shapely.validation import explain_validity

from auvmission.errors import InputError
from auvmission.inputs import check_path, load_json, read_text
from auvmission.limits import MAX_AREA_EXTENT_M, MAX_AREA_VERTICES

Area: TypeAlias = Polygon | MultiPolygon

AREA_SUFFIXES = (".geojson", ".json", ".kml", ".wkt", ".csv", ".txt")
#: Metres per degree of latitude (mean), for the extent check.
METRES_PER_DEGREE = 111_195.0


def read_area(path: str | Path) -> Area:
    """Read and check a survey area file, choosing the reader by the file's suffix.

    Raises
    ------
    InputError
        When the file cannot be read or holds no valid polygon; the message names the problem.
    """
    path = check_path(path, what="area file")
    suffix = path.suffix.lower()
    if suffix not in AREA_SUFFIXES:
        raise InputError(
            f"area file {path} has an unknown type {suffix or '(none)'}: "
            f"use one of {', '.join(AREA_SUFFIXES)}"
        )
    text = read_text(path, what="area file")
    if suffix in (".geojson", ".json"):
        rings = _rings_from_geojson(text, path)
    elif suffix == ".kml":
        rings = _rings_from_kml(text, path)
    elif suffix == ".wkt":
        rings = _rings_from_wkt(text, path)
    else:
        rings = [(_ring_from_csv(text, path), [])]
    return area_from_rings(rings, source=str(path))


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
    area: Area = polygons[0] if len(polygons) == 1 else MultiPolygon(polygons)
    if not area.is_valid:
        reason = explain_validity(area)
        if "Self-intersection" in reason or "Ring Self-intersection" in reason:
            raise InputError(f"{source}: the polygon intersects itself ({reason})")
        raise InputError(f"{source}: the polygon is not valid ({reason})")
    if area.area <= 0:
        raise InputError(f"{source}: the polygon has no area")
    _check_geography(area, source)
    return area


def _check_ring(ring: list[tuple[float, float]], source: str) -> None:
    distinct = list(dict.fromkeys(ring))
    if len(distinct) < 3:
        raise InputError(f"{source}: a polygon needs at least 3 distinct vertices, got {len(distinct)}")
    for lon, lat in ring:
        if not (math.isfinite(lon) and math.isfinite(lat)):
            raise InputError(f"{source}: a vertex has a non-finite coordinate")
        if not -90.0 <= lat <= 90.0:
            hint = (
                " (the coordinates look like lat,lon swapped: GeoJSON, KML and WKT take lon,lat)"
                if -90.0 <= lon <= 90.0
                else ""
            )
            raise InputError(f"{source}: latitude {lat} is outside [-90, 90]{hint}")
        if not -180.0 <= lon <= 180.0:
            raise InputError(f"{source}: longitude {lon} is outside [-180, 180]")


def _check_geography(area: Area, source: str) -> None:
    min_lon, min_lat, max_lon, max_lat = area.bounds
    if max_lat > 84.0 or min_lat < -80.0:
        raise InputError(
            f"{source}: the area reaches latitude {max_lat if max_lat > 84 else min_lat:.4f}, "
            "outside UTM (80 S to 84 N); polar areas need a polar stereographic CRS (--crs)"
        )
    if max_lon - min_lon > 180.0:
        raise InputError(
            f"{source}: the area spans {max_lon - min_lon:.1f} degrees of longitude; an area "
            "crossing the antimeridian must be given with longitudes beyond 180 split into "
            "two polygons or shifted consistently"
        )
    # the widest east-west extent is at the latitude nearest the equator
    mid_lat = math.radians(min(abs(min_lat), abs(max_lat)) if min_lat * max_lat > 0 else 0.0)
    north_m = (max_lat - min_lat) * METRES_PER_DEGREE
    east_m = (max_lon - min_lon) * METRES_PER_DEGREE * math.cos(mid_lat)
    extent_m = max(north_m, east_m)
    if extent_m > MAX_AREA_EXTENT_M:
        raise InputError(
            f"{source}: the area extends about {extent_m / 1000:.0f} km, more than the limit of "
            f"{MAX_AREA_EXTENT_M / 1000:.0f} km for one survey; larger areas belong to campaigns of "
            "several surveys (not supported yet): split the area"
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


def _rings_from_geojson(text: str, path: Path) -> list[Any]:
    data = load_json(text, source=f"area file {path}")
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


def _rings_from_kml(text: str, path: Path) -> list[Any]:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(f"area file {path} is not valid KML: {exc}") from None
    rings = []
    for element in root.iter():
        if element.tag.rsplit("}", 1)[-1] != "Polygon":
            continue
        exterior: list[tuple[float, float]] = []
        holes = []
        for child in element.iter():
            tag = child.tag.rsplit("}", 1)[-1]
            if tag in ("outerBoundaryIs", "innerBoundaryIs"):
                coords = next((c for c in child.iter() if c.tag.rsplit("}", 1)[-1] == "coordinates"), None)
                ring = _kml_coordinates(coords.text if coords is not None else "", path)
                if tag == "outerBoundaryIs":
                    exterior = ring
                else:
                    holes.append(ring)
        rings.append((exterior, holes))
    if not rings:
        raise InputError(f"area file {path} holds no KML Polygon")
    return rings


def _rings_from_wkt(text: str, path: Path) -> list[Any]:
    try:
        geom = shapely.from_wkt(text.strip())
    except (shapely.errors.GEOSException, NotImplementedError, ValueError) as exc:
        # NotImplementedError: curved geometries (CURVEPOLYGON, CIRCULARSTRING...)
        raise InputError(f"area file {path} is not a WKT POLYGON or MULTIPOLYGON: {exc}") from None
    if geom is None or geom.geom_type not in ("Polygon", "MultiPolygon"):
        kind = None if geom is None else geom.geom_type
        raise InputError(f"area file {path}: WKT holds {kind}, not a POLYGON or MULTIPOLYGON")
    geom = shapely.force_2d(geom)  # heights (Z) and measures (M) say nothing about the area
    polys = [geom] if geom.geom_type == "Polygon" else list(geom.geoms)
    return [(list(p.exterior.coords), [list(r.coords) for r in p.interiors]) for p in polys]


def _ring_from_csv(text: str, path: Path) -> list[tuple[float, float]]:
    """CSV of ``lat,lon`` vertices, one per line; a header line naming lat/lon is allowed."""
    points: list[tuple[float, float]] = []
    reader = csv.reader(io.StringIO(text))
    lat_col, lon_col = 0, 1
    for row_no, row in enumerate(reader, start=1):
        cells = [c.strip() for c in row]
        if not cells or all(not c for c in cells) or cells[0].startswith("#"):
            continue
        if len(cells) < 2 or len(cells) <= max(lat_col, lon_col):
            raise InputError(
                f"area file {path}, line {row_no}: expected a latitude and a longitude in columns "
                f"{lat_col + 1} and {lon_col + 1}, found {len(cells)} column(s)"
            )
        try:
            lat, lon = float(cells[lat_col]), float(cells[lon_col])
        except ValueError:
            if not points:
                names = [c.lower() for c in cells]
                lat_col = next((i for i, n in enumerate(names) if n in ("lat", "latitude")), -1)
                lon_col = next(
                    (i for i, n in enumerate(names) if n in ("lon", "lng", "long", "longitude")), -1
                )
                if lat_col >= 0 and lon_col >= 0:
                    continue
            raise InputError(f"area file {path}, line {row_no}: {row!r} is not lat,lon") from None
        points.append((lon, lat))
    return points


def area_to_geojson(area: Area) -> dict[str, Any]:
    """The area as a GeoJSON geometry (lon, lat)."""
    return shapely.geometry.mapping(area)  # type: ignore[no-any-return]


def parse_area_geometry(geometry: dict[str, Any], *, source: str = "area") -> Area:
    """A checked area from a GeoJSON geometry mapping."""
    geom = shape(geometry)
    polys = [geom] if geom.geom_type == "Polygon" else list(geom.geoms)
    return area_from_rings(
        [(list(p.exterior.coords), [list(r.coords) for r in p.interiors]) for p in polys],
        source=source,
    )
