"""Ray marching stage: integrate emission and absorption along rays.

A marcher has the signature::

    march(field, origins, directions, t_enter, t_exit, step, background,
          *, threshold=1e-3, jitter=None, record=False) -> MarchResult

* ``field(points) -> (value, sigma_t, emission)`` evaluates the classified
  volume at world points ``(M, 3)`` (the reconstruction and classification
  stages composed; see :func:`volkit.render`). A field flagged
  ``field.needs_direction = True`` (a lit field, :mod:`volkit.light`) is
  called as ``field(points, directions)`` with each sample's ray direction;
* ``origins``, ``directions``: ``(N, 3)`` rays, unit directions;
* ``t_enter``, ``t_exit``: ``(N,)`` ray parameters where each ray enters and
  leaves the volume (:func:`intersect_box`); rays with ``t_exit <= t_enter``
  miss and return the background;
* ``step``: the sample distance in world units;
* ``background``: RGB radiance behind the volume;
* ``threshold``: early ray termination, see below (0 disables it);
* ``jitter``: ``(N,)`` offsets ``u`` in ``[0, 1)`` that shift each ray's
  sample grid (see :func:`interval_edges`), or None.

Sample positions (shared by every marcher, the per-ray trace and the GPU
shader): the interval edges along a ray are ``e_0 = t_enter`` and
``e_k = min(t_enter + (k - u) * step, t_exit)`` for ``k >= 1``; with no
jitter (``u = 0``) that is the loop of slide 36, ``t += t_step`` with the
last interval shortened to the exit. The number of intervals is
``n = ceil((t_exit - t_enter) / step + u)``; a remainder below ``1e-9`` of a
step is absorbed into the last interval so rounding does not create a
sliver interval.

Reference marchers:

``front_to_back``
    Slide 36 exactly: midpoint sample of each interval, ``b = exp(-sigma dt)``,
    ``L += T (1 - b) Lv``, ``T *= b``, then ``L += T * background``.
    Second-order accurate in the step for smooth media.
``left_riemann``
    As above but sampled at the start of each interval: first order.
``trapezoid``
    Optical depth and radiance of each interval averaged from its two
    ends: second order, samples at the interval edges.
``closed_form``
    One interval over the whole chord: exact for a homogeneous medium
    (Beer's law, slides 30-31), wrong otherwise.

Coloured extinction: a field whose ``sigma_t`` has one value per RGB channel
(shape ``(M, 3)``, :attr:`volkit.TransferFunction.rgb_extinction`; flagged
``field.rgb_extinction = True`` by the render) makes the reference marchers
keep one transmittance per channel, ``T_c *= exp(-sigma_c dt)`` and
``L_c += T_c (1 - b_c) Lv_c``: the medium tints what lies behind it.
``MarchResult.transmittance`` is then ``(N, 3)``, and early termination tests
the largest channel, ``max_c T_c < threshold`` (so the bias bound below holds
for every channel).

Early ray termination (slide 42): after ``T *= b``, if ``T < threshold`` the
ray stops and returns ``L`` as it is, *without* the remaining volume and the
background. This is biased: the dropped radiance is at most ``threshold``
times the largest radiance behind that point (``max(Lv, background)``), so
with the default ``1e-3`` an image in ``[0, 1]`` is off by at most ``1e-3``.
"""

from __future__ import annotations

from dataclasses import dataclass, field as dc_field

import numpy as np

import volkit.registry as registry
from ._errors import VolkitError, check_positive, check_threshold

__all__ = [
    "intersect_box",
    "interval_count",
    "interval_edges",
    "composite",
    "terminate",
    "front_to_back",
    "left_riemann",
    "trapezoid",
    "closed_form",
    "MarchResult",
    "MARCHERS",
    "get_marcher",
    "DEFAULT_THRESHOLD",
    "RGB_MARCHERS",
]

DEFAULT_THRESHOLD = 1e-3
#: The marchers that carry an RGB extinction (one transmittance per channel, module notes), on both engines
#: (registry entries with ``rgb=True``); every other one refuses it by name (:func:`volkit._render.check_rgb_extinction`).
RGB_MARCHERS = registry.names("march", rgb=True)
_SLIVER = 1e-9  # remainders below this fraction of a step join the last interval
_BLOCK = 32  # steps evaluated together per vectorized block


