"""Reading a mission file: TOML in, a checked :class:`~auvmission.config.MissionConfig` out.

:func:`load_config` reads the file, :func:`config_from_dict` turns parsed TOML into the section
dataclasses (unknown sections and keys, and values of the wrong type, are errors that name them
and say what is valid), :func:`config_to_dict` gives the configuration back as plain data for
reports. Tests: ``tests/test_config.py``.
"""

from __future__ import annotations

import dataclasses
import tomllib
import warnings
from pathlib import Path
from typing import Any

from auvmission.config import SECTIONS, MissionConfig
from auvmission.enums import LrcModel
from auvmission.errors import AuvMissionWarning, InputError
from auvmission.inputs import plain_parse_error, read_text

__all__ = ["config_from_dict", "config_to_dict", "load_config"]


def _float(where: str, value: float) -> float:
    """A TOML number as a float, refusing an integer too large for one."""
    try:
        return float(value)
    except OverflowError:  # an integer of hundreds of digits
        raise InputError(f"{where} is out of range: the integer is too large for a number") from None


def _pair(where: str, value: Any, refusal: str) -> tuple[float, float]:
    """A TOML list of two numbers as a pair of floats; ``refusal`` is the error otherwise."""
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    ):
        raise InputError(refusal)
    return (_float(where, value[0]), _float(where, value[1]))


def _coerce(section: str, key: str, value: Any, default: Any) -> Any:
    """Convert a TOML value to the type of the default, naming the key on failure."""
    where = f"[{section}] {key}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise InputError(f"{where} must be true or false, not {value!r}")
        return value
    if key == "angle_deg":
        if isinstance(value, str):
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f'{where} must be "auto" or a number of degrees, not {_shown(value)}')
        return _float(where, value)
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{where} must be a number, not {_shown(value)}")
        return _float(where, value)
    if isinstance(default, int):
        # a whole float is the number it writes (found by an audit: `iterations = 1e4` was
        # refused as "not a whole number, not 10000.0")
        if isinstance(value, float) and value.is_integer() and abs(value) <= 2.0**53:
            return int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{where} must be a whole number, not {_shown(value)}")
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise InputError(f"{where} must be a string, not {value!r}")
        return value
    if key == "cell_m":
        return _pair(where, value, f"{where} must be [along_track_m, cross_track_m]")
    if key == "launch":
        return _pair(where, value, f"{where} must be [lat, lon] in degrees")
    if key == "table":
        if not isinstance(value, list):
            raise InputError(f"{where} must be a list of [range_m, probability] rows")
        return tuple(_pair(where, row, f"{where} rows must be [range_m, probability]") for row in value)
    raise InputError(f"{where} has an unsupported value {value!r}")  # pragma: no cover


def _shown(value: Any) -> str:
    """A TOML value as the mission file writes it, for a message (a date as 1979-05-27, not
    ``datetime.date(1979, 5, 27)``).

    >>> import datetime
    >>> _shown(datetime.date(1979, 5, 27)), _shown("x"), _shown(True)
    ('a date or time (1979-05-27)', "'x'", 'true')
    """
    import datetime

    if isinstance(value, datetime.date | datetime.time):
        return f"a date or time ({value.isoformat()})"
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def config_from_dict(data: dict[str, Any]) -> MissionConfig:
    """Build a :class:`MissionConfig` from parsed TOML, rejecting unknown sections and keys."""
    sections: dict[str, Any] = {}
    for name, table in data.items():
        if name not in SECTIONS and not isinstance(table, dict):  # found by an audit: "section"
            raise InputError(
                f"key {name} is outside every section: give it under its section, one of "
                f"{', '.join(f'[{s}]' for s in SECTIONS)}"
            )
        if name not in SECTIONS:
            raise InputError(f"unknown section [{name}]: the mission file has {', '.join(SECTIONS)}")
        if not isinstance(table, dict):
            raise InputError(f"[{name}] must be a table of keys")
        cls = SECTIONS[name]
        defaults = {f.name: f for f in dataclasses.fields(cls)}
        values: dict[str, Any] = {}
        for key, value in table.items():
            if key not in defaults:
                raise InputError(f"unknown key [{name}] {key}: valid keys are {', '.join(defaults)}")
            default = cls().__getattribute__(key)
            values[key] = _coerce(name, key, value, default)
        sections[name] = cls(**values)
    config = MissionConfig(**sections)
    sensor = data.get("sensor", {})
    if isinstance(sensor, dict) and sensor.get("table") and config.sensor.lrc != LrcModel.TABLE:
        warnings.warn(
            f'[sensor] table is not used: it is read only with lrc = "table" (this file has lrc = '
            f'"{config.sensor.lrc}")',
            AuvMissionWarning,
            stacklevel=2,
        )
    return config


def load_config(path: str | Path | None) -> MissionConfig:
    """Read and check a mission file (TOML); ``None`` gives the documented defaults.

    Parameters
    ----------
    path
        The mission file, or None for the defaults (a small survey AUV with a sidescan sonar).

    Returns
    -------
    MissionConfig
        The frozen, checked configuration of every section.

    Raises
    ------
    InputError
        When the file cannot be read, is not TOML, or holds an unknown section or key or a value
        out of range; the message names the key and what is valid.

    Examples
    --------
    >>> config = load_config(None)
    >>> config.vehicle.profile, config.optimizer.objective
    ('ardusub', 'time')
    """
    if path is None:
        return MissionConfig()
    path = Path(path)
    text = read_text(path, what="TOML mission file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"mission file {path} is not valid TOML: {exc}") from None
    except (ValueError, RecursionError) as exc:  # integers of thousands of digits, deep nesting
        raise InputError(f"mission file {path} is not valid TOML: {plain_parse_error(exc)}") from None
    config = config_from_dict(data)
    bathy = config.survey.bathymetry
    if bathy and not Path(bathy).is_absolute():  # relative to the mission file
        config = config.replace("survey", bathymetry=str(path.parent / bathy))
    return config


def config_to_dict(config: MissionConfig) -> dict[str, Any]:
    """The configuration as plain data (for reports)."""
    return dataclasses.asdict(config)
