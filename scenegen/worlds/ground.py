"""Ground detail at every scale: blend weights that vary a field over tens of metres, crop rows with relief,
tramlines, tyre tracks, puddles and worn-edged tracks, all draped on the terrain.

The texture of a material repeats every few metres; what a drone sees at 50-150 m is the variation above
that: a field drier in one corner, a bare patch, darker wheel marks. ``GroundVariation`` gives each
vertex of a ground piece a weight towards its material's partner (scenegen.spec), from fractal noise
with octaves from 160 m down to 5 m, so no two fields vary alike.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.special import ndtri
from shapely.geometry import LineString, box

from scenegen.worlds.noise import NoiseField
from scenegen.worlds.parts import Part
from scenegen.worlds.shapes import grid_surface, polyline_frames
from scenegen.worlds.terrain import Terrain


def smoothstep(lo: float, hi: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - lo) / max(hi - lo, 1e-9), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


class GroundVariation:
    """Per-vertex blend weights from world-scale fractal noise (one noise field per world)."""

    def __init__(self, rng: np.random.Generator, size_m: float):
        self.period = 2.0 * size_m
        self.coarse = NoiseField(rng, self.period, 160.0, octaves=6, persistence=0.55)
        self.fine = NoiseField(rng, self.period, 12.0, octaves=2)

    def weights(self, rng: np.random.Generator, xy: np.ndarray, coverage: float, mottle: float = 0.25) -> np.ndarray:
        """Weights (N,) in [0, 1] at xy (N, 2): patches of the partner covering about ``coverage`` of the
        area (soft edges over a few metres), plus ``mottle`` of fine noise everywhere. Each call shifts
        the noise by a random offset, so neighbouring fields do not share their patches."""
        return self.pattern(rng, coverage, mottle)(xy)

    def pattern(self, rng: np.random.Generator, coverage: float, mottle: float = 0.25):
        """The weight function xy (N, 2) -> (N,) of one field (one random offset): what ``weights`` samples,
        for pieces that must match the field's own weights (grass relief laid over it)."""
        offset = rng.uniform(0.0, self.period, 2)
        # the noise is roughly normal around 0.53 with a spread of 0.13: place the threshold for the coverage
        threshold = 0.53 + 0.13 * float(ndtri(1.0 - float(np.clip(coverage, 0.01, 0.99))))

        def at(xy: np.ndarray) -> np.ndarray:
            patches = smoothstep(threshold - 0.05, threshold + 0.05, self.coarse(xy + offset))
            return np.clip((1.0 - mottle) * patches + mottle * self.fine(xy + offset), 0.0, 1.0)

        return at


# ------------------------------------------------------------------ crops with relief

def row_canopy(terrain: Terrain, rect, along_x: bool, row_m: float, height: float, dip: float, tile_m: float,
               headland_m: float = 2.0) -> Part:
    """Crop rows as a corrugated surface over a rectangular field (x0, y0, x1, y1): ridges ``height`` above
    the ground on the rows, ``dip`` lower between them, the outermost vertices down at the ground (the
    edge of the stand). Rows run along x if along_x, else along y. UVs (along, distance over the ridges
    across) / tile_m."""
    x0, y0, x1, y1 = rect
    x0, y0, x1, y1 = x0 + headland_m, y0 + headland_m, x1 - headland_m, y1 - headland_m
    if x1 - x0 < 4 * row_m or y1 - y0 < 4 * row_m:
        return Part.empty()
    a0, a1, c0, c1 = (x0, x1, y0, y1) if along_x else (y0, y1, x0, x1)
    along = np.linspace(a0, a1, max(int(np.ceil((a1 - a0) / (terrain.spacing * 0.8))), 1) + 1)
    across = np.arange(c0, c1 + 1e-9, row_m / 2.0)
    if not along_x:
        across = across[::-1]                      # keeps d(row) x d(column) pointing up
    aa, cc = np.meshgrid(along, across, indexing="ij")
    xy = np.stack([aa, cc], -1) if along_x else np.stack([cc, aa], -1)
    ridge = (np.arange(len(across)) % 2 == 0)[None, :]
    z = terrain.height_at(xy) + np.where(ridge, height, height - dip)
    z[[0, -1], :] = terrain.height_at(xy[[0, -1], :]) - 0.05
    z[:, [0, -1]] = terrain.height_at(xy[:, [0, -1]]) - 0.05
    # across: the distance over the corrugations along each row of vertices, so UV area matches surface area
    over = np.concatenate([np.zeros((len(along), 1)),
                           np.cumsum(np.hypot(np.diff(across)[None, :], np.diff(z, axis=1)), axis=1)], axis=1)
    uv = np.stack([aa - a0, over], -1) / tile_m
    return grid_surface(np.concatenate([xy, z[..., None]], -1), uv)


