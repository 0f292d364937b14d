"""What makes a building read as one from the air: chimneys, dormers, gutters, solar panels on pitched roofs;
parapets and panel rows on flat roofs; façades with depth (pilasters and floor bands that set the windows
back, balconies, shop fronts with awnings).

Pitched-roof details work in the roof's local frame (x along the ridge, y across, z up; see
scenegen.worlds.buildings.pitched_roof) and are moved into the world like the roof itself. Every solid
reaches into the building or the roof it sits on, so nothing floats and there are no gaps to see through.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from scenegen.worlds.buildings import local_to_world
from scenegen.worlds.parts import Part, concat_parts
from scenegen.worlds.shapes import beams, box_template, boxes, convex_solids


@dataclass(frozen=True)
class RoofFrame:
    """A pitched roof: centre and yaw of the rectangle, its half-length L and half-width W, eave height,
    rise of the ridge above the eaves, overhang, and kind ('gable', 'hip' or 'shed')."""

    centre: tuple[float, float]
    yaw: float
    half_length: float
    half_width: float
    z_eave: float
    rise: float
    overhang: float
    kind: str

    def roof_z(self, y: np.ndarray) -> np.ndarray:
        """Height of the roof surface above the local line y (gable and hip: along the long sides)."""
        y = np.asarray(y, dtype=np.float64)
        if self.kind == "shed":          # high side at -W
            return self.z_eave + self.rise * (self.half_width - y) / (2 * self.half_width)
        return self.z_eave + self.rise * (1.0 - np.abs(y) / self.half_width)

    def world(self, local: np.ndarray) -> np.ndarray:
        return local_to_world(np.asarray(local, dtype=np.float64), self.centre, self.yaw)


def _local_boxes(frame: RoofFrame, lo: np.ndarray, hi: np.ndarray, tile_m: float) -> Part:
    """Axis-aligned boxes in the roof frame from corners lo (B, 3) to hi (B, 3), moved into the world."""
    v, f = box_template(bottom=True)
    local = lo[:, None, :] + (v[None] + np.array([0.5, 0.5, 0.0])) * (hi - lo)[:, None, :]
    return convex_solids(frame.world(local), f, tile_m)


def chimneys(rng: np.random.Generator, frame: RoofFrame, count: int, tile_m: float) -> Part:
    """Brick stacks through the roof near the ridge, 0.8-1.4 m above the roof where they come out."""
    if count <= 0:
        return Part.empty()
    x = rng.uniform(-0.7, 0.7, count) * frame.half_length
    y = rng.uniform(-0.35, 0.35, count) * frame.half_width
    size = np.c_[rng.uniform(0.5, 0.8, count), rng.uniform(0.5, 1.0, count)]
    top = frame.roof_z(np.abs(y) - size[:, 1] / 2 if frame.kind != "shed" else y - size[:, 1] / 2) + rng.uniform(0.8, 1.4, count)
    lo = np.c_[x - size[:, 0] / 2, y - size[:, 1] / 2, np.full(count, frame.z_eave - 0.5)]
    hi = np.c_[x + size[:, 0] / 2, y + size[:, 1] / 2, top]
    caps_lo = lo.copy()
    caps_lo[:, :2] -= 0.06
    caps_lo[:, 2] = top - 0.12
    caps_hi = hi.copy()
    caps_hi[:, :2] += 0.06
    return concat_parts([_local_boxes(frame, lo, hi, tile_m), _local_boxes(frame, caps_lo, caps_hi, tile_m)])


def gutters(frame: RoofFrame, tile_m: float) -> Part:
    """Gutters along the eaves' outer edge (both long sides; the low side of a shed roof)."""
    L, W, o = frame.half_length + frame.overhang, frame.half_width + frame.overhang, frame.overhang
    slope = frame.rise / frame.half_width if frame.kind != "shed" else frame.rise / (2 * frame.half_width)
    z = frame.z_eave - o * slope - 0.14
    sides = (1.0,) if frame.kind == "shed" else (-1.0, 1.0)
    p0 = frame.world(np.array([[-L, s * (W + 0.06), z] for s in sides]))
    p1 = frame.world(np.array([[L, s * (W + 0.06), z] for s in sides]))
    return beams(p0, p1, 0.13, 0.12, tile_m)


