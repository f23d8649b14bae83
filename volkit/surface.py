"""Surfaces inside the medium: slide 36's ``trace()`` behind the volume (slides 32, 38, 40).

The marcher stops at the first surface a camera ray hits (its ``t_exit`` is
clipped there), and what lies behind the marched medium is that surface's
radiance instead of the background::

    L = L_medium + T_view * L_surface(x, w_o)
    L_surface = albedo * L_ambient
                + sum_lights f(w_i, w_o) * E_light(x) * cos theta_i * T(x, light) * V(x, light)

* ``f`` is the surface's BRDF (:class:`Lambert`, :class:`BlinnPhong`), ``w_o``
  the direction to the eye, ``w_i`` to the light, ``theta_i`` the angle between
  ``w_i`` and the normal turned towards the eye (surfaces are two-sided); a
  light behind the surface adds nothing;
* ``E_light`` is the light's irradiance (:mod:`volkit._lights`: ``I(omega) / d^2``
  for point, spot and projective lights);
* ``T`` is the shadow ray's transmittance through the medium, the same
  shadow stage as the lit medium's (slide 40), closed form in a homogeneous
  medium; in a coloured medium (one extinction per RGB channel,
  :attr:`volkit.TransferFunction.rgb_extinction`) one per channel,
  ``T_c = exp(-int sigma_c)``, and ``T_view`` too (the camera ray's, ``(N, 3)``);
* ``V`` is the visibility of slide 38: 0 when another surface (or this one)
  lies between ``x`` and the light (:func:`volkit._surfaces.visibility`);
* ambient light reaches a surface unshadowed and is reflected diffusely
  (``albedo * L_ambient``, the hemisphere's integral of ``albedo / pi * L_a cos``).

The lit medium's shadow rays see the surfaces too (:class:`volkit.light.LitField`
``occluders``): a sphere in smoke shadows the smoke behind it.

This module is the numpy reference; :class:`SurfaceShader` is what a render
builds (:func:`volkit._render.surface_stage`). GPU twin: ``glsl/surfaces.glsl``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

import volkit.iso as _iso
import volkit.light as _light
import volkit.registry as registry
from ._errors import VolkitError
from ._lights import AmbientLight
from ._surfaces import (SURFACE_EPS, BlinnPhong, Lambert, Mesh, Plane, Sphere, first_hit, visibility)

__all__ = ["Lambert", "BlinnPhong", "Plane", "Sphere", "Mesh", "SurfaceShader", "shade", "first_hit", "visibility",
           "isosurface_mesh", "parse_surface"]


def shade(surfaces, index, points, normals, to_eye, lights, transmittance=None):
    """Radiance leaving surface points towards the eye (module notes), ``(M, 3)``.

    GPU twin: ``surface_radiance`` in ``glsl/surfaces.glsl``.

    Parameters
    ----------
    surfaces : sequence of Plane, Sphere, Mesh
    index : (M,) int
        Which surface each point lies on.
    points, normals, to_eye : (M, 3)
        Hit points, geometric normals, unit directions towards the eye.
    lights : sequence of light sources
    transmittance : callable, optional
        ``transmittance(points, to_light, distance) -> (M,)`` through the medium, or ``(M, 3)`` (one per RGB
        channel) through a coloured medium; None: 1 (no medium).

    Returns
    -------
    (M, 3) radiance
    """
    points = np.asarray(points, dtype=np.float64)
    n = np.where((np.sum(normals * to_eye, axis=-1) < 0)[:, None], -normals, normals)  # two-sided: face the eye
    L = np.zeros((len(points), 3))
    albedo = np.zeros((len(points), 3))
    for i, s in enumerate(surfaces):
        albedo[index == i] = s.material.albedo
    ambient = sum((l.radiance for l in lights if isinstance(l, AmbientLight)), np.zeros(3))
    L += albedo * ambient
    for light in lights:
        if isinstance(light, AmbientLight):
            continue
        to_light, dist, E = light.incident(points)
        cos = np.sum(n * to_light, axis=-1)
        on = np.flatnonzero((cos > 0) & (E.max(axis=-1) > 0))
        if not on.size:
            continue
        p, w, d = points[on], to_light[on], dist[on]
        V = visibility(surfaces, p + SURFACE_EPS * n[on], w, d)
        T = np.ones(len(on)) if transmittance is None else np.asarray(transmittance(p, w, d), dtype=np.float64)
        T = T[:, None] if T.ndim == 1 else T  # (M, 1), or (M, 3): one per channel through a coloured medium
        f = np.zeros((len(on), 3))
        for i, s in enumerate(surfaces):
            sel = index[on] == i
            if sel.any():
                f[sel] = s.material(n[on][sel], w[sel], to_eye[on][sel])
        L[on] += f * E[on] * (cos[on, None] * T * V[:, None])
    return L


@dataclass(frozen=True, eq=False)
class SurfaceShader:
    """The surfaces of a render with what shading them needs: slide 36's ``trace()`` behind the volume.

    GPU twin: ``glsl/surfaces.glsl`` (``VOLKIT_SURFACES``).

    Parameters
    ----------
    surfaces : tuple of Plane, Sphere, Mesh
    lights : tuple of light sources
    field : callable
        The unlit classified field (``field(points) -> (value, sigma_t, emission)``) the shadow rays cross.
    lower, upper : (3,) arrays
        The volume's box.
    shadow : callable
        The shadow-ray stage (:func:`volkit.light.shadow_transmittance` or the closed form).
    shadow_step, threshold : float
        As for the lit medium.
    shade : callable
        The shading stage, :func:`shade`'s signature (``render(..., surface_shade=)`` replaces it).
    occluders : tuple
        More shapes that block the surfaces' shadow rays (``V``) without being seen by the camera rays: the
        marcher's own (:meth:`volkit.iso_medium.IsoInMedium.occluders`, an isosurface in the medium).
    """

    surfaces: tuple
    lights: tuple
    field: object
    lower: object
    upper: object
    shadow: object
    shadow_step: float
    threshold: float = 0.0
    shade: object = None
    occluders: tuple = ()

    def transmittance(self, points, to_light, distance):
        """The shadow rays' transmittance through the medium, ``(M,)``, or ``(M, 3)`` through a coloured medium.

        Parameters
        ----------
        points : ndarray, shape (M, 3)
            Where the shadow rays start (points on the surfaces).
        to_light : ndarray, shape (M, 3)
            Unit directions towards the light.
        distance : ndarray, shape (M,)
            Distance to the light along each ray (``inf`` for a directional light).

        Returns
        -------
        ndarray, shape (M,) or (M, 3)
            Transmittance of the medium between each point and its light, from the ``shadow`` stage: one per RGB
            channel where the medium has an RGB extinction (:attr:`rgb_extinction`).
        """
        T = self.shadow(self.field, points, to_light, distance, self.lower, self.upper, self.shadow_step,
                        self.threshold)
        return _light.checked_shadow(self.shadow, T, len(points), self.rgb_extinction)

    @property
    def rgb_extinction(self) -> bool:
        """Whether the medium has one extinction per RGB channel (the shadow rays then carry three T)."""
        return bool(getattr(self.field, "rgb_extinction", False))

    def behind(self, origins, directions, t_enter, t_exit, background):
        """Clip each ray's chord at its first surface and say what lies behind the marched medium.

        Parameters
        ----------
        origins, directions : (N, 3)
        t_enter, t_exit : (N,) the volume chord
        background : RGB, the radiance where a ray hits no surface

        Returns
        -------
        t_exit : (N,)
            ``min(t_exit, t_hit)`` (not below ``t_enter``).
        radiance : (N, 3)
            The surface's radiance towards the eye, or the background.
        t_hit : (N,)
            The hit parameter, ``inf`` where none.
        """
        o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
        d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        t, index, normal = first_hit(self.surfaces, o, d)
        hit = np.flatnonzero(np.isfinite(t))
        L = np.broadcast_to(np.asarray(background, dtype=np.float64), (len(o), 3)).copy()
        if hit.size:
            p = o[hit] + t[hit, None] * d[hit]
            L[hit] = self._shaded(index[hit], p, normal[hit], -d[hit])
        te = np.asarray(t_enter, dtype=np.float64).reshape(-1)
        tx = np.maximum(np.minimum(np.asarray(t_exit, dtype=np.float64).reshape(-1), t), te)
        return tx, L, t


    def _shaded(self, index, points, normals, to_eye):
        """The shading stage on the hits, its result checked: ``(M, 3)`` finite radiance."""
        stage = self.shade or shade
        name = getattr(stage, "__name__", type(stage).__name__)
        try:
            L = stage(self.surfaces + tuple(self.occluders), index, points, normals, to_eye, self.lights,
                      self.transmittance)
        except ValueError as exc:  # numpy's broadcasting: a stage written for one transmittance per shadow ray
            if stage is shade or not self.rgb_extinction:
                raise
            raise VolkitError(f"surface_shade={name!r} failed on a coloured medium ({exc}): there "
                              "transmittance(points, to_light, distance) returns shape (M, 3), one per RGB channel; "
                              "multiply it into the radiance per channel (as volkit.surface.shade does, exercise 22) "
                              "or give the medium a scalar sigma_t") from None
        L = np.asarray(L, dtype=np.float64)
        if L.shape != (len(points), 3) or not np.all(np.isfinite(L)):
            what = f"shape {L.shape}" if L.shape != (len(points), 3) else "non-finite values"
            raise VolkitError(f"surface_shade={name!r} returned radiance of {what}; a surface-shading stage returns "
                              f"finite RGB radiance of shape ({len(points)}, 3), one row per hit point")
        return L


def isosurface_mesh(volume, level, material=None, step_size=1) -> Mesh:
    """The isosurface ``value = level`` of ``volume`` as a :class:`Mesh` (marching cubes, :mod:`volkit.iso`).

    Parameters
    ----------
    volume : volkit.Volume
    level : float
    material : Lambert or BlinnPhong, optional
    step_size : int
        Marching-cubes stride in voxels.

    Returns
    -------
    Mesh
    """
    mesh = _iso.extract_isosurface(volume, level, step_size=step_size)
    if len(mesh.faces) == 0:
        raise VolkitError(f"the isosurface at level {level!r} is empty; pick a level inside the volume's range {volume.range}")
    return Mesh.from_trimesh(mesh, material or Lambert())


def _from_table(kind, table, where):
    """A registry value of ``kind`` from a scene-file table: ``type`` plus the class's fields."""
    if not isinstance(table, dict):
        raise VolkitError(f"{where} must be a table, got {type(table).__name__}")
    names = registry.names(kind)
    name = table.get("type")
    if name not in names:
        raise VolkitError(f"{where}: type must be one of {sorted(names)}, got {name!r}")
    cls = registry.entry(kind, name).load()
    allowed = {f.name for f in dataclasses.fields(cls)}
    extra = set(table) - allowed - {"type"}
    if extra:
        raise VolkitError(f"{where}: unknown key(s) {sorted(extra)} for a {name} {registry.KINDS[kind]}; "
                          f"allowed: {sorted(allowed)}")
    return cls, {k: v for k, v in table.items() if k != "type"}


def parse_surface(table: dict, where: str = "surface"):
    """Build a surface from a scene-file table: ``type`` (a ``surface`` name of :mod:`volkit.registry`) plus its fields.

    The ``material`` is a table too (``type`` a ``brdf`` name: ``lambert``, ``blinn_phong``); default Lambert::

        [[surfaces]]
        type = "plane"
        point = [0, 0, -1]
        normal = [0, 0, 1]
        material = { type = "lambert", albedo = 0.7 }

    Parameters
    ----------
    table : dict
    where : str
        Where the table came from, for error messages.

    Returns
    -------
    Plane, Sphere or Mesh
    """
    cls, fields = _from_table("surface", table, where)
    if "material" in fields:
        mcls, mfields = _from_table("brdf", fields["material"], f"{where}.material")
        fields["material"] = mcls(**mfields)
    try:
        return cls(**fields)
    except TypeError as exc:  # a missing required field (a mesh's vertices)
        raise VolkitError(f"{where}: {exc}") from None
