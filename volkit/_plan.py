"""The planner: the cheapest render that meets an error tolerance, and the reasons for the choice (issue 13).

:func:`plan` looks at a scene and a tolerance and returns a :class:`Plan`: the
marcher, the step, the reconstruction filter, the acceleration, the
early-termination threshold, the shadow-ray step and, for the path tracer, the
samples per pixel, with the predicted time and error of each candidate it
considered and why each was kept or dropped. ``volkit.render(scene, w, h,
tolerance=1e-3)`` renders the plan; ``volkit render SCENE --tolerance 1e-3``
prints its table.

The error is the image's distance to the *converged* answer of the same model
(the chosen reconstruction and classification, step to zero, no termination),
RMSE or max over the pixels, in linear radiance or display units. It is
estimated a posteriori, never assumed, on a preview (the same camera at about
32 pixels across, 16 when lit):

* **discretization**: each marcher renders the preview at ``2 h0``, ``h0``
  and ``h0 / 2`` (``h0`` the scene's default step); the differences give the
  observed order ``p = log2(|D1| / |D2|)``, clipped to the method's known order
  (2 for the midpoint and trapezoid rules, 1 for the left Riemann sum) and to
  at least 0.5, and Richardson's estimate ``|D2| / (2^p - 1)`` of the finest
  level's error, so the error at a step ``h`` is that times
  ``(2 h / h0)^p``. Steps above ``2 h0`` are never planned: the estimate is
  not extrapolated upwards, where a step can step over a feature;
* **model**: the distance from the candidate's Richardson limit to the
  reference's (the front-to-back marcher with the requested filter). It is the
  reconstruction term for nearest-neighbour reconstruction (the filter's order
  against the data's frequency content, measured), the one-sample error of the
  closed form in a heterogeneous medium, and a check that the other marchers
  converge to the same answer;
* **termination**: early termination drops at most ``threshold * L_max``
  (:mod:`volkit.march`): the threshold is the largest of a ladder whose bound,
  with ``L_max`` bounded from the transfer function, the lights and the
  background and mapped through the steepest slope of the post-processing for
  display units, stays under a tenth of the tolerance;
* **Monte Carlo** (lit scenes): two pilot path tracings give the per-pixel
  variance, so ``spp = sigma^2 / error^2`` (RMSE); for the max a bound with a
  stated confidence (:func:`_max_spp`): the error is under the target with
  probability at least ``1 - 2 MAX_MISS`` (98%), from the central limit
  theorem per pixel channel, the union bound over the image's ``N`` of them
  (``z = Phi^-1(1 - MAX_MISS / 2N)``) and the largest per-pixel variance of
  the pilot raised to its chi-square upper bound (in display units times the
  post-processing's steepest slope squared). Its assumptions: normal pixel
  errors at the planned spp, and the preview's pixels standing for the
  image's (the preview is the image up to 16 pixels across when lit). The
  pilot's mean is checked against the marcher's answer, and the path tracer
  is dropped where they differ;
* **multiple scattering** (lit scenes, ``scattering="auto"``): pilots of 1 and
  :data:`MS_BOUNCES` bounces measure what the further bounces add. Where that
  exceeds half the tolerance every single-scattering candidate is dropped and
  the plan path traces with multiple scattering (its spp from the pilot's own
  per-pixel variance); otherwise the notes say "single scattering suffices:
  multiple scattering adds < X" and the estimate is added to the marchers'
  error. ``scattering="single"`` plans the marchers' model alone.

A candidate meets the tolerance when its predicted error is at most half of it
(the preview's pixels stand for the image's: a factor 2 of margin).

Time is predicted from the sample counts (:func:`volkit._budget.ray_samples`
over the full image's rays, times the shadow rays' share when lit) with the
cost per sample and the fixed cost of a render fitted to the preview's measured
times (process CPU time on the CPU backend, so other processes on a shared
machine do not enter the fit; the wall clock on the GPU, each preview timed as
the best of :data:`GPU_PREVIEW_REPEATS` renders).

The **default render** (``volkit.render``'s own step, threshold and marcher)
is always a candidate: its preview is measured against the reference's
Richardson limit (its error measured, not modelled), its time is the
reference's fit scaled by the samples it evaluated. Where it meets the
tolerance and the cheapest candidate (the pick) is another, the choice is
made by measurement where measuring is cheap: both full renders predicted under
:data:`MEASURE_SECONDS` are *timed*, the best (min) of at least
:data:`MEASURE_REPEATS` renders each, pick and default alternating, and the
pick is chosen only when measured :data:`MEASURED_MARGIN` faster (the table
says "measured: x ms vs y ms (the default), best of n"). On renders of a few
milliseconds (small images, the GPU) the time fit is noise; measuring costs
at most ``2 MEASURE_REPEATS MEASURE_SECONDS``. Longer renders, whose fit is
steadier and whose measurement would be costly, are chosen by prediction: the
pick replaces the default only when predicted at least :data:`DEFAULT_MARGIN`
faster. Either way the time model's noise cannot make a plan slower than the
default (:func:`_versus_default`). Previews that cannot change the plan are not
rendered: a candidate whose preview at its largest step (``2 h0``) already
takes :data:`PRUNE` times the fastest kept candidate's predicted time is cut
(branch and bound), and no step is halved once a candidate's model error must
exceed its share. Plans are cached per equal scene and arguments
(``cache=True``). The plan's numbers are estimates:
``benchmarks/bench_plan.py`` measures how often the rendered error is under
the tolerance and the speed against the default render.

References
----------
L. F. Richardson, "The deferred approach to the limit", Phil. Trans. R. Soc. A 226 (1927).
"""

from __future__ import annotations

import hashlib
import inspect
import math
import time
import types
import warnings
import weakref
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from statistics import NormalDist

import numpy as np

import volkit.march as _march
import volkit.post as _post
import volkit.registry as registry
from ._budget import ray_samples
from ._cpu import render as _cpu_render
from ._errors import VolkitError, check_positive
from ._render import _thickest, is_homogeneous, resolve_march, resolve_step
from ._scene import Image, Scene
from ._volume import Volume

__all__ = ["plan", "Plan", "Candidate", "METRICS", "UNITS", "THRESHOLDS", "ORDERS", "DEFAULT_MARGIN", "image_error",
           "converged"]

#: The error measures :func:`plan` accepts.
METRICS = ("rmse", "max")
#: The units the error is measured in: linear radiance, or the display values after the post-processing.
UNITS = ("linear", "display")
#: Early-termination thresholds the planner chooses from (largest first).
THRESHOLDS = (0.03, 0.01, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 0.0)
#: The known order of each marcher's step error (the observed order is clipped to it). Nearest-neighbour
#: reconstruction makes the integrand jump at the cell faces: the midpoint rule is first order there.
ORDERS = {"front_to_back": 2, "trapezoid": 2, "left_riemann": 1, "skip_empty": 2, "adaptive": 2,
          "stored_steps": 2, "nearest": 1, "shadow_2x": 2, "preintegrated": 2}
PRUNE = 1.25  # a candidate whose cheapest preview takes PRUNE x the fastest kept plan is not measured further
DEFAULT_MARGIN = 0.2  # unmeasured: another candidate replaces the default render only when predicted this much faster
#: The pick and the default render are timed directly (not predicted) when both full renders are predicted under
#: this many seconds: there the time model (fitted to a few preview timings of milliseconds each) is least
#: reliable, and measuring costs at most ``2 * MEASURE_REPEATS * MEASURE_SECONDS``.
MEASURE_SECONDS = 0.15
MEASURE_REPEATS = 3  # best (min) of at least this many full renders of each, the two alternating ...
MEASURE_ROUNDS = 20  # ... and of more, up to this many, until the measurement took MEASURE_TOTAL seconds
MEASURE_TOTAL = 0.2  # GPU (wall clock; renders of a few ms: 3 unlucky turns on a loaded machine are likely). The
# CPU's clock, process CPU time, does not count other processes' turns: MEASURE_REPEATS rounds there
MEASURED_MARGIN = 0.05  # measured: the pick replaces the default only when at least this much faster
#: GPU previews are timed as the best of this many renders (the first one compiles). Side by side on six 48x48
#: scenes (llvmpipe, load ~10) the fit's prediction was off the measured full render by a median factor 2.6 with
#: one render, 1.7 with the best of 2, 1.7 with 3; each repeat adds about half of a warm GPU plan's time.
GPU_PREVIEW_REPEATS = 2
SAFETY = 0.5  # a candidate meets the tolerance when its predicted error is at most SAFETY * tolerance
TERMINATION_SHARE = 0.1  # the share of the tolerance left to early termination's bias
_MIN_ORDER = 0.5
#: The marcher-model candidates, dropped together where multiple scattering exceeds what a candidate may spend.
SINGLE_SCATTERING = ("front_to_back", "default", "closed_form", "trapezoid", "left_riemann", "skip_empty", "adaptive",
                     "stored_steps", "nearest", "preintegrated", "shadow_2x", "path_trace")
