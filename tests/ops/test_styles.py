"""Comic styles (seed §4.2.1): Spawn ramps, Hellboy eq 23-24, Sin City modes and stylistic shadows."""

from __future__ import annotations

import numpy as np
import pytest

from npr_comp.errors import ParamError
from npr_comp.ops.edges import line_coverage
from npr_comp.ops.ramps import sample_ramp
from npr_comp.ops.styles import (
    SIN_CITY_MODES,
    hatch_ramp,
    hellboy,
    ragged_coverage,
    sin_city,
    soft_cel_ramp,
    spawn_options,
    stylistic_shadows,
    threshold_crossings,
)
from npr_comp.ops.styles import spawn as spawn_op


def spawn(u, *, valid=None, u_cross=None, material=None, ramp=None, filter="aa", aa_width=1.0, **knobs):
    """The Spawn op called with its option groups built from flat keywords (the Spawn node's knob names)."""
    cel, hatching = spawn_options(**knobs)
    return spawn_op(u, valid=valid, u_cross=u_cross, material=material, ramp=ramp, cel=cel, hatching=hatching,
                    filter=filter, aa_width=aa_width)


def test_hellboy_eq23_values():
    i = np.array([-1.0, 0.0, 0.29, 0.3, 0.5, 0.8, 1.0, np.nan], np.float32)
    out = hellboy(i, 0.3)
    expect = [0, 0, 0, 0.15 ** 2 + 0.75, 0.25 ** 2 + 0.75, 0.4 ** 2 + 0.75, 1.0, 0]
    assert np.allclose(out, expect, atol=1e-7)
    assert out.dtype == np.float32


def test_shadow_boundaries_eq24_sit_where_the_intensity_crosses_a():
    i = np.tile(np.linspace(-0.2, 1.0, 13, dtype=np.float32), (4, 1))  # 0.1 per pixel
    e = threshold_crossings(i, 0.35)
    cols = np.flatnonzero(e.any(0))
    assert cols.tolist() == [6]  # i = 0.4, the first lit pixel next to 0.3
    valid = np.ones(i.shape, bool)
    valid[:, 5] = False  # the dark neighbour is not a surface: no boundary
    assert not threshold_crossings(i, 0.35, valid=valid).any()
    with pytest.raises(ParamError, match=r"\(H, W\)"):
        threshold_crossings(np.zeros(3), 0.5)


def test_soft_cel_ramp_bands_gradients_and_pseudo_edges():
    r = soft_cel_ramp([0.2, 0.6, 1.0], gradient=0.3, edge_width=0.02, edge_color=0.0)
    third = 1 / 3
    g0 = third * 0.7
    u = np.array([[0.0, g0 - 0.001, g0 + 0.01, g0 + 0.021, third - 1e-4, third + 0.01, 0.99]], np.float32)
    v = sample_ramp(r, u)[0, :, 0]
    assert v[0] == pytest.approx(0.2) and v[1] == pytest.approx(0.2)  # solid part
    assert v[2] == 0.0  # the pseudo edge
    assert 0.2 < v[3] < 0.6 and v[4] == pytest.approx(0.6, abs=2e-3)  # the gradient to the next band
    assert v[5] == pytest.approx(0.6) and v[6] == pytest.approx(1.0)
    plain = soft_cel_ramp([0.2, 0.6, 1.0], gradient=0.3, pseudo_edges=False)
    assert 0.0 not in [c[0] for c in plain.colors]
    hard = soft_cel_ramp([0.2, 1.0], gradient=0.0)
    assert hard.is_constant() and hard.positions == (0.0, 0.5)
    with pytest.raises(ParamError, match="edge_width"):
        soft_cel_ramp([0.2, 1.0], gradient=0.1, edge_width=0.2)


def test_hatch_ramp_ink_fraction():
    r = hatch_ramp(5, limit=0.5, width=0.02)
    u = ((np.arange(100000) + 0.5) / 100000).astype(np.float32)[None]
    v = sample_ramp(r, u)[0, :, 0]
    dark = v[: 50000] == 0
    assert dark.mean() == pytest.approx(5 * 0.02 / 0.5, abs=1e-3)
    assert (v[50000:] == 1).all()  # no hatching above the limit
    with pytest.raises(ParamError, match="width"):
        hatch_ramp(5, limit=0.5, width=0.2)


def test_ragged_coverage_plain_and_seeded():
    e = np.zeros((40, 60), np.float32)
    e[20, 5:55] = 1
    assert np.allclose(ragged_coverage(e, width=3), line_coverage(e, width=3, aa="exact"))
    a = ragged_coverage(e, width=3, jitter=0.8, seed=4)
    assert np.array_equal(a, ragged_coverage(e, width=3, jitter=0.8, seed=4))
    assert not np.array_equal(a, ragged_coverage(e, width=3, jitter=0.8, seed=5))
    assert ((a >= 0) & (a <= 1)).all()


