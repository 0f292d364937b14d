"""Augmentation of triplets with kornia, one draw per triplet: random crop + scale (intrinsics updated), flip of
the whole triplet (principal point mirrored), colour jitter (network input only; the loss sees the clean images).
The reference's exact depth and the triplet's known poses, where they are supervised, follow the same crop and flip."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from kornia.enhance import (adjust_brightness_accumulative, adjust_contrast_with_mean_subtraction, adjust_hue,
                            adjust_saturation_with_gray_subtraction)
from kornia.geometry.transform import crop_and_resize, hflip


@dataclass
class AugmentSettings:
    crop_min_scale: float = 0.8
    flip_p: float = 0.5
    brightness: float = 0.2
    contrast: float = 0.2
    saturation: float = 0.2
    hue: float = 0.1


def draw_params(rng: np.random.Generator, s: AugmentSettings, width: int, height: int) -> np.ndarray:
    """One draw for one triplet: (9,) float64 = crop x0, y0, x1, y1 (pixel centres), flip, b, c, s, h factors."""
    scale = rng.uniform(s.crop_min_scale, 1.0)
    cw, ch = scale * (width - 1), scale * (height - 1)
    x0, y0 = rng.uniform(0, width - 1 - cw), rng.uniform(0, height - 1 - ch)
    flip = float(rng.random() < s.flip_p)
    b, c, sa = (rng.uniform(1 - v, 1 + v) for v in (s.brightness, s.contrast, s.saturation))
    h = rng.uniform(-s.hue, s.hue)
    return np.array([x0, y0, x0 + cw, y0 + ch, flip, b, c, sa, h])


def identity_params(width: int, height: int) -> np.ndarray:
    return np.array([0.0, 0.0, width - 1.0, height - 1.0, 0.0, 1.0, 1.0, 1.0, 0.0])


def crop_resize_intrinsics(K: torch.Tensor, boxes: torch.Tensor, width: int, height: int) -> torch.Tensor:
    """K (B, 3, 3) after cropping boxes (B, 4) = x0, y0, x1, y1 (pixel centres, mapped to the corner pixel
    centres as crop_and_resize with align_corners=True does) and resizing to width x height."""
    sx = (width - 1) / (boxes[:, 2] - boxes[:, 0])
    sy = (height - 1) / (boxes[:, 3] - boxes[:, 1])
    out = K.clone()
    out[:, 0, 0], out[:, 1, 1] = K[:, 0, 0] * sx, K[:, 1, 1] * sy
    out[:, 0, 2], out[:, 1, 2] = (K[:, 0, 2] - boxes[:, 0]) * sx, (K[:, 1, 2] - boxes[:, 1]) * sy
    return out


def flip_intrinsics(K: torch.Tensor, flip: torch.Tensor, width: int) -> torch.Tensor:
    """Mirror the principal point (cx -> W - 1 - cx) where flip (B,) is true."""
    out = K.clone()
    out[:, 0, 2] = torch.where(flip, (width - 1) - K[:, 0, 2], K[:, 0, 2])
    return out


def jitter(images: torch.Tensor, params: torch.Tensor) -> torch.Tensor:
    """Colour jitter (torchvision formulas, fixed order b, c, s, h). images (B, 3, H, W); params (B, 4)."""
    x = adjust_brightness_accumulative(images, params[:, 0]).clamp(0, 1)
    x = adjust_contrast_with_mean_subtraction(x, params[:, 1]).clamp(0, 1)
    x = adjust_saturation_with_gray_subtraction(x, params[:, 2]).clamp(0, 1)
    return adjust_hue(x, params[:, 3] * 2 * math.pi).clamp(0, 1)


def augment_triplets(images: torch.Tensor, K: torch.Tensor, params: torch.Tensor):
    """images (B, 3 frames, 3, H, W) in [0, 1]; K (B, 3, 3); params (B, 9) from draw_params.

    Returns clean (B, 3, 3, H, W) (cropped, scaled, flipped: for the loss), jittered (same: the network's
    input) and K (B, 3, 3) of the augmented images. Every frame of a triplet gets the same draw.
    """
    B, T, C, H, W = images.shape
    params = params.to(images.dtype)
    boxes = params[:, :4]
    corners = torch.stack([boxes[:, [0, 1]], boxes[:, [2, 1]], boxes[:, [2, 3]], boxes[:, [0, 3]]], dim=1)
    flat = images.reshape(B * T, C, H, W)
    flat = crop_and_resize(flat, corners.repeat_interleave(T, 0), (H, W), align_corners=True)
    flip = params[:, 4] > 0.5
    flat = torch.where(flip.repeat_interleave(T)[:, None, None, None], hflip(flat), flat)
    K = flip_intrinsics(crop_resize_intrinsics(K, boxes, W, H), flip, W)
    jittered = jitter(flat, params[:, 5:].repeat_interleave(T, 0))
    return flat.reshape(B, T, C, H, W), jittered.reshape(B, T, C, H, W), K


def augment_depth(depth: torch.Tensor, valid: torch.Tensor, params: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The reference frame's depth (B, 1, H, W) and validity (B, 1, H, W) under the crop and flip of params (B, 9).

    Nearest-neighbour sampling: a depth value is never blended across a silhouette, and planar depth does not
    change under a crop and scale (only K does), so every kept value is still exact for its pixel's surface."""
    B, _, H, W = depth.shape
    params = params.to(depth.dtype)
    boxes = params[:, :4]
    corners = torch.stack([boxes[:, [0, 1]], boxes[:, [2, 1]], boxes[:, [2, 3]], boxes[:, [0, 3]]], dim=1)
    both = torch.cat([depth, valid.to(depth.dtype)], dim=1)
    both = crop_and_resize(both, corners, (H, W), mode="nearest", align_corners=True)
    flip = params[:, 4] > 0.5
    both = torch.where(flip[:, None, None, None], hflip(both), both)
    return both[:, :1], both[:, 1:] > 0.5


MIRROR_X = torch.diag(torch.tensor([-1.0, 1.0, 1.0, 1.0]))


def flip_relative_poses(ref_to_src: torch.Tensor, flip: torch.Tensor) -> torch.Tensor:
    """Relative poses (B, 4, 4) of a triplet seen mirrored left-right where flip (B,) is true.

    Mirroring the images mirrors the world in camera x: a point p becomes M p with M = diag(-1, 1, 1), so the
    motion T that moved p moves M p by M T M."""
    M = MIRROR_X.to(ref_to_src)
    return torch.where(flip[:, None, None], M @ ref_to_src @ M, ref_to_src)
