"""The worker process of a dataset: ``python -m render.dataset.worker ROOT PARENT_PID``.

A worker renders many tasks one after another, so that Python, bpy and the project are imported once
per worker rather than once per sequence (2.5 s of the 10-15 s a short flight costs to start). Each
request is one JSON line on standard input (the task, its log file and its result file); for each, the
worker sends its output to the task's log, renders the sequence (resuming a partial one) inside the
dataset root, so that every path meta.json records is relative and the files are byte-identical
whichever machine, executor or process ran it, writes its result (checksums, scene hash) atomically,
and answers one line on its standard output. An unexpected error ends the worker (after writing the
traceback to the task's log), so that no task ever starts from the state a failure left behind. The
worker dies with the process that started it, so that a killed dataset run leaves no render behind.

The parent side is WorkerProcess: one worker kept for many tasks, replaced after ``tasks_per_process``
of them (bounding whatever a long-lived Blender accumulates) or when it died.
"""

from __future__ import annotations

import ctypes
import gc
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from scenegen.atomic import atomic_write_json
from scenegen.dataset.code_digest import code_digest
from scenegen.dataset.manifest import file_checksums
from scenegen.dataset.tasks import Task
from scenegen.errors import UserError
from scenegen.lifetime import die_with_parent


def worker_processes(root: Path) -> list[int]:
    """Process ids of the workers rendering into the dataset at root on this machine (Linux: from /proc)."""
    found = []
    for proc in Path("/proc").iterdir() if Path("/proc").is_dir() else []:
        try:
            argv = (proc / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"render.dataset.worker" in argv and str(root).encode() in argv:
            found.append(int(proc.name))
    return found


def sequence_result(folder: Path) -> dict:
    """What the manifest records of a finished sequence folder (and the code that rendered it)."""
    meta = json.loads((folder / "meta.json").read_text())
    cams = json.loads((folder / "cameras.json").read_text())
    return {"checksums": file_checksums(folder), "scene_hash": meta.get("scene_hash"),
            "frames_written": len(cams.get("frames", [])), "code": code_digest()}


def run_task(root: Path, task: Task) -> dict:
    """Render task's sequence under root (in this process) and return its result."""
    from render.config import RenderConfig
    from render.pipeline import render_sequence
    from scenegen.config import build_dataclass

    os.chdir(root)
    cfg = build_dataclass(RenderConfig, task.render_values(), f"task {task.name}")
    render_sequence(cfg, edit=task.edit())
    return sequence_result(root / task.path)


def _last_line(path: Path) -> str:
    lines = [line.strip() for line in path.read_text(errors="replace").splitlines() if line.strip()]
    return lines[-1] if lines else "it printed nothing"


class WorkerProcess:
    """A worker process kept for up to tasks_per_process tasks (1: a fresh process for every task).

    Not thread-safe: each executor slot owns one."""

    def __init__(self, root: Path, tasks_per_process: int = 1):
        if tasks_per_process < 1:
            raise ValueError(f"tasks_per_process must be at least 1, got {tasks_per_process}")
        self.root, self.tasks_per_process = root, tasks_per_process
        self._proc: subprocess.Popen | None = None
        self._served = 0

    @property
    def pid(self) -> int | None:
        """The process id of the worker kept for the next task, or None when none is running."""
        return self._proc.pid if self._proc is not None else None

    def _start(self, log_path: Path) -> subprocess.Popen:
        # Until the first request redirects it, the worker's own output (an import error) goes to that task's log.
        with open(log_path, "ab") as early_log:
            return subprocess.Popen([sys.executable, "-m", "render.dataset.worker", str(self.root), str(os.getpid())],
                                    stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=early_log)

    def run(self, task: Task, log_path: Path, result_path: Path) -> dict:
        """Render task in the worker (started if needed) and wait; returns {'ok', 'error' or 'result', 'seconds'}."""
        result_path.unlink(missing_ok=True)
        log_path.parent.mkdir(parents=True, exist_ok=True)
        start = time.perf_counter()
        if self._proc is None:
            self._proc, self._served = self._start(log_path), 0
        request = {"task": task.to_json(), "log": str(log_path), "result": str(result_path)}
        try:
            self._proc.stdin.write((json.dumps(request) + "\n").encode())
            self._proc.stdin.flush()
            answered = bool(self._proc.stdout.readline())
        except (BrokenPipeError, ValueError):
            answered = False
        self._served += 1
        try:
            outcome = json.loads(result_path.read_text()) if answered else None
        except (OSError, ValueError):
            outcome = None
        if outcome is None:
            code = self._stop()
            outcome = {"ok": False, "error": f"the worker process exited with code {code} "
                                             f"({_last_line(log_path)}; see {log_path})"}
        elif self._served >= self.tasks_per_process:
            self._stop()
        result_path.unlink(missing_ok=True)
        return outcome | {"seconds": time.perf_counter() - start}

    def _stop(self) -> int | None:
        """Let the worker finish (its standard input closes) and return its exit code."""
        proc, self._proc = self._proc, None
        if proc is None:
            return None
        for stream in (proc.stdin, proc.stdout):
            try:
                stream.close()
            except OSError:
                pass
        return proc.wait()

    def close(self) -> None:
        self._stop()


def _output_to(log_path: str) -> None:
    """Send this process's standard output and error (Python's and Blender's C code's) to log_path."""
    sys.stdout.flush()
    sys.stderr.flush()
    fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)


def _release_memory() -> None:
    """Hand the memory the last world freed back to the system (glibc keeps freed heap pages otherwise), so
    that a long-lived worker stays at the size of one world rather than of the largest so far."""
    gc.collect()
    try:
        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError):      # not glibc: nothing to do
        pass


def serve(root: Path, requests, answers) -> None:
    """Render every request read from requests, answering one line on answers after each."""
    for line in requests:
        request = json.loads(line)
        _output_to(request["log"])
        task = Task.from_json(request["task"])
        try:
            outcome = {"ok": True, "result": run_task(root, task)}
        except UserError as exc:
            outcome = {"ok": False, "error": str(exc)}
        atomic_write_json(Path(request["result"]), outcome)
        _release_memory()
        answers.write("done\n")
        answers.flush()


def main(argv: list[str]) -> int:
    root, parent = Path(argv[0]), int(argv[1])
    die_with_parent(parent)
    # meta.json records the command line of a `scenegen render`; this one (paths, a pid) is not such a
    # command and would make the files differ from run to run.
    sys.argv = ["render.dataset.worker"]
    answers = os.fdopen(os.dup(1), "w")       # standard output itself goes to each task's log
    serve(root, sys.stdin, answers)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
