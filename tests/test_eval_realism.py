"""Realism measures on inputs with a known answer: identical sets give the floor, a colour shift a larger
distance, a classifier stays near 0.5 on identical sets and near 1 on trivially different ones; the scale
matching, folds and the command's output."""

import json

import numpy as np
import pytest

from eval.realism.classifier import ClassifierSettings, two_sample_accuracy
from eval.realism.crops import CropSettings, block_folds, common_pixels_per_radian, resample_to_scale
from eval.realism.fwd import fwd
from eval.realism.inputs import ImageRef
from eval.realism.measure import RealismSettings, measure_realism
from eval.realism.statistics import compare, summarise
from render.camera_effects import jpeg_roundtrip
from render.sequence import SequenceWriter
from scenegen.camera import Intrinsics
from scenegen.cli import main
from scenegen.errors import UserError

pytestmark = pytest.mark.torch
pytest.importorskip("torch")
pytest.importorskip("pytorchfwd")

W, H = 160, 120


def pink_noise_image(rng: np.random.Generator, w: int = W, h: int = H) -> np.ndarray:
    """(h, w, 3) uint8 with a natural-image-like 1/f amplitude spectrum and a random tint."""
    fy, fx = np.meshgrid(np.fft.fftfreq(h), np.fft.fftfreq(w), indexing="ij")
    amplitude = 1.0 / np.maximum(np.hypot(fx, fy), 1.0 / max(w, h))
    out = []
    for _ in range(3):
        phase = np.exp(2j * np.pi * rng.uniform(size=(h, w)))
        field = np.real(np.fft.ifft2(amplitude * phase))
        out.append((field - field.mean()) / field.std())
    base = np.stack(out, -1)
    tint = rng.uniform([90, 100, 70], [130, 140, 110])
    return np.clip(tint + 28.0 * base, 0, 255).astype(np.uint8)


def write_sequence(folder, images, hfov_deg=60.0):
    h, w = images[0].shape[:2]
    writer = SequenceWriter(folder, Intrinsics.from_fov(hfov_deg, w, h), None, {"kind": "test"})
    for i, img in enumerate(images):
        writer.write_frame(writer.record_for(i, np.eye(4), float(i), with_depth=False), img)
    writer.finish()
    return folder


@pytest.fixture(scope="module")
def sets(tmp_path_factory):
    root = tmp_path_factory.mktemp("realism")
    rng = np.random.default_rng(5)
    images = [pink_noise_image(rng) for _ in range(16)]
    shifted = [np.clip(img.astype(int) + [40, -25, 30], 0, 255).astype(np.uint8) for img in images]
    import cv2

    doubled = [cv2.resize(img, (2 * W, 2 * H), interpolation=cv2.INTER_CUBIC) for img in images]
    return {"real": [write_sequence(root / "real-a", images[:8]), write_sequence(root / "real-b", images[8:])],
            "shifted": [write_sequence(root / "shifted", shifted)],
            "doubled": [write_sequence(root / "doubled", doubled)]}


FAST = RealismSettings(crop=CropSettings(size=32, per_image=12, block_frames=2),
                       classifier=ClassifierSettings(steps=120), seeds=2)


def test_identical_sets_give_the_floor_and_a_colour_shift_does_not(sets):
    same, _ = measure_realism(sets["real"], sets["real"], FAST, log=lambda m: None)
    shifted, _ = measure_realism(sets["shifted"], sets["real"], FAST, log=lambda m: None)
    print(same["fwd"], same["fwd_floor"], shifted["fwd"], shifted["fwd_floor"])
    assert same["fwd"] < 1.5 * same["fwd_floor"]
    assert shifted["fwd"] > 5 * shifted["fwd_floor"]
    assert shifted["fwd_floor"] == pytest.approx(same["fwd_floor"], rel=0.2)   # the floor is the real set's own
    assert abs(same["classifier_accuracy"] - 0.5) < 0.12
    assert shifted["classifier_accuracy"] > 0.9
    assert abs(shifted["classifier_floor"] - 0.5) < 0.12
    table = shifted["statistics_table"]
    assert table["colour_lab"]["distance"] > 3 * table["colour_lab"]["floor"]
    assert same["statistics_table"]["colour_lab"]["distance"] < 2 * same["statistics_table"]["colour_lab"]["floor"] + 0.02
    for key in ("fwd_std", "classifier_accuracy_std", "fwd_floor_per_seed", "classifier_floor_per_seed"):
        assert key in same


