"""--attitude-input: the elevation map against rays built independently, under the augmentation's crops and flips,
and end to end through training, checkpoint, inference, export and the refusals."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("kornia")

from kornia.geometry.transform import crop_and_resize, hflip  # noqa: E402

from scenegen.camera import Intrinsics  # noqa: E402
from scenegen.errors import UserError  # noqa: E402
from train.attitude import (GROUND_PRIOR_CAP, attitude_maps, elevation_map, ground_prior, mirror_up,  # noqa: E402
                            up_in_camera, with_attitude)
from train.augment import crop_resize_intrinsics, flip_intrinsics  # noqa: E402

pytestmark = [pytest.mark.torch, pytest.mark.usefixtures("one_thread")]


def _look(pitch_deg: float, roll_deg: float = 0.0, yaw_deg: float = 30.0) -> np.ndarray:
    """Camera-to-world (4, 4) of an OpenCV camera in a Z-up world, pitched pitch_deg below the horizon, rolled and
    headed yaw_deg; built from the axes, not from up_in_camera's formula."""
    p, r, y = np.radians([pitch_deg, roll_deg, yaw_deg])
    forward = np.array([np.cos(p) * np.cos(y), np.cos(p) * np.sin(y), -np.sin(p)])
    right0 = np.array([np.sin(y), -np.cos(y), 0.0])
    down0 = np.cross(forward, right0)
    right = np.cos(r) * right0 + np.sin(r) * down0
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([right, down, forward], axis=1)
    pose[:3, 3] = [10.0, -4.0, 80.0]
    return pose


def _elevation_by_rays(K: np.ndarray, pose: np.ndarray, height: int, width: int) -> np.ndarray:
    """sin(elevation) of every pixel's ray, rotated into the world and normalised there."""
    v, u = np.mgrid[0:height, 0:width].astype(float)
    rays = np.stack([u, v, np.ones_like(u)], -1) @ np.linalg.inv(K).T @ pose[:3, :3].T
    return rays[..., 2] / np.linalg.norm(rays, axis=-1)


@pytest.mark.parametrize("pitch, roll", [(90.0, 0.0), (30.0, 0.0), (0.0, 0.0), (45.0, 12.0)])
def test_elevation_map_matches_world_rays(pitch, roll):
    K = Intrinsics.from_fov(70.0, 40, 30).K
    pose = _look(pitch, roll)
    got = elevation_map(torch.tensor(K)[None], torch.tensor(up_in_camera(pose))[None], 30, 40)[0, 0].numpy()
    assert np.allclose(got, _elevation_by_rays(K, pose, 30, 40), atol=1e-5)
    centre = got[15, 20] if pitch != 0.0 else got[:, 20]
    if pitch == 90.0:
        assert centre == pytest.approx(-1.0, abs=1e-3)       # nadir: the centre ray points straight down
    if pitch == 0.0:                                          # level camera: the horizon crosses the middle row
        assert centre[0] > 0 > centre[-1] and abs(got[15, 20]) < 0.05


def test_heading_does_not_change_the_map():
    K = torch.tensor(Intrinsics.from_fov(60.0, 32, 24).K)[None]
    maps = [elevation_map(K, torch.tensor(up_in_camera(_look(35.0, 5.0, yaw)))[None], 24, 32) for yaw in (0, 120)]
    assert torch.allclose(*maps, atol=1e-6)


def test_map_follows_the_augmentations_crop_and_flip():
    W, H = 48, 32
    K = torch.tensor(Intrinsics.from_fov(70.0, W, H).K, dtype=torch.float32)[None]
    up = torch.tensor(up_in_camera(_look(40.0, 8.0)), dtype=torch.float32)[None]
    full = elevation_map(K, up, H, W)
    box = torch.tensor([[6.0, 3.0, 40.0, 27.0]])
    corners = torch.stack([box[:, [0, 1]], box[:, [2, 1]], box[:, [2, 3]], box[:, [0, 3]]], dim=1)
    cropped = crop_and_resize(full, corners, (H, W), align_corners=True)
    K_crop = crop_resize_intrinsics(K, box, W, H)
    assert torch.allclose(elevation_map(K_crop, up, H, W), cropped, atol=2e-3)
    flip = torch.tensor([True])
    mirrored = elevation_map(flip_intrinsics(K_crop, flip, W), mirror_up(up, flip), H, W)
    assert torch.allclose(mirrored, hflip(cropped), atol=2e-3)


