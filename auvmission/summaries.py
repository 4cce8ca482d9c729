"""What any flown mission amounts to, as typed results: its length, time, energy and fixes, and
its budgets against the vehicle's (less the reserve).

:func:`summarize_mission` gives a :class:`MissionSummary` and :func:`feasibility_of` a
:class:`Feasibility`; their ``to_dict`` is what report.json, ``info --json`` and the baselines
write (numbers rounded to the millimetre, millisecond and milliwatt-hour, as they always were).
The command line prints them from the fields. Tests: ``tests/test_summaries.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from auvmission.config import MissionConfig
from auvmission.items import Mission
from auvmission.timeline import Timeline

__all__ = ["Feasibility", "MissionSummary", "feasibility_of", "summarize_mission"]


@dataclass(frozen=True, slots=True)
class Feasibility:
    """A mission's time and energy (and item count) against the vehicle's budgets.

    ``max_mission_items`` and ``items_ok`` are None when the items were not counted.
    """

    endurance_s: float
    battery_wh: float
    reserve_fraction: float
    usable_endurance_s: float
    usable_battery_wh: float
    time_ok: bool
    energy_ok: bool
    max_mission_items: int | None
    items_ok: bool | None
    feasible: bool

    def to_dict(self) -> dict[str, Any]:
        """The ``feasibility`` block of report.json (the item keys only when items were counted)."""
        out: dict[str, Any] = {
            "endurance_s": self.endurance_s,
            "battery_wh": self.battery_wh,
            "reserve_fraction": self.reserve_fraction,
            "usable_endurance_s": self.usable_endurance_s,
            "usable_battery_wh": self.usable_battery_wh,
            "time_ok": self.time_ok,
            "energy_ok": self.energy_ok,
        }
        if self.max_mission_items is not None:
            out["max_mission_items"] = self.max_mission_items
            out["items_ok"] = self.items_ok
        out["feasible"] = self.feasible
        return out


@dataclass(frozen=True, slots=True)
class MissionSummary:
    """Length, time, energy, fixes and budgets of a flown mission (home counted in ``items``);
    ``unsupported`` lists ``(seq, why)`` of the items the timeline could not fly."""

    items: int
    length_m: float
    duration_s: float
    energy_wh: float
    fixes: int
    max_time_between_fixes_s: float
    unsupported: tuple[tuple[int, str], ...]
    feasibility: Feasibility
    #: ``(seq, note)`` of the DO commands after a loop that also run as its last pass starts
    run_early: tuple[tuple[int, str], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The mission's block of report.json and ``info --json``."""
        return {
            "items": self.items,
            "length_m": self.length_m,
            "duration_s": self.duration_s,
            "energy_wh": self.energy_wh,
            "fixes": self.fixes,
            "max_time_between_fixes_s": self.max_time_between_fixes_s,
            "unsupported_items": [{"seq": s, "why": w} for s, w in self.unsupported],
            "runs_early": [{"seq": s, "why": w} for s, w in self.run_early],
            "feasibility": self.feasibility.to_dict(),
        }


def feasibility_of(
    timeline: Timeline | None, config: MissionConfig, *, items: int | None = None
) -> Feasibility:
    """The mission's time and energy against the vehicle's budgets less the reserve
    (``reserve_fraction``), and (given ``items``, home included) its item count against
    ``max_mission_items`` (0: no limit); ``timeline`` None for a mission with nothing to fly
    (no time, no energy)."""
    vehicle = config.vehicle
    energy = timeline.energy_wh(vehicle) if timeline is not None else 0.0
    duration = timeline.duration_s if timeline is not None else 0.0
    time_ok = duration <= vehicle.usable_endurance_s
    energy_ok = energy <= vehicle.usable_battery_wh
    limit = vehicle.max_mission_items
    items_ok = None if items is None else (not limit or items <= limit)
    return Feasibility(
        endurance_s=vehicle.endurance_s,
        battery_wh=vehicle.battery_wh,
        reserve_fraction=vehicle.reserve_fraction,
        usable_endurance_s=round(vehicle.usable_endurance_s, 3),
        usable_battery_wh=round(vehicle.usable_battery_wh, 3),
        time_ok=time_ok,
        energy_ok=energy_ok,
        max_mission_items=None if items is None else vehicle.max_mission_items,
        items_ok=items_ok,
        feasible=time_ok and energy_ok and items_ok is not False,
    )


def summarize_mission(mission: Mission, timeline: Timeline, config: MissionConfig) -> MissionSummary:
    """Length, time, energy and budgets of any mission flown as ``timeline``."""
    return MissionSummary(
        items=len(mission),
        length_m=round(timeline.length_m, 3),
        duration_s=round(timeline.duration_s, 3),
        energy_wh=round(timeline.energy_wh(config.vehicle), 3),
        fixes=timeline.fixes,
        max_time_between_fixes_s=round(timeline.max_time_between_fixes_s(), 3),
        unsupported=tuple(timeline.unsupported),
        feasibility=feasibility_of(timeline, config, items=len(mission)),
        run_early=tuple(timeline.run_early),
    )
