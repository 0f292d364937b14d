"""Trivial predictions that every metric table shows beside a network (DESIGN.md "Honest evaluation").

- ``constant``: the same depth in every pixel; after median scaling it is median(gt) everywhere.
- ``ground_plane``: the depth of the best single plane, fitted to the ground truth itself. A plane
  seen by a pinhole camera has inverse depth linear in the pixel: 1/d(u, v) = a u + b v + c, so the fit
  is a (robust, iteratively trimmed) least-squares fit of three numbers. It is an oracle for the
  "flat world" assumption: on nadir views over flat land it is nearly perfect, and a network has to
  beat it to show it sees relief. Where the fitted plane is behind the camera (above the horizon) the
  prediction is max_depth.
- ``level_ground``: the depth of a level ground (a horizontal plane below the camera) seen with the camera's known
  attitude (its pose's pitch and roll; the height is what median scaling sets). It uses nothing of the ground
  truth but its median: it is what the attitude alone tells, so a model given the attitude (`train
  --attitude-input`) has to beat it to show it learnt anything beyond it. Frames without a pose have none.
"""

from __future__ import annotations

import numpy as np

from scenegen.depth_metrics import DEFAULT_MAX_DEPTH

BASELINE_NAMES = ("constant", "ground_plane", "level_ground")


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


def level_ground_depth(K: np.ndarray, camera_to_world: np.ndarray, shape: tuple[int, int],
                       max_depth: float = DEFAULT_MAX_DEPTH) -> np.ndarray:
    """(H, W) float32 planar depth of a level ground 1 m below an OpenCV camera of intrinsics K and pose
    camera_to_world (Z-up world); max_depth at and above the horizon and beyond max_depth. A pixel's ray
    K^-1 (u, v, 1) reaches the ground at planar depth 1 / -(its world direction's z)."""
    h, w = shape
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    rays = np.stack([u, v, np.ones_like(u)], -1) @ np.linalg.inv(K).T
    down = -(rays @ np.asarray(camera_to_world, dtype=np.float64)[2, :3])     # -(R ray)_z
    with np.errstate(divide="ignore"):
        depth = np.where(down > 1.0 / max_depth, 1.0 / down, max_depth)
    return np.minimum(depth, max_depth).astype(np.float32)


def baseline_prediction(name: str, gt: np.ndarray, valid: np.ndarray, max_depth: float = DEFAULT_MAX_DEPTH,
                        K: np.ndarray | None = None, camera_to_world: np.ndarray | None = None) -> np.ndarray | None:
    """The (H, W) prediction of the named trivial baseline for one ground-truth frame (level_ground: None without
    the frame's K and pose)."""
    if name == "constant":
        return constant_depth(gt.shape)
    if name == "ground_plane":
        return ground_plane_depth(gt, valid, max_depth)
    if name == "level_ground":
        if K is None or camera_to_world is None:
            return None
        return level_ground_depth(K, camera_to_world, gt.shape, max_depth)
    raise ValueError(f"unknown baseline {name!r}; choose one of {', '.join(BASELINE_NAMES)}")
