"""Sparse ground-truth depth for a real sequence from structure from motion (pycolmap).

SIFT features, sequential or exhaustive matching, incremental mapping with the sequence's intrinsics
held fixed. Where the frames carry GPS:

- their positions (local ENU metres) go into the database as pose priors, and the mapper's global bundle
  adjustments hold the cameras to them (covariance-weighted, Cauchy beyond the 95 % radius:
  ``--gps-sigma-horizontal`` / ``--gps-sigma-vertical``), so the model is metric and in ENU while it is built;
- every model is checked against the GPS track (a robust similarity fit; a frame more than GPS_GATE sigmas
  from its GPS is inconsistent). Over flat land an initial image pair can seed a folded model (on the 42
  lewis photos with exhaustive matching, COLMAP's own choice and two of the eight pairs with most matches did,
  likely the two-fold ambiguity of a homography-dominated pair); then the model is rebuilt from the next
  initial pair (``--init-attempts``) and the most consistent one kept;
- the kept model is aligned to ENU by that robust fit, and frames still inconsistent with their GPS get
  no ground truth (listed in gt_real.json "gps" "outliers");
- then levelled (``--level ground``, the default): the robust plane of the sparse ground points near the
  cameras is made horizontal and scale, heading and position are refitted to the GPS east/north only. Camera
  GPS altitude is poor (metres to tens of metres, drifting through a flight) while parkland, meadows and
  a riding ring seen from 50-100 m are level to a degree or two; ``--level gps`` keeps GPS up instead.

Every kept 3-D point (long enough track, small enough reprojection error) is projected into each frame
that observed it, as a sparse planar depth image plus mask. Results go into the sequence folder (depth/,
mask/, poses in cameras.json, transforms.json, statistics in gt_real.json) only once everything has
succeeded. The written world is right-handed, Z up, metres, x east and y north where there is GPS.

Determinism: every random choice is seeded from ``--seed`` (pycolmap's global generator, the RANSAC of
geometric verification, initialisation, registration, triangulation and prior alignment, and the robust
fits here). With ``--num-threads 1`` (the default) two runs on the same folder give bit-identical frames,
poses, depth and statistics. With more threads (``-1``: all cores) runs register the same frames from the
same initial pair and write the same depth values, but poses and statistics differ in the 13th digit
(threads change the order of floating-point sums), so results compared across runs want 1 thread.

GPS per frame is read from the frame record of cameras.json: ``"gps": {"latitude", "longitude",
"altitude"}`` (degrees, degrees, metres) or ``"gps": [lat, lon, alt]``.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from eval.geo import (
    chain_similarity,
    fit_horizontal_similarity,
    fit_plane_robust,
    fit_similarity,
    fit_similarity_robust,
    geodetic_to_enu,
    rotation_about,
    rotation_between,
    transform_pose,
)
from eval.sparse_depth import project_points, splat_sparse_depth
from render.exr import write_depth_exr
from render.images import write_png
from render.sequence import (
    FrameRecord,
    Sequence,
    frame_name,
    read_sequence,
    transforms_json,
)
from scenegen.atomic import atomic_write_json
from scenegen.camera import invert_pose
from scenegen.errors import UserError

STATS_FILE = "gt_real.json"
# Real oblique drone views see far beyond the 100 m of synthetic ground truth; SfM points are kept to
# 1 km (evaluation reads this maximum from cameras.json).
DEFAULT_METRIC_MAX_DEPTH = 1000.0
CHI2_3DOF_95 = 7.815                # 95 % quantile of chi-square with 3 degrees of freedom
GPS_GATE = math.sqrt(16.266)        # sigmas (per axis, whitened): the 99.9 % radius of 3-D Gaussian GPS noise
# Initial-pair thresholds tried in turn (inliers, median triangulation angle in degrees): COLMAP's own
# relaxations of init_min_num_inliers / init_min_tri_angle.
INIT_THRESHOLDS = ((100, 16.0), (50, 8.0), (25, 4.0))
INIT_CANDIDATE_PAIRS = 30           # initial pairs are sought among the pairs with the most inlier matches
GOOD_COVERAGE = 0.9                 # a model that registers this share of the frames, all consistent, is kept
GROUND_RADIUS_M = 100.0             # ground plane from points within this horizontal distance of a camera
GROUND_THRESHOLD_M = 2.0            # a point within this distance of the plane is on the ground
MIN_GROUND_POINTS = 50
MAX_LEVEL_TILT_DEG = 60.0           # a ground plane tilted more than this from GPS up is not trusted
LEVEL_MAX_WORSENING = 1.25          # levelling may not make the east / north GPS residual worse than this factor
HEIGHT_RADIUS_M = 40.0              # camera height above the 10th-percentile point within this radius
MIN_PAIR_DISTANCE_SIGMAS = 4.0      # GPS/SfM distance ratios over pairs at least this many sigmas apart


@dataclass
class GtRealOptions:
    """Settings of `scenegen gt-real` (defaults suit a few dozen 1024-px drone photos)."""

    matching: str = "sequential"        # or "exhaustive" (all pairs; slower, more robust on short sets)
    overlap: int = 10                   # sequential matching: neighbours matched on each side
    max_image_size: int = -1            # SIFT on images downscaled to this longest side (-1: full size)
    max_features: int = 8192
    min_track_length: int = 3           # a point seen in fewer frames is dropped
    max_reprojection_error: float = 2.0  # pixels; points with a larger mean error are dropped
    refine_intrinsics: bool = False     # False: the sequence's K is held fixed
    max_depth: float | None = None      # metres; default 1000 m (metric only)
    min_gps_frames: int = 3
    seed: int = 0                       # seeds every random choice; -1: not seeded (runs differ)
    num_threads: int = 1                # 1: runs are identical; more (-1: all cores): faster, see the docstring
    gps_prior: bool = True              # hold the cameras to their GPS positions inside the mapping
    gps_sigma_horizontal: float = 5.0   # metres, one standard deviation of the GPS east / north
    gps_sigma_vertical: float = 10.0    # metres, of the GPS altitude
    init_attempts: int = 3              # models built from different initial pairs while GPS disagrees
    level: str = "ground"               # "ground": the ground plane is horizontal; "gps": GPS up is kept
    by_stretch: bool = False            # each stretch of consecutive frame indices reconstructed on its own
                                        # (eval/gt_real_stretches.py), all in one ENU frame


@dataclass
class FrameGroundTruth:
    index: int
    camera_to_world: np.ndarray
    depth: np.ndarray
    mask: np.ndarray
    n_points: int
    reprojection_error_px: float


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


def _gps_sigma(opts: GtRealOptions) -> np.ndarray:
    """Per-axis GPS standard deviation (east, north, up), metres."""
    return np.array([opts.gps_sigma_horizontal, opts.gps_sigma_horizontal, opts.gps_sigma_vertical])


def _cam_from_world(image) -> np.ndarray:
    """(4, 4) world-to-camera of a pycolmap image (a method in pycolmap 3.11+, a property before)."""
    cfw = image.cam_from_world
    cfw = cfw() if callable(cfw) else cfw
    M = np.eye(4)
    M[:3, :4] = cfw.matrix()
    return M


def _extract_features(seq: Sequence, db: Path, opts: GtRealOptions, log) -> None:
    """SIFT on every frame into the database, one PINHOLE camera with the sequence's K."""
    import pycolmap

    intr = seq.intrinsics
    names = [f.rgb for f in seq.frames]
    reader = pycolmap.ImageReaderOptions()
    reader.camera_model = "PINHOLE"
    # COLMAP puts the pixel origin at the top-left corner: its cx is ours + 0.5.
    reader.camera_params = f"{intr.fx},{intr.fy},{intr.cx + 0.5},{intr.cy + 0.5}"
    extraction = pycolmap.FeatureExtractionOptions()
    extraction.max_image_size = opts.max_image_size
    extraction.num_threads = opts.num_threads
    extraction.sift.max_num_features = opts.max_features
    t0 = time.time()
    pycolmap.extract_features(db, seq.folder, image_names=names, camera_mode=pycolmap.CameraMode.SINGLE,
                              reader_options=reader, extraction_options=extraction, device=pycolmap.Device.cpu)
    log(f"gt-real: SIFT on {len(names)} frames in {time.time() - t0:.1f} s")


