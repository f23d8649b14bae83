"""Indirect volume rendering: isosurfaces (slides 2 and 11).

Instead of rendering the volume as a translucent medium, extract the surface
where the field crosses a value (the *isovalue*) and render that surface:

* **object order / forward mapping**: extract a triangle mesh with marching
  cubes (:func:`extract_isosurface`; Lorensen and Cline, "Marching cubes",
  SIGGRAPH 1987, in the variant of Lewiner et al. 2003 as implemented by
  scikit-image) and rasterize it (:func:`render_mesh`, pyrender through EGL);
* **image order / backward mapping**: cast a ray per pixel, find the first
  crossing of the isovalue between two samples and refine it by bisection
  (:func:`isosurface_hit`), then shade with the field's gradient
  (:func:`raycast_isosurface`, a marcher for :func:`volkit.render`).

The two see the same surface up to their approximations: marching cubes
places vertices by linear interpolation along cell edges, the ray caster
solves ``f(t) = level`` on the reconstructed field.
"""

from __future__ import annotations

import ctypes
import os
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import volkit.march as _march
from ._errors import VolkitError
from ._oblique import require_axis_aligned as _require_axis_aligned
from .registry import MarchSpec

__all__ = ["extract_isosurface", "isosurface_hit", "raycast_isosurface", "Isosurface", "render_mesh", "shade"]


def extract_isosurface(volume, level: float, *, step_size: int = 1):
    """Triangle mesh of the isosurface ``value = level`` in world coordinates.

    Returns a :class:`trimesh.Trimesh` whose vertices are world points
    (spacing and origin applied) and whose normals point towards decreasing
    values. Needs scikit-image and trimesh (``pip install volkit[mesh]``).

    Parameters
    ----------
    volume : Volume (scalar)
    level : float
    step_size : int
        Marching-cubes step in voxels (larger: coarser, faster).

    Returns
    -------
    trimesh.Trimesh
    """
    try:
        from skimage.measure import marching_cubes
        import trimesh
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise VolkitError(f"isosurface extraction needs scikit-image and trimesh ({exc}); pip install 'volkit[mesh]'") from None
    data = volume.data
    if data.ndim != 3:
        raise VolkitError("extract_isosurface needs a scalar volume")
    _require_axis_aligned(volume, "extract_isosurface")
    lo, hi = volume.range
    if not lo < level < hi:
        raise VolkitError(f"isovalue {level!r} is outside the data range ({lo:.4g}, {hi:.4g}); no surface to extract")
    verts, faces, normals, _ = marching_cubes(data, level=float(level), spacing=tuple(volume.spacing), step_size=int(step_size))
    return trimesh.Trimesh(vertices=verts + volume.origin, faces=faces, vertex_normals=normals, process=False)


def isosurface_hit(field, origins, directions, t_enter, t_exit, step, level, *, iterations: int = 40):
    """First crossing of ``value = level`` along each ray, refined by bisection.

    GPU twin: ``glsl/iso_hit.glsl`` (``iso_crossing``: the first sign change between samples, 40 bisections).

    The ray is sampled at ``t_enter + k * step`` (and at ``t_exit``); the first
    pair of consecutive samples on opposite sides of the level brackets the
    hit, and ``iterations`` bisection steps shrink the bracket by ``2**-iterations``.
    A surface crossed twice within one step is missed (the sampling limit).

    Parameters
    ----------
    field : callable
        ``field(points (M, 3)) -> (value, sigma_t, emission)``, the reconstructed and classified scene field;
        only ``value`` is used.
    origins, directions : array_like, shape (N, 3)
        The rays ``origin + t * direction``.
    t_enter, t_exit : array_like, shape (N,)
        Where each ray enters and leaves the volume.
    step : float
        Distance between samples in world units.
    level : float
        The isovalue.
    iterations : int
        Bisection steps after the bracketing pair is found (default 40).

    Returns
    -------
    hit : (N,) bool
    t : (N,) ray parameter of the hit (``t_exit`` where there is none)
    """
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    te = np.asarray(t_enter, dtype=np.float64).reshape(-1)
    tx = np.asarray(t_exit, dtype=np.float64).reshape(-1)
    n = _march.interval_count(te, tx, step)

    def value(t, idx):
        return field(o[idx] + t[:, None] * d[idx])[0] - level

    hit = np.zeros(len(o), dtype=bool)
    t_hit = tx.copy()
    lo_t = np.zeros(len(o))
    hi_t = np.zeros(len(o))
    active = np.flatnonzero(n > 0)
    prev = value(te[active], active) if active.size else np.zeros(0)
    k = 0
    while active.size:
        k += 1
        t = np.minimum(te[active] + k * step, tx[active])
        cur = value(t, active)
        crossed = (np.sign(cur) != np.sign(prev)) | (cur == 0)
        idx = active[crossed]
        hit[idx] = True
        lo_t[idx], hi_t[idx] = np.minimum(te[idx] + (k - 1) * step, tx[idx]), t[crossed]
        keep = ~crossed & (k < n[active])
        active, prev = active[keep], cur[keep]
    idx = np.flatnonzero(hit)
    if idx.size:
        a, b = lo_t[idx], hi_t[idx]
        fa = value(a, idx)
        for _ in range(int(iterations)):
            m = 0.5 * (a + b)
            fm = value(m, idx)
            left = np.sign(fm) == np.sign(fa)
            a, fa = np.where(left, m, a), np.where(left, fm, fa)
            b = np.where(left, b, m)
        t_hit[idx] = 0.5 * (a + b)
    return hit, t_hit


