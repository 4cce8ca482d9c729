"""The blocks of a campaign: the area cut in the transect frame into strips across the lines
and pieces along them, pieces a concave area leaves apart kept apart, neighbouring small pieces
joined, and a block cut in two when its sortie does not fit (see :mod:`auvmission.campaign`).

A block's tile (``area_xy``) is its share of the area; the tiles do not overlap. It is planned
over ``plan_xy``: the tile continued past each seam along the lines by :func:`seam_overlap_m`,
so that its lines run over the seam and cover it on their own. Blocks are named by their place
in the cutting (``s03-p02``, ``s03-p02a``, ``s03-p02-1``, ``s01-p01+s02-p01``) and seeded by
that name, never by the order in which they are planned.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from auvmission.config import MissionConfig
from auvmission.pattern import Geometry, from_track_frame, to_track_frame

__all__ = [
    "MIN_BLOCK_M2",
    "Block",
    "block_seed",
    "cut_blocks",
    "merge_blocks",
    "seam_overlap_m",
    "split_block",
]

#: Block polygons smaller than this (m^2) are slivers of the cutting, dropped.
MIN_BLOCK_M2 = 1.0


@dataclass(frozen=True)
class Block:
    """One block of the campaign: its name (its place in the cutting), the seed its plan uses,
    its tile of the area (``area_xy``, in the campaign's CRS; the tiles do not overlap) and the
    polygon it is planned over (``plan_xy``: the tile continued ``overlap_m`` past each seam
    across the transects, so that its lines run over the seam and cover it on their own)."""

    name: str
    area_xy: Geometry
    plan_xy: Geometry
    seed: int
    #: the block's rectangle in the transect frame: u along the transects, v across
    u_m: tuple[float, float]
    v_m: tuple[float, float]
    #: how far the planned lines continue past the low and high u seams (0 at the area's edge)
    overlap_m: tuple[float, float]


def block_seed(base: int, name: str) -> int:
    """A block's seed: from the campaign's seed and the block's name (in [0, 2^63 - 1])."""
    digest = hashlib.sha256(f"{base}:{name}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1  # within [0, 2^63 - 1]


def _rectangle(u0: float, u1: float, v0: float, v1: float, angle_deg: float) -> Polygon:
    uv = np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])
    return Polygon(from_track_frame(uv, angle_deg))


def _clip(area_xy: Geometry, rect: Polygon) -> Geometry | None:
    part = area_xy.intersection(rect)
    polys = [g for g in getattr(part, "geoms", [part]) if g.geom_type == "Polygon" and g.area >= MIN_BLOCK_M2]
    if not polys:
        return None
    return polys[0] if len(polys) == 1 else shapely.MultiPolygon(polys)


def _parts(geometry: Geometry | None) -> list[Polygon]:
    if geometry is None:
        return []
    return list(getattr(geometry, "geoms", [geometry]))


def _block(
    area_xy: Geometry,
    angle_deg: float,
    name: str,
    seed: int,
    u_m: tuple[float, float],
    v_m: tuple[float, float],
    overlap_m: tuple[float, float],
    plan_area_xy: Geometry | None = None,
) -> list[Block]:
    """The blocks of one rectangle: one, or, where the area leaves the rectangle in pieces that
    no path inside it joins (a concave area, an island), one per connected piece of the polygon
    it is planned over (named ``NAME-1``, ``NAME-2``, ...). The tile is cut from ``area_xy``,
    the polygon planned over from ``plan_area_xy`` (default: ``area_xy``)."""
    tile = _clip(area_xy, _rectangle(u_m[0], u_m[1], v_m[0], v_m[1], angle_deg))
    if tile is None:
        return []
    reach = _rectangle(u_m[0] - overlap_m[0], u_m[1] + overlap_m[1], v_m[0], v_m[1], angle_deg)
    planned = _clip(area_xy if plan_area_xy is None else plan_area_xy, reach) or tile
    groups: list[tuple[Polygon, list[Polygon]]] = []
    for component in _parts(planned):
        inside = [t for t in _parts(tile) if component.intersection(t).area > 0.5 * t.area]
        if inside:
            groups.append((component, inside))
    if len(groups) == 1:  # found by an audit: a sliver of the neighbour's ground across a notch
        return [Block(name, tile, groups[0][0], block_seed(seed, name), u_m, v_m, overlap_m)]
    out = []
    for k, (component, tiles) in enumerate(groups):
        part_name = f"{name}-{k + 1}"
        part_tile = tiles[0] if len(tiles) == 1 else shapely.MultiPolygon(tiles)
        out.append(Block(part_name, part_tile, component, block_seed(seed, part_name), u_m, v_m, overlap_m))
    return out


def _transect_m(block: Block, spacing_m: float, angle_deg: float) -> float:
    """A block's metres of transect, estimated: its area over the spacing, plus the line more
    that its own edges take (one transect's length)."""
    u = to_track_frame(shapely.get_coordinates(block.plan_xy), angle_deg)[:, 0]
    return float(block.plan_xy.area) / spacing_m + float(u.max() - u.min())