def _match_features(db: Path, opts: GtRealOptions, log) -> None:
    """Sequential or exhaustive matching and seeded geometric verification into the database."""
    import pycolmap

    t0 = time.time()
    matching = pycolmap.FeatureMatchingOptions()
    matching.num_threads = opts.num_threads
    verification = pycolmap.TwoViewGeometryOptions()
    verification.ransac.random_seed = opts.seed
    common = {"matching_options": matching, "verification_options": verification, "device": pycolmap.Device.cpu}
    if opts.matching == "exhaustive":
        pycolmap.match_exhaustive(db, **common)
    elif opts.matching == "sequential":
        pairing = pycolmap.SequentialPairingOptions()
        pairing.overlap = opts.overlap
        pycolmap.match_sequential(db, pairing_options=pairing, **common)
    else:
        raise UserError(f"unknown matching {opts.matching!r}; use sequential or exhaustive")
    log(f"gt-real: {opts.matching} matching in {time.time() - t0:.1f} s")


def write_pose_priors(db: Path, priors: dict[str, np.ndarray], opts: GtRealOptions) -> int:
    """Camera-position priors (CARTESIAN, ENU metres, GPS covariance) into the database; how many were written."""
    import pycolmap

    cov = np.diag(_gps_sigma(opts) ** 2)
    written = 0
    with pycolmap.Database.open(db) as database:
        for image in database.read_all_images():
            if image.name not in priors:
                continue
            prior = pycolmap.PosePrior()
            prior.corr_data_id = image.data_id
            prior.position = np.asarray(priors[image.name], float)
            prior.position_covariance = cov
            prior.coordinate_system = pycolmap.PosePriorCoordinateSystem.CARTESIAN
            database.write_pose_prior(prior)
            written += 1
    return written


