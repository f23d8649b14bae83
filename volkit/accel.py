"""Acceleration: grid traversal, empty-space skipping, adaptive steps (slide 42).

Early ray termination (the ``threshold`` of every marcher) stops work behind
opaque material. The other accelerations of slide 42 avoid work *in front*:

* **Grid traversal, 3D DDA** (:func:`dda`): the exact sequence of grid cells a
  ray passes through, with entry and exit distances (Amanatides and Woo,
  "A fast voxel traversal algorithm for ray tracing", Eurographics 1987).
* **Empty-space skipping with a macro-cell grid** (:class:`MacroGrid`,
  :func:`skip_empty`): precompute, per brick of voxels, an upper bound of
  sigma_t; samples in bricks whose bound is 0 cannot contribute, so the
  marcher does not reconstruct or classify them. The image is *identical* to
  front-to-back marching; only the work changes.
* **Bulk integration over homogeneous bricks** (:func:`march_bricks`,
  ``StepGrid(bulk=True)``): walk the bricks with the DDA; skip empty ones,
  integrate homogeneous ones (bound equals the lower bound) in closed form,
  ray-march the rest. Exact only where the volume radiance is constant in a
  homogeneous brick: unlit, or lit by ambient light alone; under a point or
  directional light (:func:`shadowed`) shadowing varies inside the brick, so
  :func:`march_bricks` marches it and :func:`stored_steps` refuses a bulk grid.
* **Stored maximum step sizes** (:class:`StepGrid`, :func:`stored_steps`):
  precompute, per brick, the largest step whose optical depth cannot exceed
  ``tau_max`` (``tau_max / sigma_max`` from the brick's bound) and store it
  beside the volume; the marcher takes long steps in thin bricks, short ones
  in dense bricks and jumps over empty ones, every interval inside one brick.
* **Adaptive marching** (:func:`adaptive`): a step that grows as the
  accumulated transmittance falls, ``step / T**power`` (capped), because
  samples behind a dim veil matter less. Biased; the bias is measured in the
  lesson and bounded by the growth cap in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import volkit.classify as _classify
import volkit.light as _light
import volkit.march as _march
import volkit.reconstruct as _reconstruct
from ._errors import VolkitError, check_positive
from ._oblique import require_axis_aligned as _require_axis_aligned
from ._scene import Scene
from .registry import MarchSpec

__all__ = ["MacroGrid", "dda", "skip_empty", "march_bricks", "shadowed", "StepGrid", "stored_steps", "adaptive",
           "SkipEmpty", "StoredSteps", "Adaptive"]


class MacroGrid:
    """Per-brick bounds of sigma_t for a scene's classified volume.

    A brick covers ``brick`` cells per axis (``brick + 1`` nodes, shared with
    its neighbours). For post-classification with a piecewise-linear transfer
    function, sigma_t inside a brick lies between the transfer function's
    minimum and maximum over the brick's value range, which are attained at the
    range ends or at control points inside it: ``sigma_max`` and ``sigma_min``
    are exact bounds for nearest and trilinear reconstruction (which never
    leave the range of the surrounding nodes). For pre-classification the
    bounds are the extreme classified node values. An analytic transfer
    function is bounded by dense sampling (documented as approximate).
    """

    def __init__(self, scene, brick: int = 8, classify: str = "post"):
        if not isinstance(scene, Scene):
            raise VolkitError(f"MacroGrid and StepGrid bound a volkit.Scene (its volume and transfer function), "
                              f"got {type(scene).__name__}")
        brick = int(brick)
        if brick < 1:
            raise VolkitError(f"brick must be >= 1 cells, got {brick}")
        vol, tf = scene.volume, scene.transfer
        _require_axis_aligned(vol, "bricks (volkit.accel)")
        self.brick, self.volume = brick, vol
        self.spacing = vol.spacing * brick
        self.origin = vol.origin
        cells = np.asarray(vol.shape) - 1
        self.dims = tuple(int(d) for d in np.ceil(cells / brick))
        if classify == "pre":
            optical = _classify.classified_volume(vol, tf).data
            lo, hi = self._node_ranges(optical[..., 0])
            self.sigma_min, self.sigma_max = lo, hi
            ranges = [self._node_ranges(optical[..., 1 + c]) for c in range(3)]
            self.emission_min = np.stack([r[0] for r in ranges], axis=-1)
            self.emission_max = np.stack([r[1] for r in ranges], axis=-1)
        elif classify == "post":
            lo, hi = self._node_ranges(vol.data)
            self.sigma_min, self.sigma_max = self._tf_bounds(tf, lo, hi)
            bounds = [self._tf_bounds(tf, lo, hi, channel=1 + c) for c in range(3)]
            self.emission_min = np.stack([b[0] for b in bounds], axis=-1)
            self.emission_max = np.stack([b[1] for b in bounds], axis=-1)
        else:
            raise VolkitError("MacroGrid classify must be 'pre' or 'post'")

    def _node_ranges(self, data):
        b = self.brick
        lo = np.empty(self.dims)
        hi = np.empty(self.dims)
        for i in range(self.dims[0]):
            for j in range(self.dims[1]):
                for k in range(self.dims[2]):
                    block = data[i * b:(i + 1) * b + 1, j * b:(j + 1) * b + 1, k * b:(k + 1) * b + 1]
                    lo[i, j, k], hi[i, j, k] = block.min(), block.max()
        return lo, hi

    @staticmethod
    def _tf_bounds(tf, lo, hi, channel=0):
        """Bounds of sigma_t (channel 0) or of an emission channel (1-3) over value ranges [lo, hi]."""
        pick = (lambda s, e: s) if channel == 0 else (lambda s, e: np.asarray(e)[..., channel - 1])
        if tf.points is not None:
            knots, sig = tf.points[0], pick(tf.points[1], tf.points[2])
        else:  # approximate: dense samples of the analytic function
            knots = np.linspace(*tf.domain, 4097)
            sig = pick(*tf(knots))
        s_lo, s_hi = pick(*tf(lo)), pick(*tf(hi))
        smin, smax = np.minimum(s_lo, s_hi), np.maximum(s_lo, s_hi)
        for x, s in zip(knots, sig):
            inside = (lo < x) & (x < hi)
            smin = np.where(inside, np.minimum(smin, s), smin)
            smax = np.where(inside, np.maximum(smax, s), smax)
        return smin, smax

    @property
    def empty_fraction(self) -> float:
        return float(np.mean(self.sigma_max == 0))

    @property
    def homogeneous(self) -> np.ndarray:
        """True for bricks where sigma_t (> 0) and the emission are constant: Beer's law holds there in closed form."""
        return (self.sigma_max > 0) & (self.sigma_min == self.sigma_max) & np.all(self.emission_min == self.emission_max, axis=-1)

    def brick_index(self, points):
        """The brick each point lies in (points outside the grid clamp to the nearest brick).

        Parameters
        ----------
        points : array_like, shape (..., 3)
            World positions.

        Returns
        -------
        ndarray of int64, shape (..., 3)
            Brick indices ``(i, j, k)``, each in ``0 .. dims - 1``.
        """
        g = (np.asarray(points, dtype=np.float64) - self.origin) / self.spacing
        return np.clip(np.floor(g).astype(np.int64), 0, np.asarray(self.dims) - 1)

    def occupied(self, points) -> np.ndarray:
        """True where a point's brick may have sigma_t > 0.

        Parameters
        ----------
        points : array_like, shape (..., 3)
            World positions (outside the grid: the nearest brick's answer).

        Returns
        -------
        ndarray of bool, shape (...)
            False only where the brick's ``sigma_max`` is 0, so the medium there is certainly empty.
        """
        i = self.brick_index(points)
        return self.sigma_max[i[..., 0], i[..., 1], i[..., 2]] > 0


