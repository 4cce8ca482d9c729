"""The mission items a planned path becomes: waypoints at depth (or above the seabed), the
"surface, wait for a fix, dive again" manoeuvre, the payload's sonar switches, and the layout of
the items that follow each vertex's waypoint (:func:`vertex_steps`, the one place it is known).

The items themselves (:class:`~auvmission.items.MissionItem`, :class:`~auvmission.items.Mission`)
and MAVLink's numbers are :mod:`auvmission.items`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from auvmission.config import PayloadConfig
from auvmission.enums import Profile, SonarControl
from auvmission.errors import InputError
from auvmission.items import (
    DO_CHANGE_SPEED,
    DO_SET_RELAY,
    DO_SET_SERVO,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_GLOBAL_TERRAIN_ALT,
    FRAME_MISSION,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_WAYPOINT,
    Mission,
    MissionItem,
)

__all__ = [
    "ASCEND",
    "DESCEND",
    "HOLD",
    "ITEMS_BEFORE_PATH",
    "ITEMS_PER_SURFACING",
    "SONAR_OFF",
    "SONAR_ON",
    "build_mission",
    "build_mission_layout",
    "surfacing_items",
    "switch_command",
    "switch_item",
    "vertex_item_seqs",
    "vertex_steps",
    "waypoint",
]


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
    approach: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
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
        approach=approach,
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
    approach: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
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

    With ``approach`` (latitude, longitude and depth per vertex) each vertex's waypoint is
    written there and its surfacing items at the vertex (a surfacing inside a transect, whose
    waypoint is written the acceptance radius further on: :func:`auvmission.route.approach_points`).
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
        if approach is None:
            items.append(waypoint(lat, lon, depth, acceptance_m=acceptance_m, terrain_alt_m=above))
        else:
            way = (float(approach[0][i]), float(approach[1][i]), float(approach[2][i]))
            items.append(waypoint(*way, acceptance_m=acceptance_m, terrain_alt_m=above))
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
