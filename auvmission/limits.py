"""The bounds on the work one command may be asked to do.

Each limit stops an input that would make the work unbounded (memory or time) before the work
starts; the error names the limit, its value and the key or file that passed it. The README's
"Limits" table lists them.
"""

from __future__ import annotations

__all__ = [
    "MAX_AREA_EXTENT_M",
    "MAX_AREA_VERTICES",
    "MAX_BAUD",
    "MAX_INPUT_BYTES",
    "MAX_JSON_DEPTH",
    "MAX_KML_ELEMENTS",
    "MAX_MAP_CELLS",
    "MAX_MISSION_ITEMS",
    "MAX_MONTE_CARLO_SAMPLES",
    "MAX_REPLAY_RUNS",
    "MAX_SEABED_M",
    "MAX_SOUNDINGS",
    "MAX_TABLE_ROWS",
    "MAX_TRANSECTS",
    "MAX_TRANSIT_NODES",
    "MAX_WAIT_S",
]

#: Most XML elements of a KML area file parsed (an area is a polygon or a few; ElementTree takes
#: about 100 bytes an element, and 15 M empty elements in a 57 MB file took 1.7 GB).
MAX_KML_ELEMENTS = 1_000_000
#: Largest input file (area, mission file, bathymetry, mission) read, in bytes.
MAX_INPUT_BYTES = 64 * 1024 * 1024
#: Deepest nesting of arrays and objects in a JSON input (GeoJSON needs 4 or 5).
MAX_JSON_DEPTH = 64
#: Most vertices of a survey area, all rings summed.
MAX_AREA_VERTICES = 20_000
#: Largest extent of a survey area, in metres, east-west or north-south: one plan (one survey, or
#: one campaign of sorties) is made in one projection; a larger area is split and planned in parts.
MAX_AREA_EXTENT_M = 50_000.0
#: Most cells of the grid over the area's bounding box of one certainty map.
MAX_MAP_CELLS = 10_000_000
#: Most transects (sweep lines) of one lawnmower pattern (the greedy surfacing costs time
#: quadratic in them: about 2 minutes at 470 transects on this project's machine).
MAX_TRANSECTS = 1_000
#: Most vertices of an area where a transit between its transects may have to turn (reflex
#: corners of its outline, corners of its no-go zones): the router's visibility graph and its
#: shortest paths cost time and memory quadratic in them or more (measured on 2 shared cores:
#: 3.5 s and 106 MB at 1,000, 32 s and 184 MB at 2,000, 82 s at 2,560). Checked only when a
#: transit needs the graph: a detailed outline whose transits all go straight is not refused.
MAX_TRANSIT_NODES = 2_000
#: Most samples of the ``monte-carlo`` observation model: a per-cell standard error below 0.0016
#: (the exact correlated model needs none).
MAX_MONTE_CARLO_SAMPLES = 100_000
#: Most replays of one ``replay`` command: a per-cell standard error of at most 0.0016 (0.00016
#: at P = 0.9975), about 4 minutes for the reference mission on 2 cores; more is refused, not run
#: for hours.
MAX_REPLAY_RUNS = 100_000
#: Replays of ``replay --check`` when ``--runs`` is not given: the acceptance replay, the size a
#: plan keeps its margin for (``auvmission.time_search.REPLAY_RUNS``). With fewer runs a cell's
#: estimate is noisier, and cells a little above C are found below it more often: at 1,000 runs
#: an earlier reference plan (0.101 % of its cells below C) was measured at 0.253 %.
CHECK_REPLAY_RUNS = 10_000
#: Most soundings of a scattered (CSV) bathymetry, triangulated when it is read.
MAX_SOUNDINGS = 500_000
#: The deepest seabed (and highest land) a bathymetry may give, metres: the ocean's deepest is
#: about 10,935 m.
MAX_SEABED_M = 11_000.0
#: Most rows of a ``[sensor] table`` lateral range curve.
MAX_TABLE_ROWS = 10_000
#: MAVLink counts mission items (and numbers them) in 16 bits: home included, at most this many.
MAX_MISSION_ITEMS = 65535
#: Longest wait for the vehicle's heartbeat that is accepted (a day); longer is surely a typo.
MAX_WAIT_S = 86400.0
#: Fastest serial rate accepted (bits per second).
MAX_BAUD = 10_000_000