def test_the_same_view_at_twice_the_resolution_is_matched_by_scale(sets):
    """Frames of twice the size and focal length show the same angles: resampled to one pixels-per-radian they
    are as close to the originals as the floor (without the scale matching a 64 px crop would see half the view)."""
    doc, prepared = measure_realism(sets["doubled"], sets["real"], FAST, log=lambda m: None)
    assert prepared.synthetic[0].shape == prepared.real[0].shape
    assert doc["settings"]["pixels_per_radian_used"] == pytest.approx(Intrinsics.from_fov(60.0, W, H).fx)
    assert doc["fwd"] < 1.5 * doc["fwd_floor"]


def test_classifier_near_chance_on_identical_and_near_one_on_trivially_different_crops():
    rng = np.random.default_rng(0)

    def crops(n, noise):
        base = rng.normal(120, 20, (n, 32, 32, 3))
        return np.clip(base + rng.normal(0, noise, base.shape), 0, 255).astype(np.uint8)

    fast = ClassifierSettings(steps=150)
    same = two_sample_accuracy(crops(300, 5), crops(300, 5), crops(200, 5), crops(200, 5), 0, fast)
    different = two_sample_accuracy(crops(300, 5), crops(300, 40), crops(200, 5), crops(200, 40), 0, fast)
    assert abs(same["accuracy"] - 0.5) < 0.1
    assert different["accuracy"] > 0.95


def test_views_keep_one_property_of_each_crop_and_remove_the_others():
    """The views of bench/realism_tells.py: grey keeps luma, structure forgets a crop's brightness, contrast and
    cast, the colour histogram keeps each crop's colours and loses their places, coarse and fine detail split a
    crop into what a 2 px blur keeps and what it removes."""
    from eval.realism.views import VIEWS, coarse, colour_histogram, fine_detail, grey, structure

    rng = np.random.default_rng(5)
    crops = np.stack([pink_noise_image(rng, 32, 32) for _ in range(6)])
    for name, view in VIEWS.items():
        if view is not None:
            out = view(crops)
            assert out.shape == crops.shape and out.dtype == np.uint8, name
    g = grey(crops)
    assert (g[..., 0] == g[..., 1]).all() and (g[..., 1] == g[..., 2]).all()
    flat = np.full((1, 8, 8, 3), (200, 100, 50), np.uint8)
    assert abs(int(grey(flat)[0, 0, 0, 0]) - round(0.2126 * 200 + 0.7152 * 100 + 0.0722 * 50)) <= 1
    # a darker, flatter, warmer copy of each crop has the same structure
    dull = np.clip(crops * np.array([0.5, 0.4, 0.3]) + np.array([40, 30, 10]), 0, 255).astype(np.uint8)
    assert np.abs(structure(dull).astype(int) - structure(crops).astype(int)).mean() < 2.0
    assert np.abs(dull.astype(int) - crops.astype(int)).mean() > 20.0
    # each crop keeps exactly its own colours, in other places, the same way every time
    shuffled = colour_histogram(crops)
    for a, b in zip(crops, shuffled):
        assert sorted(map(tuple, a.reshape(-1, 3))) == sorted(map(tuple, b.reshape(-1, 3)))
    assert (shuffled != crops).any(axis=-1).mean() > 0.9
    assert (colour_histogram(crops) == shuffled).all()
    # a 1-pixel checkerboard is all fine detail; a constant crop has none
    checker = (np.indices((32, 32)).sum(axis=0) % 2 * 100 + 78).astype(np.uint8)
    checker = np.repeat(checker[None, ..., None], 3, axis=-1)
    assert np.abs(coarse(checker).astype(int) - 128).max() <= 2
    assert np.abs(fine_detail(checker).astype(int) - 128).min() >= 45
    constant = np.full((1, 16, 16, 3), 90, np.uint8)
    assert (coarse(constant) == 90).all() and (fine_detail(constant) == 128).all()


