"""ResNet18 encoder written by hand (torchvision does not import beside the CPU torch build), with
torchvision's state-dict key layout (conv1, bn1, layer1.0.conv1, ..., layer4.1.downsample.0) so that an
ImageNet state dict saved from torchvision loads into it."""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn

from scenegen.errors import UserError

RESNET18_CHANNELS = (64, 64, 128, 256, 512)  # features after conv1 (1/2), layer1 (1/4) ... layer4 (1/32)
IMAGENET_MEAN, IMAGENET_STD = 0.45, 0.225   # Monodepth2's single-value input normalisation


class BasicBlock(nn.Module):
    """Two 3x3 convolutions with a residual connection; stride 2 and a 1x1 projection where the shape changes."""

    def __init__(self, in_ch: int, out_ch: int, stride: int = 1):
        super().__init__()
        self.conv1 = nn.Conv2d(in_ch, out_ch, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(out_ch)
        self.relu = nn.ReLU(inplace=True)
        self.conv2 = nn.Conv2d(out_ch, out_ch, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(out_ch)
        self.downsample = None
        if stride != 1 or in_ch != out_ch:
            self.downsample = nn.Sequential(nn.Conv2d(in_ch, out_ch, 1, stride, bias=False), nn.BatchNorm2d(out_ch))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        identity = x if self.downsample is None else self.downsample(x)
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return self.relu(out + identity)


class ResNet18Encoder(nn.Module):
    """(B, 3 + extra_channels, H, W) images in [0, 1] (and extra inputs, e.g. train/attitude.py's map, which are not
    normalised) -> five feature maps at 1/2 ... 1/32 of the input, channels RESNET18_CHANNELS."""

    def __init__(self, extra_channels: int = 0):
        super().__init__()
        self.extra_channels = int(extra_channels)
        self.conv1 = nn.Conv2d(3 + self.extra_channels, 64, 7, 2, 3, bias=False)
        self.bn1 = nn.BatchNorm2d(64)
        self.relu = nn.ReLU(inplace=True)
        self.maxpool = nn.MaxPool2d(3, 2, 1)
        self.layer1 = nn.Sequential(BasicBlock(64, 64), BasicBlock(64, 64))
        self.layer2 = nn.Sequential(BasicBlock(64, 128, 2), BasicBlock(128, 128))
        self.layer3 = nn.Sequential(BasicBlock(128, 256, 2), BasicBlock(256, 256))
        self.layer4 = nn.Sequential(BasicBlock(256, 512, 2), BasicBlock(512, 512))
        for m in self.modules():  # torchvision's initialisation
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
            elif isinstance(m, nn.BatchNorm2d):
                nn.init.ones_(m.weight)
                nn.init.zeros_(m.bias)

    def forward(self, images: torch.Tensor) -> list[torch.Tensor]:
        x = (images[:, :3] - IMAGENET_MEAN) / IMAGENET_STD
        if self.extra_channels:
            x = torch.cat([x, images[:, 3:]], dim=1)
        f0 = self.relu(self.bn1(self.conv1(x)))
        f1 = self.layer1(self.maxpool(f0))
        f2 = self.layer2(f1)
        f3 = self.layer3(f2)
        f4 = self.layer4(f3)
        return [f0, f1, f2, f3, f4]


def load_imagenet_weights(encoder: ResNet18Encoder, path: str | Path) -> None:
    """Load a torchvision resnet18 state dict file (the classifier 'fc.*' is ignored); bad file -> UserError."""
    path = Path(path)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise UserError(f"ImageNet weights file {path} cannot be read as a state dict ({exc.__class__.__name__}); "
                        f"save it with torch.save(resnet18.state_dict(), path)") from exc
    if isinstance(state, dict) and "state_dict" in state:
        state = state["state_dict"]
    state = {k: v for k, v in state.items() if not k.startswith("fc.")}
    if encoder.extra_channels and "conv1.weight" in state:   # extra inputs start ignored: ImageNet's filters intact
        w = state["conv1.weight"]
        state["conv1.weight"] = torch.cat([w, w.new_zeros(w.shape[0], encoder.extra_channels, *w.shape[2:])], dim=1)
    missing, unexpected = encoder.load_state_dict(state, strict=False)
    if missing or unexpected:
        raise UserError(f"ImageNet weights file {path} is not a torchvision resnet18 state dict "
                        f"({len(missing)} keys missing, {len(unexpected)} unexpected)")