@dataclass(frozen=True)
class SkipEmpty(MarchSpec):
    """Front-to-back marcher that skips samples in empty bricks; same image, less work (a marcher value).

    Parameters
    ----------
    grid : MacroGrid
        The per-brick bounds; samples in bricks whose bound is 0 are not evaluated.

    GPU twin: ``glsl/skip_empty.glsl`` (``VOLKIT_SKIP_EMPTY``; ``volkit.gpu.render(skip_empty=True)``).
    """

    grid: MacroGrid
    kind: ClassVar[str] = "skip_empty"

    def __post_init__(self):
        if not isinstance(self.grid, MacroGrid):
            raise VolkitError(f"skip_empty expects a volkit.accel.MacroGrid, e.g. skip_empty(MacroGrid(scene)), "
                              f"got {type(self.grid).__name__}")

    @property
    def __name__(self) -> str:
        return f"skip_empty(brick={self.grid.brick})"

    def __call__(self, field, origins, directions, t_enter, t_exit, step, background, *,
                 threshold=_march.DEFAULT_THRESHOLD, jitter=None, record=False):
        return _march._march("midpoint", field, origins, directions, t_enter, t_exit, step, background, threshold,
                             jitter, record, occupied=self.grid.occupied)


def skip_empty(grid: MacroGrid) -> SkipEmpty:
    """Front-to-back marcher that skips samples in empty bricks; same image, less work.

    Use as ``volkit.render(scene, w, h, march=skip_empty(MacroGrid(scene)))``.
    ``MarchResult.evaluated`` counts the field evaluations actually made.

    Parameters
    ----------
    grid : MacroGrid

    Returns
    -------
    SkipEmpty
        A marcher value (:class:`volkit.registry.MarchSpec`).
    """
    return SkipEmpty(grid)


