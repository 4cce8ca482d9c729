"""Ctrl-C (SIGINT to the whole process group, as a terminal sends it) or SIGTERM at random moments
of ``plan --no-optimize``, ``evaluate -o`` and ``replay -o``, run as real programs: the output
folder is afterwards either as it was (absent, or the old output untouched) or complete (every
file of the set, each byte for byte the uninterrupted run's), and no traceback is ever printed.

The moments are drawn with a fixed seed over the length of an uninterrupted run measured first,
so they fall while the program loads, computes, draws and writes, on any machine; half of them
from 0.6 to 1.5 times that length, where the files are drawn and written (or the run is over).
They count from the moment auvmission's own code runs (its SIGTERM handler shows in
/proc/PID/status): before that, in the first tens of milliseconds while the Python interpreter
itself starts, an interrupt is Python's to handle (the README says so).
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest
from test_outputs import QUICK, assert_valid, snapshot

from auvmission.survey import SURVEY_FILES
from cli.evaluation import EVALUATE_FILES, REPLAY_FILES

ROOT = Path(__file__).resolve().parent.parent
AREA = ROOT / "samples" / "reference" / "area.geojson"
FILES = {"plan": SURVEY_FILES, "evaluate": EVALUATE_FILES, "replay": REPLAY_FILES}
#: Interrupts per command; the last one of each is a SIGTERM to the main process, the one before
#: it a double Ctrl-C (a second SIGINT 0 to 50 ms after the first).
MOMENTS = 6


def program(kind: str, work: Path, out: Path) -> list[str]:
    config = ["--config", str(work / "quick.toml"), "-o", str(out)]
    mission = str(work / "plan" / "mission.waypoints")
    args = {
        "plan": ["plan", str(AREA), "--no-optimize"],
        "evaluate": ["evaluate", mission, "--area", str(AREA)],
        "replay": ["replay", mission, "--area", str(AREA), "--runs", "300", "--workers", "2"],
    }[kind]
    return [sys.executable, "-m", "auvmission", *args, *config]


def wait_until_started(pid: int, timeout_s: float = 30.0) -> None:
    """Wait until the program catches SIGTERM (the first thing ``cli.run`` does)."""
    status = Path(f"/proc/{pid}/status")
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            caught = next(line for line in status.read_text().splitlines() if line.startswith("SigCgt:"))
        except (OSError, StopIteration):
            return  # no /proc here, or it has ended
        if int(caught.split()[1], 16) & (1 << (signal.SIGTERM - 1)):
            return
        time.sleep(0.002)


def launch(argv: list[str]) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )


@pytest.fixture(scope="module")
def baseline(tmp_path_factory) -> dict:
    """One uninterrupted run of each command: its output and its duration."""
    work = tmp_path_factory.mktemp("interrupts")
    (work / "quick.toml").write_text(QUICK)
    (work / "old.toml").write_text(QUICK + "[survey]\nspacing_m = 30.0\n")
    runs = {}
    for kind in ("plan", "evaluate", "replay"):
        out = work / kind
        start = time.monotonic()
        proc = launch(program(kind, work, out))
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
        runs[kind] = {"duration_s": time.monotonic() - start, "files": snapshot(out)}
        assert sorted(runs[kind]["files"]) == sorted(FILES[kind])
        assert_valid(out, FILES[kind])
    old = work / "old-plan"  # a different plan, to tell old files from new ones
    proc = launch([*program("plan", work, old)[:-4], "--config", str(work / "old.toml"), "-o", str(old)])
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    runs["old-plan"] = snapshot(old)
    assert runs["old-plan"]["mission.waypoints"] != runs["plan"]["files"]["mission.waypoints"]
    return {"work": work, **runs}


CASES = [(kind, k) for kind in ("plan", "evaluate", "replay") for k in range(MOMENTS)]


@pytest.mark.slow  # 18 programs of 1 to 3 s each
@pytest.mark.parametrize(("kind", "k"), CASES, ids=[f"{kind}-{k}" for kind, k in CASES])
def test_an_interrupt_leaves_the_output_absent_or_complete(kind: str, k: int, baseline: dict) -> None:
    rng = random.Random(f"{kind}-{k}")
    work = baseline["work"]
    out = work / f"{kind}-interrupted-{k}"
    existing = kind == "plan" and k % 3 == 1  # some plans go over an old plan
    if existing:
        out.mkdir()
        for name, data in baseline["old-plan"].items():
            (out / name).write_bytes(data)
        (out / "notes.txt").write_text("the operator's notes")
    before = snapshot(out)
    term = k == MOMENTS - 1
    duration = baseline[kind]["duration_s"]
    moment = rng.uniform(0.0, 1.2 * duration) if k % 2 == 0 else rng.uniform(0.6 * duration, 1.5 * duration)
    proc = launch(program(kind, work, out))
    wait_until_started(proc.pid)
    time.sleep(moment)
    try:
        if term:
            proc.send_signal(signal.SIGTERM)
        else:
            os.killpg(proc.pid, signal.SIGINT)
            if k == MOMENTS - 2:
                time.sleep(rng.uniform(0.0, 0.05))
                os.killpg(proc.pid, signal.SIGINT)
    except ProcessLookupError:
        pass  # it had finished
    _, stderr = proc.communicate(timeout=120)
    why = f"{'SIGTERM' if term else 'SIGINT'} after {moment:.2f} s: exit {proc.returncode}\n{stderr}"
    assert "Traceback" not in stderr and "Exception ignored" not in stderr, why
    assert proc.returncode in (0, 1), why
    after = snapshot(out)
    if proc.returncode == 1:  # one line: ours, or click's own when it was parsing the options
        lines = [line for line in stderr.splitlines() if line.strip() and not line.startswith("Warning:")]
        assert len(lines) == 1 and lines[0].startswith(("Error: interrupted", "Aborted!")), why
        said = (
            "as it was before",
            "not created)",
            "nothing was written",
            "put in place)",
            "nothing more was written",
        )
        assert lines[0] == "Aborted!" or lines[0].endswith(said), why  # what the folder holds
    new = baseline[kind]["files"]
    complete = "is complete" in stderr  # what the message says the folder holds
    if after == before:  # as it was (absent, or the old plan untouched)
        assert not complete, why
    else:
        assert after is not None, why
        expected = {**new, "notes.txt": b"the operator's notes"} if existing else new
        assert after == expected, f"a partial or mixed output: {sorted(after)}\n{why}"
        assert proc.returncode == 0 or complete, why
    leftovers = [p.name for p in work.iterdir() if p.name.startswith(".")]
    assert leftovers == [], why


#: ``info`` whose mission reader is interrupted inside code run by ``exec`` (as dataclasses and
#: namedtuples build their methods while modules load), run as ``python -m`` runs the program.
INTERRUPTED_IN_EXEC = """
import sys
import auvmission.formats

