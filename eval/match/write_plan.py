"""A dataset plan (scenegen/dataset/plan.py) for a measured target: its [render] camera (aspect, field of view,
maximum depth) and [flight] envelopes (height above ground, pitch, bank, speed) follow the target block; the groups,
seeds and split come from a base plan (--base) or from the defaults below (every scene kind with every
trajectory kind, as plans/domain_gap.toml).

Speeds follow the target only where its frames are video (at most VIDEO_INTERVAL_S apart); a photo survey keeps
the base plan's speeds. How envelopes become flight settings (scenegen/trajectories/config.py): forward flights
and flyovers fly a fixed pitch drawn from the target's 5th-95th percentile range at an altitude drawn from its
height range; an orbit looks at a point near the point of interest, so its pitch is atan(altitude / distance):
the radius and the aim offset are chosen so that the distances span what the pitch range needs at the median
height. Flights that the target's heights cannot carry over tall rooftops climb over them (climb_to_clear).
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

from scenegen.atomic import atomic_write_text
from scenegen.errors import UserError

DEFAULT_GROUPS = [{"scene": s, "trajectory": t, "count": c} for s in ("rural", "urban")
                  for t, c in (("orbit", 30), ("forward", 30), ("flyover", 20))]
DEFAULT_PLAN = {"seeds": [1000, 1200], "frames": 12, "render": {"resolution": "192x96", "samples": 8},
                "split": {"train": 0.9, "val": 0.1}, "groups": DEFAULT_GROUPS}
MULTIPLE = 32                       # the network's input sides are multiples of 32
MAX_ORBIT_RADIUS_M = 140.0          # worlds are 600 m across and orbits keep 40 m from the edge
MAX_LOOK_OFFSET_M = 120.0
SPEED_RANGE_MPS = (2.0, 20.0)
MIN_BANK_DEG = 1.0                  # a target this level flies level (the gimbal jitter stays)
MAX_BANK_DEG = 30.0
# Speeds are matched only for video-like targets: a photo survey's frames lie seconds apart, and its speed says
# nothing about the spacing of a 10 fps synthetic flight's frames (the trainer picks the frame offset itself).
VIDEO_INTERVAL_S = 0.5


def training_size(aspect: float, max_pixels: int) -> str:
    """The largest WxH with both sides multiples of 32 (at least 64), at most max_pixels, within 2 % of aspect."""
    best = None
    for h in range(2 * MULTIPLE, 4096 + 1, MULTIPLE):
        w = round(aspect * h / MULTIPLE) * MULTIPLE
        if w < 2 * MULTIPLE or abs(w / h - aspect) > 0.02 * aspect or w * h > max_pixels:
            continue
        if best is None or w * h > best[0] * best[1]:
            best = (w, h)
    if best is None:
        raise UserError(f"no training size of aspect {aspect:.3f} with sides that are multiples of {MULTIPLE} fits "
                        f"{max_pixels} pixels; give --resolution WxH")
    return f"{best[0]}x{best[1]}"


def _pixels(resolution: str) -> int:
    w, h = (int(v) for v in resolution.lower().split("x"))
    return w * h


def _rounded(values) -> list[float]:
    return [round(float(v), 1) for v in values]


def nice_max_depth(target: dict) -> float:
    """The maximum depth to render: the target ground truth's own maximum (SfM: 1 km), else its 99th percentile
    rounded up to 100 m."""
    if target.get("depth_max_m"):
        return float(target["depth_max_m"])
    if target.get("depth_p99_m"):
        return float(max(100.0, math.ceil(target["depth_p99_m"] / 100.0) * 100.0))
    return 100.0


def flight_envelope(target: dict) -> dict:
    """[flight] settings for the target's height, pitch, bank and speed ranges (only what was measured)."""
    flight = {}
    if target.get("height_m") and target.get("pitch_deg"):
        h5, h50, h95 = target["height_m"]
        p5, _, p95 = target["pitch_deg"]
        union = target.get("envelope_union")       # several targets: cover every one's range
        if union:
            (h5, h95), (p5, p95) = union["height_m"], union["pitch_deg"]
        p5, p95 = (min(max(p, 1.0), 90.0) for p in (p5, p95))
        heights = _rounded([max(h5, 5.0), max(h95, h5 + 1.0)])
        # The range, drawn uniformly. The target's spread (match.json's pitch_quantiles_deg, which a [flight] table
        # takes as it is) matched the lewis photos' sky but taught no better depth (BENCHMARKS.md, "the photos' sky
        # against the plans'": 0.862 against 0.871 on lewis, 3 seeds), so it is not the default.
        pitches = _rounded([p5, max(p95, p5)])
        flight.update(forward_altitude_m=heights, forward_pitch_deg=pitches, flyover_altitude_m=heights,
                      flyover_pitch_deg=pitches, orbit_altitude_m=heights,
                      flyover_altitude_variation_m=[0.0, round(min(8.0, (h95 - h5) / 4.0), 1)],
                      climb_to_clear=True)       # over rooftops taller than the target's heights allow
        near = h50 / math.tan(math.radians(max(p95, 1.0)))          # the steepest views
        far = h50 / math.tan(math.radians(max(p5, 1.0)))            # the shallowest
        radius = _rounded([min(max(near, 10.0), MAX_ORBIT_RADIUS_M),
                           min(max((near + far) / 2.0, near, 10.0), MAX_ORBIT_RADIUS_M)])
        radius[1] = max(radius[1], radius[0])
        flight.update(orbit_radius_m=radius,
                      orbit_look_offset_m=[0.0, round(min(max(far - radius[1], 0.0), MAX_LOOK_OFFSET_M), 1)])
    if target.get("bank_deg"):       # the photos' bank about the optical axis, 5th-95th percentile
        b5, _, b95 = target["bank_deg"]
        if max(abs(b5), abs(b95)) >= MIN_BANK_DEG:
            flight["roll_deg"] = _rounded([max(b5, -MAX_BANK_DEG), min(max(b95, b5), MAX_BANK_DEG)])
    interval = (target.get("frame_interval_s") or [None, None, None])[1]
    if target.get("speed_mps") and interval is not None and interval <= VIDEO_INTERVAL_S:
        s5, _, s95 = (min(max(s, SPEED_RANGE_MPS[0]), SPEED_RANGE_MPS[1]) for s in target["speed_mps"])
        speeds = _rounded([s5, max(s95, s5)])
        flight.update(forward_speed_mps=speeds, flyover_speed_mps=speeds, orbit_speed_mps=speeds)
    return flight