def dda(origin, direction, lower, cell, dims, t_enter, t_exit):
    """Cells of a regular grid visited by one ray between ``t_enter`` and ``t_exit``, in order.

    Parameters
    ----------
    origin, direction : (3,) the ray (direction need not be unit)
    lower : (3,) corner of cell (0, 0, 0); cell : (3,) cell size; dims : 3 ints
    t_enter, t_exit : the part of the ray to traverse (inside the grid)

    Returns
    -------
    cells : (n, 3) int, t0 : (n,), t1 : (n,) -- each cell with the ray
    parameters where the ray enters and leaves it.

    Amanatides and Woo: per axis, ``t_max`` is the parameter of the next cell
    boundary and ``t_delta`` the parameter distance between boundaries; step
    along the axis with the smallest ``t_max``.
    """
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    lower = np.asarray(lower, dtype=np.float64)
    cell = np.asarray(cell, dtype=np.float64)
    dims = np.asarray(dims, dtype=np.int64)
    t = float(t_enter)
    t_exit = float(t_exit)
    cells, t0s, t1s = [], [], []
    if not t_exit > t:
        return np.zeros((0, 3), dtype=np.int64), np.zeros(0), np.zeros(0)
    p = o + t * d
    idx = np.clip(np.floor((p - lower) / cell).astype(np.int64), 0, dims - 1)
    step = np.where(d > 0, 1, np.where(d < 0, -1, 0))
    with np.errstate(divide="ignore"):
        next_boundary = lower + (idx + (step > 0)) * cell
        t_max = np.where(d != 0, (next_boundary - o) / np.where(d != 0, d, 1.0), np.inf)
        t_delta = np.where(d != 0, cell / np.abs(np.where(d != 0, d, 1.0)), np.inf)
    while True:
        axis = int(np.argmin(t_max))
        t_next = min(float(t_max[axis]), t_exit)
        if t_next > t:
            cells.append(idx.copy())
            t0s.append(t)
            t1s.append(t_next)
        if t_next >= t_exit:
            break
        t = t_next
        idx[axis] += step[axis]
        t_max[axis] += t_delta[axis]
        if idx[axis] < 0 or idx[axis] >= dims[axis]:
            break
    return np.array(cells, dtype=np.int64).reshape(-1, 3), np.array(t0s), np.array(t1s)