MS_BOUNCES = 64  # the multiple-scattering model: paths of up to this many collisions (Russian roulette ends most sooner)
SCATTERING = ("auto", "single", "multiple")
#: metric="max" with Monte Carlo: the probability allowed to each of the bound's two failures (the pilot's
#: variance under-estimated; a pixel off by more than the target), so the bound holds with 1 - 2 MAX_MISS
MAX_MISS = 0.01
CACHE_SIZE = 16  # plans kept for reuse (plan(..., cache=True))
_CACHE: OrderedDict = OrderedDict()
_VOLUME_DIGESTS: dict = {}  # id(volume) -> (weak reference, content digest)
MIN_STEP = 64  # steps below h0 / MIN_STEP are not planned (the estimate is extrapolated 32x down at most)


@dataclass(frozen=True)
class Candidate:
    """One configuration the planner considered.

    ``seconds`` and ``error`` are the predicted time of the full render and its error (NaN for a candidate
    dropped before it was measured); ``kept`` is True when it meets the tolerance; ``reason`` says why it was
    kept or dropped; ``measured_seconds`` the full render's time where the planner timed it against the
    default render (the best of at least :data:`MEASURE_REPEATS` renders), else None.
    """

    name: str
    step: float | None
    seconds: float
    error: float
    kept: bool
    reason: str
    chosen: bool = False
    spp: int | None = None
    measured_seconds: float | None = None  # the full render timed (best of >= MEASURE_REPEATS), where it was


@dataclass(frozen=True)
class Plan:
    """A render chosen to meet an error tolerance at the least predicted time (see :func:`plan`).

    Attributes
    ----------
    method : str
        The chosen candidate's name (``"front_to_back"``, ``"skip_empty"``, ``"closed_form"``, ``"path_trace"``,
        ``"default"`` for ``volkit.render``'s own settings, ...).
    march : name or spec value
        What ``render(march=...)`` gets (None for the path tracer).
    step, reconstruct, classify, threshold, shadow_step, spp
        The render's settings (``shadow_step`` None when unlit, ``spp`` None unless path traced).
    bounces : int or None
        The path tracer's collisions per path: 1 (single scattering, the marcher's model) or
        :data:`MS_BOUNCES` (multiple scattering); None unless path traced.
    acceleration : str
        ``"none"``, ``"empty-space skipping"``, ``"adaptive steps"``, ``"stored steps"`` (early termination is ``threshold``).
    predicted_seconds, predicted_error : float
    error_terms : dict
        The predicted error's parts: ``discretization``, ``model``, ``termination``, ``monte_carlo``; for the
        default render ``measured`` (its preview against the reference's limit) and ``termination``.
    candidates : tuple of Candidate
    notes : tuple of str
        What the planner read from the scene ("no lights: no shadow rays", ...).
    """

    scene_name: str
    width: int
    height: int
    tolerance: float
    metric: str
    units: str
    backend: str
    method: str
    march: object
    step: float | None
    reconstruct: str
    classify: str
    threshold: float
    shadow_step: float | None
    spp: int | None
    acceleration: str
    predicted_seconds: float
    predicted_error: float
    error_terms: dict = field(default_factory=dict)
    candidates: tuple = ()
    notes: tuple = ()
    planning_seconds: float = 0.0
    bounces: int | None = None

    def render_kwargs(self) -> dict:
        """The keyword arguments of ``volkit.render`` that reproduce this plan (marcher plans only).

        Returns
        -------
        dict
        """
        if self.spp is not None:
            raise VolkitError("this plan path traces (volkit.montecarlo.path_trace); use Plan.render")
        kw = dict(step=self.step, reconstruct=self.reconstruct, classify=self.classify, march=self.march,
                  threshold=self.threshold, backend=self.backend)
        if self.shadow_step is not None:
            kw["shadow_step"] = self.shadow_step
        return kw

    def render(self, scene: Scene, *, post=None, progress=None, seed: int = 0) -> Image:
        """Render ``scene`` as planned, on the plan's backend.

        Parameters
        ----------
        scene : Scene
            The scene the plan was made for.
        post : name or callable, optional
            Post-processing (default the scene's).
        progress : bool, optional
            CPU: the progress bar.
        seed : int
            The path tracer's seed (marcher plans do not jitter).

        Returns
        -------
        Image
            ``info["plan"]`` is this plan.
        """
        if self.spp is not None:
            import volkit.montecarlo as montecarlo  # a stage, loaded only when a plan path traces

            image = montecarlo.path_trace(scene, self.width, self.height, spp=self.spp, max_bounces=self.bounces or 1,
                                          seed=seed,
                                          reconstruct=self.reconstruct, classify=self.classify, backend=self.backend,
                                          progress=progress)
        else:
            kw = self.render_kwargs()
            kw.pop("backend")
            post = scene.options.get("post") if post is None else post
            image = _engine_render(self.backend, scene, self.width, self.height, post=post, progress=progress, **kw)
        image.info["plan"] = self
        return image

    def table(self) -> str:
        """The candidates as a text table, the chosen one marked, with the notes and the error budget.

        Returns
        -------
        str
        """
        head = (f"plan for {self.scene_name} {self.width}x{self.height} ({self.backend}): {self.metric} "
                f"{self.units} error <= {self.tolerance:g}")
        rows = [head, f"{'':2}{'candidate':28}{'step':>10}{'time s':>10}{'error':>10}  reason"]
        for c in self.candidates:
            mark = "->" if c.chosen else ("  " if c.kept else " x")
            step = "" if c.step is None else f"{c.step:.4g}"
            sec = "" if not np.isfinite(c.seconds) else f"{c.seconds:.3g}"
            err = "" if not np.isfinite(c.error) else f"{c.error:.2g}"
            name = c.name if c.spp is None else f"{c.name} ({c.spp} spp)"
            rows.append(f"{mark}{name:28}{step:>10}{sec:>10}{err:>10}  {c.reason}")
        terms = ", ".join(f"{k} {v:.2g}" for k, v in self.error_terms.items())
        rows.append(f"chosen: {self.method}, step {_fmt(self.step)}, {self.reconstruct}, threshold {self.threshold:g}"
                    f"{'' if self.shadow_step is None else f', shadow step {self.shadow_step:.4g}'}"
                    f"{'' if self.spp is None else f', {self.spp} spp, {self.bounces or 1} bounce(s)'}; predicted {self.predicted_seconds:.3g} s, "
                    f"error {self.predicted_error:.2g} ({terms}); planned in {self.planning_seconds:.2f} s")
        rows += [f"note: {n}" for n in self.notes]
        return "\n".join(rows)


def _fmt(x):
    return "-" if x is None else f"{x:.4g}"


def image_error(a, b, metric: str = "rmse") -> float:
    """The distance between two images: RMSE or max over pixels and channels.

    Parameters
    ----------
    a, b : array_like, same shape
    metric : "rmse" or "max"

    Returns
    -------
    float
    """
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    if metric == "rmse":
        return float(np.sqrt(np.mean(d * d))) if d.size else 0.0
    return float(np.max(np.abs(d), initial=0.0))


def converged(scene: Scene, width: int, height: int, tolerance: float, backend: str = "cpu"):
    """The converged image of the planner's model, to check a plan against, and a bound of its own error.

    The front-to-back marcher without termination at steps h0/8, h0/16, ... (h0/4, h0/8, ... when lit, the shadow
    step alike), halved until Richardson's error estimate ``max |b - a| / 3`` (order 2) of the extrapolation
    ``b + (b - a) / 3`` is under ``tolerance / 20``, down to h0/256. On the CPU; for ``backend="gpu"`` of the GPU's
    CPU twin (``volkit.gpu.cpu_twin``: the transfer function as its 256-entry table).

    Parameters
    ----------
    scene : Scene
    width, height : int
    tolerance : float
    backend : "cpu" or "gpu"

    Returns
    -------
    reference : (height, width, 3) array
    bound : float
        The extrapolation's estimated max error (above ``tolerance / 20`` only when h0/256 did not get there).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h0 = resolve_step(scene)
    k = 4 if scene.lit else 8
    twin = registry.engine("gpu").cpu_twin(scene) if backend == "gpu" else scene

    def at(s):
        return _cpu_render(twin, width, height, step=h0 / s, shadow_step=(h0 / s if scene.lit else None), threshold=0.0,
                           march="front_to_back", max_samples=float("inf"), progress=False).radiance

    a = at(k)
    while True:
        b = at(2 * k)
        bound = image_error(a, b, "max") / 3.0
        if bound < tolerance / 20 or 2 * k >= 256:
            return b + (b - a) / 3.0, bound
        a, k = b, 2 * k


def _engine_render(backend, scene, width, height, *, progress=None, **kw):
    """The engine's own render (the dispatcher sits above the planner, so the planner calls the engines)."""
    if backend == "cpu":
        return _cpu_render(scene, width, height, progress=progress, **kw)
    gpu = registry.engine("gpu")
    kw.pop("max_samples", None)
    return gpu.render(scene, width, height, **kw)


