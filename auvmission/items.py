"""MAVLink mission items: the mission model shared by the writers, readers, link and replay.

A :class:`Mission` is a home position plus a sequence of :class:`MissionItem`; ``seq`` is the
position in the file (home is seq 0). Commands and frames are the MAVLink ``MAV_CMD`` and
``MAV_FRAME`` numbers. A mission also holds the vehicle's geofence and rally points, each its own
MAVLink mission type (``MAV_MISSION_TYPE_FENCE``, ``_RALLY``), with no home item.

Items keep what a file means: params 1-4 may be NaN (MAVLink and QGroundControl use it for
"unchanged" or "default", e.g. a waypoint's yaw); x/y of an item in ``MAV_FRAME_MISSION`` are plain
numbers, not degrees (they travel unscaled in MISSION_ITEM_INT). A home at 0, 0 is "not set"
(ArduPilot, QGroundControl).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from auvmission.config import PayloadConfig
from auvmission.enums import Profile, SonarControl
from auvmission.errors import InputError

__all__ = [
    "AMSL_FRAMES",
    "ASCEND",
    "COMMAND_NAMES",
    "CONDITION_DELAY",
    "DESCEND",
    "DO_CHANGE_SPEED",
    "DO_JUMP",
    "DO_SET_RELAY",
    "DO_SET_SERVO",
    "EARTH_RADIUS_M",
    "FAR_HOME_M",
    "FENCE_CIRCLE_EXCLUSION",
    "FENCE_CIRCLE_INCLUSION",
    "FENCE_COMMANDS",
    "FENCE_POLYGON_VERTEX_EXCLUSION",
    "FENCE_POLYGON_VERTEX_INCLUSION",
    "FENCE_RETURN_POINT",
    "FRAME_GLOBAL",
    "FRAME_GLOBAL_INT",
    "FRAME_GLOBAL_RELATIVE_ALT",
    "FRAME_GLOBAL_RELATIVE_ALT_INT",
    "FRAME_GLOBAL_TERRAIN_ALT",
    "FRAME_GLOBAL_TERRAIN_ALT_INT",
    "FRAME_MISSION",
    "GLOBAL_FRAMES",
    "HOLD",
    "ITEMS_BEFORE_PATH",
    "ITEMS_PER_SURFACING",
    "NAV_COMMANDS",
    "NAV_DELAY",
    "NAV_LAND",
    "NAV_LOITER_TIME",
    "NAV_LOITER_TURNS",
    "NAV_LOITER_UNLIM",
    "NAV_RETURN_TO_LAUNCH",
    "NAV_SPLINE_WAYPOINT",
    "NAV_WAYPOINT",
    "RALLY_COMMANDS",
    "RALLY_POINT",
    "RELATIVE_FRAMES",
    "SONAR_OFF",
    "SONAR_ON",
    "TERRAIN_FRAMES",
    "UNSET_HOME",
    "Mission",
    "MissionItem",
    "build_mission",
    "build_mission_layout",
    "command_name",
    "great_circle_m",
    "home_distance_m",
    "home_is_usable",
    "mission_origin",
    "positional_items",
    "surfacing_items",
    "switch_command",
    "switch_item",
    "vertex_item_seqs",
    "vertex_steps",
    "waypoint",
]

# MAV_CMD. The numbers and names are MAVLink's; they are written here, not read from pymavlink's
# enums, because importing pymavlink's dialect costs about 75 ms (python -X importtime), as much
# as the whole start-up of ``auvmission info`` or ``check``, which read and name items without
# pymavlink (tests/test_startup.py). tests/test_items.py checks every number and name here and
# in auvmission.check against pymavlink.dialects.v20.ardupilotmega (MAVLink's common commands
# and ArduPilot's), so the table cannot drift; :func:`command_name` asks pymavlink for the rest.
NAV_WAYPOINT = 16
NAV_LOITER_UNLIM = 17
NAV_LOITER_TURNS = 18
NAV_LOITER_TIME = 19
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_SPLINE_WAYPOINT = 82
NAV_DELAY = 93
CONDITION_DELAY = 112
DO_JUMP = 177
DO_CHANGE_SPEED = 178
DO_SET_RELAY = 181
DO_SET_SERVO = 183
FENCE_RETURN_POINT = 5000
FENCE_POLYGON_VERTEX_INCLUSION = 5001
FENCE_POLYGON_VERTEX_EXCLUSION = 5002
FENCE_CIRCLE_INCLUSION = 5003
FENCE_CIRCLE_EXCLUSION = 5004
RALLY_POINT = 5100

#: Commands that belong to the geofence (MAV_MISSION_TYPE_FENCE).
FENCE_COMMANDS = frozenset(
    {
        FENCE_RETURN_POINT,
        FENCE_POLYGON_VERTEX_INCLUSION,
        FENCE_POLYGON_VERTEX_EXCLUSION,
        FENCE_CIRCLE_INCLUSION,
        FENCE_CIRCLE_EXCLUSION,
    }
)
#: Commands that belong to the rally points (MAV_MISSION_TYPE_RALLY).
RALLY_COMMANDS = frozenset({RALLY_POINT})

# MAV_FRAME
FRAME_GLOBAL = 0
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11

#: Frames whose altitude is above mean sea level (depth = home altitude - altitude).
AMSL_FRAMES = frozenset({FRAME_GLOBAL, FRAME_GLOBAL_INT})
#: Frames whose altitude is relative to home (the surface): depth = -altitude.
RELATIVE_FRAMES = frozenset({FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT})
#: Frames whose altitude is above the terrain (for an AUV, the seabed): depth = seabed - altitude.
TERRAIN_FRAMES = frozenset({FRAME_GLOBAL_TERRAIN_ALT, FRAME_GLOBAL_TERRAIN_ALT_INT})

GLOBAL_FRAMES = frozenset(
    {
        FRAME_GLOBAL,
        FRAME_GLOBAL_RELATIVE_ALT,
        FRAME_GLOBAL_INT,
        FRAME_GLOBAL_RELATIVE_ALT_INT,
        FRAME_GLOBAL_TERRAIN_ALT,
        FRAME_GLOBAL_TERRAIN_ALT_INT,
    }
)

#: Commands that carry a position the vehicle goes to.
NAV_COMMANDS = frozenset(
    {NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME, NAV_LAND, NAV_SPLINE_WAYPOINT}
)

COMMAND_NAMES = {
    NAV_WAYPOINT: "NAV_WAYPOINT",
    NAV_LOITER_UNLIM: "NAV_LOITER_UNLIM",
    NAV_LOITER_TURNS: "NAV_LOITER_TURNS",
    NAV_LOITER_TIME: "NAV_LOITER_TIME",
    NAV_RETURN_TO_LAUNCH: "NAV_RETURN_TO_LAUNCH",
    NAV_LAND: "NAV_LAND",
    NAV_SPLINE_WAYPOINT: "NAV_SPLINE_WAYPOINT",
    NAV_DELAY: "NAV_DELAY",
    CONDITION_DELAY: "CONDITION_DELAY",
    DO_JUMP: "DO_JUMP",
    DO_CHANGE_SPEED: "DO_CHANGE_SPEED",
    FENCE_RETURN_POINT: "NAV_FENCE_RETURN_POINT",
    FENCE_POLYGON_VERTEX_INCLUSION: "NAV_FENCE_POLYGON_VERTEX_INCLUSION",
    FENCE_POLYGON_VERTEX_EXCLUSION: "NAV_FENCE_POLYGON_VERTEX_EXCLUSION",
    FENCE_CIRCLE_INCLUSION: "NAV_FENCE_CIRCLE_INCLUSION",
    FENCE_CIRCLE_EXCLUSION: "NAV_FENCE_CIRCLE_EXCLUSION",
    RALLY_POINT: "NAV_RALLY_POINT",
    DO_SET_RELAY: "DO_SET_RELAY",
    DO_SET_SERVO: "DO_SET_SERVO",
}


def command_name(command: int) -> str:
    """A readable name of a MAV_CMD number (pymavlink's MAV_CMD enum for the ones not listed).

    >>> command_name(16), command_name(203), command_name(65000)
    ('NAV_WAYPOINT', 'DO_DIGICAM_CONTROL', 'MAV_CMD 65000')
    """
    if command in COMMAND_NAMES:
        return COMMAND_NAMES[command]
    from pymavlink.dialects.v20 import ardupilotmega  # the dialect alone: no wire protocol chosen

    entry = ardupilotmega.enums["MAV_CMD"].get(command)
    if entry is None or entry.name.endswith("ENUM_END"):
        return f"MAV_CMD {command}"
    return str(entry.name).removeprefix("MAV_CMD_")


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One MAVLink mission item (MISSION_ITEM_INT without the transport fields)."""

    command: int
    frame: int = FRAME_GLOBAL_RELATIVE_ALT
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    autocontinue: bool = True

    def __post_init__(self) -> None:
        name = command_name(self.command)
        if len(self.params) != 4:
            raise InputError(f"mission item {name} needs 4 params, has {len(self.params)}")
        if any(math.isinf(v) for v in (*self.params, self.lat_deg, self.lon_deg, self.alt_m)):
            raise InputError(f"mission item {name} has an infinite parameter")
        positional = self.frame in GLOBAL_FRAMES and (
            self.command in NAV_COMMANDS or self.command in FENCE_COMMANDS or self.command in RALLY_COMMANDS
        )
        if math.isnan(self.lat_deg) or math.isnan(self.lon_deg):
            raise InputError(
                f"mission item {name} has x/y (param5/param6) NaN: MISSION_ITEM_INT cannot carry it"
            )
        if positional and math.isnan(self.alt_m):
            raise InputError(f"mission item {name} goes to a position but its altitude is NaN")
        if self.frame in GLOBAL_FRAMES and not (
            -90.0 <= self.lat_deg <= 90.0 and -180.0 <= self.lon_deg <= 180.0
        ):
            raise InputError(
                f"mission item {name} has position "
                f"({self.lat_deg}, {self.lon_deg}) outside lat [-90, 90], lon [-180, 180]"
            )

    @property
    def has_position(self) -> bool:
        return self.frame in GLOBAL_FRAMES and self.command in NAV_COMMANDS


#: The home of a mission file that has none (header-only files, fence or rally files).
UNSET_HOME = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL, 0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class Mission:
    """A home position (seq 0), the items after it, and the geofence and rally points.

    ``fence`` holds FENCE_* items (polygon vertices with param1 = the polygon's vertex count,
    circles with param1 = radius, a return point), ``rally`` NAV_RALLY_POINT items, each in
    their own MAVLink mission type. ``home_set`` is False for a home at 0, 0.
    """

    home: MissionItem = UNSET_HOME
    items: tuple[MissionItem, ...] = field(default_factory=tuple)
    fence: tuple[MissionItem, ...] = field(default_factory=tuple)
    rally: tuple[MissionItem, ...] = field(default_factory=tuple)

    @property
    def home_set(self) -> bool:
        """False when home is 0, 0 (ArduPilot and QGroundControl: not set)."""
        return not (self.home.lat_deg == 0.0 and self.home.lon_deg == 0.0)

    @property
    def is_empty(self) -> bool:
        """No mission items (home aside), no fence and no rally point."""
        return not self.items and not self.fence and not self.rally

    @property
    def all_items(self) -> tuple[MissionItem, ...]:
        """Home followed by the items, indexed by seq."""
        return (self.home, *self.items)

    def __len__(self) -> int:
        return len(self.items) + 1


#: A home further than this (m) from every positional item is not where the mission starts (a
#: simulator's default home on another continent, a stale home): it is used for nothing but home.
FAR_HOME_M = 100_000.0
EARTH_RADIUS_M = 6_371_008.8


def great_circle_m(lat1_deg: float, lon1_deg: float, lat2_deg: float, lon2_deg: float) -> float:
    """Great-circle distance on the mean Earth sphere (haversine), metres."""
    p1, p2 = math.radians(lat1_deg), math.radians(lat2_deg)
    dp, dl = p2 - p1, math.radians(lon2_deg - lon1_deg)
    h = math.sin(dp / 2.0) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2.0) ** 2
    return 2.0 * EARTH_RADIUS_M * math.asin(min(1.0, math.sqrt(h)))


