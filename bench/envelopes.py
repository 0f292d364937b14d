"""Benchmark of flight envelopes: each real target's camera, height above ground, pitch, bank and depth
(eval/match/target.py, from its GPS-scaled SfM) beside what each dataset plan's own flights produce
(eval/match/synthetic.py, ray cast), as 5th / 50th / 95th percentiles. The table of BENCHMARKS.md "Depth
envelopes" comes from here.

    .venv/bin/python bench/envelopes.py --real data/real/lewis data/real/caliterra \\
        --plans plans/domain_gap.toml plans/lewis_matched.toml plans/caliterra_matched.toml plans/photo_randomised.toml
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

# Run as a script, this file's folder comes first on sys.path and its name would hide the packages.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from eval.match.synthetic import measure_plan  # noqa: E402
from eval.match.target import measure_target  # noqa: E402

KEYS = ("depth_m", "height_m", "pitch_deg", "bank_deg")


def row(name: str, block: dict) -> str:
    cells = [" / ".join(f"{v:.0f}" for v in block[k]) if block.get(k) else "-" for k in KEYS]
    return (f"| {name} | {block['hfov_deg']:.1f} | {block['aspect']:.3f} | " + " | ".join(cells) +
            f" | {block.get('depth_max_m') or '-'} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real", nargs="*", default=[], help="real sequence folders (import-real + gt-real)")
    parser.add_argument("--plans", nargs="*", default=[], help="dataset plans")
    parser.add_argument("--worlds", type=int, default=12, help="worlds of each plan flown (ray cast)")
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    print("| set | hfov (deg) | aspect | depth (m) 5/50/95 | height above ground (m) | pitch below horizon (deg) "
          "| bank about the axis (deg) | max depth (m) |")
    print("|---|---|---|---|---|---|---|---|")
    for folder in args.real:
        print(row(f"real: {Path(folder).name}", measure_target([folder], log=lambda m: None)))
    for plan in args.plans:
        t0 = time.time()
        block = measure_plan(plan, args.worlds, log=lambda m: None)
        failed = f" ({len(block['failed'])} of {block['worlds_sampled']} could not be flown)" if block["failed"] else ""
        print(row(f"plan: {plan}{failed}", block) + f"  <!-- {time.time() - t0:.0f} s -->")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
