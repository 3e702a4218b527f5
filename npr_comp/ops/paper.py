"""Procedural Xuan paper: the background texture of Chinese ink-wash painting.

Seed §4.2 (Fig. 40): the interior shading and the silhouettes are multiplied
with "a background texture, which represents the characteristics of the Xuan
paper used in traditional Chinese paintings". Yuan et al. use a scanned
texture; this module synthesises one, or fits a user-supplied image to the
frame.

The procedural paper is the sum of three layers, each **periodic with the
image size as its period**, so the texture tiles seamlessly at any
resolution (not only powers of two):

* *fibres*: long thin, slightly curved strands of varied width and
  brightness, drawn anti-aliased; every fibre that crosses the tile's border
  is drawn again shifted by the tile size, so it continues on the opposite
  side;
* *cloudiness*: low-frequency variation of the pulp's density, white noise
  low-pass filtered in the Fourier domain (an FFT is periodic by
  construction);
* *grain*: fine noise, blurred over a wrap-padded copy.

Everything is drawn from ``numpy.random.default_rng(SeedSequence([seed,
layer]))``: the same seed and size give the same paper, bit for bit, in any
process.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from ..errors import ParamError

__all__ = ["xuan_paper", "paper_fit", "PAPER_FITS"]

#: How :func:`paper_fit` brings a paper to the frame size.
PAPER_FITS = ("tile", "stretch")

_SEGMENTS = 16  # polyline segments per fibre
_SHIFT = 4  # cv2 sub-pixel bits (1/16 px)


def _rng(seed: int, layer: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, 0x9A9E5, layer]))


def _check_shape(shape: Sequence[int]) -> tuple[int, int]:
    if len(shape) < 2:
        raise ParamError(f"shape must be (H, W), got {tuple(shape)}")
    h, w = int(shape[0]), int(shape[1])
    if not (1 <= h <= 65536 and 1 <= w <= 65536):
        raise ParamError(f"paper size must be in [1, 65536] pixels on each side, got {w}x{h}")
    return h, w


def _check(name: str, value: float, lo: float, hi: float) -> float:
    v = float(value)
    if not (lo <= v <= hi):  # also rejects NaN
        raise ParamError(f"{name} must be in [{lo}, {hi}], got {value}")
    return v


def _unit_std(a: np.ndarray) -> np.ndarray:
    s = float(a.std())
    return (a - a.mean()) / s if s > 1e-12 else np.zeros_like(a)


def _periodic_lowpass(rng: np.random.Generator, h: int, w: int, sigma: float) -> np.ndarray:
    """White noise Gaussian-blurred with ``sigma`` px on the torus (FFT), unit std."""
    from scipy import fft

    noise = rng.standard_normal((h, w)).astype(np.float32)
    spec = fft.rfft2(noise, workers=-1)
    fy = np.fft.fftfreq(h).astype(np.float32)[:, None]
    fx = np.fft.rfftfreq(w).astype(np.float32)[None, :]
    k = np.float32(2 * math.pi**2 * sigma * sigma)
    spec *= np.exp(-k * (fy * fy + fx * fx))
    return _unit_std(fft.irfft2(spec, s=(h, w), workers=-1).astype(np.float32))


def _periodic_blur(a: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian blur with wrap-around borders (a pad-wrap copy, then crop)."""
    if sigma <= 0:
        return a
    r = int(math.ceil(3 * sigma))
    h, w = a.shape
    p = np.pad(a, r, mode="wrap")
    return cv2.GaussianBlur(p, (2 * r + 1, 2 * r + 1), sigma, borderType=cv2.BORDER_REFLECT)[r:r + h, r:r + w]


