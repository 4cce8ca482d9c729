"""Property-based fuzzing of the planner's inputs through the CLI: mutated mission files (TOML),
areas in all four formats (GeoJSON, KML, WKT, CSV) and bathymetry grids (.asc, CSV), each run as
``plan --no-optimize --json`` with the last-resort net off and numpy raising on floating-point
errors.

Every run must end as the README promises (tests/cli_harness.py): exit 0 with a mission that reads
back and strict JSON on stdout, or exit 1 with one ``Error:`` line and nothing written, within
``cli_harness.TIME_LIMIT_S`` seconds and ``cli_harness.MEMORY_LIMIT_BYTES`` bytes of Python and
numpy allocations (tracemalloc). Example counts are bounded and derandomised: CI runs the same
examples every time, in about a minute on this project's machine.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tempfile
from functools import cache
from pathlib import Path
from typing import Any

from cli_harness import Outcome, run_cli, strict_json
from fuzz_strategies import (
    EDGE_NUMBERS,
    fuzz,
    hostile_numbers,
    hostile_values,
    mutated_json,
    mutated_text,
)
from hypothesis import event, given
from hypothesis import strategies as st
from test_inputs import ASC, BOX, merged, toml_text

from auvmission.area import area_from_rings
from auvmission.config import MissionConfig
from auvmission.config_file import config_from_dict
from auvmission.config_ranges import RANGES
from auvmission.formats import mission_text, read_mission
from auvmission.plan import initial_plan

#: In-range values are drawn from these narrower ranges where the full range would make a run of
#: the fuzz slow (fine cells, narrow spacings, many samples); the full ranges are tested at their
#: ends in test_inputs.py.
QUICK = {
    ("survey", "spacing_m"): (15.0, 10_000.0),
    ("optimizer", "cell_m"): (4.0, 10_000.0),
    ("requirements", "monte_carlo_samples"): (1, 200),
    ("optimizer", "iterations"): (0, 50),
    ("campaign", "vehicles"): (1, 5),
}

CHOICES = {
    "angle_deg": ["auto", "north", "AUTO"],
    "start_corner": ["sw", "se", "nw", "ne", "SW", "x"],
    # found when a new key moved the draws: these two choices had no values here (a KeyError)
    "altitude_frame": ["depth", "terrain", "sky"],
    "objective": ["time", "certainty", "shortest"],
    "profile": ["ardusub", "generic", "px4"],
    "model": ["ins", "lbl", "gps"],
    "lrc": ["inverse-cube", "definite-range", "table", "cube"],
    "observations": ["correlated", "independent", "monte-carlo", "mc"],
    "method": ["anneal", "none", "greedy"],
    "sonar_legs": ["parallel", "all", "none"],
    "crs": ["", "EPSG:32629", "EPSG:3857", "EPSG:4326", "EPSG:32601", "+proj=utm +zone=29", "nonsense"],
    "bathymetry_crs": ["", "EPSG:4326", "EPSG:32629", "nonsense"],
    "bathymetry": ["", "missing.asc", "grid.txt", "/", "."],
    # the small box is near 41.2 N, 8.76 W: beside it, a few km off, an ocean away, and wrong shapes
    "launch": [[41.2, -8.76], [41.25, -8.7], [10.0, 100.0], [95.0, 0.0], [41.2], "port", [[1, 2], 3]],
}

SECTIONS = {
    name: [f.name for f in dataclasses.fields(type(getattr(MissionConfig(), name)))]
    for name in ("survey", "vehicle", "navigation", "sensor", "requirements", "optimizer", "campaign")
}


def in_range(section: str, key: str) -> st.SearchStrategy[Any]:
    """A valid value of a key (from its quick range when it has one)."""
    if key in CHOICES:
        return st.sampled_from(CHOICES[key])
    if key == "table":
        rows = st.lists(st.tuples(st.floats(0, 200), st.floats(0, 1)), min_size=2, max_size=6)
        return rows.map(lambda r: [[x, p] for x, p in sorted(r)])
    valid = RANGES[section][key]
    low, high = QUICK.get((section, key), (valid.low, valid.high))
    if isinstance(valid.low, int) and isinstance(valid.high, int):
        return st.integers(int(low), int(high))
    values = st.floats(low, high, exclude_min=valid.low_open, exclude_max=valid.high_open)
    return st.lists(values, min_size=2, max_size=2) if key == "cell_m" else values


@st.composite
def mission_file(draw: st.DrawFn) -> str:
    """The small mission file with one to four keys changed, or its text mutated."""
    data = merged()
    if draw(st.integers(0, 4)) == 0:
        return draw(mutated_text(toml_text(data)))
    for _ in range(draw(st.integers(1, 4))):
        section = draw(st.sampled_from(sorted(SECTIONS)))
        key = draw(st.sampled_from(SECTIONS[section]))
        kind = draw(st.sampled_from(["valid", "valid", "edge", "edge", "number", "type"]))
        if kind == "valid":
            value = draw(in_range(section, key))
        elif kind == "edge":
            value = draw(st.sampled_from(EDGE_NUMBERS))
            value = [value, 1.0] if key == "cell_m" and draw(st.booleans()) else value
        elif kind == "number":
            value = draw(hostile_numbers)
        else:
            value = draw(hostile_values)
        data.setdefault(section, {})[key] = value
    if draw(st.integers(0, 29)) == 0:
        data.setdefault(draw(st.sampled_from(["survey", "extra"])), {})["unknown_key"] = 1
    return toml_text(data)


def check_plan(outcome: Outcome, out: Path) -> None:
    """A successful plan wrote a mission that reads back and a report matching stdout."""
    if outcome.exit_code != 0:
        return
    report = strict_json(outcome.stdout)
    assert isinstance(report, dict)
    if "campaign_s" in report:  # a campaign: its summary, and each sortie's mission reads back
        assert strict_json((out / "campaign.json").read_text()) == report
        for v in report["vehicles"]:
            for row in v["sorties"]:
                assert len(read_mission(out / row["sortie"] / "mission.waypoints")) == row["items"]
        return
    assert report["transects"] >= 1
    mission = read_mission(out / "mission.waypoints")
    assert len(mission) == report["items"]
    assert strict_json((out / "report.json").read_text()) == report
    for item in mission.all_items:
        assert all(math.isfinite(v) for v in (item.lat_deg, item.lon_deg, item.alt_m, *item.params))


def plan_in(folder: Path, area: Path, config_text: str | None = None) -> None:
    config = folder / "mission.toml"
    config.write_text(config_text if config_text is not None else toml_text(merged()))
    out = folder / "out"
    outcome = run_cli(
        "plan",
        area,
        "--config",
        config,
        "-o",
        out,
        "--no-optimize",
        "--workers",
        "1",
        "--json",
        outputs=(out,),
    )
    event(f"exit {outcome.exit_code}")
    check_plan(outcome, out)


@cache
def small_waypoints() -> str:
    """The small box's uniform mission (no surfacing) as .waypoints."""
    config = config_from_dict(merged())
    plan = initial_plan(area_from_rings([(list(map(tuple, BOX)), [])]), config)
    return mission_text(plan.mission(), ".waypoints", cruise_speed_mps=1.5)


