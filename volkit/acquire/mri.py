"""Magnetic resonance imaging: tissue parameters, k-space, undersampling, Rician noise (slides 9, 13).

An MR scanner samples the Fourier transform of the transverse magnetisation
(k-space). This module simulates that chain on a Cartesian grid, and radially
(:func:`radial_kspace`, :func:`gridding`: spokes through the centre,
reconstructed by the density-compensated adjoint of an exact non-uniform DFT):

1. :func:`mri_phantom` -- proton density and T1/T2 relaxation times per voxel
   (the Shepp-Logan geometry filled with brain tissues).
2. :func:`spin_echo` -- the magnitude a spin-echo sequence measures,
   ``S = PD (1 - exp(-TR / T1)) exp(-TE / T2)``.
3. :func:`kspace` -- the orthonormal, centred 3D discrete Fourier transform.
4. :func:`undersampling_mask` -- which phase-encoding lines are acquired.
5. :func:`add_complex_noise` -- thermal noise, complex Gaussian in k-space; its
   magnitude image is Rician (Rayleigh where there is no signal).
6. :func:`zero_filled` -- the inverse FFT with missing lines set to zero, magnitude.

Skipping every R-th line leaves a k-space spacing R times larger, so the field
of view shrinks by R and the object wraps around: R ghost copies displaced by
``FOV / R`` along the phase-encoding axis.

References
----------
D. G. Nishimura, "Principles of Magnetic Resonance Imaging", Stanford 2010 (ch. 5-6, k-space and sampling).
H. Gudbjartsson, S. Patz, "The Rician distribution of noisy MRI data", Magn. Reson. Med. 34, 1995.
G. J. Stanisz et al., "T1, T2 relaxation and magnetization transfer in tissue at 3T", MRM 54, 2005 (tissue values).
J. I. Jackson et al., "Selection of a convolution function for Fourier inversion using gridding", IEEE TMI 10(3), 1991.
S. Winkelmann et al., "An optimal radial profile order based on the golden ratio", IEEE TMI 26(1), 2007.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._errors import VolkitError, check_positive, check_seed
from .._volume import Volume
from .noise import PERLIN_BOUND, fbm
from .ct import HEAD_BOUNDS, _ellipsoid_masks
from .procedural import grid

__all__ = ["TISSUES", "MRIPhantom", "mri_phantom", "spin_echo", "KSpace", "kspace", "undersampling_mask",
           "add_complex_noise", "zero_filled", "mri_spin_echo"]

#: Tissue parameters: proton density (relative to water), T1 and T2 in milliseconds (about 1.5 T).
TISSUES = {
    "air": (0.0, 1.0, 1.0),
    "scalp_fat": (0.9, 250.0, 70.0),  # the skull ellipsoid shell: fat and bone marrow dominate the signal
    "white_matter": (0.7, 600.0, 80.0),
    "grey_matter": (0.8, 950.0, 100.0),
    "csf": (1.0, 4000.0, 2000.0),
    "lesion": (0.85, 1100.0, 150.0),
}

# Tissue of each Shepp-Logan ellipsoid (same order as ct._ELLIPSOIDS); later ones paint over earlier ones.
_LABELS = ["scalp_fat", "white_matter", "csf", "csf", "grey_matter", "lesion", "lesion", "lesion", "lesion", "lesion"]


@dataclasses.dataclass
class MRIPhantom:
    """Per-voxel tissue parameters on one grid: ``pd`` (relative), ``t1`` and ``t2`` (ms)."""

    pd: Volume
    t1: Volume
    t2: Volume


def mri_phantom(shape=(64, 64, 64), bounds=HEAD_BOUNDS, scale=10.0, seed=0, texture=0.0) -> MRIPhantom:
    """A Shepp-Logan head whose ellipsoids hold brain tissues (:data:`TISSUES`).

    Parameters
    ----------
    shape, bounds, scale :
        As :func:`volkit.acquire.ct.shepp_logan` (world units cm).
    texture : float
        Relative amplitude of a smooth fractal variation of the proton density (0: none).
    seed : int
        Seed of that texture.

    Returns
    -------
    MRIPhantom
        ``pd`` in [0, 1] (water = 1), ``t1`` and ``t2`` in milliseconds.
    """
    pts, spacing, origin = grid(shape, bounds)
    p = pts / float(scale)
    label = np.zeros(pts.shape[:-1], dtype=np.int64)
    names = list(TISSUES)
    for (inside, _), tissue in zip(_ellipsoid_masks(pts, scale), _LABELS):
        label[inside] = names.index(tissue)
    table = np.array([TISSUES[n] for n in names])
    pd, t1, t2 = (table[label, i] for i in range(3))
    if texture:
        pd = pd * np.clip(1.0 + float(texture) * fbm(p, frequency=8.0, octaves=3, seed=seed) / PERLIN_BOUND, 0.0, None)
    mk = lambda d, n: Volume(d, spacing=spacing, origin=origin, name=n)  # noqa: E731
    return MRIPhantom(mk(pd, "proton_density"), mk(t1, "T1_ms"), mk(t2, "T2_ms"))


def spin_echo(phantom: MRIPhantom, tr=500.0, te=15.0) -> Volume:
    """Spin-echo signal ``PD (1 - exp(-TR / T1)) exp(-TE / T2)`` (relative units).

    Short TR and TE weight by T1 (fat bright, CSF dark); long TR and TE by T2 (CSF bright).

    Parameters
    ----------
    phantom : MRIPhantom
        Proton density and T1, T2 in milliseconds per voxel (:func:`mri_phantom`).
    tr : float
        Repetition time in milliseconds (default 500), > 0.
    te : float
        Echo time in milliseconds (default 15), > 0.

    Returns
    -------
    Volume
        The signal magnitude on the phantom's grid, in units of the proton density (water = 1 at TR >> T1, TE = 0).
    """
    tr = check_positive(tr, "tr", "repetition time in ms")
    te = check_positive(te, "te", "echo time in ms")
    s = phantom.pd.data * (1 - np.exp(-tr / phantom.t1.data)) * np.exp(-te / phantom.t2.data)
    return phantom.pd.with_data(s, name=f"spin_echo(TR={tr:g}, TE={te:g})")


@dataclasses.dataclass
class KSpace:
    """Centred k-space samples of a volume: ``data[kx, ky, kz]`` with k = 0 at index ``n // 2``.

    ``spacing`` and ``origin`` are those of the image grid, so the inverse
    transform returns a volume in the right place. ``mask`` marks acquired samples.
    """

    data: np.ndarray
    spacing: np.ndarray
    origin: np.ndarray
    mask: np.ndarray | None = None

    @property
    def frequencies(self):
        """Spatial frequency of every index along x, y, z, in cycles per world unit."""
        return [np.fft.fftshift(np.fft.fftfreq(n, d)) for n, d in zip(self.data.shape, self.spacing)]


def kspace(image: Volume) -> KSpace:
    """Centred, orthonormal 3D DFT of a scalar volume: ``fftshift(fftn(ifftshift(f), norm="ortho"))``.

    Orthonormal scaling keeps noise levels equal in image and k-space (Parseval).

    Parameters
    ----------
    image : Volume
        Scalar volume (no channel axis), e.g. :func:`spin_echo`.

    Returns
    -------
    KSpace
        Complex samples of the shape of ``image`` with k = 0 at index ``n // 2`` per axis, and the image grid's
        spacing and origin; no ``mask`` (fully sampled).
    """
    if image.channels != 1:
        raise VolkitError("kspace needs a scalar volume")
    k = np.fft.fftshift(np.fft.fftn(np.fft.ifftshift(image.data), norm="ortho"))
    return KSpace(k, image.spacing.copy(), image.origin.copy())


def undersampling_mask(shape, pattern="regular", factor=2, center_fraction=0.0, axis=1, seed=0) -> np.ndarray:
    """Boolean mask of acquired k-space samples; whole lines are kept or skipped along ``axis``.

    Parameters
    ----------
    shape : 3 ints
        k-space shape.
    pattern : {"full", "regular", "random"}
        ``regular`` keeps every ``factor``-th line (aliasing: ``factor`` ghost copies);
        ``random`` keeps each line with probability ``1 / factor`` (incoherent, noise-like artifacts).
    factor : int or float
        Acceleration R: about one line in R is acquired.
    center_fraction : float
        Fraction of lines around k = 0 always kept (auto-calibration region), 0 to 1.
    axis : int
        The phase-encoding axis whose lines are skipped (default y).
    seed : int
        Seed of the ``random`` pattern.

    Returns
    -------
    ndarray of bool, shape ``shape``
        True where a sample is acquired; constant along the axes other than ``axis``.
    """
    shape = tuple(int(s) for s in shape)
    if len(shape) != 3:
        raise VolkitError(f"undersampling_mask shape must have 3 axes, got {shape}")
    n = shape[axis]
    idx = np.arange(n) - n // 2  # k index, 0 at the centre
    if pattern == "full":
        keep = np.ones(n, bool)
    elif pattern == "regular":
        r = int(factor)
        if r < 1:
            raise VolkitError(f"undersampling factor must be >= 1, got {factor}")
        keep = idx % r == 0
    elif pattern == "random":
        r = check_positive(factor, "factor")
        keep = np.random.default_rng(check_seed(seed)).random(n) < 1.0 / r
    else:
        raise VolkitError(f"unknown undersampling pattern {pattern!r}; choose 'full', 'regular' or 'random'")
    if not 0 <= center_fraction <= 1:
        raise VolkitError(f"center_fraction must be in [0, 1], got {center_fraction}")
    half = int(round(center_fraction * n / 2))
    keep |= np.abs(idx) < half if half else False
    shp = [1, 1, 1]
    shp[axis] = n
    return np.broadcast_to(keep.reshape(shp), shape).copy()


def add_complex_noise(k: KSpace, sigma, seed=0) -> KSpace:
    """Add complex white Gaussian noise of standard deviation ``sigma`` per real and imaginary part.

    With the orthonormal transform the image-domain noise has the same
    ``sigma``; the magnitude image is then Rician: Rayleigh with mean
    ``sigma sqrt(pi / 2)`` where the signal is zero, about Gaussian with
    standard deviation ``sigma`` where the signal is much larger than ``sigma``.
    ``sigma`` is in the units of the image (relative signal).

    Parameters
    ----------
    k : KSpace
        The samples to add noise to (from :func:`kspace`).
    sigma : float
        Standard deviation per real and imaginary part, >= 0 (0 adds nothing).
    seed : int
        Seed of the noise.

    Returns
    -------
    KSpace
        A copy with the noisy samples (spacing, origin and mask unchanged).
    """
    sigma = float(sigma)
    if not np.isfinite(sigma) or sigma < 0:
        raise VolkitError(f"sigma must be >= 0, got {sigma!r}")
    rng = np.random.default_rng(check_seed(seed))
    noise = sigma * (rng.standard_normal(k.data.shape) + 1j * rng.standard_normal(k.data.shape))
    return dataclasses.replace(k, data=k.data + noise)


def zero_filled(k: KSpace, mask=None) -> Volume:
    """Magnitude of the inverse FFT with unacquired samples set to zero (no parallel imaging, no prior).

    Parameters
    ----------
    k : KSpace
        Centred k-space samples.
    mask : array_like of bool, optional
        Acquired samples, the shape of ``k.data`` (default ``k.mask``; ``None`` there too: all acquired).

    Returns
    -------
    Volume
        ``|IDFT(masked k)|`` on the image grid of ``k`` (relative signal).
    """
    data = k.data
    mask = k.mask if mask is None else mask
    if mask is not None:
        mask = np.asarray(mask, bool)
        if mask.shape != data.shape:
            raise VolkitError(f"mask shape {mask.shape} differs from k-space {data.shape}")
        data = np.where(mask, data, 0.0)
    img = np.fft.fftshift(np.fft.ifftn(np.fft.ifftshift(data), norm="ortho"))
    return Volume(np.abs(img), spacing=k.spacing, origin=k.origin, name="zero_filled")


def mri_spin_echo(shape=(64, 64, 64), bounds=HEAD_BOUNDS, tr=500.0, te=15.0, pattern="full", factor=2,
                  center_fraction=0.0, sigma=0.0, seed=0) -> Volume:
    """Generator: a simulated spin-echo magnitude image of :func:`mri_phantom` (relative signal, cm).

    Combines the stages above: phantom, spin echo, k-space, mask, noise (``sigma``
    per component, seeded) and zero-filled reconstruction.

    Parameters
    ----------
    shape, bounds :
        Grid of the phantom and of the image (world units cm), as in :func:`mri_phantom`.
    tr, te : float
        Repetition and echo time in milliseconds (default 500 and 15: T1 weighting).
    pattern, factor, center_fraction :
        k-space sampling, as in :func:`undersampling_mask` (default ``"full"``).
    sigma : float
        Standard deviation of the complex noise per component, in relative signal units (default 0: none).
    seed : int
        Seed of the phantom texture, the noise and a random mask.

    Returns
    -------
    Volume
        The zero-filled magnitude image, named ``mri_spin_echo``.
    """
    img = spin_echo(mri_phantom(shape, bounds, seed=seed), tr, te)
    k = kspace(img)
    if sigma:
        k = add_complex_noise(k, sigma, seed=seed)
    mask = undersampling_mask(k.data.shape, pattern, factor, center_fraction, seed=seed)
    out = zero_filled(k, mask)
    out = out.replace(name="mri_spin_echo")
    return out


# ---- radial (non-Cartesian) sampling -------------------------------------------------------------------------


@dataclasses.dataclass
class RadialKSpace:
    """2D radial k-space of every z slice (stack of stars).

    ``data[s, j, z]``: sample ``j`` of spoke ``s`` in slice ``z``; ``nu[s, j]``: its
    frequency ``(nu_x, nu_y)`` in cycles per sample (-0.5 to 0.5). ``shape``,
    ``spacing`` and ``origin`` are the image grid's.
    """

    data: np.ndarray
    nu: np.ndarray
    shape: tuple
    spacing: np.ndarray
    origin: np.ndarray
    golden: bool = False


def radial_trajectory(n_spokes: int, n_readout: int, golden=False) -> np.ndarray:
    """Frequencies ``(n_spokes, n_readout, 2)`` of radial spokes through the k-space centre, in cycles per sample.

    Spoke ``s`` has angle ``s pi / n_spokes`` (evenly spread over a half turn), or ``s`` times the golden angle
    111.25 degrees (``golden=True``: any run of consecutive spokes covers the half turn nearly evenly; Winkelmann
    et al. 2007). Sample ``j`` sits at radius ``(j - n_readout // 2) / n_readout``.

    Parameters
    ----------
    n_spokes : int
        Number of spokes, >= 1.
    n_readout : int
        Samples per spoke, >= 2.
    golden : bool
        Golden-angle spoke order instead of an even spread (default False).

    Returns
    -------
    ndarray of float64, shape (n_spokes, n_readout, 2)
        Frequencies ``(nu_x, nu_y)`` in cycles per sample, each within ``[-0.5, 0.5]``.
    """
    n_spokes, n_readout = int(n_spokes), int(n_readout)
    if n_spokes < 1 or n_readout < 2:
        raise VolkitError(f"radial sampling needs n_spokes >= 1 and n_readout >= 2, got {n_spokes} and {n_readout}")
    step = np.deg2rad(111.246117975) if golden else np.pi / n_spokes
    theta = np.arange(n_spokes) * step
    r = (np.arange(n_readout) - n_readout // 2) / n_readout
    return np.stack([r[None, :] * np.cos(theta)[:, None], r[None, :] * np.sin(theta)[:, None]], axis=-1)


def _phases(nu, n):
    """``exp(-2 pi i nu (i - n // 2))`` for the centred grid indices i: shape (M, n)."""
    return np.exp(-2j * np.pi * nu[:, None] * (np.arange(n) - n // 2)[None, :])


def nudft(slices, nu) -> np.ndarray:
    """The orthonormal, centred 2D DFT of every z slice at arbitrary frequencies ``nu`` (M, 2): shape (M, nz).

    At the Cartesian frequencies ``k / n`` it is exactly :func:`kspace`'s transform of each slice (in x and y).
    Computed exactly (no gridding kernel), separably: O(M nx ny) per slice.

    Parameters
    ----------
    slices : array_like, shape (nx, ny, nz)
        The image, real or complex; each z slice is transformed in x and y.
    nu : array_like, shape (M, 2) or (..., 2)
        Frequencies ``(nu_x, nu_y)`` in cycles per sample (flattened to M rows).

    Returns
    -------
    ndarray of complex128, shape (M, nz)
        The transform of every slice at every frequency.
    """
    f = np.asarray(slices)
    nx, ny, nz = f.shape
    nu = np.asarray(nu, dtype=np.float64).reshape(-1, 2)
    ex, ey = _phases(nu[:, 0], nx), _phases(nu[:, 1], ny)
    out = np.empty((nu.shape[0], nz), dtype=np.complex128)
    for z in range(nz):
        out[:, z] = np.sum(ex * (ey @ f[:, :, z].T), axis=1)
    return out / np.sqrt(nx * ny)


def nudft_adjoint(samples, nu, nx: int, ny: int) -> np.ndarray:
    """The adjoint of :func:`nudft`: ``(nx, ny, nz)`` from samples ``(M, nz)``.

    Parameters
    ----------
    samples : array_like, shape (M, nz) or (..., nz)
        Complex k-space samples, one row per frequency.
    nu : array_like, shape (M, 2) or (..., 2)
        Their frequencies in cycles per sample.
    nx, ny : int
        Size of the image grid in x and y.

    Returns
    -------
    ndarray of complex128, shape (nx, ny, nz)
        ``sum_m s_m exp(+2 pi i nu_m . (i - n // 2)) / sqrt(nx ny)`` per slice (no density compensation).
    """
    s = np.asarray(samples, dtype=np.complex128).reshape(np.asarray(nu).reshape(-1, 2).shape[0], -1)
    nu = np.asarray(nu, dtype=np.float64).reshape(-1, 2)
    ex, ey = np.conj(_phases(nu[:, 0], nx)), np.conj(_phases(nu[:, 1], ny))
    out = np.empty((nx, ny, s.shape[1]), dtype=np.complex128)
    for z in range(s.shape[1]):
        out[:, :, z] = (ex * s[:, z, None]).T @ ey
    return out / np.sqrt(nx * ny)


def kaiser_bessel_adjoint(samples, nu, nx: int, ny: int, width=4.0, oversample=2.0) -> np.ndarray:
    """A fast approximation of :func:`nudft_adjoint`: Kaiser-Bessel gridding (Jackson et al. 1991).

    Each sample is spread onto an ``oversample`` times finer Cartesian grid with the separable
    Kaiser-Bessel kernel of ``width`` grid cells, ``I0(beta sqrt(1 - (2 d / W)^2)) / W``, with
    Beatty et al.'s ``beta = pi sqrt(W^2 / s^2 (s - 1/2)^2 - 0.8)`` for oversampling ``s``; one
    inverse FFT, a crop to ``nx x ny``, and division by the kernel's Fourier transform (the
    deapodisation) follow. O(M W^2 + (s N)^2 log N) instead of the exact O(M N^2); the error
    falls exponentially with ``width`` (``make bench`` charts time against it).

    Parameters
    ----------
    samples, nu, nx, ny :
        As in :func:`nudft_adjoint`: samples (M, nz), their frequencies (M, 2) in cycles per sample, the grid size.
    width : float
        Kernel width W in oversampled grid cells (default 4); wider is more accurate and slower.
    oversample : float
        Oversampling s of the Cartesian grid, at least 1.25 (default 2).

    Returns
    -------
    ndarray of complex128, shape (nx, ny, nz)
        The approximation of :func:`nudft_adjoint` for the same arguments.
    """
    from scipy.special import i0

    width = check_positive(width, "width", "the kernel width in oversampled grid cells, e.g. 4")
    oversample = float(oversample)
    if not oversample >= 1.25:
        raise VolkitError(f"oversample must be at least 1.25 (2 is usual), got {oversample!r}")
    nu = np.asarray(nu, dtype=np.float64).reshape(-1, 2)
    s = np.asarray(samples, dtype=np.complex128).reshape(nu.shape[0], -1)
    gx, gy = int(np.ceil(oversample * nx)), int(np.ceil(oversample * ny))
    sig = gx / nx
    beta = np.pi * np.sqrt(max((width / sig) ** 2 * (sig - 0.5) ** 2 - 0.8, 1e-12))
    grid = np.zeros((gx, gy, s.shape[1]), dtype=np.complex128)
    ux, uy = nu[:, 0] * gx, nu[:, 1] * gy  # positions in oversampled grid cells, centred at 0

    def kernel(d):
        a = 1.0 - (2.0 * d / width) ** 2
        return np.where(a >= 0, i0(beta * np.sqrt(np.clip(a, 0.0, None))), 0.0) / width

    ix0, iy0 = np.ceil(ux - width / 2).astype(np.int64), np.ceil(uy - width / 2).astype(np.int64)
    taps = int(np.ceil(width)) + 1
    for a in range(taps):
        ix = ix0 + a
        wx = kernel(ix - ux)
        for b in range(taps):
            iy = iy0 + b
            np.add.at(grid, (ix % gx, iy % gy), (wx * kernel(iy - uy))[:, None] * s)  # FFT order: indices mod g
    img = np.fft.fftshift(np.fft.ifft2(grid, axes=(0, 1)), axes=(0, 1)) * (gx * gy)
    cx, cy = gx // 2 - nx // 2, gy // 2 - ny // 2
    img = img[cx:cx + nx, cy:cy + ny]

    def deapodisation(n, g):
        x = (np.arange(n) - n // 2) / g
        z = np.sqrt(((np.pi * width * x) ** 2 - beta**2).astype(np.complex128))
        return np.real(np.sin(z) / z)

    return img / (deapodisation(nx, gx)[:, None] * deapodisation(ny, gy)[None, :])[..., None] / np.sqrt(nx * ny)


def radial_kspace(image: Volume, n_spokes: int, n_readout=None, golden=False) -> RadialKSpace:
    """Sample every z slice of ``image`` along radial spokes.

    ``n_readout`` defaults to twice the larger in-plane size: along a spoke the image extends up to
    its diagonal, sqrt(2) times the field of view, so samples 1 / N apart would alias the corners
    (scanners oversample the readout by 2 for the same reason). Fully sampled radial k-space needs
    about ``pi / 2 N`` spokes; fewer leave streaks instead of Cartesian undersampling's ghosts.

    Parameters
    ----------
    image : Volume
        Scalar volume; each z slice is sampled.
    n_spokes : int
        Number of spokes per slice.
    n_readout : int, optional
        Samples per spoke (default ``2 * max(nx, ny)``).
    golden : bool
        Golden-angle spoke order (default False: evenly spread), see :func:`radial_trajectory`.

    Returns
    -------
    RadialKSpace
        ``data`` of shape (n_spokes, n_readout, nz) from :func:`nudft`, the trajectory and the image grid.
    """
    if not isinstance(image, Volume) or image.channels != 1:
        raise VolkitError("radial_kspace needs a scalar volkit.Volume")
    nx, ny, _ = image.shape
    n_readout = 2 * max(nx, ny) if n_readout is None else int(n_readout)
    nu = radial_trajectory(n_spokes, n_readout, golden)
    data = nudft(image.data, nu).reshape(nu.shape[0], nu.shape[1], -1)
    return RadialKSpace(data, nu, image.shape, image.spacing.copy(), image.origin.copy(), bool(golden))


def density_compensation(nu) -> np.ndarray:
    """The k-space area each radial sample stands for (the ramp |nu| of filtered back-projection).

    A sample at radius ``|nu|`` on one of S spokes over a half turn covers ``|nu| (pi / S) d_nu``;
    the centre, shared by all spokes, gives each ``pi (d_nu / 2)^2 / S``. These weights turn the
    adjoint into an approximate inverse: the Fourier slice theorem makes radial MRI a cousin of
    CT's filtered back-projection (:mod:`volkit.acquire.ct`).

    Parameters
    ----------
    nu : array_like, shape (n_spokes, n_readout, 2)
        A radial trajectory (:func:`radial_trajectory`), frequencies in cycles per sample.

    Returns
    -------
    ndarray of float64, shape (n_spokes, n_readout)
        The weight of each sample, an area in (cycles per sample)^2; over a full trajectory they sum to about the
        area of the disc of radius 1/2.
    """
    nu = np.asarray(nu, dtype=np.float64)
    n_spokes, n_readout = nu.shape[:2]
    d_nu = 1.0 / n_readout
    r = np.hypot(nu[..., 0], nu[..., 1])
    return np.where(r > 0.5 * d_nu, r * (np.pi / n_spokes) * d_nu, np.pi * d_nu**2 / (4 * n_spokes))


def gridding(k: RadialKSpace, density=None, method="exact", width=4.0, oversample=2.0) -> Volume:
    """Magnitude image from radial samples: the density-compensated adjoint NUDFT.

    ``density`` is the weighting stage, :func:`density_compensation` by default (exercise 18 writes it).
    ``method="exact"`` sums directly (:func:`nudft_adjoint`); ``"kaiser_bessel"`` grids with
    :func:`kaiser_bessel_adjoint` (``width``, ``oversample``), much faster for large images.

    Parameters
    ----------
    k : RadialKSpace
        Radial samples (:func:`radial_kspace`).
    density : callable, optional
        ``density(nu) -> weights (n_spokes, n_readout)``, one finite weight per sample (default
        :func:`density_compensation`).
    method : {"exact", "kaiser_bessel"}
        The adjoint transform (default ``"exact"``).
    width, oversample : float
        Kernel width and grid oversampling of ``"kaiser_bessel"`` (default 4 and 2).

    Returns
    -------
    Volume
        The magnitude image on the grid the samples were taken from.

    Examples
    --------
    >>> from volkit.acquire import mri
    >>> img = mri.spin_echo(mri.mri_phantom((32, 32, 2), bounds=((-10, -10, -0.5), (10, 10, 0.5))), 500, 15)
    >>> k = mri.radial_kspace(img, 50)
    >>> exact, fast = mri.gridding(k), mri.gridding(k, method="kaiser_bessel", width=6)
    >>> bool(abs(fast.data - exact.data).max() < 1e-4 * exact.data.max())
    True
    """
    if method not in ("exact", "kaiser_bessel"):
        raise VolkitError(f"unknown gridding method {method!r}; choose 'exact' or 'kaiser_bessel'")
    nx, ny, _ = k.shape
    w = np.asarray((density_compensation if density is None else density)(k.nu), dtype=np.float64).reshape(-1)
    if w.size != k.nu.shape[0] * k.nu.shape[1] or not np.all(np.isfinite(w)):
        raise VolkitError(f"density compensation must give one finite weight per sample ({k.nu.shape[0]} x {k.nu.shape[1]}), "
                          f"got {w.size} values")
    s = k.data.reshape(w.size, -1) * w[:, None]
    if method == "exact":
        img = nx * ny * nudft_adjoint(s, k.nu, nx, ny)
    else:
        img = nx * ny * kaiser_bessel_adjoint(s, k.nu, nx, ny, width, oversample)
    return Volume(np.abs(img), spacing=k.spacing, origin=k.origin, name=f"radial gridding ({k.nu.shape[0]} spokes)")


__all__ += ["RadialKSpace", "radial_trajectory", "nudft", "nudft_adjoint", "kaiser_bessel_adjoint", "radial_kspace",
            "density_compensation", "gridding"]
