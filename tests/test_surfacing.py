from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auvmission.area import read_area
from auvmission.certainty import prepare
from auvmission.config_file import load_config
from auvmission.navigation import navigation_model
from auvmission.plan import initial_plan
from auvmission.surfacing import (
    greedy_surfacing_result,
    greedy_surfacings,
    redistribute_surfacings,
    sonar_sigma_violations,
)


@pytest.mark.parametrize("max_sigma", [5.0, 9.0, 15.0], ids=lambda s: f"vmax{s:g}")
def test_greedy_keeps_sigma_within_vmax_at_every_look(
    max_sigma: float, reference_area: Path, reference_config: Path
) -> None:
    config = load_config(reference_config).replace("navigation", max_sigma_m=max_sigma)
    plan = initial_plan(read_area(reference_area), config)
    plan = plan.with_surfacings(greedy_surfacings(plan))
    evaluation = prepare(plan.timeline(), plan.area_xy, config)
    looks = evaluation.looks
    reach = 30.0 + 1e-6  # only looks that can see the cell matter
    near = np.abs(looks.offset_m) <= reach
    sigma = navigation_model(config.navigation).sigma(looks.tau_s[near])
    assert sigma.max() <= max_sigma * (1 + 1e-9)


def test_redistribution_never_raises_the_mean_error(reference_area: Path, reference_config: Path) -> None:
    config = load_config(reference_config).replace("navigation", max_sigma_m=6.0)
    plan = initial_plan(read_area(reference_area), config)
    greedy = greedy_surfacings(plan)
    moved, before, after = redistribute_surfacings(plan, greedy)
    assert len(moved) == len(greedy)
    assert after <= before


@pytest.mark.parametrize("max_sigma", [3.0, 4.5], ids=lambda s: f"vmax{s:g}")
def test_a_transect_too_long_for_vmax_is_split_by_a_surfacing(
    max_sigma: float, reference_area: Path, reference_config: Path
) -> None:
    """A transect longer than one dive at V_max is flown in pieces: surfacings inside the line,
    no sonar leg past max_sigma_m (checked on the written mission's own timeline)."""
    config = load_config(reference_config).replace("navigation", max_sigma_m=max_sigma)
    plan = initial_plan(read_area(reference_area), config)
    result = greedy_surfacing_result(plan)
    inside = [p for p in result.positions if abs(p - round(p)) > 1e-6]
    assert inside and result.split_transects
    timeline = plan.with_surfacings(result.positions).mission_timeline()
    model = navigation_model(config.navigation)
    assert len(sonar_sigma_violations(timeline, model, max_sigma, half_cell_m=2.5)) == 0
    assert len(timeline.fix_time_s) - 1 == len(result.positions)


def test_the_route_timeline_is_the_written_missions(reference_area: Path, reference_config: Path) -> None:
    """The planner's timeline (on the route) equals the one read back from the mission items."""
    for profile in ("ardusub", "generic"):
        config = load_config(reference_config).replace("vehicle", profile=profile)
        plan = initial_plan(read_area(reference_area), config).with_surfacings((2.5, 4.0, 9.75))
        mine, written = plan.timeline(), plan.mission_timeline()
        for name in ("xy0", "xy1", "depth0_m", "depth1_m", "t0_s", "t1_s", "fix_time_s", "fix_xy"):
            np.testing.assert_allclose(getattr(mine, name), getattr(written, name), rtol=0, atol=1e-6)
        assert np.array_equal(mine.seq, written.seq) and np.array_equal(mine.dive, written.dive)
        assert np.array_equal(mine.moving, written.moving)
        assert len(mine.fix_time_s) == 4
