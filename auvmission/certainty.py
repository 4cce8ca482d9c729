"""The detection-certainty map P(Z >= D_min) (paper section 4.1), for any mission: the map's
cells and the looks at them (:func:`prepare`), the map in one of the combination modes of
:mod:`auvmission.combine` (:func:`certainty_map`), the statistics of the paper's tables 1 and 2
(:class:`CertaintyMap`) and their text (:func:`table_text`).

``correlated`` (exact for the Gaussian error model, with an error bound a cell), ``independent``
(eqs. 7-8) and ``monte-carlo`` (sampled error paths) are explained in :mod:`auvmission.combine`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from auvmission.area import Area, checked_area, kept_clear
from auvmission.arguments import instance_of, one_of, whole_number
from auvmission.combine import (
    correlated_certainty,
    correlated_groups,
    hit_probability,
    independent_certainty,
    look_sigma_m,
    zero_error_covered,
)
from auvmission.config import OBSERVATION_MODES, SONAR_LEGS, MissionConfig
from auvmission.enums import ObservationMode, SonarLegs
from auvmission.errors import AuvMissionWarning, InputError
from auvmission.items import Mission, great_circle_m, positional_items
from auvmission.limits import MAX_MONTE_CARLO_SAMPLES
from auvmission.monte_carlo import Progress, monte_carlo_certainty, tighten_by_monte_carlo
from auvmission.pattern import Geometry, to_track_frame
from auvmission.projection import Projection
from auvmission.setting import EvaluationSetting
from auvmission.timeline import Timeline, build_timeline, seabed_for
from auvmission.timeline_queries import (
    TRANSECT_TOLERANCE_DEG,
    dominant_heading_deg,
    length_share_along,
    near_parallel_left_out,
    sonar_legs,
    submerged_legs,
)
from auvmission.workspace import Looks, Workspace, find_looks, make_workspace

__all__ = [
    "CONFIGURED_SHARE",
    "MAX_LOOKS",
    "MAX_SEARCH_M",
    "SEARCH_SIGMAS",
    "CertaintyMap",
    "Evaluation",
    "Progress",  # from auvmission.monte_carlo, for the modules that import it from here
    "certainty_map",
    "checked_inputs",
    "correlated_groups",  # from auvmission.combine (auvmission.scoring)
    "evaluate_mission",
    "hit_probability",  # from auvmission.combine (auvmission.scoring, auvmission.replay)
    "look_radius_m",
    "look_sigma_m",  # from auvmission.combine (auvmission.scoring, auvmission.replay)
    "mission_heading_deg",
    "prepare",
    "table_text",
    "transect_lines_v",
    "warn_if_unseen",
    "warn_near_parallel",
]

#: Looks are searched within the sonar's reach plus this many sigma of the navigation error
#: (a look further away hits with probability below 1e-15).
SEARCH_SIGMAS = 8.0
MAX_SEARCH_M = 5000.0


@dataclass(frozen=True)
class CertaintyMap:
    """P(Z >= D_min) per workspace cell, with the statistics of the paper's tables 1 and 2."""

    observations: str
    workspace: Workspace
    probability: NDArray[np.float64]
    error_bound: NDArray[np.float64]
    covered: NDArray[np.bool_]
    lines_v_m: NDArray[np.float64]
    certainty: float
    monte_carlo_stderr: NDArray[np.float64] | None = field(default=None, repr=False)
    #: Cells of a correlated map estimated by Monte Carlo (their bound was too loose).
    monte_carlo_cells: int = 0

    @property
    def mean(self) -> float:
        return float(self.probability.mean()) if len(self.probability) else 0.0

    @property
    def min_ratio(self) -> float:
        return float((self.probability < self.certainty).mean()) if len(self.probability) else 0.0

    @property
    def uncovered_ratio(self) -> float:
        return float((~self.covered).mean()) if len(self.covered) else 0.0

    def _lines_across(self) -> NDArray[np.float64]:
        """The transect lines within the area's extent across them (found by an audit: the lines
        of a mission 17,000 km away made subareas of -17,163,060 m)."""
        lo, hi = self.workspace.v_extent_m
        lines = np.asarray(self.lines_v_m, float)
        return lines[(lines >= lo) & (lines <= hi)]

    def subarea_index(self) -> NDArray[np.int64]:
        """Subarea of each cell: 0 before the first line, i between lines i and i+1, N after
        (of the lines within the area's extent)."""
        return np.searchsorted(self._lines_across(), self.workspace.v_m).astype(np.int64)

    def subareas(self) -> list[dict[str, Any]]:
        """Per subarea (between consecutive transect lines within the area's extent, plus the two
        edges): mean, MinRatio contribution (its cells below C over all cells) and spacing."""
        lines = self._lines_across()
        n_lines = len(lines)
        index = self.subarea_index()
        total = max(1, len(self.probability))
        lo, hi = self.workspace.v_extent_m
        bounds = np.concatenate([[lo], lines, [hi]])
        rows = []
        for s in range(n_lines + 1):
            mask = index == s
            p = self.probability[mask]
            rows.append(
                {
                    "index": s + 1,
                    "mean": float(p.mean()) if len(p) else 0.0,
                    "min_ratio": float((p < self.certainty).sum() / total),
                    "spacing_m": float(bounds[s + 1] - bounds[s]),
                    "cells": int(mask.sum()),
                }
            )
        return rows

    def to_dict(self) -> dict[str, Any]:
        return {
            "observations": self.observations,
            "cells": len(self.probability),
            "cell_m": list(self.workspace.cell_m),
            "mean": self.mean,
            "min_ratio": self.min_ratio,
            "uncovered_ratio": self.uncovered_ratio,
            "max_error_bound": float(self.error_bound.max()) if len(self.error_bound) else 0.0,
            "mean_error_bound": float(self.error_bound.mean()) if len(self.error_bound) else 0.0,
            "monte_carlo_cells": int(self.monte_carlo_cells),
            "subareas": self.subareas(),
        }


