"""Benchmark of rendering: seconds per frame, where the time goes, peak memory and noise (PSNR) per scene x trajectory.

For each scene kind x trajectory, in its own process (so peak memory is that combination's alone):
build the world, plan the flight, open the engine (cold start), render ``--frames`` frames (the first is
the cold frame, the rest give the steady state), then render one frame again with the reference quality
(512 samples everywhere, adaptive sampling off, 8 bounces) and report the PSNR of the default render against it, on the 8-bit display
image the sequence folder stores. Times are wall seconds; ``cpu`` is process CPU seconds (all threads),
which compares settings fairly on a machine shared with other work.

    .venv/bin/python bench/render.py                                  # everything, default settings
    .venv/bin/python bench/render.py --scenes rural --trajectories orbit --frames 3 --no-reference
    .venv/bin/python bench/render.py --set samples=4 --set max_bounces=1    # try other settings
    .venv/bin/python bench/render.py --flight-preset oblique-photo           # the photo-flight envelopes
    .venv/bin/python bench/render.py --scenes rural --landscape forest       # every rural world one landscape
    .venv/bin/python bench/render.py --scenes rural --landscape forest --canopy-fill   # with its woods' lower canopy
    .venv/bin/python bench/render.py --scenes rural --landscape forest --canopy-fill --world-size 1200   # 1,200 m across

Each row also records the machine's load average (1 minute) before and after it: the machine is shared,
and a wall time means something only next to how busy the cores were.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import io
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

# Run as a script, this file's folder comes first on sys.path and its name would hide the render package.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

SCENES = ("rural", "urban")
TRAJECTORIES = ("orbit", "forward", "flyover")
REFERENCE = {"samples": 512, "max_bounces": 8, "denoise": True, "adaptive_threshold": 0.0}   # all 512, no early stop


def psnr(image: np.ndarray, reference: np.ndarray) -> float:
    """PSNR in dB of two uint8 images (H, W, 3)."""
    mse = np.mean((image.astype(np.float64) - reference.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else float(10.0 * np.log10(255.0 ** 2 / mse))


def parse_settings(pairs: list[str]):
    """['samples=4', 'denoise=false'] -> RenderSettings with those fields changed."""
    from render.engine import RenderSettings

    base = RenderSettings()
    changes = {}
    for pair in pairs:
        key, _, value = pair.partition("=")
        if not hasattr(base, key):
            raise SystemExit(f"--set {pair}: RenderSettings has no field {key!r}")
        kind = type(getattr(base, key))
        changes[key] = value.lower() in ("1", "true", "yes") if kind is bool else kind(value)
    return dataclasses.replace(base, **changes)


def _median(values: list[float]) -> float:
    return float(np.median(values)) if values else float("nan")


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0   # Linux reports KiB


def engine_options(args) -> dict:
    """Engine-specific keyword options from the flags (the Mitsuba variant)."""
    return {"variant": args.variant} if args.engine == "mitsuba" and args.variant else {}


def reference_image(args, engine_name, spec, spec_hash, intr, pose, frame_index, scene, trajectory) -> np.ndarray:
    """The display image of the reference-quality render of one frame (cached on disk between runs)."""
    from render.engine import RenderSettings, create_engine
    from render.postfx import display_transform

    key = json.dumps([engine_name, spec_hash, intr.to_json(), np.round(pose, 9).tolist(), REFERENCE], sort_keys=True)
    cache = Path(args.reference_cache) / f"{scene}-{trajectory}-{frame_index}-{hashlib.sha1(key.encode()).hexdigest()[:16]}.npy"
    if cache.is_file():
        return np.load(cache)
    settings = dataclasses.replace(RenderSettings(), **REFERENCE)
    t = time.perf_counter()
    engine = create_engine(engine_name, spec, intr, settings, **engine_options(args))
    try:
        image = display_transform(engine.render(pose).rgb_linear)
    finally:
        engine.close()
    print(f"  reference frame ({REFERENCE['samples']} samples) took {time.perf_counter() - t:.1f} s", file=sys.stderr)
    from scenegen.atomic import atomic_write_bytes

    buffer = io.BytesIO()
    np.save(buffer, image)
    atomic_write_bytes(cache, buffer.getvalue())  # a killed benchmark must not leave a half cache file behind
    return image


def bench_one(args, scene: str, trajectory: str) -> dict:
    """Measure one scene x trajectory in this process; returns the row as a dict."""
    from render.engine import create_engine
    from render.postfx import apply_haze, apply_rain_look, display_transform, motion_blur
    from scenegen.camera import Intrinsics
    from scenegen.trajectories import make_trajectory
    from scenegen.worlds import build_world
    from scenegen.worlds.config import WorldConfig, single_landscape

    settings = parse_settings(args.set)
    width, height = (int(v) for v in args.resolution.lower().split("x"))
    intr = Intrinsics.from_fov(args.hfov_deg, width, height)
    t = time.perf_counter()
    world = single_landscape(args.landscape) if args.landscape else WorldConfig()
    world = dataclasses.replace(world, canopy_fill=args.canopy_fill, size_m=args.world_size or world.size_m)
    spec = build_world(scene, args.seed, world)
    world_s = time.perf_counter() - t
    from scenegen.trajectories.config import FlightConfig
    from scenegen.trajectories.presets import apply_flight_preset

    load_before = os.getloadavg()[0]
    traj = make_trajectory(trajectory, spec, intr, args.frames, args.seed,
                           apply_flight_preset(FlightConfig(), args.flight_preset))
    spec_hash = spec.content_hash()

    t = time.perf_counter()
    engine = create_engine(args.engine, spec, intr, settings, **engine_options(args))
    open_s = time.perf_counter() - t
    walls, cpus, phases, post = [], [], [], []
    try:
        for i in range(len(traj)):
            t = time.perf_counter()
            cpu = time.process_time()
            raw = engine.render(traj.poses[i])
            walls.append(time.perf_counter() - t)
            cpus.append(time.process_time() - cpu)
            if hasattr(engine, "frame_timings"):
                phases.append(engine.frame_timings[-1])
            t = time.perf_counter()
            rgb = raw.rgb_linear
            if traj.shutter > 0 and traj.shutter_poses is not None:
                rgb = motion_blur(rgb, raw.depth_planar, intr, traj.poses[i], *traj.shutter_poses[i])
            rgb = apply_rain_look(apply_haze(rgb, raw.depth_planar, intr, spec.weather), spec.weather)
            display_transform(rgb)
            post.append(time.perf_counter() - t)
        last = display_transform(raw.rgb_linear)
        version = engine.version
    finally:
        engine.close()
    steady = slice(1, None) if len(walls) > 1 else slice(0, None)
    row = {
        "scene": scene, "trajectory": trajectory, "engine": args.engine, "version": version,
        "settings": dataclasses.asdict(settings), "triangles": spec.triangle_count(), "world_s": world_s,
        "open_s": open_s, "cold_frame_s": walls[0], "steady_s": _median(walls[steady]),
        "steady_cpu_s": _median(cpus[steady]), "postfx_s": _median(post[steady]),
        "frames": len(walls), "peak_rss_mb": _peak_rss_mb(), "load_before": load_before,
        "load_after": os.getloadavg()[0], "flight_preset": args.flight_preset, "landscape": args.landscape,
        "canopy_fill": args.canopy_fill,
        "world_size_m": args.world_size or None,
    }
    for name in ("sync", "trace", "write", "read"):
        row[f"{name}_s"] = _median([p[name] for p in phases[steady]]) if phases else float("nan")
    if phases:
        row["cold_sync_s"] = phases[0]["sync"]
    if args.reference:
        k = len(traj) - 1
        reference = reference_image(args, args.engine, spec, spec_hash, intr, traj.poses[k], k, scene, trajectory)
        row["psnr_db"] = psnr(last, reference)
    return row


def print_table(rows: list[dict]) -> None:
    print(f"engine {rows[0]['engine']} {rows[0]['version']}, settings {rows[0]['settings']}")
    header = (f"{'scene':6} {'trajectory':10} {'tris':>7} {'open s':>6} {'cold s':>6} {'s/frame':>7} {'cpu s':>6} "
              f"{'sync':>5} {'trace':>5} {'write':>5} {'read':>5} {'postfx':>6} {'peak MB':>7} {'PSNR dB':>7} {'load':>9}")
    print(header)
    for r in rows:
        print(f"{r['scene']:6} {r['trajectory']:10} {r['triangles']:7d} {r['open_s']:6.2f} {r['cold_frame_s']:6.2f} "
              f"{r['steady_s']:7.2f} {r['steady_cpu_s']:6.2f} {r['sync_s']:5.2f} {r['trace_s']:5.2f} "
              f"{r['write_s']:5.2f} {r['read_s']:5.3f} {r['postfx_s']:6.3f} {r['peak_rss_mb']:7.0f} "
              f"{r.get('psnr_db', float('nan')):7.2f} {r['load_before']:4.1f}-{r['load_after']:<4.1f}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--engine", default="cycles", help="cycles (default) or mitsuba")
    parser.add_argument("--variant", default=None, help="mitsuba variant: llvm_ad_rgb or scalar_rgb (default: best)")
    parser.add_argument("--scenes", nargs="+", default=list(SCENES), choices=SCENES)
    parser.add_argument("--trajectories", nargs="+", default=list(TRAJECTORIES), choices=TRAJECTORIES)
    parser.add_argument("--frames", type=int, default=5, help="frames per run; the first is the cold frame")
    parser.add_argument("--resolution", default="384x224")
    parser.add_argument("--hfov-deg", type=float, default=70.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--landscape", default=None,
                        help="rural worlds draw only this landscape (arable, pasture, woodland, parkland, forest, "
                             "construction)")
    parser.add_argument("--canopy-fill", action="store_true", help="the worlds' woods with their lower canopy "
                        "([world] canopy_fill)")
    parser.add_argument("--world-size", type=float, default=0.0, help="the worlds' side in metres ([world] size_m; "
                        "0: the generator's 600 m)")
    parser.add_argument("--flight-preset", default="default", help="flight envelope (scenegen/trajectories/presets.py)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="change a RenderSettings field (repeatable), e.g. --set samples=4")
    parser.add_argument("--no-reference", dest="reference", action="store_false",
                        help="skip the 512-sample reference render and the PSNR")
    parser.add_argument("--reference-cache", default="/tmp/scenegen-bench-references",
                        help="folder where reference images are kept between runs")
    parser.add_argument("--json", default=None, help="also write the rows to this JSON file")
    parser.add_argument("--one", nargs=2, metavar=("SCENE", "TRAJECTORY"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.frames < 1:
        raise SystemExit("--frames must be at least 1")
    if args.one:
        print(json.dumps(bench_one(args, *args.one)))
        return
    rows = []
    forwarded = [a for a in (argv if argv is not None else sys.argv[1:])]
    for scene in args.scenes:
        for trajectory in args.trajectories:
            print(f"[bench] {scene} {trajectory} ...", file=sys.stderr, flush=True)
            result = subprocess.run([sys.executable, __file__, *forwarded, "--one", scene, trajectory],
                                    stdout=subprocess.PIPE, text=True, check=True)
            rows.append(json.loads(result.stdout.strip().splitlines()[-1]))
    print_table(rows)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
