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

from eval.headline import headline_numbers
from eval.plan import Experiment, Plan, plan_references, split_reference
from eval.plan_data import check_sequences, ensure_datasets, ensure_sequences, fold_folders, sfm_fold_folder
from eval.report.camera_section import camera_section
from eval.report.data_section import data_section
from eval.report.distance_section import distance_section
from eval.report.features import feature_section
from eval.report.generalisation import generalisation_section
from eval.report.matrix_section import gap_numbers, matrix_section
from eval.report.qualitative import qualitative_section
from eval.report.realism_block import realism_section
from eval.report.sgbm_section import sgbm_section
from eval.report.signals_section import signal_numbers
from render.sequence import Sequence, read_sequence
from scenegen.lifetime import die_with_parent


def flag_text(key: str, value) -> str:
    """A TrainConfig setting as the `scenegen train` flag that sets it (for the report's list of commands)."""
    flag = "--" + key.replace("_", "-")
    return f"{flag} {' '.join(map(str, value))}" if isinstance(value, list) else f"{flag}={value}"


def run_training(cfg) -> Path:
    """Train one run (in this process or a pool worker); returns its best.pt, or last.pt where none was kept."""
    from train.trainer import train

    run = train(cfg, log=lambda m: None)
    return run / "best.pt" if (run / "best.pt").is_file() else run / "last.pt"


def training_worker(threads: int, parent_pid: int) -> None:
    """Pool-worker initialiser: die with the report (a killed report leaves no training behind), torch on
    `threads` threads (workers share the cores instead of oversubscribing them)."""
    import torch

    die_with_parent(parent_pid)
    torch.set_num_threads(threads)


