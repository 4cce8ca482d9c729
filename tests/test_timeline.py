"""The timeline: payload logging commands read back as the legs that carry sonar."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from auvmission import formats
from auvmission.area import read_area
from auvmission.certainty import evaluate_mission
from auvmission.check import check_mission
from auvmission.config import MissionConfig, PayloadConfig
from auvmission.config_file import load_config
from auvmission.errors import InputError
from auvmission.items import DO_SET_RELAY, DO_SET_SERVO, FRAME_MISSION, NAV_LOITER_TURNS, Mission, MissionItem
from auvmission.projection import Projection
from auvmission.timeline import Timeline, build_timeline
from auvmission.timeline_queries import logging_legs, sonar_legs

SAMPLES = Path(__file__).resolve().parent.parent / "samples"
REFERENCE_PLAN = SAMPLES / "reference-plan" / "mission.waypoints"


def switch(payload: PayloadConfig, on: bool) -> MissionItem:
    if payload.sonar_control == "relay":
        return MissionItem(DO_SET_RELAY, FRAME_MISSION, params=(float(payload.relay), float(on), 0.0, 0.0))
    pwm = payload.pwm_on if on else payload.pwm_off
    channel = float(payload.servo_channel)
    return MissionItem(DO_SET_SERVO, FRAME_MISSION, params=(channel, float(pwm), 0.0, 0.0))


def with_logging(mission: Mission, leg_ends: list[int], payload: PayloadConfig) -> Mission:
    """Insert an "on" command after the item a sonar leg starts from and an "off" after the item
    it ends at (``leg_ends`` are the seqs of the items the legs fly to)."""
    on_after = {s - 1 for s in leg_ends}
    off_after = set(leg_ends)
    items: list[MissionItem] = []
    for seq, item in enumerate(mission.items, start=1):
        items.append(item)
        if seq in off_after:
            items.append(switch(payload, False))
        if seq in on_after:
            items.append(switch(payload, True))
    return Mission(mission.home, tuple(items))


@pytest.fixture(scope="module")
def reference():
    mission = formats.read_mission(REFERENCE_PLAN)
    config = load_config(SAMPLES / "reference" / "mission.toml")
    area = read_area(SAMPLES / "reference" / "area.geojson")
    projection = Projection.for_area(area)
    timeline = build_timeline(mission, projection, config.vehicle)
    parallel = sonar_legs(timeline, "parallel")
    leg_ends = sorted({int(s) for s in timeline.seq[parallel]})
    return mission, config, area, projection, leg_ends


@pytest.mark.parametrize("control", ["relay", "servo"])
def test_logged_legs_are_the_legs_between_on_and_off(reference, control: str) -> None:
    mission, config, _, projection, leg_ends = reference
    payload = PayloadConfig(sonar_control=control, relay=2, servo_channel=10)
    blind = leg_ends[3]
    logged = with_logging(mission, [s for s in leg_ends if s != blind], payload)
    timeline = build_timeline(logged, projection, config.vehicle)
    flown_to = np.array([int(s) for s in timeline.seq])
    # the seqs moved by the inserted commands: map each segment back to the original item
    original = np.array(_original_seqs(mission, logged))[flown_to - 1]
    expected = np.isin(original, [s for s in leg_ends if s != blind]) & timeline.moving
    assert np.array_equal(sonar_legs(timeline, "logged", payload=payload), expected)
    assert not logging_legs(timeline, payload)[original == blind].any()
    # another relay or channel is not the sonar's
    other = PayloadConfig(sonar_control=control, relay=3, servo_channel=11)
    assert not logging_legs(timeline, other).any()


def _original_seqs(original: Mission, logged: Mission) -> list[int]:
    """For each item of ``logged`` (seq 1...), the seq of the original item it is or follows."""
    out, k = [], 0
    originals = list(original.items)
    for item in logged.items:
        if k < len(originals) and item is originals[k]:
            k += 1
        out.append(k)
    return out


def test_a_transect_logged_off_is_blind_in_the_map(reference) -> None:
    mission, config, area, _, leg_ends = reference
    payload = PayloadConfig(sonar_control="relay")
    config = config.replace("payload", sonar_control="relay").replace(
        "optimizer", sonar_legs="logged", cell_m=(25.0, 1.0)
    )
    everything = with_logging(mission, leg_ends, payload)
    all_logged, _, _ = evaluate_mission(everything, area, config)
    parallel, _, _ = evaluate_mission(mission, area, config.replace("optimizer", sonar_legs="parallel"))
    assert all_logged.mean == pytest.approx(parallel.mean, abs=1e-12)
    assert np.allclose(all_logged.probability, parallel.probability, atol=1e-12)
    blind = leg_ends[len(leg_ends) // 2]
    one_off = with_logging(mission, [s for s in leg_ends if s != blind], payload)
    missing, _, _ = evaluate_mission(one_off, area, config)
    assert np.all(missing.probability <= parallel.probability + 1e-12)
    assert missing.min_ratio > parallel.min_ratio + 0.02  # a whole transect's swath drops below C


def test_logged_needs_a_payload_control() -> None:
    with pytest.raises(InputError, match="sonar_control"):
        MissionConfig().replace("optimizer", sonar_legs="logged")
    mission = formats.read_mission(REFERENCE_PLAN)
    timeline = build_timeline(mission, Projection.from_crs("EPSG:32629"), MissionConfig().vehicle)
    with pytest.raises(InputError, match="sonar_control"):
        sonar_legs(timeline, "logged")


def test_under_ardusub_an_altitude_of_zero_keeps_the_depth_and_takes_no_fix() -> None:
    """Found by an audit: a waypoint at altitude 0 with a hold was flown as a surfacing with a GPS
    fix; ArduSub's do_nav_wp reads altitude 0 as "not provided" and keeps the current depth. The
    generic profile (which surfaces so) is unchanged, and NAV_LAND still surfaces."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    a, b = (41.2005, -8.76), (41.201, -8.76)
    items = (
        MissionItem(16, 3, *a, -20.0),
        MissionItem(16, 3, *b, -20.0),
        MissionItem(16, 3, *b, 0.0, (60.0, 0.0, 0.0, 0.0)),  # "surface" and hold 60 s
        MissionItem(16, 3, *a, -20.0),
    )
    proj = Projection.from_crs("EPSG:32629")
    config = MissionConfig()
    ardusub = build_timeline(Mission(home, items), proj, config.vehicle)
    generic = build_timeline(Mission(home, items), proj, config.replace("vehicle", profile="generic").vehicle)
    assert len(generic.fix_time_s) == len(ardusub.fix_time_s) + 1
    assert float(np.min(ardusub.depth0_m[1:])) >= 20.0 - 1e-9
    surfacing = (MissionItem(21, 3, *b, 0.0), MissionItem(19, 3, *b, 0.0, (60.0, 0.0, 0.0, 0.0)))
    landing = (*items[:2], *surfacing, *items[3:])
    surfaced = build_timeline(Mission(home, landing), proj, config.vehicle)
    assert len(surfaced.fix_time_s) == len(generic.fix_time_s)  # NAV_LAND surfaces, the hold keeps it there


