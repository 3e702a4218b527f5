"""Pencil node (seed §4.1): tonal-art-map hatching that follows the form, on paper (eq 16–17, Fig. 25–34)."""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import ChannelError, InputError, ParamError
from ..image import Image
from ..ops import pencil as ops
from ..registry import CAMERA, Context, Input, Param, ParamGroup, node
from ._common import foreground_ids as _fg_ids
from ._common import anchor_params, get_ids, get_normals, get_rgba, surface_frame, with_matte, with_rgba
from .lighting import (NORMALS_SPACE_DOC, light_params, normal_space_of, raw_normal_planes, shading_light, shadow_plane, surface_mask, world_to_camera_3x3)

#: Eq 17 modes of the Pencil node's ``paper_interaction`` knob.
PAPER_INTERACTIONS = ops.PAPER_INTERACTIONS

#: Sources of the decision parameter (the Pencil node's ``tone`` knob).
TONE_SOURCES = ("diffuse", "luminance")


@dataclass(frozen=True)
class ToneSource:
    """Where the Pencil node's decision parameter comes from, and how it is shaped (seed §4.1).

    The node's own step before :func:`~npr_comp.ops.pencil.pencil_drawing`
    (which takes the tone image): ``tone = ambient + (1 - ambient) t exposure``
    (clipped), ``t`` being N·L (times the light's shadow matte) or the
    beauty's luminance; background objects get ``1 - (1 - tone) background_hatching``.

    Parameters
    ----------
    source : str
        One of :data:`TONE_SOURCES`: ``diffuse`` (N·L) or ``luminance``. The node's ``tone``.
    shadows : bool
        Multiply N·L by the light's shadow matte when the image has one.
    ambient : float
        Tone floor, in [0, 1].
    exposure : float
        Multiplier of the decision parameter before clipping, >= 0.
    background_hatching : float
        Hatching strength on background objects, in [0, 1].

    Examples
    --------
    >>> ToneSource(source="luminance", ambient=0.2).ambient
    0.2
    >>> ToneSource(ambient=2.0)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: ambient must be in [0, 1], got 2.0
    """

    source: str = "diffuse"
    shadows: bool = True
    ambient: float = 0.1
    exposure: float = 1.0
    background_hatching: float = 0.35

    #: The Pencil node's knob of each field.
    KNOBS = {"source": "tone"}

    def __post_init__(self) -> None:
        if self.source not in TONE_SOURCES:
            raise ParamError(f"tone must be one of {', '.join(TONE_SOURCES)}, got {self.source!r}")
        for name in ("ambient", "background_hatching"):
            v = getattr(self, name)
            if not 0 <= v <= 1:
                raise ParamError(f"{name} must be in [0, 1], got {v}")
        if not (self.exposure >= 0 and math.isfinite(self.exposure)):
            raise ParamError(f"exposure must be >= 0, got {self.exposure}")


def _needs(p: Mapping[str, Any]) -> list[str]:
    out = []
    if p["tone"] == "diffuse" or p["direction"] != "screen":
        out.append("normal")
    if p["tone"] == "luminance":
        out.append("beauty")
    return out


def _optional_needs(p: Mapping[str, Any]) -> list[str]:
    out = ["depth", "beauty", "shadow", "id", "albedo", CAMERA]
    if "surface" in (p["anchor"], p["paper_anchor"]):
        out += ["position", "rest", "normal"]
    return out


def _tone_source(ctx: Context, image: Image, tone: str) -> str:
    """``tone``, or ``luminance`` (warned once) when ``diffuse`` has no normal AOV but there is a beauty.

    Neither: the ChannelError of the missing ``normal`` role, listing the channels.
    """
    if tone == "diffuse" and not image.has_role("normal"):
        if not image.has_role("beauty"):
            image.role("normal")  # raises, naming the role and the channels present
        ctx.warn_once("tone", "tone=diffuse needs a normal AOV, which the image lacks: the tone comes from the "
                      "beauty's luminance instead (set tone=luminance to silence this)")
        return "luminance"
    return tone


