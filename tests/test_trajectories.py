"""Trajectories: smooth, inside the world, clear of everything beneath, deterministic, refused when impossible."""

import numpy as np
import pytest

from scenegen.camera import Intrinsics
from scenegen.errors import UserError
from scenegen.trajectories import TRAJECTORY_KINDS, make_trajectory
from scenegen.trajectories.config import FlightConfig
from scenegen.trajectories.path import camera_rotation
from tests.synthetic_world import box_world

INTR = Intrinsics.from_fov(70.0, 64, 48)


@pytest.fixture(scope="module")
def world():
    return box_world()


@pytest.mark.parametrize("kind", TRAJECTORY_KINDS)
def test_poses_are_rigid_and_smooth(world, kind):
    traj = make_trajectory(kind, world, INTR, 60, seed=3)
    R = traj.poses[:, :3, :3]
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(R), 1.0)
    step = np.linalg.norm(np.diff(traj.positions, axis=0), axis=1)
    assert step.min() > 0.1 and step.max() < 2.0            # overlapping frames, a few m/s at 10 fps
    # Acceleration bounded: no kinks (second differences small next to the steps).
    assert np.abs(np.diff(traj.positions, 2, axis=0)).max() < 0.5
    angle = np.degrees(np.arccos(np.clip((np.trace(np.swapaxes(R[:-1], 1, 2) @ R[1:], axis1=1, axis2=2) - 1) / 2, -1, 1)))
    assert angle.max() < 15.0                                 # sharp turns, but no jumps between frames


@pytest.mark.parametrize("kind", TRAJECTORY_KINDS)
def test_deterministic_and_seed_dependent(world, kind):
    a = make_trajectory(kind, world, INTR, 20, seed=5)
    b = make_trajectory(kind, world, INTR, 20, seed=5)
    c = make_trajectory(kind, world, INTR, 20, seed=6)
    assert np.array_equal(a.poses, b.poses)
    assert not np.allclose(a.poses, c.poses)


@pytest.mark.parametrize("kind", TRAJECTORY_KINDS)
def test_a_bank_turns_the_image_about_its_axis_and_nothing_else(world, kind):
    from eval.match.envelope import bank_deg

    level = make_trajectory(kind, world, INTR, 40, seed=5)
    banked = make_trajectory(kind, world, INTR, 40, seed=5, cfg=FlightConfig(roll_deg=[4.0, 12.0]))
    assert np.array_equal(level.poses[:, :3, 3], banked.poses[:, :3, 3])        # same flight, same draws
    assert np.allclose(level.poses[:, :3, 2], banked.poses[:, :3, 2], atol=1e-12)   # same optical axis
    jitter = FlightConfig().jitter_deg
    level_bank, bank = bank_deg(level.poses), bank_deg(banked.poses)
    looking = np.isfinite(bank)                              # flyovers near nadir have no bank to measure
    assert np.all(np.abs(level_bank[looking]) <= jitter + 1e-9)
    assert np.all((bank[looking] > 4.0 - jitter - 1e-9) & (bank[looking] < 12.0 + jitter + 1e-9))
    if looking.sum() > 2:
        assert np.ptp(bank[looking]) > 0.05                  # a smooth profile, not one fixed angle
        assert np.abs(np.diff(bank[looking])).max() < 1.0    # and smooth between frames at 10 fps


def test_a_level_range_keeps_the_fingerprint_of_earlier_renders():
    from render.config import RenderConfig

    level = RenderConfig(scene="rural", trajectory="orbit").fingerprint()
    assert RenderConfig(scene="rural", trajectory="orbit", flight=FlightConfig(roll_deg=[0.0, 0.0])).fingerprint() == level
    assert RenderConfig(scene="rural", trajectory="orbit", flight=FlightConfig(roll_deg=[-5.0, 5.0])).fingerprint() != level


def test_view_directions(world):
    orbit = make_trajectory("orbit", world, INTR, 30, seed=1)
    target = np.array(orbit.settings["target"])
    to_target = target - orbit.positions
    to_target /= np.linalg.norm(to_target, axis=1, keepdims=True)
    assert np.degrees(np.arccos(np.clip((orbit.poses[:, :3, 2] * to_target).sum(1), -1, 1))).max() < 2.0
    fly = make_trajectory("flyover", world, INTR, 30, seed=1)
    assert (fly.poses[:, 2, 2] < -np.cos(np.radians(20))).all()     # optical axis within ~15° of nadir
    fwd = make_trajectory("forward", world, INTR, 30, seed=1)
    assert fwd.shutter > 0 and fwd.shutter_poses.shape == (30, 2, 4, 4)
    pitch = np.degrees(np.arcsin(-fwd.poses[:, 2, 2]))
    assert 25 < pitch.min() and pitch.max() < 60


