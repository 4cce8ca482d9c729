"""The mission file: a TOML document with the sections survey, vehicle, navigation, sensor,
requirements, optimizer, payload and campaign (the format of ``shared/scenarios/reference/mission.toml``).

Every section is a frozen dataclass that checks its own values; unknown sections and keys are
errors that name them. Keys left out take the documented defaults, which describe a small survey
AUV with a sidescan sonar.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auvmission.enums import (
    AltitudeFrame,
    LrcModel,
    NavigationModelKind,
    Objective,
    ObservationMode,
    Profile,
    SonarControl,
    SonarLegs,
    StartCorner,
)
from auvmission.errors import InputError
from auvmission.inputs import read_text
from auvmission.limits import MAX_MONTE_CARLO_SAMPLES, MAX_TABLE_ROWS

__all__ = [
    "ALTITUDE_FRAMES",
    "LRC_MODELS",
    "NAVIGATION_MODELS",
    "OBJECTIVES",
    "OBSERVATION_MODES",
    "PROFILES",
    "RANGES",
    "SONAR_CONTROLS",
    "SONAR_LEGS",
    "START_CORNERS",
    "CampaignConfig",
    "MissionConfig",
    "NavigationConfig",
    "OptimizerConfig",
    "PayloadConfig",
    "Range",
    "RequirementsConfig",
    "SensorConfig",
    "SurveyConfig",
    "VehicleConfig",
    "config_from_dict",
    "config_to_dict",
    "load_config",
]

# The valid names of each key, from :mod:`auvmission.enums` (kept here for the callers that
# import them from the mission file's module).
PROFILES = Profile.values()
LRC_MODELS = LrcModel.values()
OBSERVATION_MODES = ObservationMode.values()
NAVIGATION_MODELS = NavigationModelKind.values()
START_CORNERS = StartCorner.values()
SONAR_LEGS = SonarLegs.values()
SONAR_CONTROLS = SonarControl.values()
ALTITUDE_FRAMES = AltitudeFrame.values()
OBJECTIVES = Objective.values()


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
    if value == 2**63 - 1:
        return "2^63 - 1"
    return f"{value:g}".replace("e+0", "e").replace("e+", "e")


def _open(low: float, high: float) -> Range:
    return Range(low, high, low_open=True)


#: The range of every number of the mission file (the README's format table shows them).
RANGES: dict[str, dict[str, Range]] = {
    "survey": {
        "angle_deg": Range(-360.0, 360.0),
        "spacing_m": Range(0.5, 10_000.0),
        "edge_offset_m": Range(0.0, 10_000.0),
        "run_out_m": Range(0.0, 10_000.0),
        "depth_m": _open(0.0, 11_000.0),
        "altitude_m": Range(0.0, 1_000.0),
        "terrain_tolerance_m": Range(0.1, 1_000.0),
        "fence_margin_m": Range(0.0, 10_000.0),
    },
    "vehicle": {
        "speed_mps": Range(0.05, 20.0),
        "vertical_speed_mps": Range(0.01, 10.0),
        "surface_wait_s": Range(0.0, 86_400.0),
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


def _in_range(section: str, name: str, value: float, *, key: str | None = None) -> None:
    """Refuse a number outside its documented range, naming the key and the range."""
    valid = RANGES[section][key or name]
    if not valid.contains(value):
        raise InputError(f"[{section}] {name} = {value!r} is out of range: it must lie in {valid.text()}")


def _check_ranges(section: str, config: Any) -> None:
    for name in RANGES[section]:
        if hasattr(config, name) and name != "cell_m":
            value = getattr(config, name)
            if not isinstance(value, str):
                _in_range(section, name, value)


def _choice(section: str, name: str, value: str, valid: tuple[str, ...]) -> None:
    if value not in valid:
        raise InputError(f"[{section}] {name} = {value!r} is not valid: use one of {', '.join(valid)}")


@dataclass(frozen=True, slots=True)
class SurveyConfig:
    """The lawnmower pattern: direction, spacing, insets and depth.

    With ``altitude_m`` > 0 the vehicle flies that high above the seabed of ``bathymetry``:
    ``altitude_frame = "depth"`` writes depths, with waypoints added where the seabed departs from
    a leg's straight profile by more than ``terrain_tolerance_m``; ``"terrain"`` writes the
    waypoints as altitudes above the terrain (MAV_FRAME_GLOBAL_TERRAIN_ALT), followed by the
    vehicle's own rangefinder.
    """

    angle_deg: float | str = "auto"
    spacing_m: float = 25.0
    edge_offset_m: float = 5.0
    run_out_m: float = 0.0
    depth_m: float = 10.0
    start_corner: str = "sw"
    crs: str = ""
    bathymetry: str = ""
    bathymetry_crs: str = ""
    altitude_m: float = 0.0
    altitude_frame: str = "depth"
    terrain_tolerance_m: float = 2.0
    fence_margin_m: float = 50.0

    def __post_init__(self) -> None:
        if isinstance(self.angle_deg, str):
            if self.angle_deg != "auto":
                raise InputError(
                    f"[survey] angle_deg = {self.angle_deg!r} is not valid: "
                    'use "auto" or degrees clockwise from north'
                )
        _check_ranges("survey", self)
        if "\0" in self.bathymetry:
            raise InputError(f"[survey] bathymetry = {self.bathymetry!r} holds a NUL byte")
        if self.altitude_m > 0 and not self.bathymetry:
            raise InputError(
                "[survey] altitude_m needs a seabed: set [survey] bathymetry to a .asc or .csv grid"
            )
        _choice("survey", "start_corner", self.start_corner, START_CORNERS)
        _choice("survey", "altitude_frame", self.altitude_frame, ALTITUDE_FRAMES)
        if self.altitude_frame == AltitudeFrame.TERRAIN and not self.altitude_m > 0:
            raise InputError(
                '[survey] altitude_frame = "terrain" needs altitude_m > 0 (the height above the seabed)'
            )

    @property
    def follows_terrain(self) -> bool:
        """Waypoints written as altitudes above the seabed (frame 10)."""
        return self.altitude_frame == AltitudeFrame.TERRAIN


@dataclass(frozen=True, slots=True)
class VehicleConfig:
    """Speeds, surfacing wait, mission-item profile and the time and energy budgets."""

    speed_mps: float = 1.5
    vertical_speed_mps: float = 0.5
    surface_wait_s: float = 60.0
    profile: str = "ardusub"
    endurance_s: float = 4 * 3600.0
    hotel_power_w: float = 40.0
    propulsion_power_w: float = 80.0
    battery_wh: float = 600.0
    acceptance_radius_m: float = 2.0
    max_mission_items: int = 700
    max_depth_m: float = 100.0
    # the part of endurance_s and battery_wh kept back: a mission (a sortie) must fit in the rest
    reserve_fraction: float = 0.2

    def __post_init__(self) -> None:
        _check_ranges("vehicle", self)
        _choice("vehicle", "profile", self.profile, PROFILES)

    @property
    def usable_endurance_s(self) -> float:
        """The time a mission may take: ``endurance_s`` less the reserve."""
        return self.endurance_s * (1.0 - self.reserve_fraction)

    @property
    def usable_battery_wh(self) -> float:
        """The energy a mission may use: ``battery_wh`` less the reserve."""
        return self.battery_wh * (1.0 - self.reserve_fraction)


@dataclass(frozen=True, slots=True)
class NavigationConfig:
    """The horizontal navigation error model (per axis, 1-sigma).

    ``model = "ins"``: variance ``fix_sigma_m**2 + random_walk_m2ps * tau + drift_sigma_mps**2 *
    tau**2`` with tau the time since the last GPS fix. ``model = "lbl"``: a bounded acoustic fix,
    constant ``lbl_sigma_m`` with exponential correlation time ``correlation_time_s``.
    """

    fix_sigma_m: float = 1.0
    drift_sigma_mps: float = 0.01
    random_walk_m2ps: float = 0.0
    max_sigma_m: float = 10.0
    model: str = "ins"
    lbl_sigma_m: float = 2.0
    correlation_time_s: float = 60.0

    def __post_init__(self) -> None:
        _check_ranges("navigation", self)
        _choice("navigation", "model", self.model, NAVIGATION_MODELS)


@dataclass(frozen=True, slots=True)
class SensorConfig:
    """The sonar's lateral range curve l(r) and its geometry."""

    lrc: str = "inverse-cube"
    c: float = 2072.33
    max_range_m: float = 50.0
    nadir_gap_m: float = 2.0
    table: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        _choice("sensor", "lrc", self.lrc, LRC_MODELS)
        _check_ranges("sensor", self)
        if self.nadir_gap_m >= self.max_range_m:
            raise InputError(
                f"[sensor] nadir_gap_m = {self.nadir_gap_m} must be below max_range_m = {self.max_range_m}"
            )
        if self.lrc == LrcModel.TABLE:
            if len(self.table) < 2:
                raise InputError(
                    '[sensor] lrc = "table" needs table = [[range_m, probability], ...] '
                    "with at least two rows"
                )
            if len(self.table) > MAX_TABLE_ROWS:
                raise InputError(
                    f"[sensor] table has {len(self.table)} rows, more than the limit of {MAX_TABLE_ROWS}"
                )
            for row, (range_m, probability) in enumerate(self.table, start=1):
                _in_range("sensor", f"table row {row} range_m", range_m, key="table_range_m")
                _in_range("sensor", f"table row {row} probability", probability, key="table_probability")
            ranges = [r for r, _ in self.table]
            if any(b <= a for a, b in itertools.pairwise(ranges)):
                raise InputError("[sensor] table ranges must increase from row to row")


