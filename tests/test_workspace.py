"""The map's cells: centres inside the area (holes excluded) on a grid aligned with the transects,
and the refusal of a map too large to hold."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

from auvmission.errors import InputError
from auvmission.limits import MAX_MAP_CELLS
from auvmission.workspace import check_map_cells, make_workspace, sampled_workspace

REFERENCE_CONFIG = Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml"


@pytest.mark.parametrize("angle", [0.0, 30.0, 90.0], ids=lambda a: f"{a:g}deg")
def test_cells_tile_the_area(angle: float) -> None:
    area = box(0.0, 0.0, 500.0, 200.0)
    ws = make_workspace(area, angle, (5.0, 1.0))
    assert ws.cells == len(ws.xy) == len(ws.u_m) == len(ws.v_m)
    assert ws.cells * 5.0 * 1.0 == pytest.approx(area.area, rel=0.02)  # the cells cover the area
    assert shapely.contains_xy(area, ws.xy[:, 0], ws.xy[:, 1]).all()
    numbered = ws.grid[ws.grid >= 0]
    assert sorted(numbered.tolist()) == list(range(ws.cells))  # each cell once on the grid


def test_holes_hold_no_cell() -> None:
    hole = [(200.0, 50.0), (300.0, 50.0), (300.0, 150.0), (200.0, 150.0)]
    area = Polygon([(0, 0), (500, 0), (500, 200), (0, 200)], [hole])
    ws = make_workspace(area, 0.0, (5.0, 5.0))
    assert not shapely.contains_xy(Polygon(hole), ws.xy[:, 0], ws.xy[:, 1]).any()
    assert ws.cells * 25.0 == pytest.approx(area.area, rel=0.02)


def test_a_map_too_large_is_refused_before_planning() -> None:
    side = float(np.sqrt(MAX_MAP_CELLS)) * 1.5  # 2.25 x the cell limit at 1 m x 1 m
    with pytest.raises(InputError, match="cells"):
        check_map_cells(box(0.0, 0.0, side, side), (1.0, 1.0))
    check_map_cells(box(0.0, 0.0, 500.0, 200.0), (5.0, 1.0))  # the reference's size passes


def test_sampled_points_lie_in_their_cells_and_the_area() -> None:
    area = Polygon(box(0, 0, 100, 60).exterior.coords, [box(40, 20, 60, 40).exterior.coords])
    centres = make_workspace(area, 30.0, (5.0, 1.0))
    points = sampled_workspace(area, 30.0, (5.0, 1.0), np.random.default_rng(1))
    assert shapely.contains_xy(area, points.xy[:, 0], points.xy[:, 1]).all()
    i, j = points.ij
    assert np.array_equal(points.grid[i, j], np.arange(points.cells))  # each point in its own cell
    assert points.cells == pytest.approx(centres.cells, rel=0.02)  # one point per cell of the area
    assert points.grid.shape == centres.grid.shape and points.origin_uv == centres.origin_uv


def test_a_plan_leaves_no_strip_below_c_that_cell_centres_would_miss() -> None:
    """Points drawn uniformly in the cells sample the area itself. On a plan with two surfacings
    inside its lines they find as little of the area below C as the map of cell centres: the
    line is flown to the split point and to the edge where it is left. The same pattern and
    surfacings written as before (the waypoint at the split point, the transect ending at the
    edge) left a strip as wide as the acceptance radius unseen at each: 0.9 % of the area."""
    from metric_area import area_from_metres

    from auvmission.certainty import certainty_map, prepare
    from auvmission.config_file import load_config
    from auvmission.pattern import lawnmower
    from auvmission.plan import initial_plan
    from auvmission.route import make_route, route_timeline
    from auvmission.timeline import Timeline

    config = load_config(REFERENCE_CONFIG).replace("survey", angle_deg=0.0)
    plan = initial_plan(area_from_metres([(0, 0), (200, 0), (200, 300), (0, 300)]), config)
    surfacings = (2.5, 6.5)  # half-way along the second and the fourth transect
    area_xy = plan.area_xy

    def below_c(timeline: Timeline) -> tuple[float, float]:
        centres = certainty_map(prepare(timeline, area_xy, config, angle_deg=0.0), config).min_ratio
        rng = np.random.default_rng(0)
        points = [sampled_workspace(area_xy, 0.0, (5.0, 1.0), rng) for _ in range(3)]
        drawn = [
            certainty_map(prepare(timeline, area_xy, config, workspace=ws), config).min_ratio for ws in points
        ]
        return centres, float(np.mean(drawn))

    centres, drawn = below_c(plan.with_surfacings(surfacings).timeline())
    assert drawn < 0.0005 and abs(drawn - centres) < 0.0005
    before = lawnmower(area_xy, 0.0, np.array(plan.pattern.offsets_m))  # no finish, no approach
    route = make_route(before, np.full(len(before.path_xy), config.survey.depth_m), surfacings)
    _, unseen = below_c(route_timeline(route, config.vehicle))
    assert unseen > 0.005