def positional_items(mission: Mission) -> list[tuple[int, MissionItem]]:
    """(seq, item) of the mission items that go to a position (not 0, 0: "here")."""
    return [
        (seq, it)
        for seq, it in enumerate(mission.all_items)
        if seq > 0 and it.has_position and not (it.lat_deg == 0.0 and it.lon_deg == 0.0)
    ]


def home_distance_m(mission: Mission) -> float | None:
    """Distance from home to the nearest positional item (None: no home or no such item)."""
    located = positional_items(mission)
    if not mission.home_set or not located:
        return None
    h = mission.home
    return min(great_circle_m(h.lat_deg, h.lon_deg, it.lat_deg, it.lon_deg) for _, it in located)


def home_is_usable(mission: Mission) -> bool:
    """Home is set and within :data:`FAR_HOME_M` of the mission (or the mission has no position)."""
    distance = home_distance_m(mission)
    return mission.home_set and (distance is None or distance <= FAR_HOME_M)


def mission_origin(mission: Mission) -> tuple[float, float]:
    """(lon, lat) where the mission starts: home when usable, else its first positional item."""
    located = positional_items(mission)
    if home_is_usable(mission) or not located:
        return mission.home.lon_deg, mission.home.lat_deg
    first = located[0][1]
    return first.lon_deg, first.lat_deg


