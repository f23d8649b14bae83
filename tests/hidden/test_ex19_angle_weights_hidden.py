"""Exercise 19: hidden tests (never shipped): a reconstruction with the student's weights."""

import pytest

from volkit.acquire import ct, microscopy
from volkit.course.feedback import assert_close

EX = "ex19_angle_weights"


@pytest.mark.points(2)
def test_tilt_series_reconstruction(load_impl):
    mod = load_impl(EX)
    vol = ct.shepp_logan((32, 32, 2), bounds=((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5)))
    sino = ct.radon(vol, microscopy.tilt_angles(70, 5))
    assert_close(ct.fbp(sino, weights=mod.angle_weights).data, ct.fbp(sino).data, rtol=1e-9, atol=1e-12,
                 name="FBP of a -70..70 degree tilt series with your weights")


@pytest.mark.points(1)
def test_wrap_around_gap_of_an_ordinary_size(load_impl):
    import numpy as np

    mod = load_impl(EX)
    # 5, 40, 70, 110, 150 degrees: gaps 35, 30, 40, 40 and the wrap 5 + 180 - 150 = 35, none wider than 1.5 x the
    # median 35, so each weight is the mean of its two neighbouring gaps, the wrap included (they sum to 180).
    deg = np.array([5.0, 40.0, 70.0, 110.0, 150.0])
    expected = np.deg2rad([0.5 * (35 + 35), 0.5 * (35 + 30), 0.5 * (30 + 40), 0.5 * (40 + 40), 0.5 * (40 + 35)])
    assert_close(np.asarray(mod.angle_weights(np.deg2rad(deg))), expected, rtol=1e-12,
                 name="weights of 5, 40, 70, 110, 150 degrees (the last gap wraps around to the first angle)")
