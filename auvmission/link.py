"""Talk to a vehicle over MAVLink: upload, download, verify and clear its mission.

The link runs on pymavlink's ``mavutil.mavlink_connection`` and speaks MAVLink 2 (``MAVLINK20`` is
set before pymavlink is first imported, so that every message is built with the v2 dialect).
The connection strings, and the checks of what a link is opened with, are
:mod:`auvmission.link_options`'.

The mission protocol follows mavlink.io (services/mission): the uploader sends MISSION_COUNT and
answers each MISSION_REQUEST_INT (and the legacy MISSION_REQUEST, which ArduPilot still sends) with
MISSION_ITEM_INT; the vehicle drives the transfer and ends it with MISSION_ACK. Duplicate and
out-of-order requests are answered as asked. Until the first request the count is sent again
every ``timeout_s``; a transfer that makes no progress for ``retries`` x ``timeout_s`` fails. A
download re-requests an item after a few round trips (adaptive, at most ``timeout_s``). A
transfer is reported as complete only on an ACCEPTED acknowledgement after every item was sent,
or, when that acknowledgement is lost, after a download shows the vehicle holds exactly the
mission sent. The messages on the wire are :mod:`auvmission.wire`'s, the transfers' state machines
:mod:`auvmission.transfer`'s. Tests: ``tests/test_link.py``.
"""

from __future__ import annotations

import contextlib
import errno
import io
import socket
import time
from dataclasses import dataclass

from auvmission.arguments import instance_of, positive_number, whole_number
from auvmission.errors import InputError, LinkError, LinkLost, MissionTypeIgnored
from auvmission.holding import OutputInterrupted
from auvmission.items import DO_JUMP, UNSET_HOME, Mission, MissionItem, command_name
from auvmission.link_options import check_wait, os_reason, parse_url
from auvmission.transfer import Progress, UploadResult, UploadTransfer, download_items
from auvmission.wire import (
    MISSION_TYPE,
    MISSION_TYPES,
    check_mission,
    compare_items,
    jumps_moved,
    kept_otherwise,
    mav,
    mavutil,
    mission_parts,
    mission_type_name,
    sendable_parts,
    sends_home,
    wire_xy,
)

__all__ = [
    "GCS_COMPONENT",
    "GCS_SYSTEM",
    "HEARTBEAT_PERIOD_S",
    "RETRIES",
    "TCP_CONNECT_ATTEMPTS",
    "TCP_CONNECT_TIMEOUT_S",
    "TIMEOUT_S",
    "Link",
    "Vehicle",
    "connect",
]

#: Seconds to wait for the vehicle's next message in a transfer (mavlink.io recommends 1.5 s).
TIMEOUT_S = 1.5
#: Consecutive timeouts before a transfer is abandoned.
RETRIES = 5
#: Seconds between our GCS heartbeats.
HEARTBEAT_PERIOD_S = 1.0
#: How long (s, at most the link's timeout) a fence or rally upload waits for the vehicle's
#: AUTOPILOT_VERSION before it goes on without it.
CAPABILITIES_WAIT_S = 1.0
#: The capability bit that says a vehicle takes each mission type other than the mission.
_TYPE_CAPABILITIES = {
    "fence": mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE,
    "rally": mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY,
}
#: After the first vehicle is heard, how long (s) to listen for another one on the link when
#: no system id is given: a heartbeat period and a little more (found by an audit: of two
#: vehicles on one link, the first heard silently got the mission).
OTHER_VEHICLE_WAIT_S = 1.2
GCS_SYSTEM = 255
GCS_COMPONENT = mav.MAV_COMP_ID_MISSIONPLANNER


@dataclass(frozen=True, slots=True)
class Vehicle:
    """The vehicle at the other end: its ids and what its heartbeat says."""

    system: int
    component: int
    autopilot: int
    vehicle_type: int
    #: Its heartbeat came in MAVLink 1 (auvmission speaks MAVLink 2).
    mavlink1: bool = False
    #: Its heartbeat was signed (MAVLink 2 signing).
    signed: bool = False

    @property
    def ardupilot(self) -> bool:
        return self.autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA

    def silence_hint(self) -> str:
        """Why the vehicle may not answer at all, in words ('' when nothing is known)."""
        if self.mavlink1:
            return (
                " (its heartbeat came in MAVLink 1, and auvmission speaks MAVLink 2 only: set the "
                "vehicle's or router's link to MAVLink 2)"
            )
        return ""

    def describe(self) -> str:
        pilot = mav.enums["MAV_AUTOPILOT"].get(self.autopilot)
        kind = mav.enums["MAV_TYPE"].get(self.vehicle_type)
        return (
            f"system {self.system} component {self.component} "
            f"({pilot.name.removeprefix('MAV_AUTOPILOT_') if pilot else self.autopilot}, "
            f"{kind.name.removeprefix('MAV_TYPE_') if kind else self.vehicle_type})"
        )


