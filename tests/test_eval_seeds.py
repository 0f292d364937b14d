"""The report's statistics over seeds and worlds, its headline, the plan's seeds/datasets/folds keys, and
cross-validation folds of a real sequence by runs of frames."""

import json

import numpy as np
import pytest

from eval.headline import headline_numbers
from eval.seed_stats import combine_seeds, combine_worlds
from scenegen.errors import UserError


def _agg(d, n=10, abs_rel=0.2):
    return {"delta_1.25": d, "abs_rel": abs_rel, "n_images": n, "n_pixels": 100 * n}


def test_combine_seeds_mean_sample_std_and_sums():
    out = combine_seeds([_agg(0.6), _agg(0.8), None, _agg(0.7)])
    assert out["n_seeds"] == 3 and out["n_images"] == 30 and out["n_pixels"] == 3000
    assert out["delta_1.25"] == pytest.approx(0.7)
    assert out["std_seeds"]["delta_1.25"] == pytest.approx(0.1)          # sample std (n - 1) of 0.6, 0.8, 0.7
    assert out["per_seed"]["delta_1.25"] == [0.6, 0.8, 0.7]
    assert combine_seeds([_agg(0.5)])["std_seeds"]["delta_1.25"] is None  # one seed: no spread to claim


def test_combine_worlds_spreads_over_seeds_and_over_worlds():
    # two worlds x three seeds; world b is harder by 0.2; seed 2 is better by 0.1 on both
    out = combine_worlds({"a": [_agg(0.8), _agg(0.8), _agg(0.9)], "b": [_agg(0.6), _agg(0.6), _agg(0.7)]})
    assert out["per_seed"]["delta_1.25"] == pytest.approx([0.7, 0.7, 0.8])
    assert out["delta_1.25"] == pytest.approx(0.7333, abs=1e-4)
    assert out["std_seeds"]["delta_1.25"] == pytest.approx(np.std([0.7, 0.7, 0.8], ddof=1))
    assert out["per_world"]["delta_1.25"] == pytest.approx({"a": 0.8333, "b": 0.6333}, abs=1e-4)
    assert out["std_worlds"]["delta_1.25"] == pytest.approx(np.std([0.8333, 0.6333], ddof=1), abs=1e-4)
    assert out["n_images"] == 60


def _group(values: dict[str, list[float]]) -> dict:
    return {name: combine_worlds({"w": [_agg(v) for v in vs]}) for name, vs in values.items()}


def test_headline_names_best_real_model_margins_and_whether_synthetic_helped():
    experiments = {"syn": {"label": "synthetic", "data": ["syn"]}, "real": {"label": "real", "real": ["lewis"], "data": []},
                   "mix": {"label": "mix", "data": ["syn"], "real": ["lewis"], "supervision": "depth"}}
    real = _group({"syn": [0.50, 0.52, 0.48], "real": [0.55, 0.60, 0.50], "mix": [0.80, 0.78, 0.82]})
    syn = _group({"syn": [0.9] * 3, "real": [0.6] * 3, "mix": [0.88] * 3})
    doc = {"experiments": experiments,
           "groups": {"syn:test": {"experiments": syn, "baselines": {"constant": combine_worlds({"w": [_agg(0.6)] * 3})}},
                      "lewis": {"experiments": real, "baselines": {"constant": combine_worlds({"w": [_agg(0.45, abs_rel=0.3)] * 3})}}}}
    h = headline_numbers(doc, {"synthetic_test": "syn:test", "real_test": "lewis", "real_only": "real"})
    assert h["best_real"] == "mix" and h["best_real_delta"] == pytest.approx(0.80)
    assert h["best_margin_over_constant"] == pytest.approx(0.35) and h["best_abs_rel_below_constant"]
    assert h["best_margin_over_real_only"] == pytest.approx(0.25)
    assert h["synthetic_helped"] and h["best_with_synthetic"] == "mix"
    assert h["rows"]["constant"]["real"]["delta"] == pytest.approx(0.45)
    # the same gap buried in noise is not called a help
    noisy = _group({"syn": [0.5] * 3, "real": [0.2, 0.9, 0.55], "mix": [0.56, 0.58, 0.60]})
    doc["groups"]["lewis"]["experiments"] = noisy
    keys = {"synthetic_test": "syn:test", "real_test": "lewis", "real_only": "real"}
    assert not headline_numbers(doc, keys)["synthetic_helped"]


