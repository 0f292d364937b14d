"""Depth metrics as plain numpy functions, shared by the trainer's validation and the evaluator: per image
(resize, mask, median scaling) and over images.

Definitions (d = ground truth, p = prediction, both metres, over the N valid pixels of one image):

- ``rmse``      sqrt(mean((p - d)^2))
- ``l1_rel``    mean(|p - d| / d): the relative L1 error that Hermann et al. (ISPRS 2020) report as
                "L1-rel", taken from Ruf et al. (2019). It is the same formula as the usual ``abs_rel``
                (Eigen et al. 2014); both keys are kept so tables can be read against either paper.
- ``abs_rel``   mean(|p - d| / d)
- ``sq_rel``    mean((p - d)^2 / d)
- ``rmse_log``  sqrt(mean((ln p - ln d)^2))
- ``delta_T``   share of pixels with max(p / d, d / p) < T, for T in 1.25, 1.15, 1.05, 1.25^2, 1.25^3.

Valid pixels: the mask says "surface" (sky and misses are excluded, never scored as max depth),
0 < d < max_depth (the paper truncated at 100 m), and both values finite. The prediction is first
resized to the ground-truth resolution (bilinear), then multiplied by median(d) / median(p) over the
valid pixels (median scaling; optional), then clipped to [min_depth, max_depth].
Aggregation over images is the mean of the per-image values (as the paper does), with the median,
standard deviation and quartiles beside it.
"""

from __future__ import annotations

import numpy as np

METRIC_KEYS = ("rmse", "l1_rel", "abs_rel", "sq_rel", "rmse_log",
               "delta_1.25", "delta_1.15", "delta_1.05", "delta_1.25^2", "delta_1.25^3")
DELTA_THRESHOLDS = {"delta_1.25": 1.25, "delta_1.15": 1.15, "delta_1.05": 1.05,
                    "delta_1.25^2": 1.25 ** 2, "delta_1.25^3": 1.25 ** 3}
HIGHER_IS_BETTER = {k: k.startswith("delta") for k in METRIC_KEYS}
DEFAULT_MAX_DEPTH = 100.0
DEFAULT_MIN_DEPTH = 1e-3


def resize_depth(pred: np.ndarray, height: int, width: int) -> np.ndarray:
    """(h, w) prediction -> (height, width) by bilinear interpolation (no-op when sizes agree)."""
    pred = np.asarray(pred, dtype=np.float32)
    if pred.shape == (height, width):
        return pred
    import cv2

    return cv2.resize(pred, (width, height), interpolation=cv2.INTER_LINEAR)


def valid_pixels(gt: np.ndarray, mask: np.ndarray | None, max_depth: float = DEFAULT_MAX_DEPTH) -> np.ndarray:
    """(H, W) bool: ground truth usable for scoring (mask true, finite, 0 < d < max_depth)."""
    gt = np.asarray(gt)
    valid = np.isfinite(gt) & (gt > 0) & (gt < max_depth)
    if mask is not None:
        if np.shape(mask) != gt.shape:
            raise ValueError(f"mask {np.shape(mask)} and ground truth {gt.shape} differ in shape")
        valid &= np.asarray(mask, dtype=bool)
    return valid


def median_scale_factor(pred: np.ndarray, gt: np.ndarray) -> float:
    """median(gt) / median(pred) over matching 1-D arrays of valid pixels."""
    med_pred = float(np.median(pred))
    if not np.isfinite(med_pred) or med_pred <= 0:
        raise ValueError("the prediction's median over the valid pixels is not positive")
    return float(np.median(gt)) / med_pred


