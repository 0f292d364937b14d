"""Small objects: draped strips (roads, tracks, markings), fences, hay bales, farm and site machinery, cars, street
lights."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from scenegen import same_bits
from scenegen.worlds.parts import Part, concat_parts
from scenegen.worlds.shapes import beams, boxes, grid_surface, polyline_frames, prisms, tubes
from scenegen.worlds.terrain import Terrain

if TYPE_CHECKING:
    from scenegen.worlds.assembly import Assembler
    from scenegen.worlds.materials import MaterialLibrary


def draped_strip(terrain: Terrain, path: np.ndarray, width: float, lift: float, tile_m: float,
                 across: int | None = None, step: float | None = None) -> Part:
    """A flat strip (road, track, marking) of the given width along a 2-D polyline, ``lift`` metres above
    the terrain at every vertex. Vertices are no further apart than the terrain spacing, so the strip
    follows the terrain closely. UVs: (along, across) / tile_m. Faces up."""
    step = step or terrain.spacing * 0.8
    across = across or max(int(np.ceil(width / (terrain.spacing * 0.8))) + 1, 2)
    pts, left, s = polyline_frames(path, step)
    offsets = np.linspace(-width / 2.0, width / 2.0, across)          # right edge to left edge
    xy = pts[:, None, :] + offsets[None, :, None] * left[:, None, :]
    z = terrain.height_at(xy) + lift
    uv = np.stack(np.broadcast_arrays(s[:, None], offsets[None, :] + width / 2.0), axis=-1) / tile_m
    return grid_surface(np.concatenate([xy, z[..., None]], axis=-1), uv)


def straight_strips(terrain: Terrain, a: np.ndarray, b: np.ndarray, width: float, lift: float, tile_m: float,
                    step: float = 2.0) -> Part:
    """Many short straight strips (markings) from a (N, 2) to b (N, 2) at once, draped like draped_strip,
    with a row of vertices at least every ``step`` metres. UVs: (along, across) / tile_m."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    if len(a) == 0:
        return Part.empty()
    d = b - a
    length = np.linalg.norm(d, axis=1)
    rows = max(int(np.ceil(length.max() / step)), 1) + 1
    left = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(length, 1e-9)[:, None]
    t = np.linspace(0.0, 1.0, rows)
    offsets = np.array([-width / 2.0, width / 2.0])
    xy = a[:, None, None, :] + t[None, :, None, None] * d[:, None, None, :] + offsets[None, None, :, None] * left[:, None, None, :]
    z = terrain.height_at(xy) + lift
    uv = np.stack(np.broadcast_arrays(t[None, :, None] * length[:, None, None], offsets[None, None, :] + width / 2.0), axis=-1)
    template = grid_surface(np.zeros((rows, 2, 3)), np.zeros((rows, 2, 2))).faces      # one strip's faces
    faces = (template[None] + (np.arange(len(a)) * rows * 2)[:, None, None]).reshape(-1, 3)
    return Part(np.concatenate([xy, z[..., None]], axis=-1).reshape(-1, 3), faces, uv.reshape(-1, 2) / tile_m)


def wheel_ruts(terrain: Terrain, path: np.ndarray, tile_m: float, gauge: float = 1.7, width: float = 0.42,
               lift: float = 0.025) -> Part:
    """The two tyre marks a vehicle leaves along a polyline (K, 2), ``gauge`` metres apart, draped on the ground."""
    pts, left, _ = polyline_frames(path, 2.0)
    ruts = []
    for side in (-gauge / 2, gauge / 2):
        wheel = pts + side * left
        ruts.append(straight_strips(terrain, wheel[:-1], wheel[1:], width, lift, tile_m, step=2.0))
    return concat_parts(ruts)


