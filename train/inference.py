"""Depth inference from a checkpoint or an exported model: numpy images in, depth in metres (model scale) out, on
the input's own pixels. Every image is shown to the model at the model's angular resolution and aspect
(train/model_camera.py): resized by the focal ratio, centre-cropped or padded, never squashed; the pixels the
model did not see come back masked."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from scenegen.camera import Intrinsics
from scenegen.errors import UserError
from train.checkpoint import load_checkpoint, model_from_checkpoint
from train.attitude import up_in_camera, with_attitude
from train.model_camera import (ModelCamera, Placement, canvas_intrinsics, depth_to_input, intrinsics_for_image,
                                place_images, placement, squash_placement)
from train.networks import DepthOnly


def images_to_tensor(images: list[np.ndarray], device) -> torch.Tensor:
    """List of (H, W, 3) uint8 (same size) -> (B, 3, H, W) float in [0, 1]."""
    shapes = {np.shape(im) for im in images}
    if len(shapes) != 1:
        raise UserError(f"images of different sizes in one batch ({sorted(shapes)}); predict them one by one")
    arr = np.stack([np.asarray(im) for im in images])
    if arr.ndim != 4 or arr.shape[-1] != 3 or arr.dtype != np.uint8:
        raise UserError(f"images must be (H, W, 3) uint8, got {arr.shape} {arr.dtype}")
    return torch.from_numpy(arr).to(device).permute(0, 3, 1, 2).float() / 255.0


class CameraAwarePredictor:
    """What every predictor shares: where an input image goes on the model's canvas and how the depth comes back.

    ``resolution`` is the model's (W, H); ``camera`` its ModelCamera, or None for a checkpoint that records none
    (trained before cameras were recorded: such a model is shown images squashed to its size, as it was trained).
    Subclasses give ``_depth((B, 3, H, W) canvas) -> (B, 1, H, W) depth``. With ``flip_average`` every canvas is
    also shown mirrored and the two depths are averaged (below)."""

    resolution: tuple[int, int]
    camera: ModelCamera | None
    device = torch.device("cpu")
    flip_average = False
    attitude_input = False   # the model takes train/attitude.py's maps: every image needs its camera-to-world pose

    def image_intrinsics(self, width: int, height: int, intrinsics: Intrinsics | None = None) -> Intrinsics:
        """The camera of a (width x height) image: `intrinsics` at that size, or without them (unknown focal length)
        the model's horizontal field of view across the image's width."""
        if intrinsics is None:
            return intrinsics_for_image(width, height, None, self.camera)[0]
        return intrinsics if (intrinsics.width, intrinsics.height) == (width, height) else intrinsics.scaled(width, height)

    def placement_for(self, width: int, height: int, intrinsics: Intrinsics | None = None) -> Placement:
        """The placement of a (width x height) image of camera `intrinsics` (None: as image_intrinsics)."""
        if self.camera is None:
            return squash_placement(width, height, *self.resolution)
        return placement(self.image_intrinsics(width, height, intrinsics), self.camera)

    def network_input(self, x: torch.Tensor, intrinsics: Intrinsics | None = None,
                      camera_to_world: list | None = None) -> tuple[torch.Tensor, Placement]:
        """(B, 3, H, W) images of one camera -> (the canvas the network sees, its placement); a model that takes the
        attitude gets the attitude maps of each image's pose (camera_to_world: B (4, 4) poses) as channels 3 and 4."""
        p = self.placement_for(x.shape[-1], x.shape[-2], intrinsics)
        canvas = place_images(x, p)
        if not self.attitude_input:
            return canvas, p
        if camera_to_world is None or any(c is None for c in camera_to_world):
            raise UserError("this model takes the camera's attitude (it was trained with --attitude-input), but an "
                            "image has no camera pose: give a sequence whose frames have poses (rendered, or real "
                            "after `scenegen gt-real`)")
        K = torch.from_numpy(canvas_intrinsics(self.image_intrinsics(x.shape[-1], x.shape[-2], intrinsics), p).K)
        up = torch.from_numpy(np.stack([up_in_camera(np.asarray(c, dtype=np.float32)) for c in camera_to_world]))
        K = K.float().to(x.device).expand(len(up), 3, 3)
        return with_attitude(canvas, K, up.to(x.device)), p

    def _depth(self, canvas: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def canvas_depth(self, canvas: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) canvas -> (B, 1, H, W) depth; with ``flip_average``, the geometric mean of the depth of the
        canvas and the mirrored depth of the mirrored canvas (Monodepth2's test-time post-processing, averaged in
        log depth so that it commutes with median scaling, and without its edge ramps: a monocular model has no
        stereo occlusion border). The result is exactly mirror-equivariant; the model was trained with flips."""
        depth = self._depth(canvas)
        if not self.flip_average:
            return depth
        mirrored = self._depth(canvas.flip(-1)).flip(-1)
        return torch.exp(0.5 * (torch.log(depth.float()) + torch.log(mirrored.float())))

    @torch.no_grad()
    def predict_batch_seen(self, images: list[np.ndarray], intrinsics: Intrinsics | None = None,
                           camera_to_world: list | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
        """Same-size (H, W, 3) uint8 images of one camera (and their (4, 4) poses, which a model trained with
        --attitude-input needs) -> [(depth (H, W) float32 metres, seen (H, W) bool)]."""
        if not images:
            return []
        canvas, p = self.network_input(images_to_tensor(images, self.device), intrinsics, camera_to_world)
        depth, seen = depth_to_input(self.canvas_depth(canvas), p)
        return [(d[0].float().cpu().numpy().astype(np.float32), s[0].cpu().numpy()) for d, s in zip(depth, seen)]

    def predict_batch(self, images: list[np.ndarray], intrinsics: Intrinsics | None = None,
                      camera_to_world: list | None = None) -> list[np.ndarray]:
        """Same-size (H, W, 3) uint8 images of one camera -> [(H, W) float32 depth in metres]."""
        return [d for d, _ in self.predict_batch_seen(images, intrinsics, camera_to_world)]

    def predict_seen(self, rgb: np.ndarray, intrinsics: Intrinsics | None = None,
                     camera_to_world: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(H, W, 3) uint8 -> ((H, W) float32 depth in metres (the model's scale), (H, W) bool: seen by the model)."""
        return self.predict_batch_seen([rgb], intrinsics, [camera_to_world])[0]

    def predict(self, rgb: np.ndarray, intrinsics: Intrinsics | None = None,
                camera_to_world: np.ndarray | None = None) -> np.ndarray:
        """(H, W, 3) uint8 -> (H, W) float32 depth in metres; pixels the model did not see hold the depth of the
        nearest pixel it saw (use predict_seen to know which)."""
        return self.predict_seen(rgb, intrinsics, camera_to_world)[0]

    def canvas(self, rgb: np.ndarray, intrinsics: Intrinsics | None = None,
               camera_to_world: np.ndarray | None = None) -> torch.Tensor:
        """(H, W, 3) uint8 -> (1, C, h, w) float: the image as the model sees it (C = 4 with the attitude map)."""
        return self.network_input(images_to_tensor([rgb], self.device), intrinsics, [camera_to_world])[0]


class DepthPredictor(CameraAwarePredictor):
    """A trained depth network ready for inference."""

    def __init__(self, model: torch.nn.Module, resolution: tuple[int, int], device="cpu", metadata: dict | None = None,
                 camera: ModelCamera | None = None):
        self.device = torch.device(device)
        self.net = DepthOnly(model).to(self.device).eval()
        self.encoder = self.net.encoder
        self.resolution = (int(resolution[0]), int(resolution[1]))
        self.metadata = metadata or {}
        self.camera = camera
        self.attitude_input = bool(getattr(model, "attitude_input", False))

    def _depth(self, canvas: torch.Tensor) -> torch.Tensor:
        return self.net(canvas)

    @torch.no_grad()
    def pooled_features(self, rgb: np.ndarray, intrinsics: Intrinsics | None = None,
                        camera_to_world: np.ndarray | None = None) -> np.ndarray:
        """(H, W, 3) uint8 -> (C,) float32: global-average-pooled deepest encoder features (C = 512)."""
        feats = self.encoder(self.canvas(rgb, intrinsics, camera_to_world))[-1]
        return feats.mean(dim=(2, 3))[0].cpu().numpy().astype(np.float32)


def checkpoint_camera(record: dict) -> ModelCamera | None:
    """The camera a checkpoint was trained with, or None for one written before cameras were recorded."""
    return ModelCamera.from_json(record["camera"]) if record.get("camera") else None


def load_predictor(checkpoint_path: str | Path, device: str = "cpu") -> DepthPredictor:
    """Load best.pt / last.pt of a run for inference; another architecture or a corrupt file -> UserError."""
    record = load_checkpoint(checkpoint_path)
    model = model_from_checkpoint(record, checkpoint_path)
    meta = {k: v for k, v in record.items() if k not in ("model", "optimizer", "rng")}
    return DepthPredictor(model, tuple(record["resolution"]), device, meta, checkpoint_camera(record))


class OnnxPredictor(CameraAwarePredictor):
    """An exported model (`scenegen export`, float32 or int8) run by onnxruntime on the CPU; same predict() as
    DepthPredictor."""

    def __init__(self, path: str | Path, threads: int = 0):
        try:
            import onnxruntime as ort
        except ImportError as exc:
            raise UserError("--onnx needs onnxruntime; run the README's set-up command") from exc
        path = Path(path)
        if not path.is_file():
            raise UserError(f"ONNX model {path} does not exist")
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        try:
            self.session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        except Exception as exc:
            raise UserError(f"{path} is not an ONNX model onnxruntime can load ({exc.__class__.__name__}); "
                            f"write one with `scenegen export`") from exc
        meta = self.session.get_modelmeta().custom_metadata_map
        if "resolution" not in meta:
            raise UserError(f"{path} was not written by `scenegen export` (no resolution in its metadata)")
        self.resolution = tuple(json.loads(meta["resolution"]))
        self.camera = ModelCamera.from_json(json.loads(meta["camera"])) if meta.get("camera") else None
        self.attitude_input = json.loads(meta.get("attitude_input", "false"))
        self.metadata = dict(meta)

    def _depth(self, canvas: torch.Tensor) -> torch.Tensor:
        # The export has a fixed batch of 1.
        return torch.cat([torch.from_numpy(self.session.run(None, {"image": c[None].numpy()})[0]) for c in canvas])
