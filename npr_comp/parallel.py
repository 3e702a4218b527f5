"""Helpers for running work in worker processes (frames in parallel)."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["main_not_reimported"]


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