def read_mission(path):
    exec("raise KeyboardInterrupt")

auvmission.formats.read_mission = read_mission
from cli import run
run()
"""


def test_an_interrupt_caught_inside_exec_still_ends_the_program_with_exit_1(tmp_path: Path) -> None:
    """CPython marks a KeyboardInterrupt that leaves ``exec``'d code as unhandled and, when a
    program run with ``python -m`` exits, kills it with SIGINT, though the program caught it."""
    (tmp_path / "interrupted_in_exec.py").write_text(INTERRUPTED_IN_EXEC)
    mission = ROOT / "samples" / "reference-plan" / "mission.waypoints"
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{tmp_path}"}
    proc = subprocess.run(
        [sys.executable, "-m", "interrupted_in_exec", "info", str(mission)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.strip() == "Error: interrupted; nothing was written", proc.stderr


def test_an_interrupted_command_shows_no_unclosed_file_warnings(monkeypatch) -> None:
    """An interrupt that cuts an import short leaves the file it was reading to the garbage
    collector; its ResourceWarning is not shown beside the one line that says what happened.
    Other warnings still are."""
    from click.testing import CliRunner

    import auvmission.formats
    from cli.main import main

    def read_mission(path):
        open(path, "rb")  # dropped unclosed, as an interrupted import does
        warnings.warn("a warning the user should see", stacklevel=1)
        raise KeyboardInterrupt

    monkeypatch.setattr(auvmission.formats, "read_mission", read_mission)
    mission = ROOT / "samples" / "reference-plan" / "mission.waypoints"
    result = CliRunner().invoke(main, ["info", str(mission)])
    assert result.exit_code == 1
    assert result.output.splitlines() == [
        "Warning: a warning the user should see",
        "Error: interrupted; nothing was written",
    ], result.output


@pytest.mark.parametrize("delay_s", [0.0, 0.4, 0.8, 1.2])
def test_ctrl_c_while_a_campaign_starts_its_workers_is_one_line(tmp_path: Path, delay_s: float) -> None:
    """Found by an audit: a Ctrl-C while the local Dask cluster started its worker processes
    printed their tracebacks ("KeyboardInterrupt" in spawn_main, "can't initialize signals") and
    Dask's exit hook's ``AssertionError: Status.init`` around the one ``Error:`` line."""
    text = (ROOT / "samples" / "reference" / "mission.toml").read_text()
    config = tmp_path / "campaign.toml"
    config.write_text(text.replace("endurance_s = 14400.0", "endurance_s = 2500.0"))
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "auvmission", "plan", str(AREA), "--config", str(config), "--no-optimize",
         "--workers", "2", "-o", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip
    assert proc.stderr is not None
    first = proc.stderr.readline()  # the campaign is decided: its cluster starts next
    assert first.startswith("Campaign:"), first
    time.sleep(delay_s)
    os.killpg(proc.pid, signal.SIGINT)
    _, rest = proc.communicate(timeout=120)
    lines = [line for line in rest.splitlines() if not line.startswith("Campaign: ")]
    assert "Traceback" not in rest and "Fatal Python error" not in rest, rest
    if proc.returncode == 0:  # it finished first: nothing was interrupted
        return
    assert proc.returncode == 1 and lines == [
        f"Error: interrupted; nothing was written ({out} was not created)"
    ], rest
    assert not out.exists()
