"""How big a campaign's blocks are: what the area costs on a quick estimate, what one sortie holds,
and how the area is cut (strips across the transects, pieces along them).

The whole area's uniform lawnmower with the greedy surfacings (section 4.2) is the estimate:
seconds and watt-hours per metre of transect, mission items per line. A sortie has the vehicle's
``endurance_s`` and ``battery_wh`` less ``reserve_fraction``, less the transit from ``[campaign]
launch`` to the area's farthest point and back, and ``max_mission_items``; from the estimate
follow the metres of transect and the lines it holds, with :data:`SIZING_MARGIN`. Of the cuts
whose blocks fit, :func:`layout` takes the one needing the fewest metres in all.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from auvmission.blocks import seam_overlap_m
from auvmission.campaign_folder import transit_wh
from auvmission.config import MissionConfig
from auvmission.errors import InputError
from auvmission.pattern import Geometry, _line_count, cross_track_extent
from auvmission.plan import Plan
from auvmission.projection import Projection
from auvmission.surfacing import greedy_surfacings

__all__ = [
    "FIXED_ITEMS",
    "MAX_PIECES",
    "SIZING_MARGIN",
    "Estimate",
    "bare_items_per_line",
    "beyond_one_sortie",
    "check_launch",
    "estimate",
    "farthest_transit_s",
    "launch_xy",
    "layout",
    "needs_campaign",
    "overrun",
    "sortie_capacity_m",
    "sortie_lines",
    "transit_s",
]

#: Share of a sortie's estimated capacity the block sizing aims at (the optimized plan of a block
#: may take longer than the uniform estimate: more lines, more fixes).
SIZING_MARGIN = 0.85
#: Most pieces a transect is cut into along its length.
MAX_PIECES = 64
#: Mission items besides the lines' (home, the speed command, the final ascent): every sortie has
#: them, however many lines it holds.
FIXED_ITEMS = 3


def transit_s(a: tuple[float, float] | None, b: Sequence[float], speed_mps: float) -> float:
    """The straight surface transit from ``a`` to ``b`` (projected metres), s; 0 without ``a``."""
    if a is None:
        return 0.0
    return math.dist(a, (float(b[0]), float(b[1]))) / speed_mps


def launch_xy(config: MissionConfig, projection: Projection) -> tuple[float, float] | None:
    """``[campaign] launch`` in the projected plane, or None when the mission file has none."""
    launch = config.campaign.launch
    if launch is None:
        return None
    x, y = projection.to_xy([launch[1]], [launch[0]])
    return float(x[0]), float(y[0])


@dataclass(frozen=True)
class Estimate:
    """What the whole area costs on its uniform lawnmower with greedy surfacings."""

    duration_s: float
    energy_wh: float
    items: int
    transect_m: float
    longest_m: float
    lines: int


def estimate(first: Plan) -> Estimate:
    """What the area of ``first`` costs on its uniform lawnmower with the greedy surfacings."""
    plan = first.with_surfacings(greedy_surfacings(first))
    timeline = plan.timeline()
    transects = first.pattern.transects
    return Estimate(
        duration_s=timeline.duration_s,
        energy_wh=timeline.energy_wh(first.config.vehicle),
        items=len(plan.mission()),
        transect_m=float(sum(t.length_m for t in transects)),
        longest_m=float(max(t.length_m for t in transects)),
        lines=len(first.pattern.offsets_m),
    )


def farthest_transit_s(area_xy: Geometry, launch_xy: tuple[float, float] | None, speed: float) -> float:
    """The transit from the launch point to the area's farthest vertex, s (0 without a launch)."""
    if launch_xy is None:
        return 0.0
    pts = shapely.get_coordinates(area_xy)
    return float(np.hypot(pts[:, 0] - launch_xy[0], pts[:, 1] - launch_xy[1]).max()) / speed


def needs_campaign(first: Plan, est: Estimate | None = None) -> bool:
    """Whether the area's uniform plan with greedy surfacings (a quick estimate of the plan) is
    beyond one sortie: the usable endurance or battery, or the item limit, transits counted."""
    return bool(beyond_one_sortie(first, est))


def _one_sortie_needs(first: Plan, est: Estimate) -> tuple[float, float]:
    """The estimate's seconds and watt-hours with the transits from and to the launch point."""
    config = first.config
    vehicle = config.vehicle
    launch = launch_xy(config, first.projection)
    path = first.pattern.path_xy
    speed = config.campaign.transit_mps(vehicle)
    transit = transit_s(launch, path[0], speed) + transit_s(launch, path[-1], speed)
    return est.duration_s + transit, est.energy_wh + transit_wh(vehicle, transit)


