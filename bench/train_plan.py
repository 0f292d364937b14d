"""Train every run of a domain-gap plan's budget without writing the report (`scenegen report` reuses the finished
runs and only evaluates): for spreading a long report over several sittings, or training while data is still being
rendered for other experiments.

    .venv/bin/python bench/train_plan.py --plan experiments/domain_gap.toml --budget quick --workers 2 \\
        --experiments lewis_depth real_sfm
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.plan import load_plan  # noqa: E402
from eval.report_run import PlanRunner  # noqa: E402
from scenegen.errors import run_script  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", required=True)
    parser.add_argument("--budget", required=True)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--experiments", nargs="*", default=[], help="only these (and what they start from)")
    parser.add_argument("--seeds", type=int, nargs="+", help="train these seeds instead of the plan's")
    args = parser.parse_args()
    plan = load_plan(args.plan, args.budget)
    if args.experiments:
        plan.narrow(args.experiments)
    if args.seeds:
        plan.use_seeds(args.seeds)
    runner = PlanRunner(plan)
    runner.prepare_data()
    runner.train_all(args.workers)
    print(f"trained: {', '.join(sorted({n for n, _ in runner.checkpoints}))}")


if __name__ == "__main__":
    run_script(main)
