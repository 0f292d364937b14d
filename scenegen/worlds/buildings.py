"""Buildings from shapely footprints: walls extruded from the rings, flat, gable, hip and mono-pitch roofs.

Every building stands on the terrain: its walls start ``SINK_M`` below the lowest terrain point under the
footprint (no gaps on slopes) and its storeys count from the highest one. Wall UVs are (distance along
the wall, height above that ground level) / tile_m, so a facade's window rows start at the ground.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon, box
from shapely.geometry.polygon import orient

from scenegen.worlds.parts import Part, concat_parts, face_normals, faceted

SINK_M = 0.5
QUAD = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)


# ------------------------------------------------------------------ footprints (local frame, metres)

def footprint(shape: str, width: float, depth: float, rng: np.random.Generator) -> Polygon:
    """A footprint centred on the origin, axis-aligned: 'rect', 'L', 'U' or 'courtyard'."""
    w, d = width / 2.0, depth / 2.0
    outer = box(-w, -d, w, d)
    if shape == "rect":
        return outer
    if shape == "L":
        cw, cd = width * rng.uniform(0.35, 0.6), depth * rng.uniform(0.35, 0.6)
        sx, sy = rng.choice([-1, 1], 2)
        corner = box(sx * w - cw if sx > 0 else -w, sy * d - cd if sy > 0 else -d,
                     sx * w if sx > 0 else -w + cw, sy * d if sy > 0 else -d + cd)
        return outer.difference(corner)
    if shape == "U":
        nw, nd = width * rng.uniform(0.3, 0.5), depth * rng.uniform(0.4, 0.6)
        side = rng.choice([-1, 1])
        notch = box(-nw / 2, d - nd, nw / 2, d) if side > 0 else box(-nw / 2, -d, nw / 2, -d + nd)
        return outer.difference(notch)
    if shape == "courtyard":
        ring = min(width, depth) * rng.uniform(0.22, 0.32)
        return outer.difference(box(-w + ring, -d + ring, w - ring, d - ring))
    raise ValueError(f"unknown footprint shape {shape!r}")


def to_world(poly: Polygon, centre_xy, yaw: float) -> Polygon:
    """Rotate a local footprint by yaw (radians) and move it to centre_xy; exterior ccw, holes cw."""
    c, s = np.cos(yaw), np.sin(yaw)
    moved = shapely.affinity.affine_transform(poly, [c, -s, s, c, float(centre_xy[0]), float(centre_xy[1])])
    return orient(moved, 1.0)


# ------------------------------------------------------------------ walls and roofs

def walls(poly: Polygon, z_base: float, z_top, tile_m: float, v_origin: float) -> Part:
    """Vertical walls on every ring edge of poly, from z_base to z_top (a number or a function of (N, 2) xy)."""
    poly = orient(poly, 1.0)
    quads = []
    for ring in [poly.exterior, *poly.interiors]:
        pts = np.asarray(ring.coords)[:, :2]          # closed: last == first
        p, q = pts[:-1], pts[1:]
        top = z_top(pts) if callable(z_top) else np.full(len(pts), float(z_top))
        tp, tq = top[:-1], top[1:]
        zb = np.full(len(p), z_base)
        quads.append(np.stack([np.c_[p, zb], np.c_[q, zb], np.c_[q, tq], np.c_[p, tp]], axis=1))
    return faceted(np.concatenate(quads), QUAD, tile_m, v_origin)


def triangulate(poly: Polygon) -> np.ndarray:
    """Constrained Delaunay triangles of a polygon (holes respected): (M, 3, 2), counter-clockwise."""
    tris = shapely.constrained_delaunay_triangles(poly)
    coords = np.array([np.asarray(t.exterior.coords)[:3, :2] for t in tris.geoms])
    e1, e2 = coords[:, 1] - coords[:, 0], coords[:, 2] - coords[:, 0]
    cw = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    coords[cw] = coords[cw][:, ::-1]
    return coords


def flat_surface(poly: Polygon, z: float, tile_m: float) -> Part:
    """The polygon as a horizontal surface at height z, facing up, planar UVs."""
    tri = triangulate(poly)
    verts = np.concatenate([tri, np.full(tri.shape[:2] + (1,), z)], axis=-1)
    return faceted(verts.reshape(-1, 3), np.arange(len(verts) * 3).reshape(-1, 3), tile_m)


def _oriented(tri: np.ndarray, outward: np.ndarray) -> np.ndarray:
    """Flip triangles (M, 3, 3) whose normal points against outward (M, 3)."""
    flip = np.einsum("mc,mc->m", face_normals(tri), outward) < 0
    tri = tri.copy()
    tri[flip] = tri[flip][:, ::-1]
    return tri


def local_to_world(local: np.ndarray, centre_xy, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    out = local.copy()
    out[..., 0] = c * local[..., 0] - s * local[..., 1] + centre_xy[0]
    out[..., 1] = s * local[..., 0] + c * local[..., 1] + centre_xy[1]
    return out


def pitched_roof(kind: str, centre_xy, yaw: float, length: float, width: float, z_eave: float,
                 rise: float, overhang: float, roof_tile_m: float, wall_tile_m: float, v_origin: float
                 ) -> tuple[Part, Part]:
    """A 'gable', 'hip' or 'shed' (mono-pitch) roof over a length x width rectangle (ridge along length).

    Returns (roof part, wall part): the wall part fills the gable triangles or the shed's raised sides.
    """
    L, W, o = length / 2.0, width / 2.0, overhang
    slope = rise / W if kind != "shed" else rise / (2 * W)
    tris, wall_tris = [], []
    if kind in ("gable", "hip"):
        ze = z_eave - o * slope                                   # eave height at the overhang edge
        zr = z_eave + rise
        ridge = L - W if kind == "hip" else L + o
        ridge = max(ridge, 0.2)
        eL = L + o
        a, b, c, d = [-eL, -W - o, ze], [eL, -W - o, ze], [eL, W + o, ze], [-eL, W + o, ze]
        r0, r1 = [-ridge, 0.0, zr], [ridge, 0.0, zr]
        tris += [[a, b, r1], [a, r1, r0], [c, d, r0], [c, r0, r1]]
        if kind == "hip":
            tris += [[b, c, r1], [d, a, r0]]
        else:
            for sx in (-1.0, 1.0):
                wall_tris.append([[sx * L, -W, z_eave], [sx * L, W, z_eave], [sx * L, 0.0, z_eave + rise]])
    elif kind == "shed":
        zl, zh = z_eave - o * slope, z_eave + rise + o * slope
        tris += [[[-L - o, -W - o, zh], [L + o, -W - o, zh], [L + o, W + o, zl]],
                 [[-L - o, -W - o, zh], [L + o, W + o, zl], [-L - o, W + o, zl]]]
        for sx in (-1.0, 1.0):      # trapezoid between the eave line and the sloping roof, on both ends
            wall_tris += [[[sx * L, -W, z_eave], [sx * L, W, z_eave], [sx * L, -W, z_eave + rise]]]
        wall_tris += [[[-L, -W, z_eave], [L, -W, z_eave], [L, -W, z_eave + rise]],
                      [[-L, -W, z_eave], [L, -W, z_eave + rise], [-L, -W, z_eave + rise]]]
    else:
        raise ValueError(f"unknown roof kind {kind!r}")
    roof = local_to_world(np.array(tris, dtype=np.float64), centre_xy, yaw)
    roof = _oriented(roof, np.tile([0.0, 0.0, 1.0], (len(roof), 1)))
    roof_part = faceted(roof.reshape(-1, 3), np.arange(len(roof) * 3).reshape(-1, 3), roof_tile_m)
    if not wall_tris:
        return roof_part, Part.empty()
    wt = np.array(wall_tris, dtype=np.float64)
    outward_local = wt.mean(axis=1) * np.array([1.0, 1.0, 0.0])     # from the centre axis outwards
    wt = local_to_world(wt, centre_xy, yaw)
    outward = local_to_world(outward_local, (0.0, 0.0), yaw)
    wt = _oriented(wt, outward)
    wall_part = faceted(wt.reshape(-1, 3), np.arange(len(wt) * 3).reshape(-1, 3), wall_tile_m, v_origin)
    return roof_part, wall_part


@dataclass
class BuildingParts:
    walls: Part
    roof: Part
    ground_z: float       # storeys count from here
    top_z: float          # highest point of the building (roof ridge or roof deck)


def pitched_building(terrain, centre_xy, yaw: float, length: float, width: float, wall_height: float,
                     roof_kind: str, rise: float, overhang: float, wall_tile_m: float, roof_tile_m: float
                     ) -> BuildingParts:
    """A rectangular building with a pitched roof, standing on the terrain."""
    poly = to_world(box(-length / 2, -width / 2, length / 2, width / 2), centre_xy, yaw)
    lo, hi = terrain.range_under(np.asarray(poly.exterior.coords)[:, :2])
    z_eave = hi + wall_height
    wall = walls(poly, lo - SINK_M, z_eave, wall_tile_m, hi)
    roof, gables = pitched_roof(roof_kind, centre_xy, yaw, length, width, z_eave, rise, overhang,
                                roof_tile_m, wall_tile_m, hi)
    top = z_eave + rise + (overhang * rise / width if roof_kind == "shed" else 0.0)
    return BuildingParts(concat_parts([wall, gables]), roof, hi, top)


def flat_building(terrain, poly: Polygon, height: float, wall_tile_m: float, roof_tile_m: float) -> BuildingParts:
    """A building of any footprint (holes allowed) with a flat roof deck."""
    lo, hi = terrain.range_under(np.asarray(poly.exterior.coords)[:, :2])
    top = hi + height
    return BuildingParts(walls(poly, lo - SINK_M, top, wall_tile_m, hi), flat_surface(poly, top, roof_tile_m), hi, top)
