"""Exercise 10: the shadow ray

Write the transmittance from sample points towards a light through the
volume, with the signature of :func:`volkit.light.shadow_transmittance`.
The renderer calls it for every sample of a lit medium (slide 40: "ray-marched
shadow rays at each volume sample"); pass yours as
``volkit.render(scene, w, h, shadow=shadow_transmittance)``.
"""

import numpy as np

from volkit.march import intersect_box

LESSON = "lessons/07_lighting.py"


def shadow_transmittance(field, points, to_light, distance, lower, upper, step, threshold=0.0):
    """Transmittance from each point towards its light.

    Parameters
    ----------
    field : callable ``field(points (M, 3)) -> (value, sigma_t, emission)``
    points : (M, 3) world positions inside the volume
    to_light : (M, 3) unit directions from each point towards its light
    distance : (M,) distance to the light (``inf`` for a directional light)
    lower, upper : (3,) corners of the volume's box
    step : sample distance along the shadow ray
    threshold : you may stop a shadow ray once T < threshold (0: never)

    Returns
    -------
    T : (M,) ``prod_j exp(-sigma_t(x_j) dt_j)`` over the shadow ray from the
        point to where it leaves the box, or to the light if that is nearer,
        with midpoint samples ``x_j`` of intervals of length ``step`` (the last
        one shortened), exactly like the camera rays of slide 36.
    """
    points = np.asarray(points, dtype=np.float64)
    to_light = np.asarray(to_light, dtype=np.float64)
    t_enter, t_exit = intersect_box(points, to_light, lower, upper)
    t_exit = np.minimum(t_exit, distance)
    # BEGIN SOLUTION
    T = np.ones(len(points))
    t = t_enter.copy()
    active = t < t_exit
    while active.any():
        dt = np.where(active, np.minimum(step, t_exit - t), 0.0)
        midpoint = points + (t + 0.5 * dt)[:, None] * to_light
        _, sigma_t, _ = field(midpoint)
        T *= np.exp(-sigma_t * dt)
        t = t + step
        active = (t < t_exit) & (T >= threshold)
    return T
    # END SOLUTION
