"""Replay throughput: runs per second of the optimized reference mission.

Replays ``samples/reference-plan/mission.waypoints`` (the output of ``auvmission plan`` on the
reference scenario) over the reference area with the reference mission file, at its 5 m x 1 m
cells, on 1 process and on all cores.

    python benchmarks/bench_replay.py            # 10,000 runs
    python benchmarks/bench_replay.py 2000       # fewer
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from auvmission.area import read_area
from auvmission.config_file import load_config
from auvmission.formats import read_mission
from auvmission.replay import replay_mission

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 10_000
    mission = read_mission(ROOT / "samples" / "reference-plan" / "mission.waypoints")
    area = read_area(ROOT / "samples" / "reference" / "area.geojson")
    config = load_config(ROOT / "samples" / "reference" / "mission.toml")
    cores = os.cpu_count() or 1
    print(f"{runs} runs of the optimized reference mission ({cores} cores)")
    for workers in sorted({1, cores}):
        t = time.perf_counter()
        result = replay_mission(mission, area, config, runs=runs, seed=0, workers=workers)
        elapsed = time.perf_counter() - t
        print(
            f"workers {workers}: {elapsed:6.1f} s, {runs / elapsed:7.0f} runs/s, "
            f"{len(result.evaluation.looks):,} looks, mean {result.mean:.4%}, MinRatio {result.min_ratio:.3%}",  # noqa: E501
            flush=True,
        )


if __name__ == "__main__":
    main()
