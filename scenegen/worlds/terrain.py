"""Terrain: a regular height grid triangulated on a fixed diagonal, exact heights on it, and ground meshes.

Vertex (r, c) sits at (x0 + c*spacing, y0 + r*spacing) with height z[r, c]. Quad (r, c) spans vertices
(r..r+1, c..c+1) and is split into triangles (r,c)-(r,c+1)-(r+1,c) and (r,c+1)-(r+1,c+1)-(r+1,c), so
``height_at`` returns the height of the very triangles that are rendered. Ground meshes are cut from
the grid by a per-quad label: neighbouring pieces share vertex positions exactly (no cracks).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from shapely.geometry import Polygon

from scenegen.worlds.noise import NoiseField
from scenegen.worlds.parts import Part


@dataclass
class Terrain:
    x0: float
    y0: float
    spacing: float
    z: np.ndarray                    # (rows, cols) float64 vertex heights
    # The uncarved height function the grid was sampled from, defined beyond the grid too (the horizon).
    natural_height: Callable[[np.ndarray], np.ndarray] | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.z.shape

    @property
    def quads_shape(self) -> tuple[int, int]:
        return self.z.shape[0] - 1, self.z.shape[1] - 1

    def vertex_xy(self) -> tuple[np.ndarray, np.ndarray]:
        """x, y of every vertex, each (rows, cols)."""
        rows, cols = self.z.shape
        return np.meshgrid(self.x0 + np.arange(cols) * self.spacing, self.y0 + np.arange(rows) * self.spacing)

    def quad_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """x, y of every quad centre, each (rows-1, cols-1)."""
        rq, cq = self.quads_shape
        return np.meshgrid(self.x0 + (np.arange(cq) + 0.5) * self.spacing, self.y0 + (np.arange(rq) + 0.5) * self.spacing)

    def height_at(self, xy: np.ndarray) -> np.ndarray:
        """Exact height of the triangulated surface at points (..., 2) -> (...). Clamped to the grid."""
        xy = np.asarray(xy, dtype=np.float64)
        rq, cq = self.quads_shape
        gx = (xy[..., 0] - self.x0) / self.spacing
        gy = (xy[..., 1] - self.y0) / self.spacing
        c = np.clip(np.floor(gx).astype(np.int64), 0, cq - 1)
        r = np.clip(np.floor(gy).astype(np.int64), 0, rq - 1)
        fx = np.clip(gx - c, 0.0, 1.0)
        fy = np.clip(gy - r, 0.0, 1.0)
        z00, z01 = self.z[r, c], self.z[r, c + 1]
        z10, z11 = self.z[r + 1, c], self.z[r + 1, c + 1]
        lower = fx + fy <= 1.0
        h_lower = z00 + fx * (z01 - z00) + fy * (z10 - z00)
        h_upper = z11 + (1.0 - fx) * (z10 - z11) + (1.0 - fy) * (z01 - z11)
        return np.where(lower, h_lower, h_upper)

    def range_under(self, polygon_xy: np.ndarray, step: float | None = None) -> tuple[float, float]:
        """(min, max) terrain height over a convex-ish region given by its outline (K, 2): the outline and
        a lattice inside its bounding box, every half grid spacing."""
        step = step or self.spacing * 0.5
        lo, hi = polygon_xy.min(axis=0), polygon_xy.max(axis=0)
        gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + step, step), np.arange(lo[1], hi[1] + step, step))
        pts = np.concatenate([polygon_xy, np.stack([np.minimum(gx, hi[0]), np.minimum(gy, hi[1])], -1).reshape(-1, 2)])
        h = self.height_at(pts)
        return float(h.min()), float(h.max())

    def quad_index(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) of the quad containing each point (..., 2), clamped."""
        rq, cq = self.quads_shape
        c = np.clip(np.floor((xy[..., 0] - self.x0) / self.spacing).astype(np.int64), 0, cq - 1)
        r = np.clip(np.floor((xy[..., 1] - self.y0) / self.spacing).astype(np.int64), 0, rq - 1)
        return r, c

    def piece(self, quad_mask: np.ndarray, tile_m: float, angle_rad: float = 0.0, lift: float = 0.0) -> Part:
        """The triangles of the quads where quad_mask (rows-1, cols-1) is true, as one Part.

        UVs are planar: (x, y) rotated by -angle_rad (so texture u runs along direction angle_rad), / tile_m.
        """
        rq, cq = self.quads_shape
        r, c = _true_cells(quad_mask)
        if len(r) == 0:
            return Part.empty()
        cols = cq + 1
        v00 = r * cols + c
        v01 = v00 + 1
        v10 = v00 + cols
        v11 = v10 + 1
        faces_global = np.concatenate([np.stack([v00, v01, v10], 1), np.stack([v01, v11, v10], 1)])
        used, inverse = np.unique(faces_global, return_inverse=True)
        faces = inverse.reshape(-1, 3)
        vr, vc = np.divmod(used, cols)
        x = self.x0 + vc * self.spacing
        y = self.y0 + vr * self.spacing
        z = self.z[vr, vc] + lift
        ca, sa = np.cos(angle_rad), np.sin(angle_rad)
        uv = np.stack([ca * x + sa * y, -sa * x + ca * y], axis=1) / tile_m
        return Part(np.stack([x, y, z], axis=1), faces.astype(np.int64), uv)


