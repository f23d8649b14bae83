"""Exercise 08: barycentric interpolation in tetrahedra

Write ``barycentric(vertices, points)``: the four barycentric coordinates of a
point in a tetrahedron, the weights with which a tetrahedral mesh is
interpolated linearly (slide 17, unstructured grids). It has exactly the
signature of :func:`volkit.grids.barycentric`, so it drops into the
resampling of a mesh to a Cartesian volume::

    volkit.grids.resample_tetrahedra(mesh, shape, barycentric=barycentric)
"""

import numpy as np

LESSON = "lessons/01_acquisition.py"


def barycentric(vertices, points):
    """Barycentric coordinates of ``points`` in tetrahedra.

    Parameters
    ----------
    vertices : array, shape (..., 4, 3)
        The corners ``v0, v1, v2, v3`` of each tetrahedron.
    points : array, shape (..., 3)
        One point per tetrahedron (the leading axes broadcast).

    Returns
    -------
    weights : array, shape (..., 4)
        ``l0, l1, l2, l3`` with ``l0 + l1 + l2 + l3 = 1`` and
        ``l0 v0 + l1 v1 + l2 v2 + l3 v3 = p``; all >= 0 exactly when the point
        is inside the tetrahedron (or on its boundary).

    Notes
    -----
    Write ``p - v0 = l1 (v1 - v0) + l2 (v2 - v0) + l3 (v3 - v0)``: a 3 x 3
    linear system. By Cramer's rule each ``l_i`` is a ratio of determinants,
    i.e. of signed tetrahedron volumes: the volume of the tetrahedron with
    ``v_i`` replaced by ``p``, over the volume of the whole one. The scalar
    triple product ``a . (b x c)`` is such a determinant (``np.cross``,
    ``np.einsum`` or ``np.sum(a * b, axis=-1)`` work on stacks of vectors).
    """
    v = np.asarray(vertices, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    # BEGIN SOLUTION
    def triple(a, b, c):
        return np.sum(a * np.cross(b, c), axis=-1)

    e1 = v[..., 1, :] - v[..., 0, :]
    e2 = v[..., 2, :] - v[..., 0, :]
    e3 = v[..., 3, :] - v[..., 0, :]
    d = p - v[..., 0, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        vol = triple(e1, e2, e3)
        l1 = triple(d, e2, e3) / vol
        l2 = triple(e1, d, e3) / vol
        l3 = triple(e1, e2, d) / vol
    return np.stack([1.0 - l1 - l2 - l3, l1, l2, l3], axis=-1)
    # END SOLUTION
