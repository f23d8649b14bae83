"""Ultrasound B-mode: echoes of sub-resolution scatterers, envelope detection, speckle (slide 9).

An ultrasound probe sends short pressure pulses along z (the axial direction,
the beam) and records the echoes. Tissue is full of scatterers far smaller than
the pulse, so each resolution cell sums many echoes with random phases:

1. :func:`scatterers` -- a random scatterer amplitude at every grid node,
   Gaussian with standard deviation proportional to the local echogenicity
   (cysts are anechoic, i.e. 0).
2. :func:`rf_signal` -- the radio-frequency echo signal: the scatterers
   convolved with the point-spread function, a Gaussian-windowed cosine at
   the centre frequency along z times a Gaussian beam profile across it.
3. :func:`envelope` -- the magnitude of the analytic signal along z (Hilbert
   transform): what the B-mode image shows, before log compression
   (:func:`log_compress`).

The sum of many random phasors has a Rayleigh-distributed envelope (fully
developed speckle; Burckhardt 1978, Wagner et al. 1983): in a uniform region,
mean / standard deviation = sqrt(pi / (4 - pi)) = 1.91 whatever the tissue's
brightness. That is why speckle is "noise" that more signal does not remove.

References
----------
C. B. Burckhardt, "Speckle in ultrasound B-mode scans", IEEE Trans. Sonics Ultrason. 25(1), 1978.
R. F. Wagner et al., "Statistics of speckle in ultrasound B-scans", IEEE Trans. Sonics Ultrason. 30(3), 1983.
T. L. Szabo, "Diagnostic Ultrasound Imaging: Inside Out", 2nd ed., Academic Press 2014 (ch. 8, pulses and beams).
"""

from __future__ import annotations

import numpy as np

from .._errors import VolkitError, check_positive, check_seed
from .._volume import Volume
from .procedural import grid

__all__ = ["SPECKLE_SNR", "cyst_phantom", "scatterers", "rf_signal", "envelope", "log_compress", "bmode"]

#: Mean / standard deviation of a Rayleigh envelope: sqrt(pi / (4 - pi)).
SPECKLE_SNR = float(np.sqrt(np.pi / (4.0 - np.pi)))

US_BOUNDS = ((-15.0, -5.0, 0.0), (15.0, 5.0, 20.0))  # mm; z is depth along the beam


def cyst_phantom(shape=(96, 24, 192), bounds=US_BOUNDS) -> Volume:
    """Echogenicity of a tissue block (1) with an anechoic cyst (0) and a bright inclusion (3), in mm.

    The cyst and the inclusion are elliptic tubes along y (three times longer in y than across), left and right of
    the centre; the cyst's radius is 12 % of the block's width in x.

    Parameters
    ----------
    shape : tuple of int
        Grid nodes ``(nx, ny, nz)`` (default (96, 24, 192)); z is depth along the beam.
    bounds : pair of 3-tuples
        ``(lower, upper)`` corners in mm (default 30 x 10 mm across, 20 mm deep).

    Returns
    -------
    Volume
        The echogenicity (scattering strength, relative units) on the grid, spacing in mm.
    """
    pts, spacing, origin = grid(shape, bounds)
    lo, hi = (np.asarray(b, float) for b in bounds)
    c = 0.5 * (lo + hi)
    size = hi - lo
    echo = np.ones(pts.shape[:-1])
    r = 0.12 * size[0]
    cyst = np.sum(((pts - (c + [-0.2 * size[0], 0, 0])) / [1, 3, 1]) ** 2, axis=-1) <= r**2  # a tube along y
    bright = np.sum(((pts - (c + [0.22 * size[0], 0, 0.15 * size[2]])) / [1, 3, 1]) ** 2, axis=-1) <= (0.7 * r) ** 2
    echo[cyst] = 0.0
    echo[bright] = 3.0
    return Volume(echo, spacing=spacing, origin=origin, name="cyst_phantom")


def _scalar(volume, what):
    if not isinstance(volume, Volume) or volume.channels != 1:
        raise VolkitError(f"{what} needs a scalar volkit.Volume (z along the beam), got {type(volume).__name__}")
    return volume


def scatterers(echogenicity: Volume, seed=0) -> Volume:
    """Scatterer amplitudes: Gaussian with standard deviation ``echogenicity`` at every node (0 where it is 0).

    Parameters
    ----------
    echogenicity : Volume
        Scalar scattering strength >= 0 (e.g. :func:`cyst_phantom`).
    seed : int
        Seed of the amplitudes.

    Returns
    -------
    Volume
        Zero-mean scatterer amplitudes on the same grid.
    """
    _scalar(echogenicity, "scatterers")
    if np.any(echogenicity.data < 0):
        raise VolkitError("echogenicity must be >= 0 (a scattering strength)")
    rng = np.random.default_rng(check_seed(seed))
    amp = rng.standard_normal(echogenicity.shape) * echogenicity.data
    return Volume(amp, echogenicity.spacing, echogenicity.origin, name="scatterers")


