"""The real camera: presets, auto exposure and white balance, vignetting, sensor noise, JPEG, lens distortion with
exact depth. Engine-free (numpy, a ray-cast plane); the end-to-end render test is in test_render_camera.py."""

import numpy as np
import pytest
import trimesh

from render.camera_effects import (binned_sensor, frame_gains, jpeg_roundtrip, sensor_noise, smooth_drift,
                                   vignetting_map)
from render.camera_model import CameraModel
from render.camera_options import CameraOptions, diagonal_fov_intrinsics
from render.config import RenderConfig
from render.lens_distortion import DistortedCamera, LensDistortion
from render.postfx import REC709_LUMA, display_transform
from scenegen.camera import look_at
from scenegen.errors import UserError

INTR = diagonal_fov_intrinsics(94.0, 96, 72)


def test_phantom3_preset_is_94_degrees_diagonal_and_4_by_3():
    cfg = RenderConfig(camera="phantom3", resolution="384x288")
    cfg.validate()
    k = cfg.intrinsics()
    diagonal = np.degrees(2 * np.arctan(np.hypot(384, 288) / 2 / k.fx))
    assert diagonal == pytest.approx(94.0) and k.fx == k.fy
    assert k.hfov_deg == pytest.approx(81.25, abs=0.01)
    with pytest.raises(UserError, match="4:3"):
        RenderConfig(camera="phantom3", resolution="384x224").validate()
    with pytest.raises(UserError, match="unknown --camera"):
        RenderConfig(camera="gopro").validate()


def test_effects_left_off_keep_the_fingerprint_of_earlier_renders():
    import hashlib
    import json
    from dataclasses import fields

    from scenegen.config import to_json

    cfg = RenderConfig(scene="urban", seed=3)
    d = to_json(cfg)
    d["texture_size"] = 256                 # texture_size 0 (from the frame size) is at 384x224 the side renders had
    for key in ("out", "export_mesh", "overwrite", *(f.name for f in fields(CameraOptions))):
        d.pop(key)
    d["flight"].pop("climb_to_clear")       # flight options added later, left off in the same way
    d["flight"].pop("roll_deg")
    d["world"].pop("clear_sky_strength")     # and world settings
    d["world"].pop("canopy_fill")
    d["world"].pop("crown_shading")
    assert cfg.fingerprint() == hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]
    assert RenderConfig(scene="urban", seed=3, vignetting=0.2).fingerprint() != cfg.fingerprint()
    climbing = RenderConfig(scene="urban", seed=3)
    climbing.flight.climb_to_clear = True
    assert climbing.fingerprint() != cfg.fingerprint()
    brighter = RenderConfig(scene="urban", seed=3)
    brighter.world.clear_sky_strength = [2.0, 2.0]
    assert brighter.fingerprint() != cfg.fingerprint()
    filled = RenderConfig(scene="urban", seed=3)
    filled.world.canopy_fill = True
    assert filled.fingerprint() != cfg.fingerprint()
    lit_as_one = RenderConfig(scene="urban", seed=3)
    lit_as_one.world.crown_shading = 1.0
    assert lit_as_one.fingerprint() != cfg.fingerprint()


def test_vignetting_darkens_the_corners_by_the_set_amount():
    v = vignetting_map(INTR.pixel_rays(), 0.3)
    for corner in (v[0, 0], v[0, -1], v[-1, 0], v[-1, -1]):
        assert corner == pytest.approx(0.7, abs=1e-6)
    assert v[36, 47] > 0.999 and v.max() <= 1.0
    assert v[36, 0] > v[0, 0]                           # the edge midpoint lies nearer the axis than the corner
    assert np.all(np.diff(v[36, 48:]) < 0)              # falling off towards the border


def test_auto_exposure_and_white_balance_drift_smoothly_and_are_seeded():
    times = np.arange(0, 600, 0.1)
    drift = smooth_drift(4, 1, times)
    assert abs(drift.mean()) < 0.3 and drift.std() == pytest.approx(1.0, abs=0.35)
    assert np.corrcoef(drift[:-1], drift[1:])[0, 1] > 0.95          # smooth from one frame (0.1 s) to the next
    assert np.abs(np.diff(drift)).max() < 0.1 * 2 * np.pi * 0.3 * np.sqrt(2 * 6)   # |derivative| bound of 6 waves
    a, b = frame_gains(4, 12.3, 0.5, 0.1), frame_gains(4, 12.3, 0.5, 0.1)
    assert a == b and frame_gains(5, 12.3, 0.5, 0.1) != a
    stops = np.log2([frame_gains(4, t, 0.5, 0.1).exposure for t in times[::20]])
    assert stops.std() == pytest.approx(0.5, abs=0.2)
    assert float(REC709_LUMA @ np.array(a.white_balance)) == pytest.approx(1.0)   # colour, not brightness
    assert frame_gains(4, 12.3, 0.0, 0.0).exposure == 1.0


