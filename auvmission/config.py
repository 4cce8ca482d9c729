"""The mission file: a TOML document with the sections survey, vehicle, navigation, sensor,
requirements and optimizer (the format of ``shared/scenarios/reference/mission.toml``).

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

from auvmission.errors import InputError

PROFILES = ("ardusub", "generic")
LRC_MODELS = ("inverse-cube", "definite-range", "table")
OBSERVATION_MODES = ("correlated", "independent", "monte-carlo")
NAVIGATION_MODELS = ("ins", "lbl")
START_CORNERS = ("sw", "se", "nw", "ne")
SONAR_LEGS = ("parallel", "all")
OBJECTIVES = ("time", "certainty")


def _positive(section: str, name: str, value: float, *, allow_zero: bool = False) -> None:
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise InputError(f"[{section}] {name} = {value!r} is out of range: it must be {bound}")


def _choice(section: str, name: str, value: str, valid: tuple[str, ...]) -> None:
    if value not in valid:
        raise InputError(f"[{section}] {name} = {value!r} is not valid: use one of {', '.join(valid)}")


@dataclass(frozen=True, slots=True)
class SurveyConfig:
    """The lawnmower pattern: direction, spacing, insets and depth."""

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

    def __post_init__(self) -> None:
        if isinstance(self.angle_deg, str):
            if self.angle_deg != "auto":
                raise InputError(
                    f"[survey] angle_deg = {self.angle_deg!r} is not valid: "
                    'use "auto" or degrees clockwise from north'
                )
        elif not math.isfinite(self.angle_deg):
            raise InputError('[survey] angle_deg must be a finite number of degrees or "auto"')
        _positive("survey", "spacing_m", self.spacing_m)
        _positive("survey", "edge_offset_m", self.edge_offset_m, allow_zero=True)
        _positive("survey", "run_out_m", self.run_out_m, allow_zero=True)
        _positive("survey", "depth_m", self.depth_m)
        _positive("survey", "altitude_m", self.altitude_m, allow_zero=True)
        if self.altitude_m > 0 and not self.bathymetry:
            raise InputError(
                "[survey] altitude_m needs a seabed: set [survey] bathymetry to a .asc or .csv grid"
            )
        _choice("survey", "start_corner", self.start_corner, START_CORNERS)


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

    def __post_init__(self) -> None:
        for name in ("speed_mps", "vertical_speed_mps", "endurance_s", "battery_wh", "acceptance_radius_m"):
            _positive("vehicle", name, getattr(self, name))
        for name in ("surface_wait_s", "hotel_power_w", "propulsion_power_w"):
            _positive("vehicle", name, getattr(self, name), allow_zero=True)
        _choice("vehicle", "profile", self.profile, PROFILES)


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
        for name in ("fix_sigma_m", "drift_sigma_mps", "random_walk_m2ps", "lbl_sigma_m"):
            _positive("navigation", name, getattr(self, name), allow_zero=True)
        _positive("navigation", "max_sigma_m", self.max_sigma_m)
        _positive("navigation", "correlation_time_s", self.correlation_time_s)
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
        _positive("sensor", "c", self.c)
        _positive("sensor", "max_range_m", self.max_range_m)
        _positive("sensor", "nadir_gap_m", self.nadir_gap_m, allow_zero=True)
        if self.nadir_gap_m >= self.max_range_m:
            raise InputError(
                f"[sensor] nadir_gap_m = {self.nadir_gap_m} must be below max_range_m = {self.max_range_m}"
            )
        if self.lrc == "table":
            if len(self.table) < 2:
                raise InputError(
                    '[sensor] lrc = "table" needs table = [[range_m, probability], ...] '
                    "with at least two rows"
                )
            ranges = [r for r, _ in self.table]
            if any(b <= a for a, b in itertools.pairwise(ranges)) or ranges[0] < 0:
                raise InputError("[sensor] table ranges must start at >= 0 and increase")
            if any(not 0.0 <= p <= 1.0 for _, p in self.table):
                raise InputError("[sensor] table probabilities must lie in [0, 1]")


@dataclass(frozen=True, slots=True)
class RequirementsConfig:
    """D_min, the certainty C and the observation model used to evaluate P(Z >= D_min)."""

    dmin: float = 0.9
    certainty: float = 0.95
    observations: str = "correlated"
    max_min_ratio: float = 0.0025
    monte_carlo_samples: int = 2000

    def __post_init__(self) -> None:
        if not 0.0 < self.dmin < 1.0:
            raise InputError(f"[requirements] dmin = {self.dmin} must lie in (0, 1)")
        if not 0.0 < self.certainty < 1.0:
            raise InputError(f"[requirements] certainty = {self.certainty} must lie in (0, 1)")
        if not 0.0 <= self.max_min_ratio <= 1.0:
            raise InputError(f"[requirements] max_min_ratio = {self.max_min_ratio} must lie in [0, 1]")
        if self.monte_carlo_samples < 1:
            raise InputError("[requirements] monte_carlo_samples must be >= 1")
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
        if not 0.0 <= self.max_overlap < 1.0:
            raise InputError(f"[optimizer] max_overlap = {self.max_overlap} must lie in [0, 1)")
        if self.iterations < 0:
            raise InputError("[optimizer] iterations must be >= 0")
        if len(self.cell_m) != 2 or any(not (v > 0 and math.isfinite(v)) for v in self.cell_m):
            raise InputError("[optimizer] cell_m must be [along_track_m, cross_track_m], both > 0")
        if not 0.0 < self.min_temperature < self.initial_temperature:
            raise InputError("[optimizer] min_temperature must lie in (0, initial_temperature)")
        if not 0.0 < self.cooling < 1.0:
            raise InputError(f"[optimizer] cooling = {self.cooling} must lie in (0, 1)")
        _choice("optimizer", "sonar_legs", self.sonar_legs, SONAR_LEGS)
        if not self.max_cell_evaluations >= 0:
            raise InputError("[optimizer] max_cell_evaluations must be >= 0 (0: no limit)")
        _choice("optimizer", "objective", self.objective, OBJECTIVES)


@dataclass(frozen=True, slots=True)
class MissionConfig:
    """A whole mission file."""

    survey: SurveyConfig = field(default_factory=SurveyConfig)
    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    requirements: RequirementsConfig = field(default_factory=RequirementsConfig)
    optimizer: OptimizerConfig = field(default_factory=OptimizerConfig)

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
}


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
        return float(value)
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{where} must be a number, not {value!r}")
        return float(value)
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
        return (float(value[0]), float(value[1]))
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
            rows.append((float(row[0]), float(row[1])))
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
    """Read a mission file; ``None`` gives the documented defaults."""
    if path is None:
        return MissionConfig()
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read mission file {path}: {exc.strerror or exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"mission file {path} is not valid TOML: {exc}") from None
    config = config_from_dict(data)
    bathy = config.survey.bathymetry
    if bathy and not Path(bathy).is_absolute():  # relative to the mission file
        config = config.replace("survey", bathymetry=str(path.parent / bathy))
    return config


def config_to_dict(config: MissionConfig) -> dict[str, Any]:
    """The configuration as plain data (for reports)."""
    return dataclasses.asdict(config)
