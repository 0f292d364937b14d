"""The Cycles engine contract, the sky and sun set-up, and the texture orientation, at tiny resolutions."""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from render.blender.engine import CyclesEngine  # noqa: E402
from render.engine import RenderSettings, create_engine  # noqa: E402
from scenegen.camera import Intrinsics, look_at  # noqa: E402
from scenegen.spec import Material, Sky, Sun  # noqa: E402
from tests.handmade_scenes import checker_texture, plane_spec, quad  # noqa: E402

pytestmark = pytest.mark.blender
INTR = Intrinsics.from_fov(60.0, 32, 24)
QUICK = RenderSettings(samples=4, max_bounces=1, denoise=False, texture_size=16)


def white(material: Material, size: int) -> np.ndarray:
    return np.ones((size, size, 3), np.float32)


def ground(sky: Sky = Sky(), sun: Sun = Sun()):
    spec = plane_spec(np.zeros(3), np.array([0.0, 0.0, 1.0]))
    spec.sky, spec.sun = sky, sun
    return spec


def test_engine_contract():
    spec = ground()
    with create_engine("cycles", spec, INTR, QUICK, bake_texture=checker_texture) as engine:
        assert engine.name == "cycles" and engine.version == bpy.app.version_string
        with pytest.raises(RuntimeError):
            CyclesEngine(spec, INTR, QUICK, bake_texture=checker_texture)   # bpy is global: one at a time
        frame = engine.render(look_at([0.0, -30.0, 10.0], [0.0, 30.0, 12.0]))  # half ground, half sky
        timing = engine.frame_timings[-1]
    assert frame.rgb_linear.shape == (24, 32, 3) and frame.rgb_linear.dtype == np.float32
    assert frame.depth_planar.shape == (24, 32) and frame.depth_planar.dtype == np.float32
    assert np.isposinf(frame.depth_planar[0]).all()                       # sky: +inf, not 1e10
    assert np.isfinite(frame.depth_planar[-1]).all()
    assert set(timing) >= {"sync", "trace", "write", "read", "total"}
    with pytest.raises(RuntimeError):
        engine.render(np.eye(4))                                          # closed


def test_overcast_sky_is_its_uniform_colour():
    sky = Sky(kind="overcast", strength=1.5, overcast_color=(0.5, 0.55, 0.6))
    with CyclesEngine(ground(sky), INTR, QUICK, bake_texture=white) as engine:
        frame = engine.render(look_at([0.0, 0.0, 10.0], [0.0, 0.001, 50.0]))   # straight up
    assert np.isposinf(frame.depth_planar).all()
    np.testing.assert_allclose(frame.rgb_linear.reshape(-1, 3).mean(0), 1.5 * np.array([0.5, 0.55, 0.6]), rtol=1e-3)


def test_clear_sky_is_brightest_towards_the_sun_azimuth():
    sun = Sun(azimuth_deg=70.0, elevation_deg=12.0)
    brightness = {}
    with CyclesEngine(ground(Sky(kind="clear"), sun), INTR, QUICK, bake_texture=white) as engine:
        for azimuth in (70.0, 160.0, 250.0, 340.0):
            a = np.radians(azimuth)
            target = np.array([np.sin(a), np.cos(a), 0.3]) * 100.0 + [0.0, 0.0, 10.0]
            brightness[azimuth] = engine.render(look_at([0.0, 0.0, 10.0], target)).rgb_linear.mean()
    assert max(brightness, key=brightness.get) == 70.0
    assert brightness[70.0] > 1.5 * brightness[250.0]


def test_sun_irradiance_follows_its_elevation():
    """A white plane lit by the sun alone: radiance ~ strength * sin(elevation) / pi."""
    dark_sky = Sky(kind="overcast", strength=0.0)
    radiance = {}
    for elevation in (30.0, 70.0):
        spec = ground(dark_sky, Sun(azimuth_deg=200.0, elevation_deg=elevation, strength=4.0))
        with CyclesEngine(spec, INTR, QUICK, bake_texture=white) as engine:
            radiance[elevation] = engine.render(look_at([0.0, 0.0, 20.0], [0.0, 0.001, 0.0])).rgb_linear.mean()
    assert radiance[30.0] / radiance[70.0] == pytest.approx(np.sin(np.radians(30)) / np.sin(np.radians(70)), rel=0.1)
    assert radiance[70.0] == pytest.approx(4.0 * np.sin(np.radians(70)) * 0.98 / np.pi, rel=0.15)  # sun colour ~0.98