def test_forward_turns_sharply(world):
    fwd = make_trajectory("forward", world, INTR, 200, seed=2)
    heading = np.unwrap(np.arctan2(fwd.poses[:, 0, 2], fwd.poses[:, 1, 2]))
    yaw_rate = np.degrees(np.abs(np.diff(heading))) * fwd.fps
    assert yaw_rate.max() > 30.0                               # degrees per second at a street corner


def test_impossible_clearance_is_refused(world):
    # Every circle of radius 55-58 m around the centre passes over the 60 m tower at (40, 40).
    cfg = FlightConfig(orbit_altitude_m=[20.0, 30.0], clearance_m=10.0, orbit_radius_m=[55.0, 58.0],
                       orbit_eccentricity=[0.0, 0.0])
    with pytest.raises(UserError, match="clearance"):
        make_trajectory("orbit", world, INTR, 100, seed=0, cfg=cfg)


def test_unknown_kind_and_bad_frames(world):
    with pytest.raises(UserError, match="unknown trajectory"):
        make_trajectory("spiral", world, INTR, 10, seed=0)
    with pytest.raises(UserError, match="frames"):
        make_trajectory("orbit", world, INTR, 0, seed=0)


def test_nadir_rotation_has_north_up():
    R = camera_rotation(np.array([0.0]), np.array([np.pi / 2]), np.array([0.0]))[0]
    assert np.allclose(R[:, 2], [0, 0, -1])        # looking down
    assert np.allclose(R[:, 0], [1, 0, 0])         # image right = east
    assert np.allclose(R[:, 1], [0, -1, 0])        # image down = south


@pytest.fixture(scope="module")
def generated_worlds():
    from scenegen.worlds import build_world

    return {(kind, seed): build_world(kind, seed) for kind in ("rural", "urban") for seed in (0, 1, 2)}


def _downward_clearance(mesh, positions, radius):
    """Independent of the HeightGrid: rays cast straight down from a disc around each camera."""
    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    offsets = np.concatenate([[[0, 0]], radius * np.stack([np.cos(angles), np.sin(angles)], 1)])
    origins = (positions[:, None, :2] + offsets[None]).reshape(-1, 2)
    origins = np.concatenate([origins, np.repeat(positions[:, 2], len(offsets))[:, None]], axis=1)
    dirs = np.tile([0.0, 0.0, -1.0], (len(origins), 1))
    locations, index_ray, _ = mesh.ray.intersects_location(origins, dirs, multiple_hits=False)
    gap = np.full(len(origins), np.inf)
    gap[index_ray] = origins[index_ray, 2] - locations[:, 2]
    # Something above the camera would be hit going up: check that too.
    up_hits = mesh.ray.intersects_any(origins, -dirs)
    return gap.reshape(len(positions), -1).min(axis=1), up_hits.reshape(len(positions), -1).any(axis=1)


@pytest.mark.parametrize("kind", ["rural", "urban"])
@pytest.mark.parametrize("traj_kind", TRAJECTORY_KINDS)
def test_clearance_on_generated_worlds(generated_worlds, kind, traj_kind):
    cfg = FlightConfig()
    for seed in (0, 1, 2):
        spec = generated_worlds[(kind, seed)]
        mesh = spec.merged_mesh()
        for traj_seed in (seed, seed + 10):
            traj = make_trajectory(traj_kind, spec, INTR, 120, seed=traj_seed, cfg=cfg)
            positions = traj.positions
            if traj.shutter_poses is not None:
                positions = np.concatenate([positions, traj.shutter_poses[:, :, :3, 3].reshape(-1, 3)])
            gap, overhead = _downward_clearance(mesh, positions, cfg.clearance_radius_m)
            assert gap.min() >= cfg.clearance_m - 1e-6, (kind, traj_kind, seed, gap.min())
            assert not overhead.any()


# ------------------------------------------------------------------ flight presets

