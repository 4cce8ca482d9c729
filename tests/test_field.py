"""What a field team gets from ``plan``: the geofence and rally point, the KML, and a mission that
passes ``auvmission check``; the fence uploads as its own mission type and downloads back."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import shapely
from click.testing import CliRunner
from mavlink_peers import ArduLikeVehicle, free_port
from shapely.geometry import Polygon

from auvmission.area import read_area
from auvmission.fence import MAX_FENCE_VERTICES, fence_polygon_xy
from auvmission.formats import read_mission
from auvmission.items import FENCE_POLYGON_VERTEX_INCLUSION, RALLY_POINT
from auvmission.projection import Projection
from cli.main import main

SAMPLES = Path(__file__).resolve().parent.parent / "samples"
REFERENCE = SAMPLES / "reference"
KML = "{http://www.opengis.net/kml/2.2}"


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


@pytest.fixture(scope="module")
def reference_plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("plan") / "ref"
    result = run(
        "plan", str(REFERENCE / "area.geojson"), "--config", str(REFERENCE / "mission.toml"),
        "-o", str(out), "--no-optimize", "--json",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    return out


def test_the_plan_holds_an_inclusion_fence_around_the_area_and_a_rally_point_at_home(
    reference_plan: Path,
) -> None:
    doc = json.loads((reference_plan / "mission.plan").read_text())
    fence = doc["geoFence"]
    assert fence["version"] == 2 and fence["circles"] == []
    (polygon,) = fence["polygons"]
    assert polygon["inclusion"] is True and polygon["version"] == 1
    assert 3 <= len(polygon["polygon"]) <= MAX_FENCE_VERTICES
    # in the plane: it holds the area grown by 0.9 margin and stays within the area grown by 2
    area = read_area(REFERENCE / "area.geojson")
    projection = Projection.for_area(area)
    lat, lon = np.array(polygon["polygon"]).T
    x, y = projection.to_xy(lon, lat)
    ring = Polygon(np.column_stack([x, y]))
    area_xy = projection.project(area)
    assert ring.is_valid and ring.contains(shapely.buffer(area_xy, 45.0))
    assert shapely.buffer(area_xy, 100.0).contains(ring)
    home = read_mission(reference_plan / "mission.waypoints").home
    (rally,) = doc["rallyPoints"]["points"]  # the .waypoints keeps 10 decimals
    assert rally == pytest.approx([home.lat_deg, home.lon_deg, 0.0], abs=1e-9)
    mission = read_mission(reference_plan / "mission.plan")
    assert {it.command for it in mission.fence} == {FENCE_POLYGON_VERTEX_INCLUSION}
    assert [it.command for it in mission.rally] == [RALLY_POINT]
    assert read_mission(reference_plan / "mission.waypoints").fence == ()  # one type a WPL file
    assert len(read_mission(reference_plan / "mission.geojson").fence) == len(mission.fence)


def test_a_zero_margin_writes_no_fence(tmp_path: Path) -> None:
    config = tmp_path / "m.toml"
    config.write_text(
        (REFERENCE / "mission.toml").read_text().replace("[vehicle]", "fence_margin_m = 0.0\n\n[vehicle]")
    )
    out = tmp_path / "out"
    assert (
        run(
            "plan", str(REFERENCE / "area.geojson"), "--config", str(config), "-o", str(out), "--no-optimize"
        ).exit_code
        == 0
    )
    assert json.loads((out / "mission.plan").read_text())["geoFence"]["polygons"] == []


@pytest.mark.parametrize("margin", [5.0, 50.0, 400.0])
@pytest.mark.parametrize("sample", ["bay-island.geojson", "punta-del-este.csv", "iroise-large.wkt"])
def test_the_fence_holds_any_area_with_a_bounded_vertex_count(sample: str, margin: float) -> None:
    area = read_area(SAMPLES / sample)
    area_xy = Projection.for_area(area).project(area)
    fence = fence_polygon_xy(area_xy, margin)
    assert fence.is_valid and len(fence.exterior.coords) - 1 <= MAX_FENCE_VERTICES
    assert fence.contains(shapely.buffer(area_xy, 0.9 * margin))


def test_the_kml_holds_every_waypoint_of_the_written_mission(reference_plan: Path) -> None:
    root = ET.fromstring((reference_plan / "mission.kml").read_text())
    folders = {f.findtext(f"{KML}name"): f for f in root.iter(f"{KML}Folder")}
    assert set(folders) == {"Area", "Track", "Surfacings", "Waypoints"}
    mission = read_mission(reference_plan / "mission.waypoints")
    positional = [it for seq, it in enumerate(mission.all_items) if seq == 0 or it.has_position]
    marks = folders["Waypoints"].findall(f"{KML}Placemark")
    assert len(marks) == len(positional)
    for mark, item in zip(marks, positional, strict=True):
        lon, lat = (float(v) for v in mark.findtext(f"{KML}Point/{KML}coordinates").split(",")[:2])
        assert (lat, lon) == pytest.approx((item.lat_deg, item.lon_deg), abs=1e-9)
    report = json.loads((reference_plan / "report.json").read_text())
    assert len(folders["Surfacings"].findall(f"{KML}Placemark")) == report["fixes"]


def test_check_passes_what_plan_writes(reference_plan: Path) -> None:
    report = json.loads((reference_plan / "report.json").read_text())
    assert report["check"]["errors"] == 0
    for name in ("mission.waypoints", "mission.plan"):
        result = run(
            "check", str(reference_plan / name), "--config", str(REFERENCE / "mission.toml"), "--json"
        )
        assert result.exit_code == 0, result.output
        assert json.loads(result.stdout)["errors"] == 0
        # its waypoints' param2 is the vehicle's own radius: nothing for ArduSub to ignore
        codes = {f["code"] for f in json.loads(result.stdout)["findings"]}
        assert "acceptance-radius" not in codes, codes


def test_check_names_the_item_and_exits_1_on_an_error(tmp_path: Path) -> None:
    mission = tmp_path / "bad.waypoints"
    mission.write_text(
        "QGC WPL 110\n"
        "0\t1\t0\t16\t0\t0\t0\t0\t41.2\t-8.76\t0\t1\n"
        "1\t0\t3\t16\t0\t0\t0\t0\t41.201\t-8.76\t5\t1\n"  # above the surface, relative to home
        "2\t0\t3\t82\t0\t0\t0\t0\t41.202\t-8.76\t-10\t1\n"  # a spline: ArduSub skips it
    )
    result = CliRunner().invoke(main, ["check", str(mission)])
    assert result.exit_code == 1
    assert "item 1: NAV_WAYPOINT at altitude 5 m above home" in result.stdout
    assert "item 2: ArduSub skips NAV_SPLINE_WAYPOINT" in result.stdout
    assert result.stderr.strip().startswith("Error: the ardusub vehicle will not fly")
    generic = CliRunner().invoke(main, ["check", str(mission), "--vehicle", "generic", "--json"])
    assert generic.exit_code == 0 and json.loads(generic.stdout)["errors"] == 0


def test_checks_last_line_does_not_blame_the_vehicle_for_a_mission_it_could_not_fly(tmp_path: Path) -> None:
    """Found by an audit: a terrain-frame waypoint without the bathymetry (not modelled, the only
    error) ended in "the ardusub vehicle will not fly it as written"; the vehicle would."""
    mission = tmp_path / "terrain.waypoints"
    mission.write_text(
        "QGC WPL 110\n"
        "0\t1\t0\t16\t0\t0\t0\t0\t41.2\t-8.76\t0\t1\n"
        "1\t0\t3\t16\t0\t0\t0\t0\t41.201\t-8.76\t-10\t1\n"
        "2\t0\t10\t16\t0\t0\t0\t0\t41.202\t-8.76\t5\t1\n"  # 5 m above the seabed
    )
    result = CliRunner().invoke(main, ["check", str(mission)])
    assert result.exit_code == 1
    last = result.stderr.strip().splitlines()[-1]
    assert "could not be flown here, so its flight was not checked" in last, result.output
    assert "will not fly" not in last


@pytest.mark.parametrize("spline", [False, True], ids=["records-nothing", "and-will-not-fly"])
def test_checks_last_line_says_a_mission_that_flies_but_never_logs_records_nothing(
    tmp_path: Path, spline: bool
) -> None:
    """A ``no-logging`` error is a survey that records nothing, not a mission the vehicle refuses:
    the last line says which of the two (or both) the errors are."""
    mission = tmp_path / "silent.waypoints"
    mission.write_text(
        "QGC WPL 110\n"
        "0\t1\t0\t16\t0\t0\t0\t0\t41.2\t-8.76\t0\t1\n"
        "1\t0\t3\t16\t0\t0\t0\t0\t41.2\t-8.76\t-10\t1\n"
        f"2\t0\t3\t{82 if spline else 16}\t0\t0\t0\t0\t41.202\t-8.76\t-10\t1\n"
        "3\t0\t3\t21\t0\t0\t0\t0\t41.202\t-8.76\t0\t1\n"
    )
    config = tmp_path / "logged.toml"
    config.write_text('[payload]\nsonar_control = "relay"\n[optimizer]\nsonar_legs = "logged"\n')
    result = CliRunner().invoke(main, ["check", str(mission), "--config", str(config)])
    assert result.exit_code == 1
    assert "no DO_SET_RELAY switches the sonar on" in result.stdout
    last = result.stderr.strip()
    assert last.endswith(f"its sonar would record nothing: {2 if spline else 1} error(s)"), last
    assert ("will not fly" in last) is spline, last


def test_plan_refuses_a_mission_the_vehicle_would_not_fly(tmp_path: Path) -> None:
    """A depth past the vehicle's rating is one of plan's own errors: nothing is written."""
    config = tmp_path / "m.toml"
    config.write_text(
        (REFERENCE / "mission.toml").read_text().replace("[vehicle]", "[vehicle]\nmax_depth_m = 15.0")
    )
    out = tmp_path / "out"
    result = CliRunner().invoke(
        main,
        ["plan", str(REFERENCE / "area.geojson"), "--config", str(config), "-o", str(out), "--no-optimize"],
    )
    assert result.exit_code == 1
    assert "beyond the vehicle's 15 m (max_depth_m)" in result.stderr and "nothing written" in result.stderr
    assert not out.exists()


def test_the_planned_fence_uploads_as_mission_type_fence_and_downloads_back(
    reference_plan: Path, tmp_path: Path
) -> None:
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    url = f"udpout:127.0.0.1:{port}"
    try:
        up = CliRunner().invoke(
            main, ["upload", str(reference_plan / "mission.plan"), "--connect", url, "--verify", "--json"]
        )
        assert up.exit_code == 0, up.output
        planned = read_mission(reference_plan / "mission.plan")
        summary = json.loads(up.stdout)
        assert summary["verified"] and summary["by_type"]["fence"] == len(planned.fence)
        assert [m.command for m in vehicle.stores[1]] == [FENCE_POLYGON_VERTEX_INCLUSION] * len(planned.fence)
        out = tmp_path / "fence.plan"
        down = CliRunner().invoke(
            main, ["download", "--connect", url, "-o", str(out), "--only", "fence", "--only", "rally"]
        )
        assert down.exit_code == 0, down.output
        back = read_mission(out)
        assert [(f.command, f.params[0]) for f in back.fence] == [
            (f.command, f.params[0]) for f in planned.fence
        ]
        assert np.allclose(
            [(f.lat_deg, f.lon_deg) for f in back.fence],
            [(f.lat_deg, f.lon_deg) for f in planned.fence],
            atol=1e-7,
        )
        assert len(back.rally) == 1
    finally:
        vehicle.stop()


SAMPLE_PLANS = [
    pytest.param("reference/area.geojson", "reference/mission.toml", id="reference"),
    pytest.param("reference/area.geojson", "terrain.toml", id="terrain"),
    # the default mission file (with coarser map cells: the items do not depend on them, and the
    # default cells take a minute of correlated maps over these areas)
    pytest.param("bay-island.geojson", None, id="bay-island"),
    pytest.param("punta-del-este.csv", None, id="punta-del-este"),
    pytest.param("long-lines/area.geojson", "long-lines/mission.toml", id="long-lines"),
]


@pytest.mark.parametrize(("area", "config"), SAMPLE_PLANS)
def test_every_sample_plans_and_passes_check(area: str, config: str | None, tmp_path: Path) -> None:
    """The check agrees with the plan: no vehicle-rule error, and a budget error only where the
    plan itself says the mission exceeds the vehicle's budget."""
    out = tmp_path / "out"
    if config is None:
        coarse = tmp_path / "coarse.toml"
        coarse.write_text("[optimizer]\ncell_m = [25.0, 5.0]\n")
    extra = ["--config", str(SAMPLES / config if config else coarse)]
    planned = run(
        "plan", str(SAMPLES / area), *extra, "-o", str(out), "--no-optimize", "--json", "--workers", "1"
    )
    assert planned.exit_code == 0, planned.output
    summary = json.loads(planned.stdout)
    if "campaign_s" in summary:  # more than one sortie holds: each sortie's files, each within budget
        folders = [out / row["sortie"] for v in summary["vehicles"] for row in v["sorties"]]
    else:
        folders = [out]
    for folder in folders:
        report = json.loads((folder / "report.json").read_text())
        assert report["check"]["errors"] == 0
        for name in ("mission.waypoints", "mission.plan"):
            checked = CliRunner().invoke(main, ["check", str(folder / name), *extra, "--json"])
            found = json.loads(checked.stdout)["findings"]
            errors = {f["code"] for f in found if f["severity"] == "error"}
            budget = {"endurance", "battery", "too-many-items"}
            assert errors <= budget, found
            assert bool(errors) == (not report["feasibility"]["feasible"]), (errors, report["feasibility"])
            assert checked.exit_code == (1 if errors else 0)


