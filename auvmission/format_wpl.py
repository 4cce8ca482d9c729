"""QGC WPL 110 mission files (``.waypoints``, and ``.txt`` as ArduPilot and MAVProxy save them):
text and parser; see :mod:`auvmission.formats` for what every reader keeps and checks."""

from __future__ import annotations

import dataclasses
import math
import re
import warnings
from collections.abc import Iterable

from auvmission.errors import AuvMissionWarning, InputError
from auvmission.format_fields import ConversionLoss, checked_item
from auvmission.items import (
    DO_JUMP,
    FENCE_COMMANDS,
    GLOBAL_FRAMES,
    HOME_COMMANDS,
    RALLY_COMMANDS,
    UNSET_HOME,
    Mission,
    MissionItem,
    command_name,
    counted,
    too_many_items,
)

__all__ = [
    "WPL_HEADER",
    "WPL_SUFFIXES",
    "parse_waypoints",
    "waypoints_text",
    "wpl_mission",
]


#: A WPL field as a whole number, and as a float (``nan`` included), before conversion.
_INT = re.compile(r"[+-]?[0-9]{1,10}")
_FLOAT = re.compile(
    r"[+-]?([0-9]{1,400}(\.[0-9]{0,400})?|\.[0-9]{1,400})([eE][+-]?[0-9]{1,4})?|[+-]?nan", re.IGNORECASE
)


WPL_SUFFIXES = (".waypoints", ".txt")


WPL_HEADER = "QGC WPL 110"


#: (name, lowest, highest) of the WPL integer fields.
_WPL_INTS = {0: ("seq", 0, 65535), 1: ("current", 0, 255), 2: ("frame", 0, 255), 3: ("command", 0, 65535)}


_WPL_FLOATS = ("param1", "param2", "param3", "param4", "x (param5)", "y (param6)", "z (param7)")


def _wpl_int(text: str, index: int, where: str) -> int:
    # autocontinue is a flag: MAVProxy sends another value as it is, QGroundControl reads it as 0
    name, lo, hi = _WPL_INTS.get(index, ("autocontinue", 0, 1))
    if not _INT.fullmatch(text) or not lo <= int(text) <= hi:
        raise InputError(f"{where}: {name} {text[:20]!r} is not a whole number in [{lo}, {hi}]")
    return int(text)


def _wpl_float(text: str, name: str, where: str) -> float:
    if not _FLOAT.fullmatch(text):
        raise InputError(f"{where}: {name} {text[:20]!r} is not a number")
    value = float(text)
    if math.isinf(value):
        raise InputError(f"{where}: {name} {text[:20]!r} is not finite")
    return value


def _num(value: float) -> str:
    """Shortest text that reads back as the same float (NaN as ``nan``, as pymavlink writes it)."""
    if math.isnan(value):
        return "nan"
    value = float(value) + 0.0  # folds -0.0 into 0.0
    if value.is_integer() and abs(value) < 1e15:
        return f"{value:.1f}"
    return repr(value)


def _plain(value: float) -> str:
    """A plain number in x/y (MAV_FRAME_MISSION): 10 decimals when exact, else in full."""
    fixed = f"{value + 0.0:.10f}"
    return fixed if float(fixed) == value else repr(value)


def _coordinate(value: float) -> str:
    """Latitude or longitude of a WPL line: 10 decimals (about 0.01 mm)."""
    return f"{value + 0.0:.10f}"


def _wpl_lines(items: Iterable[MissionItem], *, home_first: bool) -> list[str]:
    lines = [WPL_HEADER]
    for seq, item in enumerate(items):
        fields = [
            str(seq),
            "1" if seq == 0 and home_first else "0",
            str(item.frame),
            str(item.command),
            *(_num(p) for p in item.params),
            _coordinate(item.lat_deg) if item.frame in GLOBAL_FRAMES else _plain(item.lat_deg),
            _coordinate(item.lon_deg) if item.frame in GLOBAL_FRAMES else _plain(item.lon_deg),
            _num(item.alt_m),
            "1" if item.autocontinue else "0",
        ]
        lines.append("\t".join(fields))
    return lines


