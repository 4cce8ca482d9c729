from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from cli.main import main


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_plan_reference_no_optimize(reference_area: Path, reference_config: Path, tmp_path: Path) -> None:
    out = tmp_path / "ref"
    result = run(
        "plan",
        str(reference_area),
        "--config",
        str(reference_config),
        "-o",
        str(out),
        "--no-optimize",
        "--json",
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["transects"] == 10
    # nothing was searched: the warning does not speak of the best plan found
    assert "Warning: the plan (not optimized: --no-optimize) falls short" in result.stderr
    assert report["line_spacings_m"] == pytest.approx([45.0] * 9, abs=1e-4)
    assert report["crs"] == "EPSG:32629"
    assert sorted(p.name for p in out.iterdir() if p.suffix != ".png") == [
        "mission.geojson",
        "mission.kml",
        "mission.plan",
        "mission.waypoints",
        "report.json",
    ]
    assert json.loads((out / "report.json").read_text())["transects"] == 10
    assert (out / "certainty.png").stat().st_size > 0 and (out / "sigma.png").stat().st_size > 0
    for block in ("initial", "certainty"):
        assert set(report[block]) >= {
            "observations",
            "cells",
            "mean",
            "min_ratio",
            "uncovered_ratio",
            "subareas",
        }
        assert 0.0 <= report[block]["min_ratio"] <= 1.0
    assert report["certainty"]["mean"] > report["initial"]["mean"]
    assert len(report["surfacings"]) == 4
    # the error along the track, which the maps leave out, is said where nothing covers it
    along = report["along_track"]
    assert along["covered"] is False and along["run_out_m"] == 0.0 and along["inner_surfacings"] == 0
    assert 8.0 < along["line_end_sigma_m"] <= 9.0 and along["run_out_needed_m"] > 22.0
    assert f"at least {math.ceil(along['run_out_needed_m'] * 10) / 10:.1f} m does" in result.stderr
    assert "Note: the maps leave out the navigation error along the lines" in result.stderr


def test_evaluate_reproduces_the_reference_figures(
    reference_area: Path, reference_config: Path, tmp_path: Path
) -> None:
    """shared/scenarios/reference/README.md: the figures an independent model gives."""
    cfg = tmp_path / "m.toml"
    text = reference_config.read_text().replace("max_sigma_m = 9.0", "max_sigma_m = 1000.0")
    cfg.write_text(text.replace("cell_m = [5.0, 1.0]", "cell_m = [25.0, 1.0]"))
    out = tmp_path / "m"
    assert (
        run("plan", str(reference_area), "--config", str(cfg), "-o", str(out), "--no-optimize").exit_code == 0
    )
    figures = {}
    for obs in ("independent", "correlated"):
        result = run(
            "evaluate",
            str(out / "mission.waypoints"),
            "--area",
            str(reference_area),
            "--config",
            str(cfg),
            "--observations",
            obs,
            "--json",
            "-o",
            str(tmp_path / obs),
        )
        assert result.exit_code == 0, result.output
        figures[obs] = json.loads(result.stdout)
        assert (tmp_path / obs / "certainty.asc").exists()
        assert (tmp_path / obs / "certainty.prj").exists()
    assert figures["independent"]["mean"] == pytest.approx(0.892, abs=0.003)
    assert figures["independent"]["min_ratio"] == pytest.approx(0.88, abs=0.01)
    assert figures["correlated"]["mean"] == pytest.approx(0.985, abs=0.003)
    assert figures["correlated"]["min_ratio"] == pytest.approx(0.25, abs=0.01)
    # 44.12 m spacing, 5 m edges, fixes before transects 3, 5, 7, 9 (the greedy plan)
    cfg.write_text(
        reference_config.read_text()
        .replace("spacing_m = 45.0 ", "spacing_m = 44.12")
        .replace("edge_offset_m = 1.04", "edge_offset_m = 5.0")
        .replace("cell_m = [5.0, 1.0]", "cell_m = [25.0, 1.0]")
    )
    result = run("plan", str(reference_area), "--config", str(cfg), "-o", str(out), "--no-optimize", "--json")
    assert len(json.loads(result.stdout)["surfacings"]) == 4
    for obs, mean, ratio in (("independent", 0.9987, 0.16), ("correlated", 0.9993, 0.09)):
        result = run(
            "evaluate",
            str(out / "mission.plan"),
            "--area",
            str(reference_area),
            "--config",
            str(cfg),
            "--observations",
            obs,
            "--json",
        )
        got = json.loads(result.stdout)
        assert got["mean"] == pytest.approx(mean, abs=0.003)
        assert got["min_ratio"] == pytest.approx(ratio, abs=0.02)
        assert sum(r["min_ratio"] for r in got["subareas"]) == pytest.approx(got["min_ratio"])


def test_evaluate_bad_mission_exit_1(reference_area: Path, tmp_path: Path) -> None:
    bad = tmp_path / "x.waypoints"
    bad.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t41.2\t-8.7\t0\t1\n")
    result = CliRunner().invoke(main, ["evaluate", str(bad), "--area", str(reference_area)])
    assert result.exit_code == 1 and "Error:" in result.stderr


COARSE = "[optimizer]\ncell_m = [25.0, 5.0]\n[navigation]\ndrift_sigma_mps = 0.002\n"


def test_evaluate_says_what_its_timeline_could_not_fly(
    reference_area: Path, reference_config: Path, tmp_path: Path
) -> None:
    """Found by an audit: replay and info said an item the timeline flies otherwise than written
    (a NAV_SPLINE_WAYPOINT ArduSub skips); evaluate, whose map it changes, said nothing."""
    plan = Path(__file__).resolve().parent.parent / "samples" / "reference-plan"
    lines = (plan / "mission.waypoints").read_text().splitlines()
    fields = lines[5].split("\t")
    assert fields[3] == "16"
    fields[3] = "82"  # NAV_SPLINE_WAYPOINT
    lines[5] = "\t".join(fields)
    mission = tmp_path / "m.waypoints"
    mission.write_text("\n".join(lines) + "\n")
    cfg = tmp_path / "m.toml"
    cfg.write_text(reference_config.read_text().replace("cell_m = [5.0, 1.0]", "cell_m = [25.0, 5.0]"))
    result = run("evaluate", str(mission), "--area", str(reference_area), "--config", str(cfg))
    assert result.exit_code == 0, result.output
    said = "Warning: item 4: NAV_SPLINE_WAYPOINT (skipped: ArduSub does not fly it as written)"
    assert said in result.stderr


def test_plan_defaults_write_to_area_stem(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    area = Path(__file__).resolve().parent.parent / "samples" / "punta-del-este.csv"
    (tmp_path / "coarse.toml").write_text(COARSE)
    result = run("plan", str(area), "--no-optimize", "--config", "coarse.toml", "--workers", "1")
    assert result.exit_code == 0, result.output
    # with the default vehicle (4 h, 600 Wh, 20 % reserve) this area takes two sorties
    folder = tmp_path / "punta-del-este-mission"
    assert (folder / "campaign.json").exists() and (folder / "sortie-01" / "mission.waypoints").exists()


def test_info_and_convert(reference_area: Path, tmp_path: Path) -> None:
    out = tmp_path / "m"
    (tmp_path / "coarse.toml").write_text(COARSE)
    assert (
        run(
            "plan",
            str(reference_area),
            "-o",
            str(out),
            "--no-optimize",
            "--config",
            str(tmp_path / "coarse.toml"),
        ).exit_code
        == 0
    )
    result = run("info", str(out / "mission.waypoints"), "--json")
    assert result.exit_code == 0
    assert json.loads(result.stdout)["items"] > 10
    # without --config, the text says whose vehicle its time and energy are (found by an audit)
    text = run("info", str(out / "mission.waypoints"))
    assert text.exit_code == 0 and "the default vehicle's speeds, powers and surface wait" in text.stdout
    given = run("info", str(out / "mission.waypoints"), "--config", str(tmp_path / "coarse.toml"))
    assert given.exit_code == 0 and "default vehicle" not in given.stdout
    converted = tmp_path / "c.plan"
    assert run("convert", str(out / "mission.waypoints"), str(converted)).exit_code == 0
    back = tmp_path / "back.waypoints"
    assert run("convert", str(converted), str(back)).exit_code == 0
    assert back.read_text() == (out / "mission.waypoints").read_text()
    # --speed has no place in a .waypoints file: refused, not ignored (found by an audit)
    ignored = tmp_path / "speed.waypoints"
    refused = run("convert", str(converted), str(ignored), "--speed", "0.7")
    assert refused.exit_code == 1 and "--speed sets a .plan's cruise speed" in refused.stderr
    assert not ignored.exists()


GOOD = [[-8.76, 41.20], [-8.75, 41.20], [-8.75, 41.21], [-8.76, 41.21], [-8.76, 41.20]]


def _geojson(coords, holes=()):
    return json.dumps({"type": "Polygon", "coordinates": [coords, *holes]})


BAD_AREAS = {
    "unreadable": ("area.geojson", "{not json", "not valid JSON"),
    "two-vertices": ("area.geojson", _geojson([[-8.76, 41.2], [-8.75, 41.2], [-8.76, 41.2]]), "at least 3"),
    "self-intersection": (
        "area.geojson",
        _geojson([[-8.76, 41.20], [-8.75, 41.21], [-8.75, 41.20], [-8.76, 41.21], [-8.76, 41.20]]),
        "intersects itself",
    ),
    "latitude": (
        "area.geojson",
        _geojson([[41.2, -98.76], [41.2, -98.75], [41.21, -98.75], [41.2, -98.76]]),
        "latitude -98.76",
    ),
    "swapped": ("area.csv", "-98.76,41.20\n-98.75,41.20\n-98.75,41.21\n", "swapped"),
    "polar": (
        "area.geojson",
        _geojson([[10, 85.99], [10.06, 85.99], [10.06, 85.994], [10, 85.99]]),
        "outside UTM",
    ),
    "too-small": (
        "area.geojson",
        _geojson([[-8.76, 41.2], [-8.75999, 41.2], [-8.75999, 41.20001], [-8.76, 41.20001], [-8.76, 41.2]]),
        "too small",
    ),
    "missing": (None, None, "cannot read area file"),
    "kml-garbage": ("area.kml", "<kml><Polygon>", "not valid KML"),
    "wkt-line": ("area.wkt", "LINESTRING (0 0, 1 1)", "not a POLYGON"),
    "suffix": ("area.shp", "x", "unknown type"),
}


@pytest.mark.parametrize("case", sorted(BAD_AREAS), ids=str)
def test_bad_areas_exit_1_and_write_nothing(case: str, tmp_path: Path) -> None:
    name, text, message = BAD_AREAS[case]
    path = tmp_path / (name or "absent.geojson")
    if text is not None:
        path.write_text(text)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["plan", str(path), "-o", str(out), "--no-optimize"])
    assert result.exit_code == 1
    assert "Error:" in result.stderr and message in result.stderr
    assert "Traceback" not in result.output
    assert len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


BAD_CONFIGS = {
    "unknown-key": ("[survey]\nspacing = 3\n", "unknown key [survey] spacing"),
    "unknown-section": ("[boat]\n", "unknown section [boat]"),
    "negative": ("[vehicle]\nspeed_mps = -1\n", "[vehicle] speed_mps"),
    "type": ('[sensor]\nmax_range_m = "far"\n', "[sensor] max_range_m must be a number"),
    "choice": ('[requirements]\nobservations = "guess"\n', "correlated, independent"),
    "toml": ("[survey\n", "not valid TOML"),
    "certainty": ("[requirements]\ncertainty = 1.5\n", "certainty"),
}


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS), ids=str)
def test_bad_configs_exit_1(case: str, reference_area: Path, tmp_path: Path) -> None:
    text, message = BAD_CONFIGS[case]
    cfg = tmp_path / "m.toml"
    cfg.write_text(text)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["plan", str(reference_area), "--config", str(cfg), "-o", str(out)])
    assert result.exit_code == 1
    assert message in result.stderr
    assert not out.exists()


