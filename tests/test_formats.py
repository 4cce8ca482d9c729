from __future__ import annotations

import dataclasses
import json
import math
import os
import stat
import warnings
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink import mavwp

from auvmission.area import read_area
from auvmission.config_file import load_config
from auvmission.errors import AuvMissionWarning, InputError
from auvmission.formats import (
    ConversionLoss,
    atomic_write_bytes,
    geojson_text,
    mission_differences,
    parse_geojson_mission,
    parse_mission_text,
    parse_plan,
    parse_waypoints,
    plan_text,
    read_mission,
    waypoints_text,
    write_mission,
)
from auvmission.items import Mission, MissionItem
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
    "line",
    ["1 0 3 16\t0\t0\t0\t0\t41.201\t-8.7\t-5\t1", "1\t0\t3\t16\t\t0\t0\t0\t0\t41.201\t-8.7\t-5\t1"],
    ids=["tabs-and-spaces", "two-tabs"],
)
def test_wpl_fields_parted_by_any_run_of_whitespace_read_as_pymavlink_reads_them(
    tmp_path: Path, line: str
) -> None:
    """Found by an audit: a line of tabs and spaces, or with two tabs in a row, was refused
    ("expected 12 fields, found 9"), where pymavlink's loader reads it."""
    text = f"QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t41.2\t-8.7\t0\t1\n{line}\n"
    mission = parse_waypoints(text)
    path = tmp_path / "m.waypoints"
    path.write_text(text)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == 2
    theirs = loader.wp(1)
    assert len(mission.items) == 1 and mission.items[0].command == theirs.command == 16
    assert (mission.items[0].lat_deg, mission.items[0].alt_m) == (theirs.x, theirs.z) == (41.201, -5.0)


