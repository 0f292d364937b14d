"""The report's error by distance: the camera study's models on each real target, band by band of ground-truth
distance (eval/distance_errors.py), over their seeds, beside the trivial predictions: where along an oblique view a
model that never saw a real frame is right, and where it is wrong."""

from __future__ import annotations

from typing import TYPE_CHECKING

from eval.distance_errors import DEFAULT_EDGES_M, combine_band_runs, distance_errors
from eval.evaluate import predictor_source, sequence_max_depth
from eval.report.matrix_section import whole_frame

if TYPE_CHECKING:
    from eval.report_run import PlanRunner


def edges_within(max_depth: float, edges=DEFAULT_EDGES_M) -> list[float]:
    """The band edges nearer than the ground truth's own maximum, closed by that maximum."""
    return [e for e in edges if e < max_depth] + [float(max_depth)]


def distance_scores(runner: PlanRunner, models: list[str], test: str, edges=None, band_by: str = "truth") -> dict:
    """Per model its bands on `test` combined over seeds (and per seed), and the trivial predictions' bands on every
    ground-truth pixel of the frames each seed is tested on (a folded test: seed i on fold i), combined over seeds.
    edges: band edges in metres (default: DEFAULT_EDGES_M up to the test's ground-truth maximum); band_by: what sorts
    the pixels into bands (eval.distance_errors: the truth, or the level ground of the camera's attitude)."""
    per_model: dict[str, list] = {m: [] for m in models}
    trivial: dict[str, list] = {}
    frames_each = runner.plan.budget.eval_frames          # the frames the report's other tables score
    for i in range(len(runner.plan.seeds)):
        frames = runner.frames_of(test, i)
        if edges is None:
            edges = edges_within(min(sequence_max_depth(s) for s in frames))
        for name, bands in distance_errors(frames, whole_frame, edges, frames_each, band_by=band_by)["baselines"].items():
            trivial.setdefault(name, []).append(bands)
        for m in models:
            source = predictor_source(runner.predictor(m, i))
            per_model[m].append(distance_errors(frames, source, edges, frames_each, baselines=False,
                                                band_by=band_by)["source"])
    return {"edges": list(edges), "band_by": band_by,
            "models": {m: {"bands": combine_band_runs(runs), "per_seed": runs} for m, runs in per_model.items()},
            "baselines": {b: {"bands": combine_band_runs(runs)} for b, runs in trivial.items()}}


def distance_section(runner: PlanRunner) -> dict:
    """[camera] models on the camera study's real tests, by distance; {} without a camera study or a real test."""
    table = runner.plan.camera
    models = list(table.get("models", []))
    tests = [t for t in table.get("tests", []) if runner.is_real(t)]
    if not models or not tests:
        return {}
    labels = {m: runner.plan.experiments[m].label for m in models}
    return {"models": models, "labels": labels, "tests": {t: distance_scores(runner, models, t) for t in tests}}
