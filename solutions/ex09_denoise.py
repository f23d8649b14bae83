"""Exercise 09: an edge-preserving denoising filter

Write the bilateral filter ``bilateral(volume, sigma_spatial, sigma_range)``
(Tomasi & Manduchi 1998): a weighted mean of the neighbours whose weights
fall off with distance *and* with the difference in value, so noise is
averaged away inside regions but edges are kept (slide 10, filtering). It has
exactly the signature of :func:`volkit.filters.bilateral`, so it drops into a
filtering pipeline in its place.
"""

import numpy as np

LESSON = "lessons/02_filtering.py"


def bilateral(volume, sigma_spatial=1.0, sigma_range=0.1):
    """Bilateral filter of a scalar ``volkit.Volume``.

    Parameters
    ----------
    volume : volkit.Volume
        ``volume.data`` (nx, ny, nz) with ``volume.spacing`` in world units.
    sigma_spatial : float
        Spatial standard deviation in world units; neighbours ``q`` with
        ``|p - q| <= 2 sigma_spatial`` take part.
    sigma_range : float
        Value standard deviation, in the units of the data.

    Returns
    -------
    volkit.Volume
        On the same grid (``volume.with_data(...)``), each sample replaced by

            sum_q w(p, q) f(q) / sum_q w(p, q),
            w(p, q) = exp(-|p - q|^2 / (2 sigma_spatial^2)) exp(-(f(p) - f(q))^2 / (2 sigma_range^2)),

        where samples beyond the border repeat the edge sample (``np.pad(..., mode="edge")``).

    Notes
    -----
    Loop over the neighbour *offsets* (a few dozen), not over the voxels: for
    each offset ``(dx, dy, dz)`` within the radius ``r = ceil(2 sigma_spatial /
    spacing)`` per axis, the shifted block of the padded array gives ``f(q)``
    for every ``p`` at once; accumulate the weighted sum and the weights.
    """
    f = volume.data
    h = volume.spacing
    # BEGIN SOLUTION
    ss, sr = float(sigma_spatial), float(sigma_range)
    r = np.ceil(2.0 * ss / h).astype(int)
    pad = np.pad(f, [(int(ri), int(ri)) for ri in r], mode="edge")
    num = np.zeros_like(f)
    den = np.zeros_like(f)
    nx, ny, nz = f.shape
    for dx in range(-r[0], r[0] + 1):
        for dy in range(-r[1], r[1] + 1):
            for dz in range(-r[2], r[2] + 1):
                d2 = (dx * h[0]) ** 2 + (dy * h[1]) ** 2 + (dz * h[2]) ** 2
                if d2 > (2.0 * ss) ** 2:
                    continue
                q = pad[r[0] + dx:r[0] + dx + nx, r[1] + dy:r[1] + dy + ny, r[2] + dz:r[2] + dz + nz]
                w = np.exp(-d2 / (2 * ss * ss) - (q - f) ** 2 / (2 * sr * sr))
                num += w * q
                den += w
    return volume.with_data(num / den, name=f"bilateral({volume.name})")
    # END SOLUTION
