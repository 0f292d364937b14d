"""Shared helpers for the world tests: one cached world per (kind, seed), and geometry measurements."""

from __future__ import annotations

import functools

import numpy as np

from scenegen.worlds import build_world


@functools.lru_cache(maxsize=8)
def world(kind: str, seed: int = 0):
    """A world built once per test session (tests must not modify it)."""
    return build_world(kind, seed)


def face_areas(obj) -> np.ndarray:
    tri = obj.vertices[obj.faces]
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


def uv_areas(obj) -> np.ndarray:
    t = obj.corner_uvs().astype(np.float64)
    e1, e2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    return 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def ground_objects(spec):
    """The terrain pieces: rural fields and yards, urban roads, sidewalks, courtyards, park and square."""
    return [o for o in spec.objects if o.name.startswith(("field_", "ground_"))]