def _field_gradient(field, points, h):
    """Central-difference gradient of the field's value, with spacing ``h`` (six evaluations per point)."""
    g = np.zeros_like(points)
    for a in range(3):
        e = np.zeros(3)
        e[a] = h
        g[:, a] = (field(points + e)[0] - field(points - e)[0]) / (2 * h)
    return g


def shade(normals, view_dirs, color, ambient=0.15, light_dir=None):
    """Two-sided Lambert shading with a headlight (or a fixed ``light_dir``), plus ambient.

    Parameters
    ----------
    normals, view_dirs : (M, 3)
    color : RGB
    ambient : float
    light_dir : 3 floats, optional (default: a headlight)

    Returns
    -------
    (M, 3) linear colour
    """
    n = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    l = -view_dirs if light_dir is None else np.broadcast_to(-np.asarray(light_dir, float) / np.linalg.norm(light_dir), view_dirs.shape)
    lambert = np.abs(np.sum(n * l, axis=1))
    return np.asarray(color, float) * (ambient + (1 - ambient) * lambert)[:, None]


@dataclass(frozen=True)
class Isosurface(MarchSpec):
    """A marcher value that renders the isosurface ``value = level`` opaquely (see :func:`raycast_isosurface`).

    GPU twin: ``glsl/march_isosurface.glsl`` (with the default ``hit``).

    Parameters
    ----------
    level : float
    color : RGB
    ambient : float
    light_dir : 3 floats or None
        None: a headlight (the view direction).
    hit : callable
        The crossing finder, :func:`isosurface_hit` by default.
    gradient_step : float or None
        Span of the central differences (default twice the render's step).
    """

    level: float
    color: tuple = (0.9, 0.85, 0.75)
    ambient: float = 0.15
    light_dir: tuple | None = None
    hit: object = isosurface_hit
    gradient_step: float | None = None
    kind: ClassVar[str] = "isosurface"

    def __post_init__(self):
        object.__setattr__(self, "level", float(self.level))
        object.__setattr__(self, "color", tuple(float(c) for c in self.color))
        object.__setattr__(self, "ambient", float(self.ambient))
        if self.light_dir is not None:
            object.__setattr__(self, "light_dir", tuple(float(c) for c in self.light_dir))

    @property
    def __name__(self) -> str:
        return f"isosurface({self.level:g})"

    @property
    def default_hit(self) -> bool:
        """True when the crossing finder is the library's (the GPU twin implements only that one)."""
        return self.hit is isosurface_hit

    def __call__(self, field, origins, directions, t_enter, t_exit, step, background, *, threshold=0.0, jitter=None,
                 record=False):
        level, color, ambient, light_dir, hit = self.level, self.color, self.ambient, self.light_dir, self.hit
        gradient_step = self.gradient_step
        field = getattr(field, "base", field)  # a lit field: the isosurface needs only values
        o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
        d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        found, t = hit(field, o, d, t_enter, t_exit, step, level)
        found = np.asarray(found, dtype=bool)
        L = np.broadcast_to(np.asarray(background, float), (len(o), 3)).copy()
        idx = np.flatnonzero(found)
        if idx.size:
            p = o[idx] + t[idx, None] * d[idx]
            g = _field_gradient(field, p, gradient_step or 2.0 * step)
            L[idx] = shade(g, d[idx], color, ambient, light_dir)
        T = np.where(found, 0.0, 1.0)
        samples = np.where(found, 1, 0)
        result = _march.MarchResult(L, T, samples, found.copy(), np.where(found, t, np.asarray(t_exit, float).reshape(-1)))
        if record:
            if len(o) != 1:
                raise VolkitError("record=True traces a single ray")
            v, s, e = field(p) if idx.size else (np.zeros(0), np.zeros(0), np.zeros((0, 3)))
            result.record = dict(t=t[idx], dt=np.zeros(idx.size), position=p if idx.size else np.zeros((0, 3)), value=v,
                                 sigma_t=s, emission=L[idx], transmittance=np.zeros(idx.size), contribution=L[idx],
                                 radiance=L[idx])
        return result