def _screen_normals(ctx: Context, image: Image, direction: str) -> np.ndarray | None:
    """Camera-space normals for the stroke directions that follow the form; None for ``screen`` (warned when
    the form cannot be followed: no normals, or world-space normals without the camera to rotate them)."""
    if direction == "screen":
        return None
    if not image.has_role("normal"):
        ctx.warn_once("direction", f"direction={direction} needs a normal AOV: strokes keep the screen angle")
        return None
    if normal_space_of(image) == "world" and world_to_camera_3x3(image) is None:
        ctx.warn_once("direction", f"direction={direction} follows the screen-space normals, but the normals are in "
                      "world space and the file has no worldToCamera matrix to bring them into camera space: "
                      "strokes keep the screen angle")
        return None
    return get_normals(image)


@lru_cache(maxsize=4)
def _user_paper(path: str, mtime: int, h: int, w: int) -> np.ndarray:
    from ..io.images import read_image

    img = np.asarray(read_image(path), np.float32)
    if img.ndim == 3:
        img = img[..., :3].mean(axis=-1) if img.shape[2] >= 3 else img[..., 0]
    img = np.nan_to_num(img)
    reps = (math.ceil(h / img.shape[0]), math.ceil(w / img.shape[1]))
    tiled = np.tile(img, reps)[:h, :w]
    lo, hi = float(tiled.min()), float(tiled.max())
    out = (tiled - lo) / (hi - lo) if hi > lo else np.full((h, w), 0.5, np.float32)
    out = out.astype(np.float32)
    out.setflags(write=False)
    return out


def _paper(ctx: Context, shape: tuple[int, int], paper: str, seed: int, scale: float, fibres: float) -> np.ndarray:
    if not paper:
        return ops.pencil_paper(shape, seed=seed, scale=scale, fibres=fibres)
    path = str(ctx.resolve_path(paper))
    if not os.path.exists(path):
        raise InputError(f"{ctx.node or 'Pencil'}.paper: {path}: no such file")
    return _user_paper(path, os.stat(path).st_mtime_ns, shape[0], shape[1])


