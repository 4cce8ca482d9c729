from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner, Result
from mavlink_peers import ArduLikeVehicle, LossyRelay, PtyLine, free_port, mavsdk_vehicle
from pymavlink import mavutil

from auvmission.errors import AuvMissionWarning, InputError, LinkError, MissionTypeIgnored
from auvmission.formats import read_mission, waypoints_text
from auvmission.item_rules import DO_DIGICAM_CONFIGURE, DO_DIGICAM_CONTROL
from auvmission.items import (
    DO_CHANGE_SPEED,
    DO_JUMP,
    FRAME_GLOBAL_RELATIVE_ALT,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_WAYPOINT,
    Mission,
    MissionItem,
)
from auvmission.link import Link, connect
from auvmission.transfer import UploadResult
from auvmission.wire import compare, compare_items, mav, sendable_parts, wire_xy
from cli.main import main


def big_mission(n: int) -> Mission:
    """n items (home included): waypoints at depth with surfacings and a speed change, with
    float parameters that float32 cannot hold exactly."""
    home = MissionItem(NAV_WAYPOINT, 0, 41.2035, -8.7633, 0.0)
    items: list[MissionItem] = [MissionItem(DO_CHANGE_SPEED, 2, params=(1.0, 1.7, -1.0, 0.0))]
    k = 0
    while len(items) < n - 1:
        lat, lon = 41.2035 + 1.234567e-5 * k, -8.7633 + 0.987654e-5 * k
        items.append(
            MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, lat, lon, -20.123, (0.0, 2.1, 0.0, 0.0))
        )
        if k % 9 == 8 and len(items) < n - 3:
            items.append(MissionItem(NAV_LAND, FRAME_GLOBAL_RELATIVE_ALT, lat, lon, 0.0))
            items.append(
                MissionItem(NAV_LOITER_TIME, FRAME_GLOBAL_RELATIVE_ALT, lat, lon, 0.0, (60.0, 0.0, 0.0, 0.0))
            )
        k += 1
    return Mission(home, tuple(items[: n - 1]))


def check_received(plan, mission: Mission) -> None:
    """What MAVSDK's server received, field by field, against the file: its items without the
    home line (MAVSDK's server is a generic autopilot, where item 0 is a mission item)."""
    got = plan.mission_items
    sent = mission.items
    assert len(got) == len(sent)
    for seq, (g, s) in enumerate(zip(got, sent, strict=True)):
        assert g.seq == seq and g.command == s.command and g.frame == s.frame
        assert g.x == round(s.lat_deg * 1e7) and g.y == round(s.lon_deg * 1e7)
        assert g.z == pytest.approx(s.alt_m, rel=1e-6)
        assert [g.param1, g.param2, g.param3, g.param4] == pytest.approx(list(s.params), rel=1e-6)


@contextmanager
def vehicle_link(
    kind: type[ArduLikeVehicle] = ArduLikeVehicle, **vehicle_kw: Any
) -> Iterator[tuple[ArduLikeVehicle, Link]]:
    """An ArduPilot-like vehicle (``kind``, a subclass that misbehaves; ``vehicle_kw``: its
    options) and a link to it, with short waits (0.3 s, 2 retries), its heartbeat heard; the
    vehicle is stopped afterwards."""
    port = free_port()
    vehicle = kind(port, **vehicle_kw)
    vehicle.start()
    try:
        with connect(f"udpout:127.0.0.1:{port}", timeout_s=0.3, retries=2) as link:
            link.wait_vehicle(timeout_s=5.0)
            yield vehicle, link
    finally:
        vehicle.stop()


