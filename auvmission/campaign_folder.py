"""A campaign folder read back: ``campaign.json``, the area and mission file it keeps, and the
sorties' mission files flown one after another (what ``info``, ``evaluate`` and ``replay`` of a
campaign folder read). Light on purpose: ``info DIR`` does not load the planner.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from auvmission.area import Area, kept_clear, parse_area_geometry
from auvmission.config import MissionConfig, VehicleConfig
from auvmission.config_file import config_from_dict
from auvmission.errors import InputError
from auvmission.format_fields import json_float_or_none
from auvmission.projection import Projection
from auvmission.timeline import Timeline, combine_timelines

if TYPE_CHECKING:
    from auvmission.certainty import CertaintyMap

__all__ = [
    "CAMPAIGN_FILE",
    "MAX_TRANSIT_S",
    "CampaignFolder",
    "evaluate_folder",
    "folder_timeline",
    "is_campaign_dir",
    "read_campaign",
    "sortie_budget_problems",
    "sortie_problems",
    "transit_wh",
]

#: The campaign's summary in its folder; its presence makes a folder a campaign folder.
CAMPAIGN_FILE = "campaign.json"

Progress = Callable[[int, int], None]


def is_campaign_dir(path: str | Path) -> bool:
    """Whether ``path`` is a folder holding a campaign.json."""
    path = Path(path)
    return path.is_dir() and (path / CAMPAIGN_FILE).is_file()


@dataclass(frozen=True)
class CampaignFolder:
    """A campaign folder as read back: its summary, area, mission file and sortie files."""

    path: Path
    summary: dict[str, Any]
    area: Area
    config: MissionConfig
    sortie_paths: tuple[Path, ...]


def read_campaign(path: str | Path, *, config: MissionConfig | None = None) -> CampaignFolder:
    """Read a campaign folder written by ``auvmission plan``: campaign.json names the sorties
    (each ``sortie-NN/mission.waypoints``), the area and the mission file it was planned with
    (used unless ``config`` is given).

    Raises
    ------
    InputError
        When campaign.json is missing, not a campaign's, or names a sortie file that is missing.
    """
    from auvmission.inputs import load_json, read_text

    folder = Path(path)
    text = read_text(folder / CAMPAIGN_FILE, what="campaign file")
    data = load_json(text, source=str(folder / CAMPAIGN_FILE))
    where = f"{folder / CAMPAIGN_FILE}"
    if not isinstance(data, dict) or not isinstance(data.get("vehicles"), list) or "area" not in data:
        raise InputError(f"{where} is not an auvmission campaign file (no vehicles and area)")
    try:
        names = sorted(
            str(row["sortie"])
            for v in data["vehicles"]
            for row in v["sorties"]  # type: ignore[index]
        )
    except (KeyError, TypeError):
        raise InputError(f"{where}: every vehicle needs a list of sorties with a 'sortie' name") from None
    if not names:  # found by an audit: "vehicles": [] reached the last-resort handler
        raise InputError(f"{where} names no sortie: it is not a campaign that can be flown")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:  # found by an audit: a sortie listed twice was counted and mapped twice
        raise InputError(f"{where} names sortie {twice[0]} more than once")
    paths = []
    for name in names:
        if not name or "/" in name or name.startswith("."):
            raise InputError(f"{where}: sortie name {name!r} is not a folder name")
        mission = folder / name / "mission.waypoints"
        if not mission.is_file():
            raise InputError(f"{where} names {name}, but {mission} is missing")
        paths.append(mission)
    if not isinstance(data["area"], dict):
        raise InputError(f"{where}: 'area' must be a GeoJSON geometry")
    area = parse_area_geometry(data["area"], source=where)
    if config is None:
        stored = data.get("config")
        if not isinstance(stored, dict):
            raise InputError(f"{where} holds no mission file ('config'): give --config")
        # keys left at None (no launch point) are absent from a mission file
        config = config_from_dict(
            {
                name: {k: v for k, v in table.items() if v is not None} if isinstance(table, dict) else table
                for name, table in stored.items()
            }
        )
    return CampaignFolder(folder, data, area, config, tuple(paths))


def folder_timeline(folder: CampaignFolder) -> tuple[Timeline, Projection, list[Any]]:
    """The sorties' mission files flown one after another (as ``info`` and ``evaluate`` read any
    mission file), in the campaign's CRS, each starting as the one before ends (no gap: the
    replay's time, energy and longest time between fixes are the sorties' own; with a second
    between them each sortie added one); also each sortie's mission."""
    from auvmission.formats import read_mission
    from auvmission.timeline import build_timeline, seabed_for

    crs = str(folder.summary.get("crs") or folder.config.survey.crs or "")
    projection = Projection.for_area(folder.area, crs=crs or None)
    seabed = seabed_for(folder.config.survey, projection.crs)
    missions = [read_mission(p) for p in folder.sortie_paths]
    timelines = [build_timeline(m, projection, folder.config.vehicle, seabed=seabed) for m in missions]
    return combine_timelines(timelines, gap_s=0.0), projection, missions


