"""import-real, predict, export and train through the `scenegen` command line: outputs, EXIF intrinsics, cuts,
and bad input answered with one sentence and exit code 2."""

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("kornia")

from PIL import Image  # noqa: E402

from scenegen.cli import main  # noqa: E402
from scenegen.errors import UserError  # noqa: E402
from train.cli_train import add_arguments  # noqa: E402
from train.config import validate  # noqa: E402
from train.checkpoint import save_checkpoint  # noqa: E402
from train.cuts import find_cuts, frame_number  # noqa: E402
from train.exif import read_exif  # noqa: E402
from train.networks import DepthPoseModel  # noqa: E402
from tests.paths import REAL_DATA

pytestmark = pytest.mark.torch
REAL = REAL_DATA
needs_real = pytest.mark.skipif(not (REAL / "lewis" / "images").is_dir(), reason="shared real data not present")


def _error_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("ckpt") / "model.pt"
    save_checkpoint(path, DepthPoseModel(), (96, 64), {"note": "untrained"})
    return path


@needs_real
@pytest.mark.parametrize("name, fx_1024", [("lewis", 715.5), ("caliterra", 743.5)])
def test_exif_intrinsics_of_shipped_frames(name, fx_1024):
    first = sorted((REAL / name / "images").iterdir())[0]
    exif = read_exif(first)
    assert exif.fx_at(1024) == pytest.approx(fx_1024, abs=0.2)
    assert exif.capture_time is not None and exif.gps is not None


@needs_real
def test_import_lewis_finds_the_numbering_gaps(tmp_path, capsys):
    out = tmp_path / "lewis"
    assert main(["import-real", str(REAL / "lewis" / "images"), "--out", str(out), "--resolution", "128x96"]) == 0
    cams = json.loads((out / "cameras.json").read_text())
    assert cams["width"] == 128 and cams["K"][0][0] == pytest.approx(715.5 * 128 / 1024, abs=0.05)
    assert cams["K"][0][2] == pytest.approx(63.5)
    names = sorted(p.name for p in (REAL / "lewis" / "images").iterdir())
    numbers = [frame_number(Path(n).stem) for n in names]
    segments = [f["segment"] for f in cams["frames"]]
    for k in range(1, len(numbers)):  # lewis is numbered in steps of 2: any other step is a cut
        assert (segments[k] != segments[k - 1]) == (numbers[k] - numbers[k - 1] != 2), names[k]
    assert all("gps" in f and f["timestamp"] is not None for f in cams["frames"])
    assert Image.open(out / cams["frames"][0]["rgb"]).size == (128, 96)


def test_cuts_from_time_and_gps_without_numbering():
    times = [0, 2, 4, 6, 20, 22, 24]
    gps = [(41.0, -81.0 + i * 1e-5, 100.0) for i in range(7)]
    gps[2] = (41.01, -81.0, 100.0)  # a 1 km jump into frame 2 and back out of it
    segments, reasons = find_cuts([None] * 7, times, gps)
    assert reasons["time"] == [4] and reasons["gps"] == [2, 3]
    assert segments == [0, 0, 1, 2, 3, 3, 3]


def _write_video(path, frames, rate=5):
    av = pytest.importorskip("av")
    h, w = frames[0].shape[:2]
    with av.open(str(path), "w") as container:
        stream = container.add_stream("mpeg4", rate=rate)
        stream.width, stream.height, stream.pix_fmt = w, h, "yuv420p"
        for rgb in frames:
            for packet in stream.encode(av.VideoFrame.from_ndarray(rgb, format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)


def test_import_video_keeps_the_asked_rate(tmp_path):
    video = tmp_path / "clip.mp4"
    _write_video(video, [np.full((64, 96, 3), 20 * i, np.uint8) for i in range(10)], rate=10)
    out = tmp_path / "seq"
    assert main(["import-real", str(video), "--fps", "5", "--focal-mm", "4.5", "--sensor-mm", "6.0",
                 "--out", str(out)]) == 0
    cams = json.loads((out / "cameras.json").read_text())
    assert len(cams["frames"]) == 5 and cams["K"][0][0] == pytest.approx(4.5 / 6.0 * 96)
    assert [f["timestamp"] for f in cams["frames"]] == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8])


