"""The sonar's lateral range curve l(r), its hit set S = {r : l(|r|) >= D_min} and the normal mass
of S, against scipy.stats and Monte Carlo."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import stats
from scipy.special import ndtr

from auvmission.certainty import hit_probability
from auvmission.config import SensorConfig
from auvmission.errors import InputError
from auvmission.sensor import Lrc, interval_probability

INVERSE_CUBE = Lrc("inverse-cube", 50.0, nadir_gap_m=2.0, c_m2=2072.33)


def test_inverse_cube_curve_and_its_reach() -> None:
    r = np.array([2.0, 10.0, 30.0, 49.0])
    assert np.allclose(INVERSE_CUBE(r), 1.0 - np.exp(-2072.33 / r**2), rtol=1e-14)
    assert INVERSE_CUBE(-10.0) == INVERSE_CUBE(10.0)  # signed ranges
    reach = INVERSE_CUBE.reach_m(0.9)
    assert reach == pytest.approx(math.sqrt(2072.33 / math.log(10.0)), rel=1e-12)  # ~30 m
    assert INVERSE_CUBE.hit_intervals(0.9) == ((-reach, -2.0), (2.0, reach))


def test_definite_range_and_table_hit_sets() -> None:
    definite = Lrc("definite-range", 40.0, nadir_gap_m=0.0)
    assert definite.hit_intervals(0.9) == ((-40.0, 40.0),)  # no gap: one merged interval
    table = Lrc.from_config(SensorConfig(lrc="table", table=((0.0, 1.0), (20.0, 1.0), (40.0, 0.0))))
    lo, hi = table.hit_intervals(0.5)[1]
    assert (lo, hi) == (pytest.approx(2.0), pytest.approx(30.0))  # 1 -> 0 from 20 m to 40 m


@pytest.mark.parametrize(
    "kwargs", [{"kind": "cubic"}, {"nadir_gap_m": 60.0}, {"c_m2": 0.0}], ids=["kind", "gap", "c"]
)
def test_bad_curves_are_refused(kwargs) -> None:
    args = {"kind": "inverse-cube", "max_range_m": 50.0, "nadir_gap_m": 2.0, "c_m2": 100.0, **kwargs}
    with pytest.raises(InputError):
        Lrc(**args)


def test_interval_probability_is_the_normal_mass() -> None:
    intervals = ((-30.0, -2.0), (2.0, 30.0))
    mu, sigma = np.array([-40.0, 0.0, 5.0, 29.0]), np.array([3.0, 1.0, 10.0, 0.5])
    expected = sum(stats.norm.cdf(hi, mu, sigma) - stats.norm.cdf(lo, mu, sigma) for lo, hi in intervals)
    assert np.allclose(interval_probability(intervals, mu, sigma), expected, rtol=0, atol=1e-15)
    # sigma 0: the indicator of S
    assert interval_probability(intervals, np.array([0.0, 10.0, 31.0]), 0.0).tolist() == [0.0, 1.0, 0.0]


def test_hit_probability_is_interval_probability_of_the_look() -> None:
    """p_k = P(offset_k - e_k in S): bit for bit the closed form it replaced, and within Monte
    Carlo error of a simulation of the look."""
    rng = np.random.default_rng(7)
    offset = rng.uniform(-60.0, 60.0, 2000)
    sigma = rng.uniform(0.05, 20.0, 2000)
    looks = SimpleNamespace(offset_m=offset)
    intervals = INVERSE_CUBE.hit_intervals(0.9)
    p = hit_probability(looks, sigma, intervals)
    closed = np.zeros(len(offset))
    for lo, hi in intervals:
        closed += ndtr((offset - lo) / sigma) - ndtr((offset - hi) / sigma)
    assert np.array_equal(p, np.clip(closed, 0.0, 1.0))
    k = 17
    e = rng.normal(0.0, sigma[k], 200_000)
    seen = INVERSE_CUBE(offset[k] - e) >= 0.9
    assert p[k] == pytest.approx(seen.mean(), abs=5 * math.sqrt(0.25 / len(e)))
