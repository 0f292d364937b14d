"""The realism block of the domain-gap report: the same measurement as `scenegen realism`, as a report section.

The report calls ``realism_section`` with its synthetic and real sequence folders; the result goes into the
report document under "realism" and eval.report.content draws and writes it (figures ``realism_*.png``).
"""

from __future__ import annotations

from pathlib import Path

from eval.realism.measure import RealismSettings, measure_realism


def realism_section(synthetic: dict[str, Path], real: dict[str, Path], settings: RealismSettings = RealismSettings(),
                    sim_only: str | None = None, real_test: str | None = None, progress: Path | None = None,
                    log=print) -> dict:
    """Realism of the synthetic sets against the real ones (name -> folder each), JSON-ready.

    ``sim_only`` and ``real_test`` name the report's synthetic-only experiment and real test set, so that the
    block can show that model's accuracy on the real test next to the image-level figures. ``progress`` (a JSON
    file) makes an interrupted report resume the seeds already measured.
    """
    doc, _ = measure_realism(list(synthetic.values()), list(real.values()), settings, progress=progress, log=log)
    doc["synthetic_sets"], doc["real_sets"] = list(synthetic), list(real)
    if sim_only and real_test:
        doc["headline_model"] = {"experiment": sim_only, "test": real_test}
    return doc
