"""World geometry: conservative height grid, no degenerate or non-finite faces, UVs in tiles, crack-free
ground, outward faces, strips draped above the terrain, buildings sunk into it."""

from __future__ import annotations

import numpy as np
import pytest

from scenegen.spec import MESH_STORED_TYPES
from scenegen.worlds.assembly import Assembler
from scenegen.worlds.heights import CellRaiser, rasterize_max, subdivide
from scenegen.worlds.parts import Part, concat_parts, cross3, face_normals, faceted, row_lengths
from scenegen.worlds.props import draped_strip, straight_strips
from scenegen.worlds.shapes import box_template, cone_template, icosahedron_template, prism_template
from scenegen.worlds.terrain import Terrain, make_terrain
from tests.worlds_fixtures import face_areas, ground_objects, uv_areas, world

KINDS = ("rural", "urban")


def _cells(spec, xy):
    h = spec.heights
    rows, cols = h.heights.shape
    c = np.clip(np.floor((xy[:, 0] - h.x0) / h.cell_m).astype(int), 0, cols - 1)
    r = np.clip(np.floor((xy[:, 1] - h.y0) / h.cell_m).astype(int), 0, rows - 1)
    return h.heights[r, c]


def _inside(spec, xy):
    xmin, ymin, xmax, ymax = spec.extent
    return (xy[:, 0] >= xmin) & (xy[:, 0] < xmax) & (xy[:, 1] >= ymin) & (xy[:, 1] < ymax)


@pytest.mark.parametrize("seed", (0, 1))
@pytest.mark.parametrize("kind", KINDS)
def test_height_grid_is_conservative(kind, seed):
    """Every vertex and random points in random faces, within the extent (the horizon lies outside it)."""
    spec = world(kind, seed)
    rng = np.random.default_rng(1)
    for obj in spec.objects:
        inside = _inside(spec, obj.vertices)
        assert np.all(obj.vertices[inside, 2] <= _cells(spec, obj.vertices[inside, :2]) + 1e-6), obj.name
        f = rng.integers(0, len(obj.faces), 2000)
        w = rng.dirichlet([1, 1, 1], len(f))
        pts = np.einsum("mk,mkc->mc", w, obj.vertices[obj.faces[f]])
        pts = pts[_inside(spec, pts)]
        assert np.all(pts[:, 2] <= _cells(spec, pts[:, :2]) + 1e-6), obj.name


@pytest.mark.parametrize("kind", KINDS)
def test_height_grid_is_tight(kind):
    """Conservative but not absurd: at random points the grid is close to the highest surface there (a
    ray cast straight down), almost everywhere."""
    spec = world(kind, 0)
    rng = np.random.default_rng(2)
    xy = rng.uniform(spec.extent[:2], spec.extent[2:], (4000, 2))
    mesh = spec.merged_mesh()
    loc, idx, _ = mesh.ray.intersects_location(np.c_[xy, np.full(len(xy), 1000.0)], np.tile([0, 0, -1.0], (len(xy), 1)),
                                               multiple_hits=False)
    excess = _cells(spec, xy[idx]) - loc[:, 2]
    assert excess.min() > -1e-6
    assert np.median(excess) < 0.5


@pytest.mark.parametrize("kind", KINDS)
def test_height_grid_is_the_same_whatever_its_chunks(kind, monkeypatch):
    """height_grid works through each object's triangles in chunks; every step is a maximum, so any chunk size gives
    the same grid to the bit (here chunks of 1,000 triangles against one chunk per object)."""
    import scenegen.worlds.heights as heights

    spec = world(kind, 0)
    args = (spec.objects, spec.extent, spec.heights.cell_m)
    monkeypatch.setattr(heights, "CHUNK_TRIANGLES", 1 << 40)
    monkeypatch.setattr(heights, "PENDING_BOXES", 1 << 40)
    whole = heights.height_grid(*args)
    monkeypatch.setattr(heights, "CHUNK_TRIANGLES", 1000)
    monkeypatch.setattr(heights, "PENDING_BOXES", 5000)          # the boxes and vertices reduced many times
    assert max(len(o.faces) for o in spec.objects) > 1000
    assert np.array_equal(heights.height_grid(*args).heights, whole.heights)
    assert np.array_equal(whole.heights, spec.heights.heights)


