"""Issue 15's examples, each a named regression test: mission-file keys, areas, bathymetry and
files that are not regular text files, run through the CLI with its last-resort net off.

The mission-file readers' own cases (.waypoints, .plan, .geojson) are in test_fuzz_missions.py.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cli_harness import Outcome, run_cli, strict_json

from auvmission.area import read_area
from auvmission.config import MissionConfig
from auvmission.config_file import config_from_dict
from auvmission.config_ranges import RANGES
from auvmission.errors import InputError
from auvmission.inputs import json_depth, load_json, read_text
from auvmission.limits import (
    MAX_AREA_EXTENT_M,
    MAX_AREA_VERTICES,
    MAX_JSON_DEPTH,
    MAX_MAP_CELLS,
    MAX_MONTE_CARLO_SAMPLES,
)

ROOT = Path(__file__).resolve().parent.parent

#: A 125 m x 110 m box off Leixoes: a few transects and a few hundred cells.
BOX = [[-8.7630, 41.2020], [-8.7615, 41.2020], [-8.7615, 41.2030], [-8.7630, 41.2030], [-8.7630, 41.2020]]
SMALL = {"survey": {"spacing_m": 40.0}, "optimizer": {"cell_m": [10.0, 2.0]}}


def toml_text(data: dict[str, dict[str, object]]) -> str:
    """A mission file from sections of keys (numbers written as TOML reads them back)."""
    lines = []
    for section, keys in data.items():
        lines.append(f"[{section}]")
        for key, value in keys.items():
            lines.append(f"{key} = {toml_value(value)}")
    return "\n".join(lines) + "\n"


def toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value in (float("inf"), float("-inf")):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def merged(*changes: dict[str, dict[str, object]]) -> dict[str, dict[str, object]]:
    out: dict[str, dict[str, object]] = {}
    for change in (SMALL, *changes):
        for section, keys in change.items():
            out.setdefault(section, {}).update(keys)
    return out


@pytest.fixture
def area(tmp_path: Path) -> Path:
    path = tmp_path / "area.geojson"
    path.write_text(json.dumps({"type": "Polygon", "coordinates": [BOX]}))
    return path


def plan(tmp_path: Path, area: Path, text: str, *extra: str) -> Outcome:
    config = tmp_path / "mission.toml"
    config.write_text(text)
    out = tmp_path / "out"
    return run_cli(
        "plan", area, "--config", config, "-o", out, "--no-optimize", "--json", *extra, outputs=(out,)
    )


def refused(outcome: Outcome, *words: str) -> None:
    assert outcome.exit_code == 1, outcome.stdout
    for word in words:
        assert word in outcome.error, outcome.error


# --- the mission file ------------------------------------------------------------------------


def test_the_small_mission_plans(tmp_path: Path, area: Path) -> None:
    outcome = plan(tmp_path, area, toml_text(merged()))
    assert outcome.exit_code == 0, outcome.stderr
    assert (tmp_path / "out" / "mission.waypoints").is_file()


@pytest.mark.parametrize(
    ("section", "key", "value", "words"),
    [
        pytest.param("survey", "spacing_m", 1e-308, ["spacing_m", "[0.5, 10000]"], id="spacing_m=1e-308"),
        pytest.param(
            "optimizer", "cell_m", [1e-308, 1.0], ["cell_m", "[0.1, 10000]"], id="cell_m=[1e-308,1]"
        ),
        pytest.param("survey", "depth_m", 1e308, ["depth_m", "(0, 11000]"], id="depth_m=1e308"),
        pytest.param("vehicle", "speed_mps", 1e-308, ["speed_mps", "[0.05, 20]"], id="speed_mps=1e-308"),
        pytest.param("survey", "run_out_m", 1e308, ["run_out_m"], id="run_out_m=1e308"),
        pytest.param("navigation", "fix_sigma_m", 1e308, ["fix_sigma_m"], id="fix_sigma_m=1e308"),
        pytest.param("optimizer", "cell_m", [1e9, 1e9], ["cell_m"], id="cell_m=[1e9,1e9]"),
        pytest.param(
            "requirements",
            "monte_carlo_samples",
            2**63,
            ["monte_carlo_samples"],
            id="monte_carlo_samples=2^63",
        ),
        pytest.param("optimizer", "initial_temperature", float("inf"), ["initial_temperature"], id="T0=inf"),
        pytest.param("survey", "angle_deg", float("nan"), ["angle_deg"], id="angle_deg=nan"),
        pytest.param("optimizer", "seed", -1, ["seed"], id="seed=-1"),
        pytest.param("vehicle", "battery_wh", 10**400, ["battery_wh", "too large"], id="battery_wh=10^400"),
    ],
)
def test_a_number_out_of_its_range_is_refused_by_name(
    tmp_path: Path, area: Path, section: str, key: str, value: object, words: list[str]
) -> None:
    refused(plan(tmp_path, area, toml_text(merged({section: {key: value}}))), f"[{section}]", *words)


@pytest.mark.parametrize(
    "table",
    [
        pytest.param([[0.0, 1.0], [float("nan"), 0.5], [40.0, 0.0]], id="nan-range"),
        pytest.param([[0.0, 1.0], [float("inf"), 0.0]], id="inf-range"),
        pytest.param([[0.0, 1.0], [30.0, float("nan")]], id="nan-probability"),
    ],
)
def test_a_sensor_table_with_nan_or_inf_is_refused(tmp_path: Path, area: Path, table: list) -> None:
    text = toml_text(merged({"sensor": {"lrc": "table", "table": table}}))
    refused(plan(tmp_path, area, text), "[sensor] table row 2")


def test_a_cell_size_giving_too_many_cells_names_the_limit(tmp_path: Path, area: Path) -> None:
    big = [[-8.80, 41.20], [-8.70, 41.20], [-8.70, 41.25], [-8.80, 41.25], [-8.80, 41.20]]
    area.write_text(json.dumps({"type": "Polygon", "coordinates": [big]}))
    text = toml_text(merged({"optimizer": {"cell_m": [0.5, 0.5]}, "survey": {"spacing_m": 45.0}}))
    refused(plan(tmp_path, area, text), f"{MAX_MAP_CELLS:,}", "cell_m")


def test_cells_larger_than_the_area_are_refused(tmp_path: Path, area: Path) -> None:
    text = toml_text(merged({"optimizer": {"cell_m": [5000.0, 5000.0]}}))
    refused(plan(tmp_path, area, text), "cell_m")


def test_monte_carlo_samples_past_the_limit_are_refused_before_sampling(tmp_path: Path, area: Path) -> None:
    text = toml_text(merged({"requirements": {"monte_carlo_samples": MAX_MONTE_CARLO_SAMPLES + 1}}))
    refused(plan(tmp_path, area, text), "monte_carlo_samples", f"[1, {MAX_MONTE_CARLO_SAMPLES}]")


def test_a_toml_integer_of_thousands_of_digits_and_deep_nesting_are_refused(
    tmp_path: Path, area: Path
) -> None:
    refused(plan(tmp_path, area, "[survey]\nspacing_m = " + "1" * 5000 + "\n"), "not valid TOML")
    refused(plan(tmp_path, area, "[survey]\nspacing_m = " + "[" * 100_000 + "\n"), "not valid TOML")


def test_every_number_of_the_mission_file_has_a_documented_range() -> None:
    """Each numeric key has a range, and the README's format table shows that range."""
    readme = (ROOT / "README.md").read_text()
    defaults = MissionConfig()
    for section, ranges in RANGES.items():
        for key, valid in ranges.items():
            if key.startswith("table_"):
                continue
            row = next((line for line in readme.splitlines() if line.startswith(f"| `{key}` |")), None)
            assert row is not None, key
            assert valid.text() in row, (key, valid.text(), row)
        for name in type(getattr(defaults, section)).__dataclass_fields__:
            value = getattr(getattr(defaults, section), name)
            if isinstance(value, int | float) and not isinstance(value, bool):
                assert name in ranges, f"[{section}] {name} has no range"


