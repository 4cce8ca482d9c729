"""The upload's transfer state, driven by a scripted vehicle (no network): the vehicle's requests
are answered as asked, a refusal or silence is a LinkError, a lost final ACK is checked by a
download. tests/test_link.py runs the same transfers against real MAVLink peers."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace

import pytest

from auvmission.build import waypoint
from auvmission.errors import LinkError
from auvmission.items import MissionItem
from auvmission.link import Vehicle
from auvmission.transfer import UploadTransfer
from auvmission.wire import mav

ITEMS = [
    MissionItem(16, 0, 43.0, 5.0, 0.0),
    *(waypoint(43.0 + k * 1e-4, 5.0, 10.0, acceptance_m=2.0) for k in (1, 2)),
]


def request(seq: int) -> SimpleNamespace:
    return SimpleNamespace(get_type=lambda: "MISSION_REQUEST_INT", seq=seq)


def ack(result: int) -> SimpleNamespace:
    return SimpleNamespace(get_type=lambda: "MISSION_ACK", type=result)


@dataclass
class ScriptedLink:
    """What UploadTransfer needs of a Link: the vehicle says ``script`` in turn, then nothing."""

    script: list
    holds: bool = False
    autopilot: int = mav.MAV_AUTOPILOT_PX4
    timeout_s: float = 0.01
    retries: int = 2
    mission_type: int = mav.MAV_MISSION_TYPE_MISSION
    sent_items: list[int] = field(default_factory=list)
    counts: int = 0

    def _target(self) -> Vehicle:
        return Vehicle(1, 1, self.autopilot, mav.MAV_TYPE_SUBMARINE)

    def _send(self, name: str, *args: object) -> None:
        self.counts += name == "mission_count"

    def _send_item(self, seq: int, item: MissionItem) -> None:
        self.sent_items.append(seq)

    def _recv(self, types: list[str], timeout_s: float):
        return self.script.pop(0) if self.script else None

    def _holds(self, items) -> bool:
        return self.holds

    def _holds_now(self, sent: str) -> str:
        return f"holds-now {sent}"

    def silence_hint(self) -> str:
        return ""

    def _verify_items(self, items) -> None:
        raise AssertionError("not asked to verify")


def test_requests_are_answered_as_asked() -> None:
    link = ScriptedLink([request(0), request(1), request(1), request(2), ack(mav.MAV_MISSION_ACCEPTED)])
    result = UploadTransfer(link, ITEMS).run()  # type: ignore[arg-type]
    assert link.sent_items == [0, 1, 1, 2]  # the repeated request is answered again
    assert (result.items, result.requests, result.resends, result.verified) == (3, 4, 0, False)


def test_a_refusal_names_the_item_and_what_the_vehicle_holds() -> None:
    link = ScriptedLink([request(0), request(1), ack(mav.MAV_MISSION_UNSUPPORTED_FRAME)])
    with pytest.raises(LinkError, match=r"frame of item 1 \(NAV_WAYPOINT\).*; holds-now"):
        UploadTransfer(link, ITEMS).run()  # type: ignore[arg-type]


def test_an_early_accept_is_a_failure_and_a_stale_one_is_ignored() -> None:
    stale = ScriptedLink(
        [ack(mav.MAV_MISSION_ACCEPTED), request(0), request(1), request(2), ack(mav.MAV_MISSION_ACCEPTED)]
    )
    assert UploadTransfer(stale, ITEMS).run().items == 3  # type: ignore[arg-type]
    early = ScriptedLink([request(0), ack(mav.MAV_MISSION_ACCEPTED)])
    with pytest.raises(LinkError, match="acknowledged after only 1 of 3 items"):
        UploadTransfer(early, ITEMS).run()  # type: ignore[arg-type]


def test_silence_resends_the_count_then_gives_up() -> None:
    link = ScriptedLink([])
    with pytest.raises(LinkError, match="stopped answering before it requested any item"):
        UploadTransfer(link, ITEMS).run()  # type: ignore[arg-type]
    assert link.counts >= 2  # the count went out again before the vehicle's first request


def test_a_lost_final_ack_is_checked_by_a_download() -> None:
    answered = [request(0), request(1), request(2)]
    held = UploadTransfer(ScriptedLink(list(answered), holds=True), ITEMS).run()  # type: ignore[arg-type]
    assert held.verified and "final acknowledgement was lost" in held.note
    with pytest.raises(LinkError, match="after 3 of 3 items"):
        UploadTransfer(ScriptedLink(list(answered), holds=False), ITEMS).run()  # type: ignore[arg-type]
