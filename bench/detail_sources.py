"""Where the frames' fine detail comes from: the same flights of a plan rendered again with one source of detail
changed at a time, each measured by fine detail, luma and saturation by quarter of the frame, top (far land) to
bottom (near land) (eval/realism/views.py detail_by_band), and by how much of it is sky, beside real photos shrunk
to the plan's frame size. ``--plan`` may be given more than once: the same tasks of each plan, as-is.

Variants (``--variants``, any of):
  as-is            the plan's own frames
  textures:M       every baked texture averaged over M metres of its surface (a wrapped Gaussian of 0.3 M: what a
                   camera whose pixel covers M metres would see of it)
  flat-textures    every material its texture's mean colour: what is left is geometry and light
  clusters:CxS     every broadleaf, pine and bush crown with C times as many leaf clusters, each S times the size (the
                   species table edited for the run)

    .venv/bin/python bench/detail_sources.py --plan plans/lewis_survey_canopy.toml \\
        --tasks 0 3 6 9 30 33 36 39 60 63 66 69 --variants as-is textures:2 flat-textures clusters:3x0.6 \\
        --real ../shared/data/real/lewis/images
    .venv/bin/python bench/detail_sources.py --plan plans/lewis_survey_canopy.toml plans/lewis_survey_canopy_pitch.toml \\
        --tasks 30 33 36 39 42 45 48 51 60 63 66 69 --variants as-is --real ../shared/data/real/lewis/images
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.realism.views import detail_by_band  # noqa: E402
from scenegen.errors import UserError, run_script  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def averaged_baker(footprint_m: float):
    """bake_texture with each texture averaged over footprint_m metres of its surface."""
    from scipy.ndimage import gaussian_filter

    from scenegen.textures import bake_texture

    def bake(material, size):
        texture = bake_texture(material, size)
        sigma = 0.3 * footprint_m / material.tile_m * size
        return np.stack([gaussian_filter(texture[..., c], sigma, mode="wrap") for c in range(texture.shape[2])],
                        axis=-1).astype(np.float32)
    return bake


def flat_baker(material, size):
    """bake_texture's mean colour, everywhere."""
    from scenegen.textures import bake_texture

    texture = bake_texture(material, size)
    return np.broadcast_to(texture.reshape(-1, texture.shape[2]).mean(axis=0), texture.shape).astype(np.float32)


@contextlib.contextmanager
def crowns_scaled(count: float, size: float):
    """The species table with count x the leaf clusters of size x the radius, for the duration."""
    import scenegen.worlds.trees as trees

    saved = dict(trees.SPECIES)
    for name, species in saved.items():
        if species.form in ("broadleaf", "pine", "bush"):
            trees.SPECIES[name] = dataclasses.replace(species, clusters=max(1, round(species.clusters * count)),
                                                      cluster_size=species.cluster_size * size)
    try:
        yield
    finally:
        trees.SPECIES.clear()
        trees.SPECIES.update(saved)


def parse_variant(text: str):
    """'as-is' | 'textures:M' | 'flat-textures' | 'clusters:CxS' -> (baker or None, world context)."""
    kind, _, value = text.partition(":")
    try:
        if kind == "as-is" and not value:
            return None, contextlib.nullcontext
        if kind == "flat-textures" and not value:
            return flat_baker, contextlib.nullcontext
        if kind == "textures":
            return averaged_baker(float(value)), contextlib.nullcontext
        if kind == "clusters":
            count, size = (float(v) for v in value.split("x"))
            return None, lambda: crowns_scaled(count, size)
    except ValueError:
        pass
    raise UserError(f"variant {text!r} is not one of as-is, textures:M, flat-textures, clusters:CxS")


def render_frames(task, baker, world_context, every: int, folder: Path) -> list[np.ndarray]:
    """The task's frames (every ``every``-th), developed as the dataset would write them, in memory."""
    from render.config import RenderConfig
    from render.engine import create_engine
    from render.pipeline import finish_frame, prepare
    from scenegen.config import build_dataclass

    values = dict(task.render_values(), out=str(folder / task.name), overwrite=True)
    cfg = build_dataclass(RenderConfig, values, f"task {task.name}")
    with world_context():
        job = prepare(cfg, task.edit())
    options = {"bake_texture": baker} if baker is not None else {}
    engine = create_engine(cfg.engine, job.spec, job.camera.engine_intrinsics, cfg.settings(), **options)
    try:
        frames = []
        for i in range(0, len(job.trajectory), every):
            raw = engine.render(job.trajectory.poses[i])
            frames.append(finish_frame(raw.rgb_linear, raw.depth_planar, job, i)[0])
        return frames
    finally:
        engine.close()


