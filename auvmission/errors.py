"""The exception tree of auvmission.

Every error a user can cause derives from :class:`AuvMissionError`; its message says what was
wrong and what would be valid, in one line, so the CLI can print it as ``Error: ...``.
"""

from __future__ import annotations

__all__ = [
    "AuvMissionError",
    "AuvMissionWarning",
    "InfeasibleMissionError",
    "InputError",
    "LinkError",
    "LinkLost",
    "MissionTypeIgnored",
    "OutputError",
]


class AuvMissionError(Exception):
    """Base class of every auvmission error."""


class InputError(AuvMissionError, ValueError):
    """A file, key or value given by the user is unreadable or out of range."""


class InfeasibleMissionError(AuvMissionError):
    """The mission cannot be planned or flown as asked (area too small, budget exceeded...)."""


class LinkError(AuvMissionError):
    """The MAVLink link failed: vehicle not heard, link lost, or mission rejected."""


class LinkLost(LinkError):
    """The link itself failed while sending or receiving (a TCP connection closed or reset, a
    serial device gone): what a transfer under way left on the vehicle is said by the transfer."""


class MissionTypeIgnored(LinkError):
    """The vehicle answered a fence or rally transfer as a mission transfer: it does not read
    MAVLink's mission type (ArduPilot before 4.0; a MAVLink 1 link carries none). An upload's
    MISSION_COUNT then started a mission upload on it, which cut its mission."""


class AuvMissionWarning(UserWarning):
    """Something the user should know, which does not stop the command."""


class OutputError(AuvMissionError):
    """An output could not be written (permissions, read-only or full disk, a bad path); the
    message names the path and the reason, and says what the destination now holds."""
