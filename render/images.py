"""8-bit PNG I/O for RGB frames and masks, written atomically, and sRGB <-> linear conversion."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from scenegen.atomic import atomic_path
from scenegen.errors import UserError

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff")


def list_images(folder: str | Path) -> list[Path]:
    """The image files of a folder (by suffix, case-insensitive), sorted by name."""
    return sorted(p for p in Path(folder).iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Write (H, W, 3) or (H, W) uint8 as PNG."""
    image = np.asarray(image)
    if image.dtype != np.uint8:
        raise ValueError(f"PNG frames are uint8, got {image.dtype}")
    with atomic_path(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG")


def _read(path: str | Path, mode: str) -> np.ndarray:
    """An image file decoded whole into mode ("RGB", "L"); missing, truncated or foreign is a UserError."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"image {path} does not exist; re-render or re-import that frame")
    try:
        with Image.open(path) as im:
            return np.asarray(im.convert(mode))
    except (OSError, SyntaxError, ValueError, Image.DecompressionBombError) as exc:  # PIL's ways of saying "broken"
        raise UserError(f"image {path} cannot be read ({exc}); re-render or re-import that frame") from exc


def read_rgb(path: str | Path) -> np.ndarray:
    """Any image file as (H, W, 3) uint8."""
    return _read(path, "RGB")


def read_mask(path: str | Path) -> np.ndarray:
    """A mask PNG as (H, W) bool (True = valid surface)."""
    return _read(path, "L") > 127


def linear_to_srgb(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


def to_uint8(x: np.ndarray) -> np.ndarray:
    """[0, 1] floats -> uint8 with rounding."""
    return (np.clip(x, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
