"""Ink-wash nodes: ``XuanPaper`` (the paper texture) and ``InkWash`` (the painting). Seed §4.2.

``Read -> InkWash(paper=XuanPaper) -> Write``: InkWash runs the three passes of
Yuan et al. (interior shading, silhouettes, composition) in one node, so the
intermediate planes never travel the graph; set ``layers`` to also get them
as channels (``ink.interior``, ``ink.lines``). XuanPaper is a frame-independent
source: the evaluator computes it once per sequence and InkWash tiles it to
each frame.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..camera import view_vectors
from ..errors import ChannelError, ParamError
from ..image import Image, ImageMeta
from ..io.images import read_image
from ..ops import ink as ops
from ..ops.anchor import Anchoring, sample_tiled, surface_layers
from ..ops.paper import PAPER_FITS, paper_fit, xuan_paper
from ..registry import CAMERA, Context, Input, Param, ParamGroup, node
from ._common import VN_LOWER_DOC, RGBA, get_depth, get_normals, light_direction, lights_of, with_matte, with_rgba
from ._common import anchor_params, surface_frame
from .lighting import check_light_direction, surface_mask

#: Channel of XuanPaper's fibre density (InkWash's bleeding reads it).
FIBRES = "paper.fibres"
PAPER_SCALE = "npr:paperPixelScale"
#: Light used when neither a knob nor the header gives one (towards the upper right front).
DEFAULT_LIGHT = (0.4, 0.6, 0.7)


# ---------------------------------------------------------------------------
# XuanPaper
# ---------------------------------------------------------------------------
def _paper_fingerprint(params: Mapping[str, Any], ctx: Context) -> Any:
    f = params.get("file")
    if not f:
        return None
    path = str(ctx.resolve_path(f))
    try:
        st = os.stat(path)
    except OSError:
        return [path, "missing"]
    return [path, st.st_size, st.st_mtime_ns]


def _scan_fibres(lum: np.ndarray) -> np.ndarray:
    """A fibre-density estimate for a scanned paper: its normalised absolute high-pass."""
    import cv2

    hp = np.abs(lum - cv2.GaussianBlur(lum, (0, 0), 3.0, borderType=cv2.BORDER_REFLECT))
    s = float(hp.std())
    return np.clip(hp / (4 * s), 0, 1).astype(np.float32) if s > 1e-9 else np.zeros_like(lum)


@dataclass(frozen=True)
class PaperFibres:
    """The XuanPaper node's fibre layer: the ``F`` of :func:`~npr_comp.ops.paper.xuan_paper` (seed §4.2, Fig. 40).

    Parameters
    ----------
    density : float
        Fibres per megapixel. The node's ``fibres``.
    length : float
        Median fibre length, pixels (varies ±35 %). The node's ``fibre_length``.
    width : float
        Median fibre width, pixels (varies ±40 %). The node's ``fibre_width``.
    curl : float
        Spread of a fibre's total bend, radians (0: straight). The node's ``fibre_curl``.
    contrast : float
        How much a fibre darkens the paper (negative: lighter fibres). The node's ``fibre_contrast``.
    """

    density: float = 1000.0
    length: float = 70.0
    width: float = 1.0
    curl: float = 0.6
    contrast: float = 0.08

    #: The XuanPaper node's knob of each field.
    KNOBS = {"density": "fibres", "length": "fibre_length", "width": "fibre_width", "curl": "fibre_curl",
             "contrast": "fibre_contrast"}


@node(
    "XuanPaper",
    inputs=[Input("format", passthrough=False, required=False, optional_needs=("beauty", "depth", "normal"),
                  doc="Optional: take the size (and metadata) from this image. Its key follows that image's, so "
                      "a per-frame Read here recomputes the paper every frame; prefer width/height (InkWash "
                      "tiles the paper to each frame).")],
    params=[
        Param.int("width", 1920, min=1, max=16384, unit="px", doc="Tile width when no format input."),
        Param.int("height", 1080, min=1, max=16384, unit="px", doc="Tile height when no format input."),
        Param.int("seed", 0, min=0, max=2**31 - 1, doc="Random seed: the same seed and size give the same paper."),
        Param.path("file", "", doc="A paper image (a scan) to use instead of the procedural paper (read with "
                                   "OpenImageIO; integer files are sRGB-decoded). Stretched to the format input "
                                   "when connected."),
        Param.float("base", 0.93, min=0.0, max=1.0, doc="Mean brightness of the pulp."),
        Param.float("fibres", 1000.0, min=0.0, max=1e5, unit="per Mpx", doc="Fibres per megapixel."),
        Param.float("fibre_length", 70.0, min=0.0, max=1e5, unit="px", pixel_sized=True,
                    doc="Median fibre length (varies ±35 %)."),
        Param.float("fibre_width", 1.0, min=0.05, max=64.0, unit="px", pixel_sized=True,
                    doc="Median fibre width (varies ±40 %); thinner than a pixel draws fainter."),
        Param.float("fibre_curl", 0.6, min=0.0, max=2 * math.pi, unit="rad", doc="Spread of a fibre's total bend (0: straight)."),
        Param.float("fibre_contrast", 0.08, min=-1.0, max=1.0,
                    doc="How much a fibre darkens the paper (negative: lighter fibres)."),
        Param.float("clouds", 0.035, min=0.0, max=1.0, doc="Amplitude of the low-frequency cloudiness (relative std)."),
        Param.float("cloud_scale", 30.0, min=0.001, max=1e5, unit="px", pixel_sized=True, doc="Size of the clouds (σ)."),
        Param.float("grain", 0.015, min=0.0, max=1.0, doc="Amplitude of the fine grain (relative std)."),
        Param.color("tint", [1.0, 1.0, 1.0, 1.0], min=0.0, max=1.0, doc="Colour multiplying the paper (RGB, linear); InkWash's paper_tint multiplies again."),
    ],
    produces=("beauty",),
    category="ink",
    uses_frame=False,
    fingerprint=_paper_fingerprint,
    groups=[ParamGroup("fibres", PaperFibres, PaperFibres.KNOBS)],
)
def xuan_paper_node(ctx: Context, format: Image | None, *, width: int, height: int, seed: int, file: str,
                    base: float, fibres: PaperFibres, clouds: float, cloud_scale: float, grain: float,
                    tint: list[float]) -> Image:
    """Xuan paper: procedural, seeded and seamlessly tileable (fibres, clouds, grain), or a scanned image.

    Writes R,G,B,A (A = 1) and ``paper.fibres`` (fibre density in [0, 1],
    for InkWash's ink bleeding; estimated from the high-pass of a scan).
    Frame-independent: computed once per sequence.
    """
    shape = format.shape if format is not None else (height, width)
    if format is not None and len(format) == 0:
        raise ChannelError("XuanPaper: the format input has no channels to take a size from "
                           "(it needs a beauty, depth or normal AOV)")
    if file:
        img = read_image(ctx.resolve_path(file))
        rgb = img[..., :3] if img.shape[2] >= 3 else np.repeat(img[..., :1], 3, axis=2)
        if format is not None:
            rgb = paper_fit(rgb, shape, mode="stretch")
        rgb = np.clip(rgb, 0.0, 1.0)
        lum = (0.2126 * rgb[..., 0] + 0.7152 * rgb[..., 1] + 0.0722 * rgb[..., 2]).astype(np.float32)
        fib = _scan_fibres(lum)
    else:
        grey, fib = xuan_paper(shape, seed=seed, base=base, fibres=fibres.density, fibre_length=fibres.length,
                               fibre_width=fibres.width, fibre_curl=fibres.curl, fibre_contrast=fibres.contrast,
                               clouds=clouds, cloud_scale=cloud_scale, grain=grain, return_fibres=True)
        rgb = np.repeat(grey[..., None], 3, axis=2)
    rgb = rgb * np.asarray(tint[:3], np.float32)
    h, w = rgb.shape[:2]
    planes = {c: np.ascontiguousarray(rgb[..., i]) for i, c in enumerate(RGBA[:3])}
    planes["A"] = np.ones((h, w), np.float32)
    planes[FIBRES] = fib
    meta = format.meta.evolve(roles={}) if format is not None else ImageMeta()
    # The pixel scale its knobs were applied at (1: a tile at reference resolution), so InkWash resamples
    # the paper by the rest of the frame's scale.
    attrs = {**meta.attributes, PAPER_SCALE: ctx.pixel_scale}
    return Image(planes, meta.evolve(roles={"beauty": RGBA}, attributes=attrs))


# ---------------------------------------------------------------------------
# InkWash
# ---------------------------------------------------------------------------
_VIEW_CACHE: "OrderedDict[Any, tuple[tuple[np.ndarray, ...], np.ndarray]]" = OrderedDict()
_PAPER_CACHE: list[Any] = []  # [paper Image or None, key, terms, fibres, fitted paper]: one entry
_TEXTURE_CACHE: list[Any] = []  # [paper Image, its texture stack]: one entry


def _view(shape: tuple[int, int], img: Image) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """Per-pixel view vectors and their gradient, memoised by (shape, camera): a still camera computes them once."""
    cam = img.meta.camera
    key = (shape, None if cam is None else cam.key(), img.meta.pixel_aspect)
    v = _VIEW_CACHE.get(key)
    if v is None:
        vv = view_vectors(shape, cam, pixel_aspect=img.meta.pixel_aspect)
        planes = tuple(np.ascontiguousarray(vv[..., i]) for i in range(3))
        v = (planes, ops.ink_view_gradient(planes))
        _VIEW_CACHE[key] = v
        while len(_VIEW_CACHE) > 2:
            _VIEW_CACHE.popitem(last=False)
    else:
        _VIEW_CACHE.move_to_end(key)
    return v


def _paper_terms(paper: Image | None, shape: tuple[int, int], fit: str, ink: tuple[float, ...],
                 tint: tuple[float, ...], scale: float = 1.0
                 ) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray | None, np.ndarray | None]:
    """:func:`~npr_comp.ops.ink.ink_paper_terms` of the paper fitted to the frame, its fibres, and the fitted
    paper itself (``(H, W, 3)``; None without a paper).

    Memoised for the last paper image: the evaluator hands InkWash the same
    cached XuanPaper result on every frame, so the fit and the products run
    once a sequence. ``scale`` (the frame's pixel scale) resamples a tiled
    paper, whose pixel-sized knobs are at the reference height, to the frame.
    """
    key = (shape, fit, ink, tint, scale)
    c = _PAPER_CACHE
    if c and c[0] is paper and c[1] == key:
        return c[2], c[3], c[4]
    prgb = fib = None
    if paper is not None:
        names = paper.role("beauty")
        prgb = np.empty((3,) + shape, np.float32).transpose(1, 2, 0)
        for i in range(3):  # a grey paper repeats its one channel
            prgb[..., i] = paper_fit(paper[names[min(i, len(names) - 1)]], shape, mode=fit, scale=scale)
        fib = paper_fit(paper[FIBRES], shape, mode=fit, scale=scale) if FIBRES in paper else None
    terms = ops.ink_paper_terms(prgb, shape, ink_color=ink, paper_tint=tint)
    c[:] = [paper, key, terms, fib, prgb]
    return terms, fib, prgb


def _paper_texture(paper: Image) -> np.ndarray:
    """``(H, W, 3 or 4)`` the paper's RGB (a grey paper's one channel repeated) and fibres, made once per paper
    image (the Paper node's result is the same object every frame)."""
    c = _TEXTURE_CACHE
    if c and c[0] is paper:
        return c[1]
    names = paper.role("beauty")
    tex = np.dstack([paper[names[min(i, len(names) - 1)]] for i in range(3)]
                    + ([paper[FIBRES]] if FIBRES in paper else []))
    c[:] = [paper, tex]
    return tex


def _anchored_paper(ctx: Context, image: Image, paper: Image, anchoring: Anchoring, tone: ops.InkTone,
                    scale: float, screen: np.ndarray, fib: np.ndarray | None
                    ) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray | None] | None:
    """The paper terms and fibres with the paper fixed on the surfaces (the sky keeps ``screen``, the paper
    fitted to the frame); None (warned once) without what anchors it."""
    surf = surface_mask(image)
    frame, why = surface_frame(image, surf)
    if frame is None:
        ctx.warn_once("paper_anchor", f"paper_anchor=surface needs a camera and normals, but {why}: the paper "
                      "stays on the screen")
        return None
    layers = surface_layers(frame, None, scale=scale, anchor_depth=anchoring.anchor_depth)
    shape = image.shape
    on = sample_tiled(_paper_texture(paper), layers)
    prgb = np.where(surf[..., None], on[..., :3], screen).astype(np.float32)
    if fib is not None and on.shape[2] > 3:
        fib = np.where(surf, on[..., 3], fib).astype(np.float32)
    return ops.ink_paper_terms(prgb, shape, ink_color=tone.ink_color, paper_tint=tone.paper_tint), fib


def _id_list(v: Any, where: str) -> list[int]:
    """Ids from a knob or a header attribute: a number, a list, or a JSON / comma string."""
    if v is None or v == "":
        return []
    if isinstance(v, (bytes, str)):
        text = v.decode() if isinstance(v, bytes) else v
        try:
            v = json.loads(text)
        except ValueError:
            v = [t for t in text.replace(";", ",").split(",") if t.strip()]
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        v = [v]
    try:
        return [int(float(x)) for x in v]
    except (TypeError, ValueError):
        raise ParamError(f"{where}: expected a list of object ids, got {json.dumps(v, default=str)}") from None


def _vec(v: Any, where: str) -> list[float]:
    if (not isinstance(v, (list, tuple)) or len(v) != 3
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)):
        raise ParamError(f"{where}: expected 3 numbers (a direction towards the light), got {json.dumps(v, default=str)}")
    return [float(x) for x in v]


