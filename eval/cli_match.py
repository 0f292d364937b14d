"""`scenegen match-real REAL... --out PLAN.toml [--base PLAN]`: measure real photos and write a dataset plan whose
camera and flights reproduce them, with match.json (blocks "target" and "synthetic") and a figure beside it."""

from __future__ import annotations

import json
import re
from pathlib import Path

from eval.match.target import measure_target, open_target
from eval.match.write_plan import WEATHER, WORLD_SIZE_RANGE_M
from scenegen.atomic import atomic_write_json
from scenegen.errors import UserError

HELP = "measure real photos and write a dataset plan that matches their camera and flights"
KEYS = (("depth_m", "depth (m)"), ("height_m", "height above ground (m)"), ("pitch_deg", "pitch below horizon (deg)"),
        ("roll_deg", "roll (deg)"), ("bank_deg", "bank about the axis (deg)"), ("speed_mps", "speed (m/s)"))


def add_arguments(parser) -> None:
    parser.add_argument("real", nargs="+", metavar="REAL",
                        help="sequence folders from `scenegen import-real` (with `scenegen gt-real`'s poses and depth "
                             "where it ran), or rendered sequences")
    parser.add_argument("--out", required=True, metavar="PLAN.toml", help="the dataset plan to write")
    parser.add_argument("--base", default="", metavar="PLAN",
                        help="keep this plan's groups, seeds, frames, split and render settings (default: every scene "
                             "with every trajectory, 160 worlds of 12 frames)")
    parser.add_argument("--sfm", action="store_true", help="run `scenegen gt-real` on real folders that have no "
                                                           "structure-from-motion poses yet")
    parser.add_argument("--resolution", default="", metavar="WxH", help="render and training size (default: the "
                                                                         "target's aspect within the base's pixels)")
    parser.add_argument("--name", default="", help="the plan's name (default: the file name)")
    parser.add_argument("--camera-only", action="store_true",
                        help="match the camera and the depth range only; the base plan's flights stay (to measure "
                             "what each part of the match is worth)")
    parser.add_argument("--match-brightness", action="store_true",
                        help="also meter every rendered frame to the photos' mean CIE L* (render metering_lightness) "
                             "instead of the fixed exposure")
    parser.add_argument("--mixture", action="store_true",
                        help="with several REAL folders: split the worlds between the targets, each flown with its own "
                             "envelope, instead of one envelope covering all of them")
    parser.add_argument("--shares", nargs="+", type=float, default=None, metavar="N",
                        help="with --mixture: the share of the worlds each REAL folder gets, in their order "
                             "(default: equal)")
    parser.add_argument("--landscapes", nargs="+", default=None, metavar="NAME=SHARE",
                        help="the share of the rural worlds each landscape gets (woodland, pasture, parkland, forest, "
                             "construction; arable takes the rest), e.g. parkland=0.45 forest=0.15 for parkland "
                             "surveys, construction=0.8 for a construction site")
    parser.add_argument("--weather", default=None, choices=list(WEATHER),
                        help="the weather the photos were taken in: every world under it (default: the generator's "
                             "mix, a quarter overcast and a tenth in rain; both real surveys here are sunny: clear)")
    parser.add_argument("--world-size", type=float, default=None, metavar="M",
                        help="worlds M metres across instead of the size the photos' reach asks for, which stops at "
                             "1,200 m (lewis at the cpu budget, six seeds: 1,600 m worlds 0.934 against 0.916 on its "
                             "well-triangulated points, for 2.4x the render time)")
    parser.add_argument("--worlds", type=int, default=12, help="worlds of the plan flown to measure its own "
                                                               "envelope (ray cast; 0: skip)")


def run_sfm_where_missing(folders: list[str], log=print) -> None:
    from eval.gt_real import STATS_FILE, GtRealOptions, compute_real_ground_truth

    for folder in folders:
        seq = open_target(folder)
        meta = json.loads((seq.folder / "meta.json").read_text()) if (seq.folder / "meta.json").is_file() else {}
        if meta.get("kind") == "real" and not (seq.folder / STATS_FILE).is_file():
            matching = "exhaustive" if len(seq) <= 60 else "sequential"
            log(f"match-real: structure from motion on {folder} ({matching} matching)")
            compute_real_ground_truth(folder, GtRealOptions(matching=matching), log=log)


