"""The mission checker: each rule found in a hand-made mission, and nothing on a clean one."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from auvmission.check import check_mission, check_timeline
from auvmission.config import MissionConfig
from auvmission.config_file import config_from_dict
from auvmission.findings import Finding, has_errors
from auvmission.item_rules import check_items
from auvmission.items import (
    DO_CHANGE_SPEED,
    DO_JUMP,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_GLOBAL_TERRAIN_ALT,
    FRAME_MISSION,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_LOITER_TURNS,
    NAV_LOITER_UNLIM,
    NAV_SPLINE_WAYPOINT,
    NAV_WAYPOINT,
    Mission,
    MissionItem,
)
from auvmission.navigation import navigation_model
from auvmission.projection import Projection
from auvmission.timeline import build_timeline

SAMPLES = Path(__file__).resolve().parent.parent / "samples"
LAT, LON = 41.205, -8.760  # off Leixoes, on the sample slope grid
HOME = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL, LAT, LON, 0.0)


def wp(
    dlat: float, depth_m: float, *, frame: int = FRAME_GLOBAL_RELATIVE_ALT, radius: float = 0.0
) -> MissionItem:
    return MissionItem(NAV_WAYPOINT, frame, LAT + dlat, LON, -depth_m, (0.0, radius, 0.0, 0.0))


def clean_items() -> list[MissionItem]:
    return [
        MissionItem(DO_CHANGE_SPEED, FRAME_MISSION, params=(1.0, 1.5, -1.0, 0.0)),
        wp(0.0, 10.0),
        wp(0.002, 10.0),
        MissionItem(NAV_LAND, FRAME_GLOBAL_RELATIVE_ALT, LAT + 0.002, LON, 0.0),
    ]


def codes(findings: list[Finding], seq: int | None = None) -> set[str]:
    return {f.code for f in findings if seq is None or f.seq == seq}


def test_a_clean_mission_has_no_finding() -> None:
    assert check_items(Mission(HOME, tuple(clean_items()))) == []


def mission_with(item: MissionItem) -> Mission:
    items = clean_items()
    items.insert(2, item)  # seq 3
    return Mission(HOME, tuple(items))


@pytest.mark.parametrize(
    ("item", "code", "severity"),
    [
        pytest.param(wp(0.001, -5.0), "bad-altitude", "error", id="relative-positive-altitude"),
        pytest.param(
            MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_TERRAIN_ALT, LAT, LON, -3.0),
            "bad-altitude",
            "error",
            id="terrain-negative",
        ),
        pytest.param(
            MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_TERRAIN_ALT, LAT, LON, 5.0),
            "terrain-frame",
            "warning",
            id="terrain-ok",
        ),
        pytest.param(
            MissionItem(NAV_WAYPOINT, FRAME_GLOBAL, LAT, LON, -10.0),
            "bad-frame",
            "error",
            id="absolute-frame",
        ),
        pytest.param(
            MissionItem(NAV_SPLINE_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -10.0),
            "ignored-command",
            "error",
            id="spline-ignored",
        ),
        pytest.param(MissionItem(203, FRAME_MISSION), None, None, id="digicam-run-by-library"),
        pytest.param(
            MissionItem(NAV_LOITER_TIME, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -10.0, (30.5, 0.0, 0.0, 0.0)),
            "hold-seconds",
            "warning",
            id="hold-in-whole-seconds",
        ),
        # found by an audit: said to be skipped in flight; ArduPilot refuses such an upload whole
        pytest.param(MissionItem(65000, FRAME_MISSION), "upload-unsupported", "error", id="unknown-command"),
        pytest.param(
            MissionItem(176, FRAME_MISSION), "upload-unsupported", "error", id="set-mode-not-stored"
        ),
        # found by an audit: passed clean; no ArduSub's start_command runs it, nor does the
        # mission library store it
        pytest.param(
            MissionItem(196, FRAME_MISSION), "upload-unsupported", "error", id="roi-wpnext-offset-not-run"
        ),
        # found by an audit: refused as an upload ArduPilot refuses, which only older ones do
        pytest.param(
            MissionItem(2000, FRAME_MISSION, params=(0, 2.0, 0, 0)),
            "camera-command",
            "warning",
            id="image-capture",
        ),
        pytest.param(
            MissionItem(531, FRAME_MISSION, params=(1, 50.0, 0, 0)),
            "camera-command",
            "warning",
            id="camera-zoom",
        ),
        # found by an audit: ArduSub circles whole turns and reads a radius stored in tens as metres
        pytest.param(
            MissionItem(NAV_LOITER_TURNS, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -10.0, (0.5, 0, 20.0, 0)),
            "loiter-turns",
            "warning",
            id="loiter-half-a-turn",
        ),
        pytest.param(
            MissionItem(NAV_LOITER_TURNS, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -10.0, (2.0, 0, 400.0, 0)),
            "loiter-radius",
            "warning",
            id="loiter-radius-in-tens",
        ),
        pytest.param(
            MissionItem(NAV_LOITER_TURNS, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -10.0, (2.0, 0, -255.0, 0)),
            None,
            None,
            id="loiter-kept-as-written",
        ),
        # found by an audit: `upload` refuses it (ArduPilot keeps no autocontinue); check was silent
        pytest.param(
            MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -10.0, autocontinue=False),
            "autocontinue",
            "warning",
            id="autocontinue-0",
        ),
        pytest.param(
            MissionItem(NAV_WAYPOINT, 1, LAT, LON, -10.0), "upload-frame", "error", id="local-ned-frame"
        ),
        pytest.param(
            MissionItem(31, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -5.0),
            "ignored-command",
            "error",
            id="loiter-to-alt",
        ),
        pytest.param(wp(0.001, 10.0, radius=3.0), "acceptance-radius", "warning", id="acceptance-radius"),
        pytest.param(
            MissionItem(DO_CHANGE_SPEED, FRAME_MISSION, params=(1.0, 0.0, -1, 0)),
            "param-range",
            "error",
            id="speed-0",
        ),
        pytest.param(  # found by an audit: an error, though flown as -1 (no change)
            MissionItem(DO_CHANGE_SPEED, FRAME_MISSION, params=(1.0, -5.0, -1, 0)),
            "param-range",
            "warning",
            id="speed-negative",
        ),
        pytest.param(
            MissionItem(183, FRAME_MISSION, params=(9.0, 5000.0, 0, 0)),
            "param-range",
            "error",
            id="servo-pwm",
        ),
        pytest.param(
            MissionItem(181, FRAME_MISSION, params=(0.5, 1.0, 0, 0)),
            "param-range",
            "error",
            id="relay-instance",
        ),
        pytest.param(
            MissionItem(183, FRAME_MISSION, params=(0.0, 1900.0, 0, 0)),
            "param-range",
            "error",
            id="servo-channel-0",
        ),
        pytest.param(
            MissionItem(183, FRAME_MISSION, params=(32.0, 1900.0, 0, 0)), None, None, id="servo-channel-32"
        ),
        pytest.param(
            MissionItem(DO_JUMP, FRAME_MISSION, params=(99.0, 1.0, 0, 0)),
            "param-range",
            "error",
            id="jump-target",
        ),
        pytest.param(
            MissionItem(NAV_LOITER_TIME, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, 0.0, (-5.0, 0, 0, 0)),
            "param-range",
            "error",
            id="negative-hold",
        ),
        pytest.param(  # found by an audit: refused as a hold time outside [0, 65535]
            MissionItem(93, FRAME_MISSION, params=(-1.0, 14.0, 30.0, 0.0)),
            "time-of-day",
            "warning",
            id="nav-delay-until-a-time-of-day",
        ),
        pytest.param(
            MissionItem(93, FRAME_MISSION, params=(0.0, 0.0, 0.0, 0.0)),
            "time-of-day",
            "warning",
            id="nav-delay-0-waits-for-midnight",
        ),
        pytest.param(
            MissionItem(93, FRAME_MISSION, params=(-1.0, -1.0, -1.0, -1.0)), None, None, id="no-delay"
        ),
        pytest.param(MissionItem(93, FRAME_MISSION, params=(90_000.0, 0, 0, 0)), None, None, id="long-delay"),
        pytest.param(wp(0.001, 150.0), "too-deep", "error", id="past-depth-rating"),
        pytest.param(
            MissionItem(NAV_LOITER_TIME, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, 0.0, (math.nan, 0, 0, 0)),
            "nan-param",
            "error",
            id="nan-hold-time",
        ),
        pytest.param(
            MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -5.0, (0, 0, 0, math.nan)),
            None,
            None,
            id="nan-yaw-unread",
        ),
    ],
)
def test_each_rule_finds_its_item(item: MissionItem, code: str | None, severity: str | None) -> None:
    findings = check_items(mission_with(item), vehicle="ardusub", max_depth_m=100.0)
    if item.command == 93:  # the NAV_DELAY rules; ArduSub skips these delays besides (payload-frame)
        findings = [f for f in findings if f.code != "payload-frame"]
    if code is None:
        assert findings == []
        return
    assert code in codes(findings, 3), findings
    assert {f.severity for f in findings if f.code == code} == {severity}
    assert has_errors(findings) == (severity == "error")


def test_generic_vehicle_keeps_only_the_vehicle_independent_rules() -> None:
    spline = mission_with(MissionItem(NAV_SPLINE_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -10.0))
    assert check_items(spline, vehicle="generic") == []
    deep = mission_with(wp(0.001, 150.0))
    assert codes(check_items(deep, vehicle="generic")) == {"too-deep"}


def test_absolute_altitudes_are_depths_below_home() -> None:
    """QGC's ArduSub plans give home at 584 m AMSL: an item at 469 m is 115 m deep."""
    home = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL, LAT, LON, 584.0)
    deep = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL, LAT + 0.001, LON, 469.0)
    findings = check_items(Mission(home, (deep,)), vehicle="generic", max_depth_m=100.0)
    assert codes(findings) == {"too-deep"}
    assert "115 m" in findings[0].message


