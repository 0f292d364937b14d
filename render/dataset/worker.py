"""One dataset task in its own fresh process: ``python -m render.dataset.worker ROOT RESULT PARENT_PID``.

The task (JSON) comes on standard input. The worker works inside the dataset root, so that every
path it records (meta.json's configuration) is relative and the files are byte-identical whichever
machine or executor ran it; renders the sequence (resuming a partial one); and writes its result
(checksums, scene hash) atomically to RESULT. Render progress goes to standard error (the task's log).
It dies with the process that started it, so that a killed dataset run leaves no render behind.
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from scenegen.atomic import atomic_write_json
from scenegen.dataset.manifest import file_checksums
from scenegen.dataset.tasks import Task
from scenegen.errors import UserError

_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> None:
    """Ask Linux to kill this process when its parent dies (elsewhere: nothing), then check it is alive."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent_pid:       # the parent died before prctl took effect
        sys.exit(3)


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
    """What the manifest records of a finished sequence folder."""
    meta = json.loads((folder / "meta.json").read_text())
    cams = json.loads((folder / "cameras.json").read_text())
    return {"checksums": file_checksums(folder), "scene_hash": meta.get("scene_hash"),
            "frames_written": len(cams.get("frames", []))}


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


def launch(root: Path, task: Task, log_path: Path, result_path: Path) -> dict:
    """Run task in a fresh worker process and wait; returns {'ok': bool, 'error': str, 'result': dict}.

    Called by every executor (the local pool, a Ray task), so that each task renders in the same way."""
    result_path.unlink(missing_ok=True)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with open(log_path, "ab") as log:
        proc = subprocess.run([sys.executable, "-m", "render.dataset.worker", str(root), str(result_path),
                               str(os.getpid())], input=json.dumps(task.to_json()).encode(),
                              stdout=log, stderr=log, check=False)
    try:
        outcome = json.loads(result_path.read_text())
    except (OSError, ValueError):
        outcome = {"ok": False, "error": f"the worker process exited with code {proc.returncode} "
                                         f"({_last_line(log_path)}; see {log_path})"}
    result_path.unlink(missing_ok=True)
    return outcome | {"seconds": time.perf_counter() - start}


def main(argv: list[str]) -> int:
    root, result_path, parent = Path(argv[0]), Path(argv[1]), int(argv[2])
    _die_with_parent(parent)
    # meta.json records the command line of a `scenegen render`; this one (paths, a pid) is not such a
    # command and would make the files differ from run to run.
    sys.argv = ["render.dataset.worker"]
    task = Task.from_json(json.loads(sys.stdin.read()))
    try:
        outcome = {"ok": True, "result": run_task(root, task)}
    except UserError as exc:
        outcome = {"ok": False, "error": str(exc)}
    atomic_write_json(result_path, outcome)
    return 0 if outcome["ok"] else 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
