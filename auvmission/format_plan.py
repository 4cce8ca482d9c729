"""QGroundControl ``.plan`` mission files: the document (mission, geofence, rally points) and its
parser, with QGroundControl's version checks; see :mod:`auvmission.formats`."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings
from collections.abc import Mapping
from typing import Any

from auvmission.arguments import positive_number
from auvmission.errors import AuvMissionWarning, InputError
from auvmission.format_fields import (
    ConversionLoss,
    checked_item,
    json_float_or_none,
    json_int,
    json_kind,
    json_number,
    json_param,
    parse_json,
)
from auvmission.items import (
    AMSL_FRAMES,
    DO_JUMP,
    FENCE_CIRCLE_EXCLUSION,
    FENCE_CIRCLE_INCLUSION,
    FENCE_POLYGON_VERTEX_EXCLUSION,
    FENCE_POLYGON_VERTEX_INCLUSION,
    FENCE_RETURN_POINT,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    HOME_COMMANDS,
    NAV_COMMANDS,
    NAV_WAYPOINT,
    POSITIONAL_DO_COMMANDS,
    RALLY_POINT,
    RELATIVE_FRAMES,
    TERRAIN_FRAMES,
    Mission,
    MissionItem,
    command_name,
    counted,
)

__all__ = [
    "COMPLEX_ITEM_VERSIONS",
    "PLAN_ALTITUDE_MODES",
    "PLAN_FENCE_SHAPE_VERSION",
    "PLAN_FENCE_VERSION",
    "PLAN_FILE_VERSION",
    "PLAN_MISSION_VERSION",
    "PLAN_RALLY_VERSION",
    "PLAN_SETTINGS",
    "parse_plan",
    "plan_document",
    "plan_editing_losses",
    "plan_mission",
    "plan_settings",
    "plan_settings_changes",
    "plan_settings_lost",
    "plan_text",
    "unread_plan_settings",
    "written_plan_settings",
]


#: QGroundControl's versions: the plan file, its mission, geofence and rally objects.
PLAN_FILE_VERSION = 1


PLAN_MISSION_VERSION = 2


PLAN_FENCE_VERSION = 2


PLAN_RALLY_VERSION = 2


PLAN_FENCE_SHAPE_VERSION = 1


#: Complex items QGroundControl loads, with the versions it accepts.
COMPLEX_ITEM_VERSIONS = {"survey": (2, 5), "CorridorScan": (2, 2), "StructureScan": (2, 3)}
#: The complex items among them that a plan file holds as generated items (the transect styles:
#: ``TransectStyleComplexItem.Items``); QGroundControl makes the others' items when it loads the plan.
GENERATED_COMPLEX_ITEMS = ("survey", "CorridorScan")
#: The other complex items QGroundControl loads (their items are made when it loads the plan).
OTHER_COMPLEX_ITEMS = ("StructureScan", "fwLandingPattern", "vtolLandingPattern")


#: QGroundControl's AltitudeMode of a frame (1 relative, 2 absolute, 4 terrain frame).
PLAN_ALTITUDE_MODES = {
    **dict.fromkeys(RELATIVE_FRAMES, 1),
    **dict.fromkeys(AMSL_FRAMES, 2),
    **dict.fromkeys(TERRAIN_FRAMES, 4),
}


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
            if not (math.isfinite(item.params[0]) and item.params[0] > 0):  # found by an audit
                raise ConversionLoss(
                    f"fence item {k}: a circle whose radius (param1) is {item.params[0]:g}; a .plan "
                    "holds a circle's radius as a positive number"
                )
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


def _same_altitude(frame: int, other: int) -> bool:
    """Whether two frames hold the same altitude (a frame and its ``_INT`` twin, as 3 and 6)."""
    return any(frame in kind and other in kind for kind in (RELATIVE_FRAMES, AMSL_FRAMES, TERRAIN_FRAMES))


def _unkept(item: MissionItem, frame: int) -> list[str]:
    """What a ``.plan`` point (position and altitude in ``frame``) does not keep of ``item``."""
    same = _same_altitude(item.frame, frame)
    what = (
        [f"frame {item.frame}" + (f" (written as {frame}, the same)" if same else "")]
        if item.frame != frame
        else []
    )
    what += ["params"] if any(p != 0.0 for p in item.params) else []
    what += ["autocontinue 0"] if not item.autocontinue else []
    what += ["unknown altitude (nan; written as 0)"] if math.isnan(item.alt_m) else []
    return what


def _point(item: MissionItem, command: int, frame: int) -> MissionItem:
    """A home, rally or fence return point as a ``.plan`` holds it: position and altitude only."""
    alt = 0.0 if math.isnan(item.alt_m) else item.alt_m
    return MissionItem(command, frame, item.lat_deg, item.lon_deg, alt)


def plan_mission(mission: Mission) -> Mission:
    """What a ``.plan`` of the mission holds, with a warning for each field it does not keep
    because the field changes nothing the vehicle does.

    * Home is ``plannedHomePosition`` [lat, lon, alt]: a home line's command, frame and params
      are not kept (the vehicle sets its own home; QGroundControl and pymavlink read only the
      line's position, and pymavlink reads Mission Planner's command 0 as NAV_WAYPOINT); an
      unknown altitude (NaN) is written as 0.
    * Rally points are held above home (frame 3; frame 6 is the same frame): their params
      (reserved in MAVLink) and autocontinue are not kept. A rally point in another frame is left
      as it is, and the conversion check refuses it (its altitude would mean another height).
    * The fence return point is ``breachReturn`` [lat, lon, alt]: its frame, params and
      autocontinue are not kept (ArduPilot's fence keeps only its position).
    """
    dropped: list[str] = []
    home = mission.home
    if not mission.home_set and home.command not in HOME_COMMANDS:
        raise ConversionLoss(
            f"a .plan file cannot keep this mission: item 0, {command_name(home.command)}, is no home "
            "(a vehicle that is not ArduPilot flies item 0 as a mission item), and a .plan holds home "
            "as a position only; write a .waypoints or .geojson file"
        )
    what = [f"command {home.command}"] if home.command not in (0, NAV_WAYPOINT) else []
    what += _unkept(home, FRAME_GLOBAL)
    if what and mission.home_set:
        dropped.append(f"home's {', '.join(what)}: it holds home as a position")
    rally = []
    for item in mission.rally:
        if item.frame in RELATIVE_FRAMES:
            what = _unkept(item, FRAME_GLOBAL_RELATIVE_ALT)
            if what:
                dropped.append(f"a rally point's {', '.join(what)}: it holds rally points above home")
            item = _point(item, RALLY_POINT, FRAME_GLOBAL_RELATIVE_ALT)
        rally.append(item)
    fence = []
    for item in mission.fence:
        if item.command == FENCE_RETURN_POINT:
            what = _unkept(item, FRAME_GLOBAL_RELATIVE_ALT)
            if what:
                dropped.append(
                    f"the fence return point's {', '.join(what)}: ArduPilot's fence keeps only its position"
                )
            item = _point(item, FENCE_RETURN_POINT, FRAME_GLOBAL_RELATIVE_ALT)
        fence.append(item)
    for note in dict.fromkeys(dropped):
        warnings.warn(f"a .plan does not keep {note}", AuvMissionWarning, stacklevel=3)
    home = _point(home, NAV_WAYPOINT, FRAME_GLOBAL)
    return dataclasses.replace(mission, home=home, rally=tuple(rally), fence=tuple(fence))


def plan_document(mission: Mission, *, cruise_speed_mps: float) -> dict[str, Any]:
    """The mission as a QGroundControl plan (JSON object); NaN params are written as null.

    Home, rally points and the fence return point are written as :func:`plan_mission` says.
    """
    cruise_speed_mps = positive_number(cruise_speed_mps, "cruise_speed_mps", "m/s")
    mission = plan_mission(mission)
    items = []
    for number, item in enumerate(mission.items, start=1):
        target = item.params[0]
        if item.command == DO_JUMP and not (
            math.isfinite(target) and 1 <= target <= len(mission.items) and target.is_integer()
        ):
            # found by an audit: a NaN target was written as null, and QGroundControl refuses
            # the file ("Could not find doJumpId")
            raise ConversionLoss(
                f"mission item {number}: DO_JUMP to item {target:g}, which is not a mission item; "
                "a .plan names a jump's target by the doJumpId of an item"
            )
        entry: dict[str, Any] = {
            "autoContinue": item.autocontinue,
            "command": item.command,
            "doJumpId": number,
            "frame": item.frame,
            "params": [json_param(p) for p in (*item.params, item.lat_deg, item.lon_deg, item.alt_m)],
            "type": "SimpleItem",
        }
        if item.frame in PLAN_ALTITUDE_MODES:
            entry["AMSLAltAboveTerrain"] = None
            entry["Altitude"] = json_param(item.alt_m)
            entry["AltitudeMode"] = PLAN_ALTITUDE_MODES[item.frame]
        items.append(entry)
    modes = {e["AltitudeMode"] for e in items if "AltitudeMode" in e}
    home = mission.home
    for k, point in enumerate(mission.rally):  # found by an audit: a NaN crashed the JSON writer
        if not all(math.isfinite(v) for v in (point.lat_deg, point.lon_deg, point.alt_m)):
            raise ConversionLoss(
                f"rally point {k}: its position ({point.lat_deg:g}, {point.lon_deg:g}, "
                f"altitude {point.alt_m:g}) is not all numbers; a .plan holds numbers only"
            )
    settings = written_plan_settings(cruise_speed_mps)
    return {
        "fileType": "Plan",
        "geoFence": _plan_fence(mission.fence),
        "groundStation": "auvmission",
        "mission": {
            "cruiseSpeed": settings["cruiseSpeed"],
            "firmwareType": settings["firmwareType"],
            "globalPlanAltitudeMode": modes.pop() if len(modes) == 1 else 0,  # 0: mixed
            "hoverSpeed": settings["hoverSpeed"],
            "items": items,
            "plannedHomePosition": [home.lat_deg, home.lon_deg, home.alt_m],
            "vehicleType": settings["vehicleType"],
            "version": PLAN_MISSION_VERSION,
        },
        "rallyPoints": {
            "points": [[r.lat_deg, r.lon_deg, r.alt_m] for r in mission.rally],
            "version": PLAN_RALLY_VERSION,
        },
        "version": PLAN_FILE_VERSION,
    }


#: A ``.plan``'s mission settings that auvmission writes its own way: QGroundControl's planning
#: speeds (for its estimates; the vehicle is not sent them) and the firmware and vehicle type
#: (auvmission writes ArduPilot, 3, and a submarine, 12).
PLAN_SETTINGS = ("cruiseSpeed", "hoverSpeed", "firmwareType", "vehicleType")


def written_plan_settings(cruise_speed_mps: float) -> dict[str, float]:
    """The :data:`PLAN_SETTINGS` a ``.plan`` auvmission writes with this cruise speed carries.

    >>> written_plan_settings(1.5)
    {'cruiseSpeed': 1.5, 'hoverSpeed': 1.5, 'firmwareType': 3, 'vehicleType': 12}
    """
    return {
        "cruiseSpeed": cruise_speed_mps,
        "hoverSpeed": cruise_speed_mps,
        "firmwareType": 3,
        "vehicleType": 12,
    }


def plan_settings(text: str) -> dict[str, float]:
    """The :data:`PLAN_SETTINGS` a ``.plan`` text gives as numbers (none when it is not a plan).

    >>> plan_settings('{"mission": {"cruiseSpeed": 3, "firmwareType": 12, "hoverSpeed": null}}')
    {'cruiseSpeed': 3, 'firmwareType': 12}
    """
    mission = _mission_object(text)
    return {
        k: mission[k]
        for k in PLAN_SETTINGS
        if isinstance(mission.get(k), int | float) and not isinstance(mission.get(k), bool)
    }


def _mission_object(text: str) -> dict[str, Any]:
    """A ``.plan`` text's ``mission`` object ({} when the text is not a plan)."""
    try:
        doc = parse_json(text, "plan")
    except InputError:
        return {}
    mission = doc.get("mission") if isinstance(doc, dict) else None
    return mission if isinstance(mission, dict) else {}


def unread_plan_settings(text: str) -> dict[str, Any]:
    """The :data:`PLAN_SETTINGS` a ``.plan`` text gives as something other than a number (nor
    null): they are not read (found by an audit: ``cruiseSpeed: "fast"`` became 1.5 m/s without
    a word).

    >>> unread_plan_settings('{"mission": {"cruiseSpeed": "fast", "hoverSpeed": null, "vehicleType": 12}}')
    {'cruiseSpeed': 'fast'}
    """
    mission = _mission_object(text)
    numbers = plan_settings(text)
    return {
        k: mission[k] for k in PLAN_SETTINGS if k in mission and mission[k] is not None and k not in numbers
    }


def plan_editing_losses(text: str) -> list[str]:
    """What QGroundControl's editing of a ``.plan`` text keeps that a mission written from it
    does not, in words: each survey or corridor scan (complex item) becomes the simple items
    QGroundControl generated for it, and an item of AltitudeMode 3 (QGroundControl's "calculated
    above terrain": it uploads the AMSL altitude it computed from its terrain data) keeps that
    altitude as an absolute one. The vehicle is sent the same items either way.

    >>> [loss] = plan_editing_losses('{"mission": {"items": [{"type": "ComplexItem", '
    ...     '"complexItemType": "survey", "TransectStyleComplexItem": {"Items": [{}, {}]}}]}}')
    >>> loss.split(":")[0]
    'its survey (mission items 1 to 2) is written as the 2 simple items QGroundControl generated for it'
    """
    entries = _mission_object(text).get("items")
    if not isinstance(entries, list):
        return []
    losses: list[str] = []
    above_terrain = 0

    def counts_above_terrain(entry: Any) -> None:
        nonlocal above_terrain
        if isinstance(entry, dict) and entry.get("AltitudeMode") == 3:
            above_terrain += 1

    seq = 1  # the mission item the entry becomes (home is item 0)
    for entry in entries:
        if not isinstance(entry, dict):
            seq += 1
            continue
        if entry.get("type") == "ComplexItem":
            transect = entry.get("TransectStyleComplexItem")
            generated = transect.get("Items") if isinstance(transect, dict) else None
            count = len(generated) if isinstance(generated, list) else 0
            # numbered as the mission written is (found by an audit: the entry's place in the
            # file's items array was given, and a second survey named an item of the first)
            where = f"mission items {seq} to {seq + count - 1}" if count > 1 else f"mission item {seq}"
            losses.append(
                f"its {entry.get('complexItemType')} ({where}) is written as the "
                f"{counted(count, 'simple item')} QGroundControl generated for it: its polygon and "
                "settings are not kept"
            )
            for inner in generated or []:
                counts_above_terrain(inner)
            seq += count
        else:
            counts_above_terrain(entry)
            seq += 1
    if above_terrain:
        losses.append(
            f"{counted(above_terrain, 'item')} of AltitudeMode 3 (calculated above terrain) "
            f"{'keeps' if above_terrain == 1 else 'keep'} the AMSL altitude QGroundControl computed, "
            "as an absolute altitude: QGroundControl will not compute it again from its terrain data"
        )
    return losses


def plan_settings_changes(before: str, after: str) -> list[str]:
    """The mission settings of ``before`` (a ``.plan`` text) that ``after`` writes otherwise, in
    words (``cruiseSpeed 3.0 is written as 1.5``)."""
    old, new = plan_settings(before), plan_settings(after)
    return [
        f"{k} {old[k]!r} is written as {new.get(k)!r}"
        for k in PLAN_SETTINGS
        if k in old and old[k] != new.get(k)
    ]


def plan_settings_lost(before: str, after: Mapping[str, float]) -> dict[str, float]:
    """The mission settings of ``before`` (a ``.plan`` text) that ``after`` (the settings a
    ``.plan`` written later would carry, :func:`written_plan_settings`) gives otherwise, with
    their values in ``before``: what a conversion through a format without them loses.

    >>> plan_settings_lost('{"mission": {"cruiseSpeed": 3, "vehicleType": 12}}', written_plan_settings(1.5))
    {'cruiseSpeed': 3}
    """
    old = plan_settings(before)
    return {k: v for k, v in old.items() if v != after.get(k)}


def plan_text(mission: Mission, *, cruise_speed_mps: float) -> str:
    """The text of a QGroundControl ``.plan`` file of the mission (see :func:`plan_document`)."""
    doc = plan_document(mission, cruise_speed_mps=cruise_speed_mps)
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def _plan_simple_item(entry: dict[str, Any], where: str) -> tuple[MissionItem, int | None]:
    """A SimpleItem (``params`` of 7, or the old ``coordinate`` + 4 params) and its doJumpId."""
    command = json_int(entry.get("command"), "command", where, 0, 65535)
    for key in ("frame", "autoContinue"):  # QGroundControl and MAVSDK refuse an item without them
        if key not in entry:
            raise InputError(
                f"{where}: {key} is missing (QGroundControl and MAVSDK require it of every item)"
            )
    frame = json_int(entry["frame"], "frame", where, 0, 255)
    auto = entry["autoContinue"]
    if not isinstance(auto, bool):
        raise InputError(f"{where}: autoContinue must be true or false, not {json_kind(auto)}")
    raw = entry.get("params")
    coordinate = entry.get("coordinate")
    if coordinate is not None:  # QGroundControl's older form: params 1-4 and a coordinate
        if not isinstance(coordinate, list) or len(coordinate) != 3:
            raise InputError(f"{where}: coordinate must be [lat, lon, alt]")
        if raw is None:  # the oldest form: param1-4 keys, each required, a null read as 0
            # (found by an audit: a null was read as NaN; QGroundControl's _convertJsonV1ToV2 takes
            # each with toDouble(), which gives 0, and refuses an item without all four)
            missing = [f"param{k}" for k in range(1, 5) if f"param{k}" not in entry]
            if missing:
                raise InputError(
                    f"{where}: {', '.join(missing)} missing (an item with a coordinate and no params "
                    "array needs param1-4, as QGroundControl requires)"
                )
            raw = [0.0 if entry[f"param{k}"] is None else entry[f"param{k}"] for k in range(1, 5)]
        if not isinstance(raw, list) or len(raw) != 4:
            raise InputError(f"{where}: an item with a coordinate needs 4 params")
        raw = [*raw, *coordinate]
    if not isinstance(raw, list) or len(raw) != 7:
        raise InputError(f"{where}: params must be an array of 7 numbers or nulls")
    names = ("param1", "param2", "param3", "param4", "param5 (x)", "param6 (y)", "param7 (z)")
    values = [json_number(v, n, where, allow_null=True) for v, n in zip(raw, names, strict=True)]
    goes_to = command in NAV_COMMANDS or command in POSITIONAL_DO_COMMANDS
    if not goes_to and (math.isnan(values[4]) or math.isnan(values[5])):
        # QGroundControl writes a NaN param as null; MISSION_ITEM_INT cannot carry it in x/y
        values[4], values[5] = (0.0 if math.isnan(v) else v for v in values[4:6])
        warnings.warn(
            f"{where}: its null x/y (param5/param6) are read as 0, as MAVSDK's import reads them: "
            f"MISSION_ITEM_INT cannot carry NaN, and {command_name(command)} goes to no position",
            AuvMissionWarning,
            stacklevel=2,
        )
    jump_id = entry.get("doJumpId")
    jump = None if jump_id is None else json_int(jump_id, "doJumpId", where, 0, 2**31 - 1)
    item = checked_item(where, command, frame, values[4], values[5], values[6], tuple(values[:4]), auto)
    _check_altitude(entry, item, where)
    return item, jump


def _check_altitude(entry: dict[str, Any], item: MissionItem, where: str) -> None:
    """Warn when a plan item's ``AltitudeMode`` and ``Altitude`` (what QGroundControl shows) are
    not its frame and param7 (what it uploads, and what is read here), in the modes that send the
    number shown (1 relative, 2 absolute, 4 the terrain frame); in mode 3 (above terrain, sent as
    an absolute altitude) it is ``AMSLAltAboveTerrain`` that is sent, in an absolute frame."""
    mode, shown = entry.get("AltitudeMode"), entry.get("Altitude")
    mode_n = json_float_or_none(mode)
    if mode_n == 3.0:
        shown, key, frame_ok = (
            entry.get("AMSLAltAboveTerrain"),
            "AMSLAltAboveTerrain",
            item.frame in AMSL_FRAMES,
        )
    else:
        key, frame_ok = "Altitude", PLAN_ALTITUDE_MODES.get(item.frame) == mode_n
    shown_m = json_float_or_none(shown)
    if mode_n is None or shown_m is None:
        return
    if mode_n not in (1.0, 2.0, 3.0, 4.0) or not math.isfinite(shown_m) or math.isnan(item.alt_m):
        return
    if frame_ok and abs(shown_m - item.alt_m) <= 1e-6 * max(1.0, abs(item.alt_m)):
        return
    # found by an audit: modes 3 and 4 were never compared
    warnings.warn(
        f"{where}: its AltitudeMode {mode!r} and {key} {shown!r} (what QGroundControl shows it sends) are "
        f"not its frame {item.frame} and param7 {item.alt_m!r} (what QGroundControl uploads, and what "
        "is read here)",
        AuvMissionWarning,
        stacklevel=2,
    )


def _plan_items(
    entries: Any, where: str, out: list[tuple[MissionItem, int | None, str, bool]], *, nested: bool = False
) -> None:
    """The items of ``entries``, a complex item's generated items expanded in place: each with its
    doJumpId, where it is and whether it is one of a complex item's (``nested``)."""
    if not isinstance(entries, list):
        raise InputError(f"{where}: items must be an array, not {json_kind(entries)}")
    for number, entry in enumerate(entries, start=1):
        here = f"{where}, item {number}"
        if not isinstance(entry, dict):
            raise InputError(f"{here}: not an object")
        kind = entry.get("type")
        # found by an audit: QGroundControl's mission loader takes "SimpleItem" and "ComplexItem"
        # alone ("Unknown item type"); the old "missionItem" only inside a complex item's items
        if kind == "SimpleItem" or (kind == "missionItem" and nested):
            item, jump = _plan_simple_item(entry, here)
            out.append((item, jump, here, nested))
        elif kind == "ComplexItem" and nested:
            raise InputError(f"{here}: a complex item inside a complex item's generated items")
        elif kind == "ComplexItem":
            _plan_items(_generated_items(entry, here), here, out, nested=True)
        else:
            raise InputError(f"{here}: unknown item type {str(kind)[:40]!r}")


def _qt_int(value: Any) -> int | None:
    """A JSON value as Qt's ``QJsonValue::toInt()`` reads a number: itself when it is a whole
    number an int holds, else 0; None for a missing key or one that is no number."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    if not math.isfinite(value) or value != int(value) or not -(2**31) <= value < 2**31:
        return 0
    return int(value)


def _generated_items(entry: dict[str, Any], here: str) -> list[Any]:
    """The generated items of a survey or corridor scan, checked as QGroundControl loads it: its
    version, and items that are there (with none, QGroundControl makes them from the polygon)."""
    complex_type = entry.get("complexItemType")
    known = (*GENERATED_COMPLEX_ITEMS, *OTHER_COMPLEX_ITEMS)
    if not isinstance(complex_type, str) or complex_type not in known:
        raise InputError(
            f"{here}: complex item type {str(complex_type)[:40]!r} is not one QGroundControl loads "
            f"({', '.join(known)})"
        )
    if complex_type not in GENERATED_COMPLEX_ITEMS:
        raise InputError(
            f"{here}: {complex_type} items are not supported: a plan file holds no items of theirs "
            "(QGroundControl makes them when it loads the plan); upload the plan from QGroundControl, "
            "or save its items as simple items"
        )
    lo, hi = COMPLEX_ITEM_VERSIONS[complex_type]
    version = entry.get("version")
    if isinstance(version, bool) or not isinstance(version, int | float) or not lo <= version <= hi:
        raise InputError(
            f"{here}: {complex_type} items of version {version!r} are not supported "
            f"(QGroundControl reads versions {lo} to {hi})"
        )
    if complex_type == "survey" and version < 4:  # found by an audit: read from items QGC ignores
        raise InputError(
            f"{here}: survey items of version {version!r} are not supported: QGroundControl rebuilds a "
            "version 2 or 3 survey from its polygon and camera settings, and reads none of the items "
            "it holds; save it again from QGroundControl"
        )
    transect = entry.get("TransectStyleComplexItem")
    inner = transect.get("version") if isinstance(transect, dict) else None
    if isinstance(transect, dict) and _qt_int(inner) not in (0, 1, 2):
        # found by audits: not checked; QGroundControl requires the key, reads it as Qt's toInt()
        # (0 for a number that is no whole int), takes 1 (older releases) or 2 (0 read as 1, and 1
        # migrated to 2) and refuses any other
        raise InputError(
            f"{here}: {complex_type}'s TransectStyleComplexItem version {str(inner)[:40]} is not "
            "supported (QGroundControl requires one, and reads 1 and 2)"
        )
    items = transect.get("Items") if isinstance(transect, dict) else None
    if not isinstance(items, list) or not items:
        raise InputError(
            f"{here}: {complex_type} holds no generated items (QGroundControl would make them from "
            "its polygon); save it from QGroundControl after the survey is generated"
        )
    return items


def _version(
    obj: dict[str, Any], expected: int, what: str, source: str, *, checked: bool = True
) -> int | float | None:
    """The object's version, refused unless it is ``expected``: the version QGroundControl reads
    (``checked``), or, where it checks none (the mission object), the one it writes."""
    version = obj.get("version")
    if isinstance(version, bool) or not isinstance(version, int | float) or version != expected:
        said = (
            f"QGroundControl reads {expected}"
            if checked
            else f"auvmission reads {expected}, the version QGroundControl writes"
        )
        raise InputError(f"{source}: {what} version {version!r} is not supported ({said})")
    return version


def _plan_geofence(doc: Any, source: str) -> list[MissionItem]:
    where = f"{source}, geoFence"
    if not isinstance(doc, dict):
        raise InputError(f"{where}: must be an object, not {json_kind(doc)}")
    if doc.get("version") == 1 or "version" not in doc:  # found by an audit: none was refused
        if doc.get("polygons") or doc.get("circles") or doc.get("breachReturn"):
            which = "version 1" if "version" in doc else "a fence without a version"
            warnings.warn(
                f"{where}: {which} is ignored, as QGroundControl ignores it (the fence is not read)",
                AuvMissionWarning,
                stacklevel=3,
            )
        return []
    _version(doc, PLAN_FENCE_VERSION, "geoFence", source)
    _required(doc, ("circles", "polygons"), where)
    fence: list[MissionItem] = []
    polygons, circles = doc["polygons"], doc["circles"]
    for key, value in (("polygons", polygons), ("circles", circles)):
        if not isinstance(value, list):
            raise InputError(f"{where}: {key} must be an array, not {json_kind(value)}")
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
                checked_item(here, command, FRAME_GLOBAL, lat, lon, 0.0, (float(len(points)), 0.0, 0.0, 0.0))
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
        radius = json_number(body.get("radius"), "radius", here)
        if radius <= 0:
            raise InputError(f"{here}: radius must be positive")
        command = FENCE_CIRCLE_INCLUSION if circle["inclusion"] else FENCE_CIRCLE_EXCLUSION
        fence.append(checked_item(here, command, FRAME_GLOBAL, lat, lon, 0.0, (radius, 0.0, 0.0, 0.0)))
    if "breachReturn" in doc:
        point = doc["breachReturn"]
        if not isinstance(point, list) or len(point) != 3:
            raise InputError(f"{where}: breachReturn must be [lat, lon, alt]")
        lat, lon = _plan_latlon(point[:2], where)
        alt = json_number(point[2], "breachReturn altitude", where, allow_null=True)
        if math.isnan(alt):  # QGroundControl writes the return altitude it was never given as null
            warnings.warn(
                f"{where}: breachReturn has no altitude (null); read as 0 m (ArduPilot's fence keeps "
                "only the return point's position)",
                AuvMissionWarning,
                stacklevel=3,
            )
            alt = 0.0
        fence.append(checked_item(where, FENCE_RETURN_POINT, FRAME_GLOBAL_RELATIVE_ALT, lat, lon, alt))
    return fence


def _required(doc: dict[str, Any], keys: tuple[str, ...], where: str) -> None:
    """Refuse an object without one of ``keys``, as QGroundControl's loader refuses it (found by
    an audit: a geoFence without polygons was read as one with none)."""
    missing = [key for key in keys if key not in doc]
    if missing:
        raise InputError(
            f"{where}: it has no {' and no '.join(missing)} (QGroundControl requires "
            f"{'them' if len(keys) > 1 else 'it'} and refuses the plan without)"
        )


def _plan_latlon(point: Any, where: str) -> tuple[float, float]:
    if not isinstance(point, list) or len(point) not in (2, 3):
        raise InputError(f"{where}: a point must be [lat, lon]")
    return json_number(point[0], "latitude", where), json_number(point[1], "longitude", where)


def _plan_rally(doc: Any, source: str) -> list[MissionItem]:
    where = f"{source}, rallyPoints"
    if not isinstance(doc, dict):
        raise InputError(f"{where}: must be an object, not {json_kind(doc)}")
    if doc.get("version") == 1:
        if doc.get("points"):
            warnings.warn(
                f"{where}: version 1 is ignored, as QGroundControl ignores it (the points are not read)",
                AuvMissionWarning,
                stacklevel=3,
            )
        return []
    _version(doc, PLAN_RALLY_VERSION, "rallyPoints", source)
    _required(doc, ("points",), where)
    points = doc["points"]
    if not isinstance(points, list):
        raise InputError(f"{where}: points must be an array, not {json_kind(points)}")
    rally = []
    for n, point in enumerate(points, start=1):
        here = f"{where}, point {n}"
        if not isinstance(point, list) or len(point) != 3:
            raise InputError(f"{here}: a rally point must be [lat, lon, alt]")
        lat, lon = _plan_latlon(point[:2], here)
        alt = json_number(point[2], "altitude", here)
        rally.append(checked_item(here, RALLY_POINT, FRAME_GLOBAL_RELATIVE_ALT, lat, lon, alt))
    return rally


def _jump_targets(entries: list[tuple[MissionItem, int | None, str, bool]]) -> list[MissionItem]:
    """The items with each DO_JUMP's doJumpId made the sequence number of its target, as
    QGroundControl's ``MissionController`` loads a plan: the doJumpId is param1 truncated to a
    whole number (said, when it was not one), the target a simple item of the mission's own list
    (a complex item's generated items are not searched: QGroundControl refuses the plan, and so
    does this; of simple items that share the doJumpId, the first, said), and a DO_JUMP among a
    complex item's generated items keeps its param1, which QGroundControl uploads as it is (a
    sequence number)."""
    seq_of: dict[int, int] = {}
    inside: dict[int, int] = {}  # doJumpIds only a complex item's generated items have
    repeated: set[int] = set()
    for seq, (_, jump, _, nested) in enumerate(entries, start=1):
        if jump is None:
            continue
        if nested:
            inside.setdefault(jump, seq)
        else:
            if jump in seq_of:
                repeated.add(jump)
            seq_of.setdefault(jump, seq)
    items = []
    for item, _, where, nested in entries:
        if item.command == DO_JUMP and not nested and math.isnan(item.params[0]):
            # found by an audit: read and converted with a NaN target; QGroundControl casts it to
            # an int that no doJumpId is, and refuses the plan
            raise InputError(
                f"{where}: DO_JUMP to a null doJumpId (param1): QGroundControl finds no item of it and "
                'refuses the plan ("Could not find doJumpId")'
            )
        if item.command == DO_JUMP and not nested:
            param = item.params[0]
            jump_id = int(param)  # toward zero, as QGroundControl's static_cast<int>
            target = seq_of.get(jump_id)
            if target is None:
                found = (
                    f", which only an item of a complex item's generated items has (item {inside[jump_id]} "
                    "of the mission): QGroundControl looks for the target among the mission's simple "
                    'items alone and refuses such a plan ("Could not find doJumpId")'
                    if jump_id in inside
                    else ", which no item has"
                )
                raise InputError(f"{where}: DO_JUMP to doJumpId {param:g}{found}")
            if jump_id in repeated:
                warnings.warn(
                    f"{where}: DO_JUMP to doJumpId {jump_id}, which more than one item has, is read as "
                    f"a jump to the first of them (item {target}), as QGroundControl loads it",
                    AuvMissionWarning,
                    stacklevel=3,
                )
            if not param.is_integer():
                warnings.warn(
                    f"{where}: DO_JUMP to doJumpId {param:g} is read as a jump to doJumpId {jump_id} "
                    f"(item {target}), as QGroundControl reads it: a doJumpId is a whole number",
                    AuvMissionWarning,
                    stacklevel=3,
                )
            item = checked_item(
                where, item.command, item.frame, item.lat_deg, item.lon_deg, item.alt_m,
                (float(target), *item.params[1:]), item.autocontinue,
            )  # fmt: skip
        items.append(item)
    return items


def parse_plan(text: str, *, source: str = "mission") -> Mission:
    """Read a QGroundControl plan; complex survey items are expanded into their items."""
    doc = parse_json(text, source)
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise InputError(f'{source}: not a QGroundControl plan (fileType must be "Plan")')
    _version(doc, PLAN_FILE_VERSION, "plan file", source)
    mission = doc.get("mission")
    if not isinstance(mission, dict):
        raise InputError(f"{source}: the plan has no mission object")
    _version(mission, PLAN_MISSION_VERSION, "mission", source, checked=False)
    firmware = mission.get("firmwareType")
    if isinstance(firmware, bool) or not isinstance(firmware, int | float):
        # found by an audit: QGroundControl refuses a mission without it (a required key of
        # _loadJsonMissionFileV2)
        raise InputError(
            f"{source}: the mission's firmwareType must be a number (QGroundControl requires it)"
        )
    home = mission.get("plannedHomePosition")
    if not (isinstance(home, list) and len(home) == 3):
        raise InputError(f"{source}: plannedHomePosition must be [lat, lon, alt]")
    if home[0] is None and home[1] is None:
        # QGroundControl writes a home it does not know as nulls and loads them as an invalid
        # coordinate (found by an audit: refused as "must be a number")
        warnings.warn(
            f"{source}: plannedHomePosition has no position (null): home is not set (the vehicle "
            "sets its own when it arms)",
            AuvMissionWarning,
            stacklevel=2,
        )
        home = [0.0, 0.0, 0.0 if home[2] is None else home[2]]
    lat, lon = (json_number(v, "plannedHomePosition", source) for v in home[:2])
    alt = json_number(home[2], "plannedHomePosition altitude", source, allow_null=True)
    if "items" not in mission:
        raise InputError(f"{source}: the mission has no items array")
    entries: list[tuple[MissionItem, int | None, str, bool]] = []
    _plan_items(mission["items"], source, entries)
    if math.isnan(alt):  # QGroundControl writes an unknown altitude as null and loads it as NaN
        amsl = sum(1 for it, _, _, _ in entries if it.frame in AMSL_FRAMES and it.command in NAV_COMMANDS)
        depths = (
            f"; the {counted(amsl, 'positional item')} given above sea level (frame 0 or 5) then "
            f"{'has its depth' if amsl == 1 else 'have their depths'} below sea level, right at sea "
            "but not on a lake: give home's altitude"
            if amsl
            else ""
        )
        warnings.warn(
            f"{source}: plannedHomePosition has no altitude (null); read as 0 m "
            f"(the vehicle sets its own home when it arms){depths}",
            AuvMissionWarning,
            stacklevel=2,
        )
        alt = 0.0
    items = _jump_targets(entries)
    home_item = checked_item(f"{source}, plannedHomePosition", 16, FRAME_GLOBAL, lat, lon, alt)
    # found by an audit: a plan without them was read, where PlanMasterController refuses it
    _required(doc, ("geoFence", "rallyPoints"), source)
    fence = _plan_geofence(doc.get("geoFence"), source)
    rally = _plan_rally(doc.get("rallyPoints"), source)
    return Mission(home_item, tuple(items), tuple(fence), tuple(rally))