def test_headline_scores_the_strict_real_test_by_delta_1_15_against_the_plane():
    def group(fine: dict) -> dict:
        return {n: combine_worlds({"w": [{**_agg(0.9), "delta_1.15": v} for v in vs]}) for n, vs in fine.items()}
    experiments = {"syn": {"label": "s", "data": ["syn"]}, "ft": {"label": "f", "data": ["syn"], "real": ["lewis"]}}
    lewis = _group({"syn": [0.80, 0.82], "ft": [0.81, 0.79]})
    strict = group({"syn": [0.78, 0.78], "ft": [0.84, 0.86]})
    plane = combine_worlds({"w": [{**_agg(0.93), "delta_1.15": 0.77}] * 2})
    doc = {"experiments": experiments,
           "groups": {"lewis": {"experiments": lewis, "baselines": {}},
                      "lewis_strict": {"experiments": strict, "baselines": {"ground_plane": plane}}}}
    h = headline_numbers(doc, {"real_test": "lewis", "strict_real_test": "lewis_strict"})
    assert h["best_real"] == "syn" and h["best_strict"] == "ft"
    assert h["best_strict_delta_fine"] == pytest.approx(0.85)
    assert h["best_strict_margin_over_plane"] == pytest.approx(0.08) and h["strict_plane_delta_fine"] == 0.77
    assert h["rows"]["ft"]["real_strict"]["delta_fine_std_seeds"] == pytest.approx(np.std([0.84, 0.86], ddof=1))
    assert h["rows"]["ft"]["real"]["delta_fine"] is None             # no delta_1.15 in those aggregates
    assert "best_strict" not in headline_numbers(doc, {"real_test": "lewis"})


PLAN = """
title = "t"
seeds = [3, 4, 5]
[budget.full]
max_steps = 1
[budget.quick]
seeds = [7]
datasets = {{ syn = "quick.toml" }}
[datasets.syn]
plan = "big.toml"
[sequences.lewis]
kind = "real"
path = "somewhere"
folds = 3
[experiments.a]
data = ["syn"]
supervision = "depth"
train = {{ pose_input = "triplet" }}
[experiments.b]
data = ["syn"]
real = ["lewis"]
mix = 0.5
[matrix]
test = ["syn:test", "lewis"]
synthetic_test = "syn:test"
real_test = "lewis"
{extra}
"""


def _load(tmp_path, extra="", budget="full", only=None):
    from eval.plan import load_plan

    path = tmp_path / "plan.toml"
    path.write_text(PLAN.format(extra=extra))
    return load_plan(path, budget, only)


def test_plan_seeds_datasets_folds_and_experiment_settings(tmp_path):
    plan = _load(tmp_path)
    assert plan.seeds == [3, 4, 5] and plan.run_dir("a", 4).name == "seed-4"
    assert plan.datasets["syn"].plan.name == "big.toml" and plan.sequences["lewis"].folds == 3
    assert plan.experiments["a"].supervision == "depth" and plan.experiments["a"].train == {"pose_input": "triplet"}
    quick = _load(tmp_path, budget="quick")
    assert quick.seeds == [7] and quick.datasets["syn"].plan.name == "quick.toml"
    assert quick.run_dir("a", 7) == quick.runs / "quick" / "a"   # one seed: no seed folder


def test_more_seeds_for_one_comparison_keep_the_plans_run_folders(tmp_path):
    """--seeds of the bench scripts: the plan's seed-<s> folders stay where they were, and a lone seed given to a plan
    of several (or several to a plan of one) still gets its own folder; bad seed lists get one sentence."""
    plan = _load(tmp_path)
    plan.use_seeds([3, 6])
    assert plan.seeds == [3, 6] and plan.run_dir("a", 3) == plan.runs / "full" / "a" / "seed-3"
    plan.use_seeds([9])
    assert plan.run_dir("a", 9).name == "seed-9"
    quick = _load(tmp_path, budget="quick")
    quick.use_seeds([7, 8])
    assert quick.run_dir("a", 8).name == "seed-8"
    for bad, says in (([1, 1], "repeat a seed"), ([], "names no seed"), ([-1], "0 or more")):
        with pytest.raises(UserError, match=says):
            plan.use_seeds(bad)


FEW = """[budget.few]
experiments = {chosen}
[experiments.ft]
init = "a"
real = ["lewis"]
[features]
synthetic = "syn:test"
real = "lewis"
models = ["a", "b"]
"""


def test_a_budget_may_train_a_subset_of_the_experiments(tmp_path):
    few = _load(tmp_path, FEW.format(chosen='["a", "ft"]'), budget="few")
    assert list(few.experiments) == ["a", "ft"] and few.features["models"] == ["a"]
    assert list(_load(tmp_path, FEW.format(chosen='["a", "ft"]')).experiments) == ["a", "b", "ft"]
    with pytest.raises(UserError, match="fine-tuned from"):
        _load(tmp_path, FEW.format(chosen='["ft"]'), budget="few")
    with pytest.raises(UserError, match="does not define"):
        _load(tmp_path, FEW.format(chosen='["a", "zzz"]'), budget="few")
    with pytest.raises(UserError, match="leaves out"):
        _load(tmp_path, FEW.format(chosen='["a", "ft"]') + '[qualitative]\nmodel = "b"\n', budget="few")


