"""build_dataset: check the plan, skip what is complete, run the rest on a pool or on Ray, keep the manifest.

Order matters for "bad input loses nothing": the plan, every task's render settings and the output
folder are checked before anything is written; the folder is locked while a run writes it; the
manifest is rewritten atomically after every task. A rerun of the same plan into the same folder
skips the sequences the manifest records as complete; partial sequences resume from their first
missing frame (render.pipeline); a task that fails is retried and finally reported with its seed,
without stopping the others.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections import Counter, deque
from pathlib import Path

from render.config import RenderConfig
from render.dataset.progress import Progress
from render.sequence import INCOMPLETE_MARKER
from scenegen.atomic import atomic_write_bytes, folder_lock
from scenegen.config import build_dataclass
from scenegen.dataset.code_digest import other_code_note
from scenegen.dataset.manifest import MANIFEST, manifest_on_disk_is, new_manifest, read_manifest, write_manifest
from scenegen.dataset.plan import PER_SEQUENCE_KEYS, Plan, load_plan
from scenegen.dataset.tasks import SEQUENCES_DIR, Task, plan_tasks
from scenegen.errors import UserError

LOGS_DIR = "logs"
PLAN_COPY = "plan.toml"
HEARTBEAT_S = 30.0
# A worker process renders this many sequences before a fresh one takes over: the imports are paid once
# per 50 sequences instead of once per sequence, and whatever a long-lived Blender accumulates stays bounded.
TASKS_PER_PROCESS = 50
_OWN_ENTRIES = {MANIFEST, PLAN_COPY, SEQUENCES_DIR, LOGS_DIR}


class TasksFailed(UserError):
    """Some sequences failed after their retries; the others are complete and recorded."""

    exit_code = 1

    def __init__(self, message: str, manifest: dict):
        super().__init__(message)
        self.manifest = manifest


def check_tasks(plan: Plan, tasks: list[Task], where: str) -> None:
    """Build and validate every task's RenderConfig: a bad [render] setting fails before anything is written."""
    known = [f.name for f in dataclasses.fields(RenderConfig) if f.name not in PER_SEQUENCE_KEYS]
    for key in plan.render:
        if key.replace("-", "_") not in known:
            raise UserError(f"unknown key {key!r} in [render] of {where}; known keys: {', '.join(known)}")
    for task in tasks:
        try:
            build_dataclass(RenderConfig, task.render_values(), f"[render] of {where}").validate()
        except UserError as exc:
            raise UserError(f"[render] of {where}: {exc}") from None


def check_options(workers: int | None, ray_address: str | None, retries: int,
                  tasks_per_process: int = TASKS_PER_PROCESS) -> None:
    if workers is not None and workers < 1:
        raise UserError(f"--workers must be at least 1, got {workers}")
    if workers is not None and ray_address:
        raise UserError("--workers and --ray do not go together: on Ray the cluster's CPUs decide how many run")
    if retries < 0:
        raise UserError(f"--retries must be 0 or more, got {retries}")
    if tasks_per_process < 1:
        raise UserError(f"--tasks-per-process must be at least 1, got {tasks_per_process}")


def existing_manifest(root: Path, plan: Plan) -> dict | None:
    """The manifest of a dataset of this plan already at root (None for a new folder); refuses anything else."""
    if root.exists() and not root.is_dir():
        raise UserError(f"--out {root} is a file, not a folder; choose another --out")
    if (root / MANIFEST).is_file():
        old = read_manifest(root)
        if old.get("plan_hash") != plan.hash():
            raise UserError(f"{root} holds a dataset of another plan ({old.get('plan', {}).get('name', '?')}); "
                            f"give the plan it was made with, or choose another --out")
        return old
    if root.is_dir() and any(p.name not in _OWN_ENTRIES and not p.name.startswith(".") for p in root.iterdir()):
        raise UserError(f"{root} already holds other files and is not a dataset; choose a new or empty --out")
    return None


