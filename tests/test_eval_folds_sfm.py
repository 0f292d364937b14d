"""The reconstruction that supervises a cross-validated real sequence (--real-supervision sfm in the report) is made
from the training folds' photos alone: no photo of the test fold enters it."""

import json

import pytest

from tests.paths import LEWIS_IMAGES


@pytest.mark.slow
def test_the_sfm_of_a_training_fold_never_sees_the_test_fold(tmp_path):
    if not LEWIS_IMAGES.is_dir():
        pytest.skip(f"the shipped real photos are not at {LEWIS_IMAGES}")
    pytest.importorskip("pycolmap")
    from eval.folds import assign_folds
    from eval.plan import SequenceEntry
    from eval.plan_data import segments_from_numbers, sfm_fold_folder
    from eval.real_fixture import make_real_sequence
    from render.images import list_images
    from render.sequence import read_sequence

    photos = list_images(LEWIS_IMAGES)[:16]
    folder = make_real_sequence(photos, tmp_path / "lewis", 320, 715.5, segments_from_numbers(photos, 4))
    seq = read_sequence(folder)
    entry = SequenceEntry("lewis", "real", folder, {"matching": "exhaustive"}, folds=2)
    folds = assign_folds(seq, 2)
    for k in range(2):
        train = sfm_fold_folder(entry, seq, k, log=lambda m: None)
        sub = read_sequence(train)
        test_sources = {seq.frames[p].extra["source"] for p, f in enumerate(folds) if f == k}
        train_sources = {r.extra["source"] for r in sub.frames}
        assert train_sources == {seq.frames[p].extra["source"] for p, f in enumerate(folds) if f != k}
        assert not train_sources & test_sources
        stats = json.loads((train / "gt_real.json").read_text())
        assert stats["frames"] == len(train_sources) and stats["registered_frames"] >= 3
        assert any(r.depth is not None for r in sub.frames)
        assert sfm_fold_folder(entry, seq, k, log=lambda m: None) == train      # cached, not made again
