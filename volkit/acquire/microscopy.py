"""Microscopy: confocal blur and photon noise; electron tomography's missing wedge (slide 9).

A confocal microscope records the specimen's fluorophore density convolved
with its point-spread function, which is about three times longer along the
optical axis (z) than across it, and counts photons, so the noise is Poisson.
The PSF is modelled as an anisotropic Gaussian with the widths of an ideal
confocal microscope.

Electron tomography (and cryo-EM tomography) tilts the specimen in the beam
and records projections, like CT (:mod:`volkit.acquire.ct`), but the holder
cannot tilt beyond about +-60 to 70 degrees. By the Fourier slice theorem each
projection fills one line through the origin of the slice's Fourier
transform, so a *missing wedge* of directions is never measured: features
elongate along the beam and edges parallel to it vanish
(:func:`electron_tomography`).

References
----------
J. Frank (ed.), "Electron Tomography", 2nd ed., Springer 2006 (ch. 1, the missing wedge).
B. Zhang, J. Zerubia, J.-C. Olivo-Marin, "Gaussian approximations of fluorescence microscope
point-spread function models", Applied Optics 46(10), 2007 (confocal PSF widths below).
J. B. Pawley (ed.), "Handbook of Biological Confocal Microscopy", 3rd ed., Springer 2006.
"""

from __future__ import annotations

import numpy as np

from .._errors import VolkitError, check_positive, check_seed
from .._volume import Volume
import volkit.acquire.ct as ct
from .procedural import grid

__all__ = ["confocal_psf_sigma", "blur_psf", "confocal", "fluorescent_beads", "tilt_angles", "electron_tomography"]

MICRO_BOUNDS = ((-5.0, -5.0, -5.0), (5.0, 5.0, 5.0))


def confocal_psf_sigma(wavelength=0.52, na=1.4, refractive_index=1.518):
    """Gaussian widths ``(sigma_xy, sigma_z)`` in micrometres of a confocal PSF (Zhang et al. 2007, table 1).

    ``sigma_xy = 0.21 lambda / NA`` and ``sigma_z = 0.66 lambda n / NA^2`` for a
    small pinhole and emission wavelength ``lambda`` in micrometres; about
    0.08 um and 0.27 um for green light through an oil objective.

    Parameters
    ----------
    wavelength : float
        Emission wavelength in micrometres (default 0.52, green).
    na : float
        Numerical aperture of the objective (default 1.4, oil immersion); smaller than ``refractive_index``.
    refractive_index : float
        Refractive index of the immersion medium (default 1.518, immersion oil).

    Returns
    -------
    sigma_xy : float
        Lateral standard deviation in micrometres.
    sigma_z : float
        Axial standard deviation (along the optical axis) in micrometres.
    """
    lam = check_positive(wavelength, "wavelength", "micrometres")
    na = check_positive(na, "na")
    n = check_positive(refractive_index, "refractive_index")
    if na >= n:
        raise VolkitError(f"numerical aperture {na} must be smaller than the refractive index {n}")
    return 0.21 * lam / na, 0.66 * lam * n / na**2


def blur_psf(volume: Volume, sigma) -> Volume:
    """Convolve with a Gaussian PSF of world-unit standard deviations ``sigma`` (number or (sx, sy, sz)).

    The kernel is normalised (brightness preserved) and the border is zero
    outside the volume (light from outside the field of view is not seen).

    Parameters
    ----------
    volume : Volume
        Scalar volume (fluorophore density); its spacing converts ``sigma`` to voxels.
    sigma : float or array_like, shape (3,)
        Standard deviations along x, y, z in world units (micrometres for a specimen), each >= 0;
        0 leaves that axis unblurred.

    Returns
    -------
    Volume
        The blurred volume on the same grid (kernel truncated at 4 sigma).
    """
    from scipy.ndimage import gaussian_filter

    sig = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (3,))
    if np.any(sig < 0) or not np.all(np.isfinite(sig)):
        raise VolkitError(f"PSF sigma must be >= 0 world units per axis, got {sig.tolist()}")
    out = gaussian_filter(volume.data, sigma=tuple(sig / volume.spacing), mode="constant", cval=0.0, truncate=4.0)
    return volume.with_data(out, name=f"psf({volume.name})")


def confocal(volume: Volume, sigma=None, photons=100.0, background=1.0, seed=0) -> Volume:
    """Simulated confocal image: ``N ~ Poisson(photons * (psf * f) + background)``.

    Parameters
    ----------
    volume : Volume
        Fluorophore density, scaled so 1 is the brightest structure; world units micrometres.
    sigma : float or (sx, sy, sz), optional
        PSF standard deviations in micrometres (default :func:`confocal_psf_sigma` for green
        light; z is the optical axis).
    photons : float
        Expected photon count per voxel at density 1 (the signal-to-noise ratio grows as its square root).
    background : float
        Expected background counts per voxel (dark counts, out-of-focus light).
    seed : int
        Seed of the Poisson draws.

    Returns
    -------
    Volume
        Photon counts per voxel (non-negative integers stored as float).
    """
    if sigma is None:
        sxy, sz = confocal_psf_sigma()
        sigma = (sxy, sxy, sz)
    photons = check_positive(photons, "photons", "expected counts per voxel at density 1")
    if background < 0:
        raise VolkitError(f"background must be >= 0 counts, got {background}")
    if np.any(volume.data < 0):
        raise VolkitError("confocal needs a non-negative fluorophore density")
    expected = photons * blur_psf(volume, sigma).data + float(background)
    counts = np.random.default_rng(check_seed(seed)).poisson(expected).astype(np.float64)
    return volume.with_data(counts, name=f"confocal({volume.name})")