def wait_for(predicate, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()


def test_pymavlink_speaks_mavlink2() -> None:
    assert mav.WIRE_PROTOCOL_VERSION == "2.0"


def _transport(kind: str):
    """(vehicle connection for MAVSDK, our connection string, cleanup)."""
    if kind == "udp":
        port = free_port()
        return f"udpin://0.0.0.0:{port}", f"udpout:127.0.0.1:{port}", None
    if kind == "tcp":
        port = free_port(socket.SOCK_STREAM)
        return f"tcpin://127.0.0.1:{port}", f"tcp:127.0.0.1:{port}", None
    line = PtyLine()
    line.start()
    return f"serial://{line.a}:57600", f"serial:{line.b}:57600", line


@pytest.mark.parametrize("kind", ["udp", "tcp", "serial"])
def test_mavsdk_vehicle_upload_download_verify_clear_1000_items(kind: str) -> None:
    vehicle_url, our_url, line = _transport(kind)
    mission = big_mission(1001)  # home and 1,000 items
    try:
        with mavsdk_vehicle(vehicle_url) as vehicle:
            link = None
            for _ in range(20):  # TCP: the server may need a moment to listen
                try:
                    link = connect(our_url)
                    break
                except LinkError:
                    time.sleep(0.1)
            assert link is not None
            with link:
                found = link.wait_vehicle(timeout_s=10)
                assert (found.system, found.component) == (1, 1)
                result = link.upload(mission, verify=True)
                assert result.items == 1000 and result.verified
                assert wait_for(lambda: vehicle.received)
                status, plan = vehicle.received[-1]
                assert int(status) == 1  # SUCCESS
                check_received(plan, mission)
                assert compare(mission, link.download(), ardupilot=False) == []
                link.clear()
                assert link.download() == []
                assert wait_for(lambda: vehicle.cleared)
    finally:
        if line is not None:
            line.stop()


def test_mavsdk_vehicle_through_5_percent_loss_both_ways() -> None:
    port = free_port()
    mission = big_mission(401)  # 1,000 items are the lossless test's; here the loss is the point
    with mavsdk_vehicle(f"udpin://0.0.0.0:{port}") as vehicle:
        relay = LossyRelay(port, loss=0.05, seed=5)
        relay.start()
        try:
            with connect(f"udpout:127.0.0.1:{relay.port}") as link:
                link.wait_vehicle(timeout_s=10)
                result = link.upload(mission, verify=True)
                assert result.verified
            assert relay.dropped > 20  # the loss really happened
            assert wait_for(lambda: vehicle.received)
            check_received(vehicle.received[-1][1], mission)
        finally:
            relay.stop()


@pytest.mark.slow
def test_ardupilot_like_vehicle_through_20_percent_loss() -> None:
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    relay = LossyRelay(port, loss=0.20, seed=7)
    relay.start()
    mission = big_mission(200)
    try:
        with connect(f"udpout:127.0.0.1:{relay.port}") as link:
            found = link.wait_vehicle(timeout_s=15)
            assert found.ardupilot
            result = link.upload(mission, verify=True)
            assert result.verified
        assert relay.dropped > 20
        stored = vehicle.stored
        assert len(stored) == 200
        # ArduPilot keeps its own home as item 0; the rest is ours
        assert stored[5].x == round(mission.all_items[5].lat_deg * 1e7)
    finally:
        relay.stop()
        vehicle.stop()


def test_link_that_dies_mid_upload_fails_within_the_timeout_and_says_so(tmp_path: Path) -> None:
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    relay = LossyRelay(port, loss=0.0, stop_after=60)
    relay.start()
    path = tmp_path / "m.waypoints"
    path.write_text(waypoints_text(big_mission(300)))
    try:
        start = time.monotonic()
        result = CliRunner().invoke(
            main, ["upload", str(path), "--connect", f"udpout:127.0.0.1:{relay.port}"]
        )
        elapsed = time.monotonic() - start
    finally:
        relay.stop()
        vehicle.stop()
    assert result.exit_code == 1
    assert "upload failed: the vehicle stopped answering after" in result.output
    assert "ArduPilot vehicle cuts its mission to the new count" in result.output
    assert "uploaded" not in result.output
    assert elapsed < 20


@pytest.mark.parametrize(
    ("vehicle_kw", "message"),
    [
        ({"capacity": 50}, "no room for 120 items (NO_SPACE)"),
        ({"reject": (7, 9)}, "rejected param4 = 0 of item 7 (NAV_WAYPOINT) (INVALID_PARAM4)"),
        ({"reject": (3, 2)}, "does not support the frame of item 3"),
        ({"reject": (4, 14)}, "another ground station is uploading"),
    ],
    ids=["no-space", "invalid-param", "unsupported-frame", "denied"],
)
def test_a_nack_gives_its_specific_message(vehicle_kw: dict, message: str, tmp_path: Path) -> None:
    port = free_port()
    vehicle = ArduLikeVehicle(port, **vehicle_kw)
    vehicle.start()
    path = tmp_path / "m.waypoints"
    path.write_text(waypoints_text(big_mission(120)))
    try:
        result = CliRunner().invoke(
            main, ["upload", str(path), "--connect", f"udpout:127.0.0.1:{port}", "--json"]
        )
    finally:
        vehicle.stop()
    assert result.exit_code == 1
    assert message in result.output
    assert result.stdout == ""  # no JSON claiming anything
    # ArduPilot answers a count it cannot hold before it truncates its mission
    # (MissionItemProtocol::handle_mission_count); a refused item comes after the truncation
    kept = "still holds its previous mission" in result.output
    assert kept == ("capacity" in vehicle_kw), result.output


def test_a_download_the_vehicle_refuses_says_why_at_once(tmp_path: Path) -> None:
    """Found by an audit: a MISSION_ACK DENIED answering MISSION_REQUEST_LIST was ignored, and the
    download failed 10 s later as "the vehicle did not answer"."""
    port = free_port()
    vehicle = ArduLikeVehicle(port, deny_download=mav.MAV_MISSION_DENIED)
    vehicle.start()
    out = tmp_path / "d.waypoints"
    start = time.monotonic()
    try:
        result = CliRunner().invoke(
            main, ["download", "--connect", f"udpout:127.0.0.1:{port}", "-o", str(out)]
        )
    finally:
        vehicle.stop()
    assert result.exit_code == 1 and not out.exists()
    assert "download failed: the vehicle refused MISSION_REQUEST_LIST: the vehicle denied" in result.output
    assert time.monotonic() - start < 5.0


def test_a_download_answered_by_an_acceptance_says_what_the_vehicle_answered() -> None:
    """Found by an audit: a vehicle answering MISSION_REQUEST_LIST with MISSION_ACK ACCEPTED (no
    MISSION_COUNT) was reported as one that "did not answer"."""
    with vehicle_link(deny_download=mav.MAV_MISSION_ACCEPTED) as (_, link):
        with pytest.raises(LinkError) as raised:
            link.download()
    said = str(raised.value)
    assert said.startswith(
        "download failed: the vehicle answered MISSION_REQUEST_LIST with MISSION_ACK (ACCEPTED) "
        "instead of MISSION_COUNT, 3 times in 3 requests"
    ), said
    assert "did not answer" not in said


def test_no_vehicle_heard_is_a_clear_error() -> None:
    result = CliRunner().invoke(
        main, ["clear", "--connect", f"udpout:127.0.0.1:{free_port()}", "--wait", "1"]
    )
    assert result.exit_code == 1
    assert "no vehicle heard" in result.output and "HEARTBEAT" in result.output


def test_cli_upload_download_clear_with_an_ardupilot_like_vehicle(tmp_path: Path) -> None:
    port = free_port()
    vehicle = ArduLikeVehicle(port, use_request_int=True)
    vehicle.start()
    url = f"udpout:127.0.0.1:{port}"
    mission = big_mission(40)
    src = tmp_path / "m.waypoints"
    src.write_text(waypoints_text(mission))
    try:
        up = CliRunner().invoke(main, ["upload", str(src), "--connect", url, "--verify", "--json"])
        assert up.exit_code == 0, up.output
        summary = json.loads(up.stdout)
        assert summary["items"] == 40 and summary["verified"] is True
        out = tmp_path / "back.plan"
        down = CliRunner().invoke(main, ["download", "--connect", url, "-o", str(out)])
        assert down.exit_code == 0, down.output
        with pytest.warns(AuvMissionWarning, match="1,535 km from the nearest waypoint"):
            back = read_mission(out)  # the vehicle's own home (Zurich) is far from these waypoints
        assert compare(mission, list(back.all_items), ardupilot=True) == []
        assert back.home.lat_deg == pytest.approx(ArduLikeVehicle.HOME[0], abs=1e-7)  # its own home
        cleared = CliRunner().invoke(main, ["clear", "--connect", url])
        assert cleared.exit_code == 0 and len(vehicle.stored) == 1
        assert "its geofence and rally points are left" in cleared.output  # other mission types
    finally:
        vehicle.stop()


def test_signing_keeps_unsigned_ground_stations_out(tmp_path: Path) -> None:
    key = os.urandom(32)
    keyfile = tmp_path / "link.key"
    keyfile.write_text(key.hex())
    port = free_port()
    vehicle = ArduLikeVehicle(port, signing_key=key)
    vehicle.start()
    src = tmp_path / "m.waypoints"
    src.write_text(waypoints_text(big_mission(30)))
    url = f"udpout:127.0.0.1:{port}"
    try:
        signed = CliRunner().invoke(
            main, ["upload", str(src), "--connect", url, "--signing-key", str(keyfile)]
        )
        assert signed.exit_code == 0, signed.output
        assert len(vehicle.stored) == 30
        vehicle.stored = vehicle.stored[:1]
        unsigned = CliRunner().invoke(main, ["upload", str(src), "--connect", url])
        assert unsigned.exit_code == 1
        assert "before it requested any item" in unsigned.output
        assert len(vehicle.stored) == 1  # the vehicle never took the unsigned count
    finally:
        vehicle.stop()


#: A plan that is quick to make: a low certainty, a short search, coarse cells.
QUICK_PLAN = "[requirements]\ncertainty = 0.9\n[optimizer]\niterations = 10\ncell_m = [25.0, 2.0]\n"


def plan_and_upload(area: Path, tmp_path: Path, *extra: str) -> tuple[ArduLikeVehicle, Result, Path]:
    """``plan`` of QUICK_PLAN over ``area`` into ``tmp_path/out``, uploaded to an ArduPilot-like
    vehicle (stopped afterwards): the vehicle, the command's result and the plan's folder."""
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    toml = tmp_path / "quick.toml"
    toml.write_text(QUICK_PLAN)
    out = tmp_path / "out"
    try:
        args = ["plan", str(area), "--config", str(toml), "-o", str(out), *extra]
        result = CliRunner().invoke(main, [*args, "--upload", f"udpout:127.0.0.1:{port}"])
    finally:
        vehicle.stop()
    return vehicle, result, out


def test_plan_upload_sends_the_planned_mission(reference_area: Path, tmp_path: Path) -> None:
    vehicle, result, out = plan_and_upload(reference_area, tmp_path, "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["upload"]["verified"] is True
    written = read_mission(out / "mission.waypoints")
    assert len(vehicle.stored) == len(written)
    assert compare(written, [_as_item(m) for m in vehicle.stored], ardupilot=True) == []


def _as_item(msg) -> MissionItem:
    params = (msg.param1, msg.param2, msg.param3, msg.param4)
    return MissionItem(
        msg.command, msg.frame, msg.x / 1e7, msg.y / 1e7, msg.z, params, bool(msg.autocontinue)
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["upload", "MISSION", "--connect", "bogus"], "connection 'bogus' is not valid"),
        (["upload", "MISSION", "--connect", "/dev/ttyNOPE", "--wait", "1"], "cannot open /dev/ttyNOPE"),
        (["download", "--connect", "udpout:127.0.0.1:9", "-o", "OUT.csv"], "has an unknown type"),
        (["upload", "MISSION", "--connect", "udpout:127.0.0.1:9", "--signing-key", "abc"], "32 bytes"),
        # found by an audit: an empty key (a script's unset $KEY) sent unsigned without a word
        (["upload", "MISSION", "--connect", "udpout:127.0.0.1:9", "--signing-key", ""], "32 bytes"),
        # the ground station's own id: a vehicle with it was never heard, whatever the wait
        (["upload", "MISSION", "--connect", "udpout:127.0.0.1:9", "--target-system", "255"], "1<=x<=254"),
        # found by an audit: refused only after the download
        (
            "download --connect udpout:127.0.0.1:9 -o OUT.waypoints --only mission --only fence".split(),
            "holds one mission type, not mission and fence",
        ),
        # found by an audit: accepted, then "no vehicle with component 0 heard"
        (["upload", "MISSION", "--connect", "udpout:127.0.0.1:9", "--target-component", "0"], "1<=x<=255"),
        # found by an audit: the last --only was sent alone, and said to succeed
        (
            "upload MISSION --connect udpout:127.0.0.1:9 --only mission --only fence".split(),
            "give one mission type (mission, fence were given)",
        ),
    ],
    ids=[
        "bad-url",
        "no-serial-device",
        "bad-output-type",
        "bad-key",
        "empty-key",
        "target-255",
        "two-types",
        "component-0",
        "upload-two-types",
    ],
)
def test_link_commands_refuse_bad_input_in_one_line(args: list[str], message: str, tmp_path: Path) -> None:
    mission = tmp_path / "m.waypoints"
    mission.write_text(waypoints_text(big_mission(5)))
    out = tmp_path / "out.csv"
    outs = {"OUT.csv": str(out), "OUT.waypoints": str(tmp_path / "out.waypoints")}
    args = [str(mission) if a == "MISSION" else outs.get(a, a) for a in args]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 1
    assert message in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not out.exists()


# --- mission types and MAV_FRAME_MISSION (issue 10) --------------------------------------------


def test_mavsdk_receives_mission_frame_params_unscaled() -> None:
    """DO_DIGICAM_CONTROL (203) with param5 = 1 in MAV_FRAME_MISSION reaches the vehicle as 1."""
    port = free_port()
    home = MissionItem(NAV_WAYPOINT, 0, 41.2035, -8.7633, 0.0)
    items = (
        MissionItem(203, 2, 1.0, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0)),
        MissionItem(
            NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, 41.2036, -8.7634, -5.0, (0.0, 2.0, 0.0, math.nan)
        ),
        MissionItem(DO_CHANGE_SPEED, 2, -3.0, 7.0, 0.0, (1.0, 1.5, -1.0, 0.0)),
    )
    got, back = _through_mavsdk(Mission(home, items), port)
    assert (got[0].command, got[0].frame, got[0].x, got[0].y) == (203, 2, 1, 0)
    assert (got[2].x, got[2].y) == (-3, 7)
    assert got[1].x == round(41.2036 * 1e7) and math.isnan(got[1].param4)
    assert back[0].lat_deg == 1.0 and math.isnan(back[1].params[3])


