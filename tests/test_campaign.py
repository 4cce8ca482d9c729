"""Campaigns: an area one sortie cannot hold, planned as sorties on Dask and read back.

The quick mission file is the reference scenario with a one-hour-ish endurance (the reference
mission takes about an hour: it needs three sorties), a short search and coarse cells.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner
from dask_cluster import DaskCluster
from pymavlink import mavwp
from pyproj import Geod

from auvmission.area import read_area
from auvmission.blocks import cut_blocks
from auvmission.campaign import plan_campaign
from auvmission.campaign_folder import read_campaign
from auvmission.config_file import load_config
from auvmission.navigation import navigation_model
from auvmission.plan import initial_plan
from auvmission.timeline import build_timeline, combine_timelines
from auvmission.timeline_queries import last_look_tau_s, sonar_legs
from cli.main import main

ROOT = Path(__file__).resolve().parent.parent
AREA = ROOT / "samples" / "reference" / "area.geojson"
REFERENCE = (ROOT / "samples" / "reference" / "mission.toml").read_text()
SORTIE_FILES = {"mission.waypoints", "mission.plan", "mission.geojson", "mission.kml", "report.json"}


def quick_toml(tmp: Path, extra: str = "", **vehicle: float) -> Path:
    text = REFERENCE
    changes = {"endurance_s": 2400.0, **vehicle}
    for key, value in changes.items():
        text = re.sub(rf"^{key} = .*$", f"{key} = {value!r}", text, flags=re.M)
    text = re.sub(r"^iterations = .*$", "iterations = 200", text, flags=re.M)
    text = re.sub(r"^cell_m = .*$", "cell_m = [10.0, 2.0]", text, flags=re.M)
    path = tmp / "quick.toml"
    path.write_text(text + extra)
    return path


def run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args), catch_exceptions=False)
    return result.exit_code, result.stdout, result.stderr


def files_of(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


LAUNCH = (
    "\n[campaign]\nvehicles = 2\nlaunch = [41.2000, -8.7560]\ntransit_speed_mps = 1.5\nturnaround_s = 900.0\n"
)


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    tmp = tmp_path_factory.mktemp("campaign")
    config = quick_toml(tmp, LAUNCH)
    out = tmp / "out"
    code, stdout, stderr = run(
        "plan", str(AREA), "--config", str(config), "-o", str(out), "--workers", "2", "--json"
    )
    assert code == 0, stderr
    return {"tmp": tmp, "config": config, "out": out, "stdout": stdout, "stderr": stderr}


def test_plan_switches_to_a_campaign_and_says_so(planned: dict) -> None:
    # found by an audit: the reason named no limit (the sweep's 59 items against 30)
    assert re.search(
        r"does not fit one sortie: [^\n]*, beyond the usable [^\n]*: planning a campaign", planned["stderr"]
    )
    assert re.search(r"Campaign: \d+ of \d+ blocks planned", planned["stderr"])
    out: Path = planned["out"]
    summary = json.loads(planned["stdout"])
    assert summary == json.loads((out / "campaign.json").read_text())
    assert summary["sorties"] >= 2
    names = sorted(row["sortie"] for v in summary["vehicles"] for row in v["sorties"])
    assert names == [f"sortie-{k:02d}" for k in range(1, summary["sorties"] + 1)]
    # the error along the track the maps leave out: the sorties' largest, said on stderr too
    along = summary["along_track"]
    sorties = [json.loads((out / n / "report.json").read_text())["along_track"] for n in names]
    assert along["line_end_sigma_m"] == max(a["line_end_sigma_m"] for a in sorties) > 0.0
    assert along["inner_surfacings"] == sum(a["inner_surfacings"] for a in sorties)
    assert along["covered"] is False and "Note: the maps leave out the navigation error" in planned["stderr"]
    top = {p.name for p in out.iterdir()}
    assert {"campaign.json", "campaign.geojson", "certainty.png", *names} == top
    for name in names:
        assert SORTIE_FILES <= {p.name for p in (out / name).iterdir()}


def test_every_sortie_fits_its_budgets_with_the_transits(planned: dict) -> None:
    out: Path = planned["out"]
    config = load_config(planned["config"])
    vehicle = config.vehicle
    summary = json.loads((out / "campaign.json").read_text())
    geod = Geod(ellps="WGS84")
    lat0, lon0 = config.campaign.launch
    for v in summary["vehicles"]:
        t = 0.0
        for row in v["sorties"]:
            # the vehicle's sorties follow each other with the turnaround between them
            assert row["start_s"] == pytest.approx(t, abs=2e-3)
            t = row["start_s"] + row["duration_s"] + config.campaign.turnaround_s
            assert row["duration_s"] <= vehicle.usable_endurance_s
            assert row["energy_wh"] <= vehicle.usable_battery_wh
            assert row["items"] <= vehicle.max_mission_items
            assert row["duration_s"] == pytest.approx(
                row["mission_s"] + row["transit_out_s"] + row["transit_back_s"], abs=1e-2
            )
            wp = mavwp.MAVWPLoader()
            assert wp.load(str(out / row["sortie"] / "mission.waypoints")) == row["items"]
            first = wp.wp(0)  # home: where the sortie starts, on the surface with a fix
            _, _, metres = geod.inv(lon0, lat0, first.y, first.x)
            assert row["transit_out_s"] == pytest.approx(metres / 1.5, rel=2e-3)
            report = json.loads((out / row["sortie"] / "report.json").read_text())
            assert report["sortie"]["vehicle"] == v["vehicle"]
            assert report["items"] == row["items"]
        assert v["end_s"] == pytest.approx(t - config.campaign.turnaround_s, abs=2e-3)
    assert summary["campaign_s"] == pytest.approx(max(v["end_s"] for v in summary["vehicles"]))
    # two vehicles: shorter than one flying everything
    one = sum(r["duration_s"] for v in summary["vehicles"] for r in v["sorties"])
    assert summary["campaign_s"] < one


def test_no_sonar_leg_passes_max_sigma_and_the_whole_area_meets_the_requirement(planned: dict) -> None:
    out: Path = planned["out"]
    config = load_config(planned["config"])
    area = read_area(AREA)
    folder = read_campaign(out)
    plan = initial_plan(area, config)
    model = navigation_model(config.navigation)
    for path in folder.sortie_paths:
        from auvmission.formats import read_mission

        tl = build_timeline(read_mission(path), plan.projection, config.vehicle)
        sonar = sonar_legs(tl, "parallel")
        tau = last_look_tau_s(tl, config.optimizer.cell_m[0] / 2.0)  # the replay's rule
        assert float(model.sigma(tau[sonar]).max()) <= config.navigation.max_sigma_m + 1e-6
    summary = json.loads((out / "campaign.json").read_text())
    cert = summary["certainty"]
    assert cert["met"] and summary["requirement"]["met"]
    assert cert["min_ratio"] <= config.requirements.max_min_ratio
    # evaluate reads the folder: the same map from the written files
    code, stdout, stderr = run("evaluate", str(out), "--json")
    assert code == 0, stderr
    evaluated = json.loads(stdout)
    assert evaluated["cells"] == cert["cells"]
    assert evaluated["min_ratio"] == pytest.approx(cert["min_ratio"], abs=2.0 / cert["cells"])
    assert evaluated["mean"] == pytest.approx(cert["mean"], abs=1e-5)


def test_the_map_across_seams_is_the_sorties_flown_independently(planned: dict) -> None:
    """The combined timeline keeps each sortie's dives apart: its dive count is the sum, and each
    dive's fix and segments are the sortie's own, shifted in time."""
    folder = read_campaign(planned["out"])
    config = folder.config
    plan = initial_plan(folder.area, config)
    from auvmission.formats import read_mission

    parts = [build_timeline(read_mission(p), plan.projection, config.vehicle) for p in folder.sortie_paths]
    tl = combine_timelines(parts)
    assert len(tl.fix_time_s) == sum(len(p.fix_time_s) for p in parts)
    assert np.all(np.diff(tl.t0_s) >= 0)
    start = 0
    for p in parts:
        n = len(p.t0_s)
        tau = tl.t0_s[start : start + n] - tl.fix_time_s[tl.dive[start : start + n]]
        np.testing.assert_allclose(tau, p.tau0_s(), atol=1e-9)
        start += n


def test_info_and_replay_read_a_campaign_folder(planned: dict) -> None:
    out: Path = planned["out"]
    summary = json.loads((out / "campaign.json").read_text())
    code, stdout, stderr = run("info", str(out), "--json")
    assert code == 0, stderr
    info = json.loads(stdout)
    assert info["sorties"] == summary["sorties"]
    assert info["items"] == sum(r["items"] for v in summary["vehicles"] for r in v["sorties"])
    assert info["campaign_s"] == summary["campaign_s"]
    code, stdout, stderr = run("replay", str(out), "--runs", "100", "--workers", "1", "--json")
    assert code == 0, stderr
    replayed = json.loads(stdout)
    assert replayed["cells"] == summary["certainty"]["cells"]
    # every sortie starts from a fix of its own: those are not counted, as campaign.json does not
    fixes = sum(r["fixes"] for v in summary["vehicles"] for r in v["sorties"])
    assert replayed["fixes"] == info["fixes"] == fixes, (replayed["fixes"], info["fixes"], fixes)
    # the sorties' own time and energy, with nothing between them (found by an audit: a second
    # was added per sortie, to the time, the energy and the longest time between fixes)
    assert replayed["duration_s"] == pytest.approx(info["duration_s"], abs=1e-3)
    assert replayed["energy_wh"] == pytest.approx(info["energy_wh"], abs=1e-3)
    longest = []
    for row in info["missions"]:
        args = ["--area", str(AREA), "--config", str(planned["config"]), "--runs", "10", "--workers", "1"]
        code, one, _ = run("replay", row["file"], *args, "--json")
        longest.append(json.loads(one)["max_time_between_fixes_s"])
    assert replayed["max_time_between_fixes_s"] == pytest.approx(max(longest), abs=1e-6)
    assert replayed["max_sigma_m"] <= load_config(planned["config"]).navigation.max_sigma_m + 1e-6
    assert not [b for b in replayed["check"]["broken"] if "takes" in b or "Wh" in b]
    assert replayed["calibration"]["correlated"]["mean_abs_difference"] < 5e-3


@pytest.mark.parametrize(
    ("area", "why"),
    [
        ({"type": "Point", "coordinates": [-8.76, 41.2]}, "is not a GeoJSON Polygon or MultiPolygon"),
        ({"type": "Polygon"}, "are not those of a Polygon"),
        ({"type": "Blob"}, "is not a GeoJSON Polygon or MultiPolygon"),
        ({"type": "Polygon", "coordinates": "x"}, "are not those of a Polygon"),
    ],
    ids=["point", "no-coordinates", "unknown-type", "string-coordinates"],
)
@pytest.mark.parametrize("verb", ["info", "evaluate"])
def test_a_damaged_campaign_area_is_one_line(
    planned: dict, tmp_path: Path, area: dict, why: str, verb: str
) -> None:
    """Found by an audit: a campaign.json whose ``area`` is not a polygon reached the last-resort
    handler (AttributeError, KeyError, GeometryTypeError, ValueError)."""
    import shutil

    folder = tmp_path / "damaged"
    shutil.copytree(planned["out"], folder)
    summary = json.loads((folder / "campaign.json").read_text())
    summary["area"] = area
    (folder / "campaign.json").write_text(json.dumps(summary))
    code, stdout, stderr = run(verb, str(folder), "--json")
    assert code == 1 and stdout == "", stderr
    assert why in stderr and len(stderr.strip().splitlines()) == 1, stderr


def test_campaign_geojson_holds_the_area_blocks_and_tracks(planned: dict) -> None:
    out: Path = planned["out"]
    gj = json.loads((out / "campaign.geojson").read_text())
    roles = [f["properties"]["role"] for f in gj["features"]]
    summary = json.loads((out / "campaign.json").read_text())
    assert roles.count("area") == 1 and roles.count("launch") == 1
    assert roles.count("block") == roles.count("track") == summary["sorties"]
    tracks = [f for f in gj["features"] if f["properties"]["role"] == "track"]
    for f in tracks:  # from launch and back to it
        assert f["geometry"]["coordinates"][0] == f["geometry"]["coordinates"][-1]
    assert {f["properties"]["vehicle"] for f in tracks} <= {1, 2}


def test_blocks_tile_the_area(tmp_path: Path) -> None:
    area = read_area(AREA)
    plan = initial_plan(area, load_config(quick_toml(tmp_path)))
    blocks = cut_blocks(plan.area_xy, plan.pattern.angle_deg, strips=3, pieces=2, seed=1)
    assert len(blocks) == 6
    total = sum(b.area_xy.area for b in blocks)
    assert total == pytest.approx(plan.area_xy.area, rel=1e-9)
    union = blocks[0].area_xy
    for b in blocks[1:]:
        assert union.intersection(b.area_xy).area < 1e-6
        union = union.union(b.area_xy)
    assert len({b.seed for b in blocks}) == 6
    again = cut_blocks(plan.area_xy, plan.pattern.angle_deg, strips=3, pieces=2, seed=1)
    assert [b.seed for b in again] == [b.seed for b in blocks]


def test_long_transects_are_cut_along_and_surfaced_inside(tmp_path: Path) -> None:
    """A 3 km x 400 m area with a 5.6 h endurance: cutting the 3 km transects in two costs less
    than strips of a few lines each, and the 1.5 km pieces are still longer than one dive at
    max_sigma_m (about 1 km), so surfacings go inside the lines."""
    area = read_area(ROOT / "samples" / "long-lines" / "area.geojson")
    config = load_config(ROOT / "samples" / "long-lines" / "mission.toml")
    config = config.replace("vehicle", endurance_s=20_000.0, battery_wh=10_000.0)
    config = config.replace("optimizer", cell_m=(20.0, 2.0))
    campaign = plan_campaign(area, config, workers=2, optimize=False)
    assert any("-p02" in s.block.name for s in campaign.sorties)
    limit = config.navigation.max_sigma_m
    for s in campaign.sorties:
        assert s.fits and s.max_sigma_m <= limit + 1e-6
    assert any(not float(p).is_integer() for s in campaign.sorties for p in s.survey.plan.surfacings)
    # without the optimizer the uniform spacing need not meet the requirement: the map says so
    assert campaign.met == (campaign.certainty.min_ratio <= config.requirements.max_min_ratio)


# --- bad campaign input: one line, exit 1, nothing written ---------------------------------------


@pytest.mark.parametrize(
    ("extra", "vehicle", "message"),
    [
        ("\n[campaign]\nvehicles = 0\n", {}, r"\[campaign\] vehicles = 0 is out of range"),
        (
            "\n[campaign]\nlaunch = [45.0, -8.7]\n",
            {},
            r"launch is .* km from the area: the transit there and back",
        ),
        ("", {"endurance_s": 150.0}, r"no sortie can hold a block of two lines"),
        ("\n[campaign]\nlaunch = [95.0, 0.0]\n", {}, r"\[campaign\] launch = .* out of range"),
        ('\n[campaign]\nlaunch = "port"\n', {}, r"\[campaign\] launch must be \[lat, lon\]"),
    ],
)
def test_bad_campaign_input_is_one_line_and_writes_nothing(
    tmp_path: Path, extra: str, vehicle: dict, message: str
) -> None:
    config = quick_toml(tmp_path, extra, **vehicle)
    out = tmp_path / "out"
    code, _, stderr = run("plan", str(AREA), "--config", str(config), "-o", str(out), "--workers", "1")
    assert code == 1
    lines = [line for line in stderr.splitlines() if line.startswith("Error:")]
    assert len(lines) == 1 and re.search(message, lines[0]), stderr
    assert "Traceback" not in stderr
    assert not out.exists()
    if "launch is" in message:  # found by an audit: refused after the campaign was announced
        assert "planning a campaign" not in stderr


@pytest.mark.parametrize("damage", ["no-vehicles", "twice"])
@pytest.mark.parametrize("verb", ["info", "evaluate", "replay"])
def test_a_campaign_json_naming_no_sortie_or_one_twice_is_one_line(
    planned: dict, tmp_path: Path, damage: str, verb: str
) -> None:
    """Found by an audit: ``"vehicles": []`` reached the last-resort handler in evaluate and
    replay (and info said "0 sorties"); a sortie listed twice was counted and mapped twice."""
    import shutil

    folder = tmp_path / "damaged"
    shutil.copytree(planned["out"], folder)
    summary = json.loads((folder / "campaign.json").read_text())
    if damage == "no-vehicles":
        summary["vehicles"] = []
    else:
        sorties = summary["vehicles"][0]["sorties"]
        sorties.append(dict(sorties[0]))
    (folder / "campaign.json").write_text(json.dumps(summary))
    extra = ["--runs", "10", "--workers", "1"] if verb == "replay" else []
    code, stdout, stderr = run(verb, str(folder), *extra, "--json")
    assert code == 1 and stdout == "", stderr
    why = "names no sortie" if damage == "no-vehicles" else "more than once"
    assert why in stderr and len(stderr.strip().splitlines()) == 1, stderr


@pytest.mark.parametrize("angle", ["1e400", "9" * 401])
def test_a_campaign_json_with_a_heading_no_float_holds_is_one_line(
    planned: dict, tmp_path: Path, angle: str
) -> None:
    """Found by an audit: an angle_deg of 1e400 or 401 digits in campaign.json reached the
    last-resort handler in evaluate."""
    import shutil

    folder = tmp_path / "damaged"
    shutil.copytree(planned["out"], folder)
    text = (folder / "campaign.json").read_text()
    summary = json.loads(text)
    text = text.replace(f'"angle_deg": {json.dumps(summary["angle_deg"])}', f'"angle_deg": {angle}', 1)
    assert angle in text
    (folder / "campaign.json").write_text(text)
    code, stdout, stderr = run("evaluate", str(folder), "--json")
    assert code == 1 and stdout == "" and "is no transect heading" in stderr, stderr
    assert len(stderr.strip().splitlines()) == 1, stderr


def test_a_campaign_folder_evaluated_over_another_area_says_so(planned: dict, tmp_path: Path) -> None:
    """Found by an audit: a campaign folder evaluated with the ``--area`` of somewhere else gave
    100 % of the cells below C and no word; a mission file gets the warning, and now so does a
    folder."""
    far = tmp_path / "far.geojson"
    box = [[5.0, 43.0], [5.005, 43.0], [5.005, 43.004], [5.0, 43.004], [5.0, 43.0]]
    far.write_text(json.dumps({"type": "Polygon", "coordinates": [box]}))
    code, _, stderr = run("evaluate", str(planned["out"]), "--area", str(far), "--json")
    assert code == 0 and "look at none of the area's cells" in stderr, stderr
    code, _, stderr = run("evaluate", str(planned["out"]), "--json")
    assert code == 0 and "look at none" not in stderr


def test_a_folder_without_campaign_json_is_refused(tmp_path: Path) -> None:
    code, _, stderr = run("info", str(tmp_path))
    assert code != 0 and "campaign.json" in stderr
    code, _, stderr = run("evaluate", str(AREA))
    assert code != 0 and "--area" in stderr


# --- on a real cluster: the same files, and a worker lost mid-plan --------------------------------


def _plan_process(config: Path, out: Path, *extra: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "auvmission",
            "plan",
            str(AREA),
            "--config",
            str(config),
            "-o",
            str(out),
            *extra,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )


@pytest.mark.slow
def test_a_cluster_writes_the_files_a_laptop_writes_and_survives_a_lost_worker(
    tmp_path: Path, planned: dict
) -> None:
    from dask.distributed import Client

    (tmp_path / "dask").mkdir()
    cluster = DaskCluster(tmp_path / "dask", workers=2)
    try:
        out = tmp_path / "remote"
        proc = _plan_process(planned["config"], out, "--scheduler", cluster.address)
        killed = None
        with Client(cluster.address, timeout=30, set_as_default=False) as client:
            pids = client.run(os.getpid)  # worker address -> process id
            deadline = time.monotonic() + 300
            while proc.poll() is None and killed is None and time.monotonic() < deadline:
                busy = [w for w, tasks in client.processing().items() if tasks]
                if busy:  # a block is being planned there: kill that worker outright
                    killed = pids[busy[0]]
                    os.kill(killed, signal.SIGKILL)
                time.sleep(0.05)
        _, stderr = proc.communicate(timeout=900)
        assert proc.returncode == 0, stderr.decode()
        assert killed is not None, "the plan ended before a worker could be killed"
        assert killed in [w.pid for w in cluster.workers]
    finally:
        cluster.close()
    local = files_of(planned["out"])
    remote = files_of(out)
    assert sorted(local) == sorted(remote)
    different = [name for name in local if local[name] != remote[name]]
    assert not different, different


def _tiles_partition(blocks: list, area) -> None:  # type: ignore[type-arg, no-untyped-def]
    """The tiles of ``blocks`` cover ``area`` once: their areas sum to it, and no two overlap."""
    assert sum(b.area_xy.area for b in blocks) == pytest.approx(area.area, rel=1e-9)
    for k, a in enumerate(blocks):
        for b in blocks[k + 1 :]:
            assert a.area_xy.intersection(b.area_xy).area < 1e-6, (a.name, b.name)


def test_a_block_cut_in_two_keeps_to_its_own_tile() -> None:
    """Found by an audit: a block that did not fit was cut in two from the whole area within its
    rectangle, so a piece of a concave area (one arm of a U) or a group of joined blocks took the
    ground of its neighbours in that rectangle, and a campaign flew it twice (24 sorties over
    1.03 km2 of a 0.66 km2 area). The halves are cut from the block's own tile."""
    from shapely.geometry import Polygon

    from auvmission.blocks import merge_blocks, split_block

    u_shape = Polygon(
        [(0, 0), (1000, 0), (1000, 1000), (700, 1000), (700, 400), (300, 400), (300, 1000), (0, 1000)]
    )
    blocks = cut_blocks(u_shape, 0.0, strips=1, pieces=2, seed=1, overlap_m=16.0)
    arm = next(b for b in blocks if b.name.endswith("-1"))
    halves = split_block(arm, u_shape, 0.0, 45.0, 1, 16.0)
    assert len(halves) == 2
    _tiles_partition([*(b for b in blocks if b is not arm), *halves], u_shape)
    assert all(h.plan_xy.difference(arm.plan_xy).area < 1e-6 for h in halves)
    # a group of joined blocks: its rectangle holds ground of blocks outside the group
    cut_corner = Polygon([(0, 0), (900, 0), (900, 600), (600, 900), (0, 900)])
    cut = cut_blocks(cut_corner, 0.0, strips=3, pieces=3, seed=1, overlap_m=16.0)
    from auvmission.blocks import _transect_m

    groups = merge_blocks(cut, 2.5 * max(_transect_m(b, 45.0, 0.0) for b in cut), 45.0, 0.0, 1)
    joined = [g for g in groups if "+" in g.name]
    assert joined
    for group in joined:
        halves = split_block(group, cut_corner, 0.0, 45.0, 1, 16.0)
        _tiles_partition([*(g for g in groups if g is not group), *halves], cut_corner)