def _preview_size(width, height, lit):
    side = 16 if lit else 32
    s = min(1.0, side / max(width, height))
    return max(4, min(width, round(width * s))), max(4, min(height, round(height * s)))


def _radiance_bound(scene, post_fn, units):
    """An upper bound of the volume radiance and background (linear or display units) for termination's bias."""
    tf, (lower, upper) = scene.transfer, scene.volume.bounds
    x = np.linspace(*tf.domain, 4097)
    if tf.points is not None:
        x = np.concatenate([x, tf.points[0]])
    _, emission = tf(x)
    bound = max(float(np.max(emission, initial=0.0)), max(scene.background))
    if scene.lit:
        import volkit.light as _light  # a stage: the phase functions and light classes

        phase = scene.phase or _light.isotropic
        peak = float(max(phase(np.array([1.0]))[0], phase(np.array([-1.0]))[0], phase(np.array([0.0]))[0]))
        albedo = float(np.max(tf.albedo(x), initial=0.0))
        inscatter = 0.0
        for light in scene.lights:
            if hasattr(light, "radiance"):  # ambient
                inscatter += float(np.max(light.radiance))
                continue
            closest = np.clip(np.asarray(getattr(light, "position", lower), dtype=np.float64), lower, upper)
            _, dist, E = light.incident(closest[None])
            if not np.all(np.isfinite(E)) or (np.isfinite(dist[0]) and dist[0] <= 0):
                return np.inf  # a point light inside the box: no finite bound
            inscatter += peak * float(np.max(E))
        bound = float(np.max(emission, initial=0.0)) + albedo * inscatter
        bound = max(bound, max(scene.background))
    if units == "display" and np.isfinite(bound):
        slope = _post_slope(post_fn, bound)
        bound = bound * slope if np.isfinite(slope) else np.inf
    return bound


def _post_slope(post_fn, bound):
    """The post-processing's steepest slope over grey radiance in ``[0, bound]`` (finite differences on 2049
    points): a Lipschitz constant mapping a linear error to display units (inf for an infinite bound)."""
    if not np.isfinite(bound):
        return np.inf
    xs = np.linspace(0.0, bound, 2049)
    grey = np.repeat(xs[:, None], 3, axis=1)
    eps = max(1e-7, 1e-6 * bound)
    with np.errstate(all="ignore"):
        slope = float(np.max(np.abs(post_fn(grey + eps) - post_fn(grey)) / eps))
    return slope if np.isfinite(slope) else np.inf


def _threshold(bound, tolerance):
    for thr in THRESHOLDS:
        if thr * bound <= TERMINATION_SHARE * tolerance:
            return thr
    return 0.0


class _Context:
    """What the candidates share: the scene, the preview, the unit conversion, the measured images."""

    def __init__(self, scene, width, height, tolerance, metric, units, backend, reconstruct, classify):
        self.scene, self.width, self.height = scene, width, height
        self.tolerance, self.metric, self.units, self.backend = tolerance, metric, units, backend
        self.reconstruct, self.classify = reconstruct, classify
        self.lit = scene.lit
        self.pw, self.ph = _preview_size(width, height, self.lit)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a transfer function too sharp for the grid caps h0 with a warning
            self.h0 = resolve_step(scene, classify=classify)
        self.post = _post.get_post(scene.options.get("post"))
        lower, upper = scene.volume.bounds
        o, d = scene.camera.rays(width, height)
        self.full_samples = float(np.sum(ray_samples(o.reshape(-1, 3), d.reshape(-1, 3), lower, upper, self.h0)))
        o, d = scene.camera.rays(self.pw, self.ph)
        self.preview_samples = float(np.sum(ray_samples(o.reshape(-1, 3), d.reshape(-1, 3), lower, upper, self.h0)))
        self.bound = _radiance_bound(scene, self.post, units)
        self.linear_bound = self.bound if units == "linear" else _radiance_bound(scene, self.post, "linear")
        self.threshold = _threshold(self.bound, tolerance)
        self.levels = (2.0 * self.h0, self.h0, 0.5 * self.h0)

    def convert(self, radiance):
        return self.post(radiance) if self.units == "display" else radiance

    def work(self, h, samples_at_h0, shadow_factor=1.0):
        """Samples at step ``h`` (the budget's chord / step), times the shadow rays' relative length when lit."""
        w = samples_at_h0 * self.h0 / h
        return w * (self.h0 / (shadow_factor * h)) if self.lit else w

    def clock(self):
        """The planner's clock: process CPU time on the CPU (other processes' turns on a shared machine are not the
        render's), the wall clock on the GPU (whose work the process's CPU time does not count)."""
        return time.process_time() if self.backend == "cpu" else time.perf_counter()

    def preview(self, march, h, reconstruct=None, shadow_factor=1.0, threshold=None, classify=None, samples=None):
        """The preview at step ``h``, in the error's units, and its time (``ctx.clock``); ``samples``, a list, gets
        the render's evaluated sample count (``Image.info["samples"]``: after early termination)."""
        kw = dict(step=h, reconstruct=reconstruct or self.reconstruct, classify=classify or self.classify, march=march,
                  threshold=self.threshold if threshold is None else threshold, post="linear")
        if self.lit:
            kw["shadow_step"] = shadow_factor * h
        if self.backend == "cpu":
            kw["max_samples"] = float("inf")
        seconds = math.inf
        # GPU: the best of a few renders (the image is deterministic; the first one compiles, and a draw of a few
        # milliseconds on a shared machine is noisy); CPU: one (process CPU time, previews of tens of ms)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the thick-step warning at 2 h0: the estimate measures that error
            for _ in range(GPU_PREVIEW_REPEATS if self.backend == "gpu" else 1):
                t = self.clock()
                image = _engine_render(self.backend, self.scene, self.pw, self.ph, progress=False, **kw)
                seconds = min(seconds, self.clock() - t)
        if samples is not None:
            samples.append(float(image.info.get("samples", 0)))
        return self.convert(image.radiance), seconds


@dataclass
class _Measured:
    """A marcher measured on the preview at steps ``steps`` (halving), with its fitted error model."""

    name: str
    steps: list
    images: list
    seconds: list
    order: float
    fine_error: float  # Richardson's estimate of the finest level's error
    limit: np.ndarray  # the Richardson limit image
    shadow_factor: float = 1.0
    exact: bool = False
    evaluated: list = field(default_factory=list)  # evaluated samples per level (after early termination)

    @property
    def h_fine(self):
        return self.steps[-1]

    @property
    def h_max(self):
        """The largest step planned: the coarsest of the levels the order was measured on (never extrapolated up)."""
        return self.steps[-3]

    def error_at(self, h):
        return 0.0 if self.exact else self.fine_error * (h / self.h_fine) ** self.order


class _Pruned(Exception):
    """A candidate whose cheapest preview already takes longer than the fastest kept candidate's full render."""

    def __init__(self, seconds):
        super().__init__(seconds)
        self.seconds = seconds


