"""The input kinds every shipped graph must run on (issue 11's matrix), as frame patterns.

* ``example``: the bundled ``example_aovs/`` (npr-comp render: camera-space normals, ids, shadow
  mattes, lights and camera in the header).
* ``blender``: the committed Blender 3.4 Cycles multilayer fixture ``tests/data/blender``
  (``ViewLayer.*`` names, world normals, Position, sky depth 1e10, no camera, no lights).
* ``arnold``: Arnold's AOV names made from the example frames: ``R,G,B,A``, ``N.X/Y/Z`` in **world
  space** (Arnold's N), ``P.X/Y/Z``, ``Z`` with the background at FLT_MAX, no id, no Cryptomatte,
  no camera matrices and no light metadata.
* ``nuke``: Nuke's ScanlineRender names made from the example frames: ``rgba`` as ``R,G,B,A``,
  ``depth.Z``, ``normals.X/Y/Z`` (world space), ``position.X/Y/Z``, the camera matrices in the
  header (worldToCamera / worldToNDC, as Nuke's Write passes them on), no id, no lights.
* ``beachball``: OpenEXR's stereo multi-part Beachball, frames 1-2 (RGBA + Z only; needs
  ``../shared``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from npr_comp.camera import world_to_camera_normals
from npr_comp.io.aovs import read_aovs
from npr_comp.io.exr import write_exr

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "example_aovs" / "shot.####.exr"
BLENDER = ROOT / "tests" / "data" / "blender" / "shot.####.exr"
SHARED = ROOT.parent / "shared" / "data"
BEACHBALL = SHARED / "openexr-images" / "Beachball" / "multipart.####.exr"
FLT_MAX = float(np.finfo(np.float32).max)


def _world_normals(img) -> np.ndarray:
    """The example's camera-space normals rotated into world space (zero stays zero)."""
    n = img.role_stack("normal", 3).astype(np.float64)
    m = np.asarray(img.meta.camera.world_to_camera, np.float64)[:3, :3]
    # camera -> world for normals of a rigid camera: the transpose of the rotation
    w = n @ m
    inv = world_to_camera_normals(w.astype(np.float32), img.meta.camera)
    assert np.allclose(inv, n, atol=1e-4)
    return w.astype(np.float32)


def write_renamed(kind: str, out_dir: Path, frames: tuple[int, ...] = (1, 2)) -> str:
    """Write the example frames under ``kind``'s naming (``"arnold"`` or ``"nuke"``); returns the pattern."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for f in frames:
        img = read_aovs(EXAMPLE, f)
        rgba = img.role_stack("beauty", 4)
        z = img["Z"].copy()
        n = _world_normals(img)
        bg = ~np.isfinite(z) | (z <= 0)
        p = np.where(bg[..., None], np.float32(0.0), img.role_stack("position", 3))  # renderers write 0 off surfaces
        planes = {c: rgba[..., i] for i, c in enumerate("RGBA")}
        types = {c: "half" for c in "RGBA"}
        attrs: dict = {}
        if kind == "arnold":
            z[bg] = FLT_MAX
            names = {"Z": z, **{f"N.{a}": n[..., i] for i, a in enumerate("XYZ")},
                     **{f"P.{a}": p[..., i] for i, a in enumerate("XYZ")}}
        elif kind == "nuke":
            z[bg] = 0.0
            names = {"depth.Z": z, **{f"normals.{a}": n[..., i] for i, a in enumerate("XYZ")},
                     **{f"position.{a}": p[..., i] for i, a in enumerate("XYZ")}}
            from npr_comp.camera import camera_attributes

            attrs = {k: v for k, v in camera_attributes(img.meta.camera).items() if k in ("worldToCamera", "worldToNDC")}
        else:
            raise ValueError(kind)
        planes.update(names)
        types.update({k: "float" for k in names})
        write_exr(out_dir / f"shot.{f:04d}.exr", planes, pixel_type=types, attributes=attrs)
    return str(out_dir / "shot.####.exr")
