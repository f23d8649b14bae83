"""Monte Carlo volume rendering: delta tracking, ratio tracking, volumetric path tracing (slides 42-44).

Ray marching is deterministic and biased (a step size, early termination).
Monte Carlo estimators are unbiased and noisy; their error falls like
``1 / sqrt(samples)`` whatever the medium, and they extend to multiple
scattering, the "full volumetric light simulation" of slides 43-44.

**Delta tracking** (Woodcock tracking; Woodcock et al. 1965, see also Novak
et al., "Monte Carlo methods for volumetric light transport simulation",
Computer Graphics Forum 2018). Pad the medium with fictitious "null"
particles up to a constant majorant ``sigma_max >= sigma_t`` everywhere.
Tentative collisions are then exponentially distributed with rate
``sigma_max``; each is real with probability ``sigma_t(x) / sigma_max``. The
first real collision is distributed exactly with density
``sigma_t(t) T(t)``, the free-flight distribution of the true medium.

* :func:`free_flight` samples collision distances (used by the path tracer);
* :func:`delta_tracking_transmittance` estimates T by whether a ray escapes (0 or 1);
* :func:`ratio_tracking_transmittance` multiplies ``1 - sigma_t / sigma_max`` over
  the tentative collisions instead: the same mean, a lower variance;
* :func:`residual_ratio_tracking_transmittance` (Novak et al. 2014) takes a control
  extinction ``sigma_c`` in closed form, ``exp(-tau_c)``, and ratio-tracks only the
  residual ``sigma_t - sigma_c`` against a residual majorant: in a thick medium that
  varies little about the control, far less variance and fewer field evaluations.
  The path tracer's shadow rays use it with ``transmittance="residual"`` (controls:
  each brick's minimum extinction, :func:`tracking_residuals`).

**Path tracing** (:func:`path_trace`): from the camera, sample a collision;
score the emission there and the light arriving directly from the lights
(next-event estimation with ratio-tracked shadow rays, exactly the single
scattering of :mod:`volkit.light`); continue the path in a direction sampled
from the phase function with probability equal to the largest channel of
the path's throughput times the albedo (Russian roulette, as in pbrt: no
channel's weight exceeds 1, so every channel's variance stays finite); repeat. With ``max_bounces=1`` it estimates the very quantity the
lit ray marcher integrates, which the tests use to check both. The
background is a backdrop seen by camera rays, not a light source for the
medium (as in the marcher).

**Surfaces** (``Scene.surfaces``, :mod:`volkit.surface`: planes, spheres and meshes): a path's
medium ends at the first surface it meets. There it scores the surface's
direct light (:func:`volkit.surface.shade` with ratio-tracked shadow rays, the
marcher's ``trace()`` estimated) and bounces in a cosine-distributed direction
(:func:`sample_cosine`) with weight ``pi f`` (the albedo for Lambert), under
the same Russian roulette; a surface hit counts as a collision of
``max_bounces``. The medium's shadow rays are blocked by surfaces (``V``).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field as _field
from typing import ClassVar

import numpy as np

import volkit.classify as _classify
import volkit.clip as _clip
import volkit.light as _light
import volkit.march as _march
import volkit.post as _post
import volkit.reconstruct as _reconstruct
import volkit.registry as registry
import volkit.surface as _surface
import volkit._surfaces as _surfaces
from ._budget import Progress as _Progress
from ._camera import check_image_size
from ._errors import VolkitError, check_seed
from ._majorant import MajorantGrid, majorant, majorant_grid, minorant_grid, reconstructed_range, residual_grid
from ._scene import Image, Scene
from ._transfer import rgb_extinction_error

__all__ = [
    "majorant",
    "majorant_grid",
    "MajorantGrid",
    "reconstructed_range",
    "checked_majorant",
    "free_flight",
    "delta_tracking_transmittance",
    "ratio_tracking_transmittance",
    "residual_ratio_tracking_transmittance",
    "residual_grid",
    "minorant_grid",
    "tracking_residuals",
    "gpu_tracking_residuals",
    "sample_henyey_greenstein",
    "sample_cosine",
    "PathTracePass",
    "path_trace",
]

_MAX_ITER = 100000  # safety net against a zero majorant loop; never reached for valid input


def checked_majorant(scene, sigma_max=None, classify="post", reconstruct="trilinear") -> float:
    """The majorant a path tracer uses: :func:`majorant`, or the user's ``sigma_max`` after checking it.

    A ``sigma_max`` below the scene's majorant is refused: delta tracking would
    accept collisions with a probability clamped at 1 and ratio tracking would
    weigh them by ``1 - sigma_t / sigma_max < 0``, a biased image. A larger one is
    fine (more null collisions, the same mean). With a reconstruction that has no
    bound (a Python filter) the user's value is kept and the trackers check each sample.

    Parameters
    ----------
    scene : volkit.Scene
    sigma_max : float or None (None: :func:`majorant`)
    classify, reconstruct : as for :func:`majorant`

    Returns
    -------
    float
        A positive majorant (``1e-12`` for an empty medium).
    """
    if sigma_max is None:
        return max(majorant(scene, classify, reconstruct), 1e-12)
    sigma_max = float(sigma_max)
    if not (np.isfinite(sigma_max) and sigma_max > 0):
        raise VolkitError(f"sigma_max must be a positive finite majorant, got {sigma_max!r}")
    try:
        bound = majorant(scene, classify, reconstruct)
    except VolkitError:  # no bound for this filter: the per-sample checks guard
        return sigma_max
    if sigma_max < bound * (1.0 - 1e-9):
        name = getattr(reconstruct, "__name__", reconstruct)
        raise VolkitError(f"sigma_max = {sigma_max:.4g} is below this scene's majorant {bound:.4g} (the largest extinction "
                          f"the {name} reconstruction reaches); tracking is biased with it: raise sigma_max to at least "
                          f"{bound:.4g}, or leave sigma_max=None (volkit.montecarlo.majorant)")
    return sigma_max


def check_majorant_seen(sigma_seen: float, sigma_max: float, where: str = "the GPU path tracer"):
    """Raise when a tracker met an extinction above its majorant (the GPU reports the largest it met).

    Parameters
    ----------
    sigma_seen : the largest sigma_t evaluated at a tentative collision
    sigma_max : the majorant the trackers used
    where : who met it (for the message)
    """
    if sigma_seen > sigma_max * (1.0 + 1e-5):  # float32 rounding of the GPU's reconstruction stays below 1e-6
        raise VolkitError(f"{where} met sigma_t = {sigma_seen:.4g}, which exceeds the majorant sigma_max = {sigma_max:.4g}; "
                          f"the image would be biased: raise sigma_max to at least {sigma_seen:.4g} "
                          "(see volkit.montecarlo.majorant)")


def check_majorant_ratio(ratio: float, grid: "MajorantGrid", where: str = "the GPU path tracer"):
    """Raise when a tracker met ``sigma_t`` above its brick's majorant (the GPU reports the largest ratio it met).

    Parameters
    ----------
    ratio : the largest ``sigma_t / majorant`` at a tentative collision
    grid : the majorants the trackers used (one brick: the global majorant)
    where : who met it (for the message)
    """
    if grid.sigma.size == 1:
        check_majorant_seen(ratio * grid.maximum, grid.maximum, where)
    elif ratio > 1.0 + 1e-5:  # float32 rounding of the GPU's reconstruction stays below 1e-6
        raise VolkitError(f"{where} met sigma_t = {ratio:.4g} times the majorant of its brick: the majorant grid does "
                          "not bound the field and the image would be biased; build it with "
                          "volkit.montecarlo.majorant_grid, or pass a constant sigma_max (volkit.montecarlo.majorant)")


def check_residual_ratio(ratio: float, where: str = "the GPU path tracer"):
    """Raise when residual ratio tracking met ``|sigma_t - sigma_c|`` above its brick's residual majorant.

    Parameters
    ----------
    ratio : the largest ``|sigma_t - sigma_c| / sigma_r`` the shadow rays reported (0 when none exceeded 1)
    where : who met it (for the message)
    """
    if ratio > 1.0 + 1e-5:  # float32 rounding: the GPU's residuals carry a margin of 1e-5 sigma_max
        raise VolkitError(f"{where} met |sigma_t - sigma_c| = {ratio:.4g} times the residual majorant of its brick: "
                          "the residual grid does not bound the deviation from the control and residual ratio tracking "
                          "would be biased; build it with volkit.montecarlo.gpu_tracking_residuals, or use "
                          "transmittance='ratio'")


def _check_rng(rng):
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        raise VolkitError("pass a seeded numpy Generator (np.random.default_rng(seed)) or an integer seed: results must be reproducible")
    return np.random.default_rng(check_seed(rng, "seed"))


_NO_CUT = np.int64(0x7FE0000000000003)  # the bits of a huge finite float tagged 3: a face the ray does not cross


def _brick_segments(grid, o, d, t0, t1, also=None):
    """The bricks of ``grid`` each ray crosses on ``[t0, t1]``, as segments of constant majorant.

    A 3-D DDA (Amanatides and Woo 1987) in closed form: the ray meets the inner brick faces of
    axis ``a`` (brick coordinate ``j = 1 .. dims_a - 1``) at ``t = t0 + (j - q_a) / dq_a``, and
    each face it crosses moves it one brick along ``a`` (the flat brick index by ``+-`` that
    axis's stride). The crossings inside ``(t0, t1)``, sorted, cut the ray into pieces, each in
    one brick. Returns ``(edges, sigma)``, ``(n, K + 1)`` and ``(n, K)``: row ``r``'s segment ``k``
    runs from ``edges[r, k]`` to ``edges[r, k + 1]`` with majorant ``sigma[r, k]``; rows with
    fewer pieces are padded with empty ones at ``t1``.

    The sort carries each crossing's axis in the two lowest bits of its (positive) float64,
    whose bit patterns sort as integers in the same order as the numbers: one integer sort
    instead of an argsort and gathers, for a change of the crossing times below 4 ulp.

    ``also`` (optional): a grid of the same bricks whose values per segment are returned too, as a
    third array (residual ratio tracking's controls).
    """
    dims = np.asarray(grid.sigma.shape)
    strides = np.array([dims[1] * dims[2], dims[2], 1])
    q = grid.to_bricks(o + t0[:, None] * d)
    dq = grid.direction_to_bricks(d)
    # the first brick: the one the ray moves into from t0 (a start on a face belongs to the brick ahead)
    b = np.clip(np.where(dq < 0, np.ceil(q) - 1, np.floor(q)), 0, dims - 1).astype(np.int64)
    flat = b @ strides
    axis = np.concatenate([np.full(k - 1, a) for a, k in enumerate(dims)])  # every inner face: its axis ...
    if not axis.size:
        flat = flat[:, None]
        return (np.stack([t0, t1], axis=1), grid.sigma.ravel()[flat]) + (() if also is None else (also.sigma.ravel()[flat],))
    face = np.concatenate([np.arange(1, k) for k in dims])  # ... and its brick coordinate
    with np.errstate(divide="ignore", invalid="ignore"):  # an axis the ray does not move on: +-inf or nan, no cut
        c = t0[:, None] + (face - q[:, axis]) * (1.0 / dq)[:, axis]
        cross = (c > t0[:, None]) & (c < t1[:, None])
    bits = np.where(cross, (c.view(np.int64) & ~np.int64(3)) | axis, _NO_CUT)
    bits.sort(axis=1)
    bits = bits[:, :int(np.count_nonzero(cross, axis=1).max())]  # no ray crosses more faces than this
    cut = np.minimum((bits & ~np.int64(3)).view(np.float64), t1[:, None])  # the padding: empty pieces at t1
    moves = np.concatenate([np.where(dq > 0, strides, -strides), np.zeros((len(o), 1), np.int64)], axis=1)
    step = moves.ravel()[(4 * np.arange(len(o)))[:, None] + (bits & 3)]  # the flat brick index's change per cut
    edges = np.concatenate([t0[:, None], cut, t1[:, None]], axis=1)
    flat = np.cumsum(np.concatenate([flat[:, None], step], axis=1), axis=1)
    return (edges, grid.sigma.ravel()[flat]) + (() if also is None else (also.sigma.ravel()[flat],))


_GRID_CHUNK = 1 << 15  # rays tracked together through a majorant grid: (rays, bricks crossed) arrays stay small


def _track(field, origins, directions, t_enter, t_exit, majorant, rng, mode, same=None, control=None):
    """Tentative collisions for all rays at once: delta tracking (``mode="delta"``), ratio tracking ("ratio")
    or residual ratio tracking ("residual").

    ``majorant`` is a constant or a :class:`MajorantGrid` (local majorants). Along a ray the majorant is
    then piecewise constant (one value per brick, :func:`_brick_segments`; one segment for a constant), so
    tentative collisions are a Poisson process of that rate: with ``C(t)`` the majorant's optical depth from
    ``t_enter``, the collisions lie where ``C`` reaches ``u = E_1, E_1 + E_2, ...`` (``E_i`` exponential of
    mean 1), in segment ``k`` (where ``C(start_k) < u <= C(end_k)``) at ``t = start_k + (u - C(start_k)) /
    sigma_k``. Bricks of majorant 0 get none. Each collision is real with probability ``sigma_t / sigma_k``
    (delta tracking) or weighs the estimate by ``1 - sigma_t / sigma_k`` (ratio tracking).

    Residual ratio tracking: ``majorant`` is the residual majorant and ``control`` the control extinction
    (both constants, or both grids of the same bricks, :func:`_residual_pair`); each collision weighs by
    ``1 - (sigma_t - c_k) / sigma_k`` and each ray's estimate by ``exp(-sum_k c_k len_k)`` over its segments.
    A residual majorant of 0 is allowed (no collisions: the control is exact there).

    The rays still in flight are kept as compact arrays (in their original order) and shrunk as rays leave
    or collide. ``field`` may return ``None`` for the emission (ratio tracking needs sigma_t only; the caller
    then classifies the collisions itself). ``same`` (optional, ``(N,)`` ints): ray ``i`` is the same ray
    (origin, direction, segment) as ray ``same[i]``, so the bricks are walked once per distinct ray (the
    camera rays of a pixel's samples).
    """
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    t0 = np.asarray(t_enter, dtype=np.float64).reshape(-1)
    tx = np.asarray(t_exit, dtype=np.float64).reshape(-1)
    residual = mode == "residual"
    grid = majorant if isinstance(majorant, MajorantGrid) else None
    cgrid = control if residual and isinstance(control, MajorantGrid) else None
    if grid is not None and grid.sigma.min() == grid.maximum and (
            cgrid is None or cgrid.sigma.min() == cgrid.maximum):  # one value everywhere: no bricks to walk
        grid, majorant = None, (grid.maximum if residual else max(grid.maximum, 1e-300))
        if cgrid is not None:
            cgrid, control = None, cgrid.maximum
    if grid is None:
        majorant = float(majorant)
        if not (np.isfinite(majorant) and (majorant > 0 or residual and majorant == 0)):
            raise VolkitError(f"sigma_max must be a positive finite majorant, got {majorant!r}")
    n = len(o)
    weight, collided, t_hit = np.ones(n), np.zeros(n, dtype=bool), tx.copy()
    value, sigma, emission = np.zeros(n), np.zeros(n), np.zeros((n, 3))
    shared = grid is not None and same is not None
    chunk = _GRID_CHUNK if grid is not None and not shared else max(n, 1)
    for c0 in range(0, n, chunk):
        go = np.flatnonzero(tx[c0:c0 + chunk] > t0[c0:c0 + chunk]) + c0
        if not go.size:
            continue
        walk = np.unique(same[go]) if shared else go  # the rays whose bricks are walked
        if grid is None:
            edges, smaj = np.stack([t0[go], tx[go]], axis=1), np.full((go.size, 1), majorant)
            cseg = np.full((go.size, 1), control) if residual else None
        else:
            edges, smaj, *cseg = _brick_segments(grid, o[walk], d[walk], t0[walk], tx[walk], also=cgrid)
            cseg = cseg[0] if cseg else None
        tau = smaj * np.diff(edges, axis=1)
        cum = np.cumsum(tau, axis=1)  # the majorant's optical depth at each segment's end
        total = cum[:, -1]
        # the rays in flight (rows of go) and their compact state: their row of the segment arrays, u, the
        # ratio-tracking weight, and their current segment (its majorant, its optical depth at the end, and
        # t = a + u / sigma there)
        rows = np.arange(go.size)
        srow = np.searchsorted(walk, same[go]) if shared else rows
        u = rng.exponential(1.0, size=go.size)  # the first tentative collision; past the end: no collision at all
        first = np.flatnonzero(u < total[srow])  # (before the state is built: most camera rays leave here)
        rows, srow, u = rows[first], srow[first], u[first]
        o_a, d_a, w = o[go[rows]], d[go[rows]], np.ones(rows.size)
        sk, endc, a = np.zeros(rows.size), np.full(rows.size, -1.0), np.zeros(rows.size)
        ck = np.zeros(rows.size)  # the control of the current segment (residual ratio tracking)
        iters = 0
        while rows.size:
            iters += 1
            if iters > _MAX_ITER:
                raise VolkitError("tracking did not finish; is sigma_max far too small for the chord length?")
            if iters > 1:
                u += rng.exponential(1.0, size=rows.size)
                inside = u < total[srow]
                if not inside.all():
                    if mode != "delta":
                        weight[go[rows[~inside]]] = w[~inside]
                        w = w[inside]
                    if residual:
                        ck = ck[inside]
                    rows, srow, u, o_a, d_a, sk, endc, a = (x[inside] for x in (rows, srow, u, o_a, d_a, sk, endc, a))
                    if not rows.size:
                        break
            moved = np.flatnonzero(u > endc)  # past the current segment: find the one where C reaches u
            if moved.size:
                r = srow[moved]
                k = np.count_nonzero(cum[r] < u[moved, None], axis=1)
                sk[moved], endc[moved] = smaj[r, k], cum[r, k]
                a[moved] = edges[r, k] - (cum[r, k] - tau[r, k]) / sk[moved]
                if residual:
                    ck[moved] = cseg[r, k]
            t = a + u / sk
            v, s, e = field(o_a + t[:, None] * d_a)
            if residual:
                dev = np.abs(s - ck)
                if np.any(dev > sk * (1 + 1e-9) + 1e-12 * ck):
                    i = int(np.argmax(dev / sk))
                    where = "sigma_r" if grid is None else "of its brick"
                    raise VolkitError(f"|sigma_t - sigma_c| = {dev[i]:.4g} exceeds the residual majorant {where} = "
                                      f"{sk[i]:.4g} (sigma_t = {s[i]:.4g}, control sigma_c = {ck[i]:.4g}); residual "
                                      f"ratio tracking is biased then: raise the residual majorant to at least "
                                      f"{dev.max():.4g} (see volkit.montecarlo.residual_grid)")
                w *= 1.0 - (s - ck) / sk
                continue
            if np.any(s > sk * (1 + 1e-9)):
                i = int(np.argmax(s / sk))
                where = "sigma_max" if grid is None else "of its brick"
                raise VolkitError(f"sigma_t = {s[i]:.4g} exceeds the majorant {where} = {sk[i]:.4g}; tracking is biased "
                                  f"then: raise sigma_max to at least {s.max():.4g} (see volkit.montecarlo.majorant)"
                                  + ("" if grid is None else ", or build the grid with volkit.montecarlo.majorant_grid"))
            if mode == "ratio":
                w *= 1.0 - s / sk
                continue
            real = rng.random(rows.size) < s / sk
            if real.any():
                hit = go[rows[real]]
                collided[hit], t_hit[hit], value[hit], sigma[hit] = True, t[real], v[real], s[real]
                if e is not None:
                    emission[hit] = e[real]
                stay = ~real
                rows, srow, u, o_a, d_a, sk, endc, a = (x[stay] for x in (rows, srow, u, o_a, d_a, sk, endc, a))
        if residual:  # the control's optical depth, in closed form over each ray's segments
            weight[go] *= np.exp(-np.sum(cseg * np.diff(edges, axis=1), axis=1))
    return collided, t_hit, value, sigma, emission, weight


def free_flight(field, origins, directions, t_enter, t_exit, sigma_max, rng, _same=None):
    """Sample each ray's first real collision by delta tracking.

    Parameters
    ----------
    field : callable
        ``field(points (M, 3)) -> (value, sigma_t, emission)``, the classified medium.
    origins, directions : array_like, shape (N, 3)
        The rays ``origin + t * direction`` (unit directions: ``t`` is a distance).
    t_enter, t_exit : array_like, shape (N,)
        The segment of each ray to track.
    sigma_max : float or MajorantGrid
        A majorant, positive and finite: at least ``sigma_t`` everywhere on the segments (the tracking is
        unbiased only then); or local majorants, one per brick (:func:`majorant_grid`).
    rng : numpy.random.Generator or int
        A seeded generator, or the seed of one.

    Returns
    -------
    collided : (N,) bool, False where the ray left the segment first
    t : (N,) collision distance (``t_exit`` for escaped rays)
    value, sigma_t, emission : the field at the collision (zeros where escaped)
    """
    rng = _check_rng(rng)
    c, t, v, s, e, _ = _track(field, origins, directions, t_enter, t_exit, sigma_max, rng, "delta", _same)
    return c, t, v, s, e


def delta_tracking_transmittance(field, origins, directions, t_enter, t_exit, sigma_max, rng):
    """Unbiased binary estimates of T: 1 where the ray escapes without a real collision, else 0.

    Parameters
    ----------
    field, origins, directions, t_enter, t_exit, sigma_max, rng :
        As in :func:`free_flight`: the medium, the rays' segments, a majorant of ``sigma_t`` and the random numbers.

    Returns
    -------
    ndarray of float64, shape (N,)
        One estimate per ray, 0 or 1; their mean converges to the transmittance of the segment.
    """
    rng = _check_rng(rng)
    c, *_ = _track(field, origins, directions, t_enter, t_exit, sigma_max, rng, "delta")
    return (~c).astype(np.float64)


def ratio_tracking_transmittance(field, origins, directions, t_enter, t_exit, sigma_max, rng):
    """Ratio tracking (Cramer 1978; Novak et al. 2014): ``prod (1 - sigma_t / sigma_max)`` over tentative collisions.

    Parameters
    ----------
    field, origins, directions, t_enter, t_exit, sigma_max, rng :
        As in :func:`free_flight`: the medium, the rays' segments, a majorant of ``sigma_t`` and the random numbers.

    Returns
    -------
    ndarray of float64, shape (N,)
        One estimate per ray in [0, 1], unbiased for the transmittance, with less variance than delta tracking's.
    """
    rng = _check_rng(rng)
    *_, w = _track(field, origins, directions, t_enter, t_exit, sigma_max, rng, "ratio")
    return w


def _residual_pair(control, residual):
    """``(control, residual)`` checked: two finite constants >= 0, or two :class:`MajorantGrid` of the same bricks
    (a constant beside a grid becomes a grid of its bricks)."""
    grids = [g for g in (control, residual) if isinstance(g, MajorantGrid)]
    out = []
    for name, g in (("control", control), ("residual", residual)):
        if isinstance(g, MajorantGrid):
            out.append(g)
            continue
        try:
            g = float(g)
        except (TypeError, ValueError):
            raise VolkitError(f"{name} must be a number or a volkit.montecarlo.MajorantGrid, got {type(g).__name__}") from None
        if not (np.isfinite(g) and g >= 0):
            raise VolkitError(f"the {name} extinction must be finite and >= 0, got {g!r}")
        out.append(MajorantGrid(np.full(grids[0].sigma.shape, g), grids[0].brick, grids[0].volume) if grids else g)
    c, r = out
    if isinstance(c, MajorantGrid) and (c.sigma.shape != r.sigma.shape or c.brick != r.brick or c.volume is not r.volume):
        raise VolkitError("the control and residual grids must share their bricks (build both with "
                          "volkit.montecarlo.residual_grid)")
    return c, r


def residual_ratio_tracking_transmittance(field, origins, directions, t_enter, t_exit, control, residual, rng):
    """Residual ratio tracking (Novak et al. 2014): ``exp(-tau_c) prod (1 - (sigma_t - sigma_c) / sigma_r)``.

    Split the extinction into a control ``sigma_c``, whose optical depth ``tau_c`` along the segment is
    known in closed form, and the residual ``sigma_t - sigma_c``; then ``T = exp(-tau_c) T_r`` with
    ``T_r`` the transmittance of the residual, estimated by ratio tracking against a residual majorant
    ``sigma_r >= |sigma_t - sigma_c|``: tentative collisions at rate ``sigma_r``, each weighing
    ``1 - (sigma_t - sigma_c) / sigma_r``. Unbiased for any control; the relative variance is
    ``exp(int (sigma_t - sigma_c)^2 / sigma_r dt) - 1`` (a Poisson process of rate ``sigma_r``), against
    ratio tracking's ``exp(int sigma_t^2 / sigma_max dt) - 1``: in a thick medium with a small variation
    about the control it stays small where ratio tracking's explodes, and it costs ``tau_r = int sigma_r``
    field evaluations instead of ``int sigma_max``. Where ``sigma_t = sigma_c`` exactly (``sigma_r = 0``)
    the estimate is exact, with no field evaluation at all.

    Parameters
    ----------
    field, origins, directions, t_enter, t_exit, rng :
        As in :func:`free_flight`: the medium, the rays' segments and the random numbers.
    control : float or MajorantGrid
        The control extinction ``sigma_c >= 0``: a constant, or one per brick (:func:`residual_grid`:
        each brick's minimum of ``sigma_t``).
    residual : float or MajorantGrid
        The residual majorant ``sigma_r >= |sigma_t - sigma_c|`` everywhere on the segments, >= 0; per
        brick, the same bricks as ``control``. A tentative collision that meets a larger deviation is
        refused (the estimate would be biased); where ``sigma_r = 0`` there are no collisions, so no
        deviation can be seen there: build both with :func:`residual_grid` (or :func:`tracking_residuals`).

    Returns
    -------
    ndarray of float64, shape (N,)
        One estimate per ray, unbiased for the transmittance of the segment (in ``[0, exp(-tau_c)]`` when
        the control is a minorant, as :func:`residual_grid`'s is).

    References
    ----------
    J. Novak, A. Selle, W. Jarosz, "Residual ratio tracking for estimating attenuation in participating
    media", ACM Transactions on Graphics 33(6) (SIGGRAPH Asia), 179:1-179:11, 2014.
    """
    rng = _check_rng(rng)
    control, residual = _residual_pair(control, residual)
    *_, w = _track(field, origins, directions, t_enter, t_exit, residual, rng, "residual", control=control)
    return w


def _orthonormal(w):
    """Two unit vectors completing ``w`` (unit, (N, 3)) to an orthonormal frame (Duff et al. 2017)."""
    sign = np.where(w[:, 2] >= 0, 1.0, -1.0)
    a = -1.0 / (sign + w[:, 2])
    b = w[:, 0] * w[:, 1] * a
    u = np.stack([1.0 + sign * w[:, 0] ** 2 * a, sign * b, -sign * w[:, 0]], axis=1)
    v = np.stack([b, sign + w[:, 1] ** 2 * a, -w[:, 1]], axis=1)
    return u, v


def sample_henyey_greenstein(directions, g: float, rng):
    """New propagation directions whose cosine with ``directions`` follows Henyey-Greenstein(g).

    Inverse-CDF sampling: ``cos = (1 + g^2 - ((1 - g^2) / (1 - g + 2 g xi))^2) / (2 g)``,
    uniform in [-1, 1] for g = 0 (isotropic).

    Parameters
    ----------
    directions : array_like, shape (N, 3)
        Unit propagation directions before scattering.
    g : float
        Mean cosine of the phase function, in (-1, 1): 0 isotropic, > 0 forward scattering.
    rng : numpy.random.Generator
        Two uniform numbers per direction are drawn (the cosine, then the azimuth).

    Returns
    -------
    ndarray of float64, shape (N, 3)
        Unit directions after scattering, azimuth uniform about each incoming direction.
    """
    d = np.asarray(directions, dtype=np.float64)
    n = len(d)
    xi = rng.random(n)
    if abs(g) < 1e-6:
        cos = 1.0 - 2.0 * xi
    else:
        sq = (1.0 - g * g) / (1.0 - g + 2.0 * g * xi)
        cos = (1.0 + g * g - sq * sq) / (2.0 * g)
    cos = np.clip(cos, -1.0, 1.0)
    sin = np.sqrt(np.maximum(0.0, 1.0 - cos * cos))
    phi = 2.0 * np.pi * rng.random(n)
    u, v = _orthonormal(d)
    return (sin * np.cos(phi))[:, None] * u + (sin * np.sin(phi))[:, None] * v + cos[:, None] * d


@dataclass(frozen=True)
class PathTracePass(registry.MarchSpec):
    """One pass of the GPU path tracer, as a marcher value (``march=`` of :func:`volkit.gpu.render`).

    GPU twin: ``glsl/march_path.glsl`` (its uniforms: ``volkit.gpu._marchers`` row ``path_trace``). It
    computes, in every pixel, samples ``first[pixel] .. spp - 1`` of :func:`path_trace`'s estimator until
    the pixel's loop budget is spent, and returns their sums (``info["sums"]``, ``info["sums2"]``,
    ``info["done"]``); :func:`path_trace` runs passes until every sample is done. On the CPU the whole
    estimator is :func:`path_trace` itself, so calling the value as a CPU marcher is refused.

    Parameters
    ----------
    spp : int
        Samples per pixel in all (>= 1).
    max_bounces : int
        Collisions per path (>= 1).
    seed : int
        Sample ``s`` of pixel ``p`` draws from a hash of (seed, p, s).
    sigma_max : float
        The majorant (checked by :func:`checked_majorant`), positive.
    budget : int
        Loop iterations a pixel may take in this pass (``Renderer.loop_budget()``), >= 1.
    first : (height, width) int array
        Per pixel the first sample index of this pass (row 0 at the top); read-only.
    majorants : MajorantGrid or None
        Local majorants (:func:`majorant_grid`), uploaded as a 3-D texture; None: ``sigma_max``
        everywhere (a grid of one brick).
    residuals : (MajorantGrid, MajorantGrid) or None
        The shadow rays' controls and residual majorants (:func:`gpu_tracking_residuals`) on the bricks
        of ``majorants``: the shadow rays use residual ratio tracking; None: ratio tracking.
    """

    spp: int
    max_bounces: int
    seed: int
    sigma_max: float
    budget: int
    first: np.ndarray = _field(compare=False, repr=False)
    majorants: MajorantGrid | None = _field(default=None, compare=False, repr=False)
    residuals: tuple | None = _field(default=None, compare=False, repr=False)
    kind: ClassVar[str] = "path_trace"
    jitters: ClassVar[bool] = False

    def __post_init__(self):
        for name in ("spp", "max_bounces", "budget"):
            if int(getattr(self, name)) < 1:
                raise VolkitError(f"PathTracePass: {name} must be >= 1, got {getattr(self, name)!r}")
            object.__setattr__(self, name, int(getattr(self, name)))
        object.__setattr__(self, "seed", check_seed(self.seed))
        smax = float(self.sigma_max)
        if not (np.isfinite(smax) and smax > 0):
            raise VolkitError(f"PathTracePass: sigma_max must be a positive finite majorant, got {self.sigma_max!r}")
        object.__setattr__(self, "sigma_max", smax)
        first = np.array(self.first, dtype=np.int64)
        if first.ndim != 2 or np.any(first < 0):
            raise VolkitError("PathTracePass: first must be a (height, width) array of sample indices >= 0")
        first.setflags(write=False)
        object.__setattr__(self, "first", first)
        if self.majorants is not None and not isinstance(self.majorants, MajorantGrid):
            raise VolkitError(f"PathTracePass: majorants must be a volkit.montecarlo.MajorantGrid or None, "
                              f"got {type(self.majorants).__name__}")
        if self.residuals is not None:
            pair = tuple(self.residuals) if isinstance(self.residuals, (tuple, list)) else ()
            shape = (1, 1, 1) if self.majorants is None else self.majorants.sigma.shape
            if len(pair) != 2 or not all(isinstance(g, MajorantGrid) and g.sigma.shape == shape for g in pair):
                raise VolkitError("PathTracePass: residuals must be (control, residual) MajorantGrids on the bricks of "
                                  "the majorants (volkit.montecarlo.gpu_tracking_residuals), or None")
            object.__setattr__(self, "residuals", pair)

    def _label(self) -> dict:
        return {"spp": self.spp, "max_bounces": self.max_bounces}

    def __call__(self, field, origins, directions, t_enter, t_exit, step, background, *, threshold=0.0, jitter=None,
                 record=False):
        raise VolkitError("a PathTracePass is one pass of the GPU path tracer; on the CPU call "
                          "volkit.montecarlo.path_trace(scene, ...) (backend='cpu')")


GPU_BRICK = 8  # cells per brick of the GPU tracker's majorant grid (on llvmpipe, smoke_lit: 1.34x the global speed, 4: 1.16x)


def gpu_majorant_grid(scene, twin, classify="post", reconstruct="trilinear", brick=None) -> MajorantGrid:
    """The local majorants the GPU path tracer uses: :func:`majorant_grid` of what the GPU classifies, with margins.

    The GPU samples ``twin``'s tabulated transfer function (:func:`volkit.gpu.cpu_twin`) in float32,
    so each brick's bound also covers one voxel around it (a point that rounding places across a
    brick face) and value ranges widened by ``1e-5`` of the data's range (float32 values at the
    nodes). Pre-classification: the bound of both the twin's and the scene's own classified nodes
    (the GPU's texture classifies the nodes with the scene's transfer function).

    Parameters
    ----------
    scene, twin : volkit.Scene (the scene and its CPU twin)
    classify, reconstruct : str
    brick : int (default :data:`GPU_BRICK`)

    Returns
    -------
    MajorantGrid
    """
    brick = GPU_BRICK if brick is None else int(brick)
    lo, hi = twin.volume.range
    grid = majorant_grid(twin, classify, reconstruct, brick, apron=1, slack=1e-5 * max(hi - lo, 1e-300))
    if classify == "pre":
        own = majorant_grid(Scene(twin.volume, scene.transfer, scene.camera), classify, reconstruct, brick, apron=1)
        grid = MajorantGrid(np.maximum(grid.sigma, own.sigma) * (1 + 1e-6), brick, twin.volume)
    return grid


def gpu_tracking_residuals(scene, twin, majorants, classify="post", reconstruct="trilinear"):
    """The controls and residual majorants of the GPU's residual ratio tracking, with float32 margins.

    :func:`tracking_residuals` on the bricks of ``majorants`` (the GPU's grid, :func:`gpu_majorant_grid`,
    or one brick), with the same one-voxel apron and value slack, the minimum over what the twin and the
    scene classify (pre-classification), and each residual widened by ``1e-5`` of its brick's majorant:
    the GPU's float32 ``sigma_t`` lies within a few ulp (``6e-8`` each) of the values bounded here, so
    ``|sigma_t - sigma_c| <= sigma_r`` holds on the GPU too, also where a brick is constant (a residual of
    ``1e-5 sigma_max`` there: almost no collisions).

    Parameters
    ----------
    scene, twin : volkit.Scene (the scene and its CPU twin, :func:`volkit.gpu.cpu_twin`)
    majorants : MajorantGrid
    classify, reconstruct : str

    Returns
    -------
    control, residual : MajorantGrid
    """
    lo, hi = twin.volume.range
    slack = 1e-5 * max(hi - lo, 1e-300)
    control, residual = tracking_residuals(twin, majorants, classify, reconstruct, apron=1, slack=slack, margin=1e-5)
    if classify == "pre":
        own, _ = tracking_residuals(Scene(twin.volume, scene.transfer, scene.camera), majorants, classify, reconstruct,
                                    apron=1)
        c = np.minimum(control.sigma, own.sigma) * (1 - 1e-6)
        control = MajorantGrid(c, control.brick, control.volume)
        residual = MajorantGrid(majorants.sigma * (1 + 1e-5) - c, control.brick, control.volume)
    return control, residual


def _gpu_path_trace(scene, width, height, spp, max_bounces, seed, reconstruct, classify, smax, budget=None, clip=None,
                    residuals=None):
    """The GPU path tracer's passes (see :func:`path_trace`); ``smax`` is the checked majorant.

    ``smax``: a constant (the global majorant) or a :class:`MajorantGrid` (local majorants).
    Sample ``s`` of a pixel draws its random numbers from a hash of (seed, pixel, s)
    (``glsl/march_path.glsl``), so its value does not depend on the pass computing it.
    Each pass runs every pixel that is not done from its next sample index until the
    shader's loop budget is spent (``budget``: the renderer's ``loop_budget()`` by
    default, below llvmpipe's cap of 65535 iterations per pixel there); the sample in
    flight then is dropped and redone in the next pass. Every sample index
    ``0 .. spp - 1`` is computed exactly once, whatever the passes: the estimate is
    the same as in one pass. ``residuals``: the shadow rays' (control, residual) grids
    (:func:`gpu_tracking_residuals`), None for ratio tracking.
    """
    gpu = registry.engine("gpu")  # by name: a stage module imports no engine
    t0 = time.perf_counter()
    budget = int(budget or gpu.default_renderer().loop_budget())
    grid = smax if isinstance(smax, MajorantGrid) else MajorantGrid.constant(scene.volume, smax)
    first = np.zeros((height, width), dtype=np.int64)
    sums, sums2 = np.zeros((height, width, 3)), np.zeros((height, width, 3))
    passes, seen = 0, 0.0
    while np.any(first < spp):
        spec = PathTracePass(spp=spp, max_bounces=max_bounces, seed=int(seed), sigma_max=max(grid.maximum, 1e-12),
                             budget=budget, first=first, majorants=grid, residuals=residuals)
        img = gpu.render(scene, width, height, reconstruct=reconstruct, classify=classify, march=spec, clip=clip)
        info = img.info
        check_residual_ratio(info["residual_ratio"])
        check_majorant_ratio(info["majorant_ratio"], grid)
        seen = max(seen, info["majorant_ratio"])
        if np.any((info["done"] == 0) & (first < spp)):
            raise VolkitError(f"one path of this scene needs more loop iterations than the GPU driver allows a pixel "
                              f"({info['budget']}, llvmpipe's cap); lower max_bounces or use backend='cpu'")
        sums, sums2, first, passes = sums + info["sums"], sums2 + info["sums2"], first + info["done"], passes + 1
    mean = sums / spp
    var = np.maximum(sums2 / spp - mean * mean, 0.0) * spp / max(spp - 1, 1)
    img.radiance = mean
    for key in ("sums", "sums2", "done"):
        del img.info[key]
    local = grid.sigma.size > 1
    img.info.update(spp=spp, seed=seed, passes=passes, seconds=time.perf_counter() - t0, stderr=np.sqrt(var / spp),
                    majorant_ratio=seen, majorants="local" if local else "global", sigma_max=grid.maximum,
                    transmittance="ratio" if residuals is None else "residual")
    del img.info["residual_ratio"]
    if not local:
        img.info["sigma_seen"] = seen * grid.maximum  # the largest sigma_t met
    return img


def sample_cosine(normals, rng):
    """Directions about unit ``normals`` (N, 3) with density ``cos(theta) / pi`` (Malley's method).

    Parameters
    ----------
    normals : (N, 3)
    rng : numpy.random.Generator

    Returns
    -------
    (N, 3) unit directions in the normals' hemispheres
    """
    n = np.asarray(normals, dtype=np.float64)
    xi1, xi2 = rng.random(len(n)), rng.random(len(n))
    r, phi = np.sqrt(xi1), 2.0 * np.pi * xi2
    u, v = _orthonormal(n)
    return (r * np.cos(phi))[:, None] * u + (r * np.sin(phi))[:, None] * v + np.sqrt(1.0 - xi1)[:, None] * n


def _surface_event(scene, paths, t, index, normal, o, d, L, beta, transmit, rng, bounce):
    """Paths ``paths`` reach a surface at ``t``: score its light (next-event estimation) and maybe bounce.

    The light is :func:`volkit.surface.shade` with ratio-tracked shadow rays: the
    marcher's surface radiance, estimated. A bouncing path continues in a
    cosine-distributed direction with weight ``f cos / pdf = pi f`` (``albedo``
    for Lambert), under the same Russian roulette as a medium collision.
    Updates ``L``, ``beta``, ``o`` and ``d`` in place; returns the paths that go on.
    """
    if not paths.size:
        return paths
    x = o[paths] + t[:, None] * d[paths]
    to_eye = -d[paths]
    L[paths] += beta[paths] * _surface.shade(scene.surfaces, index, x, normal, to_eye, scene.lights, transmit)
    if not bounce:
        return paths[:0]
    n = np.where((np.sum(normal * to_eye, axis=1) < 0)[:, None], -normal, normal)  # the side the path arrived on
    wi = sample_cosine(n, rng)
    f = np.zeros((len(paths), 3))
    for i, sf in enumerate(scene.surfaces):
        sel = index == i
        if sel.any():
            f[sel] = sf.material(n[sel], wi[sel], to_eye[sel])
    scattered = beta[paths] * np.pi * f
    q = np.minimum(scattered.max(axis=1), 1.0)
    cont = rng.random(len(paths)) < q
    keep = paths[cont]
    beta[keep] = scattered[cont] / q[cont, None]
    o[keep] = x[cont]
    d[keep] = wi[cont]
    return keep


CPU_BRICK = 8  # cells per brick of the numpy tracker's majorant grid (at most; small volumes get 4 bricks per axis)


def _cpu_brick(volume) -> int:
    return int(np.clip((max(volume.shape) - 1) // 4, 1, CPU_BRICK))

MAJORANTS = ("local", "global")  # path_trace(majorants=...): one majorant per brick, or one for the volume
TRANSMITTANCE = ("ratio", "residual")  # path_trace(transmittance=...): the shadow rays' estimator


def _check_transmittance(transmittance):
    if transmittance not in TRANSMITTANCE:
        raise VolkitError(f"transmittance must be one of {', '.join(map(repr, TRANSMITTANCE))} (the shadow rays' "
                          f"estimator: ratio tracking, or residual ratio tracking), got {transmittance!r}")


def tracking_residuals(scene, majorants, classify="post", reconstruct="trilinear", apron=0, slack=0.0, margin=0.0):
    """The control and residual grids for residual ratio tracking on the bricks of ``majorants``.

    Per brick of ``majorants`` (a :class:`MajorantGrid`: local bricks, or one brick for a global
    majorant) the control is the minorant (:func:`minorant_grid`) and the residual majorant
    ``sigma_max - sigma_c`` with ``sigma_max`` the brick's majorant in ``majorants`` (so a larger
    user majorant widens the residual too), plus ``margin`` times ``sigma_max`` (the GPU's float32
    rounding of ``sigma_t``).

    Parameters
    ----------
    scene : volkit.Scene
    majorants : MajorantGrid
        The free-flight majorants whose bricks the shadow rays walk.
    classify, reconstruct, apron, slack : as for :func:`residual_grid`
    margin : float
        Added to each residual, relative to its brick's majorant.

    Returns
    -------
    control, residual : MajorantGrid
        Of the same bricks as ``majorants``.
    """
    control = minorant_grid(scene, classify, reconstruct, majorants.brick, apron, slack)
    if control.sigma.shape != majorants.sigma.shape:  # one brick (a global majorant): the volume's minorant
        control = MajorantGrid(np.full(majorants.sigma.shape, control.sigma.min()), majorants.brick, majorants.volume)
    c = np.minimum(control.sigma, majorants.sigma)
    r = np.maximum(majorants.sigma - c, 0.0) + margin * majorants.sigma
    return MajorantGrid(c, majorants.brick, majorants.volume), MajorantGrid(r, majorants.brick, majorants.volume)



def path_trace(scene, width=64, height=64, *, spp=16, max_bounces=8, seed=0, reconstruct="trilinear",
               classify="post", sigma_max=None, majorants="local", batch=1 << 18, progress=None, backend="cpu",
               clip=None, transmittance="ratio"):
    """Render a scene by volumetric path tracing (see the module notes).

    Parameters
    ----------
    scene : volkit.Scene (lights and an albedo make the medium scatter)
    spp : samples (paths) per pixel
    max_bounces : collisions per path; 1 = emission plus single scattering
    seed : every random number comes from ``np.random.default_rng(seed)``
    sigma_max : float, optional
        A constant majorant (then no grid is used); a value below :func:`majorant` is refused
        (:func:`checked_majorant`).
    majorants : "local" or "global"
        Without ``sigma_max``: "local" tracks with one majorant per brick (:func:`majorant_grid`,
        fewer null collisions where the medium is thin), "global" with :func:`majorant` everywhere.
        The estimate's mean is the same; the time per sample is not.
    transmittance : "ratio" or "residual"
        The shadow rays' estimator: ratio tracking against the majorants (the default), or residual
        ratio tracking (:func:`residual_ratio_tracking_transmittance`) with each brick's minimum
        extinction as the control and the rest of its majorant as the residual majorant
        (:func:`tracking_residuals`): the same mean, less variance and fewer field evaluations where
        the extinction varies little within a brick (thick smoke).
    backend : "cpu" (numpy) or "gpu" (the fragment-shader twin: the same estimator
        with its own random numbers, so the two agree statistically, not bitwise)
    clip : list of planes ``(normal, offset)``, optional
        Cut-aways (:mod:`volkit.clip`): every path segment and shadow ray is clipped to the kept
        region, so the removed medium neither scatters nor shadows.
    batch : int
        CPU: paths traced together (2^18 by default: larger arrays amortise numpy's per-call cost;
        about 100 MB at the default, measured). The random streams, not the estimate, depend on it.

    Returns
    -------
    volkit.Image
        ``radiance`` is the per-pixel mean; ``info["stderr"]`` (H, W, 3) the
        standard error of that mean (sample standard deviation / sqrt(spp)).
    """
    if not isinstance(scene, Scene):
        raise VolkitError(f"path_trace expects a volkit.Scene, got {type(scene).__name__}")
    width, height = check_image_size(width, height)
    spp, max_bounces = int(spp), int(max_bounces)
    if spp < 1 or max_bounces < 1:
        raise VolkitError("spp and max_bounces must be >= 1")
    seed = check_seed(seed)
    planes = _clip.clip_planes(clip)
    if scene.volume.channels == 1 and getattr(scene.transfer, "rgb_extinction", False):
        raise rgb_extinction_error(scene.transfer, "the path tracer samples free flights against one extinction: "
                                   "render it with volkit.render(march='front_to_back') or give it a scalar sigma_t")
    if majorants not in MAJORANTS:
        raise VolkitError(f"majorants must be one of {', '.join(map(repr, MAJORANTS))}, got {majorants!r}")
    _check_transmittance(transmittance)
    local = sigma_max is None and majorants == "local"
    if backend == "gpu":
        gpu = registry.engine("gpu")  # by name: a stage module imports no engine

        if not (isinstance(reconstruct, str) and isinstance(classify, str)):
            raise VolkitError("the GPU path tracer takes stage names (reconstruct, classify), not Python functions")
        twin = gpu.cpu_twin(scene)  # the GPU's tabulated classification
        smax = checked_majorant(twin, sigma_max, classify, reconstruct)
        if local:
            smax = gpu_majorant_grid(scene, twin, classify, reconstruct)
        residuals = None
        if transmittance == "residual":
            grid = smax if isinstance(smax, MajorantGrid) else MajorantGrid.constant(scene.volume, smax)
            residuals = gpu_tracking_residuals(scene, twin, grid, classify, reconstruct)
        return _gpu_path_trace(scene, width, height, spp, max_bounces, seed, reconstruct, classify, smax, clip=clip,
                               residuals=residuals)
    if backend != "cpu":
        raise VolkitError(f"unknown backend {backend!r}; choose 'cpu' or 'gpu'")
    rng = np.random.default_rng(int(seed))
    recon = _reconstruct.get_filter(reconstruct)
    cls = _classify.get_classifier(classify)
    vol, tf = scene.volume, scene.transfer
    sigma_max = checked_majorant(scene, sigma_max, classify, reconstruct)  # 1e-12 for an empty medium
    maj = majorant_grid(scene, classify, reconstruct, _cpu_brick(vol)) if local else sigma_max  # what the trackers use
    if transmittance == "residual":  # the shadow rays' controls and residual majorants, on the trackers' bricks
        control, resid = tracking_residuals(scene, maj if local else MajorantGrid.constant(vol, sigma_max), classify,
                                            reconstruct)

    def field(p):
        return cls(vol, tf, p, recon)

    if cls is _classify.post and tf.points is not None:  # piecewise linear: sigma_t alone, emission at collisions
        tf_values, tf_sigma = tf.points[0], tf.points[1]

        def tracked(p):  # the same sigma_t as field(p) (classify.post, np.interp of the control points)
            value = recon(vol, p)
            return value, np.interp(value, tf_values, tf_sigma), None

        def emission_at(v):
            return tf(v)[1]
    else:
        tracked, emission_at = field, None

    lower, upper = vol.bounds
    phase = scene.phase or _light.isotropic
    g = float(getattr(phase, "g", 0.0))
    sources = [l for l in scene.lights if not isinstance(l, _light.AmbientLight)] if scene.lit else []
    ambient = sum((l.radiance for l in scene.lights if isinstance(l, _light.AmbientLight)), np.zeros(3)) if scene.lit else np.zeros(3)
    bg = np.asarray(scene.background)

    def transmit(x, to_light, dist):  # ratio-tracked (or residual ratio-tracked) shadow rays through the (clipped) medium
        te2, tx2 = _clip.clip_interval(x, to_light, *_march.intersect_box(x, to_light, lower, upper), planes)
        if transmittance == "residual":
            return residual_ratio_tracking_transmittance(tracked, x, to_light, te2, np.minimum(tx2, dist), control,
                                                         resid, rng)
        return ratio_tracking_transmittance(tracked, x, to_light, te2, np.minimum(tx2, dist), maj, rng)

    def segment(o_a, d_a):  # each ray's medium: the box, the cut-aways, up to the first surface
        te, tx = _clip.clip_interval(o_a, d_a, *_march.intersect_box(o_a, d_a, lower, upper), planes)
        ts, si, sn = _surfaces.first_hit(scene.surfaces, o_a, d_a)  # all inf without surfaces
        if scene.surfaces:
            tx = np.maximum(np.minimum(tx, ts), te)  # the medium ends at the first surface
        return te, tx, ts, si, sn

    o_all, d_all = scene.camera.rays(width, height)
    o_all, d_all = o_all.reshape(-1, 3), d_all.reshape(-1, 3)
    camera = segment(o_all, d_all)  # per pixel: every sample of a pixel starts on the same camera ray
    npix = width * height
    total = npix * spp
    acc = np.zeros((npix, 3))
    acc2 = np.zeros((npix, 3))
    bar = _Progress(total, sys.stderr.isatty() if progress is None else progress)
    t0 = time.perf_counter()
    for s in range(0, total, batch):
        ids = np.arange(s, min(s + batch, total)) % npix  # path -> pixel
        o, d = o_all[ids].copy(), d_all[ids].copy()
        L = np.zeros((len(ids), 3))
        beta = np.ones((len(ids), 3))  # path throughput
        alive = np.arange(len(ids))
        first = (ids - s) % npix if len(ids) > npix else None  # path -> the batch's first path of its pixel
        for bounce in range(max_bounces):
            o_a, d_a = o[alive], d[alive]
            te, tx, ts, si, sn = (x[ids] for x in camera) if bounce == 0 else segment(o_a, d_a)
            same = first if bounce == 0 else None  # the camera rays: one per pixel, its bricks walked once
            hit, t, v, sig, emi = free_flight(tracked, o_a, d_a, te, tx, maj, rng, _same=same)
            if emission_at is not None and hit.any():
                emi[hit] = emission_at(v[hit])
            on_surface = ~hit & np.isfinite(ts)
            if bounce == 0:  # the backdrop, seen directly
                esc = alive[~hit & ~on_surface]
                L[esc] += beta[esc] * bg
            bounced = _surface_event(scene, alive[on_surface], ts[on_surface], si[on_surface], sn[on_surface], o, d, L,
                                     beta, transmit, rng, bounce + 1 < max_bounces)
            alive, t, v, emi = alive[hit], t[hit], v[hit], emi[hit]
            if not alive.size or not scene.lit:
                if alive.size:  # an unlit medium: emission, then the path ends
                    L[alive] += beta[alive] * emi
                alive = bounced
                if not alive.size:
                    break
                continue
            d_h = d_a[hit]
            x = o_a[hit] + t[:, None] * d_h
            L[alive] += beta[alive] * emi
            albedo = tf.albedo(v)
            direct = np.broadcast_to(ambient, (len(alive), 3)).copy()
            for lt in sources:
                to_light, dist, E = lt.incident(x)
                T = transmit(x, to_light, dist) * _surfaces.visibility(scene.surfaces, x, to_light, dist)
                direct += (phase(np.sum(to_light * d_h, axis=1)) * T)[:, None] * E
            L[alive] += beta[alive] * albedo * direct
            if bounce + 1 == max_bounces:
                break
            # Russian roulette: continue with the largest channel of the throughput after this collision and
            # divide by it (pbrt's rule), so every channel's weight stays <= 1 and its variance finite
            # (on the mean albedo a channel with a_c^2 > mean grew without bound)
            scattered = beta[alive] * albedo
            q = np.minimum(scattered.max(axis=1), 1.0)
            cont = rng.random(len(alive)) < q
            keep = alive[cont]
            beta[keep] = scattered[cont] / q[cont, None]
            o[keep] = x[cont]
            d[keep] = sample_henyey_greenstein(d[keep], g, rng)
            alive = np.concatenate([keep, bounced])
        for c in range(3):  # per pixel sums of L and L^2 (a path -> pixel map with repeats: bincount, not +=)
            acc[:, c] += np.bincount(ids, weights=L[:, c], minlength=npix)
            acc2[:, c] += np.bincount(ids, weights=L[:, c] * L[:, c], minlength=npix)
        bar.update(min(s + batch, total))
    bar.close()
    mean = acc / spp
    var = np.maximum(acc2 / spp - mean * mean, 0.0) * spp / max(spp - 1, 1)
    info = dict(spp=spp, max_bounces=max_bounces, seed=seed, sigma_max=sigma_max, seconds=time.perf_counter() - t0,
                majorants="local" if local else "global", transmittance=transmittance,
                backend="cpu-montecarlo", stderr=np.sqrt(var / spp).reshape(height, width, 3))
    zeros = np.zeros((height, width))
    return Image(mean.reshape(height, width, 3), zeros, zeros.astype(np.int64), zeros, post=_post.default, info=info)
