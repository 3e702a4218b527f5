"""Read a render's AOVs into an :class:`~npr_comp.image.Image`, and describe files.

:func:`read_aovs` is what the Read node calls: it resolves a frame pattern,
probes the EXR headers, detects AOV roles (:func:`~npr_comp.io.roles.detect_roles`),
reads only the channels needed (:func:`~npr_comp.io.exr.read_exr`), builds
the camera from the header (:func:`~npr_comp.camera.camera_from_attributes`)
and records the conventions it resolved in :class:`~npr_comp.image.ImageMeta`.
"""

from __future__ import annotations

import json
import math
import os
import re
import weakref
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..camera import camera_from_attributes, view_vectors, world_to_camera_normals
from ..errors import ChannelError, InputError, ParamError, SequenceError
from ..image import ROLES, Camera, ChannelOrigin, Image, ImageMeta, PartLayout, missing_role_hint
from ..ops.depth import background_mask, canonical_depth, parse_depth_background
from .exr import ExrInfo, PartInfo, data_extent, probe_exr, read_exr
from .images import FORMATS as IMAGE_FORMATS
from .images import read_image
from ..ops.alpha import COVERED
from ..ops.alpha import is_real_alpha as real_alpha
from .derived import (DERIVABLE, ID_CHANNEL, NORMAL_CHANNELS, SHADOW_CHANNEL, derive_ids, derive_normals, derive_shadow,
                      pick, solve_camera)
from .roles import detect_roles
from .sequence import frame_path, parse_pattern

__all__ = ["NORMAL_SPACES", "read_aovs", "read_selection", "ReadSelection", "check_required_roles", "resolve_path", "describe"]

#: Accepted ``normal_space`` values.
NORMAL_SPACES = ("auto", "camera", "world", "unknown")

_EXR_MAGIC = b"\x76\x2f\x31\x01"
_BLENDER_NORMAL = re.compile(r".+\.Normal\.[XYZ]")
# Header attributes that describe the file rather than this one view's image.
_DROP_ATTRS = {"multiView"}
# Pixels sampled per axis at most by the normal-space facing test.
_FACING_SAMPLES = 256


def resolve_path(path: str | os.PathLike[str], frame: int | None = None) -> str:
    """The file to read: ``path`` itself, or a frame of a pattern.

    An existing file is taken as is. Otherwise a frame token in the file name
    (``####``, ``%04d``, ``@@@@``, ``$F4``, see :mod:`npr_comp.io.sequence`)
    is replaced by ``frame``.

    Raises
    ------
    SequenceError
        If the path is a pattern and ``frame`` is None, or the pattern is bad.

    Examples
    --------
    >>> resolve_path("/renders/shot.####.exr", 12)
    '/renders/shot.0012.exr'
    """
    text = os.fspath(path)
    if os.path.exists(text):
        return text
    pattern = parse_pattern(text)
    if not pattern.is_sequence:
        return text
    if frame is None:
        raise SequenceError(f"{text}: is a frame pattern; give the frame to read (e.g. frame=1)")
    return frame_path(text, frame)


def _is_exr(path: str) -> bool:
    ext = os.path.splitext(path)[1].lower()
    if ext == ".exr":
        return True
    if ext in IMAGE_FORMATS:
        return False
    try:
        with open(path, "rb") as f:
            return f.read(4) == _EXR_MAGIC
    except OSError:
        return False


def _names(items: Iterable[str] | str | None) -> list[str]:
    if items is None:
        return []
    if isinstance(items, str):
        items = items.split(",")
    return [s.strip() for s in items if s and s.strip()]


def _check_roles(roles: Sequence[str], what: str) -> None:
    unknown = [r for r in roles if r not in ROLES]
    if unknown:
        raise ParamError(f"unknown AOV role {', '.join(repr(u) for u in unknown)} in {what}: expected one of {', '.join(ROLES)}")


def _present(names: Sequence[str]) -> str:
    if not names:
        return "(none)"
    if len(names) > 40:
        return ", ".join(names[:40]) + f", ... ({len(names)} in all)"
    return ", ".join(names)