def test_presets_set_the_ranges_and_explicit_keys_win():
    from scenegen.trajectories.presets import FLIGHT_PRESETS, apply_flight_preset

    assert apply_flight_preset(FlightConfig(), "default") == FlightConfig()
    oblique = apply_flight_preset(FlightConfig(), "oblique-photo")
    assert oblique.forward_altitude_m == FLIGHT_PRESETS["oblique-photo"]["forward_altitude_m"]
    mine = apply_flight_preset(FlightConfig(forward_altitude_m=[30.0, 35.0]), "oblique-photo")
    assert mine.forward_altitude_m == [30.0, 35.0] and mine.forward_pitch_deg == oblique.forward_pitch_deg
    with pytest.raises(UserError, match="unknown flight preset"):
        apply_flight_preset(FlightConfig(), "helicopter")


def _depth_percentiles(spec, traj, intr) -> np.ndarray:
    from render.raycast import cast_pixel_rays

    mesh = spec.merged_mesh()
    depths = [cast_pixel_rays(mesh, intr, traj.poses[i])[0] for i in range(0, len(traj), 5)]
    d = np.concatenate([x[np.isfinite(x)] for x in depths])
    return np.percentile(d, [5, 50, 95])


@pytest.mark.parametrize("kind", TRAJECTORY_KINDS)
def test_photo_presets_see_farther_than_the_default(world, kind):
    """On the flat box world the default flights see 10-100 m; the oblique photo preset's median depth is
    beyond 70 m (the real lewis photos: 122 m; towers stand in the way here) and its far end beyond 150 m; the nadir preset looks from
    60-110 m straight down."""
    from scenegen.trajectories.presets import apply_flight_preset

    intr = Intrinsics.from_fov(70.0, 48, 28)
    default = _depth_percentiles(world, make_trajectory(kind, world, intr, 20, seed=4), intr)
    oblique = _depth_percentiles(world, make_trajectory(kind, world, intr, 20, seed=4,
                                                        cfg=apply_flight_preset(FlightConfig(), "oblique-photo")), intr)
    assert default[1] < 100.0
    assert oblique[1] > 70.0 and oblique[2] > 150.0 and oblique[1] > default[1]
    if kind == "flyover":
        nadir = make_trajectory(kind, world, intr, 20, seed=4, cfg=apply_flight_preset(FlightConfig(), "nadir-photo"))
        assert (nadir.poses[:, 2, 2] < -np.cos(np.radians(5))).all()
        assert 55.0 < nadir.positions[:, 2].min() and nadir.positions[:, 2].max() < 120.0


def test_render_config_takes_the_preset():
    from render.config import RenderConfig

    cfg = RenderConfig(flight_preset="nadir-photo")
    assert cfg.flight.flyover_pitch_deg[0] >= 85.0
    with pytest.raises(UserError, match="flight preset"):
        RenderConfig(flight_preset="low")


def test_a_pitch_by_quantiles_draws_as_many_flights_between_each_two():
    from scenegen.trajectories.planners import _uniform

    rng = np.random.default_rng(0)
    pitches = np.array([_uniform(rng, [12.0, 28.0, 38.0]) for _ in range(4000)])
    assert pitches.min() >= 12.0 and pitches.max() <= 38.0
    assert abs(np.median(pitches) - 28.0) < 0.5 and abs(np.mean(pitches < 20.0) - 0.25) < 0.03
    five = np.array([_uniform(rng, [12.0, 26.0, 28.0, 33.0, 38.0]) for _ in range(4000)])
    assert abs(np.mean(five < 26.0) - 0.25) < 0.03 and abs(np.mean(five < 28.0) - 0.5) < 0.03
    pair, triple = np.random.default_rng(5), np.random.default_rng(5)
    _uniform(pair, [12.0, 38.0]), _uniform(triple, [12.0, 28.0, 38.0])
    assert pair.uniform() == triple.uniform()                 # one draw either way: what follows is unchanged
    assert _uniform(np.random.default_rng(1), [12.0, 38.0]) == np.random.default_rng(1).uniform(12.0, 38.0)


@pytest.mark.parametrize("kind", ["forward", "flyover"])
def test_flights_keep_a_pitch_given_by_quantiles(world, kind):
    key = f"{kind}_pitch_deg"
    cfg = FlightConfig(**{key: [20.0, 24.0, 60.0]})
    pitch = [make_trajectory(kind, world, INTR, 4, seed, cfg).settings["pitch_deg"] for seed in range(12)]
    assert all(20.0 <= p <= 60.0 for p in pitch) and sum(p <= 24.0 for p in pitch) >= 3
    with pytest.raises(ValueError, match="evenly spaced quantiles"):
        FlightConfig(**{key: [30.0, 20.0, 40.0]})
    with pytest.raises(ValueError, match=r"must be \[low, high\] in rising order"):
        FlightConfig(orbit_radius_m=[30.0, 40.0, 50.0])
