"""Fréchet Wavelet Distance (Veeramacheneni et al.) between two sets of crops, with the pytorchfwd package.

FWD needs no pretrained network: each image is split by a 2-D Haar wavelet packet transform into 4^level
frequency bands (packets); for every packet a Gaussian is fitted to the packet coefficients over the set,
and the Fréchet distances of the two sets' Gaussians are averaged over the packets.

We call pytorchfwd's transform and distance (``pytorchfwd.freq_math``) and compute the per-packet mean and
covariance as its ``fwd.compute_packet_statistics`` does, because ``pytorchfwd.fwd`` imports torchvision
(which does not load beside the CPU build of torch) and sets torch's default dtype to float64 for the whole
process; its folder loader is not needed here, the crops are already in memory.
"""

from __future__ import annotations

import numpy as np
import torch
from pytorchfwd.freq_math import calculate_frechet_distance, forward_wavelet_packet_transform

WAVELET = "Haar"
MAX_LEVEL = 4          # pytorchfwd's default: 256 packets; a 64 px crop gives 4 x 4 x 3 = 48 values per packet


def packet_statistics(crops: np.ndarray, level: int = MAX_LEVEL, batch: int = 1024) -> tuple[np.ndarray, np.ndarray]:
    """crops (N, S, S, 3) uint8 -> (mean (P, D), covariance (P, D, D)) of the wavelet packets, in [0, 1] units."""
    packets = []
    for start in range(0, len(crops), batch):
        x = torch.from_numpy(crops[start:start + batch]).permute(0, 3, 1, 2).to(torch.float64) / 255.0
        packets.append(forward_wavelet_packet_transform(x, WAVELET, level, log_scale=False))
    p = torch.cat(packets).permute(1, 0, 2, 3, 4)                  # (P, N, C, h, w)
    p = p.reshape(p.shape[0], p.shape[1], -1)                      # (P, N, D)
    mu = p.mean(dim=1).numpy()
    sigma = torch.stack([torch.cov(p[k].T) for k in range(p.shape[0])]).numpy()
    return mu, sigma


def fwd_from_statistics(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    """FWD from two packet_statistics results: the mean over packets of the packets' Fréchet distances."""
    (mu_a, sig_a), (mu_b, sig_b) = a, b
    distances = [calculate_frechet_distance(mu_a[k], sig_a[k], mu_b[k], sig_b[k]) for k in range(len(mu_a))]
    return float(np.mean(np.real(distances)))


def fwd(a: np.ndarray, b: np.ndarray, level: int = MAX_LEVEL) -> float:
    """Fréchet Wavelet Distance between crop sets a (N, S, S, 3) and b (M, S, S, 3), both uint8."""
    if len(a) < 2 or len(b) < 2:
        raise ValueError("fwd needs at least two crops on each side")
    return fwd_from_statistics(packet_statistics(a, level), packet_statistics(b, level))
