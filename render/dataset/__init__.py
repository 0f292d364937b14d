"""Rendering a dataset: every sequence of a plan as one task in its own process, on a local pool or on Ray."""

from render.dataset.build import TasksFailed, build_dataset

__all__ = ["TasksFailed", "build_dataset"]
