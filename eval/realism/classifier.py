"""Classifier two-sample test: a small CNN trained here to tell crops of set A from crops of set B.

Its balanced accuracy on held-out crops (of images it never saw) measures how distinguishable the sets are:
0.5 means indistinguishable, 1.0 means told apart every time. It is trained from scratch on the CPU (no
pretrained weights can be downloaded here), on equal numbers of crops of each class.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn


@dataclass(frozen=True)
class ClassifierSettings:
    steps: int = 600          # optimiser steps (about a minute for 64 px crops on one CPU core)
    batch_size: int = 64
    lr: float = 1e-3
    weight_decay: float = 1e-4


def probe_network() -> nn.Module:
    """Three 3x3 convolutions of stride 2 (32, 64, 128 channels; each still sees every pixel) with batch norm,
    global average pooling, one logit. About 0.1 s per batch of 64 crops of 64 px on one CPU core."""
    def block(cin, cout):
        return [nn.Conv2d(cin, cout, 3, stride=2, padding=1), nn.BatchNorm2d(cout), nn.ReLU()]

    return nn.Sequential(*block(3, 32), *block(32, 64), *block(64, 128),
                         nn.AdaptiveAvgPool2d(1), nn.Flatten(), nn.Dropout(0.2), nn.Linear(128, 1))


def _tensor(crops: np.ndarray) -> torch.Tensor:
    """(N, S, S, 3) uint8 -> (N, 3, S, S) float32 in [-0.5, 0.5]."""
    return torch.from_numpy(np.ascontiguousarray(crops)).permute(0, 3, 1, 2).float() / 255.0 - 0.5


def _flip(x: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    """Random horizontal and vertical flips per crop (the same augmentation for both classes)."""
    h = torch.rand(len(x), generator=gen) < 0.5
    v = torch.rand(len(x), generator=gen) < 0.5
    x = torch.where(h[:, None, None, None], x.flip(3), x)
    return torch.where(v[:, None, None, None], x.flip(2), x)


def balanced_accuracy(logits: torch.Tensor, labels: torch.Tensor) -> float:
    pred = logits > 0
    per_class = [(pred[labels == c] == bool(c)).float().mean().item() for c in (0, 1)]
    return float(np.mean(per_class))


def two_sample_accuracy(train_a: np.ndarray, train_b: np.ndarray, test_a: np.ndarray, test_b: np.ndarray,
                        seed: int, settings: ClassifierSettings = ClassifierSettings()) -> dict:
    """Train on train_a (label 0) vs train_b (label 1), return held-out balanced accuracy and the training curve.

    All inputs (N, S, S, 3) uint8 crops. Each class is drawn equally often in every batch.
    """
    if min(len(train_a), len(train_b), len(test_a), len(test_b)) < 1:
        raise ValueError("two_sample_accuracy needs crops on both sides of both splits")
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    net = probe_network()
    opt = torch.optim.AdamW(net.parameters(), lr=settings.lr, weight_decay=settings.weight_decay)
    xa, xb = _tensor(train_a), _tensor(train_b)
    half = settings.batch_size // 2
    labels = torch.cat([torch.zeros(half), torch.ones(half)])
    losses = []
    net.train()
    for _ in range(settings.steps):
        ia = torch.randint(len(xa), (half,), generator=gen)
        ib = torch.randint(len(xb), (half,), generator=gen)
        x = _flip(torch.cat([xa[ia], xb[ib]]), gen)
        loss = nn.functional.binary_cross_entropy_with_logits(net(x).squeeze(1), labels)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    net.eval()
    with torch.no_grad():
        x = torch.cat([_tensor(test_a), _tensor(test_b)])
        logits = torch.cat([net(x[i:i + 512]).squeeze(1) for i in range(0, len(x), 512)])
    y = torch.cat([torch.zeros(len(test_a)), torch.ones(len(test_b))])
    window = max(1, len(losses) // 10)
    return {"accuracy": balanced_accuracy(logits, y), "train_loss_end": float(np.mean(losses[-window:])),
            "n_train": [len(train_a), len(train_b)], "n_test": [len(test_a), len(test_b)]}
