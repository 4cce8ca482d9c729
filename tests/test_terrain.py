"""Following the seabed: tolerance waypoints in the depth frame, and the terrain frame (10).

The written missions are read back and judged against the grid independently of the planner:
the grid parsed with numpy, bilinear interpolation by hand, lat/lon to UTM with pyproj.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from pyproj import Transformer
from sonar_logging import CONTROLS, check_brackets, with_payload

from auvmission import formats
from auvmission.area import read_area
from auvmission.bathymetry import read_bathymetry, tolerance_vertices
from auvmission.check import check_mission
from auvmission.config_file import load_config
from auvmission.errors import InputError
from auvmission.items import (
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_GLOBAL_TERRAIN_ALT,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_WAYPOINT,
    Mission,
    MissionItem,
)
from auvmission.mission_info import describe_mission
from auvmission.plan import initial_plan
from auvmission.surfacing import greedy_surfacing_result
from auvmission.timeline import build_timeline, fly_mission, seabed_for
from cli.main import main

SAMPLES = Path(__file__).resolve().parent.parent / "samples"
SLOPE = SAMPLES / "leixoes-slope.asc"
AREA = SAMPLES / "reference" / "area.geojson"
ALTITUDE_M = 10.0  # samples/terrain.toml
#: A hill on the sample slope, inside the reference area (EPSG:32629 metres), gentle enough that
#: its legs stay sonar legs (depth change under 0.1 m per metre).
HILL_X, HILL_Y, HILL_M, HILL_SIGMA_M = 520120.0, 4561540.0, 6.0, 60.0


def read_grid(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell-centre x, y (increasing) and depth[y, x] of an ESRI ASCII grid with xllcenter."""
    lines = path.read_text().splitlines()
    header = {k.lower(): float(v) for k, v in (line.split() for line in lines[:6])}
    grid = np.loadtxt(lines[6:])[::-1]
    xs = header["xllcenter"] + header["cellsize"] * np.arange(int(header["ncols"]))
    ys = header["yllcenter"] + header["cellsize"] * np.arange(int(header["nrows"]))
    return xs, ys, grid


