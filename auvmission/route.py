"""The route: the planned path in the projected plane, before it becomes mission items.

A route is the lawnmower path with its surfacings: vertices (projected metres), the depth of each,
which vertices the vehicle surfaces at for a GPS fix, what each leg is for (a transect flown with
sonar, or a turn or transit) and where each vertex lies on the pattern's path (a *path position*:
pattern vertex index plus the fraction of the way to the next vertex, so 3.25 is a quarter of the
way from vertex 3 to vertex 4). A surfacing may sit anywhere on the path: the leg is split there,
the vehicle ascends, holds for the fix, descends and continues the same line. Inside a transect
the waypoint it surfaces after is written its acceptance radius further on (the *approach
point*): the vehicle turns for the next item that far short of a waypoint, so it leaves the line
at the split point itself and goes on from there after the fix, and no strip of the line goes
unseen between the two (the surfacing items themselves are at the split point). With ``[survey]
surfacing_overlap_m`` the approach point is that much further on: the vehicle goes on past the
split point and comes back to it to surface (ArduSub's ``do_surface`` goes to the location at the
depth it is at, then ascends), so that an along-track error leaves no strip between the dive
before and the one after unseen.

The planner works on routes and their timelines (:func:`route_timeline`, the same kinematics as
:func:`auvmission.timeline.build_timeline` without the detour through lat/lon and mission items);
MAVLink items are made once, when the plan is written (:func:`route_mission`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from auvmission.bathymetry import MIN_WAYPOINT_DEPTH_M
from auvmission.build import (
    ASCEND,
    DESCEND,
    HOLD,
    SONAR_OFF,
    SONAR_ON,
    build_mission_layout,
    switch_command,
    vertex_item_seqs,
    vertex_steps,
)
from auvmission.config import PayloadConfig, VehicleConfig
from auvmission.enums import Profile, SonarControl, SonarLegs
from auvmission.errors import InfeasibleMissionError, InputError
from auvmission.flight import ACCEPT_TOLERANCE_M
from auvmission.items import Mission
from auvmission.pattern import Pattern
from auvmission.projection import Projection
from auvmission.timeline import SURFACE_DEPTH_M, Seabed, Timeline
from auvmission.timeline_queries import PARALLEL_TOLERANCE_DEG

__all__ = [
    "POSITION_TOLERANCE",
    "TRANSECT",
    "TURN",
    "Route",
    "TerrainFollowing",
    "approach_points",
    "leg_purposes",
    "logged_legs",
    "make_route",
    "position_at_time",
    "route_mission",
    "route_timeline",
]

#: Leg purposes.
TRANSECT = 1
TURN = 0
#: Path positions closer than this to a pattern vertex are that vertex.
POSITION_TOLERANCE = 1e-9
#: How much wider than the map's window for a leg parallel to the lines a turn or transit is
#: logged in (``sonar_legs = "parallel"``): the map takes the lines' direction from the flown
#: legs, which may differ from the pattern's by a little, and logging a leg the map leaves out
#: costs nothing.
LOGGING_MARGIN_DEG = 1.0


@dataclass(frozen=True)
class Route:
    """Vertices, depths, surfacings and leg purposes of a planned path (see the module docstring).

    ``surface[i]`` says whether the vehicle surfaces for a fix after reaching vertex i (never the
    last: the mission ends with a surfacing anyway); ``purpose[k]`` is ``TRANSECT`` or ``TURN`` for
    the leg from vertex k to k + 1; ``position[i]`` is vertex i's path position on the pattern;
    ``vertex_seq[i]`` the mission item (seq) vertex i becomes; ``payload`` says whether and how the
    mission switches the sonar's logging, ``logged[k]`` whether it logs on leg k (the ``TRANSECT``
    legs and the others the map counts, :func:`logged_legs`); ``terrain_alt_m[i]``, when
    set, is vertex i's altitude above the seabed, written in MAV_FRAME_GLOBAL_TERRAIN_ALT (its
    depth is the seabed's minus that altitude).
    """

    xy_m: NDArray[np.float64]
    depth_m: NDArray[np.float64]
    surface: NDArray[np.bool_]
    purpose: NDArray[np.int8]
    position: NDArray[np.float64]
    vertex_seq: NDArray[np.int64] = field(repr=False)
    payload: PayloadConfig = field(default_factory=PayloadConfig)
    logged: NDArray[np.bool_] | None = field(default=None, repr=False)
    terrain_alt_m: NDArray[np.float64] | None = field(default=None, repr=False)
    #: where each vertex's waypoint is written and its depth there (the vertex itself but at a
    #: surfacing inside a transect: its approach point, see the module docstring); None: the vertices
    approach_xy_m: NDArray[np.float64] | None = field(default=None, repr=False)
    approach_depth_m: NDArray[np.float64] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        n = len(self.xy_m)
        if n == 0:
            raise InputError("a route needs at least one vertex")
        if self.xy_m.shape != (n, 2) or len(self.depth_m) != n or len(self.surface) != n:
            raise InputError("route arrays must have one row per vertex")
        if len(self.purpose) != n - 1:
            raise InputError("a route has one purpose per leg")
        if self.logged is not None and len(self.logged) != n - 1:
            raise InputError("a route has one logging flag per leg")

    def waypoints(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Where each vertex's waypoint is written (projected metres) and its depth there."""
        if self.approach_xy_m is None or self.approach_depth_m is None:
            return self.xy_m, self.depth_m
        return self.approach_xy_m, self.approach_depth_m

    @property
    def surfacing_vertices(self) -> frozenset[int]:
        return frozenset(int(v) for v in np.flatnonzero(self.surface))

    @property
    def length_m(self) -> float:
        return float(np.hypot(*np.diff(self.xy_m, axis=0).T).sum())

    @property
    def logged_legs(self) -> NDArray[np.bool_] | None:
        """Per leg, whether the mission has the sonar logging on it (``logged``, by default the
        ``TRANSECT`` legs); None when the payload switches nothing."""
        if self.payload.sonar_control == SonarControl.NONE:
            return None
        return self.purpose == TRANSECT if self.logged is None else self.logged

    def pattern_index(self, vertices: NDArray[np.int64]) -> NDArray[np.int64]:
        """The route index of pattern vertices (added and surfacing vertices come between them)."""
        return np.searchsorted(self.position, np.asarray(vertices, float) - POSITION_TOLERANCE).astype(
            np.int64
        )

    def steps(self) -> tuple[tuple[str, ...], ...]:
        """The items after each vertex's waypoint (:func:`auvmission.build.vertex_steps`)."""
        return vertex_steps(len(self.xy_m), self.surfacing_vertices, sonar_leg=self.logged_legs)


