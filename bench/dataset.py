"""Benchmark of `scenegen dataset`: throughput of the tiny plan with 1 and 2 workers, locally and on Ray
started locally, the parallel efficiency, short flights against one long one, and the memory of one
worker over a long sequence and over many sequences.

Throughput is frames per wall second of a whole run (process starts, world building and Ray's start
included), into a fresh folder each time. Parallel efficiency = time with one worker / (2 x time with
two). On Ray, "1 worker" declares 2 CPUs per task on this 2-core machine, so that one task runs at a
time. One worker is not a serial run, though: Cycles renders its frames on every core, so this ratio
tends to 0.5 as a world gets cheaper to start and reaches 0.9 only where starting a world costs four
times its frames. The textbook efficiency, time on one core / (2 x time with two workers on two), is the
"serial" row's: one worker whose process and children are pinned to one core (os.sched_setaffinity), the
work of a serial run; both executors' two-worker rows are set against it. The memory run renders one
sequence of ``--memory-frames`` frames at 192x96 in one worker process and samples its resident memory
as the frames appear. The load average before each run tells whether
the machine was shared.

    .venv/bin/python bench/dataset.py                          # everything (about 25 minutes on 2 cores)
    .venv/bin/python bench/dataset.py --no-memory --repeat 2
    .venv/bin/python bench/dataset.py --only short-long --tasks-per-process 1    # as every task was a fresh process
    .venv/bin/python bench/dataset.py --only throughput --plan short     # the throughput rows on the 24 short flights

"Short against long" renders 24 sequences of 6 frames (default worlds, 192x96, 8 samples, every scene kind
with every trajectory kind) on 2 workers and one sequence of 144 frames of the same settings on 1: the
ratio of their times is what starting a world costs. "Many sequences" renders 100 sequences of 2 frames
(tiny rural worlds) in one long-lived worker and samples its resident memory while each renders: the peak
of a sequence follows its world's size, so growth compares the median peak of sequences 91-100 with that
of sequences 5-14.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# Run as a script, this file's folder comes first on sys.path and its name would hide the render package.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from scenegen.errors import UserError, run_script  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "plans" / "tiny.toml"
TINY_WORLD = {"size_m": 400.0, "rural_grid_m": 5.0, "urban_grid_m": 8.0}
EVERY_KIND = [(scene, flight) for scene in ("rural", "urban") for flight in ("orbit", "forward", "flyover")]


def plan_text(first_seed: int, frames: int, render: dict, groups: list[tuple[str, str]], count: int,
              world: dict | None = None) -> str:
    """A dataset plan (TOML) of `count` worlds of each (scene, trajectory) group."""
    def table(name: str, values: dict) -> str:
        return f"[{name}]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in values.items())

    return (f"seeds = [{first_seed}, {first_seed + 1000}]\nframes = {frames}\n" + table("render", render)
            + (table("world", world) if world else "")
            + "".join(f'[[groups]]\nscene = "{s}"\ntrajectory = "{t}"\ncount = {count}\n' for s, t in groups))


MEMORY_PLAN = plan_text(7, 1000, {"resolution": "192x96", "samples": 2}, [("rural", "orbit")], 1)
SHORT_FLIGHTS = plan_text(5000, 6, {"resolution": "192x96", "samples": 8}, EVERY_KIND, 4)
LONG_FLIGHT = plan_text(5000, 144, {"resolution": "192x96", "samples": 8}, [("rural", "orbit")], 1)
MANY_SEQUENCES = plan_text(300, 2, {"resolution": "64x48", "samples": 1, "texture_size": 32}, [("rural", "forward")],
                           100, TINY_WORLD)


def _load() -> str:
    return "/".join(f"{v:.1f}" for v in os.getloadavg())


def throughput(plan: Path, workers: int | None, ray: bool, tmp: Path, one_core: bool = False, **options) -> dict:
    """One dataset run; one_core pins this process, and so every worker it starts, to the first core it may use."""
    from render.dataset import build_dataset

    load = _load()
    cores = os.sched_getaffinity(0)
    cpu = _cpu_seconds()
    start = time.perf_counter()
    try:
        if one_core:
            os.sched_setaffinity(0, {min(cores)})
        manifest = build_dataset(plan, tmp / f"run-{time.time_ns()}", workers=workers,
                                 ray_address="local" if ray else None, log=lambda line: None, **options)
    finally:
        os.sched_setaffinity(0, cores)
    wall = time.perf_counter() - start
    frames = sum(e["frames"] for e in manifest["sequences"])
    return {"wall_s": wall, "frames": frames, "fps": frames / wall, "load_before": load,
            "cpu_s": None if ray else _cpu_seconds() - cpu}


def _cpu_seconds() -> float:
    """CPU seconds of this process and its finished children (the local pool's workers end with the run;
    Ray's are the raylet's children, not counted). Steadier than wall time on a shared machine: time the
    host gives to other machines is not in it."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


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
    plan.write_text(MEMORY_PLAN.replace("frames = 1000", f"frames = {frames}"))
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