def test_item_limit() -> None:
    items = clean_items() + [wp(0.001 * k / 700, 10.0) for k in range(697)]
    mission = Mission(HOME, tuple(items))
    assert len(mission) == 702
    assert "too-many-items" in codes(check_items(mission, max_items=700))
    assert "too-many-items" not in codes(check_items(mission, max_items=702))
    assert "too-many-items" not in codes(check_items(mission, max_items=0))


def timeline_of(mission: Mission, config: MissionConfig):
    projection = Projection.from_crs("EPSG:32629")
    return build_timeline(mission, projection, config.vehicle), projection


def test_sigma_and_budgets_from_the_flown_mission() -> None:
    config = config_from_dict(
        {
            "navigation": {"drift_sigma_mps": 0.05, "max_sigma_m": 5.0},
            "vehicle": {"endurance_s": 100.0, "battery_wh": 1.0},
        }
    )
    mission = Mission(HOME, tuple(clean_items()))  # a 222 m leg at 1.5 m/s: sigma ~ 7.5 m
    timeline, _ = timeline_of(mission, config)
    findings = check_timeline(timeline, config, navigation_model(config.navigation))
    assert codes(findings) == {"sigma", "endurance", "battery"}
    assert {f.seq for f in findings if f.code == "sigma"} == {3}
    relaxed = config_from_dict({"navigation": {"drift_sigma_mps": 0.05, "max_sigma_m": 50.0}})
    timeline, _ = timeline_of(mission, relaxed)
    assert check_timeline(timeline, relaxed, navigation_model(relaxed.navigation)) == []


