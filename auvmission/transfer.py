"""The mission protocol's transfers (mavlink.io, services/mission), as state kept apart from the
connection: :class:`UploadTransfer` sends one mission type's items as the vehicle requests them,
:func:`download_items` reads them back. :class:`auvmission.link.Link` runs them.
"""

from __future__ import annotations

import statistics
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from auvmission.errors import InputError, LinkError, LinkLost, MissionTypeIgnored
from auvmission.holding import OutputInterrupted
from auvmission.items import MissionItem
from auvmission.wire import RESULT_NAMES, item_from_message, mav, mission_type_name, result_message

if TYPE_CHECKING:
    from auvmission.link import Link

__all__ = ["DOWNLOAD_MIN_WAIT_S", "Progress", "UploadResult", "UploadTransfer", "download_items"]

Progress = Callable[[int, int], None]

#: Shortest wait (s) before a download re-requests an item (the adaptive wait is 4 round trips).
DOWNLOAD_MIN_WAIT_S = 0.05
#: What the vehicle sends during an upload.
_UPLOAD_ANSWERS = ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"]


@dataclass(frozen=True)
class UploadResult:
    """What an upload sent: items in all (``by_type``: per mission type), time, requests."""

    items: int
    seconds: float
    requests: int
    resends: int
    verified: bool
    note: str = ""
    by_type: dict[str, int] = field(default_factory=dict)


