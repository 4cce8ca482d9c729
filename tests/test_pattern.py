from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, MultiPolygon, Polygon, box

from auvmission.errors import InfeasibleMissionError
from auvmission.pattern import Pattern, auto_angle, lawnmower, uniform_offsets


def _random_polygon(seed: int, holes: bool) -> Polygon:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 12))
    angles = np.sort(rng.uniform(0, 2 * math.pi, n))
    radii = rng.uniform(300, 800, n)
    outer = Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
    if not outer.is_valid:
        return outer
    if holes:
        c = rng.uniform(-80, 80, 2)
        r = rng.uniform(30, 100)
        outer = outer.difference(shapely.Point(c).buffer(r, quad_segs=4))
    return outer if isinstance(outer, Polygon) else max(outer.geoms, key=lambda g: g.area)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), holes=st.booleans(), angle=st.floats(0, 180))
def test_transects_and_transits_stay_inside_and_outside_holes(seed: int, holes: bool, angle: float) -> None:
    area = _random_polygon(seed, holes)
    assume(area.is_valid)
    offsets = uniform_offsets(area, angle, spacing_m=40.0, edge_offset_m=5.0)
    pattern = lawnmower(area, angle, offsets)
    region = area.buffer(1e-2)
    for tr in pattern.transects:
        assert region.covers(LineString([tr.start_xy, tr.end_xy]))
    assert region.covers(LineString(pattern.path_xy))


def test_bay_with_island_has_several_cells() -> None:
    bay = Polygon(
        [(0, 0), (1200, 0), (1200, 900), (800, 900), (700, 450), (500, 450), (400, 900), (0, 900)],
        [[(900, 200), (1050, 250), (1000, 400), (880, 350)]],
    )
    pattern = lawnmower(bay, 0.0, uniform_offsets(bay, 0.0, spacing_m=30, edge_offset_m=5))
    assert len({t.cell for t in pattern.transects}) >= 3
    assert bay.buffer(1e-2).covers(LineString(pattern.path_xy))


@pytest.mark.parametrize("angle", [0.0, 33.0, 90.0, 147.5], ids=lambda a: f"{a}deg")
def test_nominal_swaths_cover_a_convex_area(angle: float) -> None:
    area = Polygon([(0, 0), (2700, 300), (3000, 2100), (600, 2400)])
    spacing, max_range = 60.0, 40.0
    pattern = lawnmower(area, angle, uniform_offsets(area, angle, spacing_m=spacing, edge_offset_m=10))
    swaths = shapely.union_all(
        [LineString([t.start_xy, t.end_xy]).buffer(max_range, cap_style="flat") for t in pattern.transects]
    )
    assert swaths.intersection(area).area / area.area >= 0.99


def test_auto_angle_takes_fewest_transects() -> None:
    area = box(0, 0, 500, 400)
    angle = auto_angle(area, spacing_m=45, edge_offset_m=1)
    assert angle % 180 == pytest.approx(90.0)  # transects along the 500 m sides (east-west)


def test_uniform_spacing_never_exceeds_nominal() -> None:
    area = box(0, 0, 1000, 407.08)
    offsets = uniform_offsets(area, 90.0, spacing_m=45.0, edge_offset_m=1.04)
    assert len(offsets) == 10 and np.allclose(np.diff(offsets), 45.0)
    offsets = uniform_offsets(area, 90.0, spacing_m=44.0, edge_offset_m=1.04)
    assert np.diff(offsets).max() <= 44.0


def test_too_small_area_is_refused() -> None:
    with pytest.raises(InfeasibleMissionError, match="too small"):
        uniform_offsets(box(0, 0, 100, 4), 90.0, spacing_m=20, edge_offset_m=5)


@pytest.mark.parametrize(
    ("corner", "expect"), [("sw", (0, 5)), ("ne", (500, 395)), ("se", (500, 5)), ("nw", (0, 395))]
)
def test_start_corner(corner: str, expect: tuple[float, float]) -> None:
    area = box(0, 0, 500, 400)
    pattern = lawnmower(
        area, 90.0, uniform_offsets(area, 90.0, spacing_m=50, edge_offset_m=5), start_corner=corner
    )
    assert np.allclose(pattern.path_xy[0], expect, atol=1e-6)


def test_run_out_extends_transects() -> None:
    area = box(0, 0, 500, 400)
    pattern = lawnmower(area, 90.0, [-100.0, -200.0], run_out_m=20.0)  # y = 100, 200
    assert pattern.transects[0].length_m == pytest.approx(540.0)


