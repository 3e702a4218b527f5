"""Chinese ink-wash painting in image space (seed §4.2, Yuan et al. 2007, Fig. 35-40).

Yuan et al. render in three passes (Fig. 35); here each pass is an op on
G-buffer planes:

1. **Interior shading** (:func:`ink_interior`): the diffuse value
   ``C = N·L`` (eq 18) is looked up, bilinearly filtered, in a 1D *shading
   texture* holding the quantization of eq 19 (dark diffuse → light ink),
   blurred with a Gaussian (eq 20) to imitate the ink's dispersion in the
   paper (:func:`ink_shading_texture`, Fig. 36-37). A directional light per
   object id stands in for the per-object light "static relative to the
   object" (:func:`ink_diffuse`).
2. **Silhouettes** (:func:`ink_silhouettes`): ``edge = V·N`` (eq 21-22)
   looked up in a 1D *edge texture* (ink on the left, up to ``threshold``;
   white paper on the right, :func:`ink_edge_texture`), anti-aliased by
   filtering the texture over each pixel's footprint (the screen-space
   derivative of ``V·N``), then a box filter and a Gaussian remove broken
   lines (:func:`ink_smooth`, Fig. 38-39). Without usable view vectors or
   camera-space normals, :func:`ink_edge_lines` draws silhouettes from depth
   and id discontinuities instead.
3. **Composition** (:func:`ink_composite`, Fig. 40): silhouettes × interior
   × Xuan paper (see :mod:`npr_comp.ops.paper`), in a chosen ink tone.

Beyond the seed, :func:`ink_bleed` lets ink run into the paper's fibres at
stroke edges. :func:`ink_wash` chains everything.

Conventions: "values" are the seed's grey levels, 1 = no ink (white paper),
0 = full ink; ink *amounts* are ``1 - value``. Arrays are float32, (H, W) or
(H, W, 3), camera space x right, y up, +z towards the viewer.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import cv2
import numpy as np

from ..errors import ParamError
from .depth import canonical_depth
from .edges import depth_edges, id_edges, line_coverage

__all__ = [
    "EQ19_THRESHOLDS",
    "EQ19_LEVELS",
    "INK_TONES",
    "SILHOUETTE_BOUNDARIES",
    "ink_quantize",
    "ink_shading_texture",
    "ink_texture_lookup",
    "ink_diffuse",
    "ink_interior",
    "ink_edge_texture",
    "ink_view_gradient",
    "ink_silhouettes",
    "ink_edge_lines",
    "ink_smooth",
    "ink_bleed",
    "ink_composite",
    "ink_paper_terms",
    "ink_wash",
]

#: Upper bounds of the diffuse intervals of eq 19 (``C <= 0.25``, ``<= 0.55``, ``<= 0.8``, above).
EQ19_THRESHOLDS = (0.25, 0.55, 0.8)
#: The quantized values of eq 19, one per interval: dark diffuse → light ink.
EQ19_LEVELS = (1.0, 0.7, 0.4, 0.1)
#: Ink colours (linear RGB): black pine-soot ink and a brown (aged, "burnt") pine-soot ink.
INK_TONES = {"black": (0.015, 0.015, 0.02), "brown": (0.16, 0.085, 0.035)}
#: Extra silhouette sources that :func:`ink_wash` may add to the V·N lines.
SILHOUETTE_BOUNDARIES = ("none", "depth", "depth+id")

_REMAP_MAX = 32767  # cv2.remap's largest map side


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
def _plane(name: str, a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    if a.ndim != 2:
        raise ParamError(f"{name} must be (H, W), got shape {a.shape}")
    return a.astype(np.float32, copy=False)


def _vec3(name: str, a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ParamError(f"{name} must be (H, W, 3), got shape {a.shape}")
    return a.astype(np.float32, copy=False)


def _planes3(name: str, a) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An ``(H, W, 3)`` array or a sequence of three ``(H, W)`` planes, as three float32 planes (views, no copy)."""
    if isinstance(a, (list, tuple)):
        if len(a) != 3:
            raise ParamError(f"{name} must be (H, W, 3) or three (H, W) planes, got {len(a)} planes")
        ps = tuple(_plane(f"{name}[{i}]", p) for i, p in enumerate(a))
        if not ps[0].shape == ps[1].shape == ps[2].shape:
            raise ParamError(f"{name}: the planes differ in shape: {[p.shape for p in ps]}")
        return ps  # type: ignore[return-value]
    v = _vec3(name, a)
    return v[..., 0], v[..., 1], v[..., 2]


def _clip01(a: np.ndarray, nan: float) -> np.ndarray:
    """Clip to [0, 1] in place-ish, NaN -> ``nan`` (0 or 1), cheaply (fmin/fmax skip NaN)."""
    if nan >= 1:
        return np.fmax(np.fmin(a, np.float32(1.0)), np.float32(0.0))
    return np.fmin(np.fmax(a, np.float32(0.0)), np.float32(1.0))


def _planar(h: int, w: int, c: int) -> np.ndarray:
    """An ``(H, W, C)`` float32 array whose channels are contiguous planes (a transposed ``(C, H, W)``)."""
    return np.empty((c, h, w), np.float32).transpose(1, 2, 0)


def _rgb(name: str, c: float | Sequence[float]) -> np.ndarray:
    v = np.asarray(c, np.float32).ravel()
    if v.size == 1:
        v = np.repeat(v, 3)
    if v.size not in (3, 4) or not np.all(np.isfinite(v[:3])):
        raise ParamError(f"{name} must be a number or 3 (or 4) finite numbers, got {list(np.atleast_1d(c))}")
    return np.clip(v[:3], 0.0, 1.0)


def _nonneg(name: str, v: float, hi: float = 1e6) -> float:
    v = float(v)
    if not 0 <= v <= hi:
        raise ParamError(f"{name} must be in [0, {hi:g}], got {v}")
    return v


