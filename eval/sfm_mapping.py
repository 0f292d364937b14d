"""The pycolmap run of `scenegen gt-real`: SIFT features, sequential or exhaustive matching, the GPS pose priors in
the database, and incremental mapping with the sequence's intrinsics held fixed (unless asked), from up to
``--init-attempts`` initial pairs until a model agrees with the GPS track (checked by eval/gps_alignment.py); else
pycolmap's own incremental mapping. Why, and how runs stay deterministic: eval/gt_real.py."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from eval.gps_alignment import align_to_gps, gps_sigma
from eval.gt_real_options import GtRealOptions
from render.sequence import Sequence
from scenegen.errors import UserError

CHI2_3DOF_95 = 7.815                # 95 % quantile of chi-square with 3 degrees of freedom
# Initial-pair thresholds tried in turn (inliers, median triangulation angle in degrees): COLMAP's own
# relaxations of init_min_num_inliers / init_min_tri_angle.
INIT_THRESHOLDS = ((100, 16.0), (50, 8.0), (25, 4.0))
INIT_CANDIDATE_PAIRS = 30           # initial pairs are sought among the pairs with the most inlier matches
GOOD_COVERAGE = 0.9                 # a model that registers this share of the frames, all consistent, is kept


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

    cov = np.diag(gps_sigma(opts) ** 2)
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


def triangulation_angle_deg(point_xyz: np.ndarray, centres: list[np.ndarray]) -> float:
    """The widest angle (degrees) at a 3-D point between the rays to the camera centres that observe it (what
    COLMAP's own filter keeps a point by). A depth triangulated from rays meeting at angle a has a relative error of
    about the rays' angular error / a, and the error is skewed far (depth goes as 1 / parallax)."""
    import pycolmap

    angles = [pycolmap.calculate_triangulation_angle(a, b, point_xyz)
              for i, a in enumerate(centres) for b in centres[i + 1:]]
    return math.degrees(max(angles, default=0.0))


def kept_points(recon, opts: GtRealOptions) -> tuple[list[int], np.ndarray]:
    """Ids and (N, 3) model coordinates of the points with a long enough track, a small enough error and (with
    opts.min_triangulation_angle) rays that meet at a wide enough angle."""
    ids = [pid for pid, p in recon.points3D.items()
           if p.track.length() >= opts.min_track_length and p.error <= opts.max_reprojection_error]
    if opts.min_triangulation_angle > 0:
        centres = {iid: im.projection_center() for iid, im in recon.images.items() if im.has_pose}
        ids = [pid for pid in ids if triangulation_angle_deg(
            recon.points3D[pid].xyz, [centres[e.image_id] for e in recon.points3D[pid].track.elements
                                      if e.image_id in centres]) >= opts.min_triangulation_angle]
    return ids, np.array([recon.points3D[pid].xyz for pid in ids], float).reshape(-1, 3)


def model_gps_check(recon, priors: dict[str, np.ndarray] | None, opts: GtRealOptions) -> dict:
    """How a model agrees with the GPS track: registered frames, those with GPS, and those consistent with
    their GPS after align_to_gps (all registered frames count as consistent without GPS)."""
    centres = {im.name: im.projection_center() for im in recon.images.values() if im.has_pose}
    with_gps = [n for n in centres if priors and n in priors]
    check = {"registered": len(centres), "with_gps": len(with_gps), "consistent": len(centres)}
    if len(with_gps) >= 3:
        points = kept_points(recon, opts)[1]
        consistent = align_to_gps(centres, priors, points, opts)[1]
        check["consistent"] = len(consistent) + len(centres) - len(with_gps)
    return check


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
    given and opts.gps_prior; models from several initial pairs until one agrees with the priors (see eval/gt_real.py's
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

