"""RenderConfig: everything `scenegen render` needs, with flags, TOML tables and validation."""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import dataclass, field, fields

from render.camera_options import CameraOptions
from render.engine import RenderSettings
from render.resources import check_render_size
from scenegen.camera import Intrinsics
from scenegen.errors import UserError
from scenegen.textures import MIN_TEXTURE_SIZE
from scenegen.trajectories import TRAJECTORY_KINDS
from scenegen.trajectories.config import FlightConfig
from scenegen.trajectories.presets import apply_flight_preset
from scenegen.worlds.config import SETTINGS_ADDED_LATER as WORLD_SETTINGS_ADDED_LATER, WorldConfig

SCENE_KINDS = ("rural", "urban")
ENGINES = ("cycles", "mitsuba")
MIN_SIZE = 16

_DEFAULT = RenderSettings()
# (table, key, default) of [flight] and [world] settings added after sequences were rendered without them: left out of
# the fingerprint at their defaults, so those sequences still resume (a flight that never climbs over rooftops, one
# that flies level, a clear sky of the calibrated brightness, no canopy fill), and every [world] setting that a
# world's spec also leaves out at its default (scenegen.worlds.config: crowns lit cluster by cluster).
SETTINGS_ADDED_LATER = (("flight", "climb_to_clear", False), ("flight", "roll_deg", [0.0, 0.0]),
                        ("world", "clear_sky_strength", [1.0, 1.0]), ("world", "canopy_fill", False),
                        *(("world", key, default) for key, default in WORLD_SETTINGS_ADDED_LATER.items()))


def texture_size_for(width: int, height: int) -> int:
    """The side of the baked textures for frames of width x height (``texture_size = 0``, the default): the smallest
    power of two of at least two thirds of the frame's longer side, from 64 up to the engines' own default (256, which
    frames of 384 px and more keep). Smaller frames cannot show a larger texture's detail: measured at 192x96, 8 samples
    (bench/render.py --set texture_size=N, BENCHMARKS.md "Textures at the frame's scale"), 128 px textures render within
    0.5 dB of 256 px ones against the 512-sample reference on every scene and flight kind, while 64 px costs urban
    facades 1-2 dB; a world's bake and Blender scene take 0.6-1.0 s less."""
    side = max(width, height) * 2.0 / 3.0
    return int(min(_DEFAULT.texture_size, max(64, 2 ** math.ceil(math.log2(side)))))


