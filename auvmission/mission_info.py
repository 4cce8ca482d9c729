"""What ``auvmission info`` says of a mission file or a campaign folder, as typed results.

:func:`describe_mission` flies any mission (ours or anyone's) and gives a :class:`MissionInfo`:
home, the commands and how often each occurs, fence and rally counts, the depths and the
mission's :class:`~auvmission.summaries.MissionSummary`. :func:`describe_campaign` does it for
every sortie of a campaign folder and adds the totals (:class:`CampaignInfo`). Their
``to_dict`` is ``info --json``. Tests: ``tests/test_mission_info.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from auvmission.config import MissionConfig
from auvmission.items import Mission, command_name
from auvmission.summaries import Feasibility, MissionSummary, feasibility_of, summarize_mission
from auvmission.timeline import FlownMission, fly_mission
from auvmission.timeline_queries import flown_path

if TYPE_CHECKING:
    from auvmission.campaign_folder import CampaignFolder

__all__ = ["CampaignInfo", "MissionInfo", "SortieInfo", "describe_campaign", "describe_mission"]


@dataclass(frozen=True, slots=True)
class MissionInfo:
    """A mission file at a glance. ``summary`` is None for a mission with nothing to fly (header
    only, home only, a fence or rally points): its length, time and energy are then 0."""

    home_lat_deg: float
    home_lon_deg: float
    home_alt_m: float
    home_set: bool
    commands: tuple[tuple[str, int], ...]  # (command name, count), in first-seen order
    fence_items: int
    rally_points: int
    items: int  # home included (0 for an empty file)
    depth_min_m: float | None  # None: no item below the surface
    depth_max_m: float | None
    summary: MissionSummary | None
    #: The budgets (with no time and no energy when there is nothing to fly).
    feasibility: Feasibility

    @property
    def length_m(self) -> float:
        """Horizontal length flown, m."""
        return self.summary.length_m if self.summary else 0.0

    @property
    def duration_s(self) -> float:
        """Time flown, s."""
        return self.summary.duration_s if self.summary else 0.0

    @property
    def energy_wh(self) -> float:
        """Energy used, Wh."""
        return self.summary.energy_wh if self.summary else 0.0

    @property
    def fixes(self) -> int:
        """GPS fixes after the first."""
        return self.summary.fixes if self.summary else 0

    @property
    def unsupported(self) -> tuple[tuple[int, str], ...]:
        """``(seq, why)`` of the items the timeline could not fly."""
        return self.summary.unsupported if self.summary else ()

    @property
    def notes(self) -> tuple[tuple[int, str], ...]:
        """``(seq, note)`` of the items the timeline flies otherwise than written, or whose flight
        it says (a DO command run early by a loop), in item order."""
        return tuple(sorted((*self.unsupported, *self.summary.run_early))) if self.summary else ()

    def to_dict(self) -> dict[str, Any]:
        """``info --json`` of a mission file (without its ``file``)."""
        base = {
            "home": {
                "lat": self.home_lat_deg,
                "lon": self.home_lon_deg,
                "alt_m": self.home_alt_m,
                "set": self.home_set,
            },
            "commands": dict(self.commands),
            "fence_items": self.fence_items,
            "rally_points": self.rally_points,
        }
        depth = {"min": self.depth_min_m, "max": self.depth_max_m}
        if self.summary is None:
            return {
                **base,
                "items": self.items,
                "depth_m": depth,
                "length_m": 0.0,
                "duration_s": 0.0,
                "energy_wh": 0.0,
                "fixes": 0,
                "max_time_between_fixes_s": 0.0,
                "unsupported_items": [],
                "runs_early": [],
                "feasibility": self.feasibility.to_dict(),
            }
        return {**base, "depth_m": depth, **self.summary.to_dict()}


def _followed_depths(flown: FlownMission, config: MissionConfig) -> NDArray[np.float64]:
    """The depths the vehicle passes through on the legs that follow the seabed from one
    terrain-frame item to another, sampled along them: between their waypoints it goes as deep
    and as shallow as the seabed makes it (found by an audit: `info` gave the waypoints' depths
    only, 15.6 m at the least over a shoal the legs rose to the surface above)."""
    timeline = flown.timeline
    if timeline is None or timeline.terrain_alt_m is None or not config.survey.bathymetry:
        return np.empty(0)
    from auvmission.bathymetry import path_depth_samples, read_bathymetry

    bathymetry = read_bathymetry(config.survey.bathymetry, crs=config.survey.bathymetry_crs)
    path, depths, altitudes = flown_path(timeline)
    if altitudes is None:
        return np.empty(0)
    _, leg, _, depth = path_depth_samples(
        path, depths, bathymetry, flown.projection.crs, altitudes_m=altitudes
    )
    start = np.append(True, leg[1:] != leg[:-1])  # a leg's start is where the leg before it ended
    # between two terrain-frame items: a leg from the surface or a depth item converges on its
    # altitude as it goes, through every depth between (the descent, not a depth it works at)
    between = np.isfinite(altitudes[leg]) & np.isfinite(altitudes[leg + 1])
    follows = between & timeline.moving[leg] & ~start & np.isfinite(depth)
    return depth[follows]


def describe_mission(mission: Mission, config: MissionConfig) -> MissionInfo:
    """Fly ``mission`` with the mission file's vehicle and say what it holds and amounts to."""
    home = mission.home
    commands: dict[str, int] = {}
    for item in mission.items:
        name = command_name(item.command)
        commands[name] = commands.get(name, 0) + 1
    flown = fly_mission(mission, config)
    located = [seq for seq, it in enumerate(mission.all_items) if seq > 0 and it.has_position]
    depth_min = depth_max = None
    summary = None
    if located and flown.timeline is not None:
        # the depths the vehicle goes to: where it is as it reaches each positional item it flies
        # (not one ArduSub skips; found by an audit: an item's commanded depth was given, and one
        # at altitude 0, which keeps the depth or the height above the seabed, read as the surface
        # or the seabed)
        seqs = flown.timeline.seq
        reached = np.append(seqs[1:] != seqs[:-1], True) & np.isin(seqs, located)
        depths = flown.timeline.depth1_m[reached]
        below = np.concatenate([depths[depths > 0], _followed_depths(flown, config)])
        if len(below):
            depth_min, depth_max = float(below.min()), float(below.max())
        summary = summarize_mission(mission, flown.timeline, config)
    count = summary.items if summary else (len(mission) if mission.home_set or mission.items else 0)
    return MissionInfo(
        home_lat_deg=home.lat_deg,
        home_lon_deg=home.lon_deg,
        home_alt_m=home.alt_m,
        home_set=mission.home_set,
        commands=tuple(commands.items()),
        fence_items=len(mission.fence),
        rally_points=len(mission.rally),
        items=count,
        depth_min_m=depth_min,
        depth_max_m=depth_max,
        summary=summary,
        feasibility=summary.feasibility if summary else feasibility_of(None, config, items=count),
    )