def test_seabed_clearance_with_bathymetry() -> None:
    """The sample slope is 30.6 m deep at the first point: 30 m there clears it by 0.6 m."""
    config = MissionConfig().replace("survey", bathymetry=str(SAMPLES / "leixoes-slope.asc"))
    projection = Projection.from_crs("EPSG:32629")
    lon, lat = projection.to_lonlat(np.array([519650.0, 519650.0]), np.array([4561040.0, 4561140.0]))
    home = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL, float(lat[0]), float(lon[0]), 0.0)

    def at(depth_m: float) -> list[Finding]:
        legs = tuple(
            MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, float(la), float(lo), -depth_m)
            for la, lo in zip(lat, lon, strict=True)
        )
        return check_mission(Mission(home, legs), config)

    assert "seabed" in codes(at(30.0))
    assert "seabed" not in codes(at(20.0))
    # found by an audit: "comes within -4.00 m", naming no item and no place
    (below,) = [f for f in at(34.0) if f.code == "seabed"]
    assert below.seq == 1 and re.match(
        r"the path goes 3\.\d\d m below the seabed .* on the leg to this item", below.message
    )
    where = re.search(r"at lat (-?[\d.]+), lon (-?[\d.]+)", below.message)
    assert where is not None
    assert abs(float(where.group(1)) - lat[0]) < 1e-5 and abs(float(where.group(2)) - lon[0]) < 1e-5


def test_the_mission_files_limits_and_profile_are_used() -> None:
    config = config_from_dict({"vehicle": {"max_mission_items": 4, "max_depth_m": 5.0, "profile": "generic"}})
    spline = MissionItem(NAV_SPLINE_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -10.0)
    findings = check_mission(mission_with(spline), config)
    assert {"too-many-items", "too-deep"} <= codes(findings)
    assert "ignored-command" not in codes(findings)  # generic vehicle
    assert "ignored-command" in codes(check_mission(mission_with(spline), config, vehicle="ardusub"))
    assert "too-many-items" not in codes(check_mission(mission_with(spline), config, budgets=False))


def test_a_do_jump_that_repeats_forever_is_an_error() -> None:
    """Found by an audit: DO_JUMP 1, -1 (ArduPilot: forever) passed check; the vehicle would loop
    until its battery ran out."""
    for vehicle in ("ardusub", "generic"):
        forever = check_items(
            mission_with(MissionItem(177, 2, 0.0, 0.0, 0.0, (1.0, -1.0, 0.0, 0.0))), vehicle=vehicle
        )
        assert "endless-loop" in codes(forever) and has_errors(forever)
        twice = check_items(
            mission_with(MissionItem(177, 2, 0.0, 0.0, 0.0, (1.0, 2.0, 0.0, 0.0))), vehicle=vehicle
        )
        assert "endless-loop" not in codes(twice)


def test_only_a_repeat_count_of_minus_one_is_said_to_repeat_forever() -> None:
    """Found by an audit: -2 was said to loop forever; AP_Mission repeats forever only at -1
    (AP_MISSION_JUMP_REPEAT_FOREVER), and jumps while it has run fewer times than the count, so
    -2 never jumps (-1.5 is -1 in its int16_t)."""
    for repeat, code in ((-2.0, "jump-never"), (-1.5, "endless-loop"), (-300.0, "jump-never")):
        findings = check_items(mission_with(MissionItem(177, 2, 0.0, 0.0, 0.0, (1.0, repeat, 0.0, 0.0))))
        assert [f.code for f in findings if f.code in ("jump-never", "endless-loop")] == [code]
    never = check_items(mission_with(MissionItem(177, 2, 0.0, 0.0, 0.0, (1.0, -2.0, 0.0, 0.0))))
    assert not has_errors(never)
    assert [f.message for f in never if f.code == "jump-never"] == [
        "DO_JUMP repeat count param2 = -2 never jumps (ArduPilot repeats forever only at -1, and "
        "otherwise while it has jumped fewer times than the count): the items it would repeat are flown once"
    ]