def test_ardusub_flies_every_waypoint_with_its_own_radius_whatever_param2_says() -> None:
    """Found by an audit: the timeline cut each corner by param2 while check said ArduSub ignores
    it (do_nav_wp uses WPNAV_RADIUS). Under ardusub the per-item radius changes nothing; the
    generic profile still reads it."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    corners = [(41.2005, -8.76), (41.2005, -8.759), (41.201, -8.759), (41.201, -8.758)]

    def flown(radius_m: float, profile: str) -> float:
        items = tuple(MissionItem(16, 3, lat, lon, -10.0, (0.0, radius_m, 0.0, 0.0)) for lat, lon in corners)
        vehicle = MissionConfig().replace("vehicle", profile=profile).vehicle
        return build_timeline(Mission(home, items), Projection.from_crs("EPSG:32629"), vehicle).duration_s

    assert (
        flown(0.0, "ardusub")
        == flown(30.0, "ardusub")
        == flown(MissionConfig().vehicle.acceptance_radius_m, "ardusub")
    )
    assert flown(30.0, "generic") < flown(0.0, "generic") - 30.0


#: Waypoints A, B and C; A to B about 600 m (``logged_after_a``).
_A, _B, _C = (41.2, -8.76), (41.2054, -8.76), (41.2054, -8.759)
_RELAY = PayloadConfig(sonar_control="relay")
_PROJ = Projection.from_crs("EPSG:32629")


def logged_after_a(profile: str, *between: MissionItem) -> Timeline:
    """Waypoint A, ``between``, the sonar's relay on, B, the relay off, C, flown by ``profile``."""
    items = (
        MissionItem(16, 3, *_A, -10.0),
        *between,
        switch(_RELAY, True),
        MissionItem(16, 3, *_B, -10.0),
        switch(_RELAY, False),
        MissionItem(16, 3, *_C, -10.0),
    )
    vehicle = MissionConfig().replace("vehicle", profile=profile).vehicle
    return build_timeline(Mission(MissionItem(16, 0, *_A, 0.0), items), _PROJ, vehicle)


def _logged(timeline: Timeline) -> NDArray[np.bool_]:
    return sonar_legs(timeline, "logged", payload=_RELAY)


def _delay(seconds: float) -> MissionItem:
    return MissionItem(112, FRAME_MISSION, params=(seconds, 0.0, 0.0, 0.0))


def test_a_condition_delay_holds_back_the_do_commands_after_it_not_the_vehicle() -> None:
    """Found by an audit: CONDITION_DELAY was flown as a stop. In ArduPilot's mission library it is
    a condition: the vehicle flies on to the next waypoint, and the DO commands after it run once
    the delay has passed, or never when that waypoint is reached first. The mission library's rule,
    on a vehicle that starts the command (ArduSub skips a delay whose seconds read as a location
    frame it refuses: tests/test_check.py)."""
    plain, delayed, late = (logged_after_a("generic", *d) for d in ((), (_delay(60.0),), (_delay(10_000.0),)))
    assert delayed.duration_s == pytest.approx(plain.duration_s)  # no stop
    starts = delayed.t0_s[_logged(delayed)]
    assert len(starts) == 1 and starts[0] == pytest.approx(delayed.t1_s[0] + 60.0)  # 60 s after A

    def logged_s(timeline: Timeline) -> float:
        return float((timeline.t1_s - timeline.t0_s)[_logged(timeline)].sum())

    assert logged_s(delayed) == pytest.approx(logged_s(plain) - 60.0)
    assert not _logged(late).any()  # B reached first: never switched on
    assert any("CONDITION_DELAY" in note for _, note in late.unsupported)
    # two delays: on 10 s after A, off 20 s later, each at its own time
    items = (
        MissionItem(16, 3, *_A, -10.0),
        _delay(10.0),
        switch(_RELAY, True),
        _delay(20.0),
        switch(_RELAY, False),
        MissionItem(16, 3, *_B, -10.0),
    )
    vehicle = MissionConfig().replace("vehicle", profile="generic").vehicle
    twice = build_timeline(Mission(MissionItem(16, 0, *_A, 0.0), items), _PROJ, vehicle)
    legs = _logged(twice)
    assert twice.t0_s[legs].tolist() == pytest.approx([twice.t1_s[0] + 10.0])
    assert twice.t1_s[legs].tolist() == pytest.approx([twice.t1_s[0] + 30.0])


