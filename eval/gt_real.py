"""Sparse ground-truth depth for a real sequence from structure from motion (pycolmap).

SIFT features, sequential or exhaustive matching, incremental mapping with the sequence's intrinsics
held fixed. Where the frames carry GPS:

- their positions (local ENU metres) go into the database as pose priors, and the mapper's global bundle
  adjustments hold the cameras to them (covariance-weighted, Cauchy beyond the 95 % radius:
  ``--gps-sigma-horizontal`` / ``--gps-sigma-vertical``), so the model is metric and in ENU while it is built;
- every model is checked against the GPS track (a robust similarity fit; a frame more than GPS_GATE sigmas
  from its GPS is inconsistent). Over flat land an initial image pair can seed a folded model (on the 42
  lewis photos with exhaustive matching, COLMAP's own choice and two of the eight pairs with most matches did,
  likely the two-fold ambiguity of a homography-dominated pair); then the model is rebuilt from the next
  initial pair (``--init-attempts``) and the most consistent one kept;
- the kept model is aligned to ENU by that robust fit, and frames still inconsistent with their GPS get
  no ground truth (listed in gt_real.json "gps" "outliers");
- then levelled (``--level ground``, the default): the robust plane of the sparse ground points near the
  cameras is made horizontal and scale, heading and position are refitted to the GPS east/north only. Camera
  GPS altitude is poor (metres to tens of metres, drifting through a flight) while parkland, meadows and
  a riding ring seen from 50-100 m are level to a degree or two; ``--level gps`` keeps GPS up instead.

Every kept 3-D point (long enough track, small enough reprojection error) is projected into each frame
that observed it, as a sparse planar depth image plus mask. Results go into the sequence folder (depth/,
mask/, poses in cameras.json, transforms.json, statistics in gt_real.json) only once everything has
succeeded. The written world is right-handed, Z up, metres, x east and y north where there is GPS.

Determinism: every random choice is seeded from ``--seed`` (pycolmap's global generator, the RANSAC of
geometric verification, initialisation, registration, triangulation and prior alignment, and the robust
fits here). With ``--num-threads 1`` (the default) two runs on the same folder give bit-identical frames,
poses, depth and statistics. With more threads (``-1``: all cores) runs register the same frames from the
same initial pair and write the same depth values, but poses and statistics differ in the 13th digit
(threads change the order of floating-point sums), so results compared across runs want 1 thread.

GPS per frame is read from the frame record of cameras.json: ``"gps": {"latitude", "longitude",
"altitude"}`` (degrees, degrees, metres) or ``"gps": [lat, lon, alt]``.

Where each part lives: the settings and their check in eval/gt_real_options.py, the pycolmap run (features,
matching, pose priors, the mapping from several initial pairs) in eval/sfm_mapping.py, the GPS priors, alignment
and levelling in eval/gps_alignment.py, ``--by-stretch`` in eval/gt_real_stretches.py; this module runs them and
turns the kept model into per-frame sparse ground truth, written atomically.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from eval.geo import apply_similarity, transform_pose
from eval.gps_alignment import gps_priors, gps_to_enu, residual_stats, sequence_gps, world_similarity
from eval.match.envelope import percentiles
from eval.gt_real_options import GtRealOptions, check_options
from eval.sfm_mapping import kept_points, run_sfm
from eval.sparse_depth import project_points, splat_sparse_depth
from render.exr import write_depth_exr
from render.images import write_png
from render.sequence import Sequence, frame_name, read_sequence, transforms_json
from scenegen.atomic import atomic_write_json
from scenegen.camera import invert_pose
from scenegen.errors import UserError

STATS_FILE = "gt_real.json"
# Real oblique drone views see far beyond the 100 m of synthetic ground truth; SfM points are kept to
# 1 km (evaluation reads this maximum from cameras.json).
DEFAULT_METRIC_MAX_DEPTH = 1000.0
HEIGHT_RADIUS_M = 40.0              # camera height above the 10th-percentile point within this radius
MIN_PAIR_DISTANCE_SIGMAS = 4.0      # GPS/SfM distance ratios over pairs at least this many sigmas apart


@dataclass
class FrameGroundTruth:
    index: int
    camera_to_world: np.ndarray
    depth: np.ndarray
    mask: np.ndarray
    n_points: int
    reprojection_error_px: float


def _cam_from_world(image) -> np.ndarray:
    """(4, 4) world-to-camera of a pycolmap image (a method in pycolmap 3.11+, a property before)."""
    cfw = image.cam_from_world
    cfw = cfw() if callable(cfw) else cfw
    M = np.eye(4)
    M[:3, :4] = cfw.matrix()
    return M


def pair_distance_ratios(a: np.ndarray, b: np.ndarray, min_distance: float) -> np.ndarray:
    """|a_i - a_j| / |b_i - b_j| over pairs whose a-distance is at least min_distance."""
    i, j = np.triu_indices(len(a), 1)
    da, db = np.linalg.norm(a[i] - a[j], axis=1), np.linalg.norm(b[i] - b[j], axis=1)
    keep = (da >= min_distance) & (db > 0)
    return da[keep] / db[keep]


def _registered_frames(recon, seq: Sequence):
    """Frame index -> world-to-camera (4, 4), and frame index -> [(xy, point3D_id)] of its triangulated keypoints."""
    by_name = {f.rgb: f for f in seq.frames}
    w2c, keypoints = {}, {}
    for image in recon.images.values():
        if not image.has_pose or image.name not in by_name:
            continue
        idx = by_name[image.name].index
        w2c[idx] = _cam_from_world(image)
        keypoints[idx] = [(p.xy, p.point3D_id) for p in image.points2D if p.has_point3D()]
    return w2c, keypoints


def _frame_ground_truth(idx: int, pose: np.ndarray, keypoints, kept: dict, intr, max_depth) -> FrameGroundTruth:
    """Sparse depth + mask of one frame from its keypoints' kept 3-D points (world), and its reprojection error."""
    obs = [(xy, kept[pid]) for xy, pid in keypoints if pid in kept]
    if obs:
        xy = np.array([o[0] for o in obs], float) - 0.5     # COLMAP corner origin -> pixel centres
        pts = np.array([o[1] for o in obs], float)
        u, v, z = project_points(pts, pose, intr)
        err = float(np.mean(np.hypot(u - xy[:, 0], v - xy[:, 1])))
    else:
        u = v = z = np.zeros(0)
        err = float("nan")
    depth, mask = splat_sparse_depth(u, v, z, intr.height, intr.width, max_depth)
    return FrameGroundTruth(idx, pose, depth, mask, int(mask.sum()), err)


