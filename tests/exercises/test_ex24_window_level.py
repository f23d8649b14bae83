"""Exercise 24: the window/level of a CT slice (public tests).

Expected values from the closed form: a value at ``level + u * window`` shows ``u + 1/2`` inside the window and
0 or 1 beyond its ends (dyadic ``u``, windows and levels: exact in binary, so the comparisons are exact or at one
rounding of an O(1) number, 1e-15).
"""

import numpy as np
import pytest

from volkit import slices
from volkit.acquire import ct
from volkit.course.feedback import assert_close

EX = "ex24_window_level"


@pytest.mark.points(2)
def test_the_brain_window_in_hounsfield_units(load_impl):
    """W80/L40: 0 HU black, 40 HU mid-grey, 80 HU white, linear between (20 HU a quarter, 70 HU seven eighths)."""
    mod = load_impl(EX)
    hu = np.array([0.0, 20.0, 40.0, 70.0, 80.0])
    out = mod.window_level(hu, 80.0, 40.0)
    assert_close(out, [0.0, 0.25, 0.5, 0.875, 1.0], atol=0.0, name="brain window W80/L40", inputs=hu,
                 input_names=["HU"])


@pytest.mark.points(2)
def test_values_beyond_the_ends_are_clipped(load_impl):
    """Bone W1800/L400 shows [-500, 1300] HU: air (-1000 HU) and anything below -500 black, metal white."""
    mod = load_impl(EX)
    hu = np.array([-1000.0, -600.0, -500.0, 1300.0, 1400.0, 3000.0])
    out = mod.window_level(hu, 1800.0, 400.0)
    assert_close(out, [0.0, 0.0, 0.0, 1.0, 1.0, 1.0], atol=0.0, name="bone window W1800/L400 beyond its ends",
                 inputs=hu, input_names=["HU"])


@pytest.mark.points(1)
def test_a_negative_level(load_impl):
    """The lung window W1500/L-600 shows [-1350, 150] HU: -600 HU mid-grey, -975 HU a quarter."""
    mod = load_impl(EX)
    hu = np.array([-1350.0, -975.0, -600.0, -225.0, 150.0])
    out = mod.window_level(hu, 1500.0, -600.0)
    assert_close(out, [0.0, 0.25, 0.5, 0.75, 1.0], atol=1e-15, name="lung window W1500/L-600", inputs=hu,
                 input_names=["HU"])


@pytest.mark.points(2)
def test_a_ct_slice_keeps_its_shape(load_impl):
    """An axial slice of the Shepp-Logan head in 1/cm through the brain window in 1/cm: the closed form pixel by
    pixel, in [0, 1], the image's shape (float64)."""
    mod = load_impl(EX)
    plane = slices.slice_plane(ct.shepp_logan((16, 16, 16)), "axial", 8).image
    w, c = slices.preset_window("brain", units="mu")
    out = mod.window_level(plane, w, c)
    assert isinstance(out, np.ndarray) and out.shape == plane.shape and out.dtype == np.float64, (
        f"a {plane.shape} float64 image in, the same out; got {type(out).__name__} {getattr(out, 'shape', '')}")
    want = np.clip((plane - (c - w / 2)) / w, 0.0, 1.0)
    # the same formula evaluated in another order: a few roundings of O(1) numbers
    assert_close(out, want, atol=1e-12, name="brain window on an axial Shepp-Logan slice (1/cm)")
    assert 0 < np.count_nonzero((want > 0) & (want < 1)) < want.size, "the slice has grey pixels and clipped ones"
