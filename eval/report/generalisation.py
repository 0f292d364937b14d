"""The report's self-improvement study: a model fine-tuned (self-supervised) on an unseen set B, alone or with A,
scored on both after every epoch."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from eval.evaluate import EvalSettings, evaluate, predictor_source

if TYPE_CHECKING:
    from eval.report_run import PlanRunner

HEADLINE = "delta_1.25"

def generalisation_section(runner: PlanRunner) -> dict:
    """Self-improvement (first seed): the model fine-tuned on the unseen B, alone or with A, epoch by epoch."""
    g = runner.plan.generalisation
    if not g:
        return {}
    base, a, b = g["model"], g["a"], g["b"]
    budget = runner.plan.budget
    out = {"model": base, "a": a, "b": b, "epochs": list(range(budget.finetune_epochs + 1)),
           "steps_per_epoch": budget.finetune_steps, "seed": runner.plan.seeds[0]}
    settings = EvalSettings(max_frames=budget.eval_frames, baselines=False)

    def score(ckpt: Path, ref: str) -> float:
        from train.inference import load_predictor

        source = predictor_source(load_predictor(ckpt, "cpu"))
        values = [evaluate([q], source, settings)["aggregate"][q.name][HEADLINE] for q in runner.frames_of(ref)]
        return float(np.mean(values))

    def folders(ref: str) -> list[str]:
        return [str(f) for _, f in runner.test_columns(ref, 0)]

    start = runner.checkpoint(base, 0)
    a0, b0 = score(start, a), score(start, b)
    for mode in ("b_only", "combined"):
        ckpt, curve_a, curve_b = start, [a0], [b0]
        for epoch in range(1, budget.finetune_epochs + 1):
            sets = [b] if mode == "b_only" else [a, b]
            data = [f for s in sets if not runner.is_real(s) for f in folders(s)]
            real = [f for s in sets if runner.is_real(s) for f in folders(s)]
            mix = 0.5 if data and real else None
            # Self-supervised, as the paper's: B's depth is what the scores measure, never what trains.
            ckpt = runner.train_run(runner.plan.runs / runner.plan.budget_name / f"gen-{base}-{mode}-e{epoch}", data, real,
                               mix, ckpt, budget.finetune_steps, 1, runner.plan.seeds[0])
            curve_a.append(score(ckpt, a))
            curve_b.append(score(ckpt, b))
        out[mode] = {"a": curve_a, "b": curve_b}
    out["note"] = ("fine-tuning is self-supervised on B's own frames (the paper's self-improvement: B's depth is "
                   f"never used); A {'real' if runner.is_real(a) else 'synthetic'}, "
                   f"B {'real' if runner.is_real(b) else 'synthetic'}")
    return out