def transect_lines_v(timeline: Timeline, sonar: NDArray[np.bool_], angle_deg: float) -> NDArray[np.float64]:
    """Cross-track positions of the mission's transect lines (sonar legs merged within 0.5 m)."""
    mid = (timeline.xy0[sonar] + timeline.xy1[sonar]) / 2.0
    if not len(mid):
        return np.empty(0)
    v = np.sort(to_track_frame(mid, angle_deg)[:, 1])
    groups = np.split(v, np.flatnonzero(np.diff(v) > 0.5) + 1)
    return np.array([g.mean() for g in groups])


@dataclass(frozen=True)
class Evaluation:
    """The pieces of an evaluation that do not depend on the combination model."""

    workspace: Workspace
    looks: Looks
    lines_v_m: NDArray[np.float64]
    angle_deg: float


def prepare(
    timeline: Timeline,
    area_xy: Geometry,
    config: MissionConfig,
    *,
    sonar_mode: str | None = None,
    angle_deg: float | None = None,
    workspace: Workspace | None = None,
    search_sigmas: float = SEARCH_SIGMAS,
    setting: EvaluationSetting | None = None,
) -> Evaluation:
    """Workspace and looks of a timeline over an area (``workspace``, when given, must have been
    made for this area, heading and cell size: the optimizer reuses one)."""
    if sonar_mode is not None:
        one_of(sonar_mode, "sonar_mode", SONAR_LEGS)
    resolved = setting or EvaluationSetting.from_config(config)
    mode = sonar_mode or resolved.sonar_legs
    sonar = sonar_legs(timeline, mode, payload=resolved.payload)
    if not sonar.any():
        raise InputError(
            "the mission has no sonar legs: no leg is flown below the surface"
            + {"all": "", "logged": " while the sonar logs"}.get(
                mode, " parallel to the dominant transect direction"
            )
        )
    if workspace is not None:
        angle, ws = workspace.angle_deg, workspace
    else:
        angle = mission_heading_deg(timeline, config) if angle_deg is None else angle_deg
        ws = make_workspace(area_xy, angle, resolved.cell_m)
    radius = look_radius_m(timeline, resolved, search_sigmas)
    if workspace is None:
        ws = _within_look_budget(ws, area_xy, timeline, sonar, radius, resolved.reach_m)
    looks = find_looks(ws, timeline, sonar, radius)
    return Evaluation(ws, looks, transect_lines_v(timeline, sonar, angle), angle)


#: The share of a mission's submerged leg length that must run along the mission file's
#: ``[survey] angle_deg`` for its map to be laid along it when the legs' dominant direction is
#: another (a plan's transects over a strip narrower than its spacing are shorter than its turns).
CONFIGURED_SHARE = 0.25


