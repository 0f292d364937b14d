"""Score any depth source (a network, SGBM, a trivial baseline) on sequence folders, frame by frame.

A *depth source* is a function ``(sequence, position) -> (depth (h, w) float32, valid (h, w) bool | None)``.
Every scored frame is also scored with the trivial baselines (eval.baselines) on the same pixels, so
each table row has its reference rows beside it. The result has the shape of metrics.json:
``{"aggregate": {seq: {...}}, "aggregate_raw": {seq: {...}}, "baselines": {seq: {name: {...}}},
"per_image": [...]}``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from eval.baselines import BASELINE_NAMES, baseline_prediction
from render.sequence import Sequence
from scenegen.depth_metrics import DEFAULT_MAX_DEPTH, aggregate, image_metrics, valid_pixels
from scenegen.errors import UserError
from scenegen.spread import evenly_spread

# The fewest scored pixels that make a frame count, for the model and the trivial rows alike: a fitted plane (the
# ground_plane baseline) needs three, and a frame with fewer says nothing about the shape of a depth map. Sparse
# real ground truth capped at the paper's 100 m leaves some lewis photos with one or two points.
MIN_SCORED_PIXELS = 3

DepthSource = Callable[[Sequence, int], tuple[np.ndarray, np.ndarray | None]]


@dataclass
class EvalSettings:
    median_scaling: bool = True
    also_raw: bool = False          # also score without median scaling (metric-scale sources)
    max_frames: int = 0             # 0: every frame with ground truth; else this many, evenly spread
    baselines: bool = True
    max_depth: float = 0.0          # > 0: score only ground truth nearer than this (and the sequence's own maximum)


def sequence_max_depth(seq: Sequence) -> float:
    """The ground truth's maximum depth: the sequence's own (real SfM: 1 km), else the paper's 100 m."""
    return float(seq.max_depth) if seq.max_depth else DEFAULT_MAX_DEPTH


def ground_truth_is_metric(seq: Sequence) -> bool:
    """True when the sequence's depth is in metres (render.sequence.Sequence.depth_is_metric)."""
    return seq.depth_is_metric()


def frames_with_ground_truth(seq: Sequence, max_frames: int = 0) -> list[int]:
    """Positions of frames that have a depth file; evenly thinned to max_frames when > 0."""
    positions = [i for i, f in enumerate(seq.frames) if f.depth is not None]
    if not positions:
        raise UserError(f"sequence {seq.folder} has no ground-truth depth; for a real sequence run "
                        f"`scenegen gt-real {seq.folder}` first")
    if max_frames > 0:
        positions = [positions[k] for k in evenly_spread(len(positions), max_frames)]
    return positions


def load_ground_truth(seq: Sequence, position: int) -> tuple[np.ndarray, np.ndarray]:
    """(depth, mask) of one frame, checked against the camera's resolution (else UserError)."""
    depth, mask = seq.depth(position), seq.mask(position)
    want = (seq.intrinsics.height, seq.intrinsics.width)
    if depth.shape != want or mask.shape != want:
        rec = seq.frames[position]
        raise UserError(f"ground truth {rec.depth} of {seq.folder} is {depth.shape[1]}x{depth.shape[0]} but the "
                        f"sequence's camera is {want[1]}x{want[0]}; regenerate its depth (gt-real or render)")
    return depth, mask


def sequence_names(sequences: list[Sequence]) -> list[str]:
    """Folder names, made unique with a suffix where two folders share one."""
    names, seen = [], {}
    for seq in sequences:
        n = seq.name
        seen[n] = seen.get(n, 0) + 1
        names.append(n if seen[n] == 1 else f"{n}-{seen[n]}")
    return names


