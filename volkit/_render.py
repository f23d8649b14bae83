"""The CPU reference renderer: scenes, images and single-ray traces."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import classify as _classify
from . import march as _march
from . import post as _post
from . import reconstruct as _reconstruct
from . import _budget, _oblique, _validate
from ._camera import Camera, check_image_size
from ._errors import VolkitError, check_positive, check_seed
from ._transfer import TransferFunction
from ._volume import Volume

__all__ = ["Scene", "Image", "RayRecord", "render", "trace", "trace_pixel", "jitter_offsets", "pcg_hash", "default_step"]


@dataclass
class Scene:
    """Everything a render needs besides the stage choices.

    Parameters
    ----------
    volume : Volume
    transfer : TransferFunction
    camera : Camera
    background : RGB radiance seen where rays leave the volume (default black).
    name : str
    """

    volume: Volume
    transfer: TransferFunction
    camera: Camera
    background: tuple = (0.0, 0.0, 0.0)
    name: str = "scene"
    options: dict = field(default_factory=dict)  # render defaults from a scene file (width, height, step, ...)
    lights: tuple = ()  # volkit.light sources; none means emission-absorption only
    phase: Callable | None = None  # phase function of lit scenes (default isotropic)

    def __post_init__(self):
        if not isinstance(self.volume, Volume):
            raise VolkitError(f"Scene.volume must be a volkit.Volume, got {type(self.volume).__name__}")
        if not isinstance(self.transfer, TransferFunction):
            raise VolkitError(f"Scene.transfer must be a volkit.TransferFunction, got {type(self.transfer).__name__}")
        if not isinstance(self.camera, Camera):
            raise VolkitError(f"Scene.camera must be a volkit.Camera, got {type(self.camera).__name__}")
        bg = np.asarray(self.background, dtype=np.float64)
        if bg.ndim == 0:
            bg = np.full(3, float(bg))
        if bg.shape != (3,) or not np.all(np.isfinite(bg)) or np.any(bg < 0):
            raise VolkitError(f"Scene.background must be an RGB triple of finite values >= 0, got {self.background!r}")
        self.background = tuple(float(c) for c in bg)
        from . import light as _light

        self.lights = tuple(self.lights)
        for lt in self.lights:
            if not isinstance(lt, (_light.PointLight, _light.DirectionalLight, _light.AmbientLight)):
                raise VolkitError(f"Scene.lights must hold volkit.light lights, got {type(lt).__name__}")

    @property
    def lit(self) -> bool:
        """True when lighting has work to do: there are lights and the medium can scatter."""
        return bool(self.lights) and self.transfer.scatters


@dataclass
class Image:
    """A rendered image: linear radiance plus per-pixel transmittance and diagnostics."""

    radiance: np.ndarray  # (H, W, 3) linear
    transmittance: np.ndarray  # (H, W)
    samples: np.ndarray  # (H, W) samples taken per pixel
    depth: np.ndarray  # (H, W) ray parameter where marching stopped
    post: Callable = _post.default
    info: dict = field(default_factory=dict)

    @property
    def display(self) -> np.ndarray:
        """``post(radiance)``: display values in [0, 1]."""
        return self.post(self.radiance)

    @property
    def shape(self):
        return self.radiance.shape[:2]

    def to_uint8(self) -> np.ndarray:
        return _post.to_uint8(self.display)


@dataclass
class RayRecord:
    """Everything that happened along one ray, sample by sample.

    The arrays have one entry per sample ``i``: ``t`` (ray parameter of the
    sample), ``dt`` (interval length), ``position`` (world, (n, 3)),
    ``value`` (reconstructed data value), ``sigma_t``, ``emission`` ((n, 3),
    the volume radiance Lv), ``transmittance`` (T *after* the sample),
    ``contribution`` ((n, 3), ``T_before (1 - b) Lv``) and ``radiance``
    ((n, 3), the sum of contributions so far). ``L`` and ``T`` are the
    final radiance (background included unless terminated) and transmittance.
    """

    t: np.ndarray
    dt: np.ndarray
    position: np.ndarray
    value: np.ndarray
    sigma_t: np.ndarray
    emission: np.ndarray
    transmittance: np.ndarray
    contribution: np.ndarray
    radiance: np.ndarray
    L: np.ndarray
    T: float
    origin: np.ndarray
    direction: np.ndarray
    t_enter: float
    t_exit: float
    terminated: bool
    background: np.ndarray
    step: float

    def __len__(self) -> int:
        return len(self.t)

    def table(self) -> dict:
        """Column name -> 1-D array, for CSV export (vectors split into _x/_y/_z or _r/_g/_b)."""
        cols = {"i": np.arange(len(self)), "t": self.t, "dt": self.dt}
        for a, c in enumerate("xyz"):
            cols[f"position_{c}"] = self.position[:, a]
        cols["value"], cols["sigma_t"] = self.value, self.sigma_t
        for name in ("emission", "contribution", "radiance"):
            arr = getattr(self, name)
            for a, c in enumerate("rgb"):
                cols[f"{name}_{c}"] = arr[:, a]
        cols["transmittance"] = self.transmittance
        return cols

    def to_csv(self) -> str:
        cols = self.table()
        lines = [",".join(cols)]
        for i in range(len(self)):
            lines.append(",".join(f"{cols[k][i]:.17g}" if k != "i" else str(cols[k][i]) for k in cols))
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict:
        out = {k: np.asarray(getattr(self, k)).tolist() for k in
               ("t", "dt", "position", "value", "sigma_t", "emission", "transmittance", "contribution", "radiance", "L",
                "origin", "direction", "background")}
        out.update(T=float(self.T), t_enter=float(self.t_enter), t_exit=float(self.t_exit),
                   terminated=bool(self.terminated), step=float(self.step), samples=len(self))
        return out


def pcg_hash(x):
    """The PCG-RXS-M-XS 32-bit hash (Jarzynski and Olano, "Hash Functions for GPU Rendering", JCGT 2020).

    Integer arithmetic modulo 2**32, so the GLSL twin produces identical bits.
    """
    x = np.asarray(x, dtype=np.uint32)
    with np.errstate(over="ignore"):
        state = x * np.uint32(747796405) + np.uint32(2891336453)
        word = ((state >> ((state >> np.uint32(28)) + np.uint32(4))) ^ state) * np.uint32(277803737)
        return (word >> np.uint32(22)) ^ word


def jitter_offsets(width: int, height: int, seed: int) -> np.ndarray:
    """Per-pixel start offsets ``u`` in [0, 1) for jittered sampling, shape ``(H, W)``.

    ``u = (pcg(pixel_index + pcg(seed)) >> 8) / 2**24`` with
    ``pixel_index = y * W + x``: 24-bit values, exact in float32, so the GPU
    renderer reproduces them bit for bit.
    """
    seed = check_seed(seed)
    idx = np.arange(width * height, dtype=np.uint64).astype(np.uint32)
    with np.errstate(over="ignore"):
        h = pcg_hash(idx + pcg_hash(np.uint32(seed % 2**32)))
    return ((h >> np.uint32(8)).astype(np.float64) / float(1 << 24)).reshape(height, width)


def default_step(volume: Volume) -> float:
    """Half the smallest voxel spacing: the Nyquist rate of trilinear reconstruction along any direction."""
    return 0.5 * float(volume.spacing.min())


def resolve_step(scene: Scene, step=None) -> float:
    """The render's sample distance: ``step``, else the scene file's ``step`` option, else :func:`default_step`.

    Parameters
    ----------
    scene : Scene
    step : float, optional

    Returns
    -------
    float
        A positive step in world units (shared by the CPU and the GPU engine).
    """
    if step is None:
        step = scene.options.get("step") or default_step(scene.volume)
    return check_positive(step, "step", "the sample distance in world units, e.g. 0.5 * voxel spacing")


def is_homogeneous(scene: Scene) -> bool:
    """True when every voxel has the same optical properties, so Beer's law holds in closed form."""
    d = scene.volume.data
    return d.ndim == 3 and d.min() == d.max()


