"""Atomic file writing: write to a temporary sibling, check it, then rename over the target.

A reader (another process, a viewer, the next frame of a render farm job)
never sees a half-written file: either the old file or the complete new one.
The temporary file is checked before the rename (it exists, is flushed to
the device with ``fsync``, and, for image writers, is not empty), so a full
disk or a failing writer leaves the old file in place and raises an
:class:`~npr_comp.errors.InputError` naming the file and the OS reason.

Temporary names carry the host and the process id
(``.<stem>.tmp.<host>-<pid>.<random><ext>``). A process killed with
SIGKILL cannot remove its temporary file, so the first write into a folder
by a later process removes the temporary files there that were left by
processes of this host that no longer exist (:func:`remove_stale_temps`).
"""

from __future__ import annotations

import os
import re
import secrets
import socket
from collections.abc import Iterable, Iterator
from contextlib import contextmanager

from ..errors import InputError

__all__ = ["atomic_write", "check_path", "remove_stale_temps", "temp_path_for", "write_bytes", "write_text"]

#: ``.<stem>.tmp.<host>-<pid>.<8 hex digits><ext>``, as made by :func:`temp_path_for`.
_TEMP_RE = re.compile(r"^\..*\.tmp\.(?P<host>[A-Za-z0-9_]*)-(?P<pid>[0-9]{1,10})\.[0-9a-f]{8}(\.[^.]*)?$")
_NAME_MAX = 255
_cleaned: set[tuple[int, str]] = set()  # (pid, folder): folders this process already tidied


def _host() -> str:
    """This host's name, reduced to ``[A-Za-z0-9_]`` (at most 32 characters) for temp names."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", socket.gethostname().split(".")[0])
    return name[:32] or "host"


def check_path(path: str | os.PathLike[str]) -> str:
    """Refuse a path that the C libraries would write somewhere else.

    A NUL byte ends a C string: OpenImageIO and OpenEXR would silently
    write to the part before it (``victim\\0.png`` became ``.victim``).

    Parameters
    ----------
    path : str or path-like
        The path to check.

    Returns
    -------
    str
        The path as a ``str``.

    Raises
    ------
    InputError
        The path is empty or contains a NUL byte.

    Examples
    --------
    >>> check_path("out/a.png")
    'out/a.png'
    >>> check_path("out/a\\x00.png")
    Traceback (most recent call last):
    ...
    npr_comp.errors.InputError: 'out/a\\x00.png': a file name cannot contain a NUL byte
    """
    path = os.fspath(path)
    if not isinstance(path, str):
        path = os.fsdecode(path)
    if "\0" in path:
        raise InputError(f"{path!r}: a file name cannot contain a NUL byte")
    if not path:
        raise InputError("the output file name is empty")
    return path


def temp_path_for(path: str | os.PathLike[str]) -> str:
    """A fresh hidden temporary path beside ``path`` that keeps its extension.

    The name is ``.<stem>.tmp.<host>-<pid>.<random><ext>``, so image
    libraries that pick the format from the extension (OpenImageIO, OpenEXR)
    still recognise it, and a later process can tell whether its writer is
    still alive (see :func:`remove_stale_temps`). A stem too long for the
    file system's 255-byte names is shortened.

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
    >>> f"-{os.getpid()}." in os.path.basename(t)
    True
    """
    path = check_path(path)
    directory, name = os.path.split(path)
    stem, ext = os.path.splitext(name)
    tail = f".tmp.{_host()}-{os.getpid()}.{secrets.token_hex(4)}{ext}"
    room = _NAME_MAX - 1 - len(os.fsencode(tail))
    while len(os.fsencode(stem)) > room:
        stem = stem[:-1]
    return os.path.join(directory, f".{stem}{tail}")


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host (a zombie counts; unknown counts as alive)."""
    if pid <= 0:
        return True  # never signal a process group
    if pid == os.getpid():
        return True  # another thread of this process may be writing it
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True
    return True


