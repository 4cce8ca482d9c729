"""Vehicles and links for the MAVLink tests: MAVSDK's mission server (an independent vehicle
implementation), a small ArduPilot-like vehicle of our own, a loss-injecting UDP relay and a
serial line made of two pseudo-terminals."""

from __future__ import annotations

import os
import random
import select
import socket
import threading
import time
import tty
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

import numpy as np
from pymavlink import mavutil

mav = mavutil.mavlink


def free_port(kind: int = socket.SOCK_DGRAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# --- MAVSDK's vehicle-side mission server ----------------------------------------------------


@dataclass
class MavsdkVehicle:
    url: str
    received: list[tuple[Any, int]] = field(default_factory=list)
    cleared: list[Any] = field(default_factory=list)


@contextmanager
def mavsdk_vehicle(connection: str):
    """MAVSDK (C++ core in-process) acting as a vehicle with a MissionRawServer on ``connection``
    (``udpin://...``, ``tcpin://...``, ``serial:///dev/...:57600``)."""
    from mavsdk import Configuration, Mavsdk
    from mavsdk.plugins.mission_raw_server.mission_raw_server import MissionRawServer

    sdk = Mavsdk(Configuration.create_manual(1, 1, True))
    result = sdk.add_any_connection(connection)
    if int(result) != 0:
        raise RuntimeError(f"MAVSDK could not open {connection}: {result}")
    server = MissionRawServer(sdk.server_component())
    state = MavsdkVehicle(connection)
    server.subscribe_incoming_mission(lambda r, plan, _: state.received.append((r, plan)))
    server.subscribe_clear_all(lambda value, _: state.cleared.append(value))
    try:
        yield state
    finally:
        server.destroy()
        sdk.destroy() if hasattr(sdk, "destroy") else None


# --- an ArduPilot-like vehicle ---------------------------------------------------------------


class ArduLikeVehicle(threading.Thread):
    """A vehicle that handles missions as ArduPilot does: MISSION_COUNT drops the stored mission
    and starts a transfer (a repeated count restarts it), items are requested with the legacy
    MISSION_REQUEST, re-requested every second, the transfer is abandoned after 8 s of silence,
    an item out of sequence gets INVALID_SEQUENCE while the transfer goes on, and item 0 is its own
    home on download. Each MAVLink mission type (mission, fence, rally) is held apart, as ArduPilot
    holds them; only the mission has a home. ``capacity`` and ``reject`` make it NACK (NO_SPACE,
    or a result code for one item)."""

    HOME = (47.3977419, 8.5455938, 488.0)

    def __init__(
        self,
        port: int,
        *,
        capacity: int = 10_000,
        reject: tuple[int, int] | None = None,
        signing_key: bytes | None = None,
        use_request_int: bool = False,
        deny_download: int | None = None,
        mute_when_complete: bool = False,
        busy: bool = False,
        generic: bool = False,
        count_offset: int = 0,
        clear_result: int | None = None,
        stored_form: bool = False,
        drop_final_acks: int = 0,
        strict_items: bool = False,
        float_items: bool = False,
        capabilities: int | None = None,
    ) -> None:
        super().__init__(daemon=True)
        # answers a request for AUTOPILOT_VERSION with these MAV_PROTOCOL_CAPABILITY bits (None:
        # no answer, as this vehicle gave none before)
        self.capabilities = capabilities
        # downloads answered with the legacy MISSION_ITEM (float x/y: float32 degrees)
        self.float_items = float_items
        self.drop_final_acks = drop_final_acks  # final ACCEPTED acknowledgements lost on the way
        # an item sent when no upload is under way is answered ERROR, as ArduPilot answers it
        # (GCS_Common handle_mission_item: not receiving)
        self.strict_items = strict_items
        # downloads give items as ArduPilot's storage returns them (found by an audit: a waypoint
        # without its acceptance radius, a surfacing with a yaw direction, DO commands in frame 0,
        # fence items in frame 0 without autocontinue, rally points in frame 6 at whole metres)
        self.stored_form = stored_form
        self.clear_result = clear_result  # a MAV_MISSION_RESULT refusing MISSION_CLEAR_ALL
        self.count_offset = count_offset  # a vehicle that misreads MISSION_COUNT by this many
        # a generic autopilot (MAVLink's rule, PX4's): item 0 is a mission item, no home of its own
        self.generic = generic
        self.deny_download = deny_download  # a MAV_MISSION_RESULT answering MISSION_REQUEST_LIST
        self.mute_when_complete = mute_when_complete  # no final ACK, and deaf after the last item
        self.muted = False
        self.busy = busy  # ignores the first MISSION_COUNT and answers every later one DENIED
        self.counts_seen = 0
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=1, source_component=1)
        if signing_key is not None:
            self.conn.setup_signing(signing_key, sign_outgoing=True)
        self.capacity = capacity
        self.reject = reject  # (seq, MAV_MISSION_RESULT)
        self.use_request_int = use_request_int
        self.stores: dict[int, list[Any]] = {0: [self._home_item()], 1: [], 2: []}
        self.incoming: list[Any] | None = None
        self.incoming_type = 0
        self.expected = 0
        self.count = 0
        self.last_rx = self.last_request = 0.0
        self.stop_event = threading.Event()
        self.peer_seen = False
        self.log: list[str] = []

    def _home_item(self) -> Any:
        lat, lon, alt = self.HOME
        return mav.MAVLink_mission_item_int_message(
            0, 0, 0, 0, mav.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0, int(lat * 1e7), int(lon * 1e7), alt, 0
        )

    @property
    def stored(self) -> list[Any]:
        """The mission (type 0), home first."""
        return self.stores[0]

    @stored.setter
    def stored(self, items: list[Any]) -> None:
        self.stores[0] = items

    def _empty(self, mission_type: int) -> list[Any]:
        return [self._home_item()] if mission_type == 0 and not self.generic else []

    def stop(self) -> None:
        self.stop_event.set()
        self.join(timeout=5)
        self.conn.close()

    def _request(self, seq: int) -> None:
        kind = self.incoming_type
        if self.use_request_int:
            self.conn.mav.mission_request_int_send(255, 190, seq, kind)
        else:
            self.conn.mav.mission_request_send(255, 190, seq, kind)
        self.last_request = time.monotonic()

    def _ack(self, result: int, mission_type: int | None = None) -> None:
        kind = self.incoming_type if mission_type is None else mission_type
        self.conn.mav.mission_ack_send(255, 190, result, kind)

    def run(self) -> None:
        last_hb = 0.0
        while not self.stop_event.is_set():
            now = time.monotonic()
            if self.peer_seen and now - last_hb > 1.0:
                pilot = mav.MAV_AUTOPILOT_GENERIC if self.generic else mav.MAV_AUTOPILOT_ARDUPILOTMEGA
                self.conn.mav.heartbeat_send(mav.MAV_TYPE_SUBMARINE, pilot, 0, 0, 0)
                last_hb = now
            if self.incoming is not None:
                if now - self.last_rx > 8.0:
                    self.log.append("gave up")
                    self.incoming = None
                elif now - self.last_request > 1.0:
                    self._request(self.expected)
            try:
                msg = self.conn.recv_match(blocking=True, timeout=0.05)
            except OSError:
                return
            if msg is None:
                continue
            self.peer_seen = True
            if not self.muted:
                self._handle(msg)

    def _handle(self, msg: Any) -> None:
        kind = msg.get_type()
        mission_type = getattr(msg, "mission_type", 0)
        if kind == "MISSION_COUNT" and self.busy:
            self.counts_seen += 1
            if self.counts_seen > 1:
                self._ack(mav.MAV_MISSION_DENIED, mission_type)
        elif kind == "MISSION_COUNT":
            self.last_rx = time.monotonic()
            self.incoming_type = mission_type
            if msg.count > self.capacity:
                self._ack(mav.MAV_MISSION_NO_SPACE)
                return
            self.stores[mission_type] = self._empty(mission_type)  # ArduPilot truncates at once
            if msg.count == 0:
                self.incoming = None
                self._ack(mav.MAV_MISSION_ACCEPTED)
                return
            self.count, self.expected, self.incoming = msg.count + self.count_offset, 0, []
            self._request(0)
        elif kind == "MISSION_ITEM_INT" and self.incoming is not None:
            if mission_type != self.incoming_type:
                return
            self.last_rx = time.monotonic()
            if msg.seq != self.expected:
                self._ack(mav.MAV_MISSION_INVALID_SEQUENCE)
                return
            if self.reject is not None and msg.seq == self.reject[0]:
                self._ack(self.reject[1])
                self.incoming = None
                return
            self.incoming.append(msg)
            self.expected += 1
            if self.expected == self.count:
                keep = self.incoming[1:] if self.incoming_type == 0 and not self.generic else self.incoming
                self.stores[self.incoming_type] = [*self._empty(self.incoming_type), *keep]
                self.incoming = None
                if self.mute_when_complete:
                    self.muted = True
                    return
                if self.drop_final_acks > 0:
                    self.drop_final_acks -= 1
                    return
                self._ack(mav.MAV_MISSION_ACCEPTED)
            else:
                self._request(self.expected)
        elif kind == "MISSION_ITEM_INT" and self.strict_items:
            self._ack(mav.MAV_MISSION_ERROR, mission_type)
        elif kind == "MISSION_ITEM":  # ArduPilot accepts it; we never send it
            self.log.append("plain MISSION_ITEM")
        elif kind == "COMMAND_LONG" and self.capabilities is not None and msg.command in (512, 520):
            self.conn.mav.autopilot_version_send(
                self.capabilities, 0, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 0
            )
        elif kind == "MISSION_REQUEST_LIST" and self.deny_download is not None:
            self._ack(self.deny_download, mission_type)
        elif kind == "MISSION_REQUEST_LIST":
            self.conn.mav.mission_count_send(255, 190, len(self.stores[mission_type]), mission_type)
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST") and msg.seq < len(self.stores[mission_type]):
            it = self.stores[mission_type][msg.seq]
            frame, auto, p, z = it.frame, it.autocontinue, [it.param1, it.param2, it.param3, it.param4], it.z
            x, y = it.x, it.y
            if self.stored_form and msg.seq > 0 and mission_type == 0:
                frame, auto, p, x, y, z = _ardupilot_stored(it)
            elif self.stored_form and mission_type == 1:  # no frame, no altitude kept
                frame, auto, z = 0, 0, 0.0
                if it.command == 5000:  # the return point: no param1
                    p = [0.0, 0.0, 0.0, 0.0]
            elif self.stored_form and mission_type == 2:  # an int16 of metres, truncated; no param1
                frame, auto, z, p = 6, 0, float(int(z)), [0.0, 0.0, 0.0, 0.0]
            if self.float_items:
                scaled = it.get_type() == "MISSION_ITEM_INT" and it.frame != 2
                x, y = (x / 1e7, y / 1e7) if scaled else (float(x), float(y))
                self.conn.mav.mission_item_send(
                    255, 190, msg.seq, frame, it.command, 0, auto, *p, x, y, z, mission_type
                )
            else:
                self.conn.mav.mission_item_int_send(
                    255, 190, msg.seq, frame, it.command, 0, auto, *p, x, y, z, mission_type
                )
        elif kind == "MISSION_CLEAR_ALL" and self.clear_result is not None:
            self._ack(self.clear_result, mission_type)
        elif kind == "MISSION_CLEAR_ALL":
            self.stores[mission_type] = self._empty(mission_type)
            self._ack(mav.MAV_MISSION_ACCEPTED, mission_type)


