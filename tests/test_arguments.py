"""Arguments checked before any work is done or anything is sent: link arguments (item counts
within MAVLink's 16 bits, a finite --wait, a baud rate that is a number), and the bounds on work a
typo can make unbounded (--runs, --samples, monte_carlo_samples, --seed). Messages are words (no
``[Errno n]``, no ``invalid literal for int()``); with --json, stdout holds JSON or nothing."""

from __future__ import annotations

import gc
import json
import math
import socket
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mavlink_peers import free_port
from shapely.geometry import MultiPolygon, Polygon

from auvmission.certainty import MAX_MONTE_CARLO_SAMPLES
from auvmission.errors import InputError
from auvmission.formats import plan_text, waypoints_text
from auvmission.items import FRAME_GLOBAL_RELATIVE_ALT, NAV_WAYPOINT, Mission, MissionItem
from auvmission.link_options import check_baud, check_wait, parse_url
from auvmission.replay import MAX_RUNS, check_replay_arguments
from auvmission.wire import MAX_ITEMS, check_mission
from cli.main import main

ROOT = Path(__file__).resolve().parent.parent
AREA = ROOT / "samples" / "reference" / "area.geojson"


def mission_of(n: int) -> Mission:
    """n items, home included."""
    home = MissionItem(NAV_WAYPOINT, 0, 41.2, -8.76, 0.0)
    legs = tuple(
        MissionItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, 41.2 + 1e-6 * (k % 1000), -8.76, -10.0)
        for k in range(n - 1)
    )
    return Mission(home, legs)


