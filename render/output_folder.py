"""The render's output folder: new, resumed (same settings and world), refused (another run), or emptied (--overwrite).

A folder is "empty" when it holds nothing or only what a killed run leaves before its first real file
(temporaries); it "belongs" to a run when its meta.json has the run's configuration
fingerprint and, once the world is built, the same SceneSpec hash.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from scenegen.atomic import is_temporary
from scenegen.errors import UserError

# What `scenegen render` writes into a sequence folder: only these are removed by --overwrite.
SEQUENCE_FILES = ("meta.json", "cameras.json", "transforms.json", "scene.glb", ".incomplete")
SEQUENCE_FOLDERS = {"rgb": ".png", "depth": ".exr", "mask": ".png"}


def _is_scratch(p: Path) -> bool:
    return p.is_file() and is_temporary(p.name)


def _meta(out: Path) -> dict:
    try:
        meta = json.loads((out / "meta.json").read_text())
    except (OSError, ValueError):
        return {}
    return meta if isinstance(meta, dict) else {}


def is_empty(out: Path) -> bool:
    return not out.exists() or all(_is_scratch(p) for p in out.iterdir())


def check_output_folder(out: Path, fingerprint: str, overwrite: bool = False) -> bool:
    """True to resume an interrupted (or finished) run with these settings; False to start afresh.

    Raises when the folder holds something else, unless overwrite, which accepts a sequence folder of any
    settings (its files go in :func:`clear_sequence_folder`, after every other check)."""
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out} is a file, not a folder; choose another --out")
    if is_empty(out):
        return False
    if overwrite:
        foreign = foreign_entries(out)
        if foreign:
            raise UserError(f"--overwrite removes only a sequence's own files, and {out} also holds "
                            f"{foreign[0].relative_to(out)}; move that away or choose another --out")
        return False
    if _meta(out).get("config_fingerprint") == fingerprint:
        return True
    raise UserError(f"output folder {out} already holds other data (a different sequence or other files); "
                    f"choose another --out, or add --overwrite to replace a sequence rendered with other settings")


def check_same_world(out: Path, spec_hash: str) -> None:
    """A resumed folder must hold frames of this very world (the generator may have changed since)."""
    saved = _meta(out).get("scene_hash")
    if saved is not None and saved != spec_hash:
        raise UserError(f"{out} holds frames of another world (scene hash {saved[:12]}, these settings now build "
                        f"{spec_hash[:12]}: the world generator changed); add --overwrite or choose another --out")


def foreign_entries(out: Path) -> list[Path]:
    """Entries of out that `scenegen render` did not write (sorted)."""
    found = []
    for p in sorted(out.iterdir()):
        if p.name in SEQUENCE_FILES or _is_scratch(p):
            continue
        if p.is_dir() and p.name in SEQUENCE_FOLDERS:
            found += [q for q in sorted(p.iterdir())
                      if not (q.is_file() and (q.suffix == SEQUENCE_FOLDERS[p.name] or is_temporary(q.name)))]
            continue
        found.append(p)
    return found


def clear_sequence_folder(out: Path) -> None:
    """Remove a sequence's own files (checked by check_output_folder: nothing else is there)."""
    for name in SEQUENCE_FILES:
        (out / name).unlink(missing_ok=True)
    for name in SEQUENCE_FOLDERS:
        shutil.rmtree(out / name, ignore_errors=True)
    for p in out.iterdir():
        if p.is_file() and is_temporary(p.name):
            p.unlink(missing_ok=True)


def ensure_writable(out: Path) -> None:
    """Create out and write a probe file there; a clear sentence when the disk or the permissions refuse."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test.", suffix=".tmp", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UserError(f"cannot write to the output folder {out} ({exc.strerror}); choose another --out") from exc
