"""A construction site, the land of the caliterra survey (issue 17): graded bare earth crossed by wide haul roads
worn into ruts, spoil heaps and a levelled (sometimes dug) pad, stacks of concrete pipe and precast boxes, site
cabins, earth-moving machines, tyre marks in arcs, and the odd shrub on what grass is left.

``plan_site`` draws the site's outline and reshapes the terrain (heaps raised, the pad levelled) before anything
is draped on it; build_rural keeps its fields, woods and hedges outside the outline and calls ``add_site`` for
the site's own ground (the terrain's quads inside it: earth, and loose spoil on the heaps) and what lies and
stands on it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box

from scenegen.worlds.assembly import Assembler
from scenegen.worlds.ground import GroundVariation, smoothstep, wandering_path, worn_strip
from scenegen.worlds.layout import snap
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.noise import NoiseField
from scenegen.worlds.parts import concat_parts
from scenegen.worlds.poi import Candidate
from scenegen.worlds.props import site_machine, wheel_ruts
from scenegen.worlds.shapes import boxes, tubes
from scenegen.worlds.terrain import Terrain
from scenegen.worlds.vegetation import add_trees

SITE_SIZE_M = (140.0, 320.0)       # sides of the rectangles that make up the site
HEAPS = (2, 7)
HEAP_HALF_WIDTH_M = (5.0, 12.0)
HAUL_ROADS = (2, 5)
HAUL_WIDTH_M = (6.0, 10.0)
# blend weights across a haul road, right edge to left: 1 = worn into the loose earth beside it (the edges and the
# strips between the wheel ruts), 0 = the compacted, paler road
HAUL_PROFILE = np.array([0.9, 0.45, 0.1, 0.0, 0.35, 0.15, 0.35, 0.0, 0.1, 0.45, 0.9])
PIPE_LENGTH_M = 2.4
BOX_REACH_M = 6.5                  # precast boxes stand up to this far beyond a pipe stack (centres 5 m, sides 2 m)
LIFT_M = 0.06
MACHINES = ("excavator", "excavator", "dump_truck", "bulldozer")
SHRUBS = ("bush", "bush", "bush", "birch", "maple")


@dataclass(frozen=True)
class Heap:
    """A spoil heap: an elliptical mound with semi-axes ``radii`` turned by ``angle``, ``height`` at its crest."""

    centre: np.ndarray
    radii: tuple[float, float]
    angle: float
    height: float

    def distance(self, xy: np.ndarray) -> np.ndarray:
        """Elliptical distance of points (..., 2) from the centre: 1 on the heap's foot."""
        c, s = np.cos(self.angle), np.sin(self.angle)
        d = np.asarray(xy) - self.centre
        return np.hypot((c * d[..., 0] + s * d[..., 1]) / self.radii[0], (-s * d[..., 0] + c * d[..., 1]) / self.radii[1])

    def footprint(self) -> Polygon:
        t = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
        c, s = np.cos(self.angle), np.sin(self.angle)
        local = np.c_[self.radii[0] * np.cos(t), self.radii[1] * np.sin(t)]
        return Polygon(self.centre + local @ np.array([[c, s], [-s, c]]))


@dataclass
class SitePlan:
    """Where the site lies and how it reshaped the terrain."""

    outline: Polygon
    heaps: list[Heap]
    pad: Polygon | None

    def heap_distance(self, xy: np.ndarray) -> np.ndarray:
        """The smallest elliptical distance of points (..., 2) to any heap (inf without heaps)."""
        out = np.full(np.shape(xy)[:-1], np.inf)
        for heap in self.heaps:
            out = np.minimum(out, heap.distance(xy))
        return out

    def earthworks(self) -> list[Polygon]:
        """The heaps' and the pad's ground, for what must not be placed on them (ponds)."""
        return [h.footprint().buffer(3.0) for h in self.heaps] + ([self.pad.buffer(6.0)] if self.pad else [])


@dataclass
class SiteFeatures:
    """What add_site placed besides its meshes: ground to keep free, points of interest, roads to fly along."""

    blocked: list = field(default_factory=list)
    candidates: list[Candidate] = field(default_factory=list)
    haul_roads: list[np.ndarray] = field(default_factory=list)


