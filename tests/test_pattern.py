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


@pytest.mark.parametrize("turn_deg", [0.0, 12.0, 101.0])
def test_auto_heading_of_an_l_shape_runs_along_an_arm_not_across_both(turn_deg: float) -> None:
    """Fewest transects would cross both arms diagonally (12 lines against 13, cut into pieces
    with oblique ends); the shortest uniform lawnmower runs along one arm."""
    from shapely import affinity

    from auvmission.config_file import load_config
    from auvmission.plan import survey_pattern, transect_angle

    config = load_config(None)
    survey = config.survey
    arms = shapely.union_all([box(0, 0, 500, 200), box(0, 0, 200, 500)])
    area = affinity.rotate(arms, turn_deg, origin=(0, 0))
    fewest = auto_angle(area, spacing_m=survey.spacing_m, edge_offset_m=survey.edge_offset_m)
    chosen = transect_angle(area, config)
    along_arm = [(90.0 - turn_deg) % 180.0, (-turn_deg) % 180.0]  # clockwise from north
    assert min(abs(chosen - a) for a in along_arm) < 1e-6
    assert abs(((fewest - chosen + 90.0) % 180.0) - 90.0) > 30.0  # the count alone: diagonal

    def length(heading: float) -> float:
        offsets = uniform_offsets(
            area, heading, spacing_m=survey.spacing_m, edge_offset_m=survey.edge_offset_m
        )
        return survey_pattern(area, heading, offsets, config).length_m

    assert length(chosen) < length(fewest)


def test_auto_heading_of_a_rectangle_is_along_its_long_sides_as_before() -> None:
    from auvmission.config_file import load_config
    from auvmission.plan import transect_angle

    assert transect_angle(box(0, 0, 500, 400), load_config(None)) % 180 == pytest.approx(90.0)
    assert transect_angle(box(0, 0, 400, 900), load_config(None)) % 180 == pytest.approx(0.0)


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
    from auvmission.transit import Router as _Router

    hole = [(30, 35), (70, 35), (70, 75), (30, 75)]
    router = _Router(Polygon([(0, 0), (100, 0), (100, 100), (0, 100)], [hole]))
    path = router.route((0.0, 50.0), (100.0, 50.0))
    assert path[0] == (0.0, 50.0) and path[-1] == (100.0, 50.0)
    assert path[1:-1] == [(30.0, 35.0), (70.0, 35.0)]  # below the hole: 15 m down, not 25 m up
    length = sum(math.dist(p, q) for p, q in itertools.pairwise(path))
    assert length == pytest.approx(2 * math.hypot(30, 15) + 40, rel=1e-12)
    assert router.route((0.0, 10.0), (100.0, 10.0)) == [(0.0, 10.0), (100.0, 10.0)]  # in sight


def test_a_route_asked_again_is_the_one_found_then_and_a_caller_cannot_change_it() -> None:
    from auvmission.transit import Router as _Router

    hole = [(30, 35), (70, 35), (70, 75), (30, 75)]
    router = _Router(Polygon([(0, 0), (100, 0), (100, 100), (0, 100)], [hole]))
    first = router.route((0.0, 50.0), (100.0, 50.0))
    first.append((1.0, 1.0))  # the caller's list, not the router's
    again = router.route(np.array([0.0, 50.0]), (100.0, 50.0))  # the same point as an array
    assert again == first[:-1] and len(again) == 4
    fresh = _Router(Polygon([(0, 0), (100, 0), (100, 100), (0, 100)], [hole]))
    assert fresh.route((0.0, 50.0), (100.0, 50.0)) == again


def test_router_starts_at_a_vertex_and_refuses_parts_it_cannot_join() -> None:
    from auvmission.transit import Router as _Router

    hole = [(30, 30), (70, 30), (70, 70), (30, 70)]
    router = _Router(Polygon([(0, 0), (100, 0), (100, 100), (0, 100)], [hole]))
    path = router.route((30.0, 30.0), (50.0, 80.0))  # a zero-length first edge, to the vertex itself
    assert path[0] == (30.0, 30.0) and path[-1] == (50.0, 80.0)
    two = MultiPolygon([Polygon([(0, 0), (10, 0), (10, 10), (0, 10)]), Polygon([(20, 0), (30, 0), (30, 10)])])
    with pytest.raises(InfeasibleMissionError, match="no path inside the area"):
        _Router(two).route((5.0, 5.0), (25.0, 2.0))


