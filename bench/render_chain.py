"""Does the render chain make the synthetic frames smoother or harsher than real photos at the training scale? The
same worlds and flights (the first sequences of a plan's groups) rendered three ways and each measured against the
same real photos by `scenegen realism`'s own measurement (eval/realism/measure.py), at one angular scale (the plan's
own: the supersampled frames are shrunk to it like the photos are):

- the plan's render (8 samples and the OIDN denoiser),
- no denoiser and 8x the samples (what the denoiser smooths away, if anything),
- the plan's render at twice the resolution (supersampling: the pixel averages more of the world, as a photo shrunk
  from 4,000 px does).

Issue 17, item 3: "render noise and denoiser smoothness included: supersample where it matters".

    .venv/bin/python bench/render_chain.py --plan plans/lewis_survey_wide.toml --worlds 2 --out reports/render-chain.json
"""

from __future__ import annotations

import argparse
import copy
import sys
import tempfile
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import tomli_w  # noqa: E402

from eval.realism.crops import CropSettings  # noqa: E402
from eval.realism.inputs import sequence_folders  # noqa: E402
from eval.realism.measure import RealismSettings, measure_realism  # noqa: E402
from eval.realism.statistics import STATISTICS  # noqa: E402
from render.config import RenderConfig  # noqa: E402
from render.dataset import build_dataset  # noqa: E402
from scenegen.atomic import atomic_write_json  # noqa: E402
from scenegen.config import load_toml  # noqa: E402
from scenegen.errors import UserError, run_script  # noqa: E402


def variants(plan: dict) -> dict[str, dict]:
    """The three renders of the module docstring, as [render] tables over the plan's own."""
    render = plan.get("render", {})
    width, height = RenderConfig(resolution=render.get("resolution", RenderConfig.resolution)).size()
    samples = int(render.get("samples", RenderConfig.samples))
    return {"the plan's render": dict(render),
            f"{8 * samples} samples, no denoiser": {**render, "samples": 8 * samples, "denoise": False},
            "twice the resolution, shrunk": {**render, "resolution": f"{2 * width}x{2 * height}"}}


def small_plan(plan: dict, worlds: int, render: dict) -> dict:
    """The plan with `worlds` sequences per group, every world in the training split, and this [render] table."""
    out = copy.deepcopy(plan)
    out["groups"] = [{**g, "count": min(worlds, int(g["count"]))} for g in plan["groups"]]
    out["split"] = {"train": 1.0, "val": 0.0}
    out["render"] = render
    return out


def pixels_per_radian(render: dict) -> float:
    """The focal length in pixels of the plan's own camera: the scale every variant is compared at."""
    cfg = RenderConfig(**{k: v for k, v in render.items() if k in ("resolution", "hfov_deg", "focal_mm", "sensor_mm")})
    return float(cfg.intrinsics().fx)


def summary(doc: dict) -> dict:
    st = doc["statistics"]
    return {"fwd": doc["fwd"], "fwd_floor": doc["fwd_floor"], "classifier": doc["classifier_accuracy"],
            "classifier_floor": doc["classifier_floor"],
            "spectrum_slope": [st["spectrum_slope"][s]["mean"] for s in ("synthetic", "real_b")],
            "local_contrast": [st["local_contrast"][s]["mean"] for s in ("synthetic", "real_b")],
            "distances": {k: st[k]["distance"] for k in STATISTICS}, "floors": {k: st[k]["floor"] for k in STATISTICS}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plan", default="plans/lewis_survey_wide.toml", help="the dataset plan whose worlds are rendered")
    ap.add_argument("--worlds", type=int, default=2, help="sequences of each group of the plan (default 2)")
    ap.add_argument("--real", nargs="+", default=["../shared/data/real/lewis/images"], help="real photo folders")
    ap.add_argument("--seeds", type=int, default=1, help="crop and classifier seeds of each measurement")
    ap.add_argument("--workers", type=int, default=1, help="rendering workers")
    ap.add_argument("--out", help="write the figures to this JSON file")
    args = ap.parse_args()
    if args.worlds < 1:
        raise UserError(f"--worlds {args.worlds} must be at least 1")
    plan = load_toml(args.plan)
    scale = pixels_per_radian(plan.get("render", {}))
    settings = RealismSettings(crop=CropSettings(pixels_per_radian=scale), seeds=args.seeds)
    rows = {}
    with tempfile.TemporaryDirectory(prefix="bench-render-chain-") as tmp:
        for k, (label, render) in enumerate(variants(plan).items()):
            plan_file = Path(tmp) / f"variant-{k}.toml"
            plan_file.write_text(tomli_w.dumps(small_plan(plan, args.worlds, render)))
            out = Path(tmp) / f"variant-{k}"
            build_dataset(plan_file, out, workers=args.workers, log=lambda line: None)
            doc, _ = measure_realism([str(f) for f in sequence_folders([out / "sequences"])], args.real, settings,
                                     log=lambda m: None)
            rows[label] = summary(doc)
            print(f"{label}: FWD {doc['fwd']:.3f}, classifier {doc['classifier_accuracy']:.3f}", flush=True)
    print(f"\n{args.worlds} worlds of each group of {args.plan} against {', '.join(args.real)} at {scale:.1f} px/rad")
    print("| render | FWD (floor) | classifier (floor) | spectrum slope synthetic / real | local contrast synthetic / "
          "real | JS distance colour / gradient / slope / contrast |")
    print("|---|---|---|---|---|---|")
    for label, r in rows.items():
        print(f"| {label} | {r['fwd']:.3f} ({r['fwd_floor']:.3f}) | {r['classifier']:.3f} ({r['classifier_floor']:.3f})"
              f" | {r['spectrum_slope'][0]:.2f} / {r['spectrum_slope'][1]:.2f} | {r['local_contrast'][0]:.2f} / "
              f"{r['local_contrast'][1]:.2f} | " + " / ".join(f"{r['distances'][k]:.3f}" for k in STATISTICS) + " |")
    if args.out:
        atomic_write_json(args.out, {"settings": vars(args), "pixels_per_radian": scale, "rows": rows})
    return 0


if __name__ == "__main__":
    run_script(main)
