"""Crops compared at one scale: resample to common pixels per radian, re-encode as JPEG, crop, split into folds.

Why each step:
- Scale: a classifier (or a distance) must not learn image size or ground sampling distance. Every image is
  resampled (area filter, only ever downwards) so that its focal length in pixels becomes the same
  ``pixels_per_radian``: then one pixel covers the same angle on both sides.
- JPEG: real photos arrive as JPEG, renders as PNG. Both sides are re-encoded with the same JPEG quality
  after resampling, so both carry the same compression at the compared scale (the photos' own JPEG blocks
  were 8 px at their original size and are smoothed away by the downsampling).
- Crops: square crops at uniformly random positions, so their offset relative to the 8 x 8 JPEG grid is
  uniform on both sides and no crop edge lines up with block edges more on one side than the other.
- Folds: consecutive frames overlap, so held-out data is split by runs of frames (blocks), never crop by
  crop: crops of one block all land in one fold.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from PIL import Image

from eval.realism.inputs import ImageRef
from render.camera_effects import jpeg_roundtrip
from scenegen.errors import UserError


@dataclass(frozen=True)
class CropSettings:
    size: int = 64                        # crop side in pixels at the common scale
    per_image: int = 16                   # crops drawn from every image
    jpeg_quality: int = 90                # both sides re-encoded at this quality; 0 = no re-encoding
    pixels_per_radian: float | None = None  # None: the smallest focal length (pixels) among all inputs
    block_frames: int = 6                 # consecutive frames that always share a fold


def common_pixels_per_radian(refs: list[ImageRef], requested: float | None) -> float:
    """The requested scale, or the coarsest one among the images (so every image is only downsampled)."""
    finest_needed = min(min(r.fx, r.fy) for r in refs)
    if requested is None:
        return float(finest_needed)
    if requested > finest_needed * 1.0001:
        raise UserError(f"--pixels-per-radian {requested:g} is finer than some images can give (the coarsest has "
                        f"{finest_needed:.1f} pixels per radian); choose at most {finest_needed:.1f}")
    return float(requested)


def resample_to_scale(rgb: np.ndarray, fx: float, fy: float, pixels_per_radian: float) -> np.ndarray:
    """(H, W, 3) uint8 with focal lengths fx, fy (pixels) -> the image whose focal length is pixels_per_radian."""
    h, w = rgb.shape[:2]
    size = (max(1, round(w * pixels_per_radian / fx)), max(1, round(h * pixels_per_radian / fy)))
    if size == (w, h):
        return rgb
    return cv2.resize(rgb, size, interpolation=cv2.INTER_AREA)


def load_at_scale(ref: ImageRef, pixels_per_radian: float, jpeg_quality: int) -> np.ndarray:
    with Image.open(ref.path) as im:
        rgb = np.asarray(im.convert("RGB"))
    return jpeg_roundtrip(resample_to_scale(rgb, ref.fx, ref.fy, pixels_per_radian), jpeg_quality)


def random_crops(image: np.ndarray, n: int, size: int, rng: np.random.Generator) -> np.ndarray:
    """n crops (n, size, size, 3) at uniformly random positions of image (H, W, 3)."""
    h, w = image.shape[:2]
    top = rng.integers(0, h - size + 1, n)
    left = rng.integers(0, w - size + 1, n)
    return np.stack([image[t:t + size, x:x + size] for t, x in zip(top, left)])


def block_folds(refs: list[ImageRef], k: int, block_frames: int | None) -> np.ndarray:
    """Fold (0 .. k-1) of every image: runs of block_frames frames of one source (None: the whole source) take
    the folds in turn, counting on across sources so that short sources still spread over all folds."""
    folds, block, previous = np.zeros(len(refs), int), -1, None
    for i, r in enumerate(refs):
        key = (r.source, None if block_frames is None else r.position // block_frames)
        if key != previous:
            block, previous = block + 1, key
        folds[i] = block % k
    return folds


@dataclass
class CropSet:
    """Crops of one side, (N, S, S, 3) uint8, with the image and fold each came from."""

    crops: np.ndarray
    image: np.ndarray
    fold: np.ndarray

    def where(self, mask: np.ndarray) -> np.ndarray:
        return self.crops[mask]

    def in_folds(self, *folds: int) -> np.ndarray:
        return self.crops[np.isin(self.fold, folds)]


def draw_crops(images: list[np.ndarray], folds: np.ndarray, settings: CropSettings,
               rng: np.random.Generator) -> CropSet:
    crops, image_idx, fold = [], [], []
    for i, img in enumerate(images):
        crops.append(random_crops(img, settings.per_image, settings.size, rng))
        image_idx += [i] * settings.per_image
        fold += [int(folds[i])] * settings.per_image
    return CropSet(np.concatenate(crops), np.array(image_idx), np.array(fold))


def check_crop_size(images: list[np.ndarray], refs: list[ImageRef], size: int) -> None:
    for img, ref in zip(images, refs):
        if min(img.shape[:2]) < size:
            raise UserError(f"{ref.path} is {img.shape[1]}x{img.shape[0]} at the common scale, smaller than the "
                            f"{size} px crops; use a smaller --crop-size or larger images")