def test_router_goes_round_a_hole_by_the_shortest_way() -> None:
    """A 100 m square with a 40 m square hole in its middle: from the middle of the left side to
    the middle of the right, the shortest path passes two corners of the hole (length known in
    closed form), on the side chosen by nothing but length (the hole is shifted up by 5 m)."""
    from auvmission.pattern import _Router

    hole = [(30, 35), (70, 35), (70, 75), (30, 75)]
    router = _Router(Polygon([(0, 0), (100, 0), (100, 100), (0, 100)], [hole]))
    path = router.route((0.0, 50.0), (100.0, 50.0))
    assert path[0] == (0.0, 50.0) and path[-1] == (100.0, 50.0)
    assert path[1:-1] == [(30.0, 35.0), (70.0, 35.0)]  # below the hole: 15 m down, not 25 m up
    length = sum(math.dist(p, q) for p, q in itertools.pairwise(path))
    assert length == pytest.approx(2 * math.hypot(30, 15) + 40, rel=1e-12)
    assert router.route((0.0, 10.0), (100.0, 10.0)) == [(0.0, 10.0), (100.0, 10.0)]  # in sight


def test_router_starts_at_a_vertex_and_refuses_parts_it_cannot_join() -> None:
    from auvmission.pattern import _Router

    hole = [(30, 30), (70, 30), (70, 70), (30, 70)]
    router = _Router(Polygon([(0, 0), (100, 0), (100, 100), (0, 100)], [hole]))
    path = router.route((30.0, 30.0), (50.0, 80.0))  # a zero-length first edge, to the vertex itself
    assert path[0] == (30.0, 30.0) and path[-1] == (50.0, 80.0)
    two = MultiPolygon([Polygon([(0, 0), (10, 0), (10, 10), (0, 10)]), Polygon([(20, 0), (30, 0), (30, 10)])])
    with pytest.raises(InfeasibleMissionError, match="no path inside the area"):
        _Router(two).route((5.0, 5.0), (25.0, 2.0))


def _strip_uncovered(area: Polygon, angle: float, pattern_offsets: np.ndarray, pattern: Pattern) -> int:
    """Points of a 2 m grid over the area that no transect passes abeam of within their strip
    (half-way to the neighbouring sweep lines)."""
    from auvmission.pattern import to_track_frame

    minx, miny, maxx, maxy = area.bounds
    gx, gy = np.meshgrid(np.arange(minx, maxx, 2.0), np.arange(miny, maxy, 2.0))
    points = np.column_stack([gx.ravel(), gy.ravel()])
    points = points[shapely.contains_xy(area.buffer(-0.5), points[:, 0], points[:, 1])]
    uv = to_track_frame(points, angle)
    offsets = np.sort(pattern_offsets)
    edges = np.r_[-np.inf, (offsets[1:] + offsets[:-1]) / 2.0, np.inf]
    line = np.searchsorted(edges, uv[:, 1]) - 1
    seen = np.zeros(len(points), bool)
    for t in pattern.transects:
        u = to_track_frame(np.array([t.start_xy, t.end_xy]), angle)[:, 0]
        seen |= (line == t.line) & (uv[:, 0] >= u.min() - 1e-6) & (uv[:, 0] <= u.max() + 1e-6)
    return int((~seen).sum())


@pytest.mark.parametrize("angle", [0.0, 37.0, 90.0, 151.0], ids=lambda a: f"{a}deg")
def test_covered_ends_pass_abeam_of_every_point_of_an_oblique_area(angle: float) -> None:
    area = Polygon([(0, 0), (600, 0), (250, 500)])
    offsets = uniform_offsets(area, angle, spacing_m=40.0, edge_offset_m=2.0)
    assert _strip_uncovered(area, angle, offsets, lawnmower(area, angle, offsets)) > 100
    covered = lawnmower(area, angle, offsets, cover_m=1000.0)
    assert _strip_uncovered(area, angle, offsets, covered) == 0
    capped = lawnmower(area, angle, offsets, cover_m=10.0)
    for t in capped.transects:  # no end further than cover_m outside the area
        assert area.distance(shapely.Point(t.start_xy)) <= 10.0 + 1e-6
        assert area.distance(shapely.Point(t.end_xy)) <= 10.0 + 1e-6
    # the fence-free router joins the extended ends (the path's transits stay near the area)
    assert area.buffer(10.0 + 1e-2).covers(LineString(capped.path_xy))


