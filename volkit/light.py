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
* ``E_light(x)`` is the irradiance arriving from a light without the medium
  (on a surface facing it): ``I(omega) / |x - y|^2`` for a point light of
  radiant intensity ``I`` in the direction ``omega`` (inverse square law,
  slides 38-39; constant for :class:`PointLight`, a smooth cone for
  :class:`SpotLight`, a projected texture for :class:`ProjectiveLight`),
  ``E`` for a directional light;
* ``T(x, light)`` is the transmittance of the shadow ray from ``x`` to the
  light, ray-marched through the volume at every sample (slide 40), or in
  closed form when the medium is homogeneous (slide 37), times the
  visibility ``V`` of slide 38 when the scene has opaque surfaces
  (:mod:`volkit.surface`: 0 behind one);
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

A coloured medium (one extinction per RGB channel, ``sigma_t`` of shape
``(M, 3)``, :attr:`volkit.TransferFunction.rgb_extinction`) is lit per
channel: each shadow ray has three transmittances ``T_c = exp(-int sigma_c)``
(``T`` of shape ``(M, 3)``, early termination once every channel is below the
threshold), and ``Lv_c = Le_c + albedo_c (L_ambient,c + sum phase E_c T_c)``,
composited with the camera ray's ``T_c`` (:mod:`volkit.march`).
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import volkit.clip as _clip
import volkit.march as _march
import volkit.registry as registry
from ._errors import VolkitError
from ._lights import AmbientLight, DirectionalLight, PointLight, ProjectiveLight, SpotLight
from ._surfaces import visibility as _visibility

__all__ = [
    "PointLight",
    "DirectionalLight",
    "AmbientLight",
    "SpotLight",
    "ProjectiveLight",
    "isotropic",
    "henyey_greenstein",
    "HenyeyGreenstein",
    "shadow_transmittance",
    "lit_field",
    "checked_shadow",
    "LitField",
    "parse_light",
    "warn_thick_steps",
]


def isotropic(cos_theta):
    """The isotropic phase function ``1 / (4 pi)`` (slide 37).

    GPU twin: ``glsl/lights.glsl`` (``u_phase_g = 0``).

    Parameters
    ----------
    cos_theta : array

    Returns
    -------
    array of the same shape, ``1 / (4 pi)``
    """
    return np.full(np.shape(cos_theta), 1.0 / (4.0 * np.pi))


@dataclass(frozen=True)
class HenyeyGreenstein:
    """The Henyey-Greenstein phase function with mean cosine ``g`` in (-1, 1), a callable value.

    ``p(cos) = (1 - g^2) / (4 pi (1 + g^2 - 2 g cos)^(3/2))``; ``g > 0`` scatters
    forward, ``g < 0`` backward, ``g = 0`` is isotropic. It integrates to one
    over the sphere. Reference: L. G. Henyey, J. L. Greenstein, "Diffuse
    radiation in the Galaxy", Astrophysical Journal 93, 1941.

    GPU twin: ``phase_hg`` in ``glsl/lights.glsl`` (uniform ``u_phase_g``).

    Parameters
    ----------
    g : float
        Mean cosine of the scattering angle, in (-1, 1).
    """

    g: float
    kind: ClassVar[str] = "henyey_greenstein"

    def __post_init__(self):
        g = float(self.g)
        if not -1.0 < g < 1.0:
            raise VolkitError(f"Henyey-Greenstein g must lie in (-1, 1), got {g!r}")
        object.__setattr__(self, "g", g)

    @property
    def __name__(self) -> str:
        return f"henyey_greenstein({self.g:g})"

    def __call__(self, cos_theta):
        """The density per steradian at ``cos_theta`` (array)."""
        g = self.g
        c = np.asarray(cos_theta, dtype=np.float64)
        return (1.0 - g * g) / (4.0 * np.pi * (1.0 + g * g - 2.0 * g * c) ** 1.5)


def henyey_greenstein(g: float) -> HenyeyGreenstein:
    """The Henyey-Greenstein phase function with mean cosine ``g`` (:class:`HenyeyGreenstein`).

    Parameters
    ----------
    g : float
        Mean cosine in (-1, 1).

    Returns
    -------
    HenyeyGreenstein
        ``phase(cos_theta) -> density``; ``phase.g`` is ``g``.
    """
    return HenyeyGreenstein(g)


