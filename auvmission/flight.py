"""The kinematic vehicle that flies mission items, one at a time, for the timeline.

:class:`Flight` is the interpreter :func:`auvmission.timeline.build_timeline` runs: each item
moves the vehicle, holds it, changes its speed, switches the sonar's logging or jumps, as the
module docstring of :mod:`auvmission.timeline` says; ArduSub's readings (altitude 0, its own
waypoint radius, CONDITION_DELAY, the items it skips: :func:`auvmission.item_rules.ardusub_skips`)
are kept here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from auvmission.config import VehicleConfig
from auvmission.enums import Profile
from auvmission.errors import InputError
from auvmission.item_rules import (
    CONDITION_DISTANCE,
    JUMP_FOREVER,
    MAX_JUMP_LOOPS,
    MAX_JUMP_SLOTS,
    ardusub_skips,
    is_navigation,
    jump_target_valid,
    stored_alt_m,
    stored_circle,
    stored_hold_s,
    time_of_day,
)
from auvmission.items import (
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
    TERRAIN_FRAMES,
    MissionItem,
    command_name,
)

__all__ = ["ACCEPT_TOLERANCE_M", "SURFACE_DEPTH_M", "Flight"]

#: A vehicle this shallow (m) is at the surface and can get a GPS fix: ArduSub's SURFACE_DEPTH
#: default, -10 cm (found by an audit: 0.3 m counted a hold 25 cm under water as a fix).
SURFACE_DEPTH_M = 0.1
#: A waypoint this little (m) beyond the acceptance radius is within it: a planned surfacing's
#: waypoint lies exactly the radius from the one before it, and whether the lat/lon of a file's
#: rounding put it a micrometre inside or outside made that leg 2 m long or 0 m (found by an
#: audit: one plan's length differed by 6 m between its .waypoints, its .plan and report.json).
ACCEPT_TOLERANCE_M = 1e-3


def _within_s(to_target_m: float, travel_m: float, leg_s: float, within_m: float) -> float:
    """When (s after it starts) a leg that starts ``to_target_m`` from its destination and flies
    ``travel_m`` towards it in ``leg_s`` comes within ``within_m`` of it; inf when it does not.

    >>> _within_s(100.0, 100.0, 50.0, 20.0), _within_s(100.0, 70.0, 35.0, 20.0)
    (40.0, inf)
    >>> _within_s(10.0, 10.0, 5.0, 20.0)
    0.0
    """
    if to_target_m <= within_m:
        return 0.0
    short = to_target_m - within_m
    if travel_m < short - 1e-9 or travel_m <= 0.0:
        return math.inf
    return leg_s * short / travel_m


#: AC_Circle's turn rate (deg/s, CIRCLE_RATE's default): a circle of a small radius is flown
#: at it, slower than the vehicle's speed.
CIRCLE_RATE_DEG_S = 20.0
#: A modelled circle's turn is flown as a polygon of sides about this long (m), 16 to 72 of them
#: (a 16-gon is 0.6 % shorter than its circle; its legs are timed as the circle's arcs).
CIRCLE_SIDE_M = 20.0
CIRCLE_MIN_SIDES = 16
CIRCLE_MAX_SIDES = 72
CIRCLE_MAX_LEGS = 4096
#: ArduSub starts circling where it is when it is within this (m) of the circle's edge.
CIRCLE_EDGE_M = 3.0

#: DO_CHANGE_SPEED speed types (param1, MAVLink's SPEED_TYPE) that set a vertical speed: climb
#: and descent.
VERTICAL_SPEED_TYPES = (2.0, 3.0)


@dataclass
class Flight:
    """The vehicle's state while :func:`auvmission.timeline.build_timeline` executes a mission,
    item by item: where it is, how deep, the time, its speed, and the segments (``rows``: x0, y0,
    x1, y1, depth0, depth1, t0, t1, dive, seq, moving, altitude above the seabed), fixes and notes
    so far. Mutable: it is the interpreter's state, not a value."""

    items: tuple[MissionItem, ...]
    xs: NDArray[np.float64]
    ys: NDArray[np.float64]
    depths: NDArray[np.float64]
    home_xy: tuple[float, float]
    vehicle: VehicleConfig
    speed: float
    pos: tuple[float, float]
    depth: float = 0.0
    #: the altitude above the seabed it holds (a terrain-frame item), NaN when it holds a depth
    alt: float = math.nan
    t: float = 0.0
    rows: list[tuple[float, float, float, float, float, float, float, float, int, int, bool, float]] = field(
        default_factory=list
    )
    fixes: list[tuple[float, float, float]] = field(default_factory=list)
    unsupported: dict[int, str] = field(default_factory=dict)
    #: the items an ``ardusub`` vehicle skipped (:func:`auvmission.item_rules.ardusub_skips`)
    skipped: list[int] = field(default_factory=list)
    switches: list[tuple[int, int, int, float, float]] = field(default_factory=list)
    jumps_left: dict[int, int] = field(default_factory=dict)
    #: When the next DO command may run (CONDITION_DELAY), and the DO commands held back till then
    #: (due, seq, command, param1, param2, the condition that held it back).
    do_clock: float = 0.0
    deferred: list[tuple[float, int, int, float, float, str]] = field(default_factory=list)
    #: After a CONDITION_DISTANCE: the conditions and DO commands that follow it, as ``(kind,
    #: value, seq, command, param1, param2)`` (kind "delay", "distance" or "do"), timed when the
    #: leg to the next navigation item starts (``_open_gate``), from ``gate_clock``.
    gate: list[tuple[str, float, int, int, float, float]] = field(default_factory=list)
    gate_clock: float = 0.0
    #: Whether a DO or condition command has been reached since the last navigation item, and why
    #: the DO commands until the next one are not run ('' when they are): ArduPilot's mission
    #: library runs them one after another from the first, up to a navigation item, flown or not.
    do_since_nav: bool = False
    do_cut: str = ""
    #: The DO and condition commands the vehicle never runs (an ArduSub-skipped item before them).
    not_run: list[int] = field(default_factory=list)
    #: The DO commands after a loop that also ran as its last pass started (:meth:`_run_past_jump`),
    #: with their notes; and those of its chain not run yet (held back by a condition), each with
    #: its loop's DO_JUMP.
    run_early: dict[int, str] = field(default_factory=dict)
    early_pending: dict[int, int] = field(default_factory=dict)
    #: The seabed depth at points (the mission file's bathymetry), for a terrain-frame item at
    #: 0, 0: "here", its depth read where the vehicle is when it gets there.
    seabed: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None
    #: The radius (m) a NAV_LOITER_TURNS of radius 0 circles at: the last circle's (AC_Circle
    #: keeps it), CIRCLE_RADIUS before any.
    circle_radius_m: float = 10.0
    #: The time held at the surface since the vehicle last came up or took a fix.
    surface_held_s: float = 0.0

    def move(
        self,
        seq: int,
        target: tuple[float, float],
        target_depth: float,
        accept_m: float = 0.0,
        target_alt: float = math.nan,
    ) -> None:
        """Fly to ``target`` at ``target_depth`` (``target_alt`` above the seabed, following it,
        when the target is a terrain-frame item)."""
        self.alt = target_alt
        horizontal = math.dist(self.pos, target)
        to_target = horizontal
        end = target
        pos = self.pos
        if accept_m > 0.0 and horizontal > accept_m + ACCEPT_TOLERANCE_M:
            # reached once within the acceptance radius: the leg (on the line from the previous
            # waypoint, as ArduPilot tracks it) ends that far short, and the next leg starts on
            # its own line at this waypoint; the corner is cut, the time of it saved
            f = 1.0 - accept_m / horizontal
            end = (pos[0] + f * (target[0] - pos[0]), pos[1] + f * (target[1] - pos[1]))
            horizontal -= accept_m
        depth = self.depth
        if self.gate:
            leg_s = max(horizontal / self.speed, abs(target_depth - depth) / self.vehicle.vertical_speed_mps)
            self._open_gate(lambda d: _within_s(to_target, horizontal, leg_s, d) + self.t)
        while True:
            vertical = abs(target_depth - depth)
            duration = max(horizontal / self.speed, vertical / self.vehicle.vertical_speed_mps)
            if duration <= 0.0:
                return
            due = self.deferred[0][0] if self.deferred else math.inf
            if due >= self.t + duration:
                break
            if due <= self.t:  # due as the leg starts: no segment before it
                self.run_due()
                continue
            # a DO command held back by a CONDITION_DELAY runs part way along the leg
            f = (due - self.t) / duration
            mid = (pos[0] + f * (end[0] - pos[0]), pos[1] + f * (end[1] - pos[1]))
            mid_depth = depth + f * (target_depth - depth)
            fix = len(self.fixes) - 1
            self.rows.append((*pos, *mid, depth, mid_depth, self.t, due, fix, seq, True, target_alt))
            pos, depth, self.t = mid, mid_depth, due
            horizontal *= 1.0 - f
            self.run_due()
        self.rows.append(
            (
                *pos,
                *end,
                depth,
                target_depth,
                self.t,
                self.t + duration,
                len(self.fixes) - 1,
                seq,
                True,
                target_alt,
            )
        )
        self.pos, self.depth, self.t = target, target_depth, self.t + duration
        if max(depth, target_depth) > SURFACE_DEPTH_M:
            self.surface_held_s = 0.0

    def circle(self, seq: int, params: list[float]) -> None:
        """ArduSub's ``do_circle`` and ``verify_circle`` (found by an audit: a NAV_LOITER_TURNS
        was flown as a waypoint, and 100 turns at depth, about 6,300 s, took no time), as ArduSub
        4.5 flies them (:func:`auvmission.item_rules.stored_circle`; counter-clockwise for a
        negative radius): to the circle's edge nearest the vehicle (unless within 3 m of it,
        ``auto_circle_movetoedge_start``), then the whole turns the mission library keeps round
        the centre, back to where they began (none: on at once). AC_Circle flies a turn at the
        vehicle's speed, or at its rate (CIRCLE_RATE) where that is slower; the turns are flown
        as a polygon of timed legs at the centre's depth. A radius of 0 is the last circle's, or
        CIRCLE_RADIUS before any."""
        centre = self.target_of(seq)
        depth, alt = self.depth_of(seq), self.alt_of(seq)
        turns, radius = stored_circle(params[0], params[2])
        r = float(radius) if radius > 0 else self.circle_radius_m
        self.circle_radius_m = r
        dx, dy = self.pos[0] - centre[0], self.pos[1] - centre[1]
        away = math.hypot(dx, dy)
        a0 = math.atan2(dy, dx) if away > 0.0 else self._heading() + math.pi  # behind the vehicle
        edge = (centre[0] + r * math.cos(a0), centre[1] + r * math.sin(a0))
        if math.hypot(math.dist(self.pos, edge), depth - self.depth) > CIRCLE_EDGE_M:
            self.move(seq, edge, depth, 0.0, alt)
        else:  # circles from where it is, at the centre's depth (its first side goes there)
            self.alt = alt
        if turns == 0:
            return
        omega = min(math.radians(CIRCLE_RATE_DEG_S), self.speed / r)  # rad/s
        sides = min(CIRCLE_MAX_SIDES, max(CIRCLE_MIN_SIDES, math.ceil(2.0 * math.pi * r / CIRCLE_SIDE_M)))
        # many turns on fewer sides (found by an audit: 255 turns in a loop of DO_JUMPs made
        # millions of legs): at most CIRCLE_MAX_LEGS legs a circle, on no fewer than 8 sides
        sides = max(8, min(sides, CIRCLE_MAX_LEGS // turns))
        step = (1.0 if params[2] < 0 else -1.0) * 2.0 * math.pi / sides  # clockwise unless radius < 0
        speed, saved = 2.0 * r * math.sin(math.pi / sides) * sides * omega / (2.0 * math.pi), self.speed
        self.speed = speed
        for k in range(1, turns * sides + 1):
            a = a0 + step * k
            self.move(seq, (centre[0] + r * math.cos(a), centre[1] + r * math.sin(a)), depth, 0.0, alt)
        if self.speed == speed:  # no DO_CHANGE_SPEED ran on the way round
            self.speed = saved

    def _run_past_jump(self, jump: int) -> None:
        """The DO commands after a DO_JUMP whose last repeat was just taken, while DO commands
        before it run (found by an audit: the timeline ran them only after the loop). AP_Mission's
        navigation search counts the jump out as it takes it; its DO chain then goes on from the
        DO commands before the jump through it, now run out (``get_next_do_cmd`` follows jumps
        without counting them), to the DO commands after it, up to the next navigation item or
        a jump still to be taken: they run as the loop's last pass starts, and again after it."""
        k = jump + 1
        while k < len(self.items):
            item = self.items[k]
            if is_navigation(item.command):
                return
            if item.command == DO_JUMP:
                repeat = int(item.params[1]) if math.isfinite(item.params[1]) else 0
                if repeat == JUMP_FOREVER or self.jumps_left.get(k, repeat) > 0:
                    return  # it would jump: the chain goes to its target, a navigation item
                k += 1
                continue
            # said when it runs (_run): a condition may hold it back past the pass, which drops it
            # (found by an audit: one held back and dropped was said to run early, and not to run)
            self.early_pending[k] = jump
            self.execute(k)
            held = {s for _, s, *_ in self.deferred} | {g[2] for g in self.gate if g[0] == "do"}
            if k not in held:
                self.early_pending.pop(k, None)  # run, or never run (skipped, not modelled)
            k += 1

    def _heading(self) -> float:
        """The direction (rad from east) of the last leg that moved, else east."""
        for x0, y0, x1, y1, *_ in reversed(self.rows):
            if (x1, y1) != (x0, y0):
                return math.atan2(y1 - y0, x1 - x0)
        return 0.0

    def hold(self, seq: int, seconds: float) -> None:
        if self.gate:  # held at the destination: within any distance of it
            self._open_gate(lambda d: self.t)
        if seconds <= 0.0:
            return
        pos = self.pos
        end_t = self.t + seconds
        while self.deferred and self.deferred[0][0] < end_t:
            due = self.deferred[0][0]
            if due > self.t:
                self.rows.append(
                    (
                        *pos,
                        *pos,
                        self.depth,
                        self.depth,
                        self.t,
                        due,
                        len(self.fixes) - 1,
                        seq,
                        False,
                        self.alt,
                    )
                )
                self.t = due
            self.run_due()
        self.rows.append(
            (*pos, *pos, self.depth, self.depth, self.t, end_t, len(self.fixes) - 1, seq, False, self.alt)
        )
        self.t = end_t
        if self.depth <= SURFACE_DEPTH_M:
            # the holds at the surface since the vehicle came up add up (found by an audit: 60 s
            # held as two loiters of 30 s took no fix); its moves there do not count
            self.surface_held_s += seconds
            if self.surface_held_s >= self.vehicle.surface_wait_s:
                self.fixes.append((self.t, *pos))
                self.surface_held_s = 0.0

    def do(self, seq: int, cmd: int, params: list[float]) -> None:
        """Run a DO command now, or when the CONDITION_DELAYs and CONDITION_DISTANCEs before it
        since the last navigation command was reached hold (ArduPilot's mission library holds the
        DO commands after a condition until it is met)."""
        if self.gate:
            self.gate.append(("do", 0.0, seq, cmd, params[0], params[1]))
        elif self.do_clock > self.t:
            self.deferred.append((self.do_clock, seq, cmd, params[0], params[1], "a CONDITION_DELAY"))
        else:
            self._run(seq, cmd, params[0], params[1])

    def _open_gate(self, reached_at: Callable[[float], float]) -> None:
        """Time the commands after a CONDITION_DISTANCE as the leg to the next navigation item
        starts: ``reached_at(d)`` is when the vehicle comes within d metres (horizontally) of its
        destination on it, inf when it does not (ArduPilot's verify_within_distance)."""
        clock = self.gate_clock
        for kind, value, seq, cmd, p1, p2 in self.gate:
            if kind == "delay":
                clock += max(0.0, value)
            elif kind == "distance":
                clock = max(clock, reached_at(max(0.0, value)))
            else:
                self.deferred.append((clock, seq, cmd, p1, p2, "a CONDITION_DISTANCE"))
        self.gate.clear()

    def _run(self, seq: int, cmd: int, param1: float, param2: float) -> None:
        jump = self.early_pending.pop(seq, None)
        if jump is not None:
            self.run_early[seq] = (
                f"{command_name(cmd)} runs early too, as the last pass of the loop of item {jump} "
                "(DO_JUMP) starts: with DO commands before a jump, ArduPilot's mission library goes on "
                "through it once its last repeat is taken, to the DO commands after it (they run "
                "again after the loop)"
            )
        if cmd == DO_CHANGE_SPEED:
            # param1 is the speed type: 0 air, 1 ground, 2 climb, 3 descent (MAVLink's SPEED_TYPE);
            # ArduSub's do_change_speed sets the horizontal speed whatever the type
            vertical = param1 in VERTICAL_SPEED_TYPES and self.vehicle.profile != Profile.ARDUSUB
            if vertical and param2 > 0:
                which = "climb" if param1 == 2 else "descent"
                self.unsupported[seq] = (
                    f"{command_name(cmd)} of the {which} speed (speed type {param1:g}): not modelled, "
                    "the horizontal speed is kept"
                )
            elif param2 > 0:
                self.speed = param2
        else:  # no motion; the sonar's logging may switch here (see logging_legs)
            self.switches.append((len(self.rows), seq, cmd, float(param1), float(param2)))

    def run_due(self) -> None:
        """Run the held-back DO commands that are due by now (each at its own time: a later
        CONDITION_DELAY holds back only the commands after it)."""
        while self.deferred and self.deferred[0][0] <= self.t:
            _, seq, cmd, p1, p2, _ = self.deferred.pop(0)
            self._run(seq, cmd, p1, p2)

    def reached(self) -> None:
        """A navigation command is done: the DO commands still held back by a condition are
        dropped, as ArduPilot drops them when it moves on to the next navigation command."""
        held = [(seq, cmd, cause) for _, seq, cmd, _, _, cause in self.deferred]
        held += [(seq, cmd, "a CONDITION_DISTANCE") for kind, _, seq, cmd, _, _ in self.gate if kind == "do"]
        for seq, cmd, cause in held:
            if self.early_pending.pop(seq, None) is not None:
                continue  # its early run is dropped; it runs after the loop
            self.unsupported[seq] = (
                f"{command_name(cmd)} after {cause} (not run: the vehicle reached the next "
                "navigation item before the condition held, and ArduPilot then drops it)"
            )
            self.not_run.append(seq)
        self.deferred.clear()
        self.gate.clear()
        self.do_clock = self.t
        self.do_since_nav, self.do_cut = False, ""

    def target_of(self, seq: int) -> tuple[float, float]:
        item = self.items[seq]
        if item.frame not in GLOBAL_FRAMES:
            raise InputError(
                f"mission item {seq} ({command_name(item.command)}) uses frame {item.frame}; "
                "only global frames (0, 3, 5, 6, 10, 11) can be flown"
            )
        if item.lat_deg == 0.0 and item.lon_deg == 0.0:
            return self.pos  # ArduPilot: 0, 0 means "here"
        return (float(self.xs[seq]), float(self.ys[seq]))

    def depth_of(self, seq: int) -> float:
        item = self.items[seq]
        if self._keeps_altitude(item):
            # ArduSub's do_nav_wp (and its loiters): an altitude of 0 is "not provided", and the
            # vehicle keeps its current altitude in the item's frame; NAV_LAND is how it surfaces.
            # In a terrain frame that is its height above the seabed, which it then follows (found
            # by an audit: after legs flown in depth the item was flown level at that depth)
            if item.frame in TERRAIN_FRAMES:
                kept, below = self._kept_terrain_alt(), self._seabed_at(self.target_of(seq))
                if math.isfinite(kept) and math.isfinite(below):
                    return max(0.0, below - kept)
            return self.depth
        if item.frame in TERRAIN_FRAMES and item.lat_deg == 0.0 and item.lon_deg == 0.0 and self.seabed:
            below = float(self.seabed(np.array([self.pos], float))[0])
            if not math.isfinite(below):
                raise InputError(
                    f"mission item {seq} ({command_name(item.command)}) is in frame {item.frame} at 0, 0 "
                    "(where the vehicle is), and the bathymetry has no seabed depth where the vehicle "
                    "is (off its grid, or a cell without data): its depth is unknown"
                )
            return max(0.0, below - item.alt_m)
        value = float(self.depths[seq])
        return max(0.0, value) if math.isfinite(value) else 0.0

    def alt_of(self, seq: int) -> float:
        """The altitude above the seabed item ``seq`` commands (a terrain frame), else NaN."""
        item = self.items[seq]
        if item.frame not in TERRAIN_FRAMES:
            return math.nan
        return self._kept_terrain_alt() if self._keeps_altitude(item) else item.alt_m

    def _seabed_at(self, xy: tuple[float, float]) -> float:
        """The seabed's depth (m) at ``xy``, NaN off the grid or without one."""
        return float(self.seabed(np.array([xy], float))[0]) if self.seabed else math.nan

    def _kept_terrain_alt(self) -> float:
        """The height above the seabed a terrain-frame item at altitude 0 keeps: the one the
        vehicle holds, or, where it flies in depth, its height above the seabed where it is (NaN
        off the grid)."""
        if math.isfinite(self.alt):
            return self.alt
        return self._seabed_at(self.pos) - self.depth

    def _keeps_altitude(self, item: MissionItem) -> bool:
        """Whether ArduSub keeps the vehicle's current altitude (in the item's frame) for this
        item: a location at altitude exactly 0, "not provided" to ``do_nav_wp``, in any frame."""
        return (
            self.vehicle.profile == Profile.ARDUSUB
            and item.frame in GLOBAL_FRAMES
            and stored_alt_m(item.alt_m) == 0.0
        )

    def execute(self, seq: int) -> int | None:
        """Fly item ``seq``; the next item's seq, or None when the replay stops here."""
        item = self.items[seq]
        cmd = item.command
        navigation = is_navigation(cmd)
        if not navigation and cmd != DO_JUMP:  # DO_JUMPs are followed by the search itself
            if self.do_cut:
                self.unsupported[seq] = f"{command_name(cmd)} {self.do_cut}"
                self.not_run.append(seq)
                return seq + 1
            self.do_since_nav = True
        if self.vehicle.profile == Profile.ARDUSUB and ardusub_skips(item):
            # its start_command refuses the item and the mission library goes on to the next one,
            # as `auvmission check` says (an error): the vehicle neither goes there nor waits
            self.unsupported[seq] = f"{command_name(cmd)} (skipped: ArduSub does not fly it as written)"
            self.skipped.append(seq)
            # found by an audit: AP_Mission's advance_current_do_cmd runs the DO commands one
            # after another from the first after a navigation item, and stops at the next
            # navigation item, started or not; a refused CONDITION_DISTANCE (distance 0 to reach)
            # never completes. The DO commands after either wait for the next navigation item
            # flown, which drops them
            if navigation and self.do_since_nav:
                self.do_cut = (
                    f"(not run: it follows item {seq}, {command_name(cmd)}, which ArduSub skips; "
                    "ArduPilot runs the DO commands after a navigation item only up to the next one, "
                    "flown or skipped)"
                )
            elif cmd == CONDITION_DISTANCE:
                self.do_cut = (
                    f"(not run: it follows item {seq}, a CONDITION_DISTANCE that ArduSub refuses and "
                    "that so never holds; ArduPilot drops the DO commands after it at the next "
                    "navigation item)"
                )
            return seq + 1
        # NaN params mean "unchanged" or "the default": none of them moves or holds the vehicle
        params = [0.0 if math.isnan(v) else v for v in item.params]
        nxt = seq + 1
        held = params[0]  # a waypoint's or loiter's hold; ArduSub keeps it in whole seconds
        if self.vehicle.profile == Profile.ARDUSUB and cmd in (NAV_WAYPOINT, NAV_LOITER_TIME):
            held = stored_hold_s(held)
        if cmd in (NAV_WAYPOINT, NAV_SPLINE_WAYPOINT):
            # param 2 is the acceptance radius (0: the vehicle's own), used when not holding;
            # ArduSub never reads it (do_nav_wp: WPNAV_RADIUS, the vehicle's own, for every waypoint)
            own = self.vehicle.acceptance_radius_m
            per_item = params[1] > 0 and self.vehicle.profile != Profile.ARDUSUB
            accept = (params[1] if per_item else own) if cmd == NAV_WAYPOINT else 0.0
            hold_here = held > 0
            self.move(
                seq, self.target_of(seq), self.depth_of(seq), 0.0 if hold_here else accept, self.alt_of(seq)
            )
            self.hold(seq, held)
        elif cmd == NAV_LAND:
            spot = self.target_of(seq)
            radius = self.vehicle.acceptance_radius_m
            if (
                self.vehicle.profile == Profile.ARDUSUB
                and math.dist(self.pos, spot) > radius + ACCEPT_TOLERANCE_M
            ):
                # found by an audit (it was flown as one slanted climb): ArduSub's do_surface goes
                # to the location at the depth it is at, and verify_surface then ascends there
                self.move(seq, spot, self.depth, radius)
                spot = self.pos
            self.move(seq, spot, 0.0)
        elif cmd == NAV_LOITER_TIME:
            self.move(seq, self.target_of(seq), self.depth_of(seq), target_alt=self.alt_of(seq))
            self.hold(seq, held)
        elif cmd == NAV_RETURN_TO_LAUNCH:
            self.move(seq, self.home_xy, 0.0)
        elif cmd == NAV_DELAY:  # seconds, or (param1 <= 0) until a time of day, hh:mm:ss UTC
            if params[0] > 0:
                self.hold(seq, params[0])
            elif (until := time_of_day(params)) is not None:
                self.unsupported[seq] = (
                    f"{command_name(cmd)} until {until} UTC (a time of day: the wait "
                    "depends on when it is flown, up to a day; not modelled, 0 s)"
                )
        elif cmd == CONDITION_DELAY:  # the vehicle flies on; the DO commands after it wait
            if self.gate:
                self.gate.append(("delay", params[0], seq, cmd, 0.0, 0.0))
            else:
                self.do_clock = max(self.do_clock, self.t) + max(0.0, params[0])
        elif cmd == CONDITION_DISTANCE:  # the DO commands after it wait till the vehicle is near
            if not self.gate:
                self.gate_clock = max(self.do_clock, self.t)
            self.gate.append(("distance", params[0], seq, cmd, 0.0, 0.0))
        elif cmd in (DO_CHANGE_SPEED, DO_SET_RELAY, DO_SET_SERVO):
            self.do(seq, cmd, params)
        elif cmd == DO_JUMP:
            # AP_Mission holds the target in a uint16 and the count in an int16, truncated
            target, repeat = int(params[0]), int(params[1])
            if not jump_target_valid(target, len(self.items)):
                # found by an audit (it was skipped): AP_Mission's get_next_cmd fails on a target
                # of home or past the mission, and the mission completes here
                self.unsupported[seq] = (
                    f"{command_name(cmd)} to {target}, not an item of the mission (ArduPilot ends "
                    "the mission here; replay stops)"
                )
                return None
            # found by an audit: AP_Mission's get_next_cmd follows at most MAX_JUMP_LOOPS jumps
            # in one search for the next command, and fails past them: a loop of jumps alone (a
            # jump to itself, to another jump) ends the mission
            only_jumps = all(
                i.command == DO_JUMP for i in self.items[min(target, seq) : max(target, seq) + 1]
            )
            if repeat == JUMP_FOREVER and not only_jumps:
                self.unsupported[seq] = (
                    f"{command_name(cmd)} to {target} repeating forever (not followed: the vehicle "
                    "would loop until its battery runs out)"
                )
            elif only_jumps and (
                repeat == JUMP_FOREVER or self.jumps_left.get(seq, repeat) >= MAX_JUMP_LOOPS
            ):
                self.unsupported[seq] = (
                    f"{command_name(cmd)} to {target}: a loop of jumps alone, past the {MAX_JUMP_LOOPS} "
                    "jumps ArduPilot follows in one search (the mission ends here; replay stops)"
                )
                return None
            elif seq not in self.jumps_left and len(self.jumps_left) >= MAX_JUMP_SLOTS:
                # AP_Mission's get_jump_times_run: with its tracking slots full, a new DO_JUMP
                # counts as run out, and the mission goes on past it
                self.unsupported[seq] = (
                    f"{command_name(cmd)} to {target}, the DO_JUMP past the {MAX_JUMP_SLOTS} ArduPilot "
                    "tracks (15 on boards with little memory): it never jumps"
                )
            else:  # a count below -1 never jumps (it has run 0 times, not fewer than the count)
                left = self.jumps_left.setdefault(seq, repeat)
                if left > 0:
                    self.jumps_left[seq] = left - 1
                    nxt = target
                    if left == 1 and self.do_since_nav and not self.do_cut:
                        self._run_past_jump(seq)
        elif cmd == NAV_LOITER_UNLIM:
            self.move(seq, self.target_of(seq), self.depth_of(seq), target_alt=self.alt_of(seq))
            self.unsupported[seq] = f"{command_name(cmd)} (the vehicle would stay here; replay stops)"
            return None
        elif cmd == NAV_LOITER_TURNS and self.vehicle.profile == Profile.ARDUSUB:
            self.circle(seq, params)
        elif cmd == NAV_LOITER_TURNS:
            self.move(seq, self.target_of(seq), self.depth_of(seq), target_alt=self.alt_of(seq))
            self.unsupported[seq] = f"{command_name(cmd)} (flown as a waypoint, turns not modelled)"
        else:
            self.unsupported[seq] = f"{command_name(cmd)} (ignored)"
        if navigation:  # flown, or (ignored) started and done at once: the DO commands before it end
            self.reached()
        return nxt
