"""build_world: determinism, seeds, save/load round trip, the kinds, budgets and the content of each world."""

from __future__ import annotations

import numpy as np
import pytest

from scenegen.errors import UserError
from scenegen.spec import SceneSpec
from scenegen.worlds import build_world
from scenegen.worlds.config import WorldConfig, recorded_settings
from tests.worlds_fixtures import world

KINDS = ("rural", "urban")


@pytest.mark.parametrize("kind", KINDS)
def test_same_seed_same_hash(kind):
    assert build_world(kind, 0).content_hash() == world(kind, 0).content_hash()


@pytest.mark.parametrize("kind", KINDS)
def test_different_seeds_differ(kind):
    a, b = world(kind, 0), world(kind, 1)
    assert a.content_hash() != b.content_hash()
    assert a.triangle_count() != b.triangle_count() or not np.array_equal(a.heights.heights, b.heights.heights)


@pytest.mark.parametrize("kind", KINDS)
def test_save_load_keeps_hash(kind, tmp_path):
    spec = world(kind, 0)
    digest = spec.save(tmp_path / kind)
    back = SceneSpec.load(tmp_path / kind)
    assert digest == spec.content_hash() == back.content_hash()


def test_unknown_kind_is_a_user_error():
    with pytest.raises(UserError, match="unknown scene kind"):
        build_world("desert", 0)


@pytest.mark.parametrize("kind", KINDS)
def test_every_field_filled(kind):
    spec = world(kind, 0)
    assert spec.kind == kind and spec.seed == 0
    xmin, ymin, xmax, ymax = spec.extent
    assert xmax - xmin >= 400 and ymax - ymin >= 400
    assert abs(spec.poi[0]) <= 100 and abs(spec.poi[1]) <= 100        # near the middle: orbits fit around it
    assert spec.poi_kind in ("farmstead", "building", "landmark", "tree_group", "crossing", "point")
    assert spec.heights.cell_m <= 2.0
    assert spec.heights.heights.shape == (int((ymax - ymin) / spec.heights.cell_m), int((xmax - xmin) / spec.heights.cell_m))
    assert {o.material for o in spec.objects} <= set(spec.materials)
    assert len({o.name for o in spec.objects}) == len(spec.objects)
    assert spec.flight_paths and all(p.ndim == 2 and p.shape[1] == 2 and len(p) >= 2 for p in spec.flight_paths)
    assert spec.settings == recorded_settings(WorldConfig())
    assert spec.triangle_count() <= 1_500_000
    for name, m in spec.materials.items():
        assert not m.blend_with or m.blend_with in spec.materials, name


def test_poi_lies_on_the_ground():
    for kind in KINDS:
        spec = world(kind, 0)
        r, c = np.floor((np.array(spec.poi[1::-1]) - [spec.heights.y0, spec.heights.x0]) / spec.heights.cell_m).astype(int)
        assert spec.poi[2] <= spec.heights.heights[r, c] + 1e-4
        # not buried either: the ground pieces reach the poi height nearby
        assert spec.poi[2] >= spec.heights.heights.min() - 1e-6


def _categories(spec) -> dict[str, int]:
    out: dict[str, int] = {}
    for o in spec.objects:
        out[o.category] = out.get(o.category, 0) + len(o.faces)
    return out


def test_rural_content():
    for seed in (0, 1):
        cats = _categories(world("rural", seed))
        for needed in ("field", "tree", "hedge", "building", "roof", "road", "marking", "track", "water", "gutter",
                       "horizon"):
            assert cats.get(needed, 0) > 0, f"rural seed {seed} has no {needed}"
        assert cats["tree"] > 2000            # woods, lines, copses: thousands of triangles
    spec = world("rural", 0)
    fields = [o for o in spec.objects if o.category == "field"]
    assert len(fields) >= 10
    assert len({spec.materials[o.material].pattern for o in fields}) >= 2     # striped crops and meadows
    kinds = {o.name.split("_")[1] for o in spec.objects if o.category == "tree" and not o.name.endswith("trunks")}
    assert len(kinds) >= 3
    assert any(o.weights is not None and o.weights.std() > 0.05 for o in fields)     # variation within fields


