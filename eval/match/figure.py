"""The match figure: the target's and the plan's envelopes (depth, height above ground, pitch) as 5th-50th-95th
percentile bars side by side, one panel each (matplotlib); for a --mixture plan, each target beside its own worlds
below the pooled pair."""

from __future__ import annotations

from pathlib import Path

PANELS = (("depth_m", "depth (m)", True), ("height_m", "height above ground (m)", False),
          ("pitch_deg", "pitch below horizon (deg)", False))
ROWS = (("target", "target", "tab:green"), ("synthetic", "plan", "tab:blue"))


def figure_rows(doc: dict, key: str) -> list[tuple[dict, str, str, str]]:
    """(block, label, colour, key) per bar of one panel, top to bottom."""
    pairs = [(doc, "")] + [(pair, f"{label}: ") for label, pair in doc.get("targets", {}).items()]
    rows = []
    for pair, prefix in pairs:
        rows += [(pair.get(side, {}), prefix + name, colour, key) for side, name, colour in ROWS]
        if key == "depth_m" and pair.get("synthetic", {}).get("depth_at_target_gt_m"):
            rows.append((pair["synthetic"], prefix + "plan at the\ntarget's GT pixels", "tab:purple",
                         "depth_at_target_gt_m"))
    return rows


def match_figure(doc: dict, path: str | Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    fig, axes = plt.subplots(1, len(PANELS), figsize=(11, 3.4 + 2.0 * len(doc.get("targets", {}))))
    for ax, (key, label, log) in zip(axes, PANELS):
        rows = figure_rows(doc, key)
        for row, (block, _, colour, k) in enumerate(rows):
            y = len(rows) - 1 - row
            p = block.get(k)
            if not p:
                ax.text(0.5, y, "not measured", ha="center", va="center", transform=ax.get_yaxis_transform())
                continue
            ax.plot([p[0], p[2]], [y, y], color=colour, lw=6, alpha=0.5, solid_capstyle="butt")
            ax.plot([p[1]], [y], "o", color=colour, ms=8)
        ax.set(yticks=list(range(len(rows))), yticklabels=[r[1] for r in rows][::-1], ylim=(-0.6, len(rows) - 0.4),
               xlabel=label)
        if log:
            ax.set_xscale("log")
            ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle("5th - 50th - 95th percentile: the target photos against the plan's own flights (ray cast)",
                 fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
