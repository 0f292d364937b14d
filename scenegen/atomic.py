"""Atomic file writes: write to a temporary file beside the target, flush it to disk, then rename over it.

A reader (or a rerun after a kill) sees either the old file or the whole new one, never half a file.
Temporaries are named ``.<name>.<random>.tmp<suffix>`` so that a rerun can recognise and remove the
ones a killed process left behind (:func:`is_temporary`, :func:`remove_temporaries`).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import re
import tempfile
from pathlib import Path
from typing import Iterator

from scenegen.errors import UserError

# mkstemp's random part is 8 characters of [a-z0-9_]; the suffix is kept so that writers that go by it
# (PIL, OpenEXR, onnx) see the right one.
_TEMPORARY = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp(\.[A-Za-z0-9]+)?$")
_UMASK = os.umask(0o022)  # the process's umask, read the only way POSIX offers (set and restore)
os.umask(_UMASK)


def is_temporary(name: str) -> bool:
    """True for the name of a temporary file this module creates (left behind only by a killed process)."""
    return bool(_TEMPORARY.match(name))


def remove_temporaries(folder: str | Path) -> list[Path]:
    """Delete the temporaries left in folder and its sub-folders by an interrupted writer; returns them."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    stale = [p for p in folder.rglob(".*") if p.is_file() and is_temporary(p.name)]
    for p in stale:
        p.unlink(missing_ok=True)
    return stale


def _sync_folder(folder: Path) -> None:
    """Make a rename in folder durable (a no-op where the platform cannot open folders)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary name beside path for a writer that needs a file name; on success the file is
    flushed to disk and renamed over path, on any error (disk full, a kill signal turned exception) removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes 0600; the file people get is as readable as any other they write
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError) and (exc.filename is None or str(exc.filename) == str(tmp)):
            exc.filename = str(path)  # a full disk is reported for the file the user knows, not the temporary
        raise
    _sync_folder(path.parent)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write data to path so that readers see either the old file or the whole new one."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def atomic_write_json(path: str | Path, obj) -> None:
    atomic_write_bytes(path, (json.dumps(obj, indent=1) + "\n").encode())


def atomic_write_text(path: str | Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


@contextlib.contextmanager
def folder_lock(folder: str | Path, what: str) -> Iterator[None]:
    """Hold an exclusive lock on folder while writing it, so that two runs never write one folder at once.

    The lock is the kernel's (flock on the folder itself, so no file is left behind) and a killed process
    releases it. A second run gets a UserError saying that `what` is in progress."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise UserError(f"another {what} is writing {folder} right now; wait for it to finish or "
                                f"choose another --out") from None
            raise
        yield
    finally:
        os.close(fd)