def _fibre_layer(rng: np.random.Generator, h: int, w: int, *, count: int, length: float, width: float,
                 curl: float) -> np.ndarray:
    """Anti-aliased fibres on a torus, ``(H, W)`` float32 in [0, 1]."""
    if count <= 0 or length <= 0:
        return np.zeros((h, w), np.float32)
    n = count
    x0 = rng.uniform(0, w, n)
    y0 = rng.uniform(0, h, n)
    theta = rng.uniform(0, 2 * math.pi, n)
    lengths = length * rng.lognormal(0.0, 0.35, n)
    bend = rng.normal(0.0, curl, n)  # total bend over the fibre, radians
    wiggle = rng.normal(0.0, 0.04, (n, _SEGMENTS)).cumsum(1)
    widths = width * rng.lognormal(0.0, 0.4, n)
    bright = rng.uniform(0.35, 1.0, n)
    s = (np.arange(_SEGMENTS) + 0.5) / _SEGMENTS - 0.5
    ang = theta[:, None] + bend[:, None] * s[None, :] + wiggle
    step = (lengths / _SEGMENTS)[:, None]
    xs = np.concatenate([x0[:, None], x0[:, None] + np.cumsum(step * np.cos(ang), 1)], 1)
    ys = np.concatenate([y0[:, None], y0[:, None] + np.cumsum(step * np.sin(ang), 1)], 1)
    thick = np.maximum(1, np.rint(widths)).astype(int)
    # Thinner-than-a-pixel fibres are drawn fainter; wider ones keep their brightness.
    level = np.clip(np.rint(bright * np.minimum(widths, 1.0) * 8), 1, 8).astype(int)
    pts = np.stack([xs, ys], -1)  # (n, S+1, 2) in px
    # cv2 clips lines to the canvas, which changes their anti-aliasing near the
    # clip point: draw on a canvas with a margin and crop, so the tile's own
    # border pixels are rasterised exactly like their periodic copies.
    m = int(thick.max()) + 3
    hh, ww = h + 2 * m, w + 2 * m
    lo = pts.min(1) - thick[:, None] - 2.0
    hi = pts.max(1) + thick[:, None] + 2.0
    groups: dict[tuple[int, int], list[tuple[int, np.ndarray]]] = {}
    kx0, kx1 = int(math.floor((-m - hi[:, 0].max()) / w)), int(math.ceil((w + m - lo[:, 0].min()) / w))
    ky0, ky1 = int(math.floor((-m - hi[:, 1].max()) / h)), int(math.ceil((h + m - lo[:, 1].min()) / h))
    for kx in range(kx0, kx1 + 1):
        for ky in range(ky0, ky1 + 1):
            dx, dy = kx * w, ky * h
            hit = (hi[:, 0] + dx >= -m) & (lo[:, 0] + dx < w + m) & (hi[:, 1] + dy >= -m) & (lo[:, 1] + dy < h + m)
            for i in np.nonzero(hit)[0]:
                # our pixel centres are at +0.5, cv2's at integers; (m, m) is the margin
                p = np.rint((pts[i] + (dx + m - 0.5, dy + m - 0.5)) * (1 << _SHIFT)).astype(np.int32)
                groups.setdefault((int(thick[i]), int(level[i])), []).append((int(i), p))
    canvas = np.zeros((hh, ww), np.uint8)
    for key in sorted(groups):  # deterministic and translation-invariant drawing order
        polys = [p for _, p in sorted(groups[key], key=lambda ip: ip[0])]
        cv2.polylines(canvas, polys, False, int(round(255 * key[1] / 8)), key[0], cv2.LINE_AA, _SHIFT)
    canvas = canvas[m:m + h, m:m + w]
    return canvas.astype(np.float32) * np.float32(1 / 255)


