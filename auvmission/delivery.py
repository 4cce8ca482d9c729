"""Delivering a mission to a vehicle: connect, wait for its heartbeat, upload and verify, and the
summary a script reads (what ``auvmission upload`` and ``plan --upload`` do, over
:mod:`auvmission.link`).

Everything that can be refused is refused before anything is sent: the mission (MAVLink's item
counts, items that cannot be sent unchanged), the connection string, the baud rate, the wait.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from auvmission.items import DO_CHANGE_SPEED, Mission

__all__ = ["UploadReport", "check_link_arguments", "cruise_speed_mps", "open_vehicle", "upload_to_vehicle"]


def cruise_speed_mps(mission: Mission, default_mps: float) -> float:
    """The mission's cruise speed: its first DO_CHANGE_SPEED with a positive speed (param 2), else
    ``default_mps`` (a ``.plan`` needs one; QGroundControl shows it).

    >>> cruise_speed_mps(Mission(), 1.5)
    1.5
    """
    for item in mission.items:
        if item.command == DO_CHANGE_SPEED and item.params[1] > 0:
            return float(item.params[1])
    return default_mps


def check_link_arguments(url: str, baud: int, wait_s: float) -> None:
    """Refuse a bad connection string, baud rate or heartbeat wait (InputError)."""
    from auvmission.link_options import check_wait, parse_url

    parse_url(url, baud=baud)
    check_wait(wait_s)


def open_vehicle(
    url: str,
    *,
    baud: int = 57600,
    signing_key: str | None = None,
    wait_s: float = 10.0,
    system: int | None = None,
    component: int | None = None,
) -> Any:
    """Connect and wait for the vehicle's heartbeat; the open :class:`auvmission.link.Link`
    (closed again when no vehicle answers)."""
    from auvmission.link import connect
    from auvmission.link_options import read_signing_key

    key = read_signing_key(signing_key) if signing_key is not None else None  # "" (an unset $KEY) is refused
    link = connect(url, baud=baud, signing_key=key)
    try:
        link.wait_vehicle(timeout_s=wait_s, system=system, component=component)
    except BaseException:
        link.close()
        raise
    return link


@dataclass(frozen=True)
class UploadReport:
    """What an upload sent, to whom, and how it went (``upload --json``)."""

    connect: str
    system: int
    component: int
    autopilot: int
    items: int
    by_type: dict[str, int]
    seconds: float
    requests: int
    resends: int
    verified: bool
    note: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "connect": self.connect,
            "vehicle": {"system": self.system, "component": self.component, "autopilot": self.autopilot},
            "items": self.items,
            "by_type": self.by_type,
            "seconds": round(self.seconds, 3),
            "requests": self.requests,
            "resends": self.resends,
            "verified": self.verified,
            "note": self.note,
        }


def upload_to_vehicle(
    mission: Mission,
    url: str,
    *,
    baud: int = 57600,
    signing_key: str | None = None,
    wait_s: float = 10.0,
    target_system: int | None = None,
    target_component: int | None = None,
    verify: bool = False,
    only: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_vehicle: Callable[[str], None] | None = None,
) -> UploadReport:
    """Upload (and, with ``verify``, download again and compare) what a mission file holds, each
    mission type in its own transfer (``only``: one type).

    ``on_vehicle`` is told who answered (``"system 1 component 1 (ArduSub)"``-like text) once the
    heartbeat arrives. Raises on any failure (a link error, a vehicle that refuses an item, a
    download that differs from what was sent): an upload never half-succeeds silently.
    """
    from auvmission.wire import check_mission, sendable_parts

    check_mission(mission)
    sendable_parts(mission, only)  # refuse what cannot be sent before opening the link
    check_link_arguments(url, baud, wait_s)
    link = open_vehicle(
        url,
        baud=baud,
        signing_key=signing_key,
        wait_s=wait_s,
        system=target_system,
        component=target_component,
    )
    with link:
        vehicle = link.vehicle
        if on_vehicle is not None:
            on_vehicle(vehicle.describe())
        result = link.upload(mission, progress=progress, verify=verify, only=only)
    return UploadReport(
        connect=url,
        system=vehicle.system,
        component=vehicle.component,
        autopilot=vehicle.autopilot,
        items=result.items,
        by_type=result.by_type,
        seconds=result.seconds,
        requests=result.requests,
        resends=result.resends,
        verified=result.verified,
        note=result.note,
    )