def merge_blocks(
    blocks: list[Block], capacity_m: float, spacing_m: float, angle_deg: float, seed: int
) -> list[Block]:
    """Join blocks that share a seam while one sortie holds them together (estimated in metres
    of transect): where a concave area or an island leaves small pieces of a strip, they are
    flown with their neighbours instead of as sorties of a few minutes. Deterministic: blocks
    are taken in order, each joining the first group it shares a seam with that has room."""
    groups: list[list[Block]] = []
    loads: list[float] = []
    for block in blocks:
        need = _transect_m(block, spacing_m, angle_deg)
        for k, group in enumerate(groups):
            if loads[k] + need > capacity_m:
                continue
            if any(block.area_xy.intersection(g.area_xy).length > 1.0 for g in group):
                group.append(block)
                loads[k] = _transect_m(_joined(group, seed), spacing_m, angle_deg)
                break
        else:
            groups.append([block])
            loads.append(need)
    return [_joined(group, seed) for group in groups]


def _joined(group: list[Block], seed: int) -> Block:
    if len(group) == 1:
        return group[0]
    name = "+".join(b.name for b in group) if len(group) <= 3 else f"{group[0].name}+{len(group) - 1}"
    tile = shapely.union_all([b.area_xy for b in group])
    planned = shapely.union_all([b.plan_xy for b in group])
    u = (min(b.u_m[0] for b in group), max(b.u_m[1] for b in group))
    v = (min(b.v_m[0] for b in group), max(b.v_m[1] for b in group))
    over = (max(b.overlap_m[0] for b in group), max(b.overlap_m[1] for b in group))
    return Block(name, tile, planned, block_seed(seed, name), u, v, over)


def seam_overlap_m(config: MissionConfig) -> float:
    """How far a block's lines continue past a seam across the transects: one map cell along
    the track (so the block's own map holds the seam's cells), the waypoint acceptance radius
    (a leg ends that far short) and ``max_sigma_m`` (the along-track error at the line's end)."""
    return config.optimizer.cell_m[0] + config.vehicle.acceptance_radius_m + config.navigation.max_sigma_m


def cut_blocks(
    area_xy: Geometry, angle_deg: float, *, strips: int, pieces: int, seed: int, overlap_m: float = 0.0
) -> list[Block]:
    """The area cut into ``strips`` of equal width across the transects and ``pieces`` of equal
    length along them (in the transect frame), named ``sSS-pPP``; empty cells are dropped. The
    tiles do not overlap; each block is planned ``overlap_m`` past its seams across the lines."""
    uv = to_track_frame(shapely.get_coordinates(area_xy), angle_deg)
    (u_lo, v_lo), (u_hi, v_hi) = uv.min(axis=0), uv.max(axis=0)
    # a little past the extent, so that no vertex of the area lies on the outer cut lines
    pad = 1e-6 * max(u_hi - u_lo, v_hi - v_lo, 1.0)
    u_edges = np.linspace(u_lo - pad, u_hi + pad, pieces + 1)
    v_edges = np.linspace(v_lo - pad, v_hi + pad, strips + 1)
    blocks = []
    for s in range(strips):
        for p in range(pieces):
            over = (overlap_m if p > 0 else 0.0, overlap_m if p < pieces - 1 else 0.0)
            u = (float(u_edges[p]), float(u_edges[p + 1]))
            v = (float(v_edges[s]), float(v_edges[s + 1]))
            blocks.extend(_block(area_xy, angle_deg, f"s{s + 1:02d}-p{p + 1:02d}", seed, u, v, over))
    return blocks


def split_block(
    block: Block, area_xy: Geometry, angle_deg: float, spacing_m: float, seed: int, overlap_m: float
) -> list[Block]:
    """Cut a block in two: across the transects while its tile is two spacings wide, else along
    them (the new seam gets the overlap on both sides). The halves are cut from the block's own
    tile and planned over its own polygon (found by an audit: cut from the whole area ``area_xy``
    within the block's rectangle, a piece of a concave area or a joined group took the ground of
    its neighbours in that rectangle, flown twice); ``area_xy`` is kept for the callers."""
    (u0, u1), (v0, v1) = block.u_m, block.v_m
    tv = to_track_frame(shapely.get_coordinates(block.area_xy), angle_deg)[:, 1]
    if float(tv.max() - tv.min()) >= 2.0 * spacing_m:
        mid = 0.5 * (max(v0, float(tv.min())) + min(v1, float(tv.max())))
        halves = [((u0, u1), (v0, mid), block.overlap_m), ((u0, u1), (mid, v1), block.overlap_m)]
    else:
        tu = to_track_frame(shapely.get_coordinates(block.area_xy), angle_deg)[:, 0]
        mid = 0.5 * (max(u0, float(tu.min())) + min(u1, float(tu.max())))
        halves = [
            ((u0, mid), (v0, v1), (block.overlap_m[0], overlap_m)),
            ((mid, u1), (v0, v1), (overlap_m, block.overlap_m[1])),
        ]
    out = []
    for tag, (u, v, over) in zip("ab", halves, strict=True):
        out.extend(_block(block.area_xy, angle_deg, f"{block.name}{tag}", seed, u, v, over, block.plan_xy))
    return out
