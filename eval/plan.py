"""The domain-gap plan (TOML): sequences (where they are, how to make them), experiments, report sections, budgets.

Layout (see experiments/domain_gap.toml for a complete example)::

    title = "..."; runs = "runs/domain-gap"; data_dir = "data/domain-gap"
    [budget.<name>]        training/eval sizes; "smoke" and "full" are the usual two
    [sequences.<name>]     kind = "synthetic" | "real"; path = folder (optional); make = {...} (optional)
    [experiments.<name>]   data = [...], real = [...], mix = r, init = "<experiment>" (fine-tuning)
    [matrix]               test = [...]; sim_only, real_only, mixes = [...], synthetic_test, real_test
    [generalisation]       model, a, b (sequence names)
    [features]             synthetic, real (sequences), models = [...]
    [sgbm]                 test = [...], compare = "<experiment>"
    [qualitative]          model = "<experiment>"

Every name a section mentions must be defined; a mistake is a UserError naming the key.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from scenegen.config import load_toml
from scenegen.errors import UserError


@dataclass
class Budget:
    """How big each step of the plan is."""

    resolution: str = "192x96"         # training and inference resolution (multiples of 32)
    batch_size: int = 4
    max_steps: int = 2000
    epochs: int = 20
    finetune_epochs: int = 4
    finetune_steps: int = 300           # steps of one fine-tuning "epoch"
    eval_frames: int = 0                # frames per test sequence (0: all)
    feature_frames: int = 32            # frames per set for the Frechet distance
    frames: int = 0                     # > 0: synthetic sequences are made with this many frames
    render_resolution: str = ""         # non-empty: synthetic sequences are made at this resolution
    samples: int = 0                    # > 0: render samples
    real_frames: int = 0                # > 0: at most this many photos per real sequence
    real_width: int = 0                 # > 0: real sequences are made this wide
    engine: str = ""                    # non-empty: overrides the synthetic engine (e.g. "raycast")
    device: str = "auto"
    precision: str = "fp32"             # training precision: fp32 or bf16 (see `scenegen train --precision`)


@dataclass
class SequenceEntry:
    name: str
    kind: str
    path: Path
    make: dict | None


@dataclass
class Experiment:
    name: str
    data: list[str] = field(default_factory=list)
    real: list[str] = field(default_factory=list)
    mix: float | None = None
    init: str = ""
    label: str = ""


@dataclass
class Plan:
    path: Path
    title: str
    budget_name: str
    budget: Budget
    runs: Path
    sequences: dict[str, SequenceEntry]
    experiments: dict[str, Experiment]
    matrix: dict
    generalisation: dict
    features: dict
    sgbm: dict
    qualitative: dict
    raw: dict

    def run_dir(self, experiment: str) -> Path:
        return self.runs / self.budget_name / experiment

    def test_sequences(self) -> list[str]:
        names = list(self.matrix.get("test", []))
        for extra in self.sgbm.get("test", []):
            if extra not in names:
                names.append(extra)
        return names


def _require_names(where: str, names, known: dict, what: str) -> None:
    for n in names:
        if n not in known:
            raise UserError(f"plan: {where} names {what} {n!r}, which the plan does not define; "
                            f"define it or use one of {', '.join(sorted(known)) or '(none)'}")


def _budget(raw: dict, name: str) -> Budget:
    tables = raw.get("budget", {})
    if name not in tables:
        raise UserError(f"plan has no budget {name!r}; choose one of {', '.join(sorted(tables)) or '(none)'}")
    values = dict(tables[name])
    known = set(Budget.__dataclass_fields__)
    unknown = set(values) - known
    if unknown:
        raise UserError(f"plan: [budget.{name}] has unknown keys {sorted(unknown)}; known: {', '.join(sorted(known))}")
    return Budget(**values)


def load_plan(path: str | Path, budget: str = "full") -> Plan:
    """Read and check a plan file; relative paths are taken from the current folder."""
    path = Path(path)
    raw = load_toml(path)
    b = _budget(raw, budget)
    data_dir = Path(raw.get("data_dir", "data/domain-gap"))
    sequences = {}
    for name, entry in raw.get("sequences", {}).items():
        kind = entry.get("kind")
        if kind not in ("synthetic", "real"):
            raise UserError(f"plan: sequence {name!r} needs kind = \"synthetic\" or \"real\"")
        seq_path = Path(entry["path"]) if "path" in entry else data_dir / budget / name
        sequences[name] = SequenceEntry(name, kind, seq_path, entry.get("make"))
    experiments = {}
    for name, entry in raw.get("experiments", {}).items():
        unknown = set(entry) - {"data", "real", "mix", "init", "label"}
        if unknown:
            raise UserError(f"plan: experiment {name!r} has unknown keys {sorted(unknown)}")
        exp = Experiment(name, list(entry.get("data", [])), list(entry.get("real", [])), entry.get("mix"),
                         entry.get("init", ""), entry.get("label", name))
        _require_names(f"experiment {name!r}", exp.data + exp.real, sequences, "sequence")
        if not exp.data and not exp.real:
            raise UserError(f"plan: experiment {name!r} trains on nothing; give data = [...] or real = [...]")
        experiments[name] = exp
    if not experiments:
        raise UserError(f"plan {path} defines no experiments; add at least one [experiments.NAME] table with "
                        f"data = [...] or real = [...] (see experiments/domain_gap.toml)")
    for name in list(sequences) + list(experiments):
        if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):  # names become folder names under runs/ and data_dir
            raise UserError(f"plan: the name {name!r} is not a plain folder name; use letters, digits, '_', '-', '.'")
    for exp in experiments.values():
        if exp.init:
            _require_names(f"experiment {exp.name!r} (init)", [exp.init], experiments, "experiment")
    plan = Plan(path, raw.get("title", path.stem), budget, b, Path(raw.get("runs", "runs/domain-gap")), sequences,
                experiments, raw.get("matrix", {}), raw.get("generalisation", {}), raw.get("features", {}),
                raw.get("sgbm", {}), raw.get("qualitative", {}), raw)
    _require_names("[matrix] test", plan.matrix.get("test", []), sequences, "sequence")
    for key in ("synthetic_test", "real_test"):
        if key in plan.matrix:
            _require_names(f"[matrix] {key}", [plan.matrix[key]], sequences, "sequence")
    for key in ("sim_only", "real_only", "finetuned"):
        if key in plan.matrix:
            _require_names(f"[matrix] {key}", [plan.matrix[key]], experiments, "experiment")
    _require_names("[matrix] mixes", plan.matrix.get("mixes", []), experiments, "experiment")
    if plan.generalisation:
        _require_names("[generalisation] model", [plan.generalisation.get("model")], experiments, "experiment")
        _require_names("[generalisation]", [plan.generalisation.get("a"), plan.generalisation.get("b")],
                       sequences, "sequence")
    if plan.features:
        _require_names("[features]", [plan.features.get("synthetic"), plan.features.get("real")], sequences, "sequence")
        _require_names("[features] models", plan.features.get("models", []), experiments, "experiment")
    _require_names("[sgbm] test", plan.sgbm.get("test", []), sequences, "sequence")
    if "compare" in plan.sgbm:
        _require_names("[sgbm] compare", [plan.sgbm["compare"]], experiments, "experiment")
    if "model" in plan.qualitative:
        _require_names("[qualitative] model", [plan.qualitative["model"]], experiments, "experiment")
    return plan