def _check_lights_by_id(value: Any, label: str) -> Any:
    """Knob validator of lights_by_id: null or an object {"id": [x, y, z]} of integer ids and light directions."""
    if value is None:
        return value
    if not isinstance(value, Mapping):
        raise ParamError(f'{label}: expected an object {{"id": [x, y, z]}}, got {json.dumps(value, default=str)}')
    for k, v in value.items():
        try:
            int(k)
        except (TypeError, ValueError):
            raise ParamError(f"{label}: key {k!r} is not an integer object id") from None
        check_light_direction(_vec(v, f"{label}.{k}"), f"{label}.{k}")
    return value


def _world_light(img: Image, name: str) -> list[float] | None:
    for l in lights_of(img):
        if name and l.get("name") != name:
            continue
        d = l.get("direction_world")
        if d is not None and len(d) == 3:
            return [float(x) for x in d]
    return None


@dataclass(frozen=True, eq=False)
class InkLights:
    """The InkWash node's lights: the main light and the per-object ones, as given by its knobs.

    Parameters
    ----------
    direction : sequence of float
        Direction towards the light (3 numbers) in ``space``; empty: the
        header's ``npr:lights`` (``name``, else the first). The node's ``light``.
    space : str
        ``camera`` or ``world``: the space of ``direction`` and ``by_id``. The node's ``light_space``.
    name : str
        Header light to use when ``direction`` is empty. The node's ``light_name``.
    by_id : mapping, optional
        Per-object lights static relative to the object, ``{"id": [x, y, z]}``;
        other ids use the main light. The node's ``lights_by_id``.
    """

    direction: Sequence[float] = ()
    space: str = "camera"
    name: str = ""
    by_id: Mapping[str, Sequence[float]] | None = None

    #: The InkWash node's knob of each field.
    KNOBS = {"direction": "light", "space": "light_space", "name": "light_name", "by_id": "lights_by_id"}


