"""Views of realism crops that each keep one property and remove others, for the classifier of
eval/realism/measure.py to be trained on (bench/realism_tells.py: which property tells synthetic frames from real
photos). Every view maps uint8 crops (N, S, S, 3) to uint8 crops of the same shape, crop by crop, so that both
sides of a test and its floor are seen the same way.

- ``grey``: luma only (colour removed, tone and structure kept);
- ``structure``: each crop's channels brought to one mean and spread (the crop's brightness, contrast and colour
  cast removed; edges, texture and shapes kept);
- ``colour histogram``: each crop's pixels shuffled in place (every spatial structure removed, the crop's
  distribution of colours kept);
- ``coarse``: a Gaussian blur of BLUR_SIGMA_PX (fine detail, noise and JPEG blocks removed);
- ``fine detail``: the crop minus that blur, around mid-grey (only what the blur removed).
"""

from __future__ import annotations

import cv2
import numpy as np

from render.postfx import REC709_LUMA

BLUR_SIGMA_PX = 2.0
STRUCTURE_MEAN, STRUCTURE_STD = 128.0, 40.0


def _to_uint8(x: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(x), 0, 255).astype(np.uint8)


def grey(crops: np.ndarray) -> np.ndarray:
    luma = crops.astype(np.float32) @ REC709_LUMA.astype(np.float32)
    return np.repeat(_to_uint8(luma)[..., None], 3, axis=-1)


def structure(crops: np.ndarray) -> np.ndarray:
    x = crops.astype(np.float32)
    mean = x.mean(axis=(1, 2), keepdims=True)
    std = x.std(axis=(1, 2), keepdims=True)
    return _to_uint8((x - mean) / np.maximum(std, 1.0) * STRUCTURE_STD + STRUCTURE_MEAN)


def colour_histogram(crops: np.ndarray) -> np.ndarray:
    """Every crop's pixels in a random order of their own (fixed: the same crops shuffle the same way)."""
    rng = np.random.default_rng(0)
    n, h, w, c = crops.shape
    flat = crops.reshape(n, h * w, c)
    order = np.argsort(rng.random((n, h * w)), axis=1)
    return np.take_along_axis(flat, order[..., None], axis=1).reshape(crops.shape)


def _blurred(crops: np.ndarray) -> np.ndarray:
    return np.stack([cv2.GaussianBlur(c.astype(np.float32), (0, 0), BLUR_SIGMA_PX, borderType=cv2.BORDER_REFLECT)
                     for c in crops])


def coarse(crops: np.ndarray) -> np.ndarray:
    return _to_uint8(_blurred(crops))


def fine_detail(crops: np.ndarray) -> np.ndarray:
    return _to_uint8(crops.astype(np.float32) - _blurred(crops) + 128.0)


VIEWS = {"as measured": None, "grey": grey, "structure": structure, "colour histogram": colour_histogram,
         "coarse": coarse, "fine detail": fine_detail}


def detail_by_band(images: list[np.ndarray], bands: int = 4) -> dict[str, list[float]]:
    """Mean fine detail (|image - its 2 px blur|, over the channels), luma and max - min of the channels
    (a saturation) of each horizontal band of the frames, top to bottom: in oblique views the bands run from
    the far land to the near. Unlike a profile at SfM points (which sit on features) it weighs every pixel."""
    sums = {"fine_detail": np.zeros(bands), "luma": np.zeros(bands), "saturation": np.zeros(bands)}
    for image in images:
        detail = np.abs(fine_detail(image[None])[0].astype(np.float32) - 128.0).mean(axis=-1)
        luma = image.astype(np.float32) @ REC709_LUMA
        saturation = image.max(axis=-1).astype(np.float32) - image.min(axis=-1)
        h = image.shape[0]
        for k in range(bands):
            rows = slice(k * h // bands, (k + 1) * h // bands)
            for key, values in (("fine_detail", detail), ("luma", luma), ("saturation", saturation)):
                sums[key][k] += values[rows].mean()
    return {key: (v / max(len(images), 1)).tolist() for key, v in sums.items()}
