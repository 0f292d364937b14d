"""Pseudo-labels for real frames (--real-supervision pseudo): a teacher (a checkpoint, e.g. the synthetic-only model)
predicts the depth of each real reference frame as the student sees it (the frame on the student's canvas, which the
teacher brings to its own camera); a pixel is kept where the teacher agrees with itself when the frame is mirrored
(relative difference below CONSISTENCY: where a prediction is a guess, the mirrored guess differs), and the label is
the mean of the two predictions. With the real frames' own SfM as well, the labels are brought to the SfM's scale
and the SfM points win at their pixels: one scale for the frame (PSEUDO_SCALES "global", the median ratio), or
("local") a scale that varies smoothly over the frame, the SfM points' log ratios to the labels averaged with a
Gaussian of LOCAL_SIGMA frame widths, with the labels kept only within reach of SfM points. A teacher's labels carry
its biases (too near on near land, too near on far land): one scale per frame keeps them, the local scale takes the
depth of the land from the SfM points and only the shape between them from the teacher. The student learns from them
with its own augmentation (the labels follow the crop and flip of its images), and a round can be repeated with the
student as the next teacher."""

from __future__ import annotations

import numpy as np

from scenegen.camera import Intrinsics

CONSISTENCY = 0.1           # largest relative difference between the prediction and its mirrored twin
MIN_OVERLAP = 10            # SfM points under reliable labels needed to bring the labels to the SfM's scale
PSEUDO_SCALES = ("global", "local")
LOCAL_SIGMA = 0.06          # reach of one SfM point's correction, in frame widths (a Gaussian's sigma)
LOCAL_REACH = 2.0           # labels are kept within this many sigmas of an SfM point


class PseudoLabeller:
    """``label(rgb, intrinsics[, camera_to_world]) -> (depth (H, W) float32, reliable (H, W) bool)`` from a teacher
    checkpoint (the pose is needed by a teacher trained with --attitude-input)."""

    def __init__(self, checkpoint: str, device: str = "cpu", scale: str = "global"):
        from train.inference import load_predictor

        if scale not in PSEUDO_SCALES:
            raise ValueError(f"pseudo-label scale {scale!r} is not one of {PSEUDO_SCALES}")
        self.teacher = load_predictor(checkpoint, device)
        self.scale = scale          # how labels are brought to the SfM's scale (merge_with_sfm)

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


def local_log_scale(sd: np.ndarray, pd: np.ndarray, both: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(log scale field, where it is supported): the SfM-to-label log ratios at the pixels `both` averaged with a
    Gaussian weight of LOCAL_SIGMA frame widths (a normalised convolution with scipy's filter: sparse ratios
    interpolated smoothly), supported within LOCAL_REACH sigmas of the nearest such pixel (scipy's distance
    transform)."""
    from scipy.ndimage import distance_transform_edt, gaussian_filter

    sigma = LOCAL_SIGMA * sd.shape[1]
    ratios = np.zeros(sd.shape, np.float64)
    ratios[both] = np.log(sd[both] / pd[both])
    weight = gaussian_filter(both.astype(np.float64), sigma, mode="constant")
    total = gaussian_filter(ratios, sigma, mode="constant")
    supported = (distance_transform_edt(~both) <= LOCAL_REACH * sigma) & (weight > 0)
    field = np.divide(total, weight, out=np.zeros_like(total), where=supported)
    return field, supported


def merge_with_sfm(sfm: tuple[np.ndarray, np.ndarray], pseudo: tuple[np.ndarray, np.ndarray], scale: str = "global"
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Dense pseudo-labels and sparse SfM depth of one frame as one target, the SfM points kept as they are. global:
    the labels scaled by the median ratio of SfM to label where both exist; local: by the smooth field of those
    ratios (local_log_scale), labels beyond its reach dropped. With fewer than MIN_OVERLAP such pixels the labels
    are left unscaled."""
    (sd, sv), (pd, pv) = sfm, pseudo
    both = sv & pv
    if both.sum() < MIN_OVERLAP:
        return np.where(sv, sd, pd).astype(np.float32), sv | pv
    if scale == "local":
        field, supported = local_log_scale(sd, pd, both)
        pv = pv & supported
        labels = pd * np.exp(field)
    else:
        labels = pd * float(np.median(sd[both] / pd[both]))
    depth = np.where(sv, sd, np.where(pv, labels, 0.0)).astype(np.float32)
    return depth, sv | pv
