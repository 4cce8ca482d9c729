"""CPU time of the time search on the reference, old code against new, alternated in one run.

Plans the reference (``samples/reference/mission.toml``, ``objective = "time"``) with the search
capped at ``--steps`` annealing steps a pair, without table 1 or the baselines, and prints the
process CPU time of the planning call. With ``--against DIR`` (another checkout of auvmission,
e.g. ``git worktree add /tmp/old <commit>``) each round runs both codes in fresh processes, one
after the other (the order alternating), and the ratio new / old is printed: compare ratios
measured in one run, not seconds (the machines are shared and their speed drifts).

    python benchmarks/bench_search.py --steps 400 --against /tmp/old --rounds 4
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "samples" / "reference"

CHILD = """
import sys, time
import auvmission
from auvmission.area import read_area
from auvmission.config_file import load_config
from auvmission.survey import plan_survey
config = load_config(sys.argv[1]).replace("optimizer", iterations=int(sys.argv[2]))
area = read_area(sys.argv[3])
start = time.process_time()
plan_survey(area, config, compare=False)
print(auvmission.__file__)
print(time.process_time() - start)
"""


def cpu_seconds(code: Path, steps: int) -> float:
    """CPU time of one search with the auvmission package found in ``code``."""
    env = {**os.environ, "PYTHONPATH": str(code)}
    args = [str(REFERENCE / "mission.toml"), str(steps), str(REFERENCE / "area.geojson")]
    # run in ``code``: ``python -c`` puts the working directory first on the path, so run from
    # this checkout, both children would import this checkout's package whatever PYTHONPATH says
    done = subprocess.run(
        [sys.executable, "-c", CHILD, *args], env=env, capture_output=True, text=True, check=True, cwd=code
    )
    *_, package, seconds = done.stdout.split()
    if not Path(package).resolve().is_relative_to(code.resolve()):
        raise SystemExit(f"the child imported {package}, not the package in {code}")
    return float(seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400, help="annealing steps a pair (default 400)")
    parser.add_argument("--against", type=Path, help="another checkout of auvmission to compare")
    parser.add_argument("--rounds", type=int, default=4, help="runs of each code (default 4)")
    args = parser.parse_args()
    new_s, old_s = [], []
    for k in range(args.rounds):
        # the order alternates (old-new, new-old, ...): a machine that speeds up or slows down
        # over the run favours neither
        if args.against is not None and k % 2 == 0:
            old_s.append(cpu_seconds(args.against, args.steps))
        new_s.append(cpu_seconds(ROOT, args.steps))
        if args.against is not None and k % 2 == 1:
            old_s.append(cpu_seconds(args.against, args.steps))
        line = f"round {k + 1}: this code {new_s[-1]:.2f} s CPU"
        if old_s:
            line += f", {args.against} {old_s[-1]:.2f} s, ratio {new_s[-1] / old_s[-1]:.2f}"
        print(line, flush=True)
    if old_s:
        print(f"this code / other: {sum(new_s) / sum(old_s):.2f} (sum over {args.rounds} rounds)")


if __name__ == "__main__":
    main()
