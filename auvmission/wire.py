"""MAVLink on the wire: pymavlink in MAVLink 2, the mission types a mission file holds, items as
MISSION_ITEM_INT carries them, the vehicle's result codes in words, and items compared as the
vehicle holds them (x/y to 1e-7 degrees, params and altitude to float32).

``MAVLINK20`` is set before pymavlink is first imported, so that every message is built with the
v2 dialect; every module of auvmission that speaks MAVLink takes ``mav`` from here.
"""

from __future__ import annotations

import math
import os
from dataclasses import replace

__all__ = [
    "ARDUPILOT_KEPT_PARAMS",
    "INT32_MAX",
    "LOCAL_FRAMES",
    "MAX_ITEMS",
    "MISSION_TYPE",
    "MISSION_TYPES",
    "RESULT_NAMES",
    "ardupilot_kept",
    "check_mission",
    "compare",
    "compare_items",
    "item_from_message",
    "item_xy_scale",
    "jumps_moved",
    "kept_otherwise",
    "mav",
    "mavutil",
    "mission_parts",
    "mission_type_name",
    "result_message",
    "sendable_parts",
    "sends_home",
    "wire_xy",
    "xy_scale",
]

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil

from auvmission.enums import MissionType
from auvmission.errors import InputError
from auvmission.item_rules import AP_LOCATION_STORED, READ_PARAMS, is_navigation, stored_alt_m
from auvmission.items import (
    DO_JUMP,
    FRAME_MISSION,
    HOME_COMMANDS,
    RAW_XY_COMMANDS,
    Mission,
    MissionItem,
    command_name,
    too_many_items,
)
from auvmission.limits import MAX_MISSION_ITEMS

if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":  # pymavlink was imported before us without v2
    os.environ["MAVLINK20"] = "1"
    mavutil.set_dialect("ardupilotmega")

#: pymavlink's MAVLink 2 module (message builders, enums, constants).
mav = mavutil.mavlink

MISSION_TYPE = mav.MAV_MISSION_TYPE_MISSION
#: The MAVLink mission types a mission file may hold, by name.
MISSION_TYPES: dict[str, int] = {
    MissionType.MISSION.value: mav.MAV_MISSION_TYPE_MISSION,
    MissionType.FENCE.value: mav.MAV_MISSION_TYPE_FENCE,
    MissionType.RALLY.value: mav.MAV_MISSION_TYPE_RALLY,
}


def mission_type_name(code: int) -> str:
    """The name of a MAVLink mission type (``mission``, ``fence``, ``rally``; ``mission`` for an
    unknown code).

    >>> mission_type_name(mav.MAV_MISSION_TYPE_FENCE)
    'fence'
    """
    return next((name for name, c in MISSION_TYPES.items() if c == code), "mission")


INT32_MAX = 2**31 - 1
#: MAVLink counts mission items (and numbers them) in 16 bits: home included, at most this many.
MAX_ITEMS = MAX_MISSION_ITEMS
RESULT_NAMES = {k: v.name.removeprefix("MAV_MISSION_") for k, v in mav.enums["MAV_MISSION_RESULT"].items()}
_PARAM_NAMES = {
    6: "param1",
    7: "param2",
    8: "param3",
    9: "param4",
    10: "param5 (x, latitude)",
    11: "param6 (y, longitude)",
    12: "param7 (z, altitude)",
}


def sends_home(mission: Mission, ardupilot: bool) -> bool:
    """Whether item 0 of a mission file goes to a vehicle as its item 0: always to ArduPilot,
    which keeps it as its home; to another autopilot (PX4, a generic one), where item 0 is a
    mission item, only when it is no home line (a mission item another tool downloaded from such
    a vehicle). QGroundControl sends a ``.waypoints`` file's home line and a ``.plan``'s planned
    home to ArduPilot only, as MAVSDK's ``.plan`` import does.

    >>> home = MissionItem(16, 0, 41.2, -8.7, 0.0)
    >>> sends_home(Mission(home), True), sends_home(Mission(home), False)
    (True, False)
    """
    return ardupilot or mission.home.command not in HOME_COMMANDS


