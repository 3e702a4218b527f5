"""Reading JSON documents (graphs, scenes, ramps) with one-line errors."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..errors import InputError

__all__ = ["read_json"]


def read_json(path: str | Path, what: str = "JSON") -> Any:
    """Parse a JSON file.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is, for messages (``"graph"``, ``"scene"``).

    Raises
    ------
    InputError
        Missing or unreadable file, or invalid JSON (with line and column).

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
    except OSError as e:
        raise InputError(f"{p}: cannot read {what}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise InputError(f"{p}: not a {what} file: not UTF-8 text (expected JSON)") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"{p}: not valid JSON: {e.msg} at line {e.lineno} column {e.colno}") from None
