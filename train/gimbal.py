"""A drone photo's gimbal attitude, from the XMP packet its camera writes (DJI: drone-dji:GimbalYawDegree,
GimbalPitchDegree, GimbalRollDegree), and the camera-to-world rotation it gives in the project's world.

What an attitude model (`scenegen train --attitude-input`) needs at inference is the camera's pitch and roll; a
survey drone records them in every photo, so a user without a structure-from-motion reconstruction can still run
one. DJI's angles are the gimbal's attitude against the earth: yaw clockwise from true north, pitch up from the
horizon (-90 straight down), roll about the optical axis, right side down positive. The world is DESIGN.md's:
Z up, here east-north-up (X east, Y north); the camera is OpenCV's (x right, y down, z forward).

The XMP packet is parsed with the standard library's ElementTree; the DJI names are matched by local name, as
attributes of rdf:Description (DJI's own form) or as child elements (what some tools rewrite them to). The packet
is read from the file with its EXIF (train/exif.py's read_exif, PhotoExif.gimbal)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree

import numpy as np

XMP_NAMES = {"yaw": "GimbalYawDegree", "pitch": "GimbalPitchDegree", "roll": "GimbalRollDegree"}


def _local(name: str) -> str:
    """'{namespace}Name' or 'prefix:Name' -> 'Name'."""
    return name.rsplit("}", 1)[-1].rsplit(":", 1)[-1]


def gimbal_from_xmp(xmp: bytes | str) -> tuple[float, float, float] | None:
    """An XMP packet -> (yaw, pitch, roll) in degrees, or None when it lacks one of them (or is not XML)."""
    text = xmp.decode("utf-8", "replace") if isinstance(xmp, bytes) else xmp
    start, end = text.find("<x:xmpmeta"), text.rfind("</x:xmpmeta>")
    if start < 0 or end < 0:
        return None
    try:
        root = ElementTree.fromstring(text[start:end + len("</x:xmpmeta>")])
    except ElementTree.ParseError:
        return None
    found: dict[str, str] = {}
    for element in root.iter():
        found.update({_local(k): v for k, v in element.attrib.items()})
        if element.text and element.text.strip():
            found.setdefault(_local(element.tag), element.text.strip())
    try:
        angles = tuple(float(found[XMP_NAMES[k]]) for k in ("yaw", "pitch", "roll"))
    except (KeyError, ValueError):
        return None
    return angles if all(math.isfinite(a) for a in angles) else None


def gimbal_rotation(yaw_deg: float, pitch_deg: float, roll_deg: float) -> np.ndarray:
    """(3, 3) camera-to-world rotation (columns: the camera's x right, y down and z forward in east-north-up) of a
    camera with this gimbal attitude."""
    yaw, pitch, roll = np.radians([yaw_deg, pitch_deg, roll_deg])
    forward = np.array([math.sin(yaw) * math.cos(pitch), math.cos(yaw) * math.cos(pitch), math.sin(pitch)])
    right = np.array([math.cos(yaw), -math.sin(yaw), 0.0])           # level, before the roll
    down = np.cross(forward, right)
    right, down = (math.cos(roll) * right + math.sin(roll) * down,    # right side down for a positive roll
                   math.cos(roll) * down - math.sin(roll) * right)
    return np.stack([right, down, forward], axis=1)


def gimbal_pose(angles: tuple[float, float, float], position=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(4, 4) camera-to-world pose from (yaw, pitch, roll) degrees and a position in east-north-up metres."""
    pose = np.eye(4)
    pose[:3, :3] = gimbal_rotation(*angles)
    pose[:3, 3] = position
    return pose
