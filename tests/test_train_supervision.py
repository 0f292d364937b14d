"""Supervision from exact depth and poses: the losses' algebra, augmentation of depth, K and poses checked by an
exact warp, the automatic frame offset, and the output mappings."""

import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("kornia")

from scenegen.camera import Intrinsics  # noqa: E402
from train.analytic_scene import lateral_poses, render_frame  # noqa: E402
from train.augment import augment_depth, augment_triplets, flip_relative_poses  # noqa: E402
from train.losses import photometric_error  # noqa: E402
from train.networks import DepthPoseModel, sigmoid_to_depth  # noqa: E402
from train.supervision import log_depth_loss, pose_loss, ssi_loss  # noqa: E402
from train.triplets import choose_frame_offset, median_parallax_px  # noqa: E402
from train.warp import pose_vector_to_matrix, relative_pose, warp_to_reference  # noqa: E402

pytestmark = pytest.mark.torch


def test_scale_invariant_log_loss_ignores_a_global_scale_and_metric_one_does_not():
    gen = torch.Generator().manual_seed(0)
    gt = 10 + 80 * torch.rand(2, 1, 8, 12, generator=gen)
    valid = torch.rand(2, 1, 8, 12, generator=gen) > 0.2
    noisy = gt * torch.exp(0.1 * torch.randn(gt.shape, generator=gen))
    assert float(log_depth_loss(gt, gt, valid, 1.0)) == pytest.approx(0.0, abs=1e-6)
    plain = float(log_depth_loss(noisy, gt, valid, 1.0))
    assert float(log_depth_loss(3.0 * noisy, gt, valid, 1.0)) == pytest.approx(plain, rel=1e-4)
    assert float(log_depth_loss(3.0 * gt, gt, valid, 1.0)) == pytest.approx(0.0, abs=1e-6)
    assert float(log_depth_loss(3.0 * gt, gt, valid, 0.85)) == pytest.approx(0.15 * math.log(3.0) ** 2, rel=1e-4)
    # pixels outside `valid` do not count, whatever they hold
    wild = torch.where(valid, gt, torch.full_like(gt, 1e4))
    assert float(log_depth_loss(wild, gt, valid, 0.85)) == pytest.approx(0.0, abs=1e-6)
    nothing = torch.zeros_like(valid)
    assert float(log_depth_loss(noisy, gt, nothing, 1.0)) == 0.0


def test_ssi_loss_ignores_scale_and_shift_of_disparity_and_not_structure():
    gen = torch.Generator().manual_seed(3)
    gt = 30 + 300 * torch.rand(2, 1, 16, 24, generator=gen)
    valid = torch.rand(2, 1, 16, 24, generator=gen) > 0.3
    assert float(ssi_loss(gt, gt, valid)) == pytest.approx(0.0, abs=1e-5)
    shifted = 1.0 / (3.0 / gt + 0.002)                    # disparity scaled and shifted: the same structure
    assert float(ssi_loss(shifted, gt, valid)) == pytest.approx(0.0, abs=1e-4)
    assert float(ssi_loss(10 * gt, 10 * gt, valid)) == pytest.approx(0.0, abs=1e-5)
    noisy = gt * torch.exp(0.2 * torch.randn(gt.shape, generator=gen))
    worse = gt * torch.exp(0.4 * torch.randn(gt.shape, generator=gen))
    assert 0.01 < float(ssi_loss(noisy, gt, valid)) < float(ssi_loss(worse, gt, valid))
    # only valid pixels count; an image without any is left out
    wild = torch.where(valid, gt, torch.full_like(gt, 1e-3))
    assert float(ssi_loss(wild, gt, valid)) == pytest.approx(0.0, abs=1e-4)
    assert float(ssi_loss(noisy, gt, torch.zeros_like(valid))) == 0.0
    depth = noisy.clone().requires_grad_(True)
    ssi_loss(depth, gt, valid).backward()
    assert depth.grad is not None and float(depth.grad.abs().sum()) > 0


def test_pose_loss_is_zero_for_the_truth_and_grows_with_the_error():
    gen = torch.Generator().manual_seed(1)
    truth = pose_vector_to_matrix(0.05 * torch.randn(4, 3, generator=gen), torch.randn(4, 3, generator=gen))
    assert float(pose_loss(truth, truth)) == pytest.approx(0.0, abs=1e-5)
    moved = truth.clone()
    moved[:, 0, 3] += 0.5
    assert float(pose_loss(moved, truth)) == pytest.approx(0.5, rel=1e-4)
    turned = pose_vector_to_matrix(torch.tensor([[0.0, 0.01, 0.0]]), torch.zeros(1, 3)) @ truth[:1]
    assert float(pose_loss(turned, truth[:1])) == pytest.approx(50 * 0.01, rel=0.05)


@pytest.fixture(scope="module")
def triplet():
    intr = Intrinsics.from_fov(70.0, 96, 64)
    poses = lateral_poses(3, step=0.8)
    frames = [render_frame(intr, p) for p in poses]
    images = torch.stack([torch.from_numpy(f[0]).permute(2, 0, 1).float() / 255.0 for f in frames])[None]
    return {"images": images, "depth": torch.from_numpy(frames[1][1])[None, None], "K": torch.from_numpy(intr.K)[None].float(),
            "poses": torch.from_numpy(poses).float()}


