"""Survey campaigns: an area too large for one sortie, cut into blocks, flown as sorties by one or
more vehicles, the blocks planned as Dask tasks.

How a campaign is planned (:func:`plan_campaign`):

1. The whole area's uniform lawnmower with the greedy surfacings (section 4.2) is a quick
   estimate of what the area costs: seconds and watt-hours per metre of transect, mission items
   per line.
2. A sortie has the vehicle's ``endurance_s`` and ``battery_wh`` less ``reserve_fraction``,
   less the transit from ``[campaign] launch`` to the area's farthest point and back, and
   ``max_mission_items``. From the estimate, the metres of transect and the lines one sortie can
   hold follow (with a margin). In the transect frame the area is cut into strips of equal widths across
   the transects and pieces of equal lengths along them (:mod:`auvmission.blocks`): of the cuts
   whose blocks fit a sortie, the one needing the fewest metres in all (a strip costs a line
   more, a cut along the lines a turn per line and an overlap past the seam).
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
import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from auvmission import sizing
from auvmission.area import Area
from auvmission.blocks import Block, cut_blocks, merge_blocks, seam_overlap_m, split_block
from auvmission.campaign_folder import sortie_problems, transit_wh
from auvmission.certainty import CertaintyMap, certainty_map, prepare
from auvmission.config import MissionConfig
from auvmission.errors import AuvMissionWarning, InfeasibleMissionError, InputError
from auvmission.item_rules import stored_alt_m
from auvmission.navigation import navigation_model
from auvmission.pattern import Geometry
from auvmission.plan import Plan, initial_plan
from auvmission.projection import Projection
from auvmission.replay import AlongTrackExposure
from auvmission.schedule import Schedule, assign_sorties
from auvmission.separation import SEPARATION_SIGMAS, Approach, Hold, closest_approach, deconflict
from auvmission.survey import UNSEEN_SHARE, Survey, plan_survey, unseen_causes
from auvmission.time_search import map_only_caveat
from auvmission.timeline import Timeline, combine_timelines
from auvmission.timeline_queries import last_look_tau_s, sonar_legs
from auvmission.workspace import check_map_cells

__all__ = [
    "Campaign",
    "Sortie",
    "area_map",
    "plan_area",
    "plan_block",
    "plan_campaign",
]

#: A block that does not fit is cut in two at most this many times over.
MAX_SPLITS = 6
Progress = Callable[[int, int], None]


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
    #: The warning of a campaign met on the whole area's map only ('' when none): the area between
    #: the cell centres, or the margin a replay needs, as a single plan's (campaign.json's
    #: requirement.caveat; ``plan --strict`` writes no campaign that has one).
    caveat: str = ""
    #: The closest approach of two vehicles flying at the same time (None: no two do).
    approach: Approach | None = None
    #: Sorties held back so that no two vehicles pass near each other (:func:`deconflict`).
    holds: tuple[Hold, ...] = ()

    @property
    def along_track(self) -> AlongTrackExposure | None:
        """The sorties' largest along-track errors (campaign.json's ``along_track``)."""
        return AlongTrackExposure.worst([s.survey.along_track for s in self.sorties if s.survey.along_track])

    def vehicle_of(self) -> dict[int, tuple[int, float]]:
        """Sortie index -> (vehicle number from 1, start time s)."""
        out: dict[int, tuple[int, float]] = {}
        for v, (group, starts) in enumerate(zip(self.schedule.sorties, self.schedule.start_s, strict=True)):
            for k, t in zip(group, starts, strict=True):
                out[k] = (v + 1, t)
        return out


# --- planning -----------------------------------------------------------------------------------


def _check_map_cells(area: Area, config: MissionConfig) -> None:
    """Refuse, before any work, an area whose map would pass the cell limit (as a plan does)."""
    with warnings.catch_warnings():  # initial_plan warns about the projection, once
        warnings.simplefilter("ignore")
        projection = Projection.for_area(area, crs=config.survey.crs or None)
    check_map_cells(projection.project(area), config.optimizer.cell_m)


#: An area whose uniform estimate needs at most this share of a sortie's limits is planned as one
#: mission first, and becomes a campaign only when that plan does not fit (the searched plan may
#: be shorter than the estimate's greedy surfacings on the uniform lawnmower).
NEAR_ONE_SORTIE = 1.25
#: Shapely's mitre limit: a mitred buffer of d reaches at most this times d past a sharp corner.
MITRE_LIMIT = 5.0


def plan_block(
    block_lonlat: Area, config: MissionConfig, optimize: bool, no_go: Area | None = None
) -> Survey:
    """Plan one block as a survey area (a Dask task: module level, deterministic); ``no_go``: the
    area's no-go zones the block's edge cuts through, which its paths must not enter."""
    with warnings.catch_warnings():
        # the block's warnings (a coarse map, a loose bound) are the campaign's to report once
        warnings.simplefilter("ignore")
        return plan_survey(block_lonlat, config, optimize=optimize, compare=False, no_go=no_go)


def _no_go_beside(
    block: Block, holes_xy: Geometry | None, reach_m: float, bays_xy: Geometry | None = None
) -> Geometry | None:
    """The area's no-go zones near a block's polygon (where its paths may turn outside it: within
    ``reach_m``, and at its sharp corners, where the transit margin is mitred, up to
    ``MITRE_LIMIT`` times that), or None: a hole the block's edge cuts through is no longer a hole
    of the block, and without it a transect end was extended 27 m onto an island and a transit
    cut across it. So too the area's bays (``bays_xy``, :func:`_bays`) that reach past the
    block's convex hull: the block sees only its own part of such a bay, as a concavity open to
    its edge, and a transit crossed a 10 m notch of the area at the block's seam, 200 m inside
    the area's hull (found by an audit); a bay within the block's hull is a concavity of the
    block itself, kept to as a single plan keeps to its own."""
    region = block.plan_xy.buffer(MITRE_LIMIT * reach_m)
    parts: list[Geometry] = []
    if holes_xy is not None:
        parts.append(holes_xy.intersection(region))
    if bays_xy is not None:
        hull = block.plan_xy.convex_hull
        for bay in getattr(bays_xy, "geoms", [bays_xy]):
            if bay.intersects(region) and bay.difference(hull).area > BAY_BEYOND_M2:
                parts.append(bay.intersection(region))
    near = shapely.union_all([p for p in parts if not p.is_empty]) if parts else None
    return None if near is None or near.is_empty or near.area <= 0 else near


#: A bay of the area counts as reaching past a block's hull when more than this much of it
#: (m2) lies beyond (rounding of the cut alone leaves less).
BAY_BEYOND_M2 = 1e-3


def _bays(area_xy: Geometry) -> Geometry | None:
    """The ground outside an area within its convex hull: its bays and notches (not its holes)."""
    shells = shapely.union_all([Polygon(p.exterior) for p in getattr(area_xy, "geoms", [area_xy])])
    bays = area_xy.convex_hull.difference(shells)
    return None if bays.is_empty or bays.area <= 0 else bays


def _short_for_budget(survey: Survey) -> bool:
    """Whether a block's plan falls short of the requirement because no line count that meets
    it fits the sortie, or the time search ran out of steps or work first (its
    ``no_line_count_met``, ``iterations`` or ``work_budget``: a smaller block is a smaller search)."""
    optimizer = survey.report.get("optimizer", {})
    stopped = optimizer.get("stopped_by")
    spent = stopped in ("no_line_count_met", "iterations", "work_budget")
    return not survey.met and optimizer.get("objective") == "time" and spent


def _block_config(config: MissionConfig, crs: str, angle_deg: float, seed: int) -> MissionConfig:
    # the blocks are cut from the area with its no-go zones already grown by no_go_margin_m; a
    # relative bathymetry path is made absolute (found by an audit: a dask.distributed worker
    # resolved it against its own folder, and every block failed to read it)
    survey = config.survey
    bathymetry = os.path.abspath(survey.bathymetry) if survey.bathymetry else ""
    return dataclasses.replace(
        config,
        survey=dataclasses.replace(
            survey, crs=crs, angle_deg=angle_deg, no_go_margin_m=0.0, bathymetry=bathymetry
        ),
        optimizer=dataclasses.replace(config.optimizer, seed=seed),
    )


def _sortie(
    name: str, block: Block, survey: Survey, config: MissionConfig, launch_xy: tuple[float, float] | None
) -> Sortie:
    vehicle = config.vehicle
    timeline = survey.timeline
    speed = config.campaign.transit_mps(vehicle)
    out_s = sizing.transit_s(launch_xy, timeline.xy0[0], speed)
    back_s = sizing.transit_s(launch_xy, timeline.xy1[-1], speed)
    duration = out_s + timeline.duration_s + back_s
    energy = timeline.energy_wh(vehicle) + transit_wh(vehicle, out_s + back_s)
    items = len(survey.mission)
    sonar = sonar_legs(timeline, config.optimizer.sonar_legs, payload=config.payload)
    model = navigation_model(config.navigation)
    # at each leg's last cell look, as the planner's surfacings and the replay's check take it
    tau = last_look_tau_s(timeline, config.optimizer.cell_m[0] / 2.0)
    max_sigma = float(model.sigma(tau[sonar]).max()) if sonar.any() else 0.0
    problems = sortie_problems(vehicle, duration, energy, items)
    return Sortie(
        name,
        block,
        survey,
        out_s,
        back_s,
        duration,
        energy,
        items,
        timeline.fixes,
        max_sigma,
        tuple(problems),
    )


def area_map(timeline: Timeline, area_xy: Geometry, angle_deg: float, config: MissionConfig) -> CertaintyMap:
    """The certainty map of the whole area under a campaign's combined timeline."""
    return certainty_map(prepare(timeline, area_xy, config, angle_deg=angle_deg), config)


