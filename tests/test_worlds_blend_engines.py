"""Vertex-weighted material blends (the worlds' large-scale variation) render the same in both engines and
survive save/load: weight 0 shows the material, 1 its partner, in between a mix."""

from __future__ import annotations

import numpy as np
import pytest

from scenegen.camera import Intrinsics, look_at
from scenegen.spec import HeightGrid, Material, MeshObject, SceneSpec, Sky, Sun, Weather
from tests.mitsuba_helpers import flat_texture_baker

INTR = Intrinsics.from_fov(60.0, 48, 32)
POSE = look_at([0.0, 0.0, 20.0], [0.0, 0.0, 0.0], up=(0.0, 1.0, 0.0))   # nadir, image right = world +x


def blended_spec() -> SceneSpec:
    """A quad under the camera, red blended towards blue from weight 0 at x = -12 to 1 at x = +12 (the view spans x = ±11.5)."""
    corners = np.array([[-12.0, -12.0, 0.0], [12.0, -12.0, 0.0], [12.0, 12.0, 0.0], [-12.0, 12.0, 0.0]])
    materials = {"red": Material("red", "solid", (0.8, 0.05, 0.05), blend_with="blue"),
                 "blue": Material("blue", "solid", (0.05, 0.05, 0.8))}
    obj = MeshObject("quad", "ground", "red", corners, [[0, 1, 2], [0, 2, 3]], corners[:, :2] / 4.0,
                     weights=np.array([0.0, 1.0, 1.0, 0.0]))
    return SceneSpec(kind="test", seed=0, extent=(-20, -20, 20, 20), poi=(0.0, 0.0, 0.0), objects=[obj],
                     materials=materials, sun=Sun(strength=0.0), sky=Sky(kind="overcast", strength=1.0),
                     weather=Weather(), heights=HeightGrid(-20, -20, 10.0, np.zeros((4, 4), np.float32)))


def _check(rgb: np.ndarray) -> None:
    h, w = rgb.shape[:2]
    left, middle, right = rgb[:, : w // 6].mean((0, 1)), rgb[:, w // 2 - 2: w // 2 + 2].mean((0, 1)), rgb[:, -w // 6:].mean((0, 1))
    assert left[0] > 4 * left[2], left
    assert right[2] > 4 * right[0], right
    assert 0.5 < middle[0] / middle[2] < 2.0, middle


def test_weights_round_trip_and_change_the_hash(tmp_path):
    spec = blended_spec()
    spec.save(tmp_path / "s")
    back = SceneSpec.load(tmp_path / "s")
    assert np.array_equal(back.objects[0].weights, spec.objects[0].weights)
    assert back.materials["red"].blend_with == "blue" and back.content_hash() == spec.content_hash()
    spec.objects[0].weights = np.array([0.0, 1.0, 0.5, 0.0], np.float32)
    assert spec.content_hash() != back.content_hash()


def test_bad_weights_are_refused():
    with pytest.raises(ValueError, match="weights"):
        MeshObject("q", "g", "m", np.zeros((3, 3)), [[0, 1, 2]], np.zeros((3, 2)), weights=[0.0, 1.0])
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        MeshObject("q", "g", "m", np.zeros((3, 3)), [[0, 1, 2]], np.zeros((3, 2)), weights=[0.0, 1.5, 0.0])


@pytest.mark.blender
def test_cycles_blends_by_the_vertex_weights():
    pytest.importorskip("bpy")
    from render.blender.engine import CyclesEngine
    from render.engine import RenderSettings

    with CyclesEngine(blended_spec(), INTR, RenderSettings(samples=4, max_bounces=1, denoise=False, texture_size=16),
                      bake_texture=flat_texture_baker) as engine:
        _check(engine.render(POSE).rgb_linear)


@pytest.mark.mitsuba
def test_mitsuba_blends_by_the_vertex_weights():
    pytest.importorskip("mitsuba")
    from render.engine import RenderSettings
    from render.mitsuba.engine import MitsubaEngine

    engine = MitsubaEngine(blended_spec(), INTR, RenderSettings(samples=16, max_bounces=1, texture_size=16),
                           bake_texture=flat_texture_baker)
    try:
        _check(engine.render(POSE).rgb_linear)
    finally:
        engine.close()


def _normals_object(with_normals: bool) -> MeshObject:
    corners = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0]])
    n = np.array([[-0.6, 0.0, 0.8], [0.6, 0.0, 0.8], [0.0, 0.6, 0.8]])
    return MeshObject("tri", "tree", "red", corners, [[0, 1, 2]], corners[:, :2], normals=n if with_normals else None)


def test_shading_normals_round_trip_and_are_checked(tmp_path):
    spec = blended_spec()
    spec.objects.append(_normals_object(True))
    spec.save(tmp_path / "n")
    back = SceneSpec.load(tmp_path / "n")
    assert np.allclose(back.objects[1].normals, spec.objects[1].normals) and back.objects[0].normals is None
    with pytest.raises(ValueError, match="unit"):
        MeshObject("q", "g", "m", np.zeros((3, 3)), [[0, 1, 2]], np.zeros((3, 2)), normals=np.ones((3, 3)))


@pytest.mark.blender
def test_cycles_mesh_takes_the_shading_normals():
    pytest.importorskip("bpy")
    import bpy

    from render.blender.meshes import create_mesh_object

    bpy.ops.wm.read_factory_settings(use_empty=True)
    material = bpy.data.materials.new("red")
    smooth = create_mesh_object(bpy.context.scene, _normals_object(True), material).data
    flat = create_mesh_object(bpy.context.scene, _normals_object(False), material).data
    assert smooth.has_custom_normals and not flat.has_custom_normals
    corner = np.zeros(9, np.float32)
    smooth.corner_normals.foreach_get("vector", corner)
    assert np.allclose(corner.reshape(3, 3), _normals_object(True).normals, atol=1e-3)


@pytest.mark.mitsuba
def test_mitsuba_mesh_takes_the_shading_normals():
    pytest.importorskip("mitsuba")
    import mitsuba as mi

    from render.mitsuba.llvm import choose_variant

    mi.set_variant(choose_variant(None))
    from render.mitsuba.scene import scene_dict

    spec = blended_spec()
    spec.objects = [_normals_object(True)]
    scene = scene_dict(spec, INTR, 1, 8, flat_texture_baker)
    mesh = next(v for k, v in scene.items() if k.startswith("mesh_"))
    assert mesh.has_vertex_normals()
    normals = np.array(mi.traverse(mesh)["vertex_normals"]).reshape(-1, 3)
    assert np.allclose(normals, _normals_object(True).normals, atol=1e-5)
