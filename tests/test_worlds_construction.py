"""The construction-site landscape (the caliterra survey's land): opt-in, today's worlds unchanged; heaps raised and
a pad graded in the terrain; the site's own ground inside its outline and the fields' outside it; pipes,
machines, cabins and shrubs clear of the heaps, the haul roads and each other; crossing haul roads apart in
height (coplanar faces shadow each other black in Cycles); orbits centred on the site."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString

from scenegen.spec import Weather
from scenegen.worlds import build_world
from scenegen.worlds.assembly import Assembler
from scenegen.worlds.config import single_landscape
from scenegen.worlds.construction import SHRUBS, add_site, lines_outside, plan_site
from scenegen.worlds.fields import choose_landscape
from scenegen.worlds.ground import GroundVariation
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.rural import road_path
from scenegen.worlds.terrain import make_terrain

SITE = single_landscape("construction")


def test_construction_is_never_drawn_while_its_probability_is_zero():
    for seed in range(200):
        before = choose_landscape(np.random.default_rng(seed), 0.3, 0.2, 0.1, 0.1)
        assert choose_landscape(np.random.default_rng(seed), 0.3, 0.2, 0.1, 0.1, 0.0) == before != "construction"
    assert {choose_landscape(np.random.default_rng(s), *[getattr(SITE, p) for p in ("pasture_probability",
            "woodland_probability", "parkland_probability", "forest_probability", "construction_probability")])
            for s in range(30)} == {"construction"}


def _site(seed: int):
    rng = np.random.default_rng(seed)
    terrain = make_terrain(rng, 600.0, 2.5, 12.0)
    before = terrain.z.copy()
    road = LineString(road_path(rng, 300.0))
    plan = plan_site(rng, terrain, 300.0, road.buffer(12.0))
    asm, lib = Assembler(), MaterialLibrary(rng, Weather())
    features = add_site(asm, lib, rng, terrain, GroundVariation(rng, 600.0), plan, road)
    return terrain, before, road, plan, features, asm.objects()


@pytest.mark.parametrize("seed", range(5))
def test_heaps_rise_out_of_the_terrain_and_the_pad_is_graded_flat(seed):
    terrain, before, road, plan, _, _ = _site(seed)
    vx, vy = terrain.vertex_xy()
    xy = np.stack([vx, vy], -1)
    assert plan.heaps, "a site without a spoil heap"
    for heap in plan.heaps:
        crest = heap.distance(xy) < 0.3
        assert np.all(terrain.z[crest] - before[crest] > 0.3 * heap.height)
        assert heap.footprint().within(plan.outline) and not heap.footprint().intersects(road.buffer(12.0))
    if plan.pad is not None:
        on_pad = shapely.contains_xy(plan.pad.buffer(-1.0), vx, vy)
        assert np.ptp(terrain.z[on_pad]) < 1e-6               # graded to one level
    far = ~shapely.contains_xy(plan.outline.buffer(20.0), vx, vy)
    assert np.array_equal(terrain.z[far], before[far])        # nothing changes outside the site


@pytest.mark.parametrize("seed", range(8))
def test_what_stands_on_the_site_is_clear_of_the_heaps_and_the_roads(seed):
    terrain, _, road, plan, features, objects = _site(seed)
    heaps = shapely.unary_union([h.footprint() for h in plan.heaps])
    roads = shapely.unary_union([LineString(r).buffer(3.0) for r in features.haul_roads] + [road.buffer(3.0)])
    assert features.haul_roads and roads.area > 0
    for obj in objects:
        if obj.category in ("prop", "vehicle"):
            base = obj.vertices[obj.vertices[:, 2] < terrain.height_at(obj.vertices[:, :2]) + 0.2]   # on the ground
            assert not np.any(shapely.contains_xy(heaps, base[:, 0], base[:, 1])), obj.name
            assert not np.any(shapely.contains_xy(roads.buffer(-1.0), base[:, 0], base[:, 1])), obj.name
        if obj.category == "ground":
            inside = shapely.contains_xy(plan.outline.buffer(1e-6), obj.vertices[:, 0], obj.vertices[:, 1])
            assert inside.all(), obj.name                     # the site's ground lies within its outline
    kinds = {c.name for c in features.candidates}
    assert "spoil_heap" in kinds and kinds & {"excavator", "dump_truck", "bulldozer"}, kinds


def test_crossing_haul_roads_lie_at_different_heights():
    for seed in range(6):
        terrain, _, _, _, features, objects = _site(seed)
        track = next(o for o in objects if o.category == "track")
        lifts = np.round(track.vertices[:, 2] - terrain.height_at(track.vertices[:, :2]), 3)
        if len({tuple(np.round(r[0])) for r in features.haul_roads}) > 1:
            assert len(np.unique(lifts)) > 1
            assert np.min(np.diff(np.unique(lifts))) >= 0.015 - 1e-6
            return
    pytest.fail("six sites with a single haul road")


def test_a_construction_world_keeps_its_fields_woods_and_farms_outside_the_site():
    for seed in range(3):
        spec = build_world("rural", seed, SITE)
        cover = site_cover(next(o for o in spec.objects if o.name == "ground_site"))
        assert cover.area > 140.0 ** 2
        assert not any(o.name.startswith("ground_yard") for o in spec.objects)     # no farm
        inner = cover.buffer(-1.0)
        for o in spec.objects:
            if o.name.startswith("field_"):                  # fields and woods' floors: only outside the site
                centres = o.vertices[o.faces].mean(1)
                assert not shapely.contains_xy(inner, centres[:, 0], centres[:, 1]).any(), o.name
            if o.category == "tree" and o.name.endswith("_trunks") and o.name.split("_")[1] not in SHRUBS:
                assert not shapely.contains_xy(cover.buffer(-6.0), o.vertices[:, 0], o.vertices[:, 1]).any(), o.name
        for path in spec.flight_paths:                         # forward flights and flyovers stay over the site
            assert cover.buffer(25.0).contains(LineString(path)), seed
        assert spec.poi_kind in ("landmark", "point", "building")
        assert shapely.contains_xy(cover.buffer(20.0), *spec.poi[:2]), spec.poi


def site_cover(site_object) -> shapely.Geometry:
    """The land a ground object covers: the union of its triangles."""
    tri = site_object.vertices[site_object.faces][:, :, :2]
    return shapely.unary_union(shapely.polygons(tri)).buffer(0.01)


def test_farm_tracks_are_cut_where_the_site_lies():
    area = shapely.box(-10.0, -10.0, 10.0, 10.0)
    pieces = lines_outside([np.array([[-30.0, 0.0], [30.0, 0.0]]), np.array([[-5.0, 0.0], [5.0, 0.0]])], area)
    assert len(pieces) == 2 and all(LineString(p).length == pytest.approx(20.0) for p in pieces)
    assert not any(LineString(p).intersects(area.buffer(-1e-6)) for p in pieces)