def fluorescent_beads(shape=(48, 48, 32), bounds=MICRO_BOUNDS, n=12, radius=0.4, seed=0) -> Volume:
    """A specimen of ``n`` uniform spheres (beads) of ``radius`` um at seeded random positions, density 1 inside.

    Parameters
    ----------
    shape : tuple of int
        Grid nodes ``(nx, ny, nz)`` (default (48, 48, 32)).
    bounds : pair of 3-tuples
        ``(lower, upper)`` corners in micrometres (default a 10 um cube centred on the origin).
    n : int
        Number of beads (default 12); they may overlap.
    radius : float
        Bead radius in micrometres (default 0.4); centres are drawn uniformly at least ``radius`` inside ``bounds``.
    seed : int
        Seed of the bead positions.

    Returns
    -------
    Volume
        Density 1 at nodes inside a bead, 0 elsewhere.
    """
    rng = np.random.default_rng(check_seed(seed))
    pts, spacing, origin = grid(shape, bounds)
    lo, hi = (np.asarray(b, float) for b in bounds)
    centers = rng.uniform(lo + radius, hi - radius, size=(int(n), 3))
    d = np.zeros(pts.shape[:-1])
    for c in centers:
        d = np.maximum(d, (np.sum((pts - c) ** 2, axis=-1) <= radius**2).astype(float))
    return Volume(d, spacing=spacing, origin=origin, name="fluorescent_beads")


def confocal_beads(shape=(48, 48, 32), bounds=MICRO_BOUNDS, n=12, radius=0.4, photons=100.0, background=1.0,
                   sigma_xy=0.08, sigma_z=0.27, seed=0) -> Volume:
    """Generator: :func:`fluorescent_beads` imaged by :func:`confocal` (photon counts; micrometres).

    Parameters
    ----------
    shape, bounds, n, radius :
        The specimen, as in :func:`fluorescent_beads`.
    photons : float
        Expected photon count per voxel at density 1 (default 100).
    background : float
        Expected background counts per voxel (default 1).
    sigma_xy, sigma_z : float
        PSF standard deviations in micrometres across and along the optical axis (default 0.08 and 0.27,
        :func:`confocal_psf_sigma` for green light).
    seed : int
        Seed of the bead positions; the photon noise uses ``seed + 1``.

    Returns
    -------
    Volume
        Photon counts per voxel, named ``confocal_beads``.
    """
    beads = fluorescent_beads(shape, bounds, n, radius, seed)
    out = confocal(beads, (sigma_xy, sigma_xy, sigma_z), photons, background, seed=seed + 1)
    out = out.replace(name="confocal_beads")
    return out


def tilt_angles(max_tilt=60.0, step=2.0) -> np.ndarray:
    """Projection angles in radians of a tilt series from ``-max_tilt`` to ``+max_tilt`` degrees (tilt 0: beam along y).

    Parameters
    ----------
    max_tilt : float
        Largest tilt in degrees, at most 90 (default 60, a typical holder).
    step : float
        Tilt increment in degrees (default 2).

    Returns
    -------
    ndarray of float64, shape (2 m + 1,)
        The angles ``k * step`` for ``k = -m .. m`` with ``m = floor(max_tilt / step)``, in radians; at 90 degrees
        the duplicate +90 (the same projection as -90) is left out.
    """
    mt = check_positive(max_tilt, "max_tilt", "the largest tilt in degrees, e.g. 60")
    st = check_positive(step, "step", "the tilt increment in degrees, e.g. 2")
    if mt > 90:
        raise VolkitError(f"max_tilt must be at most 90 degrees (a full half turn), got {max_tilt}")
    n = int(np.floor(mt / st + 1e-9))
    deg = np.arange(-n, n + 1) * st
    if mt >= 90:  # the full half turn: -90 and +90 are the same projection
        deg = deg[deg < 90]
    return np.deg2rad(deg)


def electron_tomography(volume: Volume, max_tilt=60.0, step=2.0, dose=None, seed=0, filter="ramp"):
    """A tilt series of every z slice of ``volume`` (the tilt axis is z) and its filtered back-projection.

    Parameters
    ----------
    volume : Volume
        Scalar specimen density (an attenuation-like contrast) in 1/(world unit).
    max_tilt : float
        Largest tilt in degrees (default 60): the directions beyond it form the missing wedge.
    step : float
        Tilt increment in degrees (default 2).
    dose : float, optional
        Incident counts per detector bin, adding photon-like noise as in CT; ``None`` (default) is noise-free.
    seed : int
        Seed of the noise.
    filter : str
        FBP apodisation (``ramp``, ``shepp_logan``, ``cosine``, ``hamming``, ``hann``).

    Returns
    -------
    sinogram : Sinogram
        The tilt series (angles from :func:`tilt_angles`).
    reconstruction : Volume
        Its filtered back-projection (weighted by :func:`volkit.acquire.ct.angle_weights`) on the grid of ``volume``.
    """
    sino = ct.radon(volume, tilt_angles(max_tilt, step))
    if dose is not None:
        sino = ct.add_photon_noise(sino, dose, seed=seed)
    return sino, ct.fbp(sino, filter=filter)