def scene():
    """Pixels: fg lit, fg dark, bg lit, bg dark, sky."""
    surf = np.array([[True, True, True, True, False]])
    fg = np.array([[True, True, False, False, False]])
    shade = np.array([[1.0, 0.0, 1.0, 0.0, 0.0]], np.float32)
    return surf, fg, shade


@pytest.mark.parametrize("mode, expect", [
    ("silhouette", [0, 0, 1, 1, 1]),
    ("inverse_silhouette", [1, 1, 0, 0, 0]),
    ("foreground_shaded", [1, 0, 0, 0, 0]),
    ("shaded", [1, 0, 1, 0, 0.5]),
])
def test_sin_city_modes(mode, expect):
    surf, fg, shade = scene()
    out = sin_city(mode, surface=surf, foreground=fg, shade=shade, sky=(0.5, 0.5, 0.5))
    assert out[0, :, 0].tolist() == expect
    assert mode in SIN_CITY_MODES


def test_stylistic_shadows_black_on_foreground_inverted_on_background():
    surf, fg, shade = scene()
    shadow = np.array([[0.0, 0.0, 0.0, 0.0, 0.0]], np.float32)
    out = sin_city("shaded", surface=surf, foreground=fg, shade=shade, shadow=shadow, sky=(0.5, 0.5, 0.5))
    assert out[0, :, 0].tolist() == [0, 0, 0, 1, 0.5]  # fg black; bg inverted; sky untouched
    rgb = np.full((1, 2, 3), 0.2, np.float32)
    half = stylistic_shadows(rgb, np.array([[0.5, 0.5]]), np.array([[True, False]]))
    assert half[0, :, 0].tolist() == pytest.approx([0.1, 0.5])  # soft mattes blend
    with pytest.raises(ParamError, match="needs the shading"):
        sin_city("shaded", surface=surf, foreground=fg)
    with pytest.raises(ParamError, match="mode must be one of"):
        sin_city("noir", surface=surf, foreground=fg)


def test_nan_in_the_shadow_matte_counts_as_occluded():
    surf, fg, shade = scene()
    nan = np.full((1, 5), np.nan, np.float32)
    zero = np.zeros((1, 5), np.float32)
    a = sin_city("shaded", surface=surf, foreground=fg, shade=shade, shadow=nan, sky=(0.5, 0.5, 0.5))
    b = sin_city("shaded", surface=surf, foreground=fg, shade=shade, shadow=zero, sky=(0.5, 0.5, 0.5))
    assert np.array_equal(a, b) and a[0, :, 0].tolist() == [0, 0, 0, 1, 0.5]
    rgb = np.full((1, 2, 3), 0.2, np.float32)
    out = stylistic_shadows(rgb, np.array([[np.nan, np.nan]]), np.array([[True, False]]))
    assert out[0, :, 0].tolist() == pytest.approx([0.0, 0.8])  # fg black, bg inverted: occluded


def test_sin_city_accent_objects_keep_colour():
    surf, fg, shade = scene()
    acc = np.array([[False, False, True, False, False]])
    col = np.zeros((1, 5, 3), np.float32)
    col[0, 2] = (0.9, 0.1, 0.1)
    out = sin_city("silhouette", surface=surf, foreground=fg, accent=acc, accent_rgb=col)
    assert out[0, 2].tolist() == pytest.approx([0.9, 0.1, 0.1])


# --- spawn (the library form of the Spawn node) ----------------------------------------------------
def _radial_u(n: int = 64) -> np.ndarray:
    """N·L of a hemisphere lit from the viewer: 1 at the centre falling to 0 at the rim."""
    y, x = (np.mgrid[0:n, 0:n] + 0.5) / n * 2 - 1
    return np.sqrt(np.clip(1 - x * x - y * y, 0, 1)).astype(np.float32)


def test_spawn_bands_are_the_soft_cel_ramp_without_hatching():
    u = _radial_u()
    ramp = soft_cel_ramp((0.2, 0.5, 0.8, 1.0), gradient=0.4, pseudo_edges=True, edge_width=0.02, edge_color=(0, 0, 0))
    want = np.asarray(sample_ramp(ramp, u, channels=3))
    got = spawn(u, levels=(0.2, 0.5, 0.8, 1.0), gradient=0.4, filter="nearest")
    np.testing.assert_allclose(got, want, atol=1e-6)


