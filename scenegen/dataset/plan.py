"""The dataset plan: a TOML file describing the mix of worlds and flights, parsed and checked in full.

A plan names groups of sequences (scene kind x trajectory kind x count), the frames per sequence, the
render settings they share, the seed range the worlds take their seeds from, a train/val/test split by
world, and variants (the same world under other weather or time of day, or with buildings removed).
Every mistake is one UserError sentence naming the key, raised before anything is rendered or written.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

from scenegen.config import build_dataclass, load_toml
from scenegen.dataset.splits import SPLITS, split_counts
from scenegen.errors import UserError
from scenegen.trajectories import TRAJECTORY_KINDS
from scenegen.trajectories.config import FlightConfig
from scenegen.worlds import WORLD_KINDS
from scenegen.worlds.config import WorldConfig

# RenderConfig keys a plan may not set in [render]: each sequence's own, or the dataset's.
PER_SEQUENCE_KEYS = ("scene", "trajectory", "frames", "seed", "out", "world", "flight", "overwrite")
# [render] keys a plan may give as a range [low, high]: each world draws its own value from its seed (a camera
# randomised over the range; scenegen/dataset/tasks.py draws it).
RANGE_RENDER_KEYS = {"hfov_deg": (1.0, 170.0)}
# [render] keys a group may set for its own sequences (its `render` table): the camera chain's tone and noise, so
# that in a plan for several targets each target's worlds are metered and exposed like its own photos; the size,
# camera and depth range stay the plan's, which every sequence of a dataset shares.
GROUP_RENDER_KEYS = ("metering_lightness", "exposure", "auto_exposure", "auto_white_balance", "vignetting",
                     "sensor_noise", "iso", "jpeg_quality")
_NAME = re.compile(r"[a-z0-9][a-z0-9_-]*")

_TOP_KEYS = ("name", "seeds", "frames", "render", "world", "flight", "groups", "split", "variants", "resources")
_GROUP_KEYS = ("name", "scene", "trajectory", "count", "frames", "world", "flight", "render")
_SPLIT_KEYS = SPLITS + ("seed",)
_RESOURCE_KEYS = ("cpus", "memory_gb")
CHANGE_KEYS = ("sun_elevation_deg", "sun_azimuth_deg", "sky", "haze_distance_m", "rain", "remove_buildings")
_VARIANT_KEYS = ("name", "of", "count") + CHANGE_KEYS


@dataclass(frozen=True)
class Group:
    """`count` sequences of one scene kind flown with one trajectory kind."""

    name: str
    scene: str
    trajectory: str
    count: int
    frames: int
    world: dict = field(default_factory=dict)     # [world] overrides: the plan's, then the group's
    flight: dict = field(default_factory=dict)
    render: dict = field(default_factory=dict)    # the group's own GROUP_RENDER_KEYS, over the plan's [render]

    def to_json(self) -> dict:
        """As stored in the plan's hash: without an empty render table, so that plans without one keep their hash."""
        d = asdict(self)
        if not d["render"]:
            d.pop("render")
        return d


@dataclass(frozen=True)
class Variant:
    """The first `count` worlds of each group in `of`, again, with `changes` (keys of CHANGE_KEYS)."""

    name: str
    of: tuple[str, ...]
    count: int | None                              # None: every world of those groups
    changes: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Resources:
    """What one task needs, declared to Ray (a local pool runs one task per worker)."""

    cpus: float = 1.0
    memory_gb: float = 2.0


@dataclass
class Plan:
    name: str
    seeds: tuple[int, int]                          # [first, stop): one seed per world, in plan order
    render: dict                                    # RenderConfig settings shared by every sequence
    groups: list[Group]
    split: dict[str, float]
    split_seed: int
    variants: list[Variant]
    resources: Resources

    def n_worlds(self) -> int:
        return sum(g.count for g in self.groups)

    def to_json(self) -> dict:
        return {
            "name": self.name, "seeds": list(self.seeds), "render": self.render,
            "groups": [g.to_json() for g in self.groups],
            "split": dict(self.split), "split_seed": self.split_seed,
            "variants": [asdict(v) | {"of": list(v.of)} for v in self.variants],
            "resources": asdict(self.resources),
        }

    def hash(self) -> str:
        """sha256 of everything that decides the files (not the name, not the resources)."""
        d = self.to_json()
        d.pop("name")
        d.pop("resources")
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


# ---------------------------------------------------------------- small checked readers

def _table(value, where: str) -> dict:
    if not isinstance(value, dict):
        raise UserError(f"{where} must be a table")
    return value


def _check_keys(table, allowed: tuple[str, ...], where: str) -> dict:
    for key in _table(table, where):
        if key not in allowed:
            raise UserError(f"unknown key {key!r} in {where}; known keys: {', '.join(allowed)}")
    return table


