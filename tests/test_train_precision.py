"""--precision: auto picks bfloat16 only where the hardware has it; bf16 on hardware that emulates it warns."""

import pytest
import torch

from scenegen.errors import UserError
from train import precision
from train.config import TrainConfig, validate


@pytest.mark.parametrize("native, expected", [(True, "bf16"), (False, "fp32")])
def test_auto_is_bf16_only_on_native_hardware(monkeypatch, native, expected):
    monkeypatch.setattr(precision, "native_bf16", lambda device: native)
    lines = []
    assert precision.resolve_precision("auto", torch.device("cpu"), lines.append) == expected
    assert precision.resolve_precision("fp32", torch.device("cpu"), lines.append) == "fp32"
    assert lines == []


def test_bf16_where_it_is_emulated_is_kept_with_a_warning(monkeypatch):
    monkeypatch.setattr(precision, "native_bf16", lambda device: False)
    lines = []
    assert precision.resolve_precision("bf16", torch.device("cpu"), lines.append) == "bf16"
    assert len(lines) == 1 and "emulates" in lines[0] and "10x slower" in lines[0]


def test_the_cpu_answer_is_what_torch_reports():
    cpu = torch.device("cpu")
    assert precision.native_bf16(cpu) == bool(torch.cpu._is_avx512_bf16_supported() or
                                              torch.cpu._is_amx_tile_supported())


def test_an_unknown_precision_is_one_sentence():
    with pytest.raises(UserError, match="--precision fp16 is not one of fp32, bf16, auto"):
        validate(TrainConfig(data=["x"], precision="fp16"))
