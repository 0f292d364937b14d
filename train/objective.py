"""One forward pass of the training objective on a batch of triplets: depth and pose from the shared encoder,
warping of both matching images into the reference, minimum reprojection + smoothness over 4 scales (the
paper's), plus the depth and pose losses of --supervision on triplets whose depth and poses are known."""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch.profiler import record_function

from train.attitude import mirror_up, with_attitude
from train.augment import augment_depth, augment_triplets, flip_relative_poses
from train.losses import masked_mean, min_reprojection, photometric_error, smoothness
from train.networks import DepthPoseModel
from train.supervision import METRIC_LAMBDA, SCALE_INVARIANT_LAMBDA, log_depth_loss, pose_loss, ssi_loss
from train.warp import relative_pose, warp_to_reference


@dataclass
class ObjectiveSettings:
    ssim_alpha: float = 0.15
    smoothness: float = 1e-3
    bf16: bool = False  # the network runs under bfloat16 autocast; its outputs are cast back to float32
    supervision: str = "none"           # none, depth, depth+pose (train.supervision.SUPERVISION_MODES)
    depth_weight: float = 1.0           # weight of the depth loss beside the photometric term (see TrainConfig)
    pose_weight: float = 0.05           # weight of the pose loss (depth+pose)
    depth_loss: str = "silog"           # silog (Eigen's log loss) or ssi (MiDaS: scale and shift invariant)


def training_loss(model: DepthPoseModel, batch: dict, settings: ObjectiveSettings, device,
                  augment: bool = True) -> dict[str, torch.Tensor]:
    """Batch from TripletData -> {"loss", "photometric", "smoothness", "depth", "pose"} (scalars; loss has
    gradients). model is a DepthPoseModel or a DistributedDataParallel wrapping one.

    Every triplet gets the paper's objective: per scale s the output is upsampled to the input resolution and
    turned into depth, both matching images are warped into the reference, pe is the per-pixel minimum over
    them (pixels neither can see are left out); smoothness is taken at the scale's own resolution with weight
    lambda / 2**s. Triplets with known depth and poses (synthetic) add, by settings.supervision:
    - "depth": the scale-invariant log loss of every scale's depth against the exact depth, masked to the
      valid pixels (sky and beyond the maximum depth are left out), weighted by depth_weight;
    - "depth+pose": the metric log loss instead, the known relative poses in place of the pose head's in their
      warp (so the photometric term has exact motion and metric scale), and a pose loss that teaches the pose
      head metric motion for the triplets whose poses are unknown (real), weighted by pose_weight.
    """
    with record_function("objective: batch to device and augment"):
        images = batch["images"].to(device).float() / 255.0
        K = batch["K"].to(device)
        params = batch["params"].to(device) if augment else None
        if augment:
            clean, net_input, K = augment_triplets(images, K, params)
        else:
            clean, net_input = images, images
        if "up" in batch:      # the attitude map, taken on the augmented canvas (train/attitude.py)
            up = batch["up"].to(device)
            up = mirror_up(up, params[:, 4] > 0.5) if augment else up
            net_input = with_attitude(net_input, K, up)
    with record_function("objective: network"), \
            torch.autocast(torch.device(device).type, dtype=torch.bfloat16, enabled=settings.bf16):
        outputs, poses = model(net_input)
    outputs, poses = [d.float() for d in outputs], [p.float() for p in poses]
    core = getattr(model, "module", model)
    H, W = clean.shape[-2:]
    prior = core.prior_of(net_input[:, 1])      # None without the ground prior
    depth = scale_depths(outputs, core, H, W, prior)
    zero = depth.sum() * 0.0
    losses = {"depth": zero, "pose": zero}
    warp_poses = poses
    if "supervised" in batch:      # supervision from exact synthetic depth, or from the real frames' own SfM
        with record_function("objective: depth and pose losses"):
            losses["depth"], pose, warp_poses = _supervised_losses(batch, params, depth, poses, settings, device)
        losses["pose"] = zero if pose is None else pose
    with record_function("objective: warp and photometric loss"):
        photometric, smooth = reprojection_objective(depth, smoothness_maps(outputs, core), warp_poses, clean, K,
                                                     settings.ssim_alpha)
    loss = (photometric + settings.smoothness * smooth + settings.depth_weight * losses["depth"]
            + settings.pose_weight * losses["pose"])
    return {"loss": loss, "photometric": photometric, "smoothness": smooth, **losses}


