"""Pre-integrated classification (Engel, Kraus and Ertl 2001): each ray segment looked up whole.

Post-classification samples the transfer function at one value per interval,
so a narrow feature of the transfer function (a spike of width 0.02 in value)
is hit or missed depending on where the samples fall: the image aliases unless
the step is several times finer than the grid needs. Pre-integration assumes
instead that the data value runs *linearly* from ``s_f`` at an interval's front
to ``s_b`` at its back, and integrates emission and absorption of the transfer
function along that segment exactly, once, into a table over
``(s_f, s_b, length)``. The marcher then composites one table entry per
interval: every feature the value passes through is integrated, whatever the
step.

What the table holds, per pair of table nodes ``(s_i, s_j)`` (``n`` nodes spread
evenly over the transfer function's domain, the 256 of the GPU's lookup table):

``sigma[i, j]``
    the mean extinction over the values the segment passes,
    ``(S(s_j) - S(s_i)) / (s_j - s_i)`` with ``S`` the integral of ``sigma_t``
    (``sigma_t(s_i)`` on the diagonal). The segment's optical depth is
    ``tau = length * sigma[i, j]``: exact for any length, since a linear value
    path spends the same fraction of the segment in each value range.
``emission[i, j, l]``
    the segment's radiance per opacity, ``Lv_eff = C / (1 - exp(-tau))`` with ``C``
    its emitted radiance after self-attenuation, at the lengths ``0`` (the
    ``sigma_t``-weighted mean of ``Lv``) and ``step`` (layer ``l = 0, 1``).
    ``C`` is integrated with ``substeps`` midpoint pieces per table cell (each
    piece lies in one cell, where the tabulated transfer function is linear, so
    the optical depth of each piece is exact and the colour second order).

A segment of any values and length ``dt <= step`` is then read bilinearly in
``(s_f, s_b)`` and linearly in ``dt / step``; the marcher's composite step
``L += T (1 - exp(-sigma dt)) Lv_eff``, ``T *= exp(-sigma dt)`` is then exactly
the pre-integrated segment. For a constant value (``s_f = s_b``) the entry is
the transfer function itself, so pre-integration equals post-classification
wherever the data is locally constant.

Exact: for a value that is linear along each interval and on table nodes at
the interval ends, up to the colour's substep error. Approximate: trilinear
interpolation is cubic along an oblique ray, and values between nodes are
interpolated in the table.

In a lit scene (:class:`LitPreintegratedField`) the albedo is pre-integrated
the same way (:func:`albedo_table`) and the light each segment scatters is
taken at its two ends (their shadow rays) and averaged: exact where that light
is constant along the segment, second order in the step where it changes
smoothly. The shadow rays themselves are marched samples (post-classified).

References
----------
K. Engel, M. Kraus, T. Ertl, "High-Quality Pre-Integrated Volume Rendering Using
Hardware-Accelerated Pixel Shading", Eurographics/SIGGRAPH Workshop on Graphics
Hardware, 2001.
S. Roettger, M. Kraus, T. Ertl, "Hardware-Accelerated Volume and Isosurface Rendering
Based on Cell-Projection", IEEE Visualization 2000 (the table with a length axis).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Callable, ClassVar

import numpy as np

from ._errors import VolkitError
from ._transfer import TransferFunction
from .classify import post

__all__ = ["PreintegrationTable", "preintegration_table", "albedo_table", "lookup", "span_integrals", "segment", "Preintegrated",
           "PreintegratedField", "LitPreintegratedField", "lit_emission", "preintegrated"]


@dataclass(frozen=True, eq=False)
class PreintegrationTable:
    """The pre-integrated segments of one transfer function at one step (see the module notes).

    Attributes
    ----------
    domain : (float, float)
        The value range of the nodes (the transfer function's domain).
    step : float
        The length of layer 1 (layer 0 has length 0).
    sigma : (n, n) ndarray
        Mean extinction of the segment from node ``i`` to node ``j``.
    emission : (n, n, 2, 3) ndarray
        Radiance per opacity ``Lv_eff`` at lengths 0 and ``step``.
    """

    domain: tuple
    step: float
    sigma: np.ndarray
    emission: np.ndarray

    @property
    def n(self) -> int:
        """Nodes per axis."""
        return int(self.sigma.shape[0])

    def lookup(self, front, back, dt):
        """The segment from value ``front`` to value ``back`` over length ``dt``: ``(sigma, Lv_eff)``.

        The zero-length part is exact for the tabulated transfer function at any
        values: the integrals of ``sigma_t`` and ``sigma_t Lv`` over the value span
        (:func:`span_integrals`: the cells it cuts in closed form, the whole cells
        between from the node table), so ``sigma`` (their ratio to the span) is
        exact and so is the colour of a thin segment. The self-attenuation
        correction ``emission[..., 1] - emission[..., 0]`` is read bilinearly in
        ``(front, back)`` and scaled by ``dt / step``.

        GPU twin: ``glsl/classify_preintegrated.glsl`` (``classify_segment``, the same reads in float32).

        Parameters
        ----------
        front, back : (M,) data values at the segment's two ends
        dt : (M,) segment lengths in ``[0, step]`` (clamped to it)

        Returns
        -------
        sigma : (M,) extinction with ``exp(-sigma dt)`` the segment's transmittance
        emission : (M, 3) the radiance with ``(1 - exp(-sigma dt)) emission`` its emitted light
        """
        front = np.asarray(front, dtype=np.float64)
        back = np.asarray(back, dtype=np.float64)
        span, dS, dQ, point_sigma, point_emission = span_integrals(self, np.minimum(front, back), np.maximum(front, back))
        sigma = np.where(span > 0, dS / np.where(span > 0, span, 1.0), point_sigma)
        zero = np.where(dS[:, None] > 0, dQ / np.where(dS > 0, dS, 1.0)[:, None], point_emission)
        i0, wi = self._coordinate(front)
        j0, wj = self._coordinate(back)
        w = lambda x: x[:, None]  # noqa: E731 - weights broadcast over the channels
        corr = self.emission[..., 1, :] - self.emission[..., 0, :]
        a = (1 - w(wj)) * corr[i0, j0] + w(wj) * corr[i0, j0 + 1]
        b = (1 - w(wj)) * corr[i0 + 1, j0] + w(wj) * corr[i0 + 1, j0 + 1]
        f = np.clip(np.asarray(dt, dtype=np.float64) / self.step, 0.0, 1.0)[:, None]
        return sigma, np.maximum(zero + f * ((1 - w(wi)) * a + w(wi) * b), 0.0)

    @property
    def cell(self) -> float:
        """The value distance between two nodes."""
        return (self.domain[1] - self.domain[0]) / (self.n - 1)

    @property
    def nodes(self):
        """``(sigma_t, Lv)`` at the nodes: ``(n,)`` and ``(n, 3)``."""
        k = np.arange(self.n)
        return self.sigma[k, k], self.emission[k, k, 0]

    def _coordinate(self, value):
        lo, hi = self.domain
        f = np.clip((np.asarray(value, dtype=np.float64) - lo) * ((self.n - 1) / (hi - lo)), 0.0, self.n - 1)
        i = np.minimum(np.floor(f).astype(np.int64), self.n - 2)
        return i, f - i


def lookup(table: PreintegrationTable, front, back, dt):
    """The pre-integrated segments ``front -> back`` of length ``dt``: :meth:`PreintegrationTable.lookup`.

    GPU twin: ``classify_segment`` in ``glsl/classify_preintegrated.glsl``.

    Parameters
    ----------
    table : PreintegrationTable
    front, back, dt : (M,) arrays

    Returns
    -------
    sigma : (M,)
    emission : (M, 3)
    """
    return table.lookup(front, back, dt)


def _cell_integrals(s0, ds, e0, de, wa, wb):
    """Integrals over ``w`` in ``[wa, wb]`` of ``sigma = s0 + ds w`` and ``sigma Lv`` (``Lv = e0 + de w``), per cell width.

    Written as products with ``wb - wa`` (no difference of large numbers), so a short span is exact in float32 too.
    """
    d, m = wb - wa, 0.5 * (wa + wb)
    q = (wa * wa + wa * wb + wb * wb) / 3.0
    S = d * (s0 + ds * m)
    Q = d[:, None] * (s0[:, None] * e0 + (s0[:, None] * de + ds[:, None] * e0) * m[:, None] + (ds[:, None] * de) * q[:, None])
    return S, Q


def span_integrals(table: PreintegrationTable, lo, hi):
    """The integrals of ``sigma_t`` and ``sigma_t Lv`` over the values ``lo <= hi``, for the table's transfer function.

    GPU twin: ``span_integrals`` in ``glsl/classify_preintegrated.glsl``.

    Parameters
    ----------
    table : PreintegrationTable
    lo, hi : (M,) value spans (values outside the domain take the end nodes, as the transfer function clamps)

    Returns
    -------
    span : (M,) ``hi - lo``
    dS : (M,) the integral of ``sigma_t`` over the span
    dQ : (M, 3) the integral of ``sigma_t Lv``
    point_sigma, point_emission : (M,), (M, 3) the transfer function at the span's middle (for a zero span)
    """
    n, cell = table.n, table.cell
    sig_n, emi_n = table.nodes
    d0 = table.domain[0]
    fa, fb = (lo - d0) / cell, (hi - d0) / cell  # node coordinates, unclipped
    ca, cb = np.clip(fa, 0, n - 1), np.clip(fb, 0, n - 1)
    ia, ib = np.minimum(np.floor(ca).astype(np.int64), n - 2), np.minimum(np.floor(cb).astype(np.int64), n - 2)
    wa, wb = ca - ia, cb - ib

    def part(i, w0, w1):
        return _cell_integrals(sig_n[i], sig_n[i + 1] - sig_n[i], emi_n[i], emi_n[i + 1] - emi_n[i], w0, w1)

    same = ia == ib
    S1, Q1 = part(ia, wa, np.where(same, wb, 1.0))  # the first cell (all of the span when it is one cell)
    S3, Q3 = part(ib, np.zeros_like(wb), np.where(same, 0.0, wb))  # the last cell
    mid = np.where(same, ia, ia + 1)  # the whole cells between: nodes ia + 1 .. ib from the table
    whole = np.maximum(ib - mid, 0) * table.sigma[mid, ib]
    # the parts outside the domain take the end nodes (the transfer function clamps)
    below, above = np.maximum(np.minimum(fb, 0.0) - fa, 0.0), np.maximum(fb - np.maximum(fa, n - 1), 0.0)
    S = S1 + whole + S3 + below * sig_n[0] + above * sig_n[-1]
    Q = (Q1 + whole[:, None] * table.emission[mid, ib, 0] + Q3
         + (below * sig_n[0])[:, None] * emi_n[0] + (above * sig_n[-1])[:, None] * emi_n[-1])
    mc = np.clip(0.5 * (fa + fb), 0, n - 1)
    im = np.minimum(np.floor(mc).astype(np.int64), n - 2)
    wm = mc - im
    point_sigma = (1 - wm) * sig_n[im] + wm * sig_n[im + 1]
    point_emission = (1 - wm)[:, None] * emi_n[im] + wm[:, None] * emi_n[im + 1]
    return (fb - fa) * cell, S * cell, Q * cell, point_sigma, point_emission


def _pieces(sig, ends, h):
    """Optical depth, opacity and emitted radiance of each piece of length ``h``, from either side.

    ``sig`` (L,) is each piece's mean ``sigma_t``, ``ends`` (L + 1, 3) ``Lv`` at the piece boundaries.
    Within a piece ``sigma_t`` is taken constant (the optical depth is then exact) and ``Lv``
    linear, which integrates in closed form: ``int_0^h sigma (La + (Lb - La) t / h) exp(-sigma t) dt
    = (1 - e^-tau - g) La + g Lb`` with ``g(tau) = (1 - e^-tau (1 + tau)) / tau``, so an opaque piece
    weights its front colour as it should.

    Returns
    -------
    tau, opacity : (L,)
    forward, backward : (L, 3) the emitted radiance entering the piece at its low or its high end
    """
    tau = sig * h
    opacity = -np.expm1(-tau)
    small = tau < 1e-3
    g = np.where(small, tau * (0.5 - tau / 3.0 + tau * tau / 8.0), (opacity - tau * np.exp(-tau)) / np.where(small, 1.0, tau))
    lo, hi = ends[:-1], ends[1:]
    return tau, opacity, (opacity - g)[:, None] * lo + g[:, None] * hi, (opacity - g)[:, None] * hi + g[:, None] * lo


def _colour(tau, emitted, fallback):
    """``Lv_eff`` of segments made of pieces in ray order: optical depths ``tau`` (P, M), ``emitted`` (P, 3, M).

    ``fallback`` (P, 3): the value where a segment has no extinction at all (its colour then never shows).
    """
    before = np.exp(-(np.cumsum(tau, axis=1) - tau))  # T in front of each piece
    num = np.stack([(before * emitted[:, c]).sum(axis=1) for c in range(3)], axis=-1)
    total = -np.expm1(-tau.sum(axis=1))  # 1 - prod(1 - opacity)
    return np.where(total[:, None] > 0, num / np.where(total > 0, total, 1.0)[:, None], fallback)


_TABLES: "OrderedDict[tuple, PreintegrationTable]" = OrderedDict()
_TABLE_CACHE = 8


def preintegration_table(transfer: TransferFunction, step: float, n: int = 256, substeps: int = 1) -> PreintegrationTable:
    """Pre-integrate ``transfer`` over every pair of ``n`` value nodes, for segments up to length ``step``.

    The transfer function is read at ``n`` evenly spaced values over its domain
    and taken as linear between them (:meth:`TransferFunction.tabulate`, what the
    GPU's lookup table holds). Tables are cached by content (the node values,
    the step, ``n`` and ``substeps``), so a render and its GPU twin share one.
    Cost: about ``substeps * n**3 / 3`` piece evaluations (about a second at ``n = 256``).

    GPU twin: the table is uploaded as the texture ``u_preintegrated`` (``glsl/classify_preintegrated.glsl``).

    Parameters
    ----------
    transfer : TransferFunction
    step : float
        The render's step: the longest segment (layer 1 of the emission table).
    n : int
        Nodes per value axis, >= 2.
    substeps : int
        Midpoint pieces per table cell for the colour integral, >= 1.

    Returns
    -------
    PreintegrationTable

    Examples
    --------
    >>> from volkit import TransferFunction
    >>> tf = TransferFunction.from_points([0, 1], sigma_t=[0, 2], emission=[[1, 1, 1], [1, 1, 1]])
    >>> t = preintegration_table(tf, 0.5, n=3)
    >>> float(t.sigma[0, 2])  # the mean of sigma_t over [0, 1]
    1.0
    """
    if not isinstance(transfer, TransferFunction):
        raise VolkitError(f"preintegration_table needs a volkit.TransferFunction, got {type(transfer).__name__}")
    step = float(step)
    if not (np.isfinite(step) and step > 0):
        raise VolkitError(f"preintegration_table: step must be a finite number > 0, got {step!r}")
    n, substeps = int(n), int(substeps)
    if n < 2 or substeps < 1:
        raise VolkitError(f"preintegration_table: n must be >= 2 and substeps >= 1, got n={n}, substeps={substeps}")
    nodes = transfer.table(n)  # (n, 4): sigma_t, r, g, b at the nodes
    key = (nodes.tobytes(), transfer.domain, step, n, substeps)
    hit = _TABLES.get(key)
    if hit is not None:
        _TABLES.move_to_end(key)
        return hit
    table = _build(nodes, transfer.domain, step, substeps)
    _TABLES[key] = table
    while len(_TABLES) > _TABLE_CACHE:
        _TABLES.popitem(last=False)
    return table


def _between(lo, hi, weight, weighted, fallback):
    """``sum(weighted) / sum(weight)`` over the cells ``lo .. hi - 1`` of every node pair (prefix sums); ``fallback``
    (its cell mean) where the weights sum to 0 or the pair is one node."""
    pw = np.concatenate([[0.0], np.cumsum(weight)])
    pq = np.concatenate([np.zeros((1, 3)), np.cumsum(weighted, axis=0)])
    pf = np.concatenate([np.zeros((1, 3)), np.cumsum(fallback, axis=0)])
    w = (pw[hi] - pw[lo])[..., None]
    mean = (pf[hi] - pf[lo]) / np.maximum(hi - lo, 1)[..., None]
    return np.where(w > 0, (pq[hi] - pq[lo]) / np.where(w > 0, w, 1.0), mean)


def _build(nodes, domain, step, substeps) -> PreintegrationTable:
    n, k = len(nodes), substeps
    sig_n, emi_n = nodes[:, 0], nodes[:, 1:]
    ds = (domain[1] - domain[0]) / (n - 1)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * ds * (sig_n[1:] + sig_n[:-1]))])  # S(s_j), exact for linear pieces
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    sigma = np.where(i == j, sig_n[i], (cum[j] - cum[i]) / np.where(i == j, 1.0, (j - i) * ds))
    # The pieces: k per cell, the k equal parts of it, each with its mean sigma_t (sigma_t is linear in a cell) and
    # Lv at its two ends.
    f = (np.arange(k) + 0.5) / k
    piece_sig = ((1 - f) * sig_n[:-1, None] + f * sig_n[1:, None]).reshape(-1)  # ((n - 1) k,)
    fb = np.arange(k + 1)[:-1] / k
    ends = ((1 - fb)[None, :, None] * emi_n[:-1, None] + fb[None, :, None] * emi_n[1:, None]).reshape(-1, 3)
    ends = np.concatenate([ends, emi_n[-1:]], axis=0)  # ((n - 1) k + 1, 3): Lv at the piece boundaries
    # Zero length: the sigma_t-weighted mean of Lv over the cells between the nodes, in either direction, from prefix
    # sums: exactly (the integral of sigma_t Lv over each cell, both linear there), and as the pieces see it.
    s0, e0 = sig_n[:-1], emi_n[:-1]
    exact = _cell_integrals(s0, np.diff(sig_n), e0, np.diff(emi_n, axis=0), np.zeros(n - 1), np.ones(n - 1))[1]
    by_pieces = (piece_sig[:, None] * 0.5 * (ends[:-1] + ends[1:])).reshape(n - 1, k, 3).mean(axis=1)
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    fallback = 0.5 * (e0 + emi_n[1:])  # the cells' mean colours
    zero = _between(lo, hi, 0.5 * (s0 + sig_n[1:]), exact, fallback)
    zero_pieces = _between(lo, hi, piece_sig.reshape(n - 1, k).mean(axis=1), by_pieces, fallback)
    emission = np.empty((n, n, 2, 3))
    emission[:, :, 0] = zero
    diag = np.arange(n)
    emission[diag, diag, 0] = emission[diag, diag, 1] = emi_n  # a constant value: the transfer function itself
    windows = np.lib.stride_tricks.sliding_window_view
    for m in range(1, n):  # the segments from node i to node i + m (k m pieces), and back
        start = np.arange(n - m)
        tau, _, forward, backward = _pieces(piece_sig, ends, step / (k * m))
        tau_w = windows(tau, k * m)[::k]  # (n - m, k m) views, no copies
        for a, b, order, emitted in ((start, start + m, slice(None), forward), (start + m, start, slice(None, None, -1), backward)):
            colour = _colour(tau_w[:, order], windows(emitted, k * m, axis=0)[::k][:, :, order], zero_pieces[a, b])
            # the pieces' self-attenuation correction, added to the exact zero-length colour
            emission[a, b, 1] = zero[a, b] + colour - zero_pieces[a, b]
    emission[..., 1, :] = np.maximum(emission[..., 1, :], 0.0)
    return PreintegrationTable(tuple(domain), step, sigma, emission)


def segment(transfer, front: float, back: float, length: float, pieces: int = 64):
    """Emission and absorption of ``transfer`` along one segment whose value runs linearly from ``front`` to ``back``.

    The segment is cut into ``pieces`` equal parts, each composited front to back with the transfer function at
    its middle (slide 36 along the segment): the numbers one entry of a pre-integration table holds, by brute force.
    The optical depth is exact where ``sigma_t`` is linear over each piece; the colour is second order in
    ``length / pieces``. :func:`preintegration_table` computes every entry at once, faster and more accurately.

    Parameters
    ----------
    transfer : TransferFunction
    front, back : float
        The data value at the segment's start (the side the ray enters) and end.
    length : float
        The segment's length in world units, >= 0.
    pieces : int
        Parts the segment is cut into, >= 1.

    Returns
    -------
    tau : float
        The optical depth: ``exp(-tau)`` is the segment's transmittance.
    colour : (3,) ndarray
        The radiance it emits towards the ray's origin (its own attenuation included).

    Examples
    --------
    >>> from volkit import TransferFunction
    >>> tf = TransferFunction.from_points([0, 1], sigma_t=[2, 2], emission=[[1, 0.5, 0], [1, 0.5, 0]])
    >>> tau, colour = segment(tf, 0.2, 0.7, 0.5)
    >>> round(tau, 12), np.round(colour, 6).tolist()  # a homogeneous segment: Beer's law
    (1.0, [0.632121, 0.31606, 0.0])
    """
    pieces, length = int(pieces), float(length)
    if pieces < 1 or not (np.isfinite(length) and length >= 0):
        raise VolkitError(f"segment: pieces must be >= 1 and length a finite number >= 0, got {pieces}, {length!r}")
    t = (np.arange(pieces) + 0.5) / pieces
    sigma, emission = transfer(front + (back - front) * t)
    b = np.exp(-sigma * (length / pieces))
    before = np.concatenate([[1.0], np.cumprod(b)[:-1]])  # T in front of each piece
    return float(np.sum(sigma) * length / pieces), (before * (1.0 - b)) @ emission


@dataclass(frozen=True, eq=False)
class PreintegratedField:
    """The classified field of a pre-integrated render: points, and whole segments.

    ``field(points)`` is post-classification (the zero-length limit of a segment);
    a marcher that sees ``needs_segment`` calls :meth:`segment` with each
    interval's two ends instead (:func:`volkit.march.front_to_back`).

    GPU twin: ``glsl/march_preintegrated.glsl`` with ``glsl/classify_preintegrated.glsl``.
    """

    volume: Any
    transfer: TransferFunction
    reconstruct: Callable
    table: PreintegrationTable
    needs_segment: ClassVar[bool] = True

    def __call__(self, points):
        return post(self.volume, self.transfer, points, self.reconstruct)

    def segment(self, front, back, dt):
        """The interval from ``front`` to ``back`` (world points) of length ``dt``, pre-integrated.

        Parameters
        ----------
        front, back : (M, 3) world points, the interval's two ends
        dt : (M,) its length

        Returns
        -------
        value : (M,) the mean of the two end values
        sigma_t : (M,) the segment's mean extinction
        emission : (M, 3) its radiance per opacity
        """
        sf = self.reconstruct(self.volume, front)
        sb = self.reconstruct(self.volume, back)
        sigma, emission = self.table.lookup(sf, sb, dt)
        return 0.5 * (sf + sb), sigma, emission


def albedo_table(transfer: TransferFunction, step: float, n: int = 256, substeps: int = 1) -> PreintegrationTable:
    """The albedo pre-integrated like the emission: :func:`preintegration_table` of ``transfer`` with its albedo as
    the colour.

    Its ``emission`` is then the segment's ``sigma_t``-weighted, self-attenuated mean albedo: a segment scatters
    ``(1 - exp(-tau)) a_eff S`` of an in-scattered light ``S`` constant along it.

    GPU twin: layers 2 and 3 of the texture ``u_preintegrated`` (``classify_segment_albedo`` in
    ``glsl/classify_preintegrated.glsl``).

    Parameters
    ----------
    transfer : TransferFunction
    step : float
    n, substeps : int
        As for :func:`preintegration_table`.

    Returns
    -------
    PreintegrationTable
    """
    x = np.linspace(transfer.domain[0], transfer.domain[1], int(n))
    scattering = TransferFunction.from_points(x, transfer.table(n)[:, 0], transfer.albedo(x), name=f"{transfer.name}:albedo")
    return preintegration_table(scattering, step, n, substeps)


def lit_emission(emission, albedo, S_front, S_back):
    """A lit segment's radiance per opacity: ``Lv_eff = Le_eff + a_eff (S(front) + S(back)) / 2``.

    The segment scatters ``int T sigma_t a S ds`` of the in-scattered light ``S``; with ``S`` taken as the mean of
    its values at the segment's two ends (their shadow rays) that is ``(1 - exp(-tau)) a_eff (S_f + S_b) / 2``,
    ``a_eff`` the pre-integrated albedo (:func:`albedo_table`), added to the emission's ``Le_eff`` per opacity
    (:class:`LitPreintegratedField` gives the error of the mean).

    Parameters
    ----------
    emission : (M, 3) ndarray
        ``Le_eff``, the segments' emitted radiance per opacity (the table's).
    albedo : (M, 3) ndarray
        ``a_eff``, their pre-integrated albedo.
    S_front, S_back : (M, 3) ndarray
        The light scattered per unit albedo at each segment's front and back end
        (:meth:`volkit.light.LitField.inscattered`).

    Returns
    -------
    (M, 3) ndarray
        ``Lv_eff``.
    """
    return emission + albedo * 0.5 * (S_front + S_back)


@dataclass(frozen=True, eq=False)
class LitPreintegratedField:
    """A pre-integrated field in a lit scene: segments with their in-scattered light (slides 37-40).

    Post-classified, a sample's radiance is ``Le + a S`` with ``S`` the light it
    scatters per unit albedo (:meth:`volkit.light.LitField.inscattered`: the
    ambient light and each light's ``phase E T_shadow``). A segment from ``s_f``
    to ``s_b`` emits ``int T(s) sigma_t (Le + a S) ds``: the emission part is the
    table's (:class:`PreintegratedField`), the scattering part is taken with
    ``S`` evaluated at the segment's two ends (its shadow rays) and averaged::

        Lv_eff = Le_eff + a_eff (S(front) + S(back)) / 2     (lit_emission)

    with ``a_eff`` from :func:`albedo_table`. Exact where ``S`` is constant over the
    segment; where ``S`` changes by ``dS`` along it, the error is the difference
    between ``dS / 2`` and the change the segment's weight ``T sigma_t a`` sees on
    average: second order in the step for a smooth medium (``dS tau / 12`` in a
    homogeneous segment of optical depth ``tau``; an ``S`` decaying as the segment's
    own ``T`` does, light from behind the eye, is exact), at most ``|dS| / 2`` where
    a transfer-function feature puts the weight at one end. Shadow rays are marched
    from the segment ends only (one per interval edge; an edge shared by two
    segments is evaluated once) and only for segments that scatter; they march
    post-classified samples (a sharp transfer function needs a fine ``shadow_step``).

    GPU twin: ``glsl/march_preintegrated.glsl`` with ``VOLKIT_LIGHTS`` (``inscattered`` of ``glsl/lights.glsl``).

    Parameters
    ----------
    lit : volkit.light.LitField
        The lit field over the post-classified samples (its lights, phase function and shadow rays, which march
        samples as on the GPU).
    segments : PreintegratedField
        The unlit segments.
    albedo : PreintegrationTable
        :func:`albedo_table` of the transfer function at the render's step.
    """

    lit: Any
    segments: PreintegratedField
    albedo: PreintegrationTable
    needs_segment: ClassVar[bool] = True
    needs_direction: ClassVar[bool] = True

    @property
    def base(self):
        """The unlit field (shadow rays cross it; surfaces and isosurfaces read it)."""
        return self.lit.base

    def __call__(self, points, directions):
        return self.lit(points, directions)

    def segment(self, front, back, dt, directions):
        """The interval from ``front`` to ``back`` (world points) of length ``dt`` seen along ``directions``, lit.

        Parameters
        ----------
        front, back, directions : (M, 3)
        dt : (M,)

        Returns
        -------
        value : (M,) the mean of the two end values
        sigma_t : (M,) the segment's mean extinction
        emission : (M, 3) its radiance per opacity, in-scattered light included
        """
        pre = self.segments
        sf = pre.reconstruct(pre.volume, front)
        sb = pre.reconstruct(pre.volume, back)
        sigma, emission = pre.table.lookup(sf, sb, dt)
        _, a_eff = self.albedo.lookup(sf, sb, dt)
        idx = np.flatnonzero((a_eff.max(axis=-1) > 0) & (sigma > 0))
        if idx.size:
            ends = np.concatenate([np.concatenate([front[idx], back[idx]]), np.concatenate([directions[idx]] * 2)], axis=1)
            unique, where = np.unique(ends, axis=0, return_inverse=True)  # an edge shared by two segments: once
            S = self.lit.inscattered(unique[:, :3], unique[:, 3:])[where.reshape(-1)]
            emission = emission.copy()
            emission[idx] = self.scatter(emission[idx], a_eff[idx], S[:idx.size], S[idx.size:])
        return 0.5 * (sf + sb), sigma, emission

    def scatter(self, emission, albedo, S_front, S_back):
        """The segments' radiance per opacity with their in-scattered light: :func:`lit_emission`, the hook a
        subclass replaces.

        Parameters
        ----------
        emission : (M, 3) ndarray
            The segments' emitted radiance per opacity, ``Le_eff``.
        albedo : (M, 3) ndarray
            Their pre-integrated albedo, ``a_eff``.
        S_front, S_back : (M, 3) ndarray
            The light scattered per unit albedo at each segment's two ends.

        Returns
        -------
        (M, 3) ndarray
            ``Lv_eff`` (:func:`lit_emission`'s).
        """
        return lit_emission(emission, albedo, S_front, S_back)


#: The marchers a pre-integrated field works with (the midpoint rule's intervals; the closed form of a constant volume).
SEGMENT_MARCHERS = ("front_to_back", "closed_form")


@dataclass(frozen=True)
class Preintegrated:
    """Pre-integrated classification, ``classify="preintegrated"`` (Engel, Kraus and Ertl 2001).

    Called with the classification signature it classifies points like
    :func:`volkit.classify.post` (the zero-length segment); a render builds
    :meth:`field`, whose segments the midpoint marcher composites whole.

    GPU twin: ``glsl/classify_preintegrated.glsl`` (table lookup) and ``glsl/march_preintegrated.glsl`` (the rule).

    Parameters
    ----------
    n : int
        Table nodes per value axis (256, the GPU's).
    substeps : int
        Midpoint pieces per table cell in the colour integral.
    """

    n: int = 256
    substeps: int = 1
    kind: ClassVar[str] = "preintegrated"

    @property
    def __name__(self) -> str:  # what Image.info["classify"] shows
        return "preintegrated" if (self.n, self.substeps) == (256, 1) else f"preintegrated(n={self.n}, substeps={self.substeps})"

    def __call__(self, volume, transfer, points, reconstruct):
        return post(volume, transfer, points, reconstruct)

    def field(self, volume, transfer, reconstruct, step, march=None) -> PreintegratedField:
        """The pre-integrated field of a render; refuses what it cannot pre-integrate.

        Parameters
        ----------
        volume : Volume (scalar)
        transfer : TransferFunction
        reconstruct : callable
        step : float
        march : callable, optional
            The render's marcher: only the midpoint rule (and the closed form) composite segments.

        Returns
        -------
        PreintegratedField
        """
        if volume.channels != 1:
            raise VolkitError(f"classify='preintegrated' needs a scalar volume, got {volume.channels} channels")
        name = getattr(march, "__name__", None)
        if march is not None and name not in SEGMENT_MARCHERS:
            raise VolkitError(f"classify='preintegrated' composites whole intervals with march='front_to_back' "
                              f"(or the closed form); got march={name or march!r}: use march='front_to_back'")
        return PreintegratedField(volume, transfer, reconstruct, preintegration_table(transfer, step, self.n, self.substeps))

    def lit_field(self, lit, segments, step) -> "LitPreintegratedField":
        """The lit field of a pre-integrated render: :meth:`field`'s segments with the albedo pre-integrated too
        (:func:`albedo_table`) and the light ``lit`` scatters.

        Parameters
        ----------
        lit : volkit.light.LitField
            The scene's lit field over the post-classified samples (its shadow rays march them).
        segments : PreintegratedField
            :meth:`field`'s field.
        step : float

        Returns
        -------
        LitPreintegratedField
        """
        return LitPreintegratedField(lit, segments, albedo_table(segments.transfer, step, self.n, self.substeps))


#: The registry's ``classify="preintegrated"``: 256 nodes, one piece per cell.
preintegrated = Preintegrated()
