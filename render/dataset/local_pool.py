"""The local executor: a pool of threads, each waiting on one fresh worker process per task."""

from __future__ import annotations

from concurrent import futures
from pathlib import Path

from render.dataset.worker import launch
from scenegen.dataset.tasks import Task


class LocalPool:
    """Runs at most `workers` tasks at once on this machine, every task in its own process."""

    def __init__(self, root: Path, workers: int):
        self.root = root
        self.slots = workers
        self.where = f"{workers} local worker{'s' if workers != 1 else ''}"
        self._pool = futures.ThreadPoolExecutor(max_workers=workers, thread_name_prefix="dataset-task")

    def submit(self, task: Task, log_path: Path, result_path: Path) -> futures.Future:
        return self._pool.submit(launch, self.root, task, log_path, result_path)

    def wait(self, handles: list, timeout: float) -> list[tuple[futures.Future, dict]]:
        done, _ = futures.wait(handles, timeout=timeout, return_when=futures.FIRST_COMPLETED)
        out = []
        for f in done:
            try:
                out.append((f, f.result()))
            except OSError as exc:       # the worker could not even be started (no such interpreter, no memory)
                out.append((f, {"ok": False, "error": f"could not start a worker process ({exc})"}))
        return out

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
