"""Trees with structure: a tapered trunk, branches and gapped crowns of displaced leaf clusters (or tiers of
jagged cones for conifers), per species and age; built for many trees of one species at once.

A crown is not one closed surface: its leaf clusters are lumpy spheres set inside the crown's envelope,
so light and the camera see through the gaps onto the branches, the trunk and the ground below. Each
tree draws one blend weight (scenegen.spec) for its foliage, so neighbouring trees differ in hue, and
the top of a crown leans towards the lighter partner.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from scenegen.worlds.parts import Part, concat_parts, faceted

from scenegen.worlds.shapes import lumpy_spheres, tubes

TRUNK_SINK_M = 0.3


@dataclass(frozen=True)
class Species:
    """The shape of one kind of tree at full size; ``age`` in add_trees scales a tree below or above it.

    form: 'broadleaf' (clusters in an ellipsoid), 'columnar' (clusters stacked on the axis), 'conifer'
    (tiers of jagged cones), 'pine' (bare trunk, flat clusters on top), 'bush' (clusters on the ground).
    """

    form: str
    foliage: str                          # palette kind of the crown
    bark: str                             # palette kind of trunk and branches
    height_m: tuple[float, float]         # total height of a full-grown tree
    crown_width: tuple[float, float]      # crown diameter / total height
    crown_base: float                     # where the crown starts, as a share of the height
    clusters: int                         # leaf clusters per crown (tiers for conifers)
    cluster_size: float                   # cluster radius / crown radius
    branches: int                         # visible branches from the trunk to clusters
    cluster_level: int = 1                # icosphere subdivision of a cluster: 0 = 20 faces, 1 = 80


SPECIES: dict[str, Species] = {
    # many small clusters (icosahedra, shaded smooth by their normals) read as a crown with clumps and gaps
    "oak": Species("broadleaf", "leaves", "bark", (14.0, 22.0), (0.75, 1.0), 0.28, 16, 0.37, 6, 0),
    "beech": Species("broadleaf", "leaves", "bark", (18.0, 28.0), (0.55, 0.7), 0.3, 14, 0.35, 5, 0),
    "maple": Species("broadleaf", "leaves", "bark", (12.0, 18.0), (0.6, 0.8), 0.25, 13, 0.37, 5, 0),
    "birch": Species("broadleaf", "leaves", "birch_bark", (12.0, 18.0), (0.3, 0.42), 0.35, 11, 0.36, 4, 0),
    "fruit": Species("broadleaf", "leaves", "bark", (3.5, 5.0), (0.8, 1.0), 0.3, 8, 0.42, 3, 0),
    "poplar": Species("columnar", "leaves", "bark", (18.0, 26.0), (0.18, 0.25), 0.12, 10, 0.55, 0, 0),
    "conifer": Species("conifer", "needles", "bark", (14.0, 24.0), (0.3, 0.4), 0.1, 7, 0.0, 0),
    "pine": Species("pine", "needles", "bark", (15.0, 22.0), (0.3, 0.4), 0.62, 7, 0.4, 4, 0),
    "bush": Species("bush", "hedge", "bark", (1.2, 3.0), (1.1, 1.6), 0.0, 6, 0.48, 0, 0),
}


def _sphere_directions(rng: np.random.Generator, shape: tuple[int, int], up_bias: float) -> np.ndarray:
    """Random unit vectors (..., 3), z pushed towards +1 by up_bias in [0, 1] (crowns grow up and out)."""
    d = rng.normal(size=shape + (3,))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    d[..., 2] = d[..., 2] * (1.0 - up_bias) + up_bias * np.abs(d[..., 2])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _jagged_cone_template(sides: int, inner: float = 0.62, droop: float = 0.12) -> tuple[np.ndarray, np.ndarray]:
    """A cone (base z = 0, apex z = 1) whose rim alternates between radius 1 and ``inner`` and whose outer
    points droop: the bough tips of a spruce tier. (sides + 1, 3), (sides, 3) outward faces."""
    a = np.arange(sides) * 2 * np.pi / sides
    r = np.where(np.arange(sides) % 2 == 0, 1.0, inner)
    z = np.where(np.arange(sides) % 2 == 0, -droop, 0.0)
    v = np.concatenate([np.stack([r * np.cos(a), r * np.sin(a), z], axis=1), [[0.0, 0.0, 1.0]]])
    f = np.array([[i, (i + 1) % sides, sides] for i in range(sides)], dtype=np.int64)
    return v, f


def build_trees(rng: np.random.Generator, species: Species, xy: np.ndarray, ground: np.ndarray, age: np.ndarray,
                foliage_tile: float, bark_tile: float, detail: float = 1.0, crown_shading: float = 0.0) -> tuple[Part, Part]:
    """(crowns, trunks and branches) of trees of one species at xy (N, 2) on ground heights (N,), with age
    factors (N,) (1 = full grown). ``detail`` < 1 builds a crown of fewer, larger clusters (level of
    detail for trees that are seen only from afar or only from above, inside a wood). ``crown_shading`` is the
    share of a leaf cluster's shading normal taken from its crown's envelope (0: each cluster lit as a clump of
    its own; 1: the crown lit as one); it changes no draw."""
    n = len(xy)
    height = rng.uniform(*species.height_m, n) * age
    radius = 0.5 * height * rng.uniform(*species.crown_width, n)
    base = height * species.crown_base
    crown_h = np.maximum(height - base, 0.5)
    trunk_r = np.clip(0.018 * height * np.sqrt(age), 0.06, 0.7)
    hue = rng.random(n)                                            # blend weight of each tree's foliage
    k = max(3, int(round(species.clusters * detail)))
    if detail < 1.0:
        species = dataclasses.replace(species, clusters=k, branches=min(species.branches, k - 1),
                                      cluster_size=min(species.cluster_size * (species.clusters / k) ** 0.33, 0.65))
    centre = np.c_[xy, ground + base + 0.5 * crown_h]              # crown envelope centre
    if species.form == "conifer":
        crowns, tops = _conifer_tiers(rng, species, xy, ground, base, crown_h, radius, foliage_tile, hue)
    else:
        cluster_centres, cluster_radii = _cluster_layout(rng, species, centre, radius, crown_h, k)
        z_frac = (cluster_centres[..., 2] - centre[:, None, 2]) / (0.5 * crown_h[:, None])     # -1 bottom .. 1 top
        weights = np.clip(hue[:, None] + 0.2 * z_frac, 0.0, 1.0)
        envelope = ((np.repeat(centre, k, axis=0), np.repeat(np.c_[radius, radius, 0.5 * crown_h], k, axis=0))
                    if crown_shading > 0.0 else None)
        crowns = lumpy_spheres(rng, cluster_centres.reshape(-1, 3), cluster_radii.reshape(-1, 3), foliage_tile,
                               level=species.cluster_level, roughness=0.3, flatten=0.7, weights=weights.reshape(-1, 1),
                               envelope=envelope, envelope_share=crown_shading)
        tops = cluster_centres
    wood = [] if species.form == "bush" else [_trunks(xy, ground, base, crown_h, trunk_r, species, bark_tile)]
    if species.branches and species.form != "bush":
        wood.append(_branches(rng, xy, ground, base, crown_h, trunk_r, tops, species.branches, bark_tile))
    return crowns, concat_parts(wood)


def _cluster_layout(rng, species: Species, centre, radius, crown_h, k):
    """Centres (N, K, 3) and radii (N, K, 3) of the leaf clusters inside each crown envelope."""
    n = len(centre)
    env = np.stack([radius, radius, 0.5 * crown_h], axis=1)                    # envelope half-axes (N, 3)
    if species.form == "columnar":
        t = (np.arange(k) + 0.5) / k * 2.0 - 1.0                                 # stacked from bottom to top
        offsets = np.zeros((n, k, 3))
        offsets[..., 2] = t[None] * 0.8
        offsets[..., :2] = rng.normal(0.0, 0.25, (n, k, 2))
        size = species.cluster_size * (1.0 - 0.35 * np.abs(t))[None, :, None] * np.ones((n, k, 1))
    elif species.form == "pine":
        offsets = _sphere_directions(rng, (n, k), 0.9) * rng.uniform(0.3, 0.75, (n, k, 1))
        offsets[..., 2] *= 0.5
        size = species.cluster_size * rng.uniform(0.8, 1.2, (n, k, 1))
    else:
        up = 0.55 if species.form == "bush" else 0.35
        offsets = _sphere_directions(rng, (n, k), up) * rng.uniform(0.35, 0.68, (n, k, 1))
        offsets[:, 0] = [0.0, 0.0, 0.5]                                          # the crown's top
        size = species.cluster_size * rng.uniform(0.8, 1.2, (n, k, 1))
    centres = centre[:, None, :] + offsets * env[:, None, :]
    horizontal = size[..., 0] * radius[:, None]
    vertical = np.minimum(horizontal * rng.uniform(0.7, 0.95, (n, k)), size[..., 0] * 0.5 * crown_h[:, None] * 1.3)
    if species.form == "pine":
        vertical = horizontal * 0.45
    return centres, np.stack([horizontal, horizontal, vertical], axis=-1)


def _conifer_tiers(rng, species: Species, xy, ground, base, crown_h, radius, tile, hue):
    """Stacked jagged cones from the crown base to the top, narrowing upwards: (crowns Part, tier centres)."""
    n, k = len(xy), species.clusters
    v, f = _jagged_cone_template(12)
    t = np.arange(k) / k                                                        # 0 lowest tier .. top
    tier_r = radius[:, None] * (1.0 - 0.82 * t[None]) * rng.uniform(0.85, 1.1, (n, k))
    tier_z = ground[:, None] + base[:, None] + crown_h[:, None] * t[None] * 0.88
    tier_h = crown_h[:, None] / k * 2.2 * np.ones((1, k))
    yaw = rng.uniform(0, 2 * np.pi, (n, k))
    local = v[None, None] * np.stack([tier_r, tier_r, tier_h], axis=-1)[:, :, None, :]
    c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
    x = c * local[..., 0] - s * local[..., 1] + xy[:, None, None, 0]
    y = s * local[..., 0] + c * local[..., 1] + xy[:, None, None, 1]
    verts = np.stack([x, y, local[..., 2] + tier_z[..., None]], axis=-1).reshape(n * k, len(v), 3)
    weights = np.clip(hue[:, None] + 0.25 * (t[None] - 0.5), 0.0, 1.0).reshape(-1, 1)
    tops = np.stack([np.broadcast_to(xy[:, None, 0], (n, k)), np.broadcast_to(xy[:, None, 1], (n, k)), tier_z], -1)
    return faceted(verts, f, tile, weights=weights), tops


def _trunks(xy, ground, base, crown_h, trunk_r, species: Species, tile) -> Part:
    """Tapered trunks from below the ground into the crown (conifers and columnar trees: to near the top)."""
    reach = 0.85 if species.form in ("conifer", "columnar") else 0.45
    p0 = np.c_[xy, ground - TRUNK_SINK_M]
    p1 = np.c_[xy, ground + base + reach * crown_h]
    return tubes(p0, p1, trunk_r, trunk_r * 0.45, 6, tile)


def _branches(rng, xy, ground, base, crown_h, trunk_r, tops, count: int, tile) -> Part:
    """Branches from the trunk (low in the crown) out to the first ``count`` clusters after the top one."""
    n = len(xy)
    targets = tops[:, 1:1 + count].reshape(-1, 3)
    m = targets.shape[0] // n
    start_z = ground[:, None] + base[:, None] + crown_h[:, None] * rng.uniform(0.0, 0.3, (n, m))
    starts = np.stack([np.repeat(xy[:, 0:1], m, 1), np.repeat(xy[:, 1:2], m, 1), start_z], -1).reshape(-1, 3)
    # stop short of the cluster centre: the branch ends inside the leaves
    ends = starts + 0.8 * (targets - starts)
    r = np.repeat(trunk_r, m)
    return tubes(starts, ends, 0.4 * r, 0.15 * r, 4, tile)
