"""`scenegen dataset --dry-run`: the task list, and a time estimate from a quick calibration render.

The calibration renders one short sequence per scene kind of the plan, at the plan's settings, in a
fresh worker process exactly as a task would (into a temporary folder, so --out stays untouched).
A sequence costs a fixed part (starting the process, building the world, loading it into the engine)
plus a part per frame; the frame files' times give the per-frame part, the rest of the wall time the
fixed part.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np

from render.dataset.build import check_options, checked_state, default_workers
from render.dataset.progress import clock
from render.dataset.worker import launch
from scenegen.dataset.splits import SPLITS
from scenegen.dataset.tasks import Task
from scenegen.errors import UserError

CALIBRATION_FRAMES = 4


def calibrate(task: Task) -> tuple[float, float]:
    """(fixed seconds per sequence, seconds per frame) from rendering a short version of task."""
    short = dataclasses.replace(task, name=f"calibration-{task.scene}", frames=CALIBRATION_FRAMES)
    with tempfile.TemporaryDirectory(prefix="scenegen-calibration-") as tmp:
        root = Path(tmp)
        start = time.perf_counter()
        outcome = launch(root, short, root / "calibration.log", root / ".result.json")
        wall = time.perf_counter() - start
        if not outcome.get("ok"):
            raise UserError(f"the calibration render of {task.name} (seed {task.seed}) failed: {outcome.get('error')}")
        stamps = sorted(p.stat().st_mtime for p in (root / short.path / "rgb").glob("*.png"))
    per_frame = float(np.median(np.diff(stamps))) if len(stamps) > 1 else wall / CALIBRATION_FRAMES
    return max(wall - per_frame * CALIBRATION_FRAMES, 0.0), per_frame


def _parallel_tasks(plan, workers: int | None, ray_address: str | None) -> tuple[int, str]:
    if not ray_address:
        n = workers or default_workers()
        return n, f"{n} local worker{'s' if n != 1 else ''}"
    if ray_address == "local":
        n = max(1, int(default_workers() // plan.resources.cpus))
        return n, f"Ray on this machine ({n} tasks at once)"
    from render.dataset.ray_pool import RayPool

    pool = RayPool(Path.cwd(), ray_address, plan.resources)
    try:
        n = pool.parallel_tasks(plan.resources.cpus)
    finally:
        pool.close()
    return n, f"the Ray cluster at {ray_address} ({n} tasks at once)"


def dry_run(plan_path, out_dir, workers=None, ray_address=None, log=print) -> dict:
    """Print what build_dataset would render and how long it should take; writes nothing to out_dir."""
    check_options(workers, ray_address, 0)
    plan, tasks, _, _, done, todo = checked_state(Path(plan_path), out_dir)
    log(f"[dataset] plan {plan.name} ({plan_path}): {len(tasks)} sequences, {sum(t.frames for t in tasks)} frames "
        f"at {plan.render.get('resolution', 'the default resolution')}")
    for t in tasks:
        variant = f"  variant {t.variant} of {t.base}" if t.variant else ""
        state = "complete" if t.name in done else "to render"
        log(f"  {t.name:40s} {t.split:5s} {t.scene:5s} {t.trajectory:7s} seed {t.seed:<7d} {t.frames:4d} frames  "
            f"{state}{variant}")
    for s in SPLITS:
        in_split = [t for t in tasks if t.split == s]
        log(f"[dataset] {s}: {len(in_split)} sequences, {sum(t.frames for t in in_split)} frames")
    if not todo:
        log("[dataset] everything is complete; nothing to render")
        return {"tasks": len(tasks), "to_render": 0, "estimate_s": 0.0}
    slots, where = _parallel_tasks(plan, workers, ray_address)
    costs = {}
    for scene in sorted({t.scene for t in todo}):
        first = next(t for t in todo if t.scene == scene)
        log(f"[dataset] calibrating: {CALIBRATION_FRAMES} frames of {first.name} ...")
        costs[scene] = calibrate(first)
        log(f"[dataset]   {scene}: {costs[scene][0]:.1f} s per sequence + {costs[scene][1]:.2f} s per frame")
    seconds = [costs[t.scene][0] + t.frames * costs[t.scene][1] for t in todo]
    serial = sum(seconds)
    estimate = max(serial / slots, max(seconds))
    log(f"[dataset] estimate: {len(todo)} sequences, {sum(t.frames for t in todo)} frames, about {clock(estimate)} "
        f"on {where} ({clock(serial)} in one process; assumes the calibration machine's speed and no other load)")
    return {"tasks": len(tasks), "to_render": len(todo), "estimate_s": estimate, "costs": costs}
