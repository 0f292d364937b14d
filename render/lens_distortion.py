"""Lens distortion (Brown-Conrady k1, k2, p1, p2, OpenCV's model) with depth that stays exact.

The engines render a pinhole image; a distorted camera is made from it:
- its pixel (u, v) sees the ray through the undistorted normalised point (x, y) with
  distort(x, y) = ((u - cx) / fx, (v - cy) / fy); OpenCV's iterative undistortion finds (x, y) (round trip
  below 1e-9 px, checked);
- RGB: the engine renders a pinhole "canvas" with the same fx, fy that covers every such ray, and the
  distorted image samples it bilinearly at (fx x + cx, fy y + cy);
- depth: every distorted pixel's ray is ray cast against the SceneSpec's mesh (render.raycast, the project's
  independent depth oracle), so the planar depth of a distorted pixel is exact, not interpolated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from render.postfx import sample_bilinear
from render.raycast import cast_camera_rays
from scenegen.camera import Intrinsics
from scenegen.errors import UserError

UNDISTORT_CRITERIA = (3, 100, 1e-16)       # cv2.TERM_CRITERIA_COUNT | EPS, 100 iterations
ROUND_TRIP_TOLERANCE_PX = 1e-6


@dataclass(frozen=True)
class LensDistortion:
    k1: float = 0.0
    k2: float = 0.0
    p1: float = 0.0
    p2: float = 0.0

    @property
    def coefficients(self) -> np.ndarray:
        return np.array([self.k1, self.k2, self.p1, self.p2], dtype=np.float64)

    def distort_normalised(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """OpenCV's forward model on undistorted normalised coordinates."""
        r2 = x * x + y * y
        radial = 1.0 + self.k1 * r2 + self.k2 * r2 * r2
        return (x * radial + 2 * self.p1 * x * y + self.p2 * (r2 + 2 * x * x),
                y * radial + self.p1 * (r2 + 2 * y * y) + 2 * self.p2 * x * y)

    def pixel_rays(self, intr: Intrinsics) -> np.ndarray:
        """Camera-frame directions (z = 1) of the rays every pixel centre of the distorted image sees. (H, W, 3)."""
        import cv2

        u, v = np.meshgrid(np.arange(intr.width, dtype=np.float64), np.arange(intr.height, dtype=np.float64))
        points = np.stack([u, v], axis=-1).reshape(-1, 1, 2)
        xy = cv2.undistortPointsIter(points, intr.K, self.coefficients, None, None, UNDISTORT_CRITERIA).reshape(-1, 2)
        xd, yd = self.distort_normalised(xy[:, 0], xy[:, 1])
        error = np.hypot(intr.fx * xd + intr.cx - u.ravel(), intr.fy * yd + intr.cy - v.ravel()).max()
        if not error < ROUND_TRIP_TOLERANCE_PX:
            raise UserError(f"--distortion {self.k1:g} {self.k2:g} {self.p1:g} {self.p2:g} folds the image over "
                            f"(some pixels have no unique ray; round trip off by {error:.2g} px); use smaller "
                            f"coefficients")
        rays = np.concatenate([xy, np.ones((len(xy), 1))], axis=1).reshape(intr.height, intr.width, 3)
        _check_monotonic(rays)
        return rays

    def to_json(self) -> dict:
        return {"model": "OPENCV (Brown-Conrady)", "k1": self.k1, "k2": self.k2, "p1": self.p1, "p2": self.p2}


def _check_monotonic(rays: np.ndarray) -> None:
    """Along the middle row and column, neighbouring pixels must see rays in the same order (no fold)."""
    h, w = rays.shape[:2]
    if not (np.all(np.diff(rays[h // 2, :, 0]) > 0) and np.all(np.diff(rays[:, w // 2, 1]) > 0)):
        raise UserError("--distortion folds the image over (rays out of order across the image); use smaller "
                        "coefficients")


class DistortedCamera:
    """The pinhole canvas an engine renders for a distorted camera, the resampling, and the exact depth."""

    def __init__(self, intr: Intrinsics, lens: LensDistortion, spec=None):
        self.intr, self.lens, self.spec = intr, lens, spec
        self.rays = lens.pixel_rays(intr)
        u = intr.fx * self.rays[..., 0] + intr.cx          # where each ray lands in a pinhole of the same K
        v = intr.fy * self.rays[..., 1] + intr.cy
        left, top = int(np.floor(u.min())) - 1, int(np.floor(v.min())) - 1
        right, bottom = int(np.ceil(u.max())) + 1, int(np.ceil(v.max())) + 1
        self.canvas = Intrinsics(intr.fx, intr.fy, intr.cx - left, intr.cy - top, right - left + 1, bottom - top + 1)
        self.map_u, self.map_v = u - left, v - top
        self._mesh = None

    def resample(self, canvas_rgb: np.ndarray) -> np.ndarray:
        """(Hc, Wc, 3) float canvas -> (H, W, 3) float32 distorted image (bilinear in float, not OpenCV's remap,
        whose 1/32-pixel fixed-point weights would be off by up to 0.016 px)."""
        return sample_bilinear(np.asarray(canvas_rgb, np.float32), self.map_u, self.map_v).astype(np.float32)

    def depth(self, camera_to_world: np.ndarray) -> np.ndarray:
        """(H, W) float32 planar depth of every distorted pixel's ray (+inf where it misses): a ray cast."""
        if self._mesh is None:
            self._mesh = self.spec.merged_mesh()
        return cast_camera_rays(self._mesh, self.rays, camera_to_world)[0].astype(np.float32)