def logged_legs(
    xy_m: NDArray[np.float64], purpose: NDArray[np.int8], angle_deg: float, sonar_legs: str
) -> NDArray[np.bool_]:
    """The legs of a route the written mission logs the sonar on: the ``TRANSECT`` legs, and every
    other leg the map of ``sonar_legs`` counts, so that the map counts no data the sonar does not
    record: with ``parallel``, the turns and transits within ``PARALLEL_TOLERANCE_DEG`` (and
    :data:`LOGGING_MARGIN_DEG`) of the lines' heading ``angle_deg`` (a transit along a no-go zone's
    edge, say); with ``all``, every leg; with ``logged`` (the map counts what is logged), only the
    ``TRANSECT`` legs.

    >>> xy = np.array([[0.0, 0.0], [0.0, 100.0], [40.0, 100.0], [40.0, 160.0], [40.0, 160.0]])
    >>> purpose = np.array([TRANSECT, TURN, TURN, TURN], np.int8)
    >>> logged_legs(xy, purpose, 0.0, "parallel").tolist()
    [True, False, True, False]
    >>> logged_legs(xy, purpose, 0.0, "logged").tolist()
    [True, False, False, False]
    """
    transect = purpose == TRANSECT
    if sonar_legs == SonarLegs.LOGGED:
        return transect
    d = np.diff(np.asarray(xy_m, float), axis=0)
    moves = np.hypot(d[:, 0], d[:, 1]) > 0.0
    if sonar_legs == SonarLegs.ALL:
        return transect | moves
    heading = np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 180.0
    off = np.abs((heading - angle_deg % 180.0 + 90.0) % 180.0 - 90.0)
    return transect | (moves & (off <= PARALLEL_TOLERANCE_DEG + LOGGING_MARGIN_DEG))


