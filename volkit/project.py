"""Intensity projections and the X-ray radiograph: marchers that project the data value, not light.

The first renderings a clinician asks for. Each ray takes the samples of
every marcher (:mod:`volkit.march`: the midpoints of the intervals
``e_k = min(t_enter + (k - u) step, t_exit)``, jitter ``u`` included) and
reduces the *reconstructed data value* ``f`` along them:

``mip``      maximum intensity projection, ``max_k f(x_k)``;
``minip``    minimum intensity projection, ``min_k f(x_k)``;
``average``  average intensity, ``sum_k f(x_k) dt_k / (t_exit - t_enter)``: the
             midpoint rule of the line integral divided by the chord length;
``drr``      digitally reconstructed radiograph: the line integral
             ``p = sum_k f(x_k) dt_k`` (what :func:`volkit.acquire.ct.radon`
             measures) and the X-ray image ``exp(-mu_scale p)`` (Beer-Lambert,
             the volume holds attenuation coefficients, e.g.
             :func:`volkit.acquire.ct.shepp_logan` in 1/cm).

The projected value of each pixel is ``Image.value`` (``MarchResult.value``);
the transfer function's optics play no part (``sigma_t`` and the lights are
ignored). The *colour* of a pixel:

* ``mip``, ``minip``, ``average``: grey through a window, ``clip((f - lo) / (hi
  - lo), 0, 1)`` in every channel, with ``window=(lo, hi)`` in data units
  (default: the volume's value range); transmittance 1 (nothing is absorbed);
* ``drr``: the transmitted intensity of a unit X-ray source behind the volume,
  ``T = exp(-mu_scale p)`` in every channel where the ray meets the volume, and
  ``transmittance = T``.

A ray that misses the volume (or is clipped away) has value 0 (``drr``:
transmittance 1), takes no samples and shows the background, as with every
marcher (render a radiograph on a white background so its edge does not show).
``threshold`` is ignored: a projection never terminates early.

Error: the sample maximum of ``mip`` lies below the true maximum of the
reconstructed field by at most ``|f''| step^2 / 8`` (the peak is within half a
step of a sample); ``average`` and ``drr`` are the midpoint rule, second order
in the step (exact for a field linear along the ray).

References
----------
J. W. Wallis, T. R. Miller, C. A. Lerner, E. C. Kleerup, "Three-dimensional display in nuclear medicine",
IEEE Trans. Med. Imaging 8(4), 1989 (maximum intensity projection).
G. W. Sherouse, K. Novins, E. L. Chaney, "Computation of digitally reconstructed radiographs for use in
radiotherapy treatment design", Int. J. Radiat. Oncol. Biol. Phys. 18(3), 1990.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

import volkit.march as _march
from ._errors import VolkitError, check_positive
from .registry import MarchSpec

__all__ = ["Projection", "MaximumIntensity", "MinimumIntensity", "AverageIntensity", "Radiograph",
           "mip", "minip", "average", "drr", "project"]

_BLOCK = 32  # intervals evaluated together per vectorized block


def _values(field):
    """``points -> value`` of a (possibly lit or shaded) classified field: the lights play no part."""
    base = getattr(field, "base", None)
    if getattr(field, "needs_direction", False) and callable(base):
        field = base
    return lambda points: np.asarray(field(points)[0], dtype=np.float64)


@dataclass(frozen=True)
class Projection(MarchSpec):
    """Base of the projections: the shared sample loop (:func:`project`) and the window.

    Parameters
    ----------
    window : (lo, hi) or None
        Data values shown black and white (``mip``, ``minip``, ``average``); None: the
        volume's value range, bound by the render (:meth:`bind`).
    """

    window: tuple | None = None
    reduce: ClassVar[str] = ""
    composites: ClassVar[bool] = False  # a projected value, not L + T * background: no surfaces behind it

    def __post_init__(self):
        if self.window is not None:
            w = np.asarray(self.window, dtype=np.float64)
            if w.shape != (2,) or not np.all(np.isfinite(w)) or not w[1] > w[0]:
                raise VolkitError(f"{self.kind}: window must be (lo, hi) data values with lo < hi, got {self.window!r}")
            object.__setattr__(self, "window", (float(w[0]), float(w[1])))

    def _label(self) -> dict:
        return {} if self.window is None else {"window": self.window}

    def bind(self, scene):
        """This projection with its window filled in from ``scene`` (the volume's value range where None).

        Parameters
        ----------
        scene : volkit.Scene

        Returns
        -------
        Projection
        """
        if self.window is not None:
            return self
        lo, hi = scene.volume.range
        return replace(self, window=(float(lo), float(hi) if hi > lo else float(lo) + 1.0))

    def colour(self, value, hit, background):
        """Radiance ``(N, 3)`` and transmittance ``(N,)`` of projected values (module notes).

        Parameters
        ----------
        value : (N,) projected values
        hit : (N,) bool, rays that took samples
        background : (3,) RGB

        Returns
        -------
        radiance : (N, 3)
        transmittance : (N,)
        """
        lo, hi = self.window if self.window is not None else (0.0, 1.0)
        grey = np.clip((value - lo) / (hi - lo), 0.0, 1.0)
        radiance = np.where(hit[:, None], grey[:, None], np.asarray(background)[None, :]) * np.ones(3)
        return radiance, np.ones(len(value))

    def __call__(self, field, origins, directions, t_enter, t_exit, step, background, *,
                 threshold=_march.DEFAULT_THRESHOLD, jitter=None, record=False):
        """March the rays and project (the marcher signature, :mod:`volkit.march`).

        Parameters
        ----------
        field, origins, directions, t_enter, t_exit, step, background
            The marcher signature: the classified field, ``(N, 3)`` rays, ``(N,)`` chord ends,
            the sample distance and the RGB background.
        threshold : float
            Ignored (a projection does not terminate early).
        jitter : (N,) offsets in [0, 1), optional
        record : bool
            Keep every sample of a single ray.

        Returns
        -------
        MarchResult
            With ``value`` the projected value of each ray.
        """
        return project(self, field, origins, directions, t_enter, t_exit, step, background, jitter=jitter, record=record)


@dataclass(frozen=True)
class MaximumIntensity(Projection):
    """Maximum intensity projection: the largest reconstructed value at the ray's samples.

    GPU twin: ``glsl/march_mip.glsl``.

    Parameters
    ----------
    window : (lo, hi) or None
        See :class:`Projection`.
    """

    kind: ClassVar[str] = "mip"
    reduce: ClassVar[str] = "max"


@dataclass(frozen=True)
class MinimumIntensity(Projection):
    """Minimum intensity projection: the smallest reconstructed value at the ray's samples (airways, vessels in contrast).

    GPU twin: ``glsl/march_minip.glsl``.

    Parameters
    ----------
    window : (lo, hi) or None
        See :class:`Projection`.
    """

    kind: ClassVar[str] = "minip"
    reduce: ClassVar[str] = "min"


@dataclass(frozen=True)
class AverageIntensity(Projection):
    """Average intensity projection: the midpoint rule of the line integral divided by the chord length.

    GPU twin: ``glsl/march_average.glsl``.

    Parameters
    ----------
    window : (lo, hi) or None
        See :class:`Projection`.
    """

    kind: ClassVar[str] = "average"
    reduce: ClassVar[str] = "mean"


@dataclass(frozen=True)
class Radiograph(Projection):
    """Digitally reconstructed radiograph: the line integral ``p`` of the data and the X-ray image ``exp(-mu_scale p)``.

    GPU twin: ``glsl/march_drr.glsl``.

    Parameters
    ----------
    mu_scale : float
        Attenuation per unit data value and world length (1 for a volume of attenuation
        coefficients in 1 / world unit).
    window : ignored (the radiograph's grey is its transmitted intensity).
    """

    mu_scale: float = 1.0
    kind: ClassVar[str] = "drr"
    reduce: ClassVar[str] = "sum"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "mu_scale", check_positive(self.mu_scale, "mu_scale",
                                                            "the attenuation per unit data value, e.g. 1.0"))

    def _label(self) -> dict:
        return {} if self.mu_scale == 1.0 else {"mu_scale": self.mu_scale}

    def bind(self, scene):
        """The radiograph needs no window: itself.

        Parameters
        ----------
        scene : volkit.Scene

        Returns
        -------
        Radiograph
        """
        return self

    def colour(self, value, hit, background):
        """``T = exp(-mu_scale p)`` as grey radiance and as the transmittance (module notes).

        Parameters
        ----------
        value : (N,) line integrals
        hit : (N,) bool, rays that took samples (a miss has ``p = 0``, so ``T = 1``)
        background : (3,) RGB, shown where a ray misses (as with every marcher)

        Returns
        -------
        radiance : (N, 3)
        transmittance : (N,)
        """
        T = np.exp(-self.mu_scale * value)
        return np.where(hit[:, None], T[:, None], np.asarray(background)[None, :]) * np.ones(3), T


def project(spec, field, origins, directions, t_enter, t_exit, step, background, *, jitter=None, record=False):
    """The projections' shared loop: the values at the interval midpoints of :mod:`volkit.march`, reduced per ray.

    GPU twin: ``glsl/projection_loop.glsl`` (with the method's hooks, ``march_mip.glsl``, ...).

    Parameters
    ----------
    spec : Projection
        Says how to reduce (``spec.reduce``: ``"max"``, ``"min"``, ``"mean"`` or ``"sum"``) and to colour.
    field, origins, directions, t_enter, t_exit, step, background
        The marcher signature (:mod:`volkit.march`).
    jitter : (N,) offsets in [0, 1), optional
    record : bool
        Keep every sample of a single ray (``MarchResult.record``; ``sigma_t``, emission and
        contributions are 0, ``transmittance`` 1).

    Returns
    -------
    MarchResult
        ``value`` (N,) the projected values, ``radiance`` and ``transmittance`` their colour
        (``spec.colour``), ``samples`` per ray, ``depth`` = ``t_exit`` (``t_enter`` for a miss).
    """
    o, d, te, tx, step, bg, _, u = _march._check_common(origins, directions, t_enter, t_exit, step, background, 0.0, jitter)
    if record and len(o) != 1:
        raise VolkitError("record=True traces a single ray; pass one origin and direction")
    values = _values(field)
    n = _march.interval_count(te, tx, step, u)
    start_value = {"max": -np.inf, "min": np.inf}.get(spec.reduce, 0.0)
    acc = np.full(len(o), start_value)
    rec = {"t": [], "dt": [], "position": [], "value": []}
    active = np.flatnonzero(n > 0)
    k0 = 0
    while active.size:
        k = k0 + np.arange(_BLOCK, dtype=np.float64)[None, :]
        ta, xa, ua = te[active, None], tx[active, None], u[active, None]
        start = np.minimum(ta + np.maximum(k - ua, 0.0) * step, xa)
        end = np.where((k + 1.0) == n[active, None], xa, np.minimum(ta + (k + 1.0 - ua) * step, xa))
        valid = k < n[active, None]
        mid = 0.5 * (start + end)  # the midpoints of volkit.march.interval_edges, to the last bit
        pts = o[active, None, :] + mid[..., None] * d[active, None, :]
        v = values(pts.reshape(-1, 3)).reshape(mid.shape)
        dt = np.where(valid, end - start, 0.0)
        if spec.reduce == "max":
            acc[active] = np.maximum(acc[active], np.where(valid, v, -np.inf).max(axis=1))
        elif spec.reduce == "min":
            acc[active] = np.minimum(acc[active], np.where(valid, v, np.inf).min(axis=1))
        else:
            acc[active] += np.sum(np.where(valid, v, 0.0) * dt, axis=1)
        if record:
            sel = valid[0]
            for key, arr in (("t", mid[0]), ("dt", dt[0]), ("position", pts[0]), ("value", v[0])):
                rec[key].append(arr[sel])
        k0 += _BLOCK
        active = active[k0 < n[active]]
    hit = n > 0
    value = np.where(hit, acc, 0.0)
    if spec.reduce == "mean":
        value = np.where(hit, value / np.where(hit, tx - te, 1.0), 0.0)
    radiance, T = spec.colour(value, hit, bg)
    result = _march.MarchResult(radiance, T, n.copy(), np.zeros(len(o), dtype=bool), np.where(hit, tx, te), value=value)
    if record:
        r = {key: np.concatenate(parts) if parts else np.zeros((0,)) for key, parts in rec.items()}
        r["position"] = r["position"].reshape(-1, 3)
        m = len(r["t"])
        r.update(sigma_t=np.zeros(m), emission=np.zeros((m, 3)), transmittance=np.ones(m), contribution=np.zeros((m, 3)),
                 radiance=np.zeros((m, 3)))
        result.record = r
    return result


#: The registry's plain projections (``march="mip"``, ...): default instances, window bound per render.
mip = MaximumIntensity()
minip = MinimumIntensity()
average = AverageIntensity()
drr = Radiograph()
