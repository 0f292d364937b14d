"""Soak test: resident memory of a long `scenegen render` (default 1,000 frames at 192x96, 2 samples) every 50
frames, and of a long CPU `scenegen train` (cpu-small, a few hundred steps on the frames just rendered) every
log line. Both run as the user runs them (real processes); the memory is read from /proc (Linux).

Run: nice .venv/bin/python bench/soak.py [--frames 1000] [--steps 300] [--out /tmp/soak] [--json soak.json]
Target: < 10 % growth of the render's resident memory after frame 50.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

FRAME_LINE = re.compile(r"\[render\] frame (\d+)/(\d+)")
STEP_LINE = re.compile(r"epoch (\d+)/\d+\s+it (\d+)/(\d+)")


def resident_mb(pid: int) -> tuple[float, float]:
    """(current resident memory, its peak so far) of process pid, in MB (VmRSS, VmHWM of /proc/PID/status)."""
    fields = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            key, _, value = line.partition(":")
            if key in ("VmRSS", "VmHWM"):
                fields[key] = int(value.split()[0]) / 1024.0
    return fields.get("VmRSS", float("nan")), fields.get("VmHWM", float("nan"))


def follow(argv: list[str], pattern: re.Pattern, every, stream: str) -> list[dict]:
    """Run argv; whenever a line of `stream` matches pattern and every(match) is true, sample the memory."""
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}  # fastest on a shared machine
    pipe = {"stdout": subprocess.PIPE, "stderr": subprocess.DEVNULL} if stream == "stdout" else \
        {"stdout": subprocess.DEVNULL, "stderr": subprocess.PIPE}
    proc = subprocess.Popen(argv, text=True, env=env, **pipe)
    samples, t0 = [], time.perf_counter()
    for line in getattr(proc, stream):
        m = pattern.search(line)
        if m and every(m):
            rss, peak = resident_mb(proc.pid)
            samples.append({"at": int(m.group(2) if pattern is STEP_LINE else m.group(1)), "rss_mb": round(rss, 1),
                            "peak_mb": round(peak, 1), "seconds": round(time.perf_counter() - t0, 1)})
            print(f"  {samples[-1]}", flush=True)
    if proc.wait() != 0:
        raise SystemExit(f"{' '.join(argv)} failed with exit code {proc.returncode}")
    return samples


def growth(samples: list[dict], after: int) -> float:
    """Largest resident memory after the sample at `after`, relative to that sample."""
    base = next((s for s in samples if s["at"] >= after), samples[-1])
    return max(s["rss_mb"] for s in samples if s["at"] >= base["at"]) / base["rss_mb"] - 1.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1000)
    parser.add_argument("--samples", type=int, default=2)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--out", default="/tmp/scenegen-soak")
    parser.add_argument("--json", default="")
    args = parser.parse_args()
    out = Path(args.out)
    shutil.rmtree(out, ignore_errors=True)
    scenegen = [sys.executable, "-m", "scenegen"]

    print(f"render: {args.frames} frames at 192x96, {args.samples} samples")
    render = follow(scenegen + ["render", "--trajectory", "orbit", "--frames", str(args.frames), "--resolution",
                                "192x96", "--samples", str(args.samples), "--seed", "11", "--out", str(out / "seq")],
                    FRAME_LINE, lambda m: int(m.group(1)) % 50 == 0 or int(m.group(1)) == 1, "stderr")
    print(f"train: {args.steps} steps of cpu-small on those frames")
    train = follow(scenegen + ["train", "--preset", "cpu-small", "--data", str(out / "seq"), "--out", str(out / "run"),
                               "--max-steps", str(args.steps), "--log-every", "10", "--val-max-frames", "8"],
                   STEP_LINE, lambda m: True, "stdout")
    result = {"render": render, "train": train,
              "render_growth_after_50": growth(render, 50), "train_growth_after_100": growth(train, 100)}
    print(f"render: {render[0]['rss_mb']:.0f} MB at frame 1, {next(s for s in render if s['at'] >= 50)['rss_mb']:.0f} MB "
          f"at 50, {render[-1]['rss_mb']:.0f} MB at {render[-1]['at']} (peak {render[-1]['peak_mb']:.0f} MB); "
          f"growth after frame 50: {100 * result['render_growth_after_50']:.1f} %, {render[-1]['seconds']:.0f} s")
    print(f"train: {train[0]['rss_mb']:.0f} MB at step {train[0]['at']}, {train[-1]['rss_mb']:.0f} MB at step "
          f"{train[-1]['at']} (peak {train[-1]['peak_mb']:.0f} MB); growth after step 100: "
          f"{100 * result['train_growth_after_100']:.1f} %, {train[-1]['seconds']:.0f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
