"""Physical mapping: optical properties from physical quantities (slide 23).

A transfer function is an *empirical* mapping, chosen by hand. A *physical*
mapping derives the optical properties from what the data measures:

* **soot concentration to optical density**: ``sigma_t = k_e * rho_soot``
  with a mass-specific extinction coefficient ``k_e`` (about 8.7 m^2/g for
  flame soot in the visible; Dobbins, Mulholland and Bryner, "Comparison of a
  fractal smoke optics model with light extinction measurements", Atmospheric
  Environment 28, 1994), and a low single-scattering albedo (soot absorbs);
* **temperature to emitted blackbody radiation**: an absorbing medium at
  temperature T emits ``sigma_a B(lambda, T)`` (Kirchhoff's law), so its volume
  radiance in the slides' convention is ``Lv = (1 - albedo) B(T)``, with
  ``B`` Planck's law, turned into a colour by the CIE 1931 colour-matching
  functions and the sRGB primaries.

The result is high dynamic range: render it, then tone-map
(:func:`volkit.post.reinhard`) with an exposure.
"""

from __future__ import annotations

import numpy as np

from ._errors import VolkitError
from ._transfer import TransferFunction
from ._volume import Volume

__all__ = ["planck", "cie_xyz", "blackbody_xyz", "xyz_to_linear_srgb", "blackbody_rgb", "SmokeMaterial", "classify",
           "smoke_volume"]

H = 6.62607015e-34  # Planck constant, J s
C = 2.99792458e8  # speed of light, m/s
K_B = 1.380649e-23  # Boltzmann constant, J/K
WAVELENGTHS = np.arange(360.0, 831.0, 1.0)  # nm, the visible range of the CIE tables


def planck(wavelength_nm, temperature):
    """Spectral radiance of a black body, W / (sr m^2 nm), at wavelengths in nm and temperatures in K.

    Parameters
    ----------
    wavelength_nm, temperature : arrays (broadcast)

    Returns
    -------
    array
    """
    lam = np.asarray(wavelength_nm, dtype=np.float64) * 1e-9
    T = np.asarray(temperature, dtype=np.float64)
    if np.any(T <= 0):
        raise VolkitError("blackbody temperature must be > 0 K")
    x = H * C / (lam * K_B * T)
    with np.errstate(over="ignore"):
        return 2.0 * H * C * C / lam**5 / np.expm1(x) * 1e-9


def _g(x, mu, s1, s2):
    s = np.where(x < mu, s1, s2)
    return np.exp(-0.5 * ((x - mu) / s) ** 2)


def cie_xyz(wavelength_nm):
    """The CIE 1931 2-degree colour-matching functions, (..., 3).

    Multi-lobe analytic fit of Wyman, Sloan and Shirley, "Simple analytic
    approximations to the CIE XYZ color matching functions", JCGT 2(2), 2013.

    Parameters
    ----------
    wavelength_nm : array

    Returns
    -------
    (..., 3) array
    """
    x = np.asarray(wavelength_nm, dtype=np.float64)
    xb = 1.056 * _g(x, 599.8, 37.9, 31.0) + 0.362 * _g(x, 442.0, 16.0, 26.7) - 0.065 * _g(x, 501.1, 20.4, 26.2)
    yb = 0.821 * _g(x, 568.8, 46.9, 40.5) + 0.286 * _g(x, 530.9, 16.3, 31.1)
    zb = 1.217 * _g(x, 437.0, 11.8, 36.0) + 0.681 * _g(x, 459.0, 26.0, 13.8)
    return np.stack([xb, yb, zb], axis=-1)


def blackbody_xyz(temperature):
    """CIE XYZ of blackbody radiance, ``int B(lambda, T) cmf(lambda) dlambda`` (1 nm steps), shape (..., 3).

    Parameters
    ----------
    temperature : array, K

    Returns
    -------
    (..., 3) array
    """
    T = np.asarray(temperature, dtype=np.float64)
    spec = planck(WAVELENGTHS, T[..., None])  # (..., n)
    return spec @ cie_xyz(WAVELENGTHS) * 1.0  # rectangle rule, 1 nm


_XYZ_TO_SRGB = np.array([[3.2406, -1.5372, -0.4986], [-0.9689, 1.8758, 0.0415], [0.0557, -0.2040, 1.0570]])


