"""The rural landscapes a seed can draw: today's draw unchanged while parkland and forest are off, parkland's paths,
riding ring, pitch, car park and lone trees where they belong, forest covering most of the land; the survey
landscapes' few farms, orbits over the land and closed canopies."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
import trimesh
from scipy.spatial import cKDTree
from shapely.geometry import LineString, MultiPoint, box

from scenegen.errors import UserError
from scenegen.spec import Weather
from scenegen.worlds import build_world
from scenegen.worlds.assembly import Assembler
from scenegen.worlds.config import LANDSCAPE_PROBABILITIES, WorldConfig, single_landscape
from scenegen.worlds.fields import LANDSCAPES, choose_landscape
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.parkland import LIFT_M, add_parkland
from scenegen.worlds.rural import _yards, road_path
from scenegen.worlds.terrain import make_terrain
from scenegen.worlds.vegetation import add_trees
from scenegen.worlds.woods import woodlot

PARK = single_landscape("parkland")
FOREST = single_landscape("forest")


def test_the_draw_of_todays_landscapes_is_unchanged_while_the_new_ones_are_off():
    for seed in range(200):
        u = np.random.default_rng(seed).random()
        before = "woodland" if u < 0.2 else "pasture" if u < 0.2 + 0.3 else "arable"     # the draw before parkland
        assert choose_landscape(np.random.default_rng(seed), 0.3, 0.2, 0.0, 0.0) == before
    drawn = {choose_landscape(np.random.default_rng(s), 0.16, 0.16, 0.16, 0.16, 0.16) for s in range(200)}
    assert drawn == set(LANDSCAPES)


def test_landscape_probabilities_over_one_are_refused():
    with pytest.raises(UserError, match="must not exceed 1"):
        WorldConfig(parkland_probability=0.6, woodland_probability=0.3, pasture_probability=0.3)
    with pytest.raises(UserError, match="probability"):
        WorldConfig(forest_probability=-0.1)


def test_a_single_landscape_is_drawn_every_time_and_an_unknown_one_is_refused():
    for name in LANDSCAPES:
        cfg = single_landscape(name)
        shares = [getattr(cfg, p) for p in LANDSCAPE_PROBABILITIES]
        assert {choose_landscape(np.random.default_rng(s), *shares) for s in range(50)} == {name}
    with pytest.raises(UserError, match="unknown landscape 'moor'; choose one of arable, pasture"):
        single_landscape("moor")


def _park(seed: int):
    rng = np.random.default_rng(seed)
    terrain = make_terrain(rng, 600.0, 2.5, 12.0)
    asm, lib = Assembler(), MaterialLibrary(rng, Weather())
    meadows = [(-300.0, -300.0, -60.0, -120.0), (0.0, 0.0, 200.0, 120.0), (-50.0, 150.0, 40.0, 290.0)]
    blocked = [box(-10.0, -10.0, 30.0, 150.0)]           # a farm yard across two meadows
    return terrain, asm.objects, meadows, blocked, add_parkland(asm, lib, rng, terrain, meadows, blocked)


@pytest.mark.parametrize("seed", range(6))
def test_park_features_lie_on_the_meadows_clear_of_what_was_there_and_of_each_other(seed):
    terrain, objects, meadows, blocked, park = _park(seed)
    meadow_land = shapely.unary_union([box(*m) for m in meadows])
    assert len(park.candidates) <= 3 and all(c.kind == "landmark" for c in park.candidates)
    placed = park.blocked[-len(park.candidates):] if park.candidates else []     # after the paths' clearances
    for i, spot in enumerate(placed):
        core = spot.buffer(-3.0)                         # the feature itself, without its clearance
        assert core.within(meadow_land.buffer(1e-6)), park.candidates[i]
        assert not core.intersects(blocked[0]), park.candidates[i]
        for other in placed[i + 1:]:
            assert not core.intersects(other.buffer(-3.0))
    assert all(g.area > 0 for g in park.blocked) and park.blocked
    for obj in objects():
        if obj.category in ("path", "ground", "marking", "road"):
            lift = obj.vertices[:, 2] - terrain.height_at(obj.vertices[:, :2])
            assert np.all((lift > 0.0) & (lift < LIFT_M + 0.05)), obj.name      # draped, not floating or buried
    lone = park.trees[-1][0]
    assert len(lone) >= 20 and MultiPoint(lone).within(meadow_land)


def test_every_park_feature_appears_over_a_few_seeds():
    names = {c.name for seed in range(8) for c in _park(seed)[4].candidates}
    assert names == {"riding_ring", "sports_pitch", "car_park"}


def test_a_parkland_world_has_paths_and_no_tree_stands_on_its_ring_or_pitch():
    seen = set()
    for seed in range(4):
        spec = build_world("rural", seed, PARK)
        assert any(o.category == "path" for o in spec.objects)
        trees = np.concatenate([o.vertices for o in spec.objects if o.category == "tree"])
        for kind, material in (("riding_ring", "sand"), ("sports_pitch", "lawn")):
            for o in spec.objects:
                if o.category != "ground" or not o.material.startswith(material) or o.name.startswith("ground_yard"):
                    continue
                seen.add(kind)
                area = MultiPoint(o.vertices[:, :2]).convex_hull.buffer(-0.5)
                inside = trees[shapely.contains_xy(area, trees[:, 0], trees[:, 1])]
                if len(inside):                # crowns may overhang; nothing may stand on it (trunks, bushes)
                    _, nearest = cKDTree(o.vertices[:, :2]).query(inside[:, :2])
                    assert np.all(inside[:, 2] - o.vertices[nearest, 2] > 2.0), (seed, kind)
    assert seen, "four parkland worlds without a ring or a pitch"


def test_a_forest_world_is_mostly_wood():
    spec = build_world("rural", 3, FOREST)
    fields = [o for o in spec.objects if o.name.startswith("field_")]
    wooded = [o for o in fields if o.material.startswith("forest_floor")]
    assert len(wooded) >= 0.7 * len(fields)


def test_survey_landscapes_keep_at_most_one_farm_and_orbit_the_land():
    cfg = WorldConfig(farmsteads=[2, 3])
    terrain = make_terrain(np.random.default_rng(0), 600.0, 2.5, 10.0)
    road = LineString(road_path(np.random.default_rng(1), 300.0))
    counts = [len(_yards(np.random.default_rng(s), cfg, road, 300.0, terrain, survey=True)) for s in range(12)]
    assert max(counts) == 1 and min(counts) == 0          # one farm now and then, never a hamlet of them
    assert min(len(_yards(np.random.default_rng(s), cfg, road, 300.0, terrain)) for s in range(12)) >= 2
    kinds = [build_world("rural", seed, cfg).poi_kind for seed in range(4) for cfg in (PARK, FOREST)]
    assert sum(k in ("farmstead", "building") for k in kinds) <= 1, kinds


def _canopy_cover(seed: int, closed: bool) -> float:
    """The share of 1 m cells inside a broadleaf wood (10 m from its edges) under a crown, seen from above."""
    rng = np.random.default_rng(seed)
    terrain = make_terrain(rng, 400.0, 2.5, 0.0)
    asm, lib = Assembler(), MaterialLibrary(rng, Weather())
    xy, kinds, age, detail = woodlot(rng, (0.0, 0.0, 70.0, 70.0), (1.0, 0.0, 0.0), closed=closed)
    add_trees(asm, lib, rng, terrain, xy, list(kinds), age, detail)
    crowns = trimesh.util.concatenate([trimesh.Trimesh(o.vertices, o.faces, process=False) for o in asm.objects()
                                       if o.category == "tree" and not o.name.endswith("_trunks")])
    points, _ = trimesh.sample.sample_surface(crowns, 300_000, seed=0)
    inner = points[np.all((points[:, :2] >= 10.0) & (points[:, :2] < 60.0), axis=1), :2]
    cells = np.zeros((50, 50), dtype=bool)
    cells[tuple(np.floor(inner - 10.0).astype(int).T)] = True
    return float(cells.mean())


def test_a_closed_wood_is_one_canopy_from_above():
    covers = [(_canopy_cover(seed, False), _canopy_cover(seed, True)) for seed in range(3)]
    assert all(closed > open_ for open_, closed in covers), covers
    assert min(closed for _, closed in covers) >= 0.8, covers


def _far_forest(spec) -> float:
    """The share of the horizon ring's vertices under distant forest (its blend weight towards the forest)."""
    rings = [o for o in spec.objects if o.category == "horizon" and o.weights is not None]
    return float(np.concatenate([o.weights for o in rings]).mean())


def test_the_survey_landscapes_see_forest_to_the_horizon():
    # a seed draws the same far land whatever its landscape; the survey landscapes give more of it to forest
    for seed in range(3):
        farmland = _far_forest(build_world("rural", seed, single_landscape("arable")))
        for cfg in (PARK, FOREST):
            survey = _far_forest(build_world("rural", seed, cfg))
            assert survey > 0.6 and survey > farmland + 0.15, (seed, survey, farmland)