def mission_parts(
    mission: Mission, only: str | None = None, *, ardupilot: bool = True
) -> dict[str, list[MissionItem]]:
    """The items of each MAVLink mission type a mission holds (``only``: that type alone), as
    they go to a vehicle (``ardupilot``: its autopilot; see :func:`sends_home`).

    The mission type holds home and the items when there are items, or a home alone (a
    home-only mission file); the fence and rally types their items. A mission with nothing at
    all is an empty mission (count 0). A fence or rally points without mission items send no
    mission type: the planned home that every ``.plan`` holds would replace the vehicle's
    mission with home alone. To a vehicle that is not ArduPilot the mission type holds the items
    without the home line (a home-only file: an empty mission), or, where item 0 is no home line,
    every item (item 0 is a mission item there, whatever else the file holds).
    """
    if only is not None and only not in MISSION_TYPES:
        raise InputError(f"mission type {only!r} is not one of {', '.join(MISSION_TYPES)}")
    parts: dict[str, list[MissionItem]] = {}
    home_only = mission.home_set and not (mission.fence or mission.rally)
    if not ardupilot and mission.home.command not in HOME_COMMANDS:  # item 0 a mission item there
        parts["mission"] = list(mission.all_items)
    elif mission.items or home_only or mission.is_empty:
        parts["mission"] = list(mission.all_items) if (mission.items or mission.home_set) else []
        if parts["mission"] and not ardupilot:
            parts["mission"] = jumps_moved(list(mission.items), -1)
    if mission.fence:
        parts["fence"] = list(mission.fence)
    if mission.rally:
        parts["rally"] = list(mission.rally)
    if only is not None:
        if only not in parts:
            raise InputError(f"the mission file holds no {only} items to send")
        return {only: parts[only]}
    return parts


def jumps_moved(items: list[MissionItem], by: int) -> list[MissionItem]:
    """The items with each DO_JUMP's target (param1, the sequence number of an item) moved ``by``
    places, for a home line taken off the front of a mission (-1: to a vehicle that is not
    ArduPilot, which numbers the items from the first mission item, as QGroundControl sends
    them) or put in front of it (+1: a download from one). A jump to the home line itself is
    refused: such a vehicle does not hold it. A target that is no whole number is left as it
    is (``check`` reports it).

    >>> jump = MissionItem(177, 2, 0.0, 0.0, 0.0, (2.0, 3.0, 0.0, 0.0))
    >>> [it.params[0] for it in jumps_moved([jump], -1)], [it.params[0] for it in jumps_moved([jump], 1)]
    ([1.0], [3.0])
    """
    out = []
    for seq, item in enumerate(items):
        target = item.params[0]
        if item.command == DO_JUMP and math.isfinite(target) and target.is_integer() and target >= 0:
            if target + by < 0:
                raise InputError(
                    f"mission item {seq + 1}: DO_JUMP to item {int(target)}, the home line, which a "
                    "vehicle that is not ArduPilot does not hold (its item 0 is the file's item 1): "
                    "jump to a mission item instead"
                )
            item = replace(item, params=(target + by, *item.params[1:]))
        out.append(item)
    return out


def sendable_parts(
    mission: Mission, only: str | None = None, *, ardupilot: bool = True
) -> dict[str, list[MissionItem]]:
    """:func:`mission_parts`, after checking that every item can be sent unchanged."""
    parts = mission_parts(mission, only, ardupilot=ardupilot)
    for name, items in parts.items():
        for seq, item in enumerate(items):
            try:
                wire_xy(item)
            except InputError as exc:
                raise InputError(f"{name} item {seq}: {exc}") from None
    return parts


#: MAVLink's local frames (LOCAL_NED, LOCAL_ENU, LOCAL_OFFSET_NED, BODY_NED, BODY_OFFSET_NED,
#: BODY_FRD, LOCAL_FRD, LOCAL_FLU): MISSION_ITEM_INT carries their x/y as metres x 1e4.
LOCAL_FRAMES = frozenset({1, 4, 7, 8, 9, 12, 20, 21})


