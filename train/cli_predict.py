"""`scenegen predict`: depth for every image of a folder -> DIR/depth/<stem>.exr, DIR/mask/<stem>.png (255 where
the model saw the pixel) and DIR/color/<stem>.png. Each image is shown to the model at the model's angular
resolution (train/model_camera.py), with its camera from cameras.json, EXIF or the flags."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from render.exr import write_depth_exr
from render.images import list_images, read_rgb, write_png
from scenegen.errors import UserError

HELP = "predict depth for a folder of images"


def add_arguments(parser) -> None:
    model = parser.add_mutually_exclusive_group(required=True)
    model.add_argument("--checkpoint", metavar="CKPT", help="best.pt or last.pt of a run")
    model.add_argument("--onnx", metavar="FILE", help="a model written by `scenegen export` (float32 or int8), "
                                                      "run by onnxruntime on the CPU")
    parser.add_argument("--images", required=True, metavar="DIR", help="folder of images (e.g. a sequence's rgb/)")
    parser.add_argument("--out", required=True, metavar="DIR", help="writes DIR/depth/*.exr, DIR/mask/*.png and "
                                                                    "DIR/color/*.png")
    camera = parser.add_mutually_exclusive_group()
    camera.add_argument("--focal-px", type=float, default=0.0, metavar="F",
                        help="the images' focal length in pixels at their own width (default: the sequence's "
                             "cameras.json or the photos' EXIF)")
    camera.add_argument("--hfov-deg", type=float, default=0.0, metavar="DEG",
                        help="the images' horizontal field of view (instead of --focal-px)")
    parser.add_argument("--flip-average", action="store_true",
                        help="also show the model each image mirrored and average the two depths (test-time "
                             "post-processing; twice the inference time)")
    parser.add_argument("--colorbar", action="store_true", help="add a colour bar (metres) to the PNGs")
    parser.add_argument("--device", default="cpu", choices=["cpu", "cuda"], help="default: cpu")


def predict_folder(checkpoint: str | None, images: str, out: str, colorbar: bool = False, device: str = "cpu",
                   log=print, onnx: str | None = None, focal_px: float = 0.0, hfov_deg: float = 0.0,
                   flip_average: bool = False) -> list[Path]:
    from train.colormap import colorize_depth, depth_range, with_colorbar
    from train.image_cameras import FolderCameras
    from train.inference import OnnxPredictor, load_predictor

    folder, out = Path(images), Path(out)
    if not folder.is_dir():
        raise UserError(f"--images {folder} is not a folder")
    if focal_px < 0 or not 0 <= hfov_deg < 180:
        raise UserError("--focal-px must be a positive focal length in pixels and --hfov-deg an angle below 180")
    paths = list_images(folder)
    if not paths:
        raise UserError(f"folder {folder} holds no images (.jpg, .png, .tif)")
    predictor = OnnxPredictor(onnx) if onnx else load_predictor(checkpoint, device)
    predictor.flip_average = flip_average
    cameras = FolderCameras(folder, focal_px, hfov_deg)
    poses = [None] * len(paths)
    if predictor.attitude_input:     # every pose known before anything is written
        found = [cameras.pose(p) for p in paths]
        unposed = [p.name for p, (pose, _) in zip(paths, found) if pose is None]
        if unposed:
            raise UserError(f"this model takes the camera's attitude (trained with --attitude-input), and "
                            f"{len(unposed)} of the {len(paths)} images ({unposed[0]} first) have no pose: neither "
                            f"gimbal angles in their XMP nor a pose in a sequence's cameras.json; import the photos "
                            f"(`scenegen import-real`), reconstruct them (`scenegen gt-real`) and run predict on the "
                            f"sequence's rgb/")
        poses = [pose for pose, _ in found]
        log(f"camera attitude from {found[0][1]}")
    if predictor.camera is None:
        log("the model records no camera (trained before cameras were recorded): images are resized to its "
            f"{predictor.resolution[0]}x{predictor.resolution[1]} as it was trained")
    written, sources = [], set()
    for i, p in enumerate(paths):
        try:
            rgb = read_rgb(p)
            intr, source = cameras(p)
        except OSError as exc:
            raise UserError(f"image {p} cannot be read ({exc.__class__.__name__}); remove or replace it") from exc
        if source not in sources and predictor.camera is not None:
            sources.add(source)
            log(f"{p.name}: camera from {source}" + ("" if intr else f"; assuming the model's "
                f"{predictor.camera.hfov_deg:.1f} deg horizontal field of view (give --focal-px or --hfov-deg)"))
        depth, seen = predictor.predict_seen(rgb, intr, poses[i])
        depth = np.where(seen, depth, 0.0).astype(np.float32)
        write_depth_exr(out / "depth" / f"{p.stem}.exr", depth)
        write_png(out / "mask" / f"{p.stem}.png", np.where(seen, 255, 0).astype(np.uint8))
        near, far = depth_range(depth[seen] if seen.any() else depth)
        colour = np.where(seen[..., None], colorize_depth(depth, near, far), 0).astype(np.uint8)
        write_png(out / "color" / f"{p.stem}.png", with_colorbar(colour, near, far) if colorbar else colour)
        written.append(out / "depth" / f"{p.stem}.exr")
        if (i + 1) % 20 == 0 or i + 1 == len(paths):
            log(f"predicted {i + 1}/{len(paths)} images")
    return written


def run(args) -> int:
    predict_folder(args.checkpoint, args.images, args.out, args.colorbar, args.device, onnx=args.onnx,
                   focal_px=args.focal_px, hfov_deg=args.hfov_deg, flip_average=args.flip_average)
    return 0
