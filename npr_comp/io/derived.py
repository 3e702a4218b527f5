"""AOVs and camera data a render lacks, derived from the passes it has.

:func:`read_aovs` calls :func:`derive_missing` after reading a frame. Only
what a graph *requires* is derived, and only where a sound derivation exists:

========== ============================================ ==========================
what       from                                         how
========== ============================================ ==========================
camera     the position pass (``P``, ``Position``)      :func:`~npr_comp.camera_solve.camera_from_positions`
normal     depth (and the camera, or an assumed fov)    :func:`~npr_comp.ops.derive.normals_from_depth`
id         depth and/or alpha                           :func:`~npr_comp.ops.derive.regions_from_depth`
========== ============================================ ==========================

A renderer's own shadow pass (Blender's ``Shadow``, Arnold's
``shadow_matte``) is not derived: the role detection already reads it as the
``shadow`` role. Derived channels are named ``derived.<role>...`` and
recorded in :attr:`~npr_comp.image.ImageMeta.derived` (role -> how), which
``npr-comp info`` and the run's log show.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..image import Camera

__all__ = ["DERIVABLE", "NORMAL_CHANNELS", "ID_CHANNEL", "CameraSolve", "solve_camera", "derive_normals",
           "derive_ids"]

#: Roles :func:`read_aovs` can derive, and what each is derived from.
DERIVABLE: dict[str, str] = {
    "normal": "depth",
    "id": "depth and alpha",
}
NORMAL_CHANNELS = ("derived.N.X", "derived.N.Y", "derived.N.Z")
#: Gaussian sigma, as a fraction of the frame height, that half-float depth is smoothed with before
#: normals are derived from it (0.6 %: 10 px on a 1556-line 2K frame).
HALF_DEPTH_SIGMA = 0.006
#: Reprojection error (pixels) of the plain DLT above which the camera is refined by least squares.
REFINE_ABOVE_PX = 0.01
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


def solve_camera(position: np.ndarray, *, pixel_aspect: float = 1.0) -> CameraSolve | None:
    """The pinhole camera of a world-space position pass, or None when it cannot be solved.

    Parameters
    ----------
    position : ndarray
        ``(H, W, 3)`` world positions (Blender's sky is ``(0, 0, 0)``, which
        counts as no surface).
    pixel_aspect : float
        Pixel aspect ratio of the file.
    """
    from ..camera_solve import camera_from_positions

    # The plain DLT already reaches float32's noise floor on clean passes; the (slower, SciPy) refinement only
    # pays on noisy or half-float positions.
    fit = camera_from_positions(position, pixel_aspect=pixel_aspect, refine=False)
    if fit is None or fit.rms_px > REFINE_ABOVE_PX:
        refined = camera_from_positions(position, pixel_aspect=pixel_aspect)
        fit = refined if refined is not None and (fit is None or refined.rms_px < fit.rms_px) else fit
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


def real_alpha(alpha: np.ndarray | None) -> bool:
    """Whether an alpha plane carries coverage (some pixel below 0.999), not an opaque film's all-1."""
    if alpha is None:
        return False
    a = np.asarray(alpha)
    return bool(np.any(a < 0.999))


def pick(planes: Mapping[str, np.ndarray], names: Sequence[str]) -> np.ndarray | None:
    """The planes of ``names`` stacked channel-last (one name: the plane), or None if any is missing."""
    if not names or any(n not in planes for n in names):
        return None
    if len(names) == 1:
        return planes[names[0]]
    return np.stack([planes[n] for n in names], axis=-1)
