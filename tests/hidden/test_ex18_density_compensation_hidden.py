"""Exercise 18: hidden tests (never shipped): odd readouts, golden-angle spokes, one spoke."""

import numpy as np
import pytest

from volkit.acquire import mri
from volkit.course.feedback import assert_close

EX = "ex18_density_compensation"


@pytest.mark.points(1)
@pytest.mark.parametrize("spokes, readout, golden", [(7, 9, False), (13, 32, True), (1, 4, False)])
def test_matches_the_reference(load_impl, spokes, readout, golden):
    mod = load_impl(EX)
    nu = mri.radial_trajectory(spokes, readout, golden)
    assert_close(np.asarray(mod.density_compensation(nu)), mri.density_compensation(nu), rtol=1e-12, atol=1e-15,
                 name=f"weights of {spokes} spokes x {readout} samples{' (golden angle)' if golden else ''}")
