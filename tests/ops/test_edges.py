"""Edges and lines (seed §3.1, §4.2.1): analytic steps, creases, ids, V·N; extremes; AA; bad input."""

from __future__ import annotations

import numpy as np
import pytest

from npr_comp.errors import ParamError
from npr_comp.ops.edges import (AA_MODES, EDGE_OPERATORS, background_adjacent, color_edges, depth_edges,
                                double_contour, draw_lines, far_side, id_edges, line_coverage, normal_edges,
                                reduced_widths, silhouette_edges)

OPS = EDGE_OPERATORS

_CALL_KW = ("background", "alpha", "return_coverage", "rgb", "out")


def _outline(rgba, **kw):
    """:func:`outline` with the Outline node's flat knob names (:func:`outline_options`)."""
    from npr_comp.ops.edges import outline, outline_options

    call = {k: kw.pop(k) for k in _CALL_KW if k in kw}
    return outline(rgba, *outline_options(**kw), **call)


def _outline_coverage(**kw):
    from npr_comp.ops.edges import outline_coverage, outline_options

    call = {k: kw.pop(k) for k in _CALL_KW if k in kw}
    return outline_coverage(*outline_options(**kw), **call)


def step(h=8, w=10, col=4, near=2.0, far=3.0):
    z = np.full((h, w), near, np.float32)
    z[:, col:] = far
    return z


# --- depth (C0) ----------------------------------------------------------------------------------
@pytest.mark.parametrize("op", OPS)
def test_depth_step_gives_edge_exactly_at_near_side(op):
    e = depth_edges(step(), operator=op)
    assert e.dtype == np.float32
    assert np.array_equal(np.nonzero(e.any(0))[0], [3])
    assert e[:, 3].all()


@pytest.mark.parametrize("op", OPS)
def test_depth_step_far_side_on_the_left(op):
    z = step(near=3.0, far=2.0)  # left is farther: the edge sits on column 4 (the near side)
    assert np.array_equal(np.nonzero(depth_edges(z, operator=op).any(0))[0], [4])


@pytest.mark.parametrize("op", OPS)
def test_horizontal_step_and_diagonal(op):
    z = step().T.copy()
    assert np.array_equal(np.nonzero(depth_edges(z, operator=op).any(1))[0], [3])


@pytest.mark.parametrize("op", OPS)
def test_smooth_ramp_gives_no_edge(op):
    z = np.tile(np.linspace(1.0, 2.0, 200, dtype=np.float32), (5, 1))
    assert not depth_edges(z, threshold=0.05, operator=op).any()


def test_threshold_is_relative_jump():
    assert depth_edges(step(near=2.0, far=2.2), threshold=0.05).any()  # 10 % > 5 %
    assert not depth_edges(step(near=2.0, far=2.06), threshold=0.05).any()  # 3 % < 5 %


@pytest.mark.parametrize("op", OPS)
@pytest.mark.parametrize("scale", [1e-3, 1000.0, 1e6])
def test_scale_invariant(op, scale):
    rng = np.random.default_rng(0)
    z = (1.0 + rng.random((40, 50)) * 0.01).astype(np.float32)  # noise below the threshold
    z[10:30, 15:35] *= 0.5  # a near box
    z[:, :5] = np.inf  # background
    ref = depth_edges(z, operator=op)
    assert ref.any()
    assert np.array_equal(depth_edges(z * np.float32(scale), operator=op), ref)


@pytest.mark.parametrize("op", OPS)
@pytest.mark.parametrize("bg", [0.0, 1e10, np.inf, np.nan])
def test_background_conventions_agree(op, bg):
    z = np.full((6, 8), bg, np.float32)
    z[2:4, 2:5] = 0.7
    e = depth_edges(z, operator=op)
    expect = np.zeros_like(e)
    expect[2:4, 2:5] = 1  # every pixel of the 2x3 block touches the background
    assert np.array_equal(e, expect)
    assert np.isfinite(e).all()


def test_grazing_plane_laplacian_and_planar_never_fire():
    """A floor towards the horizon: inverse depth is affine, so the Laplacian and planar operators are silent."""
    h, w = 120, 80
    rows = np.arange(h, dtype=np.float64)[:, None] + 0.5
    z = np.broadcast_to(200.0 / (rows - 0.0 + 1.0), (h, w)).astype(np.float32)  # 1/z affine in y
    assert depth_edges(z, operator="neighbour").any()  # per-pixel jumps pass 5 % near the horizon
    assert not depth_edges(z, operator="laplacian").any()
    assert not depth_edges(z, operator="planar").any()
    assert not depth_edges(z).any()  # the default
    assert not far_side(z).any() and far_side(z, operator="neighbour").any()


def _floor_to_the_horizon(h=160, w=120, horizon=40.5, box=True, sky=np.inf):
    """An infinite floor below row ``horizon`` (1/z affine in y, sky above), with a box standing on it."""
    rows = np.arange(h, dtype=np.float64)[:, None] + 0.5
    with np.errstate(divide="ignore"):
        z = np.where(rows > horizon, 300.0 / (rows - horizon), sky) * np.ones((1, w))
    if box:  # a box at depth 5, its base on the floor row of depth 5 (the contact) and its sides against the floor
        base = int(horizon + 300.0 / 5.0)
        z[base - 30:base, 40:80] = 5.0
    return z.astype(np.float32), (base if box else None)


def test_planar_keeps_steps_on_a_floor_and_drops_the_floor():
    z, base = _floor_to_the_horizon()
    e = depth_edges(z) > 0
    en = depth_edges(z, operator="neighbour") > 0
    assert en[41:60].sum() > 1000  # the old criterion: a band of floor rows towards the horizon
    box = np.zeros(z.shape, bool)
    box[base - 30:base, 40:80] = True
    around = np.zeros(z.shape, bool)
    around[base - 32:base + 2, 38:82] = True
    assert not (e & ~around).any()  # nothing on the floor (or on the sky's border) away from the box
    # the box's occlusion boundary with the floor behind it: left, right and top sides, exactly on the box,
    # down to where the floor beside it comes within 5 % of its depth (the contact)
    assert e[base - 30:base - 2, 40].all() and e[base - 30:base - 2, 79].all() and e[base - 30, 40:80].all()
    assert np.array_equal(e & box, en & box)
    assert not (e & around & ~box).any()  # the floor beside the box is not marked
    assert np.array_equal(e, en & e)  # planar marks a subset of neighbour's


