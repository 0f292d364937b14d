"""What a set of photos is, measured: the camera, the flight envelope (height above ground, pitch, roll, speed and
frame spacing), the depth percentiles and the brightness and colour of the images.

Input: sequence folders, real (`scenegen import-real`, with `scenegen gt-real`'s poses and sparse depth where it
ran) or synthetic (`scenegen render`: exact poses and depth). Poses and depth are used only in a metric, Z-up world:
a synthetic sequence's, or a real reconstruction scaled and levelled by GPS (gt_real.json "metric_scale"); what
cannot be measured is said in ``not_measured``, and the plan falls back to its defaults there.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from eval.gps_alignment import frame_gps
from eval.gt_real import STATS_FILE
from eval.match.envelope import (back_project, bank_deg, ground_below, motion, percentiles, pitch_deg,
                                 pitch_quantiles, pooled_percentiles, position_bins, position_histogram, roll_deg)
from render.sequence import Sequence, read_sequence
from scenegen.errors import UserError
from scenegen.spread import evenly_spread

HFOV_SPREAD_DEG = 0.5      # cameras whose fields of view differ by more are matched by a range
COLOUR_FRAMES = 24
COLOUR_WIDTH = 128


def open_target(folder: str | Path) -> Sequence:
    """A sequence folder to measure, or a UserError that says how to make one."""
    folder = Path(folder)
    if not folder.is_dir():
        raise UserError(f"{folder} does not exist; give a folder made by `scenegen import-real` (or a rendered "
                        f"sequence)")
    if not (folder / "cameras.json").is_file():
        raise UserError(f"{folder} is not an imported sequence (it has no cameras.json); import the photos first: "
                        f"`scenegen import-real {folder} --out data/real/NAME`, then "
                        f"`scenegen match-real data/real/NAME`")
    return read_sequence(folder)


def is_synthetic(seq: Sequence) -> bool:
    meta = seq.folder / "meta.json"
    try:
        return json.loads(meta.read_text()).get("kind") != "real" and seq.has_depth()
    except (OSError, ValueError):
        return False


def world_is_metric(seq: Sequence) -> bool:
    """Poses and depth in a metric, Z-up world: synthetic, or an SfM reconstruction aligned to GPS."""
    if is_synthetic(seq):
        return True
    stats = seq.folder / STATS_FILE
    try:
        return bool(json.loads(stats.read_text()).get("metric_scale"))
    except (OSError, ValueError):
        return False


def colour_statistics(seqs: list[Sequence]) -> dict:
    """Mean CIE L*, a*, b* and chroma of up to COLOUR_FRAMES frames (each shrunk to COLOUR_WIDTH wide), and the
    [5, 50, 95] percentiles of L* over all their pixels."""
    import cv2

    labs = []
    per_seq = max(1, COLOUR_FRAMES // len(seqs))
    for seq in seqs:
        for i in evenly_spread(len(seq), per_seq):
            rgb = seq.rgb(i)
            h = max(1, round(rgb.shape[0] * COLOUR_WIDTH / rgb.shape[1]))
            small = cv2.resize(rgb, (COLOUR_WIDTH, h), interpolation=cv2.INTER_AREA)
            labs.append(cv2.cvtColor(small.astype(np.float32) / 255.0, cv2.COLOR_RGB2Lab).reshape(-1, 3))
    lab = np.concatenate(labs)
    return {"L": percentiles(lab[:, 0]), "mean_L": float(lab[:, 0].mean()), "mean_a": float(lab[:, 1].mean()),
            "mean_b": float(lab[:, 2].mean()), "mean_chroma": float(np.hypot(lab[:, 1], lab[:, 2]).mean()),
            "frames": len(labs)}


def camera_block(seqs: list[Sequence]) -> dict:
    """The camera of the set (the first sequence's; the others must share its aspect)."""
    intr = seqs[0].intrinsics
    for seq in seqs[1:]:
        other = seq.intrinsics
        if abs(other.width / other.height - intr.width / intr.height) > 0.01:
            raise UserError(f"{seq.folder} is {other.width}x{other.height} but {seqs[0].folder} is "
                            f"{intr.width}x{intr.height}: match one camera at a time")
    hfovs = [q.intrinsics.hfov_deg for q in seqs]
    distortion = None
    try:
        distortion = json.loads((seqs[0].folder / "cameras.json").read_text()).get("distortion")
    except (OSError, ValueError):
        pass
    vfov = float(np.degrees(2 * np.arctan(intr.height / (2 * intr.fy))))
    block = {"width": intr.width, "height": intr.height, "focal_px": intr.fx, "hfov_deg": float(np.median(hfovs)),
             "vfov_deg": vfov, "aspect": intr.width / intr.height, "distortion": distortion}
    if max(hfovs) - min(hfovs) > HFOV_SPREAD_DEG:     # several cameras: the plan randomises over their range
        block["hfov_range_deg"] = [float(min(hfovs)), float(max(hfovs))]
    return block


def _frame_arrays(seq: Sequence, rng: np.random.Generator) -> dict:
    """Poses, times, segments, depth values and back-projected points of one metric sequence."""
    frames = [(i, f) for i, f in enumerate(seq.frames) if f.camera_to_world is not None]
    poses = np.stack([f.camera_to_world for _, f in frames]) if frames else np.zeros((0, 4, 4))
    times = [f.timestamp for _, f in frames]
    depths, points, positions = [], [], []
    K = seq.intrinsics.K
    max_depth = seq.max_depth or np.inf
    for i, f in frames:
        if f.depth is None:
            continue
        d, m = seq.depth(i), seq.mask(i)
        valid = m & np.isfinite(d) & (d > 0) & (d < max_depth)
        depths.append(d[valid])
        positions.append(position_bins(valid))
        points.append(back_project(d, valid, K, f.camera_to_world, rng=rng))
    return {"poses": poses, "times": np.array(times, float) if times and None not in times else None,
            "segments": np.array([f.segment for _, f in frames]),
            "depth": np.concatenate(depths) if depths else np.zeros(0),
            "positions": np.concatenate(positions) if positions else np.zeros(0, int),
            "points": np.concatenate(points) if points else np.zeros((0, 3))}


def _gps_motion(seq: Sequence) -> dict[str, np.ndarray] | None:
    """Frame spacing and speed from EXIF GPS positions (horizontal and vertical, local ENU metres)."""
    from eval.geo import geodetic_to_enu

    fixes = [(f, g) for f in seq.frames if (g := frame_gps(f)) is not None]
    if len(fixes) < 2:
        return None
    lat, lon, alt = (np.array([g[k] for _, g in fixes]) for k in range(3))
    enu = geodetic_to_enu(lat, lon, alt)
    times = [f.timestamp for f, _ in fixes]
    return motion(enu, np.array(times, float) if None not in times else None, np.array([f.segment for f, _ in fixes]))


def measure_target(folders: list[str | Path], log=print) -> dict:
    """The "target" block of match.json for the sequences in folders (pooled)."""
    seqs = [open_target(f) for f in folders]
    out = {"sources": [str(q.folder) for q in seqs], "frames": sum(len(q) for q in seqs),
           "kind": "synthetic" if all(is_synthetic(q) for q in seqs) else "real", **camera_block(seqs),
           "colour": colour_statistics(seqs), "not_measured": []}
    metric = [q for q in seqs if world_is_metric(q) and any(f.camera_to_world is not None for f in q.frames)]
    rng = np.random.default_rng(0)
    if metric:
        arrays = [_frame_arrays(q, rng) for q in metric]
        poses = np.concatenate([a["poses"] for a in arrays])
        points = [a["points"] for a in arrays]
        heights = np.concatenate([a["poses"][:, 2, 3] - ground_below(a["poses"][:, :3, 3], p)
                                  for a, p in zip(arrays, points)])
        depth = np.concatenate([a["depth"] for a in arrays])
        out["gt_position_histogram"] = position_histogram(np.concatenate([a["positions"] for a in arrays]))
        if len(arrays) > 1:     # several targets: the plan's ranges must cover each one's 5th-95th percentiles
            each = [(percentiles(pitch_deg(a["poses"])), percentiles(a["poses"][:, 2, 3] - ground_below(
                a["poses"][:, :3, 3], a["points"]))) for a in arrays]
            out["envelope_union"] = {
                "pitch_deg": [min(p[0] for p, _ in each), max(p[2] for p, _ in each)],
                "height_m": [min(h[0] for _, h in each), max(h[2] for _, h in each)]}
        out.update(pitch_deg=percentiles(pitch_deg(poses)), pitch_quantiles_deg=pitch_quantiles(poses),
                   roll_deg=percentiles(roll_deg(poses)),
                   bank_deg=percentiles(bank_deg(poses)),
                   height_m=percentiles(heights), depth_m=percentiles(depth),
                   depth_p99_m=float(np.percentile(depth, 99)) if depth.size else None,
                   depth_max_m=max(float(q.max_depth or 0) for q in metric) or None,
                   posed_frames=int(len(poses)), depth_pixels=int(depth.size))
        out.update(pooled_percentiles([motion(a["poses"][:, :3, 3], a["times"], a["segments"]) for a in arrays]))
        if len(metric) < len(seqs):
            out["not_measured"].append(f"{len(seqs) - len(metric)} of the sequences have no metric, Z-up poses: only "
                                       f"the others' envelopes are measured")
    else:
        out.update(pitch_deg=None, pitch_quantiles_deg=None, roll_deg=None, bank_deg=None, height_m=None, depth_m=None,
                   depth_max_m=None)
        out["not_measured"].append(
            "height above ground, pitch, roll and depth: no metric, Z-up poses (run `scenegen gt-real` on photos "
            "with GPS, or give --sfm); the plan keeps its default envelopes for them")
        moves = [m for q in seqs if (m := _gps_motion(q))]
        if moves:
            out.update(pooled_percentiles(moves), motion_from="EXIF GPS")
        else:
            out["not_measured"].append("speed and frame spacing: no poses and no GPS")
    for line in out["not_measured"]:
        log(f"match-real: not measured: {line}")
    return out

