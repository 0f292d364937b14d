"""Where along the view the models of a domain-gap plan are right and wrong: δ1.25 and the signed log bias of each
band of ground-truth distance (eval/distance_errors.py), each model over its seeds, beside the trivial predictions
on every ground-truth pixel of the same frames.

    .venv/bin/python bench/error_by_distance.py --plan experiments/domain_gap.toml --budget cpu \\
        --models lewis_att_depth_all lewis_survey_canopy_att_depth_all --tests lewis:all \\
        --out reports/error-by-distance-lewis.json

A folded real test (`lewis`) scores seed i on its test fold i, as the report does; `lewis:all` scores every photo.
`--band-by level_ground` sorts the pixels into bands by the level ground of the camera's attitude instead of by
their noisy SfM distance (eval/distance_errors.py says why).
Models not yet trained are trained first (as `scenegen report` would, reusing finished runs).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.distance_errors import BAND_KEYS  # noqa: E402
from eval.output import write_metrics_doc  # noqa: E402
from eval.report.distance_section import distance_scores  # noqa: E402
from eval.report_run import trained_runner  # noqa: E402
from scenegen.errors import run_script  # noqa: E402


def _cell(rec: dict) -> str:
    if "delta_1.25" not in rec:
        return "-"
    spread = rec.get("std_seeds", {}).get("delta_1.25")
    text = f"{rec['delta_1.25']:.3f}" + (f" ± {spread:.3f}" if spread is not None else "")
    return f"{text} ({rec['log_bias']:+.3f})"


def print_table(test: str, doc: dict) -> None:
    """One row per band: pixels, then each model's and each trivial prediction's δ1.25 (± over seeds) and bias."""
    columns = [(m, doc["models"][m]["bands"]) for m in doc["models"]] + \
              [(b, doc["baselines"][b]["bands"]) for b in sorted(doc["baselines"])]
    by = "ground-truth distance" if doc.get("band_by", "truth") == "truth" else "the level ground's distance"
    print(f"\n{test}: δ1.25 by {by} (mean ± std over seeds; in brackets the mean ln(pred / gt) "
          "after median scaling, negative = too near)")
    print("| band (m) | pixels | " + " | ".join(name for name, _ in columns) + " |")
    print("|---" * (2 + len(columns)) + "|")
    for k, first in enumerate(columns[0][1]):
        band = f"{first['from_m']:g}-{first['to_m']:g}"
        print(f"| {band} | {first['n_pixels']} | " + " | ".join(_cell(bands[k]) for _, bands in columns) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", required=True)
    parser.add_argument("--budget", required=True)
    parser.add_argument("--models", nargs="+", required=True, help="experiments of the plan to score")
    parser.add_argument("--tests", nargs="+", required=True, help="test references: lewis:all, lewis (by fold), caliterra")
    parser.add_argument("--edges", nargs="+", type=float,
                        help="band edges in metres of ground-truth distance (default: 0 100 150 200 300 500 and the "
                             "test's own maximum, 1000 for real SfM depth)")
    parser.add_argument("--band-by", choices=BAND_KEYS, default="truth",
                        help="what sorts the pixels into bands: their ground-truth distance, or the distance the level "
                             "ground of the camera's attitude gives them (blind to the noise of the truth)")
    parser.add_argument("--workers", type=int, default=1, help="training processes for the models not yet trained")
    parser.add_argument("--seeds", type=int, nargs="+", help="train and score these seeds instead of the plan's")
    parser.add_argument("--out", help="write the bands to this JSON file")
    args = parser.parse_args()
    runner = trained_runner(args.plan, args.budget, args.models, args.tests, args.workers, args.seeds)
    docs = {}
    for test in args.tests:
        docs[test] = distance_scores(runner, list(args.models), test, args.edges, args.band_by)
        print_table(test, docs[test])
    if args.out:
        plan = runner.plan
        write_metrics_doc(args.out, {"plan": str(plan.path), "budget": plan.budget_name, "seeds": plan.seeds,
                                 "models": args.models, "tests": docs})
        print(f"\nwrote {args.out}")


if __name__ == "__main__":
    run_script(main)
