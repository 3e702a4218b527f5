"""The public pipeline :func:`stylized_shadow`: ``S = f(G_alpha * D)`` of one light (seed §4.3.3, eq 31).

Checks the stylization controls (the option groups check themselves:
:mod:`~npr_comp.ops.shadows.options`), computes ``D`` (at the proxy resolution, in world
units, per surface label as asked), filters it and applies the transfer
function; :func:`_segmented_distance` is the per-label branch.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from ...errors import ParamError
from ..checks import check_choice
from .matte import lit_mask
from .distance import downsample_lit, signed_distance64
from .filters import gaussian, shadow_edge_aware_blur, shadow_transfer
from .geometry import downsample_scale, fill_nearest, resize_guide, to_world
from .options import ContactHardening, ShadowAovs, ShadowDistance

__all__ = ["stylized_shadow"]


#: Where the penumbra lies (:func:`stylized_shadow`'s ``penumbra``, the StylizedShadow node's knob).
PENUMBRA_MODES = ("inside", "centered")


def stylized_shadow(visibility: np.ndarray, aovs: ShadowAovs = ShadowAovs(),
                    distance: ShadowDistance = ShadowDistance(), contact: ContactHardening = ContactHardening(), *,
                    inflation: float = 0.0, brightness: float = 0.0, softness: float = 0.0,
                    abstraction: float = 0.0, penumbra: str = "inside", keep_area: bool = False,
                    info: dict | None = None) -> np.ndarray:
    """Stylized shadowing function ``S = f(G_alpha * D)`` of one light (seed §4.3.3, eq 31; DeCoro et al. 2007).

    Steps: threshold the matte, signed L_p-averaged distance ``D``
    (:func:`lp_distance`, as ``distance`` says), clamp ``D`` to ``+-(image
    diagonal + 1)``, filter with a Gaussian of std ``abstraction``
    (``G_alpha``), apply :func:`shadow_transfer`. Multiply the light's direct
    term by the result (eq 31; the ``ApplyShadow`` node). The four
    stylization controls ``i``, ``b``, ``s``, ``alpha`` are keywords; the
    per-pixel inputs, the distance's settings and the contact hardening come
    as option objects (:mod:`~npr_comp.ops.shadows.options`;
    :func:`stylized_shadow_options` builds them from flat keywords).

    Parameters
    ----------
    visibility : ndarray
        ``(H, W)`` shadow matte, 1 lit, 0 occluded (see :func:`lp_distance`).
    aovs : ShadowAovs
        Per-pixel inputs, each optional: the receiving surface's world
        ``scale`` (``i`` and ``s`` become world lengths), surface
        ``segments`` (no leaking across labels), an edge-aware ``guide``
        (with ``guide_sigma``) replacing ``G_alpha``, and the
        ``occluder_distance`` that ``contact`` uses.
    distance : ShadowDistance
        How ``D`` is computed: ``p``, ``method``, ``tolerance``, ``proxy``
        (as in :func:`lp_distance`). With ``proxy = k`` the whole chain runs
        at ``1/k`` resolution with ``alpha / k``; the filtered distance is
        upsampled and ``f`` applied at full resolution with ``i`` and ``s``
        in full-resolution pixels.
    contact : ContactHardening
        Softness and brightness varying with ``aovs.occluder_distance``
        ``t``: ``s(x) = softness + softness_gain t(x)``,
        ``b(x) = 1 - (1 - brightness) exp(-t(x) / brightness_falloff)``;
        off without an occluder distance.
    inflation : float
        ``i``, pixels (world units with ``aovs.scale``): the shadow grows
        outward by ``i``; ``i < 0`` shrinks it. Any finite value.
    brightness : float
        ``b`` in [0, 1]: light level of full shadow (indirect light).
    softness : float
        ``s >= 0``, pixels (world units with ``aovs.scale``): penumbra width,
        inside the inflated boundary; 0 = hard edge.
    abstraction : float
        ``alpha >= 0``, pixels: std of the Gaussian on ``D``; larger values
        simplify the shadow's shape; 0 = none.
    penumbra : str
        One of :data:`PENUMBRA_MODES`: ``inside`` (the seed's form: the ramp runs
        from ``D = i - s`` to ``i``, all inside the inflated shadow, so a shadow
        thinner than ``s`` never darkens fully) or ``centered`` (from
        ``i - s/2`` to ``i + s/2``, centred on the inflated boundary: thin
        shadows keep their core, and the shadow looks ``s/2`` larger).
    keep_area : bool
        With ``abstraction``, keep each shadow's area: the blur rounds a shape
        and shrinks a convex one (a 301 px disk becomes 241 px at ``alpha = 4``
        and vanishes at 8); each shadow's filtered distance is shifted so that
        its zero level encloses as many pixels as the matte's shadow did
        (:func:`keep_shadow_areas`).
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
    >>> stylized_shadow(v, distance=ShadowDistance(method="edt"), inflation=2.0, brightness=0.25).tolist()
    [[0.25, 0.25, 0.25, 0.25, 0.25, 1.0, 1.0, 1.0]]
    """
    p, method, tol, proxy = distance.p, distance.method, distance.tolerance, distance.proxy
    scale, segments, guide = aovs.scale, aovs.segments, aovs.guide
    guide_sigma, occluder_distance = aovs.guide_sigma, aovs.occluder_distance
    softness_gain, brightness_falloff = contact.softness_gain, contact.brightness_falloff
    if not math.isfinite(float(inflation)):
        raise ParamError(f"inflation must be finite, got {inflation!r}")
    if not (0.0 <= float(brightness) <= 1.0):
        raise ParamError(f"brightness must be in [0, 1], got {brightness!r}")
    for name, v in (("softness", softness), ("abstraction", abstraction)):
        if not (0.0 <= float(v) < math.inf):
            raise ParamError(f"{name} must be finite and >= 0, got {v!r}")
    check_choice("penumbra", penumbra, PENUMBRA_MODES)
    lit = lit_mask(visibility)
    h, w = lit.shape
    info = {} if info is None else info
    clamp = math.hypot(h, w) + 1.0
    alpha = float(abstraction)

    def blur(dd: np.ndarray, a: float, g: np.ndarray | None) -> np.ndarray:
        if g is not None and a > 0:
            return shadow_edge_aware_blur(dd, g, sigma=a, guide_sigma=guide_sigma)
        return gaussian(dd, a)

    k = proxy if (h > 1 or w > 1) else 1
    if segments is None:
        if k > 1:
            lit_s = downsample_lit(lit, k)
            hs, ws = lit_s.shape
            d = signed_distance64(lit_s, p, method, tol, 1, info, math.hypot(hs, ws) + 1.0)
            fs = 0.5 * (h / hs + w / ws)
            g_s = None if guide is None else resize_guide(guide, (hs, ws))
            if scale is None:
                d = blur(d.astype(np.float32), alpha / fs, g_s) * np.float32(fs)
                lim = clamp
            else:
                # world units at the proxy resolution: D in full-resolution pixels (x fs) times the
                # world size of a full-resolution pixel, averaged over each proxy pixel's footprint
                d = np.clip(d.astype(np.float32) * np.float32(fs), -clamp, clamp)
                sc_s = downsample_scale(scale, (h, w), (hs, ws))
                d = blur(to_world(d, sc_s, clamp), alpha / fs, g_s)
                lim = clamp * float(np.nanmax(sc_s))
            d = cv2.resize(d, (w, h), interpolation=cv2.INTER_LINEAR)
            np.clip(d, -lim, lim, out=d)
            info["proxy_shape"] = (hs, ws)
        else:
            d = signed_distance64(lit, p, method, tol, 1, info, clamp).astype(np.float32)
            if scale is not None:
                d = to_world(d, scale, clamp)
            d = blur(d, alpha, guide)
    else:
        d = _segmented_distance(lit, np.asarray(segments), p, method, tol, k, alpha, scale, guide, blur, info)
    if keep_area and alpha > 0:
        d = keep_shadow_areas(d, lit)
    s_map: float | np.ndarray = float(softness)
    b_map: float | np.ndarray = float(brightness)
    if occluder_distance is not None and contact.active:
        t = fill_nearest(np.asarray(occluder_distance, np.float64), lit)
        if softness_gain > 0:
            s_map = float(softness) + float(softness_gain) * t
        if brightness_falloff > 0:
            b_map = 1.0 - (1.0 - float(brightness)) * np.exp(-t / float(brightness_falloff))
    infl: float | np.ndarray = float(inflation)
    if penumbra == "centered":  # the ramp centred on the inflated boundary
        infl = float(inflation) + 0.5 * s_map
    return shadow_transfer(d, inflation=infl, brightness=b_map, softness=s_map)


def keep_shadow_areas(d: np.ndarray, lit: np.ndarray) -> np.ndarray:
    """``d`` shifted, per shadow, so that each shadow's region ``d < 0`` has the matte's area.

    Each connected shadow of the matte (8-connected unlit pixels) owns the pixels nearer to it than
    to any other (a Voronoi cell, OpenCV's labelled distance transform); within its cell ``d`` is
    lowered by the constant that puts exactly as many pixels below 0 as the shadow has (half way
    between the two order statistics around that count).

    Parameters
    ----------
    d : ndarray
        ``(H, W)`` filtered signed distance, negative in shadow.
    lit : ndarray of bool
        ``(H, W)`` the matte's lit pixels (before any filtering).

    Returns
    -------
    ndarray
        ``(H, W)`` float32.

    Examples
    --------
    A 9-pixel shadow whose blurred distance lost 4 of its pixels gets them back:

    >>> lit = np.ones((1, 15), bool); lit[0, 3:12] = False
    >>> d = np.abs(np.arange(15) - 7.0) - 2.5          # only 5 pixels below 0
    >>> int((keep_shadow_areas(d, lit) < 0).sum())
    9
    """
    d = np.asarray(d, np.float32)
    lit = np.asarray(lit, bool)
    if lit.all():  # no shadow
        return d
    shadow = ~lit
    src = np.ascontiguousarray(lit.astype(np.uint8))
    _, cells = cv2.distanceTransformWithLabels(src, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_CCOMP)
    lab = cells.reshape(-1).astype(np.int64)
    flat = np.nan_to_num(d.reshape(-1), nan=0.0)
    n = int(lab.max()) + 1
    area = np.bincount(lab[shadow.reshape(-1)], minlength=n)  # each shadow's pixels
    size = np.bincount(lab, minlength=n)  # its cell's pixels
    order = np.lexsort((flat, lab))  # by cell, then by distance
    start = np.concatenate([[0], np.cumsum(size)[:-1]])
    k = np.clip(area, 1, np.maximum(size - 1, 1))
    lo = flat[order[np.minimum(start + k - 1, len(flat) - 1)]]
    hi = flat[order[np.minimum(start + k, len(flat) - 1)]]
    shift = np.where(area > 0, 0.5 * (lo + hi), 0.0).astype(np.float32)
    shift = np.where(area >= size, np.float32(0), shift)  # a cell all shadow: nothing to move
    return (d - shift[lab].reshape(d.shape)).astype(np.float32)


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
        d = signed_distance64(lit[r0:r1, c0:c1], p, method, tol, k, sub, clamp, valid=sub_m).astype(np.float32)
        if scale is not None:
            d = to_world(d, np.asarray(scale)[r0:r1, c0:c1], clamp)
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
