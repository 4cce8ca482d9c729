"""Mission files: QGC WPL 110 ``.waypoints``, QGroundControl ``.plan`` and GeoJSON, read and
written; every write is atomic (a temporary file in the same folder, then a rename).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from auvmission.errors import InputError
from auvmission.items import (
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    GLOBAL_FRAMES,
    Mission,
    MissionItem,
)
from auvmission.outputs import write_file

MISSION_SUFFIXES = (".waypoints", ".plan", ".geojson")
WPL_HEADER = "QGC WPL 110"


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a text file (UTF-8, ``\\n`` line ends) so that it is either complete or as it was;
    see :func:`auvmission.outputs.write_file` (errors are :class:`~auvmission.errors.OutputError`)."""
    write_file(path, text)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Binary counterpart of :func:`atomic_write_text`."""
    write_file(path, data)


def _num(value: float) -> str:
    """Shortest text that reads back as the same float (no NaN: ArduPilot rejects it)."""
    value = float(value) + 0.0  # folds -0.0 into 0.0
    if value.is_integer() and abs(value) < 1e15:
        return f"{value:.1f}"
    return repr(value)


# --- QGC WPL 110 ---------------------------------------------------------------------------


def waypoints_text(mission: Mission) -> str:
    """The mission as QGC WPL 110: 12 tab-separated fields a line, home first."""
    lines = [WPL_HEADER]
    for seq, item in enumerate(mission.all_items):
        fields = [
            str(seq),
            "1" if seq == 0 else "0",
            str(item.frame),
            str(item.command),
            *(_num(p) for p in item.params),
            f"{item.lat_deg:.10f}",
            f"{item.lon_deg:.10f}",
            _num(item.alt_m),
            "1" if item.autocontinue else "0",
        ]
        lines.append("\t".join(fields))
    return "\n".join(lines) + "\n"


def parse_waypoints(text: str, *, source: str = "mission") -> Mission:
    """Read QGC WPL 110 text (tabs or spaces between the 12 fields)."""
    rows = [line for line in text.splitlines() if line.strip()]
    if not rows or not rows[0].startswith("QGC WPL"):
        raise InputError(f"{source}: not a QGC WPL file (the first line must be 'QGC WPL 110')")
    version = rows[0].split()[-1]
    if version != "110":
        raise InputError(f"{source}: QGC WPL version {version} is not supported (use 110)")
    items: list[MissionItem] = []
    for line_no, line in enumerate(rows[1:], start=2):
        fields = line.split("\t") if "\t" in line else line.split()
        fields = [f.strip() for f in fields]
        if len(fields) != 12:
            raise InputError(f"{source}, line {line_no}: expected 12 fields, found {len(fields)}")
        try:
            seq, _current, frame, command = (int(float(f)) for f in fields[:4])
            p1, p2, p3, p4, lat, lon, alt = (float(f) for f in fields[4:11])
            autocontinue = int(float(fields[11])) != 0
        except ValueError:
            raise InputError(f"{source}, line {line_no}: a field is not a number") from None
        if seq != len(items):
            raise InputError(f"{source}, line {line_no}: sequence number {seq}, expected {len(items)}")
        values = [p1, p2, p3, p4]
        if any(math.isnan(v) for v in values):
            values = [0.0 if math.isnan(v) else v for v in values]
        items.append(
            MissionItem(command, frame, lat, lon, alt, tuple(values), autocontinue)  # type: ignore[arg-type]
        )
    if not items:
        raise InputError(f"{source}: the mission has no items (not even home)")
    return Mission(items[0], tuple(items[1:]))


# --- QGroundControl .plan ------------------------------------------------------------------


def plan_document(mission: Mission, *, cruise_speed_mps: float) -> dict[str, Any]:
    """The mission as a QGroundControl plan (JSON object)."""
    items = []
    for number, item in enumerate(mission.items, start=1):
        entry: dict[str, Any] = {
            "autoContinue": item.autocontinue,
            "command": item.command,
            "doJumpId": number,
            "frame": item.frame,
            "params": [*(float(p) for p in item.params), item.lat_deg, item.lon_deg, item.alt_m],
            "type": "SimpleItem",
        }
        if item.frame in GLOBAL_FRAMES:
            entry["AMSLAltAboveTerrain"] = None
            entry["Altitude"] = item.alt_m
            entry["AltitudeMode"] = 1 if item.frame == FRAME_GLOBAL_RELATIVE_ALT else 2
        items.append(entry)
    home = mission.home
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "auvmission",
        "mission": {
            "cruiseSpeed": cruise_speed_mps,
            "firmwareType": 3,
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": cruise_speed_mps,
            "items": items,
            "plannedHomePosition": [home.lat_deg, home.lon_deg, home.alt_m],
            "vehicleType": 12,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }


def plan_text(mission: Mission, *, cruise_speed_mps: float) -> str:
    return json.dumps(plan_document(mission, cruise_speed_mps=cruise_speed_mps), indent=2) + "\n"


def _plan_simple_item(entry: dict[str, Any], where: str) -> MissionItem:
    try:
        params = [0.0 if p is None else float(p) for p in entry["params"]]
        if len(params) != 7:
            raise InputError(f"{where}: params must hold 7 numbers")
        params = [0.0 if math.isnan(p) else p for p in params]
        return MissionItem(
            int(entry["command"]),
            int(entry.get("frame", FRAME_GLOBAL_RELATIVE_ALT)),
            params[4],
            params[5],
            params[6],
            (params[0], params[1], params[2], params[3]),
            bool(entry.get("autoContinue", True)),
        )
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{where}: a SimpleItem needs command, frame and 7 params") from None


def _plan_items(entries: Iterable[Any], where: str) -> list[MissionItem]:
    items: list[MissionItem] = []
    for number, entry in enumerate(entries, start=1):
        here = f"{where}, item {number}"
        if not isinstance(entry, dict):
            raise InputError(f"{here}: not an object")
        kind = entry.get("type")
        if kind == "SimpleItem":
            items.append(_plan_simple_item(entry, here))
        elif kind == "ComplexItem":
            nested = entry.get("TransectStyleComplexItem", {}).get("Items")
            if not isinstance(nested, list):
                raise InputError(
                    f"{here}: complex item {entry.get('complexItemType')!r} holds no generated "
                    "items; save it from QGroundControl after the survey is generated"
                )
            items.extend(_plan_items(nested, here))
        else:
            raise InputError(f"{here}: unknown item type {kind!r}")
    return items


def parse_plan(text: str, *, source: str = "mission") -> Mission:
    """Read a QGroundControl plan; complex survey items are expanded into their items."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{source} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise InputError(f'{source}: not a QGroundControl plan (fileType must be "Plan")')
    mission = doc.get("mission")
    if not isinstance(mission, dict):
        raise InputError(f"{source}: the plan has no mission object")
    home = mission.get("plannedHomePosition")
    if not (isinstance(home, list) and len(home) == 3):
        raise InputError(f"{source}: plannedHomePosition must be [lat, lon, alt]")
    try:
        lat, lon, alt = (float(v) for v in home)
    except (TypeError, ValueError):
        raise InputError(f"{source}: plannedHomePosition must hold numbers") from None
    items = _plan_items(mission.get("items") or [], source)
    return Mission(MissionItem(16, FRAME_GLOBAL, lat, lon, alt), tuple(items))


