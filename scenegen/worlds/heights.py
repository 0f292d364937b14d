"""The HeightGrid: highest surface per cell over every mesh, conservative (never below the geometry).

Large triangles (terrain, walls, roofs) are rasterised over the cells their bounding boxes touch; objects
made only of triangles no wider than a cell (leaves, hedges, clutter: most of a world's triangles) raise
the cells of their vertices, dilated by one cell, which covers every cell such a triangle can touch.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.ndimage import maximum_filter

from scenegen.spec import HeightGrid, MeshObject

CHUNK_TRIANGLES = 1 << 16
PENDING_BOXES = 1 << 22         # boxes gathered before they are reduced: 64 MB of cells and tops


@functools.lru_cache(maxsize=None)
def subdivision_lattice(k: int) -> np.ndarray:
    """Barycentric (b, c) weights of the k*k sub-triangles that tile a triangle: (k*k, 3, 2), read-only (kept
    for every k asked for: a world asks for a few k thousands of times)."""
    out = []
    for i in range(k):
        for j in range(k - i):
            out.append([(i, j), (i + 1, j), (i, j + 1)])
            if i + j < k - 1:
                out.append([(i + 1, j), (i + 1, j + 1), (i, j + 1)])
    lattice = np.asarray(out, dtype=np.float64) / k
    lattice.flags.writeable = False
    return lattice


def subdivide(tri: np.ndarray, k: int) -> np.ndarray:
    """Split triangles (M, 3, 3) into k*k sub-triangles each, covering them exactly: (M*k*k, 3, 3)."""
    w = subdivision_lattice(k)                                  # (S, 3, 2)
    a = tri[:, 0]
    ab, ac = tri[:, 1] - a, tri[:, 2] - a
    sub = a[:, None, None, :] + w[None, :, :, 0:1] * ab[:, None, None, :] + w[None, :, :, 1:2] * ac[:, None, None, :]
    return sub.reshape(-1, 3, 3)


def _corner_bounds(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-triangle (M, 3) minimum and maximum of the three corners (element-wise: much faster than a
    reduction over the short corner axis)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    return np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)


def rasterize_max(grid: np.ndarray, x0: float, y0: float, cell: float, tri: np.ndarray) -> None:
    """Raise grid (rows, cols) in place to the highest z of each triangle (M, 3, 3) over every cell its
    bounding box touches (CellRaiser.triangles)."""
    raiser = CellRaiser(grid, x0, y0, cell)
    raiser.triangles(tri)
    raiser.finish()


class CellRaiser:
    """Raises the cells of a grid to the tops of boxes and triangles, gathered over many calls and written at finish.

    Boxes of one shape (rows x columns spanned) raise the cell of their first corner on a grid of that shape's own;
    finish sweeps each such grid over the target at every offset of its shape. Every box reaches every cell it
    touches once, in one maximum.at over the boxes instead of one per cell they cover, and the dense sweeps are paid
    once per shape, not once per call (a forest world sends millions of leaf faces in hundreds of chunks)."""

    def __init__(self, grid: np.ndarray, x0: float, y0: float, cell: float):
        self.grid, self.x0, self.y0, self.cell = grid, x0, y0, cell
        self._corners: dict[tuple[int, int], np.ndarray] = {}          # shape -> its first corners' tops (flat)
        self._pending: dict[tuple[int, int], list[tuple[np.ndarray, np.ndarray]]] = {}   # shape -> (cells, tops)
        self._pending_count = 0

    def triangles(self, tri: np.ndarray, bounds: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """The highest z of each triangle (M, 3, 3) over every cell its bounding box touches. Triangles wider than
        two cells are subdivided first, so the boxes stay tight (at most 3 x 3 cells each); vertical ones (walls),
        whose footprint is a segment, are cut along that segment only, each piece raised to the triangle's top.
        bounds: the triangles' _corner_bounds where the caller has them already."""
        if len(tri) == 0:
            return
        cell = self.cell
        lo, hi = bounds if bounds is not None else _corner_bounds(tri)
        extent = np.maximum(hi[:, 0] - lo[:, 0], hi[:, 1] - lo[:, 1])
        k_needed = np.maximum(np.ceil(extent / (2.0 * cell)).astype(np.int64), 1)
        big = k_needed > 1
        if not big.any():
            self.boxes(lo[:, :2], hi[:, :2], hi[:, 2])
            return
        # selected by index (take), several times faster than boolean masks on these (M, 3) arrays
        small = np.flatnonzero(~big)
        small_hi = hi.take(small, axis=0)
        self.boxes(lo.take(small, axis=0)[:, :2], small_hi[:, :2], small_hi[:, 2])
        big = np.flatnonzero(big)
        tri, lo, hi, k_needed = tri.take(big, axis=0), lo.take(big, axis=0), hi.take(big, axis=0), k_needed[big]
        normal_z = np.abs(np.cross(tri[:, 1, :2] - tri[:, 0, :2], tri[:, 2, :2] - tri[:, 0, :2]))
        vertical = normal_z <= 1e-9 * np.maximum(extent[big], 1.0) ** 2
        if vertical.any():
            # the footprint runs between the corners farthest apart in the plane
            t = tri[vertical][:, :, :2]
            pairs = np.stack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]], axis=1)          # (V, 3, 2, 2)
            length = np.linalg.norm(pairs[:, :, 1] - pairs[:, :, 0], axis=-1)
            ends = pairs[np.arange(len(t)), np.argmax(length, axis=1)]                  # (V, 2, 2)
            pieces = np.maximum(np.ceil(length.max(axis=1) / cell).astype(np.int64), 1)
            top = hi[vertical, 2]
            for k in np.unique(pieces):
                sel = pieces == k
                f = np.linspace(0.0, 1.0, int(k) + 1)
                pts = ends[sel, 0, None, :] + f[None, :, None] * (ends[sel, 1] - ends[sel, 0])[:, None, :]
                a, b = pts[:, :-1].reshape(-1, 2), pts[:, 1:].reshape(-1, 2)
                self.boxes(np.minimum(a, b), np.maximum(a, b), np.repeat(top[sel], int(k)))
            rest = np.flatnonzero(~vertical)
            tri, k_needed = tri.take(rest, axis=0), k_needed[rest]
        ks = np.unique(k_needed)
        for k in ks:
            sub = subdivide(tri if len(ks) == 1 else tri.take(np.flatnonzero(k_needed == k), axis=0), int(k))
            sub_lo, sub_hi = _corner_bounds(sub)
            self.boxes(sub_lo[:, :2], sub_hi[:, :2], sub_hi[:, 2])

    def boxes(self, lo: np.ndarray, hi: np.ndarray, zmax: np.ndarray) -> None:
        """Every cell that the boxes lo (M, 2) .. hi (M, 2) touch, to their zmax (M,)."""
        if len(lo) == 0:
            return
        rows, cols = self.grid.shape
        # widen by a micrometre: a face lying on a cell boundary belongs to the cells on both sides
        c0 = self._cells(lo[:, 0], -1e-6, self.x0, cols)
        c1 = self._cells(hi[:, 0], 1e-6, self.x0, cols)
        r0 = self._cells(lo[:, 1], -1e-6, self.y0, rows)
        r1 = self._cells(hi[:, 1], 1e-6, self.y0, rows)
        c1 -= c0                                          # the spans
        r1 -= r0
        width = int(c1.max()) + 1
        shape_key = r1 * width + c1
        r0 *= cols                                        # the first corner's cell
        r0 += c0
        counts = np.bincount(shape_key)
        keys = np.flatnonzero(counts)
        if len(keys) == 1:
            groups = [(keys[0], r0, np.array(zmax))]
        else:
            # grouped by shape with one stable sort (a radix sort on small keys), 3x faster than a mask per shape
            order = np.argsort(shape_key.astype(np.uint8) if len(counts) <= 256 else shape_key, kind="stable")
            cells, tops, ends = r0.take(order), np.take(zmax, order), np.cumsum(counts)
            groups = [(key, cells[ends[key] - counts[key]:ends[key]], tops[ends[key] - counts[key]:ends[key]])
                      for key in keys]
        for key, cells, tops in groups:
            shape = (int(key) // width, int(key) % width)
            self._pending.setdefault(shape, []).append((cells, tops))
        self._pending_count += len(lo)
        if self._pending_count >= PENDING_BOXES:
            self._reduce_pending()

    def _reduce_pending(self) -> None:
        """The boxes gathered so far into the corner grid of their shape: one maximum.at per shape (one large call
        is several times faster than hundreds of small ones spread over the grids of several shapes)."""
        for shape, boxes in self._pending.items():
            if shape not in self._corners:
                self._corners[shape] = np.full(self.grid.size, -np.inf)
            np.maximum.at(self._corners[shape], np.concatenate([b[0] for b in boxes]),
                          np.concatenate([b[1] for b in boxes]))
        self._pending.clear()
        self._pending_count = 0

    def _cells(self, coord: np.ndarray, widen: float, origin: float, count: int) -> np.ndarray:
        """Cell index (clamped to the grid) of each coordinate widened by ``widen``: the same operations as
        floor((coord + widen - origin) / cell), in place on one temporary."""
        out = coord + widen
        out -= origin
        out /= self.cell
        np.floor(out, out=out)
        index = out.astype(np.int64)
        np.clip(index, 0, count - 1, out=index)
        return index

    def finish(self) -> None:
        """Write what was gathered into the grid."""
        self._reduce_pending()
        grid = self.grid
        rows, cols = grid.shape
        for (dr, dc), corners in self._corners.items():
            corners = corners.reshape(rows, cols)
            for a in range(dr + 1):
                for b in range(dc + 1):
                    np.maximum(grid[a:, b:], corners[:rows - a, :cols - b], out=grid[a:, b:])
        self._corners.clear()


class VertexRaiser:
    """Raises each cell (clamped to the grid) to the highest vertex in it, gathered over many objects and reduced in
    a few large maximum.at calls (several times faster than one call per object)."""

    def __init__(self, grid: np.ndarray, x0: float, y0: float, cell: float):
        self.grid, self.x0, self.y0, self.cell = grid, x0, y0, cell
        self._pending: list[tuple[np.ndarray, np.ndarray]] = []
        self._pending_count = 0

    def vertices(self, vertices: np.ndarray) -> None:
        rows, cols = self.grid.shape
        c = np.clip(np.floor((vertices[:, 0] - self.x0) / self.cell).astype(np.int64), 0, cols - 1)
        r = np.clip(np.floor((vertices[:, 1] - self.y0) / self.cell).astype(np.int64), 0, rows - 1)
        r *= cols
        r += c
        self._pending.append((r, np.array(vertices[:, 2])))
        self._pending_count += len(r)
        if self._pending_count >= PENDING_BOXES:
            self.finish()

    def finish(self) -> None:
        if self._pending:
            np.maximum.at(self.grid.reshape(-1), np.concatenate([p[0] for p in self._pending]),
                          np.concatenate([p[1] for p in self._pending]))
        self._pending.clear()
        self._pending_count = 0


def height_grid(objects: list[MeshObject], extent: tuple[float, float, float, float], cell_m: float) -> HeightGrid:
    """Max surface height per cell of ``cell_m`` over the extent, from every object's triangles."""
    xmin, ymin, xmax, ymax = extent
    cols = int(np.ceil((xmax - xmin) / cell_m))
    rows = int(np.ceil((ymax - ymin) / cell_m))
    lowest = min(float(o.vertices[:, 2].min()) for o in objects if len(o.vertices))
    grid = np.full((rows, cols), lowest)
    points = np.full((rows, cols), lowest)
    raiser = CellRaiser(grid, xmin, ymin, cell_m)
    point_raiser = VertexRaiser(points, xmin, ymin, cell_m)
    for o in objects:
        if not len(o.faces):
            continue
        faceted = len(o.vertices) == 3 * len(o.faces) and np.array_equal(o.faces.reshape(-1), np.arange(len(o.vertices)))
        # in chunks: the temporaries of a whole 8 M-triangle world (its corners alone 0.6 GB) cost more in fresh pages
        # than the arithmetic; every step is a maximum, so the grid is the same to the bit whatever the chunking.
        # np.take gathers the corners 4x faster than fancy indexing
        pieces, all_small = [], True
        for start in range(0, len(o.faces), CHUNK_TRIANGLES):
            tri = (o.vertices[3 * start:3 * (start + CHUNK_TRIANGLES)].reshape(-1, 3, 3) if faceted
                   else np.take(o.vertices, o.faces[start:start + CHUNK_TRIANGLES], axis=0))
            lo, hi = _corner_bounds(tri)
            # what lies wholly outside the extent (the horizon ring) must not raise the border cells
            inside = (hi[:, 0] > xmin) & (lo[:, 0] < xmax) & (hi[:, 1] > ymin) & (lo[:, 1] < ymax)
            small = np.maximum(hi[:, 0] - lo[:, 0], hi[:, 1] - lo[:, 1]) <= cell_m
            all_small &= bool(inside.all() and small.all())
            pieces.append((tri, lo, hi, inside))          # raised only if the object turns out to need it
        if all_small:
            point_raiser.vertices(o.vertices)
            continue
        for tri, lo, hi, inside in pieces:
            if inside.all():
                raiser.triangles(tri, (lo, hi))
            else:
                raiser.triangles(tri[inside], (lo[inside], hi[inside]))
    point_raiser.finish()
    # a triangle no wider than a cell touches only cells next to the cells of its corners
    np.maximum(grid, maximum_filter(points, size=3, mode="nearest"), out=grid)
    raiser.finish()
    # float32 storage: round up so the stored value is never below the float64 geometry
    stored = grid.astype(np.float32)
    stored = np.where(stored < grid, np.nextafter(stored, np.float32(np.inf)), stored).astype(np.float32)
    return HeightGrid(float(xmin), float(ymin), float(cell_m), stored)
