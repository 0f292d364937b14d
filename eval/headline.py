"""The report's headline: every model and trivial prediction on the synthetic and the real test, as mean and
spread over seeds (and test worlds), the best model on the real test and by how much it beats the constant
depth and the real-only model, and whether synthetic data helped, judged against the spread.

A real test's sparse SfM depth of far land is triangulated from nearly parallel rays and is noisy there; the
[matrix] key strict_real_test names the same photos with only their well-triangulated points (e.g. gt-real
--min-triangulation-angle 5, in the same folds), scored beside the real test. Each cell carries delta_1.15 too:
on a clean reference delta_1.25 saturates for every good model and the fitted plane alike."""

from __future__ import annotations

from eval.seed_stats import beyond_spread

HEADLINE = "delta_1.25"
FINE = "delta_1.15"
CAPPED = "@100m"


def _cell(agg: dict | None) -> dict | None:
    """The headline figures of one combined aggregate (eval.seed_stats)."""
    if not agg or agg.get(HEADLINE) is None:
        return None
    std_s, std_w = agg.get("std_seeds", {}), agg.get("std_worlds", {})
    return {"delta": agg[HEADLINE], "delta_std_seeds": std_s.get(HEADLINE), "delta_std_worlds": std_w.get(HEADLINE),
            "delta_fine": agg.get(FINE), "delta_fine_std_seeds": std_s.get(FINE),
            "abs_rel": agg.get("abs_rel"), "abs_rel_std_seeds": std_s.get("abs_rel"),
            "n_images": agg.get("n_images"), "n_pixels": agg.get("n_pixels")}


def _spread(cell: dict | None) -> float | None:
    return (cell or {}).get("delta_std_seeds")


def _strict_best(rows: dict) -> dict:
    """The best model on the strict real test by delta_1.15, and the fitted plane's figure there."""
    scored = {n: r["real_strict"] for n, r in rows.items()
              if r["kind"] == "model" and (r.get("real_strict") or {}).get("delta_fine") is not None}
    if not scored:
        return {}
    best = max(scored, key=lambda n: scored[n]["delta_fine"])
    out = {"best_strict": best, "best_strict_delta_fine": scored[best]["delta_fine"]}
    plane = rows["ground_plane"].get("real_strict")
    if plane and plane.get("delta_fine") is not None:
        out["strict_plane_delta_fine"] = plane["delta_fine"]
        out["best_strict_margin_over_plane"] = scored[best]["delta_fine"] - plane["delta_fine"]
    return out


def headline_numbers(doc: dict, matrix_keys: dict) -> dict:
    """doc: the report document with "groups" and "experiments"; matrix_keys: the plan's [matrix] table."""
    syn, real = matrix_keys.get("synthetic_test"), matrix_keys.get("real_test")
    groups = doc.get("groups", {})
    if not (syn in groups or real in groups):
        return {}
    tests = {"synthetic": syn, "real": real, "real_100m": (real + CAPPED) if real else None,
             "real_strict": matrix_keys.get("strict_real_test")}
    rows: dict[str, dict] = {}
    for name, exp in doc["experiments"].items():
        row = {"label": exp.get("label", name), "kind": "model", "supervision": exp.get("supervision", "none")}
        for key, ref in tests.items():
            row[key] = _cell(groups.get(ref, {}).get("experiments", {}).get(name))
            if row["supervision"] == "depth+pose":
                row["metric_" + key] = _cell(groups.get(ref, {}).get("metric", {}).get(name))
        rows[name] = row
    for b in ("constant", "ground_plane"):
        row = {"label": {"constant": "constant depth", "ground_plane": "plane fitted to the ground truth (oracle)"}[b],
               "kind": "trivial"}
        for key, ref in tests.items():
            row[key] = _cell(groups.get(ref, {}).get("baselines", {}).get(b))
        rows[b] = row
    out = {"synthetic_test": syn, "real_test": real, "strict_real_test": tests["real_strict"], "rows": rows}
    models = {n: r for n, r in rows.items() if r["kind"] == "model" and r.get("real")}
    if not models:
        return out
    best = max(models, key=lambda n: models[n]["real"]["delta"])
    out["best_real"] = best
    out.update(_strict_best(rows))
    out["best_real_delta"] = models[best]["real"]["delta"]
    constant = rows["constant"].get("real")
    if constant:
        out["best_margin_over_constant"] = models[best]["real"]["delta"] - constant["delta"]
        out["best_abs_rel_below_constant"] = (models[best]["real"]["abs_rel"] or 0) < (constant["abs_rel"] or 0)
    # A model of another aspect sees part of each photo: its margin over the constant on exactly those pixels.
    own = _cell(groups.get(real, {}).get("own_baselines", {}).get(best, {}).get("constant"))
    if own:
        out["best_margin_over_constant_same_pixels"] = models[best]["real"]["delta"] - own["delta"]
    real_only = matrix_keys.get("real_only")
    if real_only in models:
        out["best_margin_over_real_only"] = models[best]["real"]["delta"] - models[real_only]["real"]["delta"]
        with_synthetic = {n: r for n, r in models.items() if doc["experiments"][n].get("data")}
        if with_synthetic:
            top = max(with_synthetic, key=lambda n: with_synthetic[n]["real"]["delta"])
            gain = with_synthetic[top]["real"]["delta"] - models[real_only]["real"]["delta"]
            spreads = [_spread(with_synthetic[top]["real"]), _spread(models[real_only]["real"])]
            out["best_with_synthetic"] = top
            out["synthetic_gain_over_real_only"] = gain
            out["synthetic_gain_spread"], out["synthetic_helped"] = beyond_spread(gain, spreads)
    return out