@pytest.fixture
def listener() -> socket.socket:
    """A UDP socket standing in for a vehicle: it must receive nothing."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.3)
    yield sock
    sock.close()


def received_nothing(sock: socket.socket) -> bool:
    try:
        sock.recv(4096)
    except TimeoutError:
        return True
    return False


def one_line(result, code: int = 1) -> str:
    assert result.exit_code == code, result.output
    assert "Traceback" not in result.output
    assert "[Errno" not in result.stderr and "invalid literal" not in result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1, result.stderr
    return errors[0]


# --- the library ---------------------------------------------------------------------------


def test_a_mission_of_65535_items_fits_and_one_more_does_not() -> None:
    check_mission(mission_of(MAX_ITEMS))
    with pytest.raises(InputError, match=r"65,536 items.*16 bits, at most 65,535"):
        check_mission(mission_of(MAX_ITEMS + 1))


@pytest.mark.parametrize("wait", [math.inf, -math.inf, math.nan, 0.0, -1.0, 1e9], ids=str)
def test_a_wait_must_be_finite_and_positive(wait: float) -> None:
    with pytest.raises(InputError, match="finite number of seconds"):
        check_wait(wait)
    assert check_wait(0.5) == 0.5


@pytest.mark.parametrize("baud", ["abc", "", "57600x", 0, -9600, 10**9, 1.5, True], ids=repr)
def test_a_baud_rate_must_be_a_number_in_range(baud: object) -> None:
    with pytest.raises(InputError, match="baud rate"):
        check_baud(baud)
    assert check_baud("115200") == 115200 and check_baud(57600) == 57600


@pytest.mark.parametrize("url", ["serial:/dev/ttyUSB0:abc", "serial:/dev/ttyUSB0:", "serial:/dev/ttyUSB0:0"])
def test_a_serial_url_with_a_bad_rate_is_refused_in_words(url: str) -> None:
    with pytest.raises(InputError, match="baud rate") as info:
        parse_url(url)
    assert "invalid literal" not in str(info.value)
    assert parse_url("serial:/dev/ttyUSB0:115200") == ("/dev/ttyUSB0", {"baud": 115200})


def test_replay_arguments_are_bounded() -> None:
    check_replay_arguments(runs=MAX_RUNS, seed=0)
    with pytest.raises(
        InputError,
        match=r"runs = 100,001 is outside the whole numbers from 1 to 100,000 \(the replay's limit",
    ):
        check_replay_arguments(runs=MAX_RUNS + 1, seed=0)
    with pytest.raises(InputError, match="seed = -1"):
        check_replay_arguments(runs=10, seed=-1)


# --- the command line: refused before anything is sent ----------------------------------------


def test_upload_of_100000_items_is_refused_before_anything_is_sent(tmp_path: Path, listener) -> None:
    # a .plan numbers its items itself (a .waypoints file cannot even number 100,000 items)
    path = tmp_path / "huge.plan"
    path.write_text(plan_text(mission_of(100_000), cruise_speed_mps=1.5))
    url = f"udpout:127.0.0.1:{listener.getsockname()[1]}"
    result = CliRunner().invoke(main, ["upload", str(path), "--connect", url, "--json"])
    message = one_line(result)
    assert "100,000 items" in message and "16 bits" in message and "struct" not in message
    assert result.stdout == ""
    assert received_nothing(listener)  # not even a heartbeat


LINK_CASES = {
    "wait-inf": (["--wait", "inf"], "'--wait'"),
    "wait-nan": (["--wait", "nan"], "'--wait'"),
    "wait-negative": (["--wait", "-1"], "'--wait'"),
    "wait-huge": (["--wait", "1e12"], "'--wait'"),
    "baud-word": (["--baud", "fast"], "'--baud'"),
    "baud-zero": (["--baud", "0"], "'--baud'"),
}


@pytest.mark.parametrize("case", sorted(LINK_CASES))
@pytest.mark.parametrize("verb", ["upload", "download", "clear"])
def test_link_option_values_out_of_range_are_bad_input_and_nothing_is_sent(
    verb: str, case: str, tmp_path: Path, listener
) -> None:
    extra, name = LINK_CASES[case]
    mission = tmp_path / "m.waypoints"
    mission.write_text(waypoints_text(mission_of(5)))
    url = f"udpout:127.0.0.1:{listener.getsockname()[1]}"
    args = {"upload": [str(mission)], "download": ["-o", str(tmp_path / "o.plan")], "clear": []}[verb]
    result = CliRunner().invoke(main, [verb, *args, "--connect", url, *extra, "--json"])
    assert name in one_line(result)
    assert result.stdout == ""
    assert received_nothing(listener)
    assert not (tmp_path / "o.plan").exists()


FAILURES = {
    "serial-rate-word": (["--connect", "serial:/dev/ttyUSB0:abc"], "baud rate 'abc' is not a number"),
    "tcp-refused": (["--connect", "tcp:127.0.0.1:PORT", "--wait", "1"], "connection refused"),
    "no-such-serial": (["--connect", "/dev/ttyNOPE", "--wait", "1"], "no such file or directory"),
    "not-a-local-address": (["--connect", "udpin:192.0.2.1:PORT"], "cannot assign requested address"),
    "no-vehicle": (["--connect", "udpout:127.0.0.1:PORT", "--wait", "0.5"], "no vehicle heard"),
    "bad-url": (["--connect", "bogus"], "is not valid"),
}


# pymavlink retries a refused TCP connection for 3 s: once is enough (the verbs share connect)
FAILURE_CASES = [
    (verb, case) for case in sorted(FAILURES) for verb in ("upload", "download", "clear")
    if case != "tcp-refused" or verb == "upload"
]  # fmt: skip


@pytest.mark.parametrize(("verb", "case"), FAILURE_CASES, ids=[f"{v}-{c}" for v, c in FAILURE_CASES])
def test_link_failures_are_words_and_json_stdout_stays_empty(verb: str, case: str, tmp_path: Path) -> None:
    extra, words = FAILURES[case]
    port = free_port(socket.SOCK_STREAM if case == "tcp-refused" else socket.SOCK_DGRAM)
    extra = [a.replace("PORT", str(port)) for a in extra]
    mission = tmp_path / "m.waypoints"
    mission.write_text(waypoints_text(mission_of(5)))
    args = {"upload": [str(mission)], "download": ["-o", str(tmp_path / "o.plan")], "clear": []}[verb]
    result = CliRunner().invoke(main, [verb, *args, *extra, "--json"])
    with warnings.catch_warnings():  # pymavlink leaves the socket it could not bind unclosed
        warnings.simplefilter("ignore", ResourceWarning)
        gc.collect()
    assert words in one_line(result).lower()
    assert result.stdout == ""  # pymavlink's own prints ("... sleeping") are not on stdout
    assert not (tmp_path / "o.plan").exists()


def test_plan_upload_with_a_bad_url_is_refused_before_planning(tmp_path: Path) -> None:
    out = tmp_path / "out"
    result = CliRunner().invoke(
        main,
        ["plan", str(AREA), "--no-optimize", "-o", str(out), "--upload", "serial:/dev/ttyS0:fast", "--json"],
    )
    assert "baud rate 'fast' is not a number" in one_line(result)
    assert result.stdout == "" and not out.exists()


# --- bounds on work ------------------------------------------------------------------------


def test_replay_seed_minus_one_is_one_line() -> None:
    result = CliRunner().invoke(
        main, ["replay", "m.waypoints", "--area", str(AREA), "--seed", "-1", "--json"]
    )
    assert "'--seed'" in one_line(result) and result.stdout == ""


def test_replay_runs_past_the_bound_are_refused_naming_the_option() -> None:
    result = CliRunner().invoke(main, ["replay", "m.waypoints", "--area", str(AREA), "--runs", "1000000"])
    message = one_line(result)
    assert "'--runs'" in message and f"{MAX_RUNS}" in message


def test_evaluate_samples_past_the_bound_are_refused_naming_the_option() -> None:
    result = CliRunner().invoke(
        main, ["evaluate", "m.waypoints", "--area", str(AREA), "--samples", "1000000000"]
    )
    message = one_line(result)
    assert "'--samples'" in message and f"{MAX_MONTE_CARLO_SAMPLES}" in message


def test_monte_carlo_samples_in_the_mission_file_past_the_bound_name_the_key(tmp_path: Path) -> None:
    cfg = tmp_path / "m.toml"
    cfg.write_text(
        '[requirements]\nobservations = "monte-carlo"\nmonte_carlo_samples = 1000000000\n'
        "[optimizer]\ncell_m = [25.0, 5.0]\n"
    )
    quick = tmp_path / "quick.toml"
    quick.write_text("[optimizer]\ncell_m = [25.0, 5.0]\n")
    plan = tmp_path / "p"
    planned = CliRunner().invoke(
        main, ["plan", str(AREA), "--no-optimize", "--config", str(quick), "-o", str(plan)]
    )
    assert planned.exit_code == 0, planned.output
    result = CliRunner().invoke(
        main,
        ["evaluate", str(plan / "mission.waypoints"), "--area", str(AREA), "--config", str(cfg), "--json"],
    )
    message = one_line(result)
    assert "[requirements] monte_carlo_samples = 1000000000" in message and "100000" in message
    assert result.stdout == ""


def test_json_failures_of_plan_evaluate_and_replay_leave_stdout_empty(tmp_path: Path) -> None:
    bad = tmp_path / "bad.waypoints"
    bad.write_text("not a mission\n")
    for args in (
        ["plan", str(tmp_path / "absent.geojson"), "--json"],
        ["evaluate", str(bad), "--area", str(AREA), "--json"],
        ["replay", str(bad), "--area", str(AREA), "--json"],
    ):
        result = CliRunner().invoke(main, args)
        one_line(result)
        assert result.stdout == ""


def test_json_success_is_exactly_one_document(tmp_path: Path) -> None:
    cfg = tmp_path / "m.toml"
    cfg.write_text("[optimizer]\ncell_m = [25.0, 5.0]\n")
    result = CliRunner().invoke(
        main, ["plan", str(AREA), "--no-optimize", "--config", str(cfg), "-o", str(tmp_path / "p"), "--json"]
    )
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["transects"] > 0


def test_long_work_without_a_terminal_logs_the_time_left(monkeypatch, capsys) -> None:
    import cli.options

    clock = {"now": 1000.0}
    monkeypatch.setattr(cli.options.time, "monotonic", lambda: clock["now"])
    with cli.options.progress_bar("Replaying") as update:
        for done, now in ((10, 1001.0), (20, 1010.0), (30, 1020.0), (80, 1041.0), (100, 1050.0)):
            clock["now"] = now
            update(done, 100)
    lines = capsys.readouterr().err.splitlines()
    # the rate counts from the first report (10 done at 1 s); logged from 5 s on (20 done after 10 s:
    # 10 in 9 s, 80 to go: 72 s left), then not again before 30 s more (80 after 41 s: 11 s left)
    assert lines == [
        "Replaying: 20 of 100 done, about 72 s left",
        "Replaying: 80 of 100 done, about 11 s left",
    ]


def test_a_search_logs_the_most_time_its_budget_can_take(monkeypatch, capsys) -> None:
    """The optimizer's total is its step budget, which a search that meets the requirement stops
    short of (the reference plan: 4,596 of 12,000 steps): its time left is an upper bound."""
    import cli.options

    clock = {"now": 1000.0}
    monkeypatch.setattr(cli.options.time, "monotonic", lambda: clock["now"])
    with cli.options.progress_bar("Optimizing spacings", budget=True) as update:
        for done, now in ((10, 1001.0), (20, 1010.0), (40, 1012.0)):
            clock["now"] = now
            update(done, 100)
    assert capsys.readouterr().err.splitlines() == [
        "Optimizing spacings: 20 of at most 100 steps done, at most about 72 s left "
        "(it stops once it meets the requirement)"
    ]


@pytest.mark.parametrize(
    ("objective", "stops"),
    [("time", "once it meets the requirement"), ("certainty", "once it no longer improves")],
)
def test_the_search_progress_says_when_its_objective_stops(
    objective: str, stops: str, reference_area: Path, tmp_path: Path, monkeypatch
) -> None:
    """Found by an audit: under ``objective = "certainty"`` the progress said the search stops
    once it meets the requirement; the paper's annealing goes on, and stops when it no longer
    improves."""
    import contextlib

    import auvmission.campaign
    import cli.planning

    said: list[str] = []

    @contextlib.contextmanager
    def recorded(label: str, **kwargs):
        said.append(kwargs.get("stops", ""))
        yield lambda done, total: None

    def refused(*args, **kwargs):
        raise InputError("stopped by the test")

    monkeypatch.setattr(cli.planning, "progress_bar", recorded)
    monkeypatch.setattr(auvmission.campaign, "plan_area", refused)
    toml = tmp_path / "m.toml"
    toml.write_text(f'[optimizer]\nobjective = "{objective}"\n')
    result = CliRunner().invoke(
        main, ["plan", str(reference_area), "--config", str(toml), "-o", str(tmp_path / "o")]
    )
    assert result.exit_code == 1 and "stopped by the test" in result.stderr
    assert said == [stops]


@pytest.mark.parametrize(
    "args",
    [
        ["plan", str(AREA), "--no-optimize", "-o", ""],
        ["plan", ""],
        ["plan", str(AREA), "--config", "", "--no-optimize"],
        ["info", ""],
        ["convert", str(ROOT / "samples" / "reference-plan" / "mission.waypoints"), ""],
        ["evaluate", str(ROOT / "samples" / "reference-plan" / "mission.waypoints"), "--area", ""],
    ],
    ids=["plan-output", "plan-area", "config", "info", "convert-out", "evaluate-area"],
)
def test_an_empty_path_is_bad_input_not_the_current_folder(
    args: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Found by an audit: ``plan AREA -o ""`` (a script's unset $OUT) wrote the seven files into
    the current folder, over any plan there, and exited 0."""
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 1, result.output
    assert "an empty path" in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


