"""`scenegen gt-real` on a small subset of the shipped lewis photos, and the geometry it rests on."""

import json
import math
import shutil

import numpy as np
import pytest

from eval.geo import (
    chain_similarity,
    fit_horizontal_similarity,
    fit_plane_robust,
    fit_similarity,
    fit_similarity_robust,
    geodetic_to_enu,
    rotation_about,
    rotation_between,
)
from eval.gps_alignment import align_to_gps, gps_consistent
from eval.gt_real_options import GtRealOptions, check_options
from eval.sparse_depth import project_points, splat_sparse_depth
from scenegen.camera import Intrinsics, look_at
from scenegen.errors import UserError
from tests.paths import LEWIS_IMAGES

LEWIS = LEWIS_IMAGES
# One unbroken run of the lewis flight (frames 4074-4092, see the gaps in frames.tsv).
RUN = ["img_4074.jpg", "img_4078.jpg", "img_4080.jpg", "img_4082.jpg", "img_4084.jpg", "img_4086.jpg",
       "img_4090.jpg", "img_4092.jpg"]


def test_similarity_fit_recovers_transform():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(10, 3))
    angle = 0.7
    R = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    dst = 3.5 * src @ R.T + [1, 2, 3]
    s, R2, t = fit_similarity(src, dst)
    assert s == pytest.approx(3.5) and np.allclose(R2, R) and np.allclose(t, [1, 2, 3])


