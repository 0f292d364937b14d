"""The report's classical baseline: OpenCV SGBM on each test frame and its neighbour, and a model on SGBM's pixels."""

from __future__ import annotations

from typing import TYPE_CHECKING

from eval.evaluate import EvalSettings, evaluate
from eval.sgbm import sgbm_source

if TYPE_CHECKING:
    from eval.report_run import PlanRunner

def sgbm_section(runner: PlanRunner) -> dict:
    """SGBM on every test column of the first seed, and the compared model (first seed) on SGBM's pixels."""
    s = runner.plan.sgbm
    if not s.get("test"):
        return {}
    out = {"compare": s.get("compare"), "sequences": {}}
    settings = EvalSettings(max_frames=runner.plan.budget.eval_frames, also_raw=True, baselines=False)
    for ref in s["test"]:
        for name, folder in runner.test_columns(ref, 0):
            seq = runner.sequence(folder)
            if any(f.camera_to_world is None for f in seq.frames if f.depth is not None):
                out["sequences"][name] = {"skipped": "frames with ground truth but without poses"}
                continue
            masks = {}
            doc = evaluate([seq], sgbm_source(on_frame=lambda sq, pos, d, v: masks.__setitem__(pos, v)), settings)
            row = {"sgbm": doc["aggregate"][seq.name], "sgbm_raw": doc["aggregate_raw"][seq.name]}
            if s.get("compare"):
                pred = runner.predictor(s["compare"], 0)

                def on_sgbm_pixels(sq, pos, pred=pred):
                    depth, seen = pred.predict_seen(sq.rgb(pos), sq.intrinsics, sq.frames[pos].camera_to_world)
                    return depth, masks[pos] & seen

                same = evaluate([seq], on_sgbm_pixels, EvalSettings(max_frames=runner.plan.budget.eval_frames,
                                                                    baselines=False))
                row["network_same_pixels"] = same["aggregate"][seq.name]
            out["sequences"][name] = row
    return out
