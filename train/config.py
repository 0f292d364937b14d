"""Training configuration: the TrainConfig dataclass (paper defaults), named CPU presets, resolution parsing."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from scenegen.errors import UserError
from train.networks import DEPTH_OUTPUTS, POSE_INPUTS
from train.precision import PRECISIONS
from train.pseudo_labels import PSEUDO_SCALES
from train.schedule import LR_SCHEDULES
from train.supervision import DEPTH_LOSSES, SUPERVISION_MODES
from train.triplets import REFERENCES

RESOLUTION_MULTIPLE = 32  # the encoder downsamples 5 times
REAL_SIGNALS = ("photometric", "sfm", "pseudo")
DATA_RESOLUTION = "data"  # --resolution data: the training frames' own size
INIT_RESOLUTION = "init"  # --resolution init: the --init checkpoint's (the default of `scenegen train --init`)


@dataclass
class TrainConfig:
    """Every setting of `scenegen train`; a field ``frame_offset`` is flag ``--frame-offset``.

    Defaults are the paper's (Hermann et al. 2020, after Monodepth2) unless a comment says otherwise.
    """

    data: list[str] = field(default_factory=list)      # synthetic sequence folders, or datasets (their train split)
    real: list[str] = field(default_factory=list)      # real sequence folders (from import-real)
    mix: float | None = None          # probability that a batch element comes from --real; None: plain union
    out: str = "runs/train"
    preset: str = ""                  # "", "paper", "cpu-small" (192x96), "cpu-tiny" (96x64): see PRESETS
    resolution: str = "384x224"       # WxH, or "data": the size of the (first) training sequence's frames
    hfov_deg: float = 0.0             # the model's horizontal field of view; 0: the training sequences' (median)
    epochs: int = 20
    max_steps: int = 0                # 0: no limit (epochs decide)
    batch_size: int = 20
    frame_offset: int = 0             # 0: automatic per sequence (see triplets.choose_frame_offset)
    target_flow: float = 0.03         # automatic offset: wanted median parallax as a fraction of the width
    # Which frames are references (train/triplets.py): centred (Monodepth2's: a neighbour on both sides) or all
    # (a run's end frames too, with their one neighbour on both sides); 12-frame flights at offset 4-5 give 2-4
    # references of 12 the first way, 12 the second
    references: str = "centred"
    init: str = ""                    # checkpoint whose weights start the run (fine-tuning)
    resume: bool = False              # continue --out from its last.pt, exactly
    device: str = "auto"
    precision: str = "fp32"           # fp32, bf16 (the network under bfloat16 autocast), or auto (train/precision.py)
    seed: int = 0
    lr: float = 2e-4
    # constant (the paper's), or step: lr x lr_decay from lr_decay_at of the run's steps on (Monodepth2: 1e-4, x0.1
    # for the last 5 of 20 epochs); train/schedule.py
    lr_schedule: str = "constant"
    lr_decay_at: float = 0.75
    lr_decay: float = 0.1
    beta1: float = 0.9
    beta2: float = 0.999
    # pe = a (1 - SSIM) / 2 + (1 - a) L1 with a = 0.15, as the issue and DESIGN.md state it. Monodepth2 puts
    # 0.85 on the SSIM term; on our worlds 0.85 looked better after 250 steps but trained worse over
    # 750-3,000 steps (BENCHMARKS.md, "SSIM weight" and the domain-gap sections).
    ssim_alpha: float = 0.15
    smoothness: float = 1e-3          # lambda; scale s weighs lambda / 2**s
    # Supervision from what synthetic frames know exactly (beyond the paper; real triplets never get it):
    # "none" the paper's objective; "depth" adds a scale-invariant log loss on the exact depth; "depth+pose" a
    # metric log loss, the known poses in the synthetic warps and a pose loss (train/objective.py).
    supervision: str = "none"
    # The depth loss is the variance of the log ratio (dimensionless, ~0.1-0.3 at the start), the photometric
    # term a mean intensity error (~0.1); weighted 1:1, the depth loss's gradient on the depth head starts
    # ~10x the photometric term's and ends ~2-3x (BENCHMARKS.md, "Supervision"): strong, not drowning it.
    depth_weight: float = 1.0
    # What real triplets learn from: "photometric" (the paper's objective, always on) and, with "sfm", their own
    # structure-from-motion reconstruction (`scenegen gt-real`): its sparse depth in the depth loss and, with
    # --supervision depth+pose, its GPS-scaled poses in their warps, as synthetic triplets have exact ones.
    real_supervision: list[str] = field(default_factory=lambda: ["photometric"])
    teacher: str = ""                 # --real-supervision pseudo: the checkpoint whose predictions label real frames
    pseudo_scale: str = "global"      # with sfm too: the labels brought to the SfM's scale per frame or locally
    supervision_max_depth: float = 0.0  # > 0: only depth nearer than this supervises (0: the sequences' own maximum)
    depth_loss: str = "silog"         # silog: Eigen's scale-invariant log loss; ssi: MiDaS's scale-and-shift-invariant
                                      # loss on disparity with gradient matching (train/supervision.py)
    pose_weight: float = 0.05         # the pose loss is metres + 50 x radians (train/supervision.py)
    depth_output: str = "auto"        # disparity (the paper's), log, or auto: disparity for none, log otherwise
    min_depth: float = 0.0            # 0: the output's default (disparity 0.1 m, log 1 m)
    max_depth: float = 0.0            # 0: the output's default (disparity 100 m, log 1000 m)
    pose_input: str = "auto"          # pair: (reference, matching image) per pose; triplet: all three (the paper's);
                                      # auto: pair, or with --init the checkpoint's
    num_scales: int = 4
    # The camera's attitude as two more input channels (train/attitude.py): every frame, in training and at inference,
    # needs its camera-to-world pose (synthetic: exact; real: `scenegen gt-real`'s). With --init: the checkpoint's.
    attitude_input: bool = False
    ground_prior: bool = True         # with --attitude-input: depth relative to the level ground of the attitude
    crop_min_scale: float = 0.8       # random crop keeps this fraction of each side at least (then resized back)
    flip_p: float = 0.5
    brightness: float = 0.2
    contrast: float = 0.2
    saturation: float = 0.2
    hue: float = 0.1
    val_data: list[str] = field(default_factory=list)  # held-out synthetic worlds (sequences or a dataset's val split)
    val_fraction: float = 0.1         # without val_data: last run of frames of each sequence held out for validation
    val_every: int = 0                # steps between validations; 0: at the end of every epoch
    val_max_frames: int = 32          # validation frames scored per sequence (evenly spread)
    val_smoothing: int = 3            # best.pt: where the mean of the last this-many validations peaks
    log_every: int = 10
    imagenet_weights: str = ""        # optional torchvision-layout resnet18 state dict file for the encoder


PRESETS: dict[str, dict] = {
    "paper": {"resolution": "384x224", "batch_size": 20},
    "cpu-small": {"resolution": "192x96", "batch_size": 4},
    "cpu-tiny": {"resolution": "96x64", "batch_size": 2},
}

HELP_TEXTS = {
    "data": "synthetic sequence folders (from `scenegen render`) or dataset folders (from `scenegen dataset`: "
            "their train split, and their val split for validation)",
    "real": "real sequence folders (from `scenegen import-real`)",
    "mix": "probability that each batch element is drawn from the --real sets",
    "out": "run folder (config.json, metrics.jsonl, last.pt, best.pt, curves.png)",
    "preset": f"named settings for resolution and batch size: {', '.join(PRESETS)}",
    "resolution": "training resolution WxH, both multiples of 32, 'data': the size of the training frames, or "
                  "'init': the --init checkpoint's, with its camera (the default with --init and no --preset) "
                  "(train at the target's aspect: frames of another aspect are cropped, never squashed)",
    "hfov_deg": "horizontal field of view of the model's camera in degrees (0 = the training sequences' own); every "
                "frame is resized by the focal ratio and centre-cropped to it",
    "lr_schedule": "constant (the paper's) or step: the learning rate times --lr-decay from --lr-decay-at of the "
                   "run's steps on (Monodepth2's decay for the last quarter)",
    "lr_decay_at": "--lr-schedule step: the fraction of the run's steps after which the rate is decayed",
    "lr_decay": "--lr-schedule step: the factor the rate is multiplied by",
    "max_steps": "stop after this many steps (0 = run all epochs)",
    "references": "which frames are references: centred (a matching image --frame-offset away on both sides, "
                  "Monodepth2's triplets) or all (the ends of every run too, their one neighbour on both sides)",
    "frame_offset": "frames between reference and matching images (0 = chosen per sequence from the poses)",
    "init": "checkpoint to start from (fine-tuning)",
    "resume": "continue the run in --out from its last.pt with identical results",
    "device": "auto, cpu or cuda",
    "val_data": "held-out synthetic worlds for validation and the choice of best.pt (sequence folders or a dataset "
                "folder, whose val split is taken); without it the last --val-fraction of each training sequence",
    "supervision": "none (the paper's self-supervised objective), depth (+ scale-invariant log loss on the exact "
                   "depth of synthetic frames) or depth+pose (+ metric depth loss, known poses, pose loss)",
    "depth_weight": "weight of the depth loss beside the photometric term",
    "supervision_max_depth": "metres: only ground-truth depth nearer than this supervises (0 = each sequence's own "
                             "maximum depth), e.g. to train as if the worlds had been rendered to 100 m",
    "depth_loss": "silog (Eigen's scale-invariant log loss, the default) or ssi (MiDaS's scale-and-shift-invariant "
                  "loss on disparity with multi-scale gradient matching; not with --supervision depth+pose)",
    "real_supervision": "what real triplets learn from, one or more of: photometric (the paper's objective, always "
                        "on), sfm (their own `scenegen gt-real` reconstruction: sparse depth in the depth loss, and "
                        "its GPS-scaled poses in the warps with --supervision depth+pose), pseudo (the depth --teacher "
                        "predicts where it agrees with itself under a mirror)",
    "teacher": "with --real-supervision pseudo: the checkpoint that labels the real frames (e.g. a synthetic-only "
               "model; the student of one round can teach the next)",
    "pseudo_scale": "with --real-supervision sfm pseudo: global (the labels brought to the SfM's scale by one median "
                    "ratio a frame) or local (by a smooth field of the SfM points' ratios, labels kept only within "
                    "reach of SfM points: the depth from the SfM, the shape between its points from the teacher)",
    "pose_weight": "weight of the pose loss (metres + 50 x radians) with --supervision depth+pose",
    "depth_output": "how the network's sigmoid becomes depth: disparity (the paper's), log, or auto "
                    "(disparity with --supervision none, log otherwise; with --init the checkpoint's)",
    "min_depth": "smallest depth the network can output, metres (0 = the output's default: 0.1 disparity, 1 log)",
    "max_depth": "largest depth the network can output, metres (0 = the output's default: 100 disparity, 1000 log)",
    "pose_input": "pair (reference + one matching image per pose), triplet (all three frames, the paper's) or auto "
                  "(pair; with --init the checkpoint's)",
    "attitude_input": "give the network the camera's pitch and roll: the sine of each pixel ray's elevation above the "
                      "horizon and its cosine to the optical axis as two more input channels (every frame needs its pose, at inference too: synthetic "
                      "sequences have them, real ones from `scenegen gt-real`; with --init the checkpoint's choice)",
    "ground_prior": "with --attitude-input: the network's depth is relative to that of a level ground seen with the "
                    "camera's attitude (it predicts the departure from a flat world, not the ramp); "
                    "--no-ground-prior: the attitude maps are only an input",
    "val_smoothing": "best.pt is kept where the mean of the last this-many validation figures is best",
    "precision": "fp32, bf16 (network under bfloat16 autocast; warp and losses stay fp32; 1.1-1.6x faster on "
                 "CPUs with AVX512-BF16, ~10x slower on CPUs without it) or auto (bf16 where the hardware has it)",
}


def parse_resolution(text: str) -> tuple[int, int]:
    """'384x224' -> (384, 224); both sides positive multiples of 32, else UserError."""
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise UserError(f"resolution {text!r} is not WIDTHxHEIGHT; write it like 384x224") from None
    if w <= 0 or h <= 0 or w % RESOLUTION_MULTIPLE or h % RESOLUTION_MULTIPLE:
        raise UserError(f"resolution {text} is not divisible by {RESOLUTION_MULTIPLE} on both sides; "
                        f"use e.g. 384x224, 192x96 or 96x64")
    if w < 2 * RESOLUTION_MULTIPLE or h < 2 * RESOLUTION_MULTIPLE:
        raise UserError(f"resolution {text} is too small: the network needs at least 64x64 (e.g. 96x64)")
    return w, h


def apply_preset(cfg: TrainConfig, explicit: set[str]) -> TrainConfig:
    """Fill the preset's values into the fields that were not set explicitly (by TOML or flag)."""
    if not cfg.preset:
        return cfg
    if cfg.preset not in PRESETS:
        raise UserError(f"unknown preset {cfg.preset!r}; choose one of {', '.join(PRESETS)}")
    values = {k: v for k, v in PRESETS[cfg.preset].items() if k not in explicit}
    return dataclasses.replace(cfg, **values)