def evaluate(sequences: list[Sequence], source: DepthSource, settings: EvalSettings | None = None,
             progress=None) -> dict:
    """Score source on every ground-truth frame of every sequence; returns the metrics.json document."""
    settings = settings or EvalSettings()
    doc = {"aggregate": {}, "per_image": [], "baselines": {}}
    if settings.also_raw:
        doc["aggregate_raw"] = {}
    for seq, name in zip(sequences, sequence_names(sequences)):
        max_depth = min(sequence_max_depth(seq), settings.max_depth or np.inf)
        metric = ground_truth_is_metric(seq)   # unscaled figures mean something only against metres
        rows, raw_rows, base_rows = [], [], {b: [] for b in BASELINE_NAMES}
        positions = frames_with_ground_truth(seq, settings.max_frames)
        for k, pos in enumerate(positions):
            gt, mask = load_ground_truth(seq, pos)
            pred, pred_valid = source(seq, pos)
            if pred_valid is not None and pred_valid.shape != gt.shape:
                raise ValueError(f"{name} frame {pos}: the source's validity mask is not at the ground truth's size")
            m = image_metrics(pred, gt, mask, max_depth=max_depth, median_scaling=settings.median_scaling,
                              pred_valid=pred_valid)
            row = {"sequence": name, "frame": seq.frames[pos].index, "rgb": seq.frames[pos].rgb,
                   "gt_pixels": int(valid_pixels(gt, mask, max_depth).sum())}
            if m is None or m["n_pixels"] < MIN_SCORED_PIXELS:
                row.update(scored=False)
                doc["per_image"].append(row)
                continue
            row.update(m, scored=True)
            if settings.also_raw and metric:
                raw = image_metrics(pred, gt, mask, max_depth=max_depth, median_scaling=False, pred_valid=pred_valid)
                row["raw"] = raw
                raw_rows.append(raw)
            if settings.baselines:
                row["baselines"] = {}
                scored = valid_pixels(gt, mask, max_depth)
                if pred_valid is not None:
                    scored &= pred_valid
                for b in BASELINE_NAMES:
                    pred_b = baseline_prediction(b, gt, scored, max_depth, seq.intrinsics.K,
                                                 seq.frames[pos].camera_to_world)
                    if pred_b is None:       # level_ground of a frame without a pose
                        continue
                    bm = image_metrics(pred_b, gt, scored, max_depth=max_depth)
                    row["baselines"][b] = bm
                    base_rows[b].append(bm)
            rows.append(row)
            doc["per_image"].append(row)
            if progress:
                progress(f"{name}: frame {k + 1}/{len(positions)} delta_1.25 {m['delta_1.25']:.3f}")
        doc["aggregate"][name] = aggregate(rows)
        doc["aggregate"][name]["frames_total"] = len(positions)
        if settings.also_raw:
            doc["aggregate_raw"][name] = aggregate(raw_rows) if metric else None
        if settings.baselines:
            doc["baselines"][name] = {b: aggregate(r) for b, r in base_rows.items()}
    return doc


def predictor_source(predictor) -> DepthSource:
    """A DepthSource from a train.inference predictor: each frame shown to the model at the model's angular
    resolution with the sequence's camera; the pixels the model did not see (cropped away) are not scored, for
    the model nor for the trivial baselines beside it."""
    def source(seq: Sequence, position: int):
        depth, seen = predictor.predict_seen(seq.rgb(position), seq.intrinsics,
                                              seq.frames[position].camera_to_world)
        return depth, (None if seen.all() else seen)
    return source


TABLE_KEYS = ("delta_1.25", "delta_1.15", "delta_1.05", "l1_rel", "abs_rel", "sq_rel", "rmse", "rmse_log")


def format_table(doc: dict, keys: tuple[str, ...] = TABLE_KEYS, label: str = "model") -> str:
    """A plain-text table: per sequence the source's row and each trivial baseline's row."""
    head = f"{'sequence':24s} {'prediction':14s} " + " ".join(f"{k:>11s}" for k in keys) + f" {'images':>6s} {'pixels':>9s}"
    lines = [head, "-" * len(head)]

    def line(seq, who, agg):
        cells = " ".join(f"{agg[k]:11.4f}" if agg.get(k) is not None else f"{'-':>11s}" for k in keys)
        return f"{seq:24s} {who:14s} {cells} {agg['n_images']:6d} {agg['n_pixels']:9d}"

    for seq, agg in doc["aggregate"].items():
        lines.append(line(seq, label, agg))
        if doc.get("aggregate_raw", {}).get(seq):
            lines.append(line(seq, label + " (metric)", doc["aggregate_raw"][seq]))
        for b, bagg in doc.get("baselines", {}).get(seq, {}).items():
            lines.append(line(seq, b, bagg))
    return "\n".join(lines)

