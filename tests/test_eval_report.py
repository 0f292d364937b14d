"""`scenegen report --budget smoke` end to end: files, numbers equal to metrics.json, headless Chromium, bad input."""

import base64
import io
import json
import re
import shutil
import subprocess
from html.parser import HTMLParser

import numpy as np
import pytest
from PIL import Image

from eval.report.blocks import format_number, lookup
from tests.paths import LEWIS_IMAGES

LEWIS = LEWIS_IMAGES

PLAN = """
title = "smoke test report"
runs = "{root}/runs"
data_dir = "{root}/data"
seeds = [0, 1]
[budget.smoke]
resolution = "64x64"
batch_size = 2
max_steps = 4
epochs = 1
finetune_epochs = 1
finetune_steps = 2
eval_frames = 3
feature_frames = 4
frames = 8
render_resolution = "96x64"
real_frames = 8
real_width = 320
engine = "raycast"
flip_average = true
[sequences.syn_train]
kind = "synthetic"
make = {{ seed = 0 }}
[sequences.syn_test]
kind = "synthetic"
make = {{ seed = 1 }}
[sequences.real_train]
kind = "real"
make = {{ photos = "{lewis}", first = 8, count = 8, fx = 715.5 }}
[sequences.real_test]
kind = "real"
make = {{ photos = "{lewis}", first = 0, count = 8, fx = 715.5, gt = true }}
[sequences.real_test_strict]
kind = "real"
make = {{ photos = "{lewis}", first = 0, count = 8, fx = 715.5, gt = true, min_triangulation_angle = 5.0 }}
[experiments.syn]
data = ["syn_train"]
[experiments.real]
real = ["real_train"]
[experiments.mix50]
data = ["syn_train"]
real = ["real_train"]
mix = 0.5
[matrix]
test = ["syn_test", "real_test", "real_test_strict"]
synthetic_test = "syn_test"
real_test = "real_test"
strict_real_test = "real_test_strict"
sim_only = "syn"
real_only = "real"
mixes = ["mix50"]
[generalisation]
model = "syn"
a = "syn_train"
b = "syn_test"
[features]
synthetic = "syn_test"
real = "real_test"
models = ["syn", "mix50"]
[sgbm]
test = ["syn_test", "real_test"]
compare = "mix50"
[qualitative]
model = "mix50"
[camera]
models = ["syn"]
tests = ["real_test", "syn_test"]
[signals]
test = "real_test"
strict_test = "real_test_strict"
synthetic_test = "syn_test"
synthetic_only = "syn"
photometric = {{ real_only = "real", with_synthetic = ["mix50"] }}
"""


class _Numbers(HTMLParser):
    """Collects (data-path, text) of every number span and the src of every image."""

    def __init__(self):
        super().__init__()
        self.numbers, self.images, self._path, self._text = [], [], None, ""

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "span" and "data-path" in a:
            self._path, self._text = a["data-path"], ""
        if tag == "img":
            self.images.append(a["src"])

    def handle_data(self, data):
        if self._path is not None:
            self._text += data

    def handle_endtag(self, tag):
        if tag == "span" and self._path is not None:
            self.numbers.append((self._path, self._text))
            self._path = None


@pytest.fixture(scope="module")
def smoke_report(tmp_path_factory):
    if not LEWIS.is_dir():
        pytest.skip(f"the shipped real photos are not at {LEWIS}")
    pytest.importorskip("torch")
    from scenegen.cli import main

    root = tmp_path_factory.mktemp("report")
    plan = root / "plan.toml"
    plan.write_text(PLAN.format(root=root, lewis=LEWIS.resolve()))
    # Two trainings at a time, each in a process of its own (the pool path of `--workers`).
    assert main(["report", "--plan", str(plan), "--budget", "smoke", "--out", str(root / "out"), "--workers", "2"]) == 0
    return root, plan


