"""The match figure: the target's and the plan's envelopes (depth, height above ground, pitch) as 5th-50th-95th
percentile bars side by side, one panel each (matplotlib)."""

from __future__ import annotations

from pathlib import Path

PANELS = (("depth_m", "depth (m)", True), ("height_m", "height above ground (m)", False),
          ("pitch_deg", "pitch below horizon (deg)", False))


def match_figure(doc: dict, path: str | Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(PANELS), figsize=(11, 3.2))
    for ax, (key, label, log) in zip(axes, PANELS):
        for row, (side, colour) in enumerate((("target", "tab:green"), ("synthetic", "tab:blue"))):
            p = doc.get(side, {}).get(key)
            if not p:
                ax.text(0.5, 1 - row, "not measured", ha="center", va="center", transform=ax.get_yaxis_transform())
                continue
            ax.plot([p[0], p[2]], [1 - row, 1 - row], color=colour, lw=6, alpha=0.5, solid_capstyle="butt")
            ax.plot([p[1]], [1 - row], "o", color=colour, ms=8)
        ax.set(yticks=[0, 1], yticklabels=["plan", "target"], ylim=(-0.6, 1.6), xlabel=label)
        if log:
            ax.set_xscale("log")
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle("5th - 50th - 95th percentile: the target photos against the plan's own flights (ray cast)", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
