"""Acquisition stage: where volume data comes from (slides 9, 14, 16).

* :mod:`volkit.acquire.procedural` -- analytic fields and seeded fractal fog;
* :mod:`volkit.acquire.noise` -- Perlin gradient noise and fBm;
* :mod:`volkit.acquire.ct` -- head phantom, Radon transform, photon noise, filtered back-projection;
* :mod:`volkit.acquire.mri` -- tissue phantom, k-space, undersampling, Rician noise;
* :mod:`volkit.acquire.pet` -- tracer activity, attenuation, Poisson coincidences, MLEM reconstruction;
* :mod:`volkit.acquire.ultrasound` -- B-mode: scatterers, pulse-echo PSF, envelope, speckle;
* :mod:`volkit.acquire.microscopy` -- confocal point-spread function and Poisson noise;
* :mod:`volkit.acquire.simulation` -- a buoyant smoke plume (soot and temperature).

Every generator returns a :class:`volkit.Volume`, takes a ``seed`` where it is
random and documents its units. :data:`GENERATORS` maps the names a scene
file uses (``[volume] generator = "shepp_logan"``) to the functions.
"""

from . import ct, microscopy, mri, noise, pet, simulation, ultrasound
from .procedural import (
    GENERATORS,
    constant,
    exponential_fog,
    gaussian_blobs,
    generate,
    linear_ramp,
    marschner_lobb,
    perlin_fog,
)
from .ct import ct_scan, shepp_logan
from .microscopy import confocal_beads
from .mri import mri_spin_echo
from .pet import pet_mlem
from .simulation import smoke_plume
from .ultrasound import bmode

__all__ = [
    "GENERATORS",
    "generate",
    "constant",
    "linear_ramp",
    "gaussian_blobs",
    "exponential_fog",
    "marschner_lobb",
    "perlin_fog",
    "shepp_logan",
    "ct_scan",
    "mri_spin_echo",
    "pet_mlem",
    "bmode",
    "confocal_beads",
    "smoke_plume",
    "ct",
    "mri",
    "pet",
    "ultrasound",
    "microscopy",
    "simulation",
    "noise",
]
