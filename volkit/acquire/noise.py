"""Seeded gradient (Perlin) noise and fractal sums of it (slide 16: non-homogeneous media).

Gradient noise assigns a pseudo-random unit gradient vector to every node of
an integer lattice and blends the linear ramps ``g . (p - node)`` of the
eight corners of the cell containing ``p`` with a quintic fade curve, so the
noise is zero on lattice nodes, C2 continuous, and has the corner gradient as
its gradient at each node. A fractal (fBm) sum adds octaves of increasing
frequency and decreasing amplitude.

References
----------
K. Perlin, "An image synthesizer", SIGGRAPH 1985.
K. Perlin, "Improving noise", SIGGRAPH 2002 (the quintic fade 6t^5 - 15t^4 + 10t^3).
"""

from __future__ import annotations

import numpy as np

from .._errors import VolkitError, check_seed

__all__ = ["perlin", "fbm", "PERLIN_BOUND"]

#: The largest magnitude 3D gradient noise with unit gradients can reach, sqrt(3)/2.
PERLIN_BOUND = float(np.sqrt(3.0) / 2.0)

_PERIOD = 256


def _tables(seed: int):
    """A permutation of the lattice (period 256) and 256 random unit gradients, from ``seed``."""
    rng = np.random.default_rng(seed)
    perm = rng.permutation(_PERIOD)
    g = rng.normal(size=(_PERIOD, 3))
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    return np.concatenate([perm, perm]), g


def _fade(t):
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def perlin(points, frequency=1.0, seed=0) -> np.ndarray:
    """Gradient noise at world ``points`` ``(..., 3)``, values in ``[-sqrt(3)/2, sqrt(3)/2]``.

    Parameters
    ----------
    points : array_like, shape (..., 3)
        World positions.
    frequency : float
        Lattice nodes per world unit; the noise has features about ``1 / frequency`` wide.
    seed : int
        Selects the permutation and gradient tables; the same seed gives the same noise.

    Returns
    -------
    ndarray, shape (...)
        Dimensionless noise, zero at every lattice node, periodic with period ``256 / frequency``.
    """
    p = np.asarray(points, dtype=np.float64) * float(frequency)
    if p.shape[-1:] != (3,):
        raise VolkitError(f"perlin points must have shape (..., 3), got {p.shape}")
    perm, grads = _tables(check_seed(seed))
    cell = np.floor(p)
    f = p - cell
    c = cell.astype(np.int64) % _PERIOD
    u = _fade(f)
    out = np.zeros(p.shape[:-1])
    for dx in (0, 1):
        wx = u[..., 0] if dx else 1.0 - u[..., 0]
        hx = perm[c[..., 0] + dx]
        for dy in (0, 1):
            wy = u[..., 1] if dy else 1.0 - u[..., 1]
            hy = perm[hx + c[..., 1] + dy]
            for dz in (0, 1):
                wz = u[..., 2] if dz else 1.0 - u[..., 2]
                g = grads[perm[hy + c[..., 2] + dz]]
                d = f - np.array([dx, dy, dz], dtype=np.float64)
                out += wx * wy * wz * np.sum(g * d, axis=-1)
    return out


def fbm(points, frequency=1.0, octaves=4, persistence=0.5, lacunarity=2.0, seed=0) -> np.ndarray:
    """Fractal Brownian motion: ``sum_o persistence**o * perlin(p, frequency * lacunarity**o)``.

    Each octave uses its own seed (``seed + o``) so octaves are uncorrelated.
    The result is normalised by ``sum_o persistence**o``, so it stays within
    ``[-sqrt(3)/2, sqrt(3)/2]`` like a single octave.

    Parameters
    ----------
    points : (..., 3)
    frequency : float
    octaves : int
    persistence, lacunarity : float
    seed : int

    Returns
    -------
    (...) array
    """
    octaves = int(octaves)
    if octaves < 1:
        raise VolkitError(f"fbm octaves must be >= 1, got {octaves}")
    total = np.zeros(np.asarray(points).shape[:-1])
    norm = 0.0
    for o in range(octaves):
        amp = float(persistence) ** o
        total += amp * perlin(points, float(frequency) * float(lacunarity) ** o, seed=check_seed(seed) + o)
        norm += amp
    return total / norm
