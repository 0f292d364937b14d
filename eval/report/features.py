"""The report's feature-space gap: Frechet distance of pooled encoder features of synthetic and real frames, next
to its floor at matched sample counts."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from eval.frechet import frechet_distance
from scenegen.spread import evenly_spread

if TYPE_CHECKING:
    from eval.report_run import PlanRunner

def feature_section(runner: PlanRunner) -> dict:
    f = runner.plan.features
    if not f:
        return {}
    n = runner.plan.budget.feature_frames
    out = {"synthetic": f["synthetic"], "real": f["real"], "models": {}}
    for name in f.get("models", []):
        pred = runner.predictor(name, 0)
        feats = {}
        for side in ("synthetic", "real"):
            seqs = runner.frames_of(f[side])
            per_seq = max(1, n // len(seqs))
            feats[side] = np.stack([pred.pooled_features(seq.rgb(i), seq.intrinsics, seq.frames[i].camera_to_world)
                                    for seq in seqs for i in evenly_spread(len(seq), per_seq)])
        # With a few dozen frames against 512 dimensions the distance is dominated by sampling noise, so it
        # is also given at matched counts next to its floor: the distance between two disjoint halves of
        # the synthetic frames (same domain), with k frames on each side of both.
        syn_a, syn_b = feats["synthetic"][0::2], feats["synthetic"][1::2]
        k = min(len(syn_b), len(feats["real"]))
        out["models"][name] = {"frechet": frechet_distance(feats["synthetic"], feats["real"]),
                               "n_synthetic": len(feats["synthetic"]), "n_real": len(feats["real"]),
                               "dims": int(feats["real"].shape[1]), "matched_frames": k,
                               "frechet_matched": frechet_distance(syn_a[:k], feats["real"][:k]) if k >= 2 else None,
                               "frechet_floor": frechet_distance(syn_a[:k], syn_b[:k]) if k >= 2 else None}
    return out
