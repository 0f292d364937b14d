"""The report's sections (blocks with numbers pointing into metrics.json) and its figures."""

from __future__ import annotations

import json
from pathlib import Path

from eval.realism.figures import write_figures as realism_figures
from eval.report import figures as F
from eval.report.blocks import Num, lookup
from eval.report.signals_section import signals_blocks
from scenegen.depth_metrics import __doc__ as METRIC_DEFINITIONS

HEADLINE = "delta_1.25"
COLUMNS = ("delta_1.25", "delta_1.15", "delta_1.05", "l1_rel", "abs_rel", "sq_rel", "rmse", "rmse_log")


def make_figures(doc: dict, arrays: dict, folder: Path) -> dict[str, str]:
    """Write figures/*.png; returns name -> caption."""
    figs = {}
    F.samples_figure(arrays["data"], folder / "samples.png")
    figs["samples.png"] = "sample frames of every set (rows)"
    F.image_stats_figure(arrays["data"], folder / "image_stats.png")
    figs["image_stats.png"] = "image statistics side by side: colour, gradient magnitude, power spectrum"
    F.depth_distribution_figure(arrays["data"], folder / "depth.png")
    figs["depth.png"] = "distribution of ground-truth depth over valid pixels"
    tests = list(next(iter(doc["matrix"].values()), {}).keys())
    F.matrix_figure(doc["matrix"], tests, folder / "matrix.png")
    figs["matrix.png"] = f"{HEADLINE} of every training set (rows) on every test set (columns)"
    if doc.get("generalisation"):
        F.generalisation_figure(doc["generalisation"], folder / "generalisation.png")
        figs["generalisation.png"] = "delta_1.25 on A and B after each fine-tuning epoch (solid: B only, dashed: A + B)"
    if doc.get("features", {}).get("models"):
        m = doc["features"]["models"]
        F.bar_figure(list(m), [v["frechet"] for v in m.values()], "Frechet distance synthetic vs real features",
                     "distance", folder / "frechet.png")
        figs["frechet.png"] = "Frechet distance of pooled encoder features, synthetic vs real test frames"
    if doc.get("realism"):
        figs.update(realism_figures(doc["realism"], folder, prefix="realism_"))
    for name, items in arrays["qualitative"].items():
        F.qualitative_figure(items, name, folder / f"qualitative_{name}.png")
        figs[f"qualitative_{name}.png"] = f"best and worst frame of {name}"
    return figs


def _metric_rows(prefix: str, label: str, agg: dict) -> list:
    return [label] + [Num(f"{prefix}/{k}") for k in COLUMNS] + [Num(f"{prefix}/n_images"), Num(f"{prefix}/n_pixels")]


def _pm(path: str, figure: str = "delta") -> list:
    """'mean ± spread over seeds' of a headline cell's delta (or delta_fine)."""
    return [Num(f"{path}/{figure}"), " ± ", Num(f"{path}/{figure}_std_seeds")]


def _headline_columns(h: dict) -> list[tuple[str, str, str]]:
    """(test key of a headline row, figure of its cell, column title): the columns of the headline table."""
    cols = [("synthetic", "delta", f"synthetic test {HEADLINE}"), ("synthetic", "delta_std_worlds", "± over worlds"),
            ("synthetic", "abs_rel", "abs_rel"), ("real", "delta", f"real test {HEADLINE}"),
            ("real", "delta_fine", "δ1.15"), ("real", "abs_rel", "abs_rel"),
            ("real_100m", "delta", f"real test within 100 m {HEADLINE}")]
    if h.get("strict_real_test"):
        cols += [("real_strict", "delta", f"well-triangulated points ({h['strict_real_test']}) {HEADLINE}"),
                 ("real_strict", "delta_fine", "δ1.15")]
    return cols