def plan_site(rng: np.random.Generator, terrain: Terrain, half: float, keep_clear) -> SitePlan:
    """The site's outline near the middle of the world, its pad levelled and its heaps raised in the terrain,
    all clear of ``keep_clear`` (the public road)."""
    outline = _parcel(rng, terrain, half)
    vx, vy = terrain.vertex_xy()
    xy = np.stack([vx, vy], -1)
    pad = _level_pad(rng, terrain, xy, outline, keep_clear) if rng.random() < 0.8 else None
    heaps: list[Heap] = []
    lumps = NoiseField(rng, 4.0 * half, 6.0, octaves=2)
    taken = [keep_clear] + ([pad.buffer(8.0)] if pad else [])
    wanted = int(rng.integers(*HEAPS))
    for _ in range(wanted * 8):
        if len(heaps) >= wanted:
            break
        b = float(rng.uniform(*HEAP_HALF_WIDTH_M))
        heap = Heap(rng.uniform(outline.bounds[:2], outline.bounds[2:]), (b * float(rng.uniform(1.0, 2.5)), b),
                    float(rng.uniform(0, np.pi)), float(rng.uniform(0.25, 0.5) * b))
        foot = heap.footprint()
        if not foot.within(outline.buffer(-5.0)) or any(foot.distance(t) < 4.0 for t in taken):
            continue
        d = heap.distance(xy)
        mound = np.where(d < 1.0, 0.5 * (1.0 + np.cos(np.pi * np.minimum(d, 1.0))), 0.0)
        terrain.z = terrain.z + heap.height * mound * (0.75 + 0.5 * lumps(xy))
        heaps.append(heap)
        taken.append(foot)
    return SitePlan(outline, heaps, pad)


def _parcel(rng: np.random.Generator, terrain: Terrain, half: float) -> Polygon:
    """The site's land: one to three overlapping rectangles near the middle of the world, their edges on the
    terrain's grid lines (the quads of the site's ground then fill it exactly, without a staircase edge)."""
    parts = []
    origin = (terrain.x0, terrain.y0)
    for k in range(int(rng.integers(1, 4))):
        first = np.asarray(parts[0].centroid.coords[0]) if parts else None
        centre = rng.uniform(-60.0, 60.0, 2) if first is None else first + rng.uniform(-90, 90, 2)
        size = rng.uniform(*SITE_SIZE_M, 2)
        lo = [snap(v, o, terrain.spacing) for v, o in zip(np.maximum(centre - size / 2, -half + 15.0), origin)]
        hi = [snap(v, o, terrain.spacing) for v, o in zip(np.minimum(centre + size / 2, half - 15.0), origin)]
        parts.append(box(*lo, *hi))
    return shapely.unary_union(parts)


def _level_pad(rng, terrain: Terrain, xy: np.ndarray, outline: Polygon, keep_clear) -> Polygon | None:
    """A rectangle graded flat (at the median ground under it, or dug 1-3 m below it) with banks a few metres wide."""
    for _ in range(20):
        size = rng.uniform([35.0, 25.0], [80.0, 55.0])
        angle = float(rng.uniform(0, np.pi))
        centre = rng.uniform(outline.bounds[:2], outline.bounds[2:])
        c, s = np.cos(angle), np.sin(angle)
        corners = centre + (np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * size / 2) @ np.array([[c, s], [-s, c]])
        pad = Polygon(corners)
        if not pad.within(outline.buffer(-10.0)) or pad.distance(keep_clear) < 12.0:
            continue
        d = xy - centre
        u, v = c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]
        outside_m = np.hypot(np.maximum(np.abs(u) - size[0] / 2, 0.0), np.maximum(np.abs(v) - size[1] / 2, 0.0))
        level = float(np.median(terrain.z[outside_m == 0.0])) - (float(rng.uniform(1.0, 3.0)) if rng.random() < 0.4 else 0.0)
        graded = 1.0 - smoothstep(0.0, float(rng.uniform(4.0, 8.0)), outside_m)
        terrain.z = terrain.z + graded * (level - terrain.z)
        return pad
    return None


