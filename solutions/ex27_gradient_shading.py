"""Exercise 27: gradient Blinn-Phong shading of volume samples

Shadow rays cost a march per sample and light. The cheap alternative (slides
40-41; Levoy 1988) shades each sample like a surface whose normal is the
normalised gradient of the field, with the Blinn-Phong model (Blinn 1977)::

    Lv' = Lv * (k_a + A + k_d sum_l E_l max(0, n . l)) + k_s sum_l E_l max(0, n . h_l)^p

``Lv`` is the sample's volume radiance (its material colour), ``n`` the unit
normal (turned towards the viewer), ``v`` the unit direction towards the eye,
and for each light ``l`` the unit direction towards it, ``E_l`` the irradiance
it brings (``to_light, distance, E = light.incident(points)``) and
``h_l = (l + v) / |l + v|`` the half vector. ``A`` sums the ambient lights'
``radiance`` (they have no direction). A scene with no light but ambient ones
gets a *headlight*: one light at the eye, ``l = v`` and ``E = 1``.

Write :func:`blinn_phong`, with the signature of :func:`volkit.shade.blinn_phong`.
``YourPhong`` below (given) is a :class:`volkit.shade.Phong` whose samples are
shaded by yours (the normals from the gradient are the library's), so it drops
into the renderer::

    volkit.render(scene, 32, 32, shading=YourPhong(specular=0.5, shininess=16))
"""

import numpy as np

from volkit.light import AmbientLight
from volkit.shade import Phong, PhongField

LESSON = "lessons/12_projections_and_shading.py"


def blinn_phong(Lv, normals, to_eye, points, lights, ambient=0.3, diffuse=0.7, specular=0.3, shininess=24.0):
    """Blinn-Phong shading of volume samples (formula above).

    Parameters
    ----------
    Lv : (M, 3) array_like
        The samples' unshaded volume radiance.
    normals : (M, 3) array_like
        Unit normals, facing the viewer (``n . v >= 0``).
    to_eye : (M, 3) array_like
        Unit directions ``v`` from the samples towards the eye (not opposite to a light's ``l``).
    points : (M, 3) array_like
        The samples' positions (where the lights' ``incident`` is evaluated).
    lights : sequence of volkit.light lights
        :class:`AmbientLight` (``radiance``, RGB) or lights with ``incident(points) -> (to_light, distance, E)``.
    ambient, diffuse, specular : float
        ``k_a``, ``k_d``, ``k_s``.
    shininess : float
        The exponent ``p``.

    Returns
    -------
    (M, 3) ndarray
        The shaded radiance ``Lv'``.
    """
    Lv = np.asarray(Lv, dtype=np.float64).reshape(-1, 3)
    n = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    v = np.asarray(to_eye, dtype=np.float64).reshape(-1, 3)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    # BEGIN SOLUTION
    A = np.zeros(3)
    sources = []
    for light in lights:
        if isinstance(light, AmbientLight):
            A = A + light.radiance
        else:
            to_light, _, E = light.incident(points)
            sources.append((to_light, E))
    if not sources:  # the headlight
        sources = [(v, np.ones_like(Lv))]
    diff = np.zeros_like(Lv)
    spec = np.zeros_like(Lv)
    for l, E in sources:
        h = (l + v) / np.linalg.norm(l + v, axis=1)[:, None]
        diff += np.maximum(np.sum(n * l, axis=1), 0.0)[:, None] * E
        spec += (np.maximum(np.sum(n * h, axis=1), 0.0) ** shininess)[:, None] * E
    return Lv * (ambient + A + diffuse * diff) + specular * spec
    # END SOLUTION


class YourPhongField(PhongField):
    """The shaded field of :class:`YourPhong` (given code): the library's normals, your :func:`blinn_phong`.

    :class:`volkit.shade.PhongField` finds the normals and keeps ``Lv`` where there is none; it shades the
    other samples with its method ``shade_samples``, replaced here by yours.
    """

    def shade_samples(self, Lv, normals, to_eye, points):
        k = self.phong
        return blinn_phong(Lv, normals, to_eye, points, self.lights, k.ambient, k.diffuse, k.specular, k.shininess)


class YourPhong(Phong):
    """:class:`volkit.shade.Phong` shading with your :func:`blinn_phong` (given code): ``render(shading=YourPhong())``."""

    def __call__(self, field, scene, reconstruct):
        f = super().__call__(field, scene, reconstruct)
        return YourPhongField(f.base, f.volume, f.reconstruct, f.lights, f.phong, f.floor)
