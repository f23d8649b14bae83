"""Given code the exercises share: turning a one-ray loop into a marcher of :mod:`volkit.march`.

The ray-marching exercises have the student write the loop of slide 36 for
*one* ray; :func:`march_rays` runs it for every ray and returns the
:class:`volkit.march.MarchResult` the renderer expects, so the student's
loop drops into :func:`volkit.render` and :func:`volkit.trace`.
"""

from __future__ import annotations

import numpy as np

from ..march import MarchResult

__all__ = ["march_rays", "samples_to_record"]


def march_rays(march_ray, field, origins, directions, t_enter, t_exit, step, background, *, threshold=None,
               jitter=None, record=False) -> MarchResult:
    """Run ``march_ray`` for each of ``N`` rays.

    ``march_ray(field, origin, direction, t_enter, t_exit, step, background, samples)``
    returns ``(L, T)``; with a ``threshold`` (not None) it is called as
    ``march_ray(..., background, threshold, samples)`` and returns
    ``(L, T, terminated, depth)``. ``samples`` is a list the loop fills with
    ``(t, dt, T, contribution)`` per sample; with ``record=True`` (one ray)
    it becomes the per-sample record of :func:`volkit.trace`.

    Parameters
    ----------
    march_ray : callable
        The student's one-ray loop (signature above).
    field : callable
        ``field(points (M, 3)) -> (value, sigma_t, emission)``, the reconstructed and classified scene.
    origins, directions : array_like, shape (N, 3)
        The rays.
    t_enter, t_exit : array_like, shape (N,)
        Where each ray enters and leaves the volume.
    step : float
        Distance between samples in world units.
    background : array_like, shape (3,)
        Radiance behind the volume.
    threshold : float, optional
        Early-termination threshold on T, passed to ``march_ray`` (None: the loop without termination).
    jitter : array_like, optional
        Must be None or zero: the exercise loops sample the fixed grid of slide 36.
    record : bool
        Also record the first ray's samples (``result.record``).

    Returns
    -------
    volkit.march.MarchResult
        Radiance (N, 3), transmittance (N,), samples per ray, termination flags and depth (``t_exit``, or the
        loop's depth with a threshold).
    """
    origins = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    t_enter = np.asarray(t_enter, dtype=np.float64).reshape(-1)
    t_exit = np.asarray(t_exit, dtype=np.float64).reshape(-1)
    background = np.asarray(background, dtype=np.float64)
    if jitter is not None and np.any(np.asarray(jitter) != 0):
        raise ValueError("the exercise marchers sample the slide-36 grid only; render without seed= (jitter)")
    n = len(origins)
    L, T = np.zeros((n, 3)), np.ones(n)
    count = np.zeros(n, dtype=np.int64)
    terminated = np.zeros(n, dtype=bool)
    depth = np.where(t_exit > t_enter, t_exit, t_enter)
    first = []
    for i in range(n):
        samples = []
        args = (field, origins[i], directions[i], float(t_enter[i]), float(t_exit[i]), float(step), background)
        if threshold is None:
            L[i], T[i] = march_ray(*args, samples)
        else:
            L[i], T[i], terminated[i], depth[i] = march_ray(*args, float(threshold), samples)
        count[i] = len(samples)
        if i == 0:
            first = samples
    result = MarchResult(L, T, count, terminated, depth)
    if record:
        result.record = samples_to_record(field, origins[0], directions[0], first)
    return result


def samples_to_record(field, origin, direction, samples) -> dict:
    """The per-sample arrays of :class:`volkit.RayRecord` from ``(t, dt, T, contribution)`` tuples.

    Positions are ``origin + t * direction``; value, sigma_t and emission are
    the field evaluated there (one vectorized call).

    Parameters
    ----------
    field : callable
        ``field(points (M, 3)) -> (value, sigma_t, emission)``.
    origin, direction : ndarray, shape (3,)
        The ray.
    samples : list of tuple
        ``(t, dt, T, contribution)`` per sample, in marching order (contribution an RGB triple).

    Returns
    -------
    dict
        Arrays ``t``, ``dt``, ``position`` (M, 3), ``value``, ``sigma_t``, ``emission`` (M, 3), ``transmittance``,
        ``contribution`` (M, 3) and ``radiance`` (M, 3), the running sum of the contributions.
    """
    m = len(samples)
    col = lambda k, width=None: np.array([s[k] for s in samples], dtype=np.float64).reshape((m, width) if width else (m,))
    t = col(0)
    position = origin + t[:, None] * direction
    value, sigma_t, emission = field(position) if m else (np.zeros(0), np.zeros(0), np.zeros((0, 3)))
    contribution = col(3, 3)
    return dict(t=t, dt=col(1), position=position, value=np.asarray(value, dtype=np.float64).reshape(m),
                sigma_t=np.asarray(sigma_t, dtype=np.float64).reshape(m),
                emission=np.asarray(emission, dtype=np.float64).reshape(m, 3), transmittance=col(2),
                contribution=contribution, radiance=np.cumsum(contribution, axis=0))
