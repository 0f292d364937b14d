"""The model's camera, and how an image of any camera is shown to it without squashing.

A depth network learns the row-to-depth ramp of the camera it was trained with: its field of view and its
aspect. An image of another camera is therefore brought to the model's angular resolution first (resized by
the ratio of the focal lengths, the same factor on both axes), then centre-cropped or padded to the model's
size; the depth the model predicts is mapped back onto the input's own pixels, and the input pixels the model
did not see (cropped away) are masked. Nothing is ever stretched from one aspect into another.

A *placement* records how one input image sits in the model's canvas: it is resized to (rw, rh) and the
resized pixel (left, top) lands on the canvas pixel (0, 0); negative offsets are padding. The same placement
drives the image into the model (``place_images``), the intrinsics of what the model sees
(``canvas_intrinsics``) and the depth back out (``depth_to_input``), so the three always agree.

Checkpoints written before the model camera was recorded carry none: their placement is the old squash
(resize to the model's size), which is what they were trained and validated with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from PIL import Image

from scenegen.camera import Intrinsics
from scenegen.errors import UserError


@dataclass(frozen=True)
class ModelCamera:
    """The pinhole camera of a model's input: (width, height) pixels, focal lengths in pixels at that size,
    principal point at the centre ((W - 1) / 2, (H - 1) / 2)."""

    width: int
    height: int
    fx: float
    fy: float

    @classmethod
    def from_hfov(cls, hfov_deg: float, width: int, height: int) -> "ModelCamera":
        f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        return cls(int(width), int(height), f, f)

    @classmethod
    def from_json(cls, d: dict) -> "ModelCamera":
        return cls(int(d["width"]), int(d["height"]), float(d["fx"]), float(d["fy"]))

    def to_json(self) -> dict:
        return {"width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy,
                "hfov_deg": self.hfov_deg, "vfov_deg": self.vfov_deg,
                "note": "pinhole at the model's resolution, principal point at the image centre"}

    @property
    def hfov_deg(self) -> float:
        return math.degrees(2.0 * math.atan(self.width / (2.0 * self.fx)))

    @property
    def vfov_deg(self) -> float:
        return math.degrees(2.0 * math.atan(self.height / (2.0 * self.fy)))

    def intrinsics(self) -> Intrinsics:
        return Intrinsics(self.fx, self.fy, (self.width - 1) / 2.0, (self.height - 1) / 2.0, self.width, self.height)


@dataclass(frozen=True)
class Placement:
    """Input (in_w, in_h) -> resized (rw, rh) -> its pixel (left, top) at the model canvas's (0, 0); canvas
    (out_w, out_h). Offsets below 0 or a resized side shorter than the canvas mean padding."""

    in_w: int
    in_h: int
    rw: int
    rh: int
    left: int
    top: int
    out_w: int
    out_h: int

    @property
    def squashes(self) -> bool:
        """True when the two axes are scaled by different factors (beyond rounding)."""
        return abs(self.rw / self.in_w - self.rh / self.in_h) > 1.0 / min(self.in_w, self.in_h) + 1e-9

    def covers_input(self) -> bool:
        """True when every input pixel lands on the canvas (nothing is cropped away)."""
        return self.left <= 0 and self.top <= 0 and self.rw - self.left <= self.out_w and self.rh - self.top <= self.out_h

    def fills_canvas(self) -> bool:
        """True when every canvas pixel comes from the input (nothing is padded)."""
        return self.left >= 0 and self.top >= 0 and self.rw - self.left >= self.out_w and self.rh - self.top >= self.out_h


def placement(image: Intrinsics, model: ModelCamera, cover: bool = False) -> Placement:
    """Where an image of camera `image` goes in the model's canvas: scaled by model.fx / image.fx on both axes
    (cover=True: by at least what fills the canvas, so nothing is padded: training crops, it never pads), then
    shifted so that its principal point lands on the canvas centre."""
    scale = model.fx / image.fx
    if cover:
        scale = max(scale, model.width / image.width, model.height / image.height)
    rw, rh = max(1, round(image.width * scale)), max(1, round(image.height * scale))
    if cover:   # rounding must not leave a one-pixel gap
        rw, rh = max(rw, model.width), max(rh, model.height)
    resized = image.scaled(rw, rh)
    left = round(resized.cx - (model.width - 1) / 2.0)
    top = round(resized.cy - (model.height - 1) / 2.0)
    if cover:
        left, top = min(max(left, 0), rw - model.width), min(max(top, 0), rh - model.height)
    return Placement(image.width, image.height, rw, rh, left, top, model.width, model.height)


def squash_placement(width: int, height: int, model_w: int, model_h: int) -> Placement:
    """The placement of a checkpoint without a recorded camera: the whole image resized to the model's size."""
    return Placement(width, height, model_w, model_h, 0, 0, model_w, model_h)


