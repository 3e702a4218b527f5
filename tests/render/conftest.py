"""Scene builders for the renderer tests (small images: every test renders in well under a second)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest


def sphere_doc(*, distance: float = 4.0, radius: float = 1.0, oid: int = 7, projection: str = "perspective",
               lights: list | None = None) -> dict[str, Any]:
    """A sphere at the origin, the camera on +z looking at it."""
    cam: dict[str, Any] = {"type": projection, "position": [0, 0, distance], "look_at": [0, 0, 0]}
    if projection == "perspective":
        cam["yfov"] = 40
    else:
        cam["ymag"] = 1.5
    doc: dict[str, Any] = {"version": 1, "camera": cam,
                           "objects": [{"name": "ball", "id": oid, "primitive": {"type": "sphere", "radius": radius}}]}
    if lights is not None:
        doc["lights"] = lights
    return doc


def shadow_doc(direction, *, map_size: int | None = None, bias: float | None = None) -> dict[str, Any]:
    """A unit sphere 2 units above a ground plane, one directional light ``key``."""
    doc: dict[str, Any] = {
        "version": 1,
        "camera": {"yfov": 45, "position": [0, 6, 6], "look_at": [0, 0, 0]},
        "lights": [{"name": "key", "type": "directional", "direction": list(direction)}],
        "objects": [
            {"name": "ball", "id": 1, "primitive": {"type": "sphere", "radius": 1}, "transform": {"translate": [0, 2, 0]}},
            {"name": "ground", "id": 2, "class": "background", "primitive": {"type": "plane", "size": 12}},
        ],
    }
    sh = {}
    if map_size is not None:
        sh["map_size"] = map_size
    if bias is not None:
        sh["bias"] = bias
    if sh:
        doc["shadow"] = sh
    return doc


def stack(res, names) -> np.ndarray:
    return np.stack([res[n] for n in names], axis=-1).astype(np.float64)


def light_dir(deg_from_vertical: float) -> list[float]:
    a = math.radians(deg_from_vertical)
    return [math.sin(a), -math.cos(a), 0.3 * math.sin(a)]


@pytest.fixture
def scene_file(tmp_path):
    """Write a scene document to ``tmp_path/scene.json`` and return its path."""
    import json

    def make(doc: dict[str, Any], name: str = "scene.json"):
        p = tmp_path / name
        p.write_text(json.dumps(doc))
        return p

    return make


class _Helpers:
    sphere_doc = staticmethod(sphere_doc)
    shadow_doc = staticmethod(shadow_doc)
    stack = staticmethod(stack)
    light_dir = staticmethod(light_dir)


@pytest.fixture
def h() -> type[_Helpers]:
    """The scene builders above (test modules cannot import conftest under --import-mode=importlib)."""
    return _Helpers


_GL_PROBLEM: list[str | None] = []


def _gl_problem() -> str | None:
    """Why no OpenGL context can be made here (None: it can); probed once."""
    if not _GL_PROBLEM:
        try:
            from npr_comp.render.renderer import default_renderer

            default_renderer().ctx
            _GL_PROBLEM.append(None)
        except Exception as e:  # GLError, or anything pyrender raises without EGL
            _GL_PROBLEM.append(" ".join(str(e).split())[:300])
    return _GL_PROBLEM[0]


@pytest.fixture(autouse=True)
def _needs_gl(request):
    """Renderer tests skip, saying why, on a machine without EGL/Mesa (scene parsing still runs)."""
    if request.path.name == "test_scene.py":
        return
    problem = _gl_problem()
    if problem:
        pytest.skip(f"no OpenGL context on this machine: {problem}")