@pytest.mark.parametrize(
    ("section", "key"), [(s, k) for s, keys in RANGES.items() for k in keys if not k.startswith("table_")]
)
def test_each_range_is_enforced_at_its_ends(section: str, key: str) -> None:
    valid = RANGES[section][key]
    integer = isinstance(valid.low, int) and isinstance(valid.high, int)
    step = 1 if integer else max(abs(valid.high), 1.0) * 1e-9
    outside = [
        valid.low if valid.low_open else valid.low - step,
        valid.high if valid.high_open else valid.high + (1 if integer else max(abs(valid.high), 1.0)),
    ]
    if not integer:
        outside += [float("nan"), float("inf"), float("-inf")]
    for value in outside:
        candidate: object = [value, value] if key == "cell_m" else value
        with pytest.raises(InputError, match=rf"\[{section}\] {key}"):
            config_from_dict({section: {key: candidate}})
    default = getattr(getattr(MissionConfig(), section), key)
    if not isinstance(default, str):
        assert all(valid.contains(v) for v in np.atleast_1d(default))


# --- bathymetry --------------------------------------------------------------------------------


ASC = """ncols 4
nrows 4
xllcorner -8.7700
yllcorner 41.1950
cellsize 0.01
nodata_value -9999
30 31 32 33
30 31 32 33
30 31 32 33
30 31 32 33
"""