def real_frames(folder: Path, width: int, height: int) -> list[np.ndarray]:
    from PIL import Image

    paths = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png"))
    if not paths:
        raise UserError(f"{folder} holds no .jpg or .png photos")
    return [np.asarray(Image.open(p).convert("RGB").resize((width, height), Image.BOX)) for p in paths]


def sky(images: list[np.ndarray]) -> tuple[float, float]:
    """(share of frames with sky anywhere along the top row's middle, share of pixels that are sky), sky being a
    pixel bluer than it is green and brighter than luma 150 (0-255): a clear or hazy sky, not a meadow or a
    roof. On the lewis photos it agrees with the horizon their SfM poses give (4.1 % against 4.8 % of pixels)."""
    stack = np.stack(images).astype(np.float32)
    mask = (stack[..., 2] > stack[..., 1]) & (stack @ np.float32([0.2126, 0.7152, 0.0722]) > 150.0)
    width = mask.shape[2]
    return float(mask[:, 0, width // 4: 3 * width // 4].any(axis=1).mean()), float(mask.mean())


def row(label: str, images: list[np.ndarray]) -> str:
    bands = detail_by_band(images)
    return f"| {label} ({len(images)} frames) | " + " | ".join(
        " / ".join(f"{v:.{1 if key == 'fine_detail' else 0}f}" for v in bands[key])
        for key in ("fine_detail", "luma", "saturation")) + " | {:.2f} / {:.3f} |".format(*sky(images))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", nargs="+", default=[str(ROOT / "plans" / "lewis_survey_canopy.toml")],
                        help="the first plan is rendered in every variant, any further plan as-is")
    parser.add_argument("--tasks", type=int, nargs="+", default=[0, 3, 6, 9, 30, 33, 36, 39, 60, 63, 66, 69])
    parser.add_argument("--variants", nargs="+", default=["as-is", "flat-textures"])
    parser.add_argument("--every", type=int, default=2, help="render every n-th frame of each flight")
    parser.add_argument("--real", type=Path, help="a folder of real photos to measure beside the variants")
    args = parser.parse_args()
    from scenegen.dataset.plan import load_plan
    from scenegen.dataset.tasks import plan_tasks

    variants = [(text, *parse_variant(text)) for text in args.variants]
    runs = [(plan_tasks(load_plan(args.plan[0])), variants)]
    runs += [(plan_tasks(load_plan(plan)), [(f"{Path(plan).name}, as-is", None, contextlib.nullcontext)])
             for plan in args.plan[1:]]
    for tasks, _ in runs:
        if any(not 0 <= i < len(tasks) for i in args.tasks):
            raise UserError(f"a plan has tasks 0 to {len(tasks) - 1}; --tasks asks for {max(args.tasks)}")
    start = time.perf_counter()
    frames: dict[str, list[np.ndarray]] = {}
    with tempfile.TemporaryDirectory(prefix="bench-detail-") as tmp:
        for tasks, plan_variants in runs:
            for index in args.tasks:
                for text, baker, world_context in plan_variants:
                    frames.setdefault(text, []).extend(
                        render_frames(tasks[index], baker, world_context, args.every, Path(tmp)))
    print(f"{len(args.tasks)} flights of {', '.join(args.plan)}, {time.perf_counter() - start:.0f} s; "
          f"load {'/'.join(f'{v:.1f}' for v in os.getloadavg())}")
    print("| frames (quarters, top to bottom) | fine detail | luma | max - min of the channels | "
          "sky: frames with it at the top / share of pixels |\n|---|---|---|---|---|")
    if args.real is not None:
        height, width = next(iter(frames.values()))[0].shape[:2]
        print(row(f"{args.real}, shrunk to {width}x{height}", real_frames(args.real, width, height)))
    for text, images in frames.items():
        print(row(text, images))
    return 0


if __name__ == "__main__":
    run_script(main)
