"""Standard output and error that cannot be written (``cli/streams.py``): the real program, run
as a process, with its output on a full device or closed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from auvmission.survey import SURVEY_FILES

ROOT = Path(__file__).resolve().parent.parent
PLANNED = ROOT / "samples" / "reference-plan" / "mission.waypoints"
REFERENCE = ROOT / "samples" / "reference"
FULL_LINE = "the command's output (standard output or error) cannot be written: No space left on device"

pytestmark = pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")


def _run(shell: str) -> subprocess.CompletedProcess[str]:
    """``auvmission`` run by a shell line (``A`` the program), its standard error captured."""
    program = f"{sys.executable} -m auvmission"
    return subprocess.run(
        ["bash", "-c", shell.replace("A ", f"{program} ", 1)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
        check=False,
    )


@pytest.mark.parametrize(
    "args",
    [f"info {PLANNED} --json", f"check {PLANNED}", "--version", "plan --help"],
    ids=["info-json", "check", "version", "help"],
)
def test_a_full_standard_output_is_one_error_line(args: str) -> None:
    """Found by an audit: a full output was the last-resort line of a bug (and before a command,
    for --help and --version, a traceback)."""
    done = _run(f"A {args} > /dev/full")
    assert done.returncode == 1
    assert done.stderr.strip().splitlines() == [f"Error: {FULL_LINE}; the files it wrote stay"]


def test_a_plan_whose_output_is_full_keeps_its_files(tmp_path: Path) -> None:
    """Found by an audit: the whole plan folder was removed ("removed 1 file(s)", of 7)."""
    area = tmp_path / "box.geojson"
    ring = [[5.0, 43.0], [5.004, 43.0], [5.004, 43.002], [5.0, 43.002], [5.0, 43.0]]
    area.write_text('{"type": "Polygon", "coordinates": [' + str(ring) + "]}")
    config = tmp_path / "m.toml"
    config.write_text("[optimizer]\ncell_m = [10.0, 5.0]\n")
    out = tmp_path / "plan"
    done = _run(f"A plan {area} --config {config} --no-optimize -o {out} --json > /dev/full")
    assert done.returncode == 1 and FULL_LINE in done.stderr and "bug" not in done.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(SURVEY_FILES)  # the plan, whole


def test_a_closed_standard_output_is_refused() -> None:
    """Found by an audit: with standard output closed, --json went to standard error, exit 0."""
    done = _run(f"A info {PLANNED} --json >&-")
    assert done.returncode == 1
    assert done.stderr.strip().splitlines() == [
        "Error: standard output is closed: give it a file or /dev/null (>/dev/null)"
    ]


@pytest.mark.parametrize(
    ("args", "code"),
    [
        (f"info {PLANNED} --json", 0),
        ("info /no/such/mission.waypoints --json", 1),
        (f"evaluate {PLANNED} --area {REFERENCE}/area.geojson --config {REFERENCE}/mission.toml --json", 0),
    ],
    ids=["info", "error", "evaluate"],
)
def test_a_closed_standard_error_leaves_standard_output_to_the_json(args: str, code: int) -> None:
    """Found by an audit: with standard error closed (``2>&-``), every command with a progress
    bar ended in a bug's AttributeError (``sys.stderr`` was None), and an Error: line went to
    standard output, where --json is. Now the command runs; its messages go unseen."""
    done = subprocess.run(
        ["bash", "-c", f"{sys.executable} -m auvmission {args} 2>&-"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == code, done.stdout
    if code == 0:
        assert isinstance(json.loads(done.stdout), dict)
    else:
        assert done.stdout == ""
