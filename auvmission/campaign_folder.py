"""A campaign folder read back: ``campaign.json``, the area and mission file it keeps, and the
sorties' mission files flown one after another (what ``info``, ``evaluate`` and ``replay`` of a
campaign folder read). Light on purpose: ``info DIR`` does not load the planner.
"""

from __future__ import annotations

import itertools
import math
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from auvmission.area import Area, kept_clear, parse_area_geometry
from auvmission.config import MissionConfig, VehicleConfig
from auvmission.config_file import config_from_dict
from auvmission.errors import AuvMissionWarning, InputError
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
    "schedule_mismatches",
    "sortie_budget_problems",
    "sortie_problems",
    "transit_wh",
    "warn_schedule_mismatches",
    "warn_unseen_sorties",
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
    count = data.get("sorties")
    if isinstance(count, int) and not isinstance(count, bool) and count != len(names):
        raise InputError(  # found by an audit: a row deleted was read as a smaller campaign, unsaid
            f"{where} says {count} sorties, but its vehicles list {len(names)}: it does not describe "
            "the campaign it was written with"
        )
    listed = set(names)
    on_disk = (p.name for p in folder.glob("sortie-*") if re.fullmatch(r"sortie-\d+", p.name))
    unlisted = sorted(name for name in on_disk if name not in listed)
    if unlisted:  # found by an audit: another campaign's campaign.json over these sortie folders
        raise InputError(
            f"{folder} holds {unlisted[0]}, which {CAMPAIGN_FILE} does not list: the folder is not "
            "the campaign its campaign.json describes"
        )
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
    measured = {
        p.parent.name: (len(m), t.duration_s)
        for p, m, t in zip(folder.sortie_paths, missions, timelines, strict=True)
    }
    warn_schedule_mismatches(folder, measured)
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
    warn_unseen_sorties(folder, evaluation.looks.leg, timeline)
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


def warn_unseen_sorties(folder: CampaignFolder, look_legs: Any, timeline: Timeline) -> None:
    """Warn of each sortie whose legs look at none of the area's cells while others do (found
    by an audit: another area's sortie among them was mapped without a word; the folder's own
    warning comes only when no sortie sees the area). ``look_legs``: the timeline segment of
    each look of the folder's map."""
    import numpy as np

    if not len(look_legs) or not timeline.seq_starts:
        return
    seen = {timeline.item_of(int(seq))[0] for seq in np.unique(timeline.seq[np.unique(look_legs)])}
    for k, path in enumerate(folder.sortie_paths):
        if k not in seen:
            warnings.warn(
                f"{path}: its sonar legs look at none of the area's cells: is it this campaign's sortie?",
                AuvMissionWarning,
                stacklevel=2,
            )


def _number(value: Any) -> float | None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    return float(value) if ok else None


def schedule_mismatches(folder: CampaignFolder, measured: dict[str, tuple[int, float]]) -> list[str]:
    """Where campaign.json's schedule is not the sortie files' (``measured``: each sortie's items
    and mission time as its file reads), in words: a sortie whose file holds other items or
    flies another time than its row says (found by an audit: a file edited, or another
    campaign's, was summed while `info` repeated the schedule's figures for it), and a vehicle
    whose next sortie starts before the one before it ends, with its file's time, its transits
    and the turnaround (a start edited, or a file that flies longer). Empty when they agree."""
    found: list[str] = []
    schedule = folder.summary.get("schedule")
    turnaround = _number(schedule.get("turnaround_s")) if isinstance(schedule, dict) else None
    for number, vehicle in enumerate(folder.summary.get("vehicles", []), start=1):
        rows = (
            [r for r in vehicle.get("sorties", []) if isinstance(r, dict)]
            if isinstance(vehicle, dict)
            else []
        )
        ends: list[tuple[float, float, str]] = []  # (start, end, name)
        for row in rows:
            name = str(row.get("sortie"))
            if name not in measured:
                continue
            items, mission_s = measured[name]
            row_items, row_s = row.get("items"), _number(row.get("mission_s"))
            if (isinstance(row_items, int) and row_items != items) or (
                row_s is not None and abs(row_s - mission_s) > max(1.0, 1e-4 * row_s)
            ):
                found.append(
                    f"{name}'s mission.waypoints holds {items} items and flies {mission_s:,.1f} s, where "
                    f"campaign.json's schedule has {row_items} items and {row_s or 0.0:,.1f} s: it is not "
                    "the mission that was scheduled"
                )
            start = _number(row.get("start_s"))
            out, back = _number(row.get("transit_out_s")), _number(row.get("transit_back_s"))
            transits = [t for t in (out, back) if t is not None]
            if start is not None and all(0.0 <= t <= MAX_TRANSIT_S for t in transits):
                # (a transit that is no time is refused by the budget check, in its words)
                ends.append((start, start + sum(transits) + mission_s, name))
        ends.sort()
        for (_, end, name), (start, _, after) in itertools.pairwise(ends):
            ready = end + (turnaround or 0.0)
            if start + 1e-3 < ready:
                found.append(
                    f"vehicle {number} starts {after} at {start:,.1f} s, before {name}, flown before "
                    f"it, is done ({ready:,.1f} s with its file's time, its transits and the turnaround)"
                )
    return found


def warn_schedule_mismatches(folder: CampaignFolder, measured: dict[str, tuple[int, float]]) -> None:
    """:func:`schedule_mismatches` as warnings (the figures given are the files')."""
    for said in schedule_mismatches(folder, measured):
        warnings.warn(f"{folder.path}: {said}", AuvMissionWarning, stacklevel=2)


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