def _through_mavsdk(mission: Mission, port: int) -> tuple[list, list[MissionItem]]:
    """Upload (verified) to MAVSDK's mission server: the items it received, and a download."""
    with mavsdk_vehicle(f"udpin://0.0.0.0:{port}") as vehicle:
        with connect(f"udpout:127.0.0.1:{port}") as link:
            link.wait_vehicle(timeout_s=10)
            assert link.upload(mission, verify=True).verified
            assert wait_for(lambda: vehicle.received)
            return vehicle.received[-1][1].mission_items, link.download()


def test_a_half_in_mission_frame_cannot_be_sent_unchanged() -> None:
    mission = Mission(MissionItem(NAV_WAYPOINT, 0, 41.2, -8.7, 0.0), (MissionItem(203, 2, 1.5, 0.0, 0.0),))
    with pytest.raises(
        InputError, match=r"x \(param5\) = 1.5: MISSION_ITEM_INT carries it as a whole number"
    ):
        wire_xy(mission.items[0])
    with pytest.raises(InputError, match=r"^mission item 1: DO_DIGICAM_CONTROL in MAV_FRAME_MISSION"):
        sendable_parts(mission)


def test_upload_refuses_an_unsendable_item_before_sending(tmp_path: Path) -> None:
    src = tmp_path / "cam.waypoints"
    src.write_text(
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t41.2\t-8.7\t0\t1\n1\t0\t2\t203\t0\t0\t0\t0\t1.5\t0\t0\t1\n"
    )
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    try:
        result = CliRunner().invoke(main, ["upload", str(src), "--connect", f"udpout:127.0.0.1:{port}"])
    finally:
        vehicle.stop()
    assert result.exit_code == 1 and "mission item 1" in result.output and "uploaded" not in result.output
    assert len(vehicle.stored) == 1  # nothing was sent: ArduPilot would have dropped its mission


def _fenced_plan(path: Path) -> Path:
    from auvmission.formats import plan_text

    corners = ((41.20, -8.77), (41.20, -8.75), (41.21, -8.75), (41.21, -8.77))
    vertices = [MissionItem(5001, 0, lat, lon, 0.0, (4.0, 0.0, 0.0, 0.0)) for lat, lon in corners]
    fence = (*vertices, MissionItem(5004, 0, 41.205, -8.76, 0.0, (25.0, 0.0, 0.0, 0.0)))
    rally = (MissionItem(5100, 3, 41.2010, -8.7610, 0.0), MissionItem(5100, 3, 41.2090, -8.7590, 0.0))
    mission = big_mission(12)
    path.write_text(plan_text(Mission(mission.home, mission.items, fence, rally), cruise_speed_mps=1.0))
    return path


def test_fence_and_rally_go_as_their_own_mission_types(tmp_path: Path) -> None:
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    url = f"udpout:127.0.0.1:{port}"
    src = _fenced_plan(tmp_path / "fenced.plan")
    try:
        up = CliRunner().invoke(main, ["upload", str(src), "--connect", url, "--verify", "--json"])
        assert up.exit_code == 0, up.output
        summary = json.loads(up.stdout)
        assert summary["by_type"] == {"mission": 12, "fence": 5, "rally": 2} and summary["verified"]
        assert len(vehicle.stores[0]) == 12  # no fence vertex became a mission item
        assert [m.command for m in vehicle.stores[1]] == [5001] * 4 + [5004]
        assert vehicle.stores[1][0].x == round(41.20 * 1e7) and vehicle.stores[1][4].param1 == 25.0
        assert [m.command for m in vehicle.stores[2]] == [5100, 5100]
        vehicle.stores[1] = []
        only = CliRunner().invoke(main, ["upload", str(src), "--connect", url, "--only", "fence", "--json"])
        assert only.exit_code == 0, only.output
        assert json.loads(only.stdout)["by_type"] == {"fence": 5} and len(vehicle.stores[1]) == 5
        out = tmp_path / "back.geojson"
        down = CliRunner().invoke(
            main, ["download", "--connect", url, "-o", str(out), "--only", "fence", "--only", "rally"]
        )
        assert down.exit_code == 0, down.output
        back = read_mission(out)
        assert (len(back.fence), len(back.rally), back.items) == (5, 2, ())
        # found by an audit: the count said 1 (the empty mission's home), not the fence's
        assert f"downloaded 7 items (5 fence, 2 rally) to {out}" in down.output
    finally:
        vehicle.stop()


def test_mavsdk_receives_fence_and_rally_as_their_own_mission_types(tmp_path: Path) -> None:
    port = free_port()
    src = _fenced_plan(tmp_path / "fenced.plan")
    with mavsdk_vehicle(f"udpin://0.0.0.0:{port}") as vehicle:
        up = CliRunner().invoke(
            main, ["upload", str(src), "--connect", f"udpout:127.0.0.1:{port}", "--verify", "--json"]
        )
        assert up.exit_code == 0, up.output
        # the mission's 11 items: no home line to a generic autopilot
        assert json.loads(up.stdout)["by_type"] == {"mission": 11, "fence": 5, "rally": 2}
        assert wait_for(lambda: len(vehicle.received) == 3)
    plans = [plan.mission_items for _, plan in vehicle.received]
    assert [len(p) for p in plans] == [11, 5, 2]
    assert {it.mission_type for it in plans[1]} == {mav.MAV_MISSION_TYPE_FENCE}
    assert {it.mission_type for it in plans[2]} == {mav.MAV_MISSION_TYPE_RALLY}
    assert [it.command for it in plans[1]] == [5001] * 4 + [5004]
    assert plans[1][0].x == round(41.20 * 1e7) and plans[1][4].param1 == 25.0
    assert plans[2][1].y == round(-8.7590 * 1e7)


@pytest.mark.parametrize("vehicle_kind", ["mavsdk", "ardupilot-like"])
def test_a_header_only_file_uploads_an_empty_mission(vehicle_kind: str, tmp_path: Path) -> None:
    src = tmp_path / "empty.txt"
    src.write_text("QGC WPL 110\n")
    port = free_port()
    args = ["upload", str(src), "--connect", f"udpout:127.0.0.1:{port}", "--verify", "--json"]
    if vehicle_kind == "mavsdk":
        with mavsdk_vehicle(f"udpin://0.0.0.0:{port}"):
            result = CliRunner().invoke(main, args)
    else:
        vehicle = ArduLikeVehicle(port)
        vehicle.start()
        try:
            result = CliRunner().invoke(main, args)
        finally:
            vehicle.stop()
        assert len(vehicle.stored) == 1  # its own home alone
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["by_type"] == {"mission": 0}


def test_mavsdk_receives_local_frame_x_y_in_metres_times_1e4() -> None:
    """Found by an audit: x/y of a MAV_FRAME_LOCAL_NED item went out as metres x 1e7 (the vehicle
    read 10.5 m as 10,500 m) and the verifying download, scaled the same way, passed."""
    port = free_port()
    home = MissionItem(NAV_WAYPOINT, 0, 41.2035, -8.7633, 0.0)
    got, back = _through_mavsdk(Mission(home, (MissionItem(NAV_WAYPOINT, 1, 10.5, 20.25, 5.0),)), port)
    assert (got[0].frame, got[0].x, got[0].y) == (1, 105_000, 202_500)  # MAVLink: metres x 1e4
    assert (back[0].lat_deg, back[0].lon_deg) == (10.5, 20.25)
    far = Mission(home, (MissionItem(NAV_WAYPOINT, 1, 500_000.0, 0.0, 5.0),))
    with pytest.raises(
        InputError, match=r"^mission item 1: NAV_WAYPOINT in local frame 1 .* at most 214,748"
    ):
        sendable_parts(far)  # refused before anything is sent


def test_a_fence_without_mission_items_leaves_the_vehicles_mission_alone() -> None:
    """Found by an audit: a fence-only .plan (QGroundControl writes its planned home into every
    plan) uploaded a home-only mission too, and the vehicle's 42-item mission was gone."""
    from auvmission.wire import mission_parts

    home = MissionItem(NAV_WAYPOINT, 0, 41.2035, -8.7633, 0.0)
    fence = tuple(
        MissionItem(5001, 0, lat, lon, 0.0, (3.0, 0.0, 0.0, 0.0))
        for lat, lon in ((41.2, -8.76), (41.21, -8.76), (41.21, -8.75))
    )
    assert list(mission_parts(Mission(home, (), fence))) == ["fence"]
    assert list(mission_parts(Mission(home))) == ["mission"]  # a home-only mission file
    assert list(mission_parts(Mission(home, (MissionItem(NAV_WAYPOINT, 3, 41.2, -8.76, -5.0),), fence))) == [
        "mission",
        "fence",
    ]
    with pytest.raises(InputError, match="holds no mission items to send"):
        mission_parts(Mission(home, (), fence), "mission")