@node(
    "Pencil",
    inputs=[Input("image", needs=_needs, optional_needs=_optional_needs,
                  doc="AOVs: normals (tone from N·L, stroke directions) or a beauty (tone from luminance).")],
    params=[
        Param.choice("tone", "diffuse", list(TONE_SOURCES),
                     doc="Decision parameter: diffuse = N·L (times the light's shadow matte; without a normal AOV "
                     "the beauty's luminance, warned once), luminance = the beauty's."),
        *light_params(NORMALS_SPACE_DOC),
        Param.bool("shadows", True, doc="Multiply N·L by the light's shadow matte when the image has one."),
        Param.float("ambient", 0.1, min=0.0, max=1.0, doc="Tone floor: tone = ambient + (1 - ambient) N·L."),
        Param.float("exposure", 1.0, min=0.0, max=16.0, doc="Multiplier of the decision parameter before clipping."),
        Param.float("background_hatching", 0.35, min=0.0, max=1.0,
                    doc="Hatching strength on background objects (ids not in foreground_ids): 1 = like the "
                    "foreground, 0 = bare paper; shadows stay visible in between."),
        Param.json("foreground_ids", [], doc="Foreground object ids; []: the header's npr:foregroundIds; "
                   "null (or no id AOV / no header list): every surface is foreground."),
        Param.int("levels", 7, min=2, max=32, doc="Tonal art map levels (level 0 is white paper)."),
        Param.bool("sqrt_adjust", True, doc="Lee's square-root adjustment of the decision parameter."),
        Param.bool("quantize", False, doc="Hard level intervals (Lake); false: blend the two nearest levels."),
        Param.float("alpha_b", 0.7, min=0.01, max=1.0, doc="Eq 16's α_b: darkening of each stroke over the current tone."),
        Param.float("stroke_length", 40.0, min=2.0, max=2048.0, unit="texels", doc="Mean hatching stroke length."),
        Param.float("stroke_width", 1.2, min=0.25, max=16.0, unit="texels", doc="Hatching stroke thickness."),
        Param.int("cross_levels", 2, min=0, max=31, doc="Darkest levels with cross-hatching."),
        Param.float("darkest", 0.15, min=0.01, max=0.99, doc="Mean tone of the darkest level."),
        Param.int("texture_size", 256, min=16, max=2048, unit="texels", doc="Tonal art map texture size."),
        Param.float("scale", 1.0, min=0.05, max=64.0, unit="px", pixel_sized=True, doc="Screen pixels per texel."),
        Param.choice("direction", "curvature", list(ops.HATCH_DIRECTIONS),
                     doc="Stroke direction: screen (fixed angle, Lake), normal / tangent (of the screen-space normal), "
                     "curvature (where the normal changes fastest, Lee)."),
        Param.float("angle", 45.0, min=-360.0, max=360.0, unit="deg", doc="Stroke angle offset (the angle for screen)."),
        Param.int("directions", 3, min=1, max=8, doc="Rotated texture copies blended per pixel (Fig. 32)."),
        *anchor_params("anchor", "the hatching", "normals and a camera (or a position pass to recover one from)"),
        Param.path("paper", "", doc="Paper height image (grey, tiled); empty: procedural, seeded."),
        Param.float("paper_scale", 1.0, min=0.1, max=32.0, pixel_sized=True, doc="Grain size of the procedural paper."),
        Param.float("paper_fibres", 0.5, min=0.0, max=4.0, doc="Fibre streaks of the procedural paper."),
        Param.float("paper_bump", 6.0, min=0.0, max=100.0, doc="Strength of the paper normal map."),
        Param.float("alpha_p", 0.35, min=0.0, max=4.0, doc="Eq 17's α_p: pencil-paper interaction."),
        Param.choice("paper_interaction", "graphite", list(PAPER_INTERACTIONS),
                     doc="Eq 17: graphite = c_t + α_p (d·n)(1 − c_t), the paper's relief only where there is "
                     "graphite (a deviation: blank paper has no stroke direction d, and its grain is applied by "
                     "the composite); literal = the seed's c_t + α_p (d·n) everywhere, so the stroke-direction "
                     "field shows on blank paper too."),
        *anchor_params("paper_anchor", "the paper's grain", "what anchor=surface needs",
                       "Surface: mirror-tiled, one pixel a texel at anchor_depth; the background keeps the sheet's.",
                       depth=False),
        Param.float("grain", 0.12, min=0.0, max=1.0, doc="How much the paper's valleys darken it (paper blended everywhere)."),
        Param.color("paper_color", [0.95, 0.93, 0.88], doc="Paper colour (linear)."),
        Param.color("pencil_color", [0.1, 0.1, 0.12], doc="Graphite colour at full darkness (linear)."),
        Param.int("seed", 0, min=0, max=2**31 - 1, doc="Seed of the strokes and the procedural paper."),
        Param.str("channel", "", doc="Also store the pencil tone (1 = paper) in this channel (empty: don't)."),
    ],
    produces=lambda p: ["beauty"] + ([p["channel"]] if p["channel"] else []),
    category="pencil",
    groups=[  # the node's tone step, then the op's option objects (one per step of §4.1)
        ParamGroup("tone_source", ToneSource, ToneSource.KNOBS),
        ParamGroup("tam", ops.TonalArtMap),
        ParamGroup("hatch", ops.Hatching),
        ParamGroup("paper_style", ops.PencilPaper, ops.PencilPaper.KNOBS),
        ParamGroup("composite", ops.PencilComposite),
    ],
)
def pencil(ctx: Context, image: Image, *, tone_source: ToneSource, light_direction: list[float], light_space: str,
           light: str, foreground_ids: Any, tam: ops.TonalArtMap, hatch: ops.Hatching, paper_style: ops.PencilPaper,
           composite: ops.PencilComposite, paper: str, seed: int, channel: str) -> Image:
    """Pencil drawing (§4.1): hatching textures chosen by tone, rotated to follow the form, on paper.

    Tone (N·L or luminance, square-root adjusted) picks tonal-art-map
    levels built with eq 16; strokes follow the chosen direction field;
    eq 17 couples them with the paper's normal map; paper shows everywhere,
    hatching only on surfaces. N·L is taken in the normals' own space (world-space
    normals need no camera with a world-space light); the form-following
    directions need camera-space normals and fall back to the screen angle
    (warned once) without them.
    """
    h, w = image.shape
    ts = tone_source
    tone = _tone_source(ctx, image, ts.source)
    planes = raw_normal_planes(image) if image.has_role("normal") else None  # as stored: any space
    if tone == "diffuse":
        planes, lv = shading_light(ctx, image, light_direction, light_space, light)  # N·L in the normals' space
        nx, ny, nz = planes
        with np.errstate(invalid="ignore", over="ignore"):
            t = np.clip(nx * lv[0] + ny * lv[1] + nz * lv[2], 0.0, 1.0)
        if ts.shadows:
            s = shadow_plane(image, light)
            if s is not None:
                t = t * np.clip(s, 0.0, 1.0)
    else:
        rgb = get_rgba(image)[..., :3]
        t = 0.2126 * rgb[..., 0] + 0.7152 * rgb[..., 1] + 0.0722 * rgb[..., 2]
    t = np.clip(np.float32(ts.ambient) + np.float32(1 - ts.ambient) * np.nan_to_num(t, nan=1.0)
                * np.float32(ts.exposure), 0, 1)
    try:
        surf = surface_mask(image)
    except ChannelError:  # no depth / alpha: hatch everywhere
        surf = np.ones((h, w), bool)
    if planes is not None:
        nx, ny, nz = planes
        with np.errstate(invalid="ignore", over="ignore"):
            surf = surf & (nx * nx + ny * ny + nz * nz > 1e-6)  # |N| does not depend on the space; NaN: off
    if ts.background_hatching < 1.0 and foreground_ids is not None and image.has_role("id"):
        if not (isinstance(foreground_ids, list) and all(isinstance(i, (int, float)) and not isinstance(i, bool)
                                                         for i in foreground_ids)):
            raise ParamError(f"{ctx.node or 'Pencil'}.foreground_ids: expected a list of ids or null, "
                             f"got {foreground_ids!r}")
        fg = _fg_ids(image, [int(i) for i in foreground_ids])
        if fg is not None:
            is_fg = np.isin(np.rint(get_ids(image)), np.asarray(fg, np.float32))
            t = np.where(is_fg, t, 1.0 - (1.0 - t) * np.float32(ts.background_hatching)).astype(np.float32)
    frame = None
    if "surface" in (hatch.anchor, paper_style.anchor):
        frame, why = surface_frame(image, surf)
        if frame is None:
            ctx.warn_once("anchor", f"anchor=surface / paper_anchor=surface need normals and a camera, but {why}: "
                          "the hatching and the paper stay on the screen")
            hatch = dataclasses.replace(hatch, anchor="screen")
            paper_style = dataclasses.replace(paper_style, anchor="screen")
    # pencil_drawing puts bare paper (tone 1) wherever surf is False
    rgb, c = ops.pencil_drawing(
        t, tam, hatch, paper_style, composite,
        normals=_screen_normals(ctx, image, hatch.direction),  # camera space, only where the strokes follow the form
        valid=surf, paper=_paper(ctx, (h, w), paper, seed, paper_style.scale, paper_style.fibres), seed=seed,
        surface=frame)
    rgba = np.empty((h, w, 4), np.float32)
    rgba[..., :3] = rgb
    rgba[..., 3] = 1.0
    out = with_rgba(image, rgba)
    return with_matte(out, channel, c) if channel else out
