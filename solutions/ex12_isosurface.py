"""Exercise 12: the ray-isosurface hit

Find where each ray first crosses an isovalue, with the signature of
:func:`volkit.iso.isosurface_hit`. The ray-cast isosurface renderer calls it
for every pixel: ``volkit.render(scene, w, h, march=volkit.iso.raycast_isosurface(level, hit=isosurface_hit))``.
"""

import numpy as np

from volkit.march import interval_count

LESSON = "lessons/09_isosurfaces.py"


def isosurface_hit(field, origins, directions, t_enter, t_exit, step, level, *, iterations=40):
    """First crossing of ``value = level`` along each ray, refined by bisection.

    Parameters
    ----------
    field : callable ``field(points (M, 3)) -> (value, sigma_t, emission)``; only ``value`` matters here
    origins, directions : (N, 3)
    t_enter, t_exit : (N,) the segment of each ray inside the volume
    step : distance between the samples that search for a sign change
    level : the isovalue
    iterations : bisection steps once a crossing is bracketed

    Returns
    -------
    hit : (N,) bool
    t : (N,) the crossing (``t_exit`` where the ray has none)

    Notes
    -----
    Sample ``g(t) = value(t) - level`` at ``t_enter, t_enter + step, ...`` (the
    last sample at ``t_exit``). The first pair of consecutive samples where the
    sign of g changes (or g is exactly 0) brackets the crossing; halve the
    bracket ``iterations`` times, keeping the half whose ends differ in sign,
    and return its midpoint.
    """
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    te = np.asarray(t_enter, dtype=np.float64).reshape(-1)
    tx = np.asarray(t_exit, dtype=np.float64).reshape(-1)
    n = interval_count(te, tx, step)

    def g(t, idx):
        return field(o[idx] + t[:, None] * d[idx])[0] - level

    hit = np.zeros(len(o), dtype=bool)
    t_hit = tx.copy()
    # BEGIN SOLUTION
    a_t = np.zeros(len(o))
    b_t = np.zeros(len(o))
    active = np.flatnonzero(n > 0)
    prev = g(te[active], active)
    k = 0
    while active.size:
        k += 1
        t = np.minimum(te[active] + k * step, tx[active])
        cur = g(t, active)
        crossed = (np.sign(cur) != np.sign(prev)) | (cur == 0)
        idx = active[crossed]
        hit[idx] = True
        a_t[idx] = np.minimum(te[idx] + (k - 1) * step, tx[idx])
        b_t[idx] = t[crossed]
        keep = ~crossed & (k < n[active])
        active, prev = active[keep], cur[keep]
    idx = np.flatnonzero(hit)
    if idx.size:
        a, b = a_t[idx], b_t[idx]
        ga = g(a, idx)
        for _ in range(iterations):
            m = 0.5 * (a + b)
            gm = g(m, idx)
            same = np.sign(gm) == np.sign(ga)
            a, ga, b = np.where(same, m, a), np.where(same, gm, ga), np.where(same, b, m)
        t_hit[idx] = 0.5 * (a + b)
    # END SOLUTION
    return hit, t_hit