def mission_heading_deg(timeline: Timeline, config: MissionConfig) -> float:
    """The heading a mission file's map is laid along: its legs' dominant direction, or the
    mission file's ``[survey] angle_deg`` (as the plan lays its lines, modulo 180) when that is a
    number the legs run within ``TRANSECT_TOLERANCE_DEG`` of, so that a map of a planned mission
    has the plan's own cells; a direction a hair short of 180 degrees is 0 (found by an audit: a
    plan at angle_deg = 0 had cells one way, its ``evaluate`` at 179.9999997 degrees the other,
    23,985 against 23,988 cells and 0.108 % below C against 0.175 %).

    >>> from auvmission.config import MissionConfig, SurveyConfig
    >>> from auvmission.timeline import Timeline
    >>> north = Timeline.from_segments(
    ...     np.array([[0.0, 0.0, -1e-6, 500.0, 20.0, 20.0, 0.0, 250.0]]), dive=[0], seq=[1],
    ...     fixes=[(0.0, 0.0, 0.0)], moving=[True])
    >>> mission_heading_deg(north, MissionConfig())
    0.0
    >>> mission_heading_deg(north, MissionConfig(survey=SurveyConfig(angle_deg=180.0)))
    0.0
    """
    submerged = submerged_legs(timeline)
    inferred = dominant_heading_deg(timeline, submerged)
    configured = config.survey.angle_deg
    if not isinstance(configured, str):
        plan = float(configured) % 180.0
        if abs((inferred - plan + 90.0) % 180.0 - 90.0) <= TRANSECT_TOLERANCE_DEG:
            return plan
        # found by an audit: over a strip narrower than the spacing the turns between its
        # transects are longer than they are, and the map of the plan's own mission was laid
        # across the plan's lines, with the turns as its sonar legs
        if length_share_along(timeline, plan, TRANSECT_TOLERANCE_DEG, submerged) >= CONFIGURED_SHARE:
            return plan
    return 0.0 if inferred > 180.0 - 1e-6 else inferred


def look_radius_m(
    timeline: Timeline, setting: EvaluationSetting, search_sigmas: float = SEARCH_SIGMAS
) -> NDArray[np.float64]:
    """How far from each segment looks are searched: the reach plus ``search_sigmas`` sigma of
    the error at the segment's end (at most ``MAX_SEARCH_M``, at least the reach)."""
    tau_end = timeline.t1_s - timeline.fix_time_s[timeline.dive]
    radius = np.minimum(setting.reach_m + search_sigmas * setting.model.sigma(tau_end), MAX_SEARCH_M)
    return np.maximum(radius, min(setting.reach_m, setting.lrc.max_range_m))


#: Most looks (cell, leg pairs) one map holds (about 500 bytes each at the map's peak: an audit
#: measured 5 GB at the limit); a mission whose error grows so large that every leg may see
#: every cell, or an area mapped on very small cells, is evaluated on coarser cells instead.
MAX_LOOKS = 10_000_000
#: Beyond this distance from the area (m), its projection's distances mean nothing: the great circle is said.
FAR_IN_PROJECTION_M = 100_000.0


def _within_look_budget(
    ws: Workspace,
    area_xy: Geometry,
    timeline: Timeline,
    sonar: NDArray[np.bool_],
    radius: NDArray[np.float64],
    reach_m: float,
) -> Workspace:
    du, dv = ws.cell_m
    length = timeline.horizontal_m[sonar]
    estimate = float(np.sum((length / du + 1.0) * (2.0 * radius[sonar] / dv + 1.0)))
    estimate = min(estimate, float(ws.cells) * int(sonar.sum()))
    if estimate <= MAX_LOOKS:
        return ws
    factor = math.sqrt(estimate / MAX_LOOKS)
    coarse = (du * factor, dv * factor)
    # found by an audit: 0.25 m x 0.1 m cells were said to be a position error that lets every leg
    # see cells far away
    far = float(np.median(radius[sonar])) > 2.0 * reach_m
    cause = (
        "this mission's position error lets every leg see cells far away"
        if far
        else f"the cells are too small for the area and its legs (cell_m = [{du:g}, {dv:g}])"
    )
    warnings.warn(
        f"{cause} (about {estimate:.1e} looks at {du:g} m x {dv:g} m cells, at most {MAX_LOOKS:.0e} "
        f"in one map); its map is evaluated at {coarse[0]:.3g} m x {coarse[1]:.3g} m cells",
        AuvMissionWarning,
        stacklevel=3,
    )
    return make_workspace(area_xy, ws.angle_deg, coarse)


