"""`scenegen check DIR`: a good sequence or dataset passes; each kind of damage is named, file by file, with exit 1;
and the check changes nothing it reads."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from PIL import Image

from render.exr import read_depth_exr, write_depth_exr
from render.images import write_png
from scenegen.dataset.manifest import FORMAT, MANIFEST, file_checksums
from tests.faults.helpers import run_cli, tree_digest


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    from eval.raycast_scene import write_raycast_sequence

    return write_raycast_sequence(tmp_path_factory.mktemp("check") / "seq", seed=4, frames=5, width=64, height=48)


def _exr_with(seq, name, value):
    depth = read_depth_exr(seq / "depth" / name)
    depth[3, 4] = value
    write_depth_exr(seq / "depth" / name, depth)


def _nan_in_k(seq):
    doc = json.loads((seq / "cameras.json").read_text())
    doc["K"][0][0] = float("nan")
    (seq / "cameras.json").write_text(json.dumps(doc))


def _drop_a_transform(seq):
    doc = json.loads((seq / "transforms.json").read_text())
    doc["frames"].pop()
    (seq / "transforms.json").write_text(json.dumps(doc))


DAMAGE = {
    "truncated rgb": (lambda s: (s / "rgb/000001.png").write_bytes((s / "rgb/000001.png").read_bytes()[:200]),
                      "rgb/000001.png: cannot be read"),
    "NaN depth": (lambda s: _exr_with(s, "000002.exr", np.nan), "depth/000002.exr: holds 1 depth values that are not"),
    "depth beyond the maximum": (lambda s: _exr_with(s, "000003.exr", 250.0), "depth/000003.exr: holds 1 depth values "
                                                                              "outside [0, 100.0]"),
    "negative depth": (lambda s: _exr_with(s, "000000.exr", -1.0), "depth/000000.exr: holds 1 depth values outside"),
    "image of another size": (lambda s: Image.new("RGB", (50, 40)).save(s / "rgb/000004.png"),
                              "rgb/000004.png: is 50x40, but cameras.json says 64x48"),
    "mask against depth": (lambda s: write_png(s / "mask/000001.png", np.zeros((48, 64), np.uint8)),
                           "mask/000001.png: disagrees with the depth"),
    "missing mask": (lambda s: (s / "mask/000002.png").unlink(), "mask/000002.png: is missing"),
    "unlisted frame": (lambda s: shutil.copy(s / "rgb/000000.png", s / "rgb/000099.png"),
                       "rgb/000099.png: is not listed in cameras.json"),
    "temporary left by a kill": (lambda s: (s / "depth/.000003.k2j4h5g6.tmp.exr").write_bytes(b"half"),
                                 "depth/.000003.k2j4h5g6.tmp.exr: is a temporary file"),
    "unfinished render": (lambda s: (s / ".incomplete").touch(), ".incomplete: is present"),
    "transforms.json out of step": (_drop_a_transform, "transforms.json: does not match cameras.json"),
    "meta.json not JSON": (lambda s: (s / "meta.json").write_text("{"), "meta.json: is not readable JSON"),
    "cameras.json with NaN": (_nan_in_k, "cameras.json: K holds a value that is not finite"),
}


def test_a_good_sequence_passes(good, capsys):
    code, out, err = run_cli(["check", good], capsys)
    assert code == 0 and out.startswith("all good: 1 sequence(s), 5 frames, 15 frame files"), out + err


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_each_damage_is_named_file_by_file(good, tmp_path, capsys, damage):
    seq = tmp_path / "seq"
    shutil.copytree(good, seq)
    edit, expected = DAMAGE[damage]
    edit(seq)
    before = tree_digest(seq)
    code, out, err = run_cli(["check", seq], capsys)
    assert code == 1, out + err
    lines = out.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(expected), out
    assert err.strip().startswith("scenegen check: 1 problem(s)"), err
    assert tree_digest(seq) == before


def _dataset(root, good, **entry):
    seq = root / "train" / "seq-0"
    shutil.copytree(good, seq)
    record = {"name": "seq-0", "path": "train/seq-0", "split": "train", "frames": 5, "complete": True,
              "checksums": file_checksums(seq), **entry}
    (root / MANIFEST).write_text(json.dumps({"format": FORMAT, "version": 1, "sequences": [record]}))
    return seq


def test_a_dataset_is_checked_against_its_manifest(good, tmp_path, capsys):
    seq = _dataset(tmp_path, good)
    code, out, _ = run_cli(["check", tmp_path], capsys)
    assert code == 0 and out.startswith("all good: 1 sequence(s), 5 frames"), out
    meta = json.loads((seq / "meta.json").read_text())
    (seq / "meta.json").write_text(json.dumps({**meta, "seed": 99}))       # valid JSON, other content
    (seq / "notes.txt").write_text("added later")
    code, out, _ = run_cli(["check", tmp_path], capsys)
    assert code == 1 and out.strip().splitlines() == [
        "train/seq-0/meta.json: does not match its checksum in the manifest (changed or corrupted since)",
        "train/seq-0/notes.txt: is not in the manifest (added after the dataset was written?)"], out


def test_a_dataset_with_an_unfinished_and_a_miscounted_sequence(good, tmp_path, capsys):
    _dataset(tmp_path, good, frames=7)
    manifest = json.loads((tmp_path / MANIFEST).read_text())
    manifest["sequences"].append({"name": "seq-1", "path": "val/seq-1", "complete": False, "checksums": {}})
    (tmp_path / MANIFEST).write_text(json.dumps(manifest))
    code, out, _ = run_cli(["check", tmp_path], capsys)
    assert code == 1 and out.strip().splitlines() == [
        "train/seq-0/cameras.json: lists 5 frames, the manifest 7",
        "val/seq-1: is not complete (the dataset run did not finish it); rerun `scenegen dataset` with the same "
        "plan and --out"], out