def _mapping_options(opts: GtRealOptions, use_priors: bool):
    """IncrementalPipelineOptions: seeded, intrinsics fixed unless asked, GPS position priors if given."""
    import pycolmap

    pipeline = pycolmap.IncrementalPipelineOptions()
    pipeline.random_seed = opts.seed
    pipeline.num_threads = opts.num_threads
    pipeline.min_model_size = 3
    if not opts.refine_intrinsics:
        pipeline.ba_refine_focal_length = False
        pipeline.ba_refine_principal_point = False
        pipeline.ba_refine_extra_params = False
        pipeline.mapper.abs_pose_refine_focal_length = False
        pipeline.mapper.abs_pose_refine_extra_params = False
    if use_priors:
        pipeline.use_prior_position = True
        # Cauchy on the covariance-whitened prior residual, from the 95 % radius on: a GPS blunder pulls little.
        pipeline.use_robust_loss_on_prior_position = True
        pipeline.prior_position_loss_scale = math.sqrt(CHI2_3DOF_95)
    return pipeline


def model_gps_check(recon, priors: dict[str, np.ndarray] | None, opts: GtRealOptions) -> dict:
    """How a model agrees with the GPS track: registered frames, those with GPS, and those consistent with
    their GPS after align_to_gps (all registered frames count as consistent without GPS)."""
    centres = {im.name: im.projection_center() for im in recon.images.values() if im.has_pose}
    with_gps = [n for n in centres if priors and n in priors]
    check = {"registered": len(centres), "with_gps": len(with_gps), "consistent": len(centres)}
    if len(with_gps) >= 3:
        points = _kept_points(recon, opts)[1]
        consistent = align_to_gps(centres, priors, points, opts)[1]
        check["consistent"] = len(consistent) + len(centres) - len(with_gps)
    return check


def _rng_seed(opts: GtRealOptions) -> int | None:
    """numpy seed from --seed (None: unseeded)."""
    return opts.seed if opts.seed >= 0 else None


