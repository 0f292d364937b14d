"""EXIF facts of a photo that the importer needs: focal length -> fx in pixels, capture time, GPS position; and from
its XMP the gimbal attitude a drone records (train/gimbal.py)."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from PIL import ExifTags, Image

from scenegen.errors import UserError
from train.gimbal import gimbal_from_xmp

EXIF_IFD, GPS_IFD = 0x8769, 0x8825
MM_PER_UNIT = {2: 25.4, 3: 10.0, 4: 1.0, 5: 0.001}  # FocalPlaneResolutionUnit: inch, cm, mm, micrometre
FULL_FRAME_WIDTH_MM = 36.0


@dataclass
class PhotoExif:
    focal_mm: float | None = None
    focal_35mm: float | None = None
    focal_plane_px_per_mm: float | None = None
    exif_width: int | None = None            # the width the focal-plane resolution refers to (original image)
    capture_time: float | None = None        # POSIX seconds (local time of the camera clock)
    gps: tuple[float, float, float] | None = None  # latitude, longitude (degrees), altitude (metres)
    gimbal: tuple[float, float, float] | None = None  # yaw, pitch, roll (degrees; XMP, train/gimbal.py)

    def fx_at(self, width: int) -> float | None:
        """Focal length in pixels for the image resized to `width`; None when EXIF cannot tell."""
        if self.focal_mm and self.focal_plane_px_per_mm and self.exif_width:
            return self.focal_mm * self.focal_plane_px_per_mm * width / self.exif_width
        if self.focal_35mm:
            return self.focal_35mm / FULL_FRAME_WIDTH_MM * width
        return None


def _float(value) -> float | None:
    try:
        return float(value)
    except (TypeError, ValueError, ZeroDivisionError):
        return None


def _degrees(dms, ref) -> float | None:
    try:
        value = float(dms[0]) + float(dms[1]) / 60.0 + float(dms[2]) / 3600.0
    except (TypeError, ValueError, IndexError, ZeroDivisionError):
        return None
    return -value if str(ref).upper() in ("S", "W") else value


def _capture_time(exif_ifd: dict, base: dict) -> float | None:
    text = exif_ifd.get("DateTimeOriginal") or base.get("DateTime")
    if not text:
        return None
    try:
        t = datetime.strptime(str(text).strip("\x00 "), "%Y:%m:%d %H:%M:%S").timestamp()
    except ValueError:
        return None
    sub = str(exif_ifd.get("SubsecTimeOriginal") or "").strip("\x00 ")
    return t + (float(f"0.{sub}") if sub.isdigit() else 0.0)


def read_exif(path: str | Path) -> PhotoExif:
    """Whatever of PhotoExif the file's EXIF holds (missing tags stay None)."""
    try:
        with Image.open(path) as im:
            raw = im.getexif()
            width = im.width
            xmp = im.info.get("xmp")
    except (OSError, SyntaxError, ValueError) as exc:  # PIL reads to the end for PNG's eXIf chunk: truncation shows here
        raise UserError(f"image {path} cannot be read ({exc}); remove or replace it") from exc
    base = {ExifTags.TAGS.get(k, k): v for k, v in raw.items()}
    ifd = {ExifTags.TAGS.get(k, k): v for k, v in raw.get_ifd(EXIF_IFD).items()}
    gps_raw = {ExifTags.GPSTAGS.get(k, k): v for k, v in raw.get_ifd(GPS_IFD).items()}
    out = PhotoExif(focal_mm=_float(ifd.get("FocalLength")), focal_35mm=_float(ifd.get("FocalLengthIn35mmFilm")))
    res, unit = _float(ifd.get("FocalPlaneXResolution")), int(ifd.get("FocalPlaneResolutionUnit", 2) or 2)
    if res and unit in MM_PER_UNIT:
        out.focal_plane_px_per_mm = res / MM_PER_UNIT[unit]
        out.exif_width = int(ifd.get("ExifImageWidth") or width)
    out.capture_time = _capture_time(ifd, base)
    out.gimbal = gimbal_from_xmp(xmp) if xmp else None
    lat = _degrees(gps_raw.get("GPSLatitude"), gps_raw.get("GPSLatitudeRef", "N"))
    lon = _degrees(gps_raw.get("GPSLongitude"), gps_raw.get("GPSLongitudeRef", "E"))
    if lat is not None and lon is not None:
        alt = _float(gps_raw.get("GPSAltitude")) or 0.0
        out.gps = (lat, lon, -alt if gps_raw.get("GPSAltitudeRef") in (1, b"\x01") else alt)
    return out
