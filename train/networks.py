"""The depth network (shared ResNet18 encoder + U-Net decoder with four sigmoid disparity heads) and the pose head."""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from train.attitude import ATTITUDE_CHANNELS, input_ground_prior
from train.resnet import RESNET18_CHANNELS, ResNet18Encoder
from train.warp import pose_vector_to_matrix

ARCHITECTURE = "resnet18-unet-posegap-v1"
DECODER_CHANNELS = (16, 32, 64, 128, 256)
# How a head's sigmoid output s in [0, 1] becomes depth:
# - "disparity" (the paper's, after Monodepth2): linear in inverse depth between 1 / max and 1 / min. With
#   0.1-100 m, 30-100 m (most of an aerial frame) is s in [0, 0.0023], where the sigmoid saturates.
# - "log": linear in log depth, depth = min * (max / min) ** s: every ratio of depths gets the same share of
#   the range, so 1-1000 m puts 30 m at s = 0.49 and 300 m at 0.83.
DEPTH_OUTPUTS = ("disparity", "log")


def disparity_to_depth(disp: torch.Tensor, min_depth: float, max_depth: float) -> torch.Tensor:
    """Sigmoid output in [0, 1] -> depth in [min_depth, max_depth] through disparity (Monodepth2's mapping)."""
    min_disp, max_disp = 1.0 / max_depth, 1.0 / min_depth
    return 1.0 / (min_disp + (max_disp - min_disp) * disp)


def sigmoid_to_depth(s: torch.Tensor, min_depth: float, max_depth: float, output: str = "disparity") -> torch.Tensor:
    """Sigmoid output (any shape) in [0, 1] -> depth in metres by the named mapping (DEPTH_OUTPUTS)."""
    if output == "disparity":
        return disparity_to_depth(s, min_depth, max_depth)
    if output == "log":
        return min_depth * torch.exp(s * math.log(max_depth / min_depth))
    raise ValueError(f"unknown depth output {output!r}; expected one of {DEPTH_OUTPUTS}")


class ConvBlock(nn.Module):
    """3x3 convolution with reflection padding and ELU."""

    def __init__(self, in_ch: int, out_ch: int):
        super().__init__()
        self.conv = nn.Conv2d(in_ch, out_ch, 3, padding=1, padding_mode="reflect")
        self.act = nn.ELU(inplace=True)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.act(self.conv(x))


class DepthDecoder(nn.Module):
    """U-Net decoder: nearest-neighbour x2 upsampling, skip connections, sigmoid disparity at 4 scales.

    Input: the encoder's five feature maps. Output: list of (B, 1, H / 2**s, W / 2**s) disparities in
    [0, 1] for s = 0 .. num_scales - 1 (s = 0 is the input resolution).
    """

    def __init__(self, enc_channels=RESNET18_CHANNELS, num_scales: int = 4):
        super().__init__()
        self.num_scales = num_scales
        self.up_a, self.up_b, self.heads = nn.ModuleList(), nn.ModuleList(), nn.ModuleList()
        for i in range(4, -1, -1):
            in_a = enc_channels[-1] if i == 4 else DECODER_CHANNELS[i + 1]
            self.up_a.append(ConvBlock(in_a, DECODER_CHANNELS[i]))
            in_b = DECODER_CHANNELS[i] + (enc_channels[i - 1] if i > 0 else 0)
            self.up_b.append(ConvBlock(in_b, DECODER_CHANNELS[i]))
        for s in range(num_scales):
            self.heads.append(nn.Conv2d(DECODER_CHANNELS[s], 1, 3, padding=1, padding_mode="reflect"))

    def forward(self, features: list[torch.Tensor]) -> list[torch.Tensor]:
        x = features[-1]
        disps: dict[int, torch.Tensor] = {}
        for j, i in enumerate(range(4, -1, -1)):
            x = F.interpolate(self.up_a[j](x), scale_factor=2.0, mode="nearest")
            if i > 0:
                x = torch.cat([x, features[i - 1]], dim=1)
            x = self.up_b[j](x)
            if i < self.num_scales:
                disps[i] = torch.sigmoid(self.heads[i](x).float())  # float32 even under bf16 autocast
        return [disps[s] for s in range(self.num_scales)]


POSE_INPUTS = ("pair", "triplet")


class PoseHead(nn.Module):
    """Deepest encoder features of n_inputs images, concatenated -> n_poses (axis-angle, translation) pairs.

    "pair" (n_inputs 2, n_poses 1): (reference, matching image) -> the pose of that one matching image.
    "triplet" (n_inputs 3, n_poses 2; the paper's): (left, reference, right) -> both poses in one pass.
    Input: n_inputs (B, 512, h, w) maps. Output: n_poses tuples of (B, 3) axis-angle and (B, 3) translation of
    the transform that takes points from the reference camera to the matching camera. Global average pooling
    at the end; the 0.01 output scale (Monodepth2) keeps the first poses near identity. translation_scale
    multiplies the translation further (1 for the paper; 100 makes the outputs metres at the same init, for
    learning metric motion from known poses).
    """

    def __init__(self, channels: int = RESNET18_CHANNELS[-1], n_inputs: int = 2, n_poses: int = 1,
                 translation_scale: float = 1.0):
        super().__init__()
        self.n_poses, self.translation_scale = n_poses, float(translation_scale)
        self.net = nn.Sequential(
            nn.Conv2d(n_inputs * channels, 256, 1), nn.ReLU(inplace=True),
            nn.Conv2d(256, 256, 3, padding=1), nn.ReLU(inplace=True),
            nn.Conv2d(256, 256, 3, padding=1), nn.ReLU(inplace=True),
            nn.Conv2d(256, 6 * n_poses, 1),
        )

    def forward(self, *features: torch.Tensor) -> list[tuple[torch.Tensor, torch.Tensor]]:
        out = 0.01 * self.net(torch.cat(features, dim=1)).float().mean(dim=(2, 3))
        return [(out[:, 6 * k:6 * k + 3], self.translation_scale * out[:, 6 * k + 3:6 * k + 6])
                for k in range(self.n_poses)]


