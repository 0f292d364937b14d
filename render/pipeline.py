"""The render job: world + trajectory -> engine -> post-processing -> sequence folder, resumable.

Order matters for "bad input loses nothing": every check that needs no rendering runs first, the
output folder is created only after them, each frame is written atomically, and a folder left by an
interrupted run with the same settings is resumed rather than overwritten.
"""

from __future__ import annotations

import hashlib
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from render import postfx
from render.camera_model import CameraModel
from render.config import RenderConfig
from render.depth import clip_depth
from render.engine import create_engine
from render.mesh_export import export_glb
from render.output_folder import check_output_folder, check_same_world, clear_sequence_folder, ensure_writable
from render.sequence import INCOMPLETE_MARKER, SequenceWriter
from scenegen import __version__ as project_version
from scenegen.atomic import folder_lock
from scenegen.config import to_json
from scenegen.spec import SceneSpec
from scenegen.trajectories import make_trajectory
from scenegen.trajectory_types import Trajectory
from scenegen.worlds import build_world


@dataclass
class PreparedJob:
    """Everything decided before the first pixel: the world, the flight, where it goes."""

    cfg: RenderConfig
    spec: SceneSpec
    spec_hash: str
    trajectory: Trajectory
    out: Path
    resume: bool
    edit: object = None         # the SceneSpec edit of a dataset variant (see prepare), or None
    camera: CameraModel | None = None   # lens and real-camera effects (render/camera_model.py)


def _fingerprint(cfg: RenderConfig, edit) -> str:
    if edit is None:
        return cfg.fingerprint()
    return hashlib.sha256((cfg.fingerprint() + json.dumps(edit.describe(), sort_keys=True)).encode()).hexdigest()[:16]


def prepare(cfg: RenderConfig, edit=None) -> PreparedJob:
    """Validate, build the world and plan the flight; touches no file. ``edit`` (``apply(spec) -> spec`` and
    ``describe() -> dict``, e.g. scenegen.dataset.variants.BuildingRemoval) changes the world after the
    flight is planned, so that a dataset variant flies the trajectory of the unchanged world."""
    cfg.validate()
    out = Path(cfg.out or cfg.default_out())
    resume = check_output_folder(out, _fingerprint(cfg, edit), cfg.overwrite)
    spec = planned_on = build_world(cfg.scene, cfg.seed, cfg.world)
    if edit is not None:
        spec = edit.apply(planned_on)
    spec_hash = spec.content_hash()
    if resume:
        check_same_world(out, spec_hash)
    trajectory = make_trajectory(cfg.trajectory, planned_on, cfg.intrinsics(), cfg.frames, cfg.seed, cfg.flight)
    camera = CameraModel(cfg, trajectory.intrinsics, cfg.seed, spec)     # refuses an impossible lens, writes nothing
    return PreparedJob(cfg, spec, spec_hash, trajectory, out, resume, edit, camera)


def finish_frame(raw_rgb: np.ndarray, raw_depth: np.ndarray, job: PreparedJob, i: int):
    """Engine output -> (sRGB uint8, clipped planar depth, validity mask) for frame i."""
    traj, weather = job.trajectory, job.spec.weather
    camera = job.camera
    intr = camera.engine_intrinsics       # the engine's image: the output camera or a distorted lens's canvas
    rgb = raw_rgb
    if traj.shutter > 0 and traj.shutter_poses is not None:
        start, end = traj.shutter_poses[i]
        rgb = postfx.motion_blur(rgb, raw_depth, intr, traj.poses[i], start, end)
    rgb = postfx.apply_haze(rgb, raw_depth, intr, weather)
    rgb = postfx.apply_rain_look(rgb, weather)
    rgb, raw_depth = camera.through_lens(rgb, raw_depth, traj.poses[i])
    depth, valid = clip_depth(raw_depth, job.cfg.max_depth)
    return camera.develop(rgb, i, float(traj.timestamps[i]), job.cfg.exposure), depth, valid


