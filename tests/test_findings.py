"""auvmission.findings: a finding checks its severity, writes itself as report.json does, and
``has_errors`` tells errors from warnings."""

from __future__ import annotations

import pytest

from auvmission.errors import InputError
from auvmission.findings import SEVERITIES, Finding, has_errors


def test_a_finding_as_plain_data() -> None:
    found = Finding("warning", "sigma", "too far", 7)
    assert found.as_dict() == {"seq": 7, "severity": "warning", "code": "sigma", "message": "too far"}
    assert Finding("error", "battery", "empty").as_dict()["seq"] is None


def test_only_known_severities() -> None:
    assert set(SEVERITIES) == {"error", "warning"}
    with pytest.raises(InputError, match="severity 'fatal' is not one of"):
        Finding("fatal", "x", "y")


def test_errors_are_told_from_warnings() -> None:
    warning, error = Finding("warning", "a", "b"), Finding("error", "c", "d")
    assert not has_errors([]) and not has_errors([warning])
    assert has_errors([warning, error])
