"""The whole planning job: area and mission file in, plan, mission items, certainty and report out.

This is what ``auvmission plan`` runs; it writes nothing (see :func:`write_survey`, which writes
the files all together or not at all).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auvmission import formats, report
from auvmission.area import Area, checked_area
from auvmission.arguments import instance_of
from auvmission.certainty import CertaintyMap, Progress, certainty_map, prepare
from auvmission.check import check_mission
from auvmission.config import MissionConfig
from auvmission.errors import AuvMissionWarning
from auvmission.fence import fenced_region, geofence_items, rally_items
from auvmission.findings import Finding
from auvmission.items import Mission
from auvmission.kml import mission_kml
from auvmission.navigation import navigation_model
from auvmission.optimize import optimize_plan
from auvmission.outputs import write_files
from auvmission.pictures import certainty_png, sigma_png
from auvmission.plan import Plan, initial_plan
from auvmission.projection import Projection
from auvmission.replay import AlongTrackExposure, along_track_exposure
from auvmission.setting import EvaluationSetting
from auvmission.shortest import PAIR_BUDGETS
from auvmission.summaries import MissionSummary, summarize_mission
from auvmission.surfacing import (
    greedy_surfacing_result,
    greedy_surfacings,
    redistribute_surfacings,
    setting_sigma_violations,
)
from auvmission.time_search import map_only_caveat
from auvmission.timeline import FlownMission, Timeline
from auvmission.timeline_queries import sigma_profile, sonar_legs
from auvmission.workspace import check_map_cells

__all__ = [
    "SURVEY_FILES",
    "UNSEEN_SHARE",
    "Baseline",
    "Survey",
    "baselines",
    "plan_survey",
    "survey_files",
    "unseen_causes",
    "write_survey",
]


@dataclass(frozen=True, slots=True)
class Baseline:
    """A simple alternative plan on the same requirement: its map's mean and MinRatio, whether
    it meets the requirement, and its mission's summary (``report.json``'s ``baselines``)."""

    name: str
    description: str
    mean: float
    min_ratio: float
    met: bool
    summary: MissionSummary

    def to_dict(self) -> dict[str, Any]:
        """One row of report.json's ``baselines``."""
        return {
            "name": self.name,
            "description": self.description,
            "mean": self.mean,
            "min_ratio": self.min_ratio,
            "met": self.met,
            **self.summary.to_dict(),
        }


@dataclass(frozen=True)
class Survey:
    """A planned survey: the plan before optimization, the final plan and their evaluations.

    ``report`` is report.json; ``summary`` (the final mission's length, time, energy and
    budgets) and ``baselines`` are the typed results it was written from; ``caveat`` the
    warning of a plan met on its map only ('' when none; report.json's requirement.caveat);
    ``along_track`` how far its sonar runs' ends move along the track (report.json's
    ``along_track``; see :class:`auvmission.replay.AlongTrackExposure`).
    """

    first: Plan
    plan: Plan
    mission: Mission
    timeline: Timeline
    initial: CertaintyMap | None  # None for a campaign's sortie (no table 1, no baselines)
    certainty: CertaintyMap
    report: dict[str, Any]
    met: bool
    shortfall: str
    summary: MissionSummary
    findings: tuple[Finding, ...] = ()
    baselines: tuple[Baseline, ...] = ()
    caveat: str = ""
    #: how far the sonar runs' ends move along the track, which the maps leave out
    along_track: AlongTrackExposure | None = None


def _map_of(plan: Plan, label: str) -> CertaintyMap:
    """The full map of a plan that is not the one written (the plan before optimization, a
    baseline): a warning its map gives says whose map it is, so that it is not read as the
    written plan's (a sidescan's plan before optimization, without a surfacing, warned of its
    Monte Carlo cells at 0.069 while the written plan's map had none)."""
    config = plan.config
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cmap = certainty_map(
            prepare(plan.timeline(), plan.area_xy, config, angle_deg=plan.pattern.angle_deg), config
        )
    for found in caught:
        warnings.warn(f"{label}, not the written plan: {found.message}", found.category, stacklevel=2)
    return cmap


