"""SceneSpec -> the dictionary Mitsuba's load_dict takes: meshes from arrays, textured BSDFs, sun, sky, sensors.

Objects that share a material become one Mitsuba mesh (a world has thousands of small objects and
only tens of materials; fewer shapes build and trace faster). Every BSDF is two-sided, as in Cycles.
A material with a ``blend_with`` partner is a blendbsdf of the two, weighted by the mesh attribute
BLEND_ATTRIBUTE (the objects' vertex weights, 0 for objects without), as Cycles' Mix Shader.
Import only after the variant is set (render.mitsuba.engine does both).
"""

from __future__ import annotations

import functools
from typing import Callable

import numpy as np
import mitsuba as mi

from render.mitsuba.camera import principal_point_offsets, sensor_fov_x_deg
from scenegen.camera import Intrinsics
from scenegen.spec import Material, MeshObject, SceneSpec, Sky, Sun
from scenegen.worlds.parts import vertex_normals as area_weighted_normals

TextureBaker = Callable[[Material, int], np.ndarray]
NEAR_CLIP_M = 0.01
FAR_CLIP_M = 1e6
RGB_SENSOR = "sensor_rgb"
DEPTH_SENSOR = "sensor_depth"
BLEND_ATTRIBUTE = "vertex_blend"


