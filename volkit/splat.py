"""Object-order direct volume rendering: splatting (slide 11, "object-based vs image-based").

Ray marching is *image order* (backward mapping): for each pixel, walk into
the volume. Splatting is *object order* (forward mapping): for each voxel,
project it onto the image and spread ("splat") its contribution over the
pixels its footprint covers (L. Westover, "Footprint evaluation for volume
rendering", SIGGRAPH 1990).

This implementation uses Westover's *sheet buffers*: the voxels are taken
slice by slice along the grid axis most parallel to the viewing direction,
front to back. The voxels of one slice are splatted into a sheet (opacity and
opacity-weighted radiance, with a Gaussian footprint of the voxel's projected
size), and each sheet is composited under the image so far::

    L += T * C_sheet ;  T *= 1 - alpha_sheet

A voxel's opacity is ``1 - exp(-sigma_t * l)`` for the length ``l`` of its
slab along the ray (half a slab for the first and last slice, whose nodes lie
on the box faces, so a constant box comes out exactly as Beer's law). The
footprint's standard deviation is 0.7 projected voxel spacings: the sum of
the footprints of a regular sheet then ripples by about ``2 exp(-2 pi^2 0.7^2)
= 1.3e-4`` per axis (Poisson summation), and larger footprints blur more.
"""

from __future__ import annotations

import time

import numpy as np

import volkit.post as _post
import volkit.registry as registry
from ._camera import check_image_size
from ._errors import VolkitError
from ._oblique import require_axis_aligned as _require_axis_aligned
from ._scene import Image, Scene
from ._transfer import rgb_extinction_error
from .classify import classified_volume

__all__ = ["render", "project", "sheets"]

FOOTPRINT_SIGMA = 0.7  # in projected voxel spacings


def project(camera, points, width, height):
    """Pixel coordinates ``(x, y)`` (column, row from the top, pixel centres at integers) and depth of world points.

    Parameters
    ----------
    camera : Camera
    points : (M, 3) world points
    width, height : int

    Returns
    -------
    x, y : (M,) pixel coordinates
    z : (M,) depth along the view axis
    """
    p = np.asarray(points, dtype=np.float64) - camera.eye
    z = p @ camera.forward
    aspect = width / height
    hy = camera.half_extent
    if camera.projection == "perspective":
        u = (p @ camera.right) / z / (hy * aspect)
        v = (p @ camera.true_up) / z / hy
    else:
        u = (p @ camera.right) / (hy * aspect)
        v = (p @ camera.true_up) / hy
    x = (u + 1.0) * 0.5 * width - 0.5
    y = (1.0 - v) * 0.5 * height - 0.5
    return x, y, z


def sheets(scene, width, height, footprint=FOOTPRINT_SIGMA):
    """The splats of ``scene``, one sheet at a time, front to back (the object-order half shared by both backends).

    Yields ``(x, y, s, r, alpha, rgb)`` per sheet with at least one visible voxel of extinction > 0:
    projected centres (pixels, rows from the top), footprint standard deviations ``s`` (pixels), the
    sheet's window half-width ``r`` (pixels, ``ceil(4 max s)``), opacities and colours.

    Parameters
    ----------
    scene : Scene
    width, height : int
    footprint : float
        Footprint standard deviation in projected voxel spacings.

    Yields
    ------
    x, y, s, r, alpha, rgb
        One sheet's splats, as described above.
    """
    cam, vol = scene.camera, scene.volume
    optical = classified_volume(vol, scene.transfer).data  # (nx, ny, nz, 4): sigma_t, r, g, b
    axis = int(np.argmax(np.abs(cam.forward)))
    order = np.arange(vol.shape[axis])
    if cam.forward[axis] < 0:
        order = order[::-1]  # front to back
    pts_all = vol.grid_points()
    for k in order:
        sl = [slice(None)] * 3
        sl[axis] = k
        sl = tuple(sl)
        sig = optical[sl][..., 0].ravel()
        keep = sig > 0
        if not keep.any():
            continue
        pts = pts_all[sl].reshape(-1, 3)[keep]
        sig, rgb = sig[keep], optical[sl][..., 1:4].reshape(-1, 3)[keep]
        x, y, z = project(cam, pts, width, height)
        front = z > 0
        pts, sig, rgb, x, y, z = pts[front], sig[front], rgb[front], x[front], y[front], z[front]
        if not len(x):
            continue
        if cam.projection == "perspective":
            d = (pts - cam.eye) / np.linalg.norm(pts - cam.eye, axis=1, keepdims=True)
        else:
            d = np.broadcast_to(cam.forward, pts.shape)
        thickness = vol.spacing[axis] * (0.5 if k in (0, vol.shape[axis] - 1) else 1.0)
        length = thickness / np.maximum(np.abs(d[:, axis]), 1e-6)
        alpha = 1.0 - np.exp(-sig * length)
        # footprint size: the projected spacing of the two in-slice axes (pixels)
        other = [a for a in range(3) if a != axis]
        scale = (height / 2) / cam.half_extent / (z if cam.projection == "perspective" else 1.0)
        s_pix = np.maximum(vol.spacing[other].max() * scale, 1e-3)
        s = footprint * np.broadcast_to(s_pix, x.shape)
        r = int(np.ceil(4 * s.max()))  # window +-4 sigma: the truncated mass is below 1.3e-4
        yield x, y, s, r, alpha, rgb