def headline_blocks(doc: dict) -> list:
    """Section 0: every model and trivial prediction on the synthetic and the real test, mean ± spread."""
    h = doc["headline"]
    seeds = len(doc.get("seeds", [0]))
    columns = _headline_columns(h)
    head = ["prediction", "supervision"] + [title for _, _, title in columns] + ["metric synthetic", "metric real"]
    rows = []
    for name, row in h["rows"].items():
        p = f"headline/rows/{name}"
        cells = [row["label"], row.get("supervision", "-")]
        for key, figure, _ in columns:
            if row.get(key) is None:
                cells.append("n/a")
            elif figure in ("delta", "delta_fine"):
                cells.append(_pm(f"{p}/{key}", figure))
            else:
                cells.append(Num(f"{p}/{key}/{figure}"))
        for key in ("metric_synthetic", "metric_real"):
            cells.append(_pm(f"{p}/{key}") if row.get(key) else "-")
        rows.append(cells)
    blocks = [("p", [f"{HEADLINE} after median scaling, mean ± sample standard deviation over {seeds} training "
                     f"seed(s) (for a test that is a set of worlds, of the per-seed means over its worlds; the next "
                     f"column is the spread over the worlds). Synthetic test: {h['synthetic_test']}; real test: "
                     f"{h['real_test']} (sparse SfM depth; a folded sequence is cross-validated, so each seed is "
                     f"tested on the runs of frames it did not train on; δ1.15 beside it: the share within 15 %, which "
                     f"still tells good models apart where {HEADLINE} saturates). Metric: the same without median scaling, "
                     f"for models that learn metric depth (depth+pose)."]),
              ("table", head, rows)]
    if "best_real" in h:
        best = h["best_real"]
        parts = [f"Best on the real test: {h['rows'][best]['label']} ({best}), {HEADLINE} ", Num("headline/best_real_delta")]
        if "best_margin_over_constant" in h:
            parts += [", ", Num("headline/best_margin_over_constant"), " above the constant depth (its abs_rel is ",
                      "below" if h["best_abs_rel_below_constant"] else "not below", " the constant's)"]
        if "best_margin_over_constant_same_pixels" in h:
            parts += [" (", Num("headline/best_margin_over_constant_same_pixels"), " on the pixels it saw)"]
        if "best_margin_over_real_only" in h:
            parts += [", ", Num("headline/best_margin_over_real_only"), " above the real-only model"]
        parts.append(".")
        if "synthetic_helped" in h:
            verdict = {True: "helped", False: "did not measurably help", None: "cannot be judged with one seed"}
            parts += [f" Synthetic data {verdict[h['synthetic_helped']]}: the best model trained with synthetic "
                      f"frames ({h['best_with_synthetic']}) is ", Num("headline/synthetic_gain_over_real_only"),
                      " above the real-only model on the real test, against a spread over seeds of ",
                      Num("headline/synthetic_gain_spread"), "."]
        if "best_strict" in h:
            parts += [f" On the well-triangulated points ({h['strict_real_test']}) the best by δ1.15 is "
                      f"{h['best_strict']} at ", Num("headline/best_strict_delta_fine")]
            if "best_strict_margin_over_plane" in h:
                parts += [" against the fitted plane's ", Num("headline/strict_plane_delta_fine"), " (a margin of ",
                          Num("headline/best_strict_margin_over_plane"), ")"]
            parts.append(".")
        blocks.append(("p", parts))
    return blocks