class DepthPoseModel(nn.Module):
    """Shared encoder + depth decoder + pose head; the depth path alone is what inference and export use."""

    def __init__(self, num_scales: int = 4, min_depth: float = 0.1, max_depth: float = 100.0,
                 depth_output: str = "disparity", pose_input: str = "pair", translation_scale: float = 1.0,
                 attitude_input: bool = False, ground_prior: bool = False):
        super().__init__()
        if depth_output not in DEPTH_OUTPUTS:
            raise ValueError(f"unknown depth output {depth_output!r}; expected one of {DEPTH_OUTPUTS}")
        if pose_input not in POSE_INPUTS:
            raise ValueError(f"unknown pose input {pose_input!r}; expected one of {POSE_INPUTS}")
        # attitude_input: every image comes with train/attitude.py's attitude maps (channels 3 and 4); ground_prior
        # (with it): the depth is relative to the level ground those maps give (train/attitude.py)
        if ground_prior and not attitude_input:
            raise ValueError("the ground prior needs the attitude input")
        self.attitude_input, self.ground_prior = bool(attitude_input), bool(ground_prior)
        self.encoder = ResNet18Encoder(ATTITUDE_CHANNELS if self.attitude_input else 0)
        self.depth_decoder = DepthDecoder(num_scales=num_scales)
        self.pose_input = pose_input
        self.pose_head = (PoseHead(n_inputs=3, n_poses=2, translation_scale=translation_scale) if pose_input == "triplet"
                          else PoseHead(translation_scale=translation_scale))
        self.min_depth, self.max_depth, self.depth_output = float(min_depth), float(max_depth), depth_output

    def to_depth(self, s: torch.Tensor, prior: torch.Tensor | None = None) -> torch.Tensor:
        """A head's sigmoid output -> depth in metres (this model's mapping and range), times the level-ground prior
        at the same resolution where the model has one (prior_of gives it)."""
        depth = sigmoid_to_depth(s, self.min_depth, self.max_depth, self.depth_output)
        return depth if prior is None else depth * prior

    def prior_of(self, images: torch.Tensor) -> torch.Tensor | None:
        """The level-ground prior (B, 1, H, W) of network inputs (B, C, H, W), or None for a model without one."""
        return input_ground_prior(images) if self.ground_prior else None

    def forward(self, triplets: torch.Tensor):
        """Training forward pass. triplets (B, 3, C, H, W): (left, reference, right) network input (C = 3, or 5 with
        the attitude maps) ->
        (sigmoid outputs [(B, 1, H/2**s, W/2**s)] of the reference, [ref->left, ref->right] poses (B, 4, 4)).

        It is `forward` (not a helper beside it) so that DistributedDataParallel sees the whole step."""
        B, T, C, H, W = triplets.shape
        feats = self.encoder(triplets.reshape(B * T, C, H, W))
        feats = [f.reshape(B, T, *f.shape[1:]) for f in feats]
        disps = self.depth_decoder([f[:, 1] for f in feats])
        deepest = feats[-1]
        if self.pose_input == "triplet":
            vectors = self.pose_head(deepest[:, 0], deepest[:, 1], deepest[:, 2])
        else:
            vectors = [self.pose_head(deepest[:, 1], deepest[:, j])[0] for j in (0, 2)]
        with torch.autocast(triplets.device.type, enabled=False):  # rotations in float32 under any autocast
            poses = [pose_vector_to_matrix(*v) for v in vectors]
        return disps, poses

    def depth(self, images: torch.Tensor) -> torch.Tensor:
        """(B, C, H, W) in [0, 1] (C as forward's) -> (B, 1, H, W) depth in metres (finest scale)."""
        return self.to_depth(self.depth_decoder(self.encoder(images))[0], self.prior_of(images))


class DepthOnly(nn.Module):
    """The inference graph: (B, C, H, W) images in [0, 1] (C = 3, or 5 with the attitude maps) -> (B, 1, H, W) depth;
    what ONNX export writes."""

    def __init__(self, model: DepthPoseModel):
        super().__init__()
        self.encoder, self.depth_decoder = model.encoder, model.depth_decoder
        self.min_depth, self.max_depth, self.depth_output = model.min_depth, model.max_depth, model.depth_output
        self.attitude_input, self.ground_prior = model.attitude_input, model.ground_prior

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        depth = sigmoid_to_depth(self.depth_decoder(self.encoder(images))[0], self.min_depth, self.max_depth,
                                 self.depth_output)
        return depth * input_ground_prior(images) if self.ground_prior else depth
