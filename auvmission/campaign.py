"""Survey campaigns: an area too large for one sortie, cut into blocks, flown as sorties by one or
more vehicles, the blocks planned as Dask tasks.

How a campaign is planned (:func:`plan_campaign`):

1. The whole area's uniform lawnmower with the greedy surfacings (section 4.2) is a quick
   estimate of what the area costs: seconds, watt-hours and mission items per metre of transect.
2. A sortie has the vehicle's ``endurance_s`` and ``battery_wh`` less ``reserve_fraction``,
   less the transit from ``[campaign] launch`` to the area's farthest point and back, and
   ``max_mission_items``. From the estimate, the metres of transect one sortie can hold follow
   (with a margin); the area is cut, in the transect frame, into ``pieces`` along the transects
   (only when a transect is too long for two of them to fit one sortie) and into strips of whole
   transects across them, of equal widths. Each block is the area inside one such rectangle.
3. Each block is planned as a survey area of its own (the same planner, objective and seed
   rule as ``auvmission plan``, at the campaign's transect heading and in its CRS), so its lines
   cover the block up to its seams with the neighbours: the union meets the requirement wherever
   each block does, and the neighbours' looks across a seam only add certainty. Where a
   transect is longer than a dive at ``max_sigma_m``, the planner surfaces inside it.
4. A planned block whose sortie does not fit (transits counted) is cut in two, across the
   transects while it has two lines or more, else along them, and both halves are planned again.
5. The sorties are assigned to the vehicles and ordered to minimise the campaign's length
   (:func:`auvmission.schedule.assign_sorties`).
6. The whole area's certainty map is computed on the sorties' timelines together (each sortie
   starts from a GPS fix, so its errors are independent of the others'), exactly as for one
   mission whose dives are the sorties' dives: this is the map across the seams.

Blocks are seeded by their name (``optimizer.seed`` and the block's place), never by the order in
which workers finish, so a laptop and a cluster write the same files.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from auvmission import report
from auvmission.area import Area, area_to_geojson
from auvmission.campaign_folder import CAMPAIGN_FILE
from auvmission.certainty import CertaintyMap, certainty_map, prepare
from auvmission.config import MissionConfig, config_to_dict
from auvmission.errors import InfeasibleMissionError, InputError
from auvmission.navigation import navigation_model
from auvmission.pattern import Geometry, _line_count, cross_track_extent, from_track_frame, to_track_frame
from auvmission.plan import Plan, initial_plan
from auvmission.projection import Projection
from auvmission.schedule import Schedule, assign_sorties
from auvmission.surfacing import greedy_surfacings
from auvmission.survey import SURVEY_FILES, Survey, plan_survey, survey_files
from auvmission.timeline import Timeline, combine_timelines, last_look_tau_s, sonar_legs
from auvmission.workspace import check_map_cells

__all__ = [
    "CAMPAIGN_FILE",
    "Block",
    "Campaign",
    "Sortie",
    "area_map",
    "campaign_files",
    "campaign_geojson",
    "campaign_summary",
    "cut_blocks",
    "merge_blocks",
    "needs_campaign",
    "plan_area",
    "plan_block",
    "plan_campaign",
    "seam_overlap_m",
    "sortie_report",
]

#: Share of a sortie's estimated capacity the block sizing aims at (the optimised plan of a block
#: may take longer than the uniform estimate: more lines, more fixes).
SIZING_MARGIN = 0.85
#: Most pieces a transect is cut into along its length.
MAX_PIECES = 64
#: A block that does not fit is cut in two at most this many times over.
MAX_SPLITS = 6
#: Mission items besides the survey's (home, the first descent, the end): room kept in a sortie.
FIXED_ITEMS = 8
#: Block polygons smaller than this (m^2) are slivers of the cutting, dropped.
MIN_BLOCK_M2 = 1.0

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class Block:
    """One block of the campaign: its name (its place in the cutting), the seed its plan uses,
    its tile of the area (``area_xy``, in the campaign's CRS; the tiles do not overlap) and the
    polygon it is planned over (``plan_xy``: the tile continued ``overlap_m`` past each seam
    across the transects, so that its lines run over the seam and cover it on their own)."""

    name: str
    area_xy: Geometry
    plan_xy: Geometry
    seed: int
    #: the block's rectangle in the transect frame: u along the transects, v across
    u_m: tuple[float, float]
    v_m: tuple[float, float]
    #: how far the planned lines continue past the low and high u seams (0 at the area's edge)
    overlap_m: tuple[float, float]


@dataclass(frozen=True)
class Sortie:
    """One planned block as a sortie: its survey, transits and budgets."""

    name: str
    block: Block
    survey: Survey
    transit_out_s: float
    transit_back_s: float
    duration_s: float
    energy_wh: float
    items: int
    fixes: int
    max_sigma_m: float
    problems: tuple[str, ...]

    @property
    def fits(self) -> bool:
        return not self.problems


@dataclass(frozen=True)
class Campaign:
    """A planned campaign: sorties, their assignment to vehicles, and the whole area's map."""

    area: Area
    area_xy: Geometry
    projection: Projection
    angle_deg: float
    config: MissionConfig
    sorties: tuple[Sortie, ...]
    schedule: Schedule
    certainty: CertaintyMap
    timeline: Timeline
    launch_xy: tuple[float, float] | None
    met: bool
    shortfall: str
    reason: str

    def vehicle_of(self) -> dict[int, tuple[int, float]]:
        """Sortie index -> (vehicle number from 1, start time s)."""
        out: dict[int, tuple[int, float]] = {}
        for v, (group, starts) in enumerate(zip(self.schedule.sorties, self.schedule.start_s, strict=True)):
            for k, t in zip(group, starts, strict=True):
                out[k] = (v + 1, t)
        return out

    def summary(self) -> dict[str, Any]:
        """campaign.json (see the README's campaign section for the keys)."""
        return campaign_summary(self)


# --- sizing and cutting ---------------------------------------------------------------------------


def _seed(base: int, name: str) -> int:
    digest = hashlib.sha256(f"{base}:{name}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1  # within [0, 2^63 - 1]


def _transit_s(a: tuple[float, float] | None, b: Sequence[float], speed_mps: float) -> float:
    if a is None:
        return 0.0
    return math.dist(a, (float(b[0]), float(b[1]))) / speed_mps


def _launch_xy(config: MissionConfig, projection: Projection) -> tuple[float, float] | None:
    launch = config.campaign.launch
    if launch is None:
        return None
    x, y = projection.to_xy([launch[1]], [launch[0]])
    return float(x[0]), float(y[0])


@dataclass(frozen=True)
class _Estimate:
    """What the whole area costs on its uniform lawnmower with greedy surfacings."""

    duration_s: float
    energy_wh: float
    items: int
    transect_m: float
    longest_m: float
    lines: int


def _estimate(first: Plan) -> _Estimate:
    plan = first.with_surfacings(greedy_surfacings(first))
    timeline = plan.timeline()
    transects = first.pattern.transects
    return _Estimate(
        duration_s=timeline.duration_s,
        energy_wh=timeline.energy_wh(first.config.vehicle),
        items=len(plan.mission()),
        transect_m=float(sum(t.length_m for t in transects)),
        longest_m=float(max(t.length_m for t in transects)),
        lines=len(first.pattern.offsets_m),
    )


def _farthest_transit_s(area_xy: Geometry, launch_xy: tuple[float, float] | None, speed: float) -> float:
    if launch_xy is None:
        return 0.0
    pts = shapely.get_coordinates(area_xy)
    return float(np.hypot(pts[:, 0] - launch_xy[0], pts[:, 1] - launch_xy[1]).max()) / speed


def needs_campaign(first: Plan, est: _Estimate | None = None) -> bool:
    """Whether the area's uniform plan with greedy surfacings (a quick estimate of the plan) is
    beyond one sortie: the usable endurance or battery, or the item limit, transits counted."""
    config = first.config
    vehicle = config.vehicle
    est = est or _estimate(first)
    launch = _launch_xy(config, first.projection)
    path = first.pattern.path_xy
    speed = config.campaign.transit_mps(vehicle)
    transit = _transit_s(launch, path[0], speed) + _transit_s(launch, path[-1], speed)
    duration = est.duration_s + transit
    energy = est.energy_wh + (vehicle.hotel_power_w + vehicle.propulsion_power_w) * transit / 3600.0
    items_over = bool(vehicle.max_mission_items) and est.items > vehicle.max_mission_items
    return duration > vehicle.usable_endurance_s or energy > vehicle.usable_battery_wh or items_over


def _capacity_m(est: _Estimate, config: MissionConfig, transit_s: float) -> tuple[float, str]:
    """Metres of transect one sortie can hold (with :data:`SIZING_MARGIN`), and what binds."""
    vehicle = config.vehicle
    per_m_s = est.duration_s / est.transect_m
    per_m_wh = est.energy_wh / est.transect_m
    transit_wh = (vehicle.hotel_power_w + vehicle.propulsion_power_w) * transit_s / 3600.0
    limits = {
        "endurance": (vehicle.usable_endurance_s - transit_s) / per_m_s,
        "battery": (vehicle.usable_battery_wh - transit_wh) / per_m_wh if per_m_wh > 0 else math.inf,
    }
    if vehicle.max_mission_items:
        limits["mission items"] = (vehicle.max_mission_items - FIXED_ITEMS) / (est.items / est.transect_m)
    binding = min(limits, key=lambda k: limits[k])
    return SIZING_MARGIN * limits[binding], binding


def _rectangle(u0: float, u1: float, v0: float, v1: float, angle_deg: float) -> Polygon:
    uv = np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])
    return Polygon(from_track_frame(uv, angle_deg))


