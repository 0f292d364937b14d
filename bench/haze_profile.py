"""The lewis photos' aerial perspective against the synthetic worlds': mean L*, chroma and a* by distance along the
ray (eval/realism/distance_profile.py), for real sequences with depth (`scenegen gt-real`) and for pools of rendered
sequences, optionally split into the worlds with and without haze (issue 17, item 2: "haze that grows with distance,
as over the lewis horizon").

    .venv/bin/python bench/haze_profile.py --real data/domain-gap/cpu/lewis \\
        --synthetic data/pools/survey-lewis-flights/sequences --synthetic data/pools/survey-lewis-flights-clearday/sequences \\
        --clear-sky --split-haze --out reports/haze-profile-lewis.json
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.realism.distance_profile import DETAIL_WIDTH, EDGES_M, distance_profile  # noqa: E402
from eval.realism.inputs import haze_distance_of, sequence_folders, under_clear_sky  # noqa: E402
from scenegen.atomic import atomic_write_json  # noqa: E402
from scenegen.errors import run_script  # noqa: E402


def print_profiles(profiles: dict[str, list[dict]]) -> None:
    names = list(profiles)
    print("| distance (m) | " + " | ".join(f"{n}: L* / chroma / a* / detail (pixels)" for n in names) + " |")
    print("|---|" + "---|" * len(names))
    for k, row in enumerate(profiles[names[0]]):
        cells = []
        for n in names:
            r = profiles[n][k]
            cells.append("—" if not r["pixels"] else f"{r['L']:.1f} / {r['chroma']:.1f} / {r['a']:.1f} / {r['detail']:.2f} ({r['pixels']:,})")
        print(f"| {row['from_m']:.0f}–{row['to_m']:.0f} | " + " | ".join(cells) + " |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--real", nargs="+", required=True, help="real sequences with depth (scenegen gt-real)")
    ap.add_argument("--synthetic", nargs="+", action="append", required=True,
                    help="rendered sequence folders, or folders of them (repeat the flag for several pools)")
    ap.add_argument("--clear-sky", action="store_true", help="only the synthetic sequences under a clear sky, no rain")
    ap.add_argument("--split-haze", action="store_true",
                    help="profile the synthetic sequences with and without haze apart, beside all of them")
    ap.add_argument("--detail-width", type=int, default=DETAIL_WIDTH,
                    help="the width every image is shrunk to before its detail (|grad L*|) is measured (default: the "
                         "lewis-matched pools' training width)")
    ap.add_argument("--out", help="write the profiles to this JSON file")
    args = ap.parse_args()
    profiles = {"real": distance_profile(sequence_folders(args.real), detail_width=args.detail_width)}
    for k, pool in enumerate(args.synthetic):
        folders = sequence_folders(pool)
        if args.clear_sky:
            folders = [f for f in folders if under_clear_sky(f)]
        name = f"synthetic {k}" if len(args.synthetic) > 1 else "synthetic"
        profiles[f"{name} ({len(folders)} sequences)"] = distance_profile(folders, detail_width=args.detail_width)
        if args.split_haze:
            hazy = [f for f in folders if haze_distance_of(f) > 0]
            clear = [f for f in folders if f not in hazy]
            for label, part in (("hazy", hazy), ("no haze", clear)):
                if part:
                    profiles[f"{name}, {label} ({len(part)})"] = distance_profile(part, detail_width=args.detail_width)
    print_profiles(profiles)
    if args.out:
        atomic_write_json(args.out, {"settings": vars(args), "edges_m": list(EDGES_M), "profiles": profiles})
    return 0


if __name__ == "__main__":
    run_script(main)
