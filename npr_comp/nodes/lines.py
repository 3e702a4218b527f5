"""Line nodes (seed §3.1, §4.1, §4.2.1).

Mattes: DepthEdges, NormalEdges, IdEdges, ColorEdges, SilhouetteEdges (V·N).
Lines over the beauty: Outline (all detectors, outer/inner styling, AA,
width reduction), DrawLines (draw any edge mattes), DoubleContour (Spindler's
Sin City lines), CurvatureStrokes (Lake's stroke choice along traced
contours) and ContourShake (Lee's hand-drawn multiple contours).
"""

from __future__ import annotations

import dataclasses

import math
from collections.abc import Mapping, Sequence
from typing import Any

import cv2
import numpy as np

from ..camera import view_vectors
from ..errors import ChannelError, ParamError
from ..image import Image
from ..ops import edges as ops
from ..ops.lines.coverage import coverage_of, over_planes
from ..ops.lines.helpers import Lazy, as_mask, finite_range
from ..ops.lines.outline import detect_lines8, image_planes, rgba_planar
from ..ops.lines.widths import Widths, line_widths
from ..ops import strokes as sops
from ..registry import CAMERA, Context, Input, Param, ParamGroup, node
from ..ops.anchor import Anchoring, lod_levels
from ._common import (VN_LOWER_DOC, anchor_params, background_ids, camera_focal, camera_to_world_points, finite_plane, foreground_ids, get_depth, get_ids, get_normals, get_rgba, vn_lower_check,
                      with_matte, with_rgba, with_rgba_planes)

_CHANNEL_DOC = "Name of the output matte channel (added to the image; other channels pass through)."
_OPERATOR_DOC = ("Edge operator: planar (depth: the neighbour steps that no locally planar surface explains, so floors "
                 "seen at a grazing angle give no lines; normals/colour: as neighbour), neighbour (4-neighbour "
                 "differences, exact, fastest; a grazing floor fires towards the horizon), sobel, scharr (3x3 "
                 "gradients, thinned), laplacian (depth: second difference of inverse depth, immune to grazing planes).")
_AA_DOC = ("Anti-aliasing: none (binary), fast (chamfer distance, 1/16 px), exact (Euclidean distance transform), "
           "smooth (traced chains smoothed and drawn at 4x4 supersampling; no staircase).")
_LINE_COLOR = [0.0, 0.0, 0.0, 1.0]
_LOWER_DOC = VN_LOWER_DOC


_VN_LOWER_CHECK = vn_lower_check


def _check_color_or_null(value: Any, label: str) -> Any:
    """Validator of a nullable colour knob: null, a number or 3/4 numbers (normalised to RGBA)."""
    return Param.color("c", [0, 0, 0, 1]).check(value, label)


def _makes(*keys: str, beauty: bool = True):
    """``produces`` of a node: the beauty (when drawn) and the channels named by some knobs."""

    def produces(p: Mapping[str, Any]) -> list[str]:
        out = ["beauty"] if beauty and p.get("draw", True) else []
        return out + [p[k] for k in keys if p.get(k)]

    return produces


def _present(img: Image) -> str:
    return ", ".join(img.meta.available or img.names) or "(none)"


def _normal_planes(img: Image) -> list[np.ndarray]:
    """The normal AOV's three planes as they are (any space), without stacking."""
    names = img.role("normal")
    if len(names) < 3:
        img.role_stack("normal", 3)  # raises, listing the channels
    return [img[c] for c in names[:3]]


def _perspective(img: Image) -> bool:
    cam = img.meta.camera
    return not (cam is not None and cam.projection == "orthographic")


def _view(img: Image, yfov: float) -> np.ndarray:
    """Per-pixel view vectors from the camera metadata, or from ``yfov`` (degrees, 0 = unknown: orthographic)."""
    return view_vectors(img.shape, img.meta.camera, yfov=math.radians(yfov) if yfov > 0 else None,
                        pixel_aspect=img.meta.pixel_aspect)


def _color(value: Any, where: str, default: Sequence[float]) -> list[float]:
    if value is None:
        return list(default)
    return Param.color("c", [0, 0, 0, 1]).check(value, where)


def reduction_params() -> list[Param]:
    return [
        Param.float("reduction_min", 1.0, min=0.0, max=1.0,
                    doc="Fraction of the width kept at reduction_end and beyond (1 = no width reduction)."),
        Param.float("reduction_start", 0.0, min=0.0, unit="world",
                    doc="Depth where the width starts to shrink."),
        Param.float("reduction_end", 0.0, min=0.0, unit="world",
                    doc="Depth where the width reaches reduction_min; <= reduction_start: this frame's nearest and "
                    "farthest surface (can change from frame to frame)."),
    ]


def _depth_range(img: Image) -> tuple[float, float] | None:
    """(nearest, farthest) finite depth of the frame (None: no surface), computed once per image."""
    return img.memo("lines.depth_range", lambda: finite_range(get_depth(img)))


def _warn_reduction(ctx: Context, img: Image, width: float, p: Mapping[str, Any]) -> None:
    if p["reduction_min"] < 1.0 and width > 0 and not img.has_role("depth"):
        ctx.warn_once("reduction", "width reduction needs a depth AOV; lines keep their width")


def _width_spec(ctx: Context, img: Image, width: float, p: Mapping[str, Any]) -> float | Widths:
    """A constant width, or the reduced widths of the depth (evaluated at the edge pixels only)."""
    _warn_reduction(ctx, img, width, p)
    if p["reduction_min"] >= 1.0 or width <= 0 or not img.has_role("depth"):
        return width
    return line_widths(get_depth(img), width, p["reduction_min"], p["reduction_start"], p["reduction_end"],
                            Lazy(lambda: _depth_range(img)))