def _measure(ctx, name, march_at, known_order, reconstruct=None, shadow_factor=1.0, classify=None, ceiling=np.inf,
             reference=None):
    """Render the preview at 2 h0, h0, h0 / 2 and, while the observed order is below 3/4 of the known one (the
    steps are not yet in the asymptotic range, e.g. a sharp transfer function), at halved steps down to h0 / 16.

    Two cuts save previews that cannot change the plan. Branch and bound (CPU): no planned step exceeds 2 h0 and
    the image has at least the preview's rays, so the preview's time at 2 h0 bounds the full render's from
    below; above ``PRUNE * ceiling`` (the fastest kept candidate's predicted time) it raises :class:`_Pruned`.
    And no halving when the model error alone must exceed the share of the tolerance a candidate may spend: with an order of at least 1/2 the limit
    lies within ``d2 / (sqrt 2 - 1)`` of the finest image, so ``|finest - reference| - d2 / (sqrt 2 - 1)``
    bounds the distance of the limits from below."""
    steps, images, seconds, evaluated = [], [], [], []
    for h in ctx.levels:
        img, sec = ctx.preview(march_at(h), h, reconstruct, shadow_factor, classify=classify, samples=evaluated)
        steps.append(h), images.append(img), seconds.append(sec)
        if len(steps) == 1 and ctx.backend == "cpu" and sec > PRUNE * ceiling:  # (a GPU's first render compiles)
            raise _Pruned(sec)
    floor = 1e-4 * ctx.tolerance
    while True:
        d1 = image_error(images[-3], images[-2], ctx.metric)
        d2 = image_error(images[-2], images[-1], ctx.metric)
        if d1 <= floor and d2 <= floor:
            return _Measured(name, steps, images, seconds, known_order, 0.0, images[-1], shadow_factor, exact=True,
                             evaluated=evaluated)
        observed = math.log2(d1 / d2) if d2 > 0 and d1 > 0 else known_order
        if observed >= 0.75 * known_order or steps[-1] <= ctx.h0 / 16 or d2 <= floor:
            break
        if reference is not None and (image_error(images[-1], reference, ctx.metric) - d2 / (2.0**_MIN_ORDER - 1.0)
                                      > SAFETY * ctx.tolerance):
            break  # its model error exceeds what a candidate may spend whatever the order: consider() drops it
        h = 0.5 * steps[-1]
        img, sec = ctx.preview(march_at(h), h, reconstruct, shadow_factor, classify=classify, samples=evaluated)
        steps.append(h), images.append(img), seconds.append(sec)
    order = float(np.clip(observed, _MIN_ORDER, known_order))
    fine = d2 / (2.0**order - 1.0)
    limit = images[-1] + (images[-1] - images[-2]) / (2.0**order - 1.0)
    return _Measured(name, steps, images, seconds, order, fine, limit, shadow_factor, evaluated=evaluated)


def _fit_time(ctx, m: _Measured):
    """``seconds(h) = a + b * work(h)`` from the two finest preview levels (the first one warms caches and shaders)."""
    w = [ctx.work(h, ctx.preview_samples, m.shadow_factor) for h in m.steps[-2:]]
    t = m.seconds[-2:]
    b = (t[1] - t[0]) / (w[1] - w[0]) if w[1] != w[0] else 0.0
    if not b > 0:
        return 0.0, t[1] / w[1]
    return max(0.0, t[1] - b * w[1]), b


def _predict_time(ctx, m: _Measured, h):
    a, b = _fit_time(ctx, m)
    return a + b * ctx.work(h, ctx.full_samples, m.shadow_factor)


@dataclass(frozen=True)
class _Verdict:
    """Whether the cheapest candidate replaces the default render, why, and the measured times (or None)."""

    use_pick: bool
    reason: str
    measured: tuple | None = None  # (pick, default): the best of their full renders' times, in seconds


def _versus_default(pick_seconds, default_seconds, run_pick, run_default, clock, *, bound=MEASURE_SECONDS,
                    repeats=MEASURE_REPEATS, rounds=MEASURE_ROUNDS, total=MEASURE_TOTAL) -> _Verdict:
    """Decide between the cheapest candidate (the pick) and the default render, both meeting the tolerance.

    Predicted times come from a fit to a few preview timings; on renders of a few milliseconds (a small image on
    the GPU, where the fixed cost of a draw and a read-back dominates) that fit is noise: a pick predicted 20%
    faster was measured 0.87x the default (thin_shell-8 at 48x48 on llvmpipe), and one candidate's prediction
    went from 18 to 36 ms between two plans of that scene. So every choice under the bound counts as uncertain,
    whatever the predicted ratio:

    * the pick predicted no faster than the default: the default;
    * where the default's full render is predicted under ``bound`` seconds (the pick's is less: measuring is
      cheap), both are *timed*: at least ``repeats`` renders of each, alternating pick and default so they share the machine's
      load, more (up to ``rounds``) until the measurement took ``total`` seconds, the best (min) of each kept
      (the usual estimate of a short run's cost: noise only adds time), and the pick replaces the default only
      when measured at least ``MEASURED_MARGIN`` faster. It costs at most ``2 * repeats * bound`` seconds,
      or ``total`` plus two renders;
    * else (measuring would be costly, the renders long enough for the fit to be steady) the pick replaces the
      default only when predicted at least ``DEFAULT_MARGIN`` faster.

    Parameters
    ----------
    pick_seconds, default_seconds : float
        The predicted times of the two full renders.
    run_pick, run_default : callable
        Render the pick / the default once (what is timed).
    clock : callable
        Seconds (the planner's clock: process CPU time on the CPU, the wall clock on the GPU).
    bound : float
        Measure only where both predictions are under it.
    repeats, rounds : int
        Renders of each when measuring: at least ``repeats``, at most ``rounds``.
    total : float
        Seconds the measurement takes at least (if ``rounds`` allow).

    Returns
    -------
    _Verdict
    """
    if not pick_seconds < default_seconds:
        return _Verdict(False, "no candidate is predicted faster than the default")
    if default_seconds <= bound:  # (the pick is predicted faster still)
        best, n, start = [math.inf, math.inf], 0, clock()
        while n < repeats or (n < rounds and clock() - start < total):
            for k, run in enumerate((run_pick, run_default)):
                t = clock()
                run()
                best[k] = min(best[k], clock() - t)
            n += 1
        use = best[0] < (1.0 - MEASURED_MARGIN) * best[1]
        said = (f"measured: {1e3 * best[0]:.3g} ms vs {1e3 * best[1]:.3g} ms (the default), best of {n}"
                + ("" if use else f"; not {100 * MEASURED_MARGIN:.0f}% faster"))
        return _Verdict(use, said, (best[0], best[1]))
    if pick_seconds <= (1.0 - DEFAULT_MARGIN) * default_seconds:
        return _Verdict(True, f"predicted {100 * (1 - pick_seconds / default_seconds):.0f}% faster than the default")
    return _Verdict(False, f"no candidate is predicted {100 * DEFAULT_MARGIN:.0f}% faster than the default "
                           f"(renders over {bound:g} s are not timed)")


def _best_step(ctx, m: _Measured, budget):
    """The largest step (at most the measured range's coarsest) whose predicted step error fits ``budget``;
    None below ``h0 / MIN_STEP``."""
    if m.exact or m.fine_error <= 0:
        return m.h_max
    if budget <= 0:
        return None
    h = min(m.h_max, m.h_fine * (budget / m.fine_error) ** (1.0 / m.order))
    return h if h >= ctx.h0 / MIN_STEP else None


def plan(scene: Scene, width: int = 256, height: int = 256, tolerance: float = 1e-3, *, metric: str = "rmse",
         units: str = "linear", backend: str = "cpu", reconstruct: str = "trilinear", classify: str = "post",
         scattering: str = "auto", cache: bool = True) -> Plan:
    """Plan the cheapest render of ``scene`` whose error stays under ``tolerance`` (see the module notes).

    Parameters
    ----------
    scene : Scene
    width, height : int
        The image to plan for.
    tolerance : float
        The largest error allowed against the converged image of the same model.
    metric : "rmse" or "max"
        Over pixels and channels.
    units : "linear" or "display"
        Linear radiance, or the display values after the scene's post-processing.
    backend : "cpu" or "gpu"
        The engine that renders (the preview runs on it too).
    reconstruct : "nearest", "trilinear" or "catmull_rom"
        The model's reconstruction (the converged answer is defined with it).
    classify : "post" or "pre"
    scattering : "auto", "single" or "multiple"
        Lit scenes: ``"auto"`` estimates what multiple scattering adds (pilot path tracings of 1 and
        :data:`MS_BOUNCES` bounces) and path traces where it exceeds half the tolerance, else counts it in the
        single-scattering candidates' error; ``"single"`` plans the marcher's single-scattering model (the
        converged answer is the lit marcher's); ``"multiple"`` path traces with multiple scattering.
    cache : bool
        Reuse the plan made earlier for an equal scene and the same arguments (this process, the last
        :data:`CACHE_SIZE` plans). Scenes are compared by content: the volume's data, arrays, numbers, names, a
        Python function by its code and the values it closes over (a transfer function from points); pass False
        after changing what a function reads from elsewhere (a global, a mutated object it closes over).

    Returns
    -------
    Plan
        The chosen settings, the predicted time and error, every candidate with its reason.

    Examples
    --------
    >>> import volkit
    >>> p = volkit.plan(volkit.load_scene("constant"), 16, 16, tolerance=1e-3)
    >>> p.method
    'closed_form'
    """
    t_start = time.perf_counter()
    key, refs = None, []
    if cache and isinstance(scene, Scene):
        try:
            key = _fingerprint((scene, width, height, tolerance, metric, units, backend, reconstruct, classify,
                                scattering), refs)
        except TypeError:  # something in the scene that can be neither compared nor referenced: plan afresh
            key = None
    hit = _CACHE.get(key) if key is not None else None
    if hit is not None and all(r() is not None for r in hit[0]):
        _CACHE.move_to_end(key)
        return replace(hit[1], planning_seconds=time.perf_counter() - t_start,
                       notes=hit[1].notes + (f"reused the plan made for an equal scene ({hit[1].planning_seconds:.2f} s)",))
    made = _plan_fresh(scene, width, height, tolerance, metric, units, backend, reconstruct, classify, scattering)
    if key is not None:
        _CACHE[key] = (refs, made)
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    return made


