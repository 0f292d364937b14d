"""`scenegen render` killed with SIGKILL at seeded random moments, then rerun: no corrupt file after any kill,
only the missing frames rendered again, and the final folder identical, file for file, to an uninterrupted
run; and the same seed rendered twice gives identical depth and RGB. Real processes (a kill is a kill)."""

from __future__ import annotations

import json
import os
import queue
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from render.exr import read_depth_exr
from render.images import read_mask, read_rgb
from render.sequence import INCOMPLETE_MARKER
from scenegen.atomic import is_temporary
from tests.faults.helpers import lines_on_a_thread, tree_digest

pytest.importorskip("bpy")

pytestmark = [pytest.mark.blender, pytest.mark.slow]

FRAMES = 8
WORLD = "[world]\nsize_m = 400.0\nrural_grid_m = 5.0\nurban_grid_m = 8.0\n"  # a small world: a fast start


def _argv(root: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "scenegen", "render", "--resolution", "64x48", "--samples", "1", "--frames",
            str(FRAMES), "--seed", "5", "--trajectory", "orbit", "--config", str(root / "world.toml"), "--out", str(out)]


def _env() -> dict:
    return {**os.environ, "OMP_NUM_THREADS": "1"}


def _render(root: Path, out: Path) -> subprocess.CompletedProcess:
    proc = subprocess.run(_argv(root, out), capture_output=True, text=True, env=_env(), cwd=root)
    assert proc.returncode == 0, proc.stderr
    return proc


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted render, made at the very --out the killed runs use (so that meta.json's command and
    config.out agree), then moved aside."""
    root = tmp_path_factory.mktemp("render-kill")
    (root / "world.toml").write_text(WORLD)
    _render(root, root / "seq")
    (root / "seq").rename(root / "reference")
    return root


def _complete_frames(seq: Path) -> dict[int, tuple]:
    """Frames whose three files are all there, with (inode, mtime) of each: a re-rendered file changes both."""
    done = {}
    for i in range(FRAMES):
        files = [seq / "rgb" / f"{i:06d}.png", seq / "depth" / f"{i:06d}.exr", seq / "mask" / f"{i:06d}.png"]
        if all(f.is_file() for f in files):
            done[i] = tuple((f.stat().st_ino, f.stat().st_mtime_ns) for f in files)
    return done


def _assert_nothing_corrupt(seq: Path) -> int:
    """Every file a kill left is whole (temporaries aside, which are hidden and swept by the next run);
    returns how many temporaries there were."""
    temporaries = 0
    for p in sorted(seq.rglob("*")):
        if not p.is_file():
            continue
        if is_temporary(p.name):
            temporaries += 1
        elif p.suffix == ".exr":
            assert np.isfinite(read_depth_exr(p)).all()
        elif p.parent.name == "mask":
            read_mask(p)
        elif p.suffix == ".png":
            assert read_rgb(p).shape == (48, 64, 3)
        elif p.suffix == ".json":
            json.loads(p.read_text())
    return temporaries


def _killed_run(root: Path, seq: Path, rng: np.random.Generator, remaining: int) -> tuple[int, list[str]]:
    """Start a render and SIGKILL it: during start-up (at a random time, but at the latest when it says its
    engine is ready, i.e. before it renders anything: a fast start-up can be over within the random time, and
    with one or two frames left the run would finish), or a random delay after a random frame of this run. The
    stderr lines are read on a thread while this one waits. Returns (the exit status, the progress lines)."""
    proc = subprocess.Popen(_argv(root, seq), stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            env=_env(), cwd=root)
    lines, reader = lines_on_a_thread(proc.stderr)
    progress = []
    if remaining <= 2 or rng.random() < 0.25:
        deadline = time.perf_counter() + rng.uniform(0.3, 2.5)
        while (wait := deadline - time.perf_counter()) > 0:
            try:
                line = lines.get(timeout=wait)
            except queue.Empty:
                break
            if line is None or line.startswith("[render] cycles ready"):
                break
    else:
        # kill after this many frames of this run; the delay below may let one more finish, and at least one
        # must stay missing for the final run to resume
        after = int(rng.integers(1, remaining - 1))
        while (line := lines.get()) is not None:
            if line.startswith("[render] frame"):
                progress.append(line)
                if len(progress) == after:
                    break
        time.sleep(rng.uniform(0.0, 0.06))             # a frame takes ~0.05 s here: land anywhere inside one
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    reader.join()
    proc.stderr.close()
    return proc.returncode, progress


def test_killed_render_resumes_to_identical_files(reference):
    root, seq = reference, reference / "seq"
    rng = np.random.default_rng(20261215)
    kills = 0
    for attempt in range(5):
        before = _complete_frames(seq) if seq.exists() else {}
        code, lines = _killed_run(root, seq, rng, FRAMES - len(before))
        kills += code == -signal.SIGKILL
        after = _complete_frames(seq) if seq.exists() else {}
        for i, stamp in before.items():       # what was finished before this run was not rendered again
            assert after.get(i) == stamp, f"attempt {attempt}: frame {i} was rewritten"
        if seq.exists():
            left = _assert_nothing_corrupt(seq)
            print(f"kill {attempt}: exit {code}, {len(before)} -> {len(after)} frames complete, "
                  f"{len(lines)} rendered, {left} temporaries left")
    assert kills >= 4, "the kills should land while the render runs"
    before = _complete_frames(seq)
    assert len(before) < FRAMES and (seq / INCOMPLETE_MARKER).exists()
    final = _render(root, seq)
    rendered = [l for l in final.stderr.splitlines() if l.startswith("[render] frame")]
    assert len(rendered) == FRAMES - len(before), "only the missing frames are rendered again"
    after = _complete_frames(seq)
    assert all(after[i] == stamp for i, stamp in before.items())
    assert tree_digest(seq) == tree_digest(root / "reference")    # meta.json, cameras.json and every frame


def test_same_seed_renders_identical_depth_and_rgb(reference):
    """A second, independent run in another folder: identical frames; meta.json differs only where it names
    that folder (config.out and the command line)."""
    root = reference
    again = root / "again"
    _render(root, again)
    meta_a, meta_b = (json.loads((f / "meta.json").read_text()) for f in (again, root / "reference"))
    assert meta_a["scene_hash"] == meta_b["scene_hash"], "the world code changed between the two runs"
    ours, theirs = tree_digest(again), tree_digest(root / "reference")
    frames = [k for k in theirs if k.split("/")[0] in ("rgb", "depth", "mask")]
    assert len(frames) == 3 * FRAMES and all(ours[k] == theirs[k] for k in frames)
    assert ours["cameras.json"] == theirs["cameras.json"] and ours["transforms.json"] == theirs["transforms.json"]
    differing = sorted(k for k in meta_a if meta_a[k] != meta_b[k])
    assert differing == ["command", "config"]
    assert {k for k in meta_a["config"] if meta_a["config"][k] != meta_b["config"][k]} == {"out"}
    shutil.rmtree(again)


def test_scene_hash_is_stable_across_processes():
    """The same seed and settings give the same SceneSpec hash in fresh interpreters with different hash seeds."""
    code = ("from scenegen.worlds import build_world; from scenegen.worlds.config import WorldConfig; "
            "c = WorldConfig(size_m=400.0, rural_grid_m=5.0, urban_grid_m=8.0); "
            "print(*(build_world(s, 7, c).content_hash() for s in ('rural', 'urban')))")
    hashes = {tuple(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                                   env={**os.environ, "PYTHONHASHSEED": seed}).stdout.split()) for seed in ("1", "2")}
    assert len(hashes) == 1 and all(len(h) >= 16 for h in next(iter(hashes)))
