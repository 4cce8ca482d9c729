"""Property-based fuzzing of the mission-file readers (QGC WPL 110 ``.waypoints``, QGroundControl
``.plan``, auvmission ``.geojson``) through ``info``, ``convert``, ``evaluate`` and ``replay``,
with the CLI's last-resort net off and numpy raising on floating-point errors (see
tests/cli_harness.py for what every run must do), and issue 15's mission-file examples as named
regression tests.

Each example starts from a small planned mission written in the three formats and mutates it:
one field of a WPL line replaced by a hostile token, a node of a JSON document replaced or
deleted, or the text edited byte by byte. Example counts are bounded and derandomised.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import warnings
from functools import cache
from pathlib import Path

import pytest
from cli_harness import Outcome, run_cli, strict_json
from fuzz_strategies import HOSTILE_TOKENS, fuzz, mutated_json, mutated_text
from hypothesis import event, given
from hypothesis import strategies as st
from test_inputs import BOX, merged, run_with_timeout, toml_text

from auvmission.area import area_from_rings
from auvmission.config_file import config_from_dict
from auvmission.formats import mission_text, read_mission
from auvmission.items import Mission
from auvmission.plan import initial_plan
from auvmission.surfacing import greedy_surfacings

#: Tokens put in place of one field of a WPL line.
WPL_TOKENS = [
    "inf",
    "-inf",
    "nan",
    "NaN",
    "1e999",
    "1" * 5000,
    "-1",
    "2147483648",
    "1e308",
    "0.5",
    "",
    "x",
    "0x10",
]


@cache
def small_mission() -> Mission:
    """Four transects over the small box with greedy surfacings (ArduSub profile)."""
    config = config_from_dict(merged())
    plan = initial_plan(area_from_rings([(list(map(tuple, BOX)), [])]), config)
    return plan.with_surfacings(greedy_surfacings(plan)).mission()


def text_of(suffix: str) -> str:
    return mission_text(small_mission(), suffix, cruise_speed_mps=1.5)


@st.composite
def waypoints_file(draw: st.DrawFn) -> str:
    """The small mission as .waypoints with a field replaced, or its text mutated."""
    text = text_of(".waypoints")
    if draw(st.integers(0, 3)) == 0:
        return draw(mutated_text(text))
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 2))):
        row = draw(st.integers(1, len(lines) - 1))
        fields = lines[row].split("\t")
        column = draw(st.integers(0, len(fields) - 1))
        fields[column] = draw(st.sampled_from(WPL_TOKENS + HOSTILE_TOKENS[:8]))
        lines[row] = "\t".join(fields)
    return "\n".join(lines) + "\n"


@st.composite
def json_mission_file(draw: st.DrawFn, suffix: str) -> str:
    """The small mission as .plan or .geojson with a node replaced or deleted, or its text mutated."""
    text = text_of(suffix)
    if draw(st.integers(0, 3)) == 0:
        return draw(mutated_text(text))
    return draw(mutated_json(json.loads(text)))


def quiet_read(path: Path) -> Mission:
    """A mission read as the CLI reads it (its warnings shown as lines, not raised)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_mission(path)


