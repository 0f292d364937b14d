"""Smooth camera paths: polylines to arc-length splines, speed profiles, headings, camera rotations, jitter.

Angles: yaw is the heading clockwise from north (+Y) towards east (+X); pitch is the angle of the
optical axis below the horizon (90 = nadir); roll turns the image about the optical axis.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d

from scenegen import same_bits


def resample_polyline(points: np.ndarray, step_m: float) -> np.ndarray:
    """Points every step_m metres along a polyline. (K, D) -> (M, D)."""
    points = np.asarray(points, dtype=np.float64)
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-9])
    points, s = points[keep], np.concatenate([[0.0], np.cumsum(seg[seg > 1e-9])])
    n = max(int(np.ceil(s[-1] / step_m)) + 1, 2)
    target = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(target, s, points[:, d]) for d in range(points.shape[1])], axis=1)


class ArcLengthSpline:
    """A C2 curve through a dense polyline, evaluated by distance travelled along it (metres)."""

    def __init__(self, points: np.ndarray):
        points = np.asarray(points, dtype=np.float64)
        seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
        keep = np.concatenate([[True], seg > 1e-9])
        points = points[keep]
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
        self.length = float(s[-1])
        self._spline = CubicSpline(s, points, axis=0)

    def __call__(self, s: np.ndarray) -> np.ndarray:
        return self._spline(np.clip(s, 0.0, self.length))

    def tangent(self, s: np.ndarray) -> np.ndarray:
        d = self._spline(np.clip(s, 0.0, self.length), 1)
        return d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-12)


def smooth_corners(points_xy: np.ndarray, radius_m: float, step_m: float = 0.5) -> np.ndarray:
    """Round the corners of a polyline with a Gaussian of about radius_m (ends kept in place)."""
    dense = resample_polyline(points_xy, step_m)
    sigma = max(radius_m / step_m, 1e-3)
    return gaussian_filter1d(dense, sigma, axis=0, mode="nearest")


def smooth_profile(rng: np.random.Generator, duration_s: float, lo: float, hi: float,
                   period_s: tuple[float, float] = (4.0, 12.0), n_terms: int = 3):
    """A smooth random function of time with values in [lo, hi]: a sum of a few sinusoids, rescaled."""
    periods = rng.uniform(*period_s, size=n_terms)
    phases = rng.uniform(0, 2 * np.pi, size=n_terms)
    weights = rng.uniform(0.5, 1.0, size=n_terms)
    centre = rng.uniform(lo, hi)

    def profile(t):
        t = np.asarray(t, dtype=np.float64)
        wave = sum(w * np.sin(2 * np.pi * t / p + ph) for w, p, ph in zip(weights, periods, phases))
        wave = wave / weights.sum()                       # in [-1, 1]
        half = min(centre - lo, hi - centre)
        return centre + half * wave

    return profile


def distance_travelled(speed_fn, times: np.ndarray, dt: float = 0.01) -> np.ndarray:
    """Integral of speed over time from 0 to each of times (trapezoid on a fine grid)."""
    t_end = float(np.max(times)) if len(times) else 0.0
    grid = np.arange(0.0, t_end + 2 * dt, dt)
    v = speed_fn(grid)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)])
    return np.interp(times, grid, s)


def jitter(rng: np.random.Generator, amplitude: float, n_axes: int = 3):
    """Smooth small gimbal jitter: per axis a sum of sinusoids between 0.3 and 2 Hz, |value| <= amplitude."""
    freqs = rng.uniform(0.3, 2.0, size=(n_axes, 3))
    phases = rng.uniform(0, 2 * np.pi, size=(n_axes, 3))

    def fn(t):
        t = np.asarray(t, dtype=np.float64)[..., None, None]
        return amplitude * np.sin(2 * np.pi * freqs * t + phases).mean(axis=-1)   # (..., n_axes)

    return fn


def yaw_of(direction_xy: np.ndarray) -> np.ndarray:
    """Heading (radians, clockwise from +Y) of horizontal directions (..., 2)."""
    return same_bits.arctan2(direction_xy[..., 0], direction_xy[..., 1])


def unwrap_smooth(angles: np.ndarray, sigma: float) -> np.ndarray:
    """Unwrap a sequence of angles and low-pass it (sigma in samples)."""
    return gaussian_filter1d(np.unwrap(angles), sigma, mode="nearest") if sigma > 0 else np.unwrap(angles)


def camera_rotation(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """World-from-camera rotations (OpenCV camera axes) for arrays of angles in radians -> (N, 3, 3)."""
    yaw, pitch, roll = (np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in (yaw, pitch, roll))
    forward = np.stack([np.cos(pitch) * np.sin(yaw), np.cos(pitch) * np.cos(yaw), -np.sin(pitch)], axis=-1)
    right = np.stack([np.cos(yaw), -np.sin(yaw), np.zeros_like(yaw)], axis=-1)
    down = np.cross(forward, right)
    c, s = np.cos(roll)[:, None], np.sin(roll)[:, None]
    x = c * right + s * down
    y = -s * right + c * down
    return np.stack([x, y, forward], axis=-1)


def poses_from(positions: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """(N, 3) + (N, 3, 3) -> (N, 4, 4) camera-to-world."""
    poses = np.tile(np.eye(4), (len(positions), 1, 1))
    poses[:, :3, :3] = rotations
    poses[:, :3, 3] = positions
    return poses


def look_angles(positions: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Yaw and pitch (radians) of the rays from positions to targets, both (N, 3)."""
    d = np.asarray(targets, dtype=np.float64) - np.asarray(positions, dtype=np.float64)
    horizontal = np.linalg.norm(d[:, :2], axis=1)
    return yaw_of(d[:, :2]), np.arctan2(-d[:, 2], horizontal)
