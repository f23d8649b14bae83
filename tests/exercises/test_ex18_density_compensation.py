"""Exercise 18: density compensation for radial MRI (public tests).

Expected values: the weights of a small trajectory written out by hand, the
area they must add up to, and the reconstruction they give.
"""

import numpy as np
import pytest

from volkit.acquire import mri
from volkit.course.feedback import assert_close

EX = "ex18_density_compensation"


@pytest.mark.points(2)
def test_weights_of_a_small_trajectory(load_impl):
    mod = load_impl(EX)
    nu = mri.radial_trajectory(4, 8)  # d = 1/8, radii (j - 4) / 8 for j = 0..7, spokes pi/4 apart
    d = 1 / 8
    r = np.abs(np.arange(8) - 4) / 8
    expected = np.where(r > 0, r * (np.pi / 4) * d, np.pi * d**2 / 16)
    assert_close(np.asarray(mod.density_compensation(nu)), np.broadcast_to(expected, (4, 8)), rtol=1e-12, atol=1e-15,
                 name="weights of 4 spokes x 8 samples", inputs=dict(n_spokes=4, n_readout=8))


@pytest.mark.points(2)
def test_weights_tile_the_sampled_disc(load_impl):
    """The weights tile annuli of width d around the centre: on the full side (j > n/2) they reach radius
    (n/2 - 1/2) d and on the other side (n/2 + 1/2) d, so the sum is the mean of those two half discs."""
    mod = load_impl(EX)
    n = 64
    w = np.asarray(mod.density_compensation(mri.radial_trajectory(90, n)))
    d = 1 / n
    expected = 0.5 * np.pi * ((0.5 * n - 0.5) * d) ** 2 + 0.5 * np.pi * ((0.5 * n + 0.5) * d) ** 2
    assert_close(w.sum(), expected, rtol=1e-12, name="sum of the weights (the area of the sampled disc)")


@pytest.mark.points(2)
def test_reconstruction_with_your_weights(load_impl):
    mod = load_impl(EX)
    slab = ((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5))
    img = mri.spin_echo(mri.mri_phantom((32, 32, 2), bounds=slab), 500, 15)
    k = mri.radial_kspace(img, 60)
    assert_close(mri.gridding(k, density=mod.density_compensation).data, mri.gridding(k).data, rtol=1e-9, atol=1e-12,
                 name="gridding reconstruction with your density compensation")
