"""Depth error by distance (eval/distance_errors.py) on a sequence with a known answer: a source exact on the near
ground and half the truth on the far land lands each error in its own band, with the sign of its bias; the bands
split the headline metric's own pixels; the trivial predictions are scored on the pixels the source covered; bad
bands get one sentence; banded by the level ground, a noisy truth no longer makes an exact source look biased."""

import numpy as np
import pytest

from eval.baselines import level_ground_depth
from eval.distance_errors import combine_band_runs, distance_errors
from render.sequence import SequenceWriter, read_sequence
from scenegen.camera import Intrinsics
from scenegen.depth_metrics import image_metrics
from scenegen.errors import UserError

W, H = 40, 24
NEAR, FAR = 150.0, 600.0
EDGES = (0.0, 100.0, 200.0, 500.0, 1000.0)


def near_far_sequence(folder, frames=2):
    """Planar depth 150 m on the left 60 % of every row, 600 m on the rest; the bottom row masked out."""
    intr = Intrinsics.from_fov(60.0, W, H)
    depth = np.where(np.arange(W)[None, :] < 0.6 * W, NEAR, FAR).repeat(H, axis=0).astype(np.float32)
    mask = np.ones((H, W), bool)
    mask[-1] = False
    writer = SequenceWriter(folder, intr, 1000.0, {"kind": "test"})
    for i in range(frames):
        writer.write_frame(writer.record_for(i, np.eye(4), float(i)), np.zeros((H, W, 3), np.uint8), depth, mask)
    writer.finish()
    return read_sequence(folder)


def far_halved(seq, position):
    """Exact where the truth is near, half the truth where it is far; no depth in the top row."""
    gt = seq.depth(position)
    seen = np.ones(gt.shape, bool)
    seen[0] = False
    return np.where(gt > 300.0, 0.5 * gt, gt).astype(np.float32), seen


def test_each_error_lands_in_the_band_of_its_distance(tmp_path):
    seq = near_far_sequence(tmp_path / "seq")
    doc = distance_errors([seq], far_halved, EDGES)
    bands = {(b["from_m"], b["to_m"]): b for b in doc["source"]}
    near, far = bands[(100.0, 200.0)], bands[(500.0, 1000.0)]
    rows = H - 2                                               # masked bottom row, unseen top row
    assert near["n_pixels"] == 2 * rows * 24 and far["n_pixels"] == 2 * rows * 16
    assert near["delta_1.25"] == 1.0 and near["log_bias"] == pytest.approx(0.0, abs=1e-9)
    assert far["delta_1.25"] == 0.0 and far["log_bias"] == pytest.approx(np.log(0.5))   # too near by half
    assert far["abs_rel"] == pytest.approx(0.5)
    assert bands[(0.0, 100.0)]["n_pixels"] == 0 and "delta_1.25" not in bands[(0.0, 100.0)]
    constant = {(b["from_m"], b["to_m"]): b for b in doc["baselines"]["constant"]}
    assert constant[(100.0, 200.0)]["n_pixels"] == near["n_pixels"]                     # the source's pixels
    assert constant[(500.0, 1000.0)]["log_bias"] == pytest.approx(np.log(NEAR / FAR))   # the median everywhere
    plane = {(b["from_m"], b["to_m"]): b for b in doc["baselines"]["ground_plane"]}
    assert plane[(100.0, 200.0)]["n_pixels"] == near["n_pixels"]


def test_the_bands_split_the_headline_pixels(tmp_path):
    seq = near_far_sequence(tmp_path / "seq", frames=1)
    pred, seen = far_halved(seq, 0)
    headline = image_metrics(pred, seq.depth(0), seq.mask(0), max_depth=1000.0, pred_valid=seen)
    bands = distance_errors([seq], far_halved, EDGES, baselines=False)["source"]
    n = sum(b["n_pixels"] for b in bands)
    assert n == headline["n_pixels"]
    pooled = sum(b["delta_1.25"] * b["n_pixels"] for b in bands if b["n_pixels"]) / n
    assert pooled == pytest.approx(headline["delta_1.25"])
    assert distance_errors([seq], far_halved, EDGES, baselines=False)["baselines"] == {}