def shadow_transmittance(field, points, to_light, distance, lower, upper, step, threshold=0.0):
    """Transmittance from each point towards its light through the volume (slide 40).

    GPU twin: ``glsl/lights.glsl`` (the shadow loop, unrolled four times).

    The shadow ray runs from the point to where it leaves the volume's box,
    or to the light if that is nearer, and is marched with the same midpoint
    scheme as the camera rays: ``T = prod_j exp(-sigma_t(x_j) dt_j)``. With a
    ``threshold`` > 0 a shadow ray stops once ``T < threshold`` (reported T
    is then below the threshold, an error of at most ``threshold``).

    Parameters
    ----------
    field : callable ``field(points) -> (value, sigma_t, emission)``
    points, to_light : (M, 3)
    distance : (M,) to the light (``inf`` for a directional light)
    lower, upper : (3,) the volume's box
    step : float
    threshold : float

    Returns
    -------
    (M,) transmittance towards each light, or (M, 3) per channel for a field with an RGB extinction
    """
    points = np.asarray(points, dtype=np.float64)
    te, tx = _march.intersect_box(points, to_light, lower, upper)
    tx = np.minimum(tx, distance)
    res = _march.front_to_back(field, points, to_light, te, tx, step, np.zeros(3), threshold=threshold)
    return res.transmittance


def _closed_form_shadow(f, p, w, d, lo, hi, step, thr):
    """Beer's law along the shadow chord: the shadow ray of a homogeneous medium."""
    te, tx = _march.intersect_box(p, w, lo, hi)
    return _march.closed_form(f, p, w, te, np.minimum(tx, d), step, np.zeros(3)).transmittance


def checked_shadow(shadow, T, m, rgb):
    """A shadow stage's result checked against its contract: ``(M,)``, or ``(M, 3)`` for an RGB extinction.

    The lit medium (:class:`LitField`) and the surfaces (:class:`volkit.surface.SurfaceShader`) call it on what
    their ``shadow=`` stage returned.

    Parameters
    ----------
    shadow : callable
        The shadow stage (named in the error).
    T : array_like
        What it returned for ``m`` shadow rays.
    m : int
        The number of shadow rays.
    rgb : bool
        Whether the medium has one extinction per RGB channel.

    Returns
    -------
    ndarray, shape (m,) or (m, 3)
        ``T`` as an array (``(m, 3)`` is accepted for a scalar medium too: a field with an RGB extinction that did
        not say so).

    Raises
    ------
    VolkitError
        Naming the stage, the shape it returned and the shape it must return.
    """
    T = np.asarray(T)
    if T.shape == (m, 3) or (T.shape == (m,) and not rgb):
        return T
    name = getattr(shadow, "__name__", type(shadow).__name__)
    want = f"({m}, 3), one per RGB channel of its extinction" if rgb else f"({m},)"
    raise VolkitError(f"shadow={name!r} returned transmittances of shape {T.shape}; the shadow stage must return "
                      f"shape {want} (volkit.light.shadow_transmittance marches the field per channel)")


@dataclass(frozen=True, eq=False)
class LitField:
    """A classified field whose emission is the lit volume radiance (module notes): a callable value.

    ``lit(points, directions) -> (value, sigma_t, Lv)``. ``needs_direction`` is
    True, so the reference marchers pass each sample's ray direction (the phase
    function depends on it); ``base`` is the unlit field (for stages that need
    only values, e.g. isosurfaces). Only samples with a non-zero albedo and
    extinction (in any channel) get shadow rays; over a base with an RGB
    extinction (``base.rgb_extinction``) the shadow rays have one
    transmittance per channel (module notes).

    GPU twin: ``glsl/lights.glsl`` (``VOLKIT_LIGHTS``).

    Parameters
    ----------
    base : callable
        The unlit classified field ``field(points) -> (value, sigma_t, emission)``.
    transfer : TransferFunction
        Supplies the albedo.
    lights : tuple
        :mod:`volkit._lights` sources.
    lower, upper : (3,) arrays
        The volume's box (shadow rays end where they leave it).
    phase, shadow, shadow_step, threshold, clip
        As for :func:`lit_field`.
    occluders : tuple
        Opaque surfaces (:mod:`volkit.surface`) that block the shadow rays (slide 38's ``V``).
    """

    base: object
    transfer: object
    lights: tuple
    lower: object
    upper: object
    phase: object = isotropic
    shadow: object = shadow_transmittance
    shadow_step: float = 0.01
    threshold: float = 0.0
    occluders: tuple = ()
    clip: tuple = ()
    needs_direction: ClassVar[bool] = True

    def __call__(self, points, directions):
        """Lit ``(value, sigma_t, Lv)`` at ``points`` seen along ``directions`` (both ``(M, 3)``)."""
        value, sigma_t, emission = self.base(points)
        albedo = self.transfer.albedo(value)
        extinct = sigma_t.max(axis=-1) if np.ndim(sigma_t) == 2 else sigma_t  # RGB: any channel scatters
        scatters = (albedo.max(axis=-1) > 0) & (extinct > 0)
        radiance = emission.copy()
        if not scatters.any():
            return value, sigma_t, radiance
        idx = np.flatnonzero(scatters)
        radiance[idx] += albedo[idx] * self.inscattered(points[idx], directions[idx])
        return value, sigma_t, radiance

    def inscattered(self, points, directions):
        """The light scattered towards the viewer per unit albedo: ``L_ambient + sum phase(cos) E T`` (module notes).

        GPU twin: ``inscattered`` in ``glsl/lights.glsl``.

        Parameters
        ----------
        points, directions : (M, 3)
            Where, and the unit directions of the rays that see them.

        Returns
        -------
        (M, 3) radiance (``Lv = Le + albedo * inscattered``)
        """
        p, w_o = points, directions
        inscatter = np.broadcast_to(self.ambient, (len(p), 3)).copy()
        for light in self.lights:
            if isinstance(light, AmbientLight):
                continue
            to_light, dist, E = light.incident(p)
            if self.clip:  # the removed medium casts no shadow (volkit.clip)
                dist = np.minimum(dist, _clip.exit_distance(p, to_light, self.clip))
            T = self._shadow_t(p, to_light, dist)
            if self.occluders:
                T = T * _visibility(self.occluders, p, to_light, dist)[:, None]
            cos = np.sum(to_light * w_o, axis=-1)  # light travels along -to_light, reaches the eye along -w_o
            inscatter += (self.phase(cos)[:, None] * T) * E
        return inscatter

    def _shadow_t(self, p, to_light, dist):
        """The shadow rays' transmittance as ``(M, 1)``, or ``(M, 3)`` per channel for an RGB extinction."""
        T = checked_shadow(self.shadow, self.shadow(self.base, p, to_light, dist, self.lower, self.upper,
                                                    self.shadow_step, self.threshold), len(p), self.rgb_extinction)
        return T[:, None] if T.ndim == 1 else T

    @property
    def rgb_extinction(self) -> bool:
        """Whether the medium has one extinction per RGB channel (then each light's shadow ray has three T)."""
        return bool(getattr(self.base, "rgb_extinction", False))

    @property
    def ambient(self) -> np.ndarray:
        """The summed radiance of the ambient lights (RGB)."""
        return sum((l.radiance for l in self.lights if isinstance(l, AmbientLight)), np.zeros(3))


