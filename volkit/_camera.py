"""Pinhole (perspective) and orthographic look-at cameras."""

from __future__ import annotations

import numpy as np

from ._errors import VolkitError, check_positive

__all__ = ["Camera"]


def _vec3(v, name):
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise VolkitError(f"camera {name} must be 3 finite numbers, got {v!r}")
    return a


def check_image_size(width, height):
    """Width and height as positive ints, else a :class:`volkit.VolkitError`.

    Parameters
    ----------
    width, height : numbers

    Returns
    -------
    (int, int)
    """
    try:
        w, h = int(width), int(height)
    except (TypeError, ValueError):
        raise VolkitError(f"image size must be two integers, got {width!r} x {height!r}") from None
    if w != width or h != height or w < 1 or h < 1:
        raise VolkitError(f"image size must be positive integers (width, height >= 1), got {width!r} x {height!r}")
    return w, h


class Camera:
    """A look-at camera producing one ray through the centre of each pixel.

    Parameters
    ----------
    eye : (3,) position of the camera.
    target : (3,) point the camera looks at (projected to the image centre).
    up : (3,) approximate up direction; must not be parallel to ``target - eye``.
    fov : float
        Vertical field of view in degrees (perspective only), 0 < fov < 180.
    projection : "perspective" or "orthographic"
    ortho_height : float
        Height of the view in world units (orthographic only).

    Conventions
    -----------
    Pixel ``(x, y)`` is column ``x`` from the left and row ``y`` from the
    top, so ``image[y, x]``. Its ray passes through the pixel centre at
    normalised device coordinates ``u = 2 (x + 0.5) / W - 1`` and
    ``v = 1 - 2 (y + 0.5) / H``. The GPU renderer uses the same formulas.
    """

    def __init__(self, eye=(0, 0, 4), target=(0, 0, 0), up=(0, 1, 0), fov=40.0, projection="perspective", ortho_height=2.0):
        self.eye = _vec3(eye, "eye")
        self.target = _vec3(target, "target")
        self.up = _vec3(up, "up")
        if projection not in ("perspective", "orthographic"):
            raise VolkitError(f"camera projection must be 'perspective' or 'orthographic', got {projection!r}")
        self.projection = projection
        self.fov = float(fov)
        if projection == "perspective" and not (0 < self.fov < 180):
            raise VolkitError(f"camera fov must be between 0 and 180 degrees, got {fov!r}")
        self.ortho_height = check_positive(ortho_height, "camera ortho_height")
        fwd = self.target - self.eye
        with np.errstate(over="ignore", invalid="ignore"):
            far = not np.isfinite(np.linalg.norm(fwd))
        if far:
            raise VolkitError(f"camera eye {self.eye.tolist()} is too far from the target {self.target.tolist()} "
                              "(their distance overflows); use coordinates of a sensible size")
        if np.linalg.norm(fwd) == 0:
            raise VolkitError("camera eye and target coincide; move the eye away from the target")
        self.forward = fwd / np.linalg.norm(fwd)
        right = np.cross(self.forward, self.up)
        if np.linalg.norm(right) < 1e-9:
            raise VolkitError("camera up is parallel to the viewing direction; choose another up vector")
        self.right = right / np.linalg.norm(right)
        self.true_up = np.cross(self.right, self.forward)

    @classmethod
    def orbit(cls, target=(0, 0, 0), distance=4.0, azimuth=30.0, elevation=20.0, up=(0, 0, 1), **kwargs) -> "Camera":
        """Camera on a sphere around ``target``: azimuth about ``up`` (z), elevation above the x-y plane, in degrees."""
        target = _vec3(target, "target")
        distance = check_positive(distance, "camera distance")
        az, el = np.radians(azimuth), np.radians(elevation)
        offset = distance * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        return cls(eye=target + offset, target=target, up=up, **kwargs)

    def _ndc(self, width, height):
        width, height = check_image_size(width, height)
        u = 2.0 * (np.arange(width) + 0.5) / width - 1.0
        v = 1.0 - 2.0 * (np.arange(height) + 0.5) / height
        return np.meshgrid(u, v)  # (H, W) each

    @property
    def half_extent(self):
        """Half height of the image plane at unit distance (perspective) or in world units (orthographic)."""
        if self.projection == "perspective":
            return np.tan(np.radians(self.fov) / 2)
        return self.ortho_height / 2

    def rays_from_ndc(self, u, v, aspect):
        u, v = np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64)
        hy = self.half_extent
        hx = hy * aspect
        offset = (u * hx)[..., None] * self.right + (v * hy)[..., None] * self.true_up
        if self.projection == "perspective":
            d = self.forward + offset
            d = d / np.linalg.norm(d, axis=-1, keepdims=True)
            o = np.broadcast_to(self.eye, d.shape).copy()
        else:
            o = self.eye + offset
            d = np.broadcast_to(self.forward, o.shape).copy()
        return o, d

    def rays(self, width: int, height: int):
        """Ray origins and unit directions through every pixel centre, each of shape ``(height, width, 3)``."""
        u, v = self._ndc(width, height)
        return self.rays_from_ndc(u, v, width / height)

    def ray(self, x: int, y: int, width: int, height: int):
        """Origin and unit direction of the ray through pixel ``(x, y)`` (column, row from the top)."""
        width, height = check_image_size(width, height)
        if not (0 <= x < width and 0 <= y < height):
            raise VolkitError(f"pixel ({x}, {y}) is outside the {width}x{height} image")
        u = 2.0 * (x + 0.5) / width - 1.0
        v = 1.0 - 2.0 * (y + 0.5) / height
        o, d = self.rays_from_ndc(np.array(u), np.array(v), width / height)
        return o.reshape(3), d.reshape(3)

    def __repr__(self) -> str:
        return f"Camera(eye={self.eye.tolist()}, target={self.target.tolist()}, projection={self.projection!r}, fov={self.fov})"
