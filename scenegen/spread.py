"""Evenly spread picks: up to k of n positions, spread over the whole range (frames for validation, statistics)."""

from __future__ import annotations

import numpy as np


def evenly_spread(n: int, k: int) -> list[int]:
    """Up to k of the positions 0 .. n-1, evenly spread, first and last included (all of them when n <= k)."""
    if n <= k:
        return list(range(n))
    return sorted(set(np.linspace(0, n - 1, k).round().astype(int).tolist()))
