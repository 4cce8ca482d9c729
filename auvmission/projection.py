"""Projection of geographic coordinates to a metric plane: the UTM zone of the area's centroid
by default, or a CRS the user names. One transformer pair per plan, always in (x, y) order.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from pyproj import CRS, Proj, Transformer
from pyproj.exceptions import CRSError, ProjError

from auvmission.area import Area
from auvmission.errors import AuvMissionWarning, InputError

__all__ = ["MAX_SCALE_ERROR", "ROUND_TRIP_DEG", "WARN_SCALE_ERROR", "Projection", "proj_reason", "utm_epsg"]

#: A named CRS whose scale is off by more than this anywhere over the area is refused, and one off
#: by more than the warning's is planned with a warning (a UTM zone is off by at most 0.1 % in
#: the zone, about 0.4 % 3 degrees beyond its edge, 4.9 % two zones away at 41 N; Web Mercator
#: at 41 N by 33 %).
MAX_SCALE_ERROR = 0.02
WARN_SCALE_ERROR = 0.005


def utm_epsg(lon_deg: float, lat_deg: float) -> int:
    """EPSG code of the WGS 84 UTM zone holding a point (the standard 6-degree zones).

    The zones are pyproj's: ``pyproj.database.query_utm_crs_info`` gives the same zone for every
    point inside one (tests/test_projection.py checks a lattice over the globe against it).
    This formula stays because that query reads PROJ's database, 60 to 250 ms a call on this
    machine against microseconds here (a plan asks three times, ``info`` and ``check`` once),
    and because on the edges pyproj gives no single answer, where this one does:

    - on a zone boundary (a multiple of 6 degrees) pyproj lists both zones; here the eastern one;
    - on the equator it lists both hemispheres; here the northern one;
    - at longitude 180 it gives zone 60; here zone 1, as at -180, and longitudes past 180 (an
      area made continuous across the antimeridian) wrap to the zone they stand for;
    - north of 84 N and south of 80 S (UTM's limits) it gives none; here the band's zone;
    - neither applies the Norway (32V) and Svalbard (31X-37X) exceptions: the plain bands.

    >>> utm_epsg(-8.76, 41.2)
    32629
    >>> utm_epsg(-58.4, -34.6)
    32721
    """
    zone = math.floor((lon_deg + 180.0) / 6.0) % 60 + 1
    return (32600 if lat_deg >= 0 else 32700) + zone


def proj_reason(exc: Exception) -> str:
    """PROJ's reason for an error, without its advice to override a check by an environment
    variable (an operator should name another CRS, not switch PROJ's checks off).

    >>> proj_reason(ValueError("bodies differ. You may override this check by setting X to YES.)"))
    'bodies differ.)'

    Its lines are joined into one, as an error is said on one line:

    >>> proj_reason(ValueError("Invalid projection: foo\\n(Internal Proj Error: bad)"))
    'Invalid projection: foo (Internal Proj Error: bad)'
    """
    return " ".join(re.sub(r"\s*You may override this check[^.)]*\.?", "", str(exc)).split())


#: Largest error (degrees; about 1 cm) of a vertex projected to a named CRS and back.
ROUND_TRIP_DEG = 1e-7


@dataclass(frozen=True, slots=True)
class Projection:
    """A geographic <-> projected transformation pair for one plan."""

    crs: str
    _forward: Transformer = field(repr=False, compare=False)
    _inverse: Transformer = field(repr=False, compare=False)

    @classmethod
    def from_crs(cls, crs: str | int) -> Projection:
        """A projection to a named CRS (``"EPSG:32629"``, a PROJ string, or an EPSG code)."""
        try:
            target = CRS.from_user_input(crs)
        except (CRSError, ProjError) as exc:
            shown = crs if isinstance(crs, int) else " ".join(crs.split())
            raise InputError(f"unknown CRS {str(shown)[:80]!r}: {proj_reason(exc)}") from None
        if not target.is_projected:
            raise InputError(f"CRS {crs!r} is not projected: name a metric CRS such as a UTM zone")
        units = {axis.unit_name for axis in target.axis_info[:2]}
        if not units <= {"metre", "meter"}:
            raise InputError(
                f"CRS {crs!r} measures in {' and '.join(sorted(units))}, not metres: every distance of "
                "a plan is in metres; name a metric CRS such as a UTM zone"
            )
        geographic = CRS.from_epsg(4326)
        name = target.to_string()
        try:
            forward = Transformer.from_crs(geographic, target, always_xy=True)
            inverse = Transformer.from_crs(target, geographic, always_xy=True)
        except ProjError as exc:  # a body that is not the Earth, a degenerate ellipsoid or scale
            raise InputError(f"CRS {crs!r} cannot be used: {proj_reason(exc)}") from None
        return cls(name, forward, inverse)

    @classmethod
    def for_area(cls, area: Area, *, crs: str | None = None) -> Projection:
        """The UTM zone of the area's centroid (or ``crs``, checked for its scale over the area);
        warns when the area spans zones; a polar area needs a ``crs``."""
        if crs:
            named = cls.from_crs(crs)
            named.check_round_trip(area)
            named.check_handedness(area)
            named.check_scale(area)
            return named
        _, min_lat, _, max_lat = area.bounds
        if max_lat > 84.0 or min_lat < -80.0:
            # found by an audit: a southern area was offered the north pole's projection
            pole, mid = (90, max_lat) if max_lat > 84.0 else (-90, min_lat), 0.5 * (min_lat + max_lat)
            raise InputError(
                f"the area reaches latitude {pole[1]:.4f}, outside UTM (80 S to 84 N): name a polar "
                "stereographic CRS true to scale there in [survey] crs (a PROJ string such as "
                f"'+proj=stere +lat_0={pole[0]} +lat_ts={mid:.2f} +lon_0=0 +datum=WGS84')"
            )
        centroid = area.centroid
        epsg = utm_epsg(centroid.x, centroid.y)
        min_lon, _, max_lon, _ = area.bounds
        if max_lon > 180.0 or min_lon < -180.0:
            warnings.warn(
                f"the area crosses the antimeridian (180 degrees); planning in EPSG:{epsg}, the UTM "
                "zone of its centroid; positions are written with longitudes in [-180, 180]",
                AuvMissionWarning,
                stacklevel=2,
            )
        elif utm_epsg(min_lon, centroid.y) != utm_epsg(max_lon, centroid.y):
            warnings.warn(
                f"the area spans several UTM zones; planning in EPSG:{epsg}, the zone of its "
                "centroid (distortion grows away from that zone)",
                AuvMissionWarning,
                stacklevel=2,
            )
        return cls.from_crs(f"EPSG:{epsg}")

    def check_round_trip(self, area: Area) -> None:
        """Refuse a CRS in which the area's vertices do not project to finite coordinates that
        come back to within about a centimetre (``ROUND_TRIP_DEG``): off the CRS's domain, such as
        the far side of an orthographic view, or a false easting so large that metres are lost."""
        lon, lat = shapely.get_coordinates(area).T
        x, y = self.to_xy(lon, lat)
        if np.isfinite(x).all() and np.isfinite(y).all():
            back_lon, back_lat = self.to_lonlat(x, y)
            with np.errstate(invalid="ignore"):
                off = np.hypot((back_lon - lon + 180.0) % 360.0 - 180.0, back_lat - lat)
        else:
            off = np.array([np.inf])
        if not np.isfinite(off).all() or float(off.max()) > ROUND_TRIP_DEG:
            raise InputError(
                f"the area does not project to {self.crs} and back (outside the CRS's domain, or "
                "coordinates too large to keep metres): name a CRS made for the area in [survey] crs"
            )

    def check_handedness(self, area: Area) -> None:
        """Refuse a CRS whose axes are mirrored at the area (one of them west or south, as
        ``+axis=wnu``): a plan's headings and start corner, measured from its x axis to its y
        axis, would turn the other way on the sea (found by an audit: transects at -29.9 degrees
        where 30 were asked, without a word). A CRS turned but not mirrored (westing and southing,
        a polar one) is taken."""
        east, north = self._compass_axes(area)
        if east[0] * north[1] - east[1] * north[0] < 0:
            raise InputError(
                f"{self.crs} has mirrored axes at the area (an axis pointing west or south alone): a "
                "plan's headings would turn the other way; name a CRS with east and north axes"
            )

    def _compass_axes(self, area: Area) -> tuple[tuple[float, float], tuple[float, float]]:
        """The grid directions of true east and true north at the area's centroid (not unit)."""
        centroid = area.centroid
        lon = np.array([centroid.x, centroid.x + 1e-4, centroid.x])
        lat = np.array([centroid.y, centroid.y, centroid.y + 1e-4])
        x, y = self.to_xy(lon, lat)
        return (float(x[1] - x[0]), float(y[1] - y[0])), (float(x[2] - x[0]), float(y[2] - y[0]))

    def north_quadrant(self, area: Area) -> int:
        """Quarter turns (clockwise) from the grid's y axis to true north at the area, to the
        nearest: 0 in UTM and any CRS with north up, 2 with westing and southing, any of 0 to 3
        in a polar one. The start corner is taken on the compass by it (found by an audit:
        ``start_corner = "sw"`` started a westing-and-southing CRS's plan in the north-east)."""
        _, (nx, ny) = self._compass_axes(area)
        if not (math.isfinite(nx) and math.isfinite(ny)) or (nx == 0.0 and ny == 0.0):
            return 0
        return round(math.degrees(math.atan2(nx, ny)) / 90.0) % 4

    def check_scale(self, area: Area) -> None:
        """Refuse a CRS whose scale over the area is off by more than :data:`MAX_SCALE_ERROR`
        (a plan's spacings, ranges and sigmas would be that much off on the seabed), and warn
        beyond :data:`WARN_SCALE_ERROR`. The scale is PROJ's, at the area's vertices and centroid."""
        error = self.scale_error(area)
        if error is None or error <= WARN_SCALE_ERROR:
            return
        what = (
            f"{self.crs} is off scale by {error:.1%} over the area: the plan's distances (spacing, "
            "sonar range, navigation error) would be off by as much on the seabed"
        )
        if error > MAX_SCALE_ERROR:
            _, min_lat, _, max_lat = area.bounds
            utm = " or none (its UTM zone)" if -80.0 <= min_lat and max_lat <= 84.0 else ""
            raise InputError(f"{what}; name a CRS true to scale over the area in [survey] crs{utm}")
        warnings.warn(what, AuvMissionWarning, stacklevel=3)

    def scale_error(self, area: Area) -> float | None:
        """The largest |k - 1| of the CRS's meridian and parallel scales over the area (``None``
        where PROJ cannot tell)."""
        coords = shapely.get_coordinates(area)
        coords = coords[:: max(1, len(coords) // 500)]  # at most about 500 vertices
        centroid = area.centroid
        lon = (np.r_[coords[:, 0], centroid.x] + 180.0) % 360.0 - 180.0
        lat = np.r_[coords[:, 1], centroid.y]
        try:
            factors = Proj(CRS.from_user_input(self.crs)).get_factors(lon, lat)
        except Exception:  # PROJ cannot give factors for every CRS
            return None
        k = np.concatenate([np.atleast_1d(factors.meridional_scale), np.atleast_1d(factors.parallel_scale)])
        if not np.isfinite(k).all():
            return None
        return float(np.max(np.abs(k - 1.0)))

    def to_xy(
        self, lon_deg: ArrayLike, lat_deg: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Geographic (lon, lat) degrees to projected (x, y) metres."""
        x, y = self._forward.transform(np.asarray(lon_deg, float), np.asarray(lat_deg, float))
        return np.asarray(x, float), np.asarray(y, float)

    def to_lonlat(self, x_m: ArrayLike, y_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Projected (x, y) metres to geographic (lon, lat) degrees."""
        lon, lat = self._inverse.transform(np.asarray(x_m, float), np.asarray(y_m, float))
        return np.asarray(lon, float), np.asarray(lat, float)

    def project(self, geometry: shapely.Geometry) -> shapely.Geometry:
        """A shapely geometry in (lon, lat) projected to (x, y)."""
        return shapely.transform(geometry, lambda c: np.column_stack(self.to_xy(c[:, 0], c[:, 1])))

    def true_area_m2(self, geometry: shapely.Geometry) -> float:
        """The area of a projected geometry on the WGS 84 ellipsoid (found by an audit: report.json
        gave the grid's, 0.17 % over at a UTM zone's edge); its edges are taken as geodesics
        between its vertices, which cross the antimeridian the short way.

        >>> utm = Projection.from_crs("EPSG:32629")
        >>> x, y = utm.to_xy([-8.76], [41.2])
        >>> square = shapely.box(x[0], y[0], x[0] + 1000.0, y[0] + 1000.0)
        >>> round(utm.true_area_m2(square) / square.area, 4)  # 1 / 0.9996^2 near the central meridian
        1.0008

        Each polygon is oriented first (found by an audit: pyproj sums its rings' signed areas, so
        a hole wound as its outline was added, and two parts wound apart cancelled out).
        """
        from pyproj import Geod
        from shapely.geometry.polygon import orient

        geod = Geod(ellps="WGS84")
        parts = getattr(geometry, "geoms", [geometry])
        total = 0.0
        for part in parts:
            if isinstance(part, shapely.Polygon) and not part.is_empty:
                area, _ = geod.geometry_area_perimeter(self.unproject(orient(part, sign=1.0)))
                total += abs(float(area))
        return total

    def unproject(self, geometry: shapely.Geometry) -> shapely.Geometry:
        """A shapely geometry in (x, y) back to (lon, lat)."""
        return shapely.transform(geometry, lambda c: np.column_stack(self.to_lonlat(c[:, 0], c[:, 1])))