class _FullGraph:
    """Shortest paths in a region by brute force: a visibility graph over every vertex of every
    ring, every pair tested (as the router was before it kept only the vertices where a path can
    bend), with a and b added for each query."""

    def __init__(self, region: Polygon | MultiPolygon) -> None:
        self.covering = region.buffer(1e-3)
        self.nodes = shapely.get_coordinates(region)
        i, j = np.triu_indices(len(self.nodes), 1)
        self.vis = np.zeros((len(self.nodes), len(self.nodes)), bool)
        self.vis[i, j] = self._covers(self.nodes[i], self.nodes[j])

    def _covers(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return np.asarray(shapely.covers(self.covering, shapely.linestrings(np.stack([p, q], axis=-2))))

    def length(self, a: tuple[float, float], b: tuple[float, float]) -> float:
        from scipy.sparse import csr_array
        from scipy.sparse.csgraph import shortest_path

        nodes = np.concatenate([np.array([a, b]), self.nodes])
        m = len(nodes)
        vis = np.zeros((m, m), bool)
        vis[2:, 2:] = self.vis
        for k in (0, 1):
            vis[k, k + 1 :] = self._covers(np.repeat(nodes[k : k + 1], m - k - 1, 0), nodes[k + 1 :])
        i, j = np.nonzero(vis)
        lengths = np.hypot(*(nodes[i] - nodes[j]).T) + 1e-300  # an edge of zero length stays an edge
        graph = csr_array((lengths, (i, j)), shape=(m, m))
        return float(shortest_path(graph, method="D", directed=False, indices=0)[1])


def _many_holes(seed: int) -> Polygon:
    """A concave outer ring with up to 25 small random holes (triangles, squares and L shapes),
    each ring given clockwise or counter-clockwise at random."""
    rng = np.random.default_rng(seed)
    n = 16
    angles = np.sort(rng.uniform(0, 2 * math.pi, n))
    radii = rng.uniform(250, 500, n)
    outer = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
    inside = Polygon(outer).buffer(-20)
    shapes = [
        np.array([(0, 0), (1, 0), (0.5, 0.9)]),
        np.array([(0, 0), (1, 0), (1, 1), (0, 1)]),
        np.array([(0, 0), (1, 0), (1, 0.4), (0.4, 0.4), (0.4, 1), (0, 1)]),  # L: one reflex corner
    ]
    holes: list[Polygon] = []
    for _ in range(60):
        if len(holes) == 25:
            break
        shape = shapes[int(rng.integers(3))] * rng.uniform(10, 60)
        t = rng.uniform(0, 2 * math.pi)
        rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
        hole = Polygon(shape @ rot.T + rng.uniform(-300, 300, 2))
        if inside.contains(hole) and all(hole.distance(h) > 5 for h in holes):
            holes.append(hole)
    rings = [np.asarray(h.exterior.coords)[:: int(rng.choice([-1, 1]))] for h in holes]
    return Polygon(outer[:: int(rng.choice([-1, 1]))], rings)


def _point_inside(area: Polygon, rng: np.random.Generator) -> tuple[float, float]:
    x0, y0, x1, y1 = area.bounds
    while True:
        p = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)))
        if area.contains(shapely.Point(p)):
            return p


@pytest.mark.parametrize(
    ("margin_m", "near_m"), [(0.0, 0.0), (15.0, 15.0), (15.0, 2.0)], ids=["area", "margin", "concave-margin"]
)
@pytest.mark.parametrize("seed", range(4), ids=lambda s: f"seed{s}")
def test_router_over_many_holes_finds_the_full_graph_paths(seed: int, margin_m: float, near_m: float) -> None:
    """The router keeps only the vertices where a shortest path can bend (reflex corners of the
    outline, corners of the holes convex seen from the hole), whatever the rings' orientation;
    its paths are as short as those of the graph over every vertex, and stay inside the area
    (with its margin: all of it, or only ``near_m`` of it in the outline's concavities)."""
    from auvmission.pattern import _router
    from auvmission.transit import transit_region

    area = _many_holes(seed)
    region = area
    if margin_m > 0 and near_m == margin_m:
        grown = Polygon(area.exterior).buffer(margin_m, join_style="mitre")
        region = grown.difference(shapely.union_all([Polygon(r) for r in area.interiors]))
    elif margin_m > 0:
        region = transit_region(area, margin_m, near_m=near_m)
        pockets = shapely.convex_hull(area).difference(Polygon(area.exterior))
        assert pockets.area > 0 and region.intersection(pockets).area < pockets.area
        far = pockets.difference(Polygon(area.exterior).buffer(near_m + 1e-6, join_style="mitre"))
        assert region.intersection(far).area < 1e-6
    router = _router(area, margin_m, near_m)
    assert len(router.nodes) < len(shapely.get_coordinates(region)) - len(area.interiors) - 1
    full = _FullGraph(region)
    rng = np.random.default_rng(100 + seed)
    detours = 0
    for _ in range(25):
        a, b = _point_inside(area, rng), _point_inside(area, rng)
        path = router.route(a, b)
        assert path[0] == a and path[-1] == b
        length = sum(math.dist(p, q) for p, q in itertools.pairwise(path))
        assert length == pytest.approx(full.length(a, b), rel=1e-9, abs=1e-6)
        assert region.buffer(1e-3).covers(LineString(path))
        detours += len(path) > 2
    assert detours >= 5  # the holes are in the way of many of the transits