def _turn(axis, angle):
    """Rotation matrix about a unit axis (Rodrigues)."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def test_robust_similarity_ignores_a_displaced_third():
    rng = np.random.default_rng(1)
    src = rng.uniform(-50, 50, size=(30, 3))
    R = _turn([0.2, -0.3, 1.0], 0.8)
    dst = 7.0 * src @ R.T + [10, -20, 5] + rng.normal(0, 0.5, size=src.shape)
    dst[:10] += [60.0, -40.0, 30.0]                 # a misregistered part of the model
    s, R2, _, inliers = fit_similarity_robust(src, dst, gate=4.0, sigma=(1.0, 1.0, 1.0), seed=0)
    assert not inliers[:10].any() and inliers[10:].all()
    assert s == pytest.approx(7.0, rel=1e-2) and np.allclose(R2, R, atol=1e-2)
    assert fit_similarity_robust(src, dst, 4.0, seed=0)[0] == s       # seeded: the same fit again


def test_plane_fit_ignores_trees_and_levelling_rotations():
    rng = np.random.default_rng(2)
    ground = np.c_[rng.uniform(-100, 100, size=(400, 2)), rng.normal(0, 0.3, 400)]
    trees = np.c_[rng.uniform(-100, 100, size=(150, 2)), rng.uniform(5, 25, 150)]
    tilt = _turn([1.0, 0.5, 0.0], math.radians(12))
    normal, centre, inliers = fit_plane_robust(np.r_[ground, trees] @ tilt.T, threshold=1.0, seed=0)
    assert inliers[:400].mean() > 0.98 and inliers[400:].mean() < 0.05
    assert math.degrees(math.acos(normal @ tilt[:, 2])) < 0.5
    level = rotation_between(normal, [0, 0, 1])
    assert np.allclose(level @ normal, [0, 0, 1]) and np.isclose(np.linalg.det(level), 1.0)
    about = rotation_about(level, centre)
    assert np.allclose(about[1] @ centre + about[2], centre)       # the pivot stays put
    s, R, t = chain_similarity((2.0, tilt, np.ones(3)), about)
    x = rng.normal(size=3)
    assert np.allclose(s * R @ x + t, about[1] @ (2.0 * tilt @ x + 1.0) + about[2])


def test_horizontal_similarity_turns_about_z_only():
    rng = np.random.default_rng(3)
    src = rng.uniform(-50, 50, size=(20, 3))
    R = _turn([0, 0, 1], -0.6)
    dst = 1.5 * src @ R.T + [3, 4, 5]
    dst[:, 2] += rng.normal(0, 20, 20)          # altitude is noise: only its mean may matter
    s, R2, t = fit_horizontal_similarity(src, dst)
    assert s == pytest.approx(1.5) and np.allclose(R2, R) and np.allclose(R2[2], [0, 0, 1])
    assert t[:2] == pytest.approx([3, 4]) and t[2] == pytest.approx(np.mean(dst[:, 2] - 1.5 * src[:, 2]))


def _flight(rng, n=40):
    """A level flight 60 m over flat ground: camera centres, ground points with some trees (metric, Z up)."""
    track = np.c_[np.linspace(-80, 80, n), 30 * np.sin(np.linspace(0, 3, n)), np.full(n, 60.0)]
    ground = np.c_[rng.uniform(-150, 150, size=(3000, 2)), rng.normal(0, 0.2, 3000)]
    trees = np.c_[rng.uniform(-150, 150, size=(500, 2)), rng.uniform(3, 20, 500)]
    return track, np.r_[ground, trees]


def test_alignment_levels_a_model_against_a_drifting_altimeter():
    # GPS: east / north good to 2 m, altitude drifting 100 m through the flight (caliterra's camera); the model
    # is the true flight in an arbitrary similarity frame. The written world must be level and metric.
    rng = np.random.default_rng(4)
    track, points = _flight(rng)
    enu = track + np.c_[rng.normal(0, 2, size=(len(track), 2)), np.linspace(0, 100, len(track))]
    R = _turn([0.3, 1.0, 0.2], 2.0)
    centres, model_points = 0.1 * track @ R.T + 4.0, 0.1 * points @ R.T + 4.0
    opts = GtRealOptions()
    (s, R2, t), consistent, ground = align_to_gps(dict(enumerate(centres)), dict(enumerate(enu)), model_points, opts)
    assert ground["levelled"] and ground["tilt_from_gps_up_deg"] > 20      # GPS up is far off; levelled anyway
    assert len(consistent) == len(track)                                      # the drift rejects no frame
    world = s * model_points @ R2.T + t
    assert np.median(np.abs(world[:3000, 2] - np.median(world[:3000, 2]))) < 0.3     # flat ground is level
    assert s == pytest.approx(10.0, rel=0.02)
    assert np.abs(s * centres @ R2.T + t - track)[:, :2].max() < 10


def test_alignment_leaves_out_frames_registered_far_from_their_gps():
    rng = np.random.default_rng(5)
    track, points = _flight(rng)
    enu = track + rng.normal(0, 2, size=track.shape)
    centres = track.copy()
    centres[30:36] += [40.0, -50.0, 30.0]          # a folded part of the model
    _, consistent, _ = align_to_gps(dict(enumerate(centres)), dict(enumerate(enu)), points, GtRealOptions())
    assert consistent == set(range(30)) | set(range(36, 40))
    inliers, (sigma_h, sigma_v) = gps_consistent(centres, enu, GtRealOptions(), np.arange(40) < 30)
    assert not inliers[30:36].any() and sigma_h == 5.0 and sigma_v == 10.0   # floors: the noise is smaller


def test_bad_options_are_one_sentence():
    for bad in ({"level": "sky"}, {"gps_sigma_vertical": 0.0}, {"init_attempts": 0}, {"seed": -2},
                {"min_triangulation_angle": -1.0}, {"min_triangulation_angle": 90.0}):
        with pytest.raises(UserError):
            check_options(GtRealOptions(**bad))


def test_points_seen_from_too_short_a_baseline_are_dropped():
    """Two cameras 10 m apart: a point 100 m away is seen at 2 atan(5 / 100) = 5.7 degrees, one 1 km away at 0.57."""
    from types import SimpleNamespace

    from eval.sfm_mapping import kept_points, triangulation_angle_deg

    centres = [np.array([0.0, 0.0, 0.0]), np.array([10.0, 0.0, 0.0]), np.array([5.0, 0.0, 0.0])]
    assert triangulation_angle_deg(np.array([5.0, 0.0, 100.0]), centres) == pytest.approx(
        np.degrees(2 * np.arctan(5.0 / 100.0)))
    track = SimpleNamespace(length=lambda: 3, elements=[SimpleNamespace(image_id=i) for i in (1, 2, 3)])
    points = {7: SimpleNamespace(xyz=np.array([5.0, 0.0, 100.0]), error=0.5, track=track),
              8: SimpleNamespace(xyz=np.array([5.0, 0.0, 1000.0]), error=0.5, track=track)}
    images = {i + 1: SimpleNamespace(has_pose=True, projection_center=lambda c=c: c) for i, c in enumerate(centres)}
    recon = SimpleNamespace(points3D=points, images=images)
    assert kept_points(recon, GtRealOptions())[0] == [7, 8]
    ids, xyz = kept_points(recon, GtRealOptions(min_triangulation_angle=2.0))
    assert ids == [7] and xyz.tolist() == [[5.0, 0.0, 100.0]]


def test_enu_of_small_offsets():
    # 0.001 degree of latitude is ~111 m north; 10 m of altitude is 10 m up.
    enu = geodetic_to_enu([41.0, 41.001, 41.0], [-81.0, -81.0, -81.0], [200.0, 200.0, 210.0])
    assert enu[0] == pytest.approx([0, 0, 0], abs=1e-6)
    assert enu[1][1] == pytest.approx(111.03, abs=0.1) and abs(enu[1][0]) < 1e-3
    assert enu[2][2] == pytest.approx(10.0, abs=1e-3)


def test_splat_keeps_nearest_and_masks_far():
    intr = Intrinsics.from_fov(90.0, 5, 5)
    pose = look_at([0, 0, 0], [0, 0, 1], up=[0, -1, 0])
    pts = np.array([[0, 0, 10.0], [0, 0, 5.0], [0, 0, 200.0], [0, 0, -5.0]])
    u, v, z = project_points(pts, pose, intr)
    assert u[0] == pytest.approx(2.0) and v[0] == pytest.approx(2.0)
    depth, mask = splat_sparse_depth(u, v, z, 5, 5, max_depth=100.0)
    assert mask.sum() == 1 and depth[2, 2] == pytest.approx(5.0) and depth[0, 0] == 100.0


@pytest.fixture(scope="module")
def lewis_small(tmp_path_factory):
    if not LEWIS.is_dir():
        pytest.skip(f"the shipped real photos are not at {LEWIS}")
    from eval.real_fixture import make_real_sequence

    return make_real_sequence([LEWIS / n for n in RUN], tmp_path_factory.mktemp("real") / "lewis8", 640, 715.5)


@pytest.fixture(scope="module")
def lewis_pristine(tmp_path_factory):
    """The same photos as lewis_small, never written to by gt-real (each run works on a copy)."""
    if not LEWIS.is_dir():
        pytest.skip(f"the shipped real photos are not at {LEWIS}")
    from eval.real_fixture import make_real_sequence

    return make_real_sequence([LEWIS / n for n in RUN], tmp_path_factory.mktemp("real") / "pristine", 640, 715.5)


def _gt_real_result(folder):
    """What a gt-real run wrote: statistics (less the run time), cameras.json, and every depth map and mask."""
    from render.sequence import read_sequence

    stats = json.loads((folder / "gt_real.json").read_text())
    stats.pop("seconds")
    seq = read_sequence(folder)
    maps = [(seq.depth(i), seq.mask(i)) for i, f in enumerate(seq.frames) if f.depth is not None]
    return stats, (folder / "cameras.json").read_text(), maps


@pytest.mark.slow
def test_gt_real_twice_gives_identical_results(lewis_pristine, tmp_path):
    from scenegen.cli import main

    results = []
    for run in ("first", "second"):
        shutil.copytree(lewis_pristine, tmp_path / run)
        assert main(["gt-real", str(tmp_path / run), "--matching", "exhaustive"]) == 0
        results.append(_gt_real_result(tmp_path / run))
    (stats_a, cameras_a, maps_a), (stats_b, cameras_b, maps_b) = results
    assert stats_a["registered_frames"] >= 6 and stats_a["gps_prior"] and stats_a["mapping_attempts"]
    assert stats_a == stats_b and cameras_a == cameras_b and len(maps_a) == len(maps_b)
    for (depth_a, mask_a), (depth_b, mask_b) in zip(maps_a, maps_b):
        assert np.array_equal(mask_a, mask_b) and np.array_equal(depth_a, depth_b)


@pytest.mark.slow
def test_gt_real_registers_and_writes_consistent_sparse_depth(lewis_small):
    from render.sequence import read_sequence
    from scenegen.cli import main

    assert main(["gt-real", str(lewis_small), "--matching", "exhaustive"]) == 0
    stats = json.loads((lewis_small / "gt_real.json").read_text())
    seq = read_sequence(lewis_small)
    assert stats["registered_frames"] >= 6 and stats["points3D_kept"] > 300
    assert stats["mean_reprojection_error_px"] < 1.5
    # Our K, our (GPS-aligned) poses and our projection reproduce COLMAP's keypoints.
    assert stats["projected_reprojection_error_px"] < 1.5
    assert stats["metric_scale"] and stats["gps"]["residual_rms_m"] < 15.0
    registered = [i for i, f in enumerate(seq.frames) if f.depth is not None]
    assert len(registered) == stats["registered_frames"]
    for i in registered:
        depth, mask = seq.depth(i), seq.mask(i)
        assert depth.shape == (seq.intrinsics.height, seq.intrinsics.width) and mask.sum() > 50
        assert np.all(depth[mask] > 10) and np.all(depth[mask] < 1000)
    # Metric, Z up: the drone flies tens of metres above the points it sees (lewis: about 27 m).
    poses = seq.poses()
    pts_z = []
    for i in registered:
        d, m, pose = seq.depth(i), seq.mask(i), seq.frames[i].camera_to_world
        v, u = np.nonzero(m)
        rays = seq.intrinsics.pixel_rays()[v, u] * d[v, u][:, None]
        pts_z.append((rays @ pose[:3, :3].T + pose[:3, 3])[:, 2])
    height = poses[:, 2, 3].mean() - np.median(np.concatenate(pts_z))
    assert 10.0 < height < 200.0
    # The same 3-D points seen from two frames: depth maps agree through the poses.
    a, b = registered[0], registered[1]
    da, ma = seq.depth(a), seq.mask(a)
    v, u = np.nonzero(ma)
    world = (seq.intrinsics.pixel_rays()[v, u] * da[v, u][:, None]) @ poses[a][:3, :3].T + poses[a][:3, 3]
    ub, vb, zb = project_points(world, poses[b], seq.intrinsics)
    db, mb = seq.depth(b), seq.mask(b)
    inside = (np.rint(ub) >= 0) & (np.rint(ub) < db.shape[1]) & (np.rint(vb) >= 0) & (np.rint(vb) < db.shape[0])
    ui, vi, zi = np.rint(ub[inside]).astype(int), np.rint(vb[inside]).astype(int), zb[inside]
    hit = mb[vi, ui]
    assert hit.sum() > 20
    assert np.median(np.abs(db[vi, ui][hit] - zi[hit]) / zi[hit]) < 0.01


def test_gt_real_failure_leaves_sequence_untouched(tmp_path):
    from render.sequence import SequenceWriter
    from scenegen.cli import main

    intr = Intrinsics.from_fov(60.0, 64, 48)
    w = SequenceWriter(tmp_path / "flat", intr, None, {"kind": "real"})
    for i in range(3):   # featureless frames: nothing to match
        w.write_frame(w.record_for(i, None, float(i), with_depth=False), np.full((48, 64, 3), 128, np.uint8))
    w.finish()
    before = (tmp_path / "flat" / "cameras.json").read_bytes()
    assert main(["gt-real", str(tmp_path / "flat")]) == 2
    assert (tmp_path / "flat" / "cameras.json").read_bytes() == before
    assert not (tmp_path / "flat" / "gt_real.json").exists()
    assert not any(p.name.startswith(".gt-real-") for p in (tmp_path / "flat").iterdir())
