"""mission.kml: parses as KML (with fastkml and with a plain XML parser) and holds every waypoint."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from fastkml import KML

from auvmission import formats
from auvmission.area import read_area
from auvmission.config_file import load_config
from auvmission.kml import mission_kml
from auvmission.projection import Projection
from auvmission.timeline import build_timeline
from auvmission.timeline_queries import sonar_legs

SAMPLES = Path(__file__).resolve().parent.parent / "samples"
NS = {"k": "http://www.opengis.net/kml/2.2"}


@pytest.fixture(scope="module")
def reference_kml() -> tuple[str, object, object]:
    mission = formats.read_mission(SAMPLES / "reference-plan" / "mission.waypoints")
    config = load_config(SAMPLES / "reference" / "mission.toml")
    area = read_area(SAMPLES / "reference" / "area.geojson")
    projection = Projection.for_area(area)
    timeline = build_timeline(mission, projection, config.vehicle)
    text = mission_kml(mission, timeline, projection, sonar=sonar_legs(timeline), area=area)
    return text, mission, timeline


def folder(root: ET.Element, name: str) -> ET.Element:
    for f in root.iter(f"{{{NS['k']}}}Folder"):
        if f.findtext("k:name", namespaces=NS) == name:
            return f
    raise AssertionError(f"no folder {name}")


def coords(text: str) -> np.ndarray:
    return np.array([[float(v) for v in c.split(",")[:2]] for c in text.split()])


def test_kml_holds_every_waypoint_at_its_position(reference_kml) -> None:
    text, mission, _ = reference_kml
    root = ET.fromstring(text)
    marks = folder(root, "Waypoints").findall("k:Placemark", NS)
    positional = [(seq, it) for seq, it in enumerate(mission.all_items) if seq == 0 or it.has_position]
    assert len(marks) == len(positional)
    for mark, (seq, item) in zip(marks, positional, strict=True):
        assert mark.findtext("k:name", namespaces=NS).startswith(f"{seq} ")
        lon, lat = coords(mark.findtext("k:Point/k:coordinates", namespaces=NS))[0]
        assert lon == pytest.approx(item.lon_deg, abs=1e-9) and lat == pytest.approx(item.lat_deg, abs=1e-9)


def test_kml_track_styles_sonar_and_transit_apart(reference_kml) -> None:
    text, _, timeline = reference_kml
    root = ET.fromstring(text)
    styles = {s.get("id") for s in root.iter(f"{{{NS['k']}}}Style")}
    assert {"sonar", "transit", "area"} <= styles
    track = folder(root, "Track").findall("k:Placemark", NS)
    urls = [m.findtext("k:styleUrl", namespaces=NS) for m in track]
    assert set(urls) == {"#sonar", "#transit"}
    # the sonar line strings together are as long as the sonar legs of the timeline
    projection = Projection.from_crs("EPSG:32629")
    sonar_len = 0.0
    for mark, url in zip(track, urls, strict=True):
        if url != "#sonar":
            continue
        lonlat = coords(mark.findtext("k:LineString/k:coordinates", namespaces=NS))
        x, y = projection.to_xy(lonlat[:, 0], lonlat[:, 1])
        sonar_len += float(np.hypot(np.diff(x), np.diff(y)).sum())
    expected = float(timeline.horizontal_m[sonar_legs(timeline)].sum())
    assert sonar_len == pytest.approx(expected, rel=1e-6)


def test_kml_surfacings_carry_their_fix_times(reference_kml) -> None:
    text, _, timeline = reference_kml
    root = ET.fromstring(text)
    fixes = folder(root, "Surfacings").findall("k:Placemark", NS)
    assert len(fixes) == len(timeline.fix_time_s) - 1 > 0
    for mark, t in zip(fixes, timeline.fix_time_s[1:], strict=True):
        assert f"({t:.0f} s after the start)" in mark.findtext("k:description", namespaces=NS)


def test_kml_reads_back_with_fastkml(reference_kml) -> None:
    text, _, _ = reference_kml
    document = KML.from_string(text.encode("utf-8")).features[0]
    names = [f.name for f in document.features]
    assert names == ["Area", "Track", "Surfacings", "Waypoints"]
    area = document.features[0].features[0]
    assert area.geometry.geom_type == "Polygon"


def test_an_area_across_the_antimeridian_is_written_with_longitudes_in_range() -> None:
    """Found by an audit: the area's polygon went past 180 degrees (its track was wrapped)."""
    import shapely

    from auvmission.build import waypoint
    from auvmission.items import Mission, MissionItem

    area = shapely.box(179.995, -17.001, 180.005, -17.0)
    projection = Projection.from_crs("EPSG:32701")
    mission = Mission(
        MissionItem(16, 0, -17.0005, 179.996, 0.0), (waypoint(-17.0005, -179.996, 10.0, acceptance_m=2.0),)
    )
    timeline = build_timeline(mission, projection, load_config(None).vehicle)
    root = ET.fromstring(mission_kml(mission, timeline, projection, sonar=sonar_legs(timeline), area=area))
    ring = coords(folder(root, "Area").find(".//k:coordinates", NS).text)  # type: ignore[union-attr]
    assert np.all(np.abs(ring[:, 0]) <= 180.0) and ring[:, 0].min() < -179.99 and ring[:, 0].max() > 179.99


def test_the_area_is_written_with_its_coordinates_as_read(reference_kml) -> None:
    """The wrap into [-180, 180] moved longitudes already in range in their last digits
    (-8.76330649 was written -8.76330648999999): the area's ring is written as it was read."""
    import shapely

    text, _, _ = reference_kml
    ring = coords(folder(ET.fromstring(text), "Area").find(".//k:coordinates", NS).text)  # type: ignore[union-attr]
    read = shapely.get_coordinates(read_area(SAMPLES / "reference" / "area.geojson").exterior)
    assert np.array_equal(ring, read) or np.array_equal(ring, read[::-1])
