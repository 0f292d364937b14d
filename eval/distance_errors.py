"""Depth error by distance: where along the view a depth source is right and where it is wrong.

One δ1.25 over a whole frame hides where the error lies. Over an oblique view the near ground, the middle distance
and the far land are different problems (a model that knows the ground is a plane below gets the near ground right
and can still squash the far land), so this scores each band of ground-truth distance on its own: the share of
pixels within 1.25 of the truth, the mean signed log ratio ln(p / d) (its bias: negative where the source puts
that band too near, positive too far) and the relative error. Every frame is median-scaled over all its pixels
first, exactly as the headline metric is (scenegen.depth_metrics.scaled_pixels), so the bands split the headline's
own pixels and errors. Within a band the pixels of all frames are pooled (a band holds a few sparse SfM points of
one photo and thousands of another; a mean over frames would weigh the few as much as the many).

Next to the source the trivial predictions (eval.baselines) are scored the same way on the same pixels.

Which band a pixel falls in is by default its ground-truth distance. Where the truth is noisy (SfM depth of the far
land, triangulated from short baselines) that sorting is biased: a pixel whose truth came out too far lands in a far
band, so every smooth source looks too near in the far bands and too far in the near ones, the exact answer
included. ``band_by="level_ground"`` sorts the pixels instead by where the level ground of the camera's attitude
puts them (median-scaled to the frame's truth: a function of the pixel's ray and the frame alone, blind to the noise
of any one point); the pixels at and above its horizon are left out.
"""

from __future__ import annotations

from collections.abc import Sequence as Seq
from dataclasses import dataclass, field

import numpy as np

from eval.baselines import BASELINE_NAMES, baseline_prediction
from eval.evaluate import (MIN_SCORED_PIXELS, DepthSource, frames_with_ground_truth, load_ground_truth,
                           sequence_max_depth)
from render.sequence import Sequence
from scenegen.depth_metrics import median_scale_factor, resize_depth, scaled_pixels, valid_pixels
from scenegen.errors import UserError

DEFAULT_EDGES_M = (0.0, 100.0, 150.0, 200.0, 300.0, 500.0, 1000.0)
BAND_KEYS = ("truth", "level_ground")


def check_edges(edges: Seq[float]) -> tuple[float, ...]:
    """The band edges as a tuple, or UserError when they are not at least two increasing distances from 0 up."""
    edges = tuple(float(e) for e in edges)
    if len(edges) < 2 or edges[0] < 0 or any(b <= a for a, b in zip(edges, edges[1:])):
        raise UserError(f"distance bands need two or more increasing edges from 0 m up, got {list(edges)}")
    return edges


@dataclass
class DistanceBands:
    """Running sums per band of ground-truth distance [edges[k], edges[k+1]): pixels, pixels within 1.25, and the
    sums of ln(p / d), its square and |p - d| / d."""

    edges: tuple[float, ...]
    n: np.ndarray = field(init=False)
    within: np.ndarray = field(init=False)
    log_sum: np.ndarray = field(init=False)
    log_sq_sum: np.ndarray = field(init=False)
    rel_sum: np.ndarray = field(init=False)

    def __post_init__(self):
        self.edges = check_edges(self.edges)
        bands = len(self.edges) - 1
        self.n = np.zeros(bands, np.int64)
        self.within, self.log_sum, self.log_sq_sum, self.rel_sum = (np.zeros(bands) for _ in range(4))

    def add(self, pred: np.ndarray, gt: np.ndarray, key: np.ndarray | None = None) -> None:
        """Pool matching 1-D arrays of (already scaled) predicted and true depths into their bands: the bands of
        ``key`` (a distance per pixel, inf to leave a pixel out), by default of the true depth."""
        band = np.digitize(gt if key is None else key, self.edges) - 1
        inside = (band >= 0) & (band < self.n.size)
        band, p, d = band[inside], pred[inside], gt[inside]
        log_ratio = np.log(p / d)
        size = self.n.size
        self.n += np.bincount(band, minlength=size)
        self.within += np.bincount(band, np.abs(log_ratio) < np.log(1.25), minlength=size)
        self.log_sum += np.bincount(band, log_ratio, minlength=size)
        self.log_sq_sum += np.bincount(band, log_ratio ** 2, minlength=size)
        self.rel_sum += np.bincount(band, np.abs(p - d) / d, minlength=size)

    def to_json(self) -> list[dict]:
        """One record per band: its range, n_pixels, and (where it has pixels) delta_1.25, log_bias, abs_rel and
        rmse_log."""
        out = []
        for k, n in enumerate(self.n):
            rec = {"from_m": self.edges[k], "to_m": self.edges[k + 1], "n_pixels": int(n)}
            if n:
                rec.update({"delta_1.25": float(self.within[k] / n), "log_bias": float(self.log_sum[k] / n),
                            "abs_rel": float(self.rel_sum[k] / n),
                            "rmse_log": float(np.sqrt(self.log_sq_sum[k] / n))})
            out.append(rec)
        return out


