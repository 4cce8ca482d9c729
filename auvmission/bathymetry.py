"""Seabed depth grids: ESRI ASCII ``.asc`` or ``x,y,depth`` CSV, depth positive down in metres.

With a grid the planner checks that the survey depth clears the seabed, or (``survey.altitude_m``
> 0) sets each waypoint's depth to the seabed depth minus the altitude, so that every surfacing
costs the time of its real ascent and descent. Waypoints are at the transect ends, plus those
:func:`tolerance_vertices` adds where the seabed departs from the straight depth profile of a leg
by more than ``survey.terrain_tolerance_m``; between them the vehicle's depth is linear, and
:func:`clearance_problems` samples the seabed along each leg. A leg to a waypoint in the terrain
frame (``altitude_frame = "terrain"``, MAV_FRAME_GLOBAL_TERRAIN_ALT) is not linear in depth: the
vehicle follows the seabed at the commanded altitude (:func:`path_depth_samples`).

The grid's CRS is ``survey.bathymetry_crs`` when set, else the ``.prj`` beside an ``.asc``, else
WGS 84 longitude/latitude (x = lon, y = lat).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from pyproj import CRS, Transformer
from pyproj.exceptions import CRSError, ProjError

from auvmission import precount
from auvmission.errors import InfeasibleMissionError, InputError
from auvmission.inputs import check_path, read_csv_rows, read_text
from auvmission.limits import MAX_SEABED_M, MAX_SOUNDINGS
from auvmission.projection import proj_reason

__all__ = [
    "MAX_COORDINATE",
    "MIN_CLEARANCE_M",
    "MIN_WAYPOINT_DEPTH_M",
    "SAMPLE_STEP_M",
    "TOLERANCE_STEP_M",
    "Bathymetry",
    "UnknownSeabed",
    "clearance_problems",
    "leg_samples",
    "path_depth_samples",
    "read_bathymetry",
    "target_depths_m",
    "tolerance_vertices",
    "unknown_seabed",
    "waypoint_depths",
]

#: Smallest depth (m) a waypoint is given when following the seabed at an altitude.
MIN_WAYPOINT_DEPTH_M = 1.0
#: Smallest clearance (m) between the vehicle and the seabed along a leg.
MIN_CLEARANCE_M = 1.0
#: Step (m) at which the seabed is sampled along legs.
SAMPLE_STEP_M = 10.0
#: Step (m) at which the seabed is sampled to place the tolerance waypoints.
TOLERANCE_STEP_M = 0.5
#: Largest magnitude of a grid header value (coordinates, cell size), in the grid's units.
MAX_COORDINATE = 1e9


@dataclass(frozen=True)
class Bathymetry:
    """A depth grid or scattered soundings and their CRS."""

    crs: str
    source: str
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    depth_m: NDArray[np.float64]  # (ny, nx) grid when gridded, else scattered like x, y
    gridded: bool

    def depth_at(self, xy: NDArray[np.float64], crs: str) -> NDArray[np.float64]:
        """Seabed depth (m, positive down) at points given in ``crs``; NaN off the grid."""
        xy = np.atleast_2d(np.asarray(xy, float))
        gx, gy = _transformer(crs, self.crs).transform(xy[:, 0], xy[:, 1])
        pts = np.column_stack([gx, gy])
        if self.gridded:
            return np.asarray(self._interpolator(pts[:, ::-1]), float)
        return np.asarray(self._interpolator(pts), float)

    @functools.cached_property
    def _interpolator(self) -> Any:
        """The grid's bilinear (or the soundings' triangulated linear) interpolator, made once."""
        if self.gridded:
            from scipy.interpolate import RegularGridInterpolator

            return RegularGridInterpolator(
                (self.y, self.x), self.depth_m, bounds_error=False, fill_value=np.nan
            )
        from scipy.interpolate import LinearNDInterpolator

        return LinearNDInterpolator(np.column_stack([self.x, self.y]), self.depth_m)


@functools.lru_cache(maxsize=16)
def _transformer(source_crs: str, target_crs: str) -> Transformer:
    """A lon/lat-ordered transformer between two CRSs (made once: it costs milliseconds)."""
    return Transformer.from_crs(source_crs, target_crs, always_xy=True)


def _crs_name(text: str, source: str) -> str:
    """The CRS's WKT, refused when PROJ cannot read it or transform from it to lon/lat (a body
    that is not the Earth, a degenerate ellipsoid)."""
    try:
        crs = CRS.from_user_input(text)
        Transformer.from_crs(crs, CRS.from_epsg(4326), always_xy=True)
        return crs.to_wkt()
    except (CRSError, ProjError) as exc:
        raise InputError(f"{source}: unknown or unusable CRS {text[:60]!r}: {proj_reason(exc)}") from None


def read_bathymetry(path: str | Path, *, crs: str = "") -> Bathymetry:
    """Read a ``.asc`` grid or an ``x,y,depth`` CSV (depth positive down)."""
    path = check_path(path, what="bathymetry")
    suffix = path.suffix.lower()
    if suffix not in (".asc", ".csv", ".txt", ".xyz"):
        raise InputError(
            f"bathymetry {path} has an unknown type: use .asc (ESRI ASCII grid) or .csv (x,y,depth)"
        )
    text = read_text(path, what="bathymetry")
    if suffix == ".asc":
        prj = path.with_suffix(".prj")
        if not crs and (prj.exists() or prj.is_symlink()):
            crs = read_text(prj, what="projection file", max_bytes=1024 * 1024)
        bathy = _read_asc(text, path, _crs_name(crs or "EPSG:4326", str(path)))
    else:
        bathy = _read_csv(text, path, _crs_name(crs or "EPSG:4326", str(path)))
    values = bathy.depth_m[np.isfinite(bathy.depth_m)]
    if not len(values):
        raise InputError(f"bathymetry {path} has no valid depths")
    worst = float(np.abs(values).max())
    if worst > MAX_SEABED_M:  # found by an audit: 1e160 m reached the numerics (overflow)
        raise InputError(
            f"bathymetry {path} holds a depth of {worst:g} m: no seabed is deeper, nor land higher, "
            f"than {MAX_SEABED_M:,.0f} m (is the grid in metres, and are its nodata cells marked?)"
        )
    if np.median(values) < 0:
        raise InputError(
            f"bathymetry {path} looks like elevation (mostly negative); give depth positive down"
        )
    return bathy


def _read_asc(text: str, path: Path, crs: str) -> Bathymetry:
    lines = text.splitlines()
    header: dict[str, float] = {}
    row = 0
    for row, line in enumerate(lines):
        parts = line.split()
        if len(parts) == 2 and parts[0].replace("_", "").isalpha():
            try:
                value = float(parts[1])
            except ValueError:
                raise InputError(f"{path}:{row + 1}: header value {parts[1]!r} is not a number") from None
            if not (math.isfinite(value) and abs(value) <= MAX_COORDINATE):
                raise InputError(
                    f"{path}:{row + 1}: header {parts[0]} = {parts[1]!r} must be a finite number "
                    f"of magnitude at most {MAX_COORDINATE:g}"
                )
            header[parts[0].lower()] = value
        else:
            break
    for key in ("ncols", "nrows", "cellsize"):
        if key not in header:
            raise InputError(f"{path}: ESRI ASCII header lacks {key}")
    nx, ny, size = int(header["ncols"]), int(header["nrows"]), header["cellsize"]
    if nx < 2 or ny < 2 or not size > 0 or nx != header["ncols"] or ny != header["nrows"]:
        raise InputError(f"{path}: the grid needs whole numbers ncols, nrows >= 2 and cellsize > 0")
    if "xllcenter" in header and "yllcenter" in header:
        x0, y0 = header["xllcenter"], header["yllcenter"]
    elif "xllcorner" in header and "yllcorner" in header:
        x0, y0 = header["xllcorner"] + size / 2, header["yllcorner"] + size / 2
    else:
        raise InputError(f"{path}: ESRI ASCII header lacks xllcorner/yllcorner (or xllcenter/yllcenter)")
    try:
        values = np.array(" ".join(lines[row:]).split(), float)
    except ValueError:
        raise InputError(f"{path}: the grid holds a value that is not a number") from None
    if len(values) != nx * ny:
        raise InputError(f"{path}: the grid holds {len(values)} values, the header says {nx} x {ny}")
    nodata = header.get("nodata_value")
    bad = ~np.isfinite(values) & ~(np.isnan(values) if nodata is None else values == nodata)
    if bad.any():
        raise InputError(
            f"{path}: the grid holds {int(bad.sum())} value(s) that are not finite numbers (nan or inf): "
            "mark cells without a depth with nodata_value"
        )
    grid = values.reshape(ny, nx)[::-1]  # rows are written north first
    if "nodata_value" in header:
        grid = np.where(grid == header["nodata_value"], np.nan, grid)
    xs = (x0 + size * np.arange(nx)).astype(np.float64)
    ys = (y0 + size * np.arange(ny)).astype(np.float64)
    if not (np.all(np.diff(xs) > 0) and np.all(np.diff(ys) > 0)):  # found by an audit: a crash
        raise InputError(
            f"{path}: cellsize {size:g} is too small for its corner ({x0:g}, {y0:g}): neighbouring "
            "cells have the same coordinate"
        )
    return Bathymetry(crs, str(path), xs, ys, grid, True)


def _read_csv(text: str, path: Path, crs: str) -> Bathymetry:
    least = precount.soundings(text, MAX_SOUNDINGS + 1)
    if least > MAX_SOUNDINGS:  # before the rows cost gigabytes
        raise InputError(
            f"{path}: at least {least:,} soundings, more than the limit of {MAX_SOUNDINGS:,}: "
            "give the seabed as an .asc grid"
        )
    rows = []
    for n, rec in read_csv_rows(text.splitlines(), str(path)):
        if not rec or rec[0].lstrip().startswith("#"):
            continue
        try:
            rows.append([float(v) for v in rec[:3]])
            if not all(math.isfinite(v) for v in rows[-1]):
                raise InputError(f"{path}:{n}: x, y and depth must be finite numbers, got {','.join(rec)!r}")
        except ValueError as exc:
            if isinstance(exc, InputError):
                raise
            if n == 1 or not rows:
                continue  # a header line
            raise InputError(f"{path}:{n}: expected x,y,depth numbers, got {','.join(rec)!r}") from None
        if len(rows[-1]) != 3:
            raise InputError(f"{path}:{n}: expected three columns x,y,depth")
    if len(rows) < 3:
        raise InputError(f"{path}: at least three soundings are needed")
    if len(rows) > MAX_SOUNDINGS:
        raise InputError(
            f"{path}: {len(rows):,} soundings, more than the limit of {MAX_SOUNDINGS:,}: "
            "give the seabed as an .asc grid"
        )
    data = np.array(rows)
    bathy = Bathymetry(crs, str(path), data[:, 0], data[:, 1], data[:, 2], False)
    from scipy.spatial import QhullError

    try:  # triangulated once, here: a set of soundings that spans no area is said as it is read
        bathy._interpolator  # noqa: B018
    except (QhullError, ValueError):
        raise InputError(
            f"{path}: the soundings do not span an area (all on one line, or repeated points): "
            "give at least three soundings not in a line"
        ) from None
    return bathy


def waypoint_depths(
    path_xy: NDArray[np.float64],
    bathy: Bathymetry,
    crs: str,
    *,
    depth_m: float,
    altitude_m: float,
    to_lonlat,
) -> NDArray[np.float64]:
    """Depth of each path vertex: the fixed survey depth or the seabed minus the altitude."""
    seabed = bathy.depth_at(path_xy, crs)
    missing = np.flatnonzero(~np.isfinite(seabed))
    if len(missing):
        lon, lat = to_lonlat(path_xy[missing[:1], 0], path_xy[missing[:1], 1])
        raise InfeasibleMissionError(
            f"the bathymetry {bathy.source} does not cover {len(missing)} waypoint(s), the first at "
            f"lat {lat[0]:.6f}, lon {lon[0]:.6f}"
        )
    if altitude_m > 0:
        return target_depths_m(seabed, altitude_m)
    return np.full(len(path_xy), depth_m)


def target_depths_m(seabed_m: NDArray[np.float64], altitude_m: float) -> NDArray[np.float64]:
    """The depth that keeps ``altitude_m`` above the seabed (at least ``MIN_WAYPOINT_DEPTH_M``)."""
    return np.maximum(seabed_m - altitude_m, MIN_WAYPOINT_DEPTH_M)


def tolerance_vertices(
    path_xy: NDArray[np.float64],
    bathy: Bathymetry,
    crs: str,
    *,
    altitude_m: float,
    tolerance_m: float,
    step_m: float = TOLERANCE_STEP_M,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Vertices to add inside the legs of a path so that the straight depth profile between
    vertices stays within ``tolerance_m`` of the depth ``altitude_m`` above the seabed.

    Each leg is sampled every ``step_m`` at most; a leg whose samples depart from the straight
    profile between its ends by more than the tolerance is split at the worst sample, and each
    part is split again until every sample is within the tolerance (samples off the grid are not
    judged). Returns the path positions of the added vertices (leg index plus the fraction of the
    way along it, increasing) and their depths.
    """
    positions: list[float] = []
    depths: list[float] = []
    if len(path_xy) < 2:
        return np.zeros(0), np.zeros(0)
    xy, leg, frac = leg_samples(path_xy, step_m)
    target = target_depths_m(bathy.depth_at(xy, crs), altitude_m)
    counts = np.bincount(leg, minlength=len(path_xy) - 1)
    fracs = np.split(frac, np.cumsum(counts)[:-1])
    start = 0
    for k, f in enumerate(fracs):
        d = target[start : start + len(f)]
        start += len(f)
        splits: list[int] = []
        pending = [(0, len(f) - 1)]
        while pending:
            i0, i1 = pending.pop()
            if i1 - i0 < 2 or not (np.isfinite(d[i0]) and np.isfinite(d[i1])):
                continue
            w = (f[i0 : i1 + 1] - f[i0]) / (f[i1] - f[i0])
            error = np.abs(d[i0 : i1 + 1] - (d[i0] + w * (d[i1] - d[i0])))
            error = np.where(np.isfinite(error), error, 0.0)
            j = int(np.argmax(error))
            if error[j] <= tolerance_m:
                continue
            splits.append(i0 + j)
            pending += [(i0, i0 + j), (i0 + j, i1)]
        for j in sorted(splits):
            positions.append(k + float(f[j]))
            depths.append(float(d[j]))
    return np.array(positions, float), np.array(depths, float)