def certainty_map(
    evaluation: Evaluation,
    config: MissionConfig,
    *,
    observations: str | None = None,
    samples: int | None = None,
    seed: int | None = None,
    progress: Progress | None = None,
    quad_nodes: int = 0,
    setting: EvaluationSetting | None = None,
) -> CertaintyMap:
    """P(Z >= D_min) over the workspace with the chosen observation model (``quad_nodes``: see
    ``correlated_certainty``; the default is the full, error-estimated integral)."""
    if observations is not None:
        one_of(observations, "observations", OBSERVATION_MODES)
    if samples is not None:
        whole_number(samples, "samples", 1, MAX_MONTE_CARLO_SAMPLES)
    resolved = setting or EvaluationSetting.from_config(config)
    mode = observations or resolved.observations
    intervals = resolved.intervals
    model = resolved.model
    looks, ws = evaluation.looks, evaluation.workspace
    sigma = look_sigma_m(looks, model)
    covered = zero_error_covered(looks, ws.cells, intervals)
    stderr = None
    mc_cells = 0
    if mode == ObservationMode.INDEPENDENT:
        prob = independent_certainty(looks, hit_probability(looks, sigma, intervals), ws.cells)
        bound = np.zeros(ws.cells)
    elif mode == ObservationMode.CORRELATED:
        p = hit_probability(looks, sigma, intervals)
        prob, bound = correlated_certainty(looks, p, sigma, ws.cells, model, intervals, quad_nodes=quad_nodes)
        if not quad_nodes:  # the full evaluation: no loose bound is left standing
            rng = np.random.default_rng(config.optimizer.seed if seed is None else seed)
            n = samples or config.requirements.monte_carlo_samples
            prob, bound, mc_cells = tighten_by_monte_carlo(looks, prob, bound, model, intervals, n, rng)
    elif mode == ObservationMode.MONTE_CARLO:
        rng = np.random.default_rng(config.optimizer.seed if seed is None else seed)
        n = samples or config.requirements.monte_carlo_samples  # both checked: at most the limit
        prob, stderr = monte_carlo_certainty(looks, ws.cells, model, intervals, n, rng, progress)
        # the standard error, but never 0 where every sample agreed (found by an audit: a 1-sample
        # map stated 0 as its largest error and read as exact); as the correlated map's fallback
        bound = np.sqrt((prob * (1.0 - prob) + 1.0 / n) / n)
    else:
        raise InputError(f"observations {mode!r} is not correlated, independent or monte-carlo")
    return CertaintyMap(
        mode,
        ws,
        np.clip(prob, 0.0, 1.0),
        bound,
        covered,
        evaluation.lines_v_m,
        resolved.certainty,
        stderr,
        mc_cells,
    )


def checked_inputs(mission: Any, area: Any, config: Any) -> Area:
    """A verb's mission, area and mission file checked before any work (an :class:`InputError`
    naming what is wrong: a path where a :class:`Mission` belongs, an invalid polygon); the
    area as :func:`auvmission.area.checked_area` returns it."""
    instance_of(mission, "mission", Mission, "a Mission (read one with read_mission)")
    instance_of(config, "config", MissionConfig, "a MissionConfig (load one with load_config)")
    return checked_area(area)


