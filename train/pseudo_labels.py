"""Pseudo-labels for real frames (--real-supervision pseudo): a teacher (a checkpoint, e.g. the synthetic-only model)
predicts the depth of each real reference frame as the student sees it (the frame on the student's canvas, which the
teacher brings to its own camera); a pixel is kept where the teacher agrees with itself when the frame is mirrored
(relative difference below CONSISTENCY: where a prediction is a guess, the mirrored guess differs), and the label is
the mean of the two predictions. With the real frames' own SfM as well, the labels are brought to the SfM's scale
and the SfM points win at their pixels. The student learns from them with its own augmentation (the labels follow
the crop and flip of its images), and a round can be repeated with the student as the next teacher."""

from __future__ import annotations

import numpy as np

from scenegen.camera import Intrinsics

CONSISTENCY = 0.1           # largest relative difference between the prediction and its mirrored twin
MIN_OVERLAP = 10            # SfM points under reliable labels needed to bring the labels to the SfM's scale


class PseudoLabeller:
    """``label(rgb, intrinsics[, camera_to_world]) -> (depth (H, W) float32, reliable (H, W) bool)`` from a teacher
    checkpoint (the pose is needed by a teacher trained with --attitude-input)."""

    def __init__(self, checkpoint: str, device: str = "cpu"):
        from train.inference import load_predictor

        self.teacher = load_predictor(checkpoint, device)

    def label(self, rgb: np.ndarray, intr: Intrinsics, camera_to_world: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
        d1, seen1 = self.teacher.predict_seen(rgb, intr, camera_to_world)
        mirrored = Intrinsics(intr.fx, intr.fy, intr.width - 1 - intr.cx, intr.cy, intr.width, intr.height)
        # the mirrored camera: its x axis reversed (a reflection, which is all the attitude map needs)
        mirrored_pose = None if camera_to_world is None else camera_to_world @ np.diag([-1.0, 1.0, 1.0, 1.0])
        d2, seen2 = self.teacher.predict_seen(np.ascontiguousarray(rgb[:, ::-1]), mirrored, mirrored_pose)
        d2, seen2 = d2[:, ::-1], seen2[:, ::-1]
        mean = 0.5 * (d1 + d2)
        with np.errstate(divide="ignore", invalid="ignore"):
            agree = np.abs(d1 - d2) / mean < CONSISTENCY
        reliable = seen1 & seen2 & agree & np.isfinite(mean) & (mean > 0)
        return np.where(reliable, mean, 0.0).astype(np.float32), reliable


def merge_with_sfm(sfm: tuple[np.ndarray, np.ndarray], pseudo: tuple[np.ndarray, np.ndarray]
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Dense pseudo-labels and sparse SfM depth of one frame as one target: the labels scaled by the median ratio of
    SfM to label where both exist (left unscaled with fewer than MIN_OVERLAP such pixels), the SfM points kept as
    they are."""
    (sd, sv), (pd, pv) = sfm, pseudo
    both = sv & pv
    scale = float(np.median(sd[both] / pd[both])) if both.sum() >= MIN_OVERLAP else 1.0
    depth = np.where(sv, sd, pd * scale).astype(np.float32)
    return depth, sv | pv
