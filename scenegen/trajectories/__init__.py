"""UAV trajectories (orbit, forward, flyover) over a SceneSpec: smooth, jittered, collision-free.

``make_trajectory`` is the one entry point. It samples the continuous plan at the frame instants (and
at shutter open/close for motion blur), adds smooth gimbal jitter, and checks the clearance on every
sample; an impossible request is a UserError, never a rendered collision.
"""

from __future__ import annotations

import numpy as np

from scenegen.camera import Intrinsics
from scenegen.errors import UserError
from scenegen.spec import SceneSpec
from scenegen.trajectories.clearance import clearance_along
from scenegen.trajectories.config import FlightConfig
from scenegen.trajectories.path import camera_rotation, jitter, poses_from, smooth_profile
from scenegen.trajectories.planners import PLANNERS
from scenegen.trajectory_types import Trajectory

TRAJECTORY_KINDS = tuple(PLANNERS)
_SALT = {"orbit": 101, "forward": 202, "flyover": 303}
_BANK_SALT = 404


MAX_ATTEMPTS = 12


def _plan_with_retries(kind, rng, spec, cfg, probe):
    """Redraw the flight's parameters when a draw hits the world (a tower beside the orbit, a hill under
    the survey); refuse only when no draw within the configured ranges works."""
    last_error = None
    for _ in range(MAX_ATTEMPTS):
        try:
            return PLANNERS[kind](rng, spec, cfg, probe)
        except UserError as exc:
            last_error = exc
    raise last_error


def _bank(seed: int, kind: str, cfg: FlightConfig, duration_s: float):
    """The flight's roll in radians as a function of time: a smooth profile within cfg.roll_deg. It draws from
    its own generator, so a level flight (the default [0, 0]) keeps every pose of earlier renders."""
    lo, hi = np.radians(cfg.roll_deg)
    if lo == hi:
        return lambda t: np.full(np.shape(np.atleast_1d(t)), lo)
    return smooth_profile(np.random.default_rng([int(seed), _SALT[kind], _BANK_SALT]), duration_s, lo, hi)


def make_trajectory(kind: str, spec: SceneSpec, intr: Intrinsics, frames: int, seed: int,
                    cfg: FlightConfig | None = None) -> Trajectory:
    """A trajectory of `frames` poses of kind orbit | forward | flyover over the world `spec`."""
    cfg = cfg or FlightConfig()
    if kind not in PLANNERS:
        raise UserError(f"unknown trajectory {kind!r}; choose one of {', '.join(TRAJECTORY_KINDS)}")
    if frames < 1:
        raise UserError(f"--frames must be at least 1, got {frames}")
    rng = np.random.default_rng([int(seed), _SALT[kind]])
    times = np.arange(frames, dtype=np.float64) / cfg.fps
    # Plan on the frame instants plus the shutter instants so the clearance covers the blur too.
    probe = np.concatenate([times, times + 0.5 / cfg.fps, np.maximum(times - 0.5 / cfg.fps, 0.0)])
    plan = _plan_with_retries(kind, rng, spec, cfg, probe)
    wobble = jitter(rng, np.radians(cfg.jitter_deg))
    bank = _bank(seed, kind, cfg, float(times.max()) + 1.0)

    def poses_at(t):
        yaw, pitch = plan.angles(t)
        dj = wobble(t)
        # camera_rotation's roll lowers the image's right edge; a bank raises it
        rot = camera_rotation(yaw + dj[:, 0], np.clip(pitch + dj[:, 1], -np.pi / 2, np.pi / 2), dj[:, 2] - bank(t))
        return poses_from(plan.position(t), rot)

    poses = poses_at(times)
    half = 0.5 * plan.shutter / cfg.fps
    shutter_poses = np.stack([poses_at(times - half), poses_at(times + half)], axis=1) if plan.shutter > 0 else None
    lowest = float(np.min(clearance_along(spec, poses[:, :3, 3], cfg.clearance_radius_m)))
    if lowest < cfg.clearance_m - 1e-6:  # the planners guarantee this; a failure here is a bug, not input
        raise AssertionError(f"{kind} trajectory violates clearance: {lowest:.2f} m < {cfg.clearance_m} m")
    return Trajectory(kind=kind, intrinsics=intr, poses=poses, timestamps=times, fps=cfg.fps,
                      shutter=plan.shutter, shutter_poses=shutter_poses,
                      settings={"seed": int(seed), **plan.settings, "min_clearance_m": lowest})
