"""Reconstruction stage: evaluate a sampled volume at arbitrary world points.

Every reconstruction filter has the signature ``filter(volume, points)``:

* ``volume`` is a :class:`volkit.Volume` (scalar, or with a trailing channel axis),
* ``points`` are world positions of shape ``(..., 3)``,
* the result has shape ``(...)`` for a scalar volume, ``(..., C)`` otherwise,
* points outside the bounds ``[origin, origin + (shape - 1) * spacing]``
  reconstruct to zero.

Any function with this signature can be passed to :func:`volkit.render`
(``reconstruct=...``), which is how a student's trilinear interpolation
drops into the real renderer.

Filters (lecture slides 18-20):

``nearest``
    Cell-centred: every sample fills the box of half a spacing around its node.
``trilinear``
    Node-centred: successive linear interpolations along x, then y, then z.
``catmull_rom``
    Tricubic Catmull-Rom spline, 4 x 4 x 4 taps; interpolating and C1, exact
    for quadratic fields.
``gradient``
    Central-difference gradient on the grid, reconstructed with a filter
    (trilinear by default); used for shading and isosurface normals.
"""

from __future__ import annotations

import weakref

import numpy as np

import volkit.registry as registry
from ._errors import check_points
from ._volume import Volume

__all__ = ["nearest", "trilinear", "catmull_rom", "gradient", "lerp", "FILTERS", "get_filter"]

# Points this close to a face (in voxel units) count as inside; it absorbs
# the rounding of ``origin + t * direction`` at the ray's entry and exit.
_INSIDE_EPS = 1e-9


def lerp(a, b, w):
    """Linear interpolation ``(1 - w) a + w b`` (the building block of slide 20).

    Computed as ``a + w (b - a)``, the same value with one multiplication fewer.

    Parameters
    ----------
    a, b, w : arrays (broadcast)

    Returns
    -------
    array
    """
    return a + w * (b - a)


def _grid_coordinates(volume: Volume, points: np.ndarray):
    """Continuous grid coordinates, clipped to the grid, and the inside mask."""
    g = volume.world_to_index(points)
    inside = np.ones(g.shape[:-1], dtype=bool)
    for a, n in enumerate(volume.shape):  # per axis: faster than a reduction over the short last axis
        inside &= (g[..., a] >= -_INSIDE_EPS) & (g[..., a] <= n - 1 + _INSIDE_EPS)
    return np.clip(g, 0.0, np.asarray(volume.shape, dtype=np.float64) - 1), inside


def _flat(volume: Volume):
    """Samples as a flat table (``(N,)`` scalar or ``(N, C)``) plus the flat strides of x and y."""
    nx, ny, nz = volume.shape
    shape = (nx * ny * nz,) if volume.data.ndim == 3 else (nx * ny * nz, volume.channels)
    return volume.data.reshape(shape), ny * nz, nz


