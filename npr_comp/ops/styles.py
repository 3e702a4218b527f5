"""Comic styles (seed §4.2.1): Spawn's soft cel shading and pseudo edges, Hellboy's
high-contrast shading (eq 23-24), Sin City's four modes and stylistic shadows.

Inputs are plain arrays: ``u`` is an intensity ``L·N`` (eq 24) or
``max(L·N, 0)``, masks are boolean ``(H, W)``, colours linear RGB.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import cv2
import numpy as np

from ..errors import ParamError
from .color import COLOR_MAX, finite_color
from .ramps import Ramp, color4, filtered_ramp, sample_ramp
from .styles_options import SPAWN_HATCHING, RampHatching, SoftCel, spawn_options

__all__ = [
    "soft_cel_ramp",
    "hatch_ramp",
    "SPAWN_HATCHING",
    "SoftCel",
    "RampHatching",
    "spawn_options",
    "spawn",
    "cap_hatch_width",
    "hellboy",
    "threshold_crossings",
    "ragged_coverage",
    "SIN_CITY_MODES",
    "sin_city",
    "stylistic_shadows",
]

SIN_CITY_MODES = ("silhouette", "inverse_silhouette", "foreground_shaded", "shaded")


def soft_cel_ramp(
    levels: Sequence[Any] = (0.2, 0.5, 0.8, 1.0),
    *,
    gradient: float = 0.35,
    pseudo_edges: bool = True,
    edge_width: float = 0.02,
    edge_color: Any = 0.0,
    smooth: bool = False,
) -> Ramp:
    """Spindler et al.'s soft cel ramp with pseudo edges (§4.2.1, Fig. 46).

    ``n = len(levels)`` bands spread uniformly over ``[0, 1]``; each band but
    the last is solid for its first ``1 - gradient`` part, then a gradient
    to the next band's level ("soft cel shading"). With ``pseudo_edges``
    a thin interval of ``edge_color`` (``edge_width`` wide, in ramp units)
    separates each solid part from its gradient.

    Parameters
    ----------
    levels : sequence
        Band colours (grey numbers or RGB), darkest first.
    gradient : float
        Fraction of each band given to the gradient, in [0, 1).
    pseudo_edges : bool
        Insert the thin dark intervals.
    edge_width : float
        Width of a pseudo edge on the ramp's axis (``L·N`` units).
    edge_color : colour
        Colour of the pseudo edges.
    smooth : bool
        Smoothstep gradients instead of linear ones.

    Returns
    -------
    Ramp
        The 1D texture over ``L·N`` in [0, 1] (sample it with
        :func:`~npr_comp.ops.ramps.sample_ramp` or a cel shader).

    Examples
    --------
    >>> r = soft_cel_ramp([0.2, 1.0], gradient=0.5, edge_width=0.05)
    >>> [round(p, 3) for p in r.positions]
    [0.0, 0.25, 0.3, 0.5]
    >>> [c[0] for c in r.colors], r.interpolation
    ([0.2, 0.0, 0.2, 1.0], ('constant', 'constant', 'linear', 'constant'))
    """
    n = len(levels)
    if n < 1:
        raise ParamError("soft_cel_ramp needs at least one level")
    if not 0 <= gradient < 1:
        raise ParamError(f"gradient must be in [0, 1), got {gradient}")
    band = 1.0 / n
    if pseudo_edges and gradient > 0 and not 0 < edge_width < band * gradient:
        raise ParamError(f"edge_width must be in (0, {band * gradient:.4g}) (less than a gradient), got {edge_width}")
    cols = [color4(c, f"levels[{k}]") for k, c in enumerate(levels)]
    ec = color4(edge_color, "edge_color")
    kind = "smooth" if smooth else "linear"
    pos: list[float] = []
    col: list[tuple[float, float, float, float]] = []
    interp: list[str] = []
    for k in range(n):
        start = k * band
        pos.append(start)
        col.append(cols[k])
        interp.append("constant")
        if k == n - 1 or gradient == 0:
            continue
        g = start + band * (1 - gradient)
        if pseudo_edges:
            pos += [g, g + edge_width]
            col += [ec, cols[k]]
            interp += ["constant", kind]
        else:
            pos.append(g)
            col.append(cols[k])
            interp.append(kind)
    return Ramp(tuple(pos), tuple(col), tuple(interp))


def hatch_ramp(lines: int = 6, *, limit: float = 0.55, width: float = 0.018, ink: float = 0.0,
               paper: float = 1.0) -> Ramp:
    """Cross-hatching with pseudo edges (§4.2.1, Fig. 47): thin ink intervals on the ``L·N`` axis.

    ``lines`` ink intervals of ``width`` evenly spaced over ``[0, limit]``
    (none above ``limit``: lit areas stay clean). Sampled with ``L·N`` the
    intervals become iso-illumination lines following the form; a second
    family from a rotated light crosses them (:mod:`npr_comp.nodes.styles`'s
    Spawn does that). The ramp is a grey multiplier (``paper`` / ``ink``).

    Parameters
    ----------
    lines : int
        Number of ink intervals (hatching lines), >= 1.
    limit : float
        Upper end of the hatched part of the ``L·N`` axis, in (0, 1]; the
        line ``j`` is centred at ``(j + 0.5) limit / lines``.
    width : float
        Width of each interval in ``L·N`` units, in ``(0, limit / lines)``.
    ink : float
        Grey level of the lines (0 = black).
    paper : float
        Grey level between and above the lines (1 = no change).

    Returns
    -------
    Ramp
        ``2 lines + 1`` constant stops, alternating ``paper`` and ``ink``.

    Examples
    --------
    >>> r = hatch_ramp(2, limit=0.5, width=0.02)
    >>> [round(p, 3) for p in r.positions]
    [0.0, 0.115, 0.135, 0.365, 0.385]
    >>> r(np.array([0.1, 0.125, 0.2, 0.9]))[:, 0].tolist()   # paper, ink, paper, paper above the limit
    [1.0, 0.0, 1.0, 1.0]
    """
    if lines < 1:
        raise ParamError(f"lines must be >= 1, got {lines}")
    if not 0 < limit <= 1:
        raise ParamError(f"limit must be in (0, 1], got {limit}")
    spacing = limit / lines
    if not 0 < width < spacing:
        raise ParamError(f"width must be in (0, {spacing:.4g}) (the line spacing), got {width}")
    pos, col = [0.0], [paper]
    for j in range(lines):
        c = (j + 0.5) * spacing
        pos += [c - width / 2, c + width / 2]
        col += [ink, paper]
    return Ramp(tuple(pos), tuple(color4(c, "hatch") for c in col), ("constant",) * len(pos))


def spawn(
    u: np.ndarray,
    *,
    valid: np.ndarray | None = None,
    u_cross: np.ndarray | None = None,
    material: np.ndarray | None = None,
    ramp: Ramp | None = None,
    cel: SoftCel = SoftCel(),
    hatching: RampHatching = RampHatching(),
    filter: str = "aa",
    aa_width: float = 1.0,
) -> np.ndarray:
    """McFarlane's Spawn look (Spindler et al.; seed §4.2.1, Fig. 46-47) from an intensity image.

    Soft cel shading with pseudo edges (``cel``: :func:`soft_cel_ramp`
    sampled at ``u``), times the material colour, times ramp hatching
    (``hatching``, Fig. 47): ``hatching.lines`` iso-``u`` ink lines below
    ``hatching.limit`` and, for mode ``cross``, a second family of
    iso-lines of ``(u_cross + 1) / 2`` (the intensity of a second, rotated
    light) where ``u < hatching.limit / 2``. A flat face (constant ``u``,
    gradient below 1e-4 per pixel) gets no hatching: iso-lines need a
    varying intensity.

    Settings copied from a Spawn node (its knob names) or written for the
    former flat keywords (``levels=``, ``hatch_lines=``, ...) become the
    two groups with :func:`~npr_comp.ops.styles_options.spawn_options`.

    Parameters
    ----------
    u : ndarray
        ``(H, W)`` float32 intensity ``L·N`` (eq 24; times a shadow matte,
        NaN where occluded counts as dark).
    valid : ndarray of bool, optional
        ``(H, W)`` surface pixels; elsewhere the ramp's background (black).
    u_cross : ndarray, optional
        ``(H, W)`` ``L·N`` of the cross-hatching light (required for mode ``cross``).
    material : ndarray, optional
        ``(H, W, 3)`` float32 linear RGB the bands multiply (an albedo).
    ramp : Ramp, optional
        Use this ramp instead of the soft-cel ramp ``cel`` generates (then
        ``cel`` is unused).
    cel : SoftCel
        The soft-cel ramp (:class:`~npr_comp.ops.styles_options.SoftCel`):
        levels, gradient, pseudo edges and ``edge_max_width``, the widest a
        pseudo edge may be drawn in pixels (0: no limit), with the generated
        ramp only. A pseudo edge is an interval of ``L·N``, so on a flat
        face whose ``L·N`` falls in it (a floor, a wall) it would flood the
        whole face; limited, it stays a line along the band boundary,
        ``edge_width / |∇u|`` pixels wide up to this, and a face with a
        constant ``L·N`` gets none.
    hatching : RampHatching
        Ramp hatching with pseudo edges
        (:class:`~npr_comp.ops.styles_options.RampHatching`): mode ``none``,
        ``lines`` or ``cross``, number, width and upper limit of the lines.
    filter : {"nearest", "linear", "aa"}
        Ramp filtering (:data:`~npr_comp.ops.ramps.RAMP_FILTERS`).
    aa_width : float
        Band-edge width in pixels for ``filter="aa"``.

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32 linear RGB.

    Examples
    --------
    >>> flat = np.full((3, 4), 0.66, np.float32)  # a floor right on the third pseudo edge (0.65-0.67)
    >>> float(spawn(flat, filter="nearest")[1, 1, 0]), round(float(spawn(flat, filter="nearest", cel=SoftCel(edge_max_width=3))[1, 1, 0]), 3)
    (0.0, 0.802)
    >>> u = np.tile(np.linspace(0, 1, 8, dtype=np.float32), (2, 1))
    >>> cel, hatching = spawn_options(pseudo_edges=False, hatching="lines", hatch_lines=2)
    >>> rgb = spawn(u, filter="nearest", cel=cel, hatching=hatching)
    >>> rgb.shape, bool(rgb[0, 0, 0] <= rgb[0, -1, 0]), float(rgb[0, -1, 0])
    ((2, 8, 3), True, 1.0)
    """
    u = np.asarray(u, np.float32)
    if u.ndim != 2:
        raise ParamError(f"u must be (H, W), got shape {u.shape}")
    surf = np.ones(u.shape, bool) if valid is None else np.asarray(valid, bool)
    limit = ramp is None and cel.pseudo_edges and cel.edge_max_width > 0
    if ramp is None:
        ramp = soft_cel_ramp(cel.levels, gradient=cel.gradient, pseudo_edges=cel.pseudo_edges,
                             edge_width=cel.edge_width, edge_color=cel.edge_color)
    r = filtered_ramp(ramp, filter, 0)
    aa = aa_width if filter == "aa" else 0.0
    rgb = np.array(sample_ramp(r, u, aa_width=aa, valid=surf, channels=3))
    # |∇u| over the surface, for the pseudo-edge limit, the hatching's fade and cap and the flat test
    grad = _surface_gradient(u, surf) if limit or hatching.mode != "none" else None
    if limit:
        _limit_pseudo_edges(rgb, u, surf, grad, ramp, cel, filter, aa)
    if material is not None:
        rgb *= material
    if hatching.mode == "none":
        return rgb
    hr = hatch_ramp(hatching.lines, limit=hatching.limit, width=hatching.width)
    h1 = np.array(sample_ramp(hr, u, aa_width=aa, valid=surf, channels=3)[..., 0])
    spacing = hatching.limit / hatching.lines
    if hatching.max_width > 0:
        h1 = _cap_width(h1, u, surf, grad, [(j + 0.5) * spacing for j in range(hatching.lines)], hatching.max_width)
    if filter == "aa":
        h1 = fade_fine_hatching(h1, u, surf, spacing, hatching.width, hatching.limit, grad=grad)
    if hatching.mode == "cross":
        if u_cross is None:
            raise ParamError("hatching='cross' needs u_cross, the L·N of the cross-hatching light")
        # second family: evenly spaced iso-lines of (N·L2 + 1) / 2 for a light rotated about the view axis
        u2 = np.array(u_cross, np.float32)
        u2 += np.float32(1.0)
        u2 *= np.float32(0.5)
        n2 = max(2, hatching.lines)
        hr2 = hatch_ramp(n2, limit=1.0, width=min(hatching.width, 0.5 / n2))
        h2 = np.array(sample_ramp(hr2, u2, aa_width=aa, valid=surf, channels=3)[..., 0])
        grad2 = _surface_gradient(u2, surf) if hatching.max_width > 0 or filter == "aa" else None
        if hatching.max_width > 0:
            h2 = _cap_width(h2, u2, surf, grad2, [(j + 0.5) / n2 for j in range(n2)], hatching.max_width)
        if filter == "aa":
            h2 = fade_fine_hatching(h2, u2, surf, 1.0 / n2, min(hatching.width, 0.5 / n2), 1.0, grad=grad2)
        dark = u < np.float32(hatching.limit * 0.5)
        h1 = np.where(dark, np.minimum(h1, h2), h1)
    # iso-lines need a varying L·N: a flat face (constant L·N) gets no hatching instead of a solid ink fill
    flat = grad < 1e-4
    h1[flat] = 1.0
    rgb *= h1[..., None]
    return rgb


#: Screen spacing of hatch lines, pixels: below the first :func:`spawn` fades them towards their mean
#: tone, and at the second they are all mean (lines closer than a pixel can only alias).
HATCH_FADE_PX = (2.0, 1.0)


def fade_fine_hatching(h: np.ndarray, u: np.ndarray, surf: np.ndarray, spacing: float, width: float,
                       limit: float, *, grad: np.ndarray | None = None) -> np.ndarray:
    """Hatch lines faded to their mean tone where they come closer than 2 px on screen (all mean at 1 px).

    The lines are iso-lines of ``u``, ``spacing`` apart on its axis, so ``spacing / |∇u|`` pixels
    apart on screen; below ``limit`` an ink line of ``width`` covers ``width / spacing`` of the
    axis, so the pattern's mean tone there is ``1 - width / spacing``. Where several lines fall in
    a pixel it shows that mean, not whichever line its centre hits: the moiré of a sphere's dark
    side, where ``L·N`` changes fastest. Lines 2 px apart or more are left exactly as they are.

    Parameters
    ----------
    h : ndarray
        ``(H, W)`` the sampled hatch ramp (1 paper, 0 ink).
    u : ndarray
        ``(H, W)`` the ramp coordinate the lines are iso-lines of.
    surf : ndarray of bool
        ``(H, W)`` surface pixels (only these feed the gradient).
    spacing, width, limit : float
        Of the lines on the ``u`` axis (:func:`hatch_ramp`).
    grad : ndarray, optional
        ``(H, W)`` ``|∇u|`` over the surface when the caller has it already
        (default: computed here).

    Returns
    -------
    ndarray
        ``(H, W)`` float32.

    Examples
    --------
    >>> u = np.tile(np.linspace(0, 0.5, 8, dtype=np.float32), (3, 1))   # lines 0.1 apart, 0.07 per pixel
    >>> h = np.zeros((3, 8), np.float32)
    >>> out = fade_fine_hatching(h, u, np.ones((3, 8), bool), 0.1, 0.02, 1.0)
    >>> round(float(out[1, 4]), 3)   # 1.4 px apart: 60 % of the way to the mean tone 0.8
    0.48
    """
    if grad is None:
        grad = _surface_gradient(u, surf)
    with np.errstate(divide="ignore", invalid="ignore"):
        px = np.float32(spacing) / grad
    hi, lo = HATCH_FADE_PX
    f = np.clip((np.nan_to_num(px, nan=np.inf, posinf=np.inf) - lo) / (hi - lo), 0.0, 1.0).astype(np.float32)
    mean = np.where(u < np.float32(limit), np.float32(1.0 - width / spacing), np.float32(1.0))
    return np.where(f >= 1.0, h, mean + f * (h - mean)).astype(np.float32)


def cap_hatch_width(h: np.ndarray, u: np.ndarray, surf: np.ndarray, centres: Sequence[float],
                    max_px: float) -> np.ndarray:
    """Hatch lines' ink limited to about ``max_px / 2`` pixels either side of their centre lines.

    A line centred at ``u = c`` lies ``d = |u - c| / |∇u|`` pixels from a
    pixel, so its ink is kept in full up to ``max_px / 2`` pixels and fades
    out over the next pixel (``clip(max_px / 2 + 1 - d, 0, 1)``, which
    leaves the anti-aliased edge of a line up to ``max_px`` wide alone):
    thin lines are untouched, bit for bit, and where the lighting has an
    extremum or a saddle (``|∇u| -> 0``, the lines of a torus meeting) a
    line stays a line instead of an ink blot. A constant ``u`` has no line.

    Parameters
    ----------
    h : ndarray
        ``(H, W)`` the sampled hatch ramp (1 paper, 0 ink).
    u : ndarray
        ``(H, W)`` the coordinate the lines are iso-lines of.
    surf : ndarray of bool
        ``(H, W)`` surface pixels (only these feed the gradient; the others keep ``h``).
    centres : sequence of float
        The lines' centres on the ``u`` axis.
    max_px : float
        Widest line, pixels (> 0).

    Returns
    -------
    ndarray
        ``(H, W)`` float32.

    Examples
    --------
    >>> x = np.linspace(-1, 1, 41, dtype=np.float32)
    >>> u = np.tile(0.3 + 0.2 * x * np.abs(x), (3, 1))   # |∇u| -> 0 at the middle column
    >>> h = np.where(np.abs(u - 0.3) < 0.01, 0.0, 1.0).astype(np.float32)   # the line there: 9 px wide
    >>> out = cap_hatch_width(h, u, np.ones(u.shape, bool), [0.3], 2.0)
    >>> h[1, 15:26].tolist()
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    >>> out[1, 15:26].round(2).tolist()   # |u - c| / |∇u| is the distance of the linearised lighting
    [1.0, 1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0]
    """
    u = np.asarray(u, np.float32)
    return _cap_width(h, u, surf, _surface_gradient(u, surf), centres, max_px)


def _cap_width(h: np.ndarray, u: np.ndarray, surf: np.ndarray, grad: np.ndarray, centres: Sequence[float],
               max_px: float) -> np.ndarray:
    """:func:`cap_hatch_width` with the surface gradient of ``u`` given."""
    d = _axis_distance(u, centres)
    with np.errstate(divide="ignore", invalid="ignore"):
        keep = np.clip(np.float32(max_px / 2 + 1.0) - d / grad, 0.0, 1.0)
    keep = np.nan_to_num(keep, nan=0.0)
    capped = (np.float32(1.0) - (np.float32(1.0) - h) * keep).astype(np.float32)
    return np.where(surf & (keep < 1.0), capped, h).astype(np.float32)


def _axis_distance(u: np.ndarray, centres: Sequence[float]) -> np.ndarray:
    """``min_c |u - c|`` per pixel, float32 (+inf for no centres): how far on the ``u`` axis the nearest line is."""
    d = np.full(u.shape, np.inf, np.float32)
    for c in centres:
        np.minimum(d, np.abs(u - np.float32(c)), out=d)
    return d


def _surface_gradient(u: np.ndarray, surf: np.ndarray) -> np.ndarray:
    """``|∇u|`` per pixel with only the surface pixels feeding it (the others read as 0)."""
    return _gradient_magnitude(np.where(surf, u, np.float32(0.0)))


def _gradient_magnitude(a: np.ndarray) -> np.ndarray:
    """``|∇a|`` per pixel (central differences, one-sided at the borders) as float32, for any size.

    ``np.gradient`` needs two samples along an axis: an axis of one pixel
    (a 1×N or N×1 image) has no variation along it, derivative 0. Non-finite
    values give NaN or inf there, without a RuntimeWarning.
    """
    a = np.asarray(a, np.float32)
    with np.errstate(invalid="ignore", over="ignore"):
        g = [np.gradient(a, axis=ax) if a.shape[ax] >= 2 else np.zeros(a.shape, np.float32) for ax in (0, 1)]
        return np.hypot(g[1], g[0]).astype(np.float32, copy=False)


def _limit_pseudo_edges(rgb: np.ndarray, u: np.ndarray, surf: np.ndarray, grad: np.ndarray, ramp: Ramp,
                        cel: SoftCel, filter: str, aa: float) -> None:
    """In place: pseudo-edge pixels farther than ``cel.edge_max_width / 2`` pixels from their band boundary
    take the plain soft-cel colour (the ramp without edges), so an edge stays a line however flat the face."""
    edge_width, max_px = cel.edge_width, cel.edge_max_width
    ec = color4(cel.edge_color, "edge_color")
    centres = [0.5 * (ramp.positions[i] + ramp.positions[i + 1]) for i in range(len(ramp.positions) - 1)
               if ramp.colors[i] == ec and ramp.interpolation[i] == "constant"]
    if not centres:
        return
    d = _axis_distance(u, centres)
    near = surf & (d < np.float32(edge_width))  # pixels an edge (or its anti-aliasing) may touch
    if not near.any():
        return
    reach = grad * np.float32(0.5 * max_px)  # L·N span of max_px / 2 px
    cut = near & (d >= reach)  # (a constant L·N, reach 0, keeps no edge at all)
    if cut.any():
        plain = filtered_ramp(soft_cel_ramp(cel.levels, gradient=cel.gradient, pseudo_edges=False), filter, 0)
        rgb[cut] = np.asarray(sample_ramp(plain, u, aa_width=aa, valid=surf, channels=3))[cut]


def hellboy(intensity: np.ndarray, threshold: float = 0.25) -> np.ndarray:
    """Brown's Hellboy shading (§4.2.1, eq 23): black below ``a``, else ``(i·0.5)² + 0.75`` (times white).

    Parameters
    ----------
    intensity : ndarray
        ``i = L·N`` (eq 24), float, any shape; NaN counts as dark; clipped
        to [-1, 1] (a cosine), so the result is finite for any input.
    threshold : float
        ``a``.

    Returns
    -------
    ndarray
        float32 grey level, same shape: 0 or in ``[0.75, 1]`` for ``i`` in [0, 1].

    Examples
    --------
    >>> hellboy(np.array([0.1, 0.25, 0.5, 1.0]), 0.25).tolist()
    [0.0, 0.765625, 0.8125, 1.0]
    """
    # an intensity is a cosine: clipped to [-1, 1] (an overflowed L·N of +-inf or 3e38 gives 1 or black, never
    # inf; NaN stays NaN, which is dark), so the output is always finite
    i = np.clip(np.asarray(intensity, np.float32), np.float32(-1.0), np.float32(1.0))
    lit = i >= np.float32(threshold)
    h = i * np.float32(0.5)
    return np.where(lit, h * h + np.float32(0.75), np.float32(0.0)).astype(np.float32)


def threshold_crossings(intensity: np.ndarray, threshold: float, *, valid: np.ndarray | None = None) -> np.ndarray:
    """Shadow-boundary pixels (§4.2.1, eq 24): where the intensity crosses ``a`` between 4-neighbours.

    The image-space form of Brown's edge test (one face above ``a``, the
    other below): a pixel is on the boundary when it is lit (``i >= a``)
    and a valid 4-neighbour is not. Only pixels where ``valid`` holds
    count (silhouettes are the outline's business).

    Parameters
    ----------
    intensity : ndarray
        ``(H, W)`` float intensity ``i = L·N`` (eq 24, in [-1, 1]); NaN
        pixels take part in no boundary.
    threshold : float
        ``a``, the clamping value of the interior shading (eq 23).
    valid : ndarray of bool, optional
        ``(H, W)`` surface pixels; None: every finite pixel.

    Returns
    -------
    ndarray
        ``(H, W)`` float32 mask (1 on boundary pixels, on the lit side).

    Examples
    --------
    >>> threshold_crossings(np.array([[0.1, 0.2, 0.6, 0.9]]), 0.5).tolist()
    [[0.0, 0.0, 1.0, 0.0]]
    """
    i = np.asarray(intensity, np.float32)
    if i.ndim != 2:
        raise ParamError(f"intensity must be (H, W), got shape {i.shape}")
    ok = np.isfinite(i) if valid is None else (np.asarray(valid, bool) & np.isfinite(i))
    lit = (i >= np.float32(threshold)) & ok
    dark = ~lit & ok
    e = np.zeros(i.shape, bool)
    e[:, :-1] |= lit[:, :-1] & dark[:, 1:]
    e[:, 1:] |= lit[:, 1:] & dark[:, :-1]
    e[:-1] |= lit[:-1] & dark[1:]
    e[1:] |= lit[1:] & dark[:-1]
    return e.astype(np.float32)


def ragged_coverage(edges: np.ndarray, *, width: float = 2.0, jitter: float = 0.0, scale: float = 12.0,
                    seed: int = 0) -> np.ndarray:
    """Coverage of lines along ``edges`` whose width wobbles with a seeded smooth noise (inked, ragged boundaries).

    ``coverage = clip(w(x)/2 + 0.5 - dist, 0, 1)`` with
    ``w(x) = width · (1 + jitter · n(x))``, ``n`` a smooth noise in [-1, 1]
    with features ``scale`` pixels wide, fixed by ``seed`` (the same every
    frame: no boiling). ``jitter = 0`` is a plain anti-aliased line.

    For the textured, ragged shadow outlines of Hellboy (seed §4.2.1,
    Fig. 49, step 4 of Brown's method, drawn along
    :func:`threshold_crossings`); the seed textures strokes, the noise is
    not from it.

    Parameters
    ----------
    edges : ndarray
        ``(H, W)`` float mask; values >= 0.5 are line pixels (NaN is not).
    width : float
        Mean line width, pixels, >= 0 (0: no line).
    jitter : float
        Relative width variation, in [0, 1] (0: constant width).
    scale : float
        Feature size of the noise, pixels, > 0.
    seed : int
        Random seed of the noise (non-negative).

    Returns
    -------
    ndarray
        ``(H, W)`` float32 coverage in [0, 1].

    Examples
    --------
    >>> e = np.zeros((1, 7), np.float32); e[0, 3] = 1
    >>> ragged_coverage(e, width=2).round(2).tolist()
    [[0.0, 0.0, 0.5, 1.0, 0.5, 0.0, 0.0]]
    >>> e = np.zeros((24, 24), np.float32); e[12, :] = 1
    >>> a, b = ragged_coverage(e, width=4, jitter=0.8, seed=1), ragged_coverage(e, width=4, jitter=0.8, seed=1)
    >>> bool(np.array_equal(a, b)), bool(a.sum(0).std() > 0)   # seeded; the width varies along the line
    (True, True)
    """
    e = np.asarray(edges, np.float32)
    if e.ndim != 2:
        raise ParamError(f"edges must be (H, W), got shape {e.shape}")
    if not width >= 0 or not 0 <= jitter <= 1:
        raise ParamError(f"width must be >= 0 and jitter in [0, 1], got {width}, {jitter}")
    on = np.nan_to_num(e) >= 0.5
    if width == 0 or not on.any():
        return np.zeros(e.shape, np.float32)
    d = cv2.distanceTransform(np.where(on, 0, 255).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    w = np.full(e.shape, width, np.float32)
    if jitter > 0:
        h, wd = e.shape
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x4E1B]))
        gh, gw = max(2, int(np.ceil(h / scale)) + 2), max(2, int(np.ceil(wd / scale)) + 2)
        g = rng.uniform(-1, 1, (gh, gw)).astype(np.float32)
        n = cv2.resize(g, (int(gw * scale), int(gh * scale)), interpolation=cv2.INTER_CUBIC)[:h, :wd]
        w *= 1 + jitter * np.clip(n, -1, 1)
    return np.clip(w / 2 + 0.5 - d, 0.0, 1.0).astype(np.float32)


def stylistic_shadows(rgb: np.ndarray, shadow: np.ndarray, foreground: np.ndarray, *,
                      surface: np.ndarray | None = None, shadow_color: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Sin City's stylistic shadows (§4.2.1, Fig. 43): black on foreground objects, inverted colour on background ones.

    With ``s = 1 - shadow`` (the occlusion), foreground pixels go to
    ``shadow_color`` and background pixels to ``1 - rgb``, blended by ``s``
    (soft or stylized mattes blend). Pixels outside ``surface`` keep their colour.

    Parameters
    ----------
    rgb : ndarray
        ``(H, W, 3)`` float32 the styled image, linear, in [0, 1] (NaN is 0,
        values are clipped to ``+-65504``: the result is finite).
    shadow : ndarray
        ``(H, W)`` float32 visibility, 1 lit, 0 in shadow (clipped to [0, 1];
        NaN counts as occluded, 0).
    foreground : ndarray of bool
        ``(H, W)`` foreground objects.
    surface : ndarray of bool, optional
        ``(H, W)`` pixels holding an object; others (the sky) keep their
        colour. None: every pixel.
    shadow_color : sequence of 3 float
        Linear RGB of the shadows on foreground objects (black in the comics).

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32, a new image.

    Examples
    --------
    >>> rgb = np.array([[[1.0, 1, 1], [0.2, 0.2, 0.2]]], np.float32)
    >>> [round(float(x), 3) for x in stylistic_shadows(rgb, np.zeros((1, 2)), np.array([[True, False]]))[0, :, 0]]
    [0.0, 0.8]
    >>> half = stylistic_shadows(rgb, np.full((1, 2), 0.5), np.array([[True, False]]), shadow_color=(1, 0, 0),
    ...                          surface=np.array([[True, False]]))
    >>> [[round(float(v), 3) for v in px] for px in half[0]]   # half-way to red; not a surface: unchanged
    [[1.0, 0.5, 0.5], [0.2, 0.2, 0.2]]
    """
    # NaN / inf / huge colours: 0 / +-65504 (clipped), so the blend stays finite
    rgb = np.clip(finite_color(np.asarray(rgb, np.float32)), np.float32(-COLOR_MAX), np.float32(COLOR_MAX))
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ParamError(f"rgb must be (H, W, 3), got shape {rgb.shape}")
    s = 1.0 - np.clip(np.nan_to_num(np.asarray(shadow, np.float32), nan=0.0), 0.0, 1.0)  # NaN: occluded
    if surface is not None:
        s = s * np.asarray(surface, bool)
    fg = np.asarray(foreground, bool)[..., None]
    target = np.where(fg, np.asarray(shadow_color, np.float32).ravel()[:3], 1.0 - rgb)
    return (rgb + (target - rgb) * s[..., None]).astype(np.float32)


def sin_city(
    mode: str,
    *,
    surface: np.ndarray,
    foreground: np.ndarray,
    shade: np.ndarray | None = None,
    shadow: np.ndarray | None = None,
    sky: Sequence[float] = (0.0, 0.0, 0.0),
    accent: np.ndarray | None = None,
    accent_rgb: np.ndarray | None = None,
) -> np.ndarray:
    """Frank Miller's Sin City modes (§4.2.1, Fig. 42) with stylistic shadows (Fig. 43).

    ======================  ===============================  =====================
    mode                    foreground                       background (and sky)
    ======================  ===============================  =====================
    ``silhouette``          black                            white
    ``inverse_silhouette``  white                            black
    ``foreground_shaded``   shaded (``shade``)               black
    ``shaded``              shaded                           shaded; sky ``sky``
    ======================  ===============================  =====================

    ``accent`` pixels (the few coloured objects of the comics) take
    ``accent_rgb`` instead; then :func:`stylistic_shadows` applies where a
    ``shadow`` matte is given.

    Parameters
    ----------
    mode : str
        One of :data:`SIN_CITY_MODES`.
    surface, foreground : ndarray of bool
        ``(H, W)``: pixels holding an object; foreground objects
        (foreground pixels outside ``surface`` count as background).
    shade : ndarray, optional
        ``(H, W)`` float32 black/white shading in [0, 1] (needed by the
        shaded modes; clipped, NaN is 0).
    shadow : ndarray, optional
        ``(H, W)`` float32 visibility in [0, 1] (1 lit; NaN occluded) for
        :func:`stylistic_shadows`.
    sky : sequence of 3 float
        Linear RGB of the pixels outside ``surface`` in the ``shaded`` mode.
    accent : ndarray of bool, optional
        ``(H, W)`` pixels of the coloured objects (only surface pixels count).
    accent_rgb : ndarray, optional
        ``(H, W, 3)`` float32 linear colour of the accent pixels (e.g. the
        beauty pass); both ``accent`` and ``accent_rgb`` are needed.

    Returns
    -------
    ndarray
        ``(H, W, 3)`` float32 linear RGB in [0, 1] (black and white, plus accents).

    Examples
    --------
    >>> surf = np.array([[True, True, False]]); fg = np.array([[True, False, False]])
    >>> sin_city("silhouette", surface=surf, foreground=fg)[0, :, 0].tolist()
    [0.0, 1.0, 1.0]
    >>> red = np.zeros((1, 3, 3), np.float32); red[..., 0] = 1
    >>> out = sin_city("shaded", surface=surf, foreground=fg, shade=np.array([[0.5, 1.0, 0.0]]), sky=(0.2, 0.2, 0.2),
    ...                accent=np.array([[False, True, False]]), accent_rgb=red)
    >>> [[round(float(v), 2) for v in px] for px in out[0]]   # shaded; accent; sky
    [[0.5, 0.5, 0.5], [1.0, 0.0, 0.0], [0.2, 0.2, 0.2]]
    """
    if mode not in SIN_CITY_MODES:
        raise ParamError(f"mode must be one of {', '.join(SIN_CITY_MODES)}, got {mode!r}")
    surf = np.asarray(surface, bool)
    fg = np.asarray(foreground, bool) & surf
    bg = ~fg
    h, w = surf.shape
    out = np.zeros((h, w, 3), np.float32)
    if mode in ("foreground_shaded", "shaded"):
        if shade is None:
            raise ParamError(f"mode {mode!r} needs the shading")
        sh = np.clip(np.nan_to_num(np.asarray(shade, np.float32)), 0, 1)
    if mode == "silhouette":
        out[bg] = 1.0
    elif mode == "inverse_silhouette":
        out[fg] = 1.0
    elif mode == "foreground_shaded":
        out[fg] = sh[fg][:, None]
    else:
        out[surf] = sh[surf][:, None]
        out[~surf] = np.asarray(sky, np.float32).ravel()[:3]
    if accent is not None and accent_rgb is not None:
        a = np.asarray(accent, bool) & surf
        out[a] = np.asarray(accent_rgb, np.float32)[a]
    if shadow is not None:
        out = stylistic_shadows(out, shadow, fg, surface=surf)
    return out

