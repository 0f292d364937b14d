"""The run folder's records: metrics.jsonl (JSON lines), curves.png (matplotlib), progress lines with ETA."""

from __future__ import annotations

import json
from pathlib import Path

from scenegen.atomic import atomic_write_bytes
from scenegen.errors import UserError


def format_eta(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def progress_line(epoch: int, epochs: int, step: int, total_steps: int, loss: float, triplets_per_s: float,
                  eta_s: float) -> str:
    return (f"epoch {epoch}/{epochs}  it {step}/{total_steps}  loss {loss:.4f}  "
            f"{triplets_per_s:.1f} triplets/s  ETA {format_eta(eta_s)}")


class MetricsLog:
    """Append-only metrics.jsonl; on resume, lines after the checkpoint's step are dropped."""

    def __init__(self, path: Path):
        self.path = Path(path)

    def truncate_after(self, step: int) -> None:
        if not self.path.is_file():
            return
        kept = [json.dumps(r) for r in self.records() if r.get("step", 0) <= step]
        atomic_write_bytes(self.path, ("\n".join(kept) + "\n" if kept else "").encode())

    def append(self, record: dict) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a") as f:
            f.write(json.dumps(record) + "\n")

    def finished(self) -> bool:
        """Whether the run reached its end (a "done" record after the last training step)."""
        records = self.records()
        return bool(records) and records[-1].get("kind") == "done"

    def records(self) -> list[dict]:
        """The records; a torn last line (a write cut short by a full disk) is dropped, a corrupt one elsewhere
        is a UserError."""
        if not self.path.is_file():
            return []
        lines = [line for line in self.path.read_text(errors="replace").splitlines() if line.strip()]
        out = []
        for k, line in enumerate(lines):
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                if k == len(lines) - 1:
                    break
                raise UserError(f"{self.path} line {k + 1} is corrupt; restore the file or start a new --out") from None
        return out


def plot_curves(records: list[dict], path: Path) -> None:
    """Training loss (and its photometric part) and the validation figure over steps, as a PNG."""
    import io

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    train = [r for r in records if r.get("kind") == "train"]
    val = [r for r in records if r.get("kind") == "val"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    if train:
        axes[0].plot([r["step"] for r in train], [r["loss"] for r in train], lw=0.8, label="loss")
        axes[0].plot([r["step"] for r in train], [r["photometric"] for r in train], lw=0.8, label="photometric")
        axes[0].legend()
    axes[0].set_xlabel("step")
    axes[0].set_title("training")
    if val:
        axes[1].plot([r["step"] for r in val], [r["value"] for r in val], "o-")
        axes[1].set_title(f"validation: {val[-1]['metric']}")
    axes[1].set_xlabel("step")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())
