"""The learning-rate schedule: constant by default, Monodepth2's step decay when asked, the same rate at every step
of a run that was interrupted and resumed as of one that ran straight through."""

import json

import pytest

from scenegen.errors import UserError
from train.schedule import learning_rate

torch = pytest.importorskip("torch")
pytest.importorskip("kornia")

pytestmark = [pytest.mark.torch, pytest.mark.usefixtures("one_thread")]


def test_step_decay_divides_the_rate_for_the_last_quarter():
    rates = [learning_rate(2e-4, "step", s, 8, 0.75, 0.1) for s in range(8)]
    assert rates == [2e-4] * 6 + [pytest.approx(2e-5)] * 2
    assert {learning_rate(2e-4, "constant", s, 8, 0.75, 0.1) for s in range(8)} == {2e-4}


def test_bad_schedule_settings_are_one_sentence():
    from train.config import TrainConfig, validate

    for kw, flag in (({"lr_schedule": "cosine"}, "--lr-schedule"), ({"lr_decay": 0.0}, "--lr-decay"),
                     ({"lr_decay_at": 1.5}, "--lr-decay-at")):
        with pytest.raises(UserError, match=flag):
            validate(TrainConfig(data=["x"], **kw))


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    from train.analytic_scene import write_analytic_sequence

    return write_analytic_sequence(tmp_path_factory.mktemp("seq") / "toy", width=96, height=64, frames=12)


def _cfg(sequence, out, **kw):
    from train.config import TrainConfig

    return TrainConfig(data=[str(sequence)], out=str(out), resolution="96x64", batch_size=3, epochs=1000,
                       val_fraction=0.0, val_every=1, log_every=1000, max_steps=4, lr_schedule="step",
                       lr_decay_at=0.5, **kw)


def _train_records(run):
    return [r for r in map(json.loads, (run / "metrics.jsonl").read_text().splitlines()) if r["kind"] == "train"]


def test_a_resumed_run_follows_the_schedule_of_a_straight_one(sequence, tmp_path, monkeypatch):
    import train.trainer as trainer

    straight = _train_records(trainer.train(_cfg(sequence, tmp_path / "a"), log=lambda s: None))
    assert [r["lr"] for r in straight] == [2e-4, 2e-4, pytest.approx(2e-5), pytest.approx(2e-5)]

    real_loss, calls = trainer.training_loss, {"n": 0}

    def stopped_at_step_3(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real_loss(*args, **kwargs)

    monkeypatch.setattr(trainer, "training_loss", stopped_at_step_3)
    with pytest.raises(KeyboardInterrupt):
        trainer.train(_cfg(sequence, tmp_path / "b"), log=lambda s: None)
    monkeypatch.setattr(trainer, "training_loss", real_loss)
    resumed = _train_records(trainer.train(_cfg(sequence, tmp_path / "b", resume=True), log=lambda s: None))
    assert [(r["lr"], r["loss"]) for r in resumed] == [(r["lr"], r["loss"]) for r in straight]
