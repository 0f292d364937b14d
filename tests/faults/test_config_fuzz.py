"""Property-based tests (hypothesis) of the TOML config parser behind every command's --config: whatever a
file holds (random keys, types, NaN, nesting, bytes that are not TOML at all), reading and validating it
either gives a configuration or one UserError, never another exception; and valid settings written to TOML
read back exactly."""

from __future__ import annotations

import dataclasses
import math
import tempfile
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from render.config import SCENE_KINDS, RenderConfig
from scenegen.config import resolve_config
from scenegen.errors import UserError
from scenegen.trajectories import TRAJECTORY_KINDS

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _config_classes():
    classes = [RenderConfig]
    try:
        from train.config import TrainConfig
        from train.import_real import ImportConfig
    except ImportError:  # without torch only the render side is there
        return classes
    return classes + [TrainConfig, ImportConfig]


CLASSES = _config_classes()


def _validate(cfg) -> None:
    """The checks each command runs on a configuration before it does any work; then what a configuration that
    passed them must be good for (a camera with a finite, positive focal length; an optimiser Adam accepts)."""
    if isinstance(cfg, RenderConfig):
        cfg.validate()
        intr = cfg.intrinsics()
        assert math.isfinite(intr.fx) and intr.fx > 0 and intr.width >= 16
    elif type(cfg).__name__ == "TrainConfig":
        import torch

        from train.config import apply_preset, validate

        validate(apply_preset(cfg, set()))
        torch.optim.Adam([torch.zeros(1, requires_grad=True)], lr=cfg.lr, betas=(cfg.beta1, cfg.beta2))
        assert 0 < cfg.batch_size and math.isfinite(cfg.ssim_alpha) and math.isfinite(cfg.smoothness)


scalars = st.one_of(st.booleans(), st.integers(-10 ** 12, 10 ** 12), st.floats(allow_nan=True, allow_infinity=True),
                    st.text(max_size=12), st.sampled_from(["rural", "urban", "orbit", "384x224", "96x64", "0x0",
                                                           "cpu-tiny", "-1", ""]))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=3) | st.dictionaries(
    st.text(min_size=1, max_size=8), inner, max_size=3), max_leaves=6)


def _typed(tp):
    """Values of a field's own type, edge cases included (negative, zero, NaN, infinity, empty), or anything."""
    import typing

    args = [a for a in typing.get_args(tp) if a is not type(None)]
    base = args[0] if typing.get_origin(tp) in (typing.Union, getattr(__import__("types"), "UnionType", None)) \
        and len(args) == 1 else tp
    if base is bool:
        own = st.booleans()
    elif base is int:
        own = st.integers(-5, 5) | st.integers(-10 ** 9, 10 ** 9)
    elif base is float:
        own = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([0.0, -1.0, 1.0, 1e-300, 2.0])
    elif base is str:
        own = scalars.filter(lambda v: isinstance(v, str))
    elif typing.get_origin(base) is list:
        own = st.lists(st.one_of(st.floats(allow_nan=True), st.integers(-3, 300), st.text(max_size=6)), max_size=3)
    else:
        own = values
    return st.one_of(own, own, values)


def _documents(cls, data):
    """Up to three of the class's own settings with values of their type, plus any other keys; a training
    config always names some data, so that the check for "no data" does not hide the others."""
    import typing

    types = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls) if not dataclasses.is_dataclass(types[f.name])]
    doc = {"data": ["seq"]} if cls.__name__ == "TrainConfig" else {}
    for name in data.draw(st.lists(st.sampled_from(names), max_size=3, unique=True)):
        key = data.draw(st.sampled_from([name, name.replace("_", "-")]))
        doc[key] = data.draw(_typed(types[name]))
    doc.update(data.draw(st.dictionaries(st.sampled_from(["world", "flight"]) | st.text(min_size=1, max_size=10),
                                         values, max_size=2)))
    return doc


