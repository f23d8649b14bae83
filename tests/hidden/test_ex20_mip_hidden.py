"""Exercise 20, hidden tests (never shipped to students): negative data, and where the maximum is sampled."""

import numpy as np
import pytest

import volkit
from volkit import project
from volkit.acquire import gaussian_blobs, linear_ramp
from volkit.course.feedback import assert_close
from volkit.march import intersect_box

EX = "ex20_mip"


def _field(vol):
    tf = volkit.TransferFunction.from_points([-10.0, 10.0], [0.0, 1.0], [[0, 0, 0], [1, 1, 1]])
    return lambda points: volkit.classify.post(vol, tf, points, volkit.reconstruct.trilinear)


@pytest.mark.points(1)
def test_negative_data_has_a_negative_maximum(load_impl):
    """f = x - 5 < 0 everywhere: the maximum is f at the last midpoint, -4.1 at step 0.2 (x = 0.9), not 0."""
    mod = load_impl(EX)
    vol = linear_ramp(shape=(5, 5, 5), gradient=(1.0, 0.0, 0.0), offset=-5.0)
    o, d = np.array([-3.0, 0.0, 0.3]), np.array([1.0, 0.0, 0.0])
    te, tx = intersect_box(o[None], d[None], *vol.bounds)
    value, samples = mod.mip_ray(_field(vol), o, d, float(te[0]), float(tx[0]), 0.2)
    assert samples == 10
    assert_close(value, -4.1, atol=1e-12, name="MIP of f = x - 5 (all values negative)")


@pytest.mark.points(1)
def test_midpoints_not_interval_starts(load_impl):
    """A narrow Gaussian between two samples: the midpoints' maximum (the reference) differs from the interval
    starts' by far more than rounding, on several rays, and the last interval's midpoint counts."""
    mod = load_impl(EX)
    vol = gaussian_blobs(shape=(33, 33, 33), centers=[[0.23, 0.0, 0.0]], sigmas=[0.06])
    field = _field(vol)
    for y in (0.0, 0.03, -0.05):
        o, d = np.array([-3.0, y, 0.0]), np.array([1.0, 0.0, 0.0])
        te, tx = intersect_box(o[None], d[None], *vol.bounds)
        value, samples = mod.mip_ray(field, o, d, float(te[0]), float(tx[0]), 0.14)
        ref = project.mip(field, o[None], d[None], te, tx, 0.14, np.zeros(3))
        assert samples == ref.samples[0]
        assert_close(value, ref.value[0], atol=1e-12, name=f"MIP of a narrow blob, ray at y = {y}")


@pytest.mark.points(1)
def test_a_remainder_above_the_rounding_allowance_is_an_interval(load_impl):
    """A chord of 8 steps and 1e-9 (4e-9 steps): more than the 1e-9 * step the docstring allows for rounding,
    so it is a ninth, tiny interval (volkit.march.interval_count counts 9 too); step 0.25 is exact in binary."""
    mod = load_impl(EX)
    vol = linear_ramp(shape=(5, 5, 5), gradient=(1.0, 0.0, 0.0))
    o, d = np.array([-1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    value, samples = mod.mip_ray(_field(vol), o, d, 0.0, 2.0 + 1e-9, 0.25)
    assert samples == int(volkit.march.interval_count(0.0, 2.0 + 1e-9, 0.25)) == 9, samples
