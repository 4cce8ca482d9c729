"""The fraction of an area below C, from points drawn uniformly in the map's cells, against the
map of cell centres: an independent check of a written mission that does not depend on where
the cell centres fall.

A map takes P(Z >= D_min) at the centre of each cell (5 m along the transects by default), so a
strip narrower than a cell that no sonar leg sees (the last metres of a line, where the vehicle
turns for the next waypoint within its acceptance radius, or where it leaves a line to surface)
may hold no centre at all, and the map then counts none of it. Drawing one point uniformly in
each cell instead samples the area itself: the fraction of points below C estimates the fraction
of the area below C without bias. Each draw is a new set of points; the spread of the draws is
the sampling error.

    python benchmarks/area_fraction.py samples/reference-plan/mission.waypoints \\
        --area samples/reference/area.geojson --config samples/reference/mission.toml --draws 5
"""

from __future__ import annotations

import argparse

import numpy as np

from auvmission.area import read_area
from auvmission.certainty import certainty_map, evaluate_mission, prepare, seabed_for
from auvmission.config_file import load_config
from auvmission.formats import read_mission
from auvmission.timeline import build_timeline
from auvmission.workspace import sampled_workspace


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("mission")
    parser.add_argument("--area", required=True)
    parser.add_argument("--config", required=True)
    parser.add_argument("--draws", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    mission, area, config = read_mission(args.mission), read_area(args.area), load_config(args.config)
    centres, projection, _ = evaluate_mission(mission, area, config)
    timeline = build_timeline(
        mission, projection, config.vehicle, seabed=seabed_for(config.survey, projection.crs)
    )
    area_xy = projection.project(area)
    ws = centres.workspace
    allowed = config.requirements.max_min_ratio
    print(f"{args.mission}: {len(centres.probability)} cells of {ws.cell_m[0]:g} m x {ws.cell_m[1]:g} m")
    print(f"cell centres:        below C {100 * centres.min_ratio:.3f} % (allowed {100 * allowed:.3f} %)")
    rng = np.random.default_rng(args.seed)
    found = []
    for draw in range(args.draws):
        points = sampled_workspace(area_xy, ws.angle_deg, ws.cell_m, rng)
        cmap = certainty_map(prepare(timeline, area_xy, config, workspace=points), config)
        found.append(cmap.min_ratio)
        count = len(cmap.probability)
        print(f"points of draw {draw + 1}:   below C {100 * cmap.min_ratio:.3f} % of {count} points")
    ratios = np.array(found)
    spread = float(ratios.std(ddof=1)) if len(ratios) > 1 else 0.0
    error = spread / np.sqrt(len(ratios))
    print(f"area below C: {100 * ratios.mean():.3f} % +- {100 * error:.3f} % (standard error)")


if __name__ == "__main__":
    main()
