"""The task list of a plan: one task per sequence (world seed, flight, split, variant), in a fixed order.

World k of the plan (groups in order, worlds of a group in order) takes seed ``seeds[0] + k``; a
variant keeps its world's seed, trajectory and split. Base sequences come first, then each variant's.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from scenegen.dataset.plan import RANGE_RENDER_KEYS, Plan
from scenegen.dataset.splits import assign_splits
from scenegen.dataset.variants import BuildingRemoval, removal_seed, world_overrides
from scenegen.errors import UserError

SEQUENCES_DIR = "sequences"


@dataclass(frozen=True)
class Task:
    """One sequence to render; ``path`` is relative to the dataset root."""

    name: str
    group: str
    scene: str
    trajectory: str
    seed: int
    frames: int
    split: str
    render: dict                       # RenderConfig settings: the plan's [render], then the group's own
    world: dict                        # WorldConfig settings: the plan's and group's, then the variant's
    flight: dict
    variant: str | None = None
    base: str | None = None            # for a variant: the name of the sequence of the unchanged world
    removal: dict | None = None        # BuildingRemoval fields, for a variant that removes buildings
    changes: dict = field(default_factory=dict)

    @property
    def path(self) -> str:
        return f"{SEQUENCES_DIR}/{self.name}"

    def render_values(self) -> dict:
        """The RenderConfig of this task as plain values (output folder relative to the dataset root)."""
        return dict(self.render) | {"scene": self.scene, "trajectory": self.trajectory, "frames": self.frames,
                                    "seed": self.seed, "out": self.path, "world": dict(self.world),
                                    "flight": dict(self.flight)}

    def edit(self) -> BuildingRemoval | None:
        return BuildingRemoval(**self.removal) if self.removal else None

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, d: dict) -> "Task":
        return cls(**d)


RENDER_DRAW_SALT = 4111


def drawn_render(render: dict, seed: int) -> dict:
    """The plan's [render] settings for the world of this seed: every range of RANGE_RENDER_KEYS becomes the value
    the world draws from it (the same seed always draws the same value)."""
    out = dict(render)
    rng = np.random.default_rng([int(seed), RENDER_DRAW_SALT])
    for key in RANGE_RENDER_KEYS:
        if isinstance(out.get(key), list):
            out[key] = round(float(rng.uniform(*out[key])), 3)
    return out


def plan_tasks(plan: Plan) -> list[Task]:
    """Every sequence of the plan, base worlds first, then the variants."""
    splits = assign_splits([g.count for g in plan.groups], plan.split, plan.split_seed)
    bases: dict[str, list[Task]] = {}
    k = 0
    for g in plan.groups:
        bases[g.name] = []
        for _ in range(g.count):
            seed = plan.seeds[0] + k
            bases[g.name].append(Task(f"{g.name}-{seed:06d}", g.name, g.scene, g.trajectory, seed, g.frames,
                                      splits[k], drawn_render(plan.render | g.render, seed), g.world, g.flight))
            k += 1
    tasks = [t for g in plan.groups for t in bases[g.name]]
    for v in plan.variants:
        for group in v.of:
            for base in bases[group][:v.count]:
                removal = None
                if "remove_buildings" in v.changes:
                    removal = {"share": v.changes["remove_buildings"], "seed": removal_seed(base.seed, v.name)}
                tasks.append(Task(f"{base.name}-{v.name}", base.group, base.scene, base.trajectory, base.seed,
                                  base.frames, base.split, base.render, base.world | world_overrides(v.changes),
                                  base.flight, v.name, base.name, removal, dict(v.changes)))
    names = [t.name for t in tasks]
    if len(set(names)) != len(names):
        twice = next(n for n in names if names.count(n) > 1)
        raise UserError(f"the plan gives two sequences the name {twice!r}; rename a group or a variant")
    return tasks
