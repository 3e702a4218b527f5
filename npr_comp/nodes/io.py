"""Source and sink nodes: ``Read`` (EXR sequences and images) and ``Write``."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..camera import camera_attributes
from ..errors import ChannelError, InputError, ParamError
from ..image import ROLES, Image
from ..io import sequence
from ..io.aovs import read_aovs
from ..io.derived import DERIVABLE
from ..io.exr import probe_exr, write_exr
from ..io.images import FORMATS, write_image
from ..ops.depth import parse_depth_background
from ..registry import ALL, Context, Input, Param, node

DEPTH_BACKGROUND_DOC = (
    "How background depth is recognised: auto (non-finite, <= 0 or >= 1e9: OpenEXR's 0, Blender's 1e10, inf), "
    "zero, inf, far (>= the camera far plane), or a number (values at or beyond it)."
)
COMPRESSIONS = ("none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab")
EXR_EXTS = (".exr", ".sxr", ".mxr")


def _check_depth_background(v: Any, label: str) -> Any:
    try:
        parse_depth_background(v)
    except (ParamError, ValueError) as e:
        raise ParamError(f"{label}: {e}") from None
    return v


def _check_aovs(v: Any, label: str) -> Any:
    if not isinstance(v, Mapping):
        raise ParamError(f"{label}: expected an object {{role: channel | [channels]}}, got {v!r}")
    for role, chans in v.items():
        if role not in ROLES:
            raise ParamError(f"{label}: unknown role '{role}'; roles: {', '.join(ROLES)}")
        if not (isinstance(chans, str) or (isinstance(chans, list) and all(isinstance(c, str) for c in chans))):
            raise ParamError(f"{label}.{role}: expected a channel name, a comma list or a list of names, got {chans!r}")
    return v


def _check_matrix(v: Any, label: str) -> Any:
    if v and len(v) != 16:
        raise ParamError(f"{label}: expected 16 numbers (a 4x4 matrix, OpenEXR row-vector order) or [], got {len(v)}")
    return v


_WRITE_EXTS = tuple(sorted(set(FORMATS) | {".sxr", ".mxr"}))


def _check_file_name(v: Any, label: str) -> Any:
    """Refuse NUL and other control characters in a file knob.

    A NUL ends a C string, so the image libraries would write to (or read)
    the part before it; a newline or escape in a file name breaks logs,
    shell loops and farm managers. Both are graph validation problems.
    """
    bad = next((ch for ch in v if ord(ch) < 0x20 or 0x7F <= ord(ch) < 0xA0), None)
    if bad is not None:
        what = "a NUL byte" if bad == "\0" else f"the control character {bad!r}"
        raise ParamError(f"{label}: {v!r} contains {what}; file names cannot hold control characters")
    return v


def _check_output_file(v: Any, label: str) -> Any:
    _check_file_name(v, label)
    ext = os.path.splitext(v)[1].lower()
    if v and ext not in _WRITE_EXTS:
        raise ParamError(f"{label}: {v!r} has an unsupported extension; expected one of {', '.join(_WRITE_EXTS)}")
    return v


def _check_bits(v: Any, label: str) -> Any:
    if v not in (0, 8, 16, 32):
        raise ParamError(f"{label}: {v} is not one of 0 (the format's default), 8, 16, 32")
    return v


def _frame_file(params: Mapping[str, Any], ctx: Context) -> str:
    pattern = str(ctx.resolve_path(params["file"]))
    pat = sequence.parse_pattern(pattern)
    if pat.is_sequence:
        if ctx.frame is None:
            raise InputError(f"{pattern}: a frame sequence needs a frame (give --frames)")
        return pat.path(ctx.frame)
    return pattern


def frame_path(file: str, frame: int | None, base_dir: str | os.PathLike[str]) -> str | None:
    """The file a Read or Write ``file`` knob names for ``frame`` (None for a sequence without a frame).

    Parameters
    ----------
    file : str
        The knob's value (a path or frame pattern, relative to ``base_dir``).
    frame : int or None
        The frame.
    base_dir : path-like
        The graph's folder.

    Returns
    -------
    str or None
        The resolved path.
    """
    ctx = Context(frame=frame, base_dir=Path(base_dir))
    pat = sequence.parse_pattern(str(ctx.resolve_path(file)))
    if pat.is_sequence:
        return None if frame is None else pat.path(frame)
    return str(ctx.resolve_path(file))


def file_key(path: str | os.PathLike[str]) -> tuple[Any, ...]:
    """What identifies a file: ``(device, inode)`` when it exists (so symlinks and hard links
    compare equal), else its real path.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp(); a = os.path.join(d, "a.exr"); open(a, "w").close()
    >>> os.symlink(a, os.path.join(d, "b.exr"))
    >>> file_key(a) == file_key(os.path.join(d, "b.exr")) == file_key(os.path.join(d, ".", "a.exr"))
    True
    >>> import shutil; shutil.rmtree(d)
    """
    path = os.fspath(path)
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return ("path", os.path.normcase(os.path.realpath(path)))
    return ("inode", st.st_dev, st.st_ino)


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether ``a`` and ``b`` are one file (see :func:`file_key`)."""
    return file_key(a) == file_key(b)