def remove_stale_temps(directory: str | os.PathLike[str], *, force: bool = False) -> list[str]:
    """Remove the temporary files in ``directory`` left by dead writers of this host.

    A temporary file (named by :func:`temp_path_for`) whose host is this one
    and whose process no longer exists was left by a writer that was killed
    (SIGKILL, out-of-memory killer, power loss): its final file was never
    renamed, and nothing else will remove it. Files of live processes, of
    other hosts (a shared render folder) and every other file are left
    alone. Runs once per process and folder unless ``force``; not on
    platforms without POSIX signals.

    Parameters
    ----------
    directory : str or path-like
        The folder to tidy ("" for the current one).
    force : bool
        Scan even if this process already scanned the folder.

    Returns
    -------
    list of str
        The paths removed.
    """
    if os.name != "posix":
        return []
    directory = os.fspath(directory) or "."
    key = (os.getpid(), os.path.abspath(directory))
    if key in _cleaned and not force:
        return []
    _cleaned.add(key)
    host = _host()
    removed: list[str] = []
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return removed
    for entry in entries:
        m = _TEMP_RE.match(entry.name)
        if m is None or m["host"] != host or _alive(int(m["pid"])):
            continue
        try:
            if entry.is_file(follow_symlinks=False):
                os.remove(entry.path)
                removed.append(entry.path)
        except OSError:
            pass
    return removed


def write_bytes(path: str, chunks: Iterable[bytes], *, name: str | None = None) -> None:
    """Write ``chunks`` to a new file ``path``, checking every write, and ``fsync`` it.

    Parameters
    ----------
    path : str
        The (temporary) file to create; it must not exist.
    chunks : iterable of bytes
        The content.
    name : str, optional
        The file named in errors (the final path); default ``path``.

    Raises
    ------
    InputError
        ``"<name>: cannot write: <OS reason>"``, e.g. ``No space left on device``.
    """
    shown = name or path
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    except OSError as e:
        raise InputError(f"{shown}: cannot write: {e.strerror or e}") from None
    try:
        for chunk in chunks:
            view = memoryview(chunk)
            while view:
                n = os.write(fd, view)
                view = view[n:]
        os.fsync(fd)
    except OSError as e:
        raise InputError(f"{shown}: cannot write: {e.strerror or e}") from None
    finally:
        try:
            os.close(fd)
        except OSError:
            pass


def _finish(tmp: str, path: str, nonempty: bool) -> None:
    """Check the written temporary file and flush it to the device (before the rename)."""
    try:
        size = os.stat(tmp).st_size
    except FileNotFoundError:
        raise InputError(f"{path}: cannot write: the writer made no file") from None
    except OSError as e:
        raise InputError(f"{path}: cannot write: {e.strerror or e}") from None
    if nonempty and size == 0:
        raise InputError(f"{path}: cannot write: the writer made an empty file")
    try:
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)  # delayed write errors (NFS, quotas) surface here, not after the rename
        finally:
            os.close(fd)
    except OSError as e:
        raise InputError(f"{path}: cannot write: {e.strerror or e}") from None


@contextmanager
def atomic_write(path: str | os.PathLike[str], *, nonempty: bool = False) -> Iterator[str]:
    """Yield a temporary path; on success check it and move it onto ``path`` atomically.

    Missing parent directories are created, and stale temporary files of
    dead writers in the folder are removed first (:func:`remove_stale_temps`).
    After the body, the temporary file must exist (and be non-empty if
    ``nonempty``) and is flushed with ``fsync``; only then is it renamed. If
    the body or a check fails (anything, including ``KeyboardInterrupt``),
    the temporary file is removed and the exception propagates; ``path`` is
    left untouched (a previous file under that name survives).

    Parameters
    ----------
    path : str or path-like
        The final path; a NUL byte in it is refused (:func:`check_path`).
    nonempty : bool
        Refuse an empty result (image writers: no image file is empty).

    Yields
    ------
    str
        The temporary path to write to (see :func:`temp_path_for`).

    Raises
    ------
    InputError
        The folder cannot be made, ``path`` is a folder, or the file cannot
        be checked, flushed or renamed (with the OS reason).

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
    path = check_path(path)
    directory = os.path.dirname(path)
    if directory:
        try:
            os.makedirs(directory, exist_ok=True)
        except OSError as e:
            raise InputError(f"{path}: cannot create the folder {directory}: {e.strerror or e}") from None
    if os.path.isdir(path):
        raise InputError(f"{path}: is a folder, not a file")
    remove_stale_temps(directory)
    tmp = temp_path_for(path)
    try:
        yield tmp
        _finish(tmp, path, nonempty)
        try:
            os.replace(tmp, path)
        except OSError as e:
            raise InputError(f"{path}: cannot write: {e.strerror or e}") from None
    except BaseException:
        try:
            os.remove(tmp)
        except (OSError, ValueError):
            pass
        raise


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`atomic_write`, refusing an empty result).

    Examples
    --------
    >>> import os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "a.txt")
    >>> write_text(p, "hello\\n"); open(p).read()
    'hello\\n'
    """
    with atomic_write(path, nonempty=True) as tmp:
        write_bytes(tmp, [text.encode()], name=str(path))
