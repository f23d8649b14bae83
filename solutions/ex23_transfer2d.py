"""Exercise 23: the lookup of a 2D transfer function (value x gradient magnitude)

A 2D transfer function (lesson 04, Kniss, Kindlmann and Hansen 2001) classifies a sample by its data value
*and* its gradient magnitude, so a material (small gradient) and a boundary passing through the same value
(large gradient) can get different colours. volkit stores one as a table of nodes on a regular grid over
``domain x gradient_range`` and reads it bilinearly. Write that read, with the signature of
:func:`volkit._transfer2d.lookup`; it drops into the renderer through a
:class:`volkit.TransferFunction2D` built around it::

    tf = volkit.TransferFunction2D(lambda v, g: lookup(table, domain, gradient_range, v, g), domain, gradient_range)
    image = volkit.render(volkit.Scene(volume, tf, camera), 32, 32, classify="post2d")
"""

import numpy as np

LESSON = "lessons/04_classification.py"


def lookup(table, domain, gradient_range, value, gradient):
    """Bilinear lookup of a 2D transfer-function table at ``(value, gradient)``, clamped to its edges.

    Parameters
    ----------
    table : (n, m, 4) array
        ``(sigma_t, r, g, b)`` per node, ``n, m >= 2``. Node ``(i, j)`` sits at the value
        ``lo + i (hi - lo) / (n - 1)`` and the gradient magnitude ``glo + j (ghi - glo) / (m - 1)``.
    domain : (lo, hi)
        The value range of the first axis.
    gradient_range : (glo, ghi)
        The gradient-magnitude range of the second axis.
    value, gradient : arrays of the same shape
        The data value and the gradient magnitude at the points.

    Returns
    -------
    sigma_t : array of that shape
    emission : array of that shape + (3,)

    Notes
    -----
    1. The continuous node coordinates ``fv = (value - lo) (n - 1) / (hi - lo)`` and
       ``fg = (gradient - glo) (m - 1) / (ghi - glo)``, clipped to ``[0, n - 1]`` and ``[0, m - 1]``:
       outside the ranges the edge nodes hold (the function clamps).
    2. The cell: ``i = floor(fv)``, but at most ``n - 2`` (the last node belongs to the last cell), the
       same for ``j``; the weights ``wv = fv - i``, ``wg = fg - j``.
    3. Interpolate linearly along the value axis at the gradient nodes ``j`` and ``j + 1``, then along the
       gradient axis between the two: ``(1 - wg) ((1 - wv) t[i, j] + wv t[i+1, j]) +
       wg ((1 - wv) t[i, j+1] + wv t[i+1, j+1])``. Channel 0 is ``sigma_t``, channels 1-3 the emission.
    """
    table = np.asarray(table, dtype=np.float64)
    value, gradient = np.asarray(value, dtype=np.float64), np.asarray(gradient, dtype=np.float64)
    # BEGIN SOLUTION
    n, m = table.shape[0], table.shape[1]
    lo, hi = domain
    glo, ghi = gradient_range
    fv = np.clip((value - lo) * (n - 1) / (hi - lo), 0.0, n - 1)
    fg = np.clip((gradient - glo) * (m - 1) / (ghi - glo), 0.0, m - 1)
    i = np.minimum(np.floor(fv).astype(int), n - 2)
    j = np.minimum(np.floor(fg).astype(int), m - 2)
    wv = (fv - i)[..., None]
    wg = (fg - j)[..., None]
    below = (1.0 - wv) * table[i, j] + wv * table[i + 1, j]
    above = (1.0 - wv) * table[i, j + 1] + wv * table[i + 1, j + 1]
    out = (1.0 - wg) * below + wg * above
    return out[..., 0], out[..., 1:4]
    # END SOLUTION