def rf_signal(scat: Volume, frequency=3.0, cycles=2.0, beam_width=0.8, speed=1.54) -> Volume:
    """The radio-frequency echo signal: ``scat`` convolved with the pulse-echo point-spread function.

    The PSF is ``cos(2 pi z / wavelength) exp(-z^2 / 2 s_z^2) exp(-(x^2 + y^2) / 2 s_xy^2)``. The axial
    cosine must be resolved: the grid spacing along z must be below a quarter wavelength.

    Parameters
    ----------
    scat : Volume
        Scatterer amplitudes (world units mm), e.g. :func:`scatterers`.
    frequency : float
        Centre frequency in MHz (default 3; wavelength ``speed / frequency`` in mm, 0.51 mm at 3 MHz).
    cycles : float
        Pulse length in cycles (default 2; the Gaussian window's standard deviation is ``cycles / 2`` wavelengths).
    beam_width : float
        Lateral standard deviation of the beam profile in mm, in x and y (default 0.8).
    speed : float
        Speed of sound in mm per microsecond (default 1.54, soft tissue).

    Returns
    -------
    Volume
        The RF signal on the same grid (zero outside the volume before convolving).
    """
    from scipy.ndimage import convolve1d, gaussian_filter1d

    _scalar(scat, "rf_signal")
    f = check_positive(frequency, "frequency", "the centre frequency in MHz, e.g. 5")
    wavelength = check_positive(speed, "speed", "mm per microsecond, 1.54 in tissue") / f
    dz = float(scat.spacing[2])
    if dz > wavelength / 4:
        raise VolkitError(f"the grid's z spacing {dz:g} mm does not resolve the {wavelength:.3g} mm wavelength at "
                          f"{f:g} MHz; use at least 4 nodes per wavelength (z spacing <= {wavelength / 4:.3g} mm) or a lower frequency")
    sz = 0.5 * check_positive(cycles, "cycles", "the pulse length in cycles, e.g. 2") * wavelength
    half = int(np.ceil(6 * sz / dz))  # the window is below exp(-18) = 1.5e-8 beyond
    z = np.arange(-half, half + 1) * dz
    pulse = np.cos(2 * np.pi * z / wavelength) * np.exp(-0.5 * (z / sz) ** 2)
    out = convolve1d(scat.data, pulse, axis=2, mode="constant")
    bw = check_positive(beam_width, "beam_width", "the lateral beam width (standard deviation) in mm")
    for axis in (0, 1):
        out = gaussian_filter1d(out, bw / float(scat.spacing[axis]), axis=axis, mode="constant")
    return Volume(out, scat.spacing, scat.origin, name="rf")


def envelope(rf: Volume) -> Volume:
    """The envelope: magnitude of the analytic signal along z (``scipy.signal.hilbert``; exercise 17 writes it).

    Parameters
    ----------
    rf : Volume
        Scalar RF echo signal with z along the beam (:func:`rf_signal`).

    Returns
    -------
    Volume
        The envelope (>= 0) on the same grid.

    Examples
    --------
    >>> from volkit.acquire import ultrasound as us
    >>> from scipy.ndimage import binary_erosion
    >>> tissue = us.cyst_phantom()
    >>> env = us.envelope(us.rf_signal(us.scatterers(tissue, seed=0)))
    >>> core = env.data[binary_erosion(tissue.data == 1, iterations=8)]
    >>> bool(abs(core.mean() / core.std() - us.SPECKLE_SNR) < 0.1)  # Rayleigh speckle: mean / std = 1.91
    True
    """
    from scipy.signal import hilbert

    _scalar(rf, "envelope")
    return Volume(np.abs(hilbert(rf.data, axis=2)), rf.spacing, rf.origin, name="envelope")


def log_compress(env: Volume, dynamic_range=50.0) -> Volume:
    """B-mode display values in [0, 1]: ``20 log10(env / max)`` mapped from ``-dynamic_range`` dB to 0 dB.

    Parameters
    ----------
    env : Volume
        The envelope (:func:`envelope`), not zero everywhere.
    dynamic_range : float
        Displayed range in dB below the peak (default 50); darker echoes show as 0.

    Returns
    -------
    Volume
        ``clip(1 + dB / dynamic_range, 0, 1)`` on the same grid, named ``bmode``.
    """
    _scalar(env, "log_compress")
    dr = check_positive(dynamic_range, "dynamic_range", "the displayed range in dB, e.g. 50")
    peak = float(env.data.max())
    if peak <= 0:
        raise VolkitError("the envelope is zero everywhere: nothing echoes")
    with np.errstate(divide="ignore"):
        db = 20.0 * np.log10(np.maximum(env.data, 1e-300) / peak)
    return Volume(np.clip(1.0 + db / dr, 0.0, 1.0), env.spacing, env.origin, name="bmode")


def bmode(shape=(96, 24, 192), bounds=US_BOUNDS, frequency=3.0, cycles=2.0, beam_width=0.8, dynamic_range=50.0,
          seed=0) -> Volume:
    """Generator: the cyst phantom scanned (:func:`scatterers`, :func:`rf_signal`, :func:`envelope`,
    :func:`log_compress`): a speckled B-mode volume in [0, 1], world units mm.

    Parameters
    ----------
    shape, bounds :
        Grid of the phantom (mm), as in :func:`cyst_phantom`.
    frequency, cycles, beam_width :
        The pulse and the beam, as in :func:`rf_signal` (defaults 3 MHz, 2 cycles, 0.8 mm).
    dynamic_range : float
        Displayed range in dB (default 50), as in :func:`log_compress`.
    seed : int
        Seed of the scatterers.

    Returns
    -------
    Volume
        Display values in [0, 1], named ``bmode``.
    """
    env = envelope(rf_signal(scatterers(cyst_phantom(shape, bounds), seed), frequency, cycles, beam_width))
    out = log_compress(env, dynamic_range)
    out = out.replace(name="bmode")
    return out