def level_ground_key(seq: Sequence, position: int, gt: np.ndarray, valid: np.ndarray, max_depth: float) -> np.ndarray:
    """(H, W) the distance the level ground of the frame's attitude puts each pixel at, median-scaled to the truth on
    ``valid`` (what the level_ground baseline predicts); inf at and above its horizon."""
    level = baseline_prediction("level_ground", gt, valid, max_depth, seq.intrinsics.K,
                                seq.frames[position].camera_to_world)
    if level is None:
        raise UserError(f"{seq.folder}: banding by the level ground needs every frame's camera pose, and frame "
                        f"{position} has none")
    level = level.astype(np.float64)
    horizon = level >= max_depth
    scale = median_scale_factor(level[valid & ~horizon], gt[valid & ~horizon].astype(np.float64)) \
        if (valid & ~horizon).any() else 1.0
    return np.where(horizon, np.inf, level * scale)


def distance_errors(sequences: list[Sequence], source: DepthSource, edges: Seq[float] = DEFAULT_EDGES_M,
                    max_frames: int = 0, baselines: bool = True, band_by: str = "truth") -> dict:
    """Score source band by band over every ground-truth frame of the sequences (pooled over all of them).

    Returns ``{"edges": [...], "band_by": ..., "source": [band records], "baselines": {name: [band records]}}``; the
    baselines are scored on the pixels the source was (the frame's valid ground truth where the source gave a
    depth). The frames and pixels are those eval.evaluate scores (max_frames evenly spread, frames with fewer than
    MIN_SCORED_PIXELS left out), so with ``band_by="truth"`` the bands split the headline's own pixels; with
    ``"level_ground"`` the pixels are banded by level_ground_key (see the module's docstring)."""
    edges = check_edges(edges)
    if band_by not in BAND_KEYS:
        raise UserError(f"pixels are banded by one of {', '.join(BAND_KEYS)}, not {band_by!r}")
    mine = DistanceBands(edges)
    trivial = {b: DistanceBands(edges) for b in BASELINE_NAMES} if baselines else {}
    for seq in sequences:
        max_depth = sequence_max_depth(seq)
        if edges[-1] > max_depth:
            raise UserError(f"the last distance band ends at {edges[-1]:g} m, beyond the ground truth of "
                            f"{seq.folder} (scored to {max_depth:g} m); end the bands there or nearer")
        for pos in frames_with_ground_truth(seq, max_frames):
            gt, mask = load_ground_truth(seq, pos)
            pred, pred_valid = source(seq, pos)
            scored = scaled_pixels(pred, gt, mask, max_depth=max_depth, pred_valid=pred_valid)
            if scored is None or scored[0].size < MIN_SCORED_PIXELS:      # as the headline: the frame is not scored
                continue
            seen = valid_pixels(gt, mask, max_depth)
            if pred_valid is not None:
                seen &= pred_valid
            key = None
            if band_by == "level_ground":
                resized = resize_depth(pred, *gt.shape)
                key_image = level_ground_key(seq, pos, gt, seen, max_depth)
                key = key_image[seen & np.isfinite(resized) & (resized > 0)]    # scaled_pixels' pixels, its order
            p, d, _, _ = scored
            mine.add(p, d, key)
            for name, bands in trivial.items():
                pred_b = baseline_prediction(name, gt, seen, max_depth, seq.intrinsics.K,
                                             seq.frames[pos].camera_to_world)
                scored_b = None if pred_b is None else scaled_pixels(pred_b, gt, seen, max_depth=max_depth)
                if scored_b is not None:
                    bands.add(*scored_b[:2], None if key is None else key_image[seen])
    return {"edges": list(edges), "band_by": band_by, "source": mine.to_json(),
            "baselines": {name: bands.to_json() for name, bands in trivial.items()}}


def combine_band_runs(runs: list[list[dict]]) -> list[dict]:
    """Band records of several runs of one source (seeds) -> per band the mean of each figure over the runs that
    have pixels there, with its sample standard deviation as ``std_seeds`` (absent for a single run); ``n_pixels``
    is the mean count of a run's pixels in the band."""
    out = []
    for records in zip(*runs):
        rec = {"from_m": records[0]["from_m"], "to_m": records[0]["to_m"],
               "n_pixels": int(round(np.mean([r["n_pixels"] for r in records])))}
        for key in ("delta_1.25", "log_bias", "abs_rel", "rmse_log"):
            values = [r[key] for r in records if key in r]
            if values:
                rec[key] = float(np.mean(values))
                if len(values) > 1:
                    rec.setdefault("std_seeds", {})[key] = float(np.std(values, ddof=1))
        out.append(rec)
    return out
