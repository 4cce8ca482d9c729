"""Campaign planning time per km2, and what a second worker buys.

In one run on one machine, with the reference mission file (``samples/reference/mission.toml``:
4 h endurance, 900 Wh, so 20 % reserve leaves 3.2 h a sortie) and no launch point:

1. the reference box (one sortie), planned as ``auvmission plan`` plans it;
2. the reference box scaled to 16 and 64 times its area (4 x 4 and 8 x 8 times its sides, same
   transect direction), which ``plan`` turns into campaigns of sorties by itself, planned on a
   local Dask cluster of ``--workers`` processes;
3. the 16 x campaign again on one worker: the speed-up of the workers over one.

Every figure is the wall-clock time of the whole planning call, blocks and the map across the
seams included. Compare the ratios printed, not the seconds: the machines are shared.

    python benchmarks/bench_campaign.py                  # 1, 16 and 64 x, 2 workers
    python benchmarks/bench_campaign.py --scales 16 --workers 2
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from auvmission.area import area_from_rings
from auvmission.campaign import Campaign, plan_area
from auvmission.config_file import load_config
from auvmission.projection import Projection

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "samples" / "reference"
WIDTH_M, LENGTH_M = 407.08, 500.0


def scaled_reference(factor: float):
    """The reference box (UTM 29N, 407.08 m x 500 m) with each side times sqrt(factor)."""
    proj = Projection.from_crs("EPSG:32629")
    x0, y0 = 520_000.0, 4_561_000.0
    k = math.sqrt(factor)
    w, h = WIDTH_M * k, LENGTH_M * k
    lon, lat = proj.to_lonlat([x0, x0 + w, x0 + w, x0], [y0, y0, y0 + h, y0 + h])
    return area_from_rings([(list(zip(lon.tolist(), lat.tolist(), strict=True)), [])])


def run(factor: float, workers: int) -> dict:
    config = load_config(REFERENCE / "mission.toml").replace("survey", angle_deg=0.0)
    area = scaled_reference(factor)
    start = time.perf_counter()
    planned = plan_area(area, config, workers=workers)
    seconds = time.perf_counter() - start
    km2 = WIDTH_M * LENGTH_M * factor / 1e6
    if isinstance(planned, Campaign):
        sorties, met = len(planned.sorties), planned.met
        ratio, length_h = planned.certainty.min_ratio, planned.schedule.makespan_s / 3600
    else:
        sorties, met = 1, planned.met
        ratio, length_h = planned.certainty.min_ratio, planned.timeline.duration_s / 3600
    return {
        "factor": factor,
        "workers": workers,
        "km2": km2,
        "seconds": seconds,
        "per_km2": seconds / km2,
        "sorties": sorties,
        "met": met,
        "min_ratio": ratio,
        "length_h": length_h,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scales", type=float, nargs="+", default=[16.0, 64.0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-speedup", action="store_true", help="skip the one-worker run")
    args = parser.parse_args()
    rows = [run(1.0, 1)]
    rows += [run(f, args.workers) for f in args.scales]
    one = None
    if not args.no_speedup:
        one = run(args.scales[0], 1)
        rows.append(one)
    ref = rows[0]["per_km2"]
    print("area  workers   km2  sorties  campaign h  MinRatio %  met   plan s  s per km2  / reference")
    for r in rows:
        print(
            f"{r['factor']:4.0f}x {r['workers']:7d} {r['km2']:6.2f} {r['sorties']:8d} {r['length_h']:11.2f} "
            f"{100 * r['min_ratio']:11.3f}  {'yes' if r['met'] else 'NO ':3} {r['seconds']:8.1f} "
            f"{r['per_km2']:10.1f} {r['per_km2'] / ref:12.2f}"
        )
    if one is not None:
        many = next(r for r in rows[1:] if r["factor"] == one["factor"] and r["workers"] == args.workers)
        print(
            f"speed-up of {args.workers} workers over 1 on the {one['factor']:.0f}x campaign: "
            f"{one['seconds'] / many['seconds']:.2f}x"
        )
        print(
            f"per km2 on one worker, {one['factor']:.0f}x campaign over the reference: "
            f"{one['per_km2'] / ref:.2f}x"
        )


if __name__ == "__main__":
    main()
