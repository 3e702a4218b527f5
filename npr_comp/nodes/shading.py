"""Interior shading nodes (seed §3.2): CelShade (Lake hard shading and luminance bands),
Decaudin (flat cels with shadows, several lights) and SpecularRamp (Winnemöller's 2D ramp).

The material and background-passthrough helpers here are shared with
:mod:`npr_comp.nodes.styles` and :mod:`npr_comp.nodes.effects`; the light,
shadow-matte and surface helpers live in :mod:`npr_comp.nodes.lighting`.
"""

from __future__ import annotations

import colorsys
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..camera import camera_positions, pixel_rays
from ..errors import ChannelError, ParamError
from ..image import Image
from ..ops import shading as ops
from ..ops.color import finite_color
from ..io.ramps import read_ramp, read_ramp2d
from ..ops.ramps import RAMP_FILTERS, Ramp, band_ramp, for_rows, parse_ramp
from ..registry import CAMERA, Context, Input, Param, ParamGroup, node
from ._common import RGBA, finite_plane, get_ids, lights_of, with_rgba
from .lighting import (LightSource, MATERIALS, NORMALS_SPACE_DOC, check_light_direction, check_ramp,
                       coverage, light_in, light_params, normal_space_of, raw_normal_planes, resolve_light,
                       shading_light, shadow_channel, shadow_plane, surface_mask, view_space_normals,
                       visibility)


def material_params(default: str = "auto") -> list[Param]:
    return [
        Param.choice("material", default, MATERIALS,
                     doc="Colour multiplying the ramp (eq 4's a_m = d_m): auto = albedo AOV, else beauty, else "
                     "material_color; none = the ramp's colours as they are (artist colours)."),
        Param.color("material_color", [0.8, 0.8, 0.8], doc="Material colour for material=color (and auto without albedo/beauty)."),
    ]


@dataclass(frozen=True)
class Material:
    """The colour multiplying the ramp (eq 4's ``a_m = d_m``): the knobs of :func:`material_params`.

    Parameters
    ----------
    source : str
        One of :data:`MATERIALS` (the node's ``material``): ``auto`` = the
        albedo AOV, else the beauty, else ``color``; ``none`` = the ramp's
        colours as they are.
    color : sequence of float
        Linear RGB(A) for ``source=color`` (and ``auto`` without albedo or
        beauty); the node's ``material_color``.

    Examples
    --------
    >>> Material(source="paint")
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: material must be one of auto, albedo, beauty, color, none, got 'paint'
    """

    source: str = "auto"
    color: Sequence[float] = (0.8, 0.8, 0.8, 1.0)

    #: The knob of each field.
    KNOBS = {"source": "material", "color": "material_color"}

    def __post_init__(self) -> None:
        if self.source not in MATERIALS:
            raise ParamError(f"material must be one of {', '.join(MATERIALS)}, got {self.source!r}")


def material_rgb(ctx: Context, img: Image, source: str, color: Sequence[float]) -> np.ndarray | None:
    """``(H, W, 3)`` material colour (or None for ``none``)."""
    m = material_planes(ctx, img, source, color)
    return None if m is None else np.stack(m, -1)