def _initial_pairs(database, cache, pipeline):
    """Candidate initial pairs in COLMAP's order of relaxation: ((id1, id2), mapper options) for every pair
    among the INIT_CANDIDATE_PAIRS with the most inlier matches that passes each INIT_THRESHOLDS in turn."""
    import pycolmap

    pair_ids, geometries = database.read_two_view_geometries()
    ranked = sorted(((len(g.inlier_matches), *pycolmap.pair_id_to_image_pair(p)) for p, g in zip(pair_ids, geometries)),
                    key=lambda r: (-r[0], r[1], r[2]))[:INIT_CANDIDATE_PAIRS]
    probe, tried = pycolmap.IncrementalMapper(cache), set()
    for inliers, angle in INIT_THRESHOLDS:
        level = pipeline.get_mapper()   # a fresh copy (with the prior settings, which todict() leaves out)
        level.init_min_num_inliers, level.init_min_tri_angle = inliers, angle
        for n, a, b in ranked:
            if n < inliers or (a, b) in tried:
                continue
            if probe.estimate_initial_two_view_geometry(level, a, b) is not None:
                tried.add((a, b))
                yield (a, b), level


def _map_from_pair(cache, pipeline, mapper, mapper_options, pair):
    """One model grown from the given initial pair (set in pipeline) by pycolmap's incremental loop, or None."""
    import pycolmap

    pipeline.init_image_id1, pipeline.init_image_id2 = pair
    manager = pycolmap.ReconstructionManager()
    recon = manager.get(manager.add())
    status = pycolmap.IncrementalPipeline(pipeline, cache, manager).reconstruct_sub_model(mapper, mapper_options, recon)
    ok = status == pycolmap.IncrementalPipelineStatus.SUCCESS and recon.num_reg_images() > 0
    if ok:
        recon.update_point_3d_errors()
    mapper.end_reconstruction(not ok)
    return recon if ok else None


def _good_enough(check: dict, n_images: int) -> bool:
    """A model to keep without trying another initial pair: every registered frame consistent with GPS, and
    GOOD_COVERAGE of the frames registered."""
    return check["consistent"] == check["registered"] and check["registered"] >= GOOD_COVERAGE * n_images


def _checked_mapping(db: Path, priors, opts: GtRealOptions, use_priors: bool, log, attempts: list):
    """Models from up to opts.init_attempts initial pairs, until one is good enough (one record per model into
    attempts); the most consistent (then largest) one, or None when no candidate pair initialises."""
    import pycolmap

    pipeline = _mapping_options(opts, use_priors)
    database = pycolmap.Database.open(db)
    cache_options = pycolmap.DatabaseCacheOptions()
    cache_options.min_num_matches = pipeline.min_num_matches
    cache = pycolmap.DatabaseCache.create(database, cache_options)
    names = {image.image_id: image.name for image in database.read_all_images()}
    best = None
    for pair, mapper_options in _initial_pairs(database, cache, pipeline):
        if len(attempts) >= max(opts.init_attempts, 1):
            break
        recon = _map_from_pair(cache, pipeline, pycolmap.IncrementalMapper(cache), mapper_options, pair)
        if recon is None:
            continue
        check = model_gps_check(recon, priors, opts)
        attempts.append({"initial_pair": [names[pair[0]], names[pair[1]]], **check})
        gps_note = f", {check['consistent']} consistent with GPS" if check["with_gps"] else ""
        log(f"gt-real: model from initial pair {names[pair[0]]} + {names[pair[1]]}: {check['registered']} frames"
            f"{gps_note}")
        if best is None or (check["consistent"], check["registered"]) > (best[1]["consistent"], best[1]["registered"]):
            best = (recon, check)
        if _good_enough(check, cache.num_images()):
            break
    database.close()
    return best[0] if best else None


def run_sfm(seq: Sequence, workdir: Path, opts: GtRealOptions, log=print, priors: dict[str, np.ndarray] | None = None,
            attempts: list | None = None):
    """pycolmap extraction, matching and incremental mapping, held to priors (image name -> ENU position) where
    given and opts.gps_prior; models from several initial pairs until one agrees with the priors (see the module
    docstring; a record per model goes into attempts), else pycolmap's own incremental mapping. The chosen
    model. Raises UserError."""
    import pycolmap

    if opts.seed >= 0:
        pycolmap.set_random_seed(opts.seed)
    db = workdir / "database.db"
    _extract_features(seq, db, opts, log)
    _match_features(db, opts, log)
    use_priors = bool(priors) and opts.gps_prior and write_pose_priors(db, priors, opts) >= 3
    t0 = time.time()
    recon = _checked_mapping(db, priors, opts, use_priors, log, attempts if attempts is not None else [])
    if recon is None:       # no pair initialises at the thresholds tried: pycolmap's whole pipeline
        out = workdir / "sparse"
        out.mkdir()
        models = pycolmap.incremental_mapping(db, seq.folder, out, options=_mapping_options(opts, use_priors))
        recon = max(models.values(), key=lambda r: r.num_reg_images()) if models else None
    log(f"gt-real: incremental mapping{' held to GPS priors' if use_priors else ''} in {time.time() - t0:.1f} s")
    if recon is None:
        raise UserError(f"structure from motion registered no frames of {seq.folder}: the frames do not "
                        f"overlap enough; try --matching exhaustive or more, closer frames")
    return recon


