"""The domain-gap plan (TOML): sequences (where they are, how to make them), experiments, report sections, budgets.

Layout (see experiments/domain_gap.toml for a complete example)::

    title = "..."; runs = "runs/domain-gap"; data_dir = "data/domain-gap"; seeds = [0, 1, 2]
    [budget.<name>]        training/eval sizes; "smoke" and "full" are the usual two (may override seeds and
                           datasets = {<dataset> = "<dataset plan>"}, and choose a subset of the
                           experiments: experiments = [...])
    [datasets.<name>]      plan = "<scenegen dataset plan>": many worlds with short flights, split by world
    [sequences.<name>]     kind = "synthetic" | "real"; path = folder (optional); make = {...} (optional);
                           folds = k (real: cross-validation by runs of frames, see below)
    [experiments.<name>]   data = [...] (synthetic sequences or datasets: their train split, and their val split
                           validates), real = [...], mix = r, init = "<experiment>" (fine-tuning),
                           teacher = "<experiment>" (its checkpoint labels the real frames: --real-supervision pseudo),
                           supervision = "none" | "depth" | "depth+pose", train = {<TrainConfig field> = value}
    [matrix]               test = [...]; sim_only, real_only, mixes = [...], finetuned, synthetic_test, real_test,
                           strict_real_test (the real test's photos with only their well-triangulated SfM points)
    [generalisation]       model, a, b (sequence names)
    [features]             synthetic, real (sequences), models = [...]
    [sgbm]                 test = [...], compare = "<experiment>"
    [qualitative]          model = "<experiment>"
    [camera]               models = [...] (synthetic-only experiments), tests = [...]: the camera study, every model
                           on every test, side by side (a folded real sequence as "<name>:all": all of its frames)
    [signals]              each real training signal's real-only model beside its models with synthetic data
                           (eval/report/signals_section.py)
    extends = "<plan>"     a study over another plan's definitions, with report sections of its own
                           (eval/plan_extends.py)

A test (in [matrix] test, [sgbm] test, synthetic_test, real_test) is a sequence name or "<dataset>:<split>",
which stands for every world of that split, each scored on its own and then averaged. Every experiment is
trained once per seed. A real sequence with folds = k is split into k folds by runs of frames (a run never
straddles two folds); the i-th seed trains on every fold but fold i mod k and is tested on fold i mod k, so
every frame of the sequence is a test frame of some seed and never of a model that trained on it.

Every name a section mentions must be defined; a mistake is a UserError naming the key.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from eval.dataset_folders import dataset_folder
from eval.plan_extends import named_experiments, read_plan_toml, with_dependencies
from eval.report.signals_section import check_signals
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
    seeds: list[int] = field(default_factory=list)      # non-empty: overrides the plan's seeds
    datasets: dict[str, str] = field(default_factory=dict)  # dataset name -> dataset plan, overriding the plan's
    val_every: int = 0                  # steps between validations (0: every epoch)
    flip_average: bool = False          # score every model with test-time flip averaging (train/inference.py)
    realism: bool = True                # run the [realism] block (a smoke budget's few tiny frames cannot)
    realism_crop: int = 64              # crop side of the realism block at the common scale
    realism_seeds: int = 3              # classifier seeds of the realism block
    experiments: list[str] = field(default_factory=list)  # non-empty: only these experiments are trained and
                                        # reported ([matrix] mixes and [features] models keep those among them)


@dataclass
class SequenceEntry:
    name: str
    kind: str
    path: Path
    make: dict | None
    folds: int = 0                      # real: cross-validation folds by runs of frames (0: none)


@dataclass
class DatasetEntry:
    """A `scenegen dataset` plan the report renders into path and uses by split."""

    name: str
    plan: Path
    path: Path


@dataclass
class Experiment:
    name: str
    data: list[str] = field(default_factory=list)
    real: list[str] = field(default_factory=list)
    mix: float | None = None
    init: str = ""
    label: str = ""
    supervision: str = "none"
    train: dict = field(default_factory=dict)   # further TrainConfig settings
    teacher: str = ""                  # an experiment whose checkpoint labels the real frames (pseudo-labels)

    def depends_on(self) -> list[str]:
        """The experiments that must be trained before this one (its --init and its teacher)."""
        return [e for e in (self.init, self.teacher) if e]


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
    seeds: list[int] = field(default_factory=lambda: [0])
    datasets: dict[str, DatasetEntry] = field(default_factory=dict)
    camera: dict = field(default_factory=dict)      # [camera]: models, tests
    seed_folders: bool | None = None                # runs in seed-<s> folders; None: when there are several seeds

    def __post_init__(self):
        if self.seed_folders is None:
            self.seed_folders = len(self.seeds) > 1

    def use_seeds(self, seeds: list[int]) -> None:
        """Train and score these seeds instead of the plan's (bench scripts' --seeds: more seeds for one comparison).
        The runs stay where the plan's own seeds put them: seed-<s> folders whenever either has several seeds."""
        check_seeds(seeds, "--seeds")
        self.seeds = [int(s) for s in seeds]
        self.seed_folders = self.seed_folders or len(self.seeds) > 1

    def narrow(self, names: list[str], tests: list[str] = ()) -> None:
        """Keep only the experiments named (and, transitively, what they are fine-tuned from or taught by) and only
        `tests` as the matrix's tests; every other section is emptied, so that preparing and training the plan
        touch nothing else (bench/train_plan.py, bench/camera_study.py: part of a plan without the report)."""
        _require_names("the experiments asked for", names, self.experiments, "experiment")
        _tests("the tests asked for", tests, self.sequences, self.datasets)
        keep, todo = set(), list(names)
        while todo:
            name = todo.pop()
            if name not in keep:
                keep.add(name)
                todo += self.experiments[name].depends_on()
        self.experiments = {n: e for n, e in self.experiments.items() if n in keep}
        self.camera, self.matrix = {}, {"test": list(tests)}
        self.sgbm, self.features, self.generalisation = {}, {}, {}

    def run_dir(self, experiment: str, seed: int | None = None) -> Path:
        """runs/<budget>/<experiment>, with a seed-<s> folder below it for every seed but a lone one."""
        base = self.runs / self.budget_name / experiment
        return base if seed is None or not self.seed_folders else base / f"seed-{seed}"

    def test_sequences(self) -> list[str]:
        names = list(self.matrix.get("test", []))
        for extra in self.sgbm.get("test", []):
            if extra not in names:
                names.append(extra)
        return names


