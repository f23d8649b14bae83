"""Exercise 14: Planck's law

Write the spectral radiance of a black body, with the signature of
:func:`volkit.physical.planck`. The physical mapping of lesson 11 turns a
temperature into emitted light with it.
"""

import numpy as np

LESSON = "lessons/11_physical_mapping.py"

H = 6.62607015e-34  # Planck constant, J s
C = 2.99792458e8  # speed of light, m/s
K_B = 1.380649e-23  # Boltzmann constant, J/K


def planck(wavelength_nm, temperature):
    """Spectral radiance B(lambda, T) in W / (sr m^2 nm).

    Parameters
    ----------
    wavelength_nm : array_like, wavelengths in nanometres
    temperature : array_like, temperatures in kelvin (> 0); broadcasts with the wavelengths

    Notes
    -----
    ``B = 2 h c^2 / lambda^5 / (exp(h c / (lambda k T)) - 1)`` with lambda in
    metres gives W / (sr m^2 m); multiply by 1e-9 for "per nanometre". Use
    ``np.expm1`` for the denominator: it is accurate where the exponent is small.
    """
    # BEGIN SOLUTION
    lam = np.asarray(wavelength_nm, dtype=np.float64) * 1e-9
    T = np.asarray(temperature, dtype=np.float64)
    with np.errstate(over="ignore"):
        return 2.0 * H * C * C / lam**5 / np.expm1(H * C / (lam * K_B * T)) * 1e-9
    # END SOLUTION