def resolve_march(scene: Scene, march, reconstruct, classify):
    """``march="auto"``: the closed form where it is exact, front-to-back otherwise.

    The closed form is chosen only when the volume is constant and the
    reconstruction and classification are library references (any of them
    reproduces a constant), so the shortcut cannot change the image.
    """
    if march != "auto":
        return march
    refs = isinstance(reconstruct, str) and isinstance(classify, str)
    # A lit medium has a varying volume radiance (shadowing), even when homogeneous.
    return "closed_form" if refs and is_homogeneous(scene) and not scene.lit else "front_to_back"


def _thickest(scene) -> float:
    """The scene's largest extinction over the voxel range (the trilinear majorant; an estimate for other filters)."""
    from ._majorant import majorant

    return majorant(scene)


def _stages(scene, step, reconstruct, classify, march, shadow=None, shadow_step=None, threshold=0.0):
    march = resolve_march(scene, march, reconstruct, classify)
    homogeneous = isinstance(reconstruct, str) and isinstance(classify, str) and is_homogeneous(scene)
    classify_arg = classify
    reconstruct = _reconstruct.get_filter(reconstruct)
    classify = _classify.get_classifier(classify)
    march = _march.get_marcher(march)
    _validate.check_stages(scene.volume, scene.transfer, reconstruct, classify, march, classify_arg=classify_arg)
    step = resolve_step(scene, step)
    volume, transfer = scene.volume, scene.transfer

    def field(points):
        return classify(volume, transfer, points, reconstruct)

    if scene.lit:  # only then: no shadow rays without lights, no scattering without albedo
        from . import light as _light

        shadow_step = step if shadow_step is None else check_positive(shadow_step, "shadow_step")
        _light.warn_thick_steps(_thickest(scene), step, shadow_step, stacklevel=4)
        field = _light.lit_field(field, transfer, scene.lights, *volume.bounds, phase=scene.phase or _light.isotropic,
                                 shadow=shadow or _light.shadow_transmittance, shadow_step=shadow_step,
                                 threshold=threshold, homogeneous=homogeneous and shadow is None)
    return field, march, step