@needs_real
def test_import_video_finds_the_shot_change_between_two_flights(tmp_path):
    """A clip that pans over a lewis photo, then cuts to a caliterra photo: two segments, split at the cut;
    the brightness ramp inside the first shot (an exposure change) is not a cut."""
    from render.sequence import read_sequence
    from train.triplets import runs, triplets_in_runs

    def pan(name, n, gain):
        photo = np.asarray(Image.open(sorted((REAL / name / "images").iterdir())[0]).convert("RGB").resize((480, 270)))
        return [np.clip(photo[40:40 + 144, 8 * i:8 * i + 256] * g, 0, 255).astype(np.uint8)
                for i, g in zip(range(n), gain)]

    frames = pan("lewis", 8, np.linspace(0.8, 1.2, 8)) + pan("caliterra", 6, [1.0] * 6)
    video = tmp_path / "edit.mp4"
    _write_video(video, frames)
    out = tmp_path / "seq"
    assert main(["import-real", str(video), "--focal-mm", "4.5", "--sensor-mm", "6.0", "--out", str(out)]) == 0
    seq = read_sequence(out)
    assert [f.segment for f in seq.frames] == [0] * 8 + [1] * 6
    assert json.loads((out / "meta.json").read_text())["cuts"] == {"shot change": [8]}
    for left, ref, right in triplets_in_runs(runs(seq.frames), 1):
        assert seq.frames[left].segment == seq.frames[right].segment


