"""`scenegen dataset --dry-run`: the task list, and a time estimate from a quick calibration render.

The calibration renders one short sequence per scene kind of the plan, at the plan's settings, in one
worker process exactly as tasks are rendered (into a temporary folder, so --out stays untouched): the
first scene kind twice, so that the worker's start (Python, bpy and the project imported, paid once per
worker process) is told apart from what every sequence costs. A sequence costs a fixed part (building
the world, loading it into the engine) plus a part per frame; the frame files' times give the per-frame
part, the rest of the wall time the fixed part.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np

from render.dataset.build import TASKS_PER_PROCESS, check_options, checked_state, default_workers
from render.dataset.progress import clock
from render.dataset.worker import WorkerProcess
from scenegen.dataset.splits import SPLITS
from scenegen.dataset.tasks import Task
from scenegen.errors import UserError

CALIBRATION_FRAMES = 4


def _short_render(worker: WorkerProcess, root: Path, task: Task, name: str) -> tuple[float, float]:
    """(fixed seconds, seconds per frame) of a CALIBRATION_FRAMES-frame version of task rendered by worker."""
    short = dataclasses.replace(task, name=name, frames=CALIBRATION_FRAMES)
    start = time.perf_counter()
    outcome = worker.run(short, root / f"{name}.log", root / f".{name}.json")
    wall = time.perf_counter() - start
    if not outcome.get("ok"):
        raise UserError(f"the calibration render of {task.name} (seed {task.seed}) failed: {outcome.get('error')}")
    stamps = sorted(p.stat().st_mtime for p in (root / short.path / "rgb").glob("*.png"))
    per_frame = float(np.median(np.diff(stamps))) if len(stamps) > 1 else wall / CALIBRATION_FRAMES
    return max(wall - per_frame * CALIBRATION_FRAMES, 0.0), per_frame


def calibrate(tasks: list[Task], log=print) -> tuple[float, dict[str, tuple[float, float]]]:
    """(seconds to start a worker process, {scene kind: (fixed seconds per sequence, seconds per frame)}) from
    short renders of tasks (one per scene kind) in one worker, the first twice: its first render pays the start."""
    with tempfile.TemporaryDirectory(prefix="scenegen-calibration-") as tmp:
        root = Path(tmp)
        worker = WorkerProcess(root, tasks_per_process=len(tasks) + 1)
        try:
            log(f"[dataset] calibrating: {CALIBRATION_FRAMES} frames of {tasks[0].name} in a new worker ...")
            cold, _ = _short_render(worker, root, tasks[0], "calibration-start")
            costs = {}
            for task in tasks:
                log(f"[dataset] calibrating: {CALIBRATION_FRAMES} frames of {task.name} ...")
                costs[task.scene] = _short_render(worker, root, task, f"calibration-{task.scene}")
                log(f"[dataset]   {task.scene}: {costs[task.scene][0]:.1f} s per sequence + "
                    f"{costs[task.scene][1]:.2f} s per frame")
        finally:
            worker.close()
    return max(cold - costs[tasks[0].scene][0], 0.0), costs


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


def dry_run(plan_path, out_dir, workers=None, ray_address=None, log=print,
            tasks_per_process: int = TASKS_PER_PROCESS) -> dict:
    """Print what build_dataset would render and how long it should take; writes nothing to out_dir."""
    check_options(workers, ray_address, 0, tasks_per_process)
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
    startup, costs = calibrate([next(t for t in todo if t.scene == s) for s in sorted({t.scene for t in todo})], log)
    processes = max(min(slots, len(todo)), -(-len(todo) // tasks_per_process))
    log(f"[dataset]   starting a worker process: {startup:.1f} s, {processes} of them")
    seconds = [costs[t.scene][0] + t.frames * costs[t.scene][1] for t in todo]
    serial = sum(seconds) + startup * processes
    estimate = max(serial / slots, max(seconds) + startup)
    log(f"[dataset] estimate: {len(todo)} sequences, {sum(t.frames for t in todo)} frames, about {clock(estimate)} "
        f"on {where} ({clock(serial)} in one process; assumes the calibration machine's speed and no other load)")
    return {"tasks": len(tasks), "to_render": len(todo), "estimate_s": estimate, "costs": costs,
            "worker_start_s": startup}
