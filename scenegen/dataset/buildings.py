"""Remove a seeded share of the buildings of a generated world, walls, roofs and roof clutter together.

The world generators merge the parts of many buildings into one MeshObject per (category, material),
so a building is found again from the geometry: the wall faces of one object that share corners
(positions rounded to a millimetre) form one building; buildings whose footprints (convex hulls of the
walls seen from above) mostly overlap, such as a courtyard's inner and outer walls, are one site; every
roof and roof-clutter face belongs to the site nearest its centre, within the eaves. The ground stays
(the generators lay it under the buildings too), so a removed building leaves an empty lot.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from scenegen.spec import MeshObject, SceneSpec
from scenegen.worlds.heights import height_grid

WALL_CATEGORIES = ("building",)
ON_BUILDING_CATEGORIES = ("roof", "roof_clutter")
EAVES_M = 1.5               # a roof face this far outside its walls' footprint still belongs to them
_SAME_SITE_OVERLAP = 0.5    # footprints overlapping by this share of the smaller one are one site


def _wall_parts(obj: MeshObject) -> tuple[np.ndarray, int]:
    """(M,) connected-part label of each face (faces joined where they share a rounded corner), and the count."""
    _, vid = np.unique(np.round(obj.vertices * 1000.0).astype(np.int64), axis=0, return_inverse=True)
    vid = vid.reshape(-1)
    f = vid[obj.faces]
    n = int(vid.max()) + 1 if len(vid) else 0
    rows = np.concatenate([f[:, 0], f[:, 1]])
    cols = np.concatenate([f[:, 1], f[:, 2]])
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    used, face_part = np.unique(labels[f[:, 0]], return_inverse=True)
    return face_part.reshape(-1), len(used)


def _merge_overlapping(hulls: list) -> np.ndarray:
    """Site index of each footprint: footprints that mostly overlap share one (union-find)."""
    parent = list(range(len(hulls)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    tree = shapely.STRtree(hulls)
    a, b = tree.query(hulls, predicate="intersects")
    for i, j in zip(a, b):
        if i < j:
            shared = hulls[i].intersection(hulls[j]).area
            if shared > _SAME_SITE_OVERLAP * min(hulls[i].area, hulls[j].area):
                parent[root(i)] = root(j)
    roots = [root(i) for i in range(len(hulls))]
    _, site = np.unique(roots, return_inverse=True)
    return site.reshape(-1)


def building_sites(spec: SceneSpec) -> tuple[dict[int, np.ndarray], int]:
    """Site label per face (-1: no building) of every wall, roof and roof-clutter object, and the site count.

    Returns ({object index: (M,) int labels}, number of sites).
    """
    walls = [i for i, o in enumerate(spec.objects) if o.category in WALL_CATEGORIES and len(o.faces)]
    part_of, hulls = {}, []
    for i in walls:
        obj = spec.objects[i]
        parts, n = _wall_parts(obj)
        part_of[i] = parts + len(hulls)
        for p in range(n):
            xy = obj.vertices[np.unique(obj.faces[parts == p]), :2]
            hulls.append(shapely.MultiPoint(xy).convex_hull.buffer(0.05))
    if not hulls:
        return {}, 0
    site_of_hull = _merge_overlapping(hulls)
    labels = {i: site_of_hull[part_of[i]] for i in walls}
    tree = shapely.STRtree(hulls)
    for i, obj in enumerate(spec.objects):
        if obj.category not in ON_BUILDING_CATEGORIES or not len(obj.faces):
            continue
        centres = obj.vertices[obj.faces].mean(axis=1)[:, :2]
        face_idx, hull_idx = tree.query_nearest(shapely.points(centres), max_distance=EAVES_M, all_matches=False)
        site = np.full(len(obj.faces), -1, dtype=np.int64)
        site[face_idx] = site_of_hull[hull_idx]
        labels[i] = site
    return labels, int(site_of_hull.max()) + 1


def _keep_faces(obj: MeshObject, keep: np.ndarray) -> MeshObject | None:
    """The object with only the faces where keep is true (vertices compacted); None when nothing is left."""
    if keep.all():
        return obj
    if not keep.any():
        return None
    used, faces = np.unique(obj.faces[keep], return_inverse=True)
    changes = {"vertices": obj.vertices[used], "faces": faces.reshape(-1, 3), "uvs": obj.uvs[used]}
    if getattr(obj, "weights", None) is not None:      # per-vertex material blend, where the spec has it
        changes["weights"] = obj.weights[used]
    return dataclasses.replace(obj, **changes)


def remove_buildings(spec: SceneSpec, share: float, rng: np.random.Generator) -> tuple[SceneSpec, int, int]:
    """A copy of spec without round(share * sites) buildings chosen by rng (at least one where any stand).

    Returns (new spec, sites removed, sites in the world). The height grid is recomputed for the new world.
    """
    labels, n_sites = building_sites(spec)
    if n_sites == 0:
        return spec, 0, 0
    n_remove = min(n_sites, max(1, int(round(share * n_sites))))
    removed = np.sort(rng.choice(n_sites, n_remove, replace=False))
    objects = []
    for i, obj in enumerate(spec.objects):
        kept = _keep_faces(obj, ~np.isin(labels[i], removed)) if i in labels else obj
        if kept is not None:
            objects.append(kept)
    heights = height_grid(objects, spec.extent, spec.heights.cell_m)
    return dataclasses.replace(spec, objects=objects, heights=heights), n_remove, n_sites
