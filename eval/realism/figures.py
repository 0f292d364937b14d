"""The realism figures (matplotlib, Agg): one per statistic, synthetic against both real halves (the floor),
and the headline figures per seed. Each function draws from the realism document alone and writes one PNG."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from eval.realism.statistics import EDGES, LAB_EDGES  # noqa: E402

SIDES = (("synthetic", "synthetic", "C3", "-"), ("real_a", "real half A", "C0", "--"),
         ("real_b", "real half B (reference)", "C2", "-"))


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return path


def _centres(edges) -> np.ndarray:
    edges = np.asarray(edges)
    return 0.5 * (edges[:-1] + edges[1:])


def _title(stat: dict, what: str) -> str:
    return f"{what}\nJS distance synthetic-real {stat['distance']:.3f}, floor (real A-real B) {stat['floor']:.3f}"


def colour_figure(stat: dict, path: Path) -> Path:
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
    for ax, ch in zip(axes, "Lab"):
        for key, label, colour, style in SIDES:
            ax.plot(_centres(LAB_EDGES[ch]), stat[key][ch], style, color=colour, label=label)
        ax.set(xlabel=f"{ch}*", ylabel="share of pixels")
    axes[0].legend(fontsize=8)
    fig.suptitle(_title(stat, "colour distribution (CIE Lab)"), fontsize=10, y=1.08)
    return _save(fig, path)


def histogram_figure(stat: dict, name: str, what: str, xlabel: str, path: Path, log_y: bool = False) -> Path:
    fig, ax = plt.subplots(figsize=(6, 3.4))
    for key, label, colour, style in SIDES:
        ax.plot(_centres(EDGES[name]), np.asarray(stat[key]["hist"]) + (1e-6 if log_y else 0), style, color=colour,
                label=label)
    if log_y:
        ax.set_yscale("log")
    ax.set(xlabel=xlabel, ylabel="share", title=_title(stat, what))
    ax.legend(fontsize=8)
    return _save(fig, path)


def spectrum_figure(stat: dict, path: Path) -> Path:
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.4))
    for key, label, colour, style in SIDES:
        s = stat[key]
        axes[0].semilogx(s["freqs"], s["mean_log_power"], style, color=colour, label=label)
        axes[1].plot(_centres(EDGES["spectrum_slope"]), s["hist"], style, color=colour,
                     label=f"{label}: mean {s['mean']:.2f}")
    axes[0].xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    axes[0].set(xlabel="cycles / pixel", ylabel="mean log10 power", title="radially averaged power spectrum")
    axes[1].set(xlabel="slope of log power against log frequency (per crop)", ylabel="share of crops",
                title="spectrum slope")
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    fig.suptitle(_title(stat, "radial power spectrum slope"), fontsize=10, y=1.08)
    return _save(fig, path)


def headline_figure(doc: dict, path: Path) -> Path:
    """FWD and classifier accuracy per seed (dots) and mean +- spread (bars), each next to its floor."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for ax, key, title in ((axes[0], "fwd", "Frechet Wavelet Distance"),
                           (axes[1], "classifier_accuracy", "classifier two-sample accuracy")):
        floor_key = "fwd_floor" if key == "fwd" else "classifier_floor"
        for x, k, label, colour in ((0, key, "synthetic vs real", "C3"), (1, floor_key, "floor: real A vs B", "C0")):
            ax.bar(x, doc[k], yerr=doc[f"{k}_std"], color=colour, alpha=0.6, capsize=4)
            ax.plot([x] * len(doc[f"{k}_per_seed"]), doc[f"{k}_per_seed"], "k.")
        ax.set_xticks([0, 1], ["synthetic vs real", "floor: real A vs B"])
        ax.set_title(title)
    axes[1].axhline(0.5, color="grey", ls=":", lw=1)
    axes[1].set_ylim(0, 1)
    return _save(fig, path)


def write_figures(doc: dict, folder: Path, prefix: str = "") -> dict[str, str]:
    """Every figure of a realism document into folder; returns file name -> caption."""
    st = doc["statistics"]
    figs = {
        "headline.png": (headline_figure, (doc,), "FWD and classifier accuracy per seed (dots), mean and spread "
                         "(bars), next to the floor from two halves of the real set; 0.5 = indistinguishable"),
        "colour_lab.png": (colour_figure, (st["colour_lab"],), "colour distribution (CIE Lab) of synthetic and "
                           "real crops at matched scale"),
        "gradient.png": (histogram_figure, (st["gradient"], "gradient", "gradient magnitude",
                                            "|grad| of luminance per pixel", ), "gradient-magnitude histogram"),
        "spectrum_slope.png": (spectrum_figure, (st["spectrum_slope"],), "radial power spectrum and its slope"),
        "local_contrast.png": (histogram_figure, (st["local_contrast"], "local_contrast", "local contrast",
                                                  "standard deviation of L* in 7 x 7 px"), "local contrast"),
    }
    out = {}
    for name, (fn, args, caption) in figs.items():
        extra = {"log_y": True} if name == "gradient.png" else {}
        fn(*args, folder / f"{prefix}{name}", **extra)
        out[f"{prefix}{name}"] = caption
    return out


def crops_figure(synthetic: np.ndarray, real: np.ndarray, path: Path) -> Path:
    """Two rows of example crops (synthetic above, real below) as the classifier and FWD see them."""
    n = min(8, len(synthetic), len(real))
    fig, axes = plt.subplots(2, n, figsize=(1.3 * n, 2.9), squeeze=False)
    for r, (crops, label) in enumerate(((synthetic, "synthetic"), (real, "real"))):
        for c in range(n):
            axes[r][c].imshow(crops[c])
            axes[r][c].axis("off")
        axes[r][0].set_title(label, loc="left", fontsize=9)
    return _save(fig, path)
