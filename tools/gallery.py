"""Render the README gallery with the project itself: the six scene x trajectory pairs, the worlds of an
older commit beside today's (RGB and colour-mapped depth), under a row of real drone photos and above
an oblique photo flight beside a real photo; written to docs/gallery/.

    .venv/bin/python tools/gallery.py                               # new frames; old ones from docs/gallery/old
    git worktree add /tmp/scenegen-old ad73ae3                        # once: the commit to compare with
    .venv/bin/python tools/gallery.py --old-tree /tmp/scenegen-old   # also (re)render the old frames there

The old frames are rendered by the old checkout's own code (its RenderConfig and render_sequence, run
with this virtual environment) and kept as docs/gallery/old/<scene>-<trajectory>-<seed>.png, so the
gallery can be redrawn without the old checkout.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from render.config import RenderConfig  # noqa: E402
from render.images import read_rgb, write_png  # noqa: E402
from render.pipeline import render_sequence  # noqa: E402
from render.sequence import read_sequence  # noqa: E402
from train.colormap import colorize_depth  # noqa: E402

SHOTS = [("rural", "orbit", 1), ("rural", "flyover", 2), ("rural", "forward", 3),
         ("urban", "orbit", 4), ("urban", "forward", 7), ("urban", "flyover", 5)]
# a photo flight as the real photos were taken, beside one of them (max depth 300 m: they see farther)
PHOTO_SHOT = ("rural", "orbit", 2, "oblique-photo", 300.0, "lewis/images/img_4236.jpg")
FRAMES = 4                      # each shot shows its last frame
REAL = ["lewis/images/img_4116.jpg", "lewis/images/img_4204.jpg", "caliterra/images/IMG_9380.jpg"]

# Run by the old checkout's interpreter: render one shot with that commit's code into a sequence folder.
_OLD_RENDER = """
import sys
from render.config import RenderConfig
from render.pipeline import render_sequence
scene, traj, seed, frames, resolution, out = sys.argv[1:7]
render_sequence(RenderConfig(scene=scene, trajectory=traj, seed=int(seed), frames=int(frames),
                             resolution=resolution, out=out), quiet=True)
"""


def render_old(tree: Path, scene: str, traj: str, seed: int, resolution: str, tmp: str) -> np.ndarray:
    """The last frame of a shot rendered by the checkout at ``tree`` (its own code, this interpreter)."""
    out = f"{tmp}/old-{scene}-{traj}"
    env = dict(os.environ, PYTHONPATH=str(tree.resolve()))
    subprocess.run([sys.executable, "-c", _OLD_RENDER, scene, traj, str(seed), str(FRAMES), resolution, out],
                   cwd=tree, env=env, check=True)
    seq = read_sequence(out)
    return seq.rgb(len(seq) - 1)


def render_new(scene: str, traj: str, seed: int, resolution: str, samples: int | None, tmp: str,
               preset: str = "default", max_depth: float = 100.0):
    """(RGB, colour-mapped depth, max depth) of the last frame of a shot rendered by this checkout."""
    cfg = RenderConfig(scene=scene, trajectory=traj, seed=seed, frames=FRAMES, resolution=resolution,
                       out=f"{tmp}/{scene}-{traj}-{preset}", flight_preset=preset, max_depth=max_depth)
    if samples:
        cfg.samples = samples
    seq = read_sequence(render_sequence(cfg, quiet=True))
    i = len(seq) - 1
    depth, valid = seq.depth(i), seq.mask(i)
    near = float(np.percentile(depth[valid], 1)) if valid.any() else 1.0
    coloured = colorize_depth(depth, near=near, far=seq.max_depth)
    coloured[~valid] = 0
    return seq.rgb(i), coloured, seq.max_depth


def real_photos(root: Path, width: int, height: int, names: list[str]) -> list[np.ndarray]:
    """Real photos (paths under root), centre-cropped to the frames' aspect ratio and resized to them."""
    import cv2

    out = []
    for rel in names:
        path = root / rel
        if not path.is_file():
            continue
        img = read_rgb(path)
        h, w = img.shape[:2]
        crop_h = min(h, int(round(w * height / width)))
        top = (h - crop_h) // 2
        out.append(cv2.resize(img[top:top + crop_h], (width, height), interpolation=cv2.INTER_AREA))
    return out


def draw_row(axes, left, left_title: str, rgb, rgb_title: str, depth, depth_title: str) -> None:
    """One gallery row: a reference (an old frame or a real photo; may be missing), today's frame, its depth."""
    for ax, image, title in zip(axes, (left, rgb, depth), (left_title, rgb_title, depth_title)):
        if image is not None:
            ax.imshow(image)
        ax.set_title(title, fontsize=8)
        ax.axis("off")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", default="384x224")
    parser.add_argument("--samples", type=int, default=None)
    parser.add_argument("--out", default="docs/gallery")
    parser.add_argument("--old-tree", default=None, help="checkout of the commit to compare with (renders its frames)")
    parser.add_argument("--real", default="../shared/data/real", help="folder of the real photo sets")
    args = parser.parse_args()
    out = Path(args.out)
    (out / "old").mkdir(parents=True, exist_ok=True)
    width, height = (int(v) for v in args.resolution.lower().split("x"))
    real = real_photos(Path(args.real), width, height, REAL)
    photo = real_photos(Path(args.real), width, height, [PHOTO_SHOT[5]])
    rows = len(SHOTS) + (1 if real else 0) + 1
    fig, axes = plt.subplots(rows, 3, figsize=(12, 2.5 * rows))
    with tempfile.TemporaryDirectory() as tmp:
        if real:
            for ax, img, name in zip(axes[0], real + [None] * 3, REAL):
                if img is not None:
                    ax.imshow(img)
                    ax.set_title(f"real: {name.split('/')[0]} {Path(name).stem}", fontsize=8)
                ax.axis("off")
        for row, (scene, traj, seed) in enumerate(SHOTS, start=1 if real else 0):
            old_png = out / "old" / f"{scene}-{traj}-{seed}.png"
            if args.old_tree:
                write_png(old_png, render_old(Path(args.old_tree), scene, traj, seed, args.resolution, tmp))
            rgb, depth, max_depth = render_new(scene, traj, seed, args.resolution, args.samples, tmp)
            draw_row(axes[row], read_rgb(old_png) if old_png.is_file() else None,
                     f"{scene} {traj}, seed {seed}: before (commit ad73ae3)", rgb, f"{scene} {traj}, seed {seed}: now",
                     depth, f"now: depth 0-{max_depth:g} m (near yellow, far blue; sky black)")
            print(f"[gallery] {scene} {traj} done", file=sys.stderr, flush=True)
        scene, traj, seed, preset, max_depth, name = PHOTO_SHOT
        rgb, depth, max_depth = render_new(scene, traj, seed, args.resolution, args.samples, tmp, preset, max_depth)
        draw_row(axes[rows - 1], photo[0] if photo else None, f"real: {name.split('/')[0]} {Path(name).stem}", rgb,
                 f"{scene} {traj}, seed {seed}, --flight-preset {preset}: now", depth, f"now: depth 0-{max_depth:g} m")
    fig.tight_layout()
    fig.savefig(out / "gallery.png", dpi=100)
    print(f"wrote {out / 'gallery.png'}")


if __name__ == "__main__":
    main()