def _missing_roles(source: str, missing: Sequence[str], names: Sequence[str], view: str | None) -> ChannelError:
    where = f" (view '{view}')" if view else ""
    what = "AOV" if len(missing) == 1 else "AOVs"
    hints = "; ".join(missing_role_hint(m) for m in missing)
    return ChannelError(
        f"{source}: no {', '.join(repr(m) for m in missing)} {what}{where}: {hints}, or name the channels with "
        f"--aov ROLE=CHANNEL (the Read node's 'aovs' knob); channels present: {_present(names)}"
    )


def read_aovs(
    path: str | os.PathLike[str],
    frame: int | None = None,
    *,
    roles: Iterable[str] | None = None,
    channels: Iterable[str] | None = None,
    require: Iterable[str] = (),
    view: str | None = None,
    aovs: Mapping[str, str | Sequence[str]] | None = None,
    depth_background: str = "auto",
    normal_space: str = "auto",
    fill: float = 0.0,
    info: ExrInfo | None = None,
    derive: Iterable[str] = (),
    depth_coverage: bool = False,
    attributes: Mapping[str, Any] | None = None,
    overscan: bool = False,
) -> Image:
    """Read a render's AOVs (one frame, one view) as an :class:`~npr_comp.image.Image`.

    Parameters
    ----------
    path : str or path-like
        An EXR (any extension, recognised by its magic number) or a PNG /
        TIFF / JPEG file, or a frame pattern (``shot.####.exr``, ``%04d``,
        ``@@@@``, ``$F4``) completed with ``frame``.
    frame : int, optional
        The frame (substituted into a pattern; recorded in the metadata).
    roles : iterable of str, optional
        Read only the channels of these roles (those present).
    channels : iterable of str, optional
        Read these channels too (names in the view's namespace).
        With ``roles`` and ``channels`` both None every channel of the view
        is read.
    require : iterable of str
        Roles that must be present (their channels are read).
    view : str, optional
        Stereo view; None for the hero view.
    aovs : mapping, optional
        Role overrides for :func:`~npr_comp.io.roles.detect_roles`.
    depth_background : str
        ``"auto"``, ``"zero"``, ``"inf"``, ``"far"`` or a number string;
        recorded for :func:`~npr_comp.ops.depth.canonical_depth` (depth is
        read as stored).
    normal_space : str
        ``"camera"``, ``"world"``, ``"unknown"`` or ``"auto"``, resolved as:

        1. the header attribute ``npr:normalSpace`` (``camera``/``world``) if present;
        2. ``"world"`` for Blender normals (``<layer>.Normal.X/Y/Z``, Blender's
           Normal pass is world space);
        3. if the normals were read and the camera has ``worldToCamera``:
           the interpretation (as stored, or rotated from world to camera
           space) under which more valid normals face the camera
           (``n . V > 0``, with V towards the eye; a sample of at most
           256x256 pixels);
        4. otherwise ``"camera"``.
    fill : float
        Value of pixels outside a part's data window.
    info : ExrInfo, optional
        Headers already probed for this file.
    derive : iterable of str
        What to derive when the file lacks it (:mod:`npr_comp.io.derived`):
        ``"camera"`` (from the position pass, when the header has no
        camera), ``"normal"`` (from depth) and ``"id"`` (regions of depth
        and alpha). The channels a derivation uses are read too; what was
        derived is recorded in ``meta.derived``.
    depth_coverage : bool
        Where the beauty has a real alpha (some pixel below 0.999), depth
        where alpha is below :data:`COVERED` (0.5) becomes background: the
        visible edge of a surface is its half-coverage contour, and a
        motion-blurred or padded depth pass reaches further (OpenEXR's
        Beachball, by about 20 px of faint blur fringe), so looks would
        shade and outline a halo. The beauty's alpha is read for it whenever
        depth is; recorded in ``meta.derived["depth"]``. Off by default: the
        Read node turns it on for graphs whose nodes interpret depth (not for
        a passthrough that writes every channel as it was).
    attributes : mapping, optional
        Header attributes that override the file's (the Read node's camera
        knobs), applied before the camera is built, so derivations use them.
    overscan : bool
        Let the planes cover the data windows of the parts read where they
        reach outside the display window (``meta.display_window`` then
        records the display window, ``meta.display_origin`` the planes'
        corner). Off: the planes are the display window, and data outside it
        is cropped.

    Returns
    -------
    Image
        Display-window-sized float32 planes; ``meta`` holds the roles (only
        those whose channels were all read), frame, camera, attributes (of
        the view's first part; ``multiView`` dropped), display origin, pixel
        aspect, the validated ``depth_background``, the resolved
        ``normal_space``, the source path and the view.

    Raises
    ------
    ParamError
        Unknown role, ``depth_background`` or ``normal_space``.
    ChannelError
        A required role or requested channel is absent (lists the channels).
    InputError
        Missing or unreadable file, unknown view.
    SequenceError
        A pattern without ``frame``.

    Examples
    --------
    >>> import numpy as np, os, tempfile
    >>> from npr_comp.io.exr import write_exr
    >>> d = tempfile.mkdtemp()
    >>> z = np.full((2, 3), 4.0)
    >>> write_exr(os.path.join(d, "shot.0007.exr"), {"R": z, "G": z, "B": z, "Z": z})
    >>> img = read_aovs(os.path.join(d, "shot.####.exr"), 7, roles=["depth"])
    >>> img.names, dict(img.meta.roles), img.meta.frame
    (('Z',), {'depth': ('Z',)}, 7)
    """
    if normal_space not in NORMAL_SPACES:
        raise ParamError(f"unknown normal_space {normal_space!r}: expected one of {', '.join(NORMAL_SPACES)}")
    parse_depth_background(depth_background)  # validate
    depth_bg = depth_background.strip().lower() if isinstance(depth_background, str) else str(float(depth_background))
    role_list = list(dict.fromkeys(_names(roles))) if roles is not None else None
    require_list = list(dict.fromkeys(_names(require)))
    _check_roles(role_list or [], "roles")
    _check_roles(require_list, "require")
    chan_list = _names(channels) if channels is not None else None

    source = resolve_path(path, frame)
    if not os.path.exists(source):
        raise InputError(f"{source}: no such file")
    if not _is_exr(source):
        if os.path.splitext(source)[1].lower() not in IMAGE_FORMATS:
            raise InputError(
                f"{source}: unsupported file type: expected an OpenEXR file or one of {', '.join(IMAGE_FORMATS)}"
            )
        return _read_flat(source, frame, role_list, chan_list, require_list, view, aovs, depth_bg, normal_space)

    if info is None:
        info = probe_exr(source)
    sel = read_selection(info, roles=role_list, channels=chan_list, require=require_list, view=view, aovs=aovs,
                         derive=derive, depth_coverage=depth_coverage, attributes=attributes, source=source)
    mapping, all_roles, selected, read_parts = sel.mapping, sel.roles, sel.channels, sel.parts
    attrs, camera, plan, asked = sel.attributes, sel.camera, sel.derive, sel.asked
    pixel_aspect = _pixel_aspect(attrs.get("pixelAspectRatio"))
    zname = all_roles.get("depth", (None,))[0]
    alpha_name = (all_roles.get("beauty", ())[3:4] or (None,))[0]
    window = data_extent(info, read_parts) if overscan else info.display_window
    planes = read_exr(source, channels=selected, view=view, fill=fill, info=info, window=window)
    origins = _origins(info, mapping, planes)
    got_roles = {r: c for r, c in all_roles.items() if all(ch in planes for ch in c)}
    derived: dict[str, str] = {}
    if depth_coverage and zname in planes and alpha_name in planes:
        masked = _mask_depth_by_alpha(planes, zname, planes[alpha_name], depth_bg, camera)
        if masked:
            derived["depth"] = (f"masked by the beauty's alpha: {masked} pixels of depth where alpha < {COVERED} "
                                f"(outside the visible edge) are background")
    if plan.camera:
        solved = solve_camera(pick(planes, all_roles["position"]), pixel_aspect=pixel_aspect,
                              refine=_is_half(info, mapping, all_roles["position"][0]))
        if solved is not None:
            camera, derived["camera"] = solved.camera, solved.note
    space = _resolve_normal_space(normal_space, attrs, got_roles.get("normal", ()), planes, camera, pixel_aspect)
    if plan.normal or plan.id:
        far = camera.far if camera is not None else None
        z = canonical_depth(planes[zname], background=depth_bg, far=far) if zname in planes else None
        if plan.normal and z is not None:
            new, derived["normal"] = derive_normals(z, camera, pixel_aspect,
                                                    "recovered" if "camera" in derived else "file's",
                                                    quantized=_is_half(info, mapping, zname))
            planes.update(new)
            got_roles["normal"], space = NORMAL_CHANNELS, "camera"
        if plan.id:
            alpha = pick(planes, all_roles.get("beauty", ())[3:4])
            alpha = alpha if real_alpha(alpha) else None
            if z is not None or alpha is not None:
                new, derived["id"] = derive_ids(z, alpha)
                planes.update(new)
                got_roles["id"] = (ID_CHANNEL,)
    if plan.shadow:
        zc = canonical_depth(planes[zname], background=depth_bg, far=camera.far if camera else None) if zname in planes else None
        made = derive_shadow(pick(planes, all_roles["beauty"][:3]), pick(planes, all_roles["albedo"]),
                             pick(planes, all_roles["normal"]), space, None if zc is None else np.isfinite(zc), camera)
        if made is not None:
            new, light, derived["shadow"] = made
            planes.update(new)
            got_roles["shadow"] = (SHADOW_CHANNEL,)
            if not attrs.get("npr:lights"):
                attrs = {**attrs, "npr:lights": json.dumps([light])}
    for helper in set(planes) - asked - set(NORMAL_CHANNELS) - {ID_CHANNEL, SHADOW_CHANNEL}:
        del planes[helper]  # read only to derive something (P for the camera, alpha for the coverage)
    got_roles = {r: c for r, c in got_roles.items() if all(ch in planes for ch in c)}
    meta = ImageMeta(
        roles=got_roles,
        frame=frame,
        camera=camera,
        attributes=attrs,
        display_origin=(window[0], window[1]),
        pixel_aspect=pixel_aspect,
        depth_background=depth_bg,
        normal_space=space,
        source=source,
        view=view or info.hero,
        derived=derived,
        display_window=None if window == info.display_window else info.display_window,
        parts=tuple(_layout(info.parts[i]) for i in sorted({o.part for o in origins.values()} | set(info.view_parts(view)))),
        origins={k: o for k, o in origins.items() if k in planes},
        views=info.views,
    )
    return Image(planes, meta)


