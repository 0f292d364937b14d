"""The camera of a render job: what the engine renders (a pinhole, or the canvas of a distorted lens) and how
its linear image becomes the stored frame (lens, exposure, white balance, sensor, display, JPEG).

Order, as in a camera: lens distortion and vignetting (optics), exposure and white-balance gains, shot and
read noise (sensor), the display transform (the camera's tone curve and colour saturation), JPEG. With every effect off the
frame is exactly postfx.display_transform(rgb, exposure), as before.
"""

from __future__ import annotations

import numpy as np

from render import camera_effects as fx
from render.camera_options import CameraOptions
from render.lens_distortion import DistortedCamera, LensDistortion
from render.metering import metered_exposure
from render.postfx import display_transform
from scenegen.camera import Intrinsics


class CameraModel:
    def __init__(self, options: CameraOptions, intr: Intrinsics, seed: int, spec=None):
        self.options, self.intr, self.seed = options, intr, seed
        self.lens = LensDistortion(*options.distortion) if options.distortion else None
        self.distorted = DistortedCamera(intr, self.lens, spec) if self.lens else None
        rays = self.distorted.rays if self.distorted else intr.pixel_rays()
        self.vignette = fx.vignetting_map(rays, options.vignetting)[..., None] if options.vignetting > 0 else None
        p = options.preset()
        self.full_scale_e, self.read_noise_e = fx.binned_sensor(p.sensor_pixels, intr.width, intr.height,
                                                                p.full_well_e, p.read_noise_e, options.iso)

    @property
    def engine_intrinsics(self) -> Intrinsics:
        """What the engine renders: the output camera, or the larger pinhole canvas of a distorted lens."""
        return self.distorted.canvas if self.distorted else self.intr

    def gains(self, timestamp: float) -> fx.FrameGains | None:
        o = self.options
        if o.auto_exposure <= 0 and o.auto_white_balance <= 0:
            return None
        return fx.frame_gains(self.seed, timestamp, o.auto_exposure, o.auto_white_balance)

    def frame_record(self, timestamp: float) -> dict:
        """Per-frame entries for cameras.json (the gains this frame was taken with), {} when none vary."""
        g = self.gains(timestamp)
        return g.to_json() if g else {}

    def through_lens(self, rgb_linear: np.ndarray, depth_planar: np.ndarray, pose: np.ndarray):
        """Engine image and depth -> (linear RGB, planar depth) of the output camera (distorted if asked)."""
        if self.distorted is None:
            return rgb_linear, depth_planar
        return self.distorted.resample(rgb_linear), self.distorted.depth(pose)

    def develop(self, rgb_linear: np.ndarray, index: int, timestamp: float, exposure: float) -> np.ndarray:
        """Linear RGB of the output camera -> the stored sRGB uint8 frame."""
        o = self.options
        rgb = rgb_linear
        if self.vignette is not None:
            rgb = rgb * self.vignette
        if o.metering_lightness > 0:     # through the lens, before the drift of the gains: what the meter sees
            exposure = metered_exposure(rgb, o.metering_lightness)
        g = self.gains(timestamp)
        if g is not None:
            rgb = rgb * np.float32(g.exposure) * np.asarray(g.white_balance, np.float32)
        if o.sensor_noise:
            rng = np.random.default_rng([self.seed, fx.NOISE_STREAM, index])
            rgb = fx.sensor_noise(rgb * np.float32(exposure), self.full_scale_e, self.read_noise_e, rng)
            out = display_transform(rgb, 1.0, o.saturation)
        else:
            out = display_transform(rgb, exposure, o.saturation)
        return fx.jpeg_roundtrip(out, o.jpeg_quality)

    def describe(self) -> dict:
        """The camera and its effects, for meta.json."""
        o, p = self.options, self.options.preset()
        return {
            "preset": o.camera, "hfov_deg": self.intr.hfov_deg,
            "diagonal_fov_deg": float(np.degrees(2 * np.arctan(np.hypot(self.intr.width, self.intr.height)
                                                               / (2 * self.intr.fx)))),
            "order": ["lens distortion", "vignetting"] + (["metering"] if o.metering_lightness else []) + [
                      "exposure and white-balance gains", "sensor noise",
                      "display transform"] + (["saturation"] if o.saturation != 1.0 else []) + ["jpeg"],
            "distortion": self.lens.to_json() if self.lens else None,
            "engine_canvas": self.engine_intrinsics.to_json() if self.distorted else None,
            "metering": ({"mean_lightness": o.metering_lightness, "replaces": "--exposure"}
                         if o.metering_lightness else None),
            "vignetting": {"corner_light_loss": o.vignetting, "law": "cos^4, scaled to the corner"} if o.vignetting else None,
            "auto_exposure": {"stops_std": o.auto_exposure, "white_balance_stops_std": o.auto_white_balance,
                              "drift_hz": list(fx.DRIFT_HZ), "per_frame": "cameras.json frames[].exposure_gain, "
                              "white_balance_gains"} if (o.auto_exposure or o.auto_white_balance) else None,
            "sensor_noise": {"iso": o.iso, "sensor_pixels": list(p.sensor_pixels), "full_well_e": p.full_well_e,
                             "read_noise_e": p.read_noise_e, "full_scale_e_per_output_pixel": self.full_scale_e,
                             "read_noise_e_per_output_pixel": self.read_noise_e} if o.sensor_noise else None,
            "saturation": o.saturation if o.saturation != 1.0 else None,
            "jpeg": {"quality": o.jpeg_quality, "stored_as": "PNG holding the decoded JPEG"} if o.jpeg_quality else None,
        }
