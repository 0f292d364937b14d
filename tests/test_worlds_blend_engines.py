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