# --- the library's verbs, called from a script: InputError naming the argument ----------------

REFERENCE_PLAN = ROOT / "samples" / "reference-plan"
BOW_TIE = Polygon([(-8.76, 41.2), (-8.75, 41.21), (-8.75, 41.2), (-8.76, 41.21)])
NOT_AREAS = {
    "path": lambda: str(AREA),
    "empty": Polygon,
    "empty-multi": MultiPolygon,
    "bow-tie": lambda: BOW_TIE,
    "nan-vertex": lambda: Polygon([(-8.76, 41.2), (math.nan, 41.21), (-8.75, 41.2)]),
    "inf-vertex": lambda: Polygon([(-8.76, 41.2), (math.inf, 41.21), (-8.75, 41.2)]),
    "utm-metres": lambda: Polygon([(500000, 4500000), (500500, 4500000), (500500, 4500500)]),
}
AREA_MESSAGES = {
    "path": "area must be a shapely Polygon or MultiPolygon .* not a str",
    "empty": "area: the area has no coordinates",
    "empty-multi": "area: the area has no coordinates",
    "bow-tie": "the polygon intersects itself",
    "nan-vertex": "non-finite coordinate",
    "inf-vertex": "non-finite coordinate",
    "utm-metres": "looks like projected metres",
}


