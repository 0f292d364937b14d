"""The report's matrix: every experiment on every test, once per seed, combined over seeds and over the worlds of a
dataset split, with the trivial predictions beside them; and the sim-to-real gap numbers drawn from it."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from eval.evaluate import EvalSettings, evaluate, predictor_source
from eval.seed_stats import combine_seeds, combine_worlds
from render.sequence import Sequence

if TYPE_CHECKING:
    from eval.report_run import PlanRunner

HEADLINE = "delta_1.25"
PAPER_MAX_DEPTH = 100.0  # the paper truncates ground truth at 100 m; real tests are scored both ways
CAPPED = "@100m"

def cached_source(predictor):
    """predictor_source that predicts each frame once (tests are scored more than once: with and without a cap)."""
    cache: dict = {}
    plain = predictor_source(predictor)

    def source(seq: Sequence, position: int):
        key = (str(seq.folder), position)
        if key not in cache:
            cache[key] = plain(seq, position)
        return cache[key]
    return source


def whole_frame(seq: Sequence, position: int):
    """A DepthSource that covers every pixel: scored with it, the trivial predictions rest on all ground truth."""
    return np.ones((seq.intrinsics.height, seq.intrinsics.width), np.float32), None


def score_tests(runner: PlanRunner, names: list[str], tests: list[str]) -> dict:
    """Every model of `names` on every test, once per seed, combined over seeds (and over the worlds of a dataset
    split). Real tests are also scored within the paper's 100 m (columns "<test>@100m").

    A model is scored on the pixels it saw (an image of another aspect is cropped to the model's, never squashed),
    and next to it the trivial predictions on exactly those pixels ("own_baselines"); the trivial rows of the
    tables ("baselines") rest on all ground-truth pixels, whatever model they stand beside."""
    per: dict[tuple[str, str], list] = {}
    per_raw: dict[tuple[str, str], list] = {}
    base: dict[tuple[str, str], list] = {}
    own: dict[tuple[str, str, str], list] = {}
    columns: dict[str, list[str]] = {}
    per_image: dict[str, list] = {}
    frames = runner.plan.budget.eval_frames
    for i in range(len(runner.plan.seeds)):
        sources = [(name, cached_source(runner.predictor(name, i))) for name in names]
        for ref in tests:
            caps = [(0.0, ""), (PAPER_MAX_DEPTH, CAPPED)] if runner.is_real(ref) else [(0.0, "")]
            for cap, suffix in caps:
                cols = []
                for col, folder in runner.test_columns(ref, i):
                    seq = runner.sequence(folder)
                    settings = EvalSettings(max_frames=frames, also_raw=True, max_depth=cap)
                    col += suffix
                    cols.append(col)
                    for b, agg in evaluate([seq], whole_frame, settings)["baselines"][seq.name].items():
                        base.setdefault((col, b), []).append(agg)
                    for name, source in sources:
                        doc = evaluate([seq], source, settings)
                        per.setdefault((name, col), []).append(doc["aggregate"][seq.name])
                        per_raw.setdefault((name, col), []).append(doc["aggregate_raw"][seq.name])
                        for b, agg in doc["baselines"][seq.name].items():
                            own.setdefault((name, col, b), []).append(agg)
                        if i == 0 and not suffix:
                            per_image.setdefault(name, []).extend({**r, "test": col} for r in doc["per_image"])
                columns[ref + suffix] = cols
    all_cols = list(dict.fromkeys(c for cols in columns.values() for c in cols))
    groups = {}
    for ref, cols in columns.items():
        baseline_names = sorted({b for (c, b) in base if c in cols})
        groups[ref] = {"columns": cols,
                       "experiments": {n: combine_worlds({c: per[(n, c)] for c in cols}) for n in names},
                       "metric": {n: combine_worlds({c: per_raw[(n, c)] for c in cols}) for n in names},
                       "baselines": {b: combine_worlds({c: base[(c, b)] for c in cols}) for b in baseline_names},
                       "own_baselines": {n: {b: combine_worlds({c: own[(n, c, b)] for c in cols})
                                             for b in baseline_names} for n in names}}
    return {"matrix": {n: {c: combine_seeds(per[(n, c)]) for c in all_cols} for n in names},
            "matrix_raw": {n: {c: combine_seeds(per_raw[(n, c)]) for c in all_cols} for n in names},
            "baselines": {c: {b: combine_seeds(v) for (cc, b), v in base.items() if cc == c} for c in all_cols},
            "groups": groups, "per_image": per_image}


def matrix_section(runner: PlanRunner) -> dict:
    """Every experiment on every [matrix] test (score_tests)."""
    return score_tests(runner, list(runner.plan.experiments), runner.plan.matrix.get("test", []))


def gap_numbers(runner: PlanRunner, groups: dict) -> dict:
    """How far the synthetic-only model drops from the synthetic to the real test (and the real-only model the other
    way), and what each mix and fine-tuning recovers."""
    m, key = runner.plan.matrix, HEADLINE
    syn_t, real_t = m.get("synthetic_test"), m.get("real_test")
    if not (syn_t and real_t):
        return {}

    def val(exp, test):
        return groups.get(test, {}).get("experiments", {}).get(exp, {}).get(key)

    gap = {"metric": key}
    sim, real = m.get("sim_only"), m.get("real_only")
    if sim and val(sim, syn_t) is not None and val(sim, real_t) is not None:
        gap["sim_to_real_drop"] = val(sim, syn_t) - val(sim, real_t)
    if real and val(real, syn_t) is not None and val(real, real_t) is not None:
        gap["real_to_sim_drop"] = val(real, real_t) - val(real, syn_t)
    recovered = {}
    for exp in list(m.get("mixes", [])) + ([m["finetuned"]] if m.get("finetuned") else []):
        if sim and val(exp, real_t) is not None and val(sim, real_t) is not None:
            recovered[exp] = {"real_gain_over_sim_only": val(exp, real_t) - val(sim, real_t),
                              "synthetic_change_vs_sim_only": val(exp, syn_t) - val(sim, syn_t)}
    gap["recovered"] = recovered
    return gap
