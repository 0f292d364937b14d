"""The urban world: a street grid of irregular blocks with kerbs, varied buildings with roof and façade
detail, sidewalks, markings, cars, lights, street furniture, trees, a park, a square, land to the horizon."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon, box

from scenegen.spec import SceneSpec
from scenegen.worlds.assembly import Assembler
from scenegen.worlds.buildings import flat_surface, footprint, to_world
from scenegen.worlds.config import WorldConfig
from scenegen.worlds.environment import draw_environment
from scenegen.worlds.ground import GroundVariation, worn_strip
from scenegen.worlds.horizon import add_horizon
from scenegen.worlds.layout import jittered_grid, snap
from scenegen.worlds.materials import MaterialLibrary
from scenegen.worlds.parts import concat_parts
from scenegen.worlds.poi import Candidate, choose_poi
from scenegen.worlds.props import add_cars, dashes, straight_strips, street_lights
from scenegen.worlds.seeding import child_rngs
from scenegen.worlds.shapes import prisms
from scenegen.worlds.street_furniture import kerbs, park_furniture, square_furniture, street_furniture
from scenegen.worlds.terrain import Terrain, carve_pond, make_terrain
from scenegen.worlds.urban_buildings import add_urban_building
from scenegen.worlds.vegetation import add_trees
from scenegen.worlds.world import finish_world

SIDEWALK_M = 4.0
STREET_WIDTHS = np.array([12.0, 16.0, 20.0, 24.0])
STREET_WEIGHTS = np.array([0.3, 0.35, 0.25, 0.1])
MARK_LIFT_M = 0.03
POI_REACH_M = 100.0


@dataclass(frozen=True)
class Street:
    """A straight street across the world: axis 0 runs along y (x = const), axis 1 along x."""

    axis: int
    lo: float          # edge coordinate across the street (x for axis 0)
    hi: float

    @property
    def centre(self) -> float:
        return 0.5 * (self.lo + self.hi)

    @property
    def width(self) -> float:
        return self.hi - self.lo


def street_positions(rng: np.random.Generator, half: float, block_range, spacing: float) -> list[tuple[float, float]]:
    """(lo, hi) edges of parallel streets across [-half, half]: random widths, irregular blocks, on the grid."""
    out = []
    pos = -half + rng.uniform(0.1, 0.6) * block_range[0]
    while True:
        width = float(rng.choice(STREET_WIDTHS, p=STREET_WEIGHTS))
        lo = snap(pos, -half, spacing)
        if lo + width > half - 10.0:
            break
        out.append((lo, lo + width))
        pos = lo + width + rng.uniform(*block_range)
    return out


def intervals_between(edges: list[tuple[float, float]], half: float) -> list[tuple[float, float]]:
    """The gaps between streets (blocks along one axis), world edges included."""
    bounds = [-half] + [v for e in edges for v in e] + [half]
    return [(bounds[2 * i], bounds[2 * i + 1]) for i in range(len(bounds) // 2) if bounds[2 * i + 1] - bounds[2 * i] > 8.0]


def street_segments(street: Street, crossing: list[Street], half: float, margin: float) -> list[np.ndarray]:
    """Centre-line pieces (2, 2) of a street between its crossings, ``margin`` metres clear of them."""
    cuts = [(-half - margin, -half)] + [(c.lo, c.hi) for c in crossing] + [(half, half + margin)]
    segs = []
    for (_, a), (b, _) in zip(cuts[:-1], cuts[1:]):
        a, b = a + margin, b - margin
        if b - a < 4.0:
            continue
        if street.axis == 0:
            segs.append(np.array([[street.centre, a], [street.centre, b]]))
        else:
            segs.append(np.array([[a, street.centre], [b, street.centre]]))
    return segs


def build_urban(rng: np.random.Generator, cfg: WorldConfig) -> SceneSpec:
    r = child_rngs(rng, ("environment", "materials", "terrain", "streets", "blocks", "buildings", "roofs",
                         "cars", "lights", "trees", "park", "poi", "ground", "details", "furniture", "horizon"))
    sun, sky, weather = draw_environment(r["environment"], cfg)
    lib = MaterialLibrary(r["materials"], weather)
    half = cfg.size_m / 2.0
    spacing = cfg.urban_grid_m
    terrain = make_terrain(r["terrain"], cfg.size_m, spacing, float(r["terrain"].uniform(*cfg.urban_relief_m)),
                           feature_m=400.0, octaves=2)
    asm = Assembler()
    variation = GroundVariation(r["ground"], cfg.size_m)
    candidates: list[Candidate] = []

    # ---- street grid
    xs = street_positions(r["streets"], half, cfg.block_size_m, spacing)
    ys = street_positions(r["streets"], half, cfg.block_size_m, spacing)
    streets = [Street(0, lo, hi) for lo, hi in xs] + [Street(1, lo, hi) for lo, hi in ys]
    blocks = [(x0, y0, x1, y1) for x0, x1 in intervals_between(xs, half) for y0, y1 in intervals_between(ys, half)]

    # ---- block roles: one park, maybe a square, the rest built; the central built block gets a tower
    centres = np.array([[(b[0] + b[2]) / 2, (b[1] + b[3]) / 2] for b in blocks])
    dist = np.linalg.norm(centres, axis=1)
    order = np.argsort(dist)
    roles = ["built"] * len(blocks)
    interior = [i for i in order if abs(centres[i]).max() < half - 60]
    if len(interior) >= 3:
        roles[int(interior[int(r["blocks"].integers(1, min(5, len(interior))))])] = "park"
        if r["blocks"].random() < 0.7:
            free = [i for i in interior[1:8] if roles[i] == "built"]
            roles[int(free[int(r["blocks"].integers(len(free)))])] = "square"
    central = next(int(i) for i in order if roles[i] == "built")
    outermost = next(int(i) for i in order[::-1] if roles[i] == "built")

    # ---- the park's pond is dug before the ground is cut from the terrain (or the ground would cover it)
    ponds = {}
    for i, b in enumerate(blocks):
        if roles[i] == "park" and r["park"].random() < 0.6:
            x0, y0, x1, y1 = b[0] + SIDEWALK_M, b[1] + SIDEWALK_M, b[2] - SIDEWALK_M, b[3] - SIDEWALK_M
            centre = np.array([(x0 + x1) / 2 + (x1 - x0) * 0.25, (y0 + y1) / 2])
            radius = float(min(x1 - x0, y1 - y0) * 0.12)
            ponds[i] = (centre, radius, *carve_pond(terrain, r["park"], centre, radius))

    # ---- ground labels per quad: road, sidewalk, courtyard / park / square
    qx, qy = terrain.quad_centres()
    label = np.zeros(terrain.quads_shape, dtype=np.int64)           # 0 road
    block_id = np.full(terrain.quads_shape, -1)
    for i, (x0, y0, x1, y1) in enumerate(blocks):
        inside = (qx >= x0) & (qx < x1) & (qy >= y0) & (qy < y1)
        block_id[inside] = i
        core = (qx >= x0 + SIDEWALK_M) & (qx < x1 - SIDEWALK_M) & (qy >= y0 + SIDEWALK_M) & (qy < y1 - SIDEWALK_M)
        label[inside] = 1                                             # sidewalk
        label[core] = {"built": 2, "park": 3, "square": 4}[roles[i]]
    # (category, material kind, share of the partner: patched asphalt, worn paving and lawn, stains)
    ground = {0: ("road", "asphalt", 0.08), 1: ("sidewalk", "sidewalk", 0.1), 2: ("ground", "courtyard", 0.0),
              3: ("park", "lawn", 0.15), 4: ("ground", "plaza", 0.0)}
    for value, (category, kind, coverage) in ground.items():
        material = lib.pick(kind, r["blocks"], 1)
        piece = terrain.piece(label == value, lib.get(material).tile_m)
        if coverage > 0 and len(piece.vertices):
            piece = piece.with_weights(variation.weights(r["ground"], piece.vertices[:, :2], coverage, mottle=0.1))
        asm.add(category, material, piece, name=f"ground_{kind}")
    kerb = lib.pick("kerb", r["blocks"], 1)
    asm.add("kerb", kerb, kerbs(terrain, blocks, lib.get(kerb).tile_m))

    # ---- buildings
    storey_lo, storey_hi = cfg.storeys
    facades = lib.variants("facade", 4, tile_range=(4 * cfg.storey_height_m[0], 4 * cfg.storey_height_m[1]))
    glass = lib.variants("glass_facade", 3, tile_range=(4 * cfg.storey_height_m[0], 4 * cfg.storey_height_m[1]))
    rb = r["buildings"]
    for i, b in enumerate(blocks):
        if roles[i] != "built":
            continue
        inner = (b[0] + SIDEWALK_M, b[1] + SIDEWALK_M, b[2] - SIDEWALK_M, b[3] - SIDEWALK_M)
        centrality = float(np.exp(-(dist[i] / (0.35 * cfg.size_m)) ** 2))
        local_hi = storey_lo + (storey_hi - storey_lo) * centrality
        forced = None
        if i == central:
            forced = int(rb.integers(max(20, storey_lo), storey_hi + 1)) if storey_hi >= 20 else storey_hi
        elif i == outermost:
            forced = storey_lo
        style = "towers" if (forced is not None and i == central) or rb.random() < 0.3 + 0.4 * centrality else "perimeter"
        lots = _tower_lots(rb, inner) if style == "towers" else _perimeter_lots(rb, inner)
        for k, (poly, shape, lot_kind) in enumerate(lots):
            if forced is not None and k == 0:
                storeys = forced
            else:
                cap = local_hi if lot_kind == "tower" else min(local_hi, 8)
                storeys = int(round(storey_lo + (max(cap, storey_lo) - storey_lo) * rb.random() ** 1.5))
            add_urban_building(asm, lib, rb, r["roofs"], r["details"], terrain, poly, shape, lot_kind, storeys,
                               facades, glass)
            centroid = poly.centroid.coords[0]
            candidates.append(Candidate("landmark" if i == central and k == 0 else "building", tuple(centroid),
                                        f"{storeys} storeys"))

    # ---- park and square
    for i, b in enumerate(blocks):
        inner = (b[0] + SIDEWALK_M, b[1] + SIDEWALK_M, b[2] - SIDEWALK_M, b[3] - SIDEWALK_M)
        if roles[i] == "park":
            _park(asm, lib, r["park"], terrain, inner, ponds.get(i))
            candidates.append(Candidate("tree_group", ((b[0] + b[2]) / 2, (b[1] + b[3]) / 2), "park"))
        elif roles[i] == "square":
            _square(asm, lib, r["park"], terrain, inner)
            candidates.append(Candidate("landmark", ((b[0] + b[2]) / 2, (b[1] + b[3]) / 2), "fountain"))

    # ---- markings, cars, street lights and street trees along the street segments
    paint = lib.pick("marking", r["streets"], 1)
    paint_tile = lib.get(paint).tile_m
    park_xy, park_yaw, drive_xy, drive_yaw = [], [], [], []
    light_xy, light_dir, tree_xy = [], [], []
    zebra_a, zebra_b, dash_a, dash_b = [], [], [], []
    rc, rl = r["cars"], r["lights"]
    for st in streets:
        crossing = [c for c in streets if c.axis != st.axis]
        for seg in street_segments(st, crossing, half, 0.0):
            d = (seg[1] - seg[0]) / np.linalg.norm(seg[1] - seg[0])
            left = np.array([-d[1], d[0]])
            length = float(np.linalg.norm(seg[1] - seg[0]))
            # zebra crossings at both ends, a dashed centre line on wide streets
            offsets = np.arange(-st.width / 2 + 1.5, st.width / 2 - 1.0, 1.2)
            for end, inward in ((seg[0], d), (seg[1], -d)):
                starts = end + inward * 1.0 + offsets[:, None] * left
                zebra_a.append(starts)
                zebra_b.append(starts + inward * 3.0)
            if st.width >= 16 and length > 14:
                a, b = dashes(np.array([seg[0] + d * 6.0, seg[1] - d * 6.0]), 3.0, 5.0)
                dash_a.append(a)
                dash_b.append(b)
            if length < 20:
                continue
            # parked cars along both curbs, driving cars in the lanes (right-hand traffic)
            for side in (-1.0, 1.0):
                s = np.arange(8.0, length - 8.0, rc.uniform(5.8, 6.6))
                s = s[rc.random(len(s)) < cfg.parked_car_probability]
                park_xy.append(seg[0] + s[:, None] * d + side * (st.width / 2 - 1.2) * left)
                park_yaw.append(np.full(len(s), np.arctan2(d[1], d[0]) + (0.0 if side < 0 else np.pi)) + rc.normal(0, 0.02, len(s)))
                n_drive = rc.poisson(length / 1000.0 * rc.uniform(*cfg.driving_cars_per_km) / 2)
                s = rc.uniform(3.0, length - 3.0, n_drive)
                drive_xy.append(seg[0] + s[:, None] * d + side * (st.width / 4 - 0.5 if st.width >= 16 else 1.8) * left)
                drive_yaw.append(np.full(n_drive, np.arctan2(d[1], d[0]) + (0.0 if side < 0 else np.pi)) + rc.normal(0, 0.03, n_drive))
                # lights on the sidewalk, arm over the road; trees between them on some streets
                s = np.arange(rl.uniform(5, 15), length - 4.0, rl.uniform(26, 34))
                curb = st.width / 2 + 0.8
                light_xy.append(seg[0] + s[:, None] * d + side * curb * left)
                light_dir.append(np.tile(-side * left, (len(s), 1)))
                if rl.random() < 0.5:
                    s = np.arange(rl.uniform(8, 12), length - 6.0, rl.uniform(10, 14))
                    s = s[np.min(np.abs(s[:, None] - np.arange(0, length, 30.0)[None]), axis=1) > 3.0] if len(s) else s
                    tree_xy.append(seg[0] + s[:, None] * d + side * (st.width / 2 + 2.2) * left)
    asm.add("marking", paint, straight_strips(terrain, np.concatenate(zebra_a), np.concatenate(zebra_b), 0.5,
                                              MARK_LIFT_M, paint_tile, step=4.0))
    if dash_a:
        asm.add("marking", paint, straight_strips(terrain, np.concatenate(dash_a), np.concatenate(dash_b), 0.15,
                                                  MARK_LIFT_M, paint_tile, step=4.0))
    add_cars(asm, lib, rc, terrain, np.concatenate(park_xy + drive_xy), np.concatenate(park_yaw + drive_yaw),
             van_share=0.15)
    metal = lib.pick("metal", rl, 1)
    asm.add("street_light", metal, street_lights(terrain, np.concatenate(light_xy), np.concatenate(light_dir),
                                                 float(rl.uniform(7.0, 9.0)), lib.get(metal).tile_m))
    if tree_xy:
        pts = np.concatenate(tree_xy)
        pts = pts[np.all(np.abs(pts) < half - 3.0, axis=1)]
        rt = r["trees"]
        add_trees(asm, lib, rt, terrain, pts, [str(k) for k in rt.choice(["oak", "maple", "birch"], len(pts))],
                  rt.uniform(0.4, 0.65, len(pts)))
    segments = [(seg, st.width) for st in streets
                for seg in street_segments(st, [c for c in streets if c.axis != st.axis], half, 0.0)]
    street_furniture(asm, lib, r["furniture"], terrain, streets, segments)
    add_horizon(asm, lib, r["horizon"], terrain, cfg.size_m, "urban")

    # ---- flight paths: the street centre lines; point of interest: an object near the middle (or the crossing)
    flight_paths = [np.array([[s.centre, -half], [s.centre, half]]) if s.axis == 0 else np.array([[-half, s.centre], [half, s.centre]])
                    for s in streets]
    cx = min((s.centre for s in streets if s.axis == 0), key=abs, default=0.0)
    cy = min((s.centre for s in streets if s.axis == 1), key=abs, default=0.0)
    crossing = np.array([cx, cy]) + r["poi"].uniform(-3.0, 3.0, 2)
    candidates.append(Candidate("crossing", tuple(crossing), "crossing"))
    poi = choose_poi(r["poi"], candidates, POI_REACH_M, crossing)
    return finish_world("urban", asm, lib, terrain, cfg, sun, sky, weather, np.asarray(poi.xy), flight_paths, poi.kind)


def _perimeter_lots(rng: np.random.Generator, inner) -> list[tuple[Polygon, str, str]]:
    """Buildings in a ring along the block edges around a courtyard: rectangles of varied frontage."""
    x0, y0, x1, y1 = inner
    depth = float(rng.uniform(10.0, 16.0))
    if min(x1 - x0, y1 - y0) < 2 * depth + 8:
        return [(box(x0, y0, x1, y1), "rect", "row")]
    strips = [(x0, y0, x1, y0 + depth, 0), (x0, y1 - depth, x1, y1, 0),
              (x0, y0 + depth, x0 + depth, y1 - depth, 1), (x1 - depth, y0 + depth, x1, y1 - depth, 1)]
    lots = []
    for sx0, sy0, sx1, sy1, along_y in strips:
        a, b = (sy0, sy1) if along_y else (sx0, sx1)
        pos = a
        while b - pos > 6.0:
            width = float(rng.uniform(10.0, 30.0))
            end = b if b - (pos + width) < 8.0 else pos + width
            if rng.random() < 0.1:        # a gap between buildings
                pos = end
                continue
            lot = box(sx0, pos, sx1, end) if along_y else box(pos, sy0, end, sy1)
            lots.append((lot, "rect", "row"))
            pos = end
    return lots


def _tower_lots(rng: np.random.Generator, inner) -> list[tuple[Polygon, str, str]]:
    """One to four freestanding buildings of varied footprint (rectangle, L, U, courtyard) on a block."""
    x0, y0, x1, y1 = inner
    w, h = x1 - x0, y1 - y0
    nx = 2 if w > 70 and rng.random() < 0.7 else 1
    ny = 2 if h > 70 and rng.random() < 0.7 else 1
    lots = []
    for i in range(nx):
        for j in range(ny):
            cx0, cx1 = x0 + w * i / nx, x0 + w * (i + 1) / nx
            cy0, cy1 = y0 + h * j / ny, y0 + h * (j + 1) / ny
            margin = rng.uniform(2.0, 6.0)
            bw, bh = (cx1 - cx0) - 2 * margin, (cy1 - cy0) - 2 * margin
            if bw < 10 or bh < 10:
                continue
            shape = str(rng.choice(["rect", "rect", "L", "U", "courtyard"])) if min(bw, bh) > 24 else "rect"
            if shape == "rect" and rng.random() < 0.5:      # slimmer towers
                bw, bh = bw * rng.uniform(0.5, 0.9), bh * rng.uniform(0.5, 0.9)
            poly = footprint(shape, bw, bh, rng)
            lots.append((to_world(poly, ((cx0 + cx1) / 2, (cy0 + cy1) / 2), 0.0), shape, "tower"))
    return lots


def _distance_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points p (N, 2) to the segment a-b."""
    ab = b - a
    t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def _park(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, inner, pond) -> None:
    """Trees in groups and alone, two crossing gravel paths, benches, and the pond (centre, radius, outline,
    level) if the park has one."""
    x0, y0, x1, y1 = inner
    gravel = lib.pick("gravel", rng, 1)
    paths = [np.array([[x0, y0], [x1, y1]]), np.array([[x0, y1], [x1, y0]])]
    for p in paths:
        asm.add("path", gravel, worn_strip(terrain, rng, p, 3.0, 0.05, lib.get(gravel).tile_m,
                                           np.array([1.0, 0.3, 0.0, 0.0, 0.3, 1.0]), ragged_m=0.15))
    park_furniture(asm, lib, rng, terrain, paths)
    pts = jittered_grid(rng, inner, rng.uniform(9.0, 14.0), jitter=0.45)
    clear = (_distance_to_segment(pts, *paths[0]) > 4.0) & (_distance_to_segment(pts, *paths[1]) > 4.0)
    pts = pts[clear & (rng.random(len(pts)) < 0.6)]
    if pond is not None:
        centre, radius, outline, level = pond
        water = lib.pick("water", rng, 1)
        asm.add("water", water, flat_surface(outline, level, lib.get(water).tile_m))
        pts = pts[np.linalg.norm(pts - centre, axis=1) > radius * 1.8]
    add_trees(asm, lib, rng, terrain, pts, [str(k) for k in rng.choice(["oak", "maple", "beech", "birch", "conifer", "bush"], len(pts))],
              rng.uniform(0.5, 1.0, len(pts)))


