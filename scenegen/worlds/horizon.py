"""The land beyond the world's edge, out to the horizon: a coarse terrain ring (level of detail: 15 m cells
to 900 m out, 75 m cells to 3 km) that continues the world's hills, with raised masses of distant forest.

Oblique photo flights see the horizon; without this ring their upper rows would show the world's edge
against the sky. The ring is outside the SceneSpec's extent (flights never go there) and left out of
the height grid. Its inner edge sits 2 m below the world's border, and a skirt hangs from that border,
so no crack between the two meshes can show the sky.
"""

from __future__ import annotations

import numpy as np

from scenegen.worlds.assembly import Assembler
from scenegen.worlds.ground import smoothstep
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.noise import NoiseField
from scenegen.worlds.parts import Part
from scenegen.worlds.shapes import grid_surface
from scenegen.worlds.terrain import Terrain

RINGS = ((900.0, 15.0), (3000.0, 75.0))      # (outer half-size, cell) from the world's edge outwards
FOREST_HEIGHT_M = 14.0
SKIRT_M = 3.0
WOODED_THRESHOLD = (0.3, 0.38)


def _ring(terrain: Terrain, inner: float, outer: float, cell: float, forest: NoiseField, forest_share: float,
          tile_m: float) -> Part:
    """Grid cells of the square annulus inner < max(|x|, |y|) < outer, heights from the terrain's height
    function plus forest canopy where the forest noise is high; weights = forest share (partner material)."""
    coords = np.arange(-outer, outer + 1e-6, cell)
    x, y = np.meshgrid(coords, coords)
    xy = np.stack([x, y], -1)
    f = smoothstep(forest_share - 0.04, forest_share + 0.04, forest(xy))
    ring = np.maximum(np.abs(x), np.abs(y))
    # no forest on the ring's edges (the seams with the world and with the next ring); the inner edge is
    # tucked 2 m under its neighbour, so linear interpolation on the coarser grid cannot open a crack
    f = np.where(np.isclose(ring, inner) | np.isclose(ring, outer), 0.0, f)
    z = terrain.natural_height(xy) + FOREST_HEIGHT_M * f - 2.0 * np.isclose(ring, inner)
    part = grid_surface(np.concatenate([xy, z[..., None]], -1), xy / tile_m)
    # keep the quads that lie outside the inner square
    centres = part.vertices[part.faces].mean(axis=1)
    keep = np.maximum(np.abs(centres[:, 0]), np.abs(centres[:, 1])) > inner
    # grid_surface winds d(row) x d(col): rows run along y here, columns along x, so the faces point down
    used, faces = np.unique(part.faces[keep][:, ::-1], return_inverse=True)
    return Part(part.vertices[used], faces.reshape(-1, 3), part.uvs[used], f.reshape(-1)[used])


def _skirt(terrain: Terrain, tile_m: float) -> Part:
    """A vertical strip hanging SKIRT_M below the world's border, facing outwards."""
    rows, cols = terrain.shape
    x = terrain.x0 + np.arange(cols) * terrain.spacing
    y = terrain.y0 + np.arange(rows) * terrain.spacing
    # the border, counter-clockwise seen from above: south, east, north, west
    xy = np.concatenate([np.c_[x, np.full(cols, y[0])], np.c_[np.full(rows, x[-1]), y][1:],
                         np.c_[x[::-1], np.full(cols, y[-1])][1:], np.c_[np.full(rows, x[0]), y[::-1]][1:]])
    z = np.concatenate([terrain.z[0, :], terrain.z[1:, -1], terrain.z[-1, ::-1][1:], terrain.z[::-1, 0][1:]])
    top = np.c_[xy, z]
    bottom = np.c_[xy, z - SKIRT_M]
    grid = np.stack([bottom, top], axis=1)                                # (K, 2, 3): along the border, then up
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))]
    uv = np.stack(np.broadcast_arrays(s[:, None], np.array([0.0, SKIRT_M])[None]), -1) / tile_m
    return grid_surface(grid, uv)


def add_horizon(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, size_m: float,
                kind: str, wooded: bool = False) -> None:
    """The horizon ring around a world of side size_m ('rural': fields and woods, 'urban': town and parks).
    ``wooded``: the far land of the survey landscapes, forest over most of it (as over the lewis photos' horizon)."""
    ground = lib.pick("distant_fields" if kind == "rural" else "distant_town", rng, 2)
    forest = NoiseField(rng, 8000.0, 500.0, octaves=4)
    # forest stands where the noise is above this threshold: 0.45-0.6 leaves a third to two thirds of the far land
    # to it, 0.3-0.38 four fifths or more (the same draw either way)
    low, high = WOODED_THRESHOLD if wooded else (0.45, 0.6) if kind == "rural" else (0.6, 0.7)
    share = rng.uniform(low, high)
    tile = lib.get(ground).tile_m
    inner = size_m / 2.0
    for outer, cell in RINGS:
        asm.add("horizon", ground, _ring(terrain, inner, outer, cell, forest, share, tile), name=f"horizon_{int(outer)}")
        inner = outer
    edge = lib.pick("soil_bare", rng, 1)
    asm.add("horizon", edge, _skirt(terrain, lib.get(edge).tile_m), name="horizon_skirt")
