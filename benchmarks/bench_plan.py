"""Plan time against evaluation time on the reference, and how plan time grows with the area.

In one run on one machine:

1. the reference plan (``auvmission plan samples/reference/area.geojson --config
   samples/reference/mission.toml``) and one full-resolution ``auvmission evaluate`` of the
   mission it wrote, both timed as whole commands (a new Python process each), and their ratio;
   and ``plan --no-optimize`` the same way: the work every plan does besides its search (table
   1's map, the baselines' maps, the written plan's map, the pictures and files), the floor of
   the ratio;
2. the plan time per km2 of the reference box widened across the transects to 1 and 4 times its
   area (transects run grid north along the 500 m sides, so wider areas get more transects, not
   longer ones; the time and energy budgets are scaled with the area), planned in this process as
   ``auvmission plan`` does it.

    python benchmarks/bench_plan.py            # 1 and 4 x
    python benchmarks/bench_plan.py 1 4 16     # other sizes
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from auvmission.area import area_from_rings
from auvmission.config_file import load_config
from auvmission.projection import Projection
from auvmission.survey import plan_survey

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "samples" / "reference"
WIDTH_M, LENGTH_M = 407.08, 500.0


def widened_reference(factor: int):
    proj = Projection.from_crs("EPSG:32629")
    x0, y0 = 520_000.0, 4_561_000.0
    w = WIDTH_M * factor
    lon, lat = proj.to_lonlat([x0, x0 + w, x0 + w, x0], [y0, y0, y0 + LENGTH_M, y0 + LENGTH_M])
    return area_from_rings([(list(zip(lon.tolist(), lat.tolist(), strict=True)), [])])


def timed_command(*args: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "auvmission", *args], check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    factors = [int(a) for a in sys.argv[1:]] or [1, 4]
    area, config = str(REFERENCE / "area.geojson"), str(REFERENCE / "mission.toml")
    with tempfile.TemporaryDirectory() as tmp:
        plan_s = timed_command("plan", area, "--config", config, "-o", tmp, "--json")
        eval_s = timed_command(
            "evaluate", str(Path(tmp) / "mission.waypoints"), "--area", area, "--config", config, "--json"
        )
        fixed_s = timed_command(
            "plan", area, "--config", config, "-o", str(Path(tmp) / "fixed"), "--no-optimize", "--json"
        )
    print(f"reference plan {plan_s:.1f} s, one full-resolution evaluate {eval_s:.2f} s")
    print(f"ratio plan / evaluate: {plan_s / eval_s:.1f}")
    print(
        f"plan --no-optimize (no search) {fixed_s:.1f} s: ratio {fixed_s / eval_s:.1f}, the floor of the "
        f"ratio; the search is {plan_s - fixed_s:.1f} s of the plan"
    )
    base = load_config(REFERENCE / "mission.toml").replace("survey", angle_deg=0.0)
    print("area    km2    lines  fixes  duration h  MinRatio %  met  plan s  plan s per km2")
    for factor in factors:
        widened = widened_reference(factor)
        vehicle = base.vehicle
        scaled = base.replace(
            "vehicle", endurance_s=vehicle.endurance_s * factor, battery_wh=vehicle.battery_wh * factor
        )
        start = time.perf_counter()
        survey = plan_survey(widened, scaled)
        elapsed = time.perf_counter() - start
        km2 = survey.plan.area_xy.area / 1e6
        print(
            f"{factor:3d} x  {km2:5.2f}  {survey.report['lines']:5d}  {survey.report['fixes']:5d}  "
            f"{survey.timeline.duration_s / 3600:10.2f}  {100 * survey.certainty.min_ratio:10.3f}  "
            f"{'yes' if survey.met else ' no'}  {elapsed:6.1f}  {elapsed / km2:14.1f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