def evaluate_folder(
    folder: CampaignFolder,
    *,
    observations: str | None = None,
    sonar_mode: str | None = None,
    samples: int | None = None,
    progress: Progress | None = None,
) -> tuple[CertaintyMap, Projection, Timeline]:
    """The whole area's certainty map of a campaign folder's sortie files, flown independently
    (as :func:`auvmission.certainty.evaluate_mission` for one mission file)."""
    from auvmission.certainty import certainty_map, prepare, warn_if_unseen

    timeline, projection, missions = folder_timeline(folder)
    given = folder.summary.get("angle_deg")
    angle = json_float_or_none(given)
    number = isinstance(given, int | float) and not isinstance(given, bool)
    if number and not (angle is not None and math.isfinite(angle) and abs(angle) <= 360.0):
        # found by an audit: 1e400, or a 401-digit integer, reached the last-resort handler
        raise InputError(
            f"{folder.path / CAMPAIGN_FILE}: angle_deg = {given!s:.40} is no "
            "transect heading (degrees, -360 to 360)"
        )
    area_xy, _ = kept_clear(projection.project(folder.area), folder.config.survey.no_go_margin_m)
    evaluation = prepare(timeline, area_xy, folder.config, sonar_mode=sonar_mode, angle_deg=angle)
    # found by an audit: a folder evaluated over another area said nothing (a mission file did)
    warn_if_unseen(evaluation, folder.area, area_xy, timeline, missions)
    cmap = certainty_map(
        evaluation, folder.config, observations=observations, samples=samples, progress=progress
    )
    return cmap, projection, timeline


def transit_wh(vehicle: VehicleConfig, transit_s: float) -> float:
    """Energy of a transit: hotel and propulsion power over its time."""
    return (vehicle.hotel_power_w + vehicle.propulsion_power_w) * transit_s / 3600.0


def sortie_problems(vehicle: VehicleConfig, duration_s: float, energy_wh: float, items: int) -> list[str]:
    """What keeps a sortie (transits included) from fitting the vehicle, in words: the usable
    endurance and battery (less ``reserve_fraction``) and ``max_mission_items`` (0: no limit)."""
    problems = []
    if duration_s > vehicle.usable_endurance_s:
        problems.append(
            f"takes {duration_s:.0f} s, past the usable endurance {vehicle.usable_endurance_s:.0f} s"
        )
    if energy_wh > vehicle.usable_battery_wh:
        problems.append(
            f"needs {energy_wh:.0f} Wh, past the usable battery {vehicle.usable_battery_wh:.0f} Wh"
        )
    if vehicle.max_mission_items and items > vehicle.max_mission_items:
        problems.append(f"has {items} items, past max_mission_items = {vehicle.max_mission_items}")
    return problems


#: Most seconds a transit campaign.json gives may be (a transit of more than a year is no
#: transit: a damaged file).
MAX_TRANSIT_S = 3.2e7


def _transit_s(row: dict[str, Any], key: str, name: str) -> float:
    """A sortie's transit time from campaign.json (0 when not given), refused unless it is a
    number of seconds from 0 to :data:`MAX_TRANSIT_S` (found by an audit: -1e9 or true said
    every sortie fits, 1e308 said "takes inf s")."""
    value = row.get(key, 0.0)
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 <= value <= MAX_TRANSIT_S:
        raise InputError(
            f"campaign.json: sortie {name[:40]!r}'s {key} = {str(value)[:40]} must be a number of seconds "
            f"from 0 to {MAX_TRANSIT_S:g}"
        )
    return float(value)


def sortie_budget_problems(folder: CampaignFolder) -> list[str]:
    """Each sortie file's time, energy and items against one sortie's limits (the usable
    endurance and battery, ``max_mission_items``), with the transits campaign.json gives, in
    words (empty when every sortie fits)."""
    from auvmission.formats import read_mission
    from auvmission.timeline import build_timeline, seabed_for

    config = folder.config
    vehicle = config.vehicle
    crs = str(folder.summary.get("crs") or config.survey.crs or "")
    projection = Projection.for_area(folder.area, crs=crs or None)
    seabed = seabed_for(config.survey, projection.crs)
    transits: dict[str, float] = {}
    for v in folder.summary.get("vehicles", []):
        for row in v.get("sorties", []) if isinstance(v, dict) else []:
            if isinstance(row, dict):
                name = str(row.get("sortie"))
                transits[name] = sum(
                    _transit_s(row, key, name) for key in ("transit_out_s", "transit_back_s")
                )
    problems: list[str] = []
    for path in folder.sortie_paths:
        name = path.parent.name
        mission = read_mission(path)
        try:
            timeline = build_timeline(mission, projection, vehicle, seabed=seabed)
        except InputError as exc:  # found by an audit: "the mission moves nowhere", naming no sortie
            raise InputError(f"{path}: {exc}") from None
        transit = transits.get(name, 0.0)
        duration = timeline.duration_s + transit
        energy = timeline.energy_wh(vehicle) + transit_wh(vehicle, transit)
        problems.extend(
            f"{name} {p} (transits included)"
            for p in sortie_problems(vehicle, duration, energy, len(mission))
        )
    return problems
