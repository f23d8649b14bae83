"""Light sources, the data a lit scene carries (slides 32, 38-39); the lighting stage is :mod:`volkit.light`.

Each class has ``kind``, its name in :mod:`volkit.registry` and in scene files
(``[[lights]] type = "point"``). A source's ``incident(points)`` returns
``(to_light, distance, E)``: the unit directions towards it, the distances
and the *irradiance* ``E`` it delivers without the medium, on a surface
facing the light (W m^-2 per unit of radiance scale; a surface tilted by
``theta`` receives ``E cos theta``). For the point-like sources ``E = I(omega) / d^2``,
the inverse-square law with the radiant intensity ``I`` (per steradian) in
the direction ``omega`` from the light to the point: constant for
:class:`PointLight`, a cone with a smooth edge for :class:`SpotLight`, a
texture for :class:`ProjectiveLight` (slide 39).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ._errors import VolkitError

__all__ = ["PointLight", "DirectionalLight", "AmbientLight", "SpotLight", "ProjectiveLight", "LIGHT_TYPES",
           "smoothstep"]


def _rgb(value, name):
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        a = np.full(3, float(a))
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise VolkitError(f"{name} must be a number or an RGB triple of finite values >= 0, got {value!r}")
    return a


def _towards(position, points):
    """Unit directions from ``points`` towards ``position`` and the distances (at least 1e-12: no 0/0 at the light)."""
    v = position - points
    dist = np.maximum(np.linalg.norm(v, axis=-1), 1e-12)
    return v / dist[:, None], dist


def _vec(value, name):
    a = np.asarray(value, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise VolkitError(f"{name} must be 3 finite numbers, got {value!r}")
    return a


#: The irradiance a default light (``preset``) delivers at the volume's centre: ``4 pi``, so that a thick medium
#: of albedo 1 under the isotropic phase function scatters radiance of about 1 towards the camera.
PRESET_IRRADIANCE = 4.0 * np.pi


def _key_light(scene):
    """Where a default light (the classes' ``preset``) stands for ``scene``: above and to the right of the camera,
    looking at the volume.

    Returns ``(position, centre, distance, radius)``: the light's position, the volume's centre, their distance
    (2.5 times the radius) and the radius of the volume's bounding sphere.
    """
    lower, upper = (np.asarray(b, dtype=np.float64) for b in scene.volume.bounds)
    centre = 0.5 * (lower + upper)
    radius = 0.5 * float(np.linalg.norm(upper - lower))
    cam = scene.camera
    towards = -cam.forward + 0.8 * cam.right + cam.true_up
    distance = 2.5 * radius
    return centre + distance * towards / np.linalg.norm(towards), centre, distance, radius


class _Preset:
    """The registry's ``preset`` of a light kind: a default light for a scene (the explorer's light choice)."""

    @classmethod
    def preset(cls, scene, classify="post"):
        """A default light of this kind for ``scene``, placed by :func:`_key_light` (above and to the right of the
        camera, ``PRESET_IRRADIANCE`` at the volume's centre; ambient light: radiance 1).

        Parameters
        ----------
        scene : volkit.Scene
        classify : str
            Unused (the registry's preset signature).

        Returns
        -------
        light
            An instance of this class.
        """
        return cls._placed(scene, *_key_light(scene))


@dataclass
class PointLight(_Preset):
    """An isotropic point light of radiant intensity ``intensity`` (RGB, per steradian) at ``position``."""

    position: tuple
    intensity: tuple = (1.0, 1.0, 1.0)
    kind: ClassVar[str] = "point"

    def __post_init__(self):
        self.position = _vec(self.position, "PointLight position")
        self.intensity = _rgb(self.intensity, "PointLight intensity")

    @classmethod
    def _placed(cls, scene, position, centre, distance, radius):
        return cls(position, PRESET_IRRADIANCE * distance**2)

    def incident(self, points):
        """``(to_light, distance, E)``: unit directions towards the light, distances, unshadowed irradiance ``I / d^2``.

        Parameters
        ----------
        points : (M, 3)

        Returns
        -------
        to_light : (M, 3), distance : (M,), E : (M, 3)
        """
        to_light, dist = _towards(self.position, points)
        return to_light, dist, self.intensity / (dist * dist)[:, None]


@dataclass
class DirectionalLight(_Preset):
    """A distant light: parallel rays travelling along ``direction``, irradiance ``irradiance`` (RGB) across the beam."""

    direction: tuple = (0.0, 0.0, -1.0)
    irradiance: tuple = (1.0, 1.0, 1.0)
    kind: ClassVar[str] = "directional"

    def __post_init__(self):
        d = _vec(self.direction, "DirectionalLight direction")
        n = np.linalg.norm(d)
        if n == 0:
            raise VolkitError("DirectionalLight direction must be non-zero")
        self.direction = d / n
        self.irradiance = _rgb(self.irradiance, "DirectionalLight irradiance")

    @classmethod
    def _placed(cls, scene, position, centre, distance, radius):
        return cls(centre - position, PRESET_IRRADIANCE)

    def incident(self, points):
        """``(to_light, distance, E)`` at ``points`` (M, 3): ``-direction``, ``inf`` and the constant irradiance."""
        m = len(points)
        return (np.broadcast_to(-self.direction, (m, 3)).copy(), np.full(m, np.inf),
                np.broadcast_to(self.irradiance, (m, 3)).copy())


@dataclass
class AmbientLight(_Preset):
    """Constant light from every direction, everywhere, never shadowed (slide 32)."""

    radiance: tuple = (0.2, 0.2, 0.2)
    kind: ClassVar[str] = "ambient"

    def __post_init__(self):
        self.radiance = _rgb(self.radiance, "AmbientLight radiance")

    @classmethod
    def _placed(cls, scene, position, centre, distance, radius):
        return cls(1.0)  # the in-scattered radiance of albedo 1 is 1


def smoothstep(edge0, edge1, x):
    """Hermite ``3 t^2 - 2 t^3`` of ``t = clip((x - edge0) / (edge1 - edge0), 0, 1)``; a step at ``edge0`` when the edges meet.

    GPU twin: ``spot_falloff`` in ``glsl/lights.glsl``.

    Parameters
    ----------
    edge0, edge1 : float
        Where the result is 0 and 1.
    x : array

    Returns
    -------
    array in [0, 1]
    """
    x = np.asarray(x, dtype=np.float64)
    width = edge1 - edge0
    if width == 0:
        return (x >= edge0).astype(np.float64)
    t = np.clip((x - edge0) / width, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _unit(value, name):
    d = _vec(value, name)
    n = np.linalg.norm(d)
    if n == 0:
        raise VolkitError(f"{name} must be non-zero")
    return d / n


@dataclass
class SpotLight(_Preset):
    """A spot light at ``position`` shining along ``direction``: a point light whose intensity is a cone.

    ``I(omega) = intensity * smoothstep(cos(outer_angle), cos(inner_angle), cos alpha)``
    with ``alpha`` the angle between ``omega`` (light to point) and ``direction``:
    full intensity inside ``inner_angle``, none outside ``outer_angle``, a smooth
    (Hermite) edge between, half at ``cos alpha = (cos inner + cos outer) / 2``. The
    irradiance keeps the inverse-square law, ``E = I(omega) / d^2`` (slides 38-39).

    GPU twin: ``light_incident`` kind 2 in ``glsl/lights.glsl``.

    Parameters
    ----------
    position : 3 floats
    direction : 3 floats
        The cone's axis (normalised).
    intensity : float or RGB
        Radiant intensity on the axis, per steradian.
    inner_angle, outer_angle : float
        Half-angles of the cone in degrees, ``0 <= inner_angle <= outer_angle < 180``, ``outer_angle > 0``
        (equal angles: a hard edge).
    """

    position: tuple
    direction: tuple = (0.0, 0.0, -1.0)
    intensity: tuple = (1.0, 1.0, 1.0)
    inner_angle: float = 20.0
    outer_angle: float = 30.0
    kind: ClassVar[str] = "spot"

    def __post_init__(self):
        self.position = _vec(self.position, "SpotLight position")
        self.direction = _unit(self.direction, "SpotLight direction")
        self.intensity = _rgb(self.intensity, "SpotLight intensity")
        inner, outer = float(self.inner_angle), float(self.outer_angle)
        if not (0.0 <= inner <= outer < 180.0 and outer > 0.0):
            raise VolkitError(f"SpotLight angles must satisfy 0 <= inner_angle <= outer_angle < 180 (degrees) and "
                              f"outer_angle > 0, got inner_angle={self.inner_angle!r}, outer_angle={self.outer_angle!r}")
        self.inner_angle, self.outer_angle = inner, outer

    @classmethod
    def _placed(cls, scene, position, centre, distance, radius):
        outer = float(np.degrees(np.arctan(radius / distance)))  # the cone's edge grazes the bounding sphere
        return cls(position, centre - position, PRESET_IRRADIANCE * distance**2, 0.6 * outer, outer)

    @property
    def cos_cone(self):
        """``(cos outer_angle, cos inner_angle)``: where the falloff is 0 and 1."""
        return float(np.cos(np.radians(self.outer_angle))), float(np.cos(np.radians(self.inner_angle)))

    def falloff(self, cos_alpha):
        """The cone's profile ``I(omega) / intensity`` at ``cos alpha`` (array)."""
        co, ci = self.cos_cone
        return smoothstep(co, ci, cos_alpha)

    def incident(self, points):
        """The irradiance ``E = intensity * falloff(cos alpha) / d^2`` at ``points`` (M, 3) and where the light is.

        Returns
        -------
        to_light : (M, 3), distance : (M,), E : (M, 3)
        """
        to_light, dist = _towards(self.position, points)
        s = self.falloff(-(to_light @ self.direction))
        return to_light, dist, self.intensity * (s / (dist * dist))[:, None]


@dataclass
class ProjectiveLight(_Preset):
    """A projector (slide 39): a point light whose intensity is an image projected through its frustum.

    The light sits at ``position`` looking at ``target`` (``up`` fixes its roll,
    as for :class:`volkit.Camera`). A point ``p`` at depth ``z = (p - position) . forward > 0``
    maps to ``x = (p - position) . right / (z tan_x)``, ``y = (p - position) . up / (z tan_y)``
    with ``tan_y = tan(fov / 2)`` and ``tan_x = tan_y * W / H`` of the ``H x W`` texture;
    inside ``|x|, |y| <= 1`` the intensity is ``I(omega) = intensity * texture(x, y)``, zero
    outside and behind. Row 0 of the texture is the top of the picture (``y = 1``);
    texel ``(i, j)`` has its centre at ``x = (2 j + 1) / W - 1``, ``y = 1 - (2 i + 1) / H``
    and values between centres are bilinear (clamped at the edges). The irradiance is
    ``E = I(omega) / d^2`` (inverse-square law).

    GPU twin: ``light_incident`` kind 3 in ``glsl/lights.glsl`` (texture ``u_projector``).

    Parameters
    ----------
    position, target : 3 floats
    texture : (H, W) or (H, W, 3) array of values >= 0
    up : 3 floats
    fov : float
        Vertical field of view in degrees, ``0 < fov < 180``.
    intensity : float or RGB
        Scale of the texture's values, per steradian.
    """

    position: tuple
    target: tuple = (0.0, 0.0, 0.0)
    texture: object = ((1.0,),)
    up: tuple = (0.0, 1.0, 0.0)
    fov: float = 30.0
    intensity: tuple = (1.0, 1.0, 1.0)
    kind: ClassVar[str] = "projective"

    def __post_init__(self):
        self.position = _vec(self.position, "ProjectiveLight position")
        self.target = _vec(self.target, "ProjectiveLight target")
        self.up = _vec(self.up, "ProjectiveLight up")
        self.intensity = _rgb(self.intensity, "ProjectiveLight intensity")
        tex = np.asarray(self.texture, dtype=np.float64)
        if tex.ndim == 2:
            tex = np.repeat(tex[..., None], 3, axis=-1)
        if tex.ndim != 3 or tex.shape[2] != 3 or tex.shape[0] < 1 or tex.shape[1] < 1:
            raise VolkitError(f"ProjectiveLight texture must be an (H, W) or (H, W, 3) array, got shape {tex.shape}")
        if not np.all(np.isfinite(tex)) or np.any(tex < 0):
            raise VolkitError("ProjectiveLight texture must hold finite values >= 0")
        tex.setflags(write=False)
        self.texture = tex
        self.fov = float(self.fov)
        if not 0.0 < self.fov < 180.0:
            raise VolkitError(f"ProjectiveLight fov must be between 0 and 180 degrees, got {self.fov!r}")
        fwd = self.target - self.position
        if np.linalg.norm(fwd) == 0:
            raise VolkitError("ProjectiveLight target must differ from its position")
        fwd = fwd / np.linalg.norm(fwd)
        right = np.cross(fwd, self.up)
        if np.linalg.norm(right) < 1e-9:
            raise VolkitError("ProjectiveLight up must not be parallel to the direction it looks in")
        right = right / np.linalg.norm(right)
        self._frame = (fwd, right, np.cross(right, fwd))

    @classmethod
    def _placed(cls, scene, position, centre, distance, radius):
        checker = (np.add.outer(np.arange(8), np.arange(8)) % 2).astype(np.float64)  # slide 39's projected pattern
        fov = 2.0 * float(np.degrees(np.arctan(radius / distance)))
        return cls(position, centre, checker, scene.camera.true_up, fov, PRESET_IRRADIANCE * distance**2)

    @property
    def frame(self):
        """``(forward, right, up)``: the projector's orthonormal frame."""
        return self._frame

    @property
    def tan_half(self):
        """``(tan_x, tan_y)``: the half-extents of the frustum at unit depth."""
        ty = float(np.tan(np.radians(self.fov) / 2))
        return ty * self.texture.shape[1] / self.texture.shape[0], ty

    def project(self, points):
        """Frustum coordinates ``(x, y, inside)`` of ``points`` ``(M, 3)``; ``inside`` is False behind or outside."""
        fwd, right, up = self._frame
        tx, ty = self.tan_half
        v = np.asarray(points, dtype=np.float64) - self.position
        z = v @ fwd
        safe = np.where(z > 0, z, 1.0)
        x, y = (v @ right) / (safe * tx), (v @ up) / (safe * ty)
        return x, y, (z > 0) & (np.abs(x) <= 1.0) & (np.abs(y) <= 1.0)

    def lookup(self, x, y):
        """The texture at frustum coordinates ``(x, y)`` (arrays), bilinear between texel centres, clamped."""
        h, w = self.texture.shape[:2]
        col = np.clip((np.asarray(x) + 1.0) * 0.5 * w - 0.5, 0.0, w - 1.0)
        row = np.clip((1.0 - np.asarray(y)) * 0.5 * h - 0.5, 0.0, h - 1.0)
        c0, r0 = np.minimum(np.floor(col).astype(np.int64), max(w - 2, 0)), np.minimum(np.floor(row).astype(np.int64), max(h - 2, 0))
        c1, r1 = np.minimum(c0 + 1, w - 1), np.minimum(r0 + 1, h - 1)
        fc, fr = (col - c0)[..., None], (row - r0)[..., None]
        t = self.texture
        top = (1 - fc) * t[r0, c0] + fc * t[r0, c1]
        bottom = (1 - fc) * t[r1, c0] + fc * t[r1, c1]
        return (1 - fr) * top + fr * bottom

    def incident(self, points):
        """The irradiance ``E = intensity * texture(x, y) / d^2`` at ``points`` (M, 3), 0 outside the frustum.

        Returns
        -------
        to_light : (M, 3), distance : (M,), E : (M, 3)
        """
        to_light, dist = _towards(self.position, points)
        x, y, inside = self.project(points)
        tex = np.where(inside[:, None], self.lookup(x, y), 0.0)
        return to_light, dist, self.intensity * tex / (dist * dist)[:, None]


#: The light classes (what :class:`volkit.Scene` accepts in ``lights``).
LIGHT_TYPES = (PointLight, DirectionalLight, AmbientLight, SpotLight, ProjectiveLight)
