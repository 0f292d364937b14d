"""The plan's sequences on disk: check that each exists or can be made, and make the missing ones.

A synthetic ``make`` table is a render request (scene, trajectory, seed, frames, resolution, samples,
engine; engine "raycast" uses the engine-free world of eval.raycast_scene). A real ``make`` table names
a folder of photos and a run of them: ``photos``, ``first``, ``count``, ``width``, ``fx`` (focal length
in pixels at the photos' own width), ``cut_gap`` (a jump in the file number larger than this starts a
new segment), ``gt`` (run `gt-real` on it: true for test sets) and ``matching`` (gt-real's: exhaustive or
sequential; by default exhaustive up to 30 photos).
"""

from __future__ import annotations

import re
from pathlib import Path

from eval.plan import Budget, Plan, SequenceEntry
from render.images import list_images
from scenegen.errors import UserError


def is_sequence(path: Path) -> bool:
    return (path / "cameras.json").is_file()


def _photos(make: dict, budget: Budget, name: str) -> list[Path]:
    folder = Path(make["photos"])
    if not folder.is_dir():
        raise UserError(f"plan sequence {name!r}: photo folder {folder} does not exist; fix make.photos")
    photos = list_images(folder)
    first, count = int(make.get("first", 0)), int(make.get("count", len(photos)))
    if budget.real_frames:
        count = min(count, budget.real_frames)
    chosen = photos[first:first + count]
    if len(chosen) < 2:
        raise UserError(f"plan sequence {name!r}: photos {first}..{first + count} of {folder} give fewer than 2 frames")
    return chosen


def segments_from_numbers(paths: list[Path], cut_gap: int) -> list[int]:
    """A new segment wherever the number in the file name jumps by more than cut_gap."""
    numbers = [int(found[-1]) if (found := re.findall(r"\d+", p.stem)) else i for i, p in enumerate(paths)]
    segs, s = [0], 0
    for a, b in zip(numbers, numbers[1:]):
        s += int(b - a > cut_gap or b <= a)
        segs.append(s)
    return segs


def check_sequences(plan: Plan, names: list[str]) -> None:
    """Every named sequence exists or has a make table that can be carried out (checked before any work)."""
    for name in names:
        entry = plan.sequences[name]
        if is_sequence(entry.path):
            continue
        if entry.make is None:
            raise UserError(f"plan sequence {name!r}: {entry.path} is not a sequence folder and the plan has no "
                            f"make table for it; fix its path or add make = {{...}}")
        if entry.kind == "real":
            _photos(entry.make, plan.budget, name)


def _make_synthetic(entry: SequenceEntry, budget: Budget, log) -> None:
    make = dict(entry.make)
    frames = budget.frames or int(make.get("frames", 48))
    resolution = budget.render_resolution or make.get("resolution", "384x224")
    engine = budget.engine or make.get("engine", "cycles")
    log(f"making synthetic sequence {entry.name} ({engine}, {frames} frames, {resolution}) in {entry.path}")
    if engine == "raycast":
        from eval.raycast_scene import write_raycast_sequence

        w, h = (int(v) for v in resolution.lower().split("x"))
        write_raycast_sequence(entry.path, int(make.get("seed", 0)), frames, w, h)
        return
    from render.config import RenderConfig
    from render.pipeline import render_sequence

    cfg = RenderConfig(scene=make.get("scene", "rural"), trajectory=make.get("trajectory", "orbit"), frames=frames,
                       resolution=resolution, seed=int(make.get("seed", 0)), engine=engine, out=str(entry.path),
                       **({"samples": budget.samples or int(make["samples"])} if (budget.samples or "samples" in make)
                          else {}))
    render_sequence(cfg, quiet=True)


