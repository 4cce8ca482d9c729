"""How often an acceptance replay finds a mission short: replays rehearsed on the cells near C.

A ``runs``-run replay (``auvmission replay --check``) counts the cells whose empirical
P(Z >= D_min) falls below C, and the check fails when that count passes the allowed one
(``max_min_ratio`` of the cells). The count varies from seed to seed, and more than independent
cells would make it vary: the cells one dive sees share its error in every run, so a replay whose
runs happen to drift far on one dive finds a whole stretch of its cells below C at once. The
count is therefore skewed, with a long upper tail, and a mean and a standard deviation say little
of how often it passes the allowed count.

:func:`rehearse_replays` measures that instead of modelling it. A cell is found below C in a
replay with the binomial probability of ``runs`` draws of its miss probability (from the exact
correlated map, which the replay samples; :func:`auvmission.time_search.found_below_probability`);
a cell whose probability is within ``SURE`` of 1 is counted in every replay, one within ``SURE``
of 0 in none, and the others, the cells near C, are flown as the replay flies them
(:func:`auvmission.replay.seen_in_runs`: the same looks, the same error paths) in as many
independent replays as asked. Their counts are the distribution of the count itself, at a
fraction of a whole replay's cost.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auvmission.area import Area
from auvmission.certainty import certainty_map, prepare
from auvmission.config import MissionConfig
from auvmission.items import Mission
from auvmission.limits import CHECK_REPLAY_RUNS
from auvmission.navigation import InsError
from auvmission.replay import (
    CHUNK_ELEMENTS,
    MAX_CHUNK_RUNS,
    ReplayJob,
    check_replay_arguments,
    flown_timeline,
    replay_job,
    seen_in_runs,
)
from auvmission.setting import EvaluationSetting
from auvmission.time_search import fewest_misses, found_below_probability
from auvmission.timeline import Timeline

__all__ = ["SURE", "Rehearsal", "rehearse_mission", "rehearse_replays"]

#: A cell found below C with a probability within this of 0 or 1 is counted as found so in no
#: replay or in every one (over 100,000 cells, fewer than 1e-4 cells are expected to differ).
SURE = 1e-9
#: The quantiles of the count that :meth:`Rehearsal.to_dict` gives.
QUANTILES = (0.5, 0.9, 0.95, 0.99)


@dataclass(frozen=True, slots=True)
class Rehearsal:
    """The counts of cells below C that independent ``runs``-run replays of one mission find."""

    counts: NDArray[np.int64]
    cells: int
    max_min_ratio: float
    near: int  # cells flown in each rehearsed replay; the others are found as the map has them
    runs: int
    expected: float  # the count a replay finds on average, from the exact correlated map

    @property
    def allowed(self) -> float:
        """The count the check allows (``max_min_ratio`` of the cells)."""
        return self.max_min_ratio * self.cells

    @property
    def failed(self) -> int:
        """Rehearsed replays whose check fails (their MinRatio above ``max_min_ratio``)."""
        return int((self.counts / max(1, self.cells) > self.max_min_ratio).sum())

    @property
    def failure_share(self) -> float:
        return self.failed / max(1, len(self.counts))

    def failure_interval(self, z: float = 1.96) -> tuple[float, float]:
        """Wilson's interval of the share of replays that fail (``z``: 1.96 for 95 %).

        >>> r = Rehearsal(np.array([0, 0, 3, 0]), 100, 0.02, 10, 1000, 1.0)
        >>> [round(v, 3) for v in r.failure_interval()]
        [0.046, 0.699]
        """
        n = len(self.counts)
        if n == 0:
            return 0.0, 1.0
        share = self.failure_share
        centre = (share + z * z / (2 * n)) / (1 + z * z / n)
        half = z * math.sqrt(share * (1 - share) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        return max(0.0, centre - half), min(1.0, centre + half)

    def to_dict(self) -> dict[str, Any]:
        lo, hi = self.failure_interval()
        c = self.counts
        return {
            "replays": len(c),
            "runs": self.runs,
            "cells": self.cells,
            "near_cells": self.near,
            "allowed": self.allowed,
            "expected": self.expected,
            "mean": float(c.mean()) if len(c) else 0.0,
            "sd": float(c.std(ddof=1)) if len(c) > 1 else 0.0,
            "quantiles": {f"{q:g}": float(np.quantile(c, q)) for q in QUANTILES} if len(c) else {},
            "failed": self.failed,
            "failure_share": self.failure_share,
            "failure_interval_95": [lo, hi],
        }


def rehearse_mission(
    mission: Mission,
    area: Area,
    config: MissionConfig,
    *,
    replays: int,
    runs: int = CHECK_REPLAY_RUNS,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> Rehearsal:
    """:func:`rehearse_replays` of a mission (as read from any mission file) over an area in
    (lon, lat) degrees, flown as :func:`auvmission.replay.replay_mission` flies it."""
    timeline, area_xy = flown_timeline(mission, area, config)
    return rehearse_replays(
        timeline, area_xy, config, replays=replays, runs=runs, seed=seed, progress=progress
    )


def rehearse_replays(
    timeline: Timeline,
    area_xy: Any,
    config: MissionConfig,
    *,
    replays: int,
    runs: int = CHECK_REPLAY_RUNS,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> Rehearsal:
    """Rehearse ``replays`` independent ``runs``-run replays of a timeline over an area (in the
    timeline's projected CRS) on the cells near C (see the module docstring).

    Raises
    ------
    InputError
        ``runs`` or ``seed`` that :func:`auvmission.replay.check_replay_arguments` refuses, or
        ``replays`` below 1.
    """
    from auvmission.arguments import whole_number

    check_replay_arguments(runs=runs, seed=seed)
    whole_number(replays, "replays", 1)
    setting = EvaluationSetting.from_config(config)
    evaluation = prepare(timeline, area_xy, config, setting=setting)
    prob = certainty_map(evaluation, config, setting=setting, observations="correlated").probability
    found = found_below_probability(prob, setting.certainty, runs)
    near = (found > SURE) & (found < 1.0 - SURE)
    sure = int((found >= 1.0 - SURE).sum())
    job = replay_job(evaluation, setting).restricted(near)
    per_chunk = int(max(1, min(MAX_CHUNK_RUNS * 8, CHUNK_ELEMENTS // max(1, len(job.t)), runs)))
    counts = np.zeros(replays, np.int64)
    fewest = fewest_misses(runs, setting.certainty)
    fly = _linear_flight(job) if isinstance(job.model, InsError) and job.model.random_walk_m2ps == 0 else None
    for k, child in enumerate(np.random.SeedSequence(seed).spawn(replays)):
        rng = np.random.default_rng(child)
        misses = np.zeros(job.cells, np.int64)
        for start in range(0, runs, per_chunk):
            chunk = min(per_chunk, runs - start)
            seen = seen_in_runs(job, chunk, rng) if fly is None else fly(chunk, rng)
            misses += (~seen).sum(axis=0)
        counts[k] = sure + int((misses >= fewest).sum())
        if progress is not None:
            progress(k + 1, replays)
    return Rehearsal(counts, len(prob), setting.max_min_ratio, int(near.sum()), runs, float(found.sum()))


def _linear_flight(job: ReplayJob) -> Callable[[int, np.random.Generator], NDArray[np.bool_]]:
    """:func:`auvmission.replay.seen_in_runs` for a fix and velocity-bias error (no random walk),
    in the same distribution at a fraction of the cost: the error across a look is linear in its
    dive's four draws (fix error and bias, both axes), so every look's is one matrix product, and
    a cell is seen when one of its looks (sorted by cell) hits."""
    model = job.model
    assert isinstance(model, InsError)
    dives = int(job.dive.max()) + 1 if len(job.t) else 0
    order = np.argsort(job.cell, kind="stable")
    cell, dive, tau = job.cell[order], job.dive[order], job.tau[order]
    normal, offset = job.normal[order], job.offset[order]
    weights = np.zeros((4 * dives, len(order)))  # draws (e0x, e0y, bx, by per dive) -> error across
    columns = np.arange(len(order))
    for axis in (0, 1):
        weights[4 * dive + axis, columns] = normal[:, axis]
        weights[4 * dive + 2 + axis, columns] = normal[:, axis] * tau
    has_looks = np.unique(cell)
    starts = np.searchsorted(cell, has_looks)

    def fly(runs: int, rng: np.random.Generator) -> NDArray[np.bool_]:
        seen = np.zeros((runs, job.cells), bool)
        seen[:, job.always] = True
        if not len(order):
            return seen
        draws = np.empty((runs, dives, 4))
        draws[..., :2] = rng.normal(0.0, model.fix_sigma_m, (runs, dives, 2))
        draws[..., 2:] = rng.normal(0.0, model.drift_sigma_mps, (runs, dives, 2))
        true_range = offset[None, :] - draws.reshape(runs, 4 * dives) @ weights
        hit = np.zeros(true_range.shape, bool)
        for lo, hi in job.intervals:
            hit |= (true_range >= lo) & (true_range <= hi)
        seen[:, has_looks] |= np.logical_or.reduceat(hit, starts, axis=1)
        return seen

    return fly
