"""The Painter (seed §3.2): analytic band areas on a sphere, eq 4, Decaudin, Winnemöller (eq 6/13, 10-11)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from npr_comp.camera import camera_positions, pixel_rays
from npr_comp.errors import ParamError
from npr_comp.ops.ramps import band_ramp, parse_ramp
from npr_comp.ops.shading import (
    band_levels,
    cel_shade,
    decaudin,
    front_facing,
    lake_ramp,
    lambert,
    n_dot,
    object_view_vectors,
    quantize_luminance,
    reflect_dot_view,
    specular_shade,
    specular_term,
)
from npr_comp.testing import sphere_scene


def ortho_sphere(radius_px: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals of an orthographic sphere filling a (2R, 2R) grid, and its disc mask."""
    c = (np.arange(2 * radius_px) + 0.5 - radius_px) / radius_px
    x, y = np.meshgrid(c, -c)
    r2 = x * x + y * y
    disc = r2 < 1
    n = np.zeros(x.shape + (3,), np.float32)
    n[..., 0] = np.where(disc, x, 0)
    n[..., 1] = np.where(disc, y, 0)
    n[..., 2] = np.where(disc, np.sqrt(np.clip(1 - r2, 0, 1)), 0)
    return n, disc


# -- the analytic sphere ------------------------------------------------------------
@pytest.mark.parametrize("tilt_deg", [0.0, 20.0])
def test_band_areas_on_a_sphere_match_the_thresholds(tilt_deg):
    """Orthographic disc: the fraction with N·L >= t is cos θ (1 − t²) while the cap N·L >= t lies in the
    visible hemisphere (t >= sin θ): the projected area of a spherical cap is cos θ ∫cap N·L dΩ."""
    th = math.radians(tilt_deg)
    light = (math.sin(th), 0.0, math.cos(th))
    t = [0.4, 0.6, 0.85]
    n, disc = ortho_sphere(400)
    ramp = band_ramp(t, [0.0, 1.0, 2.0, 3.0])  # the band index as the colour
    band = cel_shade(n, light, ramp, filter="nearest")[..., 0][disc]
    frac = np.bincount(band.astype(int), minlength=4) / disc.sum()
    above = [math.cos(th) * (1 - x * x) for x in t]  # fraction with N·L >= t_k
    expect = [1 - above[0], above[0] - above[1], above[1] - above[2], above[2]]
    tol = 4.0 / 400  # a band edge moves the count by at most its length in pixels / the disc area
    assert np.allclose(frac, expect, atol=tol / 4), (frac, expect)


def test_band_edges_sit_exactly_at_the_thresholds_on_a_perspective_sphere():
    planes, cam = sphere_scene(90, 120, light=(0.3, 0.5, 0.8))
    n = np.stack([planes["N.X"], planes["N.Y"], planes["N.Z"]], -1)
    L = np.array([0.3, 0.5, 0.8])
    t = [0.25, 0.5, 0.75]
    band = cel_shade(n, L, band_ramp(t, [0, 1, 2, 3]), filter="nearest")[..., 0]
    u = n_dot(n, L)  # the same float32 L·N the op computes
    ref = sum((u >= np.float32(x)).astype(int) for x in t)
    assert np.array_equal(band, ref.astype(np.float32))


def test_material_colours_from_eq4():
    r = lake_ramp([0.5], ambient_global=0.1, ambient=0.2, diffuse=0.6, material=(0.5, 1.0, 0.25))
    cs, ci = np.array(r.colors[0][:3]), np.array(r.colors[1][:3])
    m = np.array([0.5, 1.0, 0.25])
    assert np.allclose(cs, 0.1 * m + 0.2 * m)  # C_s: the dot product set to 0
    assert np.allclose(ci, 0.1 * m + 0.2 * m + 0.6 * m)  # C_i: set to 1
    three = lake_ramp([0.3, 0.7])
    assert [round(c[0], 6) for c in three.colors] == [0.3, 0.65, 1.0]  # x = 0, 0.5, 1
    assert band_levels(4) == [0.0, 1 / 3, 2 / 3, 1.0]
    with pytest.raises(ParamError, match="3 bands, got 2 levels"):
        lake_ramp([0.3, 0.6], levels=[0, 1])


def test_shadow_matte_and_material_multiply():
    n = np.zeros((1, 3, 3), np.float32)
    n[..., 2] = 1
    sh = np.array([[1.0, 0.0, np.nan]], np.float32)
    mat = np.full((1, 3, 3), 0.5, np.float32)
    out = cel_shade(n, (0, 0, 1), [[0, 0.2], [0.5, 1.0]], shadow=sh, material=mat)
    assert out[0, :, 0].tolist() == pytest.approx([0.5, 0.1, 0.1])  # shadowed: first band; NaN matte: occluded


