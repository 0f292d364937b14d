"""Which property of the crops tells the synthetic frames from the real photos: the realism classifier (the
measurement of `scenegen realism`, eval/realism/measure.py) trained again on the same crops seen through views
that each keep one property and remove others, every view beside its own floor (real half against real half
seen the same way).

``as measured`` is the crops themselves (it reproduces `scenegen realism`'s classifier figure for the draw);
the other views are eval/realism/views.py's: grey, structure, colour histogram, coarse, fine detail.

Beside the views, the fine detail, luma and saturation of every synthetic and real frame at the common scale by
quarter of the frame, top to bottom (eval/realism/views.py detail_by_band): in oblique views, far land to near.

Each seed draws its crops and subsamples once, and every view sees the same ones (paired): the drop from
``as measured`` to a view is what the removed property carried. One draw of ``--worlds`` sequences from the
pool, dealt kind by kind as bench/realism_draws.py deals them.

    OMP_NUM_THREADS=1 .venv/bin/python bench/realism_tells.py --pool data/domain-gap/cpu/lewis_survey_1600m_syn/sequences \\
        --worlds 24 --seeds 2 --real ../shared/data/real/lewis/images --out reports/realism-tells-lewis.json
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.realism.classifier import ClassifierSettings  # noqa: E402
from eval.realism.crops import CropSettings  # noqa: E402
from eval.realism.inputs import sequence_folders, stratified_order  # noqa: E402
from eval.realism.measure import (RealismSettings, classifier_result, draw_seed_crops, fwd_result,  # noqa: E402
                                  prepare)
from eval.realism.views import VIEWS, detail_by_band  # noqa: E402
from scenegen.atomic import atomic_write_json  # noqa: E402
from scenegen.errors import UserError, run_script  # noqa: E402

REAL = ("../shared/data/real/lewis/images", "../shared/data/real/caliterra/images")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pool", nargs="+", required=True, help="a folder of sequence folders, or sequence folders")
    ap.add_argument("--worlds", type=int, default=24, help="sequences of the draw")
    ap.add_argument("--seeds", type=int, default=2, help="crop and classifier seeds")
    ap.add_argument("--first-seed", type=int, default=0, help="the first of the seeds (to split a run in two)")
    ap.add_argument("--views", nargs="+", default=list(VIEWS), choices=list(VIEWS), metavar="VIEW",
                    help=f"views to train on (default all: {', '.join(VIEWS)})")
    ap.add_argument("--crops-per-image", type=int, default=CropSettings().per_image)
    ap.add_argument("--classifier-steps", type=int, default=ClassifierSettings().steps)
    ap.add_argument("--real", nargs="+", default=list(REAL))
    ap.add_argument("--shuffle-seed", type=int, default=0)
    ap.add_argument("--out", help="write every view's figures to this JSON file")
    args = ap.parse_args()
    order = stratified_order(sequence_folders(args.pool), args.shuffle_seed)
    if len(order) < args.worlds:
        raise UserError(f"--worlds {args.worlds}: the pool has {len(order)} sequences")
    draw = order[:args.worlds]
    settings = RealismSettings(crop=CropSettings(per_image=args.crops_per_image),
                               classifier=ClassifierSettings(steps=args.classifier_steps))
    prepared = prepare([str(p) for p in draw], args.real, settings, log=lambda m: None)
    results = {view: [] for view in args.views}
    for s in range(args.first_seed, args.first_seed + args.seeds):
        rng, syn, real = draw_seed_crops(prepared, settings, s)
        fwd_result(rng, syn, real, settings, s)          # draws the FWD subsamples, as the measurement does first
        for view in args.views:
            start = time.perf_counter()
            r = classifier_result(copy.deepcopy(rng), syn, real, settings, s, view=VIEWS[view])
            results[view].append(r)
            print(f"seed {s}, {view}: classifier {r['classifier_accuracy']:.3f} (floor {r['classifier_floor']:.3f}), "
                  f"{time.perf_counter() - start:.0f} s", flush=True)
    print(f"\n{args.worlds} sequences against {len(prepared.real_refs)} real images at "
          f"{prepared.pixels_per_radian:.1f} px/rad; {results[args.views[0]][0]['classifier_train_per_class']} "
          f"training crops a class\n")
    print("| view | classifier (per seed) | floor (per seed) | above its floor |")
    print("|---|---|---|---|")
    doc = {"pool": [str(p) for p in draw], "settings": vars(args), "pixels_per_radian": prepared.pixels_per_radian,
           "views": {}}
    for view, rs in results.items():
        acc = [r["classifier_accuracy"] for r in rs]
        floor = [r["classifier_floor"] for r in rs]
        doc["views"][view] = {"classifier_accuracy": acc, "classifier_floor": floor,
                              "train_per_class": rs[0]["classifier_train_per_class"]}
        print(f"| {view} | {np.mean(acc):.3f} ({', '.join(f'{a:.3f}' for a in acc)}) | {np.mean(floor):.3f} "
              f"({', '.join(f'{a:.3f}' for a in floor)}) | {np.mean(acc) - np.mean(floor):+.3f} |")
    print("\n| frames (quarters, top to bottom) | fine detail | luma | max - min of the channels |\n|---|---|---|---|")
    for side, images in (("synthetic", prepared.synthetic), ("real", prepared.real)):
        bands = doc[f"{side}_bands"] = detail_by_band(images)
        print(f"| {side} | " + " | ".join(" / ".join(f"{v:.1f}" for v in bands[key])
                                          for key in ("fine_detail", "luma", "saturation")) + " |")
    if args.out:
        atomic_write_json(args.out, doc)
    return 0


if __name__ == "__main__":
    run_script(main)
