"""Kernels shared by the line detectors and the line drawing of :mod:`npr_comp.ops.edges`.

Small OpenCV wrappers that fall back to numpy on tiny arrays (OpenCV reads
arrays of at most 4 elements as scalars: :data:`TINY`), pair views,
gradient / Laplacian / thinning kernels, input checks, the depth-range and
lazy-value helpers, and the thread's scratch buffers (:data:`_SCRATCH`,
:func:`scratch`, :func:`zeroed`). This module owns that scratch state:
every other module of :mod:`npr_comp.ops.lines` uses it through here.

The conventions (edge masks, operators, background policy) are those of
:mod:`npr_comp.ops.edges`, the public face of this package.
"""

from __future__ import annotations

import math
import threading

import cv2
import numpy as np

from ...errors import ParamError
from .._strips import STRIP_PX, STRIPS_ABOVE  # noqa: F401  (the line passes' row strips; re-exported)
from ..depth import canonical_depth, parse_depth_background

__all__ = [
    "EDGE_OPERATORS",
    "Lazy",
    "as_mask",
    "finite_range",
]


#: Operators of :func:`depth_edges`, :func:`normal_edges` and :func:`color_edges`.
EDGE_OPERATORS = ("planar", "neighbour", "sobel", "scharr", "laplacian")
#: The operators that compare 4-neighbours (one pass over pixel pairs; ``planar`` differs from
#: ``neighbour`` on depth only).
PAIR_OPERATORS = ("planar", "neighbour")