class Link:
    """A MAVLink connection to one vehicle (use :func:`connect`).

    :meth:`wait_vehicle` hears the vehicle's heartbeat; :meth:`upload` sends a mission (each
    MAVLink mission type it holds) and verifies it, :meth:`download` and :meth:`download_mission`
    read one back, :meth:`clear` clears it, :meth:`close` ends the connection.
    """

    def __init__(
        self,
        conn: object,
        url: str,
        *,
        timeout_s: float = TIMEOUT_S,
        retries: int = RETRIES,
    ) -> None:
        self.conn = conn
        self.url = url
        self.timeout_s = timeout_s
        self.retries = retries
        self.vehicle: Vehicle | None = None
        self._last_heartbeat = 0.0
        #: Unsigned heartbeats a signing link refused (counted by :func:`connect`).
        self.unsigned_heartbeats = 0
        self.badsig_heartbeats = 0  # heartbeats signed with another key than ours
        #: Whether the last download got a legacy MISSION_ITEM (x/y as float32 degrees).
        self.float_items = False
        self.mission_type = MISSION_TYPE  # of the transfer under way
        #: A mission's MISSION_COUNT came while a fence or rally download waited for its own.
        self.counted_as_mission = False
        #: The vehicle's MAV_PROTOCOL_CAPABILITY bits (AUTOPILOT_VERSION), once asked for: None
        #: when it did not answer.
        self._capabilities: int | None = None
        self._capabilities_asked = False

    # -- plumbing ------------------------------------------------------------------------------
    def close(self) -> None:
        """Close the connection (an error while closing is ignored)."""
        try:
            self.conn.close()  # type: ignore[attr-defined]
        except OSError:
            pass

    def __enter__(self) -> Link:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def mav(self):
        return self.conn.mav  # type: ignore[attr-defined]

    def _heartbeat(self, force: bool = False) -> None:
        now = time.monotonic()
        if force or now - self._last_heartbeat >= HEARTBEAT_PERIOD_S:
            self._last_heartbeat = now
            try:
                self.mav.heartbeat_send(
                    mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, mav.MAV_STATE_ACTIVE
                )
            except OSError as exc:
                raise LinkLost(f"cannot send on {self.url}: {os_reason(exc)}") from None

    def _send(self, name: str, *args: object) -> None:
        try:
            getattr(self.mav, f"{name}_send")(*args)
        except OSError as exc:
            raise LinkLost(f"cannot send on {self.url}: {os_reason(exc)}") from None

    def _recv(self, types: list[str], timeout_s: float) -> object | None:
        """The next message of one of ``types`` from the vehicle, or ``None`` after the timeout."""
        deadline = time.monotonic() + timeout_s
        while True:
            self._heartbeat()
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            try:
                msg = self.conn.recv_match(type=types, blocking=True, timeout=min(left, 0.2))  # type: ignore[attr-defined]
            except (OSError, ConnectionError) as exc:
                raise LinkLost(f"the link {self.url} failed: {os_reason(exc)}") from None
            if msg is None:
                continue
            if self.vehicle is not None:
                if (
                    msg.get_srcSystem() != self.vehicle.system
                    or msg.get_srcComponent() != self.vehicle.component
                ):
                    continue
                target = getattr(msg, "target_system", None)
                if target not in (None, 0, GCS_SYSTEM):
                    continue
                # found by an audit: an acknowledgement to another ground station's component on
                # our system id (MAVProxy's 230) aborted our upload
                if getattr(msg, "target_component", None) not in (None, 0, GCS_COMPONENT):
                    continue
            if getattr(msg, "mission_type", MISSION_TYPE) != self.mission_type:
                if self.mission_type != MISSION_TYPE and self.vehicle is not None:
                    self._answered_as_mission(msg)
                continue
            return msg

    def _answered_as_mission(self, msg: object) -> None:
        """A mission-type answer (type 0) while a fence or rally transfer is under way (found by
        an audit: an upload's fence count wiped the mission of a vehicle that does not read the
        mission type, and the error said the mission was kept). A request for item 0 is the
        start of the mission upload our count began on it; a MISSION_COUNT, the answer to a
        download's request list, is kept to be said when the download gives up (a late copy of
        a mission download's may come)."""
        kind = msg.get_type()  # type: ignore[attr-defined]
        if kind in ("MISSION_REQUEST", "MISSION_REQUEST_INT") and msg.seq == 0:  # type: ignore[attr-defined]
            raise MissionTypeIgnored(
                f"the vehicle took the {mission_type_name(self.mission_type)}'s MISSION_COUNT as a "
                "mission upload (it asked for mission item 0): it does not read MAVLink's mission "
                "type (ArduPilot before 4.0, or a MAVLink 1 link), and its mission is now cut short"
            )
        if kind == "MISSION_COUNT":
            self.counted_as_mission = True

    # -- finding the vehicle ---------------------------------------------------------------------
    def wait_vehicle(
        self, *, timeout_s: float = 10.0, system: int | None = None, component: int | None = None
    ) -> Vehicle:
        """Send GCS heartbeats until a vehicle's heartbeat arrives; choose the target (the first
        autopilot heard unless ``system``/``component`` say which)."""
        check_wait(timeout_s)
        deadline = time.monotonic() + timeout_s
        self._heartbeat(force=True)
        heard: dict[tuple[int, int], None] = {}  # the other ids heard, in order
        while time.monotonic() < deadline:
            msg = self._recv(["HEARTBEAT"], min(0.5, max(0.0, deadline - time.monotonic())))
            if msg is None:
                continue
            if msg.type == mav.MAV_TYPE_GCS or msg.get_srcSystem() == GCS_SYSTEM:  # type: ignore[attr-defined]
                continue
            src, comp = msg.get_srcSystem(), msg.get_srcComponent()  # type: ignore[attr-defined]
            heard[src, comp] = None
            if system is not None and src != system:
                continue
            if component is not None and comp != component:
                continue
            if component is None and msg.autopilot == mav.MAV_AUTOPILOT_INVALID:  # type: ignore[attr-defined]
                continue  # a peripheral (camera, gimbal), not an autopilot
            if system is None:
                self._refuse_a_second_vehicle(src, comp)
            raw = bytes(msg.get_msgbuf())  # type: ignore[attr-defined]
            v1 = raw[:1] == b"\xfe"  # MAVLink 1's magic
            signed = not v1 and len(raw) > 2 and bool(raw[2] & 0x01)  # MAVLink 2's incompat flag: signed
            self.vehicle = Vehicle(src, comp, msg.autopilot, msg.type, v1, signed)  # type: ignore[attr-defined]
            self.conn.target_system, self.conn.target_component = src, comp  # type: ignore[attr-defined]
            return self.vehicle
        asked = [f"system id {system}"] if system is not None else []
        asked += [f"component {component}"] if component is not None else []
        which = f" with {', '.join(asked)}" if asked else ""
        # found by an audit: --target-component alone said "no HEARTBEAT" where heartbeats came
        others = ", ".join(f"system {a} component {b}" for a, b in heard)
        got = f"heard only {others}" if others else "no HEARTBEAT"
        if self.badsig_heartbeats and not others:
            got = (
                f"{self.badsig_heartbeats} HEARTBEAT(s) signed with another key: the vehicle signs "
                "with a key other than this one; give the vehicle's key"
            )
        elif self.unsigned_heartbeats and not others:
            got = (
                f"{self.unsigned_heartbeats} unsigned HEARTBEAT(s), which a signing link ignores: the "
                "vehicle does not sign; give no signing key, or set this key on the vehicle"
            )
        raise LinkError(
            f"no vehicle{which} heard on {self.url} within {timeout_s:g} s ({got}); "
            "nothing was sent, the vehicle's mission is unchanged"
        )

    def _refuse_a_second_vehicle(self, src: int, comp: int) -> None:
        """Listen a heartbeat period more; refuse when another vehicle (an autopilot of another
        system id) is heard on the link: which one should get the mission is for the operator
        to say."""
        end = time.monotonic() + OTHER_VEHICLE_WAIT_S
        while (left := end - time.monotonic()) > 0:
            msg = self._recv(["HEARTBEAT"], left)
            if msg is None:
                continue
            other = msg.get_srcSystem()  # type: ignore[attr-defined]
            if (
                other in (src, GCS_SYSTEM)
                or msg.type == mav.MAV_TYPE_GCS  # type: ignore[attr-defined]
                or msg.autopilot == mav.MAV_AUTOPILOT_INVALID  # type: ignore[attr-defined]
            ):
                continue
            raise LinkError(
                f"two vehicles are on {self.url}: system {src} (component {comp}) and system {other}; "
                "give the one to send to with --target-system; nothing was sent"
            )

    def _target(self) -> Vehicle:
        if self.vehicle is None:
            raise LinkError("no vehicle chosen: call wait_vehicle first")
        return self.vehicle

    # -- upload ----------------------------------------------------------------------------------
    def _send_item(self, seq: int, item: MissionItem) -> None:
        v = self._target()
        x, y = wire_xy(item)
        self._send(
            "mission_item_int",
            v.system,
            v.component,
            seq,
            item.frame,
            item.command,
            1 if seq == 0 else 0,
            1 if item.autocontinue else 0,
            *item.params,
            x,
            y,
            item.alt_m,
            self.mission_type,
        )

    def silence_hint(self) -> str:
        """Why the vehicle may not answer at all, in words ('' when nothing is known)."""
        v = self._target()
        if v.signed and not self.conn.mav.signing.sign_outgoing:  # type: ignore[attr-defined]
            return (
                " (its heartbeat is signed and this link does not sign: a vehicle that requires "
                "signing ignores unsigned messages; give --signing-key)"
            )
        return v.silence_hint()

    def _holds_now(self, sent: str) -> str:
        """What the vehicle holds of the mission type under way after a failed upload, in words,
        as far as is known: ``sent`` is ``none`` (no item was requested, the count refused),
        ``unheard`` (no item was requested and nothing answered the count), ``some`` or ``all``
        (every item sent, and no acknowledgement nor a download shows what the vehicle took)."""
        v = self._target()
        kind = mission_type_name(self.mission_type)
        what = {"rally": "rally points"}.get(kind, kind)
        if sent == "none" or (sent == "unheard" and not v.ardupilot):
            return f"the vehicle still holds its previous {what}"
        fence = v.ardupilot and kind == "fence"  # received into a buffer, written once complete
        if sent == "all":  # found by an audit: a mission whose last acknowledgement was lost
            other = f"its previous {what}" if fence or not v.ardupilot else f"an incomplete {what}"
            return f"it holds the new {what} (its acknowledgement lost) or {other}: download it to see" + (
                "" if fence or not v.ardupilot else ", or upload again or clear it before arming"
            )
        if fence:
            return (
                "an ArduPilot vehicle keeps its previous fence until a fence upload completes "
                "(MissionItemProtocol_Fence): it still holds it"
            )
        # found by an audit: ArduPilot cuts its mission to the new count when it takes it
        # (AP_Mission::truncate) and writes each new item over the old one at its place, so a
        # failed upload leaves new items followed by old ones, which may look complete
        if sent == "unheard":  # found by an audit: said "incomplete" as a fact
            return (
                f"an ArduPilot vehicle cuts its {what} to the new count when it takes the count, and "
                f"nothing shows whether this one did: it holds its previous {what}, perhaps cut short; "
                "download it to see, or upload again or clear it before arming"
            )
        if v.ardupilot:
            return (
                f"an ArduPilot vehicle cuts its {what} to the new count when an upload starts and writes "
                f"each new item over the old one: it now holds an incomplete {what}, the new items "
                f"received followed by what is left of its previous one; upload again or clear it "
                "before arming"
            )
        return (
            f"a vehicle following the MAVLink mission protocol keeps its previous {what} when an "
            "upload fails; download it to be sure"
        )

    def upload(
        self,
        mission: Mission,
        *,
        progress: Progress | None = None,
        verify: bool = False,
        only: str | None = None,
    ) -> UploadResult:
        """Send what a mission file holds, each MAVLink mission type in its own transfer (the
        mission with home as item 0, the fence, the rally points; ``only`` one of them), and with
        ``verify`` download each again and compare it; raise :class:`LinkError` unless the
        vehicle took everything."""
        check_mission(mission)
        ardupilot = self._target().ardupilot
        parts = sendable_parts(mission, only, ardupilot=ardupilot)
        self._refuse_unsendable(parts)
        start = time.monotonic()
        requests = resends = 0
        notes = []
        counts: dict[str, int] = {}
        names = list(parts)
        for k, (name, items) in enumerate(parts.items()):
            self.mission_type = MISSION_TYPES[name]
            try:
                result = self._upload_type(items, progress=progress, verify=verify)
            except (LinkError, OutputInterrupted) as exc:
                done = [f"{n} ({c} items)" for n, c in counts.items()]
                sent = f" (already sent and accepted: {', '.join(done)})" if done else ""
                if isinstance(exc, MissionTypeIgnored):  # its mission is lost, not kept
                    sent = (
                        f" (the mission sent before it, {counts['mission']} items, is lost with it)"
                        if "mission" in counts
                        else ""
                    ) + f"; upload the mission again (--only mission): this vehicle takes no {name} transfer"
                # found by an audit: a failed verify of the mission did not say that the fence
                # and rally points in the file were never sent
                rest = names[k + 1 :]
                unsent = f"; not sent: {', '.join(rest)} (the vehicle keeps its own)" if rest else ""
                raise type(exc)(f"{name}: {exc}{sent}{unsent}") from None
            finally:
                self.mission_type = MISSION_TYPE
            counts[name] = result.items
            requests += result.requests
            resends += result.resends
            if result.note:
                notes.append(f"{name}: {result.note}")
        if (
            "mission" in counts
            and not ardupilot
            and (mission.items or mission.home_set or sends_home(mission, False))
        ):
            notes.append(self._home_note(mission))
        if "mission" not in counts and only is None:  # found by an audit: said by the text only
            notes.append("the file holds no mission items: the vehicle's mission is as it was")
        return UploadResult(
            sum(counts.values()),
            time.monotonic() - start,
            requests,
            resends,
            verify,
            "; ".join(notes),
            counts,
        )

    def _refuse_unsendable(self, parts: dict[str, list[MissionItem]]) -> None:
        """Refuse, before anything is sent, what the vehicle would not keep as the file says:
        a fence or rally over a MAVLink 1 link, which carries no mission type (the vehicle would
        take it as a mission upload and lose its mission), and, to ArduPilot, an item its
        mission library keeps otherwise (:func:`auvmission.wire.kept_otherwise`; found by an
        audit: a hold of 2.7 s was verified as sent, where the vehicle holds 2 s)."""
        vehicle = self._target()
        other = [name for name in parts if name != "mission"]
        capabilities = self.capabilities() if other else None
        unlisted = [
            name for name in other if capabilities is not None and not capabilities & _TYPE_CAPABILITIES[name]
        ]
        if unlisted:
            # found by an audit: a vehicle that reads no mission type took a fence's count as a
            # mission upload and lost its mission; QGroundControl offers a fence or rally points
            # only to a vehicle whose AUTOPILOT_VERSION lists them
            bits = " and ".join(f"MAV_PROTOCOL_CAPABILITY_MISSION_{name.upper()}" for name in unlisted)
            raise LinkError(
                f"the vehicle's AUTOPILOT_VERSION does not list {' and '.join(unlisted)} transfers ({bits}): "
                "it would refuse them, or take them as a mission upload and lose its mission; nothing "
                "was sent (send the mission alone with --only mission)"
            )
        if other and vehicle.mavlink1:
            raise LinkError(
                "the vehicle's heartbeat came in MAVLink 1, which carries no mission type: its "
                f"{' and '.join(other)} upload would reach it as a mission upload and replace its "
                "mission; nothing was sent "
                "(send the mission alone with --only mission)"
            )
        if not vehicle.ardupilot:
            return
        changes = [
            (name, seq, why)
            for name, items in parts.items()
            for seq, item in enumerate(items)
            if not (name == "mission" and seq == 0)  # home: not run
            and (why := kept_otherwise(item, name)) is not None
        ]
        if changes:
            name, seq, why = changes[0]
            more = f" (and {len(changes) - 1} more)" if len(changes) > 1 else ""
            raise LinkError(
                f"{name} item {seq}: {why}{more}: ArduPilot would fly another mission than the file "
                "says; nothing was sent (write the values it keeps, as `auvmission check` says)"
            )

    def capabilities(self) -> int | None:
        """The vehicle's MAV_PROTOCOL_CAPABILITY bits, from the AUTOPILOT_VERSION it sends when
        asked (MAV_CMD_REQUEST_MESSAGE, and the older REQUEST_AUTOPILOT_CAPABILITIES); None when
        none comes within a short wait (the vehicle is then not judged by them). Asked once."""
        if not self._capabilities_asked:
            self._capabilities_asked = True
            v = self._target()
            for command, first in (
                (mav.MAV_CMD_REQUEST_MESSAGE, float(mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)),
                (mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1.0),
            ):
                self._send("command_long", v.system, v.component, command, 0, first, 0, 0, 0, 0, 0, 0)
            msg = self._recv(["AUTOPILOT_VERSION"], min(self.timeout_s, CAPABILITIES_WAIT_S))
            self._capabilities = None if msg is None else int(msg.capabilities)  # type: ignore[attr-defined]
        return self._capabilities

    def _home_note(self, mission: Mission) -> str:
        """What became of the file's item 0 on a vehicle that is not ArduPilot
        (:func:`auvmission.wire.sends_home`): a home line is not sent (item 0 is a mission item
        there), another item is sent as the vehicle's first mission item."""
        who = self._target().describe()
        if sends_home(mission, False):
            return (
                f"mission: item 0, {command_name(mission.home.command)}, is no home line: sent to "
                f"{who} as its first mission item"
            )
        shift = (
            "the file's item 1 is the vehicle's item 0"
            if mission.items
            else "the file holds home alone, so the vehicle's mission is now empty"
        )
        if any(item.command == DO_JUMP for item in mission.items):
            shift += ", and each DO_JUMP's target is numbered so (one less than in the file)"
        home = mission.home
        line = (
            f"{command_name(home.command)} at {home.lat_deg:.7f}, {home.lon_deg:.7f}"
            if mission.home_set
            else "unset"
        )
        return (
            f"mission: home not sent (item 0, {line}): {who} is not ArduPilot, and takes item 0 "
            f"as a mission item, not as its home (as QGroundControl and MAVSDK send a plan to "
            f"it); {shift}"
        )

    def _upload_type(
        self, items: list[MissionItem], *, progress: Progress | None = None, verify: bool = False
    ) -> UploadResult:
        """Send the items of one mission type (``self.mission_type``); raise :class:`LinkError`
        unless the vehicle took them (:class:`auvmission.transfer.UploadTransfer`)."""
        return UploadTransfer(self, items, progress).run(verify=verify)

    # -- download --------------------------------------------------------------------------------
    def download(self, *, progress: Progress | None = None, kind: str = "mission") -> list[MissionItem]:
        """The vehicle's items of one mission type (``mission``: item 0 first, as the vehicle
        returns it; ``fence``; ``rally``)."""
        previous, self.mission_type = self.mission_type, MISSION_TYPES[kind]
        try:
            return self._download_type(progress)
        finally:
            self.mission_type = previous

    def _download_type(self, progress: Progress | None) -> list[MissionItem]:
        return download_items(self, progress)

    def download_mission(
        self, *, progress: Progress | None = None, kinds: tuple[str, ...] = ("mission",)
    ) -> Mission:
        """The vehicle's mission types ``kinds`` as one :class:`Mission`."""
        got = {kind: self.download(progress=progress, kind=kind) for kind in kinds}
        items = got.get("mission", [])
        # ArduPilot returns its own home as item 0: its mission alone is no mission (found by an
        # audit: a home-only file was written, "downloaded 1 items")
        held = {k: v[1:] if k == "mission" and self._target().ardupilot else v for k, v in got.items()}
        if not any(held.values()):  # found by an audit: refused for the mission alone, written for two
            what = {"mission": "mission", "fence": "fence", "rally": "rally points"}
            raise LinkError(f"the vehicle holds no {' and no '.join(what[k] for k in kinds)}")
        if not self._target().ardupilot:  # item 0 is a mission item there, and no home is held
            items = [UNSET_HOME, *jumps_moved(items, 1)]
        return Mission(
            items[0] if items else UNSET_HOME,
            tuple(items[1:]),
            tuple(got.get("fence", [])),
            tuple(got.get("rally", [])),
        )

    def _ardupilot_home(self) -> bool:
        """Item 0 of a downloaded mission is the vehicle's own home (ArduPilot), not ours."""
        return self._target().ardupilot and self.mission_type == MISSION_TYPE

    def _kept_kind(self) -> str | None:
        """The mission type under way when the vehicle is ArduPilot, which keeps only part of
        some items (:func:`auvmission.wire.ardupilot_kept`), else None (compared in full)."""
        if not self._target().ardupilot:
            return None
        return mission_type_name(self.mission_type)

    def _holds(self, items: list[MissionItem]) -> bool:
        try:
            held = self._download_type(None)
            return not compare_items(
                items,
                held,
                skip_first=self._ardupilot_home(),
                ardupilot_kind=self._kept_kind(),
                float_xy=self.float_items,
            )
        except LinkError:
            return False

    def _verify_items(self, items: list[MissionItem], held: list[MissionItem] | None = None) -> None:
        """Compare the items sent with those the vehicle holds (``held``: downloaded already)."""
        if held is None:
            held = self._download_type(None)
        problems = compare_items(
            items,
            held,
            skip_first=self._ardupilot_home(),
            ardupilot_kind=self._kept_kind(),
            float_xy=self.float_items,
        )
        if problems:
            more = f" (and {len(problems) - 3} more)" if len(problems) > 3 else ""
            # found by an audit: it did not say that the vehicle accepted, and holds, what differs
            raise LinkError(
                "verify failed: the vehicle accepted the upload, and what it holds differs from what was "
                "sent: " + "; ".join(problems[:3]) + more
            )

    def verify(self, mission: Mission, *, only: str | None = None) -> None:
        """Download each mission type the mission holds and compare it item by item."""
        for name, items in mission_parts(mission, only, ardupilot=self._target().ardupilot).items():
            self.mission_type = MISSION_TYPES[name]
            try:
                self._verify_items(items)
            except LinkError as exc:
                raise LinkError(f"{name}: {exc}") from None
            finally:
                self.mission_type = MISSION_TYPE

    # -- clear -----------------------------------------------------------------------------------
    def clear(self) -> None:
        """MISSION_CLEAR_ALL (the mission type), until the vehicle acknowledges it."""
        v = self._target()
        for _ in range(self.retries + 1):
            self._send("mission_clear_all", v.system, v.component, MISSION_TYPE)
            msg = self._recv(["MISSION_ACK"], self.timeout_s)
            if msg is None:
                continue
            if msg.type == mav.MAV_MISSION_ACCEPTED:  # type: ignore[attr-defined]
                return
            # found by an audit: worded as a mission the vehicle rejected
            code = int(msg.type)  # type: ignore[attr-defined]
            entry = mav.enums["MAV_MISSION_RESULT"].get(code)
            name = entry.name.removeprefix("MAV_MISSION_") if entry is not None else f"result {code}"
            raise LinkError(
                f"clear failed: the vehicle answered MISSION_CLEAR_ALL with {name}; its mission is unchanged"
            )
        raise LinkError(
            f"clear failed: the vehicle did not acknowledge MISSION_CLEAR_ALL ({self.retries} retries)"
            + self.silence_hint()
        )


