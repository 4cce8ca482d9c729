"""SITL-style replay: fly a mission file with simulated navigation drift and GPS fixes, many times.

The vehicle executes the mission items with the package's one kinematic timeline
(:func:`auvmission.timeline.build_timeline`): waypoints at their depth and speed, acceptance
radius, surfacings, holds and a fix at the end of each surface wait. In each run the navigation
error is a sample path of the [navigation] model (both axes; fix error, velocity bias and random
walk; a new draw at every fix): the vehicle believes it is on the planned path and truly is at the
planned path plus the error. Each sonar leg sees a cell at the true range, the planned cross-track
offset minus the error across the leg at the moment the leg passes the cell; the cell is detected
in that run when l(true range) >= D_min on at least one pass (Z = max over passes).

Runs are vectorised in chunks and the chunks spread over processes; each chunk draws from its own
child of ``numpy.random.SeedSequence(seed)``, so the result depends on the seed alone, not on the
number of processes. Looks that hit with probability below ``SKIP_P`` are left out and looks above
1 - ``SKIP_P`` count as hits in every run (at most ``SKIP_P`` per look and run).
"""

from __future__ import annotations

import math
import os
import signal
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auvmission.area import Area, kept_clear
from auvmission.arguments import whole_number
from auvmission.certainty import (
    CertaintyMap,
    Evaluation,
    Progress,
    checked_inputs,
    hit_probability,
    look_sigma_m,
    prepare,
    warn_if_unseen,
    warn_near_parallel,
)
from auvmission.config import MissionConfig
from auvmission.errors import AuvMissionError
from auvmission.items import Mission
from auvmission.limits import MAX_REPLAY_RUNS
from auvmission.navigation import NavigationModel
from auvmission.projection import Projection
from auvmission.setting import EvaluationSetting
from auvmission.timeline import Timeline, build_timeline, seabed_for
from auvmission.timeline_queries import last_look_tau_s, sonar_legs
from auvmission.workspace import Looks

__all__ = [
    "ALONG_FAR_SIGMAS",
    "CHUNK_ELEMENTS",
    "MAX_CHUNK_RUNS",
    "MAX_RUNS",
    "RUN_ANGLE_DEG",
    "RUN_GAP_M",
    "SKIP_P",
    "AlongTrack",
    "AlongTrackExposure",
    "ChunkResult",
    "Replay",
    "ReplayJob",
    "along_track_exposure",
    "along_track_of",
    "check_replay_arguments",
    "flown_timeline",
    "replay_job",
    "replay_mission",
    "replay_timeline",
    "seen_in_runs",
    "sonar_runs",
]

#: Looks hitting with probability below this are skipped; above 1 - SKIP_P they always hit.
SKIP_P = 1e-12
#: Elements (runs x looks) of one chunk's error array.
CHUNK_ELEMENTS = 2_000_000
#: Most runs in a chunk.
MAX_CHUNK_RUNS = 256
#: Most runs of one replay (see :data:`auvmission.limits.MAX_REPLAY_RUNS`).
MAX_RUNS = MAX_REPLAY_RUNS


