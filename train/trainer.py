"""The training loop: data, model, Adam, validation (train/validation.py), checkpoints (last.pt, best.pt), exact
resume, NaN stop."""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np
import torch

from render.sequence import Sequence, read_sequence
from scenegen.atomic import atomic_write_json
from scenegen.config import to_json
from scenegen.errors import UserError
from train.augment import AugmentSettings
from train.checkpoint import load_checkpoint, load_weights, network_options, save_checkpoint
from train.config import (DATA_RESOLUTION, INIT_RESOLUTION, TrainConfig, depth_output, depth_range, parse_resolution,
                          translation_scale, validate)
from train.datasets import TripletData, choose_model_camera, open_source, read_training_sequence
from train.distributed import Processes, start_processes
from train.inference import checkpoint_camera
from train.model_camera import ModelCamera
from train.networks import ARCHITECTURE, DepthPoseModel
from train.objective import ObjectiveSettings, training_loss
from train.precision import resolve_precision
from train.resnet import load_imagenet_weights
from train.runlog import MetricsLog, plot_curves, progress_line
from train.schedule import learning_rate, set_learning_rate
from train.validation import Validator

LOGGED_LOSSES = ("loss", "photometric", "smoothness", "depth", "pose")
# Settings that may change between a run and its --resume (they do not change the numbers).
RESUME_MAY_CHANGE = {"resume", "epochs", "max_steps", "device", "log_every", "val_every"}


def pick_device(name: str) -> torch.device:
    if name == "cuda" and not torch.cuda.is_available():
        raise UserError("--device cuda was asked for but no CUDA GPU is available; use --device cpu or auto")
    return torch.device("cuda" if name == "auto" and torch.cuda.is_available() else ("cpu" if name == "auto" else name))


def data_folders(cfg: TrainConfig) -> tuple[list[str], list[str]]:
    """(synthetic training folders, validation folders): a dataset folder (`scenegen dataset`) among --data gives
    its train split, and its val split becomes the validation worlds unless --val-data names others; a dataset
    among --val-data gives its val split."""
    from scenegen.dataset.manifest import is_dataset, sequence_folders

    train_folders, val_folders, dataset_vals = [], [], []
    for folder in cfg.data:
        if is_dataset(folder):
            train_folders += [str(p) for p in sequence_folders(folder, "train")]
            dataset_vals += [str(p) for p in optional_split(folder, "val")]
        else:
            train_folders.append(folder)
    for folder in cfg.val_data:
        val_folders += [str(p) for p in sequence_folders(folder, "val")] if is_dataset(folder) else [folder]
    return train_folders, (val_folders or dataset_vals)


def optional_split(dataset: str, split: str) -> list:
    """The complete folders of a dataset's split, or none when the split is empty."""
    from scenegen.dataset.manifest import read_manifest, sequence_folders

    has = any(e.get("split") == split and e.get("complete") for e in read_manifest(dataset)["sequences"])
    return sequence_folders(dataset, split) if has else []


def build_data(cfg: TrainConfig) -> tuple[TripletData, list[Sequence], ModelCamera]:
    """The training triplets, the validation worlds (empty: validate on held-out runs of the training data) and
    the camera the model is trained for (every frame is brought to it, never squashed)."""
    width, height = parse_resolution(cfg.resolution)
    train_folders, val_folders = data_folders(cfg)
    val_sequences = [read_sequence(f) for f in val_folders]
    for seq in val_sequences:
        if not seq.has_depth():
            raise UserError(f"--val-data {seq.folder} has no depth; validation worlds must be synthetic sequences")
    val_fraction = 0.0 if val_sequences else cfg.val_fraction
    synthetic_seqs = [read_training_sequence(f) for f in train_folders]
    real_seqs = [read_training_sequence(f) for f in cfg.real]
    init = load_checkpoint(cfg.init) if cfg.init else None     # its camera (where it records one) and inputs
    camera = choose_model_camera(synthetic_seqs or real_seqs, width, height, cfg.hfov_deg,
                                 checkpoint_camera(init) if init else None)
    attitude = network_options(init)["attitude_input"] if init else cfg.attitude_input   # the map is an input
    sfm = "sfm" in cfg.real_supervision
    if sfm and cfg.supervision == "depth+pose":
        for q in real_seqs:
            if not q.depth_is_metric():
                raise UserError(f"--real-supervision sfm with --supervision depth+pose needs metric poses, but the "
                                f"reconstruction of {q.folder} has no GPS scale; use --supervision depth")
    labeller = None
    if "pseudo" in cfg.real_supervision:
        from train.pseudo_labels import PseudoLabeller

        labeller = PseudoLabeller(cfg.teacher, scale=cfg.pseudo_scale)
    open_ = lambda seq, real: open_source(seq, camera, cfg.frame_offset, cfg.target_flow, val_fraction, real,  # noqa: E731
                                          supervised=sfm if real else cfg.supervision != "none",
                                          depth_cap=cfg.supervision_max_depth, labeller=labeller if real else None,
                                          attitude=attitude, references=cfg.references)
    synthetic = [open_(q, False) for q in synthetic_seqs]
    real = [open_(q, True) for q in real_seqs]
    augment = AugmentSettings(cfg.crop_min_scale, cfg.flip_p, cfg.brightness, cfg.contrast, cfg.saturation, cfg.hue)
    data = TripletData(synthetic, real, cfg.mix, cfg.seed, augment,
                       supervised=cfg.supervision != "none" or sfm or labeller is not None, attitude=attitude)
    return data, val_sequences, camera