def _plan_blocks(
    pending: list[Block],
    config: MissionConfig,
    *,
    optimize: bool,
    projection: Projection,
    angle_deg: float,
    area_xy: Geometry,
    launch_xy: tuple[float, float] | None,
    scheduler: str | None,
    workers: int | None,
    progress: Progress | None,
) -> list[tuple[Block, Survey]]:
    """Plan the blocks as Dask tasks on one pool of workers.

    A block whose sortie does not fit is cut in two, and so, once, is a block that fits only by
    falling short of the requirement; its halves are submitted as soon as it comes back, so no
    worker waits for the slowest block of a round. A block is cut at most :data:`MAX_SPLITS`
    times. Which blocks are planned depends only on each block's own plan, never on which
    finished first: a laptop and a cluster plan the same blocks.
    """
    from auvmission.cluster import TaskPool

    base_seed = config.optimizer.seed
    overlap = seam_overlap_m(config)
    holes = [Polygon(r) for p in getattr(area_xy, "geoms", [area_xy]) for r in p.interiors]
    holes_xy = shapely.union_all(holes) if holes else None
    bays_xy = _bays(area_xy)
    # how far a block's path may go past its polygon: run-out or acceptance radius, end cover
    ends = config.survey
    reach_m = max(ends.run_out_m, config.vehicle.acceptance_radius_m) + ends.cover_ends_m + 1.0
    waiting: dict[str, tuple[Block, int, bool]] = {}  # name: block, cuts so far, halved for falling short
    done: list[tuple[Block, Survey]] = []

    def submit(pool: TaskPool, block: Block, cuts: int, halved_short: bool) -> None:
        waiting[block.name] = (block, cuts, halved_short)
        block_config = _block_config(config, projection.crs, angle_deg, block.seed)
        no_go = _no_go_beside(block, holes_xy, reach_m, bays_xy)
        pool.submit(
            plan_block,
            projection.unproject(block.plan_xy),
            block_config,
            optimize,
            None if no_go is None else projection.unproject(no_go),
            name=block.name,
        )

    with TaskPool(scheduler=scheduler, workers=workers) as pool:
        for block in pending:
            submit(pool, block, 0, False)
        for planned, (name, survey) in enumerate(pool.completed(), start=1):
            block, cuts, halved_short = waiting.pop(name)
            fits = _sortie(block.name, block, survey, config, launch_xy).fits
            # it fits, but only by falling short: the lines and fixes it needs do not fit a
            # sortie of this size. Its halves are planned once more (not again: a requirement
            # no sortie can meet would halve them for ever)
            short = fits and _short_for_budget(survey) and not halved_short
            if cuts < MAX_SPLITS and (not fits or short):
                for half in split_block(
                    block, area_xy, angle_deg, config.survey.spacing_m, base_seed, overlap
                ):
                    submit(pool, half, cuts + 1, short)
            else:
                done.append((block, survey))
            if progress is not None:
                progress(planned, planned + len(waiting))
    return done


