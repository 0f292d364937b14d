"""Engine-independent looks applied after rendering: haze, rain, camera motion blur, display.

All functions are plain numpy/scipy on linear RGB (H, W, 3) float32 and planar depth (H, W) in metres
(+inf where no surface was hit), so every engine produces the same weather from the same SceneSpec.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import map_coordinates
from scipy.spatial.transform import Rotation, Slerp

from render.depth import planar_to_ray_length
from render.images import linear_to_srgb, to_uint8
from scenegen.camera import Intrinsics, invert_pose
from scenegen.spec import Weather

# The sky counts as a surface this far away for the haze (the far end of a few-hundred-metre world).
SKY_HAZE_DISTANCE_M = 1000.0
# The rain look: contrast kept around the image's mean luminance, and overall brightness kept.
RAIN_CONTRAST = 0.7
RAIN_BRIGHTNESS = 0.75
RAIN_SATURATION = 0.8
REC709_LUMA = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)


def apply_haze(rgb_linear: np.ndarray, depth_planar: np.ndarray, intr: Intrinsics, weather: Weather) -> np.ndarray:
    """Koschmieder's law along each pixel's ray: L = L0 t + haze (1 - t), t = exp(-ray length / haze distance).

    rgb_linear (H, W, 3), depth_planar (H, W) with +inf for sky -> (H, W, 3) float32. Sky pixels are
    hazed as a surface SKY_HAZE_DISTANCE_M away. No-op when weather.haze_distance_m == 0.
    """
    if weather.haze_distance_m <= 0:
        return rgb_linear
    finite = np.isfinite(depth_planar)
    distance = np.where(finite, planar_to_ray_length(np.where(finite, depth_planar, 0.0), intr), SKY_HAZE_DISTANCE_M)
    transmittance = np.exp(-distance / weather.haze_distance_m).astype(np.float32)[..., None]
    haze = np.asarray(weather.haze_color, dtype=np.float32)
    return (rgb_linear * transmittance + haze * (1.0 - transmittance)).astype(np.float32)


def apply_rain_look(rgb_linear: np.ndarray, weather: Weather) -> np.ndarray:
    """Rain: less contrast (pulled towards the mean luminance), less saturation, darker. Identity without rain.

    (H, W, 3) -> (H, W, 3) float32. A cheap global grade, not a simulation of drops or streaks.
    """
    if not weather.rain:
        return rgb_linear
    luma = rgb_linear @ REC709_LUMA                                  # (H, W)
    mean = float(luma.mean())
    graded = mean + RAIN_CONTRAST * (rgb_linear - mean)
    graded_luma = (graded @ REC709_LUMA)[..., None]
    graded = graded_luma + RAIN_SATURATION * (graded - graded_luma)
    return np.clip(RAIN_BRIGHTNESS * graded, 0.0, None).astype(np.float32)


def interpolate_poses(pose_start: np.ndarray, pose_mid: np.ndarray, pose_end: np.ndarray,
                      times: np.ndarray) -> np.ndarray:
    """Camera-to-world poses at shutter times in [0, 1] (0 open, 0.5 mid, 1 close): slerp + linear. -> (T, 4, 4)."""
    keys = np.stack([pose_start, pose_mid, pose_end]).astype(np.float64)
    key_times = np.array([0.0, 0.5, 1.0])
    rotations = Slerp(key_times, Rotation.from_matrix(keys[:, :3, :3]))(times).as_matrix()
    out = np.tile(np.eye(4), (len(times), 1, 1))
    out[:, :3, :3] = rotations
    for axis in range(3):
        out[:, axis, 3] = np.interp(times, key_times, keys[:, axis, 3])
    return out


def reproject_pixels(depth_planar: np.ndarray, intr: Intrinsics, pose_src: np.ndarray,
                     pose_dst: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where each pixel of a source view lands in a destination view of the same camera.

    depth_planar (H, W) of the source view (+inf = sky: a direction, moved by rotation only); poses
    (4, 4) camera-to-world, OpenCV axes -> (u, v, in_front), each (H, W): destination pixel coordinates
    (pixel-centre origin) and whether the point lies in front of the destination camera.
    """
    rays = intr.pixel_rays()                                          # (H, W, 3), z = 1
    finite = np.isfinite(depth_planar) & (depth_planar > 0)
    inverse_depth = np.where(finite, 1.0 / np.where(finite, depth_planar, 1.0), 0.0)
    points = np.concatenate([rays, inverse_depth[..., None]], axis=-1)     # homogeneous, scaled by 1/z
    p = points @ (invert_pose(pose_dst) @ np.asarray(pose_src, dtype=np.float64)).T
    in_front = p[..., 2] > 1e-9
    z = np.where(in_front, p[..., 2], 1.0)
    return intr.fx * p[..., 0] / z + intr.cx, intr.fy * p[..., 1] / z + intr.cy, in_front