def test_a_tcp_vehicle_that_closes_the_link_is_one_error_not_a_flood(capfd) -> None:
    """Found by an audit: a vehicle that closed its TCP connection mid-upload made pymavlink print
    "EOF on TCP socket" over a million times while the transfer waited, then "stopped answering"."""
    import threading

    from pymavlink.dialects.v20 import ardupilotmega

    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]

    def vehicle() -> None:  # one heartbeat, then it hangs up once the upload begins
        conn, _ = server.accept()
        peer = ardupilotmega.MAVLink(None, srcSystem=1, srcComponent=1)
        hb = peer.heartbeat_encode(mav.MAV_TYPE_SUBMARINE, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0)
        conn.sendall(hb.pack(peer))
        time.sleep(0.5)
        conn.close()

    thread = threading.Thread(target=vehicle, daemon=True)
    thread.start()
    with connect(f"tcp:127.0.0.1:{port}") as link:
        link.wait_vehicle(timeout_s=5.0)
        thread.join(timeout=5.0)
        start = time.monotonic()
        with pytest.raises(LinkError, match="the other end closed the TCP connection") as lost:
            link.upload(big_mission(20))
        assert time.monotonic() - start < 5.0
    # found by an audit: what the vehicle holds was not said
    assert (
        "before any item was sent; an ArduPilot vehicle cuts its mission to the new count when it takes"
        in str(lost.value)
    )
    server.close()
    out, err = capfd.readouterr()
    assert "EOF on TCP socket" not in out + err and "closed by peer" not in out + err


def test_a_tcp_host_that_never_answers_is_given_up_in_seconds(monkeypatch) -> None:
    """Found by an audit: a TCP host that drops connection attempts (switched off, firewalled)
    held `upload --connect tcp:...` for minutes: pymavlink's connect has no timeout. Here a
    listener whose backlog is full drops them; each attempt gives up after the timeout."""
    import auvmission.link

    monkeypatch.setattr(auvmission.link, "TCP_CONNECT_TIMEOUT_S", 0.3)
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(0)
    port = listener.getsockname()[1]
    fill = []
    for _ in range(3):  # fill the backlog: the kernel drops the next SYNs
        s = socket.socket()
        s.setblocking(False)
        try:
            s.connect(("127.0.0.1", port))
        except BlockingIOError:
            pass
        fill.append(s)
    start = time.monotonic()
    try:
        with pytest.raises(LinkError, match=r"cannot open tcp:127.0.0.1:\d+: no answer within 0.3 s"):
            connect(f"tcp:127.0.0.1:{port}")
    finally:
        for s in fill:
            s.close()
        listener.close()
    assert time.monotonic() - start < 10.0
    assert socket.getdefaulttimeout() is None  # the process's default is given back


def test_a_failed_fence_upload_says_what_becomes_of_the_fence(tmp_path: Path) -> None:
    """Found by an audit: a refused fence was reported as "the vehicle still holds its previous
    mission"; ArduPilot receives a fence into a buffer and keeps the old one until it is complete."""
    port = free_port()
    vehicle = ArduLikeVehicle(port, reject=(3, mav.MAV_MISSION_INVALID_PARAM1))
    vehicle.start()
    src = _fenced_plan(tmp_path / "fenced.plan")
    try:
        result = CliRunner().invoke(
            main, ["upload", str(src), "--connect", f"udpout:127.0.0.1:{port}", "--only", "fence"]
        )
    finally:
        vehicle.stop()
    assert result.exit_code == 1
    assert "fence: upload failed" in result.output
    assert "keeps its previous fence until a fence upload completes" in result.output
    assert "previous mission" not in result.output and "cuts its" not in result.output


def test_a_vehicle_that_speaks_mavlink_1_is_named_when_it_does_not_answer() -> None:
    """Found by an audit: a MAVLink 1 vehicle (its heartbeat heard, our MAVLink 2 messages not
    understood) failed as "stopped answering" with no hint why."""
    import threading

    from pymavlink import mavutil

    port = free_port()
    peer = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=1, source_component=1)
    stop = threading.Event()

    def vehicle() -> None:  # heartbeats in MAVLink 1, deaf to everything else
        while not stop.is_set():
            peer.recv_match(blocking=True, timeout=0.1)
            hb = peer.mav.heartbeat_encode(mav.MAV_TYPE_SUBMARINE, mav.MAV_AUTOPILOT_PX4, 0, 0, 0)
            peer.mav.send(hb, force_mavlink1=True)

    thread = threading.Thread(target=vehicle, daemon=True)
    thread.start()
    try:
        with connect(f"udpout:127.0.0.1:{port}", timeout_s=0.2, retries=2) as link:
            assert link.wait_vehicle(timeout_s=5.0).mavlink1
            with pytest.raises(LinkError, match="its heartbeat came in MAVLink 1"):
                link.upload(big_mission(5))
            with pytest.raises(LinkError, match=r"did not answer MISSION_REQUEST_LIST .* MAVLink 1"):
                link.download()
    finally:
        stop.set()
        thread.join(timeout=5.0)
        peer.close()


def test_a_vehicle_silent_after_the_last_item_is_said_to_be_unchecked() -> None:
    """Found by an audit: a vehicle that took every item and then fell silent failed after about
    twice the documented wait, its message naming only the first: the download that would show
    whether it holds the mission waits too."""
    with vehicle_link(use_request_int=True, mute_when_complete=True) as (_, link):
        with pytest.raises(LinkError, match=r"after 6 of 6 items \(nothing for 0.6 s, nor did a download"):
            link.upload(big_mission(6))


def test_a_vehicle_that_denies_each_repeated_count_is_said_to_be_busy() -> None:
    """Found by an audit: DENIED answering a repeated MISSION_COUNT (read as busy with the first
    count's transfer) was forgotten, and the upload ended as plain silence."""
    with vehicle_link(busy=True) as (_, link):
        with pytest.raises(LinkError, match="repeated MISSION_COUNT with DENIED"):
            link.upload(big_mission(6))


def _upload_to(
    generic: bool, mission: Mission, *, download: bool = True
) -> tuple[UploadResult, list[MissionItem], Mission | None]:
    """Upload (verified) to the ArduPilot-like vehicle or its generic mode: the result, the
    items it stored, and the mission downloaded again (with ``download``)."""
    port = free_port()
    vehicle = ArduLikeVehicle(port, generic=generic)
    vehicle.start()
    try:
        with connect(f"udpout:127.0.0.1:{port}", timeout_s=0.3, retries=2) as link:
            link.wait_vehicle(timeout_s=5.0)
            result = link.upload(mission, verify=True)
            back = link.download_mission() if download else None
    finally:
        vehicle.stop()
    return result, [_as_item(m) for m in vehicle.stored], back


@pytest.mark.parametrize("generic", [True, False])
def test_the_home_line_goes_to_ardupilot_only(generic: bool) -> None:
    """Found by an audit: a mission file's home line went as item 0 to every vehicle. ArduPilot
    keeps it as its home; MAVLink's other autopilots (PX4, a generic one) fly item 0 as the first
    mission item: a waypoint at the launch point, or at 0 deg N 0 deg E for a file with no home.
    QGroundControl sends a .waypoints home line and a .plan's planned home to ArduPilot only, and
    MAVSDK's .plan import adds home for ArduPilot only."""
    mission = big_mission(5)
    result, stored, back = _upload_to(generic, mission)
    assert result.verified
    if generic:
        assert result.items == len(mission.items) == len(stored)
        assert compare(mission, stored, ardupilot=False) == []  # the items, no home line
        home = mission.home
        assert (
            f"home not sent (item 0, NAV_WAYPOINT at {home.lat_deg:.7f}, {home.lon_deg:.7f})" in result.note
        )
        assert "the file's item 1 is the vehicle's item 0" in result.note
        # downloaded: no home on the vehicle, every item after an unset home line
        assert not back.home_set
        assert compare_items(list(mission.items), list(back.items), skip_first=False) == []
        _, stored_again, _ = _upload_to(False, back)  # that download, to ArduPilot: the same items
        assert compare(mission, stored_again, ardupilot=True) == []
    else:
        assert result.items == len(mission.all_items) and compare(mission, stored, ardupilot=True) == []
        assert result.note == ""
        assert compare_items(list(mission.items), list(back.items), skip_first=False) == []


def test_an_item_0_that_is_no_home_goes_to_a_generic_vehicle_as_its_first_item() -> None:
    """A file another tool downloaded from a generic vehicle (item 0 a speed change, no home
    line) keeps its item 0 there, and the note says so."""
    speed = MissionItem(DO_CHANGE_SPEED, 2, params=(1.0, 1.5, -1.0, 0.0))
    mission = Mission(speed, big_mission(4).items)
    result, stored, _ = _upload_to(True, mission)
    assert len(stored) == len(mission.all_items) and compare(mission, stored, ardupilot=False) == []
    assert "item 0, DO_CHANGE_SPEED, is no home line: sent to" in result.note


def test_a_home_only_file_empties_a_generic_vehicle_s_mission_and_says_so() -> None:
    home = MissionItem(NAV_WAYPOINT, 0, 41.2035, -8.7633, 0.0)
    result, stored, _ = _upload_to(True, Mission(home), download=False)
    assert result.items == 0 and stored == []
    assert "the file holds home alone, so the vehicle's mission is now empty" in result.note


def test_a_download_from_a_generic_vehicle_counts_its_items_and_says_home_is_unset(tmp_path: Path) -> None:
    """Found by an audit: the count said one item more than the vehicle held (the file's unset
    home line), and nothing said why the file's home was 0, 0."""
    src = tmp_path / "m.waypoints"
    mission = big_mission(6)
    src.write_text(waypoints_text(mission))
    out = tmp_path / "back.waypoints"
    port = free_port()
    vehicle = ArduLikeVehicle(port, generic=True)
    vehicle.start()
    try:
        url = f"udpout:127.0.0.1:{port}"
        up = CliRunner().invoke(main, ["upload", str(src), "--connect", url, "--verify"])
        assert up.exit_code == 0, up.output
        down = CliRunner().invoke(main, ["download", "--connect", url, "-o", str(out), "--json"])
        assert down.exit_code == 0, down.output
        held = len(vehicle.stored)
    finally:
        vehicle.stop()
    report = json.loads(down.stdout)
    assert report["items"] == held == len(mission.items)
    assert "its mission holds no home, so the file's home line is unset" in report["note"]
    back = read_mission(out)
    assert not back.home_set and compare_items(list(mission.items), list(back.items), skip_first=False) == []