def _percentiles(values, q=(5, 50, 95)) -> list[float] | None:
    """Percentiles of a 1-D array as plain floats, or None when it is empty."""
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return [float(v) for v in np.percentile(values, q)] if values.size else None


def _apply(similarity, x: np.ndarray) -> np.ndarray:
    """(N, 3) points through (s, R, t): s R x + t."""
    s, R, t = similarity
    return s * np.asarray(x, float) @ np.asarray(R).T + t


def pair_distance_ratios(a: np.ndarray, b: np.ndarray, min_distance: float) -> np.ndarray:
    """|a_i - a_j| / |b_i - b_j| over pairs whose a-distance is at least min_distance."""
    i, j = np.triu_indices(len(a), 1)
    da, db = np.linalg.norm(a[i] - a[j], axis=1), np.linalg.norm(b[i] - b[j], axis=1)
    keep = (da >= min_distance) & (db > 0)
    return da[keep] / db[keep]


def _residual_stats(pred: np.ndarray, enu: np.ndarray) -> dict:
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
        new = gps_consistent(_apply(model, src), enu, opts, inliers)[0]
        if new.sum() < 3 or np.array_equal(new, inliers):
            break
        inliers = new
        model = fit(src[inliers], enu[inliers])
    return model, inliers


def _horizontal_rms(similarity, src: np.ndarray, enu: np.ndarray) -> float:
    """RMS east / north distance (metres) of the mapped src from enu."""
    return float(np.sqrt(np.mean(np.sum((_apply(similarity, src) - enu)[:, :2] ** 2, axis=1))))


def _fit_3d(src: np.ndarray, enu: np.ndarray, opts: GtRealOptions):
    """Robust similarity src -> enu: RANSAC at the given sigmas, then least squares on the frames gps_consistent
    keeps; (similarity, inlier mask)."""
    inliers = fit_similarity_robust(src, enu, GPS_GATE, _gps_sigma(opts), _rng_seed(opts))[3]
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
    pred = _apply((s, R, t), src)
    info = {"frames": len(common), "inlier_frames": int(inliers.sum()), "scale": s,
            **_residual_stats(pred[inliers], enu[inliers]),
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
    world_cams = _apply(similarity, src[inliers])
    plane = ground_plane(_apply(similarity, points), world_cams, _rng_seed(opts))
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
        lambda a, b: chain_similarity(level, fit_horizontal_similarity(_apply(level, a), b)), src, enu, inliers, opts)
    rms_level = _horizontal_rms(levelled, src[level_inliers], enu[level_inliers])
    rms_gps = _horizontal_rms(similarity, src[level_inliers], enu[level_inliers])
    record = {**plane, "horizontal_rms_levelled_m": rms_level, "horizontal_rms_gps_up_m": rms_gps}
    if rms_level > LEVEL_MAX_WORSENING * rms_gps:
        return similarity, inliers, {**record, "levelled": False,
                                     "reason": "levelling worsens the east / north fit to GPS"}
    return levelled, level_inliers, {**record, "levelled": True}


def _registered_frames(recon, seq: Sequence):
    """Frame index -> world-to-camera (4, 4), and frame index -> [(xy, point3D_id)] of its triangulated keypoints."""
    by_name = {f.rgb: f for f in seq.frames}
    w2c, keypoints = {}, {}
    for image in recon.images.values():
        if not image.has_pose or image.name not in by_name:
            continue
        idx = by_name[image.name].index
        w2c[idx] = _cam_from_world(image)
        keypoints[idx] = [(p.xy, p.point3D_id) for p in image.points2D if p.has_point3D()]
    return w2c, keypoints