@dataclass
class RenderConfig(CameraOptions):       # the camera preset and real-camera effects: render/camera_options.py
    scene: str = "rural"
    trajectory: str = "orbit"
    frames: int = 48
    resolution: str = "384x224"
    samples: int = _DEFAULT.samples
    seed: int = 0
    engine: str = "cycles"
    variant: str | None = None          # mitsuba variant (llvm_ad_rgb, scalar_rgb); None = best available
    max_depth: float = 100.0
    out: str | None = None
    export_mesh: bool = False
    overwrite: bool = False             # replace a sequence of other settings in --out instead of refusing
    hfov_deg: float = 70.0
    focal_mm: float | None = None       # with sensor_mm, overrides hfov_deg
    sensor_mm: float | None = None      # sensor width in mm
    denoise: bool = _DEFAULT.denoise
    max_bounces: int = _DEFAULT.max_bounces
    texture_size: int = 0              # pixels per side of each baked texture; 0: from the frame size
    device: str = _DEFAULT.device
    exposure: float = 1.0
    flight_preset: str = "default"      # flight envelope: scenegen/trajectories/presets.py
    world: WorldConfig = field(default_factory=WorldConfig)
    flight: FlightConfig = field(default_factory=FlightConfig)

    def __post_init__(self):
        self.flight = apply_flight_preset(self.flight, self.flight_preset)

    def size(self) -> tuple[int, int]:
        """(width, height) from the resolution string; UserError if it is not WxH or too small."""
        match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", str(self.resolution))
        if not match:
            raise UserError(f"--resolution must look like 384x224 (width x height), got {self.resolution!r}")
        w, h = int(match.group(1)), int(match.group(2))
        if w < MIN_SIZE or h < MIN_SIZE:
            raise UserError(f"--resolution {w}x{h} is too small; both sides must be at least {MIN_SIZE} pixels")
        return w, h

    def validate(self) -> None:
        """Every check that needs no rendering; raises UserError with the fix."""
        if self.scene not in SCENE_KINDS:
            raise UserError(f"unknown scene {self.scene!r}; choose one of {', '.join(SCENE_KINDS)}")
        if self.trajectory not in TRAJECTORY_KINDS:
            raise UserError(f"unknown trajectory {self.trajectory!r}; choose one of {', '.join(TRAJECTORY_KINDS)}")
        if self.engine not in ENGINES:
            raise UserError(f"unknown engine {self.engine!r}; choose one of {', '.join(ENGINES)}")
        if self.frames < 1:
            raise UserError(f"--frames must be a positive number of frames, got {self.frames}")
        if self.samples < 1:
            raise UserError(f"--samples must be at least 1, got {self.samples}")
        if not self.max_depth > 0:
            raise UserError(f"--max-depth must be a positive distance in metres, got {self.max_depth}")
        if (self.focal_mm is None) != (self.sensor_mm is None):
            raise UserError("--focal-mm and --sensor-mm go together; give both or neither")
        if self.focal_mm is not None and not (0 < self.focal_mm < 1e4 and 0 < self.sensor_mm < 1e4):
            raise UserError(f"--focal-mm {self.focal_mm} and --sensor-mm {self.sensor_mm} must both be positive "
                            f"lengths in millimetres (e.g. --focal-mm 4.5 --sensor-mm 6.17)")
        for flag, ok, rule in (("--seed", self.seed >= 0, "0 or more"), ("--exposure", 0 < self.exposure < 1e6,
                               "a positive multiplier"), ("--texture-size",
                               self.texture_size == 0 or self.texture_size >= MIN_TEXTURE_SIZE,
                               f"0 (from the frame size) or a side of at least {MIN_TEXTURE_SIZE} pixels"),
                               ("--max-bounces", self.max_bounces >= 0, "0 or more")):
            if not ok:
                raise UserError(f"{flag} must be {rule}, got {getattr(self, flag[2:].replace('-', '_'))}")
        if not 1.0 < self.hfov_deg < 170.0:
            raise UserError(f"--hfov-deg must be between 1 and 170 degrees, got {self.hfov_deg}")
        check_render_size(*self.size())
        self.validate_camera(*self.size(), focal_given=self.focal_mm is not None)

    def intrinsics(self) -> Intrinsics:
        w, h = self.size()
        if self.preset_intrinsics(w, h) is not None:
            return self.preset_intrinsics(w, h)
        if self.focal_mm is not None:
            return Intrinsics.from_focal_mm(self.focal_mm, self.sensor_mm, w, h)
        return Intrinsics.from_fov(self.hfov_deg, w, h)

    def settings(self) -> RenderSettings:
        return RenderSettings(samples=self.samples, max_bounces=self.max_bounces, denoise=self.denoise,
                              texture_size=self.texture_size or texture_size_for(*self.size()), device=self.device)

    def default_out(self) -> str:
        return f"out/{self.scene}-{self.trajectory}-{self.seed}"

    def fingerprint(self) -> str:
        """Hash of everything that changes the frames (not the output folder): decides whether to resume."""
        from scenegen.config import to_json

        d = to_json(self)
        d["texture_size"] = self.settings().texture_size      # the side rendered, as sequences before the default 0 recorded
        d.pop("out", None)
        d.pop("export_mesh", None)
        d.pop("overwrite", None)
        for f in fields(CameraOptions):      # effects left off keep the fingerprints of earlier renders
            if d.get(f.name) == f.default:
                d.pop(f.name)
        for table, key, default in SETTINGS_ADDED_LATER:      # likewise settings added later, at their defaults
            if d[table].get(key) == default:
                d[table].pop(key)
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]
