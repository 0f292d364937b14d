"""How much the self-supervised signal says about depth, by frame offset: on synthetic flights with exact depth
and poses, the minimum-reprojection error of the true depth, of a depth with a 25 % error in its relief (a
smooth field, not a global scale, which poses can absorb), and of the true depth seen through a pose off by a
pose head's typical error. The depth signal is how much the wrong relief raises the error; it is drowned when
the pose error raises it as much.

    .venv/bin/python bench/photometric_signal.py --data SEQ_OR_DATASET... [--offsets 1 2 3 4] [--resolution 192x96]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

# bench/train.py is named like the package: keep `import train` from finding it.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402

from train.config import parse_resolution  # noqa: E402
from train.datasets import open_folder  # noqa: E402
from train.losses import masked_mean, min_reprojection, photometric_error  # noqa: E402
from train.triplets import median_parallax_px  # noqa: E402
from train.warp import pose_vector_to_matrix, relative_pose, warp_to_reference  # noqa: E402

RELIEF_ERROR = 0.25       # the wrong depth: true depth x (1 + 0.25 f), f a smooth field in [-1, 1]
POSE_ROTATION_DEG = 0.2   # the wrong pose: rotation off by this much about a random axis ...
POSE_TRANSLATION = 0.05   # ... and translation off by this share of the baseline, in a random direction


def smooth_field(rng: np.random.Generator, h: int, w: int) -> torch.Tensor:
    """(1, 1, h, w) smooth random field in [-1, 1] (bilinear upsampling of a 4x6 grid)."""
    coarse = torch.from_numpy(rng.uniform(-1, 1, (1, 1, 4, 6))).float()
    return F.interpolate(coarse, size=(h, w), mode="bilinear", align_corners=True)


def perturbed(T: torch.Tensor, rng: np.random.Generator) -> torch.Tensor:
    axis = rng.normal(size=3)
    axis *= np.radians(POSE_ROTATION_DEG) / np.linalg.norm(axis)
    direction = rng.normal(size=3)
    direction *= POSE_TRANSLATION * float(T[0, :3, 3].norm()) / np.linalg.norm(direction)
    noise = pose_vector_to_matrix(torch.from_numpy(axis[None]).float(), torch.from_numpy(direction[None]).float())
    return noise @ T


def triplet_errors(src, triplet, rng) -> dict[str, float]:
    frames = [torch.from_numpy(src.frame(p).copy()).permute(2, 0, 1)[None].float() / 255.0 for p in triplet]
    depth, valid = (torch.from_numpy(a)[None, None] for a in src.depth_at(triplet[1]))
    K = torch.from_numpy(src.K).float()[None]
    poses = [torch.from_numpy(src.sequence.frames[p].camera_to_world).float()[None] for p in triplet]
    rel = [relative_pose(poses[1], poses[j]) for j in (0, 2)]

    def error(d, Ts):
        errs, vals = [], []
        for j, T in zip((0, 2), Ts):
            warped, ok = warp_to_reference(frames[j], d, K, T)
            errs.append(photometric_error(warped, frames[1], 0.15))
            vals.append(ok & valid)
        best, any_valid = min_reprojection(errs, vals)
        return float(masked_mean(best, any_valid))

    wrong_depth = depth * (1 + RELIEF_ERROR * smooth_field(rng, *depth.shape[-2:]))
    base = error(depth, rel)
    return {"true": base, "wrong_relief": error(wrong_depth, rel), "wrong_pose": error(depth, [perturbed(T, rng) for T in rel])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", nargs="+", required=True, help="synthetic sequence folders or datasets (train split)")
    parser.add_argument("--offsets", nargs="+", type=int, default=[1, 2, 3, 4])
    parser.add_argument("--resolution", default="192x96")
    parser.add_argument("--triplets", type=int, default=4, help="triplets per sequence and offset")
    args = parser.parse_args()
    from scenegen.dataset.manifest import is_dataset, sequence_folders

    folders = [str(f) for d in args.data for f in (sequence_folders(d, "train") if is_dataset(d) else [d])]
    width, height = parse_resolution(args.resolution)
    rows = {}
    for folder in folders:
        kind = Path(folder).name.split("-")[1] if "-" in Path(folder).name else "?"
        for k in args.offsets:
            src = open_folder(folder, width, height, k, 0.03, 0.0, False)
            if not src.train_triplets:
                continue
            rng = np.random.default_rng([k, len(rows)])
            picks = src.train_triplets[:: max(1, len(src.train_triplets) // args.triplets)][:args.triplets]
            for t in picks:
                e = triplet_errors(src, t, rng)
                depth, valid = src.depth_at(t[1])
                parallax = median_parallax_px(src.sequence.poses(), src.K[0, 0], float(np.median(depth[valid])), k)
                rows.setdefault((kind, k), []).append({**e, "parallax_px": parallax})
    print(f"{'trajectory':10s} {'offset':>6s} {'parallax px':>11s} {'true':>7s} {'depth signal':>12s} "
          f"{'pose noise':>10s} {'signal/noise':>12s} {'n':>4s}")
    summary = {}
    for (kind, k), items in sorted(rows.items()):
        true = np.array([r["true"] for r in items])
        signal = np.median([(r["wrong_relief"] - r["true"]) / r["true"] for r in items])
        noise = np.median([(r["wrong_pose"] - r["true"]) / r["true"] for r in items])
        par = np.median([r["parallax_px"] for r in items])
        summary[f"{kind}/{k}"] = {"parallax_px": par, "true": float(true.mean()), "depth_signal": float(signal),
                                  "pose_noise": float(noise), "n": len(items)}
        print(f"{kind:10s} {k:6d} {par:11.2f} {true.mean():7.4f} {signal:12.3f} {noise:10.3f} "
              f"{signal / max(noise, 1e-9):12.2f} {len(items):4d}")
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
