"""auvmission: search missions for AUVs that account for navigation uncertainty.

Units, stated once for the whole package: lengths in metres, times in seconds, speeds in m/s,
angles in degrees (headings clockwise from north), power in watts, energy in watt-hours.
Depth is positive down; MAVLink altitude is ``-depth``. Geographic coordinates are WGS 84;
GeoJSON and every internal array of points use (lon, lat) / (x, y) order, MAVLink uses lat/lon.
Projected coordinates are easting/northing in metres of the plan's CRS (a UTM zone by default).

The data flows one way: area -> pattern -> plan (transects + surfacings) -> mission items ->
files or link. Evaluation and replay read mission items, so they work on any mission file.
"""

from __future__ import annotations

from auvmission.errors import AuvMissionError, InfeasibleMissionError, InputError, LinkError, OutputError

__version__ = "0.1.0"

__all__ = [
    "AuvMissionError",
    "InfeasibleMissionError",
    "InputError",
    "LinkError",
    "OutputError",
    "__version__",
]
