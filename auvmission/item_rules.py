"""The mission checker's rules on the items alone: count, commands, frames, parameters, depths.

:func:`check_items` returns :class:`~auvmission.findings.Finding` rows for what a vehicle refuses,
skips or cannot reach in the items as written; :func:`auvmission.check.check_mission` adds the
findings of the mission as flown.

The ArduSub rules are those of ``ArduSub/commands_logic.cpp`` and ArduPilot's common mission
library (``AP_Mission``) in ArduSub 4.5:

- In AUTO, ArduSub runs NAV_WAYPOINT, NAV_LAND (surface), NAV_RETURN_TO_LAUNCH,
  NAV_LOITER_UNLIM/TURNS/TIME, NAV_GUIDED_ENABLE, NAV_DELAY, CONDITION_DELAY/DISTANCE/YAW,
  DO_CHANGE_SPEED, DO_SET_HOME, DO_SET_ROI*, DO_MOUNT_CONTROL and DO_GUIDED_LIMITS itself; the
  common library runs DO_JUMP, DO_SET_RELAY/SERVO (and their REPEAT forms), the camera and a few
  other DO commands. Anything else is skipped ("Skipping invalid cmd"), or, when the mission
  library cannot store it (a command its conversion does not know, a location in a frame it
  does not store), the whole upload is refused.
- A command with a location is skipped unless its altitude frame is relative to home (frame 3
  or 6) with altitude <= 0, or above terrain (frame 10 or 11, with a rangefinder) with altitude
  >= 0: "Alt above home must be negative", "Alt above terrain must be positive", "Bad alt frame".
- The per-item acceptance radius (NAV_WAYPOINT param 2) is ignored: the vehicle uses its own
  WPNAV_RADIUS.

The ``generic`` vehicle applies only the rules that hold for any MAVLink vehicle (item count,
parameters that are NaN where a number is needed, depth rating, budgets, seabed).

Tests: ``tests/test_check.py`` (the rules) and ``tests/test_items.py`` (the command numbers here
are pymavlink's).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence

import numpy as np

from auvmission.enums import Profile
from auvmission.errors import InputError
from auvmission.findings import Finding
from auvmission.items import (
    AMSL_FRAMES,
    CONDITION_DELAY,
    DO_CHANGE_SPEED,
    DO_JUMP,
    DO_SET_RELAY,
    DO_SET_SERVO,
    GLOBAL_FRAMES,
    NAV_DELAY,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_LOITER_TURNS,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_SPLINE_WAYPOINT,
    NAV_WAYPOINT,
    RELATIVE_FRAMES,
    TERRAIN_FRAMES,
    Mission,
    MissionItem,
    command_name,
    home_is_usable,
    too_many_items,
)

__all__ = [
    "ARDUSUB_COMMANDS",
    "JUMP_FOREVER",
    "LOCATION_COMMANDS",
    "MAX_JUMP_LOOPS",
    "MAX_JUMP_REPEATS",
    "MAX_JUMP_SLOTS",
    "MISSION_LIBRARY_COMMANDS",
    "NEWER_LIBRARY_COMMANDS",
    "READ_PARAMS",
    "SKIPPED_CODES",
    "VEHICLES",
    "ardusub_skips",
    "check_items",
    "is_navigation",
    "jump_target_valid",
    "payload_frame_refusal",
    "stored_alt_m",
    "stored_circle",
    "stored_hold_s",
    "time_of_day",
]

#: The vehicles whose rules are known, from :class:`auvmission.enums.Profile`.
VEHICLES = Profile.values()

NAV_GUIDED_ENABLE = 92
CONDITION_DISTANCE = 114
CONDITION_YAW = 115
DO_SET_HOME = 179
DO_REPEAT_RELAY = 182
DO_REPEAT_SERVO = 184
DO_SET_ROI_LOCATION = 195
DO_SET_ROI_WPNEXT_OFFSET = 196
DO_SET_ROI_NONE = 197
#: Servo outputs ArduPilot numbers from 1 (``do_set_servo`` looks up channel - 1; 32 on current boards).
MAX_SERVO_CHANNEL = 32
DO_CONTROL_VIDEO = 200
DO_SET_ROI = 201
DO_DIGICAM_CONFIGURE = 202
DO_DIGICAM_CONTROL = 203
DO_MOUNT_CONTROL = 205
DO_SET_CAM_TRIGG_DIST = 206
DO_PARACHUTE = 208
DO_GRIPPER = 211
DO_SET_RESUME_REPEAT_DIST = 215
DO_SPRAYER = 216
DO_SEND_SCRIPT_MESSAGE = 217
DO_AUX_FUNCTION = 218
DO_GUIDED_LIMITS = 222
DO_GIMBAL_MANAGER_PITCHYAW = 1000

#: Commands ArduSub's own ``start_command`` runs in AUTO.
ARDUSUB_COMMANDS = frozenset(
    {
        NAV_WAYPOINT,
        NAV_LAND,
        NAV_RETURN_TO_LAUNCH,
        NAV_LOITER_UNLIM,
        NAV_LOITER_TURNS,
        NAV_LOITER_TIME,
        NAV_GUIDED_ENABLE,
        NAV_DELAY,
        CONDITION_DELAY,
        CONDITION_DISTANCE,
        CONDITION_YAW,
        DO_CHANGE_SPEED,
        DO_SET_HOME,
        DO_SET_ROI_LOCATION,  # DO_SET_ROI_WPNEXT_OFFSET (196) is in no version's start_command (audit)
        DO_SET_ROI_NONE,
        DO_SET_ROI,
        DO_MOUNT_CONTROL,
        DO_GUIDED_LIMITS,
    }
)
#: Commands ArduPilot's common mission library runs for every vehicle.
MISSION_LIBRARY_COMMANDS = frozenset(
    {
        DO_JUMP,
        DO_SET_RELAY,
        DO_REPEAT_RELAY,
        DO_SET_SERVO,
        DO_REPEAT_SERVO,
        DO_CONTROL_VIDEO,
        DO_DIGICAM_CONFIGURE,
        DO_DIGICAM_CONTROL,
        DO_SET_CAM_TRIGG_DIST,
        DO_PARACHUTE,
        DO_GRIPPER,
        DO_SET_RESUME_REPEAT_DIST,
        DO_SPRAYER,
        DO_SEND_SCRIPT_MESSAGE,
        DO_AUX_FUNCTION,
        DO_GIMBAL_MANAGER_PITCHYAW,
    }
)
#: Camera commands newer ArduPilot mission libraries store and run themselves (AP_Mission's
#: ``start_command_camera`` with AP_Camera's capture, video, zoom and focus: about 4.4 on), where
#: older ones refuse the whole upload: IMAGE_START/STOP_CAPTURE, VIDEO_START/STOP_CAPTURE,
#: SET_CAMERA_ZOOM, SET_CAMERA_FOCUS (found by an audit: refused outright, as the older library).
NEWER_LIBRARY_COMMANDS = frozenset({2000, 2001, 2500, 2501, 531, 532})
#: Commands ArduPilot's mission library can store (``AP_Mission::mavlink_int_to_mission_cmd``):
#: it refuses an upload with any other command, whole (MAV_MISSION_UNSUPPORTED). Those that
#: ArduSub or the library runs are kept apart (``ARDUSUB_COMMANDS``, ``MISSION_LIBRARY_COMMANDS``):
#: some of them (DO_SET_ROI_LOCATION, DO_CONTROL_VIDEO) are missing from the conversion of some
#: versions, which this rule does not claim.
AP_MISSION_STORED = frozenset(
    {
        *range(16, 23),  # NAV_WAYPOINT .. NAV_TAKEOFF
        30,  # NAV_CONTINUE_AND_CHANGE_ALT
        31,  # NAV_LOITER_TO_ALT
        NAV_SPLINE_WAYPOINT,
        83,  # NAV_ALTITUDE_WAIT
        84,  # NAV_VTOL_TAKEOFF
        85,  # NAV_VTOL_LAND
        NAV_GUIDED_ENABLE,
        NAV_DELAY,
        94,  # NAV_PAYLOAD_PLACE
        CONDITION_DELAY,
        CONDITION_DISTANCE,
        CONDITION_YAW,
        DO_JUMP,
        DO_CHANGE_SPEED,
        DO_SET_HOME,
        DO_SET_RELAY,
        DO_REPEAT_RELAY,
        DO_SET_SERVO,
        DO_REPEAT_SERVO,
        189,  # DO_LAND_START
        191,  # DO_GO_AROUND
        193,  # DO_PAUSE_CONTINUE
        194,  # DO_SET_REVERSE
        DO_SET_ROI,
        DO_DIGICAM_CONFIGURE,
        DO_DIGICAM_CONTROL,
        DO_MOUNT_CONTROL,
        DO_SET_CAM_TRIGG_DIST,
        207,  # DO_FENCE_ENABLE
        DO_PARACHUTE,
        210,  # DO_INVERTED_FLIGHT
        DO_GRIPPER,
        212,  # DO_AUTOTUNE_ENABLE
        213,  # NAV_SET_YAW_SPEED
        DO_SET_RESUME_REPEAT_DIST,
        DO_SPRAYER,
        DO_SEND_SCRIPT_MESSAGE,
        DO_AUX_FUNCTION,
        DO_GUIDED_LIMITS,
        223,  # DO_ENGINE_CONTROL
        DO_GIMBAL_MANAGER_PITCHYAW,
        3000,  # DO_VTOL_TRANSITION
        42600,  # DO_WINCH
        42702,  # NAV_SCRIPT_TIME
        42703,  # NAV_ATTITUDE_TIME
    }
)
#: Commands ArduPilot's mission library stores with a location (``AP_Mission::stored_in_location``),
#: and the frames it stores one in: an upload with such a command in another frame (1, local NED;
#: 4, local ENU; ...) is refused whole (MAV_MISSION_UNSUPPORTED_FRAME).
AP_LOCATION_STORED = frozenset(
    {
        16,
        17,
        18,
        19,
        21,
        22,
        30,
        31,
        NAV_SPLINE_WAYPOINT,
        NAV_GUIDED_ENABLE,
        DO_SET_HOME,
        189,
        191,
        DO_SET_ROI,
        84,
        85,
        94,
    }
)
AP_LOCATION_FRAMES = frozenset({0, 2, 3, 5, 6, 10, 11})
#: Commands whose payload is a location, so ArduSub checks its altitude frame.
LOCATION_COMMANDS = frozenset(
    {
        NAV_WAYPOINT,
        NAV_LOITER_UNLIM,
        NAV_LOITER_TURNS,
        NAV_LOITER_TIME,
        NAV_LAND,
        NAV_SPLINE_WAYPOINT,
        NAV_GUIDED_ENABLE,
        DO_SET_HOME,
        DO_SET_ROI,
        DO_SET_ROI_LOCATION,
    }
)
#: The parameters (1-based) each command reads; NaN there has no meaning to ArduPilot.
READ_PARAMS: dict[int, tuple[int, ...]] = {
    NAV_WAYPOINT: (1,),
    NAV_LOITER_TURNS: (1, 3),
    NAV_LOITER_TIME: (1,),
    NAV_DELAY: (1, 2, 3, 4),
    CONDITION_DELAY: (1,),
    CONDITION_DISTANCE: (1,),
    CONDITION_YAW: (1, 2, 3, 4),
    DO_CHANGE_SPEED: (1, 2, 3),
    DO_SET_HOME: (1,),
    DO_JUMP: (1, 2),
    DO_SET_RELAY: (1, 2),
    DO_REPEAT_RELAY: (1, 2, 3),
    DO_SET_SERVO: (1, 2),
    DO_REPEAT_SERVO: (1, 2, 3, 4),
}


def _finite(value: float) -> bool:
    """Whether a parameter is a number (not NaN or infinite)."""
    return math.isfinite(value)


def time_of_day(params: Sequence[float]) -> str | None:
    """The time of day (``hh:mm:ss`` UTC, ``--`` for a field it ignores) that a NAV_DELAY with
    these params waits for, or None when it waits for none.

    ArduPilot's mission library reads param1 as a delay in seconds when it is above 0; otherwise
    (MAVLink: -1) params 2-4 are the hour, minute and second UTC to wait for, -1 ignoring one,
    and with all three -1 it does not wait.

    >>> time_of_day((-1.0, 14.0, 30.0, 0.0)), time_of_day((-1.0, -1.0, 10.0, -1.0))
    ('14:30:00', '--:10:--')
    >>> time_of_day((20.0, 14.0, 30.0, 0.0)), time_of_day((-1.0, -1.0, -1.0, -1.0))
    (None, None)
    """
    if params[0] > 0:
        return None
    fields = [int(p) if _finite(p) else -1 for p in params[1:4]]
    if all(f == -1 for f in fields):
        return None
    return ":".join("--" if f == -1 else f"{f:02d}" for f in fields)


#: The params (1-based) that ArduPilot takes as NaN on upload, by command
#: (``AP_Mission::sanity_check_params``); every other NaN (or infinity) refuses the upload.
NAN_ALLOWED = {16: (4,), 21: (4,), 22: (4,), 84: (4,), 85: (3, 4)}


def _upload_refused_params(item: MissionItem) -> frozenset[int]:
    """The params (1-based) whose NaN or infinity ArduPilot's mission library refuses the upload
    for (``AP_Mission::sanity_check_params``)."""
    allowed = NAN_ALLOWED.get(item.command, ())
    return frozenset(
        k for k, v in enumerate(item.params, start=1) if (math.isnan(v) and k not in allowed) or math.isinf(v)
    )


def _upload_nan_findings(seq: int, item: MissionItem, name: str) -> list[Finding]:
    """NaN params ArduPilot's mission library refuses the upload for (found by an audit: passed,
    or said to store garbage; the vehicle answers MAV_MISSION_INVALID_PARAMn to the whole upload)."""
    allowed = NAN_ALLOWED.get(item.command, ())
    refused = _upload_refused_params(item)
    takes = (
        f"this command takes a NaN in {' and '.join(f'param{a}' for a in allowed)} only)"
        if allowed
        else "this command takes no NaN param)"
    )
    return [
        Finding(
            "error",
            "nan-param",
            f"{name} param{k} is {v}: ArduPilot refuses the whole upload (INVALID_PARAM{k}; {takes}",
            seq,
        )
        for k, v in enumerate(item.params, start=1)
        if k in refused
    ]


def _param_findings(
    seq: int, item: MissionItem, *, n_items: int, said: frozenset[int] = frozenset()
) -> list[Finding]:
    """NaN where the command needs a number (but in the params ``said`` already), and values out
    of the command's range."""
    out: list[Finding] = []
    name = command_name(item.command)
    p = item.params
    for k in READ_PARAMS.get(item.command, ()):
        if not _finite(p[k - 1]) and k not in said:
            out.append(
                Finding(
                    "error",
                    "nan-param",
                    f"{name} param{k} is {p[k - 1]}, where the vehicle needs a number",
                    seq,
                )
            )
    if item.command == NAV_DELAY and _finite(p[0]) and (until := time_of_day(p)) is not None:
        zero = " (param1 = 0 is no delay in seconds: a time of day)" if p[0] == 0 else ""
        out.append(
            Finding(
                "warning",
                "time-of-day",
                f"{name} waits until {until} UTC{zero}: how long depends on when the "
                "mission is flown, up to a day; the timeline counts 0 s",
                seq,
            )
        )
    if item.command in (NAV_WAYPOINT, NAV_LOITER_TIME, CONDITION_DELAY) and _finite(p[0]):
        if not 0 <= p[0] <= 65535:
            what = "hold time" if item.command != CONDITION_DELAY else "delay"
            out.append(
                Finding(
                    "error", "param-range", f"{name} {what} param1 = {p[0]:g} s is outside [0, 65535]", seq
                )
            )
    if item.command == DO_CHANGE_SPEED and _finite(p[1]):
        if p[1] == 0:  # meant as a stop, perhaps: the vehicle does not stop
            out.append(
                Finding(
                    "error",
                    "param-range",
                    f"{name} speed param2 = 0 m/s: the vehicle keeps its speed, it does not stop "
                    "(give a positive speed, or -1 for no change)",
                    seq,
                )
            )
        elif p[1] < 0 and p[1] not in (-1.0, -2.0):
            # found by an audit: an error, though the vehicle flies it as -1 (ArduSub takes a
            # speed only above 0)
            out.append(
                Finding(
                    "warning",
                    "param-range",
                    f"{name} speed param2 = {p[1]:g} m/s is no speed: the vehicle keeps its speed, as "
                    "with -1 (no change)",
                    seq,
                )
            )
    if item.command in (DO_SET_RELAY, DO_SET_SERVO) and all(_finite(v) for v in p[:2]):
        if not (float(p[0]).is_integer() and p[0] >= 0):
            out.append(
                Finding(
                    "error", "param-range", f"{name} param1 = {p[0]:g} is not an instance/channel number", seq
                )
            )
        elif item.command == DO_SET_SERVO and not 1 <= p[0] <= MAX_SERVO_CHANNEL:
            out.append(
                Finding(
                    "error",
                    "param-range",
                    f"{name} channel param1 = {p[0]:g} is not a servo output: ArduPilot numbers them "
                    f"1 to {MAX_SERVO_CHANNEL} (SERVO1 ...), and refuses the command",
                    seq,
                )
            )
        if item.command == DO_SET_RELAY and not 0.0 <= p[1] < 256.0:
            out.append(
                Finding(
                    "error",
                    "param-range",
                    f"{name} param2 = {p[1]:g} is no relay state: ArduPilot stores it as a whole "
                    "number of 0 to 255 (0 off, 1 on, 2 toggle)",
                    seq,
                )
            )
        elif item.command == DO_SET_RELAY and p[1] not in (0.0, 1.0, 2.0):
            state = int(p[1])  # found by an audit: the vehicle toggles where the map ignored it
            does = {0: "switches the relay off", 1: "switches the relay on"}.get(state, "toggles the relay")
            out.append(
                Finding(
                    "warning",
                    "param-range",
                    f"{name} param2 = {p[1]:g} is not 0 (off), 1 (on) or 2 (toggle): ArduPilot stores "
                    f"it as {state} and {does}",
                    seq,
                )
            )
        if item.command == DO_SET_SERVO and not 500 <= p[1] <= 2500:
            out.append(
                Finding(
                    "error", "param-range", f"{name} PWM param2 = {p[1]:g} us is outside [500, 2500]", seq
                )
            )
    if item.command == DO_JUMP and _finite(p[0]) and not (float(p[0]).is_integer() and 1 <= p[0] < n_items):
        # ArduPilot refuses such a jump at upload (MissionItemProtocol_Waypoints: a target of home or
        # past the count), and its get_next_cmd would end the mission at it
        ends = (
            ""
            if jump_target_valid(p[0], n_items)
            else ": ArduPilot refuses the whole upload (ERROR), and would end the mission here"
        )
        out.append(
            Finding(
                "error",
                "param-range",
                f"{name} target param1 = {p[0]:g} is not an item of the mission{ends}",
                seq,
            )
        )
    if item.command == DO_JUMP and _finite(p[1]) and int(p[1]) == JUMP_FOREVER:
        out.append(
            Finding(
                "error",
                "endless-loop",
                f"{name} repeats forever (param2 = {p[1]:g}): the vehicle would loop until its battery "
                "runs out; give the number of repeats",
                seq,
            )
        )
    elif item.command == DO_JUMP and _finite(p[1]) and int(p[1]) < JUMP_FOREVER:
        # found by an audit: said to repeat forever, as only -1 does
        out.append(
            Finding(
                "warning",
                "jump-never",
                f"{name} repeat count param2 = {p[1]:g} never jumps (ArduPilot repeats forever only at "
                "-1, and otherwise while it has jumped fewer times than the count): the items it "
                "would repeat are flown once",
                seq,
            )
        )
    if item.command == DO_JUMP and _finite(p[1]) and p[1] > MAX_JUMP_REPEATS:
        # found by an audit: AP_Mission keeps the count in an int16_t (Jump_Command.num_times)
        out.append(
            Finding(
                "error",
                "param-range",
                f"{name} repeat count param2 = {p[1]:g} is more than ArduPilot's 16-bit count holds "
                f"({MAX_JUMP_REPEATS:,}): the vehicle would not repeat the loop as written",
                seq,
            )
        )
    return out


