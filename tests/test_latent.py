"""auvmission.latent: the latent-variable integral against the exact pair (bivariate normal) and
against Monte Carlo for three looks."""

from __future__ import annotations

import numpy as np
import pytest

from auvmission.combine import correlated_certainty, hit_probability, look_sigma_m
from auvmission.latent import QUAD_NODES, dropped_beyond, full_table, latent_quadrature
from auvmission.monte_carlo import monte_carlo_certainty
from auvmission.navigation import InsError
from auvmission.workspace import Looks

MODEL = InsError(fix_sigma_m=0.5, drift_sigma_mps=0.02, random_walk_m2ps=0.0)
S = ((-30.0, -2.0), (2.0, 30.0))


def parallel_looks(offset: list[float], tau: list[float]) -> Looks:
    n = len(offset)
    return Looks(
        np.zeros(n, np.int64),
        np.arange(n, dtype=np.int64),
        np.asarray(offset),
        np.asarray(tau),
        np.asarray(tau),
        np.zeros(n, np.int64),
        np.tile([0.0, 1.0], (n, 1)),
    )


def test_a_pair_by_the_integral_is_the_exact_pair() -> None:
    looks = parallel_looks([29.0, -28.5], [600.0, 900.0])
    sigma = look_sigma_m(looks, MODEL)
    p = hit_probability(looks, sigma, S)
    exact, bound = correlated_certainty(looks, p, sigma, 1, MODEL, S)  # two looks: bivariate normal
    assert bound[0] <= 1e-12
    miss = latent_quadrature(looks, np.array([[0, 1]]), MODEL, S, QUAD_NODES)
    assert 1.0 - miss[0] == pytest.approx(exact[0], abs=1e-6)


def test_three_looks_by_the_integral_agree_with_monte_carlo() -> None:
    looks = parallel_looks([28.0, -27.0, 31.0], [300.0, 700.0, 1200.0])
    miss = latent_quadrature(looks, np.array([[0, 1, 2]]), MODEL, S, QUAD_NODES)
    coarse = latent_quadrature(looks, np.array([[0, 1, 2]]), MODEL, S, QUAD_NODES // 2)
    assert abs(miss[0] - coarse[0]) < 1e-4  # the quadrature has converged
    mc, stderr = monte_carlo_certainty(looks, 1, MODEL, S, 40_000, np.random.default_rng(5), None)
    assert abs((1.0 - miss[0]) - mc[0]) <= 5 * stderr[0] + 1e-4


def test_tables_pad_and_count_what_they_leave_out() -> None:
    idx, starts, sizes = np.array([5, 6, 7, 8, 9]), np.array([0, 3]), np.array([3, 2])
    assert full_table(idx, starts, sizes, np.array([0, 1]), 4).tolist() == [[5, 6, 7], [8, 9, -1]]
    p = np.linspace(0.0, 0.9, 10)
    assert dropped_beyond(p, idx, starts, sizes, np.array([0, 1]), 1).tolist() == pytest.approx(
        [0.6 + 0.7, 0.9]
    )


def test_the_integral_of_a_group_does_not_depend_on_the_groups_integrated_with_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The groups are integrated in chunks (QUAD_CHUNK_GROUPS) to bound memory: the chunks must
    part whole groups, so that a cell's certainty is the same whatever the chunk size."""
    import auvmission.latent as latent

    rng = np.random.default_rng(11)
    cells, per = 600, 3
    n = cells * per
    looks = Looks(
        np.repeat(np.arange(cells), per),
        np.tile(np.arange(per), cells),
        rng.uniform(-30.0, 30.0, n),
        rng.uniform(100.0, 1500.0, n),
        rng.uniform(100.0, 1500.0, n),
        np.zeros(n, np.int64),
        np.tile([0.0, 1.0], (n, 1)),
    )
    sigma = look_sigma_m(looks, MODEL)
    p = hit_probability(looks, sigma, S)
    sizes: list[int] = []
    quadrature = latent.latent_quadrature
    monkeypatch.setattr(
        latent, "latent_quadrature", lambda lk, tab, *a: sizes.append(len(tab)) or quadrature(lk, tab, *a)
    )
    maps = []
    for chunk in (4096, 7, 64):
        monkeypatch.setattr(latent, "QUAD_CHUNK_GROUPS", chunk)
        sizes.clear()
        maps.append(correlated_certainty(looks, p, sigma, cells, MODEL, S))
        assert len(sizes) == 2 * max(1, sum(sizes) // 2 // chunk)  # fine and coarse, per chunk
    for prob, bound in maps[1:]:
        assert np.allclose(prob, maps[0][0], rtol=0.0, atol=1e-12)
        assert np.allclose(bound, maps[0][1], rtol=0.0, atol=1e-12)
