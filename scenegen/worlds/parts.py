"""Mesh parts: the Part (vertices, faces, UVs, blend weights, shading normals), merging parts, face normals,
and faceting: the UVs of every face projected on its own plane.

A Part is (vertices (N, 3), faces (M, 3), uvs (N, 2)) with faces counter-clockwise seen from outside and
UVs in texture tiles. ``faceted`` gives every face its own vertices and UVs projected on the face's
plane: u runs horizontally along the face, v up the face (along the slope; world z on walls), both in
metres divided by the tile size, so walls get (distance along the wall, height) / tile_m. With
``share_vertices`` it keeps the template's vertices shared between faces and gives the UVs per face corner
instead (``uv_faces``, scenegen.spec.MeshObject): the same surface in half the vertices, for
the millions of leaf clusters of a forest. The primitives built from them are in scenegen.worlds.shapes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenegen.spec import MESH_STORED_TYPES, unshare_corners


@dataclass
class Part:
    """A piece of mesh: vertices (N, 3) float64, faces (M, 3) int64, uvs (N, 2) float64 (tiles), and
    optional blend weights (N,) in [0, 1] towards the material's partner (scenegen.spec)."""

    vertices: np.ndarray
    faces: np.ndarray
    uvs: np.ndarray
    weights: np.ndarray | None = None
    normals: np.ndarray | None = None        # (N, 3) unit shading normals (scenegen.spec)
    uv_faces: np.ndarray | None = None       # (M, 3): UVs per face corner, vertices shared (scenegen.spec)

    @staticmethod
    def empty() -> "Part":
        return Part(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), np.zeros((0, 2)))

    def __len__(self) -> int:
        return len(self.faces)

    def with_weights(self, weights) -> "Part":
        """The same mesh with blend weights (N,) (a scalar for all vertices), clipped to [0, 1]."""
        w = np.broadcast_to(np.asarray(weights, dtype=np.float64), (len(self.vertices),))
        return Part(self.vertices, self.faces, self.uvs, np.clip(w, 0.0, 1.0), self.normals, self.uv_faces)

    def unshared(self) -> "Part":
        """The same mesh with UVs per vertex (every face corner a vertex of its own where uv_faces is set)."""
        if self.uv_faces is None:
            return self
        faces, uvs, (vertices, weights, normals) = unshare_corners(self.faces, self.uv_faces, self.uvs,
                                                                   (self.vertices, self.weights, self.normals))
        return Part(vertices, faces, uvs, weights, normals)


def concat_parts(parts: list[Part], stored: bool = False) -> Part:
    """All parts as one, face indices shifted; weights (0 for parts without) and shading normals (a part's
    own vertex normals where it has none) kept if any part has them. ``stored``: uvs, weights, normals and
    faces come out in the narrower types a SceneSpec stores (scenegen.spec.MESH_STORED_TYPES), rounded as a
    later conversion would round them but without the full-size float64 copies in between (a 1,200 m
    forest's meshes are 20 M vertices: the copies and their fresh pages cost seconds). UVs per face corner
    (``uv_faces``) are kept where every part has them (and either all or none have normals); otherwise the parts
    that have them are unshared first, so that every vertex has one UV and a faceted part stays flat."""
    parts = [p for p in parts if len(p.faces)]
    if not parts:
        return Part.empty()
    types = MESH_STORED_TYPES if stored else {}
    per_corner = (all(p.uv_faces is not None for p in parts)
                  and len({p.normals is None for p in parts}) == 1)   # no smoothed normals made up for shared vertices
    if not per_corner:
        parts = [p.unshared() for p in parts]

    def joined(arrays, name):
        return np.concatenate(arrays, dtype=types.get(name), casting="same_kind")

    weights = normals = None
    if any(p.weights is not None for p in parts):
        weights = joined([p.weights if p.weights is not None else np.zeros(len(p.vertices)) for p in parts], "weights")
    if any(p.normals is not None for p in parts):
        normals = joined([p.normals if p.normals is not None else vertex_normals(p.vertices, p.faces)
                          for p in parts], "normals")
    faces = shifted_faces([p.faces for p in parts], [len(p.vertices) for p in parts], types.get("faces", np.int64))
    uv_faces = None
    if per_corner:
        uv_faces = shifted_faces([p.uv_faces for p in parts], [len(p.uvs) for p in parts], types.get("faces", np.int64))
    return Part(np.concatenate([p.vertices for p in parts]), faces, joined([p.uvs for p in parts], "uvs"),
                weights, normals, uv_faces)