def test_transits_in_a_concavity_stay_within_the_near_margin_of_a_wiggly_coast() -> None:
    """Found by an audit: on a 1,500-vertex coast, waypoints of transits in its bays lay up to
    3.7 m outside it where 2 m (the acceptance radius) was allowed: the mitred margin's corners
    reach up to five times its width past the sharp bumps of a wiggly shore."""
    from auvmission.transit import transit_region

    x = np.linspace(0.0, 400.0, 201)
    shore = 150.0 + 40.0 * np.sin(x / 60.0) + 3.0 * np.sign(np.sin(x * 1.7))  # bays, and sharp bumps
    area = Polygon([(0.0, 0.0), (400.0, 0.0), *zip(x[::-1], shore[::-1], strict=True)])
    assert area.is_valid
    region = transit_region(area, 30.0, near_m=2.0)
    pockets = shapely.convex_hull(area).difference(area)
    beyond = region.intersection(pockets).difference(area.buffer(2.0 + 1e-6))  # true distance
    assert beyond.area < 1e-6, beyond.area


def test_bend_vertices_are_the_reflex_corners_whatever_the_orientation() -> None:
    from auvmission.transit import bend_vertices

    ell = [(0, 0), (100, 0), (100, 40), (40, 40), (40, 100), (0, 100)]  # reflex at (40, 40)
    hole = [(10, 10), (30, 10), (30, 20), (20, 20), (20, 30), (10, 30)]  # L hole: (20, 20) is not
    for outer in (ell, ell[::-1]):
        for inner in (hole, hole[::-1]):
            nodes = {tuple(p) for p in bend_vertices(Polygon(outer, [inner])).tolist()}
            assert nodes == {
                (40.0, 40.0),
                (10.0, 10.0),
                (30.0, 10.0),
                (30.0, 20.0),
                (20.0, 30.0),
                (10.0, 30.0),
            }


def test_a_router_past_the_corner_limit_refuses_the_first_transit_that_needs_it() -> None:
    """Found by an audit: 3,990 small no-go zones (19,955 vertices, within the vertex limit) took
    20 GB for the router's graph. Past ``MAX_TRANSIT_NODES`` corners a transit that must be routed
    is refused in words naming the count and the limit; a transit that goes straight needs no
    graph, so an area whose transits all do is planned whatever its corners (a 600-zone area
    planned in 21 s)."""
    from auvmission.errors import InputError
    from auvmission.limits import MAX_TRANSIT_NODES
    from auvmission.transit import Router

    side = math.ceil(math.sqrt(MAX_TRANSIT_NODES / 4 + 1))  # square zones of 4 corners each
    holes = [
        [(10.0 * i + 4.0, 10.0 * j + 4.0), (10.0 * i + 6.0, 10.0 * j + 4.0),
         (10.0 * i + 6.0, 10.0 * j + 6.0), (10.0 * i + 4.0, 10.0 * j + 6.0)]
        for i in range(side) for j in range(side)
    ]  # fmt: skip
    outer = [(0.0, 0.0), (10.0 * side, 0.0), (10.0 * side, 10.0 * side), (0.0, 10.0 * side)]
    router = Router(Polygon(outer, holes))
    assert len(router.nodes) == 4 * side * side > MAX_TRANSIT_NODES
    assert router.route((1.0, 1.0), (1.0, 9.0)) == [(1.0, 1.0), (1.0, 9.0)]  # straight: no graph
    with pytest.raises(InputError, match=rf"{4 * side * side:,} vertices where a transit may have to turn"):
        router.route((3.0, 5.0), (7.0, 5.0))  # through the first zone: routed round it
    small = Router(Polygon(outer, holes[:10]))
    assert len(small.route((3.0, 5.0), (7.0, 5.0))) > 2  # under the limit: routed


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


