"""Depth conventions: recognise background pixels and canonicalise depth.

Renderers mark "no surface" differently: Blender/Cycles writes ``1e10`` for
the sky, many renderers write 0, others +inf or NaN, others the far clip
distance. :func:`canonical_depth` turns all of these into one convention:
**background = +inf**, surfaces keep their (positive) depth along the view
axis, so ops can test ``np.isfinite(z)``.

Background policies (``background``):

========== ===================================================================
policy     background pixels
========== ===================================================================
``auto``   not finite, ``<= 0`` (negative depth is behind the camera: no
           visible surface), or ``>= 1e9`` (Blender's sky is ``1e10``)
``zero``   ``== 0``, and every non-finite value
``inf``    non-finite values only (+inf, -inf, NaN)
``far``    ``>= far`` (the ``far`` argument, e.g. the camera's far clip), and
           non-finite values
a number   ``>= that number`` (e.g. ``"1e5"``), and non-finite values
========== ===================================================================

NaN is background under every policy; so is -inf (it is not a depth).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParamError
from ._strips import row_slices

__all__ = ["DEPTH_BACKGROUNDS", "AUTO_FAR", "parse_depth_background", "background_mask", "canonical_depth"]

#: The named background policies (a number string is also accepted).
DEPTH_BACKGROUNDS = ("auto", "zero", "inf", "far")
#: Depths at or beyond this are background under ``"auto"``.
AUTO_FAR = 1e9


def parse_depth_background(background: str | float) -> str | float:
    """Validate a background policy: a name of :data:`DEPTH_BACKGROUNDS` or a threshold.

    Not from the seed: renderer conventions for "no surface" in a depth
    AOV, needed before the depth-buffer edge detection of seed §3.1.

    Parameters
    ----------
    background : str or float
        ``"auto"``, ``"zero"``, ``"inf"``, ``"far"``, or a number (or number
        string) > 0.

    Returns
    -------
    str or float
        The policy name (lower case) or the threshold as a float.

    Raises
    ------
    ParamError
        For anything else.

    Examples
    --------
    >>> parse_depth_background("Auto"), parse_depth_background("1e5"), parse_depth_background(100)
    ('auto', 100000.0, 100.0)
    """
    if isinstance(background, str):
        text = background.strip().lower()
        if text in DEPTH_BACKGROUNDS:
            return text
        try:
            value = float(text)
        except ValueError:
            raise ParamError(
                f"unknown depth background {background!r}: expected one of {', '.join(DEPTH_BACKGROUNDS)} "
                "or a depth threshold such as '1e5'"
            ) from None
    elif isinstance(background, (int, float)) and not isinstance(background, bool):
        value = float(background)
    else:
        raise ParamError(
            f"depth background must be a string or a number, got {type(background).__name__}"
        )
    if not (math.isfinite(value) and value > 0):
        raise ParamError(f"depth background threshold must be a finite number > 0, got {background!r}")
    return value


def background_mask(z: np.ndarray, *, background: str | float = "auto", far: float | None = None) -> np.ndarray:
    """Which pixels of a depth plane are background (no surface).

    Not from the seed: it assumes a depth buffer with a surface at every
    pixel (§3.1); real renderers mark the sky with 0, 1e10, +inf, NaN or
    the far clip, which this recognises.

    Parameters
    ----------
    z : ndarray
        Depth along the view axis (world units), any shape (normally
        ``(H, W)``), any float or integer dtype (float16 and integers are
        promoted to float32).
    background : str or float
        Policy (see the module docstring): ``"auto"``, ``"zero"``,
        ``"inf"``, ``"far"`` or a threshold > 0 (world units).
    far : float, optional
        The threshold of the ``"far"`` policy (required by it), world
        units, finite and > 0; ignored by the other policies.

    Returns
    -------
    ndarray
        bool, same shape as ``z``; True on background pixels.

    Raises
    ------
    ParamError
        Unknown policy, or ``"far"`` without ``far``.

    Examples
    --------
    >>> z = np.array([0.0, 2.0, 1e10, np.inf, np.nan, -1.0])
    >>> background_mask(z).tolist()
    [True, False, True, True, True, True]
    >>> background_mask(z, background="zero").tolist()
    [True, False, False, True, True, False]
    """
    policy = parse_depth_background(background)
    a = np.asarray(z)
    if a.dtype.kind != "f" or a.dtype.itemsize < 4:
        a = a.astype(np.float32)  # float16 cannot hold the thresholds
    bad = ~np.isfinite(a)
    with np.errstate(invalid="ignore"):
        if policy == "auto":
            return bad | (a <= 0) | (a >= AUTO_FAR)
        if policy == "zero":
            return bad | (a == 0)
        if policy == "inf":
            return bad
        if policy == "far":
            if far is None or not (math.isfinite(far) and far > 0):
                raise ParamError(f"depth background 'far' needs a finite far distance > 0, got {far!r}")
            return bad | (a >= far)
        return bad | (a >= policy)


def _canonical_already(a: np.ndarray, background: str | float, far: float | None) -> bool:
    """Whether a float32 plane holds +inf on its background and nothing else that the policy calls background."""
    bg = background_mask(a, background=background, far=far)
    return not bool(np.any(bg & ~np.isposinf(a)))


def canonical_depth(z: np.ndarray, *, background: str | float = "auto", far: float | None = None) -> np.ndarray:
    """A float32 copy of a depth plane with background set to +inf.

    Not from the seed: one depth convention for every renderer, so the
    edge detectors of seed §3.1 and the effects of §4.3 can test
    ``np.isfinite(z)``.

    Parameters
    ----------
    z : ndarray
        Depth along the view axis (world units), any shape and float dtype
        (float16 is promoted).
    background : str or float
        Policy (see the module docstring), as in :func:`background_mask`.
    far : float, optional
        Threshold of the ``"far"`` policy, world units, finite and > 0.

    Returns
    -------
    ndarray
        float32, same shape as ``z``; surfaces keep their depth (world
        units, > 0 under ``"auto"``), background is +inf. A float32 plane
        that is already canonical (whatever the policy calls background is
        +inf already) is not copied: a read-only view of it is returned.

    Examples
    --------
    >>> canonical_depth(np.array([[0.0, 3.5, 1e10, np.nan]])).tolist()
    [[inf, 3.5, inf, inf]]
    >>> canonical_depth(np.array([5.0, 50.0]), background="far", far=10.0).tolist()
    [5.0, inf]
    """
    a = np.asarray(z)
    if a.dtype == np.float32 and a.ndim and all(_canonical_already(v, background, far) for v in row_slices(a)):
        v = a.view()  # already canonical (the common case inside a graph, and a file with an inf sky): no copy
        v.flags.writeable = False
        return v
    out = np.empty(a.shape, np.float32)
    for src, dst in zip(row_slices(a), row_slices(out)):
        np.copyto(dst, src, casting="unsafe")
        dst[background_mask(src, background=background, far=far)] = np.inf
    return out
