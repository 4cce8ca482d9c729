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

from auvmission.errors import InputError
from auvmission.limits import MAX_MISSION_ITEMS

__all__ = [
    "AMSL_FRAMES",
    "COMMAND_NAMES",
    "CONDITION_DELAY",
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
    "FLOAT32_MAX",
    "FRAME_GLOBAL",
    "FRAME_GLOBAL_INT",
    "FRAME_GLOBAL_RELATIVE_ALT",
    "FRAME_GLOBAL_RELATIVE_ALT_INT",
    "FRAME_GLOBAL_TERRAIN_ALT",
    "FRAME_GLOBAL_TERRAIN_ALT_INT",
    "FRAME_MISSION",
    "GLOBAL_FRAMES",
    "HOME_COMMANDS",
    "MAX_GLOBAL_XY",
    "NAV_COMMANDS",
    "NAV_DELAY",
    "NAV_LAND",
    "NAV_LOITER_TIME",
    "NAV_LOITER_TURNS",
    "NAV_LOITER_UNLIM",
    "NAV_RETURN_TO_LAUNCH",
    "NAV_SPLINE_WAYPOINT",
    "NAV_TAKEOFF",
    "NAV_WAYPOINT",
    "POSITIONAL_DO_COMMANDS",
    "RALLY_COMMANDS",
    "RALLY_POINT",
    "RAW_XY_COMMANDS",
    "RELATIVE_FRAMES",
    "TERRAIN_FRAMES",
    "UNSET_HOME",
    "Mission",
    "MissionItem",
    "command_name",
    "counted",
    "great_circle_m",
    "home_distance_m",
    "home_is_usable",
    "mission_centre",
    "mission_origin",
    "positional_items",
    "too_many_items",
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
NAV_TAKEOFF = 22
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
    NAV_TAKEOFF: "NAV_TAKEOFF",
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


#: DO_ commands whose x/y are a position (DO_SET_HOME, DO_LAND_START, DO_REPOSITION,
#: DO_SET_ROI_LOCATION, DO_SET_ROI): their latitude and longitude are checked as a NAV_'s.
POSITIONAL_DO_COMMANDS = frozenset({179, 189, 192, 195, 201})
#: Commands whose x/y (param5/param6) ArduPilot reads from MISSION_ITEM_INT as whole numbers in
#: every frame, not as degrees x 1e7 (``AP_Mission``'s exception list: DO_DIGICAM_CONFIGURE,
#: DO_DIGICAM_CONTROL, NAV_ATTITUDE_TIME, DO_GIMBAL_MANAGER_PITCHYAW), as Mission Planner sends
#: them: a camera's shooting command 1 in frame 3 is x = 1 on the wire, not 10,000,000.
RAW_XY_COMMANDS = frozenset({202, 203, 42703, 1000})
#: Largest x/y of an item in a global frame that MISSION_ITEM_INT carries (degrees x 1e7 in an
#: int32); a DO_ or CONDITION_ command's x/y (not a position) may be anything up to it.
MAX_GLOBAL_XY = (2**31 - 1) / 1e7
#: The largest finite 32-bit float: MAVLink's params and z are 32-bit floats (``float`` fields).
FLOAT32_MAX = 3.4028234663852886e38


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
        for label, value in (*((f"param{k + 1}", v) for k, v in enumerate(self.params)), ("z", self.alt_m)):
            if abs(value) > FLOAT32_MAX:  # NaN passes
                raise InputError(
                    f"mission item {name} has {label} = {value:g}, beyond the +-3.4e38 of MAVLink's "
                    "32-bit floats: no link can carry it"
                )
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
            if (
                self.command in FENCE_COMMANDS
                or self.command in RALLY_COMMANDS
                or self.command in POSITIONAL_DO_COMMANDS
                or name.startswith("NAV_")
            ):
                raise InputError(
                    f"mission item {name} has position "
                    f"({self.lat_deg}, {self.lon_deg}) outside lat [-90, 90], lon [-180, 180]"
                )
            # a DO_ or CONDITION_ command's x/y are its own params, carried in a global frame as
            # degrees x 1e7 in 32 bits (but for RAW_XY_COMMANDS: whole numbers, see wire_xy)
            beyond = max(abs(self.lat_deg), abs(self.lon_deg)) > MAX_GLOBAL_XY
            if beyond and self.command not in RAW_XY_COMMANDS:
                raise InputError(
                    f"mission item {name} has x/y (param5/param6) ({self.lat_deg}, {self.lon_deg}) beyond "
                    f"+-{MAX_GLOBAL_XY}, which MISSION_ITEM_INT cannot carry in a global frame (x 1e7 in "
                    "32 bits); give it frame 2 (MAV_FRAME_MISSION)"
                )

    @property
    def has_position(self) -> bool:
        return self.frame in GLOBAL_FRAMES and self.command in NAV_COMMANDS


#: Commands a home line is written with: NAV_WAYPOINT (Mission Planner, QGroundControl, MAVProxy,
#: auvmission), 0 (some Mission Planner files) and NAV_TAKEOFF (some older files). A first line
#: with another command is still home, as ArduPilot reads it, but not what its writer meant (and
#: a vehicle that is not ArduPilot flies item 0 as a mission item).
HOME_COMMANDS = frozenset({0, NAV_WAYPOINT, NAV_TAKEOFF})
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


def mission_centre(mission: Mission) -> tuple[float, float]:
    """(lon, lat) of the middle of what the mission spans: its positional items and a usable
    home, longitudes taken continuous from the origin (across the antimeridian) and wrapped back
    to [-180, 180). ``info`` and ``check`` fly a mission in the UTM zone of this point, as a plan
    is made in its area's centroid's (found by an audit: they took the zone of the first point,
    off by a zone at a boundary)."""
    lon0, lat0 = mission_origin(mission)
    points = [(it.lon_deg, it.lat_deg) for _, it in positional_items(mission)]
    if home_is_usable(mission) or not points:
        points.append((lon0, lat0))
    lons = [lon0 + (lon - lon0 + 180.0) % 360.0 - 180.0 for lon, _ in points]
    lats = [lat for _, lat in points]
    lon = 0.5 * (min(lons) + max(lons))
    return (lon + 180.0) % 360.0 - 180.0, 0.5 * (min(lats) + max(lats))


def counted(count: int, noun: str) -> str:
    """A count and its noun, singular for one (the words a conversion reports).

    >>> counted(1, "rally point"), counted(8, "fence item")
    ('1 rally point', '8 fence items')
    """
    return f"{count:,} {noun}{'' if count == 1 else 's'}"


def too_many_items(mission: Mission) -> str | None:
    """What of a mission MAVLink cannot number (it counts items in 16 bits: at most
    ``MAX_MISSION_ITEMS``, home included), in words; ``None`` when it can."""
    for what, count in (
        ("mission", len(mission.all_items)),
        ("fence", len(mission.fence)),
        ("rally points", len(mission.rally)),
    ):
        if count > MAX_MISSION_ITEMS:
            home = " (home included)" if what == "mission" else ""
            return (
                f"the {what} has {count:,} items{home}; MAVLink counts mission items in 16 bits, "
                f"at most {MAX_MISSION_ITEMS:,}"
            )
    return None
