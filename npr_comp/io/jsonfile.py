"""Reading JSON documents (graphs, scenes, ramps, ``--set`` values) strictly, with one-line errors.

Python's :func:`json.loads` is lenient where a document format should not be:
a repeated key silently keeps its last value, ``NaN`` and ``Infinity`` are
accepted, ``1e400`` becomes infinity, and a value nested a thousand levels
deep raises :class:`RecursionError` (here, or later in schema validation or a
deep copy). :func:`loads_strict` refuses all of these with a
:class:`JSONLimitError` naming the JSON path, and :func:`read_json` turns that
into an :class:`~npr_comp.errors.InputError` naming the file.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from ..errors import InputError

__all__ = ["MAX_DEPTH", "MAX_INT_DIGITS", "JSONLimitError", "path_part", "json_path", "text_depth", "json_depth", "check_depth", "loads_strict", "read_json"]

#: Deepest nesting of arrays and objects a document or value may have (a graph needs 5 or 6 levels).
MAX_DEPTH = 100
#: Most digits of an integer literal (Python's own limit for converting text to int is 4300).
MAX_INT_DIGITS = 4300

_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.S)
_BRACKET = re.compile(r"[\[\]{}]")


class JSONLimitError(ValueError):
    """Text that is JSON to a lenient parser but that a strict one refuses.

    A repeated key, a nesting deeper than :data:`MAX_DEPTH`, ``NaN`` or
    ``Infinity``, a number too large for a float, an integer of more than
    :data:`MAX_INT_DIGITS` digits. The message names the JSON path where known.
    """


_PLAIN_KEY = re.compile(r"[A-Za-z0-9_]+")


def path_part(key: str | int) -> str:
    r"""One step of a JSON path for a message: a plain key or index as is, any other key quoted as JSON.

    So a key holding a dot, a space or a newline cannot make a path ambiguous or a message two lines.

    Examples
    --------
    >>> path_part("width"), path_part(3), path_part("a.b"), path_part("x\ny")
    ('width', '3', '"a.b"', '"x\\ny"')
    """
    if isinstance(key, int) or _PLAIN_KEY.fullmatch(key):
        return str(key)
    return json.dumps(key)


def json_path(parts: Iterable[str | int]) -> str:
    """A JSON path for messages (``nodes.edges.params.threshold``); ``(document)`` for the root."""
    return ".".join(path_part(p) for p in parts) or "(document)"


_path = json_path


def text_depth(text: str) -> int:
    """The deepest bracket nesting of JSON text (brackets inside strings do not count), without parsing it.

    Examples
    --------
    >>> text_depth('{"a": [1, [2]], "b": "[[["}')
    3
    """
    depth = best = 0
    for m in _BRACKET.finditer(_STRING.sub('""', text)):
        if m.group() in "[{":
            depth += 1
            best = max(best, depth)
        else:
            depth -= 1
    return best


def json_depth(value: Any, limit: int = MAX_DEPTH) -> int:
    """The nesting depth of a parsed JSON value (a scalar: 0), counting at most to ``limit + 1``.

    Iterative: a value nested deeper than Python's recursion limit (or a
    self-referencing one) is measured without recursing.

    Examples
    --------
    >>> json_depth({"a": [1, {"b": []}]}), json_depth(3)
    (4, 0)
    """
    best = 0
    stack: list[tuple[Any, int]] = [(value, 0)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, (dict, list, tuple)):
            d += 1
            if d > best:
                best = d
                if best > limit:
                    return best
            stack.extend((x, d) for x in (v.values() if isinstance(v, dict) else v))
    return best


def check_depth(value: Any, limit: int = MAX_DEPTH) -> None:
    """Raise :class:`JSONLimitError` if a parsed value nests deeper than ``limit``.

    Examples
    --------
    >>> check_depth([[[]]], limit=2)
    Traceback (most recent call last):
    ...
    npr_comp.io.jsonfile.JSONLimitError: nested deeper than 2 levels of arrays and objects
    """
    if json_depth(value, limit) > limit:
        raise JSONLimitError(f"nested deeper than {limit} levels of arrays and objects")


class _Dup(dict):
    """An object that had repeated keys (``dups``); only ever seen on the way to an error."""

    dups: list[str]


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    d: dict[str, Any] = {}
    dups: list[str] = []
    for k, v in pairs:
        if k in d and k not in dups:
            dups.append(k)
        d[k] = v
    if dups:
        out = _Dup(d)
        out.dups = dups
        return out
    return d


def _duplicates(value: Any) -> Iterator[tuple[str, str]]:
    """``(path.key, key)`` of every repeated key in a parsed value (document order)."""
    stack: list[tuple[Any, list[str | int]]] = [(value, [])]
    while stack:
        v, path = stack.pop()
        if isinstance(v, dict):
            if isinstance(v, _Dup):
                for k in v.dups:
                    yield _path([*path, k]), k
            stack.extend((x, [*path, k]) for k, x in reversed(list(v.items())))
        elif isinstance(v, list):
            stack.extend((x, [*path, i]) for i, x in reversed(list(enumerate(v))))


def _constant(name: str) -> Any:
    raise JSONLimitError(f"{name} is not JSON (numbers must be finite)")


def _float(text: str) -> float:
    v = float(text)
    if v in (float("inf"), float("-inf")):
        raise JSONLimitError(f"the number {_short(text)} is too large (at most about 1.8e308)")
    return v


def _int(text: str) -> int:
    digits = len(text.lstrip("-"))
    if digits > MAX_INT_DIGITS:
        raise JSONLimitError(f"an integer of {digits} digits (at most {MAX_INT_DIGITS})")
    return int(text)


def _short(text: str, n: int = 24) -> str:
    return text if len(text) <= n else f"{text[:n]}... ({len(text)} characters)"


def loads_strict(text: str, *, max_depth: int = MAX_DEPTH) -> Any:
    """Parse JSON text strictly.

    Parameters
    ----------
    text : str
        The JSON text.
    max_depth : int
        Deepest nesting of arrays and objects allowed (checked before parsing).

    Returns
    -------
    Any
        The value (dicts, lists, str, int, float, bool, None).

    Raises
    ------
    JSONLimitError
        A repeated key (with its JSON path), nesting deeper than ``max_depth``,
        ``NaN``/``Infinity``, a number that overflows a float, an integer of
        more than :data:`MAX_INT_DIGITS` digits.
    json.JSONDecodeError
        Text that is not JSON (both are :class:`ValueError`).

    Examples
    --------
    >>> loads_strict('{"a": {"b": 1, "b": 2}}')
    Traceback (most recent call last):
    ...
    npr_comp.io.jsonfile.JSONLimitError: a.b: duplicate key 'b'
    >>> loads_strict('[1, 2.5, "x"]')
    [1, 2.5, 'x']
    """
    if text_depth(text) > max_depth:
        raise JSONLimitError(f"nested deeper than {max_depth} levels of arrays and objects")
    try:
        value = json.loads(text, object_pairs_hook=_pairs, parse_constant=_constant, parse_float=_float,
                           parse_int=_int)
    except RecursionError:  # not reachable after the depth check; kept so a deep value can never escape as one
        raise JSONLimitError(f"nested deeper than {max_depth} levels of arrays and objects") from None
    found = list(_duplicates(value))
    if found:
        (path, key), rest = found[0], [p for p, _ in found[1:]]
        shown = f"'{key}'" if _PLAIN_KEY.fullmatch(key) else json.dumps(key)
        more = f" (and {len(rest)} more: {', '.join(rest[:3])}{', ...' if len(rest) > 3 else ''})" if rest else ""
        raise JSONLimitError(f"{path}: duplicate key {shown}{more}")
    return value


def read_json(path: str | Path, what: str = "JSON") -> Any:
    """Parse a JSON file strictly (see :func:`loads_strict`).

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is, for messages (``"graph"``, ``"scene"``).

    Raises
    ------
    InputError
        Missing or unreadable file, invalid JSON (with line and column), or
        JSON a strict parser refuses (a repeated key, nesting deeper than
        :data:`MAX_DEPTH`, ``NaN``, an overflowing number), with its JSON path.

    Examples
    --------
    >>> read_json("/no/such/g.json", "graph")
    Traceback (most recent call last):
    ...
    npr_comp.errors.InputError: /no/such/g.json: no such graph file
    """
    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise InputError(f"{p}: no such {what} file") from None
    except IsADirectoryError:
        raise InputError(f"{p}: is a folder, not a {what} file") from None
    except OSError as e:
        raise InputError(f"{p}: cannot read {what}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise InputError(f"{p}: not a {what} file: not UTF-8 text (expected JSON)") from None
    try:
        return loads_strict(text)
    except json.JSONDecodeError as e:
        raise InputError(f"{p}: not valid JSON: {e.msg} at line {e.lineno} column {e.colno}") from None
    except ValueError as e:  # JSONLimitError, or anything else the parser refuses
        raise InputError(f"{p}: not valid {what} JSON: {e}") from None