def check_map(outcome: Outcome) -> None:
    """A successful evaluate or replay printed a map summary in strict JSON."""
    if outcome.exit_code == 0:
        document = strict_json(outcome.stdout)
        assert isinstance(document, dict) and 0.0 <= document["mean"] <= 1.0


@fuzz(45)
@given(text=mission_file(), command=st.sampled_from(["plan", "plan", "evaluate", "replay"]))
def test_fuzz_mission_files(text: str, command: str) -> None:
    """A mutated mission file planned, or used to evaluate and replay the small mission."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "grid.asc").write_text(ASC)
        area = folder / "area.geojson"
        area.write_text(json.dumps({"type": "Polygon", "coordinates": [BOX]}))
        if command == "plan":
            plan_in(folder, area, text)
            return
        (folder / "mission.toml").write_text(text)
        mission = folder / "mission.waypoints"
        mission.write_text(small_waypoints())
        extra = ("--runs", "5", "--workers", "1") if command == "replay" else ()
        outcome = run_cli(
            command, mission, "--area", area, "--config", folder / "mission.toml", "--json", *extra
        )
        event(f"{command} exit {outcome.exit_code}")
        check_map(outcome)


OPTION_VALUES = st.one_of(
    st.sampled_from(["0", "-1", "1", "5", "nan", "inf", "-inf", "1e999", "1e-308", "2147483648", "", "x"]),
    st.sampled_from(["9223372036854775808", "1" * 400, "100000000000", "0.5"]),
)


@st.composite
def command_line(draw: st.DrawFn) -> tuple[str, list[str]]:
    """A command on the small mission with hostile option values."""
    command = draw(st.sampled_from(["evaluate", "replay", "convert"]))
    if command == "convert":
        return command, ["--speed", draw(OPTION_VALUES)]
    if command == "evaluate":
        samples = ["--samples", draw(OPTION_VALUES)] if draw(st.booleans()) else []
        mode = draw(st.sampled_from(["independent", "correlated", "monte-carlo", "bayes"]))
        return command, ["--observations", mode, *samples]
    return command, [
        "--runs",
        draw(st.one_of(OPTION_VALUES, st.just("3"))),
        "--seed",
        draw(OPTION_VALUES),
        "--workers",
        draw(st.sampled_from(["1", "0", "-1", "x"])),
    ]


@fuzz(30)
@given(case=command_line())
def test_fuzz_command_options(case: tuple[str, list[str]]) -> None:
    """Option values of the wrong type or out of range are bad input: one ``Error:`` line and
    exit 1 (never click's usage, exit 2); nothing else happens."""
    command, options = case
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        area = folder / "area.geojson"
        area.write_text(json.dumps({"type": "Polygon", "coordinates": [BOX]}))
        config = folder / "mission.toml"
        config.write_text(toml_text(merged({"requirements": {"monte_carlo_samples": 50}})))
        mission = folder / "mission.waypoints"
        mission.write_text(small_waypoints())
        if command == "convert":
            out = folder / "out.plan"
            outcome = run_cli("convert", mission, out, *options, outputs=(out,))
            if outcome.exit_code == 0:
                assert strict_json(out.read_text())
        else:
            args = (mission, "--area", area, "--config", config, "--json", *options)
            outcome = run_cli(command, *args, time_limit_s=60.0)
            check_map(outcome)
        event(f"{command} exit {outcome.exit_code}")


# --- areas -----------------------------------------------------------------------------------

METRES_PER_DEGREE = 111_195.0


@st.composite
def polygon(draw: st.DrawFn) -> tuple[list[tuple[float, float]], list[list[tuple[float, float]]]]:
    """A convex polygon of 50 to 400 m anywhere UTM reaches, sometimes with a hole (lon, lat)."""
    lon0 = draw(st.floats(-179.9, 179.9))
    lat0 = draw(st.floats(-79.5, 83.5))
    radius_m = draw(st.floats(50.0, 400.0))
    count = draw(st.integers(3, 9))
    angles = sorted(
        draw(st.lists(st.floats(0, 2 * math.pi, exclude_max=True), min_size=count, max_size=count))
    )
    scale_lon = METRES_PER_DEGREE * math.cos(math.radians(lat0))

    def ring(r_m: float, angles: list[float]) -> list[tuple[float, float]]:
        pts = [
            (lon0 + r_m * math.cos(a) / scale_lon, lat0 + r_m * math.sin(a) / METRES_PER_DEGREE)
            for a in angles
        ]
        return [*pts, pts[0]]

    holes = []
    if draw(st.booleans()):
        holes.append(ring(radius_m * 0.2, [0.0, 2.0, 4.0]))
    return ring(radius_m, angles), holes


def geojson_doc(exterior: list, holes: list, wrapper: str) -> dict[str, Any]:
    geometry: dict[str, Any] = {"type": "Polygon", "coordinates": [exterior, *holes]}
    if wrapper == "MultiPolygon":
        return {"type": "MultiPolygon", "coordinates": [geometry["coordinates"]]}
    if wrapper == "Feature":
        return {"type": "Feature", "properties": {}, "geometry": geometry}
    if wrapper == "FeatureCollection":
        return {
            "type": "FeatureCollection",
            "features": [{"type": "Feature", "properties": {}, "geometry": geometry}],
        }
    if wrapper == "GeometryCollection":
        return {"type": "GeometryCollection", "geometries": [geometry]}
    return geometry


def kml_text(exterior: list, holes: list) -> str:
    def coords(ring: list) -> str:
        return " ".join(f"{lon!r},{lat!r},0" for lon, lat in ring)

    inner = "".join(
        f"<innerBoundaryIs><LinearRing><coordinates>{coords(h)}</coordinates></LinearRing></innerBoundaryIs>"
        for h in holes
    )
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n<kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
        "<Placemark><Polygon><outerBoundaryIs><LinearRing><coordinates>"
        f"{coords(exterior)}</coordinates></LinearRing></outerBoundaryIs>{inner}</Polygon></Placemark>"
        "</Document></kml>\n"
    )


