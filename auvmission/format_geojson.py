"""auvmission's GeoJSON missions: one feature an item (home, items, fence, rally) and the parser
that reads them back; see :mod:`auvmission.formats`."""

from __future__ import annotations

import json
from typing import Any

from auvmission.errors import InputError
from auvmission.format_fields import (
    checked_item,
    json_float_or_none,
    json_int,
    json_number,
    json_param,
    parse_json,
)
from auvmission.items import (
    GLOBAL_FRAMES,
    POSITIONAL_DO_COMMANDS,
    UNSET_HOME,
    Mission,
    MissionItem,
)

__all__ = [
    "geojson_text",
    "item_features",
    "parse_geojson_mission",
]


def _feature(item: MissionItem, role: str, seq: int, *, located: bool) -> dict[str, Any]:
    return {
        "type": "Feature",
        "geometry": {"type": "Point", "coordinates": [item.lon_deg, item.lat_deg]} if located else None,
        "properties": {
            "role": role,
            "seq": seq,
            "command": item.command,
            "frame": item.frame,
            "params": [json_param(p) for p in item.params],
            "lat": item.lat_deg,
            "lon": item.lon_deg,
            "alt_m": json_param(item.alt_m),
            "autocontinue": item.autocontinue,
        },
    }


def item_features(mission: Mission) -> list[dict[str, Any]]:
    """One GeoJSON Point feature per mission item (role ``item``, home first), fence item (role
    ``fence``) and rally point (``rally``); null geometry for items without a position."""
    features = []
    for seq, item in enumerate(mission.all_items):
        goes_to = item.has_position or (
            item.frame in GLOBAL_FRAMES and item.command in POSITIONAL_DO_COMMANDS
        )
        located = (
            (mission.home_set if seq == 0 else goes_to and not (item.lat_deg == 0.0 and item.lon_deg == 0.0))
            and -90.0 <= item.lat_deg <= 90.0
            and -180.0 <= item.lon_deg <= 180.0
        )  # another DO_ command's x/y are its params; 0, 0 is "here" (ArduPilot), not a place
        features.append(_feature(item, "item", seq, located=located))
    for role, group in (("fence", mission.fence), ("rally", mission.rally)):
        features.extend(_feature(it, role, seq, located=True) for seq, it in enumerate(group))
    return features


def parse_geojson_mission(text: str, *, source: str = "mission") -> Mission:
    """Read the mission items stored in an auvmission GeoJSON (features with role "item",
    "fence" or "rally")."""
    doc = parse_json(text, source)
    features = doc.get("features") if isinstance(doc, dict) else None
    if not isinstance(features, list):
        raise InputError(f"{source}: not a GeoJSON FeatureCollection")
    groups: dict[str, list[tuple[int, MissionItem]]] = {"item": [], "fence": [], "rally": []}
    for feature in features:
        props = feature.get("properties") if isinstance(feature, dict) else None
        if (
            not isinstance(props, dict)
            or not isinstance(props.get("role"), str)
            or props["role"] not in groups
        ):
            continue
        where = f"{source}, {props['role']} feature {len(groups[props['role']]) + 1}"
        params = props.get("params")
        if not isinstance(params, list) or len(params) != 4:
            raise InputError(f"{where}: params must be an array of 4 numbers or nulls")
        auto = props.get("autocontinue", True)
        if not isinstance(auto, bool):
            raise InputError(f"{where}: autocontinue must be true or false")
        item = checked_item(
            where,
            json_int(props.get("command"), "command", where, 0, 65535),
            json_int(props.get("frame"), "frame", where, 0, 255),
            json_number(props.get("lat"), "lat", where),
            json_number(props.get("lon"), "lon", where),
            json_number(props.get("alt_m"), "alt_m", where, allow_null=True),
            tuple(json_number(v, f"param{k}", where, allow_null=True) for k, v in enumerate(params, 1)),
            auto,
        )
        _check_geometry(feature, item, where)
        groups[props["role"]].append((json_int(props.get("seq"), "seq", where, 0, 2**31 - 1), item))
    if not any(groups.values()):
        raise InputError(
            f'{source}: holds no mission items (features with role "item", as auvmission writes them)'
        )
    for role, group in groups.items():
        seqs = sorted(seq for seq, _ in group)
        if seqs != list(range(len(seqs))):
            missing = sorted(set(range(len(seqs))) - set(seqs))
            what = f"seq {missing[0]} is missing" if missing else "a seq is repeated"
            note = " (seq 0 is home)" if role == "item" and missing[:1] == [0] else ""
            raise InputError(
                f'{source}: the features with role "{role}" must have seq 0 to {len(seqs) - 1}, '
                f"each once; {what}{note}"
            )
    ordered = {k: [it for _, it in sorted(v, key=lambda pair: pair[0])] for k, v in groups.items()}
    items = ordered["item"]
    home = items[0] if items else UNSET_HOME
    return Mission(home, tuple(items[1:]), tuple(ordered["fence"]), tuple(ordered["rally"]))


#: Most difference (degrees) between a feature's point and its properties' lat/lon: MAVLink's own
#: step (1e-7 degrees, about 1 cm), so that a file saved again by a GIS tool that rounds its
#: points to 7 decimals (GDAL's GeoJSON default under RFC 7946) still reads; a point moved further
#: is refused.
GEOMETRY_TOLERANCE_DEG = 1e-7


def _check_geometry(feature: dict[str, Any], item: MissionItem, where: str) -> None:
    """A feature's point must be where its properties put the item: the properties are what is
    read, so a point moved in a GIS tool alone would be read as not moved."""
    geometry = feature.get("geometry")
    if not isinstance(geometry, dict) or geometry.get("type") != "Point":
        return
    coords = geometry.get("coordinates")
    if not isinstance(coords, list) or len(coords) < 2:
        return
    lon, lat = json_float_or_none(coords[0]), json_float_or_none(coords[1])
    if lon is None or lat is None:  # no number, or none a float holds (found by an audit)
        return
    if abs(lon - item.lon_deg) > GEOMETRY_TOLERANCE_DEG or abs(lat - item.lat_deg) > GEOMETRY_TOLERANCE_DEG:
        raise InputError(
            f"{where}: its point ({lat!r}, {lon!r}) is not where its properties lat/lon put the item "
            f"({item.lat_deg!r}, {item.lon_deg!r}): the properties are what is read; edit both, or set "
            "the geometry to null"
        )


def geojson_text(mission: Mission) -> str:
    """The text of an auvmission GeoJSON mission: one feature an item (see :func:`item_features`)."""
    doc = {"type": "FeatureCollection", "features": item_features(mission)}
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"