def camera_geometry(frames: list[FrameGroundTruth], points: np.ndarray) -> dict:
    """Percentiles (5/50/95) of camera pitch below the horizon (degrees, from the optical axis) and of height
    above the ground (camera z minus the 10th-percentile z of the points within HEIGHT_RADIUS_M), as written."""
    pitch = [math.degrees(math.asin(float(np.clip(-f.camera_to_world[2, 2], -1.0, 1.0)))) for f in frames]
    heights = []
    for f in frames:
        c = f.camera_to_world[:3, 3]
        near = points[np.hypot(points[:, 0] - c[0], points[:, 1] - c[1]) <= HEIGHT_RADIUS_M]
        if len(near):
            heights.append(c[2] - np.percentile(near[:, 2], 10))
    return {"camera_pitch_deg_p5_p50_p95": percentiles(pitch), "camera_height_m_p5_p50_p95": percentiles(heights)}


def _written_gps_check(frames: list[FrameGroundTruth], gps: dict, info: dict, opts: GtRealOptions) -> dict:
    """Residuals of the written camera centres against GPS, and GPS / written distance ratios (3-D and east /
    north) over camera pairs at least MIN_PAIR_DISTANCE_SIGMAS horizontal sigmas apart (1 where the scale is right)."""
    enu_by, _ = gps_to_enu(gps, info["reference_lat_lon_alt"])
    use = [f for f in frames if f.index in enu_by]
    cams = np.stack([f.camera_to_world[:3, 3] for f in use])
    enu = np.stack([enu_by[f.index] for f in use])
    min_distance = MIN_PAIR_DISTANCE_SIGMAS * opts.gps_sigma_horizontal
    ratios = pair_distance_ratios(enu, cams, min_distance)
    horizontal = pair_distance_ratios(enu[:, :2], cams[:, :2], min_distance)
    return {"written_" + k: v for k, v in residual_stats(cams, enu).items()} | {
        "pair_distance_ratio_p5_p50_p95": percentiles(ratios), "pairs": len(ratios),
        "pair_horizontal_distance_ratio_p5_p50_p95": percentiles(horizontal), "horizontal_pairs": len(horizontal)}


