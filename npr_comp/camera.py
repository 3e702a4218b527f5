"""Camera matrices from EXR headers, per-pixel view rays and positions.

Conventions
-----------
**npr_comp camera space** (see :class:`npr_comp.image.Camera`): right-handed,
x right, y up, the camera looks along **-z**; matrices act on homogeneous
*column* vectors, ``p_cam = world_to_camera @ p_world``.

**OpenEXR** (``website/StandardAttributes.rst`` of the OpenEXR project,
"Position and Orientation"):

* ``worldToCamera`` (M44f) transforms world points into the renderer's
  camera space, which OpenEXR defines as *left-handed*, x right, y up,
  **+z the viewing direction** ("objects in front of the camera have
  positive z"), the same as RenderMan;
* ``worldToNDC`` (M44f) transforms world points to Normalized Device
  Coordinates: a 2-D space on the image plane with x to the right and
  **y down**; ``(0, 0)`` and ``(1, 1)`` are the upper-left and lower-right
  corners of the **display window** ("multiply the 3D point by the
  worldToNDC matrix and discard the z coordinate"; Imath's multiplication
  includes the homogeneous divide by w);
* Imath matrices use the *row-vector* convention, ``p' = p · M``
  (translation in the last row), so the column-convention matrix is the
  transpose.

Reading therefore does ``world_to_camera = diag(1, 1, -1, 1) @ M.T`` and
``world_to_ndc = M.T``; :func:`camera_attributes` writes the inverse. Not
every renderer follows the OpenEXR definition of camera space, so when both
matrices are present :func:`camera_from_attributes` checks which way points
in front of the camera project (positive w) and skips the z flip when the
file's camera space already looks along -z. A ``worldToCamera`` stored in the
column convention (translation in the last column, last row ``0 0 0 1``) is
recognised and not transposed. A ``worldToNDC`` in OpenGL clip convention
(x, y in [-1, 1], y up; some exporters write that) is recognised when the
camera is known, because it maps the optical axis to ``(0, 0)`` rather than
``(0.5, 0.5)``, and is converted to OpenEXR NDC.

**Pixel centres**: pixel ``(row r, col c)`` of a ``W x H`` display window is
at NDC ``((c + 0.5) / W, (r + 0.5) / H)``; the corners of the window are the
outer corners of the corner pixels.

Our own header attributes (written by :func:`camera_attributes`):
``npr:near``, ``npr:far`` (world units), ``npr:yfov`` (vertical field of
view, radians), ``npr:projection`` (``"perspective"`` / ``"orthographic"``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import InputError, ParamError
from .image import Camera

__all__ = [
    "PROJECTIONS",
    "camera_from_attributes",
    "camera_attributes",
    "look_at",
    "perspective_to_ndc",
    "orthographic_to_ndc",
    "world_to_pixel",
    "pixel_rays",
    "view_vectors",
    "camera_positions",
    "world_to_camera_normals",
    "projection_mode",
    "ndc_centres",
]

PROJECTIONS = ("perspective", "orthographic")

_FLIP_Z = np.diag([1.0, 1.0, -1.0, 1.0])
# OpenGL clip x, y in [-1, 1] (y up) -> OpenEXR NDC in [0, 1] (y down), on homogeneous coordinates.
_GL_TO_EXR = np.array([[0.5, 0.0, 0.0, 0.5], [0.0, -0.5, 0.0, 0.5], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


# ---------------------------------------------------------------------------
# building matrices
# ---------------------------------------------------------------------------
def look_at(eye: Sequence[float], target: Sequence[float], up: Sequence[float] = (0.0, 1.0, 0.0)) -> np.ndarray:
    """World-to-camera matrix of a camera at ``eye`` looking at ``target``.

    Parameters
    ----------
    eye, target : sequence of 3 floats
        Camera position and a point it looks at (world units).
    up : sequence of 3 floats
        World direction that appears up in the image.

    Returns
    -------
    ndarray
        ``(4, 4)`` float64, column convention, camera looking along -z.

    Examples
    --------
    >>> m = look_at((0, 0, 5), (0, 0, 0))
    >>> (m @ [0, 0, 0, 1]).tolist()
    [0.0, 0.0, -5.0, 1.0]
    """
    eye_v = np.asarray(eye, dtype=np.float64)
    fwd = np.asarray(target, dtype=np.float64) - eye_v
    n = np.linalg.norm(fwd)
    if not n > 0:
        raise ParamError("look_at: eye and target coincide")
    fwd /= n
    right = np.cross(fwd, np.asarray(up, dtype=np.float64))
    n = np.linalg.norm(right)
    if not n > 1e-12:
        raise ParamError("look_at: the up vector is parallel to the view direction")
    right /= n
    true_up = np.cross(right, fwd)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, true_up, -fwd
    m[:3, 3] = -m[:3, :3] @ eye_v
    return m


def perspective_to_ndc(yfov: float, aspect: float, near: float = 0.1, far: float = 1000.0) -> np.ndarray:
    """Camera-to-NDC matrix of a centred perspective camera (OpenEXR NDC).

    Parameters
    ----------
    yfov : float
        Vertical field of view, radians, in (0, pi).
    aspect : float
        Display width / height (``W * pixel_aspect / H``).
    near, far : float
        Clipping distances; they only set the (unused) NDC z.

    Returns
    -------
    ndarray
        ``(4, 4)`` float64 acting on npr_comp camera space (column
        convention); after the divide by w, x and y are in ``[0, 1]``
        across the display window, y down.

    Examples
    --------
    >>> p = perspective_to_ndc(math.pi / 2, 2.0)
    >>> q = p @ [2.0, 1.0, -1.0, 1.0]   # top-right corner of the frustum at distance 1
    >>> [round(float(c), 12) + 0.0 for c in q[:2] / q[3]]  # (u, v): right edge, top edge
    [1.0, 0.0]
    """
    if not 0 < yfov < math.pi:
        raise ParamError(f"yfov must be in (0, pi) radians, got {yfov}")
    if not aspect > 0:
        raise ParamError(f"aspect must be > 0, got {aspect}")
    t = math.tan(yfov / 2)
    m = np.zeros((4, 4))
    m[0] = [0.5 / (t * aspect), 0.0, -0.5, 0.0]
    m[1] = [0.0, -0.5 / t, -0.5, 0.0]
    m[2] = [0.0, 0.0, -(far + near) / (far - near), -2 * far * near / (far - near)]
    m[3] = [0.0, 0.0, -1.0, 0.0]
    return m


def orthographic_to_ndc(height: float, aspect: float, near: float = 0.1, far: float = 1000.0) -> np.ndarray:
    """Camera-to-NDC matrix of a centred orthographic camera.

    Parameters
    ----------
    height : float
        Height of the view in world units.
    aspect : float
        Display width / height.
    near, far : float
        Clipping distances (NDC z only).

    Returns
    -------
    ndarray
        ``(4, 4)`` float64, column convention.

    Examples
    --------
    >>> p = orthographic_to_ndc(2.0, 1.0)
    >>> (p @ [1.0, 1.0, -3.0, 1.0])[:2].tolist()
    [1.0, 0.0]
    """
    if not (height > 0 and aspect > 0):
        raise ParamError(f"height and aspect must be > 0, got {height}, {aspect}")
    w = height * aspect
    m = np.zeros((4, 4))
    m[0] = [1.0 / w, 0.0, 0.0, 0.5]
    m[1] = [0.0, -1.0 / height, 0.0, 0.5]
    m[2] = [0.0, 0.0, -2.0 / (far - near), -(far + near) / (far - near)]
    m[3] = [0.0, 0.0, 0.0, 1.0]
    return m


# ---------------------------------------------------------------------------
# header attributes
# ---------------------------------------------------------------------------
def _matrix(value: Any) -> np.ndarray | None:
    if value is None:
        return None
    try:
        m = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    if m.size != 16:
        return None
    m = m.reshape(4, 4)
    return m if np.all(np.isfinite(m)) else None


def _number(value: Any) -> float | None:
    if value is None or isinstance(value, bool):
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _affine_to_column(m: np.ndarray) -> np.ndarray:
    """Column-convention matrix of a stored (normally row-convention) affine matrix."""
    if np.allclose(m[:3, 3], 0.0) or not np.allclose(m[3, :3], 0.0):
        return m.T.copy()
    return m.copy()  # translation in the last column: already column convention


def _forward_w(world_to_ndc: np.ndarray, world_to_camera: np.ndarray) -> float:
    """Change of w when moving along -z of camera space (> 0: -z is forward)."""
    try:
        proj = world_to_ndc @ np.linalg.inv(world_to_camera)
    except np.linalg.LinAlgError:
        return 0.0
    return float(-proj[3, 2])


def camera_from_attributes(attrs: Mapping[str, Any]) -> Camera | None:
    """Build a :class:`~npr_comp.image.Camera` from EXR header attributes.

    Reads ``worldToCamera`` and ``worldToNDC`` (OpenEXR conventions, see
    the module docstring) and ``npr:near``, ``npr:far``, ``npr:yfov``,
    ``npr:projection``. When ``npr:projection`` is absent it is
    ``"orthographic"`` if ``worldToNDC`` has no perspective row, else
    ``"perspective"``. When ``npr:yfov`` is absent and ``worldToNDC`` is a
    perspective projection, yfov is the angle between the rays through the
    top and bottom edge centres of the display window. Values that are not
    finite ``4 x 4`` matrices or numbers are ignored.

    Parameters
    ----------
    attrs : mapping
        Header attributes (as :func:`npr_comp.io.exr.probe_exr` gives them).

    Returns
    -------
    Camera or None
        None when the header holds none of these attributes.

    Examples
    --------
    >>> cam = camera_from_attributes({"npr:yfov": 0.5, "npr:near": 0.1})
    >>> cam.yfov, cam.near, cam.projection, cam.world_to_camera
    (0.5, 0.1, 'perspective', None)
    >>> camera_from_attributes({"owner": "me"}) is None
    True
    """
    c_raw = _matrix(attrs.get("worldToCamera"))
    n_raw = _matrix(attrs.get("worldToNDC"))
    near = _number(attrs.get("npr:near"))
    far = _number(attrs.get("npr:far"))
    yfov = _number(attrs.get("npr:yfov"))
    proj = attrs.get("npr:projection")
    projection = proj.strip().lower() if isinstance(proj, str) and proj.strip().lower() in PROJECTIONS else None
    if c_raw is None and n_raw is None and near is None and far is None and yfov is None and projection is None:
        return None

    world_to_ndc = None if n_raw is None else n_raw.T.copy()
    world_to_camera = None
    if c_raw is not None:
        c_file = _affine_to_column(c_raw)
        world_to_camera = _FLIP_Z @ c_file
        if world_to_ndc is not None and _forward_w(world_to_ndc, world_to_camera) < 0 < _forward_w(world_to_ndc, c_file):
            world_to_camera = c_file  # the writer's camera space already looks along -z
    if world_to_ndc is not None and world_to_camera is not None:
        try:
            proj = world_to_ndc @ np.linalg.inv(world_to_camera)
        except np.linalg.LinAlgError:
            proj = None
        if proj is not None and _is_gl_style(proj):
            world_to_ndc = _GL_TO_EXR @ world_to_ndc
    if projection is None:
        if world_to_ndc is not None and np.allclose(world_to_ndc[3, :3], 0.0):
            projection = "orthographic"
        else:
            projection = "perspective"
    if yfov is None and world_to_ndc is not None and projection == "perspective":
        yfov = _ndc_yfov(world_to_ndc)
    return Camera(
        world_to_camera=world_to_camera,
        world_to_ndc=world_to_ndc,
        near=near,
        far=far,
        yfov=yfov,
        projection=projection,
    )


def _ray_dirs(m: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Directions of the lines of points projecting to NDC ``(u, v)``.

    ``m`` maps some 3-D space to homogeneous NDC; ``u`` and ``v`` broadcast.
    Unnormalised, sign not fixed: each line is the intersection of the planes
    ``(m0 - u m3) . X = 0`` and ``(m1 - v m3) . X = 0``.
    """
    a = m[0, :3] - np.multiply.outer(u, m[3, :3])
    b = m[1, :3] - np.multiply.outer(v, m[3, :3])
    return np.cross(a, b)


