"""The report's real-signal table: for each training signal the real frames carry (the paper's photometric term, their
own SfM depth, a teacher's labels), the real-only model beside the models that add synthetic frames with the same
signal, on the cross-validated real test; and the verdicts the domain-gap study exists for: which real signal
teaches on its own, and whether synthetic data helps beyond it.

Seed index i of every model is tested on the same fold of the real test, so two models' figures pair seed by seed:
a gain is the mean of the per-seed differences, with their spread and the number of seeds on which it is positive.
A gain counts as beyond the spread where it exceeds the larger of the two models' spreads over seeds (the rule of the
headline, eval/headline.py); one seed cannot be judged.

Plan table::

    [signals]
    test = "lewis"                             # one of [matrix] test: the real test
    strict_test = "lewis_strict"               # optional: the same photos' well-triangulated points (delta_1.15)
    synthetic_test = "<dataset>:val"           # optional: unseen synthetic worlds (what fine-tuning forgets)
    synthetic_only = "<experiment>"            # optional: the synthetic-only model the gains are also measured from
    photometric = { real_only = "<experiment>", with_synthetic = ["<experiment>", ...] }
    sfm = { ... }                              # any number of signals, each a real-only model and its synthetic rows
"""

from __future__ import annotations

import numpy as np

from eval.report.blocks import Num
from eval.seed_stats import beyond_spread, sample_std
from scenegen.errors import UserError

HEADLINE = "delta_1.25"
FINE = "delta_1.15"
TEST_KEYS = ("test", "strict_test", "synthetic_test")
SETTINGS = (*TEST_KEYS, "synthetic_only")


def signal_tables(table: dict) -> dict[str, dict]:
    """signal name -> {real_only, with_synthetic} of a [signals] table."""
    return {k: v for k, v in table.items() if k not in SETTINGS}


def signal_experiments(table: dict) -> list[str]:
    """Every experiment a [signals] table names."""
    names = [table.get("synthetic_only")]
    for entry in signal_tables(table).values():
        if isinstance(entry, dict):
            names += [entry.get("real_only"), *entry.get("with_synthetic", [])]
    return [n for n in names if n]


def check_signals(table: dict, experiments: dict, tests: list[str]) -> None:
    """UserError for a [signals] table that names an unknown experiment or test, or mislabels a row."""
    if not table:
        return
    if "test" not in table:
        raise UserError("plan: [signals] needs test = \"<real test>\", one of [matrix] test")
    for key in TEST_KEYS:
        if key in table and table[key] not in tests:
            raise UserError(f"plan: [signals] {key} = {table[key]!r} is not one of [matrix] test ({', '.join(tests)})")
    signals = signal_tables(table)
    if not signals:
        raise UserError("plan: [signals] names no signal; add e.g. sfm = { real_only = \"A\", with_synthetic = [\"B\"] }")
    for name, entry in signals.items():
        if not isinstance(entry, dict) or set(entry) != {"real_only", "with_synthetic"}:
            raise UserError(f"plan: [signals] {name} takes real_only = \"<experiment>\" and with_synthetic = [...]")
    for name in signal_experiments(table):
        if name not in experiments:
            raise UserError(f"plan: [signals] names experiment {name!r}, which the plan does not define (or its "
                            f"budget leaves out)")
    for signal, entry in signals.items():
        if experiments[entry["real_only"]].data or experiments[entry["real_only"]].init:
            raise UserError(f"plan: [signals] {signal} real_only = {entry['real_only']!r} trains on synthetic frames; "
                            f"name a model that trains on real frames alone")
        for name in entry["with_synthetic"]:
            if not (experiments[name].data or experiments[name].init):
                raise UserError(f"plan: [signals] {signal} with_synthetic names {name!r}, which trains on no "
                                f"synthetic frame")
    if "synthetic_only" in table and experiments[table["synthetic_only"]].real:
        raise UserError(f"plan: [signals] synthetic_only = {table['synthetic_only']!r} trains on real frames")