def camera_blocks(doc: dict) -> list:
    """The camera study: each synthetic-only model (rows) on each test (columns), mean ± spread over seeds, with the
    constant depth on the same pixels; the trivial rows on all ground-truth pixels."""
    c = doc["camera"]
    tests = [t for t in c["groups"]]
    head = ["model (trained on)"] + [f"{t} {HEADLINE}" for t in tests]
    rows = []
    for m in c["models"]:
        cells = [f"{c['labels'][m]} ({', '.join(c['trained_on'][m])})"]
        for t in tests:
            p = f"camera/groups/{t}"
            cells.append([Num(f"{p}/experiments/{m}/{HEADLINE}"), " ± ", Num(f"{p}/experiments/{m}/std_seeds/{HEADLINE}"),
                          " (constant ", Num(f"{p}/own_baselines/{m}/constant/{HEADLINE}"), ")"])
        rows.append(cells)
    for b, label in (("constant", "constant depth"), ("ground_plane", "plane fitted to the ground truth (oracle)")):
        rows.append([label] + [Num(f"camera/groups/{t}/baselines/{b}/{HEADLINE}") for t in tests])
    return [("p", [f"Synthetic-only models (+ depth) trained on the default plan, on plans matched to a real target "
                   f"by `scenegen match-real` (its camera's aspect and field of view, its flights' height and pitch, "
                   f"its depth range) and on a plan randomised over the targets, each tested on every photo of "
                   f"every real target (none of these models saw a real frame) and on synthetic test worlds. "
                   f"{HEADLINE} after median scaling, mean ± standard deviation over seeds; in brackets the constant "
                   f"depth scored on the same pixels (a model of another aspect sees a centre crop of each photo, "
                   f"never a squashed one). The trivial rows rest on all ground-truth pixels."]),
            ("table", head, rows)]


def distance_blocks(doc: dict) -> list:
    """The camera study's models on each real target by band of ground-truth distance, a row per model and per trivial
    prediction: δ1.25 ± over seeds and, in brackets, the signed log bias of each band."""
    d = doc["distance"]
    blocks = [("p", [f"Where along the view the camera study's models are right: each photo median-scaled over all "
                     f"its pixels (as the headline), its pixels then split by ground-truth distance and pooled over "
                     f"the photos. Per band {HEADLINE}, mean ± standard deviation over seeds, and in brackets the "
                     f"mean ln(prediction / ground truth): negative where the band is put too near. The trivial "
                     f"predictions rest on all ground-truth pixels of the same photos; 'pixels' counts those of one "
                     f"seed (a model of another aspect sees a centre crop of each photo, so fewer)."])]
    for test, t in d["tests"].items():
        p = f"distance/tests/{test}"
        rows_of = [(f"{d['labels'][m]} ({m})", f"{p}/models/{m}/bands") for m in d["models"]]
        rows_of += [(f"trivial: {b}", f"{p}/baselines/{b}/bands") for b in sorted(t["baselines"])]
        bands = lookup(doc, rows_of[0][1])
        head = ["prediction"] + [f"{b['from_m']:g}-{b['to_m']:g} m" for b in bands]
        rows = [["pixels"] + [Num(f"{rows_of[-1][1]}/{k}/n_pixels") for k in range(len(bands))]]
        for label, path in rows_of:
            cells = [label]
            for k, rec in enumerate(lookup(doc, path)):
                if "delta_1.25" not in rec:
                    cells.append("-")
                    continue
                spread = [" ± ", Num(f"{path}/{k}/std_seeds/{HEADLINE}")] if "std_seeds" in rec else []
                cells.append([Num(f"{path}/{k}/{HEADLINE}")] + spread + [" (", Num(f"{path}/{k}/log_bias"), ")"])
            rows.append(cells)
        blocks += [("p", [f"{test}:"]), ("table", head, rows)]
    return blocks