def test_runs_combine_into_a_mean_and_a_spread():
    a = [{"from_m": 0.0, "to_m": 100.0, "n_pixels": 10, "delta_1.25": 0.8, "log_bias": -0.1, "abs_rel": 0.1,
          "rmse_log": 0.2}, {"from_m": 100.0, "to_m": 200.0, "n_pixels": 0}]
    b = [dict(a[0], **{"delta_1.25": 0.6, "n_pixels": 30}), {"from_m": 100.0, "to_m": 200.0, "n_pixels": 0}]
    first, empty = combine_band_runs([a, b])
    assert first["n_pixels"] == 20 and first["delta_1.25"] == pytest.approx(0.7)
    assert first["std_seeds"]["delta_1.25"] == pytest.approx(np.std([0.8, 0.6], ddof=1))
    assert empty == {"from_m": 100.0, "to_m": 200.0, "n_pixels": 0}
    assert "std_seeds" not in combine_band_runs([a])[0]


def test_bad_bands_get_one_sentence(tmp_path):
    seq = near_far_sequence(tmp_path / "seq", frames=1)
    with pytest.raises(UserError, match="increasing edges"):
        distance_errors([seq], far_halved, (0.0, 200.0, 100.0))
    with pytest.raises(UserError, match="increasing edges"):
        distance_errors([seq], far_halved, (100.0,))
    with pytest.raises(UserError, match="beyond the ground truth"):
        distance_errors([seq], far_halved, (0.0, 2000.0))


def noisy_level_ground_sequence(folder, frames=4, sigma=0.25):
    """A camera 100 m above a level ground, pitched 30 degrees down; the truth is the exact depth (127-471 m) times
    log-normal noise of sigma, as SfM depth of far land is noisy; returns the sequence and the exact depths."""
    intr = Intrinsics.from_fov(60.0, W, H)
    c, s = np.cos(np.radians(30.0)), np.sin(np.radians(30.0))
    pose = np.eye(4)
    pose[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, -s, -c], [0.0, c, -s]]).T   # OpenCV camera axes in a Z-up world
    pose[2, 3] = 100.0
    exact = 100.0 * level_ground_depth(intr.K, pose, (H, W), 1e6)
    rng = np.random.default_rng(0)
    writer = SequenceWriter(folder, intr, 1000.0, {"kind": "test"})
    for i in range(frames):
        truth = (exact * np.exp(sigma * rng.standard_normal(exact.shape))).astype(np.float32)
        writer.write_frame(writer.record_for(i, pose, float(i)), np.zeros((H, W, 3), np.uint8), truth,
                           np.ones((H, W), bool))
    writer.finish()
    return read_sequence(folder), exact


def test_banded_by_the_level_ground_a_noisy_truth_does_not_bias_an_exact_source(tmp_path):
    seq, exact = noisy_level_ground_sequence(tmp_path / "seq")
    edges = (0.0, 150.0, 250.0, 1000.0)
    def exact_source(seq, position):
        return exact, None
    by_truth = distance_errors([seq], exact_source, edges, baselines=False)["source"]
    # sorted by the noisy truth, the exact answer looks too far near the camera and too near far from it
    assert by_truth[0]["log_bias"] > 0.08 and by_truth[-1]["log_bias"] < -0.08
    doc = distance_errors([seq], exact_source, edges, band_by="level_ground")
    assert doc["band_by"] == "level_ground"
    biases = [b["log_bias"] for b in doc["source"]]
    assert all(b["n_pixels"] > 500 for b in doc["source"])
    # no trend with distance left (median scaling to the noisy truth moves every band alike, by about 0.03)
    assert max(biases) - min(biases) < 0.03 and all(abs(b) < 0.06 for b in biases)
    # the level ground is the exact answer here: the same bands, scored the same, as the source
    level = doc["baselines"]["level_ground"]
    assert [b["n_pixels"] for b in level] == [b["n_pixels"] for b in doc["source"]]
    assert [b["log_bias"] for b in level] == pytest.approx([b["log_bias"] for b in doc["source"]], abs=1e-6)
    with pytest.raises(UserError, match="banded by one of"):
        distance_errors([seq], exact_source, edges, band_by="prediction")
