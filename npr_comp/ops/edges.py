"""Image-space edge detection on G-buffers, and anti-aliased line drawing.

Seed §3.1 (Fig. 10): silhouettes and creases found with image processing on
the depth buffer (C0 discontinuities), the normal map (C1 discontinuities,
creases) and object ids, instead of the colour buffer (which misses
same-coloured overlaps and finds texture detail: :func:`color_edges` is here
for comparison). :func:`silhouette_edges` is the V·N test of eq 21–22.

Conventions
-----------
* An edge mask is ``(H, W)`` float32 in {0, 1}; a coverage is ``(H, W)``
  float32 in [0, 1] (anti-aliased).
* Edge pixels sit on the *near* side of a depth step (the silhouette belongs
  to the foreground object), so a step between columns ``c`` and ``c + 1``
  with the near surface on the left marks exactly column ``c``. Creases and
  colour edges, which have no near side, mark the left / upper pixel of the
  pair (colour edges: the darker one).
* Depth criteria are relative (log or inverse depth), so they do not change
  when depth is scaled, and background pixels (0, 1e10, +inf, NaN under the
  ``auto`` policy, see :mod:`npr_comp.ops.depth`) are +inf: a surface next to
  the background is always a silhouette, background next to background never.
* Outputs never contain NaN or inf, whatever the input.

Operators (:data:`EDGE_OPERATORS`), the accuracy/speed trade of the detectors:

============== ==============================================================
``planar``     (the depth default) ``neighbour``'s steps, less those that a
               locally planar surface explains: a step between ``p`` and
               ``q`` is dropped when the plane through the two pixels before
               it (inverse depth is affine on a plane seen in perspective)
               predicts ``q`` within the threshold, and the plane through the
               two after it predicts ``p``. A floor seen at a grazing angle
               (towards the horizon) never fires; steps keep ``neighbour``'s
               exact one-pixel placement, at a cost of a few per cent (only
               the candidate pairs are examined). Normals and colour: as
               ``neighbour``.
``neighbour``  differences to the 4-neighbours: exact one-pixel placement,
               cheapest; a plane seen at a grazing angle (a floor towards the
               horizon) fires once its per-pixel depth change passes the
               threshold.
``sobel``      3x3 Sobel gradient (normalised so a step of height h reads h),
               then thinned to one pixel by non-maximum suppression along
               x or y (for depth among the near-side pixels, so neither the
               background nor the far side suppresses them); smoother on
               noisy data.
``scharr``     as Sobel with Scharr's rotation-invariant weights.
``laplacian``  depth: second difference of *inverse* depth (depth for an
               orthographic camera), relative to it, near side only. Planes
               are affine in inverse depth, so floors and walls never fire
               however grazing; a one-pixel-wide strip between two steps can
               be missed. Normals/colour: the 4-neighbour Laplacian.
============== ==============================================================

Anti-aliasing of lines (:data:`AA_MODES`, :func:`line_coverage`):
``none`` (binary), ``fast`` (a chamfer distance cone in 8-bit fixed point,
widths up to 30 px, 1/16-pixel steps), ``exact`` (Euclidean distance
transform), ``smooth`` (edge pixels traced into chains with OpenCV, the
chains smoothed to remove the pixel staircase and drawn as round-capped
polylines at 4x4 supersampling).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence

import cv2
import numpy as np

from ..errors import ParamError
from .alpha import COVERED, OPAQUE
from .depth import canonical_depth, parse_depth_background

__all__ = [
    "EDGE_OPERATORS",
    "AA_MODES",
    "depth_edges",
    "normal_edges",
    "far_side",
    "id_edges",
    "color_edges",
    "silhouette_edges",
    "background_adjacent",
    "despeckle",
    "reduced_widths",
    "line_coverage",
    "draw_lines",
    "double_contour",
    "OUTLINE_LINES",
    "OUTLINE_SILHOUETTES",
    "outline",
    "outline_coverage",
]

#: Operators of :func:`depth_edges`, :func:`normal_edges` and :func:`color_edges`.
EDGE_OPERATORS = ("planar", "neighbour", "sobel", "scharr", "laplacian")
#: The operators that compare 4-neighbours (one pass over pixel pairs; ``planar`` differs from
#: ``neighbour`` on depth only).
_PAIR_OPERATORS = ("planar", "neighbour")
#: Anti-aliasing modes of :func:`line_coverage`.
AA_MODES = ("none", "fast", "exact", "smooth")

_FAST_SCALE = 16  # fixed-point steps per pixel of the 'fast' cone
_FAST_MAX_RADIUS = 255 // _FAST_SCALE - 0.5  # (w/2 + 0.5) must fit in uint8


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
def _check_2d(name: str, a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    if a.ndim != 2:
        raise ParamError(f"{name} must be (H, W), got shape {a.shape}")
    return a


def _canonical(depth: np.ndarray, background: str | float = "auto", far: float | None = None) -> np.ndarray:
    """:func:`~npr_comp.ops.depth.canonical_depth`, with a one-pass check for a plane that is canonical already.

    Under ``"inf"`` a float32 plane without NaN or -inf is returned as it is;
    its minimum (NaN when it holds one) tells, in one pass instead of two.
    """
    a = np.asarray(depth)
    if a.dtype == np.float32 and a.size and parse_depth_background(background) == "inf":
        m = float(a.min())
        if m == m and m != -math.inf:
            return a
    return canonical_depth(a, background=background, far=far)


def _check_operator(operator: str) -> str:
    if operator not in EDGE_OPERATORS:
        raise ParamError(f"operator must be one of {', '.join(EDGE_OPERATORS)}, got {operator!r}")
    return operator


def _pair_marks(axis: int, mark_a: np.ndarray, mark_b: np.ndarray, out: np.ndarray) -> None:
    """OR pair decisions into ``out``: ``mark_a``/``mark_b`` for the first/second pixel of each pair."""
    if axis == 1:
        out[:, :-1] |= mark_a
        out[:, 1:] |= mark_b
    else:
        out[:-1] |= mark_a
        out[1:] |= mark_b


_TINY = 64  # OpenCV reads arrays of <= 4 elements as scalars: use numpy below this size

_CMP = {cv2.CMP_GT: np.greater, cv2.CMP_LT: np.less, cv2.CMP_NE: np.not_equal, cv2.CMP_EQ: np.equal,
        cv2.CMP_GE: np.greater_equal}


def _mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return cv2.multiply(a, b) if a.size > _TINY else a * b


def _add(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return cv2.add(a, b) if a.size > _TINY else a + b


def _sub(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    if a.size > _TINY:
        return cv2.subtract(a, b)
    with np.errstate(invalid="ignore"):
        return a - b


def _cmp(a: np.ndarray, b, op: int) -> np.ndarray:
    """0/255 uint8 comparison (NaN compares false, except for CMP_NE)."""
    if a.size > _TINY:
        return cv2.compare(a, b, op)
    with np.errstate(invalid="ignore"):
        return _CMP[op](a, b).astype(np.uint8) * np.uint8(255)


def _and(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return cv2.bitwise_and(a, b) if a.size > _TINY else a & b


def _or(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return cv2.bitwise_or(a, b) if a.size > _TINY else a | b


def _mark_u8(axis: int, first: np.ndarray | None, second: np.ndarray | None, out: np.ndarray) -> None:
    """OR uint8 (0/255) pair masks into a uint8 ``out`` (OpenCV: several times faster than numpy here)."""
    if axis == 1:
        a, b = out[:, :-1], out[:, 1:]
    else:
        a, b = out[:-1], out[1:]
    big = a.size > _TINY  # OpenCV writes into the (strided) views in place
    for view, m in ((a, first), (b, second)):
        if m is not None:
            if big:
                cv2.bitwise_or(view, m, dst=view)
            else:
                view |= m


def _u8_to_mask(e: np.ndarray) -> np.ndarray:
    return (e > 0).astype(np.float32)


def _pairs(a: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """(first, second) pixel of every horizontal (axis 1) or vertical (axis 0) pair."""
    return (a[:, :-1], a[:, 1:]) if axis == 1 else (a[:-1], a[1:])


def _gradient(plane: np.ndarray, operator: str) -> tuple[np.ndarray, np.ndarray]:
    """x and y derivatives normalised so that a unit step reads 1 at the pixels beside it."""
    if operator == "sobel":
        gx = cv2.Sobel(plane, cv2.CV_32F, 1, 0, ksize=3, scale=0.25, borderType=cv2.BORDER_REPLICATE)
        gy = cv2.Sobel(plane, cv2.CV_32F, 0, 1, ksize=3, scale=0.25, borderType=cv2.BORDER_REPLICATE)
    else:  # scharr
        gx = cv2.Scharr(plane, cv2.CV_32F, 1, 0, scale=1 / 16, borderType=cv2.BORDER_REPLICATE)
        gy = cv2.Scharr(plane, cv2.CV_32F, 0, 1, scale=1 / 16, borderType=cv2.BORDER_REPLICATE)
    return gx, gy


def _laplacian(plane: np.ndarray) -> np.ndarray:
    """4-neighbour Laplacian (sum of neighbours minus 4x the pixel), replicated border."""
    return cv2.Laplacian(plane, cv2.CV_32F, ksize=1, borderType=cv2.BORDER_REPLICATE)


def _thin(resp: np.ndarray, horizontal: np.ndarray) -> np.ndarray:
    """Non-maximum suppression along x (where ``horizontal``) or y, ties kept on the left/upper pixel.

    A pixel survives when its response is ``>=`` the next pixel's and ``>``
    the previous pixel's along the axis, so a two-pixel-wide ridge of equal
    responses (an ideal step under a 3x3 operator) keeps its first pixel.
    ``horizontal`` is a bool mask; returns a 0/255 uint8 mask.
    """
    p = cv2.copyMakeBorder(resp, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=-1.0)
    c = p[1:-1, 1:-1]
    keep_x = _and(_cmp(c, p[1:-1, 2:], cv2.CMP_GE), _cmp(c, p[1:-1, :-2], cv2.CMP_GT))
    keep_y = _and(_cmp(c, p[2:, 1:-1], cv2.CMP_GE), _cmp(c, p[:-2, 1:-1], cv2.CMP_GT))
    h8 = horizontal.view(np.uint8) * np.uint8(255) if horizontal.dtype == bool else horizontal
    return _or(_and(keep_x, h8), _and(keep_y, ~h8))


# ---------------------------------------------------------------------------
# detectors
# ---------------------------------------------------------------------------
def depth_edges(depth: np.ndarray, *, threshold: float = 0.05, operator: str = "planar",
                background: str | float = "auto", far: float | None = None,
                perspective: bool = True) -> np.ndarray:
    """Depth (C0) discontinuities with a scale-invariant criterion (seed §3.1, Fig. 10b).

    ``neighbour``: a pixel ``p`` is an edge when a 4-neighbour ``q`` is
    farther by more than the relative ``threshold``,
    ``log z_q - log z_p > log(1 + threshold)`` (``z_q > z_p (1 + threshold)``).
    ``planar`` (default): the ``neighbour`` steps that no locally planar
    surface explains. With ``p-1, p, q, q+1`` in a row (or column) and
    ``w = 1 / z`` (affine in screen space on a plane seen in perspective;
    ``w = z`` for orthographic views), the plane through ``p-1, p`` predicts
    ``w_q ≈ 2 w_p - w_{p-1}`` (clamped at 0, the horizon) and the plane
    through ``q, q+1`` predicts ``w_p ≈ 2 w_q - w_{q+1}``; a prediction
    *explains* the pair when it is within the factor ``1 + threshold`` of the
    actual value. The step is dropped when every side that lies on a surface
    and inside the frame explains it (a pair with no such side keeps its
    step). A plane seen at a grazing angle, whose per-pixel depth change
    passes the threshold towards the horizon, gives no edge; between two flat
    surfaces ``planar`` equals ``neighbour``. Where a plane meets the
    background it keeps its edge unless its extrapolation reaches the
    horizon first.
    ``sobel`` / ``scharr``: the gradient magnitude of ``log z`` exceeds
    ``log(1 + threshold)``, ``p`` is nearer than the mean of its 3x3
    neighbourhood (the near side), and its magnitude is a maximum among the
    near-side pixels beside it along x or y, whichever axis the gradient
    leans to (non-maximum suppression: one pixel wide, like ``neighbour``).
    ``laplacian``: ``-Δw / w > t / (1 + t)``
    with ``w = 1 / z`` (``w = z`` and ``Δz / z > t`` for orthographic
    views), which is the same threshold for a straight step and zero on any
    plane. Scaling depth by any factor gives the same edges.

    Parameters
    ----------
    depth : ndarray
        ``(H, W)`` depth along the view axis, any float dtype (float16 is
        promoted).
    threshold : float
        Relative depth jump (0.05 = 5 %), > 0.
    operator : str
        One of :data:`EDGE_OPERATORS`.
    background : str or float
        Background policy, as in :func:`~npr_comp.ops.depth.canonical_depth`.
    far : float, optional
        Far distance (world units) of the ``"far"`` policy.
    perspective : bool
        Perspective camera (``planar`` and ``laplacian`` use inverse depth);
        False for orthographic views (depth itself is affine on planes).

    Returns
    -------
    ndarray
        ``(H, W)`` float32 mask, 1 on the near side of each step, else 0.

    Examples
    --------
    >>> z = np.ones((3, 6), np.float32); z[:, 3:] = 2.0
    >>> depth_edges(z)[0].tolist()
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    >>> depth_edges(z * 1000, operator="laplacian")[0].tolist()
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    >>> floor = np.repeat(8.0 / np.arange(1.0, 7.0), 3).reshape(6, 3)  # 1/z affine: a plane
    >>> int(depth_edges(floor, operator="neighbour").sum()), int(depth_edges(floor).sum())
    (15, 0)
    """
    depth = _check_2d("depth", depth)
    if not (threshold > 0 and math.isfinite(threshold)):
        raise ParamError(f"threshold must be > 0, got {threshold}")
    _check_operator(operator)
    z = _canonical(depth, background, far)
    lim = np.float32(math.log1p(threshold))
    if operator in _PAIR_OPERATORS:  # all background: every difference is NaN, no edge
        if z.dtype != np.float32:
            z = z.astype(np.float32)
        rng = _finite_range(z)
        if rng is None:
            return np.zeros(z.shape, np.float32)
        near, _ = _depth_steps8(z, threshold, rng[1], planar=operator == "planar", perspective=perspective)
        return _u8_to_mask(near)
    if operator != "laplacian":  # sobel / scharr on log depth, background a large finite value beyond the farthest surface
        rng = _finite_range(z)
        if rng is None:
            return np.zeros(z.shape, np.float32)
        return _filter_depth_edges(z, rng[0], rng[1], lim, operator)
    fg = np.isfinite(z)
    if not fg.any():
        return np.zeros(z.shape, np.float32)
    zf = z[fg]
    if operator == "laplacian":
        if perspective:
            w = np.zeros_like(z)  # background: inverse depth 0
            np.divide(1.0, z, out=w, where=fg)
            w /= np.float32(1.0 / zf.min())  # scale to <= 1 (scale invariance)
            lap = _laplacian(w)
            with np.errstate(divide="ignore", invalid="ignore"):
                r = -lap / w
            edge = fg & (r > np.float32(threshold / (1.0 + threshold)))
        else:
            zmax = float(zf.max())
            zs = np.where(fg, z, np.float32(zmax * 1e3 * (1.0 + threshold))) / np.float32(zmax)
            with np.errstate(divide="ignore", invalid="ignore"):
                r = _laplacian(zs) / zs
            edge = fg & (r > np.float32(threshold))
        return edge.astype(np.float32)
    raise AssertionError(operator)


def _filter_depth_edges(z: np.ndarray, zmin: float, zmax: float, lim: np.float32, operator: str) -> np.ndarray:
    """``sobel`` / ``scharr`` :func:`depth_edges` of a canonical plane whose finite depths span ``[zmin, zmax]``."""
    lo = float(np.log(np.float32(zmin)))
    hi = float(np.log(np.float32(zmax)))
    bgv = np.float32(hi - lo + max(10.0, 4.0 * float(lim)))
    large = z.size > _TINY and math.log(_F32_MAX) - 1.0 > float(bgv) + lo
    if large:  # in OpenCV: +inf -> the largest float32 (a fast log), shifted, then clipped to the background value
        lz = cv2.min(z, _F32_MAX)
        cv2.log(lz, dst=lz)
        cv2.subtract(lz, lo, dst=lz)
        cv2.min(lz, float(bgv), dst=lz)
    else:
        fg = np.isfinite(z)
        with np.errstate(divide="ignore", invalid="ignore"):
            lz = np.where(fg, np.log(z) - np.float32(lo), bgv).astype(np.float32)
    fg8 = _cmp(z, math.inf, cv2.CMP_LT)
    gx, gy = _gradient(lz, operator)
    mag = cv2.magnitude(gx, gy)
    mean = cv2.blur(lz, (3, 3), borderType=cv2.BORDER_REPLICATE)
    near = _and(fg8, _cmp(lz, mean, cv2.CMP_LT))  # the near side of the step
    # Non-maximum suppression among near-side pixels (the background and the far side, which
    # may respond more, never suppress them), along x or y, whichever the gradient leans to.
    if large:
        resp = cv2.copyTo(mag, near, np.full(z.shape, -1.0, np.float32))
        horizontal = cv2.compare(cv2.absdiff(gx, 0.0), cv2.absdiff(gy, 0.0), cv2.CMP_GE)
    else:
        resp = np.where(near > 0, mag, np.float32(-1.0))
        horizontal = _cmp(np.abs(gx), np.abs(gy), cv2.CMP_GE)
    edge = _and(_and(near, _cmp(mag, float(lim), cv2.CMP_GT)), _ridge(resp, horizontal))
    return _u8_to_mask(edge)


def _ridge(resp: np.ndarray, horizontal8: np.ndarray) -> np.ndarray:
    """Non-maximum suppression keeping ties on both sides: ``resp`` ``>=`` both neighbours along x
    (where ``horizontal8``, 0/255 uint8) or y; 0/255 uint8."""
    h, w = resp.shape
    if resp.size <= _TINY or h < 3 or w < 3:
        p = cv2.copyMakeBorder(resp, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=-1.0)
        c = p[1:-1, 1:-1]
        keep_x = _and(_cmp(c, p[1:-1, 2:], cv2.CMP_GE), _cmp(c, p[1:-1, :-2], cv2.CMP_GE))
        keep_y = _and(_cmp(c, p[2:, 1:-1], cv2.CMP_GE), _cmp(c, p[:-2, 1:-1], cv2.CMP_GE))
        return _or(_and(keep_x, horizontal8), _and(keep_y, ~horizontal8))
    # in place on views: a pixel beyond the border counts as -1, which every response (>= -1) beats
    keep = np.full((h, w), 255, np.uint8)
    for axis in (1, 0):
        a, b = _pairs(resp, axis)
        ka, kb = _pairs(keep, axis)
        ge, le = cv2.compare(a, b, cv2.CMP_GE), cv2.compare(a, b, cv2.CMP_LE)
        sel_a, sel_b = _pairs(horizontal8 if axis == 1 else cv2.bitwise_not(horizontal8), axis)
        # only the axis a pixel is suppressed along counts: clear where that axis applies and it loses
        cv2.bitwise_and(ka, cv2.bitwise_or(ge, cv2.bitwise_not(sel_a)), dst=ka)
        cv2.bitwise_and(kb, cv2.bitwise_or(le, cv2.bitwise_not(sel_b)), dst=kb)
    return keep


def _normal_planes(normals) -> list[np.ndarray]:
    """Three ``(H, W)`` float32 planes from an ``(H, W, 3)`` array or a sequence of 3 planes (no copy if possible)."""
    if isinstance(normals, (list, tuple)):
        if len(normals) != 3:
            raise ParamError(f"normals must be (H, W, 3) or 3 planes, got {len(normals)} planes")
        planes = [np.asarray(p, dtype=np.float32) for p in normals]
        if any(p.ndim != 2 or p.shape != planes[0].shape for p in planes):
            raise ParamError(f"normal planes must be (H, W) of one shape, got {[p.shape for p in planes]}")
        return planes
    n = np.asarray(normals)
    if n.ndim != 3 or n.shape[2] != 3:
        raise ParamError(f"normals must be (H, W, 3), got shape {n.shape}")
    if n.dtype != np.float32:
        n = n.astype(np.float32)
    return list(cv2.split(n)) if n.flags.c_contiguous else [np.ascontiguousarray(n[..., k]) for k in range(3)]


def _dot(a: list[np.ndarray], b: list[np.ndarray], bufs: list[np.ndarray]) -> np.ndarray:
    """``a0 b0 + a1 b1 + a2 b2`` (in that order); on large planes into two flat float32 buffers (:func:`_buffers`)."""
    if a[0].size <= _TINY:
        return _add(_add(_mul(a[0], b[0]), _mul(a[1], b[1])), _mul(a[2], b[2]))
    t, u = _view(bufs[0], a[0].shape), _view(bufs[1], a[0].shape)
    cv2.multiply(a[0], b[0], dst=t)
    cv2.multiply(a[1], b[1], dst=u)
    cv2.add(t, u, dst=t)
    cv2.multiply(a[2], b[2], dst=u)
    return cv2.add(t, u, dst=t)


def _unit_normals8(normals, bufs: list[np.ndarray] | None = None) -> tuple[list[np.ndarray], np.ndarray | None]:
    """Unit normal planes and the valid mask as 0/255 uint8 (None: all valid); see :func:`_unit_normals`.

    ``bufs``: two flat float32 scratch buffers (:func:`_buffers`) for the
    squared lengths, free again when this returns.
    """
    planes = _normal_planes(normals)
    if bufs is None and planes[0].size > _TINY:
        bufs = _buffers(planes[0].shape, np.float32, 2)
    l2 = _dot(planes, planes, bufs)
    v8 = _cmp(l2, 1e-12, cv2.CMP_GT)  # NaN: not valid
    big = l2.size > _TINY
    n_valid = cv2.countNonZero(v8) if big else int(np.count_nonzero(v8))
    if n_valid == 0:
        return [np.zeros_like(p) for p in planes], v8
    lo, hi = cv2.minMaxLoc(l2, mask=v8)[:2] if big else (float(l2[v8 > 0].min()), float(l2[v8 > 0].max()))
    total = cv2.sumElems(l2)[0] if big else float(l2.sum())
    finite = math.isfinite(total)
    if lo > 0.998 and hi < 1.002:  # unit length already (renderers' normals usually are)
        if finite:
            return planes, (None if n_valid == l2.size else v8)
        valid = v8 > 0
        return [np.where(valid, p, np.float32(0.0)) for p in planes], v8
    valid = v8 > 0
    with np.errstate(invalid="ignore", over="ignore"):
        valid &= l2 < np.float32(1e30)
        inv = np.zeros_like(l2)
        np.divide(1.0, np.sqrt(np.where(valid, l2, np.float32(1.0))), out=inv, where=valid)
        return [np.where(valid, p * inv, np.float32(0.0)) for p in planes], valid.view(np.uint8) * np.uint8(255)


def _unit_normals(normals) -> tuple[list[np.ndarray], np.ndarray | None]:
    """Unit normal planes and the valid mask (finite, non-zero length; None: all valid); invalid normals become 0.

    Normals that are unit length already (renderers' usually are) are not
    renormalised, which saves most of the work.
    """
    u, v8 = _unit_normals8(normals)
    return u, (None if v8 is None else v8 > 0)


def far_side(depth: np.ndarray, *, threshold: float = 0.05, background: str | float = "auto",
             operator: str = "planar", perspective: bool = True) -> np.ndarray:
    """Pixels on the *far* side of a depth step: a 4-neighbour is nearer by more than ``threshold`` (relative).

    The mirror image of :func:`depth_edges`'s ``neighbour`` rule: ``p`` is
    marked when a 4-neighbour ``q`` has ``log z_p - log z_q > log(1 +
    threshold)``; with the ``planar`` operator (default) only across the
    steps that ``depth_edges(operator="planar")`` keeps (none on a plane seen
    at a grazing angle). Background pixels next to a surface are on the far
    side. Used to keep crease detectors (seed §3.1, Fig. 10d) off the far
    side of silhouettes, where the normal jumps from one object to the one
    behind it; the seed itself does not need this step.

    Parameters
    ----------
    depth : ndarray
        ``(H, W)`` depth along the view axis (world units), any float dtype.
    threshold : float
        Relative depth jump (0.05 = 5 %), > 0; the same as the
        ``depth_threshold`` of the depth edges it accompanies.
    background : str or float
        Background policy, as in :func:`~npr_comp.ops.depth.canonical_depth`.
    operator : str
        ``planar`` or ``neighbour`` (the depth-step rules of :func:`depth_edges`).
    perspective : bool
        Perspective camera (the ``planar`` plane test uses inverse depth).

    Returns
    -------
    ndarray
        ``(H, W)`` bool, True on the far side of each depth step.

    Examples
    --------
    >>> z = np.ones((1, 4), np.float32); z[0, 2:] = 3.0
    >>> far_side(z).tolist()
    [[False, False, True, False]]
    >>> far_side(np.array([[2.0, 0.0]])).tolist()   # background (0) beside a surface
    [[False, True]]
    """
    z = _canonical(_check_2d("depth", depth), background)
    if not threshold > 0:  # also refuses NaN
        raise ParamError(f"threshold must be > 0, got {threshold}")
    if operator not in _PAIR_OPERATORS:
        raise ParamError(f"operator must be one of {', '.join(_PAIR_OPERATORS)}, got {operator!r}")
    if z.dtype != np.float32:
        z = z.astype(np.float32)
    rng = _finite_range(z)
    if rng is None:
        return np.zeros(z.shape, bool)
    return _depth_steps8(z, threshold, rng[1], planar=operator == "planar", perspective=perspective)[1] > 0


_F32_MAX = float(np.finfo(np.float32).max)


_SCRATCH = threading.local()  # per thread: slot name -> uint8 buffer
_SCRATCH_MAX = 32 << 20  # bytes of scratch a thread keeps (the float32 and uint8 temporaries of a 1080p frame)


def _buffers(shape: tuple[int, int], dtype, n: int, slot: str = "") -> list:
    """``n`` flat buffers of ``H * W`` items; ``view(buf, shape)`` gives a contiguous array of a smaller shape.

    With a ``slot`` name they are this thread's scratch buffers of that name,
    kept between calls while they fit in :data:`_SCRATCH_MAX` in all: the
    memory stays mapped, so the temporaries of every frame do not page-fault
    and get zeroed by the kernel again. The caller must be done with them
    before the slot is asked for again (the lines pipeline runs its steps
    one after the other).
    """
    size = shape[0] * shape[1]
    if not slot:
        return [np.empty(size, dtype) for _ in range(n)]
    cache = _SCRATCH.__dict__
    nbytes = size * np.dtype(dtype).itemsize
    out = []
    for i in range(n):
        key = f"{slot}{i}"
        buf = cache.get(key)
        if buf is None or buf.size < nbytes:
            kept = sum(b.size for k, b in cache.items() if k != key)
            buf = np.empty(nbytes, np.uint8)
            if kept + nbytes <= _SCRATCH_MAX:
                cache[key] = buf
            else:
                cache.pop(key, None)
        out.append(buf[:nbytes].view(dtype))
    return out


def _view(buf: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    return buf[:shape[0] * shape[1]].reshape(shape)


def _zeroed(shape: tuple[int, int], n: int, slot: str) -> list[np.ndarray]:
    """``n`` zeroed ``(H, W)`` uint8 masks in this thread's scratch ``slot`` (:func:`_buffers`).

    For the per-frame masks of the lines pipeline: memory that stays mapped
    between frames is not page-faulted and zeroed by the kernel again, which
    fresh ``np.zeros`` pages are (the first write into them pays for it).
    Valid until the slot is asked for again.
    """
    out = []
    for b in _buffers(shape, np.uint8, n, slot):
        v = _view(b, shape)
        v.fill(0)
        out.append(v)
    return out


def _depth_steps8(z: np.ndarray, threshold: float, zmax: float | None = None, *, planar: bool = True,
                  perspective: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Near and far side of the depth steps of a canonical float32 plane in one pass.

    ``(near, far)``, 0/255 uint8: exactly :func:`depth_edges` and
    :func:`far_side` of ``z`` under the ``"inf"`` policy with the ``planar``
    (``planar``) or ``neighbour`` operator, sharing the log, the differences
    and the plane test (OpenCV compares float32 with the threshold rounded
    to float32). ``zmax``: the farthest finite depth, when known; then the
    background (+inf) is taken as the largest float32, whose log is much
    faster in OpenCV than that of +inf and, being far beyond every surface,
    compares the same way (a step from every surface, none between two
    background pixels). Planes of more than ``_TINY`` pixels get this
    thread's scratch masks (:func:`_zeroed`): valid until the next call.
    """
    lim = float(np.float32(math.log1p(threshold)))
    big = z.size > _TINY
    with np.errstate(divide="ignore", invalid="ignore"):
        if big:
            zbuf, dbuf = _buffers(z.shape, np.float32, 2, "f")
            lz = _view(zbuf, z.shape)
            if zmax is not None and zmax > 0 and math.log(zmax) + lim + 1.0 < math.log(_F32_MAX):
                cv2.min(z, _F32_MAX, dst=lz)
                cv2.log(lz, dst=lz)
            else:
                cv2.log(z, dst=lz)
        else:
            lz = np.log(z)
    if big:
        near, far = _zeroed(z.shape, 2, "s")  # scratch: the caller is done with them before the next frame
        gbuf, lbuf = _buffers(z.shape, np.uint8, 2, "b")
    else:
        near, far = np.zeros(z.shape, np.uint8), np.zeros(z.shape, np.uint8)
    for axis in (1, 0):
        a, b = _pairs(lz, axis)
        if a.size == 0:
            continue
        if big:
            d = cv2.subtract(b, a, dst=_view(dbuf, a.shape))
            gt = cv2.compare(d, lim, cv2.CMP_GT, dst=_view(gbuf, a.shape))
            lt = cv2.compare(d, -lim, cv2.CMP_LT, dst=_view(lbuf, a.shape))
        else:
            d = _sub(b, a)
            gt, lt = _cmp(d, lim, cv2.CMP_GT), _cmp(d, -lim, cv2.CMP_LT)
        if planar:
            _drop_planar_steps(z, axis, gt, lt, 1.0 + threshold, perspective)
        _mark_u8(axis, gt, lt, near)
        _mark_u8(axis, lt, gt, far)
    return near, far


def _drop_planar_steps(z: np.ndarray, axis: int, gt: np.ndarray, lt: np.ndarray, k: float,
                       perspective: bool) -> None:
    """Clear, in place, the step pairs of ``gt`` / ``lt`` (0/255 pair masks along ``axis``) that a plane explains.

    The ``planar`` test of :func:`depth_edges`, decided in float64 at the
    candidate pairs only (a few per cent of the pixels), so it costs little
    beside the dense ``neighbour`` pass.
    """
    cand = _or(gt, lt)
    if cand.size > _TINY:
        pts = cv2.findNonZero(cand)
        if pts is None:
            return
        pts = pts.reshape(-1, 2)
        xs, ys = pts[:, 0], pts[:, 1]
    else:
        ys, xs = np.nonzero(cand)
        if ys.size == 0:
            return
    drop = _plane_explained(z, axis, ys, xs, k, perspective)
    if drop.any():
        ys, xs = ys[drop], xs[drop]
        gt[ys, xs] = 0
        lt[ys, xs] = 0


def _plane_explained(z: np.ndarray, axis: int, ys: np.ndarray, xs: np.ndarray, k: float,
                     perspective: bool) -> np.ndarray:
    """Whether a locally planar surface explains the pairs ``p = (ys, xs)``, ``q = p + 1`` along ``axis``.

    With ``w = 1 / z`` (``z`` when orthographic): the plane through
    ``p-1, p`` predicts ``w_q`` as ``2 w_p - w_{p-1}`` (perspective: at
    least 0, the horizon), the one through ``q, q+1`` predicts ``w_p`` as
    ``2 w_q - w_{q+1}``; a prediction explains the pair within the factor
    ``k``. A side takes part when its two pixels are surfaces
    (``0 < z < inf``) inside the frame and the next pixel out, where there is
    one, lies on their plane too (``p-2, p-1, p`` or ``q, q+1, q+2``
    collinear within ``k``): two pixels on different surfaces (ground beside
    a nearer object) say nothing about a plane. The pair is explained when a
    side takes part and every side that does explains it. ``(N,)`` bool.
    """
    h, w = z.shape
    n, pos, step = (w, xs, 1) if axis == 1 else (h, ys, w)
    zf = z.reshape(-1)  # a copy only for a non-contiguous plane
    pos = pos.astype(np.int64)
    base = ys.astype(np.int64) * w + xs - pos * step  # flat index of the row / column start
    offs = np.arange(-2, 4, dtype=np.int64)[:, None]  # p-2, p-1, p, q, q+1, q+2
    idx = base + np.clip(pos + offs, 0, n - 1) * step
    with np.errstate(all="ignore"):
        v = zf[idx].astype(np.float64)  # (6, N)
        surf = (v[1:5] > 0) & (v[1:5] < np.inf)
        if perspective:
            np.divide(1.0, v, out=v)  # background (+inf) -> 0
        # the plane of each side at the pixel beyond it: q from p-1, p; p from q, q+1; p from p-2, p-1; q from q+2, q+1
        pred = 2.0 * v[[2, 3, 1, 4]] - v[[1, 4, 0, 5]]
        actual = v[[3, 2, 2, 3]]
        if perspective:  # at or beyond the horizon: the background's 0
            np.maximum(pred, 0.0, out=pred)
        fits = (pred <= k * actual) & (actual <= k * pred)
        left = (pos >= 1) & surf[0] & surf[1] & ((pos < 2) | fits[2])
        right = (pos + 2 < n) & surf[2] & surf[3] & ((pos + 3 >= n) | fits[3])
        return (left | right) & (fits[0] | ~left) & (fits[1] | ~right)


def normal_edges(normals: np.ndarray, *, threshold: float = 40.0, operator: str = "neighbour",
                 depth: np.ndarray | None = None, depth_threshold: float = 0.05) -> np.ndarray:
    """Normal (C1) discontinuities: creases sharper than ``threshold`` degrees (seed §3.1, Fig. 10d).

    ``neighbour`` (and ``planar``, which differs on depth only): a pixel is
    an edge when the angle between its normal and its right or lower
    neighbour's exceeds ``threshold`` (the left/upper pixel of the pair is
    marked). Filter operators: the per-component
    response (a step from ``n1`` to ``n2`` reads ``|n2 - n1| = 2 sin(θ/2)``)
    is compared with ``2 sin(threshold / 2)`` and thinned by non-maximum
    suppression; within one pixel of invalid normals the neighbour rule is
    used. Invalid normals (zero length, NaN) take part in no edge. The angle
    does not depend on the space the normals are in.

    Parameters
    ----------
    normals : ndarray or sequence of 3 ndarray
        ``(H, W, 3)`` float32 normals (need not be unit length), or their
        three ``(H, W)`` float32 planes (avoids a copy).
    threshold : float
        Crease angle in degrees, in (0, 180).
    operator : str
        One of :data:`EDGE_OPERATORS`.
    depth : ndarray, optional
        ``(H, W)`` float depth (world units, background policy ``auto``):
        creases on the far side of its steps are dropped (:func:`far_side`).
    depth_threshold : float
        Relative jump of a depth step, for ``depth``.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 mask.

    Examples
    --------
    >>> n = np.zeros((2, 4, 3), np.float32); n[:, :2, 2] = 1; n[:, 2:, 0] = 1
    >>> normal_edges(n, threshold=30)[0].tolist()
    [0.0, 1.0, 0.0, 0.0]
    >>> normal_edges(n, threshold=30, operator="sobel")[0].tolist()
    [0.0, 1.0, 0.0, 0.0]
    """
    e = _normal_edges(normals, threshold, operator)
    if depth is not None:
        e[far_side(depth, threshold=depth_threshold)] = 0.0
    return e


def _normal_edges8(normals, threshold: float) -> tuple[np.ndarray, list[np.ndarray], np.ndarray | None]:
    """The ``neighbour`` creases as 0/255 uint8, with the unit planes and the 0/255 valid mask (None: all valid)."""
    if not 0 < threshold < 180:
        raise ParamError(f"threshold must be in (0, 180) degrees, got {threshold}")
    planes = _normal_planes(normals)
    shape = planes[0].shape
    big = planes[0].size > _TINY
    bufs = _buffers(shape, np.float32, 2, "f") if big else []
    u, v8 = _unit_normals8(planes, bufs or None)  # then the buffers hold the dot products
    cos_t = float(math.cos(math.radians(threshold)))
    e8, = _zeroed(shape, 1, "e") if big else (np.zeros(shape, np.uint8),)
    hbuf, = _buffers(e8.shape, np.uint8, 1, "b") if big else (None,)
    for axis in (1, 0):
        a = [_pairs(c, axis) for c in u]
        if a[0][0].size == 0:
            continue
        d = _dot([p for p, _ in a], [q for _, q in a], bufs)
        if big:
            hit = cv2.compare(d, cos_t, cv2.CMP_LT, dst=_view(hbuf, d.shape))
            if v8 is not None:
                va, vb = _pairs(v8, axis)
                cv2.bitwise_and(hit, va, dst=hit)
                cv2.bitwise_and(hit, vb, dst=hit)
        else:
            hit = _cmp(d, cos_t, cv2.CMP_LT)
            if v8 is not None:
                va, vb = _pairs(v8, axis)
                hit = _and(_and(hit, va), vb)
        _mark_u8(axis, hit, None, e8)
    return e8, u, v8


def _normal_edges(normals, threshold: float, operator: str) -> np.ndarray:
    if not 0 < threshold < 180:
        raise ParamError(f"threshold must be in (0, 180) degrees, got {threshold}")
    _check_operator(operator)
    e8, u, v8 = _normal_edges8(normals, threshold)
    if operator in _PAIR_OPERATORS or min(e8.shape) < 3:
        return _u8_to_mask(e8)
    edge = e8 > 0
    valid = np.ones(edge.shape, bool) if v8 is None else v8 > 0
    chord2 = float(2.0 * math.sin(math.radians(threshold) / 2.0)) ** 2

    def sumsq(planes: list[np.ndarray]) -> np.ndarray:
        return _add(_add(_mul(planes[0], planes[0]), _mul(planes[1], planes[1])), _mul(planes[2], planes[2]))

    if operator == "laplacian":
        resp2 = sumsq([_laplacian(c) for c in u])
        ex = sumsq([cv2.Sobel(c, cv2.CV_32F, 1, 0, ksize=1, borderType=cv2.BORDER_REPLICATE) for c in u])
        ey = sumsq([cv2.Sobel(c, cv2.CV_32F, 0, 1, ksize=1, borderType=cv2.BORDER_REPLICATE) for c in u])
    else:
        g = [_gradient(c, operator) for c in u]
        ex = sumsq([x for x, _ in g])
        ey = sumsq([y for _, y in g])
        resp2 = _add(ex, ey)
    inner = cv2.erode(valid.view(np.uint8), np.ones((3, 3), np.uint8), borderType=cv2.BORDER_REPLICATE)
    inner8 = inner * np.uint8(255)
    filt = _and(_and(inner8, _cmp(resp2, chord2, cv2.CMP_GT)), _thin(resp2, _cmp(ex, ey, cv2.CMP_GE)))
    e8 = _or(filt, _and(edge.view(np.uint8) * np.uint8(255), ~inner8))
    return _u8_to_mask(e8)


def id_edges(ids: np.ndarray, *, depth: np.ndarray | None = None, background: str | float = "auto") -> np.ndarray:
    """Object-id boundaries (material/object edges, seed §3.1 Fig. 9).

    A pixel is an edge when a 4-neighbour has another id and lies behind it:
    farther in ``depth`` when depth is given (background depth is +inf;
    equal depths fall back to the id order), else when the pixel's id is the
    larger (so an object, id > 0, always carries its boundary with the
    background, id 0). Each boundary is exactly one pixel wide.

    Parameters
    ----------
    ids : ndarray
        ``(H, W)`` ids (float planes holding integers are rounded; NaN is 0).
    depth : ndarray, optional
        ``(H, W)`` float depth (world units) to put the line on the nearer object.
    background : str or float
        Background policy of ``depth`` (see :mod:`npr_comp.ops.depth`).

    Returns
    -------
    ndarray
        ``(H, W)`` float32 mask.

    Examples
    --------
    >>> i = np.zeros((1, 5), np.float32); i[0, 2:] = 3
    >>> id_edges(i).tolist()
    [[0.0, 0.0, 1.0, 0.0, 0.0]]
    """
    ids = _check_2d("ids", ids)
    a = np.asarray(ids, np.float32)
    a = np.rint(np.where(np.isfinite(a), a, np.float32(0.0)))
    z = None
    if depth is not None:
        depth = _check_2d("depth", depth)
        if depth.shape != a.shape:
            raise ParamError(f"depth has shape {depth.shape}, ids {a.shape}")
        z = _canonical(depth, background)
    e8 = np.zeros(a.shape, np.uint8)
    for axis in (1, 0):
        ia, ib = _pairs(a, axis)
        if ia.size == 0:
            continue
        diff = _cmp(ia, ib, cv2.CMP_NE)
        a_big = _cmp(ia, ib, cv2.CMP_GT)
        b_big = _cmp(ib, ia, cv2.CMP_GT)
        if z is None:
            first, second = _and(diff, a_big), _and(diff, b_big)
        else:
            za, zb = _pairs(z, axis)
            same = _cmp(za, zb, cv2.CMP_EQ)
            first = _and(_or(_cmp(zb, za, cv2.CMP_GT), _and(same, a_big)), diff)
            second = _and(_or(_cmp(za, zb, cv2.CMP_GT), _and(same, b_big)), diff)
        _mark_u8(axis, first, second, e8)
    return _u8_to_mask(e8)


def _clean_ids(raw: np.ndarray) -> np.ndarray:
    """The ids :func:`id_edges` compares, from id values as the nodes read them (``nan_to_num`` first).

    Element by element, so it can be applied to the few pixels that matter.
    """
    a = np.asarray(np.nan_to_num(raw, nan=0.0), np.float32)
    return np.rint(np.where(np.isfinite(a), a, np.float32(0.0)))


def _id_edge_split(ids: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pixels of ``id_edges(nan_to_num(ids), depth=z)`` split by ``background_adjacent(z)``.

    Returns flat indices (on, off the background; possibly repeated).
    ``ids``: an id plane as read; ``z``: canonical depth (background +inf,
    no NaN); both ``(H, W)``
    with more than ``_TINY`` pixels. Only pairs whose raw values differ can
    have different ids (:func:`_clean_ids` is a function of the value), so
    only those are cleaned and decided, with the rule of :func:`id_edges`; a
    pixel is next to the background when it is a surface with a background
    4-neighbour inside the frame, as in :func:`background_adjacent`.
    """
    if ids.dtype != np.float32:
        ids = _clean_ids(ids)
    h, w = ids.shape
    af, zf = ids.reshape(-1), z.reshape(-1)
    parts = []
    for axis, step in ((1, 1), (0, w)):
        ia, ib = _pairs(ids, axis)
        if ia.size == 0:
            continue
        pts = cv2.findNonZero(cv2.compare(ia, ib, cv2.CMP_NE))  # NaN differs from everything
        if pts is None:
            continue
        i0 = _flat(pts, w)  # the first pixel of each pair (same (x, y) in the pair view and the frame)
        i1 = i0 + step
        va, vb = _clean_ids(af[i0]), _clean_ids(af[i1])
        diff = va != vb
        i0, i1, va, vb = i0[diff], i1[diff], va[diff], vb[diff]
        za, zb = zf[i0], zf[i1]
        same = za == zb
        parts.append(i0[(zb > za) | (same & (va > vb))])
        parts.append(i1[(za > zb) | (same & (vb > va))])
    if not parts:
        empty = np.zeros(0, np.int64)
        return empty, empty
    idx = np.concatenate(parts)  # a pixel marked from two pairs appears twice: harmless for the caller
    r, c = idx // w, idx % w
    bg = np.zeros(idx.shape, bool)
    for ok, q in ((r > 0, idx - w), (r < h - 1, idx + w), (c > 0, idx - 1), (c < w - 1, idx + 1)):
        bg |= ok & ~np.isfinite(zf[np.where(ok, q, idx)])
    bg &= np.isfinite(zf[idx])
    return idx[bg], idx[~bg]


def color_edges(rgb: np.ndarray, *, threshold: float = 0.1, operator: str = "neighbour") -> np.ndarray:
    """Colour-buffer edges, for comparison with the G-buffer detectors (seed §3.1).

    The seed explains why they are worse: two overlapping objects of the same
    colour give no edge, and texture detail gives edges that mean nothing.
    ``neighbour`` (and ``planar``): the largest per-channel difference to the right/lower
    neighbour exceeds ``threshold``; the darker pixel of the pair (by
    luminance; ties: the left/upper one) is marked. Filter operators: the
    largest per-channel gradient/Laplacian magnitude, thinned.

    Parameters
    ----------
    rgb : ndarray
        ``(H, W)`` or ``(H, W, C)`` float linear colour (the first 3 channels are used).
    threshold : float
        Difference in linear units (0.1 = a tenth of white), > 0.
    operator : str
        One of :data:`EDGE_OPERATORS`.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 mask; NaN/inf pixels take part in no edge.

    Examples
    --------
    >>> c = np.zeros((1, 4, 3), np.float32); c[:, 2:] = 1.0
    >>> color_edges(c).tolist()
    [[0.0, 1.0, 0.0, 0.0]]
    """
    c = np.asarray(rgb)
    if c.ndim == 2:
        c = c[..., None]
    if c.ndim != 3 or c.shape[2] < 1:
        raise ParamError(f"rgb must be (H, W) or (H, W, C), got shape {np.shape(rgb)}")
    if not threshold > 0:
        raise ParamError(f"threshold must be > 0, got {threshold}")
    _check_operator(operator)
    planes = [np.ascontiguousarray(c[..., k], dtype=np.float32) for k in range(min(3, c.shape[2]))]
    ok = np.logical_and.reduce([np.isfinite(p) for p in planes])
    planes = [np.where(ok, p, 0).astype(np.float32) for p in planes]
    lum = planes[0] if len(planes) < 3 else 0.2126 * planes[0] + 0.7152 * planes[1] + 0.0722 * planes[2]
    thr = np.float32(threshold)
    if operator in _PAIR_OPERATORS or min(lum.shape) < 3:
        edge = np.zeros(lum.shape, bool)
        for axis in (1, 0):
            diff = np.maximum.reduce([np.abs(np.subtract(*_pairs(p, axis)[::-1])) for p in planes])
            oa, ob = _pairs(ok, axis)
            la, lb = _pairs(lum, axis)
            hit = oa & ob & (diff > thr)
            _pair_marks(axis, hit & (la <= lb), hit & (lb < la), edge)
        return edge.astype(np.float32)
    if operator == "laplacian":
        resp = np.maximum.reduce([np.abs(_laplacian(p)) for p in planes])
        gx = sum(np.abs(cv2.Sobel(p, cv2.CV_32F, 1, 0, ksize=1, borderType=cv2.BORDER_REPLICATE)) for p in planes)
        gy = sum(np.abs(cv2.Sobel(p, cv2.CV_32F, 0, 1, ksize=1, borderType=cv2.BORDER_REPLICATE)) for p in planes)
    else:
        g = [_gradient(p, operator) for p in planes]
        resp = np.maximum.reduce([cv2.magnitude(x, y) for x, y in g])
        gx = sum(np.abs(x) for x, _ in g)
        gy = sum(np.abs(y) for _, y in g)
    edge = ok & (resp > thr) & _thin(resp, gx >= gy)
    return edge.astype(np.float32)


def silhouette_edges(normals: np.ndarray, view: np.ndarray | Sequence[float] = (0.0, 0.0, 1.0), *,
                     threshold: float = 0.2, softness: float = 0.0, lower: float = 0.0) -> np.ndarray:
    """V·N silhouettes (seed §4.2, eq 21–22): ``lower <= V·N <= threshold`` marks a silhouette band.

    ``V`` is the unit vector from the surface towards the eye (per pixel for
    perspective views: :func:`npr_comp.camera.view_vectors`), ``N`` the
    normal in the same (camera) space. The band's width in pixels grows where
    the surface curves away slowly, as with the seed's 1D-texture lookup.
    The seed's band is ``0 <= V·N <= threshold``: ``lower`` defaults to its
    0, so back-facing or flipped normals (``V·N < 0``: a normal AOV of the
    wrong sign, or interpolated past the contour) are not silhouette; a
    negative ``lower`` (down to -1) lets slightly back-facing pixels count.

    Parameters
    ----------
    normals : ndarray or sequence of 3 ndarray
        ``(H, W, 3)`` float32 camera-space normals (+z towards the viewer), or 3
        ``(H, W)`` float32 planes.
    view : ndarray or sequence of 3 float
        ``(H, W, 3)`` view vectors, or one vector for an orthographic view.
    threshold : float
        Upper bound of ``V·N`` on the band, in (0, 1].
    softness : float
        0: a binary mask; > 0: coverage falling linearly from 1 at
        ``threshold (1 - softness)`` to 0 at ``threshold`` (anti-aliased band).
    lower : float
        Lower bound of ``V·N`` on the band, in [-1, threshold): pixels below
        it are not silhouette (a hard cut).

    Returns
    -------
    ndarray
        ``(H, W)`` float32 in [0, 1]; invalid normals give 0.

    Examples
    --------
    >>> n = np.zeros((1, 4, 3), np.float32); n[0, :, 2] = (1.0, 0.1, 0.0, -0.6); n[0, :, 0] = (0.0, 0.99, 1.0, 0.8)
    >>> silhouette_edges(n, threshold=0.2).tolist()
    [[0.0, 1.0, 1.0, 0.0]]
    >>> silhouette_edges(n, threshold=0.2, lower=-1).tolist()   # back-facing pixels too
    [[0.0, 1.0, 1.0, 1.0]]
    """
    if not 0 < threshold <= 1:
        raise ParamError(f"threshold must be in (0, 1], got {threshold}")
    if not 0 <= softness <= 1:
        raise ParamError(f"softness must be in [0, 1], got {softness}")
    if not -1 <= lower < threshold:
        raise ParamError(f"lower must be in [-1, threshold = {threshold}), got {lower}")
    u, valid = _unit_normals(normals)
    if valid is None:  # every normal valid
        valid = np.ones(u[0].shape, bool)
    v = np.asarray(view, np.float32)
    if v.shape == (3,):
        vn = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    elif v.shape == valid.shape + (3,):
        vn = u[0] * v[..., 0] + u[1] * v[..., 1] + u[2] * v[..., 2]
    else:
        raise ParamError(f"view must be 3 numbers or (H, W, 3) like the normals, got shape {v.shape}")
    vn = np.nan_to_num(vn, nan=1.0, posinf=1.0, neginf=1.0)
    if lower > -1:
        valid = valid & (vn >= np.float32(lower))
    if softness == 0:
        out = valid & (vn <= np.float32(threshold))
        return out.astype(np.float32)
    lo = threshold * (1.0 - softness)
    cov = np.clip((np.float32(threshold) - vn) / np.float32(threshold - lo), 0.0, 1.0)
    return (cov * valid).astype(np.float32)


def background_adjacent(depth: np.ndarray) -> np.ndarray:
    """Surface pixels with a background 4-neighbour (the outer silhouette of every object).

    Seed §3.1 (Fig. 8): the silhouette that "highlights the object from the
    background", found from the background mask alone; used to split id
    edges into outer outlines and inner lines. Pixels on the image border
    do not count the outside of the frame as background.

    Parameters
    ----------
    depth : ndarray
        ``(H, W)`` depth (world units), any float dtype; background
        policy ``auto`` (0, 1e10, +inf, NaN, negative).

    Returns
    -------
    ndarray
        ``(H, W)`` bool, True on surface pixels next to the background.

    Examples
    --------
    >>> z = np.zeros((1, 4), np.float32); z[0, 1:3] = 2.0
    >>> background_adjacent(z).tolist()
    [[False, True, True, False]]
    """
    return _background_adjacent(canonical_depth(_check_2d("depth", depth)))


def _background_adjacent(z: np.ndarray) -> np.ndarray:
    """:func:`background_adjacent` of a canonical depth plane (background +inf, no NaN): not scanned again."""
    fg = (_cmp(z, math.inf, cv2.CMP_LT) > 0).view(np.uint8)  # finite
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    inner = cv2.erode(fg, cross, borderType=cv2.BORDER_CONSTANT, borderValue=1)
    return (fg > 0) & (inner == 0)


def despeckle(edges: np.ndarray, *, min_pixels: int = 6) -> np.ndarray:
    """Drop edge components (8-connected) of fewer than ``min_pixels`` pixels: specks from noisy AOVs.

    A single-pixel spike in a depth buffer (a renderer's stray sample) makes
    a ring of 4 edge pixels; real silhouettes are long connected chains.

    Not from the seed: a clean-up for noisy AOVs after the edge detection
    of seed §3.1.

    Parameters
    ----------
    edges : ndarray
        ``(H, W)`` mask, any float dtype (>= 0.5 is an edge; NaN is not).
    min_pixels : int
        Smallest component kept, in pixels, >= 0 (0 or 1 keeps everything).

    Returns
    -------
    ndarray
        ``(H, W)`` bool, the edge pixels of the components kept.

    Examples
    --------
    >>> e = np.zeros((5, 9), np.float32); e[2, 0:6] = 1; e[0, 8] = 1
    >>> despeckle(e, min_pixels=3).astype(int)[[0, 2]].tolist()
    [[0, 0, 0, 0, 0, 0, 0, 0, 0], [1, 1, 1, 1, 1, 1, 0, 0, 0]]
    """
    on = _mask(_check_2d("edges", edges))
    if min_pixels < 0:
        raise ParamError(f"min_pixels must be >= 0, got {min_pixels}")
    if min_pixels <= 1 or not on.any():
        return on
    drop = _speckles(on.view(np.uint8), min_pixels)
    if drop is not None:
        on.reshape(-1)[drop] = False
    return on


def _mask(edges: np.ndarray) -> np.ndarray:
    """``edges >= 0.5`` as a new bool array (NaN: False), without a NaN-cleaning pass."""
    if edges.dtype == bool:
        return edges.copy()
    e = np.asarray(edges, np.float32)
    if e.size > _TINY:
        return (cv2.compare(e, 0.5, cv2.CMP_GE) > 0) if e.ndim == 2 else e >= np.float32(0.5)
    with np.errstate(invalid="ignore"):
        return e >= np.float32(0.5)


def _speckles(on8: np.ndarray, min_pixels: int) -> np.ndarray | None:
    """Flat indices of the pixels of 8-connected components smaller than ``min_pixels`` (None: there are none).

    ``on8``: ``(H, W)`` uint8, non-zero on edge pixels. Each component has
    one outer border (OpenCV's border following, 8-connected); a border of
    ``n`` points visits at least ``n / 4`` distinct pixels, so only
    components with a border shorter than ``4 min_pixels`` can be small:
    those are labelled in their own bounding box (which holds the whole
    component and nothing connected to it). Many candidates: one labelling
    of the bounding box of all edge pixels instead.
    """
    h, w = on8.shape
    if on8.size <= _TINY:
        return _speckles_cc(on8, min_pixels)
    contours, hier = cv2.findContours(on8, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    outer = hier[0][:, 3] < 0
    cand = [c for c, o in zip(contours, outer.tolist()) if o and len(c) < 4 * min_pixels]
    if not cand:
        return None
    if len(cand) > 256:
        return _speckles_cc(on8, min_pixels)
    parts = []
    for c in cand:
        x, y, bw, bh = cv2.boundingRect(c)
        x0, y0 = max(0, x - 1), max(0, y - 1)
        patch = np.zeros((bh + 2, bw + 2 + 4), np.uint8)  # room for a one-pixel ring; >= 4 elements wide
        sub = on8[y0:min(h, y + bh + 1), x0:min(w, x + bw + 1)]
        patch[:sub.shape[0], :sub.shape[1]] = sub
        _, lab, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(patch, 8, cv2.CV_32S, cv2.CCL_SPAGHETTI)
        px, py = (int(v) for v in c[0, 0])
        k = lab[py - y0, px - x0]
        if stats[k, cv2.CC_STAT_AREA] < min_pixels:
            rr, cc = np.nonzero(lab == k)
            parts.append((rr + y0).astype(np.int64) * w + (cc + x0))
    return np.concatenate(parts) if parts else None


def _speckles_cc(on8: np.ndarray, min_pixels: int) -> np.ndarray | None:
    """:func:`_speckles` by one labelling of the bounding box of the edge pixels."""
    h, w = on8.shape
    rows, cols = np.nonzero(on8) if on8.size <= _TINY else (None, None)
    if rows is not None:
        if rows.size == 0:
            return None
        x, y = int(cols.min()), int(rows.min())
        bw, bh = int(cols.max()) - x + 1, int(rows.max()) - y + 1
    else:
        x, y, bw, bh = cv2.boundingRect(on8)
    if bw == 0 or bh == 0:
        return None
    roi = np.zeros((bh, bw + 4), np.uint8)  # >= 4 elements wide: OpenCV reads tiny arrays as scalars
    roi[:, :bw] = on8[y:y + bh, x:x + bw]
    n, lab, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(roi, 8, cv2.CV_32S, cv2.CCL_SPAGHETTI)
    small = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] < min_pixels) + 1
    if small.size == 0:
        return None
    lut = np.zeros(n, bool)
    lut[small] = True
    rr, cc = np.nonzero(lut[lab])
    return (rr + y).astype(np.int64) * w + (cc + x)


# ---------------------------------------------------------------------------
# line drawing
# ---------------------------------------------------------------------------
def reduced_widths(depth: np.ndarray, width: float, *, start: float, end: float,
                   minimum: float = 1.0) -> np.ndarray:
    """Per-pixel line widths reduced with distance (as Pencil+ "reduction").

    ``w(z) = width * (1 - (1 - minimum) s)`` with ``s = smoothstep(start, end, z)``:
    full width up to ``start``, ``minimum * width`` from ``end`` on
    (background pixels, +inf, get the minimum).

    Not from the seed: a Pencil+-style depth reduction of line widths
    (seed §3.1 only notes that varying the widths of the stroke quads gives
    other artistic effects).

    Parameters
    ----------
    depth : ndarray
        ``(H, W)`` float depth (world units; background policy ``auto``).
    width : float
        Width in pixels at ``start`` and nearer, >= 0.
    start, end : float
        Depths (world units) where the reduction starts and ends; ``end > start``.
    minimum : float
        Fraction of the width kept at ``end`` and beyond, in [0, 1].

    Returns
    -------
    ndarray
        ``(H, W)`` float32 widths in pixels, in ``[minimum * width, width]``.

    Examples
    --------
    >>> reduced_widths(np.array([[1.0, 5.5, 10.0, 20.0]]), 4.0, start=1.0, end=10.0, minimum=0.25).tolist()
    [[4.0, 2.5, 1.0, 1.0]]
    """
    z = canonical_depth(_check_2d("depth", depth))
    _check_reduction(width, start, end, minimum)
    return _reduce(z, width, start, end, minimum)


def _check_reduction(width: float, start: float, end: float, minimum: float) -> None:
    if not (math.isfinite(start) and math.isfinite(end) and end > start):
        raise ParamError(f"reduction needs finite start < end, got start={start}, end={end}")
    if not 0 <= minimum <= 1:
        raise ParamError(f"minimum must be in [0, 1], got {minimum}")
    if not width >= 0:
        raise ParamError(f"width must be >= 0 pixels, got {width}")


def _reduce(z: np.ndarray, width: float, start: float, end: float, minimum: float) -> np.ndarray:
    """The reduced widths of float32 depths ``z`` (any shape; element by element, so a subset gives the same values)."""
    with np.errstate(invalid="ignore"):
        s = (z - np.float32(start)) / np.float32(end - start)
    s = np.maximum(np.fmin(s, np.float32(1.0)), np.float32(0.0))  # clip to [0, 1], NaN -> 1
    s = s * s * (3 - 2 * s)
    return (np.float32(width) * (1 - np.float32(1 - minimum) * s)).astype(np.float32, copy=False)


class _Widths:
    """Line widths at edge pixels: a constant, an ``(H, W)`` map, or the reduced widths of a depth plane.

    Reduced widths are evaluated at the pixels asked for only (the same
    values as :func:`reduced_widths`, which makes the whole map).
    """

    __slots__ = ("const", "wmap", "z", "args")

    def __init__(self, const: float | None = None, wmap: np.ndarray | None = None, z: np.ndarray | None = None,
                 args: tuple = ()):
        self.const, self.wmap, self.z, self.args = const, wmap, z, args

    @classmethod
    def of(cls, width: float | np.ndarray, shape: tuple[int, int]) -> "_Widths":
        """From ``line_coverage``'s ``width``: a number or a map of ``shape``."""
        if np.ndim(width) == 0:
            w = float(width)
            if not (w >= 0 and math.isfinite(w)):
                raise ParamError(f"width must be >= 0 pixels, got {width}")
            return cls(const=w)
        wm = np.asarray(width, np.float32)
        if wm.shape != tuple(shape):
            raise ParamError(f"width map has shape {wm.shape}, edges {tuple(shape)}")
        return cls(wmap=wm)

    @classmethod
    def reduced(cls, z: np.ndarray, width: float, *, start: float, end: float, minimum: float) -> "_Widths":
        """``reduced_widths(z, width, ...)`` of a canonical float32 depth plane, evaluated lazily."""
        _check_reduction(width, start, end, minimum)
        return cls(z=np.asarray(z, np.float32), args=(float(width), float(start), float(end), float(minimum)))

    def _at(self, idx: np.ndarray) -> np.ndarray:
        if self.z is not None:
            return _reduce(self.z.reshape(-1)[idx], *self.args)
        return self.wmap.reshape(-1)[idx]

    def edge(self, idx: np.ndarray) -> tuple[np.ndarray | None, float]:
        """(widths at the flat pixel indices ``idx`` or None for a constant, the largest width)."""
        if self.const is not None:
            return None, self.const
        we = self._at(idx)
        if self.z is None:
            we = np.nan_to_num(we, nan=0.0, posinf=0.0, neginf=0.0)
            if (we < 0).any():
                raise ParamError(f"widths must be >= 0 pixels, got a minimum of {float(we.min())}")
        return we, float(we.max()) if we.size else 0.0

    def chain(self, idx: np.ndarray) -> np.ndarray:
        """Widths at chain pixels for the ``smooth`` mode (a map's NaN reads 0, its infinities the largest float)."""
        we = self._at(idx)
        return we if self.z is not None else np.nan_to_num(we)


class _Coverage:
    """A sparse coverage: ascending flat indices of the covered pixels and their float32 values (> 0)."""

    __slots__ = ("shape", "idx", "val")

    def __init__(self, shape: tuple[int, int], idx: np.ndarray | None = None, val: np.ndarray | None = None):
        self.shape = tuple(shape)
        self.idx = np.zeros(0, np.int64) if idx is None else idx
        self.val = np.zeros(0, np.float32) if val is None else val

    def dense(self) -> np.ndarray:
        out = np.zeros(self.shape, np.float32)
        if self.idx.size:
            out.reshape(-1)[self.idx] = self.val
        return out

    @classmethod
    def of(cls, cov: np.ndarray) -> "_Coverage":
        """From a dense ``(H, W)`` float32 coverage (its pixels > 0)."""
        if cov.size > _TINY:
            pts = cv2.findNonZero(cv2.compare(cov, 0.0, cv2.CMP_GT))
            if pts is None:
                return cls(cov.shape)
            idx = _flat(pts, cov.shape[1])
        else:
            idx = np.flatnonzero(cov > 0)
        return cls(cov.shape, idx, cov.reshape(-1)[idx])


def _flat(pts: np.ndarray, w: int, x0: int = 0, y0: int = 0) -> np.ndarray:
    """Flat indices of ``cv2.findNonZero`` points (offset by ``x0``, ``y0``), ascending."""
    xy = pts.reshape(-1, 2).astype(np.int64)
    return (xy[:, 1] + y0) * w + (xy[:, 0] + x0)


def _sparse_u8(plane: np.ndarray, w: int, x0: int, y0: int, scale: float, binary_at: int = 0) -> tuple:
    """(flat indices, values) of the non-zero pixels of a uint8 ROI plane at ``(y0, x0)``: ``value * scale``.

    ``binary_at > 0``: pixels >= it, value 1.
    """
    sel = cv2.compare(plane, binary_at, cv2.CMP_GE) if binary_at else plane
    pts = cv2.findNonZero(sel)
    if pts is None:
        return np.zeros(0, np.int64), np.zeros(0, np.float32)
    xy = pts.reshape(-1, 2)
    idx = (xy[:, 1].astype(np.int64) + y0) * w + (xy[:, 0] + x0)
    if binary_at:
        return idx, np.ones(len(idx), np.float32)
    return idx, plane[xy[:, 1], xy[:, 0]].astype(np.float32) * np.float32(scale)


def _roi(xs: np.ndarray, ys: np.ndarray, margin: int, shape: tuple[int, int]) -> tuple[int, int, int, int]:
    """(y0, y1, x0, x1): the bounding box of the points grown by ``margin`` pixels, inside the frame."""
    h, w = shape
    return (max(0, int(ys.min()) - margin), min(h, int(ys.max()) + margin + 1),
            max(0, int(xs.min()) - margin), min(w, int(xs.max()) + margin + 1))


def _cone(start: np.ndarray, iters: int) -> np.ndarray:
    """The chamfer (1, √2) cone of ``_cov_fast``: ``iters`` steps of max-propagation in 8-bit fixed point."""
    f = start
    k13, k31 = np.ones((1, 3), np.uint8), np.ones((3, 1), np.uint8)
    diag = round(math.sqrt(2) * _FAST_SCALE)
    for _ in range(iters):
        a = cv2.subtract(cv2.max(cv2.dilate(f, k13), cv2.dilate(f, k31)), _FAST_SCALE)
        s = cv2.subtract(f, diag)
        o = cv2.max(f, a)
        h, wd = o.shape
        if h > 1 and wd > 1:
            for (r0, c0), (r1, c1) in ((((1, 1), (0, 0))), (((1, 0), (0, 1))), (((0, 1), (1, 0))), (((0, 0), (1, 1)))):
                dst = o[r0:h - 1 + r0, c0:wd - 1 + c0]
                cv2.max(dst, s[r1:h - 1 + r1, c1:wd - 1 + c1], dst=dst)
        f = o
    return f


def _cov_fast(shape: tuple[int, int], xs: np.ndarray, ys: np.ndarray, we: np.ndarray | None, w: float,
              binary: bool) -> _Coverage:
    """Chamfer (1, √2) distance cone in uint8 fixed point: value = (w/2 + 0.5 - d) * 16.

    Computed on the bounding box of the edge pixels grown by the cone's reach
    (plus a margin), which gives the same values as the whole frame.
    """
    iters = max(0, math.ceil(w / 2 + 0.5) - 1) if w > 0 else 0
    y0, y1, x0, x1 = _roi(xs, ys, iters + 3, shape)
    start = np.zeros((y1 - y0, x1 - x0), np.uint8)
    if we is None:
        start[ys - y0, xs - x0] = min(255, round((w / 2 + 0.5) * _FAST_SCALE))
    else:
        start[ys - y0, xs - x0] = np.clip(np.rint((we / 2 + 0.5) * _FAST_SCALE), 0, 255).astype(np.uint8)
    f = _cone(start, iters)
    if binary:
        idx, val = _sparse_u8(f, shape[1], x0, y0, 1.0, binary_at=_FAST_SCALE // 2)
    else:
        f = cv2.min(f, _FAST_SCALE)
        idx, val = _sparse_u8(f, shape[1], x0, y0, 1.0 / _FAST_SCALE)
    return _Coverage(shape, idx, val)


def _cov_exact(shape: tuple[int, int], xs: np.ndarray, ys: np.ndarray, we: np.ndarray | None, w: float,
               binary: bool) -> _Coverage:
    """``clip(w/2 + 0.5 - d, 0, 1)`` on OpenCV's distance transform.

    Computed on the bounding box of the edge pixels grown by the line's
    reach: every pixel outside it is farther than that from every edge pixel
    (coverage 0), every pixel inside has its nearest edge pixel inside.
    """
    y0, y1, x0, x1 = _roi(xs, ys, math.ceil(w / 2 + 0.5) + 2, shape)
    src = np.full((y1 - y0, x1 - x0), 255, np.uint8)
    src[ys - y0, xs - x0] = 0
    if we is None:
        d = cv2.distanceTransform(src, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        cov = np.clip(np.float32(w / 2.0 + 0.5) - d, 0.0, 1.0).astype(np.float32)
    else:
        d, lab = cv2.distanceTransformWithLabels(src, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL)
        half = np.concatenate([[0.0], we / 2.0 + 0.5]).astype(np.float32)  # labels are 1.. in raster order
        cov = np.clip(half[lab] - d, 0.0, 1.0).astype(np.float32)
    if cov.size <= _TINY:  # OpenCV reads arrays of <= 4 elements as scalars (a 1x1 or 2x2 frame's box)
        on = (cov >= np.float32(0.5)) if binary else (cov > np.float32(0.0))
        yy, xx = np.nonzero(on)
        pts = np.stack([xx, yy], -1).astype(np.int32) if yy.size else None
    elif binary:
        pts = cv2.findNonZero(cv2.compare(cov, 0.5, cv2.CMP_GE))
    else:
        pts = cv2.findNonZero(cv2.compare(cov, 0.0, cv2.CMP_GT))
    if pts is None:
        return _Coverage(shape)
    xy = pts.reshape(-1, 2)
    idx = (xy[:, 1].astype(np.int64) + y0) * shape[1] + (xy[:, 0] + x0)
    val = np.ones(len(idx), np.float32) if binary else cov[xy[:, 1], xy[:, 0]]
    return _Coverage(shape, idx, val)


_SMOOTH_SS = 4  # supersampling of the smooth mode
_SMOOTH_SHIFT = 2  # fractional bits of its polyline coordinates
_SMOOTH_TILE = 32  # output pixels per side of the tiles it downsamples


def _cov_smooth(on8: np.ndarray, idx: np.ndarray, widths: _Widths, w: float, sigma: float) -> _Coverage:
    """Traced, smoothed chains drawn as round-capped polylines at 4x4 supersampling, box-filtered down.

    Only the bounding box of the drawing is rasterised, and only the tiles
    the lines reach are downsampled (the 4x4 box filter of each output pixel
    depends on its own 16 samples only, so this is the frame's result). A
    run of segments of one thickness is one polyline: OpenCV caps every
    segment end with the same disc, so the pixels are those of the separate
    segments.
    """
    from .strokes import _trace_u8, smooth_chain

    ss, shift = _SMOOTH_SS, _SMOOTH_SHIFT
    h, wd = on8.shape
    fx = ss * (1 << shift)
    chains = _trace_u8(on8, 1, idx)
    if widths.const is None:
        pix = np.rint(np.concatenate([ch.points for ch in chains])).astype(np.int64)
        thick_all = np.rint(widths.chain(pix[:, 1] * wd + pix[:, 0]) * ss).astype(int)
        ends = np.cumsum([len(ch.points) for ch in chains])
        thicks = np.split(thick_all, ends[:-1])
    else:
        t0 = max(1, round(w * ss))
        thicks = [np.full(len(ch.points), t0) for ch in chains]
    runs: dict[int, list[np.ndarray]] = {}
    dots: list[tuple[int, int, int]] = []
    drawn: list[np.ndarray] = []  # every vertex drawn, (x, y) fixed point
    tmax = 0
    seg_max = 0.0
    for ch, thick in zip(chains, thicks):
        pts = smooth_chain(ch.points, sigma=sigma, closed=ch.closed) if len(ch.points) > 2 else ch.points
        q = np.rint((pts + 0.5) * fx - (1 << shift) * 0.5).astype(np.int32)
        if len(q) == 1:
            r = int(thick[0]) * (1 << shift) // 2
            if r > 0:
                dots.append((int(q[0, 0]), int(q[0, 1]), r))
                drawn.append(q)
                tmax = max(tmax, int(thick[0]))
            continue
        tseg = thick[:-1]
        if ch.closed and len(q) > 2:
            q = np.concatenate([q, q[:1]])
            tseg = np.concatenate([tseg, thick[-1:]])
        bounds = np.concatenate([[0], np.flatnonzero(np.diff(tseg)) + 1, [len(tseg)]]).tolist()
        used = False
        for a, b in zip(bounds[:-1], bounds[1:]):
            t = int(tseg[a])
            if t > 0:
                runs.setdefault(t, []).append(np.ascontiguousarray(q[a:b + 1]))
                tmax = max(tmax, t)
                used = True
        if used:
            drawn.append(q)
            seg_max = max(seg_max, float(np.abs(np.diff(q, axis=0)).max()))
    if not drawn:
        return _Coverage(on8.shape)
    allq = np.concatenate(drawn)
    reach = tmax // 2 + 4  # canvas pixels a line or cap can reach beyond its vertices (plus rounding)
    lo = (allq.min(axis=0) >> shift) - reach
    hi = (allq.max(axis=0) >> shift) + reach
    x0, y0 = max(0, int(lo[0]) // ss - 1), max(0, int(lo[1]) // ss - 1)
    x1, y1 = min(wd, int(hi[0]) // ss + 2), min(h, int(hi[1]) // ss + 2)
    if x1 <= x0 or y1 <= y0:
        return _Coverage(on8.shape)
    rw, rh = x1 - x0, y1 - y0
    off = np.array([x0 * fx, y0 * fx], np.int32)
    tile = _SMOOTH_TILE
    # output pixels a drawn pixel can lie from the nearest vertex: half a segment, half a line, rounding
    margin = seg_max / (2 * fx) + (tmax / 2 + 2) / ss + 1
    nty, ntx = -(-rh // tile), -(-rw // tile)
    if margin <= tile and nty * ntx > 1:
        p = (allq - off).astype(np.float64) / fx  # output pixels within the box
        active = np.zeros((nty, ntx), bool)
        for dy in (-margin, margin):
            ty = np.clip(np.floor((p[:, 1] + dy) / tile), 0, nty - 1).astype(np.int64)
            for dx in (-margin, margin):
                tx = np.clip(np.floor((p[:, 0] + dx) / tile), 0, ntx - 1).astype(np.int64)
                active[ty, tx] = True
    else:
        active = np.ones((nty, ntx), bool)
    blocks = []  # (r0, r1, c0, c1) output pixels: the runs of active tiles of each tile row
    for ty in np.flatnonzero(active.any(axis=1)).tolist():
        row = np.concatenate([[False], active[ty], [False]])
        cuts = np.flatnonzero(row[1:] != row[:-1])  # starts and ends of the runs
        r0, r1 = ty * tile, min(rh, ty * tile + tile)
        blocks += [(r0, r1, a * tile, min(rw, b * tile)) for a, b in zip(cuts[0::2].tolist(), cuts[1::2].tolist())]
    # Every drawn pixel lies in a block: only those are cleared, drawn and read (the rest stays unset).
    canvas = np.empty((rh * ss, rw * ss), np.uint8)
    for r0, r1, c0, c1 in blocks:
        canvas[r0 * ss:r1 * ss, c0 * ss:c1 * ss] = 0
    for t, polys in runs.items():
        cv2.polylines(canvas, [(poly - off).reshape(-1, 1, 2) for poly in polys], False, 255, t, cv2.LINE_8, shift)
    for cx, cy, r in dots:
        cv2.circle(canvas, (cx - int(off[0]), cy - int(off[1])), r, 255, -1, cv2.LINE_8, shift)
    out = np.zeros((rh, rw), np.uint8)
    for r0, r1, c0, c1 in blocks:
        out[r0:r1, c0:c1] = cv2.resize(canvas[r0 * ss:r1 * ss, c0 * ss:c1 * ss], (c1 - c0, r1 - r0),
                                       interpolation=cv2.INTER_AREA)
    idx, val = _sparse_u8(out, wd, x0, y0, 1.0 / 255.0)
    return _Coverage(on8.shape, idx, val)


def _coverage(on8: np.ndarray, widths: _Widths, aa: str, smoothing: float = 1.0) -> _Coverage:
    """:func:`line_coverage` of a uint8 mask (non-zero: edge pixel; more than ``_TINY`` pixels), sparse."""
    h, w = on8.shape
    pts = cv2.findNonZero(on8)
    if pts is None:
        return _Coverage(on8.shape)
    xy = pts.reshape(-1, 2)
    xs, ys = xy[:, 0], xy[:, 1]
    idx = ys.astype(np.int64) * w + xs
    we, wmax = widths.edge(idx)
    if wmax == 0:
        return _Coverage(on8.shape)
    if aa in ("none", "fast") and wmax / 2 + 0.5 <= _FAST_MAX_RADIUS:
        return _cov_fast(on8.shape, xs, ys, we, wmax, binary=aa == "none")
    if aa == "smooth":
        return _cov_smooth(on8, idx, widths, wmax, smoothing)
    return _cov_exact(on8.shape, xs, ys, we, wmax, binary=aa == "none")


def line_coverage(edges: np.ndarray, *, width: float | np.ndarray = 1.0, aa: str = "fast",
                  smoothing: float = 1.0) -> np.ndarray:
    """Anti-aliased coverage of lines of ``width`` pixels drawn along edge pixels.

    ``none``/``fast``/``exact``: ``coverage = clip(w/2 + 0.5 - d, 0, 1)``
    where ``d`` is the distance from the pixel centre to the nearest edge
    pixel centre and ``w`` that edge pixel's width: a one-pixel linear ramp
    (``none`` thresholds it at 0.5). ``fast`` measures ``d`` with a chamfer
    (1, √2) cone in 8-bit fixed point (1/16 px; widths above 30 px use
    ``exact``), ``exact`` with OpenCV's exact Euclidean distance transform
    (5x5 chamfer when the widths vary). Width 1 keeps the edge pixels.
    ``smooth`` traces the edge pixels into chains, smooths each chain with a
    Gaussian of ``smoothing`` pixels (removing the staircase of rasterised
    edges) and draws round-capped polylines of the width at 4x4
    supersampling.

    Not from the seed: the seed renders the §3.1 edges "with a simple black
    line"; this turns the edge pixels into anti-aliased lines of a width.

    Parameters
    ----------
    edges : ndarray
        ``(H, W)`` mask, any float dtype; values >= 0.5 are edge pixels
        (NaN is not).
    width : float or ndarray
        Line width in pixels (>= 0), or an ``(H, W)`` float32 map of widths
        in pixels read at the edge pixels (see :func:`reduced_widths`).
    aa : str
        One of :data:`AA_MODES`.
    smoothing : float
        Gaussian sigma along the chains, pixels, >= 0 (``smooth`` only).

    Returns
    -------
    ndarray
        ``(H, W)`` float32 coverage in [0, 1].

    Examples
    --------
    >>> e = np.zeros((1, 7), np.float32); e[0, 3] = 1
    >>> line_coverage(e, width=2).round(2).tolist()
    [[0.0, 0.0, 0.5, 1.0, 0.5, 0.0, 0.0]]
    """
    edges = _check_2d("edges", edges)
    if aa not in AA_MODES:
        raise ParamError(f"aa must be one of {', '.join(AA_MODES)}, got {aa!r}")
    if not smoothing >= 0:
        raise ParamError(f"smoothing must be >= 0 pixels, got {smoothing}")
    if edges.size <= _TINY:  # OpenCV reads tiny arrays as scalars: work on a padded copy
        pad = 8
        big = np.pad(np.asarray(edges, np.float32), pad)
        wbig = width if np.ndim(width) == 0 else np.pad(np.asarray(width, np.float32), pad)
        return line_coverage(big, width=wbig, aa=aa, smoothing=smoothing)[pad:-pad, pad:-pad].copy()
    on8 = _mask(edges).view(np.uint8)
    return _coverage(on8, _Widths.of(width, on8.shape), aa, smoothing).dense()


def draw_lines(rgba: np.ndarray, coverage: np.ndarray, *, color=(0.0, 0.0, 0.0, 1.0)) -> np.ndarray:
    """Composite a line colour over an image with per-pixel coverage.

    ``out.rgb = rgb (1 - c a_l) + color.rgb c a_l`` and
    ``out.a = a + c a_l (1 - a)``, with ``c`` the coverage and ``a_l`` the
    line colour's alpha (the *over* operation of a line layer).

    Not from the seed: the compositing step that puts the §3.1 lines (black
    in the seed) over the shaded image.

    Parameters
    ----------
    rgba : ndarray
        ``(H, W, 4)`` float32 linear RGBA image (not modified).
    coverage : ndarray
        ``(H, W)`` float32 coverage in [0, 1] (clipped; e.g. :func:`line_coverage`).
    color : sequence of 4 float
        Line colour, linear RGBA (not premultiplied), each in [0, 1].

    Returns
    -------
    ndarray
        ``(H, W, 4)`` float32, a new array; RGB in [0, 1] for inputs in
        [0, 1].

    Examples
    --------
    >>> draw_lines(np.ones((1, 1, 4), np.float32), np.full((1, 1), 0.5), color=(0, 0, 0, 1)).tolist()
    [[[0.5, 0.5, 0.5, 1.0]]]
    """
    rgba = np.asarray(rgba, np.float32)
    if rgba.ndim != 3 or rgba.shape[2] != 4:
        raise ParamError(f"rgba must be (H, W, 4), got shape {rgba.shape}")
    col = np.asarray(color, np.float32).reshape(-1)
    if col.shape != (4,):
        raise ParamError(f"color must be 4 numbers (RGBA), got {list(col)}")
    cov = np.asarray(coverage, np.float32)
    if cov.shape != rgba.shape[:2]:
        raise ParamError(f"coverage has shape {cov.shape}, image {rgba.shape[:2]}")
    out = rgba.copy()
    rows, cols = np.nonzero(cov > 0)
    if rows.size:
        c = (np.clip(cov[rows, cols], 0.0, 1.0) * col[3])[:, None]
        px = out[rows, cols]
        px -= px * c
        px[:, :3] += col[:3] * c
        px[:, 3:] += c
        out[rows, cols] = px
    return out


def double_contour(edges: np.ndarray, *, white_width: float = 4.0, black_width: float = 1.0,
                   aa: str = "fast") -> tuple[np.ndarray, np.ndarray]:
    """Coverages of Spindler's double contour lines (seed §4.2.1, Sin City, Fig. 44).

    A thick white line of ``white_width`` pixels surrounded on both sides by
    thin black outlines of ``black_width`` pixels: the black line is drawn
    ``white_width + 2 black_width`` wide, the white one over it.

    Parameters
    ----------
    edges : ndarray
        ``(H, W)`` float32 edge mask, >= 0.5 on edges (the silhouettes of
        the foreground objects).
    white_width, black_width : float
        Widths in pixels, >= 0.
    aa : str
        Anti-aliasing mode (see :func:`line_coverage`).

    Returns
    -------
    total, white : ndarray
        ``(H, W)`` float32 coverages of the whole line (black outlines and
        white core) and of the white core.

    Examples
    --------
    >>> e = np.zeros((1, 11), np.float32); e[0, 5] = 1
    >>> total, white = double_contour(e, white_width=3, black_width=1)
    >>> total.tolist()[0][3:8], white.tolist()[0][3:8]
    ([1.0, 1.0, 1.0, 1.0, 1.0], [0.0, 1.0, 1.0, 1.0, 0.0])
    """
    if not (white_width >= 0 and black_width >= 0):
        raise ParamError(f"widths must be >= 0 pixels, got white {white_width}, black {black_width}")
    total = line_coverage(edges, width=white_width + 2 * black_width, aa=aa)
    white = line_coverage(edges, width=white_width, aa=aa)
    return total, white


# ---------------------------------------------------------------------------
# Outline: detection + styling + drawing in one call (the Outline node's op)
# ---------------------------------------------------------------------------
#: Which lines :func:`outline` draws.
OUTLINE_LINES = ("all", "outer", "inner")
#: Where :func:`outline`'s silhouettes against the background come from: ``auto`` (the alpha when it has
#: real coverage, some pixels below 0.999; else the depth/id AOVs), ``alpha``, ``depth``.
OUTLINE_SILHOUETTES = ("auto", "alpha", "depth")


def _coverage8(alpha: np.ndarray | None, source: str) -> np.ndarray | None:
    """0/255 uint8 mask of ``alpha >= COVERED`` (0.5) when the silhouettes follow the alpha (``source``), else None.

    ``auto``: only for an alpha with real coverage (a finite pixel below
    :data:`~npr_comp.ops.alpha.OPAQUE`); an opaque film's alpha (all 1)
    changes nothing. NaN alpha is not covered. The threshold is the reader's
    (:mod:`npr_comp.ops.alpha`), so the silhouette lands where depth and
    object regions end.
    """
    if alpha is None or source == "depth":
        return None
    a = np.asarray(alpha)
    if a.dtype != np.float32:
        a = a.astype(np.float32)
    if source == "auto":
        partial = _cmp(a, OPAQUE, cv2.CMP_LT)
        if not (cv2.hasNonZero(partial) if partial.size > _TINY else partial.any()):
            return None
    return _cmp(a, COVERED, cv2.CMP_GE)


def _alpha_silhouettes(outer: np.ndarray, inner: np.ndarray, vn: np.ndarray | None, cov8: np.ndarray,
                       depth: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Silhouettes on the alpha's visible edge: the 0/255 masks and V·N band of :func:`_detect_lines8`, redone.

    Outer lines become the coverage's own boundary (the covered pixels of
    ``cov8``, ``alpha >= 0.5``, with an uncovered 4-neighbour: the inner side
    of the alpha's 0.5 iso-contour, the anti-aliased visible edge), plus the
    depth steps and id boundaries between surfaces inside it; the depth
    AOV's own silhouettes against its background (which can reach beyond
    the visible edge: motion blur, depth of field, a depth pass rendered
    with a different filter) are dropped. Every other line (creases, inner
    id and colour edges, V·N) is kept only on the coverage dilated by one
    pixel, so lines reaching the boundary still join it.
    """
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    if cov8.size > _TINY:
        inside = cv2.erode(cov8, cross, borderType=cv2.BORDER_CONSTANT, borderValue=255)
        edge = cv2.bitwise_and(cov8, cv2.bitwise_not(inside, dst=inside), dst=inside)
        near = cv2.dilate(cov8, np.ones((3, 3), np.uint8), borderType=cv2.BORDER_CONSTANT, borderValue=0)
        if depth is not None:  # the depth's own silhouettes: outer pixels beside its background (checked sparsely)
            _clear_background_adjacent(outer, depth)
        cv2.bitwise_and(outer, near, dst=outer)
        cv2.bitwise_or(outer, edge, dst=outer)
        cv2.bitwise_and(inner, near, dst=inner)
        cv2.bitwise_and(inner, cv2.bitwise_not(outer, dst=near if vn is None else None), dst=inner)
        if vn is not None:
            vn = cv2.copyTo(vn, near, np.zeros_like(vn))
        return outer, inner, vn
    # tiny planes (OpenCV reads them as scalars): padded, in numpy
    pad = np.pad(cov8, 2)
    inside = cv2.erode(np.pad(cov8, 2, constant_values=255), cross)[2:-2, 2:-2]
    edge = cov8 & ~inside
    near = cv2.dilate(pad, np.ones((3, 3), np.uint8))[2:-2, 2:-2]
    if depth is not None:
        outer = outer & ~(_background_adjacent(depth).view(np.uint8) * np.uint8(255))
    outer = (outer & near) | edge
    inner = inner & near & ~outer
    if vn is not None:
        vn = vn * (near > 0)
    return outer, inner, vn


def _clear_background_adjacent(mask8: np.ndarray, z: np.ndarray) -> None:
    """Clear, in place, the pixels of a sparse 0/255 mask that are surfaces of ``z`` beside its background.

    :func:`background_adjacent` (+inf 4-neighbours inside the frame), decided at the mask's pixels only.
    """
    pts = cv2.findNonZero(mask8)
    if pts is None:
        return
    h, w = z.shape
    pts = pts.reshape(-1, 2)
    xs, ys = pts[:, 0], pts[:, 1]
    bg = np.zeros(xs.shape, bool)
    for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        yy, xx = ys + dy, xs + dx
        ok = (yy >= 0) & (yy < h) & (xx >= 0) & (xx < w)
        bg |= ok & ~np.isfinite(z[np.clip(yy, 0, h - 1), np.clip(xx, 0, w - 1)])
    bg &= np.isfinite(z[ys, xs])
    mask8[ys[bg], xs[bg]] = 0


def _finite_range(z: np.ndarray) -> tuple[float, float] | None:
    """(nearest, farthest) finite depth of a canonical plane (background +inf, no NaN); None: no surface."""
    if z.size > _TINY:
        fg = cv2.compare(z, math.inf, cv2.CMP_LT)
        if cv2.countNonZero(fg) == 0:
            return None
        lo, hi = cv2.minMaxLoc(z, mask=fg)[:2]
        return float(lo), float(hi)
    fin = z[np.isfinite(z)]
    return (float(fin.min()), float(fin.max())) if fin.size else None


class _Lazy:
    """A value computed on first use (the depth range, shared by the detectors and the widths)."""

    __slots__ = ("fn", "done", "value")

    def __init__(self, fn):
        self.fn, self.done, self.value = fn, False, None

    def get(self):
        if not self.done:
            self.value, self.done = self.fn(), True
        return self.value


def _line_widths(z: np.ndarray | None, width: float, minimum: float, start: float, end: float,
                 zrange: "_Lazy | None" = None) -> "float | _Widths":
    """A constant width, or the reduced widths of canonical depth ``z`` (evaluated at the edge pixels only).

    ``end <= start``: the frame's own nearest and farthest surface (``zrange``).
    No depth, ``minimum >= 1`` or ``width <= 0``: the constant width.
    """
    if minimum >= 1.0 or width <= 0 or z is None:
        return width
    if end <= start:
        rng = (zrange or _Lazy(lambda: _finite_range(z))).get()
        if rng is None:
            return width
        start, end = rng
        if end <= start:
            return width
    return _Widths.reduced(z, width, start=start, end=end, minimum=minimum)


def _coverage_of(edges: np.ndarray, width: "float | _Widths", aa: str) -> _Coverage:
    """Sparse line coverage of a uint8 (0/255) or bool mask with a width (constant or reduced), any size."""
    on8 = edges.view(np.uint8) if edges.dtype == bool else edges
    if on8.size <= _TINY:  # OpenCV reads tiny arrays as scalars: line_coverage pads them
        if isinstance(width, _Widths):
            width = _reduce(width.z, *width.args)
        return _Coverage.of(line_coverage(on8 > 0, width=width, aa=aa))
    spec = width if isinstance(width, _Widths) else _Widths.of(width, on8.shape)
    return _coverage(on8, spec, aa)


def _over_planes(planes: np.ndarray, cov: "np.ndarray | _Coverage", color: Sequence[float]) -> np.ndarray:
    """Line colour over ``(4, H, W)`` planes with coverage, in place, touching only covered pixels (as :func:`draw_lines`)."""
    sp = cov if isinstance(cov, _Coverage) else _Coverage.of(np.asarray(cov, np.float32))
    if sp.idx.size:
        c = np.clip(sp.val, 0.0, 1.0) * np.float32(color[3])
        with np.errstate(invalid="ignore", over="ignore"):  # a beauty holding inf stays non-finite
            for k in range(4):
                pv = planes[k].reshape(-1)
                v = pv[sp.idx]
                if k < 3:
                    pv[sp.idx] = v + (np.float32(color[k]) - v) * c
                else:
                    pv[sp.idx] = v + c * (1 - v)
    return planes


def _combine(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return 1.0 - (1.0 - a) * (1.0 - b)


def _combine_sparse(a: _Coverage, b: _Coverage) -> np.ndarray:
    """``1 - (1 - a)(1 - b)`` of two sparse coverages as a dense plane, computed only where either covers."""
    out = np.zeros(a.shape, np.float32)
    flat = out.reshape(-1)
    if a.idx.size:
        flat[a.idx] = _combine(a.val, np.float32(0.0))
    if b.idx.size:
        av = np.zeros(b.idx.shape, np.float32)  # a's coverage at b's pixels
        if a.idx.size:
            pos = np.minimum(np.searchsorted(a.idx, b.idx), a.idx.size - 1)
            hit = a.idx[pos] == b.idx
            av[hit] = a.val[pos[hit]]
        flat[b.idx] = _combine(av, b.val)
    return out


def _image_planes(rgba) -> list[np.ndarray] | None:
    """The 1, 3 or 4 ``(H, W)`` planes of an image given as an array or a sequence of planes (views, no copy)."""
    if rgba is None:
        return None
    if isinstance(rgba, (list, tuple)):
        planes = [np.asarray(p) for p in rgba]
    else:
        a = np.asarray(rgba)
        if a.ndim == 2:
            a = a[..., None]
        if a.ndim != 3:
            raise ParamError(f"rgba must be (H, W), (H, W, C) or a list of planes, got shape {a.shape}")
        planes = [a[..., k] for k in range(a.shape[2])]
    if len(planes) not in (1, 3, 4) or any(p.ndim != 2 or p.shape != planes[0].shape for p in planes):
        raise ParamError(f"rgba must have 1, 3 or 4 channels of one (H, W) shape, got "
                         f"{[tuple(p.shape) for p in planes]}")
    return planes


def _rgb_of(planes: list[np.ndarray]) -> np.ndarray:
    """``(H, W, 3)`` colour of an image's planes (a grey image repeated), for :func:`color_edges`."""
    return np.dstack(planes[:3] if len(planes) >= 3 else planes * 3)


def _rgba_planar(planes: list[np.ndarray] | None, shape: tuple[int, int] | None,
                 background: Sequence[float]) -> np.ndarray:
    """A new ``(4, H, W)`` float32 copy of an image's planes (alpha 1 when it has none), or ``background``."""
    if planes is None:
        assert shape is not None
        out = np.empty((4,) + tuple(shape), np.float32)
        out[:] = np.asarray(background, np.float32)[:, None, None]
        return out
    n = len(planes)
    h, w = planes[0].shape
    out = np.empty((4, h, w), np.float32)
    for i in range(3):
        out[i] = planes[i if n > 1 else 0]
    if n == 4:
        out[3] = planes[3]
    else:
        out[3] = 1.0
    return out


def _color4(value, what: str) -> list[float]:
    c = [float(x) for x in np.asarray(value, np.float64).reshape(-1)]
    if len(c) == 3:
        c.append(1.0)
    if len(c) != 4 or not all(math.isfinite(x) for x in c):
        raise ParamError(f"{what} must be 3 or 4 finite numbers (RGBA), got {value!r}")
    return c


def _detect_lines8(shape: tuple[int, int], *, depth: np.ndarray | None, normals, ids: np.ndarray | None,
                   rgb: np.ndarray | None, vn_normals, view, perspective: bool, operator: str,
                   depth_threshold: float, normal_threshold: float, use_depth: bool, use_normal: bool,
                   use_id: bool, use_vn: bool, vn_threshold: float, vn_lower: float, use_color: bool,
                   color_threshold: float, zrange: _Lazy | None = None,
                   coverage8: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Outer and inner edge masks (0/255 uint8) and the V·N band coverage (None when off) of :func:`outline`.

    ``coverage8``: the alpha coverage (:func:`_coverage8`) the silhouettes
    follow (:func:`_alpha_silhouettes`), or None.

    ``depth``: canonical (background +inf, no NaN); ``normals``: three planes
    in any space (creases); ``ids``: the raw id plane (NaN is 0);
    ``vn_normals``: camera-space planes for V·N. With the ``planar`` or
    ``neighbour`` operator the depth steps are found once for the depth edges and the far
    side that creases are kept off, and id edges are decided only where the
    id changes (sparse), with their background test at those pixels.

    Raises
    ------
    ChannelError
        None of the enabled detectors has its input.
    """
    h, w = shape
    fast = operator in _PAIR_OPERATORS and h * w > _TINY
    planar = operator == "planar"
    outer = np.zeros((h, w), np.uint8)
    inner = np.zeros((h, w), np.uint8)
    vn = None
    used = False
    far = None
    zmax = None
    if zrange is None:
        zrange = _Lazy(lambda: _finite_range(depth))
    if fast and depth is not None:
        rng = zrange.get()
        zmax = rng[1] if rng is not None else None
    if use_depth and depth is not None:
        if fast:
            outer, far = _depth_steps8(depth, depth_threshold, zmax, planar=planar, perspective=perspective)
        else:
            outer[depth_edges(depth, threshold=depth_threshold, operator=operator, background="inf",
                              perspective=perspective) > 0] = 255
        used = True
    if use_normal and normals is not None:
        if fast:
            e8 = _normal_edges8(normals, normal_threshold)[0]
            if depth is not None:
                if far is None:
                    far = _depth_steps8(depth, depth_threshold, zmax, planar=planar, perspective=perspective)[1]
                cv2.bitwise_and(e8, cv2.bitwise_not(far), dst=e8)
            inner = e8
        else:
            e = normal_edges(normals, threshold=normal_threshold, operator=operator)
            if depth is not None:
                e[far_side(depth, threshold=depth_threshold, background="inf",
                           operator="planar" if planar else "neighbour", perspective=perspective)] = 0.0
            inner[e > 0] = 255
        used = True
    if use_id and ids is not None:
        if depth is not None and h * w > _TINY:
            on_bg, off_bg = _id_edge_split(ids, depth)
            outer.reshape(-1)[on_bg] = 255
            inner.reshape(-1)[off_bg] = 255
        else:
            clean = np.nan_to_num(ids, nan=0.0)
            ide = id_edges(clean, depth=depth, background="inf") > 0
            if depth is not None:
                bg = _background_adjacent(depth)
            else:
                zero = np.rint(clean) == 0
                bg = np.zeros((h, w), bool)
                bg[:, :-1] |= zero[:, 1:]
                bg[:, 1:] |= zero[:, :-1]
                bg[:-1] |= zero[1:]
                bg[1:] |= zero[:-1]
            outer[ide & bg] = 255
            inner[ide & ~bg] = 255
        used = True
    vnn = vn_normals if vn_normals is not None else normals
    if use_vn and vnn is not None:
        vn = silhouette_edges(vnn, view, threshold=vn_threshold, softness=0.5, lower=vn_lower)
    if use_color and rgb is not None:
        inner[color_edges(rgb, threshold=color_threshold, operator=operator) > 0] = 255
        used = True
    if coverage8 is not None:
        return _alpha_silhouettes(outer, inner, vn, coverage8, depth)
    if not used:
        from ..errors import ChannelError

        raise ChannelError("line detection needs depth, normals or ids (with its use_* knob on), "
                           "or an image with use_color")
    inner &= ~outer
    return outer, inner, vn


def _outline_layers(shape, rgb, *, depth, normals, ids, vn_normals, view, perspective, lines, min_pixels, width,
                    inner_scale, color, inner_color, aa, reduction_min, reduction_start, reduction_end,
                    **detect) -> tuple[_Coverage, _Coverage, bool, np.ndarray | None]:
    """(outer coverage, inner coverage, same style, V·N band) of :func:`outline`: detection and widths."""
    zrange = _Lazy(lambda: _finite_range(depth)) if depth is not None else None
    outer, inner, vn = _detect_lines8(shape, depth=depth, normals=normals, ids=ids, rgb=rgb, vn_normals=vn_normals,
                                      view=view, perspective=perspective, zrange=zrange, **detect)
    if min_pixels > 1:
        drop = _speckles(cv2.bitwise_or(outer, inner) if outer.size > _TINY else outer | inner, min_pixels)
        if drop is not None:
            outer.reshape(-1)[drop] = 0
            inner.reshape(-1)[drop] = 0
    if lines == "outer":
        inner[:] = 0
    elif lines == "inner":
        outer[:] = 0
        vn = None
    w_out = _line_widths(depth, width, reduction_min, reduction_start, reduction_end, zrange)
    w_in = _line_widths(depth, width * inner_scale, reduction_min, reduction_start, reduction_end, zrange)
    same = inner_scale == 1.0 and inner_color == color
    if same:
        cov_o = _coverage_of(outer | inner, w_out, aa)
        cov_i = _Coverage(cov_o.shape)
    else:
        cov_o = _coverage_of(outer, w_out, aa)
        cov_i = _coverage_of(inner, w_in, aa)
    if vn is not None:
        cov_o = _Coverage.of(np.maximum(cov_o.dense(), vn))
    return cov_o, cov_i, same, vn


def _outline_args(depth, normals, ids, depth_background, far, vn_normals, view, kw: dict) -> dict:
    """Checked and normalised inputs of :func:`outline` / :func:`outline_coverage`."""
    for name, choices in (("lines", OUTLINE_LINES), ("aa", AA_MODES), ("operator", EDGE_OPERATORS),
                          ("silhouette_source", OUTLINE_SILHOUETTES)):
        if kw[name] not in choices:
            raise ParamError(f"{name} must be one of {', '.join(choices)}, got {kw[name]!r}")
    if not (kw["width"] >= 0 and math.isfinite(kw["width"])):
        raise ParamError(f"width must be >= 0 pixels, got {kw['width']}")
    if not (kw["inner_scale"] >= 0 and math.isfinite(kw["inner_scale"])):
        raise ParamError(f"inner_scale must be >= 0, got {kw['inner_scale']}")
    if not (isinstance(kw["min_pixels"], (int, np.integer)) and kw["min_pixels"] >= 0):
        raise ParamError(f"min_pixels must be an integer >= 0, got {kw['min_pixels']!r}")
    if not 0 <= kw["reduction_min"] <= 1:
        raise ParamError(f"reduction_min must be in [0, 1], got {kw['reduction_min']}")
    if not (math.isfinite(kw["reduction_start"]) and math.isfinite(kw["reduction_end"])):
        raise ParamError(f"reduction_start/end must be finite, got {kw['reduction_start']}, {kw['reduction_end']}")
    if not (kw["depth_threshold"] > 0 and math.isfinite(kw["depth_threshold"])):
        raise ParamError(f"depth_threshold must be > 0, got {kw['depth_threshold']}")
    if not 0 < kw["normal_threshold"] < 180:
        raise ParamError(f"normal_threshold must be in (0, 180) degrees, got {kw['normal_threshold']}")
    kw["color"] = _color4(kw["color"], "color")
    kw["inner_color"] = kw["color"] if kw["inner_color"] is None else _color4(kw["inner_color"], "inner_color")
    shape = None
    z = None
    if depth is not None:
        z = _canonical(_check_2d("depth", depth), depth_background, far)
        if z.dtype != np.float32:
            z = z.astype(np.float32)
        shape = z.shape
    planes = None if normals is None else _normal_planes(normals)
    vplanes = None if vn_normals is None else _normal_planes(vn_normals)
    idp = None if ids is None else _check_2d("ids", ids)
    for name, s in (("normals", None if planes is None else planes[0].shape),
                    ("vn_normals", None if vplanes is None else vplanes[0].shape),
                    ("ids", None if idp is None else idp.shape)):
        if s is not None:
            if shape is not None and s != shape:
                raise ParamError(f"{name} has shape {s}, the other inputs {shape}")
            shape = s
    return {"z": z, "planes": planes, "vplanes": vplanes, "ids": idp, "shape": shape,
            "view": view if view is not None else (0.0, 0.0, 1.0)}


def _outline_call(rgb, a: dict, kw: dict, perspective: bool, alpha: np.ndarray | None = None):
    kw = dict(kw)
    source = kw.pop("silhouette_source")
    if alpha is not None:
        alpha = _check_2d("alpha", alpha)
        if a["shape"] is not None and alpha.shape != a["shape"]:
            raise ParamError(f"alpha is {alpha.shape}, the other inputs {a['shape']}")
    cov8 = _coverage8(alpha, source)
    if a["shape"] is None and cov8 is not None:
        a["shape"] = cov8.shape
    if a["shape"] is None:
        from ..errors import ChannelError

        raise ChannelError("line detection needs depth, normals or ids (with its use_* knob on), "
                           "or an image with use_color")
    return _outline_layers(a["shape"], rgb, depth=a["z"], normals=a["planes"], ids=a["ids"],
                           vn_normals=a["vplanes"], view=a["view"], perspective=perspective, coverage8=cov8, **kw)


def outline(rgba, *, depth: np.ndarray | None = None, normals=None, ids: np.ndarray | None = None,
            depth_background: str | float = "auto", far: float | None = None, perspective: bool = True,
            view=None, vn_normals=None, operator: str = "planar", depth_threshold: float = 0.05,
            normal_threshold: float = 40.0, use_depth: bool = True, use_normal: bool = True, use_id: bool = True,
            use_vn: bool = False, vn_threshold: float = 0.15, vn_lower: float = 0.0, use_color: bool = False,
            color_threshold: float = 0.1, lines: str = "all", min_pixels: int = 0, width: float = 2.0,
            inner_scale: float = 1.0, color=(0.0, 0.0, 0.0, 1.0), inner_color=None, aa: str = "fast",
            reduction_min: float = 1.0, reduction_start: float = 0.0, reduction_end: float = 0.0,
            background=(1.0, 1.0, 1.0, 1.0), silhouette_source: str = "auto", alpha: np.ndarray | None = None,
            return_coverage: bool = False):
    """Depth + normal + id (+ V·N, colour) lines drawn over an image (seed §3.1, Fig. 10e): the Outline node.

    *Outer* lines (silhouettes): depth steps (:func:`depth_edges`), id
    boundaries with the background (:func:`id_edges`,
    :func:`background_adjacent`) and the V·N band (:func:`silhouette_edges`,
    eq 21–22). *Inner* lines: creases (:func:`normal_edges`, kept off the far
    side of depth steps), id boundaries between objects, colour edges
    (:func:`color_edges`). Where the image's alpha has real coverage
    (``silhouette_source``), the silhouettes against the background follow
    its visible edge instead: the covered pixels (``alpha > 0.5``) beside
    uncovered ones, the inner side of the 0.5 iso-contour; the other lines
    are kept only on the coverage (dilated by a pixel), so a depth pass
    that reaches beyond the visible edge draws nothing in the empty
    background. Specks under ``min_pixels`` are dropped
    (:func:`despeckle`), the lines get their width (shrinking with depth
    from ``reduction_start`` to ``reduction_end``, :func:`reduced_widths`),
    are anti-aliased (:func:`line_coverage`) and composited over the image,
    inner lines first (:func:`draw_lines`). Whichever of ``depth``,
    ``normals`` and ``ids`` is given is used.

    Parameters
    ----------
    rgba : ndarray, sequence of ndarray or None
        The image: ``(H, W)`` grey, ``(H, W, 3)`` or ``(H, W, 4)`` linear
        float, or its 1, 3 or 4 ``(H, W)`` planes (avoids a copy); alpha 1
        when it has none. None: the lines are drawn on ``background``.
        Not modified.
    depth : ndarray, optional
        ``(H, W)`` depth along the view axis, any float dtype.
    normals : ndarray or sequence of 3 ndarray, optional
        ``(H, W, 3)`` normals or their three planes, in any space for the
        creases; camera space for ``use_vn`` (else give ``vn_normals``).
    ids : ndarray, optional
        ``(H, W)`` object ids (integers as floats; NaN is 0, 0 the background).
    depth_background : str or float
        Background policy of ``depth`` (:func:`~npr_comp.ops.depth.canonical_depth`).
    far : float, optional
        Far distance of the ``"far"`` policy.
    perspective : bool
        Perspective camera (the ``laplacian`` depth operator uses inverse depth).
    view : ndarray or sequence of 3 float, optional
        View vectors for ``use_vn``: ``(H, W, 3)`` (:func:`npr_comp.camera.view_vectors`)
        or one vector; default orthographic ``(0, 0, 1)``.
    vn_normals : ndarray or sequence of 3 ndarray, optional
        Camera-space normals for ``use_vn`` when ``normals`` are in another
        space (world-space normals give the same creases).
    operator, depth_threshold, normal_threshold, color_threshold
        The detectors' operator (one of :data:`EDGE_OPERATORS`), relative
        depth jump (> 0), crease angle in degrees (0, 180) and colour
        difference (> 0).
    use_depth, use_normal, use_id, use_vn, use_color : bool
        Which detectors run (each needs its input; V·N needs normals).
    vn_threshold, vn_lower : float
        The V·N band ``vn_lower <= V·N <= vn_threshold`` (eq 22; the seed's
        lower bound is 0, so back-facing normals are not silhouette).
    lines : str
        ``all``, ``outer`` or ``inner`` (:data:`OUTLINE_LINES`).
    min_pixels : int
        Drop edge components of fewer pixels (8-connected); 0: keep all.
    width : float
        Outer line width in pixels (>= 0); inner lines ``width * inner_scale``.
    inner_scale : float
        Inner line width as a fraction of ``width``, >= 0.
    color, inner_color : sequence of 3 or 4 float
        Line colours, linear RGBA; ``inner_color`` None: ``color``.
    aa : str
        Anti-aliasing, one of :data:`AA_MODES`.
    reduction_min : float
        Fraction of the width kept at ``reduction_end`` and beyond, in
        [0, 1] (1: no reduction; needs ``depth``).
    reduction_start, reduction_end : float
        Depths (world units) where the width starts / stops shrinking;
        ``end <= start``: this frame's nearest and farthest surface (which
        changes from frame to frame when objects move).
    background : sequence of 4 float
        RGBA under the lines when ``rgba`` is None.
    silhouette_source : str
        One of :data:`OUTLINE_SILHOUETTES`: ``auto`` follows the alpha when
        it has real coverage (a pixel below 0.999; an opaque film's alpha of
        1 everywhere changes nothing), ``alpha`` whenever there is one,
        ``depth`` never (the AOVs' silhouettes).
    alpha : ndarray, optional
        ``(H, W)`` coverage for ``silhouette_source``; default the fourth
        plane of ``rgba`` (none for a grey or RGB image).
    return_coverage : bool
        Also return the lines' total coverage.

    Returns
    -------
    ndarray or tuple of ndarray
        ``(H, W, 4)`` float32 RGBA (a view of a channel-planar buffer), and
        with ``return_coverage`` the ``(H, W)`` float32 coverage in [0, 1]
        (``1 - (1 - outer)(1 - inner)``). NaN/inf in the AOVs make no line;
        those in ``rgba`` stay where no line covers them.

    Raises
    ------
    ChannelError
        None of the enabled detectors has its input.
    ParamError
        A knob out of range or inputs of different shapes.

    Examples
    --------
    >>> z = np.full((6, 8), np.inf, np.float32); z[1:5, 2:6] = 2.0
    >>> out = outline(np.ones((6, 8, 3), np.float32), depth=z, width=1, aa="none")
    >>> out.shape, out[..., 0].astype(int)[2].tolist()
    ((6, 8, 4), [1, 1, 0, 1, 1, 0, 1, 1])

    A depth pass wider than the visible edge: the line follows the alpha.

    >>> a = np.zeros((6, 8), np.float32); a[2:4, 3:5] = 1.0
    >>> rgba = np.dstack([np.ones((6, 8, 3), np.float32), a])
    >>> outline(rgba, depth=z, width=1, aa="none")[..., 0].astype(int)[2].tolist()
    [1, 1, 1, 0, 0, 1, 1, 1]
    """
    kw = dict(operator=operator, depth_threshold=depth_threshold, normal_threshold=normal_threshold,
              use_depth=use_depth, use_normal=use_normal, use_id=use_id, use_vn=use_vn, vn_threshold=vn_threshold,
              vn_lower=vn_lower, use_color=use_color, color_threshold=color_threshold, lines=lines,
              min_pixels=min_pixels, width=width, inner_scale=inner_scale, color=color, inner_color=inner_color,
              aa=aa, reduction_min=reduction_min, reduction_start=reduction_start, reduction_end=reduction_end,
              silhouette_source=silhouette_source)
    a = _outline_args(depth, normals, ids, depth_background, far, vn_normals, view, kw)
    bgc = _color4(background, "background")
    img = _image_planes(rgba)
    if img is not None:
        if a["shape"] is not None and img[0].shape != a["shape"]:
            raise ParamError(f"rgba is {img[0].shape}, the AOVs {a['shape']}")
        a["shape"] = img[0].shape
        if alpha is None and len(img) == 4:
            alpha = img[3]
    rgb = _rgb_of(img) if use_color and img is not None else None
    cov_o, cov_i, same, _ = _outline_call(rgb, a, kw, perspective, alpha)
    # the output buffer only now, after the detectors' temporaries are freed (fewer fresh pages)
    planes = _rgba_planar(img, a["shape"], bgc)
    if not same:
        _over_planes(planes, cov_i, kw["inner_color"])
    _over_planes(planes, cov_o, kw["color"])
    out = planes.transpose(1, 2, 0)
    if not return_coverage:
        return out
    return out, (cov_o.dense() if same else _combine_sparse(cov_o, cov_i))


def outline_coverage(*, depth: np.ndarray | None = None, normals=None, ids: np.ndarray | None = None,
                     rgb: np.ndarray | None = None, depth_background: str | float = "auto",
                     far: float | None = None, perspective: bool = True, view=None, vn_normals=None,
                     operator: str = "planar", depth_threshold: float = 0.05, normal_threshold: float = 40.0,
                     use_depth: bool = True, use_normal: bool = True, use_id: bool = True, use_vn: bool = False,
                     vn_threshold: float = 0.15, vn_lower: float = 0.0, use_color: bool = False,
                     color_threshold: float = 0.1, lines: str = "all", min_pixels: int = 0, width: float = 2.0,
                     inner_scale: float = 1.0, color=(0.0, 0.0, 0.0, 1.0), inner_color=None, aa: str = "fast",
                     reduction_min: float = 1.0, reduction_start: float = 0.0,
                     reduction_end: float = 0.0, silhouette_source: str = "auto",
                     alpha: np.ndarray | None = None) -> np.ndarray:
    """The coverage of :func:`outline`'s lines, without drawing them (the Outline node with ``draw`` off).

    Parameters are those of :func:`outline`; ``rgb`` (``(H, W)`` or
    ``(H, W, C)`` linear colour) is only read for ``use_color``; ``alpha``
    (``(H, W)``, for ``silhouette_source``) has no default here. As there,
    outer and inner lines of different styles (``inner_scale`` other than 1,
    or ``inner_color`` other than ``color``) are measured separately and
    combined as ``1 - (1 - outer)(1 - inner)``; lines of one style are
    measured together. The result equals ``outline(...,
    return_coverage=True)[1]`` for the same knobs.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 coverage in [0, 1].

    Examples
    --------
    >>> z = np.full((6, 8), np.inf, np.float32); z[1:5, 2:6] = 2.0
    >>> outline_coverage(depth=z, width=1, aa="none").astype(int)[2].tolist()
    [0, 0, 1, 0, 0, 1, 0, 0]
    """
    kw = dict(operator=operator, depth_threshold=depth_threshold, normal_threshold=normal_threshold,
              use_depth=use_depth, use_normal=use_normal, use_id=use_id, use_vn=use_vn, vn_threshold=vn_threshold,
              vn_lower=vn_lower, use_color=use_color, color_threshold=color_threshold, lines=lines,
              min_pixels=min_pixels, width=width, inner_scale=inner_scale, color=color, inner_color=inner_color,
              aa=aa, reduction_min=reduction_min, reduction_start=reduction_start, reduction_end=reduction_end,
              silhouette_source=silhouette_source)
    a = _outline_args(depth, normals, ids, depth_background, far, vn_normals, view, kw)
    c = None
    if use_color and rgb is not None:
        c = np.asarray(rgb)
        if a["shape"] is None:
            a["shape"] = c.shape[:2]
        elif c.shape[:2] != a["shape"]:
            raise ParamError(f"rgb is {c.shape[:2]}, the AOVs {a['shape']}")
    cov_o, cov_i, same, _ = _outline_call(c, a, kw, perspective, alpha)
    return cov_o.dense() if same else _combine_sparse(cov_o, cov_i)
