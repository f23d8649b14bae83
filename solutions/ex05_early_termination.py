"""Exercise 05: early ray termination

Extend the front-to-back loop of one ray (slide 36, exercise 04) with early
ray termination (slide 42): right after ``T *= b``, if ``T < threshold`` the
ray stops and returns ``L`` as it is, *without* the rest of the volume and
without the background (the dropped radiance is at most ``threshold`` times
the brightest radiance behind that point). ``threshold = 0`` disables it.

``front_to_back`` below (given, not part of the exercise) runs your
``march_ray`` for every ray, with the signature of
:func:`volkit.march.front_to_back`, so it drops into the renderer::

    volkit.render(scene, 24, 24, march=front_to_back, threshold=1e-3)

"""

import numpy as np

from volkit.course.stages import march_rays

LESSON = "lessons/05_ray_marching.py"


def march_ray(field, origin, direction, t_enter, t_exit, step, background, threshold, samples):
    """March one ray front to back with early termination.

    Parameters
    ----------
    field : callable
        ``field(points) -> (value, sigma_t, emission)`` for points of shape
        ``(M, 3)``: arrays of shape ``(M,)``, ``(M,)`` and ``(M, 3)``. Pass one
        point as ``field(P[None, :])`` and take element ``[0]`` of each result.
    origin, direction : (3,) the ray (unit direction)
    t_enter, t_exit : float
        Ray parameters of the entry and exit (the ray misses when ``t_exit <= t_enter``).
    step : float
        Interval length; the last interval ends at ``t_exit``. Stop when less than
        ``1e-9 * step`` of the chord is left (floating-point rounding of ``t += step``).
    background : (3,) radiance behind the volume.
    threshold : float
        Stop right after the sample whose ``T *= b`` made ``T < threshold`` (that
        sample's contribution counts); 0 disables termination.
    samples : list
        Append one tuple ``(t, dt, T, contribution)`` per sample: ``t`` the ray
        parameter of the sample point, ``dt`` the interval length, ``T`` the
        transmittance *after* the sample and ``contribution`` the RGB radiance
        ``T_before * (1 - b) * Lv`` it added. The grader uses it to show you the
        first sample where your march differs from the reference.

    Returns
    -------
    L : (3,) radiance reaching the origin; background included only if the ray was not terminated
    T : float, transmittance where marching stopped
    terminated : bool, True when early termination stopped the ray
    depth : float, the ray parameter where marching stopped: the end of the
        terminating interval, else ``t_exit`` (``t_enter`` for a miss)
    """
    # BEGIN SOLUTION
    L = np.zeros(3)
    T = 1.0
    t = t_enter
    while t_exit - t > 1e-9 * step:  # while (t < t_exit), ignoring rounding slivers
        dt = min(step, t_exit - t)
        P = origin + (t + 0.5 * dt) * direction
        _, sigma_t, Lv = field(P[None, :])
        b = np.exp(-sigma_t[0] * dt)
        contribution = T * (1.0 - b) * Lv[0]
        L = L + contribution
        T = T * b
        samples.append((t + 0.5 * dt, dt, T, contribution))
        if T < threshold:  # early ray termination (slide 42)
            return L, T, True, t + dt
        t += step
    L = L + T * np.asarray(background, dtype=np.float64)
    return L, T, False, (t_exit if t_exit > t_enter else t_enter)
    # END SOLUTION


def front_to_back(field, origins, directions, t_enter, t_exit, step, background, *, threshold=1e-3, jitter=None, record=False):
    """The N-ray marcher of :mod:`volkit.march` built on :func:`march_ray` (given code, see :mod:`volkit.course.stages`).

    ``jitter`` must be None or zero; ``record=True`` (one ray) returns the
    per-sample record that :func:`volkit.trace` shows.
    """
    return march_rays(march_ray, field, origins, directions, t_enter, t_exit, step, background, threshold=threshold,
                      jitter=jitter, record=record)