@dataclass(frozen=True)
class ReadSelection:
    """What :func:`read_aovs` reads of an EXR for a request, decided from the headers alone.

    Attributes
    ----------
    channels : list of str
        The channels read (the view's names), the request's and those a derivation or the depth
        coverage needs.
    parts : list of int
        The parts that hold them.
    roles : dict
        Every role detected in the view (role -> channels).
    mapping : dict
        The view's channel name -> (part, channel name in the file).
    asked : frozenset of str
        The channels the request itself named (the others are read only to derive something).
    attributes : dict
        The view's first part's header attributes, with the overrides.
    camera : Camera or None
        The header's camera (before any recovery from the positions).
    derive : object
        What will be derived (camera, normal, id, shadow).
    """

    channels: list[str]
    parts: list[int]
    roles: dict[str, tuple[str, ...]]
    mapping: dict[str, tuple[int, str]]
    asked: frozenset[str]
    attributes: dict[str, Any]
    camera: Camera | None
    derive: Any


def read_selection(info: ExrInfo, *, roles: Sequence[str] | None = None, channels: Sequence[str] | None = None,
                   require: Sequence[str] = (), view: str | None = None,
                   aovs: Mapping[str, str | Sequence[str]] | None = None, derive: Iterable[str] = (),
                   depth_coverage: bool = False, attributes: Mapping[str, Any] | None = None,
                   source: str = "") -> ReadSelection:
    """The channels and parts :func:`read_aovs` reads for a request (its arguments of the same names).

    Raises
    ------
    ChannelError
        A required role is absent (lists the channels).
    """
    mapping = info.view_channels(view)
    names = list(mapping)
    all_roles = detect_roles(names, aovs)
    missing = [r for r in require if r not in all_roles]
    if missing:
        raise _missing_roles(source, missing, names, view or info.hero)
    if roles is None and channels is None:
        selected = names
    else:
        selected = []
        for r in list(roles or []) + list(require):
            selected += all_roles.get(r, ())
        selected += list(channels or [])
        selected = list(dict.fromkeys(selected))
    view_parts = [p.index for p in info.parts if info.views and p.view == (view or info.hero)]
    attr_part = view_parts[0] if view_parts else 0
    attrs = {k: v for k, v in info.parts[attr_part].attributes.items() if k not in _DROP_ATTRS}
    attrs.update(attributes or {})
    camera = camera_from_attributes(attrs)
    plan = _DerivePlan.make(set(_names(derive)), all_roles, camera)
    asked = frozenset(selected)
    selected = list(dict.fromkeys(selected + plan.reads))
    zname = all_roles.get("depth", (None,))[0]
    alpha_name = (all_roles.get("beauty", ())[3:4] or (None,))[0]
    if depth_coverage and zname in selected and alpha_name is not None and alpha_name not in selected:
        selected.append(alpha_name)  # to tell the visible surfaces from the depth pass's padding
    parts = sorted({mapping[n][0] for n in selected if n in mapping})
    return ReadSelection(selected, parts, all_roles, mapping, asked, attrs, camera, plan)


