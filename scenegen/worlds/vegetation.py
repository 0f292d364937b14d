"""Placing vegetation: trees of the species in scenegen.worlds.trees at any age, bushes, hedgerows with gaps.

Everything of one species and foliage variant merges into one object (few objects: fast engine sync).
"""

from __future__ import annotations

import itertools

import numpy as np

from scenegen.worlds.assembly import Assembler
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.shapes import lumpy_spheres, polyline_frames
from scenegen.worlds.terrain import Terrain
from scenegen.worlds.trees import SPECIES, build_trees

FOLIAGE_VARIANTS = 3


def add_trees(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain,
              xy: np.ndarray, kinds: list[str], age: np.ndarray | None = None, detail: np.ndarray | None = None,
              crown_shading: float = 0.0) -> None:
    """Trees at xy (N, 2) of the given species (N names of SPECIES); age (N,) scales each tree (1 = full
    grown); detail (N,) is each tree's level of detail (1 = full, smaller = fewer leaf clusters); crown_shading
    as in scenegen.worlds.trees.build_trees."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if len(xy) == 0:
        return
    kinds = np.asarray(kinds)
    unknown = set(kinds.tolist()) - set(SPECIES)
    if unknown:
        raise ValueError(f"unknown tree species {sorted(unknown)}; known: {sorted(SPECIES)}")
    age = np.ones(len(xy)) if age is None else np.asarray(age, dtype=np.float64)
    detail = np.ones(len(xy)) if detail is None else np.asarray(detail, dtype=np.float64)
    ground = terrain.height_at(xy)
    variant = rng.integers(0, FOLIAGE_VARIANTS, len(xy))
    for name, species in SPECIES.items():
        foliage = lib.variants(species.foliage, FOLIAGE_VARIANTS)
        bark = lib.variants(species.bark, 1)[0]
        for m, level in itertools.product(range(FOLIAGE_VARIANTS), np.unique(detail)):
            sel = np.nonzero((kinds == name) & (variant == m) & (detail == level))[0]
            if len(sel) == 0:
                continue
            crowns, wood = build_trees(rng, species, xy[sel], ground[sel], age[sel], lib.get(foliage[m]).tile_m,
                                       lib.get(bark).tile_m, float(level), crown_shading)
            asm.add("tree", foliage[m], crowns, name=f"trees_{name}_{foliage[m]}")
            asm.add("tree", bark, wood, name=f"trees_{name}_trunks")


def add_hedge(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain,
              path: np.ndarray, width: float, height: float, gap_share: float = 0.12) -> np.ndarray:
    """A hedgerow along a 2-D polyline: overlapping lumpy bushes every ~0.8 width, varying in height and
    width, broken by gaps (about gap_share of its length, 2-8 m each). Returns the points (K, 2) along
    it where hedgerow trees may stand."""
    pts, left, s = polyline_frames(path, max(0.8 * width, 0.5))
    if len(pts) < 2:
        return np.zeros((0, 2))
    keep = np.ones(len(pts), dtype=bool)
    pos = rng.uniform(5.0, 25.0)
    while pos < s[-1]:
        if rng.random() < gap_share * 3:
            gap = rng.uniform(2.0, 8.0)
            keep &= ~((s >= pos) & (s < pos + gap))
            pos += gap
        pos += rng.uniform(8.0, 30.0)
    n = int(keep.sum())
    if n == 0:
        return np.zeros((0, 2))
    wobble = rng.normal(0.0, 0.12 * width, n)
    xy = pts[keep] + wobble[:, None] * left[keep]
    swell = 1.0 + 0.25 * np.sin(s[keep] / rng.uniform(6.0, 14.0) + rng.uniform(0, 6)) + rng.uniform(-0.12, 0.12, n)
    h = height * swell
    g = terrain.height_at(xy)
    radii = np.c_[0.5 * width * swell, 0.5 * width * swell, 0.55 * h]
    material = lib.pick("hedge", rng)
    part = lumpy_spheres(rng, np.c_[xy, g + 0.45 * h], radii, lib.get(material).tile_m, level=0, roughness=0.2,
                         flatten=1.0, weights=rng.random((n, 1)) * 0.6)
    asm.add("hedge", material, part)
    return xy