def _int(value, key: str, where: str, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise UserError(f"{key} in {where} must be a whole number, got {value!r}")
    if minimum is not None and value < minimum:
        what = "positive" if minimum == 1 else f"at least {minimum}"
        raise UserError(f"{key} in {where} must be {what}, got {value}")
    return value


def _number(value, key: str, where: str, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
        raise UserError(f"{key} in {where} must be a number in [{low:g}, {high:g}], got {value!r}")
    return float(value)


def _name(value, key: str, where: str) -> str:
    if not isinstance(value, str) or not _NAME.fullmatch(value):
        raise UserError(f"{key} in {where} must be a lower-case name of letters, digits, '-' and '_', got {value!r}")
    return value


def _checked_tables(world: dict, flight: dict, where: str) -> None:
    """Build the WorldConfig and FlightConfig once so that a bad [world] or [flight] key fails now."""
    build_dataclass(WorldConfig, world, f"[world] of {where}")
    build_dataclass(FlightConfig, flight, f"[flight] of {where}")


# ---------------------------------------------------------------- sections

def _groups(raw, frames: int, world: dict, flight: dict, where: str) -> list[Group]:
    if not isinstance(raw, list) or not raw:
        raise UserError(f"{where} needs at least one [[groups]] table (scene, trajectory, count)")
    groups = []
    for i, table in enumerate(raw, 1):
        here = f"[[groups]] #{i} of {where}"
        _check_keys(table, _GROUP_KEYS, here)
        for key in ("scene", "trajectory", "count"):
            if key not in table:
                raise UserError(f"{here} has no {key!r}; every group names scene, trajectory and count")
        scene, trajectory = table["scene"], table["trajectory"]
        if scene not in WORLD_KINDS:
            raise UserError(f"unknown scene {scene!r} in {here}; choose one of {', '.join(WORLD_KINDS)}")
        if trajectory not in TRAJECTORY_KINDS:
            raise UserError(f"unknown trajectory {trajectory!r} in {here}; choose one of {', '.join(TRAJECTORY_KINDS)}")
        name = _name(table.get("name", f"{scene}-{trajectory}"), "name", here)
        g_world = world | _table(table.get("world", {}), f"[world] of {here}")
        g_flight = flight | _table(table.get("flight", {}), f"[flight] of {here}")
        _checked_tables(g_world, g_flight, here)
        g_render = dict(_table(table.get("render", {}), f"[render] of {here}"))
        for key in g_render:
            if key not in GROUP_RENDER_KEYS:
                raise UserError(f"{key!r} in the render table of {here} cannot differ between groups; a group may "
                                f"set {', '.join(GROUP_RENDER_KEYS)} (the rest goes in the plan's [render])")
        groups.append(Group(name, scene, trajectory, _int(table["count"], "count", here, 1),
                            _int(table.get("frames", frames), "frames", here, 1), g_world, g_flight, g_render))
    names = [g.name for g in groups]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise UserError(f"group name {twice[0]!r} is used twice in {where}; give each group its own name")
    return groups


def _split(raw, n_worlds: int, where: str) -> tuple[dict[str, float], int]:
    table = _check_keys(raw, _SPLIT_KEYS, f"[split] of {where}")
    fractions = {s: _number(table.get(s, 0.0), s, f"[split] of {where}", 0.0, 1.0) for s in SPLITS}
    if abs(sum(fractions.values()) - 1.0) > 1e-6:
        raise UserError(f"[split] of {where} must add up to 1 (train + val + test), "
                        f"got {sum(fractions.values()):g}")
    counts = split_counts(fractions, n_worlds)
    for s in SPLITS:
        if fractions[s] > 0 and counts[s] == 0:
            raise UserError(f"split {s} = {fractions[s]:g} of {n_worlds} worlds is less than one world in {where}; "
                            f"plan more sequences, raise it or set it to 0")
    return fractions, _int(table.get("seed", 0), "seed", f"[split] of {where}", 0)


def _changes(table: dict, here: str) -> dict:
    changes = {}
    for key in ("sun_elevation_deg", "sun_azimuth_deg"):
        if key in table:
            high = 90.0 if key == "sun_elevation_deg" else 360.0
            value = table[key]
            pair = value if isinstance(value, list) else [value, value]
            if len(pair) != 2:
                raise UserError(f"{key} in {here} must be a number or a range [low, high]")
            low_v, high_v = (_number(v, key, here, 0.0, high) for v in pair)
            if low_v > high_v:
                raise UserError(f"{key} in {here} must be a range [low, high] with low <= high, got {value}")
            changes[key] = [low_v, high_v]
    if "sky" in table:
        if table["sky"] not in ("clear", "overcast"):
            raise UserError(f"sky in {here} must be 'clear' or 'overcast', got {table['sky']!r}")
        changes["sky"] = table["sky"]
    if "haze_distance_m" in table:
        changes["haze_distance_m"] = _number(table["haze_distance_m"], "haze_distance_m", here, 0.0, 1e6)
    if "rain" in table:
        if not isinstance(table["rain"], bool):
            raise UserError(f"rain in {here} must be true or false, got {table['rain']!r}")
        changes["rain"] = table["rain"]
    if "remove_buildings" in table:
        share = _number(table["remove_buildings"], "remove_buildings", here, 0.0, 1.0)
        if share == 0.0:
            raise UserError(f"remove_buildings in {here} must be a share in (0, 1]; 0 removes nothing")
        changes["remove_buildings"] = share
    if not changes:
        raise UserError(f"{here} changes nothing; give at least one of {', '.join(CHANGE_KEYS)}")
    if changes.get("sky") == "clear" and changes.get("rain"):
        raise UserError(f"{here} asks for rain under a clear sky; rain brings an overcast sky")
    if changes.get("haze_distance_m") == 0.0 and changes.get("rain"):
        raise UserError(f"{here} asks for rain without haze; rain brings mist, so give haze_distance_m > 0")
    return changes


def _variants(raw, groups: list[Group], where: str) -> list[Variant]:
    if not isinstance(raw, list):
        raise UserError(f"variants in {where} must be a list of [[variants]] tables")
    by_name = {g.name: g for g in groups}
    variants = []
    for i, table in enumerate(raw, 1):
        here = f"[[variants]] #{i} of {where}"
        _check_keys(table, _VARIANT_KEYS, here)
        if "name" not in table:
            raise UserError(f"{here} has no name; every variant is named (it becomes part of the sequence names)")
        name = _name(table["name"], "name", here)
        of = table.get("of", list(by_name))
        if not isinstance(of, list) or not of or not all(isinstance(g, str) for g in of):
            raise UserError(f"of in {here} must be a list of group names")
        for g in of:
            if g not in by_name:
                raise UserError(f"{here} names group {g!r}, which the plan does not have; groups: {', '.join(by_name)}")
        count = None
        if "count" in table:
            count = _int(table["count"], "count", here, 1)
            small = [g for g in of if by_name[g].count < count]
            if small:
                raise UserError(f"{here} asks for {count} worlds of group {small[0]!r}, which has only "
                                f"{by_name[small[0]].count}")
        variants.append(Variant(name, tuple(of), count, _changes(table, here)))
    names = [v.name for v in variants]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise UserError(f"variant name {twice[0]!r} is used twice in {where}; give each variant its own name")
    return variants


def _seeds(raw, n_worlds: int, where: str) -> tuple[int, int]:
    if not (isinstance(raw, list) and len(raw) == 2):
        raise UserError(f"seeds in {where} must be a range [first, stop) of two whole numbers, got {raw!r}")
    first, stop = (_int(v, "seeds", where, 0) for v in raw)
    if stop - first < n_worlds:
        raise UserError(f"seeds [{first}, {stop}) in {where} hold {max(stop - first, 0)} seeds but the plan asks "
                        f"for {n_worlds} worlds; widen the range to at least [{first}, {first + n_worlds})")
    return first, stop


def parse_plan(raw: dict, where: str, default_name: str = "plan") -> Plan:
    """A checked Plan from the TOML document raw (where names it in messages)."""
    _check_keys(raw, _TOP_KEYS, where)
    frames = _int(raw.get("frames", 12), "frames", where, 1)
    render = dict(_table(raw.get("render", {}), f"[render] of {where}"))
    for key in PER_SEQUENCE_KEYS:
        if key.replace("_", "-") in render or key in render:
            raise UserError(f"[render] of {where} may not set {key!r}: the plan sets it for each sequence")
    for key, (low, high) in RANGE_RENDER_KEYS.items():
        value = render.get(key)
        if isinstance(value, list):
            if len(value) != 2:
                raise UserError(f"{key} in [render] of {where} must be a number or a range [low, high], got {value}")
            a, b = (_number(v, key, f"[render] of {where}", low, high) for v in value)
            if a > b:
                raise UserError(f"{key} in [render] of {where} must be a range [low, high] with low <= high, got {value}")
    world = dict(_table(raw.get("world", {}), f"[world] of {where}"))
    flight = dict(_table(raw.get("flight", {}), f"[flight] of {where}"))
    groups = _groups(raw.get("groups"), frames, world, flight, where)
    n_worlds = sum(g.count for g in groups)
    if "seeds" not in raw:
        raise UserError(f"{where} has no seeds = [first, stop); every world takes its own seed from that range")
    seeds = _seeds(raw["seeds"], n_worlds, where)
    split, split_seed = _split(raw.get("split", {"train": 1.0}), n_worlds, where)
    variants = _variants(raw.get("variants", []), groups, where)
    res = _check_keys(raw.get("resources", {}), _RESOURCE_KEYS, f"[resources] of {where}")
    resources = Resources(_number(res.get("cpus", 1.0), "cpus", f"[resources] of {where}", 0.01, 1024),
                          _number(res.get("memory_gb", 2.0), "memory_gb", f"[resources] of {where}", 0.01, 4096))
    name = _name(raw.get("name", default_name), "name", where)
    return Plan(name, seeds, render, groups, split, split_seed, variants, resources)


def load_plan(path: str | Path) -> Plan:
    """Read and check the plan file at path."""
    path = Path(path)
    stem = re.sub(r"[^a-z0-9_-]+", "-", path.stem.lower()).strip("-") or "plan"
    return parse_plan(load_toml(path), f"plan {path}", stem)