def check_mission_commands(suffix: str, text: str, command: str) -> None:
    """Run ``info`` and ``convert`` (to the two other formats), then ``evaluate`` or ``replay``,
    on a mission file and check each outcome."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = folder / f"mission{suffix}"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        area = folder / "area.geojson"
        area.write_text(json.dumps({"type": "Polygon", "coordinates": [BOX]}))
        config = folder / "mission.toml"
        config.write_text(toml_text(merged()))
        info = run_cli("info", path, "--config", config, "--json")
        event(f"info exit {info.exit_code}")
        if info.exit_code == 0:
            summary = strict_json(info.stdout)
            assert isinstance(summary, dict) and summary["items"] >= 1
        for target in {".waypoints", ".plan", ".geojson"} - {suffix}:
            out = folder / f"converted{target}"
            converted = run_cli("convert", path, out, outputs=(out,))
            if converted.exit_code == 0:  # what was written reads back, item for item
                source, again = quiet_read(path), quiet_read(out)
                assert len(again) == len(source)
                for a, b in zip(source.all_items, again.all_items, strict=True):
                    assert (a.command, a.frame) == (b.command, b.frame)
        args: tuple[str | Path, ...] = ("--area", area, "--config", config, "--json")
        if command == "evaluate":
            maps = folder / "maps"
            result = run_cli(
                "evaluate", path, *args, "--observations", "independent", "-o", maps, outputs=(maps,)
            )
            if result.exit_code == 0:
                assert (maps / "certainty.asc").is_file() and (maps / "certainty.png").is_file()
        else:
            result = run_cli("replay", path, *args, "--runs", "5", "--workers", "1")
        event(f"{command} exit {result.exit_code}")
        if result.exit_code == 0:
            document = strict_json(result.stdout)
            assert isinstance(document, dict) and 0.0 <= document["mean"] <= 1.0


commands = st.sampled_from(["evaluate", "replay"])


@fuzz(30)
@given(text=waypoints_file(), command=commands)
def test_fuzz_waypoints(text: str, command: str) -> None:
    check_mission_commands(".waypoints", text, command)


@fuzz(25)
@given(text=json_mission_file(".plan"), command=commands)
def test_fuzz_plan_files(text: str, command: str) -> None:
    check_mission_commands(".plan", text, command)


@fuzz(25)
@given(text=json_mission_file(".geojson"), command=commands)
def test_fuzz_geojson_missions(text: str, command: str) -> None:
    check_mission_commands(".geojson", text, command)


# --- issue 15's mission-file examples ----------------------------------------------------------


def mission_run(tmp_path: Path, suffix: str, text: str, *args: str) -> tuple[Outcome, Path]:
    path = tmp_path / f"mission{suffix}"
    path.write_text(text)
    out = tmp_path / ("out.plan" if suffix != ".plan" else "out.waypoints")
    return run_cli("convert", path, out, *args, outputs=(out,)), out


def wpl_with(row: int, column: int, token: str) -> str:
    lines = text_of(".waypoints").splitlines()
    fields = lines[row].split("\t")
    fields[column] = token
    lines[row] = "\t".join(fields)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("token", ["inf", "1e999", "1" * 5000], ids=["inf", "1e999", "5000-digits"])
@pytest.mark.parametrize("column", [0, 1, 2, 3], ids=["seq", "current", "frame", "command"])
def test_a_wpl_integer_field_that_is_not_an_integer_is_refused(
    tmp_path: Path, column: int, token: str
) -> None:
    outcome, _ = mission_run(tmp_path, ".waypoints", wpl_with(2, column, token))
    assert outcome.exit_code == 1 and "line 3" in outcome.error, outcome.error


@pytest.mark.parametrize(
    ("suffix", "key"),
    [
        (".plan", "Altitude"),
        (".plan", "AltitudeMode"),
        (".plan", "AMSLAltAboveTerrain"),
        (".geojson", "coordinates"),
    ],
)
def test_a_number_no_float_holds_in_a_compared_field_is_no_crash(
    tmp_path: Path, suffix: str, key: str
) -> None:
    """Found by an audit: a 401-digit integer as a .plan item's Altitude, AltitudeMode or
    AMSLAltAboveTerrain (which are only compared with what is read), or as a GeoJSON point's
    longitude, reached the last-resort handler (OverflowError)."""
    data = json.loads(text_of(suffix))
    huge = 10**400
    if suffix == ".plan":
        item = data["mission"]["items"][1]
        item[key] = huge
        if key == "AMSLAltAboveTerrain":
            item["AltitudeMode"] = 3
    else:
        feature = next(f for f in data["features"] if (f.get("geometry") or {}).get("type") == "Point")
        feature["geometry"]["coordinates"][0] = huge
    outcome, _ = mission_run(tmp_path, suffix, json.dumps(data))
    assert "unexpected" not in outcome.error and "Traceback" not in outcome.error, outcome.error
    assert outcome.exit_code in (0, 1)


@pytest.mark.parametrize("column", [4, 5, 6, 7], ids=["param1", "param2", "param3", "param4"])
@pytest.mark.parametrize("target", [".plan", ".geojson"])
def test_a_wpl_nan_param_is_refused_or_kept_as_nan(tmp_path: Path, column: int, target: str) -> None:
    """A NaN param once became 0.0 on the way through convert (a value the file never held).
    It is refused, or kept as NaN (MAVLink's "unchanged") in the file written."""
    source = tmp_path / "mission.waypoints"
    source.write_text(wpl_with(2, column, "nan"))
    out = tmp_path / f"out{target}"
    outcome = run_cli("convert", source, out, outputs=(out,))
    if outcome.exit_code == 1:
        assert "NaN" in outcome.error or "nan" in outcome.error, outcome.error
    else:
        item = quiet_read(out).all_items[1]  # file line 2 is seq 1
        assert math.isnan(item.params[column - 4]), item.params


def plan_with_items(items: object) -> str:
    doc = json.loads(text_of(".plan"))
    doc["mission"]["items"] = items
    return json.dumps(doc)


@pytest.mark.parametrize(
    "items",
    [True, 5, float("nan"), None, False, 0, "items", {"type": "SimpleItem"}],
    ids=["true", "number", "NaN", "null", "false", "zero", "string", "object"],
)
def test_a_plan_whose_items_is_not_a_list_is_refused(tmp_path: Path, items: object) -> None:
    outcome, out = mission_run(tmp_path, ".plan", plan_with_items(items))
    assert outcome.exit_code == 1, outcome.stderr
    assert "items" in outcome.error, outcome.error
    assert not out.exists()


def test_a_plan_with_an_empty_item_list_converts_to_a_mission_of_home_only(tmp_path: Path) -> None:
    outcome, out = mission_run(tmp_path, ".plan", plan_with_items([]))
    assert outcome.exit_code == 0, outcome.stderr
    assert len(read_mission(out)) == 1


@pytest.mark.parametrize("suffix", [".waypoints", ".plan", ".geojson"])
def test_a_fifo_as_mission_is_refused_instead_of_hanging(tmp_path: Path, suffix: str) -> None:
    fifo = tmp_path / f"fifo{suffix}"
    os.mkfifo(fifo)
    try:
        done = run_with_timeout("info", fifo, timeout_s=10.0)
    except Exception as exc:  # subprocess.TimeoutExpired: the reader blocked on the FIFO
        pytest.fail(f"info on a FIFO did not return: {type(exc).__name__}")
    assert done.returncode == 1 and "FIFO" in done.stderr and "Traceback" not in done.stderr, done.stderr


@pytest.mark.parametrize("suffix", [".waypoints", ".plan", ".geojson"])
def test_a_latin1_mission_is_refused_by_name(tmp_path: Path, suffix: str) -> None:
    text = text_of(suffix)
    text = text.replace("QGC WPL 110", "QGC WPL 110 \xe9", 1) if suffix == ".waypoints" else " \xe9" + text
    path = tmp_path / f"m{suffix}"
    path.write_bytes(text.encode("latin-1"))
    outcome = run_cli("info", path)
    assert outcome.exit_code == 1 and path.name in outcome.error, outcome.error


@pytest.mark.parametrize("suffix", [".plan", ".geojson"])
def test_a_json_mission_nested_100000_deep_is_refused(tmp_path: Path, suffix: str) -> None:
    path = tmp_path / f"m{suffix}"
    path.write_text('{"a": ' + "[" * 100_000 + "]" * 100_000 + "}")
    outcome = run_cli("info", path)
    assert outcome.exit_code == 1 and path.name in outcome.error, outcome.error


def test_a_geojson_mission_without_home_is_not_converted_into_another_mission(tmp_path: Path) -> None:
    """Found by the fuzz: with the seq-0 feature deleted, DO_CHANGE_SPEED was read as home and
    written to a .plan as a NAV_WAYPOINT home at (0, 0). Refuse it, or keep every item."""
    doc = json.loads(text_of(".geojson"))
    doc["features"] = [f for f in doc["features"] if f["properties"].get("seq") != 0]
    source = tmp_path / "m.geojson"
    source.write_text(json.dumps(doc))
    out = tmp_path / "m.plan"
    outcome = run_cli("convert", source, out, outputs=(out,))
    if outcome.exit_code == 0:
        before, after = read_mission(source), read_mission(out)
        assert [(i.command, i.frame) for i in before.all_items] == [
            (i.command, i.frame) for i in after.all_items
        ]
