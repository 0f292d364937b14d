"""Figures over training seeds and test worlds: one aggregate per seed combined into mean, spread and the values
behind them, and a group of test worlds (a dataset's test split) combined world by world."""

from __future__ import annotations

import numpy as np

from scenegen.depth_metrics import METRIC_KEYS


def sample_std(values) -> float | None:
    """Sample standard deviation (n - 1): the spread a reader compares differences with; None for one value."""
    return float(np.std(values, ddof=1)) if len(values) > 1 else None


def beyond_spread(gain: float, spreads: list[float | None]) -> tuple[float | None, bool | None]:
    """(noise, verdict): a gain between two models counts where it exceeds the larger of their spreads over seeds;
    one seed has no spread to judge by (None, None)."""
    noise = None if None in spreads else max(spreads)
    return noise, None if noise is None else bool(gain > noise)


def combine_seeds(per_seed: list[dict | None], keys: tuple[str, ...] = METRIC_KEYS) -> dict:
    """Aggregates of one (model, test) pair, one per seed (eval.metrics.aggregate documents; None: not scored)
    -> {key: mean over seeds, "std_seeds": {key: sample std}, "per_seed": {key: [values]}, "n_seeds",
    "n_images" and "n_pixels" summed over seeds}."""
    rows = [a for a in per_seed if a is not None and a.get("n_images")]
    out: dict = {"n_seeds": len(rows), "n_images": int(sum(a["n_images"] for a in rows)),
                 "n_pixels": int(sum(a["n_pixels"] for a in rows)), "std_seeds": {}, "per_seed": {}}
    for key in keys:
        values = [float(a[key]) for a in rows if a.get(key) is not None]
        out[key] = float(np.mean(values)) if values else None
        out["std_seeds"][key] = sample_std(values)
        out["per_seed"][key] = values
    return out


def combine_worlds(per_world: dict[str, list[dict | None]], keys: tuple[str, ...] = METRIC_KEYS) -> dict:
    """A group of test worlds, each with one aggregate per seed (same seed order for all): per seed the mean over
    worlds, then mean and sample std over seeds ("std_seeds"); and the std over worlds of each world's mean
    over seeds ("std_worlds"), with each world's mean in "per_world"."""
    worlds = list(per_world)
    n_seeds = max((len(v) for v in per_world.values()), default=0)
    out: dict = {"worlds": worlds, "n_worlds": len(worlds), "std_seeds": {}, "std_worlds": {}, "per_world": {},
                 "per_seed": {}, "n_images": 0, "n_pixels": 0}
    for aggs in per_world.values():
        for a in aggs:
            if a is not None:
                out["n_images"] += int(a.get("n_images", 0))
                out["n_pixels"] += int(a.get("n_pixels", 0))
    for key in keys:
        table = np.full((len(worlds), n_seeds), np.nan)
        for w, name in enumerate(worlds):
            for s, a in enumerate(per_world[name]):
                if a is not None and a.get(key) is not None:
                    table[w, s] = a[key]
        seed_means = [float(np.nanmean(table[:, s])) for s in range(n_seeds) if np.isfinite(table[:, s]).any()]
        world_means = {name: float(np.nanmean(table[w])) for w, name in enumerate(worlds) if np.isfinite(table[w]).any()}
        out[key] = float(np.mean(seed_means)) if seed_means else None
        out["std_seeds"][key] = sample_std(seed_means)
        out["std_worlds"][key] = sample_std(list(world_means.values()))
        out["per_seed"][key] = seed_means
        out["per_world"][key] = world_means
    return out