def leg_purposes(pattern: Pattern) -> NDArray[np.int8]:
    """``TRANSECT`` for the legs of the pattern's path that fly a transect, ``TURN`` otherwise."""
    vt = pattern.vertex_transect
    starts = pattern.vertex_starts
    same = (vt[:-1] == vt[1:]) & (vt[:-1] >= 0) & starts[:-1]
    return np.where(same, TRANSECT, TURN).astype(np.int8)


@dataclass(frozen=True)
class TerrainFollowing:
    """Waypoints written as an altitude above the seabed (MAV_FRAME_GLOBAL_TERRAIN_ALT):
    ``altitude_m`` above ``seabed`` (depth, m, positive down, at projected points; NaN off the
    grid), never shallower than ``MIN_WAYPOINT_DEPTH_M``."""

    altitude_m: float
    seabed: Seabed

    def altitudes_m(self, xy_m: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The commanded altitude above the seabed and the depth it makes at each point."""
        seabed_m = np.asarray(self.seabed(xy_m), float)
        if not np.isfinite(seabed_m).all():
            k = int(np.flatnonzero(~np.isfinite(seabed_m))[0])
            raise InfeasibleMissionError(
                f"a waypoint at x = {xy_m[k, 0]:.1f}, y = {xy_m[k, 1]:.1f} m has no seabed depth in "
                "the bathymetry (off its grid, or a cell without data): its altitude above the seabed "
                "is unknown"
            )
        altitude = np.minimum(self.altitude_m, seabed_m - MIN_WAYPOINT_DEPTH_M)
        return altitude, seabed_m - altitude


def _leg_knots(
    added: tuple[NDArray[np.float64], NDArray[np.float64]] | None, n: int
) -> dict[int, list[tuple[float, float]]]:
    """The added vertices of each leg of an ``n``-vertex path: (fraction along it, depth)."""
    knots: dict[int, list[tuple[float, float]]] = {}
    if added is not None:
        for p, d in zip(added[0].tolist(), added[1].tolist(), strict=True):
            v = math.floor(p)
            if not (0 <= v < n - 1 and POSITION_TOLERANCE < p - v < 1.0 - POSITION_TOLERANCE):
                raise InputError(f"added vertex at path position {p} is not inside a leg")
            knots.setdefault(v, []).append((p - v, d))
    return knots


def _surfacing_places(
    surfacings: tuple[float, ...] | list[float], n: int
) -> tuple[dict[int, list[float]], set[int]]:
    """Where the surfacings fall on an ``n``-vertex path: inside legs (leg -> fractions along
    it) and at vertices (within :data:`POSITION_TOLERANCE` of one)."""
    cuts: dict[int, list[float]] = {}
    at_vertex: set[int] = set()
    for p in sorted(set(float(s) for s in surfacings)):
        if not 0.0 <= p <= n - 1:
            raise InputError(f"path position {p} is outside the path (0 to {n - 1})")
        v = math.floor(p + POSITION_TOLERANCE)
        frac = p - v
        if abs(frac) <= POSITION_TOLERANCE or v >= n - 1:
            at_vertex.add(min(v, n - 1))
        elif frac >= 1.0 - POSITION_TOLERANCE:
            at_vertex.add(v + 1)
        else:
            cuts.setdefault(v, []).append(frac)
    return cuts, at_vertex


def make_route(
    pattern: Pattern,
    depths_m: NDArray[np.float64],
    surfacings: tuple[float, ...] | list[float],
    *,
    payload: PayloadConfig | None = None,
    added: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    terrain: TerrainFollowing | None = None,
    approach_m: float = 0.0,
    sonar_legs: str = SonarLegs.LOGGED,
) -> Route:
    """The route of a pattern with surfacings at the given path positions (split where needed).

    ``added`` are vertices inside legs (path positions, increasing, and depths: the tolerance
    waypoints of :func:`auvmission.bathymetry.tolerance_vertices`); they keep their leg's purpose.
    A surfacing position at a vertex surfaces there; one inside a leg adds a vertex at that point,
    at the depth the vehicle passes it (linear between the vertices around it). ``payload``
    (default: none) says how the written mission switches the sonar: on for the transects and
    for the other legs the map of ``sonar_legs`` counts (:func:`logged_legs`; the default,
    ``logged``, the transects alone); ``terrain`` writes the path's waypoints as altitudes above
    the seabed. ``approach_m`` (the vehicle's acceptance radius) puts the waypoint of a surfacing
    inside a transect that far on along the line (:func:`approach_points`).
    """
    payload = payload or PayloadConfig()
    path = pattern.path_xy
    n = len(path)
    purposes = leg_purposes(pattern)
    xy: list[NDArray[np.float64]] = []
    depth: list[float] = []
    surface: list[bool] = []
    purpose: list[int] = []
    position: list[float] = []
    knots = _leg_knots(added, n)
    cuts, at_vertex = _surfacing_places(surfacings, n)
    for v in range(n):
        xy.append(path[v])
        depth.append(float(depths_m[v]))
        surface.append(v in at_vertex and v != n - 1)
        position.append(float(v))
        if v == n - 1:
            break
        profile = [(0.0, float(depths_m[v])), *knots.get(v, []), (1.0, float(depths_m[v + 1]))]
        inside: dict[float, tuple[float, bool]] = {f: (d, False) for f, d in profile[1:-1]}
        for frac in cuts.get(v, []):
            near = [f for f in inside if abs(f - frac) <= POSITION_TOLERANCE]
            if near:  # a surfacing at an added vertex
                inside[near[0]] = (inside[near[0]][0], True)
                continue
            k = next(i for i, (f, _) in enumerate(profile) if f > frac)
            (fa, da), (fb, db) = profile[k - 1], profile[k]
            inside[frac] = (da + (frac - fa) / (fb - fa) * (db - da), True)
        for frac in sorted(inside):
            purpose.append(int(purposes[v]))
            xy.append(path[v] + frac * (path[v + 1] - path[v]))
            depth.append(float(inside[frac][0]))
            surface.append(inside[frac][1])
            position.append(v + frac)
        purpose.append(int(purposes[v]))
    surface_arr = np.array(surface, bool)
    purpose_arr = np.array(purpose, np.int8)
    xy_arr = np.array(xy, float).reshape(-1, 2)
    logged = None
    if payload.sonar_control != SonarControl.NONE:
        logged = logged_legs(xy_arr, purpose_arr, pattern.angle_deg, sonar_legs)
    depth_arr = np.array(depth, float)
    altitude = None
    if terrain is not None:
        altitude, depth_arr = terrain.altitudes_m(xy_arr)
    approach_xy = approach_points(xy_arr, surface_arr, purpose_arr, approach_m)
    approach_depth = None
    if approach_xy is not None:
        approach_depth = depth_arr.copy()
        if terrain is not None and altitude is not None:  # the same altitude, over the seabed there
            moved = np.flatnonzero(np.any(approach_xy != xy_arr, axis=1))
            seabed_m = np.asarray(terrain.seabed(approach_xy[moved]), float)
            if not np.isfinite(seabed_m).all():
                raise InfeasibleMissionError(
                    "a surfacing's approach point has no seabed depth in the bathymetry (off its grid, "
                    "or a cell without data): its altitude above the seabed is unknown"
                )
            approach_depth[moved] = seabed_m - altitude[moved]
    return Route(
        xy_m=xy_arr,
        depth_m=depth_arr,
        surface=surface_arr,
        purpose=purpose_arr,
        position=np.array(position, float),
        vertex_seq=vertex_item_seqs(
            len(xy),
            frozenset(np.flatnonzero(surface_arr).tolist()),
            sonar_leg=logged,
        ),
        payload=payload,
        logged=logged,
        terrain_alt_m=altitude,
        approach_xy_m=approach_xy,
        approach_depth_m=approach_depth,
    )


def approach_points(
    xy_m: NDArray[np.float64], surface: NDArray[np.bool_], purpose: NDArray[np.int8], approach_m: float
) -> NDArray[np.float64] | None:
    """The waypoint positions of a route's vertices: each vertex, but a surfacing vertex between
    two legs of a transect moved ``approach_m`` on along the leg after it (at most half that
    leg), so that a vehicle turning for the next item that far short of the waypoint leaves the
    line at the vertex. None when no vertex moves."""
    n = len(xy_m)
    if approach_m <= 0 or n < 3:
        return None
    inner = np.flatnonzero(surface[1 : n - 1]) + 1
    inner = inner[(purpose[inner - 1] == TRANSECT) & (purpose[inner] == TRANSECT)]
    if not len(inner):
        return None
    out = xy_m.copy()
    step = xy_m[inner + 1] - xy_m[inner]
    length = np.hypot(step[:, 0], step[:, 1])
    ok = length > 0
    shift = np.minimum(approach_m, length / 2.0)
    out[inner[ok]] += step[ok] * (shift[ok] / length[ok])[:, None]
    return out


def route_mission(route: Route, projection: Projection, vehicle: VehicleConfig) -> Mission:
    """The route as MAVLink mission items (``build.build_mission``'s layout, ``route.vertex_seq``)."""
    lon, lat = projection.to_lonlat(route.xy_m[:, 0], route.xy_m[:, 1])
    approach = None
    if route.approach_xy_m is not None and route.approach_depth_m is not None:
        a_lon, a_lat = projection.to_lonlat(route.approach_xy_m[:, 0], route.approach_xy_m[:, 1])
        approach = (np.asarray(a_lat, float), np.asarray(a_lon, float), route.approach_depth_m)
    mission, seqs = build_mission_layout(
        np.asarray(lat, float),
        np.asarray(lon, float),
        route.depth_m,
        route.surfacing_vertices,
        approach=approach,
        speed_mps=vehicle.speed_mps,
        profile=vehicle.profile,
        wait_s=vehicle.hold_s,
        acceptance_m=vehicle.acceptance_radius_m,
        sonar_leg=route.logged_legs,
        payload=route.payload,
        terrain_alt_m=route.terrain_alt_m,
    )
    if not np.array_equal(seqs, route.vertex_seq):  # pragma: no cover - one layout function
        raise RuntimeError("the mission's item layout differs from the route's")
    return mission


class _RouteFlight:
    """The kinematics of :class:`auvmission.flight.Flight` written out again over a route's
    floats (no MissionItems), so that both give the same timeline bit for bit
    (tests/test_route.py and tests/test_surfacing.py compare them): the optimizers' hot path."""

    __slots__ = (
        "alt",
        "alts",
        "depth",
        "dives",
        "fixes",
        "moving",
        "px",
        "py",
        "rows",
        "seqs",
        "speed",
        "switches",
        "t",
        "vz",
        "wait_s",
    )

    def __init__(self, x: float, y: float, vehicle: VehicleConfig) -> None:
        self.speed, self.vz, self.wait_s = (
            vehicle.speed_mps,
            vehicle.vertical_speed_mps,
            vehicle.surface_wait_s,
        )
        self.rows: list[tuple[float, ...]] = []
        self.alts: list[float] = []
        self.switches: list[tuple[int, int, int, float, float]] = []
        self.seqs: list[int] = []
        self.dives: list[int] = []
        self.moving: list[bool] = []
        self.fixes: list[tuple[float, float, float]] = [(0.0, x, y)]
        self.px, self.py, self.depth, self.t = x, y, 0.0, 0.0
        self.alt = math.nan

    def move(
        self,
        seq: int,
        tx: float,
        ty: float,
        target_depth: float,
        accept_m: float,
        target_alt: float = math.nan,
    ) -> None:
        """Fly to ``(tx, ty)`` at ``target_depth``, the leg ending ``accept_m`` short (following
        the seabed ``target_alt`` above it when that is a number: a terrain-frame waypoint)."""
        self.alt = target_alt
        px, py = self.px, self.py
        horizontal = math.hypot(tx - px, ty - py)
        ex, ey = tx, ty
        if accept_m > 0.0 and horizontal > accept_m + ACCEPT_TOLERANCE_M:
            f = 1.0 - accept_m / horizontal
            ex, ey = px + f * (tx - px), py + f * (ty - py)
            horizontal -= accept_m
        duration = max(horizontal / self.speed, abs(target_depth - self.depth) / self.vz)
        if duration <= 0.0:
            return
        self.rows.append((px, py, ex, ey, self.depth, target_depth, self.t, self.t + duration))
        self.alts.append(target_alt)
        self.seqs.append(seq)
        self.dives.append(len(self.fixes) - 1)
        self.moving.append(True)
        self.px, self.py, self.depth, self.t = tx, ty, target_depth, self.t + duration

    def hold(self, seq: int, seconds: float) -> None:
        """Stay ``seconds`` where the vehicle is; a hold on the surface long enough gets a fix."""
        if seconds <= 0.0:
            return
        px, py, depth = self.px, self.py, self.depth
        self.rows.append((px, py, px, py, depth, depth, self.t, self.t + seconds))
        self.alts.append(self.alt)
        self.seqs.append(seq)
        self.dives.append(len(self.fixes) - 1)
        self.moving.append(False)
        self.t += seconds
        if depth <= SURFACE_DEPTH_M and seconds >= self.wait_s:
            self.fixes.append((self.t, px, py))

    def timeline(self) -> Timeline:
        """The segments flown so far."""
        return Timeline.from_segments(
            np.array(self.rows, float),
            dive=self.dives,
            seq=self.seqs,
            fixes=self.fixes,
            moving=self.moving,
            switches=tuple(self.switches),
            terrain_alt_m=self.alts,
        )


def route_timeline(route: Route, vehicle: VehicleConfig) -> Timeline:
    """The timeline of the mission :func:`route_mission` writes, computed on the route itself.

    Same kinematics as :func:`auvmission.timeline.build_timeline` (acceptance radius, depth
    changes at the vertical speed, a fix at the end of each surface hold, the payload's logging
    commands as ``switches``, the altitude of the legs that follow the seabed), item for item.
    """
    accept = vehicle.acceptance_radius_m
    ardusub = vehicle.profile == Profile.ARDUSUB
    ascend_accept = accept if vehicle.profile == Profile.GENERIC else 0.0
    flight = _RouteFlight(float(route.xy_m[0, 0]), float(route.xy_m[0, 1]), vehicle)
    last = len(route.xy_m) - 1
    steps = route.steps()
    way_xy, way_depth = route.waypoints()
    alts = route.terrain_alt_m
    for i in range(last + 1):
        x, y = float(route.xy_m[i, 0]), float(route.xy_m[i, 1])
        seq = int(route.vertex_seq[i])
        alt = math.nan if alts is None else float(alts[i])
        flight.move(seq, float(way_xy[i, 0]), float(way_xy[i, 1]), float(way_depth[i]), accept, alt)
        for step in steps[i]:
            seq += 1
            if step in (SONAR_ON, SONAR_OFF):
                flight.switches.append(
                    (len(flight.rows), seq, *switch_command(route.payload, step == SONAR_ON))
                )
            elif step == ASCEND:
                if ardusub and math.hypot(flight.px - x, flight.py - y) > accept + ACCEPT_TOLERANCE_M:
                    # ArduSub's do_surface goes to the location at the depth it is at, then ascends
                    # (:mod:`auvmission.flight`): back from a surfacing overlap
                    flight.move(seq, x, y, flight.depth, accept)
                    flight.move(seq, x, y, 0.0, 0.0)
                else:
                    flight.move(seq, x, y, 0.0, ascend_accept)
            elif step == HOLD:
                flight.hold(seq, vehicle.hold_s)
            elif step == DESCEND:
                flight.move(seq, x, y, float(route.depth_m[i]), accept)
    end_seq = int(route.vertex_seq[last]) + 1 + len(steps[last])
    x, y = float(route.xy_m[last, 0]), float(route.xy_m[last, 1])
    flight.move(end_seq, x, y, 0.0, ascend_accept)
    return flight.timeline()


def position_at_time(route: Route, timeline: Timeline, t_s: float) -> float:
    """The path position of the vehicle at time ``t_s`` of a route's timeline (during a
    surfacing manoeuvre: the position of its vertex)."""
    k = int(np.clip(np.searchsorted(timeline.t1_s, t_s, side="left"), 0, len(timeline.t1_s) - 1))
    seq = int(timeline.seq[k])
    j = int(np.searchsorted(route.vertex_seq, seq, side="right")) - 1
    if j < 0:
        return 0.0
    if route.vertex_seq[j] != seq or j == 0:
        return float(route.position[j])  # a manoeuvre at vertex j, or the first descent
    # the waypoint leg from vertex j - 1 to j; the timeline leg may end short (acceptance radius)
    a, b = route.xy_m[j - 1], route.xy_m[j]
    full = math.dist(a, b)
    if full <= 0.0:
        return float(route.position[j])
    t0, t1 = float(timeline.t0_s[k]), float(timeline.t1_s[k])
    covered = float(np.hypot(*(timeline.xy1[k] - timeline.xy0[k])))
    frac_t = 0.0 if t1 <= t0 else min(max((t_s - t0) / (t1 - t0), 0.0), 1.0)
    frac = frac_t * covered / full
    return float(route.position[j - 1] + frac * (route.position[j] - route.position[j - 1]))