def shifted_faces(faces: list[np.ndarray], counts: list[int], dtype) -> np.ndarray:
    """The face arrays stacked, each shifted by the counts of the vertices before it, into one array of dtype:
    shifted in place, without a shifted copy of each part's faces."""
    out = np.empty((sum(len(f) for f in faces), 3), dtype=dtype)
    row = offset = 0
    for f, count in zip(faces, counts):
        np.add(f, offset, out=out[row:row + len(f)], casting="same_kind")
        row, offset = row + len(f), offset + count
    return out


def sum_at_corners(face_values: np.ndarray, faces: np.ndarray, vertex_count: int) -> np.ndarray:
    """Each face's (M, 3) value summed into its three corners' vertices -> (vertex_count, 3).

    Corner column by corner column in face order, as ``np.add.at`` over faces[:, 0], [:, 1], [:, 2] adds
    (the same bits), with bincount, which is twice as fast."""
    corners = faces.T.ravel()
    return np.stack([np.bincount(corners, np.tile(face_values[:, c], 3), vertex_count) for c in range(3)], axis=1)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (N, 3); for a faceted mesh (each vertex in one face) the face normals."""
    tri = np.take(vertices, faces, axis=0)
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n = sum_at_corners(face_n, faces, len(vertices))
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0, length, 1.0)


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis of (..., 3) arrays: the products np.cross forms, in the same order (the same bits),
    without its axis shuffling and temporaries, which cost more than the arithmetic on millions of faces."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a[..., 1] * b[..., 2], a[..., 2] * b[..., 1], out=out[..., 0])
    np.subtract(a[..., 2] * b[..., 0], a[..., 0] * b[..., 2], out=out[..., 1])
    np.subtract(a[..., 0] * b[..., 1], a[..., 1] * b[..., 0], out=out[..., 2])
    return out


def row_lengths(x: np.ndarray) -> np.ndarray:
    """Euclidean length of each row of x (M, 3), the sum in np.linalg.norm's order (the same bits) without its
    temporaries of the whole squared array."""
    return np.sqrt(x[:, 0] * x[:, 0] + x[:, 1] * x[:, 1] + x[:, 2] * x[:, 2])


def face_normals(tri: np.ndarray) -> np.ndarray:
    """Unnormalised normals (M, 3) of triangles tri (M, 3, 3): twice the area, counter-clockwise rule."""
    return cross3(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])


FACE_CHUNK = 8192   # faceted's faces per chunk: the temporaries of its per-face work (~20 arrays) stay in the cache


def faceted(vertices: np.ndarray, faces: np.ndarray, tile_m: float, v_origin: float | np.ndarray = 0.0,
            min_area: float = 1e-6, weights: np.ndarray | None = None, normals: np.ndarray | None = None,
            share_vertices: bool = False) -> Part:
    """Unshare vertices per face and project UVs onto each face's plane (see module docstring).

    vertices: (V, 3) or (B, V, 3) for B instances of one template; faces: (F, 3) template faces.
    v_origin: z (scalar or (B,)) where v = 0 on vertical faces (e.g. the ground level of a building).
    weights: blend weights broadcastable to (B, V) (per instance: (B, 1)), carried to the new vertices;
    normals: shading normals (B, V, 3), likewise.
    Faces with area below min_area (m²) are dropped.
    share_vertices: keep the B x V vertices (and their weights and normals) and give the UVs per face corner
    (``Part.uv_faces``); ``unshared()`` of that part is, to the bit, what this function returns without it.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    if vertices.ndim == 2:
        vertices = vertices[None]
    batch, count = vertices.shape[:2]
    origins = np.broadcast_to(np.asarray(v_origin, dtype=np.float64), (batch,))
    keep, uvs, corners = [], [], []
    for tri, origin in _face_chunks(vertices, faces, origins):
        n = face_normals(tri)
        area2 = row_lengths(n)
        kept = area2 > 2.0 * min_area
        if not kept.all():       # most templates drop no face: then the selections would be copies of everything
            tri, n, area2, origin = tri[kept], n[kept], area2[kept], origin[kept]
        n /= area2[:, None]
        keep.append(kept)
        uvs.append(_face_plane_uvs(tri, n, origin, tile_m))
        if not share_vertices:
            corners.append(tri.reshape(-1, 3))
    keep = np.concatenate(keep)
    uvs = np.concatenate(uvs) if len(uvs) > 1 else uvs[0]
    dropped = not keep.all()
    shared = (faces[None] + count * np.arange(batch)[:, None, None]).reshape(-1, 3)
    w = None if weights is None else np.clip(
        np.broadcast_to(np.asarray(weights, dtype=np.float64), (batch, count)).reshape(-1), 0.0, 1.0)
    normals = None if normals is None else np.broadcast_to(
        np.asarray(normals, dtype=np.float64), vertices.shape).reshape(-1, 3)
    part = Part(vertices.reshape(-1, 3), shared[keep] if dropped else shared, uvs, w, normals,
                np.arange(len(uvs), dtype=np.int64).reshape(-1, 3))
    if share_vertices:
        return part
    corner = part.faces.ravel()           # a vertex per corner: the chunks' triangles hold their positions already
    return Part(np.concatenate(corners) if len(corners) > 1 else corners[0],
                np.arange(len(corner), dtype=np.int64).reshape(-1, 3), uvs,
                None if w is None else w[corner], None if normals is None else normals[corner])


