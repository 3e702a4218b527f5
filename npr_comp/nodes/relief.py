"""Relief nodes: ``Inflate`` makes normals from flat regions, ``PetrovicShadows`` the shadows of cel animation.

After Petrovic et al. 2000 (shadows for cel animation: the drawing inflated, then tone, cast and
contact mattes composed over it) and Johnston's Lumo.

A drawing, a matte or a beauty with only an alpha has no normal pass; inflating its regions
(:func:`~npr_comp.ops.inflate.inflate_regions`) gives it one, so every look that needs normals
(CelShade, Pencil, InkWash, the stylized shadows' backface term...) can shade it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ChannelError
from ..image import Image
from ..ops.inflate import INFLATE_PROFILES, inflate_regions, petrovic_mattes
from ..ops.shading import id_labels
from ..registry import CAMERA, Context, Input, Param, node
from ._common import background_ids, get_ids, get_rgba, with_matte, with_rgba
from .lighting import light_params, normal_space_of, resolve_light, shading_light

NORMAL_CHANNELS = ("N.X", "N.Y", "N.Z")
SOURCES = ("auto", "id", "alpha")


def _regions(ctx: Context, image: Image, source: str) -> np.ndarray:
    """The labels to inflate: object ids, or the beauty's alpha (> 0.5) as one region."""
    if source in ("auto", "id") and image.has_role("id"):
        return id_labels(get_ids(image))
    if source == "id":
        image.role("id")  # raises, listing the channels
    names = image.role("beauty") if image.has_role("beauty") else ()
    if len(names) < 4:
        raise ChannelError(f"{ctx.node or 'Inflate'}: inflate needs an id AOV or a beauty with an alpha; channels "
                           f"present: {', '.join(image.meta.available or image.names) or '(none)'}")
    return (np.nan_to_num(image[names[3]]) > 0.5).astype(np.int64)


@node(
    "Inflate",
    inputs=[Input("image", needs=(), optional_needs=("id", "beauty", "normal"),
                  doc="Regions to inflate: object ids, or the beauty's alpha.")],
    params=[
        Param.choice("source", "auto", list(SOURCES),
                     doc="What the regions are: id (each object id a region), alpha (the beauty's alpha > 0.5, one "
                     "region), auto (ids when the image has them, else the alpha)."),
        Param.choice("profile", "round", list(INFLATE_PROFILES),
                     doc="Height of the distance d to a region's outline: round, sqrt(d (2R - d)) (a disk becomes a "
                     "hemisphere), or linear, d (a 45-degree roof)."),
        Param.float("flatten", 1.0, min=0.01, max=100.0, doc="Height multiplier: below 1 flatter (normals nearer the "
                    "viewer), above 1 steeper."),
        Param.bool("replace", False, doc="Replace the image's own normals; false: only make normals when it has none."),
        Param.str("height_channel", "", doc="Also store the height (pixels) in this channel (empty: don't)."),
    ],
    produces=lambda p: ["normal"] + ([p["height_channel"]] if p["height_channel"] else []),
    category="shading",
)
def inflate(ctx: Context, image: Image, *, source: str, profile: str, flatten: float, replace: bool,
            height_channel: str) -> Image:
    """Normals (camera space) from flat regions inflated by their distance to their outline (Petrovic, Lumo)."""
    if image.has_role("normal") and not replace:
        return image
    height, n = inflate_regions(_regions(ctx, image, source), profile=profile, flatten=flatten)
    chans = {c: np.ascontiguousarray(n[..., i]) for i, c in enumerate(NORMAL_CHANNELS)}
    if height_channel:
        chans[height_channel] = height
    return image.with_channels(chans, roles={"normal": NORMAL_CHANNELS}).with_meta(normal_space="camera")


def _ground(ctx: Context, image: Image, objects: np.ndarray, ground_ids: Any) -> tuple[np.ndarray, np.ndarray]:
    """(objects that cast, ground that receives): ``ground_ids``, else the header's npr:backgroundIds, else the
    region filling most of the frame's bottom row (warned once); without ids, everything off the objects.

    ``objects``: :func:`_regions` of the image (``auto``), so with an id AOV they are its labels."""
    if not image.has_role("id"):
        return objects, objects == 0
    ids = objects
    if ground_ids is None:
        ground_ids, how = background_ids(image)
        if how:
            ctx.warn_once("ground", f"no ground_ids and no npr:backgroundIds: {how} is the ground (set ground_ids "
                          "to choose)")
    if not isinstance(ground_ids, (list, tuple)):
        ground_ids = [] if ground_ids is None else [ground_ids]
    g = np.isin(ids, np.asarray([int(i) for i in ground_ids], np.int64))
    return np.where(g, 0, objects), g | (ids == 0)


