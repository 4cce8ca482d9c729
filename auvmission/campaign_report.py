"""A campaign's files: campaign.json, campaign.geojson, the whole area's certainty.png and each
sortie's folder (the plan's files, its report with its place in the campaign)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from auvmission import report
from auvmission.area import area_to_geojson, line_to_geojson
from auvmission.campaign import Campaign, Sortie
from auvmission.campaign_folder import CAMPAIGN_FILE
from auvmission.certainty import CertaintyMap
from auvmission.config import MissionConfig
from auvmission.config_file import config_to_dict
from auvmission.projection import Projection
from auvmission.survey import SURVEY_FILES, survey_files

__all__ = [
    "CAMPAIGN_TOP_FILES",
    "SORTIE_FILES",
    "campaign_files",
    "campaign_geojson",
    "campaign_summary",
    "sortie_report",
]


def _certainty_block(cmap: CertaintyMap, config: MissionConfig) -> dict[str, Any]:
    return {
        "observations": cmap.observations,
        "cells": len(cmap.probability),
        "cell_m": list(cmap.workspace.cell_m),
        "mean": cmap.mean,
        "min_ratio": cmap.min_ratio,
        "max_min_ratio": config.requirements.max_min_ratio,
        "certainty": config.requirements.certainty,
        "met": cmap.min_ratio <= config.requirements.max_min_ratio,
    }


def _sortie_row(s: Sortie, start_s: float, projection: Projection) -> dict[str, Any]:
    return {
        "sortie": s.name,
        "block": s.block.name,
        "start_s": round(start_s, 3),
        "duration_s": round(s.duration_s, 3),
        "mission_s": round(s.survey.timeline.duration_s, 3),
        "transit_out_s": round(s.transit_out_s, 3),
        "transit_back_s": round(s.transit_back_s, 3),
        "energy_wh": round(s.energy_wh, 3),
        "fixes": s.fixes,
        "items": s.items,
        "max_sigma_m": round(s.max_sigma_m, 4),
        "lines": s.survey.report["lines"],
        "area_m2": round(projection.true_area_m2(s.block.area_xy), 3),  # on the ellipsoid
        # its own report's warning for its block alone ('' when none); the campaign's verdict is the
        # whole area's map, every sortie together (its requirement)
        "caveat": s.survey.caveat,
    }


def campaign_summary(c: Campaign) -> dict[str, Any]:
    """The contents of campaign.json."""
    config = c.config
    vehicle = config.vehicle
    vehicles = []
    for v, (group, starts, end) in enumerate(
        zip(c.schedule.sorties, c.schedule.start_s, c.schedule.end_s, strict=True)
    ):
        vehicles.append(
            {
                "vehicle": v + 1,
                "end_s": round(end, 3),
                "sorties": [
                    _sortie_row(c.sorties[k], t, c.projection) for k, t in zip(group, starts, strict=True)
                ],
            }
        )
    launch = config.campaign.launch
    return {
        "sorties": len(c.sorties),
        "campaign_s": round(c.schedule.makespan_s, 3),
        "vehicles": vehicles,
        "certainty": _certainty_block(c.certainty, config),
        "requirement": {"met": c.met, "shortfall": c.shortfall, "caveat": c.caveat},
        "along_track": None if c.along_track is None else c.along_track.to_dict(),
        "why": c.reason,
        "schedule": {
            "exact": c.schedule.exact,
            "holds": [
                {
                    "sortie": c.sorties[h.sortie].name,
                    "held_s": round(h.held_s, 3),
                    "clear_of": c.sorties[h.clear_of].name,
                }
                for h in c.holds
            ],
            "closest_approach": None
            if c.approach is None
            else c.approach.to_dict(tuple(s.name for s in c.sorties)),
            "lower_bound_s": round(c.schedule.lower_bound_s, 3),
            "turnaround_s": config.campaign.turnaround_s,
        },
        "sortie_limits": {
            "usable_endurance_s": round(vehicle.usable_endurance_s, 3),
            "usable_battery_wh": round(vehicle.usable_battery_wh, 3),
            "reserve_fraction": vehicle.reserve_fraction,
            "max_mission_items": vehicle.max_mission_items,
            "max_sigma_m": config.navigation.max_sigma_m,
        },
        "launch": None if launch is None else {"lat": launch[0], "lon": launch[1]},
        "transit_speed_mps": config.campaign.transit_mps(vehicle),
        "crs": c.projection.crs,
        "angle_deg": c.angle_deg,  # unrounded: evaluate DIR builds the same map grid
        "area_m2": round(c.projection.true_area_m2(c.area_xy), 3),
        "area": area_to_geojson(c.area),
        "config": _stored_config(config),
    }


def _stored_config(config: MissionConfig) -> dict[str, Any]:
    """The mission file as campaign.json keeps it: a relative bathymetry path (relative to where
    the campaign was planned) made absolute, so ``info DIR`` finds it from any folder."""
    stored = config_to_dict(config)
    bathymetry = stored["survey"].get("bathymetry")
    if bathymetry:
        stored["survey"]["bathymetry"] = os.path.abspath(bathymetry)
    return stored


def _lonlat(projection: Projection, xy: np.ndarray) -> list[list[float]]:
    lon, lat = projection.to_lonlat(xy[:, 0], xy[:, 1])
    return [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]


def campaign_geojson(c: Campaign) -> dict[str, Any]:
    """The area, the blocks and each sortie's track, by vehicle."""
    who = c.vehicle_of()
    features: list[dict[str, Any]] = [
        {"type": "Feature", "geometry": area_to_geojson(c.area), "properties": {"role": "area"}}
    ]
    for k, s in enumerate(c.sorties):
        vehicle, start = who[k]
        props = {"sortie": s.name, "block": s.block.name, "vehicle": vehicle, "start_s": round(start, 3)}
        features.append(
            {
                "type": "Feature",
                "geometry": area_to_geojson(c.projection.unproject(s.block.area_xy)),
                "properties": {"role": "block", **props},
            }
        )
        tl = s.survey.timeline
        track = np.vstack([tl.xy0[:1], tl.xy1])
        if c.launch_xy is not None:
            track = np.vstack([[c.launch_xy], track, [c.launch_xy]])
        features.append(
            {
                "type": "Feature",
                "geometry": line_to_geojson(_lonlat(c.projection, track)),
                "properties": {"role": "track", **props, "duration_s": round(s.duration_s, 3)},
            }
        )
    if c.launch_xy is not None:
        features.append(
            {
                "type": "Feature",
                "geometry": {
                    "type": "Point",
                    "coordinates": _lonlat(c.projection, np.array([c.launch_xy]))[0],
                },
                "properties": {"role": "launch"},
            }
        )
    return {"type": "FeatureCollection", "features": features}