#: ArduPilot's ``stored_in_location`` commands.
_IN_LOCATION = {16, 17, 18, 19, 21, 22, 30, 31, 82, 92, 179, 189, 191, 201, 84, 85, 94}


def _ardupilot_stored(it: Any) -> tuple[int, int, list[float], int, int, float]:
    """A mission item as ArduPilot's AP_Mission stores and returns it (frame, autocontinue, params,
    x, y, z), written from ``mavlink_int_to_mission_cmd`` and ``mission_cmd_to_mavlink_int`` for the
    commands auvmission's tests send: float32 arithmetic, whole numbers cut toward zero."""
    f32 = np.float32
    p = [float(f32(v)) for v in (it.param1, it.param2, it.param3, it.param4)]
    out = [0.0, 0.0, 0.0, 0.0]
    if it.command in (16, 22, 30, 82, 92, 179, 201, 207):
        out[0] = float(int(p[0]))
    elif it.command == 17:
        out[2] = float(int(abs(p[2]))) * (-1.0 if p[2] < 0 else 1.0)  # p: the float32 values
    elif it.command == 18:
        radius = abs(p[2])
        stored = int(radius) if radius <= 255 else int(min(255.0, radius * 0.1))
        sign = -1.0 if p[2] < 0 else 1.0
        out = [
            float(int(min(255.0, p[0]))),
            0.0,
            sign * stored * (10 if radius > 255 else 1),
            float(p[3] > 0),
        ]
    elif it.command == 19:
        out = [float(int(p[0])), 0.0, -1.0 if p[2] < 0 else 1.0, float(p[3] > 0)]
    elif it.command == 21:
        out = [
            float(int(p[0])),
            0.0,
            0.0,
            -1.0 if p[3] <= -(2.0**-23) else 1.0,
        ]  # is_negative: <= -FLT_EPSILON
    elif it.command in (177, 181, 183):
        out = [float(int(p[0])), float(int(p[1])), 0.0, 0.0]
    elif it.command == 178:
        out = [float(int(p[0])), p[1], p[2], 0.0]
    elif it.command in (112, 114):
        out[0] = p[0]
    elif it.command == 20:
        pass
    else:
        out = p
    if it.command not in _IN_LOCATION:
        return 0, 1, out, 0, 0, 0.0
    frame = {2: 0, 5: 0, 6: 3, 11: 10}.get(it.frame, it.frame)
    z = float(f32(int(f32(it.z) * f32(100.0))) * f32(0.01))  # location.alt in cm, then * 0.01f
    return frame, 1, out, it.x, it.y, z


