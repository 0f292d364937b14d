"""GPS for `scenegen gt-real`: the frames' GPS (read from cameras.json) in local ENU metres and as pose priors; the
robust similarity of a model to that track (RANSAC, then least squares on the frames within GPS_GATE sigmas of
their GPS); and its levelling (``--level ground``), which makes the robust plane of the sparse ground points near the
cameras horizontal and refits scale, heading and position to the GPS east / north. Why: eval/gt_real.py."""

from __future__ import annotations

import math

import numpy as np

from eval.geo import (
    apply_similarity,
    chain_similarity,
    fit_horizontal_similarity,
    fit_plane_robust,
    fit_similarity,
    fit_similarity_robust,
    geodetic_to_enu,
    rotation_about,
    rotation_between,
)
from eval.gt_real_options import GtRealOptions
from render.sequence import FrameRecord, Sequence

GPS_GATE = math.sqrt(16.266)        # sigmas (per axis, whitened): the 99.9 % radius of 3-D Gaussian GPS noise
GROUND_RADIUS_M = 100.0             # ground plane from points within this horizontal distance of a camera
GROUND_THRESHOLD_M = 2.0            # a point within this distance of the plane is on the ground
MIN_GROUND_POINTS = 50
MAX_LEVEL_TILT_DEG = 60.0           # a ground plane tilted more than this from GPS up is not trusted
LEVEL_MAX_WORSENING = 1.25          # levelling may not make the east / north GPS residual worse than this factor


def frame_gps(record: FrameRecord) -> tuple[float, float, float] | None:
    """(lat, lon, alt) of a frame record, or None."""
    gps = record.extra.get("gps")
    if gps is None:
        return None
    if isinstance(gps, dict):
        try:
            return float(gps["latitude"]), float(gps["longitude"]), float(gps.get("altitude", 0.0))
        except (KeyError, TypeError, ValueError):
            return None
    if isinstance(gps, (list, tuple)) and len(gps) >= 2:
        return float(gps[0]), float(gps[1]), float(gps[2]) if len(gps) > 2 else 0.0
    return None


def sequence_gps(seq: Sequence) -> dict[int, tuple[float, float, float]]:
    """Frame index -> (lat, lon, alt) for the frames that carry GPS."""
    return {f.index: g for f in seq.frames if (g := frame_gps(f)) is not None}


def gps_to_enu(gps: dict[int, tuple], reference: tuple | None = None) -> tuple[dict[int, np.ndarray], list[float]]:
    """Frame index -> ENU metres around reference (default: the GPS of the lowest frame index); and the reference."""
    order = sorted(gps)
    ref = list(reference or gps[order[0]])
    lat, lon, alt = (np.array([gps[i][k] for i in order]) for k in range(3))
    return dict(zip(order, geodetic_to_enu(lat, lon, alt, ref=tuple(ref)))), ref


def _spread(points: np.ndarray) -> float:
    """Largest distance of a point from the centroid (metres): under 1 m the camera hardly moved."""
    return float(np.linalg.norm(points - points.mean(0), axis=1).max())


def gps_priors(seq: Sequence, opts: GtRealOptions, reference: tuple | None = None) -> dict[str, np.ndarray] | None:
    """Image name -> ENU position around reference (default: the GPS of the lowest frame index, as the alignment's);
    None without enough GPS or spread."""
    gps = sequence_gps(seq)
    if len(gps) < max(opts.min_gps_frames, 3):
        return None
    enu, _ = gps_to_enu(gps, reference)
    if _spread(np.stack(list(enu.values()))) < 1.0:
        return None
    by_index = {f.index: f.rgb for f in seq.frames}
    return {by_index[i]: p for i, p in enu.items()}


def gps_sigma(opts: GtRealOptions) -> np.ndarray:
    """Per-axis GPS standard deviation (east, north, up), metres."""
    return np.array([opts.gps_sigma_horizontal, opts.gps_sigma_horizontal, opts.gps_sigma_vertical])


def _rng_seed(opts: GtRealOptions) -> int | None:
    """numpy seed from --seed (None: unseeded)."""
    return opts.seed if opts.seed >= 0 else None


def residual_stats(pred: np.ndarray, enu: np.ndarray) -> dict:
    """RMS / max / horizontal / vertical residual (metres) of camera centres against ENU."""
    d = pred - enu
    norm = np.linalg.norm(d, axis=1)
    return {"residual_rms_m": float(np.sqrt(np.mean(norm ** 2))), "residual_max_m": float(norm.max()),
            "residual_horizontal_rms_m": float(np.sqrt(np.mean(np.sum(d[:, :2] ** 2, axis=1)))),
            "residual_vertical_rms_m": float(np.sqrt(np.mean(d[:, 2] ** 2)))}


