"""Self-improvement on a stream (`scenegen adapt`, the paper's future work): frames arrive in capture order; after
every `every` frames (the first time after `first_update`) the model is updated on the frames seen so far with the
real frames' own signals (the photometric objective; with "sfm", their reconstruction, made from the frames seen so
far alone; with --data, synthetic batches beside them so that it does not forget), and the frames ahead (the next
`horizon`, where they have ground truth) are scored before and after the update.

Each update is a training run of its own (train/trainer.py) from the previous update's weights, in
``OUT/updates/update-<k>/``, on a sequence folder of the frames seen (``OUT/seen/update-<k>/``); ``OUT/adapt.json``
is rewritten after every finished update. A killed adapt, run again with the same settings, keeps the finished
updates, resumes the interrupted run exactly (the trainer's --resume) and goes on: the same files as an
uninterrupted run.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from render.sequence import Sequence, read_sequence
from scenegen.atomic import atomic_write_json
from scenegen.config import to_json
from scenegen.errors import UserError

ADAPT_FILE = "adapt.json"
SIGNALS = ("photometric", "sfm")


@dataclass
class AdaptConfig:
    """Settings of `scenegen adapt` (a field ``real_supervision`` is flag ``--real-supervision``)."""

    checkpoint: str = ""              # the model to start from (best.pt or last.pt of a run)
    stream: str = ""                  # a sequence folder, or photos / a video (imported into OUT/stream first)
    out: str = ""
    every: int = 8                    # frames between updates
    first_update: int = 0             # frames seen before the first update (0: `every`)
    horizon: int = 0                  # frames ahead scored after each update (0: `every`)
    steps: int = 50                   # training steps per update
    batch_size: int = 4
    lr: float = 1e-4
    real_supervision: list[str] = field(default_factory=lambda: ["photometric"])
    supervision: str = "none"         # none, or depth: synthetic --data keeps its depth loss beside the stream
    data: list[str] = field(default_factory=list)   # synthetic sequences or datasets mixed in (against forgetting)
    mix: float = 0.5                  # with --data: probability that a batch element comes from the stream
    seed: int = 0
    device: str = "auto"


HELP_TEXTS = {
    "checkpoint": "the model to start from (best.pt or last.pt of a run)",
    "stream": "the stream, frames in capture order: a sequence folder (`scenegen import-real`, with `scenegen gt-real` "
              "where the frames ahead are to be scored), or a folder of photos or a video file (imported into "
              "OUT/stream)",
    "out": "writes OUT/adapt.json, OUT/updates/update-<k>/ (each update's run) and OUT/seen/",
    "every": "frames between updates",
    "first_update": "frames seen before the first update (0: --every): a first reconstruction of more photos "
                    "supervises better",
    "horizon": "frames ahead scored before and after each update (0: --every)",
    "steps": "training steps of each update",
    "real_supervision": "the stream's signals: photometric (always) and sfm (the seen frames' own reconstruction)",
    "supervision": "none, or depth (the synthetic --data keeps its depth loss)",
    "data": "synthetic sequences or datasets mixed into every update, so that the model does not forget",
    "mix": "with --data: probability that a batch element comes from the stream",
}


def check(cfg: AdaptConfig) -> None:
    """Settings a person could get wrong, each one sentence."""
    for name in ("checkpoint", "stream", "out"):
        if not getattr(cfg, name):
            raise UserError(f"--{name} is required")
    if cfg.every < 3 or cfg.steps < 1 or cfg.batch_size < 1 or cfg.horizon < 0:
        raise UserError("--every must be at least 3 frames, --steps and --batch-size at least 1, --horizon 0 or more")
    if cfg.first_update and cfg.first_update < 3:
        raise UserError(f"--first-update {cfg.first_update} must be 0 (= --every) or at least 3 frames")
    unknown = sorted(set(cfg.real_supervision) - set(SIGNALS))
    if unknown:
        raise UserError(f"--real-supervision {' '.join(unknown)} is not one of {', '.join(SIGNALS)}")
    if cfg.supervision not in ("none", "depth"):
        raise UserError(f"--supervision {cfg.supervision} is not one of none, depth")
    if cfg.supervision == "depth" and not cfg.data:
        raise UserError("--supervision depth needs synthetic --data to supervise")
    if not 0.0 < cfg.mix <= 1.0:
        raise UserError(f"--mix {cfg.mix} must lie in (0, 1]")


def stream_sequence(stream: str, out: Path, log=print) -> Path:
    """The stream as a sequence folder: itself when it is one, else photos or a video imported into OUT/stream."""
    from render.sequence import INCOMPLETE_MARKER
    from train.import_real import ImportConfig, import_real

    src = Path(stream)
    if not src.exists():
        raise UserError(f"--stream {src} does not exist; give a sequence folder, a folder of photos or a video file")
    if (src / "cameras.json").is_file():
        return src
    imported = out / "stream"
    if (imported / "cameras.json").is_file() and not (imported / INCOMPLETE_MARKER).exists():
        return imported
    log(f"importing the stream {src} into {imported}")
    return import_real(src, ImportConfig(out=str(imported)), log)


def update_points(seq: Sequence, every: int, first: int = 0) -> list[int]:
    """The numbers of frames seen at each update: first (default every), then every more, ... while frames remain
    ahead."""
    first = first or every
    points = list(range(first, len(seq), every))
    if not points:
        raise UserError(f"the stream {seq.folder} has {len(seq)} frames: too short to learn from with a first update "
                        f"after {first} (it needs more than {first} frames, some to learn from and some ahead to score)")
    return points


def fingerprint(cfg: AdaptConfig) -> str:
    """What decides the results (not where they go): a finished update is kept only for the same settings."""
    d = to_json(cfg)
    d.pop("out")
    if not d.get("first_update"):      # the default: runs from before the setting existed resume
        d.pop("first_update", None)
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


def score(checkpoint: Path, seq: Sequence, positions: list[int]) -> float | None:
    """Mean median-scaled delta<1.25 over the frames at positions that have ground truth (None: none has)."""
    from scenegen.depth_metrics import image_metrics
    from train.inference import load_predictor

    predictor = load_predictor(checkpoint)
    values = []
    for pos in positions:
        if seq.frames[pos].depth is None:
            continue
        depth, seen = predictor.predict_seen(seq.rgb(pos), seq.intrinsics, seq.frames[pos].camera_to_world)
        m = image_metrics(depth, seq.depth(pos), seq.mask(pos), max_depth=float(seq.max_depth or 1000.0),
                          pred_valid=seen)
        if m is not None:
            values.append(m["delta_1.25"])
    return float(np.mean(values)) if values else None


def seen_frames(seq: Sequence, count: int, folder: Path, sfm: bool) -> Path:
    """The first `count` frames as a sequence folder of their own (photos only); with sfm, reconstructed by
    `scenegen gt-real` from those frames alone (what the stream has shown so far, nothing ahead)."""
    from eval.folds import write_subset
    from eval.gt_real import STATS_FILE, GtRealOptions, compute_real_ground_truth

    sub = write_subset(seq, list(range(count)), folder, {"role": "adapt: frames seen"}, ground_truth=False)
    if sfm and not (sub / STATS_FILE).is_file():
        compute_real_ground_truth(sub, GtRealOptions(matching="exhaustive" if count <= 30 else "sequential"),
                                  log=lambda m: None)
    return sub


def train_update(cfg: AdaptConfig, start: Path, seen: Path, run: Path) -> Path:
    """One update: a training run from `start` on the frames seen (and the synthetic --data), at the size and
    camera of `start`; its last.pt."""
    from train.config import INIT_RESOLUTION, TrainConfig
    from train.trainer import train

    done = run / "metrics.jsonl"
    if done.is_file() and '"kind": "done"' in done.read_text():
        return run / "last.pt"
    tc = TrainConfig(real=[str(seen)], data=list(cfg.data), mix=cfg.mix if cfg.data else None, out=str(run),
                     init=str(start), resume=(run / "last.pt").is_file(), resolution=INIT_RESOLUTION,
                     batch_size=cfg.batch_size, epochs=10 ** 6, max_steps=cfg.steps, lr=cfg.lr, seed=cfg.seed,
                     supervision=cfg.supervision, real_supervision=list(cfg.real_supervision), device=cfg.device,
                     val_fraction=0.0, val_every=cfg.steps, log_every=10 ** 6)
    train(tc, log=lambda m: None)
    return run / "last.pt"


def run_adapt(cfg: AdaptConfig, log=print, stop_after: int | None = None) -> dict:
    """The whole of `scenegen adapt`; returns the adapt.json document. stop_after: end after that many updates
    (as a kill would, for tests)."""
    from train.checkpoint import load_checkpoint

    check(cfg)
    load_checkpoint(cfg.checkpoint)      # a missing or corrupt checkpoint: one sentence before anything is written
    out = Path(cfg.out)
    seq = read_sequence(stream_sequence(cfg.stream, out, log))
    points = update_points(seq, cfg.every, cfg.first_update)
    doc_path = out / ADAPT_FILE
    doc = {"config": to_json(cfg), "fingerprint": fingerprint(cfg), "stream": str(seq.folder), "frames": len(seq),
           "metric": "delta_1.25 (median-scaled) on the frames ahead", "updates": []}
    if doc_path.is_file():
        old = json.loads(doc_path.read_text())
        if old.get("fingerprint") != doc["fingerprint"]:
            raise UserError(f"{out} holds an adapt run of other settings; give the same settings to resume it or "
                            f"choose another --out")
        doc["updates"] = old["updates"]
    current = Path(doc["updates"][-1]["checkpoint"]) if doc["updates"] else Path(cfg.checkpoint)
    horizon = cfg.horizon or cfg.every
    for k, seen in enumerate(points):
        if k < len(doc["updates"]):
            continue
        if stop_after is not None and k >= stop_after:
            break
        ahead = list(range(seen, min(seen + horizon, len(seq))))
        before = score(current, seq, ahead)
        subset = seen_frames(seq, seen, out / "seen" / f"update-{k}", "sfm" in cfg.real_supervision)
        current = train_update(cfg, current, subset, out / "updates" / f"update-{k}")
        after = score(current, seq, ahead)
        start = before if k == 0 else score(Path(cfg.checkpoint), seq, ahead)   # what not adapting would score
        doc["updates"].append({"update": k, "frames_seen": seen, "frames_ahead": len(ahead), "before": before,
                               "after": after, "start": start, "checkpoint": str(current)})
        atomic_write_json(doc_path, doc)
        fmt = lambda v: "n/a" if v is None else f"{v:.3f}"  # noqa: E731
        log(f"update {k + 1}/{len(points)}: {seen} frames seen; delta_1.25 on the next {len(ahead)} "
            f"{fmt(before)} -> {fmt(after)}")
    atomic_write_json(doc_path, doc)
    return doc