_coverage = coverage_of  # sparse line coverage of a uint8 or bool mask, any size


# ---------------------------------------------------------------------------
# matte nodes
# ---------------------------------------------------------------------------
@node(
    "DepthEdges",
    inputs=[Input("aovs", needs=("depth",), doc="Image with a depth AOV.")],
    params=[
        Param.float("threshold", 0.05, min=1e-6, max=1e6, unit="relative",
                    doc="Relative depth jump that makes an edge (0.05 = 5 %); scale-invariant."),
        Param.choice("operator", "planar", ops.EDGE_OPERATORS, doc=_OPERATOR_DOC),
        Param.str("channel", "edges.depth", doc=_CHANNEL_DOC),
    ],
    produces=_makes("channel", beauty=False),
    category="lines",
    version=2,
)
def depth_edges(ctx: Context, aovs: Image, *, threshold: float, operator: str, channel: str) -> Image:
    """Depth (C0) discontinuities as a matte, on the near side of each step (§3.1, Fig. 10b)."""
    e = ops.depth_edges(get_depth(aovs), threshold=threshold, operator=operator, background="inf",
                        perspective=_perspective(aovs))
    return with_matte(aovs, channel, e)


@node(
    "NormalEdges",
    inputs=[Input("aovs", needs=lambda p: ["normal", "depth"] if p["skip_far_side"] else ["normal"],
                  doc="Image with a normal AOV (and depth for skip_far_side).")],
    params=[
        Param.float("threshold", 40.0, min=0.01, max=179.99, unit="deg", doc="Crease angle that makes an edge."),
        Param.bool("skip_far_side", False, doc="Use depth to keep creases off the far side of silhouettes (as Outline does)."),
        Param.choice("operator", "neighbour", ops.EDGE_OPERATORS, doc=_OPERATOR_DOC),
        Param.str("channel", "edges.normal", doc=_CHANNEL_DOC),
    ],
    produces=_makes("channel", beauty=False),
    category="lines",
    version=3,
)
def normal_edges(ctx: Context, aovs: Image, *, threshold: float, skip_far_side: bool, operator: str,
                 channel: str) -> Image:
    """Normal (C1, crease) discontinuities as a matte (§3.1, Fig. 10d)."""
    n = _normal_planes(aovs)  # the angle between normals does not depend on their space
    e = ops.normal_edges(n, threshold=threshold, operator=operator)
    if skip_far_side:  # as normal_edges(depth=...), on the canonical depth without scanning it again
        e[ops.far_side(get_depth(aovs), threshold=0.05, background="inf", perspective=_perspective(aovs))] = 0.0
    return with_matte(aovs, channel, e)


@node(
    "IdEdges",
    inputs=[Input("aovs", needs=("id",), optional_needs=("depth",), doc="Image with an object-id AOV.")],
    params=[Param.str("channel", "edges.id", doc=_CHANNEL_DOC)],
    produces=_makes("channel", beauty=False),
    category="lines",
)
def id_edges(ctx: Context, aovs: Image, *, channel: str) -> Image:
    """Object-id boundaries as a matte (on the nearer object when depth is present)."""
    depth = get_depth(aovs) if aovs.has_role("depth") else None
    return with_matte(aovs, channel, ops.id_edges(get_ids(aovs), depth=depth, background="inf"))


@node(
    "ColorEdges",
    inputs=[Input("aovs", needs=("beauty",), doc="Image with a beauty.")],
    params=[
        Param.float("threshold", 0.1, min=1e-6, max=1e6, unit="linear", doc="Colour difference that makes an edge."),
        Param.choice("operator", "neighbour", ops.EDGE_OPERATORS, doc=_OPERATOR_DOC),
        Param.str("channel", "edges.color", doc=_CHANNEL_DOC),
    ],
    produces=_makes("channel", beauty=False),
    category="lines",
)
def color_edges(ctx: Context, aovs: Image, *, threshold: float, operator: str, channel: str) -> Image:
    """Colour-buffer edges, for comparison: they miss same-coloured overlaps and find texture (§3.1)."""
    rgb = get_rgba(aovs)[..., :3]
    return with_matte(aovs, channel, ops.color_edges(rgb, threshold=threshold, operator=operator))


@node(
    "SilhouetteEdges",
    inputs=[Input("aovs", needs=("normal",), optional_needs=(CAMERA,),
                  doc="Image with normals (and camera metadata for perspective views).")],
    params=[
        Param.float("vn_threshold", 0.15, min=1e-4, max=1.0, unit="V·N",
                    doc="V·N at or below which a pixel is on the silhouette band (eq 22).").with_aliases("threshold"),
        Param.float("vn_lower", 0.0, min=-1.0, max=1.0, unit="V·N", doc=_LOWER_DOC).with_aliases("lower"),
        Param.float("softness", 0.5, min=0.0, max=1.0, doc="0: binary band; > 0: coverage fading out over this fraction of the threshold."),
        Param.float("yfov", 0.0, min=0.0, max=179.0, unit="deg",
                    doc="Vertical field of view when the image has no camera metadata (0: orthographic view vectors)."),
        Param.str("channel", "edges.vn", doc=_CHANNEL_DOC),
    ],
    produces=_makes("channel", beauty=False),
    category="lines",
    version=2,
    checks=[_VN_LOWER_CHECK],
)
def silhouette_edges(ctx: Context, aovs: Image, *, vn_threshold: float, vn_lower: float, softness: float, yfov: float,
                     channel: str) -> Image:
    """V·N silhouettes (eq 21–22): vn_lower <= V·N <= vn_threshold, with per-pixel view vectors from the camera or yfov."""
    n = get_normals(aovs)
    return with_matte(aovs, channel, ops.silhouette_edges(n, _view(aovs, yfov), threshold=vn_threshold,
                                                          softness=softness, lower=vn_lower))