def _clip(area_xy: Geometry, rect: Polygon) -> Geometry | None:
    part = area_xy.intersection(rect)
    polys = [g for g in getattr(part, "geoms", [part]) if g.geom_type == "Polygon" and g.area >= MIN_BLOCK_M2]
    if not polys:
        return None
    return polys[0] if len(polys) == 1 else shapely.MultiPolygon(polys)


def _parts(geometry: Geometry | None) -> list[Polygon]:
    if geometry is None:
        return []
    return list(getattr(geometry, "geoms", [geometry]))


def _block(
    area_xy: Geometry,
    angle_deg: float,
    name: str,
    seed: int,
    u_m: tuple[float, float],
    v_m: tuple[float, float],
    overlap_m: tuple[float, float],
) -> list[Block]:
    """The blocks of one rectangle: one, or, where the area leaves the rectangle in pieces that
    no path inside it joins (a concave area, an island), one per connected piece of the polygon
    it is planned over (named ``NAME-1``, ``NAME-2``, ...)."""
    tile = _clip(area_xy, _rectangle(u_m[0], u_m[1], v_m[0], v_m[1], angle_deg))
    if tile is None:
        return []
    planned = (
        _clip(area_xy, _rectangle(u_m[0] - overlap_m[0], u_m[1] + overlap_m[1], v_m[0], v_m[1], angle_deg))
        or tile
    )
    groups: list[tuple[Polygon, list[Polygon]]] = []
    for component in _parts(planned):
        inside = [t for t in _parts(tile) if component.intersection(t).area > 0.5 * t.area]
        if inside:
            groups.append((component, inside))
    if len(groups) == 1:
        return [Block(name, tile, planned, _seed(seed, name), u_m, v_m, overlap_m)]
    out = []
    for k, (component, tiles) in enumerate(groups):
        part_name = f"{name}-{k + 1}"
        part_tile = tiles[0] if len(tiles) == 1 else shapely.MultiPolygon(tiles)
        out.append(Block(part_name, part_tile, component, _seed(seed, part_name), u_m, v_m, overlap_m))
    return out