def depth_errors(pred: np.ndarray, gt: np.ndarray) -> dict[str, float]:
    """All metrics of METRIC_KEYS for matching 1-D arrays of positive depths (already scaled)."""
    pred = np.asarray(pred, dtype=np.float64)
    gt = np.asarray(gt, dtype=np.float64)
    if pred.shape != gt.shape or pred.ndim != 1:
        raise ValueError(f"depth_errors wants two 1-D arrays of one length, got {pred.shape}, {gt.shape}")
    if pred.size == 0:
        raise ValueError("no valid pixels to score")
    diff = pred - gt
    rel = np.abs(diff) / gt
    ratio = np.maximum(pred / gt, gt / pred)
    out = {
        "rmse": float(np.sqrt(np.mean(diff ** 2))),
        "l1_rel": float(np.mean(rel)),
        "abs_rel": float(np.mean(rel)),
        "sq_rel": float(np.mean(diff ** 2 / gt)),
        "rmse_log": float(np.sqrt(np.mean((np.log(pred) - np.log(gt)) ** 2))),
    }
    for key, threshold in DELTA_THRESHOLDS.items():
        out[key] = float(np.mean(ratio < threshold))
    return out


def scaled_pixels(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None, *,
                  max_depth: float = DEFAULT_MAX_DEPTH, min_depth: float = DEFAULT_MIN_DEPTH,
                  median_scaling: bool = True, pred_valid: np.ndarray | None = None):
    """The scored pixels of one image as image_metrics scores them: ``(p, d, n_gt, scale)`` with p the prediction
    (resized, median-scaled, clipped) and d the ground truth, 1-D float64 over the pixels valid in both, n_gt the
    count of valid ground-truth pixels; None when no pixel is left."""
    gt = np.asarray(gt, dtype=np.float32)
    pred = resize_depth(pred, *gt.shape)
    gt_valid = valid_pixels(gt, mask, max_depth)
    valid = gt_valid & np.isfinite(pred) & (pred > 0)
    if pred_valid is not None:
        if np.shape(pred_valid) != gt.shape:
            raise ValueError(f"prediction validity {np.shape(pred_valid)} and ground truth {gt.shape} differ")
        valid &= np.asarray(pred_valid, dtype=bool)
    if not valid.any():
        return None
    p, d = pred[valid].astype(np.float64), gt[valid].astype(np.float64)
    scale = median_scale_factor(p, d) if median_scaling else 1.0
    return np.clip(p * scale, min_depth, max_depth), d, int(gt_valid.sum()), scale


def image_metrics(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None, *,
                  max_depth: float = DEFAULT_MAX_DEPTH, min_depth: float = DEFAULT_MIN_DEPTH,
                  median_scaling: bool = True, pred_valid: np.ndarray | None = None) -> dict[str, float] | None:
    """Metrics of one image. pred (h, w) any resolution; gt, mask, pred_valid (H, W).

    ``pred_valid`` marks where the prediction exists (SGBM holes are False); scored pixels are those
    valid in both. Returns None when no pixel is left. The result also holds ``n_pixels`` (scored
    pixels), ``coverage`` (scored / valid ground truth) and ``scale`` (the median-scaling factor, 1.0
    without scaling).
    """
    scored = scaled_pixels(pred, gt, mask, max_depth=max_depth, min_depth=min_depth,
                           median_scaling=median_scaling, pred_valid=pred_valid)
    if scored is None:
        return None
    p, d, n_gt, scale = scored
    out = depth_errors(p, d)
    out.update(n_pixels=int(p.size), coverage=p.size / max(n_gt, 1), scale=scale)
    return out


def aggregate(per_image: list[dict], keys: tuple[str, ...] = METRIC_KEYS) -> dict:
    """Mean over images (the headline, as the paper), plus median, std, quartiles, n_images, n_pixels.

    Returns ``{key: mean, ..., "n_images", "n_pixels", "spread": {key: {"median", "std", "p25", "p75"}}}``.
    """
    rows = [r for r in per_image if r is not None]
    out: dict = {"n_images": len(rows), "n_pixels": int(sum(r.get("n_pixels", 0) for r in rows))}
    spread = {}
    for key in keys:
        values = np.array([r[key] for r in rows], dtype=np.float64)
        if values.size == 0:
            out[key] = None
            continue
        out[key] = float(values.mean())
        spread[key] = {"median": float(np.median(values)), "std": float(values.std()),
                       "p25": float(np.percentile(values, 25)), "p75": float(np.percentile(values, 75))}
    covered = [r["coverage"] for r in rows if "coverage" in r]
    out["coverage"] = float(np.mean(covered)) if covered else None
    out["spread"] = spread
    return out
