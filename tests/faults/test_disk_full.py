"""A full disk or an output that may not be written: one clear sentence, a non-zero exit, nothing corrupted,
and the same command completes the work once there is room. Simulated (a write that raises ENOSPC halfway)
and, where the machine lets tests mount, real (a tiny tmpfs; a read-only one)."""

from __future__ import annotations

import contextlib
import errno
import os
import subprocess
from pathlib import Path

import pytest
from PIL import Image

from render.check import check_folder
from scenegen.atomic import is_temporary
from tests.faults.helpers import run_cli, tree_digest

RENDER = ["render", "--resolution", "64x48", "--samples", "1", "--frames", "6", "--seed", "2",
          "--config", None, "--out", None]
WORLD = "[world]\nsize_m = 400.0\nrural_grid_m = 5.0\nurban_grid_m = 8.0\n"


def _render_argv(tmp: Path, out: Path) -> list[str]:
    (tmp / "world.toml").write_text(WORLD)
    argv = list(RENDER)
    argv[argv.index("--config") + 1], argv[argv.index("--out") + 1] = str(tmp / "world.toml"), str(out)
    return argv


def _last_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert lines and "Traceback" not in err, err
    return lines[-1]


def _no_temporaries(folder: Path) -> bool:
    return not any(is_temporary(p.name) for p in folder.rglob(".*"))


def _fail_on_call(n: int, real):
    """A replacement for a writer that, on its n-th call, writes part of a file and then fails as a full disk does."""
    calls = {"n": 0}

    def write(self, fp, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == n:
            Path(fp).write_bytes(b"\x89PNG\r\n\x1a\n half a file")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(self, fp, *args, **kwargs)
    return write


@contextlib.contextmanager
def mounted_tmpfs(path: Path, options: str):
    """A tmpfs at path (root only, and only where the container allows mounts); skips the test otherwise."""
    path.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({proc.stderr.strip() or proc.returncode})")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], capture_output=True)


def _remount(path: Path, options: str) -> None:
    subprocess.run(["mount", "-o", f"remount,{options}", str(path)], check=True, capture_output=True)


@pytest.mark.blender
def test_render_disk_full_midway_then_resumes(tmp_path, capsys, monkeypatch):
    pytest.importorskip("bpy")
    out = tmp_path / "seq"
    monkeypatch.setattr(Image.Image, "save", _fail_on_call(7, Image.Image.save))   # frame 3's mask
    code, _, err = run_cli(_render_argv(tmp_path, out), capsys)
    line = _last_line(err)
    assert code == 2 and "disk is full" in line and "mask/000003.png" in line, line
    assert _no_temporaries(out)
    done = {p.name for p in (out / "rgb").iterdir()}
    assert done == {f"{i:06d}.png" for i in range(3)}
    problems = check_folder(out).problems
    assert all(what.startswith(("is present", "is missing")) for _, what in problems), problems  # unfinished, not broken
    kept = {p: p.stat().st_mtime_ns for p in (out / "rgb").iterdir()}
    monkeypatch.undo()
    code, _, err = run_cli(_render_argv(tmp_path, out), capsys)
    assert code == 0, err
    assert all(p.stat().st_mtime_ns == t for p, t in kept.items())        # finished frames were kept, not redone
    assert check_folder(out).problems == []


def test_train_disk_full_keeps_the_last_good_checkpoint(tmp_path, capsys, monkeypatch):
    torch = pytest.importorskip("torch")
    pytest.importorskip("kornia")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)   # a busy 2-core machine: one thread is several times faster
    try:
        _train_disk_full(tmp_path, capsys, monkeypatch)
    finally:
        torch.set_num_threads(threads)


def _train_disk_full(tmp_path, capsys, monkeypatch):
    import train.checkpoint
    from eval.raycast_scene import write_raycast_sequence
    from train.checkpoint import load_checkpoint

    seq = write_raycast_sequence(tmp_path / "data", seed=1, frames=8, width=96, height=64)
    run = tmp_path / "run"
    argv = ["train", "--data", seq, "--out", run, "--resolution", "96x64", "--batch-size", "1", "--max-steps", "4",
            "--val-every", "2", "--frame-offset", "1", "--val-max-frames", "1"]
    real, calls = train.checkpoint.atomic_write_bytes, []

    def full_on_the_third(path, data):      # best.pt and last.pt at step 2, then the disk fills at step 4
        calls.append(Path(path).name)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real(path, data)

    monkeypatch.setattr(train.checkpoint, "atomic_write_bytes", full_on_the_third)
    code, _, err = run_cli(argv, capsys)
    assert code == 2 and "disk is full" in _last_line(err), err
    assert load_checkpoint(run / "last.pt")["step"] == 2 and _no_temporaries(run)
    monkeypatch.undo()
    code, _, err = run_cli(argv + ["--resume"], capsys)
    assert code == 0, err
    assert load_checkpoint(run / "last.pt")["step"] == 4


@pytest.mark.blender
def test_render_on_a_real_full_disk_then_a_read_only_one(tmp_path, capsys):
    """A 96 KiB tmpfs fills up after a few frames; remounted larger, the same command completes the sequence;
    remounted read-only, a rerun with other settings is refused in one sentence and changes nothing."""
    pytest.importorskip("bpy")
    with mounted_tmpfs(tmp_path / "disk", "size=96k") as disk:
        out = disk / "seq"
        code, _, err = run_cli(_render_argv(tmp_path, out), capsys)
        line = _last_line(err)
        assert code == 2 and "disk is full" in line, line
        assert _no_temporaries(out)
        assert all(w.startswith(("is present", "is missing")) for _, w in check_folder(out).problems)
        _remount(disk, "size=4m")
        code, _, err = run_cli(_render_argv(tmp_path, out), capsys)
        assert code == 0, err
        assert check_folder(out).problems == []
        before = tree_digest(out)
        _remount(disk, "ro")
        code, _, err = run_cli(_render_argv(tmp_path, disk / "other"), capsys)
        line = _last_line(err)
        assert code == 2 and "Read-only file system" in line, line
        assert tree_digest(out) == before