def bathy_plan(tmp_path: Path, area: Path, grid: str) -> Outcome:
    text = toml_text(merged({"survey": {"bathymetry": grid, "depth_m": 10.0}}))
    return plan(tmp_path, area, text)


def test_the_small_bathymetry_plans(tmp_path: Path, area: Path) -> None:
    (tmp_path / "grid.asc").write_text(ASC)
    outcome = bathy_plan(tmp_path, area, "grid.asc")
    assert outcome.exit_code == 0, outcome.stderr


def test_a_bathymetry_path_with_a_nul_byte_is_refused(tmp_path: Path, area: Path) -> None:
    refused(bathy_plan(tmp_path, area, "grid\0.asc"), "NUL")


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e999"])
@pytest.mark.parametrize("key", ["ncols", "cellsize", "xllcorner"])
def test_an_asc_header_with_nan_or_inf_is_refused(tmp_path: Path, area: Path, key: str, value: str) -> None:
    text = "\n".join(f"{key} {value}" if line.startswith(key) else line for line in ASC.splitlines())
    (tmp_path / "grid.asc").write_text(text)
    refused(bathy_plan(tmp_path, area, "grid.asc"), "grid.asc")


def test_an_asc_grid_with_infinite_depths_is_refused(tmp_path: Path, area: Path) -> None:
    (tmp_path / "grid.asc").write_text(ASC.replace("30 31 32 33\n", "30 inf 32 33\n", 1))
    refused(bathy_plan(tmp_path, area, "grid.asc"), "infinite")


def test_a_prj_that_is_a_directory_is_refused(tmp_path: Path, area: Path) -> None:
    (tmp_path / "grid.asc").write_text(ASC)
    (tmp_path / "grid.prj").mkdir()
    refused(bathy_plan(tmp_path, area, "grid.asc"), "grid.prj", "directory")


def test_a_latin1_csv_grid_is_refused_by_name(tmp_path: Path, area: Path) -> None:
    rows = ["x,y,profondeur (m) é"] + [
        f"{-8.77 + 0.01 * i},{41.19 + 0.01 * j},30" for i in range(3) for j in range(3)
    ]
    (tmp_path / "grid.csv").write_bytes("\n".join(rows).encode("latin-1"))
    refused(bathy_plan(tmp_path, area, "grid.csv"), "grid.csv", "UTF-8")