@pytest.mark.slow
def test_the_campaign_sample_plans_into_sorties_that_each_pass_check(tmp_path: Path) -> None:
    """samples/iroise-large.wkt with its mission file (three vehicles from Le Conquet) is a campaign;
    every sortie's files pass `check` with the mission file (no error: each within the item limit,
    the depth rating and the budgets). Without the optimizer and at coarser map cells (the items do
    not depend on them), to keep it a few minutes."""
    config = tmp_path / "large.toml"
    config.write_text(
        (SAMPLES / "large.toml").read_text().replace("cell_m = [25.0, 2.0]", "cell_m = [50.0, 5.0]")
    )
    out = tmp_path / "out"
    planned = run(
        "plan", str(SAMPLES / "iroise-large.wkt"), "--config", str(config), "-o", str(out), "--no-optimize",
        "--json",
    )  # fmt: skip
    assert planned.exit_code == 0, planned.output
    summary = json.loads(planned.stdout)
    assert summary["sorties"] > 3 and len(summary["vehicles"]) == 3
    rows = [row for v in summary["vehicles"] for row in v["sorties"]]
    for row in rows:
        assert row["items"] <= 700
        assert row["duration_s"] <= 0.8 * 172_800.0 and row["energy_wh"] <= 0.8 * 20_000.0
        for name in ("mission.waypoints", "mission.plan"):
            args = ["check", str(out / row["sortie"] / name), "--config", str(config), "--json"]
            checked = CliRunner().invoke(main, args)
            assert checked.exit_code == 0, checked.output
            assert json.loads(checked.stdout)["errors"] == 0