def _fingerprint(x, refs, depth=0):
    """A hashable summary of ``x`` by content: arrays by a digest of their bytes, numbers and strings as they
    are, containers and objects (their attributes) recursively, a volume (immutable) once per object, a Python
    function by its code, defaults and closure (a transfer function from points holds its arrays there); other
    callables, and anything nested deeper than 8, by identity, with a weak reference appended to ``refs`` so a
    cached plan is not reused once they are gone. TypeError for what can be neither."""
    if isinstance(x, (str, bool, int, float, type(None))):
        return x
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return ("array", x.dtype.str, x.shape, hashlib.blake2b(np.ascontiguousarray(x).tobytes(), digest_size=16).digest())
    if isinstance(x, Volume):  # immutable: its digest is computed once per volume object
        known = _VOLUME_DIGESTS.get(id(x))
        if known is None or known[0]() is not x:
            known = (weakref.ref(x), _fingerprint(vars(x), []))
            _VOLUME_DIGESTS[id(x)] = known
            weakref.finalize(x, _VOLUME_DIGESTS.pop, id(x), None)
        return ("volume", known[1])
    deeper = depth + 1
    if depth < 8:
        if isinstance(x, (tuple, list)):
            return (type(x).__name__,) + tuple(_fingerprint(v, refs, deeper) for v in x)
        if isinstance(x, dict):
            return ("dict",) + tuple(sorted((str(k), _fingerprint(v, refs, deeper)) for k, v in x.items()))
        if isinstance(x, types.FunctionType):
            cells = tuple(c.cell_contents for c in x.__closure__ or ())
            refs.append(weakref.ref(x.__code__))
            return ("function", id(x.__code__), _fingerprint((x.__defaults__, x.__kwdefaults__, cells), refs, deeper))
        if hasattr(x, "__dict__") and not inspect.isroutine(x) and not isinstance(x, type):
            return (type(x).__module__, type(x).__qualname__, _fingerprint(vars(x), refs, deeper))
    refs.append(weakref.ref(x))  # TypeError where x cannot be referenced weakly
    return ("id", type(x).__qualname__, id(x))