def test_a_csv_grid_with_an_infinite_sounding_is_refused(tmp_path: Path, area: Path) -> None:
    rows = [
        f"{-8.77 + 0.01 * i},{41.19 + 0.01 * j},{'inf' if i == j == 1 else 30}"
        for i in range(3)
        for j in range(3)
    ]
    (tmp_path / "grid.csv").write_text("\n".join(rows))
    refused(bathy_plan(tmp_path, area, "grid.csv"), "finite")


# --- areas -----------------------------------------------------------------------------------


def area_plan(tmp_path: Path, name: str, content: str | bytes) -> Outcome:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return plan(tmp_path, path, toml_text(merged()))


POLYGON = {"type": "Polygon", "coordinates": [BOX]}


@pytest.mark.parametrize(
    ("doc", "words"),
    [
        pytest.param(
            {"type": "FeatureCollection", "features": 5}, ["'features' must be a list"], id="features=5"
        ),
        pytest.param(
            {"type": "GeometryCollection", "geometries": 7},
            ["'geometries' must be a list"],
            id="geometries=7",
        ),
        pytest.param(
            {"type": "Polygon", "coordinates": [[{"lon": 1, "lat": 2}, *BOX[1:]]]},
            ["vertex"],
            id="vertex-object",
        ),
        pytest.param(
            {"type": "Polygon", "coordinates": [[[True, 41.2], *BOX[1:]]]}, ["vertex"], id="vertex-bool"
        ),
        pytest.param({"type": "Polygon", "coordinates": [5]}, ["ring"], id="ring-number"),
        pytest.param(
            {"type": "Polygon", "coordinates": [[[10**400, 41.2], *BOX[1:]]]}, ["too large"], id="huge-int"
        ),
        pytest.param({"type": ["Polygon"]}, ["unknown GeoJSON type"], id="type-list"),
    ],
)
def test_a_geojson_area_of_the_wrong_shape_is_refused(tmp_path: Path, doc: dict, words: list[str]) -> None:
    text = json.dumps(doc).replace("1" * 401, "1" * 401)
    refused(area_plan(tmp_path, "bad.geojson", text), "bad.geojson", *words)


def test_geojson_nested_100000_deep_is_refused_by_its_depth(tmp_path: Path) -> None:
    text = '{"type": "GeometryCollection", "geometries": ' + "[" * 100_000 + "]" * 100_000 + "}"
    refused(area_plan(tmp_path, "deep.geojson", text), "deep.geojson", f"limit of {MAX_JSON_DEPTH}")


def test_geojson_with_nan_is_refused(tmp_path: Path) -> None:
    text = json.dumps(POLYGON).replace("-8.763", "NaN", 1)
    refused(area_plan(tmp_path, "nan.geojson", text), "NaN")


def wkt(ring: list[list[float]], extra: str = "") -> str:
    return ", ".join(f"{lon} {lat}{extra}" for lon, lat in ring)


@pytest.mark.parametrize(
    ("text", "dims"),
    [
        pytest.param(f"POLYGON Z (({wkt(BOX, ' 5')}))", "Z", id="Z"),
        pytest.param(f"POLYGON M (({wkt(BOX, ' 5')}))", "M", id="M"),
        pytest.param(f"POLYGON ZM (({wkt(BOX, ' 5 7')}))", "ZM", id="ZM"),
    ],
)
def test_wkt_with_z_or_m_is_planned_in_two_dimensions(tmp_path: Path, text: str, dims: str) -> None:
    outcome = area_plan(tmp_path, "area.wkt", text)
    assert outcome.exit_code == 0, outcome.stderr
    flat = tmp_path / "flat"
    flat.mkdir()
    reference = area_plan(flat, "area.wkt", f"POLYGON (({wkt(BOX)}))")
    assert json.loads(outcome.stdout)["area_m2"] == json.loads(reference.stdout)["area_m2"]


