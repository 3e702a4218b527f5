"""Grade and Merge: Nuke's formulas, analytic values."""

from __future__ import annotations

import numpy as np
import pytest

from npr_comp.errors import ParamError
from npr_comp.ops.color import MERGE_OPERATIONS, grade, luminance, merge


def px(*v):
    return np.array(v, np.float32).reshape(1, 1, -1)


def test_grade_formula():
    x = px(0.25, 0.5, 1.0)
    out = grade(x, blackpoint=0.1, whitepoint=0.9, lift=0.05, gain=1.2, multiply=1.5, offset=0.01, gamma=1.0)
    a = 1.5 * (1.2 - 0.05) / (0.9 - 0.1)
    b = 0.01 + 0.05 - a * 0.1
    np.testing.assert_allclose(out.ravel(), a * x.ravel() + b, rtol=1e-6)


def test_grade_gamma_only_positive_and_clamp():
    out = grade(px(-0.5, 0.25, 4.0), gamma=2.0)
    np.testing.assert_allclose(out.ravel(), [-0.5, 0.5, 2.0], rtol=1e-6)
    assert grade(px(-0.5, 2.0), clamp=True).ravel().tolist() == [0.0, 1.0]


def test_grade_per_channel_and_errors():
    out = grade(px(1.0, 1.0, 1.0), gain=[1, 2, 3])
    assert out.ravel().tolist() == [1, 2, 3]
    with pytest.raises(ParamError, match="whitepoint"):
        grade(px(1.0), blackpoint=1, whitepoint=1)
    with pytest.raises(ParamError, match="gamma"):
        grade(px(1.0), gamma=0)


@pytest.mark.parametrize("op,expect", [
    ("over", [0.5 + 0.2 * 0.5, 0.5 + 0.2 * 0.5, 0.5 + 0.2 * 0.5, 0.5 + 1.0 * 0.5]),
    ("multiply", [0.1, 0.1, 0.1, 0.5]),
    ("screen", [0.6, 0.6, 0.6, 1.0]),
    ("plus", [0.7, 0.7, 0.7, 1.5]),
    ("min", [0.2, 0.2, 0.2, 0.5]),
    ("max", [0.5, 0.5, 0.5, 1.0]),
    ("mix", [0.5, 0.5, 0.5, 0.5]),
])
def test_merge_operations(op, expect):
    B = px(0.2, 0.2, 0.2, 1.0)
    A = px(0.5, 0.5, 0.5, 0.5)
    np.testing.assert_allclose(merge(B, A, operation=op).ravel(), expect, rtol=1e-6)


def test_merge_mix_and_mask():
    B = px(0.0, 0.0, 0.0, 0.0)
    A = px(1.0, 1.0, 1.0, 1.0)
    np.testing.assert_allclose(merge(B, A, mix=0.25).ravel(), [0.25] * 4)
    np.testing.assert_allclose(merge(B, A, mask=np.array([[0.5]], np.float32)).ravel(), [0.5] * 4)
    assert set(MERGE_OPERATIONS) == {"over", "multiply", "screen", "plus", "min", "max", "mix"}
    with pytest.raises(ParamError, match="shape"):
        merge(B, np.zeros((2, 2, 4), np.float32))


def test_luminance_white_is_one():
    assert luminance(px(1.0, 1.0, 1.0))[0, 0] == pytest.approx(1.0)