def _baseline(plan: Plan, config: MissionConfig, name: str, description: str) -> Baseline:
    """A baseline, ``met`` as a plan is: MinRatio, the budgets and the item limit, and no sonar
    leg past ``max_sigma_m`` (found by an audit: a baseline whose legs passed it said it met
    the requirement, shorter than the written plan)."""
    mission = plan.mission()
    timeline = plan.timeline()
    cmap = _map_of(plan, f"the map of baseline {name!r} (report.json's baselines)")
    summary = summarize_mission(mission, timeline, config)
    over = setting_sigma_violations(timeline, EvaluationSetting.from_config(config))
    return Baseline(
        name=name,
        description=description,
        mean=cmap.mean,
        min_ratio=cmap.min_ratio,
        met=cmap.min_ratio <= config.requirements.max_min_ratio
        and summary.feasibility.feasible
        and not len(over),
        summary=summary,
    )


def baselines(first: Plan) -> tuple[Baseline, ...]:
    """Two simple alternatives on the same requirement: uniform spacing with a fix before every
    transect, and uniform spacing with the greedy surfacings."""
    config = first.config
    starts = [int(v) for v in first.pattern.transect_start_vertices if v > 0]
    every = first.with_surfacings(tuple(starts))
    greedy = first.with_surfacings(greedy_surfacing_result(first, warn=False).vertices)
    return (
        _baseline(every, config, "fix-every-transect", "uniform spacing, a GPS fix before every transect"),
        _baseline(greedy, config, "greedy-uniform", "uniform spacing, greedy surfacings (section 4.2)"),
    )


