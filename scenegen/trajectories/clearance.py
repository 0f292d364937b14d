"""Collision-freedom: how high a path must fly to keep its clearance above everything beneath it."""

from __future__ import annotations

import numpy as np

from scenegen.errors import UserError
from scenegen.spec import SceneSpec


def surface_under(spec: SceneSpec, xy: np.ndarray, radius_m: float) -> np.ndarray:
    """Highest surface within radius_m of each horizontal point (from the conservative HeightGrid). (N,)."""
    return spec.heights.max_height_near(xy, radius_m)


def choose_altitude(rng: np.random.Generator, spec: SceneSpec, xy: np.ndarray, base_z: np.ndarray,
                    altitude_range: list[float], clearance_m: float, radius_m: float, what: str,
                    climb: bool = False) -> float:
    """Draw an altitude offset a in altitude_range such that base_z + a clears the surface along xy.

    xy: (N, 2) the path's horizontal samples (frames and shutter instants); base_z: (N,) the path's
    height before the offset. When even the top of the range is too low: with climb, the lowest offset that
    clears (the drone climbs over the rooftops); else a UserError.
    """
    lo, hi = altitude_range
    needed = float(np.max(surface_under(spec, xy, radius_m) + clearance_m - base_z))
    if needed > hi and climb:
        rng.uniform(lo, hi)            # the draw is made either way: the seed's later draws do not shift
        return needed
    if needed > hi:
        raise UserError(
            f"the {what} cannot keep {clearance_m:g} m clearance: its altitude range tops out at {hi:g} m but "
            f"the path needs at least {needed:.1f} m above the point of interest (rooftops or hills); "
            f"raise the altitude range or lower the clearance")
    return float(rng.uniform(max(lo, needed), hi))


def clearance_along(spec: SceneSpec, positions: np.ndarray, radius_m: float) -> np.ndarray:
    """Vertical distance from each camera position (N, 3) to the highest surface within radius_m."""
    return positions[:, 2] - surface_under(spec, positions[:, :2], radius_m)


def inside_extent(spec: SceneSpec, xy: np.ndarray, margin_m: float) -> bool:
    xmin, ymin, xmax, ymax = spec.extent
    return bool(np.all((xy[:, 0] >= xmin + margin_m) & (xy[:, 0] <= xmax - margin_m)
                       & (xy[:, 1] >= ymin + margin_m) & (xy[:, 1] <= ymax - margin_m)))