def test_detail_by_band_finds_the_busy_rows():
    from eval.realism.views import detail_by_band

    image = np.full((64, 48, 3), 120, np.uint8)
    image[48:] = (np.indices((16, 48)).sum(axis=0) % 2 * 80 + 80)[..., None]       # a checkerboard in the last band
    image[:16] = (200, 60, 60)                                                      # a red first band
    bands = detail_by_band([image, image])
    assert bands["fine_detail"][3] > 20 and bands["fine_detail"][3] > 10 * max(bands["fine_detail"][:3])
    assert bands["saturation"][0] == pytest.approx(140) and bands["saturation"][1] == 0
    assert bands["luma"][1] == pytest.approx(120, abs=1)


def test_fwd_is_zero_for_one_set_against_itself_and_grows_with_a_shift():
    rng = np.random.default_rng(1)
    a = np.stack([pink_noise_image(rng, 32, 32) for _ in range(120)])
    assert fwd(a, a) == pytest.approx(0.0, abs=1e-6)
    small = np.clip(a.astype(int) + 10, 0, 255).astype(np.uint8)
    large = np.clip(a.astype(int) + 40, 0, 255).astype(np.uint8)
    assert 0 < fwd(a, small) < fwd(a, large)


def test_statistics_see_a_blur_in_gradients_spectrum_and_contrast():
    import cv2

    rng = np.random.default_rng(2)
    a = np.stack([pink_noise_image(rng, 64, 64) for _ in range(40)])
    b = np.stack([pink_noise_image(rng, 64, 64) for _ in range(40)])
    blurred = np.stack([cv2.GaussianBlur(x, (0, 0), 1.5) for x in a])
    sa, sb, sblur = summarise(a), summarise(b), summarise(blurred)
    result = compare(sblur, sa, sb)
    for name in ("gradient", "spectrum_slope", "local_contrast"):
        assert result[name]["distance"] > 3 * result[name]["floor"], name
    assert sblur["spectrum_slope"]["mean"] < sa["spectrum_slope"]["mean"] - 0.5      # steeper fall-off
    assert sblur["local_contrast"]["mean"] < sa["local_contrast"]["mean"]


def test_colour_distance_tells_saturation_from_brightness_channel_by_channel():
    """Halving the saturation around each pixel's grey leaves L* nearly alone and moves a* and b*: the channels'
    distances say which; brightening moves L* first."""
    rng = np.random.default_rng(3)
    a = np.stack([pink_noise_image(rng, 64, 64) for _ in range(40)])
    b = np.stack([pink_noise_image(rng, 64, 64) for _ in range(40)])
    grey = a.astype(np.float32).mean(-1, keepdims=True)
    desaturated = np.clip(grey + 0.3 * (a - grey), 0, 255).astype(np.uint8)
    brighter = np.clip(a.astype(np.float32) * 1.4, 0, 255).astype(np.uint8)
    sa, sb = summarise(a), summarise(b)
    pale, light = compare(summarise(desaturated), sa, sb)["colour_lab"], compare(summarise(brighter), sa, sb)["colour_lab"]
    assert set(pale["channels"]) == set("Lab")
    for c in "ab":
        assert pale["channels"][c]["distance"] > 3 * pale["channels"][c]["floor"], c
        assert pale["channels"][c]["distance"] > 2 * pale["channels"]["L"]["distance"], c
    assert light["channels"]["L"]["distance"] > 2 * max(light["channels"][c]["distance"] for c in "ab")
    assert pale["distance"] == pytest.approx(np.mean([v["distance"] for v in pale["channels"].values()]))
    assert summarise(desaturated)["colour_lab"]["chroma_mean"] < 0.5 * sa["colour_lab"]["chroma_mean"]


