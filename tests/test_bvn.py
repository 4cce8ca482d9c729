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
