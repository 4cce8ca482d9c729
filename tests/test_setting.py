"""The evaluation setting a mission file resolves to: the navigation model, the LRC's hit set at
D_min and its reach, and the keywords that override single values."""

from __future__ import annotations

import math

import pytest

from auvmission.config import MissionConfig, NavigationConfig
from auvmission.errors import InputError
from auvmission.navigation import InsError, LblError
from auvmission.setting import EvaluationSetting


def test_the_default_setting() -> None:
    setting = EvaluationSetting.from_config(MissionConfig())
    config = MissionConfig()
    assert isinstance(setting.model, InsError)
    assert setting.dmin == config.requirements.dmin and setting.certainty == config.requirements.certainty
    lo, hi = setting.intervals[-1]
    assert lo == config.sensor.nadir_gap_m and hi == pytest.approx(setting.reach_m)
    assert setting.reach_m == pytest.approx(
        math.sqrt(config.sensor.c / -math.log1p(-config.requirements.dmin))
    )
    assert setting.half_cell_along_m == config.optimizer.cell_m[0] / 2


def test_keywords_override_the_file() -> None:
    config = MissionConfig(navigation=NavigationConfig(model="lbl"))
    setting = EvaluationSetting.from_config(
        config, observations="independent", sonar_legs="all", cell_m=(2.0, 2.0)
    )
    assert isinstance(setting.model, LblError)
    assert (setting.observations, setting.sonar_legs, setting.cell_m) == ("independent", "all", (2.0, 2.0))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sonar_legs": "some"}, "sonar_legs 'some' is not one of"),
        ({"cell_m": (0.0, 1.0)}, "two positive sizes"),
    ],
    ids=["sonar-legs", "cell"],
)
def test_bad_overrides_are_refused(kwargs, match: str) -> None:
    with pytest.raises(InputError, match=match):
        EvaluationSetting.from_config(MissionConfig(), **kwargs)