def add_site(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain,
             variation: GroundVariation, plan: SitePlan, road: LineString) -> SiteFeatures:
    """The site's ground, haul roads (one from the public ``road``), tyre marks, pipe stacks, cabins, machines
    and shrubs; everything placed is kept clear of the heaps and of each other."""
    out = SiteFeatures()
    _ground(asm, lib, rng, terrain, variation, plan)
    heaps = shapely.unary_union([h.footprint() for h in plan.heaps]) if plan.heaps else Polygon()
    out.candidates += [Candidate("landmark", tuple(h.centre), "spoil_heap") for h in plan.heaps]
    if plan.pad is not None:
        out.candidates.append(Candidate("point", tuple(np.asarray(plan.pad.centroid.coords[0])), "pad"))
    _haul_roads(asm, lib, rng, terrain, plan, road, heaps.buffer(3.0), out)
    taken = [heaps.buffer(2.0), road.buffer(6.0), *out.blocked]
    inner = plan.outline.buffer(-8.0)
    _tyre_arcs(asm, lib, rng, terrain, inner, heaps)
    for _ in range(int(rng.integers(1, 5))):
        spot = _pipe_stack(asm, lib, rng, terrain, inner, shapely.unary_union(taken))
        if spot is not None:
            taken.append(spot)
            out.candidates.append(Candidate("landmark", tuple(np.asarray(spot.centroid.coords[0])), "pipe_stack"))
    if rng.random() < 0.8:
        spot = _cabins(asm, lib, rng, terrain, inner.difference(plan.outline.buffer(-45.0)), shapely.unary_union(taken))
        if spot is not None:
            taken.append(spot)
            out.candidates.append(Candidate("building", tuple(np.asarray(spot.centroid.coords[0])), "site_cabins"))
    paint, glass, rubber = lib.pick("machine_yellow", rng, 2), lib.pick("car_glass", rng, 1), lib.pick("rubber", rng, 1)
    for _ in range(int(rng.integers(1, 5))):
        xy = _spot(rng, inner, shapely.unary_union(taken), 7.0)
        if xy is None:
            continue
        kind = str(rng.choice(MACHINES))
        body, cabin, wheels = site_machine(terrain, kind, xy, float(rng.uniform(0, 2 * np.pi)),
                                           float(rng.uniform(-np.pi, np.pi)), lib.get(paint).tile_m,
                                           lib.get(rubber).tile_m)
        asm.add("vehicle", paint, body)
        asm.add("vehicle", glass, cabin)
        asm.add("vehicle", rubber, wheels)
        taken.append(Point(xy).buffer(6.0))
        out.candidates.append(Candidate("landmark", tuple(xy), kind))
    out.blocked = taken
    _shrubs(asm, lib, rng, terrain, plan.outline, shapely.unary_union(taken))
    return out


def _ground(asm, lib, rng, terrain: Terrain, variation: GroundVariation, plan: SitePlan) -> None:
    """Graded earth with patches of sparse grass on the quads inside the outline, loose spoil on the heaps
    (blending into the earth at their foot)."""
    qx, qy = terrain.quad_centres()
    inside = shapely.contains_xy(plan.outline, qx, qy)
    on_heap = inside & (plan.heap_distance(np.stack([qx, qy], -1)) < 1.1)
    earth = lib.pick("site_earth", rng, 2)
    piece = terrain.piece(inside & ~on_heap, lib.get(earth).tile_m, float(rng.uniform(0, np.pi)))
    asm.add("ground", earth, piece.with_weights(variation.weights(rng, piece.vertices[:, :2], rng.uniform(0.25, 0.55))),
            name="ground_site")
    if on_heap.any():
        spoil = lib.pick("spoil", rng, 2)
        piece = terrain.piece(on_heap, lib.get(spoil).tile_m)
        asm.add("ground", spoil, piece.with_weights(smoothstep(0.7, 1.1, plan.heap_distance(piece.vertices[:, :2]))),
                name="ground_spoil")