def overrun(first: Plan, est: Estimate | None = None) -> float:
    """The largest share of a sortie's limits (usable endurance and battery, items) the
    estimate needs: above 1 it does not fit one sortie."""
    vehicle = first.config.vehicle
    est = est or estimate(first)
    duration, energy = _one_sortie_needs(first, est)
    shares = [duration / max(vehicle.usable_endurance_s, 1e-9), energy / max(vehicle.usable_battery_wh, 1e-9)]
    if vehicle.max_mission_items:
        shares.append(est.items / vehicle.max_mission_items)
    return max(shares)


def beyond_one_sortie(first: Plan, est: Estimate | None = None) -> list[str]:
    """Which limits of one sortie the area's uniform plan with greedy surfacings passes, in words
    (empty when it fits): the usable endurance or battery (transits counted), the item limit."""
    vehicle = first.config.vehicle
    est = est or estimate(first)
    duration, energy = _one_sortie_needs(first, est)
    beyond = []
    if duration > vehicle.usable_endurance_s:
        beyond.append(
            f"{duration / 3600:.2f} h with its transits, beyond the usable endurance of "
            f"{vehicle.usable_endurance_s / 3600:.2f} h"
        )
    if energy > vehicle.usable_battery_wh:
        beyond.append(f"{energy:,.0f} Wh, beyond the usable battery of {vehicle.usable_battery_wh:,.0f} Wh")
    if vehicle.max_mission_items and est.items > vehicle.max_mission_items:
        limit = vehicle.max_mission_items
        beyond.append(f"{est.items:,} mission items, beyond max_mission_items = {limit:,}")
    return beyond


def sortie_capacity_m(
    est: Estimate, config: MissionConfig, transit_s: float, *, margin: float | None = None
) -> tuple[float, str]:
    """Metres of transect one sortie's time and energy hold (with ``margin``, default
    :data:`SIZING_MARGIN`), and which of them binds (the item limit is a count of lines:
    :func:`sortie_lines`)."""
    vehicle = config.vehicle
    per_m_s = est.duration_s / est.transect_m
    per_m_wh = est.energy_wh / est.transect_m
    limits = {
        "endurance": (vehicle.usable_endurance_s - transit_s) / per_m_s,
        "battery": (vehicle.usable_battery_wh - transit_wh(vehicle, transit_s)) / per_m_wh
        if per_m_wh > 0
        else math.inf,
    }
    binding = min(limits, key=lambda k: limits[k])
    return (SIZING_MARGIN if margin is None else margin) * limits[binding], binding


def sortie_lines(
    est: Estimate, config: MissionConfig, *, margin: float | None = None, per_line: float | None = None
) -> int | None:
    """Lines one sortie's ``max_mission_items`` holds (with ``margin``), None without a limit.
    Items come with lines (their ends, the sonar's switches) and with the surfacings, which the
    estimate's lines share out at their full length: a block of shorter lines (a transect cut
    into pieces) has no more items a line, so the count does not depend on the cut. ``per_line``
    prices a line otherwise (:func:`bare_items_per_line`: without its surfacings)."""
    limit = config.vehicle.max_mission_items
    if not limit:
        return None
    share = SIZING_MARGIN if margin is None else margin
    return math.floor(share * (limit - FIXED_ITEMS) / (per_line or _items_per_line(est)))


def bare_items_per_line(first: Plan) -> float:
    """The mission items a line of the lawnmower takes without a surfacing (its ends, the sonar's
    switches), besides the :data:`FIXED_ITEMS`: the least a line of any block costs. A block of
    short lines needs fewer surfacings than the estimate's full lines (found by an audit: a
    campaign whose sorties all held 9 items was refused at max_mission_items = 9, at the
    estimate's 3.2 items a line)."""
    lines = max(len(first.pattern.offsets_m), 1)
    return max(len(first.with_surfacings(()).mission().all_items) - FIXED_ITEMS, 1) / lines


def _items_per_line(est: Estimate) -> float:
    """The estimate's mission items a line, besides the :data:`FIXED_ITEMS` every mission has."""
    return max(est.items - FIXED_ITEMS, 1) / max(est.lines, 1)


def check_launch(area_xy: Geometry, config: MissionConfig, launch_xy: tuple[float, float] | None) -> float:
    """The transit there and back to the area's farthest point (s); an InputError when the launch
    point is so far that a transit alone passes the usable endurance."""
    vehicle = config.vehicle
    speed = config.campaign.transit_mps(vehicle)
    transit = 2.0 * farthest_transit_s(area_xy, launch_xy, speed)
    nearest = 0.0
    if launch_xy is not None:
        nearest = 2.0 * float(area_xy.distance(shapely.Point(launch_xy))) / speed
    usable = (
        f"the usable endurance of {vehicle.usable_endurance_s:.0f} s "
        f"(endurance_s less reserve_fraction = {vehicle.reserve_fraction:g})"
    )
    if nearest >= vehicle.usable_endurance_s:
        raise InputError(
            f"[campaign] launch is {nearest * speed / 2000.0:.1f} km from the area: the transit there and "
            f"back alone takes {nearest:.0f} s, past {usable}"
        )
    if transit >= vehicle.usable_endurance_s:
        raise InputError(
            f"[campaign] launch is {transit * speed / 2000.0:.1f} km from the farthest part of the area: "
            f"the transit there and back alone takes {transit:.0f} s, past {usable}"
        )
    return transit