def test_wpl_lines_end_where_a_text_file_s_lines_end(tmp_path: Path) -> None:
    """Found by an audit: U+2028 in a comment ended the line there (str.splitlines), so the rest
    of the comment was read as data; and a form feed made later errors name the wrong line."""
    home = "0\t1\t0\t16\t0\t0\t0\t0\t41.2\t-8.7\t0\t1"
    text = (
        f"QGC WPL 110\n# a note\u2028 of the crew\n{home}\n1\t0\t3\t16\t0\t0\t0\t0\t41.201\t-8.7\t-5\t1\x0c\n"
    )
    mission = parse_waypoints(text)
    path = tmp_path / "m.waypoints"
    path.write_text(text, encoding="utf-8")
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == 2 and len(mission.items) == 1
    with pytest.raises(InputError, match=r"line 4: "):
        parse_waypoints(f"QGC WPL 110\n{home}\x0c\n{home}\r\n1\t0\t3\t16\t0\t0\t0\t0\t41.201\tz\t-5\t1\n")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("hello", "not a QGC WPL"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t41\t-8\t0\n", "expected 12 fields"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t41\tx\t0\t1\n", "not a number"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t141\t-8\t0\t1\n", "outside lat"),
    ],
    ids=["header", "fields", "number", "latitude"],
)
def test_bad_waypoints(text: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        parse_waypoints(text)


def test_geojson_mission_round_trip(mission, tmp_path: Path) -> None:
    path = tmp_path / "m.geojson"
    write_mission(path, mission, cruise_speed_mps=2.0)
    _same(read_mission(path), mission)


# --- files in the shapes real tools write (written here, not copied) ------------------------

# ArduPilot's autotest missions: comments and blank lines, home first with its AMSL altitude
ARDUPILOT_TXT = """QGC WPL 110
# take off, fly two waypoints, come back
0\t1\t0\t16\t0\t0\t0\t0\t-35.363262\t149.165237\t584.090000\t1

1\t0\t3\t22\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t20.000000\t1
# the survey leg
2\t0\t3\t16\t0.000000\t0.000000\t0.000000\t0.000000\t-35.361354\t149.163956\t20.000000\t1
3\t0\t3\t16\t0.000000\t0.000000\t0.000000\t0.000000\t-35.359331\t149.166250\t20.000000\t1
4\t0\t3\t20\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t1
"""

# an ArduPilot fence file (MAVProxy "fence save"): an inclusion polygon of 4 vertices, param1 =
# the vertex count, then an exclusion circle of radius 30 m and an inclusion circle
FENCE_TXT = """QGC WPL 110
0\t0\t0\t5001\t4.000000\t0.000000\t0.000000\t0.000000\t-35.362\t149.164\t0.000000\t1
1\t0\t0\t5001\t4.000000\t0.000000\t0.000000\t0.000000\t-35.362\t149.167\t0.000000\t1
2\t0\t0\t5001\t4.000000\t0.000000\t0.000000\t0.000000\t-35.365\t149.167\t0.000000\t1
3\t0\t0\t5001\t4.000000\t0.000000\t0.000000\t0.000000\t-35.365\t149.164\t0.000000\t1
4\t0\t0\t5004\t30.000000\t0.000000\t0.000000\t0.000000\t-35.3635\t149.1655\t0.000000\t1
5\t0\t0\t5003\t400.000000\t0.000000\t0.000000\t0.000000\t-35.3635\t149.1655\t0.000000\t1
"""

RALLY_TXT = """QGC WPL 110
0\t0\t3\t5100\t0.000000\t0.000000\t0.000000\t0.000000\t-35.3611\t149.1622\t15.000000\t1
1\t0\t3\t5100\t0.000000\t0.000000\t0.000000\t0.000000\t-35.3660\t149.1690\t15.000000\t1
"""


def _plan(items, *, version=1, mission_version=2, home=(41.2, -8.7, 0.0), fence=None, rally=None) -> str:
    doc = {
        "fileType": "Plan",
        "geoFence": fence or {"circles": [], "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": 1.5,
            "firmwareType": 3,
            "hoverSpeed": 1.5,
            "items": items,
            "plannedHomePosition": list(home),
            "vehicleType": 12,
            "version": mission_version,
        },
        "rallyPoints": rally or {"points": [], "version": 2},
        "version": version,
    }
    return json.dumps(doc)


def _simple(command=16, frame=3, params=(0, 0, 0, None, 41.201, -8.7, -10.0), jump_id=1) -> dict:
    return {
        "autoContinue": True,
        "command": command,
        "doJumpId": jump_id,
        "frame": frame,
        "params": list(params),
        "type": "SimpleItem",
    }


def test_ardupilot_txt_with_comments_and_blank_lines(tmp_path: Path) -> None:
    path = tmp_path / "copter_mission.txt"
    path.write_text(ARDUPILOT_TXT)
    mission = read_mission(path)
    assert len(mission.items) == 4 and mission.home.alt_m == pytest.approx(584.09)
    assert [it.command for it in mission.items] == [22, 16, 16, 20]
    bad = ARDUPILOT_TXT.replace("-35.359331", "-35.35x331")
    path.write_text(bad)
    with pytest.raises(InputError, match=r"copter_mission.txt, line 8: y|copter_mission.txt, line 8: x"):
        read_mission(path)  # line 8 of the file, comments and blank lines counted


def test_repeated_sequence_numbers_are_renumbered_with_a_warning() -> None:
    text = ARDUPILOT_TXT.replace("\n3\t0\t3\t16", "\n2\t0\t3\t16")  # MAVProxy loads this
    with pytest.warns(AuvMissionWarning, match="line 8 has sequence number 2 where 3 was expected"):
        mission = parse_waypoints(text)
    assert len(mission.items) == 4


def test_renumbering_is_refused_when_a_do_jump_names_a_sequence_number() -> None:
    text = ARDUPILOT_TXT.replace("\n3\t0\t3\t16", "\n2\t0\t3\t16").replace(
        "\n4\t0\t3\t20\t0.000000\t0.000000", "\n4\t0\t2\t177\t2.000000\t1.000000"
    )
    with pytest.raises(InputError, match=r"line 8 has sequence number 2 .* DO_JUMP of line 9"):
        parse_waypoints(text)


@pytest.mark.parametrize(
    ("text", "items"),
    [("QGC WPL 110\n", 0), ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t41.2\t-8.7\t0\t1\n", 1)],
    ids=["header-only", "home-only"],
)
def test_header_only_and_home_only_are_empty_missions(text: str, items: int, tmp_path: Path) -> None:
    mission = parse_waypoints(text)
    assert mission.items == () and len(mission.all_items) == 1
    assert mission.home_set is bool(items)
    path = tmp_path / "empty.plan"
    write_mission(path, mission, cruise_speed_mps=1.0)
    assert mission_differences(mission, read_mission(path)) == []


def test_a_plan_whose_home_altitude_is_null_is_read_as_qgroundcontrol_reads_it_and_says_so(
    tmp_path: Path,
) -> None:
    # QGroundControl writes an unknown (NaN) altitude as null and loads it again without complaint
    text = _plan([_simple()], home=(41.2, -8.7, None))
    with pytest.warns(AuvMissionWarning, match="plannedHomePosition has no altitude .* read as 0 m"):
        mission = parse_plan(text)
    assert (mission.home.lat_deg, mission.home.lon_deg, mission.home.alt_m) == (41.2, -8.7, 0.0)
    assert len(mission.items) == 1
    with pytest.raises(InputError, match="plannedHomePosition must be a number, not null"):
        parse_plan(_plan([_simple()], home=(None, -8.7, 0.0)))
    # found by an audit: a lake's waypoints above sea level read from a home at 0 m are "above the
    # surface" (depths unknown); the warning says so when there are such items
    lake = _plan([_simple(frame=0, params=(0, 0, 0, None, 41.201, -8.7, 569.0))], home=(41.2, -8.7, None))
    with pytest.warns(AuvMissionWarning, match=r"the 1 positional item given above sea level .* lake"):
        parse_plan(lake)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parse_plan(text)
    assert all("sea level" not in str(w.message) for w in caught)


def test_a_breach_return_point_without_altitude_is_read_at_its_position_and_said_so() -> None:
    # QGroundControl's return altitude defaults to NaN, which it saves as null
    square = [[41.2, -8.71], [41.2, -8.69], [41.21, -8.69]]
    fence = {
        "circles": [],
        "polygons": [{"inclusion": True, "polygon": square, "version": 1}],
        "breachReturn": [41.205, -8.7, None],
        "version": 2,
    }
    with pytest.warns(AuvMissionWarning, match="breachReturn has no altitude .* read as 0 m"):
        mission = parse_plan(_plan([_simple()], fence=fence))
    back = mission.fence[-1]
    assert (back.command, back.lat_deg, back.lon_deg, back.alt_m) == (5000, 41.205, -8.7, 0.0)
    fence["breachReturn"] = [None, -8.7, 10.0]
    with pytest.raises(InputError, match="latitude must be a number, not null"):
        parse_plan(_plan([_simple()], fence=fence))


def test_fence_and_rally_files_keep_their_type(tmp_path: Path) -> None:
    fence = parse_waypoints(FENCE_TXT)
    assert not fence.home_set and fence.items == () and len(fence.fence) == 6
    rally = parse_waypoints(RALLY_TXT)
    assert len(rally.rally) == 2 and rally.items == ()
    # fence: .txt -> .plan -> .waypoints, nothing lost, nothing made a mission item
    plan = tmp_path / "fence.plan"
    write_mission(plan, fence, cruise_speed_mps=1.0)
    doc = json.loads(plan.read_text())
    assert doc["mission"]["items"] == []
    assert len(doc["geoFence"]["polygons"]) == 1 and len(doc["geoFence"]["circles"]) == 2
    assert doc["geoFence"]["polygons"][0]["inclusion"] is True
    back = tmp_path / "fence.waypoints"
    write_mission(back, read_mission(plan), cruise_speed_mps=1.0)
    assert mission_differences(fence, read_mission(back)) == []
    assert all(line.split("\t")[3] in ("5001", "5003", "5004") for line in back.read_text().splitlines()[1:])
    # rally: .txt -> .plan rallyPoints -> .txt
    rally_plan = tmp_path / "rally.plan"
    write_mission(rally_plan, rally, cruise_speed_mps=1.0)
    assert len(json.loads(rally_plan.read_text())["rallyPoints"]["points"]) == 2
    rally_back = tmp_path / "rally.txt"
    write_mission(rally_back, read_mission(rally_plan), cruise_speed_mps=1.0)
    assert mission_differences(rally, read_mission(rally_back)) == []
    assert rally_back.read_text() == waypoints_text(rally)


def test_a_plan_with_two_fence_polygons_and_rally_points_survives_conversion(tmp_path: Path) -> None:
    square = [[41.2, -8.71], [41.2, -8.69], [41.21, -8.69], [41.21, -8.71]]
    hole = [[41.204, -8.702], [41.204, -8.698], [41.206, -8.7]]
    fence = {
        "circles": [{"circle": {"center": [41.205, -8.7], "radius": 800.5}, "inclusion": True, "version": 1}],
        "polygons": [
            {"inclusion": True, "polygon": square, "version": 1},
            {"inclusion": False, "polygon": hole, "version": 1},
        ],
        "version": 2,
    }
    rally = {"points": [[41.2005, -8.7005, 0.0], [41.2095, -8.6995, 0.0]], "version": 2}
    path = tmp_path / "qgc.plan"
    path.write_text(_plan([_simple()], fence=fence, rally=rally))
    mission = read_mission(path)
    assert [it.command for it in mission.fence] == [5001] * 4 + [5002] * 3 + [5003]
    assert len(mission.rally) == 2
    gj = tmp_path / "m.geojson"
    write_mission(gj, mission, cruise_speed_mps=1.0)
    plan2 = tmp_path / "again.plan"
    write_mission(plan2, read_mission(gj), cruise_speed_mps=1.0)
    assert mission_differences(mission, read_mission(plan2)) == []
    assert json.loads(plan2.read_text())["geoFence"]["polygons"][1]["polygon"] == hole
    # a .waypoints mission has no place for the fence: refused, naming it
    with pytest.raises(ConversionLoss, match="8 fence items and 2 rally points"):
        write_mission(tmp_path / "m.waypoints", mission, cruise_speed_mps=1.0)
    assert not (tmp_path / "m.waypoints").exists()
    one = dataclasses.replace(mission, rally=mission.rally[:1])
    with pytest.raises(ConversionLoss, match="8 fence items and 1 rally point:"):  # not "1 rally points"
        write_mission(tmp_path / "m.waypoints", one, cruise_speed_mps=1.0)
    # and convert's summary line counts so too (found by an audit: "1 rally points")
    from click.testing import CliRunner

    from cli.main import main

    single = tmp_path / "one.plan"
    single.write_text(_plan([_simple()], fence=fence, rally={"points": rally["points"][:1], "version": 2}))
    done = CliRunner().invoke(main, ["convert", str(single), str(tmp_path / "one.geojson")])
    assert done.exit_code == 0, done.output
    assert "1 mission item, 8 fence items, 1 rally point)" in done.stderr, done.stderr


def test_null_params_are_kept(tmp_path: Path) -> None:
    """QGC writes null for "unchanged" (a waypoint's yaw); it must not become 0 (north)."""
    path = tmp_path / "yaw.plan"
    path.write_text(_plan([_simple(params=(0, 2, 0, None, 41.201, -8.7, -10.0))]))
    mission = read_mission(path)
    assert math.isnan(mission.items[0].params[3])
    wpl = tmp_path / "yaw.waypoints"
    write_mission(wpl, mission, cruise_speed_mps=1.0)
    assert wpl.read_text().splitlines()[2].split("\t")[7] == "nan"
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(wpl)) == 2 and math.isnan(loader.wp(1).param4)  # pymavlink agrees
    again = tmp_path / "again.plan"
    write_mission(again, read_mission(wpl), cruise_speed_mps=1.0)
    assert json.loads(again.read_text())["mission"]["items"][0]["params"][3] is None


def test_old_qgc_simple_items_are_converted() -> None:
    old = {"autoContinue": True, "command": 16, "coordinate": [41.201, -8.7, -12.0], "doJumpId": 1,
           "frame": 3, "params": [0, 2, 0, 0], "type": "SimpleItem"}  # fmt: skip
    mission = parse_plan(_plan([old]))
    item = mission.items[0]
    assert (item.lat_deg, item.lon_deg, item.alt_m, item.params) == (41.201, -8.7, -12.0, (0, 2, 0, 0))
    # the oldest form, param1-4 keys: a null is 0 (QGroundControl's toDouble), a missing key refused
    # (found by an audit: a null was read as NaN, and a missing key as 0)
    oldest = {k: v for k, v in old.items() if k != "params"} | {
        "param1": 0,
        "param2": None,
        "param3": 0,
        "param4": None,
    }
    assert parse_plan(_plan([oldest])).items[0].params == (0.0, 0.0, 0.0, 0.0)
    with pytest.raises(InputError, match=r"param4 missing \(an item with a coordinate and no params array"):
        parse_plan(_plan([{k: v for k, v in oldest.items() if k != "param4"}]))


def test_do_jump_targets_are_qgc_jump_ids() -> None:
    items = [_simple(jump_id=7), _simple(jump_id=9), _simple(177, 2, (7, 3, 0, 0, 0, 0, 0), jump_id=10)]
    mission = parse_plan(_plan(items))
    assert mission.items[2].params[:2] == (1.0, 3.0)  # doJumpId 7 is sequence number 1


@pytest.mark.parametrize(
    ("kwargs", "items", "message"),
    [
        ({"version": 42}, [], "plan file version 42 is not supported"),
        ({"mission_version": 7}, [], "mission version 7 is not supported"),
        (
            {},
            [
                {
                    "type": "ComplexItem",
                    "complexItemType": "survey",
                    "version": 9,
                    "TransectStyleComplexItem": {"Items": []},
                }
            ],
            "survey items of version 9 are not supported",
        ),
    ],
    ids=["plan-42", "mission-7", "survey-9"],
)
def test_plan_versions_are_checked_as_qgroundcontrol_does(kwargs, items, message: str) -> None:
    with pytest.raises(InputError, match=message):
        parse_plan(_plan(items, **kwargs))


def test_a_geofence_of_version_1_or_none_is_ignored_as_qgroundcontrol_ignores_it() -> None:
    """Found by an audit: a geoFence without a version was refused, where QGroundControl's
    GeoFenceController ignores it as it ignores version 1; the mission object's version, which
    QGroundControl does not check, is refused without saying QGroundControl checks it."""
    circle = {"circle": {"center": [41.2, -8.7], "radius": 50.0}, "inclusion": True, "version": 1}
    for fence in ({"circles": [circle], "polygons": []}, {"circles": [circle], "polygons": [], "version": 1}):
        with pytest.warns(
            AuvMissionWarning, match=r"geoFence: (version 1|a fence without a version) is ignored"
        ):
            assert parse_plan(_plan([_simple()], fence=fence)).fence == ()
    assert len(parse_plan(_plan([_simple()], fence={**fence, "version": 2})).fence) == 1
    with pytest.raises(
        InputError, match=r"mission version 3 is not supported \(auvmission reads 2, the version"
    ):
        parse_plan(_plan([], mission_version=3))


@pytest.mark.parametrize(
    "field", ["inf", "1e999", "-inf", "1" * 5000], ids=["inf", "1e999", "-inf", "5000-digits"]
)
@pytest.mark.parametrize("column", [0, 2, 3, 4, 8], ids=["seq", "frame", "command", "param1", "x"])
def test_wpl_fields_are_checked(field: str, column: int) -> None:
    row = "1\t0\t3\t16\t0\t0\t0\t0\t41.201\t-8.7\t-10\t1".split("\t")
    row[column] = field
    text = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t41.2\t-8.7\t0\t1\n" + "\t".join(row) + "\n"
    with pytest.raises(InputError, match=r"^mission, line 3: "):
        parse_waypoints(text)


@pytest.mark.parametrize("flag", ["2", "255"])
def test_an_autocontinue_that_is_no_flag_is_refused(flag: str) -> None:
    """Found by an audit: autocontinue 2 was read as 1 (true) and written so, where
    QGroundControl reads it as false (only 1 is true there) and MAVProxy sends it as it is."""
    text = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t41.2\t-8.7\t0\t1\n"
    text += f"1\t0\t3\t16\t0\t0\t0\t0\t41.201\t-8.7\t-10\t{flag}\n"
    with pytest.raises(InputError, match=rf"line 3: autocontinue '{flag}' is not a whole number in \[0, 1\]"):
        parse_waypoints(text)


@pytest.mark.parametrize("key", ["frame", "autoContinue"])
def test_a_plan_item_without_its_frame_or_autocontinue_is_refused(key: str) -> None:
    """QGroundControl (MissionItem::load) and MAVSDK (mission_import) require both keys: read as
    a default, frame 3 would move a depth given in another frame without a word."""
    item = _simple(frame=0)
    del item[key]
    with pytest.raises(InputError, match=rf"item 1: {key} is missing"):
        parse_plan(_plan([item]))


@pytest.mark.parametrize("items", ["true", "3", "NaN", "null", "false", "0", '"x"', "{}"])
def test_plan_items_must_be_an_array(items: str) -> None:
    text = _plan([]).replace('"items": []', f'"items": {items}')
    with pytest.raises(InputError, match=r"items must be an array|not valid JSON"):
        parse_plan(text)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ((0, 0, 0, 0, None, -8.7, -10.0), "x/y"),
        ((0, 0, 0, 0, 41.2, -8.7, None), "altitude is NaN"),
        ((0, 0, 0, "1", 41.2, -8.7, -10.0), "param4 must be a number"),
        ((0, 0, 0, True, 41.2, -8.7, -10.0), "param4 must be a number"),
    ],
    ids=["nan-latitude", "nan-altitude", "string", "bool"],
)
def test_nan_where_it_means_nothing_is_refused(params, message: str) -> None:
    with pytest.raises(InputError, match=rf"mission, item 1: .*{message}"):
        parse_plan(_plan([_simple(params=params)]))


