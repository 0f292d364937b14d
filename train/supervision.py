"""Losses on what synthetic frames know exactly: the reference's depth (scale-invariant or metric log loss) and
the triplet's relative camera poses (translation in metres, rotation as axis-angle)."""

from __future__ import annotations

import torch
from kornia.geometry.conversions import rotation_matrix_to_axis_angle

SUPERVISION_MODES = ("none", "depth", "depth+pose")
# Eigen et al. (2014)'s lambda. 1: the loss is the variance of the log ratio over an image, blind to a global
# scale (what "depth" needs: its poses, and so its scale, come from the pose head). 0.85 (as BTS and AdaBins
# use): 15 % of the squared mean log ratio is kept, which fixes the absolute level (what "depth+pose" wants,
# whose poses are metric).
SCALE_INVARIANT_LAMBDA = 1.0
METRIC_LAMBDA = 0.85
# A rotation error of a radians moves an image point as much as a translation error of a * Z metres at depth
# Z: at the ~50 m our flights see, one radian of rotation weighs like 50 m of translation.
ROTATION_WEIGHT_M = 50.0


def log_depth_loss(depth: torch.Tensor, gt: torch.Tensor, valid: torch.Tensor, lam: float) -> torch.Tensor:
    """Eigen's log loss mean(g^2) - lam * mean(g)^2 with g = ln(pred) - ln(gt), per image over its valid pixels,
    then the mean over images that have any. depth, gt: (B, 1, H, W) metres; valid: (B, 1, H, W) bool.

    Returns a scalar (0 with a gradient path when no image has a valid pixel)."""
    mask = valid.to(depth.dtype)
    count = mask.sum(dim=(1, 2, 3))
    g = (torch.log(depth.clamp(min=1e-6)) - torch.log(gt.clamp(min=1e-6))) * mask
    mean = g.sum(dim=(1, 2, 3)) / count.clamp(min=1.0)
    mean_sq = (g * g).sum(dim=(1, 2, 3)) / count.clamp(min=1.0)
    per_image = mean_sq - lam * mean * mean
    has = count > 0
    if not bool(has.any()):
        return depth.sum() * 0.0
    return per_image[has].mean()


def pose_loss(predicted: torch.Tensor, known: torch.Tensor, rotation_weight: float = ROTATION_WEIGHT_M) -> torch.Tensor:
    """Mean L1 distance between predicted and known reference-to-matching transforms (N, 4, 4): translation in
    metres plus rotation_weight times the axis-angle difference in radians (the rotations between frames are
    small, where axis-angle vectors subtract like rotations)."""
    t_err = (predicted[:, :3, 3] - known[:, :3, 3]).abs().sum(dim=1)
    r_err = (rotation_matrix_to_axis_angle(predicted[:, :3, :3].contiguous())
             - rotation_matrix_to_axis_angle(known[:, :3, :3].contiguous())).abs().sum(dim=1)
    return (t_err + rotation_weight * r_err).mean()
