"""One town building on its lot: storeys from the façade material, a pitched roof with chimneys, dormers,
gutters and panels, or a flat roof with a parapet, gravel, plant and panel rows; façades with depth
(pilasters and floor bands, or mullions on glass), balconies on housing, shop fronts on the street side."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon

from scenegen.worlds.assembly import Assembler
from scenegen.worlds.building_details import (RoofFrame, balconies, chimneys, dormers, facade_relief, gutters,
                                              panel_rows, parapet, roof_panels, shop_fronts)
from scenegen.worlds.buildings import flat_building, pitched_building
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.shapes import boxes
from scenegen.worlds.terrain import Terrain


def add_urban_building(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, roof_rng: np.random.Generator,
                       detail_rng: np.random.Generator, terrain: Terrain, poly: Polygon, shape: str, lot_kind: str,
                       storeys: int, facades: list[str], glass: list[str]) -> float:
    """Build one building; returns the height of its top above the ground."""
    glazed = storeys >= 10 and rng.random() < 0.6
    wall_mat = glass[int(rng.integers(len(glass)))] if glazed else facades[int(rng.integers(len(facades)))]
    wall = lib.get(wall_mat)
    rows = int(wall.params.get("rows", 4))
    storey_h = wall.tile_m / rows
    height = storeys * storey_h
    x0, y0, x1, y1 = poly.bounds
    rd = detail_rng
    if shape == "rect" and storeys <= 5 and roof_rng.random() < 0.45:
        length, width = max(x1 - x0, y1 - y0), min(x1 - x0, y1 - y0)
        yaw = 0.0 if (x1 - x0) >= (y1 - y0) else np.pi / 2
        roof_mat = lib.pick(str(roof_rng.choice(["roof_tiles", "roof_slate", "roof_shingles"])), roof_rng)
        rise = np.tan(np.radians(roof_rng.uniform(25, 40))) * width / 2
        kind = str(roof_rng.choice(["gable", "hip"]))
        centre = ((x0 + x1) / 2, (y0 + y1) / 2)
        parts = pitched_building(terrain, centre, yaw, length, width, height, kind, rise, 0.3, wall.tile_m,
                                 lib.get(roof_mat).tile_m)
        asm.add("building", wall_mat, parts.walls)
        asm.add("roof", roof_mat, parts.roof)
        frame = RoofFrame(centre, yaw, length / 2, width / 2, parts.ground_z + height, rise, 0.3, kind)
        metal, brick = lib.pick("metal", rd, 1), lib.pick("brick", rd, 2)
        asm.add("gutter", metal, gutters(frame, lib.get(metal).tile_m))
        asm.add("chimney", brick, chimneys(rd, frame, int(rd.integers(1, 4)), lib.get(brick).tile_m))
        if rd.random() < 0.4:
            d_walls, d_roofs = dormers(rd, frame, int(rd.integers(1, 4)), wall.tile_m, lib.get(roof_mat).tile_m)
            asm.add("dormer", wall_mat, d_walls)
            asm.add("dormer", roof_mat, d_roofs)
        if rd.random() < 0.25:
            solar = lib.pick("solar", rd, 1)
            asm.add("solar_panel", solar, roof_panels(rd, frame, lib.get(solar).tile_m))
        _facade(asm, lib, rd, poly, parts.ground_z, parts.ground_z + height, wall_mat, glazed, lot_kind, storeys)
        return parts.top_z - parts.ground_z
    roof_mat = lib.pick(str(roof_rng.choice(["flat_roof", "roof_gravel"])), roof_rng)
    parts = flat_building(terrain, poly, height, wall.tile_m, lib.get(roof_mat).tile_m)
    asm.add("building", wall_mat, parts.walls)
    roof = parts.roof
    roof = roof.with_weights(np.clip(rd.random() * 0.6 + 0.4 * rd.random(len(roof.vertices)), 0.0, 1.0))   # stains
    asm.add("roof", roof_mat, roof)
    concrete = lib.pick("concrete", rd, 2)
    if rd.random() < 0.7:
        asm.add("parapet", concrete, parapet(poly, parts.top_z, rd.uniform(0.5, 1.1), 0.3, lib.get(concrete).tile_m))
    _roof_plant(asm, lib, roof_rng, poly, parts.top_z, storeys, concrete)
    if rd.random() < 0.25:
        solar = lib.pick("solar", rd, 1)
        asm.add("solar_panel", solar, panel_rows(rd, poly, parts.top_z, lib.get(solar).tile_m))
    _facade(asm, lib, rd, poly, parts.ground_z, parts.top_z, wall_mat, glazed, lot_kind, storeys)
    return parts.top_z - parts.ground_z


def _facade(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, poly: Polygon, ground_z: float,
            top_z: float, wall_mat: str, glazed: bool, lot_kind: str, storeys: int) -> None:
    """Depth on the walls: relief (pilasters and bands, or thin mullions on glass), balconies, shop fronts."""
    wall = lib.get(wall_mat)
    cols, rows = int(wall.params.get("cols", 4)), int(wall.params.get("rows", 4))
    # one kind of relief a building: pilasters (or mullions on glass) or floor bands; both at once make a
    # grid of small sunlit and shaded facets that 4 samples a pixel cannot resolve (BENCHMARKS.md)
    style = "pilasters" if glazed else str(rng.choice(["bands", "bands", "pilasters", "none"]))
    if style == "none":
        relief = None
    elif glazed:
        relief = facade_relief(poly, ground_z, top_z, wall.tile_m, cols, rows, 0.97, 0.12, bands=False)
    else:
        relief = facade_relief(poly, ground_z, top_z, wall.tile_m, cols, rows, wall.params.get("width", 0.5),
                               rng.uniform(0.15, 0.3), pilasters=style == "pilasters", bands=style == "bands")
    if relief is not None:
        asm.add("facade", lib.plain(wall_mat), relief)
    if not glazed and storeys >= 3 and storeys <= 12 and rng.random() < 0.35:
        concrete, railing = lib.pick("concrete", rng, 2), lib.pick(str(rng.choice(["metal", "dark_metal"])), rng, 1)
        slabs, rails = balconies(rng, poly, ground_z, wall.tile_m, cols, rows, storeys, rng.uniform(0.2, 0.6),
                                 lib.get(concrete).tile_m, lib.get(railing).tile_m)
        asm.add("balcony", concrete, slabs)
        asm.add("balcony", railing, rails)
    if lot_kind == "row" and rng.random() < 0.6:
        front, awning = lib.pick("shopfront", rng, 3), lib.pick("awning", rng, 3)
        fronts, awnings = shop_fronts(rng, poly, ground_z, wall.tile_m / rows, lib.get(front).tile_m, lib.get(awning).tile_m)
        asm.add("shopfront", front, fronts)
        asm.add("awning", awning, awnings)


def _roof_plant(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, poly: Polygon, top_z: float,
                storeys: int, concrete: str) -> None:
    """Air-conditioning boxes and a stair tower on a flat roof, kept clear of the roof edge."""
    deck = poly.buffer(-2.0)
    if deck.is_empty:
        return
    dx0, dy0, dx1, dy1 = deck.bounds
    n = int(min(12, deck.area / 120.0)) + 1
    pts = rng.uniform([dx0, dy0], [dx1, dy1], (n * 3, 2))
    pts = pts[shapely.contains_xy(deck, pts[:, 0], pts[:, 1])][:n]
    tile = lib.get(concrete).tile_m
    if len(pts):
        size = np.c_[rng.uniform(1.0, 2.5, len(pts)), rng.uniform(1.0, 2.0, len(pts)), rng.uniform(0.8, 1.6, len(pts))]
        asm.add("roof_clutter", concrete, boxes(np.c_[pts, np.full(len(pts), top_z - 0.05)], size, 0.0, tile))
    if storeys >= 4 and len(pts):
        asm.add("roof_clutter", concrete, boxes(np.array([[pts[0, 0], pts[0, 1], top_z - 0.05]]),
                                                np.array([[4.0, 3.0, 3.0]]), 0.0, tile))