def check_seeds(seeds: list[int], where: str) -> None:
    """UserError unless seeds is a non-empty list of different training seeds, none negative."""
    if not seeds:
        raise UserError(f"{where} names no seed; give at least one")
    if len(set(seeds)) != len(seeds):
        raise UserError(f"{where} {list(seeds)} repeat a seed; every training seed must be different")
    if min(seeds) < 0:
        raise UserError(f"{where} {list(seeds)}: a training seed must be 0 or more")


def plan_references(plan: Plan) -> list[str]:
    """Every sequence or dataset reference the plan uses (training sets and tests), in order."""
    refs = []
    for exp in plan.experiments.values():
        refs += exp.data + exp.real
    refs += plan.test_sequences() + list(plan.camera.get("tests", []))
    for key in ("a", "b"):
        if plan.generalisation.get(key):
            refs.append(plan.generalisation[key])
    for key in ("synthetic", "real"):
        if plan.features.get(key):
            refs.append(plan.features[key])
    return list(dict.fromkeys(refs))


def split_reference(ref: str) -> tuple[str, str | None]:
    """"syn:test" -> ("syn", "test"); "lewis" -> ("lewis", None)."""
    name, _, split = ref.partition(":")
    return name, (split or None)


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


def _tests(where: str, refs, sequences: dict, datasets: dict) -> None:
    """Every test reference is a sequence, "<dataset>:<split>" of a defined dataset, or "<sequence>:all" (every frame
    of a folded real sequence, for models that never trained on it)."""
    for ref in refs:
        name, split = split_reference(ref)
        if split == "all" and name in sequences:
            continue
        if split is None:
            _require_names(where, [name], sequences, "sequence")
        else:
            _require_names(where, [name], datasets, "dataset")
            if split not in ("train", "val", "test"):
                raise UserError(f"plan: {where} names {ref!r}; a dataset's split is train, val or test")


