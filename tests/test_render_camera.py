"""The real camera end to end through `scenegen render` (Cycles, tiny): effects leave depth and poses unchanged,
are recorded in meta.json and cameras.json, and with lens distortion the depth is that of a ray cast through each
distorted pixel's ray of the exported scene.glb."""

import json

import numpy as np
import pytest

from render.lens_distortion import LensDistortion
from render.mesh_export import load_glb_mesh
from render.raycast import cast_camera_rays
from render.sequence import read_sequence
from scenegen.cli import main

pytestmark = [pytest.mark.blender, pytest.mark.slow]
pytest.importorskip("bpy")

BASE = ["render", "--camera", "phantom3", "--resolution", "64x48", "--samples", "1", "--frames", "3", "--seed", "2"]
EFFECTS = ["--auto-exposure", "0.5", "--auto-white-balance", "0.1", "--vignetting", "0.4", "--sensor-noise",
           "--iso", "3200", "--jpeg-quality", "60"]
LENS = [-0.15, 0.03, 0.001, -0.0005]
METERED_L = 40.0


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    root = tmp_path_factory.mktemp("camera")
    out = {"plain": root / "plain", "effects": root / "effects", "lens": root / "lens", "metered": root / "metered"}
    assert main(BASE + ["--out", str(out["plain"])]) == 0
    assert main(BASE + EFFECTS + ["--out", str(out["effects"])]) == 0
    assert main(BASE + ["--distortion", *map(str, LENS), "--export-mesh", "--out", str(out["lens"])]) == 0
    assert main(BASE + ["--metering-lightness", str(METERED_L), "--out", str(out["metered"])]) == 0
    return out


def _mean_lightness(rgb: np.ndarray) -> float:
    import cv2

    return float(cv2.cvtColor(rgb.astype(np.float32) / 255.0, cv2.COLOR_RGB2Lab)[..., 0].mean())


def test_metered_frames_have_the_asked_brightness_and_the_same_depth(renders):
    plain, metered = read_sequence(renders["plain"]), read_sequence(renders["metered"])
    for i in range(len(plain)):
        np.testing.assert_array_equal(plain.depth(i), metered.depth(i))
        assert _mean_lightness(metered.rgb(i)) == pytest.approx(METERED_L, abs=1.0)
        assert abs(_mean_lightness(plain.rgb(i)) - METERED_L) > 3.0        # the fixed exposure gives another
    assert json.loads((renders["metered"] / "meta.json").read_text())["camera"]["metering"]["mean_lightness"] == METERED_L


def test_effects_leave_depth_and_poses_unchanged_and_change_the_pixels(renders):
    plain, fx = read_sequence(renders["plain"]), read_sequence(renders["effects"])
    np.testing.assert_array_equal(plain.poses(), fx.poses())
    assert plain.intrinsics == fx.intrinsics
    for i in range(len(plain)):
        np.testing.assert_array_equal(plain.depth(i), fx.depth(i))
        np.testing.assert_array_equal(plain.mask(i), fx.mask(i))
        assert np.abs(plain.rgb(i).astype(int) - fx.rgb(i)).mean() > 2
    # Vignetting: the corners lose more than the centre relative to the plain frame.
    ratio = fx.rgb(0).astype(float).mean(-1) / np.maximum(plain.rgb(0).astype(float).mean(-1), 1)
    assert ratio[:6, :6].mean() < ratio[20:28, 28:36].mean()


def test_effects_are_recorded_in_meta_and_cameras(renders):
    meta = json.loads((renders["effects"] / "meta.json").read_text())
    cam = meta["camera"]
    assert cam["preset"] == "phantom3" and cam["diagonal_fov_deg"] == pytest.approx(94.0)
    assert cam["vignetting"]["corner_light_loss"] == 0.4 and cam["jpeg"]["quality"] == 60
    assert cam["sensor_noise"]["iso"] == 3200 and cam["auto_exposure"]["stops_std"] == 0.5
    assert meta["config"]["jpeg_quality"] == 60
    frames = json.loads((renders["effects"] / "cameras.json").read_text())["frames"]
    gains = [f["exposure_gain"] for f in frames]
    assert len(set(gains)) == 3 and all(len(f["white_balance_gains"]) == 3 for f in frames)
    plain = json.loads((renders["plain"] / "meta.json").read_text())["camera"]
    assert plain["vignetting"] is None and plain["jpeg"] is None and plain["distortion"] is None


def test_distorted_depth_is_the_ray_cast_through_each_distorted_pixel(renders):
    seq = read_sequence(renders["lens"])
    cams = json.loads((renders["lens"] / "cameras.json").read_text())
    tf = json.loads((renders["lens"] / "transforms.json").read_text())
    assert [cams["distortion"][k] for k in ("k1", "k2", "p1", "p2")] == LENS
    assert tf["camera_model"] == "OPENCV" and [tf[k] for k in ("k1", "k2", "p1", "p2")] == LENS
    mesh = load_glb_mesh(renders["lens"] / "scene.glb")
    rays = LensDistortion(*LENS).pixel_rays(seq.intrinsics)
    for i in range(len(seq)):
        oracle = cast_camera_rays(mesh, rays, seq.poses()[i])[0]
        valid = seq.mask(i)
        assert valid.mean() > 0.3
        np.testing.assert_array_equal(valid, np.isfinite(oracle) & (oracle < seq.max_depth))
        np.testing.assert_allclose(seq.depth(i)[valid], oracle[valid], rtol=1e-5, atol=1e-4)
    # The distorted frame differs from the pinhole one of the same flight, while the poses are the same.
    plain = read_sequence(renders["plain"])
    np.testing.assert_array_equal(plain.poses(), seq.poses())
    assert not np.array_equal(plain.depth(0), seq.depth(0))