def test_sensor_noise_is_shot_plus_read_noise_with_the_mean_kept():
    rng = np.random.default_rng(0)
    signal = np.full((200, 200, 3), 0.2, np.float32)
    full_scale, read = 5000.0, 20.0
    noisy = sensor_noise(signal, full_scale, read, rng)
    assert noisy.mean() == pytest.approx(0.2, rel=2e-3)
    expected = np.sqrt(0.2 * full_scale + read ** 2) / full_scale
    assert noisy.std() == pytest.approx(expected, rel=0.03)
    fs, rn = binned_sensor((4000, 3000), 400, 300, 4600.0, 2.5, 400.0)
    assert fs == pytest.approx(4600 * 100 * 100 / 400) and rn == pytest.approx(2.5 * 10)


def test_jpeg_quality_sets_the_loss():
    rng = np.random.default_rng(1)
    img = np.clip(rng.normal(128, 40, (48, 64, 3)), 0, 255).astype(np.uint8)
    assert jpeg_roundtrip(img, 0) is img
    err = [np.abs(jpeg_roundtrip(img, q).astype(int) - img).mean() for q in (20, 60, 95)]
    assert err[0] > err[1] > err[2] > 0


def test_with_every_effect_off_the_frame_is_the_plain_display_transform():
    cam = CameraModel(CameraOptions(), INTR, seed=0)
    rgb = np.random.default_rng(2).uniform(0, 2, (72, 96, 3)).astype(np.float32)
    depth = np.full((72, 96), 30.0, np.float32)
    out_rgb, out_depth = cam.through_lens(rgb, depth, np.eye(4))
    assert out_rgb is rgb and out_depth is depth
    np.testing.assert_array_equal(cam.develop(rgb, 0, 0.0, 1.3), display_transform(rgb, 1.3))
    assert cam.frame_record(0.0) == {} and cam.engine_intrinsics == INTR


def test_metering_exposes_every_frame_to_the_target_lightness():
    import cv2

    from render.metering import metered_exposure

    cam = CameraModel(CameraOptions(metering_lightness=50.0), INTR, seed=0)
    rng = np.random.default_rng(3)
    dark, bright = rng.uniform(0, 0.05, (72, 96, 3)), rng.uniform(0, 3.0, (72, 96, 3))
    for rgb in (dark.astype(np.float32), bright.astype(np.float32)):
        out = cam.develop(rgb, 0, 0.0, 1.0)
        lab = cv2.cvtColor(out.astype(np.float32) / 255.0, cv2.COLOR_RGB2Lab)
        assert lab[..., 0].mean() == pytest.approx(50.0, abs=0.7)            # as eval's colour statistics read it
        np.testing.assert_array_equal(out, cam.develop(rgb, 0, 0.0, 4.0))    # metering replaces --exposure
    assert metered_exposure(dark, 50.0) > 10 * metered_exposure(bright, 50.0)
    assert metered_exposure(np.zeros((8, 8, 3)), 50.0) == pytest.approx(2.0 ** 8)     # black: the range's end
    assert cam.describe()["metering"]["mean_lightness"] == 50.0 and "metering" in cam.describe()["order"]
    with pytest.raises(UserError, match="--metering-lightness"):
        RenderConfig(metering_lightness=120.0).validate()


def test_saturation_scales_chroma_about_the_luma_and_keeps_grey_and_brightness():
    import cv2

    rng = np.random.default_rng(4)
    rgb = np.concatenate([rng.uniform(0.02, 0.4, (36, 96, 3)), np.full((36, 96, 3), 0.2)]).astype(np.float32)
    plain = CameraModel(CameraOptions(), INTR, seed=0).develop(rgb, 0, 0.0, 1.0)
    vivid_cam = CameraModel(CameraOptions(saturation=1.3), INTR, seed=0)
    vivid = vivid_cam.develop(rgb, 0, 0.0, 1.0)
    lab = [cv2.cvtColor(x.astype(np.float32) / 255.0, cv2.COLOR_RGB2Lab) for x in (plain, vivid)]
    chroma = [np.hypot(x[:36, ..., 1], x[:36, ..., 2]).mean() for x in lab]
    assert chroma[1] / chroma[0] == pytest.approx(1.3, abs=0.08)                 # as eval's statistics read it
    assert abs(lab[1][:36, ..., 0].mean() - lab[0][:36, ..., 0].mean()) < 1.0      # brightness kept
    np.testing.assert_array_equal(vivid[36:], plain[36:])                         # grey stays grey
    assert vivid_cam.describe()["saturation"] == 1.3 and "saturation" in vivid_cam.describe()["order"]
    assert CameraModel(CameraOptions(), INTR, seed=0).describe()["saturation"] is None
    assert RenderConfig(saturation=1.0).fingerprint() == RenderConfig().fingerprint()
    assert RenderConfig(saturation=1.3).fingerprint() != RenderConfig().fingerprint()
    with pytest.raises(UserError, match="--saturation"):
        RenderConfig(saturation=-0.5).validate()


