"""Procedural volumes: analytic fields sampled on a grid (slide 16).

Each generator evaluates a mathematical description on the nodes of a
rectilinear grid spanning ``bounds`` and returns a :class:`volkit.Volume`.
The analytic function itself is available as ``<generator>.field(points,
...)`` so accuracy tests can compare a reconstruction with the truth.
Values are dimensionless unless stated; world units are arbitrary but
consistent (a transfer function's sigma_t is per world unit).
"""

from __future__ import annotations

import inspect

import numpy as np

import volkit.registry as registry
from .._errors import VolkitError
from .._volume import Volume
from .noise import PERLIN_BOUND, fbm

__all__ = [
    "grid",
    "constant",
    "linear_ramp",
    "gaussian_blobs",
    "gaussian_optical_depth",
    "exponential_fog",
    "marschner_lobb",
    "perlin_fog",
    "GENERATORS",
    "generate",
]

DEFAULT_BOUNDS = ((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0))


def grid(shape=(64, 64, 64), bounds=DEFAULT_BOUNDS):
    """``(points (nx, ny, nz, 3), spacing, origin)`` of a grid whose first and last nodes lie on ``bounds``.

    Parameters
    ----------
    shape : 3 ints
    bounds : ((x0, y0, z0), (x1, y1, z1))

    Returns
    -------
    points : (nx, ny, nz, 3)
    spacing : (3,)
    origin : (3,)
    """
    try:
        shape = tuple(int(s) for s in shape)
    except TypeError:
        shape = (int(shape),) * 3
    if len(shape) != 3 or min(shape) < 2:
        raise VolkitError(f"shape must be 3 integers >= 2, got {shape}")
    lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
    if lo.shape != (3,) or hi.shape != (3,) or np.any(hi <= lo):
        raise VolkitError(f"bounds must be ((x0, y0, z0), (x1, y1, z1)) with x1 > x0 etc., got {bounds!r}")
    spacing = (hi - lo) / (np.asarray(shape) - 1)
    axes = [lo[a] + np.arange(shape[a]) * spacing[a] for a in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    return pts, spacing, lo


def _sampled(fn, shape, bounds, name, **params):
    pts, spacing, origin = grid(shape, bounds)
    return Volume(fn(pts, **params), spacing=spacing, origin=origin, name=name)


def _constant_field(points, value=1.0):
    return np.full(np.asarray(points).shape[:-1], float(value))


def constant(shape=(8, 8, 8), bounds=DEFAULT_BOUNDS, value=1.0):
    """The same value everywhere: the homogeneous medium of Beer's law (slide 30).

    Parameters
    ----------
    shape : 3 ints
        Nodes per axis.
    bounds : ((x0, y0, z0), (x1, y1, z1))
        The first and last nodes' positions.
    value : float

    Returns
    -------
    Volume
    """
    return _sampled(_constant_field, shape, bounds, "constant", value=value)


def _ramp_field(points, gradient=(1.0, 0.0, 0.0), offset=0.0):
    return np.asarray(points) @ np.asarray(gradient, dtype=np.float64) + float(offset)


def linear_ramp(shape=(16, 16, 16), bounds=DEFAULT_BOUNDS, gradient=(1.0, 0.0, 0.0), offset=0.0):
    """``offset + gradient . p``: a linear field, reproduced exactly by trilinear interpolation.

    Parameters
    ----------
    shape : 3 ints
        Nodes per axis.
    bounds : ((x0, y0, z0), (x1, y1, z1))
        The first and last nodes' positions.
    gradient : 3 floats
    offset : float

    Returns
    -------
    Volume
    """
    return _sampled(_ramp_field, shape, bounds, "linear_ramp", gradient=gradient, offset=offset)


def _blobs_field(points, centers=((0.0, 0.0, 0.0),), sigmas=(0.35,), amplitudes=(1.0,)):
    points = np.asarray(points, dtype=np.float64)
    centers = np.atleast_2d(np.asarray(centers, dtype=np.float64))
    k = len(centers)
    sigmas = np.broadcast_to(np.asarray(sigmas, dtype=np.float64), (k,))
    amplitudes = np.broadcast_to(np.asarray(amplitudes, dtype=np.float64), (k,))
    if centers.shape[1] != 3:
        raise VolkitError(f"gaussian_blobs centers must be (k, 3), got {centers.shape}")
    if np.any(sigmas <= 0):
        raise VolkitError("gaussian_blobs sigmas must be > 0")
    out = np.zeros(points.shape[:-1])
    for c, s, a in zip(centers, sigmas, amplitudes):
        out += a * np.exp(-np.sum((points - c) ** 2, axis=-1) / (2 * s * s))
    return out


def gaussian_optical_depth(origins, directions, t0, t1, center=(0.0, 0.0, 0.0), sigma=0.35, amplitude=1.0, density=1.0):
    """Closed-form optical depth of one Gaussian blob along rays.

    ``tau = int_{t0}^{t1} density * amplitude * exp(-|o + t d - c|^2 / (2 sigma^2)) dt``
    for unit directions ``d``: with ``t_c = (c - o) . d`` the closest approach
    and ``r`` the distance of the line from ``c``,
    ``tau = density a exp(-r^2 / (2 s^2)) s sqrt(pi / 2) [erf((t1 - t_c) / (s sqrt 2)) - erf((t0 - t_c) / (s sqrt 2))]``.
    The reference the marching and Monte Carlo tests compare against.

    Parameters
    ----------
    origins, directions : (N, 3), unit directions
    t0, t1 : (N,)
    center : 3 floats
    sigma, amplitude, density : float

    Returns
    -------
    (N,) optical depth
    """
    from scipy.special import erf

    o = np.asarray(origins, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    c = np.asarray(center, dtype=np.float64)
    tc = np.sum((c - o) * d, axis=-1)
    r2 = np.sum((o + tc[..., None] * d - c) ** 2, axis=-1)
    s = float(sigma)
    k = s * np.sqrt(2.0)
    return float(density) * float(amplitude) * np.exp(-r2 / (2 * s * s)) * s * np.sqrt(np.pi / 2) * (
        erf((np.asarray(t1) - tc) / k) - erf((np.asarray(t0) - tc) / k))


def gaussian_blobs(shape=(64, 64, 64), bounds=DEFAULT_BOUNDS, centers=((0.0, 0.0, 0.0),), sigmas=(0.35,), amplitudes=(1.0,)):
    """A sum of isotropic Gaussians ``sum_i a_i exp(-|p - c_i|^2 / (2 s_i^2))`` (slide 16).

    Along a ray through a single blob the optical depth has a closed form in
    terms of the error function, which the accuracy tests use.

    Parameters
    ----------
    shape : 3 ints
        Nodes per axis.
    bounds : ((x0, y0, z0), (x1, y1, z1))
        The first and last nodes' positions.
    centers : (k, 3)
    sigmas, amplitudes : (k,)

    Returns
    -------
    Volume
    """
    return _sampled(_blobs_field, shape, bounds, "gaussian_blobs", centers=centers, sigmas=sigmas, amplitudes=amplitudes)


def _fog_field(points, density=1.0, height_scale=0.5, axis=2, base=-1.0):
    z = np.asarray(points, dtype=np.float64)[..., int(axis)]
    return float(density) * np.exp(-(z - float(base)) / float(height_scale))


def exponential_fog(shape=(32, 32, 32), bounds=DEFAULT_BOUNDS, density=1.0, height_scale=0.5, axis=2, base=-1.0):
    """Height fog ``density * exp(-(z - base) / height_scale)``: smooth, so it shows a marcher's true order.

    Parameters
    ----------
    shape : 3 ints
        Nodes per axis.
    bounds : ((x0, y0, z0), (x1, y1, z1))
        The first and last nodes' positions.
    density, height_scale : float
    axis : int
        The height axis.
    base : float
        Height where the density is ``density``.

    Returns
    -------
    Volume
    """
    if height_scale <= 0:
        raise VolkitError("exponential_fog height_scale must be > 0")
    return _sampled(_fog_field, shape, bounds, "exponential_fog", density=density, height_scale=height_scale, axis=axis, base=base)


def _ml_field(points, f_m=6.0, alpha=0.25):
    p = np.asarray(points, dtype=np.float64)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    r = np.sqrt(x * x + y * y)
    rho = np.cos(2 * np.pi * f_m * np.cos(np.pi * r / 2))
    return (1 - np.sin(np.pi * z / 2) + alpha * (1 + rho)) / (2 * (1 + alpha))


def marschner_lobb(shape=(41, 41, 41), bounds=DEFAULT_BOUNDS, f_m=6.0, alpha=0.25):
    """The Marschner-Lobb test signal on [-1, 1]^3, values in [0, 1].

    Reference: S. Marschner, R. Lobb, "An evaluation of reconstruction
    filters for volume rendering", IEEE Visualization 1994. Near the Nyquist
    limit at the classic 41^3 resolution, so filter differences are obvious.

    Parameters
    ----------
    shape : 3 ints
        Nodes per axis.
    bounds : ((x0, y0, z0), (x1, y1, z1))
        The first and last nodes' positions.
    f_m, alpha : float
        The signal's parameters (the paper's 6 and 0.25).

    Returns
    -------
    Volume
    """
    return _sampled(_ml_field, shape, bounds, "marschner_lobb", f_m=f_m, alpha=alpha)


def _perlin_fog_field(points, density=1.0, contrast=0.8, frequency=2.0, octaves=4, persistence=0.5, seed=0):
    n = fbm(points, frequency=frequency, octaves=octaves, persistence=persistence, seed=seed) / PERLIN_BOUND
    return float(density) * np.maximum(0.0, 1.0 + float(contrast) * n)


def perlin_fog(shape=(48, 48, 48), bounds=DEFAULT_BOUNDS, density=1.0, contrast=0.8, frequency=2.0, octaves=4,
               persistence=0.5, seed=0):
    """Non-homogeneous fog: ``density * max(0, 1 + contrast * fbm(p) / (sqrt(3)/2))`` (slide 16).

    Parameters
    ----------
    density : float
        Mean density (the value where the noise is zero), per world unit once a transfer function maps it.
    contrast : float
        Relative amplitude of the fluctuations; with ``contrast <= 1`` the fog is never clipped.
    frequency, octaves, persistence : float, int, float
        Fractal noise parameters (:func:`volkit.acquire.noise.fbm`): base lattice frequency in nodes
        per world unit, number of octaves, amplitude ratio between octaves.
    seed : int
        Seed of the noise tables; the same seed gives the same fog.

    Returns
    -------
    Volume
    """
    if density < 0 or contrast < 0:
        raise VolkitError(f"perlin_fog density and contrast must be >= 0, got {density}, {contrast}")
    return _sampled(_perlin_fog_field, shape, bounds, "perlin_fog", density=density, contrast=contrast,
                    frequency=frequency, octaves=octaves, persistence=persistence, seed=seed)


constant.field = _constant_field
linear_ramp.field = _ramp_field
gaussian_blobs.field = _blobs_field
exponential_fog.field = _fog_field
marschner_lobb.field = _ml_field
perlin_fog.field = _perlin_fog_field

#: Name -> generator for scene files (``[volume] generator = "..."``), derived from :mod:`volkit.registry`.
GENERATORS = registry.table("generator")


def generate(name: str, **params) -> Volume:
    """Call a generator by name; an unknown name or parameter gets an error listing the valid ones.

    Parameters
    ----------
    name : str
        A ``generator`` name of :mod:`volkit.registry`.
    **params
        The generator's keyword arguments.

    Returns
    -------
    Volume
    """
    try:
        fn = GENERATORS[name]
    except KeyError:
        raise VolkitError(f"unknown volume generator {name!r}; valid generators: {', '.join(sorted(GENERATORS))}") from None
    valid = set(inspect.signature(fn).parameters)
    unknown = set(params) - valid
    if unknown:
        raise VolkitError(f"generator {name!r} has no parameter(s) {sorted(unknown)}; valid: {sorted(valid)}")
    return fn(**params)