def build_model(cfg: TrainConfig) -> DepthPoseModel:
    """A freshly initialised network (seeded by cfg.seed) with the output, range and pose head cfg asks for."""
    torch.manual_seed(cfg.seed)
    low, high = depth_range(cfg)
    pose_input = "pair" if cfg.pose_input == "auto" else cfg.pose_input
    return DepthPoseModel(cfg.num_scales, low, high, depth_output=depth_output(cfg), pose_input=pose_input,
                          translation_scale=translation_scale(cfg), attitude_input=cfg.attitude_input,
                          ground_prior=cfg.attitude_input and cfg.ground_prior)


def initial_model(cfg: TrainConfig, resume_record: dict | None) -> DepthPoseModel:
    """The network a run starts from: fresh, or with --init exactly the given checkpoint's weights and network
    options (its depth output, range and pose head; a different --depth-output or --pose-input is refused).
    A resumed run's weights are loaded later, from last.pt."""
    if not cfg.init or resume_record is not None:
        model = build_model(cfg)
        if cfg.imagenet_weights and resume_record is None:
            load_imagenet_weights(model.encoder, cfg.imagenet_weights)
        return model
    record = load_checkpoint(cfg.init)
    options = network_options(record)
    for key, flag in (("depth_output", cfg.depth_output), ("pose_input", cfg.pose_input)):
        if flag != "auto" and flag != options[key]:
            raise UserError(f"--init {cfg.init} was trained with --{key.replace('_', '-')} {options[key]}, not {flag}; "
                            f"leave the flag out to keep the checkpoint's")
    if cfg.attitude_input and not options["attitude_input"]:
        raise UserError(f"--init {cfg.init} was trained without --attitude-input; a network cannot gain an input "
                        f"channel in fine-tuning: train from scratch or leave --attitude-input out")
    torch.manual_seed(cfg.seed)
    model = DepthPoseModel(cfg.num_scales, record["min_depth"], record["max_depth"], **options)
    load_weights(model, record, cfg.init)
    return model


def _check_resume_config(saved: dict, cfg: TrainConfig, path: Path) -> None:
    now = to_json(cfg)
    differing = sorted(k for k in now if k not in RESUME_MAY_CHANGE and saved.get(k) != now[k])
    if differing:
        raise UserError(f"--resume of {path} with settings that differ from the run's ({', '.join(differing)}); "
                        f"give the same settings or a new --out")


def resolve_resolution(cfg: TrainConfig) -> TrainConfig:
    """cfg with --resolution data replaced by the size of the first training sequence's frames, and --resolution
    init by the --init checkpoint's training size (whose camera build_data then takes)."""
    if cfg.resolution == INIT_RESOLUTION:
        width, height = load_checkpoint(cfg.init)["resolution"]
        return dataclasses.replace(cfg, resolution=f"{width}x{height}")
    if cfg.resolution != DATA_RESOLUTION:
        return cfg
    train_folders, _ = data_folders(cfg)
    first = (train_folders or cfg.real)[0]
    intr = read_sequence(first).intrinsics
    size = f"{intr.width}x{intr.height}"
    try:
        parse_resolution(size)
    except UserError:
        raise UserError(f"--resolution data: the frames of {first} are {size}, which the network cannot take (both "
                        f"sides multiples of 32, at least 64); give --resolution WxH") from None
    return dataclasses.replace(cfg, resolution=size)


