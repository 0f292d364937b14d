"""`scenegen train`: flags/TOML -> TrainConfig -> the training loop."""

from __future__ import annotations

import dataclasses

from scenegen.config import add_dataclass_arguments, load_toml, resolve_config
from train.config import HELP_TEXTS, INIT_RESOLUTION, TrainConfig, apply_preset
from train.precision import PRECISIONS
from train.pseudo_labels import PSEUDO_SCALES
from train.triplets import REFERENCES

HELP = "train the self-supervised depth network"


def add_arguments(parser) -> None:
    add_dataclass_arguments(parser, TrainConfig, help_texts=HELP_TEXTS,
                            choices={"device": ["auto", "cpu", "cuda"], "precision": list(PRECISIONS),
                                     "references": list(REFERENCES), "pseudo_scale": list(PSEUDO_SCALES)})


def config_from_args(args) -> TrainConfig:
    """Defaults <- preset <- TOML <- flags."""
    cfg = resolve_config(TrainConfig, args)
    explicit = {k.replace("-", "_") for k in (load_toml(args.config) if args.config else {})}
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    explicit |= {k for k, v in vars(args).items() if k in names and v is not None}
    if cfg.init and not cfg.preset and "resolution" not in explicit:
        # fine-tuning goes on at the size and camera the checkpoint was trained for, not at the default 384x224
        cfg = dataclasses.replace(cfg, resolution=INIT_RESOLUTION)
    return apply_preset(cfg, explicit)


def run(args) -> int:
    from train.trainer import train

    train(config_from_args(args))
    return 0