def _transect_m(block: Block, spacing_m: float, angle_deg: float) -> float:
    """A block's metres of transect, estimated: its area over the spacing, plus the line more
    that its own edges take (one transect's length)."""
    u = to_track_frame(shapely.get_coordinates(block.plan_xy), angle_deg)[:, 0]
    return float(block.plan_xy.area) / spacing_m + float(u.max() - u.min())


def merge_blocks(
    blocks: list[Block], capacity_m: float, spacing_m: float, angle_deg: float, seed: int
) -> list[Block]:
    """Join blocks that share a seam while one sortie holds them together (estimated in metres
    of transect): where a concave area or an island leaves small pieces of a strip, they are
    flown with their neighbours instead of as sorties of a few minutes. Deterministic: blocks
    are taken in order, each joining the first group it shares a seam with that has room."""
    groups: list[list[Block]] = []
    loads: list[float] = []
    for block in blocks:
        need = _transect_m(block, spacing_m, angle_deg)
        for k, group in enumerate(groups):
            if loads[k] + need > capacity_m:
                continue
            if any(block.area_xy.intersection(g.area_xy).length > 1.0 for g in group):
                group.append(block)
                loads[k] = _transect_m(_joined(group, seed), spacing_m, angle_deg)
                break
        else:
            groups.append([block])
            loads.append(need)
    return [_joined(group, seed) for group in groups]


def _joined(group: list[Block], seed: int) -> Block:
    if len(group) == 1:
        return group[0]
    name = "+".join(b.name for b in group) if len(group) <= 3 else f"{group[0].name}+{len(group) - 1}"
    tile = shapely.union_all([b.area_xy for b in group])
    planned = shapely.union_all([b.plan_xy for b in group])
    u = (min(b.u_m[0] for b in group), max(b.u_m[1] for b in group))
    v = (min(b.v_m[0] for b in group), max(b.v_m[1] for b in group))
    over = (max(b.overlap_m[0] for b in group), max(b.overlap_m[1] for b in group))
    return Block(name, tile, planned, _seed(seed, name), u, v, over)


