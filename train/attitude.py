"""The camera's attitude as a network input (`scenegen train --attitude-input`): two extra input channels holding, at
every pixel, the sine of its ray's elevation above the horizon (-1 straight down, 0 on the horizon) and the cosine
of its angle to the optical axis; and the level-ground prior the model's depth is relative to (--ground-prior).

A monocular network otherwise has to guess from the picture how the camera is tilted, and a ground plane's depth is
that tilt: in a Z-up world a flat ground seen from height h has depth h / -sin(elevation) along a ray, so with the
map the network sees the ramp of every view (oblique or nadir) instead of inferring it. The attitude is what a
drone knows anyway (gimbal and IMU log, or the photos' structure from motion: `scenegen gt-real`); synthetic frames
carry it exactly. Only pitch and roll enter: the map does not change with the heading.

Conventions (DESIGN.md): cameras are OpenCV (x right, y down, z forward), poses camera-to-world, the world Z-up.
The map is a function of the canvas's intrinsics and the up direction in camera coordinates, so it follows every
crop, resize and flip exactly when it is computed after them (mirroring the image mirrors camera x: up_x changes
sign).

The ground prior: a level ground 1 m below the camera has planar depth cos(off-axis angle) / sin(depression) along
a ray, which the two channels give. A model with the prior outputs depth = prior x its own depth mapping, so it
predicts how far each pixel is from what a flat world would put there (on flat land: one number, the height) rather
than the ramp itself; under median scaling the prior alone is eval/baselines.py's level_ground. Near and above the
horizon the prior is capped at GROUND_PRIOR_CAP heights."""

from __future__ import annotations

import numpy as np
import torch

ATTITUDE_CHANNELS = 2
GROUND_PRIOR_CAP = 20.0     # heights: the prior's largest depth (a ray 2.9 deg below the horizon), also for the sky


def up_in_camera(camera_to_world: np.ndarray | torch.Tensor):
    """(..., 4, 4) camera-to-world poses -> (..., 3) the world's up (+Z) in camera coordinates (R^T e_z: the
    rotation's third row)."""
    return camera_to_world[..., 2, :3]


def mirror_up(up: torch.Tensor, flip: torch.Tensor) -> torch.Tensor:
    """up (B, ..., 3) of images mirrored left-right where flip (B,) is true: camera x changes sign."""
    sign = torch.where(flip, -1.0, 1.0).to(up.dtype).reshape(-1, *([1] * (up.dim() - 1)))
    return torch.cat([up[..., :1] * sign, up[..., 1:]], dim=-1)


def unit_rays(K: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """K (B, 3, 3) -> (B, 3, height, width): the unit direction, in camera coordinates, of every pixel's ray
    K^-1 (u, v, 1) (pixel centres at integer coordinates, DESIGN.md)."""
    K = K.float()
    v, u = torch.meshgrid(torch.arange(height, dtype=torch.float32, device=K.device),
                          torch.arange(width, dtype=torch.float32, device=K.device), indexing="ij")
    x = (u[None] - K[:, 0, 2, None, None]) / K[:, 0, 0, None, None]
    y = (v[None] - K[:, 1, 2, None, None]) / K[:, 1, 1, None, None]
    rays = torch.stack([x, y, torch.ones_like(x)], dim=1)
    return rays / rays.norm(dim=1, keepdim=True)


def elevation_map(K: torch.Tensor, up: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """K (B, 3, 3) and up (B, 3) -> (B, 1, height, width): sin of each pixel ray's elevation above the horizon, its
    unit direction's component along up."""
    return attitude_maps(K, up, height, width)[:, :1]


def attitude_maps(K: torch.Tensor, up: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """K (B, 3, 3) and up (B, 3) -> (B, 2, height, width): the elevation map and each ray's cosine to the optical
    axis (its unit direction's z)."""
    rays = unit_rays(K, height, width)
    up = up.float() / up.float().norm(dim=-1, keepdim=True)
    return torch.cat([torch.einsum("bchw,bc->bhw", rays, up)[:, None], rays[:, 2:]], dim=1)


def ground_prior(attitude: torch.Tensor) -> torch.Tensor:
    """(B, 2, H, W) attitude channels -> (B, 1, H, W) planar depth of a level ground 1 m below the camera, capped at
    GROUND_PRIOR_CAP (near and above the horizon)."""
    sin_elevation, cos_axis = attitude[:, :1].float(), attitude[:, 1:2].float()
    return cos_axis / torch.maximum(-sin_elevation, cos_axis / GROUND_PRIOR_CAP)


def input_ground_prior(images: torch.Tensor) -> torch.Tensor:
    """(B, 3 + ATTITUDE_CHANNELS, H, W) network input (with_attitude's) -> (B, 1, H, W) its ground prior."""
    return ground_prior(images[:, 3:3 + ATTITUDE_CHANNELS])


def with_attitude(images: torch.Tensor, K: torch.Tensor, up: torch.Tensor) -> torch.Tensor:
    """images (B, 3, H, W) or triplets (B, T, 3, H, W), K (B, 3, 3) (one camera per batch element), up (B, 3) or
    (B, T, 3) -> the same with the attitude maps appended (channels 3 and 4)."""
    if images.dim() == 5:
        B, T = images.shape[:2]
        flat = with_attitude(images.flatten(0, 1), K.repeat_interleave(T, 0), up.reshape(B * T, 3))
        return flat.reshape(B, T, *flat.shape[1:])
    H, W = images.shape[-2:]
    return torch.cat([images, attitude_maps(K, up, H, W).to(images.dtype)], dim=1)