_Progress = _budget.Progress  # the progress bar (also used by volkit.montecarlo)


def render(
    scene: Scene,
    width: int = 256,
    height: int = 256,
    *,
    step: float | None = None,
    reconstruct="trilinear",
    classify="post",
    march="auto",
    post=None,
    threshold: float = _march.DEFAULT_THRESHOLD,
    seed: int | None = None,
    chunk: int = 8192,
    progress=None,
    backend: str = "cpu",
    shadow=None,
    shadow_step: float | None = None,
    max_samples: float | None = None,
    **gpu_options,
) -> Image:
    """Render a scene with the chosen pipeline stages.

    Parameters
    ----------
    scene : Scene
    width, height : int
        Image size in pixels.
    step : float, optional
        Sample distance along each ray in world units; default the scene's
        own (``scene.options["step"]``, e.g. from its file), else half the
        smallest voxel spacing (:func:`default_step`).
    reconstruct : name or callable ``(volume, points) -> values``
        ``"nearest"``, ``"trilinear"`` (default), ``"catmull_rom"``, or a function.
    classify : name or callable ``(volume, transfer, points, reconstruct) -> (value, sigma_t, emission)``
        ``"post"`` (default) or ``"pre"``.
    march : name or callable, see :mod:`volkit.march`
        ``"front_to_back"``, ``"left_riemann"``, ``"trapezoid"``, ``"closed_form"``, or ``"auto"``
        (default): the closed form for a homogeneous volume, where it is exact and
        takes one sample per ray, front-to-back otherwise.
    post : name or callable ``(radiance) -> display``
        Default the scene's own (``scene.options["post"]``), else sRGB encoding.
    threshold : float
        Early-termination threshold on transmittance (0 disables it).
    seed : int, optional
        Jitter each pixel's sample grid by a hashed offset (reproducible).
    chunk : int
        Rays marched together; bounds the memory (about ``chunk * 32 * 200`` bytes).
    progress : bool, optional
        Show a progress bar on stderr for renders longer than a second
        (default: only when stderr is a terminal).
    backend : "cpu" or "gpu"
        ``"gpu"`` renders with the moderngl fragment-shader twin (:mod:`volkit.gpu`).
    shadow : callable, optional
        Shadow-ray stage of lit scenes (:func:`volkit.light.shadow_transmittance`).
    shadow_step : float, optional
        Sample distance of shadow rays (default: ``step``).
    max_samples : float, optional
        CPU budget: a render estimated (chord / step summed over the pixels) to take more samples is refused
        before it starts, with the fix named. Default ``VOLKIT_MAX_SAMPLES`` or 1e9; ``float('inf')`` lifts it.
    **gpu_options
        Only with ``backend="gpu"``: ``slots``, ``hardware_filter``,
        ``volume_format``, ``diagnostics``, ``skip_empty`` (see :func:`volkit.gpu.render`).

    Returns
    -------
    Image
    """
    if isinstance(scene, Scene):
        march = resolve_march(scene, march, reconstruct, classify)
        post = scene.options.get("post") if post is None else post  # a scene file's [render] post
    if backend == "gpu":
        from . import gpu

        if isinstance(scene, Scene):
            _oblique.require_axis_aligned(scene.volume, "the GPU renderer")
        if shadow is not None:
            raise VolkitError("a custom shadow stage is a Python function and runs on the CPU only; use backend='cpu'")
        allowed = {"slots", "hardware_filter", "volume_format", "diagnostics", "skip_empty"}
        unknown = set(gpu_options) - allowed
        if unknown:
            raise VolkitError(f"render: unknown option(s) {sorted(unknown)} for the GPU backend; valid: {sorted(allowed)}")
        return gpu.render(scene, width, height, step=step, reconstruct=reconstruct, classify=classify, march=march,
                          post=post, threshold=threshold, seed=seed, shadow_step=shadow_step, **gpu_options)
    if backend != "cpu":
        raise VolkitError(f"unknown backend {backend!r}; choose 'cpu' or 'gpu'")
    if gpu_options:
        raise VolkitError(f"render: {sorted(gpu_options)} only apply to backend='gpu' (or the option name is misspelt)")
    if not isinstance(scene, Scene):
        raise VolkitError(f"render expects a volkit.Scene, got {type(scene).__name__}")
    width, height = check_image_size(width, height)
    field_fn, march_fn, step = _stages(scene, step, reconstruct, classify, march, shadow, shadow_step, threshold)
    post_fn = _post.get_post(post)
    chunk = int(chunk)
    if chunk < 1:
        raise VolkitError(f"chunk must be >= 1, got {chunk}")

    _budget.check_image_memory(width, height, chunk)
    origins, directions = scene.camera.rays(width, height)
    origins, directions = origins.reshape(-1, 3), directions.reshape(-1, 3)
    jitter = None if seed is None else jitter_offsets(width, height, seed).reshape(-1)
    lower, upper = scene.volume.bounds
    per_ray = _budget.ray_samples(origins, directions, lower, upper, step)
    _budget.check_samples(per_ray, step, width, height, max_samples)
    done = np.cumsum(per_ray)
    n = width * height
    L = np.zeros((n, 3))
    T = np.ones(n)
    samples = np.zeros(n, dtype=np.int64)
    depth = np.zeros(n)
    bar = _Progress(done[-1], sys.stderr.isatty() if progress is None else progress)
    t0 = time.perf_counter()
    for s in range(0, n, chunk):
        sl = slice(s, min(s + chunk, n))
        te, tx = _oblique.ray_interval(scene.volume, origins[sl], directions[sl])  # the rotated box, if oblique
        res = march_fn(field_fn, origins[sl], directions[sl], te, tx, step, scene.background,
                       threshold=threshold, jitter=None if jitter is None else jitter[sl])
        _validate.check_march_result(res, sl.stop - sl.start, march_fn)
        L[sl], T[sl], samples[sl], depth[sl] = res.radiance, res.transmittance, res.samples, res.depth
        bar.update(done[sl.stop - 1])
    bar.close()
    elapsed = time.perf_counter() - t0
    if not (np.all(np.isfinite(L)) and np.all(np.isfinite(T))):
        bad = int(np.count_nonzero(~np.isfinite(L).all(axis=1) | ~np.isfinite(T)))
        raise VolkitError(f"render produced {bad} non-finite pixel(s); a stage returned NaN or inf (check the transfer function and any custom stage)")
    info = dict(step=step, seconds=elapsed, samples=int(samples.sum()), backend="cpu", threshold=threshold, seed=seed,
                reconstruct=getattr(reconstruct, "__name__", reconstruct), classify=getattr(classify, "__name__", classify),
                march=getattr(march, "__name__", march))
    return Image(L.reshape(height, width, 3), T.reshape(height, width), samples.reshape(height, width),
                 depth.reshape(height, width), post=post_fn, info=info)