def _frame_ground_truth(idx: int, pose: np.ndarray, keypoints, kept: dict, intr, max_depth) -> FrameGroundTruth:
    """Sparse depth + mask of one frame from its keypoints' kept 3-D points (world), and its reprojection error."""
    obs = [(xy, kept[pid]) for xy, pid in keypoints if pid in kept]
    if obs:
        xy = np.array([o[0] for o in obs], float) - 0.5     # COLMAP corner origin -> pixel centres
        pts = np.array([o[1] for o in obs], float)
        u, v, z = project_points(pts, pose, intr)
        err = float(np.mean(np.hypot(u - xy[:, 0], v - xy[:, 1])))
    else:
        u = v = z = np.zeros(0)
        err = float("nan")
    depth, mask = splat_sparse_depth(u, v, z, intr.height, intr.width, max_depth)
    return FrameGroundTruth(idx, pose, depth, mask, int(mask.sum()), err)


def camera_geometry(frames: list[FrameGroundTruth], points: np.ndarray) -> dict:
    """Percentiles (5/50/95) of camera pitch below the horizon (degrees, from the optical axis) and of height
    above the ground (camera z minus the 10th-percentile z of the points within HEIGHT_RADIUS_M), as written."""
    pitch = [math.degrees(math.asin(float(np.clip(-f.camera_to_world[2, 2], -1.0, 1.0)))) for f in frames]
    heights = []
    for f in frames:
        c = f.camera_to_world[:3, 3]
        near = points[np.hypot(points[:, 0] - c[0], points[:, 1] - c[1]) <= HEIGHT_RADIUS_M]
        if len(near):
            heights.append(c[2] - np.percentile(near[:, 2], 10))
    return {"camera_pitch_deg_p5_p50_p95": _percentiles(pitch), "camera_height_m_p5_p50_p95": _percentiles(heights)}


def _written_gps_check(frames: list[FrameGroundTruth], gps: dict, info: dict, opts: GtRealOptions) -> dict:
    """Residuals of the written camera centres against GPS, and GPS / written distance ratios (3-D and east /
    north) over camera pairs at least MIN_PAIR_DISTANCE_SIGMAS horizontal sigmas apart (1 where the scale is right)."""
    enu_by, _ = gps_to_enu(gps, info["reference_lat_lon_alt"])
    use = [f for f in frames if f.index in enu_by]
    cams = np.stack([f.camera_to_world[:3, 3] for f in use])
    enu = np.stack([enu_by[f.index] for f in use])
    min_distance = MIN_PAIR_DISTANCE_SIGMAS * opts.gps_sigma_horizontal
    ratios = pair_distance_ratios(enu, cams, min_distance)
    horizontal = pair_distance_ratios(enu[:, :2], cams[:, :2], min_distance)
    return {"written_" + k: v for k, v in _residual_stats(cams, enu).items()} | {
        "pair_distance_ratio_p5_p50_p95": _percentiles(ratios), "pairs": len(ratios),
        "pair_horizontal_distance_ratio_p5_p50_p95": _percentiles(horizontal), "horizontal_pairs": len(horizontal)}


def _kept_points(recon, opts: GtRealOptions) -> tuple[list[int], np.ndarray]:
    """Ids and (N, 3) model coordinates of the points with a long enough track and a small enough error."""
    ids = [pid for pid, p in recon.points3D.items()
           if p.track.length() >= opts.min_track_length and p.error <= opts.max_reprojection_error]
    return ids, np.array([recon.points3D[pid].xyz for pid in ids], float).reshape(-1, 3)


def align_to_gps(centres: dict, enu: dict, points: np.ndarray, opts: GtRealOptions):
    """Model -> written world from camera centres and their ENU GPS (dicts; keys in both count; points: model
    coordinates, for the ground plane): the robust similarity, levelled (level_to_ground).
    ((s, R, t), keys of the GPS-consistent frames, ground-plane record)."""
    keys = sorted(k for k in centres if k in enu)
    src, dst = np.stack([centres[k] for k in keys]), np.stack([enu[k] for k in keys])
    similarity, inliers, ground = level_to_ground(*_fit_3d(src, dst, opts), points, src, dst, opts)
    return similarity, {k for k, ok in zip(keys, inliers) if ok}, ground