def xy_scale(frame: int) -> float:
    """What MISSION_ITEM_INT multiplies x/y by in a frame: 1e4 (metres) in a local frame, 1 in
    MAV_FRAME_MISSION (whole numbers), else 1e7 (degrees).

    >>> xy_scale(3), xy_scale(1), xy_scale(2)
    (10000000.0, 10000.0, 1.0)
    """
    if frame == FRAME_MISSION:
        return 1.0
    return 1e4 if frame in LOCAL_FRAMES else 1e7


def item_xy_scale(command: int, frame: int) -> float:
    """What MISSION_ITEM_INT multiplies an item's x/y by: :func:`xy_scale` of its frame, but 1 for
    the commands ArduPilot reads as whole numbers in every frame (``RAW_XY_COMMANDS``).

    >>> item_xy_scale(16, 3), item_xy_scale(203, 3)
    (10000000.0, 1.0)
    """
    return 1.0 if command in RAW_XY_COMMANDS else xy_scale(frame)


def wire_xy(item: MissionItem) -> tuple[int, int]:
    """x/y as MISSION_ITEM_INT carries them: degrees x 1e7, metres x 1e4 in a local frame, and
    plain whole numbers for MAV_FRAME_MISSION (as QGroundControl and MAVSDK send them) and for
    ``RAW_XY_COMMANDS`` in any frame (as ArduPilot reads them and Mission Planner sends them); one
    that does not fit its 32 bits is refused (before anything is sent)."""
    if item.frame == FRAME_MISSION or item.command in RAW_XY_COMMANDS:
        where = "MAV_FRAME_MISSION" if item.frame == FRAME_MISSION else f"frame {item.frame}"
        for name, value in (("x (param5)", item.lat_deg), ("y (param6)", item.lon_deg)):
            if not (value.is_integer() and abs(value) <= INT32_MAX):
                raise InputError(
                    f"{command_name(item.command)} in {where} has {name} = {value!r}: "
                    "MISSION_ITEM_INT carries it as a whole number, so it cannot be sent unchanged"
                )
        return int(item.lat_deg), int(item.lon_deg)
    scale = xy_scale(item.frame)
    x, y = round(item.lat_deg * scale), round(item.lon_deg * scale)
    if max(abs(x), abs(y)) > INT32_MAX:
        what = "local frame" if item.frame in LOCAL_FRAMES else "frame"
        unit = " m" if item.frame in LOCAL_FRAMES else ""
        raise InputError(
            f"{command_name(item.command)} in {what} {item.frame} has x/y ({item.lat_deg!r}, "
            f"{item.lon_deg!r}){unit}: MISSION_ITEM_INT carries them x {scale:g} in 32 bits, at most "
            f"{INT32_MAX / scale:,.7g}{unit}"
        )
    return x, y


def check_mission(mission: Mission) -> None:
    """Refuse, before anything is sent, a mission longer than MAVLink can count: at most
    :data:`MAX_ITEMS` items, home included (the items check their own fields)."""
    problem = too_many_items(mission)
    if problem:
        raise InputError(f"{problem}: split it into several missions")


def result_message(
    result: int, *, count: int, item: MissionItem | None = None, seq: int | None = None, kind: str = "mission"
) -> str:
    """A MAV_MISSION_RESULT code in words, naming what it refers to (``kind``: the mission type of
    the transfer)."""
    name = RESULT_NAMES.get(result, f"result {result}")
    what = (
        f"item {seq} ({command_name(item.command)})"
        if item is not None and seq is not None
        else "the mission"
    )
    if result == mav.MAV_MISSION_NO_SPACE:
        return (
            f"the vehicle has no room for {count} items (NO_SPACE): it holds fewer (its own limit; "
            "ArduSub's depends on its storage)"
        )
    if result == mav.MAV_MISSION_UNSUPPORTED_FRAME:
        return f"the vehicle does not support the frame of {what} (UNSUPPORTED_FRAME)"
    if result == mav.MAV_MISSION_UNSUPPORTED and item is None and kind != "mission":
        # found by an audit: said of a command; ArduPilot built without a fence (or rally
        # points) answers so for the whole mission type
        return f"the vehicle does not take {kind} transfers (UNSUPPORTED)"
    if result == mav.MAV_MISSION_UNSUPPORTED:
        return f"the vehicle does not support the command of {what} (UNSUPPORTED)"
    if result in _PARAM_NAMES:
        param = _PARAM_NAMES[result]
        value = ""
        if item is not None:
            values = [*item.params, item.lat_deg, item.lon_deg, item.alt_m]
            value = f" = {values[result - 6]:g}"
        return f"the vehicle rejected {param}{value} of {what} ({name})"
    if result == mav.MAV_MISSION_INVALID_SEQUENCE:
        return f"the vehicle received {what} out of sequence (INVALID_SEQUENCE)"
    if result == mav.MAV_MISSION_DENIED:
        return "the vehicle denied the transfer (DENIED): another ground station is uploading, or it is busy"
    if result == mav.MAV_MISSION_OPERATION_CANCELLED:
        return "the vehicle cancelled the transfer (OPERATION_CANCELLED)"
    if result == mav.MAV_MISSION_INVALID:
        return f"the vehicle found {what} invalid (INVALID)"
    return f"the vehicle rejected {what} ({name})"