def waypoint(
    lat_deg: float,
    lon_deg: float,
    depth_m: float,
    *,
    acceptance_m: float,
    terrain_alt_m: float | None = None,
) -> MissionItem:
    """A NAV_WAYPOINT at a depth (altitude = -depth, relative to the surface), or, with
    ``terrain_alt_m``, at that altitude above the seabed (MAV_FRAME_GLOBAL_TERRAIN_ALT)."""
    if terrain_alt_m is not None:
        if not terrain_alt_m >= 0.0:
            raise InputError(f"an altitude above the terrain must be >= 0, not {terrain_alt_m}")
        return MissionItem(
            NAV_WAYPOINT,
            FRAME_GLOBAL_TERRAIN_ALT,
            lat_deg,
            lon_deg,
            terrain_alt_m + 0.0,
            (0.0, acceptance_m, 0.0, 0.0),
        )
    return MissionItem(
        NAV_WAYPOINT,
        FRAME_GLOBAL_RELATIVE_ALT,
        lat_deg,
        lon_deg,
        -depth_m + 0.0,
        (0.0, acceptance_m, 0.0, 0.0),
    )


def surfacing_items(
    lat_deg: float,
    lon_deg: float,
    depth_m: float,
    *,
    profile: str,
    wait_s: float,
    acceptance_m: float,
) -> list[MissionItem]:
    """The "surface, wait for a GPS fix, dive again" manoeuvre at a vertex.

    ``ardusub``: NAV_LAND (surface) at the vertex, NAV_LOITER_TIME at altitude 0 for the fix,
    NAV_WAYPOINT back at depth. ``generic``: NAV_WAYPOINT at altitude 0, NAV_LOITER_TIME,
    NAV_WAYPOINT back at depth.
    """
    Profile.check("vehicle profile", profile)
    if profile == Profile.ARDUSUB:
        up = MissionItem(NAV_LAND, FRAME_GLOBAL_RELATIVE_ALT, lat_deg, lon_deg, 0.0)
    else:
        up = MissionItem(
            NAV_WAYPOINT,
            FRAME_GLOBAL_RELATIVE_ALT,
            lat_deg,
            lon_deg,
            0.0,
            (0.0, acceptance_m, 0.0, 0.0),
        )
    hold = MissionItem(
        NAV_LOITER_TIME,
        FRAME_GLOBAL_RELATIVE_ALT,
        lat_deg,
        lon_deg,
        0.0,
        (float(wait_s), 0.0, 0.0, 0.0),
    )
    down = waypoint(lat_deg, lon_deg, depth_m, acceptance_m=acceptance_m)
    return [up, hold, down]


