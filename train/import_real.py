"""`scenegen import-real`: a folder of photos or a video file -> a sequence folder (rgb, cameras.json with K
from flags, a COLMAP model or EXIF, in that order, meta.json), with cuts from numbering, capture time and GPS as
segments. Photos whose XMP holds a drone's gimbal attitude (train/gimbal.py) get a camera-to-world pose: that
rotation, at their GPS position in east-north-up metres from the first photo (or at the origin without GPS); others
get none. `scenegen gt-real` replaces them with its reconstruction's."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from render.images import list_images, read_rgb
from render.output_folder import is_empty
from render.sequence import INCOMPLETE_MARKER, SequenceWriter
from scenegen.camera import Intrinsics
from scenegen.config import add_dataclass_arguments, resolve_config, to_json
from scenegen.errors import UserError
from train.colmap_intrinsics import colmap_intrinsics
from train.cuts import ShotChangeDetector, find_cuts, frame_number
from train.exif import PhotoExif, read_exif
from train.gimbal import gimbal_pose

HELP = "turn a folder of photos or a video into a sequence folder"


@dataclass
class ImportConfig:
    out: str = ""
    fps: float = 0.0           # video: frames per second to keep (0 = every frame)
    focal_mm: float = 0.0      # focal length (mm); with sensor_mm, overrides EXIF
    sensor_mm: float = 0.0     # sensor width (mm)
    colmap: str = ""           # COLMAP model folder to take the intrinsics from (instead of EXIF)
    resolution: str = ""       # WxH to resize to (intrinsics scaled); empty: keep the source size


def add_arguments(parser) -> None:
    parser.add_argument("src", metavar="SRC", help="folder of photos, or a video file")
    add_dataclass_arguments(parser, ImportConfig, help_texts={
        "out": "sequence folder to write", "fps": "video frames per second to keep (0 = all)",
        "focal_mm": "focal length in mm (with --sensor-mm; overrides EXIF)", "sensor_mm": "sensor width in mm",
        "colmap": "COLMAP model folder (cameras/images/points3D .bin or .txt) to take intrinsics from",
        "resolution": "resize to WxH (e.g. 384x288); intrinsics are scaled"})


def _target_size(cfg: ImportConfig, width: int, height: int) -> tuple[int, int]:
    if not cfg.resolution:
        return width, height
    try:
        w, h = (int(v) for v in cfg.resolution.lower().split("x"))
    except ValueError:
        raise UserError(f"--resolution {cfg.resolution!r} is not WIDTHxHEIGHT, e.g. 384x288") from None
    if w <= 0 or h <= 0:
        raise UserError(f"--resolution {cfg.resolution} must be positive")
    return w, h


def _given_intrinsics(cfg: ImportConfig, width: int, height: int, names: list[str] | None,
                      log=print) -> tuple[Intrinsics | None, str]:
    """Intrinsics from the flags or from --colmap, and which; (None, "") when neither is given."""
    if bool(cfg.focal_mm) != bool(cfg.sensor_mm):
        raise UserError("give --focal-mm and --sensor-mm together")
    if cfg.focal_mm and not (cfg.focal_mm > 0 and cfg.sensor_mm > 0 and math.isfinite(cfg.focal_mm + cfg.sensor_mm)):
        raise UserError(f"--focal-mm {cfg.focal_mm} and --sensor-mm {cfg.sensor_mm} must both be positive lengths in "
                        f"millimetres (e.g. --focal-mm 4.5 --sensor-mm 6.17)")
    if cfg.focal_mm and cfg.colmap:
        raise UserError("give either --focal-mm/--sensor-mm or --colmap, not both")
    if cfg.focal_mm:
        return Intrinsics.from_focal_mm(cfg.focal_mm, cfg.sensor_mm, width, height), "flags"
    if cfg.colmap:
        return colmap_intrinsics(cfg.colmap, names, width, height, log), "colmap"
    return None, ""


def _resize(rgb: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    if rgb.shape[1::-1] == size:
        return rgb
    return np.asarray(Image.fromarray(rgb).resize(size, Image.Resampling.LANCZOS))


def photo_folder(folder: Path, log=print) -> Path:
    """The folder that holds the photos: folder itself, or the images/ of a photogrammetry project
    (OpenDroneMap, COLMAP, Meshroom keep them there) when folder has none of its own."""
    if not list_images(folder) and (folder / "images").is_dir() and list_images(folder / "images"):
        log(f"{folder} is a photogrammetry project: taking the photos from {folder / 'images'}")
        return folder / "images"
    return folder


def gimbal_poses(exifs: list[PhotoExif]) -> list[np.ndarray | None]:
    """Each photo's camera-to-world pose from its gimbal attitude (None without one), positioned by GPS in
    east-north-up metres around the first photo where every photo has a GPS fix, else at the origin."""
    from eval.geo import geodetic_to_enu

    positions = np.zeros((len(exifs), 3))
    if exifs and all(e.gps is not None for e in exifs):
        positions = geodetic_to_enu(*np.array([e.gps for e in exifs]).T)
    return [None if e.gimbal is None else gimbal_pose(e.gimbal, positions[i]) for i, e in enumerate(exifs)]


def import_photos(folder: Path, cfg: ImportConfig, log=print) -> Path:
    folder = photo_folder(folder, log)
    paths = list_images(folder)
    if not paths:
        raise UserError(f"folder {folder} holds no images (.jpg, .png, .tif); point SRC at the folder of photos")
    sizes = {}
    for p in paths:
        try:
            with Image.open(p) as im:
                sizes[p] = im.size
        except OSError as exc:
            raise UserError(f"image {p} cannot be read ({exc.__class__.__name__}); remove or replace it") from exc
    if len(set(sizes.values())) > 1:
        (w0, h0), other = sizes[paths[0]], next(p for p in paths if sizes[p] != sizes[paths[0]])
        raise UserError(f"images of different sizes in {folder}: {paths[0].name} is {w0}x{h0} but {other.name} is "
                        f"{sizes[other][0]}x{sizes[other][1]}; import each camera's photos as its own sequence")
    width, height = sizes[paths[0]]
    exifs = [read_exif(p) for p in paths]
    intr, source = _given_intrinsics(cfg, width, height, [p.name for p in paths], log)
    if intr is None:
        fx = exifs[0].fx_at(width)
        if fx is None:
            raise UserError(f"{paths[0].name} has no EXIF focal length and sensor size; give --focal-mm and "
                            f"--sensor-mm, or --colmap MODEL")
        intr, source = Intrinsics(fx, fx, (width - 1) / 2.0, (height - 1) / 2.0, width, height), "exif"
    segments, reasons = find_cuts([frame_number(p.stem) for p in paths], [e.capture_time for e in exifs],
                                  [e.gps for e in exifs])
    times = [e.capture_time for e in exifs]
    t0 = times[0] if all(t is not None for t in times) else None
    size = _target_size(cfg, width, height)
    writer = SequenceWriter(cfg.out, intr.scaled(*size), None, {
        "kind": "real", "source": str(folder), "intrinsics_from": source, "cuts": reasons,
        "source_size": [width, height], "import_config": to_json(cfg)})
    poses = gimbal_poses(exifs)
    for i, (p, exif) in enumerate(zip(paths, exifs)):
        rec = writer.record_for(i, poses[i], None if t0 is None else times[i] - t0, segments[i], with_depth=False)
        rec.extra["source"] = p.name
        if exif.gps is not None:
            rec.extra["gps"] = {"latitude": exif.gps[0], "longitude": exif.gps[1], "altitude": exif.gps[2]}
        writer.write_frame(rec, _resize(read_rgb(p), size))
    writer.finish()
    log(f"imported {len(paths)} photos into {cfg.out} ({size[0]}x{size[1]}, fx {intr.scaled(*size).fx:.1f} px from "
        f"{source}); {segments[-1] + 1} segments (cuts: {', '.join(f'{k} {len(v)}' for k, v in reasons.items())})")
    posed = sum(p is not None for p in poses)
    if posed:
        log(f"camera attitude from the gimbal angles in the XMP of {posed} of {len(paths)} photos (poses in "
            f"cameras.json; `scenegen gt-real` replaces them with its reconstruction's)")
    return Path(cfg.out)


def import_video(path: Path, cfg: ImportConfig, log=print) -> Path:
    import av

    try:
        container = av.open(str(path))
        stream = container.streams.video[0]
    except (av.error.FFmpegError, IndexError, OSError) as exc:
        raise UserError(f"video {path} cannot be decoded ({exc.__class__.__name__}); check the file or convert it "
                        f"to MP4 (H.264)") from exc
    writer, next_t, count, intr, source = None, 0.0, 0, None, ""
    shots, segment, shot_cuts = ShotChangeDetector(), 0, []
    try:
        for frame in container.decode(stream):
            t = float(frame.time if frame.time is not None else count / float(stream.average_rate or 25))
            if cfg.fps and t + 1e-6 < next_t:
                continue
            next_t = t + (1.0 / cfg.fps if cfg.fps else 0.0)
            rgb = frame.to_ndarray(format="rgb24")
            if writer is None:
                height, width = rgb.shape[:2]
                intr, source = _given_intrinsics(cfg, width, height, None, log)
                if intr is None:
                    raise UserError(f"video {path} has no EXIF intrinsics; give --focal-mm and --sensor-mm, "
                                    f"or --colmap MODEL")
                size = _target_size(cfg, width, height)
                writer = SequenceWriter(cfg.out, intr.scaled(*size), None, {
                    "kind": "real", "source": str(path), "intrinsics_from": source, "source_size": [width, height],
                    "import_config": to_json(cfg)})
            if shots.starts_new_shot(rgb):
                segment += 1
                shot_cuts.append(count)
            writer.write_frame(writer.record_for(count, None, t, segment, with_depth=False), _resize(rgb, size))
            count += 1
    except av.error.FFmpegError as exc:
        raise UserError(f"video {path} cannot be decoded ({exc.__class__.__name__}); check the file or convert it "
                        f"to MP4 (H.264)") from exc
    finally:
        container.close()
    if writer is None:
        raise UserError(f"video {path} holds no decodable frames; check the file")
    writer.update_meta(cuts={"shot change": shot_cuts})
    writer.finish()
    log(f"imported {count} video frames into {cfg.out} ({size[0]}x{size[1]}, fx {intr.scaled(*size).fx:.1f} px "
        f"from {source}); {segment + 1} segments ({len(shot_cuts)} shot changes)")
    return Path(cfg.out)


def _interrupted_import(out: Path) -> bool:
    """An import that was stopped before it finished (it is simply done again)."""
    try:
        return (out / INCOMPLETE_MARKER).exists() and json.loads((out / "meta.json").read_text()).get("kind") == "real"
    except (OSError, ValueError, AttributeError):
        return False


def import_real(src: str | Path, cfg: ImportConfig, log=print) -> Path:
    src = Path(src)
    if not cfg.out:
        raise UserError("--out is required: the sequence folder to write")
    if not src.exists():
        raise UserError(f"{src} does not exist; give a folder of photos or a video file")
    if not (math.isfinite(cfg.fps) and cfg.fps >= 0):
        raise UserError(f"--fps {cfg.fps} must be 0 (every frame) or a positive number of frames per second")
    out = Path(cfg.out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out} is a file, not a folder; choose another --out")
    if not is_empty(out) and not _interrupted_import(out):
        raise UserError(f"--out {out} already holds other data; choose another --out (an import never writes into a "
                        f"finished sequence or a folder of other files)")
    return import_photos(src, cfg, log) if src.is_dir() else import_video(src, cfg, log)


def run(args) -> int:
    cfg = resolve_config(ImportConfig, args)
    import_real(args.src, cfg)
    return 0
