"""Derive missing AOVs from depth: camera-space normals and object regions.

Not from the seed: seed §3.1 (Fig. 9, Fig. 10) *assumes* a normal map and
material/object ids next to the depth buffer, rendered with the scene. Many
files carry only RGBA + Z (OpenEXR's *Beachball* has no normals and no ids);
these ops reconstruct substitutes so the crease (Fig. 10d) and material
(Fig. 9 *M*) edges and the N·L shading of §3.2 still have inputs.

* :func:`normals_from_depth`: surface positions from depth and the camera
  (the same projection as :func:`npr_comp.camera.camera_positions`), then
  the cross product of one-sided horizontal and vertical position
  differences, each side chosen by the smaller depth change, so normals stay
  sharp at depth discontinuities.
* :func:`regions_from_depth`: connected regions of the foreground whose
  4-neighbours are joined only where depth is continuous (relative depth
  change at most ``threshold``), small regions merged into a neighbour.

Depth is canonical (:func:`npr_comp.ops.depth.canonical_depth`): distance
along the view axis, background +inf. NaN, -inf and depths ``<= 0`` (no
visible surface) are background too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from ..camera import ndc_centres, projection_mode
from ..errors import InputError, ParamError
from ..image import Camera
from .alpha import COVERED
from .ramps import for_rows

__all__ = ["DEFAULT_YFOV", "LightFit", "normals_from_depth", "regions_from_depth", "smooth_depth", "fit_directional_light",
           "shadow_from_shading"]

#: Vertical field of view (radians) assumed by :func:`normals_from_depth` when neither the
#: camera nor the caller gives one: 40 degrees, about a 35 mm lens on a 24 mm high frame
#: (a typical "normal" lens). It only changes how much normals off the image centre tilt.
DEFAULT_YFOV = math.radians(40.0)

# Squared normal lengths below _LEN2_MIN (float32 underflow of the cross product) are
# recomputed in float64 from the float32 tangents.
_LEN2_MIN = 1e-30
# Surface positions are scaled into (-1, 1); background Z is set to -2 * _OFF_SURFACE, so a
# difference between a surface pixel and the background costs more than _OFF_SURFACE.
_OFF_SURFACE = 4.0


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
def _depth_plane(depth: Any, name: str = "depth") -> np.ndarray:
    z = np.asarray(depth)
    if z.ndim != 2:
        raise ParamError(f"{name} must be a 2-D (H, W) plane, got shape {z.shape}")
    if z.shape[0] < 1 or z.shape[1] < 1:
        raise ParamError(f"{name} must be at least 1x1, got shape {z.shape}")
    if z.dtype.kind not in "fiub":
        raise ParamError(f"{name} must be numeric, got dtype {z.dtype}")
    with np.errstate(over="ignore"):  # float64 beyond float32's range becomes inf: background, as documented
        return z.astype(np.float32, copy=False)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)


def _surface(z: np.ndarray) -> np.ndarray:
    """Pixels holding a visible surface: finite depth > 0."""
    return np.isfinite(z) & (z > 0)


def _position_coefficients(
    h: int, w: int, camera: Camera | None, yfov: float | None, pixel_aspect: float, pixel_size: float
) -> tuple[Any, Any, Any, Any]:
    """``(ax, bx, ay, by)`` with ``X = z * ax + bx``, ``Y = z * ay + by``, ``Z = -z``.

    The projection of :func:`npr_comp.camera.camera_positions`, as float64
    arrays that broadcast to ``(H, W)``: ``(1, W)`` / ``(H, 1)`` for centred
    cameras, ``(H, W)`` for a camera-to-NDC matrix that mixes x and y. A
    term that is identically 0 is None.
    """
    mode, arg = projection_mode(camera, yfov)
    u, v = ndc_centres(h, w)
    if mode == "fov":
        t = math.tan(arg / 2)
        ax = ((2 * u - 1) * t * (w * pixel_aspect / h))[None, :]
        ay = ((1 - 2 * v) * t)[:, None]
        return ax, None, ay, None
    if arg is None:  # orthographic without world_to_ndc: pixel_size world units per pixel
        bx = ((np.arange(w) + 0.5 - w / 2) * pixel_size * pixel_aspect)[None, :]
        by = (h / 2 - np.arange(h) - 0.5)[:, None] * pixel_size
        return None, bx, None, by
    a = arg[0] - np.multiply.outer(u, arg[3])  # (W, 4)
    b = arg[1] - np.multiply.outer(v, arg[3])  # (H, 4)
    with np.errstate(divide="ignore", invalid="ignore"):  # singular projections are caught below
        if not np.any(a[:, 1]) and not np.any(b[:, 0]):  # x from u only, y from v only: separable
            ax, bx = (a[:, 2] / a[:, 0])[None, :], (-a[:, 3] / a[:, 0])[None, :]
            ay, by = (b[:, 2] / b[:, 1])[:, None], (-b[:, 3] / b[:, 1])[:, None]
        else:  # the 2x2 inverse of camera_positions, split into its z and constant parts
            a0, a1, a2, a3 = (a[None, :, k] for k in range(4))
            b0, b1, b2, b3 = (b[:, None, k] for k in range(4))
            det = a0 * b1 - a1 * b0
            ax, bx = (a2 * b1 - a1 * b2) / det, (a1 * b3 - a3 * b1) / det
            ay, by = (a0 * b2 - a2 * b0) / det, (a3 * b0 - a0 * b3) / det
    coeffs = [ax, bx, ay, by]
    if not all(np.all(np.isfinite(c)) for c in coeffs):
        raise InputError("cannot reconstruct positions: the camera's projection is singular on the image")
    return tuple(c if np.any(c) else None for c in coeffs)  # type: ignore[return-value]


def _max_abs(c: Any) -> float:
    return 0.0 if c is None else float(np.max(np.abs(c)))


def _one_sided(planes: list[np.ndarray], axis: int) -> tuple[list[np.ndarray], np.ndarray]:
    """Per pixel, the one-sided difference (backward or forward) with the smaller ``|dZ|``.

    ``planes`` are ``(H, W)`` position planes, ``Z`` first; background
    pixels hold a ``Z`` far outside the surfaces' range (see
    :func:`normals_from_depth`), so a difference that leaves the surface
    always loses, and costs at least ``_OFF_SURFACE``. Both differences
    point towards increasing column (``axis=1``) or row (``axis=0``).
    Returns the chosen difference of each plane and whether the pixel has a
    neighbour on the surface along ``axis``.
    """
    h, w = planes[0].shape
    n = (h, w)[axis]
    pad = (h, w + 1) if axis == 1 else (h + 1, w)

    def sl(start: int | None, stop: int | None) -> tuple[slice, ...]:
        return (slice(None), slice(start, stop)) if axis == 1 else (slice(start, stop), slice(None))

    diffs = []
    for p in planes:
        d = np.empty(pad, np.float32)  # d[i] = p[i] - p[i-1]; backward of pixel i: d[i], forward: d[i+1]
        np.subtract(p[sl(1, None)], p[sl(0, -1)], out=d[sl(1, n)])
        d[sl(0, 1)] = d[sl(1, 2)]
        d[sl(n, None)] = d[sl(n - 1, n)]
        diffs.append(d)
    cost = np.abs(diffs[0])
    cost[sl(0, 1)] = np.inf  # pixel 0 has no backward neighbour, pixel n-1 no forward one
    cost[sl(n, None)] = np.inf
    back, fwd = cost[sl(0, -1)], cost[sl(1, None)]
    use_fwd = np.less(fwd, back).view(np.uint8)  # ties keep the backward side
    has = np.minimum(back, fwd) < _OFF_SURFACE
    out = []
    for d in diffs:
        t = d[sl(0, -1)].copy()
        cv2.copyTo(d[sl(1, None)], use_fwd, t)  # in place; a branch-free masked copy (np.where is slow here)
        out.append(t)
    return out, has


# ---------------------------------------------------------------------------
# normals
# ---------------------------------------------------------------------------
def normals_from_depth(
    depth: Any,
    *,
    camera: Camera | None = None,
    yfov: float | None = None,
    pixel_aspect: float = 1.0,
    pixel_size: float = 1.0,
) -> np.ndarray:
    """Camera-space surface normals reconstructed from a depth plane.

    Not from the seed: a substitute for the normal map of seed §3.1
    (Fig. 10c) when a render has only depth. Positions are
    ``P = (z ax + bx, z ay + by, -z)``, the projection of
    :func:`npr_comp.camera.camera_positions`; the normal is
    ``t_v x t_h`` of a horizontal and a vertical one-sided position
    difference, each side (left/right, up/down) chosen as the one with the
    smaller depth change, so a pixel next to a depth step keeps the normal
    of its own surface (no smear across silhouettes). Positions are scaled
    by a power of two (exact) so huge depths neither overflow nor lose
    precision.

    Parameters
    ----------
    depth : ndarray
        ``(H, W)`` canonical depth along the view axis (world units),
        background +inf; NaN, -inf and depths ``<= 0`` are background too.
        float16 and integer planes are promoted to float32.
    camera : Camera, optional
        With ``world_to_ndc`` and ``world_to_camera`` the exact projection
        is used (off-centre lenses, orthographic); otherwise its ``yfov``.
    yfov : float, optional
        Vertical field of view (radians) when the camera has none. When
        neither gives one, :data:`DEFAULT_YFOV` (40 degrees, a typical
        35 mm lens) is assumed: it only changes the tilt of normals away
        from the image centre, not which way they face.
    pixel_aspect : float
        Pixel width / height.
    pixel_size : float
        World size of one pixel for an orthographic camera without
        ``world_to_ndc`` (ignored otherwise).

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32 unit normals in camera space (x right, y up,
        +z towards the viewer), facing the camera (``N · V >= 0`` with ``V``
        towards the eye). Exactly ``(0, 0, 0)`` on background pixels and
        where a pixel has no surface neighbour horizontally or vertically
        (so everywhere on a 1xN or Nx1 image). Never NaN, never a warning.

    Raises
    ------
    ParamError
        Depth not 2-D, ``yfov`` outside (0, pi), ``pixel_aspect`` or
        ``pixel_size`` not finite and > 0.
    InputError
        A camera matrix that is singular on the image.

    Examples
    --------
    A plane facing the camera, and one tilted 45 degrees about the
    vertical axis (depth growing to the right), seen orthographically:

    >>> flat = normals_from_depth(np.full((3, 3), 2.0), camera=Camera(projection="orthographic"))
    >>> flat[1, 1].tolist(), flat[0, 2].tolist()
    ([0.0, 0.0, 1.0], [0.0, 0.0, 1.0])
    >>> ramp = np.tile(np.float32([5, 6, 7]), (3, 1))
    >>> n = normals_from_depth(ramp, camera=Camera(projection="orthographic"))
    >>> bool(np.allclose(n, [math.sqrt(0.5), 0.0, math.sqrt(0.5)]))
    True
    >>> normals_from_depth(np.array([[np.inf, 2.0]], np.float32)).tolist()  # 1x2: no vertical neighbour
    [[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]]
    """
    z = _depth_plane(depth)
    for name, value in (("pixel_aspect", pixel_aspect), ("pixel_size", pixel_size)):
        if not (_is_number(value) and math.isfinite(value) and value > 0):
            raise ParamError(f"{name} must be a finite number > 0, got {value!r}")
    h, w = z.shape
    fov = yfov if yfov is not None else DEFAULT_YFOV
    ax, bx, ay, by = _position_coefficients(h, w, camera, fov, float(pixel_aspect), float(pixel_size))
    valid = _surface(z)
    if h < 2 or w < 2 or not valid.any():
        return np.zeros((h, w, 3), np.float32)
    zmax = cv2.minMaxLoc(z, valid.view(np.uint8))[1]
    # Positions scaled by s = 2^-e so that every surface |P| component is < 1 (a similarity:
    # normals unchanged, exact in binary): nothing overflows, however large the depth.
    extent = zmax * max(_max_abs(ax), _max_abs(ay), 1.0) + max(_max_abs(bx), _max_abs(by))
    geo = _Geometry(ax, bx, ay, by, 2.0 ** -math.frexp(extent)[1])
    out = np.empty((h, w, 3), np.float32)
    # row strips (one halo row each side): temporaries stay in cache, strips run in parallel
    for_rows(lambda r0, r1: _normals_strip(z, valid, geo, r0, r1, out), h)
    return out


@dataclass(frozen=True)
class _Geometry:
    """Position coefficients (see :func:`_position_coefficients`) and the scale ``s``."""

    ax: np.ndarray | None
    bx: np.ndarray | None
    ay: np.ndarray | None
    by: np.ndarray | None
    s: float

    def rows(self, a: int, b: int) -> tuple[Any, Any, Any, Any]:
        """The coefficients of rows ``a:b``, as float32."""
        return tuple(
            None if c is None else (c if c.shape[0] == 1 else c[a:b]).astype(np.float32)
            for c in (self.ax, self.bx, self.ay, self.by)
        )  # type: ignore[return-value]


def _normals_strip(z: np.ndarray, valid: np.ndarray, geo: _Geometry, r0: int, r1: int, out: np.ndarray) -> None:
    """Write the normals of rows ``r0:r1`` into ``out`` (see :func:`normals_from_depth`)."""
    a, b = max(r0 - 1, 0), min(r1 + 1, z.shape[0])
    keep = slice(r0 - a, r0 - a + (r1 - r0))
    ax, bx, ay, by = geo.rows(a, b)
    sep_x = all(c is None or c.shape[0] == 1 for c in (geo.ax, geo.bx))  # X varies down a column only through Z
    sep_y = all(c is None or c.shape[1] == 1 for c in (geo.ay, geo.by))  # Y varies along a row only through Z
    v = valid[a:b]
    with np.errstate(all="ignore"):  # inf/NaN depths are replaced; float32 underflow is redone below
        # Z = -z s on surfaces; background at Z = -2 _OFF_SURFACE, so a difference to it costs more
        zs = z[a:b] * np.float32(-2.0**-64) if geo.s < 2.0**-120 else z[a:b]  # keep -s a normal float32
        zs = np.multiply(zs, np.float32(geo.s * 2.0**64 if geo.s < 2.0**-120 else -geo.s))
        zc = np.where(v, zs, np.float32(-2 * _OFF_SURFACE))
        xs = _plane(zc, ax, bx, geo.s)
        ys = _plane(zc, ay, by, geo.s)
        # one-sided differences; along a row Y = -Z ay + by has dY = -ay dZ when ay, by are per row
        (hz, hx, *hy_), has_h = _one_sided([zc, xs] + ([] if sep_y else [ys]), axis=1)
        (vz, vy, *vx_), has_v = _one_sided([zc, ys] + ([] if sep_x else [xs]), axis=0)
        del xs, ys, zc
        hx, hz, vy, vz = hx[keep], hz[keep], vy[keep], vz[keep]
        hy = hy_[0][keep] if hy_ else _times(hz, None if ay is None else ay[keep])
        vx = vx_[0][keep] if vx_ else _times(vz, ax)  # ax is None or per column here
        if ax is not None and ax.shape[0] > 1:
            ax = ax[keep]
        if ay is not None:
            ay = ay[keep]

        # n = t_v x t_h (t_h points right, t_v down: +z for a plane facing the camera)
        nx = vy * hz
        nx -= vz * hy
        ny = vz * hx
        ny -= vx * hz
        nz = vx * hy
        nz -= vy * hx
        len2 = nx * nx
        len2 += ny * ny
        len2 += nz * nz
        ok = v[keep] & has_h[keep] & has_v[keep]
        bad = ok & ~(len2 >= _LEN2_MIN)  # float32 underflow (tangents tiny beside the largest depth)
        if bad.any():
            idx = np.flatnonzero(bad)
            t = [np.ascontiguousarray(q).ravel()[idx].astype(np.float64) for q in (hx, hy, hz, vx, vy, vz)]
            n64 = np.cross(np.stack(t[3:], -1), np.stack(t[:3], -1))
            n64 /= np.max(np.abs(n64), axis=-1, keepdims=True)  # all-zero rows -> NaN, dropped below
            n64 /= np.linalg.norm(n64, axis=-1, keepdims=True)
            good = np.all(np.isfinite(n64), axis=-1)
            n64[~good] = 0.0
            ok.ravel()[idx[~good]] = False
            for k, plane in enumerate((nx, ny, nz)):
                plane.ravel()[idx] = n64[:, k]
            len2.ravel()[idx] = 1.0
        # 1 / |n| on ok pixels, 0 elsewhere (their n is finite: tangents are bounded by the scaling)
        okf = ok.astype(np.float32)
        len2 += np.float32(1) - okf
        inv = np.sqrt(len2, out=len2)
        np.divide(okf, inv, out=inv)
        # face the camera: V = (-ax, -ay, 1) (up to scale) points from the surface towards the eye
        facing = nz.copy()
        if ax is not None:
            facing -= nx * ax
        if ay is not None:
            facing -= ny * ay
        np.copysign(inv, facing, out=inv)
        dst = out[r0:r1]
        for k, plane in enumerate((nx, ny, nz)):
            np.multiply(plane, inv, out=dst[..., k])
        dst += np.float32(0)  # -0.0 -> 0.0


def _plane(zc: np.ndarray, a: np.ndarray | None, b: np.ndarray | None, s: float) -> np.ndarray:
    """``-zc a + b s`` as a full ``(H, W)`` float32 plane (``zc = -z s``)."""
    p = np.zeros(zc.shape, np.float32) if a is None else np.multiply(zc, (-a).astype(np.float32))
    if b is not None:
        p += (b * s).astype(np.float32)
    return p


def _times(d: np.ndarray, a: np.ndarray | None) -> np.ndarray:
    """``-d a``: the X (Y) difference along a column (row) when X = -Z ax + bx varies only through Z there."""
    return np.zeros(d.shape, np.float32) if a is None else np.multiply(d, (-a).astype(np.float32))


# ---------------------------------------------------------------------------
# regions
# ---------------------------------------------------------------------------
def _changes(lab: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices of the left (upper) pixels of horizontal (vertical) pairs with different labels."""
    h, w = lab.shape
    ph = np.flatnonzero(lab[:, 1:] != lab[:, :-1]) if w > 1 else np.zeros(0, np.intp)
    if w > 1:
        ph += ph // (w - 1)  # (r, c) of the (H, W-1) pair grid -> r * w + c
    pv = np.flatnonzero(lab[1:, :] != lab[:-1, :]) if h > 1 else np.zeros(0, np.intp)
    return ph, pv


