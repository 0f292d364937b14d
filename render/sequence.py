"""The sequence folder: writer (renderers, importers) and reader (trainer, evaluator).

Layout (see DESIGN.md)::

    <sequence>/rgb/000000.png  depth/000000.exr  mask/000000.png
               cameras.json  transforms.json  meta.json  [scene.glb]

``cameras.json`` is the project's own record (OpenCV camera axes, camera-to-world, pixel-centre
origin, planar depth); ``transforms.json`` is the same cameras as nerfstudio reads them (OpenGL
camera axes, corner-origin principal point). Frames carry a ``segment`` number: frames of different
segments are separated by a cut, and no training triplet may straddle one.

While a render is in progress the folder holds ``.incomplete``; every frame file is written
atomically, so an interrupted render resumes by skipping the frames already complete.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import json

import numpy as np

from render.camera_file import cameras_problems
from render.exr import read_depth_exr, write_depth_exr
from render.images import read_mask, read_rgb, write_png
from scenegen.atomic import atomic_write_json, remove_temporaries
from scenegen.camera import Intrinsics, opencv_to_opengl_pose
from scenegen.errors import UserError

INCOMPLETE_MARKER = ".incomplete"
CAMERAS_VERSION = 1


def frame_name(index: int) -> str:
    return f"{index:06d}"


@dataclass
class FrameRecord:
    """One frame of a sequence; paths are relative to the sequence folder; pose is None where unknown."""

    index: int
    rgb: str
    depth: str | None = None
    mask: str | None = None
    camera_to_world: np.ndarray | None = None
    timestamp: float | None = None
    segment: int = 0
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        d = {"index": self.index, "rgb": self.rgb, "segment": self.segment}
        if self.depth is not None:
            d["depth"] = self.depth
        if self.mask is not None:
            d["mask"] = self.mask
        if self.camera_to_world is not None:
            d["camera_to_world"] = np.asarray(self.camera_to_world, dtype=np.float64).tolist()
        if self.timestamp is not None:
            d["timestamp"] = float(self.timestamp)
        d.update(self.extra)
        return d

    @classmethod
    def from_json(cls, d: dict) -> "FrameRecord":
        known = {"index", "rgb", "depth", "mask", "camera_to_world", "timestamp", "segment"}
        pose = d.get("camera_to_world")
        return cls(
            index=int(d["index"]), rgb=d["rgb"], depth=d.get("depth"), mask=d.get("mask"),
            camera_to_world=None if pose is None else np.asarray(pose, dtype=np.float64),
            timestamp=d.get("timestamp"), segment=int(d.get("segment", 0)),
            extra={k: v for k, v in d.items() if k not in known},
        )


def cameras_json(intr: Intrinsics, frames: list[FrameRecord], max_depth: float | None,
                 depth_kind: str = "planar_z", distortion=None) -> dict:
    """The cameras.json document (with "distortion": OpenCV's k1 k2 p1 p2 when the lens is not a pinhole)."""
    doc = {
        "version": CAMERAS_VERSION,
        "convention": {
            "world": "right-handed, z up, metres",
            "camera_axes": "opencv (x right, y down, z forward)",
            "pose": "camera_to_world",
            "pixel_origin": "centre of the top-left pixel is (0, 0)",
        },
        "depth": {"kind": depth_kind, "units": "metres", "max_depth": max_depth,
                  "invalid": "clipped to max_depth; mask is 0 there"},
        "width": intr.width,
        "height": intr.height,
        "K": intr.K.tolist(),
        "frames": [f.to_json() for f in frames],
    }
    if distortion is not None:
        doc["distortion"] = distortion.to_json()
    return doc


def transforms_json(intr: Intrinsics, frames: list[FrameRecord], distortion=None) -> dict:
    """The same cameras in nerfstudio's transforms.json (OpenGL camera axes, corner-origin cx, cy, OPENCV k1-p2)."""
    out = {
        "camera_model": "OPENCV",
        "fl_x": intr.fx, "fl_y": intr.fy,
        "cx": intr.cx + 0.5, "cy": intr.cy + 0.5,
        "w": intr.width, "h": intr.height,
        "k1": 0.0, "k2": 0.0, "p1": 0.0, "p2": 0.0,
        "frames": [],
    }
    if distortion is not None:      # render.lens_distortion.LensDistortion
        out.update(k1=distortion.k1, k2=distortion.k2, p1=distortion.p1, p2=distortion.p2)
    for f in frames:
        if f.camera_to_world is None:
            continue
        entry = {"file_path": f.rgb, "transform_matrix": opencv_to_opengl_pose(f.camera_to_world).tolist()}
        if f.depth is not None:
            entry["depth_file_path"] = f.depth
        if f.mask is not None:
            entry["mask_path"] = f.mask
        out["frames"].append(entry)
    return out


class SequenceWriter:
    """Writes a sequence folder frame by frame; atomic per file; resumable.

    Usage: ``w = SequenceWriter(folder, intr, max_depth, meta)``; ``w.frame_done(i)`` to skip finished
    frames on resume; ``w.write_frame(...)`` for each frame; ``w.finish()`` writes the camera files and
    removes the in-progress marker.
    """

    def __init__(self, folder: str | Path, intr: Intrinsics, max_depth: float | None, meta: dict,
                 depth_kind: str = "planar_z", distortion=None):
        self.folder = Path(folder)
        self.distortion = distortion    # a LensDistortion (k1 k2 p1 p2) or None: a pinhole
        self.intr = intr
        self.max_depth = max_depth
        self.meta = meta
        self.depth_kind = depth_kind
        self.frames: dict[int, FrameRecord] = {}
        # meta.json first: a folder killed at any later moment is recognised as this run's and resumed.
        atomic_write_json(self.folder / "meta.json", meta)
        (self.folder / INCOMPLETE_MARKER).touch()
        remove_temporaries(self.folder)  # what a killed run was writing (one writer at a time: see the callers)
        for sub in ("rgb", "depth", "mask"):
            (self.folder / sub).mkdir(parents=True, exist_ok=True)

    def record_for(self, index: int, pose, timestamp, segment: int = 0, with_depth: bool = True) -> FrameRecord:
        name = frame_name(index)
        return FrameRecord(
            index=index, rgb=f"rgb/{name}.png",
            depth=f"depth/{name}.exr" if with_depth else None,
            mask=f"mask/{name}.png" if with_depth else None,
            camera_to_world=None if pose is None else np.asarray(pose, dtype=np.float64),
            timestamp=timestamp, segment=segment,
        )

    def frame_done(self, index: int) -> bool:
        name = frame_name(index)
        return all((self.folder / sub / f"{name}.{ext}").is_file()
                   for sub, ext in (("rgb", "png"), ("depth", "exr"), ("mask", "png")))

    def add_existing(self, record: FrameRecord) -> None:
        self.frames[record.index] = record

    def write_frame(self, record: FrameRecord, rgb: np.ndarray, depth: np.ndarray | None = None,
                    mask: np.ndarray | None = None) -> None:
        """rgb: (H, W, 3) uint8; depth: (H, W) float32 (already clipped); mask: (H, W) bool."""
        if rgb.shape[:2] != (self.intr.height, self.intr.width):
            raise ValueError(f"frame {record.index}: image {rgb.shape[:2]} does not match the "
                             f"camera {self.intr.height}x{self.intr.width}")
        # Depth and mask first, RGB last: frame_done() needs all three, so a crash between them redoes it.
        if depth is not None:
            write_depth_exr(self.folder / record.depth, depth)
        if mask is not None:
            write_png(self.folder / record.mask, np.where(mask, 255, 0).astype(np.uint8))
        write_png(self.folder / record.rgb, rgb)
        self.frames[record.index] = record

    def update_meta(self, **entries) -> None:
        """Add entries known only after the frames (e.g. the cuts found while streaming a video) to meta.json."""
        self.meta.update(entries)
        atomic_write_json(self.folder / "meta.json", self.meta)

    def finish(self) -> None:
        frames = [self.frames[i] for i in sorted(self.frames)]
        atomic_write_json(self.folder / "cameras.json",
                          cameras_json(self.intr, frames, self.max_depth, self.depth_kind, self.distortion))
        atomic_write_json(self.folder / "transforms.json", transforms_json(self.intr, frames, self.distortion))
        (self.folder / INCOMPLETE_MARKER).unlink(missing_ok=True)


@dataclass
class Sequence:
    """A sequence folder read back: intrinsics, frames, meta."""

    folder: Path
    intrinsics: Intrinsics
    frames: list[FrameRecord]
    max_depth: float | None
    meta: dict

    @property
    def name(self) -> str:
        return self.folder.name

    def __len__(self) -> int:
        return len(self.frames)

    def has_depth(self) -> bool:
        return all(f.depth is not None for f in self.frames)

    def depth_is_metric(self) -> bool:
        """True when depth and poses are in metres: a rendered sequence's always; a real one's from `scenegen gt-real`
        when its reconstruction was scaled by GPS (gt_real.json "metric_scale"), not when its scale is arbitrary."""
        stats = self.folder / "gt_real.json"
        if stats.is_file():
            try:
                return bool(json.loads(stats.read_text()).get("metric_scale"))
            except (OSError, ValueError):
                return False
        return self.has_depth()

    def rgb(self, i: int) -> np.ndarray:
        """(H, W, 3) uint8 of frame position i (not frame index)."""
        return read_rgb(self.folder / self.frames[i].rgb)

    def depth(self, i: int) -> np.ndarray:
        """(H, W) float32 planar depth of frame position i."""
        rec = self.frames[i]
        if rec.depth is None:
            raise UserError(f"sequence {self.folder} has no depth for frame {rec.index}")
        return read_depth_exr(self.folder / rec.depth)

    def mask(self, i: int) -> np.ndarray:
        """(H, W) bool validity of frame position i (all valid below max depth when no mask file)."""
        rec = self.frames[i]
        if rec.mask is not None and (self.folder / rec.mask).is_file():
            return read_mask(self.folder / rec.mask)
        depth = self.depth(i)
        return np.isfinite(depth) & (depth > 0) & (depth < (self.max_depth or np.inf))

    def poses(self) -> np.ndarray:
        """(N, 4, 4) camera-to-world; raises where a pose is missing."""
        if any(f.camera_to_world is None for f in self.frames):
            raise UserError(f"sequence {self.folder} has frames without poses")
        return np.stack([f.camera_to_world for f in self.frames])


def read_json(path: Path):
    """A JSON file of a sequence folder; unreadable or malformed is a UserError naming it."""
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UserError(f"{path} is not valid JSON ({exc.__class__.__name__}); regenerate or re-import the "
                        f"sequence") from exc


def read_sequence(folder: str | Path) -> Sequence:
    """Read a sequence folder; missing or broken files give a UserError that names them."""
    folder = Path(folder)
    cams_path = folder / "cameras.json"
    if not folder.is_dir():
        raise UserError(f"sequence folder {folder} does not exist")
    if not cams_path.is_file():
        hint = " (its render did not finish: run the same command again to resume)" \
            if (folder / INCOMPLETE_MARKER).exists() else ""
        raise UserError(f"{folder} is not a sequence folder: cameras.json is missing{hint}")
    cams = read_json(cams_path)
    meta = read_json(folder / "meta.json") if (folder / "meta.json").is_file() else {}
    problems = cameras_problems(cams)
    if problems:
        raise UserError(f"{cams_path} is malformed: {problems[0]}; regenerate or re-import the sequence")
    intr = Intrinsics.from_matrix(cams["K"], cams["width"], cams["height"])
    frames = [FrameRecord.from_json(f) for f in cams["frames"]]
    return Sequence(folder, intr, frames, (cams.get("depth") or {}).get("max_depth"), meta)
