"""The report's camera study: synthetic-only models trained on the default plan, on plans matched to each real
target by `scenegen match-real`, and on a plan randomised over both targets, each tested on every real target (all
of its photos, "<sequence>:all": none of these models saw a real frame) and on synthetic test worlds, side by
side, with the trivial predictions on the same pixels (a model of another aspect sees only part of a photo)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from eval.report.matrix_section import score_tests

if TYPE_CHECKING:
    from eval.report_run import PlanRunner


def camera_section(runner: PlanRunner) -> dict:
    """[camera] models = [...], tests = [...]: every model on every test (eval/report/matrix_section.score_tests)."""
    table = runner.plan.camera
    if not table.get("models"):
        return {}
    models, tests = list(table["models"]), list(table["tests"])
    scores = score_tests(runner, models, tests)
    experiments = runner.plan.experiments
    return {"models": models, "tests": tests, "groups": scores["groups"],
            "labels": {m: experiments[m].label for m in models},
            "trained_on": {m: experiments[m].data for m in models}}
