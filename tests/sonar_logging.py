"""Reading sonar logging commands back from written missions, independently of the library."""

from __future__ import annotations

import dataclasses

from auvmission.config import PayloadConfig
from auvmission.items import DO_SET_RELAY, DO_SET_SERVO, NAV_LAND, NAV_LOITER_TIME, NAV_WAYPOINT, Mission
from auvmission.plan import Plan
from auvmission.route import TRANSECT, Route

CONTROLS = {
    "relay": PayloadConfig(sonar_control="relay", relay=3),
    "servo": PayloadConfig(sonar_control="servo", servo_channel=11, pwm_on=1800, pwm_off=1200),
}


def logging_state(payload: PayloadConfig, command: int, param1: float, param2: float) -> bool | None:
    """What a written switch command means, read independently of the library: on, off, or None
    when it is not the sonar's."""
    if payload.sonar_control == "relay" and command == DO_SET_RELAY and param1 == payload.relay:
        assert param2 in (0.0, 1.0)
        return param2 == 1.0
    if payload.sonar_control == "servo" and command == DO_SET_SERVO and param1 == payload.servo_channel:
        assert param2 in (payload.pwm_on, payload.pwm_off)
        return param2 == payload.pwm_on
    return None


def flown_states(mission: Mission, payload: PayloadConfig) -> dict[int, bool]:
    """For each navigation item (seq), whether the sonar logs while the vehicle flies to it (the
    switches after the previous navigation item have run); every switch must change the state."""
    state = False
    flown: dict[int, bool] = {}
    for seq, item in enumerate(mission.all_items):
        if seq == 0:
            continue
        if item.command in (DO_SET_RELAY, DO_SET_SERVO):
            new = logging_state(payload, item.command, *item.params[:2])
            assert new is not None, f"item {seq} switches something that is not the sonar"
            assert new != state, f"item {seq} switches the sonar {'on' if new else 'off'} again"
            state = new
        elif item.command in (NAV_WAYPOINT, NAV_LAND, NAV_LOITER_TIME):
            flown[seq] = state
    assert not state, "the sonar is left logging at the end of the mission"
    return flown


def check_brackets(route: Route, mission: Mission, payload: PayloadConfig) -> None:
    """The legs flown with logging are exactly the route's transect legs; every surfacing item,
    the descent from home and the final ascent are flown with the sonar off."""
    flown = flown_states(mission, payload)
    vertex_of = {int(s): i for i, s in enumerate(route.vertex_seq)}
    for seq, logging in flown.items():
        item = mission.all_items[seq]
        i = vertex_of.get(seq)
        if i is None or i == 0:  # a surfacing item, the final ascent or the first descent
            assert not logging, f"item {seq} ({item.command}) is flown with the sonar on"
        else:
            assert logging == (route.purpose[i - 1] == TRANSECT), f"leg {i - 1} to item {seq}"
    assert sum(flown[int(s)] for s in route.vertex_seq[1:]) == int((route.purpose == TRANSECT).sum())


def with_payload(plan: Plan, payload: PayloadConfig, **vehicle: str) -> Plan:
    config = dataclasses.replace(plan.config, payload=payload)
    return dataclasses.replace(plan, config=config.replace("vehicle", **vehicle) if vehicle else config)