@pytest.fixture(scope="module")
def reference() -> tuple[Mission, object, object]:
    from auvmission.area import read_area
    from auvmission.config_file import load_config
    from auvmission.formats import read_mission

    mission = read_mission(REFERENCE_PLAN / "mission.waypoints")
    return mission, read_area(AREA), load_config(ROOT / "samples" / "reference" / "mission.toml")


@pytest.mark.parametrize("case", sorted(NOT_AREAS))
@pytest.mark.parametrize("verb", ["plan", "evaluate", "replay"])
def test_a_verb_given_a_bad_area_refuses_it_as_read_area_would(verb: str, case: str, reference) -> None:
    from auvmission import evaluate_mission, plan_survey, replay_mission

    mission, _, config = reference
    call = {
        "plan": lambda a: plan_survey(a, config, optimize=False),
        "evaluate": lambda a: evaluate_mission(mission, a, config),
        "replay": lambda a: replay_mission(mission, a, config, runs=10),
    }[verb]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # shapely's, on making a NaN vertex
        area = NOT_AREAS[case]()
    with pytest.raises(InputError, match=AREA_MESSAGES[case]):
        call(area)


def test_a_polygon_with_heights_is_the_area_of_its_lon_lat() -> None:
    from auvmission.area import checked_area

    flat = checked_area(Polygon([(-8.76, 41.2), (-8.75, 41.2), (-8.75, 41.21)]))
    high = checked_area(Polygon([(-8.76, 41.2, 5.0), (-8.75, 41.2, 5.0), (-8.75, 41.21, -3.0)]))
    assert not high.has_z and high.equals_exact(flat, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"samples": -5}, "samples = -5 is outside the whole numbers from 1 to 100,000"),
        ({"samples": 0}, "samples = 0 is outside"),
        ({"samples": 2.5}, "samples must be a whole number from 1 to 100,000, not 2.5"),
        ({"samples": "10"}, "samples must be a whole number"),
        ({"sonar_mode": "ALL"}, "sonar_mode 'ALL' is not one of parallel, all, logged"),
        ({"sonar_mode": "none"}, "sonar_mode 'none' is not one of"),
        ({"observations": "exact"}, "observations 'exact' is not one of"),
    ],
)
def test_evaluate_mission_refuses_arguments_it_cannot_use(kwargs: dict, message: str, reference) -> None:
    from auvmission import evaluate_mission

    mission, area, config = reference
    observations = kwargs.pop("observations", "monte-carlo")
    with pytest.raises(InputError, match=message):
        evaluate_mission(mission, area, config, observations=observations, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"runs": 2.5}, "runs must be a whole number from 1 to 100,000, not 2.5"),
        ({"runs": "10"}, "runs must be a whole number"),
        ({"runs": True}, "runs must be a whole number"),
        ({"runs": 10, "seed": None}, "seed must be a whole number >= 0, not None"),
        ({"runs": 10, "seed": 1.5}, "seed must be a whole number"),
        ({"runs": 10, "workers": 0}, "workers = 0 is outside the whole numbers >= 1"),
        ({"runs": 10, "workers": -1}, "workers = -1 is outside"),
    ],
)
def test_replay_mission_refuses_arguments_it_cannot_use(kwargs: dict, message: str, reference) -> None:
    from auvmission import replay_mission

    mission, area, config = reference
    with pytest.raises(InputError, match=message):
        replay_mission(mission, area, config, **kwargs)


