"""The mission timeline: a kinematic vehicle executing mission items.

This is the one timeline of the package: the planner, the certainty map, the report and the
replay all read it. The vehicle starts at home on the surface with a GPS fix, flies each
NAV_WAYPOINT at its commanded depth and the speed of the last DO_CHANGE_SPEED (a waypoint counts as
reached within its acceptance radius, param 2, or the vehicle's ``acceptance_radius_m`` when that
is 0 or the vehicle is ``ardusub``, which uses its own WPNAV_RADIUS: the leg ends that far short
and the next starts at the waypoint, on its own line, as a
line-tracking autopilot cuts the corner), changes depth at
the vertical speed (simultaneously with horizontal motion; the slower of the two sets the leg's
time), surfaces on NAV_LAND, holds on NAV_LOITER_TIME and NAV_DELAY, and takes a GPS fix at the end
of a hold on the surface that lasts at least the vehicle's ``surface_wait_s``. A CONDITION_DELAY
holds back the DO commands after it, not the vehicle: they run that long into the flight to the
next navigation item, or never when it is reached first (ArduPilot's mission library). An
``ardusub`` vehicle skips the items ArduSub refuses in AUTO, as ``auvmission check`` reports them
(:func:`auvmission.item_rules.ardusub_skips`: a command it does not run, such as
NAV_SPLINE_WAYPOINT, or a location in a frame or at an altitude it refuses): it neither goes there
nor waits, and the timeline lists the item as not flown.

Depths come from each item's frame (:func:`item_depths_m`): relative frames (3, 6) are -altitude
(for an ``ardusub`` vehicle an altitude of exactly 0 on a waypoint or loiter, in any frame, keeps the
current altitude in that frame, as ArduSub's ``do_nav_wp`` reads it: "not provided"; NAV_LAND
surfaces);
AMSL frames (0, 5) are home's altitude minus the item's (sea level when home is not usable);
terrain frames (10, 11: above the seabed) are the seabed depth minus the altitude, which needs a
bathymetry grid (``seabed``); without one they are refused. The vehicle starts at home, or, when
home is not set (0, 0) or far from the mission, at the first positional item.

A leg to a terrain-frame item follows the seabed: the vehicle holds its altitude above the seabed
with its rangefinder along the whole leg, not a straight line in depth. The timeline keeps the
depths at the ends of each segment (they set its time) and records the commanded altitude of the
segments that follow the seabed (:attr:`Timeline.terrain_alt_m`), so that the checks can place
the vehicle above the seabed along the leg (:func:`auvmission.bathymetry.path_depth_samples`).

What a timeline tells (its sonar legs, the sigma profile, the time an item is reached) is
:mod:`auvmission.timeline_queries`'s.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auvmission.config import MissionConfig, SurveyConfig, VehicleConfig
from auvmission.errors import InputError
from auvmission.flight import SURFACE_DEPTH_M, Flight
from auvmission.items import (
    AMSL_FRAMES,
    GLOBAL_FRAMES,
    NAV_LOITER_TIME,
    NAV_LOITER_TURNS,
    NAV_LOITER_UNLIM,
    NAV_SPLINE_WAYPOINT,
    NAV_WAYPOINT,
    RELATIVE_FRAMES,
    TERRAIN_FRAMES,
    Mission,
    command_name,
    home_is_usable,
    mission_centre,
    positional_items,
)
from auvmission.projection import Projection, utm_epsg

__all__ = [
    "MAX_EXECUTED_ITEMS",
    "MAX_FLOWN_LEGS",
    "SURFACE_DEPTH_M",
    "FlownMission",
    "Seabed",
    "Timeline",
    "build_timeline",
    "combine_timelines",
    "fly_mission",
    "item_depths_m",
    "seabed_for",
    "start_index",
]

#: Safety cap on executed items (DO_JUMP loops): above the 65,535 items a mission holds, flown
#: once. Found by an audit: at 1,000,000 a 31-line file of DO_JUMP loops took 3.3 GB to evaluate
#: (about 5 KB an item flown); this cap holds that to about 500 MB.
MAX_EXECUTED_ITEMS = 100_000
#: Safety cap on the legs a timeline flies (found by an audit: a NAV_LOITER_TURNS of 255 turns
#: in a loop of DO_JUMPs made millions of them, and ran out of memory).
MAX_FLOWN_LEGS = 400_000


@dataclass(frozen=True)
class Timeline:
    """Segments of the executed mission, as parallel arrays (one entry a segment).

    Segment k goes from ``xy0[k]`` at depth ``depth0_m[k]`` and time ``t0_s[k]`` to ``xy1[k]``,
    ``depth1_m[k]``, ``t1_s[k]``; it belongs to dive ``dive[k]`` (dive 0 starts at home with the
    initial fix, each later fix starts a new dive) whose fix was at ``fix_time_s[dive[k]]``.
    ``seq[k]`` is the mission item that produced it.
    """

    xy0: NDArray[np.float64]
    xy1: NDArray[np.float64]
    depth0_m: NDArray[np.float64]
    depth1_m: NDArray[np.float64]
    t0_s: NDArray[np.float64]
    t1_s: NDArray[np.float64]
    dive: NDArray[np.int64]
    seq: NDArray[np.int64]
    fix_time_s: NDArray[np.float64]
    fix_xy: NDArray[np.float64]
    moving: NDArray[np.bool_]
    unsupported: tuple[tuple[int, str], ...] = field(default=())
    #: payload commands (DO_SET_RELAY, DO_SET_SERVO) as ``(first segment after it, seq,
    #: command, param1, param2)``, in the order executed
    switches: tuple[tuple[int, int, int, float, float], ...] = field(default=())
    #: per segment, the altitude above the seabed (m) the vehicle holds at its end when it
    #: follows the seabed there (flying to, or holding at, a terrain-frame item: frames 10, 11),
    #: NaN on a segment flown in depth; None when no segment follows the seabed
    terrain_alt_m: NDArray[np.float64] | None = field(default=None)
    #: missions flown one after another (:func:`combine_timelines`), each from its own first fix
    sorties: int = field(default=1)
    #: the DO and condition commands the vehicle reaches but never runs (their ``unsupported``
    #: note says why: a condition not met before the next navigation item, an item ArduSub skips)
    not_run: tuple[int, ...] = field(default=())
    #: ``(seq, note)`` of the DO commands after a loop that also run as its last pass starts
    #: (ArduPilot's DO chain through a DO_JUMP counted out): modelled, and said
    run_early: tuple[tuple[int, str], ...] = field(default=())
    #: of missions flown one after another, the first ``seq`` of each (:meth:`item_of`)
    seq_starts: tuple[int, ...] = field(default=())

    def item_of(self, seq: int) -> tuple[int, int]:
        """(mission, its own item number) of a ``seq`` of missions flown one after another
        (:func:`combine_timelines`); ``(0, seq)`` for one mission."""
        if not self.seq_starts:
            return 0, seq
        k = max(0, bisect.bisect_right(self.seq_starts, seq) - 1)
        return k, seq - self.seq_starts[k]

    @classmethod
    def from_segments(
        cls,
        segments: NDArray[np.float64],
        *,
        dive: Sequence[int],
        seq: Sequence[int],
        fixes: Sequence[tuple[float, float, float]],
        moving: Sequence[bool],
        unsupported: tuple[tuple[int, str], ...] = (),
        switches: tuple[tuple[int, int, int, float, float], ...] = (),
        terrain_alt_m: Sequence[float] | None = None,
        not_run: tuple[int, ...] = (),
        run_early: tuple[tuple[int, str], ...] = (),
    ) -> Timeline:
        """A timeline from rows ``(x0, y0, x1, y1, depth0_m, depth1_m, t0_s, t1_s)`` (one a
        segment), the segments' dives, items and motion, the fixes as ``(t_s, x, y)``, and the
        altitude above the seabed of each segment that follows it (NaN for the others)."""
        arr = np.asarray(segments, float).reshape(-1, 8)
        alt = None if terrain_alt_m is None else np.array(terrain_alt_m, float)
        return cls(
            xy0=arr[:, 0:2].copy(),
            xy1=arr[:, 2:4].copy(),
            depth0_m=arr[:, 4].copy(),
            depth1_m=arr[:, 5].copy(),
            t0_s=arr[:, 6].copy(),
            t1_s=arr[:, 7].copy(),
            dive=np.array(dive, np.int64),
            seq=np.array(seq, np.int64),
            fix_time_s=np.array([f[0] for f in fixes]),
            fix_xy=np.array([f[1:] for f in fixes]).reshape(-1, 2),
            moving=np.array(moving, bool),
            unsupported=unsupported,
            switches=switches,
            terrain_alt_m=alt if alt is not None and np.isfinite(alt).any() else None,
            not_run=not_run,
            run_early=run_early,
        )

    @property
    def notes(self) -> tuple[tuple[int, str], ...]:
        """``(seq, note)`` of every item the timeline flies otherwise than written, or whose
        flight it says (``unsupported`` and ``run_early``), in item order."""
        return tuple(sorted((*self.unsupported, *self.run_early)))

    @property
    def duration_s(self) -> float:
        return float(self.t1_s[-1]) if len(self.t1_s) else 0.0

    @property
    def horizontal_m(self) -> NDArray[np.float64]:
        return np.hypot(*(self.xy1 - self.xy0).T)

    @property
    def length_m(self) -> float:
        return float(self.horizontal_m.sum())

    @property
    def moving_s(self) -> float:
        return float(((self.t1_s - self.t0_s) * self.moving).sum())

    def energy_wh(self, vehicle: VehicleConfig) -> float:
        """Hotel load over the whole mission plus propulsion while moving."""
        joules = vehicle.hotel_power_w * self.duration_s + vehicle.propulsion_power_w * self.moving_s
        return joules / 3600.0

    @property
    def fixes(self) -> int:
        """GPS fixes after each sortie's first (the one it starts from)."""
        return len(self.fix_time_s) - self.sorties

    def tau0_s(self) -> NDArray[np.float64]:
        """Time since the dive's fix at each segment start."""
        return self.t0_s - self.fix_time_s[self.dive]

    def max_time_between_fixes_s(self) -> float:
        """The longest time the vehicle spends after a fix before the next one (or the end)."""
        ends = np.append(self.fix_time_s[1:], self.duration_s)
        return float((ends - self.fix_time_s).max())


