"""Plan summaries (report.json) and the GeoJSON picture of a plan (a mission's own summary is
:mod:`auvmission.summaries`')."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from auvmission.area import area_to_geojson, line_to_geojson
from auvmission.formats import item_features
from auvmission.items import Mission
from auvmission.plan import Plan
from auvmission.summaries import summarize_mission
from auvmission.timeline import Timeline

__all__ = [
    "dumps",
    "plan_geojson",
    "plan_report",
    "surfacing_rows",
]


def surfacing_rows(plan: Plan, timeline: Timeline) -> list[dict[str, Any]]:
    """Position and fix time of every planned surfacing."""
    lon, lat = plan.projection.to_lonlat(timeline.fix_xy[1:, 0], timeline.fix_xy[1:, 1])
    return [
        {"index": k + 1, "lat": float(la), "lon": float(lo), "fix_time_s": float(t)}
        for k, (la, lo, t) in enumerate(zip(lat, lon, timeline.fix_time_s[1:], strict=True))
    ]


def plan_report(plan: Plan, mission: Mission, timeline: Timeline, **extra: Any) -> dict[str, Any]:
    """The report.json of a plan; ``extra`` blocks (certainty, initial, baselines) are added."""
    pattern = plan.pattern
    offsets = np.asarray(pattern.offsets_m)
    report: dict[str, Any] = {
        "crs": plan.projection.crs,
        "area_m2": round(plan.projection.true_area_m2(plan.area_xy), 3),
        "angle_deg": round(pattern.angle_deg, 6),
        "transects": len(pattern.transects),
        "lines": len(offsets),
        "line_spacings_m": [round(float(s), 4) for s in np.diff(offsets)],
        "surfacings": surfacing_rows(plan, timeline),
        **summarize_mission(mission, timeline, plan.config).to_dict(),
    }
    report.update(extra)
    return report


def plan_geojson(plan: Plan, mission: Mission, timeline: Timeline) -> dict[str, Any]:
    """The plan for a GIS: area, path, transects, surfacing points and every mission item."""
    proj = plan.projection

    def lonlat(xy: np.ndarray) -> list[list[float]]:
        lon, lat = proj.to_lonlat(xy[:, 0], xy[:, 1])
        return [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]

    features: list[dict[str, Any]] = [
        {"type": "Feature", "geometry": area_to_geojson(plan.area), "properties": {"role": "area"}},
        {
            "type": "Feature",
            "geometry": line_to_geojson(lonlat(plan.pattern.path_xy)),
            "properties": {"role": "path", "length_m": round(timeline.length_m, 3)},
        },
    ]
    for index, tr in enumerate(plan.pattern.transects):
        features.append(
            {
                "type": "Feature",
                "geometry": line_to_geojson(lonlat(np.array([tr.start_xy, tr.end_xy]))),
                "properties": {
                    "role": "transect",
                    "index": index,
                    "line": tr.line,
                    "cell": tr.cell,
                    "length_m": round(tr.length_m, 3),
                },
            }
        )
    for row, xy in zip(surfacing_rows(plan, timeline), timeline.fix_xy[1:], strict=True):
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": lonlat(xy[None])[0]},
                "properties": {"role": "surfacing", "index": row["index"], "fix_time_s": row["fix_time_s"]},
            }
        )
    features.extend(item_features(mission))
    return {"type": "FeatureCollection", "features": features}


def dumps(data: Any) -> str:
    """A report as indented JSON text with a final newline (the ``report.json`` file).

    >>> dumps({"fixes": 6})
    '{\\n  "fixes": 6\\n}\\n'
    """
    return json.dumps(data, indent=2) + "\n"