def depth_summary(frames: list[FrameGroundTruth]) -> dict:
    """The sparse depth the frames carry: points per frame, the share of the image, median and percentiles."""
    valid = np.concatenate([f.depth[f.mask] for f in frames]) if frames else np.zeros(0)
    return {"depth_pixels_per_frame": float(np.mean([f.n_points for f in frames])) if frames else 0.0,
            "density": float(np.mean([f.mask.mean() for f in frames])) if frames else 0.0,
            "depth_median_m": float(np.median(valid)) if valid.size else None,
            "depth_p5_p50_p95": percentiles(valid)}


def ground_truth_from_model(recon, seq: Sequence, opts: GtRealOptions, reference: tuple | None = None):
    """Per registered frame (GPS-consistent where there is GPS): pose (aligned, levelled; ENU around reference,
    default the GPS of the lowest frame index), sparse depth and mask; plus statistics. (frames, stats)."""
    intr = seq.intrinsics
    w2c, keypoints = _registered_frames(recon, seq)
    centres = {idx: invert_pose(M)[:3, 3] for idx, M in w2c.items()}
    gps = sequence_gps(seq)
    kept_ids, xyz = kept_points(recon, opts)
    similarity, gps_info, ground = world_similarity(centres, gps, xyz, opts, reference)
    max_depth = None if gps_info is None else (opts.max_depth or DEFAULT_METRIC_MAX_DEPTH)  # arbitrary scale: none
    world = apply_similarity(similarity, xyz)
    kept = dict(zip(kept_ids, world))
    rejected = set(gps_info["outliers"]) if gps_info else set()
    frames = [_frame_ground_truth(idx, transform_pose(invert_pose(w2c[idx]), *similarity), keypoints[idx], kept,
                                  intr, max_depth) for idx in sorted(w2c) if idx not in rejected]
    if gps_info is not None and frames:
        gps_info.update(_written_gps_check(frames, gps, gps_info, opts))
    stats = {
        "frames": len(seq.frames), "registered_frames": len(frames), "sfm_registered_frames": len(w2c),
        "unregistered": [f.index for f in seq.frames if f.index not in w2c], "gps_rejected": sorted(rejected),
        "points3D": int(recon.num_points3D()), "points3D_kept": len(kept),
        "mean_reprojection_error_px": float(recon.compute_mean_reprojection_error()),
        "mean_track_length": float(recon.compute_mean_track_length()),
        "kept_mean_track_length": float(np.mean([recon.points3D[p].track.length() for p in kept])) if kept else 0.0,
        **depth_summary(frames),
        "projected_reprojection_error_px":
            float(np.nanmean([f.reprojection_error_px for f in frames])) if frames else None,
        "metric_scale": gps_info is not None, "gps": gps_info, "max_depth": max_depth,
        "ground_plane": ground,
        "up": None if gps_info is None else ("ground" if ground["levelled"] else "gps"),
    }
    if gps_info is not None and frames:
        stats.update(camera_geometry(frames, world))
    return frames, stats