#: Seconds each attempt to open a TCP connection may take, and the attempts (pymavlink's, 1 s
#: apart: a simulator that is restarting is listening again within them).
TCP_CONNECT_TIMEOUT_S = 5.0
TCP_CONNECT_ATTEMPTS = 3


def _closed() -> None:
    """A TCP link's end of file or reset: the vehicle (or the router) closed the connection."""
    raise ConnectionError("the other end closed the TCP connection")


def connect(
    url: str,
    *,
    baud: int = 57600,
    signing_key: bytes | None = None,
    timeout_s: float = TIMEOUT_S,
    retries: int = RETRIES,
) -> Link:
    """Open a MAVLink connection to a vehicle (nothing is sent until :meth:`Link.wait_vehicle`).

    Parameters
    ----------
    url
        ``udpin:HOST:PORT``, ``udpout:HOST:PORT``, ``tcp:HOST:PORT``, ``serial:DEVICE[:BAUD]`` or a
        device path.
    baud
        The serial baud rate (serial links only).
    signing_key
        The 32-byte MAVLink 2 signing key, or None to send unsigned.
    timeout_s, retries
        How long to wait for each answer of the vehicle, and how often to ask again.

    Returns
    -------
    Link
        The open link; :meth:`Link.wait_vehicle`, then :meth:`Link.upload`, :meth:`Link.download`
        or :meth:`Link.clear`, and :meth:`Link.close`.

    Raises
    ------
    InputError
        When the URL is not one of the forms above, the key is not 32 bytes, or ``timeout_s`` or
        ``retries`` is not a number above 0 (``retries``: a whole number >= 1).
    LinkError
        When the connection cannot be opened (the message says why).

    Notes
    -----
    Importing :mod:`auvmission.link` sets ``MAVLINK20=1`` in this process's environment before
    pymavlink is first imported, so pymavlink speaks MAVLink 2 (the ardupilotmega dialect) for
    the whole process, for a script's own pymavlink connections as well.

    Examples
    --------
    >>> link = connect("udpout:127.0.0.1:14599")
    >>> link.url
    'udpout:127.0.0.1:14599'
    >>> link.close()
    """
    instance_of(url, "url", str, "a connection string such as udpout:HOST:PORT")
    if signing_key is not None and not (isinstance(signing_key, bytes) and len(signing_key) == 32):
        raise InputError("signing_key must be 32 bytes (bytes.fromhex of 64 hex digits), or None")
    timeout_s = positive_number(timeout_s, "timeout_s", "s")
    # found by an audit: 0 was taken, and a transfer then gave up at the first silence (no wait at all)
    retries = whole_number(
        retries, "retries", 1, why="a transfer gives up after retries x timeout_s of silence"
    )
    device, kwargs = parse_url(url, baud=baud)
    before = socket.getdefaulttimeout()
    try:
        # pymavlink's TCP connect has no timeout of its own: a host that drops the connection
        # attempts (switched off, behind a firewall) held it for minutes; each attempt now gives
        # up after TCP_CONNECT_TIMEOUT_S (pymavlink then sets the socket non-blocking)
        socket.setdefaulttimeout(TCP_CONNECT_TIMEOUT_S)
        with contextlib.redirect_stdout(io.StringIO()):  # pymavlink prints its TCP retries
            conn = mavutil.mavlink_connection(
                device,
                source_system=GCS_SYSTEM,
                source_component=GCS_COMPONENT,
                autoreconnect=False,
                retries=TCP_CONNECT_ATTEMPTS,
                **kwargs,
            )
    except Exception as exc:  # pymavlink raises OSError, serial.SerialException, socket errors
        # a timed-out attempt, or the next one on the same socket (still connecting: EALREADY)
        unanswered = isinstance(exc, TimeoutError) or getattr(exc, "errno", None) in (
            errno.EALREADY,
            errno.EINPROGRESS,
        )
        reason = f"no answer within {TCP_CONNECT_TIMEOUT_S:g} s" if unanswered else os_reason(exc)
        raise LinkError(f"cannot open {url}: {reason}") from None
    finally:
        socket.setdefaulttimeout(before)
    if isinstance(conn, mavutil.mavtcp):
        # a vehicle that closes the connection: pymavlink prints a line and returns no data,
        # again and again (a flood of "EOF on TCP socket" while the transfer waited); it is the
        # end of the link
        conn.handle_eof = conn.handle_disconnect = _closed  # type: ignore[method-assign]
    link = Link(conn, url, timeout_s=timeout_s, retries=retries)
    if signing_key is not None:
        # unsigned messages are still refused; their heartbeats are counted, so that a vehicle
        # that does not sign is said to be one (found by an audit: "no vehicle heard", though it
        # sent its heartbeats)
        seen_bad = [0]

        def unsigned(parser: object, msg_id: int) -> bool:
            # pymavlink asks this of a message signed with another key too (found by an audit:
            # a wrong key was said to be a vehicle that does not sign); its bad-signature count
            # tells the two apart
            bad = int(getattr(getattr(parser, "signing", None), "badsig_count", 0))
            wrong_key, seen_bad[0] = bad > seen_bad[0], bad
            if msg_id == mav.MAVLINK_MSG_ID_HEARTBEAT:
                if wrong_key:
                    link.badsig_heartbeats += 1
                else:
                    link.unsigned_heartbeats += 1
            return False

        conn.setup_signing(signing_key, sign_outgoing=True, allow_unsigned_callback=unsigned)
    return link
