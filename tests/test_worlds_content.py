"""What the worlds hold: every kind of object appears in the SceneSpec of some seed and is hit by the ray
cast; trees have trunks, branches and gapped crowns; hedgerows have gaps; fields vary over tens of metres."""

from __future__ import annotations

import numpy as np
import pytest

from scenegen.worlds.parts import face_normals
from scenegen.worlds.terrain import make_terrain
from scenegen.worlds.trees import SPECIES, build_trees
from tests.worlds_fixtures import world

SEEDS = (0, 1, 2)
OVERLAPPING = ("tree", "hedge")
KINDS_OF_OBJECT = {
    "rural": ("field", "crop", "grass", "tramline", "tyre_track", "wet_patch", "track", "path", "hedge", "tree", "building",
              "roof", "gutter", "chimney", "dormer", "solar_panel", "door", "vehicle", "car", "power_pole",
              "power_line", "fence", "wall", "pool", "water", "prop", "ground", "horizon", "road", "marking"),
    "urban": ("kerb", "facade", "balcony", "shopfront", "awning", "parapet", "street_furniture", "roof_clutter",
              "solar_panel", "chimney", "dormer", "gutter", "park", "path", "tree", "car", "street_light",
              "building", "roof", "sidewalk", "road", "water", "horizon"),
}


def _objects_by_category(kind: str) -> dict[str, tuple[int, object]]:
    """The first (seed, object) of every category over SEEDS."""
    found: dict[str, tuple[int, object]] = {}
    for seed in SEEDS:
        for obj in world(kind, seed).objects:
            found.setdefault(obj.category, (seed, obj))
    return found


@pytest.mark.parametrize("kind", sorted(KINDS_OF_OBJECT))
def test_every_kind_of_object_appears(kind):
    found = _objects_by_category(kind)
    missing = sorted(set(KINDS_OF_OBJECT[kind]) - set(found))
    assert not missing, f"{kind} seeds {SEEDS} have no {missing}"


class _Neighbourhoods:
    """The triangles of a world near given points, as a small trimesh for the ray-cast oracle: every
    triangle within ``reach`` of a point (small ones found by their centres in a KD-tree) plus all large
    ones. For a ray shorter than ``reach`` the first hit is the same as in the whole world, and a small
    mesh builds its BVH in milliseconds instead of seconds."""

    SMALL_M = 8.0          # triangles whose corners lie within this of their centre are found by the tree

    def __init__(self, spec):
        from scipy.spatial import cKDTree

        self.tri = np.concatenate([o.vertices[o.faces] for o in spec.objects])
        centre = self.tri.mean(axis=1)
        self.radius = np.linalg.norm(self.tri - centre[:, None], axis=2).max(axis=1)
        self.large = np.nonzero(self.radius > self.SMALL_M)[0]
        self.tree = cKDTree(centre)

    def mesh(self, points: np.ndarray, reach: float):
        import trimesh

        near = np.unique(np.concatenate([np.asarray(i, dtype=np.int64) for i in
                                         self.tree.query_ball_point(points, reach + self.SMALL_M)] + [self.large]))
        tri = self.tri[near]
        return trimesh.Trimesh(tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3), process=False)


@pytest.mark.parametrize("kind", sorted(KINDS_OF_OBJECT))
def test_every_kind_of_object_is_hit_by_the_ray_cast(kind):
    """A camera 3 m in front of random faces of one object of each kind, looking at the face's centre: the
    depth oracle (render.raycast) reads 3 m at the centre pixel for most faces, i.e. what is there is in
    the oracle's mesh and seen, not buried or inside something else."""
    from render.raycast import cast_pixel_rays
    from scenegen.camera import Intrinsics, look_at

    found = _objects_by_category(kind)
    intr = Intrinsics.from_fov(5.0, 3, 3)
    near = {}
    rng = np.random.default_rng(0)
    for category in KINDS_OF_OBJECT[kind]:
        seed, obj = found[category]
        if seed not in near:
            near[seed] = _Neighbourhoods(world(kind, seed))
        faces = rng.choice(len(obj.faces), size=min(12, len(obj.faces)), replace=False)
        tri = obj.vertices[obj.faces[faces]]
        normal = face_normals(tri)
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        centre = tri.mean(axis=1)
        mesh = near[seed].mesh(centre, 4.0)
        seen = 0
        for c, n in zip(centre, normal):
            up = (0.0, 0.0, 1.0) if abs(n[2]) < 0.9 else (0.0, 1.0, 0.0)
            depth = cast_pixel_rays(mesh, intr, look_at(c + 3.0 * n, c, up=up))[0][1, 1]
            seen += bool(abs(depth - 3.0) < 1e-3)
        # leaf clusters and hedge clumps overlap by design: many of their faces lie inside a neighbour
        needed = 1 if category in OVERLAPPING else max(1, 0.25 * len(faces))
        assert seen >= needed, (kind, category, obj.name, seen, len(faces))