# ---------------------------------------------------------------------------
# checks
# ---------------------------------------------------------------------------
def check_2d(name: str, a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    if a.ndim != 2:
        raise ParamError(f"{name} must be (H, W), got shape {a.shape}")
    return a


def canonical(depth: np.ndarray, background: str | float = "auto", far: float | None = None) -> np.ndarray:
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


def check_operator(operator: str) -> str:
    if operator not in EDGE_OPERATORS:
        raise ParamError(f"operator must be one of {', '.join(EDGE_OPERATORS)}, got {operator!r}")
    return operator


def pair_marks(axis: int, mark_a: np.ndarray, mark_b: np.ndarray, out: np.ndarray) -> None:
    """OR pair decisions into ``out``: ``mark_a``/``mark_b`` for the first/second pixel of each pair."""
    if axis == 1:
        out[:, :-1] |= mark_a
        out[:, 1:] |= mark_b
    else:
        out[:-1] |= mark_a
        out[1:] |= mark_b


# ---------------------------------------------------------------------------
# OpenCV kernels (numpy below TINY elements), pairs, gradients, thinning
# ---------------------------------------------------------------------------
TINY = 64  # OpenCV reads arrays of <= 4 elements as scalars: use numpy below this size
# Frames of more than STRIPS_ABOVE pixels run the dense per-pixel passes (depth steps, creases) in row
# strips of about STRIP_PX pixels (npr_comp.ops._strips), whose float temporaries stay in the CPU's
# cache and are a strip's, not the frame's (an 8192² frame: 2 GB less at the peak). The results are
# the same bit for bit.
_CMP = {cv2.CMP_GT: np.greater, cv2.CMP_LT: np.less, cv2.CMP_NE: np.not_equal, cv2.CMP_EQ: np.equal,
        cv2.CMP_GE: np.greater_equal}


def cv_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return cv2.multiply(a, b) if a.size > TINY else a * b


def cv_add(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return cv2.add(a, b) if a.size > TINY else a + b


def cv_sub(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    if a.size > TINY:
        return cv2.subtract(a, b)
    with np.errstate(invalid="ignore"):
        return a - b


def cv_cmp(a: np.ndarray, b, op: int) -> np.ndarray:
    """0/255 uint8 comparison (NaN compares false, except for CMP_NE)."""
    if a.size > TINY:
        return cv2.compare(a, b, op)
    with np.errstate(invalid="ignore"):
        return _CMP[op](a, b).astype(np.uint8) * np.uint8(255)


def cv_and(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return cv2.bitwise_and(a, b) if a.size > TINY else a & b


def cv_or(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return cv2.bitwise_or(a, b) if a.size > TINY else a | b


def mark_u8(axis: int, first: np.ndarray | None, second: np.ndarray | None, out: np.ndarray) -> None:
    """OR uint8 (0/255) pair masks into a uint8 ``out`` (OpenCV: several times faster than numpy here)."""
    if axis == 1:
        a, b = out[:, :-1], out[:, 1:]
    else:
        a, b = out[:-1], out[1:]
    big = a.size > TINY  # OpenCV writes into the (strided) views in place
    for view, m in ((a, first), (b, second)):
        if m is not None:
            if big:
                cv2.bitwise_or(view, m, dst=view)
            else:
                view |= m


def u8_to_mask(e: np.ndarray) -> np.ndarray:
    return (e > 0).astype(np.float32)


def pairs(a: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """(first, second) pixel of every horizontal (axis 1) or vertical (axis 0) pair."""
    return (a[:, :-1], a[:, 1:]) if axis == 1 else (a[:-1], a[1:])


def gradient(plane: np.ndarray, operator: str) -> tuple[np.ndarray, np.ndarray]:
    """x and y derivatives normalised so that a unit step reads 1 at the pixels beside it."""
    if operator == "sobel":
        gx = cv2.Sobel(plane, cv2.CV_32F, 1, 0, ksize=3, scale=0.25, borderType=cv2.BORDER_REPLICATE)
        gy = cv2.Sobel(plane, cv2.CV_32F, 0, 1, ksize=3, scale=0.25, borderType=cv2.BORDER_REPLICATE)
    else:  # scharr
        gx = cv2.Scharr(plane, cv2.CV_32F, 1, 0, scale=1 / 16, borderType=cv2.BORDER_REPLICATE)
        gy = cv2.Scharr(plane, cv2.CV_32F, 0, 1, scale=1 / 16, borderType=cv2.BORDER_REPLICATE)
    return gx, gy


def laplacian(plane: np.ndarray) -> np.ndarray:
    """4-neighbour Laplacian (sum of neighbours minus 4x the pixel), replicated border."""
    return cv2.Laplacian(plane, cv2.CV_32F, ksize=1, borderType=cv2.BORDER_REPLICATE)


def thin(resp: np.ndarray, horizontal: np.ndarray) -> np.ndarray:
    """Non-maximum suppression along x (where ``horizontal``) or y, ties kept on the left/upper pixel.

    A pixel survives when its response is ``>=`` the next pixel's and ``>``
    the previous pixel's along the axis, so a two-pixel-wide ridge of equal
    responses (an ideal step under a 3x3 operator) keeps its first pixel.
    ``horizontal`` is a bool mask; returns a 0/255 uint8 mask.
    """
    p = cv2.copyMakeBorder(resp, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=-1.0)
    c = p[1:-1, 1:-1]
    keep_x = cv_and(cv_cmp(c, p[1:-1, 2:], cv2.CMP_GE), cv_cmp(c, p[1:-1, :-2], cv2.CMP_GT))
    keep_y = cv_and(cv_cmp(c, p[2:, 1:-1], cv2.CMP_GE), cv_cmp(c, p[:-2, 1:-1], cv2.CMP_GT))
    h8 = horizontal.view(np.uint8) * np.uint8(255) if horizontal.dtype == bool else horizontal
    return cv_or(cv_and(keep_x, h8), cv_and(keep_y, ~h8))


F32_MAX = float(np.finfo(np.float32).max)


# ---------------------------------------------------------------------------
# per-thread scratch buffers (the one scratch state of npr_comp.ops.lines)
# ---------------------------------------------------------------------------
_SCRATCH = threading.local()  # per thread: slot name -> uint8 buffer
_SCRATCH_MAX = 32 << 20  # bytes of scratch a thread keeps (the float32 and uint8 temporaries of a 1080p frame)


def scratch(shape: tuple[int, int], dtype, n: int, slot: str = "") -> list:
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


def view_of(buf: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    return buf[:shape[0] * shape[1]].reshape(shape)


def zeroed(shape: tuple[int, int], n: int, slot: str) -> list[np.ndarray]:
    """``n`` zeroed ``(H, W)`` uint8 masks in this thread's scratch ``slot`` (:func:`scratch`).

    For the per-frame masks of the lines pipeline: memory that stays mapped
    between frames is not page-faulted and zeroed by the kernel again, which
    fresh ``np.zeros`` pages are (the first write into them pays for it).
    Valid until the slot is asked for again.
    """
    out = []
    for b in scratch(shape, np.uint8, n, slot):
        v = view_of(b, shape)
        v.fill(0)
        out.append(v)
    return out


# ---------------------------------------------------------------------------
# masks, point indices, depth range, lazy values
# ---------------------------------------------------------------------------
def as_mask(edges: np.ndarray) -> np.ndarray:
    """``edges >= 0.5`` as a new bool array (NaN: False), without a NaN-cleaning pass."""
    if edges.dtype == bool:
        return edges.copy()
    e = np.asarray(edges, np.float32)
    if e.size > TINY:
        return (cv2.compare(e, 0.5, cv2.CMP_GE) > 0) if e.ndim == 2 else e >= np.float32(0.5)
    with np.errstate(invalid="ignore"):
        return e >= np.float32(0.5)


def flat_indices(pts: np.ndarray, w: int, x0: int = 0, y0: int = 0) -> np.ndarray:
    """Flat indices of ``cv2.findNonZero`` points (offset by ``x0``, ``y0``), ascending."""
    xy = pts.reshape(-1, 2).astype(np.int64)
    return (xy[:, 1] + y0) * w + (xy[:, 0] + x0)


def finite_range(z: np.ndarray) -> tuple[float, float] | None:
    """(nearest, farthest) finite depth of a canonical plane (background +inf, no NaN); None: no surface."""
    if z.size > TINY:
        fg = cv2.compare(z, math.inf, cv2.CMP_LT)
        if cv2.countNonZero(fg) == 0:
            return None
        lo, hi = cv2.minMaxLoc(z, mask=fg)[:2]
        return float(lo), float(hi)
    fin = z[np.isfinite(z)]
    return (float(fin.min()), float(fin.max())) if fin.size else None


class Lazy:
    """A value computed on first use (the depth range, shared by the detectors and the widths)."""

    __slots__ = ("fn", "done", "value")

    def __init__(self, fn):
        self.fn, self.done, self.value = fn, False, None

    def get(self):
        if not self.done:
            self.value, self.done = self.fn(), True
        return self.value