def _meta(job: PreparedJob, engine) -> dict:
    cfg = job.cfg
    return {
        "seed": cfg.seed,
        "scene_hash": job.spec_hash,
        "scene_kind": cfg.scene,
        "trajectory_kind": cfg.trajectory,
        "trajectory": {"fps": job.trajectory.fps, "shutter": job.trajectory.shutter, **job.trajectory.settings},
        "engine": {"name": engine.name, "version": engine.version},
        "render_settings": to_json(cfg.settings()),
        "depth": {"kind": "planar_z", "units": "metres", "max_depth": cfg.max_depth},
        "sun": to_json(job.spec.sun), "sky": to_json(job.spec.sky), "weather": to_json(job.spec.weather),
        "camera": job.camera.describe(),
        "project_version": project_version,
        "config": to_json(cfg),
        "config_fingerprint": _fingerprint(cfg, job.edit),
        **({"world_edit": job.edit.describe()} if job.edit is not None else {}),
        "command": " ".join(["scenegen"] + sys.argv[1:]) if sys.argv and "scenegen" in sys.argv[0] else None,
    }


def _progress(n: int, done: int, seconds: list[float]) -> None:
    per = float(np.median(seconds)) if seconds else 0.0
    eta = per * (n - done)
    print(f"[render] frame {done}/{n}  {per:.2f} s/frame  ETA {int(eta // 60)}:{int(eta % 60):02d}",
          file=sys.stderr, flush=True)


def render_sequence(cfg: RenderConfig, quiet: bool = False, edit=None) -> Path:
    """Render the sequence described by cfg; returns the sequence folder."""
    job = prepare(cfg, edit)
    out, traj = job.out, job.trajectory
    if job.resume and not (out / INCOMPLETE_MARKER).exists() and (out / "cameras.json").is_file():
        if not quiet:
            print(f"[render] {out} is already complete with these settings; nothing to do", file=sys.stderr)
        if cfg.export_mesh and not (out / "scene.glb").is_file():
            export_glb(job.spec, out / "scene.glb")
        return out
    ensure_writable(out)
    with folder_lock(out, "scenegen render"):
        if cfg.overwrite:
            clear_sequence_folder(out)
        _render_frames(job, quiet)
    if not quiet:
        print(f"[render] wrote {out} ({len(traj)} frames, scene hash {job.spec_hash[:12]})", file=sys.stderr)
    return out


def _render_frames(job: PreparedJob, quiet: bool) -> None:
    cfg, out, traj = job.cfg, job.out, job.trajectory
    engine = create_engine(cfg.engine, job.spec, job.camera.engine_intrinsics, cfg.settings(),
                           **({"variant": cfg.variant} if cfg.engine == "mitsuba" else {}))
    try:
        writer = SequenceWriter(out, traj.intrinsics, cfg.max_depth, _meta(job, engine), distortion=job.camera.lens)
        if cfg.export_mesh:
            export_glb(job.spec, out / "scene.glb")
        seconds: list[float] = []
        n = len(traj)
        done = {i for i in range(n) if writer.frame_done(i)} if job.resume else set()
        if not quiet:   # the start-up (world, textures, engine) is done: say so before the first frame's sync
            print(f"[render] {engine.name} ready: rendering {n - len(done)} of {n} frames", file=sys.stderr, flush=True)
        for i in range(n):
            record = writer.record_for(i, traj.poses[i], float(traj.timestamps[i]))
            record.extra.update(job.camera.frame_record(float(traj.timestamps[i])))
            if i in done:
                writer.add_existing(record)
                continue
            t0 = time.perf_counter()
            raw = engine.render(traj.poses[i])
            rgb, depth, valid = finish_frame(raw.rgb_linear, raw.depth_planar, job, i)
            writer.write_frame(record, rgb, depth, valid)
            seconds.append(time.perf_counter() - t0)
            if not quiet:
                _progress(n, i + 1, seconds)
        writer.finish()
    finally:
        engine.close()