def test_with_attitude_appends_one_channel_per_frame():
    K = torch.tensor(Intrinsics.from_fov(70.0, 16, 8).K, dtype=torch.float32)[None].repeat(2, 1, 1)
    up = torch.tensor(np.stack([up_in_camera(_look(p)) for p in (20, 50, 80, 90, 10, 0)]), dtype=torch.float32)
    out = with_attitude(torch.zeros(2, 3, 3, 8, 16), K, up.reshape(2, 3, 3))
    assert out.shape == (2, 3, 5, 8, 16)
    assert torch.allclose(out[1, 0, 3], elevation_map(K[:1], up[3:4], 8, 16)[0, 0])


def test_imagenet_weights_leave_the_attitude_channel_ignored(tmp_path):
    from train.resnet import ResNet18Encoder, load_imagenet_weights

    path = tmp_path / "rn18.pt"
    torch.save(ResNet18Encoder().state_dict(), path)
    enc = ResNet18Encoder(extra_channels=1)
    load_imagenet_weights(enc, path)
    assert enc.conv1.weight.shape[1] == 4 and float(enc.conv1.weight.detach()[:, 3:].abs().max()) == 0.0


@pytest.mark.parametrize("pitch, roll", [(30.0, 0.0), (60.0, -10.0), (88.0, 3.0)])
def test_ground_prior_is_the_level_ground_baseline(pitch, roll):
    """The network's prior (from its two input channels) against eval/baselines.py's numpy level ground."""
    from eval.baselines import level_ground_depth

    K = Intrinsics.from_fov(71.0, 64, 48).K
    pose = _look(pitch, roll)
    prior = ground_prior(attitude_maps(torch.tensor(K)[None], torch.tensor(up_in_camera(pose))[None], 48, 64))[0, 0]
    want = level_ground_depth(K, pose, (48, 64), max_depth=GROUND_PRIOR_CAP)
    below = want < GROUND_PRIOR_CAP * 0.999
    assert below.any() and np.allclose(prior.numpy()[below], want[below], rtol=1e-4)
    assert np.allclose(prior.numpy()[~below], GROUND_PRIOR_CAP, rtol=1e-3)


def test_a_ground_prior_model_that_outputs_one_number_predicts_a_level_ground():
    from eval.baselines import level_ground_depth
    from train.networks import DepthOnly, DepthPoseModel

    model = DepthPoseModel(min_depth=1.0, max_depth=1000.0, depth_output="log", attitude_input=True,
                           ground_prior=True)
    for head in model.depth_decoder.heads:          # every pixel's sigmoid 0.5
        torch.nn.init.zeros_(head.weight)
        torch.nn.init.zeros_(head.bias)
    K, pose = Intrinsics.from_fov(71.0, 64, 64).K, _look(35.0, 4.0)
    x = with_attitude(torch.rand(1, 3, 64, 64), torch.tensor(K, dtype=torch.float32)[None],
                      torch.tensor(up_in_camera(pose), dtype=torch.float32)[None])
    depth = DepthOnly(model).eval()(x)[0, 0].detach().numpy()
    want = level_ground_depth(K, pose, (64, 64), max_depth=GROUND_PRIOR_CAP) * np.sqrt(1000.0)
    assert np.allclose(depth, want, rtol=1e-4)
    assert torch.allclose(model.eval().depth(x)[0, 0], torch.from_numpy(depth), rtol=1e-5)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    from eval.raycast_scene import write_raycast_sequence
    from train.config import TrainConfig
    from train.trainer import train

    root = tmp_path_factory.mktemp("attitude")
    seq = write_raycast_sequence(root / "orbit", 5, 8, 96, 64)
    cfg = TrainConfig(data=[str(seq)], out=str(root / "run"), resolution="96x64", batch_size=2, epochs=100,
                      max_steps=3, val_fraction=0.0, val_every=1000, log_every=1000, supervision="depth",
                      attitude_input=True)
    return seq, train(cfg, log=lambda s: None)


def test_attitude_model_trains_records_and_uses_the_pose(trained):
    from render.sequence import read_sequence
    from train.checkpoint import load_checkpoint
    from train.inference import load_predictor

    seq_dir, run = trained
    record = load_checkpoint(run / "last.pt")
    assert record["attitude_input"] is True and record["ground_prior"] is True
    predictor, seq = load_predictor(run / "last.pt"), read_sequence(seq_dir)
    assert predictor.net.encoder.conv1.in_channels == 5 and predictor.net.ground_prior
    rgb, pose = seq.rgb(2), seq.frames[2].camera_to_world
    level = pose @ np.diag([1.0, -1.0, -1.0, 1.0])          # the same position, the camera turned upside down
    a, b = predictor.predict(rgb, seq.intrinsics, pose), predictor.predict(rgb, seq.intrinsics, level)
    assert not np.allclose(a, b)                              # the attitude reaches the depth
    with pytest.raises(UserError, match="attitude"):
        predictor.predict(rgb, seq.intrinsics)


