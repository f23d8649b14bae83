"""Classification: transfer functions from data values to optical properties."""

from __future__ import annotations

from typing import Callable

import numpy as np

from ._errors import VolkitError

__all__ = ["TransferFunction", "PRESETS", "rgb_extinction_error"]


def rgb_extinction_error(transfer, reason: str) -> VolkitError:
    """The refusal of a stage that cannot carry an RGB extinction: what the medium is, then ``reason`` (the stage, the fix).

    Parameters
    ----------
    transfer : TransferFunction or None
        The transfer function that gives it; None: the classification does (a classifier of one's own).
    reason : str

    Returns
    -------
    VolkitError
    """
    source = ("the classification" if transfer is None
              else f"the transfer function {getattr(transfer, 'name', '?')!r}")
    return VolkitError(f"{source} gives one extinction per RGB channel (sigma_t of shape (n, 3), a tinting medium); "
                       f"{reason}")


def _control_array(x, name: str, n: int, width: int | None) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise VolkitError(f"transfer function {name} must be numeric") from None
    if width is None:
        if arr.shape != (n,):
            raise VolkitError(f"transfer function {name} must have one entry per control point ({n}), got shape {arr.shape}")
    else:
        if arr.ndim == 1 and arr.shape == (n,):
            arr = np.repeat(arr[:, None], width, axis=1)
        if arr.shape != (n, width):
            raise VolkitError(
                f"transfer function {name} must have shape ({n}, {width}) (one RGB triple per control point), got {arr.shape}"
            )
    if not np.all(np.isfinite(arr)):
        raise VolkitError(f"transfer function {name} contains NaN or inf")
    if np.any(arr < 0):
        raise VolkitError(f"transfer function {name} must be >= 0, got a minimum of {arr.min():.6g}")
    return arr


