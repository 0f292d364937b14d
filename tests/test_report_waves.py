"""How a report trains its runs (eval/report_run.PlanRunner.train_all): a finished run is taken at once, so the runs
that start from it train in the same wave as everything else that is ready, and every run trains exactly once."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import pytest

import eval.report_run as report_run
from eval.report_run import PlanRunner


@dataclass
class FakeExperiment:
    deps: list[str] = field(default_factory=list)

    def depends_on(self) -> list[str]:
        return self.deps


def fake_runner(experiments: dict, finished: set[str], seeds=(0, 1)) -> PlanRunner:
    runner = PlanRunner.__new__(PlanRunner)
    runner.plan = SimpleNamespace(experiments=experiments, seeds=list(seeds))
    runner.checkpoints = {}
    runner._job = lambda name, i: Path(f"/runs/{name}/{i}/best.pt") if name in finished else (name, i)
    return runner


def test_a_finished_start_lets_its_fine_tunings_join_the_first_wave(monkeypatch):
    waves, trained = [], []
    experiments = {"start": FakeExperiment(), "ft": FakeExperiment(["start"]), "ft2": FakeExperiment(["ft"]),
                   "other": FakeExperiment()}
    runner = fake_runner(experiments, finished={"start"})
    wave = runner._wave
    monkeypatch.setattr(runner, "_wave", lambda todo: waves.append(sorted(jobs := wave(todo))) or jobs)
    monkeypatch.setattr(report_run, "run_training", lambda cfg: trained.append(cfg) or Path(f"/runs/{cfg[0]}/{cfg[1]}"))
    runner.train_all(workers=1)
    assert waves == [[("ft", 0), ("ft", 1), ("other", 0), ("other", 1)], [("ft2", 0), ("ft2", 1)]]
    assert sorted(trained) == sorted(k for w in waves for k in w)                 # each once
    assert set(runner.checkpoints) == {(n, i) for n in experiments for i in (0, 1)}
    assert runner.checkpoints[("start", 1)] == Path("/runs/start/1/best.pt")      # reused, not trained


def test_a_plan_trained_already_trains_nothing(monkeypatch):
    monkeypatch.setattr(report_run, "run_training", lambda cfg: pytest.fail(f"trained {cfg}"))
    runner = fake_runner({"start": FakeExperiment(), "ft": FakeExperiment(["start"])}, finished={"start", "ft"})
    runner.train_all(workers=2)
    assert runner.checkpoints[("ft", 1)] == Path("/runs/ft/1/best.pt")


def test_runs_that_wait_on_each_other_are_an_error():
    runner = fake_runner({"a": FakeExperiment(["b"]), "b": FakeExperiment(["a"])}, finished=set(), seeds=(0,))
    with pytest.raises(RuntimeError, match="runs wait on each other"):
        runner.train_all(workers=1)
