"""A wood's lower canopy: one leaf surface draped under the crowns of a woodlot's trees, so that the gaps between
the crowns show leaves in sun and skylight, as a wood in leaf does from the air, instead of the dark forest floor.

The crowns of scenegen.worlds.trees are clumps of leaf clusters; a wood of them seen from above is a heap of round
clumps with black gaps between, where a real wood is one continuous canopy of many small crowns and a lower storey
of leaves under them. The fill stands in for that lower storey: under each tree a shallow dome at about two thirds
of its crown's height (the crowns' upper halves still rise out of it as the canopy's bumps), the domes of
neighbours merge into one surface, and where no tree stands (the edge of the wood, a road, a clearing) it falls
to the ground over a few metres, the wall of leaves a forest edge shows. No random numbers: the fill follows from
the trees alone, so a world with it keeps every draw of the world without it.
"""

from __future__ import annotations

import numpy as np

from scenegen.worlds.assembly import Assembler
from scenegen.worlds.layout import outside
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.parts import Part, faceted
from scenegen.worlds.terrain import Terrain
from scenegen.worlds.trees import SPECIES
from scenegen.worlds.vegetation import FOLIAGE_VARIANTS

CELL_M = 1.5           # grid spacing of the fill (a crown is 6-20 m across)
SKIRT_M = 3.0          # beyond the last crown the fill falls to the ground over this distance
DOME_FALL = 0.35       # the dome falls this share of the crown's depth from its middle to the crown's rim
MIN_LIFT_M = 0.05      # cells whose corners are all this close to the ground are left out (the floor shows)
# how far up its crown (0 = the crown's base, 1 = the top) the fill stands under a tree of each form: conifers
# narrow upwards, so their fill stays lower to leave the cones standing clear of it
FILL_LEVEL = {"broadleaf": 0.6, "columnar": 0.5, "conifer": 0.4, "pine": 0.45}
TREES_PER_PASS = 1024  # _lift_over_ground's batch: bounds its temporaries to ~TREES_PER_PASS x 400 cells


def _expected_crowns(kinds: np.ndarray, age: np.ndarray):
    """Per tree: (fill level above the ground, crown radius, the dome's fall), from the species' mean size
    (build_trees draws each tree's own size; the fill needs only where the crowns are, not their exact tops)."""
    names, index = np.unique(kinds, return_inverse=True)        # a few species for thousands of trees
    species = [SPECIES[k] for k in names]
    height = np.array([np.mean(s.height_m) for s in species])[index] * age
    radius = 0.5 * height * np.array([np.mean(s.crown_width) for s in species])[index]
    base = height * np.array([s.crown_base for s in species])[index]
    level = np.array([FILL_LEVEL[s.form] for s in species])[index]
    depth = height - base
    return base + level * depth, radius, DOME_FALL * depth


def canopy_fill(terrain: Terrain, rect, xy: np.ndarray, kinds, age: np.ndarray, tile_m: float,
                blocked=None) -> Part:
    """The lower canopy of the wood filling ``rect`` (x0, y0, x1, y1) under its trees at xy (N, 2) of species
    ``kinds`` and ages ``age`` (bushes take no part), falling to the ground at the wood's edge and over ``blocked``
    (a shapely geometry: roads, yards). Blend weights rise with the fill's height (its tops lean to the lighter
    partner, as crowns do). An empty Part where no tree stands."""
    kinds = np.asarray(kinds)
    trees = np.array([SPECIES[k].form != "bush" for k in kinds], dtype=bool)
    xy, kinds, age = np.asarray(xy, dtype=np.float64).reshape(-1, 2)[trees], kinds[trees], np.asarray(age)[trees]
    if len(xy) == 0:
        return Part.empty()
    x0, y0, x1, y1 = rect
    xs = np.linspace(x0, x1, max(int(round((x1 - x0) / CELL_M)), 1) + 1)
    ys = np.linspace(y0, y1, max(int(round((y1 - y0) / CELL_M)), 1) + 1)
    gx, gy = np.meshgrid(xs, ys)                                   # (rows, cols): rows along y
    ground = terrain.height_at(np.stack([gx, gy], axis=-1))
    lift = _lift_over_ground(xy, kinds, age, xs, ys, gx.shape)
    lift[[0, -1], :] = 0.0                                          # the wood's edge: down to the ground
    lift[:, [0, -1]] = 0.0
    flat = np.stack([gx.ravel(), gy.ravel()], axis=1)
    lift.ravel()[~outside(blocked, flat)] = 0.0
    z = ground + lift
    return _surface(gx, gy, z, lift, tile_m)