@dataclass(frozen=True)
class Replay:
    """The outcome of N replays of one mission over one area."""

    runs: int
    seed: int
    evaluation: Evaluation
    timeline: Timeline
    probability: NDArray[np.float64]  # empirical P(Z >= D_min) per cell
    detected_fraction: NDArray[np.float64]  # per run
    holes: NDArray[np.int64]  # connected missed regions per run
    largest_hole_m2: NDArray[np.float64]  # per run
    first_run: NDArray[np.bool_] = field(repr=False)  # detection of run 0 per cell
    certainty: float = 0.0
    max_sigma_m: float = 0.0
    energy_wh: float = 0.0
    #: Whether the error along the track was sampled too (``replay --along-track``; not in the maps).
    along_track: bool = False

    @property
    def mean(self) -> float:
        return float(self.probability.mean()) if len(self.probability) else 0.0

    @property
    def min_ratio(self) -> float:
        return float((self.probability < self.certainty).mean()) if len(self.probability) else 0.0

    @property
    def stderr(self) -> NDArray[np.float64]:
        p = self.probability
        return np.sqrt(p * (1.0 - p) / self.runs)

    def as_map(self, values: NDArray[np.float64] | None = None, name: str = "replay") -> CertaintyMap:
        """The empirical map (or other per-cell values) as a :class:`CertaintyMap` for pictures."""
        ev = self.evaluation
        prob = self.probability if values is None else values
        return CertaintyMap(
            name, ev.workspace, prob, self.stderr, prob > 0, ev.lines_v_m, self.certainty, self.stderr
        )

    @property
    def detected_p05(self) -> float:
        """The 5th percentile of the area detected per run."""
        return float(np.quantile(self.detected_fraction, 0.05))

    @property
    def holes_per_run(self) -> float:
        """Mean number of connected missed regions per run."""
        return float(self.holes.mean())

    @property
    def largest_hole_max_m2(self) -> float:
        """The largest missed region of any run, m2."""
        return float(self.largest_hole_m2.max())

    def to_dict(self) -> dict[str, Any]:
        """The replay's block of replay.json (:class:`auvmission.calibration.ReplayReport` adds
        the calibration and the check)."""
        frac = self.detected_fraction
        cell_area = float(np.prod(self.evaluation.workspace.cell_m))
        return {
            "runs": self.runs,
            "seed": self.seed,
            "along_track": self.along_track,
            "cells": len(self.probability),
            "cell_m": list(self.evaluation.workspace.cell_m),
            "mean": self.mean,
            "min_ratio": self.min_ratio,
            "detected_fraction": {
                "mean": float(frac.mean()),
                "p05": self.detected_p05,
                "min": float(frac.min()),
            },
            "holes": {
                "mean_per_run": self.holes_per_run,
                "runs_with_holes": float((self.holes > 0).mean()),
                "largest_m2": self.largest_hole_max_m2,
                "largest_p95_m2": float(np.quantile(self.largest_hole_m2, 0.95)),
                "cell_m2": cell_area,
            },
            "max_sigma_m": self.max_sigma_m,
            "max_time_between_fixes_s": self.timeline.max_time_between_fixes_s(),
            "duration_s": self.timeline.duration_s,
            "energy_wh": self.energy_wh,
            "fixes": self.timeline.fixes,
            "unsupported_items": [{"seq": s, "why": w} for s, w in self.timeline.unsupported],
            "runs_early": [{"seq": s, "why": w} for s, w in self.timeline.run_early],
        }


@dataclass(frozen=True)
class ReplayJob:
    """The looks a replay samples and what every chunk needs (sent once to each worker process)."""

    cell: NDArray[np.int64]
    offset: NDArray[np.float64]
    normal: NDArray[np.float64]
    t: NDArray[np.float64]
    tau: NDArray[np.float64]
    dive: NDArray[np.int64]
    always: NDArray[np.bool_]  # cells some look detects in every run
    cells: int
    grid: NDArray[np.int64]
    model: NavigationModel
    intervals: tuple[tuple[float, float], ...]
    #: With the along-track error: each look's leg direction, and how far along it the cell lies
    #: from the start of the look's sonar run and before its end (:func:`sonar_runs`).
    along: AlongTrack | None = None

    def restricted(self, cells: NDArray[np.bool_]) -> ReplayJob:
        """The same job for some of its cells only (``cells``: a mask over them), numbered anew
        in their order; the looks of the other cells are left out (each run's error path is the
        same at the looks kept), and so is the grid (no holes are counted)."""
        index = np.cumsum(cells) - 1
        keep = cells[self.cell]
        return ReplayJob(
            index[self.cell[keep]],
            self.offset[keep],
            self.normal[keep],
            self.t[keep],
            self.tau[keep],
            self.dive[keep],
            self.always[cells],
            int(cells.sum()),
            np.empty((0, 0), np.int64),
            self.model,
            self.intervals,
            None if self.along is None else self.along.subset(keep),
        )


@dataclass(frozen=True)
class AlongTrack:
    """Per look of a replay job: the unit direction of its leg, and the cell's distance along it
    from the start of the look's sonar run and before the run's end."""

    direction: NDArray[np.float64]
    from_start_m: NDArray[np.float64]
    to_end_m: NDArray[np.float64]

    def subset(self, keep: NDArray[np.bool_] | NDArray[np.int64]) -> AlongTrack:
        return AlongTrack(self.direction[keep], self.from_start_m[keep], self.to_end_m[keep])


