"""The last step shared by both worlds: objects, height grid, point of interest and settings into a SceneSpec."""

from __future__ import annotations

import numpy as np

from scenegen.spec import SceneSpec, Sky, Sun, Weather
from scenegen.worlds.assembly import Assembler
from scenegen.worlds.config import WorldConfig, recorded_settings
from scenegen.worlds.heights import height_grid
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.terrain import Terrain


def finish_world(kind: str, asm: Assembler, lib: MaterialLibrary, terrain: Terrain, cfg: WorldConfig,
                 sun: Sun, sky: Sky, weather: Weather, poi_xy: np.ndarray,
                 flight_paths: list[np.ndarray], poi_kind: str) -> SceneSpec:
    """Merge the parts, rasterise the height grid and fill every SceneSpec field (the caller sets the seed)."""
    objects = asm.objects()
    used = {o.material for o in objects}
    used |= {lib.materials[name].blend_with for name in used} - {""}
    materials = {name: m for name, m in lib.materials.items() if name in used}
    half = cfg.size_m / 2.0
    extent = (-half, -half, half, half)
    heights = height_grid(objects, extent, cfg.height_cell_m)
    poi_xy = np.asarray(poi_xy, dtype=np.float64)
    poi = (float(poi_xy[0]), float(poi_xy[1]), float(terrain.height_at(poi_xy)))
    return SceneSpec(kind=kind, seed=0, extent=extent, poi=poi, objects=objects, materials=materials,
                     sun=sun, sky=sky, weather=weather, heights=heights,
                     flight_paths=[np.asarray(p, dtype=np.float64) for p in flight_paths],
                     settings=recorded_settings(cfg), poi_kind=poi_kind)
