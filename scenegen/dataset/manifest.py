"""The dataset manifest, ``dataset.json`` at the dataset root: the plan, its hash, and every sequence.

Each entry of ``sequences`` holds name, path (relative to the dataset root), split, seed, scene,
trajectory, frames, complete, checksums ({path relative to the sequence folder: sha256}), and for a
variant its name, the sequence of the unchanged world (``base``) and what it changes. The file is
rewritten atomically whenever a task finishes, so a reader never sees half of it and a killed run
loses nothing it had recorded.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from scenegen import __version__ as project_version
from scenegen.atomic import atomic_write_json
from scenegen.dataset.plan import Plan
from scenegen.dataset.splits import SPLITS
from scenegen.dataset.tasks import Task
from scenegen.errors import UserError

MANIFEST = "dataset.json"
FORMAT = "scenegen-dataset"
VERSION = 1


def file_checksums(folder: str | Path) -> dict[str, str]:
    """sha256 of every file under folder (hidden files and temporaries left out), by relative path."""
    folder = Path(folder)
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder)
        if p.is_file() and not any(part.startswith(".") for part in rel.parts):
            h = hashlib.sha256()
            with open(p, "rb") as f:
                for block in iter(lambda: f.read(1 << 20), b""):
                    h.update(block)
            out[rel.as_posix()] = h.hexdigest()
    return out


def entry_for(task: Task) -> dict:
    """The manifest entry of a task that has not finished yet."""
    return {"name": task.name, "path": task.path, "split": task.split, "seed": task.seed, "scene": task.scene,
            "trajectory": task.trajectory, "frames": task.frames, "group": task.group, "variant": task.variant,
            "base": task.base, "changes": task.changes, "complete": False, "checksums": {}}


def new_manifest(plan: Plan, tasks: list[Task]) -> dict:
    return {"format": FORMAT, "version": VERSION, "project_version": project_version, "plan": plan.to_json(),
            "plan_hash": plan.hash(), "sequences": [entry_for(t) for t in tasks], "failed": []}


def count_complete(manifest: dict) -> dict:
    """The manifest with its "complete" block (sequences complete, of how many, by split) brought up to date."""
    counts = {s: sum(1 for e in manifest["sequences"] if e["split"] == s and e["complete"]) for s in SPLITS}
    manifest["complete"] = {"sequences": sum(counts.values()), "of": len(manifest["sequences"]), "by_split": counts}
    return manifest


def write_manifest(root: str | Path, manifest: dict) -> None:
    atomic_write_json(Path(root) / MANIFEST, count_complete(manifest))


def manifest_on_disk_is(root: str | Path, manifest: dict) -> bool:
    """True when the manifest file at root holds exactly this manifest (its counts brought up to date)."""
    try:
        return json.loads((Path(root) / MANIFEST).read_text()) == json.loads(json.dumps(count_complete(manifest)))
    except (OSError, ValueError):
        return False


def read_manifest(root: str | Path) -> dict:
    """The manifest of the dataset at root; UserError when root is not a dataset."""
    root = Path(root)
    path = root / MANIFEST
    if not path.is_file():
        raise UserError(f"{root} is not a dataset: it has no {MANIFEST} (make one with `scenegen dataset`)")
    try:
        manifest = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError, OSError) as exc:
        raise UserError(f"{path} is not readable JSON ({exc}); rerun `scenegen dataset` to rewrite it") from exc
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT or not isinstance(
            manifest.get("sequences"), list):
        raise UserError(f"{path} is not a scenegen dataset manifest; point at the folder `scenegen dataset` wrote")
    return manifest


def is_dataset(path: str | Path) -> bool:
    """True when path is a folder holding a scenegen dataset manifest."""
    try:
        read_manifest(path)
    except UserError:
        return False
    return True


def sequence_folders(dataset_dir: str | Path, split: str = "train") -> list[Path]:
    """The complete sequence folders of one split of a dataset, in plan order."""
    if split not in SPLITS:
        raise UserError(f"unknown split {split!r}; choose one of {', '.join(SPLITS)}")
    root = Path(dataset_dir)
    manifest = read_manifest(root)
    folders = []
    for entry in manifest["sequences"]:
        if entry.get("split") == split and entry.get("complete"):
            folder = root / entry["path"]
            if not (folder / "cameras.json").is_file():
                raise UserError(f"dataset {root} lists {entry['name']} as complete but {folder} holds no sequence; "
                                f"rerun `scenegen dataset` with the same plan and --out to render it again")
            folders.append(folder)
    if not folders:
        raise UserError(f"dataset {root} has no complete sequence in the {split} split; "
                        f"finish it with `scenegen dataset` or choose another split")
    return folders
