"""`scenegen render`: generate a world, fly it, render RGB + exact depth into a sequence folder."""

from __future__ import annotations

from render.config import ENGINES, SCENE_KINDS, RenderConfig
from scenegen.config import add_dataclass_arguments, resolve_config
from scenegen.trajectories import TRAJECTORY_KINDS

HELP = "render a sequence (RGB + exact depth) of a generated world"

_HELP_TEXTS = {
    "scene": "world kind", "trajectory": "flight pattern", "frames": "number of frames",
    "resolution": "image size WxH", "samples": "path-tracing samples per pixel", "seed": "one seed for world and flight",
    "engine": "renderer", "variant": "mitsuba variant (llvm_ad_rgb or scalar_rgb)",
    "max_depth": "metres; farther surfaces and sky are clipped to it and masked out",
    "out": "sequence folder (default: out/<scene>-<trajectory>-<seed>)",
    "export_mesh": "also write the world as scene.glb in the sequence folder",
    "overwrite": "start over in an --out that holds a sequence of other settings (its files are removed)",
    "hfov_deg": "horizontal field of view", "focal_mm": "focal length (with --sensor-mm)",
    "sensor_mm": "sensor width in mm", "denoise": "OpenImageDenoise", "max_bounces": "light bounces",
    "texture_size": "pixels per side of each procedural texture", "device": "auto, cpu or gpu",
    "exposure": "display exposure multiplier",
}


def add_arguments(parser) -> None:
    add_dataclass_arguments(parser, RenderConfig, _HELP_TEXTS, choices={
        "scene": list(SCENE_KINDS), "trajectory": list(TRAJECTORY_KINDS), "engine": list(ENGINES),
        "device": ["auto", "cpu", "gpu"]})


def run(args) -> int:
    from render.pipeline import render_sequence

    cfg = resolve_config(RenderConfig, args)
    render_sequence(cfg)
    return 0