def test_a_survey_depth_past_the_vehicles_rating_is_refused_before_any_planning(
    tmp_path: Path, monkeypatch
) -> None:
    """Found by an audit: depth_m = 150 with max_depth_m = 100 was refused only after a whole
    campaign had been planned, naming a sortie the operator never asked for."""
    import auvmission.campaign

    def no_planning(*args, **kwargs):
        raise AssertionError("planned before the depth was checked")

    monkeypatch.setattr(auvmission.campaign, "initial_plan", no_planning)
    config = tmp_path / "m.toml"
    config.write_text("[survey]\ndepth_m = 150.0\n")
    out = tmp_path / "out"
    result = CliRunner().invoke(
        main, ["plan", str(REFERENCE / "area.geojson"), "--config", str(config), "-o", str(out)]
    )
    assert result.exit_code == 1 and not out.exists()
    assert result.stderr.startswith(
        "Error: [survey] depth_m = 150 is beyond the vehicle's 100 m (max_depth_m)"
    )


def test_run_outs_longer_than_a_sortie_are_refused_naming_the_key(tmp_path: Path) -> None:
    """Found by an audit: run_out_m = 10000 planned 127 blocks, then named an internal block."""
    config = tmp_path / "m.toml"
    config.write_text("[survey]\nrun_out_m = 10000.0\n")
    out = tmp_path / "out"
    result = CliRunner().invoke(
        main,
        ["plan", str(REFERENCE / "area.geojson"), "--config", str(config), "-o", str(out), "--no-optimize"],
    )
    assert result.exit_code == 1 and not out.exists()
    assert result.stderr.startswith("Error: [survey] run_out_m = 10000: the two run-outs of one line take")