def sortie_report(c: Campaign, k: int) -> dict[str, Any]:
    """A sortie's report.json: the plan's report with the sortie's place in the campaign."""
    s = c.sorties[k]
    vehicle, start = c.vehicle_of()[k]
    return {**s.survey.report, "sortie": {"vehicle": vehicle, **_sortie_row(s, start, c.projection)}}


def campaign_files(c: Campaign) -> dict[str, str | bytes]:
    """Every file of a campaign folder: campaign.json, campaign.geojson, certainty.png and each
    sortie's plan files under ``sortie-NN/``."""
    from auvmission.pictures import certainty_png

    files: dict[str, str | bytes] = {
        CAMPAIGN_FILE: report.dumps(campaign_summary(c)),
        "campaign.geojson": report.dumps(campaign_geojson(c)),
        "certainty.png": certainty_png(c.certainty, title=f"campaign of {len(c.sorties)} sorties"),
    }
    for k, s in enumerate(c.sorties):
        for name, data in survey_files(s.survey).items():
            files[f"{s.name}/{name}"] = data
        files[f"{s.name}/report.json"] = report.dumps(sortie_report(c, k))
    return files


#: The files of each sortie folder.
SORTIE_FILES = SURVEY_FILES
#: The campaign's files beside its sortie folders (:func:`campaign_files`).
CAMPAIGN_TOP_FILES = (CAMPAIGN_FILE, "campaign.geojson", "certainty.png")