@pytest.mark.slow
@pytest.mark.torch
def test_smoke_report_files_and_numbers(smoke_report):
    root, plan = smoke_report
    out = root / "out"
    for name in ("report.html", "report.md", "metrics.json", "figures/matrix.png", "figures/samples.png",
                 "figures/generalisation.png", "figures/qualitative_real_test.png"):
        assert (out / name).is_file(), name
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc["matrix"]) == {"syn", "real", "mix50"}
    assert set(doc["matrix"]["syn"]) == {"syn_test", "real_test", "real_test@100m", "real_test_strict",
                                         "real_test_strict@100m"}                # real: also within 100 m
    assert {"sim_to_real_drop", "real_to_sim_drop"} <= set(doc["gap"])
    # Two seeds: every figure is a mean over both with its spread, and each seed trained its own run.
    cell = doc["matrix"]["mix50"]["syn_test"]
    assert cell["n_seeds"] == 2 and len(cell["per_seed"]["delta_1.25"]) == 2
    assert cell["delta_1.25"] == pytest.approx(np.mean(cell["per_seed"]["delta_1.25"]))
    assert cell["std_seeds"]["delta_1.25"] is not None
    assert (root / "runs" / "smoke" / "mix50" / "seed-1" / "best.pt").is_file()
    assert doc["headline"]["best_real"] in doc["matrix"]
    assert doc["headline"]["rows"]["constant"]["real"]["delta"] == pytest.approx(
        doc["groups"]["real_test"]["baselines"]["constant"]["delta_1.25"])
    assert doc["sgbm"]["sequences"]["syn_test"]["sgbm"]["coverage"] > 0.1
    # The camera study: the square 64x64 model sees a centre crop of the 4:3 photos, scored with the constant on
    # exactly those pixels, while the trivial rows rest on all of them.
    cam = doc["camera"]["groups"]["real_test"]
    own, whole = cam["own_baselines"]["syn"]["constant"], cam["baselines"]["constant"]
    assert cam["experiments"]["syn"]["n_pixels"] == own["n_pixels"] < whole["n_pixels"]
    html = (out / "report.html").read_text()
    parser = _Numbers()
    parser.feed(html)
    assert len(parser.numbers) > 150
    for path, text in parser.numbers:
        assert text == format_number(lookup(doc, path)), path
    # The matrix cells the issue asks for are in the page.
    paths = {p for p, _ in parser.numbers}
    assert "matrix/mix50/real_test/delta_1.25" in paths and "baselines/real_test/constant/delta_1.25" in paths
    assert "headline/rows/mix50/real/delta" in paths and "headline/rows/constant/synthetic/delta_std_seeds" in paths
    # The strict real test (only the points whose rays meet at 5 degrees or more) beside the real test, at 1.15 too.
    assert "headline/rows/mix50/real_strict/delta_fine" in paths and "headline/rows/mix50/real/delta_fine" in paths
    strict = doc["groups"]["real_test_strict"]["baselines"]["constant"]
    assert strict["n_pixels"] < doc["groups"]["real_test"]["baselines"]["constant"]["n_pixels"]
    assert doc["headline"]["best_strict"] in doc["matrix"]
    assert "camera/groups/real_test/experiments/syn/delta_1.25" in paths
    # The real-signal table: the mix paired seed by seed with the real-only and the synthetic-only model.
    signal = doc["signals"]["signals"]["photometric"]
    mix, real, syn = (doc["matrix"][n]["real_test"]["per_seed"]["delta_1.25"] for n in ("mix50", "real", "syn"))
    gain = signal["rows"]["mix50"]["gain_over_real_only"]
    assert gain["per_seed"] == pytest.approx(np.subtract(mix, real)) and gain["n_seeds"] == 2
    assert gain["mean"] == pytest.approx(np.mean(np.subtract(mix, real)))
    assert signal["rows"]["mix50"]["gain_over_synthetic_only"]["mean"] == pytest.approx(np.mean(np.subtract(mix, syn)))
    assert signal["rows"]["mix50"]["strict_fine"]["mean"] == pytest.approx(
        doc["matrix"]["mix50"]["real_test_strict"]["delta_1.15"])
    assert "signals/signals/photometric/rows/mix50/gain_over_real_only/mean" in paths
    assert "signals/signals/photometric/real_only_row/real/mean" in paths
    # Error by distance: the camera study's model on its real test, band by band, over the same pixels as its
    # headline (every seed's bands add up to the pixels it was scored on), with the trivial predictions beside it.
    bands = doc["distance"]["tests"]["real_test"]
    assert [b["n_pixels"] for b in bands["models"]["syn"]["per_seed"][0]] == [
        b["n_pixels"] for b in bands["models"]["syn"]["bands"]]                 # both seeds see the same photos
    pixels = sum(b["n_pixels"] for b in bands["models"]["syn"]["bands"])       # a seed's; the camera's: both seeds'
    assert 2 * pixels == cam["experiments"]["syn"]["n_pixels"]
    assert any(p.startswith("distance/tests/real_test/models/syn/bands/") for p in paths)
    assert any(p.startswith("distance/tests/real_test/baselines/ground_plane/bands/") for p in paths)
    # Self-contained: every image is embedded and decodes.
    assert parser.images and all(src.startswith("data:image/png;base64,") for src in parser.images)
    for src in parser.images:
        Image.open(io.BytesIO(base64.b64decode(src.split(",", 1)[1]))).verify()
    assert not re.search(r'src="(?!data:)', html)
    md = (out / "report.md").read_text()
    assert format_number(doc["matrix"]["syn"]["real_test"]["delta_1.25"]) in md
    # The budget's flip_average reaches every model the report scores, and the page says so.
    assert doc["config"]["budget_settings"]["flip_average"] is True and "flip averaging" in html
    from eval.plan import load_plan
    from eval.report_run import PlanRunner

    runner = PlanRunner(load_plan(plan, "smoke"), log=lambda m: None)
    runner.prepare_data()
    assert runner.predictor("mix50", 1).flip_average is True