def validate(cfg: TrainConfig) -> TrainConfig:
    """Check values a person could get wrong; returns cfg unchanged."""
    import math

    if cfg.resolution == INIT_RESOLUTION and not cfg.init:
        raise UserError("--resolution init takes the size of the --init checkpoint; give --init CK or --resolution WxH")
    if cfg.resolution not in (DATA_RESOLUTION, INIT_RESOLUTION):
        parse_resolution(cfg.resolution)
    # Numbers the optimiser, the losses and the augmentation take as they are: NaN, infinity or a value out of
    # range would fail late (a traceback from Adam, a NaN loss, a crash in a worker) instead of here.
    for flag, value, ok, rule in (
            ("--lr", cfg.lr, cfg.lr > 0, "a positive learning rate such as 2e-4"),
            ("--lr-decay-at", cfg.lr_decay_at, 0 <= cfg.lr_decay_at <= 1, "a fraction of the run between 0 and 1"),
            ("--lr-decay", cfg.lr_decay, 0 < cfg.lr_decay <= 1, "a factor above 0 and at most 1"),
            ("--beta1", cfg.beta1, 0 <= cfg.beta1 < 1, "at least 0 and below 1"),
            ("--beta2", cfg.beta2, 0 <= cfg.beta2 < 1, "at least 0 and below 1"),
            ("--ssim-alpha", cfg.ssim_alpha, 0 <= cfg.ssim_alpha <= 1, "between 0 and 1"),
            ("--smoothness", cfg.smoothness, cfg.smoothness >= 0, "0 or more"),
            ("--target-flow", cfg.target_flow, cfg.target_flow > 0, "a positive fraction of the width"),
            ("--crop-min-scale", cfg.crop_min_scale, 0 < cfg.crop_min_scale <= 1, "above 0 and at most 1"),
            ("--flip-p", cfg.flip_p, 0 <= cfg.flip_p <= 1, "a probability between 0 and 1"),
            ("--brightness", cfg.brightness, 0 <= cfg.brightness < 1, "at least 0 and below 1"),
            ("--contrast", cfg.contrast, 0 <= cfg.contrast < 1, "at least 0 and below 1"),
            ("--saturation", cfg.saturation, 0 <= cfg.saturation < 1, "at least 0 and below 1"),
            ("--hue", cfg.hue, 0 <= cfg.hue <= 0.5, "between 0 and 0.5"),
            ("--hfov-deg", cfg.hfov_deg, 0 <= cfg.hfov_deg < 170, "0 (from the data) or an angle below 170"),
            ("--val-fraction", cfg.val_fraction, 0 <= cfg.val_fraction < 1, "at least 0 and below 1"),
            ("--min-depth", cfg.min_depth, cfg.min_depth >= 0, "0 or more metres"),
            ("--max-depth", cfg.max_depth, cfg.max_depth >= 0, "0 or more metres"),
            ("--supervision-max-depth", cfg.supervision_max_depth, cfg.supervision_max_depth >= 0, "0 or more metres"),
            ("--num-scales", cfg.num_scales, 1 <= cfg.num_scales <= 4, "1, 2, 3 or 4"),
            ("--log-every", cfg.log_every, cfg.log_every >= 1, "at least 1"),
            ("--val-every", cfg.val_every, cfg.val_every >= 0, "0 or more"),
            ("--val-max-frames", cfg.val_max_frames, cfg.val_max_frames >= 1, "at least 1")):
        if not (math.isfinite(value) and ok):
            raise UserError(f"{flag} {value} is out of range: it must be {rule}")
    if not cfg.data and not cfg.real:
        raise UserError("no training data: give --data with synthetic sequence folders and/or --real")
    if cfg.mix is not None and not 0.0 <= cfg.mix <= 1.0:
        raise UserError(f"--mix {cfg.mix} must lie between 0 and 1")
    if cfg.mix is not None and cfg.mix > 0 and not cfg.real:
        raise UserError("--mix needs real sequences: give them with --real")
    if cfg.mix is not None and cfg.mix < 1 and not cfg.data:
        raise UserError("--mix below 1 needs synthetic sequences: give them with --data")
    if cfg.batch_size < 1 or cfg.epochs < 1 or cfg.max_steps < 0 or cfg.frame_offset < 0:
        raise UserError("--batch-size and --epochs must be at least 1, --max-steps and --frame-offset at least 0")
    if cfg.device not in ("auto", "cpu", "cuda"):
        raise UserError(f"--device {cfg.device} is not one of auto, cpu, cuda")
    if cfg.lr_schedule not in LR_SCHEDULES:
        raise UserError(f"--lr-schedule {cfg.lr_schedule} is not one of {', '.join(LR_SCHEDULES)}")
    if cfg.precision not in PRECISIONS:
        raise UserError(f"--precision {cfg.precision} is not one of {', '.join(PRECISIONS)}")
    if cfg.supervision not in SUPERVISION_MODES:
        raise UserError(f"--supervision {cfg.supervision} is not one of {', '.join(SUPERVISION_MODES)}")
    if cfg.depth_output not in ("auto",) + DEPTH_OUTPUTS:
        raise UserError(f"--depth-output {cfg.depth_output} is not one of auto, {', '.join(DEPTH_OUTPUTS)}")
    if cfg.pose_input not in ("auto",) + POSE_INPUTS:
        raise UserError(f"--pose-input {cfg.pose_input} is not one of auto, {', '.join(POSE_INPUTS)}")
    if cfg.references not in REFERENCES:
        raise UserError(f"--references {cfg.references} is not one of {', '.join(REFERENCES)}")
    if cfg.depth_loss not in DEPTH_LOSSES:
        raise UserError(f"--depth-loss {cfg.depth_loss} is not one of {', '.join(DEPTH_LOSSES)}")
    if cfg.depth_loss == "ssi" and cfg.supervision == "depth+pose":
        raise UserError("--depth-loss ssi is blind to scale and shift, but --supervision depth+pose learns metric depth; "
                        "use --depth-loss silog with it")
    unknown = sorted(set(cfg.real_supervision) - set(REAL_SIGNALS))
    if unknown or not cfg.real_supervision:
        raise UserError(f"--real-supervision {' '.join(unknown or ['(none)'])} is not one of {', '.join(REAL_SIGNALS)}")
    for signal in ("sfm", "pseudo"):
        if signal in cfg.real_supervision and not cfg.real:
            raise UserError(f"--real-supervision {signal} supervises real frames; give them with --real")
    if "pseudo" in cfg.real_supervision and cfg.supervision == "depth+pose" and "sfm" not in cfg.real_supervision:
        raise UserError("--real-supervision pseudo labels depth at the teacher's scale, not in metres; with --supervision "
                        "depth+pose add sfm (the labels are brought to the SfM's scale) or use --supervision depth")
    if cfg.pseudo_scale not in PSEUDO_SCALES:
        raise UserError(f"--pseudo-scale {cfg.pseudo_scale} is not one of {', '.join(PSEUDO_SCALES)}")
    if cfg.pseudo_scale == "local" and not {"sfm", "pseudo"} <= set(cfg.real_supervision):
        raise UserError("--pseudo-scale local brings a teacher's labels to the real frames' SfM depth; it needs "
                        "--real-supervision sfm pseudo")
    if ("pseudo" in cfg.real_supervision) != bool(cfg.teacher):
        raise UserError("--real-supervision pseudo and --teacher CKPT go together: the teacher labels the real frames")
    if cfg.supervision != "none" and not cfg.data and not {"sfm", "pseudo"} & set(cfg.real_supervision):
        raise UserError(f"--supervision {cfg.supervision} learns from synthetic frames; give them with --data")
    if not (cfg.depth_weight >= 0 and cfg.pose_weight >= 0):
        raise UserError("--depth-weight and --pose-weight must be 0 or more")
    if cfg.val_smoothing < 1:
        raise UserError("--val-smoothing must be at least 1")
    low, high = depth_range(cfg)
    if not 0 < low < high:
        raise UserError(f"--min-depth {low} must be positive and below --max-depth {high}")
    return cfg


DEFAULT_DEPTH_RANGE = {"disparity": (0.1, 100.0), "log": (1.0, 1000.0)}


def depth_output(cfg: TrainConfig) -> str:
    """The output mapping the run uses: the paper's disparity without supervision, log depth with it."""
    if cfg.depth_output != "auto":
        return cfg.depth_output
    return "disparity" if cfg.supervision == "none" else "log"


def depth_range(cfg: TrainConfig) -> tuple[float, float]:
    """(min, max) depth of the network's output in metres: the flags, or the output's defaults where they are 0."""
    low, high = DEFAULT_DEPTH_RANGE[depth_output(cfg)]
    return (cfg.min_depth or low), (cfg.max_depth or high)


def translation_scale(cfg: TrainConfig) -> float:
    """The pose head's translation scale: metres where known poses teach metric motion, else the paper's."""
    return 100.0 if cfg.supervision == "depth+pose" else 1.0