def overwrite_message(path: str, source: str, write_node: str, read_node: str | None = None) -> str:
    """The one-line refusal to write over a source file."""
    read = f"Read '{read_node}'" if read_node else "a Read"
    src = "" if os.path.abspath(path) == os.path.abspath(source) else f" ({source})"
    return (f"{path}: Write '{write_node}' would overwrite the input that {read} reads{src}; "
            f"write elsewhere, or set {write_node}.overwrite_input=true to replace it")


def _is_sequence(params: Mapping[str, Any]) -> bool:
    return bool(params.get("file")) and sequence.parse_pattern(params["file"]).is_sequence


def _read_fingerprint(params: Mapping[str, Any], ctx: Context) -> Any:
    path = _frame_file(params, ctx)
    try:
        st = os.stat(path)
    except OSError:
        return [path, "missing"]
    return [path, st.st_size, st.st_mtime_ns]


@node(
    "Read",
    params=[
        Param.path("file", "", doc="EXR file or frame pattern (shot.####.exr, %04d, @@@@, $F4); PNG/TIFF/JPEG too.").with_check(_check_file_name),
        Param.str("view", "", doc="View (stereo eye) to read; empty: the hero (first) view."),
        Param.json("aovs", {}, doc="Role overrides: {role: channel | [channels] | layer prefix}, e.g. {\"depth\": \"depth.Z\"}.").with_check(_check_aovs),
        Param.str("depth_background", "auto", doc=DEPTH_BACKGROUND_DOC).with_check(_check_depth_background),
        Param.choice("normal_space", "auto", ["auto", "camera", "world"],
                     doc="Space of the normal AOV; auto: header attribute, naming, then which way visible normals face."),
        Param.float("fill", 0.0, doc="Value of pixels outside the data window."),
        Param.bool("depth_coverage", True, doc="Where the beauty has a real alpha, depth where alpha < 0.5 is "
                   "background: the visible edge is the half-coverage contour, and depth passes reach beyond it "
                   "(motion-blur fringes, padding; Beachball by about 20 px)."),
        Param.floats("world_to_camera", [], doc="Camera matrix overriding the header's worldToCamera: 16 numbers, "
                     "OpenEXR's convention (row vectors, camera looking along +z); [] = from the file.").with_check(_check_matrix),
        Param.floats("world_to_ndc", [], doc="Projection overriding the header's worldToNDC: 16 numbers, OpenEXR's "
                     "convention (NDC [0, 1] across the display window, y down); [] = from the file.").with_check(_check_matrix),
        Param.float("yfov", 0.0, min=0.0, max=179.0, unit="deg",
                    doc="Vertical field of view overriding the header's; 0 = from the file."),
        Param.float("near", 0.0, min=0.0, unit="world", doc="Near clip overriding the header's; 0 = from the file."),
        Param.float("far", 0.0, min=0.0, unit="world", doc="Far clip overriding the header's (depth_background 'far'); 0 = from the file."),
    ],
    category="io",
    uses_frame=_is_sequence,
    fingerprint=_read_fingerprint,
)
def read(ctx: Context, *, file: str, view: str, aovs: Any, depth_background: str, normal_space: str,
         fill: float, depth_coverage: bool, world_to_camera: list[float], world_to_ndc: list[float], yfov: float, near: float,
         far: float) -> Image:
    """Read AOVs from an EXR (or image) file or one frame of a sequence.

    Loads only the channels that the nodes downstream consume (their roles
    and channels), skipping unneeded parts of multi-part files. Output is
    display-window sized; pixels outside the data window are ``fill``.
    """
    if not file:
        raise InputError("Read: the 'file' knob is empty")
    path = _frame_file({"file": file}, ctx)
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file")
    if aovs is not None and not isinstance(aovs, Mapping):
        raise InputError("Read: the 'aovs' knob must be an object {role: channel}")
    need = ctx.channels or {"all": True}
    roles = channels = None
    if not need.get("all"):
        roles = sorted(need.get("roles", ()))
        channels = sorted(need.get("channels", ()))
    info = probe_exr(path) if path.lower().endswith(EXR_EXTS) else None
    overrides = _camera_overrides(world_to_camera, world_to_ndc, yfov, near, far)
    img = read_aovs(
        path,
        None,
        roles=roles,
        channels=channels,
        view=view or None,
        aovs=dict(aovs or {}),
        depth_background=depth_background,
        normal_space=normal_space,
        fill=fill,
        info=info,
        derive=_to_derive(need, bool(overrides)),
        # not for a passthrough of every channel (Read -> Write all): the depth is written as stored
        depth_coverage=depth_coverage and not need.get("all"),
        attributes=overrides,
    )
    available = tuple(info.view_channels(view or None)) if info is not None else img.names
    meta = img.meta.evolve(frame=ctx.frame, available=available)
    if img.meta.derived:
        ctx.warn_once("derived", "derived what the file lacks: " + "; ".join(
            f"{k} {v.split(':')[0]}" for k, v in img.meta.derived.items()))
    if not img.names and info is not None:  # nothing needed but the size (e.g. a format input)
        x0, y0, x1, y1 = info.display_window
        return Image({}, meta, shape=(y1 - y0 + 1, x1 - x0 + 1))
    return Image(img.channels, meta)


