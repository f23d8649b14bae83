"""Exercise 14, hidden tests (never shipped to students): the Wien limit and monotonicity in T."""

import numpy as np
import pytest

from volkit.course.feedback import assert_close

EX = "ex14_planck"


@pytest.mark.points(1)
def test_wien_approximation_at_short_wavelengths(load_impl):
    mod = load_impl(EX)
    # h c / (lambda k T) = 14.4 at 500 nm and 2000 K: exp(-x) corrections below 1e-6
    h, c, k = 6.62607015e-34, 2.99792458e8, 1.380649e-23
    lam, T = 500.0, 2000.0
    x = h * c / (lam * 1e-9 * k * T)
    wien = 2 * h * c * c / (lam * 1e-9) ** 5 * np.exp(-x) * 1e-9
    assert_close(mod.planck(lam, T), wien, rtol=1e-6, name="B(500 nm, 2000 K) vs Wien's approximation")


@pytest.mark.points(1)
def test_hotter_is_brighter_at_every_wavelength(load_impl):
    mod = load_impl(EX)
    lam = np.linspace(300, 3000, 50)
    b = np.asarray(mod.planck(lam[None, :], np.array([[800.0], [1600.0], [3200.0]])))
    assert np.all(np.diff(b, axis=0) > 0), "B must increase with temperature at every wavelength"
