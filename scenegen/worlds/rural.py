"""The rural world: rolling hills, patchwork fields with their crops, hedgerows, tree lines and walls, woods,
farmsteads, a road with a power line, worn farm tracks, a footpath, ponds and the land to the horizon.

The seed draws the landscape (WorldConfig's probabilities): arable farmland, pasture, woodland, parkland (the
park's paths, rings and lone trees from scenegen.worlds.parkland), forest, or a construction site in rough
grassland (scenegen.worlds.construction: no farms, the fields and woods kept outside the site)."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box

from scenegen import same_bits
from scenegen.spec import SceneSpec
from scenegen.worlds.assembly import Assembler
from scenegen.worlds.buildings import flat_surface
from scenegen.worlds.canopy import add_canopy_fills
from scenegen.worlds.config import WorldConfig
from scenegen.worlds.construction import SitePlan, add_site, lines_outside, plan_site
from scenegen.worlds.environment import draw_environment
from scenegen.worlds.farmstead import FarmPlan, build_farmstead, plan_farmstead
from scenegen.worlds.fields import add_field, add_grass_relief, choose_crop, choose_landscape
from scenegen.worlds.ground import GroundVariation, wandering_path, worn_strip
from scenegen.worlds.horizon import add_horizon
from scenegen.worlds.infrastructure import power_line
from scenegen.worlds.layout import jittered_grid, outside, partition, snap
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.parkland import add_parkland
from scenegen.worlds.poi import KIND_WEIGHTS, SITE_KIND_WEIGHTS, SURVEY_KIND_WEIGHTS, Candidate, choose_poi
from scenegen.worlds.props import CAR, boxy_vehicle, dashes, draped_strip, farm_machine, round_bales, straight_strips
from scenegen.worlds.seeding import child_rngs
from scenegen.worlds.terrain import Terrain, carve_pond, make_terrain
from scenegen.worlds.vegetation import add_trees
from scenegen.worlds.woods import (EDGE_KINDS, EDGE_WEIGHTS, FOREST_WOODLOT_STYLES, INTERIOR_DETAIL, PARK_EDGE_WEIGHTS,
                                   PARK_WOODLOT_STYLES, WOODLOT_STYLES, copse, field_edge, join, trees as tree_group,
                                   woodlot)
from scenegen.worlds.world import finish_world

ROAD_WIDTH_M = 6.0
TRACK_WIDTH_M = 3.0
PATH_WIDTH_M = 1.8
ROAD_LIFT_M = 0.08
TRACK_LIFT_M = 0.06
POI_REACH_M = 100.0
LOD_DISTANCE_M = 220.0         # trees farther than this from the point of interest get fewer leaf clusters
PARK_FIELD_SCALE = 1.8         # a park's meadows are larger than fields
RELIEF_RADIUS_M = 50.0          # grass relief this close to the point of interest
GRASSLAND = ("meadow", "grass", "hay_meadow")
# share of the fields that are woods, per landscape (arable: WorldConfig.woodland_fraction)
WOODLAND_SHARE = {"pasture": (0.25, 0.4), "woodland": (0.45, 0.65), "parkland": (0.4, 0.6), "forest": (0.75, 0.9)}
# The land real surveys fly (lewis): at most one farm, anywhere along the road, closed canopies, and orbits that
# circle meadows, woods and park features rather than a farmyard.
SURVEY_LANDSCAPES = ("parkland", "forest")
SURVEY_FARM_CHANCE = 0.5
STYLES = {"parkland": PARK_WOODLOT_STYLES, "forest": FOREST_WOODLOT_STYLES}
# blend weights across a farm track, right edge to left edge: grass on the verges and on the middle strip
TRACK_PROFILE = np.array([1.0, 0.55, 0.1, 0.0, 0.75, 0.0, 0.1, 0.55, 1.0])
PATH_PROFILE = np.array([1.0, 0.35, 0.0, 0.0, 0.35, 1.0])


def road_path(rng: np.random.Generator, half: float) -> np.ndarray:
    """A gently winding road across the whole world, through the middle third: (K, 2), every 5 m."""
    angle = rng.uniform(0, np.pi)
    t = np.arange(-half * 1.5, half * 1.5, 5.0)
    amplitude, wavelength, phase = rng.uniform(10, 35), rng.uniform(350, 600), rng.uniform(0, 2 * np.pi)
    lateral = rng.uniform(-half / 3, half / 3) + amplitude * np.sin(2 * np.pi * t / wavelength + phase)
    d = np.array([np.cos(angle), np.sin(angle)])
    n = np.array([-d[1], d[0]])
    pts = t[:, None] * d + lateral[:, None] * n
    clipped = LineString(pts).intersection(box(-half + 0.5, -half + 0.5, half - 0.5, half - 0.5))
    if clipped.geom_type != "LineString":        # the box is convex and the road monotone: one piece
        clipped = max(clipped.geoms, key=lambda g: g.length)
    return np.asarray(clipped.coords)


def build_rural(rng: np.random.Generator, cfg: WorldConfig) -> SceneSpec:
    r = child_rngs(rng, ("environment", "materials", "terrain", "road", "farms", "ponds", "fields", "lines",
                         "woods", "trees", "props", "poi", "ground", "power", "horizon", "paths", "park", "site"))
    sun, sky, weather = draw_environment(r["environment"], cfg)
    lib = MaterialLibrary(r["materials"], weather)
    half = cfg.size_m / 2.0
    spacing = cfg.rural_grid_m
    relief = float(r["terrain"].uniform(*cfg.rural_relief_m))
    terrain = make_terrain(r["terrain"], cfg.size_m, spacing, relief)
    variation = GroundVariation(r["ground"], cfg.size_m)
    asm = Assembler()
    candidates: list[Candidate] = []

    landscape = choose_landscape(r["woods"], cfg.pasture_probability, cfg.woodland_probability,
                                 cfg.parkland_probability, cfg.forest_probability, cfg.construction_probability)
    survey = landscape in SURVEY_LANDSCAPES
    construction = landscape == "construction"

    # ---- road and farm yards (2-D first: the ponds must avoid them, and carve before anything is draped)
    road = road_path(r["road"], half)
    road_line = LineString(road)
    yards = [] if construction else _yards(r["farms"], cfg, road_line, half, terrain, survey)
    plans = [plan_farmstead(r["farms"], y) for y in yards]
    blocked = [road_line.buffer(ROAD_WIDTH_M), *[y.buffer(4.0) for y in yards]]
    # a site reshapes the terrain (heaps, a graded pad) before ponds are dug and anything is draped
    site: SitePlan | None = plan_site(r["site"], terrain, half, road_line.buffer(ROAD_WIDTH_M + 6.0)) \
        if construction else None
    if site is not None:
        blocked += site.earthworks()

    ponds = []
    n_ponds = int(r["ponds"].integers(cfg.ponds[0], cfg.ponds[1] + 1))
    for _ in range(60):
        if len(ponds) >= n_ponds:
            break
        centre = r["ponds"].uniform(-half + 60, half - 60, 2)
        radius = float(r["ponds"].uniform(8.0, 20.0))
        area = Point(centre).buffer(radius * 2.0)
        if any(area.intersects(b) for b in blocked):
            continue
        outline, level = carve_pond(terrain, r["ponds"], centre, radius)
        ponds.append(outline)
        blocked.append(outline.buffer(4.0))
        water = lib.pick("water", r["ponds"], 2)
        asm.add("water", water, flat_surface(outline, level, lib.get(water).tile_m))
        candidates.append(Candidate("landmark", tuple(centre), "pond"))

    # ---- fields: a rectangle partition on the grid lines (a park's meadows larger); farm tracks on the longest splits
    park = landscape == "parkland"
    field_size = [PARK_FIELD_SCALE * v for v in cfg.field_size_m] if park else cfg.field_size_m
    pieces, splits = partition(r["fields"], (-half, -half, half, half), field_size, -half, spacing)
    splits.sort(key=lambda s: (s.depth, s.a, s.b))
    n_tracks = min(len(splits), int(r["fields"].integers(2, 5)))
    tracks = [np.array([s.a, s.b]) for s in splits[:n_tracks]]
    other_splits = splits[n_tracks:]
    for yard in yards:       # an access track from the road to each yard
        c = np.asarray(yard.centroid.coords[0])
        nearest = np.asarray(road_line.interpolate(road_line.project(Point(c))).coords[0])
        access = LineString([nearest, c]).difference(yard)
        if access.geom_type == "LineString" and access.length > 5:
            tracks.append(np.asarray(access.coords))
    if site is not None:               # the site's own haul roads replace the farm tracks across it
        tracks = lines_outside(tracks, site.outline)
    blocked.append(shapely.unary_union([LineString(t).buffer(TRACK_WIDTH_M) for t in tracks]))

    qx, qy = terrain.quad_centres()
    yard_mask = np.zeros(terrain.quads_shape, dtype=bool)
    for yard in yards:
        ybx0, yby0, ybx1, yby1 = yard.bounds
        yard_mask |= (qx >= ybx0) & (qx < ybx1) & (qy >= yby0) & (qy < yby1)
    # the site lays its own ground (add_site); fields and woods stay outside it
    site_mask = shapely.contains_xy(site.outline, qx, qy) if site is not None else np.zeros_like(yard_mask)
    woodland_share = float(r["woods"].uniform(*WOODLAND_SHARE.get(landscape, cfg.woodland_fraction)))
    free = [i for i, p in enumerate(pieces) if not any(box(*p).intersects(y) for y in yards)
            and (site is None or not box(*p).intersects(site.outline))]
    n_woods = min(len(free), max(1, int(round(woodland_share * len(pieces)))))
    wooded = set(int(i) for i in r["woods"].choice(free, size=n_woods, replace=False)) if free else set()
    crops: dict[int, str] = {}
    field_info: dict[int, dict] = {}
    trees = []
    for i, rect in enumerate(pieces):
        x0, y0, x1, y1 = rect
        mask = (qx >= x0) & (qx < x1) & (qy >= y0) & (qy < y1) & ~yard_mask & ~site_mask
        if site is not None and not mask.any():
            continue
        if i in wooded:
            floor = lib.pick("forest_floor", r["fields"], 2)
            piece = terrain.piece(mask, lib.get(floor).tile_m)
            piece = piece.with_weights(variation.weights(r["fields"], piece.vertices[:, :2], 0.4))
            asm.add("ground", floor, piece, name=f"field_{i:03d}")
            trees.append(woodlot(r["woods"], rect, STYLES.get(landscape, WOODLOT_STYLES), closed=survey))
            candidates.append(Candidate("tree_group", _centre(rect), "woodlot"))
            continue
        crops[i] = choose_crop(r["fields"], landscape)
        field_info[i] = add_field(asm, lib, r["fields"], terrain, variation, i, rect, mask, crops[i])

    # ---- the farm yards' ground: lawn in the garden, sand in the paddock, gravel elsewhere
    _yard_ground(asm, lib, r["farms"], terrain, variation, plans, qx, qy, yard_mask)

    # ---- road (patched), markings, a few cars; worn tracks; a footpath across a grassland field
    asphalt = lib.pick("asphalt", r["road"], 1)
    road_part = draped_strip(terrain, road, ROAD_WIDTH_M, ROAD_LIFT_M, lib.get(asphalt).tile_m)
    road_part = road_part.with_weights(variation.weights(r["road"], road_part.vertices[:, :2], 0.1, mottle=0.0))
    asm.add("road", asphalt, road_part)
    paint = lib.pick("marking", r["road"], 1)
    a, b = dashes(road, 3.0, 6.0)
    asm.add("marking", paint, straight_strips(terrain, a, b, 0.15, ROAD_LIFT_M + 0.02, lib.get(paint).tile_m))
    _road_cars(asm, lib, r["road"], terrain, road_line)
    dirt = lib.pick("dirt_track", r["road"], 2)
    for t in tracks:
        asm.add("track", dirt, worn_strip(terrain, r["paths"], t, TRACK_WIDTH_M, TRACK_LIFT_M, lib.get(dirt).tile_m,
                                          TRACK_PROFILE))
    grass_fields = [i for i, c in crops.items() if c in GRASSLAND]
    if survey:               # a meadow's middle is a place to orbit too
        candidates += [Candidate("point", _centre(pieces[i]), "meadow") for i in grass_fields]
    if grass_fields and r["paths"].random() < 0.6:
        rect = pieces[grass_fields[int(r["paths"].integers(len(grass_fields)))]]
        path = wandering_path(r["paths"], rect, 3.0, bends=int(r["paths"].integers(2, 5)))
        gravel = lib.pick("gravel", r["paths"], 2)
        asm.add("path", gravel, worn_strip(terrain, r["paths"], path, PATH_WIDTH_M, TRACK_LIFT_M, lib.get(gravel).tile_m,
                                           PATH_PROFILE, ragged_m=0.2))
        blocked.append(LineString(path).buffer(2.0))
    if park:
        features = add_parkland(asm, lib, r["park"], terrain, [pieces[i] for i in grass_fields], blocked)
        blocked += features.blocked
        trees += features.trees
        candidates += features.candidates
    if site is not None:
        site_features = add_site(asm, lib, r["site"], terrain, variation, site, road_line)
        blocked += [site.outline, *site_features.blocked]
        candidates += site_features.candidates
    blocked_all = shapely.unary_union(blocked)
    shapely.prepare(blocked_all)

    # ---- farmsteads
    for plan in plans:
        build_farmstead(asm, lib, r["farms"], terrain, plan)
        candidates.append(Candidate("farmstead", tuple(plan.centre), "yard"))
        for item in plan.items:
            if item.kind in ("house", "barn"):
                candidates.append(Candidate("building", tuple(item.centre), item.kind))
            elif item.kind == "silo":
                candidates.append(Candidate("landmark", tuple(item.centre), "silo"))

    # ---- field boundaries: hedgerows, tree lines, fences, walls
    rl = r["lines"]
    for s in other_splits:
        kind = EDGE_KINDS[int(rl.choice(len(EDGE_KINDS), p=PARK_EDGE_WEIGHTS if park else EDGE_WEIGHTS))]
        line = LineString([s.a, s.b]).difference(blocked_all)
        for piece in getattr(line, "geoms", [line]):
            if piece.is_empty or piece.length < 12.0 or piece.geom_type != "LineString":
                continue
            trees.append(field_edge(asm, lib, rl, terrain, piece, kind))

    # ---- copses and lone trees on grassland, one old landmark tree near the middle
    rt = r["trees"]
    for _ in range(int(rt.integers(cfg.copses[0], cfg.copses[1] + 1))):
        centre = rt.uniform(-half + 20, half - 20, 2)
        trees.append(copse(rt, centre))
        candidates.append(Candidate("tree_group", tuple(centre), "copse"))
    n_single = int(rt.integers(cfg.single_trees[0], cfg.single_trees[1] + 1))
    if grass_fields:
        rects = np.array([pieces[i] for i in grass_fields])
        pick = rects[rt.integers(0, len(rects), n_single)]
        pts = rt.uniform(pick[:, :2] + 3.0, pick[:, 2:] - 3.0)
        trees.append(tree_group(pts, rt.choice(["oak", "oak", "maple", "beech", "birch", "bush"], n_single),
                                rt.uniform(0.5, 1.1, n_single)))
    landmark = rt.uniform(-60.0, 60.0, 2)
    if outside(blocked_all, landmark[None])[0] and not any(box(*pieces[i]).contains(Point(landmark)) for i in wooded):
        trees.append(tree_group(landmark[None], ["oak"], [rt.uniform(1.1, 1.3)]))
        candidates.append(Candidate("landmark", tuple(landmark), "old tree"))
    # the point of interest, now that every candidate is known; trees far from it get less detail
    poi = choose_poi(r["poi"], candidates, POI_REACH_M, r["poi"].uniform(-40.0, 40.0, 2),
                     SITE_KIND_WEIGHTS if construction else SURVEY_KIND_WEIGHTS if survey else KIND_WEIGHTS)
    tree_xy, tree_kinds, tree_age, tree_detail = join(trees)
    far = np.linalg.norm(tree_xy - np.asarray(poi.xy), axis=1) > LOD_DISTANCE_M
    tree_detail = np.where(far, np.minimum(tree_detail, INTERIOR_DETAIL), tree_detail)
    keep = np.all(np.abs(tree_xy) < half - 4.0, axis=1) & outside(blocked_all, tree_xy)
    add_trees(asm, lib, rt, terrain, tree_xy[keep], list(tree_kinds[keep]), tree_age[keep], tree_detail[keep],
              cfg.crown_shading)
    if cfg.canopy_fill:
        add_canopy_fills(asm, lib, terrain, [pieces[i] for i in sorted(wooded)], tree_xy[keep], tree_kinds[keep],
                      tree_age[keep], blocked_all)
    for i, crop in crops.items():          # grass relief around the point of interest, where orbits fly low
        if crop in ("meadow", "grass") and site is None:     # (a relief sheet would cover the site's own ground)
            add_grass_relief(asm, lib, r["ground"], terrain, pieces[i], field_info[i], np.asarray(poi.xy), RELIEF_RADIUS_M)

    # ---- bales on mown and harvested fields, machines at work, a power line along the road
    rp = r["props"]
    for i, crop in crops.items():
        if crop in ("hay_meadow", "stubble") and rp.random() < 0.5:
            pts = jittered_grid(rp, pieces[i], rp.uniform(14.0, 22.0), jitter=0.15)
            pts = pts[(rp.random(len(pts)) < 0.6) & outside(blocked_all, pts)]
            hay = lib.pick(str(rp.choice(["hay", "bale_wrap"])), rp, 2)
            asm.add("prop", hay, round_bales(terrain, pts, lib.get(hay).tile_m))
        elif crop in ("wheat", "ploughed", "stubble") and rp.random() < 0.15:
            x0, y0, x1, y1 = pieces[i]
            spot = rp.uniform([x0 + 12, y0 + 12], [x1 - 12, y1 - 12]) if min(x1 - x0, y1 - y0) > 30 else None
            if spot is not None and outside(blocked_all, spot[None])[0]:
                machine = "combine" if crop == "wheat" else "tractor"
                paint = lib.pick(str(rp.choice(["machine_paint", "machine_red"])), rp, 2)
                rubber = lib.pick("rubber", rp, 1)
                body, cabin, tyres = farm_machine(terrain, machine, spot, float(rp.uniform(0, 2 * np.pi)),
                                                  lib.get(paint).tile_m, lib.get(rubber).tile_m)
                asm.add("vehicle", paint, body)
                asm.add("vehicle", lib.pick("car_glass", rp, 1), cabin)
                asm.add("vehicle", rubber, tyres)
    _power_lines(asm, lib, r["power"], terrain, road, plans)

    add_horizon(asm, lib, r["horizon"], terrain, cfg.size_m, "rural", wooded=survey)
    flight_paths = [road[:: max(len(road) // 60, 1)] if len(road) > 2 else road] + tracks
    if site is not None and site_features.haul_roads:    # a survey of a site flies over the site: along its roads
        flight_paths = site_features.haul_roads
    return finish_world("rural", asm, lib, terrain, cfg, sun, sky, weather, np.asarray(poi.xy), flight_paths, poi.kind)


def _centre(rect) -> tuple[float, float]:
    x0, y0, x1, y1 = rect
    return (x0 + x1) / 2, (y0 + y1) / 2


def _yards(rng: np.random.Generator, cfg: WorldConfig, road: LineString, half: float, terrain: Terrain,
           survey: bool = False) -> list[Polygon]:
    """Rectangular farm yards beside the road, on the grid lines, inside the world; the first one near
    the middle of the world (a farmstead to orbit), except in survey landscapes: there at most one, anywhere."""
    yards = []
    n = int(rng.integers(cfg.farmsteads[0], cfg.farmsteads[1] + 1))
    if survey:
        n = min(n, int(rng.random() < SURVEY_FARM_CHANCE))
    middle = road.project(Point(0.0, 0.0))
    for attempt in range(n * 20):
        if len(yards) >= n:
            break
        if attempt < 10 and not yards and not survey:
            s = float(np.clip(middle + rng.uniform(-60.0, 60.0), 0.0, road.length))
        else:
            s = rng.uniform(0.1, 0.9) * road.length
        p = np.asarray(road.interpolate(s).coords[0])
        q = np.asarray(road.interpolate(min(s + 1.0, road.length)).coords[0])
        d = (q - p) / max(np.linalg.norm(q - p), 1e-9)
        side = rng.choice([-1.0, 1.0])
        w, h = rng.uniform(56, 80), rng.uniform(44, 64)
        normal = np.array([-d[1], d[0]])
        reach = (w * abs(normal[0]) + h * abs(normal[1])) / 2          # the yard's half-depth towards the road
        c = p + side * normal * (ROAD_WIDTH_M + reach + rng.uniform(6.0, 14.0))
        x0, y0 = snap(c[0] - w / 2, terrain.x0, terrain.spacing), snap(c[1] - h / 2, terrain.y0, terrain.spacing)
        x1, y1 = snap(c[0] + w / 2, terrain.x0, terrain.spacing), snap(c[1] + h / 2, terrain.y0, terrain.spacing)
        yard = box(x0, y0, x1, y1)
        if x0 < -half + 20 or y0 < -half + 20 or x1 > half - 20 or y1 > half - 20:
            continue
        if yard.distance(road) < ROAD_WIDTH_M or any(yard.distance(o) < 30 for o in yards):
            continue
        yards.append(yard)
    return yards


def _yard_ground(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain,
                 variation: GroundVariation, plans: list[FarmPlan], qx: np.ndarray, qy: np.ndarray,
                 yard_mask: np.ndarray) -> None:
    """Cut the yards' quads into lawn (the gardens), sand (the paddocks) and worn gravel (the rest)."""
    lawn_mask = np.zeros_like(yard_mask)
    sand_mask = np.zeros_like(yard_mask)
    for plan in plans:
        if plan.garden is not None and not plan.garden.is_empty:
            lawn_mask |= shapely.contains_xy(plan.garden, qx, qy)
        if plan.paddock is not None:
            sand_mask |= shapely.contains_xy(plan.paddock, qx, qy)
    lawn_mask &= yard_mask & ~sand_mask
    sand_mask &= yard_mask
    for kind, mask, coverage in (("gravel", yard_mask & ~lawn_mask & ~sand_mask, 0.35), ("lawn", lawn_mask, 0.15),
                                 ("sand", sand_mask, 0.0)):
        material = lib.pick(kind, rng, 2)
        piece = terrain.piece(mask, lib.get(material).tile_m, float(rng.integers(0, 2)) * np.pi / 2)
        if coverage > 0 and len(piece.vertices):
            piece = piece.with_weights(variation.weights(rng, piece.vertices[:, :2], coverage))
        asm.add("ground", material, piece, name=f"ground_yard_{kind}")


