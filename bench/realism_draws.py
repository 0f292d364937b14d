"""How far the realism figures move with the worlds that happen to be drawn: disjoint draws of N synthetic sequences
from a pool (a dataset's sequences/ folder, or any sequence folders), each measured against the same real photos by
`scenegen realism`'s own measurement (eval/realism/measure.py), with the spread over draws printed beside the spread
over classifier seeds. A protocol is large enough when independent draws agree within their seed spread (issue 17:
two protocols on different world seeds disagreed by 4x in FWD).

    .venv/bin/python bench/realism_draws.py --pool data/domain-gap/quick/lewis_syn/sequences --worlds 6 12 \\
        --draws 3 --seeds 2 --out reports/realism-draws.json

Every draw holds each scene x trajectory kind of the pool as evenly as the pool allows (sequence names start with
<scene>-<trajectory>-), and draws of one size never share a sequence.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.realism.classifier import ClassifierSettings  # noqa: E402
from eval.realism.crops import CropSettings  # noqa: E402
from eval.realism.inputs import sequence_folders, stratified_order, under_clear_sky  # noqa: E402
from eval.realism.measure import RealismSettings, measure_realism  # noqa: E402
from scenegen.atomic import atomic_write_json  # noqa: E402
from scenegen.errors import UserError, run_script  # noqa: E402

REAL = ("../shared/data/real/lewis/images", "../shared/data/real/caliterra/images")
FIGURES = ("fwd", "classifier_accuracy")


def draws_of(order: list[Path], worlds: int, draws: int) -> list[list[Path]]:
    if worlds * draws > len(order):
        raise UserError(f"{draws} disjoint draws of {worlds} worlds need {worlds * draws} sequences; the pool has "
                        f"{len(order)}")
    return [order[k * worlds:(k + 1) * worlds] for k in range(draws)]


def spread(values: list[float]) -> float:
    return float(np.std(values, ddof=1)) if len(values) > 1 else 0.0


def crop_means(result: dict) -> dict:
    """Mean L*, a*, b*, chroma, spread of L*, local contrast and spectrum slope of the synthetic crops and of the two
    real halves (seed 0's)."""
    st = result["statistics"]

    def of(side: str) -> dict:
        lab = st["colour_lab"][side]
        return {"L": lab["mean"][0], "a": lab["mean"][1], "b": lab["mean"][2], "L_std": lab["std"][0],
                "chroma": lab.get("chroma_mean"), "local_contrast": st["local_contrast"][side]["mean"],
                "spectrum_slope": st["spectrum_slope"][side]["mean"]}
    return {side: of(side) for side in ("synthetic", "real_a", "real_b")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pool", nargs="+", required=True, help="a folder of sequence folders, or sequence folders")
    ap.add_argument("--worlds", type=int, nargs="+", default=[6, 12], help="sequences per draw (one row each)")
    ap.add_argument("--draws", type=int, default=3, help="disjoint draws per size")
    ap.add_argument("--seeds", type=int, default=2, help="crop and classifier seeds per draw")
    ap.add_argument("--crops-per-image", type=int, default=CropSettings().per_image)
    ap.add_argument("--classifier-steps", type=int, default=ClassifierSettings().steps)
    ap.add_argument("--real", nargs="+", default=list(REAL))
    ap.add_argument("--pixels-per-radian", type=float, default=None,
                    help="compare at this angular scale (default: the coarsest of the inputs)")
    ap.add_argument("--shuffle-seed", type=int, default=0)
    ap.add_argument("--clear-sky", action="store_true",
                    help="draw only the pool's sequences under a clear sky without rain (the weather of a sunny survey)")
    ap.add_argument("--out", help="write every draw's realism figures to this JSON file")
    args = ap.parse_args()
    pool = sequence_folders(args.pool)
    if args.clear_sky:
        pool = [p for p in pool if under_clear_sky(p)]
    order = stratified_order(pool, args.shuffle_seed)
    crop = CropSettings(per_image=args.crops_per_image, pixels_per_radian=args.pixels_per_radian)
    settings = RealismSettings(crop=crop,
                               classifier=ClassifierSettings(steps=args.classifier_steps), seeds=args.seeds)
    rows, doc = [], {"pool": [str(p) for p in pool], "settings": vars(args), "sizes": []}
    for worlds in args.worlds:
        results, draws = [], draws_of(order, worlds, args.draws)
        for k, draw in enumerate(draws):
            d, _ = measure_realism([str(p) for p in draw], args.real, settings, log=lambda m: None)
            results.append(d)
            print(f"{worlds} worlds, draw {k}: FWD {d['fwd']:.3f} ± {d['fwd_std']:.3f} (floor {d['fwd_floor']:.3f}), "
                  f"classifier {d['classifier_accuracy']:.3f} ± {d['classifier_accuracy_std']:.3f} (floor "
                  f"{d['classifier_floor']:.3f}); colour distance by channel (floor): " + ", ".join(
                      f"{c} {v['distance']:.3f} ({v['floor']:.3f})"
                      for c, v in d["statistics_table"]["colour_lab"]["channels"].items()), flush=True)
        size = {"worlds": worlds, "draws": [{"sequences": [p.name for p in draw], **{
            key: results[k][key] for key in ("fwd", "fwd_std", "fwd_floor", "classifier_accuracy",
                                             "classifier_accuracy_std", "classifier_floor", "samples",
                                             "statistics_table")}, "means": crop_means(results[k]),
            "pixels_per_radian": results[k]["settings"]["pixels_per_radian_used"]}
            for k, draw in enumerate(draws)]}
        for key in FIGURES:
            size[f"{key}_over_draws"] = [float(np.mean([r[key] for r in results])), spread([r[key] for r in results])]
            size[f"{key}_seed_spread"] = float(np.mean([r[f"{key}_std"] for r in results]))
        doc["sizes"].append(size)
        rows.append(size)
    print("\n| worlds a draw | crops a side (FWD) | FWD: mean ± spread over draws | FWD: seed spread "
          "| classifier: mean ± spread over draws | classifier: seed spread |")
    print("|---|---|---|---|---|---|")
    for size in rows:
        f, c = size["fwd_over_draws"], size["classifier_accuracy_over_draws"]
        crops = size["draws"][0]["samples"]["fwd_crops_per_side"]
        print(f"| {size['worlds']} | {crops} | {f[0]:.3f} ± {f[1]:.3f} | {size['fwd_seed_spread']:.3f} "
              f"| {c[0]:.3f} ± {c[1]:.3f} | {size['classifier_accuracy_seed_spread']:.3f} |")
    if args.out:
        atomic_write_json(args.out, doc)
    return 0


if __name__ == "__main__":
    run_script(main)
