"""Camera-aware inference (train/model_camera.py, train/inference.py): an image of any camera is brought to the
model's angular resolution and aspect, never squashed, and the depth comes back onto the input's own pixels."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from eval.raycast_scene import SolidTexture, box_world, raycast_frame  # noqa: E402
from scenegen.camera import Intrinsics, look_at  # noqa: E402
from train.inference import CameraAwarePredictor, DepthPredictor  # noqa: E402
from train.model_camera import (ModelCamera, canvas_intrinsics, depth_to_input, place_depth, place_images,  # noqa: E402
                                place_rgb, placement)
from train.networks import DepthPoseModel  # noqa: E402


class RayNetwork(CameraAwarePredictor):
    """An ideal camera-aware 'network': its depth at a canvas pixel is a smooth function of that pixel's ray, as a
    network that learnt the row-to-depth ramp of its camera would give. Whatever the input's camera, the depth
    mapped back to an input pixel must then depend on that pixel's ray alone."""

    def __init__(self, camera: ModelCamera, squash: bool = False):
        self.camera = None if squash else camera
        self.model_camera = camera
        self.resolution = (camera.width, camera.height)

    def _depth(self, canvas: torch.Tensor) -> torch.Tensor:
        c = self.model_camera.intrinsics()
        v, u = torch.meshgrid(torch.arange(c.height, dtype=torch.float32), torch.arange(c.width, dtype=torch.float32),
                              indexing="ij")
        x, y = (u - c.cx) / c.fx, (v - c.cy) / c.fy
        return (20.0 + 10.0 * y + 4.0 * x ** 2)[None, None].expand(canvas.shape[0], 1, -1, -1)


