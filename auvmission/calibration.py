"""Calibration: the planner's prediction of P(Z >= D_min) against a replay's empirical one
(the reliability table, the mean absolute difference a cell against the binomial noise of the
runs), and the requirements a replayed mission breaks, in words."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from auvmission.certainty import CertaintyMap, certainty_map
from auvmission.config import MissionConfig
from auvmission.enums import ObservationMode
from auvmission.limits import CHECK_REPLAY_RUNS, MAX_REPLAY_RUNS

if TYPE_CHECKING:
    from auvmission.replay import Replay

__all__ = [
    "RELIABILITY_EDGES",
    "Calibration",
    "ReliabilityBin",
    "ReplayReport",
    "binomial_mad",
    "calibration",
    "check",
    "fewest_runs",
    "predictions",
    "replay_report",
]

#: A replay that fails where the exact map meets the requirement suggests this many times its
#: runs: the reference plan's count, 74 +- 19 cells at 10,000 runs (allowed 102; 16 of 200
#: rehearsed replays failed, 2 of 40 whole ones), is 66 +- 7 at 40,000 (``benchmarks/replay_margin.py``).
CLOSER_RUNS = 4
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


@dataclass(frozen=True, slots=True)
class ReliabilityBin:
    """One bin of predicted P(Z >= D_min): its cells, their mean prediction and the frequency
    the replay observed in them."""

    predicted_from: float
    predicted_to: float
    cells: int
    predicted_mean: float
    observed_mean: float

    def to_dict(self) -> dict[str, Any]:
        """One row of ``reliability`` in replay.json."""
        return {
            "predicted_from": self.predicted_from,
            "predicted_to": self.predicted_to,
            "cells": self.cells,
            "predicted_mean": self.predicted_mean,
            "observed_mean": self.observed_mean,
        }


@dataclass(frozen=True, slots=True)
class Calibration:
    """A prediction against the replay (:func:`calibration`)."""

    observations: str
    predicted_mean: float
    predicted_min_ratio: float
    mean_difference: float
    mean_abs_difference: float
    monte_carlo_mad: float
    within_monte_carlo_error: bool
    reliability: tuple[ReliabilityBin, ...]

    def to_dict(self) -> dict[str, Any]:
        """One model's block of ``calibration`` in replay.json."""
        return {
            "observations": self.observations,
            "predicted_mean": self.predicted_mean,
            "predicted_min_ratio": self.predicted_min_ratio,
            "mean_difference": self.mean_difference,
            "mean_abs_difference": self.mean_abs_difference,
            "monte_carlo_mad": self.monte_carlo_mad,
            "within_monte_carlo_error": self.within_monte_carlo_error,
            "reliability": [r.to_dict() for r in self.reliability],
        }


def calibration(replay: Replay, predicted: CertaintyMap) -> Calibration:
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
            ReliabilityBin(lo, hi, int(mask.sum()), float(pred[mask].mean()), float(emp[mask].mean()))
        )
    return Calibration(
        observations=predicted.observations,
        predicted_mean=predicted.mean,
        predicted_min_ratio=predicted.min_ratio,
        mean_difference=replay.mean - predicted.mean,
        mean_abs_difference=mad,
        monte_carlo_mad=noise,
        within_monte_carlo_error=mad <= 1.5 * noise + 1e-6,
        reliability=tuple(rows),
    )


def predictions(replay: Replay, config: MissionConfig) -> dict[str, CertaintyMap]:
    """The planner's correlated and independent maps of the replayed mission (same cells)."""
    return {
        mode: certainty_map(replay.evaluation, config, observations=mode)
        for mode in (ObservationMode.CORRELATED.value, ObservationMode.INDEPENDENT.value)
    }


def fewest_runs(certainty: float) -> int:
    """The fewest replay runs in which a cell at exactly ``certainty`` misses at least once on
    average: with fewer, a replay finds most cells a little below C above it.

    >>> fewest_runs(0.9975), fewest_runs(0.9)
    (400, 10)
    """
    return math.ceil(1.0 / (1.0 - certainty) - 1e-9)


