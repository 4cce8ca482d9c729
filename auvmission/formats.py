"""Mission files: QGC WPL 110 (``.waypoints``, ``.txt``), QGroundControl ``.plan`` and GeoJSON, read
and written so that what a file means is kept; every write is atomic (a temporary file in the same
folder, then a rename) and gets the permissions of a normal file (0666 less the umask).

What the readers keep and check (the formats are described in the README):

* every field is checked for type and finiteness; a bad one is one :class:`InputError` naming the
  file, the line (WPL: the file's own line number) or item, and the field;
* params 1-4 may be NaN (``nan`` in WPL, ``null`` in a ``.plan``: "unchanged"); they stay NaN;
* fence (``NAV_FENCE_*``, 5000-5004) and rally (``NAV_RALLY_POINT``, 5100) items go to
  ``Mission.fence`` and ``Mission.rally``, from WPL lines (ArduPilot writes fence and rally files
  as QGC WPL 110) and from a ``.plan``'s ``geoFence`` and ``rallyPoints``;
* WPL: ``#`` comments and blank lines are skipped; sequence numbers that repeat or skip are
  renumbered in file order with a warning (as pymavlink and MAVProxy load them); a header-only file
  is an empty mission;
* ``.plan``: the plan, mission, geofence, rally and survey versions are checked as QGroundControl
  checks them; old simple items (``coordinate`` + 4 params) are converted; DO_JUMP targets given
  as ``doJumpId`` become sequence numbers.

A writer that cannot keep something raises :class:`ConversionLoss` (an :class:`InputError`)
naming it; :func:`mission_text` checks every file it makes by reading it back.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from auvmission.errors import AuvMissionWarning, InputError
from auvmission.inputs import read_text
from auvmission.items import (
    AMSL_FRAMES,
    DO_JUMP,
    FAR_HOME_M,
    FENCE_CIRCLE_EXCLUSION,
    FENCE_CIRCLE_INCLUSION,
    FENCE_COMMANDS,
    FENCE_POLYGON_VERTEX_EXCLUSION,
    FENCE_POLYGON_VERTEX_INCLUSION,
    FENCE_RETURN_POINT,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    GLOBAL_FRAMES,
    RALLY_COMMANDS,
    RALLY_POINT,
    RELATIVE_FRAMES,
    TERRAIN_FRAMES,
    UNSET_HOME,
    Mission,
    MissionItem,
    command_name,
    home_distance_m,
)
from auvmission.outputs import write_file

__all__ = [
    "COMPLEX_ITEM_VERSIONS",
    "MISSION_SUFFIXES",
    "PLAN_ALTITUDE_MODES",
    "PLAN_FENCE_SHAPE_VERSION",
    "PLAN_FENCE_VERSION",
    "PLAN_FILE_VERSION",
    "PLAN_MISSION_VERSION",
    "PLAN_RALLY_VERSION",
    "WPL_HEADER",
    "WPL_SUFFIXES",
    "ConversionLoss",
    "atomic_write_bytes",
    "atomic_write_text",
    "geojson_text",
    "item_features",
    "mission_differences",
    "mission_text",
    "parse_geojson_mission",
    "parse_plan",
    "parse_waypoints",
    "plan_document",
    "plan_text",
    "read_mission",
    "warn_far_home",
    "waypoints_text",
    "write_mission",
]

MISSION_SUFFIXES = (".waypoints", ".txt", ".plan", ".geojson")
WPL_SUFFIXES = (".waypoints", ".txt")
WPL_HEADER = "QGC WPL 110"

#: QGroundControl's versions: the plan file, its mission, geofence and rally objects.
PLAN_FILE_VERSION = 1
PLAN_MISSION_VERSION = 2
PLAN_FENCE_VERSION = 2
PLAN_RALLY_VERSION = 2
PLAN_FENCE_SHAPE_VERSION = 1
#: Complex items QGroundControl loads, with the versions it accepts.
COMPLEX_ITEM_VERSIONS = {"survey": (2, 5), "CorridorScan": (2, 2), "StructureScan": (2, 3)}
#: QGroundControl's AltitudeMode of a frame (1 relative, 2 absolute, 4 terrain frame).
PLAN_ALTITUDE_MODES = {
    **dict.fromkeys(RELATIVE_FRAMES, 1),
    **dict.fromkeys(AMSL_FRAMES, 2),
    **dict.fromkeys(TERRAIN_FRAMES, 4),
}


class ConversionLoss(InputError):
    """A mission cannot be written in the asked format without changing what it means."""


# --- atomic writes -------------------------------------------------------------------------


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a text file (UTF-8, ``\\n`` line ends) so that it is either complete or as it was;
    see :func:`auvmission.outputs.write_file` (errors are :class:`~auvmission.errors.OutputError`)."""
    write_file(path, text)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Binary counterpart of :func:`atomic_write_text`."""
    write_file(path, data)


# --- field checks --------------------------------------------------------------------------

_INT = re.compile(r"[+-]?[0-9]{1,10}")
_FLOAT = re.compile(
    r"[+-]?([0-9]{1,400}(\.[0-9]{0,400})?|\.[0-9]{1,400})([eE][+-]?[0-9]{1,4})?|[+-]?nan", re.IGNORECASE
)

#: (name, lowest, highest) of the WPL integer fields.
_WPL_INTS = {0: ("seq", 0, 65535), 1: ("current", 0, 255), 2: ("frame", 0, 255), 3: ("command", 0, 65535)}
_WPL_FLOATS = ("param1", "param2", "param3", "param4", "x (param5)", "y (param6)", "z (param7)")


def _wpl_int(text: str, index: int, where: str) -> int:
    name, lo, hi = _WPL_INTS.get(index, ("autocontinue", 0, 255))
    if not _INT.fullmatch(text) or not lo <= int(text) <= hi:
        raise InputError(f"{where}: {name} {text[:20]!r} is not a whole number in [{lo}, {hi}]")
    return int(text)


def _wpl_float(text: str, name: str, where: str) -> float:
    if not _FLOAT.fullmatch(text):
        raise InputError(f"{where}: {name} {text[:20]!r} is not a number")
    value = float(text)
    if math.isinf(value):
        raise InputError(f"{where}: {name} {text[:20]!r} is not finite")
    return value


def _json_number(value: Any, name: str, where: str, *, allow_null: bool = False) -> float:
    """A finite JSON number (``null`` -> NaN when allowed); bools are not numbers."""
    if value is None and allow_null:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{where}: {name} must be a number, not {_json_kind(value)}")
    if isinstance(value, int) and abs(value) > 1e300:
        raise InputError(f"{where}: {name} is too large")
    if not math.isfinite(value):
        raise InputError(f"{where}: {name} must be finite")
    return float(value)


def _json_int(value: Any, name: str, where: str, lo: int, hi: int) -> int:
    number = _json_number(value, name, where)
    if not number.is_integer() or not lo <= number <= hi:
        raise InputError(f"{where}: {name} {value!r} is not a whole number in [{lo}, {hi}]")
    return int(number)


def _json_kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    names: dict[type, str] = {dict: "an object", list: "an array", str: "a string"}
    return names.get(type(value), repr(value)[:20])


def _item(where: str, *args: Any, **kwargs: Any) -> MissionItem:
    """A MissionItem whose own checks name the file and line or item."""
    try:
        return MissionItem(*args, **kwargs)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def _num(value: float) -> str:
    """Shortest text that reads back as the same float (NaN as ``nan``, as pymavlink writes it)."""
    if math.isnan(value):
        return "nan"
    value = float(value) + 0.0  # folds -0.0 into 0.0
    if value.is_integer() and abs(value) < 1e15:
        return f"{value:.1f}"
    return repr(value)


def _plain(value: float) -> str:
    """A plain number in x/y (MAV_FRAME_MISSION): 10 decimals when exact, else in full."""
    fixed = f"{value + 0.0:.10f}"
    return fixed if float(fixed) == value else repr(value)


def _coordinate(value: float) -> str:
    """Latitude or longitude of a WPL line: 10 decimals (about 0.01 mm)."""
    return f"{value + 0.0:.10f}"


# --- QGC WPL 110 ---------------------------------------------------------------------------


def _wpl_lines(items: Iterable[MissionItem], *, home_first: bool) -> list[str]:
    lines = [WPL_HEADER]
    for seq, item in enumerate(items):
        fields = [
            str(seq),
            "1" if seq == 0 and home_first else "0",
            str(item.frame),
            str(item.command),
            *(_num(p) for p in item.params),
            _coordinate(item.lat_deg) if item.frame in GLOBAL_FRAMES else _plain(item.lat_deg),
            _coordinate(item.lon_deg) if item.frame in GLOBAL_FRAMES else _plain(item.lon_deg),
            _num(item.alt_m),
            "1" if item.autocontinue else "0",
        ]
        lines.append("\t".join(fields))
    return lines


def waypoints_text(mission: Mission) -> str:
    """The mission as QGC WPL 110: 12 tab-separated fields a line, home first.

    A WPL file holds one MAVLink mission type, as ArduPilot and MAVProxy write them: a mission
    (home first), or a fence, or rally points. A mission that holds more than one raises
    :class:`ConversionLoss`.
    """
    kinds = [
        name
        for name, present in (
            ("mission items", bool(mission.items) or mission.home_set),
            (f"{len(mission.fence)} fence items", bool(mission.fence)),
            (f"{len(mission.rally)} rally points", bool(mission.rally)),
        )
        if present
    ]
    if len(kinds) > 1:
        raise ConversionLoss(
            "a QGC WPL file holds one mission type, and this mission holds "
            + " and ".join(kinds)
            + ": write a .plan or .geojson, or leave the fence and rally points out (convert --drop-fence, "
            "--drop-rally; download --only)"
        )
    if mission.fence:
        return "\n".join(_wpl_lines(mission.fence, home_first=False)) + "\n"
    if mission.rally:
        return "\n".join(_wpl_lines(mission.rally, home_first=False)) + "\n"
    if not mission.items and not mission.home_set:
        return WPL_HEADER + "\n"
    return "\n".join(_wpl_lines(mission.all_items, home_first=True)) + "\n"


def parse_waypoints(text: str, *, source: str = "mission") -> Mission:
    """Read QGC WPL 110 text (tabs or spaces between the 12 fields; ``#`` comments and blank
    lines skipped). Line 0 is home, unless the file is a fence or rally file."""
    rows = [
        (number, line.strip())
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not rows or not rows[0][1].startswith("QGC WPL"):
        raise InputError(f"{source}: not a QGC WPL file (the first line must be 'QGC WPL 110')")
    version = rows[0][1].split()[-1]
    if rows[0][1].split() != ["QGC", "WPL", "110"]:
        raise InputError(f"{source}: QGC WPL version {version[:20]!r} is not supported (use 110)")
    parsed: list[tuple[int, int, MissionItem]] = []  # (line, seq, item)
    for line_no, line in rows[1:]:
        where = f"{source}, line {line_no}"
        fields = line.split("\t") if "\t" in line else line.split()
        fields = [f.strip() for f in fields]
        if len(fields) != 12:
            raise InputError(f"{where}: expected 12 fields, found {len(fields)}")
        seq, _current, frame, command = (_wpl_int(fields[k], k, where) for k in range(4))
        values = [_wpl_float(f, name, where) for f, name in zip(fields[4:11], _WPL_FLOATS, strict=True)]
        autocontinue = _wpl_int(fields[11], 11, where) != 0
        item = _item(where, command, frame, values[4], values[5], values[6], tuple(values[:4]), autocontinue)
        parsed.append((line_no, seq, item))
    bad = [(number, seq, k) for k, (number, seq, _) in enumerate(parsed) if seq != k]
    if bad:
        first_line, seq, k = bad[0]
        jump = next((number for number, _, it in parsed if it.command == DO_JUMP), None)
        if jump is not None:
            raise InputError(
                f"{source}: line {first_line} has sequence number {seq} where {k} was expected, and the "
                f"DO_JUMP of line {jump} names its target by sequence number: renumbering would change "
                "where it jumps; number the items 0, 1, 2, ... in file order"
            )
        warnings.warn(
            f"{source}: line {first_line} has sequence number {seq} where {k} was expected "
            f"({len(bad)} such lines); the items are numbered in file order, as pymavlink and "
            "MAVProxy load them",
            AuvMissionWarning,
            stacklevel=2,
        )
    return _split_types(parsed, source)


def _split_types(parsed: list[tuple[int, int, MissionItem]], source: str) -> Mission:
    """Home, mission items, fence and rally from WPL lines in file order."""
    if not parsed:
        return Mission()
    fence = [it for _, _, it in parsed if it.command in FENCE_COMMANDS]
    rally = [it for _, _, it in parsed if it.command in RALLY_COMMANDS]
    first = parsed[0][2]
    if first.command in FENCE_COMMANDS or first.command in RALLY_COMMANDS:
        stray = next(
            ((ln, it) for ln, _, it in parsed if it.command not in FENCE_COMMANDS | RALLY_COMMANDS), None
        )
        if stray is not None:
            raise InputError(
                f"{source}, line {stray[0]}: {command_name(stray[1].command)} in a fence or rally file "
                "(its first item is not a home); a file holds one mission type"
            )
        return Mission(fence=tuple(fence), rally=tuple(rally))
    items = tuple(it for _, _, it in parsed[1:] if it.command not in FENCE_COMMANDS | RALLY_COMMANDS)
    return Mission(first, items, tuple(fence), tuple(rally))


# --- QGroundControl .plan ------------------------------------------------------------------


def _json_param(value: float) -> float | None:
    return None if math.isnan(value) else value


def _plan_fence(fence: tuple[MissionItem, ...]) -> dict[str, Any]:
    """Fence items as a QGroundControl geoFence object (polygons, circles, breach return)."""
    polygons: list[dict[str, Any]] = []
    circles: list[dict[str, Any]] = []
    doc: dict[str, Any] = {"circles": circles, "polygons": polygons, "version": PLAN_FENCE_VERSION}
    k = 0
    while k < len(fence):
        item = fence[k]
        if item.command in (FENCE_POLYGON_VERTEX_INCLUSION, FENCE_POLYGON_VERTEX_EXCLUSION):
            count = int(item.params[0]) if item.params[0] >= 3 and item.params[0].is_integer() else 0
            group = fence[k : k + count]
            if count < 3 or len(group) < count or any(g.command != item.command for g in group):
                raise ConversionLoss(
                    f"fence item {k}: a polygon vertex whose param1 ({item.params[0]:g}) is not the "
                    "vertex count of a polygon that follows it; a .plan cannot hold it"
                )
            polygons.append(
                {
                    "inclusion": item.command == FENCE_POLYGON_VERTEX_INCLUSION,
                    "polygon": [[g.lat_deg, g.lon_deg] for g in group],
                    "version": PLAN_FENCE_SHAPE_VERSION,
                }
            )
            k += count
        elif item.command in (FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION):
            circles.append(
                {
                    "circle": {"center": [item.lat_deg, item.lon_deg], "radius": item.params[0]},
                    "inclusion": item.command == FENCE_CIRCLE_INCLUSION,
                    "version": PLAN_FENCE_SHAPE_VERSION,
                }
            )
            k += 1
        else:  # FENCE_RETURN_POINT
            doc["breachReturn"] = [item.lat_deg, item.lon_deg, item.alt_m]
            k += 1
    return doc


def plan_document(mission: Mission, *, cruise_speed_mps: float) -> dict[str, Any]:
    """The mission as a QGroundControl plan (JSON object); NaN params are written as null."""
    items = []
    for number, item in enumerate(mission.items, start=1):
        entry: dict[str, Any] = {
            "autoContinue": item.autocontinue,
            "command": item.command,
            "doJumpId": number,
            "frame": item.frame,
            "params": [_json_param(p) for p in (*item.params, item.lat_deg, item.lon_deg, item.alt_m)],
            "type": "SimpleItem",
        }
        if item.frame in PLAN_ALTITUDE_MODES:
            entry["AMSLAltAboveTerrain"] = None
            entry["Altitude"] = _json_param(item.alt_m)
            entry["AltitudeMode"] = PLAN_ALTITUDE_MODES[item.frame]
        items.append(entry)
    modes = {e["AltitudeMode"] for e in items if "AltitudeMode" in e}
    home = mission.home
    return {
        "fileType": "Plan",
        "geoFence": _plan_fence(mission.fence),
        "groundStation": "auvmission",
        "mission": {
            "cruiseSpeed": cruise_speed_mps,
            "firmwareType": 3,
            "globalPlanAltitudeMode": modes.pop() if len(modes) == 1 else 0,  # 0: mixed
            "hoverSpeed": cruise_speed_mps,
            "items": items,
            "plannedHomePosition": [home.lat_deg, home.lon_deg, home.alt_m],
            "vehicleType": 12,
            "version": PLAN_MISSION_VERSION,
        },
        "rallyPoints": {
            "points": [[r.lat_deg, r.lon_deg, r.alt_m] for r in mission.rally],
            "version": PLAN_RALLY_VERSION,
        },
        "version": PLAN_FILE_VERSION,
    }


def plan_text(mission: Mission, *, cruise_speed_mps: float) -> str:
    """The text of a QGroundControl ``.plan`` file of the mission (see :func:`plan_document`)."""
    doc = plan_document(mission, cruise_speed_mps=cruise_speed_mps)
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def _load_json(text: str, source: str) -> Any:
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise InputError(f"{source} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    except (ValueError, RecursionError) as exc:
        raise InputError(f"{source} is not valid JSON: {exc}") from None


def _plan_simple_item(entry: dict[str, Any], where: str) -> tuple[MissionItem, int | None]:
    """A SimpleItem (``params`` of 7, or the old ``coordinate`` + 4 params) and its doJumpId."""
    command = _json_int(entry.get("command"), "command", where, 0, 65535)
    frame = _json_int(entry.get("frame", FRAME_GLOBAL_RELATIVE_ALT), "frame", where, 0, 255)
    auto = entry.get("autoContinue", True)
    if not isinstance(auto, bool):
        raise InputError(f"{where}: autoContinue must be true or false, not {_json_kind(auto)}")
    raw = entry.get("params")
    coordinate = entry.get("coordinate")
    if coordinate is not None:  # QGroundControl's older form: params 1-4 and a coordinate
        if not isinstance(coordinate, list) or len(coordinate) != 3:
            raise InputError(f"{where}: coordinate must be [lat, lon, alt]")
        if raw is None:
            raw = [entry.get(f"param{k}", 0.0) for k in range(1, 5)]
        if not isinstance(raw, list) or len(raw) != 4:
            raise InputError(f"{where}: an item with a coordinate needs 4 params")
        raw = [*raw, *coordinate]
    if not isinstance(raw, list) or len(raw) != 7:
        raise InputError(f"{where}: params must be an array of 7 numbers or nulls")
    names = ("param1", "param2", "param3", "param4", "param5 (x)", "param6 (y)", "param7 (z)")
    values = [_json_number(v, n, where, allow_null=True) for v, n in zip(raw, names, strict=True)]
    jump_id = entry.get("doJumpId")
    jump = None if jump_id is None else _json_int(jump_id, "doJumpId", where, 0, 2**31 - 1)
    item = _item(where, command, frame, values[4], values[5], values[6], tuple(values[:4]), auto)
    return item, jump


def _plan_items(entries: Any, where: str, out: list[tuple[MissionItem, int | None, str]]) -> None:
    if not isinstance(entries, list):
        raise InputError(f"{where}: items must be an array, not {_json_kind(entries)}")
    for number, entry in enumerate(entries, start=1):
        here = f"{where}, item {number}"
        if not isinstance(entry, dict):
            raise InputError(f"{here}: not an object")
        kind = entry.get("type")
        if kind in ("SimpleItem", "missionItem"):
            item, jump = _plan_simple_item(entry, here)
            out.append((item, jump, here))
        elif kind == "ComplexItem":
            complex_type = entry.get("complexItemType")
            if isinstance(complex_type, str) and complex_type in COMPLEX_ITEM_VERSIONS:
                lo, hi = COMPLEX_ITEM_VERSIONS[complex_type]
                version = entry.get("version")
                if (
                    isinstance(version, bool)
                    or not isinstance(version, int | float)
                    or not lo <= version <= hi
                ):
                    raise InputError(
                        f"{here}: {complex_type} items of version {version!r} are not supported "
                        f"(QGroundControl reads versions {lo} to {hi})"
                    )
            transect = entry.get("TransectStyleComplexItem")
            nested = transect.get("Items") if isinstance(transect, dict) else None
            if not isinstance(nested, list):
                raise InputError(
                    f"{here}: complex item {str(complex_type)[:40]!r} holds no generated items; "
                    "save it from QGroundControl after the survey is generated"
                )
            _plan_items(nested, here, out)
        else:
            raise InputError(f"{here}: unknown item type {str(kind)[:40]!r}")


def _version(obj: dict[str, Any], expected: int, what: str, source: str) -> int | float | None:
    version = obj.get("version")
    if isinstance(version, bool) or not isinstance(version, int | float) or version != expected:
        raise InputError(
            f"{source}: {what} version {version!r} is not supported (QGroundControl reads {expected})"
        )
    return version


def _plan_geofence(doc: Any, source: str) -> list[MissionItem]:
    if doc is None:
        return []
    where = f"{source}, geoFence"
    if not isinstance(doc, dict):
        raise InputError(f"{where}: must be an object, not {_json_kind(doc)}")
    if doc.get("version") == 1:
        if doc.get("polygons") or doc.get("circles"):
            warnings.warn(
                f"{where}: version 1 is ignored, as QGroundControl ignores it (the fence is not read)",
                AuvMissionWarning,
                stacklevel=3,
            )
        return []
    _version(doc, PLAN_FENCE_VERSION, "geoFence", source)
    fence: list[MissionItem] = []
    polygons, circles = doc.get("polygons", []), doc.get("circles", [])
    for key, value in (("polygons", polygons), ("circles", circles)):
        if not isinstance(value, list):
            raise InputError(f"{where}: {key} must be an array, not {_json_kind(value)}")
    for n, poly in enumerate(polygons, start=1):
        here = f"{where}, polygon {n}"
        if not isinstance(poly, dict) or not isinstance(poly.get("inclusion"), bool):
            raise InputError(f"{here}: needs inclusion (true or false) and polygon")
        _version(poly, PLAN_FENCE_SHAPE_VERSION, "geoFence polygon", here)
        points = poly.get("polygon")
        if not isinstance(points, list) or len(points) < 3:
            raise InputError(f"{here}: polygon must hold at least 3 [lat, lon] vertices")
        command = FENCE_POLYGON_VERTEX_INCLUSION if poly["inclusion"] else FENCE_POLYGON_VERTEX_EXCLUSION
        for point in points:
            lat, lon = _plan_latlon(point, here)
            fence.append(
                _item(here, command, FRAME_GLOBAL, lat, lon, 0.0, (float(len(points)), 0.0, 0.0, 0.0))
            )
    for n, circle in enumerate(circles, start=1):
        here = f"{where}, circle {n}"
        if not isinstance(circle, dict) or not isinstance(circle.get("inclusion"), bool):
            raise InputError(f"{here}: needs inclusion (true or false) and circle")
        _version(circle, PLAN_FENCE_SHAPE_VERSION, "geoFence circle", here)
        body = circle.get("circle")
        if not isinstance(body, dict):
            raise InputError(f"{here}: circle must be an object with center and radius")
        lat, lon = _plan_latlon(body.get("center"), here)
        radius = _json_number(body.get("radius"), "radius", here)
        if radius <= 0:
            raise InputError(f"{here}: radius must be positive")
        command = FENCE_CIRCLE_INCLUSION if circle["inclusion"] else FENCE_CIRCLE_EXCLUSION
        fence.append(_item(here, command, FRAME_GLOBAL, lat, lon, 0.0, (radius, 0.0, 0.0, 0.0)))
    if "breachReturn" in doc:
        point = doc["breachReturn"]
        if not isinstance(point, list) or len(point) != 3:
            raise InputError(f"{where}: breachReturn must be [lat, lon, alt]")
        lat, lon = _plan_latlon(point[:2], where)
        alt = _json_number(point[2], "breachReturn altitude", where)
        fence.append(_item(where, FENCE_RETURN_POINT, FRAME_GLOBAL_RELATIVE_ALT, lat, lon, alt))
    return fence


def _plan_latlon(point: Any, where: str) -> tuple[float, float]:
    if not isinstance(point, list) or len(point) not in (2, 3):
        raise InputError(f"{where}: a point must be [lat, lon]")
    return _json_number(point[0], "latitude", where), _json_number(point[1], "longitude", where)


def _plan_rally(doc: Any, source: str) -> list[MissionItem]:
    if doc is None:
        return []
    where = f"{source}, rallyPoints"
    if not isinstance(doc, dict):
        raise InputError(f"{where}: must be an object, not {_json_kind(doc)}")
    if doc.get("version") == 1:
        if doc.get("points"):
            warnings.warn(
                f"{where}: version 1 is ignored, as QGroundControl ignores it (the points are not read)",
                AuvMissionWarning,
                stacklevel=3,
            )
        return []
    _version(doc, PLAN_RALLY_VERSION, "rallyPoints", source)
    points = doc.get("points", [])
    if not isinstance(points, list):
        raise InputError(f"{where}: points must be an array, not {_json_kind(points)}")
    rally = []
    for n, point in enumerate(points, start=1):
        here = f"{where}, point {n}"
        if not isinstance(point, list) or len(point) != 3:
            raise InputError(f"{here}: a rally point must be [lat, lon, alt]")
        lat, lon = _plan_latlon(point[:2], here)
        alt = _json_number(point[2], "altitude", here)
        rally.append(_item(here, RALLY_POINT, FRAME_GLOBAL_RELATIVE_ALT, lat, lon, alt))
    return rally


def parse_plan(text: str, *, source: str = "mission") -> Mission:
    """Read a QGroundControl plan; complex survey items are expanded into their items."""
    doc = _load_json(text, source)
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise InputError(f'{source}: not a QGroundControl plan (fileType must be "Plan")')
    _version(doc, PLAN_FILE_VERSION, "plan file", source)
    mission = doc.get("mission")
    if not isinstance(mission, dict):
        raise InputError(f"{source}: the plan has no mission object")
    _version(mission, PLAN_MISSION_VERSION, "mission", source)
    home = mission.get("plannedHomePosition")
    if not (isinstance(home, list) and len(home) == 3):
        raise InputError(f"{source}: plannedHomePosition must be [lat, lon, alt]")
    lat, lon, alt = (_json_number(v, "plannedHomePosition", source) for v in home)
    if "items" not in mission:
        raise InputError(f"{source}: the mission has no items array")
    entries: list[tuple[MissionItem, int | None, str]] = []
    _plan_items(mission["items"], source, entries)
    seq_of = {jump: seq for seq, (_, jump, _) in enumerate(entries, start=1) if jump is not None}
    items = []
    for item, _, where in entries:
        if item.command == DO_JUMP and not math.isnan(item.params[0]):
            target = seq_of.get(int(item.params[0]))
            if target is None or not item.params[0].is_integer():
                raise InputError(f"{where}: DO_JUMP to doJumpId {item.params[0]:g}, which no item has")
            item = _item(
                where, item.command, item.frame, item.lat_deg, item.lon_deg, item.alt_m,
                (float(target), *item.params[1:]), item.autocontinue,
            )  # fmt: skip
        items.append(item)
    home_item = _item(f"{source}, plannedHomePosition", 16, FRAME_GLOBAL, lat, lon, alt)
    fence = _plan_geofence(doc.get("geoFence"), source)
    rally = _plan_rally(doc.get("rallyPoints"), source)
    return Mission(home_item, tuple(items), tuple(fence), tuple(rally))


# --- GeoJSON -------------------------------------------------------------------------------


def _feature(item: MissionItem, role: str, seq: int, *, located: bool) -> dict[str, Any]:
    return {
        "type": "Feature",
        "geometry": {"type": "Point", "coordinates": [item.lon_deg, item.lat_deg]} if located else None,
        "properties": {
            "role": role,
            "seq": seq,
            "command": item.command,
            "frame": item.frame,
            "params": [_json_param(p) for p in item.params],
            "lat": item.lat_deg,
            "lon": item.lon_deg,
            "alt_m": _json_param(item.alt_m),
            "autocontinue": item.autocontinue,
        },
    }


def item_features(mission: Mission) -> list[dict[str, Any]]:
    """One GeoJSON Point feature per mission item (role ``item``, home first), fence item (role
    ``fence``) and rally point (``rally``); null geometry for items without a position."""
    features = []
    for seq, item in enumerate(mission.all_items):
        located = item.frame in GLOBAL_FRAMES and (seq > 0 or mission.home_set)
        features.append(_feature(item, "item", seq, located=located))
    for role, group in (("fence", mission.fence), ("rally", mission.rally)):
        features.extend(_feature(it, role, seq, located=True) for seq, it in enumerate(group))
    return features


def parse_geojson_mission(text: str, *, source: str = "mission") -> Mission:
    """Read the mission items stored in an auvmission GeoJSON (features with role "item",
    "fence" or "rally")."""
    doc = _load_json(text, source)
    features = doc.get("features") if isinstance(doc, dict) else None
    if not isinstance(features, list):
        raise InputError(f"{source}: not a GeoJSON FeatureCollection")
    groups: dict[str, list[tuple[int, MissionItem]]] = {"item": [], "fence": [], "rally": []}
    for feature in features:
        props = feature.get("properties") if isinstance(feature, dict) else None
        if (
            not isinstance(props, dict)
            or not isinstance(props.get("role"), str)
            or props["role"] not in groups
        ):
            continue
        where = f"{source}, {props['role']} feature {len(groups[props['role']]) + 1}"
        params = props.get("params")
        if not isinstance(params, list) or len(params) != 4:
            raise InputError(f"{where}: params must be an array of 4 numbers or nulls")
        auto = props.get("autocontinue", True)
        if not isinstance(auto, bool):
            raise InputError(f"{where}: autocontinue must be true or false")
        item = _item(
            where,
            _json_int(props.get("command"), "command", where, 0, 65535),
            _json_int(props.get("frame"), "frame", where, 0, 255),
            _json_number(props.get("lat"), "lat", where),
            _json_number(props.get("lon"), "lon", where),
            _json_number(props.get("alt_m"), "alt_m", where, allow_null=True),
            tuple(_json_number(v, f"param{k}", where, allow_null=True) for k, v in enumerate(params, 1)),
            auto,
        )
        groups[props["role"]].append((_json_int(props.get("seq"), "seq", where, 0, 2**31 - 1), item))
    if not any(groups.values()):
        raise InputError(
            f'{source}: holds no mission items (features with role "item", as auvmission writes them)'
        )
    for role, group in groups.items():
        seqs = sorted(seq for seq, _ in group)
        if seqs != list(range(len(seqs))):
            missing = sorted(set(range(len(seqs))) - set(seqs))
            what = f"seq {missing[0]} is missing" if missing else "a seq is repeated"
            note = " (seq 0 is home)" if role == "item" and missing[:1] == [0] else ""
            raise InputError(
                f'{source}: the features with role "{role}" must have seq 0 to {len(seqs) - 1}, '
                f"each once; {what}{note}"
            )
    ordered = {k: [it for _, it in sorted(v, key=lambda pair: pair[0])] for k, v in groups.items()}
    items = ordered["item"]
    home = items[0] if items else UNSET_HOME
    return Mission(home, tuple(items[1:]), tuple(ordered["fence"]), tuple(ordered["rally"]))


def geojson_text(mission: Mission) -> str:
    """The text of an auvmission GeoJSON mission: one feature an item (see :func:`item_features`)."""
    doc = {"type": "FeatureCollection", "features": item_features(mission)}
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"


# --- comparing what two missions mean ------------------------------------------------------


def _same_value(a: float, b: float, tol: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tol


def _item_differences(a: MissionItem, b: MissionItem, *, shape_only: bool) -> list[str]:
    out = []
    if a.command != b.command:
        out.append(f"command {command_name(b.command)} instead of {command_name(a.command)}")
    if not shape_only and a.frame != b.frame:
        out.append(f"frame {b.frame} instead of {a.frame}")
    tol = 1e-9 if a.frame in GLOBAL_FRAMES else 1e-9 * max(1.0, abs(a.lat_deg), abs(a.lon_deg))
    if not (_same_value(a.lat_deg, b.lat_deg, tol) and _same_value(a.lon_deg, b.lon_deg, tol)):
        out.append(f"x/y {b.lat_deg!r}, {b.lon_deg!r} instead of {a.lat_deg!r}, {a.lon_deg!r}")
    if not shape_only and not _same_value(a.alt_m, b.alt_m, 1e-6):
        out.append(f"altitude {b.alt_m!r} instead of {a.alt_m!r}")
    params = range(1) if shape_only else range(4)
    for k in params:
        if not _same_value(a.params[k], b.params[k], 1e-9 * max(1.0, abs(a.params[k]))):
            out.append(f"param{k + 1} {b.params[k]!r} instead of {a.params[k]!r}")
    if not shape_only and a.autocontinue != b.autocontinue:
        out.append("autocontinue differs")
    return out


def mission_differences(original: Mission, copy: Mission) -> list[str]:
    """What ``copy`` means differently from ``original`` (empty when they mean the same).

    Home is compared only when set (0, 0 is "not set" in every format). Fence vertices and
    circles are compared by command, position and param1 (the vertex count or radius): MAVLink
    gives them no altitude and no other parameter.
    """
    problems: list[str] = []
    if original.home_set or copy.home_set:
        problems += [f"home: {d}" for d in _item_differences(original.home, copy.home, shape_only=True)]
        if not _same_value(original.home.alt_m, copy.home.alt_m, 1e-6):
            problems.append(f"home altitude {copy.home.alt_m!r} instead of {original.home.alt_m!r}")
    for name, a_items, b_items in (
        ("mission item", original.items, copy.items),
        ("fence item", original.fence, copy.fence),
        ("rally point", original.rally, copy.rally),
    ):
        if len(a_items) != len(b_items):
            problems.append(f"{len(b_items)} {name}s instead of {len(a_items)}")
            continue
        for k, (a, b) in enumerate(zip(a_items, b_items, strict=True)):
            shape = name == "fence item" and a.command != FENCE_RETURN_POINT
            if shape:
                extra = [p for p in (*a.params[1:], a.alt_m) if not (p == 0.0 or math.isnan(p))]
                if extra:
                    problems.append(f"{name} {k}: its params 2-4 and altitude ({extra}) have no place")
            problems += [
                f"{name} {k + (name == 'mission item')}: {d}"
                for d in _item_differences(a, b, shape_only=shape)
            ]
    return problems


# --- dispatch ------------------------------------------------------------------------------


def read_mission(path: str | Path) -> Mission:
    """Read a ``.waypoints``/``.txt`` (QGC WPL 110), ``.plan`` or auvmission ``.geojson`` file.

    Parameters
    ----------
    path
        The mission file; its suffix chooses the reader.

    Returns
    -------
    Mission
        Home, the mission items, the geofence and the rally points the file holds.

    Raises
    ------
    InputError
        When the file cannot be read or is not a valid mission of its type (the message names
        the line or item).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from auvmission.items import Mission, MissionItem, waypoint
    >>> home = MissionItem(16, 0, 43.0, 5.0, 0.0)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "m.waypoints"
    >>> mission = Mission(home, (waypoint(43.001, 5.0, 10.0, acceptance_m=2.0),))
    >>> write_mission(path, mission, cruise_speed_mps=1.5)
    >>> read_mission(path).items[0].alt_m
    -10.0
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MISSION_SUFFIXES:
        raise InputError(
            f"mission file {path} has an unknown type {suffix or '(none)'}: "
            f"use one of {', '.join(MISSION_SUFFIXES)}"
        )
    text = read_text(path, what="mission file")  # a regular file of UTF-8 text, size bounded
    if suffix in WPL_SUFFIXES:
        mission = parse_waypoints(text, source=str(path))
    elif suffix == ".plan":
        mission = parse_plan(text, source=str(path))
    else:
        mission = parse_geojson_mission(text, source=str(path))
    warn_far_home(mission, str(path))
    return mission


