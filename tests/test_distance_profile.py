"""The colour-by-distance profile (eval/realism/distance_profile.py) on a sequence with a known answer: two colours at
two distances land in their own bins with their own L* and chroma (and no detail: each half is one colour), masked
pixels count nowhere; detail is measured at one scale whatever an image's own size; and the sky and weather of a
rendered sequence read back from its meta.json."""

import json

import numpy as np
import pytest

from eval.realism.distance_profile import distance_profile, lightness_detail
from eval.realism.inputs import haze_distance_of, sequence_folders, under_clear_sky
from eval.realism.statistics import lab_pixels
from render.sequence import SequenceWriter
from scenegen.camera import Intrinsics
from scenegen.errors import UserError

W, H = 32, 24
GREEN, GREY = (60, 140, 40), (170, 170, 170)


def write_two_distance_sequence(folder, frames=2):
    """Left half green at 150 m, right half grey at 600 m (along the ray), the bottom row masked out and red."""
    intr = Intrinsics.from_fov(60.0, W, H)
    u, v = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    along_ray = np.sqrt(1.0 + ((u - intr.cx) / intr.fx) ** 2 + ((v - intr.cy) / intr.fy) ** 2)
    left = u < W / 2
    depth = (np.where(left, 150.0, 600.0) / along_ray).astype(np.float32)        # planar depth of those ray lengths
    rgb = np.where(left[..., None], np.array(GREEN, np.uint8), np.array(GREY, np.uint8)).astype(np.uint8)
    mask = np.ones((H, W), bool)
    mask[-1] = False
    rgb[-1] = (255, 0, 0)
    writer = SequenceWriter(folder, intr, 1000.0, {"kind": "test"})
    for i in range(frames):
        writer.write_frame(writer.record_for(i, np.eye(4), float(i)), rgb, depth, mask)
    writer.finish()
    return folder


def test_each_colour_lands_in_the_bin_of_its_distance(tmp_path):
    rows = distance_profile([write_two_distance_sequence(tmp_path / "seq")])
    by_bin = {(r["from_m"], r["to_m"]): r for r in rows}
    near, far = by_bin[(100.0, 200.0)], by_bin[(400.0, 800.0)]
    half = 2 * (H - 1) * W // 2                                   # two frames, the masked row left out
    assert near["pixels"] == far["pixels"] == half
    green, grey = (lab_pixels(np.array([[c]], np.uint8))[0, 0] for c in (GREEN, GREY))
    assert near["L"] == pytest.approx(green[0], abs=0.01) and far["L"] == pytest.approx(grey[0], abs=0.01)
    assert near["chroma"] == pytest.approx(np.hypot(green[1], green[2]), abs=0.01)
    assert far["chroma"] < 1.0 and near["a"] < -20.0                # the grey has no colour, the green is green
    assert near["detail"] < 0.5 and far["detail"] < 0.5             # only the seam between the halves has a gradient
    assert all(r["pixels"] == 0 and r["L"] is None for k, r in by_bin.items() if k not in ((100.0, 200.0), (400.0, 800.0)))


def test_detail_is_the_lightness_gradient_at_the_chosen_width():
    """A ramp rising 2 L* a pixel at 64 px across reads 2 at width 64 whether it is sampled at 64 or 256 pixels, and a
    ramp along the rows reads the same; 256 px read at their own width give the finer sampling's 0.5."""
    for w in (64, 256):
        x = (np.arange(w) + 0.5) * 64 / w
        ramp = np.tile(2.0 * x, (w // 2, 1))
        inner = (slice(w // 8, -w // 8), slice(w // 8, -w // 8))          # Sobel's border rows left out
        assert lightness_detail(ramp, 64)[inner] == pytest.approx(2.0, rel=1e-3)
        assert lightness_detail(np.ascontiguousarray(ramp[:, : w // 2].T), 32)[inner] == pytest.approx(2.0, rel=1e-3)
    assert lightness_detail(ramp, 256)[inner] == pytest.approx(0.5, rel=1e-3)


def test_sky_and_weather_of_a_rendered_sequence(tmp_path):
    folder = write_two_distance_sequence(tmp_path / "seq", frames=1)
    meta = {"sky": {"kind": "clear"}, "weather": {"haze_distance_m": 7000.0, "rain": False}}
    (folder / "meta.json").write_text(json.dumps(meta))
    assert under_clear_sky(folder) and haze_distance_of(folder) == 7000.0
    meta["weather"]["rain"] = True
    (folder / "meta.json").write_text(json.dumps(meta))
    assert not under_clear_sky(folder)
    assert sequence_folders([tmp_path]) == [folder] == sequence_folders([folder])
    (folder / "meta.json").write_text(json.dumps({"kind": "real"}))
    with pytest.raises(UserError, match="has no sky and weather"):
        under_clear_sky(folder)
    with pytest.raises(UserError, match="is not a folder of sequences"):
        sequence_folders([tmp_path / "nothing"])
    with pytest.raises(UserError, match="no sequence folder"):
        sequence_folders([folder / "rgb"])
