"""The report's data section: per set (a sequence, or a dataset split as one set) its kind, frames, image
statistics and depth distribution, plus the raw arrays the figures need."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from eval.evaluate import load_ground_truth, sequence_max_depth
from eval.image_stats import summarise_frames
from eval.plan import plan_references, split_reference
from scenegen.depth_metrics import valid_pixels
from scenegen.spread import evenly_spread

if TYPE_CHECKING:
    from eval.report_run import PlanRunner

def data_section(runner: PlanRunner) -> tuple[dict, dict]:
    """Per set (a sequence, or a dataset split as one set): kind, frames, image statistics, depth distribution;
    plus raw arrays for figures."""
    section, arrays = {}, {}
    for ref in plan_references(runner.plan):
        name, split = split_reference(ref)
        if split == "all":              # a whole folded sequence: the set itself is listed under its own name
            continue
        if name in runner.datasets and split is None:
            ref, split = f"{name}:train", "train"
        seqs = runner.frames_of(ref) if split else [runner.sequence(runner.paths[name])]
        per_set = max(1, 12 // len(seqs))    # about 12 frames for the statistics, spread over the worlds
        frames = [seq.rgb(i) for seq in seqs for i in evenly_spread(len(seq), per_set)][:24]
        stats = summarise_frames(frames)
        depths, per_frame, gt_frames = [], [], 0
        for seq in seqs:
            gt_positions = [i for i, f in enumerate(seq.frames) if f.depth is not None]
            gt_frames += len(gt_positions)
            for pos in gt_positions[:: max(1, len(gt_positions) * len(seqs) // 12)]:
                d, m = load_ground_truth(seq, pos)
                v = valid_pixels(d, m, sequence_max_depth(seq))
                depths.append(d[v])
                per_frame.append(int(v.sum()))
        depth = np.concatenate(depths) if depths else np.zeros(0)
        kind = "synthetic" if name in runner.datasets else runner.plan.sequences[name].kind
        section[ref] = {
            "kind": kind, "frames": sum(len(q) for q in seqs), "gt_frames": gt_frames, "worlds": len(seqs),
            "resolution": f"{seqs[0].intrinsics.width}x{seqs[0].intrinsics.height}", "path": str(seqs[0].folder),
            "mean_luminance": stats["mean_luminance"], "contrast": stats["contrast"],
            "mean_gradient": stats["mean_gradient"],
            "depth_median_m": float(np.median(depth)) if depth.size else None,
            "depth_p05_m": float(np.percentile(depth, 5)) if depth.size else None,
            "depth_p95_m": float(np.percentile(depth, 95)) if depth.size else None,
            "gt_pixels_per_frame": float(np.mean(per_frame)) if per_frame else None,
        }
        arrays[ref] = {"stats": stats, "samples": frames[:3], "depth": depth}
    return section, arrays