def test_nan_in_a_shadow_matte_counts_as_occluded_everywhere():
    """The stylized-shadows convention (issue 7): NaN visibility is occluded (0), in every consumer."""
    n = np.zeros((1, 4, 3), np.float32)
    n[..., 2] = 1
    nan = np.array([[np.nan, np.nan, 1.0, -np.inf]], np.float32)
    zero = np.array([[0.0, 0.0, 1.0, 0.0]], np.float32)
    ramp = [[0, 0.2], [0.5, 1.0]]
    for f in ("nearest", "linear", "aa"):
        assert np.array_equal(cel_shade(n, (0, 0, 1), ramp, shadow=nan, filter=f),
                              cel_shade(n, (0, 0, 1), ramp, shadow=zero, filter=f)), f
    assert cel_shade(n, (0, 0, 1), ramp, shadow=nan, filter="nearest")[0, :, 0].tolist() == pytest.approx(
        [0.2, 0.2, 1.0, 0.2])
    flat = np.ones((1, 4, 3), np.float32)
    assert np.array_equal(decaudin(flat, nan, shadow_tint=(0.5, 0.5, 0.5)),
                          decaudin(flat, zero, shadow_tint=(0.5, 0.5, 0.5)))
    assert decaudin(flat, nan, shadow_tint=(0.5, 0.5, 0.5))[0, :, 0].tolist() == [0.5, 0.5, 1.0, 0.5]
    v = np.array([0, 0, -1.0])
    a = specular_shade(n, (0, 0, 1), v, shadow=nan)
    b = specular_shade(n, (0, 0, 1), v, shadow=zero)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)
    assert a[1][0].tolist() == [0, 0, 1, 0] and a[2][0].tolist() == [0, 0, 1, 0]  # no light, no highlight


def test_nan_and_zero_length_normals_give_the_darkest_band():
    n = np.array([[[np.nan, 0, 1], [0, 0, 0], [0, 0, 1], [np.inf, 0, 0]]], np.float32)
    for f in ("nearest", "aa", "linear"):
        out = cel_shade(n, (0, 0, 1), band_ramp([0.5], [0.2, 1.0]), filter=f, aa_width=2.0)
        assert np.isfinite(out).all(), f
        assert ((out >= 0.2 - 1e-6) & (out <= 1.0 + 1e-6)).all(), f
    out = cel_shade(n, (0, 0, 1), band_ramp([0.5], [0.2, 1.0]), filter="nearest")
    assert out[0, :, 0].tolist() == pytest.approx([0.2, 0.2, 1.0, 0.2])
    assert lambert(n, (0, 0, 1)).tolist() == [[0.0, 0.0, 1.0, 0.0]]


def test_float16_normals_and_tuple_planes_agree():
    n = ortho_sphere(20)[0]
    a = cel_shade(n.astype(np.float16), (0.2, 0.3, 0.9), "three_tone")
    b = cel_shade((n[..., 0], n[..., 1], n[..., 2]), (0.2, 0.3, 0.9), "three_tone")
    assert a.dtype == np.float32
    assert np.mean(np.abs(a - b)) < 1e-3


def test_bad_inputs_name_the_value():
    n = np.zeros((2, 2, 3), np.float32)
    with pytest.raises(ParamError, match=r"\(H, W, 3\)"):
        cel_shade(np.zeros((2, 2)), (0, 0, 1), "lake")
    with pytest.raises(ParamError, match=r"not all zero; got \[0, 0, 0\]"):
        cel_shade(n, (0, 0, 0), "lake")
    with pytest.raises(ParamError, match="filter must be one of"):
        cel_shade(n, (0, 0, 1), "lake", filter="cubic")


def test_quantize_luminance_keeps_hue_and_bands():
    rgb = np.array([[[0.4, 0.2, 0.1], [0.04, 0.02, 0.01], [0.0, 0.0, 0.0], [np.nan, 0.1, 0.1]]], np.float32)
    out = quantize_luminance(rgb, band_ramp([0.1], [0.05, 0.5]))
    y = out[0, :2] @ np.array([0.2126, 0.7152, 0.0722])
    assert np.allclose(y, [0.5, 0.05], atol=1e-6)  # each pixel takes its band's luminance
    assert np.allclose(out[0, 0] / out[0, 0, 2], [4, 2, 1], atol=1e-5)  # chromaticity kept
    assert np.isfinite(out).all() and np.allclose(out[0, 2], 0.05)


