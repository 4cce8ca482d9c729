"""Calibration: the planner's prediction of P(Z >= D_min) against a replay's empirical one
(the reliability table, the mean absolute difference a cell against the binomial noise of the
runs), and the requirements a replayed mission breaks, in words."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from auvmission.certainty import CertaintyMap, certainty_map
from auvmission.config import MissionConfig
from auvmission.enums import ObservationMode

if TYPE_CHECKING:
    from auvmission.replay import Replay

__all__ = ["RELIABILITY_EDGES", "binomial_mad", "calibration", "check", "predictions"]

#: Bin edges of predicted P(Z >= D_min) for the reliability table.
RELIABILITY_EDGES = (0.0, 0.5, 0.9, 0.99, 0.9975, 0.999, 0.9999, 1.0)


def binomial_mad(p: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """E|X/n - p| for X ~ Binomial(n, p) (de Moivre's closed form), per element."""
    from scipy.special import gammaln

    p = np.clip(np.asarray(p, float), 0.0, 1.0)
    m = np.floor(n * p)
    out = np.zeros_like(p)
    inner = (p > 0) & (p < 1) & (m + 1 <= n)
    pi, mi = p[inner], m[inner]
    log = (
        math.log(2.0)
        + (n - mi) * np.log1p(-pi)
        + (mi + 1) * np.log(pi)
        + np.log(mi + 1)
        + gammaln(n + 1)
        - gammaln(mi + 2)
        - gammaln(n - mi)
    )
    out[inner] = np.exp(log) / n
    return out


def calibration(replay: Replay, predicted: CertaintyMap) -> dict[str, Any]:
    """How a prediction compares with the replay cell by cell: mean absolute difference, the
    difference expected from Monte Carlo noise alone if the prediction were exact, and a
    reliability table (predicted bins against the observed frequency)."""
    emp, pred = replay.probability, predicted.probability
    mad = float(np.abs(emp - pred).mean())
    noise = float(binomial_mad(pred, replay.runs).mean())
    rows = []
    edges = RELIABILITY_EDGES
    for k in range(len(edges) - 1):
        lo, hi = edges[k], edges[k + 1]
        mask = (pred >= lo) & ((pred < hi) if k < len(edges) - 2 else (pred <= hi))
        if not mask.any():
            continue
        rows.append(
            {
                "predicted_from": lo,
                "predicted_to": hi,
                "cells": int(mask.sum()),
                "predicted_mean": float(pred[mask].mean()),
                "observed_mean": float(emp[mask].mean()),
            }
        )
    return {
        "observations": predicted.observations,
        "predicted_mean": predicted.mean,
        "predicted_min_ratio": predicted.min_ratio,
        "mean_difference": replay.mean - predicted.mean,
        "mean_abs_difference": mad,
        "monte_carlo_mad": noise,
        "within_monte_carlo_error": mad <= 1.5 * noise + 1e-6,
        "reliability": rows,
    }


def predictions(replay: Replay, config: MissionConfig) -> dict[str, CertaintyMap]:
    """The planner's correlated and independent maps of the replayed mission (same cells)."""
    return {
        mode: certainty_map(replay.evaluation, config, observations=mode)
        for mode in (ObservationMode.CORRELATED.value, ObservationMode.INDEPENDENT.value)
    }


def check(replay: Replay, config: MissionConfig, *, budgets: bool = True) -> list[str]:
    """The requirements a replayed mission breaks, in words (empty when it keeps them all);
    without ``budgets`` the time and energy are not checked (a campaign checks each sortie's)."""
    req, nav, vehicle = config.requirements, config.navigation, config.vehicle
    broken = []
    if replay.min_ratio > req.max_min_ratio:
        broken.append(
            f"empirical MinRatio {replay.min_ratio:.3%} exceeds the allowed {req.max_min_ratio:.3%} "
            f"(cells with P(Z >= Dmin) < C = {req.certainty})"
        )
    if replay.max_sigma_m > nav.max_sigma_m * (1 + 1e-9):
        broken.append(
            f"sigma reaches {replay.max_sigma_m:.2f} m on a sonar leg (max_sigma_m = {nav.max_sigma_m})"
        )
    reserve = f"less reserve_fraction = {vehicle.reserve_fraction:g}"
    if budgets and replay.timeline.duration_s > vehicle.usable_endurance_s:
        broken.append(
            f"the mission takes {replay.timeline.duration_s:.0f} s (endurance_s = {vehicle.endurance_s:.0f} "
            f"{reserve}: {vehicle.usable_endurance_s:.0f} s)"
        )
    if budgets and replay.energy_wh > vehicle.usable_battery_wh:
        broken.append(
            f"the mission needs {replay.energy_wh:.0f} Wh (battery_wh = {vehicle.battery_wh:.0f} "
            f"{reserve}: {vehicle.usable_battery_wh:.0f} Wh)"
        )
    return broken