def import_commands(real: list[str]) -> list[str]:
    """The `scenegen import-real` command that made each real folder (from its meta.json), for the plan's header."""
    lines = []
    for folder in real:
        try:
            meta = json.loads((Path(folder) / "meta.json").read_text())
        except (OSError, ValueError):
            continue
        if meta.get("kind") == "real" and isinstance(meta.get("source"), list):   # a domain-gap plan's sequence
            parents = sorted({str(Path(p).parent) for p in meta["source"]})
            lines.append(f"  {folder}: {len(meta['source'])} photos of {', '.join(parents)}, made by a domain-gap "
                         f"plan's [sequences] entry (eval/real_fixture.py) with `scenegen gt-real`")
        elif meta.get("kind") == "real" and meta.get("source"):
            size = (meta.get("import_config") or {}).get("resolution")
            lines.append(f"  scenegen import-real {meta['source']}" + (f" --resolution {size}" if size else "")
                         + f" --out {folder}")
    return lines


def target_labels(real: list[str]) -> list[str]:
    """A group-name prefix for each real folder: its name in plan-name letters, made unique with _2, _3..."""
    labels = []
    for folder in real:
        label = re.sub(r"[^a-z0-9_]+", "_", Path(folder).resolve().name.lower()).strip("_") or "target"
        n, unique = 2, label
        while unique in labels:
            unique, n = f"{label}_{n}", n + 1
        labels.append(unique)
    return labels


def table(doc: dict) -> str:
    def cell(side, key):
        p = doc.get(side, {}).get(key)
        return " / ".join(f"{v:.1f}" for v in p) if p else "not measured"

    lines = [f"{'':28s} {'target (5 / 50 / 95 %)':>26s} {'plan (ray cast)':>26s}"]
    for key, label in KEYS:
        lines.append(f"{label:28s} {cell('target', key):>26s} {cell('synthetic', key):>26s}")
        if key == "depth_m" and doc.get("synthetic", {}).get("depth_at_target_gt_m"):
            at = cell("synthetic", "depth_at_target_gt_m")
            lines.append(f"{'  at the target GT pixels':28s} {'':>26s} {at:>26s}")
    for key, label, fmt in (("hfov_deg", "horizontal field of view", "{:.1f} deg"), ("aspect", "aspect", "{:.3f}")):
        t, s = doc["target"].get(key), doc.get("synthetic", {}).get(key)
        lines.append(f"{label:28s} {fmt.format(t) if t else '-':>26s} {fmt.format(s) if s else '-':>26s}")
    return "\n".join(lines)


