"""Remove a seeded share of the buildings of a generated world, with everything that belongs to them.

The world generators merge the parts of many buildings into one MeshObject per (category, material),
so buildings are found again from the geometry:
- a connected part of a mesh is a set of faces sharing corners (positions rounded to a millimetre);
- each connected part of a wall object (category ``building``) is a wall ring; its footprint is the
  convex hull of its vertices seen from above; rings whose footprints mostly overlap (a courtyard's
  inner and outer walls) are one site;
- a connected part of any other object, unless its category is free-standing (ground, trees, cars,
  street furniture, ...: FREE_STANDING_CATEGORIES), that lies within the footprint of a site (widened
  by the eaves) and rises above its base belongs to it: roofs, parapets, dormers, chimneys, balconies,
  facade relief, shopfronts, awnings, whatever the generators add. One that spans several sites (a roof
  over two wall rings) joins them into one.
Free-standing things stay even where they stand in a courtyard, and the ground reaches beyond every
footprint, so a removed building leaves an empty lot.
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
FREE_STANDING_CATEGORIES = ("ground", "road", "sidewalk", "kerb", "park", "path", "water", "marking", "track",
                            "tramline", "tyre_track", "wet_patch", "field", "crop", "grass", "hedge", "fence", "tree",
                            "wall", "pool", "power_pole", "power_line", "car", "vehicle", "prop", "street_light",
                            "street_furniture", "horizon")
EAVES_M = 3.0               # a part this far outside the walls' footprint still belongs to them (awnings)
ABOVE_BASE_M = 0.3          # a part must rise this far above the walls' base (flat ground patches do not)
_SAME_SITE_OVERLAP = 0.5    # footprints overlapping by this share of the smaller one are one site


def may_be_building_part(category: str) -> bool:
    return category not in WALL_CATEGORIES and category not in FREE_STANDING_CATEGORIES


def connected_parts(obj: MeshObject) -> tuple[np.ndarray, np.ndarray, int]:
    """(N,) part of each vertex (-1: in no face), (M,) part of each face, number of parts."""
    _, vid = np.unique(np.round(obj.vertices * 1000.0).astype(np.int64), axis=0, return_inverse=True)
    vid = vid.reshape(-1)
    n = int(vid.max()) + 1
    f = vid[obj.faces]
    rows, cols = np.concatenate([f[:, 0], f[:, 1]]), np.concatenate([f[:, 1], f[:, 2]])
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(n, n))
    _, component = connected_components(graph, directed=False)
    used, face_part = np.unique(component[f[:, 0]], return_inverse=True)
    lookup = np.full(len(component), -1)
    lookup[used] = np.arange(len(used))
    return lookup[component[vid]], face_part.reshape(-1), len(used)


def _part_bounds(vertices: np.ndarray, vertex_part: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) lower and upper corners of each part's bounding box."""
    on = vertex_part >= 0
    low, high = np.full((n, 3), np.inf), np.full((n, 3), -np.inf)
    np.minimum.at(low, vertex_part[on], vertices[on])
    np.maximum.at(high, vertex_part[on], vertices[on])
    return low, high


class _Sites:
    """Union-find over wall rings: rings joined into one site."""

    def __init__(self, n: int):
        self.parent = list(range(n))

    def root(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def join(self, i: int, j: int) -> None:
        self.parent[self.root(i)] = self.root(j)


def building_sites(spec: SceneSpec) -> tuple[dict[int, np.ndarray], int]:
    """Site of every face (-1: not part of a building) of each object that has building faces, and the count.

    Returns ({object index: (M,) int site labels}, number of sites).
    """
    rings, base, ring_of = [], [], {}
    for i, obj in enumerate(spec.objects):
        if obj.category not in WALL_CATEGORIES or not len(obj.faces):
            continue
        vertex_part, face_part, n = connected_parts(obj)
        low, _ = _part_bounds(obj.vertices, vertex_part, n)
        ring_of[i] = face_part + len(rings)
        for p in range(n):
            rings.append(shapely.MultiPoint(obj.vertices[vertex_part == p, :2]).convex_hull.buffer(0.05))
            base.append(low[p, 2])
    if not rings:
        return {}, 0
    sites = _Sites(len(rings))
    tree = shapely.STRtree(rings)
    for a, b in zip(*tree.query(rings, predicate="intersects")):
        if a < b and rings[a].intersection(rings[b]).area > _SAME_SITE_OVERLAP * min(rings[a].area, rings[b].area):
            sites.join(int(a), int(b))
    reach = [r.buffer(EAVES_M) for r in rings]
    reach_tree = shapely.STRtree(reach)
    base = np.asarray(base)
    attached: dict[int, tuple[np.ndarray, dict[int, int]]] = {}      # object -> (face parts, part -> ring)
    for i, obj in enumerate(spec.objects):
        if not may_be_building_part(obj.category) or not len(obj.faces):
            continue
        vertex_part, face_part, n = connected_parts(obj)
        low, high = _part_bounds(obj.vertices, vertex_part, n)
        boxes = shapely.box(low[:, 0], low[:, 1], high[:, 0], high[:, 1])
        part_idx, ring_idx = reach_tree.query(boxes, predicate="intersects")
        order = np.argsort(vertex_part, kind="stable")
        starts = np.searchsorted(vertex_part[order], np.arange(n + 1))
        owners: dict[int, int] = {}
        for p in np.unique(part_idx):
            near = ring_idx[part_idx == p]
            if high[p, 2] < base[near].min() + ABOVE_BASE_M:
                continue
            xy = obj.vertices[order[starts[p]:starts[p + 1]], :2]

            def inside(area) -> bool:
                return bool(shapely.contains_xy(area, xy[:, 0], xy[:, 1]).all())

            alone = [r for r in near if inside(reach[r])]
            if alone:
                owners[int(p)] = int(alone[0])
            elif len(near) > 1 and inside(shapely.union_all([reach[r] for r in near])):
                for r in near[1:]:
                    sites.join(int(r), int(near[0]))
                owners[int(p)] = int(near[0])
        if owners:
            attached[i] = (face_part, owners)
    roots = np.array([sites.root(r) for r in range(len(rings))])
    _, site_of_ring = np.unique(roots, return_inverse=True)
    labels = {i: site_of_ring[parts] for i, parts in ring_of.items()}
    for i, (face_part, owners) in attached.items():
        part_site = np.full(int(face_part.max()) + 1, -1)
        for p, r in owners.items():
            part_site[p] = site_of_ring[r]
        labels[i] = part_site[face_part]
    return labels, int(site_of_ring.max()) + 1


def _keep_faces(obj: MeshObject, keep: np.ndarray) -> MeshObject | None:
    """The object with only the faces where keep is true (vertices compacted); None when nothing is left."""
    if keep.all():
        return obj
    if not keep.any():
        return None
    obj = obj.unshared()        # UVs per vertex, so that compacting the vertices compacts the UVs
    used, faces = np.unique(obj.faces[keep], return_inverse=True)
    changes = {"vertices": obj.vertices[used], "faces": faces.reshape(-1, 3), "uvs": obj.uvs[used]}
    if getattr(obj, "weights", None) is not None:      # per-vertex material blend, where the spec has it
        changes["weights"] = obj.weights[used]
    if getattr(obj, "normals", None) is not None:      # per-vertex shading normals, likewise
        changes["normals"] = obj.normals[used]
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
