"""Bad input across every command, as one table: each gives one clear sentence on stderr, a non-zero exit,
no traceback, and leaves the files it was given byte for byte as they were.

Each row is (id, argv, words the sentence must contain). In argv, OUT is a fresh output path and the
other callables build an input (a copy of a good sequence with one thing broken, a corrupt image, ...):
everything they build is checksummed before and after the command.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tests.faults.helpers import assert_one_clear_sentence, run_cli, tree_digest

torch = pytest.importorskip("torch")
pytest.importorskip("kornia")

pytestmark = pytest.mark.torch


@dataclass
class Inputs:
    """Good inputs, made once: a ray-cast sequence with exact depth and poses, photos, a checkpoint."""

    sequence: Path
    photos: Path
    checkpoint: Path


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> Inputs:
    from eval.raycast_scene import write_raycast_sequence
    from train.checkpoint import save_checkpoint
    from train.networks import DepthPoseModel

    root = tmp_path_factory.mktemp("good")
    seq = write_raycast_sequence(root / "seq", seed=2, frames=6, width=96, height=64)
    photos = root / "photos"
    photos.mkdir()
    for i in range(3):
        Image.fromarray(np.asarray(Image.open(seq / "rgb" / f"{i:06d}.png"))).save(photos / f"img_{i:03d}.png")
    torch.manual_seed(0)
    ckpt = root / "model.pt"
    save_checkpoint(ckpt, DepthPoseModel(), (96, 64), {"note": "untrained"})
    return Inputs(seq, photos, ckpt)


def OUT(tmp: Path, good: Inputs) -> str:  # noqa: N802 - a placeholder in the table, written like a constant
    return str(tmp / "out")


def SEQ(tmp: Path, good: Inputs) -> str:  # noqa: N802
    return str(good.sequence)


def CKPT(tmp: Path, good: Inputs) -> str:  # noqa: N802
    return str(good.checkpoint)


def PHOTOS(tmp: Path, good: Inputs) -> str:  # noqa: N802
    return str(good.photos)


def _copy(tmp: Path, good: Inputs) -> Path:
    dst = tmp / "seq"
    shutil.copytree(good.sequence, dst)
    return dst


def cameras(edit):
    """A copy of the good sequence whose cameras.json went through edit(doc)."""
    def build(tmp: Path, good: Inputs) -> str:
        seq = _copy(tmp, good)
        doc = json.loads((seq / "cameras.json").read_text())
        edit(doc)
        (seq / "cameras.json").write_text(json.dumps(doc))
        return str(seq)
    return build


def broken_sequence(edit):
    """A copy of the good sequence after edit(folder) (a file truncated, removed, replaced)."""
    def build(tmp: Path, good: Inputs) -> str:
        seq = _copy(tmp, good)
        edit(seq)
        return str(seq)
    return build


def text_file(name: str, content: str | bytes):
    def build(tmp: Path, good: Inputs) -> str:
        path = tmp / name
        path.write_bytes(content if isinstance(content, bytes) else content.encode())
        return str(path)
    return build


def photo_folder(edit):
    """A copy of the good photos after edit(folder)."""
    def build(tmp: Path, good: Inputs) -> str:
        dst = tmp / "photos"
        shutil.copytree(good.photos, dst)
        edit(dst)
        return str(dst)
    return build


def truncate(rel: str, keep: float = 0.5):
    def edit(folder: Path) -> None:
        data = (folder / rel).read_bytes()
        (folder / rel).write_bytes(data[:int(len(data) * keep)])
    return edit


def garbage(rel: str):
    def edit(folder: Path) -> None:
        (folder / rel).write_bytes(b"\x89PNG not really" * 20)
    return edit


def remove(rel: str):
    def edit(folder: Path) -> None:
        (folder / rel).unlink()
    return edit


def set_pose_value(doc, value):
    doc["frames"][1]["camera_to_world"][0][3] = value


def another_model_checkpoint(tmp: Path, good: Inputs) -> str:
    """A torchvision-style state dict: a real checkpoint, of another model."""
    path = tmp / "resnet.pt"
    torch.save({"conv1.weight": torch.zeros(64, 3, 7, 7), "fc.bias": torch.zeros(1000)}, path)
    return str(path)


def pickled_object(tmp: Path, good: Inputs) -> str:
    """A checkpoint that is a pickle of arbitrary Python objects: weights-only loading must refuse it."""
    import pickle

    path = tmp / "evil.pt"
    with open(path, "wb") as f:
        pickle.dump({"format": "scenegen-depth-checkpoint-v1", "obj": Path("/etc/passwd")}, f)
    return str(path)


def truncated_checkpoint(tmp: Path, good: Inputs) -> str:
    path = tmp / "half.pt"
    data = good.checkpoint.read_bytes()
    path.write_bytes(data[:len(data) // 3])
    return str(path)


def plan(text: str):
    return text_file("plan.toml", text)


def toml(text: str):
    return text_file("run.toml", text)


def empty_folder(tmp: Path, good: Inputs) -> str:
    (tmp / "empty").mkdir()
    return str(tmp / "empty")


def folder_with_a_file(tmp: Path, good: Inputs) -> str:
    (tmp / "busy").mkdir()
    (tmp / "busy" / "thesis.txt").write_text("do not lose me")
    return str(tmp / "busy")


def a_file(tmp: Path, good: Inputs) -> str:
    (tmp / "a-file").write_text("x")
    return str(tmp / "a-file")


def photogrammetry_project_without_photos(tmp: Path, good: Inputs) -> str:
    (tmp / "odm" / "images").mkdir(parents=True)
    (tmp / "odm" / "images" / "readme.txt").write_text("photos go here")
    return str(tmp / "odm")


def one_frame_sequence(tmp: Path, good: Inputs) -> str:
    return cameras(lambda d: d.update(frames=d["frames"][:1]))(tmp, good)


def _mp4_header() -> bytes:
    return b"\x00\x00\x00\x18ftypmp42" + b"\x00" * 40


RENDER = ["render", "--out", OUT, "--frames", "2", "--resolution", "32x24", "--samples", "1"]
TRAIN = ["train", "--out", OUT, "--resolution", "96x64", "--batch-size", "1", "--max-steps", "1"]
IMPORT = ["import-real", "--out", OUT]
BUDGET = '[budget.smoke]\nmax_steps = 1\n'
PLAN_SEQ = '[sequences.a]\nkind = "synthetic"\npath = "a"\n'

CASES = [
    # render: flags
    ("render unknown scene", RENDER + ["--scene", "desert"], "invalid choice"),
    ("render unknown flag", RENDER + ["--colour", "red"], "unrecognized arguments"),
    ("render frames not a number", RENDER + ["--frames", "many"], "invalid int value"),
    ("render zero frames", RENDER + ["--frames", "0"], "--frames"),
    ("render zero samples", RENDER + ["--samples", "0"], "--samples"),
    ("render resolution not WxH", RENDER + ["--resolution", "384by224"], "--resolution"),
    ("render resolution too small", RENDER + ["--resolution", "8x8"], "too small"),
    ("render resolution beyond Blender", RENDER + ["--resolution", "100000x100000"], "65536"),
    ("render resolution beyond memory", RENDER + ["--resolution", "60000x60000"], "GiB of memory"),
    ("render negative max depth", RENDER + ["--max-depth", "-5"], "--max-depth"),
    ("render NaN max depth", RENDER + ["--max-depth", "nan"], "--max-depth"),
    ("render field of view 200", RENDER + ["--hfov-deg", "200"], "--hfov-deg"),
    ("render focal without sensor", RENDER + ["--focal-mm", "4.5"], "--sensor-mm"),
    ("render negative focal", RENDER + ["--focal-mm", "-3", "--sensor-mm", "6"], "--focal-mm"),
    ("render negative seed", RENDER + ["--seed", "-1"], "--seed"),
    ("render zero exposure", RENDER + ["--exposure", "0"], "--exposure"),
    ("render negative texture size", RENDER + ["--texture-size", "-1"], "--texture-size"),
    ("render tiny texture size", RENDER + ["--texture-size", "4"], "--texture-size"),
    ("render negative bounces", RENDER + ["--max-bounces", "-1"], "--max-bounces"),
    ("render out is a file", ["render", "--out", a_file, "--frames", "2", "--resolution", "32x24"], "is a file"),
    ("render out holds other files", ["render", "--out", folder_with_a_file, "--frames", "2", "--resolution", "32x24"],
     "already holds other data"),
    ("render overwrite would remove other files",
     ["render", "--out", folder_with_a_file, "--frames", "2", "--resolution", "32x24", "--overwrite"], "thesis.txt"),
    # render: config files
    ("render config missing", RENDER + ["--config", "/nonexistent/run.toml"], "does not exist"),
    ("render config not TOML", RENDER + ["--config", toml("frames = = 2\n")], "not valid TOML"),
    ("render config binary", RENDER + ["--config", text_file("run.toml", b"\xff\xfe\x00garbage")], "not valid TOML"),
    ("render config unknown key", RENDER + ["--config", toml("framez = 2\n")], "unknown setting"),
    ("render config wrong type", RENDER + ["--config", toml('seed = "many"\n')], "wrong type"),
    ("render config world unknown key", RENDER + ["--config", toml("[world]\nsun = 3\n")], "unknown setting"),
    ("render config world not a table", RENDER + ["--config", toml("world = 3\n")], "must be a table"),
    ("render config impossible clearance", RENDER + ["--config", toml("[flight]\nclearance_m = 500.0\n")], "clearance"),
    # build
    ("build out not glb", ["build", "--out", text_file("x.obj", "")], ".glb"),
    ("build unknown scene", ["build", "--scene", "moon"], "invalid choice"),
    # import-real
    ("import negative focal", IMPORT + [PHOTOS, "--focal-mm", "-3", "--sensor-mm", "6"], "positive"),
    ("import zero sensor", IMPORT + [PHOTOS, "--focal-mm", "4", "--sensor-mm", "0"], "together"),
    ("import NaN focal", IMPORT + [PHOTOS, "--focal-mm", "nan", "--sensor-mm", "6"], "positive"),
    ("import negative fps", IMPORT + [PHOTOS, "--fps", "-1"], "--fps"),
    ("import missing source", IMPORT + ["/nonexistent/photos"], "does not exist"),
    ("import folder without images", IMPORT + [empty_folder], "holds no images"),
    ("import project folder without photos", IMPORT + [photogrammetry_project_without_photos], "holds no images"),
    ("import photos without EXIF", IMPORT + [PHOTOS], "EXIF"),
    ("import truncated photo", IMPORT + [photo_folder(truncate("img_001.png")), "--focal-mm", "4", "--sensor-mm", "6"],
     "img_001.png"),
    ("import garbage photo", IMPORT + [photo_folder(garbage("img_002.png")), "--focal-mm", "4", "--sensor-mm", "6"],
     "img_002.png"),
    ("import truncated JPEG", IMPORT + [photo_folder(lambda f: [
        Image.open(f / "img_000.png").convert("RGB").save(f / "img_000.jpg", quality=90), (f / "img_000.png").unlink(),
        truncate("img_000.jpg", 0.4)(f)]), "--focal-mm", "4", "--sensor-mm", "6"], "img_000.jpg"),
    ("import photos of two sizes", IMPORT + [photo_folder(lambda f: Image.new("RGB", (50, 40)).save(f / "img_009.png")),
                                             "--focal-mm", "4", "--sensor-mm", "6"], "different sizes"),
    ("import empty video", IMPORT + [text_file("flight.mp4", b""), "--focal-mm", "4", "--sensor-mm", "6"],
     "cannot be decoded"),
    ("import corrupt video", IMPORT + [text_file("FLIGHT.MP4", _mp4_header()), "--focal-mm", "4", "--sensor-mm", "6"],
     "cannot be decoded"),
    ("import resolution not WxH", IMPORT + [PHOTOS, "--focal-mm", "4", "--sensor-mm", "6", "--resolution", "big"],
     "--resolution"),
    ("import colmap model missing", IMPORT + [PHOTOS, "--colmap", "/nonexistent/sparse"], "/nonexistent/sparse"),
    ("import into a folder of other files", ["import-real", PHOTOS, "--out", folder_with_a_file, "--focal-mm", "4",
                                             "--sensor-mm", "6"], "already holds other data"),
    ("import into a finished sequence", ["import-real", PHOTOS, "--out", SEQ, "--focal-mm", "4", "--sensor-mm", "6"],
     "already holds other data"),
    ("import into an interrupted render", ["import-real", PHOTOS, "--out", broken_sequence(
        lambda f: (f / ".incomplete").touch()), "--focal-mm", "4", "--sensor-mm", "6"], "already holds other data"),
    # train: flags and config
    ("train negative lr", TRAIN + ["--data", SEQ, "--lr", "-1"], "--lr"),
    ("train NaN lr", TRAIN + ["--data", SEQ, "--lr", "nan"], "--lr"),
    ("train infinite lr", TRAIN + ["--data", SEQ, "--lr", "inf"], "--lr"),
    ("train beta1 of 1", TRAIN + ["--data", SEQ, "--beta1", "1"], "--beta1"),
    ("train flip probability 2", TRAIN + ["--data", SEQ, "--flip-p", "2"], "--flip-p"),
    ("train zero batch", TRAIN + ["--data", SEQ, "--batch-size", "0"], "--batch-size"),
    ("train mix of 2", TRAIN + ["--data", SEQ, "--real", SEQ, "--mix", "2"], "--mix"),
    ("train resolution not a multiple of 32", TRAIN + ["--data", SEQ, "--resolution", "100x100"], "divisible"),
    ("train unknown preset", TRAIN + ["--data", SEQ, "--preset", "gpu-huge"], "preset"),
    ("train no data", TRAIN, "no training data"),
    ("train config wrong type", TRAIN + ["--data", SEQ, "--config", toml('lr = "fast"\n')], "wrong type"),
    ("train config NaN lr", TRAIN + ["--data", SEQ, "--config", toml("lr = nan\n")], "--lr"),
    ("train resume without a run", TRAIN + ["--data", SEQ, "--resume"], "last.pt"),
    # train: broken sequences
    ("train data missing", TRAIN + ["--data", "/nonexistent/seq"], "does not exist"),
    ("train data not a sequence", TRAIN + ["--data", empty_folder], "cameras.json is missing"),
    ("train cameras.json not JSON", TRAIN + ["--data", broken_sequence(truncate("cameras.json"))], "not valid JSON"),
    ("train NaN in K", TRAIN + ["--data", cameras(lambda d: d["K"][0].__setitem__(0, float("nan")))], "not finite"),
    ("train K of wrong shape", TRAIN + ["--data", cameras(lambda d: d.update(K=[[1.0, 0.0], [0.0, 1.0]]))], "3x3"),
    ("train negative focal in K", TRAIN + ["--data", cameras(lambda d: d["K"][0].__setitem__(0, -50.0))],
     "not positive"),
    ("train width not a number", TRAIN + ["--data", cameras(lambda d: d.update(width="96"))], "width"),
    ("train NaN in a pose", TRAIN + ["--data", cameras(lambda d: set_pose_value(d, float("nan")))], "not finite"),
    ("train pose of wrong shape", TRAIN + ["--data", cameras(lambda d: d["frames"][2].update(camera_to_world=[[1, 0]]))],
     "4x4"),
    ("train pose not rigid", TRAIN + ["--data", cameras(lambda d: d["frames"][0]["camera_to_world"][0].__setitem__(0, 3.0))],
     "rigid"),
    ("train frame path outside the folder",
     TRAIN + ["--data", cameras(lambda d: d["frames"][0].update(rgb="../../../etc/passwd"))], "inside the sequence"),
    ("train frames not a list", TRAIN + ["--data", cameras(lambda d: d.update(frames={"0": "rgb/000000.png"}))],
     "not a list"),
    ("train sequence without frames", TRAIN + ["--data", cameras(lambda d: d.update(frames=[]))], "no frames"),
    ("train missing frame", TRAIN + ["--data", broken_sequence(remove("rgb/000003.png"))], "000003.png"),
    ("train truncated PNG frames", TRAIN + ["--data", broken_sequence(lambda f: [truncate(p.relative_to(f))(f) for p in
                                                                             sorted(f.glob("rgb/*.png"))])], ".png"),
    ("train corrupt EXR depth", TRAIN + ["--data", broken_sequence(truncate("depth/000000.exr", 0.3))], "000000.exr"),
    # train / predict / export / eval: checkpoints
    ("train init of another model", TRAIN + ["--data", SEQ, "--init", another_model_checkpoint], "scenegen train"),
    ("train init pickle", TRAIN + ["--data", SEQ, "--init", pickled_object], "cannot be read"),
    ("predict checkpoint missing", ["predict", "--checkpoint", "/nonexistent.pt", "--images", PHOTOS, "--out", OUT],
     "does not exist"),
    ("predict checkpoint of another model", ["predict", "--checkpoint", another_model_checkpoint, "--images", PHOTOS,
                                             "--out", OUT], "scenegen train"),
    ("predict truncated checkpoint", ["predict", "--checkpoint", truncated_checkpoint, "--images", PHOTOS, "--out", OUT],
     "cannot be read"),
    ("predict folder without images", ["predict", "--checkpoint", CKPT, "--images", empty_folder, "--out", OUT],
     "holds no images"),
    ("predict garbage image", ["predict", "--checkpoint", CKPT, "--images", photo_folder(garbage("img_000.png")),
                               "--out", OUT], "img_000.png"),
    ("predict onnx not a model", ["predict", "--onnx", text_file("m.onnx", b"garbage"), "--images", PHOTOS,
                                  "--out", OUT], "m.onnx"),
    ("export pickle checkpoint", ["export", "--checkpoint", pickled_object, "--onnx", OUT], "cannot be read"),
    ("export int8 without calibration", ["export", "--checkpoint", CKPT, "--onnx", OUT, "--int8"], "--calibration"),
    ("eval checkpoint of another model", ["eval", "--checkpoint", another_model_checkpoint, "--data", SEQ,
                                          "--out", OUT], "scenegen train"),
    ("eval NaN in K", ["eval", "--checkpoint", CKPT, "--data", cameras(lambda d: d["K"][1].__setitem__(1, float("inf"))),
                       "--out", OUT], "not finite"),
    ("eval without ground truth", ["eval", "--checkpoint", CKPT, "--out", OUT, "--data", cameras(
        lambda d: [f.pop(k) for f in d["frames"] for k in ("depth", "mask")])], "ground-truth depth"),
    ("eval missing depth frame", ["eval", "--checkpoint", CKPT, "--data", broken_sequence(remove("depth/000002.exr")),
                                  "--out", OUT], "000002.exr"),
    # gt-real, baseline-sgbm
    ("gt-real one frame", ["gt-real", one_frame_sequence], "at least 2"),
    ("gt-real not a sequence", ["gt-real", empty_folder], "cameras.json is missing"),
    ("sgbm NaN in K", ["baseline-sgbm", "--data", cameras(lambda d: d["K"][0].__setitem__(2, float("nan"))),
                       "--out", OUT], "not finite"),
    ("sgbm sequence without poses", ["baseline-sgbm", "--out", OUT, "--data", cameras(
        lambda d: [f.pop("camera_to_world") for f in d["frames"]])], "poses"),
    ("sgbm truncated frame", ["baseline-sgbm", "--data", broken_sequence(truncate("rgb/000004.png")), "--out", OUT],
     "000004.png"),
    # report plans
    ("report plan missing", ["report", "--plan", "/nonexistent/plan.toml", "--out", OUT], "does not exist"),
    ("report plan with a budget but no experiments", ["report", "--plan", plan(BUDGET), "--budget", "smoke",
                                                      "--out", OUT], "no experiments"),
    ("report plan unknown budget", ["report", "--plan", plan(BUDGET), "--budget", "huge", "--out", OUT], "no budget"),
    ("report plan unknown sequence", ["report", "--plan", plan(BUDGET + '[experiments.x]\ndata = ["nowhere"]\n'),
                                      "--budget", "smoke", "--out", OUT], "nowhere"),
    ("report plan name escaping", ["report", "--plan", plan(BUDGET + PLAN_SEQ + '[experiments."../../x"]\ndata = ["a"]\n'),
                                   "--budget", "smoke", "--out", OUT], "folder name"),
    ("report plan budget wrong key", ["report", "--plan", plan("[budget.smoke]\nsteps = 3\n" + PLAN_SEQ),
                                      "--budget", "smoke", "--out", OUT], "unknown keys"),
    # check
    ("check not a folder", ["check", "/nonexistent/seq"], "not a folder"),
    ("check neither sequence nor dataset", ["check", empty_folder], "neither"),
    ("check missing frames", ["check", broken_sequence(lambda f: [remove("rgb/000001.png")(f),
                                                                 remove("depth/000005.exr")(f)])], "2 problem"),
    ("check truncated EXR", ["check", broken_sequence(truncate("depth/000003.exr"))], "1 problem"),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_clear_sentence(case, good, tmp_path, capsys, monkeypatch):
    name, argv_spec, needle = case
    monkeypatch.chdir(tmp_path)  # anything written by mistake lands here, not in the checkout
    argv, inputs = [], []
    for item in argv_spec:
        if callable(item):
            value = item(tmp_path, good)
            if item is not OUT:
                inputs.append(Path(value))
            item = value
        argv.append(item)
    before = {str(p): tree_digest(p) for p in inputs if p.exists()}
    code, out, err = run_cli(argv, capsys)
    line = assert_one_clear_sentence(code, err)
    assert needle in line, f"{name}: {line}"
    assert {str(p): tree_digest(p) for p in inputs if p.exists()} == before, "an input file was changed"
    if argv[0] == "check":
        assert code == 1 if "problem" in needle else code == 2
        if "problem" in needle:
            assert out.count("\n") == int(needle.split()[0]), out  # one line per broken file
    else:
        assert code == 2