def test_quantize_luminance_non_finite_pixels_are_defined_without_warnings():
    rgb = np.array([[[np.inf, 0, 0], [np.nan, 0.1, 0.1], [np.inf, -np.inf, 0], [3e38, 3e38, 0],
                     [-3e38, 3e38, 3e38], [0.4, 0.2, 0.1]]], np.float32)
    ramp = band_ramp([0.1], [0.05, 0.5])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning leaks, from this function or the ramp's threads
        for f in ("nearest", "linear", "aa"):
            out = quantize_luminance(rgb, ramp, filter=f)
            assert out.dtype == np.float32 and np.isfinite(out).all(), f
    out = quantize_luminance(rgb, ramp, filter="nearest")
    assert out[0, 0].tolist() == pytest.approx([0.5] * 3)  # +inf: the ramp's last level, grey
    assert out[0, 1].tolist() == pytest.approx([0.05] * 3)  # NaN: the level at 0, grey
    assert out[0, 2].tolist() == pytest.approx([0.05] * 3)  # inf - inf = NaN luminance
    assert np.allclose(out[0, 5] / out[0, 5, 2], [4, 2, 1], atol=1e-5)  # a finite pixel keeps its hue


def test_quantize_luminance_on_an_inf_nan_beauty(shared_data):
    from npr_comp.io.aovs import read_aovs

    path = shared_data / "TestImages" / "BrightRingsNanInf.exr"
    if not path.exists():
        pytest.skip(f"{path} not found")
    rgb = read_aovs(str(path)).role_stack("beauty", 3)
    assert not np.isfinite(rgb).all()  # the point of the file
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for f in ("nearest", "linear", "aa"):
            out = quantize_luminance(rgb, band_ramp([0.2, 0.4], [0.1, 0.3, 0.7]), filter=f)
            assert out.shape == rgb.shape and np.isfinite(out).all(), f
    out = quantize_luminance(rgb, band_ramp([0.2, 0.4], [0.1, 0.3, 0.7]), filter="nearest")
    y = out @ np.array([0.2126, 0.7152, 0.0722], np.float32)
    assert np.isin(np.round(y, 3), np.float32([0.1, 0.3, 0.7])).all()  # every pixel, inf/NaN ones too, on a band


# -- Decaudin --------------------------------------------------------------------------
def test_decaudin_merges_lights():
    flat = np.ones((1, 4, 3), np.float32)
    lit = np.array([[[1, 1, 0, 0]], [[1, 0, 1, 0]]], np.float32)  # two lights
    tint = (0.4, 0.4, 0.4)
    mean = decaudin(flat, lit, shadow_tint=tint)[0, :, 0]
    assert np.allclose(mean, [1.0, 0.7, 0.7, 0.4])  # two lights: three tones
    assert np.allclose(decaudin(flat, lit, shadow_tint=tint, merge="max")[0, :, 0], [1, 1, 1, 0.4])
    assert np.allclose(decaudin(flat, lit, shadow_tint=tint, merge="min")[0, :, 0], [1, 0.4, 0.4, 0.4])
    w = decaudin(flat, lit, shadow_tint=tint, weights=[3, 1])[0, :, 0]
    assert np.allclose(w, [1.0, 0.4 + 0.6 * 0.75, 0.4 + 0.6 * 0.25, 0.4])
    with pytest.raises(ParamError, match="merge must be"):
        decaudin(flat, lit, merge="sum")


# -- Winnemöller -------------------------------------------------------------------------
def test_rv_formula_matches_the_reflected_vector():
    rng = np.random.default_rng(3)
    n, l, v = (x / np.linalg.norm(x, axis=-1, keepdims=True) for x in rng.normal(size=(3, 500, 3)))
    nl, nv, lv = (np.einsum("ij,ij->i", a, b) for a, b in ((n, l), (n, v), (l, v)))
    r = 2 * nl[:, None] * n - l  # Phong's reflected light vector
    # eq 6/13 with V from the viewer to the point equals R · E with E = -V towards the eye
    got = reflect_dot_view(nl.astype(np.float32), nv.astype(np.float32), lv.astype(np.float32))
    assert np.allclose(got, np.einsum("ij,ij->i", r, -v), atol=1e-5)


def test_shininess_applies_before_indexing():
    rv = np.array([-0.5, 0.0, 0.5, 0.9, 1.0, np.nan], np.float32)
    assert np.allclose(specular_term(rv, 4.0), [0, 0, 0.0625, 0.9 ** 4, 1, 0])
    with pytest.raises(ParamError, match="shininess must be > 0"):
        specular_term(rv, 0)