@dataclass(frozen=True, slots=True)
class RequirementsConfig:
    """D_min, the certainty C and the observation model used to evaluate P(Z >= D_min)."""

    dmin: float = 0.9
    certainty: float = 0.95
    observations: str = "correlated"
    max_min_ratio: float = 0.0025
    monte_carlo_samples: int = 2000

    def __post_init__(self) -> None:
        _check_ranges("requirements", self)
        _choice("requirements", "observations", self.observations, OBSERVATION_MODES)


@dataclass(frozen=True, slots=True)
class OptimizerConfig:
    """Simulated annealing over transect spacings (paper section 4.2)."""

    method: str = "anneal"
    max_overlap: float = 0.6
    iterations: int = 3000
    seed: int = 1
    cell_m: tuple[float, float] = (5.0, 1.0)
    initial_temperature: float = 1.0
    min_temperature: float = 1e-3
    cooling: float = 0.995
    sonar_legs: str = "parallel"
    max_cell_evaluations: float = 5e7
    # what the search minimises: "time" (the shortest mission meeting the requirement, then the
    # least energy) or "certainty" (the paper's objective: fewest cells below C, then mean P)
    objective: str = "time"

    def __post_init__(self) -> None:
        _choice("optimizer", "method", self.method, ("anneal", "none"))
        _check_ranges("optimizer", self)
        if len(self.cell_m) != 2:
            raise InputError("[optimizer] cell_m must be [along_track_m, cross_track_m]")
        for name, value in zip(("along-track", "cross-track"), self.cell_m, strict=True):
            _in_range("optimizer", f"cell_m {name}", value, key="cell_m")
        if not self.min_temperature < self.initial_temperature:
            raise InputError(
                f"[optimizer] min_temperature = {self.min_temperature!r} must be below "
                f"initial_temperature = {self.initial_temperature!r}"
            )
        _choice("optimizer", "sonar_legs", self.sonar_legs, SONAR_LEGS)
        _choice("optimizer", "objective", self.objective, OBJECTIVES)


