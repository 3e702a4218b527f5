"""Procedural Xuan paper (seed §4.2, Fig. 40): seeding, seamless tiling at any size, layers, fitting."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from npr_comp.errors import ParamError
from npr_comp.ops.paper import paper_fit, xuan_paper


def seam_stats(p: np.ndarray, axis: int) -> tuple[float, float, float]:
    """(wrap-around seam's mean |gradient|, interior mean, interior 99th percentile) across ``axis``.

    The interior statistics are per line (column or row of differences), so
    the seam, one line, is compared with the distribution of single lines.
    """
    b = np.moveaxis(p.astype(np.float64), axis, 0)
    lines = np.abs(np.diff(b, axis=0)).mean(axis=1)
    seam = float(np.abs(b[0] - b[-1]).mean())
    return seam, float(lines.mean()), float(np.percentile(lines, 99))


def test_shape_dtype_range():
    p = xuan_paper((90, 160), seed=1)
    assert p.shape == (90, 160) and p.dtype == np.float32
    assert 0 <= p.min() and p.max() <= 1
    assert 0.8 < p.mean() < 1.0 and p.std() > 0.01


def test_same_seed_same_paper_different_seed_different():
    a = xuan_paper((64, 80), seed=5)
    b = xuan_paper((64, 80), seed=5)
    c = xuan_paper((64, 80), seed=6)
    assert np.array_equal(a, b)
    assert np.abs(a - c).mean() > 0.005
    fa = xuan_paper((64, 80), seed=5, return_fibres=True)[1]
    fc = xuan_paper((64, 80), seed=6, return_fibres=True)[1]
    assert not np.array_equal(fa, fc)


@pytest.mark.parametrize("shape", [(270, 480), (97, 131), (64, 64), (37, 23)])
def test_tiles_without_seams(shape):
    p = xuan_paper(shape, seed=3)
    for axis in (0, 1):
        seam, mean, p99 = seam_stats(p, axis)
        assert seam < 1.5 * mean, (axis, seam, mean)
        assert seam <= p99, (axis, seam, p99)


def test_each_layer_is_periodic():
    for kw in ({"clouds": 0, "grain": 0}, {"fibres": 0, "grain": 0}, {"fibres": 0, "clouds": 0}):
        p = xuan_paper((120, 90), seed=2, fibre_contrast=0.3, **kw)
        for axis in (0, 1):
            seam, mean, p99 = seam_stats(p, axis)
            assert seam < 1.6 * mean and seam <= p99, (kw, axis, seam, mean, p99)


def test_seam_statistic_catches_a_non_periodic_texture():
    rng = np.random.default_rng(0)
    noise = cv2.GaussianBlur(rng.standard_normal((120, 160)).astype(np.float32), (0, 0), 6)
    ramp = noise + np.linspace(0, 1, 160, dtype=np.float32)[None, :]  # not periodic
    seam, mean, p99 = seam_stats(ramp, 1)
    assert seam > 1.5 * mean and seam > p99


def test_fibres_layer():
    p, f = xuan_paper((100, 100), seed=4, return_fibres=True)
    assert f.shape == p.shape and f.dtype == np.float32
    assert 0 <= f.min() and f.max() <= 1 and f.max() > 0.5
    assert 0.005 < (f > 0.1).mean() < 0.5  # thin strands, not a wash
    _, none = xuan_paper((100, 100), seed=4, fibres=0, return_fibres=True)
    assert not none.any()
    darker = xuan_paper((100, 100), seed=4, fibre_contrast=0.5, clouds=0, grain=0)
    assert darker[f > 0.5].mean() < darker[f == 0].mean()


def test_plain_paper_is_flat():
    p = xuan_paper((20, 30), base=0.8, fibres=0, clouds=0, grain=0)
    assert np.all(p == np.float32(0.8))


@pytest.mark.parametrize("shape", [(1, 1), (1, 5), (3, 2)])
def test_tiny_sizes(shape):
    p = xuan_paper(shape, seed=1)
    assert p.shape == shape and np.isfinite(p).all()


def test_bad_params():
    with pytest.raises(ParamError, match="base"):
        xuan_paper((4, 4), base=1.5)
    with pytest.raises(ParamError, match="65536"):
        xuan_paper((0, 4))
    with pytest.raises(ParamError, match="cloud_scale"):
        xuan_paper((4, 4), cloud_scale=0)
    with pytest.raises(ParamError, match="fibre_contrast"):
        xuan_paper((4, 4), fibre_contrast=float("nan"))


def test_paper_fit_tile_and_stretch():
    p = xuan_paper((30, 40), seed=1)
    t = paper_fit(p, (70, 100))
    assert t.shape == (70, 100)
    assert np.array_equal(t[:30, :40], p) and np.array_equal(t[30:60, 40:80], p)
    assert paper_fit(p, (30, 40)) is p
    rgb = np.repeat(p[..., None], 3, 2)
    s = paper_fit(rgb, (15, 20), mode="stretch")
    assert s.shape == (15, 20, 3) and s.dtype == np.float32
    assert abs(float(s.mean()) - float(p.mean())) < 0.01
    with pytest.raises(ParamError, match="tile, stretch"):
        paper_fit(p, (5, 5), mode="mirror")
