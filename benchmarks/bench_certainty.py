"""Throughput of the certainty map: cells x looks per second for each observation model.

A 1 km x 1 km area at 1 m cells, covered by a 45 m lawnmower with the reference scenario's
INS and LRC (greedy surfacings). Monte Carlo is timed on a few hundred samples and scaled to the
5,000 samples that match the exact map's accuracy at P = C = 0.9975 (standard error 7e-4).

    python benchmarks/bench_certainty.py
"""

from __future__ import annotations

import time
from pathlib import Path

from auvmission.area import area_from_rings
from auvmission.certainty import certainty_map, prepare
from auvmission.config_file import load_config
from auvmission.plan import initial_plan
from auvmission.projection import Projection
from auvmission.surfacing import greedy_surfacings

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    config = load_config(ROOT / "samples" / "reference" / "mission.toml")
    config = config.replace("optimizer", cell_m=(1.0, 1.0))
    proj = Projection.from_crs("EPSG:32629")
    x0, y0 = 520_000.0, 4_560_000.0
    lon, lat = proj.to_lonlat([x0, x0 + 1000, x0 + 1000, x0], [y0, y0, y0 + 1000, y0 + 1000])
    area = area_from_rings([(list(zip(lon.tolist(), lat.tolist(), strict=True)), [])])
    plan = initial_plan(area, config)
    plan = plan.with_surfacings(greedy_surfacings(plan))
    timeline = plan.timeline()
    t = time.perf_counter()
    evaluation = prepare(timeline, plan.area_xy, config)
    prep = time.perf_counter() - t
    cells, looks = evaluation.workspace.cells, len(evaluation.looks)
    print(
        f"area 1 km x 1 km, {cells:,} cells of 1 m, {looks:,} looks "
        f"({len(plan.pattern.transects)} transects, {len(timeline.fix_time_s) - 1} surfacings)"
    )
    print(f"workspace and looks: {prep:.2f} s")
    rows = []
    for mode, samples in (("independent", None), ("correlated", None), ("monte-carlo", 200)):
        best = float("inf")
        for _ in range(1 if mode == "monte-carlo" else 3):
            t = time.perf_counter()
            cmap = certainty_map(evaluation, config, observations=mode, samples=samples)
            best = min(best, time.perf_counter() - t)
        if mode == "monte-carlo":
            best *= 5000 / samples
        rows.append((mode, best, cmap.mean))
    print(f"{'mode':12s} {'seconds':>9s} {'cell-looks/s':>14s} {'mean P':>8s}")
    for mode, seconds, mean in rows:
        label = mode + (" (5,000 samples, scaled)" if mode == "monte-carlo" else "")
        print(f"{label:12s} {seconds:9.2f} {looks / seconds:14.3g} {mean:8.4f}")
    ind, cor, mc = (r[1] for r in rows)
    print(f"correlated / independent: {cor / ind:.1f}x; Monte Carlo / correlated: {mc / cor:.0f}x")


if __name__ == "__main__":
    main()