def training_pool(processes: int, threads: int) -> ProcessPoolExecutor:
    """`processes` fresh processes (spawned: no torch state forked) that train runs on `threads` threads each
    and die with this process."""
    return ProcessPoolExecutor(processes, mp_context=get_context("spawn"), initializer=training_worker,
                               initargs=(threads, os.getpid()))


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
        self.flip_average = plan.budget.flip_average      # test-time flip averaging of every model
        self.score_last = False            # score each run's last.pt instead of its best.pt (bench/camera_study.py)

    # -- data --------------------------------------------------------------------------------------
    def prepare_data(self) -> None:
        refs = [split_reference(r)[0] for r in plan_references(self.plan)]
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

    def train_folders(self, names: list[str], i: int, own_sfm: bool = False) -> list[str]:
        """Training folders of seed index i: a dataset as its folder (the trainer takes its train and val split),
        a folded sequence as its training folds (own_sfm: as photos reconstructed on their own, so that no photo of
        the test fold enters the SfM that supervises), any other sequence as its folder."""
        out = []
        for name in names:
            if name in self.datasets:
                out.append(str(self.datasets[name]))
            elif name in self.folds and own_sfm:
                k = i % len(self.folds[name])
                entry = self.plan.sequences[name]
                out.append(str(sfm_fold_folder(entry, self.sequence(self.paths[name]), k, self.log)))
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
        if split == "all" and name in self.paths:       # every frame of a (folded) real sequence
            return [(ref, self.paths[name])]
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
            flag_text(k, v) for k, v in settings.items()] + (
            ["--init", cfg.init] if cfg.init else []) + (["--resume"] if cfg.resume else [])
        self.commands.append(" ".join(cmd))
        self.log("training: " + " ".join(cmd))
        return cfg

    def train_run(self, *args, **kwargs) -> Path:
        """Train one run now (or take its finished checkpoint); arguments as _train_config."""
        job = self._train_config(*args, **kwargs)
        return job if isinstance(job, Path) else run_training(job)

    def _job(self, name: str, i: int):
        """The training job (TrainConfig or finished checkpoint) of experiment `name` for seed index i; its
        --init and teacher must be trained already."""
        exp: Experiment = self.plan.experiments[name]
        init = self.checkpoints[(exp.init, i)] if exp.init else None
        b = self.plan.budget
        steps, epochs = (b.finetune_steps * b.finetune_epochs, b.finetune_epochs) if init else (b.max_steps, b.epochs)
        seed = self.plan.seeds[i]
        own_sfm = "sfm" in exp.train.get("real_supervision", [])
        extra = {**exp.train, **({"teacher": str(self.checkpoints[(exp.teacher, i)])} if exp.teacher else {})}
        return self._train_config(self.plan.run_dir(name, seed), self.train_folders(exp.data, i),
                                  self.train_folders(exp.real, i, own_sfm), exp.mix, init, steps, epochs, seed,
                                  exp.supervision, extra)

    def checkpoint(self, name: str, i: int = 0) -> Path:
        key = (name, i)
        if key not in self.checkpoints:
            exp: Experiment = self.plan.experiments[name]
            for dep in exp.depends_on():
                self.checkpoint(dep, i)
            job = self._job(name, i)
            self.checkpoints[key] = job if isinstance(job, Path) else run_training(job)
        return self.checkpoints[key]

    def train_all(self, workers: int = 1) -> None:
        """Train every experiment for every seed. Runs whose --init or teacher is not trained yet wait for a later
        wave; within a wave up to `workers` runs train at once, each in a process of its own with an equal share of
        the cores (a run's numbers do not depend on what else runs; its thread count may change them in the
        last digits). A finished run is taken at once, so the runs that start from it join the same wave."""
        todo = [(n, i) for i in range(len(self.plan.seeds)) for n in self.plan.experiments]
        while todo:
            jobs = self._wave(todo)
            if not jobs:
                if todo:
                    raise RuntimeError(f"runs wait on each other: {sorted(todo)}")
                break
            if workers <= 1:
                for key, cfg in jobs.items():
                    self.checkpoints[key] = run_training(cfg)
            else:
                threads = max(1, (os.cpu_count() or 1) // workers)
                with training_pool(min(workers, len(jobs)), threads) as pool:
                    futures = {key: pool.submit(run_training, cfg) for key, cfg in jobs.items()}
                    for key, future in futures.items():
                        self.checkpoints[key] = future.result()
            todo[:] = [k for k in todo if k not in jobs]

    def _wave(self, todo: list[tuple[str, int]]) -> dict:
        """The runs of `todo` that can train now (their --init and teacher trained); finished runs are recorded as
        checkpoints and leave `todo` on the way, until no more become ready."""
        jobs: dict = {}
        changed = True
        while changed:
            changed = False
            for key in [k for k in todo if k not in jobs]:
                if not all((dep, key[1]) in self.checkpoints for dep in self.plan.experiments[key[0]].depends_on()):
                    continue
                job = self._job(*key)
                if isinstance(job, Path):
                    self.checkpoints[key] = job
                    todo.remove(key)
                    changed = True
                else:
                    jobs[key] = job
        return jobs

    def predictor(self, name: str, i: int = 0):
        from train.inference import load_predictor

        if (name, i) not in self.predictors:
            path = self.checkpoint(name, i)
            path = path.with_name("last.pt") if self.score_last else path
            predictor = load_predictor(path, "cpu")
            predictor.flip_average = self.flip_average
            self.predictors[(name, i)] = predictor
        return self.predictors[(name, i)]


def trained_runner(plan_path: str, budget: str, models: list[str], tests: list[str], workers: int = 1,
                   seeds: list[int] | None = None) -> PlanRunner:
    """A PlanRunner for chosen models and tests of a plan (bench/camera_study.py, bench/error_by_distance.py): the plan
    narrowed to them (and to seeds, when given), its data made and every model trained (finished runs reused), as
    `scenegen report` would."""
    from eval.plan import load_plan

    plan = load_plan(plan_path, budget)
    plan.narrow(models, tests)
    if seeds:
        plan.use_seeds(seeds)
    runner = PlanRunner(plan)
    runner.prepare_data()
    runner.train_all(workers)
    return runner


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
    data, data_arrays = data_section(r)
    scores = matrix_section(r)
    doc = {
        "title": plan.title, "budget": plan.budget_name, "seeds": plan.seeds,
        "data": data, "matrix": scores["matrix"], "matrix_raw": scores["matrix_raw"], "baselines": scores["baselines"],
        "groups": scores["groups"], "gap": gap_numbers(r, scores["groups"]),
        "experiments": {n: {"data": e.data, "real": e.real, "mix": e.mix, "init": e.init, "teacher": e.teacher, "label": e.label,
                            "supervision": e.supervision, "train": e.train,
                            "checkpoints": [str(r.checkpoints[(n, i)]) for i in range(len(plan.seeds))]}
                        for n, e in plan.experiments.items()},
        "generalisation": generalisation_section(r),
        "features": feature_section(r),
        "sgbm": sgbm_section(r),
        "realism": realism_section(r),
        "camera": camera_section(r),
        "distance": distance_section(r),
    }
    doc["headline"] = headline_numbers(doc, plan.matrix)
    doc["signals"] = signal_numbers(doc, plan.raw.get("signals", {}))
    doc["qualitative"], qual_arrays = qualitative_section(r, scores["per_image"])
    doc["per_image"] = scores["per_image"]
    doc["config"] = {"plan_file": str(plan.path), "plan": plan.raw, "budget_settings": asdict(plan.budget),
                     "seeds": plan.seeds, "versions": _versions(),
                     "command": " ".join(["scenegen"] + sys.argv[1:]) if sys.argv and "scenegen" in sys.argv[0] else None,
                     "train_commands": r.commands, "seconds": round(time.time() - t0, 1),
                     "ground_truth": ("synthetic: exact planar depth, valid below 100 m, sky masked out; real: sparse "
                                      "SfM depth of triangulated points (gt-real), metric from GPS, scored within its "
                                      "own 1 km and, in the columns marked @100m, within the paper's 100 m")}
    return doc, {"data": data_arrays, "qualitative": qual_arrays}