def test_report_experiments_replace_the_budgets_list(tmp_path):
    """`scenegen report --experiments a,b`: a subset of the plan's experiments under the budget's settings."""
    plan = FEW.format(chosen='["a", "ft"]')
    assert list(_load(tmp_path, plan, budget="few", only=["b", "a", "b"]).experiments) == ["b", "a"]
    with pytest.raises(UserError, match="--experiments keeps 'ft' but not 'a'"):
        _load(tmp_path, plan, budget="few", only=["ft"])
    with pytest.raises(UserError, match="which --experiments leaves out"):
        _load(tmp_path, plan + '[qualitative]\nmodel = "b"\n', only=["a"])


def test_a_plan_narrowed_to_some_experiments_keeps_what_they_start_from(tmp_path):
    """bench/train_plan.py, bench/camera_study.py: only the named experiments, what they are fine-tuned from, and
    the tests asked for; unknown names are one sentence."""
    plan = _load(tmp_path, FEW.format(chosen='["a", "ft"]'), budget="few")
    plan.narrow(["ft"], ["lewis"])
    assert sorted(plan.experiments) == ["a", "ft"] and plan.matrix == {"test": ["lewis"]}
    assert plan.sgbm == plan.features == plan.generalisation == plan.camera == {}
    with pytest.raises(UserError, match="names experiment 'nope'"):
        _load(tmp_path).narrow(["nope"])
    with pytest.raises(UserError, match="the tests asked for"):
        _load(tmp_path).narrow(["a"], ["nowhere"])


@pytest.mark.parametrize("extra, message", [
    ("[experiments.c]\ndata = [\"syn\"]\nsupervision = \"metric\"", "supervision"),
    ("[experiments.c]\ndata = [\"syn\"]\ntrain = { out = \"x\" }", "TrainConfig"),
    ("[experiments.c]\ndata = [\"nothing\"]", "nothing"),
    ("[sgbm]\ntest = [\"syn:everything\"]", "split"),
    ("[sgbm]\ntest = [\"other:test\"]", "dataset 'other'"),
    ("[sequences.x]\nkind = \"synthetic\"\nfolds = 2", "folds"),
])
def test_plan_mistakes_are_one_sentence(tmp_path, extra, message):
    with pytest.raises(UserError, match=message):
        _load(tmp_path, extra)


def test_folds_follow_runs_and_subsets_keep_frames(tmp_path):
    from eval.folds import assign_folds, write_subset
    from render.sequence import SequenceWriter, read_sequence
    from scenegen.camera import Intrinsics

    intr = Intrinsics.from_fov(60.0, 16, 12)
    writer = SequenceWriter(tmp_path / "seq", intr, 1000.0, {"kind": "real"})
    indices = [0, 1, 2, 3, 10, 11, 12, 20, 21, 22, 23, 24]      # runs of 4, 3 and 5 frames (numbering gaps)
    for k, i in enumerate(indices):
        rec = writer.record_for(i, None, timestamp=float(i), with_depth=k % 2 == 0)
        writer.write_frame(rec, np.full((12, 16, 3), i, np.uint8), *((np.full((12, 16), 50.0, np.float32),
                                                                       np.ones((12, 16), bool)) if k % 2 == 0 else ()))
    writer.finish()
    seq = read_sequence(tmp_path / "seq")
    assert assign_folds(seq, 3) == [0] * 4 + [1] * 3 + [2] * 5
    assert assign_folds(seq, 2) == [0] * 7 + [1] * 5
    with pytest.raises(ValueError, match="fewer than 4 folds"):
        assign_folds(seq, 4)
    sub = read_sequence(write_subset(seq, [4, 5, 6], tmp_path / "fold", {"fold": 1}))
    assert [f.index for f in sub.frames] == [10, 11, 12]
    assert np.array_equal(sub.rgb(1), seq.rgb(5)) and np.array_equal(sub.depth(0), seq.depth(4))
    assert json.loads((tmp_path / "fold" / "meta.json").read_text())["fold"] == 1


def test_one_seed_cannot_say_whether_synthetic_data_helped():
    experiments = {"syn": {"label": "s", "data": ["syn"]}, "real": {"label": "r", "real": ["lewis"], "data": []}}
    real = _group({"syn": [0.7], "real": [0.5]})
    doc = {"experiments": experiments, "groups": {"lewis": {"experiments": real, "baselines": {}}}}
    h = headline_numbers(doc, {"synthetic_test": "syn:test", "real_test": "lewis", "real_only": "real"})
    assert h["synthetic_gain_over_real_only"] == pytest.approx(0.2) and h["synthetic_helped"] is None
