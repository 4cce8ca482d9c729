"""auvmission.summaries: a flown mission's summary and budgets, typed, and the dictionaries
report.json has always held."""

from __future__ import annotations

from pathlib import Path

import pytest

from auvmission.config import MissionConfig
from auvmission.formats import read_mission
from auvmission.summaries import feasibility_of, summarize_mission
from auvmission.timeline import fly_mission

PLAN = Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.waypoints"


@pytest.fixture(scope="module")
def flown():
    mission = read_mission(PLAN)
    config = MissionConfig()
    return mission, fly_mission(mission, config).timeline, config


def test_the_summary_is_the_timelines(flown) -> None:
    mission, timeline, config = flown
    s = summarize_mission(mission, timeline, config)
    assert s.items == len(mission) and s.fixes == len(timeline.fix_time_s) - 1 > 0
    assert s.duration_s == round(timeline.duration_s, 3) and s.length_m == pytest.approx(
        timeline.length_m, abs=1e-3
    )
    data = s.to_dict()
    assert list(data) == [
        "items",
        "length_m",
        "duration_s",
        "energy_wh",
        "fixes",
        "max_time_between_fixes_s",
        "unsupported_items",
        "feasibility",
    ]
    assert data["feasibility"] == s.feasibility.to_dict() and data["feasibility"]["items_ok"] is True


def test_a_budget_too_small_is_not_feasible(flown) -> None:
    mission, timeline, config = flown
    short = config.replace("vehicle", endurance_s=timeline.duration_s / 2)
    f = feasibility_of(timeline, short, items=len(mission))
    assert not f.time_ok and f.energy_ok and not f.feasible
    few = config.replace("vehicle", max_mission_items=len(mission) - 1)
    assert feasibility_of(timeline, few, items=len(mission)).items_ok is False


def test_items_not_counted_leave_their_keys_out(flown) -> None:
    _, timeline, config = flown
    f = feasibility_of(timeline, config)
    assert f.items_ok is None and f.feasible
    assert "items_ok" not in f.to_dict() and "max_mission_items" not in f.to_dict()
