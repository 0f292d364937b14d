"""Exposure metering: the exposure at which a frame, through the display transform (postfx.display_transform's
filmic curve), has a chosen mean CIE L*. A camera in auto mode meters the light through its lens and picks the
exposure that puts the scene at its target brightness; with `metering_lightness` set, every frame is exposed
so (the same arithmetic after either engine), instead of at the fixed --exposure that leaves a sunny synthetic
world ~10 L* brighter than the survey photos it stands in for (plans/lewis_matched.match.json: 64.8 against 54.9).

The search is a bisection on log2(exposure): mean L* grows monotonically with exposure. Hand-written: it is a
dozen lines on one number, where scipy's root finders would need a bracket of their own anyway.
"""

from __future__ import annotations

import numpy as np

from render.postfx import REC709_LUMA, filmic_curve

METERING_STOPS = 8.0       # the exposure is searched within this many stops either side of 1
METERING_STEPS = 24        # bisection steps: 16 stops / 2^24, far below one L* level
METERING_WIDTH = 96        # the meter reads a copy this many pixels wide at most (every k-th pixel)


def lightness(y: np.ndarray) -> np.ndarray:
    """CIE L* (0-100) of relative luminance Y (1 = display white)."""
    eps = (6.0 / 29.0) ** 3
    y = np.clip(y, 0.0, 1.0)
    return 116.0 * np.where(y > eps, np.cbrt(y), y / (3.0 * (6.0 / 29.0) ** 2) + 4.0 / 29.0) - 16.0


def mean_display_lightness(rgb_linear: np.ndarray, exposure: float) -> float:
    """Mean L* of the frame displayed at this exposure (the filmic curve per channel, then Rec. 709 luminance:
    what cv2's Lab of the stored sRGB frame gives, short of the 8-bit rounding)."""
    return float(lightness(filmic_curve(np.asarray(rgb_linear, np.float64) * exposure) @ REC709_LUMA).mean())


def metered_exposure(rgb_linear: np.ndarray, target_lightness: float) -> float:
    """The exposure that gives the frame a mean display L* of target_lightness (the nearest end of the search
    range when no exposure within it does: a black frame, a white one)."""
    rgb = np.asarray(rgb_linear, np.float32)
    step = max(1, int(np.ceil(rgb.shape[1] / METERING_WIDTH)))
    sample = rgb[::step, ::step]
    low, high = -METERING_STOPS, METERING_STOPS
    for _ in range(METERING_STEPS):
        mid = 0.5 * (low + high)
        if mean_display_lightness(sample, 2.0 ** mid) < target_lightness:
            low = mid
        else:
            high = mid
    return float(2.0 ** (0.5 * (low + high)))
