"""Start-up: ``auvmission --help`` loads none of the heavy libraries; ``info`` and ``check`` load
only what reading and flying a mission needs (no scipy, matplotlib, pymavlink or dask)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MISSION = ROOT / "samples" / "reference-plan" / "mission.waypoints"
HEAVY = ("numpy", "scipy", "matplotlib", "pymavlink", "shapely", "pyproj", "dask", "fastkml")

PROBE = """
import json, runpy, sys
sys.argv = ["auvmission", *json.loads(sys.argv[1])]
try:
    runpy.run_module("auvmission", run_name="__main__")
except SystemExit:
    pass
print(json.dumps(sorted({m.split(".")[0] for m in sys.modules})), file=sys.stderr)
"""


def loaded(*args: str) -> set[str]:
    done = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(list(args))],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    return set(json.loads(done.stderr.strip().splitlines()[-1])) & set(HEAVY)


def test_help_loads_no_heavy_library() -> None:
    assert loaded("--help") == set()
    assert loaded("plan", "--help") == set()


@pytest.mark.parametrize("verb", ["info", "check"])
def test_info_and_check_load_only_what_they_need(verb: str) -> None:
    assert loaded(verb, str(MISSION)) <= {"numpy", "shapely", "pyproj"}


def test_a_numpy_warning_is_said_in_words() -> None:
    import warnings

    import numpy as np

    from cli.main import warning_text

    with warnings.catch_warnings(record=True) as caught, np.errstate(over="warn"):
        warnings.simplefilter("always")
        np.float64(1e308) * np.float64(10.0)
    (w,) = caught
    text = warning_text(w)
    assert text.startswith("a numerical problem inside auvmission (overflow encountered")
    assert "test_startup.py:" in text and "please report it" in text
