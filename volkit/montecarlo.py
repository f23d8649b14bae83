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
  the tentative collisions instead: the same mean, a lower variance.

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
from ._majorant import majorant, reconstructed_range
from ._scene import Image, Scene
from ._transfer import rgb_extinction_error

__all__ = [
    "majorant",
    "reconstructed_range",
    "checked_majorant",
    "free_flight",
    "delta_tracking_transmittance",
    "ratio_tracking_transmittance",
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


def _check_rng(rng):
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        raise VolkitError("pass a seeded numpy Generator (np.random.default_rng(seed)) or an integer seed: results must be reproducible")
    return np.random.default_rng(check_seed(rng, "seed"))


def _track(field, origins, directions, t_enter, t_exit, sigma_max, rng, mode):
    """Tentative collisions at rate sigma_max for all rays at once; see the module notes.

    The rays still in flight are kept as compact arrays (in their original order, so the random
    numbers go to the same rays as with index gathers) and shrunk as rays leave or collide.
    ``field`` may return ``None`` for the emission (ratio tracking needs sigma_t only; the caller
    then classifies the collisions itself).
    """
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    t0 = np.asarray(t_enter, dtype=np.float64).reshape(-1)
    tx = np.asarray(t_exit, dtype=np.float64).reshape(-1)
    sigma_max = float(sigma_max)
    if not (np.isfinite(sigma_max) and sigma_max > 0):
        raise VolkitError(f"sigma_max must be a positive finite majorant, got {sigma_max!r}")
    n = len(o)
    weight = np.ones(n)  # ratio tracking: running product of null-collision probabilities
    collided = np.zeros(n, dtype=bool)
    t_hit = tx.copy()
    value = np.zeros(n)
    sigma = np.zeros(n)
    emission = np.zeros((n, 3))
    idx = np.flatnonzero(tx > t0)  # the rays in flight, and their compact state:
    o_a, d_a, t_a, tx_a, w_a = o[idx], d[idx], t0[idx].copy(), tx[idx], np.ones(idx.size)
    iters = 0
    while idx.size:
        iters += 1
        if iters > _MAX_ITER:
            raise VolkitError("tracking did not finish; is sigma_max far too small for the chord length?")
        t_a += rng.exponential(1.0 / sigma_max, size=idx.size)
        inside = t_a < tx_a
        if not inside.all():
            if mode == "ratio":
                weight[idx[~inside]] = w_a[~inside]
                w_a = w_a[inside]
            idx, o_a, d_a, t_a, tx_a = idx[inside], o_a[inside], d_a[inside], t_a[inside], tx_a[inside]
            if not idx.size:
                break
        v, s, e = field(o_a + t_a[:, None] * d_a)
        if np.any(s > sigma_max * (1 + 1e-9)):
            raise VolkitError(f"sigma_t = {s.max():.4g} exceeds the majorant sigma_max = {sigma_max:.4g}; "
                              f"tracking is biased then: raise sigma_max to at least {s.max():.4g} (see volkit.montecarlo.majorant)")
        if mode == "ratio":
            w_a *= 1.0 - s / sigma_max
            continue
        real = rng.random(idx.size) < s / sigma_max
        if real.any():
            hit = idx[real]
            collided[hit], t_hit[hit], value[hit], sigma[hit] = True, t_a[real], v[real], s[real]
            if e is not None:
                emission[hit] = e[real]
            stay = ~real
            idx, o_a, d_a, t_a, tx_a = idx[stay], o_a[stay], d_a[stay], t_a[stay], tx_a[stay]
    return collided, t_hit, value, sigma, emission, weight


def free_flight(field, origins, directions, t_enter, t_exit, sigma_max, rng):
    """Sample each ray's first real collision by delta tracking.

    Parameters
    ----------
    field : callable
        ``field(points (M, 3)) -> (value, sigma_t, emission)``, the classified medium.
    origins, directions : array_like, shape (N, 3)
        The rays ``origin + t * direction`` (unit directions: ``t`` is a distance).
    t_enter, t_exit : array_like, shape (N,)
        The segment of each ray to track.
    sigma_max : float
        A majorant, positive and finite: at least ``sigma_t`` everywhere on the segments (the tracking is
        unbiased only then).
    rng : numpy.random.Generator or int
        A seeded generator, or the seed of one.

    Returns
    -------
    collided : (N,) bool, False where the ray left the segment first
    t : (N,) collision distance (``t_exit`` for escaped rays)
    value, sigma_t, emission : the field at the collision (zeros where escaped)
    """
    rng = _check_rng(rng)
    c, t, v, s, e, _ = _track(field, origins, directions, t_enter, t_exit, sigma_max, rng, "delta")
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
    """

    spp: int
    max_bounces: int
    seed: int
    sigma_max: float
    budget: int
    first: np.ndarray = _field(compare=False, repr=False)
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

    def _label(self) -> dict:
        return {"spp": self.spp, "max_bounces": self.max_bounces}

    def __call__(self, field, origins, directions, t_enter, t_exit, step, background, *, threshold=0.0, jitter=None,
                 record=False):
        raise VolkitError("a PathTracePass is one pass of the GPU path tracer; on the CPU call "
                          "volkit.montecarlo.path_trace(scene, ...) (backend='cpu')")


def _gpu_path_trace(scene, width, height, spp, max_bounces, seed, reconstruct, classify, smax, budget=None, clip=None):
    """The GPU path tracer's passes (see :func:`path_trace`); ``smax`` is the checked majorant.

    Sample ``s`` of a pixel draws its random numbers from a hash of (seed, pixel, s)
    (``glsl/march_path.glsl``), so its value does not depend on the pass computing it.
    Each pass runs every pixel that is not done from its next sample index until the
    shader's loop budget is spent (``budget``: the renderer's ``loop_budget()`` by
    default, below llvmpipe's cap of 65535 iterations per pixel there); the sample in
    flight then is dropped and redone in the next pass. Every sample index
    ``0 .. spp - 1`` is computed exactly once, whatever the passes: the estimate is
    the same as in one pass.
    """
    gpu = registry.engine("gpu")  # by name: a stage module imports no engine
    t0 = time.perf_counter()
    budget = int(budget or gpu.default_renderer().loop_budget())
    first = np.zeros((height, width), dtype=np.int64)
    sums, sums2 = np.zeros((height, width, 3)), np.zeros((height, width, 3))
    passes, seen = 0, 0.0
    while np.any(first < spp):
        spec = PathTracePass(spp=spp, max_bounces=max_bounces, seed=int(seed), sigma_max=smax, budget=budget, first=first)
        img = gpu.render(scene, width, height, reconstruct=reconstruct, classify=classify, march=spec, clip=clip)
        info = img.info
        check_majorant_seen(info["sigma_seen"], smax)
        seen = max(seen, info["sigma_seen"])
        if np.any((info["done"] == 0) & (first < spp)):
            raise VolkitError(f"one path of this scene needs more loop iterations than the GPU driver allows a pixel "
                              f"({info['budget']}, llvmpipe's cap); lower max_bounces or use backend='cpu'")
        sums, sums2, first, passes = sums + info["sums"], sums2 + info["sums2"], first + info["done"], passes + 1
    mean = sums / spp
    var = np.maximum(sums2 / spp - mean * mean, 0.0) * spp / max(spp - 1, 1)
    img.radiance = mean
    for key in ("sums", "sums2", "done"):
        del img.info[key]
    img.info.update(spp=spp, seed=seed, passes=passes, seconds=time.perf_counter() - t0, stderr=np.sqrt(var / spp),
                    sigma_seen=seen)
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


def path_trace(scene, width=64, height=64, *, spp=16, max_bounces=8, seed=0, reconstruct="trilinear",
               classify="post", sigma_max=None, batch=1 << 18, progress=None, backend="cpu", clip=None):
    """Render a scene by volumetric path tracing (see the module notes).

    Parameters
    ----------
    scene : volkit.Scene (lights and an albedo make the medium scatter)
    spp : samples (paths) per pixel
    max_bounces : collisions per path; 1 = emission plus single scattering
    seed : every random number comes from ``np.random.default_rng(seed)``
    sigma_max : majorant; default :func:`majorant`; a smaller one is refused (:func:`checked_majorant`)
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
    if backend == "gpu":
        gpu = registry.engine("gpu")  # by name: a stage module imports no engine

        if not (isinstance(reconstruct, str) and isinstance(classify, str)):
            raise VolkitError("the GPU path tracer takes stage names (reconstruct, classify), not Python functions")
        smax = checked_majorant(gpu.cpu_twin(scene), sigma_max, classify, reconstruct)  # the GPU's tabulated classification
        return _gpu_path_trace(scene, width, height, spp, max_bounces, seed, reconstruct, classify, smax, clip=clip)
    if backend != "cpu":
        raise VolkitError(f"unknown backend {backend!r}; choose 'cpu' or 'gpu'")
    rng = np.random.default_rng(int(seed))
    recon = _reconstruct.get_filter(reconstruct)
    cls = _classify.get_classifier(classify)
    vol, tf = scene.volume, scene.transfer
    sigma_max = checked_majorant(scene, sigma_max, classify, reconstruct)  # 1e-12 for an empty medium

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

    def transmit(x, to_light, dist):  # ratio-tracked shadow rays through the (clipped) medium
        te2, tx2 = _clip.clip_interval(x, to_light, *_march.intersect_box(x, to_light, lower, upper), planes)
        return ratio_tracking_transmittance(tracked, x, to_light, te2, np.minimum(tx2, dist), sigma_max, rng)

    o_all, d_all = scene.camera.rays(width, height)
    o_all, d_all = o_all.reshape(-1, 3), d_all.reshape(-1, 3)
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
        for bounce in range(max_bounces):
            te, tx = _clip.clip_interval(o[alive], d[alive], *_march.intersect_box(o[alive], d[alive], lower, upper), planes)
            ts, si, sn = _surfaces.first_hit(scene.surfaces, o[alive], d[alive])  # all inf without surfaces
            if scene.surfaces:
                tx = np.maximum(np.minimum(tx, ts), te)  # the medium ends at the first surface
            hit, t, v, sig, emi = free_flight(tracked, o[alive], d[alive], te, tx, sigma_max, rng)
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
            x = o[alive] + t[:, None] * d[alive]
            L[alive] += beta[alive] * emi
            albedo = tf.albedo(v)
            direct = np.broadcast_to(ambient, (len(alive), 3)).copy()
            for lt in sources:
                to_light, dist, E = lt.incident(x)
                T = transmit(x, to_light, dist) * _surfaces.visibility(scene.surfaces, x, to_light, dist)
                direct += (phase(np.sum(to_light * d[alive], axis=1)) * T)[:, None] * E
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
        np.add.at(acc, ids, L)
        np.add.at(acc2, ids, L * L)
        bar.update(min(s + batch, total))
    bar.close()
    mean = acc / spp
    var = np.maximum(acc2 / spp - mean * mean, 0.0) * spp / max(spp - 1, 1)
    info = dict(spp=spp, max_bounces=max_bounces, seed=seed, sigma_max=sigma_max, seconds=time.perf_counter() - t0,
                backend="cpu-montecarlo", stderr=np.sqrt(var / spp).reshape(height, width, 3))
    zeros = np.zeros((height, width))
    return Image(mean.reshape(height, width, 3), zeros, zeros.astype(np.int64), zeros, post=_post.default, info=info)
