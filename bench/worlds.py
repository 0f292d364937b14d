"""Benchmark of the world generators and of the flights' depth envelopes.

Worlds: seconds per world, triangles, objects and materials for a range of seeds, and the texture bake
time. Depths (``--depths``): for each flight preset and trajectory, the planar depth of every pixel of a
few frames of 48-frame flights over several worlds, by the ray-cast oracle (render.raycast) at 96x56,
as 5th / 50th / 95th percentiles and the share of pixels beyond 100 m (the default maximum depth), next
to the same figures of a real sequence's ground truth (``--real``, e.g. the lewis photos' SfM depth).

    .venv/bin/python bench/worlds.py --seeds 8
    .venv/bin/python bench/worlds.py --seeds 8 --landscapes      # also a row per rural landscape, drawn every time
    .venv/bin/python bench/worlds.py --seeds 4 --landscapes --canopy-fill   # the same worlds with [world] canopy_fill
    .venv/bin/python bench/worlds.py --seeds 3 --first-seed 1001 --landscapes --canopy-fill --size-m 1200
    .venv/bin/python bench/worlds.py --seeds 0 --depths --real data/dev/real/lewis
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np

# Run as a script, this file's folder comes first on sys.path and its name would hide the render package.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from scenegen.textures import bake_texture  # noqa: E402
from scenegen.worlds import build_world  # noqa: E402
from scenegen.worlds.config import WorldConfig, single_landscape  # noqa: E402

KINDS = ("rural", "urban")


def bench_generation(seeds: int, landscapes: bool = False, canopy_fill: bool = False, size_m: float | None = None,
                     first_seed: int = 0) -> None:
    rows = [(kind, kind, WorldConfig()) for kind in KINDS]
    if landscapes:
        from scenegen.worlds.fields import LANDSCAPES

        rows += [(f"rural/{name}", "rural", single_landscape(name)) for name in LANDSCAPES]
    size = {} if size_m is None else {"size_m": size_m}
    rows = [(label, kind, dataclasses.replace(cfg, canopy_fill=canopy_fill, **size)) for label, kind, cfg in rows]
    print(f"load average before: {os.getloadavg()[0]:.1f}; seeds {first_seed}..{first_seed + seeds - 1}, worlds "
          f"{rows[0][2].size_m:.0f} m across")
    print(f"{'kind':15} {'s/world (median)':>17} {'max s':>7} {'triangles (median)':>19} {'max':>9} {'objects':>8} "
          f"{'materials':>9} {'bake s/material':>16}")
    for label, kind, cfg in rows:
        times, tris, objs, mats, bake = [], [], [], [], []
        for seed in range(first_seed, first_seed + seeds):
            t = time.perf_counter()
            spec = build_world(kind, seed, cfg)
            times.append(time.perf_counter() - t)
            tris.append(spec.triangle_count())
            objs.append(len(spec.objects))
            mats.append(len(spec.materials))
            if seed == first_seed:
                t = time.perf_counter()
                for m in spec.materials.values():
                    bake_texture(m, 256)
                bake.append((time.perf_counter() - t) / len(spec.materials))
        print(f"{label:15} {np.median(times):17.2f} {max(times):7.2f} {int(np.median(tris)):19d} {max(tris):9d} "
              f"{int(np.median(objs)):8d} {int(np.median(mats)):9d} {bake[0]:16.3f}")
    print(f"load average after: {os.getloadavg()[0]:.1f}")


def _percentiles(depths: np.ndarray) -> str:
    p5, p50, p95 = np.percentile(depths, [5, 50, 95])
    return f"{p5:7.0f} {p50:7.0f} {p95:7.0f} {np.mean(depths > 100.0):9.2f}"


def bench_depths(seeds: list[int], real: str | None) -> None:
    from render.raycast import cast_pixel_rays
    from scenegen.camera import Intrinsics
    from scenegen.trajectories import TRAJECTORY_KINDS, make_trajectory
    from scenegen.trajectories.config import FlightConfig
    from scenegen.trajectories.presets import FLIGHT_PRESETS, apply_flight_preset

    intr = Intrinsics.from_fov(70.0, 96, 56)
    worlds = {(kind, seed): build_world(kind, seed) for kind in KINDS for seed in seeds}
    meshes = {key: spec.merged_mesh() for key, spec in worlds.items()}
    print(f"{'preset':14} {'trajectory':10} {'p5 m':>7} {'p50 m':>7} {'p95 m':>7} {'>100 m':>9}   (worlds: {KINDS} x seeds {seeds})")
    for preset in FLIGHT_PRESETS:
        cfg = apply_flight_preset(FlightConfig(), preset)
        for kind in TRAJECTORY_KINDS:
            depths = []
            for (world_kind, seed), spec in worlds.items():
                traj = make_trajectory(kind, spec, intr, 48, seed, cfg)
                for i in range(0, 48, 8):
                    d = cast_pixel_rays(meshes[(world_kind, seed)], intr, traj.poses[i])[0]
                    depths.append(d[np.isfinite(d)])
            print(f"{preset:14} {kind:10} {_percentiles(np.concatenate(depths))}")
    if real:
        from render.sequence import read_sequence

        seq = read_sequence(real)
        d = np.concatenate([seq.depth(i)[seq.mask(i)] for i in range(len(seq))])
        print(f"{'real':14} {Path(real).name:10} {_percentiles(d)}   ({len(d)} ground-truth pixels, {len(seq)} frames)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8, help="worlds per kind for the generation timing (0 = skip)")
    parser.add_argument("--landscapes", action="store_true", help="also time each rural landscape on its own")
    parser.add_argument("--canopy-fill", action="store_true", help="every world with [world] canopy_fill (its woods' "
                        "lower canopy)")
    parser.add_argument("--size-m", type=float, default=None, help="worlds this many metres across (default: the "
                        "generator's 600)")
    parser.add_argument("--first-seed", type=int, default=0, help="the first world seed of the timing")
    parser.add_argument("--depths", action="store_true", help="also the depth envelopes of the flight presets")
    parser.add_argument("--depth-seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--real", default=None, help="a real sequence folder with ground-truth depth to compare with")
    args = parser.parse_args()
    if args.seeds:
        bench_generation(args.seeds, args.landscapes, args.canopy_fill, args.size_m, args.first_seed)
    if args.depths:
        bench_depths(args.depth_seeds, args.real)


if __name__ == "__main__":
    main()
