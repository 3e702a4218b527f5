"""Atomic file writing: write to a temporary sibling, then rename over the target.

A reader (another process, a viewer, the next frame of a render farm job)
never sees a half-written file: either the old file or the complete new one.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager

from ..errors import InputError

__all__ = ["atomic_write", "temp_path_for"]


def temp_path_for(path: str | os.PathLike[str]) -> str:
    """A fresh hidden temporary path beside ``path`` that keeps its extension.

    The name is ``.<stem>.tmp.<random><ext>``, so image libraries that pick
    the format from the extension (OpenImageIO, OpenEXR) still recognise it.

    Parameters
    ----------
    path : str or path-like
        The final path.

    Returns
    -------
    str
        A path in the same directory (same file system, so ``os.replace``
        is atomic).

    Examples
    --------
    >>> import os
    >>> t = temp_path_for("/renders/shot.0001.exr")
    >>> os.path.dirname(t), os.path.basename(t).startswith(".shot.0001.tmp."), t.endswith(".exr")
    ('/renders', True, True)
    """
    path = os.fspath(path)
    directory, name = os.path.split(path)
    stem, ext = os.path.splitext(name)
    return os.path.join(directory, f".{stem}.tmp.{secrets.token_hex(4)}{ext}")


@contextmanager
def atomic_write(path: str | os.PathLike[str]) -> Iterator[str]:
    """Yield a temporary path; on success move it onto ``path`` atomically.

    Missing parent directories are created. If the body raises (anything,
    including ``KeyboardInterrupt``), the temporary file is removed and the
    exception propagates; ``path`` is left untouched.

    Parameters
    ----------
    path : str or path-like
        The final path.

    Yields
    ------
    str
        The temporary path to write to (see :func:`temp_path_for`).

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> target = os.path.join(d, "sub", "a.txt")
    >>> with atomic_write(target) as tmp:
    ...     with open(tmp, "w") as f:
    ...         _ = f.write("done")
    >>> open(target).read(), sorted(os.listdir(os.path.dirname(target)))
    ('done', ['a.txt'])
    >>> import shutil; shutil.rmtree(d)
    """
    path = os.fspath(path)
    directory = os.path.dirname(path)
    if directory:
        try:
            os.makedirs(directory, exist_ok=True)
        except OSError as e:
            raise InputError(f"{path}: cannot create the folder {directory}: {e.strerror or e}") from None
    if os.path.isdir(path):
        raise InputError(f"{path}: is a folder, not a file")
    tmp = temp_path_for(path)
    try:
        yield tmp
        try:
            os.replace(tmp, path)
        except OSError as e:
            raise InputError(f"{path}: cannot write: {e.strerror or e}") from None
    except BaseException:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise
