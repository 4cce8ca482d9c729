"""Campaign sizing: a sortie's capacity from the estimate, the cut of the area, the launch checks."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import shapely

from auvmission import sizing
from auvmission.area import area_from_rings
from auvmission.blocks import cut_blocks, seam_overlap_m
from auvmission.config_file import load_config
from auvmission.errors import InputError
from auvmission.plan import initial_plan
from auvmission.projection import Projection

ROOT = Path(__file__).resolve().parent.parent
CONFIG = load_config(ROOT / "samples" / "reference" / "mission.toml").replace("survey", angle_deg=0.0)
PROJ = Projection.from_crs("EPSG:32629")
X0, Y0 = 520_000.0, 4_561_000.0


def box(width_m: float, length_m: float):
    lon, lat = PROJ.to_lonlat([X0, X0 + width_m, X0 + width_m, X0], [Y0, Y0, Y0 + length_m, Y0 + length_m])
    return area_from_rings([(list(zip(lon.tolist(), lat.tolist(), strict=True)), [])])


def test_a_sortie_holds_the_margin_of_its_usable_budget() -> None:
    est = sizing.Estimate(
        duration_s=1000.0, energy_wh=1.0, items=2, transect_m=1000.0, longest_m=500.0, lines=2
    )
    vehicle = CONFIG.vehicle
    metres, binding = sizing.sortie_capacity_m(est, CONFIG, transit_s=0.0)
    assert binding == "endurance"
    assert metres == pytest.approx(sizing.SIZING_MARGIN * vehicle.usable_endurance_s)
    shorter, _ = sizing.sortie_capacity_m(est, CONFIG, transit_s=1000.0)
    assert shorter == pytest.approx(sizing.SIZING_MARGIN * (vehicle.usable_endurance_s - 1000.0))


def test_the_item_limit_is_a_count_of_lines() -> None:
    """Items come with lines, not metres: 3 every mission has, the rest shared by the lines."""
    est = sizing.Estimate(
        duration_s=10.0, energy_wh=0.01, items=53, transect_m=1000.0, longest_m=500.0, lines=10
    )
    limit = CONFIG.vehicle.max_mission_items
    assert sizing.sortie_lines(est, CONFIG) == math.floor(sizing.SIZING_MARGIN * (limit - 3) / 5.0)
    assert sizing.sortie_lines(est, CONFIG.replace("vehicle", max_mission_items=0)) is None
    _, binding = sizing.sortie_capacity_m(est, CONFIG, transit_s=0.0)
    assert binding == "endurance"  # the time and energy alone


def test_an_item_bound_campaign_is_cut_by_its_lines_not_into_more_pieces() -> None:
    """Found by an audit: with 16 items allowed, a small area became 9 sorties of 9 items (items
    were counted per metre and the 8 kept aside were counted twice; cutting the lines into pieces
    only added items); and with 10 items a campaign that fits was refused with a message that
    contradicted itself."""
    first = initial_plan(box(400.0, 500.0), CONFIG)
    est = sizing.estimate(first)
    tight = CONFIG.replace("vehicle", max_mission_items=16)
    lines = sizing.sortie_lines(est, tight)
    assert lines is not None and lines >= 2
    strips, pieces, binding, capacity_m = sizing.layout(first, tight, None, est)
    assert (pieces, binding) == (1, "mission items")
    assert strips == math.ceil(est.lines / lines) or strips == math.ceil((est.lines - 1) / (lines - 1))
    assert capacity_m == pytest.approx(lines * est.longest_m, rel=0.05)
    with pytest.raises(InputError, match=r"max_mission_items = 4 \(less the 3 items every mission has"):
        sizing.layout(first, CONFIG.replace("vehicle", max_mission_items=4), None, est)
    # found by an audit: fewer items than every mission has "held -1 line(s)"
    with pytest.raises(InputError, match=r"max_mission_items = 1 .* holds 0 line\(s\)"):
        sizing.layout(first, CONFIG.replace("vehicle", max_mission_items=1), None, est)


def test_the_uniform_estimate_of_a_small_area_needs_no_campaign() -> None:
    first = initial_plan(box(400.0, 500.0), CONFIG)
    est = sizing.estimate(first)
    assert est.lines == len(first.pattern.offsets_m)
    assert est.longest_m == pytest.approx(500.0, rel=0.02)
    assert not sizing.needs_campaign(first, est)
    big = initial_plan(box(1600.0, 2000.0), CONFIG)
    assert sizing.needs_campaign(big)


def test_the_cut_gives_blocks_a_sortie_holds() -> None:
    first = initial_plan(box(1600.0, 2000.0), CONFIG)
    est = sizing.estimate(first)
    strips, pieces, _binding, capacity = sizing.layout(first, CONFIG, None, est)
    assert strips * pieces > 1
    blocks = cut_blocks(
        first.area_xy,
        first.pattern.angle_deg,
        strips=strips,
        pieces=pieces,
        seed=1,
        overlap_m=seam_overlap_m(CONFIG),
    )
    spacing = CONFIG.survey.spacing_m
    for block in blocks:
        length = block.v_m[1] - block.v_m[0]
        lines = math.ceil((block.u_m[1] - block.u_m[0]) / spacing) + 1
        assert lines * length <= capacity * 1.2  # lines of the nominal spacing, edges counted
    # the blocks tile the area
    union = shapely.union_all([b.area_xy for b in blocks])
    assert union.symmetric_difference(first.area_xy).area < 1e-3 * first.area_xy.area


def test_the_launch_point_is_in_the_plane_and_a_far_one_is_refused() -> None:
    first = initial_plan(box(400.0, 500.0), CONFIG)
    lon, lat = PROJ.to_lonlat([X0 - 1000.0], [Y0])
    near = CONFIG.replace("campaign", launch=(float(lat[0]), float(lon[0])))
    xy = sizing.launch_xy(near, first.projection)
    assert xy is not None
    speed = near.campaign.transit_mps(near.vehicle)
    assert sizing.transit_s(xy, (X0, Y0), speed) == pytest.approx(1000.0 / speed, rel=1e-3)
    assert sizing.launch_xy(CONFIG, first.projection) is None
    assert sizing.transit_s(None, (X0, Y0), speed) == 0.0
    far_lon, far_lat = PROJ.to_lonlat([X0 - 40_000.0], [Y0])
    far = CONFIG.replace("campaign", launch=(float(far_lat[0]), float(far_lon[0])))
    with pytest.raises(InputError, match="transit there and back alone"):
        sizing.layout(first, far, sizing.launch_xy(far, first.projection), sizing.estimate(first))
