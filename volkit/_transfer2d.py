"""Two-dimensional transfer functions: optical properties from the data value and the gradient magnitude.

A 1D transfer function classifies a sample by its value alone, so every point whose value is ``v`` looks
the same: the boundary between two materials A and C passes through every value between them, among
them the value of a third material B, and lights up in B's colour wherever it does. Kniss, Kindlmann and
Hansen classify by the pair (value, ``|grad f|``) instead: inside a material the gradient is small, across
a boundary it is large, so a widget over small gradient magnitudes picks the material B and leaves the
A-C boundary dark (Levoy 1988 already weighted opacity by the gradient magnitude; Kindlmann and Durkin 1998
read boundaries off the value x |grad| histogram, where a boundary is an arch from one material to the
other).

:class:`TransferFunction2D` maps ``(value, gradient) -> (sigma_t, emission)``, the same units as
:class:`volkit.TransferFunction` (``sigma_t`` per world unit, ``emission`` the RGB radiance ``Lv``), the
gradient magnitude in data value per world unit. It is built from

* a table of nodes on a regular grid over ``domain x gradient_range`` (:meth:`TransferFunction2D.from_table`),
  read bilinearly and clamped to the edge nodes outside it (:func:`lookup`; the GPU's 2D texture is this
  table, :meth:`TransferFunction2D.tabulate`), or
* analytic widgets (:meth:`TransferFunction2D.from_widgets`): Kniss's triangle (apex at zero gradient,
  opening with the gradient, so a boundary keeps its thickness in space whatever its contrast) and a box
  (a value range times a gradient range). Widgets combine as overlapping media do: the extinctions add,
  ``sigma_t = sum_i sigma_i w_i``, and the colour is their extinction-weighted mean,
  ``Lv = sum_i sigma_i w_i Lv_i / sigma_t`` (0 where nothing absorbs), ``w_i`` in [0, 1] the widget's
  weight at the point.

Values and gradient magnitudes outside the ranges clamp to the nearest edge (as the 1D function clamps).

References
----------
J. Kniss, G. Kindlmann, C. Hansen, "Interactive Volume Rendering Using Multi-Dimensional Transfer Functions
and Direct Manipulation Widgets", IEEE Visualization 2001; "Multidimensional Transfer Functions for
Interactive Volume Rendering", IEEE TVCG 8(3), 2002.
G. Kindlmann, J. W. Durkin, "Semi-Automatic Generation of Transfer Functions for Direct Volume Rendering",
IEEE Symposium on Volume Visualization, 1998.
M. Levoy, "Display of Surfaces from Volume Data", IEEE CG&A 8(3), 1988.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ._errors import VolkitError

__all__ = ["TransferFunction2D", "BoxWidget", "TriangleWidget", "lookup", "VALUE_TEXELS", "GRADIENT_TEXELS"]

#: The GPU's 2D table: texels along the value axis and along the gradient-magnitude axis.
VALUE_TEXELS, GRADIENT_TEXELS = 256, 64


def _range(pair, what: str, fix: str, nonnegative: bool = False) -> tuple:
    try:
        lo, hi = (float(x) for x in pair)
    except (TypeError, ValueError):
        raise VolkitError(f"{what} must be two numbers (lo, hi), got {pair!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo) or (nonnegative and lo < 0):
        raise VolkitError(f"{what} must be two finite numbers {'0 <= ' if nonnegative else ''}lo < hi, got {pair!r}; {fix}")
    return lo, hi


def _optics(sigma_t, emission, what: str):
    s = float(sigma_t)
    e = np.broadcast_to(np.asarray(emission, dtype=np.float64), (3,)).copy()
    if not (np.isfinite(s) and s >= 0 and np.all(np.isfinite(e)) and np.all(e >= 0)):
        raise VolkitError(f"{what}: sigma_t and emission must be finite and >= 0, got {sigma_t!r}, {emission!r}")
    return s, tuple(float(c) for c in e)


def lookup(table, domain, gradient_range, value, gradient):
    """Bilinear lookup of a 2D transfer-function table at ``(value, gradient)``, clamped to its edges.

    GPU twin: ``transfer2d`` in ``glsl/classify_post2d.glsl`` (the same interpolation in float32 on texelFetch).

    Node ``(i, j)`` of the ``(n, m, 4)`` table sits at value ``lo + i (hi - lo) / (n - 1)`` and gradient
    magnitude ``glo + j (ghi - glo) / (m - 1)``. A point is interpolated linearly along the value axis in
    its cell, then along the gradient axis; coordinates outside the ranges clamp to the edge nodes.

    Parameters
    ----------
    table : (n, m, 4) array
        ``(sigma_t, r, g, b)`` per node, ``n, m >= 2``.
    domain : (float, float)
        The value range ``(lo, hi)`` of the table's first axis.
    gradient_range : (float, float)
        The gradient-magnitude range ``(glo, ghi)`` of its second axis.
    value, gradient : arrays (broadcast together)
        The data value and the gradient magnitude at the points.

    Returns
    -------
    sigma_t : array of the broadcast shape
    emission : array of the broadcast shape + (3,)
    """
    n, m = table.shape[:2]
    lo, hi = domain
    glo, ghi = gradient_range
    value, gradient = np.broadcast_arrays(np.asarray(value, dtype=np.float64), np.asarray(gradient, dtype=np.float64))
    fv = np.clip((value - lo) * ((n - 1) / (hi - lo)), 0.0, n - 1)
    fg = np.clip((gradient - glo) * ((m - 1) / (ghi - glo)), 0.0, m - 1)
    i = np.minimum(np.floor(fv).astype(np.intp), n - 2)
    j = np.minimum(np.floor(fg).astype(np.intp), m - 2)
    wv = (fv - i)[..., None]
    wg = (fg - j)[..., None]
    below = (1.0 - wv) * table[i, j] + wv * table[i + 1, j]  # along the value axis, at gradient node j
    above = (1.0 - wv) * table[i, j + 1] + wv * table[i + 1, j + 1]  # and at node j + 1
    out = (1.0 - wg) * below + wg * above  # then along the gradient axis
    return out[..., 0], out[..., 1:4]


@dataclass(frozen=True)
class BoxWidget:
    """A rectangle of the (value, gradient magnitude) plane: weight 1 inside (edges included), 0 outside.

    Parameters
    ----------
    value : (float, float)
        The value range ``lo < hi``.
    gradient : (float, float)
        The gradient-magnitude range ``0 <= lo < hi`` (data value per world unit).
    sigma_t : float
        Extinction inside (1 / world unit), >= 0.
    emission : RGB or float
        Radiance ``Lv`` inside, >= 0.
    """

    value: tuple
    gradient: tuple
    sigma_t: float
    emission: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "value", _range(self.value, "BoxWidget value", "the widget's value range"))
        object.__setattr__(self, "gradient", _range(self.gradient, "BoxWidget gradient",
                                                    "gradient magnitudes are >= 0 (data value per world unit)", True))
        s, e = _optics(self.sigma_t, self.emission, "BoxWidget")
        object.__setattr__(self, "sigma_t", s)
        object.__setattr__(self, "emission", e)

    def weight(self, value, gradient):
        """The widget's weight in [0, 1] at ``(value, gradient)`` (arrays, broadcast).

        Parameters
        ----------
        value, gradient : arrays

        Returns
        -------
        array
        """
        (lo, hi), (glo, ghi) = self.value, self.gradient
        inside = (value >= lo) & (value <= hi) & (gradient >= glo) & (gradient <= ghi)
        return inside.astype(np.float64)


@dataclass(frozen=True)
class TriangleWidget:
    """Kniss's triangle: apex at ``(center, 0)``, half width ``half_width`` at the top gradient, a tent in value.

    At gradient magnitude ``g`` in ``[gradient[0], gradient[1]]`` the widget spans the values
    ``center +- half_width * g / gradient[1]`` with weight ``1 - |value - center| / (half_width g / gradient[1])``
    (1 on the centre line, 0 at the edges); 0 outside that gradient range and at ``g = 0``. A boundary crossed
    at gradient ``g`` runs through the values ``center +- w(g)`` over the distance ``2 w(g) / g`` =
    ``2 half_width / gradient[1]``: the same thickness in space for a faint and for a strong boundary.

    Parameters
    ----------
    center : float
        The value at the apex (the boundary's mid value).
    half_width : float
        Half the value span at the top gradient, > 0.
    gradient : (float, float)
        The gradient-magnitude range ``0 <= lo < hi`` it covers (``lo > 0`` cuts off the faint boundaries).
    sigma_t : float
        Extinction on the centre line, >= 0.
    emission : RGB or float
        Radiance ``Lv``, >= 0.
    """

    center: float
    half_width: float
    gradient: tuple
    sigma_t: float
    emission: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        c, w = float(self.center), float(self.half_width)
        if not (np.isfinite(c) and np.isfinite(w) and w > 0):
            raise VolkitError(f"TriangleWidget: center must be finite and half_width > 0, got {self.center!r}, {self.half_width!r}")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "half_width", w)
        object.__setattr__(self, "gradient", _range(self.gradient, "TriangleWidget gradient",
                                                    "gradient magnitudes are >= 0 (data value per world unit)", True))
        s, e = _optics(self.sigma_t, self.emission, "TriangleWidget")
        object.__setattr__(self, "sigma_t", s)
        object.__setattr__(self, "emission", e)

    def weight(self, value, gradient):
        """The widget's weight in [0, 1] at ``(value, gradient)`` (arrays, broadcast).

        Parameters
        ----------
        value, gradient : arrays

        Returns
        -------
        array
        """
        glo, ghi = self.gradient
        value, gradient = np.broadcast_arrays(np.asarray(value, dtype=np.float64), np.asarray(gradient, dtype=np.float64))
        width = self.half_width * gradient / ghi
        tent = np.divide(np.abs(value - self.center), width, out=np.full(width.shape, np.inf), where=width > 0)
        return np.where((gradient >= glo) & (gradient <= ghi), np.maximum(1.0 - tent, 0.0), 0.0)


WIDGETS = (BoxWidget, TriangleWidget)


class TransferFunction2D:
    """Maps (data value, gradient magnitude) to extinction and emitted radiance (module notes).

    ``transfer(value, gradient)`` returns ``(sigma_t, emission)`` with the broadcast shape of the two
    arguments (``emission`` with a trailing RGB axis). Build one with :meth:`from_table` or
    :meth:`from_widgets`; render it with ``classify="post2d"`` (:func:`volkit.classify.post2d`).

    Parameters
    ----------
    func : callable
        ``func(value, gradient) -> (sigma_t, emission)``.
    domain : (float, float)
        The value range, ``lo < hi``.
    gradient_range : (float, float)
        The gradient-magnitude range, ``0 <= lo < hi`` (data value per world unit).
    name : str
    """

    #: A 2D function classifies emission and absorption only (no scattering albedo).
    scatters = False
    points = None

    def __init__(self, func: Callable, domain, gradient_range, name: str = "custom2d"):
        if not callable(func):
            raise VolkitError("TransferFunction2D(func, ...): func must be callable (value, gradient) -> (sigma_t, emission)")
        self._func = func
        self.domain = _range(domain, "TransferFunction2D domain", "the data values the function covers")
        self.gradient_range = _range(gradient_range, "TransferFunction2D gradient_range",
                                     "the gradient magnitudes |grad f| (data value per world unit) it covers, e.g. "
                                     "(0, the volume's largest |grad|)", True)
        self.name = name
        self.nodes = None  # the (n, m, 4) table when built from one
        self.widgets = None  # the widgets when built from them

    @classmethod
    def from_table(cls, table, domain, gradient_range, name: str = "table2d") -> "TransferFunction2D":
        """The bilinear interpolation of a table of nodes (:func:`lookup`).

        Parameters
        ----------
        table : (n, m, 4) array
            ``(sigma_t, r, g, b)`` at node ``(i, j)``: value ``lo + i (hi - lo) / (n - 1)``, gradient
            magnitude ``glo + j (ghi - glo) / (m - 1)``; ``n, m >= 2``, finite, >= 0.
        domain, gradient_range : (float, float)
            The value and gradient-magnitude ranges of the two axes.
        name : str

        Returns
        -------
        TransferFunction2D

        Examples
        --------
        >>> t = np.zeros((2, 2, 4)); t[1, 0] = (2.0, 1.0, 1.0, 1.0)   # opaque at high value, low gradient
        >>> tf = TransferFunction2D.from_table(t, (0, 1), (0, 4))
        >>> float(tf(0.5, 0.0)[0]), float(tf(0.5, 2.0)[0])
        (1.0, 0.5)
        """
        try:
            t = np.array(table, dtype=np.float64)
        except (TypeError, ValueError):
            raise VolkitError("TransferFunction2D table must be a numeric (n, m, 4) array") from None
        if t.ndim != 3 or t.shape[2] != 4 or t.shape[0] < 2 or t.shape[1] < 2:
            raise VolkitError(f"TransferFunction2D table must have shape (n, m, 4) with n, m >= 2 nodes (sigma_t, r, g, b "
                              f"per node), got shape {t.shape}: an empty or one-node table defines no function")
        if not np.all(np.isfinite(t)) or np.any(t < 0):
            raise VolkitError("TransferFunction2D table must be finite and >= 0 (extinction and radiance)")
        t.setflags(write=False)
        lo_hi, g_range = tuple(domain), tuple(gradient_range)
        tf = cls(lambda v, g: lookup(t, tf.domain, tf.gradient_range, v, g), lo_hi, g_range, name=name)
        tf.nodes = t
        return tf

    @classmethod
    def from_widgets(cls, widgets, domain, gradient_range, name: str = "widgets") -> "TransferFunction2D":
        """The sum of analytic widgets (:class:`BoxWidget`, :class:`TriangleWidget`), combined as media (module notes).

        Parameters
        ----------
        widgets : sequence of widgets
            At least one.
        domain, gradient_range : (float, float)
            The ranges the function is drawn and tabulated over (the GPU's table).
        name : str

        Returns
        -------
        TransferFunction2D

        Examples
        --------
        >>> tf = TransferFunction2D.from_widgets([BoxWidget((0.4, 0.6), (0, 0.5), 3.0, (1, 0.8, 0.2))], (0, 1), (0, 4))
        >>> float(tf(0.5, 0.1)[0]), float(tf(0.5, 2.0)[0])
        (3.0, 0.0)
        """
        ws = tuple(widgets) if isinstance(widgets, (list, tuple)) else (widgets,)
        if not ws:
            raise VolkitError("TransferFunction2D.from_widgets needs at least one widget (BoxWidget, TriangleWidget): "
                              "an empty transfer function shows nothing")
        for w in ws:
            if not isinstance(w, WIDGETS):
                raise VolkitError(f"TransferFunction2D widgets must be BoxWidget or TriangleWidget, got {type(w).__name__}")
        sig = np.array([w.sigma_t for w in ws])
        colours = np.array([w.emission for w in ws])

        def func(value, gradient):
            value, gradient = np.broadcast_arrays(np.asarray(value, dtype=np.float64), np.asarray(gradient, dtype=np.float64))
            parts = np.stack([w.weight(value, gradient) for w in ws], axis=-1) * sig  # sigma_i w_i
            sigma = parts.sum(axis=-1)
            weighted = parts @ colours  # sum_i sigma_i w_i Lv_i
            emission = np.divide(weighted, sigma[..., None], out=np.zeros_like(weighted), where=sigma[..., None] > 0)
            return sigma, emission

        tf = cls(func, domain, gradient_range, name=name)
        tf.widgets = ws
        return tf

    def __call__(self, value, gradient):
        sig, emi = self._func(value, gradient)
        return np.asarray(sig, dtype=np.float64), np.asarray(emi, dtype=np.float64)

    def albedo(self, values) -> np.ndarray:
        """Zero: a 2D transfer function does not scatter (``scatters`` is False)."""
        return np.zeros(np.shape(values) + (3,))

    def nodes_at(self, n: int = VALUE_TEXELS, m: int = GRADIENT_TEXELS):
        """The table's node coordinates: ``n`` values over ``domain`` and ``m`` gradient magnitudes over ``gradient_range``.

        Returns
        -------
        values : (n,) array
        gradients : (m,) array
        """
        return np.linspace(*self.domain, int(n)), np.linspace(*self.gradient_range, int(m))

    def table(self, n: int = VALUE_TEXELS, m: int = GRADIENT_TEXELS) -> np.ndarray:
        """The function at ``n x m`` evenly spaced nodes: the ``(n, m, 4)`` array ``(sigma_t, r, g, b)`` of the GPU's texture.

        Parameters
        ----------
        n, m : int
            Nodes along the value and the gradient-magnitude axis, >= 2.

        Returns
        -------
        (n, m, 4) float64 array
        """
        if int(n) < 2 or int(m) < 2:
            raise VolkitError(f"2D table size must be >= 2 along each axis, got ({n}, {m})")
        v, g = self.nodes_at(n, m)
        s, e = self(v[:, None], g[None, :])
        return np.concatenate([np.broadcast_to(s, (int(n), int(m)))[..., None], np.broadcast_to(e, (int(n), int(m), 3))], -1)

    def tabulate(self, n: int = VALUE_TEXELS, m: int = GRADIENT_TEXELS) -> "TransferFunction2D":
        """The bilinear function through the ``n x m`` table of this one: what the GPU's 2D texture computes.

        Parameters
        ----------
        n, m : int

        Returns
        -------
        TransferFunction2D
        """
        return TransferFunction2D.from_table(self.table(n, m), self.domain, self.gradient_range,
                                             name=f"{self.name}[{int(n)}x{int(m)}]")

    def __repr__(self) -> str:
        return f"TransferFunction2D(name={self.name!r}, domain={self.domain}, gradient_range={self.gradient_range})"
