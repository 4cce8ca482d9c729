"""What the mission file readers and writers share: the check of every field read from a JSON
mission (type, finiteness, range), the checked mission item, the JSON parse that refuses NaN,
Infinity and deep nesting, and :class:`ConversionLoss`."""

from __future__ import annotations

import json
import math
from typing import Any

from auvmission.errors import InputError
from auvmission.items import (
    MissionItem,
)

__all__ = [
    "ConversionLoss",
    "checked_item",
    "json_float_or_none",
    "json_int",
    "json_kind",
    "json_number",
    "json_param",
    "parse_json",
]


class ConversionLoss(InputError):
    """A mission cannot be written in the asked format without changing what it means."""


def json_number(value: Any, name: str, where: str, *, allow_null: bool = False) -> float:
    """A finite JSON number (``null`` -> NaN when allowed); bools are not numbers."""
    if value is None and allow_null:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{where}: {name} must be a number, not {json_kind(value)}")
    if isinstance(value, int) and abs(value) > 1e300:
        raise InputError(f"{where}: {name} is too large")
    if not math.isfinite(value):
        raise InputError(f"{where}: {name} must be finite")
    return float(value)


def json_float_or_none(value: Any) -> float | None:
    """A JSON number as a float, or None when it is no number (a bool, a string, null) or one no
    float holds (an integer of hundreds of digits): for the fields that are only compared.

    >>> json_float_or_none(2), json_float_or_none(True), json_float_or_none(10**400)
    (2.0, None, None)
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    try:
        return float(value)
    except OverflowError:  # found by an audit: a 401-digit Altitude reached the last-resort handler
        return None


def json_int(value: Any, name: str, where: str, lo: int, hi: int) -> int:
    """A JSON field that must be a whole number in [lo, hi] (``where``: the file and item).

    >>> json_int(3.0, "frame", "m.plan item 1", 0, 255)
    3
    """
    number = json_number(value, name, where)
    if not number.is_integer() or not lo <= number <= hi:
        raise InputError(f"{where}: {name} {value!r} is not a whole number in [{lo}, {hi}]")
    return int(number)


def json_kind(value: Any) -> str:
    """The JSON type of a value, in words, for a message (``null``, ``true``, ``an object``, ...)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    names: dict[type, str] = {dict: "an object", list: "an array", str: "a string"}
    return names.get(type(value), repr(value)[:20])


def checked_item(where: str, *args: Any, **kwargs: Any) -> MissionItem:
    """A MissionItem whose own checks name the file and line or item."""
    try:
        return MissionItem(*args, **kwargs)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def json_param(value: float) -> float | None:
    """A param as a ``.plan`` (or GeoJSON) holds it: NaN ("unchanged") is ``null``."""
    return None if math.isnan(value) else value


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def parse_json(text: str, source: str) -> Any:
    """A JSON mission document; NaN and Infinity (not JSON) and a nesting too deep to parse are
    one :class:`InputError` naming ``source``.

    >>> parse_json("[1, NaN]", "m.plan")
    Traceback (most recent call last):
    ...
    auvmission.errors.InputError: m.plan is not valid JSON: NaN is not JSON
    """
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise InputError(f"{source} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    except (ValueError, RecursionError) as exc:
        raise InputError(f"{source} is not valid JSON: {exc}") from None