def intersect_box(origins, directions, lower, upper):
    """Slab-method ray/box intersection, robust to zero direction components.

    GPU twin: ``glsl/intersect_box.glsl``.

    Parameters
    ----------
    origins, directions : (..., 3)
    lower, upper : (3,) box corners

    Returns
    -------
    t_enter, t_exit : (...)
        Ray parameters of the entry and exit; ``t_enter`` is clamped to 0 so
        a camera inside the box starts marching at the eye. A ray that misses
        (or only touches an edge) gets ``t_enter = t_exit = 0``.

    Notes
    -----
    A direction component of exactly zero would give ``0 * inf = NaN`` in the
    textbook formula; here such an axis places no constraint if the origin
    lies within that slab and rejects the ray otherwise.
    """
    o = np.asarray(origins, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    lo = np.asarray(lower, dtype=np.float64)
    hi = np.asarray(upper, dtype=np.float64)
    zero = d == 0.0
    safe = np.where(zero, 1.0, d)
    t0 = (lo - o) / safe
    t1 = (hi - o) / safe
    in_slab = (o >= lo) & (o <= hi)
    near = np.where(zero, np.where(in_slab, -np.inf, np.inf), np.minimum(t0, t1))
    far = np.where(zero, np.where(in_slab, np.inf, -np.inf), np.maximum(t0, t1))
    t_enter = np.maximum(near.max(axis=-1), 0.0)
    t_exit = far.min(axis=-1)
    miss = ~(t_exit > t_enter)
    return np.where(miss, 0.0, t_enter), np.where(miss, 0.0, t_exit)


def interval_count(t_enter, t_exit, step, jitter=None):
    """Number of sample intervals of each ray (0 for a miss); see the module notes.

    Parameters
    ----------
    t_enter, t_exit : (N,) or scalars
        The chord of each ray.
    step : float
    jitter : (N,) offsets in [0, 1), optional

    Returns
    -------
    (N,) int64
        ``ceil(length / step + u)`` (a sliver remainder absorbed), 0 where ``t_exit <= t_enter``.
    """
    t_enter = np.asarray(t_enter, dtype=np.float64)
    length = np.asarray(t_exit, dtype=np.float64) - t_enter
    u = 0.0 if jitter is None else np.asarray(jitter, dtype=np.float64)
    n = np.ceil(length / step + u - _SLIVER)
    return np.where(length > 0, np.maximum(n, 1), 0).astype(np.int64)


def interval_edges(t_enter, t_exit, step, jitter=0.0):
    """All interval edges ``e_0 .. e_n`` of one ray (a 1-D array of length n + 1).

    Parameters
    ----------
    t_enter, t_exit, step : float
    jitter : float in [0, 1)

    Returns
    -------
    (n + 1,) array
        ``e_0 = t_enter``, ``e_k = min(t_enter + (k - u) step, t_exit)``, ``e_n = t_exit``.
    """
    n = int(interval_count(t_enter, t_exit, step, jitter))
    if n == 0:
        return np.array([float(t_enter)])
    k = np.arange(n + 1, dtype=np.float64)
    edges = np.minimum(t_enter + np.maximum(k - jitter, 0.0) * step, t_exit)
    edges[-1] = t_exit
    return edges


@dataclass
class MarchResult:
    """What a marcher returns for ``N`` rays."""

    radiance: np.ndarray  # (N, 3) radiance reaching the origin, background included
    transmittance: np.ndarray  # (N,) transmittance of the marched part of the ray; (N, 3) for an RGB extinction
    samples: np.ndarray  # (N,) number of samples taken (diagnostics)
    terminated: np.ndarray  # (N,) True where early termination stopped the ray
    depth: np.ndarray  # (N,) ray parameter where marching stopped (t_exit, or the termination point)
    record: dict | None = dc_field(default=None)  # per-sample arrays (single-ray traces only)
    evaluated: int | None = None  # field evaluations, where a marcher skips some (volkit.accel)
    value: np.ndarray | None = None  # (N,) projected data value (the projections, volkit.project), else None


def _check_common(origins, directions, t_enter, t_exit, step, background, threshold, jitter):
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    te = np.asarray(t_enter, dtype=np.float64).reshape(-1)
    tx = np.asarray(t_exit, dtype=np.float64).reshape(-1)
    if not (len(o) == len(d) == len(te) == len(tx)):
        raise VolkitError(f"march: origins, directions, t_enter, t_exit must describe the same rays ({len(o)}, {len(d)}, {len(te)}, {len(tx)})")
    step = check_positive(step, "step", "the sample distance along the ray, in world units (e.g. half the voxel spacing)")
    bg = np.broadcast_to(np.asarray(background, dtype=np.float64), (3,))
    threshold = check_threshold(threshold)
    u = np.zeros(len(o)) if jitter is None else np.broadcast_to(np.asarray(jitter, dtype=np.float64), (len(o),))
    if np.any((u < 0) | (u >= 1)):
        raise VolkitError("jitter offsets must lie in [0, 1)")
    return o, d, te, tx, step, bg, threshold, u


def composite(T, sigma_t, dt):
    """Slide 36's composite step, ``L += T (1 - b) Lv; T *= b`` with ``b = exp(-sigma_t dt)``, over a block of samples.

    Vectorized over rays (rows) and consecutive intervals (columns): the
    recurrence ``T *= b`` is a cumulative product along each row, which gives
    the numbers of the sequential loop. The caller adds ``weight @ Lv`` to
    ``L`` for the samples :func:`terminate` keeps.

    GPU twin: ``glsl/composite_front_to_back.glsl`` (the ``composite`` slot).

    Parameters
    ----------
    T : (N,) transmittance in front of the block; (N, 3) for an RGB extinction
    sigma_t : (N, K) extinction of each sample; (N, K, 3) for an RGB extinction (one per channel)
    dt : (N, K) interval lengths (0 past a ray's last interval)

    Returns
    -------
    weight : (N, K), or (N, K, 3) per channel
        ``T_before (1 - b)`` of each sample: its share of the radiance ``Lv``.
    t_after : (N, K), or (N, K, 3) per channel
        The transmittance after each sample.
    """
    if np.ndim(sigma_t) == 3:  # an RGB extinction: the same recurrence per channel
        dt = dt[..., None]
    b = np.exp(-(sigma_t * dt))
    t_after = T[:, None] * np.cumprod(b, axis=1)
    t_before = np.concatenate([T[:, None], t_after[:, :-1]], axis=1)
    return t_before * (1.0 - b), t_after


def terminate(t_after, valid, threshold):
    """Early ray termination (slide 42): a ray stops at its first sample after which ``T < threshold``.

    That sample is still composited; the ones after it, the rest of the volume
    and the background are not (the bias bound is in the module notes).

    GPU twin: ``glsl/terminate_threshold.glsl`` (the ``terminate`` slot).

    Parameters
    ----------
    t_after : (N, K) transmittance after each sample (:func:`composite`); (N, K, 3) per channel, where the
        largest channel is tested
    valid : (N, K) bool, the samples that exist (inside each ray's intervals)
    threshold : float, 0 disables termination

    Returns
    -------
    include : (N, K) bool
        The samples composited.
    stop : (N,) bool
        Rays that terminated in this block.
    first : (N,) int
        Index of the terminating sample (0 where ``stop`` is False).
    """
    if not threshold > 0.0:
        return valid, np.zeros(len(t_after), dtype=bool), np.zeros(len(t_after), dtype=np.int64)
    if np.ndim(t_after) == 3:  # RGB: the ray stops when every channel is below the threshold
        t_after = t_after.max(axis=-1)
    below = (t_after < threshold) & valid
    earlier = (np.cumsum(below, axis=1) - below) > 0
    return valid & ~earlier, below.any(axis=1), np.argmax(below, axis=1)


def _march(rule, field, origins, directions, t_enter, t_exit, step, background, threshold, jitter, record, occupied=None):
    """Vectorized front-to-back compositing shared by the reference marchers.

    Rays are processed together, ``_BLOCK`` intervals at a time; rays that
    finished or terminated drop out of the next block, so an opaque volume
    costs little. Within a block the sequential recurrence ``T *= b`` is a
    cumulative product, which gives the same numbers as the loop of slide 36.

    ``occupied(points) -> bool`` (optional, midpoint rule only) marks samples
    that may have sigma_t > 0; the others are not evaluated and count as
    empty (sigma_t = 0, value 0): empty-space skipping, see :mod:`volkit.accel`.
    """
    o, d, te, tx, step, bg, threshold, u = _check_common(origins, directions, t_enter, t_exit, step, background, threshold, jitter)
    if record and len(o) != 1:
        raise VolkitError("record=True traces a single ray; pass one origin and direction")
    n_rays = len(o)
    n = interval_count(te, tx, step, u)
    if rule == "single":
        n = np.minimum(n, 1)
    L = np.zeros((n_rays, 3))
    rgb = bool(getattr(field, "rgb_extinction", False))  # one transmittance per channel (module notes)
    T = np.ones((n_rays, 3)) if rgb else np.ones(n_rays)
    taken = np.zeros(n_rays, dtype=np.int64)
    terminated = np.zeros(n_rays, dtype=bool)
    depth = np.where(n > 0, tx, te)
    rec = {key: [] for key in ("t", "dt", "position", "value", "sigma_t", "emission", "transmittance", "contribution")} if record else None

    if getattr(field, "needs_direction", False):  # lit fields: the phase function needs the ray direction
        def evaluate(points, dirs, per_ray):
            return field(points, np.repeat(dirs, per_ray, axis=1).reshape(-1, 3))
    else:
        def evaluate(points, dirs, per_ray):
            return field(points)

    segmented = rule == "midpoint" and getattr(field, "needs_segment", False) and occupied is None
    active = np.flatnonzero(n > 0)
    evaluated_samples = [0]
    k0 = 0
    block = _BLOCK if rule != "single" else 1
    while active.size:
        k = k0 + np.arange(block, dtype=np.float64)[None, :]
        ta, xa, ua = te[active, None], tx[active, None], u[active, None]
        start = np.minimum(ta + np.maximum(k - ua, 0.0) * step, xa)
        end = np.minimum(ta + (k + 1.0 - ua) * step, xa)
        last = (k + 1.0) == n[active, None]
        if rule == "single":
            start, end = ta, xa
        end = np.where(last, xa, end)
        valid = k < n[active, None]
        # Entries past a ray's last interval get zero length (start = end = t_exit):
        # b = 1, no contribution, T unchanged. Evaluating them anyway keeps every
        # array rectangular, which is faster than compacting with a mask.
        dt = np.where(valid, end - start, 0.0)
        oa, da = o[active, None, :], d[active, None, :]
        m, kb = dt.shape
        ts = start if rule == "left" else start + 0.5 * dt
        pts = oa + ts[..., None] * da
        if rule == "trapezoid":  # average the interval's two ends
            edges = np.concatenate([start, end], axis=1)
            v_, s_, e_ = evaluate((oa + edges[..., None] * da).reshape(-1, 3), da, 2 * kb)
            v_, s_, e_ = v_.reshape(m, 2 * kb), s_.reshape(m, 2 * kb, *np.shape(s_)[1:]), e_.reshape(m, 2 * kb, 3)
            val = 0.5 * (v_[:, :kb] + v_[:, kb:])
            sig = 0.5 * (s_[:, :kb] + s_[:, kb:])
            emi = 0.5 * (e_[:, :kb] + e_[:, kb:])
        elif segmented:  # a pre-integrated field (volkit.preintegrate): each interval whole, from its two ends
            lit = (np.repeat(da, kb, axis=1).reshape(-1, 3),) if getattr(field, "needs_direction", False) else ()
            v_, s_, e_ = field.segment((oa + start[..., None] * da).reshape(-1, 3),
                                       (oa + end[..., None] * da).reshape(-1, 3), dt.reshape(-1), *lit)
            val, sig, emi = v_.reshape(m, kb), s_.reshape(m, kb), e_.reshape(m, kb, 3)
        elif occupied is not None:  # evaluate only samples in occupied space
            flat = pts.reshape(-1, 3)
            occ = occupied(flat) & valid.reshape(-1)
            v_, s_, e_ = np.zeros(len(flat)), np.zeros(len(flat)), np.zeros((len(flat), 3))
            if occ.any():
                dirs = np.repeat(da, kb, axis=1).reshape(-1, 3)[occ]
                v_[occ], s_[occ], e_[occ] = evaluate(flat[occ], dirs[:, None, :], 1)
            val, sig, emi = v_.reshape(m, kb), s_.reshape(m, kb), e_.reshape(m, kb, 3)
            evaluated_samples[0] += int(occ.sum())
        else:
            v_, s_, e_ = evaluate(pts.reshape(-1, 3), da, kb)
            val, sig, emi = v_.reshape(m, kb), s_.reshape(m, kb, *np.shape(s_)[1:]), e_.reshape(m, kb, 3)
        if sig.ndim == 3 and not rgb:  # an RGB extinction from a field that did not say so (a direct call)
            if k0:
                raise VolkitError("march: the field returned an RGB extinction (sigma_t of shape (M, 3)) after scalar "
                                  "ones; a field gives one kind for every point (flag it field.rgb_extinction = True)")
            rgb, T = True, np.ones((n_rays, 3))
        if rgb and sig.ndim == 2:  # a grey sample of a coloured field: the same extinction in every channel
            sig = np.repeat(sig[..., None], 3, axis=-1)
        weight, t_after = composite(T[active], sig, dt)
        include, stop, first = terminate(t_after, valid, threshold)
        rows = np.arange(len(active))
        if rgb:
            weight = np.where(include[..., None], weight, 0.0)  # per channel: T_c (1 - b_c)
            L[active] += np.sum(weight * emi, axis=1)
            T[active] = np.where(stop[:, None], t_after[rows, first], t_after[:, -1])
        else:
            weight = np.where(include, weight, 0.0)  # T (1 - b) of each sample up to the terminating one
            L[active] += np.matmul(weight[:, None, :], emi)[:, 0, :]  # sum_k weight_k Lv_k, per channel
            T[active] = np.where(stop, t_after[rows, first], t_after[:, -1])
        taken[active] += include.sum(axis=1)
        if stop.any():
            terminated[active[stop]] = True
            depth[active[stop]] = end[rows, first][stop]
        if record:
            sel = include[0]
            rec["t"].append(ts[0][sel])
            rec["dt"].append(dt[0][sel])
            rec["position"].append(pts[0][sel])
            rec["value"].append(val[0][sel])
            rec["sigma_t"].append(sig[0][sel])
            rec["emission"].append(emi[0][sel])
            rec["transmittance"].append(t_after[0][sel])
            rec["contribution"].append((weight[0][sel] if rgb else weight[0][sel, None]) * emi[0][sel])
        k0 += block
        keep = ~stop & (k0 < n[active])
        active = active[keep]

    L += (np.where(terminated[:, None], 0.0, T) if rgb else np.where(terminated, 0.0, T)[:, None]) * bg
    result = MarchResult(L, T, taken, terminated, depth)
    if occupied is not None:
        result.evaluated = evaluated_samples[0]
    if record:
        r = {key: np.concatenate(parts) if parts else np.zeros((0,)) for key, parts in rec.items()}
        for key, width in (("position", 3), ("emission", 3), ("contribution", 3)) + (
                (("sigma_t", 3), ("transmittance", 3)) if rgb else ()):
            r[key] = r[key].reshape(-1, width)
        r["radiance"] = np.cumsum(r["contribution"], axis=0)
        result.record = r
    return result


def front_to_back(field, origins, directions, t_enter, t_exit, step, background, *, threshold=DEFAULT_THRESHOLD, jitter=None, record=False):
    """Front-to-back emission-absorption with midpoint samples (slide 36). See the module notes.

    GPU twin: ``glsl/march_midpoint.glsl`` (and ``march_interior.glsl``, four samples per iteration), with :func:`composite` and :func:`terminate` in their slots.

    Parameters
    ----------
    field, origins, directions, t_enter, t_exit, step, background
        The marcher signature (module notes): the classified field, ``(N, 3)`` rays,
        ``(N,)`` chord ends, the sample distance and the RGB background.
    threshold : float
        Early-termination threshold on T (0 disables it).
    jitter : (N,) offsets in [0, 1), optional
    record : bool
        Keep every sample of a single ray (``MarchResult.record``).

    Returns
    -------
    MarchResult
    """
    return _march("midpoint", field, origins, directions, t_enter, t_exit, step, background, threshold, jitter, record)


def left_riemann(field, origins, directions, t_enter, t_exit, step, background, *, threshold=DEFAULT_THRESHOLD, jitter=None, record=False):
    """Front-to-back compositing sampled at the start of each interval (first-order accurate).

    GPU twin: ``glsl/march_left_riemann.glsl``.

    Parameters
    ----------
    field, origins, directions, t_enter, t_exit, step, background
        The marcher signature (module notes): the classified field, ``(N, 3)`` rays,
        ``(N,)`` chord ends, the sample distance and the RGB background.
    threshold : float
        Early-termination threshold on T (0 disables it).
    jitter : (N,) offsets in [0, 1), optional
    record : bool
        Keep every sample of a single ray (``MarchResult.record``).

    Returns
    -------
    MarchResult
    """
    return _march("left", field, origins, directions, t_enter, t_exit, step, background, threshold, jitter, record)


def trapezoid(field, origins, directions, t_enter, t_exit, step, background, *, threshold=DEFAULT_THRESHOLD, jitter=None, record=False):
    """Front-to-back compositing with trapezoid-averaged intervals (two field evaluations per interval).

    GPU twin: ``glsl/march_trapezoid.glsl``.

    Parameters
    ----------
    field, origins, directions, t_enter, t_exit, step, background
        The marcher signature (module notes): the classified field, ``(N, 3)`` rays,
        ``(N,)`` chord ends, the sample distance and the RGB background.
    threshold : float
        Early-termination threshold on T (0 disables it).
    jitter : (N,) offsets in [0, 1), optional
    record : bool
        Keep every sample of a single ray (``MarchResult.record``).

    Returns
    -------
    MarchResult
    """
    return _march("trapezoid", field, origins, directions, t_enter, t_exit, step, background, threshold, jitter, record)


def closed_form(field, origins, directions, t_enter, t_exit, step, background, *, threshold=DEFAULT_THRESHOLD, jitter=None, record=False):
    """Beer's law over the whole chord, evaluated once at its midpoint.

    GPU twin: ``glsl/march_closed_form.glsl``.

    ``L = Lv (1 - exp(-sigma l)) + exp(-sigma l) L_bg`` with ``l = t_exit - t_enter``:
    exact for a homogeneous medium (slide 31), one field evaluation per ray.
    ``step``, ``threshold`` and ``jitter`` are accepted for a uniform signature
    and ignored (``step`` must still be positive).

    Parameters
    ----------
    field, origins, directions, t_enter, t_exit, step, background
        The marcher signature (module notes): the classified field, ``(N, 3)`` rays,
        ``(N,)`` chord ends, the sample distance and the RGB background.
    threshold : float
        Early-termination threshold on T (0 disables it).
    jitter : (N,) offsets in [0, 1), optional
    record : bool
        Keep every sample of a single ray (``MarchResult.record``).

    Returns
    -------
    MarchResult
    """
    return _march("single", field, origins, directions, t_enter, t_exit, step, background, 0.0, None, record)


#: Name -> marcher for the plain marchers, derived from :mod:`volkit.registry` (kind ``march``).
MARCHERS = registry.table("march")


def get_marcher(name_or_func):
    """Look a marcher up by name, or pass a callable (a function or a spec value) through.

    Parameters
    ----------
    name_or_func : str or callable
        A plain ``march`` name of :mod:`volkit.registry`, or a marcher.

    Returns
    -------
    callable
    """
    return registry.get("march", name_or_func)