def write_ground_truth(seq: Sequence, frames: list[FrameGroundTruth], stats: dict, staging: Path) -> None:
    """Stage depth + mask files, then move them in and rewrite cameras.json / transforms.json atomically. Frames
    without ground truth get no depth, mask or pose."""
    by_index = {f.index: f for f in frames}
    staged = []
    for f in frames:
        name = frame_name(f.index)
        for rel, writer in ((f"depth/{name}.exr", lambda p, f=f: write_depth_exr(p, f.depth)),
                            (f"mask/{name}.png", lambda p, f=f: write_png(p, np.where(f.mask, 255, 0).astype(np.uint8)))):
            (staging / rel).parent.mkdir(parents=True, exist_ok=True)
            writer(staging / rel)
            staged.append(rel)
    doc = json.loads((seq.folder / "cameras.json").read_text())
    records = []
    for rec in seq.frames:
        gt = by_index.get(rec.index)
        if gt is not None:
            rec.depth, rec.mask = f"depth/{frame_name(rec.index)}.exr", f"mask/{frame_name(rec.index)}.png"
            rec.camera_to_world = gt.camera_to_world
            rec.extra["sfm_registered"] = True
        else:       # no pose either: one from an earlier run, or one far from the frame's GPS, would mislead
            rec.depth = rec.mask = rec.camera_to_world = None
            rec.extra["sfm_registered"] = rec.index not in stats["unregistered"]
        rec.extra.pop("gps_rejected", None)
        if rec.index in stats["gps_rejected"]:
            rec.extra["gps_rejected"] = True     # registered, but not where its GPS says
        records.append(rec)
    doc["frames"] = [r.to_json() for r in records]
    doc["depth"] = {"kind": "planar_z", "units": "metres" if stats["metric_scale"] else "arbitrary (no GPS)",
                    "max_depth": stats["max_depth"], "source": "sparse structure from motion (scenegen gt-real)",
                    "invalid": "mask is 0 where no triangulated point projects"}
    for rel in staged:
        (seq.folder / rel).parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging / rel, seq.folder / rel)
    atomic_write_json(seq.folder / STATS_FILE, stats)
    atomic_write_json(seq.folder / "transforms.json", transforms_json(seq.intrinsics, records))
    atomic_write_json(seq.folder / "cameras.json", doc)


def reconstruct(seq: Sequence, workdir: Path, opts: GtRealOptions, log=print, reference: tuple | None = None):
    """Structure from motion of the frames of seq (held to their GPS around reference) in workdir, and their
    ground truth: (frames, stats), as ground_truth_from_model. Raises UserError."""
    priors, attempts = gps_priors(seq, opts, reference), []
    recon = run_sfm(seq, workdir, opts, log, priors=priors, attempts=attempts)
    frames, stats = ground_truth_from_model(recon, seq, opts, reference)
    stats["gps_prior"] = bool(priors) and opts.gps_prior
    stats["gps_prior_frames"] = len(priors or {}) if opts.gps_prior else 0
    stats["mapping_attempts"] = attempts
    return frames, stats


def compute_real_ground_truth(folder: str | Path, opts: GtRealOptions | None = None, log=print) -> dict:
    """The whole of `scenegen gt-real` on one sequence folder; returns the statistics."""
    opts = opts or GtRealOptions()
    check_options(opts)
    seq = read_sequence(folder)
    if len(seq) < 2:
        raise UserError(f"sequence {seq.folder} has {len(seq)} frame(s); structure from motion needs at least 2")
    workdir = Path(tempfile.mkdtemp(prefix=".gt-real-", dir=seq.folder))
    try:
        t0 = time.time()
        if opts.by_stretch:
            from eval.gt_real_stretches import ground_truth_by_stretch
            frames, stats = ground_truth_by_stretch(seq, workdir, opts, log)
        else:
            frames, stats = reconstruct(seq, workdir, opts, log)
        stats["seconds"] = round(time.time() - t0, 1)
        stats["options"] = asdict(opts)
        write_ground_truth(seq, frames, stats, workdir / "staging")
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    return stats

