"""The flight envelope as numbers, from poses and depth: pitch and roll of each camera, its height above the ground
beneath it, speed and frame spacing, depth percentiles. Plain numpy on arrays, shared by the measurement of a real
set (eval/match/target.py) and of a plan's own flights (eval/match/synthetic.py).

Conventions: poses camera-to-world with OpenCV camera axes in a Z-up metric world; pitch is the angle of the
optical axis below the horizon (90 = straight down), roll the angle of the image's x axis above the horizon, bank
the turn of the image about the optical axis that raises its right edge (roll = bank x cos(pitch) for small angles;
bank is what a flight's roll_deg setting draws; it is undefined (NaN) within NADIR_DEG of straight down).
"""

from __future__ import annotations

import numpy as np

PERCENTILES = (5, 50, 95)
# Bank is measured only where the optical axis is at least this far from straight down. Near nadir, the heading of
# the optical axis (the reference of the bank) is the direction of a small tilt, so a nadir survey photo's "bank" is
# anything from -180 to 180 deg (caliterra, 79-88 deg below the horizon: 5th-95th percentile -159 to 154 deg) and
# says nothing about the ground's ramp across the image, which is what a flight's bank changes.
NADIR_DEG = 30.0


# The pitch at these percentiles, recorded in match.json: a [flight] table that lists them draws each flight's pitch
# between them (scenegen/trajectories/config.py) and flies the target's spread, not only its range (lewis: 36 of 42
# photos at 23-39 deg, 5 far outside).
PITCH_QUANTILES = (5.0, 27.5, 50.0, 72.5, 95.0)


def pitch_quantiles(poses: np.ndarray) -> list[float] | None:
    """The pitch of the poses (N, 4, 4) at PITCH_QUANTILES, or None without poses."""
    if len(poses) == 0:
        return None
    return [float(v) for v in np.percentile(pitch_deg(poses), PITCH_QUANTILES)]


def percentiles(values) -> list[float] | None:
    """[5th, 50th, 95th] percentile of the finite values, or None when there are none."""
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    return [float(x) for x in np.percentile(v, PERCENTILES)] if v.size else None


POSITION_BINS = (8, 8)     # rows x columns of the image-position histogram of ground-truth pixels


def position_bins(valid: np.ndarray, bins: tuple[int, int] = POSITION_BINS) -> np.ndarray:
    """(H, W) bool -> (M,) flat bin index (row-major over bins) of each valid pixel's position in the image."""
    v, u = np.nonzero(valid)
    h, w = valid.shape
    return (v * bins[0] // h) * bins[1] + (u * bins[1] // w)


def position_histogram(bin_ids: np.ndarray, bins: tuple[int, int] = POSITION_BINS) -> list[float]:
    """Share of the pixels in each image-position bin (row-major), summing to 1."""
    counts = np.bincount(bin_ids, minlength=bins[0] * bins[1]).astype(np.float64)
    return (counts / max(counts.sum(), 1.0)).tolist()


def percentiles_at_positions(values: np.ndarray, bin_ids: np.ndarray, histogram) -> list[float] | None:
    """[5, 50, 95] percentiles of values re-weighted so that each image-position bin carries the share `histogram`
    gives it: the depth a dense depth map would show at the pixels where a sparse ground truth has its points
    (structure from motion triangulates far, textured ground far more often than the near rows)."""
    hist = np.asarray(histogram, dtype=np.float64)
    counts = np.bincount(bin_ids, minlength=hist.size).astype(np.float64)
    weights = np.where(counts[bin_ids] > 0, hist[bin_ids] / np.maximum(counts[bin_ids], 1.0), 0.0)
    if values.size == 0 or weights.sum() <= 0:
        return None
    order = np.argsort(values)
    cdf = np.cumsum(weights[order]) / weights.sum()
    return [float(values[order][min(np.searchsorted(cdf, q / 100.0), values.size - 1)]) for q in PERCENTILES]


def pitch_deg(poses: np.ndarray) -> np.ndarray:
    """(N, 4, 4) camera-to-world -> (N,) degrees of the optical axis below the horizon."""
    forward = np.asarray(poses)[:, :3, 2]
    return np.degrees(np.arcsin(np.clip(-forward[:, 2], -1.0, 1.0)))


def roll_deg(poses: np.ndarray) -> np.ndarray:
    """(N, 4, 4) camera-to-world -> (N,) degrees by which the image's x axis (right) rises above the horizon."""
    right = np.asarray(poses)[:, :3, 0]
    return np.degrees(np.arcsin(np.clip(right[:, 2], -1.0, 1.0)))


def bank_deg(poses: np.ndarray) -> np.ndarray:
    """(N, 4, 4) camera-to-world -> (N,) degrees the image is turned about the optical axis (+: right edge up)
    from a level camera at the same heading and pitch; NaN for a camera within NADIR_DEG of straight down, where
    heading and bank become one turn."""
    rot = np.asarray(poses)[:, :3, :3]
    bank = np.degrees(np.arctan2(rot[:, 2, 0], -rot[:, 2, 1]))
    return np.where(pitch_deg(poses) < 90.0 - NADIR_DEG, bank, np.nan)


def ground_below(centres: np.ndarray, points: np.ndarray, radii=(20.0, 40.0, 80.0, 160.0, 320.0),
                 min_points: int = 20, quantile: float = 0.1) -> np.ndarray:
    """(N, 3) camera centres, (M, 3) surface points -> (N,) height of the ground beneath each camera: a low
    quantile (trees and roofs stand above the ground) of the points within the smallest horizontal radius that
    holds min_points of them; NaN where even the largest holds too few."""
    from scipy.spatial import cKDTree

    out = np.full(len(centres), np.nan)
    if len(points) < min_points:
        return out
    tree = cKDTree(points[:, :2])
    for i, c in enumerate(centres):
        for r in radii:
            near = tree.query_ball_point(c[:2], r)
            if len(near) >= min_points:
                out[i] = float(np.quantile(points[near, 2], quantile))
                break
    return out


def motion(centres: np.ndarray, times: np.ndarray | None, segments: np.ndarray) -> dict[str, np.ndarray]:
    """Frame spacing (m), interval (s) and speed (m/s) of every pair of consecutive frames of one segment (no cut
    between them), as arrays."""
    same = segments[1:] == segments[:-1]
    step = np.linalg.norm(np.diff(centres, axis=0), axis=1)[same]
    out = {"frame_spacing_m": step}
    if times is not None:
        dt = np.diff(times)[same]
        ok = dt > 0
        out["frame_interval_s"], out["speed_mps"] = dt[ok], step[ok] / dt[ok]
    return out


def pooled_percentiles(blocks: list[dict[str, np.ndarray]]) -> dict[str, list[float] | None]:
    """{key: [5, 50, 95] percentiles} over the arrays of every block that has the key."""
    keys = sorted({k for b in blocks for k in b})
    return {k: percentiles(np.concatenate([b[k] for b in blocks if k in b])) for k in keys}


def back_project(depth: np.ndarray, valid: np.ndarray, K: np.ndarray, pose: np.ndarray,
                 max_points: int = 4000, rng: np.random.Generator | None = None) -> np.ndarray:
    """World points (M, 3) of up to max_points valid pixels of a planar-depth image (pixel-centre origin)."""
    v, u = np.nonzero(valid)
    if u.size > max_points:
        keep = (rng or np.random.default_rng(0)).choice(u.size, max_points, replace=False)
        u, v = u[keep], v[keep]
    z = depth[v, u].astype(np.float64)
    cam = np.stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z], axis=1)
    return cam @ pose[:3, :3].T + pose[:3, 3]