def _haul_roads(asm, lib, rng, terrain: Terrain, plan: SitePlan, road: LineString, avoid, out: SiteFeatures) -> None:
    """Wide rutted dirt roads across the site and one in from the public road, kept off the heaps."""
    region = plan.outline.buffer(-3.0)
    paths = [wandering_path(rng, region.bounds, 10.0, bends=int(rng.integers(2, 5)))
             for _ in range(int(rng.integers(*HAUL_ROADS)))]
    centre = np.asarray(plan.outline.centroid.coords[0])
    paths.append(np.array([road.interpolate(road.project(Point(centre))).coords[0], centre]))
    material = lib.pick("haul_road", rng, 2)
    for k, path in enumerate(paths):
        line = LineString(path).intersection(region.union(Point(path[0]).buffer(12.0))).difference(avoid)
        width = float(rng.uniform(*HAUL_WIDTH_M))
        for piece in getattr(line, "geoms", [line]):
            if piece.geom_type != "LineString" or piece.length < 30.0:
                continue
            coords = np.asarray(piece.segmentize(5.0).coords)
            # each road a little higher than the one before: where two cross, coplanar faces would shadow each
            # other black in Cycles
            asm.add("track", material, worn_strip(terrain, rng, coords, width, LIFT_M + 0.02 * k,
                                                  lib.get(material).tile_m, HAUL_PROFILE, ragged_m=0.5))
            out.blocked.append(piece.buffer(width / 2 + 2.0))
            out.haul_roads.append(coords)


def _tyre_arcs(asm, lib, rng, terrain: Terrain, region, heaps) -> None:
    """Tyre marks where machines turned: arcs of churned earth, often several side by side, on the earth and the
    grass."""
    track = lib.pick("spoil", rng, 2)
    ruts = []
    for i in range(int(rng.integers(8, 21))):
        centre = _spot(rng, region, None, 0.0)
        if centre is None:
            continue
        start, span = rng.uniform(0, 2 * np.pi), rng.uniform(1.5, 4.5)
        t = np.linspace(start, start + span, 32)
        for k in range(int(rng.integers(1, 5))):
            r = rng.uniform(6.0, 25.0) + k * rng.uniform(2.5, 4.0)
            arc = centre + r * np.c_[np.cos(t), np.sin(t)]
            if not LineString(arc).intersects(heaps):
                ruts.append(wheel_ruts(terrain, arc, lib.get(track).tile_m, gauge=float(rng.uniform(1.8, 2.4)),
                                       width=0.5, lift=0.02 + 0.004 * ((i + k) % 6)))     # (crossings: see above)
    asm.add("tyre_track", track, concat_parts(ruts))


def _pipe_stack(asm, lib, rng, terrain: Terrain, region, taken) -> Polygon | None:
    """Concrete pipes lying side by side in one to three rows, a few precast boxes beside them."""
    count, rows = int(rng.integers(5, 16)), int(rng.integers(1, 4))
    radius = float(rng.uniform(0.35, 0.75))
    pitch, row_pitch = 2 * radius + float(rng.uniform(0.05, 0.5)), PIPE_LENGTH_M + float(rng.uniform(0.4, 2.0))
    reach = 0.5 * np.hypot(count * pitch, rows * row_pitch) + 3.0
    centre = _spot(rng, region, taken, reach + BOX_REACH_M)          # the pipes and the boxes beside them
    if centre is None:
        return None
    angle = float(rng.uniform(0, np.pi))
    along, across = np.array([np.cos(angle), np.sin(angle)]), np.array([-np.sin(angle), np.cos(angle)])
    k, j = np.meshgrid(np.arange(count) - (count - 1) / 2, np.arange(rows) - (rows - 1) / 2)
    base = centre + k.reshape(-1, 1) * pitch * along + j.reshape(-1, 1) * row_pitch * across
    base = base[rng.random(len(base)) < 0.92]                     # a pipe already taken away here and there
    ends = [base - PIPE_LENGTH_M / 2 * across, base + PIPE_LENGTH_M / 2 * across]
    z = np.minimum(terrain.height_at(ends[0]), terrain.height_at(ends[1])) + radius - 0.03
    concrete = lib.pick("precast", rng, 2)
    parts = [tubes(np.c_[ends[0], z], np.c_[ends[1], z], radius, radius, 12, lib.get(concrete).tile_m)]
    n_boxes = int(rng.integers(0, 7))
    if n_boxes:
        xy = centre + (reach + rng.uniform(1.0, BOX_REACH_M - 1.5, (n_boxes, 1))) * _directions(rng, n_boxes)
        size = rng.uniform(1.2, 2.0, n_boxes)
        parts.append(boxes(np.c_[xy, terrain.height_at(xy) - 0.05],
                           np.c_[size, size, rng.uniform(0.8, 1.4, n_boxes)], rng.uniform(0, np.pi, n_boxes),
                           lib.get(concrete).tile_m))
    asm.add("prop", concrete, concat_parts(parts))
    return Point(centre).buffer(reach + BOX_REACH_M)