def _true_cells(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """np.nonzero of a 2-D mask, the same indices in the same order, found in the block of rows and columns that
    hold any true cell: a field's mask is a small block of a large world's grid, and np.nonzero of the whole grid
    (0.7 ms at 1,600 m, for each of hundreds of pieces) is 20x slower than the row and column reductions."""
    rows = np.flatnonzero(mask.any(axis=1))
    if len(rows) == 0:
        return np.nonzero(mask)
    band = mask[rows[0]:rows[-1] + 1]
    cols = np.flatnonzero(band.any(axis=0))
    r, c = np.nonzero(band[:, cols[0]:cols[-1] + 1])
    return r + rows[0], c + cols[0]


def make_terrain(rng: np.random.Generator, size_m: float, spacing: float, relief_m: float,
                 feature_m: float = 220.0, octaves: int = 4) -> Terrain:
    """Rolling hills from fractal value noise: a square grid of side size_m centred on the origin,
    heights spanning relief_m peak to peak with the lowest point near z = 0. feature_m is the wavelength
    of the largest hills; octaves halve it (the finest stays > ~25 m, so draped strips follow closely)."""
    n = int(round(size_m / spacing)) + 1
    coords = np.arange(n) * spacing - size_m / 2.0
    x, y = np.meshgrid(coords, coords)
    cells = max(int(round(size_m / feature_m)), 1)
    # a periodic domain twice the world's size, so opposite edges of the world do not match
    field = NoiseField(rng, 2.0 * size_m, size_m / cells, octaves=octaves, persistence=0.45)
    raw = field(np.stack([x, y], axis=-1))
    lo, span = float(raw.min()), max(float(raw.max() - raw.min()), 1e-9)

    def natural_height(xy: np.ndarray) -> np.ndarray:
        return (field(xy) - lo) / span * relief_m

    return Terrain(-size_m / 2.0, -size_m / 2.0, spacing, (raw - lo) / span * relief_m, natural_height)


def carve_pond(terrain: Terrain, rng: np.random.Generator, centre: np.ndarray, radius: float) -> tuple[Polygon, float]:
    """Dig a pond into the terrain (a bowl below the lowest ground around it); returns (water outline, level):
    a little larger than the waterline so that its rim lies under the bank."""
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    wobble = 1.0 + 0.25 * np.sin(angles * 2 + rng.uniform(0, 6)) + 0.12 * np.sin(angles * 3 + rng.uniform(0, 6))
    vx, vy = terrain.vertex_xy()
    dx, dy = vx - centre[0], vy - centre[1]
    theta = np.arctan2(dy, dx) % (2 * np.pi)
    r_local = radius * np.interp(theta, np.r_[angles, 2 * np.pi], np.r_[wobble, wobble[0]])
    rel = np.hypot(dx, dy) / r_local                       # 1 on the waterline
    near = rel < 1.6
    level = float(terrain.z[near].min()) - 0.3
    depth = min(2.5, 0.15 * radius)
    bank = level + 0.12 * radius * (rel - 1.0)             # rises gently out of the water
    terrain.z = np.minimum(terrain.z, np.maximum(bank, level - depth))
    outline = centre + (radius * wobble * 1.08)[:, None] * np.c_[np.cos(angles), np.sin(angles)]
    return Polygon(outline), level
