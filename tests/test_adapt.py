"""`scenegen adapt`: updates on a stream, scores of the frames ahead before and after each, exact resume after a
stop, and one sentence for a stream too short to learn from."""

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("kornia")

from eval.raycast_scene import write_raycast_sequence  # noqa: E402
from scenegen.errors import UserError  # noqa: E402

pytestmark = [pytest.mark.torch, pytest.mark.slow, pytest.mark.usefixtures("one_thread")]


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """A 'real' stream of 10 frames with ground truth (a ray-cast world marked real) and a start checkpoint."""
    from train.checkpoint import save_checkpoint
    from train.model_camera import ModelCamera
    from train.networks import DepthPoseModel

    root = tmp_path_factory.mktemp("adapt")
    stream = write_raycast_sequence(root / "stream", 41, 10, 96, 64, step_deg=2.0)
    meta = json.loads((stream / "meta.json").read_text())
    (stream / "meta.json").write_text(json.dumps({**meta, "kind": "real"}))
    torch.manual_seed(0)
    model = DepthPoseModel(min_depth=1.0, max_depth=1000.0, depth_output="log")
    start = root / "start.pt"
    save_checkpoint(start, model, (96, 64), {}, camera=ModelCamera.from_hfov(60.0, 96, 64).to_json())
    return root, stream, start


def _cfg(setup, out, **kw):
    from train.adapt import AdaptConfig

    root, stream, start = setup
    settings = dict(checkpoint=str(start), stream=str(stream), out=str(out), every=4, steps=2, batch_size=2)
    return AdaptConfig(**{**settings, **kw})


def test_adapt_scores_the_frames_ahead_before_and_after_each_update(setup, tmp_path):
    from train.adapt import run_adapt

    doc = run_adapt(_cfg(setup, tmp_path / "a"), log=lambda m: None)
    saved = json.loads((tmp_path / "a" / "adapt.json").read_text())
    assert saved["updates"] == doc["updates"]
    assert [u["frames_seen"] for u in doc["updates"]] == [4, 8]
    assert [u["frames_ahead"] for u in doc["updates"]] == [4, 2]
    for u in doc["updates"]:
        assert 0.0 <= u["before"] <= 1.0 and 0.0 <= u["after"] <= 1.0
    # "start": the starting checkpoint on the same frames ahead (the figure adapting has to beat)
    from render.sequence import read_sequence
    from train.adapt import score

    seq = read_sequence(saved["stream"])
    assert doc["updates"][0]["start"] == doc["updates"][0]["before"]
    assert doc["updates"][1]["start"] == score(setup[2], seq, [8, 9])
    # each update starts from the previous one: the second's "before" is the first's model on other frames
    from train.checkpoint import load_checkpoint

    first, second = (load_checkpoint(u["checkpoint"])["model"] for u in doc["updates"])
    assert any(not torch.equal(first[k], second[k]) for k in first)


def test_adapt_resumes_exactly_after_a_stop(setup, tmp_path):
    from train.adapt import run_adapt
    from train.checkpoint import load_checkpoint

    whole = run_adapt(_cfg(setup, tmp_path / "whole"), log=lambda m: None)
    run_adapt(_cfg(setup, tmp_path / "parts"), log=lambda m: None, stop_after=1)
    assert len(json.loads((tmp_path / "parts" / "adapt.json").read_text())["updates"]) == 1
    parts = run_adapt(_cfg(setup, tmp_path / "parts"), log=lambda m: None)
    strip = lambda d: [{k: v for k, v in u.items() if k != "checkpoint"} for u in d["updates"]]  # noqa: E731
    assert strip(parts) == strip(whole)
    a, b = (load_checkpoint(d["updates"][-1]["checkpoint"])["model"] for d in (whole, parts))
    assert all(torch.equal(a[k], b[k]) for k in a)
    with pytest.raises(UserError, match="other settings"):
        run_adapt(_cfg(setup, tmp_path / "parts", steps=3), log=lambda m: None)


def test_a_stream_too_short_is_one_sentence(setup, tmp_path):
    from train.adapt import run_adapt

    with pytest.raises(UserError, match="too short"):
        run_adapt(_cfg(setup, tmp_path / "short", every=12), log=lambda m: None)
    with pytest.raises(UserError, match="does not exist"):
        run_adapt(_cfg(setup, tmp_path / "x", stream=str(tmp_path / "nothing")), log=lambda m: None)
    assert not np.any([p.name == "adapt.json" for p in tmp_path.rglob("*")])


def test_the_first_update_can_wait_for_more_frames(setup, tmp_path):
    import hashlib

    from render.sequence import read_sequence
    from scenegen.config import to_json
    from train.adapt import fingerprint, run_adapt, update_points

    seq = read_sequence(setup[1])
    assert update_points(seq, 3) == [3, 6, 9]
    assert update_points(seq, 3, 5) == [5, 8]                 # later updates keep every --every frames
    with pytest.raises(UserError, match="first update after 10"):
        update_points(seq, 3, 10)
    with pytest.raises(UserError, match="--first-update 2"):
        run_adapt(_cfg(setup, tmp_path / "bad", first_update=2), log=lambda m: None)
    # the default leaves the fingerprint as it was before the setting existed: older adapt runs still resume
    cfg = _cfg(setup, tmp_path / "old")
    old = {k: v for k, v in to_json(cfg).items() if k not in ("out", "first_update")}
    assert fingerprint(cfg) == hashlib.sha256(json.dumps(old, sort_keys=True).encode()).hexdigest()[:16]
    assert fingerprint(_cfg(setup, tmp_path / "old", first_update=6)) != fingerprint(cfg)
    doc = run_adapt(_cfg(setup, tmp_path / "late", first_update=6), log=lambda m: None)
    assert [u["frames_seen"] for u in doc["updates"]] == [6]