def test_ardusub_runs_no_do_command_past_a_skipped_navigation_item_after_a_do_command() -> None:
    """Found by an audit: AP_Mission runs the DO commands after a navigation item one after
    another from the first, and stops at the next navigation item, flown or not. A sonar switch
    after an item ArduSub skips (NAV_RETURN_TO_LAUNCH, always refused), with a DO command before
    that item, is never run; without one before, it runs."""
    speed = MissionItem(178, FRAME_MISSION, params=(1.0, 1.2, -1.0, 0.0))  # runs on ArduSub
    rtl = MissionItem(20, FRAME_MISSION)
    cut = logged_after_a("ardusub", speed, rtl)
    assert cut.not_run == (4,)
    assert not _logged(cut).any()
    assert "item 3, NAV_RETURN_TO_LAUNCH" in dict(cut.unsupported)[4]
    kept = logged_after_a("ardusub", rtl, speed)  # the skipped item first: the DO commands all run
    assert kept.not_run == ()
    assert _logged(kept).sum() == 1
    assert logged_after_a("ardusub", speed).not_run == ()


def test_a_condition_distance_holds_back_the_do_commands_until_the_vehicle_is_near() -> None:
    """Found by an audit: CONDITION_DISTANCE was ignored, and the DO commands after it ran at once.
    ArduPilot's mission library runs them when the vehicle is within the distance of the next
    waypoint; a distance that ArduSub refuses (whole metres) never holds, and they never run."""

    def flown(profile: str, distance_m: float, *more: MissionItem) -> Timeline:
        return logged_after_a(
            profile, MissionItem(114, FRAME_MISSION, params=(distance_m, 0.0, 0.0, 0.0)), *more
        )

    near = flown("generic", 100.0)
    x, y = _PROJ.to_xy([_A[1], _B[1]], [_A[0], _B[0]])
    ab = float(np.hypot(x[1] - x[0], y[1] - y[0]))  # A to B, flown level
    speed = MissionConfig().vehicle.speed_mps
    start = float(near.t0_s[_logged(near)][0])
    assert start == pytest.approx(near.t1_s[0] + (ab - 100.0) / speed)
    assert near.not_run == ()
    # a delay after the distance counts from when it holds
    later = flown("generic", 100.0, _delay(20.0))
    assert float(later.t0_s[_logged(later)][0]) == pytest.approx(start + 20.0)
    # farther than the leg: at once; never near enough before B is reached: never
    far = flown("generic", 5_000.0)
    assert float(far.t0_s[_logged(far)][0]) == pytest.approx(near.t1_s[0])
    assert flown("generic", 1.0).not_run == (3,)
    refused = flown("ardusub", 100.0)  # 100.0 m: first byte 0, the absolute frame, refused
    assert refused.not_run == (3,) and not _logged(refused).any()
    assert "CONDITION_DISTANCE that ArduSub refuses" in dict(refused.unsupported)[3]