def wkt_text(exterior: list, holes: list) -> str:
    rings = ", ".join("(" + ", ".join(f"{lon!r} {lat!r}" for lon, lat in r) + ")" for r in [exterior, *holes])
    return f"POLYGON ({rings})\n"


def csv_text(exterior: list, header: bool) -> str:
    rows = (["lat,lon"] if header else []) + [f"{lat!r},{lon!r}" for lon, lat in exterior]
    return "\n".join(rows) + "\n"


@st.composite
def area_file(draw: st.DrawFn) -> tuple[str, str]:
    """(suffix, text) of an area in one of the four formats, mutated or (sometimes) intact."""
    exterior, holes = draw(polygon())
    kind = draw(st.sampled_from(["geojson", "kml", "wkt", "csv"]))
    mutate = draw(st.integers(0, 5)) > 0
    if kind == "geojson":
        wrapper = draw(
            st.sampled_from(["Polygon", "MultiPolygon", "Feature", "FeatureCollection", "GeometryCollection"])
        )
        doc = geojson_doc(exterior, holes, wrapper)
        if not mutate:
            return ".geojson", json.dumps(doc)
        if draw(st.booleans()):
            return ".geojson", draw(mutated_json(doc))
        return ".geojson", draw(mutated_text(json.dumps(doc)))
    text = {
        "kml": lambda: kml_text(exterior, holes),
        "wkt": lambda: wkt_text(exterior, holes),
        "csv": lambda: csv_text(exterior, draw(st.booleans())),
    }[kind]()
    return f".{kind}", draw(mutated_text(text)) if mutate else text