def _cabins(asm, lib, rng, terrain: Terrain, region, taken) -> Polygon | None:
    """A row of site cabins with portable toilets at its end, near the edge of the site."""
    n_cabins, n_toilets = int(rng.integers(1, 5)), int(rng.integers(0, 4))
    length = n_cabins * 3.0 + n_toilets * 1.5
    centre = _spot(rng, region, taken, length / 2 + 4.0)
    if centre is None:
        return None
    angle = float(rng.uniform(0, np.pi))
    along = np.array([np.cos(angle), np.sin(angle)])
    offsets = np.r_[np.arange(n_cabins) * 3.0, n_cabins * 3.0 + 0.5 + np.arange(n_toilets) * 1.5] - length / 2
    xy = centre + offsets[:, None] * along
    size = np.r_[np.tile([[2.5, 6.0, 2.7]], (n_cabins, 1)), np.tile([[1.2, 1.2, 2.3]], (n_toilets, 1))]
    white = lib.pick("site_cabin", rng, 2)
    asm.add("prop", white, boxes(np.c_[xy, terrain.height_at(xy) - 0.1], size, angle, lib.get(white).tile_m))
    return Point(centre).buffer(length / 2 + 6.0)


def _shrubs(asm, lib, rng, terrain: Terrain, outline: Polygon, taken) -> None:
    """Bushes and young trees along the edge of the site, a few out on it."""
    edge = outline.buffer(6.0).difference(outline.buffer(-10.0))
    points = [_spot(rng, edge, taken, 2.0) for _ in range(int(rng.integers(10, 40)))]
    points += [_spot(rng, outline, taken, 4.0) for _ in range(int(rng.integers(0, 8)))]
    xy = np.array([p for p in points if p is not None]).reshape(-1, 2)
    add_trees(asm, lib, rng, terrain, xy, list(rng.choice(SHRUBS, len(xy))), rng.uniform(0.4, 0.9, len(xy)))


def lines_outside(paths: list[np.ndarray], area, min_length_m: float = 5.0) -> list[np.ndarray]:
    """The pieces (K, 2) of polylines that lie outside ``area``, each at least ``min_length_m`` long."""
    out = []
    for path in paths:
        rest = LineString(path).difference(area)
        out += [np.asarray(g.coords) for g in getattr(rest, "geoms", [rest])
                if g.geom_type == "LineString" and g.length >= min_length_m]
    return out


def _directions(rng: np.random.Generator, n: int) -> np.ndarray:
    a = rng.uniform(0, 2 * np.pi, n)
    return np.c_[np.cos(a), np.sin(a)]


def _spot(rng: np.random.Generator, region, taken, clearance: float, tries: int = 30) -> np.ndarray | None:
    """A point of ``region`` at least ``clearance`` metres from ``taken`` (a shapely geometry or None); None if
    ``tries`` random points find none."""
    if region.is_empty:
        return None
    lo, hi = np.asarray(region.bounds[:2]), np.asarray(region.bounds[2:])
    for _ in range(tries):
        p = rng.uniform(lo, hi)
        if region.contains(Point(p)) and (taken is None or taken.is_empty or taken.distance(Point(p)) >= clearance):
            return p
    return None
