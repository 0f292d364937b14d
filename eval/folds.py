"""Cross-validation of a real sequence by runs of frames: fold assignment (a run never straddles two folds) and
sub-sequence folders (the frames of some folds, files copied as they are, cameras kept)."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

from render.sequence import Sequence, cameras_json, transforms_json
from scenegen.atomic import atomic_write_json
from train.triplets import runs

FOLD_MARKER = ".fold-complete"  # written last: a subset folder without it is made again


def assign_folds(seq: Sequence, k: int) -> list[int]:
    """The fold (0 .. k-1) of every frame position: runs of frames without a cut, in order, go to fold 0 until
    it holds about len / k frames, then to fold 1, and so on; every fold gets at least one run."""
    run_list = runs(seq.frames)
    if len(run_list) < k:
        raise ValueError(f"{seq.folder} has {len(run_list)} runs of frames, fewer than {k} folds")
    folds, fold, filled, runs_in_fold = [0] * len(seq), 0, 0, 0
    for i, run in enumerate(run_list):
        later_folds, runs_left = k - 1 - fold, len(run_list) - i
        if later_folds and runs_in_fold and (filled >= len(seq) * (fold + 1) / k or runs_left <= later_folds):
            fold, runs_in_fold = fold + 1, 0
        for pos in run:
            folds[pos] = fold
        filled, runs_in_fold = filled + len(run), runs_in_fold + 1
    return folds


def write_subset(seq: Sequence, positions: list[int], out: str | Path, note: dict, ground_truth: bool = True) -> Path:
    """A sequence folder at out with the frames at `positions` of seq (their files copied unchanged, their
    indices, poses, timestamps and segments kept, so the gaps between them are cuts). ground_truth=False leaves
    out the depth, masks and poses (the photos alone, for a reconstruction of the subset's own). Idempotent."""
    out = Path(out)
    if (out / FOLD_MARKER).is_file():
        return out
    records = [seq.frames[p] for p in positions]
    if not ground_truth:
        records = [dataclasses.replace(r, depth=None, mask=None, camera_to_world=None,
                                       extra={k: v for k, v in r.extra.items() if k != "sfm_registered"})
                   for r in records]
    for rec in records:
        for rel in (rec.rgb, rec.depth, rec.mask):
            if rel is not None:
                (out / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(seq.folder / rel, out / rel)
    atomic_write_json(out / "meta.json", {**seq.meta, "subset_of": str(seq.folder), **note})
    atomic_write_json(out / "cameras.json", cameras_json(seq.intrinsics, records, seq.max_depth if ground_truth else None))
    atomic_write_json(out / "transforms.json", transforms_json(seq.intrinsics, records))
    (out / FOLD_MARKER).touch()
    return out
