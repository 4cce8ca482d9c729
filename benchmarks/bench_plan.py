"""Wall time of the whole ``plan`` of the reference scenario, and how it grows with the area.

The reference box (407.08 m x 500 m, ten 500 m transects) is widened across the transects to 1, 4
and 16 times its area, so that each transect and dive keeps the reference's physics and only the
number of transects grows (transects run grid north along the 500 m sides). Each size is planned
as ``auvmission plan`` does it (uniform plan, optimiser, full-resolution evaluation of the result,
table 1 and the two baselines), in one process, with the reference mission file whose time and
energy budgets are scaled with the area (so that every size can meet the requirement).

    python benchmarks/bench_plan.py            # 1, 4 and 16 x
    python benchmarks/bench_plan.py 1          # the reference size alone
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from auvmission.area import area_from_rings
from auvmission.config import load_config
from auvmission.projection import Projection
from auvmission.survey import plan_survey

ROOT = Path(__file__).resolve().parent.parent
WIDTH_M, LENGTH_M = 407.08, 500.0


def widened_reference(factor: int):
    proj = Projection.from_crs("EPSG:32629")
    x0, y0 = 520_000.0, 4_561_000.0
    w = WIDTH_M * factor
    lon, lat = proj.to_lonlat([x0, x0 + w, x0 + w, x0], [y0, y0, y0 + LENGTH_M, y0 + LENGTH_M])
    return area_from_rings([(list(zip(lon.tolist(), lat.tolist(), strict=True)), [])])


def main() -> None:
    factors = [int(a) for a in sys.argv[1:]] or [1, 4, 16]
    config = load_config(ROOT / "samples" / "reference" / "mission.toml")
    # transects along the 500 m sides (grid north), so wider areas get more transects, not longer
    config = config.replace("survey", angle_deg=0.0)
    print("area    transects  fixes  iterations  evaluations  mean P %  MinRatio %  met  plan time s")
    for factor in factors:
        area = widened_reference(factor)
        vehicle = config.vehicle
        scaled = config.replace(
            "vehicle", endurance_s=vehicle.endurance_s * factor, battery_wh=vehicle.battery_wh * factor
        )
        t = time.perf_counter()
        survey = plan_survey(area, scaled)
        elapsed = time.perf_counter() - t
        opt = survey.report["optimizer"]
        print(
            f"{factor:3d} x   {survey.report['transects']:9d}  {survey.report['fixes']:5d}  "
            f"{opt['iterations']:10d}  {opt['evaluations']:11d}  {100 * survey.certainty.mean:8.3f}  "
            f"{100 * survey.certainty.min_ratio:10.3f}  {'yes' if survey.met else ' no'}  {elapsed:11.1f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
