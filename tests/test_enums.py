"""The option enums: one list of valid names, shared by the mission file, the library and the CLI."""

from __future__ import annotations

import click
import pytest

from auvmission import config, enums
from auvmission.config import MissionConfig, SensorConfig, SurveyConfig
from auvmission.errors import InputError
from auvmission.sensor import Lrc

OPTION_ENUMS = [
    cls for cls in vars(enums).values() if isinstance(cls, type) and issubclass(cls, enums.OptionEnum)
]


@pytest.mark.parametrize(
    "cls", [c for c in OPTION_ENUMS if c is not enums.OptionEnum], ids=lambda c: c.__name__
)
def test_members_are_their_strings(cls: type[enums.OptionEnum]) -> None:
    assert cls.values()
    for member in cls:
        assert member == member.value and isinstance(member, str)
        assert cls(member.value) is member
        cls.check("key", member.value)
    with pytest.raises(
        InputError, match=r"key = 'nonsense' is not valid: use one of " + ", ".join(cls.values())
    ):
        cls.check("key", "nonsense")


@pytest.mark.parametrize(
    ("section", "key", "cls"),
    [
        ("vehicle", "profile", enums.Profile),
        ("sensor", "lrc", enums.LrcModel),
        ("requirements", "observations", enums.ObservationMode),
        ("navigation", "model", enums.NavigationModelKind),
        ("survey", "start_corner", enums.StartCorner),
        ("optimizer", "sonar_legs", enums.SonarLegs),
        ("payload", "sonar_control", enums.SonarControl),
        ("survey", "altitude_frame", enums.AltitudeFrame),
        ("optimizer", "objective", enums.Objective),
    ],
    ids=lambda v: v if isinstance(v, str) else v.__name__,
)
def test_config_refuses_a_name_outside_the_enum(section: str, key: str, cls: type[enums.OptionEnum]) -> None:
    default = getattr(getattr(MissionConfig(), section), key)
    assert default in cls.values()  # the documented default is a valid name
    section_cls = type(getattr(MissionConfig(), section))
    with pytest.raises(InputError, match=rf"\[{section}\] {key} = 'bogus' is not valid: use one of "):
        section_cls(**{key: "bogus"})


def test_config_tuples_are_the_enum_values() -> None:
    assert config.OBSERVATION_MODES == ("correlated", "independent", "monte-carlo")
    assert config.SONAR_LEGS == enums.SonarLegs.values()
    assert config.PROFILES == enums.Profile.values()


def test_library_checks_with_the_enum() -> None:
    with pytest.raises(InputError, match="use one of inverse-cube, definite-range, table"):
        Lrc("cubic", 50.0)
    assert SurveyConfig(start_corner="ne").start_corner == enums.StartCorner.NE
    assert Lrc.from_config(SensorConfig(lrc="definite-range")).kind == enums.LrcModel.DEFINITE_RANGE


@pytest.mark.parametrize(
    ("command", "option", "cls"),
    [
        ("evaluate", "observations", enums.ObservationMode),
        ("evaluate", "sonar_mode", enums.SonarLegs),
        ("upload", "only", enums.MissionType),
        ("download", "only", enums.MissionType),
        ("check", "vehicle", enums.Profile),
    ],
    ids=lambda v: v if isinstance(v, str) else v.__name__,
)
def test_cli_choices_are_the_enum_values(command: str, option: str, cls: type[enums.OptionEnum]) -> None:
    from cli.main import main

    params = {p.name: p for p in main.commands[command].params}
    choice = params[option].type
    assert isinstance(choice, click.Choice)
    assert tuple(choice.choices) == cls.values()
