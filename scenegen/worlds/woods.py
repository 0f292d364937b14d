"""Where trees stand in the countryside: woodlots (broadleaf, conifer plantation or mixed, with a bushy edge),
field-edge features (hedgerows with trees, tree lines with gaps, fences, stone walls), copses, lone trees.

The placement functions return (points (N, 2), species (N,), age (N,), detail (N,)) so a world adds all
its trees in one call (one object per species and foliage variant). Trees inside a wood, seen only from
above through the canopy, get half the detail (fewer, larger leaf clusters).
"""

from __future__ import annotations

import numpy as np
from shapely.geometry import LineString

from scenegen.worlds.assembly import Assembler
from scenegen.worlds.infrastructure import stone_wall, wire_fence
from scenegen.worlds.layout import jittered_grid
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.props import fence
from scenegen.worlds.shapes import polyline_frames
from scenegen.worlds.terrain import Terrain
from scenegen.worlds.vegetation import add_hedge

Trees = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
INTERIOR_DETAIL = 0.5
INTERIOR_DEPTH_M = 8.0
BROADLEAF = ("oak", "beech", "maple", "birch")
EDGE_KINDS = ("hedge", "tree_line", "fence", "wire_fence", "stone_wall", "none")
EDGE_WEIGHTS = np.array([0.32, 0.22, 0.12, 0.12, 0.07, 0.15])
WOODLOT_STYLES = (0.55, 0.2, 0.25)          # broadleaf, conifer plantation, mixed
PARK_WOODLOT_STYLES = (0.85, 0.0, 0.15)     # a park's woods: deciduous, never planted in rows
FOREST_WOODLOT_STYLES = (0.75, 0.05, 0.2)   # a forest: mostly broadleaf, a plantation now and then
PARK_EDGE_WEIGHTS = np.array([0.1, 0.3, 0.1, 0.05, 0.0, 0.45])   # a park's meadows: open, or lined by trees
CLOSED_SPACING = 0.72            # a closed canopy's trees stand this much closer than a woodlot's (crowns touch)
CLOSED_INTERIOR_DETAIL = 0.35    # and, inside it, only their tops are seen: fewer leaf clusters still
CLOSED_AGE = (0.75, 1.15)        # old trees (a woodlot's: 0.6-1.1)
CLOSED_KEPT = 0.98               # few gaps (a woodlot keeps 93 % of its grid)


def no_trees() -> Trees:
    return np.zeros((0, 2)), np.zeros(0, dtype="<U8"), np.zeros(0), np.zeros(0)


def trees(xy, species, age) -> Trees:
    """Full-detail trees."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return xy, np.asarray(species), np.asarray(age, dtype=np.float64), np.ones(len(xy))


def join(groups: list[Trees]) -> Trees:
    groups = [g for g in groups if len(g[0])] or [no_trees()]
    return tuple(np.concatenate([g[k] for g in groups]) for k in range(4))


def woodlot(rng: np.random.Generator, rect, style_weights=WOODLOT_STYLES, closed: bool = False) -> Trees:
    """A stand filling a rectangle: broadleaf (mixed species), a conifer plantation (in rows) or mixed (as
    often as ``style_weights`` says), with bushes and young trees along its edge. ``closed``: old trees whose
    crowns touch (one continuous canopy, as in the forests of real surveys) instead of a managed woodlot's."""
    x0, y0, x1, y1 = rect
    style = rng.choice(["broadleaf", "plantation", "mixed"], p=list(style_weights))
    if style == "plantation":
        spacing = rng.uniform(5.0, 6.5)
        pts = jittered_grid(rng, rect, spacing, jitter=0.12)
        species = np.where(rng.random(len(pts)) < 0.7, "conifer", "pine")
        age = np.full(len(pts), rng.uniform(0.45, 0.95)) * rng.uniform(0.9, 1.1, len(pts))
    else:
        spacing = rng.uniform(7.0, 9.5) * (CLOSED_SPACING if closed else 1.0)
        pts = jittered_grid(rng, rect, spacing, jitter=0.45)
        pool = BROADLEAF if style == "broadleaf" else BROADLEAF + ("conifer", "pine")
        weights = rng.dirichlet(np.ones(len(pool)) * 0.8)
        species = rng.choice(pool, len(pts), p=weights)
        age = rng.uniform(*(CLOSED_AGE if closed else (0.6, 1.1)), len(pts))
    keep = rng.random(len(pts)) < (CLOSED_KEPT if closed else 0.93)
    pts, species, age = pts[keep], species[keep], age[keep]
    depth = np.minimum(np.minimum(pts[:, 0] - x0, x1 - pts[:, 0]), np.minimum(pts[:, 1] - y0, y1 - pts[:, 1]))
    detail = np.where(depth > INTERIOR_DEPTH_M, CLOSED_INTERIOR_DETAIL if closed else INTERIOR_DETAIL, 1.0)
    # the edge: bushes and young trees a couple of metres inside the boundary
    ring = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]], dtype=np.float64)
    edge, inward, _ = polyline_frames(ring, rng.uniform(4.0, 7.0))
    edge = edge + inward * rng.uniform(1.0, 2.5, (len(edge), 1))     # ring is ccw: left is inside
    edge = edge[rng.random(len(edge)) < 0.6]
    edge_species = np.where(rng.random(len(edge)) < 0.75, "bush", rng.choice(BROADLEAF, len(edge)))
    return join([(pts, species, age, detail), trees(edge, edge_species, rng.uniform(0.4, 0.8, len(edge)))])


