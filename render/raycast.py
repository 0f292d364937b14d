"""Pixel-centre ray casting of a triangle mesh (trimesh + embree): the engine-independent depth oracle.

Used to check both renderers' depth and to render the engine-free test worlds; it follows the project's
camera conventions exactly (pixel-centre rays from Intrinsics.pixel_rays, OpenCV camera-to-world pose).
"""

from __future__ import annotations

import numpy as np
import trimesh

from scenegen.camera import Intrinsics


def cast_pixel_rays(mesh: trimesh.Trimesh, intr: Intrinsics, camera_to_world: np.ndarray):
    """First hit through every pixel centre.

    Returns (planar depth (H, W) float64 with +inf where the ray misses, hit points (M, 3), and the
    flat pixel index (M,) of each hit).
    """
    return cast_camera_rays(mesh, intr.pixel_rays(), camera_to_world)


def cast_camera_rays(mesh: trimesh.Trimesh, rays: np.ndarray, camera_to_world: np.ndarray):
    """First hit along camera-frame directions rays (H, W, 3) with z = 1 (e.g. the rays of a distorted lens).

    Returns (planar depth (H, W) float64, +inf where the ray misses; hit points (M, 3); flat index (M,)).
    """
    if not trimesh.ray.has_embree:
        raise RuntimeError("embreex is required for exact, fast ray casting (pip install embreex)")
    h, w = rays.shape[:2]
    pose = np.asarray(camera_to_world, dtype=np.float64)
    dirs = np.asarray(rays, dtype=np.float64).reshape(-1, 3) @ pose[:3, :3].T
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    origins = np.broadcast_to(pose[:3, 3], dirs.shape)
    locations, index_ray, _ = mesh.ray.intersects_location(origins, dirs, multiple_hits=False)
    depth = np.full(len(dirs), np.inf)
    depth[index_ray] = (locations - pose[:3, 3]) @ pose[:3, 2]     # planar z: along the optical axis
    return depth.reshape(h, w), locations, index_ray
