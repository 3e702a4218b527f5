"""Frame ranges and frame-numbered file patterns.

Frame ranges
------------
:func:`parse_frames` reads the frame-range grammar of Nuke and oiiotool::

    spec  := range (sep range)*          sep := commas and/or whitespace
    range := N | A-B | A-BxS             N, A, B: integers, may be negative
                                         S: integer step >= 1

* ``1-10`` is inclusive; ``1-10x2`` steps by 2 (1, 3, ..., 9); the end is
  included only when the step lands on it.
* ``10-1`` counts down; ``10-1x3`` gives 10, 7, 4, 1.
* Negative frames: ``-5``, ``-5--1``, ``-3-2``, ``5--3``.
* Ranges are separated by commas, whitespace or both (``"1-3 7, 10-20x5"``);
  no whitespace is allowed *inside* a range (``"1 - 3"`` is an error, since
  ``"1 -3"`` means frames 1 and -3). A comma with nothing before or after it
  (``"1,,2"``, ``",1"``, ``"1,"``) is an error.
* The result keeps the user's order and drops repeated frames (the first
  occurrence wins).
* A spec expanding to more than :data:`MAX_FRAMES` frames (counted before
  duplicates are dropped) is refused.

:func:`format_frames` is the compact inverse.

Frame patterns
--------------
A :class:`FramePattern` is a file path whose *file name* holds exactly one
frame token:

===================  =========================  ==========================
token                meaning                    frame 7 / frame -5
===================  =========================  ==========================
``#``, ``####``      Nuke: one digit per ``#``  ``7`` / ``-5``; ``0007`` / ``-0005``
``@``, ``@@@``       oiiotool: one digit each   ``7`` / ``-5``; ``007`` / ``-005``
``%d``, ``%04d``     printf; a width is zero    ``7`` / ``-5``; ``0007`` / ``-0005``
``%4d``              padding (``%4d`` = ``%04d``)
``$F``, ``$F4``      Houdini, padding 1..9      ``7`` / ``-5``; ``0007`` / ``-0005``
``${F}``, ``${F4}``  Houdini, braced form       as ``$F`` / ``$F4``
===================  =========================  ==========================

The padding is a *minimum* width of the digits: the sign of a negative frame
comes first, and frames wider than the padding are not truncated (``####``
with frame 12345 gives ``12345``). An unpadded token (``#``, ``@``, ``%d``,
``$F``) is padding 1.

A pattern without a token is a still image: :meth:`FramePattern.path` returns
it unchanged for every frame.
"""

from __future__ import annotations

import glob as _glob
import operator
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field

from ..errors import SequenceError

__all__ = [
    "MAX_FRAMES",
    "FramePattern",
    "parse_frames",
    "format_frames",
    "parse_pattern",
    "frame_path",
    "existing_frames",
    "resolve_frames",
]

#: The most frames a frame spec may expand to (before duplicates are dropped).
MAX_FRAMES = 10_000_000

_RANGE_EXPECTED = "expected N, A-B or A-BxSTEP with integers A, B, N and STEP >= 1 (e.g. '1-10', '1-10x2', '-5--1')"
_TOKEN_EXPECTED = "#..., @..., %d, %0Nd, $F, $FN or ${FN}"

# One range of a frame spec. The step is read with an optional sign so that
# "1-10x-2" gets a precise message instead of "bad token".
_RANGE = re.compile(r"(?P<a>-?[0-9]+)(?:-(?P<b>-?[0-9]+))?(?:[xX](?P<s>-?[0-9]+))?")
# Separators between ranges: a comma with optional whitespace, or whitespace.
_SEP = re.compile(r"\s*,\s*|\s+")

# Frame tokens of a pattern. Houdini variables starting with F are captured
# whole (``$FPS``, ``$F10``) so that near misses are reported, not ignored.
_TOKEN = re.compile(
    r"(?P<hash>#+)"
    r"|(?P<at>@+)"
    r"|(?P<printf>%(?P<width>[0-9]*)d)"
    r"|(?P<houdini>\$(?:\{F(?P<brace>[^}]*)\}|F(?P<var>[A-Za-z0-9_]*)))"
)