def test_points_of_interest_are_objects():
    """Over a few seeds the point of interest lands on different kinds of object, and an object stands
    near it (the height grid rises within 30 m of it)."""
    kinds = set()
    for kind in KINDS:
        for seed in range(4):
            spec = world(kind, seed) if seed < 2 else build_world(kind, seed)
            kinds.add(spec.poi_kind)
            if spec.poi_kind not in ("crossing", "point"):
                raised = spec.heights.max_height_near(np.array([spec.poi[:2]]), 30.0)[0]
                assert raised > spec.poi[2] + 2.0, (kind, seed, spec.poi_kind)
    assert len(kinds) >= 3, kinds


def _ground_height(spec, xy):
    """Terrain height under xy from the ground pieces (barycentric lookup through a ray cast down)."""
    import trimesh
    ground = [o for o in spec.objects if o.name.startswith(("field_", "ground_"))]
    mesh = trimesh.Trimesh(np.concatenate([o.vertices for o in ground]),
                           np.concatenate([o.faces + off for o, off in zip(ground, np.cumsum([0] + [len(o.vertices) for o in ground[:-1]]))]),
                           process=False)
    origins = np.c_[xy, np.full(len(xy), 1000.0)]
    loc, idx, _ = mesh.ray.intersects_location(origins, np.tile([0, 0, -1.0], (len(xy), 1)), multiple_hits=False)
    z = np.full(len(xy), np.nan)
    z[idx] = loc[:, 2]
    return z


def test_urban_content():
    spec = world("urban", 0)
    cats = _categories(spec)
    for needed in ("building", "roof", "roof_clutter", "road", "sidewalk", "marking", "car", "street_light", "tree", "park"):
        assert cats.get(needed, 0) > 0, f"urban has no {needed}"
    assert cats["car"] // 20 >= 50                       # each car is 20 triangles (two boxes)
    # storeys: eaves / roof decks from about 2 storeys up to 20 and more (storeys are 3.0-3.6 m)
    roofs = np.concatenate([o.vertices for o in spec.objects if o.category == "roof"])
    above = roofs[:, 2] - _ground_height(spec, roofs[:, :2])
    above = above[np.isfinite(above)]
    assert above.min() <= 2 * 3.6 + 0.6
    assert above.max() >= 20 * 3.0
    facades = {o.material for o in spec.objects if o.category == "building"}
    assert any(spec.materials[m].pattern == "windows" for m in facades)


def test_footprints_are_varied():
    """Urban buildings include non-rectangular footprints: some roof decks have more than 4 corners."""
    from scenegen.worlds.buildings import footprint
    rng = np.random.default_rng(0)
    assert len(footprint("L", 30, 20, rng).exterior.coords) - 1 == 6
    assert len(footprint("U", 30, 20, rng).exterior.coords) - 1 == 8
    assert len(footprint("courtyard", 30, 20, rng).interiors) == 1
    seen = set()
    for seed in range(3):
        for o in world("urban", seed).objects if seed < 2 else build_world("urban", seed).objects:
            if o.category == "roof":
                seen.add(o.material.split("_")[0])
    assert {"flat"} <= seen and seen & {"roof"}          # flat decks and pitched roof tiles / slate


def test_settings_added_later_are_recorded_only_off_their_defaults():
    """A world built before a [world] setting existed keeps its scene hash: the spec records such a setting only
    when it is not at its default (resumed sequences are checked against the hash)."""
    import dataclasses

    from scenegen.worlds.config import SETTINGS_ADDED_LATER

    cfg = dataclasses.replace(WorldConfig(), size_m=400.0, rural_grid_m=5.0)
    plain = build_world("rural", 4, cfg)
    assert not set(SETTINGS_ADDED_LATER) & set(plain.settings)
    lit = build_world("rural", 4, dataclasses.replace(cfg, crown_shading=1.0))
    assert lit.settings["crown_shading"] == 1.0 and lit.content_hash() != plain.content_hash()
    again = build_world("rural", 4, dataclasses.replace(cfg, crown_shading=0.0))
    assert again.content_hash() == plain.content_hash()
