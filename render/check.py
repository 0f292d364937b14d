"""`scenegen check DIR`: validate a sequence folder or a dataset file by file; print each problem, exit 1 if any.

A sequence folder: cameras.json well formed (render.camera_file), every frame it lists present and
readable, images of the size it states, depth finite and within [0, max_depth], masks consistent with the
depth, no frame file it does not list, no temporary left by an interrupted write, transforms.json and
meta.json readable and consistent. A dataset (a folder with dataset.json): each sequence of its
``sequences`` list checked so, its frame count and its file checksums (sha256) compared with the manifest.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from render.camera_file import cameras_problems, safe_relative_path
from render.exr import read_depth_exr
from render.images import read_mask, read_rgb
from render.sequence import INCOMPLETE_MARKER
from scenegen.atomic import is_temporary
from scenegen.dataset.manifest import MANIFEST, file_checksums, read_manifest
from scenegen.errors import UserError

HELP = "validate a sequence folder or a dataset, file by file"
FRAME_FOLDERS = ("rgb", "depth", "mask")


@dataclass
class CheckReport:
    """What was checked and every problem found, as (path relative to the checked folder, what is wrong)."""

    root: Path
    problems: list[tuple[str, str]] = field(default_factory=list)
    files: int = 0
    frames: int = 0
    sequences: int = 0

    def add(self, path: Path | str, what: str) -> None:
        rel = Path(path).relative_to(self.root) if Path(path).is_absolute() else Path(path)
        self.problems.append((rel.as_posix(), what))


def _reason(exc: UserError) -> str:
    """The reader's own words for why a file is unreadable (its cause), without the advice around it."""
    return f"cannot be read ({exc.__cause__})" if exc.__cause__ is not None else str(exc)


def _read_json(path: Path, report: CheckReport):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        report.add(path, f"is not readable JSON ({exc.__class__.__name__}: {exc})")
        return None


def _check_image(path: Path, size: tuple[int, int], report: CheckReport, reader=read_rgb):
    """The file read whole by reader ((H, W, ...) array) and of the stated size, or None with the problem noted."""
    report.files += 1
    try:
        image = reader(path)
    except UserError as exc:
        report.add(path, "is missing" if not path.is_file() else _reason(exc))
        return None
    if image.shape[1::-1] != size:
        report.add(path, f"is {image.shape[1]}x{image.shape[0]}, but cameras.json says {size[0]}x{size[1]}")
        return None
    return image


def _check_depth(path: Path, size: tuple[int, int], max_depth, report: CheckReport):
    depth = _check_image(path, size, report, reader=read_depth_exr)
    if depth is None:
        return None
    bad = ~np.isfinite(depth)
    if bad.any():
        report.add(path, f"holds {int(bad.sum())} depth values that are not finite (NaN or infinity)")
        return None
    top = np.inf if max_depth is None else max_depth
    outside = (depth < 0) | (depth > top * (1 + 1e-6))
    if outside.any():
        report.add(path, f"holds {int(outside.sum())} depth values outside [0, {max_depth}] m "
                         f"(from {float(depth.min()):.3g} to {float(depth.max()):.3g})")
        return None
    return depth


def _check_frames(folder: Path, cams: dict, report: CheckReport) -> None:
    size = (cams["width"], cams["height"])
    max_depth = (cams.get("depth") or {}).get("max_depth")
    clipped = "clipped" in str((cams.get("depth") or {}).get("invalid", ""))
    for frame in cams["frames"]:
        report.frames += 1
        _check_image(folder / frame["rgb"], size, report)
        depth = _check_depth(folder / frame["depth"], size, max_depth, report) if frame.get("depth") else None
        if frame.get("mask"):
            mask = _check_image(folder / frame["mask"], size, report, reader=read_mask)
            if mask is not None and depth is not None:
                _check_mask(folder / frame["mask"], mask, depth, max_depth, clipped, report)


def _check_mask(path: Path, mask: np.ndarray, depth: np.ndarray, max_depth, clipped: bool, report: CheckReport):
    """Valid pixels hold a depth in (0, max]; where the convention clips misses to max (rendered sequences),
    invalid pixels hold exactly max."""
    wrong = mask & ~((depth > 0) & (depth <= (np.inf if max_depth is None else max_depth)))
    if clipped and max_depth is not None:
        wrong |= ~mask & (depth != np.float32(max_depth))
    if wrong.any():
        report.add(path, f"disagrees with the depth on {int(wrong.sum())} pixels (valid where there is no surface "
                         f"closer than the maximum, or the other way round)")