def test_a_block_beside_a_notch_is_planned_over_its_own_side_only() -> None:
    """Found by an audit: beside a 10 m notch, a block's seam overlap reached across it, and the
    block was planned over a sliver of its neighbour's ground on the far side too (its polygon
    two pieces, one holding none of its tile), so its lines crossed the notch, outside the area."""
    from shapely.geometry import Polygon

    notched = Polygon(
        [(0, 0), (1000, 0), (1000, 600), (505, 600), (505, 100), (495, 100), (495, 600), (0, 600)]
    )
    blocks = cut_blocks(notched, 90.0, strips=2, pieces=2, seed=1, overlap_m=16.0)
    _tiles_partition(blocks, notched)
    for block in blocks:
        assert block.plan_xy.geom_type == "Polygon", block.name
        assert block.plan_xy.contains(block.area_xy.buffer(-1e-6))


def test_a_concave_area_with_an_island_is_cut_into_connected_blocks(tmp_path: Path) -> None:
    """Strips of the bay leave pieces on both sides of the island: each piece is planned apart
    (no path inside a strip joins them), and small pieces that share a seam are flown together."""
    from auvmission.blocks import merge_blocks

    area = read_area(ROOT / "samples" / "bay-island.geojson")
    config = load_config(None).replace("vehicle", endurance_s=6000.0).replace("optimizer", cell_m=(25.0, 5.0))
    campaign = plan_campaign(area, config, workers=1, optimize=False)
    assert len(campaign.sorties) >= 2
    for s in campaign.sorties:
        assert s.block.plan_xy.geom_type == "Polygon", s.block.name  # one connected piece
        assert s.fits
    tiles = [s.block.area_xy for s in campaign.sorties]
    assert sum(t.area for t in tiles) == pytest.approx(campaign.area_xy.area, rel=1e-9)
    assert any("+" in s.block.name for s in campaign.sorties)  # pieces joined with a neighbour
    # no sortie's path enters the island, where a block's edge cuts through it too (found by an
    # audit: a transect end was extended 27 m onto it and a transit cut 73 m across it)
    import shapely
    from shapely.geometry import LineString, Polygon

    island = shapely.union_all([Polygon(r) for r in campaign.area_xy.interiors]).buffer(-0.5)
    assert any(s.block.plan_xy.distance(island) < 1.0 for s in campaign.sorties)
    for s in campaign.sorties:
        assert s.survey.plan.projection.crs == campaign.projection.crs
        assert LineString(s.survey.plan.pattern.path_xy).intersection(island).length < 1e-6, s.block.name
    plan = initial_plan(area, config)
    cut = cut_blocks(plan.area_xy, plan.pattern.angle_deg, strips=8, pieces=1, seed=1)
    assert any(b.name.endswith("-2") for b in cut)
    assert len(merge_blocks(cut, 1e12, config.survey.spacing_m, plan.pattern.angle_deg, 1)) < len(cut)


