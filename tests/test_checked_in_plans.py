"""Every plan checked in under plans/ and experiments/ parses: a dataset plan or a domain-gap plan that a commit
broke (a renamed key, a dataset pointing at a missing plan, an experiment on an unknown dataset) fails here, not
an hour into a report."""

from __future__ import annotations

from pathlib import Path

import pytest

from eval.plan import load_plan as load_report_plan
from eval.plan_extends import read_plan_toml
from scenegen.dataset.plan import load_plan as load_dataset_plan

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("path", sorted((ROOT / "plans").glob("*.toml")), ids=lambda p: p.name)
def test_every_dataset_plan_parses(path):
    assert load_dataset_plan(path).n_worlds() > 0


@pytest.mark.parametrize("path", sorted((ROOT / "experiments").glob("*.toml")), ids=lambda p: p.name)
def test_every_budget_of_every_report_plan_loads(path, monkeypatch):
    monkeypatch.chdir(ROOT)                    # the plans name their files relative to the project
    for budget in read_plan_toml(path.relative_to(ROOT)).get("budget", {}):
        plan = load_report_plan(path.relative_to(ROOT), budget)
        assert plan.experiments, f"[budget.{budget}] of {path.name} has no experiments"
        for entry in plan.datasets.values():
            assert entry.plan.is_file(), f"[datasets.{entry.name}] of {path.name}: {entry.plan} is missing"