def _check_unlisted(folder: Path, cams: dict | None, report: CheckReport) -> None:
    """Frame files no frame lists (left from another run), and temporaries of interrupted writes."""
    listed = set()
    if cams is not None:
        listed = {folder / f[k] for f in cams["frames"] for k in FRAME_FOLDERS if f.get(k)}
    for p in sorted(folder.rglob(".*")):
        if p.is_file() and is_temporary(p.name):
            report.add(p, "is a temporary file left by an interrupted write; run the same command again "
                          "(it removes them) or delete it")
    if cams is None:
        return
    for sub in FRAME_FOLDERS:
        for p in sorted((folder / sub).glob("*")) if (folder / sub).is_dir() else []:
            if p.is_file() and not p.name.startswith(".") and p not in listed:
                report.add(p, "is not listed in cameras.json (a frame of another run?)")


def _check_transforms(folder: Path, cams: dict, report: CheckReport) -> None:
    path = folder / "transforms.json"
    if not path.is_file():
        report.add(path, "is missing")
        return
    tf = _read_json(path, report)
    if tf is None:
        return
    posed = sum(1 for f in cams["frames"] if f.get("camera_to_world") is not None)
    if not isinstance(tf, dict) or (tf.get("w"), tf.get("h")) != (cams["width"], cams["height"]) \
            or len(tf.get("frames", [])) != posed:
        report.add(path, f"does not match cameras.json (it should describe {posed} posed frames of "
                         f"{cams['width']}x{cams['height']})")


def check_sequence(folder: Path, report: CheckReport) -> dict | None:
    """Check one sequence folder into report; returns its cameras.json document when it is usable."""
    report.sequences += 1
    if (folder / INCOMPLETE_MARKER).exists():
        report.add(folder / INCOMPLETE_MARKER, "is present: the render or import did not finish; run the same "
                                               "command again to resume it")
    cams_path = folder / "cameras.json"
    cams = _read_json(cams_path, report) if cams_path.is_file() else None
    if not cams_path.is_file():
        report.add(cams_path, "is missing")
    elif cams is not None:
        problems = cameras_problems(cams)
        for problem in problems:
            report.add(cams_path, problem)
        if problems:
            cams = None
    if (folder / "meta.json").is_file():
        _read_json(folder / "meta.json", report)
    else:
        report.add(folder / "meta.json", "is missing")
    _check_unlisted(folder, cams, report)
    if cams is not None:
        _check_frames(folder, cams, report)
        _check_transforms(folder, cams, report)
    return cams


def _check_checksums(folder: Path, expected: dict, report: CheckReport) -> None:
    found = file_checksums(folder)
    for rel in sorted(set(expected) | set(found)):
        if rel not in found:
            report.add(folder / rel, "is listed in the manifest but missing")
        elif rel not in expected:
            report.add(folder / rel, "is not in the manifest (added after the dataset was written?)")
        elif found[rel] != expected[rel]:
            report.add(folder / rel, "does not match its checksum in the manifest (changed or corrupted since)")


def check_dataset(root: Path, report: CheckReport) -> None:
    for k, entry in enumerate(read_manifest(root)["sequences"]):
        rel = entry.get("path") if isinstance(entry, dict) else None
        if not safe_relative_path(rel):
            report.add(root / MANIFEST, f"sequences[{k}] has no path inside the dataset folder")
            continue
        folder = root / rel
        if not entry.get("complete"):
            report.add(folder, "is not complete (the dataset run did not finish it); rerun `scenegen dataset` "
                               "with the same plan and --out")
            continue
        if not folder.is_dir():
            report.add(folder, "is listed in the manifest as complete but missing")
            continue
        cams = check_sequence(folder, report)
        if cams is not None and entry.get("frames") != len(cams["frames"]):
            report.add(folder / "cameras.json", f"lists {len(cams['frames'])} frames, the manifest {entry.get('frames')}")
        if isinstance(entry.get("checksums"), dict):
            _check_checksums(folder, entry["checksums"], report)


def check_folder(folder: str | Path) -> CheckReport:
    """Check a sequence folder or a dataset; a folder that is neither is a UserError."""
    root = Path(folder).resolve()
    if not root.is_dir():
        raise UserError(f"{folder} is not a folder; give a sequence folder or a dataset folder")
    report = CheckReport(root)
    if (root / MANIFEST).is_file():
        check_dataset(root, report)
    elif any((root / name).exists() for name in ("cameras.json", "meta.json", INCOMPLETE_MARKER)):
        check_sequence(root, report)
    else:
        raise UserError(f"{folder} is neither a sequence folder (cameras.json) nor a dataset ({MANIFEST}); "
                        f"give the folder that `scenegen render`, `import-real` or `dataset` wrote")
    return report


def add_arguments(parser) -> None:
    parser.add_argument("folder", metavar="DIR", help="a sequence folder, or a dataset folder (with dataset.json)")


def run(args) -> int:
    report = check_folder(args.folder)
    for path, what in report.problems:
        print(f"{path}: {what}")
    summary = (f"{report.sequences} sequence(s), {report.frames} frames, {report.files} frame files checked in "
               f"{args.folder}")
    if report.problems:
        print(f"scenegen check: {len(report.problems)} problem(s) in {summary}", file=sys.stderr)
        return 1
    print(f"all good: {summary}")
    return 0