def _origins(info: ExrInfo, mapping: Mapping[str, tuple[int, str]], planes: Mapping[str, np.ndarray]) -> dict[str, ChannelOrigin]:
    """Where each plane read from the file was stored (the array itself weakly, to tell it from a recomputed one)."""
    out = {}
    for name, plane in planes.items():
        if name not in mapping:
            continue
        p, chan = mapping[name]
        part = info.parts[p]
        ptype = next((c.pixel_type for c in part.channels if c.name == chan), "float")
        out[name] = ChannelOrigin(p, chan, ptype, part.data_window, weakref.ref(plane))
    return out


def _layout(part: PartInfo) -> PartLayout:
    return PartLayout(part.index, part.name, part.view, part.data_window, part.display_window,
                      {**part.raw_attributes}, part.compression)


def _is_half(info: ExrInfo, mapping: Mapping[str, tuple[int, str]], name: str) -> bool:
    """Whether a channel of the view is stored as half floats (about three significant digits)."""
    part, stored = mapping[name]
    return any(c.name == stored and c.pixel_type == "half" for c in info.parts[part].channels)


def _mask_depth_by_alpha(planes: dict[str, np.ndarray], zname: str, alpha: np.ndarray, policy: str,
                         camera: Camera | None) -> int:
    """Set depth to background where a real alpha is below :data:`COVERED`; returns how many surface pixels changed."""
    if not real_alpha(alpha):
        return 0
    z = planes[zname]
    far = camera.far if camera is not None else None
    if policy == "far" and far is None:
        return 0  # no background convention to write (the nodes say so when they need depth)
    hidden = (np.asarray(alpha) < COVERED) & ~background_mask(z, background=policy, far=far)
    n = int(np.count_nonzero(hidden))
    if n:
        # the file's own convention for "no surface": 0 for a zero-background file, else +inf
        uses_zero = policy == "zero" or (policy == "auto" and bool(np.any(z <= 0)))
        z = z.copy()
        z[hidden] = np.float32(0.0) if uses_zero else np.float32(np.inf)
        planes[zname] = z
    return n


