"""Tests of srhc_drake.core.floats: exp_or_zero is math.exp, with the underflow answered directly."""

from __future__ import annotations

import math

import numpy as np

from srhc_drake.core.floats import EXP_ZERO_BELOW, exp_or_zero


def test_exp_or_zero_is_exp_above_the_threshold():
    ys = np.concatenate([np.linspace(EXP_ZERO_BELOW, 700.0, 2001), [-745.2, -745.0, -708.5, 0.0]])
    for y in ys:
        assert exp_or_zero(float(y)) == math.exp(float(y))


def test_exp_or_zero_is_zero_below_the_threshold_where_exp_is_zero():
    # e^-800 ≈ 3.6e-348 is ~1e24 times below half the smallest subnormal: every exp gives +0.0
    for y in (-800.0000001, -801.0, -1e3, -1e5, -1e300, -math.inf):
        got = exp_or_zero(y)
        assert got == 0.0 and math.copysign(1.0, got) == 1.0
        assert math.exp(y) == 0.0


def test_exp_or_zero_passes_nan_and_large_arguments():
    assert math.isnan(exp_or_zero(math.nan))
    assert exp_or_zero(800.0) == math.inf
