"""The fast inference path: a static int8 ONNX export, calibrated on images, run by onnxruntime through
`scenegen predict --onnx`, agrees with the PyTorch checkpoint; bad calibration input is refused."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("onnxruntime")
pytest.importorskip("kornia")

from render.exr import read_depth_exr  # noqa: E402
from render.sequence import read_sequence  # noqa: E402
from scenegen.cli import main  # noqa: E402
from train.analytic_scene import write_analytic_sequence  # noqa: E402
from train.config import TrainConfig  # noqa: E402

pytestmark = pytest.mark.torch


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A briefly trained checkpoint and its data. 40 steps, not fewer: after 12 the prediction was nearly flat
    (spread 1.4 % of its mean), and int8 rounding then decides the correlation (0.977 on one machine, > 0.98
    on another); after 40 the depth varies by a third across the image."""
    root = tmp_path_factory.mktemp("int8")
    seq = write_analytic_sequence(root / "toy", width=96, height=64, frames=10)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        from train.trainer import train

        run = train(TrainConfig(data=[str(seq)], out=str(root / "run"), resolution="96x64", batch_size=4,
                                max_steps=40, epochs=100, val_fraction=0.0, val_every=1000, log_every=1000),
                    log=lambda s: None)
    finally:
        torch.set_num_threads(threads)
    return run / "last.pt", seq


def test_int8_export_agrees_with_pytorch(trained, tmp_path):
    from train.inference import OnnxPredictor, load_predictor

    checkpoint, seq = trained
    onnx_path = tmp_path / "depth-int8.onnx"
    assert main(["export", "--checkpoint", str(checkpoint), "--onnx", str(onnx_path), "--int8",
                 "--calibration", str(seq / "rgb")]) == 0
    int8, reference = OnnxPredictor(onnx_path), load_predictor(checkpoint)
    assert int8.metadata["precision"].startswith("int8")
    frames = read_sequence(seq)
    for i in (2, 7):
        rgb = frames.rgb(i)
        q, p = int8.predict(rgb), reference.predict(rgb)
        assert q.shape == p.shape == rgb.shape[:2]
        assert np.median(np.abs(q - p) / p) < 0.02
        assert np.corrcoef(q.ravel(), p.ravel())[0, 1] > 0.98  # the image's depth structure survives
        assert p.std() / p.mean() > 0.1  # ... and there is structure to survive


def test_predict_with_onnx_writes_what_the_checkpoint_writes(trained, tmp_path):
    checkpoint, seq = trained
    onnx_path = tmp_path / "depth.onnx"
    assert main(["export", "--checkpoint", str(checkpoint), "--onnx", str(onnx_path)]) == 0
    assert main(["predict", "--onnx", str(onnx_path), "--images", str(seq / "rgb"), "--out", str(tmp_path / "o")]) == 0
    assert main(["predict", "--checkpoint", str(checkpoint), "--images", str(seq / "rgb"), "--out", str(tmp_path / "c")]) == 0
    name = sorted((tmp_path / "c" / "depth").iterdir())[3].name
    np.testing.assert_allclose(read_depth_exr(tmp_path / "o" / "depth" / name),
                               read_depth_exr(tmp_path / "c" / "depth" / name), rtol=1e-4)


def test_bad_int8_and_onnx_input(trained, tmp_path, capsys):
    checkpoint, seq = trained
    out = tmp_path / "m.onnx"
    assert main(["export", "--checkpoint", str(checkpoint), "--onnx", str(out), "--int8"]) == 2
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["export", "--checkpoint", str(checkpoint), "--onnx", str(out), "--int8", "--calibration", str(empty)]) == 2
    assert "holds no images" in capsys.readouterr().err
    assert main(["export", "--checkpoint", str(checkpoint), "--onnx", str(out), "--int8", "--calibration",
                 str(seq / "rgb"), "--calibration-images", "0"]) == 2
    assert "must be at least 1" in capsys.readouterr().err
    assert not out.exists() and not list(tmp_path.glob(".m.*"))
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not a model")
    assert main(["predict", "--onnx", str(junk), "--images", str(seq / "rgb"), "--out", str(tmp_path / "p")]) == 2
    assert "not an ONNX model" in capsys.readouterr().err
