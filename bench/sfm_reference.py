"""How much of a real test's error is its reference's: the models of a domain-gap plan and the trivial predictions
scored on a real sequence's SfM depth as `gt-real` writes it and again with only the points whose viewing rays meet
at a wide enough angle (`gt-real --min-triangulation-angle`), whole frames and band by band of distance.

A point triangulated from rays that meet at a small angle (far land seen from a short stretch of flight) has a depth
error of about the rays' angular error divided by that angle, skewed far; where such points are many, every smooth
prediction looks too near in the far bands. If the trivial level ground gains much more than a model on the
well-triangulated points, the far-band error of the model is its own; if both gain alike, it was the reference's.

    .venv/bin/python bench/sfm_reference.py --plan experiments/domain_gap.toml --budget cpu \\
        --models lewis_att_depth_all lewis_survey_wide_att_depth_all --test lewis:all --angles 2 5 \\
        --out reports/lewis-sfm-reference-cpu.json

The filtered references are reconstructed again from the test's own frames (a copy under a temporary folder, the
same seeded, single-threaded SfM as the plan's: the same model, fewer points kept), about a minute each for the 42
lewis photos.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.distance_errors import BAND_KEYS, DEFAULT_EDGES_M, combine_band_runs, distance_errors  # noqa: E402
from eval.evaluate import EvalSettings, evaluate, predictor_source  # noqa: E402
from eval.gt_real import STATS_FILE, GtRealOptions, compute_real_ground_truth  # noqa: E402
from eval.output import write_metrics_doc  # noqa: E402
from eval.report.matrix_section import whole_frame  # noqa: E402
from eval.report_run import trained_runner  # noqa: E402
from render.sequence import read_sequence  # noqa: E402
from scenegen.errors import UserError, run_script  # noqa: E402


def filtered_reference(folder: Path, angle: float, matching: str, tmp: Path) -> Path:
    """A copy of the real sequence with its SfM depth made again, keeping points seen at angle degrees or more."""
    copy = tmp / f"{folder.name}-angle-{angle:g}"
    shutil.copytree(folder, copy)
    compute_real_ground_truth(copy, GtRealOptions(matching=matching, min_triangulation_angle=angle), log=lambda m: None)
    return copy


def headline(seq, source, baselines: bool = False) -> tuple[float, dict]:
    """The δ1.25 of the test (mean over frames, as every table) and, with ``baselines``, the trivial predictions' on
    the same pixels."""
    doc = evaluate([seq], source, EvalSettings(baselines=baselines))
    name = next(iter(doc["aggregate"]))
    trivial = {b: r["delta_1.25"] for b, r in doc["baselines"][name].items() if r} if baselines else {}
    return doc["aggregate"][name]["delta_1.25"], trivial


def score_reference(runner, path: Path, models: list[str], band_by: str) -> dict:
    """Every model over its seeds and the trivial predictions on one reference: the headline and the bands."""
    seq = read_sequence(path)
    stats = json.loads((path / STATS_FILE).read_text())
    trivial = distance_errors([seq], whole_frame, DEFAULT_EDGES_M, band_by=band_by)["baselines"]
    _, trivial_headline = headline(seq, whole_frame, baselines=True)
    out = {"points_kept": stats["points3D_kept"], "depth_pixels_per_frame": stats["depth_pixels_per_frame"],
           "models": {}, "baselines": {b: {"delta_1.25": trivial_headline.get(b), "bands": bands}
                                       for b, bands in trivial.items()}}
    for m in models:
        values, band_runs = [], []
        for i in range(len(runner.plan.seeds)):
            source = predictor_source(runner.predictor(m, i))
            values.append(headline(seq, source)[0])
            band_runs.append(distance_errors([seq], source, DEFAULT_EDGES_M, baselines=False, band_by=band_by)["source"])
        out["models"][m] = {"delta_1.25": float(np.mean(values)),
                            "std_seeds": float(np.std(values, ddof=1)) if len(values) > 1 else 0.0,
                            "per_seed": values, "bands": combine_band_runs(band_runs)}
    return out


def _bands_text(bands: list[dict]) -> str:
    return " ".join(f"{b['delta_1.25']:.3f} ({b['log_bias']:+.3f})" if "delta_1.25" in b else "-" for b in bands)


def print_reference(label: str, doc: dict) -> None:
    print(f"\n{label} ({doc['points_kept']} points, {doc['depth_pixels_per_frame']:.0f} depth pixels a frame): "
          f"δ1.25 (mean over frames, ± over seeds) | per band {list(DEFAULT_EDGES_M)} m: δ1.25 (mean ln(pred / gt))")
    for m, r in doc["models"].items():
        print(f"  {m}: {r['delta_1.25']:.3f} ± {r['std_seeds']:.3f} | {_bands_text(r['bands'])}")
    for b, r in doc["baselines"].items():
        print(f"  {b}: {r['delta_1.25']:.3f} | {_bands_text(r['bands'])}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", required=True)
    parser.add_argument("--budget", required=True)
    parser.add_argument("--models", nargs="+", required=True, help="experiments of the plan to score")
    parser.add_argument("--test", required=True, help="one real test of the plan, unfolded (e.g. lewis:all)")
    parser.add_argument("--angles", nargs="+", type=float, default=[2.0, 5.0],
                        help="minimum triangulation angles (degrees) of the filtered references")
    parser.add_argument("--matching", default="exhaustive", choices=["exhaustive", "sequential"],
                        help="the SfM matching the plan's reference was made with")
    parser.add_argument("--band-by", choices=BAND_KEYS, default="truth")
    parser.add_argument("--workers", type=int, default=1, help="training processes for the models not yet trained")
    parser.add_argument("--seeds", type=int, nargs="+", help="train and score these seeds instead of the plan's")
    parser.add_argument("--out", help="write the figures to this JSON file")
    args = parser.parse_args()
    runner = trained_runner(args.plan, args.budget, args.models, [args.test], args.workers, args.seeds)
    sequences = runner.frames_of(args.test)
    if len(sequences) != 1 or not runner.is_real(args.test):
        raise UserError(f"{args.test} is not one real sequence: name an unfolded real test, e.g. lewis:all")
    folder = Path(sequences[0].folder)
    references = {"every kept point": folder}
    docs = {}
    with tempfile.TemporaryDirectory(prefix="sfm-reference-") as tmp:
        for angle in args.angles:
            references[f"triangulation angle >= {angle:g} deg"] = filtered_reference(folder, angle, args.matching,
                                                                                   Path(tmp))
        for label, path in references.items():
            docs[label] = score_reference(runner, path, list(args.models), args.band_by)
            print_reference(label, docs[label])
    if args.out:
        write_metrics_doc(args.out, {"plan": args.plan, "budget": args.budget, "test": args.test,
                                 "band_by": args.band_by, "edges": list(DEFAULT_EDGES_M),
                                 "references": docs})
        print(f"\nwrote {args.out}")


if __name__ == "__main__":
    run_script(main)