def _plan_fresh(scene, width, height, tolerance, metric, units, backend, reconstruct, classify, scattering) -> Plan:
    """:func:`plan` without its cache."""
    t_start = time.perf_counter()
    if not isinstance(scene, Scene):
        raise VolkitError(f"plan expects a volkit.Scene, got {type(scene).__name__}")
    if getattr(scene.transfer, "gradient_range", None) is not None:  # a volkit.TransferFunction2D
        raise VolkitError("the planner bounds a 1D transfer function's radiance and extinction; a 2D one (value x "
                          "gradient magnitude) is not planned: render it with classify='post2d' and a step")
    tolerance = check_positive(tolerance, "tolerance", "the largest image error allowed, e.g. 1e-3")
    if metric not in METRICS:
        raise VolkitError(f"plan: metric must be one of {', '.join(METRICS)}, got {metric!r}")
    if units not in UNITS:
        raise VolkitError(f"plan: units must be one of {', '.join(UNITS)}, got {units!r}")
    if scattering not in SCATTERING:
        raise VolkitError(f"plan: scattering must be one of {', '.join(SCATTERING)}, got {scattering!r}")
    if backend not in ("cpu", "gpu"):
        registry.engine(backend)  # the error names the backends
    for kind, value in (("reconstruct", reconstruct), ("classify", classify)):
        if not isinstance(value, str):
            raise VolkitError(f"plan: {kind} must be a registry name (the planner measures the library's stages), "
                              f"got {type(value).__name__}")
        registry.entry(kind, value)
    from ._camera import check_image_size

    width, height = check_image_size(width, height)
    ctx = _Context(scene, width, height, tolerance, metric, units, backend, reconstruct, classify)
    target = SAFETY * tolerance
    term = ctx.threshold * ctx.bound if np.isfinite(ctx.bound) else 0.0
    notes = [f"preview {ctx.pw}x{ctx.ph} at steps {', '.join(f'{h:.4g}' for h in ctx.levels)}; termination "
             f"threshold {ctx.threshold:g} (bias <= {ctx.threshold:g} x L_max {ctx.bound:.3g} = {term:.2g})"]
    if not scene.lights:
        notes.append("no lights: no shadow rays")
    elif not scene.lit:
        notes.append("no albedo: the lights do not scatter, no shadow rays")
    else:
        notes.append(f"lit: shadow rays at the step (or twice it), {len(scene.lights)} light(s)")
    candidates, chosen_cfg = [], {}
    measured = {}

    def add(name, step, seconds, error, kept, reason, cfg=None, spp=None):
        candidates.append(Candidate(name, step, seconds, error, kept, reason, spp=spp))
        if kept and cfg is not None:
            chosen_cfg[len(candidates) - 1] = cfg
        return len(candidates) - 1

    ms, ms_term = None, 0.0
    if scene.lit and scattering != "single":
        try:
            ms = _scattering(ctx, target)
        except VolkitError as exc:
            if scattering == "multiple":
                raise
            notes.append(f"multiple scattering not estimated (the path tracer is refused here: {exc})")
    if ms is not None and (scattering == "multiple" or ms.estimate > target):  # (settled by the band, or at 256 spp)
        why = ("scattering='multiple' asked for" if ms.estimate <= target else
               f"single scattering misses multiple scattering's {ms.estimate:.2g} > {target:.2g} (half the tolerance)")
        for name in SINGLE_SCATTERING:
            add(name, None, np.nan, ms.estimate, False, why)
        pick = _consider_multiple_scattering(ctx, ms, target, add)
        c = candidates[pick]
        candidates[pick] = replace(c, reason=c.reason + "; chosen: the only candidate with multiple scattering",
                                   chosen=True)
        notes.append(f"multiple scattering adds {ms.estimate:.2g} (upper bound {ms.upper:.2g}; {ms.spp}-spp pilots "
                     f"of {MS_BOUNCES} and 1 bounces); scattering='single' plans the marchers' single-scattering "
                     "model instead")
        return Plan(scene.name, width, height, tolerance, metric, units, backend, "path_trace", None, None, reconstruct,
                    classify, 0.0, None, c.spp, "none", c.seconds, c.error, dict(monte_carlo=c.error),
                    tuple(candidates), tuple(notes), time.perf_counter() - t_start, bounces=MS_BOUNCES)
    if ms is not None:
        ms_term = ms.estimate
        notes.append(f"single scattering suffices: multiple scattering adds < {ms.upper:.2g} ({metric}; estimate "
                     f"{ms.estimate:.2g}, counted in the single-scattering candidates' error; {ms.spp}-spp pilots of "
                     f"{MS_BOUNCES} and 1 bounces)")
    elif scene.lit and scattering == "single":
        notes.append("scattering='single': the model is the lit marcher's single scattering")

    # the reference: front-to-back with the requested filter
    import volkit.accel as accel  # a stage module, loaded only when planning

    ref = _measure(ctx, "front_to_back", lambda h: "front_to_back", ORDERS["front_to_back"])
    measured["front_to_back"] = ref
    homogeneous = is_homogeneous(scene)

    # lit: steps stay optically thin where the medium is densest (the thick-step warning of volkit.light: the lit
    # marcher holds the in-scattered light at mid-interval, so its error is not yet asymptotic past sigma_max h = 1)
    thick = (1.0 / _thickest(scene, classify, reconstruct)) if scene.lit else np.inf

    def measure(name, *args, **kw):
        """``_measure``, or None with the candidate dropped where the engine refuses it (e.g. GPU lighting) or
        where it cannot be the fastest (branch and bound on its cheapest preview)."""
        fastest = min((c.seconds for c in candidates if c.kept and np.isfinite(c.seconds)), default=np.inf)
        try:
            return _measure(ctx, name, *args, ceiling=fastest, reference=ref.limit, **kw)
        except VolkitError as exc:
            add(name, None, np.nan, np.nan, False, f"refused here: {exc}")
            return None
        except _Pruned as cut:
            add(name, None, cut.seconds, np.nan, False,
                f"cannot be the fastest: {cut.seconds:.3g} s on the preview alone at its largest step, over "
                f"{PRUNE:g} x the fastest kept ({fastest:.3g} s)")
            return None

    def model_of(m):
        return 0.0 if m is None else image_error(m.limit, ref.limit, metric)

    def consider(name, m, march_at, model=0.0, extra="", reconstruct_=None, classify_=None):
        if m is None:
            return
        budget = target - model - term - ms_term
        h = _best_step(ctx, m, budget)
        if h is not None and m.shadow_factor * h >= thick:
            h = 0.99 * thick / m.shadow_factor
            extra += f"; step capped at 1 / sigma_max"
        if h is None and budget <= 0:
            add(name, None, np.nan, model + term, False,
                f"model error {model:.2g} alone exceeds {target:.2g} (half the tolerance){extra}")
            return
        if h is None:
            add(name, None, np.nan, m.fine_error + model + term, False,
                f"would need a step below h0 / {MIN_STEP} (observed order {m.order:.2g}){extra}")
            return
        error = m.error_at(h) + model + term + ms_term
        seconds = _predict_time(ctx, m, h)
        why = (f"observed order {m.order:.2g}" if not m.exact else "exact at this tolerance") + extra
        add(name, h, seconds, error, True, why,
            dict(march=march_at(h), step=h, reconstruct=reconstruct_ or reconstruct, classify=classify_ or classify,
                 shadow_factor=m.shadow_factor,
                 terms=dict(discretization=m.error_at(h), model=model, termination=term,
                            **({"multiple_scattering": ms_term} if ms is not None else {}))))

    consider("front_to_back", ref, lambda h: "front_to_back")
    default = _consider_default(ctx, ref, target, term + ms_term, add)

    # the closed form: exact for a homogeneous unlit volume, one sample per ray
    if scene.lit:
        add("closed_form", None, np.nan, np.nan, False, "lit: shadowing varies along the ray, Beer's law over the chord is not the answer")
    else:
        cf, _ = ctx.preview("closed_form", ctx.h0)
        model = image_error(cf, ref.limit, metric)
        if homogeneous:  # one sample per ray, no termination: the reference's fit with one sample per ray
            a, b = _fit_time(ctx, ref)
            secs = a + b * width * height
            add("closed_form", None, secs, model, model <= target, "homogeneous: closed form exact",
                dict(march="closed_form", step=ctx.h0, reconstruct=reconstruct, shadow_factor=1.0,
                     terms=dict(discretization=0.0, model=model, termination=0.0)))
        else:
            add("closed_form", None, np.nan, model, False,
                f"heterogeneous: one sample per ray is off by {model:.2g} (measured)")

    for name, march_at in (("trapezoid", lambda h: "trapezoid"), ("left_riemann", lambda h: "left_riemann")):
        m = measure(name, march_at, ORDERS[name])
        measured[name] = m
        consider(name, m, march_at, model_of(m))

    grid = accel.MacroGrid(scene, classify=classify) if not scene.volume.oblique else None
    empty = grid.empty_fraction if grid is not None else 0.0
    if grid is None:
        add("skip_empty", None, np.nan, np.nan, False, "oblique volume: no bricks")
    elif empty == 0:
        add("skip_empty", None, np.nan, np.nan, False, "dense: no empty brick to skip")
    else:
        spec = accel.skip_empty(grid)
        m = measure("skip_empty", lambda h: spec, ORDERS["skip_empty"])
        consider("skip_empty", m, lambda h: spec, model_of(m),
                 f"; {100 * empty:.0f}% of bricks empty")

    adaptive = accel.Adaptive.preset(scene, classify)
    m = measure("adaptive", lambda h: adaptive, ORDERS["adaptive"])
    consider("adaptive", m, lambda h: adaptive, model_of(m), "; step grows as T falls")

    if grid is not None and not (scene.lit and homogeneous):
        smax = float(np.max(grid.sigma_max, initial=0.0))
        if smax > 0:
            def stored_at(h, smax=smax):  # the densest brick steps h, thinner ones up to 4 h: the scheme scales with h
                return accel.stored_steps(accel.StepGrid(scene, tau_max=smax * h, classify=classify), max_factor=4.0)
            m = measure("stored_steps", stored_at, ORDERS["stored_steps"])
            consider("stored_steps", m, stored_at, model_of(m),
                     "; per-brick steps tau_max / sigma_max")

    if reconstruct != "nearest":
        m = measure("nearest", lambda h: "front_to_back", ORDERS["nearest"], reconstruct="nearest")
        consider("nearest", m, lambda h: "front_to_back", model_of(m),
                 f"; reconstruction term against {reconstruct}", reconstruct_="nearest")

    if classify == "post" and scene.lit:
        add("preintegrated", None, np.nan, np.nan, False, "lit: a pre-integration table holds emission and absorption only")
    elif classify == "post" and scene.volume.data.ndim == 3:
        m = measure("preintegrated", lambda h: "front_to_back", 2, classify="preintegrated")
        consider("preintegrated", m, lambda h: "front_to_back", model_of(m),
                 "; pre-integrated segments (exact for a linear field between samples)", classify_="preintegrated")

    if scene.lit:
        m = measure("shadow_2x", lambda h: "front_to_back", ORDERS["shadow_2x"], shadow_factor=2.0)
        consider("shadow_2x", m, lambda h: "front_to_back", model_of(m),
                 "; shadow step twice the step")
        _consider_path_tracing(ctx, ref, target, add, ms_term=ms_term,
                               pilot=None if ms is None else (ms.single, ms.per_single_path * 2 * ms.spp * ctx.pw * ctx.ph,
                                                              ms.spp, ms.var_single))
        if ms is not None:
            _consider_multiple_scattering(ctx, ms, target, add)
    else:
        add("path_trace", None, np.nan, np.nan, False, "no scattering: the marcher converges deterministically")

    kept = [i for i, c in enumerate(candidates) if c.kept and i in chosen_cfg or (c.kept and c.spp is not None)]
    if not kept:
        best = min(range(len(candidates)), key=lambda i: candidates[i].error if np.isfinite(candidates[i].error) else np.inf)
        raise VolkitError(f"plan: no candidate meets {metric} {units} error {tolerance:g} at steps down to "
                          f"{ctx.h0 / MIN_STEP:.3g} (closest: {candidates[best].name}, {candidates[best].error:.2g}); "
                          "raise the tolerance")
    exact_cf = [i for i in kept if candidates[i].name == "closed_form"]
    # the closed form takes one sample per ray, fewer than any marcher: where it is exact it is the cheapest,
    # whatever the preview's timings (a few milliseconds each, noisy) say
    pick = exact_cf[0] if exact_cf else min(kept, key=lambda i: candidates[i].seconds)
    # the default render, where it meets the tolerance, gives way only to a candidate clearly faster, measured
    # where the renders are short (the time model's noise must not make the plan slower than the default)
    verdict, timed = None, ()
    if not exact_cf and default is not None and default in kept and pick != default:
        verdict = _versus_default(candidates[pick].seconds, candidates[default].seconds,
                                  _full_render(ctx, chosen_cfg.get(pick), candidates[pick].spp,
                                               MS_BOUNCES if candidates[pick].name == "path_trace_multiple" else 1),
                                  _full_render(ctx, chosen_cfg[default]), ctx.clock,
                                  total=0.0 if backend == "cpu" else MEASURE_TOTAL)
        if verdict.measured is not None:
            timed = (pick, default)
            for i, sec in zip(timed, verdict.measured):
                candidates[i] = replace(candidates[i], measured_seconds=sec)
        if not verdict.use_pick:
            pick = default
    fastest = candidates[pick].seconds
    for i in kept:
        c = candidates[i]
        if i == pick:
            why = ("one sample per ray, no marcher is cheaper" if i in exact_cf else
                   "the cheapest that meets the tolerance" if verdict is None else
                   f"the cheapest that meets the tolerance, {verdict.reason}" if verdict.use_pick else verdict.reason)
            reason = c.reason + "; chosen: " + why
        elif i in timed:
            reason = c.reason + f"; meets the tolerance, not chosen: {verdict.reason}"
        else:
            reason = c.reason + (f"; meets the tolerance, {c.seconds / fastest:.2g}x the chosen time" if fastest > 0
                                 else "; meets the tolerance")
        candidates[i] = replace(c, reason=reason, chosen=i == pick)
    for i, c in enumerate(candidates):
        if not c.kept and np.isfinite(c.error) and c.error > target and "exceeds" not in c.reason and i not in kept:
            candidates[i] = replace(c, reason=c.reason + f"; {c.error:.2g} > {target:.2g} (half the tolerance)")
    if grid is not None and empty > 0:
        skip = next((c for c in candidates if c.name == "skip_empty" and c.kept), None)
        plain = next((c for c in candidates if c.name == "front_to_back" and c.kept), None)
        if skip is not None and plain is not None and plain.seconds > 0:
            notes.append(f"sparse: empty-space skipping saves {100 * (1 - skip.seconds / plain.seconds):.0f}% "
                         f"({100 * empty:.0f}% of bricks empty)")
    chosen = candidates[pick]
    if chosen.spp is not None:
        return Plan(scene.name, width, height, tolerance, metric, units, backend, "path_trace", None, None, reconstruct,
                    classify, 0.0, None, chosen.spp, "none", chosen.seconds, chosen.error,
                    dict(monte_carlo=chosen.error), tuple(candidates), tuple(notes), time.perf_counter() - t_start,
                    bounces=MS_BOUNCES if chosen.name == "path_trace_multiple" else 1)
    cfg = chosen_cfg[pick]
    accel_name = {"skip_empty": "empty-space skipping", "adaptive": "adaptive steps",
                  "stored_steps": "stored steps"}.get(chosen.name, "none")
    return Plan(scene.name, width, height, tolerance, metric, units, backend, chosen.name, cfg["march"], cfg["step"],
                cfg["reconstruct"], cfg.get("classify", classify), cfg.get("threshold", ctx.threshold),
                cfg["step"] * cfg["shadow_factor"] if scene.lit else None,
                None, accel_name, chosen.seconds, chosen.error, cfg["terms"], tuple(candidates), tuple(notes),
                time.perf_counter() - t_start)


