"""Parkland, the land many real drone surveys fly over (the lewis photos; issue 17): large mown and long meadows
between continuous broadleaf woods, crossed by curving gravel paths, with avenues and big lone trees that throw
real shadows, a riding ring, a sports pitch and a small car park with cars.

build_rural makes the woods and the meadows themselves (its WOODLAND_SHARE and fields.CROP_WEIGHTS for
'parkland'); ``add_parkland`` places what stands on the meadows before the rural builder plants its trees, and
returns the ground it took, so that no tree grows on a path, in the ring or on the pitch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon, box

from scenegen.worlds.assembly import Assembler
from scenegen.worlds.ground import draped_ellipse, ellipse_offsets, wandering_path, worn_strip
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.poi import Candidate
from scenegen.worlds.props import add_cars, draped_strip, fence, straight_strips
from scenegen.worlds.shapes import polyline_frames
from scenegen.worlds.terrain import Terrain
from scenegen.worlds.woods import Trees, trees

PARK_PATH_PROFILE = np.array([1.0, 0.45, 0.05, 0.0, 0.05, 0.45, 1.0])   # gravel worn to grass at both edges
LIFT_M = 0.05
LINE_WIDTH_M = 0.12
PARK_TREES = ("oak", "oak", "beech", "maple", "maple", "birch")
BAY_WIDTH_M, BAY_DEPTH_M, AISLE_M = 2.6, 5.0, 6.0


@dataclass
class ParkFeatures:
    """What add_parkland placed besides its meshes: trees to plant, ground to keep free, points of interest."""

    trees: list[Trees] = field(default_factory=list)
    blocked: list = field(default_factory=list)
    candidates: list[Candidate] = field(default_factory=list)


def add_parkland(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain,
                 meadows: list[tuple[float, float, float, float]], blocked: list) -> ParkFeatures:
    """Paths (some lined by an avenue), a riding ring, a sports pitch, a car park and lone trees on the meadows
    (rectangles x0, y0, x1, y1), each kept clear of ``blocked`` and of each other."""
    out = ParkFeatures()
    if not meadows:
        return out
    meadows = sorted(meadows, key=lambda r: -(r[2] - r[0]) * (r[3] - r[1]))
    for _ in range(int(rng.integers(2, 5))):
        _path(asm, lib, rng, terrain, meadows[int(rng.integers(len(meadows)))], out)
    taken = blocked + out.blocked
    for chance, place in ((0.55, _riding_ring), (0.35, _sports_pitch), (0.5, _car_park)):
        if rng.random() < chance:
            spot = place(asm, lib, rng, terrain, meadows, shapely.unary_union(taken))
            if spot is not None:
                taken.append(spot.buffer(3.0))
                out.blocked.append(spot.buffer(3.0))
                out.candidates.append(Candidate("landmark", tuple(np.asarray(spot.centroid.coords[0])), place.__name__[1:]))
    out.trees.append(_lone_trees(rng, meadows))
    return out


def _path(asm, lib, rng, terrain, rect, out: ParkFeatures) -> None:
    path = wandering_path(rng, rect, 3.0, bends=int(rng.integers(2, 5)))
    width = float(rng.uniform(1.8, 3.2))
    gravel = lib.pick("gravel", rng, 2)
    asm.add("path", gravel, worn_strip(terrain, rng, path, width, LIFT_M, lib.get(gravel).tile_m, PARK_PATH_PROFILE,
                                       ragged_m=0.15))
    out.blocked.append(LineString(path).buffer(width / 2 + 1.5))
    if rng.random() < 0.35:
        out.trees.append(avenue(rng, path, width / 2 + rng.uniform(3.5, 6.0)))


def avenue(rng: np.random.Generator, path: np.ndarray, offset_m: float) -> Trees:
    """Two rows of trees of one species, ``offset_m`` either side of a path, every 8-12 m, a few missing."""
    pts, left, _ = polyline_frames(path, float(rng.uniform(8.0, 12.0)))
    xy = np.concatenate([pts + offset_m * left, pts - offset_m * left])
    xy = xy[rng.random(len(xy)) > 0.1]
    return trees(xy, np.full(len(xy), str(rng.choice(["oak", "maple", "beech", "poplar"]))), rng.uniform(0.7, 1.0, len(xy)))


def _fit(rng: np.random.Generator, meadows, size: tuple[float, float], taken, margin: float = 6.0):
    """A centre and an angle (0 or 90 deg, the long side along the meadow's) for a size (long, short) footprint
    inside one of the meadows, clear of ``taken``; None if twenty tries find none."""
    for _ in range(20):
        x0, y0, x1, y1 = meadows[int(rng.integers(min(len(meadows), 3)))]
        along_x = (x1 - x0) >= (y1 - y0)
        half = np.array(size if along_x else size[::-1]) / 2 + margin
        if x1 - x0 < 2 * half[0] or y1 - y0 < 2 * half[1]:
            continue
        centre = rng.uniform([x0 + half[0], y0 + half[1]], [x1 - half[0], y1 - half[1]])
        angle = 0.0 if along_x else np.pi / 2
        if not box(*(centre - half + margin), *(centre + half - margin)).intersects(taken):
            return centre, angle
    return None


def _riding_ring(asm, lib, rng, terrain, meadows, taken) -> Polygon | None:
    """An oval of sand with a white post-and-rail fence around it."""
    a = float(rng.uniform(16.0, 30.0))
    radii = (a, a * float(rng.uniform(0.45, 0.7)))
    fit = _fit(rng, meadows, (2 * radii[0] + 2, 2 * radii[1] + 2), taken)
    if fit is None:
        return None
    centre, angle = fit
    sand = lib.pick("sand", rng, 2)
    asm.add("ground", sand, draped_ellipse(terrain, centre, radii, angle, LIFT_M, lib.get(sand).tile_m))
    rail = np.asarray(centre) + ellipse_offsets((radii[0] + 0.6, radii[1] + 0.6), angle, 64)
    paint = lib.pick("marking", rng, 1)
    asm.add("fence", paint, fence(terrain, np.vstack([rail, rail[:1]]), 2.5, 1.3, lib.get(paint).tile_m))
    return Polygon(rail)


def _local(centre, angle: float, pts: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.asarray(centre) + np.asarray(pts) @ np.array([[c, s], [-s, c]])


def _sports_pitch(asm, lib, rng, terrain, meadows, taken) -> Polygon | None:
    """A mown pitch with its white lines: touch and goal lines, halfway line, centre circle, penalty areas."""
    length = float(rng.uniform(70.0, 100.0))
    width = length * float(rng.uniform(0.6, 0.7))
    fit = _fit(rng, meadows, (length, width), taken)
    if fit is None:
        return None
    centre, angle = fit
    lawn = lib.pick("lawn", rng, 2)
    ends = _local(centre, angle, [[-length / 2, 0.0], [length / 2, 0.0]])
    asm.add("ground", lawn, draped_strip(terrain, ends, width, LIFT_M - 0.02, lib.get(lawn).tile_m))
    hx, hy = length / 2, width / 2
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    a, b = [corners, [[0.0, -hy]]], [np.roll(corners, -1, axis=0), [[0.0, hy]]]
    for sign in (-1.0, 1.0):                                   # the penalty areas, 16.5 m deep, 40.3 m wide
        box_pts = np.array([[sign * hx, -20.15], [sign * (hx - 16.5), -20.15], [sign * (hx - 16.5), 20.15],
                            [sign * hx, 20.15]])
        a.append(box_pts[:-1])
        b.append(box_pts[1:])
    t = np.arange(25) * 2 * np.pi / 24
    circle = 9.15 * np.stack([np.cos(t), np.sin(t)], -1)
    a.append(circle[:-1])
    b.append(circle[1:])
    paint = lib.pick("marking", rng, 1)
    asm.add("marking", paint, straight_strips(terrain, _local(centre, angle, np.concatenate(a)),
                                              _local(centre, angle, np.concatenate(b)), LINE_WIDTH_M, LIFT_M,
                                              lib.get(paint).tile_m))
    return Polygon(_local(centre, angle, corners))


def _car_park(asm, lib, rng, terrain, meadows, taken) -> Polygon | None:
    """Asphalt with two rows of marked bays either side of an aisle, most of them taken by cars."""
    bays = int(rng.integers(6, 15))
    length, depth = bays * BAY_WIDTH_M, 2 * BAY_DEPTH_M + AISLE_M
    fit = _fit(rng, meadows, (length, depth), taken, margin=4.0)
    if fit is None:
        return None
    centre, angle = fit
    asphalt = lib.pick("asphalt", rng, 1)
    ends = _local(centre, angle, [[-length / 2, 0.0], [length / 2, 0.0]])
    asm.add("road", asphalt, draped_strip(terrain, ends, depth, LIFT_M, lib.get(asphalt).tile_m))
    x = -length / 2 + BAY_WIDTH_M * np.arange(bays + 1)
    a, b, cars, yaws = [], [], [], []
    for sign in (-1.0, 1.0):                      # bay lines from the aisle to the outer edge, cars nose in
        a.append(np.c_[x, np.full(bays + 1, sign * AISLE_M / 2)])
        b.append(np.c_[x, np.full(bays + 1, sign * depth / 2)])
        parked = rng.random(bays) < rng.uniform(0.4, 0.9)
        cars.append(np.c_[x[:-1] + BAY_WIDTH_M / 2, np.full(bays, sign * (AISLE_M / 2 + BAY_DEPTH_M / 2))][parked])
        yaws.append(np.full(int(parked.sum()), angle + sign * np.pi / 2))
    paint = lib.pick("marking", rng, 1)
    asm.add("marking", paint, straight_strips(terrain, _local(centre, angle, np.concatenate(a)),
                                              _local(centre, angle, np.concatenate(b)), LINE_WIDTH_M, LIFT_M + 0.01,
                                              lib.get(paint).tile_m))
    xy, yaw = _local(centre, angle, np.concatenate(cars)), np.concatenate(yaws) + rng.normal(0, 0.03, sum(map(len, yaws)))
    add_cars(asm, lib, rng, terrain, xy, yaw)
    return Polygon(_local(centre, angle, [[-length / 2, -depth / 2], [length / 2, -depth / 2], [length / 2, depth / 2],
                                          [-length / 2, depth / 2]]))


def _lone_trees(rng: np.random.Generator, meadows) -> Trees:
    """Big free-standing trees scattered over the meadows, more on the larger ones."""
    rects = np.asarray(meadows, dtype=np.float64)
    area = (rects[:, 2] - rects[:, 0]) * (rects[:, 3] - rects[:, 1])
    n = int(rng.integers(20, 60))
    pick = rects[rng.choice(len(rects), n, p=area / area.sum())]
    xy = rng.uniform(pick[:, :2] + 4.0, pick[:, 2:] - 4.0)
    return trees(xy, rng.choice(PARK_TREES, n), rng.uniform(0.8, 1.3, n))
