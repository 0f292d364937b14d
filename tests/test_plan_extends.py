"""A report plan that extends another (eval/plan_extends.py) and the [signals] table (eval/report/signals_section.py):
what is inherited, what is trained, what is checked, and the paired gains."""

from __future__ import annotations

import pytest

from eval.plan import load_plan
from eval.report.signals_section import paired_gain, signal_numbers
from scenegen.errors import UserError

BASE = """
title = "base"
runs = "{root}/runs"
data_dir = "{root}/data"
seeds = [0, 1, 2]
[budget.smoke]
max_steps = 4
experiments = ["syn"]
[budget.cpu]
max_steps = 1000
[sequences.syn_train]
kind = "synthetic"
make = {{ seed = 0 }}
[sequences.real_train]
kind = "real"
path = "{root}/real"
[experiments.syn]
data = ["syn_train"]
supervision = "depth"
[experiments.real]
real = ["real_train"]
[experiments.mix]
data = ["syn_train"]
real = ["real_train"]
mix = 0.5
[experiments.ft]
init = "syn"
real = ["real_train"]
[experiments.unused]
data = ["syn_train"]
[matrix]
test = ["syn_train"]
sim_only = "syn"
[camera]
models = ["syn"]
tests = ["syn_train"]
"""

STUDY = """
extends = "{base}"
title = "study"
[budget.cpu]
batch_size = 8
[matrix]
test = ["real_train", "syn_train"]
real_only = "real"
[signals]
test = "real_train"
synthetic_test = "syn_train"
photometric = {{ real_only = "real", with_synthetic = ["mix", "ft"] }}
"""


@pytest.fixture
def plans(tmp_path):
    base = tmp_path / "base.toml"
    base.write_text(BASE.format(root=tmp_path))
    study = tmp_path / "study.toml"
    study.write_text(STUDY.format(base=base))
    return base, study


def test_a_study_trains_what_its_sections_name_over_the_base_definitions(plans):
    base, study = plans
    plan = load_plan(study, "cpu")
    assert plan.title == "study"
    # The signals' models and what ft is fine-tuned from; not the base's unused experiment.
    assert set(plan.experiments) == {"real", "mix", "ft", "syn"}
    assert plan.runs == base.parent / "runs" and plan.seeds == [0, 1, 2]       # the base's checkpoints are reused
    assert plan.budget.max_steps == 1000 and plan.budget.batch_size == 8       # the budget laid over key by key
    assert plan.camera == {}                                                   # the base's sections stay the base's
    # The base's smoke budget chose its own report's models: the study does not take that list.
    assert set(load_plan(study, "smoke").experiments) == {"real", "mix", "ft", "syn"}
    assert set(load_plan(base, "smoke").experiments) == {"syn"}


def test_an_extends_that_is_missing_chained_or_empty_is_one_sentence(plans, tmp_path):
    base, study = plans
    missing = tmp_path / "missing.toml"
    missing.write_text(f'extends = "{tmp_path / "nowhere.toml"}"\n')
    with pytest.raises(UserError, match="not a file"):
        load_plan(missing, "cpu")
    chained = tmp_path / "chained.toml"
    chained.write_text(f'extends = "{study}"\n')
    with pytest.raises(UserError, match="extends another plan"):
        load_plan(chained, "cpu")
    empty = tmp_path / "empty.toml"
    empty.write_text(f'extends = "{base}"\n')
    with pytest.raises(UserError, match="name no experiment"):
        load_plan(empty, "cpu")


@pytest.mark.parametrize("change, message", [
    ('photometric = { real_only = "mix", with_synthetic = ["ft"] }', "trains on synthetic frames"),
    ('photometric = { real_only = "real", with_synthetic = ["real"] }', "trains on no synthetic frame"),
    ('photometric = { real_only = "real", with_synthetic = ["nope"] }', "does not define"),
    ('photometric = { real_only = "real" }', "takes real_only"),
])
def test_a_bad_signals_table_is_one_sentence(plans, change, message):
    _, study = plans
    text = study.read_text()
    study.write_text(text.replace('photometric = { real_only = "real", with_synthetic = ["mix", "ft"] }', change))
    with pytest.raises(UserError, match=message):
        load_plan(study, "cpu")