def dormers(rng: np.random.Generator, frame: RoofFrame, count: int, wall_tile_m: float, roof_tile_m: float
            ) -> tuple[Part, Part]:
    """Flat-topped dormers on a gable roof: a box standing out of one slope, its front at three quarters of
    the way down, its top meeting the roof behind. Returns (walls, roof slabs)."""
    if count <= 0 or frame.kind != "gable" or frame.rise < 2.2:
        return Part.empty(), Part.empty()
    W = frame.half_width
    top = frame.z_eave + min(1.6, 0.65 * frame.rise)
    y_back = W * (1.0 - (top + 0.15 - frame.z_eave) / frame.rise)           # the roof is 0.15 m above the top here
    y_front = 0.78 * W
    width = rng.uniform(1.4, 2.2, count)
    spots = np.linspace(-0.55, 0.55, count) * frame.half_length + rng.uniform(-0.6, 0.6, count)
    side = float(rng.choice([-1.0, 1.0]))
    y0, y1 = sorted((side * y_back, side * y_front))
    lo = np.c_[spots - width / 2, np.full(count, y0), np.full(count, frame.z_eave - 0.3)]
    hi = np.c_[spots + width / 2, np.full(count, y1), np.full(count, top)]
    slab_lo = np.c_[lo[:, 0] - 0.15, lo[:, 1] - (0.0 if side > 0 else 0.25), np.full(count, top)]
    slab_hi = np.c_[hi[:, 0] + 0.15, hi[:, 1] + (0.25 if side > 0 else 0.0), np.full(count, top + 0.12)]
    return _local_boxes(frame, lo, hi, wall_tile_m), _local_boxes(frame, slab_lo, slab_hi, roof_tile_m)


def roof_panels(rng: np.random.Generator, frame: RoofFrame, tile_m: float) -> Part:
    """A rectangle of solar modules on the roof slope facing local -y (the high-to-low slope of a shed
    roof), 0.1-0.16 m above the tiles and parallel to them."""
    W, L = frame.half_width, frame.half_length
    if frame.kind == "shed":
        y_lo, y_hi, z_lo, z_hi = -W, W, frame.roof_z(-W), frame.roof_z(W)
    else:
        y_lo, y_hi, z_lo, z_hi = 0.0, -W, frame.roof_z(0.0), frame.z_eave
    u0, u1 = sorted(rng.uniform(0.08, 0.3, 2) * np.array([1, 1]) + np.array([0.0, 0.55]))
    a = rng.uniform(0.45, 0.8) * L
    t = np.array([u0, u1])
    ys, zs = y_lo + t * (y_hi - y_lo), z_lo + t * (z_hi - z_lo)
    slope = np.array([0.0, y_hi - y_lo, z_hi - z_lo])
    normal = np.cross(np.array([1.0, 0.0, 0.0]), slope / np.linalg.norm(slope))
    if normal[2] < 0:
        normal = -normal
    corners = np.array([[-a, ys[0], zs[0]], [a, ys[0], zs[0]], [a, ys[1], zs[1]], [-a, ys[1], zs[1]]])
    slab = np.concatenate([corners + 0.1 * normal, corners + 0.16 * normal])   # the box template's corner order
    _, f = box_template(bottom=True)
    return convex_solids(frame.world(slab)[None], f, tile_m)


# ------------------------------------------------------------------ flat roofs

def parapet(poly: Polygon, top_z: float, height: float, thickness: float, tile_m: float) -> Part:
    """A low wall around the edge of a flat roof deck, from just below the deck to height above it."""
    from scenegen.worlds.buildings import walls

    ring = orient(poly, 1.0)
    inner = ring.buffer(-thickness, join_style="mitre")
    outer_wall = walls(ring, top_z, top_z + height, tile_m, top_z)
    parts = [outer_wall]
    if not inner.is_empty and inner.geom_type == "Polygon":
        inner_wall = walls(inner, top_z, top_z + height, tile_m, top_z)
        parts.append(Part(inner_wall.vertices, inner_wall.faces[:, ::-1], inner_wall.uvs))      # faces inwards
        rim = ring.difference(inner)
        from scenegen.worlds.buildings import flat_surface

        parts.append(flat_surface(rim, top_z + height, tile_m))
    return concat_parts(parts)