def paired_gain(a: list[float], b: list[float]) -> dict | None:
    """a over b seed by seed: mean and spread of the differences, the seeds where a is higher, and the verdict."""
    if not a or len(a) != len(b):
        return None
    diff = np.asarray(a, float) - np.asarray(b, float)
    noise, verdict = beyond_spread(float(diff.mean()), [sample_std(a), sample_std(b)])
    return {"mean": float(diff.mean()), "std": sample_std(diff), "per_seed": [float(d) for d in diff],
            "higher_on": int((diff > 0).sum()), "n_seeds": int(diff.size), "noise": noise, "beyond_spread": verdict}


def _kind(exp: dict) -> str:
    if exp.get("init") and exp.get("data"):
        return "fine-tuned on real, synthetic batches kept (combined)"
    if exp.get("init"):
        return "fine-tuned on real alone"
    if exp.get("data"):
        return "synthetic + real from the start" if exp.get("real") else "synthetic only"
    return "real only, labelled by a teacher" if exp.get("teacher") else "real only"


def signal_numbers(doc: dict, table: dict) -> dict:
    """The [signals] table's figures from the report document's groups (eval/report/matrix_section.py)."""
    if not table:
        return {}
    groups, experiments = doc["groups"], doc["experiments"]

    def cell(name: str, key: str, figure: str = HEADLINE) -> dict | None:
        agg = groups.get(table.get(key), {}).get("experiments", {}).get(name)
        if not agg or agg.get(figure) is None:
            return None
        return {"mean": agg[figure], "std": agg["std_seeds"].get(figure), "per_seed": agg["per_seed"][figure]}

    syn_only = table.get("synthetic_only")
    syn_cell = cell(syn_only, "test") if syn_only else None

    def row(name: str, real_only: dict | None) -> dict:
        real = cell(name, "test")
        return {"label": experiments[name].get("label", name), "kind": _kind(experiments[name]),
                "teacher": experiments[name].get("teacher") or None, "real": real,
                "strict_fine": cell(name, "strict_test", FINE), "synthetic": cell(name, "synthetic_test"),
                "gain_over_real_only": paired_gain(real["per_seed"], real_only["per_seed"]) if real_only else None,
                "gain_over_synthetic_only": (paired_gain(real["per_seed"], syn_cell["per_seed"])
                                             if syn_cell and name != syn_only else None)}

    out: dict = {"test": table["test"], "strict_test": table.get("strict_test"),
                 "synthetic_test": table.get("synthetic_test"), "synthetic_only": syn_only, "signals": {}}
    if syn_cell:
        out["synthetic_only_row"] = row(syn_only, None)
    baselines = groups.get(table["test"], {}).get("baselines", {})
    out["baselines"] = {b: baselines[b][HEADLINE] for b in ("constant", "ground_plane") if b in baselines}
    for signal, entry in signal_tables(table).items():
        base = row(entry["real_only"], None)
        rows = {name: row(name, base["real"]) for name in entry["with_synthetic"]}
        best = max(rows, key=lambda n: rows[n]["real"]["mean"]) if rows else None
        out["signals"][signal] = {"real_only": entry["real_only"], "real_only_row": base, "rows": rows,
                                  "best_with_synthetic": best}
    alone = {s: v["real_only_row"]["real"] for s, v in out["signals"].items()}
    if alone:
        best = max(alone, key=lambda s: alone[s]["mean"])
        out["best_signal_alone"] = best
        # Signals the best does not lead beyond the spread (the headline's rule; with one seed, none is judged tied).
        out["tied_with_best_alone"] = [
            s for s in alone if s != best and beyond_spread(alone[best]["mean"] - alone[s]["mean"],
                                                            [alone[s]["std"], alone[best]["std"]])[1] is False]
    return out


def _pm(path: str) -> list:
    return [Num(f"{path}/mean"), " ± ", Num(f"{path}/std")]


def _gain(path: str, gain: dict | None) -> list | str:
    if not gain:
        return "-"
    return [Num(f"{path}/mean"), " (higher on ", Num(f"{path}/higher_on"), " of ", Num(f"{path}/n_seeds"), ")"]


