"""Benchmark: where the time of one short flight goes, phase by phase, in one long-lived worker process.

For the first worlds of a dataset plan (default plans/domain_gap.toml): building the world and planning the
flight, baking its material textures (timed on their own, then again inside the engine), building the
Blender scene (meshes, materials, images), the first frame (Cycles builds its BVH) and every further frame.
The imports are paid once per worker (render.dataset.worker) and printed first. What a dataset of short
flights costs beyond its frames is everything but the last column.

    .venv/bin/python bench/sequence_phases.py [--plan plans/domain_gap.toml] [--tasks 0 1 100 101]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

# Run as a script, this file's folder comes first on sys.path and its name would hide the render package.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", default=str(ROOT / "plans" / "domain_gap.toml"))
    parser.add_argument("--tasks", type=int, nargs="+", default=[0, 1, 100, 101], help="task indices of the plan")
    args = parser.parse_args()
    start = time.perf_counter()
    import bpy  # noqa: F401  (the import a worker pays once)

    from render.config import RenderConfig
    from render.engine import create_engine
    from render.pipeline import prepare
    from scenegen.config import build_dataclass
    from scenegen.dataset.plan import load_plan
    from scenegen.dataset.tasks import plan_tasks
    from scenegen.textures import bake_texture

    print(f"imports (bpy and the project): {time.perf_counter() - start:.2f} s, once per worker; "
          f"load {'/'.join(f'{v:.1f}' for v in os.getloadavg())}")
    tasks = plan_tasks(load_plan(args.plan))
    print("| sequence | triangles | world + flight s | bake s | Blender scene s (bake included) | first frame s | "
          "further frames s each |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="bench-phases-") as tmp:
        os.chdir(tmp)
        for index in args.tasks:
            task = tasks[index]
            cfg = build_dataclass(RenderConfig, task.render_values(), f"task {task.name}")
            t = time.perf_counter()
            job = prepare(cfg, task.edit())
            world_s = time.perf_counter() - t
            t = time.perf_counter()
            for name in sorted({o.material for o in job.spec.objects}):
                bake_texture(job.spec.materials[name], cfg.settings().texture_size)
            bake_s = time.perf_counter() - t
            engine = create_engine(cfg.engine, job.spec, job.camera.engine_intrinsics, cfg.settings())
            try:
                for pose in job.trajectory.poses:
                    engine.render(pose)
            finally:
                engine.close()
            frames = [f["total"] for f in engine.frame_timings]
            print(f"| {task.name} | {engine.scene_counts['triangles']:,} | {world_s:.2f} | {bake_s:.2f} | "
                  f"{engine.build_seconds:.2f} | {frames[0]:.2f} | {sum(frames[1:]) / max(len(frames) - 1, 1):.3f} |")


if __name__ == "__main__":
    main()