# ---------------------------------------------------------------------------
# frame ranges
# ---------------------------------------------------------------------------
def _to_int(text: str, token: str, spec: str) -> int:
    try:
        return int(text)
    except ValueError:  # more digits than int() accepts
        raise SequenceError(
            f"frame number {text[:20]}... in range {token[:40]!r} of frame spec {spec[:40]!r} is too large: "
            "expected a frame number of at most a few digits"
        ) from None


def _parse_range(token: str, spec: str) -> tuple[int, int, int]:
    """``(start, end, step)`` of one range token; step >= 1, end may be < start."""
    m = _RANGE.fullmatch(token)
    if m is None:
        hint = " (no spaces inside a range: write '1-3', not '1 - 3')" if token in ("-", "x", "X") else ""
        raise SequenceError(f"bad frame range {token!r} in frame spec {spec!r}{hint}: {_RANGE_EXPECTED}")
    a = _to_int(m["a"], token, spec)
    b = a if m["b"] is None else _to_int(m["b"], token, spec)
    if m["s"] is None:
        step = 1
    else:
        if m["b"] is None:
            raise SequenceError(
                f"bad frame range {token!r} in frame spec {spec!r}: a step needs a range, expected A-BxSTEP"
            )
        step = _to_int(m["s"], token, spec)
        if step <= 0:
            hint = f" (a reversed range counts down by itself, e.g. '{b}-{a}x{-step}')" if step < 0 else ""
            raise SequenceError(
                f"bad step {step} in frame range {token!r} of frame spec {spec!r}: "
                f"expected a step >= 1{hint}"
            )
    return a, b, step


def parse_frames(spec: str) -> list[int]:
    """Parse a Nuke / oiiotool frame range into a list of frames.

    Parameters
    ----------
    spec : str
        Ranges ``N``, ``A-B`` or ``A-BxSTEP`` separated by commas and/or
        whitespace. ``A > B`` counts down; frames may be negative.

    Returns
    -------
    list of int
        The frames, in the order given, each once (first occurrence wins).

    Raises
    ------
    SequenceError
        If the spec is empty, a range is malformed (the message quotes it),
        a step is not >= 1, or the spec expands to more than
        :data:`MAX_FRAMES` frames.

    Examples
    --------
    >>> parse_frames("1-3 7 10-20x5")
    [1, 2, 3, 7, 10, 15, 20]
    >>> parse_frames("10-1x3")
    [10, 7, 4, 1]
    >>> parse_frames("-3-0, 2, 1-3")
    [-3, -2, -1, 0, 2, 1, 3]
    >>> parse_frames("1-5x")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    npr_comp.errors.SequenceError: bad frame range '1-5x' in frame spec '1-5x': expected ...
    """
    if not isinstance(spec, str):
        raise TypeError(f"frame spec must be a str, got {type(spec).__name__}")
    text = spec.strip()
    if not text:
        raise SequenceError(f"empty frame spec {spec!r}: {_RANGE_EXPECTED}")
    ranges: list[tuple[int, int, int]] = []
    total = 0
    for token in _SEP.split(text):
        if not token:
            raise SequenceError(
                f"empty range in frame spec {spec!r} (a leading, trailing or doubled comma): {_RANGE_EXPECTED}"
            )
        a, b, step = _parse_range(token, spec)
        total += abs(b - a) // step + 1
        if total > MAX_FRAMES:
            raise SequenceError(
                f"frame spec {spec[:60]!r} expands to more than {MAX_FRAMES:,} frames "
                f"(at range {token!r}): expected at most {MAX_FRAMES:,}"
            )
        ranges.append((a, b, step))
    frames: dict[int, None] = {}
    for a, b, step in ranges:
        frames.update(dict.fromkeys(range(a, b + 1, step) if b >= a else range(a, b - 1, -step)))
    return list(frames)


def _format_spaced(values: list[int], out: list[str]) -> None:
    """Append ``values`` (no two neighbours 1 apart) to ``out``, as ``a-bxS``
    where 3 or more in a row share a step, else one by one."""
    k, n = 0, len(values)
    while k < n:
        if k + 2 < n:
            d = values[k + 1] - values[k]
            m = k + 1
            while m + 1 < n and values[m + 1] - values[m] == d:
                m += 1
            if m - k >= 2:
                out.append(f"{values[k]}-{values[m]}x{abs(d)}")
                k = m + 1
                continue
        out.append(str(values[k]))
        k += 1