def _jump_loop() -> Mission:
    """Home, waypoints A and B, a jump back to A (item 1) three times, then a landing."""
    home = MissionItem(NAV_WAYPOINT, 0, 41.2035, -8.7633, 0.0)
    a = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, 41.204, -8.763, -10.0)
    b = MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, 41.214, -8.763, -10.0)
    jump = MissionItem(DO_JUMP, 2, params=(1.0, 3.0, 0.0, 0.0))
    land = MissionItem(NAV_LAND, FRAME_GLOBAL_RELATIVE_ALT, 41.214, -8.763, 0.0)
    return Mission(home, (a, b, jump, land))


@pytest.mark.parametrize("generic", [True, False])
def test_a_do_jump_goes_to_the_same_waypoint_on_every_autopilot(generic: bool) -> None:
    """Found by an audit: without the home line every item of a generic vehicle's mission is one
    place lower, but DO_JUMP kept the file's target: the loop back to waypoint A went to B (1.2
    km flown instead of 7.8 km), and the verified upload said nothing. QGroundControl lowers the
    target by one for such a vehicle; so does the upload now, and the download raises it again."""
    mission = _jump_loop()
    result, stored, back = _upload_to(generic, mission)
    assert result.verified
    jump = next(k for k, it in enumerate(stored) if it.command == DO_JUMP)
    target = int(stored[jump].params[0])
    assert stored[target] == mission.items[0]  # waypoint A, whatever the numbering
    assert ("each DO_JUMP's target is numbered so" in result.note) == generic
    assert back is not None and back.items == mission.items  # the download numbers it as the file


def test_a_jump_to_the_home_line_is_refused_for_a_generic_vehicle() -> None:
    home, a, b, _, land = _jump_loop().all_items
    mission = Mission(home, (a, b, MissionItem(DO_JUMP, 2, params=(0.0, 1.0, 0.0, 0.0)), land))
    with pytest.raises(InputError, match="DO_JUMP to item 0, the home line, which a vehicle that is not"):
        sendable_parts(mission, ardupilot=False)
    assert len(sendable_parts(mission, ardupilot=True)["mission"]) == 5


def test_a_download_from_a_generic_vehicle_keeps_its_loop_for_check_and_info(tmp_path: Path) -> None:
    """The downloaded file's jump goes to the waypoint the vehicle's did: ``check`` finds no
    error in it and ``info`` follows the loop as the vehicle flies it."""
    src, out = tmp_path / "loop.waypoints", tmp_path / "back.waypoints"
    src.write_text(waypoints_text(_jump_loop()))
    port = free_port()
    vehicle = ArduLikeVehicle(port, generic=True)
    vehicle.start()
    try:
        url = f"udpout:127.0.0.1:{port}"
        assert CliRunner().invoke(main, ["upload", str(src), "--connect", url, "--verify"]).exit_code == 0
        down = CliRunner().invoke(main, ["download", "--connect", url, "-o", str(out), "--json"])
        assert down.exit_code == 0, down.output
    finally:
        vehicle.stop()
    assert "each DO_JUMP's target is one more than on the vehicle" in json.loads(down.stdout)["note"]
    check = CliRunner().invoke(main, ["check", str(out), "--json"])
    assert check.exit_code == 0, check.output
    infos = [json.loads(CliRunner().invoke(main, ["info", str(p), "--json"]).stdout) for p in (src, out)]
    src_m, out_m = (info["length_m"] for info in infos)
    assert out_m > 7000 and 0 < src_m - out_m < 100  # the loop both ways; the file's leg from home alone


@pytest.mark.parametrize("frame", [0, 2, 3])
def test_a_camera_command_s_x_and_y_go_as_whole_numbers_in_every_frame(frame: int) -> None:
    """Found by an audit: DO_DIGICAM_CONTROL in frame 3 (as Mission Planner writes it) went with
    its shooting command x 1e7, so 1 arrived as 10,000,000 and the camera never fired, and the
    verified upload said nothing; a download made 1 of ArduPilot's x = 1 0.0000001. ArduPilot
    reads these commands' x/y as whole numbers in every frame (AP_Mission's exception list)."""
    home, a, b, _, land = _jump_loop().all_items
    shoot = MissionItem(DO_DIGICAM_CONTROL, frame, 1.0, 7.0, 0.0)
    configure = MissionItem(DO_DIGICAM_CONFIGURE, frame, 2.0, 0.0, 0.0, (1.0, 125.0, 4.0, 100.0))
    mission = Mission(home, (a, shoot, configure, b, land))
    result, stored, back = _upload_to(False, mission)
    assert result.verified
    # the vehicle's x/y as it stored them (the helper reads them as degrees x 1e7)
    wire = {(m.command, round(m.lat_deg * 1e7), round(m.lon_deg * 1e7)) for m in stored}
    assert (DO_DIGICAM_CONTROL, 1, 7) in wire and (DO_DIGICAM_CONFIGURE, 2, 0) in wire
    assert back is not None and back.items == mission.items


def test_a_camera_command_s_fractional_x_is_refused_before_sending() -> None:
    item = MissionItem(DO_DIGICAM_CONTROL, 3, 0.5, 0.0, 0.0)
    with pytest.raises(InputError, match=r"DO_DIGICAM_CONTROL in frame 3 has x \(param5\) = 0.5"):
        wire_xy(item)


def _failed_upload(vehicle: ArduLikeVehicle, port: int, mission: Mission, *, verify: bool = False) -> str:
    """The LinkError of an upload to ``vehicle`` on ``port`` (started here), with short timeouts."""
    vehicle.start()
    try:
        with connect(f"udpout:127.0.0.1:{port}", timeout_s=0.3, retries=2) as link:
            link.wait_vehicle(timeout_s=5.0)
            with pytest.raises(LinkError) as failed:
                link.upload(mission, verify=verify)
    finally:
        vehicle.stop()
    return str(failed.value)


def test_an_upload_the_vehicle_never_answered_says_its_mission_is_unknown() -> None:
    """Found by an audit: an ArduPilot vehicle that requires signing ignored an unsigned upload,
    kept its mission, and the error said it "now holds an incomplete mission"."""
    port = free_port()
    vehicle = ArduLikeVehicle(port, signing_key=bytes(range(32)))
    said = _failed_upload(vehicle, port, big_mission(6))
    assert "its heartbeat is signed and this link does not sign" in said and "--signing-key" in said
    assert "nothing shows whether this one did: it holds its previous mission, perhaps cut short" in said
    assert "now holds an incomplete" not in said


def test_a_clear_the_signing_vehicle_ignored_says_to_give_the_key() -> None:
    """Found by an audit: `clear` against a vehicle that requires signing, without a key, said only
    that it was not acknowledged; upload and download named the signing."""
    with vehicle_link(signing_key=bytes(range(32))) as (_, link):
        with pytest.raises(LinkError, match=r"did not acknowledge MISSION_CLEAR_ALL .*give --signing-key"):
            link.clear()


def test_an_upload_whose_last_acknowledgement_is_lost_says_it_may_be_whole() -> None:
    """Found by an audit: a vehicle that stored every item and then went silent was said to hold
    an incomplete mission; it held the whole new one."""
    mission = big_mission(6)
    port = free_port()
    vehicle = ArduLikeVehicle(port, mute_when_complete=True)
    said = _failed_upload(vehicle, port, mission)
    assert len(vehicle.stored) == len(mission.all_items)  # the whole new mission
    assert "it holds the new mission (its acknowledgement lost) or an incomplete mission" in said


def test_a_verify_whose_download_fails_says_the_upload_was_accepted() -> None:
    """Found by an audit: the error named the failed download only, as if the upload had failed."""
    mission = big_mission(6)
    port = free_port()
    vehicle = ArduLikeVehicle(port, deny_download=mav.MAV_MISSION_DENIED)
    said = _failed_upload(vehicle, port, mission, verify=True)
    assert said.startswith("mission: the vehicle accepted the upload (6 items), but the download to verify")
    assert said.endswith("it holds the new mission, not verified")
    assert len(vehicle.stored) == len(mission.all_items)


class _StallingVehicle(ArduLikeVehicle):
    """Answers no request for item 3 or later of a download; counts them."""

    asked = 0

    def _handle(self, msg) -> None:  # type: ignore[no-untyped-def]
        if msg.get_type() in ("MISSION_REQUEST_INT", "MISSION_REQUEST") and msg.seq >= 3:
            self.asked += 1
            return
        super()._handle(msg)


def test_a_download_that_stalls_says_how_many_requests_it_sent() -> None:
    """Found by an audit: it said "(5 retries)" where its adaptive wait had sent 23 requests."""
    port = free_port()
    vehicle = _StallingVehicle(port)
    vehicle.start()
    try:
        with connect(f"udpout:127.0.0.1:{port}", timeout_s=0.3, retries=2) as link:
            link.wait_vehicle(timeout_s=5.0)
            link.upload(big_mission(8))
            with pytest.raises(LinkError) as failed:
                link.download()
    finally:
        vehicle.stop()
    assert f"item 3 of 8 never arrived ({vehicle.asked} requests in " in str(failed.value)


