"""Lights, shadow mattes and surfaces: the helpers the shading, style, pencil, ink, effects and shadow nodes share.

Where a node's light comes from (its knobs, the EXR header's lights, a light fitted to the beauty,
a default key light) and in which space N·L is taken (:func:`shading_light`, :func:`resolve_light`);
the shadow matte of a light (:func:`shadow_channel`, :func:`shadow_plane`); which pixels are
surface (:func:`surface_mask`, :func:`coverage`); the normal planes as stored or in camera space.
No node types are declared here.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ChannelError, ParamError
from ..image import Image
from ..ops.alpha import is_real_alpha
from ..ops.depth import AUTO_FAR, background_mask
from ..ops.ramps import parse_ramp
from ..registry import Context, Param
from ._common import get_normals, light_direction, lights_of

#: Camera-space direction (towards the light) used when neither a knob nor the header gives one.
DEFAULT_LIGHT = (-0.45, 0.6, 0.66)
#: Elevation of the default world-space key light when neither the header nor a camera relates the
#: world to the view: 60 degrees above the world's ground plane (so floors and tops read lit, upright
#: faces in half tone), from a fixed azimuth.
DEFAULT_WORLD_ELEVATION = 60.0
# A normal within this angle of a world axis counts as facing along it (floor detection).
_UP_TOLERANCE = math.radians(10.0)

MATERIALS = ("auto", "albedo", "beauty", "color", "none")


# ---------------------------------------------------------------------------
# shared knobs and helpers
# ---------------------------------------------------------------------------
#: ``light_space`` doc of the nodes that take N·L in the normals' own space (:func:`shading_light`).
NORMALS_SPACE_DOC = ("Space of light_direction. N·L is taken in the normals' space; a light in the other space is "
                     "converted with the file's worldToCamera (world-space normals without camera metadata, e.g. "
                     "Blender's: give light_direction with light_space=world).")


def check_light_direction(value: Any, label: str) -> Any:
    """Knob validator: ``[]`` (from the header) or 3 finite numbers, not all zero (a direction towards the light)."""
    if len(value) == 0:
        return value
    if len(value) != 3 or not all(math.isfinite(x) for x in value) or not any(x != 0 for x in value):
        raise ParamError(f"{label}: expected [] (the header's light) or 3 finite numbers, not all zero (a "
                         f"direction towards the light), got {json.dumps(list(value))}")
    return value


def check_ramp(value: Any, label: str) -> Any:
    """Knob validator of a ramp knob: a preset name or the JSON stops :func:`~npr_comp.ops.ramps.parse_ramp` reads."""
    parse_ramp(value, where=label)
    return value


def light_params(space_doc: str | None = None) -> list[Param]:
    """The light knobs every shading node has (``space_doc``: the ``light_space`` doc, default camera-space shading)."""
    return [
        Param.floats("light_direction", [], doc="Direction towards the light, 3 numbers; empty: the header's "
                     "npr:lights (else a default upper-left key light, with a warning).").with_check(
            check_light_direction),
        Param.choice("light_space", "camera", ["camera", "world"],
                     doc=space_doc or "Space of light_direction (world needs the file's worldToCamera)."),
        Param.str("light", "", doc="Header light to use, and its shadow.<light> matte; empty: the first."),
    ]


@dataclass(frozen=True)
class LightSource:
    """Which light shades: the knobs of :func:`light_params` (``light_direction``, ``light_space``, ``light``).

    A node gets one from its light knobs (``ParamGroup("light", LightSource,
    LightSource.KNOBS)``) and hands its fields to :func:`light_in`,
    :func:`resolve_light` or :func:`shading_light`.

    Parameters
    ----------
    direction : sequence of float
        Direction towards the light, 3 finite numbers not all zero, in
        ``space``; empty: the header's ``npr:lights`` (the node's
        ``light_direction``).
    space : str
        ``camera`` or ``world``: the space of ``direction`` (``light_space``).
    name : str
        The header light to use, and its ``shadow.<light>`` matte; empty:
        the first (``light``).

    Examples
    --------
    >>> LightSource(direction=[0, 0, 0])
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: light_direction: expected [] (the header's light) or 3 finite numbers, not all zero (a direction towards the light), got [0, 0, 0]
    """

    direction: Sequence[float] = ()
    space: str = "camera"
    name: str = ""

    #: The knob of each field.
    KNOBS = {"direction": "light_direction", "space": "light_space", "name": "light"}

    def __post_init__(self) -> None:
        check_light_direction(self.direction, "light_direction")
        if self.space not in ("camera", "world"):
            raise ParamError(f"light_space must be camera or world, got {self.space!r}")


def normal_space_of(img: Image) -> str:
    """``"world"`` when the image's normals are world space, else ``"camera"`` (camera or unknown: used as given)."""
    return "world" if img.meta.normal_space == "world" else "camera"


def world_to_camera_3x3(img: Image) -> np.ndarray | None:
    """The 3x3 linear part of the image's worldToCamera (float64); None without camera matrices."""
    cam = img.meta.camera
    if cam is None or cam.world_to_camera is None:
        return None
    return np.asarray(cam.world_to_camera, np.float64)[:3, :3]


def _unit_param(direction: Sequence[float]) -> np.ndarray:
    v = np.asarray(direction, np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)) or not np.linalg.norm(v) > 0:
        raise ParamError(f"light direction must be 3 finite numbers, not all zero; got {list(direction)}")
    return v / np.linalg.norm(v)