def check_required_roles(path: str | os.PathLike[str], required: Iterable[str], *, view: str | None = None,
                         aovs: Mapping[str, str | Sequence[str]] | None = None, info: ExrInfo | None = None) -> None:
    """Raise what a node would when ``required`` roles are neither in the EXR nor derivable, from its header alone.

    Parameters
    ----------
    path : str or path-like
        An EXR file.
    required : iterable of str
        Roles some node requires (``Plan.source_needs[...]["required"]``).
    view : str, optional
        The view read (None: the hero).
    aovs : mapping, optional
        Role overrides (the Read's ``aovs`` knob).
    info : ExrInfo, optional
        Its headers, if already probed.

    Raises
    ------
    ChannelError
        Naming the missing roles, where to enable them in Blender/Arnold/Nuke, and the channels
        present (the message :func:`read_aovs` gives).
    """
    source = os.fspath(path)
    info = info if info is not None else probe_exr(source)
    names = list(info.view_channels(view))
    roles = detect_roles(names, aovs)
    wanted = set(required)
    derived = set(_DerivePlan.make(wanted & set(DERIVABLE), roles, None).derived)
    missing = [r for r in sorted(wanted) if r not in roles and r not in derived]
    if missing:
        raise _missing_roles(source, missing, names, view)


@dataclass(frozen=True)
class _DerivePlan:
    """What :func:`read_aovs` derives for a frame, decided from the header alone, and the channels it reads for it."""

    camera: bool = False
    normal: bool = False
    id: bool = False
    shadow: bool = False
    reads: list[str] = field(default_factory=list)

    @classmethod
    def make(cls, derive: set[str], roles: Mapping[str, tuple[str, ...]], camera: Camera | None) -> "_DerivePlan":
        unknown = derive - {"camera", *DERIVABLE}
        if unknown:
            raise ParamError(f"cannot derive {', '.join(sorted(unknown))}: derivable are camera, {', '.join(DERIVABLE)}")
        normal = "normal" in derive and "normal" not in roles and "depth" in roles
        beauty = roles.get("beauty", ())
        ids = "id" in derive and "id" not in roles and ("depth" in roles or len(beauty) >= 4)
        shadow = ("shadow" in derive and "shadow" not in roles and len(beauty) >= 3 and "albedo" in roles
                  and "normal" in roles)
        # Derived normals are better with the true field of view, so they ask for the camera too.
        want_camera = ("camera" in derive or normal) and camera is None and "position" in roles
        reads: list[str] = []
        if want_camera:
            reads += roles["position"]
        if normal or ids:
            reads += roles.get("depth", ())
        if ids:
            reads += beauty[3:4]
        if shadow:
            reads += [*beauty[:3], *roles["albedo"], *roles["normal"], *roles.get("depth", ())]
        return cls(want_camera, normal, ids, shadow, reads)

    @property
    def derived(self) -> list[str]:
        """The roles this plan derives, in :data:`~npr_comp.io.derived.DERIVABLE` order."""
        return [r for r in DERIVABLE if getattr(self, r)]


