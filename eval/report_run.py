"""Carry out a domain-gap plan: make missing sequences, train missing runs, evaluate, and collect the numbers.

The result is one JSON-ready document (the report's metrics.json) plus what the figures need
(predictions of a few frames, image statistics); eval.report turns it into report.html / report.md.
"""

from __future__ import annotations

import platform
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from eval.evaluate import EvalSettings, evaluate, load_ground_truth, predictor_source, \
    sequence_max_depth
from eval.frechet import frechet_distance
from eval.image_stats import summarise_frames
from scenegen.depth_metrics import valid_pixels
from eval.plan import Experiment, Plan
from eval.plan_data import check_sequences, ensure_sequences
from eval.sgbm import sgbm_source
from render.sequence import Sequence, read_sequence
from scenegen.errors import UserError

HEADLINE = "delta_1.25"


def _used_sequences(plan: Plan) -> list[str]:
    names = []
    for exp in plan.experiments.values():
        names += exp.data + exp.real
    names += plan.test_sequences()
    for key in ("a", "b"):
        if plan.generalisation.get(key):
            names.append(plan.generalisation[key])
    for key in ("synthetic", "real"):
        if plan.features.get(key):
            names.append(plan.features[key])
    return list(dict.fromkeys(names))


class PlanRunner:
    """Holds the plan, the sequence folders and the checkpoints while the report is computed."""

    def __init__(self, plan: Plan, log=print):
        self.plan, self.log = plan, log
        self.paths: dict[str, Path] = {}
        self.seqs: dict[str, Sequence] = {}
        self.checkpoints: dict[str, Path] = {}
        self.predictors: dict[str, object] = {}
        self.commands: list[str] = []

    # -- data and training -------------------------------------------------------------------------
    def prepare_data(self) -> None:
        names = _used_sequences(self.plan)
        check_sequences(self.plan, names)
        self.paths = ensure_sequences(self.plan, names, self.log)
        self.seqs = {n: read_sequence(p) for n, p in self.paths.items()}

    def _train(self, out: Path, data: list[str], real: list[str], mix, init: Path | None, steps: int,
               epochs: int) -> Path:
        from train.config import TrainConfig
        from train.runlog import MetricsLog
        from train.trainer import train

        best, last = out / "best.pt", out / "last.pt"
        if MetricsLog(out / "metrics.jsonl").finished() and (best.is_file() or last.is_file()):
            self.log(f"reusing {best if best.is_file() else last}")
            return best if best.is_file() else last
        b = self.plan.budget
        cfg = TrainConfig(data=[str(self.paths[n]) for n in data], real=[str(self.paths[n]) for n in real], mix=mix,
                          out=str(out), resolution=b.resolution, epochs=epochs, max_steps=steps,
                          batch_size=b.batch_size, init=str(init) if init else "", resume=last.is_file(),
                          device=b.device, precision=b.precision, seed=int(self.plan.raw.get("seed", 0)),
                          val_max_frames=8)
        cmd = ["scenegen", "train"] + (["--data", *cfg.data] if cfg.data else []) + (
            ["--real", *cfg.real] if cfg.real else []) + (["--mix", str(mix)] if mix is not None else []) + [
            "--out", cfg.out, "--resolution", cfg.resolution, "--epochs", str(epochs), "--max-steps", str(steps),
            "--batch-size", str(cfg.batch_size), "--seed", str(cfg.seed), "--precision", cfg.precision] + (
            ["--init", cfg.init] if cfg.init else []) + (["--resume"] if cfg.resume else [])
        self.commands.append(" ".join(cmd))
        self.log("training: " + " ".join(cmd))
        run = train(cfg, log=lambda m: None)
        return best if (run / "best.pt").is_file() else run / "last.pt"

    def checkpoint(self, name: str) -> Path:
        if name not in self.checkpoints:
            exp: Experiment = self.plan.experiments[name]
            init = self.checkpoint(exp.init) if exp.init else None
            b = self.plan.budget
            steps, epochs = (b.finetune_steps * b.finetune_epochs, b.finetune_epochs) if init else (b.max_steps, b.epochs)
            self.checkpoints[name] = self._train(self.plan.run_dir(name), exp.data, exp.real, exp.mix, init, steps, epochs)
        return self.checkpoints[name]

    def predictor(self, name: str):
        from train.inference import load_predictor

        if name not in self.predictors:
            self.predictors[name] = load_predictor(self.checkpoint(name), "cpu")
        return self.predictors[name]

    # -- sections ----------------------------------------------------------------------------------
    def data_section(self) -> tuple[dict, dict]:
        """Per sequence: kind, frames, image statistics, depth distribution; plus raw arrays for figures."""
        section, arrays = {}, {}
        for name, seq in self.seqs.items():
            positions = np.linspace(0, len(seq) - 1, min(len(seq), 12)).round().astype(int)
            frames = [seq.rgb(int(i)) for i in sorted(set(positions))]
            stats = summarise_frames(frames)
            depths, per_frame = [], []
            gt_positions = [i for i, f in enumerate(seq.frames) if f.depth is not None]
            for pos in gt_positions[:: max(1, len(gt_positions) // 12)]:
                d, m = load_ground_truth(seq, pos)
                v = valid_pixels(d, m, sequence_max_depth(seq))
                depths.append(d[v])
                per_frame.append(int(v.sum()))
            depth = np.concatenate(depths) if depths else np.zeros(0)
            section[name] = {
                "kind": self.plan.sequences[name].kind, "frames": len(seq), "gt_frames": len(gt_positions),
                "resolution": f"{seq.intrinsics.width}x{seq.intrinsics.height}", "path": str(seq.folder),
                "mean_luminance": stats["mean_luminance"], "contrast": stats["contrast"],
                "mean_gradient": stats["mean_gradient"],
                "depth_median_m": float(np.median(depth)) if depth.size else None,
                "depth_p05_m": float(np.percentile(depth, 5)) if depth.size else None,
                "depth_p95_m": float(np.percentile(depth, 95)) if depth.size else None,
                "gt_pixels_per_frame": float(np.mean(per_frame)) if per_frame else None,
            }
            arrays[name] = {"stats": stats, "samples": frames[:3], "depth": depth}
        return section, arrays

    def evaluate_model(self, name: str, tests: list[str]) -> dict:
        settings = EvalSettings(max_frames=self.plan.budget.eval_frames)
        return evaluate([self.seqs[t] for t in tests], predictor_source(self.predictor(name)), settings)

    def matrix_section(self) -> tuple[dict, dict, dict]:
        tests = self.plan.matrix.get("test", [])
        matrix, baselines, per_image = {}, {}, {}
        for name in self.plan.experiments:
            doc = self.evaluate_model(name, tests)
            # Evaluated under the folder names; the matrix is keyed by the plan's sequence names.
            by_folder = dict(zip([self.seqs[t].name for t in tests], tests))
            matrix[name] = {by_folder.get(k, k): v for k, v in doc["aggregate"].items()}
            per_image[name] = doc["per_image"]
            for k, v in doc["baselines"].items():
                baselines.setdefault(by_folder.get(k, k), v)
        return matrix, baselines, per_image

    def gap_numbers(self, matrix: dict) -> dict:
        m, key = self.plan.matrix, HEADLINE
        syn_t, real_t = m.get("synthetic_test"), m.get("real_test")
        if not (syn_t and real_t):
            return {}

        def val(exp, test):
            return (matrix.get(exp, {}).get(test) or {}).get(key)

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
        g = self.plan.generalisation
        if not g:
            return {}
        base, a, b = g["model"], g["a"], g["b"]
        b_is_real = self.plan.sequences[b].kind == "real"
        a_is_real = self.plan.sequences[a].kind == "real"
        budget = self.plan.budget
        out = {"model": base, "a": a, "b": b, "epochs": list(range(budget.finetune_epochs + 1)),
               "steps_per_epoch": budget.finetune_steps}
        settings = EvalSettings(max_frames=budget.eval_frames, baselines=False)

        def score(ckpt: Path) -> tuple[float, float]:
            from train.inference import load_predictor

            p = predictor_source(load_predictor(ckpt, "cpu"))
            da = evaluate([self.seqs[a]], p, settings)["aggregate"][self.seqs[a].name][HEADLINE]
            db = evaluate([self.seqs[b]], p, settings)["aggregate"][self.seqs[b].name][HEADLINE]
            return da, db

        start = self.checkpoint(base)
        a0, b0 = score(start)
        for mode in ("b_only", "combined"):
            ckpt, curve_a, curve_b = start, [a0], [b0]
            for epoch in range(1, budget.finetune_epochs + 1):
                sets = [b] if mode == "b_only" else [a, b]
                data = [s for s in sets if self.plan.sequences[s].kind == "synthetic"]
                real = [s for s in sets if self.plan.sequences[s].kind == "real"]
                mix = 0.5 if data and real else None
                ckpt = self._train(self.plan.runs / self.plan.budget_name / f"gen-{base}-{mode}-e{epoch}", data, real,
                                   mix, ckpt, budget.finetune_steps, 1)
                da, db = score(ckpt)
                curve_a.append(da)
                curve_b.append(db)
            out[mode] = {"a": curve_a, "b": curve_b}
        out["note"] = ("fine-tuning is self-supervised on B's own frames (the paper's self-improvement); "
                       f"A {'real' if a_is_real else 'synthetic'}, B {'real' if b_is_real else 'synthetic'}")
        return out

    def feature_section(self) -> dict:
        f = self.plan.features
        if not f:
            return {}
        n = self.plan.budget.feature_frames
        out = {"synthetic": f["synthetic"], "real": f["real"], "models": {}}
        for name in f.get("models", []):
            pred = self.predictor(name)
            feats = {}
            for side in ("synthetic", "real"):
                seq = self.seqs[f[side]]
                idx = sorted(set(np.linspace(0, len(seq) - 1, min(n, len(seq))).round().astype(int)))
                feats[side] = np.stack([pred.pooled_features(seq.rgb(int(i))) for i in idx])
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
        s = self.plan.sgbm
        if not s.get("test"):
            return {}
        out = {"compare": s.get("compare"), "sequences": {}}
        settings = EvalSettings(max_frames=self.plan.budget.eval_frames, also_raw=True, baselines=False)
        for name in s["test"]:
            seq = self.seqs[name]
            if any(f.camera_to_world is None for i, f in enumerate(seq.frames) if f.depth is not None):
                out["sequences"][name] = {"skipped": "frames with ground truth but without poses"}
                continue
            masks = {}
            doc = evaluate([seq], sgbm_source(on_frame=lambda sq, pos, d, v: masks.__setitem__(pos, v)), settings)
            row = {"sgbm": doc["aggregate"][seq.name], "sgbm_raw": doc["aggregate_raw"][seq.name]}
            if s.get("compare"):
                pred = self.predictor(s["compare"])

                def on_sgbm_pixels(sq, pos, pred=pred):
                    return pred.predict(sq.rgb(pos)), masks[pos]

                same = evaluate([seq], on_sgbm_pixels, EvalSettings(max_frames=self.plan.budget.eval_frames,
                                                                    baselines=False))
                row["network_same_pixels"] = same["aggregate"][seq.name]
            out["sequences"][name] = row
        return out

    def qualitative_section(self, per_image: dict) -> tuple[dict, dict]:
        model = self.plan.qualitative.get("model") or next(iter(self.plan.experiments))
        rows = per_image.get(model, [])
        section, arrays = {"model": model, "sequences": {}}, {}
        by_folder = {self.seqs[t].name: t for t in self.plan.matrix.get("test", [])}
        for folder, test in by_folder.items():
            scored = [r for r in rows if r["sequence"] == folder and r.get("scored")]
            if not scored:
                continue
            best = max(scored, key=lambda r: r[HEADLINE])
            worst = min(scored, key=lambda r: r[HEADLINE])
            seq = self.seqs[test]
            pos_of = {f.index: i for i, f in enumerate(seq.frames)}
            section["sequences"][test] = {"best": {"frame": best["frame"], HEADLINE: best[HEADLINE]},
                                          "worst": {"frame": worst["frame"], HEADLINE: worst[HEADLINE]}}
            arrays[test] = []
            for tag, r in (("best", best), ("worst", worst)):
                pos = pos_of[r["frame"]]
                gt, mask = load_ground_truth(seq, pos)
                pred = self.predictor(model).predict(seq.rgb(pos))
                arrays[test].append({"tag": tag, "frame": r["frame"], "rgb": seq.rgb(pos), "pred": pred * r["scale"],
                                     "gt": gt, "valid": valid_pixels(gt, mask, sequence_max_depth(seq)),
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


def run_plan(plan: Plan, log=print) -> tuple[dict, dict]:
    """(report document for metrics.json, arrays for the figures)."""
    t0 = time.time()
    r = PlanRunner(plan, log)
    r.prepare_data()
    for name in plan.experiments:        # train everything first: a checkpoint that fails to load stops here
        r.predictor(name)
    data, data_arrays = r.data_section()
    matrix, baselines, per_image = r.matrix_section()
    doc = {
        "title": plan.title, "budget": plan.budget_name,
        "data": data, "matrix": matrix, "baselines": baselines, "gap": r.gap_numbers(matrix),
        "experiments": {n: {"data": e.data, "real": e.real, "mix": e.mix, "init": e.init, "label": e.label,
                            "checkpoint": str(r.checkpoints[n])} for n, e in plan.experiments.items()},
        "generalisation": r.generalisation_section(),
        "features": r.feature_section(),
        "sgbm": r.sgbm_section(),
    }
    doc["qualitative"], qual_arrays = r.qualitative_section(per_image)
    doc["per_image"] = per_image
    doc["config"] = {"plan_file": str(plan.path), "plan": plan.raw, "budget_settings": asdict(plan.budget),
                     "seed": int(plan.raw.get("seed", 0)), "versions": _versions(),
                     "command": " ".join(["scenegen"] + sys.argv[1:]) if sys.argv and "scenegen" in sys.argv[0] else None,
                     "train_commands": r.commands, "seconds": round(time.time() - t0, 1),
                     "ground_truth": ("synthetic: exact planar depth, valid below 100 m, sky masked out; real: sparse "
                                      "SfM depth of triangulated points (gt-real), metric from GPS")}
    return doc, {"data": data_arrays, "qualitative": qual_arrays}
