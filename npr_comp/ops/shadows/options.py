"""The option groups of :func:`~npr_comp.ops.shadows.stylized_shadow`: one frozen dataclass per concept (seed §4.3.3).

The four stylization controls of DeCoro et al. (inflation ``i``,
brightness ``b``, softness ``s``, abstraction ``alpha``) stay plain keywords
of :func:`~npr_comp.ops.shadows.stylized_shadow`; the rest comes grouped:
:class:`ShadowAovs` holds the per-pixel inputs (the receiving surface's world
scale, the surface labels, the edge-aware guide, the occluder distance);
:class:`ShadowDistance` how the signed L_p-averaged distance ``D`` is computed
(steps 1-2: ``p``, the method, its tolerance, the proxy resolution);
:class:`ContactHardening` how softness and brightness vary with the occluder
distance. Each checks its values when it is made, with the messages the
StylizedShadow node's ``validate`` shows (named after the node's knobs); the
node builds :class:`ShadowDistance` and :class:`ContactHardening` from its
flat knobs (:class:`~npr_comp.registry.ParamGroup`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ParamError
from ..checks import option_groups
from .matte import check_p, check_tolerance
from .distance import check_method, check_proxy

__all__ = ["ShadowAovs", "ShadowDistance", "ContactHardening", "stylized_shadow_options"]


@dataclass(frozen=True, eq=False)
class ShadowAovs:
    """The per-pixel inputs of a stylized shadow, all ``(H, W)`` the matte's size; each is optional.

    Parameters
    ----------
    scale : ndarray, optional
        Geometry-aware distances: ``(H, W)`` world units per pixel on the
        receiving surface (:func:`~npr_comp.ops.shadows.shadow_surface_scale`;
        NaN/inf/<= 0 = unknown, the nearest known value is used); ``D`` is
        converted to world units (``D scale``) before filtering, so ``i`` and
        ``s`` are world lengths (foreshortened with distance from the
        camera). First order: the scale at the receiving pixel, not a
        geodesic along the surface. With ``proxy = k`` the conversion happens
        at ``1/k`` resolution with ``scale`` area-averaged (NaN-aware) over
        each proxy pixel.
    segments : ndarray, optional
        ``(H, W)`` integer labels of surfaces
        (:func:`~npr_comp.ops.shadows.shadow_segments`): distances and blur do
        not leak across labels (each label is computed on its own; its
        outline is not a shadow boundary).
    guide : ndarray, optional
        ``(H, W)`` or ``(H, W, C)`` (C <= 4) float guide (normals, log depth):
        an edge-aware domain-transform filter of std ``abstraction`` replaces
        ``G_alpha`` (:func:`~npr_comp.ops.shadows.shadow_edge_aware_blur`).
    guide_sigma : float
        Range sigma of the guide (guide units), > 0.
    occluder_distance : ndarray, optional
        ``(H, W)`` distance from the receiver to the occluder (world units;
        NaN/inf where unknown, e.g. on lit pixels: the nearest known value is
        used), for :class:`ContactHardening`.

    Examples
    --------
    >>> ShadowAovs(guide_sigma=0.0)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: guide_sigma must be > 0, got 0.0
    """

    scale: np.ndarray | None = None
    segments: np.ndarray | None = None
    guide: np.ndarray | None = None
    guide_sigma: float = 0.1
    occluder_distance: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not self.guide_sigma > 0:
            raise ParamError(f"guide_sigma must be > 0, got {self.guide_sigma!r}")


@dataclass(frozen=True)
class ShadowDistance:
    """How the signed L_p-averaged distance ``D`` is computed (seed §4.3.3, steps 1-2; :func:`~npr_comp.ops.shadows.lp_distance`).

    Parameters
    ----------
    p : float
        The L_p averaging exponent, > 1 (stored as a float): larger follows
        the boundary more closely, smaller rounds its corners.
    method : str
        One of :data:`~npr_comp.ops.shadows.LP_DISTANCE_METHODS`.
    tolerance : float
        Relative error allowed on ``D``, in [1e-12, 0.5] (stored as a float).
    proxy : int
        Compute at ``1/proxy`` resolution, an integer >= 1. With ``proxy =
        k`` the whole chain runs at ``1/k`` resolution with ``alpha / k``;
        the filtered distance is upsampled and the transfer function applied
        at full resolution with ``i`` and ``s`` in full-resolution pixels.

    Examples
    --------
    >>> ShadowDistance(p=6, proxy=2)
    ShadowDistance(p=6.0, method='auto', tolerance=0.001, proxy=2)
    >>> ShadowDistance(p=1.0)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: p must be > 1 (p <= 1 makes the sum diverge), got 1.0
    """

    p: float = 8.0
    method: str = "auto"
    tolerance: float = 1e-3
    proxy: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "p", check_p(self.p))
        object.__setattr__(self, "method", check_method(self.method))
        object.__setattr__(self, "tolerance", check_tolerance(self.tolerance))
        object.__setattr__(self, "proxy", check_proxy(self.proxy))


@dataclass(frozen=True)
class ContactHardening:
    """Softness and brightness varying with the occluder distance ``t`` (``ShadowAovs.occluder_distance``).

    ``s(x) = softness + softness_gain t(x)`` and
    ``b(x) = 1 - (1 - brightness) exp(-t(x) / brightness_falloff)``: shadows
    sharp where they touch their occluder, softer and fainter away from it.
    Without an occluder distance both are off.

    Parameters
    ----------
    softness_gain : float
        Pixels (or world units, with ``ShadowAovs.scale``) of penumbra per
        world unit of occluder distance, >= 0 (0: off).
    brightness_falloff : float
        World units over which the shadow fades with occluder distance,
        >= 0 (0: off).

    Examples
    --------
    >>> ContactHardening(softness_gain=-1.0)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: softness_gain must be finite and >= 0, got -1.0
    """

    softness_gain: float = 0.0
    brightness_falloff: float = 0.0

    def __post_init__(self) -> None:
        for name in ("softness_gain", "brightness_falloff"):
            v = getattr(self, name)
            if not (0.0 <= float(v) < math.inf):
                raise ParamError(f"{name} must be finite and >= 0, got {v!r}")

    @property
    def active(self) -> bool:
        """Whether either variation is on."""
        return self.softness_gain > 0 or self.brightness_falloff > 0


#: :func:`~npr_comp.ops.shadows.stylized_shadow`'s own keywords (not in a group).
_OWN = ("inflation", "brightness", "softness", "abstraction", "penumbra", "keep_area", "info")


def stylized_shadow_options(**knobs: Any) -> tuple[ShadowAovs, ShadowDistance, ContactHardening]:
    """The three option objects of :func:`~npr_comp.ops.shadows.stylized_shadow` from flat keywords.

    The keywords are the fields of the groups: the StylizedShadow node's
    knobs ``p``, ``method``, ``tolerance``, ``proxy``, ``softness_gain``,
    ``brightness_falloff``, and :class:`ShadowAovs`' ``scale``, ``segments``,
    ``guide``, ``guide_sigma``, ``occluder_distance`` (the former keywords of
    ``stylized_shadow``). Unset ones keep their defaults. Pass the result
    positionally: ``stylized_shadow(v, *stylized_shadow_options(p=6),
    inflation=2)``.

    Raises
    ------
    ParamError
        A keyword that is none of these (with a did-you-mean; ``inflation``,
        ``brightness``, ``softness`` and ``abstraction`` are keywords of
        ``stylized_shadow`` itself), or a value a group refuses.

    Examples
    --------
    >>> aovs, distance, contact = stylized_shadow_options(p=6, method="edt", softness_gain=0.5)
    >>> distance.p, distance.method, contact.softness_gain, aovs.scale is None
    (6.0, 'edt', 0.5, True)
    >>> stylized_shadow_options(inflation=2)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: inflation: a keyword of stylized_shadow itself, not of an option group
    """
    own = [k for k in knobs if k in _OWN]
    if own:
        raise ParamError(f"{own[0]}: a keyword of stylized_shadow itself, not of an option group")
    return option_groups(knobs, (ShadowAovs, ShadowDistance, ContactHardening),  # type: ignore[return-value]
                         what="stylized_shadow option")
