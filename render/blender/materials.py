"""SceneSpec materials -> Blender materials: the baked texture, tiled by the mesh UVs, into a Principled BSDF.

A material with a ``blend_with`` partner mixes the two BSDFs (Mix Shader) by the mesh's point attribute
BLEND_ATTRIBUTE (the SceneSpec's vertex weights; 0 where a mesh has none), as Mitsuba's blendbsdf does.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from scenegen.spec import Material

TextureBaker = Callable[[Material, int], np.ndarray]
BLEND_ATTRIBUTE = "blend"


def texture_rgba_pixels(texture: np.ndarray) -> np.ndarray:
    """(S, S, 3|4) linear RGB in [0, 1] -> flat float32 RGBA for ``Image.pixels``.

    Row 0 is v = 0, the bottom of texture space, in both scenegen.textures and Blender: no flip.
    """
    tex = np.asarray(texture, dtype=np.float32)
    if tex.ndim != 3 or tex.shape[2] not in (3, 4):
        raise ValueError(f"a baked texture must be (H, W, 3) or (H, W, 4), got {tex.shape}")
    rgba = np.ones(tex.shape[:2] + (4,), dtype=np.float32)
    rgba[..., :3] = tex[..., :3]
    return rgba.ravel()


def create_texture_image(name: str, texture: np.ndarray):
    """A linear float Blender image holding texture (row 0 = v = 0); one image per name (reused)."""
    import bpy

    if name in bpy.data.images:
        return bpy.data.images[name]
    height, width = np.asarray(texture).shape[:2]
    image = bpy.data.images.new(name, width, height, alpha=False, float_buffer=True)
    image.colorspace_settings.name = "Linear Rec.709"
    # Not packed: Cycles reads a generated image's pixels from memory as they are, and packing encoded
    # every texture as a file (5.7 ms an image, ~0.6 s of a world's ~100; renders byte-identical without).
    image.pixels.foreach_set(texture_rgba_pixels(texture))
    return image


def _textured_bsdf(nodes, links, coords, material: Material, texture: np.ndarray):
    """UV -> Image Texture (repeat, linear) -> Principled BSDF; returns the BSDF node."""
    image_node = nodes.new("ShaderNodeTexImage")
    image_node.image = create_texture_image(f"tex_{material.name}", texture)
    image_node.extension = "REPEAT"
    image_node.interpolation = "Linear"
    bsdf = nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.inputs["Roughness"].default_value = float(material.roughness)
    bsdf.inputs["Metallic"].default_value = float(material.metallic)
    links.new(coords.outputs["UV"], image_node.inputs["Vector"])
    links.new(image_node.outputs["Color"], bsdf.inputs["Base Color"])
    return bsdf


def create_material(material: Material, texture: np.ndarray, partner: Material | None = None,
                    partner_texture: np.ndarray | None = None):
    """A Blender material: the textured BSDF, mixed with the partner's by the blend attribute if given."""
    import bpy

    mat = bpy.data.materials.new(material.name)
    tree = mat.node_tree
    nodes, links = tree.nodes, tree.links
    nodes.clear()
    coords = nodes.new("ShaderNodeTexCoord")
    surface = _textured_bsdf(nodes, links, coords, material, texture).outputs["BSDF"]
    if partner is not None:
        other = _textured_bsdf(nodes, links, coords, partner, partner_texture)
        weight = nodes.new("ShaderNodeAttribute")
        weight.attribute_type = "GEOMETRY"
        weight.attribute_name = BLEND_ATTRIBUTE
        mix = nodes.new("ShaderNodeMixShader")
        links.new(weight.outputs["Fac"], mix.inputs["Fac"])
        links.new(surface, mix.inputs[1])
        links.new(other.outputs["BSDF"], mix.inputs[2])
        surface = mix.outputs["Shader"]
    output = nodes.new("ShaderNodeOutputMaterial")
    links.new(surface, output.inputs["Surface"])
    return mat