def _ndc_yfov(world_to_ndc: np.ndarray) -> float | None:
    d = _ray_dirs(world_to_ndc, np.array([0.5, 0.5]), np.array([0.0, 1.0]))
    w = world_to_ndc[3, :3]
    d = d * np.sign(d @ w)[:, None]  # orient both rays towards increasing w (in front)
    n = np.linalg.norm(d, axis=1)
    if not np.all(n > 0):
        return None
    c = float(np.clip(d[0] @ d[1] / (n[0] * n[1]), -1.0, 1.0))
    fov = math.acos(c)
    return fov if 0 < fov < math.pi else None


def camera_attributes(camera: Camera) -> dict[str, Any]:
    """EXR header attributes for a camera: the inverse of :func:`camera_from_attributes`.

    Parameters
    ----------
    camera : Camera

    Returns
    -------
    dict
        ``worldToCamera`` / ``worldToNDC`` as ``(4, 4)`` float32 arrays in
        OpenEXR's conventions (row vectors, +z forward camera space), and
        ``npr:near``, ``npr:far``, ``npr:yfov``, ``npr:projection`` for the
        fields that are set; pass it as ``attributes`` to
        :func:`npr_comp.io.exr.write_exr`.

    Examples
    --------
    >>> cam = Camera(world_to_camera=look_at((0, 0, 5), (0, 0, 0)), yfov=0.8)
    >>> attrs = camera_attributes(cam)
    >>> sorted(attrs), attrs["worldToCamera"][3].tolist()
    (['npr:projection', 'npr:yfov', 'worldToCamera'], [0.0, 0.0, 5.0, 1.0])
    >>> back = camera_from_attributes(attrs)
    >>> bool(np.allclose(back.world_to_camera, cam.world_to_camera))
    True
    """
    out: dict[str, Any] = {}
    if camera.world_to_camera is not None:
        c = np.asarray(camera.world_to_camera, dtype=np.float64).reshape(4, 4)
        out["worldToCamera"] = np.ascontiguousarray((_FLIP_Z @ c).T, dtype=np.float32)
    if camera.world_to_ndc is not None:
        n = np.asarray(camera.world_to_ndc, dtype=np.float64).reshape(4, 4)
        out["worldToNDC"] = np.ascontiguousarray(n.T, dtype=np.float32)
    for key, value in (("npr:near", camera.near), ("npr:far", camera.far), ("npr:yfov", camera.yfov)):
        if value is not None:
            out[key] = float(value)
    out["npr:projection"] = camera.projection
    return out