@fuzz(60)
@given(area=area_file())
def test_fuzz_areas(area: tuple[str, str]) -> None:
    suffix, text = area
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = folder / f"area{suffix}"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        plan_in(folder, path)


# --- bathymetry ------------------------------------------------------------------------------


def csv_grid() -> str:
    rows = ["x,y,depth"] + [
        f"{-8.7700 + 0.01 * i:.4f},{41.1950 + 0.01 * j:.4f},{30 + i}" for i in range(4) for j in range(4)
    ]
    return "\n".join(rows) + "\n"


@st.composite
def bathymetry_case(draw: st.DrawFn) -> tuple[str, str, str]:
    """(file name, grid text, mission file text): a grid under the small area, mutated, planned at
    a fixed depth or at an altitude above the seabed."""
    name, text = draw(st.sampled_from([("grid.asc", ASC), ("grid.csv", csv_grid())]))
    if draw(st.integers(0, 5)) > 0:
        text = draw(mutated_text(text))
    survey: dict[str, object] = {"bathymetry": name}
    if draw(st.booleans()):
        survey["altitude_m"] = draw(st.sampled_from([1.0, 5.0, 25.0]))
    else:
        survey["depth_m"] = draw(st.sampled_from([5.0, 29.5, 40.0]))
    return name, text, toml_text(merged({"survey": survey}))


@fuzz(30)
@given(case=bathymetry_case())
def test_fuzz_bathymetry(case: tuple[str, str, str]) -> None:
    name, text, config = case
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / name).write_text(text, encoding="utf-8", errors="surrogatepass")
        (folder / "area.geojson").write_text(json.dumps({"type": "Polygon", "coordinates": [BOX]}))
        plan_in(folder, folder / "area.geojson", config)
