"""The majorant of a volume: the largest extinction its reconstruction reaches (for delta/ratio tracking and step checks).

Low in the layers (numpy, classification, errors only), so the marchers, the path
tracers and the GPU twin can all ask it; :mod:`volkit.montecarlo` re-exports it.

:func:`majorant` is one constant for the whole volume; :func:`majorant_grid` one
per brick of voxels (local majorants: Novak et al., "Residual ratio tracking for
estimating attenuation in participating media", ACM TOG 33(6), 2014, and "Monte
Carlo methods for volumetric light transport simulation", CGF 37(2), 2018;
pbrt-v4's ``DDAMajorantIterator``). Trackers walk the bricks a ray crosses and
sample tentative collisions at each brick's own rate, so thin regions cost few
null collisions while a dense puff elsewhere keeps its tight bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .classify import classified_volume, pre
from ._errors import VolkitError

__all__ = ["majorant", "reconstructed_range", "MajorantGrid", "majorant_grid", "residual_grid", "minorant_grid",
           "brick_value_ranges", "BRICK"]

BRICK = 4  # cells per brick edge of the default majorant grid (smoke_lit: mean majorant 0.63 vs 5.98 global)


def majorant(scene, classify="post", reconstruct="trilinear") -> float:
    """A constant ``sigma_max >= sigma_t(x)`` for every x in the volume: the grid maximum of the reconstructed extinction.

    Post-classification: the field's values lie in :func:`reconstructed_range`
    (the voxel range for nearest and trilinear, wider for Catmull-Rom's
    overshoot); the bound is the transfer function's maximum over that range,
    exact for piecewise-linear functions (their maximum lies at a control point
    or an end), a dense sampling (4097 values) for analytic ones.
    Pre-classification: the bound of the reconstructed per-voxel extinction
    (clipped at 0 like :func:`volkit.classify.pre`).

    Parameters
    ----------
    scene : volkit.Scene
    classify : "post" or "pre" (or those functions; other classifiers are treated as post)
    reconstruct : "nearest", "trilinear" or "catmull_rom" (or those functions)

    Returns
    -------
    float
    """
    tf, vol = scene.transfer, scene.volume
    if getattr(tf, "gradient_range", None) is not None:  # a volkit.TransferFunction2D
        raise VolkitError("the majorant (delta tracking, path tracing, the thick-step check) is bounded for 1D transfer "
                          "functions; a 2D one (value x gradient magnitude) renders with volkit.render(classify='post2d')")
    if classify in ("pre", pre):
        sigma = classified_volume(vol, tf).data[..., 0]
        return max(reconstructed_range(sigma, reconstruct)[1], 0.0)
    lo, hi = reconstructed_range(vol.data, reconstruct)
    xs = [np.linspace(lo, hi, 4097)]
    if tf.points is not None:
        v = tf.points[0]
        xs.append(v[(v >= lo) & (v <= hi)])
    return float(tf(np.concatenate(xs))[0].max())


def _bezier_segments(a, axis):
    """The four Bezier control arrays of each Catmull-Rom segment of ``a`` along ``axis``.

    Segment ``i`` runs from node ``i`` to node ``i + 1`` with the clamped taps
    ``p0 .. p3`` of :func:`volkit.reconstruct.catmull_rom`; as a cubic Bezier curve
    its control points are ``p1, p1 + (p2 - p0) / 6, p2 - (p3 - p1) / 6, p2``.
    """
    n = a.shape[axis]
    p = [np.take(a, np.clip(np.arange(n - 1) + k - 1, 0, n - 1), axis=axis) for k in range(4)]
    return p[1], p[1] + (p[2] - p[0]) / 6.0, p[2] - (p[3] - p[1]) / 6.0, p[2]


def reconstructed_range(data, reconstruct="trilinear", chunk=16) -> tuple[float, float]:
    """Bounds ``(lo, hi)`` of the field a filter reconstructs from node samples ``data``, overshoot included.

    Nearest and trilinear reconstruction stay within the samples' range (a convex
    combination), so ``(min, max)`` of the data is exact. Catmull-Rom's negative lobes
    overshoot it; on each cell the tricubic is a tensor-product Bezier patch whose 64
    control values bound it (the convex-hull property), so their extremes over all
    cells bound the field: a bound a little wider than the range the filter reaches.

    Parameters
    ----------
    data : (nx, ny, nz) array of node samples
    reconstruct : "nearest", "trilinear" or "catmull_rom" (or those functions)
    chunk : cells along the first axis per block (memory)

    Returns
    -------
    (float, float)

    References
    ----------
    G. Farin, "Curves and Surfaces for CAGD", 5th ed., 2002 (the convex-hull property).
    """
    data = np.asarray(data, dtype=np.float64)
    name = getattr(reconstruct, "__name__", reconstruct)
    if name in ("nearest", "trilinear"):
        return float(data.min()), float(data.max())
    if name != "catmull_rom":
        raise VolkitError(f"no bound on the overshoot of reconstruct={name!r}; use nearest, trilinear or "
                          "catmull_rom, or pass sigma_max=... yourself")
    if min(data.shape[:3]) < 2:
        return float(data.min()), float(data.max())
    lo, hi = np.inf, -np.inf
    nx = data.shape[0]
    for c0 in range(0, nx - 1, chunk):  # cells c0 .. c1-1 along x read nodes c0-1 .. c1+1
        c1 = min(c0 + chunk, nx - 1)
        rows = np.clip(np.arange(c0 - 1, c1 + 2), 0, nx - 1)
        for bx in _bezier_segments(data[rows], 0):
            bx = bx[1:-1]  # the cells c0 .. c1-1 (the block's own first and last segments are its neighbours')
            for by in _bezier_segments(bx, 1):
                for bz in _bezier_segments(by, 2):
                    lo, hi = min(lo, float(bz.min())), max(hi, float(bz.max()))
    return lo, hi


@dataclass(frozen=True, eq=False)
class MajorantGrid:
    """Per-brick majorants of a volume's extinction: ``sigma[b] >= sigma_t(x)`` for every x in brick ``b``.

    Brick ``(i, j, k)`` covers the cells ``i * brick .. (i + 1) * brick`` (and so on per axis) of
    ``volume``'s grid, in its index frame (oblique grids included). Points outside the grid
    belong to the nearest brick.

    Parameters
    ----------
    sigma : (bx, by, bz) array
        The majorant of each brick, >= 0 (0: no medium there, trackers skip the brick).
    brick : int
        Cells per brick edge.
    volume : volkit.Volume
        The volume whose index frame the bricks follow.
    """

    sigma: np.ndarray
    brick: int
    volume: object

    def __post_init__(self):
        sigma = np.array(self.sigma, dtype=np.float64)
        if sigma.ndim != 3 or not np.all(np.isfinite(sigma)) or np.any(sigma < 0):
            raise VolkitError("MajorantGrid: sigma must be a 3-D array of finite majorants >= 0")
        if int(self.brick) < 1:
            raise VolkitError(f"MajorantGrid: brick must be >= 1 cells, got {self.brick!r}")
        sigma.setflags(write=False)
        object.__setattr__(self, "sigma", sigma)
        object.__setattr__(self, "brick", int(self.brick))

    @classmethod
    def constant(cls, volume, sigma_max: float) -> "MajorantGrid":
        """One brick over the whole volume with majorant ``sigma_max`` (the global majorant as a grid).

        Parameters
        ----------
        volume : volkit.Volume
        sigma_max : float

        Returns
        -------
        MajorantGrid
        """
        return cls(np.full((1, 1, 1), float(sigma_max)), max(max(volume.shape) - 1, 1), volume)

    @property
    def maximum(self) -> float:
        """The largest brick majorant: a global majorant."""
        return float(self.sigma.max())

    def to_bricks(self, points) -> np.ndarray:
        """Continuous brick coordinates of world points ``(..., 3)`` (brick ``b`` spans ``[b, b + 1)``)."""
        return self.volume.world_to_index(points) / self.brick

    def direction_to_bricks(self, directions) -> np.ndarray:
        """World directions ``(..., 3)`` in brick coordinates per unit distance (the linear part of :meth:`to_bricks`)."""
        d = np.asarray(directions, dtype=np.float64)
        return (d @ self.volume.direction) / (self.volume.spacing * self.brick)

    def index(self, points) -> np.ndarray:
        """The brick ``(i, j, k)`` of each world point ``(..., 3)``, clamped to the grid.

        Parameters
        ----------
        points : array_like, shape (..., 3)

        Returns
        -------
        ndarray of int64, shape (..., 3)
        """
        q = np.floor(self.to_bricks(points))
        return np.clip(q, 0, np.asarray(self.sigma.shape) - 1).astype(np.int64)

    def at(self, points) -> np.ndarray:
        """The majorant of each world point's brick.

        Parameters
        ----------
        points : array_like, shape (..., 3)

        Returns
        -------
        ndarray, shape (...)
        """
        b = self.index(points)
        return self.sigma[b[..., 0], b[..., 1], b[..., 2]]


def _brick_reduce(a, brick, nbricks, pad_lo, pad_hi, reduce):
    """Per brick along each of the first three axes, ``reduce`` of ``a`` over entries ``b brick - pad_lo .. (b + 1) brick + pad_hi``."""
    for axis in range(3):
        n = a.shape[axis]
        parts = []
        for b in range(nbricks[axis]):
            sl = [slice(None)] * a.ndim
            sl[axis] = slice(max(b * brick - pad_lo, 0), max(min((b + 1) * brick + pad_hi + 1, n), 1))
            parts.append(reduce(a[tuple(sl)], axis=axis, keepdims=True))
        a = np.concatenate(parts, axis=axis)
    return a


def _cell_hulls(data, chunk=16):
    """Per cell, bounds of the Catmull-Rom tricubic over it: the extremes of its 64 Bezier control values."""
    nx = data.shape[0]
    los, his = [], []
    for c0 in range(0, nx - 1, chunk):  # cells c0 .. c1-1 along x read nodes c0-1 .. c1+1 (as reconstructed_range)
        c1 = min(c0 + chunk, nx - 1)
        rows = np.clip(np.arange(c0 - 1, c1 + 2), 0, nx - 1)
        lo = hi = None
        for bx in _bezier_segments(data[rows], 0):
            for by in _bezier_segments(bx[1:-1], 1):
                for bz in _bezier_segments(by, 2):
                    lo = bz if lo is None else np.minimum(lo, bz)
                    hi = bz if hi is None else np.maximum(hi, bz)
        los.append(lo)
        his.append(hi)
    return np.concatenate(los, axis=0), np.concatenate(his, axis=0)


def brick_value_ranges(data, reconstruct="trilinear", brick=BRICK, apron=0):
    """Per brick, bounds ``(lo, hi)`` of the field a filter reconstructs from ``data`` inside the brick, overshoot included.

    Nearest and trilinear reconstruction inside the brick read its nodes
    ``b brick .. (b + 1) brick`` (per axis), whose range bounds every convex combination of
    them; Catmull-Rom is bounded on each cell by its Bezier control values
    (:func:`reconstructed_range`), taken over the brick's cells. With ``apron = a`` the
    bounds also hold ``a`` voxels around each brick, so a point that rounding places in the
    neighbouring brick (float32 on the GPU) is still covered.

    Parameters
    ----------
    data : (nx, ny, nz) array of node samples
    reconstruct : "nearest", "trilinear" or "catmull_rom" (or those functions)
    brick : cells per brick edge
    apron : voxels around each brick that its bounds cover too

    Returns
    -------
    lo, hi : arrays of shape ``ceil((shape - 1) / brick)`` (at least 1 per axis)
    """
    data = np.asarray(data, dtype=np.float64)
    name = getattr(reconstruct, "__name__", reconstruct)
    nbricks = [max(-(-(n - 1) // brick), 1) for n in data.shape[:3]]
    if name in ("nearest", "trilinear") or (name == "catmull_rom" and min(data.shape[:3]) < 2):
        return (_brick_reduce(data, brick, nbricks, apron, apron, np.min),
                _brick_reduce(data, brick, nbricks, apron, apron, np.max))
    if name != "catmull_rom":
        raise VolkitError(f"no bound on the overshoot of reconstruct={name!r}; use nearest, trilinear or "
                          "catmull_rom, or pass sigma_max=... yourself")
    lo, hi = _cell_hulls(data)
    return (_brick_reduce(lo, brick, nbricks, apron, apron - 1, np.min),
            _brick_reduce(hi, brick, nbricks, apron, apron - 1, np.max))


def _transfer_extreme(tf, lo, hi, upper=True):
    """The largest (``upper``) or smallest ``sigma_t`` the transfer function takes over each value range ``[lo, hi]``.

    Exact for piecewise-linear functions (the extreme is at an end or a control point
    inside); analytic ones are sampled densely (4097 values over the whole range, as
    :func:`majorant` does).
    """
    if tf.points is not None:
        knots, sig = tf.points[0], tf.points[1]
    else:
        knots = np.linspace(lo.min(), hi.max(), 4097)
        sig = tf(knots)[0]
    pick, reduce, none = (np.maximum, np.max, -np.inf) if upper else (np.minimum, np.min, np.inf)
    shape = np.shape(lo)
    out = pick(tf(lo.ravel())[0], tf(hi.ravel())[0])
    lo, hi, knots, sig = lo.ravel(), hi.ravel(), np.asarray(knots, dtype=np.float64), np.asarray(sig, dtype=np.float64)
    chunk = max(1, (1 << 21) // max(len(knots), 1))  # ranges x knots per block: 2M entries
    for c0 in range(0, len(out), chunk):  # the knots strictly inside each range, all at once
        r = slice(c0, c0 + chunk)
        inside = (lo[r, None] < knots) & (knots < hi[r, None])
        out[r] = pick(out[r], reduce(np.where(inside, sig, none), axis=1))
    return out.reshape(shape)


def majorant_grid(scene, classify="post", reconstruct="trilinear", brick=BRICK, apron=0, slack=0.0) -> MajorantGrid:
    """Local majorants: per brick of ``brick`` cells the largest extinction the reconstruction reaches there.

    The per-brick version of :func:`majorant` (whose value is the grid's maximum).
    Post-classification: the transfer function's maximum over each brick's reconstructed
    value range (:func:`brick_value_ranges`, the filter's overshoot included); pre-classification: the bound of the reconstructed per-voxel extinction.

    Parameters
    ----------
    scene : volkit.Scene
    classify : "post" or "pre" (or those functions; other classifiers are treated as post)
    reconstruct : "nearest", "trilinear" or "catmull_rom" (or those functions)
    brick : int
        Cells per brick edge (smaller: tighter majorants, more bricks to cross).
    apron : int
        Voxels around each brick its majorant covers too (:func:`brick_value_ranges`; the GPU uses 1).
    slack : float
        Post-classification: widen each value range by this much on both sides (the GPU
        passes a little, for its float32 values).

    Returns
    -------
    MajorantGrid

    References
    ----------
    J. Novak, A. Selle, W. Jarosz, "Residual ratio tracking for estimating attenuation in
    participating media", ACM TOG 33(6), 2014; M. Pharr, W. Jakob, G. Humphreys, "Physically
    Based Rendering", 4th ed., 2023, section 11.4 (majorant grids, DDA).
    """
    return _brick_bound(scene, classify, reconstruct, brick, apron, slack, upper=True)


def _brick_bound(scene, classify, reconstruct, brick, apron, slack, upper):
    """Per brick the largest (``upper``) or smallest extinction the reconstruction reaches, >= 0, as a grid."""
    brick = int(brick)
    if brick < 1:
        raise VolkitError(f"brick must be >= 1 cells, got {brick}")
    tf, vol = scene.transfer, scene.volume
    if classify in ("pre", pre):
        lo, hi = brick_value_ranges(classified_volume(vol, tf).data[..., 0], reconstruct, brick, apron)
        return MajorantGrid(np.maximum(hi if upper else lo, 0.0), brick, vol)
    lo, hi = brick_value_ranges(vol.data, reconstruct, brick, apron)
    return MajorantGrid(np.maximum(_transfer_extreme(tf, lo - slack, hi + slack, upper), 0.0), brick, vol)


def residual_grid(scene, classify="post", reconstruct="trilinear", brick=BRICK, apron=0, slack=0.0):
    """Per brick a control extinction and a residual majorant, for residual ratio tracking.

    The control ``sigma_c`` of a brick is the smallest extinction the reconstruction reaches there
    (a minorant: the per-brick minimum, as :func:`majorant_grid` is the maximum), the residual majorant
    ``sigma_r = sigma_max - sigma_c`` bounds ``|sigma_t - sigma_c|`` in the brick. Residual ratio tracking
    (:func:`volkit.montecarlo.residual_ratio_tracking_transmittance`) takes ``exp(-sigma_c d)`` in closed
    form and tracks only the residual ``sigma_t - sigma_c`` in ``[0, sigma_r]``: every weight
    ``1 - (sigma_t - sigma_c) / sigma_r`` lies in ``[0, 1]``, and a brick of constant extinction costs
    nothing and adds no variance.

    Parameters
    ----------
    scene, classify, reconstruct, brick, apron, slack :
        As for :func:`majorant_grid` (its bricks, filter bounds and margins).

    Returns
    -------
    control, residual : MajorantGrid
        The same bricks; ``residual.sigma >= 0`` (0 where the extinction is constant over the brick).

    References
    ----------
    J. Novak, A. Selle, W. Jarosz, "Residual ratio tracking for estimating attenuation in participating
    media", ACM TOG 33(6), 2014.
    """
    low = minorant_grid(scene, classify, reconstruct, brick, apron, slack)
    high = majorant_grid(scene, classify, reconstruct, brick, apron, slack)
    return low, MajorantGrid(np.maximum(high.sigma - low.sigma, 0.0), low.brick, low.volume)


def minorant_grid(scene, classify="post", reconstruct="trilinear", brick=BRICK, apron=0, slack=0.0) -> MajorantGrid:
    """Per brick the smallest extinction the reconstruction reaches there (>= 0): :func:`majorant_grid`'s lower twin.

    Parameters
    ----------
    scene, classify, reconstruct, brick, apron, slack :
        As for :func:`majorant_grid`.

    Returns
    -------
    MajorantGrid
        Per-brick minorants (stored as a grid of the same bricks).
    """
    return _brick_bound(scene, classify, reconstruct, brick, apron, slack, upper=False)