#: Seabed depth (m, positive down) at projected points (n, 2) of the plan's CRS; NaN off the grid.
Seabed = Callable[[NDArray[np.float64]], NDArray[np.float64]]


def item_depths_m(
    mission: Mission, xy: NDArray[np.float64], *, seabed: Seabed | None = None
) -> NDArray[np.float64]:
    """Commanded depth (m, positive down) of every item from its frame (NaN for items that are
    not in a global frame). ``xy`` are the items' projected positions (home first).

    Raises
    ------
    InputError
        A terrain-frame item without a seabed grid, or off it; an AMSL item above sea level
        when home gives no altitude to measure from.
    """
    items = mission.all_items
    surface_amsl_m = mission.home.alt_m if home_is_usable(mission) else 0.0
    depth = np.full(len(items), np.nan)
    terrain = []
    for seq, it in enumerate(items):
        if seq == 0:
            depth[0] = 0.0
        elif it.frame in RELATIVE_FRAMES:
            depth[seq] = -it.alt_m
        elif it.frame in AMSL_FRAMES:
            if not home_is_usable(mission) and it.alt_m > 0 and it.has_position:
                raise InputError(
                    f"mission item {seq} ({command_name(it.command)}) is at {it.alt_m:g} m above sea level "
                    "(frame 0) and the file has no usable home altitude to measure its depth from"
                )
            depth[seq] = surface_amsl_m - it.alt_m
        elif it.frame in TERRAIN_FRAMES and it.lat_deg == 0.0 and it.lon_deg == 0.0:
            # 0, 0 is "here" to ArduPilot: the seabed where the vehicle is, which the flight
            # reads when it gets there (found by an audit: looked up at 0 N 0 E, off the grid)
            depth[seq] = math.nan
        elif it.frame in TERRAIN_FRAMES:
            terrain.append(seq)
    if terrain:
        first = items[terrain[0]]
        if seabed is None:
            raise InputError(
                f"mission item {terrain[0]} ({command_name(first.command)}) is in frame {first.frame}, "
                "an altitude above the seabed: its depth needs the seabed, give [survey] bathymetry "
                "(a .asc or x,y,depth .csv grid) in --config"
            )
        seabed_m = seabed(xy[terrain])
        for seq, below in zip(terrain, seabed_m.tolist(), strict=True):
            if not math.isfinite(below):
                raise InputError(
                    f"mission item {seq} ({command_name(items[seq].command)}) is in frame "
                    f"{items[seq].frame} but has no seabed depth in the bathymetry (off its grid, or a "
                    "cell without data): its depth is unknown"
                )
            depth[seq] = below - items[seq].alt_m
    return depth


