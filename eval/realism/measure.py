"""The realism measurement: both sets at one scale, then per seed FWD and the classifier test next to their floors.

Floors come from the real set alone: its images are split by runs of frames into four folds, which follow
each other as A-train, A-test, B-train, B-test, A-train, ...: folds 0 and 1 form half A, folds 2 and 3 half
B. In that order every held-out block has one neighbour of each half among the training blocks, so overlap
between neighbouring blocks favours neither label (with the order A, B, A, B a held-out A block sits next
to a B training block, and the floor drops below 0.5). Every synthetic-vs-real figure is computed at
exactly the sample sizes of its floor:
- FWD: n synthetic crops against n crops of one real half (the reference), floor: n crops of the other
  half against the same reference (the reference half alternates with the seed);
- classifier: trained on synthetic vs real crops of some folds and tested on crops of images of the other
  folds; floor: half A vs half B the same way (trained on one fold of each, tested on the other);
- statistics (seed 0): synthetic crops vs half B, floor half A vs half B.
Per seed the crops, the subsamples, the network's initialisation and which folds train are drawn anew.
"""

from __future__ import annotations

import hashlib
import json
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from eval.output import json_ready
from eval.realism.classifier import ClassifierSettings, two_sample_accuracy
from eval.realism.crops import (CropSet, CropSettings, block_folds, check_crop_size, common_pixels_per_radian,
                                draw_crops, load_at_scale)
from eval.realism.fwd import MAX_LEVEL, fwd_from_statistics, packet_statistics
from eval.realism.inputs import ImageRef, image_set
from eval.realism.statistics import compare, summarise
from scenegen.atomic import atomic_write_json
from scenegen.errors import UserError

REAL_FOLDS = 4
METHOD_VERSION = 2      # part of the resume fingerprint: raise it when a change alters what a seed computes
SYNTHETIC_FOLDS = 2


@dataclass(frozen=True)
class RealismSettings:
    crop: CropSettings = field(default_factory=CropSettings)
    classifier: ClassifierSettings = field(default_factory=ClassifierSettings)
    seeds: int = 3
    seed: int = 0
    fwd_level: int = MAX_LEVEL


@dataclass
class Prepared:
    """Both sets loaded at the common scale, with each image's fold."""

    synthetic: list[np.ndarray]
    real: list[np.ndarray]
    synthetic_refs: list[ImageRef]
    real_refs: list[ImageRef]
    synthetic_folds: np.ndarray
    real_folds: np.ndarray
    pixels_per_radian: float


def _check_folds(folds: np.ndarray, k: int, side: str, n: int, block: int | None) -> None:
    empty = [f for f in range(k) if not np.any(folds == f)]
    if empty:
        unit = "sequences" if block is None else f"runs of {block} frames (--block-frames)"
        raise UserError(f"the {side} set ({n} images) is too small to be split into {k} folds of {unit}; "
                        f"give more images or a smaller --block-frames")


def prepare(synthetic: list, real: list, settings: RealismSettings, log=print) -> Prepared:
    syn_refs, real_refs = image_set(synthetic, "synthetic"), image_set(real, "real")
    c = settings.crop
    ppr = common_pixels_per_radian(syn_refs + real_refs, c.pixels_per_radian)
    log(f"[realism] {len(syn_refs)} synthetic and {len(real_refs)} real images, resampled to {ppr:.1f} pixels "
        f"per radian, JPEG quality {c.jpeg_quality or 'off'}")
    syn = [load_at_scale(r, ppr, c.jpeg_quality) for r in syn_refs]
    rea = [load_at_scale(r, ppr, c.jpeg_quality) for r in real_refs]
    check_crop_size(syn, syn_refs, c.size)
    check_crop_size(rea, real_refs, c.size)
    # Many synthetic sequences: split by sequence (no overlap at all); one or few: by runs of frames.
    syn_block = None if len({r.source for r in syn_refs}) >= 2 * SYNTHETIC_FOLDS else c.block_frames
    syn_folds = block_folds(syn_refs, SYNTHETIC_FOLDS, syn_block)
    real_folds = block_folds(real_refs, REAL_FOLDS, c.block_frames)
    _check_folds(syn_folds, SYNTHETIC_FOLDS, "synthetic", len(syn_refs), syn_block)
    _check_folds(real_folds, REAL_FOLDS, "real", len(real_refs), c.block_frames)
    return Prepared(syn, rea, syn_refs, real_refs, syn_folds, real_folds, ppr)