def group_blocks(doc: dict) -> list:
    """Tests that are sets of worlds (a dataset split): mean over worlds with both spreads, per model."""
    blocks = []
    for ref, g in doc.get("groups", {}).items():
        if len(g["columns"]) < 2:
            continue
        rows = [[f"trained: {e}", Num(f"groups/{ref}/experiments/{e}/{HEADLINE}"),
                 Num(f"groups/{ref}/experiments/{e}/std_seeds/{HEADLINE}"),
                 Num(f"groups/{ref}/experiments/{e}/std_worlds/{HEADLINE}"),
                 Num(f"groups/{ref}/experiments/{e}/abs_rel"), Num(f"groups/{ref}/experiments/{e}/n_images")]
                for e in g["experiments"]]
        rows += [[f"trivial: {b}", Num(f"groups/{ref}/baselines/{b}/{HEADLINE}"),
                  Num(f"groups/{ref}/baselines/{b}/std_seeds/{HEADLINE}"),
                  Num(f"groups/{ref}/baselines/{b}/std_worlds/{HEADLINE}"),
                  Num(f"groups/{ref}/baselines/{b}/abs_rel"), Num(f"groups/{ref}/baselines/{b}/n_images")]
                 for b in g["baselines"]]
        blocks += [("p", [f"{ref}: {len(g['columns'])} worlds ({', '.join(g['columns'])})."]),
                   ("table", ["prediction", HEADLINE, "± over seeds", "± over worlds", "abs_rel", "images"], rows)]
    return blocks


