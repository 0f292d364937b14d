"""Score trained models of a domain-gap plan on chosen tests without the rest of the report: the report's own scoring
(eval/report/matrix_section.score_tests: camera-aware inference, every seed, the trivial predictions on the pixels
each model saw), printed as one table per test. For the camera study and the real-signal rows when the whole report
(realism, features, SGBM, every experiment on every matrix test) would take longer than there is.

    .venv/bin/python bench/camera_study.py --plan experiments/domain_gap.toml --budget quick \\
        --models syn_depth lewis_depth caliterra_depth photo_depth --tests lewis:all caliterra syn_test:test \\
        --out reports/camera-study.json

Models not yet trained are trained first (as `scenegen report` would, reusing finished runs).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.output import write_metrics_doc  # noqa: E402
from eval.report.matrix_section import HEADLINE, score_tests  # noqa: E402
from eval.report_run import trained_runner  # noqa: E402
from scenegen.errors import run_script  # noqa: E402


def _cell(agg: dict) -> str:
    value, spread = agg.get(HEADLINE), agg.get("std_seeds", {}).get(HEADLINE)
    if value is None:
        return "-"
    return f"{value:.3f}" + (f" ± {spread:.3f}" if spread is not None else "")


def print_tables(groups: dict, models: list[str]) -> None:
    """Per test: each model's δ1.25 (mean ± spread over seeds), the constant and the fitted plane on the pixels the
    model saw, and the trivial predictions on every ground-truth pixel."""
    for test, g in groups.items():
        print(f"\n{test}  ({HEADLINE}, median-scaled; mean ± sample std over seeds)")
        trivial = sorted(g["baselines"])
        print("| model | " + " | ".join([HEADLINE] + [f"{b} (same px)" for b in trivial]) + " |")
        print("|---" * (2 + len(trivial)) + "|")
        for m in models:
            own = g["own_baselines"][m]
            print(f"| {m} | " + " | ".join([_cell(g["experiments"][m])] + [_cell(own[b]) for b in trivial]) + " |")
        print("| (all GT pixels) | " + " | ".join(["-"] + [_cell(g["baselines"][b]) for b in trivial]) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", required=True)
    parser.add_argument("--budget", required=True)
    parser.add_argument("--models", nargs="+", required=True, help="experiments of the plan to score")
    parser.add_argument("--tests", nargs="+", required=True, help="test references: lewis:all, caliterra, syn_test:test")
    parser.add_argument("--workers", type=int, default=1, help="training processes for the models not yet trained")
    parser.add_argument("--seeds", type=int, nargs="+", help="train and score these seeds instead of the plan's")
    parser.add_argument("--flip-average", action="store_true",
                        help="score every model with test-time flip averaging (train/inference.py)")
    parser.add_argument("--checkpoint", choices=["best", "last"], default="best",
                        help="score each run's best.pt (chosen on its validation worlds, the report's choice) or "
                             "last.pt (the end of the run: where a decayed learning rate leaves it)")
    parser.add_argument("--out", help="write the scores (the report's group documents) to this JSON file")
    args = parser.parse_args()
    runner = trained_runner(args.plan, args.budget, args.models, args.tests, args.workers, args.seeds)
    runner.flip_average |= args.flip_average            # on where the budget or the command asks for it
    runner.score_last = args.checkpoint == "last"
    scores = score_tests(runner, list(args.models), list(args.tests))
    print_tables(scores["groups"], list(args.models))
    if args.out:
        plan = runner.plan
        write_metrics_doc(args.out, {
            "plan": str(plan.path), "budget": plan.budget_name, "seeds": plan.seeds, "models": args.models,
            "tests": args.tests, "flip_average": runner.flip_average, "checkpoint": args.checkpoint,
            "groups": scores["groups"]})
        print(f"\nwrote {args.out}")


if __name__ == "__main__":
    run_script(main)
