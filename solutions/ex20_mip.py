"""Exercise 20: maximum intensity projection along a ray

Write the maximum intensity projection (MIP) of one ray: split the ray's chord
through the volume into intervals of length ``step`` exactly as in exercise 04
(the last one shorter), take the reconstructed *data value* at each interval's
midpoint, and return the largest. No compositing, no transfer function: the
value itself, the first picture of a CT angiogram.

``mip`` below (given, not part of the exercise) runs your ``mip_ray`` for
every ray, with the signature of :func:`volkit.project.mip`, so it drops into
the renderer and the projected values come back as ``Image.value``::

    image = volkit.render(scene, 24, 24, march=mip)
    image.value  # your maxima, one per pixel
"""

import numpy as np

from volkit.march import MarchResult

LESSON = "lessons/12_projections_and_shading.py"


def mip_ray(field, origin, direction, t_enter, t_exit, step):
    """The maximum of the reconstructed data value at the interval midpoints of one ray.

    Parameters
    ----------
    field : callable
        ``field(points) -> (value, sigma_t, emission)`` for points of shape
        ``(M, 3)``: arrays of shape ``(M,)``, ``(M,)`` and ``(M, 3)``. The data
        value is the first of the three (not ``sigma_t``).
    origin, direction : (3,) the ray (unit direction)
    t_enter, t_exit : float
        Ray parameters of the entry and exit (the ray misses when ``t_exit <= t_enter``).
    step : float
        Interval length; the last interval ends at ``t_exit``. Stop when less than
        ``1e-9 * step`` of the chord is left (floating-point rounding of ``t += step``).

    Returns
    -------
    value : float
        The largest value at the midpoints; 0.0 for a ray that takes no sample.
    samples : int
        The number of midpoints taken.
    """
    # BEGIN SOLUTION
    best = -np.inf
    samples = 0
    t = t_enter
    while t_exit - t > 1e-9 * step:  # while (t < t_exit), ignoring rounding slivers
        dt = min(step, t_exit - t)
        value, _, _ = field((origin + (t + 0.5 * dt) * direction)[None, :])
        best = max(best, float(value[0]))
        samples += 1
        t += step
    return (best if samples else 0.0), samples
    # END SOLUTION


def mip(field, origins, directions, t_enter, t_exit, step, background, *, threshold=0.0, jitter=None, record=False):
    """The N-ray marcher built on :func:`mip_ray` (given code): ``MarchResult.value`` holds the maxima.

    The colour is the value clipped to [0, 1] in grey (the background where a ray takes no
    sample); ``threshold`` is ignored (a projection does not terminate); ``jitter`` must be None
    or zero and ``record`` False.
    """
    origins = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    t_enter = np.asarray(t_enter, dtype=np.float64).reshape(-1)
    t_exit = np.asarray(t_exit, dtype=np.float64).reshape(-1)
    if (jitter is not None and np.any(np.asarray(jitter) != 0)) or record:
        raise ValueError("the exercise's MIP samples the slide-36 grid of whole rays only: render without seed= "
                         "(jitter) and use volkit.project.mip to trace one ray")
    n = len(origins)
    value, count = np.zeros(n), np.zeros(n, dtype=np.int64)
    for i in range(n):
        value[i], count[i] = mip_ray(field, origins[i], directions[i], float(t_enter[i]), float(t_exit[i]), float(step))
    hit = count > 0
    grey = np.clip(value, 0.0, 1.0)[:, None] * np.ones(3)
    radiance = np.where(hit[:, None], grey, np.asarray(background, dtype=np.float64)[None, :] * np.ones(3))
    return MarchResult(radiance, np.ones(n), count, np.zeros(n, dtype=bool), np.where(hit, t_exit, t_enter), value=value)