def test_covered_ends_leave_square_ends_and_hole_edges_alone() -> None:
    rect = box(0, 0, 400, 500)
    offsets = uniform_offsets(rect, 0.0, spacing_m=45.0, edge_offset_m=1.04)
    plain = lawnmower(rect, 0.0, offsets)
    assert np.array_equal(lawnmower(rect, 0.0, offsets, cover_m=25.0).path_xy, plain.path_xy)
    # a hole with an oblique edge: the transects that end on it are not extended into it
    hole = [(150, 200), (300, 150), (260, 330)]
    area = Polygon([(0, 0), (500, 0), (500, 500), (0, 500)], [hole])
    offsets = uniform_offsets(area, 0.0, spacing_m=30.0, edge_offset_m=2.0)
    covered = lawnmower(area, 0.0, offsets, cover_m=25.0)
    inside = Polygon(hole)
    on_hole = 0
    for t in covered.transects:
        assert LineString([t.start_xy, t.end_xy]).intersection(inside).length <= 1e-6
        on_hole += sum(inside.distance(shapely.Point(p)) <= 1e-3 for p in (t.start_xy, t.end_xy))
    assert on_hole >= 8  # ends on the hole's oblique edges, where they stay
    assert np.array_equal(covered.path_xy, lawnmower(area, 0.0, offsets).path_xy)  # square outside


def test_covered_ends_stay_out_of_a_concavity() -> None:
    """A notch in the area's edge (it may be a headland): the transects ending on its oblique
    sides are not extended into it; those on the outer oblique edge are."""
    area = Polygon([(0, 0), (600, 0), (600, 350), (350, 450), (300, 200), (250, 450), (0, 450)])
    offsets = uniform_offsets(area, 0.0, spacing_m=30.0, edge_offset_m=2.0)
    covered = lawnmower(area, 0.0, offsets, cover_m=25.0)
    notch = shapely.convex_hull(area).difference(area)
    outside = 0
    for t in covered.transects:
        leg = LineString([t.start_xy, t.end_xy])
        assert leg.intersection(notch).length <= 1e-6
        outside += leg.difference(area.buffer(1e-6)).length > 1.0
    assert outside >= 3  # the lines ending on the sloping edge from (600, 350) to (350, 450)


def test_a_transect_is_flown_past_the_edge_it_is_left_at_by_the_finish_distance() -> None:
    """A vehicle turns for the next waypoint its acceptance radius short of it: ``finish_m``
    takes each transect that far past the outer edge where it is left (not where it is
    started, not into a hole), and a longer run-out stands."""
    area = Polygon(box(0, 0, 100, 300).exterior.coords, [box(40, 140, 70, 160).exterior.coords])
    offsets = [10.0, 50.0, 90.0]  # the middle line meets the hole
    plain = lawnmower(area, 0.0, offsets)
    finished = lawnmower(area, 0.0, offsets, finish_m=2.0)
    assert len(plain.transects) == 4  # the middle line in two pieces, one end of each on the hole
    moved_ends = 0
    for before, after in zip(plain.transects, finished.transects, strict=True):
        (x0, y0), (x1, y1) = before.start_xy, before.end_xy
        (a0, b0), (a1, b1) = after.start_xy, after.end_xy
        assert (a0, b0) == (x0, y0)  # started where it was
        on_hole = shapely.distance(shapely.LinearRing(area.interiors[0]), shapely.Point(x1, y1)) < 1e-6
        moved = 0.0 if on_hole else 2.0
        moved_ends += not on_hole
        assert math.hypot(a1 - x1, b1 - y1) == pytest.approx(moved, abs=1e-9)
        assert abs(b1 - b0) == pytest.approx(abs(y1 - y0) + moved, abs=1e-9)  # along the line
    assert moved_ends == 3
    longer = lawnmower(area, 0.0, offsets, run_out_m=5.0, finish_m=2.0)
    assert [(t.start_xy, t.end_xy) for t in longer.transects] == [
        (t.start_xy, t.end_xy) for t in lawnmower(area, 0.0, offsets, run_out_m=5.0).transects
    ]


def test_a_transect_end_is_not_flown_past_the_edge_where_it_may_not_be() -> None:
    """``cover_allowed`` (with bathymetry: where the seabed is known) holds the finish too: an
    end whose extension it refuses stays on the edge."""
    area = box(0, 0, 100, 300)
    offsets = [10.0, 50.0, 90.0]
    north_unknown = lawnmower(
        area, 0.0, offsets, finish_m=2.0, cover_allowed=lambda xy: np.asarray(xy)[:, 1] < 300.0
    )
    ends = [t.end_xy[1] for t in north_unknown.transects]
    assert sorted(ends) == pytest.approx([-2.0, 300.0, 300.0])  # south ends extended, north ones not
