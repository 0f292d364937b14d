"""Where a report plan's dataset lives: ``<data_dir>/<budget>/<name>``, unless another budget of the same plan
already rendered that dataset from the same dataset plan, whose folder is then used where it is.

Budgets differ in training, not in the datasets they share (the quick and cpu budgets of
experiments/domain_gap.toml render the same pools), and a dataset's files are byte-identical whoever renders
them, so rendering it again for another budget would cost the same minutes for the same bytes. "The same
dataset plan" is the plan's hash (scenegen.dataset.plan.Plan.hash: everything that decides the files), which
`scenegen dataset` records in the folder's dataset.json; a folder from another plan, or from an edited one, is
never taken. A budget's own folder, once it exists, is always its own.
"""

from __future__ import annotations

import json
from pathlib import Path

from scenegen.errors import UserError


def _recorded_hash(folder: Path) -> str | None:
    try:
        return json.loads((folder / "dataset.json").read_text()).get("plan_hash")
    except (OSError, ValueError, AttributeError):
        return None


def dataset_folder(data_dir: Path, budget: str, name: str, dataset_plan: Path) -> Path:
    """The folder of dataset ``name`` for ``budget``: its own, or another budget's with the same plan hash."""
    own = data_dir / budget / name
    if own.exists() or not data_dir.is_dir() or not dataset_plan.is_file():
        return own
    others = sorted(p / name for p in data_dir.iterdir() if p.is_dir() and p.name != budget)
    found = [p for p in others if (p / "dataset.json").is_file()]
    if not found:
        return own
    from scenegen.dataset.plan import load_plan

    try:
        wanted = load_plan(dataset_plan).hash()
    except UserError:           # a broken plan is reported where the dataset is made, in its own words
        return own
    return next((p for p in found if _recorded_hash(p) == wanted), own)