def _depth_m(item: MissionItem, home_alt_m: float | None) -> float | None:
    """The item's depth below the surface (positive down) when its frame tells it. A terrain
    frame (10, 11) does not: its depth needs the seabed all along the leg to it, which
    :func:`auvmission.check.check_timeline` holds against the depth rating."""
    if item.frame in RELATIVE_FRAMES:
        return -item.alt_m
    if item.frame in AMSL_FRAMES and home_alt_m is not None:
        return home_alt_m - item.alt_m
    return None


#: The most repeats of a DO_JUMP ArduPilot holds (AP_Mission's ``Jump_Command.num_times`` is an
#: int16_t).
MAX_JUMP_REPEATS = 32767
#: The DO_JUMP repeat count that jumps forever (AP_MISSION_JUMP_REPEAT_FOREVER); any other
#: negative count never jumps (AP_Mission jumps while it has run fewer times than the count).
JUMP_FOREVER = -1
#: The most DO_JUMPs AP_Mission's get_next_cmd follows in one search for the next command; past
#: them it fails, and the mission completes.
MAX_JUMP_LOOPS = 64
#: The DO_JUMPs whose repeats AP_Mission tracks (AP_MISSION_MAX_NUM_DO_JUMP_COMMANDS: 100 on boards
#: with memory, 15 on the others); a DO_JUMP past them counts as run out and never jumps.
MAX_JUMP_SLOTS = 100
FEW_JUMP_SLOTS = 15


