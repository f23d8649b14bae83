"""The core data types of a render: :class:`Scene`, :class:`Image`, :class:`RayRecord`.

They sit below every stage and both engines (``docs/ARCHITECTURE.md``): a
scene is a plain value (volume, transfer function, camera, lights, phase),
an image is what either engine returns, a ray record what a trace returns.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

import volkit.post as _post
from ._camera import Camera
from ._errors import VolkitError
from ._lights import LIGHT_TYPES
from ._surfaces import SURFACE_TYPES
from ._transfer import TransferFunction
from ._transfer2d import TransferFunction2D
from ._volume import Volume

__all__ = ["Scene", "Image", "RayRecord"]


@dataclass
class Scene:
    """Everything a render needs besides the stage choices.

    Parameters
    ----------
    volume : Volume
    transfer : TransferFunction or TransferFunction2D
        A 2D function (value x gradient magnitude) is rendered with ``classify="post2d"``.
    camera : Camera
    background : RGB radiance seen where rays leave the volume (default black).
    name : str
    options : dict
        Render defaults from a scene file (width, height, step, ...).
    lights : tuple
        Light sources (:mod:`volkit.light`); none means emission-absorption only.
    phase : callable, optional
        Phase function of lit scenes (default isotropic).
    surfaces : tuple
        Opaque surfaces in the scene (:mod:`volkit.surface`: planes, spheres, meshes); the marcher stops at the
        first one a ray hits and sees its lit radiance behind the medium instead of the background.
    """

    volume: Volume
    transfer: TransferFunction
    camera: Camera
    background: tuple = (0.0, 0.0, 0.0)
    name: str = "scene"
    options: dict = field(default_factory=dict)  # render defaults from a scene file (width, height, step, ...)
    lights: tuple = ()  # volkit.light sources; none means emission-absorption only
    phase: Callable | None = None  # phase function of lit scenes (default isotropic)
    surfaces: tuple = ()  # volkit.surface shapes; the marcher stops at the first hit (slide 36's trace())

    def __post_init__(self):
        if not isinstance(self.volume, Volume):
            raise VolkitError(f"Scene.volume must be a volkit.Volume, got {type(self.volume).__name__}")
        if not isinstance(self.transfer, (TransferFunction, TransferFunction2D)):
            raise VolkitError(f"Scene.transfer must be a volkit.TransferFunction (or TransferFunction2D), got "
                              f"{type(self.transfer).__name__}")
        if not isinstance(self.camera, Camera):
            raise VolkitError(f"Scene.camera must be a volkit.Camera, got {type(self.camera).__name__}")
        bg = np.asarray(self.background, dtype=np.float64)
        if bg.ndim == 0:
            bg = np.full(3, float(bg))
        if bg.shape != (3,) or not np.all(np.isfinite(bg)) or np.any(bg < 0):
            raise VolkitError(f"Scene.background must be an RGB triple of finite values >= 0, got {self.background!r}")
        self.background = tuple(float(c) for c in bg)
        self.lights = tuple(self.lights)
        for lt in self.lights:
            if not isinstance(lt, LIGHT_TYPES):
                raise VolkitError(f"Scene.lights must hold volkit.light lights, got {type(lt).__name__}")
        self.surfaces = tuple(self.surfaces)
        for sf in self.surfaces:
            if not isinstance(sf, SURFACE_TYPES):
                raise VolkitError(f"Scene.surfaces must hold volkit.surface shapes (Plane, Sphere, Mesh), "
                                  f"got {type(sf).__name__}")

    @property
    def lit(self) -> bool:
        """True when lighting has work to do: there are lights and the medium can scatter."""
        return bool(self.lights) and self.transfer.scatters


@dataclass
class Image:
    """A rendered image: linear radiance plus per-pixel transmittance and diagnostics.

    ``value`` is the projected data value per pixel ``(H, W)`` of the projection marchers
    (``march="mip"``, ``"minip"``, ``"average"``, ``"drr"``; :mod:`volkit.project`), None otherwise.
    """

    radiance: np.ndarray  # (H, W, 3) linear
    transmittance: np.ndarray  # (H, W); (H, W, 3) for an RGB extinction (one per channel, volkit.march)
    samples: np.ndarray  # (H, W) samples taken per pixel
    depth: np.ndarray  # (H, W) ray parameter where marching stopped
    post: Callable = _post.default
    info: dict = field(default_factory=dict)
    value: np.ndarray | None = None

    @property
    def display(self) -> np.ndarray:
        """``post(radiance)``: display values in [0, 1]."""
        return self.post(self.radiance)

    @property
    def shape(self):
        return self.radiance.shape[:2]

    def to_uint8(self) -> np.ndarray:
        return _post.to_uint8(self.display)


@dataclass
class RayRecord:
    """Everything that happened along one ray, sample by sample.

    The arrays have one entry per sample ``i``: ``t`` (ray parameter of the
    sample), ``dt`` (interval length), ``position`` (world, (n, 3)),
    ``value`` (reconstructed data value), ``sigma_t``, ``emission`` ((n, 3),
    the volume radiance Lv), ``transmittance`` (T *after* the sample),
    ``contribution`` ((n, 3), ``T_before (1 - b) Lv``) and ``radiance``
    ((n, 3), the sum of contributions so far). ``L`` and ``T`` are the
    final radiance (background included unless terminated) and transmittance.
    """

    t: np.ndarray
    dt: np.ndarray
    position: np.ndarray
    value: np.ndarray
    sigma_t: np.ndarray
    emission: np.ndarray
    transmittance: np.ndarray
    contribution: np.ndarray
    radiance: np.ndarray
    L: np.ndarray
    T: float  # (3,) for an RGB extinction
    origin: np.ndarray
    direction: np.ndarray
    t_enter: float
    t_exit: float
    terminated: bool
    background: np.ndarray
    step: float

    def __len__(self) -> int:
        return len(self.t)

    def table(self) -> dict:
        """Column name -> 1-D array, for CSV export (vectors split into _x/_y/_z or _r/_g/_b)."""
        cols = {"i": np.arange(len(self)), "t": self.t, "dt": self.dt}
        for a, c in enumerate("xyz"):
            cols[f"position_{c}"] = self.position[:, a]
        cols["value"] = self.value
        per_channel = np.ndim(self.sigma_t) == 2  # an RGB extinction: sigma_t and T per channel

        def put(name, arr, split):
            if split:
                for a, c in enumerate("rgb"):
                    cols[f"{name}_{c}"] = arr[:, a]
            else:
                cols[name] = arr

        put("sigma_t", self.sigma_t, per_channel)
        for name in ("emission", "contribution", "radiance"):
            put(name, getattr(self, name), True)
        put("transmittance", self.transmittance, per_channel)
        return cols

    def to_csv(self) -> str:
        cols = self.table()
        lines = [",".join(cols)]
        for i in range(len(self)):
            lines.append(",".join(f"{cols[k][i]:.17g}" if k != "i" else str(cols[k][i]) for k in cols))
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict:
        out = {k: np.asarray(getattr(self, k)).tolist() for k in
               ("t", "dt", "position", "value", "sigma_t", "emission", "transmittance", "contribution", "radiance", "L",
                "origin", "direction", "background")}
        out.update(T=float(self.T) if np.ndim(self.T) == 0 else np.asarray(self.T).tolist(),
                   t_enter=float(self.t_enter), t_exit=float(self.t_exit), terminated=bool(self.terminated),
                   step=float(self.step), samples=len(self))
        return out