def ray_of(intr: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    rays = intr.pixel_rays()
    return rays[..., 0], rays[..., 1]


def test_same_camera_is_the_identity():
    cam = ModelCamera.from_hfov(70.0, 128, 64)
    p = placement(cam.intrinsics(), cam)
    assert (p.rw, p.rh, p.left, p.top) == (128, 64, 0, 0)
    x = torch.rand(2, 3, 64, 128)
    assert torch.equal(place_images(x, p), x)
    depth, seen = depth_to_input(x[:, :1], p)
    torch.testing.assert_close(depth, x[:, :1])
    assert bool(seen.all())


def test_a_4x3_image_in_a_2x1_model_is_cropped_not_squashed():
    cam = ModelCamera.from_hfov(70.0, 128, 64)
    image = Intrinsics.from_fov(70.0, 256, 192)          # same field of view across the width, taller
    p = placement(image, cam)
    assert not p.squashes and (p.rw, p.rh) == (128, 96) and (p.left, p.top) == (0, 16)
    assert p.fills_canvas() and not p.covers_input()
    k = canvas_intrinsics(image, p)
    assert abs(k.fx - cam.fx) < 1e-9 and abs(k.fy - cam.fy) < 1e-9
    assert abs(k.cx - (128 - 1) / 2) < 1e-9 and abs(k.cy - (64 - 1) / 2) < 1e-9
    depth, seen = depth_to_input(torch.ones(1, 1, 64, 128), p)
    rows = seen[0, 0].any(dim=1).numpy()
    assert rows[64:128].all() and not rows[:30].any() and not rows[-30:].any()   # the central band only
    assert bool(seen[0, 0, 64:128].all())                                      # every pixel of that band


def test_a_narrow_image_is_padded_and_the_padding_is_never_seen():
    cam = ModelCamera.from_hfov(80.0, 128, 64)
    image = Intrinsics.from_fov(40.0, 128, 64)
    p = placement(image, cam)
    assert p.covers_input() and not p.fills_canvas() and p.left < 0 and p.top < 0
    x = torch.rand(1, 3, 64, 128)
    canvas = place_images(x, p)
    assert canvas.shape == (1, 3, 64, 128)
    depth, seen = depth_to_input(canvas[:, :1], p)
    assert bool(seen.all())
    rgb = (np.random.default_rng(0).random((64, 128, 3)) * 255).astype(np.uint8)
    d, v = place_depth(np.full((64, 128), 7.0, np.float32), np.ones((64, 128), bool), p)
    assert v.sum() == p.rw * p.rh and np.all(d[v] == 7.0)                      # padding is invalid depth
    assert place_rgb(rgb, p).shape == (64, 128, 3)


def test_training_placement_covers_the_canvas():
    cam = ModelCamera.from_hfov(70.0, 128, 96)
    for image in (Intrinsics.from_fov(40.0, 128, 96), Intrinsics.from_fov(100.0, 200, 100),
                  Intrinsics.from_fov(70.0, 512, 384)):
        p = placement(image, cam, cover=True)
        assert p.fills_canvas() and not p.squashes, (image, p)


def test_depth_comes_back_onto_the_input_pixels():
    """A 'network' that returns its input's red channel as depth: mapped back, every seen input pixel gets its own
    red value (up to the resampling blur), whatever the scale and crop."""
    class Echo(CameraAwarePredictor):
        def __init__(self, camera):
            self.camera, self.resolution = camera, (camera.width, camera.height)

        def _depth(self, canvas):
            return canvas[:, :1] * 100.0 + 1.0

    yy, xx = np.meshgrid(np.linspace(0, 1, 150), np.linspace(0, 1, 200), indexing="ij")
    smooth = (0.5 + 0.4 * np.sin(6 * xx) * np.cos(4 * yy))
    rgb = (np.repeat(smooth[..., None], 3, axis=2) * 255).astype(np.uint8)
    intr = Intrinsics.from_fov(75.0, 200, 150)
    echo = Echo(ModelCamera.from_hfov(60.0, 128, 64))
    depth, seen = echo.predict_seen(rgb, intr)
    assert seen.any() and not seen.all()
    want = rgb[..., 0].astype(np.float32) / 255.0 * 100.0 + 1.0
    assert np.abs(depth - want)[seen].max() < 2.0


def test_central_region_of_a_4x3_image_matches_its_central_crop():
    """The issue's test with a real network: a 4:3 image through a 2:1 model gives, on its central region, the
    depth that its central 2:1 crop gives."""
    torch.manual_seed(0)
    predictor = DepthPredictor(DepthPoseModel(), (128, 64), camera=ModelCamera.from_hfov(70.0, 128, 64))
    rng = np.random.default_rng(1)
    mesh, texture = box_world(rng), SolidTexture(rng)
    intr = Intrinsics.from_fov(70.0, 256, 192)
    pose = look_at([60.0, -20.0, 40.0], [0.0, 0.0, 0.0])
    rgb, _ = raycast_frame(mesh, texture, intr, pose)
    full, seen = predictor.predict_seen(rgb, intr)
    band = slice(32, 160)                                  # the central 2:1 band of the 4:3 image
    crop_intr = intr.cropped(0, 32, 256, 128)
    crop, crop_seen = predictor.predict_seen(np.ascontiguousarray(rgb[band]), crop_intr)
    assert crop_seen.all() and seen[band].all() and not seen[:20].any()
    rel = np.abs(full[band] - crop) / crop
    assert np.median(rel) < 1e-3 and rel.max() < 0.05
    legacy = DepthPredictor(DepthPoseModel(), (128, 64), camera=None)     # a checkpoint without a camera
    assert legacy.placement_for(256, 192).squashes


def test_the_same_world_at_50_and_80_degrees_gives_consistent_depth():
    """Two renders of one world from one pose, at 50 and at 80 degrees: every ray both images see gets the same
    depth from a camera-aware model; squashing each image into the model's size does not."""
    cam = ModelCamera.from_hfov(65.0, 128, 96)
    rng = np.random.default_rng(2)
    mesh, texture = box_world(rng), SolidTexture(rng)
    pose = look_at([50.0, 30.0, 45.0], [0.0, 0.0, 0.0])
    narrow, wide = Intrinsics.from_fov(50.0, 160, 120), Intrinsics.from_fov(80.0, 160, 120)
    images = {k: raycast_frame(mesh, texture, intr, pose)[0] for k, intr in (("narrow", narrow), ("wide", wide))}

    def disagreement(net) -> float:
        d_n, seen_n = net.predict_seen(images["narrow"], narrow)
        d_w, seen_w = net.predict_seen(images["wide"], wide)
        # every narrow pixel's ray, looked up in the wide image (bilinear on its pixel grid)
        x, y = ray_of(narrow)
        u, v = x * wide.fx + wide.cx, y * wide.fy + wide.cy
        from scipy.ndimage import map_coordinates

        looked_up = map_coordinates(d_w, [v, u], order=1)
        both = seen_n & (map_coordinates(seen_w.astype(float), [v, u], order=0) > 0.5)
        assert both.mean() > 0.5
        return float(np.max(np.abs(d_n - looked_up)[both] / looked_up[both]))

    assert disagreement(RayNetwork(cam)) < 0.01
    assert disagreement(RayNetwork(cam, squash=True)) > 0.05


def test_flip_averaged_depth_is_mirror_equivariant():
    """With test-time flip averaging, the depth of a mirrored image is exactly the mirrored depth of the image (a
    plain network's is not), and each pixel's depth is the geometric mean of the plain depths of the image and of
    its mirror image, mirrored back."""
    torch.manual_seed(0)
    cam = ModelCamera.from_hfov(70.0, 128, 64)
    predictor = DepthPredictor(DepthPoseModel(), (128, 64), camera=cam)
    rng = np.random.default_rng(3)
    mesh, texture = box_world(rng), SolidTexture(rng)
    intr = cam.intrinsics()
    rgb, _ = raycast_frame(mesh, texture, intr, look_at([40.0, -30.0, 35.0], [5.0, 0.0, 0.0]))
    mirror = np.ascontiguousarray(rgb[:, ::-1])
    plain, plain_mirror = predictor.predict(rgb, intr), predictor.predict(mirror, intr)
    assert np.max(np.abs(plain_mirror[:, ::-1] - plain) / plain) > 1e-3       # the untrained net is not symmetric
    predictor.flip_average = True
    averaged, averaged_mirror = predictor.predict(rgb, intr), predictor.predict(mirror, intr)
    np.testing.assert_allclose(averaged_mirror[:, ::-1], averaged, rtol=1e-6)
    np.testing.assert_allclose(averaged, np.sqrt(plain * plain_mirror[:, ::-1]), rtol=1e-4)
