"""SceneSpec meshes -> Blender mesh objects, in bulk through foreach_set (fast for 100k+ triangles)."""

from __future__ import annotations

import numpy as np

from scenegen.spec import MeshObject

# A face is shaded smooth when every one of its vertex normals is within this angle of the face normal
# (terrain and rounded shapes); faces at creases (box edges, roof ridges) stay flat.
SMOOTH_ANGLE_DEG = 30.0


def smooth_face_flags(vertices: np.ndarray, faces: np.ndarray, max_angle_deg: float = SMOOTH_ANGLE_DEG) -> np.ndarray:
    """Per face: may it use interpolated vertex normals? (N, 3), (M, 3) -> (M,) bool."""
    if len(faces) == 0:
        return np.zeros(0, dtype=bool)
    tri = vertices[faces]                                           # (M, 3, 3)
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # area-weighted
    vert_n = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(vert_n, faces[:, k], face_n)
    face_len = np.linalg.norm(face_n, axis=1)
    vert_len = np.linalg.norm(vert_n, axis=1)
    unit_face = face_n / np.maximum(face_len, 1e-30)[:, None]
    unit_vert = vert_n / np.maximum(vert_len, 1e-30)[:, None]
    cos = np.einsum("mkc,mc->mk", unit_vert[faces], unit_face)      # (M, 3)
    return (face_len > 0) & np.all(cos >= np.cos(np.radians(max_angle_deg)), axis=1)


def create_mesh_object(scene, obj: MeshObject, material):
    """One Blender object with obj's exact vertices, faces and per-corner UVs, and material; returns it."""
    import bpy

    n_faces = len(obj.faces)
    mesh = bpy.data.meshes.new(obj.name)
    mesh.vertices.add(len(obj.vertices))
    mesh.vertices.foreach_set("co", obj.vertices.astype(np.float32).ravel())
    mesh.loops.add(3 * n_faces)
    corners = obj.faces.astype(np.int32).ravel()
    mesh.loops.foreach_set("vertex_index", corners)
    mesh.polygons.add(n_faces)
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * n_faces, 3, dtype=np.int32))
    uv_layer = mesh.uv_layers.new(name="UVMap")
    uv_layer.data.foreach_set("uv", obj.uvs[corners].astype(np.float32).ravel())
    if obj.normals is not None:
        # the SceneSpec's shading normals, as custom normals (the facets stay where they are)
        mesh.polygons.foreach_set("use_smooth", np.ones(n_faces, dtype=bool))
        mesh.normals_split_custom_set_from_vertices(obj.normals)
    else:
        mesh.polygons.foreach_set("use_smooth", smooth_face_flags(obj.vertices, obj.faces))
    if obj.weights is not None:
        from render.blender.materials import BLEND_ATTRIBUTE

        attribute = mesh.attributes.new(BLEND_ATTRIBUTE, "FLOAT", "POINT")
        attribute.data.foreach_set("value", obj.weights.astype(np.float32))
    mesh.update()
    mesh.materials.append(material)
    blender_object = bpy.data.objects.new(obj.name, mesh)
    scene.collection.objects.link(blender_object)
    return blender_object