#: Items a surfacing manoeuvre adds after its vertex's waypoint (see :func:`surfacing_items`).
ITEMS_PER_SURFACING = 3
#: Items before the first vertex's waypoint: home (seq 0) and the speed command.
ITEMS_BEFORE_PATH = 2
#: The items that follow a vertex's waypoint in :func:`build_mission`'s layout, by name:
#: sonar logging off and on (the payload's command) and the surfacing manoeuvre's three items.
SONAR_OFF, SONAR_ON, ASCEND, HOLD, DESCEND = "off", "on", "ascend", "hold", "descend"


def switch_command(payload: PayloadConfig, on: bool) -> tuple[int, float, float]:
    """The payload command that switches the sonar's logging on or off: ``(command, param1,
    param2)`` of DO_SET_RELAY (relay instance, 1 or 0) or DO_SET_SERVO (channel, PWM)."""
    if payload.sonar_control == SonarControl.RELAY:
        return DO_SET_RELAY, float(payload.relay), 1.0 if on else 0.0
    if payload.sonar_control == SonarControl.SERVO:
        return DO_SET_SERVO, float(payload.servo_channel), float(payload.pwm_on if on else payload.pwm_off)
    raise InputError(f"sonar_control {payload.sonar_control!r} switches nothing")


def switch_item(payload: PayloadConfig, on: bool) -> MissionItem:
    """The DO_SET_RELAY or DO_SET_SERVO item of :func:`switch_command`."""
    command, param1, param2 = switch_command(payload, on)
    return MissionItem(command, FRAME_MISSION, params=(param1, param2, 0.0, 0.0))


