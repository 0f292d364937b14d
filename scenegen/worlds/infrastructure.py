"""The things between buildings and fields: power lines on poles, stone and garden walls, wire fences,
and street furniture (benches, bins, bollards, bus shelters, traffic lights)."""

from __future__ import annotations

import numpy as np

from scenegen.worlds.parts import Part, concat_parts

from scenegen.worlds.shapes import beams, boxes, polyline_frames, prisms, tubes
from scenegen.worlds.terrain import Terrain

WIRE_M = 0.035             # conductor thickness: thicker than real (1-2 cm) so a 384-pixel frame can catch it


def power_line(terrain: Terrain, path: np.ndarray, spacing: float, height: float, sag: float, wires: int,
               pole_tile_m: float, wire_tile_m: float) -> tuple[Part, Part]:
    """Wooden poles with a cross-arm along a polyline and ``wires`` conductors sagging between them.
    Returns (poles and arms, wires)."""
    pts, across, _ = polyline_frames(path, spacing)
    if len(pts) < 2:
        return Part.empty(), Part.empty()
    g = terrain.height_at(pts)
    poles = tubes(np.c_[pts, g - 1.0], np.c_[pts, g + height], 0.14, 0.11, 6, pole_tile_m)
    arm_z = g + height - 0.45
    arm = beams(np.c_[pts - 1.0 * across, arm_z], np.c_[pts + 1.0 * across, arm_z], 0.1, 0.12, pole_tile_m)
    offsets = np.linspace(-0.85, 0.85, wires) if wires > 1 else np.zeros(1)
    t = np.linspace(0.0, 1.0, 9)
    segments = []
    for o in offsets:
        a = np.c_[pts + o * across, arm_z + 0.12]                       # attachment points on the arms
        p0, p1 = a[:-1], a[1:]
        curve = p0[:, None, :] + t[None, :, None] * (p1 - p0)[:, None, :]
        curve[..., 2] -= sag * 4.0 * t * (1.0 - t)                      # parabolic sag (a catenary at this scale)
        segments.append(beams(curve[:, :-1].reshape(-1, 3), curve[:, 1:].reshape(-1, 3), WIRE_M, WIRE_M, wire_tile_m))
    return concat_parts([poles, arm]), concat_parts(segments)


def stone_wall(rng: np.random.Generator, terrain: Terrain, path: np.ndarray, width: float, height: float,
               tile_m: float) -> Part:
    """A dry-stone or garden wall: 1.5-2.5 m sections of slightly different height following the terrain."""
    pts, _, _ = polyline_frames(path, rng.uniform(1.5, 2.5))
    if len(pts) < 2:
        return Part.empty()
    g = terrain.height_at(pts)
    h = height * rng.uniform(0.9, 1.1, len(pts) - 1)
    parts = [beams(np.c_[pts[i:i + 1], g[i:i + 1] - 0.3], np.c_[pts[i + 1:i + 2], g[i + 1:i + 2] - 0.3],
                   width * rng.uniform(0.9, 1.1), h[i] + 0.3, tile_m) for i in range(len(pts) - 1)]
    return concat_parts(parts)


def wire_fence(terrain: Terrain, path: np.ndarray, post_spacing: float, height: float, post_tile_m: float,
               wire_tile_m: float) -> tuple[Part, Part]:
    """Thin posts and three strands of wire (pasture fence). Returns (posts, wires)."""
    pts, _, _ = polyline_frames(path, post_spacing)
    if len(pts) < 2:
        return Part.empty(), Part.empty()
    g = terrain.height_at(pts)
    posts = tubes(np.c_[pts, g - 0.3], np.c_[pts, g + height], 0.05, 0.045, 5, post_tile_m)
    strands = [beams(np.c_[pts[:-1], g[:-1] + f * height], np.c_[pts[1:], g[1:] + f * height], 0.02, 0.02, wire_tile_m)
               for f in (0.35, 0.65, 0.95)]
    return posts, concat_parts(strands)


# ------------------------------------------------------------------ street furniture

