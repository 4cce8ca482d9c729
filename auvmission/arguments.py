"""The checks of a public verb's arguments, in the library's own error.

A script calls the verbs with whatever it holds; a wrong type or a value out of range is refused
here in one :class:`~auvmission.errors.InputError` naming the argument, instead of a ``TypeError``
from deep inside numpy, or a map computed from a negative sample count. The command line's
options are checked by click before they reach the verbs, so these checks hold for scripts.
Tests: ``tests/test_arguments.py``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import Any

from auvmission.errors import InputError

__all__ = ["instance_of", "one_of", "positive_number", "whole_number"]


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def whole_number(value: Any, name: str, low: int, high: int | None = None, *, why: str = "") -> int:
    """``value`` as an int when it is a whole number (not a bool) from ``low`` to ``high``
    (``why``: the reason for the range, said when a number is outside it).

    >>> whole_number(3, "runs", 1, 10)
    3
    >>> whole_number(2.5, "runs", 1, 10)
    Traceback (most recent call last):
    ...
    auvmission.errors.InputError: runs must be a whole number from 1 to 10, not 2.5
    """
    span = f"from {low:,} to {high:,}" if high is not None else f">= {low:,}"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InputError(f"{name} must be a whole number {span}, not {_shown(value)}")
    number = int(value)
    if number < low or (high is not None and number > high):
        because = f" ({why})" if why else ""
        raise InputError(f"{name} = {number:,} is outside the whole numbers {span}{because}")
    return number


def positive_number(value: Any, name: str, unit: str = "") -> float:
    """``value`` as a float when it is a finite number above 0 (not a bool).

    >>> positive_number(1.5, "cruise_speed_mps", "m/s")
    1.5
    >>> positive_number(0, "cruise_speed_mps", "m/s")
    Traceback (most recent call last):
    ...
    auvmission.errors.InputError: cruise_speed_mps must be a finite number above 0 m/s, not 0
    """
    ok = not isinstance(value, bool) and isinstance(value, numbers.Real)
    if not ok or not math.isfinite(float(value)) or float(value) <= 0:
        what = f"above 0 {unit}" if unit else "above 0"
        raise InputError(f"{name} must be a finite number {what}, not {_shown(value)}")
    return float(value)


def one_of(value: Any, name: str, choices: Iterable[str]) -> str:
    """``value`` when it is one of ``choices`` (strings).

    >>> one_of("all", "sonar_mode", ("parallel", "all", "logged"))
    'all'
    >>> one_of("ALL", "sonar_mode", ("parallel", "all", "logged"))
    Traceback (most recent call last):
    ...
    auvmission.errors.InputError: sonar_mode 'ALL' is not one of parallel, all, logged
    """
    names = tuple(choices)
    if not isinstance(value, str) or value not in names:
        raise InputError(f"{name} {_shown(value)} is not one of {', '.join(names)}")
    return value


def instance_of(value: Any, name: str, kind: type | tuple[type, ...], what: str) -> None:
    """Refuse ``value`` unless it is a ``kind``; ``what`` says what is wanted, in words.

    >>> instance_of("area.geojson", "area", dict, "a mapping (read one with read_area)")
    Traceback (most recent call last):
    ...
    auvmission.errors.InputError: area must be a mapping (read one with read_area), not a str
    """
    if not isinstance(value, kind):
        raise InputError(f"{name} must be {what}, not a {type(value).__name__}")
