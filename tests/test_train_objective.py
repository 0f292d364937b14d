"""The batched objective (every scale and matching image in one warp) equals the plain loop over scales and
images it replaces, in value and in gradient; the batched SSIM equals SSIM of repeated targets."""

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("kornia")

import torch.nn.functional as F  # noqa: E402

from train.losses import masked_mean, min_reprojection, photometric_error, smoothness, ssim_3x3  # noqa: E402
from train.networks import DepthPoseModel, disparity_to_depth  # noqa: E402
from train.objective import ObjectiveSettings, training_loss  # noqa: E402
from train.warp import warp_to_reference  # noqa: E402

pytestmark = pytest.mark.torch


def _looped_loss(model, images, K, settings):
    """The objective written the obvious way: for each scale, for each matching image."""
    disps, poses = model(images)
    H, W = images.shape[-2:]
    ref, photo, smooth = images[:, 1], [], []
    for s, disp in enumerate(disps):
        full = F.interpolate(disp, size=(H, W), mode="bilinear", align_corners=False) if s else disp
        depth = disparity_to_depth(full, model.min_depth, model.max_depth)
        errors, valids = [], []
        for j, pose in zip((0, 2), poses):
            warped, valid = warp_to_reference(images[:, j], depth, K, pose)
            errors.append(photometric_error(warped, ref, settings.ssim_alpha))
            valids.append(valid)
        best, any_valid = min_reprojection(errors, valids)
        photo.append(masked_mean(best, any_valid))
        smooth.append(smoothness(disp, ref) / 2 ** s)
    return torch.stack(photo).mean() + settings.smoothness * torch.stack(smooth).mean()


def test_batched_objective_equals_the_loop():
    torch.manual_seed(0)
    model = DepthPoseModel().eval()  # eval: batch norm does not depend on how the batch is arranged
    B, H, W = 2, 64, 96
    images = torch.rand(B, 3, 3, H, W)
    K = torch.tensor([[80.0, 0, 47.5], [0, 80.0, 31.5], [0, 0, 1]]).repeat(B, 1, 1)
    with torch.no_grad():  # poses that move part of each image out of the frame
        model.pose_head.net[-1].bias.copy_(torch.tensor([0.0, 2.0, 0.0, 3.0, 0.0, 0.5]))  # ~13 % leave
    settings = ObjectiveSettings()
    batched = training_loss(model, {"images": images * 255.0, "K": K}, settings, "cpu", augment=False)["loss"]
    grad_batched = torch.autograd.grad(batched, model.depth_decoder.heads[0].weight)[0]
    looped = _looped_loss(model, images, K, settings)
    grad_looped = torch.autograd.grad(looped, model.depth_decoder.heads[0].weight)[0]
    assert float(batched.detach()) == pytest.approx(float(looped.detach()), rel=1e-6)
    assert torch.allclose(grad_batched, grad_looped, rtol=1e-3, atol=1e-4 * float(grad_looped.abs().max()))


def test_ssim_of_several_batches_against_one_target():
    x, y = torch.rand(6, 3, 20, 24), torch.rand(2, 3, 20, 24)
    assert torch.allclose(ssim_3x3(x, y), ssim_3x3(x, y.repeat(3, 1, 1, 1)), atol=1e-6)
    assert torch.allclose(photometric_error(x, y, 0.85), photometric_error(x, y.repeat(3, 1, 1, 1), 0.85), atol=1e-6)
    with pytest.raises(ValueError, match="multiple"):
        ssim_3x3(torch.rand(5, 3, 8, 8), y[:, :, :8, :8])


def test_box_mean_equals_average_pooling():
    from train.losses import box_mean_3x3

    x = torch.rand(2, 3, 17, 23)
    assert torch.allclose(box_mean_3x3(x), F.avg_pool2d(x, 3, 1), atol=1e-6)