def test_a_wkt_curvepolygon_is_refused(tmp_path: Path) -> None:
    ring = "-8.763 41.202, -8.7615 41.202, -8.7615 41.203, -8.763 41.203, -8.763 41.202"
    text = f"CURVEPOLYGON(CIRCULARSTRING({ring}))"
    refused(area_plan(tmp_path, "curve.wkt", text), "curve.wkt", "POLYGON")


def test_a_csv_whose_header_has_an_extra_column_is_refused_on_a_short_row(tmp_path: Path) -> None:
    rows = ["id,lat,lon"] + [f"{n},{lat},{lon}" for n, (lon, lat) in enumerate(BOX)]
    rows[3] = f"{BOX[2][1]},{BOX[2][0]}"
    refused(area_plan(tmp_path, "area.csv", "\n".join(rows)), "area.csv", "line 4", "column")


def test_a_csv_whose_header_has_an_extra_column_is_read_by_its_names(tmp_path: Path) -> None:
    rows = ["id,lat,lon"] + [f"{n},{lat},{lon}" for n, (lon, lat) in enumerate(BOX)]
    assert area_plan(tmp_path, "area.csv", "\n".join(rows)).exit_code == 0


def test_a_300_km_area_is_refused_as_a_campaign(tmp_path: Path) -> None:
    strip = [[-9.0, 41.2], [-9.0 + 3.6, 41.2], [-9.0 + 3.6, 41.21], [-9.0, 41.21], [-9.0, 41.2]]
    outcome = area_plan(tmp_path, "strip.geojson", json.dumps({"type": "Polygon", "coordinates": [strip]}))
    refused(outcome, "strip.geojson", f"{MAX_AREA_EXTENT_M / 1000:.0f} km", "campaign")


def test_a_polygon_of_100000_vertices_is_refused_cheaply(tmp_path: Path) -> None:
    angle = np.linspace(0.0, 2 * np.pi, 100_000, endpoint=False)
    ring = np.column_stack([-8.76 + 0.001 * np.cos(angle), 41.2 + 0.001 * np.sin(angle)]).tolist()
    doc = {"type": "Polygon", "coordinates": [[*ring, ring[0]]]}
    outcome = area_plan(tmp_path, "round.geojson", json.dumps(doc))
    refused(outcome, "round.geojson", f"{MAX_AREA_VERTICES:,}")
    assert outcome.seconds < 20.0


def test_a_non_utf8_area_is_refused_by_name(tmp_path: Path) -> None:
    rows = ["lat,lon # Baía"] + [f"{lat},{lon}" for lon, lat in BOX]
    refused(area_plan(tmp_path, "area.csv", "\n".join(rows).encode("latin-1")), "area.csv", "UTF-8")


def test_a_directory_and_a_device_are_refused_as_areas(tmp_path: Path) -> None:
    """The library refuses them by name (the CLI's own path check refuses a directory before the
    reader runs: see test_cli's wrong values)."""
    folder = tmp_path / "area.geojson"
    folder.mkdir()
    with pytest.raises(InputError, match=r"area\.geojson is a directory"):
        read_area(folder)
    zero = tmp_path / "zero.geojson"
    zero.symlink_to("/dev/zero")
    config = tmp_path / "m.toml"
    config.write_text(toml_text(merged()))
    outcome = run_cli("plan", zero, "--config", config, "--no-optimize", "-o", tmp_path / "o")
    refused(outcome, "zero.geojson", "character device")


def test_a_directory_as_bathymetry_is_refused(tmp_path: Path, area: Path) -> None:
    (tmp_path / "grid.asc").mkdir()
    refused(bathy_plan(tmp_path, area, "grid.asc"), "grid.asc is a directory")


