"""`scenegen train` killed with SIGKILL after a checkpoint, at seeded random moments, and resumed with --resume:
last.pt is always loadable, and the resumed run has the loss curve, validation figures and final weights of an
uninterrupted run, exactly. Real processes, one thread each (the loss of a float sum depends on the threads)."""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("kornia")

from tests.faults.helpers import lines_on_a_thread  # noqa: E402
from train.checkpoint import load_checkpoint  # noqa: E402

pytestmark = [pytest.mark.torch, pytest.mark.slow]

STEPS, EVERY = 10, 2      # the first kill leaves last.pt at most at step 6, the second (resumed) at most at 8


def _argv(seq: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "scenegen", "train", "--data", str(seq), "--out", str(out), "--resolution", "96x64",
            "--batch-size", "1", "--max-steps", str(STEPS), "--val-every", str(EVERY), "--log-every", "1",
            "--frame-offset", "1", "--val-max-frames", "1", *extra]


def _env() -> dict:
    return {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _records(run: Path, kind: str) -> list[dict]:
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines() if line.strip()]
    return [{k: v for k, v in r.items() if k != "triplets_per_s"} for r in rows if r["kind"] == kind]


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    from eval.raycast_scene import write_raycast_sequence

    return write_raycast_sequence(tmp_path_factory.mktemp("train-kill") / "seq", seed=3, frames=10, width=96, height=64)


def _validation_step(line: str) -> int | None:
    return int(line.split()[3].rstrip(":")) if line.startswith("validation at step") else None


def _kill_after_a_checkpoint(argv: list[str], rng: np.random.Generator, cwd: Path, latest: int) -> int:
    """Run argv, SIGKILL it a random moment after its first "validation at step" line (last.pt is written just
    before that line), i.e. inside a later training step or checkpoint write. The moment is a random share of the
    run's own checkpoint cycle (from its first step line to that validation line: EVERY steps, a validation and a
    write; a process's first validation is its slowest), so the kill lands within about one cycle on a fast machine
    as on a slow one. That share can outlast the later, faster cycles, so the kill comes at the latest with the
    validation line of step `latest`: never after the run has saved its last step. The lines are read on a thread
    while this one waits for the moment. Returns the exit status."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=_env(), cwd=cwd)
    lines, reader = lines_on_a_thread(proc.stdout)
    first_step = None
    while (line := lines.get()) is not None:
        if first_step is None and line.startswith("epoch"):
            first_step = time.perf_counter()
        if _validation_step(line) is not None:
            break
    cycle = time.perf_counter() - (first_step or time.perf_counter())
    deadline = time.perf_counter() + rng.uniform(0.0, 1.0) * cycle
    while line is not None and (_validation_step(line) or 0) < latest and time.perf_counter() < deadline:
        try:
            line = lines.get(timeout=deadline - time.perf_counter())
        except (queue.Empty, ValueError):      # ValueError: the deadline passed between the check and the call
            break
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    reader.join()
    proc.stdout.close()
    return proc.returncode


def _assert_whole_after_kill(code: int, run: Path) -> int:
    """The kill landed while the run was going and left a loadable last.pt and readable metrics; its step."""
    assert code == -signal.SIGKILL, "the run should still be going when it is killed"
    saved = load_checkpoint(run / "last.pt")
    assert 0 < saved["step"] < STEPS
    _records(run, "train")
    return saved["step"]


def test_killed_training_resumes_exactly(sequence, tmp_path):
    straight, killed = tmp_path / "straight", tmp_path / "killed"
    subprocess.run(_argv(sequence, straight), check=True, capture_output=True, env=_env(), cwd=tmp_path)
    rng = np.random.default_rng(7)
    # The first kill leaves a checkpoint cycle after it for the second to fall into before the run's last one.
    first_code = _kill_after_a_checkpoint(_argv(sequence, killed), rng, tmp_path, latest=STEPS - 2 * EVERY)
    first = _assert_whole_after_kill(first_code, killed)
    second_code = _kill_after_a_checkpoint(_argv(sequence, killed, "--resume"), rng, tmp_path, latest=STEPS - EVERY)
    second = _assert_whole_after_kill(second_code, killed)
    print(f"killed twice, last.pt at steps {first} and {second}")
    subprocess.run(_argv(sequence, killed, "--resume"), check=True, capture_output=True, env=_env(), cwd=tmp_path)
    assert _records(killed, "train") == _records(straight, "train")       # the loss curve, step by step
    assert _records(killed, "val") == _records(straight, "val")
    a, b = load_checkpoint(straight / "last.pt"), load_checkpoint(killed / "last.pt")
    assert a["step"] == b["step"] == STEPS
    assert all(torch.equal(a["model"][k], b["model"][k]) for k in a["model"])
