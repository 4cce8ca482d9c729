from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from auvmission.area import read_area
from auvmission.bathymetry import read_bathymetry
from auvmission.config_file import load_config
from auvmission.errors import InputError
from auvmission.plan import initial_plan
from cli.main import main

SAMPLES = Path(__file__).resolve().parent.parent / "samples"
SLOPE = SAMPLES / "leixoes-slope.asc"
X0, Y0 = 519640.0, 4561030.0  # the sample grid's lower-left cell centre (EPSG:32629)


def slope_depth(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The plane the sample grid was written from: 30 m deepening 4 cm/m east, 2 cm/m north."""
    return 30.0 + 0.04 * (x - X0) + 0.02 * (y - Y0)


def test_asc_grid_interpolates_the_plane_it_holds() -> None:
    bathy = read_bathymetry(SLOPE)
    rng = np.random.default_rng(0)
    xy = np.column_stack([rng.uniform(X0, X0 + 900, 50), rng.uniform(Y0, Y0 + 1000, 50)])
    assert np.allclose(bathy.depth_at(xy, "EPSG:32629"), slope_depth(xy[:, 0], xy[:, 1]), atol=0.01)
    assert np.isnan(bathy.depth_at(np.array([[X0 - 500, Y0]]), "EPSG:32629")[0])


def test_csv_soundings_in_lonlat_agree_with_the_grid(tmp_path: Path) -> None:
    from pyproj import Transformer

    to_ll = Transformer.from_crs("EPSG:32629", "EPSG:4326", always_xy=True)
    xs, ys = np.meshgrid(X0 + 50 * np.arange(19), Y0 + 50 * np.arange(21))
    lon, lat = to_ll.transform(xs.ravel(), ys.ravel())
    rows = ["lon,lat,depth"] + [
        f"{a:.9f},{b:.9f},{d:.3f}"
        for a, b, d in zip(lon, lat, slope_depth(xs.ravel(), ys.ravel()), strict=True)
    ]
    csv = tmp_path / "soundings.csv"
    csv.write_text("\n".join(rows) + "\n")
    bathy = read_bathymetry(csv)
    probe = np.array([[X0 + 333.0, Y0 + 444.0], [X0 + 700.0, Y0 + 120.0]])
    assert np.allclose(bathy.depth_at(probe, "EPSG:32629"), slope_depth(probe[:, 0], probe[:, 1]), atol=0.02)


def test_altitude_mode_sets_waypoints_above_the_seabed_and_costs_real_ascents(
    reference_area: Path, reference_config: Path, tmp_path: Path
) -> None:
    config = load_config(SAMPLES / "terrain.toml")
    plan = initial_plan(read_area(reference_area), config)
    depths = plan.vertex_depths_m()
    xy = plan.pattern.path_xy
    assert np.allclose(depths, slope_depth(xy[:, 0], xy[:, 1]) - 10.0, atol=0.01)
    # every descent after a fix lasts depth / vertical speed
    surf = plan.with_surfacings((4, 8))
    timeline = surf.timeline()
    vs = config.vehicle.vertical_speed_mps
    descents = np.flatnonzero((timeline.depth0_m < 0.5) & (timeline.depth1_m > 0.5))
    assert len(descents) == 3  # from home and after each of the two surfacings
    for k, v in zip(descents, (0, 4, 8), strict=True):
        assert timeline.t1_s[k] - timeline.t0_s[k] == pytest.approx(
            max(depths[v] / vs, np.hypot(*(timeline.xy1[k] - timeline.xy0[k])) / config.vehicle.speed_mps),
            rel=1e-9,
        )
        assert timeline.depth1_m[k] == pytest.approx(depths[v], abs=1e-6)


def test_fixed_depth_below_the_seabed_is_refused(reference_area: Path, tmp_path: Path) -> None:
    toml = tmp_path / "deep.toml"
    toml.write_text(f'[survey]\ndepth_m = 45.0\nbathymetry = "{SLOPE}"\n[optimizer]\niterations = 5\n')
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["plan", str(reference_area), "--config", str(toml), "-o", str(out)])
    assert result.exit_code == 1
    assert "from the seabed" in result.output and "survey.depth_m = 45.0" in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("elev.asc", "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n-5 -6\n-7 -8\n", "elevation"),
        ("short.asc", "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4\n", "holds 4 values"),
        ("nohead.asc", "ncols 2\nnrows 2\ncellsize 1\n1 2\n3 4\n", "xllcorner"),
        ("bad.csv", "x,y,depth\n0,0,1\n1,0,oops\n", "expected x,y,depth"),
        ("grid.tif", "II*", "unknown type"),
        # found by an audit: soundings spanning no area were a traceback (QhullError)
        ("line.csv", "x,y,depth\n-8.6,41.18,20\n-8.59,41.19,21\n-8.58,41.2,22\n", "do not span an area"),
        ("same.csv", "x,y,depth\n-8.6,41.18,20\n-8.6,41.18,21\n-8.6,41.18,22\n", "do not span an area"),
        # and a NaN among a grid's values was called infinite
        (
            "nan.asc",
            "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nnodata_value -9\n1 nan\n3 4\n",
            "not finite numbers (nan or inf)",
        ),
        # found by an audit: a cellsize whose cells share coordinates, and depths of 1e160 m, crashed
        (
            "tiny.asc",
            "ncols 2\nnrows 2\nxllcorner 500000\nyllcorner 4500000\ncellsize 1e-300\n1 2\n3 4\n",
            "too small for its corner",
        ),
        (
            "deep.asc",
            "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1e160 2\n3 4\n",
            "a depth of 1e+160 m",
        ),
        ("deep.csv", "x,y,depth\n-8.6,41.18,20\n-8.59,41.19,21\n-8.58,41.18,2e4\n", "a depth of 20000 m"),
        ("cell.csv", "x,y,depth\n" + "x" * 200_000 + ",1,2\n", "not a CSV row"),
    ],
    ids=[
        "elevation",
        "short-grid",
        "no-origin",
        "bad-csv",
        "geotiff",
        "collinear",
        "repeated",
        "nan-grid",
        "tiny-cells",
        "deep-grid",
        "deep-csv",
        "huge-cell",
    ],
)
def test_bad_bathymetry_is_a_one_line_error(
    name: str, text: str, message: str, reference_area: Path, tmp_path: Path
) -> None:
    grid = tmp_path / name
    grid.write_text(text)
    toml = tmp_path / "m.toml"
    toml.write_text(f'[survey]\nbathymetry = "{name}"\n')
    result = CliRunner().invoke(
        main, ["plan", str(reference_area), "--config", str(toml), "-o", str(tmp_path / "o")]
    )
    assert result.exit_code == 1
    assert message in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_altitude_without_bathymetry_is_refused(tmp_path: Path) -> None:
    toml = tmp_path / "m.toml"
    toml.write_text("[survey]\naltitude_m = 5.0\n")
    result = CliRunner().invoke(main, ["plan", "area.geojson", "--config", str(toml)])
    assert result.exit_code == 1 and "altitude_m needs a seabed" in result.output


@pytest.mark.parametrize(
    ("path", "step_m", "legs", "counts"),
    [
        ([[0.0, 0.0], [25.0, 0.0]], 10.0, 1, [4]),  # 25 m in three parts of 8.33 m
        ([[0.0, 0.0], [20.0, 0.0]], 10.0, 1, [3]),  # an exact multiple: two parts
        ([[0.0, 0.0], [3.0, 4.0], [3.0, 4.0], [3.0, 9.0]], 10.0, 3, [2, 2, 2]),  # short, zero, short
        ([[5e5, 4e6], [5e5 + 300.0, 4e6 + 400.0], [5e5, 4e6]], 7.0, 2, [73, 73]),
    ],
    ids=["thirds", "exact", "zero-length-leg", "utm"],
)
def test_leg_samples_match_evenly_spaced_points(path, step_m: float, legs: int, counts: list[int]) -> None:
    from auvmission.bathymetry import leg_samples

    xy_path = np.array(path)
    xy, leg, frac = leg_samples(xy_path, step_m)
    assert np.bincount(leg, minlength=legs).tolist() == counts
    expected_frac = np.concatenate([np.linspace(0.0, 1.0, c) for c in counts])
    assert np.array_equal(frac, expected_frac)  # bit for bit, as the loop it replaced had them
    a, b = xy_path[leg], xy_path[leg + 1]
    assert np.allclose(xy, a + frac[:, None] * (b - a), rtol=0, atol=1e-9)
    steps = np.hypot(*np.diff(xy, axis=0).T)[np.diff(leg) == 0]
    assert (steps <= step_m + 1e-9).all()


def test_depth_at_builds_its_transformer_and_interpolator_once() -> None:
    from auvmission import bathymetry

    bathy = read_bathymetry(SLOPE)
    xy = np.array([[X0 + 100.0, Y0 + 100.0]])
    bathy.depth_at(xy, "EPSG:32629")
    interpolator = bathy._interpolator
    before = bathymetry._transformer.cache_info()
    for _ in range(3):
        bathy.depth_at(xy, "EPSG:32629")
    after = bathymetry._transformer.cache_info()
    assert bathy._interpolator is interpolator
    assert after.hits == before.hits + 3 and after.misses == before.misses


def test_a_leg_to_a_terrain_altitude_follows_the_seabed_over_a_ridge(tmp_path: Path) -> None:
    """Found by an audit: a leg to a terrain-frame waypoint (the vehicle holds its altitude above
    the seabed with its rangefinder) was taken as straight in depth between its ends, so over a
    ridge it cut into the seabed. On a 600 m line over a seabed 40 m deep with a ridge rising to
    20 m in its middle, the legs are judged: terrain to terrain at 10 m, a transition from 30 m
    depth into the terrain frame (the altitude goes from the 10 m the vehicle has there to the
    one commanded) and the reverse (straight in depth, into the ridge)."""
    from synthetic_seabed import CRS, LINE_X, LINE_Y0, LINE_Y1, bump, write_grid

    from auvmission.bathymetry import clearance_problems, path_depth_samples

    bathy = read_bathymetry(write_grid(tmp_path / "ridge.asc", bump(40.0, 20.0)))
    path = np.array([[LINE_X, LINE_Y0], [LINE_X, LINE_Y1], [LINE_X, LINE_Y0]])
    depths = np.array([30.0, 30.0, 30.0])
    terrain = np.array([10.0, 10.0, 10.0])
    _, leg, seabed, depth = path_depth_samples(path, depths, bathy, CRS, altitudes_m=terrain)
    assert np.isfinite(seabed).all() and seabed.min() == pytest.approx(20.0, abs=1e-3)
    np.testing.assert_allclose(seabed - depth, 10.0, rtol=0, atol=1e-3)  # the commanded altitude
    assert clearance_problems(path, depths, bathy, CRS, altitudes_m=terrain) is None
    # straight in depth, the same legs cut 10 m into the ridge
    clearance, where, _ = clearance_problems(path, depths, bathy, CRS)
    assert clearance == pytest.approx(-10.0, abs=1e-3)
    assert where[1] == pytest.approx(0.5 * (LINE_Y0 + LINE_Y1))
    # from a depth-frame waypoint 30 m deep (10 m above the seabed) to one 15 m above the seabed
    # (25 m deep), and back to the first in depth
    into, depths = np.array([np.nan, 15.0, np.nan]), np.array([30.0, 25.0, 30.0])
    _, leg, seabed, depth = path_depth_samples(path, depths, bathy, CRS, altitudes_m=into)
    frac = np.linspace(0.0, 1.0, int((leg == 0).sum()))
    np.testing.assert_allclose((seabed - depth)[leg == 0], 10.0 + 5.0 * frac, rtol=0, atol=1e-3)
    np.testing.assert_allclose(depth[leg == 1], 25.0 + 5.0 * frac, rtol=0, atol=1e-9)
    clearance, where, _ = clearance_problems(path, depths, bathy, CRS, altitudes_m=into)
    assert clearance == pytest.approx(20.0 - 27.5, abs=1e-3) and where[1] == pytest.approx(path[0, 1] + 300.0)


@pytest.mark.parametrize(
    "crs",
    [
        "+proj=tmerc +lat_0=41.2 +lon_0=-8.76 +a=1e-300 +b=1e-300",
        "+proj=tmerc +lat_0=41.2 +lon_0=-8.76 +k=1e-9",
    ],
    ids=["not-the-earth", "scale-zero"],
)
def test_a_bathymetry_crs_proj_cannot_transform_is_refused_when_read(crs: str) -> None:
    """Found by an audit: a ``bathymetry_crs`` (or ``.prj``) PROJ reads but cannot transform to
    lon/lat reached the last-resort handler (a ProjError) when the plan first sampled the seabed."""
    from auvmission.errors import InputError

    with pytest.raises(InputError, match="unknown or unusable CRS") as refused:
        read_bathymetry(SLOPE, crs=crs)
    assert "environment variable" not in str(refused.value)  # PROJ's advice to switch its check off


@pytest.mark.parametrize("count", [50, 51], ids=["at-the-limit", "one-over"])
def test_a_csv_past_the_soundings_limit_is_refused_before_its_rows_are_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, count: int
) -> None:
    """One sounding over the limit (patched to 50): refused on the raw text, in words that say
    so ("at least"); at the limit, read (a 60 MB CSV took 2.9 GB and 45 s before its count was
    checked)."""
    import auvmission.bathymetry

    monkeypatch.setattr(auvmission.bathymetry, "MAX_SOUNDINGS", 50)
    grid = [(-8.77 + 0.001 * (k % 7), 41.19 + 0.001 * (k // 7)) for k in range(count)]
    rows = ["lon,lat,depth", "# a comment", "", *(f"{lon:.4f},{lat:.4f},30" for lon, lat in grid)]
    path = tmp_path / "soundings.csv"
    path.write_text("\n".join(rows) + "\n")
    if count > 50:
        with pytest.raises(
            InputError, match=r"at least 51 soundings, more than the limit of 50: give the seabed"
        ):
            read_bathymetry(path)
    else:
        assert len(read_bathymetry(path).depth_m) == count


@pytest.mark.parametrize("frame", ["depth", "terrain"])
def test_waypoints_a_shallow_seabed_brings_above_it_than_altitude_m_are_warned_about(
    frame: str, tmp_path: Path
) -> None:
    """Found by an audit: over a seabed shallower than ``altitude_m`` plus the least waypoint
    depth, the waypoints were written at that least depth, nearer the seabed than asked, and
    the plan said nothing."""
    import warnings

    from synthetic_seabed import write_grid

    from auvmission.errors import AuvMissionWarning
    from auvmission.survey import plan_survey

    area = read_area(SAMPLES / "reference" / "area.geojson")
    text = (SAMPLES / "terrain.toml").read_text()
    toml = tmp_path / "shallow.toml"
    frame_line = f'altitude_frame = "{frame}"\n'
    toml.write_text(
        text.replace('"leixoes-slope.asc"', '"shallow.asc"').replace("[survey]\n", f"[survey]\n{frame_line}")
    )
    write_grid(tmp_path / "shallow.asc", lambda x, y: np.full_like(x, 6.0))  # 6 m deep everywhere
    config = load_config(toml)
    message = initial_plan(area, config).altitude_shortfall()
    assert message is not None and "cannot keep altitude_m = 10 m above the seabed" in message
    assert "down to 5.0 m above the seabed" in message  # 6 m seabed, waypoints at 1 m depth
    deep = (SAMPLES / "terrain.toml").read_text().replace("[survey]\n", f"[survey]\n{frame_line}")
    (tmp_path / "deep.toml").write_text(
        deep.replace('"leixoes-slope.asc"', f'"{SAMPLES / "leixoes-slope.asc"}"')
    )
    assert initial_plan(area, load_config(tmp_path / "deep.toml")).altitude_shortfall() is None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plan_survey(area, config, optimize=False, compare=False)
    said = [str(w.message) for w in caught if issubclass(w.category, AuvMissionWarning)]
    assert any("cannot keep altitude_m = 10 m" in m for m in said), said


def test_legs_over_cells_of_no_depth_are_said_where_nothing_can_check_them(tmp_path: Path) -> None:
    """Found by an audit: ten legs crossed a 200 m NODATA hole inside the grid, flown straight in
    depth with nothing checked and nothing said (the waypoints were on the grid). A leg over
    cells of no depth is now a warning of `check`, with the stretch and where; the same leg
    over a grid that knows the seabed is not."""
    from synthetic_seabed import CRS, LINE_X, LINE_Y0, LINE_Y1, MID_Y, line_mission, write_grid

    from auvmission.bathymetry import unknown_seabed
    from auvmission.check import check_mission
    from auvmission.config import MissionConfig
    from auvmission.items import FRAME_GLOBAL_RELATIVE_ALT

    def holed(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.where(np.abs(y - MID_Y) < 50.0, np.nan, 40.0 + 0.0 * x)

    grid = write_grid(tmp_path / "holed.asc", holed)
    path = np.array([[LINE_X, LINE_Y0], [LINE_X, LINE_Y1]])
    found = unknown_seabed(path, np.array([20.0, 20.0]), read_bathymetry(grid), CRS)
    assert found is not None and found.legs == 1 and found.leg == 0
    assert 80.0 <= found.longest_m <= 120.0 and abs(found.xy[1] - MID_Y) < 50.0
    assert unknown_seabed(path, np.array([0.0, 0.0]), read_bathymetry(grid), CRS) is None  # on the surface
    mission = line_mission((FRAME_GLOBAL_RELATIVE_ALT, -20.0), (FRAME_GLOBAL_RELATIVE_ALT, -20.0))
    config = MissionConfig().replace("survey", bathymetry=str(grid))
    [said] = [f for f in check_mission(mission, config, budgets=False) if f.code == "seabed-unknown"]
    assert said.severity == "warning" and said.seq == 3
    assert said.message.startswith("1 submerged leg(s) pass over cells that ")
    assert "the seabed clearance is not checked there" in said.message
    full = write_grid(tmp_path / "full.asc", lambda x, y: 40.0 + 0.0 * x)
    plain = check_mission(mission, MissionConfig().replace("survey", bathymetry=str(full)), budgets=False)
    assert "seabed-unknown" not in {f.code for f in plain}


def test_a_plan_over_a_hole_in_its_grid_says_where_its_clearance_is_not_checked(tmp_path: Path) -> None:
    """The plan's side of the finding above: the reference area over the sample slope with a
    200 m square of NODATA inside it (its waypoints all on the grid)."""
    lines = (SAMPLES / "leixoes-slope.asc").read_text().splitlines()
    header, rows = lines[:6], [row.split() for row in lines[6:]]
    for r in range(40, 60):
        rows[r][40:60] = ["-9999"] * 20
    (tmp_path / "holes.asc").write_text("\n".join(header + [" ".join(row) for row in rows]) + "\n")
    (tmp_path / "holes.prj").write_text((SAMPLES / "leixoes-slope.prj").read_text())
    toml = tmp_path / "holes.toml"
    toml.write_text((SAMPLES / "terrain.toml").read_text().replace('"leixoes-slope.asc"', '"holes.asc"'))
    area = read_area(SAMPLES / "reference" / "area.geojson")
    said = initial_plan(area, load_config(toml)).unknown_seabed()
    assert said is not None and "gives no depth (NODATA, or off the grid), for up to" in said
    whole = (
        (SAMPLES / "terrain.toml")
        .read_text()
        .replace('"leixoes-slope.asc"', f'"{SAMPLES / "leixoes-slope.asc"}"')
    )
    (tmp_path / "whole.toml").write_text(whole)
    assert initial_plan(area, load_config(tmp_path / "whole.toml")).unknown_seabed() is None