#: Commands past MAV_CMD_NAV_LAST (95) that ArduPilot's mission library takes as navigation
#: commands too (``is_nav_cmd``: NAV_SET_YAW_SPEED, NAV_SCRIPT_TIME, NAV_ATTITUDE_TIME).
_LATE_NAV_COMMANDS = frozenset({213, 42702, 42703})


def is_navigation(command: int) -> bool:
    """Whether ArduPilot's mission library takes a command as a navigation command (one the
    vehicle flies, which ends the DO commands before it), as its ``is_nav_cmd`` does: every
    command up to MAV_CMD_NAV_LAST (95) and three later ones.

    >>> is_navigation(16), is_navigation(82), is_navigation(112), is_navigation(42702)
    (True, True, False, True)
    """
    return command <= 95 or command in _LATE_NAV_COMMANDS


def jump_target_valid(target: float, n_items: int) -> bool:
    """Whether a DO_JUMP target (param1, NaN for none) is an item ArduPilot jumps to: AP_Mission's
    get_next_cmd fails on home (0) or a target past the mission's ``n_items`` (home included),
    and the mission then completes at the jump.

    >>> jump_target_valid(3.0, 5), jump_target_valid(0.0, 5), jump_target_valid(5.0, 5)
    (True, False, False)
    """
    return bool(_finite(target)) and 1 <= int(target) < n_items


