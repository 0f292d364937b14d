"""The local executor: a pool of threads, each driving one long-lived worker process (render.dataset.worker)."""

from __future__ import annotations

import queue
from concurrent import futures
from pathlib import Path

from render.dataset.worker import WorkerProcess
from scenegen.dataset.tasks import Task


class LocalPool:
    """Runs at most `workers` tasks at once on this machine, each worker process rendering up to
    `tasks_per_process` tasks one after another (1: a fresh process for every task)."""

    def __init__(self, root: Path, workers: int, tasks_per_process: int):
        self.root = root
        self.slots = workers
        self.where = f"{workers} local worker{'s' if workers != 1 else ''}"
        self._pool = futures.ThreadPoolExecutor(max_workers=workers, thread_name_prefix="dataset-task")
        self._idle: queue.SimpleQueue[WorkerProcess] = queue.SimpleQueue()
        self._all = [WorkerProcess(root, tasks_per_process) for _ in range(workers)]
        for worker in self._all:
            self._idle.put(worker)

    def _run(self, task: Task, log_path: Path, result_path: Path) -> dict:
        worker = self._idle.get()        # never waits: no more tasks run at once than there are workers
        try:
            return worker.run(task, log_path, result_path)
        finally:
            self._idle.put(worker)

    def submit(self, task: Task, log_path: Path, result_path: Path) -> futures.Future:
        return self._pool.submit(self._run, task, log_path, result_path)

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
        for worker in self._all:
            worker.close()
