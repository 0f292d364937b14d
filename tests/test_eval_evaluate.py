"""`scenegen eval`: metrics.json keys, exact predictions, baselines beside them, and bad input."""

import json

import numpy as np
import pytest

from eval.evaluate import EvalSettings, evaluate, format_table
from eval.raycast_scene import write_raycast_sequence
from render.exr import write_depth_exr
from render.sequence import read_sequence

ISSUE_KEYS = {"rmse", "l1_rel", "abs_rel", "sq_rel", "rmse_log", "delta_1.25", "delta_1.15", "delta_1.05", "n_images"}


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    return write_raycast_sequence(tmp_path_factory.mktemp("syn") / "boxes", seed=5, frames=4, width=96, height=64)


def test_exact_depth_scores_perfectly_and_beats_baselines(synthetic):
    seq = read_sequence(synthetic)
    doc = evaluate([seq], lambda s, i: (0.4 * s.depth(i), None))   # right up to scale (x0.4 stays clear of the clipping at max depth)
    agg = doc["aggregate"]["boxes"]
    assert ISSUE_KEYS <= set(agg)
    assert agg["delta_1.05"] == 1.0 and agg["n_images"] == 4 and agg["abs_rel"] < 1e-5
    assert doc["baselines"]["boxes"]["constant"]["delta_1.25"] < 0.9
    assert len(doc["per_image"]) == 4 and doc["per_image"][0]["scale"] == pytest.approx(2.5)
    raw = evaluate([seq], lambda s, i: (0.4 * s.depth(i), None), EvalSettings(also_raw=True))["aggregate_raw"]
    assert raw["boxes"]["delta_1.25"] == 0.0
    assert "constant" in format_table(doc)


def test_a_frame_with_fewer_ground_truth_pixels_than_a_plane_needs_is_left_unscored(synthetic, tmp_path):
    """Sparse real depth capped at 100 m leaves some lewis photos one or two points: such a frame is not scored, for
    the model nor for the trivial rows (the fitted plane needs three), and the others still are."""
    import shutil

    sparse = tmp_path / "sparse"
    shutil.copytree(synthetic, sparse)
    depth = read_sequence(sparse).depth(1)
    two_points = np.full_like(depth, np.inf)
    two_points[5, 7], two_points[20, 30] = depth[5, 7], depth[20, 30]
    write_depth_exr(sparse / "depth" / "000001.exr", two_points)
    doc = evaluate([read_sequence(sparse)], lambda s, i: (s.depth(i), None))
    assert [r["scored"] for r in doc["per_image"]] == [True, False, True, True]
    assert doc["aggregate"]["sparse"]["n_images"] == 3
    assert doc["baselines"]["sparse"]["ground_plane"]["n_images"] == 3


def _save_checkpoint(path, resolution=(64, 64)):
    from train.checkpoint import save_checkpoint
    from train.networks import DepthPoseModel

    import torch

    torch.manual_seed(0)
    save_checkpoint(path, DepthPoseModel(), resolution, {"note": "untrained, for the evaluator's tests"})


@pytest.mark.torch
def test_eval_command_writes_metrics_json(synthetic, tmp_path, capsys):
    from scenegen.cli import main

    ckpt = tmp_path / "best.pt"
    _save_checkpoint(ckpt)
    assert main(["eval", "--checkpoint", str(ckpt), "--data", str(synthetic), "--out", str(tmp_path / "ev")]) == 0
    doc = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    assert set(doc) >= {"aggregate", "per_image"}
    assert ISSUE_KEYS <= set(doc["aggregate"]["boxes"]) and doc["aggregate"]["boxes"]["n_images"] == 4
    assert {"sequence", "frame", "delta_1.25", "n_pixels"} <= set(doc["per_image"][0])
    assert "ground_plane" in capsys.readouterr().out
    assert doc["source"]["flip_average"] is False
    assert main(["eval", "--checkpoint", str(ckpt), "--data", str(synthetic), "--out", str(tmp_path / "flip"),
                 "--flip-average"]) == 0
    flipped = json.loads((tmp_path / "flip" / "metrics.json").read_text())
    assert flipped["source"]["flip_average"] is True
    assert flipped["aggregate"]["boxes"]["n_images"] == 4


@pytest.mark.torch
def test_eval_bad_inputs_exit_2_and_overwrite_nothing(synthetic, tmp_path, capsys):
    from scenegen.cli import main

    out = tmp_path / "ev"
    out.mkdir()
    (out / "metrics.json").write_text("{\"old\": 1}")
    bad_ckpt = tmp_path / "broken.pt"
    bad_ckpt.write_bytes(b"not a checkpoint")
    assert main(["eval", "--checkpoint", str(bad_ckpt), "--data", str(synthetic), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "broken.pt" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    ckpt = tmp_path / "best.pt"
    _save_checkpoint(ckpt)
    assert main(["eval", "--checkpoint", str(ckpt), "--data", str(tmp_path / "missing"), "--out", str(out)]) == 2
    # Ground truth of another resolution than the sequence's camera.
    import shutil

    other = tmp_path / "other"
    shutil.copytree(synthetic, other)
    write_depth_exr(other / "depth" / "000002.exr", np.ones((32, 48), np.float32))
    assert main(["eval", "--checkpoint", str(ckpt), "--data", str(other), "--out", str(out)]) == 2
    assert "48x32" in capsys.readouterr().err
    assert json.loads((out / "metrics.json").read_text()) == {"old": 1}
