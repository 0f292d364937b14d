"""Triplet sampling: runs of frames without cuts (segment change, jump in frame number, capture time or pose),
(left, reference, right) triplets inside runs, and the automatic frame offset."""

from __future__ import annotations

import numpy as np

from render.sequence import FrameRecord

TIME_JUMP_FACTOR = 1.5   # an interval this many times the median interval is a cut
POSE_JUMP_FACTOR = 4.0   # a camera step this many times the median step is a cut


def _jumps(values: np.ndarray, factor: float) -> np.ndarray:
    """Bool (N-1,): consecutive differences far above their median (non-positive differences are jumps too)."""
    steps = np.diff(values)
    if len(steps) == 0:
        return np.zeros(0, dtype=bool)
    median = np.median(steps)
    return (steps <= 0) | (steps > factor * median) if median > 0 else steps < 0


def cut_after(frames: list[FrameRecord]) -> np.ndarray:
    """Bool (N-1,): True where a cut lies between frame position i and i+1."""
    n = len(frames)
    if n < 2:
        return np.zeros(0, dtype=bool)
    cuts = np.array([a.segment != b.segment for a, b in zip(frames, frames[1:])])
    cuts |= np.diff([f.index for f in frames]) != 1
    if all(f.timestamp is not None for f in frames):
        cuts |= _jumps(np.array([f.timestamp for f in frames], dtype=np.float64), TIME_JUMP_FACTOR)
    if all(f.camera_to_world is not None for f in frames):
        positions = np.stack([f.camera_to_world[:3, 3] for f in frames])
        steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
        median = np.median(steps)
        if median > 1e-9:
            cuts |= steps > POSE_JUMP_FACTOR * median
    return cuts


def runs(frames: list[FrameRecord], limit: tuple[int, int] | None = None) -> list[list[int]]:
    """Positions grouped into runs without cuts; limit=(start, stop) keeps positions in [start, stop) only
    (the boundary of the limit is a cut too)."""
    start, stop = limit or (0, len(frames))
    cuts = cut_after(frames)
    out: list[list[int]] = []
    for pos in range(start, stop):
        if not out or (pos > start and cuts[pos - 1]):
            out.append([])
        out[-1].append(pos)
    return out


REFERENCES = ("centred", "all")


def triplets_in_runs(run_list: list[list[int]], offset: int, references: str = "centred") -> list[tuple[int, int, int]]:
    """(left, reference, right) positions, offset apart, each triplet inside one run.

    references "centred": only positions with a neighbour `offset` away on both sides are references (Monodepth2's
    triplets; the first and last `offset` frames of every run are only ever matching images). "all": every position
    with a neighbour on at least one side is a reference; at a run's end the missing neighbour is the present one
    (left == right), so the photometric term sees one matching image instead of two. Short flights lose most of
    their frames as references the first way (12 frames at offset 5: 2 of 12) and none the second."""
    if references not in REFERENCES:
        raise ValueError(f"references {references!r} is not one of {REFERENCES}")
    if references == "centred":
        return [(run[i - offset], run[i], run[i + offset]) for run in run_list for i in range(offset, len(run) - offset)]
    out = []
    for run in run_list:
        for i in range(len(run)):
            left = run[i - offset] if i >= offset else None
            right = run[i + offset] if i + offset < len(run) else None
            if left is not None or right is not None:
                out.append((left if left is not None else right, run[i], right if right is not None else left))
    return out


def median_parallax_px(poses: np.ndarray, fx: float, median_depth: float, offset: int) -> float:
    """Median image motion (pixels) that the camera translation over `offset` frames causes at the median depth."""
    baselines = np.linalg.norm(poses[offset:, :3, 3] - poses[:-offset, :3, 3], axis=1)
    return float(np.median(baselines) * fx / median_depth) if len(baselines) else 0.0


def choose_frame_offset(poses: np.ndarray | None, fx: float, width: int, median_depth: float | None,
                        target_flow: float = 0.03, max_offset: int = 10) -> int:
    """The smallest offset whose median parallax reaches target_flow x width (the paper's "enough parallax but
    still matchable"; 3 % of the width is what KITTI's 10 Hz frames give Monodepth2). Without poses or depth: 1."""
    if poses is None or median_depth is None or not np.isfinite(median_depth) or len(poses) < 3:
        return 1
    target = target_flow * width
    for k in range(1, min(max_offset, (len(poses) - 1) // 2) + 1):
        if median_parallax_px(poses, fx, median_depth, k) >= target:
            return k
    return max(1, min(max_offset, (len(poses) - 1) // 2))
