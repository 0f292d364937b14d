"""How much a model trained with --attitude-input depends on the accuracy of the attitude it is given: the same
checkpoints scored on a posed sequence with every camera tilted by a fixed error in pitch and in roll, beside the
level-ground baseline under the same error (the prior alone). A drone's gimbal and IMU log give pitch and roll
within a degree or two; structure from motion better.

    .venv/bin/python bench/attitude_noise.py --checkpoints runs/domain-gap/quick/photo_mix_att_depth/seed-*/best.pt \\
        --data data/domain-gap/quick/lewis --errors 0 1 2 5

Prints one row per (error, axis): δ1.25 (median-scaled, all ground truth to the sequence's maximum depth) per
checkpoint and their mean, and the level ground's.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.evaluate import EvalSettings, evaluate, predictor_source  # noqa: E402
from render.sequence import read_sequence  # noqa: E402
from scenegen.errors import UserError, run_script  # noqa: E402
from train.inference import load_predictor  # noqa: E402

AXES = {"pitch": 0, "roll": 2}   # camera axes (OpenCV): tilting about x changes the pitch, about z (the view) the roll


def tilted(pose: np.ndarray, axis: int, degrees: float) -> np.ndarray:
    """pose (4, 4) camera-to-world turned by `degrees` about its own camera axis (0 x, 1 y, 2 z)."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    i, j = [k for k in range(3) if k != axis]
    turn = np.eye(4)
    turn[i, i], turn[i, j], turn[j, i], turn[j, j] = c, -s, s, c
    return pose @ turn


def with_attitude_error(seq, axis: int, degrees: float):
    """The sequence with every frame's pose tilted (the ground truth untouched)."""
    frames = [f if f.camera_to_world is None else dataclasses.replace(f, camera_to_world=tilted(f.camera_to_world,
                                                                                                  axis, degrees))
              for f in seq.frames]
    return dataclasses.replace(seq, frames=frames)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoints", nargs="+", required=True)
    parser.add_argument("--data", required=True, help="a sequence with ground truth and poses (real after gt-real)")
    parser.add_argument("--errors", nargs="+", type=float, default=[0.0, 1.0, 2.0, 5.0], help="degrees")
    args = parser.parse_args()
    seq = read_sequence(args.data)
    predictors = [load_predictor(c) for c in args.checkpoints]
    if not all(p.attitude_input for p in predictors):
        raise UserError("every checkpoint must be trained with --attitude-input")
    print(f"{seq.folder}: {len(predictors)} checkpoints; delta_1.25 median-scaled")
    print("| error | axis | " + " | ".join(f"seed {k}" for k in range(len(predictors))) + " | mean | level_ground |")
    print("|---|---|" + "---|" * (len(predictors) + 2))
    for degrees in args.errors:
        for name, axis in AXES.items():
            if degrees == 0 and name != "pitch":
                continue
            bent = with_attitude_error(seq, axis, degrees)
            scores = []
            for predictor in predictors:
                doc = evaluate([bent], predictor_source(predictor), EvalSettings())
                scores.append(doc["aggregate"][bent.name]["delta_1.25"])
            level = doc["baselines"][bent.name]["level_ground"]["delta_1.25"]
            print(f"| {degrees:+.1f} | {name if degrees else '-'} | " + " | ".join(f"{v:.3f}" for v in scores)
                  + f" | {np.mean(scores):.3f} | {level:.3f} |", flush=True)


if __name__ == "__main__":
    run_script(main)