#: The codes of :func:`check_items`' errors that mean ArduSub skips the item in AUTO (its
#: ``start_command`` refuses it and the mission library moves on to the next item).
#: The upload refusals of a command or frame ArduPilot cannot store are in it too: a timeline of
#: such a file (which no ArduPilot vehicle holds) flies the rest.
SKIPPED_CODES = frozenset(
    {"ignored-command", "bad-altitude", "bad-frame", "payload-frame", "upload-unsupported", "upload-frame"}
)


def ardusub_skips(item: MissionItem) -> bool:
    """Whether ArduSub skips the item in AUTO (a command it does not run, or a location whose
    altitude or frame it refuses): the rule ``check`` reports, which the timeline flies by.

    >>> from auvmission.items import MissionItem
    >>> ardusub_skips(MissionItem(82, 3, 41.2, -8.76, -10.0))  # NAV_SPLINE_WAYPOINT
    True
    >>> ardusub_skips(MissionItem(16, 3, 41.2, -8.76, -10.0))  # NAV_WAYPOINT 10 m deep
    False
    """
    return any(f.code in SKIPPED_CODES for f in _ardusub_findings(0, item, command_name(item.command)))


def stored_hold_s(seconds: float) -> float:
    """The hold time (s) ArduPilot's mission library keeps of a NAV_WAYPOINT's or
    NAV_LOITER_TIME's param1: whole seconds in a uint16 (``cmd.p1``), truncated.

    >>> stored_hold_s(45.9), stored_hold_s(60.0), stored_hold_s(-3.0)
    (45.0, 60.0, 0.0)
    """
    return float(_c_int(seconds, 16, False))


