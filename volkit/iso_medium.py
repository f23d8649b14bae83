"""An isosurface inside the medium: ray-cast, composited with the fog around it, lit by the scene's lights.

``march=isosurface_in_medium(level)`` renders the surface ``value = level`` as
an opaque surface *in* the medium the render classifies (slides 32, 36, 38, 40),
not alone in the dark with a headlight as :func:`volkit.iso.raycast_isosurface`
does::

    L = L_medium(t_enter, t_hit) + T(t_enter, t_hit) * L_surface(x_hit, w_o)     (composite_hit)

* ``t_hit`` is the first crossing of the level along the ray
  (:func:`volkit.iso.isosurface_hit`: samples at ``t_enter + k step``, the first
  sign change refined by 40 bisections), within the chord the engine hands the
  marcher (clipping planes and the scene's surfaces in front of it cut it);
* ``L_medium`` and ``T`` are the render's field marched front to back with the
  midpoint rule (:func:`volkit.march.front_to_back`) over ``[t_enter, t_hit]``:
  the lit medium of :mod:`volkit.light` when the scene is lit, the gradient-shaded
  one with ``shading="phong"``, else emission and absorption;
* ``L_surface`` is the surface shading of :func:`volkit.surface.shade` with the
  marcher's ``material`` (Lambert or Blinn-Phong) and the normal of the value's
  central-difference gradient, turned towards the eye::

      L_surface = albedo * L_ambient + sum_lights f(w_i, w_o) E_light cos theta_i T_shadow V

  with ``E_light`` each light's irradiance (:mod:`volkit._lights`), ``T_shadow``
  the transmittance of the shadow ray through the medium (the render's shadow
  stage, shadow step and threshold, Beer's law in closed form for a homogeneous
  volume, ending where a clipping plane cuts the medium away: the choices of the
  scene's surfaces, :func:`volkit._render.surface_stage`) and ``V`` 0 where one of
  the scene's surfaces or the isosurface itself lies between the point and the
  light (the level crossed along the shadow ray, sampled at the render's step
  from :data:`volkit._surfaces.SURFACE_EPS` off the surface);
* with no light sources (none, or ambient light only) a *headlight* shines
  instead: ``w_i = w_o``, ``E = pi``, unshadowed, so a Lambert surface facing
  the eye shows its albedo.

A pixel whose ray hits the surface is opaque: ``T = 0``, terminated,
``Image.depth`` the hit (or where early termination stopped the ray in front of
it); the other pixels are the front-to-back render with the background behind.

The isosurface shadows the lit medium and the scene's surfaces too: it is one
more occluder of the medium's shadow rays (:class:`volkit.light.LitField`
``occluders``) and of the surfaces' (:meth:`IsoInMedium.occluders`, which
:func:`volkit._render.surface_stage` reads), sampled at the render's step.

GPU twin: ``glsl/march_iso_medium.glsl``.
"""

from __future__ import annotations

from dataclasses import dataclass, field as dc_field, replace
from typing import ClassVar

import numpy as np

import volkit.clip as _clip
import volkit.iso as _iso
import volkit.light as _light
import volkit.march as _march
import volkit.surface as _surface
from ._errors import VolkitError
from ._lights import AmbientLight
from ._surfaces import MATERIAL_TYPES, SURFACE_EPS, Lambert
from .registry import MarchSpec

__all__ = ["IsoInMedium", "isosurface_in_medium", "composite_hit", "HEADLIGHT_IRRADIANCE"]

#: The headlight's irradiance: a Lambert surface of albedo ``rho`` facing the eye has radiance ``rho``.
HEADLIGHT_IRRADIANCE = np.pi