@pytest.mark.parametrize("kind", KINDS)
def test_faceted_parts_are_the_same_whatever_their_chunks(kind, monkeypatch):
    """faceted() works through its faces in chunks (whole instances, or one instance's faces); each face is computed
    on its own, so a world built with chunks of 97 faces is the world built in one chunk per call, to the bit."""
    import scenegen.worlds.parts as parts
    from scenegen.worlds import build_world

    monkeypatch.setattr(parts, "FACE_CHUNK", 1 << 40)
    whole = build_world(kind, 3).content_hash()
    monkeypatch.setattr(parts, "FACE_CHUNK", 97)
    assert build_world(kind, 3).content_hash() == whole


def test_face_plane_uvs_are_einsums_projection_to_the_bit():
    """The UVs written out per component are the projection onto each face's tangent frame as einsum sums it (the
    form the worlds' hashes were made with), for level, sloped and vertical faces, raised origins and faces at the
    origin, whose sums of signed zeros einsum makes +0."""
    from scenegen.worlds.parts import _face_plane_uvs

    rng = np.random.default_rng(5)
    tri = rng.normal(0.0, 20.0, (600, 3, 3))
    tri[:100, :, 2] = tri[:100, :1, 2]                            # level
    tri[100:200, :, 0] = tri[100:200, :1, 0]                      # vertical, facing x
    tri[200:220] = [[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [0.0, 2.0, 0.0]]   # facing -x through the origin
    origin = np.where(rng.random(600) < 0.5, rng.uniform(0.0, 5.0, 600), 0.0)
    origin[200:220] = 1.0                                          # u at the origin: a sum of three -0.0
    n = face_normals(tri)
    n /= row_lengths(n)[:, None]
    flat = np.abs(n[:, 2]) > 0.95
    t = np.stack([-n[:, 1], n[:, 0], np.zeros(len(n))], axis=1)
    t = np.where(flat[:, None], [1.0, 0.0, 0.0], t / np.maximum(row_lengths(t), 1e-12)[:, None])
    b = np.where(flat[:, None], [0.0, 1.0, 0.0], cross3(n, t))
    shifted = tri.copy()
    shifted[..., 2] -= origin[:, None]
    expected = np.stack([np.einsum("mkc,mc->mk", shifted, t), np.einsum("mkc,mc->mk", shifted, b)], -1) / 1.5
    got = _face_plane_uvs(tri, n, origin, 1.5)
    assert got.tobytes() == expected.reshape(-1, 2).tobytes()
    zeros = expected[200:220] == 0.0
    assert zeros.any() and not np.signbit(expected[200:220][zeros]).any()


def test_rasterize_max_covers_large_triangles():
    grid = np.full((10, 10), -1.0)
    tri = np.array([[[0.5, 0.5, 1.0], [19.5, 0.5, 2.0], [0.5, 19.5, 3.0]]])
    rasterize_max(grid, 0.0, 0.0, 2.0, tri)
    rng = np.random.default_rng(0)
    w = rng.dirichlet([1, 1, 1], 5000)
    pts = w @ tri[0]
    r, c = (pts[:, 1] // 2).astype(int), (pts[:, 0] // 2).astype(int)
    assert np.all(pts[:, 2] <= grid[r, c] + 1e-12)
    assert grid[9, 9] == -1.0                          # the far corner is outside the triangle
    sub = subdivide(tri, 3)
    assert sub.shape == (9, 3, 3)
    assert np.isclose(np.abs(face_normals(sub)[:, 2]).sum(), np.abs(face_normals(tri)[:, 2]).sum())


def test_cross_products_and_lengths_are_numpys_to_the_bit():
    # faceted's own products keep every world the same to the hash as with np.cross and np.linalg.norm
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(1000, 3)) * 50.0, rng.normal(size=(1000, 3)) * 0.01
    assert np.array_equal(cross3(a, b), np.cross(a, b))
    assert np.array_equal(cross3(a[:, None], b[None, :3]), np.cross(a[:, None], b[None, :3]))
    assert np.array_equal(row_lengths(a), np.linalg.norm(a, axis=1))


def test_cell_raiser_raises_every_cell_each_box_touches_and_no_other():
    # boxes of every shape up to 3 x 3 cells, over several calls, some clipped at the grid's edges, against a
    # plain loop over the boxes and the cells each one covers
    rng = np.random.default_rng(3)
    rows, cols, cell = 12, 15, 2.0
    grid, expected = np.zeros((rows, cols)), np.zeros((rows, cols))
    raiser = CellRaiser(grid, 0.0, 0.0, cell)
    for _ in range(4):
        lo = rng.uniform(-3.0, cols * cell + 1.0, (60, 2)) * [1.0, rows / cols]
        hi = lo + rng.uniform(0.0, 2.0 * cell - 0.01, (60, 2))
        z = rng.uniform(0.5, 9.0, 60)
        raiser.boxes(lo, hi, z)
        for (x0, y0), (x1, y1), zmax in zip(lo - 1e-6, hi + 1e-6, z):
            c0, c1 = (np.clip(np.floor(np.array([x0, x1]) / cell), 0, cols - 1)).astype(int)
            r0, r1 = (np.clip(np.floor(np.array([y0, y1]) / cell), 0, rows - 1)).astype(int)
            block = expected[r0:r1 + 1, c0:c1 + 1]
            np.maximum(block, zmax, out=block)
    assert not np.array_equal(grid, expected)          # nothing is written before finish
    raiser.finish()
    assert np.array_equal(grid, expected)


@pytest.mark.parametrize("kind", KINDS)
def test_no_degenerate_or_nan_faces(kind):
    for obj in world(kind, 0).objects:
        assert np.all(np.isfinite(obj.vertices)) and np.all(np.isfinite(obj.uvs)), obj.name
        assert face_areas(obj).min() > 1e-7, obj.name


@pytest.mark.parametrize("kind", KINDS)
def test_uvs_are_in_tiles(kind):
    """UV area x tile² matches the metric area (planar ground projection may shrink it by the slope)."""
    spec = world(kind, 0)
    for obj in spec.objects:
        tile = spec.materials[obj.material].tile_m
        area = face_areas(obj)
        ok = area > 0.05
        if not ok.any():              # wires, small bushes: nothing big enough to measure
            continue
        ratio = uv_areas(obj)[ok] * tile ** 2 / area[ok]
        assert np.all((ratio > 0.3) & (ratio < 1.02)), (obj.name, ratio.min(), ratio.max())
        assert np.median(ratio) > 0.9, obj.name


@pytest.mark.parametrize("kind", KINDS)
def test_ground_has_no_cracks(kind):
    """The ground pieces together are one closed sheet: every inner edge is shared by exactly two faces
    (with bit-identical vertex positions), edges used once lie on the world border, none face down."""
    spec = world(kind, 0)
    pieces = ground_objects(spec)
    tri = np.concatenate([o.vertices[o.faces] for o in pieces])
    assert np.all(face_normals(tri)[:, 2] > 0)
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])[:, :, :2]
    edges = np.sort(edges.view([("x", float), ("y", float)]).reshape(-1, 2), axis=1)
    _, counts = np.unique(edges, return_counts=True, axis=0)
    assert counts.max() == 2
    once = np.unique(edges, return_counts=True, axis=0)[0][counts == 1]
    xy = np.stack([once["x"], once["y"]], -1).reshape(-1, 2) if once.dtype.names else once
    half = spec.extent[2]
    assert np.all(np.isclose(np.abs(xy), half).any(axis=1))


