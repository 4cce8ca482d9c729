"""Mission items: the MAVLink numbers and names (checked against pymavlink's ardupilotmega
dialect, which holds the common one), the item's own checks, and the layout of a built mission."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as dialect  # common plus ArduPilot's commands

from auvmission import item_rules, items
from auvmission.build import build_mission, surfacing_items, waypoint
from auvmission.config import PayloadConfig
from auvmission.errors import InputError
from auvmission.items import (
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_WAYPOINT,
    Mission,
    MissionItem,
    command_name,
    great_circle_m,
)

#: Our constant name -> MAVLink's MAV_CMD name, where they differ (the fence and rally commands
#: are NAV_ commands in MAVLink).
MAVLINK_NAME = {
    "FENCE_RETURN_POINT": "NAV_FENCE_RETURN_POINT",
    "FENCE_POLYGON_VERTEX_INCLUSION": "NAV_FENCE_POLYGON_VERTEX_INCLUSION",
    "FENCE_POLYGON_VERTEX_EXCLUSION": "NAV_FENCE_POLYGON_VERTEX_EXCLUSION",
    "FENCE_CIRCLE_INCLUSION": "NAV_FENCE_CIRCLE_INCLUSION",
    "FENCE_CIRCLE_EXCLUSION": "NAV_FENCE_CIRCLE_EXCLUSION",
    "RALLY_POINT": "NAV_RALLY_POINT",
}
COMMAND_PREFIXES = ("NAV_", "DO_", "CONDITION_", "FENCE_", "RALLY_")


def _commands(module) -> dict[str, int]:
    return {
        name: value
        for name, value in vars(module).items()
        if name.startswith(COMMAND_PREFIXES) and isinstance(value, int) and not name.endswith("_FRAMES")
    }


@pytest.mark.parametrize("module", [items, item_rules], ids=lambda m: m.__name__)
def test_command_numbers_are_pymavlinks(module) -> None:
    found = _commands(module)
    assert len(found) >= 15
    for name, value in found.items():
        assert getattr(dialect, f"MAV_CMD_{MAVLINK_NAME.get(name, name)}") == value, name


def test_command_names_are_pymavlinks() -> None:
    for value, name in items.COMMAND_NAMES.items():
        assert dialect.enums["MAV_CMD"][value].name == f"MAV_CMD_{name}"
    # every listed command is named, and the others are named by pymavlink
    assert set(items.COMMAND_NAMES) == set(_commands(items).values())
    assert command_name(203) == "DO_DIGICAM_CONTROL"
    assert command_name(65000) == "MAV_CMD 65000"


def test_frame_numbers_are_pymavlinks() -> None:
    frames = {n: v for n, v in vars(items).items() if n.startswith("FRAME_") and isinstance(v, int)}
    assert len(frames) == 7
    for name, value in frames.items():
        assert getattr(dialect, f"MAV_{name}") == value, name


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"params": (0.0, 0.0, 0.0)}, "needs 4 params, has 3"),
        ({"alt_m": math.inf}, "infinite parameter"),
        ({"lat_deg": math.nan}, "x/y .* NaN"),
        ({"lat_deg": 91.0}, "outside lat"),
        ({"alt_m": math.nan}, "altitude is NaN"),
        # found by an audit: read and converted, then unsendable (struct.pack of a float32)
        ({"params": (1e308, 0.0, 0.0, 0.0)}, r"param1 = 1e\+308, beyond the \+-3.4e38"),
        ({"params": (0.0, 0.0, 0.0, -3.5e38)}, "param4 = -3.5e.38, beyond"),
        ({"alt_m": 4e38}, "z = 4e.38, beyond"),
    ],
    ids=["three-params", "infinite", "nan-xy", "lat-91", "nan-alt", "param-1e308", "param4", "z"],
)
def test_mission_item_refuses_what_mavlink_cannot_carry(kwargs, match: str) -> None:
    with pytest.raises(InputError, match=match):
        MissionItem(NAV_WAYPOINT, **kwargs)


def test_the_largest_float32_is_carried() -> None:
    assert MissionItem(NAV_WAYPOINT, params=(items.FLOAT32_MAX, 0.0, 0.0, 0.0)).params[0] > 3.4e38
    assert struct.unpack("<f", struct.pack("<f", items.FLOAT32_MAX))[0] == items.FLOAT32_MAX


def test_waypoint_is_minus_depth_and_terrain_is_above_the_seabed() -> None:
    item = waypoint(43.0, 5.0, 12.5, acceptance_m=2.0)
    assert (item.command, item.frame, item.alt_m, item.params[1]) == (NAV_WAYPOINT, 3, -12.5, 2.0)
    above = waypoint(43.0, 5.0, 12.5, acceptance_m=2.0, terrain_alt_m=8.0)
    assert (above.frame, above.alt_m) == (items.FRAME_GLOBAL_TERRAIN_ALT, 8.0)
    with pytest.raises(InputError, match="above the terrain must be >= 0"):
        waypoint(43.0, 5.0, 12.5, acceptance_m=2.0, terrain_alt_m=-1.0)


@pytest.mark.parametrize(
    ("profile", "first"), [("ardusub", NAV_LAND), ("generic", NAV_WAYPOINT)], ids=["ardusub", "generic"]
)
def test_surfacing_is_up_hold_down(profile: str, first: int) -> None:
    up, hold, down = surfacing_items(43.0, 5.0, 20.0, profile=profile, wait_s=60.0, acceptance_m=2.0)
    assert (up.command, up.alt_m) == (first, 0.0)
    assert (hold.command, hold.params[0], hold.alt_m) == (NAV_LOITER_TIME, 60.0, 0.0)
    assert (down.command, down.alt_m) == (NAV_WAYPOINT, -20.0)
    with pytest.raises(InputError, match="vehicle profile = 'glider' is not valid"):
        surfacing_items(43.0, 5.0, 20.0, profile="glider", wait_s=60.0, acceptance_m=2.0)


def test_build_mission_layout() -> None:
    lat, lon = np.array([43.0, 43.001, 43.002]), np.array([5.0, 5.0, 5.001])
    mission = build_mission(
        lat, lon, np.full(3, 10.0), {1}, speed_mps=1.5, profile="ardusub", wait_s=30.0, acceptance_m=2.0
    )
    commands = [it.command for it in mission.all_items]
    # home, speed, wp0, wp1 + surfacing (3), wp2, the last surfacing (NAV_LAND)
    assert commands == [16, 178, 16, 16, NAV_LAND, NAV_LOITER_TIME, 16, 16, NAV_LAND]
    assert (mission.home.lat_deg, mission.home.lon_deg, mission.home_set) == (43.0, 5.0, True)
    assert mission.items[0].params[1] == 1.5
    relay = PayloadConfig(sonar_control="relay")
    logged = build_mission(
        lat,
        lon,
        np.full(3, 10.0),
        set(),
        speed_mps=1.5,
        profile="ardusub",
        wait_s=30.0,
        acceptance_m=2.0,
        sonar_leg=np.array([True, True]),
        payload=relay,
    )
    switches = [it.params[1] for it in logged.items if it.command == items.DO_SET_RELAY]
    assert switches == [1.0, 0.0]  # on after the first waypoint, off at the end


def test_great_circle_and_an_unset_home() -> None:
    assert great_circle_m(0.0, 0.0, 0.0, 1.0) == pytest.approx(
        2 * math.pi * items.EARTH_RADIUS_M / 360, rel=1e-12
    )
    assert not Mission().home_set and Mission().is_empty and len(Mission()) == 1