def format_frames(frames: Iterable[int]) -> str:
    """Format frames as a compact frame spec, the inverse of :func:`parse_frames`.

    Runs of consecutive frames (up or down) become ``A-B``; among the other
    frames, three or more in a row with a common step become ``A-BxS``.
    The order is kept and repeats are dropped, so
    ``parse_frames(format_frames(x)) == list(dict.fromkeys(x))`` for any
    non-empty ``x``.

    Parameters
    ----------
    frames : iterable of int
        The frames.

    Returns
    -------
    str
        Comma-separated ranges; ``""`` for no frames.

    Examples
    --------
    >>> format_frames([1, 2, 3, 5, 7, 9, 10])
    '1-3,5,7,9-10'
    >>> format_frames(range(1001, 1100, 10))
    '1001-1091x10'
    >>> format_frames([-5, -4, -3, 3, 2, 1])
    '-5--3,3-1'
    """
    seq = list(dict.fromkeys(operator.index(f) for f in frames))
    out: list[str] = []
    n = len(seq)
    i = lone = 0  # seq[lone:i] are frames not in a consecutive run
    while i < n:
        if i + 1 < n and abs(seq[i + 1] - seq[i]) == 1:
            d = seq[i + 1] - seq[i]
            j = i + 1
            while j + 1 < n and seq[j + 1] - seq[j] == d:
                j += 1
            _format_spaced(seq[lone:i], out)
            out.append(f"{seq[i]}-{seq[j]}")
            i = lone = j + 1
        else:
            i += 1
    _format_spaced(seq[lone:], out)
    return ",".join(out)


# ---------------------------------------------------------------------------
# frame patterns
# ---------------------------------------------------------------------------
def _token_padding(m: re.Match[str], text: str) -> int:
    """The padding of a frame-token match (1 for unpadded tokens)."""
    if m["hash"] is not None:
        return len(m["hash"])
    if m["at"] is not None:
        return len(m["at"])
    if m["printf"] is not None:
        return max(int(m["width"] or 0), 1)
    width = m["brace"] if m["brace"] is not None else m["var"]
    if width == "":
        return 1
    if len(width) == 1 and width in "123456789":
        return int(width)
    raise SequenceError(
        f"unsupported Houdini frame variable {m[0]!r} in pattern {text!r}: "
        "expected $F, $F1..$F9, ${F} or ${F1}..${F9} (write ${F4} when letters or digits follow the frame)"
    )


def _format_frame(frame: int, padding: int) -> str:
    digits = str(abs(frame)).zfill(padding)
    return "-" + digits if frame < 0 else digits


