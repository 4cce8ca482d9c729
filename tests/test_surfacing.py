from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auvmission.area import read_area
from auvmission.certainty import prepare
from auvmission.config import load_config
from auvmission.navigation import navigation_model
from auvmission.plan import initial_plan
from auvmission.surfacing import greedy_surfacings, redistribute_surfacings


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


def test_a_transect_too_long_for_vmax_is_reported(reference_area: Path, reference_config: Path) -> None:
    from auvmission.projection import AuvMissionWarning

    config = load_config(reference_config).replace("navigation", max_sigma_m=3.0)
    plan = initial_plan(read_area(reference_area), config)
    with pytest.warns(AuvMissionWarning, match="alone take longer"):
        surfacings = greedy_surfacings(plan)
    assert len(surfacings) >= 9  # still a fix before every transect