def world_to_pixel(
    points: np.ndarray,
    camera: Camera,
    shape: Sequence[int],
    *,
    pixel_aspect: float = 1.0,
) -> np.ndarray:
    """Project world points to continuous pixel coordinates.

    Parameters
    ----------
    points : ndarray
        ``(N, 3)`` world positions.
    camera : Camera
        Needs ``world_to_ndc``, or ``world_to_camera`` with ``yfov``
        (a centred perspective camera).
    shape : tuple of int
        ``(H, W)`` of the display window.
    pixel_aspect : float
        Pixel width / height (``yfov`` form only).

    Returns
    -------
    ndarray
        ``(N, 2)`` float64 ``(col, row)``; the centre of pixel ``(r, c)`` is
        ``(c, r)``. Points behind a perspective camera are NaN.

    Examples
    --------
    >>> cam = Camera(world_to_camera=look_at((0, 0, 5), (0, 0, 0)), yfov=math.pi / 2)
    >>> world_to_pixel(np.array([[0.0, 0, 0], [5, 5, 0]]), cam, (101, 101)).round(9).tolist()
    [[50.0, 50.0], [100.5, -0.5]]
    """
    h, w = _shape(shape)
    if camera.world_to_ndc is not None:
        m = np.asarray(camera.world_to_ndc, dtype=np.float64)
    elif camera.world_to_camera is not None and camera.yfov is not None:
        m = perspective_to_ndc(camera.yfov, w * pixel_aspect / h) @ np.asarray(camera.world_to_camera, np.float64)
    else:
        raise InputError("cannot project points: the camera has neither worldToNDC nor worldToCamera with a yfov")
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    q = np.c_[p, np.ones(len(p))] @ m.T
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = q[:, :2] / q[:, 3:4]
    uv[q[:, 3] <= 0] = np.nan
    return np.c_[uv[:, 0] * w - 0.5, uv[:, 1] * h - 0.5]