def test_a_nav_delay_holds_its_seconds_and_lists_a_time_of_day_as_not_modelled() -> None:
    """Found by an audit: a NAV_DELAY until 14:30 UTC (param1 = -1, params 2-4 the time; ArduPilot's
    mission library waits for it whenever param1 is not above 0) was modelled as no wait, and
    nothing said so."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    proj = Projection.from_crs("EPSG:32629")
    vehicle = MissionConfig().replace("vehicle", profile="generic").vehicle  # ArduSub skips them

    def flown(params: tuple[float, float, float, float]) -> Timeline:
        items = (
            MissionItem(16, 3, 41.2, -8.76, -10.0),
            MissionItem(93, FRAME_MISSION, params=params),
            MissionItem(16, 3, 41.2054, -8.76, -10.0),
        )
        return build_timeline(Mission(home, items), proj, vehicle)

    plain = flown((-1.0, -1.0, -1.0, -1.0))  # every field ignored: no wait
    assert plain.unsupported == ()
    assert flown((90.0, 14.0, 30.0, 0.0)).duration_s == pytest.approx(plain.duration_s + 90.0)
    until = flown((-1.0, 14.0, 30.0, 0.0))
    assert until.duration_s == pytest.approx(plain.duration_s)
    assert [(seq, "14:30:00 UTC" in why) for seq, why in until.unsupported] == [(2, True)]
    assert "00:00:00 UTC" in flown((0.0, 0.0, 0.0, 0.0)).unsupported[0][1]


@pytest.mark.parametrize("profile", ["ardusub", "generic"])
def test_a_climb_speed_change_keeps_the_horizontal_speed_except_on_ardusub(profile: str) -> None:
    """Found by an audit: DO_CHANGE_SPEED of the climb speed (speed type 2) was flown as the
    horizontal speed on any vehicle. ArduSub's do_change_speed would take it whatever the type,
    but its start_command skips it first (a later audit: speed type 2 reads as a location in the
    absolute frame), so the vehicle keeps its speed there too."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    proj = Projection.from_crs("EPSG:32629")
    vehicle = MissionConfig().replace("vehicle", profile=profile).vehicle

    def flown(speed_type: float) -> Timeline:
        items = (
            MissionItem(16, 3, 41.2, -8.76, -10.0),
            MissionItem(178, FRAME_MISSION, params=(speed_type, 0.3, -1.0, 0.0)),
            MissionItem(16, 3, 41.2054, -8.76, -10.0),
        )
        return build_timeline(Mission(home, items), proj, vehicle)

    ground, climb = flown(1.0), flown(2.0)
    assert ground.duration_s > 1000.0  # 600 m at 0.3 m/s
    if profile == "ardusub":
        assert climb.duration_s < ground.duration_s / 3
        assert [(seq, "skipped" in why) for seq, why in climb.unsupported] == [(2, True)]
    else:
        assert climb.duration_s < ground.duration_s / 3
        assert [(seq, "climb speed" in why) for seq, why in climb.unsupported] == [(2, True)]


def test_the_legs_to_terrain_frame_items_carry_their_altitude_above_the_seabed(tmp_path: Path) -> None:
    """A leg to a terrain-frame item follows the seabed (the checks place the vehicle along it
    by its altitude, not by a straight depth): the timeline records the commanded altitude on
    it and on a hold there, NaN on the legs flown in depth, and None without a terrain item."""
    import dataclasses

    from synthetic_seabed import bump, line_mission, write_grid

    from auvmission.items import FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_TERRAIN_ALT
    from auvmission.timeline import combine_timelines, seabed_for

    grid = write_grid(tmp_path / "ridge.asc", bump(40.0, 20.0))
    config = MissionConfig().replace("survey", bathymetry=str(grid))
    proj = Projection.from_crs("EPSG:32629")
    seabed = seabed_for(config.survey, proj.crs)
    mission = line_mission((FRAME_GLOBAL_RELATIVE_ALT, -30.0), (FRAME_GLOBAL_TERRAIN_ALT, 12.0))
    held = dataclasses.replace(mission.items[2], params=(30.0, 0.0, 0.0, 0.0))
    mission = dataclasses.replace(mission, items=(*mission.items[:2], held, mission.items[3]))
    timeline = build_timeline(mission, proj, config.vehicle, seabed=seabed)
    assert timeline.seq.tolist() == [2, 3, 3, 4] and timeline.moving.tolist() == [True, True, False, True]
    assert timeline.terrain_alt_m is not None
    np.testing.assert_array_equal(timeline.terrain_alt_m, [np.nan, 12.0, 12.0, np.nan])
    assert timeline.depth1_m[1] == pytest.approx(40.0 - 12.0, abs=1e-3)  # the seabed is 40 m there
    in_depth = line_mission((FRAME_GLOBAL_RELATIVE_ALT, -30.0), (FRAME_GLOBAL_RELATIVE_ALT, -30.0))
    plain = build_timeline(in_depth, proj, config.vehicle)
    assert plain.terrain_alt_m is None
    both = combine_timelines([plain, timeline])
    assert both.terrain_alt_m is not None
    np.testing.assert_array_equal(
        both.terrain_alt_m, [np.nan] * len(plain.t0_s) + [np.nan, 12.0, 12.0, np.nan]
    )


def test_under_ardusub_a_terrain_or_sea_level_waypoint_at_zero_keeps_the_altitude() -> None:
    """do_nav_wp keeps the current altitude in the command's frame when its altitude is 0: a
    terrain-frame waypoint at 0 after one at 8 m keeps 8 m above the seabed (not the seabed). (An
    above-sea-level waypoint ArduSub skips altogether, as ``check`` says: bad alt frame; a generic
    vehicle at 0 above sea level goes to the surface, and an ArduSub mission of nothing else moves
    nowhere.)"""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    a, b = (41.2005, -8.76), (41.201, -8.76)
    proj = Projection.from_crs("EPSG:32629")
    config = MissionConfig()

    def seabed(xy):  # a flat seabed 40 m down
        return np.full(len(xy), 40.0)

    terrain = (MissionItem(16, 10, *a, 8.0), MissionItem(16, 10, *b, 0.0))
    flown = build_timeline(Mission(home, terrain), proj, config.vehicle, seabed=seabed)
    assert flown.terrain_alt_m is not None and flown.terrain_alt_m[-1] == 8.0
    assert flown.depth1_m[-1] == pytest.approx(32.0)
    sea_level = (MissionItem(16, 0, *a, -20.0), MissionItem(16, 0, *b, 0.0))
    with pytest.raises(InputError, match="ArduSub skips every item that would move it"):
        build_timeline(Mission(home, sea_level), proj, config.vehicle)
    generic = build_timeline(
        Mission(home, sea_level), proj, config.replace("vehicle", profile="generic").vehicle
    )
    assert generic.depth1_m[-1] == pytest.approx(0.0)