def run_with_timeout(*args: str | Path, timeout_s: float = 60.0) -> subprocess.CompletedProcess[str]:
    """``python -m auvmission ARGS`` in a child process that is killed if it hangs."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "AUVMISSION_NO_NET": "1"}
    return subprocess.run(
        [sys.executable, "-m", "auvmission", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout_s,
        env=env,
        cwd=ROOT,
    )


@pytest.mark.parametrize("role", ["area", "bathymetry", "config"])
def test_a_fifo_is_refused_instead_of_hanging(tmp_path: Path, area: Path, role: str) -> None:
    fifo = tmp_path / {"area": "fifo.geojson", "bathymetry": "fifo.asc", "config": "fifo.toml"}[role]
    os.mkfifo(fifo)
    config = tmp_path / "m.toml"
    config.write_text(
        toml_text(merged({"survey": {"bathymetry": fifo.name}} if role == "bathymetry" else {}))
    )
    args = ["plan", fifo if role == "area" else area, "--config", fifo if role == "config" else config]
    done = run_with_timeout(*args, "--no-optimize", "-o", tmp_path / "out")
    assert done.returncode == 1, done.stderr
    assert done.stderr.strip().splitlines()[-1].startswith("Error: "), done.stderr
    assert "FIFO" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists()


# --- the shared reader -----------------------------------------------------------------------


def test_read_text_drops_a_byte_order_mark_and_bounds_the_size(tmp_path: Path) -> None:
    path = tmp_path / "a.txt"
    path.write_bytes(b"\xef\xbb\xbfhello")
    assert read_text(path, what="file") == "hello"
    with pytest.raises(InputError, match="limit of 3"):
        read_text(path, what="file", max_bytes=3)
    with pytest.raises(InputError, match="cannot read file"):
        read_text(tmp_path / "missing.txt", what="file")


def test_json_depth_ignores_brackets_in_strings_and_load_json_bounds_it() -> None:
    assert json_depth('[[["[[[["]]]') == 3
    assert json_depth("5") == 0
    assert load_json("[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH, source="x") == load_json(
        "[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH, source="x"
    )
    with pytest.raises(InputError, match="deep"):
        load_json("[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1), source="x")
    with pytest.raises(InputError, match="Infinity"):
        load_json("[Infinity]", source="x")
    with pytest.raises(InputError, match="not valid JSON"):
        load_json("[" + "1" * 5000 + "]", source="x")


@pytest.mark.parametrize("chunk", [1, 2, 3, 7])
def test_json_depth_scanned_in_chunks_is_the_depth_of_the_whole(
    chunk: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: the depth scan took 16 bytes a character (1.1 GB for a 57 MB GeoJSON
    of empty arrays); it goes in chunks now, which must not change the depth it finds."""
    import random

    import auvmission.inputs

    rng = random.Random(7)
    texts = ["".join(rng.choice("[]{}a,") for _ in range(rng.randint(0, 40))) for _ in range(200)]
    whole = [json_depth(t) for t in texts]
    monkeypatch.setattr(auvmission.inputs, "_DEPTH_CHUNK", chunk)
    assert [json_depth(t) for t in texts] == whole
    assert max(whole) > 3  # deep ones among them


# --- the net ---------------------------------------------------------------------------------


