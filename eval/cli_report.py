"""`scenegen report --plan PLAN [--budget smoke] [--experiments A,B] --out DIR`: run a domain-gap plan and write
the report."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from eval.output import json_ready, write_metrics_doc
from eval.plan import load_plan
from eval.report.blocks import to_html, to_markdown
from eval.report.content import make_figures, sections
from eval.report_run import run_plan
from scenegen.errors import UserError

HELP = "run a domain-gap plan and write the report"


def add_arguments(parser) -> None:
    parser.add_argument("--plan", required=True, metavar="TOML", help="plan file, e.g. experiments/domain_gap.toml")
    parser.add_argument("--budget", default="full", help="budget table of the plan: smoke (minutes) or full")
    parser.add_argument("--out", required=True, metavar="DIR", help="report folder (report.html, report.md, "
                                                                     "metrics.json, figures/)")
    parser.add_argument("--experiments", default="", metavar="A,B,...",
                        help="train and report only these experiments of the plan (with the budget's settings, "
                             "the same runs folder and the checkpoints already there) instead of the budget's "
                             "experiments = [...]; the report's sections must still find the ones they name")
    parser.add_argument("--workers", type=int, default=1, metavar="N",
                        help="trainings run at once, each in its own process with an equal share of the cores")


def build_report(plan_path, budget: str, out, log=print, workers: int = 1, only: list[str] | None = None) -> Path:
    """Everything is computed and drawn in a temporary folder; only then does it replace out's files."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out} is a file; choose a folder")
    plan = load_plan(plan_path, budget, only)
    if workers < 1:
        raise UserError(f"--workers {workers} must be at least 1")
    doc, arrays = run_plan(plan, log, workers)
    doc = json_ready(doc)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        figs = make_figures(doc, arrays, staging / "figures")
        secs = sections(doc, figs)
        write_metrics_doc(staging / "metrics.json", doc)
        (staging / "report.html").write_text(to_html(doc["title"], secs, doc, staging / "figures"))
        (staging / "report.md").write_text(to_markdown(doc["title"], secs, doc))
        out.mkdir(exist_ok=True)
        (out / "figures").mkdir(exist_ok=True)
        for p in sorted(staging.rglob("*")):
            if p.is_file():
                os.replace(p, out / p.relative_to(staging))
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return out


def run(args) -> int:
    only = [name.strip() for name in args.experiments.split(",") if name.strip()]
    out = build_report(args.plan, args.budget, args.out, workers=args.workers, only=only)
    print(f"wrote {out / 'report.html'}, report.md, metrics.json and figures/")
    return 0


