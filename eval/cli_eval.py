"""`scenegen eval --checkpoint CKPT --data SEQ... --out DIR`: score a trained network against ground truth."""

from __future__ import annotations

from pathlib import Path

from eval.evaluate import EvalSettings, evaluate, format_table, predictor_source
from eval.output import write_metrics_doc
from render.sequence import read_sequence
from scenegen.depth_metrics import __doc__ as METRIC_DEFINITIONS

HELP = "evaluate a checkpoint against ground-truth depth"


def add_arguments(parser) -> None:
    parser.add_argument("--checkpoint", required=True, metavar="CKPT", help="best.pt or last.pt of a training run")
    parser.add_argument("--data", nargs="+", required=True, metavar="SEQ",
                        help="sequence folders with ground truth (synthetic, or real after `scenegen gt-real`)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder for metrics.json")
    parser.add_argument("--max-frames", type=int, default=0, help="frames per sequence, evenly spread (0: all)")
    parser.add_argument("--raw", action="store_true", help="also score without median scaling (done anyway for a "
                                                             "model trained with --supervision depth+pose)")
    parser.add_argument("--flip-average", action="store_true",
                        help="also show the model each image mirrored and average the two depths (test-time "
                             "post-processing; twice the inference time)")
    parser.add_argument("--device", default="cpu", help="cpu or cuda")


def run_eval(checkpoint: str, data: list[str], out, max_frames: int = 0, raw: bool = False, device: str = "cpu",
             log=None, flip_average: bool = False) -> dict:
    """Evaluate one checkpoint on the sequences; writes out/metrics.json; returns the document."""
    from train.inference import load_predictor

    sequences = [read_sequence(d) for d in data]   # bad folders fail before the model loads
    predictor = load_predictor(checkpoint, device)
    predictor.flip_average = flip_average
    raw = raw or predictor.metadata.get("config", {}).get("supervision") == "depth+pose"   # metric: unscaled too
    doc = evaluate(sequences, predictor_source(predictor), EvalSettings(also_raw=raw, max_frames=max_frames),
                   progress=log)
    doc["source"] = {"kind": "network", "checkpoint": str(checkpoint), "resolution": list(predictor.resolution),
                     "metric": raw, "flip_average": flip_average,
                     "note": "unscaled (metric) figures only on ground truth in metres: synthetic, or real SfM depth "
                             "scaled by GPS"}
    doc["definitions"] = METRIC_DEFINITIONS
    write_metrics_doc(Path(out) / "metrics.json", doc)
    return doc


def run(args) -> int:
    doc = run_eval(args.checkpoint, args.data, args.out, args.max_frames, args.raw, args.device,
                   flip_average=args.flip_average)
    print(format_table(doc, label=Path(args.checkpoint).parent.name or "model"))
    print(f"wrote {Path(args.out) / 'metrics.json'}")
    return 0