def sample_bilinear(image: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """image (H, W, C) sampled at pixel coordinates u, v (H', W') with edge clamping -> (H', W', C)."""
    return np.stack([map_coordinates(image[..., c], [v, u], order=1, mode="nearest")
                     for c in range(image.shape[2])], axis=-1)


def motion_blur(rgb_linear: np.ndarray, depth_planar: np.ndarray, intr: Intrinsics, pose_mid: np.ndarray,
                pose_start: np.ndarray, pose_end: np.ndarray, steps: int = 8) -> np.ndarray:
    """Camera motion blur of a mid-exposure frame from its exact depth and the shutter open/close poses.

    rgb_linear (H, W, 3), depth_planar (H, W) (+inf = sky, moved by rotation only), poses (4, 4)
    camera-to-world with OpenCV axes -> (H, W, 3) float32. Each pixel's surface point is projected into
    ``steps`` sub-frame cameras spread over the shutter; the pixel averages the mid frame sampled back
    along that flow (I_t(q) ~ I_mid(q - flow_t(q))).

    Why a post-process and not the engine's own motion blur: the stored depth and pose must be those of
    mid-exposure. A renderer's depth pass is written from one sample, taken at a random time within the
    shutter, so with in-engine blur the depth would not match the stored pose. Blurring afterwards keeps
    depth and pose exact and the blur the same for every engine.
    """
    h, w = depth_planar.shape
    grid_v, grid_u = np.mgrid[0:h, 0:w].astype(np.float64)
    times = (np.arange(steps) + 0.5) / steps
    out = np.zeros(rgb_linear.shape, dtype=np.float64)
    for pose_t in interpolate_poses(pose_start, pose_mid, pose_end, times):
        u, v, in_front = reproject_pixels(depth_planar, intr, pose_mid, pose_t)
        flow_u = np.where(in_front, u - grid_u, 0.0)
        flow_v = np.where(in_front, v - grid_v, 0.0)
        out += sample_bilinear(rgb_linear, grid_u - flow_u, grid_v - flow_v)
    return (out / steps).astype(np.float32)


def filmic_curve(x: np.ndarray) -> np.ndarray:
    """A filmic tone curve (Narkowicz's fit of the ACES curve): toe, linear mid-tones, soft shoulder to 1."""
    x = np.maximum(x, 0.0)
    return np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)


# A sunny clear-sky scene (sun strength 3-5) puts grass and soil at linear 0.1-0.4: this keeps them mid-tone.
DEFAULT_EXPOSURE = 1.0


def saturate(display_linear: np.ndarray, saturation: float) -> np.ndarray:
    """A camera's colour saturation on its tone-mapped (display-linear, 0-1) image: each pixel's distance from its
    own Rec. 709 luma times ``saturation``, the luma kept; 1 leaves the image as it is."""
    luma = display_linear @ REC709_LUMA.astype(display_linear.dtype)
    return np.clip(luma[..., None] + saturation * (display_linear - luma[..., None]), 0.0, 1.0)


def display_transform(rgb_linear: np.ndarray, exposure: float = DEFAULT_EXPOSURE, saturation: float = 1.0) -> np.ndarray:
    """Scene-linear (H, W, 3) -> display (H, W, 3) uint8 sRGB: exposure, filmic curve, the camera's saturation (1 =
    none), sRGB encoding."""
    toned = filmic_curve(np.asarray(rgb_linear, dtype=np.float64) * exposure)
    if saturation != 1.0:
        toned = saturate(toned, saturation)
    return to_uint8(linear_to_srgb(toned))
