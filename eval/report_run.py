"""Carry out a domain-gap plan: make missing sequences and datasets, train every experiment once per seed,
evaluate each model on the tests its seed may see, and collect the numbers with their spread.

The result is one JSON-ready document (the report's metrics.json) plus what the figures need
(predictions of a few frames, image statistics); eval.report turns it into report.html / report.md.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from eval.evaluate import EvalSettings, evaluate, load_ground_truth, predictor_source, sequence_max_depth
from eval.frechet import frechet_distance
from eval.headline import headline_numbers
from eval.image_stats import summarise_frames
from eval.plan import Experiment, Plan, split_reference
from eval.plan_data import check_sequences, ensure_datasets, ensure_sequences, fold_folders
from eval.seed_stats import combine_seeds, combine_worlds
from eval.sgbm import sgbm_source
from render.sequence import Sequence, read_sequence
from scenegen.depth_metrics import valid_pixels
from scenegen.spread import evenly_spread

HEADLINE = "delta_1.25"
PAPER_MAX_DEPTH = 100.0  # the paper truncates ground truth at 100 m; real tests are scored both ways
CAPPED = "@100m"


def _references(plan: Plan) -> list[str]:
    """Every sequence or dataset reference the plan uses (training sets and tests), in order."""
    refs = []
    for exp in plan.experiments.values():
        refs += exp.data + exp.real
    refs += plan.test_sequences()
    for key in ("a", "b"):
        if plan.generalisation.get(key):
            refs.append(plan.generalisation[key])
    for key in ("synthetic", "real"):
        if plan.features.get(key):
            refs.append(plan.features[key])
    return list(dict.fromkeys(refs))


def run_training(cfg) -> Path:
    """Train one run (in this process or a pool worker); returns its best.pt, or last.pt where none was kept."""
    from train.trainer import train

    run = train(cfg, log=lambda m: None)
    return run / "best.pt" if (run / "best.pt").is_file() else run / "last.pt"


def torch_threads(n: int) -> None:
    """Pool-worker initialiser: torch on n threads (workers share the cores instead of oversubscribing them)."""
    import torch

    torch.set_num_threads(n)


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


class PlanRunner:
    """Holds the plan, its sequence and dataset folders and the checkpoints while the report is computed.

    Seeds are addressed by their index i in plan.seeds: experiment checkpoints are per (experiment, i), and a
    folded real sequence means fold i mod k (its training folds in a training set, its test fold in a test)."""

    def __init__(self, plan: Plan, log=print):
        self.plan, self.log = plan, log
        self.paths: dict[str, Path] = {}
        self.datasets: dict[str, Path] = {}
        self.folds: dict[str, list[tuple[Path, Path]]] = {}
        self._seqs: dict[str, Sequence] = {}
        self.checkpoints: dict[tuple[str, int], Path] = {}
        self.predictors: dict[tuple[str, int], object] = {}
        self.commands: list[str] = []

    # -- data --------------------------------------------------------------------------------------
    def prepare_data(self) -> None:
        refs = [split_reference(r)[0] for r in _references(self.plan)]
        names = [n for n in dict.fromkeys(refs) if n in self.plan.sequences]
        check_sequences(self.plan, names)
        self.paths = ensure_sequences(self.plan, names, self.log)
        self.datasets = ensure_datasets(self.plan, [n for n in dict.fromkeys(refs) if n in self.plan.datasets], self.log)
        for name in names:
            if self.plan.sequences[name].folds:
                self.folds[name] = fold_folders(self.plan.sequences[name], self.sequence(self.paths[name]))

    def sequence(self, folder: Path) -> Sequence:
        key = str(folder)
        if key not in self._seqs:
            self._seqs[key] = read_sequence(folder)
        return self._seqs[key]

    def is_real(self, ref: str) -> bool:
        name, _ = split_reference(ref)
        return name in self.plan.sequences and self.plan.sequences[name].kind == "real"

    def train_folders(self, names: list[str], i: int) -> list[str]:
        """Training folders of seed index i: a dataset as its folder (the trainer takes its train and val split),
        a folded sequence as its training folds, any other sequence as its folder."""
        out = []
        for name in names:
            if name in self.datasets:
                out.append(str(self.datasets[name]))
            elif name in self.folds:
                out.append(str(self.folds[name][i % len(self.folds[name])][0]))
            else:
                out.append(str(self.paths[name]))
        return out

    def test_columns(self, ref: str, i: int) -> list[tuple[str, Path]]:
        """(column name, folder) of a test for seed index i: every world of a dataset split, the test fold of a
        folded sequence, or the sequence itself."""
        from scenegen.dataset.manifest import sequence_folders

        name, split = split_reference(ref)
        if split is not None:
            return [(f"{name}:{folder.name}", folder) for folder in sequence_folders(self.datasets[name], split)]
        if name in self.folds:
            return [(name, self.folds[name][i % len(self.folds[name])][1])]
        return [(name, self.paths[name])]

    def frames_of(self, ref: str, i: int = 0) -> list[Sequence]:
        return [self.sequence(folder) for _, folder in self.test_columns(ref, i)]

    # -- training ----------------------------------------------------------------------------------
    def _train_config(self, out: Path, data: list[str], real: list[str], mix, init: Path | None, steps: int,
                      epochs: int, seed: int, supervision: str = "none", extra: dict | None = None):
        """The TrainConfig of a run still to train (recorded as a command), or the checkpoint of a finished one."""
        from train.config import TrainConfig
        from train.runlog import MetricsLog

        best, last = out / "best.pt", out / "last.pt"
        if MetricsLog(out / "metrics.jsonl").finished() and (best.is_file() or last.is_file()):
            self.log(f"reusing {best if best.is_file() else last}")
            return best if best.is_file() else last
        b = self.plan.budget
        settings = dict(resolution=b.resolution, epochs=epochs, max_steps=steps, batch_size=b.batch_size,
                        device=b.device, precision=b.precision, val_max_frames=8, val_every=b.val_every)
        settings.update(extra or {})
        cfg = TrainConfig(data=data, real=real, mix=mix, out=str(out), init=str(init) if init else "",
                          resume=last.is_file(), seed=seed, supervision=supervision, **settings)
        cmd = ["scenegen", "train"] + (["--data", *cfg.data] if cfg.data else []) + (
            ["--real", *cfg.real] if cfg.real else []) + (["--mix", str(mix)] if mix is not None else []) + [
            "--out", cfg.out, "--seed", str(seed), "--supervision", supervision] + [
            f"--{k.replace('_', '-')}={v}" for k, v in settings.items()] + (
            ["--init", cfg.init] if cfg.init else []) + (["--resume"] if cfg.resume else [])
        self.commands.append(" ".join(cmd))
        self.log("training: " + " ".join(cmd))
        return cfg

    def _train(self, *args, **kwargs) -> Path:
        job = self._train_config(*args, **kwargs)
        return job if isinstance(job, Path) else run_training(job)

    def _job(self, name: str, i: int):
        """The training job (TrainConfig or finished checkpoint) of experiment `name` for seed index i; its
        --init must be trained already."""
        exp: Experiment = self.plan.experiments[name]
        init = self.checkpoints[(exp.init, i)] if exp.init else None
        b = self.plan.budget
        steps, epochs = (b.finetune_steps * b.finetune_epochs, b.finetune_epochs) if init else (b.max_steps, b.epochs)
        seed = self.plan.seeds[i]
        return self._train_config(self.plan.run_dir(name, seed), self.train_folders(exp.data, i),
                                  self.train_folders(exp.real, i), exp.mix, init, steps, epochs, seed,
                                  exp.supervision, exp.train)

    def checkpoint(self, name: str, i: int = 0) -> Path:
        key = (name, i)
        if key not in self.checkpoints:
            exp: Experiment = self.plan.experiments[name]
            if exp.init:
                self.checkpoint(exp.init, i)
            job = self._job(name, i)
            self.checkpoints[key] = job if isinstance(job, Path) else run_training(job)
        return self.checkpoints[key]

    def train_all(self, workers: int = 1) -> None:
        """Train every experiment for every seed. Runs whose --init is not trained yet wait for a later wave;
        within a wave up to `workers` runs train at once, each in a process of its own with an equal share of
        the cores (a run's numbers do not depend on what else runs; its thread count may change them in the
        last digits)."""
        todo = [(n, i) for i in range(len(self.plan.seeds)) for n in self.plan.experiments]
        while todo:
            ready = [k for k in todo if not self.plan.experiments[k[0]].init
                     or (self.plan.experiments[k[0]].init, k[1]) in self.checkpoints]
            if workers <= 1:
                for key in ready:
                    self.checkpoint(*key)
            else:
                jobs = {}
                for key in ready:
                    job = self._job(*key)
                    if isinstance(job, Path):
                        self.checkpoints[key] = job
                    else:
                        jobs[key] = job
                if jobs:
                    threads = max(1, (os.cpu_count() or 1) // workers)
                    with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=get_context("spawn"),
                                             initializer=torch_threads, initargs=(threads,)) as pool:
                        futures = {key: pool.submit(run_training, cfg) for key, cfg in jobs.items()}
                        for key, future in futures.items():
                            self.checkpoints[key] = future.result()
            todo = [k for k in todo if k not in ready]

    def predictor(self, name: str, i: int = 0):
        from train.inference import load_predictor

        if (name, i) not in self.predictors:
            self.predictors[(name, i)] = load_predictor(self.checkpoint(name, i), "cpu")
        return self.predictors[(name, i)]

    # -- sections ----------------------------------------------------------------------------------
    def data_section(self) -> tuple[dict, dict]:
        """Per set (a sequence, or a dataset split as one set): kind, frames, image statistics, depth distribution;
        plus raw arrays for figures."""
        section, arrays = {}, {}
        for ref in _references(self.plan):
            name, split = split_reference(ref)
            if name in self.datasets and split is None:
                ref, split = f"{name}:train", "train"
            seqs = self.frames_of(ref) if split else [self.sequence(self.paths[name])]
            per_set = max(1, 12 // len(seqs))    # about 12 frames for the statistics, spread over the worlds
            frames = [seq.rgb(i) for seq in seqs for i in evenly_spread(len(seq), per_set)][:24]
            stats = summarise_frames(frames)
            depths, per_frame, gt_frames = [], [], 0
            for seq in seqs:
                gt_positions = [i for i, f in enumerate(seq.frames) if f.depth is not None]
                gt_frames += len(gt_positions)
                for pos in gt_positions[:: max(1, len(gt_positions) * len(seqs) // 12)]:
                    d, m = load_ground_truth(seq, pos)
                    v = valid_pixels(d, m, sequence_max_depth(seq))
                    depths.append(d[v])
                    per_frame.append(int(v.sum()))
            depth = np.concatenate(depths) if depths else np.zeros(0)
            kind = "synthetic" if name in self.datasets else self.plan.sequences[name].kind
            section[ref] = {
                "kind": kind, "frames": sum(len(q) for q in seqs), "gt_frames": gt_frames, "worlds": len(seqs),
                "resolution": f"{seqs[0].intrinsics.width}x{seqs[0].intrinsics.height}", "path": str(seqs[0].folder),
                "mean_luminance": stats["mean_luminance"], "contrast": stats["contrast"],
                "mean_gradient": stats["mean_gradient"],
                "depth_median_m": float(np.median(depth)) if depth.size else None,
                "depth_p05_m": float(np.percentile(depth, 5)) if depth.size else None,
                "depth_p95_m": float(np.percentile(depth, 95)) if depth.size else None,
                "gt_pixels_per_frame": float(np.mean(per_frame)) if per_frame else None,
            }
            arrays[ref] = {"stats": stats, "samples": frames[:3], "depth": depth}
        return section, arrays

    def matrix_section(self) -> dict:
        """Every experiment on every test, once per seed, combined over seeds (and over the worlds of a dataset
        split). Real tests are also scored within the paper's 100 m (columns "<test>@100m")."""
        tests = self.plan.matrix.get("test", [])
        per: dict[tuple[str, str], list] = {}
        per_raw: dict[tuple[str, str], list] = {}
        base: dict[tuple[str, str], list] = {}
        columns: dict[str, list[str]] = {}
        per_image: dict[str, list] = {}
        frames = self.plan.budget.eval_frames
        for i in range(len(self.plan.seeds)):
            for name in self.plan.experiments:
                source = cached_source(self.predictor(name, i))
                for ref in tests:
                    caps = [(0.0, ""), (PAPER_MAX_DEPTH, CAPPED)] if self.is_real(ref) else [(0.0, "")]
                    for cap, suffix in caps:
                        cols = []
                        for col, folder in self.test_columns(ref, i):
                            seq = self.sequence(folder)
                            settings = EvalSettings(max_frames=frames, also_raw=True, max_depth=cap)
                            doc = evaluate([seq], source, settings)
                            col += suffix
                            cols.append(col)
                            per.setdefault((name, col), []).append(doc["aggregate"][seq.name])
                            per_raw.setdefault((name, col), []).append(doc["aggregate_raw"][seq.name])
                            for b, agg in doc["baselines"][seq.name].items():
                                if name == next(iter(self.plan.experiments)):
                                    base.setdefault((col, b), []).append(agg)
                            if i == 0 and not suffix:
                                per_image.setdefault(name, []).extend(
                                    {**r, "test": col} for r in doc["per_image"])
                        columns[ref + suffix] = cols
        names = list(self.plan.experiments)
        all_cols = list(dict.fromkeys(c for cols in columns.values() for c in cols))
        matrix = {n: {c: combine_seeds(per[(n, c)]) for c in all_cols} for n in names}
        matrix_raw = {n: {c: combine_seeds(per_raw[(n, c)]) for c in all_cols} for n in names}
        baselines = {c: {b: combine_seeds(v) for (cc, b), v in base.items() if cc == c} for c in all_cols}
        groups = {}
        for ref, cols in columns.items():
            baseline_names = sorted({b for (c, b) in base if c in cols})
            groups[ref] = {"columns": cols,
                           "experiments": {n: combine_worlds({c: per[(n, c)] for c in cols}) for n in names},
                           "metric": {n: combine_worlds({c: per_raw[(n, c)] for c in cols}) for n in names},
                           "baselines": {b: combine_worlds({c: base[(c, b)] for c in cols}) for b in baseline_names}}
        return {"matrix": matrix, "matrix_raw": matrix_raw, "baselines": baselines, "groups": groups,
                "per_image": per_image}

    def gap_numbers(self, groups: dict) -> dict:
        m, key = self.plan.matrix, HEADLINE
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

    def generalisation_section(self) -> dict:
        """Self-improvement (first seed): the model fine-tuned on the unseen B, alone or with A, epoch by epoch."""
        g = self.plan.generalisation
        if not g:
            return {}
        base, a, b = g["model"], g["a"], g["b"]
        budget = self.plan.budget
        out = {"model": base, "a": a, "b": b, "epochs": list(range(budget.finetune_epochs + 1)),
               "steps_per_epoch": budget.finetune_steps, "seed": self.plan.seeds[0]}
        settings = EvalSettings(max_frames=budget.eval_frames, baselines=False)

        def score(ckpt: Path, ref: str) -> float:
            from train.inference import load_predictor

            source = predictor_source(load_predictor(ckpt, "cpu"))
            values = [evaluate([q], source, settings)["aggregate"][q.name][HEADLINE] for q in self.frames_of(ref)]
            return float(np.mean(values))

        def folders(ref: str) -> list[str]:
            return [str(f) for _, f in self.test_columns(ref, 0)]

        start = self.checkpoint(base, 0)
        a0, b0 = score(start, a), score(start, b)
        for mode in ("b_only", "combined"):
            ckpt, curve_a, curve_b = start, [a0], [b0]
            for epoch in range(1, budget.finetune_epochs + 1):
                sets = [b] if mode == "b_only" else [a, b]
                data = [f for s in sets if not self.is_real(s) for f in folders(s)]
                real = [f for s in sets if self.is_real(s) for f in folders(s)]
                mix = 0.5 if data and real else None
                # Self-supervised, as the paper's: B's depth is what the scores measure, never what trains.
                ckpt = self._train(self.plan.runs / self.plan.budget_name / f"gen-{base}-{mode}-e{epoch}", data, real,
                                   mix, ckpt, budget.finetune_steps, 1, self.plan.seeds[0])
                curve_a.append(score(ckpt, a))
                curve_b.append(score(ckpt, b))
            out[mode] = {"a": curve_a, "b": curve_b}
        out["note"] = ("fine-tuning is self-supervised on B's own frames (the paper's self-improvement: B's depth is "
                       f"never used); A {'real' if self.is_real(a) else 'synthetic'}, "
                       f"B {'real' if self.is_real(b) else 'synthetic'}")
        return out

    def feature_section(self) -> dict:
        f = self.plan.features
        if not f:
            return {}
        n = self.plan.budget.feature_frames
        out = {"synthetic": f["synthetic"], "real": f["real"], "models": {}}
        for name in f.get("models", []):
            pred = self.predictor(name, 0)
            feats = {}
            for side in ("synthetic", "real"):
                seqs = self.frames_of(f[side])
                per_seq = max(1, n // len(seqs))
                feats[side] = np.stack([pred.pooled_features(seq.rgb(i), seq.intrinsics)
                                        for seq in seqs for i in evenly_spread(len(seq), per_seq)])
            # With a few dozen frames against 512 dimensions the distance is dominated by sampling noise, so it
            # is also given at matched counts next to its floor: the distance between two disjoint halves of
            # the synthetic frames (same domain), with k frames on each side of both.
            syn_a, syn_b = feats["synthetic"][0::2], feats["synthetic"][1::2]
            k = min(len(syn_b), len(feats["real"]))
            out["models"][name] = {"frechet": frechet_distance(feats["synthetic"], feats["real"]),
                                   "n_synthetic": len(feats["synthetic"]), "n_real": len(feats["real"]),
                                   "dims": int(feats["real"].shape[1]), "matched_frames": k,
                                   "frechet_matched": frechet_distance(syn_a[:k], feats["real"][:k]) if k >= 2 else None,
                                   "frechet_floor": frechet_distance(syn_a[:k], syn_b[:k]) if k >= 2 else None}
        return out

    def sgbm_section(self) -> dict:
        """SGBM on every test column of the first seed, and the compared model (first seed) on SGBM's pixels."""
        s = self.plan.sgbm
        if not s.get("test"):
            return {}
        out = {"compare": s.get("compare"), "sequences": {}}
        settings = EvalSettings(max_frames=self.plan.budget.eval_frames, also_raw=True, baselines=False)
        for ref in s["test"]:
            for name, folder in self.test_columns(ref, 0):
                seq = self.sequence(folder)
                if any(f.camera_to_world is None for f in seq.frames if f.depth is not None):
                    out["sequences"][name] = {"skipped": "frames with ground truth but without poses"}
                    continue
                masks = {}
                doc = evaluate([seq], sgbm_source(on_frame=lambda sq, pos, d, v: masks.__setitem__(pos, v)), settings)
                row = {"sgbm": doc["aggregate"][seq.name], "sgbm_raw": doc["aggregate_raw"][seq.name]}
                if s.get("compare"):
                    pred = self.predictor(s["compare"], 0)

                    def on_sgbm_pixels(sq, pos, pred=pred):
                        depth, seen = pred.predict_seen(sq.rgb(pos), sq.intrinsics)
                        return depth, masks[pos] & seen

                    same = evaluate([seq], on_sgbm_pixels, EvalSettings(max_frames=self.plan.budget.eval_frames,
                                                                        baselines=False))
                    row["network_same_pixels"] = same["aggregate"][seq.name]
                out["sequences"][name] = row
        return out

    def realism_section(self) -> dict:
        """[realism] synthetic = [...], real = [...] (tests or sequences): eval.realism against the whole real sets."""
        from eval.realism.crops import CropSettings
        from eval.realism.measure import RealismSettings
        from eval.realism.report_section import realism_section

        table = self.plan.raw.get("realism")
        if not table or not self.plan.budget.realism:
            return {}
        synthetic = {col: folder for ref in table.get("synthetic", []) for col, folder in self.test_columns(ref, 0)}
        real = {ref: self.paths[split_reference(ref)[0]] for ref in table.get("real", [])}
        b = self.plan.budget
        settings = RealismSettings(crop=CropSettings(size=b.realism_crop), seeds=b.realism_seeds)
        out = self.plan.runs / self.plan.budget_name / "realism-progress.json"
        return realism_section(synthetic, real, settings, self.plan.matrix.get("sim_only"),
                               self.plan.matrix.get("real_test"), progress=out, log=self.log)

    def qualitative_section(self, per_image: dict) -> tuple[dict, dict]:
        """The best and worst frame of every test column (first seed) for the chosen model."""
        model = self.plan.qualitative.get("model") or next(iter(self.plan.experiments))
        rows = per_image.get(model, [])
        section, arrays = {"model": model, "sequences": {}}, {}
        for ref in self.plan.matrix.get("test", []):
            columns = self.test_columns(ref, 0)
            for col, folder in columns[:2]:   # a dataset split: its first two worlds
                scored = [r for r in rows if r["test"] == col and r.get("scored")]
                if not scored:
                    continue
                best = max(scored, key=lambda r: r[HEADLINE])
                worst = min(scored, key=lambda r: r[HEADLINE])
                seq = self.sequence(folder)
                pos_of = {f.index: i for i, f in enumerate(seq.frames)}
                key = col.replace(":", "_")
                section["sequences"][key] = {"best": {"frame": best["frame"], HEADLINE: best[HEADLINE]},
                                             "worst": {"frame": worst["frame"], HEADLINE: worst[HEADLINE]}}
                arrays[key] = []
                for tag, r in (("best", best), ("worst", worst)):
                    pos = pos_of[r["frame"]]
                    gt, mask = load_ground_truth(seq, pos)
                    pred, seen = self.predictor(model, 0).predict_seen(seq.rgb(pos), seq.intrinsics)
                    arrays[key].append({"tag": tag, "frame": r["frame"], "rgb": seq.rgb(pos), "pred": pred * r["scale"],
                                        "seen": seen, "gt": gt, "valid": valid_pixels(gt, mask, sequence_max_depth(seq)),
                                        HEADLINE: r[HEADLINE]})
        return section, arrays


def _versions() -> dict:
    out = {"python": platform.python_version()}
    for mod in ("numpy", "torch", "kornia", "cv2", "pycolmap", "scenegen"):
        try:
            out[mod] = getattr(__import__(mod), "__version__", "?")
        except ImportError:
            out[mod] = "not installed"
    try:
        out["git_commit"] = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                                           timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        out["git_commit"] = None
    return out


def run_plan(plan: Plan, log=print, workers: int = 1) -> tuple[dict, dict]:
    """(report document for metrics.json, arrays for the figures); `workers` trainings run at once."""
    t0 = time.time()
    r = PlanRunner(plan, log)
    r.prepare_data()
    r.train_all(workers)
    for i in range(len(plan.seeds)):     # everything trained: a checkpoint that fails to load stops here
        for name in plan.experiments:
            r.predictor(name, i)
    data, data_arrays = r.data_section()
    scores = r.matrix_section()
    doc = {
        "title": plan.title, "budget": plan.budget_name, "seeds": plan.seeds,
        "data": data, "matrix": scores["matrix"], "matrix_raw": scores["matrix_raw"], "baselines": scores["baselines"],
        "groups": scores["groups"], "gap": r.gap_numbers(scores["groups"]),
        "experiments": {n: {"data": e.data, "real": e.real, "mix": e.mix, "init": e.init, "label": e.label,
                            "supervision": e.supervision, "train": e.train,
                            "checkpoints": [str(r.checkpoints[(n, i)]) for i in range(len(plan.seeds))]}
                        for n, e in plan.experiments.items()},
        "generalisation": r.generalisation_section(),
        "features": r.feature_section(),
        "sgbm": r.sgbm_section(),
        "realism": r.realism_section(),
    }
    doc["headline"] = headline_numbers(doc, plan.matrix)
    doc["qualitative"], qual_arrays = r.qualitative_section(scores["per_image"])
    doc["per_image"] = scores["per_image"]
    doc["config"] = {"plan_file": str(plan.path), "plan": plan.raw, "budget_settings": asdict(plan.budget),
                     "seeds": plan.seeds, "versions": _versions(),
                     "command": " ".join(["scenegen"] + sys.argv[1:]) if sys.argv and "scenegen" in sys.argv[0] else None,
                     "train_commands": r.commands, "seconds": round(time.time() - t0, 1),
                     "ground_truth": ("synthetic: exact planar depth, valid below 100 m, sky masked out; real: sparse "
                                      "SfM depth of triangulated points (gt-real), metric from GPS, scored within its "
                                      "own 1 km and, in the columns marked @100m, within the paper's 100 m")}
    return doc, {"data": data_arrays, "qualitative": qual_arrays}