def test_trees_have_trunks_branches_and_gapped_crowns():
    terrain = make_terrain(np.random.default_rng(0), 400.0, 2.5, 0.0)
    rng = np.random.default_rng(1)
    xy = np.array([[0.0, 0.0], [30.0, 0.0]])
    for name in ("oak", "birch", "conifer", "pine", "poplar"):
        species = SPECIES[name]
        crowns, wood = build_trees(rng, species, xy, terrain.height_at(xy), np.ones(2), 3.0, 1.0)
        assert len(crowns.faces) > 100 and len(wood.faces) >= 2 * 12, name         # two trunks at least
        assert crowns.weights is not None and 0.0 <= crowns.weights.min() <= crowns.weights.max() <= 1.0
        if species.branches:
            assert len(wood.faces) > 2 * 12, name                                    # trunks and branches
        # horizontal rays through the crown of the first tree: some pass through the gaps, most are stopped
        import trimesh

        mesh = trimesh.Trimesh(crowns.vertices, crowns.faces, process=False)
        z = crowns.vertices[crowns.vertices[:, 0] < 15.0, 2]
        heights = np.linspace(np.percentile(z, 20), np.percentile(z, 80), 12)
        offsets = np.linspace(-1.5, 1.5, 12)
        origins = np.array([[-40.0, y, h] for h in heights for y in offsets])
        hit = mesh.ray.intersects_any(origins, np.tile([1.0, 0.0, 0.0], (len(origins), 1)))
        assert 0.3 < hit.mean() <= 1.0, name
    # ages scale a tree; fewer clusters at lower detail
    small, _ = build_trees(np.random.default_rng(2), SPECIES["oak"], xy[:1], np.zeros(1), np.array([0.4]), 3.0, 1.0)
    big, _ = build_trees(np.random.default_rng(2), SPECIES["oak"], xy[:1], np.zeros(1), np.array([1.2]), 3.0, 1.0)
    assert np.ptp(big.vertices[:, 2]) > 2 * np.ptp(small.vertices[:, 2])
    coarse, _ = build_trees(np.random.default_rng(2), SPECIES["oak"], xy[:1], np.zeros(1), np.ones(1), 3.0, 1.0, 0.5)
    assert len(coarse.faces) < len(big.faces)


def test_crown_shading_lights_a_crown_as_one_and_changes_nothing_else():
    """crown_shading = 1: every leaf cluster's shading normal is its crown's (pointing away from the crown's
    centre, so the top of a cluster inside the crown's lower half faces down); 0 keeps each cluster's own; the
    geometry, UVs and weights are the same whichever, and so is every later draw."""
    xy = np.array([[0.0, 0.0], [30.0, 5.0]])
    built = {}
    for share in (0.0, 0.5, 1.0):
        rng = np.random.default_rng(3)
        built[share] = build_trees(rng, SPECIES["oak"], xy, np.zeros(2), np.ones(2), 3.0, 1.0, crown_shading=share)
        built[share] += (rng.random(),)
    plain, half, crown = built[0.0][0], built[0.5][0], built[1.0][0]
    for other in (half, crown):
        assert np.array_equal(other.vertices, plain.vertices) and np.array_equal(other.faces, plain.faces)
        assert np.array_equal(other.uvs, plain.uvs) and np.array_equal(other.weights, plain.weights)
    assert built[0.0][2] == built[0.5][2] == built[1.0][2]
    assert np.allclose(np.linalg.norm(crown.normals, axis=1), 1.0)
    # away from the crown's centre: the trunk's axis at the crown's mid-height
    first = crown.vertices[:, 0] < 15.0
    centre = np.array([0.0, 0.0, np.median(crown.vertices[first, 2])])
    outward = np.einsum("ij,ij->i", crown.vertices[first] - centre, crown.normals[first])
    assert (outward > 0).mean() > 0.95
    assert (np.einsum("ij,ij->i", crown.vertices[first] - centre, plain.normals[first]) > 0).mean() < 0.9
    # half way lies between the two
    between = np.einsum("ij,ij->i", half.normals, crown.normals)
    assert (between > np.einsum("ij,ij->i", plain.normals, crown.normals) - 1e-9).all()


def test_species_and_ages_vary_in_a_world():
    spec = world("rural", 0)
    species = {o.name.split("_")[1] for o in spec.objects if o.category == "tree"}
    assert len(species) >= 5, species
    crowns = [o for o in spec.objects if o.category == "tree" and not o.name.endswith("trunks")]
    assert any(o.weights is not None and np.ptp(o.weights) > 0.5 for o in crowns)      # each tree its own hue


def test_hedgerows_have_gaps():
    from scenegen.worlds.assembly import Assembler
    from scenegen.worlds.materials import MaterialLibrary
    from scenegen.worlds.vegetation import add_hedge
    from scenegen.spec import Weather

    terrain = make_terrain(np.random.default_rng(0), 400.0, 2.5, 5.0)
    lib = MaterialLibrary(np.random.default_rng(0), Weather())
    gaps = 0
    for seed in range(5):
        asm = Assembler()
        along = add_hedge(asm, lib, np.random.default_rng(seed), terrain, np.array([[-150.0, 10.0], [150.0, 10.0]]), 2.0, 2.5)
        x = np.sort(along[:, 0])
        gaps += int((np.diff(x) > 2.5).sum())
        assert len(x) > 100
    assert gaps >= 3


def test_fields_vary_over_tens_of_metres():
    """The blend weights of a big field are spatially smooth (neighbours alike) but span a wide range."""
    spec = world("rural", 0)
    fields = [o for o in spec.objects if o.category == "field" and o.weights is not None]
    big = max(fields, key=lambda o: len(o.vertices))
    w, xy = big.weights, big.vertices[:, :2]
    assert np.percentile(w, 95) - np.percentile(w, 5) > 0.3
    order = np.lexsort((xy[:, 0], xy[:, 1]))                 # row by row: consecutive vertices 2.5 m apart
    steps = np.abs(np.diff(w[order]))
    assert np.median(steps) < 0.5 * np.median(np.abs(w - np.median(w))) + 0.05