def _resolve_lights(ctx: Context, img: Image, camera_normals: bool,
                    lights: InkLights) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """The main light and the per-id lights, in the normals' space."""
    light, light_space, light_name, lights_by_id = lights.direction, lights.space, lights.name, lights.by_id
    if lights_by_id is None:
        lights_by_id = {}
    if not isinstance(lights_by_id, Mapping):
        raise ParamError('InkWash.lights_by_id: expected an object {"id": [x, y, z]}, got '
                         f"{json.dumps(lights_by_id, default=str)}")
    per: dict[int, list[float]] = {}
    for k, v in lights_by_id.items():
        try:
            kid = int(k)
        except (TypeError, ValueError):
            raise ParamError(f"InkWash.lights_by_id: key {k!r} is not an integer object id") from None
        per[kid] = _vec(v, f"InkWash.lights_by_id.{k}")
    if light and len(light) != 3:
        raise ParamError(f"InkWash.light: expected 3 numbers or [] (from the header), got {light}")

    if camera_normals:
        def conv(v: list[float]) -> np.ndarray:
            return light_direction(img, v, space=light_space)

        if light:
            main = conv(light)
        else:
            try:
                main = light_direction(img, None, light=light_name)
            except ChannelError:
                if light_name:
                    raise
                ctx.warn_once("light", f"no light knob and no npr:lights in the header: using the default "
                                       f"camera-space light {list(DEFAULT_LIGHT)}")
                main = np.asarray(DEFAULT_LIGHT, np.float32)
        return main, {k: conv(v) for k, v in per.items()}

    # World-space normals without a camera: light in world space, no conversion possible or needed.
    if (light or per) and light_space != "world":
        raise ChannelError(
            "the normals are in world space and the input has no camera to rotate a camera-space light "
            "direction into world space: give the light knobs in world space (light_space: world)"
        )
    if light:
        main = np.asarray(light, np.float32)
    else:
        w = _world_light(img, light_name)
        if w is None:
            ctx.warn_once("light", f"world-space normals, no light knob and no world light in the header: "
                                   f"using the default direction {list(DEFAULT_LIGHT)} in world space")
            w = list(DEFAULT_LIGHT)
        main = np.asarray(w, np.float32)
    return main, {k: np.asarray(v, np.float32) for k, v in per.items()}


