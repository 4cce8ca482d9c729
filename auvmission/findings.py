"""A finding of the mission checker: the item it concerns, what the vehicle will do, how bad.

The rules that make findings are :mod:`auvmission.item_rules` (what the items alone show) and
:mod:`auvmission.check` (the mission as flown, and both together). Tests: ``tests/test_findings.py``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from auvmission.enums import Severity
from auvmission.errors import InputError

__all__ = ["SEVERITIES", "Finding", "has_errors"]

#: The valid severities, from :class:`auvmission.enums.Severity`.
SEVERITIES = Severity.values()


@dataclass(frozen=True, slots=True)
class Finding:
    """One problem of a mission: the item it concerns (None: the whole mission), what the
    vehicle will do, and how bad it is (``error``: not flown as written; ``warning``)."""

    severity: str
    code: str
    message: str
    seq: int | None = None

    def __post_init__(self) -> None:
        if self.severity not in SEVERITIES:
            raise InputError(f"severity {self.severity!r} is not one of {', '.join(SEVERITIES)}")

    def as_dict(self) -> dict[str, object]:
        """The finding as report.json and ``check --json`` write it."""
        return {"seq": self.seq, "severity": self.severity, "code": self.code, "message": self.message}


def has_errors(findings: Sequence[Finding]) -> bool:
    """Whether any finding is an error (the vehicle will not fly the mission as written)."""
    return any(f.severity == "error" for f in findings)