def stored_alt_m(alt_m: float) -> float:
    """The altitude (m) ArduPilot's mission library keeps of an item's z, and returns for it:
    ``location.alt = packet.z * 100.0f``, whole centimetres cut toward zero from the float32
    product (-2.1 m is stored as -209 cm; found by audits: it was taken as rounded to the
    centimetre, and -0.005 m was read as a surfacing, where ArduSub keeps 0, "not given", and
    holds its depth).

    >>> stored_alt_m(-0.005), stored_alt_m(0.004), stored_alt_m(-20.0), stored_alt_m(-2.1)
    (0.0, 0.0, -20.0, -2.09)
    """
    if not math.isfinite(alt_m) or abs(alt_m) >= 2.0**23 / 100.0:  # beyond float32's whole cm
        return alt_m
    return int(np.float32(alt_m) * np.float32(100.0)) / 100.0  # int() cuts toward zero


def stored_circle(turns: float, radius: float) -> tuple[int, int]:
    """The whole turns and the radius (m) ArduSub 4.5 circles of a NAV_LOITER_TURNS's param1
    and param3: the mission library keeps MIN(255, turns) in the low byte of ``cmd.p1``,
    truncated, and the radius in its high byte, whole metres up to 255 and whole tens beyond
    (with a flag, which its ``do_circle`` reads as ten times the byte; before 4.5 it did not, and
    circled at a tenth of such a radius: ``check`` says so).

    >>> stored_circle(2.7, 20.9), stored_circle(300.0, -40.0), stored_circle(3.0, 1009.0)
    ((2, 20), (255, 40), (3, 1000))
    """
    kept_turns = _c_int(min(255.0, turns), 16, False) & 0xFF
    size = abs(radius) if math.isfinite(radius) else 0.0
    kept_radius = int(size) if size <= 255.0 else 10 * int(min(255.0, size * 0.1))
    return kept_turns, kept_radius