# --- a lossy UDP relay -----------------------------------------------------------------------


class LossyRelay(threading.Thread):
    """Forwards UDP datagrams between a client (who sends to ``port``) and a vehicle at
    ``vehicle_port``, dropping each with probability ``loss`` in both directions; after
    ``stop_after`` datagrams from the client it forwards nothing more (a link that dies)."""

    def __init__(
        self, vehicle_port: int, *, loss: float, seed: int = 0, stop_after: int | None = None
    ) -> None:
        super().__init__(daemon=True)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.port = self.front.getsockname()[1]
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.loss = loss
        self.rng = random.Random(seed)
        self.stop_after = stop_after
        self.client: tuple[str, int] | None = None
        self.forwarded = self.dropped = self.from_client = 0
        self.stop_event = threading.Event()

    def _keep(self) -> bool:
        if self.stop_after is not None and self.from_client >= self.stop_after:
            return False
        if self.rng.random() < self.loss:
            self.dropped += 1
            return False
        self.forwarded += 1
        return True

    def run(self) -> None:
        while not self.stop_event.is_set():
            ready, _, _ = select.select([self.front, self.back], [], [], 0.05)
            for sock in ready:
                data, addr = sock.recvfrom(65536)
                if sock is self.front:
                    self.client = addr
                    self.from_client += 1
                    if self._keep():
                        self.back.sendto(data, self.vehicle)
                elif self.client is not None and self._keep():
                    self.front.sendto(data, self.client)

    @property
    def stored(self) -> list[Any]:
        """The mission (type 0), home first."""
        return self.stores[0]

    @stored.setter
    def stored(self, items: list[Any]) -> None:
        self.stores[0] = items

    def _empty(self, mission_type: int) -> list[Any]:
        return [self._home_item()] if mission_type == 0 else []

    def stop(self) -> None:
        self.stop_event.set()
        self.join(timeout=5)
        self.front.close()
        self.back.close()