def test_under_ardusub_the_items_check_says_it_skips_are_not_flown() -> None:
    """Found by an audit: ``check`` said ArduSub skips a NAV_SPLINE_WAYPOINT (and a waypoint above
    home, or in the sea-level frame), while the timeline flew it, so ``evaluate``, ``replay`` and
    ``info`` described a path the vehicle would not take. Under ardusub the vehicle now goes from
    the waypoint before to the one after, and the timeline lists the skipped item; the generic
    profile still flies it."""
    from auvmission.items import NAV_SPLINE_WAYPOINT

    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    a, c = (41.2005, -8.76), (41.2015, -8.76)
    detour = (41.201, -8.755)  # about 420 m east of the line from a to c
    proj = Projection.from_crs("EPSG:32629")
    ardusub, generic = MissionConfig().vehicle, MissionConfig().replace("vehicle", profile="generic").vehicle
    direct = build_timeline(
        Mission(home, (MissionItem(16, 3, *a, -10.0), MissionItem(16, 3, *c, -10.0))), proj, ardusub
    )
    for skipped in (
        MissionItem(NAV_SPLINE_WAYPOINT, 3, *detour, -10.0),
        MissionItem(16, 3, *detour, 5.0),  # 5 m above home
        MissionItem(16, 0, *detour, -10.0),  # the sea-level frame
    ):
        mission = Mission(home, (MissionItem(16, 3, *a, -10.0), skipped, MissionItem(16, 3, *c, -10.0)))
        flown = build_timeline(mission, proj, ardusub)
        assert flown.duration_s == pytest.approx(direct.duration_s, abs=1e-9)
        assert 2 not in set(flown.seq.tolist())
        assert [s for s, why in flown.unsupported if "skipped" in why] == [2]
        east = float(proj.to_xy(np.array([detour[1]]), np.array([detour[0]]))[0][0])
        assert float(np.max(flown.xy1[:, 0])) < east - 300.0
        other = build_timeline(mission, proj, generic)
        assert 2 in set(other.seq.tolist()) and other.duration_s > direct.duration_s + 300.0


def test_a_do_jump_to_no_item_ends_the_mission_there_as_ardupilot_does() -> None:
    """Found by an audit: a DO_JUMP whose target is no item (past the mission, home, NaN) was
    skipped and the items after it flown; AP_Mission's get_next_cmd fails on such a target and
    the mission completes at the jump. A repeat count below -1 never jumps (only -1 is forever)."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    proj = Projection.from_crs("EPSG:32629")
    a, b = MissionItem(16, 3, 41.2, -8.76, -10.0), MissionItem(16, 3, 41.201, -8.76, -10.0)
    far = MissionItem(16, 3, 41.21, -8.76, -10.0)
    up = MissionItem(21, 3, 41.21, -8.76, 0.0)
    vehicle = MissionConfig().vehicle
    before = build_timeline(Mission(home, (a, b)), proj, vehicle)
    for target in (9.0, 0.0, math.nan, -2.0, 70_000.0):
        jump = MissionItem(177, FRAME_MISSION, params=(target, 1.0, 0.0, 0.0))
        flown = build_timeline(Mission(home, (a, b, jump, far, up)), proj, vehicle)
        assert flown.duration_s == pytest.approx(before.duration_s, abs=1e-9), target
        assert set(flown.seq.tolist()) <= {0, 1, 2} and float(flown.depth1_m[-1]) == pytest.approx(10.0)
        assert [why for s, why in flown.unsupported if s == 3] == [
            f"DO_JUMP to {0 if math.isnan(target) else int(target)}, not an item of the mission "
            "(ArduPilot ends the mission here; replay stops)"
        ]
    once = build_timeline(Mission(home, (a, b, far, up)), proj, vehicle)
    never = MissionItem(177, FRAME_MISSION, params=(1.0, -2.0, 0.0, 0.0))
    flown = build_timeline(Mission(home, (a, b, never, far, up)), proj, vehicle)
    assert flown.duration_s == pytest.approx(once.duration_s, abs=1e-9) and not flown.unsupported
    twice = MissionItem(177, FRAME_MISSION, params=(1.0, 1.0, 0.0, 0.0))
    assert (
        build_timeline(Mission(home, (a, b, twice, far, up)), proj, vehicle).duration_s > once.duration_s + 60
    )


def test_a_loop_too_long_to_model_is_one_error_saying_so(monkeypatch) -> None:
    """A DO_JUMP loop repeated so many times that the flown items pass the limit is refused in
    words (an audit found "does not end" said of a finite loop of a million repeats; a negative
    repeat, forever, is not followed and `check` refuses it)."""
    import auvmission.timeline

    monkeypatch.setattr(auvmission.timeline, "MAX_EXECUTED_ITEMS", 1_000)
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    proj = Projection.from_crs("EPSG:32629")
    for repeat in (400.0, 1_000_000.0):
        items = (
            MissionItem(16, 3, 41.2, -8.76, -10.0),
            MissionItem(16, 3, 41.2001, -8.76, -10.0),
            MissionItem(177, FRAME_MISSION, params=(1.0, repeat, 0.0, 0.0)),
        )
        with pytest.raises(InputError, match=r"runs past 1,000 items flown \(its DO_JUMP loops"):
            build_timeline(Mission(home, items), proj, MissionConfig().vehicle)


def test_a_surfacing_elsewhere_goes_there_at_depth_then_rises_on_ardusub() -> None:
    """Found by an audit: a NAV_LAND 111 m from the vehicle was flown as one slanted climb;
    ArduSub's do_surface goes to the location at the depth it is at, and verify_surface then
    ascends there (a generic vehicle keeps the slanted climb)."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    proj = Projection.from_crs("EPSG:32629")
    items = (MissionItem(16, 3, 41.2, -8.76, -30.0), MissionItem(21, 3, 41.201, -8.76, 0.0))
    sub = MissionConfig().vehicle
    flown = build_timeline(Mission(home, items), proj, sub)
    last = flown.seq == 2
    assert np.allclose(flown.depth0_m[last][0], 30.0) and np.allclose(flown.depth1_m[last][-1], 0.0)
    flat = last & np.isclose(flown.depth0_m, 30.0) & np.isclose(flown.depth1_m, 30.0)
    assert flat.any()  # the way there, at 30 m
    rise = last & (flown.horizontal_m < 1e-6)
    assert rise.any() and np.isclose(flown.depth1_m[rise][-1], 0.0)  # then straight up
    across = float(flown.horizontal_m[last].sum())
    expected = across / sub.speed_mps + 30.0 / sub.vertical_speed_mps
    assert float((flown.t1_s - flown.t0_s)[last].sum()) == pytest.approx(expected, rel=1e-6)
    slanted = build_timeline(
        Mission(home, items), proj, MissionConfig().replace("vehicle", profile="generic").vehicle
    )
    assert slanted.duration_s < flown.duration_s - 30.0