def shadowed(scene) -> bool:
    """True when the scene's volume radiance varies inside a homogeneous brick: it is lit by a point or directional light.

    Shadowing (the transmittance towards the light) changes along every ray
    through the medium, so one constant-sigma, constant-emission brick still has
    a varying in-scattered radiance. Unlit scenes and scenes lit only by ambient
    light (``Lv = Le + albedo * L_ambient``, constant where the value is) are not.

    Parameters
    ----------
    scene : volkit.Scene

    Returns
    -------
    bool
    """
    return scene.lit and any(not isinstance(lt, _light.AmbientLight) for lt in scene.lights)


def _constant_source(field) -> bool:
    """True when a field's volume radiance is a function of the data value alone (unlit, or ambient light only)."""
    if not getattr(field, "needs_direction", False):
        return True
    return isinstance(field, _light.LitField) and all(isinstance(lt, _light.AmbientLight) for lt in field.lights)


def march_bricks(scene, origin, direction, step, *, grid: MacroGrid | None = None, reconstruct="trilinear"):
    """One ray, brick by brick (3D DDA): skip empty bricks, closed form in homogeneous ones, march the rest.

    Post-classification only. Educational: a per-ray loop; the lesson compares
    its evaluation count with plain marching. A lit scene's bricks are marched
    with the lit field (single scattering, shadow rays of step ``step``, as
    :func:`volkit.render`); the closed form is used in homogeneous bricks only
    where it is exact, i.e. unless :func:`shadowed`.

    GPU twin: none per ray; the vectorized form ``stored_steps(StepGrid(..., bulk=True))`` has ``glsl/march_stored.glsl``.

    Parameters
    ----------
    scene : volkit.Scene
    origin, direction : (3,)
        The ray (``direction`` is normalised).
    step : float
        Sample distance in marched bricks.
    grid : MacroGrid, optional
        The brick bounds (default ``MacroGrid(scene)``).
    reconstruct : str or callable

    Returns
    -------
    L : (3,) radiance, background included
    T : float transmittance
    evaluations : int
        Field evaluations made (one per homogeneous brick crossed in closed form).
    """
    if scene.surfaces:  # it marches the medium alone: surfaces would be missing from its L without a word
        raise VolkitError("march_bricks marches the medium alone and does not see Scene.surfaces; use volkit.trace "
                          "(or render) for a scene with surfaces, or a scene without them")
    grid = grid or MacroGrid(scene)
    step = check_positive(step, "step")
    recon = _reconstruct.get_filter(reconstruct)
    vol, tf = scene.volume, scene.transfer
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    te, tx = _march.intersect_box(o[None], d[None], *vol.bounds)
    cells, t0, t1 = dda(o, d, grid.origin, grid.spacing, grid.dims, te[0], tx[0])
    L, T, evals = np.zeros(3), 1.0, 0

    def field(p):
        return _classify.post(vol, tf, p, recon)

    if scene.lit:
        field = _light.lit_field(field, tf, scene.lights, *vol.bounds, phase=scene.phase or _light.isotropic,
                                 shadow_step=step)
    bulk = not shadowed(scene)  # Beer's law over a homogeneous brick is exact only with a constant source
    for c, a, b in zip(cells, t0, t1):
        if grid.sigma_max[tuple(c)] == 0:
            continue  # empty: nothing to integrate
        if bulk and grid.homogeneous[tuple(c)]:  # constant sigma_t and Lv: Beer's law over the whole brick segment
            res = _march.closed_form(field, o[None], d[None], [a], [b], step, np.zeros(3))
            evals += 1
        else:
            res = _march.front_to_back(field, o[None], d[None], [a], [b], step, np.zeros(3), threshold=0.0)
            evals += int(res.samples[0])
        L = L + T * res.radiance[0]
        T = T * float(res.transmittance[0])
    return L + T * np.asarray(scene.background), T, evals


_BULK_LIT = ("bulk integration (StepGrid(bulk=True)) is exact only where the volume radiance is constant in a brick "
             "(unlit, or ambient light only): shadowing from point and directional lights varies inside a homogeneous "
             "brick; build the grid with bulk=False")


