"""Layout: tiling images into a contact sheet (e.g. the seed's Fig. 64 comparison of shadow styles)."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from ..errors import ParamError

__all__ = ["contact_sheet"]


def contact_sheet(
    panels: Sequence[np.ndarray],
    *,
    columns: int = 0,
    gap: int = 8,
    background: Sequence[float] = (1.0, 1.0, 1.0, 1.0),
    labels: Sequence[str] = (),
    label_size: float = 0.5,
    label_color: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
) -> np.ndarray:
    """Tile RGBA panels left to right, top to bottom, with optional captions under them.

    Not from the seed: a presentation helper (the seed's Fig. 64 shows the
    stylized-shadow params side by side this way).

    Parameters
    ----------
    panels : sequence of ndarray
        ``(H_k, W_k, 4)`` float32 linear RGBA images (sizes may differ; each
        cell is as large as the largest panel).
    columns : int
        Panels per row, >= 0; 0 puts every panel in one row.
    gap : int
        Space between and around the panels, pixels, >= 0.
    background : sequence of 4 float
        Colour of the gaps, linear RGBA.
    labels : sequence of str
        A caption per panel (at most one per panel; empty strings draw none).
    label_size : float
        Caption size (OpenCV font scale), > 0.
    label_color : sequence of 4 float
        Caption colour, linear RGBA.

    Returns
    -------
    ndarray
        ``(H, W, 4)`` float32 sheet.

    Raises
    ------
    ParamError
        No panels, a panel that is not ``(H, W, 4)``, more labels than panels,
        or a negative size.

    Examples
    --------
    >>> a = np.zeros((2, 3, 4), np.float32); b = np.ones((2, 3, 4), np.float32)
    >>> s = contact_sheet([a, b], gap=1)
    >>> s.shape, s[1, 1].tolist(), s[1, 5].tolist(), s[0, 0].tolist()
    ((4, 9, 4), [0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0])
    """
    panels = [np.asarray(p, np.float32) for p in panels]
    if not panels:
        raise ParamError("contact_sheet needs at least one panel")
    for k, p in enumerate(panels):
        if p.ndim != 3 or p.shape[2] != 4:
            raise ParamError(f"panel {k} must be (H, W, 4) RGBA, got shape {p.shape}")
    if len(labels) > len(panels):
        raise ParamError(f"{len(labels)} captions for {len(panels)} panels")
    if columns < 0 or gap < 0 or not label_size > 0:
        raise ParamError(f"columns and gap must be >= 0 and label_size > 0, got {columns}, {gap}, {label_size}")
    cols = columns or len(panels)
    rows = -(-len(panels) // cols)
    ph = max(p.shape[0] for p in panels)
    pw = max(p.shape[1] for p in panels)
    cap = 0
    if any(labels):
        (_, th), base = cv2.getTextSize("Ag", cv2.FONT_HERSHEY_SIMPLEX, label_size, 1)
        cap = th + base + 6
    h = rows * (ph + cap) + (rows + 1) * gap
    w = cols * pw + (cols + 1) * gap
    out = np.empty((h, w, 4), np.float32)
    out[:] = np.asarray(background, np.float32)
    ink = np.zeros((h, w), np.uint8)  # captions as 8-bit coverage (OpenCV draws text into uint8)
    for k, p in enumerate(panels):
        r, c = divmod(k, cols)
        y0 = gap + r * (ph + cap + gap)
        x0 = gap + c * (pw + gap)
        out[y0:y0 + p.shape[0], x0:x0 + p.shape[1]] = p
        if k < len(labels) and labels[k]:
            (tw, th), _ = cv2.getTextSize(labels[k], cv2.FONT_HERSHEY_SIMPLEX, label_size, 1)
            org = (x0 + max(0, (pw - tw) // 2), y0 + ph + th + 3)
            cv2.putText(ink, labels[k], org, cv2.FONT_HERSHEY_SIMPLEX, label_size, 255, 1, cv2.LINE_AA)
    if cap:
        a = (ink.astype(np.float32) / 255.0)[..., None]
        out = out * (1.0 - a) + np.asarray(label_color, np.float32) * a
    return out.astype(np.float32, copy=False)
