"""Boundary edges other than depth steps: normals, ids, colour and V·N silhouettes (seed §3.1, §4.2).

:func:`normal_edges` (creases, C1 discontinuities, Fig. 10d) with the
normal-plane helpers, :func:`id_edges` (object/material boundaries, Fig. 9)
with the sparse id-edge split of the Outline pipeline, :func:`color_edges`
(the colour-buffer detector, for comparison), :func:`silhouette_edges` (the
V·N band of eq 21–22), and :func:`despeckle`, the speck clean-up of any edge
mask.

The conventions are those of :mod:`npr_comp.ops.edges`, the public face of
this package.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from ...errors import ParamError
from .depth import far_side
from .helpers import (PAIR_OPERATORS, STRIP_PX, STRIPS_ABOVE, TINY, as_mask, canonical, check_2d,
                      check_operator, cv_add, cv_and, cv_cmp, cv_mul, cv_or, flat_indices, gradient,
                      laplacian, mark_u8, pair_marks, pairs, scratch, thin, u8_to_mask, view_of, zeroed)

__all__ = [
    "normal_edges",
    "id_edges",
    "color_edges",
    "silhouette_edges",
    "despeckle",
]


def normal_planes(normals) -> list[np.ndarray]:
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
    """``a0 b0 + a1 b1 + a2 b2`` (in that order); on large planes into two flat float32 buffers (:func:`scratch`)."""
    if a[0].size <= TINY:
        return cv_add(cv_add(cv_mul(a[0], b[0]), cv_mul(a[1], b[1])), cv_mul(a[2], b[2]))
    t, u = view_of(bufs[0], a[0].shape), view_of(bufs[1], a[0].shape)
    cv2.multiply(a[0], b[0], dst=t)
    cv2.multiply(a[1], b[1], dst=u)
    cv2.add(t, u, dst=t)
    cv2.multiply(a[2], b[2], dst=u)
    return cv2.add(t, u, dst=t)


def _length_stats(l2: np.ndarray, v8: np.ndarray) -> tuple[int, float, float, float]:
    """(valid count, min and max squared length over the valid pixels, sum of all) of squared lengths ``l2``."""
    big = l2.size > TINY
    n_valid = cv2.countNonZero(v8) if big else int(np.count_nonzero(v8))
    if n_valid == 0:
        return 0, math.inf, -math.inf, 0.0
    lo, hi = cv2.minMaxLoc(l2, mask=v8)[:2] if big else (float(l2[v8 > 0].min()), float(l2[v8 > 0].max()))
    total = cv2.sumElems(l2)[0] if big else float(l2.sum())
    return n_valid, lo, hi, total


def _normals_mode(n_valid: int, lo: float, hi: float, total: float) -> str:
    """How :func:`_unit_normals8` treats normals with these :func:`_length_stats`.

    ``zero`` (none valid), ``asis`` (unit length already, as renderers' usually
    are, and finite: used as they are), ``mask`` (unit length, some not finite:
    invalid ones zeroed) or ``renorm`` (divided by their length).
    """
    if n_valid == 0:
        return "zero"
    if lo > 0.998 and hi < 1.002:
        return "asis" if math.isfinite(total) else "mask"
    return "renorm"


def _unit_normals8(normals, bufs: list[np.ndarray] | None = None,
                   mode: str | None = None) -> tuple[list[np.ndarray], np.ndarray | None]:
    """Unit normal planes and the valid mask as 0/255 uint8 (None: all valid); see :func:`_unit_normals`.

    ``bufs``: two flat float32 scratch buffers (:func:`scratch`) for the
    squared lengths, free again when this returns. ``mode``: the
    :func:`_normals_mode` to apply (a strip of a frame follows the frame's);
    None decides it from these normals.
    """
    planes = normal_planes(normals)
    if bufs is None and planes[0].size > TINY:
        bufs = scratch(planes[0].shape, np.float32, 2)
    l2 = _dot(planes, planes, bufs)
    v8 = cv_cmp(l2, 1e-12, cv2.CMP_GT)  # NaN: not valid
    if mode is None:
        mode = _normals_mode(*_length_stats(l2, v8))
    if mode == "zero":
        return [np.zeros_like(p) for p in planes], v8
    if mode == "asis":
        all_valid = (cv2.countNonZero(v8) if l2.size > TINY else int(np.count_nonzero(v8))) == l2.size
        return planes, (None if all_valid else v8)
    valid = v8 > 0
    if mode == "mask":
        return [np.where(valid, p, np.float32(0.0)) for p in planes], v8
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


def _normal_edges8(normals, threshold: float,
                   mode: str | None = None) -> tuple[np.ndarray, list[np.ndarray], np.ndarray | None]:
    """The ``neighbour`` creases as 0/255 uint8, with the unit planes and the 0/255 valid mask (None: all valid).

    ``mode``: as for :func:`_unit_normals8`.
    """
    if not 0 < threshold < 180:
        raise ParamError(f"threshold must be in (0, 180) degrees, got {threshold}")
    planes = normal_planes(normals)
    shape = planes[0].shape
    big = planes[0].size > TINY
    bufs = scratch(shape, np.float32, 2, "f") if big else []
    u, v8 = _unit_normals8(planes, bufs or None, mode)  # then the buffers hold the dot products
    cos_t = float(math.cos(math.radians(threshold)))
    e8, = zeroed(shape, 1, "e") if big else (np.zeros(shape, np.uint8),)
    hbuf, = scratch(e8.shape, np.uint8, 1, "b") if big else (None,)
    for axis in (1, 0):
        a = [pairs(c, axis) for c in u]
        if a[0][0].size == 0:
            continue
        d = _dot([p for p, _ in a], [q for _, q in a], bufs)
        if big:
            hit = cv2.compare(d, cos_t, cv2.CMP_LT, dst=view_of(hbuf, d.shape))
            if v8 is not None:
                va, vb = pairs(v8, axis)
                cv2.bitwise_and(hit, va, dst=hit)
                cv2.bitwise_and(hit, vb, dst=hit)
        else:
            hit = cv_cmp(d, cos_t, cv2.CMP_LT)
            if v8 is not None:
                va, vb = pairs(v8, axis)
                hit = cv_and(cv_and(hit, va), vb)
        mark_u8(axis, hit, None, e8)
    return e8, u, v8


def normal_creases8(normals, threshold: float) -> np.ndarray:
    """The ``neighbour`` creases of :func:`normal_edges` as an ``(H, W)`` 0/255 uint8 mask.

    What the Outline needs of the normals (the unit planes are not kept). A
    frame of over :data:`~.helpers.STRIPS_ABOVE` pixels is done in row strips of about
    :data:`~.helpers.STRIP_PX` pixels, each with the next row for the vertical pairs,
    so the float temporaries (unit planes, dot products) are a strip's, not
    the frame's: they stay in the CPU's cache (1080p: 0.042 s instead of
    0.061), and an 8192² frame peaks 1.4 GB lower.
    Whether the normals are renormalised is decided for the whole frame
    first (:func:`_normals_mode`), so the mask is the same bit for bit.
    """
    if not 0 < threshold < 180:
        raise ParamError(f"threshold must be in (0, 180) degrees, got {threshold}")
    planes = normal_planes(normals)
    h, w = planes[0].shape
    if h * w <= STRIPS_ABOVE or h < 2:
        return _normal_edges8(planes, threshold)[0]
    rows = max(1, STRIP_PX // w)
    bufs = scratch((min(h, rows + 1), w), np.float32, 2, "f")
    n_valid, lo, hi, total = 0, math.inf, -math.inf, 0.0
    for r0 in range(0, h, rows):
        sub = [p[r0:r0 + rows] for p in planes]
        l2 = _dot(sub, sub, bufs)
        n, a, b, t = _length_stats(l2, cv_cmp(l2, 1e-12, cv2.CMP_GT))
        n_valid, lo, hi, total = n_valid + n, min(lo, a), max(hi, b), total + t
    mode = _normals_mode(n_valid, lo, hi, total)
    e8 = np.zeros((h, w), np.uint8)
    for r0 in range(0, h - 1, rows):
        r1 = min(h, r0 + rows + 1)  # and the next strip's first row: the vertical pairs across
        part = _normal_edges8([p[r0:r1] for p in planes], threshold, mode)[0]
        cv2.bitwise_or(e8[r0:r1], part, dst=e8[r0:r1])
    return e8


def _normal_edges(normals, threshold: float, operator: str) -> np.ndarray:
    if not 0 < threshold < 180:
        raise ParamError(f"threshold must be in (0, 180) degrees, got {threshold}")
    check_operator(operator)
    e8, u, v8 = _normal_edges8(normals, threshold)
    if operator in PAIR_OPERATORS or min(e8.shape) < 3:
        return u8_to_mask(e8)
    edge = e8 > 0
    valid = np.ones(edge.shape, bool) if v8 is None else v8 > 0
    chord2 = float(2.0 * math.sin(math.radians(threshold) / 2.0)) ** 2

    def sumsq(planes: list[np.ndarray]) -> np.ndarray:
        return cv_add(cv_add(cv_mul(planes[0], planes[0]), cv_mul(planes[1], planes[1])), cv_mul(planes[2], planes[2]))

    if operator == "laplacian":
        resp2 = sumsq([laplacian(c) for c in u])
        ex = sumsq([cv2.Sobel(c, cv2.CV_32F, 1, 0, ksize=1, borderType=cv2.BORDER_REPLICATE) for c in u])
        ey = sumsq([cv2.Sobel(c, cv2.CV_32F, 0, 1, ksize=1, borderType=cv2.BORDER_REPLICATE) for c in u])
    else:
        g = [gradient(c, operator) for c in u]
        ex = sumsq([x for x, _ in g])
        ey = sumsq([y for _, y in g])
        resp2 = cv_add(ex, ey)
    inner = cv2.erode(valid.view(np.uint8), np.ones((3, 3), np.uint8), borderType=cv2.BORDER_REPLICATE)
    inner8 = inner * np.uint8(255)
    filt = cv_and(cv_and(inner8, cv_cmp(resp2, chord2, cv2.CMP_GT)), thin(resp2, cv_cmp(ex, ey, cv2.CMP_GE)))
    e8 = cv_or(filt, cv_and(edge.view(np.uint8) * np.uint8(255), ~inner8))
    return u8_to_mask(e8)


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
    ids = check_2d("ids", ids)
    a = np.asarray(ids, np.float32)
    a = np.rint(np.where(np.isfinite(a), a, np.float32(0.0)))
    z = None
    if depth is not None:
        depth = check_2d("depth", depth)
        if depth.shape != a.shape:
            raise ParamError(f"depth has shape {depth.shape}, ids {a.shape}")
        z = canonical(depth, background)
    e8 = np.zeros(a.shape, np.uint8)
    for axis in (1, 0):
        ia, ib = pairs(a, axis)
        if ia.size == 0:
            continue
        diff = cv_cmp(ia, ib, cv2.CMP_NE)
        a_big = cv_cmp(ia, ib, cv2.CMP_GT)
        b_big = cv_cmp(ib, ia, cv2.CMP_GT)
        if z is None:
            first, second = cv_and(diff, a_big), cv_and(diff, b_big)
        else:
            za, zb = pairs(z, axis)
            same = cv_cmp(za, zb, cv2.CMP_EQ)
            first = cv_and(cv_or(cv_cmp(zb, za, cv2.CMP_GT), cv_and(same, a_big)), diff)
            second = cv_and(cv_or(cv_cmp(za, zb, cv2.CMP_GT), cv_and(same, b_big)), diff)
        mark_u8(axis, first, second, e8)
    return u8_to_mask(e8)


def _clean_ids(raw: np.ndarray) -> np.ndarray:
    """The ids :func:`id_edges` compares, from id values as the nodes read them (``nan_to_num`` first).

    Element by element, so it can be applied to the few pixels that matter.
    """
    a = np.asarray(np.nan_to_num(raw, nan=0.0), np.float32)
    return np.rint(np.where(np.isfinite(a), a, np.float32(0.0)))


def id_edge_split(ids: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pixels of ``id_edges(nan_to_num(ids), depth=z)`` split by ``background_adjacent(z)``.

    Returns flat indices (on, off the background; possibly repeated).
    ``ids``: an id plane as read; ``z``: canonical depth (background +inf,
    no NaN); both ``(H, W)``
    with more than ``TINY`` pixels. Only pairs whose raw values differ can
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
        ia, ib = pairs(ids, axis)
        if ia.size == 0:
            continue
        pts = cv2.findNonZero(cv2.compare(ia, ib, cv2.CMP_NE))  # NaN differs from everything
        if pts is None:
            continue
        i0 = flat_indices(pts, w)  # the first pixel of each pair (same (x, y) in the pair view and the frame)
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
    check_operator(operator)
    planes = [np.ascontiguousarray(c[..., k], dtype=np.float32) for k in range(min(3, c.shape[2]))]
    ok = np.logical_and.reduce([np.isfinite(p) for p in planes])
    planes = [np.where(ok, p, 0).astype(np.float32) for p in planes]
    lum = planes[0] if len(planes) < 3 else 0.2126 * planes[0] + 0.7152 * planes[1] + 0.0722 * planes[2]
    thr = np.float32(threshold)
    if operator in PAIR_OPERATORS or min(lum.shape) < 3:
        edge = np.zeros(lum.shape, bool)
        for axis in (1, 0):
            diff = np.maximum.reduce([np.abs(np.subtract(*pairs(p, axis)[::-1])) for p in planes])
            oa, ob = pairs(ok, axis)
            la, lb = pairs(lum, axis)
            hit = oa & ob & (diff > thr)
            pair_marks(axis, hit & (la <= lb), hit & (lb < la), edge)
        return edge.astype(np.float32)
    if operator == "laplacian":
        resp = np.maximum.reduce([np.abs(laplacian(p)) for p in planes])
        gx = sum(np.abs(cv2.Sobel(p, cv2.CV_32F, 1, 0, ksize=1, borderType=cv2.BORDER_REPLICATE)) for p in planes)
        gy = sum(np.abs(cv2.Sobel(p, cv2.CV_32F, 0, 1, ksize=1, borderType=cv2.BORDER_REPLICATE)) for p in planes)
    else:
        g = [gradient(p, operator) for p in planes]
        resp = np.maximum.reduce([cv2.magnitude(x, y) for x, y in g])
        gx = sum(np.abs(x) for x, _ in g)
        gy = sum(np.abs(y) for _, y in g)
    edge = ok & (resp > thr) & thin(resp, gx >= gy)
    return edge.astype(np.float32)


def silhouette_edges(normals: np.ndarray, view: np.ndarray | Sequence[float] = (0.0, 0.0, 1.0), *,
                     threshold: float = 0.15, softness: float = 0.0, lower: float = 0.0) -> np.ndarray:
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
    on = as_mask(check_2d("edges", edges))
    if min_pixels < 0:
        raise ParamError(f"min_pixels must be >= 0, got {min_pixels}")
    if min_pixels <= 1 or not on.any():
        return on
    drop = speckles(on.view(np.uint8), min_pixels)
    if drop is not None:
        on.reshape(-1)[drop] = False
    return on


def speckles(on8: np.ndarray, min_pixels: int) -> np.ndarray | None:
    """Flat indices of the pixels of 8-connected components smaller than ``min_pixels`` (None: there are none).

    ``on8``: ``(H, W)`` uint8, non-zero on edge pixels. Each component has
    one outer border (OpenCV's border following, 8-connected); a border of
    ``n`` points visits at least ``n / 4`` distinct pixels, so only
    components with a border shorter than ``4 min_pixels`` can be small:
    those are labelled in their own bounding box (which holds the whole
    component and nothing connected to it). Many candidates (more than 256
    or one per 8192 pixels): one labelling of the bounding box of all edge
    pixels instead.
    """
    h, w = on8.shape
    if on8.size <= TINY:
        return _speckles_cc(on8, min_pixels)
    contours, hier = cv2.findContours(on8, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    outer = hier[0][:, 3] < 0
    cand = [c for c, o in zip(contours, outer.tolist()) if o and len(c) < 4 * min_pixels]
    if not cand:
        return None
    if len(cand) > max(256, on8.size >> 13):  # about 25 us a candidate against 3.5 ns a pixel of the labelling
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
    """:func:`speckles` by one labelling of the bounding box of the edge pixels."""
    h, w = on8.shape
    rows, cols = np.nonzero(on8) if on8.size <= TINY else (None, None)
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
    # only the edge pixels' labels are looked up (a few per cent of the box)
    pts = cv2.findNonZero(roi) if roi.size > TINY else None
    if pts is None:
        rr, cc = np.nonzero(roi)
    else:
        xy = pts.reshape(-1, 2)
        cc, rr = xy[:, 0], xy[:, 1]
    hit = lut[lab[rr, cc]]
    return (rr[hit] + y).astype(np.int64) * w + (cc[hit] + x)
