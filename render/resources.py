"""What a render of a given size needs from the machine (memory), measured, so that an impossible request is
refused at once with the figure it would need instead of running out of memory hours later."""

from __future__ import annotations

import os

from scenegen.errors import UserError

# Blender's own limit on each side of a render (RenderSettings.resolution_x / _y hard maximum in bpy 5.0.1).
MAX_SIDE = 65536
# Peak resident memory of `scenegen render` (Cycles, 1 sample, rural, one frame) on the project's machine:
# 645 MB at 192x96, 847 MB at 768x448, 1,532 MB at 1536x896, 3,142 MB at 3072x1792: about 0.6 GB for the
# world and the engine plus 390-660 bytes a pixel (render buffers, EXR read-back, float64 post-processing).
# The lower figure is used, so that only a request that surely cannot fit is refused.
BASE_BYTES = 0.6e9
BYTES_PER_PIXEL = 390


def physical_memory() -> int | None:
    """Bytes of RAM of this machine (None where the platform does not say)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def render_memory(width: int, height: int) -> float:
    """Bytes one render process needs at least for width x height frames."""
    return BASE_BYTES + BYTES_PER_PIXEL * float(width) * float(height)


def check_render_size(width: int, height: int) -> None:
    """UserError for a resolution no engine here can render or this machine cannot hold, with the figure."""
    if width > MAX_SIDE or height > MAX_SIDE:
        raise UserError(f"--resolution {width}x{height} is larger than the {MAX_SIDE} pixels a side that Blender "
                        f"renders; choose a smaller resolution")
    need, have = render_memory(width, height), physical_memory()
    if have is not None and need > have:
        raise UserError(f"--resolution {width}x{height} needs about {need / 2 ** 30:,.0f} GiB of memory to render "
                        f"({BYTES_PER_PIXEL} bytes a pixel), and this machine has {have / 2 ** 30:.1f} GiB; "
                        f"choose a smaller resolution")
