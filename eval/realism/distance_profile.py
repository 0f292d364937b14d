"""Aerial perspective, measured: mean CIE L*, chroma, a* and b* of the valid pixels at each distance along their
rays, over sequence folders with depth (rendered ones: exact depth; real ones from `scenegen gt-real`: their sparse
SfM depth). Haze (Koschmieder's law) lifts lightness and drains colour with distance, so the real photos' own profile
says how much haze the synthetic worlds should have without a classifier in between (bench/haze_profile.py).

Beside the colour, "detail": the mean magnitude of the L* gradient (L* per pixel, Sobel) with every image first
shrunk to one width (the training scale, so that a photo's finer sampling does not count as detail), then brought
back to its own grid to be read at its valid pixels: how much texture the land shows at each distance.

Every pixel weighs the same, so a bin's figure leans to the images with most pixels in it; the SfM points of a photo
lie where its features are (edges, texture), not on a uniform sample of its pixels.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from eval.realism.statistics import lab_pixels
from render.depth import planar_to_ray_length
from render.sequence import read_sequence
from scenegen.errors import UserError

EDGES_M = (50.0, 100.0, 200.0, 400.0, 800.0, 1600.0)
FIGURES = ("L", "chroma", "a", "b", "detail")
DETAIL_WIDTH = 128          # the training scale of the lewis-matched pools (128x96 at the photos' field of view)


def lightness_detail(lightness: np.ndarray, width: int = DETAIL_WIDTH) -> np.ndarray:
    """|grad L*| (L* per pixel of an image width pixels across) at every pixel of lightness's own grid."""
    h, w = lightness.shape
    small = cv2.resize(lightness.astype(np.float32), (width, max(1, round(h * width / w))), interpolation=cv2.INTER_AREA)
    gx = cv2.Sobel(small, cv2.CV_32F, 1, 0, ksize=3) / 8.0
    gy = cv2.Sobel(small, cv2.CV_32F, 0, 1, ksize=3) / 8.0
    return cv2.resize(np.hypot(gx, gy), (w, h), interpolation=cv2.INTER_LINEAR)


def distance_profile(folders: list[str | Path], edges: tuple[float, ...] = EDGES_M,
                     detail_width: int = DETAIL_WIDTH) -> list[dict]:
    """Per distance bin [edges[k], edges[k+1]) along the ray: pixel count and mean L*, chroma, a*, b* and detail
    (lightness_detail at detail_width) over the valid pixels (each frame's mask) of every frame of every sequence
    folder. Bins without a pixel have None figures."""
    bins = len(edges) - 1
    sums = np.zeros((bins, 1 + len(FIGURES)))
    for folder in folders:
        seq = read_sequence(folder)
        if not seq.has_depth():
            raise UserError(f"{folder} has no depth to profile by distance (a real sequence needs `scenegen gt-real`)")
        for i in range(len(seq)):
            rgb, depth, valid = seq.rgb(i), seq.depth(i), seq.mask(i)
            if rgb.shape[:2] != depth.shape:
                raise UserError(f"{folder}: frame {i}'s image and depth differ in size")
            ray = planar_to_ray_length(np.where(valid, depth, 0.0), seq.intrinsics)
            lab = lab_pixels(rgb)
            values = (np.ones(ray.shape), lab[..., 0], np.hypot(lab[..., 1], lab[..., 2]), lab[..., 1], lab[..., 2],
                      lightness_detail(lab[..., 0], detail_width))
            k = np.digitize(ray, edges) - 1
            use = valid & (k >= 0) & (k < bins)
            for column, v in enumerate(values):
                sums[:, column] += np.bincount(k[use], weights=v[use], minlength=bins)
    rows = []
    for k in range(bins):
        n = sums[k, 0]
        rows.append({"from_m": float(edges[k]), "to_m": float(edges[k + 1]), "pixels": int(n),
                     **{key: (float(sums[k, 1 + c] / n) if n else None) for c, key in enumerate(FIGURES)}})
    return rows