def lit_field(field, transfer, lights, lower, upper, *, phase=isotropic, shadow=shadow_transmittance,
              shadow_step=0.01, threshold=0.0, homogeneous=False, occluders=(), clip=()) -> LitField:
    """Wrap a classified field so its emission becomes the lit volume radiance (module notes).

    Parameters
    ----------
    field : callable
        ``field(points) -> (value, sigma_t, emission)``, the unlit classified volume.
    transfer : TransferFunction
        Supplies the albedo.
    lights : sequence
        Light sources (:class:`PointLight`, :class:`DirectionalLight`, :class:`AmbientLight`, :class:`SpotLight`,
        :class:`ProjectiveLight`).
    lower, upper : (3,) arrays
        The volume's box.
    phase : callable
        Phase function of ``cos theta`` (default :func:`isotropic`).
    shadow : callable
        Shadow-ray stage (default :func:`shadow_transmittance`).
    shadow_step : float
        Sample distance of the shadow rays.
    threshold : float
        Early termination of shadow rays.
    homogeneous : bool
        The medium is constant: shadow rays use the closed form (with the default ``shadow``).
    occluders : sequence
        Opaque surfaces that block shadow rays (:mod:`volkit.surface`).
    clip : tuple of volkit.clip.ClipPlane
        The render's clipping planes: shadow rays end where they leave the kept region.

    Returns
    -------
    LitField
        ``lit(points, directions) -> (value, sigma_t, Lv)``; ``lit.needs_direction`` is True
        and ``lit.base`` is ``field``.
    """
    if homogeneous and shadow is shadow_transmittance:
        shadow = _closed_form_shadow
    return LitField(field, transfer, tuple(lights), lower, upper, phase, shadow, shadow_step, threshold, tuple(occluders),
                    tuple(clip))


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
    """Build a light from a scene-file table: ``type`` (a ``light`` name of :mod:`volkit.registry`) plus its fields.

    Parameters
    ----------
    table : dict
        ``{"type": "point", "position": [...], ...}``.
    where : str
        Where the table came from, for error messages.

    Returns
    -------
    PointLight, DirectionalLight or AmbientLight
    """
    kinds = registry.names("light")
    kind = table.get("type")
    if kind not in kinds:
        raise VolkitError(f"{where}: type must be one of {sorted(kinds)}, got {kind!r}")
    cls = registry.entry("light", kind).load()
    allowed = {f.name for f in dataclasses.fields(cls)}
    extra = set(table) - allowed - {"type"}
    if extra:
        raise VolkitError(f"{where}: unknown key(s) {sorted(extra)} for a {kind} light; allowed: {sorted(allowed)}")
    return cls(**{k: v for k, v in table.items() if k != "type"})
