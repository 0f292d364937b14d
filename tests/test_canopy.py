"""The lower canopy under a wood's crowns (scenegen.worlds.canopy): it fills the gaps between crowns with leaves
above the floor, leaves the crowns' tops standing out of it, falls to the ground at the wood's edge and over roads,
faces upwards, and changes nothing else in a world (no random draw)."""

from __future__ import annotations

import dataclasses

import numpy as np
import trimesh
from shapely.geometry import box

from scenegen.worlds import build_world
from scenegen.worlds import canopy
from scenegen.worlds.canopy import canopy_fill
from scenegen.worlds.config import single_landscape
from scenegen.worlds.terrain import make_terrain
from scenegen.worlds.woods import woodlot

RECT = (0.0, 0.0, 80.0, 60.0)


def _wood(seed: int, closed: bool):
    rng = np.random.default_rng(seed)
    terrain = make_terrain(rng, 400.0, 2.5, 12.0)
    xy, kinds, age, _ = woodlot(rng, RECT, (1.0, 0.0, 0.0), closed=closed)
    return terrain, xy, kinds, age


def _top_above_ground(part, terrain):
    """Highest point of the fill above the ground in each 1 m cell of the rect's interior (10 m from its edges),
    from a ray cast straight down; NaN where no ray hits it."""
    mesh = trimesh.Trimesh(part.vertices, part.faces, process=False)
    gx, gy = np.meshgrid(np.arange(10.5, 70.0, 1.0), np.arange(10.5, 50.0, 1.0))
    origins = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, 500.0)], axis=1)
    locations, rays, _ = mesh.ray.intersects_location(origins, np.tile([0.0, 0.0, -1.0], (len(origins), 1)),
                                                      multiple_hits=False)
    top = np.full(len(origins), np.nan)
    top[rays] = locations[:, 2] - terrain.height_at(locations[:, :2])
    return top


def test_the_fill_covers_the_floor_between_crowns_and_stays_under_their_tops():
    for seed, closed in ((0, False), (1, True), (2, False)):
        terrain, xy, kinds, age = _wood(seed, closed)
        part = canopy_fill(terrain, RECT, xy, kinds, age, 3.0)
        top = _top_above_ground(part, terrain)
        covered = np.isfinite(top) & (top > 4.0)
        assert covered.mean() > 0.95, (seed, covered.mean())     # leaves, not the floor, but in clearings
        trees = np.array([k != "bush" for k in kinds])
        # the crowns' upper parts rise out of it: the fill stays below the tallest crown tops of the wood
        assert np.nanmax(top) < 0.8 * 28.0 * age[trees].max()


def test_the_fill_falls_to_the_ground_at_the_edge_and_over_blocked_land_and_faces_up():
    terrain, xy, kinds, age = _wood(3, True)
    road = box(30.0, -5.0, 36.0, 65.0)
    part = canopy_fill(terrain, RECT, xy, kinds, age, 3.0, blocked=road)
    v = part.vertices
    lift = v[:, 2] - terrain.height_at(v[:, :2])
    on_edge = (np.isclose(v[:, 0], RECT[0]) | np.isclose(v[:, 0], RECT[2]) | np.isclose(v[:, 1], RECT[1])
               | np.isclose(v[:, 1], RECT[3]))
    assert np.allclose(lift[on_edge], 0.0)
    on_road = (v[:, 0] > 30.0) & (v[:, 0] < 36.0)
    assert on_road.any() and np.allclose(lift[on_road], 0.0)
    assert lift.max() > 8.0 and v[:, 0].min() >= RECT[0] and v[:, 0].max() <= RECT[2]
    normals = trimesh.Trimesh(v, part.faces, process=False).face_normals
    assert (normals[:, 2] > 0.0).all()                               # wound upwards, the walls included
    # every triangle's texture at its true size, the steep walls too (planar UVs would stretch them down the slope)
    corners = v[part.faces]
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    uv = part.uvs[part.faces] * 3.0
    uv_area = 0.5 * np.abs(np.cross(uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]))
    ratio = uv_area / area                    # near-level faces keep planar UVs (parts.faceted): within 5 %
    assert np.all((ratio > 0.95) & (ratio < 1.0 + 1e-6)) and (normals[:, 2] < 0.5).any()
    level = normals[:, 2] > 0.99                                        # and level parts keep the ground's UVs
    assert level.sum() > 20
    assert np.allclose(part.uvs[part.faces[level]] * 3.0, v[part.faces[level]][..., :2], atol=0.05)


def test_no_trees_no_fill_and_bushes_take_no_part():
    terrain, _, _, _ = _wood(4, False)
    assert len(canopy_fill(terrain, RECT, np.zeros((0, 2)), np.array([], dtype="<U8"), np.zeros(0), 3.0)) == 0
    bushes = canopy_fill(terrain, RECT, np.array([[40.0, 30.0]]), np.array(["bush"]), np.ones(1), 3.0)
    assert len(bushes) == 0


def test_a_world_with_the_fill_keeps_everything_else_and_adds_it_to_its_woods():
    for landscape in ("forest", "parkland", "woodland"):
        cfg = single_landscape(landscape)
        plain = build_world("rural", 5, cfg)
        filled = build_world("rural", 5, dataclasses.replace(cfg, canopy_fill=True))
        fills = [o for o in filled.objects if o.name.startswith("canopy_")]
        rest = [o for o in filled.objects if not o.name.startswith("canopy_")]
        assert fills and all(o.category == "tree" for o in fills)
        assert [o.name for o in rest] == [o.name for o in plain.objects]
        for a, b in zip(rest, plain.objects):
            assert a.material == b.material and np.array_equal(a.vertices, b.vertices), a.name
        assert filled.materials == plain.materials and filled.sun == plain.sun
        assert not any(o.name.startswith("canopy_") for o in plain.objects)


def test_the_lift_is_the_highest_profile_of_any_tree_over_each_cell(monkeypatch):
    """_lift_over_ground visits each tree's window of cells, many trees a pass; the same lift from every tree over
    every cell of the grid (no window, no batching)."""
    terrain, xy, kinds, age = _wood(4, True)
    trees = np.array([k != "bush" for k in kinds])
    xy, kinds, age = xy[trees], kinds[trees], age[trees]
    xs, ys = np.linspace(0.0, 80.0, 54), np.linspace(0.0, 60.0, 41)
    level, radius, fall = canopy._expected_crowns(kinds, age)
    gx, gy = np.meshgrid(xs, ys)
    d = np.hypot(gx[..., None] - xy[:, 0], gy[..., None] - xy[:, 1])          # (rows, cols, trees)
    dome = level - fall * (d / radius) ** 2
    skirt = (level - fall) * (1.0 - (d - radius) / canopy.SKIRT_M)
    expected = np.where(d <= radius, dome, np.where(d <= radius + canopy.SKIRT_M, skirt, 0.0)).max(axis=-1)
    for per_pass in (1, 7, 1024):
        monkeypatch.setattr(canopy, "TREES_PER_PASS", per_pass)
        lift = canopy._lift_over_ground(xy, kinds, age, xs, ys, gx.shape)
        np.testing.assert_allclose(lift, np.maximum(expected, 0.0), rtol=0, atol=1e-12)