def _load(cls, text: bytes):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.toml"
        path.write_bytes(text)
        return resolve_config(cls, config_path=path)


@pytest.mark.parametrize("cls", CLASSES, ids=[c.__name__ for c in CLASSES])
@SETTINGS
@given(data=st.data())
def test_any_document_gives_a_config_or_one_user_error(cls, data):
    doc = _documents(cls, data)
    try:
        _validate(_load(cls, tomli_w.dumps(doc).encode()))
    except UserError as exc:
        assert str(exc) and "\n" not in str(exc)


@pytest.mark.parametrize("cls", CLASSES, ids=[c.__name__ for c in CLASSES])
@SETTINGS
@given(raw=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(str.encode)))
def test_any_bytes_give_a_config_or_one_user_error(cls, raw):
    try:
        _validate(_load(cls, raw))
    except UserError as exc:
        assert str(exc) and "\n" not in str(exc)


valid_render = st.fixed_dictionaries({
    "scene": st.sampled_from(SCENE_KINDS), "trajectory": st.sampled_from(list(TRAJECTORY_KINDS)),
    "frames": st.integers(1, 10_000), "resolution": st.builds("{}x{}".format, st.integers(16, 4096),
                                                              st.integers(16, 4096)),
    "samples": st.integers(1, 4096), "seed": st.integers(0, 2 ** 62), "max_depth": st.floats(0.5, 1e5),
    "hfov_deg": st.floats(1.5, 169.0), "exposure": st.floats(0.01, 100.0), "denoise": st.booleans(),
    "world": st.fixed_dictionaries({}, optional={"sun_elevation_deg": st.tuples(st.floats(5, 40), st.floats(41, 85)).map(list)}),
})


@SETTINGS
@given(doc=valid_render)
def test_valid_render_settings_read_back_exactly(doc):
    cfg = _load(RenderConfig, tomli_w.dumps(doc).encode())
    cfg.validate()
    for key, value in doc.items():
        if key == "world":
            for wkey, wvalue in value.items():
                assert list(getattr(cfg.world, wkey)) == wvalue
        else:
            got = getattr(cfg, key)
            assert got == value or (isinstance(value, float) and math.isclose(got, value, rel_tol=0, abs_tol=0))


def test_relative_paths_in_a_config_file_are_taken_from_its_folder(tmp_path, monkeypatch):
    """`out = "seq"` in configs/run.toml means configs/seq, wherever the command runs; a flag stays relative to
    the current folder and an absolute path stays as it is."""
    import argparse

    (tmp_path / "configs").mkdir()
    (tmp_path / "elsewhere").mkdir()
    cfg_file = tmp_path / "configs" / "run.toml"
    cfg_file.write_text('out = "seq"\nscene = "urban"\n[world]\nsize_m = 500.0\n')
    monkeypatch.chdir(tmp_path / "elsewhere")
    cfg = resolve_config(RenderConfig, config_path=cfg_file)
    assert Path(cfg.out) == tmp_path / "configs" / "seq" and cfg.scene == "urban"
    flag = resolve_config(RenderConfig, argparse.Namespace(config=str(cfg_file), out="mine"))
    assert flag.out == "mine"
    cfg_file.write_text(f'out = "{tmp_path / "abs"}"\n')
    assert resolve_config(RenderConfig, config_path=cfg_file).out == str(tmp_path / "abs")
    if "TrainConfig" in [c.__name__ for c in CLASSES]:
        from train.config import TrainConfig

        cfg_file.write_text('data = ["a", "/b"]\ninit = "runs/x/best.pt"\nlr = 0.001\n')
        train_cfg = resolve_config(TrainConfig, config_path=cfg_file)
        assert train_cfg.data == [str(tmp_path / "configs" / "a"), "/b"]
        assert train_cfg.init == str(tmp_path / "configs" / "runs" / "x" / "best.pt") and train_cfg.lr == 0.001
