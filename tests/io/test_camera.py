"""Tests of npr_comp.camera: header matrices, NDC, pixel rays, positions, normals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from npr_comp.camera import (
    camera_attributes,
    camera_from_attributes,
    camera_positions,
    look_at,
    orthographic_to_ndc,
    perspective_to_ndc,
    pixel_rays,
    view_vectors,
    world_to_camera_normals,
    world_to_pixel,
)
from npr_comp.errors import InputError, ParamError
from npr_comp.image import Camera
from npr_comp.io.exr import probe_exr, write_exr

H, W = 60, 80
YFOV = math.radians(50.0)
EYE = np.array([3.0, 2.0, 6.0])
TARGET = np.array([0.0, 0.5, 0.0])


def _camera(h=H, w=W, yfov=YFOV, eye=EYE, target=TARGET):
    c = look_at(eye, target)
    n = perspective_to_ndc(yfov, w / h, 0.1, 100.0) @ c
    return Camera(world_to_camera=c, world_to_ndc=n, near=0.1, far=100.0, yfov=yfov)


def test_look_at_is_rigid_and_looks_down_minus_z():
    c = look_at(EYE, TARGET)
    r = c[:3, :3]
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(c @ np.r_[EYE, 1], [0, 0, 0, 1], atol=1e-12)
    t = c @ np.r_[TARGET, 1]
    assert t[0] == pytest.approx(0) and t[1] == pytest.approx(0) and t[2] == pytest.approx(-np.linalg.norm(EYE - TARGET))
    up = c @ np.r_[TARGET + [0, 1, 0], 1]
    assert up[1] > 0  # world up is image up
    with pytest.raises(ParamError):
        look_at((0, 0, 0), (0, 0, 0))
    with pytest.raises(ParamError):
        look_at((0, 0, 0), (0, 1, 0), up=(0, 1, 0))


def test_project_known_points():
    cam = _camera()
    d = np.linalg.norm(EYE - TARGET)
    c2w = np.linalg.inv(cam.world_to_camera)
    t = math.tan(YFOV / 2)
    pts_cam = np.array([[0, 0, -d], [0, t * d, -d], [t * d * W / H, 0, -d], [-t * d * W / H, -t * d, -d]])
    pts = (c2w @ np.c_[pts_cam, np.ones(4)].T).T[:, :3]
    px = world_to_pixel(pts, cam, (H, W))
    np.testing.assert_allclose(
        px,
        [[(W - 1) / 2, (H - 1) / 2], [(W - 1) / 2, -0.5], [W - 0.5, (H - 1) / 2], [-0.5, H - 0.5]],
        atol=1e-9,
    )
    behind = world_to_pixel(np.array([2 * EYE - TARGET]), cam, (H, W))
    assert np.isnan(behind).all()
    # yfov form gives the same projection
    px2 = world_to_pixel(pts, Camera(world_to_camera=cam.world_to_camera, yfov=YFOV), (H, W))
    np.testing.assert_allclose(px2, px, atol=1e-9)
    with pytest.raises(InputError):
        world_to_pixel(pts, Camera(), (H, W))


def test_pixel_rays_centre_and_corner_analytic():
    h, w = 41, 61  # odd: a pixel sits exactly on the axis
    rays = pixel_rays((h, w), None, yfov=YFOV)
    assert rays.shape == (h, w, 3) and rays.dtype == np.float32
    np.testing.assert_allclose(rays[h // 2, w // 2], [0, 0, -1], atol=1e-7)
    np.testing.assert_allclose(np.linalg.norm(rays, axis=-1), 1, atol=1e-6)
    t = math.tan(YFOV / 2)
    x = (2 * 0.5 / w - 1) * t * w / h  # left column centre
    y = (1 - 2 * 0.5 / h) * t  # top row centre
    expected = np.array([x, y, -1]) / math.sqrt(x * x + y * y + 1)
    np.testing.assert_allclose(rays[0, 0], expected, atol=1e-7)
    # one pixel: its centre is the axis
    np.testing.assert_allclose(pixel_rays((1, 1), None, yfov=YFOV)[0, 0], [0, 0, -1], atol=1e-7)
    # the angle between the top and bottom rows' centre rays tends to the fov
    tall = pixel_rays((2000, 1), None, yfov=YFOV)
    angle = math.acos(float(np.dot(tall[0, 0], tall[-1, 0])))
    assert angle == pytest.approx(YFOV * (1999 / 2000), rel=1e-3)


def test_pixel_rays_from_ndc_match_fov_form():
    cam = _camera()
    from_ndc = pixel_rays((H, W), cam)
    from_fov = pixel_rays((H, W), Camera(yfov=YFOV))
    np.testing.assert_allclose(from_ndc, from_fov, atol=1e-6)
    np.testing.assert_allclose(view_vectors((H, W), cam), -from_ndc, atol=0)


def test_pixel_rays_pixel_aspect():
    rays = pixel_rays((10, 10), None, yfov=YFOV, pixel_aspect=2.0)
    t = math.tan(YFOV / 2)
    x = (2 * 9.5 / 10 - 1) * t * 2.0
    assert rays[5, 9, 0] / -rays[5, 9, 2] == pytest.approx(x, rel=1e-6)


def test_orthographic_and_default_rays():
    ortho = Camera(world_to_camera=np.eye(4), world_to_ndc=orthographic_to_ndc(2.0, W / H), projection="orthographic")
    for cam in (ortho, None):
        r = pixel_rays((H, W), cam)
        assert np.all(r == np.array([0, 0, -1], np.float32))
        v = view_vectors((H, W), cam)
        assert np.all(v == np.array([0, 0, 1], np.float32))
    with pytest.raises(ParamError, match="yfov"):
        pixel_rays((2, 2), None, yfov=4.0)
    with pytest.raises(ParamError):
        pixel_rays((0, 2), None)


def test_camera_positions_reproject_to_pixel_centres():
    cam = _camera()
    depth = np.random.default_rng(0).uniform(1, 20, size=(H, W))
    depth[0, 0] = np.inf
    p_cam = camera_positions(depth, cam)
    assert p_cam.shape == (H, W, 3) and p_cam.dtype == np.float32
    p_cam = p_cam.astype(np.float64)
    np.testing.assert_allclose(p_cam[..., 2][1:], -depth[1:], rtol=1e-6)
    assert np.isnan(p_cam[0, 0]).all()
    world = (np.linalg.inv(cam.world_to_camera) @ np.c_[p_cam.reshape(-1, 3), np.ones(H * W)].T).T[:, :3]
    px = world_to_pixel(world, cam, (H, W)).reshape(H, W, 2)
    cols, rows = np.meshgrid(np.arange(W), np.arange(H))
    np.testing.assert_allclose(px[..., 0].ravel()[1:], cols.ravel()[1:], atol=1e-3)
    np.testing.assert_allclose(px[..., 1].ravel()[1:], rows.ravel()[1:], atol=1e-3)
    # the fov form agrees with the matrix form
    p2 = camera_positions(depth, Camera(yfov=YFOV))
    np.testing.assert_allclose(p2[1:], p_cam[1:], rtol=1e-5, atol=1e-5)


def test_camera_positions_orthographic():
    ortho = Camera(world_to_camera=np.eye(4), world_to_ndc=orthographic_to_ndc(2.0, 2.0), projection="orthographic")
    p = camera_positions(np.full((2, 4), 5.0), ortho)
    np.testing.assert_allclose(p[0, 0], [-1.5, 0.5, -5], atol=1e-6)  # view 4 x 2 world units, 1 per pixel
    np.testing.assert_allclose(p[1, 3], [1.5, -0.5, -5], atol=1e-6)
    q = camera_positions(np.full((2, 4), 5.0), None, pixel_size=0.5)
    np.testing.assert_allclose(q[0, 0], [-0.75, 0.25, -5], atol=1e-6)


def test_attribute_round_trip_through_exr(tmp_path):
    cam = _camera()
    p = tmp_path / "cam.exr"
    write_exr(p, {"Z": np.ones((H, W))}, attributes=camera_attributes(cam))
    attrs = probe_exr(p).parts[0].attributes
    w2c = attrs["worldToCamera"]
    # OpenEXR convention: row vectors, +z forward: the target is in front at +distance
    t = np.r_[TARGET, 1] @ w2c
    assert t[2] == pytest.approx(np.linalg.norm(EYE - TARGET), rel=1e-5)
    assert w2c[:3, 3].tolist() == [0, 0, 0]  # translation in the last row
    back = camera_from_attributes(attrs)
    np.testing.assert_allclose(back.world_to_camera, cam.world_to_camera, atol=1e-5)
    np.testing.assert_allclose(back.world_to_ndc, cam.world_to_ndc, rtol=1e-5, atol=1e-5)
    assert back.near == pytest.approx(0.1) and back.far == pytest.approx(100.0)
    assert back.yfov == pytest.approx(YFOV) and back.projection == "perspective"
    # the NDC convention: the target lands in the middle, (0,0)/(1,1) are the window corners
    q = np.r_[TARGET, 1] @ attrs["worldToNDC"]
    assert (q[:2] / q[3]).tolist() == pytest.approx([0.5, 0.5], abs=1e-6)


def test_yfov_derived_from_world_to_ndc():
    cam = _camera()
    attrs = camera_attributes(Camera(world_to_camera=cam.world_to_camera, world_to_ndc=cam.world_to_ndc))
    back = camera_from_attributes(attrs)
    assert back.yfov == pytest.approx(YFOV, rel=1e-5)
    only_ndc = camera_from_attributes({"worldToNDC": attrs["worldToNDC"]})
    assert only_ndc.world_to_camera is None and only_ndc.yfov == pytest.approx(YFOV, rel=1e-5)


def test_minus_z_forward_world_to_camera_is_recognised():
    cam = _camera()
    attrs = camera_attributes(cam)
    attrs["worldToCamera"] = cam.world_to_camera.T.astype(np.float32)  # written without the z flip
    back = camera_from_attributes(attrs)
    np.testing.assert_allclose(back.world_to_camera, cam.world_to_camera, atol=1e-5)


def test_column_convention_world_to_camera_is_recognised():
    cam = _camera()
    attrs = camera_attributes(cam)
    attrs["worldToCamera"] = attrs["worldToCamera"].T.copy()  # translation in the last column
    back = camera_from_attributes(attrs)
    np.testing.assert_allclose(back.world_to_camera, cam.world_to_camera, atol=1e-5)


def test_gl_style_ndc_is_converted():
    c = look_at(EYE, TARGET)
    f = 1 / math.tan(YFOV / 2)
    gl = np.array([[f * H / W, 0, 0, 0], [0, f, 0, 0], [0, 0, -1.002, -0.2002], [0, 0, -1, 0]])
    cam_gl = Camera(world_to_camera=c, world_to_ndc=gl @ c, yfov=YFOV)
    np.testing.assert_allclose(pixel_rays((H, W), cam_gl), pixel_rays((H, W), Camera(yfov=YFOV)), atol=1e-6)
    back = camera_from_attributes(camera_attributes(cam_gl))
    np.testing.assert_allclose(back.world_to_ndc, _camera().world_to_ndc, atol=1e-4)


def test_orthographic_detected_from_ndc():
    n = orthographic_to_ndc(2.0, 1.0)
    back = camera_from_attributes(camera_attributes(Camera(world_to_camera=np.eye(4), world_to_ndc=n, projection="orthographic")))
    assert back.projection == "orthographic"
    attrs = camera_attributes(Camera(world_to_camera=np.eye(4), world_to_ndc=n))
    del attrs["npr:projection"]
    assert camera_from_attributes(attrs).projection == "orthographic"
    assert camera_from_attributes(attrs).yfov is None


def test_camera_from_attributes_ignores_junk():
    assert camera_from_attributes({}) is None
    cam = camera_from_attributes({"worldToCamera": "nonsense", "npr:yfov": "x", "npr:near": 0.5, "npr:projection": "fisheye"})
    assert cam.world_to_camera is None and cam.yfov is None and cam.near == 0.5 and cam.projection == "perspective"
    nan = np.full((4, 4), np.nan)
    assert camera_from_attributes({"worldToCamera": nan, "npr:far": 9}).world_to_camera is None


def test_world_to_camera_normals():
    cam = _camera()
    n_cam = np.random.default_rng(3).normal(size=(5, 7, 3))
    n_cam /= np.linalg.norm(n_cam, axis=-1, keepdims=True)
    r = cam.world_to_camera[:3, :3]
    n_world = n_cam @ r  # inverse rotation: r.T @ n
    n_world[0, 0] = 0
    n_world[0, 1] = np.nan
    n_world[1] *= 3.0  # not unit: renormalised
    out = world_to_camera_normals(n_world, cam)
    assert out.dtype == np.float32 and out.shape == (5, 7, 3)
    np.testing.assert_allclose(out[2:], n_cam[2:], atol=1e-6)
    np.testing.assert_allclose(out[1], n_cam[1], atol=1e-6)
    assert np.all(out[0, 0] == 0) and np.all(out[0, 1] == 0)
    with pytest.raises(InputError, match="worldToCamera"):
        world_to_camera_normals(n_world, Camera(yfov=1.0))
    with pytest.raises(InputError):
        world_to_camera_normals(n_world, None)