def _c_int(value: float, bits: int, signed: bool) -> int:
    """A parameter as AP_Mission's C conversion to a small integer stores it (truncated; NaN and
    out-of-range values as 0, which is what the firmware's conversion gives on its boards)."""
    if not math.isfinite(value):
        return 0
    v = int(value)
    lo, hi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    return v if lo <= v <= hi else 0


def _payload(item: MissionItem) -> bytes | None:
    """The first 8 bytes of AP_Mission's command union for a command that carries no location and
    that the mission library hands to ArduSub's ``start_command`` (its packed structs: the change
    of speed, the delays, the distance, the yaw, the mount's angles, the guided limits), or None
    for the others."""
    p = item.params
    f = [float(v) if math.isfinite(v) else math.nan for v in p]
    if item.command == NAV_RETURN_TO_LAUNCH:
        return bytes(8)  # nothing is stored: the union stays zero
    if item.command in (CONDITION_DELAY, CONDITION_DISTANCE):  # float seconds / metres
        return struct.pack("<f", f[0]) + bytes(4)
    if item.command == NAV_DELAY:  # float seconds; int8 hour, minute, second UTC
        return struct.pack("<fbbb", f[0], *(_c_int(v, 8, True) for v in p[1:4])) + bytes(1)
    if item.command == CONDITION_YAW:  # float angle, float rate, int8 direction, uint8 relative
        return struct.pack("<ff", f[0], f[1])
    if item.command == DO_CHANGE_SPEED:  # uint8 speed type, float speed, float throttle (packed)
        return struct.pack("<Bff", _c_int(p[0], 8, False), f[1], f[2])[:8]
    # found by an audit: said to run; float pitch, roll, yaw / float alt_min, alt_max, horiz_max
    # (the time limit of DO_GUIDED_LIMITS is kept apart, in p1)
    if item.command == DO_MOUNT_CONTROL:
        return struct.pack("<ff", f[0], f[1])
    if item.command == DO_GUIDED_LIMITS:
        return struct.pack("<ff", f[1], f[2])
    return None


def payload_frame_refusal(item: MissionItem) -> str | None:
    """Why ArduSub's ``start_command`` refuses a command that carries no location, in words; None
    when it runs it. Upstream ArduSub checks the altitude frame of every command it starts, reading
    ``cmd.content.location`` whatever the command stores in that union: the location's frame
    bits are the first byte of the command's own struct and its altitude the int32 of bytes 4-7,
    so a NAV_RETURN_TO_LAUNCH (nothing stored: the absolute frame) is always skipped, a
    CONDITION_DELAY of 30 s (first byte 0: absolute) too, and a DO_CHANGE_SPEED only runs as
    ``1, speed, -1`` (above home, a negative altitude) or a like form. Found by an audit.

    >>> payload_frame_refusal(MissionItem(178, 2, params=(1.0, 1.5, -1.0, 0.0))) is None
    True
    >>> payload_frame_refusal(MissionItem(20, 2))
    'its stored parameters read as a location in the absolute frame'
    """
    raw = _payload(item)
    if raw is None:
        return None
    flags = raw[0]
    alt = int.from_bytes(raw[4:8], "little", signed=True)
    if flags & 0b100:  # terrain_alt: above terrain, which must not be negative
        return None if alt >= 0 else "its stored parameters read as a location below the seabed"
    if flags & 0b1000:  # origin_alt
        return "its stored parameters read as a location above the EKF origin"
    if flags & 0b1:  # relative_alt: above home, which must not be positive
        return None if alt <= 0 else "its stored parameters read as a location above home"
    return "its stored parameters read as a location in the absolute frame"