def layout(
    first: Plan, config: MissionConfig, launch_xy: tuple[float, float] | None, est: Estimate
) -> tuple[int, int, str, float]:
    """How many strips and pieces the area is cut into, what binds a sortie, and the metres of
    transect one sortie holds (with the margin)."""
    transit = check_launch(first.area_xy, config, launch_xy)
    length = est.longest_m
    survey = config.survey
    shortest_piece = max(2.0 * config.sensor.max_range_m, survey.spacing_m)
    lo, hi = cross_track_extent(first.area_xy, first.pattern.angle_deg)
    # Each strip is a small area of its own (its first and last lines edge_offset_m inside its
    # seams: a line more than its share), and cutting the transects along adds a turn per line
    # and the overlap past each seam: choose the cut that needs the fewest metres in all.
    # a transect's length holds its run-outs, and every piece of it has its own (found by an
    # audit: 9 km run-outs on 500 m lines were cut into 3.7 km "pieces" that were 18.1 km each,
    # and a campaign planned 127 blocks for minutes before it said none fits a sortie)
    run_outs = 2.0 * survey.run_out_m
    inside = max(length - run_outs, 0.0)
    most = min(MAX_PIECES, max(1, math.floor(inside / shortest_piece)))
    shortest_line_m = math.inf  # the shortest line of a block any cut gives

    def best_cut(capacity_m: float, item_lines: int | None) -> tuple[float, int, int, float] | None:
        nonlocal shortest_line_m
        best: tuple[float, int, int, float] | None = None
        for pieces in range(1, most + 1):
            overlap = seam_overlap_m(config) if pieces > 1 else 0.0
            block_line_m = inside / pieces + 2.0 * overlap + run_outs
            shortest_line_m = min(shortest_line_m, block_line_m)
            most_lines = math.floor(capacity_m / block_line_m)
            if item_lines is not None:
                most_lines = min(most_lines, item_lines)
            whole = _line_count(hi - lo, survey.spacing_m, survey.edge_offset_m)
            if most_lines < min(2, whole):  # a strip has two lines, one at each of its edges
                continue
            strips = 1
            while _line_count((hi - lo) / strips, survey.spacing_m, survey.edge_offset_m) > most_lines:
                strips += 1
            lines = _line_count((hi - lo) / strips, survey.spacing_m, survey.edge_offset_m)
            total = strips * pieces * lines * (block_line_m + survey.spacing_m)
            if best is None or total < best[0] * (1.0 - 1e-9):
                best = (total, strips, pieces, block_line_m)
        return best

    capacity_m, binding = sortie_capacity_m(est, config, transit)
    item_lines = sortie_lines(est, config)
    best = best_cut(capacity_m, item_lines)
    if best is None:
        # found by an audit: refused where two-line sorties fit, the margin (which sizes the
        # blocks, not whether any fits) taking it below two lines; the blocks of two lines are
        # planned without it, and each sortie is still checked against the budgets as planned
        # and each line priced at its items without surfacings: a block's sorties are checked
        # against the item limit as planned, and a block that passes it is cut again
        bare = bare_items_per_line(first)
        capacity_m, binding = sortie_capacity_m(est, config, transit, margin=1.0)
        item_lines = sortie_lines(est, config, margin=1.0, per_line=bare)
        best = best_cut(capacity_m, item_lines)
    if best is None and item_lines is not None and item_lines < 2:
        raise InputError(
            f"no sortie can hold a block of two lines: a sortie's max_mission_items = "
            f"{config.vehicle.max_mission_items} (less the {FIXED_ITEMS} items every mission has) holds "
            f"{max(item_lines, 0)} line(s) of at least {bare:.1f} items each (their "
            "ends and sonar switches, without a surfacing); raise max_mission_items"
        )
    if best is None:
        raise InputError(
            f"no sortie can hold a block of two lines: a sortie's {binding} (the usable budget less the "
            f"transits) holds about {max(capacity_m, 0.0):.0f} m of transect with its "
            f"surfacings, short of two lines of {shortest_line_m:.0f} m (the shortest piece of a line, "
            "with its overlaps"
            + (f" and its run-outs, 2 x [survey] run_out_m = {run_outs:g} m" if run_outs else "")
            + "); raise endurance_s, battery_wh or max_mission_items, "
            + ("shorten run_out_m, " if run_outs else "")
            + "or bring [campaign] launch closer"
        )
    _, strips, pieces, line_m = best
    if item_lines is not None and item_lines * line_m < capacity_m:  # the items bind this cut
        capacity_m, binding = item_lines * line_m, "mission items"
    return strips, pieces, binding, capacity_m