@dataclass
class UploadTransfer:
    """One mission type's upload: the items sent, the last one requested, the round trips seen.

    Mutable on purpose (it is the state of a transfer under way, not a value). The vehicle drives
    the transfer. Before its first request the count is sent again every ``timeout_s``;
    afterwards only requests are answered: a lost item or request is repaired by the vehicle's
    own re-request, and resending items unasked would only reset its timer (MAVSDK then never
    re-requests). ArduPilot is the exception: it re-requests only every second, and it answers
    an item out of sequence with INVALID_SEQUENCE while the transfer goes on, so with it a late
    request (a few round trips) is probed by resending the last item requested; INVALID_SEQUENCE
    then shows that the next request was lost and the next item is sent. The transfer is
    abandoned after ``retries`` x ``timeout_s`` without a new item requested.
    """

    link: Link
    items: list[MissionItem]
    progress: Progress | None = None
    sent: set[int] = field(default_factory=set)
    last: int | None = None  # the item last requested
    requests: int = 0
    resends: int = 0
    count_resent: bool = False
    #: The vehicle answered a repeated count with DENIED (busy with the first, or with another
    #: ground station's upload): said if the transfer then dies.
    denied: bool = False
    probing: bool = False
    probes: int = 0  # probes since the last request
    start: float = 0.0
    last_tx: float = 0.0
    last_progress: float = 0.0
    samples: deque[float] = field(default_factory=lambda: deque(maxlen=16))  # request round trips
    accepted: bool = False  # the vehicle acknowledged every item
    beyond: int | None = None  # the last item requested that the upload does not have

    @property
    def count(self) -> int:
        return len(self.items)

    def run(self, *, verify: bool = False) -> UploadResult:
        """Send the items (``link.mission_type``); raise :class:`LinkError` unless the vehicle
        took them; with ``verify`` download them again and compare."""
        try:
            return self._run(verify=verify)
        except OutputInterrupted:
            raise
        except KeyboardInterrupt:  # found by an audit: said "nothing was written" mid-upload
            raise OutputInterrupted(self._interrupted()) from None
        except LinkLost as exc:  # found by an audit: a TCP link closed mid-upload said only that
            raise LinkError(f"upload failed: {exc}, {self._left()}") from None

    def _interrupted(self) -> str:
        """What an interrupt left on the vehicle, in words."""
        if self.accepted:
            return (
                f"the vehicle had accepted the upload ({self.count} items), and the download to verify "
                "it was stopped: it holds the new mission, not verified"
            )
        return f"the upload was stopped {self._left()}"

    def _left(self) -> str:
        """How far the transfer went and what the vehicle holds of it, in words."""
        done = f"after {len(self.sent)} of {self.count} items" if self.sent else "before any item was sent"
        return f"{done}; {self.link._holds_now(self._sent_state())}"

    def _run(self, *, verify: bool) -> UploadResult:
        link, v = self.link, self.link._target()
        self.start = time.monotonic()
        link._send("mission_count", v.system, v.component, self.count, link.mission_type)
        self.last_tx = self.last_progress = time.monotonic()
        give_up = link.retries * link.timeout_s
        self.samples.append(link.timeout_s / 4)
        while True:
            # ArduPilot only: repair a loss before its 1 s re-request (see the class docstring)
            fast = v.ardupilot and self.last is not None and self.probes < 4
            # the median round trip ignores the samples that waited for a re-request
            rtt = statistics.median(self.samples)
            wait = min(link.timeout_s, max(0.05, 4.0 * rtt)) if fast else link.timeout_s
            msg = link._recv(
                _UPLOAD_ANSWERS,
                max(
                    0.01,
                    min(
                        wait - (time.monotonic() - self.last_tx),
                        give_up - (time.monotonic() - self.last_progress),
                    ),
                ),
            )
            now = time.monotonic()
            if msg is None:
                lost_ack = self._on_silence(now, wait=wait, fast=fast, give_up=give_up)
                if lost_ack is not None:
                    return lost_ack
                continue
            if msg.get_type() == "MISSION_ACK":  # type: ignore[attr-defined]
                lost_ack = self._after_probe_error(msg.type)  # type: ignore[attr-defined]
                if lost_ack is not None:
                    return lost_ack
                if self._on_ack(msg.type):  # type: ignore[attr-defined]
                    break
                continue
            self._on_request(msg.seq, now)  # type: ignore[attr-defined]
        elapsed = time.monotonic() - self.start
        self.accepted = True
        if verify:
            self._drain_probe_answers()
            try:
                held = link._download_type(None)
            except LinkError as exc:  # found by an audit: it hid that the upload was accepted
                raise LinkError(
                    f"the vehicle accepted the upload ({self.count} items), but the download to "
                    f"verify it failed ({exc}): it holds the new mission, not verified"
                ) from None
            link._verify_items(self.items, held)
        return UploadResult(self.count, elapsed, self.requests, self.resends, verify)

    def _on_silence(self, now: float, *, wait: float, fast: bool, give_up: float) -> UploadResult | None:
        """Nothing heard for ``wait``: give up, send the count again, or probe (ArduPilot); an
        UploadResult when only the final acknowledgement was lost."""
        link, v = self.link, self.link._target()
        if now - self.last_progress >= give_up:
            if len(self.sent) == self.count and link._holds(self.items):  # only the final ACK lost?
                return UploadResult(
                    self.count,
                    now - self.start,
                    self.requests,
                    self.resends,
                    True,
                    "the final acknowledgement was lost; a download shows the items on the vehicle",
                )
            done = (
                f"after {len(self.sent)} of {self.count} items"
                if self.sent
                else "before it requested any item"
                + (" (it answered a repeated MISSION_COUNT with DENIED: busy)" if self.denied else "")
                + link.silence_hint()
            )
            checked = (  # found by an audit: the check's own wait was not said
                ", nor did a download show that it holds the mission" if len(self.sent) == self.count else ""
            )
            if self.beyond is not None:  # found by an audit: said as plain silence
                checked += (
                    f"; it asked for item {self.beyond}, which this upload of {self.count} items does "
                    "not have (another ground station's transfer, or a count it misread)"
                )
            raise LinkError(
                f"upload failed: the vehicle stopped answering {done} (nothing for {give_up:g} s{checked}); "
                f"{link._holds_now(self._sent_state())}"
            )
        if self.last is None and now - self.last_tx >= wait:
            self.resends += 1
            self.count_resent = True
            link._send("mission_count", v.system, v.component, self.count, link.mission_type)
            self.last_tx = now
        elif fast and self.last is not None and now - self.last_tx >= wait:
            # resend the item last requested: taken if it was lost; INVALID_SEQUENCE if the
            # vehicle has it and its next request was lost (answered in _on_ack)
            self.resends += 1
            self.probing = True
            self.probes += 1
            link._send_item(self.last, self.items[self.last])
            self.last_tx = now
        return None

    def _after_probe_error(self, result: int) -> UploadResult | None:
        """An ERROR that our probe of the last item drew (found by an audit): ArduPilot answers an
        item that comes after a transfer it completed with ERROR (it is no longer receiving), so
        the final acknowledgement was lost; an UploadResult when a download shows the vehicle
        holds the items, else None (the ERROR is then the vehicle's refusal)."""
        if not (
            result == mav.MAV_MISSION_ERROR
            and self.link._target().ardupilot
            and self.probing
            and self.last == self.count - 1
            and len(self.sent) == self.count
        ):
            return None
        if not self.link._holds(self.items):
            return None
        return UploadResult(
            self.count,
            time.monotonic() - self.start,
            self.requests,
            self.resends,
            True,
            "the final acknowledgement was lost; a download shows the items on the vehicle",
        )

    def _drain_probe_answers(self) -> None:
        """Before a verify's download, let the answers to our probes come in and be dropped
        (found by an audit: a late acknowledgement drew ERRORs for the probes, which the download
        then read as a refusal of its list request)."""
        if not self.resends:
            return
        deadline = time.monotonic() + min(1.0, 4.0 * statistics.median(self.samples))
        while (left := deadline - time.monotonic()) > 0:
            if self.link._recv(["MISSION_ACK"], left) is None:
                break

    def _sent_state(self) -> str:
        """How far the transfer went, for :meth:`auvmission.link.Link._holds_now`: a vehicle
        still asking for an item past the count has not completed it (found by an audit: said
        to hold the new mission, perhaps)."""
        if not self.sent:
            return "unheard"
        return "all" if len(self.sent) == self.count and self.beyond is None else "some"

    def _on_ack(self, result: int) -> bool:
        """A MISSION_ACK: True when the transfer is complete; raise when the vehicle refused."""
        link = self.link
        if result == mav.MAV_MISSION_ACCEPTED:
            if len(self.sent) == self.count:
                return True
            if not self.sent:
                return False  # a stale acknowledgement of an earlier transfer
            # found by an audit: a generic vehicle was said to keep its previous mission, where
            # its ACCEPTED means it took what it had received as its mission
            holds = (
                link._holds_now("some")
                if link._target().ardupilot
                else f"an acceptance means the vehicle took the {len(self.sent)} items it received as its "
                "mission: it holds an incomplete mission; download it to see, or upload again"
            )
            raise LinkError(
                f"upload failed: the vehicle acknowledged after only {len(self.sent)} of {self.count} "
                f"items; {holds}"
            )
        if result == mav.MAV_MISSION_INVALID_SEQUENCE and self.sent:
            # ArduPilot keeps the transfer alive; after our probe it means the vehicle holds item
            # `last` and waits for the next, whose request was lost: send it
            if self.probing and self.last is not None and self.last + 1 < self.count:
                self.last += 1
                link._send_item(self.last, self.items[self.last])
                self.sent.add(self.last)
                self.probes = 0
                self.last_tx = self.last_progress = time.monotonic()
                if self.progress is not None:
                    self.progress(len(self.sent), self.count)
            self.probing = False
            return False
        if result == mav.MAV_MISSION_DENIED and self.count_resent and not self.sent:
            self.denied = True
            return False  # busy with the transfer our first count started
        item = self.items[self.last] if self.last is not None else None
        # a count refused before any item (NO_SPACE, DENIED): ArduPilot answers it before it
        # truncates its mission (MissionItemProtocol::handle_mission_count), so it keeps it too
        raise LinkError(
            "upload failed: "
            + result_message(
                result, count=self.count, item=item, seq=self.last, kind=mission_type_name(link.mission_type)
            )
            + f"; {link._holds_now('some' if self.sent else 'none')}"
        )

    def _on_request(self, seq: int, now: float) -> None:
        """A MISSION_REQUEST(_INT) for item ``seq``: send it (again, if asked again)."""
        if not 0 <= seq < self.count:
            self.beyond = seq  # said if the transfer then dies (a stale request is ignored)
            return
        self.requests += 1
        self.probing = False
        self.probes = 0
        if self.last is not None and seq == self.last + 1 and seq not in self.sent:
            self.samples.append(now - self.last_tx)
        if seq not in self.sent:
            self.last_progress = now
        self.link._send_item(seq, self.items[seq])
        self.last_tx = time.monotonic()
        self.sent.add(seq)
        self.last = seq
        if self.progress is not None:
            self.progress(len(self.sent), self.count)


