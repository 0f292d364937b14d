"""SceneSpec meshes -> Blender mesh objects, in bulk through foreach_set (fast for 100k+ triangles)."""

from __future__ import annotations

import numpy as np

from scenegen.spec import MeshObject, has_vertex_per_corner
from scenegen.worlds.parts import sum_at_corners

# A face is shaded smooth when every one of its vertex normals is within this angle of the face normal
# (terrain and rounded shapes); faces at creases (box edges, roof ridges) stay flat.
SMOOTH_ANGLE_DEG = 30.0


def smooth_face_flags(vertices: np.ndarray, faces: np.ndarray, max_angle_deg: float = SMOOTH_ANGLE_DEG) -> np.ndarray:
    """Per face: may it use interpolated vertex normals? (N, 3), (M, 3) -> (M,) bool."""
    if len(faces) == 0:
        return np.zeros(0, dtype=bool)
    tri = np.take(vertices, faces, axis=0)                          # (M, 3, 3); np.take: 4x faster than indexing
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # area-weighted
    face_len = np.linalg.norm(face_n, axis=1)
    if has_vertex_per_corner(len(vertices), faces):
        # a vertex per corner (a faceted mesh): each vertex normal is its face's own, 0 degrees from it
        return face_len > 0
    vert_n = sum_at_corners(face_n, faces, len(vertices))
    vert_len = np.linalg.norm(vert_n, axis=1)
    unit_face = face_n / np.maximum(face_len, 1e-30)[:, None]
    unit_vert = vert_n / np.maximum(vert_len, 1e-30)[:, None]
    cos = np.einsum("mkc,mc->mk", np.take(unit_vert, faces, axis=0), unit_face)      # (M, 3)
    return (face_len > 0) & np.all(cos >= np.cos(np.radians(max_angle_deg)), axis=1)


def _set_attribute(mesh, name: str, data_type: str, domain: str, values: np.ndarray) -> None:
    """Write one mesh attribute in bulk, creating it when the mesh lacks it.

    Through ``mesh.attributes`` rather than ``vertices``/``loops``/``polygons``: Blender 5.0 copies an
    attribute's buffer in one go (0.3 ms for 135k vertices) where the legacy collections convert item by
    item (25 ms), which made building a 1M-triangle world take 4 s (bench/sequence_phases.py)."""
    attribute = mesh.attributes.get(name) or mesh.attributes.new(name, data_type, domain)
    field = {"FLOAT_VECTOR": "vector", "FLOAT2": "vector"}.get(data_type, "value")
    attribute.data.foreach_set(field, np.ascontiguousarray(values).ravel())


def create_mesh_object(scene, obj: MeshObject, material):
    """One Blender object with obj's exact vertices, faces and per-corner UVs (a faceted mesh's own, or each
    vertex's), and material; returns it.

    Shading normals of the SceneSpec become free custom normals (the ``custom_normal`` point attribute
    of Blender 4.5+): stored as the exact vectors, where the older tangent-space encoding rounded them
    by up to 0.013."""
    import bpy

    if obj.normals is None:
        # A faceted mesh without shading normals is shaded flat. Its vertices are unshared here: Cycles shades a
        # face marked sharp a little differently (up to 3 % in a pixel) from the same face with a vertex per corner.
        obj = obj.unshared()
    n_faces = len(obj.faces)
    corners = obj.faces.astype(np.int32).ravel()
    mesh = bpy.data.meshes.new(obj.name)
    mesh.vertices.add(len(obj.vertices))
    mesh.loops.add(3 * n_faces)
    mesh.polygons.add(n_faces)
    _set_attribute(mesh, "position", "FLOAT_VECTOR", "POINT", obj.vertices.astype(np.float32))
    _set_attribute(mesh, ".corner_vert", "INT", "CORNER", corners)
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * n_faces, 3, dtype=np.int32))
    _set_attribute(mesh, "UVMap", "FLOAT2", "CORNER", obj.corner_uvs().astype(np.float32))
    if obj.normals is not None:
        _set_attribute(mesh, "custom_normal", "FLOAT_VECTOR", "POINT", obj.normals.astype(np.float32))
    else:
        _set_attribute(mesh, "sharp_face", "BOOLEAN", "FACE", ~smooth_face_flags(obj.vertices, obj.faces))
    if obj.weights is not None:
        from render.blender.materials import BLEND_ATTRIBUTE

        _set_attribute(mesh, BLEND_ATTRIBUTE, "FLOAT", "POINT", obj.weights.astype(np.float32))
    mesh.update()
    mesh.materials.append(material)
    blender_object = bpy.data.objects.new(obj.name, mesh)
    scene.collection.objects.link(blender_object)
    return blender_object
