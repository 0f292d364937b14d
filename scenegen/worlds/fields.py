"""One farmed field: its ground cut from the terrain with large-scale variation, and what grows or lies on it
(crop rows with relief, tramlines, tyre tracks, puddles, an orchard's trees, a combine at work).

Crops and their share of the fields: arable crops dominate, then grassland (meadow, pasture, mown hay),
then maize with real row relief, orchards. Every crop blends into its palette partner (drier, sparser,
wetter) over patches covering ``COVERAGE`` of the field.
"""

from __future__ import annotations

import numpy as np

from scenegen.worlds.assembly import Assembler
from scenegen.worlds.ground import GroundVariation, draped_disc, field_lines, grass_relief, row_canopy, wandering_path
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.noise import NoiseField
from scenegen.worlds.parts import concat_parts
from scenegen.worlds.props import straight_strips, wheel_ruts
from scenegen.worlds.terrain import Terrain
from scenegen.worlds.vegetation import add_trees

CROPS = ("wheat", "ploughed", "green_crop", "rapeseed", "stubble", "meadow", "grass", "hay_meadow", "maize", "orchard")
# how often each crop is sown, per landscape: arable farmland, grassland (pasture, woodland and forest clearings),
# or a park's meadows (mown grass and long meadow, nothing ploughed)
CROP_WEIGHTS = {"arable": np.array([3, 2, 2, 1, 2, 3, 3, 2, 1.5, 0.6], dtype=np.float64),
                "grassland": np.array([0.4, 0.2, 0.2, 0.0, 0.3, 4, 4, 3, 0.4, 0.4], dtype=np.float64),
                "parkland": np.array([0, 0, 0, 0, 0, 3, 5, 2, 0, 0.2], dtype=np.float64)}
LANDSCAPES = ("arable", "pasture", "woodland", "parkland", "forest", "construction")
# (low, high) share of a field covered by its partner material, per crop
COVERAGE = {"wheat": (0.05, 0.35), "ploughed": (0.05, 0.4), "green_crop": (0.05, 0.3), "rapeseed": (0.03, 0.2),
            "stubble": (0.1, 0.5), "meadow": (0.1, 0.5), "grass": (0.05, 0.45), "hay_meadow": (0.05, 0.35),
            "maize": (0.05, 0.3), "orchard": (0.1, 0.4)}
GROUND_OF = {"maize": "soil_bare", "orchard": "grass"}      # what lies under a canopy crop
TRAMLINE_CROPS = ("wheat", "green_crop", "rapeseed", "stubble")
TYRE_TRACK_CROPS = ("meadow", "grass", "hay_meadow", "stubble", "ploughed")


def choose_landscape(rng: np.random.Generator, pasture_probability: float, woodland_probability: float,
                     parkland_probability: float = 0.0, forest_probability: float = 0.0,
                     construction_probability: float = 0.0) -> str:
    """One of LANDSCAPES (one draw, whatever the probabilities; arable takes what the others leave)."""
    u = rng.random()
    bound = 0.0
    for name, p in (("woodland", woodland_probability), ("pasture", pasture_probability),
                    ("parkland", parkland_probability), ("forest", forest_probability),
                    ("construction", construction_probability)):
        bound += p
        if u < bound:
            return name
    return "arable"


def choose_crop(rng: np.random.Generator, landscape: str) -> str:
    weights = CROP_WEIGHTS[landscape if landscape in CROP_WEIGHTS else "grassland"]
    return CROPS[int(rng.choice(len(CROPS), p=weights / weights.sum()))]