def check(
    replay: Replay,
    config: MissionConfig,
    *,
    budgets: bool = True,
    exact_min_ratio: float | None = None,
    items: int | None = None,
    map_min_ratio: float | None = None,
) -> list[str]:
    """The requirements a replayed mission breaks, in words (empty when it keeps them all);
    without ``budgets`` the time and energy are not checked (a campaign checks each sortie's);
    ``items`` (the mission's, home included) is held to ``max_mission_items``.
    ``exact_min_ratio`` (the exact correlated map's MinRatio, which the replay samples) is named
    when the replay's MinRatio fails where the exact map meets the requirement; for a replay of
    the error along the track, ``map_min_ratio`` (the correlated map's, which leaves it out) says
    whether a failure is the along-track error's or the mission's without it."""
    req, nav, vehicle = config.requirements, config.navigation, config.vehicle
    broken = []
    if replay.min_ratio > req.max_min_ratio:
        fewer = (
            f" at {replay.runs:,} runs (a plan keeps its margin for {CHECK_REPLAY_RUNS:,}: with fewer, "
            "cells a little above C are found below it more often)"
            # found by an audit: said of a replay over an area its sonar never saw, where more
            # runs change nothing
            if replay.runs < CHECK_REPLAY_RUNS and (replay.probability > 0).any()
            else ""
        )
        exact = ""
        if exact_min_ratio is not None and exact_min_ratio <= req.max_min_ratio:
            more = min(CLOSER_RUNS * replay.runs, MAX_REPLAY_RUNS)
            closer = f", and a replay of {more:,} runs measures it closer" if more > replay.runs else ""
            exact = (
                f"; the exact correlated map puts {exact_min_ratio:.3%} below C: the count of cells a "
                "replay finds below C varies from seed to seed (the cells one dive sees are found "
                f"below C together){closer}"
            )
        cells = len(replay.probability)
        found = round(replay.min_ratio * cells)
        along = ""
        if replay.along_track and map_min_ratio is not None and map_min_ratio > req.max_min_ratio:
            # found by an audit: the run-out hint was given where the mission fails without it too
            along = (
                "; the error along the track was sampled (--along-track), which the maps leave out, "
                f"but the correlated map puts {map_min_ratio:.3%} below C without it"
            )
        elif replay.along_track:
            along = (
                "; the error along the track was sampled (--along-track), which the maps leave out: "
                "[survey] run_out_m and surfacing_overlap_m cover a line's ends and its surfacings"
            )
        broken.append(
            f"empirical MinRatio {replay.min_ratio:.3%} exceeds the allowed {req.max_min_ratio:.3%} "
            f"(cells with P(Z >= Dmin) < C = {req.certainty}: {found:,} of {cells:,}, where "
            f"{req.max_min_ratio * cells:,.2f} are allowed){fewer}{exact}{along}"
        )
    elif (replay.probability > 0).any() and replay.runs < (needed := fewest_runs(req.certainty)):
        # found by an audit: 10 runs passed a mission with 11 % of its cells below C, where a
        # cell far below C is most often seen in no missed run at all
        broken.append(
            f"{replay.runs:,} runs are too few to check C = {req.certainty}: a cell at C misses in fewer "
            f"than one of them on average, so cells below C are found above it; fly at least "
            f"{needed:,} (a plan keeps its margin for {CHECK_REPLAY_RUNS:,})"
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
    if budgets and items is not None and vehicle.max_mission_items and items > vehicle.max_mission_items:
        # found by an audit: not checked, where `check`, `info` and a campaign's replay hold it
        broken.append(
            f"the mission has {items} items (home included): the vehicle holds at most "
            f"{vehicle.max_mission_items} (max_mission_items)"
        )
    return broken


@dataclass(frozen=True)
class ReplayReport:
    """A replay with the planner's predictions of it and the requirements it breaks: what
    ``replay`` prints and writes (replay.json is :meth:`to_dict`)."""

    replay: Replay
    calibration: dict[str, Calibration]  # by combination mode: correlated, independent
    broken: tuple[str, ...]

    @property
    def passed(self) -> bool:
        """Whether the replayed mission keeps every requirement."""
        return not self.broken

    def to_dict(self) -> dict[str, Any]:
        """replay.json and ``replay --json``."""
        return {
            **self.replay.to_dict(),
            "calibration": {name: c.to_dict() for name, c in self.calibration.items()},
            "check": {"passed": self.passed, "broken": list(self.broken)},
        }


def replay_report(
    replay: Replay,
    config: MissionConfig,
    *,
    budgets: bool = True,
    more_broken: Sequence[str] = (),
    items: int | None = None,
) -> ReplayReport:
    """Calibrate the replay against the correlated and independent maps (:func:`predictions`) and
    :func:`check` it (``budgets`` and ``more_broken`` as a campaign needs: its sorties' budgets;
    ``items``: the mission's item count, home included, for ``max_mission_items``)."""
    maps = predictions(replay, config)
    tables = {name: calibration(replay, cmap) for name, cmap in maps.items()}
    # the exact map leaves the along-track error out: no hint from it for a replay that samples it
    correlated = maps[ObservationMode.CORRELATED.value].min_ratio
    exact = None if replay.along_track else correlated
    broken = check(
        replay, config, budgets=budgets, exact_min_ratio=exact, items=items, map_min_ratio=correlated
    )
    return ReplayReport(replay, tables, (*broken, *more_broken))