def _sorties(
    done: list[tuple[Block, Survey]], config: MissionConfig, launch_xy: tuple[float, float] | None
) -> tuple[Sortie, ...]:
    """The planned blocks as sorties named in the order of their blocks' names (never in the
    order they were planned); refused if one still does not fit."""
    done = sorted(done, key=lambda bs: bs[0].name)
    sorties = tuple(
        _sortie(f"sortie-{k + 1:02d}", block, survey, config, launch_xy)
        for k, (block, survey) in enumerate(done)
    )
    unfit = [s for s in sorties if not s.fits]
    if unfit:
        raise InfeasibleMissionError(_unfit_reason(unfit[0], config))
    return sorties


def _unfit_reason(s: Sortie, config: MissionConfig) -> str:
    """Why a campaign cannot be planned: a piece of the area, cut as far as a campaign cuts, that
    still does not fit a sortie, in the operator's words (found by an audit: it was named by its
    internal block id alone, and the 9 km run-outs that made it so were not said)."""
    (u0, u1), (v0, v1) = s.block.u_m, s.block.v_m
    lines = len(s.survey.plan.pattern.offsets_m)
    what = (
        f"a piece of the area {u1 - u0:.0f} m along the transects by {v1 - v0:.0f} m across, with "
        f"{lines} transect(s), cut {MAX_SPLITS} times (the most a campaign cuts; block {s.block.name}), "
        "does not fit one sortie: it " + "; ".join(s.problems)
    )
    run_out = config.survey.run_out_m
    share = 2.0 * run_out * lines / config.vehicle.speed_mps / max(s.duration_s, 1e-9)
    if run_out > 0 and share > 0.25:
        return (
            f"{what}; the run-outs (2 x [survey] run_out_m = {2 * run_out:g} m a transect) take "
            f"{share:.0%} of its time: shorten run_out_m"
        )
    return f"{what}; give the vehicle more endurance or battery ([vehicle] endurance_s, battery_wh)"


