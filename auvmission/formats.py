"""Mission files: QGC WPL 110 (``.waypoints``, ``.txt``), QGroundControl ``.plan`` and GeoJSON, read
and written so that what a file means is kept; every write is atomic (a temporary file in the same
folder, then a rename) and gets the permissions of a normal file (0666 less the umask).

What the readers keep and check (the formats are described in the README):

* every field is checked for type and finiteness; a bad one is one :class:`InputError` naming the
  file, the line (WPL: the file's own line number) or item, and the field;
* params 1-4 may be NaN (``nan`` in WPL, ``null`` in a ``.plan``: "unchanged"); they stay NaN;
* fence (``NAV_FENCE_*``, 5000-5004) and rally (``NAV_RALLY_POINT``, 5100) items go to
  ``Mission.fence`` and ``Mission.rally``, from WPL lines (ArduPilot writes fence and rally files
  as QGC WPL 110) and from a ``.plan``'s ``geoFence`` and ``rallyPoints``;
* WPL: ``#`` comments and blank lines are skipped; sequence numbers that repeat or skip are
  renumbered in file order with a warning (as pymavlink and MAVProxy load them); a header-only file
  is an empty mission; a mission whose first line is numbered 1 (no home line) is refused; a
  DO_JUMP keeps its target item when fence or rally lines before it are taken out; the
  ``current`` flag is not kept (a warning says so when a line after home has it);
* ``.plan``: the plan, geofence, rally and survey versions are checked as QGroundControl checks
  them (the mission object's, which it does not check, must be the one it writes); old simple
  items (``coordinate`` + 4 params) are converted; DO_JUMP targets given as ``doJumpId`` become
  sequence numbers (a target id that several items share goes to the first, with a warning, as
  QGroundControl loads it); surveys and corridor scans are expanded into their generated items,
  and complex items without them (or of a type whose items a plan does not hold) are refused;
* GeoJSON: a feature's point must be where its properties put the item.

A writer that cannot keep something raises :class:`ConversionLoss` (an :class:`InputError`)
naming it; :func:`mission_text` checks every file it makes by reading it back.

One module a format family: :mod:`auvmission.format_wpl`, :mod:`auvmission.format_plan`,
:mod:`auvmission.format_geojson`, with the shared field checks in :mod:`auvmission.format_fields`;
this module chooses among them by suffix and keeps their names importable from here.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

from auvmission.arguments import instance_of, positive_number
from auvmission.errors import AuvMissionWarning, InputError
from auvmission.format_fields import (
    ConversionLoss,
)
from auvmission.format_geojson import geojson_text, item_features, parse_geojson_mission
from auvmission.format_plan import (
    COMPLEX_ITEM_VERSIONS,
    PLAN_ALTITUDE_MODES,
    PLAN_FENCE_SHAPE_VERSION,
    PLAN_FENCE_VERSION,
    PLAN_FILE_VERSION,
    PLAN_MISSION_VERSION,
    PLAN_RALLY_VERSION,
    parse_plan,
    plan_document,
    plan_mission,
    plan_text,
)
from auvmission.format_wpl import WPL_HEADER, WPL_SUFFIXES, parse_waypoints, waypoints_text, wpl_mission
from auvmission.inputs import read_text
from auvmission.items import (
    FAR_HOME_M,
    FENCE_CIRCLE_EXCLUSION,
    FENCE_CIRCLE_INCLUSION,
    FENCE_COMMANDS,
    FENCE_POLYGON_VERTEX_INCLUSION,
    FENCE_RETURN_POINT,
    GLOBAL_FRAMES,
    RALLY_COMMANDS,
    Mission,
    MissionItem,
    command_name,
    home_distance_m,
    too_many_items,
)
from auvmission.outputs import write_file

# The names of the format modules stay importable from here (callers and tests use them).
__all__ = [
    "COMPLEX_ITEM_VERSIONS",
    "MISSION_SUFFIXES",
    "PLAN_ALTITUDE_MODES",
    "PLAN_FENCE_SHAPE_VERSION",
    "PLAN_FENCE_VERSION",
    "PLAN_FILE_VERSION",
    "PLAN_MISSION_VERSION",
    "PLAN_RALLY_VERSION",
    "WPL_HEADER",
    "WPL_SUFFIXES",
    "ConversionLoss",
    "atomic_write_bytes",
    "atomic_write_text",
    "geojson_text",
    "item_features",
    "mission_differences",
    "mission_text",
    "parse_geojson_mission",
    "parse_mission_text",
    "parse_plan",
    "parse_waypoints",
    "plan_document",
    "plan_mission",
    "plan_text",
    "read_mission",
    "warn_far_home",
    "waypoints_text",
    "write_mission",
]


MISSION_SUFFIXES = (".waypoints", ".txt", ".plan", ".geojson")


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a text file (UTF-8, ``\\n`` line ends) so that it is either complete or as it was;
    see :func:`auvmission.outputs.write_file` (errors are :class:`~auvmission.errors.OutputError`)."""
    write_file(path, text)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Binary counterpart of :func:`atomic_write_text`."""
    write_file(path, data)


def _same_value(a: float, b: float, tol: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tol


def _item_differences(a: MissionItem, b: MissionItem, *, shape_only: bool) -> list[str]:
    out = []
    if a.command != b.command:
        out.append(f"command {command_name(b.command)} instead of {command_name(a.command)}")
    if not shape_only and a.frame != b.frame:
        out.append(f"frame {b.frame} instead of {a.frame}")
    tol = 1e-9 if a.frame in GLOBAL_FRAMES else 1e-9 * max(1.0, abs(a.lat_deg), abs(a.lon_deg))
    if not (_same_value(a.lat_deg, b.lat_deg, tol) and _same_value(a.lon_deg, b.lon_deg, tol)):
        out.append(f"x/y {b.lat_deg!r}, {b.lon_deg!r} instead of {a.lat_deg!r}, {a.lon_deg!r}")
    if not shape_only and not _same_value(a.alt_m, b.alt_m, 1e-6):
        out.append(f"altitude {b.alt_m!r} instead of {a.alt_m!r}")
    params = range(1) if shape_only else range(4)
    for k in params:
        if not _same_value(a.params[k], b.params[k], 1e-9 * max(1.0, abs(a.params[k]))):
            out.append(f"param{k + 1} {b.params[k]!r} instead of {a.params[k]!r}")
    if not shape_only and a.autocontinue != b.autocontinue:
        out.append("autocontinue differs")
    return out


def _fence_in_shape_order(fence: tuple[MissionItem, ...]) -> tuple[MissionItem, ...]:
    """Fence items with their shapes in one order: the polygons, then the circles, then the
    return point, each kind as listed (the order a ``.plan`` keeps them in; a fence means the
    same in any order of its shapes). A fence whose polygons do not parse is left as it is."""
    polygons: list[MissionItem] = []
    circles: list[MissionItem] = []
    returns: list[MissionItem] = []
    k = 0
    while k < len(fence):
        item = fence[k]
        if item.command in (FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION):
            circles.append(item)
        elif item.command == FENCE_RETURN_POINT:
            returns.append(item)
        else:
            count = int(item.params[0]) if item.params[0] >= 1 and item.params[0].is_integer() else 0
            group = fence[k : k + count]
            if not count or len(group) < count or any(g.command != item.command for g in group):
                return fence
            polygons.extend(group)
            k += count
            continue
        k += 1
    return (*polygons, *circles, *returns)


#: Fence shapes whose param2 is their inclusion group (MAVLink: the vehicle must be inside all the
#: inclusion zones of one group, and inside at least one group); 0 (or NaN) is no group.
INCLUSION_GROUP_COMMANDS = frozenset({FENCE_POLYGON_VERTEX_INCLUSION, FENCE_CIRCLE_INCLUSION})


def mission_differences(original: Mission, copy: Mission) -> list[str]:
    """What ``copy`` means differently from ``original`` (empty when they mean the same).

    Home is compared when set (0, 0 is "not set" in every format), or when either is not the
    unset home (an item 0 without a position). Fence vertices and
    circles are compared by command, position, param1 (the vertex count or radius) and, for the
    inclusion shapes, param2 (their inclusion group; NaN counts as 0, no group): MAVLink gives
    them no altitude and no other parameter; the fence's shapes in any order.
    """
    problems: list[str] = []
    # found by an audit: an item 0 at 0, 0 that is no home (a speed change) was not compared,
    # and a writer that dropped it passed
    if original.home_set or copy.home_set or original.home != copy.home:
        problems += [f"home: {d}" for d in _item_differences(original.home, copy.home, shape_only=True)]
        if not _same_value(original.home.alt_m, copy.home.alt_m, 1e-6):
            problems.append(f"home altitude {copy.home.alt_m!r} instead of {original.home.alt_m!r}")
    for name, a_items, b_items in (
        ("mission item", original.items, copy.items),
        ("fence item", _fence_in_shape_order(original.fence), _fence_in_shape_order(copy.fence)),
        ("rally point", original.rally, copy.rally),
    ):
        if len(a_items) != len(b_items):
            problems.append(f"{len(b_items)} {name}s instead of {len(a_items)}")
            continue
        for k, (a, b) in enumerate(zip(a_items, b_items, strict=True)):
            shape = name == "fence item" and a.command != FENCE_RETURN_POINT
            if shape:
                grouped = a.command in INCLUSION_GROUP_COMMANDS
                start = 2 if grouped else 1
                # found by an audit: refused for every format, where .waypoints and .geojson keep them
                kept = zip((*a.params[start:], a.alt_m), (*b.params[start:], b.alt_m), strict=True)
                extra = [p for p, q in kept if not (p == 0.0 or math.isnan(p) or _same_value(p, q, 1e-9))]
                if extra:
                    which = "params 3-4" if grouped else "params 2-4"
                    problems.append(f"{name} {k}: its {which} and altitude ({extra}) have no place")
                group_a, group_b = (0.0 if math.isnan(g) else g for g in (a.params[1], b.params[1]))
                if grouped and not _same_value(group_a, group_b, 1e-9 * max(1.0, abs(group_a))):
                    problems.append(
                        f"{name} {k}: inclusion group (param2) {group_b!r} instead of {group_a!r}"
                    )
            problems += [
                f"{name} {k + (name == 'mission item')}: {d}"
                for d in _item_differences(a, b, shape_only=shape)
            ]
    return problems


def read_mission(path: str | Path, *, warn_unnumbered: bool = True) -> Mission:
    """Read a ``.waypoints``/``.txt`` (QGC WPL 110), ``.plan`` or auvmission ``.geojson`` file.

    Parameters
    ----------
    path
        The mission file; its suffix chooses the reader.
    warn_unnumbered
        Warn when the mission holds more items than MAVLink can number (``check`` says it as an
        error instead, and passes False so that it is not said twice).

    Returns
    -------
    Mission
        Home, the mission items, the geofence and the rally points the file holds.

    Raises
    ------
    InputError
        When the file cannot be read or is not a valid mission of its type (the message names
        the line or item).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from auvmission.build import waypoint
    >>> from auvmission.items import Mission, MissionItem
    >>> home = MissionItem(16, 0, 43.0, 5.0, 0.0)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "m.waypoints"
    >>> mission = Mission(home, (waypoint(43.001, 5.0, 10.0, acceptance_m=2.0),))
    >>> write_mission(path, mission, cruise_speed_mps=1.5)
    >>> read_mission(path).items[0].alt_m
    -10.0
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MISSION_SUFFIXES:
        raise InputError(
            f"mission file {path} has an unknown type {suffix or '(none)'}: "
            f"use one of {', '.join(MISSION_SUFFIXES)}"
        )
    text = read_text(path, what="mission file")  # a regular file of UTF-8 text, size bounded
    mission = parse_mission_text(text, suffix, source=str(path))
    warn_far_home(mission, str(path))
    unnumbered = too_many_items(mission)  # found by an audit: read, and written as .plan, silently
    if unnumbered and warn_unnumbered:
        warnings.warn(
            f"{path}: {unnumbered}: no MAVLink upload can carry it", AuvMissionWarning, stacklevel=2
        )
    return mission


