"""`scenegen adapt --checkpoint CK --stream DIR --out DIR`: self-improvement on a stream of frames in capture order
(train/adapt.py)."""

from __future__ import annotations

from scenegen.config import add_dataclass_arguments, resolve_config
from train.adapt import HELP_TEXTS, AdaptConfig

HELP = "update a model on a stream of frames as they arrive, scoring the frames ahead before and after"


def add_arguments(parser) -> None:
    add_dataclass_arguments(parser, AdaptConfig, help_texts=HELP_TEXTS,
                            choices={"device": ["auto", "cpu", "cuda"], "supervision": ["none", "depth"]})


def run(args) -> int:
    from train.adapt import run_adapt

    doc = run_adapt(resolve_config(AdaptConfig, args))
    print(f"{len(doc['updates'])} updates; adapt.json in {args.out}")
    return 0