@pytest.mark.parametrize("template", [box_template(True), prism_template(7), cone_template(7), icosahedron_template()])
def test_primitives_face_outwards(template):
    v, f = template
    tri = v[f]
    centre = v.mean(axis=0)
    assert np.all(np.einsum("mc,mc->m", face_normals(tri), tri.mean(axis=1) - centre) > 0)


@pytest.mark.parametrize("kind", KINDS)
def test_roofs_face_up_and_buildings_are_sunk(kind):
    spec = world(kind, 0)
    for obj in spec.objects:
        if obj.category == "roof":
            n = face_normals(obj.vertices[obj.faces])
            assert np.all(n[:, 2] > 0), obj.name
    ground = ground_objects(spec)
    from tests.test_worlds_build import _ground_height
    for obj in spec.objects:
        if obj.category == "building":
            low = obj.vertices[obj.vertices[:, 2] <= np.percentile(obj.vertices[:, 2], 10)]
            g = _ground_height(spec, low[:, :2])
            ok = np.isfinite(g)
            assert ground and np.all(low[ok, 2] < g[ok]), obj.name


def test_draped_strips_stay_above_the_terrain():
    terrain = make_terrain(np.random.default_rng(3), 400.0, 2.5, 35.0)
    rng = np.random.default_rng(0)
    t = np.linspace(-180, 180, 80)
    path = np.c_[t, 40 * np.sin(t / 60.0)]
    for part in (draped_strip(terrain, path, 6.0, 0.08, 5.0),
                 straight_strips(terrain, path[:-1:3], path[1::3], 0.15, 0.08, 2.0)):
        w = rng.dirichlet([1, 1, 1], 20000)
        f = rng.integers(0, len(part.faces), len(w))
        pts = np.einsum("mk,mkc->mc", w, part.vertices[part.faces[f]])
        gap = pts[:, 2] - terrain.height_at(pts[:, :2])
        assert gap.min() > 0.03 and gap.max() < 0.13
        assert np.all(face_normals(part.vertices[part.faces])[:, 2] > 0)


