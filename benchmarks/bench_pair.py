"""How far one (lines, surfacings) pair of the time search gets, on the search cells and at full
resolution.

Anneals one pair of ``objective = "time"`` (:mod:`auvmission.shortest`) on a mission file, as the
search does but with a longer patience, then optionally polishes the best candidate by annealing
on the map's own cells (``cell_m``; every failing cell is seen there), and prints the MinRatio on
the search cells, at full resolution (``evaluate``'s map) and the fraction a 10,000-run replay is
expected to find below C, with the mission time. The reference's 10-line, 5-surfacing pair:

    python benchmarks/bench_pair.py 10 5 --steps 3000 --patience 1000 --polish 3000 --restarts 3 \
        --seed 1 -o /tmp/pair.waypoints
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from auvmission.area import read_area
from auvmission.config_file import load_config
from auvmission.formats import waypoints_text
from auvmission.pair_search import anneal_pair
from auvmission.plan import initial_plan
from auvmission.time_search import TimeCandidate, TimeSearch

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "samples" / "reference"


def report(label: str, search: TimeSearch, cand: TimeCandidate, steps: int, seconds: float) -> None:
    full = search.full_resolution(cand)
    replay = search.replay_failures(full.probability) / max(1, len(full.probability))
    print(
        f"{label:8s} steps {steps:5d}  search cells {100 * cand.min_ratio:6.3f} %  "
        f"full resolution {100 * full.min_ratio:6.3f} %  replay (expected) {100 * replay:6.3f} %  "
        f"mission {cand.duration_s:7.1f} s  ({seconds:.0f} s)",
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("lines", type=int)
    parser.add_argument("fixes", type=int)
    parser.add_argument("--area", default=str(REFERENCE / "area.geojson"))
    parser.add_argument("--config", default=str(REFERENCE / "mission.toml"))
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--patience", type=int, default=600)
    parser.add_argument("--polish", type=int, default=0, help="steps on the full-resolution cells")
    parser.add_argument("--restarts", type=int, default=1, help="polishing chains, each from the best")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("-o", "--out", type=Path, help="write the best plan's mission.waypoints here")
    args = parser.parse_args()
    config = load_config(args.config)
    base = initial_plan(read_area(args.area), config)
    rng = np.random.default_rng(args.seed)
    search = TimeSearch(base)
    start = time.perf_counter()
    cand, _, steps, _ = anneal_pair(
        search, args.lines, args.fixes, rng, verify=True, max_steps=args.steps, patience=args.patience
    )
    report("search", search, cand, steps, time.perf_counter() - start)
    if args.polish:
        fine = TimeSearch(base, cell_along_m=config.optimizer.cell_m[0])
        for _ in range(args.restarts):
            start = time.perf_counter()
            first = fine.evaluate(cand.widths_m, cand.positions)
            cand, _, steps, met = anneal_pair(
                fine,
                args.lines,
                args.fixes,
                rng,
                verify=True,
                max_steps=args.polish,
                starts=[first],
                patience=args.patience,
            )
            report("polished", fine, cand, steps, time.perf_counter() - start)
            if met:
                break
    print("widths m", np.round(cand.widths_m, 2).tolist())
    print("surfacings (path positions)", np.round(cand.positions, 3).tolist())
    if args.out is not None:
        args.out.write_text(waypoints_text(cand.plan.mission()))
        print(f"written to {args.out}")


if __name__ == "__main__":
    main()
