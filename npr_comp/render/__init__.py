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

from ..errors import NprError


def ensure_platform() -> str | None:
    """Choose PyOpenGL's platform: ``egl`` when unset and there is no display.

    Returns the platform in effect (None: PyOpenGL's default, a display).
    """
    if "PYOPENGL_PLATFORM" not in os.environ and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ["PYOPENGL_PLATFORM"] = "egl"
    return os.environ.get("PYOPENGL_PLATFORM")


ensure_platform()

__all__ = ["render_frame", "write_frame", "load_scene", "Scene", "SceneError", "PASSES", "ensure_platform",
           "GLError", "gl_hint", "load_gl"]


class GLError(NprError):
    """OpenGL could not be set up (no EGL/Mesa, a driver without float targets...)."""


def load_gl() -> Any:
    """PyOpenGL's ``OpenGL.GL`` module, or :class:`GLError` with what to install."""
    ensure_platform()
    try:
        from OpenGL import GL
    except (ImportError, OSError, AttributeError) as e:  # no libGL/libEGL: PyOpenGL fails to load
        raise GLError(f"cannot load OpenGL: {type(e).__name__}: {e}. {gl_hint()}") from None
    return GL


def gl_hint() -> str:
    """What to install (or set) when no OpenGL context can be made."""
    plat = os.environ.get("PYOPENGL_PLATFORM", "(display)")
    extra = "" if plat == "egl" else " (or set PYOPENGL_PLATFORM=egl to render without the display)"
    return (f"PYOPENGL_PLATFORM={plat}; headless rendering needs EGL and Mesa: apt-get install libegl1 libgl1 "
            f"libegl-mesa0 libgl1-mesa-dri libgbm1{extra}; see docs/renderer.md")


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
