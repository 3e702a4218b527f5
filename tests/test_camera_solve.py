"""camera_from_positions: a pinhole camera solved from a world-space position pass."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from npr_comp.camera import (
    camera_attributes,
    camera_from_attributes,
    camera_positions,
    look_at,
    perspective_to_ndc,
    pixel_rays,
    view_vectors,
    world_to_pixel,
)
from npr_comp.camera_solve import CameraFit, camera_from_positions
from npr_comp.errors import ParamError
from npr_comp.image import Camera

DATA = Path(__file__).resolve().parent / "data" / "blender"
SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "blender"


@pytest.fixture(autouse=True)
def _warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
def make_camera(shape, eye=(3.0, -8.0, 2.5), target=(0.0, 0.0, 0.6), yfov=0.7, pixel_aspect=1.0, up=(0, 0, 1)):
    h, w = shape
    w2c = look_at(eye, target, up=up)
    return Camera(world_to_camera=w2c, world_to_ndc=perspective_to_ndc(yfov, w * pixel_aspect / h) @ w2c, yfov=yfov)


def world_rays(shape, cam):
    """Eye and unit world-space ray directions through each pixel centre."""
    c2w = np.linalg.inv(cam.world_to_camera)
    d = pixel_rays(shape, cam).astype(np.float64) @ c2w[:3, :3].T
    return c2w[:3, 3], d / np.linalg.norm(d, axis=-1, keepdims=True)


def raycast(shape, cam, *, plane=True, spheres=(((-1.5, 0.5, 1.0), 1.0), ((1.5, 1.0, 0.7), 0.7))):
    """Position pass of a ground plane z = 0 (20 x 20) and spheres; sky (0, 0, 0)."""
    eye, d = world_rays(shape, cam)
    t = np.full(shape, np.inf)
    if plane:
        with np.errstate(divide="ignore", invalid="ignore"):
            tp = -eye[2] / d[..., 2]
        hit = (tp > 0) & (np.abs(eye[0] + tp * d[..., 0]) < 10) & (np.abs(eye[1] + tp * d[..., 1]) < 10)
        t[hit] = tp[hit]
    for centre, r in spheres:
        oc = eye - np.asarray(centre)
        b = d @ oc
        disc = b * b - (oc @ oc - r * r)
        ts = -b - np.sqrt(np.maximum(disc, 0.0))
        hit = (disc > 0) & (ts > 0) & (ts < t)
        t[hit] = ts[hit]
    p = eye + d * np.where(np.isfinite(t), t, 0.0)[..., None]
    p[~np.isfinite(t)] = 0.0
    return p.astype(np.float32)


def bumpy(shape, cam):
    """Every pixel valid: a smooth non-planar surface at distance 4..8 along the rays."""
    eye, d = world_rays(shape, cam)
    rr, cc = np.mgrid[0 : shape[0], 0 : shape[1]]
    dist = 6.0 + 2.0 * np.sin(rr / (shape[0] / 9.0)) * np.cos(cc / (shape[1] / 7.0))
    return (eye + d * dist[..., None]).astype(np.float32)


def eye_of(cam):
    return np.linalg.inv(cam.world_to_camera)[:3, 3]


def centre_errors(fit_cam, pos, valid):
    """Distances (pixels) between the projected positions and their pixel centres."""
    h, w = valid.shape
    rr, cc = np.nonzero(valid)
    uv = world_to_pixel(pos[rr, cc], fit_cam, (h, w))
    return np.hypot(uv[:, 0] - cc, uv[:, 1] - rr)


def assert_rigid(cam):
    m = cam.world_to_camera
    r = m[:3, :3]
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_array_equal(m[3], [0, 0, 0, 1])
    assert cam.projection == "perspective" and cam.near is None and cam.far is None


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0], [0, 0, 1]])


def read_exr(path):
    openexr = pytest.importorskip("OpenEXR")
    ch = openexr.File(str(path), separate_channels=True).parts[0].channels
    pos = np.stack([ch[f"ViewLayer.Position.{c}"].pixels for c in "XYZ"], axis=-1).astype(np.float32)
    return pos, np.asarray(ch["ViewLayer.Depth.Z"].pixels, dtype=np.float64)


# ---------------------------------------------------------------------------
# synthetic
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("shape", [(90, 160), (120, 90), (180, 320)])
def test_synthetic_raycast_scene(shape):
    cam = make_camera(shape)
    pos = raycast(shape, cam)
    valid = np.any(pos != 0, axis=-1)
    fit = camera_from_positions(pos)
    assert isinstance(fit, CameraFit)
    assert fit.rms_px < 1e-3 and fit.max_px < 1e-2
    assert fit.samples == min(20000, fit.samples) and fit.samples > 1000
    assert fit.source.startswith("position pass (DLT")
    assert_rigid(fit.camera)
    assert fit.camera.yfov == pytest.approx(0.7, abs=1e-6)
    np.testing.assert_allclose(eye_of(fit.camera), eye_of(cam), atol=1e-4)
    np.testing.assert_allclose(fit.camera.world_to_camera, cam.world_to_camera, atol=1e-5)
    # world_to_ndc in the same scale as perspective_to_ndc's (w = depth), NDC z row included
    np.testing.assert_allclose(fit.camera.world_to_ndc, cam.world_to_ndc, atol=1e-5)
    # every valid pixel (not only the sampled ones) reprojects onto its centre
    assert centre_errors(fit.camera, pos, valid).max() < 1e-3


def test_synthetic_camera_helpers_agree():
    shape = (90, 160)
    cam = make_camera(shape, eye=(-5.0, -6.0, 4.0), target=(0.5, 0.0, 0.0), yfov=0.9)
    pos = raycast(shape, cam)
    fit = camera_from_positions(pos)
    assert fit is not None
    np.testing.assert_allclose(pixel_rays(shape, fit.camera), pixel_rays(shape, cam), atol=1e-5)
    np.testing.assert_allclose(view_vectors(shape, fit.camera), view_vectors(shape, cam), atol=1e-5)
    # planar depth -> camera-space positions == world_to_camera @ Position
    valid = np.any(pos != 0, axis=-1)
    p_cam = (np.c_[pos.reshape(-1, 3), np.ones(pos.shape[0] * pos.shape[1])] @ cam.world_to_camera.T)[:, :3]
    p_cam = p_cam.reshape(*shape, 3)
    depth = np.where(valid, -p_cam[..., 2], np.inf)
    got = camera_positions(depth, fit.camera)
    np.testing.assert_allclose(got[valid], p_cam[valid], atol=1e-4)
    assert np.isnan(got[~valid]).all()
    # the yfov-only form (no world_to_ndc) gives the same pixels for a centred lens
    only_fov = Camera(world_to_camera=fit.camera.world_to_camera, yfov=fit.camera.yfov)
    assert centre_errors(only_fov, pos, valid).max() < 1e-3
    # header attributes round-trip
    back = camera_from_attributes(camera_attributes(fit.camera))
    np.testing.assert_allclose(back.world_to_camera, fit.camera.world_to_camera, atol=1e-5)
    assert back.yfov == pytest.approx(fit.camera.yfov)


def test_synthetic_all_valid_bumpy_surface_and_subsample():
    shape = (60, 80)
    cam = make_camera(shape, yfov=1.1)
    pos = bumpy(shape, cam)
    fit = camera_from_positions(pos, max_samples=500, seed=3)
    assert fit is not None and fit.samples == 500
    assert fit.rms_px < 1e-3
    assert centre_errors(fit.camera, pos, np.ones(shape, bool)).max() < 1e-3
    assert fit.camera.yfov == pytest.approx(1.1, abs=1e-6)
    # deterministic for a seed
    again = camera_from_positions(pos, max_samples=500, seed=3)
    np.testing.assert_array_equal(again.camera.world_to_ndc, fit.camera.world_to_ndc)


def test_synthetic_off_centre_principal_point():
    """A lens shift (principal point off the centre) is recovered, not forced to the centre."""
    shape = (90, 160)
    cam = make_camera(shape)
    proj = perspective_to_ndc(0.7, 160 / 90)
    proj[0, 2] -= 0.07  # u += 0.07 after the divide (w = -z)
    proj[1, 2] += 0.04  # v -= 0.04
    cam = Camera(world_to_camera=cam.world_to_camera, world_to_ndc=proj @ cam.world_to_camera)
    pos = raycast(shape, cam)
    valid = np.any(pos != 0, axis=-1)
    fit = camera_from_positions(pos)
    assert fit is not None and fit.rms_px < 1e-3
    np.testing.assert_allclose(fit.camera.world_to_ndc, cam.world_to_ndc, atol=1e-5)
    assert centre_errors(fit.camera, pos, valid).max() < 1e-3


def test_synthetic_pixel_aspect():
    shape = (90, 120)
    cam = make_camera(shape, pixel_aspect=2.0)
    pos = raycast(shape, cam)
    fit = camera_from_positions(pos, pixel_aspect=2.0)
    assert fit is not None and fit.rms_px < 1e-3
    np.testing.assert_allclose(fit.camera.world_to_ndc, cam.world_to_ndc, atol=1e-5)
    assert fit.camera.yfov == pytest.approx(0.7, abs=1e-6)
    # world_to_pixel's yfov form with the same pixel aspect agrees
    valid = np.any(pos != 0, axis=-1)
    rr, cc = np.nonzero(valid)
    fov_only = Camera(world_to_camera=fit.camera.world_to_camera, yfov=fit.camera.yfov)
    uv = world_to_pixel(pos[rr, cc], fov_only, shape, pixel_aspect=2.0)
    assert np.hypot(uv[:, 0] - cc, uv[:, 1] - rr).max() < 1e-3


def test_refinement_is_kept_only_when_it_helps():
    shape = (90, 160)
    cam = make_camera(shape)
    pos = raycast(shape, cam)
    plain = camera_from_positions(pos, refine=False)
    refined = camera_from_positions(pos)
    assert plain.source == "position pass (DLT)"
    assert refined.source in ("position pass (DLT)", "position pass (DLT + refinement)")
    assert refined.rms_px <= plain.rms_px
    assert refined.samples == plain.samples


def test_noisy_positions_refinement_helps():
    """With noisy positions the constrained model (9 dof) fits the centres better than the 11-dof DLT."""
    shape = (90, 160)
    cam = make_camera(shape)
    pos = raycast(shape, cam)
    valid = np.any(pos != 0, axis=-1)
    noisy = pos + np.where(valid[..., None], np.random.default_rng(1).normal(0, 2e-3, pos.shape), 0).astype(np.float32)
    plain = camera_from_positions(noisy, refine=False)
    refined = camera_from_positions(noisy)
    assert plain is not None and refined is not None
    assert refined.rms_px < plain.rms_px < 0.5
    assert refined.source == "position pass (DLT + refinement)"
    # the refined camera has zero skew and square pixels
    proj = refined.camera.world_to_ndc @ np.linalg.inv(refined.camera.world_to_camera)
    fx, fy = proj[0, 0] * shape[1], -proj[1, 1] * shape[0]
    assert fx == pytest.approx(fy, rel=1e-12) and abs(proj[0, 1]) < 1e-12
    assert refined.camera.yfov == pytest.approx(0.7, abs=1e-3)
    np.testing.assert_allclose(eye_of(refined.camera), eye_of(cam), atol=2e-2)


def test_filtered_position_pass_drops_blended_pixels():
    """A pixel-filtered pass (edges blend sphere, ground and sky) still gives the camera."""
    shape = (180, 320)
    cam = make_camera(shape)
    pos = raycast(shape, cam).astype(np.float64)
    k = np.array([0.25, 0.5, 0.25])
    f = np.pad(pos, ((1, 1), (1, 1), (0, 0)), mode="edge")
    f = k[0] * f[:-2] + k[1] * f[1:-1] + k[2] * f[2:]
    f = k[0] * f[:, :-2] + k[1] * f[:, 1:-1] + k[2] * f[:, 2:]
    fit = camera_from_positions(f.astype(np.float32))
    assert fit is not None
    assert fit.rms_px < 0.01 and fit.samples > 15000
    assert fit.camera.yfov == pytest.approx(0.7, rel=2e-3)
    np.testing.assert_allclose(eye_of(fit.camera), eye_of(cam), atol=1e-2)


# ---------------------------------------------------------------------------
# degenerate and bad data: None, never a warning or an exception
# ---------------------------------------------------------------------------
def plane_only(shape, eye, target, up=(0.0, 0.0, 1.0)):
    cam = make_camera(shape, eye=eye, target=target, up=up)
    return raycast(shape, cam, spheres=())


@pytest.mark.parametrize(
    "pos",
    [
        np.zeros((90, 160, 3), np.float32),  # all sky
        np.full((90, 160, 3), np.nan, np.float32),
        np.full((90, 160, 3), np.inf, np.float32),
        np.ones((1, 1, 3), np.float32),
        np.ones((3, 3, 3), np.float32),  # 9 pixels < 12
        np.ones((20, 20, 3), np.float32),  # one point everywhere
        np.zeros((0, 5, 3), np.float32),
    ],
    ids=["sky", "nan", "inf", "1x1", "3x3", "constant", "empty"],
)
def test_degenerate_returns_none(pos):
    assert camera_from_positions(pos) is None


def test_planes_return_none():
    shape = (90, 160)
    head_on = plane_only(shape, (0.0, 0.5, 5.0), (0.0, 0.5, 0.0), up=(0.0, 1.0, 0.0))
    assert np.any(head_on != 0, axis=-1).all()  # the whole frame sees the plane
    assert camera_from_positions(head_on) is None
    oblique = plane_only(shape, (0.0, -9.0, 3.0), (0.0, 0.0, 0.0))
    assert camera_from_positions(oblique) is None


def test_collinear_and_random_return_none():
    shape = (40, 50)
    t = np.linspace(0, 1, shape[0] * shape[1]).reshape(shape)
    line = np.stack([t, 2 * t + 1, -t], axis=-1).astype(np.float32)
    assert camera_from_positions(line) is None
    noise = np.random.default_rng(0).normal(size=(*shape, 3)).astype(np.float32)
    assert camera_from_positions(noise) is None


def test_mirrored_world_returns_none():
    """A position pass whose world is mirrored can only be matched by an improper rotation."""
    shape = (90, 160)
    pos = raycast(shape, make_camera(shape))
    mirrored = pos * np.array([-1, 1, 1], np.float32)
    assert camera_from_positions(mirrored) is None


def test_nan_and_inf_pixels_are_ignored():
    shape = (90, 160)
    cam = make_camera(shape)
    pos = raycast(shape, cam)
    valid = np.any(pos != 0, axis=-1)
    bad = pos.copy()
    rng = np.random.default_rng(2)
    idx = rng.choice(shape[0] * shape[1], 500, replace=False)
    flat = bad.reshape(-1, 3)
    flat[idx[:250]] = np.nan
    flat[idx[250:], 1] = np.inf
    # the caller's mask (from before the damage) claims the NaN / inf pixels: they are still ignored
    for fit in (camera_from_positions(bad), camera_from_positions(bad, valid)):
        assert fit is not None and fit.rms_px < 1e-3
        np.testing.assert_allclose(eye_of(fit.camera), eye_of(cam), atol=1e-4)


def test_few_valid_pixels_use_what_there_is():
    """Too few interior pixels: silhouette pixels are used (point-sampled data is exact there)."""
    shape = (90, 160)
    cam = make_camera(shape)
    pos = raycast(shape, cam)
    valid = np.zeros(shape, bool)
    valid[::7, ::5] = True  # isolated pixels: no 3x3 interior at all
    valid &= np.any(pos != 0, axis=-1)
    fit = camera_from_positions(pos, valid)
    assert fit is not None and fit.samples == valid.sum()
    assert fit.rms_px < 1e-3
    few = np.zeros(shape, bool)
    few[np.nonzero(valid)[0][:11], np.nonzero(valid)[1][:11]] = True
    assert camera_from_positions(pos, few) is None


def test_extreme_values_and_dtypes():
    shape = (90, 160)
    cam = make_camera(shape)
    pos = raycast(shape, cam)
    huge = pos.copy()
    huge[::9, ::11] = np.float32(3e38)  # finite, absurd: outliers, never overflow warnings
    fit = camera_from_positions(huge)
    assert fit is None or centre_errors(fit.camera, pos, np.any(pos != 0, axis=-1)).max() < 1e-2
    assert camera_from_positions(np.full((30, 30, 3), 3e38, np.float32)) is None
    # float16 positions (quantised: a looser fit) and a float32 pixel aspect
    fit = camera_from_positions(pos.astype(np.float16), pixel_aspect=np.float32(1.0))
    assert fit is not None and fit.rms_px < 0.05
    assert fit.camera.yfov == pytest.approx(0.7, abs=1e-4)
    np.testing.assert_allclose(eye_of(fit.camera), eye_of(cam), atol=1e-3)
    fit = camera_from_positions(pos.astype(np.float64))
    assert fit is not None and fit.rms_px < 1e-3


def test_bad_arguments_raise():
    pos = np.zeros((4, 4, 3), np.float32)
    with pytest.raises(ParamError, match="position"):
        camera_from_positions(np.zeros((4, 4)))
    with pytest.raises(ParamError, match="valid"):
        camera_from_positions(pos, np.ones((3, 4), bool))
    with pytest.raises(ParamError, match="pixel_aspect"):
        camera_from_positions(pos, pixel_aspect=0.0)
    with pytest.raises(ParamError, match="real numbers"):
        camera_from_positions(pos.astype(complex))
    with pytest.raises(ParamError, match="max_samples"):
        camera_from_positions(pos, max_samples=5)


# ---------------------------------------------------------------------------
# real Blender renders
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("frame, theta_deg", [(1, -15.0), (2, -5.0), (3, 5.0), (4, 15.0)])
def test_blender_fixture(frame, theta_deg):
    pos, depth = read_exr(DATA / f"shot.{frame:04d}.exr")
    h, w = pos.shape[:2]
    assert (h, w) == (90, 160)
    fit = camera_from_positions(pos)
    assert fit is not None
    assert fit.rms_px < 0.01 and fit.max_px < 0.01
    assert_rigid(fit.camera)
    # README: Rz(theta) . [Rx(85 deg) | (0, -9, 3)], 35 mm lens on a 36 mm sensor (horizontal fit)
    rz = rot_z(math.radians(theta_deg))
    c2w_rot = rz @ rot_x(math.radians(85.0))
    eye = rz @ np.array([0.0, -9.0, 3.0])
    c2w = np.linalg.inv(fit.camera.world_to_camera)
    np.testing.assert_allclose(c2w[:3, 3], eye, atol=1e-3)
    np.testing.assert_allclose(c2w[:3, :3], c2w_rot, atol=1e-4)
    focal = h / (2 * math.tan(fit.camera.yfov / 2))
    assert focal == pytest.approx(35 / 36 * w, rel=1e-3)
    proj = fit.camera.world_to_ndc @ np.linalg.inv(fit.camera.world_to_camera)
    assert proj[0, 0] * w == pytest.approx(35 / 36 * w, rel=1e-3)
    # principal point at the centre: the optical axis lands on NDC (0.5, 0.5)
    q = proj @ [0.0, 0.0, -1.0, 1.0]
    np.testing.assert_allclose(q[:2] / q[3], [0.5, 0.5], atol=1e-4)
    # every object pixel lands on its centre; the planar Depth pass gives the same camera-space points
    valid = depth < 1e9
    assert centre_errors(fit.camera, pos, valid).max() < 0.01
    p_cam = camera_positions(np.where(valid, depth, np.inf), fit.camera)
    w2c = fit.camera.world_to_camera
    expect = pos.reshape(-1, 3).astype(np.float64) @ w2c[:3, :3].T + w2c[:3, 3]
    np.testing.assert_allclose(p_cam[valid], expect.reshape(h, w, 3)[valid], atol=1e-3)


@pytest.mark.parametrize("frame", [1, 2, 3])
def test_shared_blender_render(frame):
    path = SHARED / f"shot.{frame:04d}.exr"
    if not path.is_file():
        pytest.skip(f"shared Blender render not found at {path}")
    pos, _ = read_exr(path)
    h, w = pos.shape[:2]
    fit = camera_from_positions(pos)
    assert fit is not None
    assert fit.rms_px < 0.01
    assert_rigid(fit.camera)
    # make_scene.py: default 50 mm lens, 36 mm sensor, camera keyed at (2.5, -6.5, 2.6) on frame 1 and
    # (3.1, -6.2, 2.5) on frame 3 (frame 2 halfway), TRACK_TO an empty at (0, 0, 0.6) with up = Y (world +Z)
    eyes = {1: (2.5, -6.5, 2.6), 2: (2.8, -6.35, 2.55), 3: (3.1, -6.2, 2.5)}
    focal = h / (2 * math.tan(fit.camera.yfov / 2))
    assert focal == pytest.approx(50 / 36 * w, rel=1e-3)
    np.testing.assert_allclose(eye_of(fit.camera), eyes[frame], atol=1e-3)
    expect = look_at(eyes[frame], (0.0, 0.0, 0.6), up=(0.0, 0.0, 1.0))
    np.testing.assert_allclose(fit.camera.world_to_camera[:3, :3], expect[:3, :3], atol=1e-4)