def _experiment(name: str, entry: dict, sequences: dict, datasets: dict) -> Experiment:
    from train.config import TrainConfig
    from train.supervision import SUPERVISION_MODES

    unknown = set(entry) - {"data", "real", "mix", "init", "teacher", "label", "supervision", "train"}
    if unknown:
        raise UserError(f"plan: experiment {name!r} has unknown keys {sorted(unknown)}")
    exp = Experiment(name, list(entry.get("data", [])), list(entry.get("real", [])), entry.get("mix"),
                     entry.get("init", ""), entry.get("label", name), entry.get("supervision", "none"),
                     dict(entry.get("train", {})), entry.get("teacher", ""))
    _require_names(f"experiment {name!r} data", exp.data, {**sequences, **datasets}, "sequence or dataset")
    _require_names(f"experiment {name!r} real", exp.real, sequences, "sequence")
    if exp.supervision not in SUPERVISION_MODES:
        raise UserError(f"plan: experiment {name!r} has supervision {exp.supervision!r}; choose one of "
                        f"{', '.join(SUPERVISION_MODES)}")
    fixed = {"data", "real", "mix", "init", "out", "supervision", "seed", "resume", "val_data", "teacher"}
    bad = sorted(set(exp.train) - (set(TrainConfig.__dataclass_fields__) - fixed))
    if bad:
        raise UserError(f"plan: experiment {name!r} train = {{...}} has keys {bad} that are not TrainConfig "
                        f"settings a plan may set (see `scenegen train --help`)")
    return exp


def _budget_experiments(where: str, chosen: list[str], experiments: dict, raw: dict) -> dict:
    """The experiments a budget's experiments = [...] keeps (with what each is fine-tuned from); [matrix]
    mixes and [features] models in raw are narrowed to them, and every other section must name a kept one."""
    _require_names(where, chosen, experiments, "experiment")
    kept = {name: experiments[name] for name in chosen}
    for exp in kept.values():
        for dep in exp.depends_on():
            if dep not in kept:
                raise UserError(f"plan: {where} keeps {exp.name!r} but not {dep!r}, "
                                f"which it is fine-tuned from or taught by; add {dep!r}")
    matrix, features, camera = raw.get("matrix", {}), raw.get("features", {}), raw.get("camera", {})
    if "models" in camera:
        camera["models"] = [m for m in camera["models"] if m in kept]
    if "mixes" in matrix:
        matrix["mixes"] = [m for m in matrix["mixes"] if m in kept]
    if "models" in features:
        features["models"] = [m for m in features["models"] if m in kept]
    refs = [("[matrix] " + k, matrix.get(k)) for k in ("sim_only", "real_only", "finetuned")]
    refs += [("[generalisation] model", raw.get("generalisation", {}).get("model")),
             ("[sgbm] compare", raw.get("sgbm", {}).get("compare")),
             ("[qualitative] model", raw.get("qualitative", {}).get("model"))]
    for section, name in refs:
        if name is not None and name not in kept:
            raise UserError(f"plan: {section} names experiment {name!r}, which {where} leaves out; keep it there")
    return kept


def _check_camera(camera: dict, experiments: dict, sequences: dict, datasets: dict) -> None:
    """[camera]: models are defined experiments that train on synthetic frames only; tests are test references."""
    unknown = set(camera) - {"models", "tests"}
    if unknown:
        raise UserError(f"plan: [camera] has unknown keys {sorted(unknown)}; it takes models = [...] and tests = [...]")
    _require_names("[camera] models", camera.get("models", []), experiments, "experiment")
    for name in camera.get("models", []):
        if experiments[name].real or experiments[name].init:
            raise UserError(f"plan: [camera] model {name!r} trains on real frames (or from another model); the camera "
                            f"study compares synthetic-only models, which may be tested on every real photo")
    _tests("[camera] tests", camera.get("tests", []), sequences, datasets)