def seam_overlap_m(config: MissionConfig) -> float:
    """How far a block's lines continue past a seam across the transects: one map cell along
    the track (so the block's own map holds the seam's cells), the waypoint acceptance radius
    (a leg ends that far short) and ``max_sigma_m`` (the along-track error at the line's end)."""
    return config.optimizer.cell_m[0] + config.vehicle.acceptance_radius_m + config.navigation.max_sigma_m


def cut_blocks(
    area_xy: Geometry, angle_deg: float, *, strips: int, pieces: int, seed: int, overlap_m: float = 0.0
) -> list[Block]:
    """The area cut into ``strips`` of equal width across the transects and ``pieces`` of equal
    length along them (in the transect frame), named ``sSS-pPP``; empty cells are dropped. The
    tiles do not overlap; each block is planned ``overlap_m`` past its seams across the lines."""
    uv = to_track_frame(shapely.get_coordinates(area_xy), angle_deg)
    (u_lo, v_lo), (u_hi, v_hi) = uv.min(axis=0), uv.max(axis=0)
    # a little past the extent, so that no vertex of the area lies on the outer cut lines
    pad = 1e-6 * max(u_hi - u_lo, v_hi - v_lo, 1.0)
    u_edges = np.linspace(u_lo - pad, u_hi + pad, pieces + 1)
    v_edges = np.linspace(v_lo - pad, v_hi + pad, strips + 1)
    blocks = []
    for s in range(strips):
        for p in range(pieces):
            over = (overlap_m if p > 0 else 0.0, overlap_m if p < pieces - 1 else 0.0)
            u = (float(u_edges[p]), float(u_edges[p + 1]))
            v = (float(v_edges[s]), float(v_edges[s + 1]))
            blocks.extend(_block(area_xy, angle_deg, f"s{s + 1:02d}-p{p + 1:02d}", seed, u, v, over))
    return blocks


def _split(
    block: Block, area_xy: Geometry, angle_deg: float, spacing_m: float, seed: int, overlap_m: float
) -> list[Block]:
    """Cut a block in two: across the transects while its tile is two spacings wide, else along
    them (the new seam gets the overlap on both sides)."""
    (u0, u1), (v0, v1) = block.u_m, block.v_m
    tv = to_track_frame(shapely.get_coordinates(block.area_xy), angle_deg)[:, 1]
    if float(tv.max() - tv.min()) >= 2.0 * spacing_m:
        mid = 0.5 * (max(v0, float(tv.min())) + min(v1, float(tv.max())))
        halves = [((u0, u1), (v0, mid), block.overlap_m), ((u0, u1), (mid, v1), block.overlap_m)]
    else:
        tu = to_track_frame(shapely.get_coordinates(block.area_xy), angle_deg)[:, 0]
        mid = 0.5 * (max(u0, float(tu.min())) + min(u1, float(tu.max())))
        halves = [
            ((u0, mid), (v0, v1), (block.overlap_m[0], overlap_m)),
            ((mid, u1), (v0, v1), (overlap_m, block.overlap_m[1])),
        ]
    out = []
    for tag, (u, v, over) in zip("ab", halves, strict=True):
        out.extend(_block(area_xy, angle_deg, f"{block.name}{tag}", seed, u, v, over))
    return out


