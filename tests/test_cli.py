from __future__ import annotations

import json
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
    assert report["line_spacings_m"] == pytest.approx([45.0] * 9, abs=1e-4)
    assert report["crs"] == "EPSG:32629"
    assert sorted(p.name for p in out.iterdir() if p.suffix != ".png") == [
        "mission.geojson",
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


def test_plan_defaults_write_to_area_stem(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    area = Path(__file__).resolve().parent.parent / "samples" / "punta-del-este.csv"
    (tmp_path / "coarse.toml").write_text(COARSE)
    result = run("plan", str(area), "--no-optimize", "--config", "coarse.toml")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "punta-del-este-mission" / "mission.waypoints").exists()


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
    converted = tmp_path / "c.plan"
    assert run("convert", str(out / "mission.waypoints"), str(converted)).exit_code == 0
    back = tmp_path / "back.waypoints"
    assert run("convert", str(converted), str(back)).exit_code == 0
    assert back.read_text() == (out / "mission.waypoints").read_text()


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
    "polar": ("area.geojson", _geojson([[10, 85], [11, 85], [11, 86], [10, 85]]), "outside UTM"),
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


def test_usage_error_exit_2() -> None:
    assert CliRunner().invoke(main, ["plan"]).exit_code == 2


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
    assert result.exit_code == 2