def _answer(
    link: Link, types: list[str], timeout_s: float, asked: str, passed: list[int] | None = None
) -> Any:
    """The vehicle's next message of ``types`` in a download, or None after the timeout; a
    MISSION_ACK that refuses the request ends the download with the vehicle's reason (mavlink.io:
    an error acknowledgement ends the operation). ACCEPTED and INVALID_SEQUENCE are let pass (a
    late duplicate of an upload's acknowledgement, or a request the vehicle answers again), and
    their results appended to ``passed``."""
    msg: Any = link._recv([*types, "MISSION_ACK"], timeout_s)
    if msg is None or msg.get_type() != "MISSION_ACK":
        return msg
    result = int(msg.type)
    if result in (mav.MAV_MISSION_ACCEPTED, mav.MAV_MISSION_INVALID_SEQUENCE):
        if passed is not None:
            passed.append(result)
        return None
    said = result_message(result, count=0, kind=mission_type_name(link.mission_type))
    raise LinkError(f"download failed: the vehicle refused {asked}: {said}")


def download_items(link: Link, progress: Progress | None) -> list[MissionItem]:
    """The items of one mission type (``link.mission_type``) read from the vehicle: the count,
    then each item, re-requested after an adaptive wait (a few round trips, at most
    ``timeout_s``); raise :class:`LinkError` after ``retries`` unanswered requests."""
    v = link._target()
    count = None
    acks: list[int] = []
    link.counted_as_mission = False
    for _ in range(link.retries + 1):
        link._send("mission_request_list", v.system, v.component, link.mission_type)
        msg = _answer(link, ["MISSION_COUNT"], link.timeout_s, "MISSION_REQUEST_LIST", acks)
        if msg is not None:
            count = msg.count  # type: ignore[attr-defined]
            break
    if count is None and acks:  # found by an audit: acknowledged, yet said not to answer
        results = ", ".join(sorted({RESULT_NAMES.get(r, str(r)) for r in acks}))
        kind = mission_type_name(link.mission_type)
        raise LinkError(
            f"download failed: the vehicle answered MISSION_REQUEST_LIST with MISSION_ACK ({results}) "
            f"instead of MISSION_COUNT, {len(acks)} times in {link.retries + 1} requests: it does not "
            f"serve {kind} downloads"
        )
    if count is None and link.counted_as_mission:  # found by an audit: said not to answer
        kind = mission_type_name(link.mission_type)
        raise MissionTypeIgnored(
            f"download failed: the vehicle answered the {kind}'s MISSION_REQUEST_LIST with its "
            "mission's MISSION_COUNT: it does not read MAVLink's mission type (ArduPilot before 4.0, "
            f"or a MAVLink 1 link), and serves no {kind} this way"
        )
    if count is None:
        raise LinkError(
            f"download failed: the vehicle did not answer MISSION_REQUEST_LIST ({link.retries} retries)"
            + link.silence_hint()
        )
    items: list[MissionItem] = []
    rtt = link.timeout_s / 4
    link.float_items = False
    for seq in range(count):
        got = None
        tries = 0
        waited = 0.0
        while got is None and waited < (link.retries + 1) * link.timeout_s:
            tries += 1
            sent_at = time.monotonic()
            link._send("mission_request_int", v.system, v.component, seq, link.mission_type)
            # an adaptive wait (a few round trips), never longer than timeout_s
            deadline = sent_at + min(link.timeout_s, max(DOWNLOAD_MIN_WAIT_S, 4.0 * rtt))
            while got is None and time.monotonic() < deadline:
                msg = _answer(
                    link, ["MISSION_ITEM_INT", "MISSION_ITEM"], deadline - time.monotonic(), f"item {seq}"
                )
                if msg is not None and msg.seq == seq:  # type: ignore[attr-defined]
                    got = msg
                    if tries == 1:
                        rtt = 0.8 * rtt + 0.2 * (time.monotonic() - sent_at)
            waited += time.monotonic() - sent_at
        if got is None:  # found by an audit: "(5 retries)" where the adaptive wait sent 23
            raise LinkError(
                f"download failed: item {seq} of {count} never arrived ({tries} requests in {waited:.1f} s)"
            )
        # a legacy MISSION_ITEM carries x/y as float32 degrees: a verify compares them so
        link.float_items = link.float_items or got.get_type() == "MISSION_ITEM"  # type: ignore[attr-defined]
        try:
            items.append(item_from_message(got))
        except InputError as exc:  # found by an audit: said without the item or the download
            raise LinkError(
                f"download failed: the vehicle's item {seq} of {count} is not a mission item auvmission "
                f"can hold ({exc})"
            ) from None
        if progress is not None:
            progress(seq + 1, count)
    link._send("mission_ack", v.system, v.component, mav.MAV_MISSION_ACCEPTED, link.mission_type)
    return items