def load_plan(path: str | Path, budget: str = "full", only: list[str] | None = None) -> Plan:
    """Read and check a plan file; relative paths are taken from the current folder. only (`scenegen report
    --experiments`) replaces the budget's experiments = [...] with a subset of the plan's experiments."""
    path = Path(path)
    raw = read_plan_toml(path)
    b = _budget(raw, budget)
    where = f"[budget.{budget}] experiments"
    if only:
        b.experiments, where = list(dict.fromkeys(only)), "--experiments"
    data_dir = Path(raw.get("data_dir", "data/domain-gap"))
    sequences = {}
    for name, entry in raw.get("sequences", {}).items():
        kind = entry.get("kind")
        if kind not in ("synthetic", "real"):
            raise UserError(f"plan: sequence {name!r} needs kind = \"synthetic\" or \"real\"")
        seq_path = Path(entry["path"]) if "path" in entry else data_dir / budget / name
        folds = int(entry.get("folds", 0))
        if folds and (kind != "real" or folds < 2):
            raise UserError(f"plan: sequence {name!r} has folds = {folds}; folds are for real sequences, 2 or more")
        sequences[name] = SequenceEntry(name, kind, seq_path, entry.get("make"), folds)
    datasets = {}
    for name, entry in raw.get("datasets", {}).items():
        if set(entry) != {"plan"}:
            raise UserError(f"plan: [datasets.{name}] takes one key, plan = \"<dataset plan>\"")
        if name in sequences:
            raise UserError(f"plan: {name!r} is both a sequence and a dataset; rename one")
        dataset_plan = Path(b.datasets.get(name, entry["plan"]))
        datasets[name] = DatasetEntry(name, dataset_plan, dataset_folder(data_dir, budget, name, dataset_plan))
    _require_names("[budget] datasets", list(b.datasets), datasets, "dataset")
    experiments = {}
    for name, entry in raw.get("experiments", {}).items():
        exp = _experiment(name, entry, sequences, datasets)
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
        for key, dep in (("init", exp.init), ("teacher", exp.teacher)):
            if dep:
                _require_names(f"experiment {exp.name!r} ({key})", [dep], experiments, "experiment")
        if exp.teacher and "pseudo" not in exp.train.get("real_supervision", []):
            raise UserError(f"plan: experiment {exp.name!r} names a teacher but its train.real_supervision has no "
                            f"\"pseudo\"; add it, or drop the teacher")
    if "extends" in raw and not b.experiments:       # a study over its base: what its own sections name
        b.experiments, where = with_dependencies(named_experiments(raw), experiments), "the plan's sections"
        if not b.experiments:
            raise UserError(f"plan {path} extends {raw['extends']} but its sections name no experiment; name some in "
                            f"[matrix], [signals] or [camera]")
    if b.experiments:
        experiments = _budget_experiments(where, b.experiments, experiments, raw)
    seeds = [int(s) for s in (b.seeds or raw.get("seeds") or [raw.get("seed", 0)])]
    check_seeds(seeds, "plan: seeds")
    plan = Plan(path, raw.get("title", path.stem), budget, b, Path(raw.get("runs", "runs/domain-gap")), sequences,
                experiments, raw.get("matrix", {}), raw.get("generalisation", {}), raw.get("features", {}),
                raw.get("sgbm", {}), raw.get("qualitative", {}), raw, seeds, datasets)
    _tests("[matrix] test", plan.matrix.get("test", []), sequences, datasets)
    for key in ("synthetic_test", "real_test", "strict_real_test"):
        if key in plan.matrix:
            _tests(f"[matrix] {key}", [plan.matrix[key]], sequences, datasets)
            if plan.matrix[key] not in plan.matrix.get("test", []):
                raise UserError(f"plan: [matrix] {key} = {plan.matrix[key]!r} is not one of [matrix] test")
    for key in ("sim_only", "real_only", "finetuned"):
        if key in plan.matrix:
            _require_names(f"[matrix] {key}", [plan.matrix[key]], experiments, "experiment")
    _require_names("[matrix] mixes", plan.matrix.get("mixes", []), experiments, "experiment")
    if plan.generalisation:
        _require_names("[generalisation] model", [plan.generalisation.get("model")], experiments, "experiment")
        _tests("[generalisation]", [plan.generalisation.get("a"), plan.generalisation.get("b")], sequences, datasets)
    if plan.features:
        _tests("[features]", [plan.features.get("synthetic"), plan.features.get("real")], sequences, datasets)
        _require_names("[features] models", plan.features.get("models", []), experiments, "experiment")
    _tests("[sgbm] test", plan.sgbm.get("test", []), sequences, datasets)
    realism = raw.get("realism", {})
    _tests("[realism]", list(realism.get("synthetic", [])) + list(realism.get("real", [])), sequences, datasets)
    _check_camera(plan.raw.get("camera", {}), experiments, sequences, datasets)
    check_signals(plan.raw.get("signals", {}), experiments, plan.matrix.get("test", []))
    plan.camera = dict(plan.raw.get("camera", {}))
    if "compare" in plan.sgbm:
        _require_names("[sgbm] compare", [plan.sgbm["compare"]], experiments, "experiment")
    if "model" in plan.qualitative:
        _require_names("[qualitative] model", [plan.qualitative["model"]], experiments, "experiment")
    return plan