def _warp_error(images, depth, K, ref_to_right):
    warped, valid = warp_to_reference(images[:, 2], depth, K, ref_to_right)
    valid &= depth > 0
    return float(photometric_error(warped, images[:, 1], 0.15)[valid].mean()), float(valid.float().mean())


@pytest.mark.parametrize("flip", [0.0, 1.0])
def test_augmented_depth_k_and_poses_still_warp_exactly(triplet, flip):
    """Crop, scale and flip the triplet; the augmented depth, K and relative pose must still reconstruct the
    reference by warping, as well as the originals do, and clearly better than the un-flipped pose would."""
    images, depth, K, poses = triplet["images"], triplet["depth"], triplet["K"], triplet["poses"]
    ref_to_right = relative_pose(poses[1][None], poses[2][None])
    base_err, _ = _warp_error(images, depth, K, ref_to_right)
    params = torch.tensor([[6.0, 4.0, 86.0, 57.0, flip, 1.0, 1.0, 1.0, 0.0]])
    clean, _, K_aug = augment_triplets(images, K, params)
    depth_aug, valid_aug = augment_depth(depth, depth > 0, params)
    depth_aug = torch.where(valid_aug, depth_aug, torch.zeros_like(depth_aug))
    pose_aug = flip_relative_poses(ref_to_right, params[:, 4] > 0.5)
    err, valid_share = _warp_error(clean, depth_aug, K_aug, pose_aug)
    assert valid_share > 0.6
    assert err < 1.3 * base_err + 0.005, (err, base_err)
    if flip:
        wrong, _ = _warp_error(clean, depth_aug, K_aug, ref_to_right)
        assert wrong > 2.0 * err


def test_augment_depth_keeps_exact_values_and_mirrors():
    depth = torch.arange(48.0).reshape(1, 1, 6, 8) + 1.0
    valid = torch.ones_like(depth, dtype=torch.bool)
    same, _ = augment_depth(depth, valid, torch.tensor([[0.0, 0.0, 7.0, 5.0, 0.0, 1, 1, 1, 0]]))
    assert torch.equal(same, depth)
    mirrored, _ = augment_depth(depth, valid, torch.tensor([[0.0, 0.0, 7.0, 5.0, 1.0, 1, 1, 1, 0]]))
    assert torch.equal(mirrored, depth.flip(-1))
    zoomed, _ = augment_depth(depth, valid, torch.tensor([[2.0, 1.0, 5.5, 3.5, 0.0, 1, 1, 1, 0]]))
    assert set(zoomed.unique().tolist()) <= set(depth.unique().tolist())  # nearest: no blended values


def test_choose_frame_offset_reaches_the_target_parallax():
    """Sideways motion of 0.5 m a frame at 40 m median depth with fx 100 px: 1.25 px a frame. 3 % of 192 px is
    5.76 px, so the offset is 5 (6.25 px) and not 4 (5.0 px)."""
    poses = np.stack([np.eye(4)] * 30)
    poses[:, 0, 3] = 0.5 * np.arange(30)
    assert median_parallax_px(poses, 100.0, 40.0, 4) == pytest.approx(5.0)
    assert choose_frame_offset(poses, 100.0, 192, 40.0, 0.03) == 5
    assert choose_frame_offset(poses, 100.0, 192, 40.0, 0.06) == 10    # 11.5 px wanted: 9 frames give 11.25
    assert choose_frame_offset(poses, 100.0, 192, 10.0, 0.03) == 2     # nearer ground, more parallax
    assert choose_frame_offset(None, 100.0, 192, 40.0) == 1            # real photos without poses
    assert choose_frame_offset(poses[:7], 100.0, 192, 40.0) == 3       # short runs cap it at (n - 1) / 2


def test_log_output_spreads_aerial_depths_over_the_sigmoid():
    s = torch.tensor([0.0, 0.5, 1.0])
    assert torch.allclose(sigmoid_to_depth(s, 1.0, 1000.0, "log"), torch.tensor([1.0, 1000 ** 0.5, 1000.0]))
    disparity = sigmoid_to_depth(torch.tensor([0.0023]), 0.1, 100.0, "disparity")
    assert 30.0 < float(disparity) < 100.0  # the paper's mapping: 30-100 m is a sliver near s = 0
    with pytest.raises(ValueError):
        sigmoid_to_depth(s, 1.0, 10.0, "linear")


def test_triplet_pose_input_gives_two_poses_from_one_head():
    model = DepthPoseModel(pose_input="triplet").eval()
    with torch.no_grad():
        disps, poses = model(torch.rand(2, 3, 3, 64, 96))
    assert len(disps) == 4 and len(poses) == 2 and poses[0].shape == (2, 4, 4)
    assert model.pose_head.net[0].in_channels == 3 * 512


def test_supervision_max_depth_leaves_far_ground_truth_out(tmp_path):
    from eval.raycast_scene import write_raycast_sequence
    from train.datasets import choose_model_camera, open_source, read_training_sequence

    seq = read_training_sequence(str(write_raycast_sequence(tmp_path / "w", 3, 4, 96, 64)))
    camera = choose_model_camera([seq], 96, 64)
    full = open_source(seq, camera, 1, 0.03, 0.0, False, supervised=True)
    capped = open_source(seq, camera, 1, 0.03, 0.0, False, supervised=True, depth_cap=40.0)
    depth, valid = full.depth_at(1)
    near, near_valid = capped.depth_at(1)
    assert (depth[valid] >= 40.0).any() and near[near_valid].max() < 40.0
    assert np.array_equal(near_valid, valid & (depth < 40.0))