def _still_complete(root: Path, entry: dict) -> bool:
    folder = root / entry["path"]
    return bool(entry.get("complete")) and (folder / "cameras.json").is_file() and \
        not (folder / INCOMPLETE_MARKER).exists()


def resumed_manifest(root: Path, plan: Plan, tasks: list[Task], old: dict | None) -> dict:
    """A new manifest of the tasks that keeps the entries of sequences a previous run completed."""
    manifest = new_manifest(plan, tasks)
    previous = {e["name"]: e for e in (old or {}).get("sequences", [])}
    for i, entry in enumerate(manifest["sequences"]):
        if entry["name"] in previous and _still_complete(root, previous[entry["name"]]):
            manifest["sequences"][i] = previous[entry["name"]]
    return manifest


def checked_state(plan_path: Path, out_dir) -> tuple[Plan, list[Task], Path, dict, set[str], list[Task]]:
    """(plan, tasks, dataset root, manifest, names complete, tasks left) after every check; writes nothing."""
    plan = load_plan(plan_path)
    tasks = plan_tasks(plan)
    check_tasks(plan, tasks, f"plan {plan_path}")
    root = Path(out_dir).resolve()
    manifest = resumed_manifest(root, plan, tasks, existing_manifest(root, plan))
    done = {e["name"] for e in manifest["sequences"] if e["complete"]}
    return plan, tasks, root, manifest, done, [t for t in tasks if t.name not in done]


def default_workers() -> int:
    """One worker per core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def make_executor(root: Path, plan: Plan, workers: int | None, ray_address: str | None,
                  tasks_per_process: int = TASKS_PER_PROCESS):
    if ray_address:
        from render.dataset.ray_pool import RayPool

        return RayPool(root, ray_address, plan.resources, tasks_per_process)
    from render.dataset.local_pool import LocalPool

    return LocalPool(root, workers or default_workers(), tasks_per_process)


class _ManifestWriter:
    """Rewrites the manifest after a task finishes, but spends at most ~5 % of the time doing so: a
    manifest of thousands of sequences (checksums of every file) is megabytes."""

    def __init__(self, root: Path, manifest: dict):
        self.root, self.manifest = root, manifest
        self.last, self.cost = 0.0, 0.0

    def changed(self) -> None:
        if time.perf_counter() - self.last >= 20.0 * self.cost:
            self.flush()

    def flush(self) -> None:
        start = time.perf_counter()
        write_manifest(self.root, self.manifest)
        self.last = time.perf_counter()
        self.cost = self.last - start


class _Run:
    """One pass over the tasks left: keeps the executor's slots full, records results, retries failures."""

    def __init__(self, executor, root: Path, todo: list[Task], manifest: dict, progress: Progress, retries: int,
                 log):
        self.executor, self.root, self.progress, self.retries, self.log = executor, root, progress, retries, log
        self.manifest = manifest
        self.entries = {e["name"]: e for e in manifest["sequences"]}
        self.writer = _ManifestWriter(root, manifest)
        self.pending, self.attempts, self.running = deque(todo), Counter(), {}

    def _submit(self) -> None:
        while self.pending and (self.executor.slots is None or len(self.running) < self.executor.slots):
            task = self.pending.popleft()
            self.attempts[task.name] += 1
            handle = self.executor.submit(task, self.root / LOGS_DIR / f"{task.name}.log",
                                          self.root / LOGS_DIR / f".{task.name}.result.json")
            self.running[handle] = task

    def _finished(self, task: Task, outcome: dict) -> None:
        error = outcome.get("error")
        if outcome.get("ok"):
            self.entries[task.name].update(complete=True, **outcome["result"])
            self.writer.changed()
            self.progress.finished(task.name, task.frames, outcome.get("seconds", 0.0))
        elif self.attempts[task.name] <= self.retries:
            self.log(f"[dataset] {task.name} (seed {task.seed}) failed: {error}; "
                     f"retry {self.attempts[task.name]}/{self.retries}")
            self.pending.append(task)
        else:
            self.manifest["failed"].append({"name": task.name, "seed": task.seed, "error": error,
                                            "log": f"{LOGS_DIR}/{task.name}.log"})
            self.writer.changed()
            self.progress.gave_up(task.name, task.seed, error)

    def run(self) -> None:
        last_report = time.perf_counter()
        try:
            while self.pending or self.running:
                self._submit()
                finished = self.executor.wait(list(self.running), timeout=HEARTBEAT_S)
                for handle, outcome in finished:
                    self._finished(self.running.pop(handle), outcome)
                now = time.perf_counter()
                if finished:
                    last_report = now
                elif now - last_report >= HEARTBEAT_S:
                    self.log(f"{self.progress.line()}  ({len(self.running)} running)")
                    last_report = now
        finally:
            self.writer.flush()


