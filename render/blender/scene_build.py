"""Builds a whole SceneSpec into the current (empty) Blender scene: materials, meshes, sun, sky."""

from __future__ import annotations

from render.blender.materials import TextureBaker, create_material
from render.blender.meshes import create_mesh_object
from render.blender.world import create_sun, create_world
from scenegen.spec import SceneSpec


def build_scene(scene, spec: SceneSpec, texture_size: int, bake_texture: TextureBaker) -> dict:
    """Add every object of spec with its material, the sun and the world; returns object counts."""
    used = sorted({obj.material for obj in spec.objects})
    partners = sorted({spec.materials[n].blend_with for n in used if n in spec.materials} - {""})
    missing = [name for name in used + partners if name not in spec.materials]
    if missing:
        raise ValueError(f"scene objects use materials that the SceneSpec lacks: {missing}")
    textures = {name: bake_texture(spec.materials[name], texture_size) for name in sorted(set(used) | set(partners))}
    materials = {}
    for name in used:
        # Rain is already in the materials (darker, glossier: scenegen.worlds.materials), not applied here.
        material = spec.materials[name]
        partner = spec.materials[material.blend_with] if material.blend_with else None
        materials[name] = create_material(material, textures[name], partner,
                                          textures[material.blend_with] if partner else None)
    for obj in spec.objects:
        if len(obj.faces):
            create_mesh_object(scene, obj, materials[obj.material])
    create_sun(scene, spec.sun)
    create_world(scene, spec.sky, spec.sun)
    return {"objects": len(spec.objects), "materials": len(materials), "triangles": spec.triangle_count()}
