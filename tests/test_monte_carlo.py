"""auvmission.monte_carlo: the sampled map converges on a closed form, and the loose cells of a
correlated map are tightened within their bound, with a warning."""

from __future__ import annotations

import numpy as np
import pytest

from auvmission.combine import hit_probability, look_sigma_m
from auvmission.errors import AuvMissionWarning
from auvmission.monte_carlo import (
    BOUND_TOLERANCE,
    MC_BOUND_SIGMAS,
    monte_carlo_certainty,
    tighten_by_monte_carlo,
)
from auvmission.navigation import InsError
from auvmission.workspace import Looks

MODEL = InsError(fix_sigma_m=0.5, drift_sigma_mps=0.02, random_walk_m2ps=0.0)
S = ((-30.0, -2.0), (2.0, 30.0))


def one_look_a_cell(offset: list[float], tau: list[float]) -> Looks:
    n = len(offset)
    return Looks(
        np.arange(n, dtype=np.int64),
        np.arange(n, dtype=np.int64),
        np.asarray(offset),
        np.asarray(tau),
        np.asarray(tau),
        np.arange(n, dtype=np.int64),
        np.tile([0.0, 1.0], (n, 1)),
    )


def test_a_single_look_converges_on_its_hit_probability() -> None:
    looks = one_look_a_cell([29.0, 15.0, -29.5], [600.0, 10.0, 900.0])
    p = hit_probability(looks, look_sigma_m(looks, MODEL), S)
    calls: list[tuple[int, int]] = []
    prob, stderr = monte_carlo_certainty(
        looks, 3, MODEL, S, 20_000, np.random.default_rng(1), lambda d, t: calls.append((d, t))
    )
    assert np.all(np.abs(prob - p) <= 5 * stderr + 1e-12)
    assert prob[1] == 1.0 and stderr[1] == 0.0  # mid-swath, just after the fix: always seen
    assert calls[-1] == (20_000, 20_000)


def test_loose_cells_are_tightened_within_their_bound() -> None:
    looks = one_look_a_cell([29.0, 15.0], [600.0, 600.0])
    p = hit_probability(looks, look_sigma_m(looks, MODEL), S)
    lower = np.array([p[0] - 0.2, p[1]])  # cell 0: a loose lower bound, cell 1: exact
    bound = np.array([0.3, 0.0])
    with pytest.warns(AuvMissionWarning, match="estimated by Monte Carlo"):
        prob, new_bound, count = tighten_by_monte_carlo(
            looks, lower, bound, MODEL, S, 20_000, np.random.default_rng(2)
        )
    assert count == 1 and bound[0] > BOUND_TOLERANCE
    assert lower[0] <= prob[0] <= lower[0] + bound[0]
    assert prob[0] == pytest.approx(p[0], abs=new_bound[0])
    assert new_bound[0] < 0.5 * bound[0] and new_bound[0] <= MC_BOUND_SIGMAS * 0.01
    assert prob[1] == lower[1] and new_bound[1] == 0.0


def test_nothing_loose_nothing_done() -> None:
    looks = one_look_a_cell([29.0], [600.0])
    prob, bound, count = tighten_by_monte_carlo(
        looks, np.array([0.5]), np.array([0.0]), MODEL, S, 100, np.random.default_rng(0)
    )
    assert count == 0 and prob.tolist() == [0.5] and bound.tolist() == [0.0]


def test_the_warning_names_the_cells_whose_bound_it_keeps() -> None:
    """Found by an audit: the warning said every loose cell was now within "at most 0.039"
    where the map's largest bound was 0.077 (cells the estimate would not have halved keep their
    own bound, said nothing of), and the samples cut by the work budget went unsaid."""
    import re
    import warnings

    looks = one_look_a_cell([29.0, 15.0], [600.0, 600.0])
    p = hit_probability(looks, look_sigma_m(looks, MODEL), S)
    lower = np.array([p[0] - 0.2, max(p[1] - 0.015, 0.0)])  # 0.3 will halve; 0.02 will not at 200 samples
    bound = np.array([0.3, 0.02])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _, new_bound, count = tighten_by_monte_carlo(
            looks, lower, bound, MODEL, S, 200, np.random.default_rng(2)
        )
    [message] = [str(w.message) for w in caught]
    assert count == 1
    assert (
        "1 more cell keeps its bound (up to 0.02), which 4 standard errors of the estimate would not halve"
        in message
    )
    stated = max(float(x) for x in re.findall(r"(?:at most|up to) ([0-9.e-]+)", message))
    assert stated == pytest.approx(float(new_bound.max()), rel=1e-2)