def test_spawn_hatching_only_in_the_darks_and_never_on_flat_faces():
    u = _radial_u()
    plain = spawn(u, filter="nearest", pseudo_edges=False)
    hatched = spawn(u, filter="nearest", pseudo_edges=False, hatching="lines", hatch_lines=6, hatch_limit=0.5)
    changed = np.any(hatched != plain, axis=-1)
    assert changed.any() and np.all(u[changed] <= 0.5 + 1e-6)  # iso-lines only below hatch_limit
    flat = np.full((16, 16), 0.2, np.float32)  # constant L·N: a flat face in the dark half
    np.testing.assert_array_equal(spawn(flat, hatching="lines", filter="nearest"),
                                  spawn(flat, filter="nearest"))


def test_spawn_cross_hatching_adds_a_second_family_in_the_darkest_part():
    u = _radial_u()
    y, x = (np.mgrid[0:64, 0:64] + 0.5) / 64 * 2 - 1
    u2 = x.astype(np.float32)  # a light from the side: iso-lines are vertical
    lines = spawn(u, hatching="lines", filter="nearest", pseudo_edges=False)
    cross = spawn(u, hatching="cross", u_cross=u2, filter="nearest", pseudo_edges=False)
    extra = np.any(cross < lines, axis=-1)
    assert extra.any() and np.all(u[extra] < 0.25 + 1e-6)  # only where u < hatch_limit / 2
    assert np.all(cross <= lines)  # a second family only adds ink
    with pytest.raises(ParamError, match="u_cross"):
        spawn(u, hatching="cross")


def test_spawn_material_valid_and_bad_input():
    u = _radial_u(8)
    mat = np.broadcast_to(np.float32([1.0, 0.5, 0.25]), (8, 8, 3))
    a = spawn(u, filter="nearest")
    np.testing.assert_allclose(spawn(u, filter="nearest", material=mat), a * mat, atol=1e-7)
    valid = np.zeros((8, 8), bool)
    valid[2:6, 2:6] = True
    v = spawn(u, filter="nearest", valid=valid)
    np.testing.assert_array_equal(v[valid], a[valid])
    with pytest.raises(ParamError):
        spawn(u, hatching="diagonal")
    with pytest.raises(ParamError):
        spawn(u[None], filter="nearest")


# ---- option groups (issue 19): the Spawn node's knobs reach the op as SoftCel / RampHatching ----------------
def test_spawn_option_groups_check_their_values_with_the_nodes_knob_names():
    from npr_comp.ops.styles import RampHatching, SoftCel

    cel, hatching = spawn_options(levels=[0.3, [0.5, 0.4, 0.3], 1], edge_color=[0.2, 0.1, 0.0, 0.5],
                                  hatching="lines", hatch_lines=4)
    assert cel.levels == (0.3, (0.5, 0.4, 0.3), 1.0) and cel.edge_color == (0.2, 0.1, 0.0)
    assert hatching == RampHatching(mode="lines", lines=4) and hatching.width == 0.018
    with pytest.raises(ParamError, match="^levels: give at least one band level"):
        SoftCel(levels=[])
    with pytest.raises(ParamError, match="^hatch_width: 0.018 must be below hatch_limit / hatch_lines = 0.0025"):
        RampHatching(mode="cross", lines=200)
    assert RampHatching(mode="none", lines=200).lines == 200  # no hatching: the line rules do not apply
    with pytest.raises(ParamError, match="did you mean 'hatch_limit'"):
        spawn_options(hatch_limt=0.4)


def test_spawn_node_hands_its_knobs_to_the_op_as_the_groups():
    from npr_comp.ops.styles import RampHatching, SoftCel
    from npr_comp.registry import get

    nt = get("Spawn")
    kw = nt.fn_kwargs(nt.resolve_params({"levels": [0.2, 1.0], "edge_max_width": 2.0, "hatching": "cross",
                                         "hatch_limit": 0.4}))
    assert kw["cel"] == SoftCel(levels=(0.2, 1.0), edge_max_width=2.0)
    assert kw["hatching"] == RampHatching(mode="cross", limit=0.4, max_width=2.0)
    assert not {"levels", "gradient", "edge_width", "hatch_lines", "hatch_width"} & set(kw)
    assert {"hatch_angle", "ramp", "ramp_file", "filter", "aa_width", "shadows"} <= set(kw)
    names = [p.name for p in nt.params]  # the graph document still sees flat knobs, in their order
    assert names.index("levels") < names.index("edge_max_width") < names.index("hatching") < names.index("hatch_angle")
    # a custom ramp replaces the soft-cel ramp: its edge_width limit is the node's check, not SoftCel's
    assert nt.check_params({**nt.resolved_defaults(), "edge_width": 0.2, "ramp": "soft"}) == []


