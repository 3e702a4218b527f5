"""Rendering AOVs from 3D scenes with pyrender (headless through EGL).

* :mod:`npr_comp.render.scene`: scene documents (JSON + JSON Schema), keyframes, morphs.
* :mod:`npr_comp.render.renderer`: :func:`render_frame` (one frame into float32 arrays),
  :func:`write_frame` (to an EXR with camera metadata).
* :mod:`npr_comp.render.passes`: the passes, their channels, and the shaders.

Importing this package sets ``PYOPENGL_PLATFORM=egl`` when it is unset and no
display is available (before PyOpenGL is imported), so rendering works on a
CPU-only Linux machine with Mesa. OpenGL itself is only loaded on the first
render.
"""

from __future__ import annotations

import os
from typing import Any


def ensure_platform() -> str | None:
    """Choose PyOpenGL's platform: ``egl`` when unset and there is no display.

    Returns the platform in effect (None: PyOpenGL's default, a display).
    """
    if "PYOPENGL_PLATFORM" not in os.environ and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ["PYOPENGL_PLATFORM"] = "egl"
    return os.environ.get("PYOPENGL_PLATFORM")


ensure_platform()

__all__ = ["render_frame", "write_frame", "load_scene", "Scene", "SceneError", "PASSES", "ensure_platform"]


def __getattr__(name: str) -> Any:
    if name in ("render_frame", "write_frame", "RenderResult"):
        from . import renderer

        return getattr(renderer, name)
    if name in ("load_scene", "Scene", "SceneError"):
        from . import scene

        return getattr(scene, name)
    if name == "PASSES":
        from .passes import PASSES

        return PASSES
    raise AttributeError(f"module 'npr_comp.render' has no attribute '{name}'")
