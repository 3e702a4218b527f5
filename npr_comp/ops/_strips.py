"""Whole-plane tests and copies done in row strips, so their temporaries stay in the CPU's cache.

Not from the seed. A numpy expression over an 8192² float32 plane makes
256 MiB temporaries (a 64 MiB mask per comparison), which are fresh memory
for every frame (page faults) and go through main memory; the same work in
strips of about :data:`STRIP_PX` pixels keeps its temporaries in the cache
and reuses them, and the tests stop at the first strip that decides them.
The results are exactly those of the whole-plane expressions.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

__all__ = ["STRIP_PX", "STRIPS_ABOVE", "row_slices", "all_finite", "any_below"]

#: Pixels per strip: a quarter of a million (1 MiB of float32).
STRIP_PX = 1 << 18
#: Planes of up to this many elements are done whole (they fit the cache anyway).
STRIPS_ABOVE = 1 << 20


def row_slices(a: np.ndarray) -> Iterator[np.ndarray]:
    """Views of ``a`` along its first axis holding about :data:`STRIP_PX` elements each (``a`` itself when small).

    Parameters
    ----------
    a : ndarray
        Any shape; a 0-d array or one of at most :data:`STRIPS_ABOVE`
        elements is yielded whole.

    Examples
    --------
    >>> [v.shape for v in row_slices(np.zeros((3, 2)))]
    [(3, 2)]
    >>> len(list(row_slices(np.zeros((2048, 1024), np.float32))))
    8
    """
    if a.ndim == 0 or a.size <= STRIPS_ABOVE or len(a) < 2:
        yield a
        return
    rows = max(1, STRIP_PX // max(1, a.size // len(a)))
    for r0 in range(0, len(a), rows):
        yield a[r0:r0 + rows]


def all_finite(a: np.ndarray) -> bool:
    """``np.isfinite(a).all()``, strip by strip, stopping at the first non-finite value.

    Examples
    --------
    >>> all_finite(np.array([1.0, 2.0])), all_finite(np.array([[1.0, np.inf]]))
    (True, False)
    """
    return all(bool(np.isfinite(v).all()) for v in row_slices(np.asarray(a)))


def any_below(a: np.ndarray, value: float) -> bool:
    """``np.any(a < value)``, strip by strip, stopping at the first strip with such a value (NaN is not below).

    Examples
    --------
    >>> any_below(np.array([[1.0, 0.4]]), 0.5), any_below(np.array([np.nan, 1.0]), 0.5)
    (True, False)
    """
    return any(bool(np.any(v < value)) for v in row_slices(np.asarray(a)))
