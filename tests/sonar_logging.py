"""Reading sonar logging commands back from written missions, independently of the library."""

from __future__ import annotations

import dataclasses

import numpy as np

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


def _counted_legs(route: Route, mode: str) -> tuple[list[bool], list[bool]]:
    """Per leg of the route, whether the map of ``mode`` counts it as a sonar leg, and whether it
    lies within 1 degree of that rule's edge (either way is right there): the transects; with
    ``all`` every other leg that moves; with ``parallel`` the other legs within 10 degrees of the
    lines' heading (the length-weighted mean direction of the transect legs, as axes)."""
    d = np.diff(route.xy_m, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    transect = route.purpose == TRANSECT
    if mode == "logged":
        return transect.tolist(), [False] * len(transect)
    if mode == "all":
        return (transect | (length > 0)).tolist(), [False] * len(transect)
    doubled = 2.0 * np.arctan2(d[:, 0], d[:, 1])
    w = length * transect
    lines = np.degrees(np.arctan2((w * np.sin(doubled)).sum(), (w * np.cos(doubled)).sum()) / 2.0)
    heading = np.degrees(np.arctan2(d[:, 0], d[:, 1]))
    off = np.abs((heading - lines + 90.0) % 180.0 - 90.0)
    counted = transect | ((length > 0) & (off <= 10.0))
    edge = ~transect & (length > 0) & (off > 9.0) & (off < 11.0)
    return counted.tolist(), edge.tolist()


def check_brackets(route: Route, mission: Mission, payload: PayloadConfig, mode: str = "parallel") -> None:
    """The legs flown with logging are exactly the route's legs the map of ``sonar_legs = mode``
    counts (the transects, and with ``parallel`` or ``all`` the other legs it counts); every
    surfacing item, the descent from home and the final ascent are flown with the sonar off."""
    flown = flown_states(mission, payload)
    counted, edge = _counted_legs(route, mode)
    vertex_of = {int(s): i for i, s in enumerate(route.vertex_seq)}
    for seq, logging in flown.items():
        item = mission.all_items[seq]
        i = vertex_of.get(seq)
        if i is None or i == 0:  # a surfacing item, the final ascent or the first descent
            assert not logging, f"item {seq} ({item.command}) is flown with the sonar on"
        elif not edge[i - 1]:
            assert logging == counted[i - 1], f"leg {i - 1} to item {seq}"
    assert sum(flown[int(s)] for s in route.vertex_seq[1:]) >= int((route.purpose == TRANSECT).sum())


def with_payload(plan: Plan, payload: PayloadConfig, **vehicle: str) -> Plan:
    config = dataclasses.replace(plan.config, payload=payload)
    return dataclasses.replace(plan, config=config.replace("vehicle", **vehicle) if vehicle else config)