@dataclass(frozen=True, slots=True)
class PayloadConfig:
    """How the mission switches the sonar's logging: DO_SET_RELAY or DO_SET_SERVO commands that
    bracket every sonar leg (``sonar_control``), or none."""

    sonar_control: str = "none"
    relay: int = 0
    servo_channel: int = 9
    pwm_on: int = 1900
    pwm_off: int = 1100

    def __post_init__(self) -> None:
        _choice("payload", "sonar_control", self.sonar_control, SONAR_CONTROLS)
        _check_ranges("payload", self)
        if self.pwm_on == self.pwm_off:
            raise InputError("[payload] pwm_on and pwm_off must differ")

    def logging_switch(self, command: int, param1: float, param2: float) -> str | None:
        """What a DO_SET_RELAY (181) or DO_SET_SERVO (183) command does to the sonar's logging:
        ``"on"``, ``"off"``, ``"toggle"`` (relay param2 = 2), or None when it is not the sonar's
        relay or servo channel (or ``sonar_control = "none"``)."""
        if self.sonar_control == SonarControl.RELAY and command == 181 and param1 == self.relay:
            return {0.0: "off", 1.0: "on", 2.0: "toggle"}.get(param2)
        if self.sonar_control == SonarControl.SERVO and command == 183 and param1 == self.servo_channel:
            return "on" if abs(param2 - self.pwm_on) < abs(param2 - self.pwm_off) else "off"
        return None


@dataclass(frozen=True, slots=True)
class CampaignConfig:
    """A large area flown as several sorties (see :mod:`auvmission.campaign`).

    ``launch`` is the (lat, lon) every sortie starts from and returns to (None: each sortie
    starts at its first waypoint, no transit); ``transit_speed_mps`` the speed of those transits
    (0: the vehicle's ``speed_mps``); ``turnaround_s`` the time between two sorties of one vehicle
    (recovery, battery swap, data download).
    """

    vehicles: int = 1
    launch: tuple[float, float] | None = None
    transit_speed_mps: float = 0.0
    turnaround_s: float = 1800.0

    def __post_init__(self) -> None:
        _check_ranges("campaign", self)
        if self.launch is not None:
            lat, lon = self.launch
            if not (
                math.isfinite(lat) and -90.0 <= lat <= 90.0 and math.isfinite(lon) and -180.0 <= lon <= 360.0
            ):
                raise InputError(
                    f"[campaign] launch = [{lat!r}, {lon!r}] is out of range: [lat, lon] with lat in "
                    "[-90, 90] and lon in [-180, 360]"
                )

    def transit_mps(self, vehicle: VehicleConfig) -> float:
        """The transit speed, m/s."""
        return self.transit_speed_mps or vehicle.speed_mps