def test_the_folder_budget_check_names_a_sortie_past_the_vehicle(planned: dict) -> None:
    """replay DIR checks each sortie file (transits included) against the mission file it is given:
    the planned one fits; a vehicle with half the endurance and one item fewer than the longest
    sortie holds does not."""
    from auvmission.campaign_folder import sortie_budget_problems

    assert sortie_budget_problems(read_campaign(planned["out"])) == []
    summary = json.loads(planned["stdout"])
    items = max(row["items"] for v in summary["vehicles"] for row in v["sorties"])
    small = load_config(planned["config"]).replace("vehicle", endurance_s=1200.0, max_mission_items=items - 1)
    found = sortie_budget_problems(read_campaign(planned["out"], config=small))
    assert any(p.startswith("sortie-01 takes") and "transits included" in p for p in found), found
    assert any(f"past max_mission_items = {items - 1}" in p for p in found), found


def test_info_of_a_campaign_says_which_sorties_do_not_fit_with_their_transits(
    planned: dict, tmp_path: Path
) -> None:
    """Found by an audit: ``info DIR`` with a shorter endurance called every sortie feasible (its
    own figures leave the transits out) where ``replay DIR`` found them past the budget. It now
    lists, in the text and in ``--json``, the sorties that do not fit with their transits."""
    fits = run("info", str(planned["out"]), "--json")
    assert fits[0] == 0 and json.loads(fits[1])["budget_problems"] == []
    small = tmp_path / "small.toml"
    small.write_text(
        re.sub(r"^endurance_s = .*$", "endurance_s = 1200.0", Path(planned["config"]).read_text(), flags=re.M)
    )
    code, stdout, _ = run("info", str(planned["out"]), "--config", str(small), "--json")
    problems = json.loads(stdout)["budget_problems"]
    assert code == 0 and any(p.startswith("sortie-01 takes") and "transits included" in p for p in problems)
    code, text, _ = run("info", str(planned["out"]), "--config", str(small))
    assert code == 0 and "does not fit: sortie-01 takes" in text and "without its transits" in text


