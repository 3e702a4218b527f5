"""Channel and colour nodes: Shuffle, Constant, Grade, Merge."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import ParamError
from ..image import ROLES, Image, ImageMeta
from ..ops import color as ops
from ..registry import Context, Input, Param, node
from ._common import RGBA, get_rgba, with_rgba


def _shuffle_sources(params: Mapping[str, Any]) -> list[str]:
    return [v for v in (params["mapping"] or {}).values() if isinstance(v, str)]


def _shuffle_checks(p: Mapping[str, Any]) -> list[str]:
    """Shuffle's mapping and roles have the documented shapes (run by validate as by the render)."""
    out = []
    m, roles = p["mapping"], p["roles"]
    if m is not None and not isinstance(m, Mapping):
        out.append("mapping: must be an object {output channel: input channel or number}")
    elif m:
        for k, v in m.items():
            if isinstance(v, bool) or not isinstance(v, (str, int, float)):
                out.append(f"mapping.{k}: expected an input channel name or a number, got {v!r}")
    if roles is not None and not isinstance(roles, Mapping):
        out.append("roles: must be an object {role: [channels]}")
    elif roles:
        for r, chans in roles.items():
            if r not in ROLES:
                out.append(f"roles.{r}: unknown role; roles: {', '.join(ROLES)}")
            elif not (isinstance(chans, str) or (isinstance(chans, list) and all(isinstance(c, str) for c in chans))):
                out.append(f"roles.{r}: expected a channel name or a list of names, got {chans!r}")
    return out


@node(
    "Shuffle",
    inputs=[Input("image", needs=_shuffle_sources, doc="Image whose channels are rearranged.")],
    params=[
        Param.json("mapping", {}, doc="Output channel -> input channel name or a constant number, e.g. {\"R\": \"Z\", \"A\": 1}."),
        Param.bool("keep", True, doc="Keep the input's other channels (false: only the mapped channels)."),
        Param.json("roles", {}, doc="Roles to set on the output: {role: [channels]}."),
    ],
    category="channels",
    checks=[_shuffle_checks],
)
def shuffle(ctx: Context, image: Image, *, mapping: Any, keep: bool, roles: Any) -> Image:
    """Rearrange channels: copy, rename or set constants (Nuke's Shuffle)."""
    if not isinstance(mapping, Mapping):
        raise ParamError("Shuffle.mapping must be an object {output channel: input channel or number}")
    planes = ops.shuffle_channels(image.channels, mapping, keep=False)
    new_roles = {}
    for r, chans in (roles or {}).items():
        if r not in ROLES:
            raise ParamError(f"Shuffle.roles: unknown role '{r}'; roles: {', '.join(ROLES)}")
        new_roles[r] = [chans] if isinstance(chans, str) else list(chans)
    if keep:
        return image.with_channels(planes, roles=new_roles)
    meta = image.meta.evolve(roles={**{r: tuple(c for c in v if c in planes) for r, v in image.meta.roles.items()},
                                    **{r: tuple(v) for r, v in new_roles.items()}})
    return Image(planes, meta)


@node(
    "Constant",
    inputs=[Input("format", passthrough=False, required=False, doc="Optional: take the size (and metadata) from this image.")],
    params=[
        Param.color("color", [0.0, 0.0, 0.0, 0.0], doc="RGBA colour, linear."),
        Param.int("width", 1920, min=1, max=65536, unit="px", doc="Width when no format input."),
        Param.int("height", 1080, min=1, max=65536, unit="px", doc="Height when no format input."),
    ],
    produces=("beauty",),
    category="channels",
)
def constant(ctx: Context, format: Image | None, *, color: list[float], width: int, height: int) -> Image:
    """A constant-colour RGBA image."""
    shape = format.shape if format is not None else (height, width)
    rgba = ops.constant(shape, color)
    meta = format.meta.evolve(roles={}) if format is not None else ImageMeta(frame=ctx.frame)
    return Image({c: rgba[..., i] for i, c in enumerate(RGBA)}, meta.evolve(roles={"beauty": RGBA}))


@node(
    "Grade",
    inputs=[
        Input("image", needs=("beauty",), doc="Image graded (its beauty)."),
        Input("mask", passthrough=False, required=False, doc="Optional mask: its alpha (or first channel) limits the grade."),
    ],
    params=[
        Param.color("blackpoint", 0.0, doc="Input black."),
        Param.color("whitepoint", 1.0, doc="Input white."),
        Param.color("lift", 0.0, doc="Output black."),
        Param.color("gain", 1.0, doc="Output white."),
        Param.color("multiply", 1.0, doc="Multiplier."),
        Param.color("offset", 0.0, doc="Offset."),
        Param.color("gamma", 1.0, min=1e-6, doc="Gamma (> 0)."),
        Param.bool("clamp", False, doc="Clamp the result to [0, 1]."),
        Param.bool("alpha", False, doc="Grade alpha too (default: RGB only)."),
        Param.float("mix", 1.0, min=0.0, max=1.0, doc="Blend with the input."),
    ],
    produces=("beauty",),
    category="color",
)
def grade(ctx: Context, image: Image, mask: Image | None, *, blackpoint: list[float], whitepoint: list[float],
          lift: list[float], gain: list[float], multiply: list[float], offset: list[float], gamma: list[float],
          clamp: bool, alpha: bool, mix: float) -> Image:
    """Nuke's Grade on the beauty: linear remap then gamma."""
    rgba = get_rgba(image)
    n = 4 if alpha else 3
    out = rgba.copy()
    out[..., :n] = ops.grade(rgba[..., :n], blackpoint=blackpoint[:n], whitepoint=whitepoint[:n], lift=lift[:n],
                             gain=gain[:n], multiply=multiply[:n], offset=offset[:n], gamma=gamma[:n], clamp=clamp)
    m = _mask_plane(mask)
    if mix != 1.0 or m is not None:
        t = np.float32(mix) * (m[..., None] if m is not None else 1.0)
        out = rgba + (out - rgba) * t
    return with_rgba(image, out)


def _mask_plane(mask: Image | None) -> np.ndarray | None:
    if mask is None:
        return None
    if "A" in mask:
        return np.clip(mask["A"], 0, 1)
    return np.clip(mask[mask.names[0]], 0, 1)


@node(
    "Merge",
    inputs=[
        Input("B", needs=("beauty",), doc="Background (input 0): its other channels pass through."),
        Input("A", needs=("beauty",), passthrough=False, doc="Foreground (input 1)."),
        Input("mask", passthrough=False, required=False, doc="Optional mask limiting the merge."),
    ],
    params=[
        Param.choice("operation", "over", ops.MERGE_OPERATIONS, doc="Compositing operation."),
        Param.float("mix", 1.0, min=0.0, max=1.0, doc="Blend of the result with B."),
    ],
    produces=("beauty",),
    category="composite",
)
def merge(ctx: Context, B: Image, A: Image, mask: Image | None, *, operation: str, mix: float) -> Image:
    """Composite A onto B (premultiplied RGBA): over, multiply, screen, plus, min, max, mix."""
    if A.shape != B.shape:
        raise ParamError(f"Merge: A is {A.shape[1]}x{A.shape[0]} but B is {B.shape[1]}x{B.shape[0]}")
    out = ops.merge(get_rgba(B), get_rgba(A), operation=operation, mix=mix, mask=_mask_plane(mask))
    return with_rgba(B, out)