def _to_derive(need: Mapping[str, Any], camera_given: bool) -> list[str]:
    """What the Read derives when the file lacks it: the derivable roles some node requires, and the camera
    (from the position pass) when some node uses it (:data:`~npr_comp.registry.CAMERA`) and no camera knob
    is set."""
    out = sorted(set(need.get("required", ())) & set(DERIVABLE))
    if not camera_given and need.get("camera"):
        out.append("camera")
    return out


def _camera_overrides(w2c: list[float], w2n: list[float], yfov: float, near: float, far: float) -> dict[str, Any]:
    """Header attributes given as Read knobs (they win over the file's)."""
    out: dict[str, Any] = {}
    if w2c:
        out["worldToCamera"] = np.asarray(w2c, np.float64).reshape(4, 4)
    if w2n:
        out["worldToNDC"] = np.asarray(w2n, np.float64).reshape(4, 4)
    if yfov > 0:
        out["npr:yfov"] = float(np.radians(yfov))
    if near > 0:
        out["npr:near"] = near
    if far > 0:
        out["npr:far"] = far
    return out


def _write_channels(img: Image, wanted: list[str]) -> list[str]:
    names: list[str] = []
    for w in wanted:
        if w == "all":
            names += list(img.names)
        elif w in ("rgba", "rgb"):
            beauty = list(img.role("beauty"))
            names += beauty[: 4 if w == "rgba" else 3]
        elif w in ROLES:
            names += list(img.role(w))
        else:
            img[w]  # raises ChannelError listing the channels present
            names.append(w)
    seen: set[str] = set()
    return [n for n in names if not (n in seen or seen.add(n))]


def _write_needs(params: Mapping[str, Any]) -> list[str]:
    out = []
    for w in params["channels"]:
        if w == "all":
            return [ALL]
        out.append("beauty" if w in ("rgba", "rgb") else w)
    return out


def _nonfinite(planes: dict[str, np.ndarray], policy: str, half: set[str], ctx: Context) -> dict[str, np.ndarray]:
    """Apply the Write's non-finite policy; values beyond half's range count for half channels."""
    big = np.float32(65504.0)
    fmax = np.float32(np.finfo(np.float32).max)
    bad: dict[str, int] = {}
    for k, v in planes.items():
        n = int(np.count_nonzero(~np.isfinite(v)))
        if k in half:
            with np.errstate(invalid="ignore"):
                n += int(np.count_nonzero(np.isfinite(v) & (np.abs(v) > big)))
        if n:
            bad[k] = n
    total = sum(bad.values())
    if not total or policy == "keep":
        return planes
    where = ", ".join(f"{k}: {v}" for k, v in bad.items())
    what = f"frame {ctx.frame}" if ctx.frame is not None else "the image"
    if policy == "error":
        raise InputError(f"{what}: {total} values are NaN, infinite or beyond half's range ({where}); "
                         "nonfinite=replace or keep writes them")
    ctx.warn_once(
        "nonfinite",
        f"{what}: {total} values NaN, infinite or beyond half's range ({where}) written as NaN -> 0, "
        "+-inf -> +-largest finite (nonfinite=keep writes them as they are; later frames are not reported)",
    )
    out = {}
    for k, v in planes.items():
        if k in bad:
            lim = big if k in half else fmax
            v = np.clip(np.nan_to_num(v, nan=0.0, posinf=lim, neginf=-lim), -lim, lim)
        out[k] = v
    return out


