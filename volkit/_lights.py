"""Light sources, the data a lit scene carries (slides 32, 38-39); the lighting stage is :mod:`volkit.light`.

Each class has ``kind``, its name in :mod:`volkit.registry` and in scene files
(``[[lights]] type = "point"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ._errors import VolkitError

__all__ = ["PointLight", "DirectionalLight", "AmbientLight", "LIGHT_TYPES"]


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
    kind: ClassVar[str] = "point"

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
    kind: ClassVar[str] = "directional"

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
    kind: ClassVar[str] = "ambient"

    def __post_init__(self):
        self.radiance = _rgb(self.radiance, "AmbientLight radiance")


#: The light classes (what :class:`volkit.Scene` accepts in ``lights``).
LIGHT_TYPES = (PointLight, DirectionalLight, AmbientLight)
