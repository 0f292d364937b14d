"""Trivial predictions that every metric table shows beside a network (DESIGN.md "Honest evaluation").

- ``constant``: the same depth in every pixel; after median scaling it is median(gt) everywhere.
- ``ground_plane``: the depth of the best single plane, fitted to the ground truth itself. A plane
  seen by a pinhole camera has inverse depth linear in the pixel: 1/d(u, v) = a u + b v + c, so the fit
  is a (robust, iteratively trimmed) least-squares fit of three numbers. It is an oracle for the
  "flat world" assumption: on nadir views over flat land it is nearly perfect, and a network has to
  beat it to show it sees relief. Where the fitted plane is behind the camera (above the horizon) the
  prediction is max_depth.
"""

from __future__ import annotations

import numpy as np

from scenegen.depth_metrics import DEFAULT_MAX_DEPTH

BASELINE_NAMES = ("constant", "ground_plane")


def constant_depth(shape: tuple[int, int], value: float = 1.0) -> np.ndarray:
    """(H, W) float32 filled with value."""
    return np.full(shape, value, dtype=np.float32)


def fit_inverse_depth_plane(gt: np.ndarray, valid: np.ndarray, iterations: int = 3,
                            keep: float = 0.8) -> np.ndarray:
    """(a, b, c) with 1/d ~ a u + b v + c over the valid pixels; each round drops the worst (1 - keep)."""
    v, u = np.nonzero(valid)
    if u.size < 3:
        raise ValueError("a plane needs at least 3 valid ground-truth pixels")
    inv = 1.0 / gt[v, u].astype(np.float64)
    A = np.stack([u, v, np.ones_like(u)], axis=1).astype(np.float64)
    use = np.ones(u.size, dtype=bool)
    coef = np.zeros(3)
    for _ in range(iterations):
        coef, *_ = np.linalg.lstsq(A[use], inv[use], rcond=None)
        residual = np.abs(A @ coef - inv)
        if use.sum() <= 10:
            break
        use = residual <= np.quantile(residual, keep)
    return coef


def ground_plane_depth(gt: np.ndarray, valid: np.ndarray, max_depth: float = DEFAULT_MAX_DEPTH) -> np.ndarray:
    """(H, W) float32 depth of the plane fitted to the valid ground truth; max_depth where it is not ahead."""
    a, b, c = fit_inverse_depth_plane(gt, valid)
    h, w = gt.shape
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    inv = a * u + b * v + c
    depth = np.where(inv > 1.0 / max_depth, 1.0 / np.maximum(inv, 1e-12), max_depth)
    return depth.astype(np.float32)


def baseline_prediction(name: str, gt: np.ndarray, valid: np.ndarray,
                        max_depth: float = DEFAULT_MAX_DEPTH) -> np.ndarray:
    """The (H, W) prediction of the named trivial baseline for one ground-truth frame."""
    if name == "constant":
        return constant_depth(gt.shape)
    if name == "ground_plane":
        return ground_plane_depth(gt, valid, max_depth)
    raise ValueError(f"unknown baseline {name!r}; choose one of {', '.join(BASELINE_NAMES)}")
