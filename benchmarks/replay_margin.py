"""How often a 10,000-run ``replay --check`` finds a written mission short, measured.

Rehearses many independent acceptance replays of a mission on the cells near C
(:func:`auvmission.rehearsal.rehearse_replays`: the others are found below C in every replay or
in none) and prints the distribution of the count of cells they find below C against the count
allowed, and the share of replays whose check fails, with its 95 % interval. With the plan's
``report.json`` beside the mission, it prints what the plan expected too.

    python benchmarks/replay_margin.py samples/reference-plan/mission.waypoints \\
        samples/reference/area.geojson samples/reference/mission.toml --replays 200
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from auvmission.area import read_area
from auvmission.config_file import load_config
from auvmission.formats import read_mission
from auvmission.rehearsal import rehearse_mission


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mission")
    parser.add_argument("area")
    parser.add_argument("config")
    parser.add_argument("--replays", type=int, default=100)
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = load_config(args.config)
    mission, area = read_mission(args.mission), read_area(args.area)
    start = time.perf_counter()

    def shown(done: int, total: int) -> None:
        print(f"\r{done} of {total} replays rehearsed", end="", file=sys.stderr, flush=True)

    rehearsal = rehearse_mission(
        mission,
        area,
        config,
        replays=args.replays,
        runs=args.runs,
        seed=args.seed,
        progress=shown,
    )
    elapsed = time.perf_counter() - start
    print(file=sys.stderr)
    c = rehearsal.counts
    lo, hi = rehearsal.failure_interval()
    q = np.quantile(c, [0.5, 0.9, 0.95, 0.99])
    print(
        f"{args.mission}: {rehearsal.cells:,} cells, {rehearsal.near:,} near C, "
        f"allowed {rehearsal.allowed:.1f}"
    )
    report = Path(args.mission).with_name("report.json")
    if report.exists():
        optimizer = json.loads(report.read_text()).get("optimizer", {})
        if "replay_margin" in optimizer:
            print(f"the plan's report: replay_margin {optimizer['replay_margin']}")
    print(f"expected count (exact map) {rehearsal.expected:.1f}")
    print(
        f"{len(c)} replays of {args.runs:,} runs: count mean {c.mean():.1f}, sd {c.std(ddof=1):.1f}, "
        f"median {q[0]:.0f}, 90 % {q[1]:.0f}, 95 % {q[2]:.0f}, 99 % {q[3]:.0f}, max {c.max()}"
    )
    print(
        f"checks failed: {rehearsal.failed} of {len(c)} ({100 * rehearsal.failure_share:.1f} %, "
        f"95 % interval {100 * lo:.1f} to {100 * hi:.1f} %)"
    )
    print(f"{elapsed:.1f} s, {elapsed / len(c):.2f} s per rehearsed replay")


if __name__ == "__main__":
    main()