def test_a_path_where_a_verb_wants_an_object_is_named(reference, tmp_path: Path) -> None:
    from auvmission import check_mission, evaluate_mission, plan_survey, write_survey

    mission, area, config = reference
    path = str(REFERENCE_PLAN / "mission.waypoints")
    with pytest.raises(InputError, match=r"config must be a MissionConfig .* not a str"):
        plan_survey(area, "mission.toml")
    with pytest.raises(InputError, match=r"mission must be a Mission .*read_mission.* not a str"):
        evaluate_mission(path, area, config)
    with pytest.raises(InputError, match="mission must be a Mission"):
        check_mission(path, config)
    with pytest.raises(InputError, match=r"config must be a MissionConfig .* not a dict"):
        check_mission(mission, {})
    with pytest.raises(InputError, match="vehicle 'ArduSub' is not one of"):
        check_mission(mission, config, vehicle="ArduSub")
    with pytest.raises(InputError, match=r"survey must be a Survey .* not a NoneType"):
        write_survey(None, tmp_path / "out")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("speed", [-1.0, 0.0, "1.5", math.nan, math.inf, True])
@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
def test_write_mission_refuses_a_cruise_speed_no_vehicle_has(
    speed: object, suffix: str, tmp_path: Path
) -> None:
    from auvmission import write_mission

    path = tmp_path / f"m{suffix}"
    with pytest.raises(InputError, match="cruise_speed_mps must be a finite number above 0 m/s"):
        write_mission(path, mission_of(3), cruise_speed_mps=speed)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"url": None}, "url must be a connection string .* not a NoneType"),
        ({"signing_key": b"12345"}, "signing_key must be 32 bytes"),
        ({"signing_key": "ab" * 32}, "signing_key must be 32 bytes"),
        ({"timeout_s": math.nan}, "timeout_s must be a finite number above 0 s, not nan"),
        ({"timeout_s": -1}, "timeout_s must be a finite number above 0 s"),
        ({"retries": 0}, "retries = 0 is outside the whole numbers >= 1"),
        ({"retries": 1.5}, "retries must be a whole number >= 1, not 1.5"),
    ],
)
def test_connect_refuses_arguments_a_link_cannot_use(kwargs: dict, message: str, listener) -> None:
    from auvmission import connect

    url = kwargs.pop("url", f"udpout:127.0.0.1:{listener.getsockname()[1]}")
    with pytest.raises(InputError, match=message):
        connect(url, **kwargs)
    assert received_nothing(listener)