def test_a_target_component_alone_that_is_not_heard_names_it_and_what_was_heard() -> None:
    """Found by an audit: `--target-component 5` alone said "no HEARTBEAT" though one came."""
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    try:
        with connect(f"udpout:127.0.0.1:{port}", timeout_s=0.3, retries=2) as link:
            with pytest.raises(LinkError) as failed:
                link.wait_vehicle(timeout_s=1.5, component=5)
    finally:
        vehicle.stop()
    assert "no vehicle with component 5 heard" in str(failed.value)
    assert "(heard only system 1 component 1)" in str(failed.value)


def test_upload_json_gives_the_note_of_a_file_without_mission_items(tmp_path: Path) -> None:
    """Found by an audit: the text said the vehicle's mission was as it was; --json said nothing."""
    from auvmission.formats import plan_text

    fenced = read_mission(_fenced_plan(tmp_path / "fenced.plan"))
    src = tmp_path / "fence-only.plan"
    src.write_text(plan_text(Mission(fenced.home, (), fenced.fence, fenced.rally), cruise_speed_mps=1.0))
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    try:
        url = f"udpout:127.0.0.1:{port}"
        result = CliRunner().invoke(main, ["upload", str(src), "--connect", url, "--json"])
    finally:
        vehicle.stop()
    assert result.exit_code == 0, result.output
    assert (
        "the file holds no mission items: the vehicle's mission is as it was"
        in json.loads(result.stdout)["note"]
    )


def interrupt_after(monkeypatch: pytest.MonkeyPatch, items: int) -> None:
    """Make an upload be interrupted (as by Ctrl-C) when the vehicle asks for the item after
    ``items`` items were sent."""
    import auvmission.transfer

    on_request = auvmission.transfer.UploadTransfer._on_request

    def stop_after(self, seq, now):
        if len(self.sent) == items:
            raise KeyboardInterrupt
        on_request(self, seq, now)

    monkeypatch.setattr(auvmission.transfer.UploadTransfer, "_on_request", stop_after)