def _check(scene, width, height):
    if not isinstance(scene, Scene):
        raise VolkitError(f"splat.render expects a volkit.Scene, got {type(scene).__name__}")
    if scene.lit:
        raise VolkitError("splat.render does emission-absorption only; render lit scenes with volkit.render")
    if scene.surfaces:
        raise VolkitError("splat.render splats the medium alone and does not see Scene.surfaces; render a scene with "
                          "surfaces with volkit.render")
    _require_axis_aligned(scene.volume, "splatting (volkit.splat)")
    return check_image_size(width, height)


def render(scene, width=128, height=128, *, footprint=FOOTPRINT_SIGMA, backend="cpu"):
    """Splat the pre-classified voxels of ``scene`` into an image (see the module notes).

    GPU twin: ``volkit.gpu.splat`` with ``glsl/splat_vert.glsl``, ``splat_frag.glsl`` and ``splat_under.glsl``.

    Returns a :class:`volkit.Image`; ``info["splats"]`` counts the voxels splatted
    (empty voxels, sigma_t = 0, are skipped: object order visits only matter).
    Lights are not supported (emission-absorption only). ``backend="gpu"``
    evaluates the footprints and composites the sheets in OpenGL (instanced
    quads, additive blending into a float sheet buffer, then the front-to-back
    "under" blend), the twin of this numpy loop (:func:`volkit.gpu.splat`).

    Parameters
    ----------
    scene : Scene (unlit, axis-aligned)
    width, height : int
    footprint : float
        Footprint standard deviation in projected voxel spacings.
    backend : "cpu" or "gpu"

    Returns
    -------
    Image
    """
    if isinstance(scene, Scene) and scene.volume.channels == 1 and getattr(scene.transfer, "rgb_extinction", False):
        raise rgb_extinction_error(scene.transfer, "splatting composites one opacity per splat: render it with "
                                   "volkit.render(march='front_to_back') or give it a scalar sigma_t")
    if backend == "gpu":  # the GPU engine, by name: a stage module imports no engine
        return registry.engine("gpu").splat(scene, width, height, footprint=footprint)
    if backend != "cpu":
        raise VolkitError(f"unknown backend {backend!r}; choose 'cpu' or 'gpu'")
    width, height = _check(scene, width, height)
    t0 = time.perf_counter()
    L = np.zeros((height, width, 3))
    T = np.ones((height, width))
    splats = 0
    norm = 1.0 / (2 * np.pi * footprint * footprint)  # s_pix^2 / (2 pi s^2): the footprint integrates to one voxel
    for x, y, s, r, alpha, rgb in sheets(scene, width, height, footprint):
        sheet_a = np.zeros((height, width))
        sheet_c = np.zeros((height, width, 3))
        xi, yi = np.floor(x + 0.5).astype(np.int64), np.floor(y + 0.5).astype(np.int64)  # as the GPU rounds
        for dy in range(-r, r + 1):
            for dx in range(-r, r + 1):
                px, py = xi + dx, yi + dy
                ok = (px >= 0) & (px < width) & (py >= 0) & (py < height)
                if not ok.any():
                    continue
                w = np.exp(-((px - x) ** 2 + (py - y) ** 2) / (2 * s * s)) * norm
                w, a = w[ok], alpha[ok]
                np.add.at(sheet_a, (py[ok], px[ok]), w * a)
                np.add.at(sheet_c, (py[ok], px[ok]), (w * a)[:, None] * rgb[ok])
        splats += len(x)
        sheet_a = np.minimum(sheet_a, 1.0)
        L += T[..., None] * sheet_c
        T *= 1.0 - sheet_a
    L += T[..., None] * np.asarray(scene.background)
    zeros = np.zeros((height, width))
    axis = int(np.argmax(np.abs(scene.camera.forward)))
    info = dict(backend="cpu-splatting", seconds=time.perf_counter() - t0, splats=splats, axis=axis)
    return Image(L, T, zeros.astype(np.int64), zeros, post=_post.default, info=info)
