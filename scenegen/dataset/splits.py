"""Train/val/test split by world, decided by the plan alone (never by frame, never by completion order).

Counts follow the fractions by largest remainder. Worlds are stratified: each group's worlds are
shuffled (seeded by the split seed and the group's place) and spread evenly over [0, 1); taking the
worlds in that order, test first, then val, then train, gives every split its share of every group.
"""

from __future__ import annotations

import math

import numpy as np

SPLITS = ("train", "val", "test")
_ORDER = ("test", "val", "train")


def split_counts(fractions: dict[str, float], n: int) -> dict[str, int]:
    """Whole numbers of worlds per split adding up to n, as close to fractions * n as possible."""
    exact = {s: fractions.get(s, 0.0) * n for s in SPLITS}
    counts = {s: math.floor(exact[s] + 1e-9) for s in SPLITS}
    left = n - sum(counts.values())
    by_remainder = sorted(SPLITS, key=lambda s: (-(exact[s] - counts[s]), SPLITS.index(s)))
    for s in by_remainder[:max(left, 0)]:
        counts[s] += 1
    return counts


def assign_splits(group_sizes: list[int], fractions: dict[str, float], seed: int) -> list[str]:
    """The split of every world, worlds listed group after group in plan order."""
    n = sum(group_sizes)
    keys, start = [], 0
    for gi, m in enumerate(group_sizes):
        rank = np.empty(m, dtype=np.int64)
        rank[np.random.default_rng([seed, gi]).permutation(m)] = np.arange(m)
        keys += [((int(rank[j]) + 0.5) / m, gi, start + j) for j in range(m)]
        start += m
    counts = split_counts(fractions, n)
    labels = [""] * n
    ordered = [world for _, _, world in sorted(keys)]
    pos = 0
    for s in _ORDER:
        for world in ordered[pos:pos + counts[s]]:
            labels[world] = s
        pos += counts[s]
    return labels
