"""Flight settings: the ranges every trajectory draws from (a TOML [flight] table can narrow them)."""

from __future__ import annotations

from dataclasses import dataclass, field


def _range(lo: float, hi: float):
    return field(default_factory=lambda: [lo, hi])


PITCH_QUANTILE_KEYS = ("forward_pitch_deg", "flyover_pitch_deg")


@dataclass
class FlightConfig:
    """Ranges are [low, high]; a value is drawn uniformly from the seed. Altitudes are metres above the
    point of interest's ground height; speeds in m/s; angles in degrees (pitch: below the horizon).
    The pitches of forward flights and flyovers may also be given by more values (PITCH_QUANTILE_KEYS): the
    pitches at evenly spaced quantiles from the first (low) to the last (high), drawn by interpolating between
    them ([low, median, high]: half the flights below the median, half above), so that a target's skewed spread
    is kept: the lewis photos' pitch is 12 / 26 / 28 / 33 / 38 degrees at their 5th / 27.5th / 50th / 72.5th / 95th
    percentiles, which a uniform draw over 12-38 flies too shallow, showing the sky in more of the frames.

    The defaults keep what the camera looks at well within the 100 m maximum depth (an orbit's slant
    range to its target is at most ~86 m, a flyover's ground at most ~70 m below), so that a frame spans
    a wide range of depths below the cut-off: far views make every depth alike, and a constant depth
    then scores as well as any network (DESIGN.md, "Honest evaluation")."""

    fps: float = 10.0
    clearance_m: float = 10.0           # camera at least this far above anything within clearance_radius_m
    clearance_radius_m: float = 3.0
    margin_m: float = 40.0              # keep the camera this far inside the world's edge
    jitter_deg: float = 0.4             # gimbal jitter amplitude (smooth, per axis)
    climb_to_clear: bool = False        # a flight whose altitude range is too low for the rooftops or hills under
                                        # it climbs to the lowest altitude that clears them instead of failing
    # bank: the image turned about the optical axis (degrees; + raises the image's right edge), a smooth profile
    # over each flight within this range (eval/match/envelope.bank_deg measures it): survey photos are rarely level
    roll_deg: list[float] = _range(0.0, 0.0)
    # orbit: circle or ellipse around the point of interest, camera looking at it
    orbit_altitude_m: list[float] = _range(20.0, 50.0)
    orbit_radius_m: list[float] = _range(30.0, 70.0)
    orbit_eccentricity: list[float] = _range(0.0, 0.5)
    orbit_speed_mps: list[float] = _range(4.0, 9.0)
    orbit_look_offset_m: list[float] = _range(0.0, 15.0)   # how far from the poi the camera aims
    # forward: along streets / tracks, tilted forward-down, sharp turns, speed changes, motion blur
    forward_altitude_m: list[float] = _range(25.0, 55.0)
    forward_speed_mps: list[float] = _range(6.0, 14.0)
    forward_pitch_deg: list[float] = _range(30.0, 55.0)
    forward_turn_radius_m: list[float] = _range(6.0, 12.0)
    forward_shutter: float = 0.5        # exposure as a fraction of the frame interval
    # flyover: straight or lawnmower lines, nadir or near-nadir, varying altitude
    flyover_altitude_m: list[float] = _range(30.0, 70.0)
    flyover_altitude_variation_m: list[float] = _range(0.0, 15.0)
    flyover_speed_mps: list[float] = _range(5.0, 10.0)
    flyover_pitch_deg: list[float] = _range(75.0, 90.0)
    flyover_line_spacing_m: list[float] = _range(40.0, 70.0)

    def __post_init__(self):
        for name, value in vars(self).items():
            if isinstance(value, list):
                quantiles = name in PITCH_QUANTILE_KEYS
                if not (len(value) == 2 or quantiles and len(value) > 2) or sorted(value) != list(value):
                    shape = "[low, high] or [low, ..., high] at evenly spaced quantiles" if quantiles else "[low, high]"
                    raise ValueError(f"flight setting {name} must be {shape} in rising order, got {value}")
        if self.fps <= 0:
            raise ValueError(f"flight setting fps must be positive, got {self.fps}")
        if self.clearance_m < 0 or self.clearance_radius_m < 0:
            raise ValueError("flight settings clearance_m and clearance_radius_m must not be negative")