def test_a_signals_test_must_be_scored_by_the_matrix(plans):
    _, study = plans
    study.write_text(study.read_text().replace('synthetic_test = "syn_train"', 'synthetic_test = "real_train:val"'))
    with pytest.raises(UserError, match="not one of \\[matrix\\] test"):
        load_plan(study, "cpu")


def test_paired_gains_and_the_spread_rule():
    gain = paired_gain([0.9, 0.8, 0.95], [0.85, 0.82, 0.80])
    assert gain["per_seed"] == pytest.approx([0.05, -0.02, 0.15])
    assert gain["mean"] == pytest.approx(0.06) and gain["higher_on"] == 2
    assert gain["noise"] == pytest.approx(0.0763763, rel=1e-5)              # the first model's spread, the larger
    assert gain["beyond_spread"] is False
    assert paired_gain([0.9, 0.91], [0.8, 0.81])["beyond_spread"] is True
    assert paired_gain([0.9], [0.8])["beyond_spread"] is None                  # one seed cannot be judged
    assert paired_gain([0.9, 0.8], [0.8]) is None


def _agg(values):
    import numpy as np

    return {"delta_1.25": float(np.mean(values)), "delta_1.15": float(np.mean(values)) - 0.1,
            "std_seeds": {"delta_1.25": float(np.std(values, ddof=1)), "delta_1.15": float(np.std(values, ddof=1))},
            "per_seed": {"delta_1.25": list(values), "delta_1.15": [v - 0.1 for v in values]}}


def test_signal_numbers_pick_the_best_synthetic_row_and_the_best_signal_alone():
    experiments = {"real": {"label": "R"}, "real_sfm": {"label": "RS"}, "mix": {"data": ["s"], "label": "M"},
                   "ft": {"init": "syn", "data": ["s"], "label": "F"}, "syn": {"data": ["s"], "label": "S"}}
    scores = {"real": [0.5, 0.6], "real_sfm": [0.9, 0.92], "mix": [0.85, 0.86], "ft": [0.95, 0.96], "syn": [0.88, 0.9]}
    doc = {"experiments": experiments,
           "groups": {"lewis": {"experiments": {n: _agg(v) for n, v in scores.items()},
                                "baselines": {"ground_plane": {"delta_1.25": 0.86}}}}}
    table = {"test": "lewis", "synthetic_only": "syn",
             "photometric": {"real_only": "real", "with_synthetic": ["mix"]},
             "sfm": {"real_only": "real_sfm", "with_synthetic": ["mix", "ft"]}}
    out = signal_numbers(doc, table)
    assert out["best_signal_alone"] == "sfm"
    sfm = out["signals"]["sfm"]
    assert sfm["best_with_synthetic"] == "ft"
    assert sfm["rows"]["ft"]["kind"].startswith("fine-tuned on real, synthetic batches kept")
    assert sfm["rows"]["ft"]["gain_over_real_only"]["mean"] == pytest.approx(0.045)
    assert sfm["rows"]["ft"]["gain_over_synthetic_only"]["mean"] == pytest.approx(0.065)
    assert out["signals"]["photometric"]["rows"]["mix"]["gain_over_real_only"]["beyond_spread"] is True
    assert out["baselines"] == {"ground_plane": 0.86}
    assert sfm["rows"]["ft"]["synthetic"] is None                               # no synthetic test named
    assert out["tied_with_best_alone"] == []                                    # 0.5-0.6 against 0.9-0.92
    doc["groups"]["lewis"]["experiments"]["real"] = _agg([0.87, 0.93])          # 0.90 +- 0.042 against 0.91: within
    assert signal_numbers(doc, table)["tied_with_best_alone"] == ["photometric"]