def parse_mission_text(text: str, suffix: str, *, source: str = "mission") -> Mission:
    """Read the text of a mission file of the given type (``.waypoints``/``.txt``, ``.plan`` or
    ``.geojson``), as :func:`read_mission` reads a file."""
    suffix = suffix.lower()
    if suffix in WPL_SUFFIXES:
        return parse_waypoints(text, source=source)
    if suffix == ".plan":
        return _in_place(parse_plan(text, source=source), source, PLAN_PLACES)
    if suffix == ".geojson":
        return _in_place(parse_geojson_mission(text, source=source), source, GEOJSON_PLACES)
    raise InputError(f"unknown mission file type {suffix!r}: use one of {', '.join(MISSION_SUFFIXES)}")


#: Where a .plan and an auvmission GeoJSON keep the mission, the fence and the rally points.
PLAN_PLACES = {
    "mission": "mission.items",
    "fence": "geoFence (as polygons and circles)",
    "rally": "rallyPoints",
}
GEOJSON_PLACES = {"mission": 'role "item"', "fence": 'role "fence"', "rally": 'role "rally"'}


def _in_place(mission: Mission, source: str, places: dict[str, str]) -> Mission:
    """The mission, refused when a fence or rally command is among its mission items or another
    command among its fence or rally items (found by an audit: a rally point read as a mission
    item and uploaded so, and a waypoint read as a fence item; a .waypoints file sorts them by
    command, these formats say by place where each goes)."""
    groups = {"mission": mission.items, "fence": mission.fence, "rally": mission.rally}
    for kind, items in groups.items():
        for k, item in enumerate(items):
            belongs = (
                "fence"
                if item.command in FENCE_COMMANDS
                else "rally"
                if item.command in RALLY_COMMANDS
                else "mission"
            )
            if belongs != kind:
                what = {"mission": "a mission item", "fence": "a fence item", "rally": "a rally point"}
                number = f"item {k + 1}" if kind == "mission" else f"{kind} item {k}"
                raise InputError(
                    f"{source}: {number} ({places[kind]}) is {command_name(item.command)}, "
                    f"{what[belongs]}: it goes under {places[belongs]}"
                )
    return mission