def raycast_isosurface(level: float, *, color=(0.9, 0.85, 0.75), ambient=0.15, light_dir=None, hit=isosurface_hit,
                       gradient_step=None) -> Isosurface:
    """A marcher (see :mod:`volkit.march`) that renders the isosurface ``value = level`` opaquely.

    Use as ``volkit.render(scene, w, h, march=raycast_isosurface(0.5))``. Hit
    pixels get ``T = 0`` and a shaded colour, others the background and
    ``T = 1``; ``Image.depth`` holds the hit distance. ``hit`` is the
    crossing finder (:func:`isosurface_hit`, exercise 12). Normals are central
    differences of the reconstructed field over ``gradient_step`` (default
    twice the step, about one voxel at the default step: smaller spans see the
    kinks of trilinear interpolation at cell faces and look noisy).

    Parameters
    ----------
    level : float
        The iso-value.
    color : RGB
        Surface colour.
    ambient : float
        Ambient fraction of the shading.
    light_dir : 3 floats, optional
        Direction the light travels; default a headlight.
    hit : callable
        ``hit(field, origins, directions, t_enter, t_exit, step, level) -> (found, t)``.
    gradient_step : float, optional
        Span of the normals' central differences.

    Returns
    -------
    Isosurface
        A marcher value (the GPU engine reads its fields).
    """
    return Isosurface(level, color, ambient, light_dir, hit, gradient_step)


def _delete_keeping_display(renderer):
    """Delete a pyrender ``OffscreenRenderer`` without terminating the process's EGL display.

    pyrender's EGL platform ends ``delete_context`` with ``eglTerminate``. EGL
    has one display per device and process, shared with every other EGL user
    (the GPU renderer's moderngl context among them), and terminating it
    invalidates their contexts too: their next draw read NaN or could not
    create a texture. Here only pyrender's own context is released and
    destroyed; the display stays initialised, as for the other users.
    """
    platform = getattr(renderer, "_platform", None)
    display, context = getattr(platform, "_egl_display", None), getattr(platform, "_egl_context", None)
    if display is None or context is None:  # not the EGL platform (or already deleted): pyrender's own is safe
        renderer.delete()
        return
    from OpenGL.EGL import EGL_NO_CONTEXT, EGL_NO_SURFACE, eglDestroyContext, eglGetCurrentContext, eglMakeCurrent

    def delete_context():
        current = eglGetCurrentContext()
        if current and ctypes.cast(current, ctypes.c_void_p).value == ctypes.cast(context, ctypes.c_void_p).value:
            eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT)
        eglDestroyContext(display, context)
        platform._egl_context = None
        platform._egl_display = None

    platform.delete_context = delete_context
    renderer.delete()


def render_mesh(mesh, camera, width: int, height: int, *, color=(0.9, 0.85, 0.75), background=(0.0, 0.0, 0.0)):
    """Rasterize a mesh with pyrender through EGL (object order, forward mapping).

    Returns ``(rgb, t)``: linear colours ``(H, W, 3)`` and the distance ``t``
    along each pixel's ray to the surface (``inf`` where nothing was drawn),
    converted from the z-buffer so it compares with ray-cast hit distances.

    Parameters
    ----------
    mesh : trimesh.Trimesh
    camera : Camera
    width, height : int
    color, background : RGB

    Returns
    -------
    rgb : (H, W, 3)
    t : (H, W) distance along each pixel's ray (``inf`` where nothing was drawn)
    """
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    try:
        import pyrender
    except ImportError as exc:  # pragma: no cover
        raise VolkitError(f"mesh rendering needs pyrender ({exc}); pip install 'volkit[mesh]'") from None
    if camera.projection != "perspective":
        raise VolkitError("render_mesh supports perspective cameras")
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = camera.right, camera.true_up, -camera.forward, camera.eye
    scene = pyrender.Scene(bg_color=list(background) + [1.0], ambient_light=[0.15, 0.15, 0.15])
    material = pyrender.MetallicRoughnessMaterial(baseColorFactor=list(color) + [1.0], metallicFactor=0.0, roughnessFactor=1.0,
                                                 doubleSided=True)
    scene.add(pyrender.Mesh.from_trimesh(mesh, material=material, smooth=True))
    znear = 1e-3 * max(np.linalg.norm(camera.eye - camera.target), 1.0)
    scene.add(pyrender.PerspectiveCamera(yfov=np.radians(camera.fov), aspectRatio=width / height, znear=znear, zfar=1e4), pose=pose)
    scene.add(pyrender.DirectionalLight(color=[1.0, 1.0, 1.0], intensity=3.0), pose=pose)
    try:
        renderer = pyrender.OffscreenRenderer(width, height)
    except Exception as exc:  # no EGL context
        raise VolkitError(f"pyrender could not create an offscreen OpenGL context ({exc}); an EGL driver (Mesa) is needed") from None
    try:
        rgb, zbuf = renderer.render(scene)
    finally:
        _delete_keeping_display(renderer)
    _, dirs = camera.rays(width, height)
    cos = dirs @ camera.forward
    t = np.where(zbuf > 0, zbuf / cos, np.inf)
    return rgb.astype(np.float64) / 255.0, t
