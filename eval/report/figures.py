"""The report's figures as PNG files (matplotlib, Agg backend); each function writes one and returns its path."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from eval.image_stats import GRAD_BINS  # noqa: E402

HEADLINE = "delta_1.25"


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return path


def depth_colours(depth: np.ndarray, valid: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """(H, W) depth -> (H, W, 3) float: near yellow, red, far blue (the paper's look); invalid black."""
    t = np.clip((np.log(np.maximum(depth, 1e-6)) - np.log(lo)) / max(np.log(hi) - np.log(lo), 1e-6), 0, 1)
    rgb = plt.get_cmap("plasma_r")(t)[..., :3]
    return np.where(valid[..., None], rgb, 0.0)


def samples_figure(arrays: dict, path: Path) -> Path:
    names = list(arrays)
    fig, axes = plt.subplots(len(names), 3, figsize=(9, 2.2 * len(names)), squeeze=False)
    for r, name in enumerate(names):
        for c in range(3):
            ax = axes[r][c]
            ax.axis("off")
            if c < len(arrays[name]["samples"]):
                ax.imshow(arrays[name]["samples"][c])
        axes[r][0].set_title(name, loc="left", fontsize=9)
    return _save(fig, path)


def image_stats_figure(arrays: dict, path: Path) -> Path:
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
    for name, a in arrays.items():
        s = a["stats"]
        line, = axes[0].plot(np.linspace(0, 255, s["colour"].shape[1]), s["colour"].mean(0), label=name)
        for c, style in zip(range(3), (":", "--", "-.")):
            axes[0].plot(np.linspace(0, 255, s["colour"].shape[1]), s["colour"][c], style, color=line.get_color(),
                         alpha=0.4)
        centres = 0.5 * (GRAD_BINS[:-1] + GRAD_BINS[1:])
        axes[1].semilogy(centres, s["gradient"] + 1e-6, color=line.get_color(), label=name)
        axes[2].semilogx(s["spectrum_freq"], s["spectrum"], color=line.get_color(), label=name)
    axes[0].set(title="colour histograms (solid: mean of R, G, B)", xlabel="value", ylabel="share")
    axes[1].set(title="gradient magnitude", xlabel="|grad| of luminance per pixel", ylabel="share of pixels")
    axes[2].set(title="radial power spectrum", xlabel="cycles / pixel", ylabel="log10 power")
    axes[2].legend(fontsize=8)
    return _save(fig, path)


def depth_distribution_figure(arrays: dict, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for name, a in arrays.items():
        d = a["depth"]
        if d.size:
            ax.hist(d, bins=np.geomspace(max(d.min(), 0.5), d.max() + 1e-3, 40), density=True, histtype="step", label=name)
    ax.set_xscale("log")
    ax.set(title="ground-truth depth (valid pixels)", xlabel="depth (m)", ylabel="density")
    ax.legend(fontsize=8)
    return _save(fig, path)


def matrix_figure(matrix: dict, tests: list[str], path: Path) -> Path:
    rows = list(matrix)
    values = np.array([[(matrix[r].get(t) or {}).get(HEADLINE, np.nan) or np.nan for t in tests] for r in rows], float)
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(tests), 0.9 + 0.5 * len(rows)))
    im = ax.imshow(values, vmin=0, vmax=1, cmap="viridis")
    ax.set_xticks(range(len(tests)), tests)
    ax.set_yticks(range(len(rows)), rows)
    for i in range(len(rows)):
        for j in range(len(tests)):
            ax.text(j, i, f"{values[i, j]:.3f}", ha="center", va="center", color="w" if values[i, j] < 0.6 else "k")
    ax.set(title=f"{HEADLINE} (median-scaled): train set x test set", xlabel="test set", ylabel="trained on")
    fig.colorbar(im, ax=ax)
    return _save(fig, path)


def generalisation_figure(g: dict, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for mode, style in (("b_only", "-"), ("combined", "--")):
        if mode in g:
            ax.plot(g["epochs"], g[mode]["a"], "o" + style, color="C0", label=f"A ({g['a']}), fine-tuned on {mode}")
            ax.plot(g["epochs"], g[mode]["b"], "s" + style, color="C1", label=f"B ({g['b']}), fine-tuned on {mode}")
    ax.set(title=f"generalisation of {g['model']}: {HEADLINE} per fine-tuning epoch", xlabel="fine-tuning epoch",
           ylabel=HEADLINE)
    ax.legend(fontsize=7)
    return _save(fig, path)


def bar_figure(labels: list[str], values: list[float], title: str, ylabel: str, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(1.5 + 1.1 * len(labels), 3.2))
    ax.bar(range(len(labels)), values, color=[f"C{i}" for i in range(len(labels))])
    ax.set_xticks(range(len(labels)), labels, rotation=20, ha="right")
    ax.set(title=title, ylabel=ylabel)
    return _save(fig, path)


def qualitative_figure(items: list[dict], name: str, path: Path) -> Path:
    fig, axes = plt.subplots(len(items), 4, figsize=(12, 2.6 * len(items)), squeeze=False)
    for r, it in enumerate(items):
        gt, valid, pred = it["gt"], it["valid"], it["pred"]
        h, w = gt.shape
        if pred.shape != gt.shape:
            import cv2

            pred = cv2.resize(pred, (w, h), interpolation=cv2.INTER_LINEAR)
        lo, hi = (np.percentile(gt[valid], [2, 98]) if valid.any() else (1.0, 100.0))
        sparse = valid.mean() < 0.05
        show_valid = valid
        if sparse:   # sparse SfM points: draw them 3 px wide so they can be seen
            from scipy.ndimage import grey_dilation, maximum_filter

            show_valid = maximum_filter(valid, size=3)
            gt = np.where(show_valid, grey_dilation(np.where(valid, gt, 0), size=3), 0)
        err = np.where(valid, np.abs(pred - it["gt"]) / np.maximum(it["gt"], 1e-6), np.nan)
        if sparse:
            from scipy.ndimage import maximum_filter

            err = np.where(show_valid, maximum_filter(np.nan_to_num(err, nan=0.0), size=3), np.nan)
        panels = [(it["rgb"], "input"), (depth_colours(pred, it.get("seen", np.ones_like(valid)), lo, hi), "prediction (median-scaled)"),
                  (depth_colours(gt, show_valid, lo, hi), "ground truth" + (" (sparse SfM)" if sparse else "")),
                  (None, "abs. relative error")]
        for c, (img, title) in enumerate(panels):
            ax = axes[r][c]
            ax.axis("off")
            if img is None:
                im = ax.imshow(err, vmin=0, vmax=0.5, cmap="magma")
                fig.colorbar(im, ax=ax, fraction=0.04)
            else:
                ax.imshow(img)
            ax.set_title(f"{title}" if c else f"{name} frame {it['frame']} ({it['tag']}, {HEADLINE} "
                                               f"{it[HEADLINE]:.3f})", fontsize=8)
    return _save(fig, path)
