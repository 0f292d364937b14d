"""Variants of a world: the same layout seed under other sun, sky, haze or rain, or with buildings removed.

Weather and time of day go through the WorldConfig ranges the environment is drawn from: the
environment has its own child generator (scenegen/worlds/seeding.py) and draws every number whatever
the branch, so pinning a range or a probability changes the sky and never the layout. Building removal
is an edit of the generated SceneSpec applied after the flight is planned (render/pipeline.py), so the
variant flies exactly the trajectory of the unchanged world.
"""

from __future__ import annotations

import hashlib
import json
import zlib
from dataclasses import dataclass

import numpy as np

from scenegen.dataset.buildings import remove_buildings
from scenegen.spec import SceneSpec


def world_overrides(changes: dict) -> dict:
    """WorldConfig settings that realise a variant's weather and time-of-day changes."""
    out = {}
    for key in ("sun_elevation_deg", "sun_azimuth_deg"):
        if key in changes:
            out[key] = list(changes[key])
    if changes.get("sky") == "overcast":
        out["overcast_probability"] = 1.0
    elif changes.get("sky") == "clear":
        out["overcast_probability"] = 0.0
        out["rain_probability"] = 0.0          # rain would bring clouds back
    if "rain" in changes:
        out["rain_probability"] = 1.0 if changes["rain"] else 0.0
    if "haze_distance_m" in changes:
        d = changes["haze_distance_m"]
        out["haze_probability"] = 1.0 if d > 0 else 0.0
        if d > 0:
            out["haze_distance_m"] = [d, d]
    return out


@dataclass(frozen=True)
class BuildingRemoval:
    """The SceneSpec edit of a variant: remove `share` of the buildings, chosen by `seed`.

    Satisfies the ``edit`` protocol of render.pipeline.prepare: ``apply(spec)`` and ``describe()``.
    """

    share: float
    seed: int

    def apply(self, spec: SceneSpec) -> SceneSpec:
        edited, _, _ = remove_buildings(spec, self.share, np.random.default_rng(self.seed))
        return edited

    def describe(self) -> dict:
        return {"remove_buildings": self.share, "seed": self.seed}


def removal_seed(world_seed: int, variant: str) -> int:
    """The seed that picks which buildings a variant removes: fixed by the world and the variant's name."""
    return int(world_seed) * 2**32 + zlib.crc32(variant.encode())


def geometry_hash(spec: SceneSpec) -> str:
    """sha256 of the static geometry only (every object's name, category, material, vertices, faces, UVs and
    UV faces).

    Unlike SceneSpec.content_hash it leaves out sun, sky, weather, material appearance and settings,
    so worlds that differ only in weather share it.
    """
    h = hashlib.sha256()
    for obj in spec.objects:
        h.update(json.dumps([obj.name, obj.category, obj.material]).encode())
        for arr in (obj.vertices, obj.faces, obj.uvs) + (() if obj.uv_faces is None else (obj.uv_faces,)):
            h.update(str(arr.dtype).encode() + str(arr.shape).encode())
            h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()
