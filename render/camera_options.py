"""The camera of `scenegen render`: presets (a pinhole of --hfov-deg, or the paper's DJI Phantom 3 Professional)
and the flags of the real-camera effects, each off by default; RenderConfig takes these fields as its own."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenegen.camera import Intrinsics
from scenegen.errors import UserError


@dataclass(frozen=True)
class CameraPreset:
    """A camera body: field of view (None: from --hfov-deg / --focal-mm), aspect ratio and its sensor."""

    name: str
    diagonal_fov_deg: float | None
    aspect: tuple[int, int] | None
    sensor_pixels: tuple[int, int]     # native sensor size: an output pixel bins (sensor / output) pixels
    full_well_e: float                 # electrons a sensor pixel holds at base ISO (100)
    read_noise_e: float                # electrons of read noise per sensor pixel


# The Phantom 3 Professional's camera (DJI's specification): Sony EXMOR 1/2.3-inch, 12.4 MP (4000 x 3000),
# 94 degree diagonal field of view (20 mm equivalent), 4:3 stills. Full well and read noise are typical of its
# 1.55 um pixels (not published by DJI); the plain pinhole camera is given the same sensor.
PRESETS = {
    "pinhole": CameraPreset("pinhole", None, None, (4000, 3000), 4600.0, 2.5),
    "phantom3": CameraPreset("phantom3", 94.0, (4, 3), (4000, 3000), 4600.0, 2.5),
}


def diagonal_fov_intrinsics(diagonal_fov_deg: float, width: int, height: int) -> Intrinsics:
    """Square pixels, centred principal point, the given field of view across the image diagonal."""
    f = (np.hypot(width, height) / 2.0) / np.tan(np.radians(diagonal_fov_deg) / 2.0)
    return Intrinsics(f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height)


@dataclass
class CameraOptions:
    """Fields of RenderConfig (so flags of `scenegen render` and keys of its TOML file)."""

    camera: str = "pinhole"             # preset: pinhole (of --hfov-deg or --focal-mm) or phantom3
    metering_lightness: float = 0.0     # > 0: every frame exposed to this mean CIE L* (render/metering.py)
    auto_exposure: float = 0.0          # frame-to-frame exposure variation, standard deviation in stops
    auto_white_balance: float = 0.0     # frame-to-frame white-balance variation, standard deviation in stops
    vignetting: float = 0.0             # share of light lost in the image corners (0.3: corners 30 % darker)
    sensor_noise: bool = False          # photon shot noise and read noise of the preset's sensor
    iso: float = 100.0                  # sensor gain with --sensor-noise (more gain, fewer electrons, more noise)
    distortion: list[float] | None = None  # Brown-Conrady k1 k2 p1 p2 (OpenCV's model, normalised coordinates)
    jpeg_quality: int = 0               # 1-100: every frame passes through JPEG at this quality (0 = off)
    saturation: float = 1.0             # the camera's colour saturation after its tone curve (1 = none)

    def preset(self) -> CameraPreset:
        return PRESETS[self.camera]

    def preset_intrinsics(self, width: int, height: int) -> Intrinsics | None:
        """The preset's intrinsics, or None for the pinhole (its field of view comes from other flags)."""
        p = self.preset()
        return None if p.diagonal_fov_deg is None else diagonal_fov_intrinsics(p.diagonal_fov_deg, width, height)

    def validate_camera(self, width: int, height: int, focal_given: bool) -> None:
        if self.camera not in PRESETS:
            raise UserError(f"unknown --camera {self.camera!r}; choose one of {', '.join(PRESETS)}")
        p = self.preset()
        if p.aspect is not None:
            aw, ah = p.aspect
            if abs(width * ah - height * aw) > max(aw, ah):
                raise UserError(f"--camera {self.camera} is a {aw}:{ah} camera; give a {aw}:{ah} --resolution such "
                                f"as {384}x{384 * ah // aw}, not {width}x{height}")
            if focal_given:
                raise UserError(f"--camera {self.camera} sets the field of view itself; drop --focal-mm and --sensor-mm")
        for flag, value, low, high in (("--auto-exposure", self.auto_exposure, 0.0, 3.0),
                                       ("--auto-white-balance", self.auto_white_balance, 0.0, 1.0),
                                       ("--vignetting", self.vignetting, 0.0, 0.95),
                                       ("--iso", self.iso, 25.0, 102400.0),
                                       ("--metering-lightness", self.metering_lightness, 0.0, 99.0),
                                       ("--saturation", self.saturation, 0.0, 3.0)):
            if not low <= value <= high:
                raise UserError(f"{flag} must be between {low:g} and {high:g}, got {value:g}")
        if not (self.jpeg_quality == 0 or 1 <= self.jpeg_quality <= 100):
            raise UserError(f"--jpeg-quality must be 0 (off) or 1-100, got {self.jpeg_quality}")
        if self.distortion is not None:
            d = self.distortion
            if len(d) != 4 or not all(np.isfinite(d)):
                raise UserError(f"--distortion takes four numbers k1 k2 p1 p2 (e.g. --distortion -0.1 0.02 0 0), "
                                f"got {' '.join(map(str, d))}")
