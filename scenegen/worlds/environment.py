"""Sun, sky and weather drawn from the seed within the configured ranges (time of day, overcast, haze, rain)."""

from __future__ import annotations

import numpy as np

from scenegen.spec import Sky, Sun, Weather
from scenegen.worlds.config import WorldConfig


def draw_environment(rng: np.random.Generator, cfg: WorldConfig) -> tuple[Sun, Sky, Weather]:
    """One draw of sun, sky and weather. Every random number is drawn whatever the branch, so a change of
    one probability never shifts the draws that follow."""
    elevation = float(rng.uniform(*cfg.sun_elevation_deg))
    azimuth = float(rng.uniform(*cfg.sun_azimuth_deg)) % 360.0
    u_overcast, u_haze, u_rain = rng.random(3)
    haze_distance = float(rng.uniform(*cfg.haze_distance_m))
    strength_jitter, turbidity, wetness = rng.uniform(0.0, 1.0, 3)

    rain = bool(u_rain < cfg.rain_probability)
    overcast = rain or bool(u_overcast < cfg.overcast_probability)
    hazy = rain or bool(u_haze < cfg.haze_probability)
    if rain:
        # rain brings mist: a quarter of the nearer end of the haze range
        low, high = cfg.haze_distance_m
        haze_distance = 0.25 * (low + (haze_distance - low) * 0.35)

    # a low sun is redder and weaker
    warmth = float(np.clip((35.0 - elevation) / 30.0, 0.0, 1.0))
    sun_color = (1.0, 0.96 - 0.12 * warmth, 0.9 - 0.25 * warmth)
    if rain:
        sun_strength, sky_strength = 0.25 + 0.35 * strength_jitter, 0.35 + 0.15 * strength_jitter
    elif overcast:
        sun_strength, sky_strength = 0.6 + 0.9 * strength_jitter, 0.6 + 0.3 * strength_jitter
    else:
        low, high = cfg.clear_sky_strength
        sun_strength, sky_strength = 3.0 + 2.0 * strength_jitter, low + (high - low) * float(turbidity)
    sun = Sun(azimuth_deg=azimuth, elevation_deg=elevation, strength=float(sun_strength), color=sun_color,
              angle_deg=3.0 if overcast else 0.53)
    grey = 0.45 if rain else 0.62
    sky = Sky(kind="overcast" if overcast else "clear", strength=float(sky_strength),
              turbidity=float(2.0 + 3.0 * turbidity), overcast_color=(grey, grey + 0.02, grey + 0.05))
    haze_grey = 0.55 if rain else 0.72
    weather = Weather(haze_distance_m=haze_distance if hazy else 0.0,
                      haze_color=(haze_grey, haze_grey + 0.04, haze_grey + 0.08),
                      rain=rain, wetness=float(0.5 + 0.5 * wetness) if rain else 0.0)
    return sun, sky, weather
