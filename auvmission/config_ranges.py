"""The valid values of every number of the mission file, and the checks that name them.

:data:`RANGES` gives each key of each section its :class:`Range` (the README's format table shows
them); :func:`check_ranges`, :func:`in_range` and :func:`choice` refuse a value with an
:class:`~auvmission.errors.InputError` naming the key and what is valid. The section dataclasses of
:mod:`auvmission.config` call them in ``__post_init__``. Tests: ``tests/test_config_ranges.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from auvmission.errors import InputError
from auvmission.limits import MAX_MONTE_CARLO_SAMPLES

__all__ = ["RANGES", "Range", "check_ranges", "choice", "in_range"]


@dataclass(frozen=True, slots=True)
class Range:
    """The valid values of a number of the mission file: finite, between ``low`` and ``high``.

    >>> Range(0.0, 1.0, low_open=True).text()
    '(0, 1]'
    """

    low: float
    high: float
    low_open: bool = False
    high_open: bool = False

    def contains(self, value: float) -> bool:
        if not isinstance(value, int) and not math.isfinite(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def text(self) -> str:
        low = ("(" if self.low_open else "[") + _number(self.low)
        return f"{low}, {_number(self.high)}{')' if self.high_open else ']'}"


def _number(value: float) -> str:
    """A bound as the README writes it (``1e6``, ``2^63 - 1``)."""
    if value == 2**63 - 1:
        return "2^63 - 1"
    return f"{value:g}".replace("e+0", "e").replace("e+", "e")


def _open(low: float, high: float) -> Range:
    """``(low, high]``."""
    return Range(low, high, low_open=True)


#: The range of every number of the mission file (the README's format table shows them).
RANGES: dict[str, dict[str, Range]] = {
    "survey": {
        "angle_deg": Range(-360.0, 360.0),
        "spacing_m": Range(0.5, 10_000.0),
        "edge_offset_m": Range(0.0, 10_000.0),
        "run_out_m": Range(0.0, 10_000.0),
        "surfacing_overlap_m": Range(0.0, 1_000.0),
        "cover_ends_m": Range(0.0, 10_000.0),
        "depth_m": _open(0.0, 11_000.0),
        "altitude_m": Range(0.0, 1_000.0),
        "terrain_tolerance_m": Range(0.1, 1_000.0),
        "fence_margin_m": Range(0.0, 10_000.0),
        "no_go_margin_m": Range(0.0, 1_000.0),
    },
    "vehicle": {
        "speed_mps": Range(0.05, 20.0),
        "vertical_speed_mps": Range(0.01, 10.0),
        "surface_wait_s": _open(0.0, 86_400.0),  # a fix takes time: a 0 s hold fixes nothing
        "endurance_s": _open(0.0, 3.2e7),
        "hotel_power_w": Range(0.0, 1e6),
        "propulsion_power_w": Range(0.0, 1e6),
        "battery_wh": _open(0.0, 1e9),
        "acceptance_radius_m": _open(0.0, 1_000.0),
        "max_mission_items": Range(0, 65_535),
        "max_depth_m": _open(0.0, 11_000.0),
        "reserve_fraction": Range(0.0, 1.0, high_open=True),
    },
    "navigation": {
        "fix_sigma_m": Range(0.0, 1_000.0),
        "drift_sigma_mps": Range(0.0, 10.0),
        "random_walk_m2ps": Range(0.0, 10_000.0),
        "max_sigma_m": _open(0.0, 10_000.0),
        "lbl_sigma_m": Range(0.0, 1_000.0),
        "correlation_time_s": _open(0.0, 1e7),
    },
    "sensor": {
        "c": _open(0.0, 1e9),
        "max_range_m": _open(0.0, 10_000.0),
        "nadir_gap_m": Range(0.0, 10_000.0),
        "table_range_m": Range(0.0, 10_000.0),
        "table_probability": Range(0.0, 1.0),
    },
    "requirements": {
        "dmin": Range(0.0, 1.0, low_open=True, high_open=True),
        "certainty": Range(0.0, 1.0, low_open=True, high_open=True),
        "max_min_ratio": Range(0.0, 1.0),
        "monte_carlo_samples": Range(1, MAX_MONTE_CARLO_SAMPLES),
    },
    "optimizer": {
        "max_overlap": Range(0.0, 1.0, high_open=True),
        "iterations": Range(0, 10_000_000),
        "seed": Range(0, 2**63 - 1),
        "cell_m": Range(0.1, 10_000.0),
        "initial_temperature": _open(0.0, 1e6),
        "min_temperature": _open(0.0, 1e6),
        "cooling": Range(0.0, 1.0, low_open=True, high_open=True),
        "max_cell_evaluations": Range(0.0, 1e15),
    },
    "payload": {
        "relay": Range(0, 15),
        "servo_channel": Range(1, 32),
        "pwm_on": Range(500, 2500),
        "pwm_off": Range(500, 2500),
    },
    "campaign": {
        "vehicles": Range(1, 1000),
        "transit_speed_mps": Range(0.0, 20.0),
        "turnaround_s": Range(0.0, 1e7),
    },
}


def in_range(section: str, name: str, value: float, *, key: str | None = None) -> None:
    """Refuse a number outside its documented range, naming the key and the range."""
    valid = RANGES[section][key or name]
    if not valid.contains(value):
        raise InputError(f"[{section}] {name} = {value!r} is out of range: it must lie in {valid.text()}")


def check_ranges(section: str, config: Any) -> None:
    """Refuse any number of a section's dataclass outside its range (``cell_m``, a pair, is
    checked by its section)."""
    for name in RANGES[section]:
        if hasattr(config, name) and name != "cell_m":
            value = getattr(config, name)
            if not isinstance(value, str):
                in_range(section, name, value)


def choice(section: str, name: str, value: str, valid: tuple[str, ...]) -> None:
    """Refuse a name that is not one of ``valid``, listing the valid ones."""
    if value not in valid:
        raise InputError(f"[{section}] {name} = {value!r} is not valid: use one of {', '.join(valid)}")
