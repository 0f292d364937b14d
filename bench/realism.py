"""Realism of the worlds against the real photos: render short flights of every scene x trajectory, then
`scenegen realism` against lewis + caliterra, and print the BENCHMARKS.md row.

    .venv/bin/python bench/realism.py --out data/bench-realism                 # 3 seeds x 6 pairs x 8 frames
    .venv/bin/python bench/realism.py --out data/bench-realism --camera-flags "--vignetting 0.3 --jpeg-quality 85"

Renders are resumed (an existing folder with the same settings is kept), so a rerun only measures again.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from pathlib import Path

# Run as a script, this file's folder comes first on sys.path and its name would hide the render package.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

SCENES = ("rural", "urban")
TRAJECTORIES = ("orbit", "forward", "flyover")
REAL = ("../shared/data/real/lewis/images", "../shared/data/real/caliterra/images")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="folder for the sequences and the realism report")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="world seeds per scene x trajectory")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--resolution", default="384x224")
    ap.add_argument("--camera-flags", default="", help="extra `scenegen render` flags (the camera effects)")
    ap.add_argument("--realism-flags", default="--crops-per-image 24 --seeds 3", help="extra `scenegen realism` flags")
    ap.add_argument("--real", nargs="+", default=list(REAL))
    args = ap.parse_args()
    out = Path(args.out)
    sequences = []
    for seed in args.seeds:
        for scene in SCENES:
            for traj in TRAJECTORIES:
                seq = out / "sequences" / f"{scene}-{traj}-{seed}"
                cmd = [sys.executable, "-m", "scenegen", "render", "--scene", scene, "--trajectory", traj, "--seed",
                       str(seed), "--frames", str(args.frames), "--resolution", args.resolution, "--out", str(seq),
                       *shlex.split(args.camera_flags)]
                subprocess.run(cmd, check=True)
                sequences.append(str(seq))
    report = out / "realism"
    subprocess.run([sys.executable, "-m", "scenegen", "realism", "--synthetic", *sequences, "--real", *args.real,
                    "--out", str(report), *shlex.split(args.realism_flags)], check=True)
    import json

    d = json.loads((report / "realism.json").read_text())
    t = d["statistics_table"]
    print("| FWD | floor | classifier accuracy | floor | colour JS (floor) | gradient JS (floor) | spectrum slope JS "
          "(floor) | local contrast JS (floor) |")
    print(f"| {d['fwd']:.3f} ± {d['fwd_std']:.3f} | {d['fwd_floor']:.3f} ± {d['fwd_floor_std']:.3f} | "
          f"{d['classifier_accuracy']:.3f} ± {d['classifier_accuracy_std']:.3f} | {d['classifier_floor']:.3f} ± "
          f"{d['classifier_floor_std']:.3f} | " + " | ".join(
              f"{t[k]['distance']:.3f} ({t[k]['floor']:.3f})"
              for k in ("colour_lab", "gradient", "spectrum_slope", "local_contrast")) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