def test_altitude_modes_follow_the_frames() -> None:
    items = tuple(
        MissionItem(16, frame, 41.2 + 1e-4 * k, -8.7, -5.0) for k, frame in enumerate((3, 6, 0, 5, 10, 11))
    )
    doc = json.loads(plan_text(Mission(MissionItem(16, 0, 41.2, -8.7, 0.0), items), cruise_speed_mps=1.0))
    assert [e["AltitudeMode"] for e in doc["mission"]["items"]] == [1, 1, 2, 2, 4, 4]
    assert doc["mission"]["globalPlanAltitudeMode"] == 0  # mixed


def test_mission_frame_params_are_plain_numbers_in_every_format(tmp_path: Path) -> None:
    # DO_DIGICAM_CONTROL (203) in MAV_FRAME_MISSION: param5 = 1 is a number, not degrees
    item = MissionItem(203, 2, 1.0, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
    mission = Mission(MissionItem(16, 0, 41.2, -8.7, 0.0), (item,))
    for suffix in (".waypoints", ".plan", ".geojson"):
        path = tmp_path / f"cam{suffix}"
        write_mission(path, mission, cruise_speed_mps=1.0)
        assert read_mission(path).items[0].lat_deg == 1.0


def test_files_get_the_mode_of_a_normal_file(mission, tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        write_mission(tmp_path / "m.waypoints", mission, cruise_speed_mps=1.0)
        atomic_write_bytes(tmp_path / "b.bin", b"x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "m.waypoints").stat().st_mode) == 0o640
    assert stat.S_IMODE((tmp_path / "b.bin").stat().st_mode) == 0o640
    write_mission(tmp_path / "n.plan", mission, cruise_speed_mps=1.0)
    assert stat.S_IMODE((tmp_path / "n.plan").stat().st_mode) == 0o666 & ~old


# --- robustness: any text gives a mission or one InputError ---------------------------------

_json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=8) | st.dictionaries(st.text(max_size=12), inner, max_size=8),
    max_leaves=40,
)


@settings(max_examples=300, deadline=None)
@given(
    lines=st.lists(
        st.lists(
            st.sampled_from(
                ["0", "1", "3", "16", "5001", "5100", "nan", "inf", "1e999", "-0.5", "41.2", "x", ""]
            ),
            min_size=10,
            max_size=13,
        ).map("\t".join),
        max_size=6,
    )
)
def test_any_wpl_text_reads_or_fails_in_one_input_error(lines: list[str]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AuvMissionWarning)  # renumbering
        try:
            parse_waypoints("\n".join(["QGC WPL 110", *lines]))
        except InputError as exc:
            assert "\n" not in str(exc)


@settings(max_examples=300, deadline=None)
@given(mission=_json_values, fence=_json_values, rally=_json_values, item=_json_values)
def test_any_plan_json_reads_or_fails_in_one_input_error(mission, fence, rally, item) -> None:
    base = json.loads(_plan([_simple()]))
    for doc in (
        {**base, "mission": mission},
        {**base, "geoFence": fence, "rallyPoints": rally},
        {**base, "mission": {**base["mission"], "items": [item]}},
        {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": item}]},
    ):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AuvMissionWarning)
            for parse in (parse_plan, parse_geojson_mission):
                try:
                    parse(json.dumps(doc))
                except InputError as exc:
                    assert "\n" not in str(exc)


_HOME = "0\t1\t0\t16\t0\t0\t0\t0\t43.1\t5.9\t0\t1"
_WP = "{seq}\t0\t3\t16\t0\t0\t0\t0\t{lat}\t5.9\t-3\t1"


def test_fence_and_rally_lines_inside_a_mission_file_leave_do_jump_targets_on_their_items() -> None:
    """Found by an audit: a rally line before a DO_JUMP's target moved the target by one item."""
    rally = "1\t0\t0\t5100\t0\t0\t0\t0\t43.1\t5.9\t0\t1"
    jump = "4\t0\t3\t177\t3\t2\t0\t0\t0\t0\t0\t1"
    lines = ["QGC WPL 110", _HOME, rally, _WP.format(seq=2, lat=43.101), _WP.format(seq=3, lat=43.102), jump]
    with pytest.warns(AuvMissionWarning, match="DO_JUMP to item 3 is now to item 2"):
        mission = parse_waypoints("\n".join(lines) + "\n")
    assert len(mission.rally) == 1 and mission.items[2].params[0] == 2.0
    assert mission.all_items[2].lat_deg == 43.102  # the item it jumped to in the file
    with pytest.raises(InputError, match="DO_JUMP to item 1, a NAV_RALLY_POINT line"):
        parse_waypoints("\n".join([*lines[:-1], jump.replace("\t3\t2\t", "\t1\t2\t")]) + "\n")
    # found by an audit: a fractional target (ArduPilot cuts it to a whole one) was kept, and named
    # another item once the rally line was taken out
    with pytest.warns(
        AuvMissionWarning, match=r"DO_JUMP to item 3 \(3.5, cut to 3 as ArduPilot cuts it\) is now"
    ):
        cut = parse_waypoints("\n".join([*lines[:-1], jump.replace("\t3\t2\t", "\t3.5\t2\t")]) + "\n")
    assert cut.items[2].params[0] == 2.0


def test_a_wpl_mission_without_its_home_line_is_refused_not_read_one_waypoint_short() -> None:
    text = "\n".join(["QGC WPL 110", *(_WP.format(seq=k, lat=43.1 + k / 1000) for k in (1, 2, 3))])
    with pytest.raises(InputError, match="line 2: the first item has sequence number 1, not 0"):
        parse_waypoints(text + "\n")


def test_a_qgc_wpl_120_file_is_read_as_qgroundcontrol_reads_it() -> None:
    """Found by an audit: refused, where QGroundControl's ``_loadTextMissionFile`` reads it as a
    mission without a home line (every line an item, each DO_JUMP's target moved up one); an
    operator who edited its header to 110 would lose its first waypoint to home."""
    jump = "3\t0\t2\t177\t1\t2\t0\t0\t0\t0\t0\t1"
    lines = ["QGC WPL 120", *(_WP.format(seq=k, lat=f"43.10{k}") for k in range(3)), jump]
    with pytest.warns(AuvMissionWarning, match="QGC WPL 120 .* has no home line: read as QGroundControl"):
        mission = parse_waypoints("\n".join(lines) + "\n")
    assert not mission.home_set and len(mission.items) == 4
    assert [it.lat_deg for it in mission.items[:3]] == [43.1, 43.101, 43.102]
    assert mission.items[3].params[0] == 2.0  # item 1 of the file: 43.101, now seq 2
    assert mission.all_items[2].lat_deg == 43.101
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert parse_waypoints(waypoints_text(mission)) == mission  # written as 110, the same mission
    fence = "4\t0\t0\t5003\t50\t0\t0\t0\t43.1\t5.9\t0\t1"
    with pytest.raises(InputError, match="line 6: NAV_FENCE_CIRCLE_INCLUSION in a QGC WPL 120 file"):
        parse_waypoints("\n".join([*lines, fence]) + "\n")
    with pytest.raises(InputError, match=r"QGC WPL version '130' is not supported \(use 110 or 120\)"):
        parse_waypoints("QGC WPL 130\n" + _HOME + "\n")


def test_a_plan_without_qgroundcontrol_s_required_fence_or_rally_keys_is_refused() -> None:
    """Found by an audit: a geoFence without polygons (or rallyPoints without points) was read as
    one with none, where QGroundControl refuses the plan."""
    with pytest.raises(InputError, match=r"geoFence: it has no polygons \(QGroundControl requires them"):
        parse_plan(_plan([_simple()], fence={"circles": [], "version": 2}))
    with pytest.raises(InputError, match=r"rallyPoints: it has no points \(QGroundControl requires it"):
        parse_plan(_plan([_simple()], rally={"version": 2}))
    # nor a plan without them at all (PlanMasterController requires both objects)
    for key in ("geoFence", "rallyPoints"):
        doc = json.loads(_plan([_simple()]))
        del doc[key]
        with pytest.raises(InputError, match=f"it has no {key} .QGroundControl requires them"):
            parse_plan(json.dumps(doc))
        with pytest.raises(InputError, match=f"{key}: must be an object, not null"):
            parse_plan(json.dumps({**doc, key: None}))


def test_a_plan_s_null_planned_home_position_is_read_as_home_not_set() -> None:
    """Found by an audit: QGroundControl writes a home it does not know as nulls and loads them
    as an invalid coordinate; they were refused as "must be a number"."""
    with pytest.warns(
        AuvMissionWarning, match=r"plannedHomePosition has no position \(null\): home is not set"
    ):
        mission = parse_plan(_plan([_simple()], home=(None, None, None)))
    assert not mission.home_set and len(mission.items) == 1
    with pytest.raises(InputError, match="plannedHomePosition must be a number, not null"):
        parse_plan(_plan([_simple()], home=(41.2, None, 0.0)))


def test_a_current_flag_after_home_is_said_not_to_be_kept() -> None:
    text = "\n".join(["QGC WPL 110", _HOME, _WP.format(seq=1, lat=43.101).replace("\t0\t3", "\t1\t3", 1)])
    with pytest.warns(AuvMissionWarning, match="line 3: its current flag is set .* it is not kept"):
        parse_waypoints(text + "\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parse_waypoints(waypoints_text(parse_waypoints("\n".join(["QGC WPL 110", _HOME]) + "\n")))


def test_a_fence_only_plan_becomes_a_fence_file_and_says_its_planned_home_is_not_kept(tmp_path: Path) -> None:
    fence = {
        "circles": [],
        "polygons": [{"inclusion": True, "polygon": [[43.1, 5.9], [43.2, 5.9], [43.2, 6.0]], "version": 1}],
        "version": 2,
    }
    mission = parse_plan(_plan([], home=(43.1, 5.9, 0.0), fence=fence))
    with pytest.warns(
        AuvMissionWarning, match=r"planned home position \(43.1000000, 5.9000000\) is not kept"
    ):
        write_mission(tmp_path / "fence.waypoints", mission, cruise_speed_mps=1.5)
    back = read_mission(tmp_path / "fence.waypoints")
    assert not back.home_set and back.items == () and len(back.fence) == 3
    with pytest.raises(ConversionLoss, match="one mission type"):  # a mission and a fence: still refused
        waypoints_text(parse_plan(_plan([_simple()], fence=fence)))


def _complex(kind: object, items: object, version: int = 4) -> dict:
    return {
        "type": "ComplexItem",
        "complexItemType": kind,
        "version": version,
        "TransectStyleComplexItem": {"version": 2, "Items": items},
    }


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        (_complex("survey", []), "survey holds no generated items .* from its polygon"),
        (_complex(["survey"], [_simple()]), "complex item type .* is not one QGroundControl loads"),
        (_complex("MyFancyScan", [_simple()]), "'MyFancyScan' is not one QGroundControl loads"),
        (_complex("StructureScan", [_simple()], 3), "StructureScan items are not supported"),
        (_complex("vtolLandingPattern", [_simple()], 1), "vtolLandingPattern items are not supported"),
        (_complex("survey", [_complex("survey", [_simple()])]), "a complex item inside a complex item"),
        (_complex("survey", [_simple()], 3), "version 3 are not supported: QGroundControl rebuilds"),
    ],
    ids=["no-items", "type-not-a-string", "unknown-type", "structure-scan", "landing", "nested", "survey-v3"],
)
def test_complex_items_qgroundcontrol_would_fly_differently_are_refused(entry: dict, message: str) -> None:
    """Found by an audit: a survey without generated items was dropped from the mission."""
    with pytest.raises(InputError, match=message):
        parse_plan(_plan([_simple(jump_id=1), entry]))
    assert len(parse_plan(_plan([_simple(jump_id=1), _complex("survey", [_simple(jump_id=2)])])).items) == 2