def test_the_net_turns_a_bug_into_one_line_and_removes_what_was_written(
    tmp_path: Path, area: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A bug planted in the PNG writer (after the mission files are written) is caught by the net,
    which names the command and the exception and removes the half-written folder."""
    from click.testing import CliRunner

    import auvmission.survey
    from cli.main import main

    def broken(*args: object, **kwargs: object) -> None:
        raise ZeroDivisionError("planted")

    monkeypatch.setattr(auvmission.survey, "certainty_png", broken)
    config = tmp_path / "m.toml"
    config.write_text(toml_text(merged()))
    out = tmp_path / "out"
    result = CliRunner().invoke(
        main, ["plan", str(area), "--config", str(config), "-o", str(out), "--no-optimize"]
    )
    assert result.exit_code == 1
    lines = result.stderr.strip().splitlines()
    assert lines[-1].startswith("Error: plan failed on an unexpected ZeroDivisionError: planted"), lines
    assert "Traceback" not in result.stderr
    assert not out.exists()
    debug = CliRunner().invoke(
        main, ["--debug", "plan", str(area), "--config", str(config), "-o", str(out), "--no-optimize"]
    )
    assert debug.exit_code == 1 and "Traceback" in debug.stderr and "ZeroDivisionError" in debug.stderr
    assert debug.stderr.strip().splitlines()[-1].startswith("Error: plan failed")


# --- heavy inputs, in a child process with its address space bounded ----------------------------

#: Bounds of a child process refusing a heavy input: its whole address space (the interpreter
#: with numpy, scipy, shapely and pyproj loaded takes about 0.7 GiB of it) and its time.
CHILD_ADDRESS_SPACE_BYTES = 2 * 1024**3
CHILD_TIMEOUT_S = 60.0


#: The child sets its own limit, then runs the CLI (no preexec_fn: the test process may have threads).
BOUNDED_CHILD = (
    "import resource, runpy, sys; "
    "resource.setrlimit(resource.RLIMIT_AS, ({0}, {0})); "
    "sys.argv[0] = 'auvmission'; "
    "runpy.run_module('auvmission', run_name='__main__')"
)


def square(lon0: float, lat0: float, side_deg: float) -> dict[str, object]:
    ring = [
        [lon0, lat0],
        [lon0 + side_deg, lat0],
        [lon0 + side_deg, lat0 + side_deg],
        [lon0, lat0 + side_deg],
    ]
    return {"type": "Polygon", "coordinates": [[*ring, ring[0]]]}


def _circle(vertices: int) -> dict[str, object]:
    angle = np.linspace(0.0, 2 * np.pi, vertices, endpoint=False)
    ring = np.column_stack([-8.76 + 0.001 * np.cos(angle), 41.2 + 0.001 * np.sin(angle)]).tolist()
    return {"type": "Polygon", "coordinates": [[*ring, ring[0]]]}


HEAVY = {
    "300-km-strip": (
        {
            "type": "Polygon",
            "coordinates": [[[-9.0, 41.2], [-5.4, 41.2], [-5.4, 41.21], [-9.0, 41.21], [-9.0, 41.2]]],
        },
        {},
        "campaign",
    ),
    "100000-vertices": (_circle(100_000), {}, "vertices"),
    "49-km-square-at-5x1-m-cells": (square(-9.2, 41.0, 0.44), {"optimizer": {"cell_m": [5.0, 1.0]}}, "cells"),
    "40-km-at-0.5-m-spacing": (
        square(-9.2, 41.0, 0.36),
        {"survey": {"spacing_m": 0.5}, "optimizer": {"cell_m": [100.0, 100.0]}},
        "transects",
    ),
    "monte-carlo-2^63": (
        {"type": "Polygon", "coordinates": [BOX]},
        {"requirements": {"monte_carlo_samples": 2**63, "observations": "monte-carlo"}},
        "monte_carlo_samples",
    ),
}


@pytest.mark.parametrize("case", list(HEAVY))
def test_heavy_inputs_are_refused_within_bounds(tmp_path: Path, case: str) -> None:
    """Each input that once ran away with time or memory is refused by a limit, in a child whose
    address space is bounded by ``CHILD_ADDRESS_SPACE_BYTES`` and time by ``CHILD_TIMEOUT_S``."""
    doc, changes, word = HEAVY[case]
    area = tmp_path / "area.geojson"
    area.write_text(json.dumps(doc))
    config = tmp_path / "mission.toml"
    config.write_text(toml_text(merged(changes)))
    out = tmp_path / "out"
    args = ["plan", str(area), "--config", str(config), "-o", str(out)]
    done = subprocess.run(
        [sys.executable, "-c", BOUNDED_CHILD.format(CHILD_ADDRESS_SPACE_BYTES), *args],
        capture_output=True,
        text=True,
        timeout=CHILD_TIMEOUT_S,
        env={**os.environ, "PYTHONPATH": str(ROOT), "AUVMISSION_NO_NET": "1"},
    )
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 1, done.stderr
    assert lines[-1].startswith("Error: ") and word in lines[-1] and "Traceback" not in done.stderr, lines
    assert not out.exists()


def test_auvmission_no_net_switches_the_net_off(tmp_path: Path, area: Path) -> None:
    """With ``AUVMISSION_NO_NET=1`` the planted bug escapes as itself (what the tests rely on)."""
    planted = (
        "import auvmission.survey as s, runpy, sys; "
        "s.certainty_png = lambda *a, **k: 1 / 0; "
        "sys.argv[0] = 'auvmission'; runpy.run_module('auvmission', run_name='__main__')"
    )
    config = tmp_path / "m.toml"
    config.write_text(toml_text(merged()))
    for flag, escapes in (("1", True), ("", False)):
        out = tmp_path / f"out{flag}"
        args = ["plan", str(area), "--config", str(config), "-o", str(out), "--no-optimize"]
        done = subprocess.run(
            [sys.executable, "-c", planted, *args],
            capture_output=True,
            text=True,
            timeout=CHILD_TIMEOUT_S,
            env={**os.environ, "PYTHONPATH": str(ROOT), "AUVMISSION_NO_NET": flag},
        )
        assert done.returncode == 1
        assert ("Traceback" in done.stderr) is escapes, done.stderr
        assert "ZeroDivisionError" in done.stderr
        assert not out.exists()  # outputs are written as a set: none before the last is ready


def test_a_csv_bathymetry_past_the_soundings_limit_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import auvmission.bathymetry

    monkeypatch.setattr(auvmission.bathymetry, "MAX_SOUNDINGS", 8)
    rows = [f"{-8.77 + 0.01 * i},{41.19 + 0.01 * j},30" for i in range(3) for j in range(3)]
    (tmp_path / "grid.csv").write_text("\n".join(rows))
    with pytest.raises(InputError, match="9 soundings, more than the limit of 8"):
        auvmission.bathymetry.read_bathymetry(tmp_path / "grid.csv")


# --- campaigns --------------------------------------------------------------------------------


def test_a_campaign_of_the_small_box_under_the_harness(tmp_path: Path, area: Path) -> None:
    """A short endurance makes the small box a campaign; planned in this process (one worker),
    with numpy raising on any floating-point error, within the harness's time and memory."""
    text = toml_text(merged({"vehicle": {"endurance_s": 500.0}, "campaign": {"vehicles": 2}}))
    outcome = plan(tmp_path, area, text, "--workers", "1")
    assert outcome.exit_code == 0, outcome.error
    summary = strict_json(outcome.stdout)
    assert summary["sorties"] >= 2 and len(summary["vehicles"]) == 2
    assert "planning a campaign" in outcome.stderr


@pytest.mark.parametrize(
    ("campaign", "words"),
    [
        ({"vehicles": 0}, ("[campaign] vehicles = 0", "[1, 1000]")),
        ({"launch": [41.2]}, ("[campaign] launch must be [lat, lon]",)),
        ({"launch": [41.2, float("nan")]}, ("[campaign] launch",)),
        ({"launch": [60.0, -8.76]}, ("[campaign] launch is", "transit there and back alone")),
        ({"turnaround_s": -1.0}, ("[campaign] turnaround_s",)),
    ],
)
def test_bad_campaign_keys_are_refused(tmp_path: Path, area: Path, campaign: dict, words: tuple) -> None:
    text = toml_text(merged({"vehicle": {"endurance_s": 500.0}, "campaign": campaign}))
    refused(plan(tmp_path, area, text, "--workers", "1"), *words)