def wpl_mission(mission: Mission) -> Mission:
    """What a WPL file of the mission holds: a fence or rally points without mission items keep
    no home (a fence or rally file has none, and QGroundControl writes a planned home into every
    ``.plan``), which a warning says."""
    if mission.items or not mission.home_set or bool(mission.fence) == bool(mission.rally):
        return mission
    what = "fence" if mission.fence else "rally"
    home = mission.home
    warnings.warn(
        f"the planned home position ({home.lat_deg:.7f}, {home.lon_deg:.7f}) is not kept: the mission "
        f"has no mission items, and a {what} file holds no home",
        AuvMissionWarning,
        stacklevel=3,
    )
    return dataclasses.replace(mission, home=UNSET_HOME)


def waypoints_text(mission: Mission) -> str:
    """The mission as QGC WPL 110: 12 tab-separated fields a line, home first.

    A WPL file holds one MAVLink mission type, as ArduPilot and MAVProxy write them: a mission
    (home first), or a fence, or rally points. A mission that holds more than one raises
    :class:`ConversionLoss`. A planned home beside a fence or rally points alone is left out
    (:func:`wpl_mission`).
    """
    mission = wpl_mission(mission)
    kinds = [
        name
        for name, present in (
            ("mission items", bool(mission.items) or mission.home_set),
            (counted(len(mission.fence), "fence item"), bool(mission.fence)),
            (counted(len(mission.rally), "rally point"), bool(mission.rally)),
        )
        if present
    ]
    if len(kinds) > 1:
        raise ConversionLoss(
            "a QGC WPL file holds one mission type, and this mission holds "
            + " and ".join(kinds)
            + ": write a .plan or .geojson, or leave the fence and rally points out (convert --drop-fence, "
            "--drop-rally; download --only)"
        )
    problem = too_many_items(mission)
    if problem:
        raise ConversionLoss(f"{problem}, and a WPL file numbers them as MAVLink does")
    if mission.fence:
        return "\n".join(_wpl_lines(mission.fence, home_first=False)) + "\n"
    if mission.rally:
        return "\n".join(_wpl_lines(mission.rally, home_first=False)) + "\n"
    if not mission.items and not mission.home_set and mission.home == UNSET_HOME:
        # found by an audit: an item 0 that is no home (a PX4 mission of one speed change) was
        # dropped here, the file written empty; only the unset home alone is no line at all
        return WPL_HEADER + "\n"
    return "\n".join(_wpl_lines(mission.all_items, home_first=True)) + "\n"


