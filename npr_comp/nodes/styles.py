"""Comic-style nodes (seed §4.2.1): Spawn (soft cel, pseudo edges, ramp hatching),
Hellboy (eq 23-24) and SinCity (four modes, stylistic shadows)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..image import Image
from ..ops import shading as sh
from ..ops import styles as ops
from ..ops.edges import draw_lines
from ..ops.ramps import RAMP_FILTERS, band_ramp, filtered_ramp, sample_ramp
from ..registry import CAMERA, Context, Input, Param, ParamGroup, node
from ._common import background_ids, foreground_ids as fg_ids_of, get_ids, get_rgba, with_rgba
from .shading import (finish, load_ramp, material_params, material_rgb)
from .lighting import (NORMALS_SPACE_DOC, check_ramp, light_params, normal_space_of, raw_normal_planes, shading_light, shadow_plane, surface_mask, world_to_camera_3x3)


def _filter_params(default: str = "aa") -> list[Param]:
    return [
        Param.choice("filter", default, list(RAMP_FILTERS), doc="Ramp filtering: nearest, linear or aa (anti-aliased band edges)."),
        Param.float("aa_width", 1.0, min=0.0, max=64.0, unit="px", doc="Band-edge width for filter=aa, in frame pixels (an anti-aliasing filter: not scaled with the frame)."),
    ]


def _rotate_about_view(v: np.ndarray, degrees: float) -> np.ndarray:
    """Rotate a direction about the camera's view axis (z); a direction along z is tilted about x instead."""
    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)
    x, y, z = (float(t) for t in v)
    if math.hypot(x, y) < 0.2:  # nearly along the view axis: rotating about z would change nothing
        out = np.array([x, y * c - z * s, y * s + z * c])
    else:
        out = np.array([x * c - y * s, x * s + y * c, z])
    return (out / np.linalg.norm(out)).astype(np.float32)


def _rotate_light(image: Image, lv: np.ndarray, degrees: float) -> np.ndarray:
    """:func:`_rotate_about_view` for a light in the normals' space.

    Camera-space normals: about the view axis. World-space normals: about the camera's view axis
    when the file has worldToCamera (converted there and back), else about the world z axis.
    """
    if normal_space_of(image) == "camera":
        return _rotate_about_view(lv, degrees)
    m = world_to_camera_3x3(image)
    if m is None:
        return _rotate_about_view(lv, degrees)  # world z axis: no camera to say where the view axis is
    try:
        back = np.linalg.solve(m, _rotate_about_view((m @ lv).astype(np.float32), degrees).astype(np.float64))
    except np.linalg.LinAlgError:
        return _rotate_about_view(lv, degrees)
    return (back / np.linalg.norm(back)).astype(np.float32)


# ---------------------------------------------------------------------------
# Spawn
# ---------------------------------------------------------------------------
def _spawn_widths(p: Mapping[str, Any]) -> list[str]:
    """edge_width < gradient / len(levels) with pseudo edges on the generated ramp.

    The limit of :func:`npr_comp.ops.styles.soft_cel_ramp` (a pseudo edge
    fits inside a gradient), checked at validation; not a rule of
    :class:`~npr_comp.ops.styles.SoftCel`, as a custom ramp (``ramp``,
    ``ramp_file``) replaces the soft-cel one. The other rules (at least one
    level; ``hatch_width`` below the hatching's line spacing) are the option
    groups' own.
    """
    out = []
    levels = p["levels"]
    custom = p["ramp"] is not None or bool(p["ramp_file"])
    if levels and not custom and p["pseudo_edges"] and p["gradient"] > 0:
        limit = 1.0 / len(levels) * p["gradient"]  # as soft_cel_ramp computes it
        if not p["edge_width"] < limit:
            out.append(f"edge_width: {p['edge_width']} must be below gradient / len(levels) = {limit:.4g} "
                       f"(a pseudo edge inside a gradient; {len(levels)} levels, gradient {p['gradient']})")
    return out


