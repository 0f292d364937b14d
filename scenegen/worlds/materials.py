"""MaterialLibrary: tinted variants of the palette's kinds, seeded from the world's rng, wetted by rain."""

from __future__ import annotations

import dataclasses

import numpy as np

from scenegen.spec import Material, Weather
from scenegen.worlds.palette import CAR_COLOURS_SRGB, KINDS, MaterialKind, srgb_to_linear


def _clip_colour(c) -> tuple[float, float, float]:
    return tuple(float(np.clip(x, 0.0, 1.0)) for x in c)


class MaterialLibrary:
    """Creates materials on demand and remembers them; ``materials`` is what the SceneSpec stores."""

    def __init__(self, rng: np.random.Generator, weather: Weather):
        self.rng = rng
        self.wetness = float(weather.wetness)
        self.materials: dict[str, Material] = {}
        self._variants: dict[str, list[str]] = {}

    def _make(self, name: str, kind: MaterialKind, base_srgb, secondary_srgb, blend_with: str = "") -> Material:
        base = np.array(srgb_to_linear(base_srgb))
        secondary = np.array(srgb_to_linear(secondary_srgb))
        roughness = kind.roughness
        if kind.wet and self.wetness > 0.0:
            # wet surfaces: darker (water fills the pores) and much glossier
            base = base * (1.0 - 0.35 * self.wetness)
            secondary = secondary * (1.0 - 0.35 * self.wetness)
            roughness = roughness * (1.0 - 0.75 * self.wetness)
        material = Material(name=name, pattern=kind.pattern, base_color=_clip_colour(base),
                            secondary_color=_clip_colour(secondary), tile_m=kind.tile_m,
                            roughness=float(max(roughness, 0.03)), metallic=kind.metallic,
                            params=dict(kind.params), seed=int(self.rng.integers(0, 2**31 - 1)), blend_with=blend_with)
        self.materials[name] = material
        return material

    def variants(self, kind_name: str, count: int = 3, tile_range: tuple[float, float] | None = None) -> list[str]:
        """Names of ``count`` tinted variants of a kind (created on first use; later calls reuse them).

        tile_range: draw each variant's tile size from this range (facades: the storey height varies).
        A kind with a partner kind blends into the partner's variants (variant k into partner k mod n).
        """
        if kind_name in self._variants:
            return self._variants[kind_name]
        kind = KINDS[kind_name]
        partners = self.variants(kind.partner, count) if kind.partner else []
        names = []
        for k in range(count):
            # brightness and hue jitter, the same factor for both colours so the pattern keeps its contrast
            factor = 1.0 + kind.tint * self.rng.uniform(-1.0, 1.0, 3) * np.array([1.0, 0.8, 1.0])
            factor *= 1.0 + kind.tint * self.rng.uniform(-1.0, 1.0)
            if k == 0:
                factor = np.ones(3)
            base = np.clip(np.array(kind.base_srgb) * factor, 0.0, 1.0)
            secondary = np.clip(np.array(kind.secondary_srgb) * factor, 0.0, 1.0)
            name = f"{kind_name}_{k}"
            tile = kind.tile_m if tile_range is None else float(self.rng.uniform(*tile_range))
            self._make(name, dataclasses.replace(kind, tile_m=tile), base, secondary,
                       partners[k % len(partners)] if partners else "")
            names.append(name)
        self._variants[kind_name] = names
        return names

    def pick(self, kind_name: str, rng: np.random.Generator, count: int = 3) -> str:
        """One of the kind's variants, chosen by rng."""
        names = self.variants(kind_name, count)
        return names[int(rng.integers(len(names)))]

    def plain(self, name: str) -> str:
        """A plain ('solid') material in the base colour of material ``name``, same tile size: the wall
        between the windows of a façade, for the relief that stands out of it."""
        plain_name = f"{name}_plain"
        if plain_name not in self.materials:
            m = self.materials[name]
            self.materials[plain_name] = Material(name=plain_name, pattern="solid", base_color=m.base_color,
                                                  tile_m=m.tile_m, roughness=m.roughness, metallic=m.metallic,
                                                  params={"grain": 0.08}, seed=int(self.rng.integers(0, 2**31 - 1)))
        return plain_name

    def get(self, name: str) -> Material:
        return self.materials[name]

    def car_paints(self) -> list[str]:
        """One material per car colour (picked from a fixed list of common colours)."""
        if "car_paint" in self._variants:
            return self._variants["car_paint"]
        kind = KINDS["car_paint"]
        names = []
        for k, colour in enumerate(CAR_COLOURS_SRGB):
            name = f"car_paint_{k}"
            self._make(name, kind, colour, np.array(colour) * 0.8)
            names.append(name)
        self._variants["car_paint"] = names
        return names
