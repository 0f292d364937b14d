"""Benchmark of `scenegen dataset`: throughput of the tiny plan with 1 and 2 workers, locally and on Ray
started locally, the parallel efficiency, and the memory of one worker over a long sequence.

Throughput is frames per wall second of a whole run (process starts, world building and Ray's start
included), into a fresh folder each time. Parallel efficiency = time with one worker / (2 x time with
two). On Ray, "1 worker" declares 2 CPUs per task on this 2-core machine, so that one task runs at a
time. The memory run renders one sequence of ``--memory-frames`` frames at 192x96 in one worker process
and samples its resident memory as the frames appear. The load average before each run tells whether
the machine was shared.

    .venv/bin/python bench/dataset.py                          # everything (about 10 minutes on 2 cores)
    .venv/bin/python bench/dataset.py --no-memory --repeat 2
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# Run as a script, this file's folder comes first on sys.path and its name would hide the render package.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "plans" / "tiny.toml"
MEMORY_PLAN = """
seeds = [7, 8]
frames = {frames}
[render]
resolution = "192x96"
samples = 2
[[groups]]
scene = "rural"
trajectory = "orbit"
count = 1
"""


def _load() -> str:
    return "/".join(f"{v:.1f}" for v in os.getloadavg())


def throughput(plan: Path, workers: int | None, ray: bool, tmp: Path) -> dict:
    from render.dataset import build_dataset

    load = _load()
    start = time.perf_counter()
    manifest = build_dataset(plan, tmp / f"run-{time.time_ns()}", workers=workers,
                             ray_address="local" if ray else None, log=lambda line: None)
    wall = time.perf_counter() - start
    frames = sum(e["frames"] for e in manifest["sequences"])
    return {"wall_s": wall, "frames": frames, "fps": frames / wall, "load_before": load}


def _rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def memory(frames: int, tmp: Path) -> dict:
    """Resident memory of the one worker while it renders `frames` frames: {frame: MB}."""
    from render.dataset.worker import worker_processes

    plan = tmp / "memory.toml"
    plan.write_text(MEMORY_PLAN.format(frames=frames))
    out = tmp / "memory"
    proc = subprocess.Popen([sys.executable, "-m", "scenegen", "dataset", "--plan", str(plan), "--out", str(out),
                             "--workers", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    samples: dict[int, float] = {}
    pid = None
    rgb = out / "sequences" / "rural-orbit-000007" / "rgb"
    while proc.poll() is None:
        pid = pid or next(iter(worker_processes(out)), None)
        rss = _rss_mb(pid) if pid else None
        if rss is not None and rgb.is_dir():
            samples[len(list(rgb.glob("*.png")))] = rss
        time.sleep(0.5)
    if proc.returncode != 0:
        raise SystemExit(f"the memory run failed (exit {proc.returncode}); see {out / 'logs'}")
    return samples


def _growth(samples: dict[int, float], after: int = 50) -> tuple[float, float, float]:
    base = next(v for k, v in sorted(samples.items()) if k >= after)
    later = [v for k, v in samples.items() if k >= after]
    return base, max(later), (max(later) - base) / base


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1, help="runs per configuration (the fastest is kept)")
    parser.add_argument("--no-memory", action="store_true")
    parser.add_argument("--memory-frames", type=int, default=1000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-dataset-") as name:
        tmp = Path(name)
        one_at_a_time = tmp / "tiny-ray-1.toml"
        one_at_a_time.write_text(TINY.read_text() + "\n[resources]\ncpus = 2.0\n")
        configs = [("local", 1, TINY, 1, False), ("local", 2, TINY, 2, False),
                   ("Ray local", 1, one_at_a_time, None, True), ("Ray local", 2, TINY, None, True)]
        rows = {}
        for where, n, plan, workers, ray in configs:
            runs = [throughput(plan, workers, ray, tmp) for _ in range(args.repeat)]
            rows[(where, n)] = min(runs, key=lambda r: r["wall_s"])
        print("| executor | workers | sequences x frames | wall s | frames/s | parallel efficiency | load before |")
        print("|---|---|---|---|---|---|---|")
        for (where, n), r in rows.items():
            eff = rows[(where, 1)]["wall_s"] / (2 * r["wall_s"]) if n == 2 else None
            print(f"| {where} | {n} | {r['frames']} frames | {r['wall_s']:.1f} | {r['fps']:.2f} | "
                  f"{'' if eff is None else f'{eff:.2f}'} | {r['load_before']} |")
        if not args.no_memory:
            samples = memory(args.memory_frames, tmp)
            base, peak, growth = _growth(samples)
            ordered = sorted(samples.items())
            marks = {m: round(next(v for k, v in ordered if k >= m))
                     for m in [1, 50] + list(range(100, args.memory_frames + 1, 100)) if m <= ordered[-1][0]}
            print(f"\nmemory of one worker, {args.memory_frames} frames at 192x96, 2 samples: "
                  f"{base:.0f} MB at frame 50, peak {peak:.0f} MB after it, growth {growth:+.1%}")
            print("resident MB by frames written:", json.dumps(marks))


if __name__ == "__main__":
    main()
