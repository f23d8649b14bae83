"""The majorant of a volume: the largest extinction its reconstruction reaches (for delta/ratio tracking and step checks).

Low in the layers (numpy, classification, errors only), so the marchers, the path
tracers and the GPU twin can all ask it; :mod:`volkit.montecarlo` re-exports it.
"""

from __future__ import annotations

import numpy as np

from .classify import classified_volume, pre
from ._errors import VolkitError

__all__ = ["majorant", "reconstructed_range"]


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