def _gather(table: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``table[index]`` along the first axis (np.take is several times faster than fancy indexing)."""
    return np.take(table, index, axis=0)


def _channels(volume: Volume, w: np.ndarray) -> np.ndarray:
    """Weights shaped to broadcast over a trailing channel axis, if the volume has one."""
    return w if volume.data.ndim == 3 else w[..., None]


def _finish(volume: Volume, values: np.ndarray, inside: np.ndarray) -> np.ndarray:
    return np.where(_channels(volume, inside), values, 0.0)


def nearest(volume: Volume, points) -> np.ndarray:
    """Nearest-neighbour reconstruction (cell-centred sample values, slide 18).

    GPU twin: ``glsl/reconstruct_nearest.glsl`` (the ``reconstruct`` slot; ``snap_nearest.glsl`` re-derives boundary cases in double precision).

    The value at a point is the sample of the closest grid node, so each node
    owns the box ``node +- spacing / 2``, clipped to the volume bounds. A point
    exactly halfway between two nodes takes the upper one.

    Examples
    --------
    >>> import numpy as np
    >>> from volkit import Volume
    >>> from volkit.reconstruct import nearest
    >>> v = Volume(np.arange(8.0).reshape(2, 2, 2))
    >>> float(nearest(v, [0.4, 0.0, 0.6]))
    1.0

    Parameters
    ----------
    volume : Volume
    points : (..., 3) world coordinates

    Returns
    -------
    (...) array, or (..., C) for a volume with C channels
        The reconstructed values; 0 outside the volume.
    """
    points = check_points(points)
    g, inside = _grid_coordinates(volume, points)
    table, sx, sy = _flat(volume)
    n = np.asarray(volume.shape) - 1
    i = np.minimum(np.floor(g + 0.5).astype(np.int64), n)
    return _finish(volume, _gather(table, i[..., 0] * sx + i[..., 1] * sy + i[..., 2]), inside)


def trilinear(volume: Volume, points) -> np.ndarray:
    """Trilinear interpolation of node-centred samples (slides 19-20).

    GPU twin: ``glsl/reconstruct_trilinear.glsl`` (manual, exact; ``reconstruct_hardware.glsl`` with ``hardware_filter=True``).

    With ``(x0, y0, z0)`` the lower corner of the cell containing the point
    and ``w = (p - p0) / spacing`` the fractional position in it, the value is
    computed as successive linear interpolations::

        c00 = lerp(c000, c100, wx)    c01 = lerp(c001, c101, wx)
        c10 = lerp(c010, c110, wx)    c11 = lerp(c011, c111, wx)
        c0  = lerp(c00, c10, wy)      c1  = lerp(c01, c11, wy)
        c   = lerp(c0, c1, wz)

    It reproduces any field linear in x, y and z exactly, and its eight
    weights are non-negative and sum to one.

    Examples
    --------
    >>> import numpy as np
    >>> from volkit import Volume
    >>> from volkit.reconstruct import trilinear
    >>> v = Volume(np.arange(8.0).reshape(2, 2, 2))
    >>> float(trilinear(v, [0.5, 0.5, 0.5]))
    3.5

    Parameters
    ----------
    volume : Volume
    points : (..., 3) world coordinates

    Returns
    -------
    (...) array, or (..., C) for a volume with C channels
        The reconstructed values; 0 outside the volume.
    """
    points = check_points(points)
    g, inside = _grid_coordinates(volume, points)
    table, sx, sy = _flat(volume)
    # Lower cell corner; the last node belongs to the last cell.
    i0 = np.minimum(np.floor(g).astype(np.int64), np.asarray(volume.shape) - 2)
    f = g - i0  # fractional position in the cell, in [0, 1]
    wx, wy, wz = (_channels(volume, f[..., a]) for a in range(3))
    base = i0[..., 0] * sx + i0[..., 1] * sy + i0[..., 2]

    def c(dx, dy, dz):  # the sample at corner (x0 + dx, y0 + dy, z0 + dz)
        return _gather(table, base + (dx * sx + dy * sy + dz))

    c00 = lerp(c(0, 0, 0), c(1, 0, 0), wx)  # along x
    c01 = lerp(c(0, 0, 1), c(1, 0, 1), wx)
    c10 = lerp(c(0, 1, 0), c(1, 1, 0), wx)
    c11 = lerp(c(0, 1, 1), c(1, 1, 1), wx)
    c0 = lerp(c00, c10, wy)  # along y
    c1 = lerp(c01, c11, wy)
    return _finish(volume, lerp(c0, c1, wz), inside)  # along z


def catmull_rom_weights(t):
    """The four Catmull-Rom weights for taps at -1, 0, 1, 2 and fraction ``t``.

    They sum to one and reproduce polynomials up to degree two.
    Reference: E. Catmull, R. Rom, "A class of local interpolating splines", 1974.

    Parameters
    ----------
    t : array of fractions in [0, 1)

    Returns
    -------
    (..., 4) array
    """
    t2, t3 = t * t, t * t * t
    return (
        0.5 * (-t3 + 2 * t2 - t),
        0.5 * (3 * t3 - 5 * t2 + 2),
        0.5 * (-3 * t3 + 4 * t2 + t),
        0.5 * (t3 - t2),
    )


def catmull_rom(volume: Volume, points) -> np.ndarray:
    """Tricubic Catmull-Rom interpolation (4 x 4 x 4 samples per point).

    GPU twin: ``glsl/reconstruct_catmull_rom.glsl`` (64 fetches, clamp-to-edge).

    Higher order than trilinear: the reconstruction error on a smooth field
    falls like ``h**3`` instead of ``h**2``. At the border, samples beyond the
    grid are replaced by the nearest edge sample (clamp-to-edge), which
    lowers the order in the outermost cell. Unlike trilinear, the result can
    overshoot the range of the samples (negative lobes).

    Parameters
    ----------
    volume : Volume
    points : (..., 3) world coordinates

    Returns
    -------
    (...) array, or (..., C) for a volume with C channels
        The reconstructed values; 0 outside the volume.
    """
    points = check_points(points)
    g, inside = _grid_coordinates(volume, points)
    table, sx, sy = _flat(volume)
    n = np.asarray(volume.shape)
    i0 = np.minimum(np.floor(g).astype(np.int64), n - 2)
    t = g - i0
    weights = [catmull_rom_weights(t[..., a]) for a in range(3)]
    out = 0.0
    for a in range(4):
        ix = np.clip(i0[..., 0] + a - 1, 0, n[0] - 1)
        for b in range(4):
            iy = np.clip(i0[..., 1] + b - 1, 0, n[1] - 1)
            for c in range(4):
                iz = np.clip(i0[..., 2] + c - 1, 0, n[2] - 1)
                w = _channels(volume, weights[0][a] * weights[1][b] * weights[2][c])
                out = out + w * _gather(table, ix * sx + iy * sy + iz)
    return _finish(volume, out, inside)


_GRADIENT_CACHE: "weakref.WeakKeyDictionary[Volume, Volume]" = weakref.WeakKeyDictionary()


def gradient_volume(volume: Volume) -> Volume:
    """Central-difference gradient at every node, as a 3-channel volume.

    Interior nodes use ``(f[i+1] - f[i-1]) / (2 h)`` (second order); the
    boundary nodes use one-sided differences (first order). Cached per volume.

    Parameters
    ----------
    volume : Volume (scalar)

    Returns
    -------
    Volume (three channels, world axes)
    """
    if volume.data.ndim != 3:
        raise ValueError("gradient needs a scalar volume (no channel axis)")
    cached = _GRADIENT_CACHE.get(volume)
    if cached is None:
        grads = np.stack(np.gradient(volume.data, *volume.spacing, edge_order=1), axis=-1)
        if volume.oblique:  # derivatives along the array axes; the world gradient is direction @ them
            grads = grads @ volume.direction.T
        cached = volume.with_data(grads, name=f"grad({volume.name})")
        _GRADIENT_CACHE[volume] = cached
    return cached


def gradient(volume: Volume, points, reconstruct=trilinear) -> np.ndarray:
    """Gradient of the field at world points, shape ``(..., 3)``.

    Central differences on the grid (:func:`gradient_volume`), reconstructed
    at the points with ``reconstruct``. Exact for linear fields.

    Parameters
    ----------
    volume : Volume (scalar)
    points : (..., 3) world coordinates
    reconstruct : callable
        The filter applied to the gradient volume.

    Returns
    -------
    (..., 3) array
    """
    return reconstruct(gradient_volume(volume), points)


#: Name -> filter, derived from :mod:`volkit.registry` (kind ``reconstruct``).
FILTERS = registry.table("reconstruct")


def get_filter(name_or_func):
    """Look a reconstruction filter up by name, or pass a callable through.

    Parameters
    ----------
    name_or_func : str or callable
        A ``reconstruct`` name of :mod:`volkit.registry`, or a filter ``f(volume, points)``.

    Returns
    -------
    callable
    """
    return registry.get("reconstruct", name_or_func)