def _supervised_losses(batch: dict, params, depth: torch.Tensor, poses: list, settings: ObjectiveSettings,
                       device) -> tuple[torch.Tensor, torch.Tensor | None, list]:
    """(depth loss, pose loss or None, the poses the warp uses) of the supervised triplets of batch: under
    depth+pose the known poses replace the pose head's where they are known."""
    known = batch["supervised"].to(device)
    poses_known = batch.get("poses_known", batch["supervised"]).to(device)
    gt_depth, gt_valid, gt_poses = known_targets(batch, params, device)
    gt_valid = gt_valid & known[:, None, None, None]
    lam = METRIC_LAMBDA if settings.supervision == "depth+pose" else SCALE_INVARIANT_LAMBDA
    B, _, H, W = gt_depth.shape
    S = depth.shape[0] // B
    if settings.depth_loss == "ssi":
        per_scale = [ssi_loss(d, gt_depth, gt_valid) for d in depth.view(S, B, 1, H, W)]
    else:
        per_scale = [log_depth_loss(d, gt_depth, gt_valid, lam) for d in depth.view(S, B, 1, H, W)]
    depth_loss = torch.stack(per_scale).mean()
    if settings.supervision == "depth+pose" and bool(poses_known.any()):
        pose = pose_loss(torch.cat([p[poses_known] for p in poses]), torch.cat([g[poses_known] for g in gt_poses]))
        return depth_loss, pose, [torch.where(poses_known[:, None, None], g, p) for g, p in zip(gt_poses, poses)]
    return depth_loss, None, poses


def known_targets(batch: dict, params: torch.Tensor | None, device) -> tuple[torch.Tensor, torch.Tensor, list]:
    """The reference's depth (B, 1, H, W), its validity (B, 1, H, W) and the known [ref->left, ref->right]
    poses (B, 4, 4) of a supervised batch, under the same augmentation as the images (params None: none)."""
    depth, valid = batch["depth"].to(device), batch["depth_valid"].to(device)
    cams = batch["poses"].to(device)
    rel = [relative_pose(cams[:, 1], cams[:, j]) for j in (0, 2)]
    if params is not None:
        depth, valid = augment_depth(depth, valid, params)
        rel = [flip_relative_poses(T, params[:, 4] > 0.5) for T in rel]
    return depth, valid, rel


def scale_depths(outputs: list[torch.Tensor], model: DepthPoseModel, H: int, W: int,
                 prior: torch.Tensor | None = None) -> torch.Tensor:
    """Per-scale sigmoid outputs (B, 1, H/2**s, W/2**s) -> (S*B, 1, H, W) depth in metres, ordered (s, b): each
    output upsampled (bilinear) to the input resolution, then mapped to depth (times the reference's level-ground
    prior (B, 1, H, W) where the model has one)."""
    return torch.cat([model.to_depth(F.interpolate(d, size=(H, W), mode="bilinear", align_corners=False) if s else d,
                                     prior) for s, d in enumerate(outputs)])


def smoothness_maps(outputs: list[torch.Tensor], model: DepthPoseModel) -> list[torch.Tensor]:
    """What the smoothness term is taken on, per scale at its own resolution: the sigmoid output itself where it
    is a disparity (the paper's), else inverse depth."""
    return outputs if model.depth_output == "disparity" else [1.0 / model.to_depth(o) for o in outputs]


def reprojection_objective(depth: torch.Tensor, smooth_maps: list[torch.Tensor], poses: list[torch.Tensor],
                           clean: torch.Tensor, K: torch.Tensor, alpha: float) -> tuple[torch.Tensor, torch.Tensor]:
    """The network's outputs -> (photometric term, smoothness term), each averaged over the scales.

    depth: (S*B, 1, H, W) from scale_depths; smooth_maps: per scale (B, 1, H/2**s, W/2**s) from smoothness_maps;
    poses: [ref->left, ref->right] (B, 4, 4); clean: (B, 3, 3, H, W) un-jittered triplets in [0, 1]; K: (B, 3, 3)
    at (W, H).
    """
    B, _, _, H, W = clean.shape
    ref = clean[:, 1]
    S = len(smooth_maps)
    # Every (matching image j, scale s) pair is warped and scored in one batch, ordered (j, s, b): the same
    # numbers as a loop over scales and images, in a handful of large operations instead of many small ones.
    sources = torch.stack([clean[:, 0], clean[:, 2]])                                   # (2, B, 3, H, W)
    warped, valid = warp_to_reference(
        sources[:, None].expand(2, S, *sources.shape[1:]).reshape(2 * S * B, 3, H, W),
        depth[None].expand(2, *depth.shape).reshape(2 * S * B, 1, H, W),
        K.repeat(2 * S, 1, 1),
        torch.stack(poses)[:, None].expand(2, S, B, 4, 4).reshape(2 * S * B, 4, 4))
    errors = photometric_error(warped, ref, alpha).view(2, S * B, 1, H, W)
    valid = valid.view(2, S * B, 1, H, W)
    best, any_valid = min_reprojection([errors[0], errors[1]], [valid[0], valid[1]])  # (S*B, 1, H, W)
    photometric = torch.stack([masked_mean(b, v) for b, v in zip(best.view(S, B, 1, H, W),
                                                                 any_valid.view(S, B, 1, H, W))]).mean()
    smooth = torch.stack([smoothness(d, ref) / (2 ** s) for s, d in enumerate(smooth_maps)]).mean()
    return photometric, smooth

