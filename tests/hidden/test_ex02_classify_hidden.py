"""Exercise 02, hidden tests (never shipped to students): a non-affine transfer function on random data."""

import numpy as np
import pytest

import volkit
from volkit import TransferFunction, Volume
from volkit.course.feedback import assert_close

EX = "ex02_classify"


@pytest.mark.points(2)
@pytest.mark.parametrize("name", ["post", "pre"])
def test_random_data_against_the_reference(load_impl, name):
    mod = load_impl(EX)
    rng = np.random.default_rng(22)
    vol = Volume(rng.uniform(size=(5, 6, 4)), spacing=(0.2, 0.3, 0.5), origin=(1, 2, 3))
    tf = TransferFunction.preset("fire", domain=(0.0, 1.0), density=3.0)
    lo, hi = vol.bounds
    pts = (lo + rng.uniform(size=(7, 9, 3)) * (hi - lo))
    got = getattr(mod, name)(vol, tf, pts, volkit.reconstruct.trilinear)
    ref = getattr(volkit.classify, name)(vol, tf, pts, volkit.reconstruct.trilinear)
    for label, a, b in zip(("value", "sigma_t", "emission"), got, ref):
        # Same operations in another order: rounding only (values < 10).
        assert_close(a, b, atol=1e-12, name=f"{name}: {label} (points of shape (7, 9, 3))")