def test_attitude_model_evaluates_a_posed_sequence_and_exports(trained, tmp_path):
    from eval.evaluate import evaluate, predictor_source
    from render.sequence import read_sequence
    from train.export import export_onnx
    from train.inference import OnnxPredictor, load_predictor

    seq_dir, run = trained
    seq = read_sequence(seq_dir)
    doc = evaluate([seq], predictor_source(load_predictor(run / "last.pt")))
    assert all(agg["n_images"] > 0 for agg in doc["aggregate"].values())
    onnx = OnnxPredictor(export_onnx(run / "last.pt", tmp_path / "m.onnx"))
    assert onnx.attitude_input
    pose = seq.frames[3].camera_to_world
    want = load_predictor(run / "last.pt").predict(seq.rgb(3), seq.intrinsics, pose)
    assert np.allclose(onnx.predict(seq.rgb(3), seq.intrinsics, pose), want, rtol=1e-3, atol=1e-3)


def test_predict_runs_an_attitude_model_on_drone_photos_as_on_the_posed_sequence(trained, tmp_path):
    from PIL import Image

    from render.exr import read_depth_exr
    from render.sequence import read_sequence
    from tests.test_gimbal import write_drone_photo
    from train.cli_predict import predict_folder
    from train.gimbal import gimbal_pose
    from train.inference import load_predictor

    seq_dir, run = trained
    seq, predictor = read_sequence(seq_dir), load_predictor(run / "last.pt")
    photos = tmp_path / "photos"
    photos.mkdir()
    angles = [(0.0, -40.0, 0.0), (90.0, -25.0, 3.0)]
    for k, a in enumerate(angles):
        write_drone_photo(photos / f"p{k}.jpg", seq.rgb(k), a)
    fx = seq.intrinsics.fx
    predict_folder(str(run / "last.pt"), str(photos), str(tmp_path / "out"), focal_px=fx, log=lambda s: None)
    for k, a in enumerate(angles):
        rgb = np.asarray(Image.open(photos / f"p{k}.jpg").convert("RGB"))
        want, seen = predictor.predict_seen(rgb, seq.intrinsics, gimbal_pose(a))
        assert np.allclose(read_depth_exr(tmp_path / "out" / "depth" / f"p{k}.exr")[seen], want[seen], rtol=1e-5)
    other = predictor.predict_seen(rgb, seq.intrinsics, gimbal_pose((90.0, -70.0, 3.0)))[0]
    assert not np.allclose(other[seen], want[seen], rtol=1e-3)     # the XMP's attitude is the one used
    # a sequence's own rgb/ takes the poses of its cameras.json
    predict_folder(str(run / "last.pt"), str(seq_dir / "rgb"), str(tmp_path / "out_seq"), log=lambda s: None)
    want = predictor.predict(seq.rgb(1), seq.intrinsics, seq.frames[1].camera_to_world)
    assert np.allclose(read_depth_exr(tmp_path / "out_seq" / "depth" / "000001.exr"), want, rtol=1e-5)
    # one photo without gimbal angles (and a folder of only such): one sentence naming it, nothing written
    Image.fromarray(seq.rgb(2)).save(photos / "plain.jpg")
    with pytest.raises(UserError, match="plain.jpg"):
        predict_folder(str(run / "last.pt"), str(photos), str(tmp_path / "out2"), focal_px=fx, log=lambda s: None)
    assert not (tmp_path / "out2").exists()


def test_real_frames_without_poses_are_refused(tmp_path):
    from eval.raycast_scene import write_raycast_sequence
    from train.datasets import choose_model_camera, open_source, read_training_sequence

    seq = read_training_sequence(str(write_raycast_sequence(tmp_path / "w", 3, 4, 96, 64)))
    for frame in seq.frames:
        frame.camera_to_world = None
    with pytest.raises(UserError, match="gt-real"):
        open_source(seq, choose_model_camera([seq], 96, 64), 1, 0.03, 0.0, True, attitude=True)
