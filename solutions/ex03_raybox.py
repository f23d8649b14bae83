"""Exercise 03: ray-box intersection

Write the slab-method intersection of rays with the volume's bounding box,
with the signature of :func:`volkit.march.intersect_box`. The renderer calls
it for every pixel to find where marching starts and stops.
"""

import numpy as np

LESSON = "lessons/05_ray_marching.py"


def intersect_box(origins, directions, lower, upper):
    """Where rays enter and leave the axis-aligned box ``[lower, upper]``.

    Parameters
    ----------
    origins, directions : (..., 3)
    lower, upper : (3,) the box corners

    Returns
    -------
    t_enter, t_exit : (...)
        ``t_enter`` clamped to 0 (a camera inside the box starts at the eye);
        a ray misses when ``t_exit <= t_enter``.

    Notes
    -----
    For each axis the ray crosses the two planes at ``(lower - o) / d`` and
    ``(upper - o) / d``; the ray is inside the box after the largest of the
    near crossings and before the smallest of the far ones. A direction
    component of exactly 0 must not produce NaN: that axis then constrains
    nothing when the origin lies between its two planes, and makes the ray
    miss otherwise.
    """
    o = np.asarray(origins, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    lower = np.asarray(lower, dtype=np.float64)
    upper = np.asarray(upper, dtype=np.float64)
    # BEGIN SOLUTION
    parallel = d == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        t_a = (lower - o) / d
        t_b = (upper - o) / d
    between = (o >= lower) & (o <= upper)
    near = np.where(parallel, np.where(between, -np.inf, np.inf), np.minimum(t_a, t_b))
    far = np.where(parallel, np.where(between, np.inf, -np.inf), np.maximum(t_a, t_b))
    t_enter = np.maximum(np.max(near, axis=-1), 0.0)
    t_exit = np.min(far, axis=-1)
    return t_enter, t_exit
    # END SOLUTION