@pytest.mark.slow
@pytest.mark.torch
def test_smoke_report_opens_in_headless_chromium(smoke_report, tmp_path):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("chromium is not installed (tools/setup.sh installs it)")
    root, _ = smoke_report
    shot = tmp_path / "shot.png"
    proc = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                           "--disable-component-update", "--disable-sync", "--no-first-run",
                           f"--user-data-dir={tmp_path / 'profile'}", "--window-size=1200,4000",
                           f"--screenshot={shot}", (root / "out" / "report.html").resolve().as_uri()],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    img = np.asarray(Image.open(shot).convert("RGB"), dtype=np.float64)
    assert img.shape[0] >= 1000
    # Not blank: the page shows photos and plots, so there are many colours and strong variation.
    assert img.std() > 20 and len(np.unique(img.reshape(-1, 3)[::7], axis=0)) > 500
    # Some pixels are clearly coloured (the embedded figures), not only black text on white.
    saturation = img.max(axis=2) - img.min(axis=2)
    assert (saturation > 60).mean() > 0.02


@pytest.mark.slow
@pytest.mark.torch
def test_report_bad_input_exit_2_nothing_overwritten(smoke_report, capsys):
    from scenegen.cli import main

    root, plan = smoke_report
    out = root / "out"
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    missing = root / "missing.toml"
    missing.write_text(plan.read_text().replace('[sequences.syn_test]\nkind = "synthetic"\nmake = { seed = 1 }',
                                                f'[sequences.syn_test]\nkind = "synthetic"\npath = "{root}/nowhere"'))
    assert main(["report", "--plan", str(missing), "--budget", "smoke", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "syn_test" in err and "Traceback" not in err
    assert main(["report", "--plan", str(plan), "--budget", "nope", "--out", str(out)]) == 2
    # A checkpoint that does not load.
    best = root / "runs" / "smoke" / "mix50" / "seed-0" / "best.pt"
    good = best.read_bytes()
    best.write_bytes(b"garbage")
    try:
        assert main(["report", "--plan", str(plan), "--budget", "smoke", "--out", str(out)]) == 2
        assert "best.pt" in capsys.readouterr().err
    finally:
        best.write_bytes(good)
    after = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before
    assert not any(p.name.startswith(".out.") for p in root.iterdir())
