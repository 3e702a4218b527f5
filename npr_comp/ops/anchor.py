"""Texture coordinates anchored on the surfaces, with a screen-space scale (seed §5, temporal coherence).

A texture projected through the screen (Lake's hatching, a paper grain) stays put while the scene
moves behind it: the "shower door". Anchoring the texture on the surfaces fixes that, but a plain
object-space texture shrinks with distance and stretches at grazing angles, which loses the 2D
look. These functions do what Bénard et al.'s dynamic textures (2009) do, per pixel:

* **planar projections of the world position** ``P`` (or a rest position ``Pref``), one per world
  axis, blended by the normal (``|N_k|^sharpness``, the usual tri-planar weights): the texture
  moves with the surface and a pixel's texture coordinate does not depend on the camera;
* **level of detail in octaves of depth**: at depth ``z`` a texel is ``scale`` screen pixels wide
  at the nearest level ``anchor_depth · ratio^n`` below ``z``; the two levels around ``z`` are
  blended by ``frac(log_ratio(z / anchor_depth))``. The spacing of the marks in screen pixels
  then stays within a factor ``ratio`` from near to far (Bénard's infinite zoom), and a pixel's
  coordinates change only when its depth does;
* **stroke directions carried into the texture**: a screen direction ``φ`` at a pixel is lifted to
  the surface's tangent plane along the view ray (the tangent that projects to ``φ``), and each
  projection gets that tangent's angle in its own texture frame, so rotated texture copies
  (:func:`~npr_comp.ops.pencil.hatching_layers`) still draw strokes along ``φ`` on screen.

Each projection × level is a :class:`TextureLayer`; a consumer samples its texture once per layer
and blends by the layer weights (they sum to 1 on every surface pixel).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ParamError
from .checks import check_choice

__all__ = ["TextureLayer", "SurfaceFrame", "surface_layers", "screen_layer", "layer_blend", "sample_tiled", "lod_levels", "rest_jacobian", "Anchoring", "ANCHORS", "LOD_RATIO", "TRIPLANAR_SHARPNESS"]

#: Depth ratio between two levels of detail: the marks' screen spacing stays within this factor
#: (sqrt 2: within ±19 % of its geometric mean; Bénard's octaves, 2, would give ±33 %).
LOD_RATIO = math.sqrt(2.0)
#: Exponent of the tri-planar weights ``|N_k|^s``: the blend between two projections spans about
#: ±6 degrees of normal around their diagonal.
TRIPLANAR_SHARPNESS = 12.0
#: Layer weights below this are dropped (and the rest renormalised): most pixels then sample one
#: projection at one or two levels, and a consumer skips the pixels a layer does not reach.
WEIGHT_FLOOR = 0.02
#: Points, depths and per-pixel changes at or beyond this magnitude (and NaN) count as no surface.
FAR_POINT = 1e15


@dataclass(frozen=True)
class TextureLayer:
    """One planar projection of a texture at one scale.

    Attributes
    ----------
    u, v : ndarray
        ``(H, W)`` float32 texture coordinates, texels (``v`` up on screen for :func:`screen_layer`).
    cos2, sin2 : ndarray
        ``(H, W)`` float32 ``cos 2θ``, ``sin 2θ`` of the wanted stroke angle ``θ`` in this layer's
        texture frame (measured from ``u`` towards ``v``; strokes are lines, so ``θ`` is mod π).
    weight : ndarray or None
        ``(H, W)`` float32 blend weight in [0, 1]; None: 1 everywhere (a single layer).
    """

    u: np.ndarray
    v: np.ndarray
    cos2: np.ndarray
    sin2: np.ndarray
    weight: np.ndarray | None = None


def screen_layer(u: np.ndarray, v: np.ndarray, angles: np.ndarray) -> TextureLayer:
    """The single layer of a texture projected through the screen (Lake): strokes at ``angles``.

    Parameters
    ----------
    u, v : ndarray
        ``(H, W)`` float32 screen texture coordinates, texels (x right, y up).
    angles : ndarray
        ``(H, W)`` float32 stroke angles, radians, counter-clockwise from screen x.
    """
    import cv2

    cos2, sin2 = cv2.polarToCart(None, np.ascontiguousarray(np.asarray(angles, np.float32) * np.float32(2.0)))
    return TextureLayer(u, v, cos2, sin2, None)


def _pow(x: np.ndarray, e: float) -> np.ndarray:
    """``x ** e`` for ``x >= 0``: by repeated squaring for an integer ``e`` (far faster than ``np.power``)."""
    if float(e).is_integer() and 1 <= e <= 64:
        n, out, sq = int(e), None, x
        while n:
            if n & 1:
                out = sq.copy() if out is None else out * sq
            n >>= 1
            if n:
                sq = sq * sq
        return out
    return np.power(x, np.float32(e))


def _unit_rows(a: np.ndarray) -> np.ndarray:
    n = np.sqrt(np.einsum("...i,...i->...", a, a))
    with np.errstate(invalid="ignore", divide="ignore"):
        out = a / n[..., None]
    return np.nan_to_num(out, nan=0.0, posinf=0.0, neginf=0.0)


@dataclass(frozen=True)
class SurfaceFrame:
    """What anchors a texture on the surfaces: the points seen, their normals and the camera.

    Parameters
    ----------
    position : ndarray
        ``(H, W, 3)`` world-space (or rest) positions of the surface seen at each pixel.
    normals : ndarray
        ``(H, W, 3)`` world-space normals (in the frame of ``position``).
    world_to_camera : ndarray
        ``(4, 4)`` camera matrix, column vectors, camera looking along -z, y up.
    focal : float
        Perspective: the focal length in pixels, ``(H / 2) / tan(yfov / 2)``; orthographic: pixels
        per world unit.
    orthographic : bool
        The camera is orthographic: one level of detail, no depth dependence.
    valid : ndarray of bool, optional
        ``(H, W)`` pixels on a surface; elsewhere (and where ``position`` or ``normals`` are not
        finite) the coordinates are 0.
    jacobian : ndarray, optional
        ``(H, W, 3, 2)`` the points' change per pixel, ``∂position/∂column`` and ``∂position/∂row``:
        given for points that are not world positions (a rest position ``Pref``, whose frame moves
        with the object), it carries the screen's stroke directions onto the surface, and ``normals``
        are then in the points' own frame; ``depth`` is needed with it.
    depth : ndarray, optional
        ``(H, W)`` depth along the view axis, for the levels of detail when ``jacobian`` is given.
    """

    position: np.ndarray
    normals: np.ndarray
    world_to_camera: np.ndarray
    focal: float
    orthographic: bool = False
    valid: np.ndarray | None = None
    jacobian: np.ndarray | None = None
    depth: np.ndarray | None = None

    def __post_init__(self) -> None:
        p = np.asarray(self.position)
        if p.ndim != 3 or p.shape[2] != 3:
            raise ParamError(f"position must be (H, W, 3), got shape {p.shape}")
        if np.shape(self.normals) != p.shape:
            raise ParamError(f"normals must be (H, W, 3) like the positions {p.shape}, got shape "
                             f"{np.shape(self.normals)}")
        m = np.asarray(self.world_to_camera, np.float64)
        if m.shape != (4, 4) or not np.all(np.isfinite(m)):
            raise ParamError(f"world_to_camera must be a finite (4, 4) matrix, got shape {m.shape}")
        if not (self.focal > 0 and math.isfinite(self.focal)):
            raise ParamError(f"focal must be a finite number > 0, got {self.focal}")
        if self.valid is not None and np.shape(self.valid) != p.shape[:2]:
            raise ParamError(f"valid must be (H, W) like the positions {p.shape[:2]}, got {np.shape(self.valid)}")
        if self.jacobian is not None:
            if np.shape(self.jacobian) != p.shape + (2,):
                raise ParamError(f"jacobian must be {p.shape + (2,)}, got {np.shape(self.jacobian)}")
            if np.shape(self.depth) != p.shape[:2] and not self.orthographic:
                raise ParamError(f"a jacobian needs the depth, (H, W) like the positions {p.shape[:2]}")


def surface_layers(surface: SurfaceFrame, angles: np.ndarray | float | None, *, scale: float = 1.0,
                   anchor_depth: float = 10.0, ratio: float = LOD_RATIO,
                   sharpness: float = TRIPLANAR_SHARPNESS) -> list[TextureLayer]:
    """Texture layers anchored on the surfaces, ``scale`` screen pixels per texel (see the module docstring).

    Parameters
    ----------
    surface : SurfaceFrame
        Positions, normals and camera of the frame.
    angles : ndarray or float or None
        ``(H, W)`` stroke angles on screen, radians, counter-clockwise from x (or one angle); None:
        a texture without strokes (a paper), whose layers' ``cos2``/``sin2`` are left at 1 and 0.
    scale : float
        Screen pixels per texel at the reference depth, > 0.
    anchor_depth : float
        Reference depth, world units, > 0: a level of detail has exactly ``scale`` pixels per texel
        at ``anchor_depth · ratio^n``. Only its position within an octave matters.
    ratio : float
        Depth ratio between levels, > 1.
    sharpness : float
        Exponent of the tri-planar weights, >= 1.

    Returns
    -------
    list of TextureLayer
        Up to 3 projections × 2 levels (layers no pixel uses are left out; weights under
        :data:`WEIGHT_FLOOR` are dropped), weights summing to 1 (off the surfaces the first layer
        takes the weight).

    Examples
    --------
    A plane facing the camera at depth 5, seen by a camera at the origin: one projection (z), and
    at the reference depth one level carries the whole weight (the other, weightless, is left
    out), with texels one pixel wide (a pixel is 5 / 500 world units there).

    >>> h = w = 8
    >>> p = np.zeros((h, w, 3), np.float32); p[..., 0] = np.arange(w) * 0.01; p[..., 2] = -5
    >>> n = np.zeros((h, w, 3), np.float32); n[..., 2] = 1
    >>> ls = surface_layers(SurfaceFrame(p, n, np.eye(4), focal=500.0), 0.0, anchor_depth=5.0)
    >>> len(ls), [round(float(l.weight.max()), 3) for l in ls]
    (1, [1.0])
    >>> round(float(ls[0].u[0, 1] - ls[0].u[0, 0]), 4), float(ls[0].cos2[0, 0])
    (1.0, 1.0)
    """
    for name, val in (("scale", scale), ("anchor_depth", anchor_depth)):
        if not (val > 0 and math.isfinite(val)):
            raise ParamError(f"{name} must be a finite number > 0, got {val}")
    if not (ratio > 1 and math.isfinite(ratio)):
        raise ParamError(f"ratio must be > 1, got {ratio}")
    if not sharpness >= 1:
        raise ParamError(f"sharpness must be >= 1, got {sharpness}")
    f32 = np.float32
    m = np.asarray(surface.world_to_camera, np.float64)
    focal, orthographic, valid = float(surface.focal), surface.orthographic, surface.valid
    pos = np.asarray(surface.position, f32)
    nrm = np.asarray(surface.normals, f32)
    h, w = pos.shape[:2]
    with np.errstate(invalid="ignore", over="ignore"):
        P = [np.ascontiguousarray(pos[..., i]) for i in range(3)]
        N = [np.ascontiguousarray(nrm[..., i]) for i in range(3)]
        n2 = N[0] * N[0] + N[1] * N[1] + N[2] * N[2]
        ok = (np.isfinite(n2) & (n2 > 1e-12) & (np.abs(P[0]) < FAR_POINT) & (np.abs(P[1]) < FAR_POINT)
              & (np.abs(P[2]) < FAR_POINT))  # NaN compares False
    if valid is not None:
        ok &= np.asarray(valid, bool)
    inv = np.where(ok, 1.0 / np.sqrt(np.where(ok, n2, 1.0)), 0.0).astype(f32, copy=False)
    P = [np.where(ok, c, f32(0)) for c in P]
    N = [np.where(ok, c * inv, f32(0)) for c in N]
    strokes = angles is not None
    phi = np.broadcast_to(np.asarray(angles if strokes else 0.0, f32), (h, w))
    cphi, sphi = (np.cos(phi), np.sin(phi)) if strokes else (None, None)
    Tw: list[np.ndarray] = []
    if surface.jacobian is not None:
        # points in their own frame (a rest position): the screen direction (y up) through the
        # points' change per pixel is the surface tangent drawn along φ
        if strokes:
            J = np.asarray(surface.jacobian, f32)
            J = np.where(np.abs(J) < FAR_POINT, J, f32(0))  # NaN, inf, huge: no change known
            Tw = [cphi * J[..., i, 0] - sphi * J[..., i, 1] for i in range(3)]
        z = np.ones((h, w), f32) if surface.depth is None else np.asarray(surface.depth, f32)
        ok &= orthographic or ((z > 0) & (z < FAR_POINT))
    else:
        R = m[:3, :3].astype(f32, copy=False)
        t = m[:3, 3].astype(f32, copy=False)

        def rot(v: list[np.ndarray], i: int, add: float = 0.0) -> np.ndarray:
            return R[i, 0] * v[0] + R[i, 1] * v[1] + R[i, 2] * v[2] + f32(add)

        Pc = [rot(P, i, t[i]) for i in range(3)]
        z = -Pc[2]
        ok &= orthographic or ((z > 0) & (z < FAR_POINT))
    if strokes and surface.jacobian is None:
        Nc = [rot(N, i) for i in range(3)]
        # the screen direction lifted onto the tangent plane along the view ray: T = d + λ v, N·T = 0
        if orthographic:
            view = [np.zeros((h, w), f32), np.zeros((h, w), f32), np.ones((h, w), f32)]
        else:
            with np.errstate(invalid="ignore", divide="ignore"):
                r = 1.0 / np.sqrt(Pc[0] * Pc[0] + Pc[1] * Pc[1] + Pc[2] * Pc[2])
            r = np.where(np.isfinite(r), r, f32(0)).astype(f32, copy=False)
            view = [c * r for c in Pc]
        nv = Nc[0] * view[0] + Nc[1] * view[1] + Nc[2] * view[2]
        nv = np.where(np.abs(nv) < 0.05, np.where(nv < 0, f32(-0.05), f32(0.05)), nv)  # grazing: bounded lift
        lam = (Nc[0] * cphi + Nc[1] * sphi) / nv
        T = [cphi - lam * view[0], sphi - lam * view[1], -lam * view[2]]
        Tw = [R[0, i] * T[0] + R[1, i] * T[1] + R[2, i] * T[2] for i in range(3)]  # camera -> world (R orthonormal)
    # levels of detail: texel size in world units at level n is anchor_depth ratio^n scale / focal
    texel, lod_w = lod_levels(np.where(ok, z, f32(anchor_depth)), focal, scale=scale, anchor_depth=anchor_depth,
                              orthographic=orthographic, ratio=ratio)
    # tri-planar weights |N_k|^s, the negligible ones (< 2 %) dropped so most pixels sample 1 projection
    a = [_pow(np.abs(c), sharpness) for c in N]
    a_sum = a[0] + a[1] + a[2]
    with np.errstate(invalid="ignore", divide="ignore"):
        tri = [np.where(a_sum > 0, c / a_sum, f32(0)) for c in a]
    tri = [np.where(c < WEIGHT_FLOOR, f32(0), c) for c in tri]
    kept = tri[0] + tri[1] + tri[2]
    with np.errstate(invalid="ignore", divide="ignore"):
        tri = [np.where(ok & (kept > 0), c / kept, f32(0)) for c in tri]
    lod_w = [np.where(c < WEIGHT_FLOOR, 0.0, c) for c in lod_w]
    if len(lod_w) == 2:
        tot = lod_w[0] + lod_w[1]
        lod_w = [c / tot for c in lod_w]
    layers: list[TextureLayer] = []
    planes = ((1, 2), (2, 0), (0, 1))  # axis k's texture frame (u, v): cyclic, so no projection is mirrored
    first = True
    flat_c2, flat_s2 = (None, None) if strokes else (np.ones((h, w), f32), np.zeros((h, w), f32))
    for k, (iu, iv) in enumerate(planes):
        if not tri[k].any() and not (first and k == 2):
            continue
        sgn = np.where(N[k] < 0, f32(-1), f32(1))
        if strokes:
            tu, tv = Tw[iu] * sgn, Tw[iv]  # u mirrored on the back side so (u, v) keeps the surface's orientation
            t2 = tu * tu + tv * tv
            with np.errstate(invalid="ignore", divide="ignore"):
                c2 = np.where(t2 > 1e-30, (tu * tu - tv * tv) / t2, f32(1)).astype(f32, copy=False)
                s2 = np.where(t2 > 1e-30, f32(2) * tu * tv / t2, f32(0)).astype(f32, copy=False)
        else:
            c2, s2 = flat_c2, flat_s2
        pu, pv = P[iu] * sgn, P[iv]
        for lvl in range(len(lod_w)):
            wgt = tri[k] * lod_w[lvl]
            if first:
                wgt = np.where(ok, wgt, 1.0)
                first = False
            elif not wgt.any():
                continue
            inv_t = (1.0 / texel[lvl]).astype(f32, copy=False)
            layers.append(TextureLayer(u=pu * inv_t, v=pv * inv_t, cos2=c2, sin2=s2, weight=wgt.astype(f32, copy=False)))
    return layers


def rest_jacobian(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The change of a point pass per pixel and the normals it implies, edge-aware.

    Per pixel and axis, the one-sided difference (to the next or the previous pixel) of smaller
    size, so a pixel on a silhouette takes its own surface's; the normal is
    ``∂p/∂column × (-∂p/∂row)`` (towards the viewer for a right-handed frame).

    Parameters
    ----------
    points : ndarray
        ``(H, W, 3)`` points (e.g. a rest position ``Pref``); non-finite: no surface.

    Returns
    -------
    jacobian : ndarray
        ``(H, W, 3, 2)`` float64 ``∂p/∂column``, ``∂p/∂row`` (0 where neither neighbour is on a surface).
    normals : ndarray
        ``(H, W, 3)`` float64 unit normals (0 where unknown).

    Examples
    --------
    >>> yy, xx = np.mgrid[0:4, 0:5].astype(float)
    >>> p = np.dstack([2 * xx, -yy, np.zeros_like(xx)])
    >>> j, n = rest_jacobian(p)
    >>> j[2, 2].tolist(), (n[2, 2] + 0.0).tolist()
    ([[2.0, 0.0], [0.0, -1.0], [0.0, 0.0]], [0.0, 0.0, 1.0])
    """
    p = np.asarray(points, np.float64)
    if p.ndim != 3 or p.shape[2] != 3:
        raise ParamError(f"points must be (H, W, 3), got shape {p.shape}")
    p = np.where(np.abs(p) < FAR_POINT, p, np.nan)  # inf, huge: no surface
    jac = np.zeros(p.shape + (2,))
    for k, axis in ((0, 1), (1, 0)):
        fwd = np.full(p.shape, np.nan)
        bwd = np.full(p.shape, np.nan)
        if axis == 1:
            fwd[:, :-1] = p[:, 1:] - p[:, :-1]
            bwd[:, 1:] = p[:, 1:] - p[:, :-1]
        else:
            fwd[:-1] = p[1:] - p[:-1]
            bwd[1:] = p[1:] - p[:-1]
        nf = np.where(np.isfinite(fwd).all(-1), np.einsum("...i,...i->...", np.nan_to_num(fwd), np.nan_to_num(fwd)), np.inf)
        nb = np.where(np.isfinite(bwd).all(-1), np.einsum("...i,...i->...", np.nan_to_num(bwd), np.nan_to_num(bwd)), np.inf)
        pick = np.where((nf <= nb)[..., None], fwd, bwd)
        jac[..., k] = np.nan_to_num(np.where(np.isfinite(np.minimum(nf, nb))[..., None], pick, 0.0))
    n = _unit_rows(np.cross(jac[..., 0], -jac[..., 1]))
    return jac, n