def gps_consistent(pred: np.ndarray, enu: np.ndarray, opts: GtRealOptions, inliers: np.ndarray | None = None):
    """(mask of the frames within GPS_GATE sigmas of their GPS, (horizontal, altitude) sigma used). Each sigma is
    the given one or, where the residuals of the inliers (default: all frames) spread wider, that spread
    (robust: from their median): consumer GPS can be worse than assumed (caliterra: about 9 m east / north and
    an altimeter drifting 110 m through the flight), and then a fixed gate would reject good frames, while a
    model registered tens of metres away from its GPS stays out."""
    d = np.asarray(pred, float) - np.asarray(enu, float)
    use = np.ones(len(d), bool) if inliers is None else np.asarray(inliers, bool)
    dz = d[:, 2] - np.median(d[use, 2])
    d_h2 = np.sum(d[:, :2] ** 2, axis=1)
    # median |d|^2 of 2-D Gaussian noise is 2 ln 2 sigma^2; median |dz| of 1-D noise is sigma / 1.4826
    sigma_h = max(opts.gps_sigma_horizontal, math.sqrt(float(np.median(d_h2[use])) / (2.0 * math.log(2.0))))
    sigma_v = max(opts.gps_sigma_vertical, 1.4826 * float(np.median(np.abs(dz[use]))))
    whitened = np.sqrt(d_h2 / sigma_h ** 2 + (dz / sigma_v) ** 2)
    return whitened <= GPS_GATE, (sigma_h, sigma_v)


def _refine(fit, src: np.ndarray, enu: np.ndarray, inliers: np.ndarray, opts: GtRealOptions):
    """fit(src, enu) -> (s, R, t) on the inliers, re-gated by gps_consistent (sigmas from the inliers), until the
    inliers stop changing; (similarity, inliers)."""
    model = fit(src[inliers], enu[inliers])
    for _ in range(20):
        new = gps_consistent(apply_similarity(model, src), enu, opts, inliers)[0]
        if new.sum() < 3 or np.array_equal(new, inliers):
            break
        inliers = new
        model = fit(src[inliers], enu[inliers])
    return model, inliers


def _horizontal_rms(similarity, src: np.ndarray, enu: np.ndarray) -> float:
    """RMS east / north distance (metres) of the mapped src from enu."""
    return float(np.sqrt(np.mean(np.sum((apply_similarity(similarity, src) - enu)[:, :2] ** 2, axis=1))))


def _fit_3d(src: np.ndarray, enu: np.ndarray, opts: GtRealOptions):
    """Robust similarity src -> enu: RANSAC at the given sigmas, then least squares on the frames gps_consistent
    keeps; (similarity, inlier mask)."""
    inliers = fit_similarity_robust(src, enu, GPS_GATE, gps_sigma(opts), _rng_seed(opts))[3]
    return _refine(fit_similarity, src, enu, inliers, opts)


def gps_alignment(centres: dict[int, np.ndarray], gps: dict[int, tuple], min_frames: int,
                  opts: GtRealOptions | None = None, reference: tuple | None = None):
    """Similarity SfM -> ENU from camera centres with GPS that ignores GPS outliers (see gps_consistent):
    RANSAC, then least squares on the consistent frames; (s, R, t, info) or None when too few/degenerate."""
    opts = opts or GtRealOptions()
    common = sorted(i for i in centres if i in gps)
    if len(common) < max(min_frames, 3):
        return None
    enu_by, ref = gps_to_enu(gps, reference)
    enu = np.stack([enu_by[i] for i in common])
    src = np.stack([centres[i] for i in common])
    if _spread(enu) < 1.0:   # the camera hardly moved: no scale
        return None
    (s, R, t), inliers = _fit_3d(src, enu, opts)
    pred = apply_similarity((s, R, t), src)
    info = {"frames": len(common), "inlier_frames": int(inliers.sum()), "scale": s,
            **residual_stats(pred[inliers], enu[inliers]),
            "residual_rms_all_m": float(np.sqrt(np.mean(np.sum((pred - enu) ** 2, axis=1)))),
            "outliers": [common[k] for k in np.flatnonzero(~inliers)], "reference_lat_lon_alt": ref}
    return s, R, t, info


def _horizontal_near(points: np.ndarray, centres: np.ndarray, radius: float) -> np.ndarray:
    """(N,) mask of points within radius (horizontally) of at least one of the centres."""
    near = np.zeros(len(points), bool)
    for c in centres:
        near |= np.hypot(points[:, 0] - c[0], points[:, 1] - c[1]) <= radius
    return near


