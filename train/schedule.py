"""The learning rate at each step: constant (the paper's and DESIGN.md's default) or Monodepth2's step decay, the
rate divided by ten for the last quarter of the run, where a constant rate leaves the validation figure swinging
from one check to the next (BENCHMARKS.md, "The camera study").

A function of the step and the run's length only, so a resumed run sets the same rate at every step without
restoring a scheduler's state (torch.optim.lr_scheduler objects carry theirs in a state dict of their own; here
there is nothing to carry). Changing --max-steps or --epochs on resume moves the decay with the new end.
"""

from __future__ import annotations

LR_SCHEDULES = ("constant", "step")


def learning_rate(base: float, schedule: str, step: int, total_steps: int, decay_at: float, decay: float) -> float:
    """The rate for the optimiser step that makes step + 1 (0-based step count before it) of total_steps."""
    if schedule == "constant":
        return base
    if schedule == "step":
        return base * decay if step >= decay_at * total_steps else base
    raise ValueError(f"unknown learning-rate schedule {schedule!r}")


def set_learning_rate(optimizer, rate: float) -> None:
    for group in optimizer.param_groups:
        group["lr"] = rate
