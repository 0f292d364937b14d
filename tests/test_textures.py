"""bake_texture: every pattern bakes to a tileable, deterministic, non-flat linear RGB image."""

from __future__ import annotations

import numpy as np
import pytest

from scenegen.spec import MATERIAL_PATTERNS, Material
from scenegen.textures import bake_texture
from tests.worlds_fixtures import world


def _material(pattern: str, seed: int = 3) -> Material:
    return Material(name=f"m_{pattern}", pattern=pattern, base_color=(0.5, 0.3, 0.2),
                    secondary_color=(0.1, 0.2, 0.4), tile_m=2.0, seed=seed)


def _seam_ratio(img: np.ndarray, axis: int) -> float:
    """How the jump across the wrap compares with the biggest jump between neighbouring interior lines."""
    diffs = np.abs(np.diff(img, axis=axis)).mean(axis=(1 - axis, 2))
    wrap = np.abs(np.take(img, 0, axis=axis) - np.take(img, -1, axis=axis)).mean()
    return float(wrap / max(diffs.max(), 1e-9))


@pytest.mark.parametrize("pattern", MATERIAL_PATTERNS)
def test_pattern_bakes_tileable_deterministic_and_textured(pattern):
    img = bake_texture(_material(pattern), 64)
    assert img.shape == (64, 64, 3) and img.dtype == np.float32
    assert img.min() >= 0.0 and img.max() <= 1.0
    assert np.array_equal(img, bake_texture(_material(pattern), 64))
    assert not np.array_equal(img, bake_texture(_material(pattern, seed=4), 64))
    luminance = img @ np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)
    assert luminance.std() > 0.004 * luminance.mean() + 1e-4
    assert np.abs(np.diff(luminance, axis=1)).mean() > 1e-4          # gradients for a photometric loss
    for axis in (0, 1):
        assert _seam_ratio(img, axis) <= 1.0


def test_a_non_periodic_image_fails_the_seam_check():
    u = np.linspace(0, 1, 64)[None, :, None] * np.ones((64, 1, 3))
    assert _seam_ratio(u, 1) > 10


def test_every_world_material_bakes():
    for kind in ("rural", "urban"):
        for m in world(kind, 0).materials.values():
            img = bake_texture(m, 32)
            assert np.isfinite(img).all() and img.std() > 0


def test_colours_follow_the_material():
    red = Material("r", "noise", (0.8, 0.05, 0.05), (0.5, 0.02, 0.02), seed=1)
    img = bake_texture(red, 32)
    assert img[..., 0].mean() > 5 * img[..., 1].mean()


def test_windows_have_glass_and_wall():
    m = Material("f", "windows", (0.8, 0.75, 0.7), (0.1, 0.15, 0.2), seed=2,
                 params={"cols": 4, "rows": 4, "width": 0.5, "height": 0.55, "lit": 0.0})
    lum = bake_texture(m, 128).mean(axis=2)
    assert (lum < 0.3).mean() > 0.1 and (lum > 0.5).mean() > 0.3


def test_value_noise_on_an_image_grid_is_bit_identical_to_the_per_pixel_noise():
    from scenegen.worlds.noise import value_noise

    lattice = np.random.default_rng(3).random((12, 12))
    c = (np.arange(96) + 0.5) / 96 * 12 * 1.7          # beyond one period: the wrap is exercised
    u, v = np.meshgrid(c, c[::-1] * 0.8)
    on_grid = value_noise(lattice, u, v)
    per_pixel = value_noise(lattice, u.ravel(), v.ravel()).reshape(u.shape)   # 1-D: never the grid path
    assert np.array_equal(on_grid, per_pixel)
    assert np.array_equal(value_noise(lattice, v, u), value_noise(lattice, v.ravel(), u.ravel()).reshape(u.shape))


def test_worley_finds_the_nearest_feature_point_of_the_periodic_lattice():
    from scenegen.worlds.noise import worley

    res, cells = 24, 4
    dist, ids = worley(np.random.default_rng(5), res, cells)
    points = np.random.default_rng(5).random((cells, cells, 2))        # the same draw worley makes first
    coords = (np.arange(res) + 0.5) / res * cells
    for y in range(0, res, 5):
        for x in range(0, res, 3):
            candidates = [(np.hypot(coords[x] - (i + points[j % cells, i % cells, 0] + 0.0),
                                    coords[y] - (j + points[j % cells, i % cells, 1])), (j % cells) * cells + i % cells)
                          for j in range(-1, cells + 1) for i in range(-1, cells + 1)]
            nearest, nearest_id = min(candidates)
            assert dist[y, x] == nearest and ids[y, x] == nearest_id    # exact: the per-pixel hypot's value


def test_a_lazy_lattice_reads_what_drawing_it_whole_gives_and_leaves_the_generator_where_drawing_would():
    from scenegen.worlds.noise import LAZY_LATTICE_VALUES, NoiseField, draw_lattice

    n = int(np.sqrt(LAZY_LATTICE_VALUES)) + 3
    eager, lazy = np.random.default_rng(11), np.random.default_rng(11)
    for rng in (eager, lazy):
        rng.integers(0, 2**31 - 1)                 # a bounded draw that leaves half a 64-bit word buffered
    whole = eager.random((n, n))
    lattice = draw_lattice(lazy, n)
    assert not isinstance(lattice, np.ndarray)
    after = [(rng.integers(0, 2**31 - 1, 4), rng.random(3), rng.integers(0, 7, 5)) for rng in (eager, lazy)]
    assert all(np.array_equal(a, b) for a, b in zip(*after))     # what comes after is the same, buffer included
    rows, cols = np.random.default_rng(2).integers(0, n, (2, 40, 7))
    assert np.array_equal(lattice[rows, cols], whole[rows, cols])
    assert np.array_equal(lattice[rows[:, :1], cols[:1, :]], whole[rows[:, :1], cols[:1, :]])   # outer indexing
    # A field over such lattices is bit-identical to one over the drawn arrays, on scattered points and on a grid.
    points = np.random.default_rng(4).uniform(-300.0, 300.0, (500, 2))
    grid = np.stack(np.meshgrid(np.linspace(-40, 40, 90), np.linspace(10, 70, 80)), axis=-1)
    lazy_field = NoiseField(np.random.default_rng(9), 2000.0, 2.0, octaves=2)
    eager_field = NoiseField(np.random.default_rng(9), 2000.0, 2.0, octaves=2)
    rng = np.random.default_rng(9)
    eager_field._lattices = [rng.random((1000, 1000)), rng.random((2000, 2000))]
    for xy in (points, grid):
        assert np.array_equal(lazy_field(xy), eager_field(xy))
