"""The HeightGrid: highest surface per cell over every mesh, conservative (never below the geometry).

Large triangles (terrain, walls, roofs) are rasterised over the cells their bounding boxes touch; objects
made only of triangles no wider than a cell (leaves, hedges, clutter: most of a world's triangles) raise
the cells of their vertices, dilated by one cell, which covers every cell such a triangle can touch.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.ndimage import maximum_filter

from scenegen.spec import HeightGrid, MeshObject, has_vertex_per_corner

CHUNK_TRIANGLES = 1 << 16
PENDING_BOXES = 1 << 20         # values a MaxAccumulator gathers before it reduces them: 16 MB of cells and tops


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


class MaxAccumulator:
    """The highest value each cell of a flat grid of ``size`` cells is given, gathered over many calls and reduced in
    a few large np.maximum.at calls: hundreds of small ones into the grids of several shapes cost 20x one large one."""

    def __init__(self, size: int):
        self.maxima = np.full(size, -np.inf)
        self._pending: list[tuple[np.ndarray, np.ndarray]] = []
        self._count = 0

    def add(self, cells: np.ndarray, values: np.ndarray) -> None:
        """Cells (M,) int64 and their values (M,); both are kept until reduced (pass arrays of your own)."""
        self._pending.append((cells, values))
        self._count += len(cells)
        if self._count >= PENDING_BOXES:
            self.reduce()

    def reduce(self) -> np.ndarray:
        """Everything gathered so far into ``maxima``, which it returns."""
        if self._pending:
            np.maximum.at(self.maxima, np.concatenate([p[0] for p in self._pending]),
                          np.concatenate([p[1] for p in self._pending]))
        self._pending.clear()
        self._count = 0
        return self.maxima


def cell_index(coord: np.ndarray, widen: float, origin: float, cell: float, count: int) -> np.ndarray:
    """Cell index (clamped to 0 .. count - 1) of each coordinate widened by ``widen``: the same operations as
    floor((coord + widen - origin) / cell), in place on one temporary."""
    out = coord + widen
    out -= origin
    out /= cell
    np.floor(out, out=out)
    index = out.astype(np.int64)
    np.clip(index, 0, count - 1, out=index)
    return index


class CellRaiser:
    """Raises the cells of a grid to the tops of boxes and triangles, gathered over many calls and written at finish.

    Boxes of one shape (rows x columns spanned) raise the cell of their first corner on a grid of that shape's own;
    finish sweeps each such grid over the target at every offset of its shape. Every box reaches every cell it
    touches once, in one maximum.at over the boxes instead of one per cell they cover, and the dense sweeps are paid
    once per shape, not once per call (a forest world sends millions of leaf faces in hundreds of chunks)."""

    def __init__(self, grid: np.ndarray, x0: float, y0: float, cell: float):
        self.grid, self.x0, self.y0, self.cell = grid, x0, y0, cell
        self._corners: dict[tuple[int, int], MaxAccumulator] = {}      # shape -> the tops at its boxes' first corners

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
        c0 = cell_index(lo[:, 0], -1e-6, self.x0, self.cell, cols)
        c1 = cell_index(hi[:, 0], 1e-6, self.x0, self.cell, cols)
        r0 = cell_index(lo[:, 1], -1e-6, self.y0, self.cell, rows)
        r1 = cell_index(hi[:, 1], 1e-6, self.y0, self.cell, rows)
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
            if shape not in self._corners:
                self._corners[shape] = MaxAccumulator(self.grid.size)
            self._corners[shape].add(cells, tops)

    def finish(self) -> None:
        """Write what was gathered into the grid."""
        grid = self.grid
        rows, cols = grid.shape
        for (dr, dc), accumulator in self._corners.items():
            corners = accumulator.reduce().reshape(rows, cols)
            for a in range(dr + 1):
                for b in range(dc + 1):
                    np.maximum(grid[a:, b:], corners[:rows - a, :cols - b], out=grid[a:, b:])
        self._corners.clear()


def height_grid(objects: list[MeshObject], extent: tuple[float, float, float, float], cell_m: float) -> HeightGrid:
    """Max surface height per cell of ``cell_m`` over the extent, from every object's triangles."""
    xmin, ymin, xmax, ymax = extent
    cols = int(np.ceil((xmax - xmin) / cell_m))
    rows = int(np.ceil((ymax - ymin) / cell_m))
    lowest = min(float(o.vertices[:, 2].min()) for o in objects if len(o.vertices))
    grid = np.full((rows, cols), lowest)
    raiser = CellRaiser(grid, xmin, ymin, cell_m)
    points = MaxAccumulator(rows * cols)              # the highest vertex in each cell, of the all-small objects
    for o in objects:
        if not len(o.faces):
            continue
        faceted = has_vertex_per_corner(len(o.vertices), o.faces)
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
            c = cell_index(o.vertices[:, 0], 0.0, xmin, cell_m, cols)
            r = cell_index(o.vertices[:, 1], 0.0, ymin, cell_m, rows)
            r *= cols
            r += c
            points.add(r, np.array(o.vertices[:, 2]))
            continue
        for tri, lo, hi, inside in pieces:
            if inside.all():
                raiser.triangles(tri, (lo, hi))
            else:
                raiser.triangles(tri[inside], (lo[inside], hi[inside]))
    # a triangle no wider than a cell touches only cells next to the cells of its corners
    points = np.maximum(points.reduce().reshape(rows, cols), lowest)
    np.maximum(grid, maximum_filter(points, size=3, mode="nearest"), out=grid)
    raiser.finish()
    # float32 storage: round up so the stored value is never below the float64 geometry
    stored = grid.astype(np.float32)
    stored = np.where(stored < grid, np.nextafter(stored, np.float32(np.inf)), stored).astype(np.float32)
    return HeightGrid(float(xmin), float(ymin), float(cell_m), stored)