def _header_light(img: Image, light: str, prefer: str) -> tuple[np.ndarray, str, str] | None:
    """The header light's direction ``(vector, space, description)``: ``direction_<prefer>`` when the
    light has it, else the other; None when the header has no usable light."""
    lights = lights_of(img)
    if light:
        named = [l for l in lights if l.get("name") == light]
        if not named:
            raise ChannelError(f"no light '{light}' in the header; lights: "
                               f"{', '.join(str(l.get('name')) for l in lights) or '(none)'}")
        lights = named
    order = [prefer, "world" if prefer == "camera" else "camera"]
    for l in lights:
        for sp in order:
            d = l.get(f"direction_{sp}")
            if d is not None and len(d) == 3:
                v = np.asarray(d, np.float64)
                n = np.linalg.norm(v)
                if np.all(np.isfinite(v)) and n > 0:
                    return v / n, sp, f"the header light '{l.get('name', '')}' (direction_{sp})"
    return None


def light_in(ctx: Context, img: Image, direction: Sequence[float], space: str, light: str,
             target: str = "camera") -> np.ndarray:
    """Unit direction towards the light in ``target`` space (``camera`` or ``world``).

    Source: the ``light_direction`` knob (given in ``space``), else the header's ``npr:lights``
    (``direction_camera`` / ``direction_world``, whichever matches ``target``), else
    :data:`DEFAULT_LIGHT` (camera space, warned). A direction in the other space is converted
    with the image's worldToCamera (directions map by its 3x3 part, normals by the inverse
    transpose, so N·L is the same in both spaces).

    Raises
    ------
    ChannelError
        The light and ``target`` differ in space and the file has no worldToCamera; the message
        says which knobs to set.
    """
    if space not in ("camera", "world"):
        raise ParamError(f"light space must be camera or world, got '{space}'")
    default = False
    if direction:
        v, have, what = _unit_param(direction), space, f"light_direction (light_space={space})"
    else:
        in_header = bool(light or lights_of(img))
        found = _header_light(img, light, target) if in_header else None
        if found is None and in_header:
            light_direction(img, None, light=light)  # raises: the header's lights have no direction
        fitted = None if found is not None or in_header else fitted_light(img)
        if found is not None:
            v, have, what = found
        elif fitted is not None:
            v, have = fitted
            what = "the light fitted to the render's shading"
            ctx.warn_once("light", f"no light_direction knob and no npr:lights in the header; using the light fitted "
                          f"to the render's diffuse shading (beauty over albedo): towards "
                          f"{[round(float(x), 3) for x in v]} ({have} space)")
        else:
            v = np.asarray(DEFAULT_LIGHT, np.float64) / np.linalg.norm(DEFAULT_LIGHT)
            have, default = "camera", True
            what = "the default light (no light_direction knob and no npr:lights in the header)"
    if have != target:
        m = world_to_camera_3x3(img)
        node = ctx.node or "node"
        if m is None and default and target == "world":
            axis, why = world_up(img)
            v = default_world_light(axis)
            ctx.warn_once("light", f"no light_direction knob, no npr:lights in the header and no camera to place "
                          f"the default light; using a world-space key light {DEFAULT_WORLD_ELEVATION:g} deg "
                          f"above the ground of a {axis}-up world ({why}): {[round(float(x), 3) for x in v]} "
                          f"(set {node}.light_direction with light_space=world to choose)")
            return v.astype(np.float32)
        if m is None:
            if target == "world":
                raise ChannelError(
                    f"the normals are in world space but {what} is in camera space, and the file has no "
                    f"worldToCamera matrix to relate the two: give light_direction with light_space=world "
                    f"(e.g. --set {node}.light_space=world --set {node}.light_direction=[x,y,z], towards the "
                    f"light in world space)")
            raise ChannelError(
                f"{what} is in world space but this node shades in camera space, and the file has no "
                f"worldToCamera matrix to convert it: give light_direction with light_space=camera")
        try:
            v = m @ v if target == "camera" else np.linalg.solve(m, v)
        except np.linalg.LinAlgError as e:
            raise ChannelError(f"the file's worldToCamera matrix is singular: cannot convert {what}") from e
        if not np.all(np.isfinite(v)) or not np.linalg.norm(v) > 0:
            raise ChannelError(f"the file's worldToCamera matrix maps {what} to {v.tolist()}")
        v = v / np.linalg.norm(v)
    if default:
        ctx.warn_once("light", f"no light_direction knob and no npr:lights in the header; using "
                      f"{list(DEFAULT_LIGHT)} (camera space)")
    return v.astype(np.float32)


