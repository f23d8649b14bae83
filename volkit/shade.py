"""Gradient shading of the volume (Blinn-Phong): the cheap alternative to shadow rays (render option ``shading=``).

``render(scene, shading="phong")`` (or a :class:`Phong` value with its own
coefficients) shades every sample's volume radiance as a surface whose normal
is the normalised gradient of the reconstructed field (Levoy 1988)::

    Lv' = Lv * (k_a + A + k_d sum_l E_l max(0, n . l)) + k_s sum_l E_l max(0, n . h_l)^p

* ``n = -grad f / |grad f|``, flipped to face the viewer (``n . v >= 0`` with
  ``v = -ray direction``): a volume's gradient has no inside, so both sides are
  lit alike (two-sided lighting);
* ``grad f`` is :func:`volkit.reconstruct.gradient`: central differences at the
  nodes (:func:`volkit.reconstruct.gradient_volume`), reconstructed at the
  sample with the render's filter;
* the lights are the scene's point, directional, spot and projective lights
  (on both engines), ``E_l`` the irradiance each brings (``I(omega) / d^2``,
  or ``E``; :mod:`volkit._lights`), ``l`` the unit vector towards
  it, ``h_l = normalize(l + v)`` the half vector (Blinn 1977); with no such
  light, a headlight ``l = v``, ``E = 1``; ``A`` is the ambient lights' sum;
* where ``|grad f|`` is at most ``floor`` (a flat region: no normal) the sample
  keeps its unshaded ``Lv``.

No shadow rays: a sample's light does not depend on the medium between it and
the light, so it costs one gradient per sample instead of a shadow march; the
albedo is not used (``Lv`` is the material colour). The shading replaces the
single scattering of :mod:`volkit.light` in a lit scene.

References
----------
M. Levoy, "Display of surfaces from volume data", IEEE CG&A 8(3), 1988.
J. F. Blinn, "Models of light reflection for computer synthesized pictures", SIGGRAPH 1977.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import volkit.reconstruct as _reconstruct
from ._errors import VolkitError
from ._lights import AmbientLight

__all__ = ["Phong", "PhongField", "blinn_phong", "phong", "shade"]


@dataclass(frozen=True)
class Phong:
    """Blinn-Phong gradient shading coefficients (module notes); ``shading="phong"`` is ``Phong()``.

    GPU twin: ``glsl/shade_phong.glsl``.

    Parameters
    ----------
    ambient, diffuse, specular : float
        ``k_a``, ``k_d``, ``k_s`` (>= 0).
    shininess : float
        The specular exponent ``p`` (>= 1).
    floor : float
        Gradient magnitudes at most ``floor * (value range / smallest spacing)`` count as vanishing.
    """

    ambient: float = 0.3
    diffuse: float = 0.7
    specular: float = 0.3
    shininess: float = 24.0
    floor: float = 1e-6
    kind: ClassVar[str] = "phong"

    def __post_init__(self):
        for name in ("ambient", "diffuse", "specular", "floor"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float, np.floating, np.integer)) and np.isfinite(v) and v >= 0):
                raise VolkitError(f"Phong: {name} must be a finite number >= 0, got {v!r}")
            object.__setattr__(self, name, float(v))
        if not (isinstance(self.shininess, (int, float, np.floating, np.integer)) and self.shininess >= 1):
            raise VolkitError(f"Phong: shininess must be a number >= 1, got {self.shininess!r}")
        object.__setattr__(self, "shininess", float(self.shininess))

    @property
    def __name__(self) -> str:
        return "phong"

    def __call__(self, field, scene, reconstruct):
        """The shaded field of ``field`` for ``scene`` (its volume's gradient, its lights): the shading stage.

        Parameters
        ----------
        field : callable
            The classified field ``field(points) -> (value, sigma_t, emission)``.
        scene : volkit.Scene
        reconstruct : callable
            The render's filter (reconstructs the gradient volume too).

        Returns
        -------
        PhongField
        """
        volume = scene.volume
        if volume.data.ndim != 3:
            raise VolkitError("gradient shading needs a scalar volume (its gradient gives the normals)")
        lo, hi = volume.range
        floor = self.floor * max(hi - lo, 1e-300) / float(volume.spacing.min())
        return PhongField(field, volume, reconstruct, tuple(scene.lights), self, floor)


@dataclass(frozen=True, eq=False)
class PhongField:
    """A classified field shaded by its gradient (module notes): ``shaded(points, directions) -> (value, sigma_t, Lv')``.

    GPU twin: ``glsl/shade_phong.glsl`` (``VOLKIT_PHONG``).

    Parameters
    ----------
    base : callable
        The unshaded classified field.
    volume : Volume
        Its scalar volume (the gradient's source).
    reconstruct : callable
        The filter for the gradient volume.
    lights : tuple
        The scene's lights (none: a headlight).
    phong : Phong
        The coefficients.
    floor : float
        The gradient magnitude at or below which a sample is left unshaded (world units).
    """

    base: object
    volume: object
    reconstruct: object
    lights: tuple
    phong: Phong
    floor: float
    needs_direction: ClassVar[bool] = True

    def normals(self, points, directions):
        """Unit normals facing the viewer, and where the gradient is large enough to define one.

        Parameters
        ----------
        points, directions : (M, 3)

        Returns
        -------
        n : (M, 3) unit normals (0 where undefined)
        defined : (M,) bool
        """
        g = _reconstruct.gradient(self.volume, points, self.reconstruct)
        length = np.linalg.norm(g, axis=-1)
        defined = length > self.floor
        n = -g / np.where(defined, length, 1.0)[:, None]
        n = np.where((np.sum(n * directions, axis=-1) > 0)[:, None], -n, n)  # face the viewer: n . v >= 0, v = -d
        return np.where(defined[:, None], n, 0.0), defined

    def shade_samples(self, Lv, normals, to_eye, points):
        """:func:`blinn_phong` with this field's lights and coefficients at samples with a defined normal: the hook a
        subclass replaces.

        Parameters
        ----------
        Lv, normals, to_eye, points : (M, 3) ndarray
            As for :func:`blinn_phong`.

        Returns
        -------
        (M, 3) ndarray
            The shaded radiance ``Lv'``.
        """
        k = self.phong
        return blinn_phong(Lv, normals, to_eye, points, self.lights, k.ambient, k.diffuse, k.specular, k.shininess)

    def __call__(self, points, directions):
        """Shaded ``(value, sigma_t, Lv')`` at ``points`` seen along unit ``directions`` (both ``(M, 3)``)."""
        value, sigma_t, Lv = self.base(points)
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        v = -np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        n, defined = self.normals(points, -v)
        return value, sigma_t, np.where(defined[:, None], self.shade_samples(Lv, n, v, points), Lv)


def blinn_phong(Lv, normals, to_eye, points, lights, ambient=0.3, diffuse=0.7, specular=0.3, shininess=24.0):
    """The Blinn-Phong formula of the module notes at samples with a defined normal.

    Parameters
    ----------
    Lv : (M, 3) ndarray
        The samples' unshaded volume radiance.
    normals : (M, 3) ndarray
        Unit normals facing the viewer (``n . v >= 0``).
    to_eye : (M, 3) ndarray
        Unit directions ``v`` towards the eye.
    points : (M, 3) ndarray
        The samples' positions (where the lights' ``incident`` is evaluated).
    lights : sequence
        The scene's lights: ambient ones add to ``k_a``; none but those gives a headlight.
    ambient, diffuse, specular, shininess : float
        ``k_a``, ``k_d``, ``k_s`` and ``p``.

    Returns
    -------
    (M, 3) ndarray
        The shaded radiance ``Lv'``.
    """
    n, v = normals, to_eye
    A = sum((l.radiance for l in lights if isinstance(l, AmbientLight)), np.zeros(3))
    diffuse_E = np.zeros((len(points), 3))
    specular_E = np.zeros((len(points), 3))
    sources = [l for l in lights if not isinstance(l, AmbientLight)]
    for l_dir, E in ([light.incident(points)[0::2] for light in sources] or [(v, np.ones((len(points), 3)))]):
        h = l_dir + v
        h = h / np.maximum(np.linalg.norm(h, axis=-1), 1e-300)[:, None]
        diffuse_E += np.maximum(np.sum(n * l_dir, axis=-1), 0.0)[:, None] * E
        specular_E += (np.maximum(np.sum(n * h, axis=-1), 0.0) ** shininess)[:, None] * E
    return Lv * (ambient + A + diffuse * diffuse_E) + specular * specular_E


def shade(shading, field, scene, reconstruct):
    """The render's field with its shading: ``field`` itself for None, else ``shading(field, scene, reconstruct)``.

    Parameters
    ----------
    shading : None, a ``shading`` name of :mod:`volkit.registry` or a shading value (:class:`Phong`)
    field : callable
    scene : volkit.Scene
    reconstruct : callable

    Returns
    -------
    callable
    """
    if shading is None:
        return field
    return shading(field, scene, reconstruct)


#: ``shading="phong"``: the default coefficients.
phong = Phong()
