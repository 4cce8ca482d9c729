"""The bivariate normal CDF and rectangle probabilities, against scipy.stats."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from auvmission.bvn import bvn_cdf, bvn_rectangle


@pytest.mark.parametrize("rho", [-0.999, -0.5, 0.0, 0.3, 0.9, 0.9999], ids=str)
def test_cdf_matches_scipy(rho: float) -> None:
    rng = np.random.default_rng(11)
    h, k = rng.uniform(-4, 4, 40), rng.uniform(-4, 4, 40)
    expected = stats.multivariate_normal([0, 0], [[1, rho], [rho, 1]]).cdf(np.column_stack([h, k]))
    assert np.allclose(bvn_cdf(h, k, rho), expected, rtol=0, atol=2e-7)  # scipy's own accuracy


def test_closed_forms() -> None:
    assert float(bvn_cdf(0.0, 0.0, 0.5)) == pytest.approx(1 / 3, abs=1e-14)  # 1/4 + asin(rho)/(2 pi)
    assert float(bvn_cdf(1.0, 2.0, 0.0)) == pytest.approx(
        stats.norm.cdf(1.0) * stats.norm.cdf(2.0), abs=1e-14
    )
    inf = np.inf
    assert float(bvn_rectangle(-inf, inf, -inf, inf, 0.7)) == pytest.approx(1.0, abs=1e-14)
    assert float(bvn_rectangle(-1.0, 1.0, -inf, inf, 0.7)) == pytest.approx(
        stats.norm.cdf(1) - stats.norm.cdf(-1), abs=1e-12
    )


def _owen(h: np.ndarray, k: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """The CDF by Owen's T formula everywhere (the module's, before its far-limit shortcut)."""
    from scipy.special import ndtr, owens_t

    s = np.sqrt((1.0 - rho) * (1.0 + rho))
    beta = np.where(h * k > 0, 0.0, 0.5)
    return (
        0.5 * (ndtr(h) + ndtr(k))
        - owens_t(h, (k - rho * h) / (h * s))
        - owens_t(k, (h - rho * k) / (k * s))
        - beta
    )


def test_a_limit_far_out_gives_the_other_margin_to_double_precision() -> None:
    """Limits beyond FAR standard deviations skip Owen's T (most of a map's); the CDF there is
    the formula's to within its own rounding, and within P(X > h) of the other margin."""
    from auvmission.bvn import FAR

    rng = np.random.default_rng(5)
    n = 4000
    far = rng.choice([-1.0, 1.0], n) * rng.uniform(FAR, 40.0, n)
    other = rng.uniform(-9.0, 9.0, n)
    rho = rng.uniform(-0.999, 0.999, n)
    for h, k in ((far, other), (other, far)):
        got = bvn_cdf(h, k, rho)
        assert np.abs(got - np.clip(_owen(h, k, rho), 0.0, 1.0)).max() <= 5e-16
        bound = stats.norm.sf(FAR)
        low = (h <= -FAR) | (k <= -FAR)  # P(X <= h) or P(Y <= k) below the bound
        assert np.all(got[low] <= bound)
        margin = stats.norm.cdf(np.where(h >= FAR, k, h))  # the other margin
        assert np.all(np.abs(got[~low] - margin[~low]) <= bound)
    near = rng.uniform(-FAR + 1e-9, FAR - 1e-9, (2, n))  # inside, the formula itself
    assert np.array_equal(bvn_cdf(near[0], near[1], rho), np.clip(_owen(near[0], near[1], rho), 0.0, 1.0))
