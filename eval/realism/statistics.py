"""Image statistics of crop sets, each as a histogram plus a distance between two sets.

- colour: CIE Lab (L*, a*, b*) of every pixel (OpenCV's conversion of sRGB, D65);
- gradient: magnitude of the luminance gradient per pixel (eval.image_stats.gradient_histogram);
- spectrum slope: slope of the radially averaged log power spectrum against log frequency, one per crop
  (natural images lie near -2); the mean spectra are kept for the figure;
- local contrast: standard deviation of L* in a 7 x 7 window around every pixel.

The distance between two sets is the Jensen-Shannon distance (base 2: 0 same, 1 disjoint) of their
histograms; for colour, the mean over the three channels, each channel's distance kept beside it (`channels`)
so that a gap in brightness (L*) can be told from one in hue and saturation (a*, b*).
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.spatial.distance import jensenshannon

from eval.image_stats import GRAD_BINS, gradient_histogram, radial_power_spectrum

LAB_EDGES = {"L": np.linspace(0.0, 100.0, 51), "a": np.linspace(-64.0, 64.0, 65), "b": np.linspace(-64.0, 64.0, 65)}
SLOPE_EDGES = np.linspace(-5.0, 0.0, 41)
CONTRAST_EDGES = np.linspace(0.0, 25.0, 51)
CONTRAST_WINDOW = 7


def lab_pixels(rgb: np.ndarray) -> np.ndarray:
    """(..., 3) uint8 sRGB (crops, an image) -> the same shape in float32 L* a* b*."""
    column = rgb.reshape(-1, 1, 3).astype(np.float32) / 255.0       # cv2 converts images: one pixel a row
    return cv2.cvtColor(column, cv2.COLOR_RGB2Lab).reshape(rgb.shape)


def _hist(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Share of values per bin; values outside the range are counted in the first or last bin."""
    h, _ = np.histogram(np.clip(values, edges[0], edges[-1] - 1e-9 * (edges[-1] - edges[0])), bins=edges)
    return h / max(h.sum(), 1)


def spectrum_slope(freqs: np.ndarray, log_power: np.ndarray) -> float:
    ok = np.isfinite(log_power)
    return float(np.polyfit(np.log10(freqs[ok]), log_power[ok], 1)[0])


def local_contrast(lightness: np.ndarray) -> np.ndarray:
    """(N, S, S) L* -> (N, S - w + 1, S - w + 1) standard deviation of L* in w x w windows (valid part only)."""
    k, out = CONTRAST_WINDOW, []
    for img in lightness:
        mean = cv2.boxFilter(img, cv2.CV_64F, (k, k), borderType=cv2.BORDER_REFLECT)
        sq = cv2.boxFilter(img.astype(np.float64) ** 2, cv2.CV_64F, (k, k), borderType=cv2.BORDER_REFLECT)
        std = np.sqrt(np.maximum(sq - mean ** 2, 0.0))
        out.append(std[k // 2:-(k // 2), k // 2:-(k // 2)])
    return np.stack(out)


def summarise(crops: np.ndarray) -> dict:
    """Histograms (and a few means) of one crop set (N, S, S, 3) uint8."""
    lab = lab_pixels(crops)
    spectra = [radial_power_spectrum(c) for c in crops]
    freqs = spectra[0][0]
    slopes = np.array([spectrum_slope(f, p) for f, p in spectra])
    contrast = local_contrast(lab[..., 0])
    return {
        "colour_lab": {"L": _hist(lab[..., 0], LAB_EDGES["L"]), "a": _hist(lab[..., 1], LAB_EDGES["a"]),
                       "b": _hist(lab[..., 2], LAB_EDGES["b"]),
                       "mean": lab.reshape(-1, 3).mean(0), "std": lab.reshape(-1, 3).std(0),
                       "chroma_mean": float(np.hypot(lab[..., 1], lab[..., 2]).mean())},
        "gradient": {"hist": np.mean([gradient_histogram(c) for c in crops], axis=0)},
        "spectrum_slope": {"hist": _hist(slopes, SLOPE_EDGES), "mean": float(slopes.mean()),
                           "std": float(slopes.std()), "freqs": freqs,
                           "mean_log_power": np.nanmean([p for _, p in spectra], axis=0)},
        "local_contrast": {"hist": _hist(contrast, CONTRAST_EDGES), "mean": float(contrast.mean())},
        "n_crops": len(crops),
    }


def _js(p: np.ndarray, q: np.ndarray) -> float:
    return float(jensenshannon(p, q, base=2))


def colour_channel_distances(a: dict, b: dict) -> dict:
    """Jensen-Shannon distance of two summaries' L*, a* and b* histograms, channel by channel."""
    return {c: _js(a["colour_lab"][c], b["colour_lab"][c]) for c in "Lab"}


def distance(a: dict, b: dict, statistic: str) -> float:
    """Jensen-Shannon distance of two summaries' histograms of one statistic."""
    if statistic == "colour_lab":
        return float(np.mean(list(colour_channel_distances(a, b).values())))
    return _js(a[statistic]["hist"], b[statistic]["hist"])


STATISTICS = ("colour_lab", "gradient", "spectrum_slope", "local_contrast")
EDGES = {"gradient": GRAD_BINS, "spectrum_slope": SLOPE_EDGES, "local_contrast": CONTRAST_EDGES}


def compare(synthetic: dict, real_a: dict, real_b: dict) -> dict:
    """Per statistic: distance synthetic vs real half B, the floor real half A vs B, and the three summaries;
    for colour also each channel's distance and floor."""
    out = {name: {"distance": distance(synthetic, real_b, name), "floor": distance(real_a, real_b, name),
                  "synthetic": synthetic[name], "real_a": real_a[name], "real_b": real_b[name]}
           for name in STATISTICS}
    gap, floor = colour_channel_distances(synthetic, real_b), colour_channel_distances(real_a, real_b)
    out["colour_lab"]["channels"] = {c: {"distance": gap[c], "floor": floor[c]} for c in "Lab"}
    return out
