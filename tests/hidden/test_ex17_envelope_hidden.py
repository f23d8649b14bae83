"""Exercise 17: hidden tests (never shipped): short and odd signals, and linearity in the amplitude."""

import numpy as np
import pytest
from scipy.signal import hilbert

from volkit.course.feedback import assert_close

EX = "ex17_envelope"


@pytest.mark.points(1)  # per length: 5 points in all
@pytest.mark.parametrize("n", [1, 2, 3, 7, 10])
def test_short_signals_match_scipy(load_impl, n):
    mod = load_impl(EX)
    x = np.random.default_rng(n).standard_normal((3, n))
    assert_close(mod.envelope(x), np.abs(hilbert(x, axis=-1)), atol=1e-12, name=f"envelope of {n}-sample signals")


@pytest.mark.points(1)
def test_envelope_scales_with_the_amplitude(load_impl):
    mod = load_impl(EX)
    x = np.random.default_rng(0).standard_normal((4, 4, 33))
    assert_close(mod.envelope(-3.0 * x), 3.0 * np.asarray(mod.envelope(x)), rtol=1e-12, atol=1e-12,
                 name="envelope(-3 x) = 3 envelope(x)")