def _levels(thresholds: Sequence[float], levels: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(thresholds, np.float64).ravel()
    lv = np.asarray(levels, np.float64).ravel()
    if lv.size != t.size + 1:
        raise ParamError(
            f"levels needs one value more than thresholds: {t.size} thresholds {t.tolist()} "
            f"give {t.size + 1} intervals, got {lv.size} levels {lv.tolist()}"
        )
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ParamError(f"thresholds must be finite and increasing, got {t.tolist()}")
    if not np.all((lv >= 0) & (lv <= 1)):
        raise ParamError(f"levels must be in [0, 1], got {lv.tolist()}")
    return t, lv


def _remap_1d(table: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``table`` at fractional texel indices ``x`` (clamped to the ends)."""
    n = table.shape[0]
    if n < _REMAP_MAX and x.size > 0:
        shape = x.shape
        if x.ndim != 2 or max(shape) >= _REMAP_MAX:
            # cv2.remap wants a 2-D map under 32767 a side: fold into rows of 4096
            flat = x.ravel()
            rows = -(-flat.size // 4096)
            buf = np.zeros(rows * 4096, np.float32)
            buf[: flat.size] = flat
            out = cv2.remap(table.reshape(1, n), buf.reshape(rows, 4096), np.zeros((rows, 4096), np.float32),
                            cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
            return out.ravel()[: flat.size].reshape(shape)
        # multithreaded; interpolation weights in 1/32 of a texel
        return cv2.remap(table.reshape(1, n), x, np.zeros_like(x), cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)
    xc = np.clip(x, 0, n - 1)
    i = np.minimum(xc.astype(np.int64), max(n - 2, 0))
    f = (xc - i).astype(np.float32)
    t1 = table[np.minimum(i + 1, n - 1)]
    t0 = table[i]
    return (t0 + (t1 - t0) * f).astype(np.float32)


# ---------------------------------------------------------------------------
# pass 1: interior shading
# ---------------------------------------------------------------------------
def ink_quantize(c: np.ndarray | float, *, thresholds: Sequence[float] = EQ19_THRESHOLDS,
                 levels: Sequence[float] = EQ19_LEVELS) -> np.ndarray:
    """Quantize diffuse values into ink levels: eq 19 of seed §4.2.

    ``C_o = levels[k]`` for ``thresholds[k-1] < C_i <= thresholds[k]``; with
    the defaults: 1.0 for ``C <= 0.25``, 0.7 for ``0.25 < C <= 0.55``, 0.4
    for ``0.55 < C <= 0.8`` and 0.1 for ``C > 0.8`` (a dark diffuse value
    gives a bright, little-inked, result). The seed speaks of "five levels of
    brightness" but its equation lists four; so does this default.

    Parameters
    ----------
    c : ndarray or float
        Diffuse values (any shape). NaN counts as 0 (unlit).
    thresholds : sequence of float
        Increasing interval bounds (upper bounds, inclusive).
    levels : sequence of float
        ``len(thresholds) + 1`` values in [0, 1].

    Returns
    -------
    ndarray
        float32, the shape of ``c``.

    Examples
    --------
    >>> ink_quantize(np.array([0.0, 0.25, 0.26, 0.55, 0.56, 0.8, 0.81, 1.0])).astype(float).round(3).tolist()
    [1.0, 1.0, 0.7, 0.7, 0.4, 0.4, 0.1, 0.1]
    """
    t, lv = _levels(thresholds, levels)
    x = np.nan_to_num(np.asarray(c, np.float64), nan=0.0)
    return lv.astype(np.float32)[np.searchsorted(t, x, side="left")]


def ink_shading_texture(*, size: int = 256, thresholds: Sequence[float] = EQ19_THRESHOLDS,
                        levels: Sequence[float] = EQ19_LEVELS, blur: float = 0.04) -> np.ndarray:
    """The 1D shading texture of seed §4.2 (Fig. 36): eq 19 sampled, then blurred with eq 20.

    Texel ``i`` holds ``ink_quantize((i + 0.5) / size)`` (Fig. 36a); the
    texture is then convolved with the Gaussian of eq 20, ``G(x) ∝
    exp(-x² / 2σ²)``, normalised to sum 1, edges clamped (Fig. 36c). Looking
    it up with :func:`ink_texture_lookup` adds the bilinear filtering of
    Fig. 36b. A normalised, symmetric kernel preserves the texture's mean as
    long as the kernel (4σ) does not reach past either end from a step.

    Parameters
    ----------
    size : int
        Number of texels, in [2, 65536].
    thresholds, levels : sequence of float
        As in :func:`ink_quantize`.
    blur : float
        σ of the Gaussian in diffuse units (a fraction of the [0, 1] range),
        in [0, 1]; 0 keeps the hard steps.

    Returns
    -------
    ndarray
        ``(size,)`` float32 in [0, 1].

    Examples
    --------
    >>> ink_shading_texture(size=8, blur=0).astype(float).round(3).tolist()
    [1.0, 1.0, 0.7, 0.7, 0.4, 0.4, 0.1, 0.1]
    """
    size = int(size)
    if not 2 <= size <= 65536:
        raise ParamError(f"size must be in [2, 65536] texels, got {size}")
    blur = _nonneg("blur", blur, 1.0)
    tex = ink_quantize((np.arange(size) + 0.5) / size, thresholds=thresholds, levels=levels).astype(np.float64)
    if blur > 0:
        from scipy.ndimage import gaussian_filter1d  # imported on use: SciPy costs CLI start-up

        tex = gaussian_filter1d(tex, sigma=blur * size, mode="nearest", truncate=4.0)
    return tex.astype(np.float32)


def ink_texture_lookup(texture: np.ndarray, coord: np.ndarray, *, footprint: np.ndarray | float | None = None,
                       lo: float = 0.0, hi: float = 1.0) -> np.ndarray:
    """Look up a 1D texture at per-pixel coordinates, bilinearly or box-filtered over a footprint.

    GPU conventions: texel ``i`` of ``n`` is centred at ``lo + (i + 0.5) (hi -
    lo) / n``, coordinates beyond the ends clamp to the edge texels.

    * ``footprint=None``: bilinear (linear between texel centres), the
      filtering of seed §4.2 Fig. 36b.
    * ``footprint`` given (coordinate units, per pixel or a scalar): the
      texture's mean over ``[coord - footprint/2, coord + footprint/2]``,
      from its integral, i.e. the exact box-filtered (area-sampled) lookup.
      With the screen-space derivative of the coordinate as the footprint
      this anti-aliases a hard-edged texture the way supersampling would.
      Footprints under a texel act as one texel.

    Parameters
    ----------
    texture : ndarray
        ``(n,)`` float texels (finite), n ≥ 2.
    coord : ndarray
        ``(H, W)`` float32 coordinates (any shape works; NaN → ``lo``).
    footprint : ndarray or float, optional
        Filter width in coordinate units, ≥ 0: a scalar or an array of the
        shape of ``coord`` (per pixel). None: bilinear lookup.
    lo, hi : float
        The coordinate range the texture spans, ``hi > lo``.

    Returns
    -------
    ndarray
        float32, the shape of ``coord``. Interpolation weights are exact to
        1/32 of a texel (cv2.remap) for images under 32767 px a side.

    Examples
    --------
    >>> tex = np.array([0.0, 1.0], np.float32)
    >>> ink_texture_lookup(tex, np.array([[0.0, 0.25, 0.5, 0.75, 1.0]])).tolist()
    [[0.0, 0.0, 0.5, 1.0, 1.0]]
    >>> ink_texture_lookup(tex, np.array([[0.5]]), footprint=1.0).tolist()
    [[0.5]]
    """
    tex = np.asarray(texture, np.float32).ravel()
    if tex.size < 2 or not np.all(np.isfinite(tex)):
        raise ParamError(f"texture must have at least 2 finite texels, got {tex.size}")
    if not hi > lo:
        raise ParamError(f"hi must be greater than lo, got lo={lo}, hi={hi}")
    u = np.asarray(coord, np.float32)
    span = np.float32(hi - lo)
    # NaN -> the far left of the clamp-extended domain (the left end texel); infinities clamp.
    u = np.fmin(np.fmax(u, np.float32(lo) - span), np.float32(hi) + span)
    n = tex.size
    scale = np.float32(n / (hi - lo))
    if footprint is None:
        return _remap_1d(tex, (u - np.float32(lo)) * scale - np.float32(0.5))
    fp = np.asarray(footprint, np.float32)
    if not np.all(fp >= 0):  # also catches NaN
        raise ParamError("footprint must be >= 0 (and not NaN)")
    # Integral of the clamp-extended texture on a padded domain of n texels each side.
    pad = n
    ext = np.concatenate([np.full(pad, tex[0]), tex, np.full(pad, tex[-1])]).astype(np.float64)
    integral = np.concatenate([[0.0], np.cumsum(ext)]).astype(np.float32)  # at texel edges
    half = np.fmin(np.maximum(fp * scale, np.float32(1.0)), np.float32(2 * n)) * np.float32(0.5)  # texels
    x = (u - np.float32(lo)) * scale + np.float32(pad)  # position on the edge grid
    top = np.float32(integral.size - 1)
    # Snap the interval's ends to 1/32 texel, the resolution of cv2.remap's
    # weights, so both integral lookups are exact and so is their quotient.
    a = np.clip(np.rint((x - half) * 32) * np.float32(1 / 32), 0, top)
    b = np.clip(np.rint((x + half) * 32) * np.float32(1 / 32), 0, top)
    out = _remap_1d(integral, b)
    out -= _remap_1d(integral, a)
    out /= np.maximum(b - a, np.float32(1 / 32))
    return np.clip(out, tex.min(), tex.max()).astype(np.float32, copy=False)


def _unit(v: Sequence[float], what: str) -> np.ndarray:
    a = np.asarray(v, np.float64).ravel()
    if a.shape != (3,) or not np.all(np.isfinite(a)) or not np.linalg.norm(a) > 0:
        raise ParamError(f"{what} must be 3 finite numbers, not all zero; got {list(np.atleast_1d(v))}")
    return (a / np.linalg.norm(a)).astype(np.float32)


def ink_diffuse(normals: np.ndarray, light: Sequence[float], *, ids: np.ndarray | None = None,
                lights_by_id: Mapping[int, Sequence[float]] | None = None) -> np.ndarray:
    """Diffuse value ``C = N·L`` clamped to [0, 1]: eq 18 of seed §4.2.

    Yuan et al. give every object its own light, static relative to the
    object; here ``lights_by_id`` maps object ids to their own (directional)
    light, the other pixels use ``light``.

    Parameters
    ----------
    normals : ndarray or sequence of 3 ndarray
        ``(H, W, 3)`` float32 unit normals, or their three ``(H, W)`` float32
        planes (NaN → unlit).
    light : sequence of 3 float
        Direction towards the light, in the normals' space (normalised here).
    ids : ndarray, optional
        ``(H, W)`` object ids, integers or floats holding integers (rounded;
        NaN is 0); needed with ``lights_by_id``.
    lights_by_id : mapping of int to 3 floats, optional
        Per-object light directions.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 in [0, 1].

    Examples
    --------
    >>> n = np.zeros((1, 2, 3), np.float32); n[..., 2] = 1
    >>> ink_diffuse(n, (0, 0, 1)).tolist()
    [[1.0, 1.0]]
    >>> ink_diffuse(n, (0, 0, 1), ids=np.array([[1, 2]]), lights_by_id={2: (1, 0, 0)}).tolist()
    [[1.0, 0.0]]
    """
    nx, ny, nz = _planes3("normals", normals)
    L = _unit(light, "light")
    if all(p.flags.c_contiguous for p in (nx, ny, nz)):
        c = cv2.scaleAdd(nx, float(L[0]), cv2.scaleAdd(ny, float(L[1]), nz * L[2]))
    else:
        c = nx * L[0]
        c += ny * L[1]
        c += nz * L[2]
    if lights_by_id:
        if ids is None:
            raise ParamError("lights_by_id needs the ids plane")
        idp = np.rint(np.nan_to_num(_plane("ids", ids), nan=0.0))
        if idp.shape != c.shape:
            raise ParamError(f"ids is {idp.shape}, normals are {c.shape}")
        for k, v in lights_by_id.items():
            Lk = _unit(v, f"light of id {k}")
            m = idp == float(k)
            if m.any():
                c[m] = nx[m] * Lk[0] + ny[m] * Lk[1] + nz[m] * Lk[2]
    return _clip01(c, nan=0.0)


def ink_interior(diffuse: np.ndarray, *, texture: np.ndarray | None = None, coverage: np.ndarray | None = None,
                 **texture_params) -> np.ndarray:
    """Interior shading: the diffuse value through the (blurred) shading texture (seed §4.2 pass 1, Fig. 37d).

    Parameters
    ----------
    diffuse : ndarray
        ``(H, W)`` float32 diffuse values in [0, 1] (:func:`ink_diffuse`).
    texture : ndarray, optional
        ``(n,)`` float32 shading texture over [0, 1], values in [0, 1];
        default :func:`ink_shading_texture` with ``texture_params``.
    coverage : ndarray, optional
        ``(H, W)`` float32 object coverage in [0, 1] (alpha, or 0 on the
        background): the ink is scaled by it, so the background stays white.
    **texture_params : dict
        Keyword arguments of :func:`ink_shading_texture` (``size``,
        ``thresholds``, ``levels``, ``blur``), used when ``texture`` is None.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 values in [0, 1] (1 = no ink).

    Examples
    --------
    >>> ink_interior(np.array([[0.1, 0.9]]), texture=ink_shading_texture(blur=0)).astype(float).round(3).tolist()
    [[1.0, 0.1]]
    """
    c = _plane("diffuse", diffuse)
    tex = ink_shading_texture(**texture_params) if texture is None else np.asarray(texture, np.float32)
    v = ink_texture_lookup(tex, c)
    if coverage is not None:
        cov = np.clip(_plane("coverage", coverage), 0.0, 1.0)
        v = 1.0 - (1.0 - v) * cov
    return np.clip(v, 0.0, 1.0).astype(np.float32, copy=False)


# ---------------------------------------------------------------------------
# pass 2: silhouettes
# ---------------------------------------------------------------------------
def ink_edge_texture(*, size: int = 1024, threshold: float = 0.3, tone: float = 0.0,
                     softness: float = 0.0) -> np.ndarray:
    """The 1D edge texture of seed §4.2 (eq 22): ink on the left (``V·N <= threshold``), white on the right.

    The texture spans ``V·N`` in [0, 1]: texels centred at or below
    ``threshold`` hold ``tone`` (0 = black ink), those above hold 1.
    ``softness`` > 0 turns the step into a linear ramp from ``threshold``
    to ``threshold + softness`` (a brush-like fading line edge).

    Parameters
    ----------
    size : int
        Texels, in [2, 65536].
    threshold : float
        The silhouette threshold of eq 22, in [0, 1].
    tone : float
        Line value, in [0, 1].
    softness : float
        Ramp width in ``V·N`` units, in [0, 1].

    Returns
    -------
    ndarray
        ``(size,)`` float32.

    Examples
    --------
    >>> ink_edge_texture(size=4, threshold=0.5).tolist()
    [0.0, 0.0, 1.0, 1.0]
    """
    size = int(size)
    if not 2 <= size <= 65536:
        raise ParamError(f"size must be in [2, 65536] texels, got {size}")
    threshold = _nonneg("threshold", threshold, 1.0)
    tone = _nonneg("tone", tone, 1.0)
    softness = _nonneg("softness", softness, 1.0)
    u = (np.arange(size) + 0.5) / size
    if softness > 0:
        t = np.clip((u - threshold) / softness, 0.0, 1.0)
    else:
        t = (u > threshold).astype(np.float64)
    return (tone + (1.0 - tone) * t).astype(np.float32)


def _footprint(e: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """fwidth of ``e``: per axis the smaller one-sided difference to a valid neighbour, summed.

    Differences across an invalid pixel (or the border) are skipped; an axis
    with no valid neighbour contributes 0. ``(H, W)`` float32.
    """
    en = np.where(valid, e, np.float32(np.nan))
    h, w = e.shape
    out = np.zeros((h, w), np.float32)
    for axis in (0, 1):
        if e.shape[axis] < 2:
            continue
        d = cv2.absdiff(en[1:], en[:-1]) if axis == 0 else cv2.absdiff(en[:, 1:], en[:, :-1])  # NaN stays NaN
        m = np.empty((h, w), np.float32)
        if axis == 0:
            m[0] = d[0]
            m[-1] = d[-1]
            np.fmin(d[1:], d[:-1], out=m[1:-1])  # fmin skips NaN (an invalid side)
        else:
            m[:, 0] = d[:, 0]
            m[:, -1] = d[:, -1]
            np.fmin(d[:, 1:], d[:, :-1], out=m[:, 1:-1])
        np.fmax(m, np.float32(0.0), out=m)  # NaN (no valid neighbour) -> 0
        out += m
    return out


def ink_view_gradient(view) -> np.ndarray:
    """How much the view vector turns from a pixel to its neighbours: ``|ΔV|`` summed over x and y.

    Not from the seed: a helper of the ``max_width`` extension of the §4.2
    V·N silhouettes (eq 22).

    ``|Δ(V·N)| <= |ΔV|`` on a plane (constant N), so the part of the
    screen-space change of ``V·N`` that exceeds this comes from the normals
    turning: what tells a contour from a flat surface seen at a grazing
    angle (see ``max_width`` in :func:`ink_silhouettes`). Zero for an
    orthographic view.

    Parameters
    ----------
    view : ndarray or sequence of 3 ndarray
        ``(H, W, 3)`` float32 unit view vectors, or their three ``(H, W)`` planes.

    Returns
    -------
    ndarray
        ``(H, W)`` float32, >= 0, radians per pixel (approximately); the
        last row/column repeat the difference before them.

    Examples
    --------
    >>> ink_view_gradient(np.dstack([np.zeros((2, 2)), np.zeros((2, 2)), np.ones((2, 2))])).tolist()
    [[0.0, 0.0], [0.0, 0.0]]
    >>> v = np.zeros((1, 3, 3), np.float32); v[0, :, 0] = (0.0, 0.6, 0.6); v[0, :, 2] = (1.0, 0.8, 0.8)
    >>> [round(float(x), 4) for x in ink_view_gradient(v)[0]]   # |(0.6, 0, -0.2)| between the first two
    [0.6325, 0.0, 0.0]
    """
    vs = _planes3("view", view)
    h, w = vs[0].shape
    out = np.zeros((h, w), np.float32)
    for axis in (0, 1):
        if (h, w)[axis] < 2:
            continue
        g = sum(np.diff(c, axis=axis) ** 2 for c in vs)
        g = np.sqrt(g)
        last = g[-1:] if axis == 0 else g[:, -1:]
        out += np.concatenate([g, last], axis=axis)
    return out


def ink_silhouettes(normals, view=None, *, threshold: float = 0.3, texture: np.ndarray | None = None,
                    tone: float = 0.0, softness: float = 0.0, antialias: bool = True,
                    valid: np.ndarray | None = None, max_width: float = 0.0,
                    view_gradient: np.ndarray | None = None, lower: float = 0.0) -> np.ndarray:
    """Silhouettes from ``edge = V·N`` through the 1D edge texture (seed §4.2, eq 21-22, Fig. 38).

    A pixel lies on a silhouette when ``lower <= edge <= threshold``: eq 22's
    band is ``0 <= V·N <= threshold``, so ``lower`` defaults to 0 and
    back-facing or flipped normals (``V·N < 0``) are paper, not ink. A
    negative ``lower`` lets normals interpolated slightly past the contour
    count (``-1``: every ``V·N`` up to the threshold, the texture's left end
    extended). With ``antialias`` the texture is box-filtered over the
    pixel's footprint in ``edge``, its screen-space derivative (the smaller
    one-sided difference per axis, not across invalid pixels): the analytic
    equivalent of the seed's multi-sampling. The cut at ``lower`` is hard,
    on the pixel's own ``edge``: at a true contour ``V·N`` falls to 0 where
    the surface ends, and a footprint reaching below 0 there must not thin
    the line. Only pixels whose footprint reaches the part of the texture
    that is not paper are looked up; the rest are 1 exactly.

    Parameters
    ----------
    normals : ndarray or sequence of 3 ndarray
        ``(H, W, 3)`` float32 camera-space normals (or their three ``(H, W)``
        float32 planes), unit length unless ``valid`` is None (then they are normalised; those
        shorter than 0.5 or NaN are background).
    view : ndarray or sequence of 3 ndarray, optional
        ``(H, W, 3)`` float32 unit vectors towards the eye, or their three
        planes (see :func:`npr_comp.camera.view_vectors`); default
        orthographic ``(0, 0, 1)``.
    threshold, tone, softness : float
        For the default texture (:func:`ink_edge_texture`).
    texture : ndarray, optional
        ``(n,)`` float32 custom edge texture over ``V·N`` in [0, 1]
        (values in [0, 1], 1 = paper); replaces the default one.
    antialias : bool
        Footprint-filtered lookup (else bilinear).
    valid : ndarray of bool, optional
        ``(H, W)`` pixels that hold a surface; others are paper (1).
    max_width : float
        Beyond the seed: keep only silhouette pixels within ``max_width``
        pixels of the contour, estimated as ``V·N / g`` with ``g`` the
        screen-space change of ``V·N`` due to the normals turning (its
        footprint minus :func:`ink_view_gradient`). A flat surface seen at a
        grazing angle (a ground plane) has ``V·N <= threshold`` everywhere
        but no contour, and stays paper. 0: off, the seed's pure threshold.
    view_gradient : ndarray, optional
        ``(H, W)`` float32 :func:`ink_view_gradient` of ``view`` (computed
        when needed and not given).
    lower : float
        Lower bound of the silhouette band in ``V·N``, in [-1, 1] and at
        most ``threshold`` (default texture): pixels below it are paper.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 silhouette image, 1 = paper, ``tone`` on the lines.

    Examples
    --------
    >>> n = np.zeros((1, 4, 3), np.float32); n[0, 0] = (1, 0, 0); n[0, 1] = (0, 0, 1); n[0, 3] = (0, 0.6, -0.8)
    >>> ink_silhouettes(n, antialias=False).tolist()   # the flipped normal (V·N = -0.8) is paper
    [[0.0, 1.0, 1.0, 1.0]]
    >>> ink_silhouettes(n, antialias=False, lower=-1).tolist()
    [[0.0, 1.0, 1.0, 0.0]]
    """
    nx, ny, nz = _planes3("normals", normals)
    if view is None:
        e = nz.copy()
    else:
        vx, vy, vz = _planes3("view", view)
        if vx.shape != nx.shape:
            raise ParamError(f"view is {vx.shape}, normals are {nx.shape}")
        if all(c.flags.c_contiguous for c in (nx, ny, nz, vx, vy, vz)):
            e = cv2.multiply(nx, vx)
            cv2.add(e, cv2.multiply(ny, vy), dst=e)
            cv2.add(e, cv2.multiply(nz, vz), dst=e)
        else:
            e = nx * vx
            e += ny * vy
            e += nz * vz
    if valid is None:
        len2 = nx * nx + ny * ny + nz * nz
        valid = len2 > 0.25
        e /= np.sqrt(np.where(valid, len2, np.float32(1.0)))
        valid &= np.isfinite(e)
    else:
        valid = np.asarray(valid, bool)
        if valid.shape != e.shape:
            raise ParamError(f"valid is {valid.shape}, normals are {e.shape}")
    tex = ink_edge_texture(threshold=threshold, tone=tone, softness=softness) if texture is None else \
        np.asarray(texture, np.float32).ravel()
    if not -1.0 <= lower <= 1.0 or (texture is None and not lower <= threshold):  # also refuses NaN
        raise ParamError(f"lower must be in [-1, 1] and at most threshold ({threshold}), got {lower}")
    max_width = _nonneg("max_width", max_width, 1e6)
    h, w = e.shape
    # Texels up to `reach` differ from the right end (paper); a pixel whose
    # footprint stays beyond it looks up tex[-1] exactly, so only the
    # candidates near the silhouettes are looked up.
    differ = np.nonzero(tex != tex[-1])[0]
    out = np.full((h, w), tex[-1], np.float32) if tex[-1] != 1 else np.ones((h, w), np.float32)
    if tex[-1] != 1:
        out[~valid] = 1.0
    if differ.size == 0:
        return out
    reach = np.float32((differ[-1] + 1) / tex.size)
    need_fp = antialias or max_width > 0
    fp = _footprint(e, valid) if need_fp else None
    with np.errstate(invalid="ignore"):
        if antialias:
            assert fp is not None
            cand = e - np.maximum(fp, np.float32(1.0 / tex.size)) * np.float32(0.5) < reach  # NaN: False
        else:
            cand = e < reach
    cand &= valid
    if lower > -1.0:  # -1: nothing is below the band
        with np.errstate(invalid="ignore"):
            cand &= e >= np.float32(lower)
    g = None
    if max_width > 0:
        assert fp is not None
        g = fp
        if view is not None:
            vg = ink_view_gradient(view) if view_gradient is None else _plane("view_gradient", view_gradient)
            g = fp - vg
        # within max_width (+ the 1 px soft rim) of a contour: e / g <= max_width + 0.5
        cand &= e <= g * np.float32(max_width + 0.5)
    flat = np.flatnonzero(cand)
    if flat.size == 0:
        return out
    en = e.ravel()[flat]
    sv = ink_texture_lookup(tex, en, footprint=fp.ravel()[flat] if antialias else None)
    if g is not None:
        gn = np.maximum(g.ravel()[flat], np.float32(0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            dist = np.maximum(en, np.float32(0.0)) / gn  # pixels to the contour (inf on flats)
        keep = np.clip(np.float32(max_width + 0.5) - np.fmin(dist, np.float32(1e30)), 0.0, 1.0)
        sv = np.float32(1.0) - (np.float32(1.0) - sv) * keep
    out.ravel()[flat] = sv
    return out


def ink_edge_lines(*, depth: np.ndarray | None = None, ids: np.ndarray | None = None,
                   depth_threshold: float = 0.05, width: float = 2.0, tone: float = 0.0,
                   depth_background: str = "auto", id_exclude: np.ndarray | None = None) -> np.ndarray:
    """Fallback silhouettes from depth and id discontinuities, as a silhouette image.

    Not from the seed: §4.2 finds silhouettes with ``V·N`` (eq 21-22); this
    substitute uses the image-space edges of seed §3.1 instead.

    For inputs where ``V·N`` is not available (no camera metadata, or
    world-space normals without a camera, e.g. Blender's Normal pass):
    :func:`~npr_comp.ops.edges.depth_edges` and
    :func:`~npr_comp.ops.edges.id_edges` marked on the near side, drawn
    anti-aliased :func:`~npr_comp.ops.edges.line_coverage` ``width`` pixels
    wide, ``1 - coverage (1 - tone)``.

    Parameters
    ----------
    depth : ndarray, optional
        ``(H, W)`` float depth along the view axis (world units).
    ids : ndarray, optional
        ``(H, W)`` object ids (integers, or floats holding integers).
    depth_threshold : float
        Relative depth jump that makes an edge (0.05 = 5 %), > 0.
    width : float
        Line width, pixels, >= 0.
    tone : float
        Line value, in [0, 1].
    depth_background : str
        Background policy of :func:`~npr_comp.ops.depth.canonical_depth`
        (``inf`` for depth that is already canonical).
    id_exclude : ndarray of bool, optional
        ``(H, W)`` pixels that never carry an id line (e.g. a ground plane
        left as bare paper): the line moves to the object pixels next to
        them, so a contact line stays on the object instead of hopping sides
        wherever the two surfaces' depths tie.

    Returns
    -------
    ndarray
        ``(H, W)`` float32, 1 = paper.

    Examples
    --------
    >>> z = np.ones((1, 6), np.float32); z[0, 3:] = np.inf
    >>> ink_edge_lines(depth=z, width=1).tolist()
    [[1.0, 1.0, 0.0, 1.0, 1.0, 1.0]]
    """
    if depth is None and ids is None:
        raise ParamError("ink_edge_lines needs a depth or an ids plane")
    tone = _nonneg("tone", tone, 1.0)
    shape = np.shape(depth if depth is not None else ids)
    if len(shape) == 2 and shape[0] * shape[1] <= 1:
        return np.ones(shape, np.float32)  # one pixel has no neighbour to differ from
    edges = None
    if depth is not None:
        edges = depth_edges(_plane("depth", depth), threshold=depth_threshold, background=depth_background)
    if ids is not None:
        zi = None
        if depth is not None:
            zi = _plane("depth", depth) if depth_background in ("auto", "inf") else \
                canonical_depth(_plane("depth", depth), background=depth_background)
        idp = _plane("ids", ids)
        ie = id_edges(idp, depth=zi)
        if id_exclude is not None:
            ex = np.asarray(id_exclude, bool)
            if ex.shape != idp.shape:
                raise ParamError(f"id_exclude is {ex.shape}, ids are {idp.shape}")
            # lines against an excluded surface go on the other side: the
            # object pixels 4-adjacent to it (id 0, the background, excepted)
            cross = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], np.uint8)
            touch = cv2.dilate(ex.view(np.uint8), cross).view(bool)
            touch &= ~ex
            with np.errstate(invalid="ignore"):
                touch &= np.abs(idp) >= 0.5  # NaN: False
            ie[ex] = 0.0
            ie[touch] = 1.0
        edges = ie if edges is None else np.maximum(edges, ie)
    cov = line_coverage(edges, width=width)
    return (1.0 - cov * np.float32(1.0 - tone)).astype(np.float32, copy=False)


def ink_smooth(silhouettes: np.ndarray, *, box: int = 3, sigma: float = 1.0, strength: float = 1.0) -> np.ndarray:
    """Smooth a silhouette image: box filter, then Gaussian (seed §4.2 pass 3, Fig. 39).

    Removes broken and aliased lines, as Yuan et al. do before composing.
    ``strength`` then rescales the smoothed ink, ``1 - clip((1 - s) strength)``,
    to restore the darkness that blurring thin lines takes away.

    Parameters
    ----------
    silhouettes : ndarray
        ``(H, W)`` float32 values in [0, 1] (1 = paper; NaN counts as paper).
    box : int
        Box filter size, pixels (1: none), in [1, 1023].
    sigma : float
        Gaussian σ, pixels (0: none), in [0, 1000].
    strength : float
        Ink multiplier after smoothing, in [0, 100].

    Returns
    -------
    ndarray
        ``(H, W)`` float32 in [0, 1]. Borders replicate the edge pixels.

    Examples
    --------
    >>> s = np.ones((5, 5), np.float32); s[2, 2] = 0
    >>> float(ink_smooth(s, box=1, sigma=0)[2, 2]), round(float(ink_smooth(s, box=3, sigma=0)[2, 2]), 3)
    (0.0, 0.889)
    """
    s = _plane("silhouettes", silhouettes)
    box = int(box)
    if not 1 <= box <= 1023:
        raise ParamError(f"box must be in [1, 1023] pixels, got {box}")
    sigma = _nonneg("sigma", sigma, 1000.0)
    strength = _nonneg("strength", strength, 100.0)
    return _smooth(_clip01(s, nan=1.0), box, sigma, strength)


def _smooth(s: np.ndarray, box: int, sigma: float, strength: float) -> np.ndarray:
    """:func:`ink_smooth` on values already in [0, 1]."""
    out = s
    if box > 1:
        out = cv2.blur(out, (box, box), borderType=cv2.BORDER_REPLICATE)
    if sigma > 0:
        out = cv2.GaussianBlur(out, (0, 0), sigma, borderType=cv2.BORDER_REPLICATE)
    if strength != 1.0:
        if out is s:
            out = s.copy()
        out *= np.float32(strength)  # 1 - (1 - s) k = s k + (1 - k)
        out += np.float32(1.0 - strength)
        np.maximum(out, np.float32(0.0), out=out)  # a blurred value is <= 1 already
    return out


# ---------------------------------------------------------------------------
# pass 3: composition, and the bleeding extension
# ---------------------------------------------------------------------------
def ink_bleed(ink: np.ndarray, fibres: np.ndarray | None = None, *, strength: float = 0.5, radius: float = 3.0,
              fibre_weight: float = 0.8) -> np.ndarray:
    """Ink running into the paper's fibres at stroke edges (an extension beyond seed §4.2).

    Ink that a neighbourhood holds but a pixel lacks (``spread = max(G_r * A
    - A, 0)``, G_r a Gaussian of σ = ``radius``, positive just outside
    strokes and tone steps) soaks into the pixel in proportion to the
    paper's absorbency there, high on fibres:
    ``A' = A + (1 - A) clip(2 strength w spread, 0, 1)`` with
    ``w = (1 - fibre_weight) + fibre_weight F``. So strokes grow feathery
    whiskers along the fibres that cross their edges, and only there.

    Parameters
    ----------
    ink : ndarray
        ``(H, W)`` float32 ink amount in [0, 1] (1 - value); NaN counts as no ink.
    fibres : ndarray, optional
        ``(H, W)`` float32 fibre density in [0, 1] (``xuan_paper(..., return_fibres=True)``);
        None: uniform absorbency 1 (an isotropic bleed).
    strength : float
        In [0, 10]; 0 returns the ink unchanged.
    radius : float
        Reach of the bleeding, pixels (> 0).
    fibre_weight : float
        How much the fibres modulate the absorbency, in [0, 1].

    Returns
    -------
    ndarray
        ``(H, W)`` float32 ink amount in [0, 1], ≥ the input everywhere.

    Examples
    --------
    >>> a = np.zeros((1, 9), np.float32); a[0, :4] = 1
    >>> b = ink_bleed(a, radius=1.0)
    >>> bool(b[0, 4] > 0 and b[0, 8] < 0.01 and b[0, 0] == 1)
    True
    """
    a = _clip01(_plane("ink", ink), nan=0.0)
    strength = _nonneg("strength", strength, 10.0)
    radius = float(radius)
    if not 0 < radius <= 1000:
        raise ParamError(f"radius must be in (0, 1000] pixels, got {radius}")
    fibre_weight = _nonneg("fibre_weight", fibre_weight, 1.0)
    if strength == 0:
        return a
    spread = cv2.GaussianBlur(a, (0, 0), radius, borderType=cv2.BORDER_REPLICATE)
    spread -= a
    gain = np.float32(2.0 * strength)
    if fibres is not None:
        f = _plane("fibres", fibres)
        if f.shape != a.shape:
            raise ParamError(f"fibres is {f.shape}, ink is {a.shape}")
        w = _clip01(f, nan=0.0) * np.float32(fibre_weight * 2.0 * strength)
        w += np.float32((1.0 - fibre_weight) * 2.0 * strength)
        spread *= w
    else:
        spread *= gain
    np.fmin(np.fmax(spread, np.float32(0.0), out=spread), np.float32(1.0), out=spread)
    spread *= np.float32(1.0) - a
    spread += a
    return np.fmin(spread, np.float32(1.0), out=spread)


def _bleed_values(v: np.ndarray, fibres: np.ndarray | None, strength: float, radius: float,
                  fibre_weight: float) -> np.ndarray:
    """:func:`ink_bleed` in the value domain (``v = 1 - A``), in place on ``v`` (values in [0, 1]).

    ``spread = max(G_r * A - A, 0) = max(v - G_r * v, 0)`` and
    ``v' = 1 - A' = v (1 - clip(2 s w spread, 0, 1))``.
    """
    d = cv2.GaussianBlur(v, (0, 0), radius, borderType=cv2.BORDER_REPLICATE)
    cv2.subtract(v, d, dst=d)  # v - G*v
    k = 2.0 * strength
    if fibres is not None:
        w = cv2.multiply(fibres, fibre_weight * k)  # fibres in [0, 1]
        w += np.float32((1.0 - fibre_weight) * k)
        cv2.multiply(d, w, dst=d)
    else:
        d *= np.float32(k)
    np.fmin(np.fmax(d, np.float32(0.0), out=d), np.float32(1.0), out=d)
    np.subtract(np.float32(1.0), d, out=d)
    cv2.multiply(v, d, dst=v)
    return v


def _composite_into(out: np.ndarray, v: np.ndarray, paper: np.ndarray | None, ink: np.ndarray,
                    tint: np.ndarray) -> np.ndarray:
    """``out[..., c] = (ink_c + (1 - ink_c) v) paper_c tint_c`` channel by channel (no (H, W, 3) temporaries)."""
    for c in range(3):
        o = out[..., c]
        np.multiply(v, np.float32(1.0 - ink[c]), out=o)
        o += np.float32(ink[c])
        if paper is not None:
            o *= paper if paper.ndim == 2 else paper[..., c]
        if tint[c] != 1.0:
            o *= np.float32(tint[c])
    return out


def ink_composite(value: np.ndarray, paper: np.ndarray | None = None, *,
                  ink_color: float | Sequence[float] = INK_TONES["black"],
                  paper_tint: float | Sequence[float] = 1.0) -> np.ndarray:
    """Multiply the ink value with the paper (seed §4.2 pass 3, Fig. 40).

    ``rgb = (ink + (1 - ink) v) × paper × tint`` where ``v`` is the product
    silhouettes × interior (1 = no ink). With black ink this is exactly the
    seed's product of the three passes; a brown ink only changes the colour
    the ink tends to. Every factor is clamped to [0, 1], so the result is too.

    Parameters
    ----------
    value : ndarray
        ``(H, W)`` float32 ink values in [0, 1] (1 = no ink; clipped, NaN → 1).
    paper : ndarray, optional
        ``(H, W)`` or ``(H, W, 3)`` float32 paper in [0, 1] (grey or colour;
        clipped, NaN → 1); None: white.
    ink_color : float or 3 floats
        Colour of full ink, linear.
    paper_tint : float or 3 floats
        Multiplies the paper (tints a grey paper), linear.

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32 in [0, 1], channel-planar in memory (each
        ``out[..., c]`` is a contiguous plane).

    Examples
    --------
    >>> ink_composite(np.array([[0.0, 1.0]]), ink_color=0.0, paper_tint=0.5).tolist()
    [[[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]]]
    """
    v = _clip01(_plane("value", value), nan=1.0)
    ink = _rgb("ink_color", ink_color)
    tint = _rgb("paper_tint", paper_tint)
    p = None
    if paper is not None:
        p = np.asarray(paper, np.float32)
        if p.ndim == 3 and p.shape[2] == 1:
            p = p[..., 0]
        elif p.ndim == 3 and p.shape[2] >= 3:
            p = p[..., :3]
        if p.ndim not in (2, 3) or p.shape[:2] != v.shape:
            raise ParamError(f"paper is {p.shape}, value is {v.shape} (fit it with paper_fit)")
        p = _clip01(p, nan=1.0)
    return _composite_into(_planar(*v.shape, 3), v, p, ink, tint)


def ink_paper_terms(paper: np.ndarray | None, shape: Sequence[int], *,
                    ink_color: float | Sequence[float] = INK_TONES["black"],
                    paper_tint: float | Sequence[float] = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Precomputed factors of :func:`ink_composite`: ``rgb = A + v B``.

    The composition of seed §4.2 pass 3 (Fig. 40), factored so that the
    paper's part is computed once.

    ``A = ink × paper × tint`` and ``B = (1 - ink) × paper × tint``: what a
    sequence with a fixed paper can compute once, leaving two operations a
    channel per frame (pass them to :func:`ink_wash` as ``paper_terms``).

    Parameters
    ----------
    paper : ndarray or None
        ``(H, W)`` or ``(H, W, 3)`` float32 paper in [0, 1] (clipped; NaN → 1),
        or None (white).
    shape : (int, int)
        ``(H, W)``.
    ink_color, paper_tint : float or 3 floats
        As in :func:`ink_composite`.

    Returns
    -------
    (ndarray, ndarray)
        Two ``(H, W, 3)`` float32 arrays, channel-planar.

    Examples
    --------
    >>> a, b = ink_paper_terms(None, (1, 1), ink_color=0.0, paper_tint=0.5)
    >>> a.ravel().tolist(), b.ravel().tolist()
    ([0.0, 0.0, 0.0], [0.5, 0.5, 0.5])
    """
    h, w = int(shape[0]), int(shape[1])
    ink = _rgb("ink_color", ink_color)
    tint = _rgb("paper_tint", paper_tint)
    a = _planar(h, w, 3)
    b = _planar(h, w, 3)
    p = None
    if paper is not None:
        p = np.asarray(paper, np.float32)
        if p.ndim == 3 and p.shape[2] == 1:
            p = p[..., 0]
        elif p.ndim == 3:
            p = p[..., :3]
        if p.shape[:2] != (h, w):
            raise ParamError(f"paper is {p.shape[:2]}, the frame is {(h, w)} (fit it with paper_fit)")
        p = _clip01(p, nan=1.0)
    for c in range(3):
        pc = np.float32(1.0) if p is None else (p if p.ndim == 2 else p[..., c])
        a[..., c] = pc * np.float32(ink[c] * tint[c])
        b[..., c] = pc * np.float32((1.0 - ink[c]) * tint[c])
    return a, b


def ink_wash(
    normals,
    light: Sequence[float],
    *,
    view=None,
    use_view_normal: bool = True,
    depth: np.ndarray | None = None,
    depth_background: str = "auto",
    ids: np.ndarray | None = None,
    coverage: np.ndarray | None = None,
    bare: np.ndarray | None = None,
    paper: np.ndarray | None = None,
    fibres: np.ndarray | None = None,
    lights_by_id: Mapping[int, Sequence[float]] | None = None,
    thresholds: Sequence[float] = EQ19_THRESHOLDS,
    levels: Sequence[float] = EQ19_LEVELS,
    texture_size: int = 256,
    shade_blur: float = 0.04,
    silhouette_threshold: float = 0.3,
    silhouette_lower: float = 0.0,
    line_tone: float = 0.0,
    line_softness: float = 0.0,
    antialias: bool = True,
    max_line_width: float = 0.0,
    view_gradient: np.ndarray | None = None,
    boundary: str = "depth",
    depth_threshold: float = 0.05,
    line_width: float = 2.0,
    box: int = 3,
    line_blur: float = 1.0,
    line_strength: float = 1.0,
    bleed: float = 0.0,
    bleed_radius: float = 3.0,
    bleed_fibres: float = 0.8,
    ink_color: float | Sequence[float] = INK_TONES["black"],
    paper_tint: float | Sequence[float] = 1.0,
    paper_terms: tuple[np.ndarray, np.ndarray] | None = None,
    out: np.ndarray | None = None,
    parallel: bool | None = None,
    return_layers: bool = False,
) -> np.ndarray | tuple[np.ndarray, dict[str, np.ndarray]]:
    """The whole ink-wash pipeline of seed §4.2 (Fig. 35): interior, silhouettes, composition.

    1. ``interior = ink_interior(ink_diffuse(normals, light, ...))`` (eq 18-20);
    2. silhouettes: with ``use_view_normal``, :func:`ink_silhouettes` on
       ``V·N`` (eq 21-22) darkened (min) by depth/id boundary lines per
       ``boundary``; otherwise :func:`ink_edge_lines` from depth and ids
       (the fallback); then :func:`ink_smooth` (box + Gaussian);
    3. ``value = silhouettes × interior``; optionally :func:`ink_bleed`
       along ``fibres``; :func:`ink_composite` with the paper.

    Parameters
    ----------
    normals : ndarray or sequence of 3 ndarray
        ``(H, W, 3)`` float32 normals or their three ``(H, W)`` float32
        planes (camera space for the V·N silhouettes; any space matching ``light`` for the fallback).
        Normalised here; those shorter than 0.5 (or NaN) mark background.
    light : sequence of 3 float
        Direction towards the light, in the normals' space.
    view : ndarray or sequence of 3 ndarray, optional
        ``(H, W, 3)`` float32 unit vectors towards the eye (or three planes);
        None: orthographic.
    use_view_normal : bool
        V·N silhouettes (else depth/id lines only: needs ``depth`` or ``ids``).
    depth : ndarray, optional
        ``(H, W)`` float depth along the view axis (world units); pixels
        that are background under ``depth_background`` get no ink.
    depth_background : str or float
        Background policy of ``depth``
        (:func:`~npr_comp.ops.depth.canonical_depth`): ``auto``, ``zero``,
        a threshold (world units), or ``inf`` when the depth is canonical
        already (background +inf; no copy). ``far`` cannot be used here,
        as no far distance is passed on.
    ids : ndarray, optional
        ``(H, W)`` object ids (integers, or floats holding integers).
    coverage : ndarray, optional
        ``(H, W)`` float32 object coverage (alpha) in [0, 1].
    bare : ndarray of bool, optional
        ``(H, W)`` pixels left as bare paper: no interior ink and no V·N
        silhouettes (e.g. a ground plane); boundary lines still apply.
    paper : ndarray, optional
        ``(H, W)`` or ``(H, W, 3)`` float32 paper in [0, 1], frame-sized (see
        :func:`~npr_comp.ops.paper.paper_fit`); None: white.
    fibres : ndarray, optional
        ``(H, W)`` float32 fibre density in [0, 1] for the bleeding.
    lights_by_id : mapping of int to 3 floats, optional
        Per-object light directions (:func:`ink_diffuse`; needs ``ids``).
    thresholds : sequence of float
        Increasing interval bounds of eq 19 on the diffuse value, in [0, 1]
        (:func:`ink_quantize`).
    levels : sequence of float
        ``len(thresholds) + 1`` ink values of eq 19, in [0, 1] (1 = no ink).
    texture_size : int
        Texels of the shading texture, in [2, 65536].
    shade_blur : float
        σ of the eq 20 Gaussian blur of the shading texture, in diffuse
        units, in [0, 1] (0: hard steps).
    silhouette_threshold : float
        The ``V·N`` threshold of eq 22, in [0, 1] (:func:`ink_silhouettes`).
    silhouette_lower : float
        The band's lower bound in ``V·N`` (eq 22's 0; :func:`ink_silhouettes`'s ``lower``).
    line_tone : float
        Value of the lines (0 = full ink), in [0, 1]; V·N and boundary lines.
    line_softness : float
        Width in ``V·N`` units of the fade at the silhouettes' edge, in [0, 1].
    antialias : bool
        Footprint-filtered V·N lookup (else bilinear).
    max_line_width : float
        Keep V·N silhouette pixels within this many pixels of a contour,
        >= 0 (0: off, the seed's pure threshold); see :func:`ink_silhouettes`.
    view_gradient : ndarray, optional
        ``(H, W)`` float32 :func:`ink_view_gradient` of ``view`` (computed when needed).
    boundary : str
        ``none``, ``depth`` or ``depth+id``: boundary lines added to the V·N
        silhouettes (which miss the outlines of flat faces).
    depth_threshold : float
        Relative depth jump of the boundary / fallback lines
        (:func:`ink_edge_lines`), > 0.
    line_width : float
        Width of the boundary / fallback lines, pixels, >= 0.
    box : int
        Box filter of :func:`ink_smooth`, pixels, in [1, 1023] (1: none).
    line_blur : float
        Gaussian σ of :func:`ink_smooth`, pixels, in [0, 1000] (0: none).
    line_strength : float
        Ink multiplier after smoothing, in [0, 100].
    bleed : float
        :func:`ink_bleed` strength, in [0, 10] (0: off).
    bleed_radius : float
        Reach of the bleeding, pixels, in (0, 1000].
    bleed_fibres : float
        How much the fibres modulate the absorbency, in [0, 1].
    ink_color : float or 3 floats
        Colour of full ink, linear, in [0, 1] (:func:`ink_composite`).
    paper_tint : float or 3 floats
        Multiplier of the paper, linear, in [0, 1].
    paper_terms : (ndarray, ndarray), optional
        The two ``(H, W, 3)`` float32 arrays of :func:`ink_paper_terms`,
        computed once for a fixed paper; replaces ``paper``, ``ink_color``
        and ``paper_tint``.
    out : ndarray, optional
        ``(H, W, C >= 3)`` float32 array to write the RGB into (e.g. a
        channel-planar RGBA buffer); returned.
    parallel : bool, optional
        Compute the depth/id lines on a worker thread while the interior and
        the V·N lines are computed (same result). Default: when OpenCV uses
        more than one thread (``cv2.getNumThreads()``, which ``npr-comp run -j``
        lowers per process) and the image has at least 256k pixels.
    return_layers : bool
        Also return ``{"diffuse", "interior", "silhouettes", "value"}`` planes.

    Returns
    -------
    ndarray or (ndarray, dict)
        ``(H, W, 3)`` float32 RGB in [0, 1] (``out`` when given).

    Examples
    --------
    >>> n = np.zeros((8, 8, 3), np.float32); n[:, :4, 2] = 1   # a surface facing the light; no normals: paper
    >>> out = ink_wash(n, (0, 0, 1), boundary="none")
    >>> out.shape, [round(float(v), 4) for v in out[4, [1, 6], 0]]   # eq 19: C = 1 -> 0.1; 0.015 + 0.985 * 0.1
    ((8, 8, 3), [0.1135, 1.0])
    """
    nx, ny, nz = _planes3("normals", normals)
    if boundary not in SILHOUETTE_BOUNDARIES:
        raise ParamError(f"boundary must be one of {', '.join(SILHOUETTE_BOUNDARIES)}, got {boundary!r}")
    h, w = nx.shape
    for name, a in (("depth", depth), ("ids", ids), ("coverage", coverage), ("bare", bare), ("fibres", fibres)):
        if a is not None and np.shape(a) != (h, w):
            raise ParamError(f"{name} is {np.shape(a)}, normals are {(h, w)}")
    if out is not None and (out.shape[:2] != (h, w) or out.ndim != 3 or out.shape[2] < 3 or out.dtype != np.float32):
        raise ParamError(f"out must be a float32 (H, W, >= 3) array of the normals' size, got {out.shape} {out.dtype}")
    # unit normals (as planes) and the surface mask
    nx, ny, nz = (np.ascontiguousarray(c) for c in (nx, ny, nz))
    # (numpy here, not cv2.magnitude: that one differs in the last bit from run to run)
    len2 = cv2.multiply(nx, nx)
    len2 += cv2.multiply(ny, ny)
    len2 += cv2.multiply(nz, nz)
    valid = len2 > 0.25  # NaN compares False
    np.sqrt(len2, out=len2)
    inv = np.zeros_like(len2)
    np.divide(np.float32(1.0), len2, out=inv, where=valid)  # 1/|n| on surfaces, 0 elsewhere
    un = tuple(cv2.multiply(c, inv) for c in (nx, ny, nz))
    zc = None
    if depth is not None:
        zc = canonical_depth(_plane("depth", depth), background=depth_background) \
            if depth_background != "inf" else _plane("depth", depth)
        valid &= np.isfinite(zc)
    if bare is not None:
        valid &= ~np.asarray(bare, bool)
    if coverage is not None:
        cov = _clip01(_plane("coverage", coverage), nan=0.0)
        cov[~valid] = 0.0

    # The depth/id lines are independent of the interior and the V·N lines:
    # with more than one library thread, compute them on a worker thread
    # meanwhile (numpy and cv2 release the GIL). Results are identical.
    want_lines = (not use_view_normal) or (
        boundary != "none" and (zc is not None or (boundary == "depth+id" and ids is not None)))
    line_ids = ids if (not use_view_normal or boundary == "depth+id") else None

    def lines_job() -> np.ndarray:
        return ink_edge_lines(depth=zc, ids=line_ids, depth_threshold=depth_threshold, width=line_width,
                              tone=line_tone, depth_background="inf", id_exclude=bare)

    if parallel is None:
        parallel = cv2.getNumThreads() > 1 and h * w >= 1 << 18
    pool = future = None
    if want_lines and parallel:
        from concurrent.futures import ThreadPoolExecutor

        pool = ThreadPoolExecutor(max_workers=1)
        future = pool.submit(lines_job)
    try:
        diffuse = ink_diffuse(un, light, ids=ids, lights_by_id=lights_by_id)
        tex = ink_shading_texture(size=texture_size, thresholds=thresholds, levels=levels, blur=shade_blur)
        # ink_interior without its checks: diffuse is in [0, 1] already
        x = diffuse * np.float32(tex.size)
        x -= np.float32(0.5)
        interior = _remap_1d(tex, x)
        if coverage is None:
            interior[~valid] = 1.0
        else:
            interior -= np.float32(1.0)
            interior *= cov
            interior += np.float32(1.0)
        sil = None
        if use_view_normal:
            sil = ink_silhouettes(un, view, threshold=silhouette_threshold, tone=line_tone, softness=line_softness,
                                  antialias=antialias, valid=valid, max_width=max_line_width,
                                  view_gradient=view_gradient, lower=silhouette_lower)
        lines = None
        if want_lines:
            lines = future.result() if future is not None else lines_job()
    finally:
        if pool is not None:
            pool.shutdown(wait=True)
    if sil is None:
        sil = lines
    elif lines is not None:
        np.minimum(sil, lines, out=sil)
    box = int(box)
    if not 1 <= box <= 1023:
        raise ParamError(f"box must be in [1, 1023] pixels, got {box}")
    sil = _smooth(sil, box, _nonneg("line_blur", line_blur, 1000.0), _nonneg("line_strength", line_strength, 100.0))

    value = cv2.multiply(sil, interior)
    if bleed > 0:
        _nonneg("bleed", bleed, 10.0)
        _nonneg("bleed_fibres", bleed_fibres, 1.0)
        if not 0 < bleed_radius <= 1000:
            raise ParamError(f"bleed_radius must be in (0, 1000] pixels, got {bleed_radius}")
        f = None if fibres is None else _clip01(_plane("fibres", fibres), nan=0.0)
        value = _bleed_values(value, f, bleed, bleed_radius, bleed_fibres)
    rgb_out = _planar(h, w, 3) if out is None else out
    if paper_terms is None:
        paper_terms = ink_paper_terms(paper, (h, w), ink_color=ink_color, paper_tint=paper_tint)
    ta, tb = paper_terms
    if ta.shape[:2] != (h, w) or tb.shape[:2] != (h, w):
        raise ParamError(f"paper_terms are {ta.shape[:2]}, the frame is {(h, w)}")
    for c in range(3):
        o = rgb_out[..., c]
        if o.flags.c_contiguous and tb[..., c].flags.c_contiguous and ta[..., c].flags.c_contiguous:
            cv2.multiply(value, tb[..., c], dst=o)
            cv2.add(o, ta[..., c], dst=o)
        else:
            np.multiply(value, tb[..., c], out=o)
            o += ta[..., c]
    if return_layers:
        return rgb_out, {"diffuse": diffuse, "interior": interior, "silhouettes": sil, "value": value}
    return rgb_out