# --- GeoJSON -------------------------------------------------------------------------------


def item_features(mission: Mission) -> list[dict[str, Any]]:
    """One GeoJSON Point feature per mission item (null geometry for items without position)."""
    features = []
    for seq, item in enumerate(mission.all_items):
        geometry = (
            {"type": "Point", "coordinates": [item.lon_deg, item.lat_deg]}
            if item.frame in GLOBAL_FRAMES
            else None
        )
        features.append(
            {
                "type": "Feature",
                "geometry": geometry,
                "properties": {
                    "role": "item",
                    "seq": seq,
                    "command": item.command,
                    "frame": item.frame,
                    "params": list(item.params),
                    "lat": item.lat_deg,
                    "lon": item.lon_deg,
                    "alt_m": item.alt_m,
                    "autocontinue": item.autocontinue,
                },
            }
        )
    return features


def parse_geojson_mission(text: str, *, source: str = "mission") -> Mission:
    """Read the mission items stored in an auvmission GeoJSON (features with role "item")."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{source} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    features = doc.get("features") if isinstance(doc, dict) else None
    if not isinstance(features, list):
        raise InputError(f"{source}: not a GeoJSON FeatureCollection")
    rows = [
        f.get("properties") or {}
        for f in features
        if isinstance(f, dict) and (f.get("properties") or {}).get("role") == "item"
    ]
    if not rows:
        raise InputError(
            f'{source}: holds no mission items (features with role "item", as auvmission writes them)'
        )
    rows.sort(key=lambda p: p.get("seq", 0))
    items = []
    for p in rows:
        try:
            items.append(
                MissionItem(
                    int(p["command"]),
                    int(p["frame"]),
                    float(p["lat"]),
                    float(p["lon"]),
                    float(p["alt_m"]),
                    tuple(float(v) for v in p["params"]),  # type: ignore[arg-type]
                    bool(p.get("autocontinue", True)),
                )
            )
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{source}: mission item {p.get('seq')} is incomplete") from None
    return Mission(items[0], tuple(items[1:]))


# --- dispatch ------------------------------------------------------------------------------


def read_mission(path: str | Path) -> Mission:
    """Read a ``.waypoints``, ``.plan`` or auvmission ``.geojson`` mission file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MISSION_SUFFIXES:
        raise InputError(
            f"mission file {path} has an unknown type {suffix or '(none)'}: "
            f"use one of {', '.join(MISSION_SUFFIXES)}"
        )
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise InputError(f"cannot read mission file {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise InputError(f"mission file {path} is not a text file") from None
    if suffix == ".waypoints":
        return parse_waypoints(text, source=str(path))
    if suffix == ".plan":
        return parse_plan(text, source=str(path))
    return parse_geojson_mission(text, source=str(path))


def mission_text(mission: Mission, suffix: str, *, cruise_speed_mps: float) -> str:
    """The text of a mission file of the given type (``.waypoints``, ``.plan``, ``.geojson``)."""
    if suffix == ".waypoints":
        return waypoints_text(mission)
    if suffix == ".plan":
        return plan_text(mission, cruise_speed_mps=cruise_speed_mps)
    if suffix == ".geojson":
        return json.dumps({"type": "FeatureCollection", "features": item_features(mission)}, indent=1) + "\n"
    raise InputError(f"unknown mission file type {suffix!r}: use one of {', '.join(MISSION_SUFFIXES)}")


def write_mission(path: str | Path, mission: Mission, *, cruise_speed_mps: float) -> None:
    """Write a mission file atomically, the type chosen by the suffix."""
    path = Path(path)
    text = mission_text(mission, path.suffix.lower(), cruise_speed_mps=cruise_speed_mps)
    atomic_write_text(path, text)