def panel_rows(rng: np.random.Generator, poly: Polygon, deck_z: float, tile_m: float) -> Part:
    """Rows of tilted solar modules on a flat roof deck (kept 2 m from its edge), all facing the same way:
    one tilted slab per row piece, the modules drawn by the 'solar' texture."""
    deck = poly.buffer(-2.0)
    if deck.is_empty or deck.area < 60.0:
        return Part.empty()
    x0, y0, x1, y1 = deck.bounds
    depth, tilt = 1.7, np.radians(rng.uniform(12, 25))
    rise = depth * np.sin(tilt)
    _, f = box_template(bottom=True)
    slabs = []
    for y in np.arange(y0 + 0.2, y1 - depth, rng.uniform(2.6, 3.4)):
        strip = shapely.box(x0, y, x1, y + depth).intersection(deck)
        for piece in getattr(strip, "geoms", [strip]):
            if piece.is_empty or piece.geom_type != "Polygon":
                continue
            px0, _, px1, _ = piece.bounds
            if px1 - px0 < 2.0 or piece.area < 0.9 * (px1 - px0) * depth:
                continue
            low, high = deck_z + 0.3, deck_z + 0.3 + rise         # the front edge low, the back edge high
            bottom = [[px0, y, low], [px1, y, low], [px1, y + depth, high], [px0, y + depth, high]]
            corners = np.array(bottom + [[c[0], c[1], c[2] + 0.05] for c in bottom])
            slabs.append(corners)
            legs_z = deck_z - 0.02
            slabs.append(np.array([[px0, y + depth - 0.1, legs_z], [px1, y + depth - 0.1, legs_z],
                                   [px1, y + depth, legs_z], [px0, y + depth, legs_z],
                                   [px0, y + depth - 0.1, high], [px1, y + depth - 0.1, high],
                                   [px1, y + depth, high], [px0, y + depth, high]]))
    if not slabs:
        return Part.empty()
    return convex_solids(np.stack(slabs), f, tile_m)


# ------------------------------------------------------------------ façades with depth