def sections(doc: dict, figs: dict[str, str]) -> list[tuple[str, list]]:
    out = []
    if doc.get("headline", {}).get("rows"):
        out.append(("0. Headline", headline_blocks(doc)))
    if doc.get("camera"):
        out.append(("0b. Train for the target's camera and flights", camera_blocks(doc)))
    if doc.get("signals"):
        out.append(("0c. Real frames that teach: each real signal, with and without synthetic data", signals_blocks(doc)))
    # 1. data
    rows = [[name, d["kind"], Num(f"data/{name}/frames"), Num(f"data/{name}/gt_frames"), d["resolution"],
             Num(f"data/{name}/mean_luminance"), Num(f"data/{name}/contrast"), Num(f"data/{name}/mean_gradient"),
             Num(f"data/{name}/depth_median_m"), Num(f"data/{name}/depth_p05_m"), Num(f"data/{name}/depth_p95_m"),
             Num(f"data/{name}/gt_pixels_per_frame")] for name, d in doc["data"].items()]
    blocks = [("table", ["set", "kind", "frames", "with depth", "resolution", "mean luminance", "contrast",
                         "mean gradient", "median depth (m)", "5 % depth", "95 % depth", "GT pixels / frame"], rows)]
    blocks += [("figure", n, figs[n]) for n in ("samples.png", "image_stats.png", "depth.png")]
    out.append(("1. The data", blocks))
    # 2. matrix
    blocks = [("p", "Every number is a mean over test images of per-image metrics after resizing the prediction to "
                    "the ground truth and median scaling, then the mean over training seeds; images and pixels are "
                    "how many test images and ground-truth pixels the number rests on, summed over seeds. The trivial "
                    "rows (constant depth, a plane fitted to the ground truth) are scored the same way.")]
    tests = list(next(iter(doc["matrix"].values()), {}).keys())
    for t in tests:
        rows = [_metric_rows(f"matrix/{e}/{t}", f"trained: {e}", doc["matrix"][e][t]) for e in doc["matrix"]]
        rows += [_metric_rows(f"baselines/{t}/{b}", f"trivial: {b}", v) for b, v in doc["baselines"].get(t, {}).items()]
        blocks += [("p", [f"Test set {t}:"]), ("table", ["prediction", *COLUMNS, "images", "pixels"], rows)]
    gap = doc.get("gap", {})
    if "sim_to_real_drop" in gap:
        blocks.append(("p", ["Sim to real drop (", HEADLINE, ", synthetic-only model, synthetic test minus real test): ",
                             Num("gap/sim_to_real_drop"), "."]))
    if "real_to_sim_drop" in gap:
        blocks.append(("p", ["Real to sim drop (real-only model, real test minus synthetic test): ",
                             Num("gap/real_to_sim_drop"), "."]))
    for exp in gap.get("recovered", {}):
        blocks.append(("p", [f"{exp}: gain on the real test set over the synthetic-only model ",
                             Num(f"gap/recovered/{exp}/real_gain_over_sim_only"), ", change on the synthetic test set ",
                             Num(f"gap/recovered/{exp}/synthetic_change_vs_sim_only"), "."]))
    blocks += group_blocks(doc)
    blocks.append(("figure", "matrix.png", figs["matrix.png"]))
    out.append(("2. Train set x test set", blocks))
    if doc.get("distance"):
        out.append(("2b. Where along the view: error by distance", distance_blocks(doc)))
    # 3. generalisation
    g = doc.get("generalisation")
    if g:
        rows = [[str(e)] + [Num(f"generalisation/{m}/{s}/{i}") for m in ("b_only", "combined") for s in ("a", "b")]
                for i, e in enumerate(g["epochs"])]
        out.append(("3. Generalisation and self-improvement", [
            ("p", [f"Model {g['model']} (trained on A = {g['a']}) fine-tuned on the unseen B = {g['b']} for "
                   f"{len(g['epochs']) - 1} epochs of ", Num("generalisation/steps_per_epoch"),
                   f" steps; {g['note']}."]),
            ("table", ["epoch", "A (B only)", "B (B only)", "A (A + B)", "B (A + B)"], rows),
            ("figure", "generalisation.png", figs["generalisation.png"])]))
    # 4. features
    f = doc.get("features")
    if f and f.get("models"):
        rows = [[m, Num(f"features/models/{m}/frechet"), Num(f"features/models/{m}/n_synthetic"),
                 Num(f"features/models/{m}/n_real"), Num(f"features/models/{m}/frechet_matched"),
                 Num(f"features/models/{m}/frechet_floor"), Num(f"features/models/{m}/matched_frames"),
                 Num(f"features/models/{m}/dims")] for m in f["models"]]
        out.append(("4. Feature-space gap", [
            ("p", f"Frechet distance between Gaussians fitted to the pooled deepest encoder features of {f['synthetic']} "
                  f"and {f['real']} frames. Fewer samples than dimensions make it a coarse figure, so it is also "
                  f"given with k frames per side next to its floor, the distance between two disjoint sets of k "
                  f"synthetic frames: the gap is what the matched distance exceeds the floor by."),
            ("table", ["model", "Frechet distance", "synthetic frames", "real frames", "matched (k per side)",
                       "floor (synthetic vs synthetic)", "k", "feature dims"], rows),
            ("figure", "frechet.png", figs["frechet.png"])]))
    if doc.get("realism"):
        out.append(("4b. Realism against real photos", realism_blocks(doc, figs)))
    # 5. sgbm
    s = doc.get("sgbm")
    if s and s.get("sequences"):
        blocks = [("p", "OpenCV SGBM on each frame and its neighbour with the known poses. SGBM leaves holes; the "
                        "network is also scored on exactly the pixels SGBM covers.")]
        for name, row in s["sequences"].items():
            if "skipped" in row:
                blocks.append(("p", f"{name}: skipped ({row['skipped']})."))
                continue
            rows = [_metric_rows(f"sgbm/sequences/{name}/sgbm", "SGBM (median-scaled)", row["sgbm"])]
            if row.get("sgbm_raw"):   # only where the ground truth is in metres
                rows.append(_metric_rows(f"sgbm/sequences/{name}/sgbm_raw", "SGBM (metric, no scaling)", row["sgbm_raw"]))
            if "network_same_pixels" in row:
                rows.append(_metric_rows(f"sgbm/sequences/{name}/network_same_pixels",
                                         f"{s['compare']} on SGBM's pixels", row["network_same_pixels"]))
            blocks += [("p", [f"{name}: SGBM coverage ", Num(f"sgbm/sequences/{name}/sgbm/coverage"),
                              " of the valid ground-truth pixels."]),
                       ("table", ["prediction", *COLUMNS, "images", "pixels"], rows)]
        out.append(("5. Classical baseline (SGBM)", blocks))
    # 6. qualitative
    q = doc.get("qualitative", {})
    blocks = [("p", f"Model {q.get('model')}: input, prediction, ground truth, error map of the best and worst "
                    f"frame (by {HEADLINE}) of each test set.")]
    blocks += [("figure", n, c) for n, c in figs.items() if n.startswith("qualitative_")]
    out.append(("6. Qualitative", blocks))
    # 7. configuration
    cfg = doc["config"]
    out.append(("7. Configuration and reproduction", [
        ("p", [f"Plan {cfg['plan_file']}, budget {doc['budget']}, seeds {', '.join(map(str, cfg['seeds']))}, computed in ",
               Num("config/seconds"), " s."]),
        ("pre", json.dumps(cfg["versions"], indent=1)),
        ("p", "Training commands run for this report (checkpoints that existed were reused):"),
        ("pre", "\n".join(cfg["train_commands"]) or "(none: every checkpoint existed)"),
        ("p", "Ground truth: " + cfg["ground_truth"] + "."
         + (" Every model is scored with test-time flip averaging (the geometric mean of the depth of an image "
            "and the mirrored depth of its mirror image)." if cfg["budget_settings"].get("flip_average") else "")),
        ("pre", METRIC_DEFINITIONS.strip()),
        ("pre", json.dumps(cfg["plan"], indent=1)),
    ]))
    return out


