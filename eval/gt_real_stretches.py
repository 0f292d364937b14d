"""`scenegen gt-real --by-stretch`: structure from motion of a sequence made of separate stretches of flight, each
stretch (a run of consecutive frame indices) reconstructed on its own, all of them held to their GPS in one ENU frame
(around the GPS of the sequence's first frame), and their ground truth written as one.

Why: the training folds of a cross-validated sequence are such a set (the test fold cut out between two of them), and
one reconstruction over stretches that never see the same ground grows a model over one stretch and folds the other
onto it: lewis fold 1 (frames 0-14 and 32-41) registered 11 of its 25 photos with 9 more rejected by GPS, where each
stretch on its own registers all of its frames. Without GPS each stretch keeps its own arbitrary scale; with GPS on
some stretches only, the stretches without it are left out (their scale would not be metres)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from eval.gps_alignment import sequence_gps
from eval.gt_real import GtRealOptions, depth_summary, reconstruct
from render.sequence import Sequence
from scenegen.errors import UserError


def stretches(seq: Sequence) -> list[list[int]]:
    """Frame positions of seq in runs of consecutive frame indices (a gap in the indices starts a new stretch)."""
    out: list[list[int]] = []
    for pos, rec in enumerate(seq.frames):
        if out and rec.index == seq.frames[out[-1][-1]].index + 1:
            out[-1].append(pos)
        else:
            out.append([pos])
    return out


def _stretch_record(seq: Sequence, positions: list[int]) -> dict:
    indices = [seq.frames[p].index for p in positions]
    return {"frame_indices": [indices[0], indices[-1]], "frames": len(indices)}


def _reconstruct_stretches(seq: Sequence, workdir: Path, opts: GtRealOptions, log, reference):
    """[(stretch record, frames, stats or None)] with the stretch's frames, its ground truth and statistics; a
    stretch of one frame, or one structure from motion cannot register, keeps its reason in the record."""
    out = []
    for j, positions in enumerate(stretches(seq)):
        record = _stretch_record(seq, positions)
        if len(positions) < 2:
            out.append(({**record, "error": "a single frame: nothing to match it with"}, [], None))
            continue
        part = dataclasses.replace(seq, frames=[seq.frames[p] for p in positions])
        part_dir = workdir / f"stretch-{j}"
        part_dir.mkdir()
        log(f"gt-real: stretch {j} (frames {record['frame_indices'][0]}-{record['frame_indices'][1]})")
        try:
            frames, stats = reconstruct(part, part_dir, opts, log, reference)
        except UserError as exc:
            out.append(({**record, "error": str(exc)}, [], None))
            continue
        out.append((record, frames, stats))
    return out


def ground_truth_by_stretch(seq: Sequence, workdir: Path, opts: GtRealOptions, log=print):
    """Ground truth of every stretch of seq, reconstructed on its own in one ENU frame: (frames, stats) as
    gt_real.reconstruct, with the statistics of each stretch under "stretches". Raises UserError when no stretch
    registers a frame."""
    gps = sequence_gps(seq)
    reference = tuple(gps[min(gps)]) if gps else None
    parts = _reconstruct_stretches(seq, workdir, opts, log, reference)
    metric = any(stats and stats["metric_scale"] for _, _, stats in parts)
    frames, records = [], []
    for record, part_frames, stats in parts:
        if stats is not None and metric and not stats["metric_scale"]:
            record, part_frames = {**record, "error": "no GPS scale, beside stretches in metres: left out"}, []
        frames += part_frames
        records.append({**record, **(stats or {})})
    if not frames:
        raise UserError(f"structure from motion registered no frames of {seq.folder} in any of its "
                        f"{len(parts)} stretches: the frames do not overlap enough")
    kept = {f.index for f in frames}
    rejected = sorted({i for _, _, s in parts if s for i in s["gps_rejected"]})
    max_depths = {s["max_depth"] for _, fr, s in parts if s and fr}
    stats = {
        "frames": len(seq.frames), "registered_frames": len(frames),
        "sfm_registered_frames": sum(s["sfm_registered_frames"] for _, _, s in parts if s),
        # no ground truth and not for a disagreement with GPS: not registered, or in a stretch left out
        "unregistered": [f.index for f in seq.frames if f.index not in kept and f.index not in rejected],
        "gps_rejected": rejected, "metric_scale": metric, "max_depth": max(max_depths, key=lambda d: d or 0.0),
        "gps_reference_lat_lon_alt": list(reference) if reference else None,
        **depth_summary(frames), "by_stretch": True, "stretches": records,
    }
    return sorted(frames, key=lambda f: f.index), stats
