"""Stylized shadows: DeCoro et al. 2007 distance-transform shadows (seed §4.3.3, eq 31, Fig. 63-68).

The shadowing function of a light, ``S_l(x)`` in eq 31, is an operator on the
light's binary visibility matte ``V_l`` (1 lit, 0 occluded): a signed
L_p-averaged distance ``D`` to the shadow boundary, filtered with a Gaussian
and passed through a transfer function (seed §4.3.3, steps 1-4; issue 7 fixes
the normalisation so that results are exact and testable).

Definition (issue 7)
--------------------
* Non-binary mattes are thresholded at 0.5 (``V >= 0.5`` is lit); NaN is
  occluded; unsigned integer mattes span their type's range and are
  thresholded at half of it (``V / max >= 0.5``: uint8 ``V >= 128``, uint16
  ``V >= 32768``); signed integers are compared with 0.5 as numbers
  (``V >= 1``); bool is used as it is.
* Boundary samples ``y``: the midpoints of the pixel edges between
  4-neighbours on opposite sides of the threshold, weight 1 each, so a sample
  sits half a pixel from the two pixel centres it separates. The image
  border is not a boundary.
* ``D_p(x) = sigma(x) (S(x) / c_p)^(-1/(p-1))``, ``S(x) = sum_y |x - y|^-p``,
  ``c_p = sqrt(pi) Gamma((p-1)/2) / Gamma(p/2)``, ``sigma = -1`` on occluded
  pixels and ``+1`` on lit ones. For a straight boundary ``D`` is the
  Euclidean distance (``c_p`` is the integral of ``(1 + t^2)^(-p/2)``; the
  lattice adds a Poisson term ~ exp(-2 pi d), below 1e-4 px beyond 2.5 px at
  p = 8); for curved boundaries it is smooth where the plain distance
  transform has creases. ``p -> inf`` gives the distance to the nearest sample. Without any
  boundary ``D`` is ``+inf`` (lit) / ``-inf`` (occluded).
* ``S = f(G_alpha * clamp(D, +-(diagonal + 1)))`` with
  ``f(D) = b + (1 - b) smoothstep((D - (i - s)) / s)`` (``s > 0``), a hard step
  at ``D = i`` for ``s = 0``.

Methods (the speed/accuracy trade; ``benchmarks/shadows.py`` measures it)
-------------------------------------------------------------------------
``exact``      every sample for every pixel, log-sum-exp, chunked, threads.
``fft``        ``S`` as convolutions of the two sample lattices with
               ``|r|^-p`` (scipy.fft). Where it loses precision: an FFT's
               rounding error is about ``eps ||sources|| ||kernel||`` on every
               output, while far from the boundary ``S`` is smaller than near
               it by ~``(2 d)^p`` -- large p, far from the boundary. Guard:
               the kernel is split into distance bands whose dynamic range
               fits the tolerance, each applied only where a sample can be
               that close (exact EDT; elsewhere the band is exactly 0), the
               innermost bands summed directly; pixels whose a-posteriori
               rounding bound still fails are recomputed exactly; when no
               banding can fit, a ParamError.
``multilevel`` exact near field (``r < 4 gamma``, patch sums) + the smooth far
               field on a pyramid of grids (8-point Lagrange anterpolation /
               interpolation, windows rising over [gamma 2^l, 4 gamma 2^l]),
               masked like ``fft``; p <= 12. ``auto``'s choice for p <= 12.
``local``      only the samples within ``r = d_min tol_term^(-1/p)``
               (every term beyond is below ``tol_term`` times the nearest;
               ``tol_term = tau_S / N`` bounds the whole tail); the method
               for large ``p``.
``edt``        the ``p = inf`` limit: the Euclidean distance to the nearest
               boundary sample (OpenCV's exact EDT on the 2x lattice).
``auto``       picks by ``p``, size and tolerance; always within tolerance.

``tolerance`` is a bound on the relative error of ``D``:
``|D - D_exact| <= tolerance |D|`` (``edt`` ignores it: it is a limit).
"""

from __future__ import annotations

import functools
import math
import os
import threading
from collections import OrderedDict
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import ParamError

__all__ = [
    "lp_distance",
    "stylized_shadow",
    "shadow_transfer",
    "shadow_surface_scale",
    "shadow_segments",
    "shadow_edge_aware_blur",
    "shadowed_direct_light",
    "LP_DISTANCE_METHODS",
]

#: Methods accepted by :func:`lp_distance` and :func:`stylized_shadow`.
LP_DISTANCE_METHODS = ("auto", "exact", "fft", "multilevel", "local", "edt")

_EPS = np.finfo(np.float64).eps
_F32_TINY = float(np.finfo(np.float32).tiny)
#: FFT convolution rounding: ``|error| <= _FFT_C eps ||source||_2 ||kernel||_2`` per output value
#: (measured constant ~0.45 on sparse and dense 0/1 sources, taken with a margin).
_FFT_C = 2.0
#: Elements per pixel x sample block in `exact` / `local` (bounded memory).
_BLOCK = 1 << 17


def _sfft():  # noqa: ANN202
    """``scipy.fft``, imported on first use (SciPy costs every process's start-up ~0.2 s)."""
    import scipy.fft

    return scipy.fft


def _workers() -> int:
    return max(1, min(8, os.cpu_count() or 1))


# --------------------------------------------------------------------------------------------
# Input
# --------------------------------------------------------------------------------------------
@dataclass
class _Matte:
    """A thresholded matte and its boundary samples."""

    lit: np.ndarray  # (H, W) bool
    bh: np.ndarray  # (H, W-1) bool, sample at (r, c + 1/2)
    bv: np.ndarray  # (H-1, W) bool, sample at (r + 1/2, c)

    @property
    def shape(self) -> tuple[int, int]:
        return self.lit.shape  # type: ignore[return-value]

    @functools.cached_property
    def hidx(self) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of the samples between horizontal neighbours (at column + 1/2)."""
        return np.nonzero(self.bh)

    @functools.cached_property
    def vidx(self) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of the samples between vertical neighbours (at row + 1/2)."""
        return np.nonzero(self.bv)

    @functools.cached_property
    def n(self) -> int:
        return int(self.hidx[0].size + self.vidx[0].size)

    def coords(self) -> tuple[np.ndarray, np.ndarray]:
        """Sample positions ``(rows, cols)`` in pixel units, float64."""
        hr, hc = self.hidx
        vr, vc = self.vidx
        sy = np.concatenate([hr.astype(np.float64), vr + 0.5])
        sx = np.concatenate([hc + 0.5, vc.astype(np.float64)])
        return sy, sx