def test_a_do_jump_to_no_item_says_the_mission_ends_there(tmp_path: Path) -> None:
    """Found by an audit: the error named the target only, and the mission was flown on past the
    jump; ArduPilot ends the mission at it, here 10 m deep."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    items = (
        MissionItem(16, 3, 41.2, -8.76, -10.0),
        MissionItem(16, 3, 41.201, -8.76, -10.0),
        MissionItem(177, 2, 0.0, 0.0, 0.0, (9.0, 1.0, 0.0, 0.0)),
        MissionItem(21, 3, 41.201, -8.76, 0.0),
    )
    findings = check_mission(Mission(home, items), MissionConfig(), budgets=False)
    said = {f.code: f.message for f in findings}
    assert said["param-range"].endswith(
        "DO_JUMP target param1 = 9 is not an item of the mission: ArduPilot refuses the whole upload "
        "(ERROR), and would end the mission here"
    )
    assert said["ends-submerged"].startswith(
        "the mission ends 10.0 m deep at its DO_JUMP to no item (the 1 item(s) after it are never flown): "
    )
    assert [f.seq for f in findings if f.code == "ends-submerged"] == [3]


def test_a_do_jump_repeat_count_past_16_bits_is_an_error() -> None:
    """Found by an audit: 40,000 repeats were modelled as flown, but ArduPilot keeps the count in
    16 bits (at most 32,767)."""

    def jump(times: float) -> list:
        return check_items(mission_with(MissionItem(177, 2, 0.0, 0.0, 0.0, (1.0, times, 0.0, 0.0))))

    past = [f for f in jump(40000.0) if f.code == "param-range"]
    assert len(past) == 1 and "40000 is more than ArduPilot's 16-bit count holds (32,767)" in past[0].message
    assert not [f for f in jump(32767.0) if f.code == "param-range"]


def test_an_altitude_of_zero_below_the_surface_is_said_to_keep_the_depth() -> None:
    """Found by an audit: a waypoint at altitude 0 with a hold, meant as a surfacing, passed
    check; ArduSub keeps its depth there (do_nav_wp reads 0 as not given)."""
    deep = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -20.0)
    up = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, 0.0, (60.0, 0.0, 0.0, 0.0))
    findings = check_items(Mission(HOME, (deep, up)))
    assert codes(findings, 2) == {"keeps-depth"} and not has_errors(findings)
    assert "keeps-depth" not in codes(check_items(Mission(HOME, (deep, up)), vehicle="generic"))
    land = MissionItem(21, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, 0.0)
    assert "keeps-depth" not in codes(check_items(Mission(HOME, (deep, land, up))))  # surfaced first
    assert "keeps-depth" not in codes(check_items(Mission(HOME, (up,))))  # still on the surface


@pytest.mark.parametrize(
    ("frame", "kept"),
    [(FRAME_GLOBAL_TERRAIN_ALT, "height above the seabed"), (FRAME_GLOBAL, "depth")],
    ids=["terrain", "above-sea-level"],
)
def test_an_altitude_of_zero_keeps_the_altitude_in_every_frame(frame: int, kept: str) -> None:
    """ArduSub's do_nav_wp reads altitude 0 as "not given" in the command's own frame, whatever
    that frame is: a terrain waypoint at 0 does not go to the seabed, one above sea level at 0
    does not surface."""
    deep = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -20.0)
    zero = MissionItem(NAV_WAYPOINT, frame, LAT + 0.001, LON, 0.0)
    findings = check_items(Mission(HOME, (deep, zero)))
    assert "keeps-depth" in codes(findings, 2)
    assert kept in next(f.message for f in findings if f.code == "keeps-depth")


@pytest.mark.parametrize(
    ("item", "why"),
    [
        (wp(0.001, 10.0, frame=FRAME_MISSION), "uses frame 2"),
        (wp(0.001, -5.0, frame=FRAME_GLOBAL_TERRAIN_ALT), "give \\[survey\\] bathymetry"),
    ],
    ids=["frame-2-waypoint", "terrain-without-seabed"],
)
def test_a_mission_no_timeline_can_fly_keeps_its_item_findings(item: MissionItem, why: str) -> None:
    """An item in a frame no timeline flies, or a terrain frame without the seabed, is a
    ``not-modelled`` error beside the item rules' findings, not an exception that hides them (a
    generic vehicle: an ArduSub vehicle skips a frame-2 waypoint, which its timeline models)."""
    items = clean_items()
    items.insert(2, item)
    items.insert(1, wp(0.0005, 150.0))  # an item finding that must still be reported
    findings = check_mission(
        Mission(HOME, tuple(items)), MissionConfig().replace("vehicle", profile="generic")
    )
    assert "too-deep" in codes(findings, 2), findings
    modelled = [f for f in findings if f.code == "not-modelled"]
    assert len(modelled) == 1 and modelled[0].severity == "error" and modelled[0].seq is None
    assert re.search(why, modelled[0].message), modelled[0].message
    assert "were not checked" in modelled[0].message


def relay(state: float, instance: float = 0.0) -> MissionItem:
    return MissionItem(181, FRAME_MISSION, params=(instance, state, 0.0, 0.0))


@pytest.mark.parametrize("mode", ["parallel", "logged"])
def test_a_mission_that_never_switches_the_sonar_on_is_found(mode: str) -> None:
    """Found by an audit: a mission whose DO_SET_RELAY items switch another relay than the mission
    file's passed check; the sonar would log nothing. An error where the map counts logged legs."""
    config = config_from_dict(
        {"payload": {"sonar_control": "relay", "relay": 0}, "optimizer": {"sonar_legs": mode}}
    )
    items = clean_items()
    other = [*items[:2], relay(1.0, 1.0), items[2], relay(0.0, 1.0), *items[3:]]
    findings = [f for f in check_mission(Mission(HOME, tuple(other)), config) if f.code == "no-logging"]
    assert [f.severity for f in findings] == ["error" if mode == "logged" else "warning"], findings
    assert "switch relay 1" in findings[0].message
    logged = [*items[:2], relay(1.0), items[2], relay(0.0), *items[3:]]
    assert "no-logging" not in codes(check_mission(Mission(HOME, tuple(logged)), config))
    # said once, not again for every leg the map counts
    assert "unlogged-sonar-leg" not in codes(check_mission(Mission(HOME, tuple(other)), config))


def test_a_sonar_switched_on_only_at_the_surface_records_nothing() -> None:
    """On at home (the surface), off once the vehicle is down: no leg is logged below the surface."""
    config = config_from_dict({"payload": {"sonar_control": "relay"}, "optimizer": {"sonar_legs": "logged"}})
    items = clean_items()
    surface = [items[0], relay(1.0), wp(0.0, 10.0), relay(0.0), *items[2:]]
    findings = [f for f in check_mission(Mission(HOME, tuple(surface)), config) if f.code == "no-logging"]
    assert len(findings) == 1 and findings[0].severity == "error", findings
    assert "records nothing" in findings[0].message


