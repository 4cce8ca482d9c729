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
        "runs_early",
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


def test_a_mission_is_flown_in_the_zone_of_its_middle_not_of_its_first_point() -> None:
    """Found by an audit: ``info`` and ``check`` flew a mission in the UTM zone of its first
    point. A mission that starts 100 m west of the 6 W boundary and runs 40 km east lies in zone
    30 but for its start: it is flown in zone 30, as a plan of its area is made; and across the
    antimeridian the middle is taken on the continuous longitudes, not the mean of -179 and 179."""
    from auvmission.items import Mission, MissionItem

    def line(*lons: float) -> Mission:
        items = tuple(MissionItem(16, 3, 41.2, lon, -5.0) for lon in lons)
        return Mission(MissionItem(16, 0, 0.0, 0.0, 0.0), items)

    assert fly_mission(line(-6.0012, -5.5, -5.52), MissionConfig()).projection.crs == "EPSG:32630"
    assert fly_mission(line(-6.2, -6.0012), MissionConfig()).projection.crs == "EPSG:32629"
    assert fly_mission(line(179.99, -179.9, -179.8), MissionConfig()).projection.crs == "EPSG:32601"
    assert fly_mission(line(179.8, 179.9, -179.99), MissionConfig()).projection.crs == "EPSG:32660"
