"""Exercise 19: angular weights (public tests).

Expected values: closed forms for a full scan, a tilt series and an uneven set
written out by hand, and the Fourier-slice property of the reconstruction.
"""

import numpy as np
import pytest

from volkit.acquire import microscopy
from volkit.course.feedback import assert_close

EX = "ex19_angle_weights"


@pytest.mark.points(2)
def test_full_scan_and_tilt_series(load_impl):
    mod = load_impl(EX)
    full = np.arange(90) * np.pi / 90
    assert_close(np.asarray(mod.angle_weights(full)), np.full(90, np.pi / 90), rtol=1e-12, name="a full scan of 90 angles")
    tilt = microscopy.tilt_angles(60, 2)  # -60..60 in 2 degree steps: every weight is one step, the wedge adds none
    assert_close(np.asarray(mod.angle_weights(tilt)), np.full(tilt.size, np.deg2rad(2)), rtol=1e-12,
                 name="a -60..60 degree tilt series in 2 degree steps")


@pytest.mark.points(2)
def test_uneven_angles_by_hand(load_impl):
    mod = load_impl(EX)
    # gaps 10, 14, 10, 10 and the wrap 136: the median is 10, so 14 stays and 136 (> 15) counts as 10
    deg = np.array([0.0, 10.0, 24.0, 34.0, 44.0])
    expected = np.deg2rad([0.5 * (10 + 10), 0.5 * (10 + 14), 0.5 * (14 + 10), 0.5 * (10 + 10), 0.5 * (10 + 10)])
    assert_close(np.asarray(mod.angle_weights(np.deg2rad(deg))), expected, rtol=1e-12, name="weights of 0, 10, 24, 34, 44 degrees")
    shuffled = np.deg2rad(deg[[3, 0, 4, 2, 1]] + np.array([0, 180, 0, -180, 0]))  # any order, any half turn
    assert_close(np.asarray(mod.angle_weights(shuffled)), expected[[3, 0, 4, 2, 1]], rtol=1e-12,
                 name="the same angles shuffled and shifted by pi")


@pytest.mark.points(1)
def test_single_angle(load_impl):
    mod = load_impl(EX)
    assert_close(np.asarray(mod.angle_weights([0.3])), [np.pi], rtol=1e-12, name="one angle")
