from __future__ import annotations

import json
from pathlib import Path

import pytest
from pymavlink import mavwp

from auvmission.area import read_area
from auvmission.config import load_config
from auvmission.errors import InputError
from auvmission.formats import (
    parse_plan,
    parse_waypoints,
    plan_text,
    read_mission,
    waypoints_text,
    write_mission,
)
from auvmission.plan import initial_plan
from auvmission.surfacing import greedy_surfacings


@pytest.fixture
def mission(reference_area: Path, reference_config: Path):
    plan = initial_plan(read_area(reference_area), load_config(reference_config))
    plan = plan.with_surfacings(greedy_surfacings(plan))
    return plan.mission()


def _same(a, b, *, deg: float = 1e-9) -> None:
    assert len(a) == len(b)
    for x, y in zip(a.all_items, b.all_items, strict=True):
        assert (x.command, x.frame, x.autocontinue) == (y.command, y.frame, y.autocontinue)
        assert x.lat_deg == pytest.approx(y.lat_deg, abs=deg)
        assert x.lon_deg == pytest.approx(y.lon_deg, abs=deg)
        assert x.alt_m == pytest.approx(y.alt_m, abs=1e-6)
        assert x.params == pytest.approx(y.params, abs=1e-6)


def test_waypoints_load_with_pymavlink_and_survive_save(mission, tmp_path: Path) -> None:
    path = tmp_path / "m.waypoints"
    write_mission(path, mission, cruise_speed_mps=2.0)
    lines = path.read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    assert all(len(line.split("\t")) == 12 for line in lines[1:])
    assert all(len(line.split("\t")[8].split(".")[1]) >= 8 for line in lines[1:])
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(mission)
    for seq, item in enumerate(mission.all_items):
        wp = loader.wp(seq)
        assert wp.command == item.command and wp.frame == item.frame
        assert wp.x == pytest.approx(item.lat_deg, abs=1e-7)
        assert wp.y == pytest.approx(item.lon_deg, abs=1e-7)
        assert wp.z == pytest.approx(item.alt_m, abs=1e-4)
    again = tmp_path / "again.waypoints"
    loader.save(str(again))
    loader2 = mavwp.MAVWPLoader()
    assert loader2.load(str(again)) == len(mission)
    # pymavlink saves 6 decimals (about 0.1 m); our own files keep 10
    _same(read_mission(again), mission, deg=1e-6)


def test_plan_and_waypoints_hold_the_same_items(mission) -> None:
    from_plan = parse_plan(plan_text(mission, cruise_speed_mps=2.0))
    from_wpl = parse_waypoints(waypoints_text(mission))
    _same(from_plan, from_wpl)


def test_plan_document_follows_qgroundcontrol(mission) -> None:
    doc = json.loads(plan_text(mission, cruise_speed_mps=2.0))
    assert doc["fileType"] == "Plan" and doc["version"] == 1
    m = doc["mission"]
    assert (m["version"], m["firmwareType"], m["vehicleType"]) == (2, 3, 12)
    assert m["cruiseSpeed"] == 2.0 and "hoverSpeed" in m
    assert len(m["plannedHomePosition"]) == 3
    assert "geoFence" in doc and "rallyPoints" in doc
    assert len(m["items"]) == len(mission) - 1
    for number, item in enumerate(m["items"], start=1):
        assert item["type"] == "SimpleItem" and item["doJumpId"] == number
        assert len(item["params"]) == 7 and None not in item["params"]


def test_no_nan_and_ends_at_surface(mission) -> None:
    text = waypoints_text(mission)
    assert "nan" not in text.lower()
    last = mission.items[-1]
    assert last.alt_m == 0.0


def test_hand_written_waypoints_with_spaces() -> None:
    text = "QGC WPL 110\n0 1 0 16 0 0 0 0 41.2 -8.7 0 1\n1 0 3 16 0 0 0 0 41.201 -8.7 -5 1\n"
    m = parse_waypoints(text)
    assert len(m) == 2 and m.items[0].alt_m == -5


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("hello", "not a QGC WPL"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t41\t-8\t0\n", "expected 12 fields"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t41\tx\t0\t1\n", "not a number"),
        ("QGC WPL 110\n3\t1\t0\t16\t0\t0\t0\t0\t41\t-8\t0\t1\n", "sequence number"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t141\t-8\t0\t1\n", "outside lat"),
    ],
    ids=["header", "fields", "number", "sequence", "latitude"],
)
def test_bad_waypoints(text: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        parse_waypoints(text)


def test_geojson_mission_round_trip(mission, tmp_path: Path) -> None:
    path = tmp_path / "m.geojson"
    write_mission(path, mission, cruise_speed_mps=2.0)
    _same(read_mission(path), mission)
