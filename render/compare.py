"""`scenegen compare-engines`: the same world and frames through Cycles and Mitsuba, depth agreement + figure.

Writes ``<out>/agreement.json`` (per frame: depth agreement of the two engines, where they disagree,
RGB content similarity, seconds per frame; and a summary) and ``<out>/side_by_side.png`` (per frame:
Cycles RGB, Mitsuba RGB, where the depths disagree).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from render.config import SCENE_KINDS, RenderConfig
from render.depth_agreement import (AGREE, EDGE, ELSEWHERE, NOT_COMPARED, SKY, classify_pixels, frame_agreement,
                                    summarise)
from scenegen.atomic import atomic_path, atomic_write_json
from scenegen.config import add_dataclass_arguments, resolve_config, to_json
from scenegen.errors import UserError

HELP = "render the same frames with Cycles and Mitsuba and compare depth"
ENGINE_ORDER = ("cycles", "mitsuba")


@dataclass
class CompareConfig(RenderConfig):
    """RenderConfig with a short default sequence; engine and export_mesh do not apply."""

    frames: int = 8

    def default_out(self) -> str:
        return f"out/compare-{self.scene}-{self.trajectory}-{self.seed}"


_HELP_TEXTS = {
    "scene": "world kind", "trajectory": "flight pattern", "frames": "number of frames",
    "resolution": "image size WxH", "samples": "path-tracing samples per pixel (both engines)",
    "seed": "one seed for world and flight", "variant": "mitsuba variant (llvm_ad_rgb or scalar_rgb)",
    "max_depth": "metres; depth beyond it and sky are not compared",
    "out": "report folder (default: out/compare-<scene>-<trajectory>-<seed>)",
}


def add_arguments(parser) -> None:
    from scenegen.trajectories import TRAJECTORY_KINDS

    add_dataclass_arguments(parser, CompareConfig, _HELP_TEXTS, skip=("engine", "export_mesh", "overwrite"), choices={
        "scene": list(SCENE_KINDS), "trajectory": list(TRAJECTORY_KINDS), "device": ["auto", "cpu", "gpu"]})


def grey_thumbnail(rgb: np.ndarray, short_side: int = 10) -> np.ndarray:
    """(H, W, 3) image -> (h, w) float64 grey, block-averaged so the short side is about short_side pixels."""
    grey = np.asarray(rgb, dtype=np.float64)[..., :3].mean(axis=-1)
    f = max(1, min(grey.shape) // short_side)
    h, w = grey.shape[0] // f * f, grey.shape[1] // f * f
    return grey[:h, :w].reshape(h // f, f, w // f, f).mean(axis=(1, 3))


def content_similarity(rgb_a: np.ndarray, rgb_b: np.ndarray, short_side: int = 10) -> float:
    """Pearson correlation of coarse grey thumbnails of two images of one view: 1 = same layout of light and
    dark, insensitive to noise, exposure and overall colour; a shifted or mirrored view scores far lower."""
    a, b = grey_thumbnail(rgb_a, short_side), grey_thumbnail(rgb_b, short_side)
    a, b = a - a.mean(), b - b.mean()
    denom = np.sqrt((a * a).sum() * (b * b).sum())
    return float((a * b).sum() / denom) if denom > 0 else float("nan")


def render_frames(engine_name: str, spec, trajectory, settings, variant: str | None = None):
    """Every pose of trajectory through one engine -> (list of RawFrame, seconds per frame, engine version)."""
    from render.engine import create_engine

    options = {"variant": variant} if engine_name == "mitsuba" else {}
    engine = create_engine(engine_name, spec, trajectory.intrinsics, settings, **options)
    frames, seconds = [], []
    try:
        for i, pose in enumerate(trajectory.poses):
            start = time.perf_counter()
            frames.append(engine.render(pose))
            seconds.append(time.perf_counter() - start)
            print(f"[compare-engines] {engine_name}: frame {i + 1}/{len(trajectory)}  {seconds[-1]:.2f} s",
                  file=sys.stderr, flush=True)
        return frames, seconds, engine.version
    finally:
        engine.close()


def display_rgb(raw_frame, spec, intr, exposure: float) -> np.ndarray:
    """The frame as it would be stored: haze, rain look and display transform (render.postfx). (H, W, 3) uint8."""
    from render import postfx

    rgb = postfx.apply_haze(raw_frame.rgb_linear, raw_frame.depth_planar, intr, spec.weather)
    rgb = postfx.apply_rain_look(rgb, spec.weather)
    return postfx.display_transform(rgb, exposure)


CLASS_COLOURS = {NOT_COMPARED: (0.15, 0.15, 0.3), AGREE: (0.8, 0.8, 0.8), EDGE: (1.0, 0.75, 0.0),
                 SKY: (0.2, 0.5, 1.0), ELSEWHERE: (0.9, 0.0, 0.0)}


def write_figure(path: Path, images_a: list, images_b: list, classes: list, names=ENGINE_ORDER) -> None:
    """Side-by-side figure: one row per frame: engine A RGB, engine B RGB, disagreement classes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    rows = len(images_a)
    h, w = images_a[0].shape[:2]
    fig, axes = plt.subplots(rows, 3, figsize=(3 * 3.2, rows * 3.2 * h / w + 0.6), squeeze=False)
    lut = np.array([CLASS_COLOURS[k] for k in sorted(CLASS_COLOURS)])
    for r in range(rows):
        for c, (image, title) in enumerate(((images_a[r], names[0]), (images_b[r], names[1]),
                                            (lut[classes[r]], "depth agreement"))):
            axes[r, c].imshow(image, interpolation="nearest")
            axes[r, c].set_xticks([]), axes[r, c].set_yticks([])
            if r == 0:
                axes[r, c].set_title(title)
        axes[r, 0].set_ylabel(f"frame {r}")
    labels = {AGREE: "agree", EDGE: "edge", SKY: "sky in one", ELSEWHERE: "elsewhere",
              NOT_COMPARED: "sky or beyond max depth in both"}
    fig.legend(handles=[Patch(color=CLASS_COLOURS[k], label=v) for k, v in labels.items()],
               loc="lower center", ncol=5, fontsize=8)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)


