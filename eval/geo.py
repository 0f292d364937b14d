"""Geodesy and alignment for SfM scale: GPS (WGS-84) -> local ENU metres, the similarity fit (Umeyama; a
robust one that rejects GPS outliers; one that turns about z only), a robust plane fit, and the small rotations
that level a model.

Local ENU: x east, y north, z up, metres, around a reference point; a right-handed Z-up world, as the
project's convention asks. Accurate to centimetres over the few hundred metres a drone flight spans.
"""

from __future__ import annotations

import numpy as np

WGS84_A = 6378137.0
WGS84_E2 = 6.69437999014e-3


def geodetic_to_ecef(lat_deg, lon_deg, alt_m) -> np.ndarray:
    """(N,) latitude, longitude (degrees), ellipsoidal altitude (m) -> (N, 3) ECEF metres."""
    lat, lon = np.radians(np.asarray(lat_deg, float)), np.radians(np.asarray(lon_deg, float))
    alt = np.asarray(alt_m, float)
    n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
    return np.stack([(n + alt) * np.cos(lat) * np.cos(lon),
                     (n + alt) * np.cos(lat) * np.sin(lon),
                     (n * (1.0 - WGS84_E2) + alt) * np.sin(lat)], axis=-1)


def geodetic_to_enu(lat_deg, lon_deg, alt_m, ref: tuple[float, float, float] | None = None) -> np.ndarray:
    """(N,) geodetic -> (N, 3) east, north, up metres around ref (lat, lon, alt; default: the first point)."""
    lat, lon, alt = (np.atleast_1d(np.asarray(v, float)) for v in (lat_deg, lon_deg, alt_m))
    ref = ref or (lat[0], lon[0], alt[0])
    origin = geodetic_to_ecef(*ref)
    d = geodetic_to_ecef(lat, lon, alt) - origin
    la, lo = np.radians(ref[0]), np.radians(ref[1])
    R = np.array([[-np.sin(lo), np.cos(lo), 0.0],
                  [-np.sin(la) * np.cos(lo), -np.sin(la) * np.sin(lo), np.cos(la)],
                  [np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)]])
    return d @ R.T