def test_pictures_leave_the_callers_matplotlib_backend_alone() -> None:
    script = (
        "import matplotlib; matplotlib.use('svg')\n"
        "import numpy as np\n"
        "from auvmission.pictures import sigma_png\n"
        "png = sigma_png(np.arange(3.0), np.arange(3.0), np.zeros(1), max_sigma_m=2.0)\n"
        "assert png.startswith(b'\\x89PNG'), png[:8]\n"
        "print(matplotlib.get_backend())\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "svg"


# any value a script may pass: the verb runs, or refuses it in one InputError (hypothesis)
ANY_VALUE = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.sampled_from(["parallel", "all", "logged", "correlated", "independent", "ardusub", "generic"]),
    st.lists(st.integers(0, 3), max_size=2),
    st.binary(max_size=40),
)
FUZZ = settings(
    max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)


def _whole(value: object, low: int, high: int | None = None) -> bool:
    ok = isinstance(value, int) and not isinstance(value, bool)
    return ok and value >= low and (high is None or value <= high)


@FUZZ
@given(samples=ANY_VALUE, sonar_mode=ANY_VALUE)
def test_evaluate_mission_runs_or_refuses_any_argument(samples, sonar_mode, reference) -> None:
    from auvmission import evaluate_mission

    mission, area, config = reference
    try:  # the independent model: samples are checked, and a valid count costs nothing
        cmap, _, _ = evaluate_mission(
            mission, area, config, observations="independent", samples=samples, sonar_mode=sonar_mode
        )
    except InputError:
        return
    assert samples is None or _whole(samples, 1, MAX_MONTE_CARLO_SAMPLES)
    assert sonar_mode in (None, "", "parallel", "all")  # "logged": this mission logs nothing
    assert 0.0 <= cmap.min_ratio <= 1.0


@FUZZ
@given(runs=ANY_VALUE, seed=ANY_VALUE, workers=ANY_VALUE)
def test_replay_arguments_are_valid_or_one_input_error(runs, seed, workers) -> None:
    # the verb's own check, before any work (a valid count of runs would fly them)
    try:
        check_replay_arguments(runs=runs, seed=seed, workers=workers)
    except InputError:
        return
    assert _whole(runs, 1, MAX_RUNS) and _whole(seed, 0) and (workers is None or _whole(workers, 1))


@FUZZ
@given(speed=ANY_VALUE, vehicle=ANY_VALUE)
def test_writing_and_checking_run_or_refuse_any_argument(speed, vehicle, reference, tmp_path_factory) -> None:
    from auvmission import check_mission, write_mission

    mission, _, config = reference
    folder = tmp_path_factory.mktemp("fuzz")
    try:
        write_mission(folder / "m.plan", mission, cruise_speed_mps=speed)
    except InputError:
        assert list(folder.iterdir()) == []
    else:
        assert isinstance(speed, int | float) and not isinstance(speed, bool)
        assert math.isfinite(speed) and speed > 0
    try:
        check_mission(mission, config, vehicle=vehicle)
    except InputError:
        return
    assert vehicle in (None, "", "ardusub", "generic")


@FUZZ
@given(key=ANY_VALUE, timeout_s=ANY_VALUE, retries=ANY_VALUE)
def test_connect_opens_or_refuses_any_argument(key, timeout_s, retries) -> None:
    from auvmission import connect

    try:
        link = connect(
            f"udpout:127.0.0.1:{free_port()}", signing_key=key, timeout_s=timeout_s, retries=retries
        )
    except InputError:
        return
    link.close()
    assert key is None or (isinstance(key, bytes) and len(key) == 32)
    assert _whole(retries, 1) and math.isfinite(timeout_s) and timeout_s > 0