def _written_as_planned(root: Path, plan_path: Path, manifest: dict) -> bool:
    """True when the plan copy and the manifest at root are what this run would write."""
    copy = root / PLAN_COPY
    return copy.is_file() and copy.read_bytes() == plan_path.read_bytes() and manifest_on_disk_is(root, manifest)


def build_dataset(plan_path, out_dir, workers=None, ray_address=None, retries=2, log=print,
                  tasks_per_process: int = TASKS_PER_PROCESS) -> dict:
    """Render every sequence of the plan at plan_path into out_dir; returns the manifest (dataset.json).

    workers: local processes (default: one per core); ray_address: 'local', 'auto' or a cluster address
    instead of the local pool; retries: how often a failed task is tried again; tasks_per_process: how
    many sequences a worker process renders before a fresh one replaces it (1: a process per sequence;
    the files are the same either way). Raises TasksFailed (a UserError, exit code 1) naming the
    sequences and seeds that still failed; the rest stays recorded.
    """
    check_options(workers, ray_address, retries, tasks_per_process)
    plan_path = Path(plan_path)
    plan, tasks, root, manifest, done, todo = checked_state(plan_path, out_dir)
    progress = Progress(len(tasks), sum(t.frames for t in tasks), log, len(done),
                        sum(t.frames for t in tasks if t.name in done))
    note = other_code_note(manifest)
    if note:
        log(note)
    # The executor first: a Ray cluster that is not there, or too small for one task, stops the run here.
    executor = make_executor(root, plan, workers, ray_address, tasks_per_process) if todo else None
    if not todo and _written_as_planned(root, plan_path, manifest):
        # nothing to write, so no lock: runs that only need a finished dataset (two trainings of one plan) share it
        log(f"[dataset] {root}: all {len(tasks)} sequences are complete; nothing to do")
        return manifest
    try:
        root.mkdir(parents=True, exist_ok=True)
        with folder_lock(root, "scenegen dataset"):
            atomic_write_bytes(root / PLAN_COPY, plan_path.read_bytes())
            write_manifest(root, manifest)
            if not todo:
                log(f"[dataset] {root}: all {len(tasks)} sequences are complete; nothing to do")
                return manifest
            log(f"[dataset] {root}: {len(todo)} of {len(tasks)} sequences to render on {executor.where}"
                + (f" ({len(done)} already complete)" if done else ""))
            _Run(executor, root, todo, manifest, progress, retries, log).run()
    finally:
        if executor is not None:
            executor.close()
    failed = manifest["failed"]
    if failed:
        names = "; ".join(f"{f['name']} (seed {f['seed']}): {f['error']}" for f in failed[:3])
        more = f" and {len(failed) - 3} more" if len(failed) > 3 else ""
        raise TasksFailed(f"{len(failed)} of {len(tasks)} sequences failed after {retries} retries: {names}{more}; "
                          f"their logs are in {root / LOGS_DIR}, and running the same command again retries them",
                          manifest)
    log(f"[dataset] wrote {root} ({len(tasks)} sequences, {progress.done_frames} frames, "
        f"{progress.rate():.2f} frames/s)")
    return manifest
