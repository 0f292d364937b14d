"""A report plan's budgets share a dataset rendered from the same dataset plan (eval/dataset_folders.py), and never
one from another plan or an edited one."""

from __future__ import annotations

import json
from pathlib import Path

from eval.dataset_folders import dataset_folder
from eval.plan import load_plan
from scenegen.dataset.plan import load_plan as load_dataset_plan

TINY = Path(__file__).resolve().parents[1] / "plans" / "tiny.toml"

REPORT = """
title = "shared pools"
runs = "{root}/runs"
data_dir = "{root}/data"
seeds = [0]
[budget.quick]
max_steps = 4
[budget.cpu]
max_steps = 8
[budget.smoke]
max_steps = 2
datasets = {{ pool = "{other}" }}
[datasets.pool]
plan = "{tiny}"
[experiments.syn]
data = ["pool"]
supervision = "depth"
"""


def _four_frames() -> str:
    text = TINY.read_text()
    assert "\nframes = 3 " in text
    return text.replace("\nframes = 3 ", "\nframes = 4 ", 1)


def _rendered(folder: Path, plan: Path) -> None:
    """What `scenegen dataset` leaves for the lookup to read: dataset.json with the plan's hash."""
    folder.mkdir(parents=True)
    (folder / "dataset.json").write_text(json.dumps({"plan_hash": load_dataset_plan(plan).hash()}))


def test_a_budget_uses_the_folder_another_budget_rendered_from_the_same_plan(tmp_path):
    other = tmp_path / "other.toml"
    other.write_text(_four_frames())
    plan = tmp_path / "report.toml"
    plan.write_text(REPORT.format(root=tmp_path, tiny=TINY, other=other))
    data = tmp_path / "data"
    assert load_plan(plan, "cpu").datasets["pool"].path == data / "cpu" / "pool"      # nothing rendered yet
    _rendered(data / "quick" / "pool", TINY)
    assert load_plan(plan, "cpu").datasets["pool"].path == data / "quick" / "pool"
    assert load_plan(plan, "quick").datasets["pool"].path == data / "quick" / "pool"
    # the smoke budget renders another plan into the same name: the quick folder is not its
    assert load_plan(plan, "smoke").datasets["pool"].path == data / "smoke" / "pool"
    # a budget's own folder, once it exists, stays its own
    (data / "cpu" / "pool").mkdir(parents=True)
    assert load_plan(plan, "cpu").datasets["pool"].path == data / "cpu" / "pool"


def test_an_edited_plan_or_an_unreadable_record_is_never_shared(tmp_path):
    data = tmp_path / "data"
    edited = tmp_path / "edited.toml"
    edited.write_text(TINY.read_text() + "\n")                      # the same plan: only a blank line more
    _rendered(data / "quick" / "pool", edited)
    assert dataset_folder(data, "cpu", "pool", TINY) == data / "quick" / "pool"
    edited.write_text(_four_frames())                                # now another plan
    (data / "quick" / "pool" / "dataset.json").write_text(json.dumps({"plan_hash": load_dataset_plan(edited).hash()}))
    assert dataset_folder(data, "cpu", "pool", TINY) == data / "cpu" / "pool"
    (data / "quick" / "pool" / "dataset.json").write_text("{not json")
    assert dataset_folder(data, "cpu", "pool", TINY) == data / "cpu" / "pool"