@dataclass(frozen=True, slots=True)
class SortieInfo:
    """One sortie of a campaign folder: its folder's name, its mission file and what it holds."""

    name: str
    path: Path
    info: MissionInfo

    def to_dict(self) -> dict[str, Any]:
        """One row of ``missions`` in ``info --json`` of a campaign folder."""
        return {"sortie": self.name, "file": str(self.path), **self.info.to_dict()}


@dataclass(frozen=True, slots=True)
class CampaignInfo:
    """A campaign folder at a glance: every sortie and the totals. ``campaign_s`` (the schedule's
    length) and ``vehicles`` (its rows) are campaign.json's, as written. Each sortie's own figures
    leave its transits out; ``budget_problems`` says, in words, which sorties do not fit the
    vehicle with the transits campaign.json gives (``replay DIR`` checks the same)."""

    path: Path
    sorties: tuple[SortieInfo, ...]
    campaign_s: Any
    vehicles: Any
    budget_problems: tuple[str, ...] = ()

    @property
    def items(self) -> int:
        """Items of every sortie (each counting its home)."""
        return sum(s.info.items for s in self.sorties)

    @property
    def length_m(self) -> float:
        """Length of every sortie, m (rounded to the millimetre)."""
        return round(sum(s.info.length_m for s in self.sorties), 3)

    @property
    def duration_s(self) -> float:
        """Time of every sortie, s (transits and turnarounds left out)."""
        return round(sum(s.info.duration_s for s in self.sorties), 3)

    @property
    def energy_wh(self) -> float:
        """Energy of every sortie, Wh."""
        return round(sum(s.info.energy_wh for s in self.sorties), 3)

    @property
    def fixes(self) -> int:
        """GPS fixes of every sortie."""
        return sum(s.info.fixes for s in self.sorties)

    def to_dict(self) -> dict[str, Any]:
        """``info --json`` of a campaign folder."""
        return {
            "campaign": str(self.path),
            "sorties": len(self.sorties),
            "campaign_s": self.campaign_s,
            "vehicles": self.vehicles,
            "items": self.items,
            "length_m": self.length_m,
            "duration_s": self.duration_s,
            "energy_wh": self.energy_wh,
            "fixes": self.fixes,
            "budget_problems": list(self.budget_problems),
            "missions": [s.to_dict() for s in self.sorties],
        }


def describe_campaign(folder: CampaignFolder) -> CampaignInfo:
    """:func:`describe_mission` of every sortie of a campaign folder, with the folder's mission
    file, and campaign.json's schedule."""
    from auvmission.formats import read_mission

    sorties = tuple(
        SortieInfo(path.parent.name, path, describe_mission(read_mission(path), folder.config))
        for path in folder.sortie_paths
    )
    plan = folder.summary
    return CampaignInfo(folder.path, sorties, plan.get("campaign_s"), plan.get("vehicles"))
