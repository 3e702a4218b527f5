"""Line coverage and drawing: edge pixels to anti-aliased lines over an image.

:func:`line_coverage` with its anti-aliasing modes (:data:`AA_MODES`:
``fast`` chamfer cone, ``exact`` distance transform, ``smooth`` traced and
supersampled polylines), the sparse coverage (:class:`Coverage`) they
produce, :func:`draw_lines` (a line layer *over* an image),
:func:`double_contour` (Spindler's Sin City lines, seed §4.2.1) and the
sparse helpers the Outline pipeline and the line nodes draw with
(:func:`coverage_of`, :func:`over_planes`).

The conventions are those of :mod:`npr_comp.ops.edges`, the public face of
this package.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from ...errors import ParamError
from .helpers import TINY, check_2d, flat_indices, as_mask
from .widths import Widths, reduced

__all__ = [
    "AA_MODES",
    "line_coverage",
    "draw_lines",
    "double_contour",
    "coverage_of",
    "over_planes",
]


#: Anti-aliasing modes of :func:`line_coverage`.
AA_MODES = ("none", "fast", "exact", "smooth")
_FAST_SCALE = 16  # fixed-point steps per pixel of the 'fast' cone
_FAST_MAX_RADIUS = 255 // _FAST_SCALE - 0.5  # (w/2 + 0.5) must fit in uint8


class Coverage:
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
    def of(cls, cov: np.ndarray) -> "Coverage":
        """From a dense ``(H, W)`` float32 coverage (its pixels > 0)."""
        if cov.size > TINY:
            pts = cv2.findNonZero(cv2.compare(cov, 0.0, cv2.CMP_GT))
            if pts is None:
                return cls(cov.shape)
            idx = flat_indices(pts, cov.shape[1])
        else:
            idx = np.flatnonzero(cov > 0)
        return cls(cov.shape, idx, cov.reshape(-1)[idx])


def _sparse_u8(plane: np.ndarray, w: int, x0: int, y0: int, scale: float, binary_at: int = 0) -> tuple:
    """(flat indices, values) of the non-zero pixels of a uint8 ROI plane at ``(y0, x0)``: ``value * scale``.

    ``binary_at > 0``: pixels >= it, value 1.
    """
    if plane.size <= TINY:  # OpenCV reads arrays of <= 4 elements as scalars
        yy, xx = np.nonzero(plane >= binary_at if binary_at else plane)
        xy = np.stack([xx, yy], -1)
    else:
        sel = cv2.compare(plane, binary_at, cv2.CMP_GE) if binary_at else plane
        pts = cv2.findNonZero(sel)
        xy = np.zeros((0, 2), np.int32) if pts is None else pts.reshape(-1, 2)
    if not len(xy):
        return np.zeros(0, np.int64), np.zeros(0, np.float32)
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
              binary: bool) -> Coverage:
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
    return Coverage(shape, idx, val)


def _cov_exact(shape: tuple[int, int], xs: np.ndarray, ys: np.ndarray, we: np.ndarray | None, w: float,
               binary: bool) -> Coverage:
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
    if cov.size <= TINY:  # OpenCV reads arrays of <= 4 elements as scalars (a 1x1 or 2x2 frame's box)
        on = (cov >= np.float32(0.5)) if binary else (cov > np.float32(0.0))
        yy, xx = np.nonzero(on)
        pts = np.stack([xx, yy], -1).astype(np.int32) if yy.size else None
    elif binary:
        pts = cv2.findNonZero(cv2.compare(cov, 0.5, cv2.CMP_GE))
    else:
        pts = cv2.findNonZero(cv2.compare(cov, 0.0, cv2.CMP_GT))
    if pts is None:
        return Coverage(shape)
    xy = pts.reshape(-1, 2)
    idx = (xy[:, 1].astype(np.int64) + y0) * shape[1] + (xy[:, 0] + x0)
    val = np.ones(len(idx), np.float32) if binary else cov[xy[:, 1], xy[:, 0]]
    return Coverage(shape, idx, val)


_SMOOTH_SS = 4  # supersampling of the smooth mode
_SMOOTH_SHIFT = 2  # fractional bits of its polyline coordinates
_SMOOTH_STRIP = 64  # output rows of its block rows (each its own strip canvas in a large drawing)
_SMOOTH_PIECE = 64  # segments per drawn piece of a polyline
_SMOOTH_ONE_CANVAS = 1 << 23  # canvas bytes up to which the drawing is one canvas
_SMOOTH_PAD = 8  # output rows drawn (not read) above and below each strip: OpenCV's clipping moves edges near the clip


def _smooth_polylines(on8: np.ndarray, idx: np.ndarray, widths: Widths, w: float, sigma: float
                      ) -> tuple[list[tuple[int, np.ndarray]], list[tuple[int, int, int]]]:
    """The traced, smoothed chains of :func:`_cov_smooth` as polylines and dots in canvas fixed point.

    Returns ``(runs, dots)``: ``runs`` are ``(thickness, (N, 2) int32 vertices)``
    (canvas pixels, thickness > 0; a run of segments of one thickness), ``dots``
    are ``(x, y, radius)`` of one-point chains, all in canvas fixed point
    (``_SMOOTH_SS`` canvas pixels per output pixel, ``_SMOOTH_SHIFT``
    fractional bits).
    """
    from ..strokes import trace_u8, smooth_chain

    ss, shift = _SMOOTH_SS, _SMOOTH_SHIFT
    wd = on8.shape[1]
    fx = ss * (1 << shift)
    chains = trace_u8(on8, 1, idx)
    if widths.const is None:
        pix = np.rint(np.concatenate([ch.points for ch in chains])).astype(np.int64)
        thick_all = np.rint(widths.chain(pix[:, 1] * wd + pix[:, 0]) * ss).astype(int)
        ends = np.cumsum([len(ch.points) for ch in chains])
        thicks = np.split(thick_all, ends[:-1])
    else:
        t0 = max(1, round(w * ss))
        thicks = [np.full(len(ch.points), t0) for ch in chains]
    runs: list[tuple[int, np.ndarray]] = []
    dots: list[tuple[int, int, int]] = []
    for ch, thick in zip(chains, thicks):
        pts = smooth_chain(ch.points, sigma=sigma, closed=ch.closed) if len(ch.points) > 2 else ch.points
        q = np.rint((pts + 0.5) * fx - (1 << shift) * 0.5).astype(np.int32)
        if len(q) == 1:
            r = int(thick[0]) * (1 << shift) // 2
            if r > 0:
                dots.append((int(q[0, 0]), int(q[0, 1]), r))
            continue
        tseg = thick[:-1]
        if ch.closed and len(q) > 2:
            q = np.concatenate([q, q[:1]])
            tseg = np.concatenate([tseg, thick[-1:]])
        bounds = np.concatenate([[0], np.flatnonzero(np.diff(tseg)) + 1, [len(tseg)]]).tolist()
        for a, b in zip(bounds[:-1], bounds[1:]):
            t = int(tseg[a])
            if t > 0:
                runs.append((t, q[a:b + 1]))
    return runs, dots


def _column_blocks(a: np.ndarray, b: np.ndarray) -> list[tuple[int, int]]:
    """The union of the column intervals ``[a, b)`` as sorted, disjoint ``(start, end)`` blocks."""
    o = np.argsort(a, kind="stable")
    a, b = a[o], np.maximum.accumulate(b[o])
    first = np.concatenate([[True], a[1:] > b[:-1]])
    ends = np.concatenate([b[np.flatnonzero(first)[1:] - 1], b[-1:]])
    return list(zip(a[first].tolist(), ends.tolist()))


def _cov_smooth(on8: np.ndarray, idx: np.ndarray, widths: Widths, w: float, sigma: float) -> Coverage:
    """Traced, smoothed chains drawn as round-capped polylines at 4x4 supersampling, box-filtered down.

    The drawing is cut into pieces of at most ``_SMOOTH_PIECE`` segments
    with their bounding boxes (grown by the line's reach), and the frame
    into rows of ``_SMOOTH_STRIP`` output rows: in each row only the union
    of its pieces' boxes is cleared and downsampled (the 4x4 box filter of
    each output pixel depends on its own 16 samples only), so the work
    follows the lines' area at any width and frame size. A drawing of at
    most ``_SMOOTH_ONE_CANVAS`` canvas bytes is one canvas, every piece
    drawn once; a larger one draws each row's pieces into one reused strip
    canvas with ``_SMOOTH_PAD`` more rows above and below, drawn but not
    read: OpenCV's clipping can move a polygon edge by a subsample near the
    clip line, and the pad keeps that off the rows read (the tests' scenes
    give the whole frame's pixels exactly, an 8192² benchmark frame too; a
    1080p one differs by 1/16 on 2 of its 39,000 line pixels). A polyline
    is the union of its segments, each with a round cap of the line's width
    at both ends, so
    pieces that share their end vertex draw the polyline's pixels.
    """
    ss, shift = _SMOOTH_SS, _SMOOTH_SHIFT
    h, wd = on8.shape
    fx = ss * (1 << shift)
    runs, dots = _smooth_polylines(on8, idx, widths, w, sigma)
    if not runs and not dots:
        return Coverage(on8.shape)
    # pieces: vertices (fixed point), thickness (canvas px), box in output pixels (inclusive)
    polys: list[np.ndarray] = []
    thick: list[int] = []
    for t, q in runs:
        n = len(q) - 1
        step = _SMOOTH_PIECE
        for a in range(0, n, step):
            polys.append(q[a:min(n, a + step) + 1])
            thick.append(t)
    for cx, cy, r in dots:
        polys.append(np.array([[cx, cy]], np.int32))
        thick.append(-r)  # a dot: its radius in fixed point
    allv = np.concatenate(polys)
    first = np.cumsum([0] + [len(p) for p in polys[:-1]])
    lo = np.minimum.reduceat(allv, first, axis=0).astype(np.int64) >> shift  # canvas pixels
    hi = np.maximum.reduceat(allv, first, axis=0).astype(np.int64) >> shift
    tk = np.array(thick, np.int64)
    reach = np.where(tk > 0, tk // 2, (-tk >> shift) + 1) + 4  # canvas pixels beyond the vertices (plus rounding)
    bx0 = np.maximum((lo[:, 0] - reach) // ss - 1, 0)
    by0 = np.maximum((lo[:, 1] - reach) // ss - 1, 0)
    bx1 = np.minimum((hi[:, 0] + reach) // ss + 1, wd - 1)
    by1 = np.minimum((hi[:, 1] + reach) // ss + 1, h - 1)
    keep = (bx0 <= bx1) & (by0 <= by1)
    if not keep.any():
        return Coverage(on8.shape)
    order = np.flatnonzero(keep)
    x_lo, x_hi = int(bx0[order].min()), int(bx1[order].max()) + 1
    S = _SMOOTH_STRIP
    k0, k1 = by0 // S, by1 // S
    count = (k1 - k0 + 1)[order]
    pid = np.repeat(order, count)  # (piece, block row) pairs, rows ascending
    sid = k0[pid] + (np.arange(len(pid)) - np.repeat(np.cumsum(count) - count, count))
    by_row = np.argsort(sid, kind="stable")
    pid, sid = pid[by_row], sid[by_row]
    cuts = np.flatnonzero(np.diff(sid)) + 1
    rows = [(int(sid[s0]), grp, _column_blocks(bx0[grp] - x_lo, bx1[grp] + 1 - x_lo))
            for s0, grp in zip(np.concatenate([[0], cuts]).tolist(), np.split(pid, cuts))]
    cw = (x_hi - x_lo) * ss
    idx_parts, val_parts = [], []

    def draw(view: np.ndarray, grp: np.ndarray, y_off: int) -> None:
        off = np.array([x_lo * fx, y_off * fx], np.int32)
        tg = tk[grp]
        for t in np.unique(tg[tg > 0]).tolist():
            cv2.polylines(view, [(polys[i] - off).reshape(-1, 1, 2) for i in grp[tg == t].tolist()], False, 255,
                          t, cv2.LINE_8, shift)
        for i in grp[tg < 0].tolist():
            cx, cy = polys[i][0]
            cv2.circle(view, (int(cx) - int(off[0]), int(cy) - int(off[1])), int(-tk[i]), 255, -1, cv2.LINE_8, shift)

    def read(view: np.ndarray, top: int, k: int, blocks: list[tuple[int, int]]) -> None:
        r0, r1 = k * S, min(h, k * S + S)
        out = np.zeros((r1 - r0, x_hi - x_lo), np.uint8)
        for c0, c1 in blocks:
            out[:, c0:c1] = cv2.resize(view[top:top + (r1 - r0) * ss, c0 * ss:c1 * ss], (c1 - c0, r1 - r0),
                                       interpolation=cv2.INTER_AREA)
        i_, v_ = _sparse_u8(out, wd, x_lo, r0, 1.0 / 255.0)
        idx_parts.append(i_)
        val_parts.append(v_)

    if h * cw * ss <= _SMOOTH_ONE_CANVAS:  # a small drawing: one canvas, every piece drawn once
        canvas = np.empty((h * ss, cw), np.uint8)
        for k, _, blocks in rows:
            for c0, c1 in blocks:
                canvas[k * S * ss:min(h, k * S + S) * ss, c0 * ss:c1 * ss] = 0
        draw(canvas, order, 0)  # every piece once (order: each piece's index, ascending)
        for k, _, blocks in rows:
            read(canvas, k * S * ss, k, blocks)
    else:  # a large one: a strip canvas per block row, reused
        pad = _SMOOTH_PAD
        canvas = np.empty(((S + 2 * pad) * ss, cw), np.uint8)
        for k, grp, blocks in rows:
            r0, r1 = k * S, min(h, k * S + S)
            top = min(pad, r0)  # rows drawn above the strip, not read
            view = canvas[:(top + r1 - r0 + min(pad, h - r1)) * ss]
            for c0, c1 in blocks:
                view[top * ss:(top + r1 - r0) * ss, c0 * ss:c1 * ss] = 0
            draw(view, grp, r0 - top)
            read(view, top * ss, k, blocks)
    return Coverage(on8.shape, np.concatenate(idx_parts), np.concatenate(val_parts))


def _coverage(on8: np.ndarray, widths: Widths, aa: str, smoothing: float = 1.0) -> Coverage:
    """:func:`line_coverage` of a uint8 mask (non-zero: edge pixel; more than ``TINY`` pixels), sparse."""
    h, w = on8.shape
    pts = cv2.findNonZero(on8)
    if pts is None:
        return Coverage(on8.shape)
    xy = pts.reshape(-1, 2)
    xs, ys = xy[:, 0], xy[:, 1]
    idx = ys.astype(np.int64) * w + xs
    we, wmax = widths.edge(idx)
    if wmax == 0:
        return Coverage(on8.shape)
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
    edges = check_2d("edges", edges)
    if aa not in AA_MODES:
        raise ParamError(f"aa must be one of {', '.join(AA_MODES)}, got {aa!r}")
    if not smoothing >= 0:
        raise ParamError(f"smoothing must be >= 0 pixels, got {smoothing}")
    if edges.size <= TINY:  # OpenCV reads tiny arrays as scalars: work on a padded copy
        pad = 8
        big = np.pad(np.asarray(edges, np.float32), pad)
        wbig = width if np.ndim(width) == 0 else np.pad(np.asarray(width, np.float32), pad)
        return line_coverage(big, width=wbig, aa=aa, smoothing=smoothing)[pad:-pad, pad:-pad].copy()
    on8 = as_mask(edges).view(np.uint8)
    return _coverage(on8, Widths.of(width, on8.shape), aa, smoothing).dense()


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


def coverage_of(edges: np.ndarray, width: "float | Widths", aa: str) -> Coverage:
    """Sparse line coverage of a uint8 (0/255) or bool mask with a width (constant or reduced), any size."""
    on8 = edges.view(np.uint8) if edges.dtype == bool else edges
    if on8.size <= TINY:  # OpenCV reads tiny arrays as scalars: line_coverage pads them
        if isinstance(width, Widths):
            width = reduced(width.z, *width.args)
        return Coverage.of(line_coverage(on8 > 0, width=width, aa=aa))
    spec = width if isinstance(width, Widths) else Widths.of(width, on8.shape)
    return _coverage(on8, spec, aa)


def over_planes(planes: np.ndarray, cov: "np.ndarray | Coverage", color: Sequence[float]) -> np.ndarray:
    """Line colour over ``(4, H, W)`` planes with coverage, in place, touching only covered pixels (as :func:`draw_lines`)."""
    sp = cov if isinstance(cov, Coverage) else Coverage.of(np.asarray(cov, np.float32))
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

