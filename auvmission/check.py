"""A mission checker that knows the vehicle: what it refuses, ignores or cannot fly.

:func:`check_mission` lints any mission (ours or anyone's) against a vehicle's rules and the
mission file's budgets, and returns :class:`~auvmission.findings.Finding` rows. A finding of
severity ``error`` means the vehicle will not fly the mission as written (it skips an item,
refuses the upload, runs out of battery or depth rating); a ``warning`` means it flies it, but
not quite as a reader of the file would expect (an acceptance radius it ignores, a sonar leg
past ``max_sigma_m``).

:func:`check_mission` runs the rules on the items (:mod:`auvmission.item_rules`, which lists
ArduSub's) and then :func:`check_timeline` on the mission as flown: sigma on the sonar legs, the
time and energy budgets, the seabed clearance (a leg to a terrain-frame item, frames 10 and 11,
follows the seabed) and the depth of those legs against the depth rating (the seabed's along the
leg less the altitude, which the items alone do not tell). Tests: ``tests/test_check.py``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from auvmission.arguments import instance_of, one_of
from auvmission.bathymetry import (
    MIN_WAYPOINT_DEPTH_M,
    Bathymetry,
    UnknownSeabed,
    clearance_problems,
    path_depth_samples,
    read_bathymetry,
    unknown_seabed,
)
from auvmission.config import PROFILES, MissionConfig
from auvmission.enums import SonarControl, SonarLegs
from auvmission.errors import InputError
from auvmission.fence import fence_problems
from auvmission.findings import Finding
from auvmission.item_rules import check_items, jump_target_valid
from auvmission.items import DO_JUMP, NAV_LOITER_UNLIM, Mission, command_name
from auvmission.navigation import NavigationModel, navigation_model
from auvmission.projection import Projection
from auvmission.timeline import SURFACE_DEPTH_M, FlownMission, Timeline, fly_mission
from auvmission.timeline_queries import flown_path, last_look_tau_s, logging_legs, sonar_legs

__all__ = ["check_mission", "check_timeline"]


def check_timeline(
    timeline: Timeline,
    config: MissionConfig,
    model: NavigationModel,
    *,
    budgets: bool = True,
    bathymetry: Bathymetry | None = None,
    crs: str = "",
) -> list[Finding]:
    """The findings of the flown mission: sigma on sonar legs, budgets (unless ``budgets`` is
    False), seabed clearance and the depth of the legs that follow the seabed (with
    ``bathymetry`` in ``crs``)."""
    sonar = sonar_legs(timeline, config.optimizer.sonar_legs, payload=config.payload)
    findings = (
        _sigma_findings(timeline, sonar, config, model)
        + _transect_logging_findings(timeline, sonar, config)
        + _unlogged_findings(timeline, sonar, config)
    )
    if budgets:
        findings += _budget_findings(timeline, config)
    if bathymetry is not None and len(timeline.xy0):
        findings += _seabed_findings(timeline, bathymetry, crs)
        findings += _terrain_depth_findings(timeline, bathymetry, crs, config.vehicle.max_depth_m)
    return findings


def _sigma_findings(
    timeline: Timeline, sonar: NDArray[np.bool_], config: MissionConfig, model: NavigationModel
) -> list[Finding]:
    """A warning for each sonar leg (``sonar``, per segment) whose position error passes
    ``max_sigma_m``."""
    findings: list[Finding] = []
    if not sonar.any():
        switched_on = any(
            config.payload.logging_switch(cmd, p1, p2) in ("on", "toggle")
            for _, _, cmd, p1, p2 in timeline.switches
        )
        if config.optimizer.sonar_legs == SonarLegs.LOGGED and switched_on:
            findings.append(
                Finding(
                    "error",
                    "no-logging",
                    "the sonar logs on no leg flown level below the surface (it is switched on only "
                    "at the surface, in a dive or climb, or while holding): the survey records nothing",
                )
            )
        return findings
    # at each leg's last cell look, as the planner's surfacings, the map and the replay take it
    sigma = model.sigma(last_look_tau_s(timeline, config.optimizer.cell_m[0] / 2.0))
    over = np.flatnonzero(sonar & (sigma > config.navigation.max_sigma_m + 1e-9))
    for seq in sorted({int(s) for s in timeline.seq[over]}):
        worst = float(sigma[over][timeline.seq[over] == seq].max())
        findings.append(
            Finding(
                "warning",
                "sigma",
                f"sonar leg to item {seq} reaches a position error of {worst:.2f} m, past "
                f"max_sigma_m = {config.navigation.max_sigma_m:g} m",
                seq,
            )
        )
    return findings


#: Share of the transects flown with the sonar off past which ``check`` says the switches may be
#: swapped (a planned mission logs every transect; run-outs and seams are a few per cent).
MOSTLY_UNLOGGED = 0.5


def _transect_logging_findings(
    timeline: Timeline, logged: NDArray[np.bool_], config: MissionConfig
) -> list[Finding]:
    """With ``sonar_legs = "logged"`` (``logged``: its sonar legs): a warning when most of the
    transects (the legs parallel to the lines) are flown with the sonar off while it logs
    elsewhere, as when its on and off commands are swapped and it logs the turns."""
    if config.optimizer.sonar_legs != SonarLegs.LOGGED:
        return []
    transects = sonar_legs(timeline, SonarLegs.PARALLEL)
    length = timeline.horizontal_m
    transect_m = float(length[transects].sum())
    off_m = float(length[transects & ~logged].sum())
    if not logged.any() or transect_m <= 0.0 or off_m <= MOSTLY_UNLOGGED * transect_m:
        return []
    elsewhere_m = float(length[logged & ~transects].sum())
    return [
        Finding(
            "warning",
            "logging-off-transects",
            f"the sonar is off along {off_m / transect_m:.0%} of the transects ({off_m:.0f} of "
            f"{transect_m:.0f} m of legs along the lines) and logs {elsewhere_m:.0f} m elsewhere: are its "
            "on and off commands swapped?",
        )
    ]


def _unlogged_findings(timeline: Timeline, sonar: NDArray[np.bool_], config: MissionConfig) -> list[Finding]:
    """With ``[payload] sonar_control`` and a ``sonar_legs`` mode other than ``logged``: a warning for
    each leg the mode counts as a sonar leg while the mission's logging commands have the sonar
    off there (found by an audit: a plan's transit along a no-go hole, parallel to the transects,
    was in its map and flown with the sonar off, 5.9 % of the cells below C where the logged legs
    give 7.3 %)."""
    if config.payload.sonar_control == SonarControl.NONE or config.optimizer.sonar_legs == SonarLegs.LOGGED:
        return []
    logged = logging_legs(timeline, config.payload)
    if not logged.any():  # never switched on: the no-logging finding says so, once
        return []
    unlogged = sonar & ~logged
    findings = []
    for seq in sorted({int(s) for s in timeline.seq[unlogged]}):
        metres = float(timeline.horizontal_m[unlogged][timeline.seq[unlogged] == seq].sum())
        findings.append(
            Finding(
                "warning",
                "unlogged-sonar-leg",
                f"the leg to item {seq} ({metres:.0f} m) counts as a sonar leg (sonar_legs = "
                f'"{config.optimizer.sonar_legs}") but the mission has the sonar logging off there: the '
                'map counts data the sonar does not record (sonar_legs = "logged" counts what it logs)',
                seq,
            )
        )
    return findings


def _budget_findings(timeline: Timeline, config: MissionConfig) -> list[Finding]:
    """An error past the endurance or the battery, a warning into their reserve."""
    findings: list[Finding] = []
    vehicle = config.vehicle
    if timeline.duration_s > vehicle.endurance_s:
        findings.append(
            Finding(
                "error",
                "endurance",
                f"the mission takes {timeline.duration_s:.0f} s, "
                f"past endurance_s = {vehicle.endurance_s:g} s",
            )
        )
    elif timeline.duration_s > vehicle.usable_endurance_s:
        findings.append(
            Finding(
                "warning",
                "endurance",
                f"the mission takes {timeline.duration_s:.0f} s, into the reserve: endurance_s less "
                f"reserve_fraction = {vehicle.reserve_fraction:g} leaves {vehicle.usable_endurance_s:.0f} s",
            )
        )
    energy = timeline.energy_wh(vehicle)
    if energy > vehicle.battery_wh:
        findings.append(
            Finding(
                "error",
                "battery",
                f"the mission needs {energy:.0f} Wh, past battery_wh = {vehicle.battery_wh:g} Wh",
            )
        )
    elif energy > vehicle.usable_battery_wh:
        findings.append(
            Finding(
                "warning",
                "battery",
                f"the mission needs {energy:.0f} Wh, into the reserve: battery_wh less "
                f"reserve_fraction = {vehicle.reserve_fraction:g} leaves {vehicle.usable_battery_wh:.0f} Wh",
            )
        )
    return findings


def _seabed_findings(timeline: Timeline, bathymetry: Bathymetry, crs: str) -> list[Finding]:
    """An error where the path comes within 1 m of the seabed (``bathymetry``, in ``crs``); a leg
    to a terrain-frame item follows the seabed at its altitude
    (:func:`auvmission.bathymetry.path_depth_samples`)."""
    path, depths, altitudes = flown_path(timeline)
    unknown = unknown_seabed(path, depths, bathymetry, crs, altitudes_m=altitudes)
    blind = [] if unknown is None else [_unknown_seabed_finding(unknown, bathymetry, crs, timeline)]
    problem = clearance_problems(path, depths, bathymetry, crs, altitudes_m=altitudes)
    if problem is None:
        return blind
    # where, and the leg's item (found by an audit: "within -4.00 m", with no item and no place);
    # leg k of the flown path is segment k
    clearance, xy, k = problem
    lon, lat = Projection.from_crs(crs).to_lonlat(xy[:1], xy[1:])
    how = f"goes {-clearance:.2f} m below" if clearance < 0 else f"comes within {clearance:.2f} m of"
    return [
        Finding(
            "error",
            "seabed",
            f"the path {how} the seabed ({bathymetry.source}) on the leg to this item, at lat "
            f"{float(lat[0]):.6f}, lon {float(lon[0]):.6f}; at least 1 m is needed",
            int(timeline.seq[k]),
        ),
        *blind,
    ]


def _unknown_seabed_finding(
    unknown: UnknownSeabed, bathymetry: Bathymetry, crs: str, timeline: Timeline
) -> Finding:
    """A warning where the submerged path passes over cells of no depth: nothing is checked there."""
    lon, lat = Projection.from_crs(crs).to_lonlat(unknown.xy[:1], unknown.xy[1:])
    return Finding(
        "warning",
        "seabed-unknown",
        f"{unknown.legs} submerged leg(s) pass over cells that {bathymetry.source} gives no depth "
        f"(NODATA, or off the grid), for up to {unknown.longest_m:.0f} m on the leg to this item "
        f"(at lat {float(lat[0]):.6f}, lon {float(lon[0]):.6f}): the seabed clearance is not checked there",
        int(timeline.seq[unknown.leg]),
    )


def _logging_findings(mission: Mission, config: MissionConfig) -> list[Finding]:
    """A finding when the mission file names the sonar's switch (``[payload] sonar_control``) and
    no command of the mission switches it on: an error when the map counts the logged legs
    (``sonar_legs = "logged"``), else a warning (the vehicle flies it; the sonar logs nothing)."""
    payload = config.payload
    if payload.sonar_control == SonarControl.NONE:
        return []
    if any(
        payload.logging_switch(i.command, i.params[0], i.params[1]) in ("on", "toggle") for i in mission.items
    ):
        return []
    relay = payload.sonar_control == SonarControl.RELAY
    command, code = ("DO_SET_RELAY", 181) if relay else ("DO_SET_SERVO", 183)
    switch = f"relay {payload.relay}" if relay else f"servo channel {payload.servo_channel}"
    others = sorted({f"{i.params[0]:g}" for i in mission.items if i.command == code})
    also = (
        f"; its {command} items switch {'relay' if relay else 'channel'} {', '.join(others)}"
        if others
        else ""
    )
    logged = config.optimizer.sonar_legs == SonarLegs.LOGGED
    return [
        Finding(
            "error" if logged else "warning",
            "no-logging",
            f"no {command} switches the sonar on ([payload] sonar_control = {payload.sonar_control!r}, "
            f"{switch}){also}: the sonar never logs",
        )
    ]


#: What a ``not-modelled`` finding adds to the reason the mission could not be flown.
NOT_MODELLED = (
    "the mission as flown could not be modelled, so its navigation error, seabed clearance, time and "
    "energy were not checked"
)


def _terrain_depth_findings(
    timeline: Timeline, bathymetry: Bathymetry, crs: str, max_depth_m: float
) -> list[Finding]:
    """An error for each terrain-frame item the leg to which goes past ``max_depth_m``: the
    vehicle follows the seabed there, so the leg's deepest point is the deepest seabed sampled
    along it (on the grid) less the altitude, wherever it lies between the leg's ends; the error
    the depth frames give for an item too deep (``too-deep``); and one for each such leg that
    the seabed brings up to less than ``MIN_WAYPOINT_DEPTH_M`` of depth (``too-shallow``). A
    leg's start is the previous leg's end (or a depth-frame item, which :func:`check_items`
    judges), and a hold stays where its leg ended: neither is judged again."""
    path, depths, altitudes = flown_path(timeline)
    if altitudes is None:
        return []
    _, leg, seabed, depth = path_depth_samples(path, depths, bathymetry, crs, altitudes_m=altitudes)
    start = np.append(True, leg[1:] != leg[:-1])
    judged = np.isfinite(altitudes[leg + 1]) & timeline.moving[leg] & ~start
    over = np.flatnonzero(judged & (depth > max_depth_m))
    findings: list[Finding] = []
    for seq in sorted({int(s) for s in timeline.seq[leg[over]]}):
        mine = over[timeline.seq[leg[over]] == seq]
        worst = int(mine[np.argmax(depth[mine])])
        findings.append(
            Finding(
                "error",
                "too-deep",
                f"the leg to item {seq} follows the seabed {altitudes[leg[worst] + 1]:g} m above it "
                f"(terrain frame) down to {depth[worst]:.2f} m depth, beyond the vehicle's "
                f"{max_depth_m:g} m (max_depth_m)",
                seq,
            )
        )
    # found by an audit: over a shoal shallower than the altitude the leg would follow the seabed
    # up through the surface (the depth is cut at 0 there), and nothing said so
    # a leg from the surface or a depth-frame item converges on its altitude, through every depth
    # between (found by an audit: a descent from home was an error "up to 0.42 m"); it is
    # judged only where the seabed brings it shallower than both its ends
    between = np.isfinite(altitudes[leg]) & np.isfinite(altitudes[leg + 1])
    rises = depth < np.minimum(depths[leg], depths[leg + 1]) - 0.5
    shallow = np.flatnonzero(judged & (between | rises) & (depth < MIN_WAYPOINT_DEPTH_M))
    for seq in sorted({int(s) for s in timeline.seq[leg[shallow]]}):
        mine = shallow[timeline.seq[leg[shallow]] == seq]
        worst = int(mine[np.lexsort((seabed[mine], depth[mine]))[0]])  # shallowest, then over the least water
        findings.append(
            Finding(
                "error",
                "too-shallow",
                f"the leg to item {seq} follows the seabed {altitudes[leg[worst] + 1]:g} m above it "
                f"(terrain frame) over a seabed {seabed[worst]:.2f} m deep, up to {depth[worst]:.2f} m "
                f"depth, less than the {MIN_WAYPOINT_DEPTH_M:g} m a waypoint keeps (at the surface "
                "where the seabed is shallower than the altitude): lower the altitude, or plan in "
                "the depth frame there",
                seq,
            )
        )
    return findings


def _end_findings(mission: Mission, timeline: Timeline) -> list[Finding]:
    """Where the flown mission leaves the vehicle (found by an audit: a NAV_LOITER_UNLIM at depth,
    and a mission whose last item is below the surface, passed with no finding). ArduSub's
    ``verify_loiter_unlimited`` never completes, and after the last item its ``exit_mission``
    loiters where the vehicle is (else holds depth): either way it stays there, submerged unless
    at the surface, until the operator takes over or the battery runs out."""
    items = mission.all_items
    for seq, _ in timeline.unsupported:
        if 0 <= seq < len(items) and items[seq].command == NAV_LOITER_UNLIM:
            depth = float(timeline.depth1_m[-1])
            below = depth > SURFACE_DEPTH_M
            where = f"at {depth:.1f} m depth" if below else "at the surface"
            later = len(items) - 1 - seq
            return [
                Finding(
                    "error" if below else "warning",
                    "endless-loiter",
                    f"NAV_LOITER_UNLIM: the vehicle holds here {where} until the operator takes over "
                    "(it never completes)"
                    + (f"; the {later} item(s) after it are never flown" if later else ""),
                    seq,
                )
            ]
    depth = float(timeline.depth1_m[-1])
    if depth <= SURFACE_DEPTH_M:
        return []
    last, where = len(items) - 1, ": after its last item"
    for seq, _ in timeline.unsupported:  # found by an audit: a DO_JUMP to no item ends the mission
        item = items[seq] if 0 <= seq < len(items) else None
        if item is not None and item.command == DO_JUMP and not jump_target_valid(item.params[0], len(items)):
            later = len(items) - 1 - seq
            last, where = (
                seq,
                " at its DO_JUMP to no item"
                + (f" (the {later} item(s) after it are never flown):" if later else ":"),
            )
    return [
        Finding(
            "warning",
            "ends-submerged",
            f"the mission ends {depth:.1f} m deep{where} the vehicle holds there (ArduSub "
            "loiters) until the operator takes over; end it with a surfacing (NAV_LAND: ArduSub keeps "
            "its depth at a waypoint at altitude 0) to recover the vehicle",
            last,
        )
    ]


def _not_run_findings(mission: Mission, timeline: Timeline) -> list[Finding]:
    """A warning for each DO or condition command the vehicle reaches but never runs (found by an
    audit: a sonar switch after an item ArduSub skips was said to run): the timeline's note says
    why (a condition that does not hold before the next navigation item, or a skipped item before
    it, where ArduPilot's mission library stops running DO commands)."""
    notes = dict(timeline.unsupported)
    items = mission.all_items
    return [
        Finding("warning", "not-run", notes.get(seq, command_name(items[seq].command)), seq)
        for seq in timeline.not_run
        if 0 <= seq < len(items)
    ] + [
        Finding("warning", "runs-early", note, seq)
        for seq, note in timeline.run_early
        if 0 <= seq < len(items)
    ]


def check_mission(
    mission: Mission,
    config: MissionConfig,
    *,
    vehicle: str | None = None,
    budgets: bool = True,
    flown: FlownMission | None = None,
) -> list[Finding]:
    """Every finding of a mission: :func:`check_items` against the vehicle (default: the mission
    file's ``[vehicle] profile``, its ``max_mission_items`` and ``max_depth_m``), then
    :func:`check_timeline` on the mission as flown (:func:`auvmission.timeline.fly_mission`,
    with the mission file's bathymetry for the seabed). A mission that cannot be flown so (an
    item in a frame no timeline flies, a terrain frame without the seabed) keeps its item
    findings and gets a ``not-modelled`` error: its timeline rules were not checked.

    Parameters
    ----------
    mission
        Any mission (as read by :func:`auvmission.formats.read_mission`).
    config
        The mission file: the vehicle's profile, limits and budgets, the navigation error and
        the bathymetry.
    vehicle
        ``ardusub`` or ``generic`` (default: ``[vehicle] profile``): whose rules the items follow,
        and how the mission is flown (an ArduSub vehicle skips the items it refuses).
    budgets
        False leaves the time and energy budgets and the item limit out (``plan`` states them as
        the plan's feasibility instead).
    flown
        The mission as flown, when the caller has it already.

    Returns
    -------
    list of Finding
        Each finding names the item, what the vehicle will do and a severity; see
        :func:`auvmission.findings.has_errors`.

    Raises
    ------
    InputError
        When ``mission`` is not a Mission, ``config`` not a MissionConfig, or ``vehicle`` not a
        profile.

    Examples
    --------
    >>> from auvmission.config import MissionConfig
    >>> from auvmission.items import Mission, MissionItem
    >>> above = MissionItem(16, 3, 43.001, 5.0, 5.0)  # 5 m above home: ArduSub skips it
    >>> deep = MissionItem(16, 3, 43.002, 5.0, -10.0)
    >>> mission = Mission(MissionItem(16, 0, 43.0, 5.0, 0.0), (above, deep))
    >>> [f.code for f in check_mission(mission, MissionConfig()) if f.severity == "error"]
    ['bad-altitude']
    """
    instance_of(mission, "mission", Mission, "a Mission (read one with read_mission)")
    instance_of(config, "config", MissionConfig, "a MissionConfig (load one with load_config)")
    if vehicle is not None:
        one_of(vehicle, "vehicle", PROFILES)
    if vehicle and vehicle != config.vehicle.profile:  # the mission flown by that vehicle too
        config = config.replace("vehicle", profile=vehicle)
    v = config.vehicle
    findings = check_items(
        mission,
        vehicle=v.profile,
        max_items=v.max_mission_items if budgets else 0,
        max_depth_m=v.max_depth_m,
        radius_m=v.acceptance_radius_m,
    )
    findings += _logging_findings(mission, config)
    findings += [
        Finding("error", "fence-refused", f"{why}: the vehicle refuses the fence upload")
        for why in fence_problems(mission.fence)
    ]
    if flown is None:
        try:
            flown = fly_mission(mission, config)
        except InputError as exc:  # an item no timeline can fly, or a seabed the file does not give
            findings.append(Finding("error", "not-modelled", f"{exc}; {NOT_MODELLED}"))
            return findings
    if flown.timeline is not None:
        findings += _end_findings(mission, flown.timeline)
        findings += _not_run_findings(mission, flown.timeline)
        bathymetry = None
        if config.survey.bathymetry:
            bathymetry = read_bathymetry(config.survey.bathymetry, crs=config.survey.bathymetry_crs)
        findings.extend(
            check_timeline(
                flown.timeline,
                config,
                navigation_model(config.navigation),
                budgets=budgets,
                bathymetry=bathymetry,
                crs=flown.projection.crs,
            )
        )
    return findings