@pytest.mark.parametrize("at", [0, 3, "verify"], ids=["before-any-item", "after-3-items", "while-verifying"])
def test_an_interrupted_upload_says_what_the_vehicle_now_holds(
    at: int | str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: an upload interrupted after items had gone said "nothing was written",
    though the ArduPilot vehicle had dropped its mission for the part received."""
    import auvmission.link
    import auvmission.transfer

    if at == "verify":

        def stop_verify(self, progress):
            raise KeyboardInterrupt

        monkeypatch.setattr(auvmission.link.Link, "_download_type", stop_verify)
    else:
        interrupt_after(monkeypatch, at)
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    src = tmp_path / "m.waypoints"
    src.write_text(waypoints_text(big_mission(6)))
    try:
        url = f"udpout:127.0.0.1:{port}"
        result = CliRunner().invoke(main, ["upload", str(src), "--connect", url, "--verify"])
    finally:
        vehicle.stop()
    assert result.exit_code == 1
    said = result.output.strip().splitlines()[-1]
    assert said.startswith("Error: interrupted; mission: ") and "nothing was written" not in said
    if at == "verify":
        assert "accepted the upload (6 items)" in said and "not verified" in said
    elif at == 0:
        assert (
            "stopped before any item was sent" in said
            and "holds its previous mission, perhaps cut short" in said
        )
    else:
        assert "stopped after 3 of 6 items" in said and "now holds an incomplete mission" in said


def test_a_vehicle_that_asks_for_an_item_the_upload_does_not_have_is_said_to() -> None:
    """Found by an audit: requests for an item past the count were ignored (rightly: a stale
    request), and the failure then read as a vehicle that stopped answering."""
    with vehicle_link(count_offset=1) as (_, link):
        with pytest.raises(
            LinkError, match=r"it asked for item 6, which this upload of 6 items does not"
        ) as failed:
            link.upload(big_mission(6))
    # a vehicle still asking has not completed the transfer (found by an audit: "it holds the new
    # mission (its acknowledgement lost) or an incomplete mission")
    assert "now holds an incomplete mission" in str(failed.value) and "the new mission" not in str(
        failed.value
    )


def test_an_interrupted_plan_upload_says_the_files_are_whole_and_what_the_vehicle_holds(
    reference_area: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    interrupt_after(monkeypatch, 2)
    _, result, out = plan_and_upload(reference_area, tmp_path)
    assert result.exit_code == 1
    said = result.output.strip().splitlines()[-1]
    assert said.startswith(
        f"Error: interrupted; {out} is complete; mission: the upload was stopped after 2 of"
    )
    assert "incomplete mission" in said and (out / "mission.waypoints").is_file()


def test_an_interrupted_clear_says_the_mission_may_be_cleared(monkeypatch: pytest.MonkeyPatch) -> None:
    import auvmission.link

    def stop(self):
        raise KeyboardInterrupt

    monkeypatch.setattr(auvmission.link.Link, "clear", stop)
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    try:
        result = CliRunner().invoke(main, ["clear", "--connect", f"udpout:127.0.0.1:{port}"])
    finally:
        vehicle.stop()
    assert result.exit_code == 1
    assert result.output.strip().splitlines()[-1] == (
        "Error: interrupted; MISSION_CLEAR_ALL may have reached the vehicle: download its mission to see "
        "if it was cleared"
    )


def test_a_downloaded_item_that_cannot_be_read_names_it_and_the_download() -> None:
    """Found by an audit: a vehicle's item with an infinite parameter was said in the item
    reader's words alone, without the download or the item's number."""
    bad = mav.MAVLink_mission_item_int_message(
        0, 0, 1, 3, mav.MAV_CMD_NAV_WAYPOINT, 0, 1, math.inf, 0, 0, 0, 412000000, -86000000, -5.0, 0
    )
    with vehicle_link() as (vehicle, link):
        vehicle.stored = [vehicle.stored[0], bad]
        with pytest.raises(LinkError, match=r"^download failed: the vehicle's item 1 of 2 is not a mission"):
            link.download_mission()


def test_a_failed_mission_upload_says_the_fence_and_rally_points_were_not_sent(tmp_path: Path) -> None:
    """Found by an audit: a mission item the vehicle refused (or a failed verify) ended the upload,
    and the message did not say that the file's fence and rally points were never sent."""
    port = free_port()
    vehicle = ArduLikeVehicle(port, reject=(3, mav.MAV_MISSION_INVALID_PARAM1))
    vehicle.start()
    src = _fenced_plan(tmp_path / "fenced.plan")
    try:
        result = CliRunner().invoke(main, ["upload", str(src), "--connect", f"udpout:127.0.0.1:{port}"])
    finally:
        vehicle.stop()
    assert result.exit_code == 1
    said = result.output.strip().splitlines()[-1]
    assert said.startswith("Error: mission: upload failed")
    assert said.endswith("; not sent: fence, rally (the vehicle keeps its own)")
    assert vehicle.stores[1] == [] and vehicle.stores[2] == []


@pytest.mark.parametrize(
    ("kinds", "said"),
    [
        (("mission",), "the vehicle holds no mission"),
        (("mission", "fence"), "the vehicle holds no mission and no fence"),
        (("fence", "rally"), "the vehicle holds no fence and no rally points"),
    ],
)
@pytest.mark.parametrize("generic", [True, False], ids=["generic", "ardupilot"])
def test_a_download_of_nothing_is_refused_whatever_types_are_asked(
    kinds: tuple[str, ...], said: str, generic: bool
) -> None:
    """Found by an audit: an empty generic vehicle's mission was an error, but asked with its
    fence it was written as a file of nothing; an ArduPilot vehicle's, its own home alone, was
    written as a home-only file."""
    with vehicle_link(generic=generic) as (_, link):
        link.clear()  # a cleared mission: nothing on a generic vehicle, ArduPilot's home alone
        with pytest.raises(LinkError, match=f"^{said}$"):
            link.download_mission(kinds=kinds)


def test_a_signing_link_to_a_vehicle_that_signs_with_another_key_says_so() -> None:
    """Found by an audit: a wrong key was said to be a vehicle that does not sign (pymavlink asks
    the unsigned callback of a message signed with another key too)."""
    port = free_port()
    vehicle = ArduLikeVehicle(port, signing_key=bytes(range(32)))
    vehicle.start()
    try:
        with connect(f"udpout:127.0.0.1:{port}", signing_key=bytes(range(1, 33))) as link:
            with pytest.raises(
                LinkError, match=r"\(\d+ HEARTBEAT\(s\) signed with another key: the vehicle signs"
            ):
                link.wait_vehicle(timeout_s=2.5)
    finally:
        vehicle.stop()


def test_a_signing_link_to_a_vehicle_that_does_not_sign_says_so() -> None:
    """Found by an audit: with a signing key and a vehicle that does not sign, the error said no
    vehicle was heard, though its (unsigned, so ignored) heartbeats came."""
    port = free_port()
    vehicle = ArduLikeVehicle(port)
    vehicle.start()
    try:
        with connect(f"udpout:127.0.0.1:{port}", signing_key=os.urandom(32)) as link:
            with pytest.raises(
                LinkError, match=r"\(\d+ unsigned HEARTBEAT\(s\), which a signing link ignores"
            ):
                link.wait_vehicle(timeout_s=2.5)
    finally:
        vehicle.stop()


def test_a_refused_clear_is_said_as_a_clear() -> None:
    """Found by an audit: an ERROR answering MISSION_CLEAR_ALL read "the vehicle rejected the
    mission (ERROR)"."""
    with vehicle_link(clear_result=mav.MAV_MISSION_ERROR) as (vehicle, link):
        with pytest.raises(
            LinkError, match=r"^clear failed: the vehicle answered MISSION_CLEAR_ALL with ERROR; its"
        ):
            link.clear()
        assert len(vehicle.stored) == 1  # its mission (home) is unchanged


def test_a_baud_rate_a_link_does_not_use_is_said() -> None:
    """Found by an audit: --baud was taken without a word with a UDP link."""
    url = f"udpout:127.0.0.1:{free_port()}"
    given = CliRunner().invoke(main, ["clear", "--connect", url, "--wait", "0.2", "--baud", "115200"])
    assert f"Warning: --baud 115200 is a serial link's rate: {url} does not use it" in given.stderr
    default = CliRunner().invoke(main, ["clear", "--connect", url, "--wait", "0.2"])
    assert "--baud" not in default.stderr


def test_a_verify_against_ardupilots_stored_form_passes_and_still_sees_a_change() -> None:
    """Found by an audit: a verify compared every field, and ArduPilot returns a waypoint without
    its acceptance radius (param2), a surfacing with a yaw direction in param4, DO commands in
    another frame, fence items without autocontinue and rally points in frame 6 at whole metres:
    every `plan --upload` to an ArduSub would have failed its verify. Only what ArduPilot keeps is
    compared now; a moved waypoint still fails."""
    mission = read_mission(
        Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.plan"
    )
    assert mission.fence and mission.rally
    with vehicle_link(stored_form=True) as (_, link):
        result = link.upload(mission, verify=True)
        assert result.verified
        held = link.download()
    assert [i.params[1] for i in held[1:] if i.command == NAV_WAYPOINT] == [0.0] * sum(
        i.command == NAV_WAYPOINT for i in mission.items
    )  # the vehicle did drop the radius
    items = [mission.home, *mission.items]
    moved = [*items]
    k = next(n for n, i in enumerate(items) if n > 0 and i.command == NAV_WAYPOINT)
    moved[k] = MissionItem(
        NAV_WAYPOINT, moved[k].frame, moved[k].lat_deg + 1e-5, moved[k].lon_deg, moved[k].alt_m
    )
    [problem] = compare_items(items, moved, skip_first=True, ardupilot_kind="mission")
    assert problem.startswith(f"item {k}: x/y ")


def test_a_verify_of_a_fence_return_point_and_a_rally_altitude_as_ardupilot_keeps_them() -> None:
    """Found by an audit: ArduPilot returns every fence item in frame 0 (it keeps no frame), so the
    return point of a .plan (frame 3) failed its verify, and a rally point at 2.6 m comes back at
    2 m (an int16, truncated), which a rounding comparison called 3; a later audit: that 2 m is
    not what the file says, so such a rally point is now refused before anything is sent."""
    base = read_mission(
        Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.plan"
    )
    home = base.home
    back = MissionItem(5000, 3, home.lat_deg, home.lon_deg, 0.0)
    rally = MissionItem(5100, 3, home.lat_deg, home.lon_deg, 2.0)
    mission = dataclasses.replace(base, fence=(*base.fence, back), rally=(rally,))
    with vehicle_link(stored_form=True) as (vehicle, link):
        assert link.upload(mission, verify=True).verified
        sent = len(vehicle.stored)
        cut = dataclasses.replace(mission, rally=(dataclasses.replace(rally, alt_m=2.6),))
        with pytest.raises(LinkError, match=r"rally item 0: NAV_RALLY_POINT altitude 2.6 m is kept as 2 m"):
            link.upload(cut, verify=True)
        assert len(vehicle.stored) == sent


@pytest.mark.parametrize("verify", [False, True])
def test_a_lost_final_acknowledgement_that_a_probe_draws_an_error_for_is_checked_by_a_download(
    verify: bool,
) -> None:
    """Found by an audit: ArduPilot answers an item sent after a transfer it completed with ERROR;
    when the final ACCEPTED was lost, our probe of the last item drew that ERROR and the upload
    said the vehicle rejected its last item and held an incomplete mission, where it held the
    whole new one. A download now shows what it holds, and a verify is not misled by it."""
    mission = big_mission(12)
    with vehicle_link(drop_final_acks=1, strict_items=True) as (vehicle, link):
        result = link.upload(mission, verify=verify)
    assert "the final acknowledgement was lost" in result.note
    assert len(vehicle.stored) == len(mission.all_items)


def test_an_acknowledgement_to_another_ground_stations_component_is_not_ours() -> None:
    """Found by an audit: a MISSION_ACK DENIED the vehicle sent to MAVProxy (255/230), on our
    system id, aborted our upload as a refusal."""
    mission = big_mission(12)

    class _OtherGcs(ArduLikeVehicle):
        def _request(self, seq: int) -> None:
            if seq == 5:
                self.conn.mav.mission_ack_send(255, 230, mav.MAV_MISSION_DENIED, 0)
            super()._request(seq)

    with vehicle_link(_OtherGcs) as (vehicle, link):
        assert link.upload(mission, verify=True).verified
    assert len(vehicle.stored) == len(mission.all_items)


def test_a_generic_vehicle_that_accepts_early_is_said_to_hold_what_it_took() -> None:
    """Found by an audit: a generic vehicle that acknowledged ACCEPTED after 6 of 11 items was
    said to keep its previous mission; its acceptance means it took the 6 it had received (a generic
    vehicle is sent the 11 mission items, no home)."""
    with vehicle_link(generic=True, count_offset=-5) as (_, link):
        with pytest.raises(LinkError) as failed:
            link.upload(big_mission(12))
    said = str(failed.value)
    assert "acknowledged after only 6 of 11 items" in said
    assert "took the 6 items it received as its mission: it holds an incomplete mission" in said
    assert "keeps its previous" not in said


def test_a_verify_that_finds_a_difference_says_the_vehicle_accepted_and_holds_it() -> None:
    """Found by an audit: "verify failed: item 2: ..." did not say that the vehicle had accepted
    the upload and now holds the items that differ."""
    mission = big_mission(8)
    with vehicle_link() as (vehicle, link):
        link.upload(mission)
        vehicle.stores[0][2].x += 1000  # the vehicle holds item 2 about 10 m away
        with pytest.raises(LinkError) as failed:
            link.verify(mission)
    said = str(failed.value)
    assert said.startswith(
        "mission: verify failed: the vehicle accepted the upload, and what it holds differs"
    )
    assert "item 2: x/y" in said


def test_a_verify_against_legacy_float_items_passes_and_still_sees_a_change() -> None:
    """Found by an audit: a vehicle that answers a download with legacy MISSION_ITEMs (x/y as
    float32 degrees, about 0.4 m at 41 N) failed every verify on the rounding. x/y are compared
    to float32 then; a waypoint moved by a few metres still fails."""
    mission = read_mission(
        Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.waypoints"
    )
    with vehicle_link(float_items=True) as (_, link):
        assert link.upload(mission, verify=True).verified
        assert link.float_items
        items = [mission.home, *mission.items]
        k = next(n for n, i in enumerate(items) if n > 0 and i.command == NAV_WAYPOINT)
        moved = [*items]
        moved[k] = dataclasses.replace(items[k], lat_deg=items[k].lat_deg + 3e-5)
        with pytest.raises(LinkError, match=f"verify failed: .*item {k}: x/y"):
            link._verify_items(moved)


def test_a_verify_takes_ardupilots_stored_altitudes_loiters_and_condition_commands() -> None:
    """Found by an audit: ArduPilot stores an altitude as whole centimetres cut toward zero from
    a float32 product (-2.1 m comes back as -2.09 m), where the verify rounded it, so a faithful
    upload of about half of all depths failed; it returns a CONDITION_DELAY in frame 0 with no
    position, and a rally point or fence return point without param1. These verify now."""
    home = MissionItem(NAV_WAYPOINT, 0, 41.2035, -8.7633, 0.0)
    here = (41.2035, -8.7633)
    items = [
        MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, *here, depth, (0.0, 2.0, 0.0, 0.0))
        for depth in (-2.1, -1.05, -12.347, -20.123, -0.07)
    ]
    items += [
        MissionItem(112, 2, params=(5.0, 0.0, 0.0, 0.0)),  # CONDITION_DELAY as QGC writes it
        MissionItem(112, 3, 0.0, 0.0, 0.0, (7.0, 0.0, 0.0, 0.0)),  # ... and as Mission Planner does
        MissionItem(18, FRAME_GLOBAL_RELATIVE_ALT, *here, -3.3, (2.0, 0.0, -30.0, 1.0)),  # LOITER_TURNS
        MissionItem(17, FRAME_GLOBAL_RELATIVE_ALT, *here, -3.3, (0.0, 0.0, 12.0, 0.0)),  # LOITER_UNLIM
    ]
    rally = (MissionItem(5100, FRAME_GLOBAL_RELATIVE_ALT, *here, 2.0, (1.0, 0.0, 0.0, 0.0)),)
    fence = (MissionItem(5000, FRAME_GLOBAL_RELATIVE_ALT, *here, 0.0, (1.0, 0.0, 0.0, 0.0)),)
    mission = Mission(home, tuple(items), fence=fence, rally=rally)
    with vehicle_link(stored_form=True) as (_, link):
        assert link.upload(mission, verify=True).verified
        held = link.download()
    assert [i.alt_m for i in held[1:6]] == pytest.approx([-2.09, -1.04, -12.34, -20.12, -0.07], abs=1e-5)


