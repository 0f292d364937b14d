"""Value, fractal and cellular noise in numpy; periodic lattices so textures tile and terrain is smooth."""

from __future__ import annotations

import numpy as np


def _fade(t: np.ndarray) -> np.ndarray:
    """Quintic smoothstep 6t^5 - 15t^4 + 10t^3: C2-continuous interpolation weights."""
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def _on_image_grid(u: np.ndarray, v: np.ndarray) -> bool:
    """Whether (u, v) is an image grid: u the same in every row, v the same in every column."""
    return (u.ndim == 2 and u.shape == v.shape and u.size > 64 and bool((u == u[:1]).all())
            and bool((v == v[:, :1]).all()))


def _wrapped_cells(t: np.ndarray, period: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lattice indices either side of t (wrapped to period) and the fade weight between them."""
    it = np.floor(t)
    i0 = it.astype(np.int64) % period
    return i0, (i0 + 1) % period, _fade(t - it)


def value_noise(lattice: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Smoothly interpolated lattice values at (u, v) in lattice units; indices wrap, so it is periodic.

    lattice: (P, Q) random values; u indexes columns (period Q), v rows (period P). u, v: same shape S -> S.
    """
    p, q = lattice.shape
    u, v = np.asarray(u), np.asarray(v)
    if _on_image_grid(u, v):
        # Separable on an image grid: each lattice row the image touches is interpolated along u once
        # for all image rows, and each image row then takes two of those rows (whole-row copies instead
        # of four per-pixel gathers). Every pixel gets the very same arithmetic as below, so the result
        # is bit-identical (tests/test_textures.py); texture baking is about twice as fast.
        i0, i1, fu = _wrapped_cells(u[0], q)
        j0, j1, fv = _wrapped_cells(v[:, 0], p)
        rows = np.unique(np.concatenate([j0, j1]))[:, None]
        left = lattice[rows, i0[None, :]]
        along_u = left + (lattice[rows, i1[None, :]] - left) * fu
        top, bottom = along_u[np.searchsorted(rows[:, 0], j0)], along_u[np.searchsorted(rows[:, 0], j1)]
        return top + (bottom - top) * fv[:, None]
    i0, i1, fu = _wrapped_cells(u, q)
    j0, j1, fv = _wrapped_cells(v, p)
    a, b = lattice[j0, i0], lattice[j0, i1]
    c, d = lattice[j1, i0], lattice[j1, i1]
    top = a + (b - a) * fu
    bottom = c + (d - c) * fu
    return top + (bottom - top) * fv


def fbm(rng: np.random.Generator, u: np.ndarray, v: np.ndarray, cells: int, octaves: int = 4,
        persistence: float = 0.5) -> np.ndarray:
    """Fractal sum of value-noise octaves at (u, v) in unit-square coordinates, normalised to [0, 1].

    cells: lattice cells per unit at the first octave (doubling each octave). The result is periodic
    with period 1 in u and v, so a texture of the unit square tiles seamlessly.
    """
    total = np.zeros(np.broadcast(u, v).shape)
    amplitude, norm = 1.0, 0.0
    for k in range(octaves):
        n = cells * (2 ** k)
        lattice = rng.random((n, n))
        total += amplitude * value_noise(lattice, u * n, v * n)
        norm += amplitude
        amplitude *= persistence
    return total / norm


# A NoiseField lattice larger than this is drawn row by row where it is read (LazyLattice); smaller ones at once.
LAZY_LATTICE_VALUES = 1 << 18


class LazyLattice:
    """An (n, n) lattice of ``rng.random((n, n))`` values that draws only the rows it is read at.

    The generator is moved on past the whole lattice at once (``advance``: one 64-bit draw per value, as
    ``random`` takes), so everything drawn after it is what it would have been; a row is drawn when first
    read, from a copy of the generator moved to that row. A pasture's bumps at 1.5 m over a 2 km period
    are 9 M values of which a flight's patch reads a few hundred rows (0.2 s of a rural world, 72 MB).
    Indexing as an array's ``lattice[rows, cols]``, the values bit-identical to the array's."""

    def __init__(self, rng: np.random.Generator, n: int):
        self.shape = (n, n)
        bitgen = rng.bit_generator
        self._start = bitgen.state
        after = bitgen.advance(n * n).state
        # advance() drops a buffered 32-bit half-word that drawing doubles would have kept: put it back.
        after["has_uint32"], after["uinteger"] = self._start["has_uint32"], self._start["uinteger"]
        bitgen.state = after
        self._kind = type(bitgen)
        self._rows: dict[int, np.ndarray] = {}

    def _row(self, r: int) -> np.ndarray:
        if r not in self._rows:
            bitgen = self._kind()
            bitgen.state = self._start
            self._rows[r] = np.random.Generator(bitgen.advance(r * self.shape[1])).random(self.shape[1])
        return self._rows[r]

    def __getitem__(self, index):
        rows, cols = np.asarray(index[0]), index[1]
        unique, inverse = np.unique(rows, return_inverse=True)
        block = np.stack([self._row(int(r)) for r in unique])
        return block[inverse.reshape(rows.shape), cols]


def draw_lattice(rng: np.random.Generator, n: int) -> np.ndarray | LazyLattice:
    """``rng.random((n, n))``, or the same values drawn where read when the lattice is large."""
    if n * n > LAZY_LATTICE_VALUES and hasattr(rng.bit_generator, "advance"):
        return LazyLattice(rng, n)
    return rng.random((n, n))


class NoiseField:
    """Fractal value noise over the plane in metres, drawn once and evaluated anywhere (fbm draws its
    lattices per call, so it cannot be sampled again at other points). Periodic with period_m.

    wavelength_m: the first octave's cell size; each octave halves it. Values in [0, 1].
    """

    def __init__(self, rng: np.random.Generator, period_m: float, wavelength_m: float, octaves: int = 4,
                 persistence: float = 0.5):
        self.period_m = float(period_m)
        cells = max(int(round(period_m / wavelength_m)), 1)
        self._lattices = [draw_lattice(rng, cells * 2 ** k) for k in range(octaves)]
        self._amplitudes = persistence ** np.arange(octaves)

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        """Noise at points (..., 2) in metres -> (...)."""
        xy = np.asarray(xy, dtype=np.float64)
        u, v = xy[..., 0] / self.period_m, xy[..., 1] / self.period_m
        total = np.zeros(u.shape)
        for grid, amplitude in zip(self._lattices, self._amplitudes):
            n = grid.shape[0]
            total += amplitude * value_noise(grid, u * n, v * n)
        return total / self._amplitudes.sum()


def worley(rng: np.random.Generator, res: int, cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Periodic cellular noise on a (res, res) image of the unit square with cells x cells feature points.

    Returns (distance to the nearest feature point in cell units, (res, res); id of that point's cell,
    (res, res) int) -- the id lets patterns give each cell its own tone.
    """
    points = rng.random((cells, cells, 2))
    coords = (np.arange(res) + 0.5) / res * cells
    # u varies along a row, v down a column: the cell indices are per column (cu) and per row (cv). A
    # neighbour's feature point is gathered per lattice row and column, then copied row by row (the same
    # values as a gather per pixel). The nearest is chosen by squared distance and only its distance is
    # taken with hypot (a quarter of the cost of nine): the same points and distances as nine hypots,
    # unless two distances tie within one rounding.
    u, v = coords[None, :], coords[:, None]
    cu, cv = np.floor(u).astype(int), np.floor(v).astype(int)
    best_sq = np.full((res, res), np.inf)
    best_dx, best_dy = np.zeros((res, res)), np.zeros((res, res))
    best_id = np.zeros((res, res), dtype=np.int64)
    closer = np.empty((res, res), dtype=bool)
    for dj in (-1, 0, 1):
        for di in (-1, 0, 1):
            ni, nj = cu + di, cv + dj
            wi, wj = ni % cells, nj % cells
            columns = points[:, wi[0]]                         # (cells, res, 2): every lattice row's points
            dx = u - (ni + columns[wj[:, 0], :, 0])
            dy = v - (nj + columns[wj[:, 0], :, 1])
            squared = dx * dx + dy * dy
            np.less(squared, best_sq, out=closer)
            for target, value in ((best_sq, squared), (best_dx, dx), (best_dy, dy), (best_id, wj * cells + wi)):
                np.copyto(target, value, where=closer)
    return np.hypot(best_dx, best_dy), best_id
