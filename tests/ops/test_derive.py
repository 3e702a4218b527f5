"""Tests of npr_comp.ops.derive: normals and regions reconstructed from depth.

Analytic cases first (a tilted plane for every camera form, an analytic
sphere, depth steps, overlapping disks, a grazing ramp), then extremes.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from npr_comp.camera import camera_positions, look_at, orthographic_to_ndc, perspective_to_ndc, pixel_rays, view_vectors
from npr_comp.errors import ParamError
from npr_comp.image import Camera
from npr_comp.ops.derive import DEFAULT_YFOV, _position_coefficients, normals_from_depth, regions_from_depth
from npr_comp.testing import sphere_scene

pytestmark = pytest.mark.filterwarnings("error")

H, W = 48, 64
YFOV = math.radians(50.0)
# a perspective camera with a sheared NDC (x depends on v): the non-separable projection path
_SHEAR = np.array([[1.0, 0.15, 0.0, -0.075], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
CAMERAS = {
    "none-yfov": (None, YFOV),
    "default-fov": (None, None),
    "camera-yfov": (Camera(yfov=YFOV), None),
    "ndc": (Camera(world_to_camera=np.eye(4), world_to_ndc=perspective_to_ndc(YFOV, W / H)), None),
    "ndc-offset-eye": (
        Camera(world_to_camera=look_at((1, 2, 3), (1, 2, 0)),
               world_to_ndc=perspective_to_ndc(YFOV, W / H) @ look_at((1, 2, 3), (1, 2, 0))), None),
    "ndc-sheared": (Camera(world_to_camera=np.eye(4), world_to_ndc=_SHEAR @ perspective_to_ndc(YFOV, W / H)), None),
    "ortho-ndc": (Camera(world_to_camera=np.eye(4), world_to_ndc=orthographic_to_ndc(3.0, W / H),
                         projection="orthographic"), None),
    "ortho": (Camera(projection="orthographic"), None),
}


def unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def plane_depth(normal, point, camera, yfov, shape=(H, W), pixel_size=1.0):
    """Exact depth of the plane ``normal . (P - point) = 0`` seen through every pixel."""
    h, w = shape
    fov = yfov if yfov is not None else DEFAULT_YFOV
    ax, bx, ay, by = (np.zeros((1, 1)) if c is None else c for c in _position_coefficients(h, w, camera, fov, 1.0,
                                                                                         pixel_size))
    n = unit(normal)
    # n . (z a + b - p) = 0 with a = (ax, ay, -1), b = (bx, by, 0)
    num = n @ np.asarray(point, float) - (n[0] * bx + n[1] * by)
    den = n[0] * ax + n[1] * ay - n[2]
    return np.broadcast_to(num / den, shape).astype(np.float32)


def angle_deg(a, b):
    c = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    return np.degrees(np.arccos(c))


# ---------------------------------------------------------------------------
# normals: analytic cases
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(CAMERAS))
def test_position_coefficients_match_camera_positions(name):
    camera, yfov = CAMERAS[name]
    z = np.random.default_rng(1).uniform(2, 9, (H, W)).astype(np.float32)
    ref = camera_positions(z, camera, yfov=yfov if yfov is not None else DEFAULT_YFOV, pixel_size=0.05)
    ax, bx, ay, by = (0.0 if c is None else c for c in _position_coefficients(H, W, camera, yfov or DEFAULT_YFOV,
                                                                             1.0, 0.05))
    np.testing.assert_allclose(z * ax + bx, ref[..., 0], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(z * ay + by, ref[..., 1], rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("name", list(CAMERAS))
@pytest.mark.parametrize("normal", [(0.0, 0.0, 1.0), (0.5, 0.0, 1.0), (-0.3, 0.6, 1.0), (0.0, -1.0, 0.8)])
def test_tilted_plane_exact(name, normal):
    camera, yfov = CAMERAS[name]
    pixel_size = 0.05
    point = (1.0, 2.0, -6.0) if name == "ndc-offset-eye" else (0.0, 0.0, -6.0)
    z = plane_depth(normal, point, camera, yfov, pixel_size=pixel_size)
    assert np.all(z > 0)
    n = normals_from_depth(z, camera=camera, yfov=yfov, pixel_size=pixel_size)
    assert n.shape == (H, W, 3) and n.dtype == np.float32
    np.testing.assert_allclose(n, np.broadcast_to(unit(normal), n.shape), atol=1e-4)


def test_pixel_aspect():
    nrm = unit((0.4, -0.2, 1.0))
    rays = pixel_rays((H, W), None, yfov=YFOV, pixel_aspect=2.0).astype(np.float64)
    t = (nrm @ [0.0, 0.0, -5.0]) / (rays @ nrm)
    z = (-t * rays[..., 2]).astype(np.float32)
    n = normals_from_depth(z, yfov=YFOV, pixel_aspect=2.0)
    np.testing.assert_allclose(n, np.broadcast_to(nrm, n.shape), atol=1e-4)
    assert np.abs(normals_from_depth(z, yfov=YFOV) - nrm).max() > 1e-2  # the aspect matters


def test_sphere_matches_analytic_normals():
    planes, cam = sphere_scene(180, 240, spheres=(((0.3, -0.2, -5.0), 1.6, 1, (1, 1, 1)),))
    n = normals_from_depth(planes["Z"], camera=cam)
    ref = np.stack([planes["N.X"], planes["N.Y"], planes["N.Z"]], -1)
    inside = planes["id"] == 1
    interior = cv2.erode(inside.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)  # 2 px band off
    err = angle_deg(n[interior], ref[interior])
    assert err.mean() < 0.5 and err.max() < 3.0, (err.mean(), err.max())
    # rays via the yfov path give the same normals
    n2 = normals_from_depth(planes["Z"], yfov=cam.yfov)
    d = angle_deg(n2[interior], n[interior])  # the two projections round differently: ties may flip sides
    assert d.mean() < 0.01 and d.max() < 0.2
    assert np.all(n[~inside] == 0)
    assert np.allclose(np.linalg.norm(n[inside], axis=-1), 1, atol=1e-5)


def test_normals_face_the_camera():
    planes, cam = sphere_scene(120, 160, spheres=(((0.0, 0.0, -5.0), 1.5, 1, (1, 1, 1)),
                                                 ((1.6, 0.4, -7.0), 1.5, 2, (1, 1, 1))), ground=True)
    n = normals_from_depth(planes["Z"], camera=cam)
    v = view_vectors(planes["Z"].shape, cam)
    lit = np.any(n != 0, axis=-1)
    assert lit.mean() > 0.5
    assert np.all(np.sum(n * v, axis=-1)[lit] >= 0)
    # the ground plane y = -1.5 is exact: normal (0, 1, 0) wherever it has ground neighbours
    ground = cv2.erode((planes["id"] == 100).astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    np.testing.assert_allclose(n[ground], np.broadcast_to([0, 1, 0], n[ground].shape), atol=2e-4)


@pytest.mark.parametrize("vertical", [False, True])
def test_depth_step_keeps_each_side(vertical):
    """Two planes at different depths meet at a step: no smear on either side, right up to it."""
    na, nb = unit((0.4, 0.1, 1.0)), unit((-0.3, -0.2, 1.0))
    za = plane_depth(na, (0, 0, -4.0), None, YFOV)
    zb = plane_depth(nb, (0, 0, -9.0), None, YFOV)
    side = (np.arange(H)[:, None] < H // 2) if vertical else (np.arange(W)[None, :] < W // 2)
    side = np.broadcast_to(side, (H, W))
    z = np.where(side, za, zb)
    n = normals_from_depth(z, yfov=YFOV)
    np.testing.assert_allclose(n[side], np.broadcast_to(na, n[side].shape), atol=1e-4)
    np.testing.assert_allclose(n[~side], np.broadcast_to(nb, n[~side].shape), atol=1e-4)


def test_matches_naive_reference_on_a_cluttered_scene():
    """Against a direct implementation (camera_positions, np.where, np.cross): strips and shortcuts agree."""
    rng = np.random.default_rng(7)
    h, w = 150, 201  # several row strips, odd width
    planes, cam = sphere_scene(h, w, spheres=(((0.0, 0.0, -5.0), 1.5, 1, (1, 1, 1)),
                                             ((1.2, 0.6, -6.5), 1.0, 2, (1, 1, 1))), ground=True)
    z = planes["Z"].copy()
    z[rng.random((h, w)) < 0.02] = np.inf  # holes
    for camera, yfov in ((cam, None), (None, 0.9), CAMERAS["ndc-sheared"]):
        with np.errstate(invalid="ignore"):  # camera_positions: inf depth gives NaN, with a warning
            p = camera_positions(z, camera, yfov=yfov, pixel_aspect=1.0).astype(np.float64)
        valid = np.isfinite(z)

        def pick(axis):
            d = np.diff(p, axis=axis)
            ok = np.diff(valid.astype(int), axis=axis) == 0
            ok &= np.take(valid, range(1, valid.shape[axis]), axis=axis)
            cost = np.where(ok, np.abs(d[..., 2]), np.inf)
            pad = [(0, 0)] * 2
            pad[axis] = (1, 0)
            back = np.pad(cost, pad, constant_values=np.inf)
            dback = np.pad(d, pad + [(0, 0)], mode="edge")
            pad[axis] = (0, 1)
            fwd = np.pad(cost, pad, constant_values=np.inf)
            dfwd = np.pad(d, pad + [(0, 0)], mode="edge")
            use = fwd < back
            return np.where(use[..., None], dfwd, dback), np.minimum(fwd, back) < np.inf

        th, hh = pick(1)
        tv, hv = pick(0)
        ref = np.cross(tv, th)
        ok = valid & hh & hv
        ref = np.where(ok[..., None], ref / np.linalg.norm(np.where(ok[..., None], ref, 1), axis=-1, keepdims=True), 0)
        n = normals_from_depth(z, camera=camera, yfov=yfov)
        assert np.array_equal(np.any(n != 0, axis=-1), ok)
        np.testing.assert_allclose(n, ref, atol=2e-4)


def test_thread_count_does_not_change_the_result():
    planes, cam = sphere_scene(130, 90, ground=True)
    before = cv2.getNumThreads()
    try:
        cv2.setNumThreads(1)
        one = normals_from_depth(planes["Z"], camera=cam)
    finally:
        cv2.setNumThreads(before)
    assert np.array_equal(one, normals_from_depth(planes["Z"], camera=cam))


# ---------------------------------------------------------------------------
# normals: extremes
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("shape", [(1, 1), (1, 7), (7, 1)])
def test_tiny_images_are_zero(shape):
    n = normals_from_depth(np.full(shape, 3.0, np.float32))
    assert n.shape == shape + (3,) and n.dtype == np.float32 and np.all(n == 0)


def test_background_and_isolated_pixels():
    z = np.full((6, 6), np.inf, np.float32)
    z[0, 0], z[0, 1] = np.nan, -np.inf
    assert np.all(normals_from_depth(z) == 0)
    z[3, 3] = 2.0  # isolated surface pixel: no neighbours
    z[1, 1:5] = 2.0  # a one-pixel-high line: no vertical neighbours
    assert np.all(normals_from_depth(z) == 0)
    z[[0, 5], :] = 0.0  # zero and negative depths are background too
    z[2, :] = -1.0
    assert np.all(normals_from_depth(z) == 0)
    assert not np.signbit(normals_from_depth(np.full((3, 3), 2.0))).any()  # no -0.0


@pytest.mark.parametrize("scale", [1e-30, 1e-12, 1e12, 1e30, 1e36, 1e37])
def test_depth_scale_does_not_change_normals(scale):
    nrm = unit((0.5, -0.3, 1.0))
    z = plane_depth(nrm, (0, 0, -5.0), None, YFOV)
    n = normals_from_depth((z.astype(np.float64) * scale).astype(np.float32), yfov=YFOV)
    np.testing.assert_allclose(n, np.broadcast_to(nrm, n.shape), atol=1e-4)


def test_huge_depth_ratios_stay_finite():
    rng = np.random.default_rng(3)
    z = (10.0 ** rng.uniform(-15, 15, (40, 50))).astype(np.float32)  # neighbours up to 1e30 apart
    z[rng.random(z.shape) < 0.1] = np.nan
    z[rng.random(z.shape) < 0.1] = np.inf
    for camera in (None, Camera(projection="orthographic")):
        n = normals_from_depth(z, camera=camera)
        assert np.isfinite(n).all()
        length = np.linalg.norm(n, axis=-1)
        assert np.all((length == 0) | (np.abs(length - 1) < 1e-5))
        assert (length > 0).mean() > 0.6  # every pixel with surface neighbours both ways (~74 %)
    z[:20] = 1e-30  # tinier than float32 can hold once scaled by the largest depth: 0, not NaN
    n = normals_from_depth(z)
    assert np.isfinite(n).all()


def test_float16_and_integer_depth():
    z = np.tile(np.arange(10, 20, dtype=np.float64), (5, 1))
    ref = normals_from_depth(z.astype(np.float32), camera=Camera(projection="orthographic"))
    for dt in (np.float16, np.int32, np.uint16):
        np.testing.assert_allclose(normals_from_depth(z.astype(dt), camera=Camera(projection="orthographic")), ref,
                                   atol=1e-6)


def test_normals_bad_input():
    with pytest.raises(ParamError, match="2-D"):
        normals_from_depth(np.ones((2, 2, 3)))
    with pytest.raises(ParamError, match="yfov"):
        normals_from_depth(np.ones((2, 2)), yfov=4.0)
    with pytest.raises(ParamError, match="pixel_aspect"):
        normals_from_depth(np.ones((2, 2)), pixel_aspect=0.0)
    with pytest.raises(ParamError, match="pixel_size"):
        normals_from_depth(np.ones((2, 2)), pixel_size=float("nan"))


# ---------------------------------------------------------------------------
# regions
# ---------------------------------------------------------------------------
def disk(shape, centre, radius):
    r, c = np.mgrid[0 : shape[0], 0 : shape[1]]
    return (r - centre[0]) ** 2 + (c - centre[1]) ** 2 <= radius**2


def test_two_overlapping_disks():
    shape = (60, 90)
    a, b = disk(shape, (30, 32), 15), disk(shape, (28, 55), 16)  # b is taller: its first pixel comes first
    z = np.full(shape, np.inf, np.float32)
    z[b] = 6.0
    z[a] = 3.0  # a in front
    r = regions_from_depth(z)
    assert r.dtype == np.float32
    np.testing.assert_array_equal(r == 0, ~(a | b))
    np.testing.assert_array_equal(r == 1, b & ~a)
    np.testing.assert_array_equal(r == 2, a)


def test_overlapping_spheres_match_their_ids():
    planes, _ = sphere_scene(120, 160, spheres=(((0.0, 0.0, -5.0), 1.5, 1, (1, 1, 1)),
                                               ((1.6, 0.4, -8.0), 1.8, 2, (1, 1, 1))))
    r = regions_from_depth(planes["Z"])
    ids = planes["id"]
    assert set(np.unique(r).tolist()) == {0.0, 1.0, 2.0}
    np.testing.assert_array_equal(r == 0, ids == 0)
    # each region is one sphere, up to a few pixels at the silhouette
    for k in (1.0, 2.0):
        sphere = np.bincount(ids[r == k].astype(int)).argmax()
        assert np.count_nonzero((r == k) != (ids == sphere)) <= 0.002 * r.size


def test_tilted_ramp_stays_one_region():
    """Depth from 1 to 400 across the image (a floor to the horizon): steps are relative to neighbours."""
    z = np.broadcast_to(np.geomspace(1.0, 400.0, 200, dtype=np.float32)[:, None], (200, 50))
    r = regions_from_depth(z)
    assert np.all(r == 1)
    # a single 3 % step does split at a 2 % threshold, not at 5 %
    steps = np.where(np.arange(200)[:, None] < 100, 10.0, 10.3).astype(np.float32) * np.ones((1, 50), np.float32)
    assert np.unique(regions_from_depth(steps, threshold=0.02)).tolist() == [1.0, 2.0]
    assert np.unique(regions_from_depth(steps, threshold=0.05)).tolist() == [1.0]


def test_alpha_only_and_alpha_masking():
    alpha = np.zeros((20, 30), np.float32)
    alpha[2:6, 20:25] = 1.0  # first in raster order
    alpha[10:15, 3:9] = 0.6
    alpha[12, 3] = np.nan  # NaN coverage is background
    r = regions_from_depth(None, alpha)
    assert r[3, 21] == 1 and r[11, 4] == 2 and r[12, 3] == 0 and r[0, 0] == 0
    assert np.unique(r).tolist() == [0.0, 1.0, 2.0]
    z = np.full((20, 30), 5.0, np.float32)
    np.testing.assert_array_equal(regions_from_depth(z, alpha), r)  # alpha cuts a continuous depth plane
    alpha[alpha == 0.6] = 0.4
    assert np.unique(regions_from_depth(None, alpha)).tolist() == [0.0, 1.0]


@pytest.mark.parametrize("depth", [None, "plane"])
def test_all_background(depth):
    alpha = np.zeros((5, 4), np.float32)
    z = None if depth is None else np.full((5, 4), np.inf, np.float32)
    assert np.all(regions_from_depth(z, alpha) == 0)
    if z is not None:
        z[0, 0], z[1, 1], z[2, 2] = np.nan, 0.0, -3.0
        assert np.all(regions_from_depth(z) == 0)


def test_one_pixel_images():
    assert regions_from_depth(np.float32([[2.0]])).tolist() == [[1.0]]
    assert regions_from_depth(np.float32([[np.inf]])).tolist() == [[0.0]]
    assert regions_from_depth(None, np.float32([[1.0]])).tolist() == [[1.0]]
    assert regions_from_depth(np.float32([[2, 2, 9, 9, np.inf, 9]]), min_pixels=0).tolist() == [[1, 1, 2, 2, 0, 3]]


def test_small_regions_merge_into_a_neighbour():
    z = np.full((30, 30), 10.0, np.float32)
    z[5:8, 5:8] = 2.0  # 9 pixels in front of the wall
    z[20:22, 20:22] = np.inf
    z[25, 25] = np.inf
    assert np.unique(regions_from_depth(z, min_pixels=0)).tolist() == [0.0, 1.0, 2.0]
    merged = regions_from_depth(z, min_pixels=16)
    assert np.unique(merged).tolist() == [0.0, 1.0] and merged[6, 6] == 1
    # an isolated small object (no foreground neighbour) has nothing to merge into: kept
    iso = np.full((30, 30), np.inf, np.float32)
    iso[:, :10] = 10.0
    iso[20:22, 20:22] = 3.0
    assert np.unique(regions_from_depth(iso, min_pixels=16)).tolist() == [0.0, 1.0, 2.0]


def test_far_slivers_are_labelled():
    """A one-pixel far column between two near slabs: every foreground pixel gets an id."""
    z = np.full((20, 21), 2.0, np.float32)
    z[:, 10] = 20.0
    r0 = regions_from_depth(z, min_pixels=0)
    assert np.unique(r0).tolist() == [1.0, 2.0, 3.0]
    assert np.all(r0[:, 10] == 2) and np.all(r0[:, :10] == 1) and np.all(r0[:, 11:] == 3)
    assert np.unique(regions_from_depth(z, min_pixels=25)).tolist() == [1.0, 2.0]


def test_noise_gives_a_consistent_labelling():
    rng = np.random.default_rng(5)
    z = (10.0 ** rng.uniform(0, 3, (80, 90))).astype(np.float32)
    z[rng.random(z.shape) < 0.2] = np.inf
    r = regions_from_depth(z, min_pixels=4)
    fg = np.isfinite(z)
    assert np.all((r > 0) == fg) and np.all(r == np.round(r))
    ids = np.unique(r[r > 0])
    np.testing.assert_array_equal(ids, np.arange(1, len(ids) + 1))
    # raster order of first pixels
    flat = r.ravel()
    firsts = [np.flatnonzero(flat == k)[0] for k in ids]
    assert firsts == sorted(firsts)
    # every region is 4-connected
    for k in ids:
        assert cv2.connectedComponents((r == k).astype(np.uint8), connectivity=4)[0] == 2


@pytest.mark.parametrize("scale", [1e-20, 1e-3, 1e6, 1e30])
def test_regions_are_scale_invariant(scale):
    planes, _ = sphere_scene(60, 80, spheres=(((0.0, 0.0, -5.0), 1.5, 1, (1, 1, 1)),
                                             ((1.6, 0.4, -8.0), 1.8, 2, (1, 1, 1))), ground=True)
    ref = regions_from_depth(planes["Z"])
    got = regions_from_depth((planes["Z"].astype(np.float64) * scale).astype(np.float32))
    assert np.count_nonzero(got != ref) <= 2  # float32 rounding of the scaled depths at the threshold


def test_regions_float16_input():
    z = np.full((8, 8), 4.0, np.float16)
    z[2:6, 2:6] = 1.0
    assert np.unique(regions_from_depth(z, min_pixels=0)).tolist() == [1.0, 2.0]


def test_regions_bad_input():
    with pytest.raises(ParamError, match="depth plane, an alpha plane"):
        regions_from_depth(None)
    with pytest.raises(ParamError, match="same shape"):
        regions_from_depth(np.ones((2, 3)), np.ones((3, 2)))
    with pytest.raises(ParamError, match="threshold"):
        regions_from_depth(np.ones((2, 2)), threshold=0.0)
    with pytest.raises(ParamError, match="min_pixels"):
        regions_from_depth(np.ones((2, 2)), min_pixels=-1)
    with pytest.raises(ParamError, match="2-D"):
        regions_from_depth(np.ones(4))


def test_beachball(shared_data):
    """OpenEXR's Beachball has only RGBA + Z: derive both AOVs from its depth."""
    from npr_comp.io.aovs import read_aovs
    from npr_comp.ops.depth import canonical_depth

    img = read_aovs(str(shared_data / "Beachball" / "multipart.0001.exr"), roles=["depth"])
    z = canonical_depth(np.asarray(img.role_plane("depth"), np.float32))
    n = normals_from_depth(z, camera=img.meta.camera, pixel_aspect=img.meta.pixel_aspect)
    fg = np.isfinite(z)
    assert np.isfinite(n).all() and np.all(n[~fg] == 0)
    assert (np.abs(np.linalg.norm(n[fg], axis=-1) - 1) < 1e-5).mean() > 0.99
    r = regions_from_depth(z)
    assert np.array_equal(r > 0, fg) and r.max() >= 1