def compare_engines(cfg: CompareConfig) -> Path:
    """Render cfg's frames with both engines; write agreement.json and side_by_side.png; returns the folder."""
    cfg.validate()
    from scenegen.trajectories import make_trajectory
    from scenegen.worlds import build_world

    out = Path(cfg.out or cfg.default_out())
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create the output folder {out} ({exc.strerror}); choose another --out") from exc
    spec = build_world(cfg.scene, cfg.seed, cfg.world)
    trajectory = make_trajectory(cfg.trajectory, spec, cfg.intrinsics(), cfg.frames, cfg.seed, cfg.flight)
    settings = cfg.settings()
    results = {name: render_frames(name, spec, trajectory, settings, cfg.variant) for name in ENGINE_ORDER}
    (frames_a, sec_a, version_a), (frames_b, sec_b, version_b) = (results[n] for n in ENGINE_ORDER)
    intr = trajectory.intrinsics
    per_frame, classes, rgb_a, rgb_b = [], [], [], []
    for i, (fa, fb) in enumerate(zip(frames_a, frames_b)):
        depth = frame_agreement(fa.depth_planar, fb.depth_planar, cfg.max_depth)
        classes.append(classify_pixels(fa.depth_planar, fb.depth_planar, cfg.max_depth)[0])
        rgb_a.append(display_rgb(fa, spec, intr, cfg.exposure))
        rgb_b.append(display_rgb(fb, spec, intr, cfg.exposure))
        per_frame.append({"index": i, "depth": depth,
                          "rgb_content_similarity": content_similarity(rgb_a[-1], rgb_b[-1]),
                          "seconds": {ENGINE_ORDER[0]: sec_a[i], ENGINE_ORDER[1]: sec_b[i]},
                          "camera_to_world": trajectory.poses[i].tolist()})
    summary = summarise([f["depth"] for f in per_frame])
    summary["rgb_content_similarity_min"] = min(f["rgb_content_similarity"] for f in per_frame)
    summary["median_seconds_per_frame"] = {ENGINE_ORDER[0]: float(np.median(sec_a)),
                                           ENGINE_ORDER[1]: float(np.median(sec_b))}
    report = {
        "engines": {ENGINE_ORDER[0]: version_a, ENGINE_ORDER[1]: version_b},
        "scene": cfg.scene, "trajectory": cfg.trajectory, "seed": cfg.seed, "scene_hash": spec.content_hash(),
        "intrinsics": intr.to_json(), "render_settings": to_json(settings),
        "depth_a": ENGINE_ORDER[0], "depth_b": ENGINE_ORDER[1],
        "summary": summary, "frames": per_frame, "config": to_json(cfg),
    }
    atomic_write_json(out / "agreement.json", report)
    shown = np.unique(np.linspace(0, len(per_frame) - 1, min(len(per_frame), 8)).round().astype(int))
    write_figure(out / "side_by_side.png", [rgb_a[i] for i in shown], [rgb_b[i] for i in shown],
                 [classes[i] for i in shown])
    print(f"[compare-engines] depth agreement {summary['agree_share']:.4%} of {summary['valid_both']} pixels "
          f"valid in both (worst frame {summary['worst_frame_agree_share']:.4%}); disagreements "
          f"{summary['disagree']}; report in {out}", file=sys.stderr)
    return out


def run(args) -> int:
    cfg = resolve_config(CompareConfig, args)
    compare_engines(cfg)
    return 0