def metering_lightness(target: dict) -> float:
    """The photos' mean CIE L*, to meter the target's frames to (--match-brightness)."""
    if not (target.get("colour") or {}).get("mean_L"):
        raise UserError("--match-brightness: the brightness of the photos could not be measured")
    return round(float(target["colour"]["mean_L"]), 1)


def matched_plan(target: dict, base: dict | None = None, resolution: str = "", name: str = "",
                 camera_only: bool = False, match_brightness: bool = False) -> dict:
    """The plan document (a TOML-ready dict) for the target, keeping base's groups, seeds, frames and split
    (camera_only: and its flights: only the camera and the depth range follow the target; match_brightness: every
    frame is metered to the target's mean L*)."""
    base = dict(base or DEFAULT_PLAN)
    render = dict(base.get("render", {}))
    size = resolution or training_size(target["aspect"], _pixels(render.get("resolution", "192x96")))
    hfov = target.get("hfov_range_deg") or target["hfov_deg"]      # a range: each world draws its own camera
    render.update(resolution=size, hfov_deg=[round(float(v), 2) for v in hfov] if isinstance(hfov, list)
                  else round(float(hfov), 2), max_depth=nice_max_depth(target))
    for key in ("focal_mm", "sensor_mm", "camera", "flight_preset"):   # the measured camera and envelope decide
        render.pop(key, None)
    if match_brightness:
        render["metering_lightness"] = metering_lightness(target)
    if target.get("distortion"):
        d = target["distortion"]
        render["distortion"] = [float(d[k]) for k in ("k1", "k2", "p1", "p2")] if isinstance(d, dict) else list(d)
    plan = {k: v for k, v in base.items() if k not in ("render", "flight", "name")}
    plan = {"name": name or base.get("name", "matched"), **plan, "render": render}
    flight = dict(base.get("flight", {}))
    if not camera_only:
        flight.update(flight_envelope(target))
    if flight:
        plan["flight"] = flight
    for group in plan.get("groups", []):    # a group's own envelope would undo the match
        group.pop("flight", None)
    return plan


