"""Layout nodes: ``ContactSheet`` tiles the beauty of several inputs into one image (with labels)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import ParamError
from ..image import Image, ImageMeta
from ..ops import layout as ops
from ..registry import Context, Input, Param, node
from ._common import RGBA, get_rgba

_N = 8


def _labels_fit(p: Mapping[str, Any], connected: set[str]) -> list[str]:
    """No more captions than connected panels (a rule about the connections: run by validate)."""
    panels = sum(1 for i in range(_N) if f"image{i}" in connected)
    if len(p["labels"]) > panels:
        return [f"labels: {len(p['labels'])} captions for {panels} connected panels"]
    return []


@node(
    "ContactSheet",
    inputs=[Input(f"image{i}", needs=("beauty",), passthrough=False, required=i == 0,
                  doc="A panel (its beauty, R,G,B,A)." if i else "The first panel (required).")
            for i in range(_N)],
    params=[
        Param.int("columns", 0, min=0, max=_N, doc="Panels per row; 0: all in one row."),
        Param.int("gap", 8, min=0, max=1024, unit="px", pixel_sized=True, doc="Space between panels and around them."),
        Param.color("background", [1.0, 1.0, 1.0, 1.0], doc="Colour of the gaps (linear RGBA)."),
        Param.channels("labels", [], doc="A caption per panel (drawn under it); empty: none."),
        Param.float("label_size", 0.5, min=0.05, max=10.0, doc="Caption size (OpenCV font scale)."),
        Param.color("label_color", [0.0, 0.0, 0.0, 1.0], doc="Caption colour (linear RGBA)."),
    ],
    produces=("beauty",),
    category="layout",
    checks=[_labels_fit],
    version=1,
)
def contact_sheet(ctx: Context, image0: Image, image1: Image | None, image2: Image | None, image3: Image | None,
                  image4: Image | None, image5: Image | None, image6: Image | None, image7: Image | None, *,
                  columns: int, gap: int, background: list[float], labels: list[str], label_size: float,
                  label_color: list[float]) -> Image:
    """Tile the connected inputs' beauty left to right, top to bottom, with optional captions."""
    panels = [im for im in (image0, image1, image2, image3, image4, image5, image6, image7) if im is not None]
    if labels and len(labels) > len(panels):
        raise ParamError(f"{ctx.node}.labels: {len(labels)} captions for {len(panels)} connected panels")
    out = ops.contact_sheet([get_rgba(im, default=(0.0, 0.0, 0.0, 1.0)) for im in panels], columns=columns, gap=gap,
                            background=background, labels=labels, label_size=label_size, label_color=label_color)
    meta = ImageMeta(roles={"beauty": RGBA}, frame=image0.meta.frame, attributes=dict(image0.meta.attributes))
    return Image({c: np.ascontiguousarray(out[..., i]) for i, c in enumerate(RGBA)}, meta)