def benches(terrain: Terrain, xy: np.ndarray, yaw: np.ndarray, tile_m: float) -> Part:
    """Park benches: seat, back rest and two legs each, facing +yaw's left."""
    xy = np.atleast_2d(xy)
    if len(xy) == 0:
        return Part.empty()
    g = terrain.height_at(xy)
    yaw = np.broadcast_to(np.asarray(yaw, dtype=np.float64), (len(xy),))
    side = np.stack([-np.sin(yaw), np.cos(yaw)], 1)
    ahead = np.stack([np.cos(yaw), np.sin(yaw)], 1)
    n = len(xy)
    seat = boxes(np.c_[xy, g + 0.42], np.tile([1.8, 0.45, 0.06], (n, 1)), yaw, tile_m)
    back = boxes(np.c_[xy - 0.22 * side, g + 0.5], np.tile([1.8, 0.06, 0.45], (n, 1)), yaw, tile_m)
    legs = concat_parts([boxes(np.c_[xy + s * 0.75 * ahead, g - 0.1], np.tile([0.08, 0.45, 0.52], (n, 1)), yaw, tile_m)
                         for s in (-1.0, 1.0)])
    return concat_parts([seat, back, legs])


def bins_and_bollards(terrain: Terrain, bins_xy: np.ndarray, bollards_xy: np.ndarray, tile_m: float) -> Part:
    """Litter bins (0.9 m drums) and bollards (1 m posts)."""
    parts = []
    if len(bins_xy):
        parts.append(prisms(np.c_[bins_xy, terrain.height_at(bins_xy) - 0.1], 0.3, 1.0, 8, tile_m))
    if len(bollards_xy):
        parts.append(prisms(np.c_[bollards_xy, terrain.height_at(bollards_xy) - 0.2], 0.1, 1.2, 6, tile_m))
    return concat_parts(parts)


def bus_shelters(terrain: Terrain, xy: np.ndarray, yaw: np.ndarray, frame_tile_m: float, glass_tile_m: float
                 ) -> tuple[Part, Part]:
    """Bus shelters: four posts and a roof slab (frame), a back and two side panes (glass)."""
    xy = np.atleast_2d(xy)
    if len(xy) == 0:
        return Part.empty(), Part.empty()
    g = terrain.height_at(xy)
    yaw = np.broadcast_to(np.asarray(yaw, dtype=np.float64), (len(xy),))
    ahead = np.stack([np.cos(yaw), np.sin(yaw)], 1)
    side = np.stack([-ahead[:, 1], ahead[:, 0]], 1)
    n = len(xy)
    roof = boxes(np.c_[xy, g + 2.4], np.tile([3.6, 1.6, 0.12], (n, 1)), yaw, frame_tile_m)
    posts = concat_parts([boxes(np.c_[xy + a * 1.7 * ahead + b * 0.7 * side, g - 0.1], np.tile([0.08, 0.08, 2.5], (n, 1)),
                                yaw, frame_tile_m) for a in (-1, 1) for b in (-1, 1)])
    back = boxes(np.c_[xy - 0.72 * side, g + 0.2], np.tile([3.3, 0.03, 2.1], (n, 1)), yaw, glass_tile_m)
    sides = concat_parts([boxes(np.c_[xy + a * 1.72 * ahead, g + 0.2], np.tile([0.03, 1.3, 2.1], (n, 1)), yaw, glass_tile_m)
                          for a in (-1, 1)])
    return concat_parts([roof, posts]), concat_parts([back, sides])


def traffic_lights(terrain: Terrain, xy: np.ndarray, facing: np.ndarray, tile_m: float) -> Part:
    """Poles with a signal head facing ``facing`` (N,) radians."""
    xy = np.atleast_2d(xy)
    if len(xy) == 0:
        return Part.empty()
    g = terrain.height_at(xy)
    n = len(xy)
    pole = prisms(np.c_[xy, g - 0.3], 0.08, 3.6, 6, tile_m)
    head = boxes(np.c_[xy, g + 2.4], np.tile([0.3, 0.35, 1.0], (n, 1)), facing, tile_m)
    return concat_parts([pole, head])