def evaluate_mission(
    mission: Mission,
    area: Area,
    config: MissionConfig,
    *,
    observations: str | None = None,
    sonar_mode: str | None = None,
    samples: int | None = None,
    progress: Progress | None = None,
) -> tuple[CertaintyMap, Projection, Timeline]:
    """Evaluate any mission over an area: projection, timeline, looks and the certainty map.

    Parameters
    ----------
    mission
        Any mission (as read by :func:`auvmission.formats.read_mission`).
    area
        The survey area in (lon, lat) degrees (:func:`auvmission.area.read_area`).
    config
        The mission file: vehicle, navigation error, sonar, requirement and map cells.
    observations
        ``correlated``, ``independent`` or ``monte-carlo`` (default: the mission file's).
    sonar_mode
        ``parallel``, ``all`` or ``logged``: which legs carry sonar data (default: the file's).
    samples
        Monte Carlo samples a cell (default: ``[requirements] monte_carlo_samples``).
    progress
        Called as ``progress(done, total)`` while the map is computed.

    Returns
    -------
    tuple of (CertaintyMap, Projection, Timeline)
        P(Z >= D_min) a cell of the area (paper section 4.1), the projection used and the
        mission as flown.

    Raises
    ------
    InputError
        When an argument is of the wrong type or out of range (``samples``: 1 to
        :data:`auvmission.limits.MAX_MONTE_CARLO_SAMPLES`), the area is not a valid polygon, or
        the mission cannot be flown or has no sonar legs.
    """
    area = checked_inputs(mission, area, config)
    projection = Projection.for_area(area, crs=config.survey.crs or None)
    seabed = seabed_for(config.survey, projection.crs)
    timeline = build_timeline(mission, projection, config.vehicle, seabed=seabed)
    area_xy, _ = kept_clear(projection.project(area), config.survey.no_go_margin_m)
    evaluation = prepare(timeline, area_xy, config, sonar_mode=sonar_mode)
    warn_near_parallel(timeline, sonar_mode or config.optimizer.sonar_legs)
    warn_if_unseen(evaluation, area, area_xy, timeline, [mission])
    cmap = certainty_map(evaluation, config, observations=observations, samples=samples, progress=progress)
    return cmap, projection, timeline


def warn_near_parallel(timeline: Timeline, mode: str) -> None:
    """Warn when ``sonar_legs = "parallel"`` leaves out legs that run nearly along the lines
    (:func:`auvmission.timeline_queries.near_parallel_left_out`)."""
    if mode == SonarLegs.PARALLEL:
        said = near_parallel_left_out(timeline)
        if said:
            warnings.warn(said, AuvMissionWarning, stacklevel=3)


def warn_if_unseen(
    evaluation: Evaluation, area: Area, area_xy: Geometry, timeline: Timeline, missions: Sequence[Mission]
) -> None:
    """Warn when the missions' sonar legs look at none of the area's cells (the mission of
    another area, or the wrong ``--area``), saying how far their nearest point is."""
    if len(evaluation.looks):
        return
    gap_m = shapely.distance(area_xy, shapely.MultiPoint(np.r_[timeline.xy0, timeline.xy1]))
    if gap_m > FAR_IN_PROJECTION_M:  # the area's projection means nothing so far away
        centre = area.representative_point()
        gaps = [
            great_circle_m(centre.y, centre.x, it.lat_deg, it.lon_deg)
            for mission in missions
            for _, it in positional_items(mission)
        ]
        gap_m = min(gaps, default=gap_m)
    warnings.warn(
        f"the mission's sonar legs look at none of the area's cells (its nearest point is "
        f"{gap_m:,.0f} m from the area): is it this area's mission?",
        AuvMissionWarning,
        stacklevel=3,
    )


def table_text(cmap: CertaintyMap) -> str:
    """The paper's table (1 or 2): per subarea P(Z >= D_min) in %, MinRatio and spacing."""
    lines = [
        f"observations: {cmap.observations}, {len(cmap.probability)} cells of "
        f"{cmap.workspace.cell_m[0]:g} m x {cmap.workspace.cell_m[1]:g} m",
        f"mean P(Z >= Dmin) = {cmap.mean:.3%}, MinRatio (P < C = {cmap.certainty}) = "
        f"{cmap.min_ratio:.3%}, uncovered = {cmap.uncovered_ratio:.3%}",
        "Subarea  P(Z>=Dmin) %  MinRatio  Spacing m",
    ]
    for row in cmap.subareas():
        if not row["cells"]:  # a strip narrower than a cell (a campaign's seam): nothing to say
            lines.append(f"{row['index']:7d}  {'no cells':>12}  {'':8}  {row['spacing_m']:9.3f}")
            continue
        lines.append(
            f"{row['index']:7d}  {100 * row['mean']:12.3f}  {row['min_ratio']:8.6f}  {row['spacing_m']:9.3f}"
        )
    bound = float(cmap.error_bound.max()) if len(cmap.error_bound) else 0.0
    if bound > 0:
        label = (
            "Monte Carlo standard error"
            if cmap.observations == ObservationMode.MONTE_CARLO
            else "error bound"
        )
        lines.append(f"largest {label} of a cell: {bound:.2e}")
    return "\n".join(lines)
