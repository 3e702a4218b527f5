"""Pencil rendering: tonal art maps, direction-following hatching and paper (seed §4.1).

After Lake et al. 2000 (hatching textures chosen by ``L·N`` quantised into
intervals, textures projected through the screen, Fig. 25–28) and Lee et al.
2006 (stroke accumulation, eq 16; the square-root adjustment of the decision
parameter; three rotated textures blended so strokes follow the surface,
Fig. 32; pencil–paper interaction through a paper normal map, eq 17; paper
blended over the background, Fig. 34).

* :func:`tonal_art_map` builds the hatching textures: random strokes are
  added to a white texture until each level's target tone is reached;
  every level starts from the previous one (so strokes of light levels
  persist in dark ones and the levels are pixel-wise monotonic), the darkest
  ``cross_levels`` add perpendicular strokes (cross-hatching), and each
  stroke darkens by eq 16, ``c't = c_t - α_b c_a`` with ``c_a = c_t (1 - c_s)``,
  so overlapping strokes darken less and less. Textures tile.
* :func:`pencil_levels` turns a tone (``N·L`` or luminance, 1 = lit) into a
  level: ``sqrt`` adjustment, then quantisation into equal intervals (or a
  blend of the two nearest levels).
* :func:`hatching` samples the map with texture coordinates projected
  through the screen (Lake's projection) and rotated: ``directions``
  copies at angles ``kπ/K`` blended per pixel by how close each is to the
  desired stroke direction (:func:`hatch_angles`: along the screen-space
  normal, across it, along the principal curvature direction, or fixed).
* :func:`pencil_paper` (seeded procedural height), :func:`pencil_paper_normals`,
  :func:`pencil_paper_interaction` (eq 17) and :func:`pencil_composite`.
* :func:`pencil_drawing` chains them all, as the Pencil node does, with one
  option object per step (:mod:`npr_comp.ops.pencil_options`:
  :class:`TonalArtMap`, :class:`Hatching`, :class:`PencilPaper`,
  :class:`PencilComposite`; :func:`pencil_options` builds them from the
  node's knob names).

Tones are linear in [0, 1], 1 = white paper, 0 = solid graphite.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import cv2
import numpy as np

from ..errors import ParamError
from .anchor import (SurfaceFrame, TextureLayer, gather_rows, layer_blend, sample_tiled, screen_layer,
                     surface_layers)
from .pencil_options import (HATCH_ANCHORS, HATCH_DIRECTIONS, PAPER_INTERACTIONS, Hatching, PencilComposite, PencilPaper,
                             TonalArtMap, pencil_options)

__all__ = [
    "HATCH_ANCHORS",
    "HATCH_DIRECTIONS",
    "PAPER_INTERACTIONS",
    "pencil_drawing",
    "TonalArtMap",
    "Hatching",
    "PencilPaper",
    "PencilComposite",
    "pencil_options",
    "accumulate_stroke",
    "tonal_art_map",
    "pencil_levels",
    "hatch_angles",
    "hatching",
    "hatching_layers",
    "pencil_paper",
    "pencil_paper_normals",
    "pencil_paper_interaction",
    "pencil_composite",
]


def _seq(seed: int, *more: int) -> np.random.SeedSequence:
    if seed < 0:
        raise ParamError(f"seed must be >= 0, got {seed}")
    return np.random.SeedSequence([int(seed), *[int(m) for m in more]])


# ---------------------------------------------------------------------------
# tonal art map
# ---------------------------------------------------------------------------
def accumulate_stroke(c_t: np.ndarray, c_s: np.ndarray, *, alpha_b: float = 0.35) -> np.ndarray:
    """One stroke drawn over a texture (seed eq 16): ``c't = c_t - α_b c_a``, ``c_a = c_t (1 - c_s)``.

    ``c_a`` is the most darkness the stroke can add; since it is
    proportional to the current colour, each further stroke over the same
    place darkens less.

    Parameters
    ----------
    c_t : ndarray
        Current texture colour in [0, 1], any shape (a texture ``(S, S)``,
        or a scalar), any float dtype.
    c_s : ndarray
        Stroke colour in [0, 1] (1 where there is no stroke), float,
        broadcastable to ``c_t``'s shape.
    alpha_b : float
        ``α_b``, in [0, 1].

    Returns
    -------
    ndarray
        float32, the broadcast shape of ``c_t`` and ``c_s``, in [0, 1].

    Examples
    --------
    >>> c = np.float32(1.0)
    >>> for _ in range(3):
    ...     c = accumulate_stroke(c, np.float32(0.2), alpha_b=0.5); print(round(float(c), 4))
    0.6
    0.36
    0.216
    """
    if not 0 <= alpha_b <= 1:
        raise ParamError(f"alpha_b must be in [0, 1], got {alpha_b}")
    c_t = np.asarray(c_t, np.float32)
    c_a = c_t * (np.float32(1.0) - np.asarray(c_s, np.float32))
    return (c_t - np.float32(alpha_b) * c_a).astype(np.float32)


def _stroke_log_factors(size: int, rng: np.random.Generator, count: int, *, length: float, width: float,
                        alpha_b: float, darkness: float, vertical: np.ndarray,
                        jitter: float) -> tuple[np.ndarray, np.ndarray]:
    """Pixel indices and log(1 - α_b (1 - c_s)) of ``count`` random strokes on a torus of ``size``."""
    lengths = length * rng.uniform(0.6, 1.2, count)
    ang = np.radians(rng.normal(0.0, jitter, count))
    curve = rng.normal(0.0, 0.4, count)  # sagitta, pixels
    press = darkness * rng.uniform(0.6, 1.0, count)
    # stratified across the strokes (even spacing between parallel strokes), uniform along them
    across = (rng.permutation(count) + rng.uniform(0.15, 0.85, count)) * (size / count)
    along = rng.uniform(0, size, count)
    cx = np.where(vertical, across, along)
    cy = np.where(vertical, along, across)
    half = 0.5 * float(lengths.max()) + 2
    side = math.ceil(half * abs(math.sin(math.radians(3 * jitter)))) + math.ceil(width) + 4
    pu = np.arange(-math.ceil(half), math.ceil(half) + 1)
    pv = np.arange(-side, side + 1)
    gv, gu = np.meshgrid(pv, pu, indexing="ij")  # (pv, pu): long axis along u
    # horizontal strokes span u = x; vertical ones u = y
    ix = np.floor(cx).astype(np.int64)
    iy = np.floor(cy).astype(np.int64)
    px = np.where(vertical[:, None, None], gv[None], gu[None]) + ix[:, None, None]
    py = np.where(vertical[:, None, None], gu[None], gv[None]) + iy[:, None, None]
    dx = px + 0.5 - cx[:, None, None]
    dy = py + 0.5 - cy[:, None, None]
    a = ang + np.where(vertical, np.pi / 2, 0.0)
    ca, sa = np.cos(a)[:, None, None], np.sin(a)[:, None, None]
    u = dx * ca + dy * sa
    v = -dx * sa + dy * ca
    hl = (0.5 * lengths)[:, None, None]
    tau = np.clip(u / hl, -1.0, 1.0)
    v = v - curve[:, None, None] * (1 - tau * tau)  # bowed stroke
    taper = np.clip(1.4 * (1 - tau * tau) ** 0.5, 0, 1) * (np.abs(u) <= hl + 0.5)
    cov = np.clip(0.5 * width + 0.5 - np.abs(v), 0.0, 1.0) * taper * press[:, None, None]
    keep = cov > 1e-3
    idx = (py % size) * size + (px % size)
    return idx[keep], np.log1p(-alpha_b * cov[keep])


@lru_cache(maxsize=8)
def _tam(levels: int, size: int, seed: int, length: float, width: float, alpha_b: float, darkness: float,
         darkest: float, cross_levels: int, jitter: float) -> np.ndarray:
    out = np.empty((levels, size, size), np.float32)
    logt = np.zeros(size * size, np.float64)
    out[0] = 1.0
    area = length * 0.9 * width * 0.75
    for lev in range(1, levels):
        target = 1.0 - (1.0 - darkest) * lev / (levels - 1)
        rng = np.random.default_rng(_seq(seed, 0x7A3, lev))
        cross = lev >= levels - cross_levels
        for _ in range(200):
            mean = float(np.exp(logt).mean())
            if mean <= target:
                break
            # strokes needed if each removes about alpha*darkness*area/size^2 of the current tone
            need = math.log(mean / target) * size * size / max(1e-6, alpha_b * darkness * 0.8 * area)
            count = int(min(4000, max(8, 0.6 * need)))
            vertical = (rng.random(count) < 0.5) if cross else np.zeros(count, bool)
            idx, lf = _stroke_log_factors(size, rng, count, length=length, width=width, alpha_b=alpha_b,
                                          darkness=darkness, vertical=vertical, jitter=jitter)
            logt += np.bincount(idx, weights=lf, minlength=size * size)
        out[lev] = np.exp(logt).reshape(size, size)
    out.setflags(write=False)
    return out


def tonal_art_map(*, levels: int = 7, size: int = 256, seed: int = 0, stroke_length: float = 40.0,
                  stroke_width: float = 1.2, alpha_b: float = 0.7, stroke_color: float = 0.2,
                  darkest: float = 0.2, cross_levels: int = 2, jitter: float = 4.0) -> np.ndarray:
    """Hatching textures of increasing darkness (a tonal art map; seed §4.1, Fig. 25–26, eq 16).

    Level 0 is pure white; level ``l`` reaches the mean tone
    ``1 - (1 - darkest) l / (levels - 1)`` by adding random, slightly bowed,
    tapered strokes (near-horizontal; the darkest ``cross_levels`` levels add
    near-vertical ones too: cross-hatching) to the previous level, each
    applied with :func:`accumulate_stroke`. The textures wrap around
    (strokes crossing an edge continue on the opposite one). Results are
    cached per parameter set (read-only arrays).

    Parameters
    ----------
    levels : int
        Number of levels, 2..32.
    size : int
        Texture size in texels, 16..2048.
    seed : int
        Randomness (>= 0).
    stroke_length, stroke_width : float
        Mean stroke length and thickness, texels.
    alpha_b : float
        Eq 16's ``α_b``, in (0, 1].
    stroke_color : float
        Pencil colour ``c_s`` at full pressure, in [0, 1).
    darkest : float
        Target mean tone of the last level, in (0, 1).
    cross_levels : int
        Darkest levels with cross-hatching, >= 0.
    jitter : float
        Standard deviation of the stroke angles, degrees.

    Returns
    -------
    ndarray
        ``(levels, size, size)`` float32 in [0, 1], non-increasing from level
        to level at every texel.

    Examples
    --------
    >>> tam = tonal_art_map(levels=4, size=64, stroke_length=16)
    >>> tam.shape, [round(float(t.mean()), 1) for t in tam]
    ((4, 64, 64), [1.0, 0.7, 0.5, 0.2])
    >>> bool((np.diff(tam, axis=0) <= 0).all())
    True
    """
    if not (int(levels) == levels and 2 <= levels <= 32):
        raise ParamError(f"levels must be an integer in [2, 32], got {levels}")
    if not (int(size) == size and 16 <= size <= 2048):
        raise ParamError(f"size must be an integer in [16, 2048] texels, got {size}")
    if not (2 <= stroke_length <= size):
        raise ParamError(f"stroke_length must be in [2, size={size}] texels, got {stroke_length}")
    if not 0.25 <= stroke_width <= 16:
        raise ParamError(f"stroke_width must be in [0.25, 16] texels, got {stroke_width}")
    if not 0 < alpha_b <= 1:
        raise ParamError(f"alpha_b must be in (0, 1], got {alpha_b}")
    if not 0 <= stroke_color < 1:
        raise ParamError(f"stroke_color must be in [0, 1), got {stroke_color}")
    if not 0 < darkest < 1:
        raise ParamError(f"darkest must be in (0, 1), got {darkest}")
    if not (int(cross_levels) == cross_levels and 0 <= cross_levels < levels):
        raise ParamError(f"cross_levels must be an integer in [0, levels), got {cross_levels}")
    if not 0 <= jitter <= 45:
        raise ParamError(f"jitter must be in [0, 45] degrees, got {jitter}")
    if seed < 0:
        raise ParamError(f"seed must be >= 0, got {seed}")
    return _tam(int(levels), int(size), int(seed), float(stroke_length), float(stroke_width), float(alpha_b),
                float(1.0 - stroke_color), float(darkest), int(cross_levels), float(jitter))


def pencil_levels(tone: np.ndarray, levels: int, *, sqrt_adjust: bool = True,
                  quantize: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Which tonal-art-map level each pixel uses (seed §4.1: Lake's intervals, Lee's square root).

    The decision parameter ``t`` (``N·L`` or luminance, 1 = lit; clipped to
    [0, 1], NaN = 1) is adjusted to ``sqrt(t)`` (more levels for the bright
    range, where pencil drawings put their variation), then either quantised
    into ``levels`` equal intervals, ``floor((1 - t) levels)``, or
    positioned continuously at ``(1 - t)(levels - 1)`` for a blend of the two
    nearest levels.

    Parameters
    ----------
    tone : ndarray
        ``(H, W)`` float32 decision parameter in [0, 1] (any shape works).
    levels : int
        Number of levels (>= 2).
    sqrt_adjust : bool
        Apply the square root.
    quantize : bool
        Hard intervals (True) or blended neighbours (False).

    Returns
    -------
    lo : ndarray
        ``(H, W)`` int32 level index.
    frac : ndarray
        ``(H, W)`` float32 weight of level ``lo + 1`` (0 when quantised).

    Examples
    --------
    >>> lo, frac = pencil_levels(np.array([[1.0, 0.81, 0.25, 0.0]]), 5)
    >>> lo.tolist(), frac.tolist()
    ([[0, 0, 2, 4]], [[0.0, 0.0, 0.0, 0.0]])
    """
    if not (int(levels) == levels and levels >= 2):
        raise ParamError(f"levels must be an integer >= 2, got {levels}")
    t = np.clip(np.nan_to_num(np.asarray(tone, np.float32), nan=1.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
    if sqrt_adjust:
        t = np.sqrt(t)
    if quantize:
        lo = np.minimum(np.floor((1.0 - t) * levels), levels - 1).astype(np.int32)
        return lo, np.zeros(t.shape, np.float32)
    x = (1.0 - t) * np.float32(levels - 1)
    lo = np.minimum(np.floor(x), levels - 2).astype(np.int32)
    return lo, (x - lo).astype(np.float32)


def hatch_angles(normals: np.ndarray | None, shape: Sequence[int] | None = None, *, mode: str = "curvature",
                 angle: float = 0.0, sigma: float = 2.0) -> np.ndarray:
    """Per-pixel stroke directions for hatching (seed §4.1, Fig. 32: strokes follow the form).

    ``screen``: the fixed ``angle`` everywhere (Lake's screen projection).
    ``normal``: along the screen-space projection of the normal ``(n_x, n_y)``.
    ``tangent``: across it (parallel to the silhouettes).
    ``curvature``: along the direction in which the normal changes fastest
    (the dominant eigenvector of the structure tensor of the normal map,
    smoothed with ``sigma``; the image-space stand-in for Lee's per-vertex
    principal curvature directions), falling back to ``tangent`` where that
    direction is ill-defined (planes, umbilics). ``angle`` is added in every
    mode. Pixels with invalid normals get ``angle``.

    Parameters
    ----------
    normals : ndarray or None
        ``(H, W, 3)`` float32 camera-space normals (x right, y up); None for ``screen``.
    shape : tuple of int, optional
        ``(H, W)`` when ``normals`` is None.
    mode : str
        One of :data:`HATCH_DIRECTIONS`.
    angle : float
        Offset in degrees, counter-clockwise on screen.
    sigma : float
        Smoothing of the structure tensor, pixels (``curvature``).

    Returns
    -------
    ndarray
        ``(H, W)`` float32 radians, counter-clockwise on screen from +x,
        modulo π (strokes have no direction).

    Examples
    --------
    >>> n = np.zeros((1, 2, 3), np.float32); n[0, 0] = (1, 0, 0); n[0, 1] = (0, 1, 0)
    >>> np.degrees(hatch_angles(n, mode="normal")).round(3).tolist()
    [[0.0, 90.0]]
    """
    if mode not in HATCH_DIRECTIONS:
        raise ParamError(f"mode must be one of {', '.join(HATCH_DIRECTIONS)}, got {mode!r}")
    off = math.radians(angle)
    if normals is None:
        if mode != "screen" or shape is None:
            raise ParamError(f"hatch direction '{mode}' needs normals")
        return np.full((int(shape[0]), int(shape[1])), off % math.pi, np.float32)
    n = np.asarray(normals, np.float32)
    if n.ndim != 3 or n.shape[2] != 3:
        raise ParamError(f"normals must be (H, W, 3), got shape {n.shape}")
    nx, ny, nz = (np.ascontiguousarray(n[..., k]) for k in range(3))
    ok = np.isfinite(nx) & np.isfinite(ny) & np.isfinite(nz) & (np.abs(nx) < 1e15) & (np.abs(ny) < 1e15) & (np.abs(nz) < 1e15)
    if not ok.all():
        nx, ny, nz = (np.where(ok, c, np.float32(0.0)) for c in (nx, ny, nz))
    h, w = nx.shape
    if mode == "screen":
        return np.full((h, w), off % math.pi, np.float32)
    p2 = cv2.add(cv2.multiply(nx, nx), cv2.multiply(ny, ny))
    valid = (p2 > np.float32(1e-12)) | (np.abs(nz) > np.float32(1e-6))
    # directions as doubled-angle unit vectors (c2, s2) = (cos 2φ, sin 2φ): no trigonometry until the end
    inv = np.zeros_like(p2)
    np.divide(1.0, p2, out=inv, where=p2 > np.float32(1e-12))
    c2 = cv2.multiply(cv2.subtract(cv2.multiply(nx, nx), cv2.multiply(ny, ny)), inv)  # normal direction
    s2 = cv2.multiply(cv2.multiply(nx, ny), inv, scale=2.0)
    if mode in ("tangent", "curvature"):
        c2, s2 = -c2, -s2  # +90°
    if mode == "curvature":
        jxx = np.zeros((h, w), np.float32)
        jyy = np.zeros_like(jxx)
        jxy = np.zeros_like(jxx)
        for c in (nx, ny, nz):
            gx = cv2.Sobel(c, cv2.CV_32F, 1, 0, ksize=3, scale=0.125, borderType=cv2.BORDER_REPLICATE)
            gy = cv2.Sobel(c, cv2.CV_32F, 0, 1, ksize=3, scale=-0.125, borderType=cv2.BORDER_REPLICATE)  # y up
            cv2.accumulateSquare(gx, jxx)
            cv2.accumulateSquare(gy, jyy)
            cv2.accumulateProduct(gx, gy, jxy)
        if sigma > 0:
            jxx, jyy, jxy = (cv2.GaussianBlur(a, (0, 0), sigma) for a in (jxx, jyy, jxy))
        dx = cv2.subtract(jxx, jyy)  # doubled angle of the dominant eigenvector: (jxx - jyy, 2 jxy)
        dy = np.multiply(jxy, np.float32(2.0))  # not cv2.multiply(jxy, 2.0): a 1x1 array against a scalar gives 4x1
        mag = cv2.magnitude(dx, dy)
        tr = cv2.add(jxx, jyy)
        coh = np.zeros_like(tr)
        np.divide(mag, tr, out=coh, where=tr > np.float32(1e-12))
        coh = np.clip(coh, 0, 1) ** 2  # coherence: 1 for one clear direction, 0 when isotropic
        invm = np.zeros_like(mag)
        np.divide(coh, mag, out=invm, where=mag > np.float32(1e-20))
        one_minus = 1 - coh
        c2 = dx * invm + one_minus * c2
        s2 = dy * invm + one_minus * s2
    phi = cv2.phase(c2, s2) * np.float32(0.5)  # [0, π)
    phi = np.where(valid, phi + np.float32(off), np.float32(off))
    return (phi - np.float32(math.pi) * np.floor(phi * np.float32(1 / math.pi))).astype(np.float32)


def hatching(tone: np.ndarray, angles: np.ndarray | float, tam: np.ndarray, *, scale: float = 1.0,
             directions: int = 3, sqrt_adjust: bool = True, quantize: bool = False,
             origin: Sequence[float] = (0.0, 0.0)) -> np.ndarray:
    """Hatch a tone image with a tonal art map, strokes following ``angles`` (seed §4.1, Fig. 27, 32).

    Texture coordinates are the screen coordinates (Lake's projection
    through the viewpoint; the hatching stays put on screen when objects
    move), divided by ``scale`` and rotated to ``directions`` angles
    ``kπ/K``; each pixel blends the rotated copies with weights that fall
    linearly to 0 at the neighbouring angles, a partition of unity around
    its own direction (the seed's blend of three rotated textures).
    Levels come from :func:`pencil_levels`.

    Parameters
    ----------
    tone : ndarray
        ``(H, W)`` float32 decision parameter in [0, 1] (1 = lit).
    angles : ndarray or float
        ``(H, W)`` float32 stroke directions in radians (see :func:`hatch_angles`), or one angle.
    tam : ndarray
        ``(L, S, S)`` float32 tonal art map in [0, 1] (:func:`tonal_art_map`).
    scale : float
        Screen pixels per texel, > 0.
    directions : int
        Number of rotated copies ``K``, 1..8.
    sqrt_adjust, quantize : bool
        See :func:`pencil_levels`.
    origin : tuple of float
        Screen position of the texture origin, pixels ``(x, y)``.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 tone in [0, 1].

    Examples
    --------
    >>> tam = tonal_art_map(levels=4, size=64, stroke_length=16)
    >>> t = np.tile(np.linspace(1, 0, 64, dtype=np.float32), (32, 1))
    >>> out = hatching(t, 0.0, tam)
    >>> out.shape, bool(out[:, :4].mean() > out[:, -4:].mean())
    ((32, 64), True)
    """
    tone = np.asarray(tone)
    if tone.ndim != 2:
        raise ParamError(f"tone must be (H, W), got shape {tone.shape}")
    if not scale > 0:
        raise ParamError(f"scale must be > 0, got {scale}")
    h, w = tone.shape  # the map and directions are checked by hatching_layers
    phi = np.broadcast_to(np.asarray(angles, np.float32), (h, w))
    if np.ndim(angles) == 0:
        phi = np.full((h, w), float(angles), np.float32)
    gx, gy = _screen_grid(h, w, float(origin[0]), float(origin[1]), float(scale))
    return hatching_layers(tone, [screen_layer(gx, gy, phi)], tam, directions=directions,
                           sqrt_adjust=sqrt_adjust, quantize=quantize)


def hatching_layers(tone: np.ndarray, layers: Sequence[TextureLayer], tam: np.ndarray, *, directions: int = 3,
                    sqrt_adjust: bool = True, quantize: bool = False) -> np.ndarray:
    """Hatch a tone image through texture layers: :func:`hatching` with coordinates of any origin.

    Each layer (:class:`~npr_comp.ops.anchor.TextureLayer`: the screen projection of
    :func:`hatching`, or the surface-anchored projections of
    :func:`~npr_comp.ops.anchor.surface_layers`) is hatched with its own coordinates and
    stroke angles, its ``directions`` rotated copies blended as in :func:`hatching`, and the
    layers are blended by their weights, around the levels' mean tones so that the
    strokes keep their contrast (:func:`~npr_comp.ops.anchor.layer_blend`).

    Parameters
    ----------
    tone : ndarray
        ``(H, W)`` float32 decision parameter in [0, 1] (1 = lit).
    layers : sequence of TextureLayer
        Texture coordinates (texels), stroke angles in each layer's texture frame and weights.
    tam : ndarray
        ``(L, S, S)`` float32 tonal art map in [0, 1].
    directions : int
        Number of rotated copies ``K``, 1..8.
    sqrt_adjust, quantize : bool
        See :func:`pencil_levels`.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 tone in [0, 1].
    """
    tone = np.asarray(tone)
    if tone.ndim != 2:
        raise ParamError(f"tone must be (H, W), got shape {tone.shape}")
    tam = np.asarray(tam, np.float32)
    if tam.ndim != 3 or tam.shape[1] != tam.shape[2]:
        raise ParamError(f"tam must be (L, S, S), got shape {tam.shape}")
    if not (int(directions) == directions and 1 <= directions <= 8):
        raise ParamError(f"directions must be an integer in [1, 8], got {directions}")
    if not layers:
        raise ParamError("hatching_layers needs at least one texture layer")
    h, w = tone.shape
    for layer in layers:
        if layer.u.shape != (h, w):
            raise ParamError(f"texture layer coordinates must be (H, W) like the tone {(h, w)}, got {layer.u.shape}")
    nlev = tam.shape[0]
    lo, frac = pencil_levels(tone, nlev, sqrt_adjust=sqrt_adjust, quantize=quantize)
    atlas = _atlas(tam)  # (S+1, S+1, C) uint8, levels in channels, one wrapped texel of padding
    ch = atlas.shape[2]
    base = (np.arange(h * w, dtype=np.int64) * ch).reshape(h, w)
    i_lo = base + lo
    i_hi = base + np.minimum(lo + 1, nlev - 1)
    out = [_hatch_layer(layer, atlas, tam.shape[1], i_lo, i_hi, frac, int(directions), quantize)
           for layer in layers]
    if len(layers) == 1:
        return layer_blend(out, layers)
    # several layers: blended around the levels' mean tones, so the strokes keep their contrast where two
    # levels of detail or projections weigh half each
    means = tam.reshape(nlev, -1).mean(axis=1).astype(np.float32)
    mu = means[lo] if quantize else means[lo] + (means[np.minimum(lo + 1, nlev - 1)] - means[lo]) * frac
    return np.clip(layer_blend(out, layers, mu), 0.0, 1.0).astype(np.float32)


def _hatch_layer(layer: TextureLayer, atlas: np.ndarray, size: int, i_lo: np.ndarray, i_hi: np.ndarray,
                 frac: np.ndarray, k_n: int, quantize: bool) -> np.ndarray:
    """One layer of :func:`hatching_layers`: its ``k_n`` rotated copies blended around its stroke angle.

    A weighted layer is hatched only where its weight is not 0 (the pixels gathered into one row).
    """
    h, w = layer.u.shape
    if layer.weight is not None:
        sel = np.flatnonzero(layer.weight)
        if len(sel) < 0.9 * h * w:
            ch = atlas.shape[2]
            n = len(sel)
            out = np.zeros(h * w, np.float32)
            if n:
                u, v, c2, s2, lo, hi, fr = gather_rows(sel, layer.u, layer.v, layer.cos2, layer.sin2, i_lo, i_hi, frac)
                base = (np.arange(lo.size, dtype=np.int64) * ch).reshape(lo.shape)
                out[sel] = _hatch_grid(TextureLayer(u, v, c2, s2, None), atlas, size, base + lo % ch,
                                       base + hi % ch, fr, k_n, quantize).reshape(-1)[:n]
            return out.reshape(h, w)
    return _hatch_grid(layer, atlas, size, i_lo, i_hi, frac, k_n, quantize)


def _hatch_grid(layer: TextureLayer, atlas: np.ndarray, size: int, i_lo: np.ndarray, i_hi: np.ndarray,
                frac: np.ndarray, k_n: int, quantize: bool) -> np.ndarray:
    """The rotated copies of one layer over its whole grid (``i_lo``/``i_hi``: flat indices into the samples)."""
    cos2, sin2, gx, gy = layer.cos2, layer.sin2, layer.u, layer.v
    h, w = gx.shape
    floor_w = math.cos(2 * math.pi / k_n)
    out = np.zeros((h, w), np.float32)
    wsum = np.zeros((h, w), np.float32)
    inv_s = np.float32(1.0 / size)
    for k in range(k_n):
        a = k * math.pi / k_n
        if k_n == 1:
            wk = np.ones((h, w), np.float32)
        else:
            # cos 2(φ - a) - cos(2π/K): > 0 only within one spacing of a; the sum is normalised below
            wk = cv2.addWeighted(cos2, math.cos(2 * a), sin2, math.sin(2 * a), -floor_w)
            np.maximum(wk, 0, out=wk)
            if not wk.any():
                continue
        # texture axis u along the stroke direction a (the map's strokes are horizontal), rows down
        ca, sa = math.cos(a), math.sin(a)
        u = cv2.addWeighted(gx, ca, gy, sa, 0.0)
        v = cv2.addWeighted(gx, sa, gy, -ca, 0.0)
        u -= np.floor(u * inv_s) * np.float32(size)
        v -= np.floor(v * inv_s) * np.float32(size)
        samp = cv2.remap(atlas, u, v, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        flat = samp.reshape(-1)
        t_lo = np.take(flat, i_lo).astype(np.float32)
        if quantize:
            tk = t_lo
        else:
            t_hi = np.take(flat, i_hi).astype(np.float32)
            tk = t_lo + (t_hi - t_lo) * frac
        out += wk * tk
        wsum += wk
    out *= np.float32(1.0 / 255.0)
    return np.clip(out / np.maximum(wsum, np.float32(1e-6)), 0.0, 1.0).astype(np.float32)


@lru_cache(maxsize=8)
def _screen_grid(h: int, w: int, ox: float, oy: float, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Screen texture coordinates (x right, y up) in texels."""
    xs = (np.arange(w, dtype=np.float32) + np.float32(0.5 - ox)) / np.float32(scale)
    ys = -(np.arange(h, dtype=np.float32) + np.float32(0.5 - oy)) / np.float32(scale)
    gx, gy = np.meshgrid(xs, ys)
    gx.setflags(write=False)
    gy.setflags(write=False)
    return gx, gy


_ATLAS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _atlas(tam: np.ndarray) -> np.ndarray:
    """The map as an ``(S+1, S+1, C)`` uint8 texture (C = levels rounded up to 4), wrapped by one texel.

    Remapping with in-range coordinates and a replicated border is several
    times faster than OpenCV's wrapped border; 8 bits are plenty for tones.
    """
    hit = _ATLAS.get(id(tam))
    if hit is not None and hit[0] is tam:
        return hit[1]
    nlev = tam.shape[0]
    ch = max(4, -(-nlev // 4) * 4)
    a = np.zeros(tam.shape[1:] + (ch,), np.uint8)
    a[..., :nlev] = np.clip(np.rint(np.moveaxis(tam, 0, -1) * 255), 0, 255).astype(np.uint8)
    a = np.concatenate([a, a[:1]], axis=0)
    a = np.ascontiguousarray(np.concatenate([a, a[:, :1]], axis=1))
    if len(_ATLAS) > 8:
        _ATLAS.clear()
    _ATLAS[id(tam)] = (tam, a)
    return a


# ---------------------------------------------------------------------------
# paper
# ---------------------------------------------------------------------------
@lru_cache(maxsize=4)
def _paper(h: int, w: int, seed: int, scale: float, fibres: float) -> np.ndarray:
    rng = np.random.default_rng(_seq(seed, 0xA9E))
    acc = np.zeros((h, w), np.float32)
    amp, total = 1.0, 0.0
    for octave in range(5):
        cell = max(1.0, scale * 1.5 * 2 ** octave)
        gh, gw = int(h / cell) + 3, int(w / cell) + 3
        g = rng.random((gh, gw), dtype=np.float32)
        up = cv2.resize(g, (int(gw * cell), int(gh * cell)), interpolation=cv2.INTER_CUBIC)
        acc += np.float32(amp) * up[:h, :w]
        total += amp
        amp *= 0.55
    acc /= np.float32(total)
    if fibres > 0:
        for ang in (0.3, -0.5, 1.2):
            cell_l, cell_s = 18.0 * scale, 1.5 * scale
            g = rng.random((int(h / cell_s) + 8, int(w / cell_l) + 8), dtype=np.float32)
            up = cv2.resize(g, (int(g.shape[1] * cell_l), int(g.shape[0] * cell_s)), interpolation=cv2.INTER_CUBIC)
            m = cv2.getRotationMatrix2D((w / 2, h / 2), math.degrees(ang) * 10 % 180, 1.0)
            rot = cv2.warpAffine(up, m, (w, h), borderMode=cv2.BORDER_REFLECT)
            acc += np.float32(fibres / 3) * (rot - np.float32(0.5))
    lo, hi = np.percentile(acc, [1, 99])
    out = np.clip((acc - lo) / max(hi - lo, 1e-6), 0.0, 1.0).astype(np.float32)
    out.setflags(write=False)
    return out


def pencil_paper(shape: Sequence[int], *, seed: int = 0, scale: float = 1.0, fibres: float = 0.5) -> np.ndarray:
    """A procedural paper height map (seed §4.1, Fig. 25b, 33): grain plus fibres, seeded.

    Five octaves of cubic value noise (cells of ``1.5 scale`` pixels and up)
    for the grain, plus long thin noise streaks at a few angles for fibres,
    normalised to [0, 1] (1st–99th percentile). Frame-independent; cached.

    Parameters
    ----------
    shape : tuple of int
        ``(H, W)``.
    seed : int
        Randomness (>= 0).
    scale : float
        Grain size multiplier, > 0.
    fibres : float
        Weight of the fibre streaks, >= 0.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 heights in [0, 1] (read-only).

    Examples
    --------
    >>> p = pencil_paper((32, 48), seed=1)
    >>> p.shape, float(p.min()), float(p.max()), bool(np.array_equal(p, pencil_paper((32, 48), seed=1)))
    ((32, 48), 0.0, 1.0, True)
    """
    h, w = int(shape[0]), int(shape[1])
    if h < 1 or w < 1:
        raise ParamError(f"shape must be at least 1x1, got {(h, w)}")
    if not scale > 0:
        raise ParamError(f"scale must be > 0, got {scale}")
    if not fibres >= 0:
        raise ParamError(f"fibres must be >= 0, got {fibres}")
    if seed < 0:
        raise ParamError(f"seed must be >= 0, got {seed}")
    return _paper(h, w, int(seed), float(scale), float(fibres))


def pencil_paper_normals(height: np.ndarray, *, strength: float = 1.0) -> np.ndarray:
    """Normal map of a paper height map (seed §4.1: "a normal map is precomputed of it").

    ``n = normalize(-s ∂h/∂x, -s ∂h/∂y, 1)`` with x right, y up (screen),
    Sobel derivatives in height units per pixel.

    Parameters
    ----------
    height : ndarray
        ``(H, W)`` float32 heights (e.g. :func:`pencil_paper`, in [0, 1]; NaN is 0).
    strength : float
        ``s``, bump strength, >= 0.

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32 unit normals.

    Examples
    --------
    >>> h = np.tile(np.arange(5, dtype=np.float32), (3, 1))  # rising to the right
    >>> pencil_paper_normals(h, strength=1.0)[1, 2].astype(float).round(4).tolist()
    [-0.7071, 0.0, 0.7071]
    """
    hgt = np.asarray(height, np.float32)
    if hgt.ndim != 2:
        raise ParamError(f"height must be (H, W), got shape {hgt.shape}")
    if not strength >= 0:
        raise ParamError(f"strength must be >= 0, got {strength}")
    hgt = np.nan_to_num(hgt)
    gx = cv2.Sobel(hgt, cv2.CV_32F, 1, 0, ksize=3, scale=0.125, borderType=cv2.BORDER_REPLICATE)
    gy = -cv2.Sobel(hgt, cv2.CV_32F, 0, 1, ksize=3, scale=0.125, borderType=cv2.BORDER_REPLICATE)
    n = np.stack([-strength * gx, -strength * gy, np.ones_like(gx)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return n.astype(np.float32)


def pencil_paper_interaction(tone: np.ndarray, angles: np.ndarray | float, normals: np.ndarray, *,
                             alpha: float = 0.3, graphite_only: bool = True) -> np.ndarray:
    """Pencil–paper interaction (seed eq 17): ``c't = c_t + α_p (d·n)``.

    ``d = (cos φ, sin φ, 0)`` is the stroke direction (screen, y up) and
    ``n`` the paper normal: where the paper faces along the stroke the tone
    brightens, where it faces against it, darkens. With ``graphite_only``
    the term is scaled by the graphite present, ``(1 - c_t)``, so blank paper
    keeps its own shade (the paper is blended separately, Fig. 34).

    Parameters
    ----------
    tone : ndarray
        ``(H, W)`` float32 hatching tone ``c_t`` in [0, 1].
    angles : ndarray or float
        ``(H, W)`` float32 stroke directions, radians (see :func:`hatch_angles`), or one angle.
    normals : ndarray
        ``(H, W, 3)`` float32 unit paper normals (:func:`pencil_paper_normals`).
    alpha : float
        ``α_p``, >= 0.
    graphite_only : bool
        Scale by ``1 - c_t``.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 in [0, 1].

    Examples
    --------
    >>> n = np.zeros((1, 2, 3), np.float32); n[0, 0] = (0.6, 0, 0.8); n[0, 1] = (-0.6, 0, 0.8)
    >>> pencil_paper_interaction(np.full((1, 2), 0.5), 0.0, n, alpha=0.5).astype(float).round(3).tolist()
    [[0.65, 0.35]]
    """
    c = np.asarray(tone, np.float32)
    if c.ndim != 2:
        raise ParamError(f"tone must be (H, W), got shape {c.shape}")
    n = np.asarray(normals, np.float32)
    if n.shape != c.shape + (3,):
        raise ParamError(f"normals must be (H, W, 3) like the tone {c.shape}, got shape {n.shape}")
    if not alpha >= 0:
        raise ParamError(f"alpha must be >= 0, got {alpha}")
    phi = np.asarray(angles, np.float32)
    dn = np.cos(phi) * n[..., 0] + np.sin(phi) * n[..., 1]
    term = np.float32(alpha) * dn
    if graphite_only:
        term = term * (1.0 - c)
    return np.clip(c + term, 0.0, 1.0).astype(np.float32)


def pencil_composite(tone: np.ndarray, paper: np.ndarray | None = None, *, paper_color=(0.96, 0.94, 0.89),
                     pencil_color=(0.12, 0.12, 0.14), grain: float = 0.12) -> np.ndarray:
    """Graphite over paper (seed §4.1, Fig. 34): ``rgb = paper_rgb (1 - grain (1 - h)) * lerp(pencil, 1, tone)``.

    Parameters
    ----------
    tone : ndarray
        ``(H, W)`` float32 final pencil tone in [0, 1] (1 = no graphite; NaN is 1).
    paper : ndarray, optional
        ``(H, W)`` float32 paper height in [0, 1] (valleys are darker); None = flat.
    paper_color, pencil_color : sequence of 3 float
        Linear RGB.
    grain : float
        How much the paper's valleys darken it, in [0, 1].

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32 linear RGB.

    Examples
    --------
    >>> pencil_composite(np.array([[1.0, 0.0]]), paper_color=(1, 1, 1), pencil_color=(0, 0, 0)).tolist()
    [[[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]]
    """
    c = np.clip(np.nan_to_num(np.asarray(tone, np.float32), nan=1.0), 0.0, 1.0)
    if c.ndim != 2:
        raise ParamError(f"tone must be (H, W), got shape {c.shape}")
    if not 0 <= grain <= 1:
        raise ParamError(f"grain must be in [0, 1], got {grain}")
    pc = np.asarray(paper_color, np.float32).reshape(-1)[:3]
    gc = np.asarray(pencil_color, np.float32).reshape(-1)[:3]
    shade = np.ones_like(c) if paper is None else 1.0 - np.float32(grain) * (1.0 - np.asarray(paper, np.float32))
    mix = gc[None, None, :] + (1.0 - gc)[None, None, :] * c[..., None]
    return (pc[None, None, :] * shade[..., None] * mix).astype(np.float32)


def pencil_drawing(tone: np.ndarray, tam: TonalArtMap = TonalArtMap(), hatch: Hatching = Hatching(),
                   paper_style: PencilPaper = PencilPaper(), composite: PencilComposite = PencilComposite(), *,
                   normals: np.ndarray | None = None, valid: np.ndarray | None = None,
                   paper: np.ndarray | None = None, seed: int = 0,
                   surface: SurfaceFrame | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A whole pencil drawing from a tone image (seed §4.1, eq 16-17, Fig. 25-34), as the Pencil node draws it.

    A tonal art map (:func:`tonal_art_map`, eq 16; ``tam``) hatches the tone
    (:func:`hatching`; ``hatch``), strokes following the direction field of
    :func:`hatch_angles`; eq 17 couples the strokes with the paper's normal
    map (:func:`pencil_paper_interaction`; ``paper_style``), and the graphite
    is laid over the paper (:func:`pencil_composite`; ``composite``), which
    shows everywhere.

    Settings copied from a Pencil node (its knob names) or written for the
    former flat keywords: ``pencil_drawing(tone, *pencil_options(**flat), seed=seed)``.

    Parameters
    ----------
    tone : ndarray
        ``(H, W)`` float32 decision parameter in [0, 1] (1 = white paper), e.g.
        ``ambient + (1 - ambient) N·L``.
    tam : TonalArtMap
        The tonal art map: ``levels``, ``alpha_b``, ``stroke_length``,
        ``stroke_width``, ``cross_levels``, ``darkest``, ``texture_size``
        (``stroke_length`` is capped at ``texture_size`` and ``cross_levels``
        at ``levels - 1``).
    hatch : Hatching
        The level choice (``sqrt_adjust``, ``quantize``), the texture scale
        (``scale``) and the stroke directions (``direction``: one of
        :data:`HATCH_DIRECTIONS`, ``screen`` without normals; ``angle``, the
        offset in degrees; ``directions``, the rotated copies), as in
        :func:`hatching` and :func:`hatch_angles`, and where the textures are
        fixed (``anchor``: ``screen``, or ``surface``, which needs ``surface``;
        ``anchor_depth``), as in :func:`~npr_comp.ops.anchor.surface_layers`.
    paper_style : PencilPaper
        The procedural paper (``scale``, ``fibres``; unused when ``paper`` is
        given), the strength of its normal map (``bump``), eq 17
        (``alpha_p``; ``interaction``: ``graphite``, only where there is
        graphite, or the seed's ``literal`` form) and where its grain is fixed
        (``anchor``: ``screen``, or ``surface``, which needs ``surface``).
    composite : PencilComposite
        ``grain``, ``paper_color``, ``pencil_color`` as in :func:`pencil_composite` (linear RGB).
    normals : ndarray, optional
        ``(H, W, 3)`` camera-space normals for the form-following directions;
        None: strokes keep the screen ``hatch.angle``.
    valid : ndarray of bool, optional
        ``(H, W)`` pixels that get hatching (surfaces); elsewhere bare paper.
    paper : ndarray, optional
        ``(H, W)`` paper height in [0, 1]; None: :func:`pencil_paper` with
        ``seed``, ``paper_style.scale``, ``paper_style.fibres``.
    seed : int
        Seed of the strokes and the procedural paper.
    surface : SurfaceFrame, optional
        Positions, world normals and camera, for ``hatch.anchor == "surface"``.

    Returns
    -------
    rgb : ndarray
        ``(H, W, 3)`` float32 linear RGB.
    pencil_tone : ndarray
        ``(H, W)`` float32 final pencil tone (1 = paper), after eq 17.

    Examples
    --------
    >>> t = np.tile(np.linspace(0, 1, 16, dtype=np.float32), (16, 1))
    >>> rgb, c = pencil_drawing(t, TonalArtMap(texture_size=32, stroke_length=12), Hatching(direction="screen"))
    >>> rgb.shape, c.shape, bool(c[:, :4].mean() < c[:, -4:].mean())
    ((16, 16, 3), (16, 16), True)
    """
    t = np.asarray(tone, np.float32)
    if t.ndim != 2:
        raise ParamError(f"tone must be (H, W), got shape {t.shape}")
    h, w = t.shape
    if valid is not None:
        valid = np.asarray(valid, bool)
        if valid.shape != t.shape:
            raise ParamError(f"valid must be (H, W) like the tone {t.shape}, got shape {valid.shape}")
        t = np.where(valid, t, np.float32(1.0)).astype(np.float32)
    texture = tonal_art_map(levels=tam.levels, size=tam.texture_size, seed=seed,
                            stroke_length=min(tam.stroke_length, tam.texture_size), stroke_width=tam.stroke_width,
                            alpha_b=tam.alpha_b, darkest=tam.darkest, cross_levels=min(tam.cross_levels, tam.levels - 1))
    phi = hatch_angles(normals, (h, w), mode=hatch.direction if normals is not None else "screen", angle=hatch.angle)
    layers = None
    if "surface" in (hatch.anchor, paper_style.anchor):
        if surface is None:
            which = "anchor" if hatch.anchor == "surface" else "paper_anchor"
            raise ParamError(f"{which}=surface needs the surfaces' positions, normals and camera (a SurfaceFrame)")
        if np.shape(surface.position)[:2] != (h, w):
            raise ParamError(f"surface positions must be (H, W, 3) like the tone {(h, w)}, got "
                             f"{np.shape(surface.position)}")
        # one set of layers: the paper's are the strokes' x scale; stroke angles only for anchored strokes
        layers = surface_layers(surface, phi if hatch.anchor == "surface" else None, scale=hatch.scale,
                                anchor_depth=hatch.anchor_depth)
    if hatch.anchor == "surface":
        strokes = hatching_layers(t, layers, texture, directions=hatch.directions, sqrt_adjust=hatch.sqrt_adjust,
                                  quantize=hatch.quantize)
    else:
        strokes = hatching(t, phi, texture, scale=hatch.scale, directions=hatch.directions,
                           sqrt_adjust=hatch.sqrt_adjust, quantize=hatch.quantize)
    if valid is not None:
        strokes = np.where(valid, strokes, np.float32(1.0))
    ps = paper_style
    height = pencil_paper((h, w), seed=seed, scale=ps.scale, fibres=ps.fibres) if paper is None else paper
    if ps.anchor == "surface":
        k = np.float32(hatch.scale)  # a paper texel is one pixel at the reference depth
        on = sample_tiled(height, [TextureLayer(lay.u * k, lay.v * k, lay.cos2, lay.sin2, lay.weight) for lay in layers],
                          mirror=True, keep_contrast=True)
        height = np.where(valid, on, height).astype(np.float32) if valid is not None else on
    pn = pencil_paper_normals(height, strength=ps.bump)
    c = pencil_paper_interaction(strokes, phi, pn, alpha=ps.alpha_p, graphite_only=ps.graphite_only)
    rgb = pencil_composite(c, height, paper_color=composite.paper_color, pencil_color=composite.pencil_color,
                           grain=composite.grain)
    return rgb, c
