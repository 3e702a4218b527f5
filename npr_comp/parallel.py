"""Helpers for running work in worker processes (frames in parallel)."""

from __future__ import annotations

import multiprocessing.context  # noqa: F401 (annotation)
import sys
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["main_not_reimported", "tune_allocator", "process_context"]


@contextmanager
def main_not_reimported() -> Iterator[None]:
    """Start spawned workers without re-running the caller's ``__main__`` module.

    ``multiprocessing``'s spawn start method re-imports the main script in
    every worker, so a plain script calling ``run_graph(..., jobs=2)``
    without an ``if __name__ == "__main__":`` guard would recurse. The
    workers only run functions of npr_comp (the evaluator's and renderer's frame workers), so the main
    module's location is hidden from the preparation data while they start.
    """
    main = sys.modules.get("__main__")
    saved = {k: main.__dict__[k] for k in ("__file__", "__spec__") if main is not None and k in main.__dict__}
    try:
        if main is not None:
            main.__dict__.pop("__file__", None)
            main.__dict__["__spec__"] = None
        yield
    finally:
        if main is not None:
            main.__dict__.pop("__spec__", None)
            main.__dict__.update(saved)


_tuned = False


def tune_allocator() -> bool:
    """Keep freed frame-sized buffers in the process instead of unmapping them (glibc only).

    Every frame allocates and frees dozens of full-resolution planes. By
    default glibc serves each of them with a fresh ``mmap`` and returns it
    with ``munmap``, so every frame pays page faults on all its memory; on
    virtual machines those faults are expensive and, with several worker
    processes, contend with each other (measured: ``-j 2`` at 1080p went
    from 3.4 to 4.2 frames/s). This raises the mmap threshold to its
    maximum (32 MiB) and the trim threshold, so the heap is reused from frame
    to frame. Peak memory is unchanged (the same buffers are reused); it is
    just not handed back between frames.

    Returns
    -------
    bool
        Whether the allocator was tuned (False off glibc, or when
        ``NPR_COMP_NO_MALLOPT`` is set).
    """
    global _tuned
    if _tuned:
        return True
    import os

    if os.environ.get("NPR_COMP_NO_MALLOPT") or not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6")
        m_trim_threshold, m_top_pad, m_mmap_threshold = -1, -2, -3
        ok = libc.mallopt(m_mmap_threshold, 32 * 1024 * 1024) == 1
        ok &= libc.mallopt(m_trim_threshold, 1024 * 1024 * 1024) == 1
        ok &= libc.mallopt(m_top_pad, 64 * 1024 * 1024) == 1
    except (OSError, AttributeError):
        return False
    _tuned = bool(ok)
    return _tuned


def process_context() -> "multiprocessing.context.BaseContext":
    """The multiprocessing context for frame workers: ``spawn`` unless overridden.

    ``fork`` would start workers faster (they would inherit the imported
    modules and the parsed graph), but by the time frames run the process
    already has native threads (OpenBLAS's pool from importing NumPy, OpenCV's
    and OpenEXR's pools, Mesa's after an OpenGL context), and a child forked
    from a threaded process can deadlock on a lock one of those threads held.
    ``spawn`` costs about half a second per worker, once per run.
    ``NPR_COMP_START_METHOD`` (``fork``/``spawn``/``forkserver``) overrides the
    choice, at the caller's risk for ``fork``.

    Returns
    -------
    multiprocessing.context.BaseContext
        The context to build the worker pool with.

    Examples
    --------
    >>> import os
    >>> "NPR_COMP_START_METHOD" in os.environ or process_context().get_start_method() == "spawn"
    True
    """
    import multiprocessing
    import os

    forced = os.environ.get("NPR_COMP_START_METHOD")
    return multiprocessing.get_context(forced or "spawn")