def _world_similarity(centres: dict, gps: dict, xyz: np.ndarray, opts: GtRealOptions, reference: tuple | None):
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
    sigmas = gps_consistent(_apply(similarity, src), dst, opts, inliers)[1]
    info["horizontal_sigma_used_m"], info["altitude_sigma_used_m"] = sigmas
    return similarity, info, ground


def depth_summary(frames: list[FrameGroundTruth]) -> dict:
    """The sparse depth the frames carry: points per frame, the share of the image, median and percentiles."""
    valid = np.concatenate([f.depth[f.mask] for f in frames]) if frames else np.zeros(0)
    return {"depth_pixels_per_frame": float(np.mean([f.n_points for f in frames])) if frames else 0.0,
            "density": float(np.mean([f.mask.mean() for f in frames])) if frames else 0.0,
            "depth_median_m": float(np.median(valid)) if valid.size else None,
            "depth_p5_p50_p95": _percentiles(valid)}


def ground_truth_from_model(recon, seq: Sequence, opts: GtRealOptions, reference: tuple | None = None):
    """Per registered frame (GPS-consistent where there is GPS): pose (aligned, levelled; ENU around reference,
    default the GPS of the lowest frame index), sparse depth and mask; plus statistics. (frames, stats)."""
    intr = seq.intrinsics
    w2c, keypoints = _registered_frames(recon, seq)
    centres = {idx: invert_pose(M)[:3, 3] for idx, M in w2c.items()}
    gps = sequence_gps(seq)
    kept_ids, xyz = _kept_points(recon, opts)
    similarity, gps_info, ground = _world_similarity(centres, gps, xyz, opts, reference)
    max_depth = None if gps_info is None else (opts.max_depth or DEFAULT_METRIC_MAX_DEPTH)  # arbitrary scale: none
    world = _apply(similarity, xyz)
    kept = dict(zip(kept_ids, world))
    rejected = set(gps_info["outliers"]) if gps_info else set()
    frames = [_frame_ground_truth(idx, transform_pose(invert_pose(w2c[idx]), *similarity), keypoints[idx], kept,
                                  intr, max_depth) for idx in sorted(w2c) if idx not in rejected]
    if gps_info is not None and frames:
        gps_info.update(_written_gps_check(frames, gps, gps_info, opts))
    stats = {
        "frames": len(seq.frames), "registered_frames": len(frames), "sfm_registered_frames": len(w2c),
        "unregistered": [f.index for f in seq.frames if f.index not in w2c], "gps_rejected": sorted(rejected),
        "points3D": int(recon.num_points3D()), "points3D_kept": len(kept),
        "mean_reprojection_error_px": float(recon.compute_mean_reprojection_error()),
        "mean_track_length": float(recon.compute_mean_track_length()),
        "kept_mean_track_length": float(np.mean([recon.points3D[p].track.length() for p in kept])) if kept else 0.0,
        **depth_summary(frames),
        "projected_reprojection_error_px":
            float(np.nanmean([f.reprojection_error_px for f in frames])) if frames else None,
        "metric_scale": gps_info is not None, "gps": gps_info, "max_depth": max_depth,
        "ground_plane": ground,
        "up": None if gps_info is None else ("ground" if ground["levelled"] else "gps"),
    }
    if gps_info is not None and frames:
        stats.update(camera_geometry(frames, world))
    return frames, stats