@dataclass(frozen=True, eq=False)
class _IsoOccluder:
    """The isosurface as an occluder of shadow rays (slide 38's ``V``), with the material the shading reads.

    ``intersect`` finds the first crossing of the level along each ray inside the
    volume's box (and the kept region of the clipping planes), sampled at ``step``,
    at the middle of the bracketing pair (no bisection: only ``t >= distance`` is asked).

    GPU twin: ``iso_visibility`` in ``glsl/march_iso_medium.glsl``.
    """

    field: object
    level: float
    lower: object
    upper: object
    step: float
    material: object
    clip: tuple = ()

    def intersect(self, origins, directions):
        """``(t, normal)``: the first crossing beyond the origin (``inf`` where none); the normal is not computed."""
        te, tx = _march.intersect_box(origins, directions, self.lower, self.upper)
        if self.clip:
            tx = np.minimum(tx, _clip.exit_distance(origins, directions, self.clip))
        found, t = _iso.isosurface_hit(self.field, origins, directions, te, tx, self.step, self.level, iterations=0)
        return np.where(found, t, np.inf), np.zeros((len(origins), 3))


@dataclass(frozen=True)
class IsoInMedium(MarchSpec):
    """A marcher value: the isosurface ``value = level`` inside the render's medium (module notes).

    GPU twin: ``glsl/march_iso_medium.glsl``.

    Parameters
    ----------
    level : float
        The isovalue.
    material : volkit.surface.Lambert or BlinnPhong
        The surface's BRDF (default a Lambert surface of albedo (0.9, 0.85, 0.75)).
    gradient_step : float or None
        Span of the normals' central differences (default twice the render's step).
    """

    level: float
    material: object = Lambert((0.9, 0.85, 0.75))
    gradient_step: float | None = None
    scene: object = dc_field(default=None, compare=False, repr=False)  # bind(scene): the lights and surfaces
    shadows: object = dc_field(default=None, compare=False, repr=False)  # bind_shadows(...): the shadow-ray choices
    kind: ClassVar[str] = "iso_medium"

    def __post_init__(self):
        level = float(self.level)
        if not np.isfinite(level):
            raise VolkitError(f"isosurface_in_medium: level must be a finite number, got {self.level!r}")
        object.__setattr__(self, "level", level)
        if not isinstance(self.material, MATERIAL_TYPES):
            raise VolkitError("isosurface_in_medium: material must be volkit.surface.Lambert or BlinnPhong, got "
                              f"{type(self.material).__name__}")
        if self.gradient_step is not None:
            h = float(self.gradient_step)
            if not (np.isfinite(h) and h > 0):
                raise VolkitError(f"isosurface_in_medium: gradient_step must be a number > 0, got {self.gradient_step!r}")
            object.__setattr__(self, "gradient_step", h)

    def _label(self) -> dict:
        return {"level": self.level}

    def bind(self, scene):
        """This marcher with the scene whose lights and surfaces shade the hit (``volkit._render._stages``).

        Parameters
        ----------
        scene : volkit.Scene

        Returns
        -------
        IsoInMedium
        """
        return replace(self, scene=scene)

    def bind_shadows(self, shadow, shadow_step, threshold, clip, homogeneous):
        """This marcher with the render's shadow-ray choices (those of its surfaces, ``_render.surface_stage``).

        Parameters
        ----------
        shadow : callable or None
            The render's shadow stage (None: :func:`volkit.light.shadow_transmittance`, the closed form
            where ``homogeneous``).
        shadow_step, threshold : float
        clip : tuple of volkit.clip.ClipPlane
        homogeneous : bool

        Returns
        -------
        IsoInMedium
        """
        if shadow is None:
            shadow = _light._closed_form_shadow if homogeneous else _light.shadow_transmittance
        return replace(self, shadows=(shadow, float(shadow_step), float(threshold), tuple(clip)))

    def occluders(self, field, step):
        """The isosurface as an occluder of shadow rays, for the render's field and step.

        The engine's surfaces (:func:`volkit._render.surface_stage`) add it to their ``V``: the isosurface shadows
        the scene's planes, spheres and meshes.

        Parameters
        ----------
        field : callable
            The render's field (its ``base``, if any, is what the crossing is sought in).
        step : float

        Returns
        -------
        tuple
            One occluder with ``intersect(origins, directions) -> (t, normal)`` and the ``material``.
        """
        lower, upper = self.scene.volume.bounds if self.scene is not None else (np.full(3, -np.inf), np.full(3, np.inf))
        clip = self.shadows[3] if self.shadows is not None else ()
        return (_IsoOccluder(getattr(field, "base", field), self.level, lower, upper, step, self.material, clip),)

    def shade(self, base, points, normals, directions, step):
        """The surface's radiance towards the eye at ``points`` (module notes), ``(M, 3)``.

        Parameters
        ----------
        base : callable
            The unlit field the shadow rays cross.
        points, normals, directions : (M, 3)
            Hit points, (unnormalised) gradients there, the camera rays' unit directions.
        step : float
            The render's step (the isosurface's visibility is sampled at it).

        Returns
        -------
        (M, 3) radiance
        """
        scene = self.scene
        lights = tuple(scene.lights) if scene is not None else ()
        surfaces = tuple(scene.surfaces) if scene is not None else ()
        shadow, shadow_step, threshold, clip = self.shadows or (_light.shadow_transmittance, step, 0.0, ())
        lower, upper = scene.volume.bounds if scene is not None else (np.full(3, -np.inf), np.full(3, np.inf))
        n = normals / np.maximum(np.linalg.norm(normals, axis=-1, keepdims=True), 1e-300)
        to_eye = -directions
        occluder, = self.occluders(base, step)

        def transmittance(p, w, dist):
            if clip:  # the removed medium casts no shadow (volkit.clip)
                dist = np.minimum(dist, _clip.exit_distance(p, w, clip))
            return shadow(base, p, w, dist, lower, upper, shadow_step, threshold)

        index = np.full(len(points), len(surfaces))
        L = _surface.shade(surfaces + (occluder,), index, points, n, to_eye, lights, transmittance)
        if not any(not isinstance(l, AmbientLight) for l in lights):  # the headlight
            nf = np.where((np.sum(n * to_eye, axis=-1) < 0)[:, None], -n, n)
            cos = np.sum(nf * to_eye, axis=-1)
            L += self.material(nf, to_eye, to_eye) * (HEADLIGHT_IRRADIANCE * cos)[:, None]
        return L

    def composite(self, radiance, transmittance, terminated, found, surface, background):
        """The medium in front of the hit over what lies behind it: :func:`composite_hit`, the hook a subclass replaces.

        Parameters
        ----------
        radiance : (N, 3) ndarray
            The medium in front of the hit (or over the whole chord), composited on black.
        transmittance : (N,) ndarray
            Its transmittance.
        terminated : (N,) bool ndarray
            The rays early termination stopped in the medium.
        found : (N,) bool ndarray
            The rays that meet the isosurface.
        surface : (N, 3) ndarray
            The shaded hit's radiance (any value where not ``found``).
        background : (3,) ndarray
            The RGB background.

        Returns
        -------
        L : (N, 3) ndarray
            The pixels' radiance (:func:`composite_hit`'s).
        T : (N,) ndarray
            Their transmittance, 0 on a hit.
        """
        return composite_hit(radiance, transmittance, terminated, found, surface, background)

    def __call__(self, field, origins, directions, t_enter, t_exit, step, background, *, threshold=0.0, jitter=None,
                 record=False):
        base = getattr(field, "base", field)  # values and shadow rays: the unlit, unshaded field
        o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
        d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        te = np.asarray(t_enter, dtype=np.float64).reshape(-1)
        tx = np.asarray(t_exit, dtype=np.float64).reshape(-1)
        bg = np.broadcast_to(np.asarray(background, dtype=np.float64), (3,))
        found, t_hit = _iso.isosurface_hit(base, o, d, te, tx, step, self.level)
        surface = np.zeros((len(o), 3))
        idx = np.flatnonzero(found)
        if idx.size:
            p = o[idx] + t_hit[idx, None] * d[idx]
            g = _iso._field_gradient(base, p, self.gradient_step or 2.0 * step)
            surface[idx] = self.shade(base, p, g, d[idx], step)
        medium = field
        if isinstance(field, _light.LitField):  # the isosurface shadows the lit medium: one more occluder
            medium = replace(field, occluders=tuple(field.occluders) + self.occluders(base, step))
        res = _march.front_to_back(medium, o, d, te, np.where(found, t_hit, tx), step, np.zeros(3), threshold=threshold,
                                   jitter=jitter, record=record)
        L, T = self.composite(res.radiance, res.transmittance, res.terminated, found, surface, bg)
        result = _march.MarchResult(L, T, res.samples, res.terminated | found, res.depth)
        if record:
            r = dict(res.record)
            if found[0] and not res.terminated[0]:  # the surface, one last entry: its radiance times the medium's T
                extra = dict(t=[t_hit[0]], dt=[0.0], position=p[:1], value=base(p[:1])[0], sigma_t=[0.0],
                             emission=surface[:1], transmittance=[0.0], contribution=res.transmittance[:1, None] * surface[:1])
                r = {k: np.concatenate([np.asarray(r[k]), np.asarray(v, dtype=np.float64)]) for k, v in extra.items()}
            r["radiance"] = np.cumsum(r["contribution"], axis=0) if len(r["contribution"]) else np.zeros((0, 3))
            result.record = r
        return result


