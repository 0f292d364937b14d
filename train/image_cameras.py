"""The camera of each image in a folder, for inference on images that are not read through a sequence: the
sequence's cameras.json when the folder is a sequence's rgb/, else the photo's EXIF focal length, else unknown
(None: the caller assumes the model's field of view and says so); and its pose, for a model that takes the
camera's attitude: the sequence's, else the gimbal attitude in the photo's XMP (train/gimbal.py), else None."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

from scenegen.camera import Intrinsics
from train.exif import PhotoExif, read_exif
from train.gimbal import gimbal_pose


class FolderCameras:
    """``cameras(path) -> (Intrinsics | None, source)`` for the images of one folder; ``fx_px`` (focal length in
    pixels at each image's own width) or ``hfov_deg`` given by the user win over what the files say."""

    def __init__(self, folder: str | Path, fx_px: float = 0.0, hfov_deg: float = 0.0):
        self.folder = Path(folder)
        self.fx_px, self.hfov_deg = fx_px, hfov_deg
        self.sequence_K, self.sequence_poses = None, {}
        self._exif: dict[Path, PhotoExif] = {}    # pose() and __call__() both read it: once a file
        cameras = self.folder.parent / "cameras.json"
        if self.folder.name == "rgb" and cameras.is_file():
            try:
                doc = json.loads(cameras.read_text())
                self.sequence_K = Intrinsics.from_matrix(doc["K"], doc["width"], doc["height"])
                self.sequence_poses = {Path(f["rgb"]).name: np.asarray(f["camera_to_world"], np.float64)
                                       for f in doc.get("frames", []) if f.get("camera_to_world") is not None}
            except (OSError, ValueError, KeyError, TypeError, IndexError):
                self.sequence_K, self.sequence_poses = None, {}

    def exif(self, path: str | Path) -> PhotoExif:
        path = Path(path)
        if path not in self._exif:
            self._exif[path] = read_exif(path)
        return self._exif[path]

    def pose(self, path: str | Path) -> tuple[np.ndarray | None, str]:
        """(4, 4) camera-to-world pose of the image (the sequence's, else its gimbal attitude at the origin) and
        where it came from; (None, "none") when neither knows it."""
        name = Path(path).name
        if name in self.sequence_poses:
            return self.sequence_poses[name], "cameras.json"
        angles = self.exif(path).gimbal
        return (None, "none") if angles is None else (gimbal_pose(angles), "the gimbal angles in its XMP")

    def __call__(self, path: str | Path) -> tuple[Intrinsics | None, str]:
        with Image.open(path) as im:
            width, height = im.size
        centred = lambda f: Intrinsics(f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height)  # noqa: E731
        if self.fx_px:
            return centred(self.fx_px), "--focal-px"
        if self.hfov_deg:
            return Intrinsics.from_fov(self.hfov_deg, width, height), "--hfov-deg"
        if self.sequence_K is not None:
            return self.sequence_K.scaled(width, height), "cameras.json"
        fx = self.exif(path).fx_at(width)
        if fx:
            return centred(fx), "EXIF"
        return None, "unknown"