def test_resampling_to_a_common_angular_resolution():
    refs = [ImageRef(None, "a", 0, 700.0, 700.0), ImageRef(None, "b", 0, 280.0, 280.0)]
    assert common_pixels_per_radian(refs, None) == 280.0
    with pytest.raises(UserError, match="pixels-per-radian"):
        common_pixels_per_radian(refs, 400.0)
    img = np.zeros((768, 1024, 3), np.uint8)
    assert resample_to_scale(img, 700.0, 700.0, 280.0).shape == (307, 410, 3)
    assert resample_to_scale(img, 280.0, 280.0, 280.0) is img


def test_jpeg_roundtrip_is_lossy_at_low_quality_and_off_at_zero():
    img = pink_noise_image(np.random.default_rng(3), 64, 48)
    assert jpeg_roundtrip(img, 0) is img
    low, high = jpeg_roundtrip(img, 20), jpeg_roundtrip(img, 95)
    err = lambda x: np.abs(x.astype(int) - img).mean()   # noqa: E731
    assert err(low) > err(high) > 0


def test_folds_keep_runs_of_frames_together_and_never_straddle_sources():
    refs = [ImageRef(None, s, i, 1.0, 1.0) for s, n in (("x", 7), ("y", 5)) for i in range(n)]
    folds = block_folds(refs, 4, 3)
    assert folds.tolist() == [0, 0, 0, 1, 1, 1, 2, 3, 3, 3, 0, 0]
    assert block_folds(refs, 2, None).tolist() == [0] * 7 + [1] * 5


def test_too_small_a_real_set_is_one_sentence(sets, tmp_path, capsys):
    code = main(["realism", "--synthetic", str(sets["shifted"][0]), "--real", str(sets["real"][0]),
                 "--out", str(tmp_path / "r"), "--block-frames", "4"])
    assert code == 2 and "too small to be split" in capsys.readouterr().err


def test_command_writes_the_document_and_figures_and_resumes(sets, tmp_path, capsys):
    out = tmp_path / "realism"
    args = ["realism", "--synthetic", str(sets["shifted"][0]), "--real", *map(str, sets["real"]), "--out", str(out),
            "--crop-size", "32", "--crops-per-image", "6", "--block-frames", "2", "--classifier-steps", "30"]
    assert main(args + ["--seeds", "1"]) == 0
    doc = json.loads((out / "realism.json").read_text())
    for key in ("fwd", "fwd_floor", "classifier_accuracy", "classifier_floor", "fwd_std", "classifier_accuracy_std",
                "statistics", "settings", "samples", "command"):
        assert key in doc
    for name in doc["figures"]:
        assert (out / name).stat().st_size > 1000
    capsys.readouterr()
    # More seeds later: the seeds already done are taken from the progress record, not recomputed.
    assert main(args + ["--seeds", "2"]) == 0
    assert "resuming: seeds 0 already done" in capsys.readouterr().out
    again = json.loads((out / "realism.json").read_text())
    assert again["fwd_per_seed"][0] == doc["fwd_per_seed"][0] and len(again["fwd_per_seed"]) == 2
    assert not list(out.glob(".realism.*")), "the staging folder is cleaned up"


def test_report_block_renders_every_number_and_figure(sets, tmp_path):
    from eval.output import json_ready
    from eval.realism.report_section import realism_section
    from eval.report.blocks import to_html, to_markdown
    from eval.report.content import realism_blocks, realism_figures

    quick = RealismSettings(crop=CropSettings(size=32, per_image=4, block_frames=2),
                            classifier=ClassifierSettings(steps=20), seeds=1)
    r = realism_section({"shifted": sets["shifted"][0]}, {"a": sets["real"][0], "b": sets["real"][1]}, quick,
                        sim_only="sim", real_test="b", log=lambda m: None)
    doc = json_ready({"realism": r, "matrix": {"sim": {"b": {"delta_1.25": 0.42}}}})
    figs = realism_figures(doc["realism"], tmp_path, prefix="realism_")
    blocks = realism_blocks(doc, figs)
    html = to_html("t", [("realism", blocks)], doc, tmp_path)
    md = to_markdown("t", [("realism", blocks)], doc)
    assert html.count("<img") == len(figs) == 5
    assert "0.4200" in md and "Frechet Wavelet Distance" in md and "n/a" not in md
    assert all(f"colour (CIE Lab): {c}* only" in md for c in "Lab")
