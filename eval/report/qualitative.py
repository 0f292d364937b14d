"""The report's qualitative section: the best and worst frame of every test column for one model."""

from __future__ import annotations

from typing import TYPE_CHECKING

from eval.evaluate import load_ground_truth, sequence_max_depth
from scenegen.depth_metrics import valid_pixels

if TYPE_CHECKING:
    from eval.report_run import PlanRunner

HEADLINE = "delta_1.25"

def qualitative_section(runner: PlanRunner, per_image: dict) -> tuple[dict, dict]:
    """The best and worst frame of every test column (first seed) for the chosen model."""
    model = runner.plan.qualitative.get("model") or next(iter(runner.plan.experiments))
    rows = per_image.get(model, [])
    section, arrays = {"model": model, "sequences": {}}, {}
    for ref in runner.plan.matrix.get("test", []):
        columns = runner.test_columns(ref, 0)
        for col, folder in columns[:2]:   # a dataset split: its first two worlds
            scored = [r for r in rows if r["test"] == col and r.get("scored")]
            if not scored:
                continue
            best = max(scored, key=lambda r: r[HEADLINE])
            worst = min(scored, key=lambda r: r[HEADLINE])
            seq = runner.sequence(folder)
            pos_of = {f.index: i for i, f in enumerate(seq.frames)}
            key = col.replace(":", "_")
            section["sequences"][key] = {"best": {"frame": best["frame"], HEADLINE: best[HEADLINE]},
                                         "worst": {"frame": worst["frame"], HEADLINE: worst[HEADLINE]}}
            arrays[key] = []
            for tag, r in (("best", best), ("worst", worst)):
                pos = pos_of[r["frame"]]
                gt, mask = load_ground_truth(seq, pos)
                pred, seen = runner.predictor(model, 0).predict_seen(seq.rgb(pos), seq.intrinsics,
                                                                      seq.frames[pos].camera_to_world)
                arrays[key].append({"tag": tag, "frame": r["frame"], "rgb": seq.rgb(pos), "pred": pred * r["scale"],
                                    "seen": seen, "gt": gt, "valid": valid_pixels(gt, mask, sequence_max_depth(seq)),
                                    HEADLINE: r[HEADLINE]})
    return section, arrays