def xuan_paper(
    shape: Sequence[int],
    *,
    seed: int = 0,
    base: float = 0.93,
    fibres: float = 500.0,
    fibre_length: float = 80.0,
    fibre_width: float = 1.0,
    fibre_curl: float = 0.6,
    fibre_contrast: float = 0.08,
    clouds: float = 0.04,
    cloud_scale: float = 40.0,
    grain: float = 0.015,
    return_fibres: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Procedural, seeded, seamlessly tileable Xuan paper (seed §4.2, Fig. 40).

    ``paper = clip(base (1 + clouds C + grain G) - fibre_contrast F, 0, 1)``
    where ``C`` (cloudiness) and ``G`` (grain) are zero-mean unit-variance
    periodic noises and ``F`` in [0, 1] is the fibre layer (see the module
    docstring). Every layer has the image size as its period, so
    ``np.tile(paper, (2, 2))`` shows no seam at any resolution.

    Parameters
    ----------
    shape : (int, int)
        ``(H, W)`` of the tile, each in [1, 65536].
    seed : int
        Random seed; the same seed and size give the same paper.
    base : float
        Mean brightness of the pulp, in [0, 1].
    fibres : float
        Fibres per megapixel, in [0, 1e5] (the count scales with the area).
    fibre_length : float
        Median fibre length, pixels (lengths vary log-normally, ±35 %).
    fibre_width : float
        Median fibre width, pixels (±40 %); under a pixel they are drawn fainter.
    fibre_curl : float
        Standard deviation of a fibre's total bend, radians (0: straight).
    fibre_contrast : float
        How much a fibre darkens the paper, in [-1, 1] (negative: brighter fibres).
    clouds : float
        Relative amplitude (std) of the low-frequency cloudiness, in [0, 1].
    cloud_scale : float
        Size of the clouds, pixels (the Gaussian low-pass's sigma), > 0.
    grain : float
        Relative amplitude (std) of the fine grain, in [0, 1].
    return_fibres : bool
        Also return the fibre layer ``F`` (for :func:`~npr_comp.ops.ink.ink_bleed`).

    Returns
    -------
    ndarray or (ndarray, ndarray)
        ``(H, W)`` float32 paper brightness in [0, 1]; with ``return_fibres``
        also the ``(H, W)`` float32 fibre density in [0, 1].

    Examples
    --------
    >>> p = xuan_paper((64, 96), seed=3)
    >>> p.shape, p.dtype, bool(0 <= p.min() and p.max() <= 1)
    ((64, 96), dtype('float32'), True)
    >>> bool(np.array_equal(p, xuan_paper((64, 96), seed=3)))
    True
    """
    h, w = _check_shape(shape)
    base = _check("base", base, 0.0, 1.0)
    fibres = _check("fibres", fibres, 0.0, 1e5)
    fibre_length = _check("fibre_length", fibre_length, 0.0, 1e5)
    fibre_width = _check("fibre_width", fibre_width, 0.05, 64.0)
    fibre_curl = _check("fibre_curl", fibre_curl, 0.0, 2 * math.pi)
    fibre_contrast = _check("fibre_contrast", fibre_contrast, -1.0, 1.0)
    clouds = _check("clouds", clouds, 0.0, 1.0)
    cloud_scale = _check("cloud_scale", cloud_scale, 1e-3, 1e5)
    grain = _check("grain", grain, 0.0, 1.0)

    count = int(round(fibres * h * w / 1e6))
    f = _fibre_layer(_rng(seed, 1), h, w, count=count, length=fibre_length, width=fibre_width, curl=fibre_curl)
    p = np.ones((h, w), np.float32)
    if clouds > 0:
        # two octaves: the clouds and their finer half-size detail
        c = _periodic_lowpass(_rng(seed, 2), h, w, cloud_scale)
        c += 0.5 * _periodic_lowpass(_rng(seed, 3), h, w, cloud_scale / 3)
        p += np.float32(clouds) * _unit_std(c)
    if grain > 0:
        g = _periodic_blur(_rng(seed, 4).standard_normal((h, w)).astype(np.float32), 0.7)
        p += np.float32(grain) * _unit_std(g)
    p *= np.float32(base)
    if fibre_contrast != 0:
        p -= np.float32(fibre_contrast) * f
    np.clip(p, 0.0, 1.0, out=p)
    return (p, f) if return_fibres else p


def paper_fit(paper: np.ndarray, shape: Sequence[int], *, mode: str = "tile", scale: float = 1.0) -> np.ndarray:
    """Bring a paper texture to the frame size: repeat it (``tile``) or resize it (``stretch``).

    Not from the seed: it fits the background texture of seed §4.2
    (Fig. 40, the Xuan paper; or any scanned paper) to the frame before the
    composition.

    Parameters
    ----------
    paper : ndarray
        ``(h, w)`` or ``(h, w, C)`` texture, any float dtype (converted to float32).
    shape : (int, int)
        ``(H, W)`` wanted, pixels, each in [1, 65536].
    mode : str
        ``"tile"``: repeat from the top-left corner (seamless for
        :func:`xuan_paper`, which is periodic); ``"stretch"``: resize
        (bilinear, area-averaged when shrinking).
    scale : float
        ``tile`` only: resample the texture by this factor before repeating
        it (a paper made at a reference resolution keeps its grain size
        relative to the frame; bilinear, area-averaged when shrinking).

    Returns
    -------
    ndarray
        ``(H, W)`` or ``(H, W, C)`` float32. The input itself when it
        already has the size.

    Examples
    --------
    >>> paper_fit(np.arange(4, dtype=np.float32).reshape(2, 2), (3, 3)).tolist()
    [[0.0, 1.0, 0.0], [2.0, 3.0, 2.0], [0.0, 1.0, 0.0]]
    """
    a = np.asarray(paper, np.float32)
    if a.ndim not in (2, 3) or a.shape[0] < 1 or a.shape[1] < 1:
        raise ParamError(f"paper must be (h, w) or (h, w, C), got shape {a.shape}")
    h, w = _check_shape(shape)
    if mode not in PAPER_FITS:
        raise ParamError(f"mode must be one of {', '.join(PAPER_FITS)}, got {mode!r}")
    if not (math.isfinite(scale) and scale > 0):
        raise ParamError(f"scale must be a positive finite number, got {scale!r}")
    if mode == "tile" and scale != 1.0:
        th, tw = max(1, round(a.shape[0] * scale)), max(1, round(a.shape[1] * scale))
        if (th, tw) != a.shape[:2]:
            interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
            a = cv2.resize(a, (tw, th), interpolation=interp).reshape((th, tw) + a.shape[2:])
    if a.shape[:2] == (h, w):
        return a
    if mode == "tile":
        rows = np.arange(h) % a.shape[0]
        cols = np.arange(w) % a.shape[1]
        return np.ascontiguousarray(a[rows][:, cols])
    interp = cv2.INTER_AREA if (h < a.shape[0] and w < a.shape[1]) else cv2.INTER_LINEAR
    out = cv2.resize(a, (w, h), interpolation=interp)
    return out.reshape((h, w) + a.shape[2:]).astype(np.float32, copy=False)
