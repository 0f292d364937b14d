"""Material baking: the one texture image per Material that every engine maps with the mesh UVs (repeat wrap).

``bake_texture(material, size)`` returns (size, size, 3) float32 LINEAR RGB in [0, 1]. The image is one
texture tile: it wraps seamlessly in both directions (all lattices are periodic over the tile) and it
is fully determined by the material (pattern, colours, params, seed). Layout: pixel [i, j] samples
texture coordinates u = (j + 0.5) / size, v = (i + 0.5) / size, so row 0 is v = 0, the BOTTOM of texture
space (Blender's image.pixels order); formats that store the top row first (PNG, most image files)
need the array flipped vertically (``image[::-1]``).
"""

from __future__ import annotations

import numpy as np

from scenegen.spec import MATERIAL_PATTERNS, Material
from scenegen.worlds.noise import fbm, worley


def _grid(size: int) -> tuple[np.ndarray, np.ndarray]:
    c = (np.arange(size) + 0.5) / size
    u, v = np.meshgrid(c, c)
    return u, v


def _mix(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Per-pixel blend of colours a and b (3,) by t (H, W) -> (H, W, 3)."""
    t = np.clip(t, 0.0, 1.0)[..., None]
    return a * (1.0 - t) + b * t


def _cell_tones(rng: np.random.Generator, count: int, spread: float) -> np.ndarray:
    return 1.0 + spread * rng.uniform(-1.0, 1.0, count)


def _solid(m, rng, u, v, base, sec):
    grain = m.params.get("grain", 0.08)
    n = fbm(rng, u, v, 8, octaves=4)
    return base * (1.0 + 2.0 * grain * (n - 0.5))[..., None]


def _noise(m, rng, u, v, base, sec):
    cells = int(m.params.get("cells", 4))
    contrast = m.params.get("contrast", 1.0)
    t = 0.5 + contrast * (fbm(rng, u, v, cells, octaves=5) - 0.5) * 2.0
    fine = fbm(rng, u, v, cells * 8, octaves=2)
    return _mix(sec, base, t) * (0.9 + 0.2 * fine)[..., None]


def _stripes(m, rng, u, v, base, sec):
    rows = max(int(m.params.get("rows", 8)), 1)
    soil = m.params.get("soil", 0.4)
    across, along = (u, v) if m.params.get("vertical", 0) else (v, u)
    wobble = 0.08 * (fbm(rng, along, across, 2, octaves=2) - 0.5)          # rows are never ruler-straight
    phase = (across * rows + wobble) % 1.0
    profile = 0.5 + 0.5 * np.cos(2.0 * np.pi * phase)                        # 1 on the row, 0 between rows
    cover = np.clip((profile - soil) / max(1.0 - soil, 1e-3) * 1.5 + 0.25, 0.0, 1.0)
    density = fbm(rng, u, v, 4, octaves=4)
    row_id = np.floor(across * rows + wobble).astype(int) % rows
    row_tone = _cell_tones(rng, rows, 0.08)[row_id]
    col = _mix(sec, base, cover * (0.75 + 0.5 * density))
    return col * (row_tone * (0.92 + 0.16 * fbm(rng, u, v, 32, octaves=2)))[..., None]


def _running_bond(u, v, rows: int, cols: int, offset: bool):
    r = np.floor(v * rows).astype(int)
    shift = 0.5 * (r % 2) if offset else 0.0
    x = u * cols + shift
    c = np.floor(x).astype(int) % cols
    return r, c, x % 1.0, (v * rows) % 1.0


def _bricks(m, rng, u, v, base, sec):
    rows = max(2, int(round(m.params.get("rows", 8) / 2)) * 2)              # even: the bond wraps
    cols = max(1, int(m.params.get("cols", 4)))
    mortar = m.params.get("mortar", 0.08)
    r, c, fu, fv = _running_bond(u, v, rows, cols, True)
    aspect = rows / cols
    edge = np.minimum(np.minimum(fu, 1 - fu) / aspect, np.minimum(fv, 1 - fv))
    tones = _cell_tones(rng, rows * cols, 0.15)[r * cols + c]
    face = base * (tones * (0.85 + 0.3 * fbm(rng, u, v, 16, octaves=3)))[..., None]
    return _with_joints(face, sec, edge, mortar)


def _tiles(m, rng, u, v, base, sec):
    count = max(1, int(m.params.get("count", 4)))
    grout = m.params.get("grout", 0.06)
    r, c, fu, fv = _running_bond(u, v, count, count, False)
    edge = np.minimum(np.minimum(fu, 1 - fu), np.minimum(fv, 1 - fv))
    tones = _cell_tones(rng, count * count, 0.12)[r * count + c]
    face = base * (tones * (0.88 + 0.24 * fbm(rng, u, v, 8, octaves=4)))[..., None]
    return _with_joints(face, sec, edge, grout)


def _with_joints(face, joint_colour, edge, width):
    """Blend in mortar/grout of the given width (tile units) where the distance to a cell edge is small."""
    joint = np.clip(1.0 - (edge - width * 0.5) / (width * 0.5), 0.0, 1.0)[..., None]
    return face * (1 - joint) + joint_colour * joint


def _windows(m, rng, u, v, base, sec):
    cols = max(1, int(m.params.get("cols", 4)))
    rows = max(1, int(m.params.get("rows", 4)))
    width, height = m.params.get("width", 0.5), m.params.get("height", 0.55)
    lit = m.params.get("lit", 0.1)
    r, c, fu, fv = _running_bond(u, v, rows, cols, False)
    sill = (1.0 - height) * 0.45
    inside = (np.abs(fu - 0.5) < width / 2) & (fv > sill) & (fv < sill + height)
    frame = (np.abs(fu - 0.5) < width / 2 + 0.03) & (fv > sill - 0.03) & (fv < sill + height + 0.03) & ~inside
    n = rows * cols
    tone = rng.uniform(0.6, 1.4, n)
    lit_cell = rng.random(n) < lit
    blind = rng.uniform(0.0, 1.0, n) * (rng.random(n) < 0.3)                 # blinds drawn down part-way
    idx = r * cols + c
    wall = base * (0.9 + 0.2 * fbm(rng, u, v, 8, octaves=4))[..., None]
    reflection = 0.75 + 0.5 * (fv - sill) / height                           # sky reflection gradient
    glass = sec * (tone[idx] * reflection)[..., None]
    glass = np.where(lit_cell[idx][..., None], np.array([0.9, 0.75, 0.45]) * tone[idx][..., None] * 0.6, glass)
    covered = (fv > sill + height * (1.0 - blind[idx]))[..., None]
    glass = np.where(covered, base * 0.7, glass)
    out = np.where(inside[..., None], glass, wall)
    return np.where(frame[..., None], base * 0.45, out)


def _asphalt(m, rng, u, v, base, sec):
    grain = m.params.get("grain", 0.15)
    patches = fbm(rng, u, v, 2, octaves=3)
    speckle = rng.random(u.shape)
    t = 0.35 * patches + 0.65 * fbm(rng, u, v, 24, octaves=2)
    col = _mix(base, sec, (t - 0.35) * 1.5)
    return col * (1.0 + grain * (speckle - 0.5) * 2.0)[..., None]


def _foliage(m, rng, u, v, base, sec):
    clumps = max(2, int(m.params.get("clumps", 8)))
    size = u.shape[0]
    d, cell = worley(rng, size, clumps)
    d2, _ = worley(rng, size, clumps * 3)
    light = np.clip(1.0 - d / 0.75, 0.0, 1.0) ** 0.7 * 0.7 + 0.3 * np.clip(1.0 - d2 / 0.7, 0.0, 1.0)
    tone = _cell_tones(rng, clumps * clumps, 0.15)[cell]
    return _mix(sec, base, light) * tone[..., None]


def _water(m, rng, u, v, base, sec):
    ripples = max(1, int(m.params.get("ripples", 6)))
    warp = fbm(rng, u, v, 3, octaves=3)
    wave = 0.5 + 0.5 * np.sin(2 * np.pi * (ripples * u + 2.0 * warp)) * np.sin(2 * np.pi * (ripples * v - 1.5 * warp))
    return _mix(base, sec, 0.6 * wave + 0.4 * fbm(rng, u, v, 6, octaves=3))


def _mown(m, rng, u, v, base, sec):
    """Mowing bands: grass laid one way looks lighter than grass laid the other. ``bands`` (even, so the
    tile wraps) bands across v, sharp but slightly wavy edges, a contrast of ``contrast``, clumpy grass."""
    bands = max(2, int(round(m.params.get("bands", 2) / 2)) * 2)
    contrast = m.params.get("contrast", 0.12)
    wobble = 0.04 * (fbm(rng, u, v, 2, octaves=2) - 0.5)
    phase = (v * bands + wobble * bands) % 2.0
    edge = np.clip((np.abs(phase - 1.0) - 0.5) * 12.0 + 0.5, 0.0, 1.0)      # 1 on the light bands
    clumps = fbm(rng, u, v, 6, octaves=4)
    blades = fbm(rng, u, v, 48, octaves=2)
    col = _mix(sec, base, 0.35 + 0.65 * clumps)
    return col * ((1.0 - contrast) + 2.0 * contrast * edge)[..., None] * (0.88 + 0.24 * blades)[..., None]


PATTERNS = {"solid": _solid, "noise": _noise, "stripes": _stripes, "bricks": _bricks, "tiles": _tiles,
            "windows": _windows, "asphalt": _asphalt, "foliage": _foliage, "water": _water, "mown": _mown}
assert set(PATTERNS) == set(MATERIAL_PATTERNS), "every pattern of scenegen.spec needs a baker"


MIN_TEXTURE_SIZE = 8       # pixels per side: the coarsest lattices of the patterns need this many


def bake_texture(material: Material, size: int = 256) -> np.ndarray:
    """The material's texture tile: (size, size, 3) float32 linear RGB in [0, 1] (see module docstring)."""
    if size < MIN_TEXTURE_SIZE:
        raise ValueError(f"texture size {size} is too small; use {MIN_TEXTURE_SIZE} pixels or more")
    rng = np.random.default_rng(int(material.seed))
    u, v = _grid(size)
    base = np.asarray(material.base_color, dtype=np.float64)
    sec = np.asarray(material.secondary_color, dtype=np.float64)
    image = PATTERNS[material.pattern](material, rng, u, v, base, sec)
    return np.clip(image, 0.0, 1.0).astype(np.float32)
