"""MAVLink mission items: the mission model shared by the writers, readers, link and replay.

A :class:`Mission` is a home position plus a sequence of :class:`MissionItem`; ``seq`` is the
position in the file (home is seq 0). Commands and frames are the MAVLink ``MAV_CMD`` and
``MAV_FRAME`` numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from auvmission.errors import InputError

# MAV_CMD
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

# MAV_FRAME
FRAME_GLOBAL = 0
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11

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
}


def command_name(command: int) -> str:
    """A readable name of a MAV_CMD number."""
    return COMMAND_NAMES.get(command, f"MAV_CMD {command}")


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
        values = (*self.params, self.lat_deg, self.lon_deg, self.alt_m)
        if len(self.params) != 4 or any(not math.isfinite(v) for v in values):
            raise InputError(f"mission item {command_name(self.command)} has a non-finite parameter")
        if self.frame in GLOBAL_FRAMES and not (
            -90.0 <= self.lat_deg <= 90.0 and -180.0 <= self.lon_deg <= 180.0
        ):
            raise InputError(
                f"mission item {command_name(self.command)} has position "
                f"({self.lat_deg}, {self.lon_deg}) outside lat [-90, 90], lon [-180, 180]"
            )

    @property
    def has_position(self) -> bool:
        return self.frame in GLOBAL_FRAMES and self.command in NAV_COMMANDS


@dataclass(frozen=True, slots=True)
class Mission:
    """A home position (seq 0) and the items after it."""

    home: MissionItem
    items: tuple[MissionItem, ...] = field(default_factory=tuple)

    @property
    def all_items(self) -> tuple[MissionItem, ...]:
        """Home followed by the items, indexed by seq."""
        return (self.home, *self.items)

    def __len__(self) -> int:
        return len(self.items) + 1


def waypoint(lat_deg: float, lon_deg: float, depth_m: float, *, acceptance_m: float) -> MissionItem:
    """A NAV_WAYPOINT at a depth (altitude = -depth, relative to the surface)."""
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
    if profile == "ardusub":
        up = MissionItem(NAV_LAND, FRAME_GLOBAL_RELATIVE_ALT, lat_deg, lon_deg, 0.0)
    elif profile == "generic":
        up = MissionItem(
            NAV_WAYPOINT,
            FRAME_GLOBAL_RELATIVE_ALT,
            lat_deg,
            lon_deg,
            0.0,
            (0.0, acceptance_m, 0.0, 0.0),
        )
    else:
        raise InputError(f"vehicle profile {profile!r} is not one of ardusub, generic")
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


def vertex_item_seqs(n_vertices: int, surfacing_vertices: set[int] | frozenset[int]) -> NDArray[np.int64]:
    """The mission sequence number of each path vertex's waypoint in :func:`build_mission`'s
    layout (the one place that layout is known)."""
    extra = np.zeros(n_vertices, np.int64)
    for v in surfacing_vertices:
        if 0 <= v < n_vertices - 1:
            extra[v + 1 :] += ITEMS_PER_SURFACING
    return ITEMS_BEFORE_PATH + np.arange(n_vertices, dtype=np.int64) + extra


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
    )
    return mission, vertex_item_seqs(len(lat_deg), frozenset(surfacing_vertices))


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
) -> Mission:
    """Mission items for a path: home at the first vertex on the surface, a speed command,
    a waypoint per vertex at its depth, a surfacing manoeuvre after each vertex listed in
    ``surfacing_vertices``, and a last surfacing at the end."""
    if len(lat_deg) == 0:
        raise InputError("a mission needs at least one vertex")
    home = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL, float(lat_deg[0]), float(lon_deg[0]), 0.0)
    items: list[MissionItem] = [
        MissionItem(DO_CHANGE_SPEED, FRAME_MISSION, params=(1.0, float(speed_mps), -1.0, 0.0))
    ]
    last = len(lat_deg) - 1
    for i, (lat, lon, depth) in enumerate(
        zip(lat_deg.tolist(), lon_deg.tolist(), depth_m.tolist(), strict=True)
    ):
        items.append(waypoint(lat, lon, depth, acceptance_m=acceptance_m))
        if i in surfacing_vertices and i != last:
            items.extend(
                surfacing_items(lat, lon, depth, profile=profile, wait_s=wait_s, acceptance_m=acceptance_m)
            )
    lat, lon = float(lat_deg[last]), float(lon_deg[last])
    if profile == "ardusub":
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