def plan_survey(
    area: Area,
    config: MissionConfig,
    *,
    optimize: bool = True,
    progress: Progress | None = None,
    compare: bool = True,
    stage: Callable[[str], None] | None = None,
    no_go: Area | None = None,
) -> Survey:
    """Plan a survey: the optimized spacings and surfacings (or, without ``optimize``, the uniform
    lawnmower with greedy and redistributed surfacings), evaluated at full resolution.

    Parameters
    ----------
    area
        The survey area in (lon, lat) degrees (:func:`auvmission.area.read_area`, or a shapely
        polygon checked as it checks a file's).
    config
        The mission file (:func:`auvmission.config_file.load_config`).
    optimize
        False plans as ``plan --no-optimize`` does.
    progress
        Called as ``progress(done, total)`` while the search runs.
    compare
        False leaves out the plan before optimization (``Survey.initial`` is None and the report
        has no ``initial``) and the two baselines: they cost three more full maps (a campaign's
        sorties are planned so).
    stage
        Told, in words, what the plan does next (the full maps can take minutes).
    no_go
        (lon, lat) no-go zones beside the area that are not its holes (a campaign block's share
        of an island its edge cuts through), which no path enters.

    Returns
    -------
    Survey
        The plan, its mission items, timeline, certainty maps (``initial``: the paper's table 1,
        ``certainty``: table 2), baselines, check findings and ``report`` (report.json).

    Raises
    ------
    InputError
        When the area or the mission file is not valid, or the area cannot be planned (its map
        too large, a survey depth below the seabed, ...).
    InfeasibleMissionError
        When the area cannot be planned as asked (too small for one transect, no transect count
        within the overlap limit, a bathymetry that does not cover the waypoints).
    """
    area = checked_area(area)
    instance_of(config, "config", MissionConfig, "a MissionConfig (load one with load_config)")
    with warnings.catch_warnings():  # initial_plan warns about the projection, once
        warnings.simplefilter("ignore")
        projection = Projection.for_area(area, crs=config.survey.crs or None)
    check_map_cells(projection.project(area), config.optimizer.cell_m)
    first = initial_plan(area, config, no_go=no_go)
    first.check_clearance()
    told = stage or (lambda _: None)
    told("optimizing spacings and surfacings" if optimize else "mapping the plan at full resolution")
    the_plan, final, optimizer = _optimized(first, optimize=optimize, progress=progress)
    the_plan.check_clearance()
    for said in (the_plan.altitude_shortfall(), the_plan.unknown_seabed()):
        if said is not None:
            warnings.warn(said, AuvMissionWarning, stacklevel=2)
    mission = the_plan.mission()
    fenced = fenced_region(the_plan.area_xy, the_plan.pattern.path_xy)
    fence = geofence_items(fenced, the_plan.projection, config.survey.fence_margin_m)
    mission = dataclasses.replace(mission, fence=fence, rally=rally_items(mission.home))
    timeline = the_plan.timeline()
    if compare:
        told("mapping the plan before optimization (table 1)")
    initial = (
        _map_of(first, "the map of the plan before optimization (report.json's initial)") if compare else None
    )
    # the vehicle's rules (auvmission check); budgets and the item limit are the plan's feasibility
    findings = tuple(
        check_mission(mission, config, budgets=False, flown=FlownMission(the_plan.projection, None, timeline))
    )
    req = config.requirements
    mission_summary = summarize_mission(mission, timeline, config)
    feasible = mission_summary.feasibility.feasible
    # found by an audit: a plan whose sonar legs pass max_sigma_m (fix_sigma_m above it, or
    # --no-optimize's greedy surfacings where a dive cannot be kept within it) said it met its
    # requirement, and `replay --check` of the same mission failed it
    sigma = [f for f in findings if f.code == "sigma"]
    met = final.min_ratio <= req.max_min_ratio and feasible and not sigma
    shortfall = _shortfall(final, config, feasible, optimizer)
    if sigma:
        shortfall = "; ".join(
            [
                *([shortfall] if shortfall else []),
                f"{len(sigma)} sonar leg(s) pass max_sigma_m = {config.navigation.max_sigma_m:g} m "
                "(report.json's check lists them)",
            ]
        )
    caveat = str(optimizer.pop("caveat", ""))  # the warning of a plan met on its map only
    if met and not optimize:  # found by an audit: --no-optimize's plans were held to the map alone
        angle = the_plan.pattern.angle_deg
        caveat = map_only_caveat(final, timeline, the_plan.area_xy, angle, config)
        if caveat:
            warnings.warn(caveat, AuvMissionWarning, stacklevel=2)
    along = along_track_exposure(
        timeline,
        the_plan.area_xy,
        the_plan.pattern.path_xy,
        the_plan.surfacings,
        config,
        no_go_xy=the_plan.no_go_xy,
    )
    if compare:
        told("mapping the two baselines")
    compared = baselines(first) if compare else ()
    report_data = report.plan_report(
        the_plan,
        mission,
        timeline,
        requirement={
            "certainty": req.certainty,
            "max_min_ratio": req.max_min_ratio,
            "observations": final.observations,
            "met": met,
            "shortfall": shortfall,
            "caveat": caveat,
        },
        optimizer=optimizer,
        **({"initial": initial.to_dict()} if initial is not None else {}),
        certainty=final.to_dict(),
        **({"baselines": [b.to_dict() for b in compared]} if compare else {}),
        check=_check_block(findings, config),
        along_track=along.to_dict(),
    )
    return Survey(
        first,
        the_plan,
        mission,
        timeline,
        initial,
        final,
        report_data,
        met,
        shortfall,
        mission_summary,
        findings,
        baselines=compared,
        caveat=caveat,
        along_track=along,
    )