_INK_DOC = "Ink tone: black or brown pine-soot ink, or custom (ink_color)."


@node(
    "InkWash",
    inputs=[
        Input("image", needs=("normal",), optional_needs=lambda p: ["depth", "id", "beauty", CAMERA] + (
            ["position", "rest"] if p["paper_anchor"] == "surface" else []),
              doc="AOVs: normals (camera space, or world space with a camera) and, for the boundary and "
                  "fallback lines, depth and/or ids; a beauty only lends its alpha."),
        Input("paper", needs=("beauty",), optional_needs=(FIBRES,), passthrough=False, required=False,
              doc="Paper (XuanPaper or any image), tiled or stretched to the frame; none: plain paper_tint."),
    ],
    params=[
        Param.floats("light", [], doc="Direction towards the light (3 numbers) in light_space; [] = the header's "
                                      "npr:lights (light_name, else the first).").with_check(check_light_direction),
        Param.choice("light_space", "camera", ["camera", "world"], doc="Space of light and lights_by_id."),
        Param.str("light_name", "", doc="Header light to use when light is []."),
        Param.json("lights_by_id", {}, doc='Per-object lights static relative to the object: {"id": [x, y, z]}; '
                                           "other ids use light.").with_check(_check_lights_by_id),
        Param.json("paper_ids", None, doc="Object ids left as bare paper (no interior ink, no V·N lines; boundary "
                                          "lines still apply): null = the header's npr:backgroundIds (a ground "
                                          "plane), [] = none."),
        Param.floats("thresholds", list(ops.EQ19_THRESHOLDS), min=0.0, max=1.0,
                     doc="Eq 19 interval bounds of the diffuse value N·L (increasing)."),
        Param.floats("levels", list(ops.EQ19_LEVELS), min=0.0, max=1.0,
                     doc="Eq 19 values, one more than thresholds, 1 = no ink (dark diffuse -> light ink)."),
        Param.int("texture_size", 256, min=2, max=65536, unit="texels", doc="Texels of the 1D shading texture."),
        Param.float("shade_blur", 0.04, min=0.0, max=1.0, unit="N·L",
                    doc="Eq 20: σ of the Gaussian blurring the shading texture (ink dispersion); 0: hard bands."),
        Param.choice("silhouettes", "auto", ["auto", "view_normal", "edges"],
                     doc="auto: V·N when there are camera-space normals and a camera, else depth/id edges "
                         "(logged once); view_normal: always V·N (orthographic without a camera); edges: depth/id only."),
        Param.float("vn_threshold", 0.3, min=0.0, max=1.0, unit="V·N",
                    doc="Eq 22: V·N at or below it is silhouette.").with_aliases("threshold"),
        Param.float("vn_lower", 0.0, min=-1.0, max=1.0, unit="V·N", doc=VN_LOWER_DOC).with_aliases("lower"),
        Param.float("line_softness", 0.05, min=0.0, max=1.0, unit="V·N",
                    doc="Width of the edge texture's ramp from ink to paper above vn_threshold (0: a hard step)."),
        Param.float("line_tone", 0.0, min=0.0, max=1.0, doc="Value of the lines in the edge texture (0 = full ink)."),
        Param.bool("antialias", True, doc="Filter the edge texture over each pixel's V·N footprint (coverage AA)."),
        Param.float("max_line_width", 12.0, min=0.0, max=1e6, unit="px", pixel_sized=True,
                    doc="Keep V·N silhouette ink only within this distance of a contour, so flat surfaces seen "
                        "at grazing angles (ground planes) stay paper; 0: the seed's pure threshold."),
        Param.choice("boundary", "depth+id", list(ops.SILHOUETTE_BOUNDARIES),
                     doc="Boundary lines added to the V·N silhouettes, which miss flat faces' outlines."),
        Param.float("depth_threshold", 0.05, min=1e-6, max=1e6, unit="relative",
                    doc="Relative depth jump making a boundary/fallback line."),
        Param.float("line_width", 2.5, min=0.0, max=256.0, unit="px", pixel_sized=True,
                    doc="Width of the boundary/fallback lines."),
        Param.int("box", 3, min=1, max=1023, unit="px", pixel_sized=True, doc="Box filter on the silhouettes (1: none)."),
        Param.float("line_blur", 1.0, min=0.0, max=1000.0, unit="px", pixel_sized=True,
                    doc="σ of the Gaussian after the box filter (0: none)."),
        Param.float("line_strength", 1.6, min=0.0, max=100.0,
                    doc="Ink multiplier after smoothing (restores blurred thin lines' darkness)."),
        Param.float("bleed", 1.0, min=0.0, max=10.0, doc="Extension: ink bleeding into the paper's fibres (0: off)."),
        Param.float("bleed_radius", 3.5, min=0.01, max=1000.0, unit="px", pixel_sized=True, doc="Reach of the bleeding (σ)."),
        Param.float("bleed_fibres", 0.8, min=0.0, max=1.0,
                    doc="How much the fibres steer the bleeding (0: isotropic; needs the paper's paper.fibres)."),
        Param.choice("ink", "black", ["black", "brown", "custom"], doc=_INK_DOC),
        Param.color("ink_color", list(ops.INK_TONES["black"]), min=0.0, max=1.0, doc="Ink colour when ink is custom."),
        Param.color("paper_tint", [0.95, 0.91, 0.82], min=0.0, max=1.0,
                    doc="Multiplies the paper (the paper colour without a paper input)."),
        Param.choice("paper_fit", "tile", list(PAPER_FITS), doc="How the paper meets the frame size: tile or stretch."),
        *anchor_params("paper_anchor", "the paper's grain and fibres",
                       "a camera (or a position pass to recover one from) and normals",
                       "Surface: the sky keeps the screen's paper."),
        Param.bool("use_alpha", True, doc="Scale the interior ink by the beauty's alpha when there is one."),
        Param.bool("layers", False, doc="Also output ink.interior and ink.lines (values, 1 = paper)."),
    ],
    produces=("beauty",),
    category="ink",
    version=2,
    groups=[  # the op's option objects: their rules (vn_lower <= vn_threshold, increasing thresholds, ...)
        ParamGroup("lights", InkLights, InkLights.KNOBS),  # the node's own: resolved into the op's light, InkAovs
        ParamGroup("shading", ops.InkShading),  # run at validation
        ParamGroup("lines", ops.InkLines),
        ParamGroup("bleed", ops.InkBleed, ops.InkBleed.KNOBS),
        ParamGroup("tone", ops.InkTone),  # ink_color: the custom ink's; replaced by the ink's tone here
        ParamGroup("anchoring", Anchoring, {"anchor": "paper_anchor"}),
    ],
)
def ink_wash(ctx: Context, image: Image, paper: Image | None, *, lights: InkLights, paper_ids: Any,
             shading: ops.InkShading, lines: ops.InkLines, bleed: ops.InkBleed, ink: str, tone: ops.InkTone,
             paper_fit: str, anchoring: Anchoring, use_alpha: bool, layers: bool) -> Image:
    """Chinese ink-wash painting (seed §4.2, Yuan et al. 2007): banded ink shading, V·N silhouettes, Xuan paper.

    Interior: N·L through the eq 19 shading texture blurred by eq 20.
    Silhouettes: V·N through the edge texture, anti-aliased, box + Gaussian
    smoothed; depth/id edges instead when the input lacks a camera or has
    world-space normals without one (logged once). Composition: silhouettes
    × interior × paper, in black or brown ink; ink bleeding along the
    paper's fibres as an extension. Writes R,G,B,A (opaque).
    """
    shape = image.shape
    cam = image.meta.camera
    world_no_cam = image.meta.normal_space == "world" and (cam is None or cam.world_to_camera is None)
    if world_no_cam or image.meta.normal_space != "world":
        # no conversion: hand the planes over as they are (no (H, W, 3) copy)
        names = image.role("normal")
        if len(names) < 3:
            image.role_stack("normal", 3)  # raises, naming the channels
        normals: Any = tuple(image[c] for c in names[:3])
    else:
        normals = get_normals(image)  # world -> camera with the image's camera
    depth = get_depth(image) if image.has_role("depth") else None

    silhouettes, boundary = lines.silhouettes, lines.boundary
    if silhouettes == "edges":
        use_vn = False
    elif silhouettes == "view_normal":
        if world_no_cam:
            raise ChannelError("silhouettes: view_normal needs camera-space normals, but the normals are in world "
                               "space and the input has no camera (use auto or edges)")
        use_vn = True
    else:
        use_vn = not world_no_cam and cam is not None
        if not use_vn:
            why = ("the normals are in world space and there is no camera to bring them into camera space"
                   if world_no_cam else "the input has no camera metadata for the view vectors")
            ctx.warn_once("fallback", f"{why}: silhouettes come from depth and id edges instead of V·N")
    bare_ids = _id_list(image.meta.attributes.get("npr:backgroundIds") if paper_ids is None else paper_ids,
                        "InkWash.paper_ids" if paper_ids is not None else "npr:backgroundIds")
    want_ids = (not use_vn) or boundary == "depth+id" or bool(lights.by_id) or bool(bare_ids)
    # the raw plane: every consumer below treats NaN ids itself (get_ids would copy the plane to say so)
    ids = image.role_plane("id") if want_ids and image.has_role("id") else None
    bare = None
    if bare_ids and ids is not None:
        bare = np.isin(ids, np.asarray(bare_ids, np.float32))
    if not use_vn and depth is None and ids is None:
        raise ChannelError(
            "InkWash needs a depth or id AOV for its depth/id silhouettes (V·N silhouettes are off or unavailable); "
            f"channels present: {', '.join(image.meta.available or image.names)}"
        )
    view, view_grad = _view(shape, image) if use_vn else (None, None)

    main, per = _resolve_lights(ctx, image, not world_no_cam, lights)

    coverage = None
    if use_alpha and image.has_role("beauty") and len(image.role("beauty")) >= 4:
        coverage = image[image.role("beauty")[3]]

    ink_rgb = tuple(tone.ink_color[:3] if ink == "custom" else ops.INK_TONES[ink])
    tone = dataclasses.replace(tone, ink_color=ink_rgb, paper_tint=tuple(tone.paper_tint[:3]))
    made_at = float(paper.meta.attributes.get(PAPER_SCALE, 1.0)) if paper is not None else 1.0
    scale = ctx.pixel_scale / made_at
    terms, fib, screen = _paper_terms(paper, shape, paper_fit, tone.ink_color, tone.paper_tint, scale)
    if anchoring.anchor == "surface" and paper is not None:
        anchored = _anchored_paper(ctx, image, paper, anchoring, tone, scale, screen, fib)
        if anchored is not None:
            terms, fib = anchored
    rgba = np.empty((4,) + shape, np.float32).transpose(1, 2, 0)  # channel-planar: with_rgba copies nothing
    line_ids = ids if ((not use_vn) or boundary == "depth+id" or per) else None
    aovs = ops.InkAovs(view=view, view_gradient=view_grad, depth=depth, depth_background="inf", ids=line_ids,
                       coverage=coverage, bare=bare, lights_by_id=per or None, fibres=fib, paper_terms=terms)
    lines = dataclasses.replace(lines, silhouettes="view_normal" if use_vn else "edges")  # auto resolved above
    _, lay = ops.ink_wash(normals, main, aovs, shading, lines, bleed, tone, out=rgba, return_layers=True)
    rgba[..., 3] = 1.0
    out = with_rgba(image, rgba)
    if layers:
        out = with_matte(out, "ink.interior", lay["interior"])
        out = with_matte(out, "ink.lines", lay["silhouettes"])
    return out
