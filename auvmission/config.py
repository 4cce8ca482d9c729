"""The mission file: a TOML document with the sections survey, vehicle, navigation, sensor,
requirements, optimizer, payload and campaign (the format of ``samples/reference/mission.toml``).

Every section is a frozen dataclass that checks its own values (against the ranges of
:mod:`auvmission.config_ranges`). Keys left out take the documented defaults, which describe a
small survey AUV with a sidescan sonar. Reading the TOML (unknown sections and keys are errors that
name them) is :mod:`auvmission.config_file`'s.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from typing import Any

from auvmission.config_ranges import check_ranges, choice, in_range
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
from auvmission.limits import MAX_TABLE_ROWS

__all__ = [
    "ALTITUDE_FRAMES",
    "LRC_MODELS",
    "NAVIGATION_MODELS",
    "OBJECTIVES",
    "OBSERVATION_MODES",
    "PROFILES",
    "SECTIONS",
    "SONAR_CONTROLS",
    "SONAR_LEGS",
    "START_CORNERS",
    "CampaignConfig",
    "MissionConfig",
    "NavigationConfig",
    "OptimizerConfig",
    "PayloadConfig",
    "RequirementsConfig",
    "SensorConfig",
    "SurveyConfig",
    "VehicleConfig",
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
    surfacing_overlap_m: float = 0.0
    cover_ends_m: float = 25.0
    depth_m: float = 10.0
    start_corner: str = "sw"
    crs: str = ""
    bathymetry: str = ""
    bathymetry_crs: str = ""
    altitude_m: float = 0.0
    altitude_frame: str = "depth"
    terrain_tolerance_m: float = 2.0
    fence_margin_m: float = 50.0
    no_go_margin_m: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.angle_deg, str):
            if self.angle_deg != "auto":
                raise InputError(
                    f"[survey] angle_deg = {self.angle_deg!r} is not valid: "
                    'use "auto" or degrees clockwise from north'
                )
        check_ranges("survey", self)
        if "\0" in self.bathymetry:
            raise InputError(f"[survey] bathymetry = {self.bathymetry!r} holds a NUL byte")
        if self.altitude_m > 0 and not self.bathymetry:
            raise InputError(
                "[survey] altitude_m needs a seabed: set [survey] bathymetry to a .asc or .csv grid"
            )
        choice("survey", "start_corner", self.start_corner, START_CORNERS)
        choice("survey", "altitude_frame", self.altitude_frame, ALTITUDE_FRAMES)
        if self.altitude_frame == AltitudeFrame.TERRAIN and not self.altitude_m > 0:
            raise InputError(
                '[survey] altitude_frame = "terrain" needs altitude_m > 0 (the height above the seabed)'
            )
        if 0.0 < self.surfacing_overlap_m < MIN_SURFACING_OVERLAP_M:
            # found by an audit: an overlap of a millimetre was decided by the files' rounding
            raise InputError(
                f"[survey] surfacing_overlap_m = {self.surfacing_overlap_m:g} is too short to be flown: "
                f"give 0 (none) or at least {MIN_SURFACING_OVERLAP_M:g} m"
            )
        if self.surfacing_overlap_m > 0 and self.altitude_m > 0:
            # found by an audit: the way on and back is flown at one depth, below the seabed on a slope
            raise InputError(
                "[survey] surfacing_overlap_m is not built for terrain following (altitude_m > 0): the "
                "way past a surfacing and back is flown at one depth, which a sloping seabed may rise "
                "above; give surfacing_overlap_m = 0 or altitude_m = 0"
            )

    @property
    def follows_terrain(self) -> bool:
        """Waypoints written as altitudes above the seabed (frame 10)."""
        return self.altitude_frame == AltitudeFrame.TERRAIN


#: The shortest ``[survey] surfacing_overlap_m`` but 0: shorter ones are not flown apart from none.
MIN_SURFACING_OVERLAP_M = 0.1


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
        check_ranges("vehicle", self)
        choice("vehicle", "profile", self.profile, PROFILES)
        if self.profile == "ardusub" and self.hold_s > 65535:  # AP_Mission keeps a hold in a uint16
            raise InputError(
                f"[vehicle] surface_wait_s = {self.surface_wait_s!r} is longer than the 65,535 s an "
                'ArduSub hold can be ([vehicle] profile = "ardusub")'
            )

    @property
    def usable_endurance_s(self) -> float:
        """The time a mission may take: ``endurance_s`` less the reserve."""
        return self.endurance_s * (1.0 - self.reserve_fraction)

    @property
    def usable_battery_wh(self) -> float:
        """The energy a mission may use: ``battery_wh`` less the reserve."""
        return self.battery_wh * (1.0 - self.reserve_fraction)

    @property
    def hold_s(self) -> float:
        """The surfacing's hold a plan writes and flies: ``surface_wait_s``, rounded up to whole
        seconds for ArduSub, whose mission library keeps a hold time in whole seconds (found by
        an audit: a wait of 45.5 s was written as such, and the vehicle held 45 s).

        >>> VehicleConfig(surface_wait_s=45.5).hold_s
        46.0
        >>> VehicleConfig(surface_wait_s=45.5, profile="generic").hold_s
        45.5
        """
        if self.profile == "ardusub":
            return float(math.ceil(self.surface_wait_s - 1e-9))
        return self.surface_wait_s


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
        check_ranges("navigation", self)
        choice("navigation", "model", self.model, NAVIGATION_MODELS)


@dataclass(frozen=True, slots=True)
class SensorConfig:
    """The sonar's lateral range curve l(r) and its geometry."""

    lrc: str = "inverse-cube"
    c: float = 2072.33
    max_range_m: float = 50.0
    nadir_gap_m: float = 2.0
    table: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        choice("sensor", "lrc", self.lrc, LRC_MODELS)
        check_ranges("sensor", self)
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
                in_range("sensor", f"table row {row} range_m", range_m, key="table_range_m")
                in_range("sensor", f"table row {row} probability", probability, key="table_probability")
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
        check_ranges("requirements", self)
        choice("requirements", "observations", self.observations, OBSERVATION_MODES)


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
        choice("optimizer", "method", self.method, ("anneal", "none"))
        check_ranges("optimizer", self)
        if len(self.cell_m) != 2:
            raise InputError("[optimizer] cell_m must be [along_track_m, cross_track_m]")
        for name, value in zip(("along-track", "cross-track"), self.cell_m, strict=True):
            in_range("optimizer", f"cell_m {name}", value, key="cell_m")
        if not self.min_temperature < self.initial_temperature:
            raise InputError(
                f"[optimizer] min_temperature = {self.min_temperature!r} must be below "
                f"initial_temperature = {self.initial_temperature!r}"
            )
        choice("optimizer", "sonar_legs", self.sonar_legs, SONAR_LEGS)
        choice("optimizer", "objective", self.objective, OBJECTIVES)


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
        choice("payload", "sonar_control", self.sonar_control, SONAR_CONTROLS)
        check_ranges("payload", self)
        if self.pwm_on == self.pwm_off:
            raise InputError("[payload] pwm_on and pwm_off must differ")

    def logging_switch(self, command: int, param1: float, param2: float) -> str | None:
        """What a DO_SET_RELAY (181) or DO_SET_SERVO (183) command does to the sonar's logging:
        ``"on"``, ``"off"``, ``"toggle"``, or None when it is not the sonar's relay or servo channel
        (or ``sonar_control = "none"``). ArduPilot stores a relay's state as a whole number of 0 to
        255 (param2 cut to it) and switches the relay off at 0, on at 1 and toggles it at any other
        state (``do_set_relay``); a state outside that range is None (``check`` refuses it).

        >>> relay = PayloadConfig(sonar_control="relay")
        >>> [relay.logging_switch(181, 0.0, v) for v in (0.0, 0.5, 1.9, 2.0, 3.0, 256.0)]
        ['off', 'off', 'on', 'toggle', 'toggle', None]
        """
        if self.sonar_control == SonarControl.RELAY and command == 181 and param1 == self.relay:
            if not 0.0 <= param2 < 256.0:
                return None
            return {0: "off", 1: "on"}.get(int(param2), "toggle")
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
        check_ranges("campaign", self)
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
        """Return a copy with keys of one section changed (validated again).

        >>> config = MissionConfig().replace("vehicle", speed_mps=2.0)
        >>> config.vehicle.speed_mps, MissionConfig().vehicle.speed_mps
        (2.0, 1.5)
        >>> MissionConfig().replace("vehicle", speed_mps=-1.0)
        Traceback (most recent call last):
        ...
        auvmission.errors.InputError: [vehicle] speed_mps = -1.0 is out of range: it must lie in [0.05, 20]
        """
        current = getattr(self, section)
        return dataclasses.replace(self, **{section: dataclasses.replace(current, **changes)})


#: The class of each section, by its name in the mission file.
SECTIONS: dict[str, type] = {
    "survey": SurveyConfig,
    "vehicle": VehicleConfig,
    "navigation": NavigationConfig,
    "sensor": SensorConfig,
    "requirements": RequirementsConfig,
    "optimizer": OptimizerConfig,
    "payload": PayloadConfig,
    "campaign": CampaignConfig,
}