def _lift_over_ground(xy, kinds, age, xs, ys, shape) -> np.ndarray:
    """(rows, cols) height of the fill above the ground: the highest dome or skirt of any tree over each vertex.

    Written by hand: a union of per-tree height profiles on a grid (a 2-D max-splat) is not a mesh or image
    operation any of the project's libraries offers; the windows of many trees are visited in one pass."""
    level, radius, fall = _expected_crowns(kinds, age)
    lift = np.zeros(shape)
    reach = int(np.ceil((radius.max() + SKIRT_M) / CELL_M))
    dr, dc = (a.ravel() for a in np.mgrid[-reach:reach + 1, -reach:reach + 1])
    col0 = np.rint((xy[:, 0] - xs[0]) / CELL_M).astype(np.int64)
    row0 = np.rint((xy[:, 1] - ys[0]) / CELL_M).astype(np.int64)
    # every tree's whole window at once, TREES_PER_PASS trees at a time (the window of a large crown is ~400 cells);
    # cells are selected by index (np.take), several times faster than boolean masks and fancy indexing here, and
    # raised through flat indices (a 1-D maximum.at takes numpy's fast loop)
    tree_x, tree_y = xy[:, 0].copy(), xy[:, 1].copy()
    for t in range(0, len(xy), TREES_PER_PASS):
        tree = slice(t, t + TREES_PER_PASS)
        r, c = (row0[tree, None] + dr[None]).ravel(), (col0[tree, None] + dc[None]).ravel()
        inside = np.flatnonzero((r >= 0) & (r < shape[0]) & (c >= 0) & (c < shape[1]))
        which = t + inside // len(dr)
        r, c = r.take(inside), c.take(inside)
        d = np.hypot(xs.take(c) - tree_x.take(which), ys.take(r) - tree_y.take(which))
        # the window is the largest crown's: the cells beyond a tree's own skirt would raise nothing (h = 0)
        near = np.flatnonzero(d <= radius.take(which) + SKIRT_M)
        d, which, r, c = d.take(near), which.take(near), r.take(near), c.take(near)
        rad = radius.take(which)
        rim = level.take(which) - fall.take(which)
        dome = level.take(which) - fall.take(which) * (d / rad) ** 2
        skirt = rim * (1.0 - (d - rad) / SKIRT_M)
        np.maximum.at(lift.reshape(-1), r * shape[1] + c, np.where(d <= rad, dome, skirt))
    return lift


def _surface(gx, gy, z, lift, tile_m: float) -> Part:
    """The grid's quads (two triangles each, wound upwards) with any corner above the ground, as one Part.

    Each triangle has its own three vertices with UVs projected onto its own plane (parts.faceted: near-level parts
    keep the ground's planar (x, y) / tile, the slopes and walls of a wood's edge get the texture at its true size
    instead of stretched down the slope); shading normals come from the height field, so it still shades smoothly."""
    rows, cols = gx.shape
    idx = np.arange(rows * cols).reshape(rows, cols)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]
    raised = lift > MIN_LIFT_M
    keep = (raised[:-1, :-1] | raised[:-1, 1:] | raised[1:, 1:] | raised[1:, :-1]).ravel()
    quads = np.stack([a.ravel(), b.ravel(), c.ravel(), d.ravel()], axis=1)[keep]
    if len(quads) == 0:
        return Part.empty()
    grid = np.stack([gx.ravel(), gy.ravel(), z.ravel()], axis=1)
    faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    dz_dy, dz_dx = np.gradient(z, CELL_M)
    shading = np.stack([-dz_dx.ravel(), -dz_dy.ravel(), np.ones(z.size)], axis=1)
    shading /= np.linalg.norm(shading, axis=1, keepdims=True)
    weights = 0.15 + 0.6 * lift.ravel() / max(float(lift.max()), 1e-6)
    return faceted(grid, faces, tile_m, weights=weights[None], normals=shading[None])


def add_canopy_fills(asm: Assembler, lib: MaterialLibrary, terrain: Terrain, woods: list, xy: np.ndarray,
                     kinds: np.ndarray, age: np.ndarray, blocked) -> None:
    """A lower canopy under the trees standing in each wood, of needles where conifers
    are most of them, else of leaves; the foliage variants exist already (add_trees made them): no draw."""
    for k, rect in enumerate(woods):
        x0, y0, x1, y1 = rect
        inside = (xy[:, 0] > x0 + 0.5) & (xy[:, 0] < x1 - 0.5) & (xy[:, 1] > y0 + 0.5) & (xy[:, 1] < y1 - 0.5)
        conifers = np.isin(kinds[inside], ("conifer", "pine")).mean() > 0.5 if inside.any() else False
        material = lib.variants("needles" if conifers else "leaves", FOLIAGE_VARIANTS)[k % FOLIAGE_VARIANTS]
        fill = canopy_fill(terrain, rect, xy[inside], kinds[inside], age[inside], lib.get(material).tile_m, blocked)
        if len(fill):
            asm.add("tree", material, fill, name=f"canopy_{k:03d}")
