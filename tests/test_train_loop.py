"""The training loop on an exactly ray-cast toy sequence: it learns, resumes exactly, stops on NaN, respects cuts."""

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("kornia")

from render.sequence import FrameRecord  # noqa: E402
from scenegen.errors import UserError  # noqa: E402
from train.analytic_scene import write_analytic_sequence  # noqa: E402
from train.config import TrainConfig  # noqa: E402
from train.datasets import epoch_order  # noqa: E402
from train.triplets import cut_after, runs, triplets_in_runs  # noqa: E402

pytestmark = [pytest.mark.torch, pytest.mark.usefixtures("one_thread")]


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    return write_analytic_sequence(tmp_path_factory.mktemp("seq") / "toy", width=96, height=64, frames=12)


def _cfg(sequence, out, **kw):
    base = dict(data=[str(sequence)], out=str(out), resolution="96x64", batch_size=4, epochs=1000,
                val_fraction=0.0, val_every=1000, log_every=1000)
    base.update(kw)
    return TrainConfig(**base)


def _train_losses(run):
    return [r["loss"] for r in map(json.loads, (run / "metrics.jsonl").read_text().splitlines()) if r["kind"] == "train"]


def test_training_learns_depth_of_toy_world(sequence, tmp_path):
    from render.sequence import read_sequence
    from scenegen.depth_metrics import image_metrics
    from train.inference import load_predictor
    from train.trainer import train

    run = train(_cfg(sequence, tmp_path / "run", max_steps=40), log=lambda s: None)
    for name in ("config.json", "metrics.jsonl", "last.pt", "best.pt", "curves.png"):
        assert (run / name).is_file(), name
    losses = _train_losses(run)
    assert np.mean(losses[-5:]) < 0.7 * np.mean(losses[:5])
    seq, predictor = read_sequence(sequence), load_predictor(run / "best.pt")
    net, const = [], []
    for i in (3, 6, 9):
        gt, mask = seq.depth(i), seq.mask(i)
        net.append(image_metrics(predictor.predict(seq.rgb(i)), gt, mask)["delta_1.25"])
        const.append(image_metrics(np.ones_like(gt), gt, mask)["delta_1.25"])
    assert np.mean(net) > np.mean(const) + 0.15, (net, const)


def test_resume_gives_the_same_losses(sequence, tmp_path):
    from train.trainer import train

    straight = train(_cfg(sequence, tmp_path / "a", max_steps=4, batch_size=3), log=lambda s: None)
    train(_cfg(sequence, tmp_path / "b", max_steps=2, batch_size=3), log=lambda s: None)
    with pytest.raises(UserError, match="--resume"):
        train(_cfg(sequence, tmp_path / "b", max_steps=4, batch_size=3), log=lambda s: None)
    resumed = train(_cfg(sequence, tmp_path / "b", max_steps=4, batch_size=3, resume=True), log=lambda s: None)
    assert _train_losses(straight) == _train_losses(resumed)
    assert len(_train_losses(resumed)) == 4


def test_only_a_run_that_reached_its_end_is_finished(sequence, tmp_path):
    """`scenegen report` reuses finished runs only; an interrupted one (best.pt already written) is resumed."""
    from train.runlog import MetricsLog
    from train.trainer import train

    run = train(_cfg(sequence, tmp_path / "r", max_steps=2, batch_size=3, val_every=1), log=lambda s: None)
    log = MetricsLog(run / "metrics.jsonl")
    assert log.finished() and log.records()[-1]["step"] == 2
    lines = (run / "metrics.jsonl").read_text().splitlines()
    (run / "metrics.jsonl").write_text("\n".join(lines[:-1]) + "\n")  # as if stopped before the end
    assert (run / "best.pt").is_file() and not log.finished()


def test_nan_loss_stops_and_keeps_last_good_checkpoint(sequence, tmp_path, monkeypatch):
    import train.trainer as trainer
    from train.checkpoint import load_checkpoint

    real_loss, calls = trainer.training_loss, {"n": 0}

    def poisoned(*args, **kwargs):
        calls["n"] += 1
        out = real_loss(*args, **kwargs)
        if calls["n"] == 3:
            out["loss"] = out["loss"] * float("nan")
        return out

    monkeypatch.setattr(trainer, "training_loss", poisoned)
    with pytest.raises(UserError, match="became nan at step 3.*last good checkpoint"):
        trainer.train(_cfg(sequence, tmp_path / "r", max_steps=5, batch_size=2, val_every=1), log=lambda s: None)
    assert load_checkpoint(tmp_path / "r" / "last.pt")["step"] == 2


def _frames(indices, segments=None, times=None):
    return [FrameRecord(index=i, rgb=f"rgb/{i:06d}.png", segment=(segments or [0] * len(indices))[k],
                        timestamp=None if times is None else times[k]) for k, i in enumerate(indices)]