@dataclass(frozen=True)
class FramePattern:
    """A file path with (at most) one frame token in its file name.

    Parameters
    ----------
    text : str
        The pattern, e.g. ``"renders/shot.####.exr"`` (see the module
        docstring for the tokens).

    Raises
    ------
    SequenceError
        If the text is empty, holds two frame tokens, a token in a
        directory part, or an unsupported Houdini ``$F...`` variable.

    Examples
    --------
    >>> p = FramePattern("renders/shot.####.exr")
    >>> p.is_sequence, p.padding, p.token
    (True, 4, '####')
    >>> p.path(7), p.path(-5), p.path(12345)
    ('renders/shot.0007.exr', 'renders/shot.-0005.exr', 'renders/shot.12345.exr')
    >>> p.frame_of("shot.0042.exr"), p.frame_of("shot.42.exr")
    (42, None)
    >>> p.glob()
    'renders/shot.*[0-9][0-9][0-9][0-9].exr'
    """

    text: str
    _token: str | None = field(init=False, repr=False, compare=False, default=None)
    _padding: int | None = field(init=False, repr=False, compare=False, default=None)
    _head: str = field(init=False, repr=False, compare=False, default="")
    _tail: str = field(init=False, repr=False, compare=False, default="")
    _dir: str = field(init=False, repr=False, compare=False, default="")
    _name_re: re.Pattern[str] | None = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self) -> None:
        text = self.text
        if not isinstance(text, str):
            raise TypeError(f"frame pattern must be a str, got {type(text).__name__}")
        if not text:
            raise SequenceError("empty frame pattern: expected a file path such as 'shot.####.exr'")
        directory, name = os.path.split(text)
        name_start = len(text) - len(name)
        found = [(m, _token_padding(m, text)) for m in _TOKEN.finditer(text)]
        for m, _ in found:
            if m.start() < name_start:
                raise SequenceError(
                    f"frame token {m[0]!r} in the directory part {text[:name_start]!r} of pattern {text!r}: "
                    "expected the frame token in the file name only"
                )
        if len(found) > 1:
            tokens = ", ".join(repr(m[0]) for m, _ in found)
            raise SequenceError(
                f"pattern {text!r} has {len(found)} frame tokens ({tokens}): expected exactly one"
            )
        set_ = object.__setattr__
        set_(self, "_dir", directory)
        if found:
            m, padding = found[0]
            set_(self, "_token", m[0])
            set_(self, "_padding", padding)
            set_(self, "_head", text[: m.start()])
            set_(self, "_tail", text[m.end() :])
            name_re = re.escape(text[name_start : m.start()]) + "(-?[0-9]+)" + re.escape(text[m.end() :])
            set_(self, "_name_re", re.compile(name_re))

    def __str__(self) -> str:
        return self.text

    @property
    def is_sequence(self) -> bool:
        """Whether the pattern holds a frame token.

        Examples
        --------
        >>> FramePattern("a.%04d.exr").is_sequence, FramePattern("still.exr").is_sequence
        (True, False)
        """
        return self._token is not None

    @property
    def token(self) -> str | None:
        """The frame token as written (``"####"``, ``"%04d"``, ...), or None.

        Examples
        --------
        >>> FramePattern("a.$F4.exr").token
        '$F4'
        """
        return self._token

    @property
    def padding(self) -> int | None:
        """Minimum number of frame digits (1 when unpadded); None for a still.

        Examples
        --------
        >>> [FramePattern(t).padding for t in ("a.#.exr", "a.@@@.exr", "a.%4d.exr", "a.$F.exr", "a.exr")]
        [1, 3, 4, 1, None]
        """
        return self._padding

    def path(self, frame: int) -> str:
        """The path of one frame.

        Parameters
        ----------
        frame : int
            The frame; negative frames put the sign before the padded digits.

        Returns
        -------
        str
            The pattern with its token replaced; the text itself for a still.

        Examples
        --------
        >>> FramePattern("a.%04d.exr").path(-5)
        'a.-0005.exr'
        >>> FramePattern("still.exr").path(99)
        'still.exr'
        """
        frame = operator.index(frame)
        if self._padding is None:
            return self.text
        return self._head + _format_frame(frame, self._padding) + self._tail

    def glob(self) -> str:
        """A glob pattern matching the file of every frame.

        It may also match other files (``*`` is not restricted to a sign and
        digits); filter with :meth:`frame_of`. Glob metacharacters in the
        rest of the pattern are escaped.

        Returns
        -------
        str
            For a still, the escaped text itself.

        Examples
        --------
        >>> FramePattern("v[1]/a.@@.exr").glob()
        'v[[]1]/a.*[0-9][0-9].exr'
        """
        if self._padding is None:
            return _glob.escape(self.text)
        return _glob.escape(self._head) + "*" + "[0-9]" * self._padding + _glob.escape(self._tail)

    def _match_name(self, name: str) -> int | None:
        """The frame of a bare file name, or None."""
        if self._name_re is None or self._padding is None:
            return None
        m = self._name_re.fullmatch(name)
        if m is None:
            return None
        frame = int(m[1])
        # Only the exact spelling path() writes: this rejects too few digits
        # ("12" for ####) and stray zeros ("01234" for ####, "007" for #).
        return frame if _format_frame(frame, self._padding) == m[1] else None

    def frame_of(self, path: str) -> int | None:
        """Which frame a file is: the inverse of :meth:`path`.

        Parameters
        ----------
        path : str
            A bare file name (only the file name part of the pattern is
            compared) or a path (its directory must then equal the pattern's,
            after :func:`os.path.normpath`).

        Returns
        -------
        int or None
            The frame ``f`` with ``path(f)`` naming this file, or None when
            the name does not match (also always None for a still). The
            digits must be spelled as :meth:`path` writes them: at least
            ``padding`` digits and no extra leading zeros.

        Examples
        --------
        >>> p = FramePattern("out/shot.####.exr")
        >>> p.frame_of("out/shot.0012.exr"), p.frame_of("shot.-0012.exr")
        (12, -12)
        >>> p.frame_of("shot.12.exr"), p.frame_of("other/shot.0012.exr"), p.frame_of("shot.0012.png")
        (None, None, None)
        """
        directory, name = os.path.split(os.fspath(path))
        if directory and os.path.normpath(directory) != os.path.normpath(self._dir or os.curdir):
            return None
        return self._match_name(name)


