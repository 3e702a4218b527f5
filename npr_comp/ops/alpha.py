"""Alpha conventions shared by the reader, the line detectors and the shading nodes.

Not from the seed: the seed's looks assume opaque renders. With a real
(anti-aliased, motion-blurred) alpha, a surface is visible where it covers
at least half the pixel, the same threshold everywhere (depth masking, object
regions, silhouettes), and an alpha that is 1 everywhere (an opaque film, such
as Blender's default) carries no coverage at all.
"""

from __future__ import annotations

import numpy as np

from ._strips import any_below

__all__ = ["COVERED", "OPAQUE", "is_real_alpha"]

#: Alpha at and above which a pixel shows its surface: the visible edge is the half-coverage contour.
COVERED = 0.5
#: An alpha with some pixel below this has real coverage (not an opaque film).
OPAQUE = 0.999


def is_real_alpha(alpha: np.ndarray | None) -> bool:
    """Whether an alpha plane carries coverage: some pixel below :data:`OPAQUE` (NaN counts as not).

    Examples
    --------
    >>> is_real_alpha(np.ones((2, 2))), is_real_alpha(np.array([[1.0, 0.4]])), is_real_alpha(None)
    (False, True, False)
    """
    if alpha is None:
        return False
    return any_below(alpha, OPAQUE)
