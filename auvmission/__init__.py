"""auvmission: search missions for AUVs that account for navigation uncertainty.

Units, stated once for the whole package: lengths in metres, times in seconds, speeds in m/s,
angles in degrees (headings clockwise from north), power in watts, energy in watt-hours.
Depth is positive down; MAVLink altitude is ``-depth``. Geographic coordinates are WGS 84;
GeoJSON and every internal array of points use (lon, lat) / (x, y) order, MAVLink uses lat/lon.
Projected coordinates are easting/northing in metres of the plan's CRS (a UTM zone by default).

The data flows one way: area -> pattern -> plan (transects + surfacings) -> mission items ->
files or link. Evaluation and replay read mission items, so they work on any mission file.

The verbs, importable from the package itself (``from auvmission import plan_survey``):

=====================  ==================================================================
``read_area``          read a survey area (GeoJSON, KML, WKT or CSV) -> :class:`Area`
``load_config``        load a mission file (TOML) -> :class:`MissionConfig`
``plan_survey``        plan a survey of an area -> :class:`Survey`
``write_survey``       write a survey's files (``.waypoints``, ``.plan``, GeoJSON, ...)
``evaluate_mission``   the certainty map P(Z >= D_min) of any mission over an area
                       -> (:class:`CertaintyMap`, :class:`Projection`, timeline)
``replay_mission``     fly any mission many times with simulated drift -> :class:`Replay`
``check_mission``      lint a mission against the vehicle's rules -> :class:`Finding` list
``read_mission``       read a ``.waypoints``/``.txt``, ``.plan`` or GeoJSON mission -> :class:`Mission`
``write_mission``      write a mission in the format its file name says
``connect``            open a MAVLink connection to a vehicle -> :class:`Link`
=====================  ==================================================================

The names are loaded on first use (PEP 562), so ``import auvmission`` stays as fast as the
command line's ``--help`` needs it to be.

>>> import auvmission
>>> config = auvmission.load_config(None)  # no file: the documented defaults
>>> config.requirements.observations
'correlated'
>>> isinstance(config, auvmission.MissionConfig)
True
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from auvmission.errors import (
    AuvMissionError,
    AuvMissionWarning,
    InfeasibleMissionError,
    InputError,
    LinkError,
    OutputError,
)

if TYPE_CHECKING:  # the lazy names, for type checkers and editors
    from auvmission.area import Area, read_area
    from auvmission.certainty import CertaintyMap, evaluate_mission
    from auvmission.check import check_mission
    from auvmission.config import MissionConfig
    from auvmission.config_file import load_config
    from auvmission.findings import Finding
    from auvmission.formats import read_mission, write_mission
    from auvmission.items import Mission, MissionItem
    from auvmission.link import Link, connect
    from auvmission.projection import Projection
    from auvmission.replay import Replay, replay_mission
    from auvmission.survey import Survey, plan_survey, write_survey

__version__ = "0.1.0"

#: Public name -> the module that defines it (imported on first access).
_LAZY = {
    "Area": "auvmission.area",
    "read_area": "auvmission.area",
    "MissionConfig": "auvmission.config",
    "load_config": "auvmission.config_file",
    "Survey": "auvmission.survey",
    "plan_survey": "auvmission.survey",
    "write_survey": "auvmission.survey",
    "CertaintyMap": "auvmission.certainty",
    "evaluate_mission": "auvmission.certainty",
    "Replay": "auvmission.replay",
    "replay_mission": "auvmission.replay",
    "Finding": "auvmission.findings",
    "check_mission": "auvmission.check",
    "Mission": "auvmission.items",
    "MissionItem": "auvmission.items",
    "read_mission": "auvmission.formats",
    "write_mission": "auvmission.formats",
    "Link": "auvmission.link",
    "connect": "auvmission.link",
    "Projection": "auvmission.projection",
}

__all__ = [
    "Area",
    "AuvMissionError",
    "AuvMissionWarning",
    "CertaintyMap",
    "Finding",
    "InfeasibleMissionError",
    "InputError",
    "Link",
    "LinkError",
    "Mission",
    "MissionConfig",
    "MissionItem",
    "OutputError",
    "Projection",
    "Replay",
    "Survey",
    "__version__",
    "check_mission",
    "connect",
    "evaluate_mission",
    "load_config",
    "plan_survey",
    "read_area",
    "read_mission",
    "replay_mission",
    "write_mission",
    "write_survey",
]


def __getattr__(name: str) -> Any:
    """Import a public name's module on first access (PEP 562) and keep the name."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'auvmission' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The module's names with the lazy ones (so ``help(auvmission)`` lists the verbs)."""
    return sorted(set(globals()) | set(__all__))
