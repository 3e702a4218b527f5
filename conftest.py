"""Repository-wide pytest set-up (the tests' own fixtures are in tests/conftest.py)."""

from __future__ import annotations


def _gl_loads() -> bool:
    try:
        from npr_comp.render import load_gl

        load_gl()
        return True
    except Exception:  # GLError: no libGL/libEGL on this machine
        return False


# Without OpenGL libraries (see README: libegl1 libgl1 ...), the renderer's modules cannot be
# imported for their doctests; the renderer tests skip themselves with the reason.
collect_ignore = [] if _gl_loads() else ["npr_comp/render/gl.py", "npr_comp/render/renderer.py"]