def seabed_for(survey: SurveyConfig, crs: str) -> Seabed | None:
    """The seabed of ``[survey] bathymetry`` at points of ``crs`` (None without a grid)."""
    if not survey.bathymetry:
        return None
    from auvmission.bathymetry import read_bathymetry

    bathy = read_bathymetry(survey.bathymetry, crs=survey.bathymetry_crs)
    return lambda xy: bathy.depth_at(xy, crs)


@dataclass(frozen=True)
class FlownMission:
    """Any mission file as flown: the plane it is flown in (the mission file's ``[survey] crs``,
    else the UTM zone where the mission starts), the seabed, and the timeline (None when the
    mission has no positional item: nothing is flown)."""

    projection: Projection
    seabed: Seabed | None
    timeline: Timeline | None


#: The commands that move the vehicle to the position they give (a DO command, an RTL or a
#: NAV_LAND "here" does not: a mission of them alone is flown as nothing to fly).
MOVES = frozenset({NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME, NAV_SPLINE_WAYPOINT})


def _refuse_unflyable(mission: Mission, vehicle: VehicleConfig) -> None:
    """Refuse a mission that has items meant to move the vehicle and none it flies to a position
    (found by an audit: waypoints in a local frame, or in a frame ArduSub refuses, were 0 km and
    feasible to ``info``, where an all-spline mission was said to move nowhere)."""
    from auvmission.item_rules import ardusub_skips

    ardusub = vehicle.profile == "ardusub"
    moving = [
        (seq, it)
        for seq, it in enumerate(mission.all_items)
        if seq > 0
        and it.command in MOVES
        and (it.frame not in GLOBAL_FRAMES or (ardusub and ardusub_skips(it)))
    ]
    if not moving:
        return
    seq, item = moving[0]
    more = f" (and {len(moving) - 1} more)" if len(moving) > 1 else ""
    why = (
        "ArduSub skips it"
        if ardusub and ardusub_skips(item)
        else "its frame is no global position, which auvmission does not fly"
    )
    raise InputError(
        f"the mission moves nowhere: item {seq}, {command_name(item.command)} in frame {item.frame}, "
        f"goes to no position the vehicle flies ({why}){more}; `auvmission check` says why"
    )


