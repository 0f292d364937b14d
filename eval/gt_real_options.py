"""The settings of `scenegen gt-real` (GtRealOptions) and the check that they can run, shared by the structure
from motion (eval/sfm_mapping.py), the GPS alignment (eval/gps_alignment.py) and the ground truth made from them
(eval/gt_real.py, whose docstring describes the whole)."""

from __future__ import annotations

from dataclasses import dataclass

from scenegen.errors import UserError


@dataclass
class GtRealOptions:
    """Settings of `scenegen gt-real` (defaults suit a few dozen 1024-px drone photos)."""

    matching: str = "sequential"        # or "exhaustive" (all pairs; slower, more robust on short sets)
    overlap: int = 10                   # sequential matching: neighbours matched on each side
    max_image_size: int = -1            # SIFT on images downscaled to this longest side (-1: full size)
    max_features: int = 8192
    min_track_length: int = 3           # a point seen in fewer frames is dropped
    max_reprojection_error: float = 2.0  # pixels; points with a larger mean error are dropped
    min_triangulation_angle: float = 0.0  # degrees; points whose widest pair of rays meets at less are dropped
    refine_intrinsics: bool = False     # False: the sequence's K is held fixed
    max_depth: float | None = None      # metres; default 1000 m (metric only)
    min_gps_frames: int = 3
    seed: int = 0                       # seeds every random choice; -1: not seeded (runs differ)
    num_threads: int = 1                # 1: runs are identical; more (-1: all cores): faster, see eval/gt_real.py
    gps_prior: bool = True              # hold the cameras to their GPS positions inside the mapping
    gps_sigma_horizontal: float = 5.0   # metres, one standard deviation of the GPS east / north
    gps_sigma_vertical: float = 10.0    # metres, of the GPS altitude
    init_attempts: int = 3              # models built from different initial pairs while GPS disagrees
    level: str = "ground"               # "ground": the ground plane is horizontal; "gps": GPS up is kept
    by_stretch: bool = False            # each stretch of consecutive frame indices reconstructed on its own
                                        # (eval/gt_real_stretches.py), all in one ENU frame


def check_options(opts: GtRealOptions) -> None:
    """Raise UserError for settings gt-real cannot run with."""
    if opts.level not in ("ground", "gps"):
        raise UserError(f"unknown --level {opts.level!r}; use ground (the ground plane is horizontal) or gps")
    if opts.gps_sigma_horizontal <= 0 or opts.gps_sigma_vertical <= 0:
        raise UserError("--gps-sigma-horizontal and --gps-sigma-vertical must be positive (metres)")
    if not 0.0 <= opts.min_triangulation_angle < 90.0:
        raise UserError("--min-triangulation-angle must be from 0 to under 90 degrees")
    if opts.seed < -1 or opts.num_threads < -1 or opts.init_attempts < 1:
        raise UserError("--seed must be -1 (unseeded) or more, --num-threads -1 or 0 (all cores) or more, "
                        "--init-attempts at least 1")