def leg_samples(
    path_xy: NDArray[np.float64], step_m: float
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64]]:
    """Points every ``step_m`` at most along each leg of a path, both ends of every leg included
    (``shapely.segmentize``): the points, the leg of each, and the fraction of the way along it.

    A leg of length L gets ``ceil(L / step_m)`` equal parts (one when it is no longer than a
    step); the fractions are ``i / parts``, exactly 0 and 1 at the ends.

    >>> xy, leg, frac = leg_samples(np.array([[0.0, 0.0], [25.0, 0.0], [25.0, 5.0]]), 10.0)
    >>> leg.tolist(), frac.round(3).tolist()
    ([0, 0, 0, 0, 1, 1], [0.0, 0.333, 0.667, 1.0, 0.0, 1.0])
    """
    path = np.asarray(path_xy, float)
    n_legs = len(path) - 1
    moving = np.any(path[1:] != path[:-1], axis=1)  # GEOS cannot segmentize a leg of length 0
    legs = shapely.linestrings(np.stack([path[:-1][moving], path[1:][moving]], axis=1))
    dense, part = shapely.get_coordinates(shapely.segmentize(legs, step_m), return_index=True)
    counts = np.full(n_legs, 2)  # a leg of length 0: its two (equal) ends
    counts[moving] = np.bincount(part, minlength=int(moving.sum()))
    leg = np.repeat(np.arange(n_legs), counts)
    xy = np.repeat(path[:-1], counts, axis=0)
    xy[moving[leg]] = dense
    first = np.repeat(np.cumsum(counts) - counts, counts)
    index = np.arange(len(leg)) - first
    frac = index * (1.0 / (counts - 1))[leg]  # as numpy.linspace(0, 1, count) computes it
    frac[index == counts[leg] - 1] = 1.0
    return xy, leg, frac