def test_lens_rays_round_trip_through_the_distortion_model():
    lens = LensDistortion(-0.22, 0.06, 0.002, -0.001)
    rays = lens.pixel_rays(INTR)
    xd, yd = lens.distort_normalised(rays[..., 0], rays[..., 1])
    u, v = np.meshgrid(np.arange(96.0), np.arange(72.0))
    assert np.abs(INTR.fx * xd + INTR.cx - u).max() < 1e-9
    assert np.abs(INTR.fy * yd + INTR.cy - v).max() < 1e-9
    np.testing.assert_allclose(LensDistortion().pixel_rays(INTR), INTR.pixel_rays(), atol=1e-12)
    assert np.abs(rays[0, 0, :2]).max() > np.abs(INTR.pixel_rays()[0, 0, :2]).max()   # barrel: corners see wider
    with pytest.raises(UserError, match="folds the image"):
        LensDistortion(-1.5, 0.0, 0.0, 0.0).pixel_rays(INTR)


class _Plane:
    """A SceneSpec stand-in: a ground plane z = 0, 2 km wide."""

    def merged_mesh(self):
        return trimesh.Trimesh([[-1e3, -1e3, 0], [1e3, -1e3, 0], [1e3, 1e3, 0], [-1e3, 1e3, 0]], [[0, 1, 2], [0, 2, 3]])


def test_distorted_depth_is_the_exact_depth_of_each_distorted_pixels_ray():
    lens = LensDistortion(-0.18, 0.03, 0.001, 0.0005)
    cam = DistortedCamera(INTR, lens, _Plane())
    pose = look_at([5.0, -3.0, 40.0], [20.0, 30.0, 0.0])
    depth = cam.depth(pose)
    # Analytic: the point C + t R r (r with z = 1) lies on z = 0 at t = -C_z / (R r)_z, and t is the planar depth.
    world_dirs = cam.rays @ pose[:3, :3].T
    expected = np.where(world_dirs[..., 2] < 0, -pose[2, 3] / world_dirs[..., 2], np.inf)
    hit = np.isfinite(expected)
    assert hit.mean() > 0.5
    np.testing.assert_allclose(depth[hit], expected[hit], rtol=1e-5)
    assert np.all(np.isinf(depth[~hit]))


def test_distorted_rgb_samples_the_pinhole_canvas_along_each_pixels_ray():
    lens = LensDistortion(-0.2, 0.04, 0.0, 0.0)
    cam = DistortedCamera(INTR, lens)
    c = cam.canvas
    # A canvas whose value is the ray's x (and y) slope: bilinear sampling of a linear field is exact.
    canvas_rays = c.pixel_rays()
    image = np.stack([canvas_rays[..., 0], canvas_rays[..., 1], np.ones(canvas_rays.shape[:2])], -1)
    out = cam.resample(image)
    np.testing.assert_allclose(out[..., 0], cam.rays[..., 0], atol=1e-5)
    np.testing.assert_allclose(out[..., 1], cam.rays[..., 1], atol=1e-5)
    assert c.width > INTR.width and c.height > INTR.height   # barrel distortion needs a wider canvas
    assert c.fx == INTR.fx


def test_camera_model_records_and_describes_what_it_applies():
    opts = CameraOptions(camera="phantom3", auto_exposure=0.3, vignetting=0.25, sensor_noise=True, iso=1600,
                         distortion=[-0.1, 0.01, 0.0, 0.0], jpeg_quality=80)
    cam = CameraModel(opts, INTR, seed=7, spec=_Plane())
    d = cam.describe()
    assert d["distortion"]["k1"] == -0.1 and d["vignetting"]["corner_light_loss"] == 0.25
    assert d["sensor_noise"]["iso"] == 1600 and d["jpeg"]["quality"] == 80 and d["diagonal_fov_deg"] == pytest.approx(94)
    assert set(cam.frame_record(1.0)) == {"exposure_gain", "white_balance_gains"}
    rgb = np.full((cam.engine_intrinsics.height, cam.engine_intrinsics.width, 3), 0.3, np.float32)
    lin, _ = cam.through_lens(rgb, np.full(rgb.shape[:2], 10.0, np.float32), look_at([0, 0, 30.0], [1, 1, 0]))
    a, b = cam.develop(lin, 3, 1.0, 1.0), cam.develop(lin, 3, 1.0, 1.0)
    np.testing.assert_array_equal(a, b)                                     # seeded: the same frame twice
    assert not np.array_equal(a, cam.develop(lin, 4, 1.0, 1.0))             # other noise in another frame
