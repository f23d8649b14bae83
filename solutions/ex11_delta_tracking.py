"""Exercise 11: delta tracking

Sample where a ray first collides with the medium, by delta (Woodcock)
tracking, with the signature of :func:`volkit.montecarlo.free_flight`. This
is the heart of every unbiased Monte Carlo volume renderer: the path tracer of
lesson 8 calls it for every path segment.
"""

import numpy as np

LESSON = "lessons/08_monte_carlo.py"


def free_flight(field, origins, directions, t_enter, t_exit, sigma_max, rng):
    """First real collision of each ray in ``[t_enter, t_exit]``.

    Parameters
    ----------
    field : callable ``field(points (M, 3)) -> (value, sigma_t, emission)``
    origins, directions : (N, 3) rays (unit directions)
    t_enter, t_exit : (N,) the segment of each ray inside the volume
    sigma_max : float, a majorant: ``sigma_t(x) <= sigma_max`` everywhere
    rng : numpy.random.Generator -- use it for every random number

    Returns
    -------
    collided : (N,) bool, False where the ray leaves the segment first
    t : (N,) collision distance (``t_exit`` where it escaped)
    value, sigma_t : (N,) and emission (N, 3): the field at the collision (0 where escaped)

    Notes
    -----
    Repeat for every ray still flying: step ``t += -ln(1 - xi) / sigma_max``
    (an exponential with rate sigma_max; ``rng.exponential(1 / sigma_max)``);
    if ``t >= t_exit`` the ray escapes; otherwise the collision is *real* with
    probability ``sigma_t(x) / sigma_max`` and *null* (keep going) otherwise.
    """
    o = np.asarray(origins, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    t = np.asarray(t_enter, dtype=np.float64).copy()
    t_exit = np.asarray(t_exit, dtype=np.float64)
    n = len(o)
    collided = np.zeros(n, dtype=bool)
    value, sigma, emission = np.zeros(n), np.zeros(n), np.zeros((n, 3))
    # BEGIN SOLUTION
    flying = np.flatnonzero(t < t_exit)
    while flying.size:
        t[flying] += rng.exponential(1.0 / sigma_max, size=flying.size)
        flying = flying[t[flying] < t_exit[flying]]
        if not flying.size:
            break
        v, s, e = field(o[flying] + t[flying, None] * d[flying])
        real = rng.random(flying.size) < s / sigma_max
        hit = flying[real]
        collided[hit] = True
        value[hit], sigma[hit], emission[hit] = v[real], s[real], e[real]
        flying = flying[~real]
    t = np.where(collided, t, t_exit)
    # END SOLUTION
    return collided, t, value, sigma, emission
