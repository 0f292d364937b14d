"""The report's realism block: eval.realism on the plan's synthetic test worlds against its real sets."""

from __future__ import annotations

from typing import TYPE_CHECKING

from eval.plan import split_reference

if TYPE_CHECKING:
    from eval.report_run import PlanRunner

def realism_section(runner: PlanRunner) -> dict:
    """[realism] synthetic = [...], real = [...] (tests or sequences): eval.realism against the whole real sets."""
    from eval.realism.crops import CropSettings
    from eval.realism.measure import RealismSettings
    from eval.realism.report_section import realism_section

    table = runner.plan.raw.get("realism")
    if not table or not runner.plan.budget.realism:
        return {}
    synthetic = {col: folder for ref in table.get("synthetic", []) for col, folder in runner.test_columns(ref, 0)}
    real = {ref: runner.paths[split_reference(ref)[0]] for ref in table.get("real", [])}
    b = runner.plan.budget
    settings = RealismSettings(crop=CropSettings(size=b.realism_crop), seeds=b.realism_seeds)
    out = runner.plan.runs / runner.plan.budget_name / "realism-progress.json"
    return realism_section(synthetic, real, settings, runner.plan.matrix.get("sim_only"),
                           runner.plan.matrix.get("real_test"), progress=out, log=runner.log)
