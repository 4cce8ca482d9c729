"""The exception tree: what each error is, and that the library raises InputError on bad input."""

from __future__ import annotations

import warnings

import pytest
from click.testing import CliRunner

from auvmission import schedule, setting
from auvmission.config import MissionConfig
from auvmission.errors import (
    AuvMissionError,
    AuvMissionWarning,
    InfeasibleMissionError,
    InputError,
    LinkError,
    OutputError,
)


@pytest.mark.parametrize("cls", [InputError, InfeasibleMissionError, LinkError, OutputError], ids=str)
def test_every_error_is_an_auvmission_error(cls: type[Exception]) -> None:
    assert issubclass(cls, AuvMissionError)
    assert not issubclass(cls, AuvMissionWarning)


def test_input_error_is_a_value_error_and_the_warning_a_user_warning() -> None:
    assert issubclass(InputError, ValueError)  # callers that catch ValueError keep working
    assert issubclass(AuvMissionWarning, UserWarning)
    assert not issubclass(InfeasibleMissionError, ValueError)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: schedule.assign_sorties([1.0], vehicles=0), "vehicles = 0"),
        (lambda: schedule.assign_sorties([1.0], vehicles=1, turnaround_s=-1.0), "turnaround_s"),
        (lambda: schedule.assign_sorties([float("nan")], vehicles=1), "sortie duration"),
    ],
    ids=["no-vehicle", "negative-turnaround", "nan-sortie"],
)
def test_library_raises_input_error_on_bad_values(call, match: str) -> None:
    with pytest.raises(InputError, match=match):
        call()


def test_setting_names_the_valid_observation_modes() -> None:
    with pytest.raises(InputError, match=r"'psychic' is not one of .*correlated"):
        setting.EvaluationSetting.from_config(MissionConfig(), observations="psychic")


def test_cli_turns_an_input_error_into_one_error_line(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    import cli.net
    from cli.main import main

    def refuse(*args, **kwargs):
        raise InputError("bad thing: it must be good")

    monkeypatch.setattr(cli.net, "ENABLED", False)  # the handler, not the net, must catch it
    monkeypatch.setattr("auvmission.formats.read_mission", refuse)
    mission = tmp_path / "m.waypoints"
    mission.write_text("QGC WPL 110\n")
    with warnings.catch_warnings():
        result = CliRunner().invoke(main, ["info", str(mission)], catch_exceptions=False)
    assert result.exit_code == 1
    lines = result.stderr.strip().splitlines()
    assert lines == ["Error: bad thing: it must be good"]