def test_terrain_height_at_matches_its_triangles():
    z = np.array([[0.0, 1.0], [2.0, 5.0]])
    t = Terrain(0.0, 0.0, 1.0, z)
    # lower triangle (0,0)-(1,0)-(0,1): plane z = x + 2y; upper (1,0)-(1,1)-(0,1)
    assert np.isclose(t.height_at(np.array([0.2, 0.3])), 0.2 + 0.6)
    assert np.isclose(t.height_at(np.array([1.0, 1.0])), 5.0)
    assert np.isclose(t.height_at(np.array([0.5, 0.5])), 1.5)      # on the shared diagonal
    piece = t.piece(np.ones((1, 1), dtype=bool), 1.0)
    hits = [t.height_at(v[:2]) for v in piece.vertices]
    assert np.allclose(hits, piece.vertices[:, 2])


def test_flight_paths_follow_roads_and_streets():
    rural, urban = world("rural", 0), world("urban", 0)
    road = [o for o in rural.objects if o.category == "road"][0]
    p = rural.flight_paths[0]
    d = np.min(np.linalg.norm(road.vertices[None, :, :2] - p[:, None, :], axis=2), axis=1)
    assert d.max() < 4.0
    half = urban.extent[2]
    assert all(np.isclose(np.abs(fp).max(), half) for fp in urban.flight_paths)
    assert len(urban.flight_paths) >= 4


def test_parts_merged_in_the_stored_types_are_the_merged_float64_parts_converted():
    """concat_parts(stored=True) skips the full-size float64 copies, not a bit of the result; the Assembler
    merges with it and hands its parts over."""
    rng = np.random.default_rng(4)
    plain = faceted(rng.normal(size=(3, 12, 3)), icosahedron_template()[1][:6], 2.0)
    normals = Part(plain.vertices, plain.faces, plain.uvs, normals=np.tile([0.0, 0.6, 0.8], (len(plain.vertices), 1)))
    parts = [plain, normals.with_weights(rng.uniform(size=len(plain.vertices))), plain]
    wide, stored = concat_parts(parts), concat_parts(parts, stored=True)
    assert wide.faces.dtype == np.int64 and stored.faces.dtype == np.int32
    for name, kind in MESH_STORED_TYPES.items():
        assert getattr(stored, name).dtype == kind
        assert np.array_equal(getattr(stored, name), getattr(wide, name).astype(kind))
    assert np.array_equal(stored.vertices, wide.vertices) and stored.faces.max() == len(wide.vertices) - 1
    asm = Assembler()
    for part in parts:
        asm.add("trees", "leaves", part)
    (merged,) = asm.objects()
    assert merged.faces.tobytes() == stored.faces.tobytes() and merged.normals.tobytes() == stored.normals.tobytes()
    assert asm.objects() == []