def memory_over_sequences(tmp: Path, tasks_per_process: int) -> dict[int, float]:
    """Resident memory of one long-lived worker after each of MANY_SEQUENCES' 100 sequences: {done: MB}."""
    from render.dataset.worker import worker_processes

    plan = tmp / "many.toml"
    plan.write_text(MANY_SEQUENCES)
    out = tmp / "many"
    proc = subprocess.Popen([sys.executable, "-m", "scenegen", "dataset", "--plan", str(plan), "--out", str(out),
                             "--workers", "1", "--tasks-per-process", str(tasks_per_process)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    samples: dict[int, float] = {}
    while proc.poll() is None:
        done = len(list((out / "sequences").glob("*/cameras.json"))) if (out / "sequences").is_dir() else 0
        pid = next(iter(worker_processes(out)), None)
        rss = _rss_mb(pid) if pid else None
        if rss is not None and done:
            samples[done] = max(samples.get(done, 0.0), rss)
        time.sleep(0.2)
    if proc.returncode != 0:
        raise SystemExit(f"the many-sequences run failed (exit {proc.returncode}); see {out / 'logs'}")
    return samples


def throughput_plan(name: str, tmp: Path) -> Path:
    """The plan file of the throughput rows: 'tiny', 'short' or a path (which must not ask for resources: the
    one-worker Ray row adds its own)."""
    if name == "tiny":
        return TINY
    if name == "short":
        path = tmp / "short-throughput.toml"
        path.write_text(SHORT_FLIGHTS)
        return path
    path = Path(name)
    if not path.is_file() or "[resources]" in path.read_text():
        raise UserError(f"--plan {name}: not tiny, short or a plan file without a [resources] table")
    return path


def short_against_long(tmp: Path, **options) -> None:
    short, long = throughput_plan("short", tmp), tmp / "long.toml"
    long.write_text(LONG_FLIGHT)
    a = throughput(short, 2, False, tmp, **options)
    b = throughput(long, 1, False, tmp, **options)
    print(f"\nshort against long: 24 sequences x 6 frames on 2 workers {a['wall_s']:.1f} s "
          f"({a['fps']:.2f} frames/s, {a['cpu_s']:.0f} CPU s, load {a['load_before']}); one 144-frame sequence on "
          f"1 worker {b['wall_s']:.1f} s ({b['fps']:.2f} frames/s, {b['cpu_s']:.0f} CPU s, load {b['load_before']}); "
          f"ratio {a['wall_s'] / b['wall_s']:.2f} (CPU seconds {a['cpu_s'] / b['cpu_s']:.2f})")


def _growth(samples: dict[int, float], after: int = 50) -> tuple[float, float, float]:
    base = next(v for k, v in sorted(samples.items()) if k >= after)
    later = [v for k, v in samples.items() if k >= after]
    return base, max(later), (max(later) - base) / base


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1, help="runs per configuration (the fastest is kept)")
    parser.add_argument("--no-memory", action="store_true")
    parser.add_argument("--memory-frames", type=int, default=1000)
    parser.add_argument("--only", choices=["throughput", "short-long", "memory", "many"], action="append",
                        help="run only these parts (repeatable; default: all)")
    parser.add_argument("--tasks-per-process", type=int, default=None,
                        help="sequences per worker process (default: scenegen dataset's; 1: a fresh process each)")
    parser.add_argument("--plan", default="tiny",
                        help="the plan of the throughput rows: tiny (plans/tiny.toml, 8 uneven sequences: a run ends "
                             "with one worker idle, which caps its parallel efficiency), short (the 24 sequences of 6 "
                             "frames of 'short against long') or a plan file without a [resources] table")
    args = parser.parse_args()
    parts = set(args.only or ["throughput", "short-long", "memory", "many"]) - ({"memory"} if args.no_memory else set())
    options = {} if args.tasks_per_process is None else {"tasks_per_process": args.tasks_per_process}
    with tempfile.TemporaryDirectory(prefix="bench-dataset-") as name:
        tmp = Path(name)
        plan = throughput_plan(args.plan, tmp)
        one_at_a_time = tmp / "ray-1.toml"
        one_at_a_time.write_text(plan.read_text() + "\n[resources]\ncpus = 2.0\n")
        configs = [("local", 1, plan, 1, False, False), ("local", 2, plan, 2, False, False),
                   ("Ray local", 1, one_at_a_time, None, True, False), ("Ray local", 2, plan, None, True, False),
                   ("serial", 1, plan, 1, False, True)]
        rows = {}
        for where, n, plan_file, workers, ray, one_core in configs if "throughput" in parts else []:
            runs = [throughput(plan_file, workers, ray, tmp, one_core, **options) for _ in range(args.repeat)]
            rows[(where, n)] = min(runs, key=lambda r: r["wall_s"])
        if rows:
            print(f"plan: {args.plan}")
            print("| executor | workers | sequences x frames | wall s | CPU s | frames/s | parallel efficiency against "
                  "one worker | against one core (serial) | load before |")
            print("|---|---|---|---|---|---|---|---|---|")
        for (where, n), r in rows.items():
            eff = rows[(where, 1)]["wall_s"] / (2 * r["wall_s"]) if n == 2 else None
            serial = rows[("serial", 1)]["wall_s"] / (2 * r["wall_s"]) if n == 2 else None
            label = "1, pinned to one core" if where == "serial" else n
            cpu = "" if r["cpu_s"] is None else f"{r['cpu_s']:.0f}"
            print(f"| {where} | {label} | {r['frames']} frames | {r['wall_s']:.1f} | {cpu} | {r['fps']:.2f} | "
                  f"{'' if eff is None else f'{eff:.2f}'} | {'' if serial is None else f'{serial:.2f}'} | "
                  f"{r['load_before']} |")
        if "short-long" in parts:
            short_against_long(tmp, **options)
        if "many" in parts:
            per = memory_over_sequences(tmp, args.tasks_per_process or 100)
            early = float(np.median([v for k, v in per.items() if 5 <= k <= 14]))
            late = float(np.median([v for k, v in per.items() if k >= 91]))
            print(f"\nmemory of one long-lived worker over {max(per)} sequences: median peak {early:.0f} MB over "
                  f"sequences 5-14, {late:.0f} MB over 91-100 (growth {(late - early) / early:+.1%}), highest "
                  f"{max(per.values()):.0f} MB; by sequences done:",
                  json.dumps({k: round(v) for k, v in sorted(per.items()) if k in (1, 5, 10, 25, 50, 75, 100)}))
        if "memory" in parts:
            samples = memory(args.memory_frames, tmp)
            base, peak, growth = _growth(samples)
            ordered = sorted(samples.items())
            marks = {m: round(next(v for k, v in ordered if k >= m))
                     for m in [1, 50] + list(range(100, args.memory_frames + 1, 100)) if m <= ordered[-1][0]}
            print(f"\nmemory of one worker, {args.memory_frames} frames at 192x96, 2 samples: "
                  f"{base:.0f} MB at frame 50, peak {peak:.0f} MB after it, growth {growth:+.1%}")
            print("resident MB by frames written:", json.dumps(marks))


if __name__ == "__main__":
    run_script(main)
