"""Opaque surfaces in the scene and their materials: plain values (slides 32, 36, 38, 40).

A surface is a shape with a material: :class:`Plane`, :class:`Sphere` or a
triangle :class:`Mesh`, each with a :class:`Lambert` or :class:`BlinnPhong`
BRDF. ``shape.intersect(origins, directions)`` returns the ray parameter of
the first hit after the origin (``inf`` for a miss) and the geometric normal
there; :func:`first_hit` takes the nearest over several surfaces and
:func:`visibility` is slide 38's ``V(x, y)``: 1 where no surface lies
between a point and its light. Shading (the BRDF times the light's
irradiance, the shadow ray's transmittance through the medium and ``V``)
is the stage :mod:`volkit.surface`.

Each class has ``kind``, its name in :mod:`volkit.registry` (kinds
``surface`` and ``brdf``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ._errors import VolkitError

__all__ = ["Lambert", "BlinnPhong", "Plane", "Sphere", "Mesh", "SURFACE_TYPES", "MATERIAL_TYPES", "SURFACE_EPS",
           "first_hit", "visibility"]

#: Shadow rays leave a surface this far along its normal (world units), and hits nearer than it are ignored:
#: it keeps a surface from shadowing itself through rounding (float32 on the GPU).
SURFACE_EPS = 1e-4


def _triple(value, name, lo=0.0, hi=np.inf):
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        a = np.full(3, float(a))
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.any(a < lo) or np.any(a > hi):
        raise VolkitError(f"{name} must be a number or an RGB triple of finite values in [{lo:g}, {hi:g}], got {value!r}")
    return tuple(float(c) for c in a)


def _point(value, name):
    a = np.asarray(value, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise VolkitError(f"{name} must be 3 finite numbers, got {value!r}")
    return tuple(float(c) for c in a)


def _unit(value, name):
    a = np.asarray(_point(value, name))
    n = np.linalg.norm(a)
    if n == 0:
        raise VolkitError(f"{name} must be non-zero")
    return tuple(float(c) for c in a / n)


@dataclass(frozen=True)
class Lambert:
    """The diffuse BRDF ``f = albedo / pi`` (a reflectance ``albedo`` in [0, 1] per channel).

    GPU twin: ``brdf`` in ``glsl/surfaces.glsl`` (``u_surf_spec = 0``).

    Parameters
    ----------
    albedo : float or RGB in [0, 1]
    """

    albedo: tuple = (0.8, 0.8, 0.8)
    kind: ClassVar[str] = "lambert"

    def __post_init__(self):
        object.__setattr__(self, "albedo", _triple(self.albedo, "Lambert albedo", 0.0, 1.0))

    def __call__(self, normal, to_light, to_eye):
        """``f(w_i, w_o)`` for ``(M, 3)`` unit normals and directions: ``(M, 3)``."""
        return np.broadcast_to(np.asarray(self.albedo) / np.pi, (len(normal), 3)).copy()


@dataclass(frozen=True)
class BlinnPhong:
    """Lambert plus a normalised Blinn-Phong lobe: ``f = albedo / pi + specular (s + 8) / (8 pi) (n . h)^s``.

    ``h`` is the half vector of the directions to the light and to the eye and
    ``s`` the shininess; the factor ``(s + 8) / (8 pi)`` keeps the lobe's
    reflectance near ``specular`` whatever ``s`` (Akenine-Moller, Haines and
    Hoffman, *Real-Time Rendering*, 3rd ed., section 7.6). Keep
    ``albedo + specular <= 1`` for energy conservation.

    GPU twin: ``brdf`` in ``glsl/surfaces.glsl``.

    Parameters
    ----------
    albedo : float or RGB in [0, 1]
        Diffuse reflectance.
    specular : float or RGB in [0, 1]
        Specular reflectance.
    shininess : float
        The exponent ``s`` > 0.
    """

    albedo: tuple = (0.6, 0.6, 0.6)
    specular: tuple = (0.3, 0.3, 0.3)
    shininess: float = 32.0
    kind: ClassVar[str] = "blinn_phong"

    def __post_init__(self):
        object.__setattr__(self, "albedo", _triple(self.albedo, "BlinnPhong albedo", 0.0, 1.0))
        object.__setattr__(self, "specular", _triple(self.specular, "BlinnPhong specular", 0.0, 1.0))
        s = float(self.shininess)
        if not (np.isfinite(s) and s > 0):
            raise VolkitError(f"BlinnPhong shininess must be a finite number > 0, got {self.shininess!r}")
        object.__setattr__(self, "shininess", s)

    def __call__(self, normal, to_light, to_eye):
        """``f(w_i, w_o)`` for ``(M, 3)`` unit normals and directions: ``(M, 3)``."""
        h = to_light + to_eye
        h = h / np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-300)
        nh = np.clip(np.sum(normal * h, axis=-1), 0.0, 1.0)
        s = self.shininess
        lobe = (s + 8.0) / (8.0 * np.pi) * nh**s
        return np.asarray(self.albedo) / np.pi + lobe[:, None] * np.asarray(self.specular)


MATERIAL_TYPES = (Lambert, BlinnPhong)


def _material(m, where):
    if not isinstance(m, MATERIAL_TYPES):
        raise VolkitError(f"{where} material must be volkit.surface.Lambert or BlinnPhong, got {type(m).__name__}")
    return m


@dataclass(frozen=True)
class Plane:
    """The infinite plane through ``point`` with unit ``normal``, two-sided.

    GPU twin: ``surface_hit`` kind 0 in ``glsl/surfaces.glsl``.

    Parameters
    ----------
    point : 3 floats
    normal : 3 floats (normalised)
    material : Lambert or BlinnPhong
    """

    point: tuple = (0.0, 0.0, 0.0)
    normal: tuple = (0.0, 0.0, 1.0)
    material: object = Lambert()
    kind: ClassVar[str] = "plane"

    def __post_init__(self):
        object.__setattr__(self, "point", _point(self.point, "Plane point"))
        object.__setattr__(self, "normal", _unit(self.normal, "Plane normal"))
        _material(self.material, "Plane")

    def intersect(self, origins, directions):
        """``(t, normal)``: the hit parameter (``inf`` for a miss or a hit closer than :data:`SURFACE_EPS`), the normal.

        Parameters
        ----------
        origins, directions : (M, 3)

        Returns
        -------
        t : (M,), normal : (M, 3)
        """
        n = np.asarray(self.normal)
        denom = directions @ n
        num = (np.asarray(self.point) - origins) @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(denom != 0, num / np.where(denom != 0, denom, 1.0), np.inf)
        t = np.where(t > SURFACE_EPS, t, np.inf)
        return t, np.broadcast_to(n, origins.shape).copy()


@dataclass(frozen=True)
class Sphere:
    """The sphere of ``radius`` around ``center``, seen from outside (outward normals).

    GPU twin: ``surface_hit`` kind 1 in ``glsl/surfaces.glsl``.

    Parameters
    ----------
    center : 3 floats
    radius : float > 0
    material : Lambert or BlinnPhong
    """

    center: tuple = (0.0, 0.0, 0.0)
    radius: float = 0.5
    material: object = Lambert()
    kind: ClassVar[str] = "sphere"

    def __post_init__(self):
        object.__setattr__(self, "center", _point(self.center, "Sphere center"))
        r = float(self.radius)
        if not (np.isfinite(r) and r > 0):
            raise VolkitError(f"Sphere radius must be a finite number > 0, got {self.radius!r}")
        object.__setattr__(self, "radius", r)
        _material(self.material, "Sphere")

    def intersect(self, origins, directions):
        """``(t, normal)``: the nearest hit beyond :data:`SURFACE_EPS` (``inf`` for a miss) and the outward normal.

        Parameters
        ----------
        origins, directions : (M, 3), unit directions

        Returns
        -------
        t : (M,), normal : (M, 3)
        """
        c = np.asarray(self.center)
        oc = origins - c
        b = np.sum(oc * directions, axis=-1)
        # the discriminant as |oc - b d|^2 (the distance of the centre from the ray): no cancellation far away
        perp = oc - b[:, None] * directions
        disc = self.radius**2 - np.sum(perp * perp, axis=-1)
        root = np.sqrt(np.maximum(disc, 0.0))
        t0, t1 = -b - root, -b + root
        t = np.where(t0 > SURFACE_EPS, t0, np.where(t1 > SURFACE_EPS, t1, np.inf))
        t = np.where(disc >= 0, t, np.inf)
        finite = np.isfinite(t)
        p = origins + np.where(finite, t, 0.0)[:, None] * directions
        return t, (p - c) / self.radius


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh (``vertices`` ``(V, 3)``, ``faces`` ``(F, 3)`` indices), two-sided, flat-shaded.

    Hits by the Moller-Trumbore test (T. Moller, B. Trumbore, "Fast, minimum
    storage ray-triangle intersection", JGT 2(1), 1997) against every
    triangle, in blocks (on the GPU per pixel in blocks with bounding boxes, ``glsl/surfaces.glsl``, up to
    :data:`volkit.gpu._meshes.MAX_TRIANGLES` triangles in a scene). Build one
    from a ``trimesh.Trimesh`` with :meth:`from_trimesh`, or from an isosurface
    with :func:`volkit.surface.isosurface_mesh`.

    Parameters
    ----------
    vertices : (V, 3) array
    faces : (F, 3) integer array
    material : Lambert or BlinnPhong
    """

    vertices: object
    faces: object
    material: object = Lambert()
    kind: ClassVar[str] = "mesh"

    def __post_init__(self):
        v = np.array(self.vertices, dtype=np.float64)
        f = np.array(self.faces)
        if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
            raise VolkitError(f"Mesh vertices must be a (V, 3) array of finite numbers, got shape {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0 or not np.issubdtype(f.dtype, np.integer):
            raise VolkitError(f"Mesh faces must be a non-empty (F, 3) integer array, got shape {f.shape}, dtype {f.dtype}")
        if f.min() < 0 or f.max() >= len(v):
            raise VolkitError(f"Mesh faces index vertices 0 .. {len(v) - 1}, got {int(f.min())} .. {int(f.max())}")
        v.setflags(write=False)
        f = f.astype(np.int64)
        f.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)
        _material(self.material, "Mesh")

    @classmethod
    def from_trimesh(cls, mesh, material=None) -> "Mesh":
        """A mesh from a ``trimesh.Trimesh`` (its ``vertices`` and ``faces``).

        Parameters
        ----------
        mesh : trimesh.Trimesh
        material : Lambert or BlinnPhong, optional

        Returns
        -------
        Mesh
        """
        return cls(np.asarray(mesh.vertices), np.asarray(mesh.faces), material or Lambert())

    def intersect(self, origins, directions, block=256):
        """``(t, normal)``: the nearest triangle hit beyond :data:`SURFACE_EPS` (``inf`` for a miss), its unit normal.

        Parameters
        ----------
        origins, directions : (M, 3)
        block : int
            Triangles tested together.

        Returns
        -------
        t : (M,), normal : (M, 3)
        """
        v0, v1, v2 = (self.vertices[self.faces[:, k]] for k in range(3))
        e1, e2 = v1 - v0, v2 - v0
        fn = np.cross(e1, e2)
        fn = fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
        best = np.full(len(origins), np.inf)
        which = np.zeros(len(origins), dtype=np.int64)
        # only rays that meet the mesh's bounding box are tested (NaN from a zero direction component keeps a ray)
        lo, hi = self.vertices.min(axis=0) - SURFACE_EPS, self.vertices.max(axis=0) + SURFACE_EPS
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (lo - origins) / directions, (hi - origins) / directions
            near = np.max(np.fmin(t0, t1), axis=1)
            far = np.min(np.fmax(t0, t1), axis=1)
        rays = np.flatnonzero(~(far < np.maximum(near, 0.0)))
        if not rays.size:
            return best, np.zeros((len(origins), 3))
        t_sub, n_sub = self._intersect_all(origins[rays], directions[rays], v0, e1, e2, fn, block)
        best[rays] = t_sub
        normal = np.zeros((len(origins), 3))
        normal[rays] = n_sub
        return best, normal

    @staticmethod
    def _intersect_all(origins, directions, v0, e1, e2, fn, block):
        best = np.full(len(origins), np.inf)
        which = np.zeros(len(origins), dtype=np.int64)
        ox, oy, oz = (origins[:, i, None] for i in range(3))
        dx, dy, dz = (directions[:, i, None] for i in range(3))
        for s in range(0, len(v0), block):
            ax, ay, az = v0[s:s + block].T
            bx, by, bz = e1[s:s + block].T
            cx, cy, cz = e2[s:s + block].T
            px, py, pz = dy * cz - dz * cy, dz * cx - dx * cz, dx * cy - dy * cx  # d x e2, (M, K)
            det = bx * px + by * py + bz * pz
            ok = np.abs(det) > 1e-14
            inv = 1.0 / np.where(ok, det, 1.0)
            tx, ty, tz = ox - ax, oy - ay, oz - az
            u = (tx * px + ty * py + tz * pz) * inv
            qx, qy, qz = ty * bz - tz * by, tz * bx - tx * bz, tx * by - ty * bx  # (o - v0) x e1
            w = (dx * qx + dy * qy + dz * qz) * inv
            t = (cx * qx + cy * qy + cz * qz) * inv
            hit = ok & (u >= 0) & (w >= 0) & (u + w <= 1) & (t > SURFACE_EPS)
            t = np.where(hit, t, np.inf)
            k = np.argmin(t, axis=1)
            tk = t[np.arange(len(t)), k]
            closer = tk < best
            best = np.where(closer, tk, best)
            which = np.where(closer, s + k, which)
        return best, fn[which]