def fly_mission(mission: Mission, config: MissionConfig) -> FlownMission:
    """Fly any mission (see :class:`FlownMission`); what ``info`` and ``check`` read."""
    lon, lat = mission_centre(mission)
    projection = Projection.from_crs(config.survey.crs or f"EPSG:{utm_epsg(lon, lat)}")
    seabed = seabed_for(config.survey, projection.crs)
    if not positional_items(mission):
        _refuse_unflyable(mission, config.vehicle)
        return FlownMission(projection, seabed, None)
    return FlownMission(
        projection, seabed, build_timeline(mission, projection, config.vehicle, seabed=seabed)
    )


def start_index(mission: Mission) -> int:
    """Seq of the item where the vehicle starts: 0 (home) when home is usable, else the first
    positional item."""
    located = positional_items(mission)
    return 0 if home_is_usable(mission) or not located else located[0][0]


def build_timeline(
    mission: Mission,
    projection: Projection,
    vehicle: VehicleConfig,
    *,
    seabed: Seabed | None = None,
) -> Timeline:
    """Execute a mission with the kinematic vehicle model (see the module docstring)."""
    items = mission.all_items
    # x/y of a global frame are projected where they are a position (a DO_ command's may be not)
    geo = [it.frame in GLOBAL_FRAMES and abs(it.lat_deg) <= 90.0 and abs(it.lon_deg) <= 180.0 for it in items]
    lat = np.array([it.lat_deg if g else 0.0 for it, g in zip(items, geo, strict=True)])
    lon = np.array([it.lon_deg if g else 0.0 for it, g in zip(items, geo, strict=True)])
    start = start_index(mission)
    if start:  # a far home is not projected: it may lie outside the CRS's domain
        lat[0], lon[0] = lat[start], lon[start]
    xs, ys = projection.to_xy(lon, lat)
    xy = np.column_stack([xs, ys])
    home_xy = (float(xs[start]), float(ys[start]))
    flight = Flight(
        items,
        xs,
        ys,
        item_depths_m(mission, xy, seabed=seabed),
        home_xy,
        vehicle,
        vehicle.speed_mps,
        home_xy,
        seabed=seabed,
    )
    flight.fixes.append((0.0, *home_xy))
    seq: int | None = 1
    executed = 0
    while seq is not None and seq < len(items):
        executed += 1
        if executed > MAX_EXECUTED_ITEMS:
            raise InputError(
                f"the mission runs past {MAX_EXECUTED_ITEMS:,} items flown (its DO_JUMP loops: one that "
                "repeats forever, or so many times): too long to model"
            )
        seq = flight.execute(seq)
        if len(flight.rows) > MAX_FLOWN_LEGS:
            raise InputError(
                f"the mission flies more than {MAX_FLOWN_LEGS:,} legs (its DO_JUMP loops and "
                "NAV_LOITER_TURNS circles): too long to model"
            )
    rows = flight.rows
    if not rows:
        if flight.skipped:
            first = flight.skipped[0]  # found by an audit: the README said it is named; it was not
            raise InputError(
                "the mission moves nowhere: ArduSub skips every item that would move it, the first "
                f"item {first}, {command_name(items[first].command)} "
                '(`auvmission check` says why; [vehicle] profile = "generic" flies them)'
            )
        raise InputError("the mission moves nowhere: it has no reachable waypoint")
    return Timeline.from_segments(
        np.array([r[:8] for r in rows], float),
        dive=[r[8] for r in rows],
        seq=[r[9] for r in rows],
        fixes=flight.fixes,
        moving=[r[10] for r in rows],
        unsupported=tuple(sorted(flight.unsupported.items())),
        switches=tuple(flight.switches),
        terrain_alt_m=[r[11] for r in rows],
        not_run=tuple(sorted(set(flight.not_run))),
        run_early=tuple(sorted(flight.run_early.items())),
    )