def _optimized(
    first: Plan, *, optimize: bool, progress: Progress | None
) -> tuple[Plan, CertaintyMap, dict[str, Any]]:
    """The final plan, its map and report.json's ``optimizer`` block: the annealing's, or (without
    ``optimize``) the greedy surfacings, redistributed."""
    config = first.config
    if optimize and config.optimizer.method == "anneal":
        result = optimize_plan(first, progress=progress)
        the_plan, final = result.plan, result.certainty
        optimizer: dict[str, Any] = {"method": "anneal", **result.summary()}
    else:
        greedy = greedy_surfacings(first)
        moved, before, after = redistribute_surfacings(first, greedy)
        the_plan = first.with_surfacings(moved)
        final = certainty_map(
            prepare(the_plan.timeline(), the_plan.area_xy, config, angle_deg=first.pattern.angle_deg), config
        )
        optimizer = {
            "method": "none",
            "objective": None,
            "mean_sigma_m": {"greedy": round(before, 4), "redistributed": round(after, 4)},
        }
    return the_plan, final, optimizer


def _check_block(findings: tuple[Finding, ...], config: MissionConfig) -> dict[str, Any]:
    """report.json's ``check``: the vehicle's rules on the planned mission."""
    return {
        "vehicle": config.vehicle.profile,
        "errors": sum(f.severity == "error" for f in findings),
        "warnings": sum(f.severity == "warning" for f in findings),
        "findings": [f.as_dict() for f in findings],
    }


def _shortfall(cmap: CertaintyMap, config: MissionConfig, feasible: bool, optimizer: dict[str, Any]) -> str:
    """What the plan misses of its requirement, in words ('' when it meets it), and whether the
    search's budget stopped it first."""
    req = config.requirements
    parts = []
    if cmap.min_ratio > req.max_min_ratio:
        parts.append(
            f"{cmap.min_ratio:.3%} of the cells have P(Z >= Dmin) < C = {req.certainty} "
            f"(allowed {req.max_min_ratio:.3%}; mean {cmap.mean:.3%})"
        )
        if cmap.uncovered_ratio >= UNSEEN_SHARE * req.max_min_ratio:
            # found by an audit: a star's spike tips, which no transect reaches, took 0.23 % of the
            # 0.25 % allowed, and the warning only asked for a longer search
            parts.append(
                f"{cmap.uncovered_ratio:.3%} of the cells are seen by no sonar leg even without "
                f"navigation error (report.json's certainty.uncovered_ratio: {unseen_causes(config)}), "
                "which no search of these transects can change: see certainty.png"
            )
        parts.extend(_spent(optimizer, config.optimizer.iterations))
    if not feasible:
        parts.append(
            "the mission exceeds the vehicle's time or energy budget or its item limit (max_mission_items)"
        )
    return "; ".join(parts)


def unseen_causes(config: MissionConfig) -> str:
    """Why cells are seen by no sonar leg at zero error, in words: the sonar's hit set at D_min
    when its nadir gap leaves less of it across a transect than the lines' spacing (found by an
    audit: a 29 m gap against l(r) >= D_min out to 30 m saw 2 m in 45, 95.5 % of a rectangle
    unseen, and the warning blamed acute corners), else the area's shape."""
    shape = "acute corners, narrow notches or the sides of no-go zones the transects end short of"
    gap = config.sensor.nadir_gap_m
    intervals = EvaluationSetting.from_config(config).intervals
    seen = sum(hi - lo for lo, hi in intervals)
    if gap <= 0.0 and seen < config.survey.spacing_m:  # found by an audit: blamed on the shape
        reach = max((max(abs(lo), abs(hi)) for lo, hi in intervals), default=0.0)
        return (
            f"the sonar sees at Dmin only {seen:.1f} m across each transect ({reach:.1f} m to each side, "
            f"where l(r) >= Dmin), less than the lines' spacing_m = {config.survey.spacing_m:g}; or {shape}"
        )
    if gap > 0.0 and seen < config.survey.spacing_m:
        sides = ", ".join(f"{abs(lo):.1f} to {abs(hi):.1f} m" for lo, hi in intervals if lo >= 0.0)
        if not sides:  # found by an audit: "( to each side"
            return (
                f"the sonar sees nothing at Dmin across a transect ([sensor] nadir_gap_m = {gap:g} hides "
                "all of the range where l(r) >= Dmin); "
                f"or {shape}"
            )
        return (
            f"the sonar sees at Dmin only {seen:.1f} m across each transect ({sides} to each side, with "
            f"[sensor] nadir_gap_m = {gap:g}), less than the lines' spacing_m = {config.survey.spacing_m:g}; "
            f"or {shape}"
        )
    return shape