def test_facets_with_shared_vertices_are_the_faceted_mesh_to_the_bit():
    """faceted(share_vertices=True) keeps the template's vertices shared and gives UVs per face corner; unshared,
    it is exactly what faceted() makes (degenerate faces dropped alike), and merging keeps the corner UVs where every
    part has them and unshares where parts mix."""
    from scenegen.worlds.shapes import icosphere_template

    rng = np.random.default_rng(8)
    v, f = icosphere_template(1)
    vertices = v[None] * rng.uniform(0.5, 2.0, (4, 1, 3)) + rng.normal(0.0, 10.0, (4, 1, 3))
    vertices[0, f[0, 1]] = vertices[0, f[0, 0]]               # two faces of instance 0 collapse: dropped
    normals = v[None] * np.ones((4, 1, 1))
    args = dict(v_origin=rng.uniform(0.0, 3.0, 4), weights=rng.uniform(-0.2, 1.2, (4, 1)), normals=normals)
    plain = faceted(vertices, f, 1.5, **args)
    shared = faceted(vertices, f, 1.5, share_vertices=True, **args)
    assert len(shared.faces) == len(plain.faces) == 4 * len(f) - 2 and len(shared.vertices) == 4 * len(v)
    again = shared.unshared()
    for name in ("vertices", "faces", "uvs", "weights", "normals"):
        assert getattr(again, name).tobytes() == getattr(plain, name).tobytes(), name
    kept = concat_parts([shared, shared], stored=True)
    assert kept.uv_faces is not None and len(kept.vertices) == 2 * len(shared.vertices)
    assert concat_parts([again, again], stored=True).uvs.tobytes() == kept.unshared().uvs.tobytes()
    mixed = concat_parts([shared, plain])
    assert mixed.uv_faces is None and mixed.vertices.tobytes() == concat_parts([plain, plain]).vertices.tobytes()
    flat = faceted(vertices, f, 1.5, share_vertices=True)
    assert concat_parts([shared, flat]).uv_faces is None      # no smooth normals made up for the flat part


def test_a_mesh_object_checks_its_uv_faces():
    from scenegen.spec import MeshObject

    part = faceted(icosahedron_template()[0], icosahedron_template()[1], 1.0, share_vertices=True)
    obj = MeshObject("cluster", "trees", "leaves", part.vertices, part.faces, part.uvs, uv_faces=part.uv_faces)
    assert obj.corner_uvs().shape == (20, 3, 2) and len(obj.unshared().vertices) == 60
    with pytest.raises(ValueError, match="UV face index out of range"):
        MeshObject("cluster", "trees", "leaves", part.vertices, part.faces, part.uvs[:30], uv_faces=part.uv_faces)
    with pytest.raises(ValueError, match="UVs for 12 vertices"):
        MeshObject("cluster", "trees", "leaves", part.vertices, part.faces, part.uvs)


def test_smooth_face_flags_of_creases_spheres_and_faceted_meshes():
    """Blender's smooth-shading flags: a box's faces meet at creases (flat), a sphere's are smooth; a mesh with a vertex
    per corner takes a shortcut (each vertex normal is its face's own), which must agree with the general computation
    on the same mesh with its corners in another order, degenerate faces flat."""
    from render.blender.meshes import smooth_face_flags
    from scenegen.worlds.shapes import icosphere_template

    v, f = box_template()
    assert not smooth_face_flags(v, f).any()
    v, f = icosphere_template(2)
    assert smooth_face_flags(v, f).all()
    faceted_v = v[f].reshape(-1, 3)
    faceted_v[1] = faceted_v[0]                                  # face 0 collapses
    corners = np.arange(len(faceted_v)).reshape(-1, 3)
    fast = smooth_face_flags(faceted_v, corners)
    general = smooth_face_flags(faceted_v, corners[::-1])[::-1]   # not 0 .. 3M - 1 in order: the general way
    assert np.array_equal(fast, general) and not fast[0] and fast[1:].all()


def test_terrain_pieces_find_their_quads_as_nonzero_does():
    """Terrain.piece finds a mask's quads in the block of rows and columns that hold any: the same indices in the same
    order as np.nonzero of the whole grid, for blocks, scattered cells, a full and an empty mask."""
    from scenegen.worlds.terrain import _true_cells

    rng = np.random.default_rng(4)
    masks = [np.zeros((40, 50), bool), np.ones((40, 50), bool), rng.random((40, 50)) < 0.02]
    block = np.zeros((40, 50), bool)
    block[7:19, 30:44] = rng.random((12, 14)) < 0.7
    masks.append(block)
    for mask in masks:
        for got, expected in zip(_true_cells(mask), np.nonzero(mask)):
            assert np.array_equal(got, expected) and got.dtype == expected.dtype