# --- a serial line from two pseudo-terminals ---------------------------------------------------


class PtyLine(threading.Thread):
    """Two pseudo-terminals joined back to back: ``a`` and ``b`` are device paths, and bytes
    written to one come out of the other (a null-modem cable, without socat)."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.ma, sa = os.openpty()
        self.mb, sb = os.openpty()
        for fd in (sa, sb, self.ma, self.mb):
            tty.setraw(fd)
        self.a, self.b = os.ttyname(sa), os.ttyname(sb)
        self._slaves = (sa, sb)
        self.stop_event = threading.Event()

    def run(self) -> None:
        pair = {self.ma: self.mb, self.mb: self.ma}
        while not self.stop_event.is_set():
            ready, _, _ = select.select(list(pair), [], [], 0.05)
            for fd in ready:
                try:
                    data = os.read(fd, 65536)
                except OSError:
                    continue
                if data:
                    os.write(pair[fd], data)

    @property
    def stored(self) -> list[Any]:
        """The mission (type 0), home first."""
        return self.stores[0]

    @stored.setter
    def stored(self, items: list[Any]) -> None:
        self.stores[0] = items

    def _empty(self, mission_type: int) -> list[Any]:
        return [self._home_item()] if mission_type == 0 else []

    def stop(self) -> None:
        self.stop_event.set()
        self.join(timeout=5)
        for fd in (self.ma, self.mb, *self._slaves):
            try:
                os.close(fd)
            except OSError:
                pass
