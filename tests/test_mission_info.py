"""auvmission.mission_info: what ``info`` says of a mission, typed; an empty mission has nothing
to fly; the dictionary is ``info --json``'s."""

from __future__ import annotations

from pathlib import Path

import pytest

from auvmission.config import MissionConfig
from auvmission.errors import InputError
from auvmission.formats import read_mission
from auvmission.items import FRAME_GLOBAL_RELATIVE_ALT, NAV_WAYPOINT, Mission, MissionItem
from auvmission.mission_info import describe_mission

PLAN = Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.waypoints"


def test_a_planned_mission() -> None:
    mission = read_mission(PLAN)
    info = describe_mission(mission, MissionConfig())
    assert info.items == len(mission) and info.summary is not None
    assert sum(n for _, n in info.commands) == len(mission.items)
    assert dict(info.commands)["NAV_WAYPOINT"] > 10
    assert info.depth_min_m is not None and 0 < info.depth_min_m <= info.depth_max_m
    data = info.to_dict()
    assert data["depth_m"] == {"min": info.depth_min_m, "max": info.depth_max_m}
    assert data["length_m"] == info.length_m > 1000.0 and data["fixes"] == info.fixes > 0
    assert list(data)[:5] == ["home", "commands", "fence_items", "rally_points", "depth_m"]


def test_a_mission_with_nothing_to_fly() -> None:
    home = MissionItem(NAV_WAYPOINT, 0, 43.0, 5.0, 0.0)
    info = describe_mission(Mission(home, ()), MissionConfig())
    assert info.summary is None and info.length_m == 0.0 and info.fixes == 0 and info.unsupported == ()
    data = info.to_dict()
    assert data["items"] == info.items
    # a script reads the same keys whatever the file holds: nothing to fly is within the budgets
    assert set(data) == set(describe_mission(read_mission(PLAN), MissionConfig()).to_dict())
    assert data["feasibility"]["feasible"] and data["feasibility"]["items_ok"]


def test_depths_above_the_surface_are_not_depths() -> None:
    home = MissionItem(NAV_WAYPOINT, 0, 43.0, 5.0, 0.0)
    up = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, 43.001, 5.0, 5.0)
    generic = MissionConfig().replace("vehicle", profile="generic")
    info = describe_mission(Mission(home, (up,)), generic)
    assert info.depth_min_m is None and info.depth_max_m is None
    # ArduSub skips a waypoint above home (check's bad-altitude): this mission would not move
    with pytest.raises(InputError, match="ArduSub skips every item that would move it"):
        describe_mission(Mission(home, (up,)), MissionConfig())


def test_the_depth_range_is_of_the_items_the_vehicle_flies() -> None:
    """Found by an audit: a frame-0 waypoint at 50 m, which ArduSub skips (and ``info`` leaves out
    of the length and time), still gave the depth range its 50 m."""
    home = MissionItem(NAV_WAYPOINT, 0, 41.2034577, -8.76309, 0.0)
    wp = [
        MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, 41.204 + 5e-4 * k, -8.763, -10.0)
        for k in range(3)
    ]
    skipped = MissionItem(NAV_WAYPOINT, 0, 41.2045, -8.763, -50.0)
    info = describe_mission(Mission(home, (wp[0], skipped, wp[1], wp[2])), MissionConfig())
    assert (info.depth_min_m, info.depth_max_m) == (10.0, 10.0)
    assert info.summary is not None and any("skipped" in why for _, why in info.summary.unsupported)


@pytest.mark.parametrize("profile", ["generic", "ardusub"])
def test_every_file_of_a_plan_has_its_reports_length(tmp_path: Path, profile: str) -> None:
    """Found by an audit: with the generic profile a surfacing's ascent waypoint lies exactly the
    acceptance radius from the waypoint before it, and the lat/lon rounding of each file decided
    whether that leg was 2 m long or 0 m: one plan's length was 5,269 m in report.json, 5,263 m
    in ``info`` of its .waypoints and 5,267 m of its .plan."""
    import json

    from click.testing import CliRunner

    from cli.main import main

    samples = Path(__file__).resolve().parent.parent / "samples"
    text = (samples / "reference" / "mission.toml").read_text()
    cfg = tmp_path / "m.toml"
    cfg.write_text(text.replace('profile = "ardusub"', f'profile = "{profile}"'))
    out = tmp_path / "out"
    runner = CliRunner()
    area = str(samples / "diagonal-strip.geojson")
    args = ["plan", area, "--config", str(cfg), "--no-optimize", "-o", str(out), "--json"]
    planned = runner.invoke(main, args)
    assert planned.exit_code == 0, planned.output
    report = json.loads(planned.stdout)
    assert report["fixes"] > 0
    for name in ("mission.waypoints", "mission.plan", "mission.geojson"):
        info = runner.invoke(main, ["info", str(out / name), "--config", str(cfg), "--json"])
        assert info.exit_code == 0, info.output
        found = json.loads(info.stdout)
        assert found["length_m"] == pytest.approx(report["length_m"], abs=0.01), name
        assert found["duration_s"] == pytest.approx(report["duration_s"], abs=0.01), name


@pytest.mark.parametrize(
    ("command", "frame", "profile", "why"),
    [
        (NAV_WAYPOINT, 1, "ardusub", "ArduSub skips it"),
        (NAV_WAYPOINT, 77, "ardusub", "ArduSub skips it"),
        (NAV_WAYPOINT, 1, "generic", "its frame is no global position"),
        (82, FRAME_GLOBAL_RELATIVE_ALT, "ardusub", "ArduSub skips every item .*item 1, NAV_SPLINE"),
    ],
    ids=["local-frame", "unknown-frame", "local-frame-generic", "spline"],
)
def test_a_mission_whose_moves_go_nowhere_is_refused_not_called_0_km(
    command: int, frame: int, profile: str, why: str
) -> None:
    """Found by an audit: waypoints in a local or unknown frame were 0 km, 0 min and feasible
    to ``info`` (an all-spline mission was said to move nowhere)."""
    home = MissionItem(NAV_WAYPOINT, 0, 41.2, -8.76, 0.0)
    moves = tuple(MissionItem(command, frame, 41.2 + k * 1e-3, -8.76, -10.0) for k in (1, 2))
    config = MissionConfig().replace("vehicle", profile=profile)
    with pytest.raises(InputError, match=rf"^the mission moves nowhere: .*{why}"):
        describe_mission(Mission(home, moves), config)


def test_a_mission_of_commands_that_move_to_no_position_of_their_own_is_nothing_to_fly() -> None:
    """A DO command ArduSub ignores, or an RTL, gives no position to go to: such a mission is
    not refused as one whose moves go nowhere."""
    home = MissionItem(NAV_WAYPOINT, 0, 41.2, -8.76, 0.0)
    items = (MissionItem(203, 2, 0.0, 0.0, 0.0), MissionItem(20, 2, 0.0, 0.0, 0.0))  # DIGICAM, RTL
    info = describe_mission(Mission(home, items), MissionConfig())
    assert info.length_m == 0.0
