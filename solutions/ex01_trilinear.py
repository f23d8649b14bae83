"""Exercise 01: trilinear interpolation

Write the reconstruction stage ``trilinear(volume, points)``: the value of a
node-centred volume at arbitrary world points by successive linear
interpolations along x, y and z (lecture slides 19-20). It has exactly the
signature of :func:`volkit.reconstruct.trilinear`, so it drops into the
renderer::

    volkit.render(scene, 64, 64, reconstruct=trilinear)
"""

import numpy as np

LESSON = "lessons/03_reconstruction.py"


def trilinear(volume, points):
    """Trilinear interpolation of ``volume`` at world ``points``.

    Parameters
    ----------
    volume : volkit.Volume
        ``volume.data[i, j, k]`` (shape ``(nx, ny, nz)``, or ``(nx, ny, nz, C)``
        with channels) is the sample at ``volume.origin + (i, j, k) * volume.spacing``.
    points : array, shape (..., 3)
        World positions.

    Returns
    -------
    values : array, shape (...) for a scalar volume, (..., C) with channels
        Zero for points outside ``[origin, origin + (shape - 1) * spacing]``
        (allow a tolerance of 1e-9 voxel for points exactly on a face).

    Notes
    -----
    Convert to continuous grid coordinates ``g = (p - origin) / spacing``;
    the cell's lower corner is ``floor(g)`` (but the last node belongs to the
    last cell, so clamp it to ``shape - 2``) and ``w = g - floor(g)`` are the
    weights ``wx, wy, wz`` of slide 19.
    """
    points = np.asarray(points, dtype=np.float64)
    # BEGIN SOLUTION
    data = volume.data
    n = np.asarray(volume.shape)
    g = (points - volume.origin) / volume.spacing
    inside = np.all((g >= -1e-9) & (g <= n - 1 + 1e-9), axis=-1)
    g = np.clip(g, 0.0, n - 1)
    corner = np.minimum(np.floor(g).astype(np.int64), n - 2)
    w = g - corner
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    if data.ndim == 4:  # one weight per point, shared by all channels
        wx, wy, wz, inside = wx[..., None], wy[..., None], wz[..., None], inside[..., None]
    x0, y0, z0 = corner[..., 0], corner[..., 1], corner[..., 2]

    def c(dx, dy, dz):
        return data[x0 + dx, y0 + dy, z0 + dz]

    c00 = (1 - wx) * c(0, 0, 0) + wx * c(1, 0, 0)  # along x
    c01 = (1 - wx) * c(0, 0, 1) + wx * c(1, 0, 1)
    c10 = (1 - wx) * c(0, 1, 0) + wx * c(1, 1, 0)
    c11 = (1 - wx) * c(0, 1, 1) + wx * c(1, 1, 1)
    c0 = (1 - wy) * c00 + wy * c10  # along y
    c1 = (1 - wy) * c01 + wy * c11
    value = (1 - wz) * c0 + wz * c1  # along z
    return np.where(inside, value, 0.0)
    # END SOLUTION
