"""Start-up time of the command line against importing click alone (issue: field laptops).

Run: ``python benchmarks/bench_startup.py`` (prints the median of 15 runs of each command and
their ratio; both timed as whole processes, in one run, on the same machine).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MISSION = ROOT / "samples" / "reference-plan" / "mission.waypoints"
RUNS = 15


def median_s(args: list[str]) -> float:
    times = []
    for _ in range(RUNS):
        start = time.perf_counter()
        subprocess.run(args, check=True, capture_output=True, cwd=ROOT)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    click = median_s([sys.executable, "-c", "import click"])
    rows = [
        ("python -c 'import click'", click),
        ("auvmission --help", median_s([sys.executable, "-m", "auvmission", "--help"])),
        ("auvmission info MISSION", median_s([sys.executable, "-m", "auvmission", "info", str(MISSION)])),
        ("auvmission check MISSION", median_s([sys.executable, "-m", "auvmission", "check", str(MISSION)])),
    ]
    print(f"{'command':<28} {'median s':>9} {'x import click':>14}")
    for name, seconds in rows:
        print(f"{name:<28} {seconds:9.3f} {seconds / click:14.2f}")


if __name__ == "__main__":
    main()
