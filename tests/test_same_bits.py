"""The worlds, the flights and the frames' way from the engine to the files give the same bits in every process:
no strided view reaches a numpy function whose result depends on where its output lands (scenegen/same_bits.py
says why), and same_bits' own functions give the bits of numpy's ordinary (SIMD) loop for strided views too."""

from __future__ import annotations

import traceback

import numpy as np
import pytest

from render.config import RenderConfig
from render.pipeline import finish_frame, prepare
from scenegen import same_bits
from scenegen.config import build_dataclass
from scenegen.camera import Intrinsics
from scenegen.trajectories import TRAJECTORY_KINDS, make_trajectory
from scenegen.worlds import build_world
from scenegen.worlds.config import WorldConfig, single_landscape
from scenegen.worlds.fields import LANDSCAPES

CANDIDATES = ("tan exp exp2 expm1 log log2 log10 log1p arcsin arccos arctan sinh cosh tanh cbrt arcsinh arctan2 "
              "power sin cos sqrt hypot").split()


def _with_output_behind(fn, arity: int, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """fn of the first column of values (n, 2) with its output right behind the column's span, and far from it."""
    n = len(values)
    results = []
    for gap in (0, 8):
        buf = np.zeros(2 * n + gap + n)
        buf[:2 * n] = values.ravel()
        column = buf[:2 * n].reshape(n, 2)[:, 0]
        args = (column,) if arity == 1 else (column, np.ascontiguousarray(values[:, 1]))
        results.append(fn(*args, out=buf[2 * n + gap:]).copy())
    return results[0], results[1]


def _falling_back() -> list[str]:
    """The numpy functions (of CANDIDATES) whose last bits this numpy changes with where the output lies."""
    values = np.random.default_rng(0).uniform(0.1, 0.9, size=(64, 2))
    found = []
    for name in CANDIDATES:
        ufunc = getattr(np, name)
        near, far = _with_output_behind(ufunc, ufunc.nin, values)
        if not np.array_equal(near, far):
            found.append(name)
    return found


def test_same_bits_arctan2_gives_the_simd_bits_of_strided_views():
    values = np.random.default_rng(1).uniform(-1.0, 1.0, size=(64, 2))
    contiguous = np.arctan2(np.ascontiguousarray(values[:, 0]), np.ascontiguousarray(values[:, 1]))
    assert np.array_equal(same_bits.arctan2(values[:, 0], values[:, 1]), contiguous)


def _world_cases():
    small = {"size_m": 400.0, "rural_grid_m": 5.0, "urban_grid_m": 8.0}
    yield "urban", WorldConfig(**small)
    for landscape in LANDSCAPES:
        config = single_landscape(landscape)
        for key, value in small.items():
            setattr(config, key, value)
        yield "rural", config


@pytest.fixture
def strided_calls(monkeypatch) -> list[str]:
    """Where a strided float array reached one of this numpy's output-dependent functions (filled as code runs)."""
    calls: list[str] = []

    def guarded(name, ufunc):
        def call(*args, **kwargs):
            if any(isinstance(a, np.ndarray) and a.size > 1 and not a.flags.c_contiguous for a in args):
                caller = traceback.extract_stack(limit=2)[0]
                calls.append(f"np.{name} at {caller.filename}:{caller.lineno}")
            return ufunc(*args, **kwargs)
        return call

    for name in _falling_back():
        monkeypatch.setattr(np, name, guarded(name, getattr(np, name)))
    return calls


def test_no_strided_view_reaches_a_function_whose_bits_depend_on_its_output(strided_calls):
    intr = Intrinsics.from_fov(70.0, 64, 48)
    for seed, (scene, config) in enumerate(_world_cases(), start=1):
        spec = build_world(scene, seed, config)
        for kind in TRAJECTORY_KINDS:
            make_trajectory(kind, spec, intr, 6, seed)
    assert not strided_calls, f"strided views passed to {sorted(set(strided_calls))}: use scenegen.same_bits"


CAMERA_CHAIN = {"camera": "phantom3", "metering_lightness": 50.0, "auto_exposure": 0.1, "auto_white_balance": 0.1,
                "vignetting": 0.3, "sensor_noise": True, "distortion": [-0.1, 0.01, 0.001, 0.0], "jpeg_quality": 90,
                "saturation": 0.9}


@pytest.mark.parametrize("trajectory, camera", [("forward", {}), ("orbit", CAMERA_CHAIN)])
def test_nor_does_any_reach_them_between_the_engine_and_the_files(trajectory, camera, strided_calls, tmp_path,
                                                                  monkeypatch):
    """Everything a frame goes through after the engine (motion blur, haze, rain, the lens, the camera's
    development), on a stand-in for the engine's output: a gradient of colour and depth."""
    monkeypatch.chdir(tmp_path)
    cfg = build_dataclass(RenderConfig, {"scene": "rural", "trajectory": trajectory, "frames": 2, "resolution": "64x48",
                                         "world": {"size_m": 400.0, "rural_grid_m": 5.0, "haze_probability": 1.0,
                                                   "rain_probability": 1.0}, **camera}, "test")
    job = prepare(cfg)
    intr = job.camera.engine_intrinsics
    rows, cols = np.mgrid[0:intr.height, 0:intr.width]
    rgb = np.stack([cols / intr.width, rows / intr.height, np.full(rows.shape, 0.3)], axis=-1).astype(np.float32)
    depth = (20.0 + rows + 0.5 * cols).astype(np.float32)
    for i in range(len(job.trajectory)):
        finish_frame(rgb, depth, job, i)
    assert not strided_calls, f"strided views passed to {sorted(set(strided_calls))}: use scenegen.same_bits"
