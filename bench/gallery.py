"""A gallery of real photos beside synthetic frames of the same kind, row by row (issue 17): each row a real photo
and, in the next columns, the first frame of one synthetic sequence per named set (today's worlds, parkland,
forest, ...), all shown at the real photos' aspect. Renders nothing itself: it takes the folders it is given.

    .venv/bin/python bench/gallery.py --real ../shared/data/real/lewis/images --rows 3 \\
        --set "today=data/gallery/rural-1 data/gallery/rural-2 data/gallery/rural-3" \\
        --set "parkland=data/gallery/park-1 data/gallery/park-2 data/gallery/park-3" --out reports/gallery.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")


def first_frame(folder: Path) -> Path:
    """The first RGB frame of a sequence folder (its rgb/), or the first image of a plain folder."""
    for where in (folder / "rgb", folder):
        frames = sorted(p for p in where.glob("*") if p.suffix.lower() in IMAGE_SUFFIXES) if where.is_dir() else []
        if frames:
            return frames[0]
    raise SystemExit(f"error: {folder} holds no image (neither rgb/*.png nor *.jpg)")


def parse_set(text: str) -> tuple[str, list[Path]]:
    name, sep, folders = text.partition("=")
    if not sep or not folders.split():
        raise SystemExit(f"error: --set {text!r} must read NAME=FOLDER [FOLDER ...]")
    return name, [Path(f) for f in folders.split()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real", required=True, help="a folder of real photos")
    parser.add_argument("--rows", type=int, default=3, help="how many rows (real photos, spread over the folder)")
    parser.add_argument("--set", action="append", required=True, dest="sets",
                        help="NAME=FOLDER [FOLDER ...]: one synthetic sequence per row")
    parser.add_argument("--width", type=int, default=384, help="pixels each picture is shown at")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    photos = sorted(p for p in Path(args.real).glob("*") if p.suffix.lower() in IMAGE_SUFFIXES)
    if len(photos) < args.rows:
        raise SystemExit(f"error: {args.real} holds {len(photos)} photos, fewer than --rows {args.rows}")
    sets = [parse_set(s) for s in args.sets]
    for name, folders in sets:
        if len(folders) < args.rows:
            raise SystemExit(f"error: --set {name} names {len(folders)} folders for {args.rows} rows")
    picks = [photos[int(i)] for i in np.linspace(0, len(photos) - 1, args.rows).round()]
    aspect = Image.open(picks[0]).height / Image.open(picks[0]).width
    size = (args.width, int(round(args.width * aspect)))
    columns = [("real: " + Path(args.real).parent.name, picks)] + [(n, [first_frame(f) for f in fs]) for n, fs in sets]
    fig, axes = plt.subplots(args.rows, len(columns), figsize=(3.2 * len(columns), 3.2 * aspect * args.rows),
                             squeeze=False)
    for c, (title, images) in enumerate(columns):
        for r in range(args.rows):
            ax = axes[r][c]
            ax.imshow(np.asarray(Image.open(images[r]).convert("RGB").resize(size, Image.LANCZOS)))
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(title, fontsize=10)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}: {args.rows} rows x {len(columns)} columns")


if __name__ == "__main__":
    main()
