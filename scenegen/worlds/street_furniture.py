"""Town furniture: kerbs along every block, traffic lights at the big crossings, bus shelters and bins on the
sidewalks, benches and bins along park paths, bollards and benches around a square."""

from __future__ import annotations

import numpy as np

from scenegen.worlds.assembly import Assembler
from scenegen.worlds.infrastructure import benches, bins_and_bollards, bus_shelters, traffic_lights
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.parts import Part
from scenegen.worlds.shapes import beams, polyline_frames
from scenegen.worlds.terrain import Terrain

KERB_WIDTH_M = 0.2
KERB_HEIGHT_M = 0.14


def kerbs(terrain: Terrain, blocks: list[tuple[float, float, float, float]], tile_m: float) -> Part:
    """Kerb stones along the outline of every block (the sidewalk's edge), following the terrain: a beam
    between every two terrain vertices (the block edges lie on the terrain grid, so they follow it exactly)."""
    a, b = [], []
    for x0, y0, x1, y1 in blocks:
        ring = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]], dtype=np.float64)
        pts, _, _ = polyline_frames(ring, terrain.spacing)
        a.append(pts[:-1])
        b.append(pts[1:])
    if not a:
        return Part.empty()
    a, b = np.concatenate(a), np.concatenate(b)
    za, zb = terrain.height_at(a) - 0.1, terrain.height_at(b) - 0.1
    return beams(np.c_[a, za], np.c_[b, zb], KERB_WIDTH_M, KERB_HEIGHT_M + 0.1, tile_m)


def street_furniture(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain,
                     streets: list, segments: list[tuple[np.ndarray, float]]) -> None:
    """Traffic lights at the corners where two wide streets cross; bus shelters and bins along the
    sidewalks of the street segments ((2, 2) centre line, width)."""
    lights = []
    wide_x = [s for s in streets if s.axis == 0 and s.width >= 16]
    wide_y = [s for s in streets if s.axis == 1 and s.width >= 16]
    for sx in wide_x:
        for sy in wide_y:
            if rng.random() < 0.6:
                for cx in (sx.lo - 1.0, sx.hi + 1.0):
                    for cy in (sy.lo - 1.0, sy.hi + 1.0):
                        lights.append((cx, cy))
    metal = lib.pick("dark_metal", rng, 1)
    if lights:
        xy = np.array(lights)
        asm.add("street_furniture", metal, traffic_lights(terrain, xy, rng.uniform(0, 2 * np.pi, len(xy)), lib.get(metal).tile_m))
    shelters, shelter_yaw, bins = [], [], []
    for seg, width in segments:
        d = seg[1] - seg[0]
        length = float(np.linalg.norm(d))
        if length < 30:
            continue
        d = d / length
        left = np.array([-d[1], d[0]])
        for side in (-1.0, 1.0):
            if width >= 16 and length > 80 and rng.random() < 0.3:
                s = rng.uniform(20.0, length - 20.0)
                shelters.append(seg[0] + s * d + side * (width / 2 + 2.6) * left)
                shelter_yaw.append(np.arctan2(d[1], d[0]) + (np.pi if side > 0 else 0.0))
            s = np.arange(rng.uniform(10, 25), length - 10, rng.uniform(35, 55))
            bins.append(seg[0] + s[:, None] * d + side * (width / 2 + 1.4) * left)
    if shelters:
        frame, glass = lib.pick("metal", rng, 1), lib.pick("car_glass", rng, 1)
        frames, panes = bus_shelters(terrain, np.array(shelters), np.array(shelter_yaw), lib.get(frame).tile_m,
                                     lib.get(glass).tile_m)
        asm.add("street_furniture", frame, frames)
        asm.add("street_furniture", glass, panes)
    if bins:
        green = lib.pick("bin_green", rng, 2)
        asm.add("street_furniture", green, bins_and_bollards(terrain, np.concatenate(bins), np.zeros((0, 2)),
                                                             lib.get(green).tile_m))


def park_furniture(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain,
                   paths: list[np.ndarray]) -> None:
    """Benches facing the paths every 15-30 m, with a bin beside some."""
    xy, yaw, bins = [], [], []
    for p in paths:
        pts, left, s = polyline_frames(p, rng.uniform(15.0, 30.0))
        for k in range(1, len(pts) - 1):
            side = 1.0 if k % 2 else -1.0
            d = np.array([left[k, 1], -left[k, 0]])
            xy.append(pts[k] + side * 2.6 * left[k])
            yaw.append(np.arctan2(d[1], d[0]) + (np.pi if side > 0 else 0.0))
            if rng.random() < 0.4:
                bins.append(pts[k] + side * 2.6 * left[k] + 1.5 * d)
    wood, green = lib.pick("wood", rng, 2), lib.pick("bin_green", rng, 2)
    if xy:
        asm.add("street_furniture", wood, benches(terrain, np.array(xy), np.array(yaw), lib.get(wood).tile_m))
    if bins:
        asm.add("street_furniture", green, bins_and_bollards(terrain, np.array(bins), np.zeros((0, 2)), lib.get(green).tile_m))


def square_furniture(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain,
                     centre: np.ndarray, radius: float, inner) -> None:
    """Benches around the fountain and bollards along the square's edge."""
    n = int(rng.integers(4, 9))
    angle = np.arange(n) * 2 * np.pi / n + rng.uniform(0, np.pi)
    xy = centre + (radius + 3.0) * np.c_[np.cos(angle), np.sin(angle)]
    wood = lib.pick("wood", rng, 2)
    asm.add("street_furniture", wood, benches(terrain, xy, angle + np.pi / 2, lib.get(wood).tile_m))
    x0, y0, x1, y1 = inner
    ring = np.array([[x0 + 1, y0 + 1], [x1 - 1, y0 + 1], [x1 - 1, y1 - 1], [x0 + 1, y1 - 1], [x0 + 1, y0 + 1]])
    posts, _, _ = polyline_frames(ring, rng.uniform(2.5, 4.0))
    metal = lib.pick("dark_metal", rng, 1)
    asm.add("street_furniture", metal, bins_and_bollards(terrain, np.zeros((0, 2)), posts[:-1], lib.get(metal).tile_m))

