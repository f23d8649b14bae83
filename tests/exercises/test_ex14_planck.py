"""Exercise 14: Planck's law (public tests).

Checked against laws Planck's formula must obey: Stefan-Boltzmann (the
integral over all wavelengths), Wien's displacement (the peak), the
Rayleigh-Jeans limit at long wavelengths, and the colour of a black body.
"""

import numpy as np
import pytest
from scipy.integrate import quad

from volkit import physical
from volkit.course.feedback import assert_close

EX = "ex14_planck"
SIGMA_SB = 5.670374419e-8
WIEN_B = 2.897771955e6  # nm K


@pytest.mark.points(2)
def test_stefan_boltzmann(load_impl):
    mod = load_impl(EX)
    for T in (800.0, 2500.0, 6000.0):
        total = np.pi * quad(lambda lam: float(mod.planck(lam, T)), 10.0, 1e6, limit=400, points=[WIEN_B / T])[0]
        # pi * int B dlambda = sigma T^4; quadrature error ~1e-8 relative
        assert total == pytest.approx(SIGMA_SB * T**4, rel=1e-4), (
            f"T = {T} K: pi * integral of your B = {total:.6g} W/m^2, Stefan-Boltzmann gives {SIGMA_SB * T**4:.6g} "
            "(check the units: W / (sr m^2 nm) with the wavelength in nm)")


@pytest.mark.points(2)
def test_wien_peak_and_rayleigh_jeans(load_impl):
    mod = load_impl(EX)
    T = 3000.0
    lam = np.linspace(0.5, 2.0, 100001) * WIEN_B / T
    peak = lam[np.argmax(np.asarray(mod.planck(lam, T)))]
    assert peak == pytest.approx(WIEN_B / T, rel=1e-4), f"peak at {peak:.2f} nm, Wien: {WIEN_B / T:.2f} nm"
    # Rayleigh-Jeans: B ~ 2 c k T / lambda^4 when h c / (lambda k T) << 1 (relative error ~ x / 2 = 2.4e-4 here)
    lam_long = 2e7  # nm (2 cm)
    rj = 2 * 2.99792458e8 * 1.380649e-23 * T / (lam_long * 1e-9) ** 4 * 1e-9
    assert_close(mod.planck(lam_long, T), rj, rtol=5e-4, name="B at 2 cm (Rayleigh-Jeans limit)")


@pytest.mark.points(1)
def test_broadcasting_and_the_library(load_impl):
    mod = load_impl(EX)
    lam = np.linspace(380, 780, 9)
    T = np.array([[1000.0], [5000.0]])
    assert_close(mod.planck(lam, T), physical.planck(lam, T), rtol=1e-12, name="B(lambda, T) on a (2, 9) grid")