# ---------------------------------------------------------------------------
# Outline
# ---------------------------------------------------------------------------
def detect_lines(ctx: Context, img: Image, *, operator: str = "planar", depth_threshold: float = 0.05,
                 normal_threshold: float = 40.0, use_depth: bool = True, use_normal: bool = True,
                 use_id: bool = True, use_vn: bool = False, vn_threshold: float = 0.15, vn_lower: float = 0.0,
                 use_color: bool = False, color_threshold: float = 0.1,
                 yfov: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Outer (silhouette) and inner (crease/id/colour) edge masks, plus the V·N band coverage.

    Outer: depth discontinuities, id boundaries with the background, and the
    V·N band. Inner: creases, id boundaries between objects that are not
    depth steps, colour edges (as :func:`npr_comp.ops.edges.outline`).

    Raises
    ------
    ChannelError
        None of the enabled detectors has its AOV.
    """
    outer, inner, vn = _detect8(ctx, img, operator=operator, depth_threshold=depth_threshold,
                                normal_threshold=normal_threshold, use_depth=use_depth, use_normal=use_normal,
                                use_id=use_id, use_vn=use_vn, vn_threshold=vn_threshold, vn_lower=vn_lower,
                                use_color=use_color, color_threshold=color_threshold, yfov=yfov)
    return outer > 0, inner > 0, vn


def _aovs(ctx: Context, img: Image, use_vn: bool, yfov: float) -> dict[str, Any]:
    """The image's AOVs in the conventions of :func:`npr_comp.ops.edges.outline` (no copies).

    Depth: canonical (background +inf, under the Read's policy); normals: the
    planes as stored (creases do not depend on their space); V·N: camera-space
    normals and the view vectors, or off with a warning when world-space
    normals cannot be brought into camera space.
    """
    has_n = img.has_role("normal")
    vn_normals = view = None
    if use_vn and has_n:
        try:
            vn_normals = get_normals(img)
        except ChannelError as e:
            ctx.warn_once("vn", f"no V·N silhouettes: {e}")
            use_vn = False
        else:
            view = _view(img, yfov)
    return {"depth": get_depth(img) if img.has_role("depth") else None,
            "depth_background": "inf",
            "normals": _normal_planes(img) if has_n else None,
            "ids": img.role_plane("id") if img.has_role("id") else None,
            "vn_normals": vn_normals, "view": view, "use_vn": use_vn, "perspective": _perspective(img)}


def _beauty_planes(img: Image) -> list[np.ndarray] | None:
    """The beauty's planes for the ops (grey, RGB or RGBA; a two-channel beauty gets B = 0); None without one."""
    if not img.has_role("beauty"):
        return None
    names = img.role("beauty")
    planes = [finite_plane(img, c) for c in names[:4]]  # a render's NaN / inf pixels: finite
    if len(planes) == 2:
        planes.append(np.zeros(img.shape, np.float32))
    return planes


def _no_lines(img: Image, e: ChannelError) -> ChannelError:
    return ChannelError("line detection needs a depth, normal or id AOV (with its use_* knob on); "
                        f"channels present: {_present(img)}")


def _detect8(ctx: Context, img: Image, *, operator: str, depth_threshold: float, normal_threshold: float,
             use_depth: bool, use_normal: bool, use_id: bool, use_vn: bool, vn_threshold: float, vn_lower: float,
             use_color: bool, color_threshold: float, yfov: float) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """:func:`detect_lines` with 0/255 uint8 masks (:func:`npr_comp.ops.edges._detect_lines8` on the image's AOVs)."""
    bad = _VN_LOWER_CHECK({"vn_lower": vn_lower, "vn_threshold": vn_threshold})  # nodes checked it at validation
    if bad:  # a direct caller of detect_lines
        raise ParamError(f"{ctx.node or 'detect_lines'}.{bad[0]}")
    detect = ops.Detection(operator=operator, depth_threshold=depth_threshold, normal_threshold=normal_threshold,
                           use_depth=use_depth, use_normal=use_normal, use_id=use_id, use_color=use_color,
                           color_threshold=color_threshold)
    return _detect_groups(ctx, img, detect, use_vn, vn_threshold, vn_lower, yfov)


def _detect_groups(ctx: Context, img: Image, detect: ops.Detection, use_vn: bool, vn_threshold: float,
                   vn_lower: float, yfov: float) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """:func:`_detect8` with the detection group made (V·N off, warned once, where it cannot be had)."""
    a = _aovs(ctx, img, use_vn, yfov)
    rgb = get_rgba(img)[..., :3] if detect.use_color and img.has_role("beauty") else None
    zr = Lazy(lambda: _depth_range(img)) if a["depth"] is not None else None
    try:
        silhouette = ops.Silhouette(use_vn=a.pop("use_vn"), vn_threshold=vn_threshold, vn_lower=vn_lower)
        return detect_lines8(img.shape, ops.LineAovs(**a), detect, silhouette, rgb=rgb, zrange=zr)
    except ChannelError as e:
        raise _no_lines(img, e) from None


def detection_params() -> list[Param]:
    return [
        Param.float("depth_threshold", 0.05, min=1e-6, max=1e6, unit="relative", doc="Relative depth jump (0.05 = 5 %)."),
        Param.float("normal_threshold", 40.0, min=0.01, max=179.99, unit="deg", doc="Crease angle."),
        Param.choice("operator", "planar", ops.EDGE_OPERATORS, doc=_OPERATOR_DOC),
        Param.bool("use_depth", True, doc="Draw depth discontinuities (outer lines)."),
        Param.bool("use_normal", True, doc="Draw creases from normals (inner lines)."),
        Param.bool("use_id", True, doc="Draw object-id boundaries (outer against the background, else inner)."),
        Param.bool("use_vn", False, doc="Add the V·N silhouette band (eq 21–22; outer); its width comes from vn_threshold and the curvature."),
        Param.float("vn_threshold", 0.15, min=1e-4, max=1.0, doc="V·N band threshold (eq 22)."),
        Param.float("vn_lower", 0.0, min=-1.0, max=1.0, unit="V·N", doc=_LOWER_DOC),
        Param.float("yfov", 0.0, min=0.0, max=179.0, unit="deg",
                    doc="Vertical field of view for V·N when the image has no camera metadata (0: orthographic)."),
        Param.bool("use_color", False, doc="Add colour-buffer edges (inner; for comparison, see the docs)."),
        Param.float("color_threshold", 0.1, min=1e-6, max=1e6, unit="linear", doc="Colour difference for use_color."),
    ]


_STYLE_KEYS = ("lines", "min_pixels", "width", "inner_scale", "aa", "reduction_min", "reduction_start",
               "reduction_end")


def _rgba_planes(img: Image, background: Sequence[float]) -> np.ndarray:
    """A ``(4, H, W)`` float32 copy of the beauty (alpha 1 when it has none), or ``background`` without one."""
    planes = _beauty_planes(img)
    return rgba_planar(None if planes is None else image_planes(planes), img.shape, background)


_over = over_planes  # line colour over (4, H, W) planes with coverage, in place


def _finish(img: Image, planes: np.ndarray | None, channel: str, cov: np.ndarray) -> Image:
    out = with_rgba(img, planes.transpose(1, 2, 0)) if planes is not None else img
    return with_matte(out, channel, cov) if channel else out


def _finish_rgba(img: Image, rgba: np.ndarray | list[np.ndarray] | None, channel: str,
                 cov: np.ndarray | None) -> Image:
    """``img`` with the drawn beauty (``(H, W, 4)`` or 4 planes) and the coverage matte in ``channel``."""
    if isinstance(rgba, list):
        out = with_rgba_planes(img, rgba)
    else:
        out = with_rgba(img, rgba) if rgba is not None else img
    return with_matte(out, channel, cov) if channel else out


def _drawable(planes: list[np.ndarray] | None) -> bool:
    """Whether lines can be drawn straight into these beauty planes (4 contiguous, writeable float32)."""
    return planes is not None and len(planes) == 4 and all(
        p.dtype == np.float32 and p.flags.c_contiguous and p.flags.writeable for p in planes)


@node(
    "Outline",
    inputs=[
        Input("image", needs=lambda p: [CAMERA] if p["use_vn"] else [], optional_needs=("beauty", "depth", "normal", "id"),
              doc="Image with beauty and whichever of depth, normals, ids it has."),
    ],
    params=[
        *detection_params(),
        Param.choice("lines", "all", list(ops.OUTLINE_LINES), doc="Which lines to draw: all, outer (silhouettes) or inner (creases, ids)."),
        Param.int("min_pixels", 0, min=0, max=1000000, unit="px", pixel_sized=True,
                  doc="Drop edge specks of fewer pixels (8-connected), e.g. from stray depth samples; 0: keep all."),
        Param.float("width", 2.0, min=0.0, max=256.0, unit="px", pixel_sized=True, doc="Width of the outer lines (and the inner ones, times inner_scale)."),
        Param.float("inner_scale", 1.0, min=0.0, max=16.0, doc="Inner line width as a fraction of width."),
        Param.color("color", _LINE_COLOR, doc="Line colour (RGBA, linear)."),
        Param.json("inner_color", None, doc="Inner line colour (RGBA); null: the same as color.").with_check(
            _check_color_or_null),
        Param.choice("aa", "fast", ops.AA_MODES, doc=_AA_DOC),
        *reduction_params(),
        Param.choice("silhouette_source", "auto", list(ops.OUTLINE_SILHOUETTES),
                     doc="Where the silhouettes against the background come from: auto (the beauty's alpha when it "
                     "has real coverage, some pixel below 0.999: the line follows the anti-aliased visible edge and "
                     "depth/normal/id lines are kept inside it; an opaque alpha changes nothing), alpha (whenever "
                     "the beauty has an alpha), depth (the AOVs, ignoring the alpha)."),
        Param.bool("draw", True, doc="Draw the lines over the beauty; false: only store their coverage in channel."),
        Param.color("background", [1.0, 1.0, 1.0, 1.0], doc="Paper colour when the input has no beauty."),
        Param.str("channel", "lines", doc="Also store the line coverage in this channel (empty: don't)."),
    ],
    produces=_makes("channel"),
    category="lines",
    version=4,
    groups=[  # the op's option objects: their rules (vn_lower <= vn_threshold, ...) run at validation
        ParamGroup("detect", ops.Detection),
        ParamGroup("silhouette", ops.Silhouette, {"source": "silhouette_source"}),
        ParamGroup("style", ops.LineStyle),
        ParamGroup("reduction", ops.WidthReduction, ops.WidthReduction.KNOBS),
    ],
)
def outline(ctx: Context, image: Image, *, detect: ops.Detection, silhouette: ops.Silhouette, style: ops.LineStyle,
            reduction: ops.WidthReduction, yfov: float, draw: bool, background: list[float], channel: str) -> Image:
    """Depth + normal + id (+ V·N, colour) lines drawn over the beauty (§3.1, Fig. 10e).

    Outer lines (silhouettes) and inner lines (creases, id boundaries
    between objects) can be drawn with their own width and colour; widths can
    shrink with distance. Uses whichever AOVs the image has (at least one);
    without a beauty the lines are drawn on ``background``. Where the
    beauty's alpha has real coverage the silhouettes follow its visible edge
    (``silhouette_source``). A thin wrapper over
    :func:`npr_comp.ops.edges.outline`.
    """
    a = _aovs(ctx, image, silhouette.use_vn, yfov)
    if a.pop("use_vn") != silhouette.use_vn:  # world-space normals with no camera: V·N off (warned)
        silhouette = dataclasses.replace(silhouette, use_vn=False)
    aovs = ops.LineAovs(**a)
    beauty = _beauty_planes(image)
    alpha = beauty[3] if beauty is not None and len(beauty) == 4 else None
    if silhouette.source == "alpha" and alpha is None:
        ctx.warn_once("alpha", "silhouette_source is alpha, but the beauty has no alpha: silhouettes from the AOVs")
    if channel and ctx.keep is not None and channel not in ctx.keep:
        channel = ""  # no consumer reads the coverage matte: not made
    # a batch run hands over the image when no one reads it after this node: the lines are drawn
    # into its beauty planes instead of a frame-sized copy (an 8192² RGBA frame: 1 GiB)
    into = beauty if draw and "image" in ctx.donated and _drawable(beauty) else None
    groups = (aovs, detect, silhouette, style, reduction)
    try:
        if draw and channel:
            rgba, total = ops.outline(beauty, *groups, background=background, return_coverage=True, out=into)
        elif draw:
            rgba, total = ops.outline(beauty, *groups, background=background, out=into), None
        else:
            rgba = None
            rgb = get_rgba(image)[..., :3] if detect.use_color and image.has_role("beauty") else None
            total = ops.outline_coverage(*groups, rgb=rgb, alpha=alpha)
    except ChannelError as e:
        raise _no_lines(image, e) from None
    # after detection: an image without AOVs fails with one line
    _warn_reduction(ctx, image, style.width, {"reduction_min": reduction.min})
    return _finish_rgba(image, rgba, channel, total)


@node(
    "DrawLines",
    inputs=[Input("image", needs=lambda p: list(p["channels"]), optional_needs=("beauty", "depth"),
                  doc="Image with edge mattes (from DepthEdges, NormalEdges, ...).")],
    params=[
        Param.channels("channels", ["edges.depth"], doc="Edge matte channels to draw (>= 0.5 is an edge pixel), unioned."),
        Param.float("width", 2.0, min=0.0, max=256.0, unit="px", pixel_sized=True, doc="Line width."),
        Param.color("color", _LINE_COLOR, doc="Line colour (RGBA, linear)."),
        Param.choice("aa", "fast", ops.AA_MODES, doc=_AA_DOC),
        *reduction_params(),
        Param.bool("draw", True, doc="Draw over the beauty; false: only store the coverage."),
        Param.color("background", [1.0, 1.0, 1.0, 1.0], doc="Paper colour when the input has no beauty."),
        Param.str("channel", "lines", doc="Store the line coverage in this channel (empty: don't)."),
    ],
    produces=_makes("channel"),
    category="lines",
)
def draw_lines(ctx: Context, image: Image, *, channels: list[str], width: float, color: list[float], aa: str,
               reduction_min: float, reduction_start: float, reduction_end: float, draw: bool,
               background: list[float], channel: str) -> Image:
    """Edge mattes turned into anti-aliased lines of a width (reduced with distance) over the beauty."""
    if not channels:
        raise ParamError(f"{ctx.node or 'DrawLines'}.channels: give at least one edge matte channel")
    masks = [as_mask(image[c]) for c in channels]
    edges = np.logical_or.reduce(masks)
    reduction = dict(reduction_min=reduction_min, reduction_start=reduction_start, reduction_end=reduction_end)
    cov = _coverage(edges, _width_spec(ctx, image, width, reduction), aa)
    planes = _over(_rgba_planes(image, background), cov, color) if draw else None
    return _finish(image, planes, channel, cov.dense())


# ---------------------------------------------------------------------------
# DoubleContour (Spindler, Sin City)
# ---------------------------------------------------------------------------
def _foreground_mask(ctx: Context, img: Image, ids_param: Any) -> np.ndarray:
    h, w = img.shape
    if ids_param is not None and not (isinstance(ids_param, list) and all(
            isinstance(i, (int, float)) and not isinstance(i, bool) and float(i).is_integer() for i in ids_param)):
        raise ParamError(f"{ctx.node or 'DoubleContour'}.foreground_ids: expected a list of integer ids or null, "
                         f"got {ids_param!r}")
    if img.has_role("id"):
        ids = np.rint(get_ids(img))
        fg_ids = None if ids_param is None else foreground_ids(img, [int(i) for i in ids_param])
        if fg_ids is None and ids_param is not None:  # [] and no header list: all but the background guess
            bg, how = background_ids(img)
            if bg:
                if how:
                    ctx.warn_once("fg", f"no foreground_ids and no npr:foregroundIds: {how} is the background, "
                                  "every other object foreground (set foreground_ids to choose)")
                return (ids > 0) & ~np.isin(ids, np.asarray(bg, ids.dtype))
        if fg_ids is None:
            return ids > 0
        return np.isin(ids, np.asarray(fg_ids, ids.dtype))
    if ids_param:
        ctx.warn_once("noid", "no id AOV: every surface counts as foreground")
    if img.has_role("depth"):
        return np.isfinite(get_depth(img))
    return np.ones((h, w), bool)


def _foreground_boundaries(ids: np.ndarray, fg: np.ndarray, depth: np.ndarray | None, threshold: float) -> np.ndarray:
    """Foreground pixels on an id boundary, unless the other side is a nearer foreground object or an occluder.

    Where a foreground object meets a background object at about the same
    depth (a cone standing on the ground) the line stays on the foreground
    side, whichever is nearer by a hair.
    """
    out = np.zeros(ids.shape, bool)
    z = depth if depth is not None else np.ones(ids.shape, np.float32)
    k = np.float32(1.0 + threshold)
    for axis in (1, 0):
        sl = ((slice(None), slice(None, -1)), (slice(None), slice(1, None))) if axis == 1 else \
             ((slice(None, -1), slice(None)), (slice(1, None), slice(None)))
        ia, ib = ids[sl[0]], ids[sl[1]]
        fa, fb = fg[sl[0]], fg[sl[1]]
        za, zb = z[sl[0]], z[sl[1]]
        diff = ia != ib
        with np.errstate(invalid="ignore"):
            a_behind = (za > zb) | ((za == zb) & (ia < ib))  # a farther than b (ties: id order)
            occl_a = zb * k < za  # b clearly in front of a
            occl_b = za * k < zb
        out[sl[0]] |= diff & fa & ((~fb & ~occl_a) | (fb & ~a_behind))
        out[sl[1]] |= diff & fb & ((~fa & ~occl_b) | (fa & a_behind))
    return out


@node(
    "DoubleContour",
    inputs=[Input("image", needs=(), optional_needs=("beauty", "depth", "id"),
                  doc="Image with depth and/or object ids (beauty optional).")],
    params=[
        Param.float("white_width", 4.0, min=0.0, max=256.0, unit="px", pixel_sized=True, doc="Width of the thick white line."),
        Param.float("black_width", 1.0, min=0.0, max=64.0, unit="px", pixel_sized=True, doc="Width of each thin black outline."),
        Param.json("foreground_ids", [], doc="Ids of the foreground objects; []: the header's npr:foregroundIds, "
                   "else every object but the background (the header's npr:backgroundIds, else the id filling most "
                   "of the frame's bottom row, warned once); null: every object id > 0."),
        Param.float("depth_threshold", 0.05, min=1e-6, max=1e6, unit="relative", doc="Relative depth jump of a silhouette."),
        Param.choice("operator", "planar", ops.EDGE_OPERATORS, doc=_OPERATOR_DOC),
        Param.color("white_color", [1.0, 1.0, 1.0, 1.0], doc="Colour of the thick line (RGBA)."),
        Param.color("black_color", [0.0, 0.0, 0.0, 1.0], doc="Colour of the outlines (RGBA)."),
        Param.choice("aa", "fast", ops.AA_MODES, doc=_AA_DOC),
        Param.color("background", [0.0, 0.0, 0.0, 1.0], doc="Colour under the lines when the input has no beauty."),
        Param.str("channel", "lines.double", doc="Store the coverage of the whole double line here (empty: don't)."),
    ],
    produces=_makes("channel"),
    category="lines",
)
def double_contour(ctx: Context, image: Image, *, white_width: float, black_width: float, foreground_ids: Any,
                   depth_threshold: float, operator: str, white_color: list[float], black_color: list[float],
                   aa: str, background: list[float], channel: str) -> Image:
    """Spindler's double contour lines (§4.2.1, Sin City): a thick white line between thin black outlines.

    Drawn along the silhouettes of the foreground objects only: depth steps
    and id boundaries whose near side is a foreground pixel.
    """
    if not (image.has_role("depth") or image.has_role("id")):
        raise ChannelError(f"DoubleContour needs a depth or id AOV; channels present: {_present(image)}")
    fg = _foreground_mask(ctx, image, foreground_ids)
    depth = get_depth(image) if image.has_role("depth") else None
    edges = np.zeros(image.shape, bool)
    if depth is not None:
        edges |= ops.depth_edges(depth, threshold=depth_threshold, operator=operator, background="inf",
                                 perspective=_perspective(image)) > 0
    edges &= fg
    if image.has_role("id"):
        edges |= _foreground_boundaries(np.rint(get_ids(image)), fg, depth, depth_threshold)
    total, white = ops.double_contour(edges, white_width=white_width, black_width=black_width, aa=aa)
    planes = _over(_over(_rgba_planes(image, background), total, black_color), white, white_color)
    return _finish(image, planes, channel, total)


# ---------------------------------------------------------------------------
# CurvatureStrokes (Lake eq 3, image-space)
# ---------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class StrokeSilhouette(ops.Silhouette):
    """The V·N band of CurvatureStrokes' line detection (:class:`~npr_comp.ops.edges.Silhouette`, eq 21–22).

    ``use_vn``, ``vn_threshold`` and ``vn_lower``, with Silhouette's rules
    (``vn_lower <= vn_threshold``); the node has no ``silhouette_source``
    knob, so ``source`` is always ``auto`` (the lines are found in the AOVs).

    Examples
    --------
    >>> StrokeSilhouette(use_vn=True, vn_threshold=0.2).source
    'auto'
    """

    source: str = dataclasses.field(default="auto", init=False)


@dataclasses.dataclass(frozen=True)
class StrokeShape:
    """How CurvatureStrokes cuts the traced contours into strokes and draws them (:func:`~npr_comp.ops.strokes.curvature_strokes`).

    Parameters
    ----------
    stroke_length : float
        Arc length of each stroke, pixels, >= 2.
    width : float
        Stroke thickness, pixels, > 0.
    angle : float
        Turning-angle threshold of the leftward/rightward textures (eq 3's ``90° − d``), degrees, in [0, 180].
    bow : float
        Bend of the leftward/rightward textures, pixels, >= 0.
    overlap : float
        Fraction of a stroke shared with the next one, in [0, 0.9].
    smoothing : float
        Smoothing (Gaussian σ) of the traced contours, pixels, >= 0.

    Examples
    --------
    >>> StrokeShape(overlap=0.95)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: overlap must be in [0, 0.9], got 0.95
    """

    stroke_length: float = 24.0
    width: float = 2.5
    angle: float = 12.0
    bow: float = 0.5
    overlap: float = 0.2
    smoothing: float = 1.5

    def __post_init__(self) -> None:
        if not (self.stroke_length >= 2 and math.isfinite(self.stroke_length)):
            raise ParamError(f"stroke_length must be >= 2 pixels, got {self.stroke_length}")
        if not (self.width > 0 and math.isfinite(self.width)):
            raise ParamError(f"width must be > 0 pixels, got {self.width}")
        if not 0 <= self.angle <= 180:
            raise ParamError(f"angle must be in [0, 180] degrees, got {self.angle}")
        if not (self.bow >= 0 and math.isfinite(self.bow)):
            raise ParamError(f"bow must be >= 0 pixels, got {self.bow}")
        if not 0 <= self.overlap <= 0.9:
            raise ParamError(f"overlap must be in [0, 0.9], got {self.overlap}")
        if not (self.smoothing >= 0 and math.isfinite(self.smoothing)):
            raise ParamError(f"smoothing must be >= 0 pixels, got {self.smoothing}")


def _source_mask(ctx: Context, img: Image, channel: str, detect: ops.Detection, silhouette: ops.Silhouette,
                 yfov: float) -> np.ndarray:
    if channel:
        return as_mask(img[channel])
    outer, inner, _ = _detect_groups(ctx, img, detect, silhouette.use_vn, silhouette.vn_threshold,
                                     silhouette.vn_lower, yfov)
    return (outer | inner) > 0


@node(
    "CurvatureStrokes",
    inputs=[Input("image", needs=lambda p: [p["source"]] if p["source"] else [],
                  optional_needs=("beauty", "depth", "normal", "id"),
                  doc="Image with a line matte (source) or the AOVs to detect lines from.")],
    params=[
        Param.str("source", "", doc="Line matte/coverage channel to trace (>= 0.5 is line); empty: detect lines like Outline."),
        *detection_params(),
        Param.float("stroke_length", 24.0, min=2.0, max=4096.0, unit="px", pixel_sized=True, doc="Arc length of each stroke."),
        Param.float("width", 2.5, min=0.1, max=128.0, unit="px", pixel_sized=True, doc="Stroke thickness."),
        Param.float("angle", 12.0, min=0.0, max=180.0, unit="deg",
                    doc="Turning angle beyond which a stroke gets the leftward/rightward texture (eq 3's 90° − d, "
                    "reading its E1·E2 as the cross product; see docs/lines.md)."),
        Param.float("bow", 0.5, min=0.0, max=64.0, unit="px", pixel_sized=True, doc="Bend of the leftward/rightward strokes beyond the contour's own (their middles this far to the left / right): a small value, or the contour scallops."),
        Param.float("overlap", 0.2, min=0.0, max=0.9, doc="Fraction of a stroke shared with the next one."),
        Param.float("smoothing", 1.5, min=0.0, max=32.0, unit="px", pixel_sized=True, doc="Smoothing of the traced contours."),
        Param.color("color", _LINE_COLOR, doc="Stroke colour (RGBA)."),
        Param.bool("draw", True, doc="Draw over the beauty; false: only store the coverage."),
        Param.color("background", [1.0, 1.0, 1.0, 1.0], doc="Paper colour when the input has no beauty."),
        Param.str("channel", "strokes", doc="Store the stroke coverage here (empty: don't)."),
    ],
    produces=_makes("channel"),
    category="lines",
    version=2,
    groups=[  # the Outline's detection groups (their rules, vn_lower <= vn_threshold, run at validation)
        ParamGroup("detect", ops.Detection),
        ParamGroup("silhouette", StrokeSilhouette),
        ParamGroup("shape", StrokeShape),
    ],
)
def curvature_strokes(ctx: Context, image: Image, *, source: str, detect: ops.Detection, silhouette: StrokeSilhouette,
                      yfov: float, shape: StrokeShape, color: list[float], draw: bool, background: list[float],
                      channel: str) -> Image:
    """Lake's curvature-dependent strokes (eq 3) along contours traced in image space (OpenCV).

    Contours are cut into strokes; each stroke's turning angle picks a
    leftward, straight or rightward stroke texture, mapped onto the quad
    over its chord. Without a ``source`` matte the lines are detected as the
    Outline node does (``detect``, ``silhouette``).
    """
    mask = _source_mask(ctx, image, source, detect, silhouette, yfov)
    cov = sops.curvature_strokes(mask, stroke_length=shape.stroke_length, width=shape.width, angle=shape.angle,
                                 bow=shape.bow, overlap=shape.overlap, smoothing=shape.smoothing, thin=True)
    planes = _over(_rgba_planes(image, background), cov, color) if draw else None
    return _finish(image, planes, channel, cov)


# ---------------------------------------------------------------------------
# ContourShake (Lee 2006)
# ---------------------------------------------------------------------------
def _surface_offsets(ctx: Context, image: Image, lines: np.ndarray, copies: int, anchor_depth: float,
                     shake: dict[str, Any]) -> list[np.ndarray] | None:
    """Per copy, the shake's offsets from the surfaces' points (None, warned once, without depth or camera).

    A pixel takes the point of the nearest surface within the shake's reach (the depth's minimum
    over a disc, lifted through the camera): a silhouette's contour wobbles with its object, not
    with what lies behind it. Only pixels within reach of a line get offsets.
    """
    lens = camera_focal(image) if image.meta.camera is not None and image.meta.camera.world_to_camera is not None \
        else None
    if lens is None or not image.has_role("depth"):
        ctx.warn_once("anchor", "anchor=surface needs a depth AOV and a camera (worldToCamera, or a position pass "
                      "to recover one from): the shake stays on the screen")
        return None
    focal, ortho = lens
    h, w = image.shape
    reach = int(math.ceil(shake["amplitude"] * (1.0 + shake["randomness"]))) + 2
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * reach + 1, 2 * reach + 1))
    z = get_depth(image)
    far = np.float32(3e38)
    near = cv2.erode(np.where(np.isfinite(z) & (z > 0), z, far).astype(np.float32), disc)
    ink = np.nan_to_num(np.asarray(lines, np.float32)) > 0
    band = (cv2.dilate(ink.astype(np.uint8), disc) > 0) & (near < far)
    rows, cols = np.nonzero(band)
    maps = [np.zeros((h, w, 2), np.float32) for _ in range(copies)]
    if not len(rows):
        return maps
    from ..camera import camera_positions

    zb = np.where(band, near, np.nan)
    pts = camera_to_world_points(camera_positions(zb, image.meta.camera)[rows, cols], image)
    texels, weights = lod_levels(near[rows, cols], focal, anchor_depth=anchor_depth, orthographic=ortho)
    lods = [(pts / t[:, None], wgt[:, None].astype(np.float32)) for t, wgt in zip(texels, weights)]
    for k in range(copies):
        d = np.zeros((len(rows), 2), np.float32)
        for scaled, wgt in lods:
            d += wgt * sops.surface_shake_offsets(scaled, copy=k, **shake)
        maps[k][rows, cols] = d
    return maps