def test_specular_highlight_sits_at_the_mirror_direction():
    planes, cam = sphere_scene(61, 61, spheres=[((0.0, 0.0, -6.0), 1.5, 1, (1, 1, 1))], yfov=math.radians(30))
    n = np.stack([planes["N.X"], planes["N.Y"], planes["N.Z"]], -1)
    v = pixel_rays((61, 61), cam)
    rgb, dif, spec = specular_shade(n, (0, 0, 1), v, shininess=50, specular_threshold=0.5, filter="nearest")
    hl = spec >= 0.5
    assert hl.any()
    r, c = np.argwhere(spec == spec.max())[0]
    assert abs(r - 30) <= 1 and abs(c - 30) <= 1  # light behind the eye: the highlight faces the camera
    assert np.allclose(rgb[hl], 1.0)
    dark = specular_shade(n, (0, 0, 1), v, shininess=50, shadow=np.zeros((61, 61)), filter="nearest")[2]
    assert not (dark > 0).any()


def _sphere_views(dist: float, radius: float = 1.0, size: int = 121):
    fov = 2 * math.asin(min(0.99, 1.3 * radius / dist))  # the sphere fills most of the frame
    planes, cam = sphere_scene(size, size, spheres=[((0.0, 0.0, -dist), radius, 1, (1, 1, 1))], yfov=fov)
    n = np.stack([planes["N.X"], planes["N.Y"], planes["N.Z"]], -1)
    z = planes["Z"]
    surf = np.isfinite(z)
    exact = pixel_rays((size, size), cam)
    pos = camera_positions(np.where(surf, z, np.inf), cam)
    const, sin_a, objs = object_view_vectors(pos, planes["id"])
    return n, surf, exact, const, sin_a, objs


def test_constant_view_vector_error_falls_with_distance():
    """Eq 10: one V per object (bounding-box centre); its R·V error against per-pixel V shrinks like r / D."""
    light = np.array([0.3, 0.4, 0.87])
    errs = []
    for dist in (2.5, 6.0, 40.0):
        n, surf, exact, const, sin_a, objs = _sphere_views(dist)
        assert objs[1]["sin_alpha"] == pytest.approx(min(1.0, objs[1]["size"] / objs[1]["distance"]))
        rv_e = reflect_dot_view(n_dot(n, light), n_dot(n, exact), n_dot(exact, light))
        rv_c = reflect_dot_view(n_dot(n, light), n_dot(n, np.nan_to_num(const)), n_dot(np.nan_to_num(const), light))
        errs.append(float(np.mean(np.abs(rv_e - rv_c)[surf])))
        assert not (surf & ~front_facing(n_dot(n, exact), 0.0)).any()  # per-pixel V: every visible pixel is front
    assert errs[0] > errs[1] > errs[2] and errs[2] < 0.02


def test_perspective_correction_fills_the_holes():
    """A non-convex object close to the camera (two spheres, one id): the constant V marks visible inner sides
    back-facing (holes, Fig. 20); the threshold sin α of eq 11 (Fig. 22) fills them."""
    spheres = [((-2.0, 0.0, -4.0), 1.0, 1, (1, 1, 1)), ((2.0, 0.0, -4.0), 1.0, 1, (1, 1, 1))]
    planes, cam = sphere_scene(121, 161, spheres=spheres, yfov=math.radians(70))
    n = np.stack([planes["N.X"], planes["N.Y"], planes["N.Z"]], -1)
    z = planes["Z"]
    surf = np.isfinite(z)
    pos = camera_positions(np.where(surf, z, np.inf), cam)
    v, sin_a, objs = object_view_vectors(pos, planes["id"])
    nv = n_dot(n, np.nan_to_num(v))
    assert np.count_nonzero(surf & ~front_facing(nv, 0.0)) > 10
    assert np.count_nonzero(surf & ~front_facing(nv, sin_a)) == 0
    exact = n_dot(n, pixel_rays(z.shape, cam))
    assert not (surf & ~front_facing(exact, 0.0)).any()


def test_object_view_vectors_bbox_centre():
    pos = np.full((2, 3, 3), np.nan, np.float32)
    pos[0, 0] = (0, 0, -10)
    pos[0, 1] = (2, 0, -10)
    pos[1, 2] = (0, 3, -4)
    ids = np.array([[1, 1, 0], [0, 0, 2]])
    v, s, objs = object_view_vectors(pos, ids)
    assert np.allclose(objs[1]["center"], [1, 0, -10]) and objs[1]["size"] == 2
    assert objs[2]["size"] == 0 and objs[2]["sin_alpha"] == 0
    assert np.isnan(v[0, 2]).all() and s[0, 2] == 0
    assert np.allclose(v[1, 2], [0, 0.6, -0.8])


def test_presets_usable_in_cel_shade():
    n = ortho_sphere(10)[0]
    for name in ("lake", "three_tone", "two_lights", "soft"):
        assert np.isfinite(cel_shade(n, (0, 0, 1), parse_ramp(name), filter="aa")).all()