def match_real(real: list[str], out: str, base: str = "", sfm: bool = False, resolution: str = "", name: str = "",
               worlds: int = 12, log=print, camera_only: bool = False, match_brightness: bool = False,
               mixture: bool = False, shares: list[float] | None = None, landscapes: list[str] | None = None,
               weather: str | None = None, world_size: float | None = None) -> dict:
    from eval.match.figure import match_figure
    from eval.match.synthetic import measure_plan
    from eval.match.write_plan import (MATCHED_WORLD, matched_plan, mixture_plan, parse_landscapes, weather_settings,
                                       with_landscapes, world_size_setting, write_plan)
    from scenegen.config import load_toml
    from scenegen.dataset.plan import parse_plan

    out_path = Path(out)
    if out_path.suffix != ".toml":
        raise UserError(f"--out {out} must name a .toml file (the dataset plan to write)")
    if mixture and len(real) < 2:
        raise UserError("--mixture splits the worlds between several targets; give two or more REAL folders")
    if shares and not mixture:
        raise UserError("--shares splits the worlds of a --mixture plan; give --mixture with it")
    if shares and (len(shares) != len(real) or min(shares) <= 0):
        raise UserError(f"--shares takes one positive number per REAL folder ({len(real)}), got "
                        + " ".join(f"{v:g}" for v in shares))
    if mixture and camera_only:
        raise UserError("--mixture flies each target's own envelope and --camera-only keeps the base's: choose one")
    low, high = WORLD_SIZE_RANGE_M
    if world_size is not None and not low <= world_size <= high:
        raise UserError(f"--world-size {world_size:g} must be between {low:g} and {high:g} metres (the generator's "
                        f"smallest world and the largest measured)")
    if world_size is not None and camera_only:
        raise UserError("--camera-only keeps the base plan's worlds; --world-size would change them: choose one")
    landscape_mix = parse_landscapes(landscapes) if landscapes else None
    weather_world = weather_settings(weather) if weather else None
    base_raw = load_toml(base) if base else None
    if base_raw is not None:
        parse_plan(base_raw, f"plan {base}")            # a broken base is refused before any work
    for folder in real:
        open_target(folder)
    if sfm:
        run_sfm_where_missing(real, log)
    target = measure_target(real, log)
    stem = out_path.stem.lower().replace("_", "-")
    if mixture:
        labels = target_labels(real)
        each = {label: measure_target([folder], log) for label, folder in zip(labels, real)}
        plan = mixture_plan(list(each.items()), target, base_raw, resolution, name or stem, match_brightness, shares)
    else:
        plan = matched_plan(target, base_raw, resolution, name or stem, camera_only, match_brightness)
    size = {"size_m": float(world_size)} if world_size is not None else world_size_setting(target, base_raw)
    world = {} if camera_only else {**MATCHED_WORLD, **size}
    world = {**world, **(landscape_mix or {}), **(weather_world or {})}
    if world:
        plan = with_landscapes(plan, world)
    parse_plan(plan, f"the plan for {out}")            # what is written must be a valid plan
    header = [f"A dataset plan matched to {', '.join(real)} by `scenegen match-real` (eval/match/):",
              *import_commands(real),
              "  scenegen match-real " + " ".join(real) + (" --sfm" if sfm else "") + f" --out {out}"
              + (f" --base {base}" if base else "") + (f" --resolution {resolution}" if resolution else "")
              + (" --camera-only" if camera_only else "") + (" --match-brightness" if match_brightness else "")
              + (" --mixture" if mixture else "")
              + (" --shares " + " ".join(f"{v:g}" for v in shares) if shares else "")
              + (" --landscapes " + " ".join(landscapes) if landscapes else "")
              + (f" --weather {weather}" if weather else "") + (f" --world-size {world_size:g}" if world_size else ""),
              f"The target: {target['frames']} frames, {target['width']}x{target['height']}, horizontal field of view "
              f"{target['hfov_deg']:.1f} deg; (5th / 50th / 95th percentile)"]
    for key, label in KEYS:
        if target.get(key):
            header.append(f"  {label}: " + " / ".join(f"{v:.1f}" for v in target[key]))
    header += [f"  not measured: {line}" for line in target["not_measured"]]
    if mixture:
        header.append("Each target flies its own envelope in its share of the worlds (groups named after it): "
                      + "; ".join(f"{label}: {block['frames']} frames, pitch " + (" / ".join(
                          f"{v:.1f}" for v in block["pitch_deg"]) + " deg" if block["pitch_deg"] else "not measured")
                          for label, block in each.items()))
    header += [f"Its own envelope beside the target's: {out_path.stem}.match.json (and match.json, the latest match "
               f"in this folder), {out_path.stem}.match.png."]
    write_plan(out_path, plan, header)
    doc = {"target": target, "plan": str(out_path), "base": base or None}
    if worlds > 0:
        doc["synthetic"] = measure_plan(out_path, worlds, log=log, gt_positions=target.get("gt_position_histogram"))
    if mixture:     # each target beside the worlds flown for it
        doc["targets"] = {label: {"target": block} for label, block in each.items()}
        for label, block in each.items():
            if worlds > 0:
                doc["targets"][label]["synthetic"] = measure_plan(
                    out_path, worlds, log=log, gt_positions=block.get("gt_position_histogram"),
                    group_prefix=f"{label}-")
    for path in (out_path.with_name(f"{out_path.stem}.match.json"), out_path.with_name("match.json")):
        atomic_write_json(path, doc)
    match_figure(doc, out_path.with_name(f"{out_path.stem}.match.png"))
    return doc


def run(args) -> int:
    if args.worlds < 0:
        raise UserError(f"--worlds must be 0 or more, got {args.worlds}")
    doc = match_real(args.real, args.out, args.base, args.sfm, args.resolution, args.name, args.worlds,
                     camera_only=args.camera_only, match_brightness=args.match_brightness, mixture=args.mixture,
                     shares=args.shares, landscapes=args.landscapes, weather=args.weather, world_size=args.world_size)
    print(table(doc))
    for label, pair in doc.get("targets", {}).items():
        print(f"\n{label} (its share of the worlds):\n" + table(pair))
    if doc.get("synthetic", {}).get("failed"):
        print(f"{len(doc['synthetic']['failed'])} sampled worlds could not be flown: {doc['synthetic']['failed'][0]}")
    print(f"wrote {args.out}, {Path(args.out).stem}.match.json and .match.png beside it")
    return 0