def test_a_campaign_planned_with_a_relative_bathymetry_reads_back_from_anywhere(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    data = tmp_path / "data"
    data.mkdir()
    for suffix in (".asc", ".prj"):
        (data / f"leixoes-slope{suffix}").write_bytes(
            (ROOT / "samples" / f"leixoes-slope{suffix}").read_bytes()
        )
    text = (ROOT / "samples" / "terrain.toml").read_text()
    for key, value in {"endurance_s": "2400.0", "iterations": "100", "cell_m": "[10.0, 2.0]"}.items():
        text = re.sub(rf"^{key} = .*$", f"{key} = {value}", text, flags=re.M)
    (data / "quick.toml").write_text(text)
    monkeypatch.chdir(tmp_path)  # the mission file given relative to here: data/leixoes-slope.asc
    code, _, stderr = run("plan", str(AREA), "--config", "data/quick.toml", "-o", "out", "--workers", "1")
    assert code == 0, stderr
    assert (tmp_path / "out" / "campaign.json").exists()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    code, stdout, stderr = run("evaluate", str(tmp_path / "out"), "--json")
    assert code == 0, stderr
    assert json.loads(stdout)["cells"] > 0


def test_one_mission_from_a_launch_point_reports_its_transits(tmp_path: Path) -> None:
    config = quick_toml(tmp_path, LAUNCH, endurance_s=14400.0)
    out = tmp_path / "one"
    code, _, stderr = run("plan", str(AREA), "--config", str(config), "-o", str(out), "--no-optimize")
    assert code == 0, stderr
    assert not (out / "campaign.json").exists()
    report = json.loads((out / "report.json").read_text())
    sortie = report["sortie"]
    lat0, lon0 = load_config(config).campaign.launch
    wp = mavwp.MAVWPLoader()
    wp.load(str(out / "mission.waypoints"))
    home = wp.wp(0)
    _, _, metres = Geod(ellps="WGS84").inv(lon0, lat0, home.y, home.x)
    assert sortie["launch"] == [lat0, lon0]
    assert sortie["transit_out_s"] == pytest.approx(metres / 1.5, rel=2e-3)
    assert sortie["mission_s"] == pytest.approx(report["duration_s"], abs=1e-2)
    assert sortie["duration_s"] == pytest.approx(
        sortie["mission_s"] + sortie["transit_out_s"] + sortie["transit_back_s"], abs=1e-2
    )
    assert sortie["energy_wh"] > report["energy_wh"]


def test_a_sorties_own_caveat_is_in_campaign_json_and_said(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: a sortie's report.json said its plan met the requirement "on its map
    only" (for its block alone) while campaign.json and stderr said nothing of it. Each sortie's
    row of campaign.json now carries its own caveat, and ``plan`` notes it, saying that the
    campaign's requirement is the whole area's map."""
    import auvmission.campaign as campaign_module

    real = campaign_module.plan_area

    def with_caveat(*args: object, **kwargs: object) -> object:
        planned = real(*args, **kwargs)
        first = planned.sorties[0]
        survey = dataclasses.replace(first.survey, caveat="the block's own warning")
        return dataclasses.replace(
            planned, sorties=(dataclasses.replace(first, survey=survey), *planned.sorties[1:])
        )

    monkeypatch.setattr(campaign_module, "plan_area", with_caveat)
    out = tmp_path / "out"
    code, stdout, stderr = run(
        "plan", str(AREA), "--config", str(quick_toml(tmp_path)), "--no-optimize", "-o", str(out), "--json"
    )
    assert code == 0, stderr
    rows = {row["sortie"]: row for v in json.loads(stdout)["vehicles"] for row in v["sorties"]}
    assert rows["sortie-01"]["caveat"] == "the block's own warning"
    assert all(row["caveat"] == "" for name, row in rows.items() if name != "sortie-01")
    assert "Note: sortie-01's report.json, for its block alone: the block's own warning" in stderr
    assert "the whole area's map, every sortie together" in stderr


def test_a_piece_that_fits_no_sortie_is_said_in_the_operator_s_words(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: a block that fits no sortie was named by its internal id alone. Blocks
    sized three times too large and never cut again stand in for the rare case."""
    import auvmission.campaign
    import auvmission.sizing
    from auvmission.errors import InfeasibleMissionError

    monkeypatch.setattr(auvmission.sizing, "SIZING_MARGIN", 3.0)
    monkeypatch.setattr(auvmission.campaign, "MAX_SPLITS", 0)
    config = load_config(quick_toml(tmp_path))
    with pytest.raises(InfeasibleMissionError) as refused:
        plan_campaign(read_area(AREA), config, workers=1, optimize=False)
    said = str(refused.value)
    assert re.match(r"a piece of the area \d+ m along the transects by \d+ m across, with \d+ transect", said)
    assert "does not fit one sortie: it takes" in said and said.endswith(
        "([vehicle] endurance_s, battery_wh)"
    )


def test_run_outs_that_leave_no_room_for_two_lines_are_refused_before_planning(tmp_path: Path) -> None:
    """Found by an audit: 9 km run-outs on 500 m lines were cut along into pieces that each kept
    their 18 km of run-outs, and 127 blocks were planned for minutes before none fit."""
    config = load_config(quick_toml(tmp_path, endurance_s=14400.0)).replace("survey", run_out_m=9000.0)
    from auvmission.errors import InputError

    with pytest.raises(
        InputError, match=r"its run-outs, 2 x \[survey\] run_out_m = 18000 m\); .* shorten run_out_m"
    ):
        plan_campaign(read_area(AREA), config, workers=1, optimize=False)


def test_a_sortie_whose_waypoints_cannot_keep_altitude_m_is_warned_about(tmp_path: Path) -> None:
    """The blocks' own warnings are silenced (the campaign reports them once); a seabed too
    shallow for ``altitude_m`` is said per sortie, as a single plan says it."""
    import warnings

    from synthetic_seabed import write_grid

    from auvmission.errors import AuvMissionWarning

    write_grid(tmp_path / "shallow.asc", lambda x, y: np.full_like(x, 6.0))
    toml = quick_toml(tmp_path)
    toml.write_text(
        toml.read_text().replace("[survey]\n", '[survey]\nbathymetry = "shallow.asc"\naltitude_m = 10.0\n', 1)
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        campaign = plan_campaign(read_area(AREA), load_config(toml), workers=1, optimize=False)
    said = [str(w.message) for w in caught if issubclass(w.category, AuvMissionWarning)]
    assert len(campaign.sorties) > 1
    for s in campaign.sorties:
        assert any(m.startswith(f"{s.name}: ") and "cannot keep altitude_m = 10 m" in m for m in said), said


@pytest.mark.parametrize("value", [-1e9, True, 1e308, "900"], ids=["negative", "true", "huge", "text"])
def test_a_campaign_json_transit_that_is_no_time_is_one_line(
    planned: dict, tmp_path: Path, value: object
) -> None:
    """Found by an audit: a transit of -1e9 s or true said every sortie fits; 1e308 said "takes
    inf s"."""
    import shutil

    folder = tmp_path / "damaged"
    shutil.copytree(planned["out"], folder)
    summary = json.loads((folder / "campaign.json").read_text())
    summary["vehicles"][0]["sorties"][0]["transit_out_s"] = value
    (folder / "campaign.json").write_text(json.dumps(summary))
    code, stdout, stderr = run("info", str(folder), "--json")
    assert code == 1 and stdout == "", stderr
    assert "transit_out_s" in stderr and "must be a number of seconds from 0 to" in stderr
    assert len(stderr.strip().splitlines()) == 1, stderr


def test_a_campaign_replayed_over_an_area_its_sonar_never_sees_says_so(planned: dict, tmp_path: Path) -> None:
    """Found by an audit: a folder replayed over another area said nothing of it (its evaluate did)."""
    lon0, lat0, _, _ = read_area(AREA).bounds
    ring = [[lon0 + 0.1, lat0], [lon0 + 0.101, lat0], [lon0 + 0.101, lat0 + 0.001], [lon0 + 0.1, lat0]]
    far = tmp_path / "far.geojson"
    far.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
    code, _, stderr = run("replay", str(planned["out"]), "--area", str(far), "--runs", "2", "--workers", "1")
    assert code == 0, stderr
    assert "look at none of the area's cells" in stderr


def test_a_block_names_its_bathymetry_by_an_absolute_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: a mission file given by a relative path kept its bathymetry relative to
    the planning folder, and a dask.distributed worker, in a folder of its own, could not read it
    (every block failed); a laptop's run read it. A block's configuration names it absolutely."""
    from auvmission.bathymetry import read_bathymetry
    from auvmission.campaign import _block_config

    for name in ("terrain.toml", "leixoes-slope.asc", "leixoes-slope.prj"):
        (tmp_path / name).write_bytes((ROOT / "samples" / name).read_bytes())
    monkeypatch.chdir(tmp_path)
    config = load_config(Path("terrain.toml"))
    assert not Path(config.survey.bathymetry).is_absolute()
    block = _block_config(config, "EPSG:32629", 0.0, 1)
    assert Path(block.survey.bathymetry).is_absolute()
    (tmp_path / "worker").mkdir()
    monkeypatch.chdir(tmp_path / "worker")  # a worker's own folder
    read_bathymetry(block.survey.bathymetry)


@pytest.mark.parametrize("items", [9, 10])
def test_two_line_sorties_that_fit_are_planned_where_the_sizing_margin_leaves_one(
    tmp_path: Path, items: int
) -> None:
    """Found by an audit: max_mission_items = 10 was refused ("holds 1 line(s) of about 3.2 items"),
    the sizing margin taking it below two lines, where the planner's two-line sorties hold 7
    items. The margin sizes the blocks; whether any fits is the estimate's without it. And at 9
    (a later audit) the estimate's 3.2 items a line, with the surfacings of its full lines, took
    it below two: a line is then priced without its surfacings, and the sorties are checked as
    planned."""
    config = quick_toml(tmp_path, "", endurance_s=14400.0)
    config.write_text(
        config.read_text().replace("[vehicle]\n", f"[vehicle]\nmax_mission_items = {items}\n", 1)
    )
    out = tmp_path / "out"
    code, _, stderr = run(
        "plan", str(AREA), "--config", str(config), "-o", str(out), "--no-optimize", "--workers", "1"
    )
    assert code == 0, stderr
    from auvmission.formats import read_mission

    paths = read_campaign(out).sortie_paths
    assert len(paths) >= 2
    assert all(len(read_mission(path).all_items) <= items for path in paths)


@pytest.mark.parametrize("objective", ["time", "certainty"])
def test_a_campaign_met_on_its_map_only_is_warned_about(tmp_path: Path, objective: str) -> None:
    """Found by an audit: a campaign was "met" on the cell centres of its whole area's map alone,
    where a single plan is held to the area between them and, under the time objective, to the
    margin a 10,000-run replay needs. Allowed exactly the cells its map puts below C, a plan's
    timeline meets the map but neither of these."""
    import auvmission.campaign as campaign_module

    config = load_config(quick_toml(tmp_path))
    config = dataclasses.replace(config, optimizer=dataclasses.replace(config.optimizer, objective=objective))
    plan = initial_plan(read_area(AREA), config)
    timeline = plan.timeline()
    angle = plan.pattern.angle_deg
    cmap = campaign_module.area_map(timeline, plan.area_xy, angle, config)
    failing = cmap.min_ratio
    assert 0 < failing < 0.5
    exact = dataclasses.replace(
        config, requirements=dataclasses.replace(config.requirements, max_min_ratio=failing)
    )
    said = campaign_module._caveat(cmap, timeline, plan.area_xy, angle, exact)
    assert said.startswith("the campaign meets the requirement on its map")
    assert ("replay --check" in said) == (objective == "time")
    roomy = dataclasses.replace(
        config, requirements=dataclasses.replace(config.requirements, max_min_ratio=0.9)
    )
    assert campaign_module._caveat(cmap, timeline, plan.area_xy, angle, roomy) == ""


def test_plan_strict_writes_no_campaign_met_on_its_map_only(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A campaign's caveat is in campaign.json and said; ``--strict`` writes none of it."""
    import auvmission.campaign as campaign_module

    monkeypatch.setattr(campaign_module, "_caveat", lambda *args: "met on its map only")
    monkeypatch.setattr(campaign_module, "_shortfall", lambda *args: "")
    config = str(quick_toml(tmp_path))
    strict = tmp_path / "strict"
    code, _, stderr = run(
        "plan", str(AREA), "--config", config, "--no-optimize", "-o", str(strict), "--strict"
    )
    assert code == 1
    assert "Error: met on its map only; --strict: nothing written" in stderr
    assert not strict.exists() or not any(strict.iterdir())
    out = tmp_path / "out"
    code, stdout, stderr = run(
        "plan", str(AREA), "--config", config, "--no-optimize", "-o", str(out), "--json"
    )
    assert code == 0, stderr
    assert json.loads(stdout)["requirement"]["caveat"] == "met on its map only"
    assert "met on its map only" in stderr


def test_a_campaign_of_fewer_sorties_replaces_an_earlier_one_whole(planned: dict, tmp_path: Path) -> None:
    """Found by an audit: a campaign re-planned into the folder of an earlier one with more
    sorties was refused for their extra sortie folders, after every block was planned; they go
    with the earlier campaign, and `info` of the folder reads the new one."""
    import shutil

    folder = tmp_path / "again"
    shutil.copytree(planned["out"], folder)
    earlier = json.loads((folder / "campaign.json").read_text())
    count = earlier["sorties"]
    extra = [f"sortie-{k:02d}" for k in (count + 1, count + 2)]  # an earlier campaign of two more
    for name in extra:
        shutil.copytree(folder / "sortie-01", folder / name)
    (folder / "campaign.json").write_text(json.dumps({**earlier, "sorties": count + 2}))
    config = quick_toml(tmp_path, LAUNCH)
    code, _, stderr = run(
        "plan", str(AREA), "--config", str(config), "-o", str(folder), "--no-optimize", "--workers", "1"
    )
    assert code == 0, stderr
    (note,) = [line for line in stderr.splitlines() if "held an earlier campaign of more sorties" in line]
    assert note.endswith("went with it") and all(name in note for name in extra), note
    summary = json.loads((folder / "campaign.json").read_text())
    names = {f"sortie-{k:02d}" for k in range(1, summary["sorties"] + 1)}
    assert {p.name for p in folder.iterdir() if p.name.startswith("sortie-")} == names
    code, stdout, _ = run("info", str(folder), "--json")
    assert code == 0 and len(json.loads(stdout)["missions"]) == summary["sorties"]


def test_an_area_near_one_sortie_is_planned_as_one_when_its_plan_fits() -> None:
    """Found by an audit: a box whose uniform estimate passed the usable endurance by 5 % was
    cut into two sorties (0.44 h of vehicle time) where its searched plan, 0.34 h, fits one. Near
    a sortie's limits the single plan is made first, and it is the answer when it fits."""
    from metric_area import area_from_metres

    from auvmission.campaign import plan_area
    from auvmission.plan import initial_plan
    from auvmission.sizing import beyond_one_sortie
    from auvmission.survey import Survey

    config = load_config(ROOT / "samples" / "reference" / "mission.toml")
    config = config.replace("vehicle", endurance_s=1800.0).replace("survey", angle_deg=0.0)
    area = area_from_metres([(0.0, 0.0), (300.0, 0.0), (300.0, 250.0), (0.0, 250.0)])
    assert beyond_one_sortie(initial_plan(area, config))  # the estimate alone says two sorties
    planned = plan_area(area, config)
    assert isinstance(planned, Survey) and planned.met
    assert planned.timeline.duration_s <= config.vehicle.usable_endurance_s


def test_near_one_sortie_a_single_plan_that_fits_only_by_falling_short_is_a_campaign() -> None:
    """Found by a later audit: with 1,300 s usable the one mission that fits (7 lines, 1
    surfacing, 1,226 s) leaves 3.5 % of the cells below C, and it was written where the version
    before planned a campaign that meets the requirement; near the limits, one mission is taken
    only when it meets it."""
    from metric_area import area_from_metres

    from auvmission.campaign import Campaign, plan_area

    config = load_config(ROOT / "samples" / "reference" / "mission.toml")
    config = config.replace("vehicle", endurance_s=1625.0).replace("optimizer", iterations=200)
    area = area_from_metres([(0.0, 0.0), (300.0, 0.0), (300.0, 250.0), (0.0, 250.0)])
    planned = plan_area(area, config, workers=1)
    assert isinstance(planned, Campaign) and planned.met
    assert "the one mission that fits falls short of the requirement" in planned.reason


def _straight(y_m: float, depth_m: float, duration_s: float = 100.0, *, back: bool = False) -> Any:
    """A stand-in sortie whose mission runs along y = ``y_m`` from x = 0 to 100 m (100 to 0 m
    ``back``) in ``duration_s``."""
    x0, x1 = (100.0, 0.0) if back else (0.0, 100.0)
    timeline = SimpleNamespace(
        xy0=np.array([[x0, y_m]]),
        xy1=np.array([[x1, y_m]]),
        depth0_m=np.array([depth_m]),
        depth1_m=np.array([depth_m]),
        terrain_alt_m=None,
        t0_s=np.array([0.0]),
        t1_s=np.array([duration_s]),
        duration_s=duration_s,
    )
    return SimpleNamespace(
        survey=SimpleNamespace(timeline=timeline), transit_out_s=0.0, duration_s=duration_s
    )


def test_two_vehicles_in_the_water_together_are_checked_for_their_closest_approach() -> None:
    """Found by an audit: two vehicles on neighbouring blocks flew at the same time 14 m apart,
    at the same depth, in the blocks' shared seam, and nothing said so."""
    from auvmission.schedule import Schedule
    from auvmission.separation import closest_approach

    def schedule(starts: tuple[float, float], vehicles: int = 2) -> Schedule:
        if vehicles == 1:
            return Schedule(((0, 1),), ((starts[0], starts[1]),), (200.0,), 200.0, 200.0, True)
        return Schedule(((0,), (1,)), ((starts[0],), (starts[1],)), (100.0, 100.0), 100.0, 100.0, True)

    sorties = (_straight(0.0, 20.0), _straight(12.0, 20.0))
    found = closest_approach(sorties, schedule((0.0, 0.0)), 9.0)
    assert found is not None and found.near
    assert found.distance_m == pytest.approx(12.0) and found.limit_m == pytest.approx(3 * 2**0.5 * 9.0)
    # the second starts 50 s later: 50 m behind the first while both are in the water
    later = closest_approach(sorties, schedule((0.0, 50.0)), 9.0)
    assert later is not None and later.distance_m == pytest.approx(np.hypot(50.0, 12.0))
    assert 50.0 <= later.t_s <= 100.0  # while both are in the water
    assert closest_approach(sorties, schedule((0.0, 150.0)), 9.0) is None  # never together
    assert closest_approach(sorties, schedule((0.0, 100.0), vehicles=1), 9.0) is None  # one vehicle
    deeper = (_straight(0.0, 20.0), _straight(12.0, 30.0))
    assert closest_approach(deeper, schedule((0.0, 0.0)), 9.0) is None  # 10 m apart in depth


def test_campaign_json_gives_the_closest_approach_of_two_vehicles(planned: dict) -> None:
    summary = json.loads((planned["out"] / "campaign.json").read_text())
    approach = summary["schedule"]["closest_approach"]

    def window(row: dict) -> tuple[float, float]:  # the mission, after the transit out
        start = row["start_s"] + row["transit_out_s"]
        return start, start + row["mission_s"]

    first, second = summary["vehicles"]
    together = any(
        window(a)[0] <= window(b)[1] and window(b)[0] <= window(a)[1]
        for a in first["sorties"]
        for b in second["sorties"]
    )
    if approach is None:
        assert not together
        return
    assert approach["near"] == (approach["distance_m"] < approach["limit_m"])
    assert ("pass " in planned["stderr"] and "apart at t =" in planned["stderr"]) == approach["near"]


def test_a_sortie_that_would_pass_near_another_vehicle_is_held_back_until_clear() -> None:
    """Found by an audit (the closest approach above): the schedule now holds the later sortie
    back until the two pass clear, at the latest until the other's mission has ended."""
    from auvmission.schedule import Schedule
    from auvmission.separation import HOLD_STEP_S, closest_approach, deconflict

    together = Schedule(((0,), (1,)), ((0.0,), (0.0,)), (100.0, 100.0), 100.0, 100.0, True)
    alongside = (_straight(0.0, 20.0), _straight(12.0, 20.0))  # the same way, 12 m apart
    schedule, holds = deconflict(alongside, together, 9.0)
    # 60 s behind, 12 m aside: hypot(60, 12) = 61.2 m, past the 38.2 m limit (one step)
    assert [(h.sortie, h.held_s, h.clear_of) for h in holds] == [(1, HOLD_STEP_S, 0)]
    assert schedule.start_s == ((0.0,), (HOLD_STEP_S,)) and schedule.makespan_s == 100.0 + HOLD_STEP_S
    assert not schedule.exact
    after = closest_approach(alongside, schedule, 9.0)
    assert after is not None and not after.near
    # head on: they meet 12 m apart whenever both are in the water, so the second waits for the
    # first to end
    head_on = (_straight(0.0, 20.0), _straight(12.0, 20.0, back=True))
    schedule, holds = deconflict(head_on, together, 9.0)
    assert [(h.sortie, h.held_s) for h in holds] == [(1, 2 * HOLD_STEP_S)]
    assert closest_approach(head_on, schedule, 9.0) is None
    # the sorties the held one's vehicle flies after it are held with it
    three = (*alongside, _straight(1000.0, 20.0))
    chained = Schedule(((0,), (1, 2)), ((0.0,), (0.0, 300.0)), (100.0, 400.0), 400.0, 400.0, True)
    schedule, holds = deconflict(three, chained, 9.0)
    assert schedule.start_s == ((0.0,), (HOLD_STEP_S, 300.0 + HOLD_STEP_S)) and len(holds) == 1
    # apart in depth, or never together (the second starting as the first ends, to within the
    # rounding of two sorties' times: found by an audit, held a minute for 0.4 ms of overlap)
    apart = (_straight(0.0, 20.0), _straight(12.0, 30.0))
    assert deconflict(apart, together, 9.0) == (together, ())
    relay = (_straight(0.0, 20.0), _straight(12.0, 20.0, back=True))  # starts where the first ends
    for start in (100.0 - 4e-4, 100.0, 100.0 + 1e-9, 150.0):
        after = Schedule(((0,), (1,)), ((0.0,), (start,)), (100.0, start + 100.0), start + 100.0, 0.0, True)
        assert deconflict(relay, after, 9.0) == (after, ())


def test_a_hold_for_two_sorties_names_each() -> None:
    """Found by an audit: a sortie held once for each of two others was said to be held the sum
    of both for the last alone."""
    from auvmission.schedule import Schedule
    from auvmission.separation import HOLD_STEP_S, deconflict

    line = (_straight(0.0, 20.0), _straight(0.0, 20.0), _straight(0.0, 20.0))  # three vehicles, one line
    start = Schedule(((0,), (1,), (2,)), ((0.0,), (0.0,), (0.0,)), (100.0,) * 3, 100.0, 100.0, True)
    schedule, holds = deconflict(line, start, 9.0)
    # the second is held a step behind the first; the third a step behind the first, which puts
    # it on the second, then a step behind that
    held = [(h.sortie, h.clear_of, h.held_s) for h in holds]
    assert held == [(1, 0, HOLD_STEP_S), (2, 0, HOLD_STEP_S), (2, 1, HOLD_STEP_S)]
    assert schedule.start_s == ((0.0,), (HOLD_STEP_S,), (2 * HOLD_STEP_S,))


def test_a_leg_that_follows_the_seabed_is_not_taken_as_apart_in_depth() -> None:
    """Found by an audit: a terrain-frame leg over a ridge, its depth read as straight between
    its ends (40 m), passed as 35 m apart from a vehicle at the crest (5 m)."""
    from auvmission.schedule import Schedule
    from auvmission.separation import closest_approach

    ridge = _straight(0.0, 40.0)
    ridge.survey.timeline.terrain_alt_m = np.array([10.0])  # follows the seabed 10 m above it
    crest = _straight(5.0, 5.0)
    crest.survey.timeline.terrain_alt_m = None
    together = Schedule(((0,), (1,)), ((0.0,), (0.0,)), (100.0, 100.0), 100.0, 100.0, True)
    found = closest_approach((ridge, crest), together, 9.0)
    assert found is not None and found.near and found.distance_m == pytest.approx(5.0)


def test_no_sortie_crosses_a_notch_of_the_area_that_a_block_seam_cuts(tmp_path: Path) -> None:
    """Found by an audit: a piece seam inside a 10 m notch of the area left each block beside it
    with its own part of the notch only, open at the block's edge, and a block's path crossed the
    notch there, 200 m inside the area's hull (outside the area, where the outline says there is
    no water to survey). The written sorties are read back and every leg is measured against the
    area: none leaves it by more than the acceptance radius inside its hull."""
    from pyproj import Transformer
    from shapely.geometry import LineString, Polygon

    from auvmission.formats import read_mission

    to_lonlat = Transformer.from_crs("EPSG:32629", "EPSG:4326", always_xy=True)
    x0, y0 = 518_446.0, 4_560_983.0
    corners = [(0, 0), (1000, 0), (1000, 600), (505, 600), (505, 100), (495, 100), (495, 600), (0, 600)]
    notched = Polygon([(x0 + x, y0 + y) for x, y in corners])
    ring = [list(to_lonlat.transform(x, y)) for x, y in notched.exterior.coords]
    area = tmp_path / "notch.geojson"
    area.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
    text = (ROOT / "samples" / "reference" / "mission.toml").read_text()
    text = text.replace('angle_deg = "auto"', "angle_deg = 90.0")
    config = load_config(ROOT / "samples" / "reference" / "mission.toml")
    text = text.replace(f"endurance_s = {config.vehicle.endurance_s:.1f}", "endurance_s = 2500.0")
    assert "angle_deg = 90.0" in text and "endurance_s = 2500.0" in text
    toml = tmp_path / "notch.toml"
    toml.write_text(text)
    out = tmp_path / "out"
    args = ["plan", str(area), "--config", str(toml), "-o", str(out), "--no-optimize", "--workers", "1"]
    result = CliRunner().invoke(main, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    to_xy = Transformer.from_crs("EPSG:4326", "EPSG:32629", always_xy=True)
    allowed = notched.buffer(config.vehicle.acceptance_radius_m + 0.5)
    hull = notched.convex_hull
    sorties = sorted(out.glob("sortie-*/mission.waypoints"))
    assert len(sorties) >= 4
    for path in sorties:
        items = [i for i in read_mission(path).items[1:] if i.command in (16, 19, 21) and i.lat_deg != 0.0]
        points = [to_xy.transform(i.lon_deg, i.lat_deg) for i in items]
        for a, b in itertools.pairwise(points):
            if a != b:
                outside = LineString([a, b]).difference(allowed).intersection(hull).length
                assert outside < 1e-6, (path.parent.name, a, b, outside)


def _damaged(planned: dict, tmp_path: Path, name: str) -> Path:
    import shutil

    folder = tmp_path / name
    shutil.copytree(planned["out"], folder)
    return folder


def test_a_campaign_folder_that_is_not_what_its_campaign_json_says_is_refused_or_said(
    planned: dict, tmp_path: Path
) -> None:
    """Found by an audit: a folder whose campaign.json lost a row, or was another campaign's, or
    whose sortie files were edited or another area's, was read and summed without a word."""
    summary = json.loads((planned["out"] / "campaign.json").read_text())
    rows = [r for v in summary["vehicles"] for r in v["sorties"]]
    assert len(rows) >= 3
    # a row gone: the count says so; a sortie folder no row names
    dropped = _damaged(planned, tmp_path, "dropped")
    edited = json.loads((dropped / "campaign.json").read_text())
    edited["vehicles"][0]["sorties"].pop()
    (dropped / "campaign.json").write_text(json.dumps(edited))
    code, _, stderr = run("info", str(dropped))
    assert code == 1 and f"says {len(rows)} sorties, but its vehicles list {len(rows) - 1}" in stderr
    edited["sorties"] = len(rows) - 1
    (dropped / "campaign.json").write_text(json.dumps(edited))
    code, _, stderr = run("evaluate", str(dropped))
    assert code == 1 and "which campaign.json does not list" in stderr
    # a sortie file edited: one item fewer, and a vehicle's next sortie starting too soon
    edited_file = _damaged(planned, tmp_path, "edited")
    first = summary["vehicles"][0]["sorties"]
    path = edited_file / first[0]["sortie"] / "mission.waypoints"
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:-1]) + "\n")
    if len(first) > 1:
        moved = json.loads((edited_file / "campaign.json").read_text())
        moved["vehicles"][0]["sorties"][1]["start_s"] = first[0]["start_s"] + 1.0
        (edited_file / "campaign.json").write_text(json.dumps(moved))
    code, _, stderr = run("info", str(edited_file))
    assert code == 0 and "is not the mission that was scheduled" in stderr
    assert len(first) == 1 or f"vehicle 1 starts {first[1]['sortie']} at" in stderr
    # another area's sortie among them, and an item the vehicle skips, named in the sortie's numbering
    foreign = _damaged(planned, tmp_path, "foreign")
    path = foreign / rows[-1]["sortie"] / "mission.waypoints"
    fields = [line.split("\t") for line in path.read_text().splitlines()]
    for row in fields[1:]:
        if float(row[8]) != 0.0:
            row[8] = f"{float(row[8]) + 0.05:.10f}"
    fields[4][3] = "82"  # NAV_SPLINE_WAYPOINT
    path.write_text("\n".join("\t".join(row) for row in fields) + "\n")
    code, _, stderr = run("evaluate", str(foreign))
    assert code == 0, stderr
    assert (
        f"{rows[-1]['sortie']}/mission.waypoints: its sonar legs look at none of the area's cells" in stderr
    )
    assert f"Warning: {rows[-1]['sortie']} item 3: NAV_SPLINE_WAYPOINT" in stderr


def test_a_campaign_short_for_cells_no_sortie_sees_says_so() -> None:
    """Found by an audit: a campaign left 0.62 % of its cells unseen at zero error (a notch's
    floor no block's lines reached) and its shortfall said nothing of them, where a single
    plan's does."""
    from auvmission.campaign import _shortfall

    config = load_config(ROOT / "samples" / "reference" / "mission.toml")
    cmap = SimpleNamespace(min_ratio=0.0065, uncovered_ratio=0.0062, mean=0.99)
    said = _shortfall(cmap, (), config)  # type: ignore[arg-type]
    assert "0.620% of the area's cells are seen by no sonar leg of any sortie" in said
    covered = SimpleNamespace(min_ratio=0.0065, uncovered_ratio=0.0, mean=0.99)
    assert "seen by no sonar leg" not in _shortfall(covered, (), config)  # type: ignore[arg-type]
