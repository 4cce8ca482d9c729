"""MAVLink on the wire: x/y as MISSION_ITEM_INT carries them, the mission types of a mission, the
result codes in words, and items compared as the vehicle holds them."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvmission.build import waypoint
from auvmission.errors import InputError
from auvmission.items import (
    FENCE_POLYGON_VERTEX_INCLUSION,
    FRAME_MISSION,
    HOME_COMMANDS,
    NAV_WAYPOINT,
    RALLY_POINT,
    Mission,
    MissionItem,
)
from auvmission.wire import (
    compare,
    compare_items,
    mav,
    mission_parts,
    result_message,
    sendable_parts,
    sends_home,
    wire_xy,
)

HOME = MissionItem(16, 0, 43.0, 5.0, 0.0)


def test_wire_xy_scales_degrees_but_not_mission_frame_numbers() -> None:
    assert wire_xy(waypoint(43.1234567, -5.7654321, 10.0, acceptance_m=2.0)) == (431234567, -57654321)
    assert wire_xy(MissionItem(203, FRAME_MISSION, 1.0, 0.0, 0.0)) == (1, 0)
    with pytest.raises(InputError, match="whole number"):
        wire_xy(MissionItem(203, FRAME_MISSION, 1.5, 0.0, 0.0))


def test_a_mission_is_sent_as_its_mission_types() -> None:
    fence = (MissionItem(FENCE_POLYGON_VERTEX_INCLUSION, 0, 43.0, 5.0, 0.0, (3.0, 0.0, 0.0, 0.0)),) * 3
    rally = (MissionItem(RALLY_POINT, 3, 43.0, 5.0, 0.0),)
    mission = Mission(HOME, (waypoint(43.001, 5.0, 10.0, acceptance_m=2.0),), fence, rally)
    parts = mission_parts(mission)
    assert {k: len(v) for k, v in parts.items()} == {"mission": 2, "fence": 3, "rally": 1}
    assert list(mission_parts(mission, "fence")) == ["fence"]
    with pytest.raises(InputError, match="holds no rally items"):
        mission_parts(Mission(HOME), "rally")
    with pytest.raises(InputError, match="is not one of mission, fence, rally"):
        mission_parts(mission, "geofence")
    bad = Mission(HOME, (MissionItem(203, FRAME_MISSION, 0.5, 0.0, 0.0),))
    with pytest.raises(InputError, match="mission item 1: "):
        sendable_parts(bad)


def test_result_codes_in_words() -> None:
    item = waypoint(43.0, 5.0, 10.0, acceptance_m=2.0)
    assert "NO_SPACE" in result_message(mav.MAV_MISSION_NO_SPACE, count=700)
    text = result_message(mav.MAV_MISSION_INVALID_PARAM2, count=3, item=item, seq=2)
    assert text == "the vehicle rejected param2 = 2 of item 2 (NAV_WAYPOINT) (INVALID_PARAM2)"


def test_items_compare_as_the_vehicle_holds_them() -> None:
    sent = [HOME, waypoint(43.001, 5.0, 10.1, acceptance_m=2.0)]
    as_float32 = [
        HOME,
        MissionItem(16, 3, 43.001, 5.0, float(np.float32(-10.1)), (0.0, 2.0, 0.0, 0.0)),
    ]
    assert compare_items(sent, as_float32, skip_first=False) == []
    nan_yaw = MissionItem(16, 3, 43.0, 5.0, -5.0, (0.0, 2.0, 0.0, math.nan))
    assert compare_items([nan_yaw], [nan_yaw], skip_first=False) == []  # NaN equals NaN
    moved = [HOME, waypoint(43.0011, 5.0, 10.1, acceptance_m=2.0)]
    (problem,) = compare_items(sent, moved, skip_first=False)
    assert problem.startswith("item 1: x/y")
    assert compare_items(sent, sent[:1], skip_first=False) == ["the vehicle holds 1 items, 2 were sent"]
    # found by an audit: PX4 returns a waypoint of frame 3 in frame 6, its _INT twin (the same
    # altitude); another frame is still a difference
    as_px4 = [HOME, dataclasses.replace(sent[1], frame=6)]
    assert compare_items(sent, as_px4, skip_first=False) == []
    (other,) = compare_items(sent, [HOME, dataclasses.replace(sent[1], frame=5)], skip_first=False)
    assert other == "item 1: frame 5 instead of 3"


@st.composite
def _missions(draw: st.DrawFn) -> Mission:
    """Missions with a home line of any of the commands files hold at item 0 (set or unset), a
    few items, fence vertices and rally points."""
    command = draw(st.sampled_from([0, NAV_WAYPOINT, 22, 178, 183]))
    lat, lon = draw(st.sampled_from([(0.0, 0.0), (41.2, -8.7), (-34.9, -54.9)]))
    home = MissionItem(command, 0, lat, lon, 0.0)
    point = st.builds(
        lambda a, b: MissionItem(NAV_WAYPOINT, 3, 41.2 + a, -8.7 + b, -10.0),
        st.floats(-0.01, 0.01),
        st.floats(-0.01, 0.01),
    )
    items = tuple(draw(st.lists(point, max_size=4)))
    fence = tuple(
        MissionItem(5003, 0, 41.2, -8.7, 0.0, (100.0, 0.0, 0.0, 0.0)) for _ in range(draw(st.integers(0, 1)))
    )
    rally = tuple(MissionItem(5100, 3, 41.2, -8.7, 0.0) for _ in range(draw(st.integers(0, 2))))
    return Mission(home, items, fence, rally)


@settings(max_examples=200, deadline=None)
@given(_missions())
def test_a_vehicle_that_is_not_ardupilot_gets_the_same_parts_without_a_home_line(mission: Mission) -> None:
    """What goes to PX4 or a generic autopilot is what goes to ArduPilot, less item 0 where it
    is a home line (and only then), the fence and rally points unchanged; each compares equal
    with what was sent to it."""
    ardu = mission_parts(mission, ardupilot=True)
    other = mission_parts(mission, ardupilot=False)
    for name in ("fence", "rally"):
        assert ardu.get(name) == other.get(name)
    if mission.home.command in HOME_COMMANDS:
        assert ardu.keys() == other.keys()
        if "mission" in ardu:
            assert other["mission"] == ardu["mission"][1:]
    else:  # item 0 is no home line: a mission item there, sent whatever else the file holds
        assert other["mission"] == list(mission.all_items)
    assert compare(mission, other.get("mission", []), ardupilot=False) == []
    assert sends_home(mission, False) == (mission.home.command not in HOME_COMMANDS)
    assert sends_home(mission, True)


def test_a_loiter_s_direction_is_the_sign_of_the_float32_the_wire_carries() -> None:
    """Found by an audit: a LOITER_TIME with param3 = -1e-46 (or a NAV_LAND with param4 of
    -1e-46) is -0.0 on the wire, so ArduPilot keeps it clockwise (+1); the verify called the
    faithful upload changed. -FLT_EPSILON is negative to ArduPilot's ``is_negative``."""
    from auvmission.wire import FLT_EPSILON

    home = MissionItem(16, 0, 43.0, 5.0, 0.0)
    sent = [home, MissionItem(19, 3, 43.0, 5.0, -5.0, (30.0, 0.0, -1e-46, 1e-46))]
    back = [home, MissionItem(19, 3, 43.0, 5.0, -5.0, (30.0, 0.0, 1.0, 0.0))]
    assert compare_items(sent, back, skip_first=True, ardupilot_kind="mission") == []
    for p4, held in ((-1e-46, 1.0), (-FLT_EPSILON, -1.0)):
        land = [home, MissionItem(21, 3, 43.0, 5.0, 0.0, (0.0, 0.0, 0.0, p4))]
        stored = [home, MissionItem(21, 3, 43.0, 5.0, 0.0, (0.0, 0.0, 0.0, held))]
        assert compare_items(land, stored, skip_first=True, ardupilot_kind="mission") == [], p4