def test_triplets_never_straddle_a_cut():
    frames = _frames([0, 1, 2, 3, 4, 5, 6, 7, 8, 9], segments=[0, 0, 0, 0, 1, 1, 1, 1, 1, 1],
                     times=[0, 1, 2, 3, 4, 5, 6, 20, 21, 22])
    frames += _frames([12, 13, 14], segments=[1, 1, 1], times=[23, 24, 25])  # numbering gap 9 -> 12
    cuts = cut_after(frames)
    assert list(np.flatnonzero(cuts)) == [3, 6, 9]
    for offset in (1, 2):
        for triplet in triplets_in_runs(runs(frames), offset):
            left, right = triplet[0], triplet[2]
            assert not cuts[left:right].any(), triplet
    assert triplets_in_runs(runs(frames), 1) == [(0, 1, 2), (1, 2, 3), (4, 5, 6), (7, 8, 9), (10, 11, 12)]
    assert triplets_in_runs(runs(frames, (0, 3)), 1) == [(0, 1, 2)]


def test_every_frame_of_a_run_is_a_reference_with_references_all():
    frames = _frames(list(range(10)) + [12, 13, 14], segments=[0] * 4 + [1] * 9, times=list(range(7)) + [20, 21, 22, 23, 24, 25])
    cuts = cut_after(frames)
    for offset in (1, 2, 3):
        centred = triplets_in_runs(runs(frames), offset)
        every = triplets_in_runs(runs(frames), offset, "all")
        assert set(centred) <= set(every)
        for left, ref, right in every:
            assert not cuts[min(left, ref):max(ref, right)].any(), (left, ref, right)
            assert abs(ref - left) == offset and abs(right - ref) == offset, (left, ref, right)
        # every frame with a neighbour `offset` away inside its run is a reference, once (in a run of 3 at offset 2
        # the middle frame has none)
        expected = [p for run in runs(frames) for i, p in enumerate(run) if i >= offset or i + offset < len(run)]
        assert [t[1] for t in every] == expected, offset
    # run [0, 1, 2, 3] at offset 2: the two ends and the frames beside them use their one neighbour twice
    assert triplets_in_runs([[0, 1, 2, 3]], 2, "all") == [(2, 0, 2), (3, 1, 3), (0, 2, 0), (1, 3, 1)]
    with pytest.raises(ValueError):
        triplets_in_runs([[0, 1, 2]], 1, "some")


def test_references_all_trains_on_every_frame_of_the_toy_world(sequence, tmp_path):
    from train.trainer import build_data, train

    centred, _, _ = build_data(_cfg(sequence, tmp_path / "c", frame_offset=2))
    every, _, _ = build_data(_cfg(sequence, tmp_path / "a", frame_offset=2, references="all"))
    assert (sum(map(len, centred.pools)), sum(map(len, every.pools))) == (8, 12)
    run = train(_cfg(sequence, tmp_path / "run", max_steps=6, frame_offset=2, references="all"), log=lambda s: None)
    start = json.loads((run / "metrics.jsonl").read_text().splitlines()[0])
    assert start["train_triplets"] == 12
    assert json.loads((run / "config.json").read_text())["references"] == "all"
    assert np.isfinite(_train_losses(run)).all()


def test_references_must_be_a_known_rule(tmp_path, capsys):
    from scenegen.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["train", "--data", str(tmp_path), "--references", "ends"])
    assert exit_.value.code != 0
    assert "--references" in capsys.readouterr().err


def test_mix_draws_real_elements_at_the_asked_rate():
    order = epoch_order(2000, 500, 0.3, seed=1, epoch=0)
    share = np.mean([pool for pool, _ in order])
    assert abs(share - 0.3) < 0.03
    assert order == epoch_order(2000, 500, 0.3, seed=1, epoch=0)
    assert order != epoch_order(2000, 500, 0.3, seed=1, epoch=1)
    plain = epoch_order(5, 3, None, seed=0, epoch=0)
    assert sorted(plain) == [(0, i) for i in range(5)] + [(1, i) for i in range(3)]


def test_bf16_training_runs_and_learns_like_fp32(sequence, tmp_path):
    """--precision bf16 (autocast around the network): finite, float32 outputs, and the loss falls as with fp32."""
    from train.trainer import train

    runs = {p: train(_cfg(sequence, tmp_path / p, max_steps=12, precision=p), log=lambda s: None) for p in ("fp32", "bf16")}
    losses = {p: _train_losses(run) for p, run in runs.items()}
    assert all(np.isfinite(losses["bf16"]))
    assert np.mean(losses["bf16"][-3:]) < 0.9 * np.mean(losses["bf16"][:3])
    assert losses["bf16"][0] == pytest.approx(losses["fp32"][0], rel=0.02)  # same start, up to bf16 rounding


def test_a_fresh_run_does_not_append_to_the_log_of_one_that_died_before_its_first_checkpoint(sequence, tmp_path):
    from train.trainer import train

    out = tmp_path / "r"
    out.mkdir()
    (out / "metrics.jsonl").write_text(json.dumps({"kind": "train", "step": 1, "loss": 9.0}) + "\n")
    train(_cfg(sequence, out, max_steps=2, batch_size=3), log=lambda s: None)
    records = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert records[0]["kind"] == "start" and 9.0 not in [r.get("loss") for r in records]
