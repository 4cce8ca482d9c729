"""A survey plan: the area, its projection, the lawnmower pattern and where the vehicle surfaces,
as a route in the projected plane (``route.py``) and, once written, as MAVLink mission items."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from auvmission.area import Area, kept_clear, zones_at_the_edge
from auvmission.bathymetry import (
    MIN_CLEARANCE_M,
    MIN_WAYPOINT_DEPTH_M,
    Bathymetry,
    clearance_problems,
    read_bathymetry,
    tolerance_vertices,
    unknown_seabed,
    waypoint_depths,
)
from auvmission.config import MissionConfig
from auvmission.errors import AuvMissionError, AuvMissionWarning, InfeasibleMissionError
from auvmission.items import Mission
from auvmission.pattern import (
    Geometry,
    Pattern,
    auto_angle,
    candidate_headings,
    lawnmower,
    uniform_offsets,
)
from auvmission.projection import Projection
from auvmission.route import Route, TerrainFollowing, make_route, route_mission, route_timeline
from auvmission.timeline import Timeline, build_timeline

__all__ = ["Plan", "initial_plan", "survey_pattern", "transect_angle"]


@dataclass(frozen=True)
class Plan:
    """Everything needed to write a mission: pattern, surfacings and depths, in one CRS.

    ``surfacings`` are path positions on the pattern (vertex index plus the fraction of the way to
    the next vertex; whole numbers surface at a vertex, others split the leg there). ``added``
    are the tolerance waypoints inside legs (path positions and depths) that keep the vehicle at
    ``altitude_m`` above the seabed within ``terrain_tolerance_m``.
    """

    area: Area
    area_xy: Geometry
    projection: Projection
    pattern: Pattern
    config: MissionConfig
    surfacings: tuple[float, ...] = ()
    depths_m: NDArray[np.float64] | None = field(default=None, repr=False)
    bathymetry: Bathymetry | None = field(default=None, repr=False)
    added: tuple[NDArray[np.float64], NDArray[np.float64]] | None = field(default=None, repr=False)
    #: no-go zones beside the area that are not its holes (a campaign block's share of an island)
    no_go_xy: Geometry | None = field(default=None, repr=False)

    def vertex_depths_m(self) -> NDArray[np.float64]:
        """Depth of each path vertex: ``survey.depth_m``, or the seabed minus ``altitude_m``."""
        if self.depths_m is not None:
            return self.depths_m
        return _vertex_depths(self.pattern, self.projection, self.config, self.bathymetry)

    def terrain(self) -> TerrainFollowing | None:
        """How the waypoints follow the seabed (``altitude_frame = "terrain"``), or None."""
        survey = self.config.survey
        if self.bathymetry is None or not survey.follows_terrain:
            return None
        bathy, crs = self.bathymetry, self.projection.crs
        return TerrainFollowing(survey.altitude_m, lambda xy: bathy.depth_at(xy, crs))

    def _path_route(self) -> Route:
        """The path without its surfacings, at the depths (or terrain altitudes) it is flown at."""
        return make_route(self.pattern, self.vertex_depths_m(), (), added=self.added, terrain=self.terrain())

    def check_clearance(self) -> None:
        """Raise when the path comes closer than ``MIN_CLEARANCE_M`` to the seabed (following the
        terrain: when a waypoint's altitude above it is smaller)."""
        if self.bathymetry is None:
            return
        route = self._path_route()
        if route.terrain_alt_m is not None:
            k = int(np.argmin(route.terrain_alt_m))
            low = float(route.terrain_alt_m[k])
            found = None if low >= MIN_CLEARANCE_M else (low, route.xy_m[k], k)
        else:
            found = clearance_problems(route.xy_m, route.depth_m, self.bathymetry, self.projection.crs)
        if found is None:
            return
        clearance, xy, _ = found
        lon, lat = self.projection.to_lonlat(xy[:1], xy[1:])
        survey = self.config.survey
        how = (
            f"altitude_m = {survey.altitude_m}"
            if survey.altitude_m > 0
            else f"survey.depth_m = {survey.depth_m}"
        )
        raise InfeasibleMissionError(
            f"with {how} the vehicle passes {clearance:.1f} m from the seabed (at least {MIN_CLEARANCE_M} m "
            f"needed) at lat {float(lat[0]):.6f}, lon {float(lon[0]):.6f}"
        )

    def altitude_shortfall(self) -> str | None:
        """Where waypoints in the depth frame cannot keep ``altitude_m`` above the seabed (it is
        shallower than ``altitude_m`` plus ``MIN_WAYPOINT_DEPTH_M`` there, so they are written at
        that least depth; in the terrain frame their altitude is written less so), in words; None
        when every one keeps it (found by an audit: the vehicle flew 2 m above a 3 m seabed where
        5 m was asked, without a word)."""
        survey = self.config.survey
        if self.bathymetry is None or not survey.altitude_m > 0:
            return None
        route = self._path_route()
        seabed = self.bathymetry.depth_at(route.xy_m, self.projection.crs)
        if route.terrain_alt_m is not None:  # the terrain frame: the altitude written is cut so
            clamped = route.terrain_alt_m < survey.altitude_m - 1e-6
        else:
            short = seabed - route.depth_m < survey.altitude_m - 1e-6
            clamped = (route.depth_m == MIN_WAYPOINT_DEPTH_M) & short
        where = np.flatnonzero(clamped)
        if not len(where):
            return None
        k = where[np.argmin(seabed[where])]
        lon, lat = self.projection.to_lonlat(route.xy_m[k : k + 1, 0], route.xy_m[k : k + 1, 1])
        return (
            f"{len(where)} waypoint(s) cannot keep altitude_m = {survey.altitude_m:g} m above the seabed, "
            f"which is shallower than {survey.altitude_m + MIN_WAYPOINT_DEPTH_M:g} m there: they are written "
            f"at {MIN_WAYPOINT_DEPTH_M:g} m depth, the least a waypoint is, down to "
            f"{float(seabed[k]) - MIN_WAYPOINT_DEPTH_M:.1f} m above the seabed (at lat {float(lat[0]):.6f}, "
            f"lon {float(lon[0]):.6f})"
        )

    def unknown_seabed(self) -> str | None:
        """Where the submerged path passes over cells the bathymetry has no depth for (NODATA,
        or off the grid), whose seabed clearance nothing can check, in words; None when there
        is none or no bathymetry (found by an audit: a 200 m NODATA hole under ten legs)."""
        if self.bathymetry is None:
            return None
        route = self.route()
        found = unknown_seabed(route.xy_m, route.depth_m, self.bathymetry, self.projection.crs)
        if found is None:
            return None
        lon, lat = self.projection.to_lonlat(found.xy[:1], found.xy[1:])
        return (
            f"{found.legs} submerged leg(s) pass over cells that {self.bathymetry.source} gives no depth "
            f"(NODATA, or off the grid), for up to {found.longest_m:.0f} m (at lat {float(lat[0]):.6f}, "
            f"lon {float(lon[0]):.6f}): their seabed clearance is not checked there"
        )

    def route(self) -> Route:
        """The path with its surfacings, in the projected plane."""
        return make_route(
            self.pattern,
            self.vertex_depths_m(),
            self.surfacings,
            payload=self.config.payload,
            added=self.added,
            terrain=self.terrain(),
            # the waypoint of a surfacing inside a line: the acceptance radius further on, and the
            # overlap past the split point (the vehicle then comes back to it to surface)
            approach_m=self.config.vehicle.acceptance_radius_m + self.config.survey.surfacing_overlap_m,
            sonar_legs=self.config.optimizer.sonar_legs,
        )

    def mission(self) -> Mission:
        """The plan as MAVLink mission items (profile, speed and wait from the configuration)."""
        return route_mission(self.route(), self.projection, self.config.vehicle)

    def timeline(self) -> Timeline:
        """The timeline of the mission this plan writes (computed on the route)."""
        return route_timeline(self.route(), self.config.vehicle)

    def mission_timeline(self) -> Timeline:
        """The timeline of the written mission items, as ``info`` and ``evaluate`` read them."""
        return build_timeline(self.mission(), self.projection, self.config.vehicle)

    @property
    def north_quadrant(self) -> int:
        """Where true north is on the plan's grid (:meth:`Projection.north_quadrant`)."""
        return self.projection.north_quadrant(self.area)

    def pattern_for(self, angle_deg: float, offsets_m: NDArray[np.float64]) -> Pattern:
        """The lawnmower over this plan's area on other sweep lines, by its mission file
        (:func:`survey_pattern`, transect ends extended only where its bathymetry knows the seabed)."""
        return survey_pattern(
            self.area_xy,
            angle_deg,
            offsets_m,
            self.config,
            bathymetry=self.bathymetry,
            crs=self.projection.crs,
            no_go_xy=self.no_go_xy,
            north_quadrant=self.north_quadrant,
        )

    def with_pattern(self, pattern: Pattern, surfacings: tuple[float, ...] = ()) -> Plan:
        return Plan(
            self.area,
            self.area_xy,
            self.projection,
            pattern,
            self.config,
            tuple(sorted(set(float(s) for s in surfacings))),
            None
            if self.bathymetry is None
            else _vertex_depths(pattern, self.projection, self.config, self.bathymetry),
            self.bathymetry,
            _added_vertices(pattern, self.projection, self.config, self.bathymetry),
            self.no_go_xy,
        )

    def with_surfacings(self, surfacings: tuple[float, ...] | list[float]) -> Plan:
        """The plan surfacing at the given path positions (vertex numbers surface at vertices)."""
        return Plan(
            self.area,
            self.area_xy,
            self.projection,
            self.pattern,
            self.config,
            tuple(sorted(set(float(s) for s in surfacings))),
            self.depths_m,
            self.bathymetry,
            self.added,
            self.no_go_xy,
        )


#: ``angle_deg = "auto"`` lays the uniform lawnmower along at most this many hull directions
#: (those needing the fewest transects) ...
AUTO_HEADINGS = 8
#: ... and only along those needing at most this many times the fewest transects.
AUTO_LINE_SLACK = 1.25


def transect_angle(
    area_xy: Geometry, config: MissionConfig, *, no_go_xy: Geometry | None = None, north_quadrant: int = 0
) -> float:
    """The configured transect heading; for ``"auto"``, the hull direction whose uniform
    lawnmower (the mission file's run-outs and end covers, its transits round the holes and
    ``no_go_xy``) is the shortest path, among the :data:`AUTO_HEADINGS` needing the fewest
    transects. The heading is the area's: a bathymetry, which may stop end covers where the
    seabed is not known, does not turn it.

    The count of transects alone misjudges a concave area: across an L-shape's arms the lines
    are cut into pieces whose oblique ends and transits cost more than one line saved (an audit's
    L: 12 lines in 17 pieces, 5,353 m, against 13 lines along an arm, 4,890 m; planned, 5,123 s
    against 2,957 s). Ties go to fewer transects, then the smaller width."""
    survey = config.survey
    if not isinstance(survey.angle_deg, str):
        return float(survey.angle_deg) % 180.0
    spacing, edge = survey.spacing_m, survey.edge_offset_m
    headings = candidate_headings(area_xy, spacing_m=spacing, edge_offset_m=edge)
    fewest = headings[0][0]
    best: tuple[float, int, float, float] | None = None
    for count, width, heading in headings[:AUTO_HEADINGS]:
        if count > AUTO_LINE_SLACK * fewest:
            break
        try:
            offsets = uniform_offsets(area_xy, heading, spacing_m=spacing, edge_offset_m=edge)
            pattern = survey_pattern(
                area_xy, heading, offsets, config, no_go_xy=no_go_xy, north_quadrant=north_quadrant
            )
        except AuvMissionError:  # no lawnmower this way (none may cross it for a whole transect)
            continue
        key = (round(pattern.length_m, 6), count, width, heading)
        if best is None or key < best:
            best = key
    if best is None:  # the planner refuses the area with the reason the fewest transects give
        return auto_angle(area_xy, spacing_m=spacing, edge_offset_m=edge)
    return round(best[3], 9) % 180.0


def survey_pattern(
    area_xy: Geometry,
    angle_deg: float,
    offsets_m: NDArray[np.float64],
    config: MissionConfig,
    *,
    bathymetry: Bathymetry | None = None,
    crs: str = "",
    no_go_xy: Geometry | None = None,
    north_quadrant: int = 0,
) -> Pattern:
    """The lawnmower on the given sweep lines with the mission file's run-outs, end cover and
    start corner (``[survey]``); with ``bathymetry`` (in the plan's ``crs``), a transect end is
    extended only where the seabed is known.

    Each transect is flown at least the vehicle's acceptance radius past the edge where it is
    left: the vehicle turns for the next waypoint that far short of it (``auvmission.timeline``),
    so without it the sonar leg would stop short of the area's edge, and a strip that wide at
    the end of every line would be seen by none of its looks (narrower than a map cell: a map
    aligned with the transects may put no cell centre in it). ``no_go_xy``: no-go zones beside
    the area that are not its holes, ``north_quadrant``: where true north is on the grid, for the
    compass's start corner (:func:`auvmission.pattern.lawnmower`)."""
    survey = config.survey
    return lawnmower(
        area_xy,
        angle_deg,
        offsets_m,
        run_out_m=survey.run_out_m,
        finish_m=config.vehicle.acceptance_radius_m,
        cover_m=survey.cover_ends_m,
        cover_allowed=None if bathymetry is None else _seabed_known(bathymetry, crs),
        start_corner=survey.start_corner,
        no_go_xy=no_go_xy,
        north_quadrant=north_quadrant,
    )


def _seabed_known(bathymetry: Bathymetry, crs: str) -> Callable[[NDArray[np.float64]], NDArray[np.bool_]]:
    """Whether the bathymetry knows the seabed at points (x, y rows in ``crs``)."""

    def known(xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        return np.isfinite(bathymetry.depth_at(xy, crs))

    return known


def initial_plan(area: Area, config: MissionConfig, *, no_go: Area | None = None) -> Plan:
    """The uniform lawnmower over an area, before any surfacing or optimization (``no_go``, in
    lon/lat: no-go zones beside the area that are not its holes, as a campaign block's share of
    an island its edge cuts through)."""
    survey = config.survey
    projection = Projection.for_area(area, crs=survey.crs or None)
    projected = projection.project(area)
    area_xy, no_go_xy = kept_clear(
        projected, survey.no_go_margin_m, None if no_go is None else projection.project(no_go)
    )
    quadrant = projection.north_quadrant(area)
    angle = transect_angle(area_xy, config, no_go_xy=no_go_xy, north_quadrant=quadrant)
    offsets = uniform_offsets(area_xy, angle, spacing_m=survey.spacing_m, edge_offset_m=survey.edge_offset_m)
    bathy = read_bathymetry(survey.bathymetry, crs=survey.bathymetry_crs) if survey.bathymetry else None
    try:
        pattern = survey_pattern(
            area_xy,
            angle,
            offsets,
            config,
            bathymetry=bathy,
            crs=projection.crs,
            no_go_xy=no_go_xy,
            north_quadrant=quadrant,
        )
    except InfeasibleMissionError as exc:
        before = len(getattr(area, "geoms", [area]))
        if survey.no_go_margin_m > 0 and len(getattr(area_xy, "geoms", [area_xy])) > before:
            # found by an audit: the parts were said to be the area's, where the margin made them
            raise InfeasibleMissionError(
                f"{exc} ([survey] no_go_margin_m = {survey.no_go_margin_m:g} parts the area where its "
                "no-go zones, grown by it, reach its edge or each other: a smaller margin keeps it whole)"
            ) from None
        raise
    # said once the pattern is laid (a margin that parts the area is an error instead)
    joined = zones_at_the_edge(projected, survey.no_go_margin_m)
    if joined:
        radius = config.vehicle.acceptance_radius_m
        warnings.warn(
            f"{joined} no-go zone(s), grown by [survey] no_go_margin_m = {survey.no_go_margin_m:g}, "
            f"reach the area's edge and become bays of its outline, where a turn may cut up to the "
            f"acceptance radius ({radius:g} m) into the grown zone: the standoff there is at least "
            f"{max(0.0, survey.no_go_margin_m - radius):g} m, not the margin; a margin larger by the "
            "radius keeps the standoff",
            AuvMissionWarning,
            stacklevel=2,
        )
    depths = None if bathy is None else _vertex_depths(pattern, projection, config, bathy)
    added = _added_vertices(pattern, projection, config, bathy)
    return Plan(
        area,
        area_xy,
        projection,
        pattern,
        config,
        depths_m=depths,
        bathymetry=bathy,
        added=added,
        no_go_xy=no_go_xy,
    )


def _vertex_depths(
    pattern: Pattern, projection: Projection, config: MissionConfig, bathy: Bathymetry | None
) -> NDArray[np.float64]:
    survey = config.survey
    if bathy is None:
        return np.full(len(pattern.path_xy), survey.depth_m)
    return waypoint_depths(
        pattern.path_xy,
        bathy,
        projection.crs,
        depth_m=survey.depth_m,
        altitude_m=survey.altitude_m,
        to_lonlat=projection.to_lonlat,
    )


def _added_vertices(
    pattern: Pattern, projection: Projection, config: MissionConfig, bathy: Bathymetry | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """The tolerance waypoints (depth frame, following the seabed at ``altitude_m``), or None."""
    survey = config.survey
    if bathy is None or not survey.altitude_m > 0 or survey.follows_terrain:
        return None
    return tolerance_vertices(
        pattern.path_xy,
        bathy,
        projection.crs,
        altitude_m=survey.altitude_m,
        tolerance_m=survey.terrain_tolerance_m,
    )
