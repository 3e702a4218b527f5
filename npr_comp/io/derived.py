"""AOVs and camera data a render lacks, derived from the passes it has.

:func:`read_aovs` calls :func:`derive_missing` after reading a frame. Only
what a graph *requires* is derived, and only where a sound derivation exists:

========== ============================================ ==========================
what       from                                         how
========== ============================================ ==========================
camera     the position pass (``P``, ``Position``)      :func:`~npr_comp.camera_solve.camera_from_positions`
normal     depth (and the camera, or an assumed fov)    :func:`~npr_comp.ops.derive.normals_from_depth`
id         depth and/or alpha                           :func:`~npr_comp.ops.derive.regions_from_depth`
shadow     beauty, albedo, normals (one sun)            :func:`~npr_comp.ops.derive.shadow_from_shading`
========== ============================================ ==========================

A renderer's own shadow pass (Blender's ``Shadow``, Arnold's
``shadow_matte``) is read as the ``shadow`` role and wins; without one, the
matte comes from the diffuse shading under the directional light fitted to
it (:func:`~npr_comp.ops.derive.fit_directional_light`), and that light is
published in ``npr:lights`` (named ``derived``) so the looks light the
scene as the matte was made. Derived channels are named ``derived.<role>...`` and
recorded in :attr:`~npr_comp.image.ImageMeta.derived` (role -> how), which
``npr-comp info`` and the run's log show.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..image import Camera

__all__ = ["DERIVABLE", "NORMAL_CHANNELS", "ID_CHANNEL", "SHADOW_CHANNEL", "DERIVED_LIGHT", "CameraSolve",
           "solve_camera", "derive_normals", "derive_ids", "derive_shadow"]

#: Roles :func:`read_aovs` can derive, and what each is derived from.
DERIVABLE: dict[str, str] = {
    "normal": "depth",
    "id": "depth and alpha",
    "shadow": "beauty, albedo and normals",
}
SHADOW_CHANNEL = "shadow.derived"
#: Name of the light fitted to the shading when a shadow matte is derived (published in ``npr:lights``).
DERIVED_LIGHT = "derived"
NORMAL_CHANNELS = ("derived.N.X", "derived.N.Y", "derived.N.Z")
#: Gaussian sigma, as a fraction of the frame height, that half-float depth is smoothed with before
#: normals are derived from it (0.6 %: 10 px on a 1556-line 2K frame).
HALF_DEPTH_SIGMA = 0.006
ID_CHANNEL = "derived.id"


@dataclass(frozen=True)
class CameraSolve:
    """A camera recovered from the position pass and how well it fits.

    Attributes
    ----------
    camera : Camera
        The recovered camera (no near/far).
    note : str
        One line for logs and ``npr-comp info``: the source and the
        reprojection error.
    """

    camera: Camera
    note: str


def solve_camera(position: np.ndarray, *, pixel_aspect: float = 1.0, refine: bool = False) -> CameraSolve | None:
    """The pinhole camera of a world-space position pass, or None when it cannot be solved.

    Parameters
    ----------
    position : ndarray
        ``(H, W, 3)`` world positions (Blender's sky is ``(0, 0, 0)``, which
        counts as no surface).
    pixel_aspect : float
        Pixel aspect ratio of the file.
    refine : bool
        Refine the DLT by least squares (SciPy). The plain DLT already
        reaches float32's noise floor on clean passes; refining pays on
        half-float or noisy positions (the reader asks for it on half P).
    """
    from ..camera_solve import camera_from_positions

    fit = camera_from_positions(position, pixel_aspect=pixel_aspect, refine=refine)
    if fit is None:
        return None
    yfov = f", yfov {np.degrees(fit.camera.yfov):.2f} deg" if fit.camera.yfov else ""
    note = (f"from the {fit.source}: reprojection rms {fit.rms_px:.2g} px, max {fit.max_px:.2g} px "
            f"over {fit.samples} pixels{yfov}")
    return CameraSolve(fit.camera, note)


def derive_normals(depth: np.ndarray, camera: Camera | None, pixel_aspect: float,
                   camera_note: str, *, quantized: bool = False) -> tuple[dict[str, np.ndarray], str]:
    """Camera-space normals from canonical depth: the three planes and how they were made.

    Parameters
    ----------
    depth : ndarray
        ``(H, W)`` canonical depth (background +inf).
    camera : Camera or None
        The file's (or recovered) camera; None: the assumed field of view of
        :func:`~npr_comp.ops.derive.normals_from_depth`.
    pixel_aspect : float
        Pixel aspect ratio.
    camera_note : str
        Where the camera came from (for the note).
    quantized : bool
        The depth was stored as half floats (about three digits): it is
        smoothed within each surface first (:func:`~npr_comp.ops.derive.smooth_depth`,
        sigma :data:`HALF_DEPTH_SIGMA` of the frame height), else its
        terraces give ringed normals.
    """
    from ..ops.derive import DEFAULT_YFOV, normals_from_depth, smooth_depth

    sigma = max(2.0, HALF_DEPTH_SIGMA * depth.shape[0]) if quantized else 0.0
    if sigma:
        depth = smooth_depth(depth, sigma)
    n = normals_from_depth(depth, camera=camera, pixel_aspect=pixel_aspect)
    if camera is not None and (camera.world_to_ndc is not None or camera.yfov):
        how = f"from depth, with the {camera_note} camera"
    else:
        how = f"from depth, assuming a {np.degrees(DEFAULT_YFOV):.0f} deg vertical field of view (no camera)"
    if sigma:
        how += f" (half-float depth smoothed over {sigma:.0f} px)"
    return {c: np.ascontiguousarray(n[..., i]) for i, c in enumerate(NORMAL_CHANNELS)}, how


def derive_ids(depth: np.ndarray | None, alpha: np.ndarray | None) -> tuple[dict[str, np.ndarray], str]:
    """Object regions (ids 1..K, background 0) from depth and/or alpha, and how they were made."""
    from ..ops.derive import regions_from_depth

    ids = regions_from_depth(depth, alpha)
    srcs = [w for w, a in (("depth", depth), ("alpha", alpha)) if a is not None]
    k = int(ids.max()) if ids.size else 0
    return {ID_CHANNEL: ids}, f"regions of {' and '.join(srcs)} ({k} found)"


def derive_shadow(beauty: np.ndarray, albedo: np.ndarray, normals: np.ndarray, space: str,
                  valid: np.ndarray | None, camera: Camera | None) -> tuple[dict[str, np.ndarray], dict, str] | None:
    """A shadow matte from the render's diffuse shading, the light it was fitted under, and how; None if no fit.

    Parameters
    ----------
    beauty, albedo : ndarray
        ``(H, W, 3)`` linear RGB.
    normals : ndarray
        ``(H, W, 3)`` normals as stored, in ``space`` (``"camera"`` or ``"world"``).
    space : str
        The normals' space: the fitted light's direction is given in it (and in
        camera space too when ``camera`` relates world to camera).
    valid : ndarray of bool, optional
        Surface pixels.
    camera : Camera or None
        The file's (or recovered) camera.

    Returns
    -------
    (planes, light, note) or None
        ``{SHADOW_CHANNEL: (H, W) visibility}``, an ``npr:lights`` entry named
        :data:`DERIVED_LIGHT`, and one line for the log.
    """
    from ..ops.derive import fit_directional_light, shadow_from_shading

    w = np.array([0.2126, 0.7152, 0.0722], np.float32)
    b, a = beauty @ w, albedo @ w
    fit = fit_directional_light(b, a, normals, valid=valid)
    if fit is None:
        return None
    matte = shadow_from_shading(b, a, normals, fit, valid=valid)
    d = [round(float(x), 4) for x in fit.direction]
    light: dict = {"name": DERIVED_LIGHT, "type": "directional", f"direction_{space}": d}
    if space == "world" and camera is not None and camera.world_to_camera is not None:
        c = np.asarray(camera.world_to_camera, np.float64)[:3, :3] @ fit.direction
        light["direction_camera"] = [round(float(x), 4) for x in c / np.linalg.norm(c)]
    note = (f"from the beauty over the albedo, under a directional light fitted to the shading: towards {d} "
            f"({space} space), ambient {fit.ambient:.2f}, gain {fit.gain:.2f}, {fit.inliers:.0%} of the pixels explained")
    return {SHADOW_CHANNEL: matte}, light, note


def pick(planes: Mapping[str, np.ndarray], names: Sequence[str]) -> np.ndarray | None:
    """The planes of ``names`` stacked channel-last (one name: the plane), or None if any is missing."""
    if not names or any(n not in planes for n in names):
        return None
    if len(names) == 1:
        return planes[names[0]]
    return np.stack([planes[n] for n in names], axis=-1)