def _wall_edges(poly: Polygon) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(p, q, outward normal) of every edge of every ring of poly (exterior ccw: outward is to the right)."""
    poly = orient(poly, 1.0)
    out = []
    for ring in [poly.exterior, *poly.interiors]:
        pts = np.asarray(ring.coords)[:, :2]
        for p, q in zip(pts[:-1], pts[1:]):
            d = q - p
            length = np.linalg.norm(d)
            if length > 1e-6:
                out.append((p, q, np.array([d[1], -d[0]]) / length))
    return out


def facade_relief(poly: Polygon, ground_z: float, top_z: float, tile_m: float, cols: int, rows: int,
                  window_width: float, depth: float, pilasters: bool = True, bands: bool = True) -> Part:
    """Pilasters between the window columns and/or bands at every floor, ``depth`` proud of the wall, so
    the window texture of scenegen.textures ('windows') sits in reveals. Positions follow that texture's
    mapping: u = (position along the face's tangent) / tile_m, ``cols`` columns and ``rows`` storeys a tile."""
    col_w, storey = tile_m / cols, tile_m / rows
    pier = max((1.0 - window_width) * col_w * 0.8, 0.25)
    starts, sizes, yaws = [], [], []
    for p, q, n in _wall_edges(poly):
        t = np.array([-n[1], n[0]])                   # the face tangent faceted() projects u on
        a, b = sorted((p @ t, q @ t))
        length = b - a
        yaw = float(np.arctan2(t[1], t[0]))
        # pilasters at every column boundary strictly inside the edge
        k = np.arange(np.ceil(a / col_w + 1e-6), np.floor(b / col_w - 1e-6) + 1) if pilasters else np.zeros(0)
        for s in k * col_w:
            lam = (s - p @ t) / ((q - p) @ t)
            c = p + lam * (q - p) + n * depth / 2
            starts.append([c[0], c[1], ground_z - 0.2])
            sizes.append([pier, depth, top_z - ground_z + 0.2])
            yaws.append(yaw)
        # floor bands at every storey line above the ground floor
        mid = (p + q) / 2 + n * depth / 2
        floors = np.arange(1, int((top_z - ground_z) / storey + 1e-6) + 1) if bands else np.zeros(0)
        for z in ground_z + storey * floors:
            starts.append([mid[0], mid[1], min(z, top_z) - 0.3])
            sizes.append([length + depth, depth, 0.3])
            yaws.append(yaw)
    if not starts:
        return Part.empty()
    return boxes(np.array(starts), np.array(sizes), np.array(yaws), tile_m)


def balconies(rng: np.random.Generator, poly: Polygon, ground_z: float, tile_m: float, cols: int, rows: int,
              storeys: int, share: float, slab_tile_m: float, rail_tile_m: float) -> tuple[Part, Part]:
    """Balconies in front of some windows above the ground floor: a slab and a solid railing. (slabs, railings)."""
    col_w, storey = tile_m / cols, tile_m / rows
    slab, rail = [], []
    for p, q, n in _wall_edges(poly):
        t = np.array([-n[1], n[0]])
        a, b = sorted((p @ t, q @ t))
        centres = (np.arange(np.ceil(a / col_w), np.floor(b / col_w)) + 0.5) * col_w
        if len(centres) == 0 or rng.random() > 0.6:
            continue
        picked = centres[rng.random(len(centres)) < share]
        yaw = float(np.arctan2(t[1], t[0]))
        for s in picked:
            lam = (s - p @ t) / ((q - p) @ t)
            base = p + lam * (q - p)
            for level in range(1, storeys):
                z = ground_z + level * storey
                w = col_w * 0.8
                c = base + n * 0.6
                slab.append(([c[0], c[1], z - 0.05], [w, 1.2, 0.16], yaw))
                front = base + n * 1.15
                rail.append(([front[0], front[1], z + 0.1], [w, 0.08, 0.95], yaw))
    def build(items, tile):
        if not items:
            return Part.empty()
        pos, size, yaw = zip(*items)
        return boxes(np.array(pos), np.array(size), np.array(yaw), tile)
    return build(slab, slab_tile_m), build(rail, rail_tile_m)


def shop_fronts(rng: np.random.Generator, poly: Polygon, ground_z: float, storey: float, front_tile_m: float,
                awning_tile_m: float, min_length: float = 8.0) -> tuple[Part, Part]:
    """Ground-floor shop fronts on the long outer edges: a glazed band 0.35 m proud of the wall and, over
    some of them, a sloping awning. (fronts, awnings)."""
    fronts, awnings = [], []
    exterior = Polygon(orient(poly, 1.0).exterior)
    for p, q, n in _wall_edges(exterior):
        length = float(np.linalg.norm(q - p))
        if length < min_length:
            continue
        t = (q - p) / length
        yaw = float(np.arctan2(t[1], t[0]))
        c = (p + q) / 2 + n * 0.175
        fronts.append(([c[0], c[1], ground_z - 0.3], [length - 0.6, 0.35, storey * 0.85 + 0.3], yaw))
        if rng.random() < 0.5:
            a = (p + q) / 2 + n * 1.1      # awning centre line: 0.35 m (the front) to 1.9 m out
            awnings.append((a, (length - 0.6) * rng.uniform(0.5, 0.95), yaw, n, ground_z + storey * 0.85))
    front_part = Part.empty()
    if fronts:
        pos, size, yaw = zip(*fronts)
        front_part = boxes(np.array(pos), np.array(size), np.array(yaw), front_tile_m)
    awning_parts = []
    _, f = box_template(bottom=True)
    for wall_point, length, yaw, n, z in awnings:
        t = np.array([np.cos(yaw), np.sin(yaw)])
        # a thin slab from the shop front (0.35 m out, height z) sloping down by 0.5 m to 1.9 m out
        near, far = wall_point - n * 0.75, wall_point + n * 0.8
        quad = [near - t * length / 2, near + t * length / 2, far + t * length / 2, far - t * length / 2]
        heights = [z, z, z - 0.5, z - 0.5]
        bottom = [np.r_[q, h] for q, h in zip(quad, heights)]
        top = [b + np.array([0.0, 0.0, 0.06]) for b in bottom]
        corners = np.array(bottom + top)
        awning_parts.append(convex_solids(corners[None], f, awning_tile_m))
    return front_part, concat_parts(awning_parts)
