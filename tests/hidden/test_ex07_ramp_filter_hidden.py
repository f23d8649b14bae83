"""Exercise 07, hidden tests (never shipped to students): linearity, extra axes, an odd detector count."""

import numpy as np
import pytest

from volkit.acquire import ct
from volkit.course.feedback import assert_close, assert_close_to_one_of

EX = "ex07_ramp_filter"


@pytest.mark.points(1)
def test_linear_in_the_projections(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(31)
    a, b = rng.normal(size=(5, 37)), rng.normal(size=(5, 37))
    lhs = np.asarray(mod.ramp_filter(2.0 * a - 3.0 * b, 0.5))
    rhs = 2.0 * np.asarray(mod.ramp_filter(a, 0.5)) - 3.0 * np.asarray(mod.ramp_filter(b, 0.5))
    # a linear filter: equal up to FFT rounding (~1e-15 relative of the inputs' size)
    assert_close(lhs, rhs, atol=1e-10, name="ramp_filter(2a - 3b) vs 2 ramp_filter(a) - 3 ramp_filter(b)")


@pytest.mark.points(1)
def test_odd_detector_and_extra_axis_match_the_library(load_impl):
    mod = load_impl(EX)
    p = np.random.default_rng(32).normal(size=(4, 33, 3))  # slices stacked on a third axis
    # Without a window every padded length >= 2 n gives the same linear convolution: rounding only.
    assert_close(np.asarray(mod.ramp_filter(p, 0.3, "ramp")), ct.ramp_filter(p, 0.3, "ramp"), atol=1e-10,
                 name="ramp_filter without a window, 33 bins, 3 slices")
    # A window is sampled at the padded length's frequencies: any allowed length (2 n .. 8 n, powers of two).
    sizes = sorted(set(range(66, 265)) | {2**k for k in range(7, 15)})
    assert_close_to_one_of(np.asarray(mod.ramp_filter(p, 0.3, "shepp-logan")),
                           {s: ct.ramp_filter(p, 0.3, "shepp-logan", size=s) for s in sizes}, atol=1e-10,
                           name="ramp_filter with window 'shepp-logan', 33 bins, 3 slices", what="padded length")
