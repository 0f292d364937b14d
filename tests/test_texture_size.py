"""The baked textures' side from the frame size (render/config.py texture_size_for, ``texture_size = 0``): the sides
it picks, explicit sides kept, and fingerprints: sequences rendered before at the side the default now picks still
resume, and frames of another side do not. Engine-free; the end-to-end record is in test_render_pipeline.py."""

import pytest

from render.config import RenderConfig, texture_size_for
from scenegen.errors import UserError


@pytest.mark.parametrize("size, side", [((64, 40), 64), ((96, 64), 64), ((128, 96), 128), ((192, 96), 128),
                                        ((256, 192), 256), ((384, 224), 256), ((1920, 1080), 256), ((96, 192), 128)])
def test_the_side_follows_the_longer_side_of_the_frame(size, side):
    assert texture_size_for(*size) == side
    assert RenderConfig(resolution=f"{size[0]}x{size[1]}").settings().texture_size == side


def test_an_explicit_side_is_kept():
    assert RenderConfig(resolution="192x96", texture_size=256).settings().texture_size == 256
    assert RenderConfig(resolution="1920x1080", texture_size=1024).settings().texture_size == 1024


def test_the_fingerprint_records_the_side_rendered():
    # 384x224 (the default frame) picks 256, the side every earlier render had: their sequences still resume.
    assert RenderConfig().fingerprint() == RenderConfig(texture_size=256).fingerprint()
    small = RenderConfig(resolution="192x96")
    assert small.fingerprint() == RenderConfig(resolution="192x96", texture_size=128).fingerprint()
    assert small.fingerprint() != RenderConfig(resolution="192x96", texture_size=256).fingerprint()


@pytest.mark.parametrize("side", [-1, 4])
def test_a_negative_or_too_small_side_is_one_sentence(side):
    with pytest.raises(UserError, match=r"--texture-size must be 0 \(from the frame size\) or a side of at least 8"):
        RenderConfig(texture_size=side).validate()