# ---------------------------------------------------------------------------
# per-pixel geometry
# ---------------------------------------------------------------------------
def _shape(shape: Sequence[int]) -> tuple[int, int]:
    if len(shape) < 2:
        raise ParamError(f"shape must be (H, W), got {tuple(shape)}")
    h, w = int(shape[0]), int(shape[1])
    if h < 1 or w < 1:
        raise ParamError(f"shape must be at least 1x1, got {(h, w)}")
    return h, w


def ndc_centres(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """NDC ``u`` of every column centre ``(W,)`` and ``v`` of every row centre ``(H,)`` (float64).

    Examples
    --------
    >>> [a.tolist() for a in ndc_centres(2, 4)]
    [[0.125, 0.375, 0.625, 0.875], [0.25, 0.75]]
    """
    return (np.arange(w) + 0.5) / w, (np.arange(h) + 0.5) / h


def _camera_to_ndc(camera: Camera | None) -> np.ndarray | None:
    """The camera-space-to-NDC matrix (OpenEXR NDC), when both matrices are known."""
    if camera is None or camera.world_to_ndc is None or camera.world_to_camera is None:
        return None
    try:
        proj = np.asarray(camera.world_to_ndc, np.float64) @ np.linalg.inv(np.asarray(camera.world_to_camera, np.float64))
    except np.linalg.LinAlgError:
        return None
    return _GL_TO_EXR @ proj if _is_gl_style(proj) else proj


def _is_gl_style(proj: np.ndarray) -> bool:
    """Whether a camera-to-NDC matrix is in OpenGL clip convention.

    OpenGL-style projections map the optical axis to ``(0, 0)`` (x, y in
    [-1, 1], y up); OpenEXR's NDC maps it to ``(0.5, 0.5)``. Whichever is
    nearer decides (lens shifts are far smaller than 0.5).
    """
    q = proj @ np.array([0.0, 0.0, -1.0, 1.0])
    if not abs(q[3]) > 1e-12:
        return False
    pp = q[:2] / q[3]
    return bool(np.hypot(pp[0], pp[1]) < np.hypot(pp[0] - 0.5, pp[1] - 0.5))


def projection_mode(camera: Camera | None, yfov: float | None) -> tuple[str, Any]:
    """How pixels map to rays: ``("ndc", camera-to-NDC matrix)``, ``("fov", yfov radians)`` or
    ``("ortho", camera-to-NDC matrix or None)``, from the camera, else ``yfov``, else orthographic.

    Raises
    ------
    ParamError
        A field of view outside (0, pi).

    Examples
    --------
    >>> projection_mode(None, 0.5), projection_mode(None, None)
    (('fov', 0.5), ('ortho', None))
    """
    if camera is not None and camera.projection == "orthographic":
        return "ortho", _camera_to_ndc(camera)
    proj = _camera_to_ndc(camera)
    if proj is not None:
        return "ndc", proj
    fov = camera.yfov if camera is not None and camera.yfov is not None else yfov
    if fov is None:
        return "ortho", None
    if not 0 < fov < math.pi:
        raise ParamError(f"yfov must be in (0, pi) radians, got {fov}")
    return "fov", float(fov)


def pixel_rays(
    shape: Sequence[int],
    camera: Camera | None,
    *,
    yfov: float | None = None,
    pixel_aspect: float = 1.0,
) -> np.ndarray:
    """Unit camera-space directions from the eye through each pixel centre.

    Parameters
    ----------
    shape : tuple of int
        ``(H, W)`` of the display window.
    camera : Camera or None
        With ``world_to_ndc`` and ``world_to_camera`` the rays come from the
        projection itself (off-centre lenses included); otherwise from its
        ``yfov`` (a centred perspective camera).
    yfov : float, optional
        Vertical field of view in radians, used when ``camera`` is None or
        has no ``yfov``.
    pixel_aspect : float
        Pixel width / height, for the ``yfov`` form.

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32 unit vectors (``z < 0``). Orthographic
        cameras give ``(0, 0, -1)`` everywhere, and so does the case with
        no camera and no ``yfov``: without information the view is assumed
        orthographic.

    Examples
    --------
    >>> r = pixel_rays((3, 3), None, yfov=math.pi / 2)
    >>> r[1, 1].tolist(), r.dtype
    ([0.0, 0.0, -1.0], dtype('float32'))
    >>> pixel_rays((2, 2), None)[0, 0].tolist()
    [0.0, 0.0, -1.0]
    """
    h, w = _shape(shape)
    mode, arg = projection_mode(camera, yfov)
    if mode == "ortho":
        out = np.zeros((h, w, 3), dtype=np.float32)
        out[..., 2] = -1.0
        return out
    u, v = ndc_centres(h, w)
    if mode == "fov":
        t = math.tan(arg / 2)
        aspect = w * float(pixel_aspect) / h
        x = (2 * u - 1) * t * aspect
        y = (1 - 2 * v) * t
        d = np.empty((h, w, 3), dtype=np.float64)
        d[..., 0] = x[None, :]
        d[..., 1] = y[:, None]
        d[..., 2] = -1.0
    else:
        # cross(a(u), b(v)) with a depending on the column only and b on the row only:
        # each component is a difference of two outer products (no (H, W, 3) cross), computed
        # as contiguous planes and interleaved once at the end.
        a = (arg[0, :3][None, :] - np.multiply.outer(u, arg[3, :3])).astype(np.float32)  # (W, 3)
        b = (arg[1, :3][None, :] - np.multiply.outer(v, arg[3, :3])).astype(np.float32)  # (H, 3)
        x = np.multiply.outer(b[:, 2], a[:, 1])
        x -= np.multiply.outer(b[:, 1], a[:, 2])
        y = np.multiply.outer(b[:, 0], a[:, 2])
        y -= np.multiply.outer(b[:, 2], a[:, 0])
        z = np.multiply.outer(b[:, 1], a[:, 0])
        z -= np.multiply.outer(b[:, 0], a[:, 1])
        # towards -z (in front of the camera), unit length
        k = x * x
        k += y * y
        k += z * z
        np.sqrt(k, out=k)
        np.divide(np.where(z > 0, np.float32(-1), np.float32(1)), k, out=k)
        out = np.empty((h, w, 3), dtype=np.float32)
        np.multiply(x, k, out=out[..., 0])
        np.multiply(y, k, out=out[..., 1])
        np.multiply(z, k, out=out[..., 2])
        return out
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    return d.astype(np.float32)


def view_vectors(
    shape: Sequence[int],
    camera: Camera | None,
    *,
    yfov: float | None = None,
    pixel_aspect: float = 1.0,
) -> np.ndarray:
    """Unit vectors from each visible surface point towards the eye: ``-pixel_rays``.

    Parameters
    ----------
    shape, camera, yfov, pixel_aspect
        As for :func:`pixel_rays`.

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32, camera space (``z > 0``); ``(0, 0, 1)``
        everywhere for orthographic views.

    Examples
    --------
    >>> view_vectors((1, 1), None)[0, 0].tolist()
    [0.0, 0.0, 1.0]
    """
    rays = pixel_rays(shape, camera, yfov=yfov, pixel_aspect=pixel_aspect)
    return np.subtract(np.float32(0.0), rays)  # 0 - x: no negative zeros


def camera_positions(
    depth: np.ndarray,
    camera: Camera | None,
    *,
    yfov: float | None = None,
    pixel_aspect: float = 1.0,
    pixel_size: float = 1.0,
) -> np.ndarray:
    """Camera-space positions of the visible surfaces from a depth plane.

    Depth is the distance along the view axis, so each position has
    ``z = -depth``; x and y follow from the projection: the pixel ray (see
    :func:`pixel_rays`), or the 2x2 inverse of the camera-to-NDC matrix when
    the camera has both matrices (exact for any projection).

    Parameters
    ----------
    depth : ndarray
        ``(H, W)`` depth along the view axis (world units).
    camera : Camera or None
        As for :func:`pixel_rays`.
    yfov : float, optional
        Vertical field of view (radians) when the camera has none.
    pixel_aspect : float
        Pixel width / height.
    pixel_size : float
        World size of one pixel for an orthographic view *without*
        ``world_to_ndc`` (including the no-camera, no-yfov case); x and y
        are then measured from the window centre.

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32. Pixels whose depth is not finite (background)
        are NaN.

    Examples
    --------
    >>> p = camera_positions(np.full((1, 1), 4.0), None, yfov=1.0)
    >>> p[0, 0].tolist()
    [0.0, 0.0, -4.0]
    >>> camera_positions(np.ones((2, 2)), None)[0, 0].tolist()
    [-0.5, 0.5, -1.0]
    """
    z = np.asarray(depth, dtype=np.float64)
    if z.ndim != 2:
        raise ParamError(f"depth must be (H, W), got shape {z.shape}")
    h, w = z.shape
    mode, arg = projection_mode(camera, yfov)
    out = np.empty((h, w, 3), dtype=np.float64)
    zc = -z
    if arg is not None and mode in ("ndc", "ortho"):
        u, v = ndc_centres(h, w)
        a = arg[0] - np.multiply.outer(u, arg[3])  # (W, 4)
        b = arg[1] - np.multiply.outer(v, arg[3])  # (H, 4)
        a0, a1, a2, a3 = (a[None, :, k] for k in range(4))
        b0, b1, b2, b3 = (b[:, None, k] for k in range(4))
        det = a0 * b1 - a1 * b0
        with np.errstate(divide="ignore", invalid="ignore"):  # background (inf) depth gives NaN, set below
            ra = -(a2 * zc + a3)
            rb = -(b2 * zc + b3)
            out[..., 0] = (ra * b1 - a1 * rb) / det
            out[..., 1] = (a0 * rb - ra * b0) / det
    elif mode == "ortho":
        xs = (np.arange(w) + 0.5 - w / 2) * pixel_size * pixel_aspect
        ys = (h / 2 - np.arange(h) - 0.5) * pixel_size
        out[..., 0] = xs[None, :]
        out[..., 1] = ys[:, None]
    else:
        rays = pixel_rays((h, w), camera, yfov=yfov, pixel_aspect=pixel_aspect).astype(np.float64)
        scale = z / -rays[..., 2]
        out[..., 0] = rays[..., 0] * scale
        out[..., 1] = rays[..., 1] * scale
    out[..., 2] = zc
    out[~np.isfinite(z)] = np.nan
    return out.astype(np.float32)


def world_to_camera_normals(n_world: np.ndarray, camera: Camera | None) -> np.ndarray:
    """Rotate world-space normals into camera space.

    Uses the normal matrix (inverse transpose) of the 3x3 part of
    ``world_to_camera``, which is its rotation for rigid cameras, then
    renormalises.

    Parameters
    ----------
    n_world : ndarray
        ``(H, W, 3)`` (or ``(..., 3)``) world-space normals.
    camera : Camera
        Must have ``world_to_camera``.

    Returns
    -------
    ndarray
        Same shape, float32 unit normals; zero-length and non-finite input
        normals become ``(0, 0, 0)``.

    Raises
    ------
    InputError
        If the camera has no ``world_to_camera`` matrix.

    Examples
    --------
    >>> cam = Camera(world_to_camera=look_at((5, 0, 0), (0, 0, 0)))  # camera on +x looking at the origin
    >>> world_to_camera_normals(np.array([[[2.0, 0, 0], [0, 0, 0]]]), cam).round(6).tolist()
    [[[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]]
    """
    if camera is None or camera.world_to_camera is None:
        raise InputError(
            "cannot convert world-space normals to camera space: no camera matrix "
            "(the file has no worldToCamera attribute)"
        )
    n = np.asarray(n_world, dtype=np.float64)
    if n.shape[-1:] != (3,):
        raise ParamError(f"normals must have 3 components in the last axis, got shape {n.shape}")
    r = np.asarray(camera.world_to_camera, dtype=np.float64)[:3, :3]
    try:
        nm = np.linalg.inv(r).T
    except np.linalg.LinAlgError:
        raise InputError("cannot convert normals to camera space: the worldToCamera matrix is singular") from None
    out = n @ nm.T
    length = np.linalg.norm(out, axis=-1, keepdims=True)
    ok = np.isfinite(length) & (length > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(ok, out / np.where(ok, length, 1.0), 0.0)
    return out.astype(np.float32)
