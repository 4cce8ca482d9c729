"""Navigation error models (paper section 3): how the horizontal position error of the vehicle
grows between GPS fixes, its covariance between two instants, and sample paths of it.

The error is the same on each horizontal axis and independent between axes.

``ins`` (unbounded, section 3.1): a fix error, a random walk and a velocity bias, independent::

    Var e(tau)           = fix_sigma_m**2 + random_walk_m2ps * tau + drift_sigma_mps**2 * tau**2
    Cov(e(t1), e(t2))    = fix_sigma_m**2 + random_walk_m2ps * min(tau1, tau2)
                           + drift_sigma_mps**2 * tau1 * tau2      (same dive; 0 across dives)

with tau the time since the dive's fix. ``lbl`` (bounded, section 3.2): a stationary error of
constant sigma with an exponential correlation time, the same whether or not the vehicle surfaces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auvmission.config import NavigationConfig
from auvmission.enums import NavigationModelKind

__all__ = [
    "InsError",
    "LblError",
    "NavigationModel",
    "navigation_model",
]


@dataclass(frozen=True, slots=True)
class InsError:
    """Unbounded inertial error reset by GPS fixes."""

    fix_sigma_m: float
    drift_sigma_mps: float
    random_walk_m2ps: float

    bounded = False

    def variance(self, tau_s: ArrayLike) -> NDArray[np.float64]:
        tau = np.asarray(tau_s, float)
        return self.fix_sigma_m**2 + self.random_walk_m2ps * tau + self.drift_sigma_mps**2 * tau**2

    def sigma(self, tau_s: ArrayLike) -> NDArray[np.float64]:
        return np.sqrt(self.variance(tau_s))

    def covariance(
        self,
        t1_s: ArrayLike,
        tau1_s: ArrayLike,
        t2_s: ArrayLike,
        tau2_s: ArrayLike,
        same_dive: ArrayLike,
    ) -> NDArray[np.float64]:
        """Per-axis covariance of the errors at two instants (absolute times and times since
        the fix); zero across dives."""
        tau1, tau2 = np.asarray(tau1_s, float), np.asarray(tau2_s, float)
        cov = (
            self.fix_sigma_m**2
            + self.random_walk_m2ps * np.minimum(tau1, tau2)
            + self.drift_sigma_mps**2 * tau1 * tau2
        )
        return np.where(np.asarray(same_dive, bool), cov, 0.0)

    def sample(
        self,
        t_s: NDArray[np.float64],
        dive: NDArray[np.int64],
        tau_s: NDArray[np.float64],
        runs: int,
        rng: np.random.Generator,
    ) -> NDArray[np.float64]:
        """Error samples of shape (runs, len(t), 2) at instants sorted by time.

        The instants must be sorted by ``t_s``; each dive draws a new fix error, a new velocity
        bias and a new random walk.
        """
        n = len(t_s)
        n_dives = int(dive.max()) + 1 if n else 0
        e0 = rng.normal(0.0, self.fix_sigma_m, (runs, n_dives, 2))
        bias = rng.normal(0.0, self.drift_sigma_mps, (runs, n_dives, 2))
        out = e0[:, dive] + bias[:, dive] * tau_s[None, :, None]
        if self.random_walk_m2ps > 0 and n:
            first = np.r_[True, dive[1:] != dive[:-1]]
            dtau = np.where(first, tau_s, np.diff(tau_s, prepend=0.0))
            steps = (
                rng.normal(0.0, 1.0, (runs, n, 2))
                * np.sqrt(self.random_walk_m2ps * np.maximum(dtau, 0.0))[None, :, None]
            )
            walk = np.cumsum(steps, axis=1)
            # restart the walk at each dive: subtract the cumulative value before the dive
            starts = np.flatnonzero(first)
            offset = np.zeros_like(walk)
            before = np.concatenate([np.zeros((runs, 1, 2)), walk[:, starts[1:] - 1]], axis=1)
            offset[:] = before[:, np.cumsum(first) - 1]
            out += walk - offset
        return out


@dataclass(frozen=True, slots=True)
class LblError:
    """Bounded acoustic (LBL) error: stationary, exponential correlation in time."""

    sigma_m: float
    correlation_time_s: float

    bounded = True

    def variance(self, tau_s: ArrayLike) -> NDArray[np.float64]:
        return np.full(np.shape(tau_s), self.sigma_m**2)

    def sigma(self, tau_s: ArrayLike) -> NDArray[np.float64]:
        return np.sqrt(self.variance(tau_s))

    def covariance(
        self,
        t1_s: ArrayLike,
        tau1_s: ArrayLike,
        t2_s: ArrayLike,
        tau2_s: ArrayLike,
        same_dive: ArrayLike,
    ) -> NDArray[np.float64]:
        dt = np.abs(np.asarray(t1_s, float) - np.asarray(t2_s, float))
        return self.sigma_m**2 * np.exp(-dt / self.correlation_time_s)

    def sample(
        self,
        t_s: NDArray[np.float64],
        dive: NDArray[np.int64],
        tau_s: NDArray[np.float64],
        runs: int,
        rng: np.random.Generator,
    ) -> NDArray[np.float64]:
        n = len(t_s)
        out = np.empty((runs, n, 2))
        if n == 0:
            return out
        rho = np.exp(-np.diff(t_s, prepend=t_s[0]) / self.correlation_time_s)
        noise = rng.normal(0.0, self.sigma_m, (runs, n, 2))
        out[:, 0] = noise[:, 0]
        scale = np.sqrt(1.0 - rho**2)
        for k in range(1, n):  # a recursion over instants, vectorised over runs
            out[:, k] = rho[k] * out[:, k - 1] + scale[k] * noise[:, k]
        return out


NavigationModel = InsError | LblError


def navigation_model(config: NavigationConfig) -> NavigationModel:
    """The error model a mission file's [navigation] section describes."""
    if config.model == NavigationModelKind.LBL:
        return LblError(config.lbl_sigma_m, config.correlation_time_s)
    return InsError(config.fix_sigma_m, config.drift_sigma_mps, config.random_walk_m2ps)