@node(
    "Spawn",
    inputs=[Input("image", needs=("normal",), optional_needs=("albedo", "beauty", "depth", "shadow", CAMERA),
                  doc="AOVs: normals (and albedo, depth, shadow mattes).")],
    params=[
        *light_params(NORMALS_SPACE_DOC),
        Param.floats("levels", [0.22, 0.5, 0.78, 1.0], min=0.0, max=10.0,
                     doc="Band levels, darkest first, spread uniformly over L·N (Spindler et al.)."),
        Param.float("gradient", 0.4, min=0.0, max=0.95, doc="Fraction of each band that is a gradient to the next (soft cel)."),
        Param.bool("pseudo_edges", True, doc="Thin dark intervals between each solid band and its gradient."),
        Param.float("edge_width", 0.02, min=1e-4, max=0.2, doc="Pseudo-edge width in L·N units."),
        Param.color("edge_color", [0.0, 0.0, 0.0], doc="Pseudo-edge colour."),
        Param.float("edge_max_width", 3.0, min=0.0, max=256.0, unit="px", pixel_sized=True,
                    doc="Widest a pseudo edge is drawn (0: no limit): on a flat face whose L·N falls in a pseudo edge "
                        "(a floor, a wall) the edge stays a line instead of flooding the face."),
        Param.json("ramp", None, doc="Replace the generated soft-cel ramp (JSON stops or a preset name).").with_check(check_ramp),
        Param.path("ramp_file", "", doc="Replace it from a file (.json or an image)."),
        Param.choice("hatching", "none", list(ops.SPAWN_HATCHING),
                     doc="Ramp hatching with pseudo edges (Fig. 47): iso-L·N ink lines in the dark half; cross adds a "
                     "second family from a light rotated by hatch_angle in the darkest areas."),
        Param.int("hatch_lines", 7, min=1, max=200, doc="Number of hatching lines over [0, hatch_limit]."),
        Param.float("hatch_width", 0.018, min=1e-4, max=0.5, doc="Hatching line width in L·N units."),
        Param.float("hatch_limit", 0.5, min=0.01, max=1.0, doc="No hatching above this L·N."),
        Param.float("hatch_max_width", 2.0, min=0.0, max=256.0, unit="px", pixel_sized=True,
                    doc="Widest a hatching line is drawn (0: no limit): where the lighting has an extremum or a "
                        "saddle (the lines of a torus meet) a line would swell into an ink blot."),
        Param.float("hatch_angle", 90.0, min=-360.0, max=360.0, unit="deg", doc="Rotation of the cross-hatching light."),
        *material_params(),
        *_filter_params(),
        Param.bool("shadows", True, doc="Multiply L·N by the light's shadow matte when present."),
    ],
    produces=("beauty",),
    category="styles",
    checks=[_spawn_widths],
    groups=[  # the op's option objects: their rules (a level at least, hatch_width below the line spacing)
        ParamGroup("cel", ops.SoftCel),  # run at validation
        ParamGroup("hatching", ops.RampHatching, ops.RampHatching.KNOBS),
    ],
)
def spawn(ctx: Context, image: Image, *, light_direction: list[float], light_space: str, light: str,
          cel: ops.SoftCel, ramp: Any, ramp_file: str, hatching: ops.RampHatching, hatch_angle: float,
          material: str, material_color: list[float], filter: str, aa_width: float, shadows: bool) -> Image:
    """McFarlane's Spawn style (Spindler et al.): soft cel shading with pseudo edges, optional ramp cross-hatching (§4.2.1, Fig. 46-47)."""
    planes, lv = shading_light(ctx, image, light_direction, light_space, light)  # N·L in the normals' space
    surf = surface_mask(image, planes)
    u = sh.n_dot(planes, lv)
    if shadows:
        s = shadow_plane(image, light)  # NaN: occluded
        if s is not None:
            u *= s
    u2 = sh.n_dot(planes, _rotate_light(image, lv, hatch_angle)) if hatching.mode == "cross" else None
    custom = ramp is not None or bool(ramp_file)  # the generated soft-cel ramp is the one edges can be limited on
    rgb = ops.spawn(u, valid=surf, u_cross=u2, material=material_rgb(ctx, image, material, material_color),
                    ramp=load_ramp(ctx, ramp, ramp_file, None) if custom else None, cel=cel, hatching=hatching,
                    filter=filter, aa_width=aa_width)
    return finish(image, rgb, surf)


