"""A report or bench/train_plan.py killed while its pool trains: no training worker outlives it.

The pool is eval.report_run.training_pool, the one PlanRunner trains in; the workers here hold a task
that would run for minutes, so that only their parent's death can end them in time."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("torch")

pytestmark = [pytest.mark.torch]

REPO = Path(__file__).resolve().parents[2]

SCRIPT = '''
import os, sys, time
from pathlib import Path
from eval.report_run import training_pool

def hold(folder):
    Path(folder, str(os.getpid())).write_text("")
    time.sleep(300)

if __name__ == "__main__":
    with training_pool(2, 1) as pool:
        futures = [pool.submit(hold, sys.argv[1]) for _ in range(2)]
        for future in futures:
            future.result()
'''


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads process states from /proc (Linux)")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_training_workers_die_with_a_killed_report(tmp_path, sig):
    script, held = tmp_path / "report.py", tmp_path / "held"
    script.write_text(SCRIPT)
    held.mkdir()
    env = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1"}
    parent = subprocess.Popen([sys.executable, str(script), str(held)], cwd=REPO, env=env,
                              stderr=subprocess.PIPE)
    deadline = time.monotonic() + 180
    while len(list(held.iterdir())) < 2:
        assert parent.poll() is None, parent.stderr.read().decode()
        assert time.monotonic() < deadline, "the pool's workers did not start in time"
        time.sleep(0.1)
    workers = [int(p.name) for p in held.iterdir()]
    assert all(_alive(pid) for pid in workers)

    parent.send_signal(sig)
    parent.wait()
    parent.stderr.close()
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    survivors = [pid for pid in workers if _alive(pid)]
    for pid in survivors:                       # leave nothing behind even when the test fails
        os.kill(pid, signal.SIGKILL)
    assert not survivors, f"{len(survivors)} training worker(s) outlived the killed report"