def lod_levels(depth: np.ndarray, focal: float, *, scale: float = 1.0, anchor_depth: float = 10.0,
               orthographic: bool = False, ratio: float = LOD_RATIO) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The two levels of detail around each pixel's depth: their texel sizes (world units) and weights.

    Level ``n`` has ``scale`` screen pixels per texel at depth ``anchor_depth · ratio^n``; a pixel at
    depth ``z`` blends levels ``floor(l)`` and ``floor(l) + 1``, ``l = log_ratio(z / anchor_depth)``,
    by ``1 - frac(l)`` and ``frac(l)``.

    Parameters
    ----------
    depth : ndarray
        ``(...)`` depth along the view axis, > 0 (other values: the reference depth).
    focal : float
        Focal length in pixels (perspective), or pixels per world unit (orthographic).
    scale, anchor_depth, orthographic, ratio
        As for :func:`surface_layers`.

    Returns
    -------
    texels : list of ndarray
        One (orthographic) or two arrays like ``depth``: world units per texel.
    weights : list of ndarray
        Their weights (summing to 1).

    Examples
    --------
    >>> t, w = lod_levels(np.array([10.0, 20.0]), 100.0, anchor_depth=10.0, ratio=2.0)
    >>> [a.tolist() for a in t], [a.tolist() for a in w]
    ([[0.1, 0.2], [0.2, 0.4]], [[1.0, 1.0], [0.0, 0.0]])
    """
    z = np.asarray(depth)
    ft = np.float32 if z.dtype == np.float32 else np.float64  # float32 in, float32 out
    z = z.astype(ft, copy=False)
    if orthographic:
        return [np.full(z.shape, scale / focal, ft)], [np.ones(z.shape, ft)]
    z = np.where(np.isfinite(z) & (z > 0), z, ft(anchor_depth))
    lev = np.log(z / ft(anchor_depth)) * ft(1.0 / math.log(ratio))
    n_lo = np.floor(lev + ft(1e-6 if ft is np.float32 else 1e-9))  # a depth exactly at a level belongs to it
    frac = np.clip(lev - n_lo, 0, 1)
    base = np.exp(n_lo * ft(math.log(ratio))) * ft(anchor_depth * scale / focal)
    return [base, base * ft(ratio)], [ft(1) - frac, frac]


def gather_rows(sel: np.ndarray, *arrays: np.ndarray) -> list[np.ndarray]:
    """The pixels ``sel`` (flat indices) of each ``(H, W)`` array, gathered into rows of up to 16384 (zero
    padded): OpenCV's remap wants each side of its maps below 32767, and a layer that weighs on a few
    pixels is then sampled only there."""
    n = len(sel)
    cols = max(1, min(n, 16384))
    rows = -(-n // cols)
    return [np.ascontiguousarray(np.pad(a.reshape(-1)[sel], (0, rows * cols - n)).reshape(rows, cols))
            for a in arrays]


def layer_blend(values: Sequence[np.ndarray], layers: Sequence[TextureLayer],
                mean: np.ndarray | float | None = None) -> np.ndarray:
    """``Σ weight_l · values_l`` (a single weightless layer: its values as they are).

    With ``mean`` (the textures' expected value), the blend keeps the textures' contrast:
    ``mean + Σ w_l (values_l - mean) / sqrt(Σ w_l²)`` (Bénard et al.'s variance-preserving blend:
    a plain average of two uncorrelated textures is greyer where both weigh half).

    Parameters
    ----------
    values : sequence of ndarray
        One ``(H, W)`` (or ``(H, W, C)``) array per layer, e.g. a texture sampled at the layer's coordinates.
    layers : sequence of TextureLayer
        The layers (their weights sum to 1).
    mean : ndarray or float, optional
        The textures' mean, broadcastable to the values; None: the plain weighted sum.

    Examples
    --------
    >>> a, b = np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]])
    >>> half = np.full((1, 2), 0.5)
    >>> ls = [TextureLayer(a, a, a, a, half), TextureLayer(a, a, a, a, half)]
    >>> layer_blend([a, b], ls).tolist(), np.round(layer_blend([a, b], ls, mean=0.5).astype(float), 3).tolist()
    ([[0.5, 0.5]], [[0.5, 0.5]])
    >>> np.round(layer_blend([a, a], ls, mean=0.5).astype(float), 3).tolist()   # correlated: contrast amplified by sqrt 2
    [[1.207, -0.207]]
    """
    if len(values) != len(layers):
        raise ParamError(f"layer_blend: {len(values)} values for {len(layers)} layers")
    if len(layers) == 1 and layers[0].weight is None:
        return values[0]

    def wt(layer: TextureLayer, like: np.ndarray) -> np.ndarray | float:
        if layer.weight is None:
            return 1.0
        return layer.weight[..., None] if like.ndim == layer.weight.ndim + 1 else layer.weight

    out = np.zeros(np.shape(values[0]), np.float32)
    if mean is None:
        for val, layer in zip(values, layers):
            out += wt(layer, val) * val
        return out
    m = np.asarray(mean, np.float32)
    w2 = np.zeros(np.shape(values[0]), np.float32)
    for val, layer in zip(values, layers):
        wk = wt(layer, val)
        out += wk * (val - m)
        w2 += np.square(wk)
    return (m + out / np.sqrt(np.maximum(w2, np.float32(1e-12)))).astype(np.float32)


def sample_tiled(texture: np.ndarray, layers: Sequence[TextureLayer], *, mirror: bool = False,
                 keep_contrast: bool = False) -> np.ndarray:
    """A tileable texture sampled through texture layers (wrapped, bilinear), blended by their weights.

    Parameters
    ----------
    texture : ndarray
        ``(h, w)`` or ``(h, w, C)`` float32 periodic texture (e.g. :func:`~npr_comp.ops.paper.xuan_paper`);
        texel ``(u, v)`` is column ``u``, row ``v`` (mod the size).
    layers : sequence of TextureLayer
        Coordinates in texels (:func:`surface_layers`; their angles are not used).
    mirror : bool
        Tile by mirroring (``0 1 2 1 0 1 2 ...``): seamless for a texture that is not periodic
        (a scanned or procedural sheet), at the cost of mirror symmetry at the tile's scale.
    keep_contrast : bool
        Blend the layers around the texture's mean, keeping its contrast (:func:`layer_blend`).

    Returns
    -------
    ndarray
        ``(H, W)`` or ``(H, W, C)`` float32.

    Examples
    --------
    >>> tex = np.arange(4, dtype=np.float32).reshape(2, 2)
    >>> u = np.array([[0.0, 1.0, 2.0, 3.0]], np.float32); v = np.zeros_like(u)
    >>> sample_tiled(tex, [TextureLayer(u, v, u, v)]).tolist()
    [[0.0, 1.0, 0.0, 1.0]]
    >>> u3 = np.array([[0.0, 1.0, 2.0, 3.0]], np.float32)
    >>> sample_tiled(np.arange(3, dtype=np.float32)[None], [TextureLayer(u3, v, u3, v)], mirror=True).tolist()
    [[0.0, 1.0, 2.0, 1.0]]
    """
    import cv2

    tex = np.ascontiguousarray(np.asarray(texture, np.float32))
    if tex.ndim not in (2, 3) or tex.shape[0] < 1 or tex.shape[1] < 1:
        raise ParamError(f"texture must be (h, w) or (h, w, C), got shape {tex.shape}")
    th, tw = tex.shape[:2]
    # one wrapped texel of padding: in-range coordinates and a replicated border sample it periodically
    pad = np.concatenate([tex, tex[:1]], axis=0)
    pad = np.ascontiguousarray(np.concatenate([pad, pad[:, :1]], axis=1))

    def fold(x: np.ndarray, n: int) -> np.ndarray:
        if not mirror:
            return x - np.floor(x / np.float32(n)) * np.float32(n)
        if n == 1:
            return np.zeros_like(x)
        period = np.float32(2 * (n - 1))
        m = x - np.floor(x / period) * period
        return np.float32(n - 1) - np.abs(m - np.float32(n - 1))  # a triangle wave over 0 .. n-1

    chans = tex.shape[2:]
    size = layers[0].u.size if layers else 0
    if len(layers) == 1 and layers[0].weight is None:
        return cv2.remap(pad, fold(layers[0].u, tw), fold(layers[0].v, th), cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)
    mean = (tex.reshape(-1, tex.shape[2]).mean(axis=0) if tex.ndim == 3 else np.float32(tex.mean())).astype(np.float32)
    m = mean if keep_contrast else np.zeros_like(mean)
    acc = np.zeros((size,) + chans, np.float32)
    w2 = np.zeros(size, np.float32)
    for layer in layers:
        wts = np.ones(size, np.float32) if layer.weight is None else layer.weight.reshape(-1)
        sel = np.flatnonzero(wts)  # only where the layer weighs
        n = len(sel)
        if not n:
            continue
        u, v = gather_rows(sel, layer.u, layer.v)
        got = cv2.remap(pad, fold(u, tw), fold(v, th), cv2.INTER_LINEAR,
                        borderMode=cv2.BORDER_REPLICATE).reshape((-1,) + chans)[:n]
        wk = wts[sel]
        acc[sel] += (wk[:, None] if chans else wk) * (got - m)
        w2[sel] += wk * wk
    if keep_contrast:
        scale = 1.0 / np.sqrt(np.maximum(w2, np.float32(1e-12)))
        acc *= scale[:, None] if chans else scale
    return (acc + m).reshape(layers[0].u.shape + chans).astype(np.float32)


#: Where a texture is fixed: ``screen`` (projected through the screen) or ``surface`` (:func:`surface_layers`).
ANCHORS = ("screen", "surface")


@dataclass(frozen=True)
class Anchoring:
    """Where a node's texture is fixed, as knobs (e.g. InkWash's ``paper_anchor`` and ``anchor_depth``).

    Parameters
    ----------
    anchor : str
        One of :data:`ANCHORS`.
    anchor_depth : float
        ``surface``: the reference depth of :func:`surface_layers`, world units, > 0.

    Examples
    --------
    >>> Anchoring("surface").anchor_depth
    10.0
    >>> Anchoring("paper")
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: anchor must be one of screen, surface, got 'paper'
    """

    anchor: str = "screen"
    anchor_depth: float = 10.0

    def __post_init__(self) -> None:
        check_choice("anchor", self.anchor, ANCHORS)
        if not (self.anchor_depth > 0 and math.isfinite(self.anchor_depth)):
            raise ParamError(f"anchor_depth must be > 0, got {self.anchor_depth}")
