"""The three flight patterns as continuous plans: position and viewing angles at any time.

Each planner draws its parameters from the generator it is given, fixes its altitude so that the
clearance holds along the whole path (frames and shutter instants alike), and returns a FlightPlan.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from scenegen.errors import UserError
from scenegen.spec import SceneSpec
from scenegen.trajectories.clearance import choose_altitude, inside_extent
from scenegen.trajectories.config import FlightConfig
from scenegen.trajectories.path import (ArcLengthSpline, distance_travelled, look_angles, smooth_corners,
                                        smooth_profile, unwrap_smooth, yaw_of)
from scenegen.trajectories.routes import lawnmower_polyline, street_route


@dataclass
class FlightPlan:
    """position(t) -> (N, 3); angles(t) -> (yaw, pitch) radians, both (N,); shutter fraction."""

    position: Callable[[np.ndarray], np.ndarray]
    angles: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    shutter: float
    settings: dict


def _uniform(rng: np.random.Generator, bounds: list[float]) -> float:
    """A value from [low, high], uniformly; from more values, the values at evenly spaced quantiles (FlightConfig),
    by interpolating between them at a uniform quantile. One draw either way, so the draws after it are the same."""
    if len(bounds) == 2:
        return float(rng.uniform(bounds[0], bounds[1]))
    quantile = float(rng.uniform(0.0, 1.0))
    return float(np.interp(quantile, np.linspace(0.0, 1.0, len(bounds)), bounds))


def plan_orbit(rng: np.random.Generator, spec: SceneSpec, cfg: FlightConfig, times: np.ndarray) -> FlightPlan:
    """An ellipse around the point of interest at constant altitude, looking at a point near it."""
    poi = np.asarray(spec.poi, dtype=np.float64)
    radius = _uniform(rng, cfg.orbit_radius_m)
    minor = radius * np.sqrt(1.0 - _uniform(rng, cfg.orbit_eccentricity) ** 2)
    tilt_axis = rng.uniform(0, 2 * np.pi)
    theta0 = rng.uniform(0, 2 * np.pi)
    direction = rng.choice([-1.0, 1.0])
    speed = _uniform(rng, cfg.orbit_speed_mps)
    omega = direction * speed / (0.5 * (radius + minor))
    aim_angle, aim_dist = rng.uniform(0, 2 * np.pi), _uniform(rng, cfg.orbit_look_offset_m)
    target = poi + np.array([np.cos(aim_angle) * aim_dist, np.sin(aim_angle) * aim_dist, 0.0])
    rot = np.array([[np.cos(tilt_axis), -np.sin(tilt_axis)], [np.sin(tilt_axis), np.cos(tilt_axis)]])

    def xy(t):
        th = theta0 + omega * np.asarray(t)
        return poi[:2] + np.stack([radius * np.cos(th), minor * np.sin(th)], axis=-1) @ rot.T

    samples = xy(times)
    if not inside_extent(spec, samples, cfg.margin_m):
        raise UserError(f"an orbit of radius {radius:.0f} m does not fit inside the {spec.kind} world "
                        f"(keeping {cfg.margin_m:g} m from its edge); lower flight.orbit_radius_m")
    altitude = choose_altitude(rng, spec, samples, np.full(len(samples), poi[2]), cfg.orbit_altitude_m,
                               cfg.clearance_m, cfg.clearance_radius_m, "orbit", cfg.climb_to_clear)

    def position(t):
        p = xy(t)
        return np.concatenate([p, np.full((len(p), 1), poi[2] + altitude)], axis=1)

    def angles(t):
        pos = position(t)
        return look_angles(pos, np.broadcast_to(target, pos.shape))

    return FlightPlan(position, angles, 0.0, {
        "radius_m": radius, "minor_radius_m": minor, "altitude_m": altitude, "speed_mps": speed,
        "direction": int(direction), "target": target.tolist()})


def _plan_along(rng, spec, cfg: FlightConfig, times, polyline, speed_range, altitude_range, pitch_deg,
                corner_radius_m, shutter, what, base_variation_m=0.0) -> FlightPlan:
    """Shared by forward and flyover: a smoothed polyline flown with a varying speed and altitude."""
    curve = ArcLengthSpline(smooth_corners(polyline, corner_radius_m))
    speed = smooth_profile(rng, float(times.max()) + 1.0, *speed_range)
    distance = lambda t: distance_travelled(speed, np.asarray(t, dtype=np.float64))  # noqa: E731
    if distance(np.array([times.max()]))[0] > curve.length:
        raise UserError(f"the {what} path is {curve.length:.0f} m long, too short for this many frames; "
                        f"use fewer frames or a lower speed")
    variation = smooth_profile(rng, float(times.max()) + 1.0, -base_variation_m, base_variation_m, (10.0, 30.0))
    base = lambda t: spec.poi[2] + (variation(t) if base_variation_m > 0 else 0.0 * np.asarray(t))  # noqa: E731
    samples = curve(distance(times))
    if not inside_extent(spec, samples, cfg.margin_m):
        raise UserError(f"the {what} path leaves the {spec.kind} world; use fewer frames or a lower speed")
    altitude = choose_altitude(rng, spec, samples, base(times), altitude_range, cfg.clearance_m,
                               cfg.clearance_radius_m, what, cfg.climb_to_clear)
    # Heading: the path tangent, lightly smoothed on a fine time grid so that yaw is continuous.
    fine_t = np.arange(0.0, times.max() + 0.05, 0.02)
    fine_yaw = unwrap_smooth(yaw_of(curve.tangent(distance(fine_t))), sigma=5.0)
    pitch = np.radians(pitch_deg)

    def position(t):
        t = np.asarray(t, dtype=np.float64)
        p = curve(distance(t))
        return np.concatenate([p, (base(t) + altitude)[:, None]], axis=1)

    def angles(t):
        t = np.asarray(t, dtype=np.float64)
        return np.interp(t, fine_t, fine_yaw), np.full(len(t), pitch)

    return FlightPlan(position, angles, shutter, {
        "altitude_m": altitude, "pitch_deg": pitch_deg, "corner_radius_m": corner_radius_m,
        "path_length_m": curve.length})


def plan_forward(rng: np.random.Generator, spec: SceneSpec, cfg: FlightConfig, times: np.ndarray) -> FlightPlan:
    """Along the streets (urban) or tracks (rural), camera tilted forward-down, sharp turns, motion blur."""
    route = street_route(rng, spec, cfg.forward_speed_mps[1] * float(times.max()) + 30.0, cfg.margin_m)
    return _plan_along(rng, spec, cfg, times, route, cfg.forward_speed_mps, cfg.forward_altitude_m,
                       _uniform(rng, cfg.forward_pitch_deg), _uniform(rng, cfg.forward_turn_radius_m),
                       cfg.forward_shutter, "forward flight")


def plan_flyover(rng: np.random.Generator, spec: SceneSpec, cfg: FlightConfig, times: np.ndarray) -> FlightPlan:
    """Straight or lawnmower lines at varying altitude, nadir or near-nadir."""
    needed = cfg.flyover_speed_mps[1] * float(times.max()) + 30.0
    spacing = _uniform(rng, cfg.flyover_line_spacing_m)
    polyline = lawnmower_polyline(rng, spec, needed, spacing, cfg.margin_m)
    return _plan_along(rng, spec, cfg, times, polyline, cfg.flyover_speed_mps, cfg.flyover_altitude_m,
                       _uniform(rng, cfg.flyover_pitch_deg), spacing / 2.0, 0.0, "flyover",
                       base_variation_m=_uniform(rng, cfg.flyover_altitude_variation_m))


PLANNERS = {"orbit": plan_orbit, "forward": plan_forward, "flyover": plan_flyover}