def test_a_loop_of_jumps_alone_past_64_ends_the_mission_as_ardupilot_does() -> None:
    """Found by an audit: a DO_JUMP to itself repeated 70 times (or forever) was flown past; the
    mission library's get_next_cmd follows at most 64 jumps in one search, then fails, and the
    mission completes there. A few repeats (3) are followed and lead on."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    proj = Projection.from_crs("EPSG:32629")
    vehicle = MissionConfig().vehicle
    a, up = MissionItem(16, 3, 41.2, -8.76, -10.0), MissionItem(21, 3, 41.2, -8.76, 0.0)

    def flown(repeat: float) -> Timeline:
        jump = MissionItem(177, FRAME_MISSION, params=(2.0, repeat, 0.0, 0.0))  # to itself
        return build_timeline(Mission(home, (a, jump, up)), proj, vehicle)

    for repeat in (64.0, 70.0, -1.0):
        ended = flown(repeat)
        assert float(ended.depth1_m[-1]) == pytest.approx(10.0), repeat
        assert [s for s, why in ended.unsupported if "past the 64 jumps" in why] == [2]
    for repeat in (3.0, 63.0):
        assert float(flown(repeat).depth1_m[-1]) == pytest.approx(0.0), repeat


def test_ardusub_circles_a_loiter_turns_its_whole_turns_at_its_speed_or_rate() -> None:
    """Found by an audit: a NAV_LOITER_TURNS was flown as a waypoint, and 100 turns at depth took
    no time, so evaluate, check and replay --check passed a mission whose error grew to 100 m.
    ArduSub's do_circle goes to the circle's edge nearest the vehicle and circles the whole turns
    AP_Mission keeps, at the vehicle's speed or at AC_Circle's 20 deg/s where that is slower."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    proj = Projection.from_crs("EPSG:32629")
    vehicle = MissionConfig().vehicle  # 1.5 m/s
    start = MissionItem(16, 3, 41.2, -8.76, -10.0)
    centre = (41.2005, -8.76)  # about 55 m north of start

    def flown(p1: float, p3: float) -> Timeline:
        circle = MissionItem(NAV_LOITER_TURNS, 3, *centre, -10.0, (p1, 0.0, p3, 0.0))
        return build_timeline(Mission(home, (start, circle)), proj, vehicle)

    cx, cy = proj.to_xy([centre[1]], [centre[0]])
    sx, sy = proj.to_xy([-8.76], [41.2])
    to_edge_s = (math.dist((cx[0], cy[0]), (sx[0], sy[0])) - 20.0) / vehicle.speed_mps
    wide = flown(3.7, 20.0)  # 3 whole turns of 20 m at 1.5 m/s (the rate allows 7 m/s)
    assert wide.t1_s[-1] - wide.t0_s[1] == pytest.approx(to_edge_s + 3 * 2 * math.pi * 20.0 / 1.5, rel=1e-6)
    ends = wide.xy1[wide.seq == 2]
    radii = np.hypot(ends[:, 0] - cx[0], ends[:, 1] - cy[0])
    assert np.allclose(radii, 20.0, atol=1e-6) and len(ends) == 1 + 3 * 16  # to the edge, a 16-gon each turn
    assert np.allclose(ends[-1], ends[0], atol=1e-6)  # back where the turns began

    # clockwise seen from above for a positive radius, counter-clockwise for a negative one
    def turning(p3: float) -> float:  # the z of the cross product of the last two legs
        (ax, ay), (bx, by) = np.diff(flown(1.0, p3).xy1[-3:], axis=0)
        return float(ax * by - ay * bx)

    turn_of = {p3: turning(p3) for p3 in (20.0, -20.0)}
    assert turn_of[20.0] < 0.0 < turn_of[-20.0]
    tight = flown(2.0, 2.0)  # 2 m: the rate (20 deg/s, 18 s a turn) is slower than 1.5 m/s
    assert tight.t1_s[-1] - tight.t0_s[1] == pytest.approx(
        (math.dist((cx[0], cy[0]), (sx[0], sy[0])) - 2.0) / 1.5 + 2 * 18.0, rel=1e-6
    )
    none = flown(0.0, 20.0)  # no turns: on as soon as it reaches the edge
    assert none.t1_s[-1] - none.t0_s[1] == pytest.approx(to_edge_s, rel=1e-6)
    generic = build_timeline(
        Mission(home, (start, MissionItem(NAV_LOITER_TURNS, 3, *centre, -10.0, (3.0, 0.0, 20.0, 0.0)))),
        proj,
        MissionConfig().replace("vehicle", profile="generic").vehicle,
    )
    assert "turns not modelled" in dict(generic.unsupported)[2]


