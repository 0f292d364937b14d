"""`scenegen render`: generate a world, fly it, render RGB + exact depth into a sequence folder."""

from __future__ import annotations

from render.camera_options import PRESETS
from render.config import ENGINES, SCENE_KINDS, RenderConfig
from scenegen.config import add_dataclass_arguments, resolve_config
from scenegen.trajectories import TRAJECTORY_KINDS
from scenegen.trajectories.presets import FLIGHT_PRESETS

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
    "texture_size": "pixels per side of each procedural texture (0: from the frame size, at most 256)",
    "device": "auto, cpu or gpu",
    "exposure": "display exposure multiplier",
    "camera": "camera preset: pinhole (of --hfov-deg or --focal-mm) or phantom3 (DJI Phantom 3 Pro: 94 deg diagonal, 4:3)",
    "metering_lightness": "meter every frame to this mean CIE L* (0-99; the lewis photos: 55, caliterra: 32) instead "
                          "of the fixed --exposure (0 = off)",
    "auto_exposure": "per-frame exposure drift, standard deviation in stops (0 = off)",
    "auto_white_balance": "per-frame white-balance drift, standard deviation in stops (0 = off)",
    "vignetting": "share of light lost in the image corners, cos^4 law (0 = off)",
    "sensor_noise": "photon shot noise and read noise of the preset's 12 MP sensor, binned to the frame size",
    "iso": "sensor gain for --sensor-noise", "distortion": "lens distortion k1 k2 p1 p2 (OpenCV); depth stays exact",
    "jpeg_quality": "pass every frame through JPEG at this quality, stored as the decoded PNG (0 = off)",
    "saturation": "the camera's colour saturation after its tone curve: chroma around each pixel's luma times this "
                  "(1 = none; consumer drone cameras develop more vivid colour than a neutral curve)",
    "flight_preset": "flight envelope: default (20-70 m), oblique-photo (50-90 m, 22-45 deg) or nadir-photo "
                     "(60-110 m, straight down); the photo presets see beyond 100 m: raise --max-depth",
}


def add_arguments(parser) -> None:
    add_dataclass_arguments(parser, RenderConfig, _HELP_TEXTS, choices={
        "scene": list(SCENE_KINDS), "trajectory": list(TRAJECTORY_KINDS), "engine": list(ENGINES),
        "device": ["auto", "cpu", "gpu"], "camera": list(PRESETS), "flight_preset": list(FLIGHT_PRESETS)})


def run(args) -> int:
    from render.pipeline import render_sequence

    cfg = resolve_config(RenderConfig, args)
    render_sequence(cfg)
    return 0