@pytest.mark.parametrize(
    ("sent", "held"),
    [
        ((2.0, 0.0, 30.0, 0.0), (2.0, 0.0, -30.0, 0.0)),  # LOITER_TURNS clockwise, held anticlockwise
        ((2.0, 0.0, 30.0, 0.0), (2.0, 0.0, 44.0, 0.0)),  # its radius changed
        ((2.0, 0.0, 30.0, 0.0), (2.0, 0.0, 30.0, 1.0)),  # its xtrack changed
        ((3.0, 0.0, 30.0, 0.0), (2.0, 0.0, 30.0, 0.0)),  # its turns changed
    ],
)
def test_a_changed_loiter_fails_its_verify(sent: tuple, held: tuple) -> None:  # type: ignore[type-arg]
    """Found by an audit: the loiters' radius, direction and xtrack were not compared, so a loiter
    the vehicle held turned the other way, or on another circle, verified."""
    here = (41.2035, -8.7633)
    home = MissionItem(NAV_WAYPOINT, 0, *here, 0.0)
    a = [home, MissionItem(18, FRAME_GLOBAL_RELATIVE_ALT, *here, -3.0, sent)]
    b = [home, MissionItem(18, FRAME_GLOBAL_RELATIVE_ALT, *here, -3.0, held)]
    assert compare_items(a, a, skip_first=True, ardupilot_kind="mission") == []
    [problem] = compare_items(a, b, skip_first=True, ardupilot_kind="mission")
    assert problem.startswith("item 1: param")
    unlimited = [home, MissionItem(17, FRAME_GLOBAL_RELATIVE_ALT, *here, -3.0, (0.0, 0.0, 12.0, 0.0))]
    turned = [home, MissionItem(17, FRAME_GLOBAL_RELATIVE_ALT, *here, -3.0, (0.0, 0.0, -12.0, 0.0))]
    assert compare_items(unlimited, turned, skip_first=True, ardupilot_kind="mission") == [
        "item 1: param3 -12 instead of 12"
    ]


@pytest.mark.parametrize(
    ("item", "said"),
    [
        (
            MissionItem(16, 3, 41.2036, -8.7633, -10.0, (2.7, 0.0, 0.0, 0.0)),
            "NAV_WAYPOINT param1 2.7 is kept as 2",
        ),
        (MissionItem(18, 3, 41.2036, -8.7633, -10.0, (2.5, 0.0, 20.0, 0.0)), "param1 2.5 is kept as 2"),
        (MissionItem(18, 3, 41.2036, -8.7633, -10.0, (2.0, 0.0, 305.0, 0.0)), "param3 305 is kept as 300"),
        (MissionItem(16, 3, 41.2036, -8.7633, -0.005), "altitude -0.005 m is kept as 0"),
        (MissionItem(16, 3, 41.2036, -8.7633, -10.0, autocontinue=False), "autocontinue 0 is not kept"),
    ],
    ids=["hold", "turns", "radius", "altitude", "autocontinue"],
)
def test_an_upload_ardupilot_would_keep_otherwise_is_refused_before_anything_is_sent(
    item: MissionItem, said: str
) -> None:
    """Found by an audit: a verify compares what ArduPilot keeps, so a hold of 2.7 s, 2.5 turns,
    a radius of 305 m, an altitude under a centimetre or autocontinue 0 verified as sent, where
    the vehicle flies 2 s, 2 turns, 300 m, "keep the altitude" and goes on."""
    mission = big_mission(5)
    mission = dataclasses.replace(mission, items=(*mission.items, item))
    with vehicle_link() as (vehicle, link):
        with pytest.raises(LinkError, match=rf"mission item 5: .*{re.escape(said)}.*nothing was sent"):
            link.upload(mission)
        assert len(vehicle.stored) == 1  # its own home alone: nothing was sent


class _TypeBlindVehicle(ArduLikeVehicle):
    """ArduPilot before 4.0 (or a MAVLink 1 link): it reads no mission type, so every transfer
    is a mission transfer, and it answers as one (type 0)."""

    def _handle(self, msg: Any) -> None:
        if hasattr(msg, "mission_type"):
            msg.mission_type = 0
        super()._handle(msg)


def test_a_fence_upload_a_vehicle_takes_as_a_mission_upload_says_the_mission_is_lost() -> None:
    """Found by an audit: to a vehicle that reads no mission type the fence's MISSION_COUNT
    started a mission upload, which cut its mission, and the error said the vehicle "still holds"
    the mission sent before it (its requests, of type 0, were dropped unheard)."""
    base = read_mission(
        Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.plan"
    )
    assert base.fence
    with vehicle_link(_TypeBlindVehicle) as (_, link):
        with pytest.raises(MissionTypeIgnored) as raised:
            link.upload(base)
        said = str(raised.value)
        assert "fence: the vehicle took the fence's MISSION_COUNT as a mission upload" in said
        assert f"the mission sent before it, {len(base.all_items)} items, is lost with it" in said
        assert "upload the mission again (--only mission)" in said and "still holds" not in said
        with pytest.raises(MissionTypeIgnored, match="took the fence's MISSION_COUNT as a mission upload"):
            link.upload(base, only="fence")
        # a download: answered with the mission's count, said so (it was "did not answer")
        with pytest.raises(
            MissionTypeIgnored, match="answered the fence's MISSION_REQUEST_LIST with its mission"
        ):
            link.download(kind="fence")


class _NoFenceVehicle(ArduLikeVehicle):
    """ArduPilot built without a fence: it answers the fence type's count with UNSUPPORTED."""

    def _handle(self, msg: Any) -> None:
        if (
            msg.get_type() in ("MISSION_COUNT", "MISSION_REQUEST_LIST")
            and getattr(msg, "mission_type", 0) == 1
        ):
            self._ack(mav.MAV_MISSION_UNSUPPORTED, 1)
            return
        super()._handle(msg)


def test_a_vehicle_without_a_fence_is_said_to_take_no_fence_transfers() -> None:
    """Found by an audit: UNSUPPORTED for the fence type was said as a command the vehicle does
    not support."""
    base = read_mission(
        Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.plan"
    )
    with vehicle_link(_NoFenceVehicle) as (_, link):
        with pytest.raises(LinkError, match=r"the vehicle does not take fence transfers \(UNSUPPORTED\)"):
            link.upload(base, only="fence")


class _VehicleCallingOut(ArduLikeVehicle):
    """An ArduPilot-like vehicle of system id ``system`` that sends to a ground station
    listening on ``gcs_port`` (several of them share one link)."""

    def __init__(self, gcs_port: int, system: int) -> None:
        super().__init__(free_port())
        self.conn.close()
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{gcs_port}", source_system=system, source_component=1
        )
        self.peer_seen = True
        self.system = system

    def _handle(self, msg: Any) -> None:
        if getattr(msg, "target_system", None) in (None, 0, self.system):
            super()._handle(msg)


def test_two_vehicles_on_one_link_are_refused_unless_one_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    """Found by an audit: with two vehicles on one link, the first heartbeat heard chose which
    got the mission, said only in a line of stderr. Without --target-system the link now listens
    a heartbeat period more and refuses; naming one sends to it."""
    import auvmission.link

    monkeypatch.setattr(auvmission.link, "OTHER_VEHICLE_WAIT_S", 1.2)
    port = free_port()
    vehicles = [_VehicleCallingOut(port, 1), _VehicleCallingOut(port, 2)]
    for v in vehicles:
        v.start()
    try:
        with connect(f"udpin:127.0.0.1:{port}", timeout_s=0.3, retries=2) as link:
            with pytest.raises(LinkError, match=r"two vehicles are on .*: system \d .* and system \d; give"):
                link.wait_vehicle(timeout_s=5.0)
            assert link.wait_vehicle(timeout_s=5.0, system=2).system == 2
            link.upload(big_mission(4))
        assert len(vehicles[1].stored) == 4 and len(vehicles[0].stored) == 1
    finally:
        for v in vehicles:
            v.stop()


def test_a_fence_is_not_sent_to_a_vehicle_whose_autopilot_version_does_not_list_fences() -> None:
    """Found by an audit: a fence's count reached a vehicle that reads no mission type as a
    mission upload, which cut its mission. A vehicle that lists its capabilities and not fence
    transfers (ArduPilot before 4.0 lists no MISSION_FENCE) is now sent nothing, as
    QGroundControl offers a fence only to one that lists it; one that lists it gets it."""
    base = read_mission(
        Path(__file__).resolve().parent.parent / "samples" / "reference-plan" / "mission.plan"
    )
    mission_only = mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    with vehicle_link(_TypeBlindVehicle, capabilities=mission_only) as (vehicle, link):
        with pytest.raises(
            LinkError, match=r"AUTOPILOT_VERSION does not list fence and rally transfers .*nothing"
        ):
            link.upload(base)
        assert len(vehicle.stored) == 1  # its own home: nothing was sent, nothing cut
    full = (
        mission_only | mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    )
    with vehicle_link(capabilities=full) as (vehicle, link):
        assert link.upload(base, verify=True).by_type["fence"] == len(base.fence)
