"""Single-channel float32 EXR files for depth (OpenEXR), written atomically."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np

from scenegen.atomic import atomic_path
from scenegen.errors import UserError

DEPTH_CHANNEL = "Z"


def write_depth_exr(path: str | Path, depth: np.ndarray) -> None:
    """Write an (H, W) float32 array as channel 'Z' of a ZIP-compressed scanline EXR."""
    import OpenEXR

    depth = np.ascontiguousarray(depth, dtype=np.float32)
    if depth.ndim != 2:
        raise ValueError(f"depth must be (H, W), got {depth.shape}")
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic_path(path) as tmp, OpenEXR.File(header, {DEPTH_CHANNEL: depth}) as f:
        f.write(str(tmp))


def read_depth_exr(path: str | Path) -> np.ndarray:
    """Read the depth channel of an EXR as (H, W) float32; a corrupt file is a UserError."""
    import OpenEXR

    path = Path(path)
    if not path.is_file():
        raise UserError(f"depth file {path} does not exist")
    said = io.StringIO()  # the bindings print a warning (not raise) when a truncated file's pixels fail to load
    try:
        with contextlib.redirect_stdout(said), OpenEXR.File(str(path)) as f:
            channels = f.parts[0].channels
            if not channels:
                raise ValueError(said.getvalue().strip() or "no channels")
            if DEPTH_CHANNEL in channels:
                arr = channels[DEPTH_CHANNEL].pixels
            else:  # a file from another tool: take its first single channel
                name = sorted(channels)[0]
                arr = channels[name].pixels
                if arr.ndim == 3:
                    arr = arr[..., 0]
            return np.array(arr, dtype=np.float32)
    except UserError:
        raise
    except Exception as exc:  # OpenEXR raises plain exceptions for truncated or foreign files
        raise UserError(f"depth file {path} is not a readable EXR ({exc}); re-render or re-import that frame") from exc