def ground_plane(points: np.ndarray, centres: np.ndarray, seed: int | None) -> dict | None:
    """Robust plane of the sparse points near the cameras (metric, roughly Z-up world), its normal towards the
    cameras; None if too few points."""
    near = points[_horizontal_near(points, centres, GROUND_RADIUS_M)]
    fit = fit_plane_robust(near, GROUND_THRESHOLD_M, seed=seed)
    if fit is None or fit[2].sum() < MIN_GROUND_POINTS:
        return None
    normal, centre, inliers = fit
    normal = normal if np.median((centres - centre) @ normal) >= 0 else -normal
    return {"normal_in_gps_world": [float(v) for v in normal],
            "tilt_from_gps_up_deg": math.degrees(math.acos(float(np.clip(normal[2], -1.0, 1.0)))),
            "points": len(near), "inlier_fraction": float(inliers.mean())}


def level_to_ground(similarity, inliers: np.ndarray, points: np.ndarray, src: np.ndarray, enu: np.ndarray,
                    opts: GtRealOptions):
    """The GPS similarity (model -> ENU), levelled where opts.level is "ground" and the ground plane is trusted:
    turned about the camera centroid so the plane is horizontal, then scale, heading and position refitted to
    the GPS east / north (and mean altitude) of the consistent cameras (src: model centres, enu: their GPS).
    Not levelled when that makes the east / north fit more than LEVEL_MAX_WORSENING worse than GPS up does.
    ((s, R, t), inliers, ground-plane record)."""
    world_cams = apply_similarity(similarity, src[inliers])
    plane = ground_plane(apply_similarity(similarity, points), world_cams, _rng_seed(opts))
    if plane is None:
        return similarity, inliers, {"levelled": False, "reason": "too few ground points for a plane"}
    if opts.level != "ground":
        return similarity, inliers, {**plane, "levelled": False, "reason": "--level gps"}
    if plane["tilt_from_gps_up_deg"] > MAX_LEVEL_TILT_DEG:
        return similarity, inliers, {**plane, "levelled": False,
                                     "reason": f"ground plane more than {MAX_LEVEL_TILT_DEG:g} deg from GPS up"}
    turn = rotation_between(plane["normal_in_gps_world"], [0.0, 0.0, 1.0])
    level = chain_similarity(similarity, rotation_about(turn, world_cams.mean(0)))
    levelled, level_inliers = _refine(
        lambda a, b: chain_similarity(level, fit_horizontal_similarity(apply_similarity(level, a), b)),
        src, enu, inliers, opts)
    rms_level = _horizontal_rms(levelled, src[level_inliers], enu[level_inliers])
    rms_gps = _horizontal_rms(similarity, src[level_inliers], enu[level_inliers])
    record = {**plane, "horizontal_rms_levelled_m": rms_level, "horizontal_rms_gps_up_m": rms_gps}
    if rms_level > LEVEL_MAX_WORSENING * rms_gps:
        return similarity, inliers, {**record, "levelled": False,
                                     "reason": "levelling worsens the east / north fit to GPS"}
    return levelled, level_inliers, {**record, "levelled": True}


def align_to_gps(centres: dict, enu: dict, points: np.ndarray, opts: GtRealOptions):
    """Model -> written world from camera centres and their ENU GPS (dicts; keys in both count; points: model
    coordinates, for the ground plane): the robust similarity, levelled (level_to_ground).
    ((s, R, t), keys of the GPS-consistent frames, ground-plane record)."""
    keys = sorted(k for k in centres if k in enu)
    src, dst = np.stack([centres[k] for k in keys]), np.stack([enu[k] for k in keys])
    similarity, inliers, ground = level_to_ground(*_fit_3d(src, dst, opts), points, src, dst, opts)
    return similarity, {k for k, ok in zip(keys, inliers) if ok}, ground


def world_similarity(centres: dict, gps: dict, xyz: np.ndarray, opts: GtRealOptions, reference: tuple | None):
    """Model -> written world (ENU around reference): GPS-aligned (gps_alignment) and levelled (level_to_ground);
    ((s, R, t), GPS record, ground-plane record), or the identity and None, None without (enough) GPS."""
    align = gps_alignment(centres, gps, opts.min_gps_frames, opts, reference)
    if align is None:
        return (1.0, np.eye(3), np.zeros(3)), None, None
    info = align[3]
    enu_by, _ = gps_to_enu(gps, info["reference_lat_lon_alt"])
    keys = sorted(i for i in centres if i in gps)
    src, dst = np.stack([centres[i] for i in keys]), np.stack([enu_by[i] for i in keys])
    inliers = np.array([i not in info["outliers"] for i in keys])
    similarity, inliers, ground = level_to_ground(align[:3], inliers, xyz, src, dst, opts)
    info["outliers"] = [i for i, ok in zip(keys, inliers) if not ok]
    info["inlier_frames"] = int(inliers.sum())
    info["scale_before_levelling"], info["scale"] = info["scale"], float(similarity[0])
    sigmas = gps_consistent(apply_similarity(similarity, src), dst, opts, inliers)[1]
    info["horizontal_sigma_used_m"], info["altitude_sigma_used_m"] = sigmas
    return similarity, info, ground

