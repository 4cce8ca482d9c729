"""MAVLink on the wire: x/y as MISSION_ITEM_INT carries them, the mission types of a mission, the
result codes in words, and items compared as the vehicle holds them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvmission.build import waypoint
from auvmission.errors import InputError
from auvmission.items import (
    FENCE_POLYGON_VERTEX_INCLUSION,
    FRAME_MISSION,
    RALLY_POINT,
    Mission,
    MissionItem,
)
from auvmission.wire import compare_items, mav, mission_parts, result_message, sendable_parts, wire_xy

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