def write_ground_truth(seq: Sequence, frames: list[FrameGroundTruth], stats: dict, staging: Path) -> None:
    """Stage depth + mask files, then move them in and rewrite cameras.json / transforms.json atomically. Frames
    without ground truth get no depth, mask or pose."""
    by_index = {f.index: f for f in frames}
    staged = []
    for f in frames:
        name = frame_name(f.index)
        for rel, writer in ((f"depth/{name}.exr", lambda p, f=f: write_depth_exr(p, f.depth)),
                            (f"mask/{name}.png", lambda p, f=f: write_png(p, np.where(f.mask, 255, 0).astype(np.uint8)))):
            (staging / rel).parent.mkdir(parents=True, exist_ok=True)
            writer(staging / rel)
            staged.append(rel)
    doc = json.loads((seq.folder / "cameras.json").read_text())
    records = []
    for rec in seq.frames:
        gt = by_index.get(rec.index)
        if gt is not None:
            rec.depth, rec.mask = f"depth/{frame_name(rec.index)}.exr", f"mask/{frame_name(rec.index)}.png"
            rec.camera_to_world = gt.camera_to_world
            rec.extra["sfm_registered"] = True
        else:       # no pose either: one from an earlier run, or one far from the frame's GPS, would mislead
            rec.depth = rec.mask = rec.camera_to_world = None
            rec.extra["sfm_registered"] = rec.index not in stats["unregistered"]
        rec.extra.pop("gps_rejected", None)
        if rec.index in stats["gps_rejected"]:
            rec.extra["gps_rejected"] = True     # registered, but not where its GPS says
        records.append(rec)
    doc["frames"] = [r.to_json() for r in records]
    doc["depth"] = {"kind": "planar_z", "units": "metres" if stats["metric_scale"] else "arbitrary (no GPS)",
                    "max_depth": stats["max_depth"], "source": "sparse structure from motion (scenegen gt-real)",
                    "invalid": "mask is 0 where no triangulated point projects"}
    for rel in staged:
        (seq.folder / rel).parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging / rel, seq.folder / rel)
    atomic_write_json(seq.folder / STATS_FILE, stats)
    atomic_write_json(seq.folder / "transforms.json", transforms_json(seq.intrinsics, records))
    atomic_write_json(seq.folder / "cameras.json", doc)


def check_options(opts: GtRealOptions) -> None:
    """Raise UserError for settings gt-real cannot run with."""
    if opts.level not in ("ground", "gps"):
        raise UserError(f"unknown --level {opts.level!r}; use ground (the ground plane is horizontal) or gps")
    if opts.gps_sigma_horizontal <= 0 or opts.gps_sigma_vertical <= 0:
        raise UserError("--gps-sigma-horizontal and --gps-sigma-vertical must be positive (metres)")
    if opts.seed < -1 or opts.num_threads < -1 or opts.init_attempts < 1:
        raise UserError("--seed must be -1 (unseeded) or more, --num-threads -1 or 0 (all cores) or more, "
                        "--init-attempts at least 1")


def reconstruct(seq: Sequence, workdir: Path, opts: GtRealOptions, log=print, reference: tuple | None = None):
    """Structure from motion of the frames of seq (held to their GPS around reference) in workdir, and their
    ground truth: (frames, stats), as ground_truth_from_model. Raises UserError."""
    priors, attempts = gps_priors(seq, opts, reference), []
    recon = run_sfm(seq, workdir, opts, log, priors=priors, attempts=attempts)
    frames, stats = ground_truth_from_model(recon, seq, opts, reference)
    stats["gps_prior"] = bool(priors) and opts.gps_prior
    stats["gps_prior_frames"] = len(priors or {}) if opts.gps_prior else 0
    stats["mapping_attempts"] = attempts
    return frames, stats


def compute_real_ground_truth(folder: str | Path, opts: GtRealOptions | None = None, log=print) -> dict:
    """The whole of `scenegen gt-real` on one sequence folder; returns the statistics."""
    opts = opts or GtRealOptions()
    check_options(opts)
    seq = read_sequence(folder)
    if len(seq) < 2:
        raise UserError(f"sequence {seq.folder} has {len(seq)} frame(s); structure from motion needs at least 2")
    workdir = Path(tempfile.mkdtemp(prefix=".gt-real-", dir=seq.folder))
    try:
        t0 = time.time()
        if opts.by_stretch:
            from eval.gt_real_stretches import ground_truth_by_stretch
            frames, stats = ground_truth_by_stretch(seq, workdir, opts, log)
        else:
            frames, stats = reconstruct(seq, workdir, opts, log)
        stats["seconds"] = round(time.time() - t0, 1)
        stats["options"] = asdict(opts)
        write_ground_truth(seq, frames, stats, workdir / "staging")
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    return stats
