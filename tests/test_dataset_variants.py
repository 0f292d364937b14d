"""Variants keep the layout: same static geometry and flight where only weather or time changes, the same
flight but other geometry where buildings are removed (whole buildings, roofs included). No rendering."""

from pathlib import Path

import numpy as np
import pytest

from render.config import RenderConfig
from render.pipeline import prepare
from scenegen.config import build_dataclass
from scenegen.dataset.buildings import WALL_CATEGORIES, building_sites, may_be_building_part
from scenegen.dataset.plan import load_plan, parse_plan
from scenegen.dataset.tasks import plan_tasks
from scenegen.dataset.variants import BuildingRemoval, geometry_hash
from scenegen.worlds import build_world
from scenegen.worlds.config import WorldConfig

PLANS = Path(__file__).resolve().parents[1] / "plans"


def _job(task, tmp_path):
    values = task.render_values() | {"out": str(tmp_path / task.name)}
    return prepare(build_dataclass(RenderConfig, values), task.edit())


@pytest.fixture(scope="module")
def tiny_jobs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("variants")
    tasks = {t.name: t for t in plan_tasks(load_plan(PLANS / "tiny.toml"))}
    base = "urban-flyover-000105"
    return {kind: _job(tasks[name], tmp) for kind, name in
            (("base", base), ("dusk", f"{base}-dusk"), ("fewer", f"{base}-fewer-buildings"))}


def test_weather_variant_shares_geometry_and_flight_but_not_the_sky(tiny_jobs):
    base, dusk = tiny_jobs["base"], tiny_jobs["dusk"]
    assert geometry_hash(dusk.spec) == geometry_hash(base.spec)
    assert dusk.spec_hash != base.spec_hash
    assert dusk.spec.sun.elevation_deg == 8.0 and dusk.spec.sky.kind == "overcast"
    assert (base.spec.sun.elevation_deg, base.spec.sky.kind) != (8.0, "overcast")
    np.testing.assert_array_equal(dusk.trajectory.poses, base.trajectory.poses)


def test_building_variant_flies_the_same_path_over_other_geometry(tiny_jobs):
    base, fewer = tiny_jobs["base"], tiny_jobs["fewer"]
    assert geometry_hash(fewer.spec) != geometry_hash(base.spec)
    np.testing.assert_array_equal(fewer.trajectory.poses, base.trajectory.poses)
    assert (fewer.spec.sun, fewer.spec.sky, fewer.spec.weather) == (base.spec.sun, base.spec.sky, base.spec.weather)
    _, before = building_sites(base.spec)
    labels, after = building_sites(fewer.spec)
    assert before >= 4 and after == before - round(0.5 * before)
    # every roof, chimney, balcony ... left still stands on walls: none floats where its walls went
    _assert_parts_attached(fewer.spec, labels)
    # everything free-standing is untouched
    def others(spec):
        return {o.name: o for o in spec.objects if not may_be_building_part(o.category)
                and o.category not in WALL_CATEGORIES}
    a, b = others(base.spec), others(fewer.spec)
    assert a.keys() == b.keys()
    for name in a:
        np.testing.assert_array_equal(a[name].vertices, b[name].vertices)
    assert fewer.spec.heights.heights.max() <= base.spec.heights.heights.max()
    assert fewer.spec.heights.heights.sum() < base.spec.heights.heights.sum()


def _assert_parts_attached(spec, labels) -> None:
    """Every face of a category that is not free-standing belongs to a building site."""
    parts = [i for i, obj in enumerate(spec.objects) if may_be_building_part(obj.category)]
    assert parts
    for i in parts:
        category = spec.objects[i].category
        assert i in labels and (labels[i] >= 0).all(), (
            f"category {category!r} is neither attached to walls nor free-standing: if the generators now make "
            f"it stand on its own, add it to FREE_STANDING_CATEGORIES in scenegen/dataset/buildings.py")


def test_every_building_part_the_generators_make_is_found(tiny_jobs):
    spec = tiny_jobs["base"].spec
    _assert_parts_attached(spec, building_sites(spec)[0])
    for seed in (3, 4):
        rural = build_world("rural", seed, WorldConfig())
        _assert_parts_attached(rural, building_sites(rural)[0])


def test_building_removal_is_seeded(tiny_jobs):
    spec = tiny_jobs["base"].spec
    first = geometry_hash(BuildingRemoval(0.3, 7).apply(spec))
    assert first == geometry_hash(BuildingRemoval(0.3, 7).apply(spec))
    assert first != geometry_hash(BuildingRemoval(0.3, 8).apply(spec))
    assert geometry_hash(spec) == geometry_hash(tiny_jobs["base"].spec)     # the input is not modified


def test_rural_farm_buildings_are_removed_whole(tmp_path):
    plan = parse_plan({"seeds": [3, 4], "frames": 2, "render": {"resolution": "64x64"},
                       "world": {"size_m": 400.0, "rural_grid_m": 5.0},
                       "groups": [{"scene": "rural", "trajectory": "flyover", "count": 1}],
                       "variants": [{"name": "no-farms", "remove_buildings": 1.0}]}, "plan test")
    base, gone = (_job(t, tmp_path) for t in plan_tasks(plan))
    _, n = building_sites(base.spec)
    assert n >= 2
    assert not any(o.category in WALL_CATEGORIES or may_be_building_part(o.category) for o in gone.spec.objects)


@pytest.mark.parametrize("changes, check", [
    ({"rain": True}, lambda s: s.weather.rain and s.sky.kind == "overcast"),
    ({"sky": "clear"}, lambda s: s.sky.kind == "clear" and not s.weather.rain),
    ({"haze_distance_m": 250.0}, lambda s: s.weather.haze_distance_m == 250.0),
    ({"haze_distance_m": 0.0}, lambda s: s.weather.haze_distance_m == 0.0),
    ({"sun_azimuth_deg": 90.0, "sun_elevation_deg": [30.0, 30.0]},
     lambda s: s.sun.azimuth_deg == 90.0 and s.sun.elevation_deg == 30.0),
])
def test_weather_changes_happen_and_leave_the_layout(changes, check):
    plan = parse_plan({"seeds": [0, 10], "render": {}, "world": {"size_m": 400.0, "urban_grid_m": 8.0},
                       "groups": [{"scene": "urban", "trajectory": "orbit", "count": 2}],
                       "variants": [{"name": "v"} | changes]}, "plan test")
    tasks = plan_tasks(plan)
    for base in [t for t in tasks if t.variant is None]:
        variant = next(t for t in tasks if t.base == base.name)
        a = build_world("urban", base.seed, build_dataclass(WorldConfig, base.world))
        b = build_world("urban", variant.seed, build_dataclass(WorldConfig, variant.world))
        assert check(b), (changes, b.sun, b.sky, b.weather)
        assert geometry_hash(a) == geometry_hash(b)
