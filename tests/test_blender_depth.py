"""Cycles depth is exact: analytic planes per pixel, and a trimesh/embree ray cast of a hand-built world."""

import numpy as np
import pytest

pytest.importorskip("bpy")

from tests.handmade_scenes import boxes_on_terrain_spec, checker_texture, plane_spec  # noqa: E402
from tests.raycast import agreement, raycast_planar_depth  # noqa: E402
from render.blender.engine import CyclesEngine  # noqa: E402
from render.engine import RenderSettings  # noqa: E402
from scenegen.camera import Intrinsics, look_at  # noqa: E402

pytestmark = pytest.mark.blender
FAST = RenderSettings(samples=1, max_bounces=1, denoise=False, texture_size=32)


def analytic_plane_depth(intr: Intrinsics, pose: np.ndarray, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Planar depth of the plane n.(x - p) = 0 through every pixel centre; (H, W), inf where it misses."""
    dirs = intr.pixel_rays() @ pose[:3, :3].T                     # world directions with camera z = 1
    denom = dirs @ normal
    t = (normal @ (point - pose[:3, 3])) / np.where(np.abs(denom) > 1e-12, denom, np.nan)
    return np.where(t > 0, t, np.inf)                             # t is the planar depth (camera z = 1)


def render_depth(spec, intr, pose):
    with CyclesEngine(spec, intr, FAST, bake_texture=checker_texture) as engine:
        frame = engine.render(pose)
    assert frame.rgb_linear.shape == (intr.height, intr.width, 3)
    return frame.depth_planar


CASES = {
    # A plane facing the camera square on, centred principal point.
    "fronto-parallel": dict(intr=Intrinsics.from_fov(70.0, 64, 48), eye=[3.0, -4.0, 40.0],
                            target=[5.0, 2.0, 0.0], tilt_deg=0.0, tilt_towards_deg=0.0, distance=37.0),
    # Tilted 40 degrees (depth changing along both image axes), non-square image, off-centre principal point, non-square pixels.
    "tilted-offcentre": dict(intr=Intrinsics(60.0, 72.0, 21.3, 26.8, 48, 40), eye=[-10.0, 6.0, 25.0],
                             target=[0.0, 0.0, 0.0], tilt_deg=40.0, tilt_towards_deg=60.0, distance=30.0),
    # Tilted the other way, wide image, principal point left and above the centre.
    "tilted-wide": dict(intr=Intrinsics(80.0, 80.0, 40.0, 15.5, 96, 40), eye=[20.0, 20.0, 60.0],
                        target=[0.0, 5.0, 0.0], tilt_deg=35.0, tilt_towards_deg=-120.0, distance=45.0),
}


def plane_case(c: dict):
    """(intr, pose, point, normal): a plane c["distance"] ahead, its normal tilted from the view axis
    by tilt_deg towards the image direction tilt_towards_deg (0 = +x right, 90 = +y down)."""
    intr, pose = c["intr"], look_at(c["eye"], c["target"])
    right, down, forward = pose[:3, 0], pose[:3, 1], pose[:3, 2]
    tilt, towards = np.radians(c["tilt_deg"]), np.radians(c["tilt_towards_deg"])
    in_image = np.cos(towards) * right + np.sin(towards) * down
    normal = -(np.cos(tilt) * forward + np.sin(tilt) * in_image)   # facing the camera
    return intr, pose, pose[:3, 3] + c["distance"] * forward, normal


@pytest.mark.parametrize("case", sorted(CASES))
def test_plane_depth_matches_the_analytic_depth_per_pixel(case):
    intr, pose, point, normal = plane_case(CASES[case])
    expected = analytic_plane_depth(intr, pose, point, normal)
    assert np.isfinite(expected).all()
    depth = render_depth(plane_spec(point, normal), intr, pose)
    rel = np.abs(depth - expected) / expected
    print(f"{case}: worst relative depth error {rel.max():.1e}")
    assert rel.max() < 1e-4, f"{case}: worst relative depth error {rel.max():.2e} at {np.unravel_index(rel.argmax(), rel.shape)}"


def test_a_wrong_principal_point_would_fail_the_analytic_check():
    """The tolerance is tight enough to catch a half-pixel convention slip (corner vs centre origin)."""
    intr, pose, point, normal = plane_case(CASES["tilted-offcentre"])
    right_depth = analytic_plane_depth(intr, pose, point, normal)
    for du, dv in [(0.5, 0.0), (0.0, 0.5)]:
        shifted = Intrinsics(intr.fx, intr.fy, intr.cx + du, intr.cy + dv, intr.width, intr.height)
        slipped_depth = analytic_plane_depth(shifted, pose, point, normal)
        assert (np.abs(slipped_depth - right_depth) / right_depth).max() > 1e-3


def assert_depth_agrees_with_ray_cast(spec, intr, pose, label):
    """Cycles depth vs an embree ray cast of spec.merged_mesh(): >= 99 % of valid pixels within 1 cm / 0.1 %."""
    depth = render_depth(spec, intr, pose)
    oracle = raycast_planar_depth(spec.merged_mesh(), intr, pose)
    valid = np.isfinite(oracle) & (oracle < 100.0)
    assert valid.mean() > 0.3, f"{label}: the view shows too little surface to test"
    with np.errstate(invalid="ignore"):   # inf - inf where both miss
        fraction = agreement(depth, oracle, valid)
        differ = valid & ~((np.abs(depth - oracle) <= 0.01) | (np.abs(depth - oracle) <= 1e-3 * oracle))
    hit_mismatch = int((np.isfinite(depth) != np.isfinite(oracle)).sum())
    print(f"{label}: {fraction:.4%} of {valid.sum()} valid pixels agree; {differ.sum()} differ "
          f"(rays grazing silhouette edges), {hit_mismatch} hit/miss mismatches")
    assert fraction >= 0.99


def test_depth_agrees_with_an_embree_ray_cast_of_a_handmade_world():
    spec = boxes_on_terrain_spec(seed=3)
    intr = Intrinsics(70.0, 70.0, 47.0, 33.5, 96, 64)
    assert_depth_agrees_with_ray_cast(spec, intr, look_at([70.0, -50.0, 45.0], [0.0, 5.0, 0.0]), "boxes on terrain")


@pytest.mark.parametrize("kind, trajectory, landscape", [("rural", "orbit", None), ("urban", "forward", None),
                                                         ("rural", "orbit", "construction")])
def test_depth_agrees_with_an_embree_ray_cast_of_a_generated_world(kind, trajectory, landscape):
    from scenegen.trajectories import make_trajectory
    from scenegen.worlds import build_world
    from scenegen.worlds.config import single_landscape

    spec = build_world(kind, 1, single_landscape(landscape) if landscape else None)
    intr = Intrinsics.from_fov(70.0, 96, 64)
    pose = make_trajectory(trajectory, spec, intr, 3, 1).poses[2]
    assert_depth_agrees_with_ray_cast(spec, intr, pose, f"{kind} {trajectory} {landscape or ''}")


def test_silhouettes_are_antialiased_in_rgb_but_depth_is_the_pixel_centre_hit():
    """The box filter averages RGB over the pixel; the depth sample is the ray through the pixel centre."""
    from scenegen.spec import Sky, Sun
    from tests.handmade_scenes import quad

    corners = np.array([[-5.0, -5.0, 0.0], [5.0, -4.0, 0.0], [4.0, 5.0, 0.0], [-5.0, 5.0, 0.0]])  # convex, slanted
    spec = plane_spec(np.zeros(3), np.array([0.0, 0.0, 1.0]))
    spec.objects = [quad("slanted", corners)]
    spec.sky, spec.sun = Sky(kind="overcast", strength=0.0), Sun(elevation_deg=90.0, strength=3.0)
    intr = Intrinsics.from_fov(60.0, 48, 36)
    pose = look_at([0.3, -0.2, 12.0], [0.3, -0.199, 0.0])
    white = lambda material, size: np.ones((size, size, 3), np.float32)  # noqa: E731
    with CyclesEngine(spec, intr, RenderSettings(samples=32, denoise=False, texture_size=8), bake_texture=white) as e:
        frame = e.render(pose)

    # Where does each pixel-centre ray meet z = 0, and is that inside the quad?
    dirs = intr.pixel_rays() @ pose[:3, :3].T
    hit = pose[:3, 3] + dirs * (-pose[2, 3] / dirs[..., 2:3])
    edges = np.roll(corners, -1, axis=0) - corners
    to_hit = hit[..., None, :2] - corners[:, :2]
    inside = np.all(edges[:, 0] * to_hit[..., 1] - edges[:, 1] * to_hit[..., 0] > 0, axis=-1)

    np.testing.assert_array_equal(np.isfinite(frame.depth_planar), inside)
    brightness = frame.rgb_linear.mean(-1)
    partial = (brightness > 0.05 * brightness.max()) & (brightness < 0.95 * brightness.max())
    assert partial.sum() > 40            # about one partly covered pixel per pixel of outline