def test_planar_horizon_and_a_finite_floor():
    """Where an infinite floor meets the sky its plane reaches the horizon: no line; a floor that ends does."""
    z, _ = _floor_to_the_horizon(box=False)
    assert not depth_edges(z).any()
    zf = np.where(z > 60.0, np.inf, z).astype(np.float32)  # the floor ends at depth 60
    e = depth_edges(zf) > 0
    rim = np.isfinite(zf) & ~np.isfinite(np.roll(zf, 1, axis=0))
    assert e.any() and np.array_equal(e, rim)  # exactly its far rim, as the old criterion
    assert np.array_equal(e, depth_edges(zf, operator="laplacian") > 0)


@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e6])
@pytest.mark.parametrize("bg", [0.0, 1e10, np.inf, np.nan])
def test_planar_scale_invariant_and_background_conventions(scale, bg):
    z, _ = _floor_to_the_horizon()
    ref = depth_edges(z)
    zz = np.where(np.isfinite(z), z * np.float32(scale), bg).astype(np.float32)
    assert np.array_equal(depth_edges(zz), ref)


def test_planar_equals_neighbour_between_flat_surfaces():
    """Piecewise-constant depth (fronto-parallel boxes on a background): every step is kept, exactly."""
    rng = np.random.default_rng(3)
    for _ in range(5):
        z = np.full((60, 80), np.inf, np.float32)
        for _ in range(8):
            y, x = rng.integers(0, 55), rng.integers(0, 75)
            z[y:y + rng.integers(1, 20), x:x + rng.integers(1, 20)] = rng.uniform(1, 4)
        assert np.array_equal(depth_edges(z), depth_edges(z, operator="neighbour"))
        assert np.array_equal(far_side(z), far_side(z, operator="neighbour"))


def test_planar_thin_objects_and_tiny_images():
    z = np.full((5, 9), 4.0, np.float32)
    z[:, 4] = 2.0  # a one-pixel pole in front of a wall
    assert np.array_equal(np.nonzero(depth_edges(z).any(0))[0], [4])
    assert np.array_equal(depth_edges(np.array([[2.0, 3.0]], np.float32)), [[1.0, 0.0]])
    assert np.array_equal(depth_edges(np.array([[2.0], [np.inf]], np.float32)), [[1.0], [0.0]])
    with pytest.raises(ParamError, match="operator must be one of"):
        far_side(step(), operator="sobel")


def test_planar_orthographic_uses_depth_itself():
    z = np.tile(np.linspace(1, 30, 50, dtype=np.float32) ** 1, (4, 1))  # a plane: z affine, big per-pixel jumps
    assert depth_edges(z, operator="neighbour").any() and not depth_edges(z, perspective=False).any()
    z[:, 30:] += 10.0
    assert np.array_equal(np.nonzero(depth_edges(z, perspective=False).any(0))[0], [29])


