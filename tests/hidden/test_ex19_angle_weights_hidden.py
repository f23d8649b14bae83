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
