"""auvmission.config_ranges: every range is well formed, its text is what the errors show, and the
checks refuse the values just outside it."""

from __future__ import annotations

import math

import pytest

from auvmission.config_ranges import RANGES, Range, check_ranges, choice, in_range
from auvmission.errors import InputError


@pytest.mark.parametrize(
    ("valid", "text", "inside", "outside"),
    [
        (Range(0.0, 1.0), "[0, 1]", (0.0, 1.0), (-1e-9, 1.0 + 1e-9, math.nan, math.inf)),
        (Range(0.0, 1.0, low_open=True, high_open=True), "(0, 1)", (0.5,), (0.0, 1.0)),
        (Range(0, 2**63 - 1), "[0, 2^63 - 1]", (0, 2**63 - 1), (-1, 2**63)),
        (Range(0.0, 1e6, low_open=True), "(0, 1e6]", (1e6,), (0.0,)),
    ],
    ids=["closed", "open", "int64", "exponent"],
)
def test_a_range_contains_what_its_text_says(
    valid: Range, text: str, inside: tuple[float, ...], outside: tuple[float, ...]
) -> None:
    assert valid.text() == text
    assert all(valid.contains(v) for v in inside)
    assert not any(valid.contains(v) for v in outside)


def test_every_range_is_well_formed() -> None:
    for section, keys in RANGES.items():
        for key, valid in keys.items():
            assert valid.low < valid.high, (section, key)


def test_the_checks_name_the_key_and_what_is_valid() -> None:
    with pytest.raises(
        InputError, match=r"^\[vehicle\] speed_mps = 0\.0 is out of range: it must lie in \[0\.05, 20\]$"
    ):
        in_range("vehicle", "speed_mps", 0.0)
    with pytest.raises(InputError, match=r"\[sensor\] row 3 = 2\.0 .* \[0, 1\]"):
        in_range("sensor", "row 3", 2.0, key="table_probability")
    with pytest.raises(InputError, match=r"\[survey\] start_corner = 'up' is not valid: use one of sw, se"):
        choice("survey", "start_corner", "up", ("sw", "se"))


def test_check_ranges_reads_every_ranged_field() -> None:
    class Vehicle:
        speed_mps = 1.0
        battery_wh = 0.0  # (0, 1e9]: refused

    with pytest.raises(InputError, match="battery_wh"):
        check_ranges("vehicle", Vehicle())
    Vehicle.battery_wh = 1.0
    check_ranges("vehicle", Vehicle())
