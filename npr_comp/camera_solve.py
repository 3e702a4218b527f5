"""Recover a pinhole camera from a world-space position pass.

Blender (and other renderers) write a ``Position`` AOV, the world-space
point seen at each pixel, but no camera matrices in the EXR header. Every
valid pixel is a 3-D/2-D correspondence, so the camera can be solved for:

1. pick the pixels with a real surface whose 3x3 neighbourhood is valid
   too (silhouette pixels of a filtered pass blend surfaces), and a
   deterministic random subsample of them;
2. solve the 3x4 projection ``P`` by the Hartley-normalised direct linear
   transform (DLT) and decompose it, ``P = K [R | t]`` (RQ decomposition,
   signs fixed so that ``K`` has a positive diagonal, ``det R = +1`` and
   the points lie in front of the camera); samples that reproject far
   worse than the median (blended pixels of a filtered pass) are dropped
   and the DLT solved again;
3. refine a constrained pinhole (one focal length, pixels of the given
   aspect, zero skew, free principal point, 6-dof pose) by non-linear
   least squares on the reprojection error, and keep it when it fits
   better.

Pixel centres follow :mod:`npr_comp.camera`: pixel ``(row r, col c)`` of a
``W x H`` display window is at NDC ``((c + 0.5) / W, (r + 0.5) / H)``, NDC y
down. Reprojection errors are measured in pixels, between the projected
point and the centre of the pixel that holds it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParamError
from .image import Camera

__all__ = ["CameraFit", "camera_from_positions"]

MIN_SAMPLES = 12
"""Fewest correspondences a fit is attempted with (the DLT needs 6; noise needs more)."""

_FLIP_YZ = np.diag([1.0, -1.0, -1.0])  # computer-vision camera (y down, +z forward) <-> npr_comp (y up, -z forward)
_NEAR, _FAR = 0.1, 1000.0  # only set the (unused) NDC z row, as perspective_to_ndc's defaults
_NULL_GAP = 1e-7  # relative size of the second-smallest DLT singular value below which P is not unique
_FLAT = 1e-5  # relative spread of the points out of their best plane below which they are coplanar
_TRIM_ROUNDS, _TRIM_FACTOR, _TRIM_FLOOR_PX, _TRIM_KEEP = 4, 5.0, 0.05, 0.5  # outlier rejection, see _robust_dlt


@dataclass(frozen=True)
class CameraFit:
    """A camera solved from a position pass, with its fit error.

    Parameters
    ----------
    camera : Camera
        ``world_to_camera`` (rigid, column convention, looking along -z),
        ``world_to_ndc`` (OpenEXR NDC after the divide by w, y down; w is
        the depth along the view axis) and ``yfov`` (radians,
        ``2 atan(H / (2 f_y))``); ``near`` and ``far`` are None.
    rms_px, max_px : float
        Root-mean-square and largest reprojection error over the samples
        used, in pixels.
    samples : int
        Number of correspondences (pixels) used: the subsample less the
        outliers that were dropped.
    source : str
        ``"position pass (DLT)"`` or ``"position pass (DLT + refinement)"``.
    """

    camera: Camera
    rms_px: float
    max_px: float
    samples: int
    source: str = "position pass (DLT)"


# ---------------------------------------------------------------------------
# sample selection
# ---------------------------------------------------------------------------
def _finite(p: np.ndarray) -> np.ndarray:
    # per channel: reducing over the last (strided) axis is ~10x slower
    return np.isfinite(p[..., 0]) & np.isfinite(p[..., 1]) & np.isfinite(p[..., 2])


def _default_valid(p: np.ndarray) -> np.ndarray:
    return _finite(p) & ((p[..., 0] != 0) | (p[..., 1] != 0) | (p[..., 2] != 0))


def _interior(valid: np.ndarray) -> np.ndarray:
    """Pixels whose whole 3x3 neighbourhood (inside the image) is valid."""
    h, w = valid.shape
    pad = np.zeros((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = valid
    out = valid.copy()
    for dr in (0, 1, 2):
        for dc in (0, 1, 2):
            out &= pad[dr : dr + h, dc : dc + w]
    return out


def _samples(
    position: np.ndarray, valid: np.ndarray, max_samples: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """World points ``(N, 3)`` and their pixel centres ``(N, 2)`` as ``(col, row)``, float64."""
    inner = _interior(valid)
    n_valid, n_inner = int(valid.sum()), int(inner.sum())
    use = inner if n_inner >= max(MIN_SAMPLES, min(1000, n_valid // 4)) else valid
    flat = np.flatnonzero(use.ravel())
    if len(flat) > max_samples:
        pick = np.random.default_rng(seed).choice(len(flat), max_samples, replace=False)
        flat = flat[np.sort(pick)]
    rows, cols = np.divmod(flat, valid.shape[1])
    world = position.reshape(-1, 3)[flat].astype(np.float64)
    return world, np.c_[cols, rows].astype(np.float64)


# ---------------------------------------------------------------------------
# DLT and decomposition
# ---------------------------------------------------------------------------
def _normaliser(x: np.ndarray) -> np.ndarray | None:
    """Hartley similarity: centroid to 0, mean distance to sqrt(dim)."""
    d = x.shape[1]
    c = x.mean(axis=0)
    s = float(np.mean(np.linalg.norm(x - c, axis=1)))
    if not (math.isfinite(s) and s > 0):
        return None
    t = np.eye(d + 1)
    t[:d, :d] *= math.sqrt(d) / s
    t[:d, d] = -c * math.sqrt(d) / s
    return t


def _coplanar(world: np.ndarray) -> bool:
    c = world - world.mean(axis=0)
    sv = np.linalg.svd(c, compute_uv=False)
    return not (sv[0] > 0 and sv[2] > _FLAT * sv[0])


def _dlt(world: np.ndarray, pix: np.ndarray) -> np.ndarray | None:
    """Projection ``P`` (3x4, pixel coordinates) or None when it is not unique."""
    tw, tp = _normaliser(world), _normaliser(pix)
    if tw is None or tp is None:
        return None
    xw = world @ tw[:3, :3].T + tw[:3, 3]
    xp = pix @ tp[:2, :2].T + tp[:2, 2]
    n = len(xw)
    xh = np.c_[xw, np.ones(n)]
    a = np.zeros((2 * n, 12))
    a[0::2, 0:4] = xh
    a[0::2, 8:12] = -xp[:, :1] * xh
    a[1::2, 4:8] = xh
    a[1::2, 8:12] = -xp[:, 1:2] * xh
    if not np.all(np.isfinite(a)):
        return None
    _, sv, vt = np.linalg.svd(a, full_matrices=False)
    if not (sv[0] > 0 and sv[-2] > _NULL_GAP * sv[0]):
        return None  # a second (near-)null direction: the points do not pin P down
    pn = vt[-1].reshape(3, 4)
    return np.linalg.inv(tp) @ pn @ tw


def _rq(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``m = r @ q``, r upper triangular with a positive diagonal, q orthogonal."""
    flip = np.eye(3)[::-1]
    q, r = np.linalg.qr((flip @ m).T)
    r = flip @ r.T @ flip
    q = flip @ q.T
    s = np.diag(np.sign(np.where(np.diag(r) == 0, 1.0, np.diag(r))))
    return r @ s, s @ q