@dataclass(frozen=True, slots=True)
class MissionConfig:
    """A whole mission file."""

    survey: SurveyConfig = field(default_factory=SurveyConfig)
    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    requirements: RequirementsConfig = field(default_factory=RequirementsConfig)
    optimizer: OptimizerConfig = field(default_factory=OptimizerConfig)
    payload: PayloadConfig = field(default_factory=PayloadConfig)
    campaign: CampaignConfig = field(default_factory=CampaignConfig)

    def __post_init__(self) -> None:
        if self.optimizer.sonar_legs == SonarLegs.LOGGED and self.payload.sonar_control == SonarControl.NONE:
            raise InputError(
                '[optimizer] sonar_legs = "logged" needs [payload] sonar_control = "relay" or "servo" '
                "(which commands switch the sonar)"
            )

    def replace(self, section: str, **changes: Any) -> MissionConfig:
        """Return a copy with keys of one section changed (validated again)."""
        current = getattr(self, section)
        return dataclasses.replace(self, **{section: dataclasses.replace(current, **changes)})


_SECTIONS: dict[str, type] = {
    "survey": SurveyConfig,
    "vehicle": VehicleConfig,
    "navigation": NavigationConfig,
    "sensor": SensorConfig,
    "requirements": RequirementsConfig,
    "optimizer": OptimizerConfig,
    "payload": PayloadConfig,
    "campaign": CampaignConfig,
}


def _float(where: str, value: float) -> float:
    try:
        return float(value)
    except OverflowError:  # an integer of hundreds of digits
        raise InputError(f"{where} is out of range: the integer is too large for a number") from None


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
            raise InputError(f'{where} must be "auto" or a number of degrees, not {value!r}')
        return _float(where, value)
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{where} must be a number, not {value!r}")
        return _float(where, value)
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{where} must be a whole number, not {value!r}")
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise InputError(f"{where} must be a string, not {value!r}")
        return value
    if key == "cell_m":
        if (
            not isinstance(value, list)
            or len(value) != 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        ):
            raise InputError(f"{where} must be [along_track_m, cross_track_m]")
        return (_float(where, value[0]), _float(where, value[1]))
    if key == "launch":
        if (
            not isinstance(value, list)
            or len(value) != 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        ):
            raise InputError(f"{where} must be [lat, lon] in degrees")
        return (_float(where, value[0]), _float(where, value[1]))
    if key == "table":
        rows = []
        if not isinstance(value, list):
            raise InputError(f"{where} must be a list of [range_m, probability] rows")
        for row in value:
            if (
                not isinstance(row, list)
                or len(row) != 2
                or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in row)
            ):
                raise InputError(f"{where} rows must be [range_m, probability]")
            rows.append((_float(where, row[0]), _float(where, row[1])))
        return tuple(rows)
    raise InputError(f"{where} has an unsupported value {value!r}")  # pragma: no cover


def config_from_dict(data: dict[str, Any]) -> MissionConfig:
    """Build a :class:`MissionConfig` from parsed TOML, rejecting unknown sections and keys."""
    sections: dict[str, Any] = {}
    for name, table in data.items():
        if name not in _SECTIONS:
            raise InputError(f"unknown section [{name}]: the mission file has {', '.join(_SECTIONS)}")
        if not isinstance(table, dict):
            raise InputError(f"[{name}] must be a table of keys")
        cls = _SECTIONS[name]
        defaults = {f.name: f for f in dataclasses.fields(cls)}
        values: dict[str, Any] = {}
        for key, value in table.items():
            if key not in defaults:
                raise InputError(f"unknown key [{name}] {key}: valid keys are {', '.join(defaults)}")
            default = cls().__getattribute__(key)
            values[key] = _coerce(name, key, value, default)
        sections[name] = cls(**values)
    return MissionConfig(**sections)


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
    text = read_text(path, what="mission file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"mission file {path} is not valid TOML: {exc}") from None
    except (ValueError, RecursionError) as exc:  # integers of thousands of digits, deep nesting
        raise InputError(f"mission file {path} is not valid TOML: {exc}") from None
    config = config_from_dict(data)
    bathy = config.survey.bathymetry
    if bathy and not Path(bathy).is_absolute():  # relative to the mission file
        config = config.replace("survey", bathymetry=str(path.parent / bathy))
    return config


def config_to_dict(config: MissionConfig) -> dict[str, Any]:
    """The configuration as plain data (for reports)."""
    return dataclasses.asdict(config)
