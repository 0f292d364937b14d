"""Metrics and trivial baselines on hand-computed cases."""

import numpy as np
import pytest

from eval.baselines import baseline_prediction, fit_inverse_depth_plane, ground_plane_depth
from scenegen.depth_metrics import aggregate, depth_errors, image_metrics, median_scale_factor, valid_pixels


def _gt():
    return np.array([[5.0, 10.0], [20.0, 40.0]], dtype=np.float32)  # x2 stays below max depth


def test_perfect_prediction():
    m = image_metrics(_gt(), _gt())
    assert m["delta_1.25"] == m["delta_1.05"] == m["delta_1.25^3"] == 1.0
    assert m["rmse"] == pytest.approx(0.0) and m["abs_rel"] == pytest.approx(0.0)
    assert m["n_pixels"] == 4 and m["scale"] == pytest.approx(1.0)


def test_factor_two_is_zero_before_and_one_after_median_scaling():
    pred = 2.0 * _gt()
    raw = image_metrics(pred, _gt(), median_scaling=False)
    assert raw["delta_1.25"] == 0.0 and raw["delta_1.25^2"] == 0.0 and raw["delta_1.25^3"] == 0.0  # 1.25^3 = 1.95 < 2
    assert raw["abs_rel"] == pytest.approx(1.0) and raw["l1_rel"] == pytest.approx(1.0)
    assert raw["rmse_log"] == pytest.approx(np.log(2.0))
    scaled = image_metrics(pred, _gt())
    assert scaled["delta_1.25"] == 1.0 and scaled["rmse"] == pytest.approx(0.0, abs=1e-5)
    assert scaled["scale"] == pytest.approx(0.5)


def test_hand_computed_errors():
    # p = (11, 18), d = (10, 20): diffs (1, -2)
    m = depth_errors(np.array([11.0, 18.0]), np.array([10.0, 20.0]))
    assert m["rmse"] == pytest.approx(np.sqrt((1 + 4) / 2))
    assert m["abs_rel"] == pytest.approx((0.1 + 0.1) / 2)
    assert m["sq_rel"] == pytest.approx((1 / 10 + 4 / 20) / 2)
    assert m["rmse_log"] == pytest.approx(np.sqrt((np.log(1.1) ** 2 + np.log(0.9) ** 2) / 2))
    assert m["delta_1.05"] == 0.0 and m["delta_1.15"] == 1.0
    # ratio 20/18 = 1.111 < 1.15, 11/10 = 1.1: both in; with p = (11, 15): 20/15 = 1.33 only 1.25^2
    m2 = depth_errors(np.array([11.0, 15.0]), np.array([10.0, 20.0]))
    assert m2["delta_1.25"] == 0.5 and m2["delta_1.25^2"] == 1.0


def test_mask_and_max_depth_exclude_pixels():
    gt = np.array([[10.0, 20.0], [40.0, 100.0]], dtype=np.float32)   # 100 = clipped sky
    mask = np.array([[True, False], [True, True]])
    pred = np.array([[10.0, 999.0], [40.0, 5.0]], dtype=np.float32)
    valid = valid_pixels(gt, mask, max_depth=100.0)
    assert valid.tolist() == [[True, False], [True, False]]
    m = image_metrics(pred, gt, mask, median_scaling=False)
    assert m["n_pixels"] == 2 and m["delta_1.05"] == 1.0 and m["rmse"] == pytest.approx(0.0)
    assert m["coverage"] == 1.0


def test_prediction_holes_lower_coverage():
    pred_valid = np.array([[True, True], [False, True]])
    m = image_metrics(_gt(), _gt(), pred_valid=pred_valid)
    assert m["n_pixels"] == 3 and m["coverage"] == pytest.approx(0.75)
    assert image_metrics(_gt(), _gt(), pred_valid=np.zeros((2, 2), bool)) is None


def test_prediction_is_resized_to_ground_truth():
    gt = np.full((8, 12), 30.0, dtype=np.float32)
    m = image_metrics(np.full((4, 6), 3.0, dtype=np.float32), gt)
    assert m["n_pixels"] == 96 and m["delta_1.05"] == 1.0


def test_median_scale_factor():
    assert median_scale_factor(np.array([1.0, 2.0, 3.0]), np.array([10.0, 20.0, 30.0])) == pytest.approx(10.0)


def test_aggregate_mean_median_spread():
    rows = [{"rmse": 1.0, "delta_1.25": 1.0, "n_pixels": 10}, {"rmse": 3.0, "delta_1.25": 0.0, "n_pixels": 5},
            None]
    agg = aggregate(rows, keys=("rmse", "delta_1.25"))
    assert agg["rmse"] == 2.0 and agg["delta_1.25"] == 0.5
    assert agg["n_images"] == 2 and agg["n_pixels"] == 15
    assert agg["spread"]["rmse"]["median"] == 2.0 and agg["spread"]["rmse"]["std"] == 1.0


def test_constant_baseline_scores_median():
    gt = np.array([[10.0, 10.0], [10.0, 30.0]], dtype=np.float32)
    m = image_metrics(baseline_prediction("constant", gt, gt > 0), gt)
    assert m["delta_1.25"] == 0.75 and m["abs_rel"] == pytest.approx((20 / 30) / 4)


def test_ground_plane_recovers_a_plane():
    h, w = 20, 30
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    depth = (1.0 / (0.0002 * u + 0.001 * v + 0.01)).astype(np.float32)
    valid = np.ones((h, w), bool)
    assert fit_inverse_depth_plane(depth, valid) == pytest.approx([0.0002, 0.001, 0.01], rel=1e-4)
    np.testing.assert_allclose(ground_plane_depth(depth, valid), depth, rtol=1e-4)
    with pytest.raises(ValueError):
        baseline_prediction("nope", depth, valid)