def test_antimeridian_area_warns_and_plans(tmp_path: Path) -> None:
    area = tmp_path / "a.geojson"
    area.write_text(
        _geojson([[179.997, -16.0], [180.0, -16.0], [180.0, -15.997], [179.997, -15.997], [179.997, -16.0]])
    )
    (tmp_path / "coarse.toml").write_text(COARSE)
    result = run(
        "plan",
        str(area),
        "-o",
        str(tmp_path / "o"),
        "--no-optimize",
        "--json",
        "--config",
        str(tmp_path / "coarse.toml"),
    )
    assert result.exit_code == 0, result.output
    assert "several UTM zones" in result.stderr
    json.loads(result.stdout)


def test_a_command_line_of_the_wrong_shape_is_a_usage_error_exit_2() -> None:
    for args in (["plan"], ["info"], ["plan", "area.geojson", "--bogus"], ["evaluate", "m.waypoints"]):
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 2, args
        assert result.stderr.startswith("Usage: ") and result.stderr.splitlines()[-1].startswith("Error: ")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["upload", "{mission}", "--wait", "abc"], "Invalid value for '--wait': 'abc' is not a valid float"),
        (["upload", "{mission}", "--target-system", "999"], "Invalid value for '--target-system': 999"),
        (["download", "-o", "{tmp}/d.waypoints", "--baud", "x"], "Invalid value for '--baud'"),
        (["plan", "{tmp}", "-o", "{tmp}/out"], "Invalid value for 'AREA': {tmp} is a folder, not a file"),
        (["plan", "{area}", "--config", "{tmp}", "-o", "{tmp}/out"], "Invalid value for '--config'"),
        (["plan", "{area}", "--scheduler", "foo", "-o", "{tmp}/out"], "'foo' is not a Dask scheduler"),
        (
            ["plan", "{area}", "--scheduler", "tcp://127.0.0.1:99999", "-o", "{tmp}/out"],
            "port 99999: a port is 1",
        ),
        (
            ["plan", "{area}", "--scheduler", "tcp://127.0.0.1:8786", "--workers", "2", "-o", "{tmp}/out"],
            "with --scheduler the cluster's workers plan them",
        ),
        # found by an audit: a name past the file system's limit ended in a traceback
        (["convert", "{mission}", "{tmp}/" + "b" * 300 + ".plan"], "is too long: a name of 305 bytes in it"),
        (["info", "b" * 300 + ".waypoints"], "is too long: a name of 310 bytes in it (at most 255)"),
        (["convert", "{mission}", "a/" * 2100 + "x.plan"], "is too long: a path of 4,206 bytes"),
        (["evaluate", "{tmp}", "--area", "{area}"], "is a folder without a campaign.json"),
        (["upload", "{tmp}", "--connect", "udpout:127.0.0.1:9"], "is a folder, not a mission file"),
        (["evaluate", "{mission}", "--area", "{area}", "--samples", "0"], "Invalid value for '--samples'"),
        (["replay", "{mission}", "--area", "{area}", "--runs", "x"], "Invalid value for '--runs'"),
    ],
)
def test_a_wrong_value_is_bad_input_one_line_exit_1(
    tmp_path: Path, reference_area: Path, args: list[str], message: str
) -> None:
    """A value of the wrong type, out of range, or a folder where a file belongs is bad input, not
    usage: one ``Error:`` line, exit 1, nothing written (README, Command line)."""
    mission = tmp_path / "m.waypoints"
    mission.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t43.0\t5.0\t0\t1\n")
    names = {"mission": str(mission), "tmp": str(tmp_path), "area": str(reference_area)}
    result = CliRunner().invoke(main, [a.format(**names) for a in args])
    assert result.exit_code == 1, result.stderr
    assert result.stderr.splitlines() == [result.stderr.strip()], result.stderr
    assert result.stderr.startswith("Error: ") and message.format(**names) in result.stderr
    assert not (tmp_path / "out").exists() and not (tmp_path / "d.waypoints").exists()


