"""Tests of npr_comp.ops.depth: background policies and canonical depth."""

from __future__ import annotations

import numpy as np
import pytest

from npr_comp.errors import ParamError
from npr_comp.ops.depth import AUTO_FAR, background_mask, canonical_depth, parse_depth_background

#          surface  zero  blender-sky  +inf    NaN     negative  -inf     big-but-finite  far-ish
Z = np.array([2.5, 0.0, 1e10, np.inf, np.nan, -3.0, -np.inf, 5e8, 100.0], dtype=np.float32)

EXPECTED = {
    "auto": [False, True, True, True, True, True, True, False, False],
    "zero": [False, True, False, True, True, False, True, False, False],
    "inf": [False, False, False, True, True, False, True, False, False],
}


@pytest.mark.parametrize("policy", list(EXPECTED))
def test_named_policies(policy):
    assert background_mask(Z, background=policy).tolist() == EXPECTED[policy]
    out = canonical_depth(Z, background=policy)
    bg = np.array(EXPECTED[policy])
    assert out.dtype == np.float32 and out.shape == Z.shape
    assert np.all(np.isposinf(out[bg]))
    np.testing.assert_array_equal(out[~bg], Z[~bg])


def test_far_policy():
    assert background_mask(Z, background="far", far=100.0).tolist() == [
        False, False, True, True, True, False, True, True, True]
    with pytest.raises(ParamError, match="far distance"):
        background_mask(Z, background="far")
    with pytest.raises(ParamError, match="far distance"):
        background_mask(Z, background="far", far=-1.0)


@pytest.mark.parametrize("threshold", ["100", "1e2", 100, 100.0])
def test_number_policy(threshold):
    assert background_mask(Z, background=threshold).tolist() == [
        False, False, True, True, True, False, True, True, True]


def test_nan_is_background_always():
    z = np.full((2, 2), np.nan)
    for policy in ("auto", "zero", "inf", "1e5"):
        assert background_mask(z, background=policy).all()
    assert background_mask(z, background="far", far=10).all()


def test_auto_threshold_constant():
    assert AUTO_FAR == 1e9
    z = np.array([AUTO_FAR * 0.999, AUTO_FAR])
    assert background_mask(z).tolist() == [False, True]


def test_float16_and_integer_inputs():
    z16 = np.array([[1.5, 0.0, np.inf]], dtype=np.float16)
    out = canonical_depth(z16)
    assert out.dtype == np.float32 and out.tolist() == [[1.5, np.inf, np.inf]]
    zi = np.array([0, 3, 7])
    assert canonical_depth(zi, background="zero").tolist() == [np.inf, 3.0, 7.0]


def test_copy_not_view():
    z = np.array([1.0, 0.0], dtype=np.float32)
    out = canonical_depth(z)
    assert out is not z and z.tolist() == [1.0, 0.0]
    assert canonical_depth(np.zeros((0, 3))).shape == (0, 3)


@pytest.mark.parametrize("bad", ["sky", "", "-5", "0", "nan", "inf-ish", None, True, [1]])
def test_bad_policies(bad):
    with pytest.raises(ParamError):
        parse_depth_background(bad)  # type: ignore[arg-type]


def test_parse():
    assert parse_depth_background(" ZERO ") == "zero"
    assert parse_depth_background("2.5e3") == 2500.0