def _layout(
    first: Plan, config: MissionConfig, launch_xy: tuple[float, float] | None, est: _Estimate
) -> tuple[int, int, str, float]:
    """How many strips and pieces the area is cut into, what binds a sortie, and the metres of
    transect one sortie holds (with the margin)."""
    vehicle = config.vehicle
    speed = config.campaign.transit_mps(vehicle)
    transit = 2.0 * _farthest_transit_s(first.area_xy, launch_xy, speed)
    nearest = 0.0
    if launch_xy is not None:
        nearest = 2.0 * float(first.area_xy.distance(shapely.Point(launch_xy))) / speed
    usable = (
        f"the usable endurance of {vehicle.usable_endurance_s:.0f} s "
        f"(endurance_s less reserve_fraction = {vehicle.reserve_fraction:g})"
    )
    if nearest >= vehicle.usable_endurance_s:
        raise InputError(
            f"[campaign] launch is {nearest * speed / 2000.0:.1f} km from the area: the transit there and "
            f"back alone takes {nearest:.0f} s, past {usable}"
        )
    if transit >= vehicle.usable_endurance_s:
        raise InputError(
            f"[campaign] launch is {transit * speed / 2000.0:.1f} km from the farthest part of the area: "
            f"the transit there and back alone takes {transit:.0f} s, past {usable}"
        )
    capacity_m, binding = _capacity_m(est, config, transit)
    length = est.longest_m
    survey = config.survey
    shortest_piece = max(2.0 * config.sensor.max_range_m, survey.spacing_m)
    lo, hi = cross_track_extent(first.area_xy, first.pattern.angle_deg)
    # Each strip is a small area of its own (its first and last lines edge_offset_m inside its
    # seams: a line more than its share), and cutting the transects along adds a turn per line
    # and the overlap past each seam: choose the cut that needs the fewest metres in all.
    best: tuple[float, int, int] | None = None
    most = min(MAX_PIECES, max(1, math.floor(length / shortest_piece)))
    for pieces in range(1, most + 1):
        overlap = seam_overlap_m(config) if pieces > 1 else 0.0
        block_line_m = length / pieces + 2.0 * overlap
        most_lines = math.floor(capacity_m / block_line_m)
        whole = _line_count(hi - lo, survey.spacing_m, survey.edge_offset_m)
        if most_lines < min(2, whole):  # a strip has two lines, one at each of its edges
            continue
        strips = 1
        while _line_count((hi - lo) / strips, survey.spacing_m, survey.edge_offset_m) > most_lines:
            strips += 1
        lines = _line_count((hi - lo) / strips, survey.spacing_m, survey.edge_offset_m)
        total = strips * pieces * lines * (block_line_m + survey.spacing_m)
        if best is None or total < best[0] * (1.0 - 1e-9):
            best = (total, strips, pieces)
    if best is None:
        raise InputError(
            f"no sortie can hold even one transect: a sortie's {binding} (the usable budget less the "
            f"transits) holds about {max(capacity_m, 0.0):.0f} m of transect with its surfacings, short of "
            f"a {min(length, shortest_piece):.0f} m piece; raise endurance_s, battery_wh or "
            "max_mission_items, or bring [campaign] launch closer"
        )
    _, strips, pieces = best
    return strips, pieces, binding, capacity_m


# --- planning -----------------------------------------------------------------------------------


def _check_map_cells(area: Area, config: MissionConfig) -> None:
    """Refuse, before any work, an area whose map would pass the cell limit (as a plan does)."""
    import warnings

    with warnings.catch_warnings():  # initial_plan warns about the projection, once
        warnings.simplefilter("ignore")
        projection = Projection.for_area(area, crs=config.survey.crs or None)
    check_map_cells(projection.project(area), config.optimizer.cell_m)


def plan_block(block_lonlat: Area, config: MissionConfig, optimize: bool) -> Survey:
    """Plan one block as a survey area (a Dask task: module level, deterministic)."""
    import warnings

    with warnings.catch_warnings():
        # the block's warnings (a coarse map, a loose bound) are the campaign's to report once
        warnings.simplefilter("ignore")
        return plan_survey(block_lonlat, config, optimize=optimize, compare=False)


def _short_for_budget(survey: Survey) -> bool:
    """Whether a block's plan falls short of the requirement because no line count that meets
    it fits the sortie (the time search's ``no_line_count_met``: the counts that would meet it
    were over the budget or never reached)."""
    optimizer = survey.report.get("optimizer", {})
    return not survey.met and optimizer.get("stopped_by") == "no_line_count_met"


def _block_config(config: MissionConfig, crs: str, angle_deg: float, seed: int) -> MissionConfig:
    return dataclasses.replace(
        config,
        survey=dataclasses.replace(config.survey, crs=crs, angle_deg=angle_deg),
        optimizer=dataclasses.replace(config.optimizer, seed=seed),
    )


def _sortie(
    name: str, block: Block, survey: Survey, config: MissionConfig, launch_xy: tuple[float, float] | None
) -> Sortie:
    vehicle = config.vehicle
    timeline = survey.timeline
    speed = config.campaign.transit_mps(vehicle)
    out_s = _transit_s(launch_xy, timeline.xy0[0], speed)
    back_s = _transit_s(launch_xy, timeline.xy1[-1], speed)
    transit_wh = (vehicle.hotel_power_w + vehicle.propulsion_power_w) * (out_s + back_s) / 3600.0
    duration = out_s + timeline.duration_s + back_s
    energy = timeline.energy_wh(vehicle) + transit_wh
    items = len(survey.mission)
    sonar = sonar_legs(timeline, config.optimizer.sonar_legs, payload=config.payload)
    model = navigation_model(config.navigation)
    # at each leg's last cell look, as the planner's surfacings and the replay's check take it
    tau = last_look_tau_s(timeline, config.optimizer.cell_m[0] / 2.0)
    max_sigma = float(model.sigma(tau[sonar]).max()) if sonar.any() else 0.0
    problems = []
    if duration > vehicle.usable_endurance_s:
        problems.append(
            f"takes {duration:.0f} s, past the usable endurance {vehicle.usable_endurance_s:.0f} s"
        )
    if energy > vehicle.usable_battery_wh:
        problems.append(f"needs {energy:.0f} Wh, past the usable battery {vehicle.usable_battery_wh:.0f} Wh")
    if vehicle.max_mission_items and items > vehicle.max_mission_items:
        problems.append(f"has {items} items, past max_mission_items = {vehicle.max_mission_items}")
    return Sortie(
        name,
        block,
        survey,
        out_s,
        back_s,
        duration,
        energy,
        items,
        len(timeline.fix_time_s) - 1,
        max_sigma,
        tuple(problems),
    )


