"""Flight envelopes of real drone photo flights, as presets over the FlightConfig ranges.

'default' keeps the project's flights (20-70 m up, what the camera sees well inside the 100 m maximum
depth). 'oblique-photo' is a survey with the camera tilted 22-40 degrees below the horizon from 50-90 m,
the horizon in view on the shallow frames: for the default camera on flat land its depths run about
70-110-300 m (5th, 50th, 95th percentile), against 55-122-288 m in the real lewis test photos.
'nadir-photo' is a mapping flight looking straight down from 60-110 m at 4-8 m/s, its depth about the
altitude. Both reach beyond 100 m: render them with a larger --max-depth (e.g. 300), or the far part of
every frame is clipped and masked. The measured depth percentiles of each preset are in BENCHMARKS.md
(bench/worlds.py).
"""

from __future__ import annotations

import dataclasses

from scenegen.errors import UserError
from scenegen.trajectories.config import FlightConfig

FLIGHT_PRESETS: dict[str, dict[str, list[float]]] = {
    "default": {},
    "oblique-photo": {
        "orbit_altitude_m": [50.0, 90.0], "orbit_radius_m": [70.0, 140.0], "orbit_look_offset_m": [0.0, 40.0],
        "orbit_speed_mps": [5.0, 10.0],
        "forward_altitude_m": [50.0, 90.0], "forward_pitch_deg": [22.0, 40.0], "forward_speed_mps": [5.0, 12.0],
        "flyover_altitude_m": [50.0, 90.0], "flyover_pitch_deg": [25.0, 45.0], "flyover_speed_mps": [5.0, 10.0],
        "flyover_line_spacing_m": [60.0, 100.0], "flyover_altitude_variation_m": [0.0, 8.0],
    },
    "nadir-photo": {
        "orbit_altitude_m": [60.0, 110.0], "orbit_radius_m": [20.0, 45.0], "orbit_speed_mps": [3.0, 6.0],
        "forward_altitude_m": [60.0, 110.0], "forward_pitch_deg": [75.0, 90.0], "forward_speed_mps": [4.0, 8.0],
        "flyover_altitude_m": [60.0, 110.0], "flyover_pitch_deg": [86.0, 90.0], "flyover_speed_mps": [4.0, 8.0],
        "flyover_line_spacing_m": [30.0, 60.0], "flyover_altitude_variation_m": [0.0, 4.0],
    },
}


def apply_flight_preset(cfg: FlightConfig, name: str) -> FlightConfig:
    """cfg with the preset's ranges in every field that still holds its default: a [flight] key set to
    anything else wins over the preset (one set to exactly the default cannot be told apart from unset)."""
    if name not in FLIGHT_PRESETS:
        raise UserError(f"unknown flight preset {name!r}; choose one of {', '.join(FLIGHT_PRESETS)}")
    defaults = FlightConfig()
    changes = {key: list(value) for key, value in FLIGHT_PRESETS[name].items()
               if getattr(cfg, key) == getattr(defaults, key)}
    return dataclasses.replace(cfg, **changes)
