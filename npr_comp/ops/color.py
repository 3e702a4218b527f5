"""Colour operations: grade, merge (compositing operators), constants.

All images are linear float32, channel-last. Nothing is clamped unless asked.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import ParamError
from ._strips import all_finite

__all__ = ["grade", "merge", "MERGE_OPERATIONS", "constant", "luminance", "shuffle_channels"]

#: What a non-finite colour value becomes (:func:`finite_color`): half float's largest finite value, so
#: later arithmetic (premultiplying, merging, grading) stays finite too.
COLOR_MAX = 65504.0


def finite_color(a: np.ndarray) -> np.ndarray:
    """A colour plane or stack with NaN -> 0 and +-inf -> +-65504 (finite values kept).

    For beauty passes read by the nodes: a broken render's NaN or inf pixels would otherwise spread
    through every later multiply (``inf x 0`` is NaN) and reach the written image. The array itself is
    returned when it is already finite (no copy).
    """
    a = np.asarray(a, np.float32)
    if all_finite(a):
        return a
    return np.nan_to_num(a, nan=0.0, posinf=COLOR_MAX, neginf=-COLOR_MAX)

MERGE_OPERATIONS = ("over", "multiply", "screen", "plus", "min", "max", "mix")


def _vec(v: float | Sequence[float], n: int, name: str) -> np.ndarray:
    a = np.asarray(v, np.float32).ravel()
    if a.size == 1:
        return np.full(n, a[0], np.float32)
    if a.size < n:
        raise ParamError(f"{name} needs 1 or {n} values, got {a.size}")
    return a[:n]


def grade(
    image: np.ndarray,
    *,
    blackpoint: float | Sequence[float] = 0.0,
    whitepoint: float | Sequence[float] = 1.0,
    lift: float | Sequence[float] = 0.0,
    gain: float | Sequence[float] = 1.0,
    multiply: float | Sequence[float] = 1.0,
    offset: float | Sequence[float] = 0.0,
    gamma: float | Sequence[float] = 1.0,
    clamp: bool = False,
) -> np.ndarray:
    """Nuke's Grade: a linear remap, then a gamma.

    ``A = multiply (gain - lift) / (whitepoint - blackpoint)``,
    ``B = offset + lift - A blackpoint``, ``out = (A x + B) ** (1 / gamma)``
    (the power applies to positive values only, negatives stay linear, as
    in Nuke). Per-channel values are scalars or one value per channel.

    Not from the seed: a compositing utility (Nuke's Grade node) used to
    prepare and finish the seed's looks.

    Parameters
    ----------
    image : ndarray
        ``(H, W, C)`` float32 linear image (any other float dtype is
        converted), any number of channels ``C``.
    blackpoint : float or sequence of float
        Input value mapped to ``lift``: a scalar or one value per channel
        (at least ``C`` values; extra values are ignored). Linear units.
    whitepoint : float or sequence of float
        Input value mapped to ``gain``; must differ from ``blackpoint`` in
        every channel. Linear units.
    lift : float or sequence of float
        Output value of ``blackpoint`` (raises the blacks). Linear units.
    gain : float or sequence of float
        Output value of ``whitepoint`` (scales the whites). Linear units.
    multiply : float or sequence of float
        Extra factor on the slope ``A``.
    offset : float or sequence of float
        Added after the remap (linear units).
    gamma : float or sequence of float
        Exponent ``1 / gamma`` applied to positive values, > 0 (1: none;
        > 1 brightens the midtones).
    clamp : bool
        Clip the result to [0, 1].

    Returns
    -------
    ndarray
        ``(H, W, C)`` float32; unbounded unless ``clamp`` (then in [0, 1]).

    Raises
    ------
    ParamError
        ``image`` not ``(H, W, C)``, ``whitepoint == blackpoint``,
        ``gamma <= 0`` or too few per-channel values.

    Examples
    --------
    >>> x = np.full((1, 1, 3), 0.5, np.float32)
    >>> grade(x, gain=2.0).ravel().tolist()
    [1.0, 1.0, 1.0]
    >>> [round(float(v), 3) for v in grade(x, blackpoint=0.25, whitepoint=0.75, lift=(0.0, 0.1, 0.2)).ravel()]
    [0.5, 0.55, 0.6]
    >>> grade(np.full((1, 1, 1), 0.25, np.float32), gamma=2.0).item()   # 0.25 ** (1/2)
    0.5
    >>> grade(x, offset=1.0, clamp=True).ravel().tolist()
    [1.0, 1.0, 1.0]
    """
    image = np.asarray(image, np.float32)
    if image.ndim != 3:
        raise ParamError(f"image must be (H, W, C), got shape {image.shape}")
    c = image.shape[2]
    bp, wp = _vec(blackpoint, c, "blackpoint"), _vec(whitepoint, c, "whitepoint")
    if np.any(wp == bp):
        raise ParamError("whitepoint must differ from blackpoint")
    a = _vec(multiply, c, "multiply") * (_vec(gain, c, "gain") - _vec(lift, c, "lift")) / (wp - bp)
    b = _vec(offset, c, "offset") + _vec(lift, c, "lift") - a * bp
    out = image * a + b
    g = _vec(gamma, c, "gamma")
    if np.any(g <= 0):
        raise ParamError(f"gamma must be > 0, got {gamma}")
    if np.any(g != 1):
        with np.errstate(invalid="ignore"):
            out = np.where(out > 0, np.power(np.maximum(out, 0), 1.0 / g), out)
    if clamp:
        out = np.clip(out, 0.0, 1.0)
    return out.astype(np.float32)


def merge(b: np.ndarray, a: np.ndarray, *, operation: str = "over", mix: float = 1.0,
          mask: np.ndarray | None = None) -> np.ndarray:
    """Composite ``a`` onto ``b`` (RGBA, premultiplied), Nuke's Merge.

    Operations (``A``/``B`` the inputs, ``a`` A's alpha): ``over`` A + B (1 - a);
    ``multiply`` A B; ``screen`` A + B - A B; ``plus`` A + B; ``min``;
    ``max``; ``mix`` A·mix + B (1 - mix). The result is blended with B by
    ``mix`` (and by ``mask`` when given), as Nuke's mix knob.

    Not from the seed: the compositing operators (Porter-Duff *over* and
    Nuke's Merge modes) that layer the seed's passes, e.g. lines over cels.

    Parameters
    ----------
    b, a : ndarray
        ``(H, W, 4)`` float32 premultiplied linear RGBA (``b`` the
        background B, ``a`` the foreground A), same shape; any channel
        count works for the operations other than ``over``, which reads
        A's alpha from channel 3.
    operation : str
        One of :data:`MERGE_OPERATIONS`.
    mix : float
        Blend of the result with B, in [0, 1] (for ``mix``: A's weight).
    mask : ndarray, optional
        ``(H, W)`` float32 per-pixel blend, clipped to [0, 1], multiplying ``mix``.

    Returns
    -------
    ndarray
        ``(H, W, 4)`` float32 (unclamped: ``plus`` can exceed 1).

    Raises
    ------
    ParamError
        Inputs of different shapes, or an unknown ``operation``.

    Examples
    --------
    >>> B = np.full((1, 1, 4), 0.5, np.float32); A = np.full((1, 1, 4), 0.5, np.float32)
    >>> merge(B, A, operation="multiply").ravel().tolist()
    [0.25, 0.25, 0.25, 0.25]
    >>> merge(B, A).ravel().tolist()                # over: A + B (1 - a)
    [0.75, 0.75, 0.75, 0.75]
    >>> merge(B, A, operation="plus", mask=np.zeros((1, 1))).ravel().tolist()   # masked out: B
    [0.5, 0.5, 0.5, 0.5]
    """
    a = np.asarray(a, np.float32)
    b = np.asarray(b, np.float32)
    if a.shape != b.shape:
        raise ParamError(f"merge inputs differ in shape: B {b.shape}, A {a.shape}")
    if operation not in MERGE_OPERATIONS:
        raise ParamError(f"operation '{operation}' is not one of {', '.join(MERGE_OPERATIONS)}")
    if operation == "over":
        out = a + b * (1 - a[..., 3:4])
    elif operation == "multiply":
        out = a * b
    elif operation == "screen":
        out = a + b - a * b
    elif operation == "plus":
        out = a + b
    elif operation == "min":
        out = np.minimum(a, b)
    elif operation == "max":
        out = np.maximum(a, b)
    else:  # mix
        out = a * mix + b * (1 - mix)
        mix = 1.0
    t = np.float32(mix)
    if mask is not None:
        t = t * np.clip(np.asarray(mask, np.float32), 0, 1)[..., None]
    if np.all(t == 1):
        return out.astype(np.float32)
    return (b + (out - b) * t).astype(np.float32)


def constant(shape: tuple[int, int], color: Sequence[float]) -> np.ndarray:
    """An ``(H, W, C)`` float32 image filled with ``color`` (``C = len(color)``).

    Not from the seed: a solid-colour image (Nuke's Constant), e.g. a
    paper or sky background.

    Parameters
    ----------
    shape : tuple of int
        ``(H, W)`` in pixels, each >= 0.
    color : sequence of float
        The value of every pixel, one number per channel (linear; e.g.
        RGB or RGBA), ``C >= 1`` values.

    Returns
    -------
    ndarray
        ``(H, W, C)`` float32, a writable copy.

    Examples
    --------
    >>> img = constant((2, 3), (0.25, 0.5, 1.0, 1.0))
    >>> img.shape, img.dtype, img[1, 2].tolist()
    ((2, 3, 4), dtype('float32'), [0.25, 0.5, 1.0, 1.0])
    """
    h, w = shape
    return np.broadcast_to(np.asarray(color, np.float32), (h, w, len(color))).copy()


def luminance(rgb: np.ndarray) -> np.ndarray:
    """Rec. 709 luminance of linear RGB: ``Y = 0.2126 R + 0.7152 G + 0.0722 B``.

    Not from the seed: the standard luminance weights (ITU-R BT.709),
    used wherever a colour must become one intensity (e.g. banding a
    beauty pass without normals).

    Parameters
    ----------
    rgb : ndarray
        ``(H, W, C)`` linear colour with ``C >= 3`` (channels beyond the
        third, such as alpha, are ignored); any leading shape ``(..., C)``
        works. Any float dtype.

    Returns
    -------
    ndarray
        ``(H, W)`` (the leading shape) float32; in [0, 1] for RGB in [0, 1].

    Examples
    --------
    >>> y = luminance(np.array([[[1.0, 1.0, 1.0, 0.5], [1.0, 0.0, 0.0, 1.0]]]))
    >>> y.shape, y.dtype, [round(float(v), 4) for v in y[0]]
    ((1, 2), dtype('float32'), [1.0, 0.2126])
    """
    rgb = np.asarray(rgb, np.float32)
    return (rgb[..., 0] * 0.2126 + rgb[..., 1] * 0.7152 + rgb[..., 2] * 0.0722).astype(np.float32)


def shuffle_channels(channels: Mapping[str, np.ndarray], mapping: Mapping[str, str | float], *,
                     keep: bool = True) -> dict[str, np.ndarray]:
    """Rearrange named planes: copy, rename or fill with constants (Nuke's Shuffle).

    Not from the seed: channel plumbing (e.g. putting a depth AOV into R to
    view it, or a matte into A).

    Parameters
    ----------
    channels : mapping of str to ndarray
        Input planes, each ``(H, W)`` float32, all the same shape.
    mapping : mapping of str to str or float
        Output channel -> input channel name, or a constant value.
    keep : bool
        Keep the input's other channels (unmapped names pass through).

    Returns
    -------
    dict of str to ndarray
        The output planes (inputs are shared, not copied; constants are new).

    Raises
    ------
    ParamError
        A source channel that is missing (listing those present), a value
        that is neither a name nor a number, or constants without any plane
        to take the size from.

    Examples
    --------
    >>> z = np.full((1, 2), 3.0, np.float32)
    >>> out = shuffle_channels({"Z": z}, {"R": "Z", "A": 1.0}, keep=False)
    >>> sorted(out), out["R"].tolist(), out["A"].tolist()
    (['A', 'R'], [[3.0, 3.0]], [[1.0, 1.0]])
    """
    shape = next((np.shape(p) for p in channels.values()), None)
    out: dict[str, np.ndarray] = dict(channels) if keep else {}
    new: dict[str, np.ndarray] = {}
    for dst, src in mapping.items():
        if isinstance(src, str):
            if src not in channels:
                raise ParamError(f"shuffle: no channel '{src}' for '{dst}'; channels present: {', '.join(channels) or '(none)'}")
            new[dst] = channels[src]
        elif isinstance(src, (int, float)) and not isinstance(src, bool):
            if shape is None:
                raise ParamError(f"shuffle: a constant for '{dst}' needs at least one input channel for the size")
            new[dst] = np.full(shape, src, np.float32)
        else:
            raise ParamError(f"shuffle: '{dst}' maps to {src!r}; expected a channel name or a number")
    out.update(new)
    return out