def test_grazing_ground_of_the_sphere_scene():
    """Issue 11: the sphere_scene ground gives no line away from the sphere; the sphere's lines are all there."""
    import cv2

    from npr_comp.testing import sphere_scene

    planes, _ = sphere_scene(120, 160, ground=True)
    z, ids = planes["Z"], planes["id"]
    ground, sphere = ids == 100, ids == 1
    rim = background_adjacent(z)  # the ground's own far rim (it ends at distance 60) and the sphere against the sky
    near_sphere = cv2.dilate(sphere.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0  # within 2 px
    occluding = np.zeros(z.shape, bool)  # sphere pixels with a ground 4-neighbour farther by more than 5 %
    for axis in (0, 1):
        for shift in (1, -1):
            zz, ii = np.roll(z, shift, axis), np.roll(ids, shift, axis)
            occluding |= sphere & (ii == 100) & (zz > z * 1.05)
    occluding[[0, -1]] = occluding[:, [0, -1]] = False
    old = depth_edges(z, operator="neighbour") > 0
    e = depth_edges(z) > 0
    assert (old & ground & ~rim & ~near_sphere).sum() > 800  # the old criterion: a 17-row band of ground
    assert (e & ground & ~rim).sum() == 0  # not a pixel of ground away from its rim, nor beside the sphere
    assert (e & sphere & rim).sum() == (sphere & rim).sum()  # the sphere's silhouette against the sky
    assert (e & occluding).sum() == occluding.sum() > 100  # the sphere-on-ground occlusion boundary
    assert np.array_equal(e & sphere, old & sphere)


def test_blender_open_ground_has_no_depth_edges():
    """The Blender fixture's ground plane runs towards the horizon (sky 1e10): no depth edges on open ground."""
    from pathlib import Path

    import cv2

    from npr_comp.io.aovs import read_aovs
    from npr_comp.ops.depth import canonical_depth

    f = Path(__file__).resolve().parents[1] / "data" / "blender" / "shot.0001.exr"
    img = read_aovs(str(f), roles=["depth", "id"])
    z = canonical_depth(img.role_plane("depth"))
    ids = np.rint(img.role_plane("id"))
    ground = ids == 1
    assert ground.sum() > 3000
    others = cv2.dilate((np.isfinite(z) & ~ground).astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    open_ground = ground & ~background_adjacent(z) & ~others
    assert (depth_edges(z, operator="neighbour") > 0)[open_ground].sum() > 40  # the old criterion's band
    assert (depth_edges(z) > 0)[open_ground].sum() == 0
    assert (depth_edges(z) > 0)[np.isin(ids, [2, 3, 4])].sum() == (depth_edges(z, operator="neighbour") > 0)[
        np.isin(ids, [2, 3, 4])].sum()  # the objects keep every line


def test_orthographic_laplacian_on_depth():
    z = np.tile(np.linspace(1, 3, 50, dtype=np.float32), (4, 1))  # a plane: z affine
    z[:, 30:] += 2.0
    e = depth_edges(z, operator="laplacian", perspective=False)
    assert np.array_equal(np.nonzero(e.any(0))[0], [29])


def test_all_background_and_constant_give_nothing():
    for op in OPS:
        assert not depth_edges(np.zeros((4, 4), np.float32), operator=op).any()
        assert not depth_edges(np.ones((1, 1), np.float32), operator=op).any()
        assert not depth_edges(np.full((5, 5), 3.0, np.float16), operator=op).any()


def test_depth_float16_and_huge():
    z = step().astype(np.float16)
    assert np.array_equal(depth_edges(z), depth_edges(step()))
    # under the 'auto' policy depths >= 1e9 are background (Blender's sky); 'inf' keeps them
    assert np.array_equal(depth_edges(step() * np.float32(1e30), background="inf"), depth_edges(step()))
    assert not depth_edges(step() * np.float32(1e30)).any()


def test_depth_bad_input():
    with pytest.raises(ParamError, match="threshold must be > 0"):
        depth_edges(step(), threshold=0)
    with pytest.raises(ParamError, match=r"\(H, W\)"):
        depth_edges(np.zeros((2, 2, 2)))
    with pytest.raises(ParamError, match="operator must be one of"):
        depth_edges(step(), operator="canny")


def test_far_side():
    assert np.array_equal(np.nonzero(far_side(step()).any(0))[0], [4])


# --- normals (C1) --------------------------------------------------------------------------------
def crease(angle_deg: float, h=8, w=10, col=5):
    n = np.zeros((h, w, 3), np.float32)
    n[:, :col] = (0, 0, 1)
    a = np.radians(angle_deg)
    n[:, col:] = (np.sin(a), 0, np.cos(a))
    return n


@pytest.mark.parametrize("op", OPS)
def test_90_degree_crease_found_at_30_not_at_100(op):
    n = crease(90)
    e = normal_edges(n, threshold=30, operator=op)
    assert np.array_equal(np.nonzero(e.any(0))[0], [4])
    assert e[:, 4].all()
    assert not normal_edges(n, threshold=100, operator=op).any()


@pytest.mark.parametrize("op", OPS)
def test_crease_angle_threshold_is_degrees(op):
    assert normal_edges(crease(45), threshold=40, operator=op).any()
    assert not normal_edges(crease(35), threshold=40, operator=op).any()


def test_normal_planes_and_unnormalised_input_agree():
    n = crease(60)
    planes = [n[..., k].copy() for k in range(3)]
    assert np.array_equal(normal_edges(planes, threshold=30), normal_edges(n, threshold=30))
    assert np.array_equal(normal_edges(n * 7.5, threshold=30), normal_edges(n, threshold=30))


@pytest.mark.parametrize("op", OPS)
def test_normal_edges_ignore_invalid_normals(op):
    n = crease(90)
    n[:, 5:] = 0  # zero-length
    n[0, 0] = np.nan
    n[1, 1] = np.inf
    e = normal_edges(n, threshold=30, operator=op)
    assert not e[:, 3:].any() and np.isfinite(e).all()


def test_normal_edges_skip_the_far_side_of_silhouettes():
    n = crease(90)
    z = step(near=3.0, far=2.0, col=5)  # right surface in front: the jump is its silhouette
    assert normal_edges(n, threshold=30).any()
    assert not normal_edges(n, threshold=30, depth=z).any()


# --- ids -----------------------------------------------------------------------------------------
def test_id_edges_exact_one_pixel_boundaries():
    ids = np.zeros((7, 7), np.float32)
    ids[2:5, 2:5] = 4
    e = id_edges(ids)
    expect = np.zeros_like(e)
    expect[2:5, 2:5] = 1
    expect[3, 3] = 0
    assert np.array_equal(e, expect)


def test_id_edges_follow_depth_to_the_nearer_object():
    ids = np.zeros((1, 6), np.float32)
    ids[0, :3], ids[0, 3:] = 1, 2
    z = np.ones((1, 6), np.float32)
    z[0, 3:] = 0.5  # object 2 is nearer
    assert id_edges(ids, depth=z).tolist() == [[0, 0, 0, 1, 0, 0]]
    assert id_edges(ids, depth=np.ones((1, 6), np.float32)).tolist() == [[0, 0, 0, 1, 0, 0]]  # ties: larger id


def test_id_edges_nan_and_float_ids():
    ids = np.array([[1.0001, 1.0, np.nan, 2.0]], np.float32)
    assert id_edges(ids).tolist() == [[0, 1, 0, 1]]  # 1.0001 rounds to 1; NaN is the background, 0


def test_background_adjacent():
    z = np.full((5, 5), np.inf, np.float32)
    z[1:4, 1:4] = 1.0
    b = background_adjacent(z)
    assert b.sum() == 8 and not b[2, 2]


# --- colour and V·N ------------------------------------------------------------------------------
def test_color_edges_step_and_same_colour_overlap():
    rgb = np.zeros((6, 8, 3), np.float32)
    rgb[:, 4:] = 1.0
    assert np.array_equal(np.nonzero(color_edges(rgb).any(0))[0], [3])  # the darker side
    same = np.full((6, 8, 3), 0.5, np.float32)  # two objects of one colour at different depths
    z = step(h=6, w=8)
    assert not color_edges(same).any() and depth_edges(z).any()  # the seed's point


@pytest.mark.parametrize("op", OPS)
def test_color_edges_operators_finite(op):
    rgb = np.random.default_rng(1).random((16, 16, 3)).astype(np.float32)
    rgb[3, 3] = np.nan
    e = color_edges(rgb, threshold=0.3, operator=op)
    assert e.shape == (16, 16) and np.isfinite(e).all()


def test_silhouette_edges_sphere_band():
    """Orthographic unit sphere: V·N = n_z, so the band is sqrt(1 - t^2) <= r/R."""
    h = w = 101
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    x, y = (xx - 50) / 45, (50 - yy) / 45
    r2 = x * x + y * y
    n = np.zeros((h, w, 3), np.float32)
    inside = r2 < 1
    n[..., 0], n[..., 1] = np.where(inside, x, 0), np.where(inside, y, 0)
    n[..., 2] = np.where(inside, np.sqrt(np.clip(1 - r2, 0, 1)), 0)
    t = 0.3
    band = silhouette_edges(n, threshold=t) > 0
    assert np.array_equal(band, inside & (n[..., 2] <= t))
    assert band.any() and not band[50, 50]
    soft = silhouette_edges(n, threshold=t, softness=0.5)
    assert soft.max() == 1.0 and np.isfinite(soft).all() and ((soft > 0) & ~band).sum() == 0


def test_silhouette_edges_perspective_view_vectors():
    from npr_comp.camera import view_vectors
    from npr_comp.testing import sphere_scene

    planes, cam = sphere_scene(60, 80)
    n = np.stack([planes["N.X"], planes["N.Y"], planes["N.Z"]], -1)
    vv = view_vectors((60, 80), cam)
    vn_true = np.einsum("hwc,hwc->hw", n, vv)
    band = silhouette_edges(n, vv, threshold=0.2) > 0
    inside = planes["id"] > 0
    assert np.array_equal(band, inside & (vn_true <= 0.2))
    # the orthographic approximation disagrees for a perspective camera (the point of per-pixel V)
    assert not np.array_equal(band, silhouette_edges(n, threshold=0.2) > 0)


# --- line drawing --------------------------------------------------------------------------------
def test_line_coverage_width_and_antialiasing():
    e = np.zeros((1, 9), np.float32)
    e[0, 4] = 1
    for aa in ("fast", "exact"):
        assert line_coverage(e, width=1, aa=aa).tolist() == [[0, 0, 0, 0, 1, 0, 0, 0, 0]]
        c3 = line_coverage(e, width=3, aa=aa)[0]
        assert c3.tolist() == [0, 0, 0, 1, 1, 1, 0, 0, 0]
        c25 = line_coverage(e, width=2.5, aa=aa)[0]
        assert 0 < c25[3] < 1 and c25[4] == 1
    assert not line_coverage(np.zeros((3, 3), np.float32), width=4).any()
    with pytest.raises(ParamError):
        line_coverage(e, width=-1)
    with pytest.raises(ParamError, match="aa must be"):
        line_coverage(e, aa="msaa")


@pytest.mark.parametrize("aa", AA_MODES)
def test_line_coverage_modes_agree_on_a_straight_line(aa):
    e = np.zeros((21, 40), np.float32)
    e[10, 5:35] = 1
    c = line_coverage(e, width=3, aa=aa)
    assert c.dtype == np.float32 and 0 <= c.min() and c.max() <= 1
    mid = c[:, 12:28]
    assert np.allclose(mid[9:12], 1.0, atol=0.02)  # the 3-px core
    assert mid[:8].max() < 0.02 and mid[13:].max() < 0.02
    if aa == "none":
        assert set(np.unique(c)) <= {0.0, 1.0}


def test_fast_matches_exact_within_a_sixteenth():
    rng = np.random.default_rng(3)
    e = (rng.random((60, 60)) > 0.995).astype(np.float32)
    for w in (1.5, 2.0, 4.0, 7.0):
        f = line_coverage(e, width=w, aa="fast")
        x = line_coverage(e, width=w, aa="exact")
        assert np.abs(f - x).max() <= 0.3  # chamfer vs Euclidean at off-axis distances
        assert np.abs(f - x).mean() < 0.03


def test_smooth_removes_the_staircase():
    """A line at 20°: its edge pixels are a staircase; smooth AA puts the coverage centroid back on the line."""
    h, w = 80, 160
    e = np.zeros((h, w), np.float32)
    xs = np.arange(10, 150)
    slope = np.tan(np.radians(20))
    ys = np.rint(10 + slope * (xs - 10)).astype(int)
    e[ys, xs] = 1
    true = 10 + slope * (np.arange(w) - 10)
    errs = {}
    for aa in ("fast", "smooth"):
        c = line_coverage(e, width=2, aa=aa)
        cols = np.arange(30, 130)
        cy = (c[:, cols] * np.arange(h)[:, None]).sum(0) / c[:, cols].sum(0)
        errs[aa] = np.abs(cy - true[cols]).mean()
    assert errs["smooth"] < 0.5 * errs["fast"]


def test_variable_widths_from_reduction():
    z = np.tile(np.linspace(1, 10, 50, dtype=np.float32), (21, 1))
    wmap = reduced_widths(z, 6.0, start=1.0, end=10.0, minimum=0.25)
    assert wmap[0, 0] == 6.0 and abs(wmap[0, -1] - 1.5) < 1e-6
    assert (np.diff(wmap[0]) <= 1e-6).all()
    e = np.zeros((21, 50), np.float32)
    e[10, :] = 1
    for aa in ("fast", "exact", "smooth"):
        c = line_coverage(e, width=wmap, aa=aa)
        near = (c[:, 3] > 0.5).sum()
        far = (c[:, 46] > 0.5).sum()
        assert near >= 5 and far <= 2, (aa, near, far)


def test_reduced_widths_background_and_errors():
    z = np.array([[np.inf, 0.0, 2.0]], np.float32)
    assert reduced_widths(z, 4.0, start=1.0, end=3.0, minimum=0.5).tolist() == [[2.0, 2.0, 3.0]]
    with pytest.raises(ParamError):
        reduced_widths(z, 4.0, start=3.0, end=1.0)


def test_draw_lines_over():
    rgba = np.ones((1, 2, 4), np.float32)
    cov = np.array([[0.0, 0.5]], np.float32)
    out = draw_lines(rgba, cov, color=(0, 0, 0, 1))
    assert out[0, 0].tolist() == [1, 1, 1, 1]
    assert out[0, 1].tolist() == [0.5, 0.5, 0.5, 1]
    rgba = np.zeros((1, 1, 4), np.float32)
    assert draw_lines(rgba, np.ones((1, 1)), color=(1, 0, 0, 0.5)).tolist() == [[[0.5, 0, 0, 0.5]]]


def test_double_contour_profile():
    e = np.zeros((1, 15), np.float32)
    e[0, 7] = 1
    total, white = double_contour(e, white_width=5, black_width=2)
    assert (total[0, 3:12] == 1).all() and total[0, 2] < 0.5
    assert (white[0, 5:10] == 1).all() and white[0, 4] < 0.5
    black = total - white
    assert (black[0, [3, 4, 10, 11]] == 1).all()


def test_tiny_images():
    for op in OPS:
        assert depth_edges(np.ones((1, 1), np.float32), operator=op).shape == (1, 1)
        assert normal_edges(np.ones((1, 1, 3), np.float32), operator=op).shape == (1, 1)
        assert normal_edges(np.ones((2, 1, 3), np.float32), operator=op).shape == (2, 1)
    assert id_edges(np.ones((1, 1), np.float32)).shape == (1, 1)
    for aa in AA_MODES:
        assert line_coverage(np.ones((1, 1), np.float32), width=2, aa=aa).shape == (1, 1)


# --- real files ----------------------------------------------------------------------------------
def test_nan_free_on_bright_rings_nan_inf(shared_data):
    from npr_comp.io.exr import read_exr

    planes = read_exr(str(shared_data / "TestImages" / "BrightRingsNanInf.exr"))
    names = sorted(planes)
    rgb = np.stack([planes[c] for c in ("R", "G", "B") if c in planes], -1)
    assert not np.isfinite(rgb).all()  # the file really has NaN/inf
    for op in OPS:
        for out in (depth_edges(rgb[..., 0], operator=op), normal_edges(rgb, operator=op),
                    color_edges(rgb, operator=op), silhouette_edges(rgb), id_edges(rgb[..., 0], depth=rgb[..., 1])):
            assert np.isfinite(out).all() and out.min() >= 0 and out.max() <= 1, names
    cov = line_coverage(depth_edges(rgb[..., 0]), width=2.5, aa="smooth")
    assert np.isfinite(cov).all()


def test_beachball_background_zero_is_background(shared_data):
    from npr_comp.io.aovs import read_aovs

    img = read_aovs(str(shared_data / "Beachball" / "multipart.0001.exr"), roles=["depth"])
    z = img.role_plane("depth")
    raw = np.asarray(z, np.float32)
    e0 = depth_edges(np.where(np.isfinite(raw) & (raw > 0), raw, 0.0).astype(np.float32))
    einf = depth_edges(np.where(np.isfinite(raw) & (raw > 0), raw, np.inf).astype(np.float32))
    assert e0.any() and np.array_equal(e0, einf)


def test_blender_sky_1e10():
    from pathlib import Path

    from npr_comp.io.exr import read_exr

    f = Path(__file__).resolve().parents[1] / "data" / "blender" / "shot.0001.exr"
    planes = read_exr(str(f), channels=["ViewLayer.Depth.Z"])
    z = planes["ViewLayer.Depth.Z"]
    assert (z >= 1e9).any()  # Blender's sky
    e = depth_edges(z)
    assert e.any()
    assert np.array_equal(e, depth_edges(np.where(z >= 1e9, np.inf, z).astype(np.float32)))


def test_despeckle_drops_specks_keeps_lines():
    from npr_comp.ops.edges import despeckle

    z = np.full((30, 30), 9.7, np.float32)
    z[10, 10] = 10.3  # a stray depth sample: a 4-pixel ring of edges
    z[20:, :] = 4.0  # a real step
    e = depth_edges(z)
    assert e[9:12, 9:12].sum() == 4
    d = despeckle(e, min_pixels=6)
    assert not d[5:15, 5:15].any() and d[20].all()  # the step is marked on its near side, row 20
    assert np.array_equal(despeckle(e, min_pixels=0), e > 0)


# --- the sparse / bounding-box line pipeline gives the frame's result ----------------------------
def _smooth_reference(on: np.ndarray, width, sigma: float = 1.0) -> np.ndarray:
    """The smooth mode drawn the plain way: a full 4x canvas, every segment its own polyline, one resize."""
    import cv2

    from npr_comp.ops.strokes import smooth_chain, trace_line_chains

    ss, shift = 4, 2
    h, w = on.shape
    fx = ss * (1 << shift)
    canvas = np.zeros((h * ss, w * ss), np.uint8)
    for ch in trace_line_chains(on.astype(np.float32), min_points=1):
        pts = smooth_chain(ch.points, sigma=sigma, closed=ch.closed) if len(ch.points) > 2 else ch.points
        if np.ndim(width) == 0:
            thick = np.full(len(pts), max(1, round(width * ss)))
        else:
            pix = np.rint(ch.points).astype(np.int64)
            thick = np.rint(width[pix[:, 1], pix[:, 0]] * ss).astype(int)
        q = np.rint((pts + 0.5) * fx - (1 << shift) * 0.5).astype(np.int32)
        if len(q) == 1:
            r = int(thick[0]) * (1 << shift) // 2
            if r > 0:
                cv2.circle(canvas, (int(q[0, 0]), int(q[0, 1])), r, 255, -1, cv2.LINE_8, shift)
            continue
        segs = list(zip(q[:-1], q[1:], thick[:-1]))
        if ch.closed and len(q) > 2:
            segs.append((q[-1], q[0], thick[-1]))
        for a, b, t in segs:
            if t > 0:
                cv2.polylines(canvas, [np.stack([a, b]).reshape(-1, 1, 2)], False, 255, int(t), cv2.LINE_8, shift)
    return cv2.resize(canvas, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) * np.float32(1 / 255)


def _random_lines(rng, h, w):
    m = np.zeros((h, w), np.float32)
    m[rng.random((h, w)) < 0.003] = 1  # specks and one-pixel chains
    yy, xx = np.mgrid[:h, :w]
    ring = np.abs(np.hypot(yy - h * 0.4, xx - w * 0.55) - min(h, w) / 4) < 0.6
    m[ring] = 1
    m[h // 2, 3:w - 3] = 1
    m[:, 0] = 1  # on the frame border
    return m


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_smooth_tiles_and_merged_polylines_match_the_full_canvas(seed):
    rng = np.random.default_rng(seed)
    h, w = [(150, 230), (97, 301), (260, 140)][seed]
    m = _random_lines(rng, h, w)
    for width in (1.0, 2.5, 7.0, 90.0):  # 90: wider than a tile, the whole box is downsampled
        assert np.array_equal(line_coverage(m, width=width, aa="smooth"), _smooth_reference(m, width))
    wmap = rng.uniform(0.2, 9.0, (h, w)).astype(np.float32)
    assert np.array_equal(line_coverage(m, width=wmap, aa="smooth"), _smooth_reference(m, wmap))
    assert np.array_equal(line_coverage(m, width=3.0, aa="smooth", smoothing=4.0), _smooth_reference(m, 3.0, 4.0))
    c = np.zeros((120, 160), np.float32)  # one short line in the middle: the drawing box is much smaller
    c[60:66, 70:76] = np.eye(6)
    c[40, 100] = 1
    for width in (1.5, 30.0, 90.0):
        assert np.array_equal(line_coverage(c, width=width, aa="smooth"), _smooth_reference(c, width))


@pytest.mark.parametrize("aa", AA_MODES)
def test_coverage_does_not_depend_on_the_frame_around_the_lines(aa):
    """The modes work on the bounding box of the lines: a bigger frame gives the same pixels."""
    rng = np.random.default_rng(5)
    m = _random_lines(rng, 80, 120)
    m[:, 0] = 0
    wmap = rng.uniform(0.5, 8.0, m.shape).astype(np.float32)
    pad = ((41, 17), (9, 63))
    for width in (2.0, wmap, 40.0):
        wbig = width if np.ndim(width) == 0 else np.pad(width, pad)
        small = line_coverage(m, width=width, aa=aa)
        big = line_coverage(np.pad(m, pad), width=wbig, aa=aa)
        assert np.array_equal(big[41:-17, 9:-63], small)


def test_despeckle_matches_connected_components():
    import cv2

    from npr_comp.ops.edges import despeckle

    rng = np.random.default_rng(3)
    for h, w, dens in [(60, 90, 0.05), (3, 200, 0.3), (120, 2, 0.4), (40, 40, 0.6), (5, 5, 0.5), (200, 150, 0.01)]:
        e = (rng.random((h, w)) < dens).astype(np.float32)
        for k in (2, 3, 6, 40):
            on = np.pad((e > 0).astype(np.uint8), ((0, 0), (0, 6)))
            n, lab, stats, _ = cv2.connectedComponentsWithStats(on, connectivity=8)
            keep = stats[:, cv2.CC_STAT_AREA] >= k
            keep[0] = False
            assert np.array_equal(despeckle(e, min_pixels=k), keep[lab][:, :w])


def test_depth_steps_are_depth_edges_and_far_side():
    from npr_comp.ops.edges import depth_steps8

    rng = np.random.default_rng(4)
    z = rng.uniform(1.0, 1.3, (70, 90)).astype(np.float32)
    z[rng.random(z.shape) < 0.2] = np.inf
    z[:5] = np.inf
    zmax = float(z[np.isfinite(z)].max())
    for t in (0.01, 0.05, 0.2):
        for op in ("planar", "neighbour"):
            near, far = (a.copy() for a in depth_steps8(z, t, planar=op == "planar"))  # scratch masks
            assert np.array_equal(near > 0, depth_edges(z, threshold=t, background="inf", operator=op) > 0)
            assert np.array_equal(far > 0, far_side(z, threshold=t, background="inf", operator=op))
            near2, far2 = depth_steps8(z, t, zmax, planar=op == "planar")  # background as the largest float32
            assert np.array_equal(near2, near) and np.array_equal(far2, far)


def test_id_edge_split_matches_id_edges_and_background():
    from npr_comp.ops.edges import background_adjacent8, id_edge_split

    rng = np.random.default_rng(6)
    h, w = 50, 70
    z = rng.uniform(2.0, 4.0, (h, w)).astype(np.float32)
    z[rng.random((h, w)) < 0.25] = np.inf
    z[rng.random((h, w)) < 0.1] = 3.0  # ties: the id order decides
    ids = (rng.integers(0, 4, (h, w)) + rng.uniform(-0.3, 0.3, (h, w))).astype(np.float32)
    ids[rng.random((h, w)) < 0.05] = np.nan
    ids[rng.random((h, w)) < 0.03] = np.inf
    on, off = id_edge_split(ids, z)
    ide = id_edges(np.nan_to_num(ids, nan=0.0), depth=z, background="inf") > 0
    bg = background_adjacent8(z)
    got_on, got_off = np.zeros(h * w, bool), np.zeros(h * w, bool)
    got_on[on], got_off[off] = True, True
    assert np.array_equal(got_on.reshape(h, w), ide & bg)
    assert np.array_equal(got_off.reshape(h, w), ide & ~bg)


def test_silhouette_edges_with_all_normals_valid_and_view_vectors():
    n = np.zeros((4, 5, 3), np.float32)
    n[..., 2] = 1.0  # every normal valid and unit length
    v = np.zeros((4, 5, 3), np.float32)
    v[..., 0] = 1.0  # looking along x: every pixel on the band
    assert silhouette_edges(n, v, threshold=0.2).all()


# --- review fixes: eq 22's lower bound, NMS of the filter depth operators, the outline op ----------
def test_silhouette_lower_bound_is_the_seeds_zero():
    """Eq 22 is 0 <= V·N <= threshold: back-facing / flipped normals are not silhouette unless lower < 0."""
    flipped = np.zeros((20, 30, 3), np.float32)
    flipped[..., 2] = -1.0  # a normal AOV of the wrong sign: V·N = -1 everywhere
    assert not silhouette_edges(flipped, threshold=0.2).any()
    assert not silhouette_edges(flipped, threshold=0.2, softness=0.5).any()
    assert silhouette_edges(flipped, threshold=0.2, lower=-1).all()  # the old reading
    n = np.zeros((1, 5, 3), np.float32)
    n[0, :, 2] = (0.5, 0.1, 0.0, -0.05, -0.3)  # V·N per pixel
    n[0, :, 0] = np.sqrt(1 - n[0, :, 2] ** 2)
    assert silhouette_edges(n, threshold=0.2).tolist() == [[0, 1, 1, 0, 0]]
    assert silhouette_edges(n, threshold=0.2, lower=-0.1).tolist() == [[0, 1, 1, 1, 0]]
    for bad in (0.2, 0.5, -1.5, np.nan):
        with pytest.raises(ParamError, match="lower must be in"):
            silhouette_edges(n, threshold=0.2, lower=bad)


def test_silhouette_lower_bound_on_a_flipped_perspective_sphere():
    from npr_comp.camera import view_vectors
    from npr_comp.testing import sphere_scene

    planes, cam = sphere_scene(90, 160)
    n = np.dstack([planes["N.X"], planes["N.Y"], planes["N.Z"]])
    v = view_vectors((90, 160), cam)
    fg = np.isfinite(planes["Z"])
    ring = silhouette_edges(n, v, threshold=0.3)
    assert 0 < ring[fg].mean() < 0.3  # a band at the rim
    assert not silhouette_edges(-n, v, threshold=0.3).any()  # every V·N < 0: nothing
    assert silhouette_edges(-n, v, threshold=0.3, lower=-1)[fg].all()


@pytest.mark.parametrize("op", ["sobel", "scharr"])
def test_filter_depth_edges_are_thinned_like_neighbour_on_a_sphere(op):
    """Non-maximum suppression among near-side pixels: one pixel wide at the rim, 8-adjacent to the background."""
    import cv2

    from npr_comp.testing import sphere_scene

    for h, w in ((90, 160), (270, 480)):
        z = sphere_scene(h, w)[0]["Z"]
        bg = ~np.isfinite(z)
        adj8 = ~bg & (cv2.dilate(bg.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
        e = depth_edges(z, operator=op) > 0
        ref = depth_edges(z, operator="neighbour") > 0
        assert not (e & ~adj8).any()  # 88 of 396 pixels were not, before NMS
        assert background_adjacent(z)[~e].sum() == 0  # the whole silhouette is kept
        assert e.sum() <= 1.05 * ref.sum()


@pytest.mark.parametrize("op", ["sobel", "scharr"])
def test_filter_depth_nms_is_not_suppressed_by_a_steep_far_side(op):
    """The far side of a step may respond more (a steep slope behind it): the near pixel stays the edge."""
    z = np.full((9, 12), 2.0, np.float32)
    z[:, 5:] = 3.0 * np.exp(0.3 * np.arange(7, dtype=np.float32))  # far, and getting farther fast
    e = depth_edges(z, operator=op, threshold=0.05)
    assert e[:, 4].all()  # the near side of the step
    assert not e[:, :4].any()


def _boxes(h=24, w=32):
    z = np.full((h, w), np.inf, np.float32)
    z[4:20, 4:16] = 2.0
    z[6:18, 18:28] = 3.0
    ids = np.where(np.isfinite(z), 1.0, 0.0).astype(np.float32)
    ids[:, 17:] *= 2
    n = np.zeros((h, w, 3), np.float32)
    n[..., 2] = 1.0
    n[4:20, 10:16] = (1.0, 0.0, 0.0)  # a crease at columns 9|10
    return z, n, ids


def test_outline_op_outer_inner_and_coverage():
    from npr_comp.ops.edges import outline, outline_coverage

    z, n, ids = _boxes()
    rgb = np.full(z.shape + (3,), 0.5, np.float32)
    before = rgb.copy()
    out, cov = _outline(rgb, depth=z, normals=n, ids=ids, width=1, aa="none", inner_color=(1, 0, 0, 1),
                       return_coverage=True)
    assert out.shape == z.shape + (4,) and out.dtype == np.float32
    assert np.array_equal(rgb, before)  # the input is not modified
    assert (out[..., 3] == 1).all()  # RGB in: alpha 1
    outer = (out[..., 0] == 0) & (cov == 1)
    inner = (out[..., 0] == 1) & (out[..., 1] == 0)
    assert outer[4:20, 4].all() and outer[6:18, 27].all()  # silhouettes, on the objects
    assert inner[5:19, 9].all() and not inner[:, 4].any()  # the crease, in the inner colour
    assert np.array_equal(cov, _outline_coverage(depth=z, normals=n, ids=ids, width=1, aa="none",
                                                inner_color=(1, 0, 0, 1)))
    assert np.array_equal(cov > 0, outer | inner)
    only = _outline(rgb, depth=z, normals=n, ids=ids, width=1, aa="none", lines="outer")
    assert (only[..., 0][5:19, 9] == 0.5).all()
    # no image: the lines over the background colour; grey and planar inputs
    paper = _outline(None, depth=z, width=1, aa="none", background=(1, 1, 1, 1))
    assert set(np.unique(paper[..., 0]).tolist()) == {0.0, 1.0}
    grey = _outline(rgb[..., 0], depth=z, width=1, aa="none")
    planar = _outline([rgb[..., 0]] * 3 + [np.ones(z.shape, np.float32)], depth=z, width=1, aa="none")
    assert np.array_equal(grey, planar)


def test_outline_op_depth_policies_and_reduction():
    from npr_comp.ops.edges import outline_coverage

    z, n, ids = _boxes()
    ref = _outline_coverage(depth=z, normals=n, ids=ids, aa="exact", width=3)
    assert np.array_equal(_outline_coverage(depth=np.where(np.isfinite(z), z, 0).astype(np.float32), normals=n,
                                           ids=ids, aa="exact", width=3), ref)  # background 0 under 'auto'
    assert np.array_equal(_outline_coverage(depth=z * 1000, normals=n, ids=ids, aa="exact", width=3), ref)
    ref = _outline_coverage(depth=z, normals=n, ids=ids, aa="fast", width=3)
    thin = _outline_coverage(depth=z, normals=n, ids=ids, aa="fast", width=3, reduction_min=0.2,
                            reduction_start=2.0, reduction_end=3.0)
    assert thin.sum() < ref.sum()  # the far box's lines thinned
    left = np.s_[:, :16]
    assert np.array_equal(thin[left], ref[left])  # the near box (at start) keeps its width


def test_outline_op_bad_input():
    from npr_comp.errors import ChannelError
    from npr_comp.ops.edges import outline

    z, n, ids = _boxes()
    rgb = np.ones(z.shape + (3,), np.float32)
    with pytest.raises(ChannelError, match="needs depth, normals or ids"):
        _outline(rgb)
    with pytest.raises(ChannelError):
        _outline(rgb, depth=z, use_depth=False)
    for kw, msg in (({"aa": "blur"}, "aa must be one of"), ({"lines": "some"}, "lines must be one of"),
                    ({"width": -1}, "width must be"), ({"reduction_min": 2}, "reduction_min"),
                    ({"color": (1, 0)}, "color must be"), ({"normal_threshold": 0}, "normal_threshold"),
                    ({"vn_lower": 0.5, "use_vn": True, "normals": n}, "vn_lower: 0.5 must be at most vn_threshold")):
        with pytest.raises(ParamError, match=msg):
            _outline(rgb, depth=z, **kw)
    with pytest.raises(ParamError, match="shape"):
        _outline(rgb, depth=z, ids=ids[:, :-1])
    with pytest.raises(ParamError, match="rgba is"):
        _outline(rgb[:, :-1], depth=z)


# --- Outline: silhouettes on the alpha's visible edge --------------------------------------------
def _disk_alpha_and_wider_depth(h=80, w=90, r_alpha=20.3, r_depth=26.0):
    """An anti-aliased alpha disk inside a wider depth disk (a depth pass reaching past the visible edge),
    with a nearer square inside the visible part (a depth step between surfaces)."""
    cy, cx = h / 2 + 0.3, w / 2 - 0.2
    yy, xx = np.mgrid[:h, :w].astype(np.float64) + 0.5
    d = np.hypot(yy - cy, xx - cx)
    alpha = np.clip(r_alpha - d + 0.5, 0.0, 1.0).astype(np.float32)  # ~area coverage of the disk
    z = np.where(d < r_depth, 5.0, np.inf).astype(np.float32)
    z[34:46, 40:50] = 3.0
    return alpha, z, d


def test_outline_silhouette_follows_the_alpha_edge():
    from npr_comp.ops.edges import outline, outline_coverage

    alpha, z, d = _disk_alpha_and_wider_depth()
    rgba = np.dstack([np.ones(alpha.shape + (3,), np.float32), alpha])
    out, cov = _outline(rgba, depth=z, width=1, aa="none", return_coverage=True)
    line = cov > 0.5
    outer = line & ~((d < 16))  # away from the inner square
    assert outer.sum() > 100
    assert np.abs(d[outer] - 20.3).max() <= 1.0  # on the inner side of the alpha's 0.5 contour
    assert not line[np.abs(d - 26.0) <= 2.0].any()  # nothing on the depth disk's edge
    inner_square = np.zeros_like(line)
    inner_square[34:46, 40:50] = True
    assert line[inner_square].sum() >= 40  # the depth step inside the visible part is kept
    # the lines' coverage alone, and the same knob spelled out
    assert np.array_equal(_outline_coverage(depth=z, alpha=alpha, width=1, aa="none"), cov)
    assert np.array_equal(_outline(rgba, depth=z, width=1, aa="none", silhouette_source="alpha",
                                  return_coverage=True)[1], cov)
    # the old behaviour: the depth disk's edge, 6 px out in the empty background
    old = _outline(rgba, depth=z, width=1, aa="none", silhouette_source="depth", return_coverage=True)[1] > 0.5
    assert np.abs(d[old & (d > 16)] - 26.0).max() <= 1.0


def test_outline_opaque_alpha_changes_nothing():
    from npr_comp.ops.edges import outline

    _, z, _ = _disk_alpha_and_wider_depth()
    for a in (np.ones(z.shape, np.float32), None):
        rgba = np.ones(z.shape + (3,), np.float32) if a is None else np.dstack([np.ones(z.shape + (3,), np.float32), a])
        for aa in ("none", "smooth"):
            ref = _outline(rgba, depth=z, aa=aa, silhouette_source="depth", return_coverage=True)
            got = _outline(rgba, depth=z, aa=aa, return_coverage=True)
            assert np.array_equal(ref[0], got[0]) and np.array_equal(ref[1], got[1])


def test_outline_alpha_only_nan_and_bad_input():
    from npr_comp.errors import ChannelError
    from npr_comp.ops.edges import outline, outline_coverage

    alpha, z, d = _disk_alpha_and_wider_depth()
    cov = _outline_coverage(alpha=alpha, width=1, aa="none")  # no AOV at all: the alpha's own outline
    assert cov.sum() > 100 and np.abs(d[cov > 0.5] - 20.3).max() <= 1.0
    a = alpha.copy()
    a[:3] = np.nan
    assert np.isfinite(_outline_coverage(depth=z, alpha=a, width=2)).all()
    with pytest.raises(ChannelError):
        _outline_coverage(alpha=np.ones(z.shape, np.float32))  # opaque: nothing to draw from
    with pytest.raises(ParamError, match="silhouette_source must be one of"):
        _outline_coverage(depth=z, alpha=alpha, silhouette_source="id")
    with pytest.raises(ParamError, match="alpha is"):
        _outline_coverage(depth=z, alpha=alpha[:, :-1])
    assert _outline_coverage(depth=np.ones((1, 1), np.float32), alpha=np.full((1, 1), 0.7, np.float32)).shape == (1, 1)


# ---- strips: the dense passes of large frames, row strip by row strip ------------------------------------------

def _strip_scene(h: int, w: int, seed: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """A depth with planar ramps, steps, background and noise, and non-unit normals with NaN and zeros."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    z = (1 + 0.08 * (xx % 40) + 0.07 * (yy % 30)).astype(np.float32)  # planar ramps whose steps a plane explains
    z[h // 5: h // 2, w // 4: w // 2] = 3.0
    z[rng.random((h, w)) < 0.01] = np.inf
    z += (rng.standard_normal((h, w)) * 0.01).astype(np.float32)
    n = rng.standard_normal((3, h, w)).astype(np.float32)
    n[:, : h // 3, : w // 3] = np.array([0, 0, 1], np.float32)[:, None, None]
    n[0, h - 1, 4] = np.nan
    n[:, 0, 6] = 0.0
    return z, [n[0], n[1], n[2]]


@pytest.mark.parametrize("shape", [(301, 257), (64, 1100), (2, 900)])
@pytest.mark.parametrize("unit", [False, True])
def test_strips_give_the_whole_frames_masks_bit_for_bit(monkeypatch, shape, unit):
    """Frames over STRIPS_ABOVE pixels find depth steps and creases strip by strip (each strip with the
    next row, for the vertical pairs across it; the renormalisation decided for the whole frame first):
    the masks are those of the whole-frame pass, on every row boundary and strip size."""
    from npr_comp.ops.lines import boundaries, depth as depth_mod

    z, planes = _strip_scene(*shape, seed=shape[0])
    if unit:  # unit normals with one NaN: the "mask" mode, not renormalised
        ln = np.sqrt(sum(p.astype(np.float64) ** 2 for p in planes))
        planes = [np.where(ln > 0, p / np.where(ln > 0, ln, 1), 0).astype(np.float32) for p in planes]
    zmax = float(z[np.isfinite(z)].max())
    monkeypatch.setattr(depth_mod, "STRIPS_ABOVE", 1 << 40)
    monkeypatch.setattr(boundaries, "STRIPS_ABOVE", 1 << 40)
    whole_steps = {p: [a.copy() for a in depth_mod.depth_steps8(z, 0.05, zmax, planar=p)] for p in (True, False)}
    whole_creases = boundaries.normal_creases8(planes, 40.0).copy()
    assert whole_steps[True][0].any() and whole_creases.any()
    assert (whole_steps[True][0] != whole_steps[False][0]).any()  # the plane test drops some steps here
    for strip_px in (shape[1], 3 * shape[1] + 7, 1 << 14):
        monkeypatch.setattr(depth_mod, "STRIPS_ABOVE", 1)
        monkeypatch.setattr(boundaries, "STRIPS_ABOVE", 1)
        monkeypatch.setattr(depth_mod, "STRIP_PX", strip_px)
        monkeypatch.setattr(boundaries, "STRIP_PX", strip_px)
        for p in (True, False):
            near, far = depth_mod.depth_steps8(z, 0.05, zmax, planar=p)
            np.testing.assert_array_equal(near, whole_steps[p][0])
            np.testing.assert_array_equal(far, whole_steps[p][1])
        np.testing.assert_array_equal(boundaries.normal_creases8(planes, 40.0), whole_creases)


def test_smooth_lines_30_to_60_px_wide_keep_their_middle():
    # A box of 2 x margin around each vertex could span three 32 px tiles while only the two at its
    # corners were marked: a wide vertical line lost a tile-wide stretch of its middle (coverage 0).
    for x in range(60, 140, 7):
        e = np.zeros((300, 400), np.float32)
        e[50:250, x] = 1
        e[280, 2:40] = 1  # a second line sets the drawing box's origin
        for width in (40.0, 56.0):
            cov = line_coverage(e, width=width, aa="smooth")
            assert cov[60:240, x - 15:x + 16].min() == 1.0, (x, width)
            assert np.array_equal(cov, _smooth_reference(e > 0, width))