def _ardusub_findings(seq: int, item: MissionItem, name: str, radius_m: float | None = None) -> list[Finding]:
    """What ArduSub's AUTO mode does with an item: skips a command it does not run (the finding
    ``ignored-command``: nothing more is said of the item), or an altitude or frame it refuses."""
    found: list[Finding] = []
    if item.command in NEWER_LIBRARY_COMMANDS:
        why = (
            f"{name}: newer ArduPilot mission libraries (about 4.4 on) store and run it with the "
            "vehicle's camera; older ones refuse the whole upload (MAV_MISSION_UNSUPPORTED), which "
            "`upload` then reports"
        )
        found.append(Finding("warning", "camera-command", why, seq))
        return found
    if item.command not in ARDUSUB_COMMANDS | MISSION_LIBRARY_COMMANDS:
        if item.command not in AP_MISSION_STORED:  # found by an audit: said to be skipped in flight
            why = (
                f"{name}: ArduPilot refuses the whole upload (MAV_MISSION_UNSUPPORTED: its mission "
                "library stores no such command)"
            )
            found.append(Finding("error", "upload-unsupported", why, seq))
        else:
            found.append(Finding("error", "ignored-command", f"ArduSub skips {name} in AUTO", seq))
        return found
    if item.command in AP_LOCATION_STORED and item.frame not in AP_LOCATION_FRAMES:
        why = (
            f"{name} in frame {item.frame}: ArduPilot refuses the whole upload "
            "(MAV_MISSION_UNSUPPORTED_FRAME: it stores a location in frame 0, 2, 3, 5, 6, 10 or 11 only)"
        )
        found.append(Finding("error", "upload-frame", why, seq))
        return found
    refused = payload_frame_refusal(item)
    if refused is not None:
        found.append(
            Finding(
                "error",
                "payload-frame",
                f"{name}: ArduSub skips it ({refused}: its start_command checks every command's altitude "
                "frame as a waypoint's)",
                seq,
            )
        )
        return found
    if item.command in LOCATION_COMMANDS:
        if item.frame in RELATIVE_FRAMES and stored_alt_m(item.alt_m) > 0:
            found.append(
                Finding(
                    "error",
                    "bad-altitude",
                    f"{name} at altitude {item.alt_m:g} m above home: ArduSub skips it "
                    "(altitude above home must be negative, i.e. a depth)",
                    seq,
                )
            )
        elif item.frame in TERRAIN_FRAMES and stored_alt_m(item.alt_m) < 0:
            found.append(
                Finding(
                    "error",
                    "bad-altitude",
                    f"{name} at {item.alt_m:g} m above the seabed: ArduSub skips it "
                    "(altitude above terrain must be positive)",
                    seq,
                )
            )
        elif item.frame in TERRAIN_FRAMES:
            found.append(
                Finding(
                    "warning",
                    "terrain-frame",
                    f"{name} in the terrain frame: ArduSub 4.5 or newer with a working "
                    "downward rangefinder is needed",
                    seq,
                )
            )
        elif item.frame not in RELATIVE_FRAMES:
            found.append(
                Finding(
                    "error",
                    "bad-frame",
                    f"{name} in frame {item.frame}: ArduSub skips it (bad alt frame; use "
                    "3, relative to home, or 10, above terrain)",
                    seq,
                )
            )
    if not item.autocontinue and is_navigation(item.command):
        # found by an audit: `upload` refuses it (ArduPilot keeps no autocontinue), and `check`
        # said nothing
        found.append(
            Finding(
                "warning",
                "autocontinue",
                f"{name} has autocontinue 0, which ArduPilot does not keep: it goes on to the next "
                "item (and `upload` refuses the file: set autocontinue 1)",
                seq,
            )
        )
    hold = item.params[0]
    if (
        item.command in (NAV_WAYPOINT, NAV_LOITER_TIME)
        and _finite(hold)
        and stored_hold_s(hold) != max(hold, 0.0)
    ):
        found.append(
            Finding(
                "warning",
                "hold-seconds",
                f"{name} holds {hold:g} s: ArduSub holds {stored_hold_s(hold):g} s (its mission library "
                "keeps a hold time in whole seconds, 0 to 65,535)",
                seq,
            )
        )
    if item.command == NAV_LOITER_TURNS:
        found += _circle_findings(seq, item, name)
    radius = item.params[1]
    if item.command == NAV_WAYPOINT and _finite(radius) and radius > 0:
        # param2 equal to the vehicle's own radius (as our plans write it) changes nothing
        if radius_m is None or not math.isclose(radius, radius_m, rel_tol=1e-6, abs_tol=1e-6):
            own = "" if radius_m is None else f" (acceptance_radius_m = {radius_m:g} m)"
            found.append(
                Finding(
                    "warning",
                    "acceptance-radius",
                    f"ArduSub ignores the item's acceptance radius (param2 = {radius:g} m) and uses "
                    f"its WPNAV_RADIUS{own}",
                    seq,
                )
            )
    return found


def _circle_findings(seq: int, item: MissionItem, name: str) -> list[Finding]:
    """What ArduSub circles of a NAV_LOITER_TURNS (found by an audit: passed without a word).
    The mission library keeps MIN(255, turns) in the low byte of ``cmd.p1``, truncated, and the
    radius in its high byte, whole metres up to 255 and tens beyond (with a flag); ArduSub's
    ``do_circle`` reads the high byte as metres, times ten with the flag since 4.5 (older
    versions without it, :func:`stored_circle`), and ``verify_circle`` ends the item after the
    low byte's turns (0: as soon as it reaches the circle's edge)."""
    turns, radius = item.params[0], item.params[2]
    kept, flown = stored_circle(turns, radius)
    found: list[Finding] = []
    if _finite(turns) and turns != float(kept):
        what = "leaves as soon as it reaches the circle's edge" if kept == 0 else f"circles {kept} turn(s)"
        found.append(
            Finding(
                "warning",
                "loiter-turns",
                f"{name} of {turns:g} turns: ArduSub {what} (its mission library keeps whole turns, "
                "at most 255)",
                seq,
            )
        )
    if _finite(radius) and abs(radius) > 255.0:
        # found by an audit: the version was not said (4.5's do_circle reads the flag, older
        # ones did not)
        found.append(
            Finding(
                "warning",
                "loiter-radius",
                f"{name} of radius {abs(radius):g} m: ArduSub 4.5 and later circle at {flown} m, older "
                f"versions at {flown // 10} m (a radius above 255 m is stored in whole tens of metres, "
                "with a flag that do_circle reads only since 4.5); the timeline flies 4.5's",
                seq,
            )
        )
    return found