def add_field(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain,
              variation: GroundVariation, index: int, rect, quad_mask: np.ndarray, crop: str) -> dict:
    """The ground piece of field ``index`` (the quads of quad_mask) and its crop; returns what was added
    ({'crop', 'angle', 'material', ...}) for the world's record and its points of interest."""
    aligned = rng.random() < 0.75 or crop == "maize"
    angle = float(rng.integers(0, 2) * np.pi / 2 + (rng.normal(0, 0.05) if crop != "maize" else 0.0)) if aligned \
        else float(rng.uniform(0, np.pi))
    ground_kind = GROUND_OF.get(crop, crop)
    material = lib.pick(ground_kind, rng)
    piece = terrain.piece(quad_mask, lib.get(material).tile_m, angle)
    weights = variation.pattern(rng, rng.uniform(*COVERAGE[crop]))
    piece = piece.with_weights(weights(piece.vertices[:, :2]))
    asm.add("field", material, piece, name=f"field_{index:03d}")
    info = {"crop": crop, "angle": angle, "material": material, "weights": weights}
    x0, y0, x1, y1 = rect
    if crop == "maize":
        stand = lib.pick("maize", rng, 2)
        along_x = abs(np.cos(angle)) > 0.5
        height = rng.uniform(1.6, 2.6)
        asm.add("crop", stand, row_canopy(terrain, rect, along_x, 0.75, height, rng.uniform(0.35, 0.6),
                                         lib.get(stand).tile_m), name=f"crop_{index:03d}")
    elif crop == "orchard":
        spacing = (rng.uniform(5.0, 7.0), rng.uniform(3.5, 5.0))
        xs = np.arange(x0 + 3.0, x1 - 2.0, spacing[0])
        ys = np.arange(y0 + 3.0, y1 - 2.0, spacing[1])
        pts = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2) + rng.normal(0, 0.15, (len(xs) * len(ys), 2))
        pts = pts[rng.random(len(pts)) < 0.93]                        # a missing tree here and there
        add_trees(asm, lib, rng, terrain, pts, ["fruit"] * len(pts), rng.uniform(0.7, 1.2, len(pts)))
        info["trees"] = len(pts)
    if crop in TRAMLINE_CROPS and rng.random() < 0.75:
        lines = field_lines(rect, angle, rng.uniform(18.0, 24.0), (-0.9, 0.9), 6.0, rng)
        if lines:
            track = lib.pick("tyre_track", rng, 2)
            a = np.concatenate([line[:-1] for line in lines])
            b = np.concatenate([line[1:] for line in lines])
            asm.add("tramline", track, straight_strips(terrain, a, b, 0.45, 0.03, lib.get(track).tile_m, step=2.0))
    if crop in TYRE_TRACK_CROPS and rng.random() < 0.45:
        track = lib.pick("tyre_track", rng, 2)
        path = wandering_path(rng, rect, 4.0, bends=int(rng.integers(1, 4)))
        asm.add("tyre_track", track, wheel_ruts(terrain, path, lib.get(track).tile_m))
    if crop in ("ploughed", "stubble", "maize") and rng.random() < 0.5:
        _puddles(asm, lib, rng, terrain, rect, int(rng.integers(1, 4)))
    return info


def add_grass_relief(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, rect,
                     info: dict, centre: np.ndarray, radius: float) -> None:
    """Uneven pasture near the point of interest, where orbits fly low (scenegen.worlds.ground.grass_relief)
    on a grassland field described by add_field's ``info``."""
    bumps = NoiseField(rng, 2000.0, rng.uniform(1.5, 3.0), octaves=2)
    material = info["material"]
    part = grass_relief(terrain, rect, centre, radius, lib.get(material).tile_m, info["angle"], info["weights"],
                        bumps, rng.uniform(0.12, 0.25))
    asm.add("grass", material, part)


def _puddles(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, rect, count: int) -> None:
    """Wet patches in the lowest spots of a field (where water gathers): dark, glossy soil."""
    x0, y0, x1, y1 = rect
    cand = rng.uniform([x0 + 8, y0 + 8], [x1 - 8, y1 - 8], (60, 2)) if x1 - x0 > 20 and y1 - y0 > 20 else np.zeros((0, 2))
    if len(cand) == 0:
        return
    lowest = cand[np.argsort(terrain.height_at(cand))[:count]]
    wet = lib.pick("soil_wet", rng, 2)
    discs = [draped_disc(terrain, rng, c, rng.uniform(2.5, 7.0), 0.02, lib.get(wet).tile_m) for c in lowest]
    asm.add("wet_patch", wet, concat_parts(discs))
