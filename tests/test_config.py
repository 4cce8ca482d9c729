"""The mission file: defaults, TOML reading, unknown sections and keys, ranges, and the round trip
through a dictionary."""

from __future__ import annotations

from pathlib import Path

import pytest

from auvmission.config import MissionConfig
from auvmission.config_file import config_from_dict, config_to_dict, load_config
from auvmission.config_ranges import RANGES, Range
from auvmission.errors import InputError

REFERENCE = Path(__file__).resolve().parent.parent / "samples" / "reference" / "mission.toml"


def test_the_reference_file_reads_and_reports() -> None:
    config = load_config(REFERENCE)
    assert config.survey.spacing_m == 45.0 and config.requirements.dmin == 0.9
    data = config_to_dict(config)  # plain data for report.json
    assert set(data) == {
        "survey",
        "vehicle",
        "navigation",
        "sensor",
        "requirements",
        "optimizer",
        "payload",
        "campaign",
    }
    assert data["vehicle"]["speed_mps"] == config.vehicle.speed_mps
    assert config_from_dict({"vehicle": data["vehicle"]}).vehicle == config.vehicle


def test_defaults_are_what_no_file_gives() -> None:
    assert load_config(None) == MissionConfig() == config_from_dict({})


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"vehicel": {}}, r"unknown section \[vehicel\]"),
        ({"vehicle": {"sped_mps": 2.0}}, r"unknown key \[vehicle\] sped_mps: valid keys are speed_mps"),
        ({"vehicle": {"speed_mps": -1.0}}, r"\[vehicle\] speed_mps = -1.0 is out of range"),
        ({"vehicle": {"speed_mps": "fast"}}, r"\[vehicle\] speed_mps"),
        (
            {"requirements": {"certainty": 1.0}},
            r"\[requirements\] certainty = 1.0 is out of range: .*\(0, 1\)",
        ),
        ({"survey": 3}, r"\[survey\] must be a table"),
        # found by an audit: a key before any section was called an unknown section
        ({"spacing_m": 30.0}, r"key spacing_m is outside every section: give it under its section"),
        # found by an audit: a 0 s wait planned surfacings that got no fix (8 of them, 0 fixes)
        (
            {"vehicle": {"surface_wait_s": 0.0}},
            r"\[vehicle\] surface_wait_s = 0.0 is out of range: .*\(0, 86400\]",
        ),
        # AP_Mission keeps a hold in a uint16 of seconds: a longer wait would be stored as 0
        (
            {"vehicle": {"surface_wait_s": 70000.0}},
            r"surface_wait_s = 70000.0 is longer than the 65,535 s an ArduSub hold can be",
        ),
    ],
    ids=[
        "section",
        "key",
        "range",
        "type",
        "open-interval",
        "not-a-table",
        "key-outside-sections",
        "no-fix-wait",
        "wait-past-a-uint16",
    ],
)
def test_bad_mission_files_name_the_key(data, match: str) -> None:
    with pytest.raises(InputError, match=match):
        config_from_dict(data)


def test_a_whole_number_key_takes_a_whole_float_and_refuses_a_fraction(tmp_path: Path) -> None:
    """Found by an audit: `iterations = 1e4` was refused as "not a whole number, not 10000.0"."""
    toml = tmp_path / "m.toml"
    toml.write_text("[optimizer]\niterations = 1e4\nseed = 3.0\n[vehicle]\nmax_mission_items = 700.0\n")
    config = load_config(toml)
    assert (config.optimizer.iterations, config.optimizer.seed, config.vehicle.max_mission_items) == (
        10000,
        3,
        700,
    )
    assert isinstance(config.optimizer.iterations, int)
    with pytest.raises(InputError, match=r"\[optimizer\] iterations must be a whole number, not 2.5"):
        config_from_dict({"optimizer": {"iterations": 2.5}})
    with pytest.raises(InputError, match=r"\[optimizer\] seed must be a whole number, not 'x'"):
        config_from_dict({"optimizer": {"seed": "x"}})


def test_a_file_that_is_not_toml(tmp_path: Path) -> None:
    bad = tmp_path / "m.toml"
    bad.write_text("[vehicle\nspeed = ")
    with pytest.raises(InputError, match=r"m\.toml"):
        load_config(bad)
    # found by an audit: "cannot read mission file", read as the MISSION argument
    with pytest.raises(InputError, match=r"^cannot read TOML mission file .*absent\.toml"):
        load_config(tmp_path / "absent.toml")


def test_ranges_say_what_is_valid() -> None:
    assert Range(0.0, 1.0, low_open=True).text() == "(0, 1]"
    assert Range(0.0, 1.0).contains(0.0) and not Range(0.0, 1.0, low_open=True).contains(0.0)
    assert not Range(0.0, 1.0).contains(float("nan"))
    assert "speed_mps" in RANGES["vehicle"]


def test_a_sensor_table_that_its_lrc_does_not_use_is_warned_about() -> None:
    """Found by an audit: a [sensor] table without lrc = "table" was ignored without a word."""
    import warnings

    from auvmission.errors import AuvMissionWarning

    table = [[10.0, 0.99], [40.0, 0.5]]
    with pytest.warns(AuvMissionWarning, match=r'\[sensor\] table is not used: .* lrc = "inverse-cube"'):
        config_from_dict({"sensor": {"lrc": "inverse-cube", "table": table}})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        config_from_dict({"sensor": {"lrc": "table", "table": table}})
        config_from_dict({"sensor": {"table": []}})  # as config_to_dict writes it back


def test_config_errors_are_in_the_files_words(tmp_path: Path) -> None:
    path = tmp_path / "m.toml"
    path.write_text("[survey]\nspacing_m = 1979-05-27\n")
    with pytest.raises(InputError, match=r"spacing_m must be a number, not a date or time \(1979-05-27\)"):
        load_config(path)
    path.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(InputError, match="is not valid TOML: it nests too deep to read"):
        load_config(path)
