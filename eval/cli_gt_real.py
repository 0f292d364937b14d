"""`scenegen gt-real SEQ`: structure from motion on a real sequence -> sparse depth ground truth in place."""

from __future__ import annotations

import json

from eval.gt_real import STATS_FILE, GtRealOptions, compute_real_ground_truth
from scenegen.config import add_dataclass_arguments, resolve_config

HELP = "structure from motion -> sparse depth ground truth for a real sequence"

_HELP_TEXTS = {
    "matching": "pairs to match: sequential (neighbours) or exhaustive (all pairs)",
    "overlap": "sequential matching: how many neighbours on each side",
    "max_image_size": "run SIFT on images downscaled to this longest side (-1: as stored)",
    "min_track_length": "drop points seen in fewer frames",
    "max_reprojection_error": "drop points with a larger mean reprojection error (pixels)",
    "min_triangulation_angle": "drop points whose widest pair of viewing rays meets at a smaller angle (degrees; "
                               "0 keeps all): far points seen from short baselines have noisy depth, biased far",
    "refine_intrinsics": "let bundle adjustment refine the focal length (default: K held fixed)",
    "max_depth": "metres; farther points are left out of the ground truth (metric scale only)",
    "seed": "seeds every random choice (pycolmap, RANSAC, the robust fits); -1: unseeded, runs differ",
    "num_threads": "threads for SIFT, matching and mapping; 1 gives bit-identical runs, more (-1: all cores) "
                   "give the same frames and depth but poses that differ in the 13th digit",
    "gps_prior": "hold the cameras to their GPS positions inside bundle adjustment (frames with GPS only)",
    "gps_sigma_horizontal": "GPS east/north standard deviation, metres (prior weight; outlier gate)",
    "gps_sigma_vertical": "GPS altitude standard deviation, metres (prior weight; outlier gate)",
    "init_attempts": "models built from different initial image pairs while a model disagrees with GPS",
    "by_stretch": "reconstruct each run of consecutive frame indices on its own (a sequence of separate flight "
                  "stretches, e.g. the training folds around a test fold), all in one ENU frame",
    "level": "ground: make the sparse ground plane horizontal (camera GPS altitude is poor); gps: keep GPS up",
}


def add_arguments(parser) -> None:
    parser.add_argument("sequence", help="sequence folder (rgb/ + cameras.json, e.g. from `scenegen import-real`)")
    add_dataclass_arguments(parser, GtRealOptions, _HELP_TEXTS,
                            choices={"matching": ["sequential", "exhaustive"], "level": ["ground", "gps"]})


def _model_lines(stats: dict) -> list[str]:
    """What one reconstruction registered, how well, and how it was scaled and levelled."""
    gps = stats["gps"]
    scale = "arbitrary (no GPS in the frames)"
    if gps:
        scale = (f"metric from GPS ({gps['inlier_frames']}/{gps['frames']} frames consistent, camera-centre residual "
                 f"{gps['written_residual_horizontal_rms_m']:.1f} m horizontal, "
                 f"{gps['written_residual_vertical_rms_m']:.1f} m vertical rms"
                 f"{', held to GPS in the mapping' if stats['gps_prior'] else ''})")
    lines = [f"registered {stats['registered_frames']}/{stats['frames']} frames, {stats['points3D_kept']} points "
             f"kept of {stats['points3D']}, mean reprojection error {stats['mean_reprojection_error_px']:.2f} px, "
             f"mean track length {stats['mean_track_length']:.2f}, {stats['depth_pixels_per_frame']:.0f} depth "
             f"pixels per frame ({100 * stats['density']:.3f} % of the image); scale {scale}"]
    return lines + ([_up_line(stats["ground_plane"])] if gps else [])


def run(args) -> int:
    opts = resolve_config(GtRealOptions, args)
    stats = compute_real_ground_truth(args.sequence, opts)
    if stats.get("by_stretch"):
        print(f"registered {stats['registered_frames']}/{stats['frames']} frames in {len(stats['stretches'])} "
              f"stretches reconstructed on their own")
        for part in stats["stretches"]:
            first, last = part["frame_indices"]
            print(f"stretch {first}-{last}: " + (part["error"] if "error" in part else "\n  ".join(_model_lines(part))))
    else:
        print("\n".join(_model_lines(stats)))
    print(f"wrote depth/, mask/, cameras.json, transforms.json and {STATS_FILE} in {args.sequence}")
    if stats["unregistered"]:
        print(f"frames without ground truth (not registered): {json.dumps(stats['unregistered'])}")
    if stats["gps_rejected"]:
        print(f"frames without ground truth (registered away from their GPS): {json.dumps(stats['gps_rejected'])}")
    return 0


def _up_line(ground: dict) -> str:
    """One line on which way is up in the written world."""
    if ground.get("levelled"):
        return (f"up: the ground plane ({ground['tilt_from_gps_up_deg']:.1f} deg from GPS up, "
                f"{100 * ground['inlier_fraction']:.0f} % of {ground['points']} points on it) made horizontal")
    tilt = ground.get("tilt_from_gps_up_deg")
    tilt = f"; the ground plane is {tilt:.1f} deg from it" if tilt is not None else ""
    return f"up: GPS up ({ground['reason']}){tilt}"
