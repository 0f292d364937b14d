"""The envelope a dataset plan's own flights produce, without rendering: for a sample of the plan's worlds, the world
is built and flown exactly as `scenegen dataset` would (same RenderConfig, world and trajectory), every sampled
frame's depth is ray cast (render/raycast.py) at a small size with the plan's camera, and the height above the
ground is a ray cast straight down onto the ground surfaces (terrain, fields, roads, water), trees and roofs left
out. The result has the keys of the target block (eval/match/target.py), so the two sit side by side."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from eval.match.envelope import (bank_deg, motion, percentiles, percentiles_at_positions, pitch_deg,
                                 pooled_percentiles, position_bins, roll_deg)
from scenegen.errors import UserError
from scenegen.spread import evenly_spread

# What the ground is, for the height above it: the surfaces a drone's altitude is measured against.
GROUND_CATEGORIES = ("ground", "field", "road", "sidewalk", "park", "track", "path", "water", "marking", "kerb",
                     "tramline", "tyre_track", "wet_patch", "horizon")
CAST_WIDTH = 64


def ground_mesh(spec):
    """The ground surfaces of a SceneSpec as one trimesh (for the height of a camera above them)."""
    import trimesh

    parts = [o for o in spec.objects if o.category in GROUND_CATEGORIES]
    offsets = np.cumsum([0] + [len(o.vertices) for o in parts[:-1]])
    return trimesh.Trimesh(np.concatenate([o.vertices for o in parts]),
                           np.concatenate([o.faces + off for o, off in zip(parts, offsets)]), process=False)


def height_above(mesh, centres: np.ndarray) -> np.ndarray:
    """(N,) distance straight down from each centre to the mesh (NaN where nothing is below)."""
    down = np.tile([0.0, 0.0, -1.0], (len(centres), 1))
    hits, index, _ = mesh.ray.intersects_location(centres, down, multiple_hits=False)
    out = np.full(len(centres), np.nan)
    out[index] = centres[index, 2] - hits[:, 2]
    return out


def fly_task(task, frames_per_world: int) -> dict:
    """One task of a plan, flown and ray cast: arrays of depth, pitch, roll, height, motion and the camera."""
    from render.config import RenderConfig
    from render.raycast import cast_pixel_rays
    from scenegen.config import build_dataclass
    from scenegen.trajectories import make_trajectory
    from scenegen.worlds import build_world

    cfg = build_dataclass(RenderConfig, task.render_values(), f"task {task.name}")
    cfg.validate()
    spec = build_world(cfg.scene, cfg.seed, cfg.world)
    intr = cfg.intrinsics()
    traj = make_trajectory(cfg.trajectory, spec, intr, cfg.frames, cfg.seed, cfg.flight)
    small = intr.scaled(CAST_WIDTH, max(1, round(CAST_WIDTH * intr.height / intr.width)))
    mesh = spec.merged_mesh()
    depths, positions = [], []
    for i in evenly_spread(len(traj.poses), frames_per_world):
        d = cast_pixel_rays(mesh, small, traj.poses[i])[0]
        valid = np.isfinite(d) & (d < cfg.max_depth)
        depths.append(d[valid])
        positions.append(position_bins(valid))
    centres = traj.poses[:, :3, 3]
    return {"depth": np.concatenate(depths), "positions": np.concatenate(positions),
            "pitch": pitch_deg(traj.poses), "roll": roll_deg(traj.poses), "bank": bank_deg(traj.poses),
            "height": height_above(ground_mesh(spec), centres),
            "motion": motion(centres, np.asarray(traj.timestamps, float), np.zeros(len(centres), int)),
            "hfov": intr.hfov_deg, "aspect": intr.width / intr.height, "max_depth": cfg.max_depth,
            "size": (intr.width, intr.height)}


def measure_plan(plan_path: str | Path, worlds: int = 12, frames_per_world: int = 4, log=print,
                 gt_positions: list[float] | None = None, group_prefix: str = "") -> dict:
    """The "synthetic" block of match.json: the envelope of up to `worlds` of the plan's worlds (evenly spread over
    its groups), with the number of sampled flights the plan could not fly and the first reason. With the
    target's gt_position_histogram, also the depth percentiles at the image positions where the target's sparse
    ground truth lies (``depth_at_target_gt_m``), the figure to compare with the target's ``depth_m``.
    group_prefix: only the groups whose names start with it (one target of a --mixture plan)."""
    from scenegen.dataset.plan import load_plan
    from scenegen.dataset.tasks import plan_tasks

    plan = load_plan(plan_path)
    tasks = [t for t in plan_tasks(plan) if t.variant is None and t.group.startswith(group_prefix)]
    chosen = [tasks[i] for i in evenly_spread(len(tasks), worlds)]
    flown, failed = [], []
    for k, task in enumerate(chosen):
        try:
            flown.append(fly_task(task, frames_per_world))
        except UserError as exc:
            failed.append(f"{task.name}: {exc}")
        log(f"match-real: flew {k + 1}/{len(chosen)} sampled worlds of {plan_path} (ray cast)")
    if not flown:
        raise UserError(f"none of the {len(chosen)} sampled worlds of {plan_path} can be flown; first: {failed[0]}")
    cat = lambda key: np.concatenate([f[key] for f in flown])  # noqa: E731
    depth = cat("depth")
    return {"plan": str(plan_path), "worlds_sampled": len(chosen), "worlds_flown": len(flown),
            "failed": failed, "frames_per_world": frames_per_world,
            "hfov_deg": float(np.median([f["hfov"] for f in flown])), "aspect": flown[0]["aspect"],
            "width": flown[0]["size"][0], "height": flown[0]["size"][1],
            "depth_m": percentiles(depth),
            **({"depth_at_target_gt_m": percentiles_at_positions(depth, cat("positions"), gt_positions)}
               if gt_positions else {}),
            "depth_p99_m": float(np.percentile(depth, 99)) if depth.size else None,
            "depth_max_m": flown[0]["max_depth"], "height_m": percentiles(cat("height")),
            "pitch_deg": percentiles(cat("pitch")), "roll_deg": percentiles(cat("roll")),
            "bank_deg": percentiles(cat("bank")),
            **pooled_percentiles([f["motion"] for f in flown])}
