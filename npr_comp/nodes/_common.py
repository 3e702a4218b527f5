"""Helpers shared by node wrappers: getting AOVs out of an Image in the
conventions the ops expect, and putting RGBA results back.

Not a node module (its name starts with ``_``, so the registry skips it).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..camera import camera_positions, projection_mode, world_to_camera_normals
from ..errors import ChannelError, ParamError
from ..image import Image
from ..ops.anchor import SurfaceFrame, rest_jacobian
from ..ops.color import finite_color
from ..ops.depth import canonical_depth
from ..ops.shading import id_labels

__all__ = [
    "get_rgba",
    "with_rgba",
    "get_depth",
    "get_normals",
    "get_ids",
    "with_matte",
    "lights_of",
    "light_direction",
    "foreground_ids",
    "RGBA",
    "finite_plane",
    "surface_frame",
    "camera_focal",
    "anchor_params",
    "background_ids",
    "camera_to_world_points",
]

RGBA = ("R", "G", "B", "A")


def finite_plane(img: Image, name: str) -> np.ndarray:
    """Channel ``name`` with NaN -> 0 and +-inf -> +-65504 (:func:`~npr_comp.ops.color.finite_color`),
    checked once per Image (memoised): several steps of a node read the same beauty planes."""
    return img.memo(f"finite:{name}", lambda: finite_color(img[name]))


def get_rgba(img: Image, *, default: tuple[float, float, float, float] | None = None) -> np.ndarray:
    """The beauty as ``(H, W, 4)`` float32 (alpha 1 when the beauty has none).

    Parameters
    ----------
    img : Image
        Input image.
    default : tuple of 4 float, optional
        Colour to use when the image has no beauty (else ChannelError).
    """
    if not img.has_role("beauty"):
        if default is None:
            img.role("beauty")  # raises with the channels present
        h, w = img.shape
        return np.broadcast_to(np.asarray(default, np.float32), (h, w, 4)).copy()
    names = img.role("beauty")
    h, w = img.shape
    out = np.empty((h, w, 4), np.float32)
    n = min(len(names), 4)
    for i in range(n):
        out[..., i] = img[names[i]]
    out = finite_color(out)  # a render's NaN / inf pixels: 0 / +-65504, so they spread no further
    if n == 1:  # grey beauty
        out[..., 1] = out[..., 0]
        out[..., 2] = out[..., 0]
    if n < 4:
        out[..., 3] = 1.0
    return out


def with_rgba(img: Image, rgba: np.ndarray) -> Image:
    """``img`` with R,G,B,A replaced by ``rgba`` ``(H, W, 4)`` and the beauty role pointing at them.

    The previous beauty channels are dropped when they had other names
    (e.g. ``ViewLayer.Combined.R``), so exactly one beauty remains.
    """
    old = set(img.meta.roles.get("beauty", ())) - set(RGBA)
    planes = {c: np.ascontiguousarray(rgba[..., i]) for i, c in enumerate(RGBA)}
    return img.with_channels(planes, roles={"beauty": RGBA}, drop=old)


def with_rgba_planes(img: Image, planes: Sequence[np.ndarray]) -> Image:
    """:func:`with_rgba` from four ``(H, W)`` float32 planes (used as they are, no copy).

    The planes may be ``img``'s own, drawn into in place (a donated input): the result then
    forgets where they were read (:attr:`~npr_comp.image.ImageMeta.origins`), so a writer
    takes them for what they are, channels a node made, not the file's passed through.
    """
    old = set(img.meta.roles.get("beauty", ())) - set(RGBA)
    out = img.with_channels(dict(zip(RGBA, planes)), roles={"beauty": RGBA}, drop=old)
    mine = {id(p) for p in planes}
    kept = {k: o for k, o in out.meta.origins.items() if not (k in out.names and id(out[k]) in mine)}
    return out.with_meta(origins=kept) if len(kept) != len(out.meta.origins) else out


def with_matte(img: Image, name: str, matte: np.ndarray, role: str | None = None) -> Image:
    """``img`` with a matte channel added (passthrough of everything else)."""
    roles = None
    if role is not None:
        names = tuple(n for n in img.meta.roles.get(role, ()) if n != name) + (name,)
        roles = {role: names}
    return img.with_channels({name: np.asarray(matte, np.float32)}, roles=roles)


def get_depth(img: Image) -> np.ndarray:
    """Canonical depth ``(H, W)`` float32: background at +inf (the Read's policy).

    Computed once per Image and shared: treat it as read-only.
    """
    z = img.role_plane("depth")
    far = img.meta.camera.far if img.meta.camera is not None else None
    policy = img.meta.depth_background
    if policy == "far" and far is None:
        raise ChannelError("depth_background 'far' needs the camera's far plane (npr:far), which the file lacks")
    return img.memo("canonical_depth", lambda: canonical_depth(z, background=policy, far=far))


def get_normals(img: Image, *, space: str = "camera") -> np.ndarray:
    """Normals ``(H, W, 3)`` float32 in ``space`` (camera space by default).

    World-space normals are rotated into camera space with the image's
    camera; without a camera that is an error naming what is missing.
    """
    n = img.role_stack("normal", 3)
    have = img.meta.normal_space
    if space == "camera" and have == "world":
        if img.meta.camera is None or img.meta.camera.world_to_camera is None:
            raise ChannelError(
                "the normals are in world space and the file has no worldToCamera matrix to bring them "
                "into camera space; use AOVs with camera metadata (worldToCamera), or camera-space normals"
            )
        return world_to_camera_normals(n, img.meta.camera)
    return n


def get_ids(img: Image) -> np.ndarray:
    """Object ids ``(H, W)`` float32 (integers; NaN -> 0)."""
    return np.nan_to_num(img.role_plane("id"), nan=0.0)


def get_motion(img: Image, role: str = "backward") -> np.ndarray:
    """Motion vectors ``(H, W, 2)`` float32 in the arrays' orientation: pixels, ``x`` right, ``y`` down.

    ``role`` is ``backward`` (to the previous frame) or ``forward`` (to the next). Files store
    them ``y`` up (Blender's ``Vector`` pass, Nuke's ``forward``/``backward.u/v``): the second
    component is negated here; non-finite values are 0 (no motion known). Raises
    :class:`~npr_comp.errors.ChannelError` (listing the channels) without the role.
    """
    if role not in ("backward", "forward"):
        raise ParamError(f"motion role must be backward or forward, got {role!r}")
    u, v = (img[c] for c in _two(img, role))
    out = np.empty(img.shape + (2,), np.float32)
    out[..., 0] = u
    np.negative(v, out=out[..., 1])
    out[~np.isfinite(out)] = 0.0
    return out


def _two(img: Image, role: str) -> tuple[str, str]:
    names = img.role(role)
    if len(names) < 2:
        img.role_stack(role, 2)  # raises, listing the channels
    return names[0], names[1]


def lights_of(img: Image) -> list[dict[str, Any]]:
    """The lights described in the header attribute ``npr:lights`` (a JSON list).

    Each entry: ``{"name", "type", "direction_camera": [x, y, z] (unit, towards the light),
    "direction_world", "color", "intensity"}``; empty when the file has none.
    """
    raw = img.meta.attributes.get("npr:lights")
    if not raw:
        return []
    try:
        lights = json.loads(raw) if isinstance(raw, (str, bytes)) else raw
    except ValueError:
        return []
    return [l for l in lights if isinstance(l, dict)] if isinstance(lights, list) else []


def light_direction(img: Image, direction: Sequence[float] | None = None, *, space: str = "camera",
                    light: str = "") -> np.ndarray:
    """Unit vector towards the light, in camera space (matching :func:`get_normals`).

    Parameters
    ----------
    img : Image
        Image whose header may describe the lights (``npr:lights``) and camera.
    direction : sequence of 3 float, optional
        A direction given as a param (towards the light); empty/None: from the header.
    space : str
        ``"camera"`` or ``"world"``: the space ``direction`` is given in
        (world needs the image's worldToCamera).
    light : str
        Name of the header light to use (default: the first).

    Raises
    ------
    ChannelError
        Neither a param nor header metadata gives a direction, or a world
        direction without camera matrices.
    """
    if direction is not None and len(direction) > 0:
        v = np.asarray(direction, np.float64)
        if v.shape != (3,) or not np.all(np.isfinite(v)) or not np.linalg.norm(v) > 0:
            raise ParamError(f"light direction must be 3 finite numbers, not all zero; got {list(direction)}")
        if space == "world":
            cam = img.meta.camera
            if cam is None or cam.world_to_camera is None:
                raise ChannelError("a world-space light direction needs the image's worldToCamera matrix")
            v = np.asarray(cam.world_to_camera, np.float64)[:3, :3] @ v
        elif space != "camera":
            raise ParamError(f"light space must be camera or world, got '{space}'")
        return (v / np.linalg.norm(v)).astype(np.float32)
    lights = lights_of(img)
    if light:
        lights = [l for l in lights if l.get("name") == light] or lights
        if not any(l.get("name") == light for l in lights):
            raise ChannelError(f"no light '{light}' in the header; lights: {', '.join(str(l.get('name')) for l in lights_of(img)) or '(none)'}")
    for l in lights:
        d = l.get("direction_camera")
        if d is not None and len(d) == 3:
            v = np.asarray(d, np.float64)
            n = np.linalg.norm(v)
            if n > 0:
                return (v / n).astype(np.float32)
    raise ChannelError(
        "no light direction: give the node's light direction knob, or use AOVs whose header describes "
        "the lights (npr:lights, written by npr-comp render)"
    )


def foreground_ids(img: Image, ids: Sequence[int] | None = None) -> list[int] | None:
    """Ids of foreground objects: the param if given, else the header's ``npr:foregroundIds``.

    Returns None when neither says (callers then treat every object, id > 0, as foreground).
    """
    if ids:
        return [int(i) for i in ids]
    raw = img.meta.attributes.get("npr:foregroundIds")
    if raw is None or raw == "":
        return None
    try:
        vals = json.loads(raw) if isinstance(raw, (str, bytes)) else raw
        return [int(i) for i in vals]
    except (ValueError, TypeError):
        return None


def background_ids(img: Image) -> tuple[list[int] | None, str]:
    """The background objects (a ground plane): the header's ``npr:backgroundIds``, else the object id that
    fills most of the frame's bottom row (over half of it), else None; and how they were found ("" for
    the header's, else a phrase for a warning).

    Blender, Arnold and Nuke files carry no such list; a ground plane under a still life fills the
    bottom of the frame, so that guess is what an artist would pick.
    """
    raw = img.meta.attributes.get("npr:backgroundIds")
    if raw not in (None, ""):
        try:
            vals = json.loads(raw) if isinstance(raw, (str, bytes)) else raw
            return [int(v) for v in (vals if isinstance(vals, (list, tuple)) else [vals])], ""
        except (ValueError, TypeError):
            pass
    if not img.has_role("id"):
        return None, ""
    a = get_ids(img)[-1]
    row = id_labels(a)
    row = row[row != 0]
    if not row.size:
        return None, ""
    vals, counts = np.unique(row, return_counts=True)
    if counts.max() <= 0.5 * a.shape[0]:
        return None, ""
    best = int(vals[counts.argmax()])
    return [best], f"id {best} (it fills most of the frame's bottom row)"


def vn_lower_check(p: Mapping[str, Any]) -> list[str]:
    """vn_lower <= vn_threshold (the V·N silhouette band, eq 22: vn_lower <= V·N <= vn_threshold).

    The one rule of the band's two knobs, for every node that has them (Outline, SilhouetteEdges,
    InkWash), run by validate as by the render.

    Examples
    --------
    >>> vn_lower_check({"vn_lower": 0.5, "vn_threshold": 0.15})
    ['vn_lower: 0.5 must be at most vn_threshold (0.15)']
    >>> vn_lower_check({"vn_lower": 0.15, "vn_threshold": 0.15})
    []
    """
    if p["vn_lower"] <= p["vn_threshold"]:
        return []
    return [f"vn_lower: {p['vn_lower']} must be at most vn_threshold ({p['vn_threshold']})"]


#: The V·N band's knobs, one name and one range in every node (old names accepted as aliases).
VN_LOWER_DOC = ("Lower bound of V·N on the silhouette band (eq 22: vn_lower <= V·N <= vn_threshold): pixels below "
                "it, back-facing or flipped normals, are not silhouette; -1: every V·N up to the threshold.")


def surface_frame(img: Image, valid: np.ndarray | None = None) -> tuple[SurfaceFrame | None, str]:
    """What anchors a texture on the image's surfaces (:class:`~npr_comp.ops.anchor.SurfaceFrame`), or why not.

    The points are the rest position AOV (``Pref``: the texture then moves with objects that move,
    its frame's normals and stroke directions from its change per pixel), else the position AOV
    (world space), else the depth lifted through the camera; the normals are the normal AOV in
    world space (camera-space normals rotated by the camera); the focal length comes from the
    camera's projection.

    Returns
    -------
    frame : SurfaceFrame or None
        None when the image lacks a camera (worldToCamera, or one recovered from the positions),
        normals, or both position and depth.
    reason : str
        Empty, or what is missing (for a warning).
    """
    cam = img.meta.camera
    if cam is None or cam.world_to_camera is None:
        return None, "the file has no camera (worldToCamera, or a position pass to recover one from)"
    if not img.has_role("normal"):
        return None, "the image has no normal AOV"
    w2c = np.asarray(cam.world_to_camera, np.float64)
    lens = camera_focal(img)
    if lens is None:
        return None, "the camera's projection is unknown (no yfov or worldToNDC)"
    focal, ortho = lens
    if img.has_role("rest") and (ortho or img.has_role("depth")):
        rest = img.role_stack("rest", 3)
        jac, n_rest = rest_jacobian(rest)
        return SurfaceFrame(rest, n_rest.astype(np.float32), w2c, float(focal),
                            orthographic=ortho, valid=valid, jacobian=jac,
                            depth=get_depth(img) if img.has_role("depth") else None), ""
    if img.has_role("position"):
        pos = img.role_stack("position", 3)
    elif img.has_role("depth"):
        pc = camera_positions(get_depth(img), cam)  # camera space; background NaN
        pos = camera_to_world_points(pc, img).astype(np.float32)
    else:
        return None, "the image has neither a position nor a depth AOV"
    n = img.role_stack("normal", 3)
    if img.meta.normal_space != "world":
        n = (np.asarray(n, np.float64) @ w2c[:3, :3]).astype(np.float32)  # normals: n_c = R^-T n_w
    return SurfaceFrame(pos, n, w2c, float(focal), orthographic=ortho, valid=valid), ""


def anchor_params(knob: str, what: str, needs: str, detail: str = "", depth: bool = True,
                  points: str = "their rest position, world position or depth through the camera") -> list:
    """The knobs that fix a node's texture on the surfaces: ``knob`` (screen / surface) and ``anchor_depth``.

    ``what`` names what is fixed ("the hatching"), ``needs`` what ``surface`` needs, ``detail`` adds
    a sentence, ``points`` says where the surface points come from; the depth knob is left out with
    ``depth=False`` (a node whose other anchor knob has it).
    """
    from ..ops.anchor import ANCHORS
    from ..registry import Param

    out = [Param.choice(knob, "screen", list(ANCHORS),
                        doc=f"Where {what} is fixed: screen (it stays put while the scene moves) or surface (on the "
                        f"surfaces, by {points}, its size on "
                        f"screen kept by levels of detail in depth). surface needs {needs}; without it {what} stays on "
                        "the screen (warned once)." + (f" {detail}" if detail else ""))]
    if depth:
        out.append(Param.float("anchor_depth", 10.0, min=1e-6, max=1e9, unit="world units",
                               doc=f"{knob}=surface: the depth at which {what} has exactly its size in pixels (the "
                               "levels of detail repeat every factor sqrt 2 in depth, so only its place within one "
                               "matters)."))
    return out


def camera_focal(img: Image) -> tuple[float, bool] | None:
    """``(focal, orthographic)`` of the image's camera: the focal length in pixels (perspective) or
    the pixels per world unit (orthographic); None when the projection is unknown."""
    cam = img.meta.camera
    if cam is None:
        return None
    h = img.shape[0]
    mode, arg = projection_mode(cam, cam.yfov)
    if mode == "fov":
        return (h / 2.0) / math.tan(float(arg) / 2.0), False
    if arg is not None and mode == "ndc" and abs(arg[3, 2]) > 1e-12:
        return float(abs(arg[1, 1] / arg[3, 2]) * h), False
    if arg is not None and mode == "ortho" and abs(arg[1, 1]) > 0:
        return float(abs(arg[1, 1]) * h), True
    return None


def camera_to_world_points(points: np.ndarray, img: Image) -> np.ndarray:
    """Camera-space points ``(..., 3)`` to world space with the image's worldToCamera (float64)."""
    w2c = np.asarray(img.meta.camera.world_to_camera, np.float64)
    return (np.asarray(points, np.float64) - w2c[:3, 3]) @ np.linalg.inv(w2c[:3, :3]).T