# ---------------------------------------------------------------------------
# Hellboy
# ---------------------------------------------------------------------------
@node(
    "Hellboy",
    inputs=[Input("image", needs=("normal",), optional_needs=("depth", "shadow", "albedo", "beauty", CAMERA),
                  doc="AOVs: normals (and depth, shadow mattes).")],
    params=[
        *light_params(NORMALS_SPACE_DOC),
        Param.float("threshold", 0.25, min=0.0, max=1.0, doc="a: black below this intensity L·N (eq 23)."),
        Param.color("white", [1.0, 1.0, 1.0], doc="The 'White' of eq 23."),
        Param.color("black", [0.0, 0.0, 0.0], doc="Colour below the threshold."),
        Param.color("background", [1.0, 1.0, 1.0, 1.0], doc="RGBA of pixels without a surface (the paper)."),
        Param.float("boundary_width", 2.0, min=0.0, max=64.0, unit="px", pixel_sized=True,
                    doc="Width of the shadow-boundary lines where the intensity crosses a (eq 24); 0: none."),
        Param.float("boundary_jitter", 0.6, min=0.0, max=1.0, doc="Raggedness of the boundary lines (width wobble)."),
        Param.float("jitter_scale", 10.0, min=1.0, max=1000.0, unit="px", pixel_sized=True, doc="Feature size of the wobble."),
        Param.color("boundary_color", [0.0, 0.0, 0.0, 1.0], doc="Boundary line colour (RGBA)."),
        Param.int("seed", 0, min=0, max=2**31 - 1, doc="Seed of the wobble (fixed over frames: no boiling)."),
        Param.bool("shadows", True, doc="Cast shadows (the light's shadow matte) are inky black too."),
    ],
    produces=("beauty",),
    category="styles",
)
def hellboy(ctx: Context, image: Image, *, light_direction: list[float], light_space: str, light: str,
            threshold: float, white: list[float], black: list[float], background: list[float],
            boundary_width: float, boundary_jitter: float, jitter_scale: float, boundary_color: list[float],
            seed: int, shadows: bool) -> Image:
    """Mignola's Hellboy look (Brown 2007): black below a, else ((i·0.5)² + 0.75)·white, with ragged shadow-boundary lines (§4.2.1, eq 23-24)."""
    planes, lv = shading_light(ctx, image, light_direction, light_space, light)  # N·L in the normals' space
    surf = surface_mask(image, planes)
    i = sh.n_dot(planes, lv)  # eq 24
    if shadows:
        s = shadow_plane(image, light)  # NaN: occluded
        if s is not None:
            i = np.where(s >= 0.5, i, np.minimum(i, np.float32(-1.0))).astype(np.float32)
    i = np.nan_to_num(i, nan=-1.0)
    g = ops.hellboy(i, threshold)[..., None]
    wc = np.asarray(white[:3], np.float32)
    bc = np.asarray(black[:3], np.float32)
    rgb = np.where(g > 0, g * wc, bc).astype(np.float32)
    out = finish(image, rgb, surf, background=background)
    if boundary_width > 0:
        edges = ops.threshold_crossings(i, threshold, valid=surf)
        cov = ops.ragged_coverage(edges, width=boundary_width, jitter=boundary_jitter, scale=jitter_scale, seed=seed)
        out = with_rgba(out, draw_lines(get_rgba(out), cov, color=boundary_color))
    return out


# ---------------------------------------------------------------------------
# SinCity
# ---------------------------------------------------------------------------
def _sin_needs(p: Mapping[str, Any]) -> list[str]:
    needs = ["id"]
    if p["mode"] in ("foreground_shaded", "shaded") or p["accent_ids"]:
        needs.append("normal")
    return needs


