"""Losses on what synthetic frames know exactly: the reference's depth (scale-invariant or metric log loss, or the
scale-and-shift-invariant loss with gradient matching of MiDaS) and the triplet's relative camera poses (translation
in metres, rotation as axis-angle)."""

from __future__ import annotations

import torch
from kornia.geometry.conversions import rotation_matrix_to_axis_angle

SUPERVISION_MODES = ("none", "depth", "depth+pose")
DEPTH_LOSSES = ("silog", "ssi")
SSI_GRADIENT_SCALES = 4      # MiDaS (Ranftl et al. 2020): gradient matching over 4 scales, weight 0.5
SSI_GRADIENT_WEIGHT = 0.5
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


def _normalise_disparity(x: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """(B, 1, H, W) -> per image (x - median) / mean absolute deviation over the valid pixels (MiDaS's alignment:
    a robust estimate of shift and scale that, unlike least squares, stays well conditioned when x is flat)."""
    out = torch.zeros_like(x)
    for b in range(x.shape[0]):
        v = valid[b]
        if int(v.sum()) < 2:
            continue
        values = x[b][v]
        centre = values.median()
        spread = (values - centre).abs().mean().clamp(min=1e-6 * values.abs().mean().detach() + 1e-12)
        out[b] = (x[b] - centre) / spread
    return out


def ssi_loss(depth: torch.Tensor, gt: torch.Tensor, valid: torch.Tensor, scales: int = SSI_GRADIENT_SCALES,
             gradient_weight: float = SSI_GRADIENT_WEIGHT) -> torch.Tensor:
    """The scale-and-shift-invariant loss of MiDaS in inverse depth: per image, the prediction's and the ground truth's
    disparity are each brought to zero median and unit mean absolute deviation over the valid pixels; the loss is the
    mean absolute residual plus gradient_weight times the gradient matching term (mean absolute difference of
    neighbouring residuals where both are valid) summed over `scales` halvings (Ranftl et al. 2020). Blind to a
    global scale and shift of disparity, it asks only for the relative structure, which is what transfers between
    domains (MiDaS, Depth Anything). depth, gt: (B, 1, H, W) metres; valid: (B, 1, H, W) bool. Returns a scalar (0
    with a gradient path when no image has two valid pixels)."""
    m = valid.to(depth.dtype)
    count = m.sum(dim=(1, 2, 3))
    has = count >= 2
    if not bool(has.any()):
        return depth.sum() * 0.0
    pred = _normalise_disparity(1.0 / depth.clamp(min=1e-6), valid)
    target = _normalise_disparity(torch.where(valid, 1.0 / gt.clamp(min=1e-6), torch.zeros_like(gt)), valid)
    residual = (pred - target) * m
    data = residual.abs().sum(dim=(1, 2, 3)) / count.clamp(min=1.0)
    gradient = torch.zeros_like(data)
    for k in range(scales):
        r, v = residual[..., :: 2 ** k, :: 2 ** k], m[..., :: 2 ** k, :: 2 ** k]
        gx = (r[..., 1:] - r[..., :-1]).abs() * v[..., 1:] * v[..., :-1]
        gy = (r[..., 1:, :] - r[..., :-1, :]).abs() * v[..., 1:, :] * v[..., :-1, :]
        gradient = gradient + (gx.sum(dim=(1, 2, 3)) + gy.sum(dim=(1, 2, 3))) / v.sum(dim=(1, 2, 3)).clamp(min=1.0)
    return (data + gradient_weight * gradient)[has].mean()


def pose_loss(predicted: torch.Tensor, known: torch.Tensor, rotation_weight: float = ROTATION_WEIGHT_M) -> torch.Tensor:
    """Mean L1 distance between predicted and known reference-to-matching transforms (N, 4, 4): translation in
    metres plus rotation_weight times the axis-angle difference in radians (the rotations between frames are
    small, where axis-angle vectors subtract like rotations)."""
    t_err = (predicted[:, :3, 3] - known[:, :3, 3]).abs().sum(dim=1)
    r_err = (rotation_matrix_to_axis_angle(predicted[:, :3, :3].contiguous())
             - rotation_matrix_to_axis_angle(known[:, :3, :3].contiguous())).abs().sum(dim=1)
    return (t_err + rotation_weight * r_err).mean()