def _runs(lab: np.ndarray, p_h: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel count and first (raster order) flat index of every label, from the row runs.

    ``p_h`` are the flat indices of the left pixels of horizontal label
    changes; runs start at each row start and right after each change.
    """
    h, w = lab.shape
    starts = np.sort(np.concatenate([np.arange(h) * w, p_h + 1]))
    lengths = np.diff(np.append(starts, h * w))
    run_lab = lab.ravel()[starts]
    counts = np.bincount(run_lab, weights=lengths, minlength=n).astype(np.int64)
    first = np.full(n, h * w, np.int64)
    labels, at = np.unique(run_lab, return_index=True)
    first[labels] = starts[at]
    return counts, first


def _classes(n: int, edges: np.ndarray) -> np.ndarray:
    """Connected components of the graph on labels ``0..n-1`` with ``(E, 2)`` edges: a class per label."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    g = coo_matrix((np.ones(len(edges), np.int8), (edges[:, 0], edges[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)[1]


def regions_from_depth(
    depth: Any | None,
    alpha: Any | None = None,
    *,
    threshold: float = 0.05,
    min_pixels: int = 16,
) -> np.ndarray:
    """Object-id substitute: foreground regions separated by depth discontinuities.

    Not from the seed: a substitute for the object/material ids that the
    material edges of seed §3.1 (Fig. 9 *M*) are found on, for renders
    without an id AOV. Two 4-neighbours belong together when both are
    foreground and their depths differ by at most ``threshold`` relative to
    the nearer one (``|z1 - z2| / min(z1, z2) <= threshold``): a criterion
    between neighbours, so a smooth ramp (a floor towards the horizon) stays
    one region however much its depth changes overall. Regions are the
    connected components of that graph: :func:`cv2.connectedComponents` on
    the foreground less the *far* side of every discontinuity, those pixels
    then handed to the neighbour they are continuous with, and components
    that touch through a continuous pair joined. A region of fewer than
    ``min_pixels`` pixels is merged into the neighbouring region it shares
    the longest border with (ties: the one first in raster order); isolated
    small regions (no foreground neighbour) are kept.

    Parameters
    ----------
    depth : ndarray or None
        ``(H, W)`` canonical depth (background +inf; NaN, -inf and
        ``<= 0`` are background too). None: regions from ``alpha`` alone
        (its connected components).
    alpha : ndarray, optional
        ``(H, W)`` coverage; pixels with ``alpha < 0.5`` (or NaN) are
        background.
    threshold : float
        Relative depth change between neighbours that separates regions,
        finite and > 0 (0.05: 5 %).
    min_pixels : int
        Regions smaller than this (pixels) are merged into a neighbour;
        0 or 1 keeps every region.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 integer ids: 0 background, regions 1..K numbered
        in raster order of their first (top-most, then left-most) pixel.

    Raises
    ------
    ParamError
        Neither plane given, shapes that differ or are not 2-D, a bad
        ``threshold`` or ``min_pixels``.

    Examples
    --------
    A near square in front of a far wall, on a background column:

    >>> z = np.full((4, 5), 10.0, np.float32)
    >>> z[1:3, 1:3] = 2.0
    >>> z[:, 4] = np.inf
    >>> regions_from_depth(z, min_pixels=0).astype(int).tolist()
    [[1, 1, 1, 1, 0], [1, 2, 2, 1, 0], [1, 2, 2, 1, 0], [1, 1, 1, 1, 0]]
    >>> regions_from_depth(None, np.float32([[1, 0, 1]])).tolist()
    [[1.0, 0.0, 2.0]]
    """
    if depth is None and alpha is None:
        raise ParamError("regions_from_depth needs a depth plane, an alpha plane, or both")
    if not (_is_number(threshold) and math.isfinite(threshold) and threshold > 0):
        raise ParamError(f"threshold must be a finite number > 0 (relative depth change), got {threshold!r}")
    if isinstance(min_pixels, bool) or not isinstance(min_pixels, (int, np.integer)) or min_pixels < 0:
        raise ParamError(f"min_pixels must be an integer >= 0, got {min_pixels!r}")
    z = None if depth is None else _depth_plane(depth)
    a = None if alpha is None else _depth_plane(alpha, "alpha")
    if z is not None and a is not None and z.shape != a.shape:
        raise ParamError(f"depth and alpha must have the same shape, got {z.shape} and {a.shape}")
    shape = (z if z is not None else a).shape  # type: ignore[union-attr]
    h, w = shape

    fg = np.ones(shape, bool) if z is None else _surface(z)
    if a is not None:
        fg &= a >= COVERED
    if not fg.any():
        return np.zeros(shape, np.float32)

    if z is None:
        n, lab = cv2.connectedComponents(fg.view(np.uint8), connectivity=4, ltype=cv2.CV_32S)
    else:
        with np.errstate(over="ignore"):  # (1 + t) z beyond float32: inf, and no step can exceed it
            zf = np.where(fg, z, np.float32(np.inf))  # background never makes a surface pixel "far"
            zt = zf * np.float32(1 + threshold)
        # |z1 - z2| / min(z1, z2) > t  <=>  max > (1 + t) min; mark the far side of each step
        far = np.zeros(shape, bool)
        far[:, 1:] |= zf[:, 1:] > zt[:, :-1]
        far[:, :-1] |= zf[:, :-1] > zt[:, 1:]
        far[1:, :] |= zf[1:, :] > zt[:-1, :]
        far[:-1, :] |= zf[:-1, :] > zt[1:, :]
        core = fg & ~far
        n, lab = cv2.connectedComponents(core.view(np.uint8), connectivity=4, ltype=cv2.CV_32S)
        n = _attach_far_side(lab, zf, zt, np.flatnonzero(fg & far), n)

    ph, pv = _changes(lab)
    counts, first = _runs(lab, ph, n)
    p, q = np.concatenate([ph, pv]), np.concatenate([ph + 1, pv + w])
    flat = lab.ravel()
    la, lb = flat[p], flat[q]
    inside = (la > 0) & (lb > 0)
    p, q, la, lb = p[inside], q[inside], la[inside], lb[inside]
    if z is None:
        joined = np.zeros(0, np.int64).reshape(0, 2)
    else:  # components touching through a continuous pair are one region
        zfl, ztl = zf.ravel(), zt.ravel()
        cont = (zfl[q] <= ztl[p]) & (zfl[p] <= ztl[q])
        joined = np.stack([la[cont], lb[cont]], -1)
    cls = _classes(n, joined)

    if min_pixels > 1:
        border = np.stack([la, lb], -1)
        while True:
            k = int(cls.max()) + 1
            size = np.bincount(cls, weights=counts, minlength=k)
            cfirst = np.full(k, lab.size, np.int64)
            np.minimum.at(cfirst, cls, first)
            pc = cls[border]
            pc = pc[pc[:, 0] != pc[:, 1]]
            if pc.size == 0:
                break
            pc = np.concatenate([pc, pc[:, ::-1]])
            uniq, shared = np.unique(pc, axis=0, return_counts=True)
            small = size[uniq[:, 0]] < min_pixels
            if not small.any():
                break
            uniq, shared = uniq[small], shared[small]
            # per small region the neighbour with the longest border (ties: first in raster order)
            order = np.lexsort((cfirst[uniq[:, 1]], -shared, uniq[:, 0]))
            uniq = uniq[order]
            best = uniq[np.r_[True, uniq[1:, 0] != uniq[:-1, 0]]]
            rep = np.full(k, -1, np.int64)  # a label of each class, to join classes through
            rep[cls] = np.arange(n)
            joined = np.concatenate([joined, rep[best]])
            cls = _classes(n, joined)

    # ids 1..K in raster order of each region's first pixel; background (label 0) stays 0
    k = int(cls.max()) + 1
    cfirst = np.full(k, lab.size, np.int64)
    np.minimum.at(cfirst, cls, first)
    cfirst[cls[0]] = -1
    ids = np.empty(k, np.float32)
    ids[np.argsort(cfirst, kind="stable")] = np.arange(k, dtype=np.float32)
    return np.take(ids[cls], lab)


def _attach_far_side(lab: np.ndarray, zf: np.ndarray, zt: np.ndarray, rest: np.ndarray, n: int) -> int:
    """Label the far-side pixels ``rest`` (flat indices) in place; return the new label count.

    Each takes the label of a labelled 4-neighbour it is continuous with,
    the one of closest depth, repeatedly; pixels continuous with no labelled
    pixel (slivers that are the far side of steps all round) get new labels
    by plain 4-connectivity.
    """
    h, w = lab.shape
    flat, zfl, ztl = lab.ravel(), zf.ravel(), zt.ravel()
    for _ in range(h + w):
        if rest.size == 0:
            return n
        best = np.full(rest.size, np.inf)
        pick = np.zeros(rest.size, np.int32)
        zr, tr = zfl[rest], ztl[rest]
        col = rest % w
        for off, inside in ((-1, col > 0), (1, col < w - 1), (-w, rest >= w), (w, rest < (h - 1) * w)):
            j = np.where(inside, rest + off, rest)
            lj, zj = flat[j], zfl[j]
            d = np.abs(np.log(zj.astype(np.float64) / zr))
            take = inside & (lj > 0) & (zj <= tr) & (zr <= ztl[j]) & (d < best)
            best[take] = d[take]
            pick[take] = lj[take]
        got = pick > 0
        if not got.any():
            break
        flat[rest[got]] = pick[got]
        rest = rest[~got]
    if rest.size:
        left = np.zeros(lab.shape, np.uint8)
        left.ravel()[rest] = 1
        m, extra = cv2.connectedComponents(left, connectivity=4, ltype=cv2.CV_32S)
        flat[rest] = extra.ravel()[rest] + (n - 1)
        n += m - 1
    return n


def smooth_depth(depth: Any, sigma: float, *, threshold: float = 0.05) -> np.ndarray:
    """Depth smoothed within each continuous surface (normalized Gaussian convolution per region).

    Not from the seed: a pre-filter for :func:`normals_from_depth` on
    quantized depth. Half-float Z (OpenEXR's *Beachball*) holds about three
    significant digits, so a sphere becomes flat terraces and its normals
    rings; averaging over ``sigma`` pixels restores the slope. Each region of
    :func:`regions_from_depth` (split at relative depth steps above
    ``threshold``) is averaged only with itself, so silhouettes and depth
    discontinuities stay where they are.

    Parameters
    ----------
    depth : ndarray
        ``(H, W)`` canonical depth (background +inf), any float dtype.
    sigma : float
        Gaussian standard deviation, pixels (0: no smoothing).
    threshold : float
        Relative depth step that separates surfaces.

    Returns
    -------
    ndarray
        ``(H, W)`` float32: background stays +inf; surface pixels hold the
        average of their own region's depths, weighted by the Gaussian.

    Examples
    --------
    >>> z = np.repeat(np.array([[1.0, 1.0, 1.0, 1.5, 1.5, 1.5]]), 2, axis=0)  # two terraces, one step
    >>> smooth_depth(z, 1.0)[0].round(3).tolist()  # the 50 % step separates them: unchanged
    [1.0, 1.0, 1.0, 1.5, 1.5, 1.5]
    >>> [round(float(v), 4) for v in smooth_depth(np.array([[1.0, 1.0, 1.01, 1.01]]), 1.0)[0]]  # 1 %: smoothed
    [1.0008, 1.0032, 1.0068, 1.0092]
    """
    z = _depth_plane(depth)
    if not (math.isfinite(sigma) and sigma >= 0):
        raise ParamError(f"sigma must be a finite number >= 0, got {sigma!r}")
    surf = _surface(z)
    out = np.where(surf, z, np.float32(np.inf)).astype(np.float32)
    if sigma == 0 or not surf.any():
        return out
    from scipy import ndimage

    lab = regions_from_depth(np.where(surf, z, np.float32(np.inf)), threshold=threshold, min_pixels=1)
    lab = lab.astype(np.int32)
    zs = np.where(surf, z, 0).astype(np.float64)
    pad = int(math.ceil(3 * sigma))
    h, w = z.shape
    for i, box in enumerate(ndimage.find_objects(lab), start=1):  # one pass for every region's bounding box
        if box is None:
            continue
        r0, r1 = max(box[0].start - pad, 0), min(box[0].stop + pad, h)
        c0, c1 = max(box[1].start - pad, 0), min(box[1].stop + pad, w)
        m = (lab[r0:r1, c0:c1] == i).astype(np.float64)
        num = cv2.GaussianBlur(zs[r0:r1, c0:c1] * m, (0, 0), sigma, borderType=cv2.BORDER_CONSTANT)
        den = cv2.GaussianBlur(m, (0, 0), sigma, borderType=cv2.BORDER_CONSTANT)
        sel = m > 0
        out[r0:r1, c0:c1][sel] = (num[sel] / den[sel]).astype(np.float32)
    return out


@dataclass(frozen=True)
class LightFit:
    """A directional light fitted to a render's diffuse shading (:func:`fit_directional_light`).

    Attributes
    ----------
    direction : ndarray
        ``(3,)`` unit vector towards the light, in the normals' space.
    ambient, gain : float
        The fit ``shading ≈ ambient + gain · max(N·L, 0)`` on lit pixels.
    rms : float
        Robust spread (1.4826 · MAD) of the inliers' residuals, in shading units.
    inliers : float
        Share of the usable pixels the fit explains (lit and within 3 spreads).
    """

    direction: np.ndarray
    ambient: float
    gain: float
    rms: float
    inliers: float


def _shading_samples(beauty: np.ndarray, albedo: np.ndarray, normals: np.ndarray,
                     valid: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Diffuse shading ``beauty / albedo`` and unit normals where both are trustworthy, and that mask."""
    b = np.asarray(beauty, np.float32)
    a = np.asarray(albedo, np.float32)
    n = np.asarray(normals, np.float32)
    if b.shape != a.shape or n.shape != b.shape + (3,):
        raise ParamError(f"beauty {b.shape}, albedo {a.shape} and normals {n.shape} must be (H, W), (H, W), (H, W, 3)")
    with np.errstate(invalid="ignore", over="ignore"):
        length = np.sqrt((n.astype(np.float64) ** 2).sum(-1))
        ok = (a > 0.05) & np.isfinite(b) & (b >= 0) & (np.abs(length - 1) < 0.01)  # filtered silhouettes: |N| < 1
    if valid is not None:
        ok &= np.asarray(valid, bool)
    shade = (b[ok] / a[ok]).astype(np.float64)
    return shade, n[ok].astype(np.float64) / length[ok][:, None], ok


def fit_directional_light(beauty: np.ndarray, albedo: np.ndarray, normals: np.ndarray, *,
                          valid: np.ndarray | None = None, iterations: int = 8) -> LightFit | None:
    """The directional light that explains a render's diffuse shading, or None.

    Not from the seed: the cel, comic and stylized-shadow looks of seed §3.2
    and §4.3 need the light's direction, which renders seldom store. Under
    one directional light and a constant ambient, the diffuse shading
    ``s = luminance(beauty) / luminance(albedo)`` of a Lambertian surface is
    ``ambient + gain · max(N·L, 0) · visibility``; lit pixels (visibility 1,
    ``N·L > 0``) make that linear in ``(ambient, gain · L)``. Least squares on
    the brighter 70 % of the pixels, then repeatedly on the inliers (facing
    the fitted light, within 3 robust spreads), leave out the shadows,
    specular highlights and back faces.

    Parameters
    ----------
    beauty, albedo : ndarray
        ``(H, W)`` luminance of the beauty and of the diffuse colour (linear).
    normals : ndarray
        ``(H, W, 3)`` unit normals, any space (the direction comes out in it).
    valid : ndarray of bool, optional
        ``(H, W)`` surface pixels to use (e.g. finite depth).
    iterations : int
        Refits on the inliers.

    Returns
    -------
    LightFit or None
        None when fewer than 100 pixels are usable, the fit has no positive
        gain, or it explains under a quarter of them.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> n = rng.normal(size=(40, 40, 3)); n /= np.linalg.norm(n, axis=-1, keepdims=True)
    >>> light = np.array([0.48, 0.6, 0.64])
    >>> s = 0.2 + 0.9 * np.maximum(n @ light, 0)
    >>> fit = fit_directional_light(s, np.ones((40, 40)), n)
    >>> fit.direction.round(3).tolist(), round(fit.ambient, 3), round(fit.gain, 3)
    ([0.48, 0.6, 0.64], 0.2, 0.9)
    """
    shade, n, _ = _shading_samples(beauty, albedo, normals, valid)
    if shade.size < 100:
        return None
    sel = shade > np.percentile(shade, 30)
    ambient = gain = spread = 0.0
    direction = np.zeros(3)
    for _ in range(max(1, iterations)):
        if np.count_nonzero(sel) < 50:
            return None
        x = np.column_stack([np.ones(np.count_nonzero(sel)), n[sel]])
        coef, *_ = np.linalg.lstsq(x, shade[sel], rcond=None)
        gain = float(np.linalg.norm(coef[1:]))
        if not gain > 1e-6:
            return None
        ambient, direction = float(coef[0]), coef[1:] / gain
        cos = n @ direction
        residual = shade - (ambient + gain * np.maximum(cos, 0.0))
        spread = float(1.4826 * np.median(np.abs(residual[sel])))
        sel = (cos > 0.15) & (np.abs(residual) < 3 * max(spread, 1e-6))
    share = float(np.count_nonzero(sel)) / shade.size
    if share < 0.25:
        return None
    return LightFit(direction.astype(np.float64), ambient, gain, spread, share)


def shadow_from_shading(beauty: np.ndarray, albedo: np.ndarray, normals: np.ndarray, light: LightFit, *,
                        valid: np.ndarray | None = None, denoise: bool = True) -> np.ndarray:
    """A shadow matte (1 lit, 0 in shadow or facing away) from a render's diffuse shading and its light.

    Not from the seed: the matte of seed §4.3.3 (DeCoro's stylized shadows)
    for renders without a shadow pass: ``(s - ambient) / (gain · N·L)`` with
    ``s = beauty / albedo`` and the :func:`fit_directional_light` fit, clipped
    to [0, 1]; 0 where ``N·L <= 0.05`` (the terminator and back faces, in
    the light's shadow too) or the albedo is too dark to tell (< 0.02).

    Parameters
    ----------
    beauty, albedo : ndarray
        ``(H, W)`` luminances (linear).
    normals : ndarray
        ``(H, W, 3)`` unit normals in the light's space.
    light : LightFit
        The fitted light.
    valid : ndarray of bool, optional
        Surface pixels; others are 0.
    denoise : bool
        A 5x5 median on the matte (images at least 5 px on each side):
        path-traced shading with few samples scatters dark specks over lit
        faces, which stylization would inflate into blobs.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 visibility in [0, 1], never NaN.

    Examples
    --------
    >>> n = np.zeros((1, 3, 3)); n[..., 2] = 1
    >>> fit = LightFit(np.array([0.0, 0.0, 1.0]), 0.2, 0.8, 0.0, 1.0)
    >>> shadow_from_shading(np.array([[1.0, 0.2, 0.6]]), np.ones((1, 3)), n, fit, denoise=False).round(4).tolist()
    [[1.0, 0.0, 0.5]]
    """
    b = np.asarray(beauty, np.float32)
    a = np.asarray(albedo, np.float32)
    n = np.asarray(normals, np.float32)
    cos = n @ np.asarray(light.direction, np.float32)
    usable = (cos > 0.05) & (a > 0.02) & np.isfinite(b)
    if valid is not None:
        usable &= np.asarray(valid, bool)
    out = np.zeros(b.shape, np.float32)
    s = b[usable] / a[usable]
    out[usable] = np.clip((s - np.float32(light.ambient)) / (np.float32(light.gain) * cos[usable]), 0.0, 1.0)
    if denoise and min(out.shape) >= 5:
        # a path tracer's few samples scatter dark specks over lit faces: a 5x5 median keeps shadow edges, drops specks
        out = cv2.medianBlur(out, 5)
        if valid is not None:
            out[~np.asarray(valid, bool)] = 0.0
    return out
