"""`scenegen realism --synthetic SEQ... --real DIR... --out DIR`: how far synthetic frames are from real photos.

Writes DIR/realism.json (fwd, fwd_floor, classifier_accuracy, classifier_floor with spreads and per-seed
values, the image statistics) and one figure per statistic; everything is drawn in a temporary folder and
then moved in. Finished seeds are kept in DIR/.realism-progress.json: a rerun resumes, and a rerun with
more --seeds computes only the new ones.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from eval.realism.classifier import ClassifierSettings
from eval.realism.crops import CropSettings
from eval.realism.figures import crops_figure, write_figures
from eval.realism.measure import RealismSettings, command_line, draw_seed_crops, measure_realism
from scenegen.atomic import atomic_write_json
from scenegen.errors import UserError

HELP = "measure how far synthetic frames are from real photos (FWD, classifier test, image statistics)"
PROGRESS = ".realism-progress.json"


def add_arguments(parser) -> None:
    parser.add_argument("--synthetic", nargs="+", required=True, metavar="SEQ",
                        help="synthetic sequence folders (from scenegen render)")
    parser.add_argument("--real", nargs="+", required=True, metavar="DIR",
                        help="real photo folders (EXIF focal length) or sequence folders from scenegen import-real")
    parser.add_argument("--out", required=True, metavar="DIR", help="folder for realism.json and the figures")
    c, k = CropSettings(), ClassifierSettings()
    parser.add_argument("--crop-size", type=int, default=c.size, help=f"crop side in pixels (default {c.size})")
    parser.add_argument("--crops-per-image", type=int, default=c.per_image,
                        help=f"random crops per image (default {c.per_image})")
    parser.add_argument("--jpeg-quality", type=int, default=c.jpeg_quality,
                        help=f"both sides re-encoded as JPEG at this quality after resampling; 0 = off "
                             f"(default {c.jpeg_quality})")
    parser.add_argument("--pixels-per-radian", type=float, default=None,
                        help="common angular resolution (default: the smallest focal length in pixels of all inputs)")
    parser.add_argument("--block-frames", type=int, default=c.block_frames,
                        help=f"consecutive frames that always fall in the same fold (default {c.block_frames})")
    parser.add_argument("--seeds", type=int, default=RealismSettings().seeds, help="repetitions (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    parser.add_argument("--classifier-steps", type=int, default=k.steps,
                        help=f"optimiser steps of each classifier (default {k.steps})")


def settings_from(args) -> RealismSettings:
    for name, value, low in (("--crop-size", args.crop_size, 8), ("--crops-per-image", args.crops_per_image, 1),
                             ("--block-frames", args.block_frames, 1), ("--classifier-steps", args.classifier_steps, 1)):
        if value < low:
            raise UserError(f"{name} must be at least {low}, got {value}")
    if not 0 <= args.jpeg_quality <= 100:
        raise UserError(f"--jpeg-quality must be 0 (off) or 1-100, got {args.jpeg_quality}")
    if args.pixels_per_radian is not None and not args.pixels_per_radian > 0:
        raise UserError(f"--pixels-per-radian must be positive, got {args.pixels_per_radian}")
    crop = CropSettings(size=args.crop_size, per_image=args.crops_per_image, jpeg_quality=args.jpeg_quality,
                        pixels_per_radian=args.pixels_per_radian, block_frames=args.block_frames)
    return RealismSettings(crop=crop, classifier=ClassifierSettings(steps=args.classifier_steps), seeds=args.seeds,
                           seed=args.seed)


def write_realism(out: str | Path, synthetic: list, real: list, settings: RealismSettings, log=print) -> Path:
    """Measure and write out/realism.json and the figures (atomically: staged, then moved in)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out} is a file; choose a folder")
    out.mkdir(parents=True, exist_ok=True)
    doc, prepared = measure_realism(synthetic, real, settings, progress=out / PROGRESS, log=log)
    doc["command"] = command_line()
    doc["inputs"] = {"synthetic": [str(p) for p in synthetic], "real": [str(p) for p in real]}
    staging = Path(tempfile.mkdtemp(prefix=".realism.", dir=out))
    try:
        doc["figures"] = write_figures(doc, staging)
        _, syn, real_crops = draw_seed_crops(prepared, settings, 0)
        rng = np.random.default_rng(settings.seed)
        crops_figure(syn.crops[rng.permutation(len(syn.crops))], real_crops.crops[rng.permutation(len(real_crops.crops))],
                     staging / "crops.png")
        doc["figures"]["crops.png"] = "example crops at the common scale, as FWD and the classifier see them"
        atomic_write_json(staging / "realism.json", doc)
        for p in sorted(staging.iterdir(), key=lambda p: p.name == "realism.json"):   # the document last
            os.replace(p, out / p.name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return out


def run(args) -> int:
    out = write_realism(args.out, args.synthetic, args.real, settings_from(args))
    print(f"wrote {out / 'realism.json'} and figures")
    return 0