def _pixel_aspect(value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return 1.0
    return v if math.isfinite(v) and v > 0 else 1.0


def _resolve_normal_space(
    requested: str,
    attrs: Mapping[str, Any],
    normal: Sequence[str],
    planes: Mapping[str, np.ndarray],
    camera: Camera | None,
    pixel_aspect: float,
) -> str:
    if requested != "auto":
        return requested
    declared = attrs.get("npr:normalSpace")
    if isinstance(declared, str) and declared.strip().lower() in ("camera", "world"):
        return declared.strip().lower()
    if normal and all(_BLENDER_NORMAL.fullmatch(c) for c in normal):
        return "world"
    if len(normal) == 3 and camera is not None and camera.world_to_camera is not None:
        return _facing_vote(np.stack([planes[c] for c in normal], axis=-1), camera, pixel_aspect)
    return "camera"


def _facing_vote(n: np.ndarray, camera: Camera, pixel_aspect: float) -> str:
    """'world' if rotating the normals into camera space makes more of them face the eye."""
    h, w = n.shape[:2]
    step = max(1, -(-max(h, w) // _FACING_SAMPLES))
    v = view_vectors((h, w), camera, pixel_aspect=pixel_aspect)[::step, ::step]
    ns = n[::step, ::step].astype(np.float64)
    length = np.linalg.norm(ns, axis=-1)
    valid = np.isfinite(length) & (length > 1e-3)
    if not valid.any():
        return "camera"
    as_camera = np.count_nonzero((np.sum(ns * v, axis=-1) > 0) & valid)
    rotated = world_to_camera_normals(ns, camera)
    as_world = np.count_nonzero((np.sum(rotated * v, axis=-1) > 0) & valid)
    return "world" if as_world > as_camera else "camera"


def _read_flat(
    source: str,
    frame: int | None,
    roles: list[str] | None,
    channels: list[str] | None,
    require: list[str],
    view: str | None,
    aovs: Mapping[str, Any] | None,
    depth_bg: str,
    normal_space: str,
) -> Image:
    """PNG / TIFF / JPEG: channels R,G,B[,A], role beauty."""
    if view is not None:
        raise InputError(f"{source}: no view '{view}': the file is not multi-view (leave the view unset: no --view, Read view '')")
    a = read_image(source)
    c = a.shape[2]
    if c == 1:
        planes = {"R": a[..., 0], "G": a[..., 0], "B": a[..., 0]}
    elif c == 2:
        planes = {"R": a[..., 0], "G": a[..., 0], "B": a[..., 0], "A": a[..., 1]}
    else:
        planes = {n: a[..., i] for i, n in enumerate("RGBA"[: min(c, 4)])}
    names = list(planes)
    all_roles = detect_roles(names, aovs)
    missing = [r for r in require if r not in all_roles]
    if missing:
        raise _missing_roles(source, missing, names, None)
    if roles is not None or channels is not None:
        wanted: list[str] = []
        for r in (roles or []) + require:
            wanted += all_roles.get(r, ())
        absent = [ch for ch in channels or [] if ch not in planes]
        if absent:
            raise ChannelError(f"{source}: no channel {', '.join(repr(x) for x in absent)}; channels present: {_present(names)}")
        wanted += channels or []
        planes = {n: planes[n] for n in dict.fromkeys(wanted)}
    meta = ImageMeta(
        roles={r: ch for r, ch in all_roles.items() if all(x in planes for x in ch)},
        frame=frame,
        camera=None,
        attributes={},
        depth_background=depth_bg,
        normal_space="camera" if normal_space == "auto" else normal_space,
        source=source,
        view=None,
    )
    return Image(planes, meta)


# ---------------------------------------------------------------------------
# describe
# ---------------------------------------------------------------------------
_NOTABLE = (
    "owner", "comments", "capDate", "software", "framesPerSecond", "timeCode",
    "pixelAspectRatio", "screenWindowCenter", "screenWindowWidth", "lineOrder",
    "chromaticities", "npr:normalSpace", "npr:near", "npr:far", "npr:yfov", "npr:projection",
)


def _fmt_value(v: Any) -> str:
    if isinstance(v, np.ndarray):
        if v.shape == (4, 4):
            return "[" + "; ".join(" ".join(f"{x:.4g}" for x in row) for row in v) + "]"
        return "(" + ", ".join(f"{x:.6g}" if isinstance(x, float) else str(x) for x in v.ravel().tolist()) + ")"
    if isinstance(v, float):
        return f"{v:.6g}"
    s = str(v)
    return s if len(s) <= 120 else s[:117] + "..."


def _fmt_window(win: tuple[int, int, int, int]) -> str:
    x0, y0, x1, y1 = win
    return f"({x0},{y0})-({x1},{y1}) {x1 - x0 + 1}x{y1 - y0 + 1}"


def describe(path: str | os.PathLike[str]) -> str:
    """A human-readable summary of an image file (``npr-comp info FILE``).

    Lists the file, every part (index, name, view, storage, compression,
    data and display windows, channels with pixel types), the views with
    the hero marked, the detected AOV roles per view, the camera if any and
    notable header attributes. Non-EXR files get their size, channels and
    format.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    str
        Several lines, no trailing newline.

    Raises
    ------
    InputError
        If the file is missing or unreadable.

    Examples
    --------
    >>> import numpy as np, os, tempfile
    >>> from npr_comp.io.exr import write_exr
    >>> p = os.path.join(tempfile.mkdtemp(), "a.exr")
    >>> write_exr(p, {"Z": np.ones((2, 3))})
    >>> print(describe(p))  # doctest: +ELLIPSIS
    file: .../a.exr
    parts: 1
      part 0: scanline, zip, data (0,0)-(2,1) 3x2, display (0,0)-(2,1) 3x2
        channels (1): Z half
    roles: depth=Z
    ...
    """
    source = os.fspath(path)
    if not os.path.exists(source):
        raise InputError(f"{source}: no such file")
    if not _is_exr(source):
        a = read_image(source)
        h, w, c = a.shape
        return "\n".join([f"file: {source}", f"size: {w}x{h}, {c} channels", "roles: beauty=" + ",".join("RGBA"[: min(c, 4)])])
    info = probe_exr(source)
    lines = [f"file: {source}", f"parts: {len(info.parts)}"]
    for p in info.parts:
        bits = [f"part {p.index}:"]
        if p.name:
            bits.append(f"'{p.name}'")
        if p.view:
            bits.append(f"view {p.view}")
        head = " ".join(bits)
        lines.append(
            f"  {head} {p.storage}, {p.compression}, data {_fmt_window(p.data_window)}, display {_fmt_window(p.display_window)}"
        )
        chans = []
        for c in p.channels:
            s = f"{c.name} {c.pixel_type}"
            if c.x_sampling > 1 or c.y_sampling > 1:
                s += f" ({c.x_sampling}x{c.y_sampling} subsampled)"
            chans.append(s)
        lines.append(f"    channels ({len(chans)}): " + ", ".join(chans))
    views: list[str | None] = list(info.views) or [None]
    if info.views:
        lines.append("views: " + ", ".join(f"{v} (hero)" if i == 0 else v for i, v in enumerate(info.views)))
    for v in views:
        roles = detect_roles(list(info.view_channels(v)))
        text = "; ".join(f"{r}={','.join(c)}" for r, c in roles.items()) or "(none detected)"
        lines.append(f"roles{f' [{v}]' if v else ''}: {text}")
    attrs = info.parts[0].attributes
    camera = camera_from_attributes(attrs)
    hero_roles = detect_roles(list(info.view_channels(None)))
    recovered = None
    if camera is None and "position" in hero_roles:
        planes = read_exr(source, channels=list(hero_roles["position"]), info=info)
        recovered = solve_camera(pick(planes, hero_roles["position"]),
                                 pixel_aspect=_pixel_aspect(attrs.get("pixelAspectRatio")))
    if camera is None and recovered is None:
        lines.append("camera: none in the header" + (" (the position pass does not fit a pinhole camera)"
                                                     if "position" in hero_roles else " and no position pass to recover it from"))
    elif camera is None:
        c = recovered.camera
        eye = np.linalg.inv(c.world_to_camera)[:3, 3]
        lines.append(f"camera: none in the header; recovered {recovered.note}")
        lines.append("  eye (world): " + _fmt_value(eye))
    else:
        bits = [camera.projection]
        if camera.yfov is not None:
            bits.append(f"yfov {math.degrees(camera.yfov):.3f} deg")
        if camera.near is not None or camera.far is not None:
            bits.append(f"near {camera.near:g} far {camera.far:g}" if camera.near is not None and camera.far is not None else f"near {camera.near} far {camera.far}")
        bits.append("worldToCamera" if camera.world_to_camera is not None else "no worldToCamera")
        bits.append("worldToNDC" if camera.world_to_ndc is not None else "no worldToNDC")
        lines.append("camera: " + ", ".join(bits))
        if camera.world_to_camera is not None:
            eye = np.linalg.inv(camera.world_to_camera)[:3, 3]
            lines.append("  eye (world): " + _fmt_value(eye))
    derivable = [f"{r} from {DERIVABLE[r]}" for r in _DerivePlan.make(set(DERIVABLE), hero_roles, camera).derived]
    if derivable:
        lines.append("derived when a node requires it: " + "; ".join(derivable))
    notable = [(k, attrs[k]) for k in _NOTABLE if k in attrs]
    if notable:
        lines.append("attributes:")
        lines += [f"  {k}: {_fmt_value(v)}" for k, v in notable]
    others = sorted(k for k in attrs if k not in _NOTABLE and k not in ("worldToCamera", "worldToNDC", "multiView"))
    if others:
        lines.append("other attributes: " + ", ".join(others))
    return "\n".join(lines)
