"""A drone photo's gimbal attitude (XMP) -> camera pose: the rotation against directions worked out by hand, the
XMP forms DJI and other tools write, import-real writing the poses (positioned by GPS). Predict on such photos:
tests/test_attitude_input.py."""

import json
import math

import numpy as np
import pytest
from PIL import Image

from train.exif import read_exif
from train.gimbal import gimbal_from_xmp, gimbal_pose, gimbal_rotation

RDF = 'xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#"'
DJI = 'xmlns:drone-dji="http://www.dji.com/drone-dji/1.0/"'


def dji_xmp(yaw, pitch, roll, as_elements=False) -> bytes:
    """An XMP packet in DJI's form (angles as attributes of rdf:Description) or with the angles as elements."""
    names = {"GimbalYawDegree": yaw, "GimbalPitchDegree": pitch, "GimbalRollDegree": roll}
    if as_elements:
        body = f"<rdf:Description {DJI}>" + "".join(f"<drone-dji:{k}>{v:+.2f}</drone-dji:{k}>"
                                                    for k, v in names.items()) + "</rdf:Description>"
    else:
        body = f"<rdf:Description {DJI} " + " ".join(f'drone-dji:{k}="{v:+.2f}"' for k, v in names.items()) + "/>"
    return (f'<?xpacket begin="" id="W5M0MpCehiHzreSzNTczkc9d"?><x:xmpmeta xmlns:x="adobe:ns:meta/">'
            f"<rdf:RDF {RDF}>{body}</rdf:RDF></x:xmpmeta><?xpacket end=\"w\"?>").encode()


def write_drone_photo(path, rgb, angles, gps=None):
    """A JPEG with the gimbal angles in its XMP and, optionally, (lat, lon, alt) in its EXIF GPS."""
    exif = Image.Exif()
    if gps is not None:
        def dms(value):
            seconds = round(abs(value) * 3600.0, 3)
            return (float(seconds // 3600), float(seconds % 3600 // 60), round(seconds % 60, 3))
        exif.get_ifd(0x8825).update({1: "N" if gps[0] >= 0 else "S", 2: dms(gps[0]),
                                     3: "E" if gps[1] >= 0 else "W", 4: dms(gps[1]), 5: 0, 6: float(gps[2])})
    Image.fromarray(rgb).save(path, exif=exif, xmp=dji_xmp(*angles), quality=95)


@pytest.mark.parametrize("yaw, pitch, roll", [(0, -89.5, 0), (37, -30, 0), (-120, -55, 4), (200, 10, -7)])
def test_the_rotation_is_a_camera_looking_where_the_gimbal_says(yaw, pitch, roll):
    R = gimbal_rotation(yaw, pitch, roll)
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(R), 1.0)
    right, down, forward = R.T
    # forward: `pitch` above the horizon, heading `yaw` clockwise from north (east = +x, north = +y)
    assert math.isclose(math.degrees(math.asin(forward[2])), pitch, abs_tol=1e-9)
    if abs(pitch) < 89:
        assert math.isclose(math.degrees(math.atan2(forward[0], forward[1])) % 360, yaw % 360, abs_tol=1e-9)
    # roll, about the optical axis: the image's right turned by `roll` degrees from the level right toward down
    level_right = np.cross(forward, [0.0, 0.0, 1.0])
    level_right /= np.linalg.norm(level_right)
    level_down = np.cross(forward, level_right)
    assert math.isclose(math.degrees(math.atan2(right @ level_down, right @ level_right)), roll, abs_tol=1e-9)
    assert down[2] < 0                                   # the image's down points down for these attitudes


def test_nadir_with_yaw_zero_puts_north_at_the_top_of_the_image():
    R = gimbal_rotation(0, -90, 0)
    assert np.allclose(R[:, 2], [0, 0, -1]) and np.allclose(-R[:, 1], [0, 1, 0]) and np.allclose(R[:, 0], [1, 0, 0])


def test_the_attitude_map_of_a_gimbal_pose_has_the_gimbal_pitch_on_the_optical_axis():
    import torch

    from scenegen.camera import Intrinsics
    from train.attitude import attitude_maps, up_in_camera

    K = Intrinsics.from_fov(70.0, 65, 49).K            # odd size: a pixel on the optical axis
    for pitch in (-90.0, -41.0, -17.0):
        up = torch.tensor(up_in_camera(gimbal_pose((123.0, pitch, 0.0))), dtype=torch.float32)[None]
        sin_elevation = attitude_maps(torch.tensor(K, dtype=torch.float32)[None], up, 49, 65)[0, 0]
        assert math.isclose(float(sin_elevation[24, 32]), math.sin(math.radians(pitch)), abs_tol=1e-5)


def test_xmp_in_dji_form_in_element_form_and_broken():
    assert gimbal_from_xmp(dji_xmp(-12.5, -30.1, 0.0)) == (-12.5, -30.1, 0.0)
    assert gimbal_from_xmp(dji_xmp(90.0, -88.0, 1.5, as_elements=True).decode()) == (90.0, -88.0, 1.5)
    no_roll = dji_xmp(1, -2, 3).replace(b'drone-dji:GimbalRollDegree="+3.00"', b"")
    assert gimbal_from_xmp(no_roll) is None
    assert gimbal_from_xmp(b"<x:xmpmeta xmlns:x='adobe:ns:meta/'><unclosed></x:xmpmeta>") is None
    assert gimbal_from_xmp(b"no xmp here") is None
    assert gimbal_from_xmp(dji_xmp(float("nan"), -30, 0)) is None


def test_the_gimbal_of_a_jpeg_and_none_without_xmp(tmp_path):
    rgb = np.full((32, 48, 3), 120, np.uint8)
    write_drone_photo(tmp_path / "a.jpg", rgb, (45.0, -60.0, 2.0))
    assert read_exif(tmp_path / "a.jpg").gimbal == (45.0, -60.0, 2.0)
    Image.fromarray(rgb).save(tmp_path / "b.jpg")
    assert read_exif(tmp_path / "b.jpg").gimbal is None


def test_import_real_writes_gimbal_poses_at_their_gps_positions(tmp_path):
    from scenegen.cli import main

    rng = np.random.default_rng(0)
    photos = tmp_path / "photos"
    photos.mkdir()
    lat0, lon0 = 41.4, -81.9
    for i in range(4):               # 1e-4 deg of latitude apart: 11.1 m north each
        write_drone_photo(photos / f"DJI_{i:04d}.jpg", rng.integers(0, 255, (48, 64, 3), np.uint8),
                          (10.0 * i, -35.0, 0.5), gps=(lat0 + 1e-4 * i, lon0, 120.0))
    assert main(["import-real", str(photos), "--out", str(tmp_path / "seq"), "--focal-mm", "4.5",
                 "--sensor-mm", "6.2"]) == 0
    frames = json.loads((tmp_path / "seq" / "cameras.json").read_text())["frames"]
    assert len(frames) == 4
    for i, f in enumerate(frames):
        pose = np.array(f["camera_to_world"])
        assert np.allclose(pose[:3, :3], gimbal_rotation(10.0 * i, -35.0, 0.5), atol=1e-9)
        assert np.allclose(pose[:3, 3], [0.0, 11.1 * i, 0.0], atol=0.1 * i + 0.02), pose[:3, 3]