def _full_render(ctx, cfg, spp=None, bounces=1):
    """A function rendering the full image once with a candidate's settings (what :func:`_versus_default` times);
    a path tracer's row traces ``bounces`` collisions per path, as its plan does (:attr:`Plan.bounces`)."""
    if cfg is None:  # the path tracer's rows carry no marcher settings
        import volkit.montecarlo as montecarlo  # a stage, loaded only for lit scenes

        return lambda: montecarlo.path_trace(ctx.scene, ctx.width, ctx.height, spp=spp, max_bounces=bounces, seed=0,
                                             reconstruct=ctx.reconstruct, classify=ctx.classify, backend=ctx.backend,
                                             progress=False)
    kw = dict(step=cfg["step"], reconstruct=cfg["reconstruct"], classify=cfg.get("classify", ctx.classify),
              march=cfg["march"], threshold=cfg.get("threshold", ctx.threshold), post=ctx.scene.options.get("post"))
    if ctx.lit:
        kw["shadow_step"] = cfg["step"] * cfg["shadow_factor"]

    def run():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the default's thick-step warning: its error is measured
            return _engine_render(ctx.backend, ctx.scene, ctx.width, ctx.height, progress=False, **kw)

    return run


def _consider_default(ctx, ref: _Measured, target, term, add):
    """The default render (``volkit.render`` with no settings but the model's filter and classification) as a
    candidate: its preview measured against the reference's limit. Returns its index in the table, or None.

    Its error is measured, not modelled: the preview at the default step and threshold against the Richardson
    limit, plus the limit's own termination bias. Its time is the reference's fit at the default step, scaled by
    the ratio of the samples the two evaluated (the default's larger threshold stops rays earlier).
    """
    scene = ctx.scene
    march = resolve_march(scene, "auto", ctx.reconstruct, ctx.classify)
    if march == "closed_form":
        return None  # the closed-form candidate is the default render there
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h = resolve_step(scene, None, ctx.classify if ctx.reconstruct != "nearest" else None)  # as _render._stages
    evaluated = []
    try:
        img, _ = ctx.preview(march, h, threshold=_march.DEFAULT_THRESHOLD, samples=evaluated)
    except VolkitError as exc:
        add("default", None, np.nan, np.nan, False, f"refused here: {exc}")
        return None
    measured = image_error(img, ref.limit, ctx.metric)
    error = measured + term
    a, b = _fit_time(ctx, ref)
    ref_evaluated = ref.evaluated[1] * ref.steps[1] / h if ref.evaluated and ref.evaluated[1] > 0 else 0.0
    share = evaluated[0] / ref_evaluated if ref_evaluated > 0 else 1.0
    seconds = a + b * ctx.work(h, ctx.full_samples) * share
    kept = error <= target
    reason = (f"volkit.render's defaults ({march}, step {h:.4g}, threshold {_march.DEFAULT_THRESHOLD:g}): "
              f"measured {measured:.2g} on the preview")
    return add("default", h, seconds, error, kept, reason,
               dict(march=march, step=h, reconstruct=ctx.reconstruct, classify=ctx.classify, shadow_factor=1.0,
                    threshold=_march.DEFAULT_THRESHOLD, terms=dict(measured=measured, termination=term)))


def _pilot(ctx, bounces, spp, seeds=(1, 2)):
    """Two path-traced previews of ``spp`` samples (independent seeds) in the error's units, their time, and the
    per-sample variance per pixel from the samples themselves (linear units, averaged over the two: ``2 (spp - 1)``
    degrees of freedom), None where the path tracer gives none."""
    import volkit.montecarlo as montecarlo  # a stage module, loaded only for lit scenes

    runs, seconds, variance = [], 0.0, []
    for seed in seeds:
        t = ctx.clock()
        img = montecarlo.path_trace(ctx.scene, ctx.pw, ctx.ph, spp=spp, max_bounces=bounces, seed=seed,
                                    reconstruct=ctx.reconstruct, classify=ctx.classify, backend=ctx.backend,
                                    progress=False)
        seconds += ctx.clock() - t
        runs.append(ctx.convert(img.radiance))
        stderr = img.info.get("stderr")
        variance.append(None if stderr is None else spp * np.asarray(stderr) ** 2)
    return runs, seconds, (None if any(v is None for v in variance) else 0.5 * (variance[0] + variance[1]))


def _chi2_quantile(dof, p):
    """The ``p``-quantile of the chi-square distribution with ``dof`` degrees of freedom: exact for 1 and 2,
    Wilson and Hilferty's cube-root normal approximation above (about 6% under the exact value at dof 6,
    p = 0.01, and closer as dof grows: on the safe side for :func:`_max_spp`'s variance bound)."""
    z = NormalDist().inv_cdf(p)
    if dof <= 1:
        return NormalDist().inv_cdf(0.5 + 0.5 * p) ** 2
    if dof <= 2:
        return -2.0 * math.log1p(-p)
    c = 2.0 / (9.0 * dof)
    return dof * max(0.0, 1.0 - c + z * math.sqrt(c)) ** 3


def _max_spp(var_max, dof, n_values, target, miss=MAX_MISS):
    """Samples per pixel for a max error under ``target`` with probability at least ``1 - 2 miss``.

    Each of the image's ``n_values`` pixel channels is a mean of ``spp`` independent samples of variance
    ``sigma_i^2``; by the central limit theorem its error is normal, ``N(0, sigma_i^2 / spp)``, and by the union
    bound ``P(max_i |e_i| > t) <= 2 N Phi(-t sqrt(spp) / sigma_max)``, at most ``miss`` for
    ``spp = (z sigma_max / t)^2``, ``z = Phi^-1(1 - miss / (2 N))``. ``sigma_max^2`` is not known: the pilot's
    per-pixel variance estimates (``dof`` degrees of freedom each) have the largest ``var_max``; the pixel with
    the largest true variance has an estimate under ``sigma_max^2 chi2_miss(dof) / dof`` with probability
    ``miss`` only (normal samples), and ``var_max`` is at least that estimate, so
    ``sigma_max^2 <= var_max dof / chi2_miss(dof)`` with probability ``1 - miss``.

    Parameters
    ----------
    var_max : float
        The largest per-sample variance estimate over the pilot's pixel channels.
    dof : int
        Its degrees of freedom.
    n_values : int
        Pixel channels of the image (width x height x 3).
    target : float
        The max error to stay under.
    miss : float
        The probability allowed to each of the two failures (the variance under-estimated, a pixel off by more).

    Returns
    -------
    float
        The samples per pixel (not rounded).
    """
    z = NormalDist().inv_cdf(1.0 - miss / (2.0 * max(1, n_values)))
    sigma2 = var_max * dof / _chi2_quantile(dof, miss)
    return (z / target) ** 2 * sigma2