def train(cfg: TrainConfig, log=print) -> Path:
    """Run (or resume) training as cfg says; returns the run folder. Under torchrun, one of several processes."""
    validate(cfg)
    cfg = resolve_resolution(cfg)
    procs, device_name = start_processes(cfg.device)
    try:
        return _train(cfg, procs, pick_device(device_name), log if procs.is_main else (lambda *_: None))
    finally:
        procs.close()


def _train(cfg: TrainConfig, procs: Processes, device: torch.device, log) -> Path:
    out = Path(cfg.out)
    width, height = parse_resolution(cfg.resolution)
    if procs.active and cfg.batch_size < procs.world_size:
        raise UserError(f"--batch-size {cfg.batch_size} is the global batch and must be at least the number of "
                        f"processes ({procs.world_size})")
    last_path, best_path = out / "last.pt", out / "best.pt"
    metrics = MetricsLog(out / "metrics.jsonl")
    resume_record = None
    if cfg.resume:
        if not last_path.is_file():
            raise UserError(f"--resume: {last_path} does not exist; start the run without --resume")
        resume_record = load_checkpoint(last_path)
        _check_resume_config(resume_record["config"], cfg, last_path)
    elif last_path.is_file():
        raise UserError(f"{out} already holds a run (last.pt); add --resume to continue it or choose another --out")
    procs.barrier()  # every process has checked the folder before rank 0 writes into it

    data, val_sequences, camera = build_data(cfg)
    precision = resolve_precision(cfg.precision, device, log)
    settings = ObjectiveSettings(cfg.ssim_alpha, cfg.smoothness, bf16=precision == "bf16",
                                 supervision=cfg.supervision, depth_weight=cfg.depth_weight, pose_weight=cfg.pose_weight,
                                 depth_loss=cfg.depth_loss)
    validator = Validator(data, val_sequences, cfg, settings, camera)

    model = initial_model(cfg, resume_record)
    model.to(device).train()
    # fused: one kernel for every parameter (17 ms a step on 2 CPU cores against 61 ms for the loop over them)
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.lr, betas=(cfg.beta1, cfg.beta2), fused=True)
    stepper = model  # what the training step calls: the model itself, or DDP around it

    step, epoch, position, best, best_step = 0, 0, 0, None, None
    saved_step = None  # the step last.pt holds
    if resume_record is not None:
        load_weights(model, resume_record, last_path)
        optimizer.load_state_dict(resume_record["optimizer"])
        step, epoch, position = resume_record["step"], resume_record["epoch"], resume_record["position"]
        best, best_step = resume_record.get("best"), resume_record.get("best_step")
        validator.history = list(resume_record.get("val_history", []))
        saved_step = step
        torch.set_rng_state(resume_record["rng_torch"])
        metrics.truncate_after(step)
        log(f"resuming {out} at step {step} (epoch {epoch + 1}, best {validator.metric} {best})")
    if procs.active:
        stepper = torch.nn.parallel.DistributedDataParallel(model, device_ids=[device.index] if device.type == "cuda" else None)
    config_json = to_json(cfg)
    if procs.is_main:
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(out / "config.json", config_json)

    items_per_epoch = len(data.epoch_items(0))
    steps_per_epoch = math.ceil(items_per_epoch / cfg.batch_size)
    total_steps = min(cfg.max_steps or 10 ** 12, cfg.epochs * steps_per_epoch)
    if step == 0 and procs.is_main:
        metrics.truncate_after(-1)   # a run that died before its first checkpoint left a log: start it afresh
        metrics.append({"kind": "start", "step": 0, "architecture": ARCHITECTURE, "validation": validator.metric,
                        "validation_higher_is_better": validator.higher_is_better,
                        "supervision": cfg.supervision, "depth_output": model.depth_output,
                        "depth_range": [model.min_depth, model.max_depth],
                        "validation_worlds": [str(q.folder) for q in val_sequences],
                        "frame_offsets": {str(s.sequence.folder): s.offset for s in data.sources},
                        "camera": camera.to_json(),
                        "train_triplets": items_per_epoch, "steps_per_epoch": steps_per_epoch,
                        "device": str(device), "precision": precision, "processes": procs.world_size})
    log(f"training on {items_per_epoch} triplets per epoch ({steps_per_epoch} steps of {cfg.batch_size}), "
        f"{width}x{height} ({camera.hfov_deg:.1f} x {camera.vfov_deg:.1f} deg), {device} {precision}" + (f" x {procs.world_size} processes" if procs.active else "") +
        f"; validation figure: {validator.metric}")

    def save_last():
        save_checkpoint(last_path, model, (width, height), config_json, camera=camera.to_json(),
                        optimizer=optimizer.state_dict(),
                        step=step, epoch=epoch, position=position, best=best, best_step=best_step,
                        val_history=validator.history, rng_torch=torch.get_rng_state())

    def validate_and_save(recent_loss: float, final: bool = False):
        nonlocal saved_step
        if procs.is_main:
            validate_and_save_main(recent_loss, final or step >= total_steps)
        procs.barrier()
        saved_step = step

    def validate_and_save_main(recent_loss: float, final: bool):
        nonlocal best, best_step
        scores = validator(model, device, recent_loss)
        value = scores["value"]
        smoothed = validator.smoothed(value)
        # A figure counts once the window is full; a run too short for one keeps its final weights.
        counts = validator.window_full() or (final and best is None)
        improved = counts and math.isfinite(smoothed) and validator.better(smoothed, best)
        if improved:
            best, best_step = smoothed, step
            save_checkpoint(best_path, model, (width, height), config_json, camera=camera.to_json(), step=step,
                            validation={"metric": validator.metric, "value": value, "smoothed": smoothed})
        metrics.append({"kind": "val", "step": step, "epoch": epoch, "metric": validator.metric, "value": value,
                        "smoothed": smoothed, "best": best, **{k: v for k, v in scores.items() if k != "value"}})
        save_last()
        plot_curves(metrics.records(), out / "curves.png")
        log(f"validation at step {step}: {validator.metric} {value:.4f} (mean of last {validator.cfg.val_smoothing}: "
            f"{smoothed:.4f})" + ("  (best so far)" if improved else ""))

    start_time, start_step, epoch_losses = time.perf_counter(), step, []
    while epoch < cfg.epochs and step < total_steps:
        items = data.epoch_items(epoch)
        while position < len(items) and step < total_steps:
            positions = range(position, min(position + cfg.batch_size, len(items)))
            t0 = time.perf_counter()
            batch = data.batch(epoch, procs.share(positions), items)
            losses = training_loss(stepper, batch, settings, device)
            loss = losses["loss"]
            reported = procs.mean(torch.stack([losses[k].detach() for k in LOGGED_LOSSES]))
            if not torch.isfinite(reported[0]):
                kept = f"the last good checkpoint {last_path} is kept" if last_path.is_file() else "no checkpoint was written yet"
                raise UserError(f"the loss became {float(reported[0])} at step {step + 1} (epoch {epoch + 1}); training stopped and "
                                f"{kept}: lower --lr or check the data")
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            set_learning_rate(optimizer, learning_rate(cfg.lr, cfg.lr_schedule, step, total_steps,
                                                       cfg.lr_decay_at, cfg.lr_decay))
            optimizer.step()
            step, position = step + 1, positions.stop
            dt = time.perf_counter() - t0
            record = {"kind": "train", "step": step, "epoch": epoch, "lr": optimizer.param_groups[0]["lr"],
                      **{k: float(v) for k, v in zip(LOGGED_LOSSES, reported)}, "triplets_per_s": len(positions) / dt}
            if procs.is_main:
                metrics.append(record)
            epoch_losses.append(record["loss"])
            if step % cfg.log_every == 0 or step == total_steps:
                elapsed = time.perf_counter() - start_time
                rate = (step - start_step) / elapsed
                log(progress_line(epoch + 1, cfg.epochs, step, total_steps, record["loss"],
                                  rate * cfg.batch_size, (total_steps - step) / max(rate, 1e-9)))
            if cfg.val_every and step % cfg.val_every == 0:
                validate_and_save(float(np.mean(epoch_losses[-steps_per_epoch:])))
        if position >= len(items):
            epoch, position = epoch + 1, 0
            if not cfg.val_every:
                validate_and_save(float(np.mean(epoch_losses[-steps_per_epoch:])))
    if saved_step != step:
        validate_and_save(float(np.mean(epoch_losses[-steps_per_epoch:])) if epoch_losses else float("nan"), final=True)
    if not procs.replicas_agree(model):
        raise UserError(f"the {procs.world_size} processes ended with different weights; the run in {out} is not trustworthy")
    if procs.is_main:
        metrics.append({"kind": "done", "step": step, "best": best, "best_step": best_step})
    log(f"done: {step} steps; best {validator.metric} {best} at step {best_step}; run folder {out}")
    return out