def _cells(path: str, r: dict) -> list:
    cells = [r["label"] + (f" (labels of {r['teacher']})" if r["teacher"] else ""), r["kind"], _pm(f"{path}/real")]
    cells.append(_gain(f"{path}/gain_over_real_only", r["gain_over_real_only"]))
    cells.append(_gain(f"{path}/gain_over_synthetic_only", r["gain_over_synthetic_only"]))
    cells.append(_pm(f"{path}/strict_fine") if r["strict_fine"] else "-")
    cells.append(_pm(f"{path}/synthetic") if r["synthetic"] else "-")
    return cells


def _verdict(signal: str, s: dict) -> list:
    best = s["best_with_synthetic"]
    if best is None:
        return [f"{signal}: no model with synthetic data."]
    path = f"signals/signals/{signal}/rows/{best}/gain_over_real_only"
    gain = s["rows"][best]["gain_over_real_only"]
    judged = {True: "beyond the spread over seeds", False: "within the spread over seeds",
              None: "one seed cannot judge it"}[gain["beyond_spread"]]
    helps = "helps" if gain["beyond_spread"] else ("does not measurably help" if gain["beyond_spread"] is False
                                                   else "cannot be judged")
    return [f"With {signal}, synthetic data {helps}: the best model with it ({best}) scores ", Num(f"{path}/mean"),
            f" against real only ({s['real_only']}), {judged} (", Num(f"{path}/noise"), ")."]


def signals_blocks(doc: dict) -> list:
    """The section: a table of every signal's rows and a sentence per verdict."""
    s = doc["signals"]
    head = ["signal", "model", "training", f"{s['test']} {HEADLINE}", "− real only (paired)",
            "− synthetic only (paired)", f"{s['strict_test'] or 'strict'} {FINE}", f"{s['synthetic_test'] or 'synthetic'}"
            f" {HEADLINE}"]
    rows = []
    if s.get("synthetic_only_row"):
        rows.append(["none (synthetic only)"] + _cells("signals/synthetic_only_row", s["synthetic_only_row"]))
    for signal, v in s["signals"].items():
        rows.append([signal] + _cells(f"signals/signals/{signal}/real_only_row", v["real_only_row"]))
        rows += [[signal] + _cells(f"signals/signals/{signal}/rows/{n}", r) for n, r in v["rows"].items()]
    for b, label in (("constant", "constant depth"), ("ground_plane", "plane fitted to the ground truth (oracle)")):
        if b in s["baselines"]:
            rows.append(["-", label, "trivial", Num(f"signals/baselines/{b}"), "-", "-", "-", "-"])
    intro = [f"Each training signal of the real frames on its own (real only) and with synthetic frames beside it. "
             f"{HEADLINE} after median scaling on {s['test']}, mean ± standard deviation over seeds; seed i of every "
             f"model is tested on the same fold, so the gains pair seed by seed (the mean of the per-seed differences, "
             f"and on how many seeds it is positive). A gain is beyond the spread where it exceeds the larger spread "
             f"over seeds of the two models."]
    blocks = [("p", intro), ("table", head, rows)]
    if s.get("best_signal_alone"):
        best = s["best_signal_alone"]
        parts = ["Real only with each signal: "]
        for k, signal in enumerate(s["signals"]):
            parts += [", " if k else "", f"{signal} ", Num(f"signals/signals/{signal}/real_only_row/real/mean")]
        if "ground_plane" in s["baselines"]:
            parts += [" (the fitted plane ", Num("signals/baselines/ground_plane"), ")"]
        tied = s.get("tied_with_best_alone", [])
        parts.append(f"; the highest is {best}" + (f", with {', '.join(tied)} within the spread over seeds of it."
                                                    if tied else ", beyond the spread over seeds of every other."))
        blocks.append(("p", parts))
    blocks += [("p", _verdict(signal, v)) for signal, v in s["signals"].items()]
    return blocks