def _make_real(entry: SequenceEntry, budget: Budget, log) -> None:
    from eval.gt_real import GtRealOptions, compute_real_ground_truth
    from eval.real_fixture import make_real_sequence

    make = entry.make
    photos = _photos(make, budget, entry.name)
    width = budget.real_width or int(make.get("width", 512))
    log(f"making real sequence {entry.name} ({len(photos)} photos, {width} px wide) in {entry.path}")
    make_real_sequence(photos, entry.path, width, float(make["fx"]),
                       segments_from_numbers(photos, int(make.get("cut_gap", 4))))
    if make.get("gt", False):
        matching = make.get("matching") or ("exhaustive" if len(photos) <= 30 else "sequential")
        # min_triangulation_angle: a reference of the well-triangulated points only (see eval/sfm_mapping.py)
        options = GtRealOptions(matching=matching, min_triangulation_angle=float(make.get("min_triangulation_angle", 0)))
        stats = compute_real_ground_truth(entry.path, options, log=log)
        log(f"gt-real {entry.name}: {stats['registered_frames']}/{stats['frames']} frames registered, "
            f"{stats['depth_pixels_per_frame']:.0f} depth pixels per frame")


def ensure_sequences(plan: Plan, names: list[str], log=print) -> dict[str, Path]:
    """Make the missing sequences; returns name -> folder."""
    out = {}
    for name in names:
        entry = plan.sequences[name]
        if not is_sequence(entry.path):
            (_make_synthetic if entry.kind == "synthetic" else _make_real)(entry, plan.budget, log)
        out[name] = entry.path
    return out


def ensure_datasets(plan: Plan, names: list[str], log=print) -> dict[str, Path]:
    """Render (or finish) the named datasets with `scenegen dataset`; returns name -> dataset folder."""
    from render.dataset import build_dataset
    from scenegen.dataset.code_digest import other_code_note

    out = {}
    for name in names:
        entry = plan.datasets[name]
        if not entry.plan.is_file():
            raise UserError(f"plan dataset {name!r}: dataset plan {entry.plan} does not exist; fix [datasets.{name}] plan")
        log(f"dataset {name}: {entry.plan} -> {entry.path}")
        note = other_code_note(build_dataset(entry.plan, entry.path, log=lambda m: None))
        if note:     # a model trained on it learns the worlds of that code, not of this checkout's
            log(f"dataset {name}: {note.removeprefix('[dataset] ')}")
        out[name] = entry.path
    return out


def sfm_fold_folder(entry: SequenceEntry, seq, k: int, log=print) -> Path:
    """The training folds of fold k as photos alone, reconstructed by `scenegen gt-real` on their own (cached): the
    SfM that may supervise a model tested on fold k, which none of fold k's photos enter."""
    from eval.folds import assign_folds, write_subset
    from eval.gt_real import STATS_FILE, GtRealOptions, compute_real_ground_truth

    folds = assign_folds(seq, entry.folds)
    root = entry.path.parent / f"{entry.path.name}-folds" / f"fold-{k}" / "train-sfm"
    outside = [p for p, f in enumerate(folds) if f != k]
    folder = write_subset(seq, outside, root, {"fold": k, "folds": entry.folds, "role": "train (own SfM)"},
                          ground_truth=False)
    if not (folder / STATS_FILE).is_file():
        matching = (entry.make or {}).get("matching") or ("exhaustive" if len(outside) <= 30 else "sequential")
        # by stretch: the training folds on either side of a test fold are separate flights (eval/gt_real_stretches.py)
        stats = compute_real_ground_truth(folder, GtRealOptions(matching=matching, by_stretch=True), log=lambda m: None)
        log(f"gt-real {entry.name} fold {k} (training photos only, {len(stats['stretches'])} stretch(es)): "
            f"{stats['registered_frames']}/{stats['frames']} frames registered")
    return folder


def fold_folders(entry: SequenceEntry, seq) -> list[tuple[Path, Path]]:
    """(train folder, test folder) of every fold of a folded real sequence, made from its frames once."""
    from eval.folds import assign_folds, write_subset

    folds = assign_folds(seq, entry.folds)
    out = []
    for k in range(entry.folds):
        root = entry.path.parent / f"{entry.path.name}-folds" / f"fold-{k}"
        inside = [p for p, f in enumerate(folds) if f == k]
        outside = [p for p, f in enumerate(folds) if f != k]
        note = {"fold": k, "folds": entry.folds}
        out.append((write_subset(seq, outside, root / "train", {**note, "role": "train"}),
                    write_subset(seq, inside, root / "test", {**note, "role": "test"})))
    return out
