"""The reconstruction that supervises a cross-validated real sequence (--real-supervision sfm in the report) is made
from the training folds' photos alone: no photo of the test fold enters it."""

import json

import pytest

from tests.paths import LEWIS_IMAGES

CAMERA_GPS_AGREEMENT_M = 25.0   # horizontal; GPS is good to ~5 m here, a stretch placed in its own frame is 100s off


@pytest.mark.slow
def test_the_sfm_of_a_training_fold_never_sees_the_test_fold(tmp_path, capsys):
    if not LEWIS_IMAGES.is_dir():
        pytest.skip(f"the shipped real photos are not at {LEWIS_IMAGES}")
    pytest.importorskip("pycolmap")
    from eval.folds import assign_folds
    from eval.plan import SequenceEntry
    from eval.plan_data import segments_from_numbers, sfm_fold_folder
    from eval.real_fixture import make_real_sequence
    from render.images import list_images
    from render.sequence import read_sequence

    photos = list_images(LEWIS_IMAGES)[:23]       # three runs of 8, 7 and 8 photos: one per fold
    folder = make_real_sequence(photos, tmp_path / "lewis", 320, 715.5, segments_from_numbers(photos, 4))
    seq = read_sequence(folder)
    entry = SequenceEntry("lewis", "real", folder, {"matching": "exhaustive"}, folds=3)
    folds = assign_folds(seq, 3)
    for k in range(3):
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
        if k == 1:
            _assert_separate_stretches_in_one_gps_frame(sub, stats)
            _assert_the_command_reports_each_stretch(seq, [p for p, f in enumerate(folds) if f != 1], tmp_path, capsys)


def _assert_the_command_reports_each_stretch(seq, positions, tmp_path, capsys):
    from eval.folds import write_subset
    from scenegen.cli import main

    photos = write_subset(seq, positions, tmp_path / "photos", {}, ground_truth=False)
    capsys.readouterr()
    assert main(["gt-real", str(photos), "--by-stretch", "--matching", "exhaustive"]) == 0
    out = capsys.readouterr().out
    assert "in 2 stretches reconstructed on their own" in out
    assert "stretch 0-7: registered" in out and "stretch 15-22: registered" in out


def _assert_separate_stretches_in_one_gps_frame(sub, stats):
    """The middle fold's training photos are two flights with the test fold between them: each is reconstructed
    on its own (one model over both folds one onto the other), and both are placed in one ENU frame by their GPS."""
    import numpy as np

    from eval.gps_alignment import gps_to_enu, sequence_gps

    assert stats["by_stretch"] and [s["frame_indices"] for s in stats["stretches"]] == [[0, 7], [15, 22]]
    assert all(s["registered_frames"] >= 3 for s in stats["stretches"])
    enu, _ = gps_to_enu(sequence_gps(sub), stats["gps_reference_lat_lon_alt"])
    assert stats["gps_reference_lat_lon_alt"] == list(sequence_gps(sub)[0])
    posed = [r for r in sub.frames if r.camera_to_world is not None]
    assert {r.index < 8 for r in posed} == {True, False}
    for r in posed:
        assert np.hypot(*(np.asarray(r.camera_to_world)[:2, 3] - enu[r.index][:2])) < CAMERA_GPS_AGREEMENT_M


def _frames_with_gps(indices, with_gps=True):
    from render.sequence import FrameRecord

    return [FrameRecord(i, f"rgb/{i:06d}.png", extra={"gps": [46.0 + 1e-4 * i, 7.0, 500.0]} if with_gps else {})
            for i in indices]


def _fake_reconstruct(metric_from: int):
    """A stand-in for gt_real.reconstruct: every frame registered, metric when its first index >= metric_from,
    failing on a stretch starting at 20."""
    import numpy as np

    from eval.gt_real import FrameGroundTruth
    from scenegen.errors import UserError

    def reconstruct(part, workdir, opts, log, reference):
        first = part.frames[0].index
        if first == 20:
            raise UserError("structure from motion registered no frames")
        frames = [FrameGroundTruth(r.index, np.eye(4), np.full((2, 2), 10.0, np.float32), np.ones((2, 2), bool), 4,
                                   0.5) for r in part.frames]
        return frames, {"metric_scale": first >= metric_from, "gps_rejected": [], "max_depth": 1000.0,
                        "sfm_registered_frames": len(frames), "registered_frames": len(frames), "reference": reference}
    return reconstruct


def test_stretches_are_runs_of_consecutive_frame_indices():
    from eval.gt_real_stretches import stretches
    from render.sequence import Sequence

    seq = Sequence(None, None, _frames_with_gps([0, 1, 2, 5, 6, 9]), None, {})
    assert stretches(seq) == [[0, 1, 2], [3, 4], [5]]


def test_stretches_that_cannot_join_the_metric_world_are_left_out_with_their_reason(tmp_path, monkeypatch):
    import eval.gt_real_stretches as by_stretch
    from eval.gt_real import GtRealOptions
    from render.sequence import Sequence

    monkeypatch.setattr(by_stretch, "reconstruct", _fake_reconstruct(metric_from=10))
    seq = Sequence(tmp_path, None, _frames_with_gps([3, 4, 5, 10, 11, 15, 20, 21]), None, {})
    frames, stats = by_stretch.ground_truth_by_stretch(seq, tmp_path, GtRealOptions(), log=lambda m: None)
    assert [f.index for f in frames] == [10, 11]                 # 3-5 not metric; 15 alone; 20-21 registered nothing
    assert stats["metric_scale"] and stats["registered_frames"] == 2 and stats["frames"] == 8
    assert stats["unregistered"] == [3, 4, 5, 15, 20, 21]
    reasons = [s.get("error", "") for s in stats["stretches"]]
    assert "no GPS scale" in reasons[0] and not reasons[1] and "single frame" in reasons[2] and "no frames" in reasons[3]
    assert {s.get("reference") for s in stats["stretches"] if "reference" in s} == {(46.0 + 3e-4, 7.0, 500.0)}


def test_no_stretch_registering_is_one_sentence(tmp_path, monkeypatch):
    import eval.gt_real_stretches as by_stretch
    from eval.gt_real import GtRealOptions
    from render.sequence import Sequence
    from scenegen.errors import UserError

    monkeypatch.setattr(by_stretch, "reconstruct", _fake_reconstruct(metric_from=0))
    seq = Sequence(tmp_path, None, _frames_with_gps([7, 20, 21]), None, {})
    with pytest.raises(UserError, match="in any of its 2 stretches"):
        by_stretch.ground_truth_by_stretch(seq, tmp_path, GtRealOptions(), log=lambda m: None)