def _square(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, inner) -> None:
    """A paved square with a fountain and trees at its corners."""
    x0, y0, x1, y1 = inner
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    radius = float(rng.uniform(4.0, 7.0))
    lo, hi = terrain.range_under(centre + radius * np.array([[1, 0], [-1, 0], [0, 1], [0, -1]]))
    concrete = lib.pick("concrete", rng, 2)
    water = lib.pick("water", rng, 1)
    rim = prisms(np.array([[*centre, lo - 0.3]]), radius, hi - lo + 0.9, 16, lib.get(concrete).tile_m, top=False)
    basin = flat_surface(Polygon(centre + radius * 0.98 * np.c_[np.cos(np.linspace(0, 2 * np.pi, 16, endpoint=False)),
                                                               np.sin(np.linspace(0, 2 * np.pi, 16, endpoint=False))]),
                         hi + 0.45, lib.get(water).tile_m)
    jet = prisms(np.array([[*centre, hi]]), 0.6, 2.0, 8, lib.get(concrete).tile_m)
    asm.add("prop", concrete, concat_parts([rim, jet]), name="fountain")
    asm.add("water", water, basin)
    inset = 6.0
    corners = np.array([[x0 + inset, y0 + inset], [x1 - inset, y0 + inset], [x1 - inset, y1 - inset], [x0 + inset, y1 - inset]])
    add_trees(asm, lib, rng, terrain, corners, ["maple"] * 4, np.full(4, 0.6))
    square_furniture(asm, lib, rng, terrain, centre, radius, inner)