def test_bad_input_folder_without_images(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("no photos here")
    assert main(["import-real", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "holds no images" in _error_line(capsys)


def test_bad_input_images_of_different_sizes(tmp_path, capsys):
    Image.new("RGB", (64, 48)).save(tmp_path / "a_001.png")
    Image.new("RGB", (80, 48)).save(tmp_path / "a_002.png")
    assert main(["import-real", str(tmp_path), "--out", str(tmp_path / "o"), "--focal-mm", "5", "--sensor-mm", "6"]) == 2
    assert "different sizes" in _error_line(capsys)


def test_bad_input_undecodable_video(tmp_path, capsys):
    video = tmp_path / "broken.mp4"
    video.write_bytes(b"\x00\x00\x00\x18ftypmp42 this is not a video" * 10)
    assert main(["import-real", str(video), "--out", str(tmp_path / "o"), "--focal-mm", "5", "--sensor-mm", "6"]) == 2
    assert "cannot be decoded" in _error_line(capsys)


def test_bad_input_checkpoint_of_another_architecture(tmp_path, capsys, checkpoint):
    from train.checkpoint import CHECKPOINT_FORMAT

    images = tmp_path / "images"
    images.mkdir()
    Image.new("RGB", (96, 64)).save(images / "x.png")
    other = tmp_path / "other.pt"
    torch.save({"format": CHECKPOINT_FORMAT, "architecture": "vgg-unet", "model": {}}, other)
    assert main(["predict", "--checkpoint", str(other), "--images", str(images), "--out", str(tmp_path / "p")]) == 2
    assert "architecture" in _error_line(capsys)
    foreign = tmp_path / "foreign.pt"
    torch.save({"conv.weight": torch.zeros(3)}, foreign)
    assert main(["export", "--checkpoint", str(foreign), "--onnx", str(tmp_path / "m.onnx")]) == 2
    assert "not written by `scenegen train`" in _error_line(capsys)
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(checkpoint.read_bytes()[:5000])
    assert main(["predict", "--checkpoint", str(corrupt), "--images", str(images), "--out", str(tmp_path / "p")]) == 2
    assert "cannot be read" in _error_line(capsys)


def test_bad_input_resolution_not_divisible_by_32(tmp_path, capsys):
    assert main(["train", "--data", str(tmp_path), "--resolution", "100x64", "--out", str(tmp_path / "r")]) == 2
    assert "not divisible by 32" in _error_line(capsys)


def test_predict_writes_exr_and_png_at_input_size(tmp_path, checkpoint):
    from render.exr import read_depth_exr

    images = tmp_path / "images"
    images.mkdir()
    rng = np.random.default_rng(0)
    Image.fromarray(rng.integers(0, 255, (50, 70, 3), dtype=np.uint8)).save(images / "frame_a.jpg")
    assert main(["predict", "--checkpoint", str(checkpoint), "--images", str(images), "--out", str(tmp_path / "p"),
                 "--colorbar"]) == 0
    depth = read_depth_exr(tmp_path / "p" / "depth" / "frame_a.exr")
    assert depth.shape == (50, 70) and depth.dtype == np.float32 and (depth >= 0.1).all() and (depth <= 100).all()
    colour = Image.open(tmp_path / "p" / "color" / "frame_a.png")
    assert colour.height == 50 and colour.width > 70  # the colour bar is appended on the right
    assert main(["predict", "--checkpoint", str(checkpoint), "--images", str(images), "--out", str(tmp_path / "f"),
                 "--flip-average"]) == 0
    flipped = read_depth_exr(tmp_path / "f" / "depth" / "frame_a.exr")
    assert flipped.shape == (50, 70) and (flipped >= 0.1).all() and not np.array_equal(flipped, depth)


def test_onnx_export_matches_pytorch(tmp_path, checkpoint):
    ort = pytest.importorskip("onnxruntime")
    from train.inference import load_predictor

    onnx_path = tmp_path / "depth.onnx"
    assert main(["export", "--checkpoint", str(checkpoint), "--onnx", str(onnx_path)]) == 0
    x = np.random.default_rng(1).random((1, 3, 64, 96), dtype=np.float32)
    session = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    onnx_depth = session.run(None, {"image": x})[0]
    with torch.no_grad():
        torch_depth = load_predictor(checkpoint).net(torch.from_numpy(x)).numpy()
    assert onnx_depth.shape == (1, 1, 64, 96)
    np.testing.assert_allclose(onnx_depth, torch_depth, rtol=1e-4, atol=1e-5)


def test_train_cli_reads_toml_and_preset_and_writes_run_folder(tmp_path, capsys):
    from train.analytic_scene import write_analytic_sequence

    seq = write_analytic_sequence(tmp_path / "seq", width=96, height=64, frames=7)
    toml = tmp_path / "train.toml"
    toml.write_text(f'data = ["{seq}"]\nmax_steps = 1\nval_fraction = 0.0\nbatch_size = 2\n')
    out = tmp_path / "run"
    assert main(["train", "--config", str(toml), "--preset", "cpu-tiny", "--out", str(out), "--frame-offset", "1"]) == 0
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["resolution"] == "96x64" and cfg["batch_size"] == 2 and cfg["max_steps"] == 1 and cfg["frame_offset"] == 1
    assert "it 1/1" in capsys.readouterr().out
    assert main(["train", "--config", str(toml), "--out", str(out)]) == 2  # a run is there: --resume or a new --out
    assert "--resume" in _error_line(capsys)


def test_train_cli_mix_and_init(tmp_path):
    from train.analytic_scene import write_analytic_sequence

    synthetic = write_analytic_sequence(tmp_path / "syn", width=96, height=64, frames=7)
    real = write_analytic_sequence(tmp_path / "real", width=96, height=64, frames=7, step=0.4)
    common = ["--resolution", "96x64", "--batch-size", "2", "--max-steps", "1", "--val-fraction", "0",
              "--frame-offset", "1"]
    first = tmp_path / "first"
    assert main(["train", "--data", str(synthetic), "--real", str(real), "--mix", "0.5", "--out", str(first)] + common) == 0
    start = json.loads((first / "metrics.jsonl").read_text().splitlines()[0])
    assert set(start["frame_offsets"]) == {str(synthetic), str(real)} and start["train_triplets"] == 10
    fresh, tuned = tmp_path / "fresh", tmp_path / "tuned"
    assert main(["train", "--data", str(synthetic), "--out", str(fresh)] + common) == 0
    assert main(["train", "--data", str(synthetic), "--init", str(first / "last.pt"), "--out", str(tuned)] + common) == 0
    loss = lambda run: json.loads((run / "metrics.jsonl").read_text().splitlines()[1])["loss"]
    assert loss(fresh) != loss(tuned)  # same data, order and seed: only the loaded weights differ
    assert json.loads((tuned / "config.json").read_text())["init"] == str(first / "last.pt")
    # without --resolution, fine-tuning trains at the checkpoint's size and camera (not at the default 384x224)
    default = tmp_path / "tuned-default"
    assert main(["train", "--data", str(synthetic), "--init", str(first / "last.pt"), "--out", str(default)]
                + common[2:]) == 0
    assert json.loads((default / "config.json").read_text())["resolution"] == "96x64"
    camera = lambda run: json.loads((run / "metrics.jsonl").read_text().splitlines()[0])["camera"]  # noqa: E731
    assert camera(default) == camera(first)


def test_imagenet_weights_in_torchvision_layout_load(tmp_path):
    from scenegen.errors import UserError
    from train.resnet import ResNet18Encoder, load_imagenet_weights

    source = ResNet18Encoder()
    state = {k: v + 1.0 if v.is_floating_point() else v for k, v in source.state_dict().items()}
    state.update({"fc.weight": torch.zeros(1000, 512), "fc.bias": torch.zeros(1000)})
    torch.save(state, tmp_path / "resnet18.pth")
    target = ResNet18Encoder()
    load_imagenet_weights(target, tmp_path / "resnet18.pth")
    assert torch.equal(target.layer4[1].conv2.weight, state["layer4.1.conv2.weight"])
    torch.save({"features.0.weight": torch.zeros(3)}, tmp_path / "vgg.pth")
    with pytest.raises(UserError, match="not a torchvision resnet18"):
        load_imagenet_weights(ResNet18Encoder(), tmp_path / "vgg.pth")


def test_pooled_features_and_batch_prediction(checkpoint):
    from train.inference import load_predictor

    predictor = load_predictor(checkpoint)
    rng = np.random.default_rng(2)
    images = [rng.integers(0, 255, (40, 60, 3), dtype=np.uint8) for _ in range(2)]
    batch = predictor.predict_batch(images)
    assert len(batch) == 2 and batch[0].shape == (40, 60)
    np.testing.assert_allclose(batch[1], predictor.predict(images[1]), rtol=1e-5)
    features = predictor.pooled_features(images[0])
    assert features.shape == (512,) and features.dtype == np.float32 and predictor.resolution == (96, 64)


def test_fine_tuning_defaults_to_the_init_checkpoints_size_and_camera():
    from train.cli_train import config_from_args
    from train.config import INIT_RESOLUTION

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    tuned = config_from_args(parser.parse_args(["--data", "d", "--init", "ck.pt"]))
    assert tuned.resolution == INIT_RESOLUTION
    assert config_from_args(parser.parse_args(["--data", "d", "--init", "ck.pt", "--resolution", "192x96"])).resolution \
        == "192x96"
    assert config_from_args(parser.parse_args(["--data", "d", "--init", "ck.pt", "--preset", "cpu-small"])).resolution \
        == "192x96"
    assert config_from_args(parser.parse_args(["--data", "d"])).resolution == "384x224"
    with pytest.raises(UserError, match="--resolution init"):
        validate(config_from_args(parser.parse_args(["--data", "d", "--resolution", "init"])))