def vertex_steps(
    n_vertices: int,
    surfacing_vertices: set[int] | frozenset[int],
    *,
    sonar_leg: NDArray[np.bool_] | None = None,
) -> tuple[tuple[str, ...], ...]:
    """The layout of :func:`build_mission`: for each path vertex, the items that follow its
    waypoint (the one place that layout is known).

    A surfacing (not at the last vertex) adds ``ascend, hold, descend``. With ``sonar_leg`` (per
    leg: whether it is flown with the sonar logging) the logging is switched on right after the
    waypoint a sonar leg starts from and off right after the one a run of sonar legs ends at; it is
    off during surfacings (off before the ascent, on again after the descent when the line goes on)
    and at the end of the mission.
    """
    if sonar_leg is not None and len(sonar_leg) != max(n_vertices - 1, 0):
        raise InputError(f"sonar_leg has {len(sonar_leg)} entries for {max(n_vertices - 1, 0)} legs")
    last = n_vertices - 1
    logging = False
    steps: list[tuple[str, ...]] = []
    for v in range(n_vertices):
        after: list[str] = []
        surfaces = v in surfacing_vertices and v != last
        wanted = sonar_leg is not None and v != last and bool(sonar_leg[v])
        if logging and (surfaces or not wanted):
            after.append(SONAR_OFF)
            logging = False
        if surfaces:
            after.extend((ASCEND, HOLD, DESCEND))
        if wanted and not logging:
            after.append(SONAR_ON)
            logging = True
        steps.append(tuple(after))
    return tuple(steps)


def vertex_item_seqs(
    n_vertices: int,
    surfacing_vertices: set[int] | frozenset[int],
    *,
    sonar_leg: NDArray[np.bool_] | None = None,
) -> NDArray[np.int64]:
    """The mission sequence number of each path vertex's waypoint in :func:`build_mission`'s
    layout (:func:`vertex_steps`)."""
    steps = vertex_steps(n_vertices, surfacing_vertices, sonar_leg=sonar_leg)
    sizes = np.array([1 + len(s) for s in steps], np.int64)
    return ITEMS_BEFORE_PATH + np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)


def _logged_legs(
    payload: PayloadConfig | None, sonar_leg: NDArray[np.bool_] | None
) -> NDArray[np.bool_] | None:
    """``sonar_leg`` when the payload switches the sonar, else None (no logging commands)."""
    if payload is None or payload.sonar_control == "none":
        return None
    if sonar_leg is None:
        raise InputError(f"sonar_control = {payload.sonar_control!r} needs the sonar legs of the path")
    return sonar_leg