def item_from_message(msg: object) -> MissionItem:
    """The mission item a MISSION_ITEM_INT (or legacy MISSION_ITEM) message carries."""
    is_int = msg.get_type() == "MISSION_ITEM_INT"  # type: ignore[attr-defined]
    scale = item_xy_scale(msg.command, msg.frame) if is_int else 1.0  # type: ignore[attr-defined]
    lat = msg.x / scale  # type: ignore[attr-defined]
    lon = msg.y / scale  # type: ignore[attr-defined]
    return MissionItem(
        msg.command,  # type: ignore[attr-defined]
        msg.frame,  # type: ignore[attr-defined]
        float(lat),
        float(lon),
        float(msg.z),  # type: ignore[attr-defined]
        (float(msg.param1), float(msg.param2), float(msg.param3), float(msg.param4)),  # type: ignore[attr-defined]
        bool(msg.autocontinue),  # type: ignore[attr-defined]
    )


def _f32(value: float) -> float:
    import numpy as np

    return float(np.float32(value))


def _same_f32(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or _f32(a) == _f32(b)


def compare(mission: Mission, downloaded: list[MissionItem], *, ardupilot: bool) -> list[str]:
    """Differences between a mission's mission-type items, as they were sent
    (:func:`mission_parts`), and what a vehicle returned (empty when they agree); see
    :func:`compare_items`. ArduPilot returns its own home as item 0, so from it items are
    compared from 1 on."""
    sent = mission_parts(mission, ardupilot=ardupilot).get("mission", [])
    return compare_items(
        sent, downloaded, skip_first=ardupilot, ardupilot_kind="mission" if ardupilot else None
    )


#: What ArduPilot's mission library keeps of a mission command's params (0-based), for the
#: commands whose storage is known (``AP_Mission::mavlink_int_to_mission_cmd`` and back,
#: ``mission_cmd_to_mavlink_int``, on a vehicle that is not a plane): a waypoint keeps its hold
#: time only (its acceptance radius is dropped), a surfacing its abort altitude and yaw direction,
#: a speed change its type, speed and throttle; each is kept as the whole number or float32 it is
#: stored as, and the loiters as :func:`_loiter_params` says. Other commands are compared in full.
ARDUPILOT_KEPT_PARAMS: dict[int, tuple[int, ...]] = {
    16: (0,),  # NAV_WAYPOINT: the hold (uint16 seconds)
    17: (2,),  # NAV_LOITER_UNLIM: the radius and direction (see _loiter_params)
    18: (0, 2, 3),  # NAV_LOITER_TURNS: turns, radius and direction, xtrack
    19: (0, 2, 3),  # NAV_LOITER_TIME: the hold, direction (+-1), xtrack
    20: (),  # NAV_RETURN_TO_LAUNCH
    21: (0, 3),  # NAV_LAND: abort altitude, yaw direction (+-1)
    22: (0,),  # NAV_TAKEOFF
    30: (0,),  # NAV_CONTINUE_AND_CHANGE_ALT
    82: (0,),  # NAV_SPLINE_WAYPOINT: the hold
    92: (0,),  # NAV_GUIDED_ENABLE
    112: (0,),  # CONDITION_DELAY
    114: (0,),  # CONDITION_DISTANCE
    178: (0, 1, 2),  # DO_CHANGE_SPEED
    179: (0,),  # DO_SET_HOME
    181: (0, 1),  # DO_SET_RELAY
    183: (0, 1),  # DO_SET_SERVO
    189: (),  # DO_LAND_START
    201: (0,),  # DO_SET_ROI
    205: (0, 1, 2),  # DO_MOUNT_CONTROL
    206: (0, 2),  # DO_SET_CAM_TRIGG_DIST: distance, trigger
    207: (0,),  # DO_FENCE_ENABLE
    DO_JUMP: (0, 1),
}
#: ArduPilot's whole-number params (the rest are floats): holds, turns, a relay or servo, a jump,
#: a trigger, the options of a take-off, a height change, a guided switch, home and ROI modes.
_WHOLE_PARAMS = {(16, 0), (18, 0), (19, 0), (21, 0), (22, 0), (30, 0), (82, 0), (92, 0), (178, 0)}
_WHOLE_PARAMS |= {(179, 0), (181, 0), (181, 1), (183, 0), (183, 1), (201, 0), (206, 2), (207, 0)}
_WHOLE_PARAMS |= {(DO_JUMP, 0), (DO_JUMP, 1)}
#: Commands whose x/y/z ArduPilot keeps although they store no location (their payload).
_PAYLOAD_XYZ = frozenset({202, 203, 1000, 42702, 42703})
#: The _INT frames and the frames they are the twins of.
_INT_TWIN = {5: 0, 6: 3, 11: 10}
#: Frames that hold the same altitude, as ArduPilot returns a location (``relative_alt``,
#: ``terrain_alt``): a frame and its _INT twin, and MAV_FRAME_MISSION stored as global.
_SAME_FRAME = {**_INT_TWIN, 2: 0}
#: float32's epsilon, ArduPilot's FLT_EPSILON (``is_negative``).
FLT_EPSILON = 2.0**-23
#: Fence and rally items whose param1 ArduPilot returns as 0: the fence's return point and a rally
#: point (MissionItemProtocol_Fence and _Rally keep none).
_NO_FIRST_PARAM = frozenset({5000, 5100})


def _whole(value: float) -> float:
    """A param stored in a whole-number field: the float32 the wire carries, cut toward zero."""
    import numpy as np

    return float(int(np.float32(value))) if math.isfinite(value) else value


def _loiter_params(command: int, p: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    """The params of a loiter as ArduPilot stores and returns them (found by an audit: its radius
    and direction were not compared, so a changed loiter verified): LOITER_UNLIM its radius as a
    uint16 with the direction as its sign; LOITER_TURNS its turns (at most 255), its radius as a
    uint8 of metres up to 255 and of tens of metres beyond, its direction and xtrack; LOITER_TIME
    its hold, the direction as +-1 and its xtrack."""
    # the signs of the float32 the wire carries (found by an audit: -1e-46 is -0.0 there, not < 0)
    ccw = _f32(p[2]) < 0
    xtrack = 1.0 if _f32(p[3]) > 0 else 0.0
    if command == 17:
        radius = float(int(min(abs(_f32(p[2])), 65535.0)))
        return (0.0, 0.0, -radius if ccw else radius, 0.0)
    if command == 18:
        turns = float(int(min(255.0, max(_f32(p[0]), 0.0))))
        size = abs(_f32(p[2]))
        radius = float(int(size)) if size <= 255 else 10.0 * int(min(255.0, size * 0.1))
        return (turns, 0.0, -radius if ccw else radius, xtrack)
    return (_whole(p[0]), 0.0, -1.0 if ccw else 1.0, xtrack)


def ardupilot_kept(item: MissionItem, kind: str, *, returned: bool = False) -> MissionItem:
    """The item as an ArduPilot vehicle keeps it and returns it (found by audits: a verify
    compared every field, and ArduSub returns a waypoint without its acceptance radius, a
    surfacing with a yaw direction, fence items without autocontinue and rally points in frame 6):
    the fields it does not keep are set to what both sides then agree on. ``kind`` is the mission
    type: ``mission``, ``fence`` or ``rally``; ``returned``: the item is one the vehicle returned
    (its altitude is whole centimetres already), not one sent to it.

    >>> sent = MissionItem(16, 3, 41.2, -8.7, -2.1, (0.0, 2.0, 0.0, math.nan))
    >>> back = MissionItem(16, 6, 41.2, -8.7, -2.09, (0.0, 0.0, 0.0, 0.0))
    >>> ardupilot_kept(sent, "mission") == ardupilot_kept(back, "mission", returned=True)
    True
    """
    frame = _SAME_FRAME.get(item.frame, item.frame)
    if kind != "mission":  # fence and rally: position, altitude, command, param1 (count, radius)
        # found by an audit: a fence comes back in frame 0 whatever it was sent in (its items keep
        # no frame: MissionItemProtocol_Fence), and a rally altitude as the whole metres of an
        # int16, truncated (MissionItemProtocol_Rally: ``ret.alt = cmd.z``)
        alt = float(math.trunc(item.alt_m)) if kind == "rally" and math.isfinite(item.alt_m) else 0.0
        first = 0.0 if item.command in _NO_FIRST_PARAM else item.params[0]
        frame = frame if kind == "rally" else 0
        return MissionItem(item.command, frame, item.lat_deg, item.lon_deg, alt, (first, 0.0, 0.0, 0.0))
    params = item.params
    kept = ARDUPILOT_KEPT_PARAMS.get(item.command)
    if item.command in (17, 18, 19):
        params = _loiter_params(item.command, item.params)
    elif kept is not None:
        values = [0.0, 0.0, 0.0, 0.0]
        for k in kept:
            whole = (item.command, k) in _WHOLE_PARAMS
            values[k] = _whole(params[k]) if whole else params[k]
        if item.command == 21:  # the yaw direction comes back as +-1 (``is_negative``: <= -FLT_EPSILON)
            values[3] = -1.0 if _f32(params[3]) <= -FLT_EPSILON else 1.0
        params = (values[0], values[1], values[2], values[3])
    if item.command not in AP_LOCATION_STORED:  # no frame is stored, and no position
        if item.command in _PAYLOAD_XYZ:
            return replace(item, frame=FRAME_MISSION, params=params, autocontinue=True)
        return replace(
            item, frame=FRAME_MISSION, lat_deg=0.0, lon_deg=0.0, alt_m=0.0, params=params, autocontinue=True
        )
    if returned:  # whole centimetres as float32: read back exactly
        alt = round(item.alt_m * 100.0) / 100.0 if math.isfinite(item.alt_m) else item.alt_m
    else:
        alt = stored_alt_m(item.alt_m)
    return replace(item, frame=frame, alt_m=alt, params=params, autocontinue=True)


def kept_otherwise(item: MissionItem, kind: str) -> str | None:
    """What of an item ArduPilot's mission library keeps otherwise than it is written, in a way
    that changes what the vehicle does, in words; None when it keeps its meaning (found by an
    audit: a verify compares what ArduPilot keeps, so these verified as sent). A parameter the
    vehicle reads cut to a whole number (a hold of 2.7 s, 2.5 turns) or to whole tens (a circle's
    radius above 255 m), an altitude under a centimetre kept as 0 ("keep the altitude"),
    autocontinue 0 (not kept: it goes on), a rally altitude cut to whole metres. ``kind`` is
    the mission type.

    >>> hold = MissionItem(16, 3, 41.2, -8.7, -10.0, (2.7, 0.0, 0.0, 0.0))
    >>> kept_otherwise(hold, "mission")
    'NAV_WAYPOINT param1 2.7 is kept as 2'
    >>> kept_otherwise(replace(hold, params=(2.0, 0.0, 0.0, 0.0)), "mission") is None
    True
    """
    if kind == "rally":
        alt = item.alt_m
        if math.isfinite(alt) and float(math.trunc(alt)) != alt:
            name = command_name(item.command)
            return f"{name} altitude {alt:g} m is kept as {math.trunc(alt)} m (whole metres)"
        return None
    if kind != "mission":
        return None
    kept = ardupilot_kept(item, "mission")
    for k in READ_PARAMS.get(item.command, ()):
        sent = item.params[k - 1]
        if math.isfinite(sent) and not _same_f32(sent, kept.params[k - 1]):
            return f"{command_name(item.command)} param{k} {sent:g} is kept as {kept.params[k - 1]:g}"
    if item.command in AP_LOCATION_STORED and item.alt_m != 0.0 and stored_alt_m(item.alt_m) == 0.0:
        return (
            f"{command_name(item.command)} altitude {item.alt_m:g} m is kept as 0 (whole centimetres), "
            "which ArduSub reads as: keep the altitude"
        )
    if not item.autocontinue and is_navigation(item.command):  # a DO command's means nothing
        return (
            f"{command_name(item.command)} autocontinue 0 is not kept (ArduPilot goes on to the next "
            "item whatever it says)"
        )
    return None


def _same_xy(sent: MissionItem, back: MissionItem, float_xy: bool) -> bool:
    """Whether the vehicle returned the x/y sent: as MISSION_ITEM_INT carries them, or (a legacy
    MISSION_ITEM reply, ``float_xy``) the float32 of what it was sent and stored."""
    if not float_xy:
        return wire_xy(sent) == wire_xy(back)
    import numpy as np

    scale = item_xy_scale(sent.command, sent.frame)
    x, y = wire_xy(sent)
    # within two float32 steps: the vehicle's own conversion (ArduPilot: x * 1.0e-7f, in float32)
    # may round once more than ours
    return all(
        abs(v / scale - got) <= 2.0 * abs(float(np.spacing(np.float32(got))))
        for v, got in ((x, back.lat_deg), (y, back.lon_deg))
    )


def compare_items(
    sent: list[MissionItem],
    downloaded: list[MissionItem],
    *,
    skip_first: bool,
    ardupilot_kind: str | None = None,
    float_xy: bool = False,
) -> list[str]:
    """Differences between items sent and items a vehicle returned, as the vehicle means them:
    x/y as carried by MISSION_ITEM_INT (degrees to 1e-7, MAV_FRAME_MISSION whole numbers), or
    as float32 when the vehicle returned legacy MISSION_ITEMs (``float_xy``; found by an audit:
    such a reply failed its verify on rounding), params and altitude to float32 precision, NaN
    equal to NaN; from an ArduPilot vehicle (``ardupilot_kind``: the mission type) only what it
    keeps (:func:`ardupilot_kept`)."""
    if skip_first and not sent and len(downloaded) == 1:
        return []  # an empty mission sent: ArduPilot holds its own home alone
    if len(downloaded) != len(sent):
        return [f"the vehicle holds {len(downloaded)} items, {len(sent)} were sent"]
    if ardupilot_kind is not None:
        sent = [ardupilot_kept(i, ardupilot_kind) for i in sent]
        downloaded = [ardupilot_kept(i, ardupilot_kind, returned=True) for i in downloaded]
    problems = []
    for seq in range(1 if skip_first else 0, len(sent)):
        a, b = sent[seq], downloaded[seq]
        diffs = []
        if a.command != b.command:
            diffs.append(f"command {command_name(b.command)} instead of {command_name(a.command)}")
        # a frame and its _INT twin mean the same altitude (found by an audit: PX4 returns every
        # positional item in an _INT frame when asked with MISSION_REQUEST_INT)
        if _INT_TWIN.get(a.frame, a.frame) != _INT_TWIN.get(b.frame, b.frame):
            diffs.append(f"frame {b.frame} instead of {a.frame}")
        elif not _same_xy(a, b, float_xy):
            diffs.append(f"x/y {b.lat_deg!r}, {b.lon_deg!r} instead of {a.lat_deg!r}, {a.lon_deg!r}")
        if not _same_f32(a.alt_m, b.alt_m):
            diffs.append(f"altitude {b.alt_m:g} instead of {a.alt_m:g}")
        for k, (pa, pb) in enumerate(zip(a.params, b.params, strict=True), start=1):
            if not _same_f32(pa, pb):
                diffs.append(f"param{k} {pb:g} instead of {pa:g}")
        if a.autocontinue != b.autocontinue:
            diffs.append("autocontinue differs")
        if diffs:
            problems.append(f"item {seq}: " + ", ".join(diffs))
    return problems