REALISM_STATISTICS = {"colour_lab": "colour (CIE Lab)", "gradient": "gradient magnitude",
                      "spectrum_slope": "power spectrum slope", "local_contrast": "local contrast"}


def realism_statistic_rows(r: dict) -> list:
    """A row per image statistic; colour also channel by channel where the realism document holds them."""
    rows = []
    for k, label in REALISM_STATISTICS.items():
        rows.append([label, Num(f"realism/statistics_table/{k}/distance"), Num(f"realism/statistics_table/{k}/floor")])
        for c in r["statistics_table"][k].get("channels", {}):
            path = f"realism/statistics_table/{k}/channels/{c}"
            rows.append([f"{label}: {c}* only", Num(f"{path}/distance"), Num(f"{path}/floor")])
    return rows


def realism_blocks(doc: dict, figs: dict[str, str]) -> list:
    """The realism section: FWD and the classifier test with spreads next to their floors, the statistics."""
    r = doc["realism"]
    blocks = [("p", [f"Synthetic sets {', '.join(r['synthetic_sets'])} against real sets {', '.join(r['real_sets'])}, "
                     "every image resampled to ", Num("realism/settings/pixels_per_radian_used"),
                     " pixels per radian and re-encoded as JPEG at quality ", Num("realism/settings/crop/jpeg_quality"),
                     ", compared on random crops of ", Num("realism/settings/crop/size"), " px. Each floor is the "
                     "same figure between two disjoint halves of the real set (split by runs of frames), at the same "
                     "sample sizes; mean and standard deviation over ", Num("realism/settings/seeds"), " seeds."]),
              ("table", ["measure", "synthetic vs real", "spread", "floor (real vs real)", "spread"], [
                  ["Frechet Wavelet Distance", Num("realism/fwd"), Num("realism/fwd_std"), Num("realism/fwd_floor"),
                   Num("realism/fwd_floor_std")],
                  ["classifier accuracy (0.5 = indistinguishable)", Num("realism/classifier_accuracy"),
                   Num("realism/classifier_accuracy_std"), Num("realism/classifier_floor"),
                   Num("realism/classifier_floor_std")]]),
              ("table", ["image statistic", "JS distance synthetic vs real", "floor"], realism_statistic_rows(r))]
    h = r.get("headline_model")
    if h and (doc.get("matrix", {}).get(h["experiment"], {}).get(h["test"]) or {}).get(HEADLINE) is not None:
        blocks.append(("p", [f"What matters most: the synthetic-only model {h['experiment']} scores {HEADLINE} ",
                             Num(f"matrix/{h['experiment']}/{h['test']}/{HEADLINE}"), f" on the real test set {h['test']}."]))
    blocks += [("figure", n, c) for n, c in figs.items() if n.startswith("realism_")]
    return blocks