def area_map(timeline: Timeline, area_xy: Geometry, angle_deg: float, config: MissionConfig) -> CertaintyMap:
    """The certainty map of the whole area under a campaign's combined timeline."""
    return certainty_map(prepare(timeline, area_xy, config, angle_deg=angle_deg), config)


def plan_campaign(
    area: Area,
    config: MissionConfig,
    *,
    optimize: bool = True,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Progress | None = None,
    reason: str = "",
    first: Plan | None = None,
    estimate: _Estimate | None = None,
) -> Campaign:
    """Plan a campaign over ``area`` (see the module documentation).

    Parameters
    ----------
    area
        The survey area in (lon, lat).
    config
        The mission file; ``[campaign]`` and ``[vehicle]`` give the sorties' limits.
    optimize
        As ``plan --no-optimize`` when False (each block: uniform spacing, greedy surfacings).
    scheduler, workers
        Where the blocks are planned (:func:`auvmission.cluster.run_tasks`): an existing
        ``dask.distributed`` scheduler's address, else a local one with ``workers`` processes.
    progress
        Called as ``progress(blocks planned, blocks known)``.
    reason
        Why the area is a campaign (kept in campaign.json).

    Raises
    ------
    InputError
        When a sortie cannot hold even one transect, or the launch point is so far away that
        the transit alone passes the usable endurance.
    InfeasibleMissionError
        When a block does not fit a sortie even after :data:`MAX_SPLITS` cuts.
    """
    from auvmission.cluster import run_tasks

    if first is None:
        _check_map_cells(area, config)
        first = initial_plan(area, config)
    projection, angle = first.projection, first.pattern.angle_deg
    area_xy = first.area_xy
    launch_xy = _launch_xy(config, projection)
    strips, pieces, binding, capacity_m = _layout(first, config, launch_xy, estimate or _estimate(first))
    base_seed = config.optimizer.seed
    overlap = seam_overlap_m(config)
    pending = cut_blocks(area_xy, angle, strips=strips, pieces=pieces, seed=base_seed, overlap_m=overlap)
    pending = merge_blocks(pending, capacity_m, config.survey.spacing_m, angle, base_seed)
    done: list[tuple[Block, Survey]] = []
    short: set[str] = set()  # halves of a block that fell short: not halved again for it
    planned = 0
    known = len(pending)
    for round_ in range(MAX_SPLITS + 1):
        if not pending:
            break

        def tick(k: int, _total: int, offset: int = planned, known: int = known) -> None:
            if progress is not None:
                progress(offset + k, known)

        surveys = run_tasks(
            plan_block,
            [
                (
                    projection.unproject(b.plan_xy),
                    _block_config(config, projection.crs, angle, b.seed),
                    optimize,
                )
                for b in pending
            ],
            scheduler=scheduler,
            workers=workers,
            names=[b.name for b in pending],
            progress=tick,
        )
        planned += len(pending)
        again: list[Block] = []
        for block, survey in zip(pending, surveys, strict=True):
            trial = _sortie(block.name, block, survey, config, launch_xy)
            if not trial.fits and round_ < MAX_SPLITS:
                again.extend(_split(block, area_xy, angle, config.survey.spacing_m, base_seed, overlap))
            elif _short_for_budget(survey) and block.name not in short and round_ < MAX_SPLITS:
                # it fits, but only by falling short: the lines and fixes it needs do not fit a
                # sortie of this size. Its halves are planned once more (not again: a requirement
                # no sortie can meet would halve them for ever)
                halves = _split(block, area_xy, angle, config.survey.spacing_m, base_seed, overlap)
                short.update(h.name for h in halves)
                again.extend(halves)
            else:
                done.append((block, survey))
        if again:
            known += len(again)
        pending = again
    done.sort(key=lambda bs: bs[0].name)
    sorties = tuple(
        _sortie(f"sortie-{k + 1:02d}", block, survey, config, launch_xy)
        for k, (block, survey) in enumerate(done)
    )
    unfit = [s for s in sorties if not s.fits]
    if unfit:
        s = unfit[0]
        raise InfeasibleMissionError(
            f"block {s.block.name} does not fit one sortie even cut {MAX_SPLITS} times: it "
            + "; ".join(s.problems)
        )
    schedule = assign_sorties(
        [s.duration_s for s in sorties],
        vehicles=config.campaign.vehicles,
        turnaround_s=config.campaign.turnaround_s,
    )
    timeline = combine_timelines([s.survey.timeline for s in sorties])
    cmap = area_map(timeline, area_xy, angle, config)
    req = config.requirements
    parts = []
    if cmap.min_ratio > req.max_min_ratio:
        parts.append(
            f"{cmap.min_ratio:.3%} of the area's cells have P(Z >= Dmin) < C = {req.certainty} "
            f"(allowed {req.max_min_ratio:.3%}; mean {cmap.mean:.3%})"
        )
    over = [s.name for s in sorties if s.max_sigma_m > config.navigation.max_sigma_m * (1 + 1e-9)]
    if over:
        parts.append(
            f"a sonar leg passes max_sigma_m = {config.navigation.max_sigma_m:g} m in {', '.join(over)}"
        )
    return Campaign(
        area=area,
        area_xy=area_xy,
        projection=projection,
        angle_deg=angle,
        config=config,
        sorties=sorties,
        schedule=schedule,
        certainty=cmap,
        timeline=timeline,
        launch_xy=launch_xy,
        met=not parts,
        shortfall="; ".join(parts),
        reason=reason or f"the area needs more than one sortie ({binding} binds)",
    )