#: A plan that falls short says how many cells no sonar leg sees when they are at least this share
#: of the cells allowed below C.
UNSEEN_SHARE = 0.5


def _spent(optimizer: dict[str, Any], iterations: int) -> list[str]:
    """That the search's budget ran out before a plan met the requirement, in words (a search
    that ran out may have missed a plan that meets it: on a 6.5 km x 500 m box, 4 pairs of
    146-153 lines took the 12,000 steps and none finished its scan)."""
    stopped = optimizer.get("stopped_by")
    if stopped == "work_budget":
        return ["the search spent its work budget ([optimizer] max_cell_evaluations) before a plan met it"]
    if optimizer.get("objective") == "time" and stopped == "iterations":
        return [
            f"the search spent its whole step budget ({optimizer['iterations']:,} steps; the budget is "
            f"[optimizer] iterations = {iterations:,} for each of at most {PAIR_BUDGETS} pairs of line and "
            "surfacing counts) before a plan met it; a larger iterations may find one"
        ]
    return []


#: The files a plan writes (:func:`survey_files`).
SURVEY_FILES = (
    "mission.waypoints",
    "mission.plan",
    "mission.geojson",
    "mission.kml",
    "report.json",
    "certainty.png",
    "sigma.png",
)


def survey_files(survey: Survey) -> dict[str, str | bytes]:
    """The contents of the mission files (the geofence and rally point are in the ``.plan`` and
    ``.geojson``; a ``.waypoints`` file holds one mission type), the KML, report.json,
    certainty.png and sigma.png."""
    config = survey.plan.config
    t, sigma = sigma_profile(survey.timeline, navigation_model(config.navigation))
    mission_only = dataclasses.replace(survey.mission, fence=(), rally=())  # WPL: one type a file
    sonar = sonar_legs(survey.timeline, config.optimizer.sonar_legs, payload=config.payload)
    files: dict[str, str | bytes] = {
        "mission.waypoints": formats.waypoints_text(mission_only),
        "mission.plan": formats.plan_text(survey.mission, cruise_speed_mps=config.vehicle.speed_mps),
        "mission.geojson": report.dumps(report.plan_geojson(survey.plan, survey.mission, survey.timeline)),
        "mission.kml": mission_kml(
            survey.mission, survey.timeline, survey.plan.projection, sonar=sonar, area=survey.plan.area
        ),
        "report.json": report.dumps(survey.report),
        "certainty.png": certainty_png(survey.certainty),
        "sigma.png": sigma_png(
            t, sigma, survey.timeline.fix_time_s, max_sigma_m=config.navigation.max_sigma_m
        ),
    }
    return files


def write_survey(survey: Survey, out_dir: Path, *, done: Callable[[], None] | None = None) -> None:
    """Write :data:`SURVEY_FILES` into ``out_dir``, all of them or none
    (:func:`auvmission.outputs.write_files`, which calls ``done`` once they are in place).

    Raises
    ------
    InputError
        When ``survey`` is not a :class:`Survey`.
    OutputError
        When a file cannot be written (nothing is left behind).
    """
    instance_of(survey, "survey", Survey, "a Survey (plan one with plan_survey)")
    write_files(out_dir, survey_files(survey), done=done)