def dashes(path: np.ndarray, dash: float, gap: float, offset: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Start and end points (N, 2) each of dashes along a polyline (K, 2): length dash, separated by gap."""
    pts, _, s = polyline_frames(path, 0.5)
    start = np.arange(offset, s[-1] - dash + 1e-9, dash + gap)
    a = np.stack([np.interp(start, s, pts[:, 0]), np.interp(start, s, pts[:, 1])], axis=1)
    b = np.stack([np.interp(start + dash, s, pts[:, 0]), np.interp(start + dash, s, pts[:, 1])], axis=1)
    return a, b


def fence(terrain: Terrain, path: np.ndarray, post_spacing: float, height: float, tile_m: float) -> Part:
    """Wooden posts every post_spacing metres and two rails between them, following the terrain."""
    pts, _, _ = polyline_frames(path, post_spacing)
    g = terrain.height_at(pts)
    posts = boxes(np.c_[pts, g - 0.3], np.tile([0.12, 0.12, height + 0.3], (len(pts), 1)), 0.0, tile_m)
    rails = []
    for frac in (0.45, 0.85):
        p = np.c_[pts, g + frac * height]
        rails.append(beams(p[:-1], p[1:], 0.05, 0.1, tile_m))
    return concat_parts([posts, *rails])


def round_bales(terrain: Terrain, xy: np.ndarray, tile_m: float) -> Part:
    """Round hay bales standing on their flat side at xy (N, 2)."""
    g = terrain.height_at(xy)
    return prisms(np.c_[xy, g - 0.1], 0.75, 1.3, 8, tile_m)


def boxy_vehicle(terrain: Terrain, xy, yaw, dims: dict[str, float], tile_m: float) -> tuple[Part, Part]:
    """Body and cabin boxes of simple vehicles at xy (N, 2) heading yaw (N,); returns (body, cabin).

    dims: length, width, body_height, cabin_length, cabin_height, cabin_shift (along the heading).
    """
    xy = np.atleast_2d(xy)
    yaw = np.broadcast_to(np.asarray(yaw, dtype=np.float64), (len(xy),))
    half = dims["length"] / 2.0
    ahead = np.stack([np.cos(yaw), np.sin(yaw)], axis=1)
    side = np.stack([-ahead[:, 1], ahead[:, 0]], axis=1)
    # lowest ground under the four corners so the body never floats on a slope
    corners = [xy + sa * half * ahead + sb * dims["width"] / 2.0 * side for sa in (-1, 1) for sb in (-1, 1)]
    g = np.min([terrain.height_at(c) for c in corners], axis=0)
    n = len(xy)
    body = boxes(np.c_[xy, g - 0.05], np.tile([dims["length"], dims["width"], dims["body_height"] + 0.05], (n, 1)),
                 yaw, tile_m)
    cabin_xy = xy + dims["cabin_shift"] * ahead
    cabin = boxes(np.c_[cabin_xy, g + dims["body_height"]],
                  np.tile([dims["cabin_length"], dims["width"] * 0.86, dims["cabin_height"]], (n, 1)), yaw, tile_m)
    return body, cabin


def wheels(terrain: Terrain, xy, yaw, axles: list[tuple[float, float, float]], track: float, tile_m: float) -> Part:
    """Wheels of vehicles at xy (N, 2) heading yaw (N,): per axle (offset along the heading, radius, tyre
    width), a cylinder on each side ``track`` apart, resting on the ground."""
    xy = np.atleast_2d(xy)
    yaw = np.broadcast_to(np.asarray(yaw, dtype=np.float64), (len(xy),))
    ahead = np.stack([np.cos(yaw), np.sin(yaw)], axis=1)
    side = np.stack([-ahead[:, 1], ahead[:, 0]], axis=1)
    parts = []
    for offset, radius, width in axles:
        for sgn in (-1.0, 1.0):
            centre = xy + offset * ahead + sgn * track / 2 * side
            z = terrain.height_at(centre) + radius - 0.04
            inner = np.c_[centre - sgn * width / 2 * side, z]
            outer = np.c_[centre + sgn * width / 2 * side, z]
            parts.append(tubes(inner, outer, radius, radius, 10, tile_m))
    return concat_parts(parts)


def farm_machine(terrain: Terrain, kind: str, xy, yaw: float, tile_m: float, tyre_tile_m: float) -> tuple[Part, Part, Part]:
    """A tractor, trailer or combine harvester: (painted body, glass, tyres); tile sizes of paint and tyres."""
    xy = np.asarray(xy, dtype=np.float64).reshape(1, 2)
    ahead = np.array([np.cos(yaw), np.sin(yaw)])
    g = float(terrain.height_at(xy)[0])
    if kind == "tractor":
        hood = boxes(np.c_[xy + 0.9 * ahead, g + 0.7], [[2.2, 1.1, 1.0]], yaw, tile_m)
        cabin = boxes(np.c_[xy - 0.7 * ahead, g + 1.0], [[1.6, 1.5, 1.9]], yaw, tile_m)
        body = concat_parts([hood, boxes(np.c_[xy - 0.7 * ahead, g + 0.6], [[1.8, 1.6, 0.45]], yaw, tile_m)])
        tyres = wheels(terrain, xy, yaw, [(1.4, 0.5, 0.4), (-0.9, 0.8, 0.55)], 1.9, tyre_tile_m)
        return body, cabin, tyres
    if kind == "trailer":
        bed = boxes(np.c_[xy, g + 0.9], [[6.0, 2.4, 1.2]], yaw, tile_m)
        draw = beams(np.c_[xy + 3.0 * ahead, g + 0.8], np.c_[xy + 4.2 * ahead, g + 0.7], 0.15, 0.15, tile_m)
        return concat_parts([bed, draw]), Part.empty(), wheels(terrain, xy, yaw, [(-0.5, 0.55, 0.45), (0.7, 0.55, 0.45)],
                                                               2.2, tyre_tile_m)
    if kind == "combine":
        body = boxes(np.c_[xy, g + 1.2], [[7.5, 3.2, 2.6]], yaw, tile_m)
        header = boxes(np.c_[xy + 4.6 * ahead, g + 0.3], [[1.8, 7.5, 1.0]], yaw, tile_m)
        tank = boxes(np.c_[xy - 0.6 * ahead, g + 3.8], [[3.0, 2.8, 0.9]], yaw, tile_m)
        cabin = boxes(np.c_[xy + 2.6 * ahead, g + 3.0], [[1.6, 2.0, 1.3]], yaw, tile_m)
        tyres = wheels(terrain, xy, yaw, [(2.0, 0.85, 0.7), (-2.6, 0.6, 0.5)], 3.0, tyre_tile_m)
        return concat_parts([body, header, tank]), cabin, tyres
    raise ValueError(f"unknown farm machine {kind!r}")


def site_machine(terrain: Terrain, kind: str, xy, yaw: float, slew: float, tile_m: float,
                 tyre_tile_m: float) -> tuple[Part, Part, Part]:
    """An excavator (its upper body turned ``slew`` radians on its tracks, boom and bucket reaching out), a
    dump truck or a bulldozer: (painted body, glass, tracks or tyres); tile sizes of paint and rubber."""
    xy = np.asarray(xy, dtype=np.float64).reshape(1, 2)
    ahead = np.array([np.cos(yaw), np.sin(yaw)])
    side = np.array([-ahead[1], ahead[0]])
    g = float(terrain.height_at(xy)[0])
    if kind == "excavator":
        tracks = boxes(np.c_[np.r_[xy + 1.2 * side, xy - 1.2 * side], [g - 0.05, g - 0.05]],
                       [[4.4, 0.75, 0.9], [4.4, 0.75, 0.9]], yaw, tyre_tile_m)
        turn = yaw + slew
        reach = np.array([np.cos(turn), np.sin(turn)])
        across = np.array([-reach[1], reach[0]])
        house = boxes(np.c_[xy - 0.4 * reach, g + 0.95], [[3.4, 2.6, 1.15]], turn, tile_m)
        cabin = boxes(np.c_[xy + 0.6 * reach + 0.7 * across, g + 2.1], [[1.2, 1.0, 1.45]], turn, tile_m)
        root = np.c_[xy + 1.0 * reach - 0.2 * across, g + 1.9]
        elbow = np.c_[xy + 4.2 * reach - 0.2 * across, g + 4.3]
        wrist = np.c_[xy + 6.4 * reach - 0.2 * across, g + 0.9]
        arm = concat_parts([beams(root, elbow, 0.55, 0.6, tile_m), beams(elbow, wrist, 0.45, 0.5, tile_m),
                            boxes(np.c_[wrist[:, :2], g + 0.05], [[1.0, 1.1, 0.9]], turn, tile_m)])
        return concat_parts([house, arm]), cabin, tracks
    if kind == "dump_truck":
        chassis = boxes(np.c_[xy, g + 0.7], [[8.0, 2.5, 0.5]], yaw, tile_m)
        cab = boxes(np.c_[xy + 3.0 * ahead, g + 1.2], [[2.0, 2.5, 1.3]], yaw, tile_m)
        bed = boxes(np.c_[xy - 1.0 * ahead, g + 1.2], [[5.4, 2.6, 1.5]], yaw, tile_m)
        glass = boxes(np.c_[xy + 3.2 * ahead, g + 2.5], [[1.5, 2.2, 0.9]], yaw, tile_m)
        tyres = wheels(terrain, xy, yaw, [(3.0, 0.6, 0.45), (-1.2, 0.6, 0.9), (-2.7, 0.6, 0.9)], 2.1, tyre_tile_m)
        return concat_parts([chassis, cab, bed]), glass, tyres
    if kind == "bulldozer":
        tracks = boxes(np.c_[np.r_[xy + 1.1 * side, xy - 1.1 * side], [g - 0.05, g - 0.05]],
                       [[3.8, 0.65, 0.95], [3.8, 0.65, 0.95]], yaw, tyre_tile_m)
        body = boxes(np.c_[xy, g + 0.9], [[3.6, 1.6, 1.2]], yaw, tile_m)
        blade = boxes(np.c_[xy + 2.5 * ahead, g - 0.05], [[0.4, 3.4, 1.2]], yaw, tile_m)
        cabin = boxes(np.c_[xy - 0.7 * ahead, g + 2.1], [[1.5, 1.4, 1.3]], yaw, tile_m)
        return concat_parts([body, blade]), cabin, tracks
    raise ValueError(f"unknown site machine {kind!r}")


CAR = {"length": 4.3, "width": 1.8, "body_height": 0.85, "cabin_length": 2.2, "cabin_height": 0.6, "cabin_shift": -0.2}
VAN = {"length": 5.2, "width": 2.0, "body_height": 1.0, "cabin_length": 3.6, "cabin_height": 1.0, "cabin_shift": -0.6}
TRACTOR = {"length": 4.0, "width": 2.2, "body_height": 1.4, "cabin_length": 1.6, "cabin_height": 1.5, "cabin_shift": -0.9}


def street_lights(terrain: Terrain, xy: np.ndarray, arm_dir: np.ndarray, height: float, tile_m: float) -> Part:
    """Poles at xy (N, 2) with an arm of 1.8 m towards arm_dir (N, 2) (unit) and a lamp head at its end."""
    g = terrain.height_at(xy)
    n = len(xy)
    pole = boxes(np.c_[xy, g - 0.3], np.tile([0.22, 0.22, height + 0.3], (n, 1)), 0.0, tile_m)
    top = np.c_[xy, g + height - 0.15]
    end = np.c_[xy + 1.8 * arm_dir, g + height - 0.15]
    arm = beams(top, end, 0.1, 0.12, tile_m)
    yaw = same_bits.arctan2(arm_dir[:, 1], arm_dir[:, 0])
    lamp = boxes(np.c_[xy + 1.9 * arm_dir, g + height - 0.35], np.tile([0.7, 0.32, 0.22], (n, 1)), yaw, tile_m)
    return concat_parts([pole, arm, lamp])


def add_cars(asm: Assembler, lib: MaterialLibrary, rng: np.random.Generator, terrain: Terrain, xy: np.ndarray,
             yaw: np.ndarray, van_share: float = 0.0) -> None:
    """Boxy cars (and ``van_share`` of vans) at xy (N, 2) facing yaw (N,), in the library's car colours, one object
    per colour and body. Without vans nothing is drawn for them (the draws of the other parts stay as they were)."""
    paints = lib.car_paints()
    glass = lib.pick("car_glass", rng, 1)
    colour = rng.integers(0, len(paints), len(xy))
    van = rng.random(len(xy)) < van_share if van_share > 0 else np.zeros(len(xy), dtype=bool)
    for c, name in enumerate(paints):
        for is_van, dims in ((False, CAR), (True, VAN)):
            sel = (colour == c) & (van == is_van)
            if not sel.any():
                continue
            body, cabin = boxy_vehicle(terrain, xy[sel], yaw[sel], dims, lib.get(name).tile_m)
            asm.add("car", name, body)
            asm.add("car", glass, cabin)
