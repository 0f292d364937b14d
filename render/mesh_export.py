"""The world as a binary glTF (scene.glb): the exact rendered geometry, world frame, metres, textured.

glTF is Y-up by convention; we write the world's Z-up coordinates unchanged (as BlenderProc and most
photogrammetry tools do), so that a ray cast of the file reproduces the stored depth exactly. Viewers
that assume Y-up show the world lying on its side; the metadata says so.
"""

from __future__ import annotations

from pathlib import Path

import trimesh
from PIL import Image

from render.images import linear_to_srgb, to_uint8
from scenegen.atomic import atomic_write_bytes
from scenegen.spec import SceneSpec
from scenegen.textures import bake_texture


def spec_to_textured_scene(spec: SceneSpec, texture_size: int = 64) -> trimesh.Scene:
    textures = {}
    scene = trimesh.Scene()
    for obj in spec.objects:
        obj = obj.unshared()         # glTF keeps UVs per vertex
        mat = spec.materials[obj.material]
        if obj.material not in textures:
            rgb = to_uint8(linear_to_srgb(bake_texture(mat, texture_size)))
            textures[obj.material] = trimesh.visual.material.PBRMaterial(
                name=mat.name, baseColorTexture=Image.fromarray(rgb), roughnessFactor=mat.roughness,
                metallicFactor=mat.metallic)
        visual = trimesh.visual.TextureVisuals(uv=obj.uvs, material=textures[obj.material])
        mesh = trimesh.Trimesh(obj.vertices, obj.faces, visual=visual, process=False)
        scene.add_geometry(mesh, node_name=obj.name, geom_name=obj.name)
    scene.metadata["up_axis"] = "Z (world frame of the project; not glTF's Y-up)"
    return scene


def export_glb(spec: SceneSpec, path: str | Path, texture_size: int = 64) -> Path:
    """Write spec as a .glb at path (atomically)."""
    path = Path(path)
    data = spec_to_textured_scene(spec, texture_size).export(file_type="glb")
    atomic_write_bytes(path, data)
    return path


def load_glb_mesh(path: str | Path) -> trimesh.Trimesh:
    """A .glb written by export_glb as one mesh in world coordinates (for ray casting)."""
    return trimesh.load(path, force="scene", process=False).to_geometry()
