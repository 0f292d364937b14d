"""A domain-gap plan's real sequences (eval/plan_data.py): made from a folder of photos with the settings of their
`make` table, the SfM ground truth included (here with the structure from motion replaced by a recorder)."""

import numpy as np
import pytest
from PIL import Image

import eval.gt_real
from eval.plan import Budget, SequenceEntry
from eval.plan_data import _make_real
from scenegen.errors import UserError


@pytest.fixture
def photos(tmp_path):
    folder = tmp_path / "photos"
    folder.mkdir()
    for i in range(3):
        Image.fromarray(np.full((48, 64, 3), 40 * i, np.uint8)).save(folder / f"img_{100 + i}.jpg")
    return folder


def _sfm_options(monkeypatch, entry) -> list:
    seen = []

    def recorder(folder, options, log=print):
        seen.append(options)
        return {"registered_frames": 3, "frames": 3, "depth_pixels_per_frame": 10.0}

    monkeypatch.setattr(eval.gt_real, "compute_real_ground_truth", recorder)
    _make_real(entry, Budget(), log=lambda m: None)
    return seen


def test_the_make_table_sets_the_reference_sfm(monkeypatch, photos, tmp_path):
    make = {"photos": str(photos), "width": 64, "fx": 50.0, "gt": True, "matching": "exhaustive",
            "min_triangulation_angle": 5}
    (options,) = _sfm_options(monkeypatch, SequenceEntry("strict", "real", tmp_path / "strict", make, 0))
    assert options.matching == "exhaustive" and options.min_triangulation_angle == 5.0
    assert sorted(p.name for p in (tmp_path / "strict" / "rgb").iterdir())[:1] == ["000000.png"]
    make = {"photos": str(photos), "width": 64, "fx": 50.0, "gt": True}
    (options,) = _sfm_options(monkeypatch, SequenceEntry("plain", "real", tmp_path / "plain", make, 0))
    assert options.min_triangulation_angle == 0.0                 # every kept point, as gt-real's default
    assert _sfm_options(monkeypatch, SequenceEntry("no-gt", "real", tmp_path / "no-gt", dict(make, gt=False), 0)) == []


def test_a_missing_photo_folder_is_one_sentence(tmp_path):
    make = {"photos": str(tmp_path / "nowhere"), "fx": 50.0}
    with pytest.raises(UserError, match="photo folder"):
        _make_real(SequenceEntry("x", "real", tmp_path / "x", make, 0), Budget(), log=lambda m: None)
