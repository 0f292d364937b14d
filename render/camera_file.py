"""What a cameras.json document must hold: shapes, finite values, positive focal lengths, rigid poses, safe paths.

:func:`cameras_problems` lists every problem as a short phrase; the sequence reader refuses a document on
the first one, `scenegen check` prints them all.
"""

from __future__ import annotations

import math
from pathlib import PurePosixPath

import numpy as np

ROTATION_TOLERANCE = 1e-3  # |R^T R - I| allowed in a stored pose (float64 JSON round trips are ~1e-15)


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _matrix(value, shape: tuple[int, int], what: str) -> tuple[np.ndarray | None, str | None]:
    """value as a float array of shape, or (None, the problem)."""
    if not isinstance(value, list) or len(value) != shape[0] or not all(
            isinstance(row, list) and len(row) == shape[1] and all(_number(v) for v in row) for row in value):
        return None, f"{what} is not a {shape[0]}x{shape[1]} matrix of numbers"
    arr = np.asarray(value, dtype=np.float64)
    if not np.isfinite(arr).all():
        return None, f"{what} holds a value that is not finite (NaN or infinity)"
    return arr, None


def safe_relative_path(text) -> bool:
    """A path that stays inside the sequence folder: relative, no '..', no empty name."""
    if not isinstance(text, str) or not text or "\\" in text:
        return False
    p = PurePosixPath(text)
    return not p.is_absolute() and ".." not in p.parts


def _intrinsics_problems(doc: dict) -> list[str]:
    problems = []
    for key in ("width", "height"):
        v = doc.get(key)
        if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
            problems.append(f"{key} must be a positive whole number of pixels, got {v!r}")
    K, problem = _matrix(doc.get("K"), (3, 3), "K")
    if problem:
        problems.append(problem)
    elif not (K[0, 0] > 0 and K[1, 1] > 0):
        problems.append(f"K has a focal length that is not positive (fx {K[0, 0]}, fy {K[1, 1]})")
    elif not np.allclose(K[2], [0.0, 0.0, 1.0]):
        problems.append(f"K's last row is {K[2].tolist()}, not [0, 0, 1]")
    max_depth = (doc.get("depth") or {}).get("max_depth") if isinstance(doc.get("depth"), dict) else None
    if max_depth is not None and not (_number(max_depth) and math.isfinite(max_depth) and max_depth > 0):
        problems.append(f"depth.max_depth must be a positive number of metres or null, got {max_depth!r}")
    return problems


def _frame_problems(i: int, frame) -> list[str]:
    if not isinstance(frame, dict):
        return [f"frames[{i}] is not an object"]
    problems = []
    index = frame.get("index")
    if not (isinstance(index, int) and not isinstance(index, bool) and index >= 0):
        problems.append(f"frames[{i}].index must be a whole number of 0 or more, got {index!r}")
    for key in ("rgb", "depth", "mask"):
        if (key == "rgb" or frame.get(key) is not None) and not safe_relative_path(frame.get(key)):
            problems.append(f"frames[{i}].{key} must be a file path inside the sequence folder, got {frame.get(key)!r}")
    pose = frame.get("camera_to_world")
    if pose is not None:
        T, problem = _matrix(pose, (4, 4), f"frames[{i}].camera_to_world")
        if problem:
            problems.append(problem)
        else:
            R = T[:3, :3]
            if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0]) or np.abs(R.T @ R - np.eye(3)).max() > ROTATION_TOLERANCE \
                    or np.linalg.det(R) <= 0:
                problems.append(f"frames[{i}].camera_to_world is not a rigid camera pose (rotation and translation)")
    ts = frame.get("timestamp")
    if ts is not None and not (_number(ts) and math.isfinite(ts)):
        problems.append(f"frames[{i}].timestamp must be a finite number of seconds or null, got {ts!r}")
    segment = frame.get("segment", 0)
    if not (isinstance(segment, int) and not isinstance(segment, bool) and segment >= 0):
        problems.append(f"frames[{i}].segment must be a whole number of 0 or more, got {segment!r}")
    return problems


def cameras_problems(doc) -> list[str]:
    """Every problem of a cameras.json document (an empty list for a good one)."""
    if not isinstance(doc, dict):
        return ["the document is not a JSON object"]
    missing = [k for k in ("K", "width", "height", "frames") if k not in doc]
    if missing:
        return [f"it has no {', '.join(missing)}"]
    problems = _intrinsics_problems(doc)
    frames = doc["frames"]
    if not isinstance(frames, list):
        return problems + ["frames is not a list"]
    for i, frame in enumerate(frames):
        problems += _frame_problems(i, frame)
    if not problems:
        for key in ("index", "rgb"):
            values = [f[key] for f in frames]
            if len(set(values)) != len(values):
                problems.append(f"two frames share one {key}")
    return problems
