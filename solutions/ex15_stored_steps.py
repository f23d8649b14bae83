"""Exercise 15: marching with stored maximum step sizes

Slide 42 (adaptive marching): "pre-compute and store maximum step size
separately". A :class:`volkit.accel.StepGrid` stores, per brick of voxels,
the largest step ``tau_max / sigma_max`` that keeps every interval's optical
depth below ``tau_max`` (``inf`` in empty bricks). Write the loop of one ray
that walks the bricks with those steps, the twin of
:func:`volkit.accel.stored_steps`.

``stored_steps`` below (given, not part of the exercise) builds the grid
and runs your ``march_ray`` for every ray, with the marcher signature of
:mod:`volkit.march`, so it drops into the renderer::

    march = functools.partial(stored_steps, scene=scene, tau_max=0.05)
    volkit.render(scene, 24, 24, march=march, threshold=0)

"""

import numpy as np

from volkit.accel import StepGrid
from volkit.course.stages import march_rays

LESSON = "lessons/10_acceleration.py"


def march_ray(grid, field, origin, direction, t_enter, t_exit, step, background, max_factor, samples):
    """March one ray front to back with the per-brick steps of ``grid`` (no early termination).

    Parameters
    ----------
    grid : volkit.accel.StepGrid
        ``grid.steps[i, j, k]``: the stored step of brick (i, j, k), ``inf`` if it is empty.
        Given helpers, for arrays of N points or rays (pass one as ``x[None]``, take ``[0]``):
        ``grid.macro.brick_index(points)`` -> (N, 3) brick indices, and
        ``grid.brick_exit(origins, directions, t, index)`` -> (N,) ray parameters where the
        rays leave those bricks.
    field : callable
        ``field(points) -> (value, sigma_t, emission)`` for points of shape (M, 3).
    origin, direction : (3,) the ray (unit direction)
    t_enter, t_exit : float, the chord inside the volume (a miss when ``t_exit <= t_enter``)
    step : float, the render's step; no interval is longer than ``max_factor * step``
    background : (3,) radiance behind the volume
    max_factor : float
    samples : list
        Append ``(t, dt, T, contribution)`` per sample (as in exercise 04).

    Returns
    -------
    L : (3,) radiance reaching the origin, background included
    T : float, transmittance along the chord

    Notes
    -----
    Start at ``t = t_enter``; while more than ``1e-9 * step`` of the chord is left:

    1. find the brick the ray is in, looking a hair ahead so that a point on a
       brick face belongs to the brick it enters: the brick of
       ``origin + (t + nudge) direction``, ``nudge = 1e-9 * grid.macro.spacing.min()``;
    2. its exit ``t_b`` (at least ``t + nudge``) and its stored step ``h``;
    3. an empty brick (``h == inf``) takes no sample: move on to ``min(t_b, t_exit)``;
    4. otherwise the interval ends at ``end = min(t + min(h, max_factor * step), t_b, t_exit)``:
       sample its midpoint and composite it like slide 36
       (``b = exp(-sigma_t dt)``, ``L += T (1 - b) Lv``, ``T *= b``), then ``t = end``.
    """
    # BEGIN SOLUTION
    L = np.zeros(3)
    T = 1.0
    t = float(t_enter)
    nudge = 1e-9 * float(grid.macro.spacing.min())
    cap = max_factor * step
    while t_exit - t > 1e-9 * step:
        b = grid.macro.brick_index((origin + (t + nudge) * direction)[None])
        t_b = max(float(grid.brick_exit(origin[None], direction[None], t, b)[0]), t + nudge)
        h = float(grid.steps[b[0, 0], b[0, 1], b[0, 2]])
        if np.isinf(h):  # empty brick: nothing to integrate, go to its exit
            t = min(t_b, t_exit)
            continue
        end = min(t + min(h, cap), t_b, t_exit)
        dt = end - t
        mid = t + 0.5 * dt
        _, sigma_t, Lv = field((origin + mid * direction)[None])
        b_ = np.exp(-sigma_t[0] * dt)
        contribution = T * (1.0 - b_) * Lv[0]
        L = L + contribution
        T = T * b_
        samples.append((mid, dt, T, contribution))
        t = end
    return L + T * np.asarray(background, dtype=np.float64), T
    # END SOLUTION


def stored_steps(field, origins, directions, t_enter, t_exit, step, background, *, scene, tau_max=0.1, brick=8,
                 max_factor=4.0, threshold=0.0, jitter=None, record=False):
    """The N-ray marcher built on :func:`march_ray` (given code, see :mod:`volkit.course.stages`).

    Builds ``StepGrid(scene, tau_max, brick)`` and marches every ray with it. In the renderer::

        volkit.render(scene, 24, 24, threshold=0, march=functools.partial(stored_steps, scene=scene, tau_max=0.05))
    """
    if threshold:
        raise ValueError("this exercise marches without early termination: render with threshold=0")
    grid = StepGrid(scene, tau_max=tau_max, brick=brick)

    def one(field, origin, direction, te, tx, step, background, samples):
        return march_ray(grid, field, origin, direction, te, tx, step, background, max_factor, samples)

    return march_rays(one, field, origins, directions, t_enter, t_exit, step, background, jitter=jitter, record=record)
