"""Farmsteads: a house with its garden, a barn, sheds and silos, machinery, cars, sometimes a paddock or a pool.

``plan_farmstead`` places everything in 2-D first (the yard's ground is cut from the terrain by these
footprints: lawn in the garden, sand in the paddock, gravel elsewhere); ``build_farmstead`` adds the
solids, with the roof details of scenegen.worlds.building_details.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import Point, Polygon, box

from scenegen.worlds.assembly import Assembler
from scenegen.worlds.building_details import RoofFrame, chimneys, dormers, gutters, roof_panels
from scenegen.worlds.buildings import pitched_building, to_world
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.props import CAR, boxy_vehicle, farm_machine, fence, round_bales
from scenegen.worlds.shapes import boxes, cones, prisms
from scenegen.worlds.terrain import Terrain


@dataclass
class Footprint:
    kind: str                       # house | barn | shed | silo | machine | car | pool
    centre: np.ndarray
    yaw: float
    length: float
    width: float
    polygon: Polygon


@dataclass
class FarmPlan:
    yard: Polygon
    items: list[Footprint] = field(default_factory=list)
    garden: Polygon | None = None
    paddock: Polygon | None = None

    @property
    def centre(self) -> np.ndarray:
        return np.asarray(self.yard.centroid.coords[0])


def _place(rng: np.random.Generator, region: Polygon, taken: list[Polygon], length: float, width: float,
           margin: float = 3.0, tries: int = 40):
    """A free spot for a length x width rectangle inside region: (centre, yaw, footprint) or None."""
    inner = region.buffer(-margin)
    if inner.is_empty:
        return None
    x0, y0, x1, y1 = inner.bounds
    for _ in range(tries):
        c = rng.uniform([x0, y0], [x1, y1])
        yaw = rng.integers(0, 2) * np.pi / 2 + rng.normal(0, 0.04)
        fp = to_world(box(-length / 2, -width / 2, length / 2, width / 2), c, yaw)
        if inner.contains(fp) and not any(fp.buffer(margin).intersects(t) for t in taken):
            taken.append(fp)
            return c, yaw, fp
    return None


def plan_farmstead(rng: np.random.Generator, yard: Polygon) -> FarmPlan:
    """Footprints of the buildings, silos, machines and cars of one farm yard, its garden and paddock."""
    plan = FarmPlan(yard)
    taken: list[Polygon] = []
    specs = [("house", rng.uniform(10, 14), rng.uniform(8, 10)), ("barn", rng.uniform(20, 32), rng.uniform(12, 18))]
    specs += [("shed", rng.uniform(6, 10), rng.uniform(4, 6)) for _ in range(int(rng.integers(1, 4)))]
    if rng.random() < 0.5:
        specs.append(("barn", rng.uniform(16, 26), rng.uniform(10, 14)))
    for kind, length, width in specs:
        spot = _place(rng, yard, taken, length, width)
        if spot is None:
            continue
        plan.items.append(Footprint(kind, spot[0], float(spot[1]), length, width, spot[2]))
        if kind == "house" and plan.garden is None:
            plan.garden = spot[2].buffer(rng.uniform(5.0, 9.0), join_style="mitre").intersection(yard.buffer(-1.0))
    for _ in range(int(rng.integers(1, 4))):
        radius = rng.uniform(2.5, 3.8)
        spot = _place(rng, yard, taken, 2 * radius, 2 * radius, margin=1.5)
        if spot is not None:
            plan.items.append(Footprint("silo", spot[0], 0.0, radius, radius, spot[2]))
    for kind, length, width in (("tractor", 4.5, 2.6), ("trailer", 7.5, 2.8), ("combine", 9.0, 7.6), ("car", 4.6, 2.0),
                                ("car", 4.6, 2.0)):
        if kind in ("trailer", "combine") and rng.random() < 0.5:
            continue
        spot = _place(rng, yard, taken, length, width, margin=1.5)
        if spot is not None:
            plan.items.append(Footprint(kind, spot[0], float(spot[1]), length, width, spot[2]))
    house = next((i for i in plan.items if i.kind == "house"), None)
    if house is not None and rng.random() < 0.3:
        spot = _place(rng, plan.garden if plan.garden is not None and not plan.garden.is_empty else yard, taken,
                      rng.uniform(6, 9), rng.uniform(3.5, 5), margin=0.8)
        if spot is not None:
            plan.items.append(Footprint("pool", spot[0], float(spot[1]), 0, 0, spot[2]))
    if rng.random() < 0.5:
        x0, y0, x1, y1 = yard.bounds
        for _ in range(20):
            c = rng.uniform([x0, y0], [x1, y1])
            r = rng.uniform(9.0, 14.0)
            disc = Point(c).buffer(r, 24)
            if yard.buffer(-2.0).contains(disc) and not any(disc.buffer(2.0).intersects(t) for t in taken):
                plan.paddock = disc
                taken.append(disc)
                break
    return plan


def build_farmstead(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, plan: FarmPlan) -> None:
    """All solids of a planned farmstead."""
    for item in plan.items:
        if item.kind in ("house", "barn", "shed"):
            _building(asm, lib, rng, terrain, item)
        elif item.kind == "silo":
            _silo(asm, lib, rng, terrain, item)
        elif item.kind in ("tractor", "trailer", "combine"):
            paint = lib.pick(str(rng.choice(["machine_paint", "machine_red"])), rng, 2)
            rubber = lib.pick("rubber", rng, 1)
            body, cabin, tyres = farm_machine(terrain, item.kind, item.centre, item.yaw, lib.get(paint).tile_m,
                                              lib.get(rubber).tile_m)
            asm.add("vehicle", paint, body)
            asm.add("vehicle", lib.pick("car_glass", rng, 1), cabin)
            asm.add("vehicle", rubber, tyres)
        elif item.kind == "car":
            paints = lib.car_paints()
            paint = paints[int(rng.integers(len(paints)))]
            body, cabin = boxy_vehicle(terrain, item.centre[None], item.yaw, CAR, lib.get(paint).tile_m)
            asm.add("car", paint, body)
            asm.add("car", lib.pick("car_glass", rng, 1), cabin)
        elif item.kind == "pool":
            _pool(asm, lib, rng, terrain, item)
    if plan.paddock is not None:
        wood = lib.pick("wood", rng, 2)
        ring = np.asarray(plan.paddock.exterior.coords)
        asm.add("fence", wood, fence(terrain, ring, 2.5, 1.3, lib.get(wood).tile_m))
    # bales stacked by the barn
    barn = next((i for i in plan.items if i.kind == "barn"), None)
    if barn is not None and rng.random() < 0.6:
        ahead = np.array([np.cos(barn.yaw), np.sin(barn.yaw)])
        side = np.array([-ahead[1], ahead[0]])
        start = barn.centre + side * (barn.width / 2 + 1.5) - ahead * barn.length * 0.3
        xy = start + np.arange(int(rng.integers(3, 8)))[:, None] * 1.6 * ahead
        if all(plan.yard.contains(Point(p)) for p in xy):
            hay = lib.pick(str(rng.choice(["hay", "bale_wrap"])), rng, 2)
            asm.add("prop", hay, round_bales(terrain, xy, lib.get(hay).tile_m))


def _building(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, item: Footprint) -> None:
    if item.kind == "house":
        wall_mat = lib.pick(str(rng.choice(["house_facade", "house_brick"])), rng)
        roof_mat = lib.pick(str(rng.choice(["roof_tiles", "roof_slate", "roof_shingles"])), rng)
        roof_kind = str(rng.choice(["gable", "gable", "hip"]))
        wall_h, pitch, overhang = rng.uniform(5.0, 6.2), rng.uniform(35, 45), 0.5
    elif item.kind == "barn":
        wall_mat = lib.pick(str(rng.choice(["planks", "brick", "concrete"])), rng)
        roof_mat = lib.pick(str(rng.choice(["metal_roof", "metal_roof", "roof_tiles"])), rng)
        roof_kind, wall_h, pitch, overhang = "gable", rng.uniform(5.0, 7.5), rng.uniform(16, 26), 0.4
    else:
        wall_mat, roof_mat = lib.pick("planks", rng), lib.pick("metal_roof", rng)
        roof_kind, wall_h, pitch, overhang = "shed", rng.uniform(2.6, 3.2), 0.0, 0.3
    rise = np.tan(np.radians(pitch)) * item.width / 2 if roof_kind != "shed" else rng.uniform(0.6, 1.2)
    wall, roof = lib.get(wall_mat), lib.get(roof_mat)
    parts = pitched_building(terrain, item.centre, item.yaw, item.length, item.width, wall_h, roof_kind, rise,
                             overhang, wall.tile_m, roof.tile_m)
    asm.add("building", wall_mat, parts.walls)
    asm.add("roof", roof_mat, parts.roof)
    frame = RoofFrame(tuple(item.centre), item.yaw, item.length / 2, item.width / 2, parts.ground_z + wall_h, rise,
                      overhang, roof_kind)
    metal = lib.pick("metal", rng, 1)
    asm.add("gutter", metal, gutters(frame, lib.get(metal).tile_m))
    if item.kind == "house":
        brick = lib.pick("brick", rng, 2)
        asm.add("chimney", brick, chimneys(rng, frame, int(rng.integers(1, 3)), lib.get(brick).tile_m))
        if rng.random() < 0.45:
            d_walls, d_roofs = dormers(rng, frame, int(rng.integers(1, 4)), wall.tile_m, roof.tile_m)
            asm.add("dormer", wall_mat, d_walls)
            asm.add("dormer", roof_mat, d_roofs)
    if item.kind != "shed" and rng.random() < (0.3 if item.kind == "house" else 0.4):
        solar = lib.pick("solar", rng, 1)
        asm.add("solar_panel", solar, roof_panels(rng, frame, lib.get(solar).tile_m))
    if item.kind == "barn":
        door = lib.pick("barn_door", rng, 2)
        ahead = np.array([np.cos(item.yaw), np.sin(item.yaw)])
        side = np.array([-ahead[1], ahead[0]])
        width = min(4.5, item.length * 0.3)
        spots = item.centre + np.array([s * (item.width / 2) * side + o * item.length * 0.25 * ahead
                                        for s in (-1, 1) for o in (-1, 1) if rng.random() < 0.6]).reshape(-1, 2)
        if len(spots):
            g = terrain.height_at(spots)
            asm.add("door", door, boxes(np.c_[spots, g - 0.1], np.tile([width, 0.3, min(4.2, wall_h * 0.8)], (len(spots), 1)),
                                        item.yaw, lib.get(door).tile_m))


def _silo(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, item: Footprint) -> None:
    metal = lib.pick("silo_metal", rng, 2)
    radius, centre = item.length, item.centre
    lo, hi = terrain.range_under(centre + radius * np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [0.7, 0.7], [-0.7, -0.7]]))
    height = rng.uniform(10, 18)
    tile = lib.get(metal).tile_m
    body = prisms(np.array([[centre[0], centre[1], lo - 0.5]]), radius, hi - lo + 0.5 + height, 12, tile, top=False)
    cap = cones(np.array([[centre[0], centre[1], hi + height]]), radius * 1.04, radius * 0.5, 12, tile)
    asm.add("building", metal, body, name=f"silo_{metal}")
    asm.add("roof", metal, cap, name=f"roof_{metal}_silo")


def _pool(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, item: Footprint) -> None:
    """A swimming pool: a tiled rim around a water surface a little below the garden."""
    from scenegen.worlds.buildings import flat_surface

    lo, hi = terrain.range_under(np.asarray(item.polygon.exterior.coords)[:, :2])
    water = lib.pick("pool_water", rng, 1)
    stone = lib.pick("plaza", rng, 1)
    rim = item.polygon.buffer(0.6, join_style="mitre").difference(item.polygon)
    asm.add("water", water, flat_surface(item.polygon, hi + 0.12, lib.get(water).tile_m), name=f"pool_water_{water}")
    asm.add("pool", stone, flat_surface(rim, hi + 0.16, lib.get(stone).tile_m))