def parse_pattern(text: str | os.PathLike[str]) -> FramePattern:
    """Parse a frame pattern.

    Parameters
    ----------
    text : str or path-like
        The pattern.

    Returns
    -------
    FramePattern

    Raises
    ------
    SequenceError
        See :class:`FramePattern`.

    Examples
    --------
    >>> parse_pattern("a.@@@.exr").path(7)
    'a.007.exr'
    >>> parse_pattern("a.##.%04d.exr")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    npr_comp.errors.SequenceError: pattern 'a.##.%04d.exr' has 2 frame tokens ('##', '%04d'): expected exactly one
    """
    if isinstance(text, FramePattern):
        return text
    return FramePattern(os.fspath(text))


def frame_path(pattern: str, frame: int) -> str:
    """The path of one frame of a pattern: ``parse_pattern(pattern).path(frame)``.

    Parameters
    ----------
    pattern : str
        The frame pattern.
    frame : int
        The frame.

    Returns
    -------
    str

    Examples
    --------
    >>> frame_path("shot.$F4.exr", 1001)
    'shot.1001.exr'
    """
    return parse_pattern(pattern).path(frame)


def existing_frames(pattern: str | FramePattern) -> list[int]:
    """The frames of a pattern whose files exist, sorted.

    The directory is scanned once; a file counts when :meth:`FramePattern.frame_of`
    accepts its name (so ``shot.12.exr`` is not frame 12 of ``shot.####.exr``,
    but ``shot.12345.exr`` is frame 12345). Directories are not counted.

    Parameters
    ----------
    pattern : str or FramePattern
        A pattern with a frame token.

    Returns
    -------
    list of int
        Sorted frames; empty when the directory does not exist.

    Raises
    ------
    SequenceError
        If the pattern is invalid or has no frame token.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> for name in ("a.0003.exr", "a.0001.exr", "a.1.exr", "b.0002.exr"):
    ...     open(os.path.join(d, name), "w").close()
    >>> existing_frames(os.path.join(d, "a.####.exr"))
    [1, 3]
    >>> existing_frames("/no/such/dir/a.####.exr")
    []
    >>> import shutil; shutil.rmtree(d)
    """
    fp = parse_pattern(pattern)
    if not fp.is_sequence:
        raise SequenceError(
            f"pattern {fp.text!r} has no frame token, so it names no frames on disk: "
            f"expected one of {_TOKEN_EXPECTED} in the file name, or an explicit frame range"
        )
    frames: list[int] = []
    try:
        with os.scandir(fp._dir or os.curdir) as entries:
            for entry in entries:
                frame = fp._match_name(entry.name)
                if frame is not None and entry.is_file():
                    frames.append(frame)
    except (FileNotFoundError, NotADirectoryError):
        return []
    frames.sort()
    return frames


def resolve_frames(pattern: str | FramePattern, spec: str | None) -> list[int]:
    """The frames to process: from ``spec`` if given, else those on disk.

    Parameters
    ----------
    pattern : str or FramePattern
        The frame pattern (always validated).
    spec : str or None
        A frame spec for :func:`parse_frames`; None to use
        :func:`existing_frames`.

    Returns
    -------
    list of int

    Raises
    ------
    SequenceError
        If the pattern or spec is invalid, or ``spec`` is None and no frame
        file exists.

    Examples
    --------
    >>> resolve_frames("shot.####.exr", "1-3")
    [1, 2, 3]
    >>> resolve_frames("/no/such/dir/shot.####.exr", None)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    npr_comp.errors.SequenceError: no frames found matching '/no/such/dir/shot.####.exr' ...
    """
    fp = parse_pattern(pattern)
    if spec is not None:
        return parse_frames(spec)
    frames = existing_frames(fp)
    if not frames:
        where = fp._dir or os.curdir
        state = "" if os.path.isdir(where) else f" (directory {where!r} does not exist)"
        raise SequenceError(
            f"no frames found matching {fp.text!r}{state}: expected files like {fp.path(1)!r}, "
            "or give an explicit frame range"
        )
    return frames
