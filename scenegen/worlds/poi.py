"""Points of interest that are objects: farmsteads, buildings, landmarks and tree groups a world offers,
and the seeded choice of the one its orbits and flyovers centre on."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

POI_KINDS = ("farmstead", "building", "landmark", "tree_group", "crossing", "point")
# how often each kind is chosen, where the world offers it: objects first, a bare crossing seldom
KIND_WEIGHTS = {"farmstead": 3.0, "building": 2.0, "landmark": 2.0, "tree_group": 2.0, "crossing": 0.5, "point": 0.5}
# the land itself, where surveys fly parkland and forest: a meadow (woods at its edges), woods, park features, seldom a farm
SURVEY_KIND_WEIGHTS = {"farmstead": 0.3, "building": 0.3, "landmark": 2.0, "tree_group": 2.0, "crossing": 0.5,
                       "point": 3.0}
# a construction site: its heaps, pipes and machines, the pad, its cabins; the woods around it seldom
SITE_KIND_WEIGHTS = {"farmstead": 0.3, "building": 1.0, "landmark": 3.0, "tree_group": 0.3, "crossing": 0.3,
                     "point": 2.0}


@dataclass(frozen=True)
class Candidate:
    kind: str
    xy: tuple[float, float]
    name: str = ""

    def __post_init__(self):
        if self.kind not in POI_KINDS:
            raise ValueError(f"unknown point of interest kind {self.kind!r}; expected one of {POI_KINDS}")


def choose_poi(rng: np.random.Generator, candidates: list[Candidate], reach_m: float, fallback_xy,
               kind_weights: dict[str, float] = KIND_WEIGHTS) -> Candidate:
    """One candidate within reach_m of the world's centre (each axis): a kind drawn by ``kind_weights`` among
    the kinds present, then any object of that kind; the fallback point when there is none."""
    near = [c for c in candidates if abs(c.xy[0]) <= reach_m and abs(c.xy[1]) <= reach_m]
    if not near:
        return Candidate("point", tuple(map(float, fallback_xy)))
    kinds = sorted({c.kind for c in near})
    weights = np.array([kind_weights[k] for k in kinds])
    kind = kinds[int(rng.choice(len(kinds), p=weights / weights.sum()))]
    of_kind = [c for c in near if c.kind == kind]
    return of_kind[int(rng.integers(len(of_kind)))]