@pytest.mark.parametrize(
    ("state", "as_", "severity", "said"),
    [
        (3.0, 2.0, "warning", "stores it as 3 and toggles the relay"),
        (255.0, 2.0, "warning", "stores it as 255 and toggles the relay"),
        (0.5, 0.0, "warning", "stores it as 0 and switches the relay off"),
        (1.5, 1.0, "warning", "stores it as 1 and switches the relay on"),
        (256.0, None, "error", "no relay state"),
        (-1.0, None, "error", "no relay state"),
    ],
)
def test_a_relay_state_is_read_as_ardupilot_stores_it(
    state: float, as_: float | None, severity: str, said: str
) -> None:
    """Found by an audit: ArduPilot cuts a DO_SET_RELAY state to a whole number of 0 to 255 and
    toggles the relay at any state but 0 and 1 (``do_set_relay``), where the logging model
    ignored every state but 0, 1 and 2 and ``check`` called them all errors. A state past the
    stored range stays an error, and unmodelled."""
    from auvmission.timeline_queries import logging_legs

    config = config_from_dict({"payload": {"sonar_control": "relay"}, "optimizer": {"sonar_legs": "logged"}})
    items = clean_items()

    def mission(last: float) -> Mission:  # on over the first line, then ``last``, then a second line
        return Mission(HOME, (*items[:2], relay(1.0), items[2], relay(last), wp(0.004, 10.0), items[3]))

    findings = [f for f in check_mission(mission(state), config) if f.code == "param-range"]
    assert [(f.severity, f.seq) for f in findings] == [(severity, 5)], findings
    assert said in findings[0].message
    legs = logging_legs(timeline_of(mission(state), config)[0], config.payload)
    if as_ is None:  # unmodelled: the sonar stays on
        assert legs.tolist() == logging_legs(timeline_of(mission(1.0), config)[0], config.payload).tolist()
    else:
        assert legs.tolist() == logging_legs(timeline_of(mission(as_), config)[0], config.payload).tolist()
        assert legs.any() and legs[-1] == (as_ == 1.0)  # toggled off, off, or on


TERRAIN = FRAME_GLOBAL_TERRAIN_ALT


@pytest.mark.parametrize(
    ("first", "second", "seabed_error"),
    [
        pytest.param((TERRAIN, 10.0), (TERRAIN, 10.0), False, id="terrain-to-terrain"),
        pytest.param((FRAME_GLOBAL_RELATIVE_ALT, -30.0), (TERRAIN, 10.0), False, id="depth-to-terrain"),
        pytest.param((TERRAIN, 10.0), (FRAME_GLOBAL_RELATIVE_ALT, -30.0), True, id="terrain-to-depth"),
        pytest.param(
            (FRAME_GLOBAL_RELATIVE_ALT, -30.0), (FRAME_GLOBAL_RELATIVE_ALT, -30.0), True, id="depth-to-depth"
        ),
    ],
)
def test_a_leg_to_a_terrain_frame_item_follows_the_seabed_over_a_ridge(
    tmp_path: Path, first: tuple[int, float], second: tuple[int, float], seabed_error: bool
) -> None:
    """Found by an audit: a terrain-frame plan over a non-flat seabed was refused, the leg taken
    as straight in depth between its ends. A 600 m line over a seabed 40 m deep with a ridge
    rising to 20 m in the middle, 30 m deep at the ends (10 m above the seabed there): a leg to a
    terrain-frame waypoint follows the seabed 10 m above it, whatever the frame it comes from
    (ArduPilot flies a leg in its destination's frame); a leg to a depth stays at 30 m and hits
    the ridge."""
    from synthetic_seabed import bump, line_mission, write_grid

    grid = write_grid(tmp_path / "ridge.asc", bump(40.0, 20.0))
    config = MissionConfig().replace("survey", bathymetry=str(grid))
    findings = check_mission(line_mission(first, second), config)
    assert ("seabed" in codes(findings)) == seabed_error
    assert has_errors(findings) == seabed_error


@pytest.mark.parametrize(("max_depth_m", "too_deep"), [(45.0, True), (55.0, False)], ids=["45m", "55m"])
def test_a_terrain_frame_leg_past_the_depth_rating_between_its_ends_is_an_error(
    tmp_path: Path, max_depth_m: float, too_deep: bool
) -> None:
    """Found by an audit: terrain-frame items were never held against max_depth_m. Over a trench
    60 m deep in the middle of a seabed 40 m deep, a leg 10 m above it is 30 m deep at its ends
    (within 45 m) and 50 m in the middle: past 45 m, the error is the item's it flies to."""
    from synthetic_seabed import bump, line_mission, write_grid

    grid = write_grid(tmp_path / "trench.asc", bump(40.0, -20.0))
    config = config_from_dict({"survey": {"bathymetry": str(grid)}, "vehicle": {"max_depth_m": max_depth_m}})
    mission = line_mission((TERRAIN, 10.0), (TERRAIN, 10.0))
    findings = check_mission(mission, config)
    assert ("too-deep" in codes(findings)) == too_deep
    assert codes(findings, 3) >= ({"too-deep"} if too_deep else set())
    assert "too-deep" not in codes(findings, 2)  # the leg to the line's start is 30 m deep
    if too_deep:
        (deep,) = [f for f in findings if f.code == "too-deep"]
        assert deep.severity == "error" and "50.00 m depth" in deep.message
    assert "seabed" not in codes(findings)


def test_a_sonar_whose_switches_are_swapped_is_said_to_log_the_turns() -> None:
    """Found by an audit: on and off swapped, the reference mission logs its turns and 94 % of the
    area goes unseen; check said nothing. A warning now, and none on the mission logged right."""
    from auvmission.area import read_area
    from auvmission.formats import read_mission
    from auvmission.projection import Projection as Proj
    from auvmission.timeline_queries import sonar_legs as legs_of

    mission = read_mission(SAMPLES / "reference-plan" / "mission.waypoints")
    config = config_from_dict({"payload": {"sonar_control": "relay"}, "optimizer": {"sonar_legs": "logged"}})
    base = config_from_dict({})
    projection = Proj.for_area(read_area(SAMPLES / "reference" / "area.geojson"))
    timeline = build_timeline(mission, projection, base.vehicle)
    ends = sorted({int(s) for s in timeline.seq[legs_of(timeline, "parallel")]})

    def logged(swap: bool) -> Mission:
        on, off = relay(0.0 if swap else 1.0), relay(1.0 if swap else 0.0)
        items: list[MissionItem] = []
        for seq, item in enumerate(mission.items, start=1):
            items.append(item)
            if seq in ends:
                items.append(off)
            if seq + 1 in ends:
                items.append(on)
        return Mission(mission.home, tuple(items))

    assert "logging-off-transects" not in codes(check_mission(logged(False), config))
    swapped = [f for f in check_mission(logged(True), config) if f.code == "logging-off-transects"]
    assert len(swapped) == 1 and swapped[0].severity == "warning" and "swapped" in swapped[0].message