def test_python_dash_m(reference_area: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "auvmission", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "plan" in proc.stdout


def test_library_never_imports_click() -> None:
    code = (
        "import sys, auvmission.survey, auvmission.formats, auvmission.certainty; "
        "print('click' in sys.modules)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "False"


def test_evaluate_refuses_zero_samples(reference_area: Path) -> None:
    result = CliRunner().invoke(
        main, ["evaluate", "x.waypoints", "--area", str(reference_area), "--samples", "0"]
    )
    assert result.exit_code == 1 and "Invalid value for '--samples'" in result.stderr


# --- mission files read right (issue 10) ------------------------------------------------------


def _plan_file(path: Path, items: list, *, home: list, fence: dict | None = None, rally: dict | None = None):
    path.write_text(
        json.dumps(
            {
                "fileType": "Plan",
                "geoFence": fence or {"circles": [], "polygons": [], "version": 2},
                "groundStation": "QGroundControl",
                "mission": {
                    "cruiseSpeed": 1.0,
                    "firmwareType": 3,
                    "hoverSpeed": 1.0,
                    "items": items,
                    "plannedHomePosition": home,
                    "vehicleType": 12,
                    "version": 2,
                },
                "rallyPoints": rally or {"points": [], "version": 2},
                "version": 1,
            }
        )
    )
    return path


def _wp(lat: float, lon: float, alt: float, frame: int, jump_id: int) -> dict:
    return {"autoContinue": True, "command": 16, "doJumpId": jump_id, "frame": frame,
            "params": [0, 0, 0, None, lat, lon, alt], "type": "SimpleItem"}  # fmt: skip


def test_frame_0_depths_are_below_home_altitude(tmp_path: Path) -> None:
    """A lake dive as QGC's ArduSub plans write it: home at 584 m AMSL, waypoints at 569 m."""
    items = [
        _wp(47.3980, 8.5460, 569.0, 0, 1),
        _wp(47.3990, 8.5460, 569.0, 0, 2),
        _wp(47.3990, 8.5470, 574.0, 0, 3),
    ]
    path = _plan_file(tmp_path / "lake.plan", items, home=[47.3977, 8.5456, 584.0])
    generic = tmp_path / "generic.toml"
    generic.write_text('[vehicle]\nprofile = "generic"\n')
    result = run("info", str(path), "--config", str(generic), "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["depth_m"] == {"min": 10.0, "max": 15.0}
    # ArduSub refuses a location above sea level (bad alt frame, as check says) and skips it
    ardusub = run("info", str(path), "--json")
    assert ardusub.exit_code == 1 and "ArduSub skips every item that would move it" in ardusub.stderr


def _slope_grid(path: Path) -> None:
    """Seabed depth 30 m at latitude 41.19 growing 1 m per 0.001 degree north (lon/lat grid)."""
    rows = [" ".join(f"{30 + 1000 * (0.002 * r):.3f}" for _ in range(11)) for r in range(10, -1, -1)]
    path.write_text(
        "ncols 11\nnrows 11\nxllcenter -8.71\nyllcenter 41.19\ncellsize 0.002\n" + "\n".join(rows) + "\n"
    )


def test_frame_10_depths_come_from_the_bathymetry(tmp_path: Path) -> None:
    path = _plan_file(
        tmp_path / "terrain.plan",
        [_wp(41.200, -8.70, 5.0, 10, 1), _wp(41.205, -8.70, 5.0, 10, 2)],
        home=[41.199, -8.70, 0.0],
    )
    _slope_grid(tmp_path / "seabed.asc")
    (tmp_path / "m.toml").write_text('[survey]\nbathymetry = "seabed.asc"\n')
    result = run("info", str(path), "--config", str(tmp_path / "m.toml"), "--json")
    assert result.exit_code == 0, result.output
    depth = json.loads(result.stdout)["depth_m"]
    assert depth["min"] == pytest.approx(35.0, abs=1e-6) and depth["max"] == pytest.approx(40.0, abs=1e-6)
    refused = CliRunner().invoke(main, ["info", str(path)])
    assert refused.exit_code == 1
    assert "frame 10, an altitude above the seabed: its depth needs the seabed" in refused.output
    assert len(refused.output.strip().splitlines()) == 1


def _porto_legs(home_lat: float, home_lon: float, path: Path) -> Path:
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{home_lat}\t{home_lon}\t0\t1"]
    for k, (lat, lon) in enumerate([(41.200, -8.70), (41.204, -8.70), (41.204, -8.699)], start=1):
        lines.append(f"{k}\t0\t3\t16\t0\t0\t0\t0\t{lat}\t{lon}\t-10\t1")
    path.write_text("\n".join(lines) + "\n")
    return path


def _legs_m() -> float:
    """The two legs' geodesic length less the 2 m acceptance radius at each waypoint."""
    from pyproj import Geod

    geod = Geod(ellps="WGS84")
    first = geod.inv(-8.70, 41.200, -8.70, 41.204)[2]
    second = geod.inv(-8.70, 41.204, -8.699, 41.204)[2]
    return first + second - 2 * 2.0


def test_home_0_0_is_not_a_position(tmp_path: Path) -> None:
    result = run("info", str(_porto_legs(0.0, 0.0, tmp_path / "m.waypoints")), "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["home"]["set"] is False
    assert summary["length_m"] == pytest.approx(_legs_m(), abs=0.5)  # the legs alone


def test_a_far_home_is_used_for_nothing_but_home(tmp_path: Path) -> None:
    path = _porto_legs(33.810313, -118.393867, tmp_path / "sitl.waypoints")  # a simulator's default
    result = CliRunner().invoke(main, ["info", str(path), "--json"])
    assert result.exit_code == 0, result.output
    assert "km from the nearest waypoint" in result.stderr
    assert json.loads(result.stdout)["length_m"] == pytest.approx(_legs_m(), abs=0.5)


def test_convert_refuses_to_lose_a_fence_unless_told(tmp_path: Path) -> None:
    fence = {"circles": [], "polygons": [{"inclusion": True, "version": 1,
             "polygon": [[41.19, -8.71], [41.19, -8.69], [41.21, -8.69]]}], "version": 2}  # fmt: skip
    src = _plan_file(tmp_path / "f.plan", [_wp(41.2, -8.7, -10.0, 3, 1)], home=[41.2, -8.7, 0], fence=fence)
    out = tmp_path / "f.waypoints"
    refused = CliRunner().invoke(main, ["convert", str(src), str(out)])
    assert refused.exit_code == 1 and "--drop-fence" in refused.output and not out.exists()
    assert len(refused.output.strip().splitlines()) == 1
    dropped = CliRunner().invoke(main, ["convert", str(src), str(out), "--drop-fence"])
    assert dropped.exit_code == 0, dropped.output
    assert "dropped 3 fence items as asked" in dropped.stderr and out.exists()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ('"version": 1}', '"version": 42}'),
        ('"version": 2}, "rallyPoints"', '"version": 7}, "rallyPoints"'),
        (
            '"items": []',
            '"items": [{"type": "ComplexItem", "complexItemType": "survey", "version": 9, '
            '"TransectStyleComplexItem": {"Items": []}}]',
        ),
    ],
    ids=["plan-42", "mission-7", "survey-9"],
)
def test_invalid_plan_versions_are_one_line_errors(change, message, tmp_path: Path) -> None:
    path = _plan_file(tmp_path / "v.plan", [], home=[41.2, -8.7, 0])
    path.write_text(path.read_text().replace(change, message))
    for verb in (["info"], ["convert", "OUT"]):
        args = [str(tmp_path / "o.waypoints") if a == "OUT" else a for a in verb]
        result = CliRunner().invoke(main, [args[0], str(path), *args[1:]])
        assert result.exit_code == 1 and "not supported (" in result.output and "reads" in result.output
        assert len(result.output.strip().splitlines()) == 1 and "Traceback" not in result.output


@pytest.mark.parametrize("verb", ["evaluate", "replay"])
def test_evaluate_and_replay_refuse_frame_10_without_a_seabed(
    verb: str, reference_area: Path, tmp_path: Path
) -> None:
    path = _plan_file(
        tmp_path / "terrain.plan",
        [_wp(41.2035, -8.7633, 5.0, 10, 1), _wp(41.2075, -8.7633, 5.0, 10, 2)],
        home=[41.2030, -8.7633, 0.0],
    )
    result = CliRunner().invoke(main, [verb, str(path), "--area", str(reference_area)])
    assert result.exit_code == 1 and "its depth needs the seabed" in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_convert_keeps_a_plans_cruise_speed_and_says_which_settings_it_writes_otherwise(
    tmp_path: Path,
) -> None:
    """Found by an audit: .plan -> .plan wrote cruiseSpeed 1.5 for 3.0, the firmware and vehicle
    types as ArduSub's, and said nothing."""
    src = _plan_file(tmp_path / "s.plan", [_wp(41.2, -8.7, -10.0, 3, 1)], home=[41.2, -8.7, 0])
    doc = json.loads(src.read_text())
    doc["mission"].update(cruiseSpeed=3.0, hoverSpeed=0.7, firmwareType=12, vehicleType=2)
    src.write_text(json.dumps(doc))
    out = tmp_path / "o.plan"
    result = CliRunner().invoke(main, ["convert", str(src), str(out)])
    assert result.exit_code == 0, result.output
    written = json.loads(out.read_text())["mission"]
    assert written["cruiseSpeed"] == 3.0
    for said in (
        "hoverSpeed 0.7 is written as 3.0",
        "firmwareType 12 is written as 3",
        "vehicleType 2 is written as 12",
    ):
        assert said in result.stderr
    assert "cruiseSpeed" not in result.stderr


@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
def test_convert_says_what_qgroundcontrols_editing_loses(suffix: str, tmp_path: Path) -> None:
    """Found by an audit: a survey (complex item) became its generated simple items, and an item
    of AltitudeMode 3 (calculated above terrain) an absolute altitude, without a word; the vehicle
    gets the same items, but QGroundControl can no longer edit the survey or follow the terrain."""
    above = {**_wp(41.2, -8.7, 569.0, 0, 1), "AltitudeMode": 3, "Altitude": 10, "AMSLAltAboveTerrain": 569}
    survey = {
        "type": "ComplexItem",
        "complexItemType": "survey",
        "version": 5,
        "TransectStyleComplexItem": {
            "version": 2,
            "Items": [_wp(41.2, -8.7, -10.0, 3, 2), _wp(41.201, -8.7, -10.0, 3, 3)],
        },
    }
    # found by a later audit: a second survey was named by its place in the file's items array
    # (item 3 here), not as the mission written numbers it (items 4 to 5)
    src = _plan_file(tmp_path / "s.plan", [above, survey, survey], home=[41.2, -8.7, 584.0])
    out = tmp_path / f"o{suffix}"
    result = CliRunner().invoke(main, ["convert", str(src), str(out)])
    assert result.exit_code == 0, result.output
    for where in ("mission items 2 to 3", "mission items 4 to 5"):
        assert (
            f"its survey ({where}) is written as the 2 simple items QGroundControl generated" in result.stderr
        )
    assert "1 item of AltitudeMode 3 (calculated above terrain) keeps the AMSL altitude" in result.stderr
    plain = _plan_file(tmp_path / "p.plan", [_wp(41.2, -8.7, -10.0, 3, 1)], home=[41.2, -8.7, 0.0])
    quiet = CliRunner().invoke(main, ["convert", str(plain), str(out)])
    assert quiet.exit_code == 0 and "QGroundControl" not in quiet.stderr


def test_running_out_of_memory_is_one_line_and_writes_nothing(
    reference_area: Path, tmp_path: Path, monkeypatch
) -> None:
    """Found by an audit: spacing_m = 0.5 (in range) ran out of memory and was reported as a bug."""
    import auvmission.certainty

    def exhausted(*args, **kwargs):
        raise MemoryError("Unable to allocate 234. MiB")

    import auvmission.survey

    for module in (auvmission.certainty, auvmission.survey):
        monkeypatch.setattr(module, "certainty_map", exhausted)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["plan", str(reference_area), "-o", str(out), "--no-optimize"])
    assert result.exit_code == 1 and not out.exists()
    assert result.stderr.startswith("Error: out of memory") and "larger spacing_m" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "bug" not in result.stderr


def test_a_plan_is_not_written_into_a_folder_holding_a_campaign(reference_area: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "campaign.json").write_text('{"sorties": []}')
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    result = CliRunner().invoke(main, ["plan", str(reference_area), "-o", str(out), "--no-optimize"])
    assert result.exit_code == 1 and "holds a campaign (campaign.json)" in result.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_warning_two_steps_give_is_shown_once(tmp_path: Path) -> None:
    """Found by an audit: the antimeridian warning (and others of the plan's projection) was
    printed twice, once for each time the plan projects the area."""
    ring = [[179.997, -16.5], [-179.998, -16.5], [-179.998, -16.496], [179.997, -16.496], [179.997, -16.5]]
    area = tmp_path / "a.geojson"
    area.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
    result = CliRunner().invoke(main, ["plan", str(area), "-o", str(tmp_path / "out"), "--no-optimize"])
    assert result.exit_code == 0, result.output
    lines = [line for line in result.stderr.splitlines() if "antimeridian" in line]
    assert len(lines) == 1


def test_long_work_without_a_count_says_what_it_is_doing(
    reference_area: Path, tmp_path: Path, monkeypatch
) -> None:
    """Found by an audit: an LBL plan without optimization mapped for minutes with nothing on
    stderr. Every LOG_EVERY_S of silence, `plan` says which step it is in (here every 0.5 s)."""
    import time

    import auvmission.sizing
    import cli.options

    monkeypatch.setattr(cli.options, "LOG_EVERY_S", 0.5)
    monkeypatch.setattr(cli.options, "LOG_AFTER_S", 0.0)
    estimate = auvmission.sizing.estimate

    def slow_estimate(*args, **kwargs):  # type: ignore[no-untyped-def]
        time.sleep(1.6)  # the estimate of a large area takes minutes
        return estimate(*args, **kwargs)

    monkeypatch.setattr(auvmission.sizing, "estimate", slow_estimate)
    out = tmp_path / "out"
    result = CliRunner().invoke(
        main, ["plan", str(reference_area), "-o", str(out), "--no-optimize", "--json"]
    )
    assert result.exit_code == 0, result.output
    said = [line for line in result.stderr.splitlines() if line.startswith("Planning: still ")]
    assert said and all(" in all)" in line for line in said)
    assert any("mapping the plan before optimization (table 1)" in line for line in said)
    # found by an audit: the estimate of a 45 km box ran 10 minutes without a line
    assert any("estimating whether one sortie holds it" in line for line in said)
    json.loads(result.stdout)  # the lines never reach stdout


def test_a_plan_with_a_launch_point_says_its_transits_are_not_in_the_files(
    tmp_path: Path, reference_area: Path
) -> None:
    """Found by an audit: the transits from and to [campaign] launch are budgeted but no mission
    file flies them (each starts at its first waypoint); the plan says so."""
    config = tmp_path / "launch.toml"
    lon0, lat0 = -8.7635, 41.2030  # just off the reference area's corner
    config.write_text(COARSE + f"[campaign]\nlaunch = [{lat0}, {lon0}]\n")
    result = run(
        "plan", str(reference_area), "--no-optimize", "--config", str(config), "-o", str(tmp_path / "o")
    )
    assert result.exit_code == 0, result.output
    assert "not written in the mission files" in result.stderr
    (tmp_path / "c.toml").write_text(COARSE)
    without = run(
        "plan",
        str(reference_area),
        "--no-optimize",
        "--config",
        str(tmp_path / "c.toml"),
        "-o",
        str(tmp_path / "p"),
    )
    assert "launch" not in without.stderr


@pytest.mark.parametrize("args", [["info"], ["info", "--json"], ["check"]])
def test_a_reader_that_goes_away_ends_the_command_quietly(args: list[str]) -> None:
    """Found by an audit: ``auvmission info FILE | head`` (a pipe closed before the output was
    written) ended in "Error: info failed on an unexpected BrokenPipeError ... a bug"."""
    mission = Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.waypoints"
    with subprocess.Popen(
        [sys.executable, "-m", "auvmission", args[0], str(mission), *args[1:]],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    ) as proc:
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.close()  # the reader is gone before the command writes a line
        err = proc.stderr.read().decode()
        assert proc.wait(timeout=60) == 1
    assert err == ""


@pytest.mark.parametrize("option", [["--baud", "115200"], ["--wait", "3"], ["--target-system", "2"]])
def test_plan_refuses_link_options_without_upload(
    reference_area: Path, tmp_path: Path, option: list[str]
) -> None:
    """Found by an audit: `plan --baud` and `plan --wait` without --upload were taken and unused."""
    out = tmp_path / "p"
    result = CliRunner().invoke(main, ["plan", str(reference_area), "--no-optimize", "-o", str(out), *option])
    assert result.exit_code == 1 and f"{option[0]} sets the --upload's link" in result.output
    assert not out.exists()


def test_plan_says_campaign_options_went_unused_on_one_sortie(reference_area: Path, tmp_path: Path) -> None:
    """Found by an audit: `plan --workers` and `--scheduler` on an area of one sortie were taken and
    silently unused; the plan is made, with a note."""
    out = tmp_path / "p"
    result = CliRunner().invoke(
        main, ["plan", str(reference_area), "--no-optimize", "-o", str(out), "--workers", "2", "--json"]
    )
    assert result.exit_code == 0, result.output
    assert "Note: --workers not used: the area fits one sortie" in result.stderr
    assert (out / "mission.waypoints").exists()
    json.loads(result.stdout)


def test_plan_upload_checks_its_key_before_planning_and_says_a_failed_upload_left_the_files(
    reference_area: Path, tmp_path: Path
) -> None:
    """Found by an audit: `plan --upload URL --signing-key zz` planned and wrote the files, then
    refused the key; and an upload that failed after the files were written did not say so."""
    text = (Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml").read_text()
    config = tmp_path / "loose.toml"
    config.write_text(text.replace("[requirements]\n", "[requirements]\nmax_min_ratio = 0.5\n", 1))
    out = tmp_path / "p"
    base = ["plan", str(reference_area), "--config", str(config), "--no-optimize", "-o", str(out)]
    bad_key = CliRunner().invoke(main, [*base, "--upload", "tcp:127.0.0.1:1", "--signing-key", "zz"])
    assert bad_key.exit_code == 1 and "a signing key is 32 bytes" in bad_key.output and not out.exists()
    alone = CliRunner().invoke(main, [*base, "--signing-key", "zz"])
    assert alone.exit_code == 1 and "without --upload nothing is sent" in alone.output and not out.exists()
    refused = CliRunner().invoke(main, [*base, "--upload", "tcp:127.0.0.1:1", "--wait", "1"])
    assert refused.exit_code == 1, refused.output
    assert (
        f"the plan's files are written in {out}/" in refused.output and (out / "mission.waypoints").exists()
    )


def test_convert_counts_home_apart_and_gives_speed_its_own_reason(tmp_path: Path) -> None:
    """Found by an audit: convert said "41 mission items" where info says "42 items (home
    included)", and `--speed 1.0` was explained as "auvmission writes ArduSub plans"."""
    plan = Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.plan"
    result = CliRunner().invoke(main, ["convert", str(plan), str(tmp_path / "o.plan"), "--speed", "1.0"])
    assert result.exit_code == 0, result.output
    assert "(home and 41 mission items, 15 fence items, 1 rally point)" in result.stderr
    assert "cruiseSpeed 2.0 is written as 1.0 (as --speed asks)" in result.stderr
    assert "ArduSub plans" not in result.stderr
    # found by an audit: the vehicle still flies the mission's own DO_CHANGE_SPEED, said now
    said = "--speed 1 sets the .plan's cruiseSpeed (what QGroundControl shows and estimates with); the "
    assert said + "vehicle flies at the mission's own DO_CHANGE_SPEED, 2 m/s" in result.stderr
    same = CliRunner().invoke(main, ["convert", str(plan), str(tmp_path / "s.plan"), "--speed", "2.0"])
    assert same.exit_code == 0 and "DO_CHANGE_SPEED" not in same.stderr


@pytest.mark.parametrize("suffix", [".geojson", ".waypoints"])
def test_convert_says_a_plan_s_speeds_a_format_has_no_place_for(tmp_path: Path, suffix: str) -> None:
    """Found by an audit: .plan -> .geojson -> .plan turned cruiseSpeed 1.2 and hoverSpeed 0.8
    into 0.9 and 0.9 without a word; the step that loses them now says so."""
    plan = Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.plan"
    doc = json.loads(plan.read_text())
    doc["mission"]["cruiseSpeed"], doc["mission"]["hoverSpeed"] = 1.2, 0.8
    src = tmp_path / "qgc.plan"
    src.write_text(json.dumps(doc))
    args = ["convert", str(src), str(tmp_path / f"o{suffix}"), "--drop-fence", "--drop-rally"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    for key, value in (("cruiseSpeed", 1.2), ("hoverSpeed", 0.8)):
        assert (
            f"the mission's {key} {value} is not kept: a {suffix} file has no place for it" in result.stderr
        )
    # a .plan of the mission's own speed loses nothing: not a word
    quiet = CliRunner().invoke(main, [*args[:1], str(plan), str(tmp_path / f"p{suffix}"), *args[3:]])
    assert quiet.exit_code == 0 and "not kept" not in quiet.stderr


def qgc_plan(items: list, *, cruise: float = 3.0, hover: float = 2.0, fence: list | None = None) -> dict:
    """A .plan in QGroundControl's shape: an ArduSub mission of the given items."""
    return {
        "fileType": "Plan",
        "groundStation": "QGroundControl",
        "version": 1,
        "geoFence": {"circles": [], "polygons": fence or [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "mission": {
            "version": 2,
            "firmwareType": 3,
            "vehicleType": 12,
            "cruiseSpeed": cruise,
            "hoverSpeed": hover,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": [43.1, 5.9, 0],
            "items": items,
        },
    }


def qgc_waypoint(jump_id: int, lat: float, lon: float, alt: float = -10.0) -> dict:
    return {
        "autoContinue": True,
        "command": 16,
        "doJumpId": jump_id,
        "frame": 3,
        "params": [0, 0, 0, None, lat, lon, alt],
        "type": "SimpleItem",
    }


@pytest.mark.parametrize("suffix", [".geojson", ".waypoints"])
def test_convert_says_a_plan_s_speeds_are_lost_when_no_do_change_speed_keeps_them(
    tmp_path: Path, suffix: str
) -> None:
    """Found by an audit: without a DO_CHANGE_SPEED (QGroundControl's usual plan) cruiseSpeed 3
    went through a .waypoints without a word, and hoverSpeed's warning named 3 where a .plan
    written from the file says 1.5 (the default)."""
    src = tmp_path / "qgc.plan"
    src.write_text(json.dumps(qgc_plan([qgc_waypoint(1, 43.101, 5.901)])))
    out = tmp_path / f"o{suffix}"
    result = CliRunner().invoke(main, ["convert", str(src), str(out)])
    assert result.exit_code == 0, result.output
    for key, value in (("cruiseSpeed", 3.0), ("hoverSpeed", 2.0)):
        said = f"the mission's {key} {value} is not kept: a {suffix} file has no place for it"
        assert f"{said} (a .plan written from it says 1.5)" in result.stderr
    back = CliRunner().invoke(main, ["convert", str(out), str(tmp_path / "back.plan")])
    assert back.exit_code == 0, back.output
    settings = json.loads((tmp_path / "back.plan").read_text())["mission"]
    assert settings["cruiseSpeed"] == settings["hoverSpeed"] == 1.5  # as the warning said


def test_convert_to_a_format_that_keeps_it_is_not_refused_by_a_plan_only_rule(tmp_path: Path) -> None:
    """Found by an audit: a survey's generated DO_JUMP with param1 0 (a .plan keeps it inside its
    survey) was refused on the way to a .geojson, because the speeds were compared on a .plan
    written again from the mission, which has no doJumpId 0."""
    jump = {"autoContinue": True, "command": 177, "doJumpId": 3, "frame": 2, "params": [0, 1, 0, 0, 0, 0, 0]}
    survey = {
        "type": "ComplexItem",
        "complexItemType": "survey",
        "version": 5,
        "TransectStyleComplexItem": {
            "version": 1,
            "Items": [
                qgc_waypoint(1, 43.101, 5.901),
                qgc_waypoint(2, 43.102, 5.901),
                {**jump, "type": "SimpleItem"},
            ],
        },
    }
    src = tmp_path / "survey.plan"
    src.write_text(json.dumps(qgc_plan([survey], cruise=1.5, hover=1.5)))
    result = CliRunner().invoke(main, ["convert", str(src), str(tmp_path / "o.geojson")])
    assert result.exit_code == 0, result.output
    assert "(home and 3 mission items, 0 fence items, 0 rally points)" in result.stderr
    assert "is not kept: a .geojson" not in result.stderr  # its speeds are the default's


def test_convert_s_summary_says_what_the_file_written_holds(tmp_path: Path) -> None:
    """Found by an audit: a fence-only .plan written as a .waypoints (a fence file, no home)
    warned that its planned home was not kept, then said "home and 0 mission items"."""
    polygon = {"inclusion": True, "polygon": [[43.1, 5.9], [43.11, 5.9], [43.11, 5.91]], "version": 1}
    src = tmp_path / "fence.plan"
    src.write_text(json.dumps(qgc_plan([], fence=[polygon])))
    result = CliRunner().invoke(main, ["convert", str(src), str(tmp_path / "fence.waypoints")])
    assert result.exit_code == 0, result.output
    assert "planned home position" in result.stderr and "is not kept" in result.stderr
    assert "(0 mission items, 3 fence items, 0 rally points)" in result.stderr
    kept = CliRunner().invoke(main, ["convert", str(src), str(tmp_path / "fence.geojson")])
    assert kept.exit_code == 0 and "(home and 0 mission items, 3 fence items" in kept.stderr


def test_a_mission_mavlink_cannot_number_is_said_on_reading_and_is_an_error_to_check(tmp_path: Path) -> None:
    """Found by an audit: 65,536 items (home included) were read by info and written as a .plan
    without a word, and `check` with no vehicle item limit passed them."""
    from auvmission.item_rules import check_items
    from auvmission.items import Mission, MissionItem

    lines = ["QGC WPL 110", "0\t1\t0\t16\t0\t0\t0\t0\t43.1\t5.9\t0\t1"]
    lines += [f"{k}\t0\t3\t16\t0\t0\t0\t0\t43.1\t5.9\t-10\t1" for k in range(1, 65536)]
    src = tmp_path / "long.waypoints"
    src.write_text("\n".join(lines) + "\n")
    result = CliRunner().invoke(main, ["convert", str(src), str(tmp_path / "long.plan")])
    assert result.exit_code == 0, result.output
    said = "the mission has 65,536 items (home included); MAVLink counts mission items in 16 bits"
    assert said in result.stderr and "no MAVLink upload can carry it" in result.stderr
    checked = CliRunner().invoke(main, ["check", str(src)])
    assert checked.exit_code == 1 and checked.stderr.count(said) + checked.stdout.count(said) == 1
    home = MissionItem(16, 0, 43.1, 5.9, 0.0)
    waypoints = tuple(MissionItem(16, 3, 43.1, 5.9, -10.0) for _ in range(3))
    fence = tuple(MissionItem(5001, 0, 43.1, 5.9, 0.0, (3.0, 0.0, 0.0, 0.0)) for _ in range(65536))
    findings = check_items(Mission(home, waypoints, fence=fence), max_items=0)
    assert [f.message for f in findings if f.code == "too-many-items"] == [
        "the fence has 65,536 items; MAVLink counts mission items in 16 bits, at most 65,535: "
        "no MAVLink upload can carry it"
    ]


def test_info_counts_one_item_and_one_point_in_the_singular(tmp_path: Path) -> None:
    src = tmp_path / "one.waypoints"
    src.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t43.1\t5.9\t0\t1\n")
    result = CliRunner().invoke(main, ["info", str(src)])
    assert result.exit_code == 0 and f"{src}: 1 item (home included)" in result.stdout
    rally = tmp_path / "rally.waypoints"
    rally.write_text("QGC WPL 110\n0\t0\t3\t5100\t0\t0\t0\t0\t43.1\t5.9\t10\t1\n")
    assert "rally: 1 point\n" in CliRunner().invoke(main, ["info", str(rally)]).stdout


def test_convert_help_gives_the_speed_range_the_option_checks() -> None:
    from auvmission.config_ranges import RANGES

    shown = " ".join(CliRunner().invoke(main, ["convert", "--help"]).output.split())
    assert f"m/s in {RANGES['vehicle']['speed_mps'].text()}" in shown


def test_a_folder_where_a_file_is_wanted_is_named_as_such(reference_area: Path, tmp_path: Path) -> None:
    """Found by an audit: `check PLAN_FOLDER` said click's "File ... is a directory"; it now says the
    path is a folder and, for a plan's folder, which file to give."""
    plan_folder = tmp_path / "plan"
    plan_folder.mkdir()
    (plan_folder / "mission.waypoints").write_text("QGC WPL 110\n")
    checked = CliRunner().invoke(main, ["check", str(plan_folder)])
    assert checked.exit_code == 1
    assert (
        f"is a folder, not a file (a plan's folder: give {plan_folder / 'mission.waypoints'})"
        in checked.output
    )
    planned = CliRunner().invoke(main, ["plan", str(tmp_path), "-o", str(tmp_path / "out")])
    assert planned.exit_code == 1 and "is a folder, not a file" in planned.output
    assert "a plan's folder" not in planned.output and not (tmp_path / "out").exists()


def test_one_gps_fix_is_one_fix() -> None:
    """Found by an audit: ``info`` said "1 GPS fixes"."""
    from cli.planning import _fixes

    assert [_fixes(n) for n in (0, 1, 5)] == ["0 GPS fixes", "1 GPS fix", "5 GPS fixes"]


def test_a_file_name_with_a_line_break_is_said_on_one_line(tmp_path: Path) -> None:
    """Found by an audit: an area file named with a newline made the error two lines."""
    area = tmp_path / "a\nb.geojson"
    area.write_text("garbage")
    for args in (["plan", str(area), "-o", str(tmp_path / "out")], ["info", str(area)]):
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 1
        assert result.stderr.count("\n") == 1 and "a\\nb.geojson" in result.stderr, result.stderr


@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
def test_convert_says_a_plan_s_speed_that_is_no_number_is_not_read(tmp_path: Path, suffix: str) -> None:
    """Found by an audit: cruiseSpeed "fast" became 1.5 m/s without a word."""
    src = tmp_path / "qgc.plan"
    src.write_text(json.dumps(qgc_plan([qgc_waypoint(1, 43.101, 5.901)], cruise="fast")))
    result = CliRunner().invoke(main, ["convert", str(src), str(tmp_path / f"o{suffix}")])
    assert result.exit_code == 0, result.output
    kept = "1.5 is written" if suffix == ".plan" else "it is not kept"
    assert f"the mission's cruiseSpeed 'fast' is not a number: {kept}" in result.stderr


def test_json_output_of_a_file_whose_name_is_not_utf8_is_strict(tmp_path: Path) -> None:
    """Found by an audit: `info --json` of a file named with a byte that is not UTF-8 printed the
    name with a lone surrogate escape (\\udcff), which strict JSON parsers refuse."""
    source = Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.waypoints"
    import os

    odd = os.path.join(os.fsencode(tmp_path), b"m\xff.waypoints")
    with open(odd, "wb") as handle:
        handle.write(source.read_bytes())
    result = CliRunner().invoke(main, ["info", os.fsdecode(odd), "--json"])
    assert result.exit_code == 0, result.output
    assert "\\udcff" not in result.stdout
    json.loads(result.stdout).get("file", "").encode("utf-8")  # valid Unicode throughout


def test_info_text_says_whether_the_mission_fits_its_budgets(tmp_path: Path) -> None:
    """Found by an audit: only ``info --json`` gave the budget verdict; the text of a mission
    over its time, energy and item limits said nothing of it."""
    mission = Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.waypoints"
    tight = tmp_path / "tight.toml"
    tight.write_text("[vehicle]\nendurance_s = 3000.0\nbattery_wh = 100.0\nmax_mission_items = 30\n")
    result = CliRunner().invoke(main, ["info", str(mission), "--config", str(tight)])
    assert result.exit_code == 0, result.output
    assert (
        "  OVER budget: time, energy, items (usable 2400 s and 80 Wh after the 20% reserve; at most 30 items)"
        in (result.stdout)
    )
    assert "longest time between fixes" in result.stdout
    roomy = CliRunner().invoke(main, ["info", str(mission)])
    assert "  within budget (usable " in roomy.stdout
