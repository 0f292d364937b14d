"""What a real camera adds to an image, as plain numpy on linear RGB (H, W, 3) float32, shared by both engines.

- auto exposure and auto white balance: per-frame gains that drift smoothly over time, as an auto-exposure
  camera's do while it flies (seeded; a frame's gains depend only on the seed and its timestamp, so a
  resumed render gets the same ones);
- vignetting: the cos^4 law of a lens, scaled so that the corner pixels lose exactly the set share of light;
- sensor noise: photon shot noise (Poisson in electrons) and Gaussian read noise, for an output pixel that
  bins the preset's sensor pixels (so a small frame of a 12 MP camera is as clean as the downscaled photo);
- JPEG: the display image encoded and decoded at a chosen quality.
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np
from PIL import Image

from render.postfx import REC709_LUMA

# Independent random streams per effect: [seed, stream, ...] seeds a numpy Generator.
EXPOSURE_STREAM, WHITE_BALANCE_STREAM, TINT_STREAM, NOISE_STREAM = 9101, 9102, 9103, 9104
# Auto-exposure drift: periods of 3-50 s (a camera re-metering as the view changes, not flicker).
DRIFT_HZ = (0.02, 0.3)
DRIFT_WAVES = 6
TINT_SHARE = 1.0 / 3.0       # green-magenta tint varies a third as much as the blue-amber temperature


def smooth_drift(seed: int, stream: int, times: np.ndarray) -> np.ndarray:
    """A smooth, zero-mean, unit-variance random signal at the given times (s), fixed by (seed, stream).

    A sum of DRIFT_WAVES cosines with random frequencies in DRIFT_HZ and random phases, scaled by sqrt(2 / n)
    (each cosine has variance 1/2). Hand-written: it is a few lines and needs no state between frames.
    """
    rng = np.random.default_rng([seed, stream])
    freqs = rng.uniform(*DRIFT_HZ, DRIFT_WAVES)
    phases = rng.uniform(0.0, 2.0 * np.pi, DRIFT_WAVES)
    t = np.asarray(times, dtype=np.float64)[..., None]
    return np.sqrt(2.0 / DRIFT_WAVES) * np.cos(2.0 * np.pi * freqs * t + phases).sum(axis=-1)


@dataclass(frozen=True)
class FrameGains:
    """The gains an auto-exposure camera chose for one frame: exposure (x) and white balance (R, G, B)."""

    exposure: float
    white_balance: tuple[float, float, float]

    def to_json(self) -> dict:
        return {"exposure_gain": self.exposure, "white_balance_gains": list(self.white_balance)}


def frame_gains(seed: int, timestamp: float, exposure_stops: float, white_balance_stops: float) -> FrameGains:
    """Exposure 2^(stops * drift); white balance along blue-amber (R up, B down) and green-magenta, luma kept."""
    exposure = float(2.0 ** (exposure_stops * smooth_drift(seed, EXPOSURE_STREAM, timestamp)))
    temperature = white_balance_stops * smooth_drift(seed, WHITE_BALANCE_STREAM, timestamp)
    tint = TINT_SHARE * white_balance_stops * smooth_drift(seed, TINT_STREAM, timestamp)
    gains = 2.0 ** np.array([temperature, tint, -temperature])
    gains /= float(REC709_LUMA @ gains)            # white balance moves colour, not brightness
    return FrameGains(exposure, tuple(float(g) for g in gains))


def vignetting_map(rays: np.ndarray, strength: float) -> np.ndarray:
    """(H, W) light share of each pixel: cos^4 of its ray's angle to the axis, scaled so that the pixel with the
    largest angle (a corner) gets exactly 1 - strength. rays: (H, W, 3) camera-frame directions with z = 1."""
    cos4 = (1.0 / np.sum(np.asarray(rays, np.float64) ** 2, axis=-1)) ** 2       # cos(theta) = 1 / |ray|
    falloff = (1.0 - cos4) / max(1.0 - cos4.min(), 1e-12)                      # 0 on the axis, 1 at the corner
    return (1.0 - strength * falloff).astype(np.float32)


def sensor_noise(rgb_linear: np.ndarray, full_scale_e: float, read_noise_e: float,
                 rng: np.random.Generator) -> np.ndarray:
    """Shot and read noise: linear 1.0 collects full_scale_e electrons; Poisson photons plus Gaussian read noise.

    (H, W, 3) -> (H, W, 3) float32, each pixel and channel independent (a demosaiced camera correlates its
    channels a little; that is left out).
    """
    electrons = rng.poisson(np.clip(np.asarray(rgb_linear, np.float64), 0.0, None) * full_scale_e)
    electrons = electrons + rng.normal(0.0, read_noise_e, electrons.shape)
    return (electrons / full_scale_e).astype(np.float32)


def binned_sensor(sensor_pixels: tuple[int, int], width: int, height: int, full_well_e: float, read_noise_e: float,
                  iso: float) -> tuple[float, float]:
    """(full-scale electrons, read noise electrons) of one output pixel that bins the sensor's pixels.

    Binning k pixels adds their signals (k times the full well) and their read noise in quadrature (sqrt(k));
    gain (ISO above 100) lowers the electrons that reach full scale in proportion.
    """
    k = (sensor_pixels[0] * sensor_pixels[1]) / float(width * height)
    return full_well_e * k * 100.0 / iso, read_noise_e * np.sqrt(k)


def jpeg_roundtrip(rgb: np.ndarray, quality: int) -> np.ndarray:
    """(H, W, 3) uint8 encoded as JPEG at quality (4:2:0 chroma, as cameras write) and decoded again."""
    if quality <= 0:
        return rgb
    buffer = io.BytesIO()
    Image.fromarray(np.asarray(rgb, np.uint8)).save(buffer, format="JPEG", quality=int(quality), subsampling=2)
    buffer.seek(0)
    with Image.open(buffer) as im:
        return np.asarray(im.convert("RGB"))