class StepGrid:
    """Per-brick maximum step sizes, precomputed and stored beside the volume (slide 42).

    For brick ``b`` with extinction bound ``sigma_max[b]`` (:class:`MacroGrid`)
    the stored step is ``tau_max / sigma_max[b]``: an interval inside the brick
    has optical depth ``sigma dt <= tau_max``, so one sample never hides more
    than ``1 - exp(-tau_max)`` of what lies behind it (9.5% for the default
    0.1). Empty bricks store ``inf``: :func:`stored_steps` jumps over them
    without evaluating anything, which is exact.

    Parameters
    ----------
    scene : the scene whose volume and transfer function are bounded
    tau_max : float
        Largest optical depth of one interval; smaller is more accurate and slower.
    brick : int
        Cells per brick edge (the resolution of the stored steps).
    classify : "post" or "pre", as for :class:`MacroGrid`.
    bulk : bool
        Bulk integration: cross homogeneous bricks (constant sigma_t and
        emission, :attr:`MacroGrid.homogeneous`) in one interval (slide 42,
        "bulk integration over homogeneous regions"; :func:`march_bricks` per
        ray). Exact when the volume radiance is constant in such a brick: in an
        unlit scene, or one lit by ambient light only, the midpoint rule is then
        Beer's law. Under a point or directional light it is not (shadowing makes
        the in-scattered radiance vary inside the brick, and one midpoint sample
        stands for all of it): :func:`stored_steps` refuses a bulk grid with
        such a lit field (:func:`shadowed` scenes), on the CPU and the GPU.

    Attributes
    ----------
    steps : (bx, by, bz) array, world units (``inf`` in empty bricks)
    bulk : (bx, by, bz) bool, the bricks crossed in one interval (all False unless ``bulk=True``)
    macro : the :class:`MacroGrid` the bounds come from

    Examples
    --------
    >>> import volkit
    >>> from volkit import accel
    >>> scene = volkit.load_scene("blobs")
    >>> grid = accel.StepGrid(scene, tau_max=0.05)
    >>> grid.steps.shape
    (8, 8, 8)
    >>> image = volkit.render(scene, 8, 8, march=accel.stored_steps(grid), threshold=0)
    >>> bool(image.samples.sum() > 0)
    True
    """

    def __init__(self, scene, tau_max: float = 0.1, brick: int = 8, classify: str = "post", bulk: bool = False):
        self.tau_max = check_positive(tau_max, "tau_max", "the largest optical depth of one interval, e.g. 0.1")
        self.macro = MacroGrid(scene, brick=brick, classify=classify)
        smax = self.macro.sigma_max
        with np.errstate(divide="ignore"):
            self.steps = np.where(smax > 0, self.tau_max / np.where(smax > 0, smax, 1.0), np.inf)
        self.bulk = self.macro.homogeneous if bulk else np.zeros(smax.shape, dtype=bool)

    @property
    def brick(self) -> int:
        return self.macro.brick

    def brick_exit(self, origins, directions, t, index):
        """Ray parameter where each ray leaves the brick ``index`` (N, 3) it is in at ``t`` (never before ``t``).

        Parameters
        ----------
        origins, directions : ndarray, shape (N, 3)
            The rays ``origin + t * direction``.
        t : ndarray, shape (N,)
            Current ray parameter of each ray.
        index : ndarray of int, shape (N, 3)
            The brick each ray is in at ``t`` (:meth:`MacroGrid.brick_index`).

        Returns
        -------
        ndarray, shape (N,)
            The smallest ``t`` at which a ray crosses one of the brick's exit faces, at least ``t``.
        """
        lower = self.macro.origin + index * self.macro.spacing
        face = lower + np.where(directions > 0, self.macro.spacing, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            tb = np.where(directions != 0, (face - origins) / np.where(directions != 0, directions, 1.0), np.inf)
        return np.maximum(tb.min(axis=-1), t)


def _evaluator(field):
    """``evaluate(points, directions)``: a lit field takes the ray directions, a plain one only points."""
    if getattr(field, "needs_direction", False):
        return lambda p, dirs: field(p, dirs)
    return lambda p, dirs: field(p)


def _record_arrays(rec: dict) -> dict:
    """The per-sample record of one ray from the lists a marcher appended to (``radiance`` added)."""
    r = {k: np.concatenate(parts) if parts else np.zeros((0,)) for k, parts in rec.items()}
    for k in ("position", "emission", "contribution"):
        r[k] = r[k].reshape(-1, 3)
    r["radiance"] = np.cumsum(r["contribution"], axis=0)
    return r


@dataclass(frozen=True)
class StoredSteps(MarchSpec):
    """A marcher with the per-brick steps of a :class:`StepGrid` (a marcher value).

    Each ray walks brick by brick. In a brick with stored step ``h_b`` it takes
    intervals of ``min(h_b, max_factor * step)`` (``step`` is the render's),
    the last one ending at the brick's face, with one midpoint sample each as
    in front-to-back; empty bricks are crossed without a sample, bulk bricks
    (``StepGrid(bulk=True)``) in one interval. The cap keeps thin but colourful
    bricks from being crossed in a single sample. Early termination as in
    front-to-back; no jitter (the intervals follow the bricks).
    ``MarchResult.evaluated`` counts the field evaluations.

    GPU twin: ``glsl/march_stored.glsl`` (a brick DDA).

    Parameters
    ----------
    grid : StepGrid
    max_factor : float
        The cap on the stored step, in render steps (>= 1).
    """

    grid: StepGrid
    max_factor: float = 4.0
    kind: ClassVar[str] = "stored_steps"
    jitters: ClassVar[bool] = False

    def __post_init__(self):
        if not isinstance(self.grid, StepGrid):
            raise VolkitError(f"stored_steps expects a volkit.accel.StepGrid, e.g. stored_steps(StepGrid(scene, tau_max=0.1)), "
                              f"got {type(self.grid).__name__}")
        max_factor = float(self.max_factor)
        if not max_factor >= 1.0:
            raise VolkitError(f"stored_steps: max_factor must be >= 1 (the cap on the stored step, in render steps), got {max_factor!r}")
        object.__setattr__(self, "max_factor", max_factor)

    @classmethod
    def preset(cls, scene, classify="post"):
        """The explorer's stored steps: ``tau_max = 0.05`` on 8^3 bricks, cap 4 steps.

        Parameters
        ----------
        scene : volkit.Scene
        classify : "post" or "pre"

        Returns
        -------
        StoredSteps
        """
        return cls(StepGrid(scene, tau_max=0.05, classify=classify), max_factor=4.0)

    @property
    def __name__(self) -> str:
        bulk = ", bulk" if self.grid.bulk.any() else ""
        return f"stored_steps(tau_max={self.grid.tau_max:g}, brick={self.grid.brick}, max_factor={self.max_factor:g}{bulk})"

    def __call__(self, field, origins, directions, t_enter, t_exit, step, background, *,
                 threshold=_march.DEFAULT_THRESHOLD, jitter=None, record=False):
        grid, max_factor = self.grid, self.max_factor
        if grid.bulk.any() and not _constant_source(field):
            raise VolkitError(_BULK_LIT)
        if jitter is not None and np.any(np.asarray(jitter) != 0):
            raise VolkitError("stored_steps does not jitter: its intervals follow the bricks (render without seed=)")
        o, d, te, tx, step, bg, threshold, _ = _march._check_common(origins, directions, t_enter, t_exit, step,
                                                                     background, threshold, None)
        evaluate = _evaluator(field)
        n = len(o)
        L, T = np.zeros((n, 3)), np.ones(n)
        taken = np.zeros(n, dtype=np.int64)
        done = np.zeros(n, dtype=bool)
        t = te.copy()
        cap = max_factor * step
        # A ray on a brick face belongs to the brick ahead: look it up a hair further on.
        nudge = 1e-9 * float(grid.macro.spacing.min())
        rec = {k: [] for k in ("t", "dt", "position", "value", "sigma_t", "emission", "transmittance", "contribution")} if record else None
        # Marching stops when less than 1e-9 step of the chord is left (rounding slivers), as in front-to-back.
        active = np.flatnonzero(tx - t > 1e-9 * step)
        while active.size:
            oa, da, ta, xa = o[active], d[active], t[active], tx[active]
            idx = grid.macro.brick_index(oa + (ta + nudge)[:, None] * da)
            exit_b = np.maximum(grid.brick_exit(oa, da, ta, idx), ta + nudge)
            h = grid.steps[idx[:, 0], idx[:, 1], idx[:, 2]]
            empty = np.isinf(h)
            # an interval of at most min(h, cap) inside the brick; an empty or bulk brick is crossed in one go
            whole = empty | grid.bulk[idx[:, 0], idx[:, 1], idx[:, 2]]
            end = np.minimum(np.minimum(ta + np.where(whole, np.inf, np.minimum(h, cap)), exit_b), xa)
            live = ~empty
            if live.any():
                rows = active[live]
                s_, e_ = ta[live], end[live]
                dt = e_ - s_
                mid = s_ + 0.5 * dt
                pts = o[rows] + mid[:, None] * d[rows]
                v, sg, em = evaluate(pts, d[rows])
                b = np.exp(-sg * dt)
                contrib = (T[rows] * (1.0 - b))[:, None] * em
                L[rows] += contrib
                T[rows] *= b
                taken[rows] += 1
                if record:
                    for key, arr in (("t", mid), ("dt", dt), ("position", pts), ("value", v), ("sigma_t", sg),
                                     ("emission", em), ("transmittance", T[rows]), ("contribution", contrib)):
                        rec[key].append(np.array(arr, dtype=np.float64, copy=True))
                if threshold > 0:
                    done[rows[T[rows] < threshold]] = True
            t[active] = end
            active = active[~done[active] & (xa - end > 1e-9 * step)]
        L += np.where(done, 0.0, T)[:, None] * bg
        res = _march.MarchResult(L, T, taken, done, t, evaluated=int(taken.sum()))
        if record:
            res.record = _record_arrays(rec)
        return res


def stored_steps(grid: StepGrid, max_factor: float = 4.0) -> StoredSteps:
    """A marcher with the per-brick steps of a :class:`StepGrid` (see :class:`StoredSteps`).

    Parameters
    ----------
    grid : StepGrid
    max_factor : float
        The cap on the stored step, in render steps (>= 1).

    Returns
    -------
    StoredSteps
        A marcher value: ``march.grid`` and ``march.max_factor`` are what the GPU twin reads.
    """
    return StoredSteps(grid, max_factor)


@dataclass(frozen=True)
class Adaptive(MarchSpec):
    """A marcher whose step grows as the transmittance falls: ``step * min(max_factor, T**-power)`` (a value).

    Midpoint samples and ``b = exp(-sigma dt)`` as in front-to-back, but each
    ray's step is set from its own transmittance: every ``block`` intervals the
    step becomes ``step * min(max_factor, T**-power)`` with T at that point
    (vectorized over rays like :func:`volkit.march.front_to_back`; the last
    interval is shortened to the exit). The error it adds is that of marching
    with steps up to ``max_factor`` times larger behind a transmittance below
    ``max_factor**(-1/power)`` -- small where it matters. Early termination as
    in front-to-back.

    GPU twin: ``glsl/march_adaptive.glsl``.

    Parameters
    ----------
    power : float
        Growth exponent (>= 0).
    max_factor : float
        Cap on the growth (>= 1).
    block : int
        Intervals between step updates (>= 1).
    """

    power: float = 0.5
    max_factor: float = 8.0
    block: int = 8
    kind: ClassVar[str] = "adaptive"

    def __post_init__(self):
        power, max_factor, block = float(self.power), float(self.max_factor), int(self.block)
        if power < 0 or max_factor < 1 or block < 1:
            raise VolkitError("adaptive: power must be >= 0, max_factor >= 1 and block >= 1")
        for k, v in (("power", power), ("max_factor", max_factor), ("block", block)):
            object.__setattr__(self, k, v)

    @classmethod
    def preset(cls, scene=None, classify="post"):
        """The explorer's adaptive marcher: ``power = 1``, ``max_factor = 4``.

        Parameters
        ----------
        scene, classify
            Unused (the adaptive step needs no precomputation).

        Returns
        -------
        Adaptive
        """
        return cls(power=1.0, max_factor=4.0)

    def _label(self) -> dict:
        return {"power": self.power, "max_factor": self.max_factor}

    def __call__(self, field, origins, directions, t_enter, t_exit, step, background, *,
                 threshold=_march.DEFAULT_THRESHOLD, jitter=None, record=False):
        power, max_factor, block = self.power, self.max_factor, self.block
        o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
        d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        t = np.asarray(t_enter, dtype=np.float64).reshape(-1).copy()
        tx = np.asarray(t_exit, dtype=np.float64).reshape(-1)
        step = check_positive(step, "step")
        evaluate = _evaluator(field)
        n = len(o)
        L, T = np.zeros((n, 3)), np.ones(n)
        taken = np.zeros(n, dtype=np.int64)
        done = np.zeros(n, dtype=bool)
        active = np.flatnonzero(tx > t)
        rec = {k: [] for k in ("t", "dt", "position", "value", "sigma_t", "emission", "transmittance", "contribution")} if record else None
        j = np.arange(block, dtype=np.float64)[None, :]
        while active.size:
            h = (step * np.minimum(max_factor, T[active] ** -power))[:, None]
            ta, xa = t[active, None], tx[active, None]
            start = ta + j * h
            end = np.minimum(start + h, xa)
            valid = start < xa - 1e-12 * step
            dt = np.where(valid, end - start, 0.0)
            mid = start + 0.5 * dt
            pts = o[active, None, :] + mid[..., None] * d[active, None, :]
            dirs = np.repeat(d[active, None, :], block, axis=1).reshape(-1, 3)
            v, sg, e = evaluate(pts.reshape(-1, 3), dirs)
            m = len(active)
            v, sg, e = v.reshape(m, block), sg.reshape(m, block), e.reshape(m, block, 3)
            b = np.exp(-sg * dt)
            t_after = T[active, None] * np.cumprod(b, axis=1)
            t_before = np.concatenate([T[active, None], t_after[:, :-1]], axis=1)
            include = valid
            stop = np.zeros(m, dtype=bool)
            first = np.zeros(m, dtype=np.int64)
            if threshold > 0:
                below = (t_after < threshold) & valid
                include = valid & ~((np.cumsum(below, axis=1) - below) > 0)
                stop = below.any(axis=1)
                first = np.argmax(below, axis=1)
            weight = np.where(include, t_before * (1.0 - b), 0.0)
            L[active] += np.matmul(weight[:, None, :], e)[:, 0, :]
            taken[active] += include.sum(axis=1)
            rows = np.arange(m)
            last = np.maximum(include.sum(axis=1) - 1, 0)
            T[active] = np.where(stop, t_after[rows, first], t_after[rows, last])
            t[active] = np.where(stop, end[rows, first], end[rows, last])
            if record:
                sel = include[0]
                for key, arr in (("t", mid), ("dt", dt), ("position", pts), ("value", v), ("sigma_t", sg),
                                 ("emission", e), ("transmittance", t_after)):
                    rec[key].append(arr[0][sel])
                rec["contribution"].append(weight[0][sel, None] * e[0][sel])
            done[active[stop]] = True
            active = active[~stop & (t[active] < tx[active] - 1e-12 * step)]
        L += np.where(done, 0.0, T)[:, None] * np.asarray(background, dtype=np.float64)
        res = _march.MarchResult(L, T, taken, done, t)
        if record:
            res.record = _record_arrays(rec)
        return res


def adaptive(power: float = 0.5, max_factor: float = 8.0, block: int = 8) -> Adaptive:
    """A marcher whose step grows as the transmittance falls (see :class:`Adaptive`).

    Parameters
    ----------
    power, max_factor, block
        As for :class:`Adaptive`.

    Returns
    -------
    Adaptive
        A marcher value: ``march.power``, ``march.max_factor``, ``march.block``.
    """
    return Adaptive(power, max_factor, block)