def _inner_version(version: object) -> dict:
    entry = _complex("survey", [_simple(jump_id=2)])
    if version is None:
        del entry["TransectStyleComplexItem"]["version"]
    else:
        entry["TransectStyleComplexItem"]["version"] = version
    return entry


def test_a_plan_qgroundcontrol_refuses_to_load_is_refused() -> None:
    """Found by an audit: three plans QGroundControl refuses were read: a survey whose
    TransectStyleComplexItem version is not 1 or 2 (``TransectStyleComplexItem::_load``), a
    mission without firmwareType (a required key of ``_loadJsonMissionFileV2``) and a top-level
    item of type "missionItem" (that loop takes "SimpleItem" and "ComplexItem" alone)."""
    for version in (3, -1, "2", True, None):  # None: no version key (QGroundControl requires one)
        with pytest.raises(
            InputError, match=r"TransectStyleComplexItem version .* \(QGroundControl requires"
        ):
            parse_plan(_plan([_simple(jump_id=1), _inner_version(version)]))
    # 1.5 and 1e10 are read as Qt's toInt() reads them: 0, taken as 1
    for version in (0, 1, 2, 1.5, 1e10):
        assert len(parse_plan(_plan([_simple(jump_id=1), _inner_version(version)])).items) == 2
    doc = json.loads(_plan([_simple()]))
    del doc["mission"]["firmwareType"]
    with pytest.raises(InputError, match="firmwareType must be a number"):
        parse_plan(json.dumps(doc))
    legacy = {**_simple(), "type": "missionItem"}
    with pytest.raises(InputError, match="unknown item type 'missionItem'"):
        parse_plan(_plan([legacy]))
    assert len(parse_plan(_plan([_complex("survey", [legacy])])).items) == 1  # inside a survey: taken