def warn_far_home(mission: Mission, source: str) -> None:
    """Warn when home is so far from the mission that it cannot be where the vehicle starts."""
    distance = home_distance_m(mission)
    if distance is not None and distance > FAR_HOME_M:
        home = mission.home
        warnings.warn(
            f"{source}: home ({home.lat_deg:.5f}, {home.lon_deg:.5f}) is {distance / 1000:,.0f} km from "
            "the nearest waypoint; it is kept as home and used for nothing else (the mission is flown "
            "from its first waypoint, in that waypoint's UTM zone)",
            AuvMissionWarning,
            stacklevel=3,
        )


def mission_text(mission: Mission, suffix: str, *, cruise_speed_mps: float) -> str:
    """The text of a mission file of the given type, checked by reading it back: a format that
    cannot keep what the mission means raises :class:`ConversionLoss` naming what it would lose."""
    suffix = suffix.lower()
    if suffix in WPL_SUFFIXES:
        text, back = waypoints_text(mission), parse_waypoints
    elif suffix == ".plan":
        text, back = plan_text(mission, cruise_speed_mps=cruise_speed_mps), parse_plan
    elif suffix == ".geojson":
        text, back = geojson_text(mission), parse_geojson_mission
    else:
        raise InputError(f"unknown mission file type {suffix!r}: use one of {', '.join(MISSION_SUFFIXES)}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AuvMissionWarning)
        problems = mission_differences(mission, back(text, source=f"the {suffix} file"))
    if problems:
        more = f" (and {len(problems) - 3} more)" if len(problems) > 3 else ""
        raise ConversionLoss(f"a {suffix} file cannot keep this mission: " + "; ".join(problems[:3]) + more)
    return text


def write_mission(path: str | Path, mission: Mission, *, cruise_speed_mps: float) -> None:
    """Write a mission file atomically, the type chosen by the suffix (see :func:`mission_text`).

    Parameters
    ----------
    path
        The file to write: ``.waypoints``/``.txt``, ``.plan`` or ``.geojson``. It is written to a
        temporary file beside it and renamed over it, so it is never half-written.
    mission
        The mission to write.
    cruise_speed_mps
        The vehicle's cruise speed (the ``.plan`` format records it).

    Raises
    ------
    InputError
        When the suffix is not a mission type, or the format cannot hold what the mission holds.
    """
    path = Path(path)
    text = mission_text(mission, path.suffix, cruise_speed_mps=cruise_speed_mps)
    atomic_write_text(path, text)