def _subsample(x: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    return x[np.sort(rng.choice(len(x), n, replace=False))]


def draw_seed_crops(p: Prepared, settings: RealismSettings, s: int) -> tuple[np.random.Generator, CropSet, CropSet]:
    rng = np.random.default_rng([settings.seed, s])
    return rng, draw_crops(p.synthetic, p.synthetic_folds, settings.crop, rng), \
        draw_crops(p.real, p.real_folds, settings.crop, rng)


def seed_result(p: Prepared, settings: RealismSettings, s: int) -> dict:
    """FWD and classifier accuracy (each with its floor) of seed s; the statistics too for seed 0."""
    rng, syn, real = draw_seed_crops(p, settings, s)
    out = fwd_result(rng, syn, real, settings, s)
    out.update(classifier_result(rng, syn, real, settings, s))
    return out


def _fwd_samples(rng: np.random.Generator, syn: CropSet, real: CropSet, s: int):
    """Equal numbers of synthetic crops, reference-half crops and other-half crops (the reference alternates)."""
    half_a, half_b = real.in_folds(0, 1), real.in_folds(2, 3)
    n = min(len(half_a), len(half_b), len(syn.crops))
    reference, other = (half_b, half_a) if s % 2 == 0 else (half_a, half_b)
    return n, *(_subsample(x, n, rng) for x in (syn.crops, reference, other))


def fwd_result(rng: np.random.Generator, syn: CropSet, real: CropSet, settings: RealismSettings, s: int) -> dict:
    """FWD of seed s and its floor (and the statistics for seed 0), drawing its subsamples from rng."""
    n, syn_n, ref_n, other_n = _fwd_samples(rng, syn, real, s)
    ref_stats = packet_statistics(ref_n, settings.fwd_level)
    out = {"seed": s, "fwd_crops_per_side": n,
           "fwd": fwd_from_statistics(packet_statistics(syn_n, settings.fwd_level), ref_stats),
           "fwd_floor": fwd_from_statistics(packet_statistics(other_n, settings.fwd_level), ref_stats)}
    if s == 0:
        out["statistics"] = json_ready(compare(summarise(syn_n), summarise(other_n), summarise(ref_n)))
    return out


def classifier_result(rng: np.random.Generator, syn: CropSet, real: CropSet, settings: RealismSettings, s: int,
                      view=None) -> dict:
    """The classifier's accuracy on synthetic against real crops of seed s and its floor (real half A against B),
    drawing its subsamples from rng. ``view`` (uint8 crops -> uint8 crops of the same shape) transforms every crop
    of both tests before the classifier sees it (bench/realism_tells.py: which property tells the sets apart)."""
    t = s % 2                                         # which folds train this seed (they swap with the seed)
    syn_train, syn_test = syn.in_folds(t), syn.in_folds(1 - t)
    a_train, a_test, b_train, b_test = real.in_folds(t), real.in_folds(1 - t), real.in_folds(2 + t), real.in_folds(3 - t)
    real_train, real_test = real.in_folds(t, 2 + t), real.in_folds(1 - t, 3 - t)
    n_train = min(len(syn_train), len(real_train), len(a_train), len(b_train))
    n_test = min(len(syn_test), len(real_test), len(a_test), len(b_test))
    seen = view or (lambda crops: crops)

    def accuracy(train_a, train_b, test_a, test_b) -> dict:
        sets = zip((train_a, train_b, test_a, test_b), (n_train, n_train, n_test, n_test))
        return two_sample_accuracy(*(seen(_subsample(x, k, rng)) for x, k in sets),
                                   seed=settings.seed * 1000 + s, settings=settings.classifier)
    main = accuracy(syn_train, real_train, syn_test, real_test)
    floor = accuracy(a_train, b_train, a_test, b_test)
    return {"classifier_accuracy": main["accuracy"], "classifier_floor": floor["accuracy"],
            "classifier_train_loss": main["train_loss_end"], "classifier_floor_train_loss": floor["train_loss_end"],
            "classifier_train_per_class": n_train, "classifier_test_per_class": n_test}


def fingerprint(p: Prepared, settings: RealismSettings) -> str:
    """Inputs and settings that change a seed's result (not the number of seeds: more seeds reuse the first)."""
    d = {"method": METHOD_VERSION, "settings": {k: v for k, v in asdict(settings).items() if k != "seeds"}, "synthetic": [str(r.path) for r in p.synthetic_refs],
         "real": [str(r.path) for r in p.real_refs], "ppr": p.pixels_per_radian}
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _mean_std(values: list[float]) -> tuple[float, float]:
    return float(np.mean(values)), float(np.std(values, ddof=1)) if len(values) > 1 else 0.0


def summary(p: Prepared, settings: RealismSettings, seeds: list[dict], seconds: float) -> dict:
    """The realism document (realism.json): headline figures with spread, per-seed values, statistics, inputs."""
    doc = {}
    for key in ("fwd", "fwd_floor", "classifier_accuracy", "classifier_floor"):
        values = [r[key] for r in seeds]
        doc[key], doc[f"{key}_std"] = _mean_std(values)
        doc[f"{key}_per_seed"] = values
    stats = seeds[0]["statistics"]
    doc["statistics"] = stats
    doc["statistics_table"] = {k: {key: v[key] for key in ("distance", "floor", "channels") if key in v}
                               for k, v in stats.items()}
    sources = lambda refs: sorted({r.source for r in refs})   # noqa: E731
    doc["samples"] = {
        "synthetic": {"images": len(p.synthetic_refs), "sources": sources(p.synthetic_refs)},
        "real": {"images": len(p.real_refs), "sources": sources(p.real_refs)},
        "fwd_crops_per_side": seeds[0]["fwd_crops_per_side"],
        "classifier_train_per_class": seeds[0]["classifier_train_per_class"],
        "classifier_test_per_class": seeds[0]["classifier_test_per_class"],
    }
    doc["settings"] = {**json_ready(asdict(settings)), "pixels_per_radian_used": p.pixels_per_radian,
                       "real_folds": REAL_FOLDS, "synthetic_folds": SYNTHETIC_FOLDS}
    doc["per_seed"] = [{k: v for k, v in r.items() if k != "statistics"} for r in seeds]
    doc["seconds"] = round(seconds, 1)
    return json_ready(doc)


def measure_realism(synthetic: list, real: list, settings: RealismSettings = RealismSettings(),
                    progress: str | Path | None = None, log=print) -> tuple[dict, Prepared]:
    """Measure the synthetic folders against the real ones; (realism document, the prepared sets).

    With ``progress`` (a JSON file), every finished seed is recorded there atomically and a rerun with the
    same inputs and settings picks up from the seeds already done.
    """
    if settings.seeds < 1:
        raise UserError(f"--seeds must be at least 1, got {settings.seeds}")
    t0 = time.time()
    p = prepare(synthetic, real, settings, log)
    fp = fingerprint(p, settings)
    done: dict[str, dict] = {}
    if progress and Path(progress).is_file():
        try:
            saved = json.loads(Path(progress).read_text())
        except (OSError, json.JSONDecodeError):
            saved = {}
        if saved.get("fingerprint") == fp:
            done = saved.get("seeds", {})
            if done:
                log(f"[realism] resuming: seeds {', '.join(sorted(done))} already done")
    for s in range(settings.seeds):
        if str(s) in done:
            continue
        ts = time.time()
        done[str(s)] = json_ready(seed_result(p, settings, s))
        r = done[str(s)]
        log(f"[realism] seed {s + 1}/{settings.seeds}: FWD {r['fwd']:.4f} (floor {r['fwd_floor']:.4f}), classifier "
            f"{r['classifier_accuracy']:.3f} (floor {r['classifier_floor']:.3f}), {time.time() - ts:.0f} s")
        if progress:
            atomic_write_json(progress, {"fingerprint": fp, "seeds": done})
    return summary(p, settings, [done[str(s)] for s in range(settings.seeds)], time.time() - t0), p


def command_line() -> str | None:
    return " ".join(["scenegen"] + sys.argv[1:]) if sys.argv and "scenegen" in sys.argv[0] else None