def combine_timelines(timelines: Sequence[Timeline], *, gap_s: float = 1.0) -> Timeline:
    """The timelines one after another (each shifted to start ``gap_s`` after the previous ends),
    as one timeline whose dives are all of theirs: each starts from its own GPS fix, so a map of
    the result is the map of the sorties flown independently."""
    if not timelines:
        raise ValueError("no timelines to combine")
    parts: dict[str, list[NDArray[Any]]] = {
        k: [] for k in ("xy0", "xy1", "d0", "d1", "t0", "t1", "dive", "seq", "ft", "fxy", "mv", "alt")
    }
    switches: list[tuple[int, int, int, float, float]] = []
    unsupported: list[tuple[int, str]] = []
    not_run: list[int] = []
    run_early: list[tuple[int, str]] = []
    t_offset, dive_offset, seg_offset, seq_offset = 0.0, 0, 0, 0
    seq_starts: list[int] = []
    for tl in timelines:
        parts["xy0"].append(tl.xy0)
        parts["xy1"].append(tl.xy1)
        parts["d0"].append(tl.depth0_m)
        parts["d1"].append(tl.depth1_m)
        parts["t0"].append(tl.t0_s + t_offset)
        parts["t1"].append(tl.t1_s + t_offset)
        parts["dive"].append(tl.dive + dive_offset)
        parts["seq"].append(tl.seq + seq_offset)
        parts["ft"].append(tl.fix_time_s + t_offset)
        parts["fxy"].append(tl.fix_xy)
        parts["mv"].append(tl.moving)
        parts["alt"].append(np.full(len(tl.t0_s), np.nan) if tl.terrain_alt_m is None else tl.terrain_alt_m)
        switches.extend((k + seg_offset, s + seq_offset, c, p1, p2) for k, s, c, p1, p2 in tl.switches)
        unsupported.extend((s + seq_offset, w) for s, w in tl.unsupported)
        not_run.extend(s + seq_offset for s in tl.not_run)
        run_early.extend((s + seq_offset, w) for s, w in tl.run_early)
        t_offset += tl.duration_s + gap_s
        dive_offset += len(tl.fix_time_s)
        seg_offset += len(tl.t0_s)
        seq_starts.append(seq_offset)
        seq_offset += int(tl.seq.max()) + 1 if len(tl.seq) else 0
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    return Timeline(
        xy0=cat["xy0"].reshape(-1, 2),
        xy1=cat["xy1"].reshape(-1, 2),
        depth0_m=cat["d0"],
        depth1_m=cat["d1"],
        t0_s=cat["t0"],
        t1_s=cat["t1"],
        dive=cat["dive"].astype(np.int64),
        seq=cat["seq"].astype(np.int64),
        fix_time_s=cat["ft"],
        fix_xy=cat["fxy"].reshape(-1, 2),
        moving=cat["mv"].astype(bool),
        unsupported=tuple(unsupported),
        switches=tuple(switches),
        terrain_alt_m=cat["alt"] if np.isfinite(cat["alt"]).any() else None,
        sorties=sum(tl.sorties for tl in timelines),
        not_run=tuple(not_run),
        run_early=tuple(run_early),
        seq_starts=tuple(seq_starts),
    )