def copse(rng: np.random.Generator, centre: np.ndarray) -> Trees:
    """A small group of trees and bushes on open land."""
    count = int(rng.integers(5, 18))
    pts = centre + rng.normal(0, rng.uniform(4, 10), (count, 2))
    species = rng.choice(["oak", "beech", "maple", "birch", "bush", "bush", "conifer"], count)
    return trees(pts, species, rng.uniform(0.5, 1.0, count))


def field_edge(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, line: LineString,
               kind: str) -> Trees:
    """A boundary between two fields: a hedgerow (with a tree now and then), a tree line with gaps, a
    post-and-rail fence, a wire fence or a stone wall. Returns the trees to add."""
    pts = np.asarray(line.coords)
    if kind == "hedge":
        along = add_hedge(asm, lib, rng, terrain, pts, rng.uniform(1.4, 2.6), rng.uniform(1.5, 3.2))
        if len(along) == 0:
            return no_trees()
        picks = along[rng.random(len(along)) < rng.uniform(0.0, 0.06)]
        return trees(picks, rng.choice(["oak", "maple", "beech"], len(picks)), rng.uniform(0.6, 1.0, len(picks)))
    if kind == "tree_line":
        step = rng.uniform(6.0, 10.0)
        n = int(line.length // step)
        at = np.array([line.interpolate((k + 0.5) * step).coords[0] for k in range(n)]).reshape(-1, 2)
        at = at[rng.random(len(at)) > 0.15]                      # gaps where trees were felled or died
        species = str(rng.choice(["oak", "poplar", "birch", "oak", "maple"]))
        return trees(at, np.full(len(at), species), rng.uniform(0.55, 1.05, len(at)))
    if kind == "fence":
        wood = lib.pick("wood", rng, 2)
        asm.add("fence", wood, fence(terrain, pts, 3.0, 1.2, lib.get(wood).tile_m))
    elif kind == "wire_fence":
        wood, wire = lib.pick("wood", rng, 2), lib.pick("dark_metal", rng, 1)
        posts, wires = wire_fence(terrain, pts, rng.uniform(3.0, 5.0), 1.2, lib.get(wood).tile_m, lib.get(wire).tile_m)
        asm.add("fence", wood, posts)
        asm.add("fence", wire, wires)
    elif kind == "stone_wall":
        stone = lib.pick("stone_wall", rng, 2)
        asm.add("wall", stone, stone_wall(rng, terrain, pts, rng.uniform(0.5, 0.8), rng.uniform(0.8, 1.3),
                                          lib.get(stone).tile_m))
    return no_trees()
