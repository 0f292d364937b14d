"""Aerial perspective, measured: mean CIE L*, chroma, a* and b* of the valid pixels at each distance along their
rays, over sequence folders with depth (rendered ones: exact depth; real ones from `scenegen gt-real`: their sparse
SfM depth). Haze (Koschmieder's law) lifts lightness and drains colour with distance, so the real photos' own profile
says how much haze the synthetic worlds should have without a classifier in between (bench/haze_profile.py).

Every pixel weighs the same, so a bin's figure leans to the images with most pixels in it; the SfM points of a photo
lie where its features are (edges, texture), not on a uniform sample of its pixels.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from eval.realism.statistics import lab_pixels
from render.depth import planar_to_ray_length
from render.sequence import read_sequence
from scenegen.errors import UserError

EDGES_M = (50.0, 100.0, 200.0, 400.0, 800.0, 1600.0)
FIGURES = ("L", "chroma", "a", "b")


def distance_profile(folders: list[str | Path], edges: tuple[float, ...] = EDGES_M) -> list[dict]:
    """Per distance bin [edges[k], edges[k+1]) along the ray: pixel count and mean L*, chroma, a*, b* over the valid
    pixels (each frame's mask) of every frame of every sequence folder. Bins without a pixel have None figures."""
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
            values = (np.ones(ray.shape), lab[..., 0], np.hypot(lab[..., 1], lab[..., 2]), lab[..., 1], lab[..., 2])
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
