"""npr_comp: an image-space compositor for non-photorealistic rendering.

Every op is a plain numpy function, importable from here (``npr_comp.depth_edges``,
``npr_comp.lp_distance``, ...) or from its module under :mod:`npr_comp.ops`.
Graphs: :func:`load_graph`, :func:`run_graph`, :class:`Evaluator`; I/O:
:func:`read_aovs`, :func:`write_image`. Names load lazily, so importing the
package is cheap.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"


_SUBMODULES = {"api", "camera", "cli", "errors", "evaluate", "graph", "image", "io", "nodes", "ops",
               "registry", "render", "script"}


def __getattr__(name: str) -> Any:
    if name.startswith("_") or name in _SUBMODULES:
        raise AttributeError(name)  # let the import system load submodules
    from . import api

    try:
        return getattr(api, name)
    except AttributeError:
        raise AttributeError(f"module 'npr_comp' has no attribute '{name}'") from None


def __dir__() -> list[str]:
    from . import api

    return sorted(set(globals()) | {n for n in vars(api) if not n.startswith("_")})