def _lit_mask(visibility: np.ndarray, name: str = "visibility") -> np.ndarray:
    a = np.asarray(visibility)
    if a.ndim != 2:
        raise ParamError(f"{name} must be a 2-D (H, W) matte, got shape {a.shape}")
    if a.shape[0] < 1 or a.shape[1] < 1:
        raise ParamError(f"{name} must have at least one pixel, got shape {a.shape}")
    if a.dtype == bool:
        return a.copy()
    if a.dtype.kind == "u":
        # unsigned integers are full-range mattes (uint8: 0..255): value / max >= 0.5, i.e. at or above
        # half the range, max / 2 = 127.5 for uint8 -> a >= 128 (uint16: a >= 32768)
        return a >= (int(np.iinfo(a.dtype).max) // 2 + 1)
    if a.dtype.kind == "i":
        return a >= 1  # signed integers are 0/1 values, compared with 0.5 as numbers
    if a.dtype.kind == "f":
        with np.errstate(invalid="ignore"):
            return a >= 0.5  # NaN -> False (occluded)
    raise ParamError(f"{name} must be a float, integer or bool matte, got dtype {a.dtype}")


def _matte(visibility: np.ndarray, valid: np.ndarray | None = None) -> _Matte:
    lit = _lit_mask(visibility)
    bh = lit[:, 1:] != lit[:, :-1]
    bv = lit[1:, :] != lit[:-1, :]
    if valid is not None:
        valid = np.asarray(valid, bool)
        if valid.shape != lit.shape:
            raise ParamError(f"valid mask has shape {valid.shape}, expected {lit.shape}")
        bh &= valid[:, 1:] & valid[:, :-1]
        bv &= valid[1:, :] & valid[:-1, :]
    return _Matte(lit, bh, bv)


def _check_p(p: float) -> float:
    if isinstance(p, bool) or not isinstance(p, (int, float, np.floating, np.integer)):
        raise ParamError(f"p must be a number > 1, got {p!r}")
    p = float(p)
    if math.isnan(p) or not p > 1.0:
        raise ParamError(f"p must be > 1 (p <= 1 makes the sum diverge), got {p}")
    return p


def _check_tolerance(tolerance: float) -> float:
    t = float(tolerance)
    if not (1e-12 <= t <= 0.5):
        raise ParamError(f"tolerance must be in [1e-12, 0.5] (relative error of D), got {tolerance}")
    return t


def _log_c(p: float) -> float:
    """``log c_p``, ``c_p = sqrt(pi) Gamma((p-1)/2) / Gamma(p/2)`` (gammaln: no overflow for any p)."""
    from scipy.special import gammaln

    return 0.5 * math.log(math.pi) + float(gammaln((p - 1.0) / 2.0) - gammaln(p / 2.0))


def _tau_s(p: float, tol: float) -> float:
    """Largest relative deficit of S that keeps D within ``tol`` (D grows as S shrinks)."""
    return float(-math.expm1(-(p - 1.0) * math.log1p(tol)))


# --------------------------------------------------------------------------------------------
# Nearest-sample distances
# --------------------------------------------------------------------------------------------
def _nearest_exact(m: _Matte) -> np.ndarray:
    """Exact Euclidean distance from each pixel centre to the nearest boundary sample (float32).

    OpenCV's exact (Felzenszwalb) EDT on the 2x lattice where pixel centres
    are the even-even nodes and samples the odd-even / even-odd ones, halved.
    """
    h, w = m.shape
    if m.n == 0:
        return np.full((h, w), np.inf, np.float32)
    g = np.full((2 * h - 1, 2 * w - 1), 255, np.uint8)
    g[0::2, 1::2][m.bh] = 0
    g[1::2, 0::2][m.bv] = 0
    d = cv2.distanceTransform(g, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    del g
    out = d[0::2, 0::2] * np.float32(0.5)
    del d
    return out


def _nearest_lower_coarse(m: _Matte, k: int = 4) -> tuple[np.ndarray, float]:
    """A cheap lower bound of the nearest-sample distance per pixel (float32), and an upper bound of its max.

    The EDT runs on ``k x k`` blocks: a pixel in block ``c`` is at least
    ``k E_c - k sqrt(2)`` from any pixel touching a sample, and a sample is half a
    pixel from such a pixel.
    """
    h, w = m.shape
    if m.n == 0:
        return np.full((h, w), np.inf, np.float32), math.inf
    hb, wb = -(-h // k), -(-w // k)
    touch = np.zeros((hb * k, wb * k), bool)
    touch[:h, :w - 1] |= m.bh
    touch[:h, 1:w] |= m.bh
    touch[:h - 1, :w] |= m.bv
    touch[1:h, :w] |= m.bv
    blk = touch.reshape(hb, k, wb, k).any(axis=(1, 3))
    e = cv2.distanceTransform(np.where(blk, 0, 255).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    lo = e * np.float32(k) - np.float32(k * math.sqrt(2.0) + 0.5)
    full = np.repeat(np.repeat(lo, k, axis=0), k, axis=1)[:h, :w]
    return np.ascontiguousarray(full), float(e.max()) * k + k * math.sqrt(2.0) + 0.5


# --------------------------------------------------------------------------------------------
# exact: every sample for every pixel, in log space
# --------------------------------------------------------------------------------------------
def _lse_block(py: np.ndarray, px: np.ndarray, sy: np.ndarray, sx: np.ndarray, p: float, q: int) -> np.ndarray:
    """``log sum_y |x - y|^-p`` for a block of pixels, streaming over sample chunks of ``q``."""
    half = 0.5 * p
    mn = np.full(py.shape, np.inf)
    s = np.zeros(py.shape)
    for q0 in range(0, sy.size, q):
        d2 = py[:, None] - sy[None, q0:q0 + q]
        d2 *= d2
        dx = px[:, None] - sx[None, q0:q0 + q]
        dx *= dx
        d2 += dx
        del dx
        np.log(d2, out=d2)  # log |x - y|^2
        cm = d2.min(axis=1)
        nm = np.minimum(mn, cm)
        with np.errstate(invalid="ignore"):
            s *= np.exp(-half * (mn - nm))
        d2 -= nm[:, None]
        d2 *= -half
        np.exp(d2, out=d2)  # (d_min / d)^p in (0, 1]: no overflow, underflow harmless
        s += d2.sum(axis=1)
        mn = nm
    return -half * mn + np.log(s)


def _logS_exact(m: _Matte, p: float, pixels: np.ndarray | None = None) -> np.ndarray:
    """``log S`` by brute force (float64): for all pixels ``(H, W)`` or for flat pixel indices."""
    h, w = m.shape
    sy, sx = m.coords()
    n = sy.size
    total = h * w if pixels is None else int(pixels.size)
    out = np.empty(total, np.float64)
    q = n if n <= _BLOCK // 16 else _BLOCK // 16
    pb = max(16, _BLOCK // q)

    def task(lo: int, hi: int) -> None:
        for a in range(lo, hi, pb):
            b = min(hi, a + pb)
            idx = np.arange(a, b) if pixels is None else pixels[a:b]
            out[a:b] = _lse_block((idx // w).astype(np.float64), (idx % w).astype(np.float64), sy, sx, p, q)

    step = max(pb, -(-total // (8 * _workers())))
    step = -(-step // pb) * pb
    ranges = [(a, min(total, a + step)) for a in range(0, total, step)]
    if len(ranges) <= 1 or _workers() == 1:
        for r in ranges:
            task(*r)
    else:
        with ThreadPoolExecutor(_workers()) as ex:
            list(ex.map(lambda r: task(*r), ranges))
    return out.reshape(h, w) if pixels is None else out


# --------------------------------------------------------------------------------------------
# FFT convolution machinery (`fft`; the kernel-spectrum cache is shared with `multilevel`)
# --------------------------------------------------------------------------------------------
class _SpectrumCache:
    """A small LRU of kernel spectra keyed by (shape, kernel description), bounded in bytes."""

    def __init__(self, max_bytes: int = 384 << 20) -> None:
        self.max_bytes = max_bytes
        self._d: OrderedDict[tuple, tuple[np.ndarray, float]] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    def get(self, key: tuple, make) -> tuple[np.ndarray, float]:
        with self._lock:
            v = self._d.get(key)
            if v is not None:
                self._d.move_to_end(key)
                return v
        v = make()
        with self._lock:
            nb = v[0].nbytes
            if key not in self._d and nb <= self.max_bytes // 2:
                self._d[key] = v
                self._bytes += nb
                while self._bytes > self.max_bytes:
                    _, old = self._d.popitem(last=False)
                    self._bytes -= old[0].nbytes
        return v

    def clear(self) -> None:
        with self._lock:
            self._d.clear()
            self._bytes = 0


_SPECTRA = _SpectrumCache()


def _signed(n: int) -> np.ndarray:
    i = np.arange(n, dtype=np.float64)
    return np.where(i <= n // 2, i, i - n)


def _smooth01(t: np.ndarray) -> np.ndarray:
    """Degree-9 smoothstep (C^4): 0 for t <= 0, 1 for t >= 1.

    Chosen by calibration over C^2..C^4 polynomials, raised cosine, erf and
    the C-infinity exp(-1/t) step: the far field's interpolation error is
    smallest for this one (its derivatives stay small over the transition).
    """
    t = np.clip(t, 0.0, 1.0)
    return t ** 5 * (126.0 + t * (-420.0 + t * (540.0 + t * (-315.0 + t * 70.0))))


#: The multilevel window rises over [R, _SPAN R].
_SPAN = 4.0


def _rise(r: np.ndarray, R: float) -> np.ndarray:
    """Window rising smoothly from 0 at ``r <= R`` to 1 at ``r >= _SPAN R``."""
    return _smooth01((r / R - 1.0) / (_SPAN - 1.0))


def _kernel_spectrum(mh: int, mw: int, kind: str, p: float, lo: float, hi: float) -> tuple[np.ndarray, float]:
    """rfft2 of ``(r / lo)^-p`` on the band ``lo <= r < hi``, and the kernel's 2-norm.

    ``kind`` 'h': offsets (a, b - 1/2) (samples at column + 1/2); 'v': (a - 1/2, b).
    """

    def make() -> np.ndarray:
        a = _signed(mh)
        b = _signed(mw)
        if kind == "h":
            b = b - 0.5
        else:
            a = a - 0.5
        lim = hi + 1.0
        ia = np.nonzero(np.abs(a) <= lim)[0]
        ib = np.nonzero(np.abs(b) <= lim)[0]
        r2 = np.add.outer(a[ia] ** 2, b[ib] ** 2)
        sel = np.nonzero((r2 >= lo * lo) & (r2 < hi * hi))
        rs = r2[sel]
        with np.errstate(under="ignore"):
            kv = np.exp(-0.5 * p * (np.log(rs) - 2.0 * math.log(lo)))
        full = np.zeros((mh, mw))
        full[ia[sel[0]], ib[sel[1]]] = kv
        return _sfft().rfft2(full, workers=_workers()), float(np.sqrt(np.sum(kv * kv)))

    return _SPECTRA.get(("band", mh, mw, kind, p, lo, hi), make)


def _band_size(n: int, hi: float) -> int:
    """FFT length for a band reaching ``hi``: two sizes only (so the sample spectra are shared)."""
    big = 2 * n + 1
    need = n + math.ceil(min(hi, 2 * n)) + 3
    size = need if need <= n + max(64, n // 4) else big
    size = n + max(64, n // 4) if size < big else big
    return _sfft().next_fast_len(int(min(size, big)), real=True)


def _band_edges(p: float, budget: float, r_end: float, n: int, r_start: float = 0.5,
                slack: float = 0.0) -> list[float] | None:
    """Band edges ``[r_start, e1, ..., inf]`` so that each band's FFT rounding fits ``budget``.

    A band ``[lo, hi)`` (kernel normalised to 1 at ``lo``) applied only where
    ``d_min < hi + slack`` (``slack``: the error of the nearest-distance bound
    used for the masks) has rounding about ``C eps sqrt(N) ||K||`` with
    ``||K|| ~ 1.8 hi``, against ``S >= ((hi + slack) / lo)^-p`` there. None when
    even a 5 % band is too wide (``p`` too large for float64).
    """
    edges = [r_start]
    lo = r_start
    base = _FFT_C * _EPS * math.sqrt(max(n, 1)) * 1.8

    def ok(h: float) -> bool:
        lr = p * math.log((h + slack) / lo)
        return lr < 700 and base * (h + slack) * math.exp(lr) <= budget

    for _ in range(400):
        if lo >= r_end:
            break
        hi = lo * 1.05
        if not ok(hi):
            return None
        while hi < r_end and ok(hi * 1.1):
            hi *= 1.1
        if hi >= r_end:
            break
        edges.append(hi)
        lo = hi
    else:
        return None
    edges.append(math.inf)
    return edges


class _LogAcc:
    """Accumulates ``S = sum exp(log_scale) * values`` in log space, per pixel."""

    def __init__(self, shape: tuple[int, int]) -> None:
        self.log = np.full(shape, -np.inf)

    def add(self, values: np.ndarray, log_scale: float, mask: np.ndarray | None = None) -> None:
        if mask is None:
            with np.errstate(divide="ignore"):
                v = np.log(np.maximum(values, 0.0)) + log_scale
            np.logaddexp(self.log, v, out=self.log)
        else:
            with np.errstate(divide="ignore"):
                v = np.log(np.maximum(values[mask], 0.0)) + log_scale
            self.log[mask] = np.logaddexp(self.log[mask], v)


def _fft_bands(m: _Matte, p: float, edges: list[float], acc: _LogAcc, dlo: np.ndarray) -> list[tuple[float, float]]:
    """Add every band's convolution to ``acc`` (where it can contribute); return (log noise, band hi) per band."""
    h, w = m.shape
    specs: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
    noise = []
    nh = math.sqrt(float(np.count_nonzero(m.bh)))
    nv = math.sqrt(float(np.count_nonzero(m.bv)))
    for lo, hi in zip(edges[:-1], edges[1:]):
        mask = dlo < hi
        if not mask.any():
            noise.append((-np.inf, hi))
            continue
        mh, mw = _band_size(h, hi), _band_size(w, hi)
        if (mh, mw) not in specs:
            specs[(mh, mw)] = (
                _sfft().rfft2(m.bh.astype(np.float64), s=(mh, mw), workers=_workers()),
                _sfft().rfft2(m.bv.astype(np.float64), s=(mh, mw), workers=_workers()),
            )
        fh, fv = specs[(mh, mw)]
        kh, knh = _kernel_spectrum(mh, mw, "h", p, lo, hi)
        kv, knv = _kernel_spectrum(mh, mw, "v", p, lo, hi)
        spec = fh * kh
        spec += fv * kv
        out = _sfft().irfft2(spec, s=(mh, mw), workers=_workers(), overwrite_x=True)[:h, :w]
        del spec
        log_scale = -p * math.log(lo)
        err = _FFT_C * _EPS * (nh * knh + nv * knv)
        noise.append((math.log(err) + log_scale if err > 0 else -np.inf, hi))
        if mask.all():
            acc.add(out, log_scale)
        else:
            acc.add(out, log_scale, mask)
    return noise


def _noise_log(noise: list[tuple[float, float]], dlo: np.ndarray) -> np.ndarray:
    """Per pixel, log of the summed rounding bounds of the bands applied there (masks are nested)."""
    his = np.array([hi for _, hi in noise])
    logs = np.array([n for n, _ in noise])
    suffix = np.logaddexp.accumulate(logs[::-1])[::-1]  # suffix[b] = log sum_{k >= b} noise_k
    first = np.searchsorted(his, dlo, side="right")  # first band with dlo < hi
    first = np.minimum(first, len(his) - 1)
    return suffix[first]


def _logS_fft(m: _Matte, p: float, tol: float, *, info: dict | None = None) -> np.ndarray:
    """``log S`` by banded FFT convolution, with an a-posteriori rounding guard."""
    h, w = m.shape
    tau = _tau_s(p, tol)
    dnear = _nearest_exact(m)
    dlo = dnear * np.float32(1 - 1e-6)  # exact up to float32 rounding
    r_end = float(dnear.max()) * (1 + 1e-6)
    edges = _band_edges(p, 0.25 * tau, r_end, m.n)
    if edges is None:
        raise ParamError(
            f"method 'fft' cannot reach tolerance {tol:g} at p={p:g}: the kernel's dynamic range "
            "exceeds float64 FFT precision; use method 'local' or 'auto'"
        )
    acc = _LogAcc((h, w))
    # the innermost bands (small kernels) are cheaper as direct patch sums, which have no rounding issue
    near = 0.5
    if m.n * 17 ** 2 <= 2e7:
        near = max([e for e in edges[:-1] if e <= 8.0] + [0.5])
    nbands = len(edges) - 1
    if near > 0.5:
        acc.add(_scatter(m, p, near), p * math.log(2.0), dlo < near)
        edges = [e for e in edges if e >= near]
    noise = _fft_bands(m, p, edges, acc, dlo)
    noise = [(-np.inf, near)] + noise if near > 0.5 else noise
    nlog = _noise_log(noise, dlo)
    bad = nlog - acc.log > math.log(0.5 * tau)
    nbad = int(np.count_nonzero(bad))
    if nbad:
        idx = np.flatnonzero(bad)
        acc.log.ravel()[idx] = _logS_exact(m, p, idx)
    if info is not None:
        info.update(bands=nbands, fft_bands=len(edges) - 1, scatter_radius=near, guard_recomputed=nbad)
    return acc.log


# --------------------------------------------------------------------------------------------
# local: only the samples that can matter, per 16x16 tile
# --------------------------------------------------------------------------------------------
_TILE = 16


def _local_factor(p: float, tol: float, n: int) -> float:
    """Radius factor ``k = tol_term^(-1/p)`` with ``tol_term = tau_S / N`` (the whole tail within tolerance)."""
    tau = _tau_s(p, tol)
    lk = -math.log(tau / max(n, 1)) / p
    return math.exp(min(lk, 700.0))


def _tiles(dnear: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    h, w = dnear.shape
    t = _TILE
    th, tw = -(-h // t), -(-w // t)
    pad = np.full((th * t, tw * t), -np.inf, np.float32)
    pad[:h, :w] = dnear
    dmax = pad.reshape(th, t, tw, t).max(axis=(1, 3)).astype(np.float64)
    r0 = np.arange(th) * t
    c0 = np.arange(tw) * t
    r1 = np.minimum(r0 + t, h) - 1
    c1 = np.minimum(c0 + t, w) - 1
    cy = (r0 + r1) / 2.0
    cx = (c0 + c1) / 2.0
    hd = np.hypot((r1 - r0)[:, None] / 2.0, (c1 - c0)[None, :] / 2.0)
    cen = np.stack(np.broadcast_arrays(cy[:, None], cx[None, :]), -1).reshape(-1, 2)
    rad = (np.minimum(k * dmax * (1 + 1e-5), 1e12) + hd + 1e-3).ravel()
    npx = ((r1 - r0 + 1)[:, None] * (c1 - c0 + 1)[None, :]).ravel()
    return cen, rad, npx.astype(np.float64)


def _logS_local(m: _Matte, p: float, tol: float, *, dnear: np.ndarray | None = None,
                info: dict | None = None) -> np.ndarray:
    """``log S`` from the samples within ``k d_min`` of each pixel (gathered per tile)."""
    from scipy.spatial import cKDTree

    h, w = m.shape
    sy, sx = m.coords()
    n = sy.size
    k = _local_factor(p, tol, n)
    if dnear is None:
        dnear = _nearest_exact(m)
    tree = cKDTree(np.c_[sy, sx])
    cen, rad, _ = _tiles(dnear, k)
    # tiles whose radius covers every sample take them all (no per-tile index lists: bounded memory)
    corners = np.array([[sy.min(), sx.min()], [sy.min(), sx.max()], [sy.max(), sx.min()], [sy.max(), sx.max()]])
    far = np.max(np.hypot(cen[:, None, 0] - corners[None, :, 0], cen[:, None, 1] - corners[None, :, 1]), axis=1)
    every = rad >= far
    all_idx = np.arange(n)
    out = np.empty((h, w), np.float64)
    tw = -(-w // _TILE)
    t = _TILE

    def task(ti: int, idx: np.ndarray) -> int:
        r0, c0 = (ti // tw) * t, (ti % tw) * t
        r1, c1 = min(r0 + t, h), min(c0 + t, w)
        yy, xx = np.mgrid[r0:r1, c0:c1]
        py, px = yy.ravel().astype(np.float64), xx.ravel().astype(np.float64)
        q = max(1, min(idx.size, _BLOCK // py.size))
        ys, xs = (sy, sx) if idx is all_idx else (sy[idx], sx[idx])
        out[r0:r1, c0:c1] = _lse_block(py, px, ys, xs, p, q).reshape(r1 - r0, c1 - c0)
        return idx.size

    sizes: list[int] = []
    order = np.arange(cen.shape[0])
    with ThreadPoolExecutor(_workers()) as ex:
        for b0 in range(0, order.size, 512):
            batch = order[b0:b0 + 512]
            some = batch[~every[batch]]
            found = tree.query_ball_point(cen[some], rad[some], workers=_workers()) if some.size else []
            lists = dict(zip(some.tolist(), found))
            jobs = [(int(ti), all_idx if every[ti] else np.asarray(lists[int(ti)], np.intp)) for ti in batch]
            sizes += list(ex.map(lambda j: task(*j), jobs))
    if info is not None:
        info.update(radius_factor=k, mean_candidates=float(np.mean(sizes)))
    return out


# --------------------------------------------------------------------------------------------
# multilevel: near field exact, far field on a pyramid of coarse grids
# --------------------------------------------------------------------------------------------
#: 8-point Lagrange weights for the midpoint of nodes -3..4 (and its transpose, anterpolation).
_W8 = np.array([-5.0, 49.0, -245.0, 1225.0, 1225.0, -245.0, 49.0, -5.0]) / 2048.0
_T8 = np.arange(-3, 5)
_MARGIN = 12


def _ml_gamma(p: float, tau: float) -> float | None:
    """Near-field radius unit gamma (pixels) for a far-field interpolation error below ``tau`` (relative S).

    Calibrated (``benchmarks/shadows.py --calibrate``) on a figure, noise, a
    grid of lines and isolated pixels, p in [1.5, 12], gamma in [4, 8]: the
    error falls as gamma^-5 .. gamma^-6 with ``err gamma^5 <= 0.15 (1 + (p/8)^3)``
    (isolated pixels are the worst case); we take four times that, gamma >= 4.
    """
    if p > _ML_PMAX:
        return None
    a = 0.15 * (1.0 + (p / 8.0) ** 3) * _ML_SAFETY
    return float(max(_ML_GMIN, (a / tau) ** (1.0 / 5.0)))


_ML_SAFETY = 4.0
_ML_GMIN = 4.0
_ML_PMAX = 12.0


def _prolong0(c: np.ndarray, n_fine: int) -> np.ndarray:
    """Coarse -> fine (2x) along axis 0: copy at even nodes, 8-point midpoint interpolation at odd.

    Arrays carry ``_MARGIN`` nodes either side; coarse node ``i`` is fine node ``2 i``.
    (cv2.scaleAdd: multithreaded, writes into the strided views.)
    """
    h = _MARGIN // 2
    lf = n_fine + 2 * _MARGIN
    f = np.empty((lf,) + c.shape[1:])
    ne, no = (lf + 1) // 2, lf // 2
    f[0::2] = c[h:h + ne]
    odd = f[1::2]
    np.multiply(c[h + _T8[0]:h + _T8[0] + no], _W8[0], out=odd)
    for wt, t in zip(_W8[1:], _T8[1:]):
        cv2.scaleAdd(c[h + t:h + t + no], float(wt), odd, dst=odd)
    return f


def _restrict0(f: np.ndarray, n_coarse: int) -> np.ndarray:
    """Transpose of :func:`_prolong0` (anterpolation of sources onto the coarser grid), axis 0."""
    h = _MARGIN // 2
    lf = f.shape[0]
    c = np.zeros((n_coarse + 2 * _MARGIN,) + f.shape[1:])
    ne, no = (lf + 1) // 2, lf // 2
    c[h:h + ne] = f[0::2]
    fo = f[1::2]
    for wt, t in zip(_W8, _T8):
        dst = c[h + t:h + t + no]
        cv2.scaleAdd(fo, float(wt), dst, dst=dst)
    return c


def _t(a: np.ndarray) -> np.ndarray:
    return cv2.transpose(a)


def _prolong(c: np.ndarray, n_fine: int, axis: int) -> np.ndarray:
    """2x prolongation along ``axis`` (see :func:`_prolong0`)."""
    if axis == 0:
        return _prolong0(c, n_fine)
    return _t(_prolong0(_t(c), n_fine))


def _restrict(f: np.ndarray, n_coarse: int, axis: int) -> np.ndarray:
    """2x restriction along ``axis`` (see :func:`_restrict0`)."""
    if axis == 0:
        return _restrict0(f, n_coarse)
    return _t(_restrict0(_t(f), n_coarse))


def _level_spectrum(mh: int, mw: int, p: float, gamma: float, top: bool) -> np.ndarray:
    def make() -> np.ndarray:
        a = _signed(mh)
        b = _signed(mw)
        lim = mh if top else 2 * _SPAN * gamma + 1
        ia = np.nonzero(np.abs(a) <= lim)[0]
        ib = np.nonzero(np.abs(b) <= (mw if top else lim))[0]
        r = np.hypot(a[ia, None], b[None, ib])
        win = _rise(r, gamma)
        if not top:
            win = win - _rise(r, 2 * gamma)
        with np.errstate(divide="ignore", over="ignore", under="ignore", invalid="ignore"):
            k = np.where(win > 0, np.exp(-p * np.log(np.maximum(r, 1e-300) / gamma)), 0.0) * win
        full = np.zeros((mh, mw))
        full[np.ix_(ia, ib)] = k
        return _sfft().rfft2(full, workers=_workers()), float(np.sqrt(np.sum(k * k)))

    return _SPECTRA.get(("level", mh, mw, p, gamma, top), make)


def _near_scatter(m: _Matte, p: float, gamma: float) -> np.ndarray:
    """Near field ``sum K(r) (1 - rise(r, gamma))`` at exact positions, in units of ``0.5^-p``."""
    return _scatter(m, p, _SPAN * gamma, lambda r: 1.0 - _rise(r, gamma))


def _scatter(m: _Matte, p: float, radius: float, window=None) -> np.ndarray:
    """``sum_y (|x - y| / 0.5)^-p window(|x - y|)`` over ``|x - y| < radius``: one patch add per sample.

    Direct sums of positive terms: no dynamic-range loss, whatever ``p``.
    """
    h, w = m.shape
    rho = int(math.ceil(radius))
    a = np.arange(-rho, rho + 1, dtype=np.float64)[:, None]
    b = np.arange(-rho + 1, rho + 1, dtype=np.float64)[None, :] - 0.5
    r = np.hypot(a, b)
    with np.errstate(under="ignore", over="ignore"):
        ph = np.exp(-p * np.log(r / 0.5))
    if window is not None:
        ph *= window(r)
    ph[r >= radius] = 0.0
    pv = np.ascontiguousarray(ph.T)
    out = np.zeros((h + 2 * rho, w + 2 * rho))
    n1, n2 = 2 * rho + 1, 2 * rho
    (hr, hc), (vr, vc) = m.hidx, m.vidx
    add = cv2.add  # in place into the view; ~2x faster than ndarray.__iadd__ for these patch sizes
    for rr, cc in zip(hr.tolist(), hc.tolist()):
        v = out[rr:rr + n1, cc + 1:cc + 1 + n2]
        add(v, ph, dst=v)
    for rr, cc in zip(vr.tolist(), vc.tolist()):
        v = out[rr + 1:rr + 1 + n2, cc:cc + n1]
        add(v, pv, dst=v)
    return out[rho:rho + h, rho:rho + w]


def _level_dlo(dlo: np.ndarray, hstep: int, nr: int, nc: int) -> np.ndarray:
    """Lower bound of the nearest-sample distance at the nodes of a level grid (margins included)."""
    mg = _MARGIN
    h, w = dlo.shape
    ir = (np.arange(nr + 2 * mg) - mg) * hstep
    ic = (np.arange(nc + 2 * mg) - mg) * hstep
    cr = np.clip(ir, 0, h - 1)
    cc = np.clip(ic, 0, w - 1)
    off = np.hypot((ir - cr)[:, None].astype(np.float32), (ic - cc)[None, :].astype(np.float32))
    return dlo[np.ix_(cr, cc)] - off


def _anterpolate0(m: _Matte) -> np.ndarray:
    """Level-0 sources: each sample spread onto the 8 nearest pixel nodes of its row (h) or column (v)."""
    h, w = m.shape
    mg = _MARGIN
    lw = w + 2 * mg
    (hr, hc), (vr, vc) = m.hidx, m.vidx
    idx = [((hr + mg) * lw + hc + mg)[:, None] + _T8[None, :],
           ((vr + mg)[:, None] + _T8[None, :]) * lw + (vc + mg)[:, None]]
    wts = [np.broadcast_to(_W8, (hr.size, 8)), np.broadcast_to(_W8, (vr.size, 8))]
    flat = np.bincount(np.concatenate([i.ravel() for i in idx]), weights=np.concatenate([x.ravel() for x in wts]),
                       minlength=(h + 2 * mg) * lw)
    return flat.reshape(h + 2 * mg, lw)


def _logS_multilevel(m: _Matte, p: float, tol: float, *, gamma: float | None = None,
                     info: dict | None = None) -> np.ndarray:
    """``log S`` = exact near field + far field summed on coarse grids (multilevel summation).

    ``K = K (1 - w_0) + sum_l K (w_l - w_(l+1))``, ``w_l(r) = rise(r, gamma 2^l)``:
    the first term (support ``_SPAN gamma``) is summed exactly; term ``l`` is
    smooth on the scale of ``gamma 2^l`` and is convolved on the grid of spacing
    ``2^l`` with sources anterpolated (8-point Lagrange, transposed) and the
    result interpolated back. Each level is zeroed where no sample is within its
    reach (so its FFT rounding, relative to its own maximum, cannot swamp the
    tiny ``S`` far from the boundary); the remaining rounding is bounded a
    posteriori.
    """
    h, w = m.shape
    tau = _tau_s(p, tol)
    if gamma is None:
        gamma = _ml_gamma(p, 0.5 * tau)
        if gamma is None:
            raise _PrecisionError(f"method 'multilevel' supports p <= {_ML_PMAX:g}, got p={p:g}")
    mg = _MARGIN
    dlo, dup_max = _nearest_lower_coarse(m)

    # near field at the samples' exact positions, in units of 0.5^-p
    near = _near_scatter(m, p, gamma)

    # far field, in units of (gamma 2^l)^-p at level l
    sizes = [(h, w)]
    while True:
        nr, nc = sizes[-1]
        hstep = 1 << (len(sizes) - 1)
        if (nr <= 2 * _SPAN * gamma and nc <= 2 * _SPAN * gamma) or gamma * hstep > 4 * (h + w):
            break
        sizes.append((nr // 2 + 1, nc // 2 + 1))
    top = len(sizes) - 1
    srcs = [_anterpolate0(m)]
    for lvl in range(1, top + 1):
        srcs.append(_restrict(_restrict(srcs[-1], sizes[lvl][0], 0), sizes[lvl][1], 1))
    t_acc = None
    noise_terms = []
    down = math.exp(-p * math.log(2.0))
    for lvl in range(top, -1, -1):
        src = srcs[lvl]
        srcs[lvl] = None  # type: ignore[call-overload]
        lr, lc = src.shape
        is_top = lvl == top
        pad = 2 * _SPAN * gamma + 3
        mh = _sfft().next_fast_len(2 * lr if is_top else int(lr + pad), real=True)
        mw = _sfft().next_fast_len(2 * lc if is_top else int(lc + pad), real=True)
        src_norm = float(np.sqrt(np.sum(src * src)))
        spec = _sfft().rfft2(src, s=(mh, mw), workers=_workers())
        del src
        kspec, knorm = _level_spectrum(mh, mw, p, gamma, is_top)
        spec *= kspec
        out = _sfft().irfft2(spec, s=(mh, mw), workers=_workers(), overwrite_x=True)[:lr, :lc]
        del spec
        hs = 1 << lvl
        err = _FFT_C * _EPS * src_norm * knorm
        if not is_top:
            reach = (2 * _SPAN * gamma + 12) * hs
            if lvl == 0:
                out[:mg] = 0.0
                out[-mg:] = 0.0
                out[:, :mg] = 0.0
                out[:, -mg:] = 0.0
                out[mg:mg + h, mg:mg + w][dlo > reach] = 0.0
            else:
                out[_level_dlo(dlo, hs, *sizes[lvl]) > reach] = 0.0
            s_min_log = -p * math.log(reach + 6 * hs + 1)
        else:
            s_min_log = -p * math.log(dup_max + 1)
        if err > 0:
            noise_terms.append(math.log(err) - p * math.log(gamma * hs) - s_min_log)
        if t_acc is None:
            t_acc = out
        else:
            pr = _prolong(_prolong(t_acc, sizes[lvl][0], 0), sizes[lvl][1], 1)
            pr *= down
            pr += out
            t_acc = pr
    far = t_acc[mg:mg + h, mg:mg + w]
    # S / 2^p = near + far (2 gamma)^-p  (p <= _ML_PMAX: no overflow or harmful underflow)
    far *= math.exp(-p * math.log(2.0 * gamma))
    far += near
    np.maximum(far, 0.0, out=far)
    with np.errstate(divide="ignore"):
        logs = np.log(far, out=far)
    logs += p * math.log(2.0)
    rel_noise = float(np.exp(np.logaddexp.reduce(noise_terms))) if noise_terms else 0.0
    if info is not None:
        info.update(gamma=gamma, levels=top + 1, noise_bound=rel_noise)
    if rel_noise > 0.25 * tau:
        raise _PrecisionError(f"multilevel rounding bound {rel_noise:.2e} exceeds {0.25 * tau:.2e}")
    return logs


class _PrecisionError(ParamError):
    """A method cannot reach the tolerance (auto falls back)."""


# --------------------------------------------------------------------------------------------
# Choosing a method and assembling D
# --------------------------------------------------------------------------------------------
#: Rough costs on one core (seconds): per pixel x sample pair (log-sum-exp), per FFT element x log2.
_C_PAIR = 16e-9
_C_FFT = 2.2e-9
_C_PIXEL_ML = 120e-9


def _fft_cost(h: int, w: int, edges: list[float]) -> float:
    c = 0.0
    for hi in edges[1:]:
        mh, mw = _band_size(h, hi), _band_size(w, hi)
        c += 4 * _C_FFT * mh * mw * math.log2(mh * mw)
    return c


def _estimate(m: _Matte, p: float, tol: float) -> dict[str, float]:
    """Estimated seconds of each method that can meet the tolerance here (cheap to compute)."""
    h, w = m.shape
    n = m.n
    wk = _workers()
    est = {"exact": _C_PAIR * h * w * n / wk}
    tau = _tau_s(p, tol)
    g = _ml_gamma(p, 0.5 * tau)
    if g is not None:
        est["multilevel"] = (_C_PIXEL_ML * (h + 2 * _SPAN * g + 24) * (w + 2 * _SPAN * g + 24)
                             + 1.2e-9 * n * (2 * _SPAN * g + 1) ** 2 + 3e-6 * n)
    e_max = math.hypot(h, w)
    edges = _band_edges(p, 0.25 * tau, e_max, n)
    if edges is not None and len(edges) <= 48:
        est["fft"] = _fft_cost(h, w, edges)
    if p >= 24 and h * w <= (1 << 26):
        k = _local_factor(p, tol, n)
        # a straight boundary at the largest distance bounds the candidates per tile from below
        shell = min(float(n), 2.6 * e_max * math.sqrt(max(k * k - 1.0, 0.0)) + 2.6 * _TILE)
        est["local"] = _C_PAIR * h * w * shell / wk + 30e-6 * (h * w) / _TILE ** 2
    return est


def _log_abs_distance(m: _Matte, p: float, method: str, tol: float, info: dict) -> np.ndarray:
    """``log |D|`` (float64, ``+inf`` without boundary) by ``method``; records the method used in ``info``."""
    h, w = m.shape
    n = m.n
    if n == 0:
        info["method"] = "none"
        return np.full((h, w), np.inf)
    if math.isinf(p) or method == "edt":
        info["method"] = "edt"
        with np.errstate(divide="ignore"):
            return np.log(_nearest_exact(m).astype(np.float64))
    lc = _log_c(p)
    if method == "auto":
        # p so large that the nearest sample alone pins D within tolerance: S in [d^-p, N d^-p]
        half = 0.5 * math.log(n) / (p - 1.0)
        if half <= 0.999 * math.log1p(tol):
            info["method"] = "nearest"
            ld = np.log(_nearest_exact(m).astype(np.float64))
            return ld + (ld + lc - 0.5 * math.log(n)) / (p - 1.0)
        est = _estimate(m, p, tol)
        info["estimates"] = est
        order = sorted(est, key=est.get)
        for cand in order:
            try:
                info["method"] = cand
                return _log_abs_distance(m, p, cand, tol, info)
            except _PrecisionError:
                continue
        info["method"] = "exact"
        return (lc - _logS_exact(m, p)) / (p - 1.0)
    if method == "exact":
        logs = _logS_exact(m, p)
    elif method == "fft":
        logs = _logS_fft(m, p, tol, info=info)
    elif method == "multilevel":
        logs = _logS_multilevel(m, p, tol, info=info)
    elif method == "local":
        logs = _logS_local(m, p, tol, info=info)
    else:  # pragma: no cover - checked by the caller
        raise ParamError(f"method must be one of {', '.join(LP_DISTANCE_METHODS)}, got {method!r}")
    info["method"] = method
    out = logs
    out -= lc
    out /= -(p - 1.0)
    return out


def _check_method(method: str) -> str:
    if method not in LP_DISTANCE_METHODS:
        raise ParamError(f"method must be one of {', '.join(LP_DISTANCE_METHODS)}, got {method!r}")
    return method


def _check_proxy(proxy: int) -> int:
    if isinstance(proxy, bool) or not isinstance(proxy, (int, np.integer)) or proxy < 1:
        raise ParamError(f"proxy must be an integer >= 1 (compute at 1/proxy resolution), got {proxy!r}")
    return int(proxy)


def _downsample_lit(lit: np.ndarray, k: int) -> np.ndarray:
    h, w = lit.shape
    hs, ws = max(1, -(-h // k)), max(1, -(-w // k))
    small = cv2.resize(lit.astype(np.float32), (ws, hs), interpolation=cv2.INTER_AREA)
    return small >= 0.5


def _signed_distance64(visibility: np.ndarray, p: float, method: str, tol: float, proxy: int,
                       info: dict, clamp: float | None, valid: np.ndarray | None = None) -> np.ndarray:
    """Signed ``D`` in full-resolution pixels: float64, or float32 when clamped to ``+-clamp``."""
    lit = _lit_mask(visibility)
    h, w = lit.shape
    if proxy > 1 and (h > 1 or w > 1):
        lit_s = _downsample_lit(lit, proxy)
        valid_s = None if valid is None else _downsample_lit(valid, proxy)
        hs, ws = lit_s.shape
        sub: dict = {}
        d_s = _signed_distance64(lit_s, p, method, tol, 1, sub, None, valid_s)
        info.update(sub)
        info["proxy_shape"] = (hs, ws)
        scale = 0.5 * (h / hs + w / ws)
        if not np.isfinite(d_s).all():
            big = np.sign(d_s) * np.inf
            up = cv2.resize(np.where(np.isfinite(d_s), d_s * scale, big).astype(np.float64), (w, h),
                            interpolation=cv2.INTER_NEAREST)
        else:
            up = cv2.resize(d_s * scale, (w, h), interpolation=cv2.INTER_LINEAR)
        if clamp is not None:
            np.clip(up, -clamp, clamp, out=up)
        return up
    m = _matte(lit, valid)
    if (method == "edt" or math.isinf(p)) and m.n > 0:
        info["method"] = "edt"
        d32 = _nearest_exact(m)
        np.negative(d32, out=d32, where=~m.lit)
        if clamp is not None:
            np.clip(d32, -clamp, clamp, out=d32)
            return d32
        return d32.astype(np.float64)
    ld = _log_abs_distance(m, p, method, tol, info)
    if clamp is not None:
        # |D| <= diagonal + 1: float32 is exact enough from here on (relative 6e-8)
        np.minimum(ld, math.log(clamp), out=ld)
        d32 = np.exp(ld.astype(np.float32))
        np.negative(d32, out=d32, where=~m.lit)
        return d32
    with np.errstate(over="ignore"):
        d = np.exp(ld, out=ld)
    np.negative(d, out=d, where=~m.lit)
    return d


def lp_distance(visibility: np.ndarray, *, p: float = 8.0, method: str = "auto", tolerance: float = 1e-3,
                proxy: int = 1, info: dict | None = None) -> np.ndarray:
    """Signed L_p-averaged distance to the shadow boundary (seed §4.3.3, step 2; DeCoro et al. 2007).

    ``D_p(x) = sigma(x) (S(x) / c_p)^(-1/(p-1))``, ``S(x) = sum_y |x - y|^-p``
    over the boundary samples ``y`` (midpoints of the pixel edges between lit
    and occluded 4-neighbours), ``c_p = sqrt(pi) Gamma((p-1)/2) / Gamma(p/2)``,
    ``sigma = +1`` lit, ``-1`` occluded. A straight boundary gives exactly the
    Euclidean distance; ``p -> inf`` the distance to the nearest sample.

    Parameters
    ----------
    visibility : ndarray
        ``(H, W)`` matte, 1 = lit, 0 = occluded; float16/32/64, integer or
        bool. Floats are thresholded at 0.5 (``V >= 0.5`` is lit), NaN is
        occluded; unsigned integers at half their range (``V / max >= 0.5``:
        uint8 ``V >= 128``, uint16 ``V >= 32768``); signed integers at 0.5 as
        numbers (``V >= 1``); bool as it is.
    p : float
        Averaging exponent, > 1 (``inf`` allowed: the nearest-sample limit).
        Larger p follows the boundary more closely (sharper creases).
    method : str
        ``auto`` (default: the fastest that meets ``tolerance``), ``exact``,
        ``fft``, ``multilevel``, ``local`` or ``edt`` (the ``p = inf`` limit,
        whatever ``p``); see the module docs for each one's trade.
    tolerance : float
        Bound on the relative error of ``D`` for ``auto``, ``fft``,
        ``multilevel`` and ``local``: ``|D - D_exact| <= tolerance |D|``.
        In [1e-12, 0.5].
    proxy : int
        Compute at ``1/proxy`` resolution (box-filtered matte, thresholded
        again), upsample bilinearly; distances stay in full-resolution pixels.
    info : dict, optional
        Filled with what was done (``method`` used, bands, levels, estimates).

    Returns
    -------
    ndarray
        ``(H, W)`` float32 signed distance in pixels: ``> 0`` lit, ``< 0``
        occluded, ``+-inf`` everywhere when the matte has no boundary.
        Magnitudes beyond float32 (only for p close to 1) saturate to
        ``+-inf``; magnitudes below float32's smallest normal number are
        raised to it, so the sign always survives.

    Raises
    ------
    ParamError
        For ``p <= 1``, an unknown method, a bad tolerance or proxy, a matte
        that is not 2-D, or ``fft``/``multilevel`` asked for a precision that
        float64 cannot give at this ``p``.

    Examples
    --------
    A vertical boundary between columns 1 and 2: ``edt`` gives the distances
    to the pixel-edge midpoints; ``exact`` averages over the whole (here short)
    boundary, so it is a little larger away from it:

    >>> v = np.ones((3, 6), np.float32); v[:, :2] = 0
    >>> lp_distance(v, method="edt")[1].tolist()
    [-1.5, -0.5, 0.5, 1.5, 2.5, 3.5]
    >>> lp_distance(v, p=8, method="exact")[1].astype(float).round(2).tolist()
    [-1.5, -0.45, 0.45, 1.5, 2.56, 3.67]
    """
    p = _check_p(p)
    method = _check_method(method)
    tol = _check_tolerance(tolerance)
    proxy = _check_proxy(proxy)
    inf_ = {} if info is None else info
    d = _signed_distance64(visibility, p, method, tol, proxy, inf_, None)
    a = np.abs(d)
    np.maximum(a, _F32_TINY, out=a)
    with np.errstate(over="ignore"):
        out = np.copysign(a, d).astype(np.float32)
    return out


# --------------------------------------------------------------------------------------------
# Stylization: S = f(G_alpha * D)
# --------------------------------------------------------------------------------------------
#: Above this abstraction (pixels) the Gaussian is applied in the DCT domain (cost independent of alpha).
_DCT_ALPHA = 48.0


def _gaussian(d: np.ndarray, alpha: float) -> np.ndarray:
    """Gaussian of std ``alpha`` px with symmetric (half-sample, ``abc|cba``) borders, float32.

    OpenCV's separable filter (kernel truncated at 4 alpha) for small alpha;
    above ``_DCT_ALPHA``, or when the kernel is wider than the image, the DCT
    domain (exact for the symmetric extension, cost independent of alpha).
    """
    if alpha <= 0:
        return d
    h, w = d.shape
    if alpha <= _DCT_ALPHA and 4.0 * alpha < min(h, w):
        k = 2 * int(math.ceil(4.0 * alpha)) + 1
        g = cv2.getGaussianKernel(k, alpha, cv2.CV_32F)
        return cv2.sepFilter2D(d, cv2.CV_32F, g, g, borderType=cv2.BORDER_REFLECT)
    # DCT-II diagonalises convolution with the half-sample symmetric extension
    c = _sfft().dctn(d.astype(np.float64), type=2, norm="ortho", workers=_workers())
    fy = np.exp(-0.5 * (math.pi * alpha * np.arange(h) / h) ** 2)
    fx = np.exp(-0.5 * (math.pi * alpha * np.arange(w) / w) ** 2)
    c *= fy[:, None]
    c *= fx[None, :]
    return _sfft().idctn(c, type=2, norm="ortho", workers=_workers()).astype(np.float32)


def shadow_transfer(d: np.ndarray, *, inflation: float | np.ndarray = 0.0, brightness: float | np.ndarray = 0.0,
                    softness: float | np.ndarray = 0.0) -> np.ndarray:
    """The transfer function ``f`` of a stylized shadow (seed §4.3.3, step 4; issue 7).

    ``f(D) = b + (1 - b) smoothstep((D - (i - s)) / s)`` with
    ``smoothstep(t) = 3t^2 - 2t^3`` on ``t`` clamped to [0, 1] when ``s > 0``;
    ``f = b`` where ``D < i``, else 1, when ``s = 0``. Each parameter may be a
    scalar or an ``(H, W)`` array (spatially varying softness/brightness).

    Parameters
    ----------
    d : ndarray
        ``(H, W)`` (filtered) signed distance, pixels (or world units).
    inflation : float or ndarray
        ``i``: the shadow grows outward by ``i`` (shrinks for ``i < 0``).
    brightness : float or ndarray
        ``b`` in [0, 1]: light level of full shadow.
    softness : float or ndarray
        ``s >= 0``: width of the penumbra, inside the inflated boundary.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 in ``[b, 1]``.

    Examples
    --------
    >>> shadow_transfer(np.array([[-1.5, -1.0, -0.5, 0.0, 1.0]]), softness=1.0).tolist()
    [[0.0, 0.0, 0.5, 1.0, 1.0]]
    """
    if all(np.ndim(x) == 0 for x in (inflation, brightness, softness)):
        return _transfer_scalar(np.asarray(d), float(inflation), float(brightness), float(softness))
    d = np.asarray(d, np.float64)
    i = np.asarray(inflation, np.float64)
    b = np.asarray(brightness, np.float64)
    s = np.asarray(softness, np.float64)
    if np.any(~np.isfinite(i)):
        raise ParamError(f"inflation must be finite, got {inflation!r}")
    if np.any(~(b >= 0) | ~(b <= 1)):
        raise ParamError(f"brightness must be in [0, 1], got {brightness!r}")
    if np.any(~(s >= 0)) or np.any(~np.isfinite(s)):
        raise ParamError(f"softness must be finite and >= 0 (pixels), got {softness!r}")
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = np.where(s > 0, (d - (i - s)) / np.where(s > 0, s, 1.0), np.where(d < i, 0.0, 1.0))
    t = np.clip(np.nan_to_num(t, nan=0.0), 0.0, 1.0)
    f = b + (1.0 - b) * (t * t * (3.0 - 2.0 * t))
    return np.clip(f, np.minimum(b, 1.0), 1.0).astype(np.float32)


def _transfer_scalar(d: np.ndarray, i: float, b: float, s: float) -> np.ndarray:
    if not math.isfinite(i):
        raise ParamError(f"inflation must be finite, got {i!r}")
    if not 0.0 <= b <= 1.0:
        raise ParamError(f"brightness must be in [0, 1], got {b!r}")
    if not (0.0 <= s < math.inf):
        raise ParamError(f"softness must be finite and >= 0 (pixels), got {s!r}")
    d64 = d.dtype == np.float64 or abs(i) > 1e6 or (0 < s < 1e-3) or s > 1e6
    x = np.asarray(d, np.float64 if d64 else np.float32)
    if s == 0:
        out = np.where(x < i, np.float32(b), np.float32(1.0))
        out[np.isnan(x)] = b
        return out.astype(np.float32, copy=False)
    t = x - (i - s)
    t *= 1.0 / s
    np.clip(t, 0.0, 1.0, out=t)
    np.nan_to_num(t, copy=False, nan=0.0)
    f = t * t
    t *= -2.0
    t += 3.0
    f *= t
    f *= 1.0 - b
    f += b
    np.clip(f, b, 1.0, out=f)
    return f.astype(np.float32, copy=False)


def stylized_shadow(visibility: np.ndarray, *, inflation: float = 0.0, brightness: float = 0.0,
                    softness: float = 0.0, abstraction: float = 0.0, p: float = 8.0, method: str = "auto",
                    tolerance: float = 1e-3, proxy: int = 1, scale: np.ndarray | None = None,
                    segments: np.ndarray | None = None, guide: np.ndarray | None = None,
                    guide_sigma: float = 0.1, occluder_distance: np.ndarray | None = None,
                    softness_gain: float = 0.0, brightness_falloff: float = 0.0,
                    info: dict | None = None) -> np.ndarray:
    """Stylized shadowing function ``S = f(G_alpha * D)`` of one light (seed §4.3.3, eq 31; DeCoro et al. 2007).

    Steps: threshold the matte, signed L_p-averaged distance ``D``
    (:func:`lp_distance`), clamp ``D`` to ``+-(image diagonal + 1)``, filter
    with a Gaussian of std ``abstraction`` (``G_alpha``), apply
    :func:`shadow_transfer`. Multiply the light's direct term by the result
    (eq 31; the ``ApplyShadow`` node).

    Parameters
    ----------
    visibility : ndarray
        ``(H, W)`` shadow matte, 1 lit, 0 occluded (see :func:`lp_distance`).
    inflation : float
        ``i``, pixels (world units with ``scale``): the shadow grows outward
        by ``i``; ``i < 0`` shrinks it. Any finite value.
    brightness : float
        ``b`` in [0, 1]: light level of full shadow (indirect light).
    softness : float
        ``s >= 0``, pixels (world units with ``scale``): penumbra width, inside
        the inflated boundary; 0 = hard edge.
    abstraction : float
        ``alpha >= 0``, pixels: std of the Gaussian on ``D``; larger values
        simplify the shadow's shape; 0 = none.
    p, method, tolerance, proxy
        As in :func:`lp_distance`. With ``proxy = k`` the whole chain runs at
        ``1/k`` resolution with ``alpha / k``; the filtered distance is
        upsampled and ``f`` applied at full resolution with ``i`` and ``s`` in
        full-resolution pixels.
    scale : ndarray, optional
        Geometry-aware distances: ``(H, W)`` world units per pixel on the
        receiving surface (:func:`shadow_surface_scale`; NaN/inf/<= 0 =
        unknown, the nearest known value is used); ``D`` is converted to
        world units (``D scale``) before filtering, so ``i`` and ``s`` are
        world lengths (foreshortened with distance from the camera). First
        order: the scale at the receiving pixel, not a geodesic along the
        surface. With ``proxy = k`` the conversion happens at ``1/k``
        resolution with ``scale`` area-averaged (NaN-aware) over each proxy
        pixel.
    segments : ndarray, optional
        ``(H, W)`` integer labels of surfaces (:func:`shadow_segments`):
        distances and blur do not leak across labels (each label is computed
        on its own; its outline is not a shadow boundary).
    guide : ndarray, optional
        ``(H, W)`` or ``(H, W, C)`` (C <= 4) float guide (normals, log depth):
        an edge-aware domain-transform filter of std ``abstraction`` replaces
        ``G_alpha`` (:func:`shadow_edge_aware_blur`).
    guide_sigma : float
        Range sigma of the guide (guide units), > 0.
    occluder_distance : ndarray, optional
        ``(H, W)`` distance from the receiver to the occluder (world units;
        NaN/inf where unknown, e.g. on lit pixels: the nearest known value is
        used). Makes softness and brightness vary with it:
        ``s(x) = softness + softness_gain t(x)``,
        ``b(x) = 1 - (1 - brightness) exp(-t(x) / brightness_falloff)``.
    softness_gain : float
        Pixels (or world units) of penumbra per world unit of occluder distance, >= 0.
    brightness_falloff : float
        World units over which the shadow fades with occluder distance; 0 = off.
    info : dict, optional
        Filled with what :func:`lp_distance` did.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 in ``[b, 1]``; never NaN or inf.

    Examples
    --------
    >>> v = np.ones((1, 8), np.float32); v[0, :3] = 0
    >>> stylized_shadow(v).tolist()
    [[0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]]
    >>> stylized_shadow(v, inflation=2.0, brightness=0.25).tolist()
    [[0.25, 0.25, 0.25, 0.25, 0.25, 1.0, 1.0, 1.0]]
    """
    p = _check_p(p)
    method = _check_method(method)
    tol = _check_tolerance(tolerance)
    proxy = _check_proxy(proxy)
    for name, v in (("inflation", inflation),):
        if not math.isfinite(float(v)):
            raise ParamError(f"{name} must be finite, got {v!r}")
    if not (0.0 <= float(brightness) <= 1.0):
        raise ParamError(f"brightness must be in [0, 1], got {brightness!r}")
    for name, v in (("softness", softness), ("abstraction", abstraction), ("softness_gain", softness_gain),
                    ("brightness_falloff", brightness_falloff)):
        if not (0.0 <= float(v) < math.inf):
            raise ParamError(f"{name} must be finite and >= 0, got {v!r}")
    if not guide_sigma > 0:
        raise ParamError(f"guide_sigma must be > 0, got {guide_sigma!r}")
    lit = _lit_mask(visibility)
    h, w = lit.shape
    info = {} if info is None else info
    clamp = math.hypot(h, w) + 1.0
    alpha = float(abstraction)

    def blur(dd: np.ndarray, a: float, g: np.ndarray | None) -> np.ndarray:
        if g is not None and a > 0:
            return shadow_edge_aware_blur(dd, g, sigma=a, guide_sigma=guide_sigma)
        return _gaussian(dd, a)

    k = proxy if (h > 1 or w > 1) else 1
    if segments is None:
        if k > 1:
            lit_s = _downsample_lit(lit, k)
            hs, ws = lit_s.shape
            d = _signed_distance64(lit_s, p, method, tol, 1, info, math.hypot(hs, ws) + 1.0)
            fs = 0.5 * (h / hs + w / ws)
            g_s = None if guide is None else _resize_guide(guide, (hs, ws))
            if scale is None:
                d = blur(d.astype(np.float32), alpha / fs, g_s) * np.float32(fs)
                lim = clamp
            else:
                # world units at the proxy resolution: D in full-resolution pixels (x fs) times the
                # world size of a full-resolution pixel, averaged over each proxy pixel's footprint
                d = np.clip(d.astype(np.float32) * np.float32(fs), -clamp, clamp)
                sc_s = _downsample_scale(scale, (h, w), (hs, ws))
                d = blur(_to_world(d, sc_s, clamp), alpha / fs, g_s)
                lim = clamp * float(np.nanmax(sc_s))
            d = cv2.resize(d, (w, h), interpolation=cv2.INTER_LINEAR)
            np.clip(d, -lim, lim, out=d)
            info["proxy_shape"] = (hs, ws)
        else:
            d = _signed_distance64(lit, p, method, tol, 1, info, clamp).astype(np.float32)
            if scale is not None:
                d = _to_world(d, scale, clamp)
            d = blur(d, alpha, guide)
    else:
        d = _segmented_distance(lit, np.asarray(segments), p, method, tol, k, alpha, scale, guide, blur, info)
    s_map: float | np.ndarray = float(softness)
    b_map: float | np.ndarray = float(brightness)
    if occluder_distance is not None and (softness_gain > 0 or brightness_falloff > 0):
        t = _fill_nearest(np.asarray(occluder_distance, np.float64), lit)
        if softness_gain > 0:
            s_map = float(softness) + float(softness_gain) * t
        if brightness_falloff > 0:
            b_map = 1.0 - (1.0 - float(brightness)) * np.exp(-t / float(brightness_falloff))
    return shadow_transfer(d, inflation=float(inflation), brightness=b_map, softness=s_map)


def _resize_guide(g: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    g = np.asarray(g, np.float32)
    return cv2.resize(g, (shape[1], shape[0]), interpolation=cv2.INTER_AREA)


def _valid_scale(scale: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """``scale`` as float64 with NaN wherever it is not finite and positive (unknown)."""
    sc = np.asarray(scale, np.float64)
    if sc.shape != tuple(shape):
        raise ParamError(f"scale must have the matte's shape {tuple(shape)}, got {sc.shape}")
    sc = np.where(np.isfinite(sc) & (sc > 0), sc, np.nan)
    if np.isnan(sc).all():
        raise ParamError("scale has no finite positive value")
    return sc


def _downsample_scale(scale: np.ndarray, shape: tuple[int, int], small: tuple[int, int]) -> np.ndarray:
    """NaN-aware area average of ``scale`` onto the proxy grid ``small`` (the footprints of
    :func:`_downsample_lit`): unknown pixels do not count; a proxy pixel with none known is NaN."""
    sc = _valid_scale(scale, shape)
    ok = np.isfinite(sc)
    size = (small[1], small[0])
    num = cv2.resize(np.where(ok, sc, 0.0), size, interpolation=cv2.INTER_AREA)
    den = cv2.resize(ok.astype(np.float64), size, interpolation=cv2.INTER_AREA)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 1e-9, num / den, np.nan).reshape(small)


def _to_world(d: np.ndarray, scale: np.ndarray, clamp: float) -> np.ndarray:
    """``d`` (pixels) times the world size of its pixel; unknown scales take the nearest known one.

    First order: the local scale at the receiving pixel, not a geodesic along the surface.
    """
    sc = _fill_nearest(_valid_scale(scale, d.shape), np.ones(d.shape, bool))
    lim = clamp * float(np.nanmax(sc))
    return np.clip(d.astype(np.float64) * sc, -lim, lim).astype(np.float32)


def _fill_nearest(t: np.ndarray, lit: np.ndarray) -> np.ndarray:
    """``t`` with NaN/inf replaced by the value of the nearest finite pixel (0 if none)."""
    ok = np.isfinite(t)
    if ok.all():
        return t
    if not ok.any():
        return np.zeros_like(t)
    src = np.where(ok, 0, 255).astype(np.uint8)
    _, labels = cv2.distanceTransformWithLabels(src, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL)
    vals = np.zeros(int(labels.max()) + 1)
    # label l is the l-th zero pixel in row-major order
    vals[1:] = t[ok]
    return vals[labels]


# --------------------------------------------------------------------------------------------
# Geometry-aware extension (seed §4.3.3, last paragraph)
# --------------------------------------------------------------------------------------------
def shadow_surface_scale(position: np.ndarray) -> np.ndarray:
    """World units per pixel on the receiving surface, from a world-position AOV (seed §4.3.3, extension).

    ``sqrt(|dP/drow| |dP/dcol|)`` with, along each axis, the smaller of the
    forward and backward differences (so a silhouette next to a pixel does not
    inflate it). Multiplying a pixel distance by it gives world units to first
    order: foreshortening grows with distance from the camera.

    Parameters
    ----------
    position : ndarray
        ``(H, W, 3)`` world-space positions; non-finite = background.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 > 0; NaN where unknown (background, or no
        neighbour on the surface).

    Examples
    --------
    >>> yy, xx = np.mgrid[0:3, 0:4].astype(np.float32)
    >>> pos = np.stack([xx * 0.5, yy * 0.5, np.zeros_like(xx)], -1)
    >>> shadow_surface_scale(pos).tolist()[1]
    [0.5, 0.5, 0.5, 0.5]
    """
    pos = np.asarray(position, np.float64)
    if pos.ndim != 3 or pos.shape[2] < 3:
        raise ParamError(f"position must be (H, W, 3), got shape {pos.shape}")
    pos = pos[..., :3]

    def axis_step(ax: int) -> np.ndarray:
        d = np.linalg.norm(np.diff(pos, axis=ax), axis=-1)
        pad = [(0, 0), (0, 0)]
        pad[ax] = (1, 0)
        back = np.pad(d, pad, constant_values=np.nan)
        pad[ax] = (0, 1)
        fwd = np.pad(d, pad, constant_values=np.nan)
        with np.errstate(invalid="ignore"):
            return np.fmin(back, fwd)

    with np.errstate(invalid="ignore"):
        s = np.sqrt(axis_step(0) * axis_step(1))
    s[~(s > 0)] = np.nan
    return s.astype(np.float32)


def shadow_segments(*, depth: np.ndarray | None = None, normal: np.ndarray | None = None,
                    ids: np.ndarray | None = None, depth_threshold: float = 0.05,
                    normal_threshold: float = 30.0) -> np.ndarray:
    """Surface labels: 4-connected regions without depth, normal or id discontinuities (seed §4.3.3, extension).

    Two 4-neighbours are on the same surface when their ids are equal, their
    depths differ by at most ``depth_threshold`` relative
    (``|z1 - z2| <= t min(z1, z2)``; both non-finite also counts as equal:
    background) and their normals by at most ``normal_threshold`` degrees.

    Parameters
    ----------
    depth : ndarray, optional
        ``(H, W)`` depth (background: inf or NaN).
    normal : ndarray, optional
        ``(H, W, 3)`` normals (any space).
    ids : ndarray, optional
        ``(H, W)`` object ids.
    depth_threshold : float
        Relative depth jump that separates surfaces, > 0.
    normal_threshold : float
        Crease angle (degrees) that separates surfaces, in (0, 180).

    Returns
    -------
    ndarray
        ``(H, W)`` int32 labels 0..n-1.

    Examples
    --------
    >>> z = np.ones((2, 4)); z[:, 2:] = 3.0
    >>> shadow_segments(depth=z).tolist()
    [[0, 0, 1, 1], [0, 0, 1, 1]]
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    shapes = [a.shape[:2] for a in (depth, normal, ids) if a is not None]
    if not shapes:
        raise ParamError("shadow_segments needs at least one of depth, normal, ids")
    h, w = shapes[0]
    if any(s != (h, w) for s in shapes):
        raise ParamError(f"depth/normal/ids must share one (H, W), got {shapes}")
    if not depth_threshold > 0:
        raise ParamError(f"depth_threshold must be > 0, got {depth_threshold}")
    if not 0 < normal_threshold < 180:
        raise ParamError(f"normal_threshold must be in (0, 180) degrees, got {normal_threshold}")
    same_h = np.ones((h, w - 1), bool)
    same_v = np.ones((h - 1, w), bool)
    if ids is not None:
        i = np.nan_to_num(np.asarray(ids, np.float64), nan=0.0)
        same_h &= i[:, 1:] == i[:, :-1]
        same_v &= i[1:, :] == i[:-1, :]
    if depth is not None:
        z = np.asarray(depth, np.float64)
        fin = np.isfinite(z) & (z > 0)

        def zsame(a, b, fa, fb):
            with np.errstate(invalid="ignore"):
                close = np.abs(a - b) <= depth_threshold * np.minimum(np.abs(a), np.abs(b))
            return (fa & fb & close) | (~fa & ~fb)

        same_h &= zsame(z[:, 1:], z[:, :-1], fin[:, 1:], fin[:, :-1])
        same_v &= zsame(z[1:, :], z[:-1, :], fin[1:, :], fin[:-1, :])
    if normal is not None:
        nrm = np.asarray(normal, np.float64)[..., :3]
        ln = np.linalg.norm(nrm, axis=-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.nan_to_num(nrm / ln)
        c = math.cos(math.radians(normal_threshold))
        same_h &= np.sum(u[:, 1:] * u[:, :-1], -1) >= c
        same_v &= np.sum(u[1:, :] * u[:-1, :], -1) >= c
    idx = np.arange(h * w).reshape(h, w)
    rows = np.concatenate([idx[:, :-1][same_h], idx[:-1, :][same_v]])
    cols = np.concatenate([idx[:, 1:][same_h], idx[1:, :][same_v]])
    g = coo_matrix((np.ones(rows.size, np.int8), (rows, cols)), shape=(h * w, h * w))
    _, lab = connected_components(g, directed=False)
    # number labels in raster order of first appearance
    _, first = np.unique(lab, return_index=True)
    order = np.argsort(np.argsort(first))
    return order[lab].reshape(h, w).astype(np.int32)


def shadow_edge_aware_blur(d: np.ndarray, guide: np.ndarray, *, sigma: float, guide_sigma: float = 0.1) -> np.ndarray:
    """Edge-aware replacement for ``G_alpha``: a domain-transform filter guided by geometry (seed §4.3.3, extension).

    Smooths ``d`` with spatial std about ``sigma`` pixels but not across
    edges of ``guide`` (e.g. normals and log depth): shadow distances do not
    leak across depth or normal discontinuities. Cost independent of sigma.

    Parameters
    ----------
    d : ndarray
        ``(H, W)`` values (signed distances).
    guide : ndarray
        ``(H, W)`` or ``(H, W, C)``, C <= 4, float; non-finite values count as 0.
    sigma : float
        Spatial std, pixels, >= 0.
    guide_sigma : float
        Range std in guide units, > 0.

    Returns
    -------
    ndarray
        ``(H, W)`` float32.

    Examples
    --------
    A step in ``d`` stays sharp where the guide has an edge at the same place,
    and is smoothed where the guide is flat:

    >>> d = np.zeros((1, 8), np.float32); d[0, :4] = 1
    >>> g = np.zeros((1, 8), np.float32); g[0, 4:] = 1
    >>> shadow_edge_aware_blur(d, g, sigma=4.0).round(2).tolist()
    [[1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0]]
    >>> flat = shadow_edge_aware_blur(d, np.zeros_like(g), sigma=4.0)
    >>> bool(0.4 < flat[0, 3] < 0.6 and 0.4 < flat[0, 4] < 0.6)
    True
    """
    d = np.asarray(d, np.float32)
    g = np.nan_to_num(np.asarray(guide, np.float32), nan=0.0, posinf=0.0, neginf=0.0)
    if g.shape[:2] != d.shape:
        raise ParamError(f"guide must have the shape {d.shape} (+ channels), got {g.shape}")
    if g.ndim == 3 and g.shape[2] > 4:
        raise ParamError(f"guide may have at most 4 channels, got {g.shape[2]}")
    if sigma <= 0:
        return d
    if not guide_sigma > 0:
        raise ParamError(f"guide_sigma must be > 0, got {guide_sigma}")
    if g.ndim == 3 and g.shape[2] == 2:
        g = np.concatenate([g, np.zeros_like(g[..., :1])], -1)
    return cv2.ximgproc.dtFilter(np.ascontiguousarray(g), d, float(sigma), float(guide_sigma),
                                 mode=cv2.ximgproc.DTF_NC, numIters=3)


def _segmented_distance(lit: np.ndarray, labels: np.ndarray, p: float, method: str, tol: float, k: int,
                        alpha: float, scale: np.ndarray | None, guide: np.ndarray | None, blur, info: dict) -> np.ndarray:
    """Filtered distance computed per surface label: nothing leaks across labels."""
    h, w = lit.shape
    if labels.shape != (h, w):
        raise ParamError(f"segments must have the matte's shape {(h, w)}, got {labels.shape}")
    lab = np.asarray(labels).astype(np.int64)
    out = np.zeros((h, w), np.float32)
    clamp = math.hypot(h, w) + 1.0
    objs = np.unique(lab)
    info["segments"] = int(objs.size)
    for v in objs:
        mask = lab == v
        rr = np.nonzero(mask.any(1))[0]
        cc = np.nonzero(mask.any(0))[0]
        r0, r1, c0, c1 = rr[0], rr[-1] + 1, cc[0], cc[-1] + 1
        sub_m = mask[r0:r1, c0:c1]
        sub: dict = {}
        d = _signed_distance64(lit[r0:r1, c0:c1], p, method, tol, k, sub, clamp, valid=sub_m).astype(np.float32)
        if scale is not None:
            d = _to_world(d, np.asarray(scale)[r0:r1, c0:c1], clamp)
        if alpha > 0:
            # normalised convolution within the label
            wgt = sub_m.astype(np.float32)
            g = None if guide is None else np.asarray(guide)[r0:r1, c0:c1]
            num = blur(np.where(sub_m, d, 0).astype(np.float32), alpha, g)
            den = blur(wgt, alpha, g)
            with np.errstate(invalid="ignore", divide="ignore"):
                d = np.where(den > 1e-6, num / np.maximum(den, 1e-6), d).astype(np.float32)
        out[r0:r1, c0:c1][sub_m] = d[sub_m]
    info["method"] = "segmented"
    return out


def shadowed_direct_light(
    normals: np.ndarray,
    light: Sequence[float],
    shadow: np.ndarray,
    *,
    albedo: np.ndarray | None = None,
    irradiance: float | Sequence[float] = math.pi,
    ambient: float = 0.0,
) -> np.ndarray:
    """One light's shadowed Lambert term, eq 31: ``albedo (ambient + S max(0, N.L) E / pi)``.

    Seed §4.3.3, eq 31: each light's direct term is multiplied by its
    shadowing function ``S`` (a stylized shadow or a plain visibility matte);
    several lights are summed by adding their results (``ambient`` once).

    Parameters
    ----------
    normals : ndarray
        ``(H, W, 3)`` float32 unit normals, in the same space as ``light``;
        zero-length or NaN normals (background) give 0.
    light : sequence of 3 float
        Direction towards the light (normalised here).
    shadow : ndarray
        ``(H, W)`` float32 shadowing function S in [0, 1]; NaN counts as
        occluded (0).
    albedo : ndarray, optional
        ``(H, W, 3)`` float32 diffuse colour (white when None).
    irradiance : float or sequence of 3 float
        Light colour times intensity ``E`` (so ``E = pi`` gives albedo at
        normal incidence).
    ambient : float
        Ambient level added before the albedo, >= 0.

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32 linear RGB.

    Examples
    --------
    >>> n = np.zeros((1, 2, 3), np.float32); n[..., 2] = 1
    >>> s = np.array([[1.0, 0.25]], np.float32)
    >>> shadowed_direct_light(n, (0, 0, 1), s)[0, :, 0].tolist()
    [1.0, 0.25]
    """
    n = np.asarray(normals, np.float32)
    if n.ndim != 3 or n.shape[2] != 3:
        raise ParamError(f"normals must be (H, W, 3), got shape {n.shape}")
    sh = np.asarray(shadow, np.float32)
    if sh.shape != n.shape[:2]:
        raise ParamError(f"shadow must be {n.shape[:2]} like the normals, got {sh.shape}")
    lv = np.asarray(light, np.float64)
    if lv.shape != (3,) or not np.linalg.norm(lv) > 0:
        raise ParamError(f"light must be 3 numbers, not all zero; got {light!r}")
    lv = (lv / np.linalg.norm(lv)).astype(np.float32)
    if ambient < 0:
        raise ParamError(f"ambient must be >= 0, got {ambient}")
    ndotl = np.nan_to_num(n @ lv, nan=0.0)
    np.maximum(ndotl, 0.0, out=ndotl)
    s01 = np.clip(np.nan_to_num(sh, nan=0.0), 0.0, 1.0)
    e = np.asarray(irradiance, np.float32).reshape(-1)[:3] / np.float32(math.pi)
    surf = np.isfinite(n).all(-1) & (np.abs(n).sum(-1) > 0)
    term = (np.float32(ambient) + (ndotl * s01)[..., None] * e) * surf[..., None]
    if albedo is not None:
        term = term * np.asarray(albedo, np.float32)
    return term.astype(np.float32, copy=False)