SURFACE_TYPES = (Plane, Sphere, Mesh)


def first_hit(surfaces, origins, directions):
    """The nearest surface along each ray.

    GPU twin: ``surfaces_first_hit`` in ``glsl/surfaces.glsl``.

    Parameters
    ----------
    surfaces : sequence of Plane, Sphere, Mesh
    origins, directions : (M, 3), unit directions

    Returns
    -------
    t : (M,)
        Ray parameter of the hit, ``inf`` where none.
    index : (M,) int
        Which surface (-1 where none).
    normal : (M, 3)
        The geometric normal there (not flipped towards the ray).
    """
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    t = np.full(len(o), np.inf)
    index = np.full(len(o), -1, dtype=np.int64)
    normal = np.zeros((len(o), 3))
    for i, s in enumerate(surfaces):
        ts, ns = s.intersect(o, d)
        closer = ts < t
        t = np.where(closer, ts, t)
        index = np.where(closer, i, index)
        normal = np.where(closer[:, None], ns, normal)
    return t, index, normal


def visibility(surfaces, points, to_light, distance):
    """Slide 38's ``V(x, y)``: 1 where no surface lies between each point and its light, else 0.

    GPU twin: ``surface_visibility`` in ``glsl/surfaces.glsl``.

    Parameters
    ----------
    surfaces : sequence of Plane, Sphere, Mesh
    points, to_light : (M, 3)
        Shadow-ray origins (offset from a surface by :data:`SURFACE_EPS` along its normal) and unit directions.
    distance : (M,)
        To the light (``inf`` for a directional light).

    Returns
    -------
    (M,) float64 of 0 and 1
    """
    if not surfaces:
        return np.ones(len(points))
    t, _, _ = first_hit(surfaces, points, to_light)
    return (t >= np.asarray(distance, dtype=np.float64)).astype(np.float64)
