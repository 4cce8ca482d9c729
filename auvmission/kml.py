"""KML for Google Earth and chart tools: the area, the track and the surfacings of a mission.

The document holds four folders: ``Area`` (the survey polygon with its no-go holes), ``Track``
(the executed path, sonar legs and transits as separate styled line strings), ``Surfacings``
(a placemark at each GPS fix with its time) and ``Waypoints`` (a placemark at every mission
item that has a position, named by its sequence number and command). Coordinates are lon/lat
on the WGS 84 datum, as KML requires; depths are in each placemark's description (KML has no
altitude mode below the sea surface that every reader honours).
"""

from __future__ import annotations

import itertools

import numpy as np
import pygeoif
import shapely
from fastkml import KML, Document, Folder, LineStyle, Placemark, PolyStyle, Style, StyleUrl
from fastkml.geometry import create_kml_geometry
from numpy.typing import NDArray

from auvmission.area import Area
from auvmission.items import Mission, command_name
from auvmission.projection import Projection
from auvmission.timeline import Timeline

__all__ = ["mission_kml"]

#: KML colours are aabbggrr.
SONAR_COLOUR = "ff00c000"
TRANSIT_COLOUR = "ff0080ff"
AREA_LINE_COLOUR = "ffff0000"
AREA_FILL_COLOUR = "33ff0000"


def _clock(seconds: float) -> str:
    whole = round(seconds)
    return f"{whole // 3600:d}:{whole // 60 % 60:02d}:{whole % 60:02d}"


def _track_placemarks(
    timeline: Timeline, projection: Projection, sonar: NDArray[np.bool_]
) -> list[Placemark]:
    """Consecutive segments of one kind joined into line strings (a gap in the path splits one)."""
    moving = timeline.horizontal_m > 0
    placemarks: list[Placemark] = []
    index = np.flatnonzero(moving)
    if len(index) == 0:
        return placemarks
    kind = sonar[index]
    # a new run starts where the kind changes or where consecutive segments do not touch
    joined = np.all(
        np.isclose(timeline.xy1[index[:-1]], timeline.xy0[index[1:]], rtol=0.0, atol=1e-6), axis=1
    )
    breaks = np.flatnonzero((kind[1:] != kind[:-1]) | ~joined) + 1
    bounds = [0, *breaks.tolist(), len(index)]
    counters = {True: 0, False: 0}
    for start, stop in itertools.pairwise(bounds):
        segs = index[start:stop]
        xy = np.vstack([timeline.xy0[segs[0]][None], timeline.xy1[segs]])
        lon, lat = projection.to_lonlat(xy[:, 0], xy[:, 1])
        is_sonar = bool(kind[start])
        counters[is_sonar] += 1
        label = "sonar" if is_sonar else "transit"
        seqs = timeline.seq[segs]
        placemarks.append(
            Placemark(
                name=f"{label} {counters[is_sonar]}",
                description=(
                    f"{label} leg, items {int(seqs.min())}-{int(seqs.max())}, "
                    f"{_clock(float(timeline.t0_s[segs[0]]))} to {_clock(float(timeline.t1_s[segs[-1]]))}"
                ),
                style_url=StyleUrl(url=f"#{label}"),
                kml_geometry=create_kml_geometry(
                    pygeoif.LineString(list(zip(lon.tolist(), lat.tolist(), strict=True))),
                    tessellate=True,
                ),
            )
        )
    return placemarks


def _wrapped(polygon: shapely.Polygon) -> shapely.Polygon:
    """The polygon with its longitudes in [-180, 180], as KML has them (found by an audit: an
    area across the antimeridian was written with longitudes past 180; the track was wrapped)."""

    def wrap(c: NDArray[np.float64]) -> NDArray[np.float64]:
        lon = c[:, 0]
        # a longitude already in range is kept as it was read: (lon + 180) % 360 - 180 moves it in
        # its last digits (-8.76330649 became -8.76330648999999)
        inside = (lon >= -180.0) & (lon <= 180.0)
        return np.column_stack([np.where(inside, lon, (lon + 180.0) % 360.0 - 180.0), c[:, 1]])

    return shapely.transform(polygon, wrap)


def mission_kml(
    mission: Mission,
    timeline: Timeline,
    projection: Projection,
    *,
    sonar: NDArray[np.bool_],
    area: Area | None = None,
    name: str = "auvmission mission",
) -> str:
    """The mission as a KML document (text).

    Parameters
    ----------
    mission
        The mission items (every positional item becomes a waypoint placemark).
    timeline
        The executed mission (:func:`auvmission.timeline.build_timeline`): track and fixes.
    projection
        The plane the timeline is in.
    sonar
        Per timeline segment, whether it carries sonar data (styled apart from transits).
    area
        The survey area in lon/lat, drawn as a polygon when given.
    name
        The document's name.
    """
    styles = [
        Style(id="sonar", styles=[LineStyle(color=SONAR_COLOUR, width=3.0)]),
        Style(id="transit", styles=[LineStyle(color=TRANSIT_COLOUR, width=1.5)]),
        Style(
            id="area",
            styles=[LineStyle(color=AREA_LINE_COLOUR, width=2.0), PolyStyle(color=AREA_FILL_COLOUR)],
        ),
    ]
    folders: list[Folder] = []
    if area is not None:
        polygons = list(getattr(area, "geoms", [area]))
        folders.append(
            Folder(
                name="Area",
                features=[
                    Placemark(
                        name=f"area {k + 1}" if len(polygons) > 1 else "area",
                        style_url=StyleUrl(url="#area"),
                        kml_geometry=create_kml_geometry(pygeoif.shape(_wrapped(polygon))),
                    )
                    for k, polygon in enumerate(polygons)
                ],
            )
        )
    folders.append(Folder(name="Track", features=_track_placemarks(timeline, projection, sonar)))
    fixes = []
    if len(timeline.fix_xy) > 1:
        lon, lat = projection.to_lonlat(timeline.fix_xy[1:, 0], timeline.fix_xy[1:, 1])
        for k, (x, y, t) in enumerate(
            zip(lon.tolist(), lat.tolist(), timeline.fix_time_s[1:].tolist(), strict=True)
        ):
            fixes.append(
                Placemark(
                    name=f"fix {k + 1}",
                    description=f"surfacing: GPS fix at {_clock(t)} ({t:.0f} s after the start)",
                    kml_geometry=create_kml_geometry(pygeoif.Point(x, y)),
                )
            )
    folders.append(Folder(name="Surfacings", features=fixes))
    waypoints = []
    for seq, item in enumerate(mission.all_items):
        if seq > 0 and not item.has_position:
            continue
        label = "home" if seq == 0 else command_name(item.command)
        waypoints.append(
            Placemark(
                name=f"{seq} {label}",
                description=f"item {seq}: {label}, frame {item.frame}, altitude {item.alt_m:g} m",
                kml_geometry=create_kml_geometry(pygeoif.Point(item.lon_deg, item.lat_deg)),
            )
        )
    folders.append(Folder(name="Waypoints", features=waypoints))
    document = Document(name=name, styles=styles, features=folders)
    return KML(features=[document]).to_string(prettyprint=True) + "\n"