def path_depth_samples(
    path_xy: NDArray[np.float64],
    depths_m: NDArray[np.float64],
    bathy: Bathymetry,
    crs: str,
    *,
    altitudes_m: NDArray[np.float64] | None = None,
    step_m: float = SAMPLE_STEP_M,
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """The seabed and the vehicle's depth (m, positive down) at points every ``step_m`` along
    each leg of a path (:func:`leg_samples`): the points, the leg of each, the seabed's depth
    (NaN off the grid) and the vehicle's.

    Leg k goes from vertex k at ``depths_m[k]`` to vertex k + 1; its depth is linear between
    them unless ``altitudes_m[k + 1]`` is a number (NaN elsewhere): the leg flies to a
    terrain-frame item (MAV_FRAME_GLOBAL_TERRAIN_ALT), along which the vehicle holds its
    altitude above the seabed with its rangefinder, so it follows the seabed. Its altitude then
    goes linearly from the one it has at vertex k to ``altitudes_m[k + 1]``, and its depth is the
    seabed's less that altitude (never above the surface); where the seabed is unknown so is the
    depth.

    The altitude at vertex k is ``altitudes_m[k]`` after a leg that followed the seabed too.
    After a leg flown in depth (a transition from a depth-frame item, such as the descent after a
    surfacing) it is the vehicle's height above the seabed there, ``seabed - depths_m[k]``: the
    leg starts at the depth the vehicle is at and converges on the commanded altitude, as
    ArduPilot's waypoint navigation converts the origin of a leg to the frame of its destination
    (``AC_WPNav::set_wp_destination`` with a terrain altitude); off the grid at vertex k the
    commanded altitude is taken along the whole leg. The reverse transition, from a terrain-frame
    item to a depth-frame one, is linear in depth from the depth the vehicle had there, for the
    same reason (ArduPilot converts the origin to an altitude above the origin of the mission).
    """
    xy, leg, frac = leg_samples(path_xy, step_m)
    depths = np.asarray(depths_m, float)
    seabed = bathy.depth_at(xy, crs)
    depth = depths[leg] + frac * (depths[leg + 1] - depths[leg])
    if altitudes_m is None:
        return xy, leg, seabed, depth
    alts = np.asarray(altitudes_m, float)
    follows = np.isfinite(alts[leg + 1])
    if not follows.any():
        return xy, leg, seabed, depth
    first = np.flatnonzero(frac == 0.0)  # each leg's first sample is its start vertex
    above = np.full(len(alts) - 1, np.nan)
    above[leg[first]] = seabed[first] - depths[leg[first]]
    start_alt = np.where(np.isfinite(alts[:-1]), alts[:-1], above)
    start_alt = np.where(np.isfinite(start_alt), start_alt, alts[1:])
    a0, a1 = start_alt[leg], alts[leg + 1]
    along = a0 + frac * (a1 - a0)
    depth = np.where(follows, np.maximum(seabed - along, 0.0), depth)
    return xy, leg, seabed, depth


@dataclass(frozen=True, slots=True)
class UnknownSeabed:
    """Where a submerged path passes over cells the grid has no depth for (NODATA, or off it):
    how many legs do, the longest such stretch (m, at the sampling step), a point of it and its
    leg (leg k from vertex k to k + 1)."""

    legs: int
    longest_m: float
    xy: NDArray[np.float64]
    leg: int


def unknown_seabed(
    path_xy: NDArray[np.float64],
    depths_m: NDArray[np.float64],
    bathy: Bathymetry,
    crs: str,
    *,
    altitudes_m: NDArray[np.float64] | None = None,
    surface_m: float = 0.5,
) -> UnknownSeabed | None:
    """The stretches of a path below ``surface_m`` whose seabed the grid does not know, where
    :func:`clearance_problems` can judge nothing; None when there is none (found by an audit: a
    200 m NODATA hole under ten legs was neither checked nor said)."""
    if len(path_xy) < 2:
        return None
    xy, leg, seabed, depth = path_depth_samples(path_xy, depths_m, bathy, crs, altitudes_m=altitudes_m)
    blind = np.isnan(seabed) & ~(depth <= surface_m)
    if not blind.any():
        return None
    legs = leg[blind]
    counts = np.bincount(legs)
    worst = int(np.argmax(counts))
    on = np.flatnonzero(blind & (leg == worst))
    return UnknownSeabed(
        legs=int(np.count_nonzero(counts)),
        longest_m=float(len(on) * SAMPLE_STEP_M),
        xy=xy[on[len(on) // 2]],
        leg=worst,
    )


def clearance_problems(
    path_xy: NDArray[np.float64],
    depths_m: NDArray[np.float64],
    bathy: Bathymetry,
    crs: str,
    *,
    altitudes_m: NDArray[np.float64] | None = None,
) -> tuple[float, NDArray[np.float64], int] | None:
    """The smallest clearance above the seabed along the path, where, and on which leg (leg k
    from vertex k to k + 1), when below ``MIN_CLEARANCE_M``; ``None`` when the path clears the
    seabed everywhere sampled.

    ``altitudes_m`` (per vertex, NaN but where the leg to it follows the seabed) are the
    terrain-frame legs' altitudes (:func:`path_depth_samples`): on such a leg the clearance is
    the commanded altitude, where the grid knows the seabed."""
    if len(path_xy) < 2:
        return None
    xy, leg, seabed, depth = path_depth_samples(path_xy, depths_m, bathy, crs, altitudes_m=altitudes_m)
    clearance = seabed - depth
    ok = np.isfinite(clearance)
    if not ok.any():
        return None
    worst = int(np.nanargmin(np.where(ok, clearance, np.inf)))
    if clearance[worst] >= MIN_CLEARANCE_M:
        return None
    return float(clearance[worst]), xy[worst], int(leg[worst])