@node(
    "ContourShake",
    inputs=[Input("image", needs=lambda p: [p["channel"]],
                  optional_needs=lambda p: ["beauty"] + (["depth", CAMERA] if p["anchor"] == "surface" else []),
                  doc="Image with a line coverage channel (e.g. Outline's 'lines', with draw off); anchor=surface "
                  "also reads the depth and the camera.")],
    params=[
        Param.str("channel", "lines", doc="Line coverage channel to shake (1 = full line)."),
        Param.float("amplitude", 1.5, min=0.0, max=256.0, unit="px", pixel_sized=True, doc="a: range of the sine error (eq 15); 0 = no shaking."),
        Param.float("period", 90.0, min=1.0, max=1e5, unit="px", pixel_sized=True, doc="2π/b: period of the sine error."),
        Param.float("randomness", 0.5, min=0.0, max=10.0, doc="max|r| / a: random offset per grid vertex (eq 15's r)."),
        Param.int("copies", 3, min=1, max=16, doc="Overlapping distorted copies (strokes); they darken where they overlap."),
        Param.float("light", 1.0, min=0.0, max=1.0, doc="l_c, the contour light factor of eq 14."),
        Param.int("cell", 24, min=2, max=4096, unit="px", pixel_sized=True, doc="Size of the grid rectangles."),
        Param.int("seed", 0, min=0, max=2**31 - 1, doc="Random seed."),
        Param.int("boil", 0, min=0, max=100000, unit="frames", doc="New random offsets every this many frames (line boil); 0 = never."),
        *anchor_params("anchor", "the shake's error field", "a depth AOV and a camera",
                       "Surface: eq 15 as a solid field of the surfaces' points, each contour taking its nearer "
                       "surface's.", points="the world points of their depth through the camera"),
        Param.bool("draw", True, doc="Draw the shaken lines over the beauty."),
        Param.color("color", [0.12, 0.12, 0.14, 1.0], doc="Line colour (RGBA)."),
        Param.color("background", [1.0, 1.0, 1.0, 1.0], doc="Paper colour when the input has no beauty."),
        Param.str("out_channel", "", doc="Channel for the shaken coverage; empty: replace channel."),
    ],
    produces=lambda p: (["beauty"] if p["draw"] else []) + [p["out_channel"] or p["channel"]],
    category="lines",
    uses_frame=lambda p: p["boil"] > 0,
    groups=[ParamGroup("anchoring", Anchoring)],
)
def contour_shake(ctx: Context, image: Image, *, channel: str, amplitude: float, period: float, randomness: float,
                  copies: int, light: float, cell: int, seed: int, boil: int, anchoring: Anchoring, draw: bool,
                  color: list[float], background: list[float], out_channel: str) -> Image:
    """Lee's hand-drawn contours (§4.1, eq 14–15): several copies redrawn through a shaken grid.

    Deterministic for (seed, frame // boil); with boil 0 the result does not
    depend on the frame. With anchor=surface the error field is a solid field of
    the surfaces' points (:func:`~npr_comp.ops.strokes.surface_shake_offsets`).
    """
    key = sops.boil_key(ctx.frame, boil)
    shake = dict(amplitude=amplitude, period=period, randomness=randomness, cell=cell, seed=seed, key=key)
    offsets = None
    if anchoring.anchor == "surface" and amplitude > 0:
        offsets = _surface_offsets(ctx, image, image[channel], copies, anchoring.anchor_depth, shake)
    cov = sops.shake_contours(image[channel], copies=copies, light=light, offsets=offsets, **shake)
    planes = _over(_rgba_planes(image, background), cov, color) if draw else None
    return _finish(image, planes, out_channel or channel, cov)