def canvas_intrinsics(image: Intrinsics, p: Placement) -> Intrinsics:
    """The intrinsics of the canvas the model sees (the input's camera, resized and shifted)."""
    return image.scaled(p.rw, p.rh).cropped(p.left, p.top, p.out_w, p.out_h)


def _window(x: torch.Tensor, p: Placement, pad: str = "replicate") -> torch.Tensor:
    """(B, C, rh, rw) -> (B, C, out_h, out_w): the canvas window of the resized image; where it reaches beyond
    the image, the border is replicated (pad="replicate", for images) or zeros are put (pad="zeros", for masks)."""
    top, left = max(p.top, 0), max(p.left, 0)
    x = x[..., top:max(p.top + p.out_h, 0), left:max(p.left + p.out_w, 0)]
    widths = (max(-p.left, 0), p.out_w - x.shape[-1] - max(-p.left, 0),
              max(-p.top, 0), p.out_h - x.shape[-2] - max(-p.top, 0))
    if not any(widths):
        return x
    if pad != "replicate":
        return F.pad(x, widths, value=0.0)
    return F.pad(x.float(), widths, mode="replicate").to(x.dtype)     # replicate padding wants floats


def place_images(x: torch.Tensor, p: Placement) -> torch.Tensor:
    """(B, C, in_h, in_w) float images -> (B, C, out_h, out_w) on the model's canvas (antialiased resize)."""
    if tuple(x.shape[-2:]) != (p.in_h, p.in_w):
        raise ValueError(f"images are {tuple(x.shape[-2:])} but the placement is for {(p.in_h, p.in_w)}")
    if (p.rh, p.rw) != (p.in_h, p.in_w):
        x = F.interpolate(x, size=(p.rh, p.rw), mode="bilinear", align_corners=False, antialias=True)
    return _window(x, p)


def place_rgb(rgb: np.ndarray, p: Placement) -> np.ndarray:
    """(in_h, in_w, 3) uint8 -> (out_h, out_w, 3) uint8 on the canvas (PIL bilinear with a reducing gap, as the
    trainer has always resized its frames)."""
    if (p.rh, p.rw) != rgb.shape[:2]:
        rgb = np.asarray(Image.fromarray(rgb).resize((p.rw, p.rh), Image.Resampling.BILINEAR, reducing_gap=2.0))
    if p.fills_canvas():
        return np.ascontiguousarray(rgb[p.top:p.top + p.out_h, p.left:p.left + p.out_w])
    return _window(torch.from_numpy(np.array(rgb)).permute(2, 0, 1)[None], p)[0].permute(1, 2, 0).numpy()