def composite_hit(radiance, transmittance, terminated, found, surface, background):
    """Slide 36's ``L = L_medium + T * L_behind`` at the end of each ray's chord: the medium over the hit.

    ``L_behind`` is the shaded hit where the ray meets the isosurface (an opaque surface: the pixel's ``T``
    becomes 0) and the background where it does not (``T`` stays the medium's). A ray that early termination
    stopped in front of the hit, or of the background, sees nothing behind (as :func:`volkit.march.terminate`
    drops the background).

    Parameters
    ----------
    radiance : (N, 3) ndarray
        ``L_medium``: the medium marched front to back over ``[t_enter, t_hit]`` (or the whole chord), on black.
    transmittance : (N,) ndarray
        ``T`` over the same interval.
    terminated : (N,) bool ndarray
        The rays early termination stopped in the medium.
    found : (N,) bool ndarray
        The rays that meet the isosurface.
    surface : (N, 3) ndarray
        The shaded hit's radiance towards the eye (``L_surface``; any value where not ``found``).
    background : (3,) ndarray
        The RGB background.

    Returns
    -------
    L : (N, 3) ndarray
        The pixels' radiance.
    T : (N,) ndarray
        Their transmittance: 0 where the surface was found.
    """
    behind = np.where(found[:, None], surface, background)
    seen = ~terminated  # the medium let the ray reach the surface (or the background)
    L = radiance + np.where(seen, transmittance, 0.0)[:, None] * behind
    return L, np.where(found, 0.0, transmittance)


def isosurface_in_medium(level: float, *, material=None, gradient_step=None) -> IsoInMedium:
    """A marcher (see :mod:`volkit.march`): the isosurface ``value = level`` inside the medium, lit by the scene's lights.

    Use as ``volkit.render(scene, w, h, march=isosurface_in_medium(0.5))``; the module notes give the formula.

    Parameters
    ----------
    level : float
        The isovalue.
    material : volkit.surface.Lambert or BlinnPhong, optional
        The surface's BRDF (default Lambert, albedo (0.9, 0.85, 0.75)).
    gradient_step : float, optional
        Span of the normals' central differences (default twice the render's step).

    Returns
    -------
    IsoInMedium
        A marcher value (the GPU engine reads its fields).
    """
    return IsoInMedium(level, material if material is not None else Lambert((0.9, 0.85, 0.75)), gradient_step)