def shared_out(count: int, shares: list[float]) -> list[int]:
    """count split in proportion to shares, whole numbers that add up to count (largest remainder; ties go to the
    earlier share)."""
    ideal = [count * s / sum(shares) for s in shares]
    out = [math.floor(v) for v in ideal]
    by_remainder = sorted(range(len(shares)), key=lambda k: (-(ideal[k] - out[k]), k))
    for k in by_remainder[:count - sum(out)]:
        out[k] += 1
    return out


def mixture_plan(targets: list[tuple[str, dict]], pooled: dict, base: dict | None = None, resolution: str = "",
                 name: str = "", match_brightness: bool = False, shares: list[float] | None = None) -> dict:
    """One plan for several targets, each flown with its own envelope: the camera and depth range follow the pooled
    target (a field-of-view range covering every one), and each of the base's groups is split between the targets
    (its count shared out by shares, equal by default) as groups named "<label>-<group>" that carry that target's
    [flight] envelope. A single envelope over the union of oblique and nadir targets flies most worlds between
    them, at pitches neither target has (issue 15: such a model drew a ramp on nadir photos). match_brightness:
    each target's groups are metered to that target's photos (a group's render table), not to the union, whose
    brightness is two sites' (BENCHMARKS.md: one brightness for both sites moves every realism figure the wrong way)."""
    shares = shares or [1.0] * len(targets)
    if len(shares) != len(targets) or min(shares) <= 0:
        raise UserError(f"--shares takes one positive number per target ({len(targets)}), got {shares}")
    plan = matched_plan(pooled, base, resolution, name, camera_only=True)
    counts = [shared_out(group["count"], shares) for group in plan["groups"]]
    groups, renamed = [], {}
    for k, (label, target) in enumerate(targets):
        envelope = flight_envelope(target)
        tone = {"metering_lightness": metering_lightness(target)} if match_brightness else {}
        for group, split in zip(plan["groups"], counts):
            if split[k]:
                own = group.get("name", f"{group['scene']}-{group['trajectory']}")
                render = {**group.get("render", {}), **tone}
                groups.append({**group, "name": f"{label}-{own}", "count": split[k], "flight": envelope,
                               **({"render": render} if render else {})})
                renamed.setdefault(own, []).append(f"{label}-{own}")
    plan["groups"] = groups
    if "variants" in plan:                       # a variant of a base group covers that group's every share
        plan["variants"] = [{**v, "of": [new for old in v["of"] for new in renamed.get(old, [old])]} if "of" in v
                            else v for v in plan["variants"]]
    return plan


def parse_landscapes(items: list[str]) -> dict[str, float]:
    """``NAME=SHARE`` items (--landscapes parkland=0.45 forest=0.15 ...) as the [world] probabilities of the rural
    landscapes; arable farmland takes what they leave."""
    from scenegen.worlds.fields import LANDSCAPES

    drawn = [name for name in LANDSCAPES if name != "arable"]
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            share = float(value) if sep else float("nan")
        except ValueError:
            share = float("nan")
        if name not in drawn or not 0.0 <= share <= 1.0:
            raise UserError(f"--landscapes {item!r}: give NAME=SHARE with NAME one of {', '.join(drawn)} and SHARE "
                            f"between 0 and 1 (arable land takes what the others leave)")
        out[name] = share
    if sum(out.values()) > 1.0 + 1e-9:
        raise UserError(f"--landscapes: the shares add up to {sum(out.values()):g}, more than 1")
    return {f"{name}_probability": out.get(name, 0.0) for name in drawn}


def with_landscapes(plan: dict, probabilities: dict[str, float]) -> dict:
    """The plan with these [world] settings over its own: the rural landscapes' probabilities (parse_landscapes names
    every landscape, so that none keeps the generator's default share) or a weather's (weather_settings)."""
    return {**plan, "world": {**plan.get("world", {}), **probabilities}}


