"""Lighting stage: single scattering of light sources, with volumetric shadows (slides 32-41).

Without lights a volume only emits and absorbs. With lights, each sample
also scatters light towards the viewer, and its volume radiance becomes::

    Lv(x, w_o) = Le(x) + albedo(x) * ( L_ambient
                 + sum_lights  phase(cos theta) * E_light(x) * T(x, light) )

* ``Le`` is the transfer function's emission, ``albedo`` its single-scattering
  albedo (``TransferFunction(..., albedo=...)``); where the albedo is zero no
  lighting work is done;
* ``L_ambient`` is constant ambient light, everywhere and unshadowed (the
  "ambient homogeneous fog" of slide 32: ``Lv = L_a rho_v``);
* ``E_light(x)`` is the radiance arriving from a light without the medium:
  ``I / |x - y|^2`` for a point light of intensity ``I`` (inverse square law,
  slides 38-39), ``E`` for a directional light;
* ``T(x, light)`` is the transmittance of the shadow ray from ``x`` to the
  light, ray-marched through the volume at every sample (slide 40), or in
  closed form when the medium is homogeneous (slide 37);
* ``phase`` is the phase function, ``1 / (4 pi)`` for isotropic scattering
  (slide 37), or Henyey-Greenstein; ``cos theta`` is the cosine between the
  direction the light travels and the direction towards the viewer.

This is single scattering: light scattered more than once is ignored.

A shadow-ray function has the signature::

    shadow(field, points, to_light, distance, lower, upper, step, threshold) -> T

with ``field(points) -> (value, sigma_t, emission)`` the classified volume,
``points`` and unit ``to_light`` of shape ``(M, 3)``, ``distance`` ``(M,)``
to the light (``inf`` for a directional light) and ``T`` of shape ``(M,)``.
:func:`shadow_transmittance` is the reference; pass your own to
:func:`volkit.render` as ``shadow=...``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from . import march as _march
from ._errors import VolkitError

__all__ = [
    "PointLight",
    "DirectionalLight",
    "AmbientLight",
    "isotropic",
    "henyey_greenstein",
    "shadow_transmittance",
    "lit_field",
    "parse_light",
    "warn_thick_steps",
]


def _rgb(value, name):
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        a = np.full(3, float(a))
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise VolkitError(f"{name} must be a number or an RGB triple of finite values >= 0, got {value!r}")
    return a


def _vec(value, name):
    a = np.asarray(value, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise VolkitError(f"{name} must be 3 finite numbers, got {value!r}")
    return a


@dataclass
class PointLight:
    """An isotropic point light of radiant intensity ``intensity`` (RGB, per steradian) at ``position``."""

    position: tuple
    intensity: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        self.position = _vec(self.position, "PointLight position")
        self.intensity = _rgb(self.intensity, "PointLight intensity")

    def incident(self, points):
        """``(to_light, distance, E)``: unit directions towards the light, distances, unshadowed radiance ``I / d^2``."""
        v = self.position - points
        dist = np.linalg.norm(v, axis=-1)
        dist = np.maximum(dist, 1e-12)  # a sample exactly at the light: avoid 0/0
        return v / dist[:, None], dist, self.intensity / (dist * dist)[:, None]


@dataclass
class DirectionalLight:
    """A distant light: parallel rays travelling along ``direction``, radiance ``irradiance`` (RGB)."""

    direction: tuple = (0.0, 0.0, -1.0)
    irradiance: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        d = _vec(self.direction, "DirectionalLight direction")
        n = np.linalg.norm(d)
        if n == 0:
            raise VolkitError("DirectionalLight direction must be non-zero")
        self.direction = d / n
        self.irradiance = _rgb(self.irradiance, "DirectionalLight irradiance")

    def incident(self, points):
        m = len(points)
        return (np.broadcast_to(-self.direction, (m, 3)).copy(), np.full(m, np.inf),
                np.broadcast_to(self.irradiance, (m, 3)).copy())


@dataclass
class AmbientLight:
    """Constant light from every direction, everywhere, never shadowed (slide 32)."""

    radiance: tuple = (0.2, 0.2, 0.2)

    def __post_init__(self):
        self.radiance = _rgb(self.radiance, "AmbientLight radiance")


def isotropic(cos_theta):
    """The isotropic phase function ``1 / (4 pi)`` (slide 37)."""
    return np.full(np.shape(cos_theta), 1.0 / (4.0 * np.pi))


def henyey_greenstein(g: float):
    """The Henyey-Greenstein phase function with mean cosine ``g`` in (-1, 1).

    ``p(cos) = (1 - g^2) / (4 pi (1 + g^2 - 2 g cos)^(3/2))``; ``g > 0`` scatters
    forward, ``g < 0`` backward, ``g = 0`` is isotropic. It integrates to one
    over the sphere. Reference: L. G. Henyey, J. L. Greenstein, "Diffuse
    radiation in the Galaxy", Astrophysical Journal 93, 1941.
    """
    g = float(g)
    if not -1.0 < g < 1.0:
        raise VolkitError(f"Henyey-Greenstein g must lie in (-1, 1), got {g!r}")

    def phase(cos_theta):
        c = np.asarray(cos_theta, dtype=np.float64)
        return (1.0 - g * g) / (4.0 * np.pi * (1.0 + g * g - 2.0 * g * c) ** 1.5)

    phase.__name__ = f"henyey_greenstein({g:g})"
    phase.g = g
    return phase


def shadow_transmittance(field, points, to_light, distance, lower, upper, step, threshold=0.0):
    """Transmittance from each point towards its light through the volume (slide 40).

    The shadow ray runs from the point to where it leaves the volume's box,
    or to the light if that is nearer, and is marched with the same midpoint
    scheme as the camera rays: ``T = prod_j exp(-sigma_t(x_j) dt_j)``. With a
    ``threshold`` > 0 a shadow ray stops once ``T < threshold`` (reported T
    is then below the threshold, an error of at most ``threshold``).
    """
    points = np.asarray(points, dtype=np.float64)
    te, tx = _march.intersect_box(points, to_light, lower, upper)
    tx = np.minimum(tx, distance)
    res = _march.front_to_back(field, points, to_light, te, tx, step, np.zeros(3), threshold=threshold)
    return res.transmittance


def lit_field(field, transfer, lights, lower, upper, *, phase=isotropic, shadow=shadow_transmittance,
              shadow_step=0.01, threshold=0.0, homogeneous=False):
    """Wrap a classified field so its emission becomes the lit volume radiance (module notes).

    Returns ``lit(points, directions) -> (value, sigma_t, Lv)``, flagged with
    ``lit.needs_direction = True`` so the reference marchers pass each sample's
    ray direction (the phase function depends on it). Only samples with a
    non-zero albedo and extinction get shadow rays. For a homogeneous medium
    (``homogeneous=True``) the shadow rays use the closed form.
    """
    ambient = sum((l.radiance for l in lights if isinstance(l, AmbientLight)), np.zeros(3))
    sources = [l for l in lights if not isinstance(l, AmbientLight)]
    if homogeneous and shadow is shadow_transmittance:
        def shadow(f, p, w, d, lo, hi, step, thr):  # Beer's law along the shadow chord
            te, tx = _march.intersect_box(p, w, lo, hi)
            return _march.closed_form(f, p, w, te, np.minimum(tx, d), step, np.zeros(3)).transmittance

    def lit(points, directions):
        value, sigma_t, emission = field(points)
        albedo = transfer.albedo(value)
        scatters = (albedo.max(axis=-1) > 0) & (sigma_t > 0)
        radiance = emission.copy()
        if not scatters.any():
            return value, sigma_t, radiance
        idx = np.flatnonzero(scatters)
        p, w_o = points[idx], directions[idx]
        inscatter = np.broadcast_to(ambient, (len(idx), 3)).copy()
        for light in sources:
            to_light, dist, E = light.incident(p)
            T = shadow(field, p, to_light, dist, lower, upper, shadow_step, threshold)
            cos = np.sum(to_light * w_o, axis=-1)  # light travels along -to_light, reaches the eye along -w_o
            inscatter += (phase(cos) * T)[:, None] * E
        radiance[idx] += albedo[idx] * inscatter
        return value, sigma_t, radiance

    lit.needs_direction = True
    lit.base = field  # the unlit classified field (for stages that need only values, e.g. isosurfaces)
    return lit


def warn_thick_steps(sigma_max: float, step: float, shadow_step: float, stacklevel: int = 3) -> bool:
    """Warn when a lit march takes optically thick steps: ``sigma_max * step > 1``.

    The lit marcher holds the in-scattered light at its mid-interval value, and the
    shadow rays take midpoint samples; where one step crosses more than one mean free
    path the shadowing changes within it and a pixel can be off by tens of percent. In
    a box lit from the camera's side each interval of optical depth ``x`` gets
    ``1 / cosh(x / 2)`` of its share: 69 % off at ``x = 3.7``, 11 % at 1, 0.8 % at 1/4
    (``tests/test_thick_steps.py``). The fix is a step below ``1 / sigma_max``.

    Parameters
    ----------
    sigma_max : the largest extinction in the volume (:func:`volkit.montecarlo.majorant`)
    step, shadow_step : the camera and shadow-ray steps
    stacklevel : passed to :func:`warnings.warn`

    Returns
    -------
    bool
        True when it warned.
    """
    worst = max(step, shadow_step)
    if not sigma_max * worst > 1.0:
        return False
    which = "step" if step >= shadow_step else "shadow_step"
    warnings.warn(f"lit render: {which} = {worst:.3g} is optically thick where the medium is densest "
                  f"(sigma_max * {which} = {sigma_max * worst:.2g} > 1), so its light can be off by tens of percent; "
                  f"use step and shadow_step below 1 / sigma_max = {1.0 / sigma_max:.3g} (the error falls like "
                  "(sigma_max * step)^2 / 8), or the path tracer (volkit.montecarlo.path_trace)",
                  stacklevel=stacklevel)
    return True


def parse_light(table: dict, where: str = "light"):
    """Build a light from a scene-file table: ``type = "point" | "directional" | "ambient"`` plus its fields."""
    kinds = {"point": (PointLight, {"position", "intensity"}), "directional": (DirectionalLight, {"direction", "irradiance"}),
             "ambient": (AmbientLight, {"radiance"})}
    kind = table.get("type")
    if kind not in kinds:
        raise VolkitError(f"{where}: type must be one of {sorted(kinds)}, got {kind!r}")
    cls, allowed = kinds[kind]
    extra = set(table) - allowed - {"type"}
    if extra:
        raise VolkitError(f"{where}: unknown key(s) {sorted(extra)} for a {kind} light; allowed: {sorted(allowed)}")
    return cls(**{k: v for k, v in table.items() if k != "type"})