def _shortfall(cmap: CertaintyMap, sorties: tuple[Sortie, ...], config: MissionConfig) -> str:
    """What the campaign misses of its requirement across the whole area, in words ('' if none)."""
    req = config.requirements
    parts = []
    if cmap.min_ratio > req.max_min_ratio:
        parts.append(
            f"{cmap.min_ratio:.3%} of the area's cells have P(Z >= Dmin) < C = {req.certainty} "
            f"(allowed {req.max_min_ratio:.3%}; mean {cmap.mean:.3%})"
        )
        if cmap.uncovered_ratio >= UNSEEN_SHARE * req.max_min_ratio:  # as a single plan says it
            parts.append(  # (found by an audit: 0.62 % unseen at a notch's floor, unsaid)
                f"{cmap.uncovered_ratio:.3%} of the area's cells are seen by no sonar leg of any sortie "
                f"even without navigation error ({unseen_causes(config)}, or ground a block's lines "
                "stop short of), which no search of these blocks' transects can change: see certainty.png"
            )
    over = [s.name for s in sorties if s.max_sigma_m > config.navigation.max_sigma_m * (1 + 1e-9)]
    if over:
        parts.append(
            f"a sonar leg passes max_sigma_m = {config.navigation.max_sigma_m:g} m in {', '.join(over)}"
        )
    return "; ".join(parts)


def _caveat(
    cmap: CertaintyMap, timeline: Timeline, area_xy: Geometry, angle_deg: float, config: MissionConfig
) -> str:
    """The warning of a campaign that meets its requirement on the whole area's map only ('' when
    none), held to what a single plan is (:func:`auvmission.time_search.map_only_caveat`)."""
    return map_only_caveat(cmap, timeline, area_xy, angle_deg, config, subject="the campaign")