class TransferFunction:
    """Maps data values to optical properties: extinction and emitted radiance.

    ``transfer(values)`` returns ``(sigma_t, emission)``:

    * ``sigma_t`` (shape ``values.shape``): the extinction coefficient in
      **1 / world unit** (not per sample, so the image does not change when
      the step size does); or, for a *coloured* medium that tints what lies
      behind it, one extinction per RGB channel (shape ``values.shape + (3,)``,
      :attr:`rgb_extinction`): the marchers that carry it keep one
      transmittance per channel, every other stage refuses it by name;
    * ``emission`` (shape ``values.shape + (3,)``): the volume radiance ``Lv``
      of the slides (RGB), the radiance a homogeneous slab of this material
      tends to when it becomes optically thick.

    A transfer function is built either from control points, interpolated
    piecewise linearly between them (:meth:`from_points`, the "discrete
    representation" of slide 22), or from an analytic callable
    (``TransferFunction(func)``). Values outside the control points clamp to
    the first or last point.

    Parameters
    ----------
    func : callable
        ``func(values) -> (sigma_t, emission)`` with the shapes above.
    domain : (float, float)
        The value range the function is meant for; used to tabulate it for
        the GPU and to draw it.
    name : str
    albedo : callable, optional
        ``albedo(values) -> (..., 3)`` single-scattering albedo for lit
        scenes. None (default) means a purely emissive-absorbing medium, so
        no scattering work is done.
    """

    def __init__(self, func: Callable, domain=(0.0, 1.0), name: str = "custom", albedo: Callable | None = None):
        if not callable(func):
            raise VolkitError("TransferFunction(func): func must be callable values -> (sigma_t, emission)")
        lo, hi = (float(d) for d in domain)
        if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
            raise VolkitError(f"transfer function domain must be two finite numbers lo < hi, got {domain!r}")
        self._func = func
        self.domain = (lo, hi)
        self.name = name
        self._albedo = albedo
        self.points = None  # control points (values, sigma_t, emission) when built from points
        self._rgb = None  # whether sigma_t is per channel (rgb_extinction), found on first use

    @classmethod
    def from_points(cls, values, sigma_t, emission, name: str = "points", albedo=None) -> "TransferFunction":
        """Piecewise-linear transfer function through control points.

        Parameters
        ----------
        values : (n,) strictly increasing data values, n >= 2
        sigma_t : (n,) or (n, 3) extinction (1/world unit) at each control point, >= 0; (n, 3) gives one
            extinction per RGB channel (a tinting medium, :attr:`rgb_extinction`)
        emission : (n, 3) or (n,) radiance at each control point, >= 0
        albedo : (n, 3) or (n,), optional, in [0, 1]

        Examples
        --------
        >>> tf = TransferFunction.from_points([0, 1], sigma_t=[0, 2], emission=[[0, 0, 0], [1, 0.5, 0]])
        >>> s, e = tf(np.array([0.5]))
        >>> float(s[0]), e[0].tolist()
        (1.0, [0.5, 0.25, 0.0])
        """
        try:
            v = np.asarray(values, dtype=np.float64)
        except (TypeError, ValueError):
            raise VolkitError("transfer function values must be numeric") from None
        if v.ndim != 1 or v.size < 2:
            raise VolkitError(f"transfer function needs at least 2 control values in a 1-D list, got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise VolkitError("transfer function control values contain NaN or inf")
        if np.any(np.diff(v) <= 0):
            k = int(np.argmax(np.diff(v) <= 0))
            raise VolkitError(
                f"transfer function control values must be strictly increasing; value[{k}]={v[k]:g} "
                f">= value[{k + 1}]={v[k + 1]:g}: sort them (and merge duplicates)"
            )
        n = v.size
        s = _control_array(sigma_t, "sigma_t", n, 3 if np.ndim(sigma_t) == 2 else None)
        e = _control_array(emission, "emission", n, 3)
        a = None
        if albedo is not None:
            a = _control_array(albedo, "albedo", n, 3)
            if np.any(a > 1):
                raise VolkitError("transfer function albedo must lie in [0, 1] (a scattering probability)")

        def func(x):
            x = np.asarray(x, dtype=np.float64)
            sig = np.interp(x, v, s) if s.ndim == 1 else np.stack([np.interp(x, v, s[:, c]) for c in range(3)], axis=-1)
            emi = np.stack([np.interp(x, v, e[:, c]) for c in range(3)], axis=-1)
            return sig, emi

        alb = None if a is None else (lambda x: np.stack([np.interp(np.asarray(x, float), v, a[:, c]) for c in range(3)], -1))
        tf = cls(func, domain=(v[0], v[-1]), name=name, albedo=alb)
        tf.points = (v, s, e)
        return tf

    @classmethod
    def labels(cls, emission, sigma_t, name: str = "labels", edge: float = 0.01) -> "TransferFunction":
        """One colour and extinction per label of a segmentation volume (integer labels ``0 .. K - 1``).

        A plateau per label, ``[k - 1/2 + edge, k + 1/2 - edge]``, joined by ramps of width ``2 edge``
        at the half-integers, so every integer value reads its label's entry exactly, on the CPU and
        through the GPU's 256-entry table (two texels inside each plateau for ``K <= 124``). Render a
        label volume with ``reconstruct="nearest"``: trilinear interpolation between labels 1 and 3
        passes through label 2's value.

        Parameters
        ----------
        emission : (K, 3) radiance of each label
        sigma_t : (K,) extinction of each label (0 hides it, e.g. the background label 0)
        name : str
        edge : float
            Half width of the ramps between plateaus, in (0, 0.25].

        Returns
        -------
        TransferFunction
            On the domain ``[-1/2, K - 1/2]``.

        Examples
        --------
        >>> tf = TransferFunction.labels([[0, 0, 0], [1, 0, 0], [0, 0, 1]], [0.0, 2.0, 5.0])
        >>> s, e = tf(np.array([0.0, 1.0, 2.0]))
        >>> s.tolist(), e[2].tolist()
        ([0.0, 2.0, 5.0], [0.0, 0.0, 1.0])
        """
        e = np.asarray(emission, dtype=np.float64)
        s = np.asarray(sigma_t, dtype=np.float64)
        if e.ndim != 2 or e.shape[1] != 3 or s.shape != (len(e),) or len(e) < 1:
            raise VolkitError(f"labels: emission must be (K, 3) and sigma_t (K,) for the same K labels, got shapes "
                              f"{e.shape} and {s.shape}")
        if not 0 < float(edge) <= 0.25:
            raise VolkitError(f"labels: edge must lie in (0, 0.25] (half the width of the ramp between labels), got {edge!r}")
        k = np.arange(len(e), dtype=np.float64)
        lo, hi = k - 0.5 + edge, k + 0.5 - edge
        lo[0], hi[-1] = -0.5, len(e) - 0.5
        values = np.stack([lo, hi], axis=1).reshape(-1)
        return cls.from_points(values, np.repeat(s, 2), np.repeat(e, 2, axis=0), name=name)

    @classmethod
    def preset(cls, name: str, domain=(0.0, 1.0), density: float = 1.0, albedo=None) -> "TransferFunction":
        """A named transfer function, rescaled to ``domain`` with ``sigma_t`` multiplied by ``density``.

        Valid names are the keys of :data:`PRESETS`; an unknown name raises an
        error that lists them. ``albedo`` (a number or RGB triple in [0, 1])
        makes the medium scatter light with that constant albedo.
        """
        try:
            pts = PRESETS[name]
        except KeyError:
            raise VolkitError(f"unknown transfer-function preset {name!r}; valid presets: {', '.join(sorted(PRESETS))}") from None
        lo, hi = (float(d) for d in domain)
        if not hi > lo:
            raise VolkitError(f"preset domain must satisfy lo < hi, got {domain!r}")
        density = float(density)
        if not (np.isfinite(density) and density >= 0):
            raise VolkitError(f"preset density must be a finite number >= 0, got {density!r}")
        v = lo + (hi - lo) * np.asarray(pts["x"], dtype=float)
        alb = None
        if albedo is not None:
            a = np.broadcast_to(np.asarray(albedo, dtype=float), (3,))
            alb = np.repeat(a[None], len(v), axis=0)
        return cls.from_points(v, density * np.asarray(pts["sigma_t"], float), pts["emission"], name=name, albedo=alb)

    def __call__(self, values):
        values = np.asarray(values, dtype=np.float64)
        sig, emi = self._func(values)
        sig, emi = np.asarray(sig, dtype=np.float64), np.asarray(emi, dtype=np.float64)
        if self.points is None:  # an analytic function: check what it returned
            self._check_output(values, sig, emi)
        return sig, emi

    def _check_output(self, values, sig, emi):
        if sig.shape not in (values.shape, values.shape + (3,)) or emi.shape != values.shape + (3,):
            raise VolkitError(
                f"transfer function {self.name!r} returned shapes sigma_t {sig.shape}, emission {emi.shape} for values "
                f"of shape {values.shape}; expected {values.shape} (or {values.shape + (3,)}, one extinction per RGB "
                f"channel) and {values.shape + (3,)}"
            )
        if not (np.all(np.isfinite(sig)) and np.all(np.isfinite(emi))):
            raise VolkitError(f"transfer function {self.name!r} returned NaN or inf; it must be finite for every value")
        if sig.size and (sig.min() < 0 or emi.min() < 0):
            raise VolkitError(
                f"transfer function {self.name!r} returned negative sigma_t or emission (min {min(sig.min(), emi.min()):.3g}); "
                "extinction and radiance are >= 0: clip them (np.maximum(x, 0))"
            )

    @property
    def rgb_extinction(self) -> bool:
        """True when ``sigma_t`` has one value per RGB channel (a coloured medium that tints what lies behind it).

        Control points: the shape of their ``sigma_t``; an analytic function: the shape it returns at the domain's
        ends (evaluated once).
        """
        if self._rgb is None:
            if self.points is not None:
                self._rgb = self.points[1].ndim == 2
            else:
                self._rgb = self(np.asarray(self.domain))[0].ndim == 2
        return self._rgb

    @property
    def scatters(self) -> bool:
        """True when the medium has a (possibly) non-zero albedo, i.e. lighting must be computed."""
        return self._albedo is not None

    def albedo(self, values) -> np.ndarray:
        values = np.asarray(values, dtype=np.float64)
        if self._albedo is None:
            return np.zeros(values.shape + (3,))
        return np.asarray(self._albedo(values), dtype=np.float64)

    @property
    def is_linear(self) -> bool:
        """True when sigma_t and emission are affine in the value over the domain (two control points)."""
        return self.points is not None and self.points[0].size == 2

    def table(self, n: int = 256) -> np.ndarray:
        """Sample the function at ``n`` evenly spaced values over ``domain``.

        Returns an ``(n, 4)`` float64 array of ``(sigma_t, r, g, b)``: the 1-D
        texture the GPU renderer uploads. Sampling it with linear filtering
        at texel centres reproduces :meth:`tabulate` ``(n)`` exactly. With an
        RGB extinction (:attr:`rgb_extinction`) it is ``(n, 6)``:
        ``(sigma_r, sigma_g, sigma_b, r, g, b)``, the extinction first as always.
        """
        if int(n) < 2:
            raise VolkitError(f"table size must be >= 2, got {n}")
        x = np.linspace(self.domain[0], self.domain[1], int(n))
        s, e = self(x)
        return np.column_stack([s, e])

    def tabulate(self, n: int = 256) -> "TransferFunction":
        """The piecewise-linear function through ``n`` evenly spaced samples of this one.

        This is what a GPU lookup table computes; use it on the CPU to compare
        the two renderers sample for sample. A scattering albedo is tabulated
        the same way.
        """
        t = self.table(n)
        x = np.linspace(self.domain[0], self.domain[1], int(n))
        albedo = self.albedo(x) if self.scatters else None
        sigma = t[:, :3] if t.shape[1] == 6 else t[:, 0]  # the RGB extinction's three columns
        return TransferFunction.from_points(x, sigma, t[:, -3:], name=f"{self.name}[{int(n)}]", albedo=albedo)

    def __repr__(self) -> str:
        return f"TransferFunction(name={self.name!r}, domain={self.domain})"


# Presets on the normalised domain [0, 1]; ``preset`` rescales them.
PRESETS = {
    # Linear ramp: density and grey radiance proportional to the value.
    "ramp": {"x": [0.0, 1.0], "sigma_t": [0.0, 1.0], "emission": [[0, 0, 0], [1, 1, 1]]},
    # Constant grey medium wherever the value is non-zero would be a step; this is
    # the "uniform" medium used by closed-form tests: the same everywhere.
    "uniform": {"x": [0.0, 1.0], "sigma_t": [1.0, 1.0], "emission": [[1, 1, 1], [1, 1, 1]]},
    # Hot smoke: dark red at low values to bright yellow-white at high values.
    "fire": {
        "x": [0.0, 0.15, 0.4, 0.7, 1.0],
        "sigma_t": [0.0, 0.3, 1.0, 2.0, 3.0],
        "emission": [[0, 0, 0], [0.4, 0.02, 0.0], [1.0, 0.3, 0.02], [1.0, 0.75, 0.2], [1.0, 1.0, 0.85]],
    },
    # CT-like: transparent air and soft tissue, faint reddish tissue, opaque white bone.
    "ct_bone": {
        "x": [0.0, 0.3, 0.45, 0.6, 0.75, 1.0],
        "sigma_t": [0.0, 0.0, 0.15, 0.05, 4.0, 8.0],
        "emission": [[0, 0, 0], [0, 0, 0], [0.9, 0.45, 0.35], [0.9, 0.5, 0.4], [1.0, 0.97, 0.9], [1, 1, 1]],
    },
    # A thin shell around the middle value: an "iso-surface like" band.
    "band": {
        "x": [0.0, 0.45, 0.5, 0.55, 1.0],
        "sigma_t": [0.0, 0.0, 6.0, 0.0, 0.0],
        "emission": [[0, 0, 0], [0.2, 0.5, 1.0], [0.3, 0.7, 1.0], [0.2, 0.5, 1.0], [0, 0, 0]],
    },
    # Cool-to-warm colour ramp with density growing with the value.
    "coolwarm": {
        "x": [0.0, 0.5, 1.0],
        "sigma_t": [0.0, 0.5, 2.0],
        "emission": [[0.23, 0.3, 0.75], [0.87, 0.87, 0.87], [0.7, 0.02, 0.15]],
    },
}