def test_the_do_commands_after_a_loop_run_as_its_last_pass_starts_when_do_commands_precede_its_jump() -> None:
    """Found by an audit: AP_Mission's navigation search counts a DO_JUMP out as it takes its last
    repeat, and its DO chain, running the DO commands before the jump, then goes on through the
    jump (get_next_do_cmd counts nothing) to the DO commands after it: a speed change after the
    loop set the speed of its last pass. Without a DO command before the jump, nothing changes."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    a, b, c = (41.2, -8.76), (41.2027, -8.76), (41.2027, -8.7564)
    relay = MissionItem(DO_SET_RELAY, FRAME_MISSION, params=(0.0, 1.0, 0.0, 0.0))
    loop = [
        MissionItem(16, 3, *a, -20.0),
        MissionItem(16, 3, *b, -20.0),
        relay,
        MissionItem(177, FRAME_MISSION, params=(1.0, 1.0, 0.0, 0.0)),  # to item 1 (a), once
        MissionItem(178, FRAME_MISSION, params=(1.0, 2.0, -1.0, 0.0)),  # 2 m/s
        MissionItem(16, 3, *c, -20.0),
    ]
    proj = Projection.from_crs("EPSG:32629")
    vehicle = MissionConfig().vehicle  # 1.5 m/s

    def speeds(items: list[MissionItem]) -> NDArray[np.float64]:
        tl = build_timeline(Mission(home, tuple(items)), proj, vehicle)
        level = (tl.depth0_m == 20.0) & (tl.depth1_m == 20.0) & tl.moving
        run = np.hypot(*(tl.xy1 - tl.xy0).T)[level] / (tl.t1_s - tl.t0_s)[level]
        return np.round(run, 6)

    # a->b at 1.5, b->a and a->b (the last pass) at 2 once the chain ran through the jump, b->c at 2
    assert list(speeds(loop)) == [1.5, 2.0, 2.0, 2.0]
    assert list(speeds([it for it in loop if it is not relay])) == [1.5, 1.5, 1.5, 2.0]
    tl = build_timeline(Mission(home, tuple(loop)), proj, vehicle)
    assert [s for s, _ in tl.run_early] == [5] and "runs early too" in dict(tl.run_early)[5]
    assert 5 not in dict(tl.unsupported)  # modelled: a note, not an item flown otherwise
    findings = check_mission(Mission(home, tuple(loop)), MissionConfig(), budgets=False)
    assert [f.code for f in findings if f.seq == 5] == ["runs-early"]


def test_ardusub_keeps_an_altitude_in_whole_centimetres_and_surfaces_within_10_cm() -> None:
    """Found by an audit: AP_Mission keeps ``packet.z * 100.0f`` as whole centimetres, so a
    waypoint at -0.005 m is at altitude 0 to ArduSub (it keeps its depth: no fix), and one at
    +0.004 m is not above home (it is flown, not skipped); and a hold 25 cm under water counted as
    a GPS fix, where ArduSub's SURFACE_DEPTH is 10 cm."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    proj = Projection.from_crs("EPSG:32629")
    config = MissionConfig()

    def flown(alt_m: float) -> Timeline:
        return build_timeline(Mission(home, _surfacing_at(alt_m)), proj, config.vehicle)

    for alt in (-0.005, 0.004):
        kept = flown(alt)
        assert len(kept.fix_time_s) == 1 and float(np.min(kept.depth1_m[1:])) == pytest.approx(20.0)
        assert 2 not in dict(kept.unsupported)  # flown (at its depth), not skipped
        found = check_mission(Mission(home, _surfacing_at(alt)), config, budgets=False)
        assert [f.code for f in found if f.seq == 2] == ["keeps-depth"]
        assert "which ArduPilot keeps as 0 (whole centimetres)" in next(
            f.message for f in found if f.seq == 2
        )
    assert len(flown(-0.01).fix_time_s) == 2  # 1 cm: a surfacing, and at the surface
    assert len(flown(-0.25).fix_time_s) == 1  # 25 cm under water: no fix
    assert len(flown(-0.1).fix_time_s) == 2