def fit_similarity(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Least-squares s, R, t with dst ~ s R src + t (Umeyama 1991). src, dst: (N, 3), N >= 3."""
    src, dst = np.asarray(src, float), np.asarray(dst, float)
    if src.shape != dst.shape or src.ndim != 2 or src.shape[0] < 3:
        raise ValueError("a similarity needs at least 3 matching 3-D points")
    mu_s, mu_d = src.mean(0), dst.mean(0)
    xs, xd = src - mu_s, dst - mu_d
    var_s = (xs ** 2).sum() / len(src)
    if var_s <= 0:
        raise ValueError("the source points coincide; no scale can be fitted")
    cov = xd.T @ xs / len(src)
    U, S, Vt = np.linalg.svd(cov)
    D = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        D[2, 2] = -1.0
    R = U @ D @ Vt
    s = float(np.trace(np.diag(S) @ D) / var_s)
    t = mu_d - s * R @ mu_s
    return s, R, t


def similarity_matrix(s: float, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(4, 4) matrix of x -> s R x + t."""
    M = np.eye(4)
    M[:3, :3] = s * np.asarray(R)
    M[:3, 3] = t
    return M


def transform_pose(pose_c2w: np.ndarray, s: float, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """A camera-to-world pose moved into the new world x' = s R x + t (rotation stays orthonormal)."""
    out = np.eye(4)
    out[:3, :3] = R @ pose_c2w[:3, :3]
    out[:3, 3] = s * R @ pose_c2w[:3, 3] + t
    return out


def _whitened_residuals(s, R, t, src, dst, sigma) -> np.ndarray:
    """|s R src + t - dst| with each axis divided by its sigma."""
    return np.linalg.norm((s * src @ R.T + t - dst) / sigma, axis=1)


def fit_similarity_robust(src: np.ndarray, dst: np.ndarray, gate: float, sigma=(1.0, 1.0, 1.0), seed: int | None = 0,
                          trials: int = 200) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Similarity dst ~ s R src + t that ignores outliers; (s, R, t, inlier mask). A point is an inlier when its
    residual, divided per axis by sigma, is at most gate. RANSAC over 3-point samples (seeded), then least
    squares on the inliers until they stop changing; with fewer than 3 inliers, the least-squares fit of all."""
    src, dst, sigma = np.asarray(src, float), np.asarray(dst, float), np.asarray(sigma, float)
    rng = np.random.default_rng(seed)
    best, best_cost = None, (0, 0.0)
    for _ in range(trials if len(src) > 3 else 0):
        sample = rng.choice(len(src), 3, replace=False)
        try:
            model = fit_similarity(src[sample], dst[sample])
        except ValueError:
            continue
        r = _whitened_residuals(*model, src, dst, sigma)
        cost = (int((r <= gate).sum()), -float(np.sum(np.minimum(r, gate) ** 2)))
        if cost > best_cost:
            best, best_cost = r <= gate, cost
    inliers = best if best is not None and best.sum() >= 3 else np.ones(len(src), bool)
    for _ in range(20):
        model = fit_similarity(src[inliers], dst[inliers])
        new = _whitened_residuals(*model, src, dst, sigma) <= gate
        if new.sum() < 3 or np.array_equal(new, inliers):
            break
        inliers = new
    return (*model, _whitened_residuals(*model, src, dst, sigma) <= gate)


def fit_horizontal_similarity(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """s, R, t with dst ~ s R src + t where R turns about z only: least squares (2-D Umeyama) on x, y; the z
    offset is the mean z difference after scaling. For a Z-up src whose up is trusted more than dst's."""
    src, dst = np.asarray(src, float), np.asarray(dst, float)
    a, b = src[:, 0] + 1j * src[:, 1], dst[:, 0] + 1j * dst[:, 1]
    k = np.vdot(a - a.mean(), b - b.mean()) / np.vdot(a - a.mean(), a - a.mean())
    s, theta = float(abs(k)), float(np.angle(k))
    R = np.array([[np.cos(theta), -np.sin(theta), 0.0], [np.sin(theta), np.cos(theta), 0.0], [0.0, 0.0, 1.0]])
    t_xy = b.mean() - k * a.mean()
    return s, R, np.array([t_xy.real, t_xy.imag, float(np.mean(dst[:, 2] - s * src[:, 2]))])

def fit_plane_robust(points: np.ndarray, threshold: float, seed: int = 0, trials: int = 500):
    """RANSAC plane through (N, 3) points, refined by least squares on its inliers; (unit normal with
    normal[2] >= 0, a point on the plane, inlier mask), or None with fewer than 3 points."""
    points = np.asarray(points, float)
    if len(points) < 3:
        return None
    rng = np.random.default_rng(seed)
    best = np.zeros(len(points), bool)
    for _ in range(trials):
        a, b, c = points[rng.choice(len(points), 3, replace=False)]
        n = np.cross(b - a, c - a)
        if np.linalg.norm(n) < 1e-12:
            continue
        inliers = np.abs((points - a) @ (n / np.linalg.norm(n))) <= threshold
        if inliers.sum() > best.sum():
            best = inliers
    if best.sum() < 3:
        return None
    for _ in range(3):        # least squares on the inliers, then the inliers of that plane
        centre = points[best].mean(0)
        normal = np.linalg.svd(points[best] - centre, full_matrices=False)[2][2]
        refit = np.abs((points - centre) @ normal) <= threshold
        if refit.sum() < 3 or np.array_equal(refit, best):
            break
        best = refit
    return (normal if normal[2] >= 0 else -normal), centre, best


def rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation R with R a ~ b (unit vectors; Rodrigues). Antiparallel inputs: a half turn about x or y."""
    a, b = np.asarray(a, float) / np.linalg.norm(a), np.asarray(b, float) / np.linalg.norm(b)
    v, c = np.cross(a, b), float(a @ b)
    if c < -1.0 + 1e-12:
        axis = np.cross(a, [1.0, 0.0, 0.0])
        axis = axis if np.linalg.norm(axis) > 1e-6 else np.cross(a, [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def chain_similarity(first: tuple, second: tuple) -> tuple[float, np.ndarray, np.ndarray]:
    """(s, R, t) of x -> second(first(x)), each given as (s, R, t) of x -> s R x + t."""
    (s1, R1, t1), (s2, R2, t2) = first, second
    return s2 * s1, np.asarray(R2) @ np.asarray(R1), s2 * np.asarray(R2) @ np.asarray(t1, float) + np.asarray(t2, float)


def apply_similarity(similarity, x: np.ndarray) -> np.ndarray:
    """(N, 3) points through (s, R, t): s R x + t."""
    s, R, t = similarity
    return s * np.asarray(x, float) @ np.asarray(R).T + t


def rotation_about(R: np.ndarray, pivot: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """(1, R, t) of the rotation x -> R (x - pivot) + pivot."""
    pivot = np.asarray(pivot, float)
    return 1.0, np.asarray(R), pivot - np.asarray(R) @ pivot