def test_texture_row_zero_is_v_zero():
    """scenegen.textures puts v = 0 in row 0; the quad's v = 0 edge is at world y < 0 (image bottom here)."""
    def halves(material: Material, size: int) -> np.ndarray:
        tex = np.zeros((size, size, 3), np.float32)
        tex[: size // 2, :, 1] = 1.0       # rows with v < 0.5: green
        tex[size // 2:, :, 0] = 1.0        # rows with v > 0.5: red
        return tex

    spec = plane_spec(np.zeros(3), np.array([0.0, 0.0, 1.0]))
    corners = np.array([[-10.0, -10.0, 0.0], [10.0, -10.0, 0.0], [10.0, 10.0, 0.0], [-10.0, 10.0, 0.0]])
    spec.objects = [quad("tile", corners, tiles=1.0)]                    # u along +x, v along +y
    spec.sun = Sun(elevation_deg=90.0)
    with CyclesEngine(spec, INTR, QUICK, bake_texture=halves) as engine:
        # Nadir view with image up = world +y: the quad's v runs with world y, i.e. up the image.
        pose = look_at([0.0, 0.0, 12.0], [0.0, 0.0, 0.0], up=(0.0, 1.0, 0.0))
        rgb = engine.render(pose).rgb_linear
    top, bottom = rgb[2:8, 12:20].mean((0, 1)), rgb[16:22, 12:20].mean((0, 1))
    assert top[0] > 3 * top[1] and bottom[1] > 3 * bottom[0]


def test_same_scene_and_pose_render_identically_in_two_engines():
    from tests.handmade_scenes import boxes_on_terrain_spec

    spec = boxes_on_terrain_spec(seed=2)
    pose = look_at([50.0, -40.0, 35.0], [0.0, 0.0, 0.0])
    settings = RenderSettings(samples=2, max_bounces=1, denoise=True, texture_size=16)
    frames = []
    for _ in range(2):
        with CyclesEngine(spec, INTR, settings, bake_texture=checker_texture) as engine:
            frames.append(engine.render(pose))
    assert np.array_equal(frames[0].depth_planar, frames[1].depth_planar)
    assert np.array_equal(frames[0].rgb_linear, frames[1].rgb_linear)


def test_faceted_meshes_with_shared_vertices_render_as_their_unshared_form():
    """Leaf clusters keep their vertices shared and their UVs per face corner (scenegen.spec.MeshObject.uv_faces):
    Cycles must render them exactly as the same facets with a vertex per corner, textured, with shading normals
    and without (then flat)."""
    import dataclasses

    from scenegen.spec import MeshObject
    from scenegen.worlds.parts import faceted
    from scenegen.worlds.shapes import icosphere_template, lumpy_spheres

    rng = np.random.default_rng(3)
    rounded = lumpy_spheres(rng, [[-2.5, 0.0, 3.0], [2.5, 1.0, 2.5]], [[2.0, 2.0, 1.6], [1.5, 1.5, 1.5]], 0.7)
    v, f = icosphere_template(1)
    flat = faceted(v * 1.8 + [0.0, 4.0, 2.0], f, 0.5, share_vertices=True)
    assert rounded.uv_faces is not None and flat.uv_faces is not None and flat.normals is None
    objects = [MeshObject(f"cluster_{i}", "trees", "roof", p.vertices, p.faces, p.uvs, p.weights, p.normals,
                          p.uv_faces) for i, p in enumerate((rounded, flat))]
    base = ground()
    shared = dataclasses.replace(base, objects=base.objects + objects)
    unshared = dataclasses.replace(base, objects=base.objects + [o.unshared() for o in objects])
    assert len(unshared.objects[-1].vertices) == 3 * len(objects[-1].faces) > 2 * len(objects[-1].vertices)
    pose = look_at([0.0, -9.0, 4.0], [0.0, 1.0, 2.5])
    frames = []
    for spec in (shared, unshared, base):
        with CyclesEngine(spec, INTR, QUICK, bake_texture=checker_texture) as engine:
            frames.append(engine.render(pose))
    on_clusters = ~np.isclose(frames[0].depth_planar, frames[2].depth_planar)
    assert on_clusters.mean() > 0.15                    # a fifth of the frame: the three clusters
    assert np.array_equal(frames[0].depth_planar, frames[1].depth_planar)
    assert np.array_equal(frames[0].rgb_linear, frames[1].rgb_linear)
