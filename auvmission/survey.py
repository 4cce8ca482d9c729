"""The whole planning job: area and mission file in, plan, mission items, certainty and report out.

This is what ``auvmission plan`` runs; it writes nothing (see :func:`write_survey`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auvmission import formats, report
from auvmission.area import Area
from auvmission.certainty import CertaintyMap, certainty_map, prepare
from auvmission.config import MissionConfig
from auvmission.items import Mission
from auvmission.navigation import navigation_model
from auvmission.pictures import certainty_png, sigma_png
from auvmission.plan import Plan, initial_plan
from auvmission.surfacing import greedy_surfacings
from auvmission.timeline import Timeline, sigma_profile


@dataclass(frozen=True)
class Survey:
    """A planned survey: the plan before surfacings, the final plan and their evaluations."""

    first: Plan
    plan: Plan
    mission: Mission
    timeline: Timeline
    initial: CertaintyMap
    certainty: CertaintyMap
    report: dict[str, Any]


def plan_survey(area: Area, config: MissionConfig) -> Survey:
    """The uniform lawnmower with greedy surfacings, evaluated before and after them."""
    first = initial_plan(area, config)
    the_plan = first.with_surfacings(greedy_surfacings(first))
    mission = the_plan.mission()
    timeline = the_plan.timeline()
    initial = certainty_map(prepare(first.timeline(), first.area_xy, config), config)
    final = certainty_map(prepare(timeline, the_plan.area_xy, config), config)
    summary = report.plan_report(
        the_plan, mission, timeline, initial=initial.to_dict(), certainty=final.to_dict()
    )
    return Survey(first, the_plan, mission, timeline, initial, final, summary)


def write_survey(survey: Survey, out_dir: Path) -> None:
    """Write the mission files, report.json, certainty.png and sigma.png (each atomically)."""
    config = survey.plan.config
    files = {
        "mission.waypoints": formats.waypoints_text(survey.mission),
        "mission.plan": formats.plan_text(survey.mission, cruise_speed_mps=config.vehicle.speed_mps),
        "mission.geojson": report.dumps(report.plan_geojson(survey.plan, survey.mission, survey.timeline)),
        "report.json": report.dumps(survey.report),
    }
    for name, text in files.items():
        formats.atomic_write_text(out_dir / name, text)
    certainty_png(out_dir / "certainty.png", survey.certainty)
    t, sigma = sigma_profile(survey.timeline, navigation_model(config.navigation))
    sigma_png(
        out_dir / "sigma.png",
        t,
        sigma,
        survey.timeline.fix_time_s,
        max_sigma_m=config.navigation.max_sigma_m,
    )
