"""How a teacher's labels are brought to the real frames' SfM depth (train/pseudo_labels.merge_with_sfm): one median
ratio a frame keeps a bias that varies over the frame, the local scale takes the depth from the SfM points and only
the shape between them from the teacher, and drops labels out of the points' reach."""

from __future__ import annotations

import numpy as np
import pytest

from scenegen.errors import UserError
from train.config import TrainConfig, validate
from train.pseudo_labels import LOCAL_REACH, LOCAL_SIGMA, merge_with_sfm

H, W = 96, 128


def _scene(seed: int = 0):
    """True depth (a ramp of land with bumps), a teacher's labels too near at the bottom and too far at the top (a
    bias that varies smoothly over the frame), and SfM points of the true depth on 2 % of the lower 80 % of the pixels."""
    rng = np.random.default_rng(seed)
    rows, cols = np.mgrid[0:H, 0:W].astype(np.float64)
    truth = 40.0 + 400.0 * (1.0 - rows / H) ** 2 + 5.0 * np.sin(cols / 7.0)
    labels = truth * np.exp(0.4 * (0.5 - rows / H))              # x1.22 at the top row, x0.82 at the bottom
    sfm = (rng.random((H, W)) < 0.02) & (rows > 0.2 * H)
    return truth, labels, sfm


def test_the_local_scale_takes_the_land_from_the_sfm_and_the_shape_from_the_teacher():
    truth, labels, sfm = _scene()
    ones = np.ones((H, W), bool)
    sfm_target = (np.where(sfm, truth, 0.0).astype(np.float32), sfm)
    pseudo = (labels.astype(np.float32), ones)
    global_depth, global_valid = merge_with_sfm(sfm_target, pseudo, "global")
    local_depth, local_valid = merge_with_sfm(sfm_target, pseudo, "local")
    # The SfM points are kept exactly under either scale.
    assert np.array_equal(global_depth[sfm], truth[sfm].astype(np.float32))
    assert np.array_equal(local_depth[sfm], truth[sfm].astype(np.float32))
    rest = ~sfm & local_valid
    err_global = np.abs(np.log(global_depth[rest] / truth[rest]))
    err_local = np.abs(np.log(local_depth[rest] / truth[rest]))
    assert np.median(err_global) > 0.08                           # one ratio a frame keeps the bias
    assert np.median(err_local) < 0.3 * np.median(err_global), (np.median(err_local), np.median(err_global))
    assert np.mean(err_local < np.log(1.05)) > 0.8
    # The top rows hold no SfM point: the global scale keeps the labels there, the local one drops those out of reach.
    reach = int(np.ceil(LOCAL_REACH * LOCAL_SIGMA * W))
    assert global_valid[:4].all() and not local_valid[: int(0.2 * H) - reach].any()
    assert local_valid[int(0.3 * H):].mean() > 0.95


def test_too_few_sfm_points_leave_the_labels_unscaled_under_either_scale():
    truth, labels, _ = _scene()
    few = np.zeros((H, W), bool)
    few[50, 10:15] = True
    for scale in ("global", "local"):
        depth, valid = merge_with_sfm((np.where(few, truth, 0.0).astype(np.float32), few),
                                      (labels.astype(np.float32), np.ones((H, W), bool)), scale)
        assert valid.all() and np.allclose(depth[~few], labels[~few].astype(np.float32))


def test_the_local_scale_needs_the_sfm_and_the_teacher():
    cfg = TrainConfig(real=["r"], supervision="depth", real_supervision=["photometric", "pseudo"], teacher="t.pt",
                      pseudo_scale="local")
    with pytest.raises(UserError, match="--real-supervision sfm pseudo"):
        validate(cfg)
    with pytest.raises(UserError, match="not one of"):
        validate(TrainConfig(real=["r"], real_supervision=["sfm", "pseudo"], teacher="t.pt", pseudo_scale="median"))