def material_planes(ctx: Context, img: Image, source: str,
                    color: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The material colour as three ``(H, W)`` planes (shared with the image, no copy); None for ``none``."""
    if source == "none":
        return None
    if source == "auto":
        source = "albedo" if img.has_role("albedo") else "beauty" if img.has_role("beauty") else "color"
        if source != "albedo":
            ctx.warn_once("material", f"no albedo AOV: the material colour comes from the {source}")
    if source in ("albedo", "beauty"):
        names = img.role(source)
        if len(names) < 3 and source == "albedo":
            img.role_stack("albedo", 3)  # raises naming the channels
        planes = tuple(finite_plane(img, names[k]) for k in (0, min(1, len(names) - 1), min(2, len(names) - 1)))
        a = coverage(img) if source == "beauty" else None
        if a is not None:  # a premultiplied beauty: its colour, not colour x coverage (finish applies the coverage)
            return img.memo("straight_beauty", lambda: _unpremultiply(planes, a))
        return planes
    h, w = img.shape
    return tuple(np.broadcast_to(np.float32(c), (h, w)) for c in color[:3])  # type: ignore[return-value]


def _unpremultiply(planes: Sequence[np.ndarray], alpha: np.ndarray) -> tuple[np.ndarray, ...]:
    """Straight colour of premultiplied planes: divided by alpha where 0 < alpha < 1 (elsewhere unchanged)."""
    part = (alpha > 0) & (alpha < 1)
    out = []
    for p in planes:
        q = p.copy()
        q[part] = p[part] / alpha[part]
        out.append(q)
    return tuple(out)


def new_rgba(shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """A planar ``(4, H, W)`` buffer and its ``(H, W, 3)`` colour view (ops write into it with ``out=``)."""
    buf = np.empty((4,) + tuple(shape), np.float32)
    return buf, buf[:3].transpose(1, 2, 0)


def finish(img: Image, rgb: np.ndarray, surface: np.ndarray, *, background: Sequence[float] | None = None,
           buffer: np.ndarray | None = None, rgb_done: bool = False) -> Image:
    """Write ``rgb`` on surface pixels; elsewhere the input beauty (or ``background`` RGBA) shows.

    A = 1 on surfaces; where the beauty has a real alpha (:func:`coverage`), A is that alpha and the
    surface colour is premultiplied by it, so the look keeps the render's soft visible edge.

    ``rgb`` is ``(H, W, 3)``; pass the planar ``buffer`` it views (from
    :func:`new_rgba`) to composite in place (``rgb_done``: the background
    colour is already there, only alpha is left). Other channels pass through.
    """
    h, w = img.shape
    if buffer is None:
        buffer = np.empty((4, h, w), np.float32)
        for c in range(3):
            buffer[c] = rgb[..., c]
    beauty = None
    if background is None and img.has_role("beauty"):
        names = img.role("beauty")
        beauty = [finite_plane(img, names[min(c, len(names) - 1)]) for c in range(3)]  # NaN/inf: finite
        alpha = finite_plane(img, names[3]) if len(names) >= 4 else None
    real = coverage(img) if beauty is not None else None
    bg = None if background is None else [np.float32(x) for x in background]
    one = np.float32(1.0)

    def work(r0: int, r1: int) -> None:
        s = surface[r0:r1]
        ns = ~s
        if bg is not None:
            for c in range(3):
                np.copyto(buffer[c, r0:r1], bg[c], where=ns)
            buffer[3, r0:r1] = bg[3]
            np.copyto(buffer[3, r0:r1], one, where=s)
        elif beauty is not None:
            if not rgb_done:
                for c in range(3):
                    np.copyto(buffer[c, r0:r1], beauty[c][r0:r1], where=ns)
            if real is not None:  # the look keeps the visible (alpha) edge: premultiplied by the coverage
                a = real[r0:r1]
                np.copyto(buffer[3, r0:r1], a)
                for c in range(3):
                    np.copyto(buffer[c, r0:r1], buffer[c, r0:r1] * a, where=s & (a < one))
            elif alpha is not None:
                np.maximum(alpha[r0:r1], s, out=buffer[3, r0:r1])
            else:
                buffer[3, r0:r1] = one
        else:
            for c in range(3):
                np.copyto(buffer[c, r0:r1], np.float32(0.0), where=ns)
            buffer[3, r0:r1] = s

    for_rows(work, h)
    return with_rgba(img, buffer.transpose(1, 2, 0))


def load_ramp(ctx: Context, ramp: Any, ramp_file: str, default: Ramp | None) -> Ramp | None:
    """The ramp from ``ramp_file`` (JSON or image), else the ``ramp`` knob (JSON / preset), else ``default``."""
    if ramp_file:
        return read_ramp(ctx.resolve_path(ramp_file))
    if ramp is not None:
        return parse_ramp(ramp, where=f"{ctx.node or 'node'}.ramp")
    return default


def ramp_params() -> list[Param]:
    return [
        Param.json("ramp", None, doc="A ramp: list of [position, colour, interpolation] stops, {\"stops\": ..., "
                   "\"interpolation\": ...}, or a preset name (lake, three_tone, two_lights, soft); null: bands from "
                   "thresholds.").with_check(check_ramp),
        Param.path("ramp_file", "", doc="Ramp from a file: .json (as the ramp knob) or an image (middle row, one texel per pixel)."),
        Param.choice("filter", "aa", RAMP_FILTERS, doc="nearest: hard exact band edges; linear: the ramp baked to "
                     "'texels' texels and linearly filtered (the seed's soft, too-wide edges); aa: exact, edges "
                     "anti-aliased over aa_width pixels following the local gradient of L·N."),
        Param.int("texels", 0, min=0, max=65536, doc="Texture size for nearest/linear (0: exact; linear: one texel per stop)."),
        Param.float("aa_width", 1.0, min=0.0, max=64.0, unit="px", doc="Band-edge width for filter=aa, in frame pixels (an anti-aliasing filter: not scaled with the frame)."),
    ]


@dataclass(frozen=True)
class CelRamp:
    """CelShade's 1D texture and how it is read: the knobs of :func:`ramp_params`.

    Parameters
    ----------
    ramp : Any
        A ramp (JSON stops or a preset name, :func:`~npr_comp.ops.ramps.parse_ramp`);
        None: the bands of :class:`LakeBands`.
    ramp_file : str
        A ramp file (``.json`` or an image), replacing ``ramp``; empty: none.
    filter : str
        One of :data:`~npr_comp.ops.ramps.RAMP_FILTERS`.
    texels : int
        Texture size for ``nearest``/``linear``, >= 0 (0: exact).
    aa_width : float
        Band-edge width for ``aa``, frame pixels, >= 0.

    Examples
    --------
    >>> CelRamp(filter="cubic")
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: filter must be one of nearest, linear, aa, got 'cubic'
    """

    ramp: Any = None
    ramp_file: str = ""
    filter: str = "aa"
    texels: int = 0
    aa_width: float = 1.0

    def __post_init__(self) -> None:
        if self.filter not in RAMP_FILTERS:
            raise ParamError(f"filter must be one of {', '.join(RAMP_FILTERS)}, got {self.filter!r}")
        if not (isinstance(self.texels, (int, np.integer)) and self.texels >= 0):
            raise ParamError(f"texels must be an integer >= 0, got {self.texels!r}")
        if not (self.aa_width >= 0 and math.isfinite(self.aa_width)):
            raise ParamError(f"aa_width must be >= 0 pixels, got {self.aa_width}")


@dataclass(frozen=True)
class LakeBands:
    """CelShade's bands without a ramp: Lake's eq 4 coefficients over thresholds of ``max(L·N, 0)`` (§3.2).

    In luminance mode the same thresholds split the luminance and the levels
    are the bands' output luminances.

    Parameters
    ----------
    thresholds : sequence of float
        Band boundaries (``n`` thresholds give ``n + 1`` bands).
    levels : sequence of float
        Per band, the ``L·N`` value put into eq 4 (luminance mode: the
        band's luminance); empty: the default (:func:`~npr_comp.ops.shading.band_levels`,
        or the bands' middles). Otherwise ``len(thresholds) + 1`` values.
    ambient_global, ambient, diffuse : float
        ``a_g``, ``a_l``, ``d_l`` of eq 4 (:func:`~npr_comp.ops.shading.lake_ramp`).

    Examples
    --------
    >>> LakeBands(thresholds=[0.2, 0.6], levels=[0.1, 0.5])
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: levels: 2 thresholds make 3 bands, got 2 levels
    """

    thresholds: Sequence[float] = (0.5,)
    levels: Sequence[float] = ()
    ambient_global: float = 0.1
    ambient: float = 0.2
    diffuse: float = 0.7

    def __post_init__(self) -> None:
        n = len(self.thresholds) + 1
        if self.levels and len(self.levels) != n:
            raise ParamError(f"levels: {len(self.thresholds)} thresholds make {n} bands, got {len(self.levels)} levels")


# ---------------------------------------------------------------------------
# CelShade
# ---------------------------------------------------------------------------
def _cel_needs(p: Mapping[str, Any]) -> list[str]:
    if p["source"] == "normal":
        return ["normal"]
    if p["source"] == "luminance":
        lay = p["luminance_layer"]
        if not lay:
            return ["beauty"]
        return [lay] if lay in ("albedo", "beauty") else [f"{lay}.R", f"{lay}.G", f"{lay}.B"]
    return []


@node(
    "CelShade",
    inputs=[Input("image", needs=_cel_needs, optional_needs=("normal", "beauty", "albedo", "depth", "shadow", CAMERA),
                  doc="AOVs: normals (and albedo, depth, shadow mattes), or a beauty for luminance bands.")],
    params=[
        *light_params(NORMALS_SPACE_DOC),
        Param.choice("source", "auto", ["auto", "normal", "luminance"],
                     doc="normal: max(L·N, 0) indexes the ramp (Lake); luminance: quantize the beauty's luminance "
                     "keeping hue (no normals needed); auto: normal when the image has normals."),
        *ramp_params(),
        Param.floats("thresholds", [0.5], min=0.0, max=1.0, doc="Band boundaries on max(L·N, 0) when ramp is null "
                     "(n thresholds give n + 1 bands)."),
        Param.floats("levels", [], doc="Per band, the L·N value put into eq 4 (default 0 ... 1 evenly); in luminance "
                     "mode the band's output luminance (default the band's middle)."),
        Param.float("ambient_global", 0.1, min=0.0, max=10.0, doc="a_g of eq 4."),
        Param.float("ambient", 0.2, min=0.0, max=10.0, doc="a_l of eq 4."),
        Param.float("diffuse", 0.7, min=0.0, max=10.0, doc="d_l of eq 4."),
        *material_params(),
        Param.bool("shadows", True, doc="Multiply L·N by the light's shadow matte (shadow role) when present."),
        Param.str("luminance_layer", "", doc="Luminance mode: layer whose R,G,B is quantized (e.g. 'diffuse', "
                  "'albedo'); empty: the beauty."),
    ],
    produces=("beauty",),
    category="shading",
    version=1,
    groups=[  # the levels-per-band rule (LakeBands) runs at validation
        ParamGroup("light", LightSource, LightSource.KNOBS),
        ParamGroup("texture", CelRamp),
        ParamGroup("bands", LakeBands),
        ParamGroup("material", Material, Material.KNOBS),
    ],
)
def cel_shade(ctx: Context, image: Image, *, light: LightSource, source: str, texture: CelRamp, bands: LakeBands,
              material: Material, shadows: bool, luminance_layer: str) -> Image:
    """Lake hard shading: max(L·N, 0) indexes a 1D ramp (§3.2, eq 4, Fig. 15); or luminance bands without normals."""
    if source == "auto":
        source = "normal" if image.has_role("normal") else "luminance"
        if source == "luminance":
            ctx.warn_once("source", "no normal AOV: quantizing the beauty's luminance instead of L·N")
    if source == "luminance":
        return _luminance_bands(ctx, image, texture, bands, luminance_layer)
    planes, lv = shading_light(ctx, image, light.direction, light.space, light.name)  # N·L in the normals' space
    surf = surface_mask(image, planes)
    default = ops.lake_ramp(bands.thresholds, levels=bands.levels or None, ambient_global=bands.ambient_global,
                            ambient=bands.ambient, diffuse=bands.diffuse)
    r = load_ramp(ctx, texture.ramp, texture.ramp_file, default)
    ch = shadow_channel(image, light.name) if shadows else None
    mat = material_planes(ctx, image, material.source, material.color)
    buf, rgb = new_rgba(image.shape)
    bg = None
    if image.has_role("beauty"):
        names = image.role("beauty")
        bg = tuple(finite_plane(image, names[min(c, len(names) - 1)]) for c in range(3))
    ops.cel_shade(planes, lv, r, filter=texture.filter, texels=texture.texels, aa_width=texture.aa_width,
                  shadow=image[ch] if ch else None, material=mat, valid=surf, background=bg, out=rgb)
    return finish(image, rgb, surf, buffer=buf, rgb_done=bg is not None)


def _luminance_bands(ctx: Context, image: Image, texture: CelRamp, bands: LakeBands, layer: str) -> Image:
    if not layer:
        rgb = image.role_stack("beauty", 3) if len(image.role("beauty")) >= 3 else np.repeat(image.role_stack("beauty", 1), 3, 2)
        rgb = finite_color(rgb)
    elif layer in ("albedo", "beauty"):
        rgb = image.role_stack(layer, 3)
    else:
        rgb = image.stack([f"{layer}.R", f"{layer}.G", f"{layer}.B"])
    thresholds = bands.thresholds
    edges = [0.0, *thresholds, 1.0]
    lv = bands.levels or [(a + b) / 2 for a, b in zip(edges, edges[1:])]
    r = load_ramp(ctx, texture.ramp, texture.ramp_file, band_ramp(thresholds, lv))
    try:
        surf = surface_mask(image)
    except ChannelError:
        surf = np.ones(image.shape, bool)
    out = ops.quantize_luminance(rgb, r, filter=texture.filter, texels=texture.texels, aa_width=texture.aa_width,
                                 valid=surf)
    return finish(image, out, surf)


# ---------------------------------------------------------------------------
# Decaudin
# ---------------------------------------------------------------------------
def id_palette(oid: int) -> tuple[float, float, float]:
    """A distinct, stable colour for an id (golden-ratio hues), linear RGB."""
    hue = (oid * 0.6180339887) % 1.0
    r, g, b = colorsys.hsv_to_rgb(hue, 0.55, 0.9)
    return (r ** 2.2, g ** 2.2, b ** 2.2)


def flat_colors(img: Image, source: str, id_colors: Any, color: Sequence[float]) -> np.ndarray:
    """``(H, W, 3)`` flat colour per object: from ids (``id_colors`` then the palette), the albedo, the beauty or a colour."""
    h, w = img.shape
    if source == "auto":
        source = "ids" if id_colors else "albedo" if img.has_role("albedo") else "ids" if img.has_role("id") else "color"
    if source == "albedo":
        return img.role_stack("albedo", 3)
    if source == "beauty":
        return img.role_stack("beauty", 3)
    if source == "color":
        return np.ascontiguousarray(np.broadcast_to(np.asarray(color[:3], np.float32), (h, w, 3)))
    if id_colors is not None and not isinstance(id_colors, Mapping):
        raise ParamError("id_colors must be an object {id: [r, g, b]}")
    ids = ops.id_labels(get_ids(img))
    present = np.unique(ids)
    mapping = {int(k): v for k, v in (id_colors or {}).items()}
    lut_ids = present[present > 0]
    out = np.zeros((h, w, 3), np.float32)
    for oid in lut_ids:
        c = mapping.get(int(oid))
        if c is None:
            c = id_palette(int(oid))
        elif isinstance(c, (int, float)):
            c = (float(c),) * 3
        out[ids == oid] = np.asarray(c, np.float32).ravel()[:3]
    return out


def _decaudin_needs(p: Mapping[str, Any]) -> list[str]:
    needs = ["normal"] if p["backface"] else []
    src = p["color_source"]
    if src in ("albedo", "beauty"):
        needs.append(src)
    elif src == "ids":
        needs.append("id")
    return needs


@node(
    "Decaudin",
    inputs=[Input("image", needs=_decaudin_needs, optional_needs=("normal", "id", "albedo", "beauty", "depth", "shadow", CAMERA),
                  doc="AOVs: ids or albedo, normals, shadow mattes (shadow.<light>).")],
    params=[
        Param.choice("color_source", "auto", ["auto", "ids", "albedo", "beauty", "color"],
                     doc="Flat colour: ids (id_colors, else a stable palette), albedo, beauty or color; auto: ids when "
                     "id_colors is given, else albedo, else ids."),
        Param.json("id_colors", {}, doc="Object id -> colour, e.g. {\"1\": [0.8, 0.2, 0.1]}."),
        Param.color("color", [0.8, 0.8, 0.8], doc="Colour for color_source=color."),
        Param.color("shadow_tint", [0.45, 0.45, 0.55], doc="Multiplier of the flat colour where no light reaches."),
        Param.choice("merge", "mean", list(ops.MERGE_LIGHTS),
                     doc="How lights combine: mean (two lights give three tones), max (lit by any), min (shadowed by any)."),
        Param.str("lights", "", doc="Comma-separated header lights to use; empty: all the header's lights (or one "
                  "light from light_direction)."),
        Param.floats("light_direction", [], doc="A single light's direction when the header has no npr:lights.").with_check(
            check_light_direction),
        Param.choice("light_space", "camera", ["camera", "world"], doc=NORMALS_SPACE_DOC),
        Param.bool("backface", True, doc="Backface shadowing: unlit where L·N < 0."),
        Param.bool("shadows", True, doc="Projected shadows from the shadow.<light> mattes."),
    ],
    produces=("beauty",),
    category="shading",
)
def decaudin(ctx: Context, image: Image, *, color_source: str, id_colors: Any, color: list[float],
             shadow_tint: list[float], merge: str, lights: str, light_direction: list[float], light_space: str,
             backface: bool, shadows: bool) -> Image:
    """Decaudin's flat cels: one colour per object, darkened by shadow mattes and backface shadowing, lights merged (§3.2, Fig. 17)."""
    flat = flat_colors(image, color_source, id_colors, color)
    # normals only for backface shadowing (N·L in the normals' own space) and, as stored, for the surface mask
    planes = raw_normal_planes(image) if backface or image.has_role("normal") else None
    target = normal_space_of(image)
    surf = surface_mask(image, planes)
    header = lights_of(image)
    wanted = [s.strip() for s in lights.split(",") if s.strip()]
    entries: list[tuple[str, np.ndarray | None, float]] = []

    def direction(knob: Sequence[float], name: str) -> np.ndarray | None:
        # the light is only needed for the backface test; shadow mattes alone need no direction
        return light_in(ctx, image, knob, light_space, name, target) if backface else None

    if light_direction or not header:
        lv = direction(light_direction, wanted[0] if wanted else "")
        entries.append((wanted[0] if wanted else "", lv, 1.0))
    else:
        names = wanted or [str(l.get("name", "")) for l in header]
        for nm in names:
            l = next((x for x in header if str(x.get("name", "")) == nm), None)
            if l is None:
                raise ChannelError(f"no light '{nm}' in the header; lights: {', '.join(str(x.get('name')) for x in header)}")
            entries.append((nm, direction([], nm), float(l.get("intensity", 1.0) or 1.0)))
    vis = []
    for nm, lv, _ in entries:
        v = np.ones(image.shape, np.float32)
        if backface:
            with np.errstate(invalid="ignore", over="ignore"):  # NaN/inf normals: unlit
                v *= ops.n_dot(planes, lv) > 0
        if shadows:
            try:
                ch = shadow_channel(image, nm) if nm else shadow_channel(image)
            except ChannelError:  # this light casts no matte
                ch = None
            if ch is not None:
                v *= visibility(image[ch])  # NaN in the matte: occluded
            elif nm:
                ctx.warn_once(f"shadow:{nm}", f"no shadow matte for light '{nm}': only backface shadowing")
        vis.append(v)
    rgb = ops.decaudin(flat, np.stack(vis), shadow_tint=shadow_tint[:3], merge=merge,
                       weights=[e[2] for e in entries])
    return finish(image, rgb, surf)


# ---------------------------------------------------------------------------
# SpecularRamp (Winnemöller)
# ---------------------------------------------------------------------------
VIEW_MODES = ("per_pixel", "constant", "constant_corrected")


def view_rays(ctx: Context, img: Image) -> np.ndarray:
    """Per-pixel unit view vectors from the eye to the point (camera space), from the header's camera."""
    if img.meta.camera is None:
        ctx.warn_once("camera", "no camera in the header: assuming an orthographic view along -z")
    return pixel_rays(img.shape, img.meta.camera, pixel_aspect=img.meta.pixel_aspect)


def constant_views(ctx: Context, img: Image, surf: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[int, Any]]:
    """Winnemöller's constant view vector per object (bbox centre, eq 10) and sin α (eq 11)."""
    z = img.role_plane("depth")
    zc = np.where(surf, z, np.float32(np.inf))
    pos = camera_positions(zc, img.meta.camera, pixel_aspect=img.meta.pixel_aspect)
    ids = get_ids(img) if img.has_role("id") else surf.astype(np.float32)
    if not img.has_role("id"):
        ctx.warn_once("ids", "no id AOV: the whole image is one object for the constant view vector")
    return ops.object_view_vectors(pos, np.where(surf, ids, 0))


@dataclass(frozen=True)
class SpecularMap:
    """SpecularRamp's 2D shading map (Winnemöller, §3.2, Fig. 19): a file, or generated from a diffuse ramp and a highlight.

    The map is indexed by the specular term (columns, x) and the diffuse
    term (rows, y, bottom up).

    Parameters
    ----------
    ramp_file : str
        A 2D map image (:func:`~npr_comp.io.ramps.read_ramp2d`); empty: the
        map is generated from the fields below.
    ramp : Any
        Diffuse ramp of the generated map (as CelShade's ramp); None: bands
        from ``thresholds`` (eq 4, :func:`~npr_comp.ops.shading.lake_ramp`).
    thresholds : sequence of float
        Diffuse band boundaries when ``ramp`` is None.
    specular_threshold : float
        Specular index at and above which the highlight colour shows, in (0, 1].
    highlight : sequence of float
        Linear RGB(A) of the highlight of the generated map.

    Examples
    --------
    >>> SpecularMap(specular_threshold=0.0)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: specular_threshold must be in (0, 1], got 0.0
    """

    ramp_file: str = ""
    ramp: Any = None
    thresholds: Sequence[float] = (0.5,)
    specular_threshold: float = 0.5
    highlight: Sequence[float] = (1.0, 1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        if not 0 < self.specular_threshold <= 1:
            raise ParamError(f"specular_threshold must be in (0, 1], got {self.specular_threshold}")


def _spec_needs(p: Mapping[str, Any]) -> list[str]:
    return ["normal"] + (["depth"] if p["view"] != "per_pixel" else [])


@node(
    "SpecularRamp",
    inputs=[Input("image", needs=_spec_needs, optional_needs=("albedo", "beauty", "depth", "id", "shadow", CAMERA),
                  doc="AOVs: normals (camera from the header for per-pixel view vectors), depth and ids for the "
                  "constant-view approximation.")],
    params=[
        *light_params(),
        Param.float("shininess", 30.0, min=0.01, max=10000.0, doc="Phong exponent, applied before indexing (eq 5)."),
        Param.path("ramp_file", "", doc="2D shading map image: x (columns) = specular 0..1, y (rows, bottom up) = "
                   "diffuse 0..1; empty: generated from the diffuse ramp and specular_threshold."),
        Param.json("ramp", None, doc="Diffuse ramp of the generated map (as CelShade's ramp); null: bands from thresholds (eq 4).").with_check(check_ramp),
        Param.floats("thresholds", [0.5], min=0.0, max=1.0, doc="Diffuse band boundaries when ramp is null."),
        Param.float("specular_threshold", 0.5, min=1e-6, max=1.0, doc="Specular index above which the highlight colour shows."),
        Param.color("highlight", [1.0, 1.0, 1.0], doc="Highlight colour of the generated map."),
        *material_params(),
        Param.bool("multiply_material", True, doc="Multiply a ramp_file map by the material."),
        Param.choice("filter", "aa", list(RAMP_FILTERS), doc="nearest / aa (generated map), linear (bilinear ramp_file)."),
        Param.float("aa_width", 1.0, min=0.0, max=64.0, unit="px", doc="Edge width for filter=aa, in frame pixels (an anti-aliasing filter: not scaled with the frame)."),
        Param.choice("view", "per_pixel", list(VIEW_MODES),
                     doc="per_pixel: exact view vectors; constant: one per object (bounding-box centre, eq 10), "
                     "back-facing pixels become holes; constant_corrected: plus the perspective correction angle (eq 11)."),
        Param.color("hole_color", [0.0, 0.0, 0.0, 0.0], doc="RGBA of pixels the constant-view test marks back-facing."),
        Param.bool("shadows", True, doc="No light (diffuse 0, no highlight) in the light's shadow matte."),
    ],
    produces=("beauty",),
    category="shading",
    groups=[
        ParamGroup("light", LightSource, LightSource.KNOBS),
        ParamGroup("shading_map", SpecularMap),
        ParamGroup("material", Material, Material.KNOBS),
    ],
)
def specular_ramp(ctx: Context, image: Image, *, light: LightSource, shininess: float, shading_map: SpecularMap,
                  material: Material, multiply_material: bool, filter: str, aa_width: float, view: str,
                  hole_color: list[float], shadows: bool) -> Image:
    """Winnemöller's comic specular: a 2D ramp indexed by max(N·L, 0) and max(R·V, 0)^shininess (§3.2, eq 5-6, 12-13)."""
    planes = view_space_normals(image, f"{ctx.node or 'SpecularRamp'} (SpecularRamp's R·V)")  # camera space
    surf = surface_mask(image, planes)
    lv = resolve_light(ctx, image, light.direction, light.space, light.name)
    if view == "per_pixel":
        v = view_rays(ctx, image)
        holes = None
    else:
        v, sin_a, _ = constant_views(ctx, image, surf)
        nv = ops.n_dot(planes, np.nan_to_num(v))
        holes = surf & ~ops.front_facing(nv, sin_a if view == "constant_corrected" else 0.0)
        v = np.where(np.isfinite(v), v, np.float32([0, 0, -1])).astype(np.float32)
    mat = material_rgb(ctx, image, material.source, material.color)
    m = shading_map
    tex = read_ramp2d(ctx.resolve_path(m.ramp_file)) if m.ramp_file else None
    diffuse_ramp = load_ramp(ctx, m.ramp, "", ops.lake_ramp(m.thresholds))
    shadow = shadow_plane(image, light.name) if shadows else None
    rgb, _, _ = ops.specular_shade(planes, lv, v, shininess=shininess, diffuse_ramp=diffuse_ramp,
                                   specular_threshold=m.specular_threshold, highlight=m.highlight[:3], material=mat,
                                   texture=tex, multiply_material=multiply_material, filter=filter,
                                   aa_width=aa_width, valid=surf, shadow=shadow)
    return _spec_finish(image, rgb, surf, holes, hole_color)


def _spec_finish(image: Image, rgb: np.ndarray, surf: np.ndarray, holes: np.ndarray | None,
                 hole_color: list[float]) -> Image:
    out = finish(image, rgb, surf)
    if holes is None or not holes.any():
        return out
    planes = {c: np.array(out[c]) for c in RGBA}
    for c, v in zip(RGBA, hole_color):
        planes[c][holes] = v
    return out.with_channels(planes)

