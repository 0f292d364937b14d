"""Which code rendered a sequence: a digest of the project's world and render sources, kept in the manifest.

A dataset's plan hash says what was asked for, not what the generator made of it: after a change to the
world generator or the renderer, a folder rendered earlier still passes as "complete" for the same plan,
and a report would train on the old worlds under the new code's name. Every finished sequence therefore
records the digest of the code that rendered it (``code`` in its manifest entry), and a rerun that finds
sequences of other code says how many (it keeps them: resuming never throws work away unasked).

The digest covers every Python source of the packages a render runs (``scenegen`` and ``render``), so an
edit that changes no frame (a help text) changes it too: it tells "maybe other frames", never "the same
frames" when they differ. Byte-identity of frames across workers and executors is tested elsewhere; this is
about runs of different checkouts.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("scenegen", "render")


def source_files(root: Path = PROJECT_ROOT) -> list[Path]:
    """The Python sources the digest covers, in a fixed order."""
    return sorted(p for package in PACKAGES for p in (root / package).rglob("*.py") if "__pycache__" not in p.parts)


def digest_of(root: Path = PROJECT_ROOT) -> str:
    """sha256 over each source's path (relative to root) and bytes."""
    h = hashlib.sha256()
    for path in source_files(root):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """The digest of this checkout's sources (computed once per process)."""
    return digest_of()


def sequences_of_other_code(manifest: dict, current: str | None = None) -> list[str]:
    """Names of the complete sequences whose manifest entry records other code than current (default: this
    checkout's), or none at all (rendered before the manifest recorded it)."""
    current = current or code_digest()
    return [e["name"] for e in manifest.get("sequences", []) if e.get("complete") and e.get("code") != current]


def other_code_note(manifest: dict) -> str | None:
    """One line for the log when some complete sequences were rendered by other code; None when none were."""
    names = sequences_of_other_code(manifest)
    if not names:
        return None
    done = sum(1 for e in manifest["sequences"] if e.get("complete"))
    example = ", ".join(names[:2]) + (" ..." if len(names) > 2 else "")
    return (f"[dataset] note: {len(names)} of {done} complete sequences ({example}) were rendered by other code "
            f"than this checkout's world generator and renderer (or before datasets recorded it); they are kept "
            f"as they are: render into a new --out for this code's frames")