def test_the_outermost_line_covers_the_long_wedge_of_an_edge_nearly_parallel_to_it() -> None:
    """Found by an audit (samples/punta-del-este.csv): an edge 1.5 degrees off the transects cut
    the outermost line to the stretch where the area reaches its offset, and the end cover (then
    at most 25 m long) left the rest of the thin wedge beside it, up to 24 m from the next line
    and failing. The end now goes as far as the wedge does, within ``cover_m`` of the area."""
    area = Polygon([(0, 0), (400, 0), (418, 700), (0, 700)])
    offsets = uniform_offsets(area, 0.0, spacing_m=40.0, edge_offset_m=2.0)
    assert _strip_uncovered(area, 0.0, offsets, lawnmower(area, 0.0, offsets)) > 100
    covered = lawnmower(area, 0.0, offsets, cover_m=25.0)
    assert _strip_uncovered(area, 0.0, offsets, covered) == 0
    last = [t for t in covered.transects if t.line == len(offsets) - 1]
    assert len(last) == 1 and abs(last[0].start_xy[1] - last[0].end_xy[1]) > 600.0  # the wedge's length
    for t in covered.transects:
        for p in (t.start_xy, t.end_xy):
            assert area.distance(shapely.Point(p)) <= 25.0 + 1e-6
    capped = lawnmower(area, 0.0, offsets, cover_m=10.0)  # past 10 m from the area: stops there
    for t in capped.transects:
        for p in (t.start_xy, t.end_xy):
            assert area.distance(shapely.Point(p)) <= 10.0 + 1e-6


def test_a_long_covered_end_stops_where_it_may_no_longer_be_flown() -> None:
    """An extension is checked all along, not at its end only: where the seabed is unknown in
    a band that a long extension crosses (its end known again beyond), the end stops before it."""
    area = Polygon([(0, 0), (400, 0), (418, 700), (0, 700)])
    offsets = uniform_offsets(area, 0.0, spacing_m=40.0, edge_offset_m=2.0)

    def allowed(xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy)
        return ~((xy[:, 0] > 400.0) & (xy[:, 1] > 200.0) & (xy[:, 1] < 250.0))

    pattern = lawnmower(area, 0.0, offsets, cover_m=25.0, cover_allowed=allowed)
    for t in pattern.transects:
        a, b = np.asarray(t.start_xy), np.asarray(t.end_xy)
        along = a + np.linspace(0.0, 1.0, 2000)[:, None] * (b - a)
        assert allowed(along).all()
    last = [t for t in pattern.transects if t.line == len(offsets) - 1]
    assert len(last) == 1
    assert 250.0 <= min(last[0].start_xy[1], last[0].end_xy[1]) <= 252.0  # as far as allowed


def test_a_long_covered_end_stops_short_of_a_no_go_zone_beside_the_area() -> None:
    """A no-go zone outside the area (land beside a campaign block) that a long extension would
    cross: the end stops short of it by the run-out and a metre."""
    area = Polygon([(0, 0), (400, 0), (418, 700), (0, 700)])
    offsets = uniform_offsets(area, 0.0, spacing_m=40.0, edge_offset_m=2.0)
    islet = box(401.0, 200.0, 430.0, 250.0)
    pattern = lawnmower(area, 0.0, offsets, cover_m=25.0, run_out_m=3.0, no_go_xy=islet)
    for t in pattern.transects:
        assert LineString([t.start_xy, t.end_xy]).distance(islet) >= 1.0 - 1e-6
    last = [t for t in pattern.transects if t.line == len(offsets) - 1]
    assert len(last) == 1 and 250.0 < min(last[0].start_xy[1], last[0].end_xy[1]) < 260.0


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


def test_transits_keep_out_of_a_concavity_but_for_the_finish_distance() -> None:
    """Found by an audit: in a U-shaped area, the transit from one arm to the other cut across
    the notch (which may be land or a pier) up to 27 m outside the area, in the margin the end
    cover needs past ends on the convex hull. In a concavity transits now keep within the finish
    distance (the acceptance radius) of the area; past the hull the covered ends still turn."""
    area = Polygon([(0, 0), (440, 0), (440, 400), (330, 400), (330, 130), (120, 130), (120, 400), (0, 400)])
    offsets = uniform_offsets(area, 0.0, spacing_m=45.0, edge_offset_m=1.0)
    pattern = lawnmower(area, 0.0, offsets, finish_m=2.0, cover_m=25.0)
    path = LineString(pattern.path_xy)
    notch = shapely.convex_hull(area).difference(area)
    assert path.intersection(notch).length > 0  # the finish distance past the notch's edges
    assert path.difference(area.buffer(2.0 + 1e-3, join_style="mitre")).intersection(notch).length < 1e-6
    arms = [line for line in range(len(offsets)) if offsets[line] < 120 or offsets[line] > 330]
    assert len({t.line for t in pattern.transects} & set(arms)) == len(arms)  # both arms flown
    oblique = Polygon(
        [(0, 0), (440, 0), (440, 400), (330, 420), (330, 130), (120, 130), (120, 400), (0, 380)]
    )
    covered = lawnmower(
        oblique, 0.0, uniform_offsets(oblique, 0.0, spacing_m=45.0, edge_offset_m=1.0), cover_m=25.0
    )
    assert LineString(covered.path_xy).difference(oblique.buffer(1e-3)).length > 10.0  # ends past the hull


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
