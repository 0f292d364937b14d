"""Validation during training: the figure that chooses best.pt, and the network shown frames as inference shows them."""

from __future__ import annotations

import numpy as np
import torch

from render.sequence import Sequence
from scenegen.depth_metrics import DEFAULT_MAX_DEPTH, image_metrics
from scenegen.spread import evenly_spread
from train.config import TrainConfig
from train.datasets import TripletData
from train.inference import CameraAwarePredictor
from train.model_camera import ModelCamera
from train.networks import DepthPoseModel
from train.objective import ObjectiveSettings, training_loss

VAL_BATCH = 16


class Validator:
    """The validation figure and the choice of best.pt.

    The figure: median-scaled delta<1.25 on synthetic frames with exact depth (higher is better): every frame of
    the --val-data worlds (up to val_max_frames each, evenly spread), or without them the held-out last run of
    each training sequence; without synthetic frames, the same on the held-out real frames that their own SfM
    supervises (--real-supervision sfm: a reconstruction of the training photos alone, so no test photo
    chooses the checkpoint); where no such frame exists, the photometric loss of held-out triplets (lower is
    better: it hardly follows depth accuracy, so it is the last resort); else the training loss. A single
    validation swings with the frames it happens to see, so best.pt is chosen on the mean of the last
    val_smoothing figures, not on one peak, from the val_smoothing-th validation on (a run with fewer
    validations keeps its final weights)."""

    def __init__(self, data: TripletData, val_sequences: list[Sequence], cfg: TrainConfig, settings: ObjectiveSettings,
                 camera: ModelCamera):
        self.data, self.cfg, self.settings, self.camera = data, cfg, settings, camera
        if val_sequences:
            self.depth_frames = [(seq, pos) for seq in val_sequences
                                 for pos in evenly_spread(len(seq), cfg.val_max_frames)]
        else:
            self.depth_frames = [(src.sequence, pos) for src in data.sources if not src.is_real and src.sequence.has_depth()
                                 for pos in src.val_frames(cfg.val_max_frames)]
        if not self.depth_frames:   # real frames only: those held out with the sparse depth of their own SfM
            self.depth_frames = [(src.sequence, pos) for src in data.sources if src.is_real and src.supervised
                                 for pos in src.val_frames(cfg.val_max_frames)
                                 if src.sequence.frames[pos].depth is not None]
        self.has_triplets = any(src.val_triplets for src in data.sources)
        if self.depth_frames:
            self.metric, self.higher_is_better = "val_delta_1.25", True
        elif self.has_triplets:
            self.metric, self.higher_is_better = "val_photometric", False
        else:
            self.metric, self.higher_is_better = "train_loss_epoch_mean", False
        self.history: list[float] = []

    def better(self, value: float, best: float | None) -> bool:
        return best is None or (value > best if self.higher_is_better else value < best)

    def smoothed(self, value: float) -> float:
        """Record a figure; the mean of the last val_smoothing figures (NaN while any of them is NaN)."""
        self.history.append(value)
        return float(np.mean(self.history[-self.cfg.val_smoothing:]))

    def window_full(self) -> bool:
        return len(self.history) >= self.cfg.val_smoothing

    @torch.no_grad()
    def __call__(self, model: DepthPoseModel, device, recent_train_loss: float) -> dict[str, float]:
        """{"value": the figure, plus "metric_delta_1.25" (unscaled) for a metric model (depth+pose)}."""
        model.eval()
        try:
            if self.depth_frames:
                return self._depth_scores(model, device)
            if self.has_triplets:
                values = [float(training_loss(model, b, self.settings, device, augment=False)["photometric"])
                          for b in self.data.validation_batches(self.cfg.batch_size)]
                return {"value": float(np.mean(values))}
            return {"value": recent_train_loss}
        finally:
            model.train()

    def _depth_scores(self, model: DepthPoseModel, device) -> dict[str, float]:
        """Each validation frame as inference shows it: at the model's camera, scored on the pixels the model saw."""
        scaled, metric = [], []
        predictor = LiveModel(model, self.camera, device)
        for start in range(0, len(self.depth_frames), VAL_BATCH):
            chunk = self.depth_frames[start:start + VAL_BATCH]
            by_sequence: dict[int, list] = {}
            for seq, pos in chunk:
                by_sequence.setdefault(id(seq), []).append((seq, pos))
            for group in by_sequence.values():
                seq = group[0][0]
                preds = predictor.predict_batch_seen([seq.rgb(pos) for _, pos in group], seq.intrinsics,
                                                     [seq.frames[pos].camera_to_world for _, pos in group])
                for (_, pos), (pred, seen) in zip(group, preds):
                    gt, mask = seq.depth(pos), seq.mask(pos)
                    max_depth = float(seq.max_depth or DEFAULT_MAX_DEPTH)
                    m = image_metrics(pred, gt, mask, max_depth=max_depth, pred_valid=seen)
                    if m is not None:
                        scaled.append(m["delta_1.25"])
                        if self.cfg.supervision == "depth+pose":   # other models' scale is arbitrary
                            unscaled = image_metrics(pred, gt, mask, max_depth=max_depth, median_scaling=False,
                                                     pred_valid=seen)
                            metric.append(unscaled["delta_1.25"])
        if not scaled:
            return {"value": float("nan")}
        return {"value": float(np.mean(scaled)), **({"metric_delta_1.25": float(np.mean(metric))} if metric else {})}



class LiveModel(CameraAwarePredictor):
    """The network being trained, shown images as inference shows them (train/inference.py)."""

    def __init__(self, model: DepthPoseModel, camera: ModelCamera, device):
        self.model, self.camera, self.device = model, camera, device
        self.attitude_input = getattr(model, "module", model).attitude_input
        self.resolution = (camera.width, camera.height)

    def _depth(self, canvas: torch.Tensor) -> torch.Tensor:
        return self.model.depth(canvas)
