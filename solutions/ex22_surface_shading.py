"""Exercise 22: a surface behind fog

Write the radiance surface points send towards the eye, with the signature
of :func:`volkit.surface.shade`: slide 36's ``trace()`` behind the volume. For
each light (slides 38-40)::

    L += f(w_i, w_o) * E * cos(theta_i) * T * V

with ``f`` the surface's BRDF (``surfaces[i].material(normal, to_light, to_eye)``,
``albedo / pi`` for Lambert), ``E`` the light's irradiance and ``w_i`` the
direction towards it (``light.incident(points)``), ``theta_i`` the angle
between ``w_i`` and the normal turned towards the eye (a surface has two
sides), ``T`` the shadow ray's transmittance through the fog
(``transmittance(points, to_light, distance)``: one number per point, or
one per RGB channel, shape ``(M, 3)``, when the fog tints, its extinction
given per channel: multiply each channel by its own) and ``V`` the visibility
(:func:`visibility`, 0 when a surface lies between the point and the light;
start its ray ``SURFACE_EPS`` off the surface along the normal, or the
surface shadows itself). A light behind the surface adds nothing. Ambient
lights add ``albedo * L_ambient`` (no shadow ray). Render with yours:
``volkit.render(scene, w, h, surface_shade=shade)``.
"""

import numpy as np

from volkit.light import AmbientLight
from volkit._surfaces import SURFACE_EPS, visibility

LESSON = "lessons/13_surfaces_and_lights.py"


def shade(surfaces, index, points, normals, to_eye, lights, transmittance=None):
    """Radiance leaving surface points towards the eye.

    Parameters
    ----------
    surfaces : sequence of volkit.surface shapes; ``surfaces[i].material`` is the BRDF,
        callable as ``f(normals, to_light, to_eye) -> (M, 3)``, with an ``albedo`` (RGB)
    index : (M,) int, which surface each point lies on
    points : (M, 3) hit points
    normals : (M, 3) unit geometric normals (they may face away from the eye)
    to_eye : (M, 3) unit directions from the points towards the eye
    lights : sequence of lights; ``light.incident(points) -> (to_light, distance, E)``, except
        :class:`AmbientLight` (``light.radiance``, RGB)
    transmittance : callable ``transmittance(points, to_light, distance) -> (M,)`` through the
        medium, ``(M, 3)`` (one per RGB channel) through a coloured medium, or None (no medium: 1)

    Returns
    -------
    (M, 3) radiance
    """
    points = np.asarray(points, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    to_eye = np.asarray(to_eye, dtype=np.float64)
    index = np.asarray(index)
    # BEGIN SOLUTION
    facing = np.sum(normals * to_eye, axis=1) < 0
    n = np.where(facing[:, None], -normals, normals)
    L = np.zeros((len(points), 3))
    for light in lights:
        for i, surface in enumerate(surfaces):
            on = index == i
            if not on.any():
                continue
            if isinstance(light, AmbientLight):
                L[on] += np.asarray(surface.material.albedo) * light.radiance
                continue
            to_light, dist, E = light.incident(points[on])
            cos = np.maximum(np.sum(n[on] * to_light, axis=1), 0.0)
            T = np.ones(len(cos)) if transmittance is None else transmittance(points[on], to_light, dist)
            if T.ndim == 1:  # one per point: a column; a coloured medium gives one per channel, (M, 3)
                T = T[:, None]
            V = visibility(surfaces, points[on] + SURFACE_EPS * n[on], to_light, dist)
            f = surface.material(n[on], to_light, to_eye[on])
            L[on] += f * E * (cos[:, None] * T * V[:, None])
    return L
    # END SOLUTION