@node(
    "PetrovicShadows",
    inputs=[Input("image", needs=("normal",), optional_needs=("id", "beauty", CAMERA),
                  doc="Normals (e.g. from Inflate), the objects (ids, else the beauty's alpha) and the beauty to shade.")],
    params=[
        *light_params(),
        Param.float("tone", 0.45, min=0.0, max=1.0, doc="Darkening by the tone matte (the objects' own shade)."),
        Param.float("tone_threshold", 0.3, min=-1.0, max=1.0, unit="N·L", doc="N·L below which an object is in its own shade."),
        Param.float("cast", 0.5, min=0.0, max=1.0, doc="Darkening by the cast matte (the objects' shadows on the ground)."),
        Param.float("cast_length", 0.8, min=0.0, max=100.0,
                    doc="How far a shadow is thrown, per pixel of the inflated height, away from the light on screen."),
        Param.float("contact", 0.5, min=0.0, max=1.0, doc="Darkening by the contact matte (where objects meet the ground)."),
        Param.float("contact_radius", 5.0, min=0.0, max=1e4, unit="px", pixel_sized=True,
                    doc="Reach of the contact shadow under an object."),
        Param.json("ground_ids", None, doc="Ids that receive the cast and contact shadows; null: the header's "
                   "npr:backgroundIds, else the id filling most of the frame's bottom row (warned once), else "
                   "everything off the objects."),
    ],
    produces=("beauty", "petrovic.tone", "petrovic.cast", "petrovic.contact"),
    category="shading",
)
def petrovic_shadows(ctx: Context, image: Image, *, light_direction: list[float], light_space: str, light: str,
                     tone: float, tone_threshold: float, cast: float, cast_length: float, contact: float,
                     contact_radius: float, ground_ids: Any) -> Image:
    """Petrovic et al.'s shadows for cel animation (§4.3.3): tone, cast and contact mattes over the image.

    The objects are inflated (:func:`~npr_comp.ops.inflate.inflate_regions`) for the heights their
    shadows are thrown by; the tone matte comes from the image's normals. The mattes are stored as
    ``petrovic.tone``, ``petrovic.cast`` and ``petrovic.contact`` (1 = shadow), and the beauty is
    multiplied by ``(1 - tone m_tone)(1 - cast m_cast)(1 - contact m_contact)``.
    """
    objects = _regions(ctx, image, "auto")
    objects, ground = _ground(ctx, image, objects, ground_ids)
    planes, lv = shading_light(ctx, image, light_direction, light_space, light)
    n = np.dstack([np.nan_to_num(p) for p in planes]).astype(np.float32)
    if normal_space_of(image) == "world":  # the cast direction is on screen: the light in camera space
        lv_screen = resolve_light(ctx, image, light_direction, light_space, light)
    else:
        lv_screen = lv
    height, _ = inflate_regions(objects)
    m = petrovic_mattes(objects, n, height, lv_screen, ground, tone_threshold=tone_threshold,
                        cast_length=cast_length, contact_radius=contact_radius)
    if lv_screen is not lv:  # the tone matte is N·L in the normals' own space
        m["tone"] = petrovic_mattes(objects, n, height, lv, ground, tone_threshold=tone_threshold,
                                    cast_length=0.0, contact_radius=0.0)["tone"]
    rgba = get_rgba(image, default=(1.0, 1.0, 1.0, 1.0))
    k = (1 - np.float32(tone) * m["tone"]) * (1 - np.float32(cast) * m["cast"]) * (1 - np.float32(contact) * m["contact"])
    rgba[..., :3] *= k[..., None]
    out = with_rgba(image, rgba)
    for name in ("tone", "cast", "contact"):
        out = with_matte(out, f"petrovic.{name}", m[name])
    return out
