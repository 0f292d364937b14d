"""Low-poly primitives (boxes, prisms, cones, blobs, leaf clusters, tubes, beams, lofts) and their templates, built
for many instances at once as Parts (scenegen.worlds.parts), their UVs projected per face (parts.faceted).
"""

from __future__ import annotations

import numpy as np

from scenegen.worlds.parts import Part, faceted

UP = np.array([0.0, 0.0, 1.0])


# ------------------------------------------------------------------ templates (shared vertices)

def box_template(bottom: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Unit box x, y in [-0.5, 0.5], z in [0, 1]: (8, 3) vertices, (10 or 12, 3) outward faces."""
    v = np.array([[-.5, -.5, 0], [.5, -.5, 0], [.5, .5, 0], [-.5, .5, 0],
                  [-.5, -.5, 1], [.5, -.5, 1], [.5, .5, 1], [-.5, .5, 1]], dtype=np.float64)
    f = [[4, 5, 6], [4, 6, 7],            # top
         [0, 1, 5], [0, 5, 4],            # -y side
         [1, 2, 6], [1, 6, 5],            # +x
         [2, 3, 7], [2, 7, 6],            # +y
         [3, 0, 4], [3, 4, 7]]            # -x
    if bottom:
        f += [[0, 2, 1], [0, 3, 2]]
    return v, np.array(f, dtype=np.int64)


def prism_template(sides: int, top: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Unit-radius prism (cylinder) z in [0, 1] with ``sides`` sides and an optional top cap."""
    a = np.arange(sides) * 2 * np.pi / sides
    ring = np.stack([np.cos(a), np.sin(a)], axis=1)
    v = np.concatenate([np.c_[ring, np.zeros(sides)], np.c_[ring, np.ones(sides)]])
    f = []
    for i in range(sides):
        j = (i + 1) % sides
        f += [[i, j, sides + j], [i, sides + j, sides + i]]
    if top:
        f += [[sides, sides + i, sides + i + 1] for i in range(1, sides - 1)]
    return v, np.array(f, dtype=np.int64)


def cone_template(sides: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit-radius cone, base at z = 0, apex at z = 1 (no base cap)."""
    a = np.arange(sides) * 2 * np.pi / sides
    v = np.concatenate([np.stack([np.cos(a), np.sin(a), np.zeros(sides)], axis=1), [[0.0, 0.0, 1.0]]])
    f = [[i, (i + 1) % sides, sides] for i in range(sides)]
    return v, np.array(f, dtype=np.int64)


def icosahedron_template() -> tuple[np.ndarray, np.ndarray]:
    """Unit icosahedron (12 vertices, 20 outward faces)."""
    p = (1 + 5 ** 0.5) / 2
    v = np.array([[-1, p, 0], [1, p, 0], [-1, -p, 0], [1, -p, 0], [0, -1, p], [0, 1, p],
                  [0, -1, -p], [0, 1, -p], [p, 0, -1], [p, 0, 1], [-p, 0, -1], [-p, 0, 1]], dtype=np.float64)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
                  [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
                  [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    return v, f


def icosphere_template(level: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit sphere from the icosahedron, each face split into 4 ``level`` times: (10*4^l + 2, 3), (20*4^l, 3)."""
    v, f = icosahedron_template()
    for _ in range(level):
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = v[unique].mean(axis=1)
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        m = len(v) + inverse.reshape(3, -1).T                       # (F, 3): midpoints of edges 01, 12, 20
        v = np.concatenate([v, mid])
        f = np.concatenate([np.stack([f[:, 0], m[:, 0], m[:, 2]], 1), np.stack([m[:, 0], f[:, 1], m[:, 1]], 1),
                            np.stack([m[:, 2], m[:, 1], f[:, 2]], 1), m])
    return v, f


# ------------------------------------------------------------------ placing many instances

def place(template_vertices: np.ndarray, position: np.ndarray, scale: np.ndarray, yaw: np.ndarray | float = 0.0) -> np.ndarray:
    """Instances of a template: scaled (B, 3), turned by yaw (B,) radians about z, moved to position (B, 3).

    Returns (B, V, 3). Scales must be positive (a mirror would flip the faces inside out).
    """
    position = np.atleast_2d(np.asarray(position, dtype=np.float64))
    batch = len(position)
    scale = np.broadcast_to(np.asarray(scale, dtype=np.float64), (batch, 3))
    yaw = np.broadcast_to(np.asarray(yaw, dtype=np.float64), (batch,))
    local = template_vertices[None] * scale[:, None, :]
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    x = c * local[..., 0] - s * local[..., 1]
    y = s * local[..., 0] + c * local[..., 1]
    return np.stack([x, y, local[..., 2]], axis=-1) + position[:, None, :]


def convex_solids(vertices: np.ndarray, faces: np.ndarray, tile_m: float) -> Part:
    """Faceted copies (B, V, 3) of a convex template whose every face is turned away from its copy's centre:
    for copies that were mirrored or sheared on the way (their winding would otherwise flip)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    tri = vertices[:, faces].copy()                                            # (B, F, 3, 3)
    normal = np.cross(tri[..., 1, :] - tri[..., 0, :], tri[..., 2, :] - tri[..., 0, :])
    outward = tri.mean(axis=2) - vertices.mean(axis=1)[:, None, :]
    flip = np.einsum("bfc,bfc->bf", normal, outward) < 0
    tri[flip] = tri[flip][:, ::-1]
    flat = tri.reshape(-1, 3)
    return faceted(flat, np.arange(len(flat), dtype=np.int64).reshape(-1, 3), tile_m)


def boxes(position, size, yaw, tile_m: float, v_origin=0.0) -> Part:
    """Boxes standing on position (B, 3) (bottom centre), size (B, 3) = (length along yaw, width, height)."""
    v, f = box_template()
    return faceted(place(v, position, size, yaw), f, tile_m, v_origin)


def prisms(position, radius, height, sides: int, tile_m: float, top: bool = True, yaw=0.0) -> Part:
    """Upright prisms (low-poly cylinders) standing on position (B, 3)."""
    v, f = prism_template(sides, top)
    radius, height = np.asarray(radius, dtype=np.float64), np.asarray(height, dtype=np.float64)
    scale = np.stack(np.broadcast_arrays(radius, radius, height), axis=-1)
    return faceted(place(v, position, scale, yaw), f, tile_m)


def cones(position, radius, height, sides: int, tile_m: float, yaw=0.0) -> Part:
    v, f = cone_template(sides)
    radius, height = np.asarray(radius, dtype=np.float64), np.asarray(height, dtype=np.float64)
    scale = np.stack(np.broadcast_arrays(radius, radius, height), axis=-1)
    return faceted(place(v, position, scale, yaw), f, tile_m)


def blobs(rng: np.random.Generator, centre, radii, tile_m: float, jitter: float = 0.15) -> Part:
    """Lumpy ellipsoids (tree crowns, bushes): icosahedra scaled by radii (B, 3), vertices jittered radially."""
    v, f = icosahedron_template()
    centre = np.atleast_2d(np.asarray(centre, dtype=np.float64))
    lumps = 1.0 + jitter * rng.uniform(-1.0, 1.0, (len(centre), len(v), 1))
    yaw = rng.uniform(0, 2 * np.pi, len(centre))
    verts = place(v, np.zeros_like(centre), radii, yaw) * lumps + centre[:, None, :]
    return faceted(verts, f, tile_m)


def lumpy_spheres(rng: np.random.Generator, centre, radii, tile_m: float, level: int = 1, roughness: float = 0.25,
                  flatten: float = 0.6, weights=None, envelope: tuple[np.ndarray, np.ndarray] | None = None,
                  envelope_share: float = 0.0) -> Part:
    """Leaf clusters and bushes: icospheres scaled by radii (B, 3), each vertex pushed in or out by up to
    ``roughness`` of its radius (a clumped, gapped surface), the lower half squashed by ``flatten``.

    Shading normals are those of each cluster's smooth ellipsoid; with ``envelope`` = (centres (B, 3), half-axes
    (B, 3)) of the ellipsoid each cluster belongs to (a tree's crown), ``envelope_share`` of each normal is that
    ellipsoid's at the vertex instead: 1 lights a crown's clusters as one rounded crown."""
    v, f = icosphere_template(level)
    centre = np.atleast_2d(np.asarray(centre, dtype=np.float64))
    n = len(centre)
    bumps = 1.0 + roughness * (rng.random((n, len(v), 1)) * 2.0 - 1.0)
    local = v[None] * bumps
    local[..., 2] = np.where(local[..., 2] < 0, local[..., 2] * flatten, local[..., 2])
    yaw = rng.uniform(0, 2 * np.pi, n)
    c, s_ = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    radii = np.asarray(radii, dtype=np.float64)
    scaled = local * radii[:, None, :]
    x = c * scaled[..., 0] - s_ * scaled[..., 1]
    y = s_ * scaled[..., 0] + c * scaled[..., 1]
    verts = np.stack([x, y, scaled[..., 2]], axis=-1) + centre[:, None, :]
    # shading normals of the smooth ellipsoid (not of the bumps): a cluster is lit as a rounded clump
    grad = v[None] / radii[:, None, :]
    nx = c * grad[..., 0] - s_ * grad[..., 1]
    ny = s_ * grad[..., 0] + c * grad[..., 1]
    normals = np.stack([nx, ny, grad[..., 2]], axis=-1)
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    if envelope is not None and envelope_share > 0.0:
        e_centre, e_axes = (np.asarray(a, dtype=np.float64)[:, None, :] for a in envelope)
        outer = (verts - e_centre) / (e_axes * e_axes)
        outer /= np.maximum(np.linalg.norm(outer, axis=-1, keepdims=True), 1e-12)
        normals = (1.0 - envelope_share) * normals + envelope_share * outer
        normals /= np.maximum(np.linalg.norm(normals, axis=-1, keepdims=True), 1e-12)
    return faceted(verts, f, tile_m, weights=weights, normals=normals, share_vertices=True)


def tubes(p0: np.ndarray, p1: np.ndarray, r0, r1, sides: int, tile_m: float, weights=None) -> Part:
    """Tapered open cylinders (trunks, branches, poles) from p0 (B, 3) to p1 (B, 3), radii r0 at p0 and r1 at p1."""
    p0, p1 = np.atleast_2d(p0).astype(np.float64), np.atleast_2d(p1).astype(np.float64)
    n = len(p0)
    axis = p1 - p0
    axis_u = axis / np.maximum(np.linalg.norm(axis, axis=1, keepdims=True), 1e-12)
    helper = np.where(np.abs(axis_u[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]))
    a = np.cross(axis_u, helper)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(axis_u, a)
    angle = np.arange(sides) * 2 * np.pi / sides
    ring = np.cos(angle)[None, :, None] * a[:, None, :] + np.sin(angle)[None, :, None] * b[:, None, :]   # (B, S, 3)
    r0 = np.broadcast_to(np.asarray(r0, dtype=np.float64), (n,))[:, None, None]
    r1 = np.broadcast_to(np.asarray(r1, dtype=np.float64), (n,))[:, None, None]
    verts = np.concatenate([p0[:, None, :] + r0 * ring, p1[:, None, :] + r1 * ring], axis=1)
    _, f = prism_template(sides, top=False)
    return faceted(verts, f, tile_m, weights=weights)


def beams(p0: np.ndarray, p1: np.ndarray, width: float, height: float, tile_m: float) -> Part:
    """Box beams from p0 (B, 3) to p1 (B, 3) (bottom edge centre line), vertical cross-section width x height."""
    p0, p1 = np.atleast_2d(p0).astype(np.float64), np.atleast_2d(p1).astype(np.float64)
    d = p1 - p0
    horizontal = d[:, :2] / np.maximum(np.linalg.norm(d[:, :2], axis=1, keepdims=True), 1e-9)
    side = np.stack([-horizontal[:, 1], horizontal[:, 0], np.zeros(len(d))], axis=1)
    v, f = box_template(bottom=True)
    verts = (p0[:, None, :] + (v[None, :, 0:1] + 0.5) * d[:, None, :]
             + v[None, :, 1:2] * width * side[:, None, :] + v[None, :, 2:3] * height * UP)
    return faceted(verts, f, tile_m)


# ------------------------------------------------------------------ surfaces from vertex grids

def grid_surface(xyz: np.ndarray, uv: np.ndarray, closed: bool = False) -> Part:
    """A quad-strip surface from a (K, P, 3) vertex grid: rows k along a path, columns p across it.

    Faces are wound so that the normal is d(row) x d(column) (for a strip whose columns run from its
    right edge to its left, that is up). closed joins column P-1 back to column 0.
    """
    k, p = xyz.shape[:2]
    idx = np.arange(k * p).reshape(k, p)
    cols = p if closed else p - 1
    a = idx[:-1, :cols]
    b = idx[1:, :cols]
    c = np.roll(idx, -1, axis=1)[1:, :cols]
    d = np.roll(idx, -1, axis=1)[:-1, :cols]
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return Part(xyz.reshape(-1, 3).astype(np.float64), faces.astype(np.int64), uv.reshape(-1, 2).astype(np.float64))


def polyline_frames(path: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Resample a 2-D polyline (K, 2) every ~step metres: points (N, 2), left unit normals (N, 2), arclength (N,)."""
    path = np.asarray(path, dtype=np.float64)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    keep = np.r_[True, seg > 1e-9]
    path = path[keep]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]
    n = max(int(np.ceil(s[-1] / step)), 1) + 1
    s_new = np.linspace(0.0, s[-1], n)
    pts = np.stack([np.interp(s_new, s, path[:, 0]), np.interp(s_new, s, path[:, 1])], axis=1)
    tangent = np.gradient(pts, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    left = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    return pts, left, s_new


def loft(path: np.ndarray, z_at, profile: np.ndarray, tile_m: float, step: float) -> Part:
    """Sweep a cross-section profile (P, 2) of (lateral offset to the left, height) along path (K, 2).

    z_at: a function of (N, 2) points giving the profile's z origin at each resampled point. The
    profile should run from its right side over the top to its left side (outward faces).
    UVs: u = arclength / tile, v = distance along the profile / tile.
    """
    pts, left, s = polyline_frames(path, step)
    z0 = z_at(pts)
    xy = pts[:, None, :] + profile[None, :, 0:1] * left[:, None, :]
    z = z0[:, None] + profile[None, :, 1]
    xyz = np.concatenate([xy, z[..., None]], axis=-1)
    t = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(profile, axis=0), axis=1))]
    uv = np.stack(np.broadcast_arrays(s[:, None], t[None, :]), axis=-1) / tile_m
    return grid_surface(xyz, uv)
