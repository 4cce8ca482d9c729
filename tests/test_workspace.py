"""The map's cells: centres inside the area (holes excluded) on a grid aligned with the transects,
and the refusal of a map too large to hold."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

from auvmission.errors import InputError
from auvmission.limits import MAX_MAP_CELLS
from auvmission.workspace import check_map_cells, make_workspace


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