def bilinear(xs: np.ndarray, ys: np.ndarray, grid: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    i = np.clip(np.searchsorted(xs, x) - 1, 0, len(xs) - 2)
    j = np.clip(np.searchsorted(ys, y) - 1, 0, len(ys) - 2)
    u = (x - xs[i]) / (xs[i + 1] - xs[i])
    v = (y - ys[j]) / (ys[j + 1] - ys[j])
    return (
        grid[j, i] * (1 - u) * (1 - v)
        + grid[j, i + 1] * u * (1 - v)
        + grid[j + 1, i] * (1 - u) * v
        + grid[j + 1, i + 1] * u * v
    )


def hill_grid(path: Path, height_m: float) -> Path:
    """samples/leixoes-slope.asc with a hill ``height_m`` high on it, written as ``path``."""
    xs, ys, grid = read_grid(SLOPE)
    gx, gy = np.meshgrid(xs, ys)
    bump = height_m * np.exp(-((gx - HILL_X) ** 2 + (gy - HILL_Y) ** 2) / (2 * HILL_SIGMA_M**2))
    lines = SLOPE.read_text().splitlines()[:6]
    lines += [" ".join(f"{d:.3f}" for d in row) for row in (grid - bump)[::-1]]
    path.write_text("\n".join(lines) + "\n")
    path.with_suffix(".prj").write_text(SLOPE.with_suffix(".prj").read_text())
    return path


@pytest.fixture(scope="module")
def hill(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """samples/leixoes-slope.asc with a hill on it (a plane never departs from a straight leg)."""
    return hill_grid(tmp_path_factory.mktemp("hill") / "hill.asc", HILL_M)


def mission_file(tmp_path: Path, grid: Path, extra: str = "", name: str = "m.toml") -> Path:
    text = (SAMPLES / "terrain.toml").read_text().replace('"leixoes-slope.asc"', json.dumps(str(grid)))
    text = text.replace("cell_m = [5.0, 1.0]", "cell_m = [25.0, 1.0]")
    path = tmp_path / name
    path.write_text(text.replace("[survey]\n", "[survey]\n" + extra))
    return path


def plan_files(tmp_path: Path, config: Path, out: str = "out") -> Mission:
    args = ["plan", str(AREA), "--config", str(config), "-o", str(tmp_path / out), "--no-optimize"]
    result = CliRunner().invoke(main, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return formats.read_mission(tmp_path / out / "mission.waypoints")


def sampled_altitudes(mission: Mission, grid: Path) -> np.ndarray:
    """The vehicle's height above the grid's seabed every metre along the written path's
    submerged waypoint legs (depth linear between waypoints, relative-frame depth = -alt)."""
    xs, ys, depth = read_grid(grid)
    to_utm = Transformer.from_crs("EPSG:4326", "EPSG:32629", always_xy=True)
    legs = []
    prev = None
    for item in mission.items:
        if item.command not in (NAV_WAYPOINT, NAV_LAND, NAV_LOITER_TIME):
            continue
        assert item.frame == FRAME_GLOBAL_RELATIVE_ALT
        x, y = to_utm.transform(item.lon_deg, item.lat_deg)
        here = (x, y, -item.alt_m)
        if prev is not None and prev[2] > 0 and here[2] > 0 and np.hypot(x - prev[0], y - prev[1]) > 0:
            legs.append((prev, here))
        prev = here
    heights = []
    for (x0, y0, d0), (x1, y1, d1) in legs:
        f = np.linspace(0.0, 1.0, int(np.ceil(np.hypot(x1 - x0, y1 - y0))) + 1)
        seabed = bilinear(xs, ys, depth, x0 + f * (x1 - x0), y0 + f * (y1 - y0))
        heights.append(seabed - (d0 + f * (d1 - d0)))
    return np.concatenate(heights)


def test_a_seabed_beyond_the_depth_rating_is_refused_before_any_planning(tmp_path: Path) -> None:
    """Found by an audit: a survey 10 m above a seabed deeper than max_depth_m planned a campaign
    for minutes before its first sortie was refused."""
    config = mission_file(tmp_path, SLOPE)
    config.write_text(config.read_text().replace("[vehicle]\n", "[vehicle]\nmax_depth_m = 50.0\n"))
    args = ["plan", str(AREA), "--config", str(config), "-o", str(tmp_path / "out"), "--no-optimize"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 1
    (line,) = result.output.strip().splitlines()
    assert line.startswith("Error: the seabed under the lawnmower puts it at ")
    assert "beyond the vehicle's 50 m" in line
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("tolerance", [2.0, 0.5], ids=lambda t: f"tol{t:g}")
def test_tolerance_waypoints_keep_the_altitude_within_tolerance(
    hill: Path, tmp_path: Path, tolerance: float
) -> None:
    config = mission_file(tmp_path, hill, f"terrain_tolerance_m = {tolerance}\n")
    mission = plan_files(tmp_path, config)
    heights = sampled_altitudes(mission, hill)
    assert np.abs(heights - ALTITUDE_M).max() <= tolerance + 1e-6
    # the hill needed them: the same path without tolerance waypoints leaves the band
    plain = plan_files(tmp_path, mission_file(tmp_path, SLOPE, name="slope.toml"), out="slope")
    assert len(mission.items) > len(plain.items)
    assert np.abs(sampled_altitudes(plain, hill) - ALTITUDE_M).max() > tolerance
    # on the sample slope itself (a plane) no waypoint is needed and the band holds
    assert np.abs(sampled_altitudes(plain, SLOPE) - ALTITUDE_M).max() <= tolerance + 1e-6


def test_tolerance_vertices_split_at_the_worst_sample_until_within(hill: Path) -> None:
    bathy = read_bathymetry(hill)
    path = np.array([[HILL_X - 300.0, HILL_Y], [HILL_X + 300.0, HILL_Y + 10.0]])
    positions, depths = tolerance_vertices(path, bathy, "EPSG:32629", altitude_m=5.0, tolerance_m=1.0)
    assert (
        len(positions) >= 2 and np.all(np.diff(positions) > 0) and np.all((0 < positions) & (positions < 1))
    )
    xy = path[0] + positions[:, None] * (path[1] - path[0])
    np.testing.assert_allclose(depths, bathy.depth_at(xy, "EPSG:32629") - 5.0, atol=1e-9)
    # the straight profile through the vertices is within 1 m of seabed - 5 m on a fine sampling
    knots_f = np.concatenate([[0.0], positions, [1.0]])
    ends = bathy.depth_at(path, "EPSG:32629") - 5.0
    knots_d = np.concatenate([[ends[0]], depths, [ends[1]]])
    f = np.linspace(0.0, 1.0, 6001)
    target = bathy.depth_at(path[0] + f[:, None] * (path[1] - path[0]), "EPSG:32629") - 5.0
    assert np.abs(np.interp(f, knots_f, knots_d) - target).max() <= 1.0 + 1e-3
    # a plane needs none
    flat, _ = tolerance_vertices(path, read_bathymetry(SLOPE), "EPSG:32629", altitude_m=5.0, tolerance_m=0.1)
    assert len(flat) == 0


def test_tolerance_waypoints_are_route_vertices_of_their_line(hill: Path) -> None:
    """Added vertices keep their leg's purpose: logging brackets and surfacings work, and the
    route's timeline is the written mission's."""
    config = load_config(mission_file(Path(hill.parent), hill, "terrain_tolerance_m = 0.5\n"))
    plan = initial_plan(read_area(AREA), config)
    assert plan.added is not None and len(plan.added[0]) > 0
    added = plan.added[0]
    # surfacings at an added vertex, inside a leg between added vertices, and the greedy ones
    pair = next(k for k in range(len(added) - 1) if np.floor(added[k]) == np.floor(added[k + 1]))
    extra = [float(added[0]), float(0.5 * (added[pair] + added[pair + 1]))]
    plan = plan.with_surfacings((*greedy_surfacing_result(plan, warn=False).positions, *extra))
    plan = with_payload(plan, CONTROLS["relay"])
    route = plan.route()
    splits = {p for p in plan.surfacings if p != round(p)} - set(added.tolist())
    assert len(route.xy_m) == len(plan.pattern.path_xy) + len(added) + len(splits)
    assert route.surface[np.isclose(route.position, added[0])].all()
    # the pattern's vertices are found among the route's (the surfacing search times them)
    n = len(plan.pattern.path_xy)
    np.testing.assert_array_equal(route.position[route.pattern_index(np.arange(n))], np.arange(n))
    check_brackets(route, plan.mission(), CONTROLS["relay"])
    mine = plan.timeline()
    written = build_timeline(plan.mission(), plan.projection, config.vehicle)
    for name in ("xy0", "xy1", "depth0_m", "depth1_m", "t0_s", "t1_s", "fix_time_s"):
        np.testing.assert_allclose(getattr(mine, name), getattr(written, name), rtol=0, atol=1e-6)
    assert np.array_equal(mine.seq, written.seq) and mine.switches == written.switches


def test_terrain_frame_writes_non_negative_altitudes_above_the_seabed(hill: Path, tmp_path: Path) -> None:
    config_path = mission_file(tmp_path, hill, 'altitude_frame = "terrain"\n')
    mission = plan_files(tmp_path, config_path)
    path_waypoints = [it for it in mission.items if it.frame == FRAME_GLOBAL_TERRAIN_ALT]
    assert path_waypoints and all(it.command == NAV_WAYPOINT for it in path_waypoints)
    assert all(it.alt_m >= 0 for it in path_waypoints)
    assert {it.alt_m for it in path_waypoints} == {ALTITUDE_M}
    # home and the surfacing items stay relative to home; no tolerance waypoints are needed
    assert mission.home.frame == 0
    others = [it for it in mission.items if it.frame != FRAME_GLOBAL_TERRAIN_ALT and it.lat_deg != 0.0]
    assert others and all(it.frame == FRAME_GLOBAL_RELATIVE_ALT and it.alt_m <= 0 for it in others)
    config = load_config(config_path)
    plan = initial_plan(read_area(AREA), config)
    assert len(path_waypoints) >= len(plan.pattern.path_xy)
    # read back with the seabed, the written mission flies the planner's timeline
    result = greedy_surfacing_result(plan, warn=False)
    plan = plan.with_surfacings(result.positions)
    written = build_timeline(
        plan.mission(), plan.projection, config.vehicle, seabed=seabed_for(config.survey, plan.projection.crs)
    )
    mine = plan.timeline()
    for name in ("xy0", "xy1", "depth0_m", "depth1_m", "t0_s", "t1_s", "terrain_alt_m"):
        np.testing.assert_allclose(getattr(mine, name), getattr(written, name), rtol=0, atol=1e-6)
    # the legs to the path's waypoints follow the seabed at the altitude; the others are in depth
    assert mine.terrain_alt_m is not None
    to_path = np.isin(
        mine.seq, [s for s, it in enumerate(plan.mission().all_items) if it.frame == FRAME_GLOBAL_TERRAIN_ALT]
    )
    assert (mine.terrain_alt_m[to_path & mine.moving] == ALTITUDE_M).all()
    assert np.isnan(mine.terrain_alt_m[~to_path]).all()


def test_a_terrain_frame_plan_over_a_tall_hill_follows_it(tmp_path: Path) -> None:
    """Found by an audit: in the terrain frame the vehicle holds its altitude above the seabed
    along the whole leg, but ``plan`` and ``check`` took the leg as straight in depth between
    its waypoints and refused a plan over any seabed that is not a plane ("within -10.70 m of
    the seabed"). A hill rising 25 m off the sample slope: the plan is written and its mission
    passes ``check``; the same waypoints flown straight in depth would cut into the hill."""
    from auvmission.bathymetry import clearance_problems, read_bathymetry
    from auvmission.check import check_mission
    from auvmission.findings import has_errors
    from auvmission.timeline import fly_mission

    grid = hill_grid(tmp_path / "tall.asc", 25.0)
    config_path = mission_file(tmp_path, grid, 'altitude_frame = "terrain"\n')
    mission = plan_files(tmp_path, config_path)
    config = load_config(config_path)
    assert not has_errors(check_mission(mission, config))
    flown = fly_mission(mission, config).timeline
    assert flown is not None
    path = np.vstack([flown.xy0, flown.xy1[-1:]])
    depths = np.append(flown.depth0_m, flown.depth1_m[-1])
    assert clearance_problems(path, depths, read_bathymetry(grid), "EPSG:32629") is not None


def test_terrain_frame_needs_an_altitude(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="altitude_frame"):
        load_config(mission_file(tmp_path, SLOPE, 'altitude_frame = "terrain"\n')).replace(
            "survey", altitude_m=0.0
        )
    with pytest.raises(InputError, match="altitude_frame = 'seabed' is not valid: use one of depth, terrain"):
        load_config(mission_file(tmp_path, SLOPE, 'altitude_frame = "seabed"\n'))


def test_transect_ends_are_extended_only_where_the_bathymetry_knows_the_seabed(
    tmp_path: Path, reference_config: Path
) -> None:
    """A triangle with soundings at its corners moved 2 % outwards: the seabed is known a few
    metres past its edges only, so no transect end is extended past them by more (each would be
    a waypoint off the bathymetry); without bathymetry the same ends are extended."""
    import shapely
    from metric_area import area_from_metres, lonlat

    triangle = np.array([(0.0, 0.0), (600.0, 0.0), (250.0, 500.0)])
    grown = triangle.mean(axis=0) + 1.02 * (triangle - triangle.mean(axis=0))  # 3 to 6 m wider
    soundings = tmp_path / "corners.csv"
    soundings.write_text("x,y,depth\n" + "".join(f"{lon!r},{lat!r},40.0\n" for lon, lat in lonlat(grown)))
    area = area_from_metres(triangle)
    config = load_config(reference_config)
    plain = initial_plan(area, config)
    assert not plain.area_xy.buffer(0.5).covers(shapely.LineString(plain.pattern.path_xy))  # extended
    survey = config.replace("survey", bathymetry=str(soundings))
    plan = initial_plan(area, survey)
    ends = np.array([p for t in plan.pattern.transects for p in (t.start_xy, t.end_xy)])
    assert np.isfinite(plan.bathymetry.depth_at(ends, plan.projection.crs)).all()
    assert len(plan.pattern.transects) == len(plain.pattern.transects)


def test_a_terrain_frame_item_at_0_0_takes_the_seabed_where_the_vehicle_is(tmp_path: Path) -> None:
    """Found by an audit: a terrain-frame waypoint at 0, 0 (ArduPilot: "here", a change of height
    only) was looked up on the bathymetry at 0 N 0 E, and `info` refused the file as off the grid.
    It is flown at its height above the seabed where the vehicle is."""
    lat, lon = 41.2050, -8.7600
    here = MissionItem(16, 10, 0.0, 0.0, 10.0)
    items = (MissionItem(16, 3, lat, lon, -10.0), here, MissionItem(21, 3, lat + 0.0005, lon, 0.0))
    mission = Mission(MissionItem(16, 0, lat, lon, 0.0), items)
    config = load_config(mission_file(tmp_path, SLOPE))
    result = fly_mission(mission, config)
    flown = result.timeline
    assert flown is not None
    seabed = float(read_bathymetry(SLOPE).depth_at(flown.xy1[:1], result.projection.crs)[0])
    at_here = np.flatnonzero(flown.seq == 2)
    assert len(at_here) and flown.depth1_m[at_here[-1]] == pytest.approx(seabed - 10.0, abs=1e-6)
    assert "not-modelled" not in {f.code for f in check_mission(mission, config)}


def test_a_terrain_frame_item_at_altitude_0_keeps_the_height_above_the_seabed_it_comes_at(
    tmp_path: Path,
) -> None:
    """Found by an audit: after legs flown in depth, a terrain-frame waypoint at altitude 0 (to
    ArduSub's do_nav_wp: its current altitude in the item's frame, its height above the seabed)
    was flown level at the depth, while check said the height is kept, and `info` gave the
    seabed's own depth as the depth the vehicle goes to."""
    lat, lon = 41.2035, -8.7631
    items = (
        MissionItem(16, 3, lat, lon, -20.0),
        MissionItem(16, 10, lat, lon + 0.0048, 0.0),  # about 400 m east, over a deeper seabed
        MissionItem(21, 3, lat, lon + 0.0048, 0.0),
    )
    mission = Mission(MissionItem(16, 0, lat, lon, 0.0), items)
    config = load_config(mission_file(tmp_path, SLOPE))
    result = fly_mission(mission, config)
    flown = result.timeline
    assert flown is not None
    grid = read_bathymetry(SLOPE)
    at_a = np.flatnonzero(flown.seq == 1)[-1]
    at_b = np.flatnonzero(flown.seq == 2)[-1]
    height = float(grid.depth_at(flown.xy1[at_a : at_a + 1], result.projection.crs)[0]) - 20.0
    b_xy = np.column_stack(result.projection.to_xy([lon + 0.0048], [lat]))
    seabed_b = float(grid.depth_at(b_xy, result.projection.crs)[0])
    assert seabed_b - 20.0 > 5.0  # the seabed deepens on the way: a level leg would be wrong
    assert flown.depth1_m[at_b] == pytest.approx(seabed_b - height, abs=1e-6)
    info = describe_mission(mission, config)
    assert info.depth_max_m == pytest.approx(seabed_b - height, abs=0.5) and info.depth_max_m < seabed_b - 5.0


def test_a_leg_that_follows_the_seabed_up_through_the_surface_is_an_error(tmp_path: Path) -> None:
    """Found by an audit: over a shoal shallower than the altitude, a terrain-frame leg follows
    the seabed up to the surface between its waypoints (its depth is cut at 0), and `check` said
    nothing while `info` gave the waypoints' depths only. A hill 55 m high on the sample slope
    (59.4 m deep there) rises to 4.4 m depth, under a leg 10 m above the seabed: an error at the
    leg's item, and `info`'s depth range reaches the surface."""
    from auvmission.check import check_mission
    from auvmission.mission_info import describe_mission

    grid = hill_grid(tmp_path / "shoal.asc", 55.0)
    config = load_config(mission_file(tmp_path, grid, 'altitude_frame = "terrain"\n'))
    west, east, lat = -8.761810, -8.758231, 41.204980
    items = (
        MissionItem(16, 3, lat, west, -20.0),
        MissionItem(16, 10, lat, west + 0.0004, ALTITUDE_M),
        MissionItem(16, 10, lat, east, ALTITUDE_M),
        MissionItem(21, 3, lat, east, 0.0),
    )
    mission = Mission(MissionItem(16, 0, lat, west, 0.0), items)
    shallow = [f for f in check_mission(mission, config) if f.code == "too-shallow"]
    assert [(f.seq, f.severity) for f in shallow] == [(3, "error")]
    found = re.search(r"over a seabed ([\d.]+) m deep, up to 0.00 m depth", shallow[0].message)
    assert found is not None and 4.4 <= float(found.group(1)) < 5.0  # the hill's top, sampled every 10 m
    info = describe_mission(mission, config)
    assert info.depth_min_m == pytest.approx(0.0, abs=1e-9)
    # found by a later audit: a leg from the surface into the terrain frame converges on its
    # altitude from depth 0, and was an error "up to 0.42 m"; it is judged where the seabed
    # rises above both its ends' depths only
    level = hill_grid(tmp_path / "level.asc", 0.0)
    _, _, grid = read_grid(level)
    lines = level.read_text().splitlines()[:6] + [" ".join(["20.000"] * grid.shape[1])] * grid.shape[0]
    level.write_text("\n".join(lines) + "\n")  # 20 m deep everywhere: no shoal
    from_home = Mission(MissionItem(16, 0, lat - 0.002, west, 0.0), items[1:])  # 240 m: 0.4 m at 10 m
    assert not [
        f
        for f in check_mission(from_home, load_config(mission_file(tmp_path, level)))
        if f.code == "too-shallow"
    ]
    flat = load_config(
        mission_file(tmp_path, hill_grid(tmp_path / "low.asc", 40.0), 'altitude_frame = "terrain"\n')
    )
    assert not [
        f for f in check_mission(mission, flat) if f.code == "too-shallow"
    ]  # 19.4 m deep: 9.4 m under it