def _decompose(p: np.ndarray, world: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``K`` (``K[2, 2] = 1``), ``R`` (det +1) and ``t`` of a computer-vision camera, or None."""
    m = p[:, :3]
    det = np.linalg.det(m)
    if not (math.isfinite(det) and det != 0):
        return None
    p = p if det > 0 else -p
    k, r = _rq(p[:, :3])
    if not (k[2, 2] > 0 and np.linalg.det(r) > 0):
        return None
    t = np.linalg.solve(k, p[:, 3])
    k = k / k[2, 2]
    depth = world @ r[2] + t[2]
    if not np.mean(depth > 0) > 0.99:
        return None  # points behind the camera: a mirrored or inconsistent position pass
    return k, r, t


def _robust_dlt(
    world: np.ndarray, pix: np.ndarray
) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray, np.ndarray] | None:
    """DLT camera, refitted without outliers (blended pixels of a filtered pass).

    A sample is an outlier when its reprojection error exceeds
    ``max(_TRIM_FLOOR_PX, _TRIM_FACTOR * median)``; at most ``_TRIM_ROUNDS``
    refits, and never down to fewer than ``_TRIM_KEEP`` of the samples. On
    point-sampled passes (errors ~1e-5 px) nothing is dropped.
    """
    n0 = len(world)
    dec = None
    for _ in range(_TRIM_ROUNDS):
        pm = _dlt(world, pix)
        dec = None if pm is None else _decompose(pm, world)
        if dec is None:
            return None
        err = _errors(*dec, world, pix)
        keep = err <= max(_TRIM_FLOOR_PX, _TRIM_FACTOR * float(np.median(err)))
        n = int(keep.sum())
        if n == len(world) or n < max(MIN_SAMPLES, _TRIM_KEEP * n0) or _coplanar(world[keep]):
            break
        world, pix = world[keep], pix[keep]
    return (dec, world, pix) if dec is not None else None


# ---------------------------------------------------------------------------
# error, refinement, result
# ---------------------------------------------------------------------------
def _project(k: np.ndarray, r: np.ndarray, t: np.ndarray, world: np.ndarray) -> np.ndarray:
    q = world @ (k @ r).T + k @ t
    return q[:, :2] / q[:, 2:3]


def _errors(k: np.ndarray, r: np.ndarray, t: np.ndarray, world: np.ndarray, pix: np.ndarray) -> np.ndarray:
    e = np.linalg.norm(_project(k, r, t, world) - pix, axis=1)
    return np.where(np.isfinite(e), e, np.inf)


def _rodrigues(w: np.ndarray) -> np.ndarray:
    th = float(np.linalg.norm(w))
    kx = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-12:
        return np.eye(3) + kx
    return np.eye(3) + math.sin(th) / th * kx + (1 - math.cos(th)) / th**2 * (kx @ kx)


def _refine(
    k0: np.ndarray, r0: np.ndarray, t0: np.ndarray, world: np.ndarray, pix: np.ndarray, pixel_aspect: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Constrained pinhole (f, cx, cy, rotation, translation) by Levenberg-Marquardt."""
    from scipy.optimize import least_squares

    centre = world.mean(axis=0)
    xw = world - centre  # translation about the centroid: better conditioned
    f0 = math.sqrt(max(k0[0, 0] * pixel_aspect * k0[1, 1], 1e-300))
    x0 = np.r_[f0, k0[0, 2], k0[1, 2], 0.0, 0.0, 0.0, r0 @ centre + t0]

    def unpack(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        k = np.array([[x[0] / pixel_aspect, 0.0, x[1]], [0.0, x[0], x[2]], [0.0, 0.0, 1.0]])
        return k, _rodrigues(x[3:6]) @ r0, x[6:9]

    def residuals(x: np.ndarray) -> np.ndarray:
        k, r, tc = unpack(x)
        q = xw @ r.T + tc
        res = np.empty((len(xw), 2))
        res[:, 0] = k[0, 0] * q[:, 0] / q[:, 2] + k[0, 2] - pix[:, 0]
        res[:, 1] = k[1, 1] * q[:, 1] / q[:, 2] + k[1, 2] - pix[:, 1]
        res[~np.isfinite(res)] = 1e6
        return res.ravel()

    try:
        sol = least_squares(residuals, x0, method="lm", x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    except (ValueError, np.linalg.LinAlgError):
        return None
    if not np.all(np.isfinite(sol.x)) or not sol.x[0] > 0:
        return None
    k, r, tc = unpack(sol.x)
    return k, r, tc - r @ centre


def _camera(k: np.ndarray, r: np.ndarray, t: np.ndarray, shape: tuple[int, int]) -> Camera:
    h, w = shape
    w2c = np.eye(4)
    w2c[:3, :3] = _FLIP_YZ @ r
    w2c[:3, 3] = _FLIP_YZ @ t
    # NDC rows u w, v w, w from the pixel projection K [R | t]: u = (col + 0.5) / W, v = (row + 0.5) / H
    s = np.array([[1.0 / w, 0.0, 0.5 / w], [0.0, 1.0 / h, 0.5 / h], [0.0, 0.0, 1.0]])
    p = s @ k @ np.c_[r, t]
    w2n = np.zeros((4, 4))
    w2n[[0, 1, 3]] = p
    w2n[2] = np.array([0.0, 0.0, -(_FAR + _NEAR) / (_FAR - _NEAR), -2 * _FAR * _NEAR / (_FAR - _NEAR)]) @ w2c
    yfov = 2.0 * math.atan(h / (2.0 * k[1, 1]))
    return Camera(world_to_camera=w2c, world_to_ndc=w2n, yfov=yfov, projection="perspective")


def camera_from_positions(
    position: np.ndarray,
    valid: np.ndarray | None = None,
    *,
    pixel_aspect: float = 1.0,
    max_samples: int = 20000,
    seed: int = 0,
    refine: bool = True,
    max_rms_px: float = 0.5,
) -> CameraFit | None:
    """Solve the pinhole camera that rendered a world-space position pass.

    Parameters
    ----------
    position : ndarray
        ``(H, W, 3)`` world-space position of the surface at each pixel
        centre, display-window sized (any float dtype).
    valid : ndarray, optional
        ``(H, W)`` bool, pixels with a real surface. Default: finite and not
        exactly ``(0, 0, 0)`` (Blender writes zeros for the sky). Non-finite
        positions are never used.
    pixel_aspect : float
        Pixel width / height; the refined model has ``f_x = f_y / pixel_aspect``.
    max_samples : int
        At most this many pixels (a random subsample, fixed by ``seed``).
    seed : int
        Seed of the subsample.
    refine : bool
        Refine the DLT camera by least squares (kept only when it lowers the
        RMS reprojection error).
    max_rms_px : float
        Fits with a larger RMS reprojection error are rejected.

    Returns
    -------
    CameraFit or None
        None when the data cannot give a camera: fewer than 12 usable
        pixels, coplanar or collinear points (the projection is not
        unique), points behind the solved camera, or an RMS error above
        ``max_rms_px``. Bad data never raises and never warns.

    Raises
    ------
    ParamError
        If ``position`` is not ``(H, W, 3)``, ``valid`` has another shape,
        or an option is out of range.

    Examples
    --------
    >>> from npr_comp.camera import look_at, perspective_to_ndc, pixel_rays
    >>> w2c = look_at((4.0, -6.0, 3.0), (0.0, 0.0, 0.5), up=(0, 0, 1))
    >>> cam = Camera(world_to_camera=w2c, world_to_ndc=perspective_to_ndc(0.8, 1.5) @ w2c)
    >>> rays = pixel_rays((40, 60), cam).astype(np.float64)          # camera space, unit
    >>> rr, cc = np.mgrid[0:40, 0:60]
    >>> dist = 5.0 + 2.0 * np.sin(rr / 7.0) * np.cos(cc / 5.0)       # a bumpy surface
    >>> p_cam = np.c_[(rays * dist[..., None]).reshape(-1, 3), np.ones(2400)]
    >>> pos = (p_cam @ np.linalg.inv(w2c).T)[:, :3].reshape(40, 60, 3).astype(np.float32)
    >>> fit = camera_from_positions(pos)
    >>> fit.samples, fit.rms_px < 1e-3, round(fit.camera.yfov, 4)   # samples: all but the 1-px border
    (2204, True, 0.8)
    >>> np.linalg.inv(fit.camera.world_to_camera)[:3, 3].round(3).tolist()   # the eye
    [4.0, -6.0, 3.0]
    >>> camera_from_positions(np.zeros((4, 4, 3), np.float32)) is None       # all sky
    True
    """
    p = np.asarray(position)
    if p.ndim != 3 or p.shape[2] != 3:
        raise ParamError(f"position must be (H, W, 3), got shape {p.shape}")
    if not (np.issubdtype(p.dtype, np.floating) or np.issubdtype(p.dtype, np.integer)):
        raise ParamError(f"position must hold real numbers, got dtype {p.dtype}")
    h, w = p.shape[:2]
    try:
        aspect = float(pixel_aspect)
    except (TypeError, ValueError):
        aspect = math.nan
    if not (math.isfinite(aspect) and aspect > 0):
        raise ParamError(f"pixel_aspect must be a finite number > 0, got {pixel_aspect!r}")
    if not int(max_samples) >= MIN_SAMPLES:
        raise ParamError(f"max_samples must be >= {MIN_SAMPLES}, got {max_samples}")
    if not max_rms_px > 0:
        raise ParamError(f"max_rms_px must be > 0, got {max_rms_px}")
    if h == 0 or w == 0:
        return None
    with np.errstate(all="ignore"):
        if valid is None:
            ok = _default_valid(p)
        else:
            v = np.asarray(valid, dtype=bool)
            if v.shape != (h, w):
                raise ParamError(f"valid must be (H, W) = {(h, w)}, got shape {v.shape}")
            ok = _finite(p) & v
        if int(ok.sum()) < MIN_SAMPLES:
            return None
        world, pix = _samples(p, ok, int(max_samples), seed)
        if len(world) < MIN_SAMPLES or _coplanar(world):
            return None
        fitted = _robust_dlt(world, pix)
        if fitted is None:
            return None
        dec, world, pix = fitted
        best, err = dec, _errors(*dec, world, pix)
        source = "position pass (DLT)"
        if refine:
            ref = _refine(*dec, world, pix, aspect)
            if ref is not None:
                err_ref = _errors(*ref, world, pix)
                if np.sqrt(np.mean(err_ref**2)) < np.sqrt(np.mean(err**2)) and np.mean(
                    world @ ref[1][2] + ref[2][2] > 0
                ) > 0.99:
                    best, err, source = ref, err_ref, "position pass (DLT + refinement)"
        rms = float(np.sqrt(np.mean(err**2)))
        if not (math.isfinite(rms) and rms <= max_rms_px):
            return None
        return CameraFit(
            camera=_camera(*best, (h, w)), rms_px=rms, max_px=float(err.max()), samples=len(world), source=source
        )