def xyz_to_linear_srgb(xyz):
    """Linear sRGB (D65) from CIE XYZ (IEC 61966-2-1); out-of-gamut negatives are clipped to 0.

    Parameters
    ----------
    xyz : (..., 3)

    Returns
    -------
    (..., 3) array
    """
    return np.maximum(np.asarray(xyz, dtype=np.float64) @ _XYZ_TO_SRGB.T, 0.0)


def blackbody_rgb(temperature):
    """Linear sRGB radiance of a black body (same units as :func:`blackbody_xyz`).

    Parameters
    ----------
    temperature : array, K

    Returns
    -------
    (..., 3) array
    """
    return xyz_to_linear_srgb(blackbody_xyz(temperature))


class SmokeMaterial(TransferFunction):
    """Physical mapping of (soot concentration, temperature) to (sigma_t, Lv).

    Parameters
    ----------
    mass_extinction : float
        ``k_e`` in m^2/kg (default 8.7e3, i.e. 8.7 m^2/g, visible-range flame soot).
    albedo : float
        Single-scattering albedo of soot (default 0.25).
    emission_scale : float
        Multiplies the blackbody radiance (an exposure for the emitted light).
    t_range : (float, float)
        Temperatures (K) of the blackbody lookup table (1024 entries, linear interpolation).

    Called with values of shape ``(..., 2)`` -- soot in kg/m^3 and temperature in K --
    it returns ``sigma_t = k_e soot`` (1/m) and ``Lv = (1 - albedo) B_rgb(T) emission_scale``.
    Use it with the classification stage :func:`classify` on a two-channel
    volume (:func:`smoke_volume`).
    """

    def __init__(self, mass_extinction=8.7e3, albedo=0.25, emission_scale=1.0, t_range=(300.0, 3000.0)):
        self.mass_extinction = float(mass_extinction)
        self.albedo_value = float(albedo)
        self.emission_scale = float(emission_scale)
        if self.mass_extinction < 0 or not 0 <= self.albedo_value <= 1 or self.emission_scale < 0:
            raise VolkitError("SmokeMaterial: mass_extinction and emission_scale must be >= 0, albedo in [0, 1]")
        self.t_table = np.linspace(float(t_range[0]), float(t_range[1]), 1024)
        self.rgb_table = blackbody_rgb(self.t_table)
        super().__init__(self._map, domain=(0.0, 1.0), name="smoke (physical)",
                         albedo=(lambda v: np.full(np.shape(v) + (3,), self.albedo_value)) if albedo > 0 else None)

    def _map(self, values):
        values = np.asarray(values, dtype=np.float64)
        if values.shape[-1:] != (2,):
            raise VolkitError("SmokeMaterial expects values of shape (..., 2): (soot kg/m^3, temperature K); "
                              "classify with volkit.physical.classify on a two-channel volume")
        soot, temp = values[..., 0], values[..., 1]
        sigma = self.mass_extinction * np.maximum(soot, 0.0)
        rgb = np.stack([np.interp(temp, self.t_table, self.rgb_table[:, c]) for c in range(3)], axis=-1)
        return sigma, (1.0 - self.albedo_value) * self.emission_scale * rgb

    def __call__(self, values):
        return self._map(values)


def classify(volume, transfer, points, reconstruct):
    """Classification stage for two-channel (soot, temperature) volumes: ``value`` is the soot concentration.

    Parameters
    ----------
    volume : Volume with channels (soot, temperature)
    transfer : SmokeMaterial
        Maps (soot, temperature) to ``sigma_t`` and emission.
    points : (M, 3)
    reconstruct : callable

    Returns
    -------
    value, sigma_t, emission
        As for every classification stage.
    """
    both = reconstruct(volume, points)
    if both.shape[-1:] != (2,):
        raise VolkitError("volkit.physical.classify needs a two-channel volume (soot, temperature); see smoke_volume")
    sigma, emission = transfer(both)
    return both[..., 0], sigma, emission


def smoke_volume(fields) -> Volume:
    """Stack the ``soot`` and ``temperature`` Volumes of :func:`volkit.acquire.simulation.plume_fields` into one.

    Parameters
    ----------
    fields : dict with Volumes ``soot`` and ``temperature``

    Returns
    -------
    Volume (two channels)
    """
    soot, temp = fields["soot"], fields["temperature"]
    if soot.shape != temp.shape:
        raise VolkitError("soot and temperature must share one grid")
    return soot.with_data(np.stack([soot.data, temp.data], axis=-1), name="smoke (soot, temperature)")