def _surfacing_at(alt_m: float) -> tuple[MissionItem, ...]:
    """20 m deep to a waypoint at ``alt_m`` held 60 s (a surfacing when it reaches the surface),
    and back down."""
    a, b = (41.2005, -8.76), (41.201, -8.76)
    return (
        MissionItem(16, 3, *a, -20.0),
        MissionItem(16, 3, *b, alt_m, (60.0, 0.0, 0.0, 0.0)),
        MissionItem(16, 3, *a, -20.0),
    )


def test_holds_at_the_surface_add_up_to_a_fix() -> None:
    """Found by an audit: 60 s at the surface held as two NAV_LOITER_TIMEs of 30 s took no fix,
    where one of 60 s took one; a dive between the holds starts the count again."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    spot = (41.2005, -8.76)
    proj = Projection.from_crs("EPSG:32629")
    vehicle = MissionConfig().vehicle  # surface_wait_s = 60
    down = MissionItem(16, 3, *spot, -20.0)
    land = MissionItem(21, 3, *spot, 0.0)

    def hold(seconds: float) -> MissionItem:
        return MissionItem(19, 3, *spot, 0.0, (seconds, 0.0, 0.0, 0.0))

    def fixes(items: tuple[MissionItem, ...]) -> int:
        return len(build_timeline(Mission(home, items), proj, vehicle).fix_time_s) - 1

    assert fixes((down, land, hold(60.0), down)) == 1
    assert fixes((down, land, hold(30.0), hold(30.0), down)) == 1
    assert fixes((down, land, hold(30.0), hold(20.0), down)) == 0
    assert fixes((down, land, hold(30.0), down, land, hold(30.0), down)) == 0
    assert fixes((down, land, hold(60.0), hold(60.0), down)) == 2


def test_a_do_command_a_condition_holds_back_past_a_loop_s_last_pass_runs_after_it_only() -> None:
    """Found by an audit: with a CONDITION_DELAY longer than the last pass before the jump, the
    DO command after the loop, whose early run the next navigation item drops, was said both to
    run early and not to run; it runs after the loop, and nothing is said."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    a, b, c = (41.2, -8.76), (41.2005, -8.76), (41.2005, -8.7564)  # a to b: 37 s
    items = (
        MissionItem(16, 3, *a, -20.0),
        MissionItem(16, 3, *b, -20.0),
        # CONDITION_DELAY of 100 s (a value whose stored bits ArduSub's frame check passes)
        MissionItem(112, FRAME_MISSION, params=(100.00001, 0.0, 0.0, 0.0)),
        MissionItem(177, FRAME_MISSION, params=(1.0, 1.0, 0.0, 0.0)),
        MissionItem(178, FRAME_MISSION, params=(1.0, 2.0, -1.0, 0.0)),
        MissionItem(16, 3, *c, -20.0),
    )
    tl = build_timeline(Mission(home, items), Projection.from_crs("EPSG:32629"), MissionConfig().vehicle)
    assert tl.run_early == () and 5 not in tl.not_run and not tl.unsupported
    last = tl.seq == 6
    took = tl.t1_s[last].max() - tl.t0_s[last].min()
    assert np.hypot(*(tl.xy1 - tl.xy0)[last].T).sum() / took > 1.5  # the speed changed on the way
    findings = check_mission(Mission(home, items), MissionConfig(), budgets=False)
    assert not [f for f in findings if f.seq == 5]


def test_a_circle_is_flown_as_ardusub_4_5_stores_it_and_a_runaway_of_circles_is_refused() -> None:
    """Found by an audit: a radius above 255 m was flown at a tenth (old ArduSub) while the
    direction was 4.5's; a vehicle within 3 m of the edge flew a leg to it; and 255 turns in a
    loop of DO_JUMPs built millions of legs until memory ran out."""
    home = MissionItem(16, 0, 41.2, -8.76, 0.0)
    proj = Projection.from_crs("EPSG:32629")
    vehicle = MissionConfig().vehicle
    start = MissionItem(16, 3, 41.2, -8.76, -10.0)
    wide = MissionItem(NAV_LOITER_TURNS, 3, 41.2, -8.76 + 0.012, -10.0, (1.0, 0.0, 1009.0, 0.0))
    tl = build_timeline(Mission(home, (start, wide)), proj, vehicle)
    turn = tl.seq == 2
    cx, cy = proj.to_xy([-8.76 + 0.012], [41.2])
    radii = np.hypot(tl.xy1[turn][:, 0] - cx[0], tl.xy1[turn][:, 1] - cy[0])
    assert np.allclose(radii, 1000.0, atol=1e-6)  # stored in whole tens, read back as such
    # 2 m from the edge of a 20 m circle: it circles from there, with no leg to the edge
    near = MissionItem(NAV_LOITER_TURNS, 3, 41.2 + 18.0 / 111_000, -8.76, -10.0, (1.0, 0.0, 20.0, 0.0))
    tl = build_timeline(Mission(home, (start, near)), proj, vehicle)
    assert (tl.seq == 2).sum() == 16
    loop = (
        start,
        MissionItem(NAV_LOITER_TURNS, 3, 41.2, -8.757, -10.0, (255.0, 0.0, 250.0, 0.0)),
        MissionItem(177, FRAME_MISSION, params=(2.0, 30000.0, 0.0, 0.0)),
    )
    with pytest.raises(InputError, match=r"flies more than 400,000 legs .*too long to model"):
        build_timeline(Mission(home, loop), proj, vehicle)
