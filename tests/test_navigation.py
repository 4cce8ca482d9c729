"""Navigation error models: the INS variance (fix + random walk + velocity bias), LBL's bounded,
time-correlated error, and their samplers against their own covariances."""

from __future__ import annotations

import numpy as np
import pytest

from auvmission.config import NavigationConfig
from auvmission.navigation import InsError, LblError, navigation_model

INS = InsError(fix_sigma_m=0.5, drift_sigma_mps=0.016, random_walk_m2ps=0.01)


def test_ins_variance_is_fix_plus_walk_plus_drift() -> None:
    tau = np.array([0.0, 100.0, 600.0])
    assert np.allclose(INS.variance(tau), 0.25 + 0.01 * tau + 0.016**2 * tau**2, rtol=1e-15)
    assert INS.sigma(600.0) == pytest.approx(np.sqrt(0.25 + 6.0 + 0.016**2 * 360_000))
    assert INS.covariance(0.0, 100.0, 0.0, 300.0, False) == 0.0  # dives are independent
    assert INS.covariance(0.0, 100.0, 0.0, 300.0, True) == pytest.approx(0.25 + 1.0 + 0.016**2 * 30_000)


def test_lbl_is_bounded_and_decorrelates() -> None:
    lbl = LblError(sigma_m=2.0, correlation_time_s=60.0)
    assert lbl.bounded and not INS.bounded
    assert np.all(lbl.sigma(np.array([0.0, 1e6])) == 2.0)
    assert lbl.covariance(0.0, 0.0, 60.0, 60.0, True) == pytest.approx(4.0 * np.exp(-1.0))


@pytest.mark.parametrize("model", [INS, LblError(2.0, 60.0)], ids=["ins", "lbl"])
def test_samples_have_the_models_covariance(model) -> None:
    t = np.array([100.0, 130.0, 190.0])  # LBL: correlations 0.61, 0.37 and 0.22
    tau = t.copy()
    dive = np.zeros(3, np.int64)
    err = model.sample(t, dive, tau, 40_000, np.random.default_rng(5))  # (runs, looks, 2)
    assert err.shape == (40_000, 3, 2)
    cov = np.cov(err[:, :, 0].T)
    expected = model.covariance(t[:, None], tau[:, None], t[None, :], tau[None, :], True)
    tolerance = 5 * np.sqrt(2.0 / 40_000) * np.max(expected)  # 5 standard errors of a covariance
    assert np.allclose(cov, expected, rtol=0, atol=tolerance)
    assert expected[0, 1] > 0.5 * expected[0, 0]  # the errors are correlated, and that is checked


def test_the_mission_file_chooses_the_model() -> None:
    assert isinstance(navigation_model(NavigationConfig()), InsError)
    lbl = navigation_model(NavigationConfig(model="lbl", lbl_sigma_m=3.0))
    assert isinstance(lbl, LblError) and lbl.sigma_m == 3.0
