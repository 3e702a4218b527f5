"""Analytic AOVs for tests and benchmarks: ray-cast spheres over a ground plane.

Exact by construction (no renderer): depth along the view axis, camera-space
unit normals, integer ids, a shadow matte for a directional light and a
Lambert beauty. Camera: orthographic or perspective looking down -z.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .image import Camera

__all__ = ["SphereSpec", "sphere_scene", "write_sphere_sequence"]

SphereSpec = tuple[tuple[float, float, float], float, int, tuple[float, float, float]]
"""(centre in camera space, radius, id, albedo)."""


def _look_matrices(h: int, w: int, yfov: float, near: float, far: float) -> Camera:
    from .camera import perspective_to_ndc

    return Camera(world_to_camera=np.eye(4), world_to_ndc=perspective_to_ndc(yfov, w / h, near, far) @ np.eye(4),
                  near=near, far=far, yfov=yfov)


def sphere_scene(
    h: int,
    w: int,
    *,
    spheres: Sequence[SphereSpec] = (((0.0, 0.0, -5.0), 1.5, 1, (0.8, 0.3, 0.2)),),
    yfov: float = np.radians(40.0),
    light: Sequence[float] = (0.4, 0.6, 0.7),
    ground: bool = False,
    background_depth: float = np.inf,
) -> tuple[dict[str, np.ndarray], Camera]:
    """AOV planes of spheres (camera space: camera at the origin looking down -z).

    Parameters
    ----------
    h, w : int
        Image size.
    spheres : sequence
        ``(centre, radius, id, albedo)`` per sphere, camera space.
    yfov : float
        Vertical field of view, radians.
    light : sequence of 3 float
        Direction *towards* the light, camera space.
    ground : bool
        Add a ground plane ``y = -1.5`` (id 100) receiving shadows.
    background_depth : float
        Depth written where no surface is hit.

    Returns
    -------
    planes : dict of str to ndarray
        ``R,G,B,A, Z, N.X,N.Y,N.Z, id, shadow.sun`` as ``(H, W)`` float32.
    camera : Camera
        The camera (``world_to_camera`` identity).
    """
    cam = _look_matrices(h, w, yfov, 0.1, 1000.0)
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    t = np.tan(yfov / 2)
    dx = (2 * (xs + 0.5) / w - 1) * t * w / h
    dy = (1 - 2 * (ys + 0.5) / h) * t
    d = np.stack([dx, dy, -np.ones_like(dx)], -1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    best = np.full((h, w), np.inf)
    normal = np.zeros((h, w, 3))
    ids = np.zeros((h, w))
    albedo = np.zeros((h, w, 3))
    objs = list(spheres)
    for c, r, oid, alb in objs:
        c = np.asarray(c, float)
        b = d @ c
        disc = b * b - (c @ c - r * r)
        hit = disc >= 0
        tt = np.where(hit, b - np.sqrt(np.maximum(disc, 0)), np.inf)
        closer = hit & (tt > 0) & (tt < best)
        best = np.where(closer, tt, best)
        with np.errstate(invalid="ignore"):  # misses are inf; they are masked out by `closer`
            p = d * tt[..., None]
            n = (p - c) / r
        normal = np.where(closer[..., None], n, normal)
        ids = np.where(closer, oid, ids)
        albedo = np.where(closer[..., None], alb, albedo)
    if ground:
        with np.errstate(divide="ignore", invalid="ignore"):
            tg = np.where(d[..., 1] < 0, -1.5 / d[..., 1], np.inf)
        closer = (tg > 0) & (tg < best) & (tg < 60)
        best = np.where(closer, tg, best)
        normal = np.where(closer[..., None], (0.0, 1.0, 0.0), normal)
        ids = np.where(closer, 100, ids)
        albedo = np.where(closer[..., None], (0.7, 0.7, 0.65), albedo)
    hitany = np.isfinite(best)
    pos = d * np.where(hitany, best, 0)[..., None]
    L = np.asarray(light, float)
    L /= np.linalg.norm(L)
    # shadow rays towards the light
    lit = np.ones((h, w), bool)
    for c, r, _, _ in objs:
        c = np.asarray(c, float)
        oc = pos - c
        b = oc @ L
        cc = np.einsum("hwc,hwc->hw", oc, oc) - r * r
        disc = b * b - cc
        tt = -b + np.sqrt(np.maximum(disc, 0))
        lit &= ~((disc > 0) & (tt > 1e-4) & (cc > 1e-6))
    ndl = np.clip(normal @ L, 0, None)
    shade = albedo * (0.15 + 0.85 * (ndl * lit)[..., None])
    z = np.where(hitany, best * -d[..., 2], background_depth)
    planes = {
        "R": np.where(hitany, shade[..., 0], 0),
        "G": np.where(hitany, shade[..., 1], 0),
        "B": np.where(hitany, shade[..., 2], 0),
        "A": hitany.astype(float),
        "Z": z,
        "N.X": normal[..., 0],
        "N.Y": normal[..., 1],
        "N.Z": normal[..., 2],
        "id": ids,
        "shadow.sun": np.where(hitany, lit, 1).astype(float),
    }
    return {k: np.ascontiguousarray(v, np.float32) for k, v in planes.items()}, cam


def write_sphere_sequence(folder: str | Path, frames: Sequence[int], h: int = 90, w: int = 160, *,
                          name: str = "shot", pixel_type: str = "float", ground: bool = True) -> str:
    """Write ``folder/name.####.exr`` with a sphere moving right, one frame each; returns the pattern."""
    from .camera import camera_attributes
    from .io.exr import write_exr

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for f in frames:
        planes, cam = sphere_scene(
            h, w, ground=ground,
            spheres=[((-1.0 + 0.25 * f, 0.0, -6.0), 1.4, 1, (0.9, 0.35, 0.2)),
                     ((1.8, -0.6, -8.0), 0.9, 2, (0.2, 0.5, 0.9))],
        )
        attrs = dict(camera_attributes(cam))
        attrs["npr:normalSpace"] = "camera"
        write_exr(folder / f"{name}.{f:04d}.exr", planes, pixel_type=pixel_type, attributes=attrs)
    return str(folder / f"{name}.####.exr")
