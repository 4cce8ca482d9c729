"""The resolved evaluation setting: everything that turns looks into P(Z >= D_min), once.

A mission file describes the navigation error, the sonar, the requirement and the cells in four
sections; the certainty map, the optimizer, the surfacing rules and the replay all need the same
resolved values (the error model object, the LRC and its hit intervals at D_min, the reach, C,
the cell size and which legs carry sonar data). :class:`EvaluationSetting` holds them, built once
by :meth:`EvaluationSetting.from_config`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from auvmission.config import OBSERVATION_MODES, SONAR_LEGS, MissionConfig, PayloadConfig
from auvmission.errors import InputError
from auvmission.navigation import NavigationModel, navigation_model
from auvmission.sensor import Lrc

__all__ = [
    "EvaluationSetting",
]


@dataclass(frozen=True, slots=True)
class EvaluationSetting:
    """Resolved navigation model, LRC, D_min, C, requirement, cell size and sonar-leg rule (with
    the payload commands that say when the sonar logs, for ``sonar_legs = "logged"``)."""

    model: NavigationModel
    lrc: Lrc
    intervals: tuple[tuple[float, float], ...]
    reach_m: float
    dmin: float
    certainty: float
    max_min_ratio: float
    observations: str
    cell_m: tuple[float, float]
    sonar_legs: str
    max_sigma_m: float
    payload: PayloadConfig = field(default_factory=PayloadConfig)

    def __post_init__(self) -> None:
        if self.observations not in OBSERVATION_MODES:
            raise InputError(
                f"observations {self.observations!r} is not one of {', '.join(OBSERVATION_MODES)}"
            )
        if self.sonar_legs not in SONAR_LEGS:
            raise InputError(f"sonar_legs {self.sonar_legs!r} is not one of {', '.join(SONAR_LEGS)}")
        if len(self.cell_m) != 2 or not all(c > 0 and math.isfinite(c) for c in self.cell_m):
            raise InputError(f"cell_m {self.cell_m!r} must be two positive sizes in metres")

    @classmethod
    def from_config(
        cls,
        config: MissionConfig,
        *,
        observations: str | None = None,
        sonar_legs: str | None = None,
        cell_m: tuple[float, float] | None = None,
    ) -> EvaluationSetting:
        """The setting a mission file describes (keywords override single values)."""
        lrc = Lrc.from_config(config.sensor)
        dmin = config.requirements.dmin
        return cls(
            model=navigation_model(config.navigation),
            lrc=lrc,
            intervals=lrc.hit_intervals(dmin),
            reach_m=lrc.reach_m(dmin),
            dmin=dmin,
            certainty=config.requirements.certainty,
            max_min_ratio=config.requirements.max_min_ratio,
            observations=observations or config.requirements.observations,
            cell_m=cell_m or config.optimizer.cell_m,
            sonar_legs=sonar_legs or config.optimizer.sonar_legs,
            max_sigma_m=config.navigation.max_sigma_m,
            payload=config.payload,
        )

    @property
    def half_cell_along_m(self) -> float:
        return self.cell_m[0] / 2.0
