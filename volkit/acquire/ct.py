"""Computed tomography: a head phantom, parallel-beam projection, photon noise, filtered back-projection.

The pipeline of slides 9-12, slice by slice along z:

1. :func:`shepp_logan` -- a 3D Shepp-Logan head phantom of linear attenuation
   coefficients ``mu`` in 1/cm (or Hounsfield units), world units in cm.
2. :func:`radon` -- parallel-beam projections: for every angle ``theta`` and
   detector position ``s`` the line integral ``p(theta, s) = int mu dt`` along
   the ray ``c + s e_s + t e_t`` with ``e_s = (cos theta, sin theta)`` and
   ``e_t = (-sin theta, cos theta)`` in the x-y plane (dimensionless).
3. :func:`add_photon_noise` -- Beer-Lambert photon counts ``N ~ Poisson(I0
   exp(-p))`` with ``I0`` the dose, and the measured ``-log(N / I0)``.
4. :func:`fbp` -- filtered back-projection: each projection is convolved with
   a ramp filter (:func:`ramp_filter`, optionally apodised) and smeared back
   over the slice, ``f(x) = int_0^pi Q_theta(x . e_s) dtheta``.

References
----------
L. A. Shepp, B. F. Logan, "The Fourier reconstruction of a head section", IEEE Trans. Nucl. Sci. 21, 1974.
A. C. Kak, M. Slaney, "Principles of Computerized Tomographic Imaging", IEEE Press 1988, ch. 3
(eq. 61: the band-limited ramp filter in the spatial domain; 3D phantom, table 3.3).
J. H. Hubbell, S. M. Seltzer, NIST X-ray mass attenuation coefficients (water: 0.19 cm^2/g near 70 keV).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from .._errors import VolkitError, check_positive, check_seed
from .._volume import Volume
from .noise import PERLIN_BOUND, fbm
from .procedural import grid

__all__ = [
    "MU_WATER",
    "shepp_logan",
    "hu_to_mu",
    "mu_to_hu",
    "Sinogram",
    "radon",
    "add_photon_noise",
    "ramp_filter",
    "angle_weights",
    "backproject",
    "fbp",
    "scan",
    "ct_scan",
    "WINDOWS",
]

#: Linear attenuation coefficient of water near 70 keV, in 1/cm (NIST XCOM: 0.193 cm^2/g x 1 g/cm^3).
MU_WATER = 0.19

HEAD_BOUNDS = ((-10.0, -10.0, -10.0), (10.0, 10.0, 10.0))

# 3D Shepp-Logan ellipsoids (Kak & Slaney's 3D head, with the contrast of the
# "modified" phantom), in coordinates normalised by ``scale``:
# semi-axes a, b, c, centre x0, y0, z0, rotation phi about z (degrees) and the
# Hounsfield units each ellipsoid adds (the ellipsoids overlap additively).
# Air is -1000 HU; skull +1000 HU (bone), brain 40 HU, ventricles (CSF) 10 HU,
# the small tumours 60-70 HU: clinically realistic values.
_ELLIPSOIDS = np.array(
    [
        # a       b      c      x0      y0      z0    phi    dHU
        [0.6900, 0.920, 0.810, 0.00, 0.0000, 0.00, 0.0, 2000.0],  # skull
        [0.6624, 0.874, 0.780, 0.00, -0.0184, 0.00, 0.0, -960.0],  # brain
        [0.1100, 0.310, 0.220, 0.22, 0.0000, 0.00, -18.0, -30.0],  # right ventricle
        [0.1600, 0.410, 0.280, -0.22, 0.0000, 0.00, 18.0, -30.0],  # left ventricle
        [0.2100, 0.250, 0.410, 0.00, 0.3500, -0.15, 0.0, 20.0],  # large tumour
        [0.0460, 0.046, 0.050, 0.00, 0.1000, 0.25, 0.0, 30.0],
        [0.0460, 0.046, 0.050, 0.00, -0.1000, 0.25, 0.0, 30.0],
        [0.0460, 0.023, 0.050, -0.08, -0.6050, 0.00, 0.0, 30.0],
        [0.0230, 0.023, 0.020, 0.00, -0.6060, 0.00, 0.0, 30.0],
        [0.0230, 0.046, 0.020, 0.06, -0.6050, 0.00, 0.0, 30.0],
    ]
)

#: Hounsfield windows ``(width, level)`` used in radiology (also in :func:`volkit.filters.window_level`).
WINDOWS = {
    "brain": (80.0, 40.0),
    "subdural": (200.0, 75.0),
    "stroke": (40.0, 40.0),
    "soft_tissue": (400.0, 40.0),
    "mediastinum": (350.0, 50.0),
    "liver": (150.0, 30.0),
    "lung": (1500.0, -600.0),
    "bone": (1800.0, 400.0),
}


def hu_to_mu(hu, mu_water=MU_WATER):
    """Hounsfield units to linear attenuation in 1/cm: ``mu = mu_water (1 + HU / 1000)``.

    Parameters
    ----------
    hu : float or array_like
        CT numbers in Hounsfield units (air -1000, water 0, bone about +1000).
    mu_water : float
        Attenuation of water in 1/cm (default :data:`MU_WATER`, 0.19 near 70 keV).

    Returns
    -------
    ndarray of float64
        Linear attenuation coefficients in 1/cm, the shape of ``hu`` (a 0-d array for a scalar).
    """
    return float(mu_water) * (1.0 + np.asarray(hu, dtype=np.float64) / 1000.0)


def mu_to_hu(mu, mu_water=MU_WATER):
    """Linear attenuation in 1/cm to Hounsfield units: ``HU = 1000 (mu - mu_water) / mu_water``.

    The inverse of :func:`hu_to_mu` for the same ``mu_water``.

    Parameters
    ----------
    mu : float or array_like
        Linear attenuation coefficients in 1/cm.
    mu_water : float
        Attenuation of water in 1/cm (default :data:`MU_WATER`).

    Returns
    -------
    ndarray of float64
        Hounsfield units, the shape of ``mu``.
    """
    return 1000.0 * (np.asarray(mu, dtype=np.float64) - float(mu_water)) / float(mu_water)


def _ellipsoid_masks(points, scale=10.0):
    """For each phantom ellipsoid, ``(mask of points inside it, its HU increment)``."""
    p = np.asarray(points, dtype=np.float64) / float(scale)
    for a, b, c, x0, y0, z0, phi, dhu in _ELLIPSOIDS:
        t = np.deg2rad(phi)
        dx, dy, dz = p[..., 0] - x0, p[..., 1] - y0, p[..., 2] - z0
        u = dx * np.cos(t) + dy * np.sin(t)
        v = -dx * np.sin(t) + dy * np.cos(t)
        yield (u / a) ** 2 + (v / b) ** 2 + (dz / c) ** 2 <= 1.0, dhu


def _shepp_logan_hu(points, scale=10.0):
    hu = np.full(np.asarray(points).shape[:-1], -1000.0)
    for inside, dhu in _ellipsoid_masks(points, scale):
        hu = hu + dhu * inside
    return hu


def _shepp_logan_field(points, scale=10.0, units="mu", mu_water=MU_WATER):
    hu = _shepp_logan_hu(points, scale)
    return hu if units == "hu" else hu_to_mu(hu, mu_water)


def shepp_logan(shape=(64, 64, 64), bounds=HEAD_BOUNDS, scale=10.0, units="mu", mu_water=MU_WATER, texture=0.0,
                supersample=1, seed=0):
    """A 3D Shepp-Logan head phantom with physical attenuation values.

    Parameters
    ----------
    shape : 3 ints
        Grid nodes along x, y, z (z is the patient's long axis; slices are x-y planes).
    bounds : ((x0, y0, z0), (x1, y1, z1))
        Grid corners in cm (default a 20 cm cube around the head).
    scale : float
        Half-width in cm of the phantom's normalised [-1, 1] frame; the skull is
        ``2 * 0.69 * scale`` wide and ``2 * 0.92 * scale`` deep.
    units : {"mu", "hu"}
        ``"mu"``: linear attenuation coefficient in 1/cm (air 0, water ``mu_water``,
        bone ``2 mu_water``); ``"hu"``: Hounsfield units (air -1000, water 0, bone +1000).
    mu_water : float
        Attenuation of water in 1/cm (default 0.19, about 70 keV).
    texture : float
        Standard-deviation-like amplitude in HU of a smooth fractal tissue texture added
        inside the head (0 for the classic piecewise-constant phantom).
    supersample : int
        Average ``supersample**3`` sub-samples per node (partial-volume effect at edges).
    seed : int
        Seed of the texture (unused when ``texture == 0``).

    Returns
    -------
    Volume
        Attenuation (1/cm) or HU on the grid; spacing in cm.
    """
    if units not in ("mu", "hu"):
        raise VolkitError(f"shepp_logan units must be 'mu' (1/cm) or 'hu' (Hounsfield), got {units!r}")
    check_positive(scale, "shepp_logan scale", "the phantom half-width in cm")
    pts, spacing, origin = grid(shape, bounds)
    s = int(supersample)
    if s < 1:
        raise VolkitError(f"shepp_logan supersample must be >= 1, got {supersample}")
    if s == 1:
        hu = _shepp_logan_hu(pts, scale)
    else:
        offs = ((np.arange(s) + 0.5) / s - 0.5)
        hu = np.zeros(pts.shape[:-1])
        for ox in offs:
            for oy in offs:
                for oz in offs:
                    hu += _shepp_logan_hu(pts + spacing * np.array([ox, oy, oz]), scale)
        hu /= s**3
    if texture:
        head = hu > -500.0
        hu = hu + head * float(texture) * fbm(pts / float(scale), frequency=8.0, octaves=3, seed=seed) / PERLIN_BOUND
    data = hu if units == "hu" else hu_to_mu(hu, mu_water)
    return Volume(data, spacing=spacing, origin=origin, name="shepp_logan")


shepp_logan.field = _shepp_logan_field


@dataclasses.dataclass
class Sinogram:
    """Parallel-beam projections of a stack of slices.

    Attributes
    ----------
    data : ndarray, shape (n_angles, n_detector, nz)
        Line integrals of ``mu`` (dimensionless), one row per angle, one column per z slice.
    angles : ndarray
        Projection angles in radians, covering ``[0, pi)`` uniformly.
    detector_spacing : float
        Distance between detector bins in world units (cm); bin ``k`` sits at
        ``s_k = (k - (n_detector - 1) / 2) * detector_spacing`` from the rotation centre.
    center : ndarray, shape (2,)
        Rotation centre (x, y) in world units.
    grid_shape, grid_spacing, grid_origin :
        The grid of the scanned volume; :func:`fbp` reconstructs onto it by default.
    dose : float or None
        Incident photons per detector bin and projection, ``None`` for noise-free data.
    photon_floor : int
        How many bins recorded zero photons and were clamped to one (see :func:`add_photon_noise`).
    """

    data: np.ndarray
    angles: np.ndarray
    detector_spacing: float
    center: np.ndarray
    grid_shape: tuple
    grid_spacing: np.ndarray
    grid_origin: np.ndarray
    dose: float | None = None
    photon_floor: int = 0

    @property
    def detector_positions(self) -> np.ndarray:
        n = self.data.shape[1]
        return (np.arange(n) - (n - 1) / 2.0) * self.detector_spacing

    def replace(self, **changes) -> "Sinogram":
        """A copy with some fields changed (:func:`dataclasses.replace`).

        Parameters
        ----------
        **changes
            New values of fields by name, e.g. ``data=...`` or ``dose=1e4``.

        Returns
        -------
        Sinogram
            A new sinogram; this one is unchanged.
        """
        return dataclasses.replace(self, **changes)


def _angles(n_angles):
    if np.ndim(n_angles) == 0:
        n = int(n_angles)
        if n < 1:
            raise VolkitError(f"n_angles must be >= 1, got {n_angles}")
        return np.arange(n) * np.pi / n
    a = np.asarray(n_angles, dtype=np.float64).ravel()
    if a.size < 1 or not np.all(np.isfinite(a)):
        raise VolkitError("angles must be a non-empty sequence of finite angles in radians")
    return a


def radon(volume: Volume, angles=180, detector_spacing=None, n_detector=None, step=None) -> Sinogram:
    """Parallel-beam projections of every z slice (the Radon transform, slide 11).

    Each line integral is a Riemann sum of bilinear samples of the slice taken
    every ``step`` along the ray; outside the grid the volume is zero.

    Parameters
    ----------
    volume : Volume
        Attenuation in 1/(world unit) (e.g. from :func:`shepp_logan`).
    angles : int or sequence of float
        Number of angles spread uniformly over ``[0, pi)``, or the angles in radians.
    detector_spacing : float, optional
        Bin width in world units (default: the smaller of the x and y spacing).
    n_detector : int, optional
        Number of bins (default: enough to cover the slice diagonal, odd so a bin sits on the centre).
    step : float, optional
        Sample distance along each ray (default: half the detector spacing).

    Returns
    -------
    Sinogram
    """
    if volume.channels != 1:
        raise VolkitError("radon needs a scalar volume (no channel axis)")
    from scipy.ndimage import map_coordinates

    theta = _angles(angles)
    sx, sy = volume.spacing[:2]
    ds = float(min(sx, sy)) if detector_spacing is None else check_positive(detector_spacing, "detector_spacing")
    lx, ly = volume.extent[:2]
    half_diag = 0.5 * float(np.hypot(lx, ly))
    if n_detector is None:
        n_detector = 2 * int(np.ceil(half_diag / ds)) + 1
    n_detector = int(n_detector)
    dt = 0.5 * ds if step is None else check_positive(step, "step")
    nt = 2 * int(np.ceil(half_diag / dt)) + 1
    t = (np.arange(nt) - (nt - 1) / 2.0) * dt
    s = (np.arange(n_detector) - (n_detector - 1) / 2.0) * ds
    center = volume.center[:2]
    nz = volume.shape[2]
    out = np.empty((theta.size, n_detector, nz))
    kz = np.broadcast_to(np.arange(nz, dtype=np.float64), (n_detector, nt, nz))
    for a, th in enumerate(theta):
        c, sn = np.cos(th), np.sin(th)
        x = center[0] + s[:, None] * c - t[None, :] * sn
        y = center[1] + s[:, None] * sn + t[None, :] * c
        ix = np.broadcast_to(((x - volume.origin[0]) / sx)[..., None], kz.shape)
        iy = np.broadcast_to(((y - volume.origin[1]) / sy)[..., None], kz.shape)
        vals = map_coordinates(volume.data, [ix, iy, kz], order=1, mode="constant", cval=0.0)
        out[a] = vals.sum(axis=1) * dt
    return Sinogram(out, theta, ds, center.copy(), volume.shape, volume.spacing.copy(), volume.origin.copy())


def add_photon_noise(sinogram: Sinogram, dose, seed=0) -> Sinogram:
    """Photon-count noise: ``N ~ Poisson(dose * exp(-p))``, measured ``p' = -log(max(N, 1) / dose)``.

    Parameters
    ----------
    sinogram : Sinogram
        Noise-free line integrals.
    dose : float
        Incident photons per detector bin and projection (``I0``). The variance
        of ``p'`` is about ``1 / (dose * exp(-p))``: ten times the dose, a
        tenth of the variance.
    seed : int
        Seed of the Poisson draws.

    Returns
    -------
    Sinogram
        With ``dose`` set and ``photon_floor`` the number of bins that counted
        zero photons (clamped to one; a warning is issued when there are any).
    """
    dose = check_positive(dose, "dose", "incident photons per detector bin, e.g. 1e4")
    rng = np.random.default_rng(check_seed(seed))
    counts = rng.poisson(dose * np.exp(-sinogram.data))
    zero = int(np.count_nonzero(counts == 0))
    if zero:
        warnings.warn(
            f"add_photon_noise: {zero} of {counts.size} detector bins counted no photons at dose {dose:g} "
            "(photon starvation); clamped to one photon. Raise the dose to avoid streaks.",
            stacklevel=2,
        )
    p = -np.log(np.maximum(counts, 1) / dose)
    return sinogram.replace(data=p, dose=dose, photon_floor=zero)


def _window(name, f):
    """Apodisation window at frequency ``f`` in cycles per sample (|f| <= 1/2)."""
    if name == "ramp":
        return np.ones_like(f)
    if name in ("shepp_logan", "shepp-logan"):
        return np.sinc(f)  # sin(pi f) / (pi f)
    if name == "cosine":
        return np.cos(np.pi * f)
    if name == "hamming":
        return 0.54 + 0.46 * np.cos(2 * np.pi * f)
    if name == "hann":
        return 0.5 + 0.5 * np.cos(2 * np.pi * f)
    raise VolkitError(f"unknown FBP filter {name!r}; choose one of {', '.join(FBP_FILTERS)}")


FBP_FILTERS = ("ramp", "shepp_logan", "cosine", "hamming", "hann")


def ramp_filter(projections, detector_spacing, window="ramp", size=None) -> np.ndarray:
    """Convolve projections with the band-limited ramp filter along axis 1 (the detector).

    The filter is Kak & Slaney's spatial-domain ramp (eq. 3.61) for bin width ``tau``::

        h(0) = 1 / (4 tau^2),  h(n) = 0 for even n,  h(n) = -1 / (n pi tau)^2 for odd n,

    applied as ``Q(n tau) = tau sum_k h((n - k) tau) p(k tau)`` through FFTs on
    a zero-padded detector (at least twice as long, so the convolution is not
    circular). Defining the filter in space rather than sampling ``|omega|``
    avoids the DC offset of the naive frequency-domain ramp. An apodisation
    ``window`` (``shepp_logan``: ``sinc(f)``, ``cosine``, ``hamming``, ``hann``)
    multiplies its frequency response to damp high-frequency noise.

    Without a window any padded length ``size >= 2 n_detector`` gives the same
    linear convolution (up to rounding); a window is sampled at the padded
    length's frequencies, so the result depends on ``size`` slightly.

    Parameters
    ----------
    projections : ndarray, shape (n_angles, n_detector, ...)
    detector_spacing : float
    window : str
    size : int, optional
        The padded length (at least ``2 * n_detector``; default the next power of two, at least 64).

    Returns
    -------
    ndarray, same shape: filtered projections ``Q``, in units of 1 / length^2 times ``p``.
    """
    p = np.asarray(projections, dtype=np.float64)
    if p.ndim < 2:
        raise VolkitError(f"projections must have shape (n_angles, n_detector, ...), got {p.shape}")
    tau = check_positive(detector_spacing, "detector_spacing")
    n = p.shape[1]
    if size is None:
        size = max(64, int(2 ** np.ceil(np.log2(2 * n))))
    elif int(size) < 2 * n:
        raise VolkitError(f"size={size} is shorter than 2 * n_detector = {2 * n}: the convolution would wrap around; "
                          f"pass size >= {2 * n} or leave it out")
    size = int(size)
    k = np.rint(np.fft.fftfreq(size) * size)  # signed integer offsets 0, 1, ..., -1 (exact for any size)
    h = np.zeros(size)
    h[0] = 1.0 / (4.0 * tau * tau)
    odd = (np.abs(k) % 2) == 1
    h[odd] = -1.0 / (np.pi * k[odd] * tau) ** 2
    response = tau * np.real(np.fft.fft(h)) * _window(window, np.fft.fftfreq(size))
    shape = [1] * p.ndim
    shape[1] = size
    spectrum = np.fft.fft(p, n=size, axis=1) * response.reshape(shape)
    return np.real(np.fft.ifft(spectrum, axis=1))[:, :n]


def angle_weights(angles) -> np.ndarray:
    """The quadrature weight ``d theta`` of each projection angle in ``int_0^pi ... d theta``.

    ``pi / K`` for K angles covering ``[0, pi)`` uniformly (the usual scan). Otherwise each
    angle gets half the distance to its neighbours (angles taken modulo pi, on a circle), and a
    gap wider than 1.5 median steps (a missing wedge: a limited tilt range) counts as one median
    step, so the angles at its edges are not weighted as if they filled it.

    Parameters
    ----------
    angles : array_like of float, shape (K,)
        Projection angles in radians, in any order (repeats modulo pi are allowed).

    Returns
    -------
    ndarray of float64, shape (K,)
        The weight of each angle in radians, in the order of ``angles``; they sum to pi for a
        scan without a missing wedge (a single angle gets pi).
    """
    theta = np.asarray(angles, dtype=np.float64).ravel()
    k = theta.size
    if k == 1:
        return np.array([np.pi])
    t = np.mod(theta, np.pi)
    order = np.argsort(t)
    ts = t[order]
    gaps = np.diff(np.concatenate([ts, [ts[0] + np.pi]]))  # gaps[i]: from ts[i] to the next angle
    if np.allclose(gaps, np.pi / k, rtol=1e-9, atol=0):
        return np.full(k, np.pi / k)
    m = float(np.median(gaps))
    gaps = np.where(gaps > 1.5 * m, m, gaps)
    w_sorted = 0.5 * (gaps + np.roll(gaps, 1))
    w = np.empty(k)
    w[order] = w_sorted
    return w


def backproject(filtered, angles, detector_spacing, center, shape, spacing, origin, weights=None) -> np.ndarray:
    """Smear filtered projections back over the slices: ``f(x) = sum_i w_i Q_i(x . e_s(theta_i))``.

    ``w_i`` is ``weights(angles)``, :func:`angle_weights` by default (``pi / K`` for a full, uniform scan). ``Q_i`` is
    linearly interpolated between detector bins and zero beyond the detector.

    Parameters
    ----------
    filtered : array_like, shape (K, n_detector, nz)
        Ramp-filtered projections ``Q_i``, one row per angle, one column per z slice.
    angles : array_like of float, shape (K,)
        Projection angles in radians.
    detector_spacing : float
        Distance between detector bins in world units (bin ``k`` sits at
        ``(k - (n_detector - 1) / 2) * detector_spacing`` from the rotation centre).
    center : array_like, shape (2,)
        Rotation centre (x, y) in world units.
    shape : tuple of int
        Output grid ``(nx, ny, nz)``; ``nz`` must equal the projections' number of slices.
    spacing : array_like, shape (3,)
        Output voxel spacing in world units (only x and y are used).
    origin : array_like, shape (3,)
        World position of voxel ``(0, 0, 0)`` (only x and y are used).
    weights : callable, optional
        ``weights(angles) -> ndarray (K,)``, the quadrature weight of each angle
        (default :func:`angle_weights`).

    Returns
    -------
    ndarray of float64, shape (nx, ny, nz)
        The back-projected slices (1/cm for projections of a phantom in cm).
    """
    q = np.asarray(filtered, dtype=np.float64)
    theta = np.asarray(angles, dtype=np.float64)
    nx, ny, nz = (int(v) for v in shape)
    n_det = q.shape[1]
    x = origin[0] + np.arange(nx) * spacing[0] - center[0]
    y = origin[1] + np.arange(ny) * spacing[1] - center[1]
    xx, yy = np.meshgrid(x, y, indexing="ij")
    out = np.zeros((nx * ny, nz))
    weights = np.asarray((angle_weights if weights is None else weights)(theta), dtype=np.float64).reshape(-1)
    if weights.shape != theta.shape or not np.all(np.isfinite(weights)):
        raise VolkitError(f"angle weights must be {theta.size} finite numbers, one per angle; got shape {weights.shape}")
    uniform = np.all(weights == weights[0])
    for qi, th, wi in zip(q, theta, weights):
        u = ((xx * np.cos(th) + yy * np.sin(th)) / detector_spacing + (n_det - 1) / 2.0).ravel()
        i0 = np.floor(u).astype(np.int64)
        w = (u - i0)[:, None]
        valid = (i0 >= 0) & (i0 < n_det - 1)
        i0c = np.clip(i0, 0, n_det - 2)
        vals = (1 - w) * qi[i0c] + w * qi[i0c + 1]
        # the last bin itself (u == n_det - 1) is on the detector too
        last = np.isclose(u, n_det - 1)
        vals[last] = qi[n_det - 1]
        contrib = np.where((valid | last)[:, None], vals, 0.0)
        out += contrib if uniform else wi * contrib
    return (out * weights[0] if uniform else out).reshape(nx, ny, nz)


def fbp(sinogram: Sinogram, filter="ramp", shape=None, spacing=None, origin=None, ramp=None, weights=None) -> Volume:
    """Filtered back-projection onto a grid (default: the grid that was scanned).

    Parameters
    ----------
    sinogram : Sinogram
        Projections, usually over angles covering ``[0, pi)`` uniformly; other angle sets
        (a limited tilt range) are weighted by :func:`angle_weights`.
    filter : str
        Apodisation of the ramp: ``ramp`` (none), ``shepp_logan``, ``cosine``, ``hamming`` or ``hann``.
    shape, spacing, origin : optional
        Output grid in x and y (z always follows the sinogram's slices).
    ramp : callable, optional
        The filtering stage ``ramp(projections, detector_spacing, window) -> filtered``
        (default :func:`ramp_filter`); pass a student's implementation here.
    weights : callable, optional
        The angular quadrature ``weights(angles) -> d theta per angle`` (default :func:`angle_weights`).

    Returns
    -------
    Volume
        Reconstructed attenuation (1/cm for a phantom in cm) with the scanned spacing.
    """
    if filter not in FBP_FILTERS and filter != "shepp-logan":
        raise VolkitError(f"unknown FBP filter {filter!r}; choose one of {', '.join(FBP_FILTERS)}")
    ramp = ramp_filter if ramp is None else ramp
    shape = sinogram.grid_shape if shape is None else tuple(int(v) for v in shape)
    spacing = sinogram.grid_spacing if spacing is None else np.broadcast_to(np.asarray(spacing, float), (3,))
    origin = sinogram.grid_origin if origin is None else np.asarray(origin, float)
    if shape[2] != sinogram.data.shape[2]:
        raise VolkitError(f"fbp shape has {shape[2]} z slices but the sinogram has {sinogram.data.shape[2]}")
    q = ramp(sinogram.data, sinogram.detector_spacing, filter)
    data = backproject(q, sinogram.angles, sinogram.detector_spacing, sinogram.center, shape, spacing, origin, weights)
    return Volume(data, spacing=spacing, origin=origin, name=f"fbp({filter}, {sinogram.angles.size} angles)")


def scan(volume: Volume, angles=180, dose=None, seed=0, filter="ramp") -> tuple[Sinogram, Volume]:
    """Project, add photon noise if ``dose`` is given, reconstruct: ``(sinogram, reconstruction)``.

    :func:`radon`, then :func:`add_photon_noise` when ``dose`` is set, then :func:`fbp` onto the scanned grid.

    Parameters
    ----------
    volume : Volume
        Scalar attenuation volume in 1/(world unit), e.g. :func:`shepp_logan`.
    angles : int or sequence of float
        Number of angles spread uniformly over ``[0, pi)`` (default 180), or the angles in radians.
    dose : float, optional
        Incident photons per detector bin and projection; ``None`` (default) for noise-free projections.
    seed : int
        Seed of the photon noise (default 0).
    filter : str
        FBP apodisation: ``ramp`` (default), ``shepp_logan``, ``cosine``, ``hamming`` or ``hann``.

    Returns
    -------
    sinogram : Sinogram
        The (noisy) projections.
    reconstruction : Volume
        The FBP reconstruction on the grid of ``volume``.
    """
    sino = radon(volume, angles)
    if dose is not None:
        sino = add_photon_noise(sino, dose, seed=seed)
    return sino, fbp(sino, filter=filter)


def ct_scan(shape=(48, 48, 48), bounds=HEAD_BOUNDS, angles=90, dose=None, filter="ramp", units="mu", seed=0) -> Volume:
    """Generator: a simulated CT reconstruction of :func:`shepp_logan` (scan, photon noise, FBP).

    Parameters
    ----------
    shape, bounds :
        Grid of the phantom and of the reconstruction (cm).
    angles : int
        Projection angles over 180 degrees; few angles give streaks.
    dose : float, optional
        Incident photons per detector bin (``None``: noise-free).
    filter : str
        FBP apodisation (``ramp``, ``shepp_logan``, ``cosine``, ``hamming``, ``hann``).
    units : {"mu", "hu"}
        Reconstructed attenuation in 1/cm, or Hounsfield units.
    seed : int
        Seed of the photon noise.

    Returns
    -------
    Volume
        The reconstruction on the phantom's grid (spacing in cm), in 1/cm or in HU (``units``).
    """
    phantom = shepp_logan(shape, bounds, supersample=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # photon starvation is part of what a low-dose scene shows
        _, rec = scan(phantom, angles, dose, seed, filter)
    data = mu_to_hu(rec.data) if units == "hu" else rec.data
    return rec.with_data(data, name="ct_scan")