#: Consecutive sonar legs of one dive within this angle of each other, and no farther apart
#: than the acceptance radius and this much (the timeline's legs end that far short of a
#: waypoint), are one run of the sonar: a straight line the vehicle flies on.
RUN_ANGLE_DEG = 1.0
RUN_GAP_M = 0.5


def sonar_runs(
    timeline: Timeline, sonar: NDArray[np.bool_], accept_m: float
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """The straight runs of the sonar legs: each segment's run (-1 for none), and each run's start
    and end point (the first leg's start, the last one's end)."""
    run = np.full(len(sonar), -1, np.int64)
    starts: list[NDArray[np.float64]] = []
    ends: list[NDArray[np.float64]] = []
    cos_limit = math.cos(math.radians(RUN_ANGLE_DEG))
    previous = -2
    for k in np.flatnonzero(sonar).tolist():
        d = timeline.xy1[k] - timeline.xy0[k]
        length = float(np.hypot(*d))
        if length <= 0.0:
            continue
        u = d / length
        joined = False
        if previous == k - 1 and timeline.dive[k] == timeline.dive[previous]:
            p = timeline.xy1[previous] - timeline.xy0[previous]
            gap = float(np.hypot(*(timeline.xy0[k] - timeline.xy1[previous])))
            joined = (
                float(p @ u) / max(float(np.hypot(*p)), 1e-12) >= cos_limit and gap <= accept_m + RUN_GAP_M
            )
        if joined:
            run[k] = len(starts) - 1
            ends[-1] = timeline.xy1[k]
        else:
            run[k] = len(starts)
            starts.append(timeline.xy0[k])
            ends.append(timeline.xy1[k])
        previous = k
    return run, np.array(starts, float).reshape(-1, 2), np.array(ends, float).reshape(-1, 2)


@dataclass(frozen=True, slots=True)
class AlongTrackExposure:
    """How far a plan's sonar runs end from where they are planned along the track (the 1-sigma
    navigation error when the vehicle reaches them, which the maps leave out), against the
    run-out past the lines' ends and the overlap at surfacings inside lines that cover it.

    A cell at the edge seen by one run is missed by it when the run ends short of it, with the
    probability Phi(-margin / sigma); it stays within 1 - C when the margin is at least
    ``needed_sigmas`` = Phi^-1(C) sigmas. A line's end on a no-go hole has no run-out (a line is
    not flown into a hole), so any error there is uncovered. A figure is 0 where there is no
    such end; ``terrain`` (``altitude_m`` > 0) says that the overlap cannot be flown.

    >>> e = AlongTrackExposure(9.0, 0.0, 2.807, 0.0, 0.0)
    >>> e.covered, round(e.run_out_needed_m, 1)
    (False, 25.3)
    >>> AlongTrackExposure(9.0, 0.0, 2.807, 30.0, 0.0).note() is None
    True
    >>> AlongTrackExposure(9.0, 0.0, 2.807, 30.0, 0.0, hole_end_sigma_m=4.0).covered
    False
    """

    line_end_sigma_m: float
    surfacing_sigma_m: float
    needed_sigmas: float
    run_out_m: float
    overlap_m: float
    inner_surfacings: int = 0
    hole_end_sigma_m: float = 0.0
    hole_ends: int = 0
    terrain: bool = False

    @classmethod
    def worst(cls, exposures: list[AlongTrackExposure]) -> AlongTrackExposure | None:
        """The largest errors of several plans with one mission file (a campaign's sorties),
        their surfacings inside lines and line ends on holes counted together; None for none."""
        if not exposures:
            return None
        first = exposures[0]
        return cls(
            max(e.line_end_sigma_m for e in exposures),
            max(e.surfacing_sigma_m for e in exposures),
            first.needed_sigmas,
            first.run_out_m,
            first.overlap_m,
            sum(e.inner_surfacings for e in exposures),
            max(e.hole_end_sigma_m for e in exposures),
            sum(e.hole_ends for e in exposures),
            first.terrain,
        )

    @property
    def run_out_needed_m(self) -> float:
        return self.needed_sigmas * self.line_end_sigma_m

    @property
    def overlap_needed_m(self) -> float:
        return self.needed_sigmas * self.surfacing_sigma_m

    @property
    def covered(self) -> bool:
        return (
            self.run_out_m >= self.run_out_needed_m
            and self.overlap_m >= self.overlap_needed_m
            and self.hole_end_sigma_m == 0.0
        )

    def note(self) -> str | None:
        """What the maps leave out, in words, with the keys that cover it (None when covered).
        The figures are lower bounds: a run-out or an overlap lengthens its dive, and the error
        at its end grows with it (rounded up, to a tenth of a metre)."""
        if self.covered:
            return None
        parts = []
        if self.run_out_m < self.run_out_needed_m:
            parts.append(
                f"up to {self.line_end_sigma_m:.1f} m (1 sigma) off at the lines' ends, which [survey] "
                f"run_out_m = {self.run_out_m:g} does not cover (at least {_up(self.run_out_needed_m)} m "
                f"does: Phi^-1(C) = {self.needed_sigmas:.2f} sigma)"
            )
        if self.overlap_m < self.overlap_needed_m:
            cover = (
                "which terrain following (altitude_m > 0) cannot fly with surfacing_overlap_m"
                if self.terrain
                else f"which surfacing_overlap_m = {self.overlap_m:g} does not cover (at least "
                f"{_up(self.overlap_needed_m)} m does)"
            )
            parts.append(
                f"up to {self.surfacing_sigma_m:.1f} m off at the {self.inner_surfacings} surfacing(s) "
                f"inside lines, {cover}"
            )
        if self.hole_end_sigma_m > 0.0:
            parts.append(
                f"up to {self.hole_end_sigma_m:.1f} m off at {self.hole_ends} line end(s) on no-go zones, "
                "where no run-out is flown"
            )
        return (
            "the maps leave out the navigation error along the lines (README: Along-track error): "
            f"the sonar runs end {', and '.join(parts)}; `auvmission replay --along-track --check` "
            "counts the cells below C this leaves"
        )

    def to_dict(self) -> dict[str, Any]:
        """report.json's ``along_track``."""
        return {
            "line_end_sigma_m": round(self.line_end_sigma_m, 3),
            "surfacing_sigma_m": round(self.surfacing_sigma_m, 3),
            "inner_surfacings": self.inner_surfacings,
            "hole_end_sigma_m": round(self.hole_end_sigma_m, 3),
            "hole_ends": self.hole_ends,
            "needed_sigmas": round(self.needed_sigmas, 4),
            "run_out_m": self.run_out_m,
            "run_out_needed_m": round(self.run_out_needed_m, 3),
            "surfacing_overlap_m": self.overlap_m,
            "surfacing_overlap_needed_m": round(self.overlap_needed_m, 3),
            "covered": self.covered,
        }


def _up(metres: float) -> str:
    """A needed length rounded up to a tenth of a metre (the note never says less than needed).

    >>> _up(24.84), _up(25.0)
    ('24.9', '25.0')
    """
    return f"{math.ceil(metres * 10.0 - 1e-9) / 10.0:.1f}"


def along_track_exposure(
    timeline: Timeline,
    area_xy: Any,
    path_xy: NDArray[np.float64],
    surfacings: tuple[float, ...],
    config: MissionConfig,
    *,
    no_go_xy: Any = None,
) -> AlongTrackExposure:
    """The :class:`AlongTrackExposure` of a planned route: its timeline, its area in the plane,
    and its surfacings as positions on the pattern's path ``path_xy`` (vertex index plus the
    fraction of the way to the next vertex: a fraction is a surfacing inside a line).

    The k-th surfacing ends dive k (dive 0 starts at launch): one inside a line counts at that
    dive's largest error on a sonar leg. The sonar runs' starts and ends away from those split
    points (farther than the overlap, the acceptance radius and a metre) are the lines' ends, at
    the error when the vehicle is there; one nearer a hole of the area than its outline is on a
    no-go zone, and so is one on the edge of ``no_go_xy`` (no-go zones beside the area, which is
    cut by them: a campaign block's share of an island; no line is flown past them either).
    """
    from statistics import NormalDist

    import shapely

    setting = EvaluationSetting.from_config(config)
    sonar = sonar_legs(timeline, setting.sonar_legs, payload=setting.payload)
    model = setting.model
    needed = NormalDist().inv_cdf(setting.certainty)
    accept = config.vehicle.acceptance_radius_m
    overlap = config.survey.surfacing_overlap_m
    path = np.asarray(path_xy, np.float64)
    at = np.array(sorted(surfacings), np.float64)
    inside = np.flatnonzero(np.abs(at - np.round(at)) > 1e-9)
    vertex = np.minimum(np.floor(at[inside]).astype(np.int64), len(path) - 2)
    splits = path[vertex] + (at[inside] - vertex)[:, None] * (path[vertex + 1] - path[vertex])
    ending = sonar & np.isin(timeline.dive, inside)  # the sonar legs of the dives that end inside a line
    tau_end = timeline.t1_s[ending] - timeline.fix_time_s[timeline.dive[ending]]
    split = float(model.sigma(tau_end).max()) if ending.any() else 0.0
    run, _, _ = sonar_runs(timeline, sonar, accept)
    valid = np.flatnonzero(run >= 0)
    _, first = np.unique(run[valid], return_index=True)
    _, from_last = np.unique(run[valid][::-1], return_index=True)
    first, last = valid[first], valid[len(valid) - 1 - from_last]
    ends_xy = np.vstack([timeline.xy0[first], timeline.xy1[last]])
    dive = np.concatenate([timeline.dive[first], timeline.dive[last]])
    tau = np.concatenate([timeline.t0_s[first], timeline.t1_s[last]]) - timeline.fix_time_s[dive]
    line_end = np.ones(len(ends_xy), bool)
    if len(splits) and len(ends_xy):
        gap = np.hypot(*(ends_xy[:, None, :] - splits[None, :, :]).transpose(2, 0, 1)).min(axis=1)
        line_end = gap > overlap + accept + RUN_GAP_M + 1.0
    polygons = list(getattr(area_xy, "geoms", [area_xy]))
    holes = shapely.MultiLineString([ring.coords for poly in polygons for ring in poly.interiors])
    outline = shapely.MultiLineString([poly.exterior.coords for poly in polygons])
    on_hole = np.zeros(len(ends_xy), bool)
    points = shapely.points(ends_xy) if len(ends_xy) else None
    if not holes.is_empty and points is not None:
        on_hole = shapely.distance(points, holes) < shapely.distance(points, outline)
    if no_go_xy is not None and not no_go_xy.is_empty and points is not None:
        # a line's end at the edge the area shares with a no-go zone beside it
        on_hole |= shapely.distance(points, no_go_xy) <= 1.0
    sigma = model.sigma(tau) if len(tau) else np.empty(0)
    outer, hole = line_end & ~on_hole, line_end & on_hole
    return AlongTrackExposure(
        float(sigma[outer].max()) if outer.any() else 0.0,
        split,
        needed,
        config.survey.run_out_m,
        overlap,
        len(inside),
        float(sigma[hole].max()) if hole.any() else 0.0,
        int(hole.sum()),
        config.survey.altitude_m > 0,
    )


def along_track_of(
    timeline: Timeline, looks: Looks, ws_xy: NDArray[np.float64], sonar: NDArray[np.bool_], accept_m: float
) -> AlongTrack:
    """The along-track geometry of every look (:class:`AlongTrack`)."""
    run, starts, ends = sonar_runs(timeline, sonar, accept_m)
    d = timeline.xy1[looks.leg] - timeline.xy0[looks.leg]
    u = d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
    r = run[looks.leg]
    cell = ws_xy[looks.cell]
    from_start = np.einsum("ij,ij->i", cell - starts[r], u)
    to_end = np.einsum("ij,ij->i", ends[r] - cell, u)
    return AlongTrack(u, from_start, to_end)


def seen_in_runs(job: ReplayJob, runs: int, rng: np.random.Generator) -> NDArray[np.bool_]:
    """(runs, cells): whether each of ``runs`` runs sees each cell of the job (one error path of
    the navigation model per run, a cell seen when a look's true range is in a hit interval)."""
    seen = np.zeros((runs, job.cells), bool)
    seen[:, job.always] = True
    if len(job.t):
        err = job.model.sample(job.t, job.dive, job.tau, runs, rng)  # (runs, looks, 2)
        across = err[..., 0] * job.normal[None, :, 0] + err[..., 1] * job.normal[None, :, 1]
        r = job.offset[None, :] - across  # true signed range to the cell
        hit = np.zeros(r.shape, bool)
        for lo, hi in job.intervals:
            hit |= (r >= lo) & (r <= hi)
        if job.along is not None:  # the cell is abeam of the vehicle's true track within the run
            a = job.along
            ahead = err[..., 0] * a.direction[None, :, 0] + err[..., 1] * a.direction[None, :, 1]
            hit &= (a.from_start_m[None, :] - ahead >= 0.0) & (a.to_end_m[None, :] + ahead >= 0.0)
        rows, cols = np.nonzero(hit)
        seen[rows, job.cell[cols]] = True
    return seen


_JOB: ReplayJob | None = None


def _init_worker(job: ReplayJob) -> None:
    global _JOB
    _JOB = job


def _init_pool_worker(job: ReplayJob) -> None:
    """A worker process leaves SIGINT (Ctrl-C reaches the whole process group) and SIGTERM to
    its parent, which stops the pool; a worker never prints a traceback of its own."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "SIGTERM"):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _init_worker(job)


ChunkResult = tuple[int, NDArray[Any], NDArray[Any], NDArray[Any], NDArray[Any], NDArray[Any]]


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """End a pool at once: terminate its workers, then shut it down without waiting.

    An interrupt that lands while ``map`` is still submitting can leave the executor's queues
    half-fed, and a graceful ``shutdown(wait=True)`` then waits for ever for workers blocked on an
    empty queue (and so does the interpreter's exit, past any further Ctrl-C). Terminating the
    workers first makes the stop certain. ``_processes`` is the executor's own table of worker
    processes (a private attribute, unchanged since Python 3.8).
    """
    for process in list(getattr(pool, "_processes", {}).values()):
        process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def _run_chunk(task: tuple[int, int, np.random.SeedSequence]) -> ChunkResult:
    index, runs, seed = task
    job = _JOB
    if job is None:  # pragma: no cover - set by the initializer or the serial path
        raise RuntimeError("replay worker not initialised")
    seen = seen_in_runs(job, runs, np.random.default_rng(seed))
    holes, largest = _holes(~seen, job.grid)
    return (
        index,
        seen.sum(axis=0),
        seen.mean(axis=1),
        holes,
        largest,
        (seen[0] if index == 0 else np.empty(0)),
    )


def _holes(missed: NDArray[np.bool_], grid: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Connected (4-neighbour) regions of missed cells in each run: count and largest (cells)."""
    from scipy import ndimage

    runs = missed.shape[0]
    inside = grid >= 0
    stack = np.zeros((runs, *grid.shape), bool)
    stack[:, inside] = missed[:, grid[inside]]
    structure = np.zeros((3, 3, 3), bool)
    structure[1] = [[0, 1, 0], [1, 1, 1], [0, 1, 0]]
    labels, count = ndimage.label(stack, structure=structure)
    if count == 0:
        return np.zeros(runs, np.int64), np.zeros(runs, np.int64)
    flat = labels.reshape(runs, -1)
    run_of = np.zeros(count + 1, np.int64)
    r_idx, c_idx = np.nonzero(flat)
    run_of[flat[r_idx, c_idx]] = r_idx
    sizes = np.bincount(flat[r_idx, c_idx], minlength=count + 1)
    holes = np.bincount(run_of[1:], minlength=runs)
    largest = np.zeros(runs, np.int64)
    np.maximum.at(largest, run_of[1:], sizes[1:])
    return holes, largest


def replay_job(
    evaluation: Evaluation, setting: EvaluationSetting, *, along: AlongTrack | None = None
) -> ReplayJob:
    """The looks a replay samples, in time order (sample paths need it): those neither certain
    to hit (their cells are always seen) nor certain to miss. With ``along`` (the looks'
    along-track geometry) a look is certain to hit only as far from its run's ends as the error
    cannot reach (``ALONG_FAR_SIGMAS`` sigma)."""
    looks, ws = evaluation.looks, evaluation.workspace
    model, intervals = setting.model, setting.intervals
    sigma = look_sigma_m(looks, model)
    p = hit_probability(looks, sigma, intervals)
    always = np.zeros(ws.cells, bool)
    certain = p >= 1.0 - SKIP_P
    if along is not None:
        certain &= np.minimum(along.from_start_m, along.to_end_m) >= ALONG_FAR_SIGMAS * sigma
    always[looks.cell[certain]] = True
    keep = (p > SKIP_P) & ~always[looks.cell]
    order = np.flatnonzero(keep)
    order = order[np.argsort(looks.t_s[order], kind="stable")]  # sample paths need time order
    return ReplayJob(
        looks.cell[order],
        looks.offset_m[order],
        looks.normal[order],
        looks.t_s[order],
        looks.tau_s[order],
        looks.dive[order],
        always,
        ws.cells,
        ws.grid,
        model,
        intervals,
        None if along is None else along.subset(order),
    )


#: Standard deviations of the navigation error beyond which a look's cell is certain to lie on
#: its run, along the track (Phi(-8.3) < 1e-16).
ALONG_FAR_SIGMAS = 8.3


def _chunk_tasks(runs: int, n_looks: int, seed: int) -> list[tuple[int, int, np.random.SeedSequence]]:
    """(index, runs, seed sequence) of each chunk of runs: chunks of at most ``MAX_CHUNK_RUNS``
    runs and ``CHUNK_ELEMENTS`` look samples, each with its own child of the seed."""
    per_chunk = int(max(1, min(MAX_CHUNK_RUNS, CHUNK_ELEMENTS // max(1, n_looks), runs)))
    sizes = [per_chunk] * (runs // per_chunk) + ([runs % per_chunk] if runs % per_chunk else [])
    seeds = np.random.SeedSequence(seed).spawn(len(sizes))
    return list(zip(range(len(sizes)), sizes, seeds, strict=True))


def _fly_chunks(
    job: ReplayJob,
    tasks: list[tuple[int, int, np.random.SeedSequence]],
    workers: int,
    collect: Callable[[ChunkResult], None],
) -> None:
    """Fly the chunks, in this process or in a pool of ``workers``, and collect each result."""
    if workers <= 1 or len(tasks) == 1:
        _init_worker(job)
        try:
            for task in tasks:
                collect(_run_chunk(task))
        finally:
            _init_worker(None)  # type: ignore[arg-type]
        return
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(tasks)), initializer=_init_pool_worker, initargs=(job,)
    )
    try:
        for result in pool.map(_run_chunk, tasks):
            collect(result)
    except BrokenProcessPool:
        _stop_pool(pool)
        raise AuvMissionError(
            "a replay worker process died (out of memory, or killed); nothing was written"
        ) from None
    except BaseException:  # an interrupt: the workers' chunks are of no use any more
        _stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def replay_timeline(
    timeline: Timeline,
    area_xy: Any,
    config: MissionConfig,
    *,
    runs: int,
    seed: int = 0,
    workers: int | None = None,
    progress: Progress | None = None,
    along_track: bool = False,
) -> Replay:
    """Replay a timeline ``runs`` times over an area (in the timeline's projected CRS);
    ``along_track``: sample the error along the track too, so that a cell is seen only where it
    lies abeam of the vehicle's true track within the sonar run (not in the maps, which take
    the error across the track, as the paper does: README, "Along-track error").

    Raises
    ------
    InputError
        ``runs``, ``seed`` or ``workers`` that :func:`check_replay_arguments` refuses.
    """
    check_replay_arguments(runs=runs, seed=seed, workers=workers)
    setting = EvaluationSetting.from_config(config)
    evaluation = prepare(timeline, area_xy, config, setting=setting)
    ws, model = evaluation.workspace, setting.model
    along = None
    if along_track:
        sonar = sonar_legs(timeline, setting.sonar_legs, payload=setting.payload)
        along = along_track_of(timeline, evaluation.looks, ws.xy, sonar, config.vehicle.acceptance_radius_m)
    job = replay_job(evaluation, setting, along=along)
    tasks = _chunk_tasks(runs, len(job.cell), seed)
    hits = np.zeros(ws.cells, np.int64)
    fractions: list[NDArray[np.float64]] = [np.empty(0)] * len(tasks)
    holes: list[NDArray[np.int64]] = [np.empty(0, np.int64)] * len(tasks)
    largest: list[NDArray[np.int64]] = [np.empty(0, np.int64)] * len(tasks)
    first = np.zeros(ws.cells, bool)
    # more processes than cores fly no faster and each holds the job (about 90 MB here)
    cores = os.cpu_count() or 1
    workers = min(workers or cores, cores)
    done = 0

    def collect(result: ChunkResult) -> None:
        nonlocal done, first
        index, h, frac, hole, big, run0 = result
        hits[:] += h
        fractions[index], holes[index], largest[index] = frac, hole, big
        if index == 0:
            first = run0
        done += len(frac)
        if progress is not None:
            progress(done, runs)

    _fly_chunks(job, tasks, workers, collect)
    cell_area = float(np.prod(ws.cell_m))
    sonar = sonar_legs(timeline, setting.sonar_legs, payload=setting.payload)
    tau = last_look_tau_s(timeline, ws.cell_m[0] / 2.0)
    max_sigma = float(model.sigma(tau[sonar]).max()) if sonar.any() else 0.0
    return Replay(
        runs=runs,
        seed=seed,
        evaluation=evaluation,
        timeline=timeline,
        probability=hits / runs,
        detected_fraction=np.concatenate(fractions),
        holes=np.concatenate(holes),
        largest_hole_m2=np.concatenate(largest).astype(np.float64) * cell_area,
        first_run=first,
        certainty=setting.certainty,
        max_sigma_m=max_sigma,
        energy_wh=timeline.energy_wh(config.vehicle),
        along_track=along_track,
    )


def check_replay_arguments(*, runs: int, seed: int, workers: int | None = None) -> None:
    """Refuse a number of runs that is not a whole number from 1 to :data:`MAX_RUNS`, a seed that
    is not a whole number >= 0 and a worker count below 1 (InputError)."""
    why = f"the replay's limit: {MAX_RUNS:,} runs give a per-cell standard error below 0.0016"
    whole_number(runs, "runs", 1, MAX_RUNS, why=why)
    whole_number(seed, "seed", 0)
    if workers is not None:
        whole_number(workers, "workers", 1)


def replay_mission(
    mission: Mission,
    area: Area,
    config: MissionConfig,
    *,
    runs: int,
    seed: int = 0,
    workers: int | None = None,
    progress: Progress | None = None,
    along_track: bool = False,
) -> Replay:
    """Replay a mission (as read from any ``.waypoints`` or ``.plan`` file) over an area.

    The mission is flown ``runs`` times with simulated navigation drift and GPS fixes; each run
    draws where the sonar really looked, and the cells seen give the empirical P(Z >= D_min).

    Parameters
    ----------
    mission
        Any mission (as read by :func:`auvmission.formats.read_mission`).
    area
        The survey area in (lon, lat) degrees.
    config
        The mission file (vehicle, navigation error, sonar, requirement, map cells).
    runs
        Simulated flights (1 to :data:`auvmission.limits.MAX_REPLAY_RUNS`).
    seed
        Seed of the random drift: same seed, same replay.
    workers
        Processes to fly the runs in (default, and at most: every core).
    progress
        Called as ``progress(done, total)``.
    along_track
        Sample the error along the track too (:func:`replay_timeline`).

    Returns
    -------
    Replay
        The empirical certainty a cell, with the runs' statistics.

    Raises
    ------
    InputError
        When an argument is of the wrong type or out of range (``runs``, ``seed``, ``workers``),
        or the area is not a valid polygon.
    """
    check_replay_arguments(runs=runs, seed=seed, workers=workers)
    timeline, area_xy = flown_timeline(mission, area, config)
    warn_near_parallel(timeline, config.optimizer.sonar_legs)
    replayed = replay_timeline(
        timeline,
        area_xy,
        config,
        runs=runs,
        seed=seed,
        workers=workers,
        progress=progress,
        along_track=along_track,
    )
    # as evaluate warns (found by an audit: a replay over the wrong area said only that the
    # requirement was not met at so few runs)
    warn_if_unseen(replayed.evaluation, area, area_xy, timeline, [mission])
    return replayed


def flown_timeline(mission: Mission, area: Area, config: MissionConfig) -> tuple[Timeline, Any]:
    """The timeline a replay flies of a mission, and the area in its projected CRS (the inputs
    checked as :func:`auvmission.certainty.checked_inputs` checks them)."""
    area = checked_inputs(mission, area, config)
    projection = Projection.for_area(area, crs=config.survey.crs or None)
    timeline = build_timeline(
        mission, projection, config.vehicle, seabed=seabed_for(config.survey, projection.crs)
    )
    return timeline, kept_clear(projection.project(area), config.survey.no_go_margin_m)[0]
