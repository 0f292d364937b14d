"""Training data from sequence folders: frames brought to the model's camera (train/model_camera.py: resized by
the focal ratio, at least enough to fill the training size, and centre-cropped; cached), triplets per sequence
with a held-out run of frames, the epoch order (with --mix), and batches of triplets (with the reference's exact
depth and the triplet's camera poses where a synthetic sequence has them)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from render.sequence import Sequence, read_sequence
from scenegen.errors import UserError
from scenegen.spread import evenly_spread
from train.attitude import up_in_camera
from train.augment import AugmentSettings, draw_params, identity_params
from train.model_camera import (ModelCamera, Placement, canvas_intrinsics, place_depth, place_rgb, place_sparse_depth,
                                placement)
from train.triplets import choose_frame_offset, runs, triplets_in_runs

DEPTH_SAMPLE_FRAMES = 3  # frames whose median depth sets the automatic frame offset


@dataclass
class SequenceSource:
    """One sequence prepared for training at (width, height): triplets of positions, frames on demand."""

    sequence: Sequence
    width: int
    height: int
    placement: Placement            # how the sequence's frames sit on the model's canvas
    offset: int
    split: int                      # positions >= split are held out for validation
    train_triplets: list[tuple[int, int, int]]
    val_triplets: list[tuple[int, int, int]]
    is_real: bool
    supervised: bool = False        # its known depth and poses supervise (synthetic: exact; real: its own SfM)
    depth_cap: float = 0.0          # > 0: depth at or beyond this many metres does not supervise
    labeller: object = None         # a train.pseudo_labels.PseudoLabeller: a teacher's labels supervise (real)
    _cache: dict = field(default_factory=dict, repr=False)    # frames, depth, labels by position

    @property
    def K(self) -> np.ndarray:
        """(3, 3) intrinsics of the frames as the model sees them (resized and cropped)."""
        return canvas_intrinsics(self.sequence.intrinsics, self.placement).K

    def frame(self, pos: int) -> np.ndarray:
        """(H, W, 3) uint8 frame on the model's canvas (antialiased resize and centre crop, cached)."""
        if pos not in self._cache:
            rgb = self.sequence.rgb(pos)
            intr = self.sequence.intrinsics
            if rgb.shape[:2] != (intr.height, intr.width):
                raise UserError(f"frame {self.sequence.frames[pos].rgb} of {self.sequence.folder} is "
                                f"{rgb.shape[1]}x{rgb.shape[0]} but cameras.json says {intr.width}x{intr.height}; "
                                f"all images of a sequence must have one size (re-import it)")
            self._cache[pos] = place_rgb(rgb, self.placement)
        return self._cache[pos]

    def depth_at(self, pos: int) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) float32 planar depth and (H, W) bool validity of a frame on the model's canvas.

        Nearest-neighbour resampling (PIL's NEAREST takes the source pixel whose area holds the target pixel's
        centre), so every value is an exact depth of the surface seen near that pixel, never a blend across an
        edge. Valid: the mask says surface, and the depth is finite, positive and below the maximum depth (the
        sequence's, or depth_cap where that is nearer)."""
        key = -1 - pos
        if key not in self._cache:
            depth, mask = self.sequence.depth(pos), self.sequence.mask(pos)
            limit = min(self.sequence.max_depth or np.inf, self.depth_cap or np.inf)
            valid = mask & np.isfinite(depth) & (depth > 0) & (depth < limit)
            place = place_sparse_depth if self.is_real else place_depth
            depth, valid = place(depth, valid, self.placement)
            self._cache[key] = (np.where(valid, depth, 0.0).astype(np.float32), valid.astype(bool))
        return self._cache[key]

    def poses_known(self, triplet: tuple[int, int, int]) -> bool:
        """The sequence supervises and the reference's depth and the three frames' poses are known (exact for a
        synthetic sequence; for a real one, its SfM registered all three frames)."""
        frames = [self.sequence.frames[p] for p in triplet]
        return (self.supervised and frames[1].depth is not None
                and all(f.camera_to_world is not None for f in frames))

    def depth_known(self, triplet: tuple[int, int, int]) -> bool:
        """The reference's depth supervises: known exactly or from the SfM (as poses_known), or a teacher labels it."""
        return self.labeller is not None or (self.supervised and self.sequence.frames[triplet[1]].depth is not None)

    def reference_depth(self, pos: int) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) depth and validity that supervise frame pos on the canvas: the known depth, the teacher's labels,
        or both merged (train/pseudo_labels.py)."""
        known = self.supervised and self.sequence.frames[pos].depth is not None
        if self.labeller is None:
            return self.depth_at(pos)
        from train.pseudo_labels import merge_with_sfm

        key = ("pseudo", pos)
        if key not in self._cache:       # the labels, merged with the frame's SfM depth where it has some: once a frame
            labels = self.labeller.label(self.frame(pos), canvas_intrinsics(self.sequence.intrinsics, self.placement),
                                         self.sequence.frames[pos].camera_to_world)
            self._cache[key] = merge_with_sfm(self.depth_at(pos), labels, self.labeller.scale) if known else labels
        return self._cache[key]

    def val_frames(self, limit: int) -> list[int]:
        """Up to `limit` held-out positions, evenly spread."""
        return [self.split + i for i in evenly_spread(len(self.sequence) - self.split, limit)]


def median_depth(seq: Sequence) -> float | None:
    if not seq.has_depth():
        return None
    picks = np.linspace(0, len(seq) - 1, min(DEPTH_SAMPLE_FRAMES, len(seq))).round().astype(int)
    values = []
    for i in picks:
        d, m = seq.depth(int(i)), seq.mask(int(i))
        if m.any():
            values.append(np.median(d[m]))
    return float(np.median(values)) if values else None


def read_training_sequence(folder: str) -> Sequence:
    """A sequence folder to train on (one with no frames is a UserError)."""
    seq = read_sequence(folder)
    if len(seq) == 0:
        raise UserError(f"sequence {folder} has no frames; import or render it again")
    return seq


def choose_model_camera(sequences: list[Sequence], width: int, height: int, hfov_deg: float = 0.0,
                        init: ModelCamera | None = None) -> ModelCamera:
    """The camera the model is trained for at width x height: a field of view given (hfov_deg > 0), else the
    --init checkpoint's camera at this size, else the median focal length of the training sequences after each is
    scaled to fill width x height (the first group given: the synthetic sequences where there are any)."""
    if hfov_deg > 0:
        return ModelCamera.from_hfov(hfov_deg, width, height)
    if init is not None and (init.width, init.height) == (width, height):
        return init
    focals = [q.intrinsics.fx * max(width / q.intrinsics.width, height / q.intrinsics.height) for q in sequences]
    f = float(np.median(focals))
    return ModelCamera(width, height, f, f)


def open_source(seq: Sequence, camera: ModelCamera, frame_offset: int, target_flow: float,
                val_fraction: float, is_real: bool, supervised: bool = False, depth_cap: float = 0.0,
                labeller=None, attitude: bool = False, references: str = "centred") -> SequenceSource:
    """Prepare a sequence's triplets for training on camera; a sequence too short for one triplet is a UserError.
    With attitude (the network takes train/attitude.py's map) only triplets whose three poses are known are kept."""
    folder = seq.folder
    poses = None if any(f.camera_to_world is None for f in seq.frames) else seq.poses()
    intr = seq.intrinsics
    offset = frame_offset or choose_frame_offset(poses, intr.fx, intr.width, median_depth(seq), target_flow)
    n_val = int(round(len(seq) * val_fraction))
    split = len(seq) - n_val
    train_t = triplets_in_runs(runs(seq.frames, (0, split)), offset, references)
    val_t = triplets_in_runs(runs(seq.frames, (split, len(seq))), offset, references)
    if not train_t or n_val == 0:  # too short to hold anything out: train on all of it
        split, val_t = len(seq), []
        train_t = triplets_in_runs(runs(seq.frames), offset, references)
    if not train_t:
        needed = 2 * offset + 1 if references == "centred" else offset + 1
        raise UserError(f"sequence {folder} has no run of {needed} frames without a cut for frame offset "
                        f"{offset}; give more frames or a smaller --frame-offset")
    if attitude:
        train_t, val_t = (posed_triplets(seq, t) for t in (train_t, val_t))
        if not train_t:
            raise UserError(f"--attitude-input: no triplet of {folder} has the camera poses of all three frames; "
                            f"run `scenegen gt-real {folder}` on it first, or train without --attitude-input")
    where = placement(intr, camera, cover=True)
    if is_real and supervised and not any(f.depth is not None and f.camera_to_world is not None for f in seq.frames):
        raise UserError(f"--real-supervision sfm: {folder} has no structure-from-motion depth and poses; run "
                        f"`scenegen gt-real {folder}` on it first")
    return SequenceSource(seq, camera.width, camera.height, where, offset, split, train_t, val_t, is_real, supervised,
                          depth_cap, labeller)


def posed_triplets(seq: Sequence, triplets: list[tuple[int, int, int]]) -> list[tuple[int, int, int]]:
    """The triplets all of whose frames have a camera-to-world pose."""
    return [t for t in triplets if all(seq.frames[p].camera_to_world is not None for p in t)]


def open_folder(folder: str, width: int, height: int, frame_offset: int = 0, target_flow: float = 0.03,
                val_fraction: float = 0.0, is_real: bool = False) -> SequenceSource:
    """One sequence folder on its own camera at width x height (benchmarks and tests)."""
    seq = read_training_sequence(folder)
    return open_source(seq, choose_model_camera([seq], width, height), frame_offset, target_flow, val_fraction, is_real)


def epoch_order(n_synthetic: int, n_real: int, mix: float | None, seed: int, epoch: int) -> list[tuple[int, int]]:
    """The items of one epoch as (pool, index) with pool 0 = synthetic, 1 = real; deterministic in (seed, epoch).

    mix None: every triplet once, shuffled. mix r: n_synthetic + n_real draws, each from the real pool with
    probability r, each pool walked in a shuffled order (cycled when it runs out).
    """
    rng = np.random.default_rng([seed, epoch, 7])
    if mix is None:
        items = [(0, i) for i in range(n_synthetic)] + [(1, i) for i in range(n_real)]
        return [items[i] for i in rng.permutation(len(items))]
    orders = [rng.permutation(n_synthetic), rng.permutation(n_real)]
    used = [0, 0]
    out = []
    for is_real in rng.random(n_synthetic + n_real) < mix:
        pool = int(is_real)
        if len(orders[pool]) == 0:
            pool = 1 - pool
        out.append((pool, int(orders[pool][used[pool] % len(orders[pool])])))
        used[pool] += 1
    return out


class TripletData:
    """All training sequences; items are triplets with their augmentation draw, batches are stacked tensors.

    With supervised=True every item also carries the reference's depth and validity at the training resolution
    and the three camera-to-world poses, with flags saying whether they are known (synthetic) or not (real).
    With attitude=True every item carries the world's up in each frame's camera (train/attitude.py)."""

    def __init__(self, synthetic: list[SequenceSource], real: list[SequenceSource], mix: float | None,
                 seed: int, augment: AugmentSettings | None, supervised: bool = False, attitude: bool = False):
        self.sources = synthetic + real
        self.pools: list[list[tuple[int, int]]] = [[], []]
        for s_id, src in enumerate(self.sources):
            self.pools[int(src.is_real)].extend((s_id, t) for t in range(len(src.train_triplets)))
        self.mix, self.seed, self.augment, self.supervised, self.attitude = mix, seed, augment, supervised, attitude

    def epoch_items(self, epoch: int) -> list[tuple[int, int]]:
        """(source id, triplet id) of every item of the epoch, in order."""
        order = epoch_order(len(self.pools[0]), len(self.pools[1]), self.mix, self.seed, epoch)
        return [self.pools[pool][i] for pool, i in order]

    def item(self, source_id: int, triplet: tuple[int, int, int], aug_key: tuple[int, ...] | None) -> dict:
        """images (3, 3, H, W) uint8 [left, reference, right], K (3, 3), params (9,) augmentation parameters;
        supervised: depth (1, H, W) and depth_valid (1, H, W) of the reference, poses (3, 4, 4) camera-to-world,
        supervised (bool: the depth supervises), poses_known (bool: the poses are known); attitude: up (3, 3), the
        world's up in the camera of each frame."""
        src = self.sources[source_id]
        frames = np.stack([src.frame(p) for p in triplet]).transpose(0, 3, 1, 2)
        if aug_key is None or self.augment is None:
            params = identity_params(src.width, src.height)
        else:
            params = draw_params(np.random.default_rng([self.seed, *aug_key]), self.augment, src.width, src.height)
        out = {"images": torch.from_numpy(np.ascontiguousarray(frames)), "K": torch.from_numpy(src.K).float(),
               "params": torch.from_numpy(params)}
        if self.attitude:
            out["up"] = torch.from_numpy(np.stack([up_in_camera(src.sequence.frames[p].camera_to_world)
                                                   for p in triplet]).astype(np.float32))
        if self.supervised:
            depth_known, poses_known = src.depth_known(triplet), src.poses_known(triplet)
            if depth_known:
                depth, valid = src.reference_depth(triplet[1])
            else:
                depth, valid = np.zeros((src.height, src.width), np.float32), np.zeros((src.height, src.width), bool)
            if poses_known:
                poses = np.stack([src.sequence.frames[p].camera_to_world for p in triplet])
            else:
                poses = np.broadcast_to(np.eye(4), (3, 4, 4))
            out.update(depth=torch.from_numpy(depth)[None], depth_valid=torch.from_numpy(valid)[None],
                       poses=torch.from_numpy(np.ascontiguousarray(poses, dtype=np.float32)),
                       supervised=torch.tensor(depth_known), poses_known=torch.tensor(poses_known))
        return out

    def batch(self, epoch: int, positions: range, items: list[tuple[int, int]]) -> dict[str, torch.Tensor]:
        """Stacked training batch of the items at `positions` of the epoch (augmentation keyed by epoch, position)."""
        parts = [self.item(items[p][0], self.sources[items[p][0]].train_triplets[items[p][1]], (epoch, p))
                 for p in positions]
        return collate(parts)

    def validation_batches(self, batch_size: int):
        """Un-augmented held-out triplets in fixed order, as batches."""
        parts = [self.item(s_id, t, None) for s_id, src in enumerate(self.sources) for t in src.val_triplets]
        for i in range(0, len(parts), batch_size):
            yield collate(parts[i:i + batch_size])


def collate(parts: list[dict]) -> dict[str, torch.Tensor]:
    return {key: torch.stack([p[key] for p in parts]) for key in parts[0]}