def test_a_do_jump_to_a_doJumpId_two_items_have_goes_to_the_first_as_qgroundcontrol_loads_it() -> None:
    """QGroundControl's ``MissionController`` takes the first simple item with the doJumpId (its
    search loop breaks there); an earlier version refused such a plan."""

    def jump(target: int) -> dict:
        return _simple(177, 2, (target, 2, 0, 0, 0, 0, 0), jump_id=4)

    shared = r"doJumpId 3, which more than one item has, .* first of them \(item 1\)"
    with pytest.warns(AuvMissionWarning, match=shared):
        mission = parse_plan(_plan([_simple(jump_id=3), _simple(jump_id=2), _simple(jump_id=3), jump(3)]))
    assert mission.items[3].params[0] == 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mission = parse_plan(_plan([_simple(jump_id=3), _simple(jump_id=3), _simple(jump_id=2), jump(2)]))
    assert mission.items[3].params[0] == 3.0  # a target no other item shares: no warning


def _jump(target: float, jump_id: int = 9) -> dict:
    return _simple(177, 2, (target, 2, 0, 0, 0, 0, 0), jump_id=jump_id)


def test_a_do_jump_reads_its_target_as_qgroundcontrol_loads_it() -> None:
    """QGroundControl's ``MissionController`` looks for a DO_JUMP's doJumpId (param1 cast to an
    int) among the mission's simple items only: a jump into a survey's generated items makes it
    refuse the plan ("Could not find doJumpId"), a fractional doJumpId is cut to a whole number,
    and a DO_JUMP inside a survey's items is uploaded with its param1 as it is."""
    survey = _complex("survey", [_simple(jump_id=2), _simple(jump_id=3)])
    # a jump into the survey: refused, saying why, where it was read before as a jump to item 3
    with pytest.raises(InputError, match=r"doJumpId 3, which only an item of a complex item's .*item 3 of"):
        parse_plan(_plan([_simple(jump_id=1), survey, _jump(3)]))
    with pytest.raises(InputError, match="doJumpId 5, which no item has"):
        parse_plan(_plan([_simple(jump_id=1), survey, _jump(5)]))
    # found by an audit: a null target was read, and converted, as NaN
    null_target = _jump(5)
    null_target["params"][0] = None
    with pytest.raises(InputError, match=r"DO_JUMP to a null doJumpId \(param1\): QGroundControl"):
        parse_plan(_plan([_simple(jump_id=1), null_target]))
    # a jump to a simple item after the survey: the target's sequence number counts the survey's items
    mission = parse_plan(_plan([_simple(jump_id=1), survey, _simple(jump_id=4), _jump(4)]))
    assert mission.items[4].params[0] == 4.0
    # a fractional doJumpId: cut toward zero, said
    with pytest.warns(AuvMissionWarning, match=r"doJumpId 4.7 is read as a jump to doJumpId 4 \(item 4\)"):
        mission = parse_plan(_plan([_simple(jump_id=1), survey, _simple(jump_id=4), _jump(4.7)]))
    assert mission.items[4].params[0] == 4.0
    # a DO_JUMP among a survey's generated items: its param1 is kept (QGroundControl uploads it)
    inner = _complex("survey", [_simple(jump_id=2), _jump(1.0, jump_id=3)])
    mission = parse_plan(_plan([_simple(jump_id=7), inner]))
    assert mission.items[2].params[0] == 1.0


def test_a_geojson_point_moved_away_from_its_properties_is_refused(tmp_path: Path) -> None:
    """Found by an audit: a point moved in a GIS tool was read where its properties still put it."""
    mission = Mission(MissionItem(16, 0, 43.1, 5.9), (MissionItem(16, 3, 43.1001, 5.9001, -5.0),))
    doc = json.loads(geojson_text(mission))
    doc["features"][1]["geometry"]["coordinates"] = [6.5, 44.0]
    with pytest.raises(InputError, match=r"item feature 2: its point \(44.0, 6.5\) is not where"):
        parse_geojson_mission(json.dumps(doc))
    doc["features"][1]["geometry"] = None
    assert parse_geojson_mission(json.dumps(doc)).items == mission.items