def parse_waypoints(text: str, *, source: str = "mission") -> Mission:
    """Read QGC WPL 110 text (the 12 fields parted by any run of tabs and spaces, as pymavlink
    and MAVProxy read them; ``#`` comments and blank lines skipped). Line 0 is home, unless the
    file is a fence or rally file."""
    rows = [
        (number, line.strip())
        # lines end at \n, \r\n or \r only, as a file read in text mode (pymavlink's) ends them;
        # str.splitlines also ends them at a form feed or U+2028 (found by an audit: a comment
        # holding U+2028 was read on as data, and later errors named the wrong line)
        for number, line in enumerate(text.replace("\r\n", "\n").replace("\r", "\n").split("\n"), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not rows or not rows[0][1].startswith("QGC WPL"):
        raise InputError(f"{source}: not a QGC WPL file (the first line must be 'QGC WPL 110')")
    version = rows[0][1].split()[-1]
    # QGC WPL 120 is an older QGroundControl's file: no home line (found by an audit: refused,
    # where QGroundControl reads it, and editing its header to 110 reads its first item as home)
    no_home = rows[0][1].split() == ["QGC", "WPL", "120"]
    if rows[0][1].split() != ["QGC", "WPL", "110"] and not no_home:
        raise InputError(f"{source}: QGC WPL version {version[:20]!r} is not supported (use 110 or 120)")
    parsed: list[tuple[int, int, MissionItem]] = []  # (line, seq, item)
    flagged: list[int] = []  # lines after the first with current set
    for line_no, line in rows[1:]:
        where = f"{source}, line {line_no}"
        fields = line.split()  # found by an audit: a line of tabs and spaces, or two tabs, was refused
        if len(fields) != 12:
            raise InputError(f"{where}: expected 12 fields, found {len(fields)}")
        seq, current, frame, command = (_wpl_int(fields[k], k, where) for k in range(4))
        if current and parsed:
            flagged.append(line_no)
        values = [_wpl_float(f, name, where) for f, name in zip(fields[4:11], _WPL_FLOATS, strict=True)]
        autocontinue = _wpl_int(fields[11], 11, where) != 0
        item = checked_item(
            where, command, frame, values[4], values[5], values[6], tuple(values[:4]), autocontinue
        )
        parsed.append((line_no, seq, item))
    if (
        not no_home
        and parsed
        and parsed[0][1] != 0
        and parsed[0][2].command not in FENCE_COMMANDS | RALLY_COMMANDS
    ):
        raise InputError(
            f"{source}, line {parsed[0][0]}: the first item has sequence number {parsed[0][1]}, not 0: "
            "the file has no home line (item 0), and reading this item as home would leave it out of "
            "the mission; add a home line with sequence number 0"
        )
    if flagged:
        warnings.warn(
            f"{source}, line {flagged[0]}: its current flag is set ({len(flagged)} such lines after the "
            "first); it is not kept: a mission upload does not take the current item from it "
            "(ArduPilot ignores it), and auvmission writes current on home only",
            AuvMissionWarning,
            stacklevel=2,
        )
    bad = [(number, seq, k) for k, (number, seq, _) in enumerate(parsed) if seq != k]
    if bad:
        first_line, seq, k = bad[0]
        jump = next((number for number, _, it in parsed if it.command == DO_JUMP), None)
        if jump is not None:
            raise InputError(
                f"{source}: line {first_line} has sequence number {seq} where {k} was expected, and the "
                f"DO_JUMP of line {jump} names its target by sequence number: renumbering would change "
                "where it jumps; number the items 0, 1, 2, ... in file order"
            )
        warnings.warn(
            f"{source}: line {first_line} has sequence number {seq} where {k} was expected "
            f"({len(bad)} such lines); the items are numbered in file order, as pymavlink and "
            "MAVProxy load them",
            AuvMissionWarning,
            stacklevel=2,
        )
    if no_home:
        parsed = _home_put_in_front(parsed, source)
    return _split_types(parsed, source)


def _home_put_in_front(
    parsed: list[tuple[int, int, MissionItem]], source: str
) -> list[tuple[int, int, MissionItem]]:
    """The lines of a QGC WPL 120 file read as QGroundControl's ``_loadTextMissionFile`` reads
    them: every line a mission item, an unset home put in front, and each DO_JUMP's target (a
    whole number, as QGroundControl casts it) moved up one to stay on its item."""
    items = []
    moved = 0
    for line, _, item in parsed:
        if item.command in FENCE_COMMANDS | RALLY_COMMANDS:
            # found by an audit: split off as fence, where QGroundControl reads it as an item
            raise InputError(
                f"{source}, line {line}: {command_name(item.command)} in a QGC WPL 120 file, which "
                "QGroundControl reads as mission items only (it would upload this line as one); "
                "give the fence or rally points in their own file"
            )
        target = item.params[0]
        if item.command == DO_JUMP and math.isfinite(target) and 0 <= target < 65535:
            item = dataclasses.replace(item, params=(float(int(target) + 1), *item.params[1:]))
            moved += 1
        items.append(item)
    named = "its target" if moved == 1 else "their targets"
    jumps = f", and {counted(moved, 'DO_JUMP')} moved up one to stay on {named}" if moved else ""
    warnings.warn(
        f"{source}: QGC WPL 120 (an older QGroundControl's file) has no home line: read as "
        f"QGroundControl reads it, every line a mission item and home not set{jumps}",
        AuvMissionWarning,
        stacklevel=3,
    )
    home_line = parsed[0][0] if parsed else 1
    return [(home_line, 0, UNSET_HOME)] + [
        (line, seq, it) for (line, seq, _), it in zip(parsed, items, strict=True)
    ]


def _split_types(parsed: list[tuple[int, int, MissionItem]], source: str) -> Mission:
    """Home, mission items, fence and rally from WPL lines in file order."""
    if not parsed:
        return Mission()
    fence = [it for _, _, it in parsed if it.command in FENCE_COMMANDS]
    rally = [it for _, _, it in parsed if it.command in RALLY_COMMANDS]
    first = parsed[0][2]
    if first.command in FENCE_COMMANDS or first.command in RALLY_COMMANDS:
        stray = next(
            ((ln, it) for ln, _, it in parsed if it.command not in FENCE_COMMANDS | RALLY_COMMANDS), None
        )
        if stray is not None:
            raise InputError(
                f"{source}, line {stray[0]}: {command_name(stray[1].command)} in a fence or rally file "
                "(its first item is not a home); a file holds one mission type"
            )
        return Mission(fence=tuple(fence), rally=tuple(rally))
    kept = [k for k, (_, _, it) in enumerate(parsed) if it.command not in FENCE_COMMANDS | RALLY_COMMANDS]
    if first.command not in HOME_COMMANDS:
        warnings.warn(
            f"{source}, line {parsed[0][0]}: its first item, {command_name(first.command)}, is read as "
            "home (item 0): ArduPilot takes item 0 as home and does not run it, while a vehicle that "
            "is not ArduPilot (PX4) flies it as a mission item; for ArduPilot, put a home line "
            "(NAV_WAYPOINT) before it",
            AuvMissionWarning,
            stacklevel=3,
        )
    items = [parsed[k][2] for k in kept[1:]]
    if len(kept) < len(parsed):
        items = _jumps_renumbered(parsed, kept, items, source)
    return Mission(first, tuple(items), tuple(fence), tuple(rally))


def _jumps_renumbered(
    parsed: list[tuple[int, int, MissionItem]], kept: list[int], items: list[MissionItem], source: str
) -> list[MissionItem]:
    """The mission items of a file whose fence or rally lines are taken out of it, with each
    DO_JUMP's target (param1, a sequence number of the file) moved to where its item now is; a
    jump to a fence or rally line is refused."""
    new_seq = {old: new for new, old in enumerate(kept)}
    out = []
    for k, item in zip(kept[1:], items, strict=True):
        target = item.params[0]
        if item.command == DO_JUMP and math.isfinite(target) and 0 <= target < len(parsed):
            # the item the file's numbering names: ArduPilot cuts a fractional target to a whole
            # one (found by an audit: 3.5 was kept, and named another item once the lines moved)
            named = int(target)
            if named not in new_seq:
                raise InputError(
                    f"{source}, line {parsed[k][0]}: DO_JUMP to item {named}, a "
                    f"{command_name(parsed[named][2].command)} line, not a mission item"
                )
            if new_seq[named] != named:
                moved = float(new_seq[named])
                item = dataclasses.replace(item, params=(moved, *item.params[1:]))
                cut = "" if named == target else f" ({target:g}, cut to {named} as ArduPilot cuts it)"
                warnings.warn(
                    f"{source}, line {parsed[k][0]}: DO_JUMP to item {named}{cut} is now to item "
                    f"{int(moved)}: the fence and rally lines before it are kept apart from the mission",
                    AuvMissionWarning,
                    stacklevel=3,
                )
        out.append(item)
    return out