def merge_objects(objects: list[MeshObject]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Objects -> one (vertices (N, 3) float64, faces (M, 3) uint32, uvs (N, 2) float32) triangle soup."""
    offsets = np.cumsum([0] + [len(o.vertices) for o in objects[:-1]])
    vertices = np.concatenate([o.vertices for o in objects])
    faces = np.concatenate([o.faces.astype(np.int64) + off for o, off in zip(objects, offsets)])
    uvs = np.concatenate([o.uvs for o in objects])
    return vertices, faces.astype(np.uint32), uvs


def vertex_normals(obj: MeshObject) -> np.ndarray:
    """The object's shading normals, or its area-weighted vertex normals (the face normal for faceted
    meshes, whose vertices belong to one face each): (N, 3) float32."""
    if obj.normals is not None:
        return obj.normals
    return area_weighted_normals(obj.vertices, obj.faces).astype(np.float32)


def merged_weights(objects: list[MeshObject]) -> np.ndarray:
    """The objects' vertex blend weights in merge_objects' vertex order, 0 for objects without: (N,) float32."""
    return np.concatenate([o.weights if o.weights is not None else np.zeros(len(o.vertices), np.float32)
                           for o in objects]).astype(np.float32)


def mesh_from_arrays(name: str, vertices: np.ndarray, faces: np.ndarray, uvs: np.ndarray, bsdf,
                     weights: np.ndarray | None = None, normals: np.ndarray | None = None) -> "mi.Mesh":
    """A Mitsuba mesh filled from arrays (no files), with the given BSDF, optional vertex blend weights and
    optional shading normals (without: flat shading)."""
    props = mi.Properties()
    props["bsdf"] = bsdf
    mesh = mi.Mesh(name, len(vertices), len(faces), props, has_vertex_normals=normals is not None,
                   has_vertex_texcoords=True)
    if weights is not None:
        mesh.add_attribute(BLEND_ATTRIBUTE, 1, np.ascontiguousarray(weights, dtype=np.float32).tolist())
    params = mi.traverse(mesh)
    # The buffers' own types: mi.Float in the llvm variants, a dynamic scalar array in scalar_rgb.
    buffers = [("vertex_positions", vertices, np.float32), ("faces", faces, np.uint32), ("vertex_texcoords", uvs, np.float32)]
    if normals is not None:
        buffers.append(("vertex_normals", normals, np.float32))
    for key, array, dtype in buffers:
        params[key] = type(params[key])(np.ascontiguousarray(array, dtype=dtype).ravel())
    params.update()
    return mesh


def texture_for_mitsuba(texture: np.ndarray) -> np.ndarray:
    """Baked texture (S, S, 3|4) -> Mitsuba bitmap data (S, S, 3). Both put v = 0 in row 0 (scenegen.textures'
    convention; Mitsuba's bitmap looks up row floor(v * S)), so the rows stay in order."""
    tex = np.asarray(texture, dtype=np.float32)
    if tex.ndim != 3 or tex.shape[2] not in (3, 4):
        raise ValueError(f"a baked texture must be (H, W, 3) or (H, W, 4), got {tex.shape}")
    return np.ascontiguousarray(tex[:, :, :3])


def bsdf_dict(material: Material, texture: np.ndarray, partner: Material | None = None,
              partner_texture: np.ndarray | None = None) -> dict:
    """Two-sided principled BSDF whose base colour is the baked texture, tiled (repeat) by the UVs; with a
    partner, a blendbsdf of both weighted by the mesh attribute BLEND_ATTRIBUTE.

    Rain is already in the SceneSpec's materials (darker, glossier), exactly as Cycles reads them.
    """
    if partner is not None:
        return {"type": "blendbsdf", "weight": {"type": "mesh_attribute", "name": BLEND_ATTRIBUTE},
                "bsdf_0": bsdf_dict(material, texture), "bsdf_1": bsdf_dict(partner, partner_texture)}
    return {
        "type": "twosided",
        "material": {
            "type": "principled",
            "base_color": {"type": "bitmap",
                           "data": mi.TensorXf(texture_for_mitsuba(texture)),
                           "raw": True,
                           "filter_type": "bilinear", "wrap_mode": "repeat"},
            "roughness": float(material.roughness),
            "metallic": float(material.metallic),
        },
    }


def sun_dict(sun: Sun) -> dict:
    """The sun as a directional emitter: irradiance strength * colour (W/m², as Blender's sun strength)."""
    return {"type": "directional", "direction": (-sun.direction()).tolist(),
            "irradiance": {"type": "rgb", "value": (sun.strength * np.asarray(sun.color)).tolist()}}


# Cosine-weighted mean radiance of Mitsuba 3.9's clear sunsky dome (turbidity 2.5, sun at 45 degrees),
# for Mitsuba builds without the sunsky plugin: a uniform dome of it lights level ground as much.
CLEAR_SKY_FALLBACK_RGB = (0.046, 0.075, 0.131)


@functools.lru_cache(maxsize=None)
def has_sunsky(variant: str) -> bool:
    """True if this Mitsuba build has the sunsky emitter (it came with Mitsuba 3.6)."""
    try:
        mi.load_dict({"type": "sunsky", "sun_direction": [0.0, 0.0, 1.0]})
    except RuntimeError:
        return False
    return True


def sky_dict(sky: Sky, sun: Sun) -> dict:
    """'clear': Mitsuba's Hosek-Wilkie sunsky without its own sun disc (the directional emitter is the sun);
    a uniform dome of CLEAR_SKY_FALLBACK_RGB where the plugin is missing. 'overcast': a uniform dome of
    overcast_color * strength. Mitsuba's sunsky has +z as zenith, as our world."""
    if sky.kind == "clear" and not has_sunsky(mi.variant()):
        return {"type": "constant",
                "radiance": {"type": "rgb", "value": (sky.strength * np.asarray(CLEAR_SKY_FALLBACK_RGB)).tolist()}}
    if sky.kind == "clear":
        return {"type": "sunsky", "sun_direction": sun.direction().tolist(), "turbidity": float(sky.turbidity),
                "sun_scale": 0.0, "sky_scale": float(sky.strength)}
    if sky.kind == "overcast":
        return {"type": "constant",
                "radiance": {"type": "rgb", "value": (sky.strength * np.asarray(sky.overcast_color)).tolist()}}
    raise ValueError(f"unknown sky kind {sky.kind!r}; expected 'clear' or 'overcast'")


def sensor_dict(intr: Intrinsics, pixel_filter: str, sampler: dict) -> dict:
    """A perspective sensor with exactly the pinhole intrinsics (square pixels; see render.mitsuba.camera)."""
    ppx, ppy = principal_point_offsets(intr)
    return {
        "type": "perspective", "fov": sensor_fov_x_deg(intr), "fov_axis": "x",
        "principal_point_offset_x": ppx, "principal_point_offset_y": ppy,
        "near_clip": NEAR_CLIP_M, "far_clip": FAR_CLIP_M,
        "film": {"type": "hdrfilm", "width": intr.width, "height": intr.height, "pixel_format": "rgb",
                 "rfilter": {"type": pixel_filter}},
        "sampler": sampler,
    }


def scene_dict(spec: SceneSpec, intr: Intrinsics, samples: int, texture_size: int, bake: TextureBaker) -> dict:
    """The whole world for mi.load_dict, with two sensors sharing the camera model:

    RGB_SENSOR: `samples` random samples per pixel, Gaussian pixel filter (antialiased colour);
    DEPTH_SENSOR: one sample exactly at each pixel centre (stratified, no jitter), box filter, so the
    depth AOV is the depth of the pixel-centre ray and not a blend across an edge.
    """
    missing = sorted({o.material for o in spec.objects} - set(spec.materials))
    if missing:
        raise ValueError(f"scene objects use materials that the SceneSpec lacks: {missing}")
    scene: dict = {"type": "scene"}
    by_material: dict[str, list[MeshObject]] = {}
    for obj in spec.objects:
        if len(obj.faces):      # Mitsuba keeps UVs per vertex: a faceted mesh's corners become vertices
            by_material.setdefault(obj.material, []).append(obj.unshared())
    baked = functools.lru_cache(maxsize=None)(lambda name: bake(spec.materials[name], texture_size))
    for i, (mat_name, objects) in enumerate(sorted(by_material.items())):
        material = spec.materials[mat_name]
        partner = spec.materials.get(material.blend_with) if material.blend_with else None
        if material.blend_with and partner is None:
            raise ValueError(f"material {mat_name!r} blends with {material.blend_with!r}, which the SceneSpec lacks")
        bsdf = mi.load_dict(bsdf_dict(material, baked(mat_name), partner, baked(partner.name) if partner else None))
        vertices, faces, uvs = merge_objects(objects)
        weights = merged_weights(objects) if partner is not None else None
        # shading normals where an object has them (the rest of the group: its own vertex normals)
        normals = np.concatenate([vertex_normals(o) for o in objects]) if any(o.normals is not None for o in objects) else None
        scene[f"mesh_{i:04d}"] = mesh_from_arrays(f"mesh_{mat_name}", vertices, faces, uvs, bsdf, weights, normals)
    scene["sun"] = sun_dict(spec.sun)
    scene["sky"] = sky_dict(spec.sky, spec.sun)
    scene[RGB_SENSOR] = sensor_dict(intr, "gaussian", {"type": "independent", "sample_count": max(int(samples), 1)})
    scene[DEPTH_SENSOR] = sensor_dict(intr, "box", {"type": "stratified", "sample_count": 1, "jitter": False})
    return scene