# --- files ------------------------------------------------------------------------------------


def _certainty_block(cmap: CertaintyMap, config: MissionConfig) -> dict[str, Any]:
    return {
        "observations": cmap.observations,
        "cells": len(cmap.probability),
        "cell_m": list(cmap.workspace.cell_m),
        "mean": cmap.mean,
        "min_ratio": cmap.min_ratio,
        "max_min_ratio": config.requirements.max_min_ratio,
        "certainty": config.requirements.certainty,
        "met": cmap.min_ratio <= config.requirements.max_min_ratio,
    }


def _sortie_row(s: Sortie, start_s: float) -> dict[str, Any]:
    return {
        "sortie": s.name,
        "block": s.block.name,
        "start_s": round(start_s, 3),
        "duration_s": round(s.duration_s, 3),
        "mission_s": round(s.survey.timeline.duration_s, 3),
        "transit_out_s": round(s.transit_out_s, 3),
        "transit_back_s": round(s.transit_back_s, 3),
        "energy_wh": round(s.energy_wh, 3),
        "fixes": s.fixes,
        "items": s.items,
        "max_sigma_m": round(s.max_sigma_m, 4),
        "lines": s.survey.report["lines"],
        "area_m2": round(float(s.block.area_xy.area), 3),
    }


def campaign_summary(c: Campaign) -> dict[str, Any]:
    """The contents of campaign.json."""
    config = c.config
    vehicle = config.vehicle
    vehicles = []
    for v, (group, starts, end) in enumerate(
        zip(c.schedule.sorties, c.schedule.start_s, c.schedule.end_s, strict=True)
    ):
        vehicles.append(
            {
                "vehicle": v + 1,
                "end_s": round(end, 3),
                "sorties": [_sortie_row(c.sorties[k], t) for k, t in zip(group, starts, strict=True)],
            }
        )
    launch = config.campaign.launch
    return {
        "sorties": len(c.sorties),
        "campaign_s": round(c.schedule.makespan_s, 3),
        "vehicles": vehicles,
        "certainty": _certainty_block(c.certainty, config),
        "requirement": {"met": c.met, "shortfall": c.shortfall},
        "why": c.reason,
        "schedule": {
            "exact": c.schedule.exact,
            "lower_bound_s": round(c.schedule.lower_bound_s, 3),
            "turnaround_s": config.campaign.turnaround_s,
        },
        "sortie_limits": {
            "usable_endurance_s": round(vehicle.usable_endurance_s, 3),
            "usable_battery_wh": round(vehicle.usable_battery_wh, 3),
            "reserve_fraction": vehicle.reserve_fraction,
            "max_mission_items": vehicle.max_mission_items,
            "max_sigma_m": config.navigation.max_sigma_m,
        },
        "launch": None if launch is None else {"lat": launch[0], "lon": launch[1]},
        "transit_speed_mps": config.campaign.transit_mps(vehicle),
        "crs": c.projection.crs,
        "angle_deg": c.angle_deg,  # unrounded: evaluate DIR builds the same map grid
        "area_m2": round(float(c.area_xy.area), 3),
        "area": area_to_geojson(c.area),
        "config": config_to_dict(config),
    }


