"""Exercise 25: a spot light's cone and the inverse-square law

A spot light (slides 38-39) is a point light whose radiant intensity depends on
the direction ``omega`` from the light to the point: full intensity inside the
inner half-angle of its cone, none outside the outer one, and a smooth
(Hermite) edge between::

    I(omega) = I * smoothstep(cos(outer), cos(inner), cos(alpha))
    smoothstep(e0, e1, x) = 3 t^2 - 2 t^3,  t = clip((x - e0) / (e1 - e0), 0, 1)

with ``alpha`` the angle between ``omega`` and the cone's axis. Equal angles make
a hard edge (1 on and inside the cone, 0 outside). The irradiance at distance
``d`` keeps the inverse-square law of a point light, ``E = I(omega) / d^2``.

Write :func:`falloff` (the profile ``I(omega) / I``) and :func:`incident`, the
signature of :meth:`volkit.light.SpotLight.incident` with the light as first
argument. ``YourSpotLight`` below (given) is a ``SpotLight`` that uses yours,
so it lights any scene::

    lamp = YourSpotLight(position=(0, 0, 1.4), direction=(0, 0, -1), intensity=20.0,
                         inner_angle=12, outer_angle=22)
    volkit.render(volkit.Scene(volume, transfer, camera, lights=(lamp,), surfaces=...), 32, 32)
"""

import numpy as np

from volkit.light import SpotLight

LESSON = "lessons/13_surfaces_and_lights.py"


def falloff(light, cos_alpha):
    """The cone's profile ``I(omega) / intensity`` at the cosines ``cos_alpha`` of the angle from the axis.

    Parameters
    ----------
    light : volkit.light.SpotLight
        Its ``inner_angle`` and ``outer_angle`` are half-angles in *degrees*, ``inner <= outer``.
    cos_alpha : array_like
        Cosines of the angle between the cone's axis and the direction from the light to a point.

    Returns
    -------
    ndarray of float64
        ``smoothstep(cos(outer), cos(inner), cos_alpha)`` in [0, 1], the shape of ``cos_alpha``; for equal
        angles 1 where ``cos_alpha >= cos(outer)`` and 0 elsewhere.
    """
    cos_alpha = np.asarray(cos_alpha, dtype=np.float64)
    # BEGIN SOLUTION
    cos_outer = np.cos(np.radians(light.outer_angle))
    cos_inner = np.cos(np.radians(light.inner_angle))
    if cos_inner == cos_outer:  # a hard edge
        return (cos_alpha >= cos_outer).astype(np.float64)
    t = np.clip((cos_alpha - cos_outer) / (cos_inner - cos_outer), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)
    # END SOLUTION


def incident(light, points):
    """``(to_light, distance, E)``: where a spot light is seen from ``points`` and the irradiance it brings.

    Parameters
    ----------
    light : volkit.light.SpotLight
        ``position`` (3,), ``direction`` (3,) the cone's unit axis, ``intensity`` (3,) RGB on the axis (per
        steradian), and the cone's angles (:func:`falloff`).
    points : (M, 3) array_like
        Points away from the light's position.

    Returns
    -------
    to_light : (M, 3) unit directions from the points towards the light
    distance : (M,) distances to the light
    E : (M, 3) irradiance ``intensity * falloff(cos alpha) / distance**2`` (no medium, on a surface facing the
        light), ``cos alpha`` between the axis and the direction from the light to the point
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    # BEGIN SOLUTION
    v = light.position - points
    distance = np.linalg.norm(v, axis=1)
    to_light = v / distance[:, None]
    cos_alpha = -(to_light @ light.direction)
    E = light.intensity * (falloff(light, cos_alpha) / distance**2)[:, None]
    return to_light, distance, E
    # END SOLUTION


class YourSpotLight(SpotLight):
    """A :class:`volkit.light.SpotLight` whose irradiance is your :func:`incident` (given code)."""

    def falloff(self, cos_alpha):
        return falloff(self, cos_alpha)

    def incident(self, points):
        return incident(self, points)
