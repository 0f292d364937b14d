"""CIE Lab percentiles of image sets, each image shrunk to one width first: where the shadows, mid-tones and
highlights of synthetic frames sit against real photos', and how saturated each set is (chroma C* = |a*, b*|).
A quick look beside `scenegen realism`, which compares crops at a matched angular scale; this one compares whole
images, so it also shows what a set's frames hold as a whole (a site of bare earth has almost no chroma).

    .venv/bin/python bench/colour_percentiles.py ../shared/data/real/lewis/images ../shared/data/real/caliterra/images \\
        'data/pools/survey/sequences/rural-*/rgb'
"""

from __future__ import annotations

import argparse
import glob
import sys
from pathlib import Path

import cv2
import numpy as np

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.realism.statistics import lab_pixels  # noqa: E402
from render.images import IMAGE_SUFFIXES, list_images, read_rgb  # noqa: E402
from scenegen.errors import UserError, run_script  # noqa: E402

PERCENTILES = (5, 25, 50, 75, 95)


def images_of(pattern: str) -> list[Path]:
    """Image files in the folders a pattern names (a folder, or a glob of folders or files)."""
    found = []
    for p in map(Path, sorted(glob.glob(pattern))):
        found += list_images(p) if p.is_dir() else [p] if p.suffix.lower() in IMAGE_SUFFIXES else []
    return found


def lab_of(paths: list[Path], width: int) -> np.ndarray:
    """(N pixels, 3) L*, a*, b* of every image, each resized to `width` pixels across (area averaging)."""
    out = []
    for p in paths:
        rgb = read_rgb(p)
        h, w = rgb.shape[:2]
        small = cv2.resize(rgb, (width, max(1, round(h * width / w))), interpolation=cv2.INTER_AREA)
        out.append(lab_pixels(small).reshape(-1, 3))
    return np.concatenate(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sets", nargs="+", help="a folder of images, or a quoted glob of folders")
    ap.add_argument("--width", type=int, default=128, help="pixels across each image is shrunk to (default 128)")
    args = ap.parse_args()
    pct = "/".join(f"{q}th" for q in PERCENTILES)
    print(f"| set | images | L* {pct} | L* mean ± std | a* mean | b* mean | chroma mean |")
    print("|---|---|---|---|---|---|---|")
    for pattern in args.sets:
        paths = images_of(pattern)
        if not paths:
            raise UserError(f"{pattern} holds no images ({', '.join(IMAGE_SUFFIXES)})")
        lab = lab_of(paths, args.width)
        chroma = np.hypot(lab[:, 1], lab[:, 2])
        levels = " / ".join(f"{v:.1f}" for v in np.percentile(lab[:, 0], PERCENTILES))
        print(f"| {pattern} | {len(paths)} | {levels} | {lab[:, 0].mean():.1f} ± {lab[:, 0].std():.1f} "
              f"| {lab[:, 1].mean():.1f} | {lab[:, 2].mean():.1f} | {chroma.mean():.1f} |")
    return 0


if __name__ == "__main__":
    run_script(main)