def _lonlat(projection: Projection, xy: np.ndarray) -> list[list[float]]:
    lon, lat = projection.to_lonlat(xy[:, 0], xy[:, 1])
    return [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]


def campaign_geojson(c: Campaign) -> dict[str, Any]:
    """The area, the blocks and each sortie's track, by vehicle."""
    who = c.vehicle_of()
    features: list[dict[str, Any]] = [
        {"type": "Feature", "geometry": area_to_geojson(c.area), "properties": {"role": "area"}}
    ]
    for k, s in enumerate(c.sorties):
        vehicle, start = who[k]
        props = {"sortie": s.name, "block": s.block.name, "vehicle": vehicle, "start_s": round(start, 3)}
        features.append(
            {
                "type": "Feature",
                "geometry": area_to_geojson(c.projection.unproject(s.block.area_xy)),
                "properties": {"role": "block", **props},
            }
        )
        tl = s.survey.timeline
        track = np.vstack([tl.xy0[:1], tl.xy1])
        if c.launch_xy is not None:
            track = np.vstack([[c.launch_xy], track, [c.launch_xy]])
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": _lonlat(c.projection, track)},
                "properties": {"role": "track", **props, "duration_s": round(s.duration_s, 3)},
            }
        )
    if c.launch_xy is not None:
        features.append(
            {
                "type": "Feature",
                "geometry": {
                    "type": "Point",
                    "coordinates": _lonlat(c.projection, np.array([c.launch_xy]))[0],
                },
                "properties": {"role": "launch"},
            }
        )
    return {"type": "FeatureCollection", "features": features}


def sortie_report(c: Campaign, k: int) -> dict[str, Any]:
    """A sortie's report.json: the plan's report with the sortie's place in the campaign."""
    s = c.sorties[k]
    vehicle, start = c.vehicle_of()[k]
    return {**s.survey.report, "sortie": {"vehicle": vehicle, **_sortie_row(s, start)}}


def campaign_files(c: Campaign) -> dict[str, str | bytes]:
    """Every file of a campaign folder: campaign.json, campaign.geojson, certainty.png and each
    sortie's plan files under ``sortie-NN/``."""
    from auvmission.pictures import certainty_png

    files: dict[str, str | bytes] = {
        CAMPAIGN_FILE: report.dumps(campaign_summary(c)),
        "campaign.geojson": report.dumps(campaign_geojson(c)),
        "certainty.png": certainty_png(c.certainty, title=f"campaign of {len(c.sorties)} sorties"),
    }
    for k, s in enumerate(c.sorties):
        for name, data in survey_files(s.survey).items():
            files[f"{s.name}/{name}"] = data
        files[f"{s.name}/report.json"] = report.dumps(sortie_report(c, k))
    return files


#: The files of each sortie folder.
SORTIE_FILES = SURVEY_FILES


def plan_area(
    area: Area,
    config: MissionConfig,
    *,
    optimize: bool = True,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Progress | None = None,
    block_progress: Progress | None = None,
    announce: Callable[[str], None] | None = None,
) -> Survey | Campaign:
    """What ``auvmission plan`` plans: one survey when one sortie holds it, else a campaign.

    The quick estimate (:func:`needs_campaign`) decides first; a survey planned as one mission
    that then does not fit one sortie (usable endurance, battery or items; transits counted) is
    planned again as a campaign. ``announce`` is told why, in one sentence; ``progress`` follows
    the one survey's search, ``block_progress`` the campaign's blocks.
    """
    _check_map_cells(area, config)  # the whole area's map, before any planning
    first = initial_plan(area, config)
    estimate = _estimate(first)
    reason = ""
    if needs_campaign(first, estimate):
        reason = "the area's uniform plan with its surfacings does not fit one sortie"
    else:
        survey = plan_survey(area, config, optimize=optimize, progress=progress)
        sortie = _sortie(
            "plan",
            Block(
                "whole",
                first.area_xy,
                first.area_xy,
                config.optimizer.seed,
                (0.0, 0.0),
                (0.0, 0.0),
                (0.0, 0.0),
            ),
            survey,
            config,
            _launch_xy(config, first.projection),
        )
        if sortie.fits:
            return survey
        reason = "the planned mission does not fit one sortie: it " + "; ".join(sortie.problems)
    if announce is not None:
        announce(f"{reason}: planning a campaign of sorties")
    return plan_campaign(
        area,
        config,
        optimize=optimize,
        scheduler=scheduler,
        workers=workers,
        progress=block_progress,
        reason=reason,
    )
