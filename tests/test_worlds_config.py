"""WorldConfig from TOML-like tables, its validation, and sun/sky/weather drawn within its ranges."""

from __future__ import annotations

import numpy as np
import pytest

from scenegen.config import build_dataclass
from scenegen.errors import UserError
from scenegen.worlds import build_world
from scenegen.worlds.config import WorldConfig
from scenegen.worlds.environment import draw_environment
from scenegen.worlds.materials import MaterialLibrary


def test_defaults_are_sane():
    cfg = WorldConfig()
    assert cfg.size_m >= 400 and cfg.height_cell_m <= 2.0
    assert cfg.sun_elevation_deg == [25.0, 70.0] and cfg.storeys == [2, 24]


@pytest.mark.parametrize("values, fragment", [
    ({"sun_elevation_deg": [70, 20]}, "low <= high"),
    ({"storeys": [3]}, "range"),
    ({"rain_probability": 1.5}, "probability"),
    ({"size_m": 100.0}, "at least 400"),
    ({"height_cell_m": 3.0}, "(0, 2]"),
    ({"sun_elevation_deg": [10, 95]}, "within [0, 90]"),
    ({"clear_sky_strength": [0.0, 1.0]}, "above 0"),
    ({"crown_shading": 1.5}, "between 0 and 1"),
])
def test_bad_settings_are_user_errors(values, fragment):
    with pytest.raises(UserError, match=fragment.replace("[", r"\[").replace("(", r"\(").replace("]", r"\]")):
        build_dataclass(WorldConfig, values, "[world]")


def test_unknown_key_is_a_user_error():
    with pytest.raises(UserError, match="unknown setting"):
        build_dataclass(WorldConfig, {"sun_elevation": [1, 2]}, "[world]")


def test_environment_within_narrowed_ranges():
    cfg = build_dataclass(WorldConfig, {"sun_elevation_deg": [30, 31], "sun_azimuth_deg": [90, 100],
                                        "haze_probability": 1.0, "haze_distance_m": [500, 600],
                                        "rain_probability": 0.0, "overcast_probability": 0.0})
    for seed in range(20):
        sun, sky, weather = draw_environment(np.random.default_rng(seed), cfg)
        assert 30 <= sun.elevation_deg <= 31 and 90 <= sun.azimuth_deg <= 100
        assert 500 <= weather.haze_distance_m <= 600
        assert sky.kind == "clear" and not weather.rain and weather.wetness == 0.0


def test_environment_varies_with_the_seed():
    cfg = WorldConfig()
    draws = [draw_environment(np.random.default_rng(s), cfg) for s in range(200)]
    kinds = {sky.kind for _, sky, _ in draws}
    assert kinds == {"clear", "overcast"}
    assert any(w.haze_distance_m == 0 for *_, w in draws) and any(w.haze_distance_m > 0 for *_, w in draws)
    assert any(w.rain for *_, w in draws)
    assert np.ptp([s.elevation_deg for s, *_ in draws]) > 30


def test_clear_sky_strength_scales_the_clear_sky_only_and_shifts_no_other_draw():
    base = {"overcast_probability": 0.0, "rain_probability": 0.0}
    default, brighter = WorldConfig(**base), WorldConfig(**base, clear_sky_strength=[2.0, 3.0])
    strengths = []
    for seed in range(20):
        sun_a, sky_a, weather_a = draw_environment(np.random.default_rng(seed), default)
        sun_b, sky_b, weather_b = draw_environment(np.random.default_rng(seed), brighter)
        assert sky_a.strength == 1.0 and 2.0 <= sky_b.strength <= 3.0
        assert (sun_a, weather_a, sky_a.turbidity) == (sun_b, weather_b, sky_b.turbidity)
        strengths.append((sky_b.turbidity, sky_b.strength))
    turbidity, strength = np.array(strengths).T
    assert np.corrcoef(turbidity, strength)[0, 1] > 0.99           # a hazier sky is a brighter one
    overcast = WorldConfig(overcast_probability=1.0, clear_sky_strength=[2.0, 3.0])
    assert draw_environment(np.random.default_rng(0), overcast)[1] == draw_environment(
        np.random.default_rng(0), WorldConfig(overcast_probability=1.0))[1]


def test_rain_is_overcast_darker_and_wet():
    dry_cfg = WorldConfig(rain_probability=0.0, overcast_probability=0.0)
    wet_cfg = WorldConfig(rain_probability=1.0)
    sun_d, sky_d, w_d = draw_environment(np.random.default_rng(5), dry_cfg)
    sun_w, sky_w, w_w = draw_environment(np.random.default_rng(5), wet_cfg)
    assert w_w.rain and w_w.wetness > 0 and sky_w.kind == "overcast" and w_w.haze_distance_m > 0
    assert sun_w.strength < sun_d.strength
    dry = MaterialLibrary(np.random.default_rng(0), w_d)
    wet = MaterialLibrary(np.random.default_rng(0), w_w)
    for kind in ("asphalt", "roof_tiles", "flat_roof"):
        a, b = dry.get(dry.variants(kind)[0]), wet.get(wet.variants(kind)[0])
        assert b.roughness < a.roughness and sum(b.base_color) < sum(a.base_color)
    grass_dry, grass_wet = dry.get(dry.variants("grass")[0]), wet.get(wet.variants("grass")[0])
    assert grass_dry.roughness == grass_wet.roughness


def test_config_changes_the_world():
    small = build_world("urban", 0, WorldConfig(storeys=[2, 4]))
    roofs = np.concatenate([o.vertices for o in small.objects if o.category == "roof"])
    assert roofs[:, 2].max() - roofs[:, 2].min() < 4 * 3.6 + 12       # no towers (pitched roofs add a little)
    assert small.settings["storeys"] == [2, 4]