def field_lines(rect, angle: float, spacing: float, offsets: tuple[float, ...], margin: float,
                rng: np.random.Generator) -> list[np.ndarray]:
    """Straight lines (2, 2) along direction ``angle`` across a field every ``spacing`` metres, each split
    into parallel copies at ``offsets`` (the two wheels of a tramline), clipped ``margin`` inside it."""
    x0, y0, x1, y1 = rect
    inner = box(x0 + margin, y0 + margin, x1 - margin, y1 - margin)
    if inner.is_empty:
        return []
    d = np.array([np.cos(angle), np.sin(angle)])
    n = np.array([-d[1], d[0]])
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    reach = np.hypot(x1 - x0, y1 - y0)
    out = []
    for k in np.arange(-reach / 2 + rng.uniform(0, spacing), reach / 2, spacing):
        for o in offsets:
            p = centre + (k + o) * n
            piece = LineString([p - reach * d, p + reach * d]).intersection(inner)
            if piece.geom_type == "LineString" and piece.length > 10.0:
                out.append(np.asarray(piece.coords))
    return out


def wandering_path(rng: np.random.Generator, rect, margin: float, bends: int = 3) -> np.ndarray:
    """A smooth curve (K, 2) across a rectangle from one side to the opposite one, bending up to ``bends``
    times (at most once per 50 m of the rectangle's shorter side, so the bends stay gentle)."""
    x0, y0, x1, y1 = rect
    x0, y0, x1, y1 = x0 + margin, y0 + margin, x1 - margin, y1 - margin
    bends = int(max(1, min(bends, min(x1 - x0, y1 - y0) // 50)))
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    if rng.random() < 0.5:
        ctrl = np.c_[np.linspace(x0, x1, bends + 2), cy + 0.7 * rng.uniform(y0 - cy, y1 - cy, bends + 2)]
    else:
        ctrl = np.c_[cx + 0.7 * rng.uniform(x0 - cx, x1 - cx, bends + 2), np.linspace(y0, y1, bends + 2)]
    t = np.linspace(0.0, 1.0, len(ctrl))
    s = np.linspace(0.0, 1.0, 24 * (bends + 1))
    # ends at the sides; in between the natural spline may swing a little beyond the control rectangle
    return CubicSpline(t, ctrl, axis=0, bc_type="natural")(s)


def grass_relief(terrain: Terrain, rect, centre: np.ndarray, radius: float, tile_m: float, angle: float,
                 weights, bumps: NoiseField, amplitude: float, cell_m: float = 0.5) -> Part:
    """Grass relief where the camera flies low: a fine sheet (``cell_m``) over the part of a field within
    ``radius`` of ``centre``, a few centimetres above the ground and bumped up by up to ``amplitude``
    (noise ``bumps``: tussocks, ruts, uneven pasture), flat again towards its edges. It carries the
    field's own UVs (``angle``, ``tile_m``, as Terrain.piece) and blend ``weights`` (a function of xy), so it
    joins the field below it without a seam."""
    x0, y0, x1, y1 = rect
    lo = np.maximum([x0, y0], np.asarray(centre) - radius)
    hi = np.minimum([x1, y1], np.asarray(centre) + radius)
    if np.any(hi - lo < 4 * cell_m):
        return Part.empty()
    xs, ys = np.arange(lo[0], hi[0] + 1e-9, cell_m), np.arange(lo[1], hi[1] + 1e-9, cell_m)
    xy = np.stack(np.meshgrid(xs, ys), -1)                                  # rows along y, columns along x
    edge = np.minimum(np.minimum(xy[..., 0] - lo[0], hi[0] - xy[..., 0]), np.minimum(xy[..., 1] - lo[1], hi[1] - xy[..., 1]))
    inside = np.clip(1.0 - np.linalg.norm(xy - centre, axis=-1) / radius, 0.0, 1.0)
    taper = smoothstep(0.0, 4.0, edge) * smoothstep(0.0, 0.15, inside)
    z = terrain.height_at(xy) + 0.03 + amplitude * taper * bumps(xy)
    ca, sa = np.cos(angle), np.sin(angle)
    uv = np.stack([ca * xy[..., 0] + sa * xy[..., 1], -sa * xy[..., 0] + ca * xy[..., 1]], -1) / tile_m
    part = grid_surface(np.concatenate([xy, z[..., None]], -1), uv)
    # grid_surface winds d(row) x d(col) = y x x: pointing down; turn the faces up
    part = Part(part.vertices, part.faces[:, ::-1], part.uvs)
    return part.with_weights(weights(part.vertices[:, :2]))


# ------------------------------------------------------------------ draped pieces

def draped_disc(terrain: Terrain, rng: np.random.Generator, centre, radius: float, lift: float, tile_m: float,
                segments: int = 18, rings: int = 3) -> Part:
    """An irregular round patch (puddle, bare spot) lying ``lift`` above the terrain, facing up."""
    angle = np.arange(segments) * 2 * np.pi / segments
    wobble = 1.0 + 0.22 * np.sin(2 * angle + rng.uniform(0, 6)) + 0.12 * np.sin(3 * angle + rng.uniform(0, 6))
    return draped_fan(terrain, centre, radius, wobble, np.stack([np.cos(angle), np.sin(angle)], -1), lift, tile_m, rings)


def ellipse_offsets(radii: tuple[float, float], angle: float, segments: int = 48) -> np.ndarray:
    """(segments, 2) offsets from its centre to an ellipse with semi-axes ``radii`` turned by ``angle``, ccw."""
    t = np.arange(segments) * 2 * np.pi / segments
    local = np.stack([radii[0] * np.cos(t), radii[1] * np.sin(t)], -1)
    c, s = np.cos(angle), np.sin(angle)
    return local @ np.array([[c, s], [-s, c]])


def draped_ellipse(terrain: Terrain, centre, radii: tuple[float, float], angle: float, lift: float, tile_m: float,
                   segments: int = 48, rings: int = 4) -> Part:
    """A clean elliptical patch (a riding ring's sand, a pond of a park) draped ``lift`` above the terrain."""
    offsets = ellipse_offsets(radii, angle, segments)
    reach = np.linalg.norm(offsets, axis=1)
    return draped_fan(terrain, centre, 1.0, reach, offsets / reach[:, None], lift, tile_m, rings)


def draped_fan(terrain: Terrain, centre, radius: float, reach: np.ndarray, directions: np.ndarray, lift: float,
               tile_m: float, rings: int = 3) -> Part:
    """A patch from ``centre`` out to ``radius * reach`` (S,) along unit ``directions`` (S, 2, counter-clockwise),
    in ``rings`` concentric rings of vertices that follow the terrain ``lift`` above it, facing up; planar UVs."""
    segments = len(directions)
    r = np.linspace(0.0, 1.0, rings + 1)[1:]
    ring_xy = centre + (radius * r[:, None, None] * np.asarray(reach)[None, :, None]) * directions
    xy = np.concatenate([np.asarray(centre, dtype=np.float64)[None], ring_xy.reshape(-1, 2)])
    z = terrain.height_at(xy) + lift
    fan = [[0, 1 + i, 1 + (i + 1) % segments] for i in range(segments)]
    quads = []
    for k in range(rings - 1):
        a, b = 1 + k * segments, 1 + (k + 1) * segments
        for i in range(segments):
            j = (i + 1) % segments
            quads += [[a + i, b + i, b + j], [a + i, b + j, a + j]]
    return Part(np.c_[xy, z], np.array(fan + quads, dtype=np.int64), (xy - xy[0]) / tile_m)


def worn_strip(terrain: Terrain, rng: np.random.Generator, path: np.ndarray, width: float, lift: float,
               tile_m: float, profile: np.ndarray, ragged_m: float = 0.3) -> Part:
    """A track or path whose blend weights follow ``profile`` across it (from its right edge to its left:
    1 = worn into the partner, e.g. grass at the edges and on the middle strip), plus noise along it; its
    edges wander sideways by up to ``ragged_m``."""
    across = len(profile)
    pts, left, s = polyline_frames(path, terrain.spacing * 0.8)
    offsets = np.linspace(-width / 2.0, width / 2.0, across)
    wander = ragged_m * np.stack([np.sin(s / rng.uniform(3, 7) + rng.uniform(0, 6)) * np.sin(s / rng.uniform(11, 19)),
                                  np.sin(s / rng.uniform(3, 7) + rng.uniform(0, 6)) * np.sin(s / rng.uniform(11, 19))], 1)
    shift = np.zeros((len(s), across))
    shift[:, 0], shift[:, -1] = -np.abs(wander[:, 0]), np.abs(wander[:, 1])
    xy = pts[:, None, :] + (offsets[None, :] + shift)[..., None] * left[:, None, :]
    z = terrain.height_at(xy) + lift
    # u: the distance along each line of vertices (on the inside of a bend it is shorter than the centre's)
    along = np.concatenate([np.zeros((1, across)), np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=-1), axis=0)])
    uv = np.stack(np.broadcast_arrays(along, offsets[None, :] + width / 2.0), axis=-1) / tile_m
    noise = 0.25 * (rng.random((len(s), across)) - 0.5)
    weights = np.clip(np.asarray(profile)[None, :] + noise, 0.0, 1.0)
    part = grid_surface(np.concatenate([xy, z[..., None]], axis=-1), uv)
    return part.with_weights(weights.reshape(-1))