_FLOAT_ROLES = ("depth", "position", "normal", "backdepth")


def _pixel_types(image: Image, names: list[str], pixel_type: str) -> dict[str, str]:
    """Per-channel EXR pixel types: ``auto`` keeps ids exact (uint) and geometry in float."""
    if pixel_type != "auto":
        return {n: pixel_type for n in names}
    roles = image.meta.roles
    floats = {c for r in _FLOAT_ROLES for c in roles.get(r, ())}
    ids = set(roles.get("id", ()))
    return {n: "uint" if n in ids else "float" if n in floats else "half" for n in names}


def _write_bits(p: Mapping[str, Any]) -> list[str]:
    """The bit depth the file's format takes (PNG 8/16, TIFF 8/16/32, JPEG 8; EXR ignores bits)."""
    ext = os.path.splitext(p["file"])[1].lower()
    if not p["bits"] or ext not in FORMATS or ext in EXR_EXTS:
        return []
    allowed = FORMATS[ext][0]
    return [] if p["bits"] in allowed else [f"bits: {ext} takes {', '.join(map(str, allowed))} bits, got {p['bits']}"]


@node(
    "Write",
    inputs=[Input("image", needs=_write_needs, passthrough=False, doc="Image to write.")],
    params=[
        Param.path("file", "", doc="Output file or frame pattern; the format follows the extension (exr, png, tif, jpg).").with_check(_check_output_file),
        Param.channels("channels", ["rgba"],
                       doc="What to write: rgba, rgb, all, role names (depth, normal, ...) or channel names."),
        Param.choice("pixel_type", "auto", ["auto", "half", "float"],
                     doc="EXR pixel type; auto: uint for ids, float for depth/position/normals, half for the rest."),
        Param.choice("compression", "zip", COMPRESSIONS, doc="EXR compression."),
        Param.int("bits", 0, min=0, max=32, doc="Bits per channel for PNG/TIFF (8 or 16; 32 = float TIFF); 0: the format's default.").with_check(_check_bits),
        Param.choice("srgb", "auto", ["auto", "on", "off"], doc="Encode to sRGB for display formats (auto: on for PNG/TIFF/JPEG, off for EXR)."),
        Param.choice("nonfinite", "replace", ["replace", "error", "keep"],
                     doc="NaN/inf in the output: replace (NaN -> 0, inf -> largest finite, with a warning), error, or keep."),
        Param.bool("overwrite_input", False,
                   doc="Allow writing over a file that a Read of the graph reads (refused by default: a source is never touched)."),
    ],
    category="io",
    uses_frame=_is_sequence,
    sink=True,
    checks=[_write_bits],
)
def write(ctx: Context, image: Image, *, file: str, channels: list[str], pixel_type: str, compression: str,
          bits: int, srgb: str, nonfinite: str, overwrite_input: bool) -> Image:
    """Write an image atomically (temp file + rename): never a half-written frame.

    EXR keeps channel names and the camera attributes; PNG/TIFF/JPEG (via
    OpenImageIO) are sRGB-encoded, clipped to [0, 1]. A failed write (a full
    disk) is an error naming the file and the reason, and leaves a previous
    file under the name untouched. Writing over the image's source file is
    refused unless ``overwrite_input``.
    """
    if not file:
        raise InputError("Write: the 'file' knob is empty")
    path = _frame_file({"file": file}, ctx)
    if not overwrite_input and image.meta.source and same_file(path, image.meta.source):
        raise InputError(overwrite_message(path, image.meta.source, ctx.node or "Write"))
    names = _write_channels(image, channels)
    if not names:
        raise ChannelError(f"nothing to write: no channels among {channels}; channels present: {', '.join(image.names)}")
    planes = {n: image[n] for n in names}
    is_exr = path.lower().endswith(EXR_EXTS)
    types = _pixel_types(image, names, pixel_type) if is_exr else {}
    planes = _nonfinite(planes, nonfinite, {n for n, t in types.items() if t == "half"}, ctx)
    if is_exr:
        # npr_comp's own metadata (lights, foreground ids, ...) travels with the pixels
        attrs = {k: v for k, v in image.meta.attributes.items() if k.startswith("npr:")}
        if image.meta.camera is not None:
            attrs.update(camera_attributes(image.meta.camera))
        with np.errstate(over="ignore"):  # nonfinite=keep: values beyond half become inf, as asked
            write_exr(path, planes, pixel_type=types, compression=compression, attributes=attrs,
                      display_origin=image.meta.display_origin)
    else:
        write_image(path, [planes[n] for n in names], bits=bits or None, srgb=None if srgb == "auto" else srgb == "on")
    return image