def test_a_geojson_saved_again_with_points_at_7_decimals_is_read() -> None:
    """Found by an audit: a mission .geojson saved again by a GIS tool (GDAL rounds points to 7
    decimals under RFC 7946) was refused as moved; a point moved by 2e-7 degrees still is."""
    mission = Mission(MissionItem(16, 0, 43.1, 5.9), (MissionItem(16, 3, 43.123456789, 5.987654321, -5.0),))
    doc = json.loads(geojson_text(mission))
    doc["features"][1]["geometry"]["coordinates"] = [5.9876543, 43.1234568]
    assert parse_geojson_mission(json.dumps(doc)).items == mission.items  # the properties are read
    doc["features"][1]["geometry"]["coordinates"] = [5.9876545, 43.1234568]
    with pytest.raises(InputError, match="is not where its properties lat/lon put the item"):
        parse_geojson_mission(json.dumps(doc))


def test_a_fence_whose_circle_comes_first_converts_to_a_plan() -> None:
    """A .plan keeps polygons before circles; the fence means the same in any order of its shapes."""
    circle = MissionItem(5004, 0, 43.15, 5.95, 0.0, (30.0, 0.0, 0.0, 0.0))
    corners = ((43.1, 5.9), (43.2, 5.9), (43.2, 6.0))
    vertices = tuple(MissionItem(5001, 0, lat, lon, 0.0, (3.0, 0.0, 0.0, 0.0)) for lat, lon in corners)
    mission = Mission(fence=(circle, *vertices))
    back = parse_plan(plan_text(mission, cruise_speed_mps=1.5))
    assert back.fence == (*vertices, circle)
    assert mission_differences(mission, back) == []
    wider = MissionItem(5004, 0, 43.15, 5.95, 0.0, (31.0, 0.0, 0.0, 0.0))
    assert mission_differences(mission, Mission(fence=(*vertices, wider))) != []


