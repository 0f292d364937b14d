"""Checkpoint files: plain dicts of tensors and JSON-able metadata, saved atomically, loaded with weights_only=True."""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import torch

from scenegen.atomic import atomic_write_bytes
from scenegen.errors import UserError
from train.networks import ARCHITECTURE, DepthPoseModel

CHECKPOINT_FORMAT = "scenegen-depth-checkpoint-v1"


def save_checkpoint(path: str | Path, model: DepthPoseModel, resolution: tuple[int, int], config: dict,
                    **extra) -> None:
    """Write model weights + metadata (+ extra entries such as optimizer state, step, RNG states)."""
    record = {
        "format": CHECKPOINT_FORMAT,
        "architecture": ARCHITECTURE,
        "resolution": [int(resolution[0]), int(resolution[1])],
        "min_depth": float(model.min_depth),
        "max_depth": float(model.max_depth),
        "num_scales": int(model.depth_decoder.num_scales),
        "depth_output": model.depth_output,
        "pose_input": model.pose_input,
        "translation_scale": float(model.pose_head.translation_scale),
        "attitude_input": bool(model.attitude_input),
        "ground_prior": bool(model.ground_prior),
        "config": config,
        "model": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        **extra,
    }
    buffer = io.BytesIO()
    torch.save(record, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def load_checkpoint(path: str | Path, map_location="cpu") -> dict:
    """Read a checkpoint of this project's architecture; anything else is a UserError (one sentence)."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"checkpoint {path} does not exist")
    try:
        with warnings.catch_warnings():  # torch warns about the pickle protocol of files it then refuses anyway
            warnings.simplefilter("ignore")
            record = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:
        raise UserError(f"checkpoint {path} cannot be read ({exc.__class__.__name__}); it is corrupt or not a "
                        f"torch file: use a last.pt or best.pt written by `scenegen train`") from exc
    if not isinstance(record, dict) or record.get("format") != CHECKPOINT_FORMAT or "model" not in record:
        raise UserError(f"checkpoint {path} was not written by `scenegen train`; use a last.pt or best.pt of a run")
    if record.get("architecture") != ARCHITECTURE:
        raise UserError(f"checkpoint {path} is of architecture {record.get('architecture')!r}, not {ARCHITECTURE!r}; "
                        f"retrain it with this version of `scenegen train`")
    return record


def model_from_checkpoint(record: dict, path: str | Path = "checkpoint") -> DepthPoseModel:
    """Build the network described by a loaded checkpoint and load its weights (mismatch -> UserError)."""
    model = DepthPoseModel(num_scales=int(record.get("num_scales", 4)), min_depth=float(record["min_depth"]),
                           max_depth=float(record["max_depth"]), **network_options(record))
    load_weights(model, record, path)
    return model


def network_options(record: dict) -> dict:
    """The DepthPoseModel options a checkpoint was trained with (older checkpoints: the paper's)."""
    return {"depth_output": record.get("depth_output", "disparity"), "pose_input": record.get("pose_input", "pair"),
            "translation_scale": float(record.get("translation_scale", 1.0)),
            "attitude_input": bool(record.get("attitude_input", False)),
            "ground_prior": bool(record.get("ground_prior", False))}


def load_weights(model: DepthPoseModel, record: dict, path: str | Path = "checkpoint") -> None:
    try:
        model.load_state_dict(record["model"], strict=True)
    except RuntimeError as exc:
        first = str(exc).splitlines()[0]
        raise UserError(f"checkpoint {path} does not fit the network ({first}); it is of another architecture") from exc