def build_mission_layout(
    lat_deg: NDArray[np.float64],
    lon_deg: NDArray[np.float64],
    depth_m: NDArray[np.float64],
    surfacing_vertices: set[int] | frozenset[int],
    *,
    speed_mps: float,
    profile: str,
    wait_s: float,
    acceptance_m: float,
    sonar_leg: NDArray[np.bool_] | None = None,
    payload: PayloadConfig | None = None,
    terrain_alt_m: NDArray[np.float64] | None = None,
) -> tuple[Mission, NDArray[np.int64]]:
    """As :func:`build_mission`, also returning which item (seq) each vertex became."""
    mission = build_mission(
        lat_deg,
        lon_deg,
        depth_m,
        surfacing_vertices,
        speed_mps=speed_mps,
        profile=profile,
        wait_s=wait_s,
        acceptance_m=acceptance_m,
        sonar_leg=sonar_leg,
        payload=payload,
        terrain_alt_m=terrain_alt_m,
    )
    logged = _logged_legs(payload, sonar_leg)
    return mission, vertex_item_seqs(len(lat_deg), frozenset(surfacing_vertices), sonar_leg=logged)


def build_mission(
    lat_deg: NDArray[np.float64],
    lon_deg: NDArray[np.float64],
    depth_m: NDArray[np.float64],
    surfacing_vertices: set[int] | frozenset[int],
    *,
    speed_mps: float,
    profile: str,
    wait_s: float,
    acceptance_m: float,
    sonar_leg: NDArray[np.bool_] | None = None,
    payload: PayloadConfig | None = None,
    terrain_alt_m: NDArray[np.float64] | None = None,
) -> Mission:
    """Mission items for a path: home at the first vertex on the surface, a speed command,
    a waypoint per vertex at its depth, a surfacing manoeuvre after each vertex listed in
    ``surfacing_vertices``, and a last surfacing at the end.

    With a ``payload`` whose ``sonar_control`` is ``relay`` or ``servo``, its command switches the
    sonar's logging on for the legs ``sonar_leg`` marks and off elsewhere (:func:`vertex_steps`);
    ArduPilot runs a DO command that follows a waypoint when the vehicle reaches that waypoint.

    With ``terrain_alt_m`` (per vertex, >= 0) the vertices' waypoints are written in
    MAV_FRAME_GLOBAL_TERRAIN_ALT at that altitude above the seabed; home and the surfacing items
    (the descent back to the vertex's depth included) stay relative to home.
    """
    if len(lat_deg) == 0:
        raise InputError("a mission needs at least one vertex")
    logged = _logged_legs(payload, sonar_leg)
    steps = vertex_steps(len(lat_deg), frozenset(surfacing_vertices), sonar_leg=logged)
    switches = (
        {}
        if payload is None or logged is None
        else {
            SONAR_ON: switch_item(payload, True),
            SONAR_OFF: switch_item(payload, False),
        }
    )
    home = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL, float(lat_deg[0]), float(lon_deg[0]), 0.0)
    items: list[MissionItem] = [
        MissionItem(DO_CHANGE_SPEED, FRAME_MISSION, params=(1.0, float(speed_mps), -1.0, 0.0))
    ]
    last = len(lat_deg) - 1
    for i, (lat, lon, depth) in enumerate(
        zip(lat_deg.tolist(), lon_deg.tolist(), depth_m.tolist(), strict=True)
    ):
        above = None if terrain_alt_m is None else float(terrain_alt_m[i])
        items.append(waypoint(lat, lon, depth, acceptance_m=acceptance_m, terrain_alt_m=above))
        for step in steps[i]:
            if step in switches:
                items.append(switches[step])
            elif step == ASCEND:
                items.extend(
                    surfacing_items(
                        lat, lon, depth, profile=profile, wait_s=wait_s, acceptance_m=acceptance_m
                    )
                )
    lat, lon = float(lat_deg[last]), float(lon_deg[last])
    if profile == Profile.ARDUSUB:
        items.append(MissionItem(NAV_LAND, FRAME_GLOBAL_RELATIVE_ALT, lat, lon, 0.0))
    else:
        items.append(
            MissionItem(
                NAV_WAYPOINT,
                FRAME_GLOBAL_RELATIVE_ALT,
                lat,
                lon,
                0.0,
                (0.0, acceptance_m, 0.0, 0.0),
            )
        )
    return Mission(home, tuple(items))