# The [world] settings of each weather a survey was flown in (scenegen.worlds.environment draws every random number
# whatever the branch, so a world keeps its land and flight under any of them). A clear day has haze at a distance,
# but little: the WMO's "clear" visibility of 20-50 km is a haze distance (Koschmieder: visibility = 3.912 x the 1/e
# distance) of 5-13 km, against the generator's 1.5-6 km (a hazy day). The lewis photos' own colour by distance
# (bench/haze_profile.py on their SfM depth; BENCHMARKS.md, "Aerial perspective") lies between our worlds without
# haze and with the generator's.
CLEAR_DAY_HAZE_DISTANCE_M = [5000.0, 13000.0]
WEATHER = {
    "clear": {"overcast_probability": 0.0, "rain_probability": 0.0, "haze_probability": 1.0,
              "haze_distance_m": CLEAR_DAY_HAZE_DISTANCE_M},
    "overcast": {"overcast_probability": 1.0, "rain_probability": 0.0},
    "rain": {"rain_probability": 1.0},
}


# The [world] settings every matched plan's worlds get (not --camera-only's, which keeps the base's worlds): woods in
# leaf as the air sees them, a lower canopy under the crowns instead of their dark floor in the gaps (canopy_fill;
# on the lewis flights FWD -0.02 on every paired draw of two protocols; BENCHMARKS.md, "A wood's lower canopy").
MATCHED_WORLD = {"canopy_fill": True}

# The side of a matched plan's worlds. The detailed land (fields, woods, buildings) must reach as far as the photos
# see, or the network learns that far land is the smooth horizon ring beyond the world and reads the photos' textured
# far land as near (BENCHMARKS.md "Where the synthetic models fail on lewis: the far land": the 600 m worlds' models
# put all of lewis beyond 300 m 16-31 % too near; 1,200 m worlds lifted lewis from 0.868 to 0.894 +- 0.011). The
# photos' reach over the ground is their 95th-percentile depth times the cosine of their median pitch, on either side
# of the world's centre; at least the generator's own size, at most the largest size measured (1,200 m: rural worlds
# of 5-8 M triangles that build in 8-16 s, urban 1.3 M in 3 s).
MAX_MATCHED_WORLD_M = 1200.0
# What `match-real --world-size` may ask for instead: from the generator's smallest world to the largest measured
# (1,600 m: on lewis 0.934 +- 0.011 against the 1,200 m worlds' 0.916 +- 0.010 on the well-triangulated points, six
# seeds, for 2.4x the pool's render time and 13 GB on 2 workers; BENCHMARKS.md "six seeds of the world sizes").
WORLD_SIZE_RANGE_M = (400.0, 1600.0)


def matched_world_size(target: dict, default_m: float) -> float:
    """The [world] size_m for a target's worlds: twice the photos' far reach over the ground, rounded up to 100 m,
    within [default_m, MAX_MATCHED_WORLD_M]; default_m where the depth or pitch was not measured."""
    if not (target.get("depth_m") and target.get("pitch_deg")):
        return default_m
    reach = float(target["depth_m"][2]) * math.cos(math.radians(min(max(float(target["pitch_deg"][1]), 0.0), 90.0)))
    size = math.ceil(2.0 * reach / 100.0) * 100.0
    return float(min(max(size, default_m), max(MAX_MATCHED_WORLD_M, default_m)))


def world_size_setting(target: dict, base: dict | None) -> dict[str, float]:
    """{"size_m": ...} where the target's worlds must be larger than the base plan's (or the generator's default),
    else {}: a plan for nadir photos keeps its worlds."""
    from scenegen.worlds.config import WorldConfig

    own = float((base or {}).get("world", {}).get("size_m", WorldConfig().size_m))
    size = matched_world_size(target, own)
    return {"size_m": size} if size > own else {}


def weather_settings(weather: str) -> dict[str, object]:
    """The [world] settings that put every world under the weather the photos were taken in (one of WEATHER), instead
    of the generator's mix of a quarter overcast and a tenth in rain under a hazy sky, which a one-day survey never
    shows."""
    if weather not in WEATHER:
        raise UserError(f"--weather {weather} is not one of {', '.join(WEATHER)}")
    return copy.deepcopy(WEATHER[weather])         # a plan built from it must not change WEATHER


def write_plan(path: str | Path, plan: dict, header: list[str]) -> Path:
    """The plan as TOML (tomli-w) under a header of comment lines, written atomically."""
    import tomli_w

    text = "".join(f"# {line}\n" if line else "#\n" for line in header) + "\n" + tomli_w.dumps(plan)
    path = Path(path)
    atomic_write_text(path, text)
    return path