def test_a_first_line_that_is_no_home_is_read_as_home_and_said() -> None:
    """Found by an audit: a file whose only line was a command auvmission does not know (5005, in
    the shape of ArduPilot's home-circle fence test file) was read as an unset home without a
    word, and converted to an empty mission."""
    odd = "QGC WPL 110\n0\t0\t0\t5005\t50\t0\t0\t0\t0\t0\t0\t0\n"
    with pytest.warns(AuvMissionWarning, match=r"line 2: its first item, MAV_CMD 5005, is read as home"):
        assert parse_waypoints(odd).items == ()
    with pytest.warns(AuvMissionWarning, match="its first item, NAV_LOITER_TIME, is read as home"):
        parse_waypoints(odd.replace("\t5005\t", "\t19\t"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for home in ("16", "0", "22"):  # the home lines other tools write
            parse_waypoints(odd.replace("\t5005\t", f"\t{home}\t"))


def test_an_item_0_that_is_no_home_is_kept_where_a_format_can_and_refused_by_a_plan(tmp_path: Path) -> None:
    """Found by an audit: a mission downloaded from a vehicle that is not ArduPilot (item 0 a real
    mission item, here a speed change) lost item 0 in a .plan, without a word; uploaded again, it
    became a waypoint to 0, 0."""
    speed = MissionItem(178, 2, 0.0, 0.0, 0.0, (1.0, 2.5, -1.0, 0.0))
    mission = Mission(speed, (MissionItem(16, 3, 41.0001, -8.7, -10.0),))
    # found by an audit: item 0 alone (a one-item mission) was written as an empty .waypoints
    for kept in (mission, Mission(speed)):
        for suffix in (".waypoints", ".geojson"):
            write_mission(tmp_path / f"m{suffix}", kept, cruise_speed_mps=1.5)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", AuvMissionWarning)  # the .waypoints says it: item 0
                back = read_mission(tmp_path / f"m{suffix}")
            assert back.home == speed and mission_differences(kept, back) == []
    assert mission_differences(Mission(speed), Mission()) != []
    with pytest.raises(InputError, match=r"item 0, DO_CHANGE_SPEED, is no home .* write a .waypoints or"):
        write_mission(tmp_path / "m.plan", mission, cruise_speed_mps=1.5)
    assert not (tmp_path / "m.plan").exists()


def test_a_fence_altitude_is_kept_where_a_format_can_and_refused_where_it_cannot(tmp_path: Path) -> None:
    """Found by an audit: fence vertices with an altitude (MAVLink gives them none, some tools
    write one) could be converted to no format, .waypoints to .waypoints included; the .waypoints
    and .geojson writers keep every field, and only a .plan has no place for it."""
    corners = ((43.0, 5.0), (43.0, 5.01), (43.01, 5.01))
    mission = Mission(
        fence=tuple(MissionItem(5001, 0, lat, lon, 100.0, (3.0, 0.0, 0.0, 0.0)) for lat, lon in corners)
    )
    for suffix in (".waypoints", ".geojson"):
        write_mission(tmp_path / f"f{suffix}", mission, cruise_speed_mps=1.5)
        assert read_mission(tmp_path / f"f{suffix}").fence == mission.fence
    with pytest.raises(
        InputError, match=r"fence item 0: its params 3-4 and altitude \(\[100.0\]\) have no place"
    ):
        write_mission(tmp_path / "f.plan", mission, cruise_speed_mps=1.5)


def test_an_inclusion_group_is_kept_where_a_format_can_and_refused_where_it_cannot(tmp_path: Path) -> None:
    """Found by an audit: a fence whose inclusion polygon is in group 1 (param2, MAVLink's
    inclusion group of FENCE_POLYGON_VERTEX_INCLUSION and FENCE_CIRCLE_INCLUSION) was refused in
    every format, even .waypoints to .waypoints, as a reserved param with no place."""
    corners = ((43.1, 5.9), (43.2, 5.9), (43.2, 6.0))
    vertices = tuple(MissionItem(5001, 0, lat, lon, 0.0, (3.0, 1.0, 0.0, 0.0)) for lat, lon in corners)
    circle = MissionItem(5003, 0, 43.15, 5.95, 0.0, (900.0, 1.0, 0.0, 0.0))
    mission = Mission(fence=(*vertices, circle))
    for suffix in (".waypoints", ".geojson"):
        write_mission(tmp_path / f"f{suffix}", mission, cruise_speed_mps=1.5)
        back = read_mission(tmp_path / f"f{suffix}")
        assert back.fence == mission.fence and mission_differences(mission, back) == []
    with pytest.raises(InputError, match=r"fence item 0: inclusion group \(param2\) 0.0 instead of 1.0"):
        write_mission(tmp_path / "f.plan", mission, cruise_speed_mps=1.5)  # a .plan has no groups
    assert not (tmp_path / "f.plan").exists()
    no_group = (3.0, math.nan, 0.0, 0.0)
    ungrouped = Mission(fence=tuple(dataclasses.replace(v, params=no_group) for v in vertices))
    assert mission_differences(ungrouped, parse_plan(plan_text(ungrouped, cruise_speed_mps=1.5))) == []
    exclusion = Mission(fence=tuple(dataclasses.replace(v, command=5002) for v in vertices))
    # reserved there: a .plan, which has no place for it, loses it
    dropped = dataclasses.replace(
        exclusion, fence=tuple(dataclasses.replace(v, params=(3.0, 0.0, 0.0, 0.0)) for v in exclusion.fence)
    )
    assert any("params 2-4" in p for p in mission_differences(exclusion, dropped))
    assert mission_differences(exclusion, exclusion) == []


def test_a_do_commands_x_y_in_a_global_frame_are_its_params_not_a_position(tmp_path: Path) -> None:
    """Found by an audit: DO_DIGICAM_CONTROL (session 1, zoom 200, as Mission Planner writes it in
    frame 3) was refused as a position outside the Earth."""
    camera = "2\t0\t3\t203\t0\t0\t0\t0\t1\t200\t0\t1"
    text = "\n".join(["QGC WPL 110", _HOME, _WP.format(seq=1, lat=43.101), camera]) + "\n"
    mission = parse_waypoints(text)
    assert (mission.items[1].lat_deg, mission.items[1].lon_deg) == (1.0, 200.0)
    for suffix in (".plan", ".geojson", ".waypoints"):
        write_mission(tmp_path / f"m{suffix}", mission, cruise_speed_mps=1.5)
        assert mission_differences(mission, read_mission(tmp_path / f"m{suffix}")) == []
    features = json.loads((tmp_path / "m.geojson").read_text())["features"]
    assert features[2]["geometry"] is None  # no point off the Earth in the GeoJSON
    with pytest.raises(InputError, match=r"NAV_WAYPOINT has position \(1.0, 200.0\) outside"):
        parse_waypoints(text.replace("\t203\t", "\t16\t"))
    with pytest.raises(InputError, match=r"DO_SET_ROI_LOCATION has position \(1.0, 200.0\) outside"):
        parse_waypoints(text.replace("\t203\t", "\t195\t"))  # a DO_ command that goes to a position
    with pytest.raises(InputError, match=r"beyond .* which MISSION_ITEM_INT cannot carry"):
        parse_waypoints(text.replace("\t1\t200\t", "\t1\t300\t").replace("\t203\t", "\t183\t"))
    # a camera command's x/y go as whole numbers (as ArduPilot reads them), past 214.7 too
    assert parse_waypoints(text.replace("\t1\t200\t", "\t1\t300\t")).items[1].lon_deg == 300.0


def test_what_a_format_cannot_number_is_said_in_the_missions_terms() -> None:
    """Found by an audit: these errors named the copy read back ("the .waypoints file, line 65538")."""
    many = Mission(
        MissionItem(16, 0, 43.1, 5.9), tuple(MissionItem(16, 3, 43.1, 5.9, -5.0) for _ in range(65535))
    )
    with pytest.raises(ConversionLoss, match=r"the mission has 65,536 items \(home included\)"):
        waypoints_text(many)
    home_jump = Mission(
        MissionItem(16, 0, 43.1, 5.9), (MissionItem(177, 2, 0.0, 0.0, 0.0, (0.0, 1.0, 0.0, 0.0)),)
    )
    with pytest.raises(
        ConversionLoss, match="mission item 1: DO_JUMP to item 0, which is not a mission item"
    ):
        plan_text(home_jump, cruise_speed_mps=1.5)


def test_what_a_plan_cannot_hold_as_a_number_is_refused_in_words() -> None:
    """Found by an audit: a fence circle of NaN radius and a rally point of NaN altitude (read from
    a .waypoints) crashed the JSON writer ("a bug in auvmission"), and a DO_JUMP to NaN was
    written as null, a file QGroundControl refuses ("Could not find doJumpId")."""
    home = MissionItem(16, 0, 41.18, -8.71)
    circle = MissionItem(5004, 0, 41.18, -8.71, 0.0, (math.nan, 0.0, 0.0, 0.0))
    with pytest.raises(ConversionLoss, match=r"^fence item 0: a circle whose radius \(param1\) is nan"):
        plan_text(Mission(home, (), fence=(circle,)), cruise_speed_mps=1.5)
    rally = MissionItem(5100, 2, 41.18, -8.71, math.nan)
    with pytest.raises(ConversionLoss, match=r"^rally point 0: its position \(41.18, -8.71, altitude nan\)"):
        plan_text(Mission(home, (), rally=(rally,)), cruise_speed_mps=1.5)
    jump = MissionItem(177, 2, 0.0, 0.0, 0.0, (math.nan, 1.0, 0.0, 0.0))
    with pytest.raises(
        ConversionLoss, match="mission item 1: DO_JUMP to item nan, which is not a mission item"
    ):
        plan_text(Mission(home, (jump,)), cruise_speed_mps=1.5)


def test_a_plan_item_whose_shown_altitude_is_not_its_param7_is_warned_about() -> None:
    """QGroundControl shows ``Altitude`` and uploads param7: a file where they differ is read as
    uploaded (param7), with a warning; the plans auvmission writes never differ."""
    item = {**_simple(), "AltitudeMode": 1, "Altitude": -40.0, "AMSLAltAboveTerrain": None}
    with pytest.warns(AuvMissionWarning, match=r"AltitudeMode 1 and Altitude -40.0 .* param7 -10.0"):
        mission = parse_plan(_plan([item]))
    assert mission.items[0].alt_m == -10.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parse_plan(_plan([{**item, "Altitude": -10.0}]))
    # found by an audit: the terrain modes were never compared; 4 sends Altitude in frame 10, 3
    # sends AMSLAltAboveTerrain in an absolute frame
    terrain = {**item, "AltitudeMode": 4, "Altitude": 5.0}
    with pytest.warns(
        AuvMissionWarning, match=r"AltitudeMode 4 and Altitude 5.0 .* frame 3 and param7 -10.0"
    ):
        parse_plan(_plan([terrain]))
    above = {**item, "AltitudeMode": 3, "Altitude": 5.0, "AMSLAltAboveTerrain": 7.5}
    with pytest.warns(AuvMissionWarning, match=r"AltitudeMode 3 and AMSLAltAboveTerrain 7.5 .* frame 3 and"):
        parse_plan(_plan([above]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sent = {**above, "frame": 0, "params": [*above["params"][:6], 7.5]}
        assert parse_plan(_plan([sent])).items[0].alt_m == 7.5
        parse_plan(_plan([{**terrain, "frame": 10, "params": [*terrain["params"][:6], 5.0]}]))
        parse_plan(_plan([{**item, "AltitudeMode": 3}]))  # above the terrain: another number
        read_mission(Path(__file__).parent.parent / "samples" / "reference-plan" / "mission.plan")


# --- what a .plan holds of home, rally points and the fence return point ---------------------

_TWO_WAYPOINTS = (
    "1\t0\t3\t16\t0\t0\t0\t0\t43.296\t5.361\t-6\t1\n2\t0\t3\t16\t0\t0\t0\t0\t43.297\t5.362\t-6\t1\n"
)


@pytest.mark.parametrize(
    ("home_line", "said"),
    [
        ("0\t1\t0\t0\t0\t0\t0\t0\t43.295\t5.36\t12.34\t1", None),  # Mission Planner's command 0
        (
            "0\t1\t5\t22\t0\t0\t0\t0\t43.295\t5.36\t12.34\t1",
            "home's command 22, frame 5 (written as 0, the same)",
        ),
        ("0\t1\t3\t16\t5\t0\t0\t0\t43.295\t5.36\t12.34\t1", "home's frame 3, params"),
        ("0\t1\t0\t0\t0\t0\t0\t0\t43.295\t5.36\tnan\t1", "home's unknown altitude (nan; written as 0)"),
    ],
    ids=["command-0", "takeoff-frame-5", "frame-3-param1", "nan-altitude"],
)
def test_other_tools_home_lines_convert_to_a_plan_at_their_position(
    tmp_path: Path, home_line: str, said: str | None
) -> None:
    """A home line's command, frame and params change nothing the vehicle does (it sets its own
    home; QGroundControl and pymavlink read only the line's position): a .plan keeps the position
    and altitude, and says what else it does not keep. The mission items are kept exactly."""
    source = tmp_path / "m.waypoints"
    source.write_text(f"QGC WPL 110\n{home_line}\n{_TWO_WAYPOINTS}")
    original = read_mission(source)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        write_mission(tmp_path / "m.plan", original, cruise_speed_mps=1.5)
    messages = [str(w.message) for w in caught]
    assert (messages == []) if said is None else any(said in m for m in messages), messages
    copy = read_mission(tmp_path / "m.plan")
    assert (copy.home.lat_deg, copy.home.lon_deg) == (43.295, 5.36)
    assert copy.home.alt_m == (0.0 if "nan" in home_line else 12.34)
    assert copy.items == original.items


def test_ardupilot_rally_points_and_a_fence_return_point_convert_to_a_plan(tmp_path: Path) -> None:
    """ArduPilot sends rally points in frame 6 (the same height as 3) and pymavlink saves a fence
    return point in frame 0 with autocontinue 0: a .plan keeps their positions and altitudes."""
    rally = tmp_path / "rally.txt"
    rally.write_text(
        "QGC WPL 110\n0\t0\t6\t5100\t0\t0\t0\t0\t43.2955\t5.3605\t15\t1\n"
        "1\t0\t6\t5100\t0\t0\t0\t0\t43.2965\t5.3615\t20\t1\n"
    )
    with pytest.warns(AuvMissionWarning, match=r"rally point's frame 6 \(written as 3, the same\)"):
        write_mission(tmp_path / "rally.plan", read_mission(rally), cruise_speed_mps=1.5)
    assert [(r.frame, r.lat_deg, r.alt_m) for r in read_mission(tmp_path / "rally.plan").rally] == [
        (3, 43.2955, 15.0),
        (3, 43.2965, 20.0),
    ]
    fence = tmp_path / "fence.txt"
    vertices = "".join(
        f"{k}\t0\t0\t5001\t4\t0\t0\t0\t{lat}\t{lon}\t0\t0\n"
        for k, (lat, lon) in enumerate(
            [(43.294, 5.359), (43.299, 5.359), (43.299, 5.365), (43.294, 5.365)], 1
        )
    )
    fence.write_text("QGC WPL 110\n0\t0\t0\t5000\t0\t0\t0\t0\t43.2955\t5.3605\t0\t0\n" + vertices)
    with pytest.warns(AuvMissionWarning, match=r"fence return point's frame 0, autocontinue 0"):
        write_mission(tmp_path / "fence.plan", read_mission(fence), cruise_speed_mps=1.5)
    back = read_mission(tmp_path / "fence.plan").fence
    assert [(f.command, f.lat_deg, f.lon_deg) for f in back][-1] == (5000, 43.2955, 5.3605)
    assert len(back) == 5


def test_a_rally_point_above_sea_level_is_not_written_as_above_home(tmp_path: Path) -> None:
    """Frame 0 is another height than a .plan's rally points (above home): refused, not moved."""
    rally = tmp_path / "rally.txt"
    rally.write_text("QGC WPL 110\n0\t0\t0\t5100\t0\t0\t0\t0\t43.2955\t5.3605\t15\t1\n")
    with pytest.raises(ConversionLoss, match=r"rally point 0: frame 3 instead of 0"):
        write_mission(tmp_path / "rally.plan", read_mission(rally), cruise_speed_mps=1.5)
    assert not (tmp_path / "rally.plan").exists()


def test_geojson_puts_no_point_at_null_island_for_here_or_a_do_command(tmp_path: Path) -> None:
    """Found by an audit: a NAV_LOITER_UNLIM at 0, 0 (ArduPilot's "here") and a DO_SET_RELAY in
    frame 3 got a Point [0, 0], off West Africa in a GIS. A DO_SET_ROI_LOCATION keeps its point."""
    mission = Mission(
        MissionItem(16, 0, 43.1, 5.9),
        (
            MissionItem(16, 3, 43.101, 5.9, -10.0),
            MissionItem(181, 3, 0.0, 0.0, 0.0, (0.0, 1.0, 0.0, 0.0)),
            MissionItem(195, 3, 43.102, 5.901, 0.0),
            MissionItem(17, 3, 0.0, 0.0, -10.0),
        ),
    )
    features = json.loads(geojson_text(mission))["features"]
    points = [
        f["geometry"] and f["geometry"]["coordinates"] for f in features if f["properties"]["role"] == "item"
    ]
    assert points == [[5.9, 43.1], [5.9, 43.101], None, [5.901, 43.102], None]
    assert parse_geojson_mission(geojson_text(mission)) == mission


def test_a_plan_items_null_x_y_are_read_as_zero_where_the_command_goes_nowhere() -> None:
    """Found by an audit: QGroundControl writes a NaN param as null, also in x/y; MISSION_ITEM_INT
    cannot carry NaN there, and MAVSDK's import reads it as 0. A command that goes to no position
    is read so, with a warning; one that goes somewhere is still refused."""
    speed = _simple(command=178, frame=2, params=(1, 1.5, -1, 0, None, None, 0))
    with pytest.warns(AuvMissionWarning, match=r"null x/y \(param5/param6\) are read as 0"):
        mission = parse_plan(_plan([speed]))
    assert (mission.items[0].lat_deg, mission.items[0].lon_deg) == (0.0, 0.0)
    with pytest.raises(InputError, match="x/y"):
        parse_plan(_plan([_simple(params=(0, 0, 0, 0, None, None, -10.0))]))


def _wp(lat: float, command: int = 16) -> MissionItem:
    return MissionItem(command, 3, lat, -8.76, -10.0)


@pytest.mark.parametrize(
    ("place", "command", "message"),
    [
        (
            "item",
            5100,
            r'item 2 \(role "item"\) is NAV_RALLY_POINT, a rally point: it goes under role "rally"',
        ),
        ("item", 5001, r'item 2 \(role "item"\) is NAV_FENCE_POLYGON_VERTEX_INCLUSION, a fence item'),
        (
            "fence",
            16,
            r'fence item 0 \(role "fence"\) is NAV_WAYPOINT, a mission item: it goes under role "item"',
        ),
        ("rally", 5003, r'rally item 0 \(role "rally"\) is NAV_FENCE_CIRCLE_INCLUSION, a fence item'),
    ],
    ids=["rally-as-item", "fence-as-item", "waypoint-as-fence", "circle-as-rally"],
)
def test_a_geojson_item_in_the_wrong_place_is_refused(place: str, command: int, message: str) -> None:
    """Found by an audit: a rally point or fence vertex under role "item" was read (and would be
    uploaded) as a mission item, and a waypoint under role "fence" as a fence item."""
    mission = Mission(_wp(41.2), (_wp(41.201), _wp(41.202)), rally=(MissionItem(5100, 3, 41.2, -8.76, 0.0),))
    doc = json.loads(geojson_text(mission))
    roles = [f["properties"]["role"] for f in doc["features"]]
    if place == "fence":  # a copy of item 1 as the file's one fence item
        doc["features"].append(json.loads(json.dumps(doc["features"][1])))
        doc["features"][-1]["properties"].update(role="fence", seq=0)
        k = len(doc["features"]) - 1
    else:
        k = roles.index(place) + (2 if place == "item" else 0)
    doc["features"][k]["properties"]["command"] = command
    with pytest.raises(InputError, match=message):
        parse_mission_text(json.dumps(doc), ".geojson", source="m.geojson")


def test_a_plan_s_rally_point_among_its_mission_items_is_refused() -> None:
    mission = Mission(MissionItem(16, 0, 41.2, -8.76, 0.0), (_wp(41.201), _wp(41.202)))
    doc = json.loads(plan_text(mission, cruise_speed_mps=1.5))
    doc["mission"]["items"][1]["command"] = 5100
    with pytest.raises(
        InputError,
        match=r"item 2 \(mission.items\) is NAV_RALLY_POINT, a rally point: it goes under rallyPoints",
    ):
        parse_mission_text(json.dumps(doc), ".plan", source="m.plan")


def test_a_conversion_s_refusal_says_it_is_the_file_written_that_cannot_keep_it() -> None:
    """Found by an audit: a fence circle of radius 0 was refused as "the .plan file, geoFence,
    circle 2: radius must be positive" (read as a fault of some .plan input), and an inclusion
    group as "0.0 instead of 1.0" (read as the input's group being 0)."""
    from auvmission.formats import mission_text

    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    circle = Mission(home, fence=(MissionItem(5004, 0, 41.2, -8.76, 0.0, (0.0, 0.0, 0.0, 0.0)),))
    with pytest.raises(
        ConversionLoss,
        match=r"^a \.plan file cannot keep this mission: fence item 0: a circle whose radius \(param1\) is 0",
    ):
        mission_text(circle, ".plan", cruise_speed_mps=1.5)
    square = [(41.19, -8.77), (41.21, -8.77), (41.21, -8.75), (41.19, -8.75)]
    grouped = Mission(
        home, fence=tuple(MissionItem(5001, 0, la, lo, 0.0, (4.0, 1.0, 0.0, 0.0)) for la, lo in square)
    )
    with pytest.raises(
        ConversionLoss,
        match=r"\(read back, it would hold\): fence item 0: inclusion group \(param2\) 0.0 instead of 1.0",
    ):
        mission_text(grouped, ".plan", cruise_speed_mps=1.5)