@node(
    "SinCity",
    inputs=[Input("image", needs=_sin_needs, optional_needs=("normal", "depth", "shadow", "albedo", "beauty", CAMERA),
                  doc="AOVs: ids (foreground/background), normals for the shaded modes, shadow mattes.")],
    params=[
        Param.choice("mode", "foreground_shaded", list(ops.SIN_CITY_MODES),
                     doc="silhouette (white background, black foreground), inverse_silhouette, foreground_shaded "
                     "(background black), shaded (both shaded)."),
        Param.floats("foreground_ids", [], doc="Foreground object ids; empty: the header's npr:foregroundIds, else every "
                     "object but the background ones (the header's npr:backgroundIds, else the id filling most of "
                     "the frame's bottom row, warned once), else every object."),
        *light_params(NORMALS_SPACE_DOC),
        Param.float("threshold", 0.3, min=0.0, max=1.0, doc="Black/white boundary on L·N for the shaded modes."),
        Param.bool("stylistic_shadows", True, doc="Shadows black on foreground objects, inverted on background ones (Fig. 43)."),
        Param.color("sky", [0.0, 0.0, 0.0], doc="Colour of empty pixels in shaded mode."),
        Param.floats("accent_ids", [], doc="Objects kept in colour (material x two tones), as Miller's coloured accents."),
        *material_params(),
        *_filter_params(),
    ],
    produces=("beauty",),
    category="styles",
)
def sin_city(ctx: Context, image: Image, *, mode: str, foreground_ids: list[float], light_direction: list[float],
             light_space: str, light: str, threshold: float, stylistic_shadows: bool, sky: list[float],
             accent_ids: list[float], material: str, material_color: list[float], filter: str,
             aa_width: float) -> Image:
    """Frank Miller's Sin City (Spindler et al.): four modes and stylistic shadows (§4.2.1, Fig. 42-43); add DoubleContour after it."""
    ids = get_ids(image)
    # as stored (any space): |N| for the surface mask; N·L below only in the shaded modes / accents
    planes = raw_normal_planes(image) if image.has_role("normal") else None
    surf = surface_mask(image, planes) & (ids > 0) if image.has_role("depth") or planes is not None else ids > 0
    fg_list = fg_ids_of(image, [int(x) for x in foreground_ids])
    bg_list, how = background_ids(image) if fg_list is None else (None, "")
    if fg_list is None and bg_list:
        if how:
            ctx.warn_once("fg", f"no foreground_ids knob and no npr:foregroundIds in the header: {how} is the "
                          "background, every other object foreground (set foreground_ids to choose)")
        fg = surf & ~np.isin(sh.id_labels(ids), bg_list)
    elif fg_list is None:
        ctx.warn_once("fg", "no foreground_ids knob and no npr:foregroundIds in the header: every object is foreground")
        fg = surf
    else:
        fg = np.isin(sh.id_labels(ids), fg_list) & surf
    shade = None
    accent = accent_rgb = None
    aa = aa_width if filter == "aa" else 0.0
    if planes is not None and (mode in ("foreground_shaded", "shaded") or accent_ids):
        planes, lv = shading_light(ctx, image, light_direction, light_space, light)
        u = sh.n_dot(planes, lv)
        bw = filtered_ramp(band_ramp([threshold], [0.0, 1.0]), filter, 0)
        shade = np.array(sample_ramp(bw, u, aa_width=aa, valid=surf, channels=3)[..., 0])
        if accent_ids:
            accent = np.isin(sh.id_labels(ids), [int(x) for x in accent_ids])
            tones = filtered_ramp(band_ramp([threshold], [0.3, 1.0]), filter, 0)
            accent_rgb = np.array(sample_ramp(tones, u, aa_width=aa, valid=surf, channels=3))
            mat = material_rgb(ctx, image, material, material_color)
            if mat is not None:
                accent_rgb *= mat
    shadow = None
    if stylistic_shadows:
        shadow = shadow_plane(image, light)  # NaN: occluded
        if shadow is None:
            ctx.warn_once("shadow", "no shadow matte (shadow role): no stylistic shadows")
    rgb = ops.sin_city(mode, surface=surf, foreground=fg, shade=shade, shadow=shadow, sky=sky[:3],
                       accent=accent, accent_rgb=accent_rgb)
    h, w = image.shape
    return with_rgba(image, np.concatenate([rgb, np.ones((h, w, 1), np.float32)], axis=2))