def test_spawn_hatching_fades_where_its_lines_come_closer_than_two_pixels(monkeypatch):
    # issue 17, defect 1: on a sphere's dark side the iso-lines of L·N crowd together towards the limb
    # and alias into moiré rings. The aliasing energy there (what a 1 px Gaussian leaves, squared,
    # over the hatched pixels whose lines are under 2 px apart) must drop; lines 2 px apart or more
    # are left exactly as they were, and the fine region keeps the tone of a 4x supersampled render
    import cv2

    from npr_comp.ops import styles
    from npr_comp.ops.styles import spawn, spawn_options

    def sphere(n):
        yy, xx = (np.mgrid[0:n, 0:n] + 0.5) / n * 2 - 1
        r2 = xx ** 2 + yy ** 2
        nrm = np.dstack([xx, -yy, np.sqrt(np.clip(1 - r2, 0, 1))])
        light = np.array([0.6, 0.5, 0.62]) / np.linalg.norm([0.6, 0.5, 0.62])
        return np.clip(nrm @ light, 0, 1).astype(np.float32), r2 < 0.97

    cel, hatch = spawn_options(pseudo_edges=False, hatching="lines", hatch_lines=10, hatch_limit=0.6, hatch_width=0.02)

    def render(n):
        u, valid = sphere(n)
        return spawn(u, valid=valid, filter="aa", cel=cel, hatching=hatch)[..., 0], u, valid

    after, u, valid = render(96)
    ref = cv2.resize(render(384)[0], (96, 96), interpolation=cv2.INTER_AREA)
    with monkeypatch.context() as m:
        m.setattr(styles, "fade_fine_hatching", lambda h, *a, **k: h)
        before = render(96)[0]
    grad = styles._gradient_magnitude(np.where(valid, u, 0))
    px = (0.6 / 10) / np.maximum(grad, 1e-9)
    inner = cv2.erode(valid.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0  # off the limb's own edge
    fine = inner & (u < 0.6) & (px < 2)
    coarse = inner & (u < 0.6) & (px >= 2.5)
    assert fine.sum() > 50 and coarse.sum() > 500

    def energy(img):
        return float(((img - cv2.GaussianBlur(img, (0, 0), 1.0)) ** 2)[fine].sum())

    assert energy(after) < 0.75 * energy(before), (energy(after), energy(before))
    assert np.array_equal(after[coarse], before[coarse])
    assert abs(after[fine].mean() - ref[fine].mean()) <= abs(before[fine].mean() - ref[fine].mean()) + 0.02


def test_hatch_lines_stay_lines_through_a_saddle_of_the_lighting():
    # issue 17: a hatch line is an interval of L·N, width / |∇u| pixels wide; through a saddle of the
    # lighting (the inside of a torus) |∇u| -> 0 and it swells into an ink blot. hatch_max_width keeps
    # every inked pixel within max / 2 + 1 px of its centre line; lines thinner than a pixel are untouched.
    from npr_comp.ops.ramps import sample_ramp
    from npr_comp.ops.styles import _gradient_magnitude, cap_hatch_width, hatch_ramp, spawn, spawn_options

    yy, xx = (np.mgrid[0:96, 0:96] + 0.5) / 48 - 1
    lines, limit, width = 7, 0.5, 0.018
    spacing = limit / lines
    u = (3.5 * spacing + 0.4 * (xx ** 2 - yy ** 2)).astype(np.float32)  # line 3 runs through the saddle
    surf = np.ones(u.shape, bool)
    h = np.asarray(sample_ramp(hatch_ramp(lines, limit=limit, width=width), u, aa_width=1.0, valid=surf,
                               channels=3)[..., 0])
    centres = [(j + 0.5) * spacing for j in range(lines)]
    d = np.min([np.abs(u - c) for c in centres], axis=0) / _gradient_magnitude(u)
    assert ((h < 0.5) & (d > 2.5)).sum() > 20  # the blot: ink more than 2.5 px off the centre line
    out = cap_hatch_width(h, u, surf, centres, 2.0)
    assert not ((out < 1) & (d > 2.0)).any()
    thin = d < 0.5  # centre pixels keep their ink
    assert np.array_equal(out[thin & (h == 0)], h[thin & (h == 0)])
    narrow = width / _gradient_magnitude(u) < 1.0  # where the lines are under a pixel wide: unchanged
    assert narrow.sum() > 1000 and np.array_equal(out[narrow], h[narrow])
    # through the Spawn op: the cap is its hatching group's max_width
    cel, hatch = spawn_options(pseudo_edges=False, hatching="lines", hatch_lines=lines, hatch_limit=limit)
    capped = spawn(u, cel=cel, hatching=hatch.__class__(mode="lines", lines=lines, limit=limit, max_width=2.0))
    assert (capped[..., 0] < spawn(u, cel=cel, hatching=hatch)[..., 0] - 0.1).sum() == 0  # only lighter
    assert (capped[..., 0] > spawn(u, cel=cel, hatching=hatch)[..., 0] + 0.1).sum() > 20