def trace(
    scene: Scene,
    origin,
    direction,
    *,
    step: float | None = None,
    reconstruct="trilinear",
    classify="post",
    march="auto",
    threshold: float = _march.DEFAULT_THRESHOLD,
    jitter: float = 0.0,
    shadow=None,
    shadow_step: float | None = None,
) -> RayRecord:
    """March one ray and record every sample (the per-ray view of the lessons).

    Uses exactly the sample positions :func:`render` uses for a pixel whose
    ray is ``(origin, direction)`` and whose jitter offset is ``jitter``, so
    ``trace(...).L`` equals that pixel's radiance. ``direction`` is normalised.
    """
    if not isinstance(scene, Scene):
        raise VolkitError(f"trace expects a volkit.Scene, got {type(scene).__name__}")
    o = np.asarray(origin, dtype=np.float64).reshape(3)
    d = np.asarray(direction, dtype=np.float64).reshape(3)
    norm = np.linalg.norm(d)
    if not np.isfinite(norm) or norm == 0:
        raise VolkitError("trace: direction must be a finite non-zero vector")
    if abs(norm - 1.0) > 1e-12:
        d = d / norm
    field_fn, march_fn, step = _stages(scene, step, reconstruct, classify, march, shadow, shadow_step, threshold)
    te, tx = _oblique.ray_interval(scene.volume, o[None], d[None])
    res = march_fn(field_fn, o[None], d[None], te, tx, step, scene.background, threshold=threshold,
                   jitter=np.array([jitter], dtype=np.float64), record=True)
    r = res.record
    if r is None:
        raise VolkitError("trace: the marcher returned no record; a custom marcher must support record=True")
    return RayRecord(t=r["t"], dt=r["dt"], position=r["position"], value=r["value"], sigma_t=r["sigma_t"],
                     emission=r["emission"], transmittance=r["transmittance"], contribution=r["contribution"],
                     radiance=r["radiance"], L=res.radiance[0], T=float(res.transmittance[0]), origin=o, direction=d,
                     t_enter=float(te[0]), t_exit=float(tx[0]), terminated=bool(res.terminated[0]),
                     background=np.asarray(scene.background), step=step)


def trace_pixel(scene: Scene, x: int, y: int, width: int, height: int, *, seed: int | None = None, **stages) -> RayRecord:
    """:func:`trace` the ray of pixel ``(x, y)`` (column, row from the top) of a ``width x height`` render."""
    o, d = scene.camera.ray(x, y, width, height)
    jitter = 0.0 if seed is None else float(jitter_offsets(width, height, seed)[y, x])
    return trace(scene, o, d, jitter=jitter, **stages)
