from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auvmission.area import read_area
from auvmission.certainty import certainty_map, prepare
from auvmission.config_file import load_config
from auvmission.optimize import offsets_from_widths
from auvmission.pattern import cross_track_extent, lawnmower
from auvmission.plan import initial_plan
from auvmission.scoring import DiveScorer
from auvmission.setting import EvaluationSetting
from auvmission.workspace import make_workspace


@pytest.mark.parametrize("observations", ["correlated", "independent"])
def test_incremental_scoring_equals_a_full_evaluation(
    observations: str, reference_area: Path, reference_config: Path
) -> None:
    """Random candidates (spacings and surfacings anywhere on the path), scored one after the
    other by one scorer that reuses unchanged dives, give the full evaluation's map to 1e-9."""
    config = load_config(reference_config).replace("requirements", observations=observations)
    base = initial_plan(read_area(reference_area), config)
    angle = base.pattern.angle_deg
    ws = make_workspace(base.area_xy, angle, (25.0, 2.0))
    scorer = DiveScorer(ws, EvaluationSetting.from_config(config), search_sigmas=4.0, quad_nodes=16)
    lo, hi = cross_track_extent(base.area_xy, angle)
    rng = np.random.default_rng(11)
    plan = base
    reused = 0
    for step in range(12):
        if step % 4 == 0:  # new spacings: every dive changes
            widths = rng.uniform(0.6, 1.4, 11)
            widths = widths / widths.sum() * (hi - lo)
            pattern = lawnmower(base.area_xy, angle, offsets_from_widths(widths, lo))
            plan = base.with_pattern(pattern)
            fixes = np.sort(rng.uniform(0.5, len(pattern.path_xy) - 1.5, rng.integers(2, 7)))
        else:  # move one surfacing along the path: only the dives either side change
            k = int(rng.integers(len(fixes)))
            low = fixes[k - 1] if k else 0.2
            high = fixes[k + 1] if k + 1 < len(fixes) else len(plan.pattern.path_xy) - 1.2
            fixes[k] = rng.uniform(low, high)
        candidate = plan.with_surfacings(tuple(fixes.tolist()))
        timeline = candidate.timeline()
        scored = scorer.score(timeline)
        full = certainty_map(
            prepare(timeline, base.area_xy, config, workspace=ws, search_sigmas=4.0), config, quad_nodes=16
        )
        np.testing.assert_allclose(scored.probability, full.probability, rtol=0, atol=1e-9)
        reused += scored.dives - scored.rescored
    assert reused > 0  # the moves of one surfacing did reuse dives
    assert scorer.rescored_dives < scorer.scored_dives


def test_the_setting_resolves_the_mission_file(reference_config: Path) -> None:
    config = load_config(reference_config)
    setting = EvaluationSetting.from_config(config)
    assert setting.reach_m == pytest.approx(30.0, abs=0.01)
    assert setting.intervals == ((-setting.reach_m, setting.reach_m),)
    assert setting.cell_m == (5.0, 1.0) and setting.sonar_legs == "parallel"
    assert float(setting.model.sigma(0.0)) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="observations"):
        EvaluationSetting.from_config(config, observations="guess")