def warn_far_home(mission: Mission, source: str) -> None:
    """Warn when home is so far from the mission that it cannot be where the vehicle starts."""
    distance = home_distance_m(mission)
    if distance is not None and distance > FAR_HOME_M:
        home = mission.home
        warnings.warn(
            f"{source}: home ({home.lat_deg:.5f}, {home.lon_deg:.5f}) is {distance / 1000:,.0f} km from "
            "the nearest waypoint; it is kept as home and used for nothing else (the mission is flown "
            "from its first waypoint, in that waypoint's UTM zone)",
            AuvMissionWarning,
            stacklevel=3,
        )


def mission_text(mission: Mission, suffix: str, *, cruise_speed_mps: float) -> str:
    """The text of a mission file of the given type, checked by reading it back: a format that
    cannot keep what the mission means raises :class:`ConversionLoss` naming what it would lose."""
    instance_of(mission, "mission", Mission, "a Mission (read one with read_mission)")
    positive_number(cruise_speed_mps, "cruise_speed_mps", "m/s")  # a .plan records it
    suffix = suffix.lower()
    if suffix not in MISSION_SUFFIXES:
        raise InputError(f"unknown mission file type {suffix!r}: use one of {', '.join(MISSION_SUFFIXES)}")
    cannot = f"a {suffix} file cannot keep this mission"
    try:
        if suffix in WPL_SUFFIXES:
            mission = wpl_mission(mission)
            text, back = waypoints_text(mission), parse_waypoints
        elif suffix == ".plan":
            mission = plan_mission(mission)
            text, back = plan_text(mission, cruise_speed_mps=cruise_speed_mps), parse_plan
        else:
            text, back = geojson_text(mission), parse_geojson_mission
    except ConversionLoss as exc:  # each refusal says it is the file to be written that cannot
        if str(exc).startswith(cannot):
            raise
        raise ConversionLoss(f"{cannot}: {exc}") from None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AuvMissionWarning)
        try:
            copy = back(text, source=f"the {suffix} text it would be")
        except InputError as exc:  # found by an audit: read as a fault of some .plan input
            raise ConversionLoss(f"{cannot}: {exc}") from None
        problems = mission_differences(mission, copy)
    if problems:
        more = f" (and {len(problems) - 3} more)" if len(problems) > 3 else ""
        # found by an audit: "group 0.0 instead of 1.0" read as the input's group being 0
        raise ConversionLoss(f"{cannot} (read back, it would hold): " + "; ".join(problems[:3]) + more)
    return text


def write_mission(path: str | Path, mission: Mission, *, cruise_speed_mps: float) -> None:
    """Write a mission file atomically, the type chosen by the suffix (see :func:`mission_text`).

    Parameters
    ----------
    path
        The file to write: ``.waypoints``/``.txt``, ``.plan`` or ``.geojson``. It is written to a
        temporary file beside it and renamed over it, so it is never half-written.
    mission
        The mission to write.
    cruise_speed_mps
        The vehicle's cruise speed (the ``.plan`` format records it).

    Raises
    ------
    InputError
        When the suffix is not a mission type, or the format cannot hold what the mission holds.
    """
    path = Path(path)
    text = mission_text(mission, path.suffix, cruise_speed_mps=cruise_speed_mps)
    atomic_write_text(path, text)