# Over 80 lines only for its docstring (the parameters a caller needs); its body is about 50.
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
    estimate: sizing.Estimate | None = None,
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
        When a sortie cannot hold a block of two lines, or the launch point is so far away that
        the transit alone passes the usable endurance.
    InfeasibleMissionError
        When a block does not fit a sortie even after :data:`MAX_SPLITS` cuts.
    """

    if first is None:
        _check_map_cells(area, config)
        first = initial_plan(area, config)
    projection, angle = first.projection, first.pattern.angle_deg
    area_xy = first.area_xy
    launch_xy = sizing.launch_xy(config, projection)
    strips, pieces, binding, capacity_m = sizing.layout(
        first, config, launch_xy, estimate or sizing.estimate(first)
    )
    base_seed = config.optimizer.seed
    overlap = seam_overlap_m(config)
    pending = cut_blocks(area_xy, angle, strips=strips, pieces=pieces, seed=base_seed, overlap_m=overlap)
    pending = merge_blocks(pending, capacity_m, config.survey.spacing_m, angle, base_seed)
    done = _plan_blocks(
        pending,
        config,
        optimize=optimize,
        projection=projection,
        angle_deg=angle,
        area_xy=area_xy,
        launch_xy=launch_xy,
        scheduler=scheduler,
        workers=workers,
        progress=progress,
    )
    sorties = _sorties(done, config, launch_xy)
    for sortie in sorties:  # the blocks' own warnings are silenced (plan_block); these matter
        planned = sortie.survey.plan
        for said in (planned.altitude_shortfall(), planned.unknown_seabed()):
            if said is not None:
                warnings.warn(f"{sortie.name}: {said}", AuvMissionWarning, stacklevel=2)
    schedule = assign_sorties(
        [s.duration_s for s in sorties],
        vehicles=config.campaign.vehicles,
        turnaround_s=config.campaign.turnaround_s,
    )
    schedule, holds = deconflict(sorties, schedule, config.navigation.max_sigma_m)
    approach = closest_approach(sorties, schedule, config.navigation.max_sigma_m)
    if approach is not None and approach.near:  # the holds should leave none
        names = tuple(s.name for s in sorties)
        warnings.warn(
            f"{names[approach.sorties[0]]} and {names[approach.sorties[1]]}, flown by two vehicles "
            f"at the same time, pass {approach.distance_m:.1f} m apart at t = {approach.t_s:,.0f} s "
            f"(depths {approach.depth_difference_m:.1f} m apart), within {approach.limit_m:.1f} m "
            f"({SEPARATION_SIGMAS:g} sigma of two vehicles' navigation errors at max_sigma_m): the "
            "holds of the schedule did not keep them apart; deconflict them (fewer vehicles, other "
            "depths or a later start) before launching (campaign.json: schedule.closest_approach)",
            AuvMissionWarning,
            stacklevel=2,
        )
    timeline = combine_timelines([s.survey.timeline for s in sorties])
    cmap = area_map(timeline, area_xy, angle, config)
    shortfall = _shortfall(cmap, sorties, config)
    caveat = "" if shortfall else _caveat(cmap, timeline, area_xy, angle, config)
    if caveat:
        warnings.warn(caveat, AuvMissionWarning, stacklevel=2)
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
        met=not shortfall,
        shortfall=shortfall,
        caveat=caveat,
        reason=reason or f"the area needs more than one sortie ({binding} binds)",
        approach=approach,
        holds=holds,
    )


def _with_transits(survey: Survey, sortie: Sortie, config: MissionConfig) -> Survey:
    """One mission flown from ``[campaign] launch``: its report says what the transits add (the
    sortie's budgets were checked with them)."""
    launch = config.campaign.launch
    if launch is None:
        return survey
    block = {
        "launch": list(launch),
        "duration_s": round(sortie.duration_s, 3),
        "mission_s": round(survey.timeline.duration_s, 3),
        "transit_out_s": round(sortie.transit_out_s, 3),
        "transit_back_s": round(sortie.transit_back_s, 3),
        "energy_wh": round(sortie.energy_wh, 3),
    }
    return dataclasses.replace(survey, report={**survey.report, "sortie": block})


def _check_before_planning(config: MissionConfig) -> None:
    """Refuse, before any planning, a survey depth past the vehicle's rating (the plan's own
    check would refuse its mission after the work, a campaign's after every block), and run-outs
    that alone take a whole sortie (a campaign would cut its blocks to no avail)."""
    survey, vehicle = config.survey, config.vehicle
    if survey.altitude_m == 0.0 and survey.depth_m > vehicle.max_depth_m:
        raise InputError(
            f"[survey] depth_m = {survey.depth_m:g} is beyond the vehicle's {vehicle.max_depth_m:g} m "
            f"(max_depth_m): the {vehicle.profile} vehicle would not fly it; nothing written"
        )
    run_outs_s = 2.0 * survey.run_out_m / vehicle.speed_mps
    if run_outs_s >= vehicle.usable_endurance_s:
        raise InputError(
            f"[survey] run_out_m = {survey.run_out_m:g}: the two run-outs of one line take "
            f"{run_outs_s:,.0f} s, more than the vehicle's usable endurance "
            f"({vehicle.usable_endurance_s:,.0f} s); nothing written"
        )


def _check_depth_rating(first: Plan) -> None:
    """Refuse, before any search, an area whose seabed puts the uniform lawnmower's waypoints
    (``[survey] altitude_m`` above the seabed) past the vehicle's ``max_depth_m``: the plan's
    mission would be refused after the work (found by an audit: a depth-frame survey over a
    150 m trench planned a campaign for 3.5 min first). The route's waypoints only: a leg that
    follows the seabed deeper between two of them (terrain frame) is refused by the plan's
    check, as before."""
    rating = first.config.vehicle.max_depth_m
    if first.bathymetry is None:
        return  # a constant depth_m: checked by _check_before_planning
    route = first.route()
    # as the written item keeps it (whole centimetres), as `check` judges it
    kept = np.array([-stored_alt_m(-float(d)) for d in route.depth_m])
    deepest = int(kept.argmax()) if len(kept) else 0
    if not len(kept) or kept[deepest] <= rating:
        return
    lon, lat = first.projection.to_lonlat([route.xy_m[deepest, 0]], [route.xy_m[deepest, 1]])
    raise InfeasibleMissionError(
        f"the seabed under the lawnmower puts it at {kept[deepest]:.2f} m depth "
        f"([survey] altitude_m = {first.config.survey.altitude_m:g} above the seabed, at lat "
        f"{float(lat[0]):.6f}, lon {float(lon[0]):.6f}), beyond the vehicle's {rating:g} m "
        "(max_depth_m), where the vehicle would not fly its mission: leave that seabed out of the "
        "area, or give the vehicle's real rating; nothing written"
    )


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
    stage: Callable[[str], None] | None = None,
) -> Survey | Campaign:
    """What ``auvmission plan`` plans: one survey when one sortie holds it, else a campaign.

    The quick estimate (:func:`needs_campaign`) decides first; a survey planned as one mission
    that then does not fit one sortie (usable endurance, battery or items; transits counted) is
    planned again as a campaign. ``announce`` is told why, in one sentence; ``progress`` follows
    the one survey's search, ``block_progress`` the campaign's blocks, ``stage`` the one survey's
    steps (:func:`auvmission.survey.plan_survey`).
    """
    _check_map_cells(area, config)  # the whole area's map, before any planning
    _check_before_planning(config)
    if stage is not None:  # found by an audit: minutes on a large area without a word
        stage("laying out the area's lawnmower and estimating whether one sortie holds it")
    first = initial_plan(area, config)
    _check_depth_rating(first)
    estimate = sizing.estimate(first)
    reason = ""
    beyond = sizing.beyond_one_sortie(first, estimate)
    # found by an audit: an area whose estimate passed the endurance by 5 % was cut into two
    # sorties, where its searched plan, 15 % shorter, fits one: near a sortie's limits, the
    # single plan is made first and decides
    if beyond and sizing.overrun(first, estimate) > NEAR_ONE_SORTIE:
        reason = "the area's uniform plan with its surfacings does not fit one sortie: " + "; ".join(beyond)
    else:
        survey = plan_survey(area, config, optimize=optimize, progress=progress, stage=stage)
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
            sizing.launch_xy(config, first.projection),
        )
        if sortie.fits and (survey.met or not beyond):
            return _with_transits(survey, sortie, config)
        if sortie.fits:  # near the limits, one sortie fits only by falling short (found by an audit)
            reason = (
                "the area's uniform plan with its surfacings does not fit one sortie: "
                + "; ".join(beyond)
                + f", and the one mission that fits falls short of the requirement ({survey.shortfall})"
            )
        else:
            reason = "the planned mission does not fit one sortie: it " + "; ".join(sortie.problems)
    # found by an audit: a launch too far was refused after the campaign was announced
    sizing.check_launch(first.area_xy, config, sizing.launch_xy(config, first.projection))
    if announce is not None:
        announce(f"{reason}: planning a campaign of sorties")
    if stage is not None:
        stage("planning the campaign's blocks")
    return plan_campaign(
        area,
        config,
        optimize=optimize,
        scheduler=scheduler,
        workers=workers,
        progress=block_progress,
        reason=reason,
    )