def _at_the_surface(item: MissionItem, home_alt: float | None) -> bool:
    """Whether a location item (altitude not 0) puts the vehicle at the surface: relative to home
    at or above it, above sea level at or above home's altitude (sea level without a home);
    never above the seabed."""
    if item.frame in RELATIVE_FRAMES:
        return item.alt_m >= 0.0
    if item.frame in TERRAIN_FRAMES:
        return False
    return item.alt_m >= (home_alt or 0.0)


def check_items(
    mission: Mission,
    *,
    vehicle: str = Profile.ARDUSUB.value,
    max_items: int = 700,
    max_depth_m: float = 100.0,
    radius_m: float | None = None,
) -> list[Finding]:
    """The findings that the items alone show: count, commands, frames, parameters, depths.

    Parameters
    ----------
    mission
        The mission; home is seq 0 and is not executed.
    vehicle
        ``ardusub`` (ArduSub's rules, see the module docstring) or ``generic``.
    max_items
        The most items the vehicle holds, home included (0: no limit).
    max_depth_m
        The vehicle's depth rating.
    radius_m
        The vehicle's WPNAV_RADIUS (``acceptance_radius_m``): an ArduSub waypoint's param2 equal to
        it is not warned about (ignoring it changes nothing); None warns every param2 > 0.
    """
    if vehicle not in VEHICLES:
        raise InputError(f"vehicle {vehicle!r} is not one of {', '.join(VEHICLES)}")
    findings: list[Finding] = []
    items = mission.all_items
    unnumbered = too_many_items(mission)  # found by an audit: checked only against max_items
    if unnumbered:
        findings.append(Finding("error", "too-many-items", f"{unnumbered}: no MAVLink upload can carry it"))
    elif max_items and len(items) > max_items:
        findings.append(
            Finding(
                "error",
                "too-many-items",
                f"{len(items)} items (home included); the vehicle holds at most {max_items} "
                "(max_mission_items): it refuses the upload",
            )
        )
    jumps = sum(1 for item in items[1:] if item.command == DO_JUMP)
    if vehicle == Profile.ARDUSUB.value and jumps > FEW_JUMP_SLOTS:  # found by an audit: unsaid
        past = jumps > MAX_JUMP_SLOTS
        findings.append(
            Finding(
                "error" if past else "warning",
                "jump-slots",
                f"{jumps} DO_JUMPs: ArduPilot tracks the repeats of {MAX_JUMP_SLOTS} "
                f"({FEW_JUMP_SLOTS} on boards with little memory), and a DO_JUMP past them never jumps"
                + ("" if past else "; on such a board the later ones would not"),
            )
        )
    home = mission.home
    home_alt = home.alt_m if home_is_usable(mission) else None
    surfaced = True  # the vehicle starts at home, on the surface (items in file order)
    for seq, item in enumerate(items):
        if seq == 0:
            continue
        name = command_name(item.command)
        ardupilot = vehicle == Profile.ARDUSUB.value
        if ardupilot:
            findings.extend(_upload_nan_findings(seq, item, name))
        said = _upload_refused_params(item) if ardupilot else frozenset()
        findings.extend(_param_findings(seq, item, n_items=len(items), said=said))
        if item.command == DO_SET_HOME:  # found by an audit: run by ArduSub, said nothing of
            current = item.params[0] == 1 or (item.lat_deg == 0 and item.lon_deg == 0 and item.alt_m == 0)
            to = (
                "the vehicle's position when it runs it"
                if current
                else f"{item.lat_deg:.7f}, {item.lon_deg:.7f}"
            )
            findings.append(
                Finding(
                    "warning",
                    "set-home",
                    f"{name} moves home to {to}: the return-to-launch target and the datum of every later "
                    "altitude relative to home (frame 3: its depths) move with it, which auvmission does "
                    "not model (it flies the mission with the first home)",
                    seq,
                )
            )
        if vehicle == Profile.ARDUSUB:
            ardusub = _ardusub_findings(seq, item, name, radius_m)
            findings.extend(ardusub)
            if any(f.code in ("ignored-command", "upload-unsupported") for f in ardusub):
                continue
            if item.command == NAV_LAND:
                surfaced = True
            elif item.command in LOCATION_COMMANDS and item.frame in GLOBAL_FRAMES:
                if stored_alt_m(item.alt_m) == 0.0 and not surfaced:
                    kept = "height above the seabed" if item.frame in TERRAIN_FRAMES else "depth"
                    zero = (
                        "0"
                        if item.alt_m == 0.0
                        else f"{item.alt_m:g} m, which ArduPilot keeps as 0 (whole centimetres),"
                    )
                    findings.append(
                        Finding(
                            "warning",
                            "keeps-depth",
                            f"{name} at altitude {zero} keeps the vehicle's {kept} (ArduSub reads 0 as "
                            "not given, in any frame); it does not surface here: NAV_LAND surfaces",
                            seq,
                        )
                    )
                elif stored_alt_m(item.alt_m) != 0.0:
                    surfaced = _at_the_surface(item, home_alt)
        if item.has_position:
            depth = _depth_m(item, home_alt)
            if depth is not None and depth > max_depth_m:
                findings.append(
                    Finding(
                        "error",
                        "too-deep",
                        f"{name} at {depth:g} m depth, beyond the vehicle's {max_depth_m:g} m (max_depth_m)",
                        seq,
                    )
                )
    return findings
