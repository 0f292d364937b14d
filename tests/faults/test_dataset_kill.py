"""`scenegen dataset` killed with SIGKILL while its workers render, then rerun: no worker outlives the
parent, the manifest stays readable, the rerun renders neither the finished sequences nor the finished
frames of the interrupted ones again, and the dataset ends identical (checksums) to an uninterrupted run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from render.dataset.worker import worker_processes
from scenegen.dataset.manifest import MANIFEST, file_checksums
from tests.test_dataset_render import small_plan

pytest.importorskip("bpy")

pytestmark = [pytest.mark.blender, pytest.mark.slow]

PLAN = small_plan([("urban", "flyover", 3), ("rural", "orbit", 1)], seeds=(70, 80), frames=4,
                  extra="[split]\ntrain = 0.5\ntest = 0.5\n")


def _command(plan: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "scenegen", "dataset", "--plan", str(plan), "--out", str(out), "--workers", "2"]


def _manifest(out: Path) -> dict | None:
    try:
        return json.loads((out / MANIFEST).read_text())
    except (OSError, ValueError):
        return None


def _stamps(folder: Path) -> dict[str, tuple[int, int]]:
    return {p.relative_to(folder).as_posix(): (p.stat().st_ino, p.stat().st_mtime_ns)
            for p in folder.rglob("*") if p.is_file() and p.suffix in (".png", ".exr")}


def _finished_frames(folder: Path) -> dict[str, tuple[int, int]]:
    """(inode, mtime) of the files of every frame whose rgb, depth and mask are all written."""
    stamps = _stamps(folder)
    out = {}
    for name in (p.stem for p in (folder / "rgb").glob("*.png")) if (folder / "rgb").is_dir() else []:
        files = [f"rgb/{name}.png", f"depth/{name}.exr", f"mask/{name}.png"]
        if all(f in stamps for f in files):
            out.update({f: stamps[f] for f in files})
    return out


def test_killed_dataset_run_resumes_to_the_uninterrupted_result(tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text(PLAN)
    reference = subprocess.run(_command(plan, tmp_path / "reference"), capture_output=True, text=True)
    assert reference.returncode == 0, reference.stderr
    expected = {e["name"]: e for e in _manifest(tmp_path / "reference")["sequences"]}

    out = tmp_path / "killed"
    proc = subprocess.Popen(_command(plan, out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        manifest = _manifest(out)
        if manifest and any(e["complete"] for e in manifest["sequences"]):
            break
        assert proc.poll() is None, proc.stderr.read().decode()
        time.sleep(0.1)
    else:
        pytest.fail("no sequence finished in time")
    time.sleep(float(np.random.default_rng(3).uniform(0.0, 1.0)))     # somewhere inside the next renders
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    proc.stderr.close()
    for _ in range(50):                                                # the workers die with their parent
        if not worker_processes(out):
            break
        time.sleep(0.1)
    assert not worker_processes(out), "a worker outlived the killed dataset run"

    manifest = _manifest(out)
    assert manifest is not None, "the manifest is not readable after the kill"
    done = [e["name"] for e in manifest["sequences"] if e["complete"]]
    unfinished = [e["name"] for e in manifest["sequences"] if not e["complete"]]
    assert done and unfinished, "the kill should fall between the first and the last sequence"
    kept = {name: _stamps(out / "sequences" / name) for name in done}
    partial = {name: _finished_frames(out / "sequences" / name) for name in unfinished}

    rerun = subprocess.run(_command(plan, out), capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{len(unfinished)} of 4 sequences to render" in rerun.stderr
    final = _manifest(out)
    assert all(e["complete"] for e in final["sequences"]) and not final["failed"]
    for entry in final["sequences"]:
        assert entry["checksums"] == file_checksums(out / entry["path"])
        same = expected[entry["name"]]
        assert entry["checksums"] == same["checksums"], (entry["name"], entry["scene_hash"], same["scene_hash"])
    for name, stamps in kept.items():                                   # finished sequences: not touched
        assert _stamps(out / "sequences" / name) == stamps, name
    for name, frames in partial.items():                                # finished frames: not rendered again
        now = _stamps(out / "sequences" / name)
        assert {f: now[f] for f in frames} == frames, name
    assert os.listdir(out / "logs")