def place_depth(depth: np.ndarray, valid: np.ndarray, p: Placement) -> tuple[np.ndarray, np.ndarray]:
    """(in_h, in_w) depth and validity -> the canvas by nearest-neighbour resampling (every value an exact depth of
    a surface seen near that pixel, never a blend across an edge); padding is invalid."""
    if (p.rh, p.rw) != depth.shape:
        size = (p.rw, p.rh)
        depth = np.asarray(Image.fromarray(depth.astype(np.float32), mode="F").resize(size, Image.Resampling.NEAREST))
        valid = np.asarray(Image.fromarray(valid).resize(size, Image.Resampling.NEAREST))
    if p.fills_canvas():
        window = (slice(p.top, p.top + p.out_h), slice(p.left, p.left + p.out_w))
        return np.ascontiguousarray(depth[window], dtype=np.float32), np.ascontiguousarray(valid[window], dtype=bool)
    d = torch.from_numpy(np.array(depth, dtype=np.float32))[None, None]
    v = torch.from_numpy(np.array(valid, dtype=np.float32))[None, None]
    d, v = _window(d, p, "zeros")[0, 0].numpy(), _window(v, p, "zeros")[0, 0].numpy()
    return d, v > 0.5


def place_sparse_depth(depth: np.ndarray, valid: np.ndarray, p: Placement) -> tuple[np.ndarray, np.ndarray]:
    """Sparse depth (structure-from-motion points, a fraction of a percent of the pixels) -> the canvas: every valid
    pixel is carried to the canvas pixel its centre lands on, the nearest depth winning where several land on one
    (resampling would lose most points when the image shrinks)."""
    v, u = np.nonzero(valid)
    cu = np.rint((u + 0.5) * (p.rw / p.in_w) - 0.5 - p.left).astype(np.int64)
    cv = np.rint((v + 0.5) * (p.rh / p.in_h) - 0.5 - p.top).astype(np.int64)
    inside = (cu >= 0) & (cu < p.out_w) & (cv >= 0) & (cv < p.out_h)
    out = np.full((p.out_h, p.out_w), np.inf, dtype=np.float32)
    np.minimum.at(out, (cv[inside], cu[inside]), depth[v[inside], u[inside]].astype(np.float32))
    seen = np.isfinite(out)
    return np.where(seen, out, 0.0).astype(np.float32), seen


def depth_to_input(depth: torch.Tensor, p: Placement) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, 1, out_h, out_w) canvas depth -> ((B, 1, in_h, in_w) depth, (B, 1, in_h, in_w) bool seen): every input
    pixel takes the depth at its own position on the canvas (bilinear); pixels that fall outside the canvas (cropped
    away) are not seen and hold the nearest canvas value."""
    device = depth.device
    u = (torch.arange(p.in_w, device=device, dtype=torch.float32) + 0.5) * (p.rw / p.in_w) - 0.5 - p.left
    v = (torch.arange(p.in_h, device=device, dtype=torch.float32) + 0.5) * (p.rh / p.in_h) - 0.5 - p.top
    seen_u = (u >= -0.5) & (u <= p.out_w - 0.5)
    seen_v = (v >= -0.5) & (v <= p.out_h - 0.5)
    gx = (u + 0.5) / p.out_w * 2.0 - 1.0          # align_corners=False: -1 and 1 are the canvas's outer edges
    gy = (v + 0.5) / p.out_h * 2.0 - 1.0
    grid = torch.stack(torch.meshgrid(gx, gy, indexing="xy"), dim=-1)[None].expand(depth.shape[0], -1, -1, -1)
    out = F.grid_sample(depth.float(), grid, mode="bilinear", padding_mode="border", align_corners=False)
    seen = (seen_v[:, None] & seen_u[None, :])[None, None].expand(depth.shape[0], 1, -1, -1)
    return out, seen


def intrinsics_for_image(width: int, height: int, fx: float | None, model: ModelCamera | None) -> tuple[Intrinsics, str]:
    """The camera of an input image: its focal length when known, else the model's field of view across its
    width (an assumption, said in the second value)."""
    if fx:
        return Intrinsics(fx, fx, (width - 1) / 2.0, (height - 1) / 2.0, width, height), "known"
    if model is None:
        raise UserError("the image's focal length is unknown and the model records no camera")
    f = width / (2.0 * math.tan(math.radians(model.hfov_deg) / 2.0))
    return Intrinsics(f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height), "assumed: the model's field of view"