def _road_cars(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, road: LineString) -> None:
    """A few cars driving on the road (right-hand traffic)."""
    n = int(rng.integers(0, 4))
    if n == 0 or road.length < 60:
        return
    s = rng.uniform(20.0, road.length - 20.0, n)
    p = np.array([road.interpolate(v).coords[0] for v in s])
    q = np.array([road.interpolate(v + 1.0).coords[0] for v in s])
    d = (q - p) / np.maximum(np.linalg.norm(q - p, axis=1, keepdims=True), 1e-9)
    side = np.where(rng.random(n) < 0.5, -1.0, 1.0)
    left = np.stack([-d[:, 1], d[:, 0]], 1)
    xy = p - side[:, None] * 1.5 * left
    yaw = same_bits.arctan2(d[:, 1], d[:, 0]) + np.where(side > 0, 0.0, np.pi)
    paints = lib.car_paints()
    colour = rng.integers(0, len(paints), n)
    glass = lib.pick("car_glass", rng, 1)
    for c in np.unique(colour):
        body, cabin = boxy_vehicle(terrain, xy[colour == c], yaw[colour == c], CAR, lib.get(paints[c]).tile_m)
        asm.add("car", paints[c], body)
        asm.add("car", glass, cabin)


def _power_lines(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, road: np.ndarray,
                 plans: list[FarmPlan]) -> None:
    """A low-voltage line on wooden poles along one side of the road, with a branch to the first farm."""
    if rng.random() > 0.75 or len(road) < 3:
        return
    line = LineString(road).offset_curve(float(rng.choice([-1.0, 1.0])) * rng.uniform(8.0, 12.0))
    if line.is_empty or line.geom_type != "LineString":
        return
    paths = [np.asarray(line.coords)]
    if plans:
        c = plans[0].centre
        start = np.asarray(line.interpolate(line.project(Point(c))).coords[0])
        if np.linalg.norm(c - start) > 20:
            paths.append(np.array([start, start + 0.8 * (c - start)]))
    wood, wire = lib.pick("wood", rng, 2), lib.pick("dark_metal", rng, 1)
    for path in paths:
        poles, wires = power_line(terrain, path, rng.uniform(40.0, 55.0), rng.uniform(8.5, 10.5), rng.uniform(0.4, 0.9),
                                  3, lib.get(wood).tile_m, lib.get(wire).tile_m)
        asm.add("power_pole", wood, poles)
        asm.add("power_line", wire, wires)