def _spp_for(ctx, runs, pilot_spp, target, var_sample=None):
    """Samples per pixel for an error ``target`` from two pilot means, and the noise of their mean (the check's).

    ``var_sample`` is the samples' own per-pixel variance (``Image.info["stderr"]``, linear units, from both
    pilots: ``2 (pilot_spp - 1)`` degrees of freedom), else ``pilot_spp (a - b)^2 / 2`` (two independent means of
    ``pilot_spp`` samples: one degree of freedom). RMSE: ``spp = mean(var) / target^2`` (in display units from
    the pilots' difference in those units). Max: :func:`_max_spp`, a bound with a stated confidence (the max
    error under ``target`` with probability at least 98%, under the central limit theorem per pixel and the
    preview's pixels standing for the image's); in display units the linear variance is scaled by the square
    of the post-processing's steepest slope over ``[0, 2 L_max]`` (a Lipschitz bound: ``|post(x) - post(y)| <=
    L |x - y|``; the built-in post-processings are steepest at 0, where multiple scattering's brighter pixels
    cannot move it)."""
    a, b = runs
    n_pix = ctx.width * ctx.height * 3
    if ctx.metric == "rmse":
        var = var_sample if var_sample is not None and ctx.units == "linear" else pilot_spp * 0.5 * (a - b) ** 2
        spp = float(np.mean(var)) / target**2
        noise = math.sqrt(float(np.mean(var)) / (2 * pilot_spp))
        return max(1, int(math.ceil(spp))), noise
    dof = 2 * (pilot_spp - 1) if var_sample is not None else 1
    if var_sample is None:
        var_sample, scale = pilot_spp * 0.5 * (a - b) ** 2, 1.0  # in the error's units already
    else:
        scale = 1.0 if ctx.units == "linear" else _post_slope(ctx.post, 2.0 * ctx.linear_bound)
        if not np.isfinite(scale):
            raise VolkitError("plan: metric='max' in display units needs a bound of the radiance (a point light "
                              "inside the volume has none); use units='linear' or metric='rmse'")
    var_max = float(np.max(var_sample)) * scale**2
    spp = _max_spp(var_max, dof, n_pix, target)
    noise = NormalDist().inv_cdf(1.0 - MAX_MISS / (2.0 * n_pix)) * math.sqrt(var_max / (2 * pilot_spp))
    return max(1, int(math.ceil(spp))), noise


@dataclass
class _Scattering:
    """The multiple-scattering pilot: what paths of up to ``MS_BOUNCES`` collisions add to single scattering."""

    estimate: float  # the contribution's size (the metric, noise removed)
    upper: float  # its upper confidence bound
    spp: int  # samples per pixel of each of the four pilots
    runs: list  # the two multiple-scattering pilot means
    single: list  # the two single-scattering pilot means
    per_path: float  # seconds per multiple-scattering path (per pixel sample)
    per_single_path: float
    var_multi: object = None  # per-sample variances per pixel (the path tracer's own), or None
    var_single: object = None


def _scattering(ctx, target):
    """Estimate the multiple-scattering contribution from pilot path tracings of 1 and of ``MS_BOUNCES`` bounces.

    ``d = mean_multi - mean_single`` per pixel, with variance ``v = ((m1 - m2)^2 + (s1 - s2)^2) / 4`` from the
    pilots' pairs of independent runs. RMSE: ``mean(d^2 - v)`` is unbiased for the contribution's mean square
    (the estimate); less two standard errors over the pixels (channels averaged per pixel: a grey medium's are
    one measurement) it is the lower bound, and ``sqrt(mean(d^2))``, which also holds the pilots' noise, the upper
    one (no variance estimate enters it, so a heavy-tailed pilot cannot make it too small); max:
    ``max(|d| -+ z sd)`` with ``z`` the union bound's over the preview's values and ``sd`` from the path tracer's
    own per-pixel variances where it gives them. While ``target`` lies between the bounds the pilots double, to 256 samples per
    pixel; then the estimate decides."""
    spp = 16
    while True:
        multi, t_multi, var_multi = _pilot(ctx, MS_BOUNCES, spp, seeds=(101 + spp, 102 + spp))
        single, t_single, var_single = _pilot(ctx, 1, spp, seeds=(1 + spp, 2 + spp))
        d = 0.5 * (multi[0] + multi[1]) - 0.5 * (single[0] + single[1])
        v = ((multi[0] - multi[1]) ** 2 + (single[0] - single[1]) ** 2) / 4.0
        if ctx.metric == "rmse":
            per_pixel = np.mean(d * d - v, axis=-1).reshape(-1)
            ms2 = float(np.mean(per_pixel))
            band = 2.0 * float(np.std(per_pixel)) / math.sqrt(max(1, per_pixel.size - 1))
            estimate = math.sqrt(max(0.0, ms2))
            lower, upper = math.sqrt(max(0.0, ms2 - band)), math.sqrt(float(np.mean(d * d)))
        else:
            # |d_i| is within z sd_i of the contribution at every pixel channel at once (normal noise, the union
            # bound over the preview's values, probability 1 - MAX_MISS); sd_i from the path tracer's own
            # per-sample variances (2 (spp - 1) degrees of freedom each, raised to their chi-square bound; display
            # units: times the post-processing's steepest slope), else from the pilots' pairs
            z = NormalDist().inv_cdf(1.0 - MAX_MISS / (2.0 * d.size))
            if var_multi is not None and var_single is not None:
                dof = 2 * (spp - 1)
                scale = 1.0 if ctx.units == "linear" else _post_slope(ctx.post, 2.0 * ctx.linear_bound)
                v = (var_multi + var_single) / (2.0 * spp) * scale**2 * dof / _chi2_quantile(dof, MAX_MISS)
            estimate = float(np.max(np.abs(d)))
            lower = max(0.0, float(np.max(np.abs(d) - z * np.sqrt(v))))
            upper = float(np.max(np.abs(d) + z * np.sqrt(v)))
        if lower > target or upper <= target or spp >= 256:
            paths = 2 * spp * ctx.pw * ctx.ph
            return _Scattering(estimate, upper, spp, multi, single, t_multi / paths, t_single / paths, var_multi,
                               var_single)
        spp *= 2


def _consider_multiple_scattering(ctx, ms: _Scattering, target, add):
    """The path tracer with multiple scattering (up to ``MS_BOUNCES`` collisions): spp from its pilot's variance."""
    spp, _ = _spp_for(ctx, ms.runs, ms.spp, target, ms.var_multi)
    predicted = ms.per_path * spp * ctx.width * ctx.height
    bound = ("" if ctx.metric == "rmse" else
             f" (max error <= {target:.2g} with probability >= {100 * (1 - 2 * MAX_MISS):.0f}%: normal pixels, union bound)")
    return add("path_trace_multiple", None, predicted, target, True,
               f"multiple scattering adds {ms.estimate:.2g}: paths of up to {MS_BOUNCES} collisions, variance from a "
               f"{ms.spp}-spp pilot{bound}", spp=spp)


def _consider_path_tracing(ctx, ref: _Measured, target, add, pilot=None, ms_term=0.0):
    """The path tracer (one bounce: the marcher's single scattering): spp from a pilot's variance, checked for bias.

    ``pilot`` is ``(runs, seconds, spp, variance)`` of single-scattering pilots already traced (the scattering
    estimate's);
    ``ms_term`` the multiple scattering a single-scattering render misses (added to its error)."""
    if pilot is None:
        pilot_spp = 4
        try:
            runs, seconds, variance = _pilot(ctx, 1, pilot_spp)
        except VolkitError as exc:
            add("path_trace", None, np.nan, np.nan, False, f"refused here: {exc}")
            return
    else:
        runs, seconds, pilot_spp, variance = pilot
    a, b = runs
    mean = 0.5 * (a + b)
    budget = target - ms_term
    if budget <= 0:
        add("path_trace", None, np.nan, ms_term, False, f"single scattering misses multiple scattering's {ms_term:.2g}")
        return
    spp, noise_of_check = _spp_for(ctx, runs, pilot_spp, budget, variance)
    per_path = seconds / (2 * pilot_spp * ctx.pw * ctx.ph)
    predicted = per_path * spp * ctx.width * ctx.height
    bias = image_error(mean, ref.limit, ctx.metric)
    if bias > 3.0 * noise_of_check + 0.5 * target:
        add("path_trace", None, predicted, bias, False,
            f"the pilot's mean differs from the marcher by {bias:.2g} (noise {noise_of_check:.2g}): not the same model "
            "here", spp=spp)
        return
    add("path_trace", None, predicted, target, True, f"variance from a {pilot_spp}-spp pilot: error ~ sigma / sqrt(spp)",
        spp=spp)