def fitted_light(img: Image) -> tuple[np.ndarray, str] | None:
    """The directional light that explains the render's diffuse shading, in the normals' space, or None.

    Needs the beauty, an albedo and normals (Blender's Combined, DiffCol and Normal passes):
    :func:`~npr_comp.ops.derive.fit_directional_light` on luminance(beauty) / luminance(albedo).
    Memoised per image. On the Blender fixture it lands within 5 degrees of the scene's sun (3.6 from the whole frame).
    """
    if not (img.has_role("beauty") and img.has_role("albedo") and img.has_role("normal")):
        return None

    def make() -> tuple[np.ndarray, str] | None:
        from ..ops.derive import fit_directional_light

        w = np.array([0.2126, 0.7152, 0.0722], np.float32)
        b = img.role_stack("beauty", 3) @ w
        a = img.role_stack("albedo", 3) @ w
        n = np.stack(raw_normal_planes(img), axis=-1)
        fit = fit_directional_light(b, a, n, valid=_surface_only(img, None) if img.has_role("depth") else None)
        return None if fit is None else (fit.direction, normal_space_of(img))

    return img.memo("fitted_light", make)


def world_up(img: Image) -> tuple[str, str]:
    """The world's up axis, ``"Z"`` or ``"Y"``, from the world-space normals, and why.

    The axis (+Z or +Y) that more surface normals face within 10 degrees of
    (floors, table tops) wins when one of them holds at least 5 % of the
    normals; otherwise Blender files (``<layer>.Normal.*`` channels) are Z-up,
    and others Y-up (Maya, Houdini, Nuke, USD's default).
    """
    nx, ny, nz = raw_normal_planes(img)
    step = max(1, max(nx.shape) // 256)
    n = np.stack([nx[::step, ::step], ny[::step, ::step], nz[::step, ::step]], -1).astype(np.float64)
    length = np.linalg.norm(n, axis=-1)
    valid = np.isfinite(length) & (length > 1e-3)
    count = int(np.count_nonzero(valid))
    if count:
        u = n[valid] / length[valid][:, None]
        cos = math.cos(_UP_TOLERANCE)
        share = {"Z": np.count_nonzero(u[:, 2] > cos) / count, "Y": np.count_nonzero(u[:, 1] > cos) / count}
        best = max(share, key=share.get)
        if share[best] >= 0.05:
            return best, f"{100 * share[best]:.0f} % of the normals face +{best}"
    blender = all(c.split(".")[-2:-1] == ["Normal"] for c in img.role("normal"))
    return ("Z", "Blender normals") if blender else ("Y", "no floor in the normals; Y-up by convention")


def default_world_light(axis: str) -> np.ndarray:
    """Unit direction towards the default world key light for a ``"Z"``- or ``"Y"``-up world.

    Examples
    --------
    >>> default_world_light("Z").round(3).tolist()
    [0.354, -0.354, 0.866]
    """
    e = math.radians(DEFAULT_WORLD_ELEVATION)
    h = math.cos(e) / math.sqrt(2.0)
    v = (h, -h, math.sin(e)) if axis == "Z" else (h, math.sin(e), h)
    return np.asarray(v, np.float64)


def resolve_light(ctx: Context, img: Image, direction: Sequence[float], space: str, light: str) -> np.ndarray:
    """Unit camera-space direction towards the light: knob, else header, else :data:`DEFAULT_LIGHT` (warned)."""
    return light_in(ctx, img, direction, space, light, "camera")


def shading_light(ctx: Context, img: Image, direction: Sequence[float], space: str,
                  light: str) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """Normals (three planes, as stored) and the unit light direction in the same space, for N·L.

    N·L is taken in the normals' own space: world-space normals (Blender) with a world-space light
    (``light_space=world`` or a header ``direction_world``) need no camera at all; a light in the
    other space is converted with worldToCamera (:func:`light_in`), never the normals.
    """
    planes = raw_normal_planes(img)
    return planes, light_in(ctx, img, direction, space, light, normal_space_of(img))


def view_space_normals(img: Image, what: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Camera-space normal planes for nodes that also need view vectors (camera space).

    World-space normals are rotated with the file's worldToCamera; without it, a ChannelError
    naming ``what`` and the missing matrix.
    """
    if normal_space_of(img) == "world" and world_to_camera_3x3(img) is None:
        img.role_stack("normal", 3)  # a missing role is named first
        raise ChannelError(
            f"{what} needs view vectors in the normals' space: the normals are in world space and the file "
            f"has no worldToCamera matrix (camera metadata) to relate them to the camera; use AOVs with "
            f"camera metadata, or with camera-space normals")
    return normal_planes(img)


def shadow_channel(img: Image, light: str = "") -> str | None:
    """The ``shadow`` role's channel for a light (``shadow.<light>``); None when the image has no shadow matte.

    With ``light`` empty: the header's first light's matte if present, else the first matte.

    Raises
    ------
    ChannelError
        ``light`` names a matte the image lacks (the message lists the mattes).
    """
    if not img.has_role("shadow"):
        return None
    names = img.role("shadow")

    def match(name: str) -> str | None:
        for n in names:
            if n == name or n.endswith("." + name) or n.endswith("_" + name) or n.split(".")[-2:-1] == [name]:
                return n
        return None

    if light:
        m = match(light)
        if m is None:
            raise ChannelError(f"no shadow matte for light '{light}'; shadow mattes: {', '.join(names)}")
        return m
    for l in lights_of(img):
        m = match(str(l.get("name", "")))
        if m is not None:
            return m
    return names[0]


def shadow_plane(img: Image, light: str = "") -> np.ndarray | None:
    """The visibility matte for a light, read through the ``shadow`` role: 1 lit, 0 occluded,
    clipped to [0, 1], **NaN occluded (0)** (the stylized-shadow convention); None if absent."""
    ch = shadow_channel(img, light)
    return None if ch is None else visibility(img[ch])


def visibility(matte: np.ndarray) -> np.ndarray:
    """A shadow matte as visibility in [0, 1]: clipped, NaN -> 0 (occluded), +inf -> 1, -inf -> 0."""
    return np.fmin(np.fmax(np.asarray(matte, np.float32), np.float32(0.0)), np.float32(1.0))


def raw_normal_planes(img: Image) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The normals as stored (camera or world space), three ``(H, W)`` planes, no copy.

    Enough wherever the space does not matter (``|N|`` for the surface mask, angles between normals).
    """
    names = img.role("normal")
    if len(names) < 3:
        img.role_stack("normal", 3)  # raises with the channel list
    return img[names[0]], img[names[1]], img[names[2]]


def normal_planes(img: Image) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Camera-space normals as three ``(H, W)`` planes (no copy when the file's are camera space)."""
    if img.meta.normal_space == "world":
        n = get_normals(img)
        return n[..., 0], n[..., 1], n[..., 2]
    return raw_normal_planes(img)


def coverage(img: Image) -> np.ndarray | None:
    """The beauty's alpha when it carries coverage (some pixel below 0.999), else None (no alpha, or an opaque film).

    Where it is real, the visible edge of the objects is the alpha's, not the depth pass's (OpenEXR's
    Beachball has depth 20 px beyond its alpha): looks shade only where alpha > 0 (the Read's
    depth_coverage already makes depth background below alpha 0.5, so there the render's own beauty
    fringe shows) and :func:`finish` premultiplies by it.
    """
    if not img.has_role("beauty") or len(img.role("beauty")) < 4:
        return None
    a = img[img.role("beauty")[3]]
    return img.memo("real_alpha", lambda: a if is_real_alpha(a) else None)


def surface_mask(img: Image, planes: tuple[np.ndarray, ...] | None = None) -> np.ndarray:
    """Pixels holding a surface: finite depth (the Read's background policy) if there is depth, else non-zero
    normals, else alpha > 0; and alpha > 0 where the beauty has a real alpha (:func:`coverage`)."""
    a = coverage(img)
    surf = _surface_only(img, planes)
    return surf & (a > 0) if a is not None else surf


def _surface_only(img: Image, planes: tuple[np.ndarray, ...] | None) -> np.ndarray:
    if img.has_role("depth"):
        z = img.role_plane("depth")
        policy = img.meta.depth_background
        if policy == "auto":
            return (z > 0) & (z < AUTO_FAR)
        far = img.meta.camera.far if img.meta.camera is not None else None
        return ~background_mask(z, background=policy, far=far)
    if planes is not None:
        nx, ny, nz = planes
        l2 = nx * nx + ny * ny + nz * nz
        return l2 > 1e-6  # NaN -> False
    if img.has_role("beauty") and len(img.role("beauty")) >= 4:
        return img[img.role("beauty")[3]] > 0
    raise ChannelError(
        "cannot tell surface from background: no depth, normal or alpha; channels present: "
        + ", ".join(img.meta.available or img.names)
    )
