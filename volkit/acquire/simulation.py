"""A simulation field: a buoyant smoke plume above a fire, with soot density and temperature.

The mean plume follows the similarity solution of Morton, Taylor & Turner for
a point source of buoyancy in a calm atmosphere: it widens linearly with
height, ``b = (6 alpha / 5) z``, its vertical velocity falls like ``z**(-1/3)``
and its buoyancy (temperature excess) like ``z**(-5/3)``. The cross-section
profiles are Gaussian with 1/e radius ``b``: the velocity profile carries the
volume flux of the classic top-hat solution, and the centreline soot and
temperature excess are set so that the soot and buoyancy fluxes through every
horizontal plane equal those of the source (conservation, which the tests
check). Near the source the temperature excess is large and the Boussinesq
model is only qualitative there. A seeded fractal noise
modulates soot and temperature to mimic turbulent eddies.

Units: metres, kelvin, seconds; soot is a mass concentration in kg/m^3.

References
----------
B. R. Morton, G. I. Taylor, J. S. Turner, "Turbulent gravitational convection from maintained
and instantaneous sources", Proc. R. Soc. Lond. A 234, 1956.
G. Heskestad, "Fire plumes, flame height and air entrainment", SFPE Handbook of Fire Protection
Engineering, 2016 (virtual origin, alpha about 0.1).
"""

from __future__ import annotations

import numpy as np

from .._errors import VolkitError, check_positive
from .._volume import Volume
from .noise import PERLIN_BOUND, fbm
from .procedural import grid

__all__ = ["plume_fields", "smoke_plume", "PLUME_BOUNDS"]

PLUME_BOUNDS = ((-0.6, -0.6, 0.0), (0.6, 0.6, 1.6))
G = 9.81  # m/s^2
RHO_AIR, CP_AIR = 1.2, 1005.0  # kg/m^3, J/(kg K)


def _profiles(height, heat_release, alpha, ambient, soot_rate):
    """Plume radius b (m), centreline velocity w (m/s), temperature excess dT (K), soot c (kg/m^3) at height."""
    f0 = G * heat_release / (RHO_AIR * CP_AIR * ambient)  # buoyancy flux, m^4/s^3
    b = 1.2 * alpha * height
    w = (5.0 / (6.0 * alpha)) * (9.0 * alpha * f0 / (10.0 * np.pi)) ** (1.0 / 3.0) * height ** (-1.0 / 3.0)
    area_flux = np.pi * b * b * w  # volume flux of the Gaussian velocity profile, m^3/s
    # With Gaussian profiles of equal width, int w c dA = area_flux * c / 2: the factor 2
    # makes the buoyancy and soot fluxes through every horizontal plane equal those of the source.
    dT = 2.0 * ambient * (f0 / area_flux) / G  # Boussinesq: g' = g dT / T_ambient
    c = 2.0 * soot_rate / area_flux
    return b, w, dT, c


def plume_fields(shape=(40, 40, 56), bounds=PLUME_BOUNDS, heat_release=20e3, alpha=0.1, virtual_origin=-0.5,
                 ambient=293.0, soot_rate=2e-4, turbulence=0.35, seed=0):
    """Soot, temperature and vertical velocity of a fire plume, as three Volumes (z is up).

    Parameters
    ----------
    shape, bounds :
        Grid nodes and corners in metres; the plume axis is x = y = 0.
    heat_release : float
        Convective heat release rate Q of the fire in watts (20 kW: a waste-paper basket).
    alpha : float
        Entrainment coefficient (about 0.1 for plumes).
    virtual_origin : float
        Height of the virtual point source in metres, below the domain (z0 < min z).
    ambient : float
        Ambient temperature in kelvin.
    soot_rate : float
        Soot mass flux leaving the fire in kg/s.
    turbulence : float
        Relative amplitude of the seeded fractal modulation (0: the smooth mean plume, whose soot
        flux through every horizontal plane equals ``soot_rate``).
    seed : int
        Seed of the turbulence.

    Returns
    -------
    dict of Volume
        ``soot`` (kg/m^3), ``temperature`` (K), ``velocity`` (m/s, vertical).
    """
    check_positive(heat_release, "heat_release", "watts")
    check_positive(alpha, "alpha")
    check_positive(ambient, "ambient", "kelvin")
    if soot_rate < 0 or turbulence < 0:
        raise VolkitError("soot_rate and turbulence must be >= 0")
    pts, spacing, origin = grid(shape, bounds)
    height = pts[..., 2] - float(virtual_origin)
    if np.any(height <= 0):
        raise VolkitError(f"virtual_origin {virtual_origin} m must lie below the domain (z >= {origin[2]} m)")
    b, w, dT, c = _profiles(height, heat_release, alpha, ambient, soot_rate)
    shape_r = np.exp(-(pts[..., 0] ** 2 + pts[..., 1] ** 2) / (b * b))
    mod = 1.0
    if turbulence:
        # eddies scale with the plume width: noise frequency in units of the local radius
        q = pts / np.maximum(b, 1e-6)[..., None] * 0.5
        q[..., 2] = pts[..., 2] * 4.0
        mod = np.clip(1.0 + float(turbulence) * fbm(q, frequency=1.0, octaves=4, seed=seed) / PERLIN_BOUND, 0.0, None)
    mk = lambda d, n: Volume(d, spacing=spacing, origin=origin, name=n)  # noqa: E731
    return {
        "soot": mk(c * shape_r * mod, "soot"),
        "temperature": mk(ambient + dT * shape_r * mod, "temperature"),
        "velocity": mk(w * shape_r, "velocity"),
    }


def smoke_plume(shape=(40, 40, 56), bounds=PLUME_BOUNDS, quantity="soot", heat_release=20e3, alpha=0.1,
                virtual_origin=-0.5, ambient=293.0, soot_rate=2e-4, turbulence=0.35, seed=0) -> Volume:
    """Generator: one field of :func:`plume_fields` (``quantity`` = soot kg/m^3, temperature K or velocity m/s).

    Parameters
    ----------
    shape : 3 ints
        Nodes per axis.
    bounds : ((x0, y0, z0), (x1, y1, z1))
        The first and last nodes' positions.
    quantity : "soot", "temperature" or "velocity"
    heat_release, alpha, virtual_origin, ambient, soot_rate, turbulence, seed
        As for :func:`plume_fields`.

    Returns
    -------
    Volume
    """
    fields = plume_fields(shape, bounds, heat_release, alpha, virtual_origin, ambient, soot_rate, turbulence, seed)
    if quantity not in fields:
        raise VolkitError(f"smoke_plume quantity must be one of {sorted(fields)}, got {quantity!r}")
    return fields[quantity]
