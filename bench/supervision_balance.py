"""How the depth loss and the photometric term pull on the network: the norm of each term's gradient on the
depth decoder, at the start and along a short supervised run, to choose --depth-weight (BENCHMARKS.md).

    .venv/bin/python bench/supervision_balance.py --data SEQ... [--steps 200] [--every 50] [--supervision depth]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

# bench/train.py is named like the package: keep `import train` from finding it.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import torch  # noqa: E402

from train.config import TrainConfig  # noqa: E402
from train.objective import ObjectiveSettings, training_loss  # noqa: E402
from train.trainer import build_data, build_model  # noqa: E402


def gradient_norm(term: torch.Tensor, params: list[torch.Tensor]) -> float:
    grads = torch.autograd.grad(term, params, retain_graph=True, allow_unused=True)
    return float(torch.sqrt(sum((g ** 2).sum() for g in grads if g is not None)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", nargs="+", required=True)
    parser.add_argument("--supervision", default="depth", choices=["depth", "depth+pose"])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--every", type=int, default=50)
    parser.add_argument("--resolution", default="192x96")
    parser.add_argument("--batch-size", type=int, default=4)
    args = parser.parse_args()
    cfg = TrainConfig(data=args.data, resolution=args.resolution, batch_size=args.batch_size,
                      supervision=args.supervision, val_fraction=0.0)
    torch.manual_seed(0)
    data, _, _ = build_data(cfg)
    model = build_model(cfg).train()
    settings = ObjectiveSettings(supervision=cfg.supervision, depth_weight=1.0)
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    decoder = [p for p in model.depth_decoder.parameters()]
    items = data.epoch_items(0)
    rows = []
    for step in range(args.steps + 1):
        start = (step * cfg.batch_size) % max(len(items) - cfg.batch_size, 1)
        batch = data.batch(0, range(start, start + cfg.batch_size), items)
        losses = training_loss(model, batch, settings, "cpu")
        if step % args.every == 0:
            photo = losses["photometric"] + settings.smoothness * losses["smoothness"]
            row = {"step": step, "photometric": float(losses["photometric"]), "depth": float(losses["depth"]),
                   "grad_photometric": gradient_norm(photo, decoder), "grad_depth": gradient_norm(losses["depth"], decoder)}
            row["ratio_depth_to_photometric"] = row["grad_depth"] / max(row["grad_photometric"], 1e-12)
            rows.append(row)
            print(json.dumps(row), flush=True)
        optimizer.zero_grad(set_to_none=True)
        losses["loss"].backward()
        optimizer.step()


if __name__ == "__main__":
    main()