def _face_chunks(vertices: np.ndarray, faces: np.ndarray, origins: np.ndarray):
    """The triangles (M, 3, 3) of B instances' faces, instance by instance and face by face, in chunks of about
    FACE_CHUNK faces, with each face's v origin (M,); one empty chunk where there is no face. np.take lays each
    chunk out as (instances, faces, corners), where vertices[:, faces] would not (its reshape: a copy)."""
    if len(vertices) == 0 or len(faces) == 0:
        yield np.empty((0, 3, 3)), np.empty(0)
        return
    if len(faces) >= FACE_CHUNK or len(vertices) == 1:
        for b in range(len(vertices)):
            for f in range(0, len(faces), FACE_CHUNK):
                part = faces[f:f + FACE_CHUNK]
                yield np.take(vertices[b], part, axis=0), np.full(len(part), origins[b])
        return
    per = FACE_CHUNK // len(faces)
    for b in range(0, len(vertices), per):
        tri = np.take(vertices[b:b + per], faces, axis=1).reshape(-1, 3, 3)
        yield tri, np.repeat(origins[b:b + per], len(faces))


def _face_plane_uvs(tri: np.ndarray, n: np.ndarray, origin: np.ndarray, tile_m: float) -> np.ndarray:
    """UVs (M * 3, 2) of triangles tri (M, 3, 3) with unit normals n (M, 3), projected on each face's plane:
    u horizontal along the face, v up it (module docstring), z measured from origin (M,), in tiles of tile_m.

    Written out per component (a face's tangent t = (t_x, t_y, 0), bitangent b = n x t) rather than with stacked
    (M, 3) frames and einsum: the same products, summed in einsum's order (0 + x b_x + z b_z + y b_y; t's zero z term
    adds a signed zero, which changes a sum only where it is zero, and einsum's sums are never -0.0), so the same
    bits."""
    flat = np.abs(n[:, 2]) > 0.95
    nx, ny, nz = n[:, 0], n[:, 1], n[:, 2]
    length = np.sqrt(ny * ny + nx * nx)
    np.maximum(length, 1e-12, out=length)
    tx = np.where(flat, 1.0, -ny / length)
    ty = np.where(flat, 0.0, nx / length)
    bx = np.where(flat, 0.0, -(nz * ty))
    by = np.where(flat, 1.0, nz * tx)
    bz = np.where(flat, 0.0, nx * ty - ny * tx)
    x, y, z = tri[..., 0], tri[..., 1], tri[..., 2]
    if origin.any():             # x - 0.0 is x to the bit: only a nonzero origin needs the shifted copy
        z = z - origin[:, None]
    uvs = np.empty((len(n), 3, 2))
    np.add(x * tx[:, None], y * ty[:, None], out=uvs[..., 0])
    np.add(x * bx[:, None] + z * bz[:, None], y * by[:, None], out=uvs[..., 1])
    uvs = uvs.reshape(-1, 2)
    uvs += 0.0                   # einsum's sums start from +0.0, so a sum of -0.0 terms came out +0.0
    uvs /= tile_m
    return uvs
