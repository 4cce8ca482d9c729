"""Survey areas: reading GeoJSON, KML, WKT and CSV polygons in longitude/latitude and checking them.

An area is a shapely ``Polygon`` or ``MultiPolygon`` in (lon, lat) degrees; interior rings are
no-go zones (islands, wrecks, exclusion areas).
"""

from __future__ import annotations

import csv
import io
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, TypeAlias

import shapely
from shapely.geometry import MultiPolygon, Polygon, shape
from shapely.validation import explain_validity

from auvmission.errors import InputError

Area: TypeAlias = Polygon | MultiPolygon

AREA_SUFFIXES = (".geojson", ".json", ".kml", ".wkt", ".csv", ".txt")


def read_area(path: str | Path) -> Area:
    """Read and check a survey area file, choosing the reader by the file's suffix.

    Raises
    ------
    InputError
        When the file cannot be read or holds no valid polygon; the message names the problem.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise InputError(f"cannot read area file {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise InputError(f"area file {path} is not a text file") from None
    suffix = path.suffix.lower()
    if suffix in (".geojson", ".json"):
        rings = _rings_from_geojson(text, path)
    elif suffix == ".kml":
        rings = _rings_from_kml(text, path)
    elif suffix == ".wkt":
        rings = _rings_from_wkt(text, path)
    elif suffix in (".csv", ".txt"):
        rings = [(_ring_from_csv(text, path), [])]
    else:
        raise InputError(
            f"area file {path} has an unknown type {suffix or '(none)'}: "
            f"use one of {', '.join(AREA_SUFFIXES)}"
        )
    return area_from_rings(rings, source=str(path))


def area_from_rings(
    rings: list[tuple[list[tuple[float, float]], list[list[tuple[float, float]]]]],
    *,
    source: str = "area",
) -> Area:
    """Build a checked area from (exterior, holes) rings of (lon, lat) vertices."""
    if not rings:
        raise InputError(f"{source} holds no polygon")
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


def _rings_from_geojson(text: str, path: Path) -> list[Any]:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"area file {path} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    geometries: list[dict[str, Any]] = []

    def collect(obj: Any) -> None:
        if not isinstance(obj, dict):
            raise InputError(f"area file {path}: expected a GeoJSON object")
        kind = obj.get("type")
        if kind == "FeatureCollection":
            for feature in obj.get("features") or []:
                collect(feature)
        elif kind == "Feature":
            if obj.get("geometry") is not None:
                collect(obj["geometry"])
        elif kind == "GeometryCollection":
            for geom in obj.get("geometries") or []:
                collect(geom)
        elif kind in ("Polygon", "MultiPolygon"):
            geometries.append(obj)
        elif kind in ("Point", "MultiPoint", "LineString", "MultiLineString"):
            return
        else:
            raise InputError(f"area file {path}: unknown GeoJSON type {kind!r}")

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
            try:
                parsed = [[(float(p[0]), float(p[1])) for p in ring] for ring in poly]
            except (TypeError, ValueError, IndexError):
                raise InputError(f"area file {path}: a vertex is not [lon, lat]") from None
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
    except shapely.errors.GEOSException as exc:
        raise InputError(f"area file {path} is not valid WKT: {exc}") from None
    if geom is None or geom.geom_type not in ("Polygon", "MultiPolygon"):
        kind = None if geom is None else geom.geom_type
        raise InputError(f"area file {path}: WKT holds {kind}, not a POLYGON or MULTIPOLYGON")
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
        if len(cells) < 2:
            raise InputError(f"area file {path}, line {row_no}: expected lat,lon")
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
