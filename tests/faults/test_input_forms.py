"""Inputs in the forms people have them: a photogrammetry project folder (photos under images/), mixed image
types and upper-case extensions, a video with an upper-case extension; and one writer per output folder."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from scenegen.atomic import folder_lock
from tests.faults.helpers import assert_one_clear_sentence, run_cli

FLAGS = ["--focal-mm", "4.5", "--sensor-mm", "6.0"]


def _photo(i: int) -> Image.Image:
    rng = np.random.default_rng(i)
    return Image.fromarray(rng.integers(0, 255, (48, 64, 3), dtype=np.uint8))


def test_photogrammetry_project_with_mixed_and_upper_case_photos(tmp_path, capsys):
    pytest.importorskip("torch")
    project = tmp_path / "odm-project"
    (project / "images").mkdir(parents=True)
    (project / "opensfm").mkdir()
    (project / "opensfm" / "reconstruction.json").write_text("[]")
    _photo(1).save(project / "images" / "DJI_0001.JPG", quality=95)
    _photo(2).save(project / "images" / "DJI_0002.jpeg", quality=95)
    _photo(3).save(project / "images" / "DJI_0003.PNG")
    code, out, err = run_cli(["import-real", project, "--out", tmp_path / "seq", *FLAGS], capsys)
    assert code == 0, err
    assert "photogrammetry project" in out
    cams = json.loads((tmp_path / "seq" / "cameras.json").read_text())
    assert [f["source"] for f in cams["frames"]] == ["DJI_0001.JPG", "DJI_0002.jpeg", "DJI_0003.PNG"]
    assert json.loads((tmp_path / "seq" / "meta.json").read_text())["source"] == str(project / "images")


def test_video_with_an_upper_case_extension(tmp_path, capsys):
    pytest.importorskip("torch")
    from tests.test_train_cli import _write_video

    video = tmp_path / "FLIGHT.MP4"
    _write_video(video, [np.asarray(_photo(i)) for i in range(4)])
    code, _, err = run_cli(["import-real", video, "--out", tmp_path / "seq", *FLAGS], capsys)
    assert code == 0, err
    assert len(json.loads((tmp_path / "seq" / "cameras.json").read_text())["frames"]) == 4


def test_a_second_render_into_the_same_folder_is_refused(tmp_path, capsys):
    """While one render holds its output folder, another (same settings, so it would resume) is refused at once."""
    out = tmp_path / "seq"
    (tmp_path / "world.toml").write_text("[world]\nsize_m = 400.0\nrural_grid_m = 5.0\nurban_grid_m = 8.0\n")
    argv = ["render", "--out", out, "--frames", "2", "--resolution", "32x24", "--config", tmp_path / "world.toml"]
    with folder_lock(out, "scenegen render"):
        code, _, err = run_cli(argv, capsys)
    line = assert_one_clear_sentence(code, err)
    assert code == 2 and "another scenegen render is writing" in line
    assert not any(p.is_file() for p in Path(out).rglob("*"))
