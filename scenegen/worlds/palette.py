"""The material kinds of both worlds (pattern, colours, tile size, roughness), written in sRGB for readability."""

from __future__ import annotations

from dataclasses import dataclass, field


def srgb_to_linear(c: tuple[float, float, float]) -> tuple[float, float, float]:
    """sRGB-encoded colour in [0, 1] -> linear RGB (the IEC 61966-2-1 transfer curve)."""
    out = []
    for x in c:
        out.append(x / 12.92 if x <= 0.04045 else ((x + 0.055) / 1.055) ** 2.4)
    return (out[0], out[1], out[2])


@dataclass(frozen=True)
class MaterialKind:
    """A family of materials: variants are tinted copies. ``wet`` kinds get glossier and darker in rain."""

    pattern: str
    base_srgb: tuple[float, float, float]
    secondary_srgb: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tile_m: float = 4.0
    roughness: float = 0.8
    metallic: float = 0.0
    params: dict[str, float] = field(default_factory=dict)
    wet: bool = False
    tint: float = 0.12             # relative colour variation between variants
    partner: str = ""              # kind blended in by vertex weights (drier, barer, worn, another hue)


KINDS: dict[str, MaterialKind] = {
    # ground: each grassland and crop kind blends into a drier, barer or wetter partner across a field. The
    # noise of a ground texture is fine (cells of 1 m or less) so that no tile-sized blotch repeats across
    # a field: the variation above a few metres comes from those blends (scenegen.worlds.ground).
    "grass": MaterialKind("noise", (0.40, 0.56, 0.22), (0.27, 0.42, 0.13), 10.0, 0.9, params={"cells": 9, "contrast": 1.0}, partner="grass_dry"),
    "grass_dry": MaterialKind("noise", (0.55, 0.53, 0.30), (0.40, 0.40, 0.20), 8.0, 0.95, params={"cells": 10, "contrast": 1.3}),
    "meadow": MaterialKind("noise", (0.47, 0.58, 0.26), (0.31, 0.44, 0.16), 12.0, 0.9, params={"cells": 10, "contrast": 1.2}, partner="meadow_dry"),
    "meadow_dry": MaterialKind("noise", (0.60, 0.56, 0.34), (0.42, 0.44, 0.22), 10.0, 0.95, params={"cells": 12, "contrast": 1.4}),
    "lawn": MaterialKind("mown", (0.42, 0.61, 0.22), (0.28, 0.45, 0.13), 5.0, 0.85, params={"bands": 2, "contrast": 0.10}, partner="lawn_worn"),
    "lawn_worn": MaterialKind("noise", (0.52, 0.52, 0.30), (0.38, 0.40, 0.20), 6.0, 0.9, params={"cells": 10, "contrast": 1.3}),
    "hay_meadow": MaterialKind("mown", (0.50, 0.62, 0.26), (0.36, 0.50, 0.18), 14.0, 0.9, params={"bands": 4, "contrast": 0.09}, partner="grass_dry"),
    "forest_floor": MaterialKind("noise", (0.22, 0.27, 0.12), (0.13, 0.18, 0.07), 10.0, 0.95, params={"cells": 10, "contrast": 1.0}, partner="leaf_litter"),
    "leaf_litter": MaterialKind("noise", (0.42, 0.32, 0.18), (0.26, 0.20, 0.12), 8.0, 0.95, params={"cells": 12, "contrast": 1.3}),
    "wheat": MaterialKind("stripes", (0.80, 0.68, 0.36), (0.66, 0.54, 0.28), 4.0, 0.85, params={"rows": 10, "soil": 0.15}, partner="wheat_sparse"),
    "wheat_sparse": MaterialKind("stripes", (0.66, 0.62, 0.34), (0.50, 0.40, 0.26), 4.0, 0.9, params={"rows": 10, "soil": 0.5}),
    "ploughed": MaterialKind("stripes", (0.45, 0.34, 0.23), (0.30, 0.22, 0.15), 4.0, 0.95, params={"rows": 8, "soil": 0.6}, partner="soil_wet"),
    "green_crop": MaterialKind("stripes", (0.34, 0.55, 0.22), (0.40, 0.32, 0.22), 4.0, 0.85, params={"rows": 8, "soil": 0.45}, partner="crop_sparse"),
    "crop_sparse": MaterialKind("stripes", (0.40, 0.50, 0.24), (0.46, 0.38, 0.26), 4.0, 0.9, params={"rows": 8, "soil": 0.7}),
    "rapeseed": MaterialKind("stripes", (0.88, 0.80, 0.20), (0.55, 0.60, 0.20), 4.0, 0.8, params={"rows": 10, "soil": 0.15}, partner="crop_sparse"),
    "stubble": MaterialKind("stripes", (0.76, 0.68, 0.45), (0.60, 0.51, 0.33), 3.0, 0.9, params={"rows": 12, "soil": 0.25}, partner="soil_bare"),
    "maize": MaterialKind("foliage", (0.30, 0.46, 0.17), (0.12, 0.22, 0.07), 1.5, 0.8, params={"clumps": 12}, tint=0.1),
    "soil_bare": MaterialKind("noise", (0.50, 0.40, 0.28), (0.36, 0.28, 0.19), 8.0, 0.95, params={"cells": 12, "contrast": 1.2}, wet=True),
    "soil_wet": MaterialKind("noise", (0.30, 0.24, 0.17), (0.22, 0.18, 0.13), 6.0, 0.35, params={"cells": 10, "contrast": 1.0}, tint=0.08),
    "tyre_track": MaterialKind("noise", (0.36, 0.34, 0.22), (0.26, 0.24, 0.16), 4.0, 0.8, params={"cells": 12, "contrast": 1.2}),
    "gravel": MaterialKind("noise", (0.58, 0.55, 0.50), (0.42, 0.40, 0.36), 4.0, 0.9, params={"cells": 24, "contrast": 1.5}, wet=True, partner="gravel_worn"),
    "gravel_worn": MaterialKind("noise", (0.46, 0.46, 0.34), (0.34, 0.36, 0.24), 4.0, 0.9, params={"cells": 16, "contrast": 1.3}),
    "dirt_track": MaterialKind("noise", (0.55, 0.45, 0.33), (0.40, 0.32, 0.23), 6.0, 0.95, params={"cells": 12, "contrast": 1.3}, wet=True, partner="track_grass"),
    "track_grass": MaterialKind("noise", (0.40, 0.46, 0.24), (0.36, 0.34, 0.22), 6.0, 0.9, params={"cells": 12, "contrast": 1.4}),
    "asphalt": MaterialKind("asphalt", (0.24, 0.24, 0.25), (0.36, 0.36, 0.36), 5.0, 0.7, params={"grain": 0.18}, wet=True, tint=0.05, partner="asphalt_patched"),
    "asphalt_patched": MaterialKind("asphalt", (0.17, 0.17, 0.18), (0.28, 0.28, 0.28), 3.0, 0.65, params={"grain": 0.12}, wet=True, tint=0.05),
    "marking": MaterialKind("solid", (0.90, 0.90, 0.86), tile_m=2.0, roughness=0.6, params={"grain": 0.12}, wet=True, tint=0.02),
    "sidewalk": MaterialKind("tiles", (0.66, 0.64, 0.60), (0.45, 0.44, 0.42), 2.0, 0.8, params={"count": 4, "grout": 0.06}, wet=True, partner="courtyard"),
    "kerb": MaterialKind("noise", (0.62, 0.61, 0.58), (0.48, 0.48, 0.46), 1.0, 0.8, params={"cells": 8, "contrast": 0.8}, wet=True, tint=0.05),
    "plaza": MaterialKind("tiles", (0.70, 0.62, 0.52), (0.50, 0.46, 0.40), 3.0, 0.75, params={"count": 3, "grout": 0.05}, wet=True),
    "courtyard": MaterialKind("noise", (0.55, 0.54, 0.52), (0.42, 0.42, 0.40), 8.0, 0.85, params={"cells": 12, "contrast": 0.8}, wet=True),
    "sand": MaterialKind("noise", (0.74, 0.64, 0.48), (0.60, 0.50, 0.36), 6.0, 0.95, params={"cells": 14, "contrast": 1.1}),
    # a construction site (scenegen.worlds.construction): graded earth greyer than a field's soil (the caliterra
    # survey's ground has a chroma of about 7), compacted haul roads paler than it, darker loose spoil; their noise
    # varies at 1-2 m (what a pixel of the training scale still sees) over large tiles (no visible repetition)
    "site_earth": MaterialKind("noise", (0.41, 0.37, 0.32), (0.26, 0.235, 0.205), 30.0, 0.95, params={"cells": 15, "contrast": 1.2}, wet=True, tint=0.08, partner="site_grass"),
    "site_grass": MaterialKind("noise", (0.36, 0.36, 0.27), (0.26, 0.27, 0.19), 30.0, 0.9, params={"cells": 15, "contrast": 1.1}, tint=0.08),
    "haul_road": MaterialKind("noise", (0.66, 0.62, 0.55), (0.52, 0.49, 0.43), 20.0, 0.95, params={"cells": 10, "contrast": 1.3}, wet=True, tint=0.06, partner="site_earth"),
    "spoil": MaterialKind("noise", (0.40, 0.35, 0.29), (0.28, 0.25, 0.21), 5.0, 0.95, params={"cells": 16, "contrast": 1.4}, wet=True, tint=0.08, partner="site_earth"),
    "water": MaterialKind("water", (0.10, 0.20, 0.22), (0.20, 0.32, 0.33), 8.0, 0.05, params={"ripples": 6}, tint=0.06),
    "pool_water": MaterialKind("water", (0.20, 0.55, 0.65), (0.35, 0.70, 0.78), 3.0, 0.05, params={"ripples": 4}, tint=0.05),
    # the far landscape around the world (scenegen.worlds.horizon): fields blending into forest
    "distant_fields": MaterialKind("noise", (0.46, 0.52, 0.26), (0.36, 0.40, 0.20), 40.0, 0.9, params={"cells": 6, "contrast": 1.3}, partner="distant_forest"),
    "distant_town": MaterialKind("noise", (0.56, 0.54, 0.50), (0.36, 0.35, 0.34), 50.0, 0.85, params={"cells": 24, "contrast": 1.6}, partner="distant_forest"),
    "distant_forest": MaterialKind("foliage", (0.20, 0.32, 0.12), (0.08, 0.14, 0.05), 12.0, 0.9, params={"clumps": 14}),
    # vegetation: each tree gets its own hue between a kind and its partner
    "leaves": MaterialKind("foliage", (0.31, 0.47, 0.17), (0.13, 0.24, 0.07), 3.0, 0.85, params={"clumps": 8}, tint=0.18, partner="leaves_light"),
    "leaves_light": MaterialKind("foliage", (0.44, 0.56, 0.21), (0.19, 0.30, 0.08), 3.0, 0.85, params={"clumps": 8}, tint=0.15),
    "needles": MaterialKind("foliage", (0.16, 0.28, 0.14), (0.07, 0.14, 0.07), 2.5, 0.85, params={"clumps": 10}, tint=0.12, partner="needles_light"),
    "needles_light": MaterialKind("foliage", (0.22, 0.34, 0.16), (0.09, 0.17, 0.08), 2.5, 0.85, params={"clumps": 10}, tint=0.1),
    "hedge": MaterialKind("foliage", (0.25, 0.38, 0.15), (0.11, 0.20, 0.07), 2.0, 0.9, params={"clumps": 10}, tint=0.12, partner="leaves_light"),
    "bark": MaterialKind("stripes", (0.36, 0.28, 0.20), (0.22, 0.17, 0.12), 1.0, 0.95, params={"rows": 6, "soil": 0.5, "vertical": 1}),
    "birch_bark": MaterialKind("stripes", (0.85, 0.84, 0.80), (0.25, 0.24, 0.22), 1.0, 0.8, params={"rows": 3, "soil": 0.15}),
    "hay": MaterialKind("noise", (0.80, 0.70, 0.40), (0.62, 0.52, 0.28), 1.0, 0.9, params={"cells": 12, "contrast": 1.2}),
    "bale_wrap": MaterialKind("solid", (0.85, 0.86, 0.84), tile_m=2.0, roughness=0.3, params={"grain": 0.08}, tint=0.05),
    # buildings
    "plaster": MaterialKind("solid", (0.85, 0.80, 0.70), tile_m=3.0, roughness=0.85, params={"grain": 0.1}, tint=0.15),
    "brick": MaterialKind("bricks", (0.62, 0.30, 0.20), (0.78, 0.74, 0.68), 1.2, 0.85, params={"rows": 16, "cols": 5, "mortar": 0.1}),
    "house_facade": MaterialKind("windows", (0.86, 0.81, 0.72), (0.14, 0.17, 0.22), 5.6, 0.85,
                                 params={"cols": 2, "rows": 2, "width": 0.38, "height": 0.45, "lit": 0.05}, tint=0.15),
    "house_brick": MaterialKind("windows", (0.58, 0.32, 0.22), (0.14, 0.17, 0.22), 5.6, 0.85,
                                params={"cols": 2, "rows": 2, "width": 0.38, "height": 0.45, "lit": 0.05}, tint=0.12),
    "planks": MaterialKind("stripes", (0.50, 0.28, 0.18), (0.30, 0.17, 0.11), 2.0, 0.85, params={"rows": 10, "soil": 0.15, "vertical": 1}, tint=0.2),
    "barn_door": MaterialKind("stripes", (0.32, 0.20, 0.14), (0.20, 0.13, 0.09), 2.0, 0.85, params={"rows": 8, "soil": 0.2, "vertical": 1}, tint=0.15),
    "roof_tiles": MaterialKind("bricks", (0.62, 0.26, 0.16), (0.38, 0.16, 0.10), 2.0, 0.7, params={"rows": 8, "cols": 6, "mortar": 0.12}, wet=True, tint=0.18),
    "roof_slate": MaterialKind("tiles", (0.30, 0.31, 0.34), (0.20, 0.20, 0.22), 2.0, 0.6, params={"count": 6, "grout": 0.08}, wet=True),
    "roof_shingles": MaterialKind("bricks", (0.34, 0.32, 0.30), (0.22, 0.21, 0.20), 2.0, 0.8, params={"rows": 10, "cols": 6, "mortar": 0.08}, wet=True, tint=0.2),
    "metal_roof": MaterialKind("stripes", (0.55, 0.57, 0.58), (0.40, 0.42, 0.43), 2.0, 0.55, 0.25, params={"rows": 12, "soil": 0.5}, wet=True, tint=0.15),
    "flat_roof": MaterialKind("noise", (0.48, 0.47, 0.45), (0.34, 0.34, 0.33), 5.0, 0.85, params={"cells": 10, "contrast": 1.0}, wet=True, tint=0.15, partner="roof_stained"),
    "roof_gravel": MaterialKind("noise", (0.60, 0.58, 0.54), (0.44, 0.43, 0.40), 1.5, 0.9, params={"cells": 20, "contrast": 1.6}, wet=True, tint=0.1, partner="roof_stained"),
    "roof_stained": MaterialKind("noise", (0.34, 0.34, 0.32), (0.26, 0.27, 0.25), 4.0, 0.8, params={"cells": 8, "contrast": 1.2}, wet=True),
    "solar": MaterialKind("tiles", (0.05, 0.07, 0.13), (0.45, 0.47, 0.50), 1.0, 0.35, params={"count": 6, "grout": 0.05}, tint=0.05),
    "concrete": MaterialKind("noise", (0.68, 0.67, 0.64), (0.55, 0.55, 0.53), 4.0, 0.85, params={"cells": 6, "contrast": 0.7}, wet=True),
    "stone_wall": MaterialKind("tiles", (0.58, 0.55, 0.50), (0.36, 0.34, 0.30), 1.0, 0.9, params={"count": 3, "grout": 0.12}, tint=0.12),
    "silo_metal": MaterialKind("stripes", (0.72, 0.74, 0.75), (0.55, 0.57, 0.58), 2.0, 0.45, 0.45, params={"rows": 6, "soil": 0.4, "vertical": 1}),
    "facade": MaterialKind("windows", (0.78, 0.74, 0.66), (0.16, 0.20, 0.26), 12.8, 0.7,
                           params={"cols": 4, "rows": 4, "width": 0.5, "height": 0.55, "lit": 0.12}, tint=0.2),
    "glass_facade": MaterialKind("windows", (0.35, 0.40, 0.45), (0.12, 0.18, 0.25), 12.8, 0.25, 0.3,
                                 params={"cols": 4, "rows": 4, "width": 0.85, "height": 0.8, "lit": 0.05}, wet=True, tint=0.15),
    "shopfront": MaterialKind("windows", (0.22, 0.22, 0.24), (0.10, 0.13, 0.17), 6.0, 0.4,
                              params={"cols": 2, "rows": 1, "width": 0.8, "height": 0.7, "lit": 0.3}, tint=0.2),
    "awning": MaterialKind("stripes", (0.62, 0.14, 0.12), (0.85, 0.82, 0.75), 1.2, 0.8, params={"rows": 4, "soil": 0.5, "vertical": 1}, tint=0.35),
    # objects
    "wood": MaterialKind("stripes", (0.52, 0.40, 0.28), (0.38, 0.28, 0.19), 1.0, 0.9, params={"rows": 5, "soil": 0.2}),
    "metal": MaterialKind("solid", (0.42, 0.43, 0.45), tile_m=1.0, roughness=0.4, metallic=0.8, params={"grain": 0.06}),
    "dark_metal": MaterialKind("solid", (0.12, 0.13, 0.13), tile_m=1.0, roughness=0.5, metallic=0.5, params={"grain": 0.06}, tint=0.05),
    "rubber": MaterialKind("solid", (0.05, 0.05, 0.05), tile_m=1.0, roughness=0.8, params={"grain": 0.1}, tint=0.02),
    "car_paint": MaterialKind("solid", (0.60, 0.10, 0.10), tile_m=2.0, roughness=0.3, metallic=0.5, params={"grain": 0.1}, tint=0.0),
    "car_glass": MaterialKind("solid", (0.08, 0.09, 0.11), tile_m=2.0, roughness=0.1, params={"grain": 0.15}, tint=0.05),
    "machine_paint": MaterialKind("solid", (0.20, 0.45, 0.15), tile_m=2.0, roughness=0.4, metallic=0.3, params={"grain": 0.06}, tint=0.1),
    "machine_red": MaterialKind("solid", (0.62, 0.12, 0.08), tile_m=2.0, roughness=0.4, metallic=0.3, params={"grain": 0.06}, tint=0.1),
    "precast": MaterialKind("noise", (0.80, 0.80, 0.78), (0.68, 0.68, 0.66), 2.0, 0.85, params={"cells": 6, "contrast": 0.6}, tint=0.05),
    "site_cabin": MaterialKind("solid", (0.88, 0.88, 0.86), tile_m=2.0, roughness=0.6, params={"grain": 0.05}, tint=0.08),
    "machine_yellow": MaterialKind("solid", (0.86, 0.62, 0.10), tile_m=2.0, roughness=0.45, metallic=0.3, params={"grain": 0.06}, tint=0.08),
    "bin_green": MaterialKind("solid", (0.12, 0.28, 0.16), tile_m=1.0, roughness=0.5, params={"grain": 0.08}, tint=0.2),
}

# Car colours are picked from this list rather than tinted: real car colours cluster.
CAR_COLOURS_SRGB = [
    (0.85, 0.85, 0.85), (0.10, 0.10, 0.11), (0.55, 0.56, 0.58), (0.62, 0.08, 0.08),
    (0.12, 0.20, 0.45), (0.90, 0.88, 0.80), (0.25, 0.30, 0.28), (0.75, 0.55, 0.15),
]