@pytest.mark.parametrize(
    ("radius", "warned"), [(2.0, False), (3.0, True)], ids=["own-radius", "other-radius"]
)
def test_a_param2_equal_to_the_vehicles_own_radius_is_not_warned(radius: float, warned: bool) -> None:
    """ArduSub flies every waypoint with WPNAV_RADIUS (``acceptance_radius_m``): a param2 of the
    same value (as our plans write it) changes nothing, so only another value is warned."""
    config = config_from_dict({"vehicle": {"acceptance_radius_m": 2.0}})
    items = clean_items()
    items.insert(2, wp(0.001, 10.0, radius=radius))
    findings = check_mission(Mission(HOME, tuple(items)), config)
    findings = [f for f in findings if f.code == "acceptance-radius"]
    assert bool(findings) is warned, findings
    if warned:
        assert findings[0].seq == 3 and "param2 = 3 m" in findings[0].message
        assert "acceptance_radius_m = 2 m" in findings[0].message


def _vertex(command: int, count: float, k: int) -> MissionItem:
    return MissionItem(
        command, 0, 41.20 + 0.01 * (k % 3), -8.77 + 0.01 * (k // 3), 0.0, (count, 0.0, 0.0, 0.0)
    )


_HOME = MissionItem(16, 0, 41.2, -8.77, 0.0)
_WP = MissionItem(16, 3, 41.201, -8.77, -10.0)


@pytest.mark.parametrize(
    ("fence", "said"),
    [
        (
            [_vertex(5001, 4.0, k) for k in range(3)],
            "fence item 0: a polygon of 4 vertices (its param1) has 3",
        ),
        (
            [_vertex(5001, 2.0, k) for k in range(2)],
            "fence item 0: a polygon vertex count (param1) of 2, below 3",
        ),
        (
            [*(_vertex(5001, 3.0, k) for k in range(2)), _vertex(5002, 3.0, 2)],
            "fence item 0: a polygon of 3 vertices (its param1) has 2",
        ),
        ([MissionItem(5004, 0, 41.2, -8.77, 0.0, (-10.0, 0, 0, 0))], "a circle of radius (param1) -10 m"),
        ([MissionItem(5003, 0, 41.2, -8.77, 0.0, (0.0, 0, 0, 0))], "a circle of radius (param1) 0 m"),
        ([MissionItem(5000, 0, 41.2, -8.77, 0.0)] * 2, "fence item 1: a second return point"),
        # found by an audit: passed, and ArduPilot refuses them (MissionItemProtocol_Fence)
        (
            [_vertex(5001, 300.0, k) for k in range(300)],
            "a polygon vertex count (param1) of 300, above the 255 ArduPilot takes",
        ),
        ([MissionItem(5000, 2, 41.2, -8.77, 0.0)], "fence item 0: frame 2; ArduPilot's fence upload takes"),
    ],
    ids=[
        "short-polygon",
        "two-vertices",
        "mixed-kinds",
        "negative-circle",
        "zero-circle",
        "two-returns",
        "past-255-vertices",
        "mission-frame",
    ],
)
def test_check_finds_the_fence_a_vehicle_refuses(fence: list[MissionItem], said: str) -> None:
    """Found by an audit: ``check`` passed fences that ``convert`` refuses and ArduPilot's fence
    upload rejects (``AC_PolyFence_loader::validate_fence``)."""
    findings = check_mission(Mission(_HOME, (_WP,), tuple(fence)), MissionConfig())
    refused = [f for f in findings if f.code == "fence-refused"]
    assert refused and all(f.severity == "error" for f in refused)
    assert said in refused[0].message and len(refused) == (2 if said.endswith("has 2") else 1)


def test_a_valid_fence_is_no_finding() -> None:
    square = [_vertex(5001, 4.0, k) for k in (0, 1, 4, 3)]
    hole = [_vertex(5002, 3.0, k) for k in range(3)]
    extras = [
        MissionItem(5003, 0, 41.2, -8.77, 0.0, (500.0, 0, 0, 0)),
        MissionItem(5000, 0, 41.2, -8.77, 0.0),
    ]
    findings = check_mission(Mission(_HOME, (_WP,), (*square, *hole, *extras)), MissionConfig())
    assert not [f for f in findings if f.code == "fence-refused"]


@pytest.mark.parametrize(
    ("mode", "logged", "warned"),
    [("parallel", False, True), ("parallel", True, False), ("logged", False, False)],
)
def test_a_leg_the_map_counts_but_the_sonar_does_not_log_is_a_warning(
    mode: str, logged: bool, warned: bool
) -> None:
    """Found by an audit: with sonar logging commands and sonar_legs = "parallel", a plan's
    transit along a no-go hole, parallel to the transects, was in its map while its commands had
    the sonar off there; check said nothing."""
    config = config_from_dict({"payload": {"sonar_control": "relay"}, "optimizer": {"sonar_legs": mode}})
    down, line, far = clean_items()[0], wp(0.0, 10.0), wp(0.002, 10.0)
    more = wp(0.004, 10.0)  # a second leg along the line: logged, or flown with the sonar off
    # the surfacing where the line ends (ArduSub would go to another one at depth, sonar off)
    land = MissionItem(NAV_LAND, FRAME_GLOBAL_RELATIVE_ALT, LAT + 0.004, LON, 0.0)
    items = [down, relay(1.0), line, far, *([] if logged else [relay(0.0)]), more, relay(0.0), land]
    found = [f for f in check_mission(Mission(HOME, tuple(items)), config) if f.code == "unlogged-sonar-leg"]
    assert bool(found) == warned, found
    if warned:
        assert found[0].severity == "warning" and found[0].seq == items.index(more) + 1
        assert (
            'counts as a sonar leg (sonar_legs = "parallel") but the mission has the sonar logging off'
            in found[0].message
        )


def test_a_mission_that_leaves_the_vehicle_under_water_says_so() -> None:
    """Found by an audit: a NAV_LOITER_UNLIM at depth, and a mission whose last item is 10 m deep,
    passed with no finding; ArduSub holds there (the loiter never completes; after the last item
    exit_mission loiters) until the operator takes over."""
    config = MissionConfig()
    clean = check_mission(Mission(HOME, tuple(clean_items())), config)
    assert not codes(clean) & {"endless-loiter", "ends-submerged"}
    loiter = MissionItem(NAV_LOITER_UNLIM, FRAME_GLOBAL_RELATIVE_ALT, LAT + 0.001, LON, -10.0)
    items = clean_items()
    items.insert(2, loiter)  # seq 3
    found = [f for f in check_mission(Mission(HOME, tuple(items)), config) if f.code == "endless-loiter"]
    assert len(found) == 1 and found[0].severity == "error" and found[0].seq == 3
    assert "holds here at 10.0 m depth" in found[0].message and "the 2 item(s) after it" in found[0].message
    deep = check_mission(Mission(HOME, tuple(clean_items()[:-1])), config)  # without the NAV_LAND
    ends = [f for f in deep if f.code == "ends-submerged"]
    assert len(ends) == 1 and ends[0].severity == "warning" and ends[0].seq == 3
    assert ends[0].message.startswith("the mission ends 10.0 m deep")
    # found by an audit: it advised a waypoint at altitude 0, which ArduSub flies at its depth
    assert "(NAV_LAND: ArduSub keeps its depth at a waypoint at altitude 0)" in ends[0].message


@pytest.mark.parametrize("current", [True, False], ids=["current-position", "a-position"])
def test_a_do_set_home_is_said_to_move_the_datum_and_the_rtl_target(current: bool) -> None:
    """Found by an audit: ArduSub runs DO_SET_HOME (the new home is the RTL target and the datum
    of relative altitudes after it), and check said nothing while the timeline ignored it."""
    params = (1.0 if current else 0.0, 0.0, 0.0, 0.0)
    found = [
        f
        for f in check_items(
            mission_with(MissionItem(179, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -50.0, params))
        )
        if f.code == "set-home"
    ]
    assert len(found) == 1 and found[0].severity == "warning" and found[0].seq == 3
    to = "the vehicle's position when it runs it" if current else f"{LAT:.7f}, {LON:.7f}"
    assert found[0].message.startswith(f"DO_SET_HOME moves home to {to}: the return-to-launch target")


@pytest.mark.parametrize(
    ("command", "params", "skipped"),
    [
        (20, (0.0, 0.0, 0.0, 0.0), True),  # NAV_RETURN_TO_LAUNCH: nothing stored, the absolute frame
        (178, (1.0, 1.5, -1.0, 0.0), False),  # our plans' DO_CHANGE_SPEED: above home, negative
        (178, (0.0, 1.5, -1.0, 0.0), True),  # speed type 0: the absolute frame
        (178, (1.0, 1.5, 0.0, 0.0), True),  # throttle 0: above home at a positive "altitude"
        (178, (2.0, 1.5, -1.0, 0.0), True),  # type 2: the loiter bit only, the absolute frame
        (112, (30.0, 0.0, 0.0, 0.0), True),  # CONDITION_DELAY 30 s: first byte 0
        (93, (30.0, -1.0, -1.0, -1.0), True),  # NAV_DELAY 30 s
        (114, (50.0, 0.0, 0.0, 0.0), True),  # CONDITION_DISTANCE 50 m
        (205, (-45.0, 0.0, 0.0, 0.0), True),  # DO_MOUNT_CONTROL: the pitch's first byte 0
        (222, (60.0, 0.0, 0.0, 0.0), True),  # DO_GUIDED_LIMITS: alt_min 0
    ],
    ids=[
        "rtl",
        "speed-1-v-minus-1",
        "speed-type-0",
        "speed-throttle-0",
        "speed-type-2",
        "delay",
        "nav-delay",
        "distance",
        "mount-control",
        "guided-limits",
    ],
)
def test_ardusub_reads_a_commands_parameters_as_a_location_and_skips_what_it_refuses(
    command: int, params: tuple[float, ...], skipped: bool
) -> None:
    """Found by an audit: upstream ArduSub's start_command checks the altitude frame of every
    command it starts, reading the command union as a location (its frame bits are the first
    byte of the command's own struct, its altitude bytes 4-7), and skips what it refuses:
    NAV_RETURN_TO_LAUNCH always, a 30 s delay, most DO_CHANGE_SPEED forms but ``1, v, -1``.
    `check` says so, and the timeline skips the item as the vehicle does."""
    from auvmission.item_rules import ardusub_skips

    item = MissionItem(command, 2, 0.0, 0.0, 0.0, params)
    findings = check_items(mission_with(item))
    assert ("payload-frame" in codes(findings, 3)) == skipped
    assert ardusub_skips(item) == skipped
    assert "payload-frame" not in codes(check_items(mission_with(item), vehicle="generic"))


def test_a_return_to_launch_ardusub_skips_is_not_flown() -> None:
    from auvmission.config import MissionConfig
    from auvmission.projection import Projection
    from auvmission.timeline import build_timeline

    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    out = MissionItem(16, 3, 41.201, -8.76, -10.0)
    mission = Mission(home, (out, MissionItem(20, 2)))
    proj = Projection.from_crs("EPSG:32629")
    flown = build_timeline(mission, proj, MissionConfig().vehicle)
    assert float(flown.depth1_m[-1]) == pytest.approx(10.0)  # it ends at the waypoint, 10 m deep
    generic = build_timeline(mission, proj, MissionConfig().replace("vehicle", profile="generic").vehicle)
    assert float(generic.depth1_m[-1]) == pytest.approx(0.0) and generic.duration_s > flown.duration_s + 60


def test_a_nan_param_ardupilot_refuses_at_upload_is_an_error_saying_so() -> None:
    """Found by an audit: NaN in a waypoint's param3, a speed change's param4, a loiter's param4
    or a relay's param3 passed `check`; ArduPilot's sanity_check_params refuses the whole upload
    (INVALID_PARAMn). A waypoint's or a surfacing's param4 may be NaN (its yaw)."""
    nan = math.nan
    refused = {
        MissionItem(16, 3, 41.2, -8.76, -10.0, (0.0, 0.0, nan, 0.0)): 3,
        MissionItem(178, 2, params=(1.0, 1.5, -1.0, nan)): 4,
        MissionItem(19, 3, 41.2, -8.76, 0.0, (60.0, 0.0, 0.0, nan)): 4,
        MissionItem(181, 2, params=(0.0, 1.0, nan, 0.0)): 3,
    }
    for item, k in refused.items():
        said = [f.message for f in check_items(mission_with(item)) if f.code == "nan-param" and f.seq == 3]
        assert (
            len(said) == 1
            and f"param{k} is nan: ArduPilot refuses the whole upload (INVALID_PARAM{k}" in said[0]
        )
        assert not [
            f for f in check_items(mission_with(item), vehicle="generic") if "refuses the whole" in f.message
        ]
    for item in (
        MissionItem(16, 3, 41.2, -8.76, -10.0, (0.0, 0.0, 0.0, nan)),
        MissionItem(21, 3, 41.2, -8.76, 0.0, (0.0, 0.0, 0.0, nan)),
    ):
        assert "nan-param" not in codes(check_items(mission_with(item)))


def test_a_do_command_the_vehicle_never_runs_is_a_warning() -> None:
    """Found by an audit: DO commands after an item ArduSub skips were said to run. A speed change
    that runs, then an always-refused NAV_RETURN_TO_LAUNCH: the second speed change after it is
    never run (AP_Mission stops its DO commands at the skipped navigation item), and `check` says so
    at its item; a generic vehicle flies the return and runs it."""
    speed = MissionItem(DO_CHANGE_SPEED, FRAME_MISSION, params=(1.0, 1.2, -1.0, 0.0))
    items = [*clean_items()[:2], speed, MissionItem(20, FRAME_MISSION), speed, *clean_items()[2:]]
    mission = Mission(HOME, tuple(items))
    findings = check_mission(mission, MissionConfig())
    said = [f for f in findings if f.code == "not-run"]
    assert [(f.seq, f.severity) for f in said] == [(5, "warning")]
    assert "NAV_RETURN_TO_LAUNCH, which ArduSub skips" in said[0].message
    assert "not-run" not in codes(check_mission(mission, MissionConfig(), vehicle="generic"))
    assert "not-run" not in codes(check_mission(Mission(HOME, tuple(clean_items())), MissionConfig()))


def test_ardusub_holds_whole_seconds_in_the_timeline() -> None:
    """Found by an audit: a 30.9 s hold was flown as such; ArduSub keeps 30 s (a uint16 of seconds)."""
    hold = MissionItem(NAV_LOITER_TIME, FRAME_GLOBAL_RELATIVE_ALT, LAT, LON, -10.0, (30.9, 0.0, 0.0, 0.0))
    mission = Mission(HOME, (wp(0.0, 10.0), hold))
    proj = Projection.from_crs("EPSG:32629")
    ardusub = build_timeline(mission, proj, MissionConfig().vehicle)
    generic = build_timeline(mission, proj, MissionConfig().replace("vehicle", profile="generic").vehicle)
    held = [float((t.t1_s - t.t0_s)[~t.moving].sum()) for t in (ardusub, generic)]
    assert held == pytest.approx([30.0, 30.9])


@pytest.mark.parametrize(("jumps", "severity"), [(15, None), (16, "warning"), (101, "error")])
def test_more_do_jumps_than_ardupilot_tracks_are_said_and_the_last_ones_never_jump(
    jumps: int, severity: str | None
) -> None:
    """Found by an audit: ArduPilot tracks the repeats of 100 DO_JUMPs (15 on boards with little
    memory); a DO_JUMP past them counts as run out and never jumps (AP_Mission's
    get_jump_times_run). Each waypoint here is flown twice, by a DO_JUMP back to it, but for the
    101st."""
    items: list[MissionItem] = []
    for k in range(jumps):  # waypoints a and b, then a DO_JUMP back to a once
        items += [wp(0.0002 * k, 10.0), wp(0.0002 * k + 0.0001, 10.0)]
        items.append(MissionItem(DO_JUMP, FRAME_MISSION, params=(float(3 * k + 1), 1.0, 0.0, 0.0)))
    mission = Mission(HOME, tuple(items))
    said = [f for f in check_items(mission, vehicle="ardusub") if f.code == "jump-slots"]
    assert [f.severity for f in said] == ([] if severity is None else [severity])
    flown = build_timeline(mission, Projection.from_crs("EPSG:32629"), MissionConfig().vehicle)
    twice = {int(s) for s in np.unique(flown.seq) if np.count_nonzero(flown.seq == s) >= 2 and s % 3 == 1}
    assert len(twice) == min(jumps, 100)  # the waypoints a flown again
    if jumps > 100:
        assert "past the 100 ArduPilot tracks" in dict(flown.unsupported)[3 * jumps]
