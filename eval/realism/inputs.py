"""The image sets to compare: sequence folders (cameras.json) or folders of photos (EXIF focal length).

Every image comes with its focal lengths in pixels (fx, fy), so that all of them can be brought to one
angular resolution (pixels per radian) before anything is compared.
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from render.images import list_images
from scenegen.errors import UserError
from train.exif import read_exif


@dataclass(frozen=True)
class ImageRef:
    """One image file of a set: where it is, which source (folder) it belongs to, its focal lengths in pixels."""

    path: Path
    source: str
    position: int          # index within its source, in frame order
    fx: float
    fy: float


def _sequence_images(folder: Path) -> list[ImageRef]:
    try:
        cams = json.loads((folder / "cameras.json").read_text())
        K, frames = cams["K"], cams["frames"]
        fx, fy = float(K[0][0]), float(K[1][1])
    except (OSError, json.JSONDecodeError, KeyError, TypeError, IndexError, ValueError) as exc:
        raise UserError(f"{folder / 'cameras.json'} is malformed ({exc}); regenerate the sequence") from exc
    refs = [ImageRef(folder / f["rgb"], str(folder), i, fx, fy) for i, f in enumerate(frames)]
    missing = [r.path for r in refs if not r.path.is_file()]
    if missing:
        raise UserError(f"sequence {folder} lists {len(missing)} frames that are missing (first: {missing[0]}); "
                        f"regenerate it")
    return refs


def _photo_images(folder: Path) -> list[ImageRef]:
    refs = []
    for i, path in enumerate(list_images(folder)):
        exif = read_exif(path)
        with Image.open(path) as im:
            width = im.width
        fx = exif.fx_at(width)
        if not fx:
            raise UserError(f"photo {path} has no focal length in its EXIF, so its angular resolution is unknown; "
                            f"import the folder with `scenegen import-real --focal-mm F --sensor-mm S` and pass "
                            f"the sequence folder instead")
        refs.append(ImageRef(path, str(folder), i, fx, fx))    # square pixels
    return refs


def image_set(folders: list[str | Path], side: str) -> list[ImageRef]:
    """All images of the given folders (each a sequence folder or a folder of photos), in folder order."""
    if not folders:
        raise UserError(f"give at least one {side} folder")
    refs: list[ImageRef] = []
    for raw in folders:
        folder = Path(raw)
        if not folder.is_dir():
            raise UserError(f"{side} folder {folder} does not exist")
        found = _sequence_images(folder) if (folder / "cameras.json").is_file() else _photo_images(folder)
        if not found:
            raise UserError(f"{side} folder {folder} holds no images (.jpg, .png, .tif) and no cameras.json")
        refs += found
    return refs


def _weather_of(folder: str | Path) -> dict:
    try:
        meta = json.loads((Path(folder) / "meta.json").read_text())
        return {"sky": meta["sky"]["kind"], **meta["weather"]}
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as exc:
        raise UserError(f"{Path(folder) / 'meta.json'} has no sky and weather ({exc}); is it a rendered "
                        f"sequence?") from exc


def under_clear_sky(folder: str | Path) -> bool:
    """True for a rendered sequence under a clear sky without rain (its meta.json's sky and weather)."""
    weather = _weather_of(folder)
    return weather["sky"] == "clear" and not weather["rain"]


def haze_distance_of(folder: str | Path) -> float:
    """A rendered sequence's haze distance in metres (meta.json's weather; 0 = no haze)."""
    return float(_weather_of(folder)["haze_distance_m"])


def sequence_folders(paths: list[str | Path]) -> list[Path]:
    """Sequence folders from paths that are each a sequence folder (cameras.json) or a folder of them."""
    out = []
    for p in map(Path, paths):
        if not p.is_dir():
            raise UserError(f"{p} is not a folder of sequences")
        out += [p] if (p / "cameras.json").is_file() else sorted(q for q in p.iterdir() if (q / "cameras.json").is_file())
    if not out:
        raise UserError(f"no sequence folder (with cameras.json) in {' '.join(map(str, paths))}")
    return out


def stratified_order(folders: list[Path], seed: int) -> list[Path]:
    """The pool shuffled within each kind (the name up to the world seed), then dealt kind by kind in turn, so that
    any run of consecutive folders holds every kind as evenly as possible."""
    kinds = defaultdict(list)
    for f in sorted(folders):
        kinds["-".join(f.name.split("-")[:2])].append(f)
    rng = np.random.default_rng(seed)
    queues = [list(rng.permutation(np.array(v, dtype=object))) for _, v in sorted(kinds.items())]
    order = []
    while any(queues):
        for q in queues:
            if q:
                order.append(q.pop())
    return order
